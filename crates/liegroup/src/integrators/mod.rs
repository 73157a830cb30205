//! Time integrators for a rigid body with a fixed point, on SO(3) × ℝ³.
//!
//! The equations of motion, all vectors in the **body frame**:
//!
//! ```text
//! R' = R ω^                      (R = world_from_body, ω body angular velocity, rad/s)
//! J ω' + ω × J ω = τ(t, R, ω)    (J inertia about the fixed point, kg·m²; τ torque, N·m)
//! ```
//!
//! Three one-step methods share the [`Integrator`] trait (and the run-time choice
//! [`Method`]):
//!
//! | method | order | keeps R on SO(3) | symplectic, momentum map exact | solve per step |
//! |---|---|---|---|---|
//! | [`Lgvi`] (Lee–Leok–McClamroch) | 2 | yes | yes (conservative torques) | Newton on 3 Cayley parameters |
//! | [`Rkmk4`] (Munthe-Kaas, classical RK4) | 4 | yes | no | none |
//! | [`CrouchGrossman3`] | 3 | yes | no | none |
//!
//! Every method writes R only through group products of exponentials (or a Cayley
//! rotation) and renormalises the quaternion each step, so ‖RᵀR − I‖ stays at round-off
//! however long the run (measured ≤ 1.6e-15 over 1e5 steps). The variational
//! integrator also conserves the energy of the free body to round-off and has a bounded,
//! non-drifting O(h²) energy error for conservative torques
//! (`shared/docs/reference/liegroup.md` §3.2).
//!
//! [`integrate`] and [`integrate_with`] repeat a step `n` times without allocating
//! ([`Integrator::run`]).

pub mod crouch_grossman;
pub mod lgvi;
pub mod rkmk;

pub use crouch_grossman::CrouchGrossman3;
pub use lgvi::Lgvi;
pub use rkmk::Rkmk4;

use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use crate::error::{LieError, check_finite};
use crate::so3::SO3;

/// Largest accepted asymmetry ‖J − Jᵀ‖_F / ‖J‖_F of an inertia matrix; the matrix is then
/// symmetrised exactly.
pub const INERTIA_SYMMETRY_TOLERANCE: f64 = 1e-12;

/// A rigid body rotating about a fixed point: its inertia tensor J about that point, in the
/// body frame (kg·m²).
///
/// `J` must be finite, symmetric and positive definite. The triangle inequality of physical
/// inertia tensors (J₁ + J₂ ≥ J₃) is *not* required: the Euler equations and all the
/// integrators are well defined without it, and the classic test case diag(2, 1, 2/3) of
/// Hairer–Lubich–Wanner violates it.
///
/// Serialized as `{"inertia": [[row 0], [row 1], [row 2]]}`, validated on deserialization.
///
/// ```
/// use liegroup::integrators::RigidBody;
/// use nalgebra::{Matrix3, UnitQuaternion, Vector3};
/// let body = RigidBody::from_principal_moments(Vector3::new(2.0, 1.0, 0.5)).unwrap();
/// // ½ωᵀJω for ω = (1, 0, 2): ½(2 + 0.5·4) = 2 J
/// assert_eq!(body.kinetic_energy(&Vector3::new(1.0, 0.0, 2.0)), 2.0);
/// assert!(RigidBody::new(Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, 1.0))).is_err());
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "InertiaSpec", into = "InertiaSpec")]
pub struct RigidBody {
    /// J, symmetric positive definite (kg·m²).
    inertia: Matrix3<f64>,
    /// J⁻¹ (1/(kg·m²)).
    inertia_inverse: Matrix3<f64>,
}

/// Serialized form of a [`RigidBody`]: the inertia matrix by rows (kg·m²).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct InertiaSpec {
    /// Inertia about the fixed point in the body frame, row by row (kg·m²).
    pub inertia: [[f64; 3]; 3],
}

impl From<RigidBody> for InertiaSpec {
    fn from(body: RigidBody) -> Self {
        let j = body.inertia;
        Self {
            inertia: [0, 1, 2].map(|r| [j[(r, 0)], j[(r, 1)], j[(r, 2)]]),
        }
    }
}

