fn main() {
    std::process::exit(swarmcheck::cli::main());
}
