//! Shared synthetic data for the `neuro` tests.
#![allow(dead_code)]

use faer::Mat;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// k i.i.d. sources × n frames: even rows Laplace, odd rows uniform, unit variance.
pub fn laplace_uniform_sources(k: usize, n: usize, seed: u64) -> Mat<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut s = Mat::zeros(k, n);
    for j in 0..n {
        for i in 0..k {
            let u: f64 = rng.random::<f64>();
            s[(i, j)] = if i % 2 == 0 {
                // Laplace with variance 1: scale 1/√2
                let v = u - 0.5;
                -v.signum() * (1.0 - 2.0 * v.abs()).max(f64::MIN_POSITIVE).ln() / 2f64.sqrt()
            } else {
                (2.0 * u - 1.0) * 3f64.sqrt()
            };
        }
    }
    s
}

/// Smooth, tension-like sources: low-pass filtered noise with a different cut-off per source,
/// made non-negative (rectified and squared, like a muscle's activity bursts).
pub fn smooth_sources(k: usize, n: usize, seed: u64) -> Mat<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut s = Mat::zeros(k, n);
    for i in 0..k {
        // first-order low-pass, time constant 3..(3 + 2k) frames, applied forward twice
        let tau = 3.0 + 2.0 * i as f64;
        let a = (-1.0 / tau).exp();
        let mut y1 = 0.0;
        let mut y2 = 0.0;
        for j in 0..n {
            let e: f64 = rng.random::<f64>() - 0.5;
            y1 = a * y1 + (1.0 - a) * e;
            y2 = a * y2 + (1.0 - a) * y1;
            s[(i, j)] = y2;
        }
        let row_max = (0..n).map(|j| s[(i, j)].abs()).fold(0.0, f64::max);
        for j in 0..n {
            let v = (s[(i, j)] / row_max).max(0.0);
            s[(i, j)] = v * v;
        }
    }
    s
}

/// A p × k Gaussian mixing matrix.
pub fn gaussian_mixing(p: usize, k: usize, seed: u64) -> Mat<f64> {
    neuro::gaussian_matrix(p, k, seed)
}

/// `a s + noise` with i.i.d. Gaussian noise of standard deviation `sigma`.
pub fn mix(a: &Mat<f64>, s: &Mat<f64>, sigma: f64, seed: u64) -> Mat<f64> {
    let mut x = a * s;
    let noise = neuro::gaussian_matrix(x.nrows(), x.ncols(), seed);
    for j in 0..x.ncols() {
        for i in 0..x.nrows() {
            x[(i, j)] += sigma * noise[(i, j)];
        }
    }
    x
}

/// Reads a JSON fixture from `assets/reference/neuro/`.
pub fn fixture(name: &str) -> serde_json::Value {
    let path = format!(
        "{}/../../assets/reference/neuro/{}",
        env!("CARGO_MANIFEST_DIR"),
        name
    );
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    serde_json::from_str(&text).unwrap()
}

/// A JSON array of arrays as a matrix (rows as given).
pub fn json_mat(v: &serde_json::Value) -> Mat<f64> {
    let rows = v.as_array().unwrap();
    let ncols = rows[0].as_array().unwrap().len();
    Mat::from_fn(rows.len(), ncols, |i, j| rows[i][j].as_f64().unwrap())
}

/// Largest |a − b| over all entries.
pub fn max_abs_diff(a: faer::MatRef<'_, f64>, b: faer::MatRef<'_, f64>) -> f64 {
    assert_eq!((a.nrows(), a.ncols()), (b.nrows(), b.ncols()));
    let mut m = 0.0_f64;
    for j in 0..a.ncols() {
        for i in 0..a.nrows() {
            m = m.max((a[(i, j)] - b[(i, j)]).abs());
        }
    }
    m
}

/// Smooth, non-negative, periodic activation bursts (tension-like): source i is
/// `max(0, sin(ω_i t + φ_i))²` with cycle periods spread from 30 to 300 frames.
pub fn periodic_bursts(k: usize, n: usize, seed: u64) -> Mat<f64> {
    let phase = neuro::gaussian_matrix(k, 1, seed);
    Mat::from_fn(k, n, |i, j| {
        let period = 30.0 * 10f64.powf(i as f64 / (k.max(2) - 1) as f64);
        let v = (std::f64::consts::TAU * j as f64 / period + phase[(i, 0)])
            .sin()
            .max(0.0);
        v * v
    })
}
