//! Rigid-body integrators against the reference values of `shared/docs/reference/liegroup.md`
//! §3.2–3.3: the free rigid body of Hairer–Lubich–Wanner (energy, m(10), R(10), long-run
//! invariants, orders of convergence), the heavy top (invariants), closed-form spins, and
//! bad input.
#![allow(clippy::print_stderr)]

use liegroup::LieError;
use liegroup::SO3;
use liegroup::integrators::{
    ConfigurationTorque, CrouchGrossman3, FreeBody, GravityTorque, Integrator, Lgvi, Method,
    RigidBody, RigidBodyState, Rkmk4, integrate, integrate_with,
};
use nalgebra::{Matrix3, Vector3};

/// H₀ of the free body (J), computed with DOP853 at rtol 1e-13 in the reference.
const FREE_H0: f64 = 0.6471252793138366;
/// Body momentum m(10) of the free body, DOP853 (Radau agrees to 2.3e-15).
const FREE_M10: [f64; 3] = [0.4070661365880395, 0.2830074268128399, 0.8684491676615615];
/// R(10) from R₀ = I as printed in the reference (8 digits).
const FREE_R10: [[f64; 3]; 3] = [
    [0.45102003, -0.70910918, 0.54198256],
    [0.86311043, 0.19194772, -0.46711503],
    [0.22720324, 0.67846904, 0.6986118],
];

/// The free body I = diag(2, 1, 2/3), m₀ = (cos 1.1, 0, sin 1.1), R₀ = I.
fn free_body() -> (RigidBody, RigidBodyState) {
    let body = RigidBody::from_principal_moments(Vector3::new(2.0, 1.0, 2.0 / 3.0)).unwrap();
    let m0 = Vector3::new(1.1f64.cos(), 0.0, 1.1f64.sin());
    let state = RigidBodyState::new(SO3::identity(), body.angular_velocity_from_momentum(&m0));
    (body, state)
}

fn m10() -> Vector3<f64> {
    Vector3::from(FREE_M10)
}

/// m(10) − reference for `n` steps of 10/n.
fn free_error_at_10<I: Integrator>(method: &I, n: usize) -> Vector3<f64> {
    let (body, s0) = free_body();
    let end = integrate(method, &body, &FreeBody, 0.0, &s0, 10.0 / n as f64, n).unwrap();
    body.body_angular_momentum(&end.angular_velocity) - m10()
}

fn orthogonality(r: &SO3) -> f64 {
    let m = r.matrix();
    (m.transpose() * m - Matrix3::identity()).norm()
}

#[test]
fn free_body_energy_formula() {
    let (body, s0) = free_body();
    // H = ½ mᵀI⁻¹m = ½ (m₁²/2 + m₂²/1 + m₃²/(2/3)) with m₂ = 0
    let (c, s) = (1.1f64.cos(), 1.1f64.sin());
    let closed = 0.5 * (c * c / 2.0 + s * s * 1.5);
    let h0 = body.kinetic_energy(&s0.angular_velocity);
    eprintln!("H0 = {h0:.17}, closed form {closed:.17}, reference {FREE_H0:.17}");
    assert!((closed - FREE_H0).abs() <= 2e-16);
    assert!((h0 - FREE_H0).abs() <= 2e-16);
    assert!((body.body_angular_momentum(&s0.angular_velocity).norm() - 1.0).abs() <= 2e-16);
}

#[test]
fn rkmk4_free_body_m10_and_r10() {
    let (body, s0) = free_body();
    let end = integrate(&Rkmk4, &body, &FreeBody, 0.0, &s0, 1e-3, 10_000).unwrap();
    let m = body.body_angular_momentum(&end.angular_velocity);
    let err = (m - m10()).norm();
    eprintln!("RKMK4 h=1e-3: m(10) = {m:?}, |m − ref| = {err:.3e}");
    assert!(err <= 1e-8, "|m(10) − ref| = {err:e}");

    // R(10): the reference prints world_from_body R (R' = R ω^, body ω), not its transpose
    let r = end.rotation.matrix();
    let reference = Matrix3::from_fn(|i, j| FREE_R10[i][j]);
    let direct = (r - reference).abs().max();
    let transposed = (r.transpose() - reference).abs().max();
    eprintln!("R(10) = {r:?}; max|R − ref| = {direct:.3e}, max|Rᵀ − ref| = {transposed:.3e}");
    assert!(
        direct <= 1e-8,
        "max |R − ref| = {direct:e} (vs Rᵀ: {transposed:e})"
    );
    assert!(transposed > 0.1);
    // consistency: the spatial momentum R m is conserved, so R(10) m(10) = m₀
    let spatial = end.rotation.act(&m) - body.spatial_angular_momentum(&s0);
    assert!(spatial.norm() < 1e-10, "{spatial:?}");
}

