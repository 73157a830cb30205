//! Force elements against closed forms: linear and torsional (flexible-joint) spring–dampers
//! (damped free vibration), tyre–road contact (static deflection, bump geometry).
#![allow(clippy::print_stderr)]

use flexbody::{
    Body, Bump, Constraint, ConstraintKind, Force, ForceKind, GeneralizedAlpha, Marker, Model,
    ModelDescription, RigidBody, RoadProfile, TimeFunction, consistent_state, simulate,
};

fn block(y: f64) -> Body {
    Body::Rigid(RigidBody {
        name: "block".into(),
        mass: 2.0,
        inertia: 0.05,
        position: [0.0, y],
        angle: 0.0,
        velocity: [0.0, 0.0],
        angular_velocity: 0.0,
    })
}

/// x(t) = x₀ e^{−ζωt}(cos ω_d t + ζω/ω_d sin ω_d t) of an underdamped oscillator released at x₀.
fn damped(x0: f64, omega: f64, zeta: f64, t: f64) -> f64 {
    let wd = omega * (1.0 - zeta * zeta).sqrt();
    x0 * (-zeta * omega * t).exp() * ((wd * t).cos() + zeta * omega / wd * (wd * t).sin())
}

/// Block on a vertical spring–damper (k = 800 N/m, c = 8 N s/m, m = 2 kg) under gravity,
/// guided by a prismatic joint, released 10 mm above equilibrium: closed-form damped motion
/// within 1e-4·x₀ (generalized-α error ~ (ωh)² with ω = 20 rad/s, h = 2e-4 s).
#[test]
fn spring_damper_free_vibration() {
    let (k, c, m, l0) = (800.0, 8.0, 2.0, 0.5);
    let y_eq = -(l0 + m * 9.81 / k);
    let x0 = 0.01;
    let d = ModelDescription {
        bodies: vec![block(y_eq + x0)],
        constraints: vec![Constraint {
            name: "guide".into(),
            kind: ConstraintKind::Prismatic {
                a: Marker::ground(0.0, 0.0),
                b: Marker::local(0, 0.0, 0.0),
                axis: [0.0, 1.0],
                angle: 0.0,
            },
        }],
        forces: vec![Force {
            name: "suspension".into(),
            kind: ForceKind::SpringDamper {
                a: Marker::ground(0.0, 0.0),
                b: Marker::local(0, 0.0, 0.0),
                stiffness: k,
                damping: c,
                free_length: l0,
            },
        }],
        gravity: [0.0, -9.81],
    };
    let model = Model::new(d).unwrap();
    let (q, v) = model.initial_state();
    let s0 = consistent_state(&model, &q, &v, 0.0).unwrap();
    let sol = simulate(&model, &GeneralizedAlpha::new(2e-4, 0.9), &s0, 1.0).unwrap();
    let (omega, zeta) = ((k / m).sqrt(), c / (2.0 * (k * m).sqrt()));
    let err = sol
        .samples
        .iter()
        .map(|s| (s.q[1] - y_eq - damped(x0, omega, zeta, s.t)).abs())
        .fold(0.0, f64::max);
    eprintln!("spring-damper max error {err:e} m (x0 = {x0})");
    assert!(err < 1e-4 * x0, "{err:e}");
}

