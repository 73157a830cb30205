//! The contact QP reproduces static stances: forces balance gravity, the centre of pressure
//! lies under the centre of mass and inside the feet.

use optim::{
    ContactFrame, ContactModel, ContactPoint, FrictionModel, SolverSettings, center_of_pressure,
    contact_forces,
};

const G: f64 = 9.80665;
const MASS: f64 = 75.0;

/// Corners of a foot: a 0.25 m × 0.09 m rectangle, heel at x = −0.05, centred at y.
fn foot(y: f64) -> Vec<ContactPoint> {
    [
        (-0.05, -0.045),
        (0.20, -0.045),
        (0.20, 0.045),
        (-0.05, 0.045),
    ]
    .iter()
    .map(|&(x, dy)| ContactPoint {
        position: [x, y + dy, 0.0],
        normal: [0.0, 0.0, 1.0],
        friction: 0.8,
    })
    .collect()
}

/// Is (x, y) inside (or on) the axis-aligned foot rectangle centred at `y0`, to `tol`?
fn in_foot(c: [f64; 3], y0: f64, tol: f64) -> bool {
    c[0] >= -0.05 - tol && c[0] <= 0.20 + tol && (c[1] - y0).abs() <= 0.045 + tol
}

/// Static stance: the contacts must supply (0, 0, m g) with zero moment about the CoM.
fn stance(
    points: Vec<ContactPoint>,
    com: [f64; 3],
    friction: FrictionModel,
) -> (ContactModel, optim::ContactResult) {
    let mut model = ContactModel::new(points);
    model.friction = friction;
    let frame = ContactFrame {
        root_rows: model.world_wrench_rows(com),
        tau_root: [0.0, 0.0, MASS * G, 0.0, 0.0, 0.0],
    };
    let r = contact_forces(&model, &frame, &SolverSettings::default()).unwrap();
    (model, r)
}

#[test]
fn double_support_balances_gravity_with_cop_under_com() {
    for friction in [FrictionModel::Cone, FrictionModel::Pyramid] {
        let mut pts = foot(0.1);
        pts.extend(foot(-0.1));
        let com = [0.03, 0.02, 0.95];
        let (model, r) = stance(pts, com, friction);
        let total: [f64; 3] = (0..3)
            .map(|a| r.forces.iter().map(|f| f[a]).sum())
            .collect::<Vec<_>>()
            .try_into()
            .unwrap();
        // the residual weight is 1e8 × the force regulariser, so the balance holds to
        // ~1e-8 relative; assert 1e-6 of the weight (7.4e-4 N)
        assert!(
            (total[2] - MASS * G).abs() < 1e-6 * MASS * G,
            "{friction:?}: Fz = {}",
            total[2]
        );
        assert!(
            total[0].abs() < 1e-6 * MASS * G && total[1].abs() < 1e-6 * MASS * G,
            "{total:?}"
        );
        let cop = center_of_pressure(&model.points, &r.normal_forces).unwrap();
        // zero moment about the CoM with vertical loads puts the CoP under the CoM (1e-6 m)
        assert!(
            (cop[0] - com[0]).abs() < 1e-6 && (cop[1] - com[1]).abs() < 1e-6,
            "{friction:?}: {cop:?}"
        );
        assert!(r.normal_forces.iter().all(|f| *f >= -1e-9));
        assert!(
            r.residual.iter().all(|e| e.abs() < 1e-5),
            "{:?}",
            r.residual
        );
    }
}

#[test]
fn single_leg_stance_cop_inside_the_stance_foot() {
    // only the left foot touches the ground; CoM above its midfoot
    let com = [0.08, 0.11, 0.95];
    let (model, r) = stance(foot(0.1), com, FrictionModel::Cone);
    let fz: f64 = r.forces.iter().map(|f| f[2]).sum();
    assert!((fz - MASS * G).abs() < 1e-6 * MASS * G, "{fz}");
    let cop = center_of_pressure(&model.points, &r.normal_forces).unwrap();
    assert!(in_foot(cop, 0.1, 1e-9), "{cop:?}");
    assert!(
        (cop[0] - com[0]).abs() < 1e-6 && (cop[1] - com[1]).abs() < 1e-6,
        "{cop:?}"
    );
}

#[test]
fn com_outside_the_support_polygon_cannot_be_balanced() {
    // CoM 0.1 m in front of the toes: the CoP saturates at the toe line and a moment residual
    // remains (≈ m g × 0.1 m = 73.5 N·m split by the least squares)
    let mut pts = foot(0.1);
    pts.extend(foot(-0.1));
    let com = [0.30, 0.0, 0.95];
    let (model, r) = stance(pts, com, FrictionModel::Cone);
    let cop = center_of_pressure(&model.points, &r.normal_forces).unwrap();
    assert!((cop[0] - 0.20).abs() < 1e-6, "{cop:?}");
    let moment_residual = r.residual[4].abs();
    assert!(moment_residual > 1.0, "{:?}", r.residual);
    assert!(r.normal_forces.iter().all(|f| *f >= -1e-9));
}

#[test]
fn friction_limits_hold() {
    let mut pts = foot(0.1);
    pts.extend(foot(-0.1));
    let com = [0.12, 0.0, 0.95];
    let demand = |mu: f64, friction: FrictionModel| {
        let mut model = ContactModel::new(
            pts.iter()
                .map(|p| ContactPoint {
                    friction: mu,
                    ..p.clone()
                })
                .collect(),
        );
        model.friction = friction;
        // accelerate forward at 0.1 g: horizontal 0.1 m g through the CoM (CoP 0.095 m behind it)
        let frame = ContactFrame {
            root_rows: model.world_wrench_rows(com),
            tau_root: [0.1 * MASS * G, 0.0, MASS * G, 0.0, 0.0, 0.0],
        };
        let r = contact_forces(&model, &frame, &SolverSettings::default()).unwrap();
        let fx: f64 = r.forces.iter().map(|f| f[0]).sum();
        let fz: f64 = r.forces.iter().map(|f| f[2]).sum();
        for f in &r.forces {
            let ft = (f[0] * f[0] + f[1] * f[1]).sqrt();
            assert!(ft <= mu * f[2] + 1e-6, "{friction:?}: {f:?}");
        }
        (fx, fz)
    };
    for friction in [FrictionModel::Cone, FrictionModel::Pyramid] {
        // μ = 0.8: the demand is met
        let (fx, fz) = demand(0.8, friction);
        assert!(
            (fx - 0.1 * MASS * G).abs() < 1e-6 * MASS * G
                && (fz - MASS * G).abs() < 1e-6 * MASS * G,
            "{friction:?}: {fx} {fz}"
        );
        // μ = 0.05 < 0.1: friction saturates, Fx/Fz = μ (cone) or μ/√2 (inscribed pyramid, loads
        // along a pyramid axis)
        let (fx, fz) = demand(0.05, friction);
        let limit = match friction {
            FrictionModel::Cone => 0.05,
            FrictionModel::Pyramid => 0.05 / std::f64::consts::SQRT_2,
        };
        assert!(
            (fx / fz - limit).abs() < 1e-6,
            "{friction:?}: Fx/Fz = {}",
            fx / fz
        );
    }
}