/// LGVI h = 0.1 over 1e5 steps (T = 1e4): energy and |m| at round-off without drift,
/// R on SO(3), spatial momentum exact.
#[test]
fn lgvi_free_body_long_run_invariants() {
    let (body, s0) = free_body();
    let n = 100_000;
    let tenth = n / 10;
    let h0 = body.kinetic_energy(&s0.angular_velocity);
    let spatial0 = body.spatial_angular_momentum(&s0);
    let (mut first_h, mut last_h, mut max_h) = (0.0f64, 0.0f64, 0.0f64);
    let (mut first_m, mut last_m, mut max_m) = (0.0f64, 0.0f64, 0.0f64);
    let (mut max_orth, mut max_spatial) = (0.0f64, 0.0f64);
    integrate_with(
        &Lgvi::default(),
        &body,
        &FreeBody,
        0.0,
        &s0,
        0.1,
        n,
        |k, _, s| {
            let dh = (body.kinetic_energy(&s.angular_velocity) - h0).abs() / h0;
            let dm = (body.body_angular_momentum(&s.angular_velocity).norm() - 1.0).abs();
            max_h = max_h.max(dh);
            max_m = max_m.max(dm);
            if k <= tenth {
                first_h = first_h.max(dh);
                first_m = first_m.max(dm);
            }
            if k >= n - tenth {
                last_h = last_h.max(dh);
                last_m = last_m.max(dm);
            }
            if k % 100 == 0 {
                max_orth = max_orth.max(orthogonality(&s.rotation));
            }
            max_spatial = max_spatial.max((body.spatial_angular_momentum(s) - spatial0).norm());
        },
    )
    .unwrap();
    eprintln!(
        "LGVI h=0.1, 1e5 steps: max|ΔH|/H = {max_h:.2e} (first 10% {first_h:.2e}, last 10% {last_h:.2e}); \
         max||m|−1| = {max_m:.2e} (first {first_m:.2e}, last {last_m:.2e}); \
         max|RᵀR−I| = {max_orth:.2e}; max|Rm − m₀| = {max_spatial:.2e}"
    );
    assert!(max_h <= 1e-12 && max_m <= 1e-12);
    // no drift: the last tenth is no worse than the first beyond a few rounding units
    assert!(
        last_h <= first_h + 2e-14,
        "energy drift: first {first_h:e}, last {last_h:e}"
    );
    assert!(
        last_m <= first_m + 2e-14,
        "|m| drift: first {first_m:e}, last {last_m:e}"
    );
    assert!(max_orth <= 1e-13);
    assert!(max_spatial <= 2e-13);
}

/// Euclidean errors |m(10) − ref| for h = 0.1, 0.05, 0.025 and their ratios.
fn convergence<I: Integrator>(method: &I) -> ([f64; 3], [f64; 2]) {
    let e = [100, 200, 400].map(|n| free_error_at_10(method, n).norm());
    (e, [e[0] / e[1], e[1] / e[2]])
}

#[test]
fn lgvi_second_order() {
    let (e, r) = convergence(&Lgvi::default());
    eprintln!("LGVI errors {e:?}, ratios {r:.3?}");
    assert!(r.iter().all(|r| (3.5..=4.5).contains(r)), "{r:?}");
    // the reference's 1.50e-2, 3.71e-3, 9.24e-4 are max-norm errors (the Euclidean ones are
    // 1.07× larger)
    let max_norm = [100, 200, 400].map(|n| free_error_at_10(&Lgvi::default(), n).amax());
    eprintln!("LGVI max-norm errors {max_norm:?}");
    for (got, want) in max_norm.iter().zip([1.50e-2, 3.71e-3, 9.24e-4]) {
        assert!((got / want - 1.0).abs() < 0.005, "{got:e} vs {want:e}");
    }
}

