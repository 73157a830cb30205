//! Andrews' squeezing mechanism (7 rigid bodies, three closed loops; Bari IVP test set
//! problem `andrews`, Hairer & Wanner II §VII.7) built in absolute coordinates
//! ([`flexbody::benchmarks::andrews`]) and compared with the test set's values: the consistent
//! accelerations and multipliers at t = 0, and the reference solution at t = 0.03 (PSIDE,
//! rtol = atol = 1e-14) — angles, rates, accelerations and the six E-joint multipliers, the
//! 27 values of the test set. Our absolute angles θ are converted to the test set's relative
//! ones by [`flexbody::benchmarks::andrews_relative_angles`].
#![allow(clippy::print_stderr)]
// the test set's values are kept with the digits it prints
#![allow(clippy::excessive_precision)]

use flexbody::benchmarks::{ANDREWS_INITIAL_ANGLES, andrews, andrews_relative_angles};
use flexbody::{
    Bdf, Data, GeneralizedAlpha, Model, Solution, State, consistent_state,
    constrained_accelerations, simulate,
};

/// Test-set reference at t = 0.03 (`andrews.f` SOLN; PSIDE, rtol = atol = 1e-14).
const REF_ANGLES: [f64; 7] = [
    1.581077119629904e+01,
    -1.575637105984298e+01,
    4.082224013073101e-02,
    -5.347301163226948e-01,
    5.244099658805304e-01,
    5.347301163226948e-01,
    1.048080741042263e+00,
];
const REF_RATES: [f64; 7] = [
    1.139920302151208e+03,
    -1.424379294994111e+03,
    1.103291221937134e+01,
    1.929337464421385e+01,
    5.735699284790808e-01,
    -1.929337464421385e+01,
    3.231791658026955e-01,
];
const REF_ACCELERATIONS: [f64; 7] = [
    -2.463176316945196e+04,
    5.185037701610329e+04,
    3.241025686413781e+05,
    5.667493645176213e+05,
    1.674362929479361e+04,
    -5.667493645176222e+05,
    9.826520791458422e+03,
];
const REF_LAMBDA: [f64; 6] = [
    1.991753333731910e+02,
    -2.975531228015052e+01,
    2.306654119098399e+01,
    3.145271365475927e+01,
    2.264249232082739e+01,
    1.161740700019673e+01,
];
const NAMES: [&str; 7] = ["beta", "Theta", "gamma", "Phi", "delta", "Omega", "epsilon"];

fn start() -> (Model, State) {
    let model = Model::new(andrews(ANDREWS_INITIAL_ANGLES)).unwrap();
    let (q, v) = model.initial_state();
    let s0 = consistent_state(&model, &q, &v, 0.0).unwrap();
    (model, s0)
}

/// Significant correct digits −log₁₀|x/x_ref − 1| (the test set's scd per component).
fn digits(x: f64, r: f64) -> f64 {
    -((x - r).abs() / r.abs()).max(1e-17).log10()
}

/// Digits of the 7 angles, 7 rates, 7 accelerations and 6 multipliers at the end of `sol`.
fn end_digits(model: &Model, sol: &Solution) -> [Vec<f64>; 4] {
    let last = sol.samples.last().unwrap();
    assert!((last.t - 0.03).abs() < 1e-15, "t = {}", last.t);
    let mut data = Data::new(model);
    let (qdd, _) = constrained_accelerations(model, &mut data, &last.q, &last.v, last.t).unwrap();
    let ang = andrews_relative_angles(last.q.as_slice());
    let rat = andrews_relative_angles(last.v.as_slice());
    let acc = andrews_relative_angles(qdd.as_slice());
    [
        (0..7).map(|i| digits(ang[i], REF_ANGLES[i])).collect(),
        (0..7).map(|i| digits(rat[i], REF_RATES[i])).collect(),
        (0..7)
            .map(|i| digits(acc[i], REF_ACCELERATIONS[i]))
            .collect(),
        (0..6)
            .map(|i| digits(last.lambda[i], REF_LAMBDA[i]))
            .collect(),
    ]
}

fn report(label: &str, d: &[Vec<f64>; 4]) {
    for (what, v) in ["angles", "rates", "accelerations", "lambda"].iter().zip(d) {
        let s: Vec<String> = v.iter().map(|x| format!("{x:.2}")).collect();
        eprintln!("{label} {what} digits: {}", s.join(" "));
    }
}

fn min(v: &[f64]) -> f64 {
    v.iter().copied().fold(f64::INFINITY, f64::min)
}

