//! A dense dual active-set solver for strictly convex QPs with a diagonal Hessian:
//!
//! ```text
//! minimise  Σ_i w_i x_i²   subject to   B x = b  (m rows),   l ≤ x ≤ u   (w_i > 0, bounds may be ±∞)
//! ```
//!
//! the form of static optimisation with p = 2 (m = number of DOFs, a few tens; n = number of
//! actuators, up to a few hundred). It is a **dual active-set method** in the semismooth-Newton
//! form of Hintermüller, Ito & Kunisch (*SIAM J. Optim.* 13(3), 2002, "The primal-dual active
//! set strategy as a semismooth Newton method"), globalised by a line search on the dual
//! (Mangasarian's finite Newton method, *Optim. Methods Softw.* 17(5), 2002; see also Nocedal &
//! Wright, *Numerical Optimization*, 2nd ed., §16.5 for active-set methods and §16.1 for the
//! KKT system with the active set fixed).
//!
//! **Why dual.** The Hessian is diagonal, so the Lagrangian separates: for multipliers y of
//! `Bx = b` (y = −λ, λ in clarabel's sign) each variable's minimiser is the clamp
//! `x_i(y) = clamp((Bᵀy)_i / (2 w_i), l_i, u_i)`, and the dual function
//! `g(y) = bᵀy + Σ_i (w_i x_i² − (Bᵀy)_i x_i)` is concave and piecewise quadratic in only
//! m variables, with gradient `∇g = b − B x(y)`. Maximising it needs no feasible starting point
//! (a primal active-set method would, and finding one is itself an LP), every iterate satisfies
//! the bounds, stationarity and complementarity exactly, and only `B x = b` is iterated to.
//! With the clamping pattern fixed (free set F), `∇g` is affine and its zero solves the
//! m × m system `M_F y = b − B_A x_A`, `M_F = B_F W_F⁻¹ B_Fᵀ / 2` (A: the clamped variables)
//! — one dense Cholesky factorisation of a small matrix per iteration, formed from the sparse
//! columns in O(Σ nnz_i²). Goldfarb–Idnani (*Math. Program.* 27, 1983) would instead add one
//! bound per iteration to a factorisation in the full n-space; with ~33 of 98 bounds active
//! at a gait-size frame (mean over the test instances) that is ~33 updates in n = 98,
//! against the 3 (at most 8) m = 23 solves measured here.
//!
//! **Algorithm.** Start from the unconstrained minimum-norm point (all variables free:
//! `y₀ = (B W⁻¹ Bᵀ / 2)⁻¹ b`). Then repeat: clamp, stop when `‖b − Bx‖∞ ≤ 10⁻¹² · scale`
//! (scale: `max(1, ‖b‖∞, max_j Σ_i |B_ji x_i|)`), else take the Newton step `d` of the current
//! pattern and accept `y + t d` with t = 1, 1/2, … by the Armijo test on g (or t = 1 when the
//! new pattern equals the one the step was computed with: the step then lands on the piece it
//! was computed for, which is the end). When the free variables do not reach every row (B_F
//! rank-deficient; an intermediate pattern may do this) the step uses `M_F + 10⁻⁶ M_all`
//! (`M_all`: all variables free), still an ascent direction. A row of B without entries (a DOF no actuator reaches) is dropped
//! when its right-hand side is 0. When the problem cannot be solved this way — a zero weight
//! (not strictly convex), `B W⁻¹ Bᵀ` singular (dependent rows, or an empty row with b_j ≠ 0), a
//! failed line search or the iteration limit (the usual outcome for an infeasible problem,
//! whose dual is unbounded) — [`ActiveSetWorkspace::solve`] reports [`ActiveSetOutcome::Unsolved`]
//! and the caller falls back to the interior-point solver, so infeasibility is always decided
//! by clarabel with its own certificate.
//!
//! **Output.** The returned x satisfies the bounds exactly (clamped variables sit on their
//! bound), multipliers are in clarabel's sign (`2 w x + Bᵀλ + ν = 0`, ν the bound multipliers)
//! and [`Kkt`] residuals are recomputed from the data as [`kkt_residuals`](crate::kkt_residuals)
//! would on the equivalent conic problem (bounds as rows). The workspace allocates only when
//! the problem grows; a solve is deterministic (cold start, fixed operation order).
//!
//! # Example
//! ```
//! use optim::active_set::{ActiveSetOutcome, ActiveSetWorkspace, DiagonalQp};
//! use optim::SparseMatrix;
//! // min x0² + x1² s.t. x0 + x1 = 3, 0 ≤ x0 ≤ 1, x1 ≥ 0: the unconstrained optimum
//! // (1.5, 1.5) violates x0 ≤ 1, so x = (1, 2)
//! let b = SparseMatrix::from_dense_row_major(1, 2, &[1.0, 1.0])?;
//! let mut ws = ActiveSetWorkspace::default();
//! let qp = DiagonalQp {
//!     matrix: &b,
//!     rhs: &[3.0],
//!     weights: &[1.0, 1.0],
//!     lower: &[0.0, 0.0],
//!     upper: &[1.0, f64::INFINITY],
//! };
//! assert!(matches!(ws.solve(&qp)?, ActiveSetOutcome::Solved { .. }));
//! assert_eq!(ws.x(), &[1.0, 2.0]);
//! // stationarity on the free x1: 2·2 + λ = 0
//! assert!((ws.multipliers()[0] + 4.0).abs() < 1e-12);
//! // x0 at its upper bound with multiplier ν0 = −(2·1 + λ) = 2 ≥ 0
//! assert!((ws.bound_multipliers()[0] - 2.0).abs() < 1e-12);
//! assert!(ws.kkt().max() < 1e-14);
//! # Ok::<(), optim::OptimError>(())
//! ```

