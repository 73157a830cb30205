//! Centre of mass and its Jacobian.

use crate::SkeletonError;
use crate::crba::world_subspaces;
use crate::data::{Data, check_data, check_q};
use crate::kinematics::position_pass;
use crate::model::Model;
use nalgebra::{DVector, Matrix3xX, Vector3};

fn subtree_coms(model: &Model, data: &mut Data) {
    for i in 0..=model.nbody() {
        let m = model.inertia[i].mass;
        data.subtree_mass[i] = m;
        data.subtree_com[i] = if i == 0 {
            Vector3::zeros()
        } else {
            data.world_from_body[i].act_point(&model.inertia[i].com) * m
        };
    }
    // backward pass: accumulate mass-weighted centres to the parent
    for i in (1..=model.nbody()).rev() {
        let p = model.parent[i];
        data.subtree_mass[p] += data.subtree_mass[i];
        let c = data.subtree_com[i];
        data.subtree_com[p] += c;
        data.subtree_com[i] = c / data.subtree_mass[i];
    }
    data.subtree_com[0] /= data.subtree_mass[0];
    data.com = data.subtree_com[0];
}

/// Centre of mass of the whole model in the world (m), into `data.com`; also fills
/// `data.subtree_mass` and `data.subtree_com`.
///
/// `q`: configuration (dim nq).
///
/// # Errors
/// Wrong length, non-finite entries, zero quaternions.
///
/// # Example
/// ```
/// # use skeleton::{Model, Data, center_of_mass};
/// # use nalgebra::DVector;
/// let model = Model::from_json(r#"{"bodies": [
///   {"name": "a", "mass": 1.0, "com": [1, 0, 0], "inertia": [0.1, 0.1, 0.1, 0, 0, 0],
///    "joint": {"name": "ja", "parent": "world", "type": "weld"}},
///   {"name": "b", "mass": 3.0, "com": [0, 1, 0], "inertia": [0.1, 0.1, 0.1, 0, 0, 0],
///    "joint": {"name": "jb", "parent": "a", "type": "weld"}}]}"#).unwrap();
/// let mut data = Data::new(&model);
/// let c = center_of_mass(&model, &mut data, &DVector::zeros(0)).unwrap();
/// assert!((c - nalgebra::Vector3::new(0.25, 0.75, 0.0)).norm() < 1e-15);
/// ```
pub fn center_of_mass(
    model: &Model,
    data: &mut Data,
    q: &DVector<f64>,
) -> Result<Vector3<f64>, SkeletonError> {
    check_data(model, data)?;
    check_q(model, q)?;
    position_pass(model, data, q.as_slice());
    subtree_coms(model, data);
    Ok(data.com)
}

/// Jacobian of the centre of mass (3 × nv, m per unit v) into `data.com_jacobian`:
/// ċ = J_com v. Also fills `data.com`, subtree masses and centres, `data.jacobian`.
///
/// # Errors
/// Wrong length, non-finite entries, zero quaternions.
///
/// # Example
/// ```
/// # use skeleton::{Model, Data, com_jacobian};
/// # use nalgebra::DVector;
/// let model = Model::from_json(r#"{"bodies": [{"name": "bob", "mass": 2.0, "com": [0, 0, -0.5],
///     "inertia": [0.1, 0.1, 0.1, 0, 0, 0],
///     "joint": {"name": "hinge", "parent": "world", "type": "revolute", "axis": [1, 0, 0]}}]}"#).unwrap();
/// let mut data = Data::new(&model);
/// let j = com_jacobian(&model, &mut data, &DVector::zeros(1)).unwrap();
/// // ω = x̂ at the bob (0, 0, −0.5): velocity x̂ × (0, 0, −0.5) = (0, 0.5, 0)
/// assert!((j.column(0) - nalgebra::Vector3::new(0.0, 0.5, 0.0)).norm() < 1e-15);
/// ```
pub fn com_jacobian<'a>(
    model: &Model,
    data: &'a mut Data,
    q: &DVector<f64>,
) -> Result<&'a Matrix3xX<f64>, SkeletonError> {
    check_data(model, data)?;
    check_q(model, q)?;
    position_pass(model, data, q.as_slice());
    world_subspaces(model, data);
    subtree_coms(model, data);
    let total = data.subtree_mass[0];
    for i in 1..=model.nbody() {
        let w = data.subtree_mass[i] / total;
        let c = data.subtree_com[i];
        for k in model.idx_v[i]..model.idx_v[i] + model.joints[i].nv() {
            let col = data.jacobian.column(k);
            let lin = Vector3::new(col[0], col[1], col[2]);
            let ang = Vector3::new(col[3], col[4], col[5]);
            data.com_jacobian
                .set_column(k, &((lin + ang.cross(&c)) * w));
        }
    }
    Ok(&data.com_jacobian)
}
