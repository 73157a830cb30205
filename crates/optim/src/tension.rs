//! The relaxed wire-tension LP of study B (Nakamura, Yamane et al., step 2 in
//! `MISSION.md`), exactly as written there, and its sum-of-squares QP variant.
//!
//! The paper's LP, in its own sign convention (tensions are pulls, `f ≤ 0`; J = ∂l/∂q):
//!
//! ```text
//! minimise    a_sᵀ δ_s + a_fᵀ δ_f + a_mᵀ δ_m
//! subject to  −δ_s ≤ τ'_G − Jᵀ f ≤ δ_s     (relaxed torque equation, N rows)
//!             −δ_f ≤ f − f* ≤ δ_f          (bias toward desired tensions f*, M rows)
//!             f_max ≤ f ≤ 0                (per-wire bounds, f_max ≤ 0)
//!             −δ_m ≤ E_G f ≤ δ_m           (row k of group m: f̄_m − f_k, f̄_m the group mean)
//!             δ_s, δ_f, δ_m ≥ 0
//! ```
//!
//! **Our sign convention.** Tensions are non-negative, `0 ≤ f ≤ f_max` with `f_max ≥ 0`, and
//! the input matrix is the moment-arm matrix `R = −Jᵀ` (`ndof × nwire`, generalized force
//! `R f`). Substituting `f_ours = −f_paper`, `f*_ours = −f*_paper`, `f_max,ours = −f_max,paper`
//! maps every row above onto itself (each is symmetric under negation, `Jᵀ f` is unchanged,
//! `E_G` is linear), so the optimal δ's and objective are identical.
//!
//! **Implied rows.** `−δ ≤ x ≤ δ` implies `δ ≥ |x| ≥ 0`, so the explicit `δ ≥ 0` rows are
//! redundant and are not passed to clarabel; the HiGHS fixtures
//! (`scripts/reference/optim_tension_highs.py`) keep them (as column bounds) and the
//! objectives agree.
//!
//! **QP variant** ([`TensionObjective::SumOfSquares`]): the same terms squared,
//! `Σ a_s (τ' − R f)² + Σ a_f (f − f*)² + Σ a_m (E_G f)²`, subject to `0 ≤ f ≤ f_max`.

use serde::{Deserialize, Serialize};

use crate::batch::solve_batch;
use crate::conic::{Kkt, ProblemBuilder, RowKind, SolverSettings, Status, solve};
use crate::error::{FrameTag, OptimError, Result, check_finite, check_len, check_nonneg};
use crate::matrix::SparseMatrix;

/// Which objective to minimise.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum TensionObjective {
    /// The paper's LP (weighted L1 norms of the slacks). Default.
    #[default]
    Linear,
    /// Weighted sums of squares of the same residuals (a QP).
    SumOfSquares,
}

/// What is fixed across frames: sizes, muscle groups and the weight vectors.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TensionModel {
    /// Number of DOFs N (rows of the torque equation).
    pub ndof: usize,
    /// Number of wires M.
    pub nwire: usize,
    /// Muscle groups, each a non-empty list of distinct wire indices (a wire may belong to
    /// several groups). Group m contributes `|G_m|` rows to `E_G`.
    pub groups: Vec<Vec<usize>>,
    /// `a_s`: weight of each DOF's torque slack, ≥ 0, length N. Units: 1/(N·m) (LP) or
    /// 1/(N·m)² (QP).
    pub a_s: Vec<f64>,
    /// `a_f`: weight of each wire's bias slack, ≥ 0, length M. Units 1/N or 1/N².
    pub a_f: Vec<f64>,
    /// `a_m`: weight of each `E_G` row, ≥ 0, length [`group_rows`](Self::group_rows),
    /// ordered group by group, members in the order given.
    pub a_m: Vec<f64>,
}

impl TensionModel {
    /// A model with uniform weights `a_s`, `a_f`, `a_m` (one value each).
    pub fn uniform(
        ndof: usize,
        nwire: usize,
        groups: Vec<Vec<usize>>,
        a_s: f64,
        a_f: f64,
        a_m: f64,
    ) -> Self {
        let k = groups.iter().map(Vec::len).sum();
        Self {
            ndof,
            nwire,
            groups,
            a_s: vec![a_s; ndof],
            a_f: vec![a_f; nwire],
            a_m: vec![a_m; k],
        }
    }