#[test]
fn crouch_grossman_third_order() {
    let (e, r) = convergence(&CrouchGrossman3);
    eprintln!("CG3 errors {e:?}, ratios {r:.3?}");
    assert!(r.iter().all(|r| (7.0..=9.0).contains(r)), "{r:?}");
}

#[test]
fn rkmk4_fourth_order() {
    let (e, r) = convergence(&Rkmk4);
    eprintln!("RKMK4 errors {e:?}, ratios {r:.3?}");
    assert!(r.iter().all(|r| (14.0..=18.0).contains(r)), "{r:?}");
}

/// The rotation R(10) converges at each method's order too, against RKMK4 at h = 1e-3 (which
/// matches the reference R(10) to its 8 digits). For the free body m(t) does not depend on
/// R, so this is the test that checks the order of the exponential products in CG3
/// (reversed, they give order 2).
#[test]
fn rotation_orders() {
    let (body, s0) = free_body();
    let reference = integrate(&Rkmk4, &body, &FreeBody, 0.0, &s0, 1e-3, 10_000)
        .unwrap()
        .rotation;
    for (method, band) in [
        (Method::Lgvi(Lgvi::default()), 3.5..=4.5),
        (Method::CrouchGrossman3, 7.0..=9.0),
        (Method::Rkmk4, 14.0..=18.0),
    ] {
        let e = [100, 200, 400].map(|n| {
            let end = integrate(&method, &body, &FreeBody, 0.0, &s0, 10.0 / n as f64, n).unwrap();
            end.rotation.between(&reference).angle()
        });
        let r = [e[0] / e[1], e[1] / e[2]];
        eprintln!("{method:?}: R(10) angle errors {e:?}, ratios {r:.3?}");
        assert!(r.iter().all(|r| band.contains(r)), "{method:?}: {r:?}");
    }
}

/// All three keep R on SO(3) and the explicit ones stay accurate over 1e4 steps.
#[test]
fn explicit_methods_stay_on_the_group() {
    let (body, s0) = free_body();
    for method in [Method::Rkmk4, Method::CrouchGrossman3] {
        let mut max_orth = 0.0f64;
        integrate_with(
            &method,
            &body,
            &FreeBody,
            0.0,
            &s0,
            0.1,
            10_000,
            |_, _, s| {
                max_orth = max_orth.max(orthogonality(&s.rotation));
            },
        )
        .unwrap();
        eprintln!("{method:?} h=0.1, 1e4 steps: max|RᵀR−I| = {max_orth:.2e}");
        assert!(max_orth <= 1e-13);
    }
}

fn heavy_top() -> (RigidBody, GravityTorque, RigidBodyState) {
    let body = RigidBody::from_principal_moments(Vector3::new(0.13, 0.28, 0.17)).unwrap();
    let gravity = GravityTorque {
        weight: 9.81,
        com_in_body: Vector3::new(0.0, 0.0, 0.3),
    };
    let state = RigidBodyState::new(
        SO3::exp(&Vector3::new(0.3, -0.2, 0.1)),
        Vector3::new(1.0, 2.0, 3.0),
    );
    (body, gravity, state)
}

fn heavy_top_energy(body: &RigidBody, gravity: &GravityTorque, s: &RigidBodyState) -> f64 {
    body.kinetic_energy(&s.angular_velocity) + gravity.potential_energy(&s.rotation)
}

#[test]
fn heavy_top_initial_invariants() {
    let (body, gravity, s0) = heavy_top();
    let h0 = heavy_top_energy(&body, &gravity, &s0);
    let vertical = body.spatial_angular_momentum(&s0).z;
    eprintln!("heavy top: H0 = {h0:.16}, e3·RΠ = {vertical:.16}");
    assert!((h0 - 4.143926386046916).abs() <= 4e-15);
    assert!((vertical - 0.6631322493617765).abs() <= 2e-16);
}

