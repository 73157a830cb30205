//! The Lie-group variational integrator (LGVI) of Lee, Leok & McClamroch for the rigid body.
//!
//! Source: T. Lee, M. Leok, N. H. McClamroch, "A Lie group variational integrator for the
//! attitude dynamics of a rigid body with applications to the 3D pendulum", IEEE CCA 2005
//! (discrete equations of motion as stated and numerically checked in
//! `shared/docs/reference/liegroup.md` §3.2, whose notation this follows). With body momentum
//! Π = Jω, torque M, J_d = ½tr(J)I − J and step h:
//!
//! ```text
//! 1.  h Π_k^ + (h²/2) M_k^ = F_k J_d − J_d F_kᵀ      (implicit in F_k ∈ SO(3))
//! 2.  R_{k+1} = R_k F_k
//! 3.  Π_{k+1} = F_kᵀ Π_k + (h/2) F_kᵀ M_k + (h/2) M_{k+1}
//! ```
//!
//! Step 1 is solved by Newton's method on the Cayley parameters f of
//! F = ((1 − fᵀf)I + 2ffᵀ + 2f^)/(1 + fᵀf), i.e. the quaternion (1, f)/√(1 + fᵀf):
//! with g = hΠ_k + (h²/2)M_k, the equation reads G(f) = g + g × f + (gᵀf)f − 2Jf = 0 with
//! ∇G = g^ + (gᵀf)I + f gᵀ − 2J, started from the linearisation f₀ = ½J⁻¹g.
//!
//! **Torques.** For M = M(t, R) (conservative or time-dependent moments; signalled by
//! [`Torque::depends_on_velocity`] = `false`) this is exactly the variational scheme with
//! M_{k+1} = M(t_{k+1}, R_{k+1}). For ω-dependent torques (damping, control) the same
//! forcing terms (h/2)M_k and (h/2)M_{k+1} are kept — the endpoint discretisation
//! f_d^± = (h/2)M of the discrete Lagrange–d'Alembert principle (Marsden & West, "Discrete
//! mechanics and variational integrators", Acta Numerica 2001) — with M evaluated at the
//! endpoint velocities ω_k and ω_{k+1} = J⁻¹Π_{k+1}. (A strictly positional discrete force
//! would write the velocity through F_k instead, e.g. log(F_k)/h; the endpoint form keeps
//! the scheme explicit in F_k and is second order: ratios 4.08 and 4.02 per halving of h on
//! the damped sphere of `tests/integrators.rs`.) M_{k+1} then makes step 3 implicit in
//! Π_{k+1}, solved by the fixed-point iteration
//! Π ← F_kᵀ(Π_k + (h/2)M_k) + (h/2)M(t_{k+1}, R_{k+1}, J⁻¹Π), started from M_{k+1} ≈ M_k;
//! it contracts when (h/2)‖∂M/∂ω · J⁻¹‖ < 1. A ω-independent torque passed as a plain
//! closure stops after the second, identical evaluation, with the variational result
//! (bit-identical, tested).
//!
//! Properties (§3.2): R stays on SO(3) (group product of exact rotations); symplectic;
//! the momentum map is exact (spatial RΠ for the free body, e₃·RΠ for the heavy top);
//! energy error bounded, O(h²), without drift — and exact to round-off for the free body
//! (it reduces to the Moser–Veselov discretisation). Global error O(h²). Measured in
//! `tests/integrators.rs`: free body, h = 0.1, 1e5 steps: max |ΔH|/H = 2.1e-14,
//! ‖RᵀR − I‖ ≤ 1.5e-15, |RΠ − RΠ₀| ≤ 4.8e-14; heavy top, h = 0.01, 1e5 steps:
//! max |ΔH|/H = 2.04e-3 (2.03e-3 in the first tenth, 2.02e-3 in the last),
//! |Δ(e₃·RΠ)| ≤ 4.0e-14.

use nalgebra::{Matrix3, Quaternion, Vector3};
use serde::{Deserialize, Serialize};

use super::{
    Integrator, RigidBody, RigidBodyState, Torque, check_result, check_step_inputs, eval_torque,
    renormalized,
};
use crate::error::LieError;
use crate::so3::{SO3, hat};

