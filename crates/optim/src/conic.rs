//! A thin typed layer over clarabel: a sparse problem builder, settings, and checked results.
//!
//! clarabel solves
//!
//! ```text
//! minimise ½ xᵀP x + qᵀx   subject to   A x + s = b,   s ∈ K
//! ```
//!
//! with K a product of cones. [`ProblemBuilder`] collects the objective and constraint rows as
//! triplets (any order), expresses variable bounds as cone rows (clarabel has no bound
//! type), merges neighbouring rows of the same kind into one cone, and assembles P (upper
//! triangle) and A in CSC form in O(nnz) by two stable bucket passes, reusing its buffers
//! across frames. [`solve`] runs clarabel, turns every status other than `Solved` into a typed
//! [`OptimError`] (with the one documented exception of `AlmostSolved`, see
//! [`AlmostSolvedPolicy`]), and recomputes the KKT residuals itself ([`Kkt`]) so that callers
//! and tests can check them independently of clarabel's scaled residuals.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use serde::{Deserialize, Serialize};

use crate::error::{FrameTag, OptimError, Result, Stall};

/// One cone of the product K, in row order.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Cone {
    /// `s = 0` on this many rows: equalities `a·x = b`.
    Zero(usize),
    /// `s ≥ 0` on this many rows: inequalities `a·x ≤ b`.
    Nonnegative(usize),
    /// `s₀ ≥ ‖(s₁, …, s_{k−1})‖₂` on this many (k ≥ 1) rows.
    SecondOrder(usize),
    /// 3-D power cone `s₀^α s₁^(1−α) ≥ |s₂|`, `s₀, s₁ ≥ 0`, with `α ∈ (0, 1)`.
    Power(f64),
}

impl Cone {
    /// Number of rows the cone occupies.
    pub fn dim(&self) -> usize {
        match *self {
            Cone::Zero(k) | Cone::Nonnegative(k) | Cone::SecondOrder(k) => k,
            Cone::Power(_) => 3,
        }
    }

    fn to_clarabel(self) -> SupportedConeT<f64> {
        match self {
            Cone::Zero(k) => SupportedConeT::ZeroConeT(k),
            Cone::Nonnegative(k) => SupportedConeT::NonnegativeConeT(k),
            Cone::SecondOrder(k) => SupportedConeT::SecondOrderConeT(k),
            Cone::Power(a) => SupportedConeT::PowerConeT(a),
        }
    }
}

/// Kind of the linear rows added by [`ProblemBuilder::add_rows`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum RowKind {
    /// `a·x = b` (zero cone).
    Equal,
    /// `a·x ≤ b` (nonnegative cone).
    LessEqual,
}

/// What to do when clarabel reports `AlmostSolved` (the reduced tolerances, clarabel defaults
/// 5e-5 on the gap and 1e-4 on feasibility, met but not the full ones).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum AlmostSolvedPolicy {
    /// Return the solution with [`Status::AlmostSolved`] (a warning the caller can check).
    /// This also applies to `InsufficientProgress` when the iterate clarabel falls back to
    /// passes this crate's own KKT check at [`SolverSettings::almost_tolerance`]. Default.
    #[default]
    Accept,
    /// Return [`OptimError::NotConverged`] with [`Stall::AlmostSolved`] (or
    /// [`Stall::InsufficientProgress`]).
    Reject,
}

/// Which solver handles a QP with a diagonal Hessian and bounds (static optimisation with
/// p = 2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum QpMethod {
    /// The dense dual active-set method of [`active_set`](crate::active_set): exact to
    /// rounding, a few µs at gait size. Falls back to clarabel for a problem it cannot solve
    /// (a zero weight, a DOF no actuator reaches, infeasible constraints). Default.
    #[default]
    ActiveSet,
    /// clarabel's interior point, with the tolerances of [`SolverSettings`].
    Clarabel,
}

/// Solver settings passed to clarabel (plain fields; [`Default`] gives clarabel's defaults
/// except `verbose = false`, one thread and the built-in QDLDL factorisation), plus the
/// choice of [`QpMethod`] for static optimisation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SolverSettings {
    /// Maximum interior-point iterations. Default: 200.
    pub max_iter: u32,
    /// Time limit per solve (s). Default: ∞ (`"inf"` in JSON).
    #[serde(with = "crate::serde_inf")]
    pub time_limit: f64,
    /// Absolute duality-gap tolerance. Default: 1e-8.
    pub tol_gap_abs: f64,
    /// Relative duality-gap tolerance. Default: 1e-8.
    pub tol_gap_rel: f64,
    /// Primal/dual feasibility tolerance. Default: 1e-8.
    pub tol_feas: f64,
    /// Ruiz equilibration of the data. Default: `true`.
    pub equilibrate: bool,
    /// Handling of `AlmostSolved` / `InsufficientProgress`. Default: [`AlmostSolvedPolicy::Accept`].
    pub almost_solved: AlmostSolvedPolicy,
    /// Largest relative KKT residual ([`Kkt::max`]) at which an `InsufficientProgress`
    /// iterate is accepted as `AlmostSolved` under [`AlmostSolvedPolicy::Accept`].
    /// Default: 1e-6.
    pub almost_tolerance: f64,
    /// Maximum iterative-refinement steps per KKT solve. Default: 10 (clarabel's).
    pub refinement_max_iter: u32,
    /// Relative stopping tolerance of iterative refinement. Default: 1e-13 (clarabel's).
    pub refinement_reltol: f64,
    /// Absolute stopping tolerance of iterative refinement. Default: 1e-12 (clarabel's).
    pub refinement_abstol: f64,
    /// Solver of static optimisation with p = 2 (the only problem of this crate with a
    /// diagonal Hessian and no inequality rows). The tolerances above apply to clarabel only;
    /// the active-set solution is exact to rounding. Default: [`QpMethod::ActiveSet`].
    #[serde(default)]
    pub qp_method: QpMethod,
}

