//! The reusable workspace [`Data`]: everything an algorithm writes, sized once by
//! [`Data::new`]. Per-body vectors have length `nbody + 1` (entry 0 is the world).

use crate::SkeletonError;
use crate::model::Model;
use crate::spatial::{Force, Motion, Transform};
use nalgebra::{DMatrix, DVector, Matrix3xX, Matrix6, Matrix6xX, Vector3};
use serde::{Deserialize, Serialize};

/// Workspace for one [`Model`]. Create once with [`Data::new`]; algorithms overwrite its
/// fields and never allocate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Data {
    /// Pose of body i's joint frame M in its parent's joint frame (Pinocchio `liMi`).
    pub parent_from_body: Vec<Transform>,
    /// Pose of body i's joint frame M in the world (Pinocchio `oMi`).
    pub world_from_body: Vec<Transform>,
    /// Spatial velocity of body i in its joint frame M (m/s, rad/s).
    pub velocity: Vec<Motion>,
    /// Spatial acceleration of body i in M, gravity excluded (m/s², rad/s²).
    pub acceleration: Vec<Motion>,
    /// RNEA: spatial force transmitted by joint i from the parent to body i, in M (N, N·m).
    pub force: Vec<Force>,
    /// Joint velocities v_J = S q̇ in M.
    pub joint_velocity: Vec<Motion>,
    /// Joint bias accelerations c_J = Ṡ q̇ in M.
    pub joint_bias: Vec<Motion>,
    /// Motion subspaces S, column k for velocity index k, in the owning joint's M (6 × nv).
    pub motion_subspace: Matrix6xX<f64>,
    /// World-frame joint Jacobian: column k is the spatial motion (linear at the world
    /// origin, angular) of the body owning dof k per unit of v_k (6 × nv).
    pub jacobian: Matrix6xX<f64>,
    /// Generalised forces from [`rnea`](crate::rnea) (N·m or N), length nv.
    pub tau: DVector<f64>,
    /// Nonlinear effects C(q, v) v + g(q) from [`nonlinear_effects`](crate::nonlinear_effects), length nv.
    pub nle: DVector<f64>,
    /// Generalised gravity g(q) from [`gravity_torques`](crate::gravity_torques), length nv.
    pub gravity_torques: DVector<f64>,
    /// Joint-space mass matrix M(q) from [`crba`](crate::crba), nv × nv, both triangles.
    pub mass_matrix: DMatrix<f64>,
    /// Joint accelerations from [`aba`](crate::aba) or [`forward_dynamics`](crate::forward_dynamics), length nv.
    pub ddq: DVector<f64>,
    /// Centre of mass of the whole model in the world (m).
    pub com: Vector3<f64>,
    /// Centre-of-mass Jacobian (world, 3 × nv).
    pub com_jacobian: Matrix3xX<f64>,
    /// Mass of each body's subtree (kg).
    pub subtree_mass: Vec<f64>,
    /// Centre of mass of each body's subtree in the world (m).
    pub subtree_com: Vec<Vector3<f64>>,
    /// Kinetic energy from [`kinetic_energy`](crate::kinetic_energy) (J).
    pub kinetic_energy: f64,
    /// Potential energy from [`potential_energy`](crate::potential_energy) (J).
    pub potential_energy: f64,
    // workspaces
    pub(crate) accel_gravity: Vec<Motion>,
    pub(crate) world_inertia: Vec<Matrix6<f64>>,
    pub(crate) world_velocity: Vec<Motion>,
    pub(crate) world_bias_acc: Vec<Motion>,
    pub(crate) world_bias_force: Vec<Force>,
    pub(crate) world_acc: Vec<Motion>,
    pub(crate) aba_u: Matrix6xX<f64>,
    pub(crate) aba_dinv: Vec<Matrix6<f64>>,
    pub(crate) aba_uvec: DVector<f64>,
    /// tree-sparse factor M = Lᵀ D L, packed: row k holds D_k then L_kj for the ancestors j
    /// of dof k, nearest first
    pub(crate) ldl_rows: Vec<f64>,
}

