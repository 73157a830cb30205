//! Joint and frame Jacobians, and the frame Jacobian's time derivative times v.

use crate::SkeletonError;
use crate::crba::world_subspaces;
use crate::data::{Data, check_data, check_q, check_v};
use crate::kinematics::{
    ReferenceFrame, frame_acceleration_unchecked, frame_pose_unchecked, motion_pass, position_pass,
};
use crate::model::Model;
use crate::spatial::Motion;
use nalgebra::{DVector, Matrix6xX};

/// World-frame joint Jacobian into `data.jacobian` (6 × nv): column k is the spatial motion
/// (linear part: velocity of the body point at the world origin) per unit v_k.
///
/// `q`: configuration (dim nq). Also leaves poses current.
///
/// # Errors
/// Wrong length, non-finite entries, zero quaternions.
///
/// # Example
/// ```
/// # use skeleton::{Model, Data, compute_joint_jacobians};
/// # use nalgebra::DVector;
/// let model = Model::from_json(r#"{"bodies": [{"name": "bob", "mass": 1.0,
///     "inertia": [0.1, 0.1, 0.1, 0, 0, 0],
///     "joint": {"name": "hinge", "parent": "world", "type": "revolute", "axis": [1, 0, 0],
///               "parent_offset": {"translation": [0, 2, 0]}}}]}"#).unwrap();
/// let mut data = Data::new(&model);
/// let j = compute_joint_jacobians(&model, &mut data, &DVector::zeros(1)).unwrap();
/// // rotation about x through p = (0, 2, 0): the world-origin point moves at ω × (0 − p) = (0, 0, −2)
/// assert_eq!(j.column(0).iter().copied().collect::<Vec<_>>(), vec![0.0, 0.0, -2.0, 1.0, 0.0, 0.0]);
/// ```
pub fn compute_joint_jacobians<'a>(
    model: &Model,
    data: &'a mut Data,
    q: &DVector<f64>,
) -> Result<&'a Matrix6xX<f64>, SkeletonError> {
    check_data(model, data)?;
    check_q(model, q)?;
    position_pass(model, data, q.as_slice());
    world_subspaces(model, data);
    Ok(&data.jacobian)
}

/// Jacobian of frame f (6 × nv, into `out`): the frame's spatial velocity in `reference`
/// is `out · v`. Columns of joints not supporting the frame are zero.
///
/// Precondition: [`compute_joint_jacobians`] (or [`crba`](crate::crba)/[`aba`](crate::aba))
/// current for the configuration of interest.
///
/// # Errors
/// `out` not 6 × nv, or `f` out of range.
///
/// # Example
/// A frame 1 m from a hinge about x: in world-aligned axes at the frame origin, a unit hinge
/// rate moves it at 1 m/s along the tangent.
/// ```
/// # use skeleton::{Model, Data, compute_joint_jacobians, frame_jacobian, ReferenceFrame};
/// # use nalgebra::{DVector, Matrix6xX};
/// let model = Model::from_json(r#"{"bodies": [{"name": "bob", "mass": 1.0,
///     "inertia": [0.1, 0.1, 0.1, 0, 0, 0],
///     "joint": {"name": "hinge", "parent": "world", "type": "revolute", "axis": [1, 0, 0]}}],
///   "frames": [{"name": "tip", "body": "bob", "placement": {"translation": [0, 0, -1]}}]}"#).unwrap();
/// let mut data = Data::new(&model);
/// compute_joint_jacobians(&model, &mut data, &DVector::zeros(1)).unwrap();
/// let mut j = Matrix6xX::zeros(1);
/// frame_jacobian(&model, &data, model.frame_index("tip").unwrap(), ReferenceFrame::LocalWorldAligned, &mut j).unwrap();
/// assert_eq!(j.column(0).iter().copied().collect::<Vec<_>>(), vec![0.0, 1.0, 0.0, 1.0, 0.0, 0.0]);
/// ```
pub fn frame_jacobian(
    model: &Model,
    data: &Data,
    f: usize,
    reference: ReferenceFrame,
    out: &mut Matrix6xX<f64>,
) -> Result<(), SkeletonError> {
    check_data(model, data)?;
    if out.ncols() != model.nv() {
        return Err(SkeletonError::DimensionMismatch {
            what: "frame Jacobian columns",
            expected: model.nv(),
            got: out.ncols(),
        });
    }
    if f >= model.frames.len() {
        return Err(SkeletonError::UnknownFrame {
            name: format!("#{f}"),
        });
    }
    out.fill(0.0);
    let x = frame_pose_unchecked(model, data, f);
    let mut b = model.frames[f].body;
    while b != 0 {
        let iv = model.idx_v[b];
        for c in iv..iv + model.joints[b].nv() {
            let m = Motion::from_vector(&data.jacobian.column(c).into_owned());
            let e = match reference {
                ReferenceFrame::World => m,
                ReferenceFrame::Local => x.inv_act_motion(&m),
                ReferenceFrame::LocalWorldAligned => {
                    Motion::new(m.linear + m.angular.cross(&x.translation), m.angular)
                }
            };
            out.set_column(c, &e.to_vector());
        }
        b = model.parent[b];
    }
    Ok(())
}

/// J̇(q, v)·v of frame f in `reference`: the frame's spatial acceleration at (q, v) with
/// q̈ = 0 and no gravity (for `LocalWorldAligned`, the linear part is the classical
/// acceleration of the frame origin). Runs a kinematic pass: leaves poses, velocities and
/// accelerations (for q̈ = 0) current.
///
/// # Errors
/// Wrong lengths, non-finite entries, `f` out of range.
///
/// # Example
/// A point 1 m from a hinge spinning at 2 rad/s has centripetal acceleration ω² r = 4 m/s².
/// ```
/// # use skeleton::{Model, Data, frame_jdot_v, ReferenceFrame};
/// # use nalgebra::DVector;
/// let model = Model::from_json(r#"{"bodies": [{"name": "bob", "mass": 1.0,
///     "inertia": [0.1, 0.1, 0.1, 0, 0, 0],
///     "joint": {"name": "hinge", "parent": "world", "type": "revolute", "axis": [1, 0, 0],
///               "child_offset": {"translation": [0, 0, 1]}}}]}"#).unwrap();
/// let mut data = Data::new(&model);
/// let f = model.frame_index("bob").unwrap();
/// let a = frame_jdot_v(&model, &mut data, f, ReferenceFrame::LocalWorldAligned,
///     &DVector::zeros(1), &DVector::from_vec(vec![2.0])).unwrap();
/// assert!((a.linear - nalgebra::Vector3::new(0.0, 0.0, 4.0)).norm() < 1e-14);
/// ```
pub fn frame_jdot_v(
    model: &Model,
    data: &mut Data,
    f: usize,
    reference: ReferenceFrame,
    q: &DVector<f64>,
    v: &DVector<f64>,
) -> Result<Motion, SkeletonError> {
    check_data(model, data)?;
    check_q(model, q)?;
    check_v(model, v, "v")?;
    if f >= model.frames.len() {
        return Err(SkeletonError::UnknownFrame {
            name: format!("#{f}"),
        });
    }
    motion_pass(model, data, q.as_slice(), v.as_slice(), None);
    Ok(frame_acceleration_unchecked(model, data, f, reference))
}