impl TryFrom<InertiaSpec> for RigidBody {
    type Error = LieError;
    fn try_from(spec: InertiaSpec) -> Result<Self, LieError> {
        RigidBody::new(Matrix3::from_fn(|r, c| spec.inertia[r][c]))
    }
}

impl RigidBody {
    /// A body with inertia `inertia` (kg·m², body frame, about the fixed point).
    ///
    /// # Errors
    /// [`LieError::NonFinite`] for a NaN/∞ entry; [`LieError::InvalidParameter`] when
    /// ‖J − Jᵀ‖_F/‖J‖_F exceeds [`INERTIA_SYMMETRY_TOLERANCE`] or J is not positive
    /// definite (the value reported is then its smallest eigenvalue).
    pub fn new(inertia: Matrix3<f64>) -> Result<Self, LieError> {
        check_finite("inertia matrix (column-major)", inertia.as_slice())?;
        let norm = inertia.norm();
        let asymmetry = (inertia - inertia.transpose()).norm();
        if asymmetry > INERTIA_SYMMETRY_TOLERANCE * norm {
            return Err(LieError::InvalidParameter {
                name: "inertia asymmetry ‖J − Jᵀ‖_F/‖J‖_F",
                value: asymmetry / norm,
                requirement: "≤ 1e-12 (J symmetric)",
            });
        }
        let inertia = (inertia + inertia.transpose()) * 0.5;
        let smallest = inertia.symmetric_eigenvalues().min();
        let inertia_inverse = inertia.cholesky().map(|c| c.inverse());
        match inertia_inverse {
            Some(inv) if smallest > 0.0 && inv.iter().all(|v| v.is_finite()) => Ok(Self {
                inertia,
                inertia_inverse: (inv + inv.transpose()) * 0.5,
            }),
            _ => Err(LieError::InvalidParameter {
                name: "smallest eigenvalue of the inertia matrix",
                value: smallest,
                requirement: "> 0 (J positive definite)",
            }),
        }
    }

    /// A body whose principal axes are the body axes: J = diag(`moments`) (kg·m²).
    ///
    /// # Errors
    /// As [`RigidBody::new`].
    pub fn from_principal_moments(moments: Vector3<f64>) -> Result<Self, LieError> {
        Self::new(Matrix3::from_diagonal(&moments))
    }

    /// The inertia J (kg·m², body frame).
    pub fn inertia(&self) -> &Matrix3<f64> {
        &self.inertia
    }

    /// Its inverse J⁻¹ (1/(kg·m²)).
    pub fn inertia_inverse(&self) -> &Matrix3<f64> {
        &self.inertia_inverse
    }

    /// Kinetic energy ½ωᵀJω (J) for the body angular velocity `omega` (rad/s).
    pub fn kinetic_energy(&self, omega: &Vector3<f64>) -> f64 {
        0.5 * omega.dot(&(self.inertia * omega))
    }

    /// Body angular momentum Π = Jω (kg·m²/s).
    pub fn body_angular_momentum(&self, omega: &Vector3<f64>) -> Vector3<f64> {
        self.inertia * omega
    }

    /// Body angular velocity ω = J⁻¹Π (rad/s) from the body angular momentum (kg·m²/s).
    ///
    /// One step of iterative refinement (ω += J⁻¹(Π − Jω)) makes the round trip
    /// Π → ω → Jω unbiased: with the rounded J⁻¹ alone, J·J⁻¹ = I + E for a fixed E of
    /// size ε, and an integrator that converts every step would scale |Π| by the same
    /// factor each step — a linear drift of ~1e-11 over 1e5 steps in the invariants.
    pub fn angular_velocity_from_momentum(&self, momentum: &Vector3<f64>) -> Vector3<f64> {
        let omega = self.inertia_inverse * momentum;
        omega + self.inertia_inverse * (momentum - self.inertia * omega)
    }

    /// Spatial (world-frame) angular momentum R J ω (kg·m²/s), conserved when τ = 0.
    pub fn spatial_angular_momentum(&self, state: &RigidBodyState) -> Vector3<f64> {
        state.rotation.act(&(self.inertia * state.angular_velocity))
    }