/// Flexible joint: a wheel pinned at its centre with a torsional spring–damper to ground
/// (k = 50 N m/rad, c = 0.1 N m s/rad, J = 0.05 kg m²), released at 0.1 rad.
#[test]
fn torsional_spring_damper_free_vibration() {
    let (k, c, j) = (50.0, 0.1, 0.05);
    let mut b = block(0.0);
    if let Body::Rigid(r) = &mut b {
        r.angle = 0.1;
    }
    let d = ModelDescription {
        bodies: vec![b],
        constraints: vec![Constraint {
            name: "pin".into(),
            kind: ConstraintKind::Revolute {
                a: Marker::ground(0.0, 0.0),
                b: Marker::local(0, 0.0, 0.0),
            },
        }],
        forces: vec![Force {
            name: "flexible joint".into(),
            kind: ForceKind::RotationalSpringDamper {
                a: Marker::ground(0.0, 0.0),
                b: Marker::local(0, 0.0, 0.0),
                stiffness: k,
                damping: c,
                angle: 0.0,
            },
        }],
        gravity: [0.0, -9.81],
    };
    let model = Model::new(d).unwrap();
    let (q, v) = model.initial_state();
    let s0 = consistent_state(&model, &q, &v, 0.0).unwrap();
    let sol = simulate(&model, &GeneralizedAlpha::new(2e-4, 0.9), &s0, 1.0).unwrap();
    let (omega, zeta) = ((k / j).sqrt(), c / (2.0 * (k * j).sqrt()));
    let err = sol
        .samples
        .iter()
        .map(|s| (s.q[2] - damped(0.1, omega, zeta, s.t)).abs())
        .fold(0.0, f64::max);
    eprintln!("torsional spring max error {err:e} rad");
    assert!(err < 1e-4 * 0.1, "{err:e}");
}

fn wheel_on_road(speed: f64, road: RoadProfile) -> ModelDescription {
    ModelDescription {
        bodies: vec![block(0.3)],
        constraints: vec![
            Constraint {
                name: "drive".into(),
                kind: ConstraintKind::PointDriver {
                    marker: Marker::local(0, 0.0, 0.0),
                    direction: [1.0, 0.0],
                    function: TimeFunction::Linear {
                        slope: speed,
                        offset: 0.0,
                    },
                },
            },
            Constraint {
                name: "no spin".into(),
                kind: ConstraintKind::CoordinateDriver {
                    body: 0,
                    coordinate: 2,
                    function: TimeFunction::Constant(0.0),
                },
            },
        ],
        forces: vec![Force {
            name: "tyre".into(),
            kind: ForceKind::TyreContact {
                wheel: Marker::local(0, 0.0, 0.0),
                radius: 0.3,
                stiffness: 5000.0,
                damping: 500.0,
                road,
            },
        }],
        gravity: [0.0, -9.81],
    }
}

/// Tyre at rest on a flat road settles at y = r − m g / k (ζ = 0.79, so 1 s is ample), and
/// a wheel driven at constant speed over a long, low cosine bump follows the road
/// quasi-statically (the damper acts on the penetration rate, which is ~0 when following):
/// |y − h(x) − (r − mg/k)| stays below 3e-6 m, the inertial offset m v² max|h″| / k = 1.2e-6 m
/// plus the transient it excites.
#[test]
fn tyre_static_deflection_and_bump() {
    let flat = RoadProfile {
        level: 0.0,
        bumps: vec![],
    };
    let model = Model::new(wheel_on_road(0.0, flat)).unwrap();
    let (q, v) = model.initial_state();
    let s0 = consistent_state(&model, &q, &v, 0.0).unwrap();
    let sol = simulate(&model, &GeneralizedAlpha::new(1e-3, 0.8), &s0, 1.5).unwrap();
    let y = sol.samples.last().unwrap().q[1];
    let exact = 0.3 - 2.0 * 9.81 / 5000.0;
    eprintln!("tyre static y {y} vs {exact}");
    assert!((y - exact).abs() < 1e-8, "{y} vs {exact}");

    let bump = Bump {
        start: 0.5,
        length: 4.0,
        height: 0.01,
    };
    let road = RoadProfile {
        level: 0.0,
        bumps: vec![bump],
    };
    let mut d = wheel_on_road(0.5, road.clone());
    if let Body::Rigid(r) = &mut d.bodies[0] {
        r.position[1] = exact;
    }
    let model = Model::new(d).unwrap();
    let (q, v) = model.initial_state();
    let s0 = consistent_state(&model, &q, &v, 0.0).unwrap();
    let sol = simulate(&model, &GeneralizedAlpha::new(1e-3, 0.8), &s0, 8.0).unwrap();
    let mut worst: f64 = 0.0;
    for s in &sol.samples {
        let (h, _) = road.height(s.q[0]);
        worst = worst.max((s.q[1] - h - exact).abs());
    }
    eprintln!("tyre over bump: worst deviation from quasi-static {worst:e} m");
    assert!(worst < 3e-6, "{worst:e}");
}