impl Default for SolverSettings {
    fn default() -> Self {
        Self {
            max_iter: 200,
            time_limit: f64::INFINITY,
            tol_gap_abs: 1e-8,
            tol_gap_rel: 1e-8,
            tol_feas: 1e-8,
            equilibrate: true,
            almost_solved: AlmostSolvedPolicy::Accept,
            almost_tolerance: 1e-6,
            refinement_max_iter: 10,
            refinement_reltol: 1e-13,
            refinement_abstol: 1e-12,
            qp_method: QpMethod::ActiveSet,
        }
    }
}

impl SolverSettings {
    /// Checks that tolerances are finite and > 0, the time limit > 0 and `max_iter` ≥ 1.
    ///
    /// # Errors
    /// [`OptimError::OutOfRange`] naming the field.
    pub fn validate(&self) -> Result<()> {
        let positive = [
            ("tol_gap_abs", self.tol_gap_abs),
            ("tol_gap_rel", self.tol_gap_rel),
            ("tol_feas", self.tol_feas),
            ("almost_tolerance", self.almost_tolerance),
            ("refinement_reltol", self.refinement_reltol),
            ("refinement_abstol", self.refinement_abstol),
        ];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(crate::error::out_of_range(name, 0, v, "finite and > 0"));
            }
        }
        if self.time_limit.is_nan() || self.time_limit <= 0.0 {
            return Err(crate::error::out_of_range(
                "time_limit",
                0,
                self.time_limit,
                "> 0",
            ));
        }
        if self.max_iter == 0 {
            return Err(crate::error::out_of_range("max_iter", 0, 0.0, ">= 1"));
        }
        Ok(())
    }
}

/// Outcome of a successful solve.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Status {
    /// clarabel's full tolerances were met.
    Solved,
    /// Only the reduced tolerances were met (accepted under [`AlmostSolvedPolicy::Accept`]).
    AlmostSolved,
}

/// KKT residuals of a returned point, recomputed from the assembled data (∞-norms, relative):
///
/// * `primal = ‖Ax + s − b‖ / max(1, ‖b‖, ‖Ax‖, ‖s‖)`
/// * `dual = ‖Px + q + Aᵀz‖ / max(1, ‖Px‖, ‖q‖, ‖Aᵀz‖)`
/// * `gap = |(½xᵀPx + qᵀx) − (−½xᵀPx − bᵀz)| / max(1, |primal obj|, |dual obj|)`
/// * `cone = max(dist(s, K), dist(z, K*)) / max(1, ‖s‖, ‖z‖)` (distance measured as the
///   largest violation of the cone inequality)
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
pub struct Kkt {
    /// Relative primal residual.
    pub primal: f64,
    /// Relative dual (stationarity) residual.
    pub dual: f64,
    /// Relative duality gap.
    pub gap: f64,
    /// Relative cone-membership violation of s and z.
    pub cone: f64,
}

impl Kkt {
    /// The largest of the four residuals.
    pub fn max(&self) -> f64 {
        self.primal.max(self.dual).max(self.gap).max(self.cone)
    }
}

/// Everything clarabel returns, plus the recomputed [`Kkt`] residuals.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Solution {
    /// [`Status::Solved`] or [`Status::AlmostSolved`].
    pub status: Status,
    /// Primal objective `½xᵀPx + qᵀx + constant`.
    pub objective: f64,
    /// Dual objective `−½xᵀPx − bᵀz + constant`.
    pub objective_dual: f64,
    /// Primal variables, length n.
    pub x: Vec<f64>,
    /// Dual variables (multipliers of the rows, in K*), length m. For an equality row
    /// `a·x = b` the multiplier enters stationarity as `Px + q + Aᵀz = 0`.
    pub z: Vec<f64>,
    /// Slacks `s = b − Ax` (in K), length m.
    pub s: Vec<f64>,
    /// Interior-point iterations.
    pub iterations: u32,
    /// clarabel's solve time (s).
    pub solve_time: f64,
    /// clarabel's (scaled) primal residual.
    pub r_prim: f64,
    /// clarabel's (scaled) dual residual.
    pub r_dual: f64,
    /// Residuals recomputed from the unscaled data.
    pub kkt: Kkt,
}

/// An assembled conic problem: `min ½xᵀPx + qᵀx + c  s.t.  Ax + s = b, s ∈ K`. Built only
/// by [`ProblemBuilder::assemble`], so its data are consistent; read it with the accessors.
#[derive(Debug, Clone)]
pub struct ConicProblem {
    p: CscMatrix<f64>,
    q: Vec<f64>,
    a: CscMatrix<f64>,
    b: Vec<f64>,
    cones: Vec<Cone>,
    constant: f64,
}

impl ConicProblem {
    /// Upper triangle of P (n × n, CSC).
    pub fn p(&self) -> &CscMatrix<f64> {
        &self.p
    }
    /// Linear cost q, length n.
    pub fn q(&self) -> &[f64] {
        &self.q
    }
    /// Constraint matrix A (m × n, CSC).
    pub fn a(&self) -> &CscMatrix<f64> {
        &self.a
    }
    /// Right-hand side b, length m.
    pub fn b(&self) -> &[f64] {
        &self.b
    }
    /// Cones in row order; their dimensions add to m.
    pub fn cones(&self) -> &[Cone] {
        &self.cones
    }
    /// Constant added to the objective.
    pub fn constant(&self) -> f64 {
        self.constant
    }
    /// Number of variables n.
    pub fn num_vars(&self) -> usize {
        self.q.len()
    }
    /// Number of constraint rows m.
    pub fn num_rows(&self) -> usize {
        self.b.len()
    }
}