    /// Number of rows of `E_G` (sum of group sizes).
    pub fn group_rows(&self) -> usize {
        self.groups.iter().map(Vec::len).sum()
    }

    /// Checks lengths, weights and groups.
    ///
    /// # Errors
    /// [`OptimError::Dimension`], [`OptimError::NonFinite`], [`OptimError::OutOfRange`]
    /// (negative weight), [`OptimError::BadGroup`] (empty group or repeated member),
    /// [`OptimError::Index`] (member ≥ M; `row` is the group).
    pub fn validate(&self) -> Result<()> {
        check_len("a_s", self.a_s.len(), self.ndof)?;
        check_len("a_f", self.a_f.len(), self.nwire)?;
        for (g, members) in self.groups.iter().enumerate() {
            if members.is_empty() {
                return Err(OptimError::BadGroup {
                    frame: FrameTag(None),
                    group: g,
                    reason: "group is empty".into(),
                });
            }
            for (k, &w) in members.iter().enumerate() {
                if w >= self.nwire {
                    return Err(OptimError::Index {
                        frame: FrameTag(None),
                        what: format!("group {g} member"),
                        row: k,
                        index: w,
                        len: self.nwire,
                    });
                }
                if members[..k].contains(&w) {
                    return Err(OptimError::BadGroup {
                        frame: FrameTag(None),
                        group: g,
                        reason: format!("wire {w} listed twice"),
                    });
                }
            }
        }
        check_len("a_m", self.a_m.len(), self.group_rows())?;
        check_nonneg("a_s", &self.a_s, false)?;
        check_nonneg("a_f", &self.a_f, false)?;
        check_nonneg("a_m", &self.a_m, false)?;
        Ok(())
    }
}

/// Per-frame data.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TensionFrame {
    /// Moment-arm matrix `R = −Jᵀ` (`ndof × nwire`; m or dimensionless): generalized force
    /// of the tensions is `R f`.
    pub moment_arms: SparseMatrix,
    /// `τ'_G = τ_G − J_Cᵀ f_C`: generalized forces left for the wires (N·m or N), length N.
    pub tau: Vec<f64>,
    /// Upper tension bound `f_max(l, v) ≥ 0` (N), length M.
    pub f_max: Vec<f64>,
    /// Desired tensions f* (N), length M (zeros: minimal tensions).
    pub f_star: Vec<f64>,
}

impl TensionFrame {
    /// Checks this frame against `model`.
    ///
    /// # Errors
    /// [`OptimError::Dimension`], [`OptimError::NonFinite`], [`OptimError::OutOfRange`]
    /// (negative `f_max`), [`OptimError::Index`].
    pub fn validate(&self, model: &TensionModel) -> Result<()> {
        self.moment_arms
            .validate("moment_arms", model.ndof, model.nwire)?;
        check_len("tau", self.tau.len(), model.ndof)?;
        check_len("f_max", self.f_max.len(), model.nwire)?;
        check_len("f_star", self.f_star.len(), model.nwire)?;
        check_finite("tau", &self.tau)?;
        check_nonneg("f_max", &self.f_max, false)?;
        check_finite("f_star", &self.f_star)
    }
}

/// Solution of one frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TensionResult {
    /// Tensions f (N, ≥ 0), length M.
    pub tensions: Vec<f64>,
    /// `δ_s = |τ' − R f|` (N·m or N), length N.
    pub torque_slack: Vec<f64>,
    /// `δ_f = |f − f*|` (N), length M.
    pub bias_slack: Vec<f64>,
    /// `δ_m = |E_G f|` (N), length [`TensionModel::group_rows`].
    pub group_slack: Vec<f64>,
    /// Optimal objective (LP: `a_sᵀδ_s + a_fᵀδ_f + a_mᵀδ_m`; QP: the weighted sum of squares).
    pub objective: f64,
    /// Solved or AlmostSolved.
    pub status: Status,
    /// Interior-point iterations.
    pub iterations: u32,
    /// Relative KKT residuals of the conic problem.
    pub kkt: Kkt,
}

