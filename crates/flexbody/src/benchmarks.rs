//! Published multibody benchmark models in our description, shared by the tests and the
//! criterion benches.
//!
//! * [`andrews`]: Andrews' squeezing mechanism (Giles 1978; Manning 1981; Hairer & Wanner,
//!   *Solving ODEs II*, §VII.7; Bari IVP test set problem `andrews`) — 7 rigid bodies, 10
//!   revolute joints (three closed loops), a constant drive torque and a spring, no gravity.
//! * [`crank`]: Simeon's flexible slider-crank (Bari IVP test set problem `crank`) — the test
//!   set's modal model in its own coordinates (a [`MechanicalSystem`](crate::MechanicalSystem)
//!   run by [`Bdf`](crate::Bdf)) and the same mechanism with our FE Timoshenko rod.

pub mod crank;

use crate::model::{
    Body, Constraint, ConstraintKind, Force, ForceKind, Marker, ModelDescription, RigidBody,
};

/// Parameters of Andrews' mechanism as in the Bari test set (`andrews.f`): masses (kg),
/// central moments of inertia (kg m²), ground points, spring, torque and geometry (m).
mod andrews_data {
    pub const M: [f64; 7] = [
        0.04325, 0.00365, 0.02373, 0.00706, 0.07050, 0.00706, 0.05498,
    ];
    pub const I: [f64; 7] = [
        2.194e-6, 4.410e-7, 5.255e-6, 5.667e-7, 1.169e-5, 5.667e-7, 1.912e-5,
    ];
    pub const XA: f64 = -0.06934;
    pub const YA: f64 = -0.00227;
    pub const XB: f64 = -0.03635;
    pub const YB: f64 = 0.03273;
    pub const XC: f64 = 0.014;
    pub const YC: f64 = 0.072;
    pub const C0: f64 = 4530.0;
    pub const L0: f64 = 0.07785;
    pub const MOM: f64 = 0.033;
    pub const D: f64 = 0.028;
    pub const DA: f64 = 0.0115;
    pub const E: f64 = 0.02;
    pub const EA: f64 = 0.01421;
    pub const RR: f64 = 0.007;
    pub const RA: f64 = 0.00092;
    pub const SS: f64 = 0.035;
    pub const SA: f64 = 0.01874;
    pub const SB: f64 = 0.01043;
    pub const SC: f64 = 0.018;
    pub const SD: f64 = 0.02;
    pub const TA: f64 = 0.02308;
    pub const TB: f64 = 0.00916;
    pub const U: f64 = 0.04;
    pub const UA: f64 = 0.01228;
    pub const UB: f64 = 0.00449;
    pub const ZF: f64 = 0.02;
    pub const ZT: f64 = 0.04;
    pub const FA: f64 = 0.01421;
}

/// The test set's consistent initial angles (β, Θ, γ, Φ, δ, Ω, ε) (rad) at t = 0 (digits
/// as printed in `andrews.f`).
#[allow(clippy::excessive_precision)]
pub const ANDREWS_INITIAL_ANGLES: [f64; 7] = [
    -0.0617138900142764496358948458001,
    0.0,
    0.455279819163070380255912382449,
    0.222668390165885884674473185609,
    0.487364979543842550225598953530,
    -0.222668390165885884674473185609,
    1.23054744454982119249735015568,
];

