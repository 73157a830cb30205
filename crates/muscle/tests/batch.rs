//! The batch API ([`MuscleSet`]) against the per-muscle functions and against OpenSim.
//!
//! * On the bench's 1000-muscle sample (same generator as `benches/muscle.rs`) and on the
//!   552 gait2392 states of each family, every batch output is bit-identical to the
//!   per-muscle function of the same muscle (the batch runs the same kernels): no tolerance.
//! * Warm-started equilibria (from another state's solution) solve the same problem: they
//!   meet the solver tolerance |r| ≤ 1e-10·max(1, f_T) and agree with the cold solve to
//!   2·tolerance/|dr/dx| in fibre length (the two roots bracket the exact one within
//!   tolerance/|dr/dx| each), and on gait2392 they pass the same OpenSim comparison as the
//!   cold solve (fixtures of `opensim_equilibrium.rs`: |Δlᴹ| ≤ 1e-6·lᴹ,
//!   |ΔF_T| ≤ 1e-6·|F_T| + 1e-8·F₀).
//! * Bad input: typed errors naming the muscle (NaN states), the slice (length mismatch),
//!   and the residual (iteration cap).

#![allow(clippy::print_stderr)]

mod common;

use common::{gait2392, num, rows};
use muscle::{
    CurveFamily, Equilibrium, EquilibriumSettings, EquilibriumStatus, ForceAffine, MillardCurves,
    MuscleError, MuscleParameters, MuscleSet, Musculotendon, TendonCompliance, ThelenCurves,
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

/// A warm solve meets the tolerance and agrees with the cold one (see the module docs).
fn check_warm(m: &Musculotendon, s: [f64; 3], warm: &Equilibrium, cold: &Equilibrium) {
    assert_eq!(warm.status, cold.status, "{}", m.name());
    if warm.status != EquilibriumStatus::Converged {
        return;
    }
    let f0 = m.parameters().max_isometric_force;
    let tol = 1e-10 * (warm.tendon_force / f0).max(1.0);
    assert!(warm.residual.abs() <= tol, "{}: {warm:?}", m.name());
    let x = s[0] - warm.tendon_length;
    let (_, dr) = m.equilibrium_residual(x, s[0], s[1], s[2]);
    let allowed = 2.0 * tol / dr.abs() + 4.0 * f64::EPSILON * s[0];
    let dx = (warm.tendon_length - cold.tendon_length).abs();
    assert!(
        dx <= allowed,
        "{}: warm and cold fibre lengths differ by {dx:e} m > {allowed:e}",
        m.name()
    );
}

#[test]
fn batch_equals_per_muscle_on_the_bench_sample() {
    let settings = EquilibriumSettings::default();
    for (label, curves) in families() {
        let (muscles, states) = bench_sample(&curves);
        let [lengths, speeds, activations] = columns(&states);
        let set = MuscleSet::new(muscles);
        let n = set.len();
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
        for (i, m) in set.muscles().iter().enumerate() {
            let [l, v, a] = states[i];
            assert_eq!(forces[i], m.rigid_tendon_force(l, v, a).expect("rigid"));
            assert_eq!(maps[i], m.force_affine(l, v).expect("affine"));
            assert_eq!(tensions[i], m.max_tension(l, v).expect("max tension"));
            assert_eq!(cold[i], m.equilibrium(l, v, a).expect("equilibrium"));
            assert_eq!(cold[i].status, EquilibriumStatus::Converged, "{label} {i}");
        }
        // warm start from the previous 10 ms step (l_MT − v_MT·0.01 s), as in the bench
        let previous_lengths: Vec<f64> = states.iter().map(|s| s[0] - 0.01 * s[1]).collect();
        let mut warm = vec![Equilibrium::default(); n];
        set.equilibria(
            &previous_lengths,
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
            check_warm(m, states[i], &warm[i], &cold[i]);
            cold_evaluations += cold[i].iterations;
            warm_evaluations += warm[i].iterations;
        }
        let (cold_mean, warm_mean) = (
            cold_evaluations as f64 / n as f64,
            warm_evaluations as f64 / n as f64,
        );
        eprintln!(
            "{label}: residual evaluations per equilibrium, cold {cold_mean:.3}, warm {warm_mean:.3}"
        );
        // from the previous step's solution (up to 1 mm away, up to 5 % tendon strain on
        // the shortest tendons) the warm start saves at least one evaluation on average
        assert!(
            warm_mean <= cold_mean - 1.0,
            "{label}: {warm_mean} vs {cold_mean}"
        );
        // a default buffer is a cold start
        let mut fresh = vec![Equilibrium::default(); n];
        set.equilibria_from(&lengths, &speeds, &activations, &settings, &mut fresh)
            .expect("cold through the warm API");
        assert_eq!(fresh, cold);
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
            assert_eq!(cold[i], m.equilibrium(l, v, a).expect("per muscle"));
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
