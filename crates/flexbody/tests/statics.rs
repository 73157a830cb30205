//! Static equilibrium of the system layer against closed forms: a clamped Timoshenko
//! cantilever under a tip load (δ = PL³/3EI + PL/κGA) and a mass on a spring.
#![allow(clippy::print_stderr)]

use flexbody::beam::{BeamSection, StraightBeam};
use flexbody::*;

fn cantilever(load: f64) -> ModelDescription {
    let section = BeamSection::circle(0.7e11, 0.33, 2700.0, 0.014);
    let beam = StraightBeam {
        length: 0.55,
        elements: 4,
        section,
    };
    ModelDescription {
        bodies: vec![Body::Flexible(FlexibleBody {
            name: "link".into(),
            beam,
            reference: ReferenceConditions::Clamped { node: 0 },
            reduction: Reduction::None,
            geometric_stiffening: false,
            stiffness_damping: 0.0,
            position: [0.0, 0.0],
            angle: 0.0,
            velocity: [0.0, 0.0],
            angular_velocity: 0.0,
        })],
        constraints: vec![Constraint {
            name: "clamp".into(),
            kind: ConstraintKind::Fixed {
                a: Marker::ground(0.0, 0.0),
                b: Marker::node(0, 0),
                angle: 0.0,
            },
        }],
        forces: vec![Force {
            name: "tip load".into(),
            kind: ForceKind::PointLoad {
                marker: Marker::node(0, 4),
                force: [0.0, -load],
            },
        }],
        gravity: [0.0, 0.0],
    }
}

/// Tip deflection of the 0.55 m target link (d = 14 mm, E = 0.7e11 Pa) under 1 N within
/// 1e-6 relative of PL³/3EI + PL/κGA: the interdependent-interpolation element is exact for
/// static nodal values, so only round-off remains. The clamp's λ is the reaction
/// (force P, moment P·L).
#[test]
fn cantilever_tip_deflection_closed_form() {
    let p = 1.0;
    let model = Model::new(cantilever(p)).unwrap();
    let (q, _) = model.initial_state();
    let eq = static_equilibrium(&model, &q, 0.0).unwrap();
    let s = BeamSection::circle(0.7e11, 0.33, 2700.0, 0.014);
    let l: f64 = 0.55;
    let exact = p * l.powi(3) / (3.0 * s.youngs_modulus * s.iz)
        + p * l / (s.shear_factor_y * s.shear_modulus * s.area);
    let tip = model.node_deformation(eq.q.as_slice(), 0, 4).unwrap().0.y;
    eprintln!("tip {tip:e} vs {exact:e}, {} iterations", eq.iterations);
    assert!((tip / -exact - 1.0).abs() < 1e-6, "{tip} vs {exact}");
    // reaction moment at the clamp: −λ on the driven side, P·L about the root
    assert!((eq.lambda[2].abs() - p * l).abs() < 1e-8, "{:?}", eq.lambda);
}

/// A 20 kg mass hanging on a 2000 N/m spring settles at m g / k below the free length.
#[test]
fn spring_mass_static_sag() {
    let desc = ModelDescription {
        bodies: vec![Body::Rigid(RigidBody {
            name: "mass".into(),
            mass: 20.0,
            inertia: 0.6,
            position: [0.0, -0.5],
            angle: 0.0,
            velocity: [0.0, 0.0],
            angular_velocity: 0.0,
        })],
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
            name: "spring".into(),
            kind: ForceKind::SpringDamper {
                a: Marker::ground(0.0, 0.0),
                b: Marker::local(0, 0.0, 0.0),
                stiffness: 2000.0,
                damping: 200.0,
                free_length: 0.5,
            },
        }],
        gravity: [0.0, -9.81],
    };
    let model = Model::new(desc).unwrap();
    let (q, _) = model.initial_state();
    let eq = static_equilibrium(&model, &q, 0.0).unwrap();
    assert!(
        (eq.q[1] - (-0.5 - 20.0 * 9.81 / 2000.0)).abs() < 1e-12,
        "{}",
        eq.q[1]
    );
    // an unrestrained coordinate is reported, not hidden
    let mut free = model.description.clone();
    free.forces.clear();
    let model = Model::new(free).unwrap();
    assert!(static_equilibrium(&model, &q, 0.0).is_err());
}
