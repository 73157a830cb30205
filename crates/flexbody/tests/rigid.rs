//! Rigid planar mechanisms against closed forms: large-amplitude pendulum period, energy
//! conservation, driven inverse dynamics, slider-crank kinematics and power balance, bad input.
#![allow(clippy::print_stderr)]

use flexbody::{
    Body, Constraint, ConstraintKind, FlexError, GeneralizedAlpha, Marker, Model, ModelDescription,
    RigidBody, TimeFunction, consistent_state, simulate,
};

fn rod(name: &str, mass: f64, length: f64, position: [f64; 2], angle: f64) -> Body {
    Body::Rigid(RigidBody {
        name: name.into(),
        mass,
        inertia: mass * length * length / 12.0,
        position,
        angle,
        velocity: [0.0, 0.0],
        angular_velocity: 0.0,
    })
}

fn pendulum() -> ModelDescription {
    ModelDescription {
        bodies: vec![rod("rod", 1.0, 1.0, [0.5, 0.0], 0.0)],
        constraints: vec![Constraint {
            name: "pivot".into(),
            kind: ConstraintKind::Revolute {
                a: Marker::ground(0.0, 0.0),
                b: Marker::local(0, -0.5, 0.0),
            },
        }],
        forces: vec![],
        gravity: [0.0, -9.81],
    }
}

/// Complete elliptic integral K(k) by the arithmetic–geometric mean.
fn ellip_k(k: f64) -> f64 {
    let (mut a, mut b) = (1.0, (1.0 - k * k).sqrt());
    for _ in 0..30 {
        (a, b) = (0.5 * (a + b), (a * b).sqrt());
    }
    std::f64::consts::PI / (2.0 * a)
}

/// Time of the first return of ω to zero (half period), interpolated linearly.
fn half_period(h: f64) -> f64 {
    let model = Model::new(pendulum()).unwrap();
    let (q, v) = model.initial_state();
    let s0 = consistent_state(&model, &q, &v, 0.0).unwrap();
    let sol = simulate(&model, &GeneralizedAlpha::new(h, 1.0), &s0, 1.2).unwrap();
    let w: Vec<(f64, f64)> = sol.samples.iter().map(|s| (s.t, s.v[2])).collect();
    for p in w.windows(2).skip(5) {
        if p[0].1 < 0.0 && p[1].1 >= 0.0 {
            return p[0].0 + (p[1].0 - p[0].0) * (-p[0].1) / (p[1].1 - p[0].1);
        }
    }
    panic!("no turning point");
}

/// Released horizontal (amplitude 90°): T = 4K(sin 45°)/ω₀ with ω₀² = m g d / (J + m d²).
/// Generalized-α is second order, so the period error must drop ~4× when h halves.
#[test]
fn pendulum_period_matches_elliptic_integral() {
    let omega0 = (9.81 * 0.5 / (1.0 / 12.0 + 0.25_f64)).sqrt();
    let exact = 4.0 * ellip_k(std::f64::consts::FRAC_1_SQRT_2) / omega0;
    let e1 = (2.0 * half_period(1e-3) / exact - 1.0).abs();
    let e2 = (2.0 * half_period(5e-4) / exact - 1.0).abs();
    eprintln!("period {exact} s: rel err h=1e-3 {e1:e}, h=5e-4 {e2:e}");
    assert!(e2 < 2e-6, "{e2:e}");
    // second order (interpolation of the turning time is also O(h²))
    assert!(e1 / e2 > 3.0, "order: {e1:e} / {e2:e}");
}

/// ρ∞ = 0.95 (ρ∞ = 1 is only weakly stable in index-3 form): energy stays constant to integrator accuracy and the
/// index-3 position constraints hold to the Newton tolerance.
#[test]
fn pendulum_conserves_energy_and_constraints() {
    let model = Model::new(pendulum()).unwrap();
    let (q, v) = model.initial_state();
    let s0 = consistent_state(&model, &q, &v, 0.0).unwrap();
    let sol = simulate(&model, &GeneralizedAlpha::new(1e-3, 0.95), &s0, 5.0).unwrap();
    let e0 = sol.samples[0].energy.total();
    let scale = 9.81 * 0.5; // m g d
    let drift = sol
        .samples
        .iter()
        .map(|s| (s.energy.total() - e0).abs())
        .fold(0.0, f64::max)
        / scale;
    let cmax = sol.max_residuals().0;
    eprintln!(
        "energy drift {drift:e} (rel. m g d), max |C| {cmax:e}, stats {:?}",
        sol.stats
    );
    assert!(drift < 1e-4, "{drift:e}");
    assert!(cmax < 1e-11, "{cmax:e}");
}

/// Inverse dynamics: a rod driven at constant rate about a ground pivot needs the torque
/// τ = m g d cos θ (J θ̈ = 0); the driver's multiplier gives τ = −λ.
#[test]
fn driven_rod_torque_is_gravity_moment() {
    let mut d = pendulum();
    d.constraints.push(Constraint {
        name: "motor".into(),
        kind: ConstraintKind::AngleDriver {
            a: Marker::ground(0.0, 0.0),
            b: Marker::local(0, 0.0, 0.0),
            function: TimeFunction::Linear {
                slope: 2.0,
                offset: 0.0,
            },
        },
    });
    let model = Model::new(d).unwrap();
    let (q, v) = model.initial_state();
    let s0 = consistent_state(&model, &q, &v, 0.0).unwrap();
    let sol = simulate(&model, &GeneralizedAlpha::new(1e-3, 0.8), &s0, 2.0).unwrap();
    // the index-3 start has a λ transient of O(h) that ρ∞ < 1 damps within ~0.1 s
    for s in sol.samples.iter().filter(|s| s.t >= 0.1) {
        let tau = -s.lambda[2];
        let exact = 1.0 * 9.81 * 0.5 * s.q[2].cos();
        assert!((tau - exact).abs() < 1e-7, "t {}: {tau} vs {exact}", s.t);
    }
}