use serde::{Deserialize, Serialize};

use crate::conic::Kkt;
use crate::error::{FrameTag, OptimError, Result, check_finite, check_len, out_of_range};
use crate::matrix::SparseMatrix;

/// Relative stopping tolerance on `‖b − Bx‖∞`.
const TOLERANCE: f64 = 1e-12;
/// Relative pivot below which a Cholesky factorisation is declared singular (against the
/// diagonal of `B W⁻¹ Bᵀ`).
const PIVOT: f64 = 1e-11;
/// Weight of `M_all` added to a singular `M_F`.
const REGULARISATION: f64 = 1e-6;
/// Armijo constant.
const ARMIJO: f64 = 1e-4;
/// Maximum step halvings.
const HALVINGS: u32 = 60;

/// The data of one QP `min Σ w x² s.t. B x = b, l ≤ x ≤ u`, borrowed.
#[derive(Debug, Clone, Copy)]
pub struct DiagonalQp<'a> {
    /// B, `m × n` (CSC; rows strictly increasing within each column).
    pub matrix: &'a SparseMatrix,
    /// Right-hand side b, length m.
    pub rhs: &'a [f64],
    /// Weights w, finite and > 0 (a zero weight makes the solver report
    /// [`Unsolved::ZeroWeight`]), length n.
    pub weights: &'a [f64],
    /// Lower bounds l (may be −∞), length n.
    pub lower: &'a [f64],
    /// Upper bounds u (may be +∞), ≥ l, length n.
    pub upper: &'a [f64],
}

/// Why the active-set method did not solve a problem (the caller then uses an interior-point
/// solver, which also decides infeasibility).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Unsolved {
    /// A weight is 0: the objective is not strictly convex in that variable.
    ZeroWeight {
        /// Index of the variable.
        index: usize,
    },
    /// `B W⁻¹ Bᵀ` is singular: linearly dependent rows, or a row no variable reaches with a
    /// non-zero right-hand side (infeasible).
    RankDeficient,
    /// No step length passed the line search (numerical stall, or an unbounded dual:
    /// the constraints may be infeasible).
    LineSearch,
    /// The iteration limit `100 + n` was reached (typically: infeasible constraints).
    IterationLimit,
}

/// Result of [`ActiveSetWorkspace::solve`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum ActiveSetOutcome {
    /// Solved: read [`ActiveSetWorkspace::x`] and the multipliers.
    Solved {
        /// Newton (active-set) iterations after the minimum-norm start.
        iterations: u32,
    },
    /// Not solved; use another solver.
    Unsolved {
        /// Why.
        reason: Unsolved,
        /// Iterations done.
        iterations: u32,
    },
}