/// LGVI h = 0.01 over 1e5 steps (T = 1000; the motion is chaotic): bounded energy error
/// ≈ 2e-3 without drift, vertical momentum exact, R on SO(3).
#[test]
fn lgvi_heavy_top_long_run() {
    let (body, gravity, s0) = heavy_top();
    let h0 = heavy_top_energy(&body, &gravity, &s0);
    let v0 = body.spatial_angular_momentum(&s0).z;
    let n = 100_000;
    let tenth = n / 10;
    let (mut first, mut last, mut max_h, mut max_v, mut max_orth) =
        (0.0f64, 0.0f64, 0.0f64, 0.0f64, 0.0f64);
    let end = integrate_with(
        &Lgvi::default(),
        &body,
        &gravity,
        0.0,
        &s0,
        0.01,
        n,
        |k, _, s| {
            let dh = (heavy_top_energy(&body, &gravity, s) - h0).abs() / h0;
            max_h = max_h.max(dh);
            if k <= tenth {
                first = first.max(dh);
            }
            if k >= n - tenth {
                last = last.max(dh);
            }
            max_v = max_v.max((body.spatial_angular_momentum(s).z - v0).abs());
            if k % 100 == 0 {
                max_orth = max_orth.max(orthogonality(&s.rotation));
            }
        },
    )
    .unwrap();
    eprintln!(
        "heavy top LGVI h=0.01, 1e5 steps: max|ΔH|/H = {max_h:.3e} (first 10% {first:.3e}, last 10% {last:.3e}); \
         max|Δ e3·RΠ| = {max_v:.2e}; max|RᵀR−I| = {max_orth:.2e}"
    );
    assert!(max_h <= 2.5e-3, "{max_h:e}");
    assert!(
        last <= 1.1 * first,
        "energy drift: first {first:e}, last {last:e}"
    );
    assert!(max_v <= 1e-12, "{max_v:e}");
    assert!(max_orth <= 1e-13);
    assert!(orthogonality(&end.rotation) <= 1e-13);
}

/// The heavy-top energy error of LGVI over [0, 10] is O(h²): the reference lists 1.96e-3,
/// 4.90e-4, 1.27e-4 for h = 0.01, 0.005, 0.0025 (the maximum over the run; the value at
/// t = 10 alone is 1.03e-3 for h = 0.01).
#[test]
fn lgvi_heavy_top_energy_error_second_order() {
    let (body, gravity, s0) = heavy_top();
    let h0 = heavy_top_energy(&body, &gravity, &s0);
    let e = [1000, 2000, 4000].map(|n| {
        let mut max = 0.0f64;
        integrate_with(
            &Lgvi::default(),
            &body,
            &gravity,
            0.0,
            &s0,
            10.0 / n as f64,
            n,
            |_, _, s| {
                max = max.max((heavy_top_energy(&body, &gravity, s) - h0).abs() / h0);
            },
        )
        .unwrap();
        max
    });
    eprintln!("heavy top LGVI max|ΔH|/H on [0, 10] for h = 0.01, 0.005, 0.0025: {e:?}");
    for (got, want) in e.iter().zip([1.96e-3, 4.90e-4, 1.27e-4]) {
        assert!((got / want - 1.0).abs() < 0.02, "{got:e} vs {want:e}");
    }
}

/// The reference Π(10) = (1.29047523, 0.00798071, −0.38095945) of the heavy top is met by
/// RKMK4 at a small step. The motion is chaotic (a 1e-15 change of ω₀ moves Π(10) by
/// ~2e-10), so h = 1e-3 is still 2e-7 off; h = 2.5e-4 is converged to ~3e-10.
#[test]
fn heavy_top_rkmk4_pi10() {
    let (body, gravity, s0) = heavy_top();
    let end = integrate(&Rkmk4, &body, &gravity, 0.0, &s0, 2.5e-4, 40_000).unwrap();
    let pi = body.body_angular_momentum(&end.angular_velocity);
    let err = (pi - Vector3::new(1.29047523, 0.00798071, -0.38095945)).amax();
    eprintln!("heavy top RKMK4 h=2.5e-4: Π(10) = {pi:?}, max dev from 8-digit ref {err:.2e}");
    assert!(err <= 1e-8, "{pi:?}");
}

