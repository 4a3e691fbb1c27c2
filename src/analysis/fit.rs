//! Least-squares fits with faer (QR), for the bench's figures. Floats are fine here: these
//! are measurements and summaries, never decisions of a run.

use faer::prelude::*;

/// Least squares for `y ≈ X·β`, with `X` given as rows. Returns β, or NaNs when there are
/// fewer rows than unknowns (or the rows and `y` disagree): nothing to fit, and faer
/// would assert.
pub fn lstsq(rows: &[Vec<f64>], y: &[f64]) -> Vec<f64> {
    let (m, k) = (rows.len(), rows.first().map_or(0, |r| r.len()));
    if m < k || y.len() != m || rows.iter().any(|r| r.len() != k) {
        return vec![f64::NAN; k];
    }
    let a = Mat::<f64>::from_fn(m, k, |i, j| rows[i][j]);
    let b = Mat::<f64>::from_fn(m, 1, |i, _| y[i]);
    let x = a.qr().solve_lstsq(&b);
    (0..k).map(|j| x[(j, 0)]).collect()
}

/// `y ≈ a + b·x`: returns `(a, b)`.
pub fn line(x: &[f64], y: &[f64]) -> (f64, f64) {
    if x.len() < 2 || x.len() != y.len() {
        return (f64::NAN, f64::NAN);
    }
    let rows: Vec<Vec<f64>> = x.iter().map(|&x| vec![1.0, x]).collect();
    let beta = lstsq(&rows, y);
    (beta[0], beta[1])
}

/// Amdahl's law `T(n) = T(1)·(s + (1 − s)/n)`, fitted as `T(n) = a + b/n` by least squares:
/// returns the serial fraction `s = a / (a + b)` and the fitted `T(1) = a + b`.
pub fn amdahl(bots: &[f64], makespan: &[f64]) -> (f64, f64) {
    let inv: Vec<f64> = bots.iter().map(|n| 1.0 / n).collect();
    let (a, b) = line(&inv, makespan);
    (a / (a + b), a + b)
}

/// A power law `y = c·x^e`, fitted on logarithms: returns `(c, e)`.
pub fn power_law(x: &[f64], y: &[f64]) -> (f64, f64) {
    let lx: Vec<f64> = x.iter().map(|v| v.ln()).collect();
    let ly: Vec<f64> = y.iter().map(|v| v.ln()).collect();
    let (lc, e) = line(&lx, &ly);
    (lc.exp(), e)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn too_few_points_give_nan_not_a_panic() {
        let (a, b) = line(&[3.0], &[1.0]);
        assert!(a.is_nan() && b.is_nan());
        let (c, e) = power_law(&[], &[]);
        assert!(c.is_nan() && e.is_nan());
        // Equal x: rank-deficient, still no panic.
        let _ = line(&[2.0, 2.0], &[1.0, 3.0]);
    }

    #[test]
    fn recovers_a_line() {
        let x = [0.0, 1.0, 2.0, 3.0, 7.0];
        let y: Vec<f64> = x.iter().map(|x| 2.5 - 0.75 * x).collect();
        let (a, b) = line(&x, &y);
        assert!((a - 2.5).abs() < 1e-9 && (b + 0.75).abs() < 1e-9, "{a} {b}");
    }

    #[test]
    fn recovers_a_serial_fraction() {
        let n = [1.0, 2.0, 4.0, 8.0, 16.0, 32.0];
        let t: Vec<f64> = n.iter().map(|n| 1000.0 * (0.2 + 0.8 / n)).collect();
        let (s, t1) = amdahl(&n, &t);
        assert!(
            (s - 0.2).abs() < 1e-9 && (t1 - 1000.0).abs() < 1e-6,
            "{s} {t1}"
        );
        // With noise the fit is still close.
        let noisy: Vec<f64> = t
            .iter()
            .enumerate()
            .map(|(i, v)| v * (1.0 + if i % 2 == 0 { 0.01 } else { -0.01 }))
            .collect();
        let (s, _) = amdahl(&n, &noisy);
        assert!((s - 0.2).abs() < 0.02, "{s}");
    }

    #[test]
    fn recovers_an_exponent() {
        let side = [32.0, 64.0, 128.0, 256.0, 512.0, 1024.0];
        let cost: Vec<f64> = side.iter().map(|s: &f64| 3.0 * s.powf(2.0)).collect();
        let (c, e) = power_law(&side, &cost);
        assert!((e - 2.0).abs() < 1e-9 && (c - 3.0).abs() < 1e-6, "{c} {e}");
        let flat: Vec<f64> = side.iter().map(|_| 13.0).collect();
        assert!(power_law(&side, &flat).1.abs() < 1e-9);
    }
}