/// Reusable buffers of the active-set solver (allocation only when a problem is larger than
/// any before).
#[derive(Debug, Clone, Default)]
pub struct ActiveSetWorkspace {
    m: usize,
    n: usize,
    /// `B W⁻¹ Bᵀ / 2` over all variables, m × m row-major (lower triangle used).
    m_all: Vec<f64>,
    /// The matrix of the current pattern, then its Cholesky factor (lower, in place).
    factor: Vec<f64>,
    y: Vec<f64>,
    y_trial: Vec<f64>,
    step: Vec<f64>,
    grad: Vec<f64>,
    row_scale: Vec<f64>,
    c: Vec<f64>,
    c_trial: Vec<f64>,
    x: Vec<f64>,
    x_trial: Vec<f64>,
    free: Vec<bool>,
    free_trial: Vec<bool>,
    /// Rows of B without any entry.
    empty_row: Vec<bool>,
    lambda: Vec<f64>,
    nu: Vec<f64>,
    kkt: Kkt,
}

impl ActiveSetWorkspace {
    /// Solves `qp`. On [`ActiveSetOutcome::Solved`], [`x`](Self::x),
    /// [`multipliers`](Self::multipliers) and [`bound_multipliers`](Self::bound_multipliers)
    /// hold the solution.
    ///
    /// # Errors
    /// [`OptimError::Dimension`] for inconsistent lengths, [`OptimError::NonFinite`] for a
    /// non-finite right-hand side, weight or matrix entry, [`OptimError::Index`] for a row
    /// index out of range, [`OptimError::OutOfRange`] for a negative weight,
    /// [`OptimError::CrossedBounds`] for `l > u`, NaN bounds or `l = +∞` / `u = −∞`.
    pub fn solve(&mut self, qp: &DiagonalQp<'_>) -> Result<ActiveSetOutcome> {
        let (m, n) = self.check_and_size(qp)?;
        if let Some(index) = qp.weights.iter().position(|&w| w == 0.0) {
            return Ok(ActiveSetOutcome::Unsolved {
                reason: Unsolved::ZeroWeight { index },
                iterations: 0,
            });
        }
        let unsolved = |reason, iterations| ActiveSetOutcome::Unsolved { reason, iterations };
        // a row without entries is the equation 0 = b_j: redundant if b_j = 0 (kept out of the
        // solve by a unit diagonal, y_j = 0), else infeasible (left to the caller's solver)
        if (0..m).any(|j| self.empty_row[j] && qp.rhs[j] != 0.0) {
            return Ok(unsolved(Unsolved::RankDeficient, 0));
        }
        // start: all variables free, y₀ = M_all⁻¹ b
        self.free.iter_mut().for_each(|f| *f = true);
        form(qp, &self.free, &self.empty_row, &mut self.m_all);
        self.factor.copy_from_slice(&self.m_all);
        if !cholesky(&mut self.factor, &self.m_all, m) {
            return Ok(unsolved(Unsolved::RankDeficient, 0));
        }
        self.y.copy_from_slice(qp.rhs);
        crate::dense::cholesky_solve(&self.factor, m, &mut self.y);
        let mut value = evaluate(qp, &self.y, &mut self.c, &mut self.x, &mut self.free);
        let limit = 100 + n as u32;
        let mut iterations = 0u32;
        loop {
            let scale = self.residual(qp);
            let gnorm = self.grad.iter().fold(0.0_f64, |a, g| a.max(g.abs()));
            if !gnorm.is_finite() || !value.is_finite() {
                return Ok(unsolved(Unsolved::LineSearch, iterations));
            }
            if gnorm <= TOLERANCE * scale {
                break;
            }
            if iterations >= limit {
                return Ok(unsolved(Unsolved::IterationLimit, iterations));
            }
            iterations += 1;
            // Newton step of the current pattern
            form(qp, &self.free, &self.empty_row, &mut self.factor);
            let mut regularised = false;
            if !cholesky(&mut self.factor, &self.m_all, m) {
                form(qp, &self.free, &self.empty_row, &mut self.factor);
                for (f, a) in self.factor.iter_mut().zip(&self.m_all) {
                    *f += REGULARISATION * a;
                }
                if !cholesky(&mut self.factor, &self.m_all, m) {
                    return Ok(unsolved(Unsolved::RankDeficient, iterations));
                }
                regularised = true;
            }
            self.step.copy_from_slice(&self.grad);
            crate::dense::cholesky_solve(&self.factor, m, &mut self.step);
            let slope: f64 = self.grad.iter().zip(&self.step).map(|(g, d)| g * d).sum();
            let mut t = 1.0;
            let mut accepted = false;
            for _ in 0..=HALVINGS {
                for j in 0..m {
                    self.y_trial[j] = self.y[j] + t * self.step[j];
                }
                let trial = evaluate(
                    qp,
                    &self.y_trial,
                    &mut self.c_trial,
                    &mut self.x_trial,
                    &mut self.free_trial,
                );
                let same_piece = t == 1.0 && !regularised && self.free_trial == self.free;
                if same_piece || trial >= value + ARMIJO * t * slope {
                    value = trial;
                    accepted = true;
                    break;
                }
                t *= 0.5;
            }
            if !accepted {
                return Ok(unsolved(Unsolved::LineSearch, iterations));
            }
            std::mem::swap(&mut self.y, &mut self.y_trial);
            std::mem::swap(&mut self.c, &mut self.c_trial);
            std::mem::swap(&mut self.x, &mut self.x_trial);
            std::mem::swap(&mut self.free, &mut self.free_trial);
        }
        // multipliers in clarabel's sign: λ = −y, ν = −(2 w x + Bᵀλ) = c − 2 w x
        for j in 0..m {
            self.lambda[j] = -self.y[j];
        }
        for i in 0..n {
            self.nu[i] = if self.free[i] {
                0.0
            } else {
                self.c[i] - 2.0 * qp.weights[i] * self.x[i]
            };
        }
        self.compute_kkt(qp);
        Ok(ActiveSetOutcome::Solved { iterations })
    }