/// A sphere (J = jI) spun about z under τ_z = a·t: ω_z = ω₀ + a t²/(2j) and the angle
/// ω₀t + a t³/(6j), exactly integrated by RKMK4 and CG3 (polynomials within their order);
/// checks that the stage times are used.
#[test]
fn time_dependent_torque_closed_form() {
    let j = 0.5;
    let a = 0.3;
    let body = RigidBody::from_principal_moments(Vector3::new(j, j, j)).unwrap();
    let torque = ConfigurationTorque(|t: f64, _: &SO3| Vector3::new(0.0, 0.0, a * t));
    let s0 = RigidBodyState::new(SO3::identity(), Vector3::new(0.0, 0.0, 0.4));
    let t_end: f64 = 2.0;
    let angle = 0.4 * t_end + a * t_end.powi(3) / (6.0 * j);
    let rate = 0.4 + a * t_end * t_end / (2.0 * j);
    for method in [Method::Rkmk4, Method::CrouchGrossman3] {
        let end = integrate(&method, &body, &torque, 0.0, &s0, 0.1, 20).unwrap();
        assert!((end.angular_velocity.z - rate).abs() < 1e-13, "{method:?}");
        assert!((end.rotation.log().z - angle).abs() < 1e-13, "{method:?}");
    }
    // LGVI: trapezoidal in the torque, exact for ω; the angle to O(h²)
    let end = integrate(&Lgvi::default(), &body, &torque, 0.0, &s0, 0.1, 20).unwrap();
    let angle_err = (end.rotation.log().z - angle).abs();
    eprintln!(
        "LGVI sphere with τ = a t e3: ω error {:.2e}, angle error {angle_err:.2e}",
        (end.angular_velocity.z - rate).abs()
    );
    assert!((end.angular_velocity.z - rate).abs() < 1e-13);
    assert!(angle_err < 1e-2);
}

/// Linear damping τ = −cω on a sphere: ω(t) = ω₀ e^{−ct/j} about a fixed axis. LGVI's
/// discrete Lagrange–d'Alembert treatment converges at second order, the explicit methods
/// at their orders; the energy decreases monotonically.
#[test]
fn damping_closed_form_and_orders() {
    let (j, c) = (0.5, 0.2);
    let body = RigidBody::from_principal_moments(Vector3::new(j, j, j)).unwrap();
    let damping = move |_t: f64, _r: &SO3, w: &Vector3<f64>| -w * c;
    let axis = Vector3::new(1.0, -2.0, 2.0) / 3.0;
    let s0 = RigidBodyState::new(SO3::identity(), axis * 3.0);
    let t_end = 4.0;
    let decay = (-c * t_end / j).exp();
    let angle = 3.0 * j / c * (1.0 - decay);
    let error = |method: &Method, n: usize| {
        let end = integrate(method, &body, &damping, 0.0, &s0, t_end / n as f64, n).unwrap();
        // the angle exceeds π: compare rotations, not rotation vectors
        let rot = end.rotation.between(&SO3::exp(&(axis * angle))).angle();
        let vel = (end.angular_velocity - axis * 3.0 * decay).norm();
        rot.max(vel)
    };
    for (method, order) in [
        (Method::Lgvi(Lgvi::default()), 2.0),
        (Method::CrouchGrossman3, 3.0),
        (Method::Rkmk4, 4.0),
    ] {
        let e = [40, 80, 160].map(|n| error(&method, n));
        let ratios = [e[0] / e[1], e[1] / e[2]];
        eprintln!("damped sphere {method:?}: errors {e:?}, ratios {ratios:.3?}");
        let want = 2f64.powf(order);
        assert!(
            ratios.iter().all(|r| (r / want - 1.0).abs() < 0.15),
            "{method:?}: {ratios:?}"
        );
    }
    // monotone energy decay along the LGVI run
    let mut previous = f64::INFINITY;
    integrate_with(
        &Lgvi::default(),
        &body,
        &damping,
        0.0,
        &s0,
        0.05,
        80,
        |_, _, s| {
            let e = body.kinetic_energy(&s.angular_velocity);
            assert!(e < previous);
            previous = e;
        },
    )
    .unwrap();
}

