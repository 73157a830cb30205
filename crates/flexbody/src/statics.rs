//! Static equilibrium `C_qᵀλ = Q(q, 0, t)`, `C(q, t) = 0` (velocities zero): the preloaded
//! start of a simulation (a vehicle settled on its suspension, links sagging under gravity
//! and payload) and static deflection problems.
//!
//! Damped Newton on (q, λ). The q-columns of the iteration matrix are forward differences
//! of the force residual (they include the geometric term (C_qᵀλ)_q); the λ-columns and the
//! constraint rows are the analytic C_q. A full-pivoting LU keeps the solve robust against
//! the very different scales of force and constraint rows.

use nalgebra::{DMatrix, DVector};

use crate::error::FlexError;
use crate::system::{Data, Model};

/// Result of [`static_equilibrium`].
#[derive(Debug, Clone, PartialEq)]
pub struct Equilibrium {
    /// Equilibrium coordinates.
    pub q: DVector<f64>,
    /// Multipliers (constraint forces −C_qᵀλ; a driver's force or torque on its driven side
    /// is −λ).
    pub lambda: DVector<f64>,
    /// Newton iterations used.
    pub iterations: usize,
    /// Final force residual ‖C_qᵀλ − Q‖∞ (N, N·m).
    pub force_residual: f64,
    /// Final constraint residual ‖C‖∞.
    pub constraint_residual: f64,
}

/// Residual [C_qᵀλ − Q(q, 0, t); C(q, t)] into `out`.
fn residual(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    lambda: &DVector<f64>,
    t: f64,
    out: &mut DVector<f64>,
) {
    let (n, nc) = (model.nq, model.nc);
    let zero = vec![0.0; n];
    model.generalized_forces(q, &zero, t, data);
    out.rows_mut(0, n).copy_from(&(-&data.forces));
    if nc > 0 {
        model.constraint_jacobian(q, data);
        model.constraints(q, t, data);
        let ct = data.jacobian.tr_mul(lambda);
        let mut top = out.rows_mut(0, n);
        top += ct;
        out.rows_mut(n, nc).copy_from(&data.constraints);
    }
}

/// Merit of a residual: force rows relative to `force_scale` plus constraint rows.
fn merit(r: &DVector<f64>, n: usize, force_scale: f64) -> f64 {
    let f = r.rows(0, n).amax() / force_scale;
    let c = if r.len() > n {
        r.rows(n, r.len() - n).amax()
    } else {
        0.0
    };
    f + c
}

/// Static equilibrium at time `t` starting from `q0` (velocities taken as zero).
///
/// Converges when the position increment is below 1e-12·(1 + ‖q‖∞), the constraint residual
/// below 1e-12·(1 + ‖q‖∞) and the force residual below 1e-9 of the largest applied force.
///
/// # Errors
/// [`FlexError::DimensionMismatch`] for a wrong-length `q0`, [`FlexError::RedundantConstraints`]
/// for a rank-deficient C_q, [`FlexError::SingularMatrix`] for an unrestrained system
/// (a free coordinate with no stiffness), [`FlexError::AssemblyFailed`] (constraint
/// `static equilibrium`) when Newton does not converge in 100 iterations.
pub fn static_equilibrium(
    model: &Model,
    q0: &DVector<f64>,
    t: f64,
) -> Result<Equilibrium, FlexError> {
    let (n, nc) = (model.nq, model.nc);
    if q0.len() != n {
        return Err(FlexError::DimensionMismatch {
            what: "static_equilibrium q0",
            got: q0.len(),
            expected: n,
        });
    }
    let mut data = Data::new(model);
    if nc > 0 {
        model.check_constraint_rank(q0.as_slice(), &mut data)?;
    }
    let mut q = q0.clone();
    let mut lambda = DVector::zeros(nc);
    let mut r = DVector::zeros(n + nc);
    let mut rp = DVector::zeros(n + nc);
    let mut jac = DMatrix::zeros(n + nc, n + nc);
    let zero = vec![0.0; n];
    model.generalized_forces(q.as_slice(), &zero, t, &mut data);
    let force_scale = 1.0 + data.forces.amax();
    residual(model, &mut data, q.as_slice(), &lambda, t, &mut r);
    for it in 0..100 {
        // iteration matrix
        for j in 0..n {
            let dq = 1e-7 * (1.0 + q[j].abs());
            let mut qp = q.clone();
            qp[j] += dq;
            residual(model, &mut data, qp.as_slice(), &lambda, t, &mut rp);
            for i in 0..n {
                jac[(i, j)] = (rp[i] - r[i]) / dq;
            }
        }
        if nc > 0 {
            model.constraint_jacobian(q.as_slice(), &mut data);
            jac.view_mut((n, 0), (nc, n)).copy_from(&data.jacobian);
            jac.view_mut((0, n), (n, nc))
                .copy_from(&data.jacobian.transpose());
        }
        let lu = jac.clone().full_piv_lu();
        let Some(dx) = lu.solve(&(-&r)) else {
            return Err(FlexError::SingularMatrix {
                time: t,
                context: "static equilibrium (unrestrained coordinate?)",
            });
        };
        if dx.iter().any(|x| !x.is_finite()) {
            return Err(FlexError::SingularMatrix {
                time: t,
                context: "static equilibrium (unrestrained coordinate?)",
            });
        }
        let m0 = merit(&r, n, force_scale);
        let mut step = 1.0;
        let (mut qn, mut ln) = (q.clone(), lambda.clone());
        for _ in 0..12 {
            qn = &q + dx.rows(0, n) * step;
            ln = &lambda + dx.rows(n, nc) * step;
            residual(model, &mut data, qn.as_slice(), &ln, t, &mut rp);
            if merit(&rp, n, force_scale) <= m0 || step < 1e-3 {
                break;
            }
            step *= 0.5;
        }
        let dq_norm = dx.rows(0, n).amax() * step;
        q = qn;
        lambda = ln;
        r.copy_from(&rp);
        let scale = 1.0 + q.amax();
        let fres = r.rows(0, n).amax();
        let cres = if nc > 0 { r.rows(n, nc).amax() } else { 0.0 };
        if dq_norm <= 1e-12 * scale && cres <= 1e-12 * scale && fres <= 1e-9 * force_scale {
            return Ok(Equilibrium {
                q,
                lambda,
                iterations: it + 1,
                force_residual: fres,
                constraint_residual: cres,
            });
        }
    }
    Err(FlexError::AssemblyFailed {
        constraint: "static equilibrium".into(),
        residual: merit(&r, n, force_scale),
        iterations: 100,
    })
}
