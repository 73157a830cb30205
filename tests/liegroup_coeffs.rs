//! The Jacobian coefficient functions against a 120-digit mpmath table
//! (`assets/reference/liegroup/coeffs.csv`, made by `scripts/reference/liegroup_coeffs.py`).
//!
//! Tolerance 4e-16 relative over θ ∈ [1e-8, π]: about two units in the last place, what a
//! series evaluated with one final rounding can reach; the closed forms miss it by up to
//! ten orders of magnitude at small θ.

// The measured figures are printed for `cargo test -- --nocapture`.
#![allow(clippy::print_stderr)]

use liegroup::coeffs;

const TABLE: &str = include_str!("../assets/reference/liegroup/coeffs.csv");

#[test]
fn coefficients_match_high_precision_table() {
    let names = ["a", "b", "c", "q1", "q2"];
    let funcs = [coeffs::a, coeffs::b, coeffs::c, coeffs::q1, coeffs::q2];
    let mut worst = [(0.0_f64, 0.0_f64); 5];
    let mut rows = 0;
    for line in TABLE.lines().skip(1) {
        let cols: Vec<f64> = line.split(',').map(|s| s.parse().unwrap()).collect();
        let theta = cols[0];
        for k in 0..5 {
            let err = ((funcs[k](theta) - cols[k + 1]) / cols[k + 1]).abs();
            if err > worst[k].0 {
                worst[k] = (err, theta);
            }
        }
        rows += 1;
    }
    assert!(rows > 1000, "table has {rows} rows");
    for k in 0..5 {
        eprintln!(
            "{}: max rel err {:.3e} at theta = {}",
            names[k], worst[k].0, worst[k].1
        );
    }
    for k in 0..5 {
        assert!(
            worst[k].0 <= 4e-16,
            "{}: {:e} at theta = {}",
            names[k],
            worst[k].0,
            worst[k].1
        );
    }
}

/// The half-angle variants, used where the coefficient multiplies a small part of the
/// result: ≤ 2e-15 relative (about ten ulp) over the same table.
#[test]
fn half_angle_variants_match_table() {
    let mut worst = (0.0_f64, 0.0_f64);
    for line in TABLE.lines().skip(1) {
        let cols: Vec<f64> = line.split(',').map(|s| s.parse().unwrap()).collect();
        let theta = cols[0];
        let (s, c) = (0.5 * theta).sin_cos();
        let eb = ((coeffs::b_from_half_angle(theta, s, c) - cols[2]) / cols[2]).abs();
        let ec = ((coeffs::c_from_half_angle(theta, s, c) - cols[3]) / cols[3]).abs();
        worst = (worst.0.max(eb), worst.1.max(ec));
    }
    eprintln!("half-angle b: {:.3e}, c: {:.3e}", worst.0, worst.1);
    assert!(worst.0 <= 2e-15 && worst.1 <= 2e-15, "{worst:?}");
}
