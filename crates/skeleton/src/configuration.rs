//! Configurations on the joint manifolds: neutral configuration, integration q ⊕ v·dt and
//! difference q₁ ⊖ q₀ (quaternion joints use exp/log of SO(3), free joints of SE(3) with the
//! velocity in the moving frame, planar joints of SE(2); the others are Euclidean).

use crate::SkeletonError;
use crate::data::{check_q, check_v};
use crate::joint;
use crate::model::Model;
use nalgebra::DVector;

/// The neutral configuration (dim nq): coordinate defaults, identity quaternions.
///
/// # Example
/// ```
/// # use skeleton::{Model, neutral};
/// let model = Model::from_json(r#"{"bodies": [{"name": "b", "mass": 1.0,
///     "inertia": [0.1, 0.1, 0.1, 0, 0, 0],
///     "joint": {"name": "ball", "parent": "world", "type": "spherical"}}]}"#).unwrap();
/// assert_eq!(neutral(&model).as_slice(), &[0.0, 0.0, 0.0, 1.0]);
/// ```
pub fn neutral(model: &Model) -> DVector<f64> {
    let mut q = DVector::zeros(model.nq());
    for i in 1..=model.nbody() {
        if let Some(o) = model.joints[i].quaternion_offset() {
            q[model.idx_q[i] + o + 3] = 1.0;
        }
    }
    for c in &model.coordinates {
        if let Some(k) = c.q_index {
            q[k] = c.default;
        }
    }
    q
}

/// q_out = q ⊕ v·dt (q, q_out: dim nq; v: dim nv; dt in s).
///
/// # Errors
/// Wrong lengths or non-finite entries.
///
/// # Example
/// ```
/// # use skeleton::{Model, integrate};
/// # use nalgebra::DVector;
/// let model = Model::from_json(r#"{"bodies": [{"name": "b", "mass": 1.0,
///     "inertia": [0.1, 0.1, 0.1, 0, 0, 0],
///     "joint": {"name": "ball", "parent": "world", "type": "spherical"}}]}"#).unwrap();
/// let q0 = DVector::from_vec(vec![0.0, 0.0, 0.0, 1.0]);
/// let mut q1 = q0.clone();
/// integrate(&model, &q0, &DVector::from_vec(vec![0.0, 0.0, std::f64::consts::PI]), 1.0, &mut q1).unwrap();
/// assert!((q1[2] - 1.0).abs() < 1e-15 && q1[3].abs() < 1e-15); // half a turn about z
/// ```
pub fn integrate(
    model: &Model,
    q: &DVector<f64>,
    v: &DVector<f64>,
    dt: f64,
    out: &mut DVector<f64>,
) -> Result<(), SkeletonError> {
    check_q(model, q)?;
    check_v(model, v, "v")?;
    if out.len() != model.nq() {
        return Err(SkeletonError::DimensionMismatch {
            what: "output q",
            expected: model.nq(),
            got: out.len(),
        });
    }
    for i in 1..=model.nbody() {
        let k = &model.joints[i];
        let (iq, iv) = (model.idx_q[i], model.idx_v[i]);
        joint::integrate(
            k,
            &q.as_slice()[iq..iq + k.nq()],
            &v.as_slice()[iv..iv + k.nv()],
            dt,
            &mut out.as_mut_slice()[iq..iq + k.nq()],
        );
    }
    Ok(())
}

/// v = q₁ ⊖ q₀ (dim nv into `out`): the velocity with `integrate(q₀, v, 1) = q₁`.
///
/// # Errors
/// Wrong lengths or non-finite entries.
///
/// # Example
/// ```
/// # use skeleton::{Model, difference};
/// # use nalgebra::DVector;
/// let model = Model::from_json(r#"{"bodies": [{"name": "b", "mass": 1.0,
///     "inertia": [0.1, 0.1, 0.1, 0, 0, 0],
///     "joint": {"name": "ball", "parent": "world", "type": "spherical"}}]}"#).unwrap();
/// let h = std::f64::consts::FRAC_1_SQRT_2;
/// let (q0, q1) = (DVector::from_vec(vec![0.0, 0.0, 0.0, 1.0]), DVector::from_vec(vec![0.0, 0.0, h, h]));
/// let mut v = DVector::zeros(3);
/// difference(&model, &q0, &q1, &mut v).unwrap();
/// assert!((v[2] - std::f64::consts::FRAC_PI_2).abs() < 1e-15); // a quarter turn about z
/// ```
pub fn difference(
    model: &Model,
    q0: &DVector<f64>,
    q1: &DVector<f64>,
    out: &mut DVector<f64>,
) -> Result<(), SkeletonError> {
    check_q(model, q0)?;
    check_q(model, q1)?;
    if out.len() != model.nv() {
        return Err(SkeletonError::DimensionMismatch {
            what: "output v",
            expected: model.nv(),
            got: out.len(),
        });
    }
    for i in 1..=model.nbody() {
        let k = &model.joints[i];
        let (iq, iv) = (model.idx_q[i], model.idx_v[i]);
        joint::difference(
            k,
            &q0.as_slice()[iq..iq + k.nq()],
            &q1.as_slice()[iq..iq + k.nq()],
            &mut out.as_mut_slice()[iv..iv + k.nv()],
        );
    }
    Ok(())
}