    /// Euler's equations: ω' = J⁻¹(τ − ω × Jω) (rad/s²) for body-frame ω (rad/s) and
    /// τ (N·m).
    pub fn angular_acceleration(
        &self,
        omega: &Vector3<f64>,
        torque: &Vector3<f64>,
    ) -> Vector3<f64> {
        self.inertia_inverse * (torque - omega.cross(&(self.inertia * omega)))
    }
}

/// The state of a rigid body with a fixed point.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RigidBodyState {
    /// Orientation R = world_from_body: maps body-frame vectors to the world frame.
    pub rotation: SO3,
    /// Angular velocity ω in the body frame (rad/s), so that R' = R ω^.
    pub angular_velocity: Vector3<f64>,
}

impl RigidBodyState {
    /// A state from its orientation (world_from_body) and body angular velocity (rad/s).
    pub fn new(rotation: SO3, angular_velocity: Vector3<f64>) -> Self {
        Self {
            rotation,
            angular_velocity,
        }
    }
}

/// A torque τ(t, R, ω) about the fixed point, in the body frame (N·m).
///
/// Implemented by every closure `Fn(f64, &SO3, &Vector3<f64>) -> Vector3<f64>` (arguments:
/// time in s, R = world_from_body, body ω in rad/s), which is treated as possibly
/// velocity dependent; wrap a torque that depends on (t, R) only in [`ConfigurationTorque`]
/// to let [`Lgvi`] skip its fixed-point iteration. A non-finite torque makes the step fail
/// with [`LieError::NonFinite`].
pub trait Torque {
    /// τ (N·m, body frame) at time `t` (s), orientation `rotation` (world_from_body) and body
    /// angular velocity `angular_velocity` (rad/s).
    fn torque(&self, t: f64, rotation: &SO3, angular_velocity: &Vector3<f64>) -> Vector3<f64>;

    /// Whether τ may depend on ω. `false` promises that it does not; the default is `true`.
    fn depends_on_velocity(&self) -> bool {
        true
    }
}

impl<F> Torque for F
where
    F: Fn(f64, &SO3, &Vector3<f64>) -> Vector3<f64>,
{
    fn torque(&self, t: f64, rotation: &SO3, angular_velocity: &Vector3<f64>) -> Vector3<f64> {
        self(t, rotation, angular_velocity)
    }
}

/// No torque: the free rigid body (Euler–Poinsot motion).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct FreeBody;

impl Torque for FreeBody {
    fn torque(&self, _t: f64, _rotation: &SO3, _omega: &Vector3<f64>) -> Vector3<f64> {
        Vector3::zeros()
    }
    fn depends_on_velocity(&self) -> bool {
        false
    }
}

/// A torque τ(t, R) that does not depend on the angular velocity, from a closure
/// `Fn(f64, &SO3) -> Vector3<f64>` (time in s, R = world_from_body; τ in N·m, body frame).
#[derive(Debug, Clone, Copy)]
pub struct ConfigurationTorque<F>(pub F);

impl<F> Torque for ConfigurationTorque<F>
where
    F: Fn(f64, &SO3) -> Vector3<f64>,
{
    fn torque(&self, t: f64, rotation: &SO3, _omega: &Vector3<f64>) -> Vector3<f64> {
        (self.0)(t, rotation)
    }
    fn depends_on_velocity(&self) -> bool {
        false
    }
}

/// Uniform gravity on a body hanging from its fixed point (the heavy top, or 3-D pendulum).
///
/// The world axis e₃ points up. With ρ the centre of mass in the body frame the potential is
/// U(R) = m g e₃ᵀRρ and the torque M = −∂U/∂R = m g (Rᵀe₃) × ρ (Lee, Leok & McClamroch
/// 2005, 3-D pendulum).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GravityTorque {
    /// Weight m·g (N).
    pub weight: f64,
    /// Centre of mass relative to the fixed point, body frame (m).
    pub com_in_body: Vector3<f64>,
}

impl GravityTorque {
    /// Potential energy m g e₃ᵀRρ (J) at orientation `rotation` (world_from_body).
    pub fn potential_energy(&self, rotation: &SO3) -> f64 {
        self.weight * rotation.act(&self.com_in_body).z
    }
}

