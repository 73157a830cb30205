//! The third-order Crouch–Grossman method CG3 for the rigid body.
//!
//! Source: P. E. Crouch, R. Grossman, "Numerical integration of ordinary differential
//! equations on manifolds", J. Nonlinear Sci. 3 (1993); coefficients of
//! `shared/docs/reference/liegroup.md` §3.3: c = (0, 3/4, 17/24), a₂₁ = 3/4, a₃₁ = 119/216,
//! a₃₂ = 17/108, b = (13/51, −2/3, 24/17).
//!
//! For y' = A(y)y the reference writes y₁ = exp(hb₃K₃) exp(hb₂K₂) exp(hb₁K₁) y₀. The rigid
//! body's R' = R ω^ has the algebra element on the **right** (Rᵀ' = −ω^Rᵀ is the left
//! form), so the products reverse:
//!
//! ```text
//! Y₁ = R_k                             W₁ = ω_k
//! Y₂ = R_k exp(h a₂₁ W₁)                W₂ = ω_k + h a₂₁ L₁
//! Y₃ = R_k exp(h a₃₁ W₁) exp(h a₃₂ W₂)  W₃ = ω_k + h (a₃₁ L₁ + a₃₂ L₂)
//! R_{k+1} = R_k exp(h b₁ W₁) exp(h b₂ W₂) exp(h b₃ W₃)
//! ω_{k+1} = ω_k + h (b₁ L₁ + b₂ L₂ + b₃ L₃),   Lᵢ = J⁻¹(τ(t_k + cᵢh, Yᵢ, Wᵢ) − Wᵢ × J Wᵢ)
//! ```
//!
//! i.e. CG3 on the product group SO(3) × ℝ³ (exp on ℝ³ is the translation). Only `exp` is
//! needed; R stays on SO(3) to round-off; not symplectic. The ordering is confirmed by the
//! order-3 convergence of R(10) on the free body (`tests/integrators.rs`,
//! `rotation_orders`); with the products reversed the same measurement gave order 2
//! (ratios ≈ 4; checked once during development, not kept as a test).

use super::{
    Integrator, RigidBody, RigidBodyState, Torque, check_result, check_step_inputs, eval_torque,
    renormalized,
};
use crate::error::LieError;

const C2: f64 = 3.0 / 4.0;
const C3: f64 = 17.0 / 24.0;
const A21: f64 = 3.0 / 4.0;
const A31: f64 = 119.0 / 216.0;
const A32: f64 = 17.0 / 108.0;
const B1: f64 = 13.0 / 51.0;
const B2: f64 = -2.0 / 3.0;
const B3: f64 = 24.0 / 17.0;

/// Crouch–Grossman CG3 (see the [module docs](self)).
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CrouchGrossman3;

impl Integrator for CrouchGrossman3 {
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
        let w1 = state.angular_velocity;

        // stage 1
        let l1 = body.angular_acceleration(&w1, &eval_torque(torque, t, r_k, &w1)?);
        // stage 2
        let y2 = r_k.plus(&(w1 * (h * A21)));
        let w2 = w1 + l1 * (h * A21);
        let l2 = body.angular_acceleration(&w2, &eval_torque(torque, t + C2 * h, &y2, &w2)?);
        // stage 3
        let y3 = r_k.plus(&(w1 * (h * A31))).plus(&(w2 * (h * A32)));
        let w3 = w1 + (l1 * A31 + l2 * A32) * h;
        let l3 = body.angular_acceleration(&w3, &eval_torque(torque, t + C3 * h, &y3, &w3)?);

        let rotation = renormalized(
            r_k.plus(&(w1 * (h * B1)))
                .plus(&(w2 * (h * B2)))
                .plus(&(w3 * (h * B3))),
        );
        let angular_velocity = w1 + (l1 * B1 + l2 * B2 + l3 * B3) * h;
        check_result(
            "Crouch–Grossman 3",
            RigidBodyState {
                rotation,
                angular_velocity,
            },
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The tableau satisfies the classical order-3 conditions (and c = row sums).
    #[test]
    fn tableau_order_conditions() {
        let eq = |a: f64, b: f64| assert!((a - b).abs() < 1e-15, "{a} vs {b}");
        eq(C2, A21);
        eq(C3, A31 + A32);
        eq(B1 + B2 + B3, 1.0);
        eq(B2 * C2 + B3 * C3, 0.5);
        eq(B2 * C2 * C2 + B3 * C3 * C3, 1.0 / 3.0);
        eq(B3 * A32 * C2, 1.0 / 6.0);
    }
}
