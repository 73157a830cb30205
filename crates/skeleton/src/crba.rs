//! Composite-rigid-body algorithm for the joint-space mass matrix, in the world frame
//! (Featherstone, RBDA 2008, Table 6.2, with ancestor walks so only λ(i) < i is needed).

use crate::SkeletonError;
use crate::data::{Data, check_data, check_q};
use crate::joint::JointKind;
use crate::kinematics::position_pass;
use crate::model::{Model, NO_DOF};
use crate::spatial::Motion;
use nalgebra::{DMatrix, DVector, Vector3, Vector6};

/// World-frame motion subspaces into `data.jacobian` from the local ones (after a position pass).
pub(crate) fn world_subspaces(model: &Model, data: &mut Data) {
    let js = data.jacobian.as_mut_slice();
    let mut put = |c: usize, lin: &Vector3<f64>, ang: &Vector3<f64>| {
        js[6 * c..6 * c + 6].copy_from_slice(&[lin.x, lin.y, lin.z, ang.x, ang.y, ang.z]);
    };
    for i in 1..=model.nbody() {
        let x = &data.world_from_body[i];
        let (r, t) = (&x.rotation, &x.translation);
        let iv = model.idx_v[i];
        // column = (R v + t × R ω, R ω), specialised for constant subspaces
        match &model.joints[i] {
            JointKind::Revolute { axis } => {
                let w = r * axis;
                put(iv, &t.cross(&w), &w);
            }
            JointKind::Prismatic { axis } => put(iv, &(r * axis), &Vector3::zeros()),
            JointKind::Spherical => {
                for k in 0..3 {
                    let w = r.column(k).into_owned();
                    put(iv + k, &t.cross(&w), &w);
                }
            }
            JointKind::Free => {
                for k in 0..3 {
                    let w = r.column(k).into_owned();
                    put(iv + k, &w, &Vector3::zeros());
                    put(iv + 3 + k, &t.cross(&w), &w);
                }
            }
            kind => {
                for c in iv..iv + kind.nv() {
                    let s = Motion::from_vector(&data.motion_subspace.column(c).into_owned());
                    let m = x.act_motion(&s);
                    put(c, &m.linear, &m.angular);
                }
            }
        }
    }
}

/// Joint-space mass matrix M(q) by the composite-rigid-body algorithm.
///
/// # Arguments
/// * `q` — configuration (dim nq).
///
/// # Returns
/// `data.mass_matrix` (nv × nv, kg·m² / kg·m / kg, both triangles filled). Also leaves
/// poses and `data.jacobian` (world joint Jacobian) current.
///
/// # Errors
/// Wrong length, non-finite entries, zero quaternions.
///
/// # Example
/// Point-like bob of 2 kg at 0.5 m from a hinge: M = m l² (+ its tiny rotational inertia).
/// ```
/// # use skeleton::{Model, Data, crba};
/// # use nalgebra::DVector;
/// let model = Model::from_json(r#"{"bodies": [{"name": "bob", "mass": 2.0, "com": [0, 0, -0.5],
///     "inertia": [1e-9, 1e-9, 1e-9, 0, 0, 0],
///     "joint": {"name": "hinge", "parent": "world", "type": "revolute", "axis": [1, 0, 0]}}]}"#).unwrap();
/// let mut data = Data::new(&model);
/// let m = crba(&model, &mut data, &DVector::from_vec(vec![0.7])).unwrap();
/// assert!((m[(0, 0)] - (2.0 * 0.25 + 1e-9)).abs() < 1e-15);
/// ```
pub fn crba<'a>(
    model: &Model,
    data: &'a mut Data,
    q: &DVector<f64>,
) -> Result<&'a DMatrix<f64>, SkeletonError> {
    check_data(model, data)?;
    check_q(model, q)?;
    crba_unchecked(model, data, q.as_slice());
    Ok(&data.mass_matrix)
}

pub(crate) fn crba_unchecked(model: &Model, data: &mut Data, q: &[f64]) {
    position_pass(model, data, q);
    world_subspaces(model, data);
    // body inertias in the world
    for i in 1..=model.nbody() {
        data.world_inertia[i] = model.inertia[i]
            .transformed(&data.world_from_body[i])
            .matrix();
    }
    // backward pass: composite inertias; column block of joint i against its ancestors
    let nv = model.nv();
    for i in (1..=model.nbody()).rev() {
        let y = data.world_inertia[i];
        let iv = model.idx_v[i];
        // flat column-major views: jacobian column k is js[6k..6k + 6]
        let js = data.jacobian.as_slice();
        let mm = data.mass_matrix.as_mut_slice();
        for c in iv..iv + model.joints[i].nv() {
            let f = y * Vector6::from_column_slice(&js[6 * c..6 * c + 6]);
            let mut d = c;
            while d != NO_DOF {
                let s = &js[6 * d..6 * d + 6];
                let m = s[0] * f[0]
                    + s[1] * f[1]
                    + s[2] * f[2]
                    + s[3] * f[3]
                    + s[4] * f[4]
                    + s[5] * f[5];
                mm[d + c * nv] = m;
                mm[c + d * nv] = m;
                d = model.dof_parent[d];
            }
        }
        let p = model.parent[i];
        if p != 0 {
            data.world_inertia[p] += y;
        }
    }
}