/// `(coefficient of f_j in row k of group g)`: `1/|G| − [j = k]`.
fn group_row_entries(members: &[usize], k: usize) -> impl Iterator<Item = (usize, f64)> + '_ {
    let inv = 1.0 / members.len() as f64;
    members
        .iter()
        .enumerate()
        .map(move |(i, &w)| (w, if i == k { inv - 1.0 } else { inv }))
}

/// Rows `f̄_g − Σ_{j∈G_g} f_j / |G_g| = 0`, f̄_g at column `mean + g`.
fn add_group_means(pb: &mut ProblemBuilder, model: &TensionModel, mean: usize) -> Result<()> {
    let first = pb.add_rows(RowKind::Equal, std::iter::repeat_n(0.0, model.groups.len()))?;
    for (g, members) in model.groups.iter().enumerate() {
        let inv = 1.0 / members.len() as f64;
        pb.add_entry(first + g, mean + g, 1.0)?;
        for &w in members {
            pb.add_entry(first + g, w, -inv)?;
        }
    }
    Ok(())
}

/// Builds one frame's LP or QP into `pb`.
///
/// LP variables: `[f (M), δ_s (N), δ_f (B), δ_m (K), f̄ (G), e_s (N)]`, B the wires with f* > 0; QP variables:
/// `[f (M), e_s (N), e_m (K), f̄ (G)]`, with `e_s = τ' − R f` and `e_m = E_G f`. Two exact
/// auxiliary variables keep the KKT matrix sparse without changing the LP (both are
/// determined by f through equalities): the group means f̄ (`f̄_m = Σ_{j∈G_m} f_j / |G_m|`)
/// make each `E_G` row `f̄_m − f_k` two entries instead of `|G_m|` (~`Σ|G|` instead of
/// `Σ|G|²` nonzeros), and the torque residual `e_s` lets R enter once instead of in both
/// rows of `−δ_s ≤ τ' − R f ≤ δ_s` (measured ≈ 15 % faster on 1190 × 155).
///
/// # Errors
/// As [`TensionModel::validate`] and [`TensionFrame::validate`].
pub fn build_tension(
    pb: &mut ProblemBuilder,
    model: &TensionModel,
    frame: &TensionFrame,
    objective: TensionObjective,
) -> Result<()> {
    model.validate()?;
    frame.validate(model)?;
    let (n, m, k) = (model.ndof, model.nwire, model.group_rows());
    let r = &frame.moment_arms;
    match objective {
        TensionObjective::Linear => {
            // δ_f only for wires with f* > 0: with f ≥ 0 ≥ f*, |f − f*| = f − f* exactly, so
            // the bias term is a_f f (plus the constant −a_f f*, added back to the objective by
            // `tension_with`) and needs neither a slack nor its two rows. With the usual f* = 0
            // this removes M variables and 2M rows.
            let biased: Vec<usize> = (0..m).filter(|&j| frame.f_star[j] > 0.0).collect();
            let nb = biased.len();
            let (ds, df, dm) = (m, m + n, m + n + nb);
            let mean = m + n + nb + k;
            let resid = mean + model.groups.len();
            pb.reset(resid + n);
            for i in 0..n {
                pb.add_linear(ds + i, model.a_s[i])?;
            }
            let mut slot = vec![usize::MAX; m];
            for (b, &j) in biased.iter().enumerate() {
                slot[j] = b;
                pb.add_linear(df + b, model.a_f[j])?;
            }
            for j in 0..m {
                if slot[j] == usize::MAX {
                    pb.add_linear(j, model.a_f[j])?;
                }
            }
            for i in 0..k {
                pb.add_linear(dm + i, model.a_m[i])?;
            }
            // torque residual e = τ' − R f (N equalities: R f + e = τ'), then −δ_s ≤ e ≤ δ_s;
            // R enters the KKT matrix once instead of twice
            let eq = pb.add_rows(RowKind::Equal, frame.tau.iter().copied())?;
            for j in 0..m {
                for (i, v) in r.column(j) {
                    pb.add_entry(eq + i, j, v)?;
                }
            }
            let up = pb.add_rows(RowKind::LessEqual, std::iter::repeat_n(0.0, n))?;
            let lo = pb.add_rows(RowKind::LessEqual, std::iter::repeat_n(0.0, n))?;
            for i in 0..n {
                pb.add_entry(eq + i, resid + i, 1.0)?;
                pb.add_entry(up + i, resid + i, 1.0)?;
                pb.add_entry(up + i, ds + i, -1.0)?;
                pb.add_entry(lo + i, resid + i, -1.0)?;
                pb.add_entry(lo + i, ds + i, -1.0)?;
            }
            // f − f* ≤ δ_f and −(f − f*) ≤ δ_f, for the biased wires
            let bu = pb.add_rows(RowKind::LessEqual, biased.iter().map(|&j| frame.f_star[j]))?;
            let bl = pb.add_rows(RowKind::LessEqual, biased.iter().map(|&j| -frame.f_star[j]))?;
            for (b, &j) in biased.iter().enumerate() {
                pb.add_entry(bu + b, j, 1.0)?;
                pb.add_entry(bu + b, df + b, -1.0)?;
                pb.add_entry(bl + b, j, -1.0)?;
                pb.add_entry(bl + b, df + b, -1.0)?;
            }
            // 0 ≤ f ≤ f_max
            let fu = pb.add_rows(RowKind::LessEqual, frame.f_max.iter().copied())?;
            let fl = pb.add_rows(RowKind::LessEqual, std::iter::repeat_n(0.0, m))?;
            for j in 0..m {
                pb.add_entry(fu + j, j, 1.0)?;
                pb.add_entry(fl + j, j, -1.0)?;
            }
            // group means: f̄_g − Σ f_j/|G| = 0
            add_group_means(pb, model, mean)?;
            // ±(f̄_g − f_k) − δ_m ≤ 0
            let gu = pb.add_rows(RowKind::LessEqual, std::iter::repeat_n(0.0, k))?;
            let gl = pb.add_rows(RowKind::LessEqual, std::iter::repeat_n(0.0, k))?;
            let mut row = 0;
            for (g, members) in model.groups.iter().enumerate() {
                for &w in members {
                    pb.add_entry(gu + row, mean + g, 1.0)?;
                    pb.add_entry(gu + row, w, -1.0)?;
                    pb.add_entry(gl + row, mean + g, -1.0)?;
                    pb.add_entry(gl + row, w, 1.0)?;
                    pb.add_entry(gu + row, dm + row, -1.0)?;
                    pb.add_entry(gl + row, dm + row, -1.0)?;
                    row += 1;
                }
            }
        }
        TensionObjective::SumOfSquares => {
            let (es, em) = (m, m + n);
            let mean = m + n + k;
            pb.reset(m + n + k + model.groups.len());
            // a_f (f − f*)² = a_f f² − 2 a_f f* f + a_f f*²
            for j in 0..m {
                pb.add_quadratic(j, j, model.a_f[j])?;
                pb.add_linear(j, -2.0 * model.a_f[j] * frame.f_star[j])?;
                pb.add_constant(model.a_f[j] * frame.f_star[j] * frame.f_star[j]);
            }
            for i in 0..n {
                pb.add_quadratic(es + i, es + i, model.a_s[i])?;
            }
            for i in 0..k {
                pb.add_quadratic(em + i, em + i, model.a_m[i])?;
            }
            // R f + e_s = τ'
            let eq = pb.add_rows(RowKind::Equal, frame.tau.iter().copied())?;
            for j in 0..m {
                for (i, v) in r.column(j) {
                    pb.add_entry(eq + i, j, v)?;
                }
            }
            for i in 0..n {
                pb.add_entry(eq + i, es + i, 1.0)?;
            }
            add_group_means(pb, model, mean)?;
            // f̄_g − f_k − e_m = 0
            let g0 = pb.add_rows(RowKind::Equal, std::iter::repeat_n(0.0, k))?;
            let mut row = 0;
            for (g, members) in model.groups.iter().enumerate() {
                for &w in members {
                    pb.add_entry(g0 + row, mean + g, 1.0)?;
                    pb.add_entry(g0 + row, w, -1.0)?;
                    pb.add_entry(g0 + row, em + row, -1.0)?;
                    row += 1;
                }
            }
            let fu = pb.add_rows(RowKind::LessEqual, frame.f_max.iter().copied())?;
            let fl = pb.add_rows(RowKind::LessEqual, std::iter::repeat_n(0.0, m))?;
            for j in 0..m {
                pb.add_entry(fu + j, j, 1.0)?;
                pb.add_entry(fl + j, j, -1.0)?;
            }
        }
    }
    Ok(())
}