/// Builds a [`ConicProblem`] from triplets, reusing its buffers (call [`reset`](Self::reset)
/// between frames).
///
/// Constraint rows are appended in order; [`equality`](Self::equality) and
/// [`less_equal`](Self::less_equal) rows next to rows of the same kind share one cone.
///
/// # Example
/// ```
/// use optim::{ProblemBuilder, SolverSettings, solve};
/// // min x0 + 2 x1  s.t.  x0 + x1 = 1,  0 <= x <= 10  → x = (1, 0), objective 1
/// let mut pb = ProblemBuilder::new(2);
/// pb.add_linear(0, 1.0)?;
/// pb.add_linear(1, 2.0)?;
/// pb.equality([(0, 1.0), (1, 1.0)], 1.0)?;
/// pb.bounds(0, 0.0, 10.0)?;
/// pb.bounds(1, 0.0, 10.0)?;
/// let sol = solve(pb.assemble(), &SolverSettings::default())?;
/// assert!((sol.objective - 1.0).abs() < 1e-7);
/// assert!((sol.x[0] - 1.0).abs() < 1e-7);
/// # Ok::<(), optim::OptimError>(())
/// ```
#[derive(Debug, Clone)]
pub struct ProblemBuilder {
    n: usize,
    q: Vec<f64>,
    constant: f64,
    // P upper-triangle triplets
    p_row: Vec<usize>,
    p_col: Vec<usize>,
    p_val: Vec<f64>,
    // A triplets and rows
    a_row: Vec<usize>,
    a_col: Vec<usize>,
    a_val: Vec<f64>,
    b: Vec<f64>,
    cones: Vec<Cone>,
    // assembly scratch
    perm: Vec<usize>,
    perm2: Vec<usize>,
    count: Vec<usize>,
    problem: ConicProblem,
    /// Buffers of the active-set path of static optimisation, kept here so that every caller
    /// that reuses a builder across frames (e.g. [`solve_batch`](crate::solve_batch)) reuses
    /// them too.
    pub(crate) dense_qp: crate::static_opt::DenseQpScratch,
}

fn empty_csc(m: usize, n: usize) -> CscMatrix<f64> {
    CscMatrix::new(m, n, vec![0; n + 1], Vec::new(), Vec::new())
}

impl ProblemBuilder {
    /// An empty problem in `n` variables (objective 0, no rows).
    pub fn new(n: usize) -> Self {
        Self {
            n,
            q: vec![0.0; n],
            constant: 0.0,
            p_row: Vec::new(),
            p_col: Vec::new(),
            p_val: Vec::new(),
            a_row: Vec::new(),
            a_col: Vec::new(),
            a_val: Vec::new(),
            b: Vec::new(),
            cones: Vec::new(),
            perm: Vec::new(),
            perm2: Vec::new(),
            count: Vec::new(),
            problem: ConicProblem {
                p: empty_csc(n, n),
                q: Vec::new(),
                a: empty_csc(0, n),
                b: Vec::new(),
                cones: Vec::new(),
                constant: 0.0,
            },
            dense_qp: crate::static_opt::DenseQpScratch::default(),
        }
    }

    /// Clears all data and sets the number of variables to `n`, keeping the allocations.
    pub fn reset(&mut self, n: usize) {
        self.n = n;
        self.q.clear();
        self.q.resize(n, 0.0);
        self.constant = 0.0;
        self.p_row.clear();
        self.p_col.clear();
        self.p_val.clear();
        self.a_row.clear();
        self.a_col.clear();
        self.a_val.clear();
        self.b.clear();
        self.cones.clear();
    }

    /// Number of variables n.
    pub fn num_vars(&self) -> usize {
        self.n
    }

    /// Number of constraint rows added so far.
    pub fn num_rows(&self) -> usize {
        self.b.len()
    }

    fn check_col(&self, j: usize) -> Result<()> {
        if j < self.n {
            Ok(())
        } else {
            Err(OptimError::Index {
                frame: FrameTag(None),
                what: "variable".to_owned(),
                row: self.num_rows(),
                index: j,
                len: self.n,
            })
        }
    }

    fn check_value(what: &str, row: usize, v: f64) -> Result<()> {
        if v.is_finite() {
            Ok(())
        } else {
            Err(OptimError::NonFinite {
                frame: FrameTag(None),
                what: what.to_owned(),
                row,
                value: v,
            })
        }
    }

    /// Adds `c·x_j` to the objective.
    ///
    /// # Errors
    /// [`OptimError::Index`] if `j ≥ n`, [`OptimError::NonFinite`] if `c` is not finite.
    pub fn add_linear(&mut self, j: usize, c: f64) -> Result<()> {
        self.check_col(j)?;
        Self::check_value("linear cost", j, c)?;
        self.q[j] += c;
        Ok(())
    }

    /// Adds the constant `c` to the objective.
    pub fn add_constant(&mut self, c: f64) {
        self.constant += c;
    }

    /// Adds `w·x_i·x_j` to the objective (for `i == j`, `w·x_i²`). The caller keeps the total
    /// P positive semidefinite.
    ///
    /// # Errors
    /// [`OptimError::Index`] or [`OptimError::NonFinite`].
    pub fn add_quadratic(&mut self, i: usize, j: usize, w: f64) -> Result<()> {
        self.check_col(i)?;
        self.check_col(j)?;
        Self::check_value("quadratic cost", i, w)?;
        let (r, c) = if i <= j { (i, j) } else { (j, i) };
        // ½ xᵀPx: a diagonal term w·x² is P_ii = 2w; a cross term w·x_i x_j is P_ij = P_ji = w
        self.p_row.push(r);
        self.p_col.push(c);
        self.p_val.push(if i == j { 2.0 * w } else { w });
        Ok(())
    }

