//! Recursive Newton–Euler inverse dynamics (Featherstone, RBDA 2008, Table 5.1), in each
//! body's joint frame, with its variants: nonlinear effects and generalised gravity.

use crate::SkeletonError;
use crate::data::{Data, check_data, check_fext, check_q, check_v};
use crate::joint;
use crate::kinematics::{s_mul, s_tr_mul};
use crate::model::Model;
use crate::spatial::{Force, Motion};
use nalgebra::DVector;

/// Which output field the shared pass writes.
#[derive(Clone, Copy)]
enum Out {
    Tau,
    Nle,
    Gravity,
}

fn pass(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    v: Option<&[f64]>,
    a: Option<&[f64]>,
    fext: Option<&[Force]>,
    out: Out,
) {
    data.accel_gravity[0] = Motion::new(-model.gravity, nalgebra::Vector3::zeros());
    // forward pass: velocities, accelerations (gravity as a base acceleration), body forces
    for i in 1..=model.nbody() {
        let (iq, iv) = (model.idx_q[i], model.idx_v[i]);
        let kind = &model.joints[i];
        let nv = kind.nv();
        let (xj, vj, cj) = joint::calc(
            kind,
            &q[iq..iq + kind.nq()],
            v.map(|v| &v[iv..iv + nv]),
            &mut data.motion_subspace,
            iv,
        );
        let p = model.parent[i];
        let li = model.joint_placement[i].compose(&xj);
        data.parent_from_body[i] = li;
        let vi = li.inv_act_motion(&data.velocity[p]) + vj;
        let mut ai = li.inv_act_motion(&data.accel_gravity[p]) + cj + vi.cross(&vj);
        if let Some(a) = a {
            ai += s_mul(kind, &data.motion_subspace, iv, &a[iv..iv + nv]);
        }
        data.velocity[i] = vi;
        data.accel_gravity[i] = ai;
        let inertia = &model.inertia[i];
        let mut f = inertia.mul_motion(&ai) + vi.cross_force(&inertia.mul_motion(&vi));
        if let Some(fe) = fext {
            f -= model.body_from_joint[i].inv_act_force(&fe[i]);
        }
        data.force[i] = f;
    }
    let tau = match out {
        Out::Tau => &mut data.tau,
        Out::Nle => &mut data.nle,
        Out::Gravity => &mut data.gravity_torques,
    };
    // backward pass: project on the joint axes, accumulate forces to the parent
    for i in (1..=model.nbody()).rev() {
        let iv = model.idx_v[i];
        let kind = &model.joints[i];
        let nv = kind.nv();
        let f = data.force[i];
        s_tr_mul(
            kind,
            &data.motion_subspace,
            iv,
            &f,
            &mut tau.as_mut_slice()[iv..iv + nv],
        );
        let p = model.parent[i];
        if p != 0 {
            let fp = data.parent_from_body[i].act_force(&f);
            data.force[p] += fp;
        }
    }
}

/// Inverse dynamics τ = M(q) a + C(q, v) v + g(q) by the recursive Newton–Euler algorithm.
///
/// # Arguments
/// * `q` — configuration (dim nq); `v` — velocity (dim nv); `a` — acceleration (dim nv).
///
/// # Returns
/// `data.tau` (dim nv; N·m for rotations, N for translations). Also leaves
/// `data.parent_from_body`, `data.velocity`, `data.force` (joint forces in M) current.
///
/// # Errors
/// Wrong lengths, non-finite entries, zero quaternions.
///
/// # Example
/// A point-like pendulum (m = 2 kg, l = 0.5 m) hanging along −z from a hinge about x, at
/// rest, angle q: τ = m g l sin q.
/// ```
/// use skeleton::{Model, Data, rnea};
/// use nalgebra::DVector;
/// let model = Model::from_json(r#"{"bodies": [{"name": "bob", "mass": 2.0, "com": [0, 0, -0.5],
///     "inertia": [1e-9, 1e-9, 1e-9, 0, 0, 0],
///     "joint": {"name": "hinge", "parent": "world", "type": "revolute", "axis": [1, 0, 0]}}]}"#).unwrap();
/// let mut data = Data::new(&model);
/// let (q, z) = (DVector::from_vec(vec![0.3]), DVector::zeros(1));
/// let tau = rnea(&model, &mut data, &q, &z, &z).unwrap();
/// assert!((tau[0] - 2.0 * 9.81 * 0.5 * 0.3f64.sin()).abs() < 1e-12);
/// ```
pub fn rnea<'a>(
    model: &Model,
    data: &'a mut Data,
    q: &DVector<f64>,
    v: &DVector<f64>,
    a: &DVector<f64>,
) -> Result<&'a DVector<f64>, SkeletonError> {
    check_data(model, data)?;
    check_q(model, q)?;
    check_v(model, v, "v")?;
    check_v(model, a, "a")?;
    pass(
        model,
        data,
        q.as_slice(),
        Some(v.as_slice()),
        Some(a.as_slice()),
        None,
        Out::Tau,
    );
    Ok(&data.tau)
}

