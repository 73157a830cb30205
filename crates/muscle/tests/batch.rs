//! The batch API ([`MuscleSet`]) against the per-muscle functions and against OpenSim.
//!
//! * De Groote muscles run the set's four-lane kernels, Thelen and Millard muscles the
//!   per-muscle functions (bit-identical to them). The kernels' exp/ln are within 1 ulp of
//!   std's (unit tests of `lanes.rs`), and they multiply by cached reciprocals (1/s, d1·d2)
//!   where the per-muscle code divides (±1 ulp), so every curve value carries a few ulp of
//!   relative error and the sums of non-negative terms of the force a few more:
//!   rigid-tendon forces, affine maps and maximum tensions agree to
//!   |ΔF| ≤ 1e−12·|F| + 1e−14·F₀ (≈ 4500 ulp; the absolute part covers the cancellations
//!   f_V → 0 at ṽ → −1 and f_PE → 0 at l̃ → l̃_min, where the terms are ~1 before rounding).
//! * Equilibria: the lanes run the per-muscle Newton iteration, so the status is the same
//!   and both solutions meet the stopping rule |r| ≤ tol·max(1, f_T); each is then within
//!   tol·max(1, f_T)/|dr/dx| of the exact root, so their tendon lengths agree to
//!   2·tol·max(1, f_T)/|dr/dx| + 8ε·l_MT (the same bound as for warm against cold starts).
//!   The batch's reported residual and tendon force equal the per-muscle residual and
//!   tendon curve at the batch's own fibre length to rounding: |Δr| ≤ 1e−13·max(1, f_T),
//!   plus 2ε·l_MT·|dr/dx| for the fibre length recovered as l_MT − lᵀ, plus the
//!   cancellation of f_V at fast lengthening; |ΔF_T| ≤ 1e−12·F_T + 1e−14·F₀. The residual
//!   evaluations counted differ by at most one (rounding can move one stopping decision).
//! * Warm-started equilibria (from another state's solution) solve the same problem: they
//!   meet the solver tolerance and agree with the cold solve to the bound above, and on
//!   gait2392 they pass the same OpenSim comparison as the cold solve (fixtures of
//!   `opensim_equilibrium.rs`: |Δlᴹ| ≤ 1e−6·lᴹ, |ΔF_T| ≤ 1e−6·|F_T| + 1e−8·F₀).
//! * Sets mixing families and curve constants, with a partial last group of lanes, and a
//!   sweep of De Groote states reaching every outcome (tendon slack, fibre at its lower
//!   bound, converged; the lanes hand the first two to the per-muscle solver where needed).
//! * Bad input: typed errors naming the muscle (NaN states), the slice (length mismatch),
//!   and the residual (iteration cap).

#![allow(clippy::print_stderr)]

mod common;

use common::{gait2392, num, rows};
use muscle::{
    CurveFamily, DeGrooteCurves, Equilibrium, EquilibriumSettings, EquilibriumStatus, ForceAffine,
    HillCurves, MillardCurves, MuscleError, MuscleParameters, MuscleSet, Musculotendon,
    TendonCompliance, ThelenCurves,
};
use std::collections::HashMap;

/// The bench's 1000 muscles and states (musculotendon length, speed, activation).
fn bench_sample(curves: &CurveFamily) -> (Vec<Musculotendon>, Vec<[f64; 3]>) {
    let mut muscles = Vec::with_capacity(1000);
    let mut states = Vec::with_capacity(1000);
    for i in 0..1000_u32 {
        let t = f64::from(i);
        let q1 = (t * 0.618_033_988_749_895).fract();
        let q2 = (t * 0.754_877_666_246_693).fract();
        let q3 = (t * 0.569_840_290_998_053).fract();
        let parameters = MuscleParameters {
            max_isometric_force: 200.0 + 2000.0 * q1,
            optimal_fiber_length: 0.04 + 0.12 * q2,
            tendon_slack_length: 0.02 + 0.35 * q3,
            pennation_angle_at_optimal: 0.35 * q1,
            max_contraction_velocity: 10.0,
        };
        let m = Musculotendon::new(format!("m{i}"), parameters, curves.clone()).expect("valid");
        let lmt = parameters.tendon_slack_length
            + parameters.optimal_fiber_length
                * parameters.pennation_angle_at_optimal.cos()
                * (0.7 + 0.6 * q2);
        states.push([lmt, 0.2 * (q3 - 0.5), 0.05 + 0.9 * q1]);
        muscles.push(m);
    }
    (muscles, states)
}