    fn push_cone(&mut self, cone: Cone) {
        match (self.cones.last_mut(), cone) {
            (Some(Cone::Zero(k)), Cone::Zero(d))
            | (Some(Cone::Nonnegative(k)), Cone::Nonnegative(d)) => *k += d,
            _ => self.cones.push(cone),
        }
    }

    fn push_row<I>(&mut self, terms: I, sign: f64, b: f64) -> Result<()>
    where
        I: IntoIterator<Item = (usize, f64)>,
    {
        let row = self.b.len();
        Self::check_value("right-hand side", row, b)?;
        let start = self.a_val.len();
        for (j, v) in terms {
            if let Err(e) = self
                .check_col(j)
                .and_then(|()| Self::check_value("coefficient", row, v))
            {
                self.a_row.truncate(start);
                self.a_col.truncate(start);
                self.a_val.truncate(start);
                return Err(e);
            }
            self.a_row.push(row);
            self.a_col.push(j);
            self.a_val.push(sign * v);
        }
        self.b.push(b);
        Ok(())
    }

    /// Appends the equality `Σ v·x_j = b` over `terms = [(j, v), …]`. Repeated `j` add up.
    ///
    /// # Errors
    /// [`OptimError::Index`] or [`OptimError::NonFinite`]; the row is then not added.
    pub fn equality<I>(&mut self, terms: I, b: f64) -> Result<()>
    where
        I: IntoIterator<Item = (usize, f64)>,
    {
        self.push_row(terms, 1.0, b)?;
        self.push_cone(Cone::Zero(1));
        Ok(())
    }

    /// Appends the inequality `Σ v·x_j ≤ b`.
    ///
    /// # Errors
    /// As [`equality`](Self::equality).
    pub fn less_equal<I>(&mut self, terms: I, b: f64) -> Result<()>
    where
        I: IntoIterator<Item = (usize, f64)>,
    {
        self.push_row(terms, 1.0, b)?;
        self.push_cone(Cone::Nonnegative(1));
        Ok(())
    }

    /// Appends the inequality `Σ v·x_j ≥ b`.
    ///
    /// # Errors
    /// As [`equality`](Self::equality).
    pub fn greater_equal<I>(&mut self, terms: I, b: f64) -> Result<()>
    where
        I: IntoIterator<Item = (usize, f64)>,
    {
        self.push_row(terms, -1.0, -b)?;
        self.push_cone(Cone::Nonnegative(1));
        Ok(())
    }

    /// Bounds `lower ≤ x_j ≤ upper` as up to two nonnegative-cone rows; an infinite side adds
    /// no row.
    ///
    /// # Errors
    /// [`OptimError::CrossedBounds`] if `lower > upper`, [`OptimError::NonFinite`] for NaN or a
    /// bound of the wrong infinity, [`OptimError::Index`].
    pub fn bounds(&mut self, j: usize, lower: f64, upper: f64) -> Result<()> {
        self.check_col(j)?;
        if lower.is_nan() || lower == f64::INFINITY {
            return Err(OptimError::NonFinite {
                frame: FrameTag(None),
                what: "lower bound".into(),
                row: j,
                value: lower,
            });
        }
        if upper.is_nan() || upper == f64::NEG_INFINITY {
            return Err(OptimError::NonFinite {
                frame: FrameTag(None),
                what: "upper bound".into(),
                row: j,
                value: upper,
            });
        }
        if lower > upper {
            return Err(OptimError::CrossedBounds {
                frame: FrameTag(None),
                what: "bounds".into(),
                row: j,
                lower,
                upper,
            });
        }
        if upper.is_finite() {
            self.less_equal([(j, 1.0)], upper)?;
        }
        if lower.is_finite() {
            self.greater_equal([(j, 1.0)], lower)?;
        }
        Ok(())
    }

    fn push_affine_rows(&mut self, exprs: &[(&[(usize, f64)], f64)]) -> Result<()> {
        // s_k = c_k·x + d_k  ⇔  A row = −c_k, b = d_k
        let start_rows = self.b.len();
        let start = self.a_val.len();
        for (terms, d) in exprs {
            if let Err(e) = self.push_row(terms.iter().copied(), -1.0, *d) {
                self.a_row.truncate(start);
                self.a_col.truncate(start);
                self.a_val.truncate(start);
                self.b.truncate(start_rows);
                return Err(e);
            }
        }
        Ok(())
    }

    /// Appends one row per entry of `rhs`, all equalities ([`RowKind::Equal`]: `a·x = b`) or
    /// all inequalities ([`RowKind::LessEqual`]: `a·x ≤ b`), with no coefficients yet; fill
    /// them with [`add_entry`](Self::add_entry). Returns the index of the first new row.
    ///
    /// # Errors
    /// [`OptimError::NonFinite`] for a non-finite right-hand side (no row is then added).
    pub fn add_rows<I>(&mut self, kind: RowKind, rhs: I) -> Result<usize>
    where
        I: IntoIterator<Item = f64>,
    {
        let first = self.b.len();
        for v in rhs {
            if !v.is_finite() {
                let row = self.b.len();
                self.b.truncate(first);
                return Err(OptimError::NonFinite {
                    frame: FrameTag(None),
                    what: "right-hand side".into(),
                    row,
                    value: v,
                });
            }
            self.b.push(v);
        }
        let k = self.b.len() - first;
        if k > 0 {
            self.push_cone(match kind {
                RowKind::Equal => Cone::Zero(k),
                RowKind::LessEqual => Cone::Nonnegative(k),
            });
        }
        Ok(first)
    }

