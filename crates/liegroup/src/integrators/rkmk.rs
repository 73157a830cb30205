//! Runge–Kutta–Munthe-Kaas (RKMK) with the classical RK4 tableau, for the rigid body.
//!
//! Source: H. Munthe-Kaas, "High order Runge–Kutta methods on manifolds", Appl. Numer. Math.
//! 29 (1999); `shared/docs/reference/liegroup.md` §3.3. In the body trivialisation the step
//! writes R(t_k + s) = R_k exp(ξ(s)) with ξ(0) = 0. Since exp(ξ + δ) ≈ exp(ξ) exp(Jr(ξ) δ),
//! R' = R ω^ becomes
//!
//! ```text
//! ξ' = dexp⁻¹ ω = Jr⁻¹(ξ) ω                          (so3::right_jacobian_inverse)
//! ω' = J⁻¹(τ(t, R_k exp ξ, ω) − ω × Jω)
//! ```
//!
//! an ODE on ℝ³ × ℝ³ integrated by classical RK4 (c = (0, ½, ½, 1), a₂₁ = a₃₂ = ½,
//! a₄₃ = 1, b = (1/6, 1/3, 1/3, 1/6)); then R_{k+1} = R_k exp(ξ(h)). Fourth order, R on
//! SO(3) to round-off, not symplectic. The local chart needs |ξ| < 2π (Jr⁻¹ is singular
//! there), far beyond any accurate step.

use nalgebra::Vector3;

use super::{
    Integrator, RigidBody, RigidBodyState, Torque, check_result, check_step_inputs, eval_torque,
    renormalized,
};
use crate::error::LieError;
use crate::so3::{SO3, right_jacobian_inverse};

/// RKMK4: Munthe-Kaas with the classical RK4 tableau (see the [module docs](self)).
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Rkmk4;

/// (ξ', ω') at chart point ξ about `r_k`.
fn rate<T: Torque + ?Sized>(
    body: &RigidBody,
    torque: &T,
    t: f64,
    r_k: &SO3,
    xi: &Vector3<f64>,
    omega: &Vector3<f64>,
) -> Result<(Vector3<f64>, Vector3<f64>), LieError> {
    let rotation = r_k.plus(xi);
    let tau = eval_torque(torque, t, &rotation, omega)?;
    Ok((
        right_jacobian_inverse(xi) * omega,
        body.angular_acceleration(omega, &tau),
    ))
}

impl Integrator for Rkmk4 {
    fn step<T: Torque + ?Sized>(
        &self,
        body: &RigidBody,
        torque: &T,
        t: f64,
        state: &RigidBodyState,
        h: f64,
    ) -> Result<RigidBodyState, LieError> {
        check_step_inputs(t, state, h)?;
        let r_k = &state.rotation;
        let w = state.angular_velocity;
        let half = 0.5 * h;

        // stage 1 at ξ = 0, where Jr⁻¹ = I and R = R_k
        let tau1 = eval_torque(torque, t, r_k, &w)?;
        let (x1, w1) = (w, body.angular_acceleration(&w, &tau1));
        // stages 2–4
        let (x2, w2) = rate(body, torque, t + half, r_k, &(x1 * half), &(w + w1 * half))?;
        let (x3, w3) = rate(body, torque, t + half, r_k, &(x2 * half), &(w + w2 * half))?;
        let (x4, w4) = rate(body, torque, t + h, r_k, &(x3 * h), &(w + w3 * h))?;

        let sixth = h / 6.0;
        let xi = (x1 + (x2 + x3) * 2.0 + x4) * sixth;
        let omega = w + (w1 + (w2 + w3) * 2.0 + w4) * sixth;
        check_result(
            "RKMK4",
            RigidBodyState {
                rotation: renormalized(r_k.plus(&xi)),
                angular_velocity: omega,
            },
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rotation about a fixed principal axis at constant rate: the step is exact.
    #[test]
    fn steady_spin_is_exact() {
        let body = RigidBody::from_principal_moments(Vector3::new(2.0, 1.0, 0.5)).unwrap();
        let start = RigidBodyState::new(
            SO3::exp(&Vector3::new(0.2, 0.1, 0.0)),
            Vector3::new(0.0, 3.0, 0.0),
        );
        let end = Rkmk4
            .step(&body, &super::super::FreeBody, 0.0, &start, 0.25)
            .unwrap();
        let expected = start.rotation.plus(&Vector3::new(0.0, 0.75, 0.0));
        assert!((end.rotation.matrix() - expected.matrix()).norm() < 1e-15);
        assert_eq!(end.angular_velocity, start.angular_velocity);
    }
}