impl Torque for GravityTorque {
    fn torque(&self, _t: f64, rotation: &SO3, _omega: &Vector3<f64>) -> Vector3<f64> {
        let up_in_body = rotation.inverse().act(&Vector3::z());
        up_in_body.cross(&self.com_in_body) * self.weight
    }
    fn depends_on_velocity(&self) -> bool {
        false
    }
}

/// A one-step method for the rigid body with a fixed point.
pub trait Integrator {
    /// Advances `state` from time `t` (s) by the step `h` (s).
    ///
    /// # Arguments
    /// * `body` — the inertia.
    /// * `torque` — τ(t, R, ω) in the body frame (N·m).
    /// * `t` — time of `state` (s).
    /// * `state` — R = world_from_body and body ω (rad/s) at `t`.
    /// * `h` — step (s), finite and > 0.
    ///
    /// # Returns
    /// The state at `t + h`.
    ///
    /// # Errors
    /// [`LieError::InvalidParameter`] for `h` ≤ 0 or non-finite, [`LieError::NonFinite`] for
    /// a non-finite `t`, ω or torque (or a step so large that the result overflowed),
    /// [`LieError::NoConvergence`] when an implicit solve fails.
    fn step<T: Torque + ?Sized>(
        &self,
        body: &RigidBody,
        torque: &T,
        t: f64,
        state: &RigidBodyState,
        h: f64,
    ) -> Result<RigidBodyState, LieError>;

    /// Runs `n_steps` steps of size `h` (s) from `state0` at `t0` (s), calling
    /// `observe(k, t_k, &state_k)` for k = 0 (the initial state) up to `n_steps`, and returns
    /// the last state. Step k starts at t₀ + k·h (no accumulated time round-off). Used by
    /// [`integrate`] and [`integrate_with`]; the provided method repeats
    /// [`Integrator::step`], a method may carry extra state between steps.
    ///
    /// # Errors
    /// As [`Integrator::step`]; `observe` has then seen the states before the failing step.
    #[allow(clippy::too_many_arguments)]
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
        let mut state = *state0;
        observe(0, t0, &state);
        for k in 0..n_steps {
            state = self.step(body, torque, t0 + k as f64 * h, &state, h)?;
            observe(k + 1, t0 + (k + 1) as f64 * h, &state);
        }
        Ok(state)
    }
}

/// The integrators, for choosing one at run time.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Method {
    /// The Lie-group variational integrator, order 2, with its solver settings.
    Lgvi(Lgvi),
    /// Runge–Kutta–Munthe-Kaas with the classical RK4 tableau, order 4.
    Rkmk4,
    /// Crouch–Grossman, order 3.
    CrouchGrossman3,
}

impl Integrator for Method {
    fn step<T: Torque + ?Sized>(
        &self,
        body: &RigidBody,
        torque: &T,
        t: f64,
        state: &RigidBodyState,
        h: f64,
    ) -> Result<RigidBodyState, LieError> {
        match self {
            Method::Lgvi(lgvi) => lgvi.step(body, torque, t, state, h),
            Method::Rkmk4 => Rkmk4.step(body, torque, t, state, h),
            Method::CrouchGrossman3 => CrouchGrossman3.step(body, torque, t, state, h),
        }
    }

    fn run<T, C>(
        &self,
        body: &RigidBody,
        torque: &T,
        t0: f64,
        state0: &RigidBodyState,
        h: f64,
        n_steps: usize,
        observe: C,
    ) -> Result<RigidBodyState, LieError>
    where
        T: Torque + ?Sized,
        C: FnMut(usize, f64, &RigidBodyState),
    {
        match self {
            Method::Lgvi(lgvi) => lgvi.run(body, torque, t0, state0, h, n_steps, observe),
            Method::Rkmk4 => Rkmk4.run(body, torque, t0, state0, h, n_steps, observe),
            Method::CrouchGrossman3 => {
                CrouchGrossman3.run(body, torque, t0, state0, h, n_steps, observe)
            }
        }
    }
}