    /// Adds `v` to the coefficient `A[row, col]` of an existing row (for a row from
    /// [`add_rows`](Self::add_rows), `equality` or `less_equal` this is the coefficient of
    /// `x_col` in `a·x`). Repeated entries add up.
    ///
    /// # Errors
    /// [`OptimError::Index`] for `row` or `col` out of range, [`OptimError::NonFinite`].
    pub fn add_entry(&mut self, row: usize, col: usize, v: f64) -> Result<()> {
        if row >= self.b.len() {
            return Err(OptimError::Index {
                frame: FrameTag(None),
                what: "constraint row".into(),
                row,
                index: row,
                len: self.b.len(),
            });
        }
        self.check_col(col)?;
        Self::check_value("coefficient", row, v)?;
        self.a_row.push(row);
        self.a_col.push(col);
        self.a_val.push(v);
        Ok(())
    }

    /// Adds `v` to the right-hand side `b[row]` of an existing row.
    ///
    /// # Errors
    /// [`OptimError::Index`] for `row` out of range, [`OptimError::NonFinite`].
    pub fn add_rhs(&mut self, row: usize, v: f64) -> Result<()> {
        if row >= self.b.len() {
            return Err(OptimError::Index {
                frame: FrameTag(None),
                what: "constraint row".into(),
                row,
                index: row,
                len: self.b.len(),
            });
        }
        Self::check_value("right-hand side", row, v)?;
        self.b[row] += v;
        Ok(())
    }

    /// Appends the second-order cone `e₀ ≥ ‖(e₁, …, e_k)‖₂` on affine expressions
    /// `e_i = Σ v·x_j + d_i` given as `(terms, d_i)`.
    ///
    /// # Errors
    /// As [`equality`](Self::equality); an empty `exprs` is [`OptimError::Dimension`].
    pub fn second_order_cone(&mut self, exprs: &[(&[(usize, f64)], f64)]) -> Result<()> {
        if exprs.is_empty() {
            return Err(OptimError::Dimension {
                frame: FrameTag(None),
                what: "second-order cone".into(),
                expected: 1,
                got: 0,
            });
        }
        self.push_affine_rows(exprs)?;
        self.push_cone(Cone::SecondOrder(exprs.len()));
        Ok(())
    }

    /// Appends the power cone `e₀^α e₁^(1−α) ≥ |e₂|`, `e₀, e₁ ≥ 0`, on three affine
    /// expressions, `α ∈ (0, 1)`.
    ///
    /// # Errors
    /// [`OptimError::OutOfRange`] for α outside (0, 1), else as [`equality`](Self::equality).
    pub fn power_cone(&mut self, alpha: f64, exprs: [(&[(usize, f64)], f64); 3]) -> Result<()> {
        if !(alpha > 0.0 && alpha < 1.0) {
            return Err(crate::error::out_of_range(
                "power cone alpha",
                self.num_rows(),
                alpha,
                "in (0, 1)",
            ));
        }
        self.push_affine_rows(&exprs)?;
        self.push_cone(Cone::Power(alpha));
        Ok(())
    }

    /// Assembles P (upper triangle) and A in CSC form and returns the problem. Duplicate
    /// entries are summed. O(nnz + n + m); reuses the builder's buffers.
    pub fn assemble(&mut self) -> &ConicProblem {
        let n = self.n;
        let m = self.b.len();
        let prob = &mut self.problem;
        csc_from_triplets(
            n,
            n,
            &self.p_row,
            &self.p_col,
            &self.p_val,
            &mut self.perm,
            &mut self.perm2,
            &mut self.count,
            &mut prob.p,
        );
        csc_from_triplets(
            m,
            n,
            &self.a_row,
            &self.a_col,
            &self.a_val,
            &mut self.perm,
            &mut self.perm2,
            &mut self.count,
            &mut prob.a,
        );
        prob.q.clear();
        prob.q.extend_from_slice(&self.q);
        prob.b.clear();
        prob.b.extend_from_slice(&self.b);
        prob.cones.clear();
        prob.cones.extend_from_slice(&self.cones);
        prob.constant = self.constant;
        &self.problem
    }
}

/// CSC from triplets by two stable counting sorts (by row, then by column), summing
/// duplicates. All buffers are reused.
#[allow(clippy::too_many_arguments)]
fn csc_from_triplets(
    m: usize,
    n: usize,
    rows: &[usize],
    cols: &[usize],
    vals: &[f64],
    perm: &mut Vec<usize>,
    perm2: &mut Vec<usize>,
    count: &mut Vec<usize>,
    out: &mut CscMatrix<f64>,
) {
    let nnz = vals.len();
    // pass 1: order by row
    count.clear();
    count.resize(m + 1, 0);
    for &r in rows {
        count[r + 1] += 1;
    }
    for i in 0..m {
        count[i + 1] += count[i];
    }
    perm.clear();
    perm.resize(nnz, 0);
    for (k, &r) in rows.iter().enumerate() {
        perm[count[r]] = k;
        count[r] += 1;
    }
    // pass 2: stable order by column
    count.clear();
    count.resize(n + 1, 0);
    for &c in cols {
        count[c + 1] += 1;
    }
    for j in 0..n {
        count[j + 1] += count[j];
    }
    perm2.clear();
    perm2.resize(nnz, 0);
    for &k in perm.iter() {
        let c = cols[k];
        perm2[count[c]] = k;
        count[c] += 1;
    }
    // emit, merging duplicates (adjacent after the sort)
    out.m = m;
    out.n = n;
    out.colptr.clear();
    out.colptr.resize(n + 1, 0);
    out.rowval.clear();
    out.nzval.clear();
    let mut col = 0usize;
    for &k in perm2.iter() {
        let (r, c, v) = (rows[k], cols[k], vals[k]);
        while col < c {
            col += 1;
            out.colptr[col] = out.rowval.len();
        }
        let start = out.colptr[c];
        if out.rowval.len() > start && out.rowval.last() == Some(&r) {
            if let Some(last) = out.nzval.last_mut() {
                *last += v;
            }
        } else {
            out.rowval.push(r);
            out.nzval.push(v);
        }
    }
    while col < n {
        col += 1;
        out.colptr[col] = out.rowval.len();
    }
}