    /// The primal solution x (length n) of the last successful solve.
    pub fn x(&self) -> &[f64] {
        &self.x[..self.n]
    }

    /// Multipliers λ of `B x = b` (length m) in clarabel's sign: `2 w x + Bᵀλ + ν = 0`.
    pub fn multipliers(&self) -> &[f64] {
        &self.lambda[..self.m]
    }

    /// Bound multipliers ν (length n): clarabel's upper-bound row multiplier minus its
    /// lower-bound one, so ν ≥ 0 on an active upper bound, ν ≤ 0 on an active lower bound and
    /// ν = 0 on a free variable.
    pub fn bound_multipliers(&self) -> &[f64] {
        &self.nu[..self.n]
    }

    /// Relative KKT residuals of the last solution, recomputed from the data with the
    /// definitions of [`Kkt`] on the equivalent conic problem: the m equalities, then one row
    /// `x_i ≤ u_i` per finite upper bound and one `−x_i ≤ −l_i` per finite lower bound, with
    /// slacks `u − x`, `x − l` and row multipliers `max(ν, 0)`, `max(−ν, 0)`.
    pub fn kkt(&self) -> Kkt {
        self.kkt
    }

    /// Computes [`kkt`](Self::kkt) of the current solution.
    fn compute_kkt(&mut self, qp: &DiagonalQp<'_>) {
        self.residual(qp);
        let (m, n) = (self.m, self.n);
        let (x, lambda, nu) = (&self.x, &self.lambda, &self.nu);
        // primal: rows B x − b and the bound rows (A x + s − b with s = u − x, x − l)
        let (mut prim, mut prim_scale) = (0.0_f64, 1.0_f64);
        // self.grad = b − B x
        for j in 0..m {
            let bx = qp.rhs[j] - self.grad[j];
            prim = prim.max(self.grad[j].abs());
            prim_scale = prim_scale.max(qp.rhs[j].abs()).max(bx.abs());
        }
        let (mut dual, mut dual_scale) = (0.0_f64, 1.0_f64);
        let (mut cone, mut cone_scale) = (0.0_f64, 1.0_f64);
        for &l in lambda {
            cone_scale = cone_scale.max(l.abs());
        }
        let (mut pobj, mut bz) = (0.0, 0.0);
        for i in 0..n {
            let (l, u, xi) = (qp.lower[i], qp.upper[i], x[i]);
            let (zu, zl) = (nu[i].max(0.0), (-nu[i]).max(0.0));
            if u.is_finite() {
                let s = u - xi;
                prim = prim.max((xi + s - u).abs());
                prim_scale = prim_scale.max(u.abs()).max(xi.abs()).max(s.abs());
                cone = cone.max(-s).max(-zu);
                cone_scale = cone_scale.max(s.abs()).max(zu);
                bz += u * zu;
            }
            if l.is_finite() {
                let s = xi - l;
                prim = prim.max((-xi + s + l).abs());
                prim_scale = prim_scale.max(l.abs()).max(xi.abs()).max(s.abs());
                cone = cone.max(-s).max(-zl);
                cone_scale = cone_scale.max(s.abs()).max(zl);
                bz -= l * zl;
            }
            // stationarity P x + q + Aᵀz with only the bound rows that exist
            let mut atz: f64 = qp.matrix.column(i).map(|(j, v)| v * lambda[j]).sum();
            if u.is_finite() {
                atz += zu;
            }
            if l.is_finite() {
                atz -= zl;
            }
            let px = 2.0 * qp.weights[i] * xi;
            dual = dual.max((px + atz).abs());
            dual_scale = dual_scale.max(px.abs()).max(atz.abs());
            pobj += qp.weights[i] * xi * xi;
        }
        for j in 0..m {
            bz += qp.rhs[j] * lambda[j];
        }
        let dobj = -pobj - bz;
        self.kkt = Kkt {
            primal: prim / prim_scale,
            dual: dual / dual_scale,
            gap: (pobj - dobj).abs() / 1.0_f64.max(pobj.abs()).max(dobj.abs()),
            cone: cone / cone_scale,
        };
    }