/// The Lie-group variational integrator (see the [module docs](self)) and its solver
/// settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Lgvi {
    /// Relative tolerance of the Newton solve on the Cayley parameters (on ‖G‖/‖g‖, after
    /// which one more Newton correction is applied, or on the step ‖Δf‖/‖f‖) and of the
    /// fixed-point iteration on Π_{k+1} for velocity-dependent torques (on ‖ΔΠ‖/‖Π‖). Must
    /// be finite and > 0. Default: 1e-15.
    pub tolerance: f64,
    /// Iteration cap of each of these solves. Default: 50.
    pub max_iterations: usize,
}

impl Default for Lgvi {
    fn default() -> Self {
        Self {
            tolerance: 1e-15,
            max_iterations: 50,
        }
    }
}

impl Lgvi {
    /// Solves G(f) = g + g × f + (gᵀf)f − 2Jf = 0 for the Cayley parameters f by Newton's
    /// method (step 1 of the scheme), from f₀ = ½J⁻¹g.
    ///
    /// `J` is the inertia (kg·m²), `J_inv` its inverse, `g` = hΠ_k + (h²/2)M_k (kg·m²).
    /// Full Newton steps are taken while they reduce ‖G‖; otherwise the step is halved (up
    /// to 2⁻³⁰), which keeps large rotations per step (tens of degrees) from diverging.
    /// Converged when ‖G‖ ≤ tolerance·‖g‖ — one more full correction is then applied, so
    /// that the stopping error does not have the same sign every step (which made the
    /// free-body energy drift) — or when ‖Δf‖ ≤ tolerance·‖f‖.
    ///
    /// # Errors
    /// [`LieError::NoConvergence`] with the last residual ‖G(f)‖ (kg·m²) when the cap is
    /// reached, the iterate overflows, or ∇G is singular; h‖Π‖ beyond the range of
    /// F ↦ vee(F J_d − J_d Fᵀ) (a step far too large) ends this way.
    #[allow(non_snake_case)]
    pub fn solve_cayley(
        &self,
        J: &Matrix3<f64>,
        J_inv: &Matrix3<f64>,
        g: &Vector3<f64>,
    ) -> Result<Vector3<f64>, LieError> {
        let failure = |iterations, residual| LieError::NoConvergence {
            what: "LGVI Newton solve for the Cayley parameters",
            iterations,
            residual,
        };
        let two_J = J * 2.0;
        let g_norm = g.norm();
        let g_hat = hat(g);
        let residual_at = |f: &Vector3<f64>| g + g.cross(f) + f * g.dot(f) - two_J * f;
        // linearisation g − 2Jf = 0
        let mut f = J_inv * g * 0.5;
        let mut G = residual_at(&f);
        let mut residual = G.norm();
        for iteration in 0..self.max_iterations {
            if !residual.is_finite() {
                return Err(failure(iteration, residual));
            }
            if residual == 0.0 {
                return Ok(f);
            }
            let gf = g.dot(&f);
            let mut dG = g_hat + f * g.transpose() - two_J;
            dG[(0, 0)] += gf;
            dG[(1, 1)] += gf;
            dG[(2, 2)] += gf;
            let Some(df) = dG.lu().solve(&G) else {
                return Err(failure(iteration + 1, residual));
            };
            if residual <= self.tolerance * g_norm {
                // at the tolerance: the full correction leaves only round-off
                return Ok(f - df);
            }
            // backtracking on ‖G‖ (a full step almost always succeeds)
            let mut scale = 1.0;
            let (mut f_new, mut G_new) = (f - df, residual_at(&(f - df)));
            // (a NaN residual counts as no decrease)
            while scale > 1e-9 && (G_new.norm() >= residual || G_new.norm().is_nan()) {
                scale *= 0.5;
                f_new = f - df * scale;
                G_new = residual_at(&f_new);
            }
            f = f_new;
            G = G_new;
            residual = G.norm();
            if scale == 1.0 && df.norm() <= self.tolerance * f.norm() {
                return Ok(f);
            }
        }
        Err(failure(self.max_iterations, residual))
    }

    fn check_settings(&self) -> Result<(), LieError> {
        if !(self.tolerance.is_finite() && self.tolerance > 0.0) {
            return Err(LieError::InvalidParameter {
                name: "LGVI tolerance",
                value: self.tolerance,
                requirement: "finite and > 0",
            });
        }
        if self.max_iterations == 0 {
            return Err(LieError::InvalidParameter {
                name: "LGVI max_iterations",
                value: 0.0,
                requirement: "≥ 1",
            });
        }
        Ok(())
    }
}