/// Solves an assembled problem with clarabel and checks the outcome.
///
/// # Errors
/// * [`OptimError::Infeasible`] for `PrimalInfeasible` / `AlmostPrimalInfeasible`;
/// * [`OptimError::Unbounded`] for `DualInfeasible` / `AlmostDualInfeasible`;
/// * [`OptimError::NotConverged`] for `MaxIterations`, `MaxTime`, `NumericalError`,
///   `CallbackTerminated`, and for `AlmostSolved` / `InsufficientProgress` unless accepted
///   by [`AlmostSolvedPolicy::Accept`] (see there);
/// * [`OptimError::Setup`] if clarabel rejects the data or settings.
pub fn solve(problem: &ConicProblem, settings: &SolverSettings) -> Result<Solution> {
    settings.validate()?;
    let cl_settings = DefaultSettingsBuilder::<f64>::default()
        .verbose(false)
        .max_iter(settings.max_iter)
        .time_limit(settings.time_limit)
        .tol_gap_abs(settings.tol_gap_abs)
        .tol_gap_rel(settings.tol_gap_rel)
        .tol_feas(settings.tol_feas)
        .equilibrate_enable(settings.equilibrate)
        .iterative_refinement_enable(settings.refinement_max_iter > 0)
        .iterative_refinement_max_iter(settings.refinement_max_iter)
        .iterative_refinement_reltol(settings.refinement_reltol)
        .iterative_refinement_abstol(settings.refinement_abstol)
        .max_threads(1)
        .direct_solve_method("qdldl".to_owned())
        .build()
        .map_err(|e| OptimError::Setup {
            frame: FrameTag(None),
            message: e.to_string(),
        })?;
    if problem.num_vars() == 0 {
        return solve_without_variables(problem);
    }
    let cones: Vec<SupportedConeT<f64>> = problem.cones.iter().map(|c| c.to_clarabel()).collect();
    let mut solver = DefaultSolver::new(
        &problem.p,
        &problem.q,
        &problem.a,
        &problem.b,
        &cones,
        cl_settings,
    )
    .map_err(|e| OptimError::Setup {
        frame: FrameTag(None),
        message: e.to_string(),
    })?;
    solver.solve();
    let sol = &solver.solution;
    let iterations = sol.iterations;
    let not_converged = |reason| OptimError::NotConverged {
        frame: FrameTag(None),
        reason,
        iterations,
        r_prim: sol.r_prim,
        r_dual: sol.r_dual,
    };
    let accept = settings.almost_solved == AlmostSolvedPolicy::Accept;
    let status = match sol.status {
        SolverStatus::Solved => Status::Solved,
        SolverStatus::AlmostSolved if accept => Status::AlmostSolved,
        SolverStatus::AlmostSolved => return Err(not_converged(Stall::AlmostSolved)),
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
            return Err(OptimError::Infeasible {
                frame: FrameTag(None),
                almost: sol.status == SolverStatus::AlmostPrimalInfeasible,
                iterations,
            });
        }
        SolverStatus::DualInfeasible | SolverStatus::AlmostDualInfeasible => {
            return Err(OptimError::Unbounded {
                frame: FrameTag(None),
                almost: sol.status == SolverStatus::AlmostDualInfeasible,
                iterations,
            });
        }
        SolverStatus::InsufficientProgress => {
            let kkt = kkt_residuals(problem, &sol.x, &sol.s, &sol.z);
            if accept && kkt.max() <= settings.almost_tolerance {
                Status::AlmostSolved
            } else {
                return Err(not_converged(Stall::InsufficientProgress));
            }
        }
        SolverStatus::MaxIterations => return Err(not_converged(Stall::MaxIterations)),
        SolverStatus::MaxTime => return Err(not_converged(Stall::MaxTime)),
        SolverStatus::NumericalError => return Err(not_converged(Stall::NumericalError)),
        SolverStatus::CallbackTerminated | SolverStatus::Unsolved => {
            return Err(not_converged(Stall::Other));
        }
    };
    let kkt = kkt_residuals(problem, &sol.x, &sol.s, &sol.z);
    Ok(Solution {
        status,
        objective: sol.obj_val + problem.constant,
        objective_dual: sol.obj_val_dual + problem.constant,
        x: sol.x.clone(),
        z: sol.z.clone(),
        s: sol.s.clone(),
        iterations,
        solve_time: sol.solve_time,
        r_prim: sol.r_prim,
        r_dual: sol.r_dual,
        kkt,
    })
}