    /// Checks `qp` and sizes the buffers.
    fn check_and_size(&mut self, qp: &DiagonalQp<'_>) -> Result<(usize, usize)> {
        let (m, n) = (qp.rhs.len(), qp.weights.len());
        let b = qp.matrix;
        check_len("active-set matrix rows", b.nrows, m)?;
        check_len("active-set matrix columns", b.ncols, n)?;
        check_len("active-set matrix colptr", b.colptr.len(), n + 1)?;
        check_len("active-set lower bounds", qp.lower.len(), n)?;
        check_len("active-set upper bounds", qp.upper.len(), n)?;
        check_finite("active-set rhs", qp.rhs)?;
        check_finite("active-set weights", qp.weights)?;
        check_finite("active-set matrix", &b.nzval)?;
        let nnz = b.rowval.len();
        if b.nzval.len() != nnz
            || b.colptr[0] != 0
            || b.colptr[n] != nnz
            || b.colptr.windows(2).any(|w| w[0] > w[1])
        {
            return Err(OptimError::Dimension {
                frame: FrameTag(None),
                what: "active-set matrix entries".into(),
                expected: nnz,
                got: b.nzval.len(),
            });
        }
        if let Some(k) = b.rowval.iter().position(|&r| r >= m) {
            return Err(OptimError::Index {
                frame: FrameTag(None),
                what: "active-set matrix row index".into(),
                row: k,
                index: b.rowval[k],
                len: m,
            });
        }
        if let Some(i) = qp.weights.iter().position(|&w| w < 0.0) {
            return Err(out_of_range("active-set weights", i, qp.weights[i], ">= 0"));
        }
        for i in 0..n {
            let (l, u) = (qp.lower[i], qp.upper[i]);
            if l.is_nan() || u.is_nan() || l > u || l == f64::INFINITY || u == f64::NEG_INFINITY {
                return Err(OptimError::CrossedBounds {
                    frame: FrameTag(None),
                    what: "active-set bounds".into(),
                    row: i,
                    lower: l,
                    upper: u,
                });
            }
        }
        self.m = m;
        self.n = n;
        for v in [
            &mut self.y,
            &mut self.y_trial,
            &mut self.step,
            &mut self.grad,
            &mut self.row_scale,
            &mut self.lambda,
        ] {
            v.resize(m, 0.0);
        }
        for v in [&mut self.m_all, &mut self.factor] {
            v.resize(m * m, 0.0);
        }
        for v in [
            &mut self.c,
            &mut self.c_trial,
            &mut self.x,
            &mut self.x_trial,
            &mut self.nu,
        ] {
            v.resize(n, 0.0);
        }
        self.free.resize(n, true);
        self.free_trial.resize(n, true);
        self.empty_row.clear();
        self.empty_row.resize(m, true);
        for &r in &b.rowval {
            self.empty_row[r] = false;
        }
        Ok((m, n))
    }

