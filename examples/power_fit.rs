//! Fits `y = c·x^e` by least squares on logarithms (faer), for scripts/instructions.sh:
//!
//!     cargo run --release --example power_fit -- X1 Y1 X2 Y2 ...
//!
//! Prints `c e`.

fn main() {
    let v: Vec<f64> = std::env::args()
        .skip(1)
        .map(|a| a.parse().expect("numbers"))
        .collect();
    assert!(
        v.len() >= 4 && v.len() % 2 == 0,
        "pairs X Y, at least two of them"
    );
    let (x, y): (Vec<f64>, Vec<f64>) = v.chunks(2).map(|p| (p[0], p[1])).unzip();
    let (c, e) = swarmcheck::analysis::fit::power_law(&x, &y);
    println!("{c:.3} {e:.3}");
}