/// Solves one frame, reusing `pb`'s buffers.
///
/// # Errors
/// Input errors as [`build_tension`]; solver outcomes as [`solve`] (the relaxed problem is
/// always feasible and bounded for valid input, so those indicate numerical trouble).
pub fn tension_with(
    pb: &mut ProblemBuilder,
    model: &TensionModel,
    frame: &TensionFrame,
    objective: TensionObjective,
    settings: &SolverSettings,
) -> Result<TensionResult> {
    build_tension(pb, model, frame, objective)?;
    let sol = solve(pb.assemble(), settings)?;
    let (n, m) = (model.ndof, model.nwire);
    let tensions = sol.x[..m].to_vec();
    // slacks recomputed from f: |τ' − R f|, |f − f*|, |E_G f|
    let mut rf = vec![0.0; n];
    frame.moment_arms.mul_vec(&tensions, &mut rf);
    let torque_slack = frame
        .tau
        .iter()
        .zip(&rf)
        .map(|(t, x)| (t - x).abs())
        .collect();
    let bias_slack = tensions
        .iter()
        .zip(&frame.f_star)
        .map(|(f, s)| (f - s).abs())
        .collect();
    let mut group_slack = Vec::with_capacity(model.group_rows());
    for members in &model.groups {
        for kk in 0..members.len() {
            group_slack.push(
                group_row_entries(members, kk)
                    .map(|(w, c)| c * tensions[w])
                    .sum::<f64>()
                    .abs(),
            );
        }
    }
    Ok(TensionResult {
        tensions,
        torque_slack,
        bias_slack,
        group_slack,
        objective: sol.objective
            + match objective {
                // the constant of the eliminated bias slacks (see `build_tension`)
                TensionObjective::Linear => model
                    .a_f
                    .iter()
                    .zip(&frame.f_star)
                    .filter(|(_, s)| **s <= 0.0)
                    .map(|(a, s)| -a * s)
                    .sum(),
                TensionObjective::SumOfSquares => 0.0,
            },
        status: sol.status,
        iterations: sol.iterations,
        kkt: sol.kkt,
    })
}