    /// `grad = b − B x`; returns the scale `max(1, ‖b‖∞, max_j Σ_i |B_ji x_i|)`.
    fn residual(&mut self, qp: &DiagonalQp<'_>) -> f64 {
        self.grad.copy_from_slice(qp.rhs);
        self.row_scale.iter_mut().for_each(|s| *s = 0.0);
        for (i, &xi) in self.x.iter().enumerate() {
            if xi != 0.0 {
                for (j, v) in qp.matrix.column(i) {
                    self.grad[j] -= v * xi;
                    self.row_scale[j] += (v * xi).abs();
                }
            }
        }
        let mut scale = 1.0_f64;
        for (b, s) in qp.rhs.iter().zip(&self.row_scale) {
            scale = scale.max(b.abs()).max(*s);
        }
        scale
    }
}

/// `c = Bᵀy`, `x = clamp(c / 2w, l, u)`, `free = (l < c/2w < u)`; returns the dual function
/// `g(y) = bᵀy + Σ (w x² − c x)`.
fn evaluate(
    qp: &DiagonalQp<'_>,
    y: &[f64],
    c: &mut [f64],
    x: &mut [f64],
    free: &mut [bool],
) -> f64 {
    let mut g: f64 = qp.rhs.iter().zip(y).map(|(b, y)| b * y).sum();
    for i in 0..x.len() {
        let ci: f64 = qp.matrix.column(i).map(|(j, v)| v * y[j]).sum();
        let w = qp.weights[i];
        let v = ci / (2.0 * w);
        let (l, u) = (qp.lower[i], qp.upper[i]);
        let (xi, fi) = if v <= l {
            (l, false)
        } else if v >= u {
            (u, false)
        } else {
            (v, true)
        };
        c[i] = ci;
        x[i] = xi;
        free[i] = fi;
        g += w * xi * xi - ci * xi;
    }
    g
}

/// `out = Σ_{i free} b_i b_iᵀ / (2 w_i)` (lower triangle, m × m row-major), with 1 on the
/// diagonal of the empty rows.
fn form(qp: &DiagonalQp<'_>, free: &[bool], empty_row: &[bool], out: &mut [f64]) {
    let m = empty_row.len();
    out.iter_mut().for_each(|v| *v = 0.0);
    for (j, &e) in empty_row.iter().enumerate() {
        if e {
            out[j * m + j] = 1.0;
        }
    }
    let b = qp.matrix;
    for (i, &f) in free.iter().enumerate() {
        if !f {
            continue;
        }
        let h = 0.5 / qp.weights[i];
        let (lo, hi) = (b.colptr[i], b.colptr[i + 1]);
        for p in lo..hi {
            let (rp, vp) = (b.rowval[p], b.nzval[p] * h);
            for q in lo..=p {
                // rows increase within a column: rowval[q] ≤ rowval[p]
                out[rp * m + b.rowval[q]] += vp * b.nzval[q];
            }
        }
    }
}

