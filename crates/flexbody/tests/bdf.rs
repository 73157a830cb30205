//! The BDF scheme on a closed form (large-amplitude pendulum: the half period from the complete
//! elliptic integral), its tolerance proportionality, and its typed errors.
#![allow(clippy::print_stderr)]

use flexbody::{
    Bdf, Body, Constraint, ConstraintKind, FlexError, Marker, Model, ModelDescription, RigidBody,
    State, consistent_state, simulate,
};

/// A 1 kg, 1 m rod pinned at one end, released horizontally.
fn pendulum() -> (Model, State) {
    let model = Model::new(ModelDescription {
        bodies: vec![Body::Rigid(RigidBody {
            name: "rod".into(),
            mass: 1.0,
            inertia: 1.0 / 12.0,
            position: [0.5, 0.0],
            angle: 0.0,
            velocity: [0.0, 0.0],
            angular_velocity: 0.0,
        })],
        constraints: vec![Constraint {
            name: "pivot".into(),
            kind: ConstraintKind::Revolute {
                a: Marker::ground(0.0, 0.0),
                b: Marker::local(0, -0.5, 0.0),
            },
        }],
        forces: vec![],
        gravity: [0.0, -9.81],
    })
    .unwrap();
    let (q, v) = model.initial_state();
    let s0 = consistent_state(&model, &q, &v, 0.0).unwrap();
    (model, s0)
}

/// Complete elliptic integral K(k) by the arithmetic–geometric mean.
fn ellip_k(k: f64) -> f64 {
    let (mut a, mut b) = (1.0, (1.0 - k * k).sqrt());
    for _ in 0..30 {
        (a, b) = (0.5 * (a + b), (a * b).sqrt());
    }
    std::f64::consts::PI / (2.0 * a)
}

/// At the exact half period T/2 = 2K(sin 45°)/ω₀ the rod is horizontal on the other side
/// (θ = −π) at rest; near it ω ≈ θ̈ δt with |θ̈| = 14.715 rad/s², so |ω(T/2)|/14.715 is the
/// timing error. The global error must follow the tolerance (≈ proportional: 100× tighter
/// tolerance, ≥ 20× smaller error), energy and both constraint levels hold.
#[test]
fn pendulum_half_period_matches_elliptic_integral() {
    let (model, s0) = pendulum();
    let omega0 = (9.81 * 0.5 / (1.0 / 12.0 + 0.25_f64)).sqrt();
    let half = 2.0 * ellip_k(std::f64::consts::FRAC_1_SQRT_2) / omega0;
    let mut errs = Vec::new();
    for tol in [1e-7, 1e-9] {
        let sol = simulate(&model, &Bdf::new(tol, tol), &s0, half).unwrap();
        let last = sol.samples.last().unwrap();
        let angle_err = (last.q[2] + std::f64::consts::PI).abs();
        let timing = last.v[2].abs() / 14.715;
        let e0 = sol.samples[0].energy.total();
        let drift = sol
            .samples
            .iter()
            .map(|s| (s.energy.total() - e0).abs())
            .fold(0.0, f64::max);
        eprintln!(
            "tol {tol:e}: {:?}; theta+pi {angle_err:e}, timing {timing:e} s, energy drift {drift:e} J",
            sol.stats
        );
        assert!(timing < 1e3 * tol, "timing {timing:e}");
        assert!(drift < 1e3 * tol * 4.905, "energy {drift:e}");
        // both constraint levels are equations of the GGL form, met at every step to the
        // Newton accuracy: a fraction of the weight rtol·|y| + atol of the increments, with
        // |v| ≤ ω_max = √(2 m g d / (J + m d²)) = 5.42 rad/s
        let (pos, vel) = sol.max_residuals();
        eprintln!("max |C| {pos:e} m, max |C_q v| {vel:e} m/s");
        assert!(
            pos < tol && vel < 10.0 * tol * (1.0 + 5.42),
            "{pos:e} {vel:e}"
        );
        errs.push(timing.max(angle_err));
    }
    assert!(errs[0] / errs[1] > 20.0, "{errs:?}");
}