/// Integrates `n_steps` steps of size `h` (s) from `state0` at `t0` (s) and returns the state
/// at `t0 + n_steps·h`. Step k starts at t₀ + k·h (no accumulated time round-off).
///
/// # Errors
/// The first error of a step (see [`Integrator::step`]); `h` and `t0` are checked before the
/// first step.
///
/// # Example
/// A free body spinning about a principal axis keeps its angular velocity. The LGVI turns it
/// by θ with sin θ = hω per step (step 1 of the scheme, about a principal axis), so 100
/// steps of 0.01 s at 1 rad/s about z turn it by 100·asin(0.01) ≈ 1.0000167 rad.
/// ```
/// use liegroup::integrators::{integrate, FreeBody, Lgvi, RigidBody, RigidBodyState};
/// use liegroup::SO3;
/// use nalgebra::Vector3;
/// let body = RigidBody::from_principal_moments(Vector3::new(2.0, 1.0, 0.5)).unwrap();
/// let start = RigidBodyState::new(SO3::identity(), Vector3::new(0.0, 0.0, 1.0));
/// let end = integrate(&Lgvi::default(), &body, &FreeBody, 0.0, &start, 0.01, 100).unwrap();
/// let turned = end.rotation.log();
/// assert!((turned.z - 100.0 * 0.01f64.asin()).abs() < 1e-13);
/// assert!(turned.x == 0.0 && turned.y == 0.0);
/// assert!((end.angular_velocity - start.angular_velocity).norm() < 1e-15);
/// ```
pub fn integrate<I, T>(
    integrator: &I,
    body: &RigidBody,
    torque: &T,
    t0: f64,
    state0: &RigidBodyState,
    h: f64,
    n_steps: usize,
) -> Result<RigidBodyState, LieError>
where
    I: Integrator + ?Sized,
    T: Torque + ?Sized,
{
    integrate_with(
        integrator,
        body,
        torque,
        t0,
        state0,
        h,
        n_steps,
        |_, _, _| {},
    )
}

/// As [`integrate`], calling `observe(k, t_k, &state_k)` for k = 0 (the initial state) up to
/// `n_steps`, so that a caller can record a trajectory or monitor invariants without this
/// function allocating. Prefer it (or [`integrate`]) to repeated [`Integrator::step`]
/// calls: [`Lgvi`] then carries Π = Jω between steps (see [`Lgvi::run`]).
///
/// # Errors
/// As [`integrate`]; `observe` has then seen the states before the failing step.
#[allow(clippy::too_many_arguments)]
pub fn integrate_with<I, T, C>(
    integrator: &I,
    body: &RigidBody,
    torque: &T,
    t0: f64,
    state0: &RigidBodyState,
    h: f64,
    n_steps: usize,
    observe: C,
) -> Result<RigidBodyState, LieError>
where
    I: Integrator + ?Sized,
    T: Torque + ?Sized,
    C: FnMut(usize, f64, &RigidBodyState),
{
    integrator.run(body, torque, t0, state0, h, n_steps, observe)
}

/// Checks a step size: finite and > 0.
pub(crate) fn check_step(h: f64) -> Result<(), LieError> {
    if h.is_finite() && h > 0.0 {
        Ok(())
    } else {
        Err(LieError::InvalidParameter {
            name: "step h (s)",
            value: h,
            requirement: "finite and > 0",
        })
    }
}

/// Checks the inputs common to every step: h, t and ω.
pub(crate) fn check_step_inputs(t: f64, state: &RigidBodyState, h: f64) -> Result<(), LieError> {
    check_step(h)?;
    check_finite("time t", &[t])?;
    check_finite("angular velocity", state.angular_velocity.as_slice())
}

/// Evaluates the torque and refuses a non-finite value.
pub(crate) fn eval_torque<T: Torque + ?Sized>(
    torque: &T,
    t: f64,
    rotation: &SO3,
    omega: &Vector3<f64>,
) -> Result<Vector3<f64>, LieError> {
    let tau = torque.torque(t, rotation, omega);
    match tau.iter().position(|v| !v.is_finite()) {
        None => Ok(tau),
        Some(i) => Err(LieError::NonFinite {
            what: format!("torque at t = {t} s, component {i}"),
            value: tau[i],
        }),
    }
}