fn families() -> [(&'static str, CurveFamily); 3] {
    [
        ("degroote", CurveFamily::default()),
        ("thelen", CurveFamily::Thelen(ThelenCurves::default())),
        ("millard", CurveFamily::Millard(MillardCurves::default())),
    ]
}

/// Columns of a state list.
fn columns(states: &[[f64; 3]]) -> [Vec<f64>; 3] {
    [0, 1, 2].map(|k| states.iter().map(|s| s[k]).collect())
}

/// The solver tolerance of a solution, tol·max(1, f_T) in units of F₀.
fn tolerance(m: &Musculotendon, eq: &Equilibrium) -> f64 {
    1e-10 * (eq.tendon_force / m.parameters().max_isometric_force).max(1.0)
}

/// Two solutions of the same equilibrium problem have the same status, meet the tolerance
/// and differ in tendon length by at most 2·tol/|dr/dx| + 8ε·l_MT (see the module docs);
/// returns |Δlᴹ|/lᴹ.
fn check_same_root(
    m: &Musculotendon,
    s: [f64; 3],
    eq: &Equilibrium,
    reference: &Equilibrium,
) -> f64 {
    assert_eq!(
        eq.status,
        reference.status,
        "{}: {eq:?} vs {reference:?}",
        m.name()
    );
    if eq.status == EquilibriumStatus::Converged {
        for e in [eq, reference] {
            assert!(e.residual.abs() <= tolerance(m, e), "{}: {e:?}", m.name());
        }
    }
    let tol = tolerance(m, eq).max(tolerance(m, reference));
    let x = s[0] - eq.tendon_length;
    let (_, dr) = m.equilibrium_residual(x, s[0], s[1], s[2]);
    let allowed = 2.0 * tol / dr.abs() + 8.0 * f64::EPSILON * s[0];
    let dx = (eq.tendon_length - reference.tendon_length).abs();
    assert!(
        dx <= allowed,
        "{}: tendon lengths differ by {dx:e} m > {allowed:e}: {eq:?} vs {reference:?}",
        m.name()
    );
    (eq.fiber.fiber_length - reference.fiber.fiber_length).abs() / reference.fiber.fiber_length
}

/// A warm solve meets the tolerance and agrees with the cold one (see the module docs).
fn check_warm(m: &Musculotendon, s: [f64; 3], warm: &Equilibrium, cold: &Equilibrium) {
    check_same_root(m, s, warm, cold);
}

/// Largest differences of the batch from the per-muscle functions.
#[derive(Debug, Default)]
struct Agreement {
    /// max |ΔF|/|F| of rigid-tendon forces, affine maps and maximum tensions.
    force: f64,
    /// max |Δlᴹ|/lᴹ of equilibria.
    fiber_length: f64,
    /// Equilibria whose residual-evaluation counts differ (by one).
    iteration_mismatches: usize,
}

impl Agreement {
    /// A rigid-tendon quantity (N): |ΔF| ≤ 1e−12·|F| + 1e−14·F₀.
    fn rigid(&mut self, m: &Musculotendon, batch: f64, scalar: f64, what: &str) {
        let f0 = m.parameters().max_isometric_force;
        let d = (batch - scalar).abs();
        assert!(
            d <= 1e-12 * scalar.abs() + 1e-14 * f0,
            "{} {what}: batch {batch} vs per muscle {scalar}",
            m.name()
        );
        if scalar.abs() > 1e-6 * f0 {
            self.force = self.force.max(d / scalar.abs());
        }
    }

    /// An equilibrium (see the module docs).
    fn equilibrium(
        &mut self,
        m: &Musculotendon,
        s: [f64; 3],
        batch: &Equilibrium,
        scalar: &Equilibrium,
    ) {
        let rel = check_same_root(m, s, batch, scalar);
        self.fiber_length = self.fiber_length.max(rel);
        assert!(
            batch.iterations.abs_diff(scalar.iterations) <= 1,
            "{}: {batch:?} vs {scalar:?}",
            m.name()
        );
        if batch.iterations != scalar.iterations {
            self.iteration_mismatches += 1;
        }
        // the batch's residual and tendon force are the per-muscle ones at its fibre length
        let x = s[0] - batch.tendon_length;
        let (r, dr) = m.equilibrium_residual(x, s[0], s[1], s[2]);
        let f0 = m.parameters().max_isometric_force;
        let ft = batch.tendon_force / f0;
        // x recovered from the tendon length carries an ulp of l_MT, and De Groote's
        // f_V = d1·ln(t + √(t² + 1)) + d4 loses (|t| + √(t² + 1))/(t + √(t² + 1)) ulp to
        // cancellation when lengthening fast (t ≪ −1)
        let velocity_rounding = match m.curves() {
            CurveFamily::DeGroote(c) => {
                let [d1, d2, d3, _] = c.velocity_coefficients;
                let t = d2 * batch.fiber.norm_fiber_velocity + d3;
                let root = t.hypot(1.0);
                4.0 * f64::EPSILON
                    * d1.abs()
                    * s[2]
                    * batch.fiber.active_force_length
                    * (t.abs() + root)
                    / (t + root)
            }
            _ => 0.0,
        };
        assert!(
            (batch.residual - r).abs()
                <= 1e-13 * ft.max(1.0) + 2.0 * f64::EPSILON * s[0] * dr.abs() + velocity_rounding,
            "{}: residual {} vs per muscle {r} at the batch's fibre length",
            m.name(),
            batch.residual
        );
        let lt = batch.tendon_length / m.parameters().tendon_slack_length;
        let ft_scalar = f0 * m.curves().tendon_force_length(lt);
        assert!(
            (batch.tendon_force - ft_scalar).abs() <= 1e-12 * ft_scalar.abs() + 1e-14 * f0,
            "{}: tendon force {} vs per muscle {ft_scalar}",
            m.name(),
            batch.tendon_force
        );
    }
}

/// Every batch output of `set` at `states` against the per-muscle functions, cold and warm
/// (from `previous`, solved by the batch at `previous_lengths`); returns the agreement and
/// the mean residual evaluations of the cold and warm batch solves.
fn compare_set(
    set: &MuscleSet,
    states: &[[f64; 3]],
    previous_lengths: &[f64],
) -> (Agreement, f64, f64) {
    let settings = EquilibriumSettings::default();
    let [lengths, speeds, activations] = columns(states);
    let n = set.len();
    let mut agreement = Agreement::default();
    let mut forces = vec![0.0; n];
    set.rigid_tendon_forces(&lengths, &speeds, &activations, &mut forces)
        .expect("rigid");
    let mut maps = vec![ForceAffine::default(); n];
    set.force_affines(&lengths, &speeds, &mut maps)
        .expect("affine");
    let mut tensions = vec![0.0; n];
    set.max_tensions(&lengths, &speeds, &mut tensions)
        .expect("max tension");
    let mut cold = vec![Equilibrium::default(); n];
    set.equilibria(&lengths, &speeds, &activations, &settings, &mut cold)
        .expect("equilibria");
    let mut warm = vec![Equilibrium::default(); n];
    set.equilibria(
        previous_lengths,
        &speeds,
        &activations,
        &settings,
        &mut warm,
    )
    .expect("previous step");
    set.equilibria_from(&lengths, &speeds, &activations, &settings, &mut warm)
        .expect("warm");
    let (mut cold_evaluations, mut warm_evaluations) = (0, 0);
    for (i, m) in set.muscles().iter().enumerate() {
        let [l, v, a] = states[i];
        agreement.rigid(
            m,
            forces[i],
            m.rigid_tendon_force(l, v, a).expect("rigid"),
            "force",
        );
        let map = m.force_affine(l, v).expect("affine");
        agreement.rigid(m, maps[i].gain, map.gain, "gain");
        agreement.rigid(m, maps[i].bias, map.bias, "bias");
        agreement.rigid(
            m,
            tensions[i],
            m.max_tension(l, v).expect("max tension"),
            "max tension",
        );
        agreement.equilibrium(
            m,
            states[i],
            &cold[i],
            &m.equilibrium(l, v, a).expect("equilibrium"),
        );
        // the per-muscle warm start from the same previous solution
        let previous = m
            .equilibrium(previous_lengths[i], v, a)
            .expect("previous per muscle");
        let guess = (l - previous.tendon_length).hypot(m.fiber_width());
        let scalar_warm = m
            .equilibrium_from(l, v, a, guess, &settings)
            .expect("warm per muscle");
        agreement.equilibrium(m, states[i], &warm[i], &scalar_warm);
        check_warm(m, states[i], &warm[i], &cold[i]);
        cold_evaluations += cold[i].iterations;
        warm_evaluations += warm[i].iterations;
    }
    // a default buffer is a cold start
    let mut fresh = vec![Equilibrium::default(); n];
    set.equilibria_from(&lengths, &speeds, &activations, &settings, &mut fresh)
        .expect("cold through the warm API");
    assert_eq!(fresh, cold);
    (
        agreement,
        cold_evaluations as f64 / n as f64,
        warm_evaluations as f64 / n as f64,
    )
}

#[test]
fn batch_agrees_with_per_muscle_on_the_bench_sample() {
    for (label, curves) in families() {
        let (muscles, states) = bench_sample(&curves);
        let set = MuscleSet::new(muscles);
        // warm start from the previous 10 ms step (l_MT − v_MT·0.01 s), as in the bench
        let previous_lengths: Vec<f64> = states.iter().map(|s| s[0] - 0.01 * s[1]).collect();
        let (agreement, cold_mean, warm_mean) = compare_set(&set, &states, &previous_lengths);
        eprintln!(
            "{label}: residual evaluations per equilibrium, cold {cold_mean:.3}, warm \
             {warm_mean:.3}; batch vs per muscle: {agreement:?}"
        );
        assert!(set.muscles().iter().zip(&states).all(|(m, s)| {
            m.equilibrium(s[0], s[1], s[2]).expect("solved").status == EquilibriumStatus::Converged
        }));
        if label != "degroote" {
            // per-muscle functions: identical
            assert_eq!(agreement.force, 0.0);
            assert_eq!(agreement.fiber_length, 0.0);
        }
        // from the previous step's solution (up to 1 mm away, up to 5 % tendon strain on
        // the shortest tendons) the warm start saves at least one evaluation on average
        assert!(
            warm_mean <= cold_mean - 1.0,
            "{label}: {warm_mean} vs {cold_mean}"
        );
    }
}

// a set mixing the three families and both De Groote constant sets, in an order that
// leaves groups of lanes with mixed curves and non-consecutive muscles, 103 muscles (a
// partial last group)
#[test]
fn mixed_sets_agree_with_per_muscle() {
    let (degroote, states) = bench_sample(&CurveFamily::default());
    let (paper, _) = bench_sample(&CurveFamily::DeGroote(DeGrooteCurves::paper()));
    let (thelen, _) = bench_sample(&CurveFamily::Thelen(ThelenCurves::default()));
    let (millard, _) = bench_sample(&CurveFamily::Millard(MillardCurves::default()));
    let mut muscles = Vec::new();
    let mut mixed_states = Vec::new();
    for i in 0..103 {
        let k = (i * 7) % 1000;
        let m = match i % 11 {
            0 | 5 => thelen[k].clone(),
            3 => millard[k].clone(),
            4 | 8 => paper[k].clone(),
            _ => degroote[k].clone(),
        };
        muscles.push(
            m.with_fiber_damping(if i % 3 == 0 { 0.1 } else { 0.0 })
                .expect("valid"),
        );
        mixed_states.push(states[k]);
    }
    let set = MuscleSet::new(muscles);
    let previous_lengths: Vec<f64> = mixed_states.iter().map(|s| s[0] - 0.01 * s[1]).collect();
    let (agreement, cold, warm) = compare_set(&set, &mixed_states, &previous_lengths);
    eprintln!("mixed set: cold {cold:.3}, warm {warm:.3}; {agreement:?}");
    // every De Groote state is a different muscle of the sample: the kernels ran
    assert!(agreement.force > 0.0);
}

// the per-muscle solver's robustness sweep (`sweep_always_solves` in equilibrium.rs) through
// the batch: De Groote muscles at pennation 0 and 0.5 rad with damping, musculotendon
// lengths from just above lₛᵀ to lₛᵀ + 5l₀ᴹ, speeds ±10 m/s, activations 0 … 1; all three
// outcomes occur and every one agrees with the per-muscle solver
#[test]
fn sweep_agrees_with_per_muscle() {
    for curves in [DeGrooteCurves::opensim(), DeGrooteCurves::paper()] {
        let mut muscles = Vec::new();
        let mut states = Vec::new();
        for alpha in [0.0, 0.5] {
            let p = MuscleParameters {
                max_isometric_force: 1200.0,
                optimal_fiber_length: 0.08,
                tendon_slack_length: 0.3,
                pennation_angle_at_optimal: alpha,
                max_contraction_velocity: 10.0,
            };
            let m = Musculotendon::new("gastroc", p, CurveFamily::DeGroote(curves))
                .and_then(|m| m.with_fiber_damping(0.05))
                .expect("valid");
            for i in 0..=50 {
                let extra = if i > 40 {
                    0.032 * f64::from(i - 40)
                } else {
                    0.0
                };
                let lmt = 0.3 + 1e-4 + 0.004 * f64::from(i.min(40)) + extra;
                for v in [-10.0, -1.0, -0.3, 0.0, 0.2, 1.0, 10.0] {
                    for a in [0.0, 0.01, 0.5, 1.0] {
                        muscles.push(m.clone());
                        states.push([lmt, v, a]);
                    }
                }
            }
        }
        let set = MuscleSet::new(muscles);
        // warm start from the state 1 mm longer
        let previous_lengths: Vec<f64> = states.iter().map(|s| s[0] + 1e-3).collect();
        let (agreement, cold, warm) = compare_set(&set, &states, &previous_lengths);
        eprintln!("sweep: cold {cold:.3}, warm {warm:.3}; {agreement:?}");
        let settings = EquilibriumSettings::default();
        let [lengths, speeds, activations] = columns(&states);
        let mut solved = vec![Equilibrium::default(); set.len()];
        set.equilibria(&lengths, &speeds, &activations, &settings, &mut solved)
            .expect("solved");
        let mut counts = [0_usize; 3];
        for eq in &solved {
            counts[eq.status as usize] += 1;
        }
        assert!(counts.iter().all(|&c| c > 0), "{counts:?}");
    }
}

#[test]
fn batch_matches_opensim_on_gait2392() {
    let muscles: HashMap<String, common::Gait2392Muscle> = gait2392()
        .into_iter()
        .map(|m| (m.name.clone(), m))
        .collect();
    let settings = EquilibriumSettings::default();
    for (file, family) in [
        ("gait2392_degroote_equilibrium.csv", "degroote"),
        ("gait2392_thelen_equilibrium.csv", "thelen"),
        ("gait2392_millard_equilibrium.csv", "millard"),
    ] {
        let table = rows(file);
        let set = MuscleSet::new(
            table
                .iter()
                .map(|r| {
                    let g = &muscles[&r[0]];
                    match family {
                        "degroote" => g.degroote_muscle(),
                        "thelen" => g.thelen_muscle(),
                        _ => g.millard_muscle(),
                    }
                })
                .collect(),
        );
        let col = |k: usize| -> Vec<f64> { table.iter().map(|r| num(&r[k])).collect() };
        let (activations, lengths, speeds) = (col(2), col(3), col(4));
        let (lm_os, ft_os) = (col(5), col(6));
        let n = set.len();
        assert_eq!(n, 552);
        let mut cold = vec![Equilibrium::default(); n];
        set.equilibria(&lengths, &speeds, &activations, &settings, &mut cold)
            .unwrap_or_else(|e| panic!("{e}"));
        // warm start from the solution of another activation of the same muscle and pose
        // (the fixture lists the activations of a pose in blocks of 184 rows)
        let mut warm: Vec<Equilibrium> = (0..n).map(|i| cold[(i + 92) % n]).collect();
        set.equilibria_from(&lengths, &speeds, &activations, &settings, &mut warm)
            .unwrap_or_else(|e| panic!("{e}"));
        let mut guessed = 0;
        for (i, m) in set.muscles().iter().enumerate() {
            let (l, v, a) = (lengths[i], speeds[i], activations[i]);
            check_same_root(
                m,
                [l, v, a],
                &cold[i],
                &m.equilibrium(l, v, a).expect("per muscle"),
            );
            if table[(i + 92) % n][0] == table[i][0] {
                guessed += 1;
            }
            let f0 = m.parameters().max_isometric_force;
            for (how, eq) in [("cold", &cold[i]), ("warm", &warm[i])] {
                assert_eq!(eq.status, EquilibriumStatus::Converged, "{file} {how} {i}");
                assert!(
                    (eq.fiber.fiber_length - lm_os[i]).abs() <= 1e-6 * lm_os[i],
                    "{file} {how} {}: fibre length {} vs OpenSim {}",
                    m.name(),
                    eq.fiber.fiber_length,
                    lm_os[i]
                );
                assert!(
                    (eq.tendon_force - ft_os[i]).abs() <= 1e-6 * ft_os[i].abs() + 1e-8 * f0,
                    "{file} {how} {}: tendon force {} vs OpenSim {}",
                    m.name(),
                    eq.tendon_force,
                    ft_os[i]
                );
            }
            check_warm(m, [l, v, a], &warm[i], &cold[i]);
        }
        // the warm starts were guesses for the same muscle (another activation)
        assert_eq!(guessed, n, "{file}: fixture row order changed");
    }
}

#[test]
fn batch_errors_name_the_muscle_the_slice_and_the_residual() {
    let p = MuscleParameters::default();
    let set = MuscleSet::from_specs(["vas_lat_r", "vas_med_r"].map(|name| {
        Musculotendon::new(name, p, CurveFamily::default())
            .expect("valid")
            .spec()
            .clone()
    }))
    .expect("valid specs");
    let settings = EquilibriumSettings::default();
    let mut out = vec![Equilibrium::default(); 2];
    let mut forces = [0.0; 2];
    // NaN state of the second muscle: its name and the quantity
    let err = set
        .equilibria(&[0.3, f64::NAN], &[0.0; 2], &[0.5; 2], &settings, &mut out)
        .unwrap_err();
    assert!(
        matches!(&err, MuscleError::NonFinite { muscle, quantity: "musculotendon_length", .. }
            if muscle == "vas_med_r"),
        "{err:?}"
    );
    // the first muscle's output was written
    assert_eq!(out[0].status, EquilibriumStatus::Converged);
    let err = set
        .rigid_tendon_forces(&[0.3, 0.3], &[0.0, 0.0], &[0.5, f64::INFINITY], &mut forces)
        .unwrap_err();
    assert!(
        matches!(&err, MuscleError::NonFinite { muscle, quantity: "activation", .. }
            if muscle == "vas_med_r"),
        "{err:?}"
    );
    // tendon slack length (0.2 m) longer than the musculotendon
    assert!(matches!(
        set.max_tensions(&[0.3, 0.15], &[0.0; 2], &mut forces),
        Err(MuscleError::TendonSlackTooLong { ref muscle, .. }) if muscle == "vas_med_r"
    ));
    // slices of the wrong length
    let err = set
        .rigid_tendon_forces(&[0.3], &[0.0; 2], &[0.5; 2], &mut forces)
        .unwrap_err();
    assert_eq!(
        err,
        MuscleError::BatchLength {
            quantity: "musculotendon_lengths",
            expected: 2,
            got: 1
        }
    );
    assert!(err.to_string().contains("musculotendon_lengths"), "{err}");
    assert!(matches!(
        set.equilibria(&[0.3; 2], &[0.0; 2], &[0.5; 2], &settings, &mut out[..1]),
        Err(MuscleError::BatchLength {
            quantity: "outputs",
            ..
        })
    ));
    // iteration cap: an error with the residual, never a guess, cold and warm
    let capped = EquilibriumSettings {
        force_tolerance: 1e-14,
        max_iterations: 1,
    };
    let mut previous = vec![Equilibrium::default(); 2];
    set.equilibria(&[0.31; 2], &[0.0; 2], &[0.7; 2], &settings, &mut previous)
        .expect("solved");
    for warm in [false, true] {
        let mut states = previous.clone();
        let result = if warm {
            set.equilibria_from(&[0.312; 2], &[0.0; 2], &[0.7; 2], &capped, &mut states)
        } else {
            set.equilibria(&[0.312; 2], &[0.0; 2], &[0.7; 2], &capped, &mut states)
        };
        match result {
            Err(MuscleError::NoConvergence {
                muscle, residual, ..
            }) => {
                assert_eq!(muscle, "vas_lat_r");
                assert!(residual.is_finite() && residual.abs() > 1e-14, "{residual}");
            }
            other => panic!("unexpected {other:?}"),
        }
    }
    // rigid muscles in a set: the tendon model does not change the rigid-tendon functions
    let rigid = MuscleSet::new(
        set.muscles()
            .iter()
            .cloned()
            .map(|m| m.with_tendon(TendonCompliance::Rigid))
            .collect(),
    );
    rigid
        .rigid_tendon_forces(&[0.3; 2], &[0.0; 2], &[0.5; 2], &mut forces)
        .expect("rigid");
    assert!((forces[1] - 1000.0 * (0.5 + 0.018_228_8)).abs() < 1e-3);
    assert!(MuscleSet::default().is_empty());
}

// a set serialises as its list of muscles, and deserialising rebuilds the columns of the
// lane kernels: the same forces as the original set, bit for bit
#[test]
fn serde_round_trip_rebuilds_the_columns() {
    let (muscles, states) = bench_sample(&CurveFamily::default());
    let set = MuscleSet::new(muscles[..10].to_vec());
    let json = serde_json::to_string(&set).expect("serialise");
    assert!(json.starts_with('['), "{}", &json[..40]);
    let back: MuscleSet = serde_json::from_str(&json).expect("deserialise");
    assert_eq!(back, set);
    let [lengths, speeds, activations] = columns(&states[..10]);
    let (mut a, mut b) = (vec![0.0; 10], vec![0.0; 10]);
    set.rigid_tendon_forces(&lengths, &speeds, &activations, &mut a)
        .expect("original");
    back.rigid_tendon_forces(&lengths, &speeds, &activations, &mut b)
        .expect("round trip");
    assert_eq!(a, b);
}