#[test]
fn bad_settings_and_failures_are_typed() {
    let (model, s0) = pendulum();
    let bad = Bdf {
        max_order: 6,
        ..Bdf::default()
    };
    assert!(matches!(
        simulate(&model, &bad, &s0, 1.0),
        Err(FlexError::InvalidSetting {
            name: "max_order",
            ..
        })
    ));
    let bad = Bdf::new(-1.0, 1e-8);
    assert!(matches!(
        simulate(&model, &bad, &s0, 1.0),
        Err(FlexError::InvalidSetting {
            name: "rel_tol",
            ..
        })
    ));
    // step budget
    let few = Bdf {
        max_steps: 5,
        ..Bdf::default()
    };
    match simulate(&model, &few, &s0, 1.0) {
        Err(FlexError::StepLimit { time, steps, .. }) => {
            assert_eq!(steps, 5);
            assert!(time > 0.0 && time < 1.0);
        }
        other => panic!("{other:?}"),
    }
    // a first step so large that Newton does not converge and may not be cut
    let coarse = Bdf {
        initial_step: Some(0.2),
        min_step: 0.1,
        ..Bdf::new(1e-10, 1e-10)
    };
    match simulate(&model, &coarse, &s0, 1.0) {
        Err(FlexError::NewtonFailure { time, step, .. }) => {
            assert_eq!(time, 0.0);
            assert_eq!(step, 0.2);
        }
        other => panic!("{other:?}"),
    }
    // Newton converges but the error test needs a step below the minimum: underflow at t = 0
    let coarse = Bdf {
        initial_step: Some(0.02),
        min_step: 0.015,
        ..Bdf::new(1e-10, 1e-10)
    };
    match simulate(&model, &coarse, &s0, 1.0) {
        Err(FlexError::StepSizeUnderflow { time, min_step, .. }) => {
            assert_eq!(time, 0.0);
            assert_eq!(min_step, 0.015);
        }
        other => panic!("{other:?}"),
    }
}

/// Output times: one run sampled on a grid by the BDF interpolant (DASSL's DDATRP) agrees
/// with separate runs that land on each grid time, to the tolerance level (both carry a
/// global error of ~10 tol; the interpolant's own error is of the local-error order), and
/// the samples are exactly at the requested times. Unordered or out-of-range times are
/// typed errors.
#[test]
fn output_times_interpolate_between_steps() {
    let (model, s0) = pendulum();
    let tol = 1e-9;
    let times: Vec<f64> = (1..=8).map(|k| 0.1 * k as f64).collect();
    let grid = Bdf {
        output_times: times.clone(),
        ..Bdf::new(tol, tol)
    };
    let sol = simulate(&model, &grid, &s0, 0.8).unwrap();
    assert_eq!(sol.samples.len(), times.len() + 1);
    let mut worst: f64 = 0.0;
    for (s, &t) in sol.samples[1..].iter().zip(&times) {
        assert_eq!(s.t, t);
        let direct = simulate(&model, &Bdf::new(tol, tol), &s0, t).unwrap();
        let d = direct.samples.last().unwrap();
        let err = (s.q[2] - d.q[2]).abs().max((s.v[2] - d.v[2]).abs() / 5.42);
        worst = worst.max(err);
        // interpolated positions meet the constraint to the interpolation accuracy
        assert!(s.position_residual < 1e3 * tol, "{:e}", s.position_residual);
    }
    eprintln!("interpolated vs landed: max {worst:e} (angle rad, rate / 5.42 rad/s)");
    assert!(worst < 1e2 * tol, "{worst:e}");
    for bad in [vec![0.2, 0.1], vec![0.5, 0.9]] {
        let settings = Bdf {
            output_times: bad,
            ..Bdf::new(tol, tol)
        };
        assert!(matches!(
            simulate(&model, &settings, &s0, 0.8),
            Err(FlexError::InvalidSetting {
                name: "output_times",
                ..
            })
        ));
    }
}