/// The rotation with its quaternion renormalised. Products of unit quaternions lose unit
/// norm by a random walk of ~ε per product; renormalising every step keeps ‖RᵀR − I‖ at
/// round-off over any number of steps.
pub(crate) fn renormalized(r: SO3) -> SO3 {
    SO3::from_unit_quaternion(UnitQuaternion::new_normalize(r.quaternion().into_inner()))
}

/// Refuses a step result that overflowed (a step far too large for the motion).
pub(crate) fn check_result(
    method: &str,
    state: RigidBodyState,
) -> Result<RigidBodyState, LieError> {
    let q = state.rotation.quaternion().coords;
    let values = [
        q.x,
        q.y,
        q.z,
        q.w,
        state.angular_velocity.x,
        state.angular_velocity.y,
        state.angular_velocity.z,
    ];
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(state),
        Some(i) => Err(LieError::NonFinite {
            what: format!(
                "{method} step result (quaternion xyzw, then ω), entry {i}; step too large?"
            ),
            value: values[i],
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inertia_validation() {
        let bad = |m: Matrix3<f64>| RigidBody::new(m).unwrap_err();
        assert!(matches!(
            bad(Matrix3::from_diagonal(&Vector3::new(1.0, 0.0, 1.0))),
            LieError::InvalidParameter { value, .. } if value == 0.0
        ));
        assert!(matches!(
            bad(Matrix3::new(1.0, 2.0, 0.0, 2.0, 1.0, 0.0, 0.0, 0.0, 1.0)),
            LieError::InvalidParameter { value, .. } if (value + 1.0).abs() < 1e-14
        ));
        assert!(matches!(
            bad(Matrix3::new(1.0, 0.1, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)),
            LieError::InvalidParameter { name, .. } if name.contains("asymmetry")
        ));
        let mut nan = Matrix3::identity();
        nan[(1, 2)] = f64::NAN;
        assert!(matches!(bad(nan), LieError::NonFinite { .. }));
        // a full SPD matrix is accepted and inverted
        let j = Matrix3::new(2.0, 0.3, -0.1, 0.3, 1.0, 0.2, -0.1, 0.2, 0.7);
        let body = RigidBody::new(j).unwrap();
        assert!((body.inertia_inverse() * j - Matrix3::identity()).norm() < 1e-14);
    }

    #[test]
    fn serde_round_trip_validates() {
        let body = RigidBody::from_principal_moments(Vector3::new(2.0, 1.0, 2.0 / 3.0)).unwrap();
        let json = serde_json::to_string(&body).unwrap();
        let back: RigidBody = serde_json::from_str(&json).unwrap();
        assert_eq!(back, body);
        let bad = r#"{"inertia":[[1,0,0],[0,-1,0],[0,0,1]]}"#;
        assert!(serde_json::from_str::<RigidBody>(bad).is_err());
        let state = RigidBodyState::new(
            SO3::exp(&Vector3::new(0.1, 0.2, 0.3)),
            Vector3::new(1.0, 2.0, 3.0),
        );
        let back: RigidBodyState =
            serde_json::from_str(&serde_json::to_string(&state).unwrap()).unwrap();
        assert!((back.rotation.matrix() - state.rotation.matrix()).norm() < 1e-15);
        assert_eq!(back.angular_velocity, state.angular_velocity);
    }

    #[test]
    fn gravity_torque_is_minus_gradient_of_potential() {
        // dU(R exp(εη))/dε = −η·M
        let g = GravityTorque {
            weight: 9.81,
            com_in_body: Vector3::new(0.1, -0.2, 0.3),
        };
        let r = SO3::exp(&Vector3::new(0.3, -0.2, 0.1));
        let m = g.torque(0.0, &r, &Vector3::zeros());
        let e = 1e-6;
        for i in 0..3 {
            let eta = Vector3::ith(i, e);
            let du = (g.potential_energy(&r.plus(&eta)) - g.potential_energy(&r.plus(&-eta)))
                / (2.0 * e);
            assert!((du + m[i]).abs() < 1e-8, "component {i}: {du} vs {}", -m[i]);
        }
    }
}
