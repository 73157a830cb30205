//! Forward kinematics: poses, spatial velocities and accelerations of every body, and
//! frame poses/velocities/accelerations read from them.

use crate::SkeletonError;
use crate::data::{Data, check_data, check_q, check_v};
use crate::joint::{self, JointKind};
use crate::model::Model;
use crate::spatial::{Force, Motion, Transform};
use nalgebra::{DVector, Matrix6xX, Vector3};

/// S·x for joint `kind` whose S columns start at `col` (x: the joint's nv entries).
#[inline]
pub(crate) fn s_mul(kind: &JointKind, s: &Matrix6xX<f64>, col: usize, x: &[f64]) -> Motion {
    match kind {
        JointKind::Revolute { axis } => Motion::new(Vector3::zeros(), axis * x[0]),
        JointKind::Prismatic { axis } => Motion::new(axis * x[0], Vector3::zeros()),
        JointKind::Spherical => Motion::new(Vector3::zeros(), Vector3::new(x[0], x[1], x[2])),
        JointKind::Free => Motion::new(
            Vector3::new(x[0], x[1], x[2]),
            Vector3::new(x[3], x[4], x[5]),
        ),
        JointKind::Weld => Motion::zero(),
        _ => {
            let mut m = nalgebra::Vector6::zeros();
            for (k, xk) in x.iter().enumerate() {
                m += s.column(col + k) * *xk;
            }
            Motion::from_vector(&m)
        }
    }
}

/// out = Sᵀ f for joint `kind` whose S columns start at `col`.
#[inline]
pub(crate) fn s_tr_mul(
    kind: &JointKind,
    s: &Matrix6xX<f64>,
    col: usize,
    f: &Force,
    out: &mut [f64],
) {
    match kind {
        JointKind::Revolute { axis } => out[0] = axis.dot(&f.angular),
        JointKind::Prismatic { axis } => out[0] = axis.dot(&f.linear),
        JointKind::Spherical => out.copy_from_slice(f.angular.as_slice()),
        JointKind::Free => {
            out[..3].copy_from_slice(f.linear.as_slice());
            out[3..].copy_from_slice(f.angular.as_slice());
        }
        JointKind::Weld => {}
        _ => {
            let fv = f.to_vector();
            for (k, o) in out.iter_mut().enumerate() {
                *o = s.column(col + k).dot(&fv);
            }
        }
    }
}

/// Poses (parent_from_body, world_from_body) and motion subspaces; no checks.
pub(crate) fn position_pass(model: &Model, data: &mut Data, q: &[f64]) {
    for i in 1..=model.nbody() {
        let (iq, iv) = (model.idx_q[i], model.idx_v[i]);
        let kind = &model.joints[i];
        let (xj, _, _) = joint::calc(
            kind,
            &q[iq..iq + kind.nq()],
            None,
            &mut data.motion_subspace,
            iv,
        );
        let li = model.joint_placement[i].compose(&xj);
        data.parent_from_body[i] = li;
        data.world_from_body[i] = data.world_from_body[model.parent[i]].compose(&li);
    }
}

/// Poses, velocities and (if `a` is given, else with q̈ = 0) accelerations without gravity.
pub(crate) fn motion_pass(model: &Model, data: &mut Data, q: &[f64], v: &[f64], a: Option<&[f64]>) {
    for i in 1..=model.nbody() {
        let (iq, iv) = (model.idx_q[i], model.idx_v[i]);
        let kind = &model.joints[i];
        let nv = kind.nv();
        let (xj, vj, cj) = joint::calc(
            kind,
            &q[iq..iq + kind.nq()],
            Some(&v[iv..iv + nv]),
            &mut data.motion_subspace,
            iv,
        );
        let p = model.parent[i];
        let li = model.joint_placement[i].compose(&xj);
        data.parent_from_body[i] = li;
        data.world_from_body[i] = data.world_from_body[p].compose(&li);
        let vi = li.inv_act_motion(&data.velocity[p]) + vj;
        let mut ai = li.inv_act_motion(&data.acceleration[p]) + cj + vi.cross(&vj);
        if let Some(a) = a {
            ai += s_mul(kind, &data.motion_subspace, iv, &a[iv..iv + nv]);
        }
        data.velocity[i] = vi;
        data.acceleration[i] = ai;
        data.joint_velocity[i] = vj;
        data.joint_bias[i] = cj;
    }
}