/// The LGVI's own state: R, Π = Jω and ω = J⁻¹Π kept together, so that a run never
/// converts Π → ω → Π (see [`Lgvi::run`]).
#[derive(Debug, Clone, Copy)]
struct MomentumState {
    rotation: SO3,
    momentum: Vector3<f64>,
    angular_velocity: Vector3<f64>,
}

impl MomentumState {
    fn from_state(body: &RigidBody, state: &RigidBodyState) -> Self {
        Self {
            rotation: state.rotation,
            momentum: body.body_angular_momentum(&state.angular_velocity),
            angular_velocity: state.angular_velocity,
        }
    }
    fn state(&self) -> RigidBodyState {
        RigidBodyState::new(self.rotation, self.angular_velocity)
    }
}

impl Lgvi {
    /// One step of the scheme from (R_k, Π_k) at t to (R_{k+1}, Π_{k+1}) at t + h.
    #[allow(non_snake_case)]
    fn advance<T: Torque + ?Sized>(
        &self,
        body: &RigidBody,
        torque: &T,
        t: f64,
        state: &MomentumState,
        h: f64,
    ) -> Result<MomentumState, LieError> {
        let J = body.inertia();
        let half_h = 0.5 * h;

        // step 1: solve h Π_k^ + (h²/2) M_k^ = F J_d − J_d Fᵀ for F_k
        let pi_k = state.momentum;
        let m_k = eval_torque(torque, t, &state.rotation, &state.angular_velocity)?;
        let g = (pi_k + m_k * half_h) * h;
        let f = self.solve_cayley(J, body.inertia_inverse(), &g)?;
        let F = SO3::try_from_quaternion(Quaternion::new(1.0, f.x, f.y, f.z))?;

        // step 2: R_{k+1} = R_k F_k
        let rotation = renormalized(state.rotation.compose(&F));

        // step 3: Π_{k+1} = F_kᵀ(Π_k + (h/2)M_k) + (h/2)M_{k+1}
        let pi_transported = F.inverse().act(&(pi_k + m_k * half_h));
        let t_next = t + h;
        let momentum = if torque.depends_on_velocity() {
            // discrete Lagrange–d'Alembert: fixed point on Π_{k+1}, from M_{k+1} ≈ M_k
            let mut pi = pi_transported + m_k * half_h;
            let mut change = f64::INFINITY;
            let mut converged = false;
            for _ in 0..self.max_iterations {
                let omega = body.angular_velocity_from_momentum(&pi);
                let m_next = eval_torque(torque, t_next, &rotation, &omega)?;
                let pi_new = pi_transported + m_next * half_h;
                change = (pi_new - pi).norm();
                pi = pi_new;
                if change <= self.tolerance * pi.norm() {
                    converged = true;
                    break;
                }
            }
            if !converged {
                return Err(LieError::NoConvergence {
                    what: "LGVI fixed-point iteration on Π_{k+1} (velocity-dependent torque)",
                    iterations: self.max_iterations,
                    residual: change,
                });
            }
            pi
        } else {
            // M depends on (t, R) only: the ω passed is a placeholder
            let omega = body.angular_velocity_from_momentum(&pi_transported);
            pi_transported + eval_torque(torque, t_next, &rotation, &omega)? * half_h
        };

        let next = MomentumState {
            rotation,
            momentum,
            angular_velocity: body.angular_velocity_from_momentum(&momentum),
        };
        check_result("LGVI", next.state())?;
        Ok(next)
    }
}

impl Integrator for Lgvi {
    fn step<T: Torque + ?Sized>(
        &self,
        body: &RigidBody,
        torque: &T,
        t: f64,
        state: &RigidBodyState,
        h: f64,
    ) -> Result<RigidBodyState, LieError> {
        check_step_inputs(t, state, h)?;
        self.check_settings()?;
        let start = MomentumState::from_state(body, state);
        Ok(self.advance(body, torque, t, &start, h)?.state())
    }