/// Solves one frame of the relaxed tension LP (or its QP variant).
///
/// # Example
/// One DOF, two wires with moment arms 0.05 m and 0.02 m, f_max = 1000 N, τ' = 10 N·m,
/// f* = 0, weights a_s = 1000, a_f = 1, no groups. Torque is cheaper to make with the
/// longer arm: f = (200, 0) N, δ_s = 0, objective Σ δ_f = 200.
/// ```
/// use optim::{tension, SolverSettings, SparseMatrix, TensionFrame, TensionModel, TensionObjective};
/// let model = TensionModel::uniform(1, 2, vec![], 1000.0, 1.0, 1.0);
/// let frame = TensionFrame {
///     moment_arms: SparseMatrix::from_dense_row_major(1, 2, &[0.05, 0.02])?,
///     tau: vec![10.0],
///     f_max: vec![1000.0, 1000.0],
///     f_star: vec![0.0, 0.0],
/// };
/// let r = tension(&model, &frame, TensionObjective::Linear, &SolverSettings::default())?;
/// assert!((r.objective - 200.0).abs() < 1e-5);
/// assert!((r.tensions[0] - 200.0).abs() < 1e-5 && r.tensions[1].abs() < 1e-5);
/// # Ok::<(), optim::OptimError>(())
/// ```
///
/// # Errors
/// As [`tension_with`].
pub fn tension(
    model: &TensionModel,
    frame: &TensionFrame,
    objective: TensionObjective,
    settings: &SolverSettings,
) -> Result<TensionResult> {
    let mut pb = ProblemBuilder::new(0);
    tension_with(&mut pb, model, frame, objective, settings)
}