fn slider_crank(omega: f64) -> ModelDescription {
    let (r, l) = (0.1, 0.3);
    let xs = r + l;
    ModelDescription {
        bodies: vec![
            rod("crank", 0.5, r, [r / 2.0, 0.0], 0.0),
            rod("rod", 1.0, l, [r + l / 2.0, 0.0], 0.0),
            Body::Rigid(RigidBody {
                name: "slider".into(),
                mass: 2.0,
                inertia: 0.01,
                position: [xs, 0.0],
                angle: 0.0,
                velocity: [0.0; 2],
                angular_velocity: 0.0,
            }),
        ],
        constraints: vec![
            Constraint {
                name: "O".into(),
                kind: ConstraintKind::Revolute {
                    a: Marker::ground(0.0, 0.0),
                    b: Marker::local(0, -r / 2.0, 0.0),
                },
            },
            Constraint {
                name: "A".into(),
                kind: ConstraintKind::Revolute {
                    a: Marker::local(0, r / 2.0, 0.0),
                    b: Marker::local(1, -l / 2.0, 0.0),
                },
            },
            Constraint {
                name: "B".into(),
                kind: ConstraintKind::Revolute {
                    a: Marker::local(1, l / 2.0, 0.0),
                    b: Marker::local(2, 0.0, 0.0),
                },
            },
            Constraint {
                name: "guide".into(),
                kind: ConstraintKind::Prismatic {
                    a: Marker::ground(0.0, 0.0),
                    b: Marker::local(2, 0.0, 0.0),
                    axis: [1.0, 0.0],
                    angle: 0.0,
                },
            },
            Constraint {
                name: "motor".into(),
                kind: ConstraintKind::AngleDriver {
                    a: Marker::ground(0.0, 0.0),
                    b: Marker::local(0, 0.0, 0.0),
                    function: TimeFunction::Linear {
                        slope: omega,
                        offset: 0.0,
                    },
                },
            },
        ],
        forces: vec![],
        gravity: [0.0, 0.0],
    }
}

/// Slider position x = r cos θ + √(l² − r² sin²θ) to 1e-10 m (index-3: constraints exact),
/// and the power balance ∫ τ ω dt = ΔT (the driver does all the work).
#[test]
fn slider_crank_kinematics_and_power_balance() {
    let omega = 10.0;
    let model = Model::new(slider_crank(omega)).unwrap();
    let (q, v) = model.initial_state();
    let s0 = consistent_state(&model, &q, &v, 0.0).unwrap();
    let sol = simulate(&model, &GeneralizedAlpha::new(2e-4, 0.9), &s0, 0.5).unwrap();
    let (r, l) = (0.1_f64, 0.3_f64);
    let mut work = 0.0;
    let mut tmax: f64 = 0.0;
    for (k, s) in sol.samples.iter().enumerate() {
        let th = s.q[2];
        assert!((th - omega * s.t).abs() < 1e-10);
        let x = r * th.cos() + (l * l - (r * th.sin()).powi(2)).sqrt();
        assert!((s.q[6] - x).abs() < 1e-10, "t {}: {} vs {x}", s.t, s.q[6]);
        if k > 0 {
            let p = &sol.samples[k - 1];
            work += 0.5 * (s.t - p.t) * (-s.lambda[8] * s.v[2] - p.lambda[8] * p.v[2]);
        }
        tmax = tmax.max(s.energy.kinetic);
    }
    let last = sol.samples.last().unwrap();
    let dt = last.energy.kinetic - sol.samples[0].energy.kinetic;
    eprintln!("work {work} J, ΔT {dt} J, max T {tmax} J");
    assert!((work - dt).abs() < 1e-4 * tmax, "{work} vs {dt}");
}

/// Description survives a JSON round trip unchanged.
#[test]
fn description_serde_round_trip() {
    let d = slider_crank(3.0);
    let s = serde_json::to_string(&d).unwrap();
    let back: ModelDescription = serde_json::from_str(&s).unwrap();
    assert_eq!(d, back);
}

/// Bad input: a duplicated pivot is reported as redundant with its name and the rank;
/// non-physical masses are named.
#[test]
fn bad_input_is_reported() {
    let mut d = pendulum();
    d.constraints.push(Constraint {
        name: "pivot again".into(),
        kind: ConstraintKind::Revolute {
            a: Marker::ground(0.0, 0.0),
            b: Marker::local(0, -0.5, 0.0),
        },
    });
    let model = Model::new(d).unwrap();
    let (q, v) = model.initial_state();
    match consistent_state(&model, &q, &v, 0.0) {
        Err(FlexError::RedundantConstraints {
            constraint,
            rank,
            rows,
            ..
        }) => {
            assert_eq!((constraint.as_str(), rank, rows), ("pivot again", 2, 4));
        }
        other => panic!("{other:?}"),
    }
    let mut d = pendulum();
    if let Body::Rigid(b) = &mut d.bodies[0] {
        b.mass = 0.0;
    }
    let e = Model::new(d).unwrap_err();
    assert!(
        e.to_string().contains("rod") && e.to_string().contains("mass"),
        "{e}"
    );
    let mut d = pendulum();
    d.constraints[0].kind = ConstraintKind::Revolute {
        a: Marker::ground(0.0, 0.0),
        b: Marker::local(3, 0.0, 0.0),
    };
    assert!(matches!(
        Model::new(d),
        Err(FlexError::IndexOutOfRange { .. })
    ));
}
