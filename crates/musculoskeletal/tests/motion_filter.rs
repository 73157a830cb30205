//! OpenSim's coordinate processing (pad, lowpassIIR, GCV spline) against OpenSim 4.6 output
//! (fixtures from `scripts/reference/motion_coordinates.py`).
#![allow(clippy::print_stderr, clippy::needless_range_loop)]

use musculoskeletal::motion::{
    GcvSpline, GcvSplineSet, ProcessedCoordinates, Smoothing, Storage, lowpass_iir, pad_signal,
};

const ASSETS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets");

fn load(rel: &str) -> Storage {
    Storage::from_file(format!("{ASSETS}/{rel}")).unwrap()
}

/// Largest |a − b| / max(|b|, floor) over two tables of equal shape and equal times.
fn max_rel(a: &Storage, b: &Storage, floor: f64) -> f64 {
    assert_eq!(a.nrow(), b.nrow());
    assert_eq!(a.labels(), b.labels());
    for (x, y) in a.time().iter().zip(b.time()) {
        assert_eq!(x, y, "time columns differ");
    }
    a.values()
        .iter()
        .zip(b.values())
        .map(|(x, y)| (x - y).abs() / y.abs().max(floor))
        .fold(0.0, f64::max)
}

fn rotational(label: &str) -> bool {
    !matches!(label, "pelvis_tx" | "pelvis_ty" | "pelvis_tz")
}

#[test]
fn pad_reflects_value_and_slope() {
    let s = [1.0, 2.0, 4.0, 7.0];
    let p = pad_signal(&s, 2);
    // 2*s0 - s2, 2*s0 - s1, s..., 2*s3 - s2, 2*s3 - s1
    assert_eq!(p, vec![-2.0, 0.0, 1.0, 2.0, 4.0, 7.0, 10.0, 12.0]);
    // pad larger than the signal: OpenSim pads in rounds
    assert_eq!(pad_signal(&s, 5).len(), 14);
}

#[test]
fn butterworth_gain_at_cutoff() {
    // zero-phase third-order Butterworth: |H(fc)|^2 = 1/2 for each pass, so a sinusoid at the
    // cutoff comes out at amplitude 1/2 in the middle of a long record
    let dt = 0.001;
    let fc = 6.0;
    let n = 20000;
    let mut s: Vec<f64> = (0..n)
        .map(|i| (2.0 * std::f64::consts::PI * fc * i as f64 * dt).sin())
        .collect();
    lowpass_iir(&mut s, dt, fc).unwrap();
    let mid = &s[n / 2 - 500..n / 2 + 500];
    let amp = mid.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    // the bilinear transform keeps the cutoff exact
    assert!((amp - 0.5).abs() < 2e-3, "amplitude {amp}");
}

#[test]
fn gait2392_filter_matches_opensim() {
    let mut q = load("opensim/gait2392/subject01_walk1_ik.mot");
    let half = q.nrow() / 2;
    q.pad(half).unwrap();
    let used = q.lowpass_iir(6.0).unwrap();
    assert_eq!(used, 6.0);
    let reference = load("reference/motion/gait2392_ik_filtered.sto");
    // the resampled time grid (accumulated t += dt) must be identical
    assert_eq!(q.nrow(), reference.nrow());
    let rel = max_rel(&q, &reference, 1.0);
    eprintln!("gait2392 filtered coordinates: max relative difference {rel:.3e}");
    assert!(rel <= 1e-9, "filtered coordinates differ by {rel:e}");
}

#[test]
fn gait2392_spline_derivatives_match_opensim() {
    let q = load("opensim/gait2392/subject01_walk1_ik.mot");
    let p = ProcessedCoordinates::new(&q, Some(6.0), rotational, (0.4, 1.6)).unwrap();
    let mut worst = [0.0f64; 3];
    for d in 0..3 {
        let reference = load(&format!("reference/motion/gait2392_ik_spline_d{d}.sto"));
        assert_eq!(p.frame_times, reference.time(), "frame times differ");
        assert_eq!(p.splines.labels, reference.labels());
        let mut row = vec![0.0; p.splines.labels.len()];
        // scale per column: the column's largest magnitude of this derivative
        let scale: Vec<f64> = (0..reference.ncol())
            .map(|j| reference.column(j).fold(1e-12, |a: f64, v| a.max(v.abs())))
            .collect();
        for (i, &t) in reference.time().iter().enumerate() {
            p.evaluate_into(d, t, &mut row);
            for (j, (a, b)) in row.iter().zip(reference.row(i).unwrap()).enumerate() {
                worst[d] = worst[d].max((a - b).abs() / scale[j]);
            }
        }
    }
    eprintln!("gait2392 spline q, qdot, qddot: max difference relative to column peak {worst:?}");
    assert!(worst[0] <= 1e-9, "q differs by {:e}", worst[0]);
    assert!(worst[1] <= 1e-6, "qdot differs by {:e}", worst[1]);
    assert!(worst[2] <= 1e-6, "qddot differs by {:e}", worst[2]);
}