/// In-place Cholesky `A = L Lᵀ` of `a` (m × m row-major); `false` if a pivot is
/// ≤ `PIVOT · reference[jj]` or not finite (singular to working accuracy).
fn cholesky(a: &mut [f64], reference: &[f64], m: usize) -> bool {
    crate::dense::cholesky_in_place(a, m, |j| PIVOT * reference[j * m + j])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn qp<'a>(
        b: &'a SparseMatrix,
        rhs: &'a [f64],
        w: &'a [f64],
        l: &'a [f64],
        u: &'a [f64],
    ) -> DiagonalQp<'a> {
        DiagonalQp {
            matrix: b,
            rhs,
            weights: w,
            lower: l,
            upper: u,
        }
    }

    #[test]
    fn no_rows_clamps_zero() {
        let b = SparseMatrix::from_dense_row_major(0, 2, &[]).unwrap();
        let mut ws = ActiveSetWorkspace::default();
        let q = qp(&b, &[], &[1.0, 2.0], &[0.5, -1.0], &[1.0, 1.0]);
        assert_eq!(
            ws.solve(&q).unwrap(),
            ActiveSetOutcome::Solved { iterations: 0 }
        );
        assert_eq!(ws.x(), &[0.5, 0.0]);
        // ν₀ = −2·1·0.5 = −1: the lower bound pushes up
        assert_eq!(ws.bound_multipliers(), &[-1.0, 0.0]);
        assert!(ws.kkt().max() < 1e-15);
    }

    #[test]
    fn degenerate_inputs_are_unsolved_not_wrong() {
        let mut ws = ActiveSetWorkspace::default();
        // zero weight
        let b = SparseMatrix::from_dense_row_major(1, 2, &[1.0, 1.0]).unwrap();
        let unbounded = [f64::INFINITY; 2];
        let q = qp(&b, &[1.0], &[1.0, 0.0], &[0.0, 0.0], &unbounded);
        assert!(matches!(
            ws.solve(&q).unwrap(),
            ActiveSetOutcome::Unsolved {
                reason: Unsolved::ZeroWeight { index: 1 },
                ..
            }
        ));
        // a row no variable reaches: redundant with b = 0, infeasible (handed over) else
        let b = SparseMatrix::from_dense_row_major(2, 2, &[1.0, 1.0, 0.0, 0.0]).unwrap();
        let q = qp(&b, &[1.0, 0.0], &[1.0, 1.0], &[0.0, 0.0], &unbounded);
        assert!(matches!(
            ws.solve(&q).unwrap(),
            ActiveSetOutcome::Solved { .. }
        ));
        assert_eq!(ws.x(), &[0.5, 0.5]);
        assert_eq!(ws.multipliers(), &[-1.0, 0.0]);
        // dependent rows
        let b = SparseMatrix::from_dense_row_major(2, 2, &[1.0, 1.0, 2.0, 2.0]).unwrap();
        let q = qp(&b, &[1.0, 2.0], &[1.0, 1.0], &[0.0, 0.0], &unbounded);
        assert!(matches!(
            ws.solve(&q).unwrap(),
            ActiveSetOutcome::Unsolved {
                reason: Unsolved::RankDeficient,
                ..
            }
        ));
        let b = SparseMatrix::from_dense_row_major(2, 2, &[1.0, 1.0, 0.0, 0.0]).unwrap();
        let q = qp(&b, &[1.0, 0.5], &[1.0, 1.0], &[0.0, 0.0], &unbounded);
        assert!(matches!(
            ws.solve(&q).unwrap(),
            ActiveSetOutcome::Unsolved {
                reason: Unsolved::RankDeficient,
                ..
            }
        ));
        // infeasible: x0 + x1 = 3 with x ≤ 1
        let b = SparseMatrix::from_dense_row_major(1, 2, &[1.0, 1.0]).unwrap();
        let q = qp(&b, &[3.0], &[1.0, 1.0], &[0.0, 0.0], &[1.0, 1.0]);
        assert!(matches!(
            ws.solve(&q).unwrap(),
            ActiveSetOutcome::Unsolved { .. }
        ));
        // bad input is a typed error
        let q = qp(&b, &[3.0], &[1.0, -1.0], &[0.0, 0.0], &[1.0, 1.0]);
        assert!(matches!(
            ws.solve(&q),
            Err(OptimError::OutOfRange { row: 1, .. })
        ));
        let q = qp(&b, &[f64::NAN], &[1.0, 1.0], &[0.0, 0.0], &[1.0, 1.0]);
        assert!(matches!(ws.solve(&q), Err(OptimError::NonFinite { .. })));
        let q = qp(&b, &[1.0], &[1.0, 1.0], &[0.0, 2.0], &[1.0, 1.0]);
        assert!(matches!(
            ws.solve(&q),
            Err(OptimError::CrossedBounds { row: 1, .. })
        ));
    }
}
