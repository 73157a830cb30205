//! Tree-sparse LDLᵀ factorisation of the mass matrix and forward dynamics through it
//! (Featherstone, "Efficient factorization of the joint-space inertia matrix for branched
//! kinematic trees", IJRR 2005; RBDA 2008, Tables 6.3–6.4). Fill-in is confined to each
//! degree of freedom's ancestor chain, so rows are stored packed along those chains.

use crate::SkeletonError;
use crate::crba::crba_unchecked;
use crate::data::{Data, check_data};
use crate::model::{Model, NO_DOF};
use nalgebra::DVector;

/// Featherstone's LTDL factorisation M = Lᵀ D L (RBDA 2008, Table 6.3) exploiting the
/// tree's sparsity (packed ancestor rows, kept inside `Data`). Precondition: `data.mass_matrix` current ([`crba`](crate::crba)).
///
/// # Errors
/// [`SkeletonError::NotPositiveDefinite`] on a non-positive pivot.
///
/// # Example
/// ```
/// # use skeleton::{Model, Data, crba, ldlt_factor, ldlt_solve};
/// # use nalgebra::DVector;
/// let model = Model::from_json(r#"{"bodies": [{"name": "bob", "mass": 2.0, "com": [0, 0, -0.5],
///     "inertia": [0.01, 0.01, 0.01, 0, 0, 0],
///     "joint": {"name": "hinge", "parent": "world", "type": "revolute", "axis": [1, 0, 0]}}]}"#).unwrap();
/// let mut data = Data::new(&model);
/// crba(&model, &mut data, &DVector::from_vec(vec![0.0])).unwrap();
/// ldlt_factor(&model, &mut data).unwrap();
/// let mut x = DVector::from_vec(vec![0.51]);
/// ldlt_solve(&model, &data, &mut x).unwrap();
/// assert!((x[0] - 1.0).abs() < 1e-15); // M = 2·0.25 + 0.01
/// ```
pub fn ldlt_factor(model: &Model, data: &mut Data) -> Result<(), SkeletonError> {
    check_data(model, data)?;
    let n = model.nv();
    let par = &model.dof_parent;
    let off = &model.dof_row_offset;
    let (m, rows) = (&data.mass_matrix, &mut data.ldl_rows);
    // copy the sparsity pattern: row k, position s ↔ the s-th dof up k's ancestor chain
    for k in 0..n {
        let mut j = k;
        let mut s = off[k];
        while j != NO_DOF {
            rows[s] = m[(j, k)]; // = M[k, j], read down column k
            j = par[j];
            s += 1;
        }
    }
    for k in (0..n).rev() {
        let dk = rows[off[k]];
        if dk.is_nan() || dk <= 0.0 {
            let b = model.dof_body[k];
            return Err(SkeletonError::NotPositiveDefinite {
                dof: k,
                joint: model.joint_names[b].clone(),
                value: dk,
            });
        }
        // ancestors i of k sit at positions t of row k; row i aligns with row k from t on
        let (head, tail) = rows.split_at_mut(off[k]);
        let row_k = &mut tail[..off[k + 1] - off[k]];
        let mut i = par[k];
        let mut t = 1;
        while i != NO_DOF {
            let a = row_k[t] / dk;
            let row_i = &mut head[off[i]..off[i + 1]];
            for (ri, rk) in row_i.iter_mut().zip(&row_k[t..]) {
                *ri -= a * rk;
            }
            row_k[t] = a;
            i = par[i];
            t += 1;
        }
    }
    Ok(())
}

/// Solves M x = b in place with the factor from [`ldlt_factor`] (b: dim nv).
///
/// # Errors
/// Wrong length of `b`.
pub fn ldlt_solve(model: &Model, data: &Data, b: &mut DVector<f64>) -> Result<(), SkeletonError> {
    check_data(model, data)?;
    if b.len() != model.nv() {
        return Err(SkeletonError::DimensionMismatch {
            what: "b",
            expected: model.nv(),
            got: b.len(),
        });
    }
    solve_in_place(&data.ldl_rows, model, b.as_mut_slice());
    Ok(())
}

fn solve_in_place(rows: &[f64], model: &Model, x: &mut [f64]) {
    let (par, off) = (&model.dof_parent, &model.dof_row_offset);
    let n = x.len();
    // x ← L⁻ᵀ x
    for i in (0..n).rev() {
        let xi = x[i];
        let mut j = par[i];
        let mut s = off[i] + 1;
        while j != NO_DOF {
            x[j] -= rows[s] * xi;
            j = par[j];
            s += 1;
        }
    }
    // x ← D⁻¹ x
    for (i, xi) in x.iter_mut().enumerate() {
        *xi /= rows[off[i]];
    }
    // x ← L⁻¹ x
    for i in 0..n {
        let mut j = par[i];
        let mut s = off[i] + 1;
        let mut acc = x[i];
        while j != NO_DOF {
            acc -= rows[s] * x[j];
            j = par[j];
            s += 1;
        }
        x[i] = acc;
    }
}

/// Forward dynamics through the mass matrix: q̈ = M⁻¹ (τ − nle), with [`crba`](crate::crba),
/// [`nonlinear_effects`](crate::nonlinear_effects) and the tree-sparse LDLᵀ. Into `data.ddq`.
///
/// # Errors
/// Wrong lengths, non-finite entries, a non-positive-definite M.
///
/// # Example
/// A 2 kg point-like bob at 0.5 m, horizontal, with 4.905 N·m applied: half of gravity's
/// torque m g l = 9.81 N·m is cancelled, so q̈ = −(9.81 − 4.905) / (m l²) = −9.81 rad/s².
/// ```
/// # use skeleton::{Model, Data, forward_dynamics};
/// # use nalgebra::DVector;
/// let model = Model::from_json(r#"{"bodies": [{"name": "bob", "mass": 2.0, "com": [0, 0, -0.5],
///     "inertia": [1e-12, 1e-12, 1e-12, 0, 0, 0],
///     "joint": {"name": "hinge", "parent": "world", "type": "revolute", "axis": [1, 0, 0]}}]}"#).unwrap();
/// let mut data = Data::new(&model);
/// let q = DVector::from_vec(vec![std::f64::consts::FRAC_PI_2]);
/// let ddq = forward_dynamics(&model, &mut data, &q, &DVector::zeros(1), &DVector::from_vec(vec![4.905])).unwrap();
/// assert!((ddq[0] + 9.81).abs() < 1e-9);
/// ```
pub fn forward_dynamics<'a>(
    model: &Model,
    data: &'a mut Data,
    q: &DVector<f64>,
    v: &DVector<f64>,
    tau: &DVector<f64>,
) -> Result<&'a DVector<f64>, SkeletonError> {
    crate::data::check_v(model, tau, "tau")?;
    crate::nonlinear_effects(model, data, q, v)?;
    crba_unchecked(model, data, q.as_slice());
    ldlt_factor(model, data)?;
    data.ddq.copy_from(tau);
    data.ddq -= &data.nle;
    solve_in_place(&data.ldl_rows, model, data.ddq.as_mut_slice());
    Ok(&data.ddq)
}
