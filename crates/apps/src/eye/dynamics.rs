//! Inverse dynamics on SO(3), static optimisation of the six activations per frame, and the
//! forward check with the Lie-group variational integrator.
//!
//! * Inverse dynamics, body frame: τ = J ω̇ + ω × Jω − τ_tissue(R, ω), with the tissue's
//!   generalized forces Q(q, q̇) mapped to a body torque by τ = Rᵀ S⁻ᵀ Q (S the joint's
//!   world-axis matrix, ω_world = S q̇). The static optimisation works in the coordinates,
//!   as OpenSim does: τ_q = Sᵀ R τ_body + … = Σ r_qm F_m with r_qm = −∂L_m/∂q.
//! * Static optimisation: min Σ aₘ² subject to Σ r_qm (F_act,m aₘ + F_pas,m) = τ_q (3 rows),
//!   0 ≤ a ≤ 1, with F_act = F₀ f_L f_V cos α and F_pas = F₀ f_PE cos α from the Millard 2012
//!   curves at the current fibre length and speed (rigid tendon). [`ForceConvention::OpenSim`]
//!   drops F_pas, which is what OpenSim's `StaticOptimization` does (it overrides each
//!   muscle's force with a·F_act).
//! * Forward check: the same muscles with those activations (linear in time between frames)
//!   plus the tissue drive the globe through [`liegroup::integrators::Lgvi`]; the error is
//!   the rotation angle between the simulated and the planned orientation. The
//!   velocity-dependent terms (f_V, tissue damping) use the previous step's ω (see
//!   [`forward_check`]).

use std::cell::RefCell;

use liegroup::SO3;
use liegroup::integrators::{ConfigurationTorque, Integrator, Lgvi, RigidBodyState};
use nalgebra::{Matrix3, Vector3};
use optim::{ProblemBuilder, SolverSettings, SparseMatrix, StaticOptFrame, StaticOptModel};
use serde::{Deserialize, Serialize};

use super::EyeError;
use super::model::{EyePlant, PathData};
use super::motion::MotionFrame;

/// Which muscle forces static optimisation and the forward check use.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum ForceConvention {
    /// F = F_act·a + F_pas (passive fibre force included): the physical model, also used by
    /// the forward check.
    #[default]
    Physical,
    /// F = F_act·a with the model's control bounds (OpenSim's Millard muscle: 0.01 ≤ a ≤ 1) —
    /// OpenSim `StaticOptimization`'s convention, for the peer comparison.
    OpenSim,
}

/// Per-frame dynamics and static-optimisation results.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct FrameDynamics {
    /// Time (s).
    pub t: f64,
    /// Required body torque J ω̇ + ω × Jω − τ_tissue (N·m, body frame).
    pub torque_body: Vector3<f64>,
    /// Required generalized forces on the coordinates (N·m).
    pub torque_coordinates: Vector3<f64>,
    /// Tissue generalized forces (N·m).
    pub tissue: Vector3<f64>,
    /// Moment arms about the coordinates, r[m][k] (m).
    pub moment_arms: [[f64; 3]; 6],
    /// Musculotendon lengths (m).
    pub lengths: [f64; 6],
    /// Lengthening speeds (m/s).
    pub speeds: [f64; 6],
    /// Activations from static optimisation.
    pub activations: [f64; 6],
    /// Muscle forces (N).
    pub forces: [f64; 6],
    /// Largest torque-equation residual (N·m).
    pub torque_error: f64,
}

/// Reusable workspace of [`inverse_dynamics_and_static_optimization`].
pub struct DynamicsWorkspace {
    paths: PathData,
    builder: ProblemBuilder,
    model: StaticOptModel,
    model_opensim: StaticOptModel,
    frame: StaticOptFrame,
    settings: SolverSettings,
}

impl DynamicsWorkspace {
    /// A workspace for `plant`.
    ///
    /// # Errors
    /// [`EyeError::Optimization`] if the 3 × 6 matrix cannot be built (never for valid sizes).
    pub fn new(plant: &EyePlant) -> Result<Self, EyeError> {
        let frame = StaticOptFrame {
            moment_arms: SparseMatrix::from_dense_row_major(3, 6, &[0.0; 18])
                .map_err(opt_err(0.0))?,
            active_force: vec![0.0; 6],
            passive_force: vec![0.0; 6],
            generalized_forces: vec![0.0; 3],
            reserve_arms: None,
        };
        Ok(Self {
            paths: PathData::new(plant),
            builder: ProblemBuilder::new(6),
            model: StaticOptModel::new(3, 6),
            model_opensim: {
                let mut m = StaticOptModel::new(3, 6);
                m.min_activation = plant.muscles.iter().map(|m| m.control_range[0]).collect();
                m.max_activation = plant.muscles.iter().map(|m| m.control_range[1]).collect();
                m
            },
            frame,
            settings: SolverSettings {
                tol_gap_abs: 1e-12,
                tol_gap_rel: 1e-10,
                tol_feas: 1e-10,
                ..SolverSettings::default()
            },
        })
    }
}