/// Andrews' squeezing mechanism in absolute coordinates, assembled at `angles` =
/// (β, Θ, γ, Φ, δ, Ω, ε), the test set's relative angles, at rest.
///
/// Bodies (index: test-set body, absolute angle θ): 0: crank OF, θ = β (driven by the
/// torque); 1: rod FE, θ = β + Θ; 2: lever BE, θ = γ (carries the spring point D);
/// 3: link HE, θ = Φ + δ; 4: lever AH, θ = δ; 5: link GE, θ = Ω + ε; 6: lever AG, θ = ε.
/// Joints: O, F, B, A (twice), H, G, and E three times (rod–lever 2, rod–link 3, rod–link
/// 5, in the order of the test set's constraints g₁₂, g₃₄, g₅₆ so that their multipliers are
/// the test set's λ). For the bodies pinned to the ground (0, 2, 4, 6) only the distance of
/// the centre of mass from the pivot enters the dynamics (there is no gravity); it is put at
/// the test set's (ra, 0), (sa, sb), (ta, tb), (ua, ub) in the body frame.
/// [`andrews_relative_angles`] converts back.
pub fn andrews(angles: [f64; 7]) -> ModelDescription {
    use andrews_data::*;
    let [beta, theta, gamma, phi, delta, omega, eps] = angles;
    let th = [
        beta,
        beta + theta,
        gamma,
        phi + delta,
        delta,
        omega + eps,
        eps,
    ];
    let rot = |a: f64, p: [f64; 2]| {
        let (s, c) = a.sin_cos();
        [c * p[0] - s * p[1], s * p[0] + c * p[1]]
    };
    let add = |a: [f64; 2], b: [f64; 2]| [a[0] + b[0], a[1] + b[1]];
    // centre-of-mass offsets from the ground pivots (body frame)
    let c3 = [SA, SB];
    let c5 = [TA, TB];
    let c7 = [UA, UB];
    // local joint points (body frame, origin at the centre of mass)
    let o1 = [-RA, 0.0];
    let f1 = [RR - RA, 0.0];
    let f2 = [DA, 0.0];
    let e2 = [DA - D, 0.0];
    let b3 = [-c3[0], -c3[1]];
    let e3 = [-c3[0], -SS - c3[1]];
    let d3 = [SD - c3[0], -SC - c3[1]];
    let h4 = [0.0, E - EA];
    let e4 = [0.0, -EA];
    let a5 = [-c5[0], -c5[1]];
    let h5 = [ZT - c5[0], -c5[1]];
    let g6 = [-(ZF - FA), 0.0];
    let e6 = [FA, 0.0];
    let a7 = [-c7[0], -c7[1]];
    let g7 = [-c7[0], -U - c7[1]];
    // centres of mass by forward kinematics from the pivots
    let p1 = rot(th[0], [RA, 0.0]);
    let f = rot(th[0], [RR, 0.0]);
    let p2 = add(f, rot(th[1], [-DA, 0.0]));
    let p3 = add([XB, YB], rot(th[2], c3));
    let p5 = add([XA, YA], rot(th[4], c5));
    let h = add(p5, rot(th[4], h5));
    let p4 = add(h, rot(th[3], [0.0, -(E - EA)]));
    let p7 = add([XA, YA], rot(th[6], c7));
    let g = add(p7, rot(th[6], g7));
    let p6 = add(g, rot(th[5], [ZF - FA, 0.0]));
    let names = [
        "crank OF", "rod FE", "lever BE", "link HE", "lever AH", "link GE", "lever AG",
    ];
    let positions = [p1, p2, p3, p4, p5, p6, p7];
    let bodies = (0..7)
        .map(|i| {
            Body::Rigid(RigidBody {
                name: names[i].into(),
                mass: M[i],
                inertia: I[i],
                position: positions[i],
                angle: th[i],
                velocity: [0.0, 0.0],
                angular_velocity: 0.0,
            })
        })
        .collect();
    let local = |b: usize, p: [f64; 2]| Marker::local(b, p[0], p[1]);
    let pin = |name: &str, a: Marker, b: Marker| Constraint {
        name: name.into(),
        kind: ConstraintKind::Revolute { a, b },
    };
    let constraints = vec![
        pin("E rod-lever BE", local(1, e2), local(2, e3)),
        pin("E rod-link HE", local(1, e2), local(3, e4)),
        pin("E rod-link GE", local(1, e2), local(5, e6)),
        pin("O", Marker::ground(0.0, 0.0), local(0, o1)),
        pin("F", local(0, f1), local(1, f2)),
        pin("B", Marker::ground(XB, YB), local(2, b3)),
        pin("A lever AH", Marker::ground(XA, YA), local(4, a5)),
        pin("H", local(4, h5), local(3, h4)),
        pin("A lever AG", Marker::ground(XA, YA), local(6, a7)),
        pin("G", local(6, g7), local(5, g6)),
    ];
    let forces = vec![
        Force {
            name: "drive torque".into(),
            kind: ForceKind::Torque {
                marker: Marker::local(0, 0.0, 0.0),
                torque: MOM,
            },
        },
        Force {
            name: "spring CD".into(),
            kind: ForceKind::SpringDamper {
                a: Marker::ground(XC, YC),
                b: local(2, d3),
                stiffness: C0,
                damping: 0.0,
                free_length: L0,
            },
        },
    ];
    ModelDescription {
        bodies,
        constraints,
        forces,
        gravity: [0.0, 0.0],
    }
}

/// The test set's relative angles (β, Θ, γ, Φ, δ, Ω, ε) — or their rates or accelerations —
/// from the absolute angles θ₀…θ₆ of [`andrews`]' bodies, i.e. from `x[2], x[5], …, x[20]`
/// of q, q̇ or q̈: β = θ₀, Θ = θ₁ − θ₀, γ = θ₂, Φ = θ₃ − θ₄, δ = θ₄, Ω = θ₅ − θ₆, ε = θ₆.
/// `x` must have at least 21 entries (returns zeros otherwise).
pub fn andrews_relative_angles(x: &[f64]) -> [f64; 7] {
    if x.len() < 21 {
        return [0.0; 7];
    }
    let th = |i: usize| x[3 * i + 2];
    [
        th(0),
        th(1) - th(0),
        th(2),
        th(3) - th(4),
        th(4),
        th(5) - th(6),
        th(6),
    ]
}
