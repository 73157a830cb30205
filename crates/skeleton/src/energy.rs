//! Kinetic and potential energy.

use crate::SkeletonError;
use crate::data::{Data, check_data, check_q, check_v};
use crate::kinematics::{motion_pass, position_pass};
use crate::model::Model;
use nalgebra::DVector;

/// Kinetic energy Σᵢ ½ vᵢᵀ Iᵢ vᵢ (J) into `data.kinetic_energy`; also leaves poses and
/// velocities current. `q`: dim nq, `v`: dim nv.
///
/// # Errors
/// Wrong lengths, non-finite entries.
///
/// # Example
/// ```
/// # use skeleton::{Model, Data, kinetic_energy};
/// # use nalgebra::DVector;
/// let model = Model::from_json(r#"{"bodies": [{"name": "slider", "mass": 2.0,
///     "inertia": [0.1, 0.1, 0.1, 0, 0, 0],
///     "joint": {"name": "rail", "parent": "world", "type": "prismatic", "axis": [1, 0, 0]}}]}"#).unwrap();
/// let mut data = Data::new(&model);
/// let ke = kinetic_energy(&model, &mut data, &DVector::zeros(1), &DVector::from_vec(vec![3.0])).unwrap();
/// assert_eq!(ke, 9.0); // ½ · 2 · 3²
/// ```
pub fn kinetic_energy(
    model: &Model,
    data: &mut Data,
    q: &DVector<f64>,
    v: &DVector<f64>,
) -> Result<f64, SkeletonError> {
    check_data(model, data)?;
    check_q(model, q)?;
    check_v(model, v, "v")?;
    motion_pass(model, data, q.as_slice(), v.as_slice(), None);
    let ke = (1..=model.nbody())
        .map(|i| model.inertia[i].kinetic_energy(&data.velocity[i]))
        .sum();
    data.kinetic_energy = ke;
    Ok(ke)
}

/// Potential energy −Σᵢ mᵢ gᵀ cᵢ (J, zero at the world origin) into `data.potential_energy`;
/// also leaves poses current. `q`: dim nq.
///
/// # Errors
/// Wrong length, non-finite entries.
///
/// # Example
/// ```
/// # use skeleton::{Model, Data, potential_energy};
/// # use nalgebra::DVector;
/// let model = Model::from_json(r#"{"bodies": [{"name": "bob", "mass": 2.0, "com": [0, 0, 1.5],
///     "inertia": [0.1, 0.1, 0.1, 0, 0, 0],
///     "joint": {"name": "fix", "parent": "world", "type": "weld"}}]}"#).unwrap();
/// let mut data = Data::new(&model);
/// assert!((potential_energy(&model, &mut data, &DVector::zeros(0)).unwrap() - 2.0 * 9.81 * 1.5).abs() < 1e-12);
/// ```
pub fn potential_energy(
    model: &Model,
    data: &mut Data,
    q: &DVector<f64>,
) -> Result<f64, SkeletonError> {
    check_data(model, data)?;
    check_q(model, q)?;
    position_pass(model, data, q.as_slice());
    let g = model.gravity;
    let pe = (1..=model.nbody())
        .map(|i| {
            -model.inertia[i].mass
                * g.dot(&data.world_from_body[i].act_point(&model.inertia[i].com))
        })
        .sum();
    data.potential_energy = pe;
    Ok(pe)
}