/// At rest the constrained accelerations and the E-joint multipliers are the test set's
/// consistent initial values (w₁, w₂, λ₁, λ₂ nonzero, the rest 0): checks the translation of
/// the model to absolute coordinates independently of any integrator.
#[test]
fn initial_accelerations_and_multipliers_match_test_set() {
    let (_, s0) = start();
    let w = andrews_relative_angles(s0.qdd.as_slice());
    let w_ref = [
        14222.4439199541138705911625887,
        -10666.8329399655854029433719415,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
    ];
    let l_ref = [
        98.5668703962410896057654982170,
        -6.12268834425566265503114393122,
        0.0,
        0.0,
        0.0,
        0.0,
    ];
    eprintln!("w(0) = {w:?}\nlambda(0) = {:?}", &s0.lambda.as_slice()[..6]);
    // the initial angles are given to 30 digits; the linear solve loses ~cond ≈ 1e4–1e5 ulps
    for i in 0..7 {
        assert!(
            (w[i] - w_ref[i]).abs() <= 1e-10 * w_ref[0].abs(),
            "{}: {} vs {}",
            NAMES[i],
            w[i],
            w_ref[i]
        );
    }
    for i in 0..6 {
        assert!(
            (s0.lambda[i] - l_ref[i]).abs() <= 1e-10 * l_ref[0].abs(),
            "lambda {}: {} vs {}",
            i + 1,
            s0.lambda[i],
            l_ref[i]
        );
    }
}

/// BDF (variable order and step, GGL index-2 form) to t = 0.03: every angle to ≥ 8
/// significant digits (issue 10), and no constraint drift.
#[test]
fn bdf_reproduces_reference_at_0_03() {
    let (model, s0) = start();
    let settings = Bdf::new(1e-10, 1e-10);
    let sol = simulate(&model, &settings, &s0, 0.03).unwrap();
    let d = end_digits(&model, &sol);
    eprintln!("BDF rtol=atol=1e-10: {:?}", sol.stats);
    report("BDF", &d);
    for (i, &x) in d[0].iter().enumerate() {
        assert!(x >= 8.0, "{}: {x:.2} digits", NAMES[i]);
    }
    // rates, accelerations and multipliers: ≥ 5.5 digits. They are limited by the angles:
    // the levers' rates follow the crank's velocity rr·β̇ (≈ 8 m/s) rotated by the crank
    // angle, so an error δβ in β ≈ 15.8 rad shifts γ̇ by ≈ rr β̇ δβ / ss, about 300× δβ/β
    // relative (checked: our rates satisfy the test set's G_p q̇ = 0 at our angles to 1e-11).
    for v in &d[1..] {
        assert!(min(v) >= 5.5, "{v:?}");
    }
    for s in &sol.samples {
        assert!(
            s.position_residual < 1e-12,
            "t {} C {:e}",
            s.t,
            s.position_residual
        );
        assert!(
            s.velocity_residual < 1e-8,
            "t {} Cdot {:e}",
            s.t,
            s.velocity_residual
        );
    }
}

/// Generalized-α (index 3, ρ∞ = 0.9) at small fixed steps as an independent second
/// integrator: second order, so the error drops ≈ 4× when h halves. (The absolute Newton
/// tolerance is 1e-8: with the default 1e-12 on velocity increments of a mechanism starting
/// at rest, Newton cannot meet it in the first step at h ≤ 1e-6.)
#[test]
fn generalized_alpha_agrees_with_reference() {
    let (model, s0) = start();
    let mut errs = Vec::new();
    for h in [2e-6, 1e-6] {
        let mut settings = GeneralizedAlpha::new(h, 0.9);
        settings.abs_tol = 1e-8;
        settings.rel_tol = 1e-9;
        settings.output_every = 1000;
        let sol = simulate(&model, &settings, &s0, 0.03).unwrap();
        let d = end_digits(&model, &sol);
        eprintln!("generalized-alpha h={h:e}: {:?}", sol.stats);
        report(&format!("gen-alpha h={h:e}"), &d);
        errs.push(10f64.powf(-min(&d[0])));
    }
    eprintln!(
        "angle rel. error ratio h=2e-6 / h=1e-6: {:.2}",
        errs[0] / errs[1]
    );
    // measured 6.1 (h = 2e-6) and 6.7 (h = 1e-6) digits in the worst angle (γ)
    assert!(errs[1] < 1e-6, "{:e}", errs[1]);
    assert!(errs[0] / errs[1] > 3.0);
}