/// Solves every frame in parallel (see [`solve_batch`]): frame order, bit-identical at any
/// thread count, errors tagged with their frame.
pub fn tension_batch(
    model: &TensionModel,
    frames: &[TensionFrame],
    objective: TensionObjective,
    settings: &SolverSettings,
) -> Vec<Result<TensionResult>> {
    solve_batch(frames, |pb, f| {
        tension_with(pb, model, f, objective, settings)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn two_wire() -> (TensionModel, TensionFrame) {
        let model = TensionModel::uniform(1, 2, vec![vec![0, 1]], 1000.0, 1.0, 0.0);
        let frame = TensionFrame {
            moment_arms: SparseMatrix::from_dense_row_major(1, 2, &[0.05, 0.02]).unwrap(),
            tau: vec![10.0],
            f_max: vec![1000.0, 1000.0],
            f_star: vec![0.0, 0.0],
        };
        (model, frame)
    }

    #[test]
    fn group_weight_equalises() {
        // a_m large: f0 = f1 = f, 0.07 f = 10 → f = 142.857; objective Σδ_f = 285.714 (the
        // torque slack would cost 1000·0.07 per newton of common tension, more than 2)
        let (mut model, frame) = two_wire();
        model.a_m = vec![100.0; 2];
        let r = tension(
            &model,
            &frame,
            TensionObjective::Linear,
            &SolverSettings::default(),
        )
        .unwrap();
        let f = 10.0 / 0.07;
        assert!(
            (r.tensions[0] - f).abs() < 1e-5 && (r.tensions[1] - f).abs() < 1e-5,
            "{:?}",
            r.tensions
        );
        assert!((r.objective - 2.0 * f).abs() < 1e-5);
    }

    #[test]
    fn qp_closed_form() {
        // a_s = 1000, a_f = 1, no group weight: min 1000 (10 − r·f)² + |f|² →
        // f = 1000 r·10 / (1 + 1000 |r|²) ... (I + 1000 r rᵀ) f = 1000·10 r
        let (model, frame) = two_wire();
        let r = tension(
            &model,
            &frame,
            TensionObjective::SumOfSquares,
            &SolverSettings::default(),
        )
        .unwrap();
        let rr = 0.05_f64 * 0.05 + 0.02 * 0.02;
        let s = 1000.0 * 10.0 / (1.0 + 1000.0 * rr);
        let expect = [0.05 * s, 0.02 * s];
        for i in 0..2 {
            assert!(
                (r.tensions[i] - expect[i]).abs() < 1e-6 * expect[i],
                "{:?} vs {expect:?}",
                r.tensions
            );
        }
        let res = 10.0 - 0.05 * expect[0] - 0.02 * expect[1];
        let obj = 1000.0 * res * res + expect[0] * expect[0] + expect[1] * expect[1];
        assert!(
            (r.objective - obj).abs() < 1e-7 * obj,
            "{} vs {obj}",
            r.objective
        );
    }

    #[test]
    fn bad_input() {
        let (mut model, frame) = two_wire();
        model.groups.push(vec![]);
        model.a_m.clear();
        let e = tension(
            &model,
            &frame,
            TensionObjective::Linear,
            &SolverSettings::default(),
        )
        .unwrap_err();
        assert!(matches!(e, OptimError::BadGroup { group: 1, .. }), "{e}");
        let (model, mut frame) = two_wire();
        frame.f_max[1] = -1.0;
        let e = tension(
            &model,
            &frame,
            TensionObjective::Linear,
            &SolverSettings::default(),
        )
        .unwrap_err();
        assert!(
            matches!(&e, OptimError::OutOfRange { row: 1, what, .. } if what == "f_max"),
            "{e}"
        );
        let (mut model, frame) = two_wire();
        model.groups[0] = vec![0, 0];
        let e = tension(
            &model,
            &frame,
            TensionObjective::Linear,
            &SolverSettings::default(),
        )
        .unwrap_err();
        assert!(matches!(e, OptimError::BadGroup { group: 0, .. }), "{e}");
        let (model, mut frame) = two_wire();
        frame.tau[0] = f64::INFINITY;
        let frames = vec![two_wire().1, frame];
        let out = tension_batch(
            &model,
            &frames,
            TensionObjective::Linear,
            &SolverSettings::default(),
        );
        let e = out[1].as_ref().unwrap_err();
        assert!(
            matches!(e, OptimError::NonFinite { row: 0, .. }) && e.frame() == Some(1),
            "{e}"
        );
    }
}