/// A ω-independent torque given as a plain closure (iterated) and as a
/// `ConfigurationTorque` (not iterated) give bit-identical LGVI steps; runs are
/// deterministic.
#[test]
fn lgvi_configuration_torque_paths_agree() {
    let (body, gravity, s0) = heavy_top();
    let closure = |t: f64, r: &SO3, w: &Vector3<f64>| {
        liegroup::integrators::Torque::torque(&gravity, t, r, w)
    };
    let a = integrate(&Lgvi::default(), &body, &gravity, 0.0, &s0, 0.01, 500).unwrap();
    let b = integrate(&Lgvi::default(), &body, &closure, 0.0, &s0, 0.01, 500).unwrap();
    let c = integrate(&Lgvi::default(), &body, &gravity, 0.0, &s0, 0.01, 500).unwrap();
    assert_eq!(a, b);
    assert_eq!(a, c);
    // one step through `step` and through `integrate` agree bit for bit
    let lgvi = Lgvi::default();
    let one = lgvi.step(&body, &gravity, 0.0, &s0, 0.01).unwrap();
    assert_eq!(
        one,
        integrate(&lgvi, &body, &gravity, 0.0, &s0, 0.01, 1).unwrap()
    );
}

#[test]
fn bad_step_sizes_are_refused() {
    let (body, s0) = free_body();
    for h in [0.0, -0.1, f64::NAN, f64::INFINITY] {
        for method in [
            Method::Lgvi(Lgvi::default()),
            Method::Rkmk4,
            Method::CrouchGrossman3,
        ] {
            let err = method.step(&body, &FreeBody, 0.0, &s0, h).unwrap_err();
            assert!(
                matches!(err, LieError::InvalidParameter { .. }),
                "{method:?} h={h}: {err:?}"
            );
            let err = integrate(&method, &body, &FreeBody, 0.0, &s0, h, 10).unwrap_err();
            assert!(matches!(err, LieError::InvalidParameter { .. }));
        }
    }
    // non-finite time or angular velocity
    let nan_state = RigidBodyState::new(SO3::identity(), Vector3::new(0.0, f64::NAN, 0.0));
    for method in [
        Method::Lgvi(Lgvi::default()),
        Method::Rkmk4,
        Method::CrouchGrossman3,
    ] {
        assert!(matches!(
            method.step(&body, &FreeBody, 0.0, &nan_state, 0.1),
            Err(LieError::NonFinite { .. })
        ));
        assert!(matches!(
            method.step(&body, &FreeBody, f64::NAN, &s0, 0.1),
            Err(LieError::NonFinite { .. })
        ));
    }
}

#[test]
fn bad_inertia_is_refused() {
    let not_pd = RigidBody::from_principal_moments(Vector3::new(1.0, -0.5, 1.0)).unwrap_err();
    assert!(
        matches!(not_pd, LieError::InvalidParameter { value, .. } if value == -0.5),
        "{not_pd:?}"
    );
    let singular = RigidBody::from_principal_moments(Vector3::new(1.0, 0.0, 1.0));
    assert!(matches!(singular, Err(LieError::InvalidParameter { .. })));
    let infinite = RigidBody::from_principal_moments(Vector3::new(1.0, f64::INFINITY, 1.0));
    assert!(matches!(infinite, Err(LieError::NonFinite { .. })));
    let asymmetric = RigidBody::new(Matrix3::new(1.0, 0.5, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0));
    assert!(matches!(asymmetric, Err(LieError::InvalidParameter { .. })));
}

/// A torque that turns NaN after a while stops the run with an error naming it, for each
/// method, at the stage where it happens — never a NaN state.
#[test]
fn nan_torque_is_an_error() {
    let (body, s0) = free_body();
    let torque = |t: f64, _: &SO3, _: &Vector3<f64>| {
        if t > 0.55 {
            Vector3::new(0.0, f64::NAN, 0.0)
        } else {
            Vector3::zeros()
        }
    };
    for method in [
        Method::Lgvi(Lgvi::default()),
        Method::Rkmk4,
        Method::CrouchGrossman3,
    ] {
        let mut last_seen = 0;
        let err = integrate_with(&method, &body, &torque, 0.0, &s0, 0.1, 20, |k, _, s| {
            assert!(s.angular_velocity.iter().all(|v| v.is_finite()));
            last_seen = k;
        })
        .unwrap_err();
        assert!(
            matches!(&err, LieError::NonFinite { what, .. } if what.contains("torque")),
            "{method:?}: {err:?}"
        );
        assert!((4..=6).contains(&last_seen), "{method:?}: {last_seen}");
    }
}