    /// As the provided method, but carrying Π = Jω from step to step instead of
    /// recomputing it from ω. The rounding of the conversion Π → ω → Π, repeated every
    /// step on a slowly varying Π, is correlated and makes |Π| and the free-body energy
    /// drift linearly. Measured on the free body of `tests/integrators.rs`, h = 0.1, 1e5
    /// steps: max ||Π| − 1| = 2.3e-12 and max |ΔH|/H = 5.3e-12 by repeated
    /// [`Integrator::step`] calls, against 8.3e-15 and 2.1e-14 here.
    fn run<T, C>(
        &self,
        body: &RigidBody,
        torque: &T,
        t0: f64,
        state0: &RigidBodyState,
        h: f64,
        n_steps: usize,
        mut observe: C,
    ) -> Result<RigidBodyState, LieError>
    where
        T: Torque + ?Sized,
        C: FnMut(usize, f64, &RigidBodyState),
    {
        check_step_inputs(t0, state0, h)?;
        self.check_settings()?;
        let mut state = MomentumState::from_state(body, state0);
        observe(0, t0, state0);
        for k in 0..n_steps {
            state = self.advance(body, torque, t0 + k as f64 * h, &state, h)?;
            observe(k + 1, t0 + (k + 1) as f64 * h, &state.state());
        }
        Ok(state.state())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::so3::vee;

    /// The Newton solution satisfies the matrix equation of step 1, vee(F J_d − J_d Fᵀ) = g,
    /// for a full inertia and a large rotation per step.
    #[test]
    #[allow(non_snake_case)]
    fn cayley_solution_solves_step_one() {
        let J = Matrix3::new(2.0, 0.3, -0.1, 0.3, 1.0, 0.2, -0.1, 0.2, 0.7);
        let body = RigidBody::new(J).unwrap();
        let J_d = Matrix3::identity() * (0.5 * J.trace()) - J;
        for g in [
            Vector3::new(0.15, -0.1, 0.25),
            Vector3::new(1e-9, 2e-9, -1e-9),
            Vector3::new(-0.8, 0.1, 0.4),
        ] {
            let f = Lgvi::default()
                .solve_cayley(&J, body.inertia_inverse(), &g)
                .unwrap();
            let F = SO3::try_from_quaternion(Quaternion::new(1.0, f.x, f.y, f.z))
                .unwrap()
                .matrix();
            // the Cayley matrix formula and the quaternion agree
            let cayley = (Matrix3::identity() * (1.0 - f.norm_squared())
                + f * f.transpose() * 2.0
                + hat(&f) * 2.0)
                / (1.0 + f.norm_squared());
            assert!((cayley - F).norm() < 1e-15);
            // the matrix check itself has round-off ~ε‖J_d‖ (F ≈ I for tiny g)
            let lhs = vee(&(F * J_d - J_d * F.transpose()));
            assert!(
                (lhs - g).norm() <= 1e-14 * g.norm() + 1e-15 * J_d.norm(),
                "{lhs} vs {g}"
            );
        }
        // twice that g lies beyond the fold of F ↦ vee(F J_d − J_d Fᵀ) on the branch through
        // F = I (the only solutions are rotations of 174°): refused, not a wrong F
        let err = Lgvi::default()
            .solve_cayley(&J, body.inertia_inverse(), &Vector3::new(0.3, -0.2, 0.5))
            .unwrap_err();
        assert!(matches!(err, LieError::NoConvergence { residual, .. } if residual > 1e-3));
        // g = 0: no rotation
        let f = Lgvi::default()
            .solve_cayley(&J, body.inertia_inverse(), &Vector3::zeros())
            .unwrap();
        assert_eq!(f, Vector3::zeros());
    }

    /// A step far too large (h‖Π‖ outside the range of F ↦ vee(F J_d − J_d Fᵀ)) fails with
    /// NoConvergence instead of returning a NaN state.
    #[test]
    fn too_large_step_fails_cleanly() {
        let body = RigidBody::from_principal_moments(Vector3::new(2.0, 1.0, 2.0 / 3.0)).unwrap();
        let state = RigidBodyState::new(SO3::identity(), Vector3::new(30.0, 10.0, -20.0));
        let err = Lgvi::default()
            .step(&body, &super::super::FreeBody, 0.0, &state, 10.0)
            .unwrap_err();
        assert!(matches!(err, LieError::NoConvergence { .. }), "{err:?}");
    }

    #[test]
    fn settings_are_checked() {
        let body = RigidBody::from_principal_moments(Vector3::new(1.0, 1.0, 1.0)).unwrap();
        let state = RigidBodyState::new(SO3::identity(), Vector3::new(0.0, 0.0, 1.0));
        let bad = Lgvi {
            tolerance: f64::NAN,
            ..Lgvi::default()
        };
        assert!(matches!(
            bad.step(&body, &super::super::FreeBody, 0.0, &state, 0.1),
            Err(LieError::InvalidParameter { .. })
        ));
    }
}