/// [`rnea`] with external spatial forces: `fext[i]` (length nbody + 1; entry 0 ignored) acts
/// on body i, expressed in its description frame B (force in N, moment about B's origin in
/// N·m). Returns τ = M a + C v + g − Σ Jᵢᵀ fextᵢ in `data.tau`.
///
/// # Errors
/// As [`rnea`], plus wrong length or non-finite `fext`.
///
/// # Example
/// Holding the bob up with an external force of m g at its centre: no joint torque needed.
/// ```
/// # use skeleton::{Model, Data, Force, rnea_with_external_forces};
/// # use nalgebra::{DVector, Vector3};
/// let model = Model::from_json(r#"{"bodies": [{"name": "bob", "mass": 2.0, "com": [0, 0, -0.5],
///     "inertia": [1e-12, 1e-12, 1e-12, 0, 0, 0],
///     "joint": {"name": "hinge", "parent": "world", "type": "revolute", "axis": [1, 0, 0]}}]}"#).unwrap();
/// let mut data = Data::new(&model);
/// let q = DVector::from_vec(vec![0.4]);
/// let z = DVector::zeros(1);
/// // force (0, 0, m g) at the com c = (0, 0, −0.5) in the body frame: moment c × f = 0
/// let f_world = Vector3::new(0.0, 0.0, 2.0 * 9.81);
/// skeleton::forward_kinematics(&model, &mut data, &q).unwrap();
/// let r = skeleton::body_pose(&model, &data, 1).unwrap().rotation;
/// let f_body = r.transpose() * f_world;
/// let c = Vector3::new(0.0, 0.0, -0.5);
/// let fext = [Force::zero(), Force::new(f_body, c.cross(&f_body))];
/// let tau = rnea_with_external_forces(&model, &mut data, &q, &z, &z, &fext).unwrap();
/// assert!(tau[0].abs() < 1e-12);
/// ```
pub fn rnea_with_external_forces<'a>(
    model: &Model,
    data: &'a mut Data,
    q: &DVector<f64>,
    v: &DVector<f64>,
    a: &DVector<f64>,
    fext: &[Force],
) -> Result<&'a DVector<f64>, SkeletonError> {
    check_data(model, data)?;
    check_q(model, q)?;
    check_v(model, v, "v")?;
    check_v(model, a, "a")?;
    check_fext(model, fext)?;
    pass(
        model,
        data,
        q.as_slice(),
        Some(v.as_slice()),
        Some(a.as_slice()),
        Some(fext),
        Out::Tau,
    );
    Ok(&data.tau)
}

/// Nonlinear effects C(q, v) v + g(q) (RNEA with a = 0) into `data.nle` (dim nv).
///
/// # Errors
/// Wrong lengths, non-finite entries.
///
/// # Example
/// ```
/// # use skeleton::{Model, Data, nonlinear_effects};
/// # use nalgebra::DVector;
/// let model = Model::from_json(r#"{"bodies": [{"name": "bob", "mass": 2.0, "com": [0, 0, -0.5],
///     "inertia": [1e-9, 1e-9, 1e-9, 0, 0, 0],
///     "joint": {"name": "hinge", "parent": "world", "type": "revolute", "axis": [1, 0, 0]}}]}"#).unwrap();
/// let mut data = Data::new(&model);
/// let nle = nonlinear_effects(&model, &mut data, &DVector::from_vec(vec![0.0]), &DVector::from_vec(vec![3.0])).unwrap();
/// assert!(nle[0].abs() < 1e-12); // hanging straight down: no gravity torque, no Coriolis for one hinge
/// ```
pub fn nonlinear_effects<'a>(
    model: &Model,
    data: &'a mut Data,
    q: &DVector<f64>,
    v: &DVector<f64>,
) -> Result<&'a DVector<f64>, SkeletonError> {
    check_data(model, data)?;
    check_q(model, q)?;
    check_v(model, v, "v")?;
    pass(
        model,
        data,
        q.as_slice(),
        Some(v.as_slice()),
        None,
        None,
        Out::Nle,
    );
    Ok(&data.nle)
}

/// Generalised gravity g(q) (RNEA with v = a = 0) into `data.gravity_torques` (dim nv).
///
/// # Errors
/// Wrong length or non-finite q.
///
/// # Example
/// ```
/// # use skeleton::{Model, Data, gravity_torques};
/// # use nalgebra::DVector;
/// let model = Model::from_json(r#"{"bodies": [{"name": "bob", "mass": 2.0, "com": [0, 0, -0.5],
///     "inertia": [1e-9, 1e-9, 1e-9, 0, 0, 0],
///     "joint": {"name": "hinge", "parent": "world", "type": "revolute", "axis": [1, 0, 0]}}]}"#).unwrap();
/// let mut data = Data::new(&model);
/// let g = gravity_torques(&model, &mut data, &DVector::from_vec(vec![std::f64::consts::FRAC_PI_2])).unwrap();
/// assert!((g[0] - 2.0 * 9.81 * 0.5).abs() < 1e-12);
/// ```
pub fn gravity_torques<'a>(
    model: &Model,
    data: &'a mut Data,
    q: &DVector<f64>,
) -> Result<&'a DVector<f64>, SkeletonError> {
    check_data(model, data)?;
    check_q(model, q)?;
    pass(model, data, q.as_slice(), None, None, None, Out::Gravity);
    Ok(&data.gravity_torques)
}