impl Data {
    /// Allocates the workspace for `model`.
    pub fn new(model: &Model) -> Data {
        let n = model.nbody() + 1;
        let nv = model.nv();
        let mut d = Data {
            parent_from_body: vec![Transform::identity(); n],
            world_from_body: vec![Transform::identity(); n],
            velocity: vec![Motion::zero(); n],
            acceleration: vec![Motion::zero(); n],
            force: vec![Force::zero(); n],
            joint_velocity: vec![Motion::zero(); n],
            joint_bias: vec![Motion::zero(); n],
            motion_subspace: Matrix6xX::zeros(nv),
            jacobian: Matrix6xX::zeros(nv),
            tau: DVector::zeros(nv),
            nle: DVector::zeros(nv),
            gravity_torques: DVector::zeros(nv),
            mass_matrix: DMatrix::zeros(nv, nv),
            ddq: DVector::zeros(nv),
            com: Vector3::zeros(),
            com_jacobian: Matrix3xX::zeros(nv),
            subtree_mass: vec![0.0; n],
            subtree_com: vec![Vector3::zeros(); n],
            kinetic_energy: 0.0,
            potential_energy: 0.0,
            accel_gravity: vec![Motion::zero(); n],
            world_inertia: vec![Matrix6::zeros(); n],
            world_velocity: vec![Motion::zero(); n],
            world_bias_acc: vec![Motion::zero(); n],
            world_bias_force: vec![Force::zero(); n],
            world_acc: vec![Motion::zero(); n],
            aba_u: Matrix6xX::zeros(nv),
            aba_dinv: vec![Matrix6::zeros(); n],
            aba_uvec: DVector::zeros(nv),
            ldl_rows: vec![0.0; model.dof_row_offset[nv]],
        };
        // the motion subspaces of constant-S joints never change: fill them once
        let q = crate::configuration::neutral(model);
        crate::kinematics::position_pass(model, &mut d, q.as_slice());
        d
    }
}

/// Index of the body owning velocity index k (error messages only).
fn body_of_v(model: &Model, k: usize) -> usize {
    model.dof_body.get(k).copied().unwrap_or(0)
}

fn body_of_q(model: &Model, k: usize) -> usize {
    (1..=model.nbody())
        .rev()
        .find(|&i| model.idx_q[i] <= k)
        .unwrap_or(0)
}

/// Checks that `data` was made for `model` (sizes only).
pub(crate) fn check_data(model: &Model, data: &Data) -> Result<(), SkeletonError> {
    if data.velocity.len() != model.nbody() + 1
        || data.tau.len() != model.nv()
        || data.ldl_rows.len() != model.dof_row_offset[model.nv()]
    {
        return Err(SkeletonError::DimensionMismatch {
            what: "data (made for another model): bodies",
            expected: model.nbody() + 1,
            got: data.velocity.len(),
        });
    }
    Ok(())
}

/// Checks q: length nq, finite entries, non-zero quaternions.
pub(crate) fn check_q(model: &Model, q: &DVector<f64>) -> Result<(), SkeletonError> {
    if q.len() != model.nq() {
        return Err(SkeletonError::DimensionMismatch {
            what: "q",
            expected: model.nq(),
            got: q.len(),
        });
    }
    if let Some(k) = q.iter().position(|x| !x.is_finite()) {
        let b = body_of_q(model, k);
        return Err(SkeletonError::NonFiniteState {
            what: "q",
            index: k,
            joint: model.joint_names[b].clone(),
            value: q[k],
        });
    }
    for i in 1..=model.nbody() {
        if let Some(o) = model.joints[i].quaternion_offset() {
            let s = model.idx_q[i] + o;
            let n = q.rows(s, 4).norm();
            if n < 1e-12 {
                return Err(SkeletonError::NonFiniteState {
                    what: "q (quaternion norm)",
                    index: s,
                    joint: model.joint_names[i].clone(),
                    value: n,
                });
            }
        }
    }
    Ok(())
}

/// Checks a velocity-sized vector: length nv, finite entries.
pub(crate) fn check_v(
    model: &Model,
    v: &DVector<f64>,
    what: &'static str,
) -> Result<(), SkeletonError> {
    if v.len() != model.nv() {
        return Err(SkeletonError::DimensionMismatch {
            what,
            expected: model.nv(),
            got: v.len(),
        });
    }
    if let Some(k) = v.iter().position(|x| !x.is_finite()) {
        let b = body_of_v(model, k);
        return Err(SkeletonError::NonFiniteState {
            what,
            index: k,
            joint: model.joint_names[b].clone(),
            value: v[k],
        });
    }
    Ok(())
}

/// Checks external forces: one per body including the world (entry 0 ignored), finite.
pub(crate) fn check_fext(model: &Model, f: &[Force]) -> Result<(), SkeletonError> {
    if f.len() != model.nbody() + 1 {
        return Err(SkeletonError::DimensionMismatch {
            what: "external forces",
            expected: model.nbody() + 1,
            got: f.len(),
        });
    }
    for (i, fi) in f.iter().enumerate() {
        if let Some(x) = fi.to_vector().iter().find(|x| !x.is_finite()) {
            return Err(SkeletonError::NonFiniteState {
                what: "external forces",
                index: i,
                joint: model.joint_names[i].clone(),
                value: *x,
            });
        }
    }
    Ok(())
}