#[test]
fn frame_times_are_those_of_opensims_inverse_dynamics_output() {
    // InverseDynamicsOutput.sto (OpenSim's committed ID result, 8 decimals) lists the frames
    // the tool evaluated: the resampled, padded grid between 0.4 and 1.6 s
    let q = load("opensim/gait2392/subject01_walk1_ik.mot");
    let p = ProcessedCoordinates::new(&q, Some(6.0), rotational, (0.4, 1.6)).unwrap();
    let id = load("opensim/gait2392/reference/InverseDynamicsOutput.sto");
    assert_eq!(p.frame_times.len(), id.nrow());
    for (a, b) in p.frame_times.iter().zip(id.time()) {
        assert!((a - b).abs() < 5e-9, "{a} vs {b}");
    }
    // OpenSim's default range (−∞, ∞) takes every row; no filter: no padding
    let all = ProcessedCoordinates::new(&q, None, rotational, (f64::NEG_INFINITY, f64::INFINITY))
        .unwrap();
    assert_eq!(all.frame_times, q.time());
    assert!(ProcessedCoordinates::new(&q, None, rotational, (1.0, 0.5)).is_err());
    assert!(ProcessedCoordinates::new(&q, None, rotational, (f64::NAN, 0.5)).is_err());
}

#[test]
fn nonuniform_spline_between_knots_matches_opensim() {
    let data = load("reference/motion/spline_nonuniform_data.sto");
    for degree in [3usize, 5] {
        let set = GcvSplineSet::fit(degree, &data).unwrap();
        for d in 0..4 {
            let reference = load(&format!(
                "reference/motion/spline_nonuniform_d{d}_deg{degree}.sto"
            ));
            let mut row = [0.0; 2];
            let mut worst = 0.0f64;
            for (i, &t) in reference.time().iter().enumerate() {
                set.evaluate_into(d, t, &mut row);
                for (a, b) in row.iter().zip(reference.row(i).unwrap()) {
                    worst = worst.max((a - b).abs() / b.abs().max(1.0));
                }
            }
            eprintln!("degree {degree}, derivative {d}: max difference {worst:.3e}");
            assert!(worst <= 1e-9, "degree {degree} derivative {d}: {worst:e}");
        }
    }
}

#[test]
fn spline_reproduces_polynomials() {
    // an interpolating spline of degree 2m-1 reproduces polynomials of degree < m exactly
    // (the penalty on the m-th derivative vanishes) — an independent closed-form check
    let x: Vec<f64> = (0..30)
        .map(|i| i as f64 * 0.1 + 0.01 * (i as f64).sin())
        .collect();
    let y: Vec<f64> = x.iter().map(|t| 1.0 - 2.0 * t + 0.5 * t * t).collect();
    let s = GcvSpline::fit(5, &x, &y, Smoothing::ErrorVariance(0.0)).unwrap();
    for k in 0..200 {
        let t = 0.05 + k as f64 * 0.0135;
        assert!((s.evaluate(0, t) - (1.0 - 2.0 * t + 0.5 * t * t)).abs() < 1e-10);
        assert!((s.evaluate(1, t) - (-2.0 + t)).abs() < 1e-8);
        assert!((s.evaluate(2, t) - 1.0).abs() < 1e-6);
    }
    // GCV mode on noisy data smooths (residual > 0) and stays finite
    let noisy: Vec<f64> = y
        .iter()
        .enumerate()
        .map(|(i, v)| v + 0.01 * ((i * 7919) % 13) as f64 / 13.0)
        .collect();
    let g = GcvSpline::fit(5, &x, &noisy, Smoothing::Gcv).unwrap();
    assert!(g.mean_squared_residual > 0.0 && g.smoothing_parameter > 0.0);
}

#[test]
fn bad_spline_and_filter_input() {
    let x = [0.0, 0.1, 0.2, 0.3, 0.4, 0.5];
    let y = [0.0; 6];
    let ev = Smoothing::ErrorVariance(0.0);
    assert!(GcvSpline::fit(5, &x, &y, ev).is_ok());
    // degree, too few points, unordered or non-finite knots, non-finite data
    assert!(GcvSpline::fit(4, &x, &y, ev).is_err());
    assert!(GcvSpline::fit(5, &x[..5], &y[..5], ev).is_err());
    let mut bad = x;
    bad[3] = 0.1;
    assert!(GcvSpline::fit(3, &bad, &y, ev).is_err());
    bad[0] = f64::NAN;
    assert!(GcvSpline::fit(3, &bad, &y, ev).is_err());
    let mut ybad = y;
    ybad[2] = f64::INFINITY;
    assert!(GcvSpline::fit(3, &x, &ybad, ev).is_err());
    assert!(GcvSpline::fit(3, &x, &y, Smoothing::Parameter(-1.0)).is_err());
    // filter arguments
    let mut s = vec![1.0; 10];
    assert!(lowpass_iir(&mut s, 0.0, 6.0).is_err());
    assert!(lowpass_iir(&mut s, 0.01, f64::NAN).is_err());
    assert!(lowpass_iir(&mut s[..3], 0.01, 6.0).is_err());
    // a cutoff above Nyquist is lowered to 0.49 fs, as OpenSim does
    assert_eq!(lowpass_iir(&mut s, 0.01, 80.0).unwrap(), 49.0);
    // repeated times cannot be filtered
    let mut q = Storage::new(
        "q",
        vec!["a".into()],
        vec![0.0, 0.1, 0.1, 0.2, 0.3],
        vec![1.0; 5],
        false,
    )
    .unwrap();
    assert!(q.lowpass_iir(6.0).is_err());
}