/// A problem without variables (clarabel cannot factor an empty KKT matrix): feasible iff
/// `s = b` lies in K.
fn solve_without_variables(problem: &ConicProblem) -> Result<Solution> {
    let mut r = 0;
    let scale = 1.0_f64.max(inf_norm(&problem.b));
    for c in &problem.cones {
        let d = c.dim();
        if cone_violation(c, &problem.b[r..r + d], false) > 1e-12 * scale {
            return Err(OptimError::Infeasible {
                frame: FrameTag(None),
                almost: false,
                iterations: 0,
            });
        }
        r += d;
    }
    let z = vec![0.0; problem.num_rows()];
    let kkt = kkt_residuals(problem, &[], &problem.b, &z);
    Ok(Solution {
        status: Status::Solved,
        objective: problem.constant,
        objective_dual: problem.constant,
        x: Vec::new(),
        z,
        s: problem.b.clone(),
        iterations: 0,
        solve_time: 0.0,
        r_prim: 0.0,
        r_dual: 0.0,
        kkt,
    })
}

fn inf_norm(v: &[f64]) -> f64 {
    v.iter().fold(0.0_f64, |a, x| a.max(x.abs()))
}

/// y = M x for CSC M (upper triangle only when `sym`; then the mirrored part is added too).
fn csc_mul(mat: &CscMatrix<f64>, x: &[f64], sym: bool, y: &mut [f64]) {
    y.iter_mut().for_each(|v| *v = 0.0);
    for j in 0..mat.n {
        for k in mat.colptr[j]..mat.colptr[j + 1] {
            let i = mat.rowval[k];
            let v = mat.nzval[k];
            y[i] += v * x[j];
            if sym && i != j {
                y[j] += v * x[i];
            }
        }
    }
}

/// y = Mᵀ x for CSC M.
fn csc_mul_t(mat: &CscMatrix<f64>, x: &[f64], y: &mut [f64]) {
    for (j, yj) in y.iter_mut().enumerate().take(mat.n) {
        let mut acc = 0.0;
        for k in mat.colptr[j]..mat.colptr[j + 1] {
            acc += mat.nzval[k] * x[mat.rowval[k]];
        }
        *yj = acc;
    }
}

/// Largest violation of `v ∈ cone` (`dual = false`) or `v ∈ cone*` (`dual = true`).
fn cone_violation(cone: &Cone, v: &[f64], dual: bool) -> f64 {
    match *cone {
        Cone::Zero(_) => {
            if dual {
                0.0
            } else {
                inf_norm(v)
            }
        }
        Cone::Nonnegative(_) => v.iter().fold(0.0_f64, |a, &x| a.max(-x)),
        Cone::SecondOrder(_) => {
            let t = v[0];
            let norm = v[1..].iter().map(|x| x * x).sum::<f64>().sqrt();
            (norm - t).max(0.0)
        }
        Cone::Power(alpha) => {
            let (u, w, z) = (v[0], v[1], v[2]);
            let neg = (-u).max(-w).max(0.0);
            if u <= 0.0 || w <= 0.0 {
                return neg.max(z.abs());
            }
            // primal: u^α w^(1−α) ≥ |z|; dual: (u/α)^α (w/(1−α))^(1−α) ≥ |z|
            let lhs = if dual {
                (u / alpha).powf(alpha) * (w / (1.0 - alpha)).powf(1.0 - alpha)
            } else {
                u.powf(alpha) * w.powf(1.0 - alpha)
            };
            (z.abs() - lhs).max(0.0)
        }
    }
}