fn opt_err(t: f64) -> impl Fn(optim::OptimError) -> EyeError {
    move |e| EyeError::Optimization {
        t,
        message: e.to_string(),
    }
}

/// Tissue body torque Rᵀ S⁻ᵀ Q and the generalized forces Q.
fn tissue_torque(
    plant: &EyePlant,
    r: &SO3,
    q: &[f64; 3],
    qdot: &[f64; 3],
    damping_scale: f64,
) -> Option<(Vector3<f64>, Vector3<f64>, Matrix3<f64>)> {
    let s = plant.world_axes(q);
    let qf = plant.tissue_forces(q, qdot, damping_scale);
    let tw = s.transpose().lu().solve(&qf)?;
    Some((r.inverse().act(&tw), qf, s))
}

/// Inverse dynamics and static optimisation of one frame.
///
/// # Errors
/// [`EyeError::Wrap`], [`EyeError::Muscle`] (e.g. a musculotendon shorter than its tendon),
/// [`EyeError::Optimization`] naming the time (infeasible: the muscles cannot produce the
/// torque within 0 ≤ a ≤ 1).
pub fn inverse_dynamics_and_static_optimization(
    plant: &EyePlant,
    frame: &MotionFrame,
    convention: ForceConvention,
    damping_scale: f64,
    ws: &mut DynamicsWorkspace,
) -> Result<FrameDynamics, EyeError> {
    let body = &plant.body;
    let j = body.inertia();
    let w = frame.omega;
    let inertial = j * frame.omega_dot + w.cross(&(j * w));
    let singular = || EyeError::InvalidPlan {
        what: "joint Jacobian singular at time (s)".into(),
        value: frame.t,
    };
    let (tissue_body, tissue_q, s) =
        tissue_torque(plant, &frame.rotation, &frame.q, &frame.qdot, damping_scale)
            .ok_or_else(singular)?;
    let torque_body = inertial - tissue_body;
    let torque_q = s.transpose() * frame.rotation.act(&torque_body);
    plant.evaluate_paths(&frame.rotation, &mut ws.paths)?;
    let w_world = frame.rotation.act(&w);
    let mut out = FrameDynamics {
        t: frame.t,
        torque_body,
        torque_coordinates: torque_q,
        tissue: tissue_q,
        ..FrameDynamics::default()
    };
    let mut dense = [0.0; 18];
    for (m, muscle) in plant.muscles.iter().enumerate() {
        let st = ws.paths.states[m];
        let arms = s.transpose() * st.moment_world;
        let speed = -st.moment_world.dot(&w_world);
        let aff = muscle
            .unit
            .force_affine(st.length, speed)
            .map_err(|e| EyeError::Muscle {
                muscle: muscle.short_name.clone(),
                message: format!("at t = {} s: {e}", frame.t),
            })?;
        for k in 0..3 {
            out.moment_arms[m][k] = arms[k];
            dense[k * 6 + m] = arms[k];
        }
        out.lengths[m] = st.length;
        out.speeds[m] = speed;
        ws.frame.active_force[m] = aff.gain;
        ws.frame.passive_force[m] = match convention {
            ForceConvention::Physical => aff.bias,
            ForceConvention::OpenSim => 0.0,
        };
    }
    ws.frame.moment_arms =
        SparseMatrix::from_dense_row_major(3, 6, &dense).map_err(opt_err(frame.t))?;
    ws.frame
        .generalized_forces
        .copy_from_slice(torque_q.as_slice());
    let model = match convention {
        ForceConvention::Physical => &ws.model,
        ForceConvention::OpenSim => &ws.model_opensim,
    };
    let res = optim::static_optimization_with(&mut ws.builder, model, &ws.frame, &ws.settings)
        .map_err(opt_err(frame.t))?;
    for m in 0..6 {
        // interior-point iterates sit strictly inside the bounds; clamp the 1e-9 excursions
        out.activations[m] = res.activations[m].clamp(0.0, 1.0);
        out.forces[m] = res.muscle_forces[m];
    }
    out.torque_error = res.max_torque_error;
    Ok(out)
}