/// Forward kinematics: the pose of every body.
///
/// # Arguments
/// * `q` — configuration, length nq.
///
/// # Returns
/// Fills `data.world_from_body`, `data.parent_from_body` and `data.motion_subspace`.
///
/// # Errors
/// Wrong length, non-finite entries or zero quaternions in `q`.
///
/// # Example
/// ```
/// use skeleton::{Model, Data, forward_kinematics, body_pose};
/// let model = Model::from_json(r#"{"bodies": [{"name": "arm", "mass": 1.0, "com": [0, 0, -1],
///     "inertia": [0.1, 0.1, 0.1, 0, 0, 0],
///     "joint": {"name": "shoulder", "parent": "world", "type": "revolute", "axis": [1, 0, 0],
///               "child_offset": {"translation": [0, 0, 1]}}}]}"#).unwrap();
/// let mut data = Data::new(&model);
/// let q = nalgebra::DVector::from_vec(vec![std::f64::consts::FRAC_PI_2]);
/// forward_kinematics(&model, &mut data, &q).unwrap();
/// // the joint frame sits at (0, 0, 1) in the body frame, so the body origin is 1 m along
/// // the joint's −z; after 90° about x, −z has turned to +y
/// let p = body_pose(&model, &data, 1).unwrap().translation;
/// assert!((p - nalgebra::Vector3::new(0.0, 1.0, 0.0)).norm() < 1e-15);
/// ```
pub fn forward_kinematics(
    model: &Model,
    data: &mut Data,
    q: &DVector<f64>,
) -> Result<(), SkeletonError> {
    check_data(model, data)?;
    check_q(model, q)?;
    position_pass(model, data, q.as_slice());
    Ok(())
}

/// Forward kinematics to velocity level: poses and spatial velocities (in each body's M).
///
/// `q`: length nq; `v`: length nv. Fills what [`forward_kinematics`] fills, plus
/// `data.velocity`, `data.joint_velocity`, and `data.acceleration` for q̈ = 0.
///
/// # Errors
/// Wrong lengths or non-finite entries.
pub fn forward_kinematics_velocity(
    model: &Model,
    data: &mut Data,
    q: &DVector<f64>,
    v: &DVector<f64>,
) -> Result<(), SkeletonError> {
    check_data(model, data)?;
    check_q(model, q)?;
    check_v(model, v, "v")?;
    motion_pass(model, data, q.as_slice(), v.as_slice(), None);
    Ok(())
}

/// Forward kinematics to acceleration level: poses, velocities and spatial accelerations
/// (gravity excluded) of every body, in each body's M.
///
/// `q`: length nq; `v`, `a`: length nv.
///
/// # Errors
/// Wrong lengths or non-finite entries.
pub fn forward_kinematics_acceleration(
    model: &Model,
    data: &mut Data,
    q: &DVector<f64>,
    v: &DVector<f64>,
    a: &DVector<f64>,
) -> Result<(), SkeletonError> {
    check_data(model, data)?;
    check_q(model, q)?;
    check_v(model, v, "v")?;
    check_v(model, a, "a")?;
    motion_pass(model, data, q.as_slice(), v.as_slice(), Some(a.as_slice()));
    Ok(())
}

fn check_frame(model: &Model, data: &Data, f: usize) -> Result<(), SkeletonError> {
    check_data(model, data)?;
    if f >= model.frames.len() {
        return Err(SkeletonError::UnknownFrame {
            name: format!("#{f}"),
        });
    }
    Ok(())
}