/// Recomputes the relative KKT residuals ([`Kkt`]) of `(x, s, z)` for `problem`.
pub fn kkt_residuals(problem: &ConicProblem, x: &[f64], s: &[f64], z: &[f64]) -> Kkt {
    let m = problem.b.len();
    let n = problem.q.len();
    if x.len() != n || s.len() != m || z.len() != m {
        return Kkt {
            primal: f64::INFINITY,
            dual: f64::INFINITY,
            gap: f64::INFINITY,
            cone: f64::INFINITY,
        };
    }
    let mut ax = vec![0.0; m];
    csc_mul(&problem.a, x, false, &mut ax);
    let mut px = vec![0.0; n];
    csc_mul(&problem.p, x, true, &mut px);
    let mut atz = vec![0.0; n];
    csc_mul_t(&problem.a, z, &mut atz);
    let prim = (0..m).fold(0.0_f64, |a, i| a.max((ax[i] + s[i] - problem.b[i]).abs()));
    let prim_scale = 1.0_f64
        .max(inf_norm(&problem.b))
        .max(inf_norm(&ax))
        .max(inf_norm(s));
    let dual = (0..n).fold(0.0_f64, |a, j| a.max((px[j] + problem.q[j] + atz[j]).abs()));
    let dual_scale = 1.0_f64
        .max(inf_norm(&px))
        .max(inf_norm(&problem.q))
        .max(inf_norm(&atz));
    let xpx: f64 = x.iter().zip(&px).map(|(a, b)| a * b).sum();
    let qx: f64 = x.iter().zip(&problem.q).map(|(a, b)| a * b).sum();
    let bz: f64 = problem.b.iter().zip(z).map(|(a, b)| a * b).sum();
    let pobj = 0.5 * xpx + qx;
    let dobj = -0.5 * xpx - bz;
    let gap = (pobj - dobj).abs() / 1.0_f64.max(pobj.abs()).max(dobj.abs());
    let mut cone = 0.0_f64;
    let mut r = 0;
    for c in &problem.cones {
        let d = c.dim();
        cone = cone
            .max(cone_violation(c, &s[r..r + d], false))
            .max(cone_violation(c, &z[r..r + d], true));
        r += d;
    }
    let cone_scale = 1.0_f64.max(inf_norm(s)).max(inf_norm(z));
    Kkt {
        primal: prim / prim_scale,
        dual: dual / dual_scale,
        gap,
        cone: cone / cone_scale,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csc_assembly_sums_duplicates_and_sorts() {
        let mut pb = ProblemBuilder::new(3);
        pb.less_equal([(2, 1.0), (0, 2.0), (2, 0.5)], 1.0).unwrap();
        pb.equality([(1, 3.0)], 2.0).unwrap();
        pb.less_equal([(0, -1.0)], 0.0).unwrap();
        let p = pb.assemble();
        assert_eq!(p.a.colptr, vec![0, 2, 3, 4]);
        assert_eq!(p.a.rowval, vec![0, 2, 1, 0]);
        assert_eq!(p.a.nzval, vec![2.0, -1.0, 3.0, 1.5]);
        assert_eq!(
            p.cones,
            vec![Cone::Nonnegative(1), Cone::Zero(1), Cone::Nonnegative(1)]
        );
    }

    #[test]
    fn qp_with_cross_term() {
        // min x² + y² + xy − 3x  (no constraints beyond a loose bound)
        // ∇: 2x + y = 3, 2y + x = 0 → x = 2, y = −1, objective 4 + 1 − 2 − 6 = −3
        let mut pb = ProblemBuilder::new(2);
        pb.add_quadratic(0, 0, 1.0).unwrap();
        pb.add_quadratic(1, 1, 1.0).unwrap();
        pb.add_quadratic(1, 0, 1.0).unwrap();
        pb.add_linear(0, -3.0).unwrap();
        pb.bounds(0, -10.0, 10.0).unwrap();
        let sol = solve(pb.assemble(), &SolverSettings::default()).unwrap();
        assert!(
            (sol.x[0] - 2.0).abs() < 1e-7 && (sol.x[1] + 1.0).abs() < 1e-7,
            "{:?}",
            sol.x
        );
        assert!((sol.objective + 3.0).abs() < 1e-7);
        assert!(sol.kkt.max() < 1e-7, "{:?}", sol.kkt);
    }

    #[test]
    fn infeasible_and_unbounded_are_typed() {
        // x ≥ 1 and x ≤ 0
        let mut pb = ProblemBuilder::new(1);
        pb.add_linear(0, 1.0).unwrap();
        pb.greater_equal([(0, 1.0)], 1.0).unwrap();
        pb.less_equal([(0, 1.0)], 0.0).unwrap();
        let e = solve(pb.assemble(), &SolverSettings::default()).unwrap_err();
        assert!(
            matches!(e, OptimError::Infeasible { almost: false, .. }),
            "{e}"
        );
        // min −x, x ≥ 0
        pb.reset(1);
        pb.add_linear(0, -1.0).unwrap();
        pb.greater_equal([(0, 1.0)], 0.0).unwrap();
        let e = solve(pb.assemble(), &SolverSettings::default()).unwrap_err();
        assert!(
            matches!(e, OptimError::Unbounded { almost: false, .. }),
            "{e}"
        );
    }

    #[test]
    fn max_iterations_is_typed() {
        let mut pb = ProblemBuilder::new(2);
        pb.add_quadratic(0, 0, 1.0).unwrap();
        pb.add_linear(1, 1.0).unwrap();
        pb.equality([(0, 1.0), (1, 1.0)], 3.0).unwrap();
        pb.bounds(1, 0.0, 5.0).unwrap();
        let settings = SolverSettings {
            max_iter: 1,
            ..SolverSettings::default()
        };
        let e = solve(pb.assemble(), &settings).unwrap_err();
        assert!(
            matches!(
                e,
                OptimError::NotConverged {
                    reason: Stall::MaxIterations,
                    ..
                }
            ),
            "{e}"
        );
    }

    #[test]
    fn builder_rejects_bad_input() {
        let mut pb = ProblemBuilder::new(2);
        assert!(matches!(
            pb.equality([(2, 1.0)], 0.0),
            Err(OptimError::Index { index: 2, .. })
        ));
        assert!(matches!(
            pb.equality([(0, f64::NAN)], 0.0),
            Err(OptimError::NonFinite { .. })
        ));
        assert!(matches!(
            pb.bounds(0, 2.0, 1.0),
            Err(OptimError::CrossedBounds { .. })
        ));
        assert_eq!(pb.num_rows(), 0);
        assert!(pb.assemble().a.nzval.is_empty());
    }

    #[test]
    fn second_order_and_power_cones() {
        // min t s.t. t ≥ ‖(x − 3, y − 4)‖, x = y = 0 → t = 5
        let mut pb = ProblemBuilder::new(3);
        pb.add_linear(2, 1.0).unwrap();
        pb.second_order_cone(&[(&[(2, 1.0)], 0.0), (&[(0, 1.0)], -3.0), (&[(1, 1.0)], -4.0)])
            .unwrap();
        pb.equality([(0, 1.0)], 0.0).unwrap();
        pb.equality([(1, 1.0)], 0.0).unwrap();
        let sol = solve(pb.assemble(), &SolverSettings::default()).unwrap();
        assert!((sol.objective - 5.0).abs() < 1e-7, "{}", sol.objective);
        assert!(sol.kkt.max() < 1e-7, "{:?}", sol.kkt);
        // min t s.t. t^(1/3) ≥ |x|, x = 2 → t = 8
        pb.reset(2);
        pb.add_linear(0, 1.0).unwrap();
        pb.power_cone(
            1.0 / 3.0,
            [(&[(0, 1.0)], 0.0), (&[], 1.0), (&[(1, 1.0)], 0.0)],
        )
        .unwrap();
        pb.equality([(1, 1.0)], 2.0).unwrap();
        let sol = solve(pb.assemble(), &SolverSettings::default()).unwrap();
        assert!((sol.objective - 8.0).abs() < 1e-6, "{}", sol.objective);
    }
}
