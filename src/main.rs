fn main() {
    // Like any Unix filter: when the reader of stdout goes away (`| head`), stop quietly
    // instead of panicking on the failed write.
    #[cfg(unix)]
    // SAFETY: restoring the default disposition of SIGPIPE before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    std::process::exit(swarmcheck::cli::main());
}