/// Result of the forward check.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ForwardCheck {
    /// Time of each compared frame (s).
    pub t: Vec<f64>,
    /// Rotation angle between simulated and planned orientation (deg), per frame.
    pub error_deg: Vec<f64>,
    /// Largest error (deg).
    pub max_error_deg: f64,
    /// Integrator steps per frame.
    pub substeps: usize,
}

/// Integrates the globe forward from the first planned frame under the muscle forces of
/// `activations` (per frame, linear in time between frames) plus the tissue, with the LGVI
/// at `substeps` steps per frame, and compares with the plan.
///
/// # Errors
/// [`EyeError::Forward`] when a step fails (e.g. the state leaves the joint's coordinate
/// chart or a musculotendon goes slack), naming the time.
pub fn forward_check(
    plant: &EyePlant,
    frames: &[MotionFrame],
    activations: &[[f64; 6]],
    damping_scale: f64,
    substeps: usize,
) -> Result<ForwardCheck, EyeError> {
    let substeps = substeps.max(1);
    let n = frames.len().min(activations.len());
    if n < 2 {
        return Err(EyeError::Forward {
            t: 0.0,
            message: format!("needs at least 2 frames, got {n}"),
        });
    }
    let dt = frames[1].t - frames[0].t;
    let t0 = frames[0].t;
    let paths = RefCell::new(PathData::new(plant));
    let failure: RefCell<Option<String>> = RefCell::new(None);
    // the velocity-dependent muscle forces (f_V) are evaluated at the angular velocity of the
    // last completed step, which makes the torque configuration-only for the LGVI: its
    // fixed-point iteration on Π_{k+1} uses a tolerance relative to ‖Π‖ and cannot converge
    // while the eye is at rest (Π = 0). The lag is one step (h = 0.25 ms at 4 substeps).
    let last_omega = RefCell::new(frames[0].omega);
    let torque_at = |t: f64, r: &SO3| -> Vector3<f64> {
        let w_last = *last_omega.borrow();
        let w = &w_last;
        let x = ((t - t0) / dt).clamp(0.0, (n - 1) as f64);
        let i = (x.floor() as usize).min(n - 2);
        let f = x - i as f64;
        let mut paths = paths.borrow_mut();
        let fail = |msg: String| {
            failure.borrow_mut().get_or_insert(msg);
            Vector3::repeat(f64::NAN)
        };
        let q = match plant.coordinates(r) {
            Ok(q) => q,
            Err(e) => return fail(e.to_string()),
        };
        let s = plant.world_axes(&q);
        let w_world = r.act(w);
        let Some(qdot) = s.lu().solve(&w_world) else {
            return fail("joint Jacobian singular".into());
        };
        let qdot = [qdot.x, qdot.y, qdot.z];
        if let Err(e) = plant.evaluate_paths(r, &mut paths) {
            return fail(e.to_string());
        }
        let mut tw = Vector3::zeros();
        for (m, muscle) in plant.muscles.iter().enumerate() {
            let st = paths.states[m];
            let speed = -st.moment_world.dot(&w_world);
            let a = activations[i][m] * (1.0 - f) + activations[i + 1][m] * f;
            match muscle.unit.force_affine(st.length, speed) {
                Ok(aff) => tw += st.moment_world * aff.at(a),
                Err(e) => return fail(e.to_string()),
            }
        }
        let qf = plant.tissue_forces(&q, &qdot, damping_scale);
        let Some(tt) = s.transpose().lu().solve(&qf) else {
            return fail("joint Jacobian singular".into());
        };
        r.inverse().act(&(tw + tt))
    };
    let state0 = RigidBodyState::new(frames[0].rotation, frames[0].omega);
    let h = dt / substeps as f64;
    let mut error_deg = vec![0.0; n];
    let mut ts = vec![0.0; n];
    let lgvi = Lgvi {
        tolerance: 1e-13,
        max_iterations: 50,
    };
    let torque = ConfigurationTorque(torque_at);
    let result = lgvi.run(
        &plant.body,
        &torque,
        t0,
        &state0,
        h,
        (n - 1) * substeps,
        |k, t, s| {
            *last_omega.borrow_mut() = s.angular_velocity;
            if k % substeps == 0 {
                let i = k / substeps;
                ts[i] = t;
                error_deg[i] = frames[i].rotation.between(&s.rotation).angle().to_degrees();
            }
        },
    );
    if let Err(e) = result {
        let msg = failure.borrow().clone().unwrap_or_else(|| e.to_string());
        return Err(EyeError::Forward {
            t: ts.iter().copied().fold(0.0, f64::max),
            message: msg,
        });
    }
    let max_error_deg = error_deg.iter().copied().fold(0.0, f64::max);
    Ok(ForwardCheck {
        t: ts,
        error_deg,
        max_error_deg,
        substeps,
    })
}