/// Pose of body i's description frame B in the world. Precondition: forward kinematics current.
///
/// # Errors
/// `i` out of range ([`SkeletonError::UnknownFrame`]); `data` built for another model.
pub fn body_pose(model: &Model, data: &Data, i: usize) -> Result<Transform, SkeletonError> {
    check_frame(model, data, i)?;
    if i > model.nbody() {
        return Err(SkeletonError::UnknownFrame {
            name: format!("body #{i}"),
        });
    }
    Ok(data.world_from_body[i].compose(&model.body_from_joint[i].inverse()))
}

/// Pose of frame f in the world. Precondition: forward kinematics current.
///
/// # Errors
/// `f` out of range; `data` built for another model.
pub fn frame_pose(model: &Model, data: &Data, f: usize) -> Result<Transform, SkeletonError> {
    check_frame(model, data, f)?;
    Ok(frame_pose_unchecked(model, data, f))
}

pub(crate) fn frame_pose_unchecked(model: &Model, data: &Data, f: usize) -> Transform {
    let fr = &model.frames[f];
    data.world_from_body[fr.body].compose(&fr.joint_from_frame)
}

/// Which frame a frame-related motion or Jacobian is expressed in (Pinocchio's names).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum ReferenceFrame {
    /// World axes, linear part = velocity of the body point at the world origin.
    World,
    /// The frame's own axes, linear part at the frame origin.
    Local,
    /// World axes, linear part = velocity of the frame origin.
    LocalWorldAligned,
}

/// Expresses a motion of body `fr.body` given in its M frame in `reference`.
pub(crate) fn express(
    model: &Model,
    data: &Data,
    f: usize,
    m: &Motion,
    reference: ReferenceFrame,
) -> Motion {
    let fr = &model.frames[f];
    match reference {
        ReferenceFrame::World => data.world_from_body[fr.body].act_motion(m),
        ReferenceFrame::Local => fr.joint_from_frame.inv_act_motion(m),
        ReferenceFrame::LocalWorldAligned => {
            let local = fr.joint_from_frame.inv_act_motion(m);
            let r = frame_pose_unchecked(model, data, f).rotation;
            Motion::new(r * local.linear, r * local.angular)
        }
    }
}

/// Spatial velocity of frame f in `reference`. Precondition: [`forward_kinematics_velocity`]
/// (or a later stage) current.
///
/// # Errors
/// `f` out of range; `data` built for another model.
pub fn frame_velocity(
    model: &Model,
    data: &Data,
    f: usize,
    reference: ReferenceFrame,
) -> Result<Motion, SkeletonError> {
    check_frame(model, data, f)?;
    Ok(express(
        model,
        data,
        f,
        &data.velocity[model.frames[f].body],
        reference,
    ))
}

/// Spatial acceleration of frame f in `reference` (for `LocalWorldAligned`, the linear part is
/// the classical acceleration of the frame origin). Precondition:
/// [`forward_kinematics_acceleration`] current.
///
/// # Errors
/// `f` out of range; `data` built for another model.
pub fn frame_acceleration(
    model: &Model,
    data: &Data,
    f: usize,
    reference: ReferenceFrame,
) -> Result<Motion, SkeletonError> {
    check_frame(model, data, f)?;
    Ok(frame_acceleration_unchecked(model, data, f, reference))
}

pub(crate) fn frame_acceleration_unchecked(
    model: &Model,
    data: &Data,
    f: usize,
    reference: ReferenceFrame,
) -> Motion {
    let b = model.frames[f].body;
    match reference {
        ReferenceFrame::LocalWorldAligned => {
            let fr = &model.frames[f];
            let a = fr.joint_from_frame.inv_act_motion(&data.acceleration[b]);
            let v = fr.joint_from_frame.inv_act_motion(&data.velocity[b]);
            let r = frame_pose_unchecked(model, data, f).rotation;
            Motion::new(r * (a.linear + v.angular.cross(&v.linear)), r * a.angular)
        }
        _ => express(model, data, f, &data.acceleration[b], reference),
    }
}
