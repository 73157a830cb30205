//! Static optimisation, OpenSim's definition (`StaticOptimizationTarget`, see
//! `reference/optim_muscle.md` §3.1):
//!
//! ```text
//! minimise    Σ_i w_i |a_i|^p  +  Σ_k w_k |u_k|^p
//! subject to  Σ_m r_jm (F_act,m a_m + F_pas,m)  +  Σ_{k: dof_k = j} F_opt,k u_k  =  τ_j   (each DOF j)
//!             a_min ≤ a ≤ a_max,   u_min ≤ u ≤ u_max
//! ```
//!
//! with a the muscle activations, u the reserve/residual actuator controls (penalised like the
//! muscles, as in OpenSim), r the moment arms (m), `F_act` the rigid-tendon active force at
//! a = 1 (N, e.g. `F₀ f_L f_V cos α`) and `F_pas` the passive force (N) of each muscle in this
//! frame, so that a ↦ F = F_act a + F_pas is affine. OpenSim writes the constraint at the
//! acceleration level; with the mass matrix it is the same linear equality as this
//! torque-level form. OpenSim's SO overrides each muscle's tendon force with `a·F_act`, so
//! to reproduce it set `F_pas = 0` (the arm26 test does; De Groote's MuscleRedundancySolver
//! keeps the passive term). `p = 2` is solved as a QP; `p > 1, p ≠ 2` through the epigraph
//! `t_i ≥ |x_i|^p ⇔ (t_i, 1, x_i) ∈ K_pow(1/p)` with objective `Σ w_i t_i`.
//!
//! **Solvers.** For p = 2 the default ([`QpMethod::ActiveSet`]) is the dense dual active-set
//! method of [`active_set`](crate::active_set) on `min Σ w x² s.t. B x = τ − r F_pas`,
//! `B = [r diag(F_act), reserve columns · F_opt]`: exact to rounding and ~10× faster than the
//! interior point at gait size. It hands the frame to clarabel when it cannot solve it (a
//! zero weight, a DOF that no actuator reaches or redundant rows, infeasible constraints), so
//! error variants are clarabel's; [`StaticOptResult::method`] says which solver answered.
//! [`QpMethod::Clarabel`] forces the interior point, and p ≠ 2 always uses it.

use serde::{Deserialize, Serialize};

use crate::active_set::{ActiveSetOutcome, ActiveSetWorkspace, DiagonalQp};
use crate::batch::solve_batch;
use crate::conic::{Kkt, ProblemBuilder, QpMethod, RowKind, SolverSettings, Status, solve};
use crate::error::{
    FrameTag, OptimError, Result, check_finite, check_len, check_nonneg, out_of_range,
};
use crate::matrix::SparseMatrix;

/// A reserve or residual actuator acting on one DOF: generalized force `optimal_force · u`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Reserve {
    /// DOF (row of the moment-arm matrix) it acts on.
    pub dof: usize,
    /// Force per unit control (N·m or N), > 0. OpenSim's `optimal_force`.
    pub optimal_force: f64,
    /// Lower bound of the control (may be −∞; `"-inf"` in JSON).
    #[serde(with = "crate::serde_inf")]
    pub min_control: f64,
    /// Upper bound of the control (may be +∞; `"inf"` in JSON).
    #[serde(with = "crate::serde_inf")]
    pub max_control: f64,
    /// Weight of `|u|^p` in the objective, ≥ 0. OpenSim: 1.
    pub weight: f64,
}

impl Reserve {
    /// An unbounded reserve of weight 1 on `dof` with force scale `optimal_force`.
    pub fn new(dof: usize, optimal_force: f64) -> Self {
        Self {
            dof,
            optimal_force,
            min_control: f64::NEG_INFINITY,
            max_control: f64::INFINITY,
            weight: 1.0,
        }
    }
}

/// What is fixed across frames: sizes, exponent, weights, bounds and reserves.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StaticOptModel {
    /// Number of DOFs (constraint rows) `ndof`.
    pub ndof: usize,
    /// Number of muscles `nmuscle`.
    pub nmuscle: usize,
    /// Activation exponent p > 1. Default: 2 (OpenSim's `activation_exponent`). For p ≠ 2
    /// the objective `Σ aᵖ` is often ~1e-3, so lower the gap tolerances of [`SolverSettings`]
    /// (e.g. 1e-12) when activations are needed to better than ~1e-4 relative: along the
    /// flat directions of the objective the power-cone argmin is only accurate to about the
    /// square root of the gap.
    pub activation_exponent: f64,
    /// Weight of each muscle's `|a|^p`, ≥ 0, length `nmuscle`. Default: 1. A zero weight
    /// makes the problem not strictly convex: such frames are solved by clarabel.
    pub weights: Vec<f64>,
    /// Lower activation bound, in [0, ∞), length `nmuscle`. Default: 0.
    pub min_activation: Vec<f64>,
    /// Upper activation bound (may be +∞; `"inf"` in JSON), length `nmuscle`. Default: 1.
    #[serde(with = "crate::serde_inf::vec")]
    pub max_activation: Vec<f64>,
    /// Reserve/residual actuators.
    pub reserves: Vec<Reserve>,
}

impl StaticOptModel {
    /// OpenSim defaults: p = 2, unit weights, 0 ≤ a ≤ 1, no reserves.
    pub fn new(ndof: usize, nmuscle: usize) -> Self {
        Self {
            ndof,
            nmuscle,
            activation_exponent: 2.0,
            weights: vec![1.0; nmuscle],
            min_activation: vec![0.0; nmuscle],
            max_activation: vec![1.0; nmuscle],
            reserves: Vec::new(),
        }
    }

    /// Number of unknowns `nmuscle + reserves.len()`.
    pub fn nactuator(&self) -> usize {
        self.nmuscle + self.reserves.len()
    }

    /// Checks lengths, finiteness and signs.
    ///
    /// # Errors
    /// [`OptimError::Dimension`], [`OptimError::NonFinite`], [`OptimError::OutOfRange`] (for
    /// p ≤ 1, a negative weight or lower activation bound, a non-positive reserve force),
    /// [`OptimError::CrossedBounds`], [`OptimError::Index`] (reserve DOF).
    pub fn validate(&self) -> Result<()> {
        let p = self.activation_exponent;
        if !(p.is_finite() && p > 1.0) {
            return Err(out_of_range("activation_exponent", 0, p, "finite and > 1"));
        }
        check_len("weights", self.weights.len(), self.nmuscle)?;
        check_len("min_activation", self.min_activation.len(), self.nmuscle)?;
        check_len("max_activation", self.max_activation.len(), self.nmuscle)?;
        check_nonneg("weights", &self.weights, false)?;
        check_nonneg("min_activation", &self.min_activation, false)?;
        for (i, (&lo, &hi)) in self
            .min_activation
            .iter()
            .zip(&self.max_activation)
            .enumerate()
        {
            if hi.is_nan() || hi < lo {
                return Err(OptimError::CrossedBounds {
                    frame: FrameTag(None),
                    what: "activation".into(),
                    row: i,
                    lower: lo,
                    upper: hi,
                });
            }
        }
        for (k, r) in self.reserves.iter().enumerate() {
            if r.dof >= self.ndof {
                return Err(OptimError::Index {
                    frame: FrameTag(None),
                    what: "reserve dof".into(),
                    row: k,
                    index: r.dof,
                    len: self.ndof,
                });
            }
            if !(r.optimal_force.is_finite() && r.optimal_force > 0.0) {
                return Err(out_of_range(
                    "reserve optimal_force",
                    k,
                    r.optimal_force,
                    "finite and > 0",
                ));
            }
            if !(r.weight.is_finite() && r.weight >= 0.0) {
                return Err(out_of_range(
                    "reserve weight",
                    k,
                    r.weight,
                    "finite and >= 0",
                ));
            }
            if r.min_control.is_nan()
                || r.max_control.is_nan()
                || r.min_control > r.max_control
                || r.min_control == f64::INFINITY
                || r.max_control == f64::NEG_INFINITY
            {
                return Err(OptimError::CrossedBounds {
                    frame: FrameTag(None),
                    what: "reserve control".into(),
                    row: k,
                    lower: r.min_control,
                    upper: r.max_control,
                });
            }
        }
        Ok(())
    }
}

/// Per-frame data.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StaticOptFrame {
    /// Moment arms r (m, or dimensionless for translational DOFs), `ndof × nmuscle`: the
    /// generalized force of muscle m on DOF j is `r_jm F_m`.
    pub moment_arms: SparseMatrix,
    /// Active force per unit activation `F_act` (N), ≥ 0, length `nmuscle`.
    pub active_force: Vec<f64>,
    /// Passive force `F_pas` (N), length `nmuscle`.
    pub passive_force: Vec<f64>,
    /// Required generalized forces τ (N·m or N), e.g. from inverse dynamics, length `ndof`.
    pub generalized_forces: Vec<f64>,
    /// Generalized force per unit reserve force, `ndof × reserves.len()`, for reserves that
    /// act on several DOFs at once (OpenSim's `PointActuator` and `TorqueActuator`: column k
    /// is `Jᵀ d` of actuator k at this frame's pose). `None`: reserve k acts on its `dof`
    /// only, with unit arm.
    #[serde(default)]
    pub reserve_arms: Option<SparseMatrix>,
}

impl StaticOptFrame {
    /// Checks this frame against `model`.
    ///
    /// # Errors
    /// [`OptimError::Dimension`], [`OptimError::NonFinite`], [`OptimError::OutOfRange`]
    /// (negative active force), [`OptimError::Index`].
    pub fn validate(&self, model: &StaticOptModel) -> Result<()> {
        self.moment_arms
            .validate("moment_arms", model.ndof, model.nmuscle)?;
        check_len("active_force", self.active_force.len(), model.nmuscle)?;
        check_len("passive_force", self.passive_force.len(), model.nmuscle)?;
        check_len(
            "generalized_forces",
            self.generalized_forces.len(),
            model.ndof,
        )?;
        check_nonneg("active_force", &self.active_force, false)?;
        check_finite("passive_force", &self.passive_force)?;
        if let Some(arms) = &self.reserve_arms {
            arms.validate("reserve_arms", model.ndof, model.reserves.len())?;
        }
        check_finite("generalized_forces", &self.generalized_forces)
    }

    /// The generalized forces `reserve_forces` (one per reserve, N or N·m) produce, added to
    /// `tau` (length `ndof`).
    fn add_reserve_torques(&self, model: &StaticOptModel, reserve_forces: &[f64], tau: &mut [f64]) {
        for (k, (r, f)) in model.reserves.iter().zip(reserve_forces).enumerate() {
            match &self.reserve_arms {
                Some(arms) => {
                    for (j, a) in arms.column(k) {
                        tau[j] += a * f;
                    }
                }
                None => tau[r.dof] += f,
            }
        }
    }
}

/// Solution of one frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StaticOptResult {
    /// Muscle activations a, length `nmuscle`.
    pub activations: Vec<f64>,
    /// Reserve controls u, length `reserves.len()`.
    pub reserve_controls: Vec<f64>,
    /// Muscle forces `F_act a + F_pas` (N), length `nmuscle`.
    pub muscle_forces: Vec<f64>,
    /// Reserve generalized forces `F_opt u` (N·m or N), length `reserves.len()`.
    pub reserve_forces: Vec<f64>,
    /// `Σ w |x|^p` over muscles and reserves.
    pub objective: f64,
    /// Multipliers λ of the DOF equalities (clarabel's sign: `∇objective + Bᵀλ = 0` on the
    /// free variables), length `ndof`.
    pub multipliers: Vec<f64>,
    /// `max_j |Σ r F + reserves − τ|` (N·m or N).
    pub max_torque_error: f64,
    /// Solved or AlmostSolved (the active-set method only returns Solved).
    pub status: Status,
    /// Interior-point iterations, or active-set (Newton) iterations.
    pub iterations: u32,
    /// Relative KKT residuals of the conic problem (bounds as rows; for the active-set
    /// solution recomputed from the data, see [`ActiveSetWorkspace::kkt`]).
    pub kkt: Kkt,
    /// The solver that produced this result ([`QpMethod::Clarabel`] also when the active-set
    /// method handed the frame over).
    #[serde(default)]
    pub method: QpMethod,
}

/// Weight of unknown `i` of `[a, u]`.
fn weight(model: &StaticOptModel, i: usize) -> f64 {
    if i < model.nmuscle {
        model.weights[i]
    } else {
        model.reserves[i - model.nmuscle].weight
    }
}

/// Bounds of unknown `i` of `[a, u]`.
fn bounds(model: &StaticOptModel, i: usize) -> (f64, f64) {
    if i < model.nmuscle {
        (model.min_activation[i], model.max_activation[i])
    } else {
        let r = &model.reserves[i - model.nmuscle];
        (r.min_control, r.max_control)
    }
}

/// Calls `entry(row, column, value)` for every stored entry of the DOF-equality matrix
/// `B = [r diag(F_act), reserve columns · F_opt]` (`ndof × nactuator`), column by column with
/// rows increasing (muscles with `F_act = 0` have no entries).
fn for_each_entry(
    model: &StaticOptModel,
    frame: &StaticOptFrame,
    mut entry: impl FnMut(usize, usize, f64) -> Result<()>,
) -> Result<()> {
    let nm = model.nmuscle;
    for m in 0..nm {
        let fa = frame.active_force[m];
        if fa != 0.0 {
            for (j, r) in frame.moment_arms.column(m) {
                entry(j, m, r * fa)?;
            }
        }
    }
    for (k, res) in model.reserves.iter().enumerate() {
        match &frame.reserve_arms {
            Some(arms) => {
                for (j, a) in arms.column(k) {
                    entry(j, nm + k, a * res.optimal_force)?;
                }
            }
            None => entry(res.dof, nm + k, res.optimal_force)?,
        }
    }
    Ok(())
}

/// Calls `term(row, value)` for each passive-force term `−r F_pas` of the right-hand side
/// `τ − r F_pas`, in muscle order.
fn for_each_passive_term(
    frame: &StaticOptFrame,
    mut term: impl FnMut(usize, f64) -> Result<()>,
) -> Result<()> {
    for (m, &fp) in frame.passive_force.iter().enumerate() {
        if fp != 0.0 {
            for (j, r) in frame.moment_arms.column(m) {
                term(j, -r * fp)?;
            }
        }
    }
    Ok(())
}

/// The result of one frame from the unknowns `x = [a, u]` and the DOF multipliers.
fn frame_result(
    model: &StaticOptModel,
    frame: &StaticOptFrame,
    x: &[f64],
    multipliers: &[f64],
    (status, iterations, kkt, method): (Status, u32, Kkt, QpMethod),
) -> StaticOptResult {
    let nm = model.nmuscle;
    let p = model.activation_exponent;
    let activations = x[..nm].to_vec();
    let reserve_controls = x[nm..].to_vec();
    let muscle_forces: Vec<f64> = (0..nm)
        .map(|m| frame.active_force[m] * activations[m] + frame.passive_force[m])
        .collect();
    let reserve_forces: Vec<f64> = model
        .reserves
        .iter()
        .zip(&reserve_controls)
        .map(|(r, u)| r.optimal_force * u)
        .collect();
    let mut tau = vec![0.0; model.ndof];
    frame.moment_arms.mul_vec(&muscle_forces, &mut tau);
    frame.add_reserve_torques(model, &reserve_forces, &mut tau);
    let max_torque_error = tau
        .iter()
        .zip(&frame.generalized_forces)
        .fold(0.0_f64, |a, (t, g)| a.max((t - g).abs()));
    let objective = x
        .iter()
        .enumerate()
        .map(|(i, xi)| weight(model, i) * xi.abs().powf(p))
        .sum();
    StaticOptResult {
        activations,
        reserve_controls,
        muscle_forces,
        reserve_forces,
        objective,
        multipliers: multipliers.to_vec(),
        max_torque_error,
        status,
        iterations,
        kkt,
        method,
    }
}

/// Buffers of the active-set path (held by [`ProblemBuilder`] so that it is reused with it).
#[derive(Debug, Clone)]
pub(crate) struct DenseQpScratch {
    matrix: SparseMatrix,
    rhs: Vec<f64>,
    weights: Vec<f64>,
    lower: Vec<f64>,
    upper: Vec<f64>,
    solver: ActiveSetWorkspace,
}

impl Default for DenseQpScratch {
    fn default() -> Self {
        Self {
            matrix: SparseMatrix {
                nrows: 0,
                ncols: 0,
                colptr: vec![0],
                rowval: Vec::new(),
                nzval: Vec::new(),
            },
            rhs: Vec::new(),
            weights: Vec::new(),
            lower: Vec::new(),
            upper: Vec::new(),
            solver: ActiveSetWorkspace::default(),
        }
    }
}

/// p = 2 by the active-set method (inputs already validated); `None` if it hands over.
fn solve_active_set(
    s: &mut DenseQpScratch,
    model: &StaticOptModel,
    frame: &StaticOptFrame,
) -> Result<Option<StaticOptResult>> {
    let nx = model.nactuator();
    let b = &mut s.matrix;
    b.nrows = model.ndof;
    b.ncols = nx;
    b.colptr.clear();
    b.colptr.push(0);
    b.rowval.clear();
    b.nzval.clear();
    for_each_entry(model, frame, |j, i, v| {
        while b.colptr.len() < i + 1 {
            b.colptr.push(b.rowval.len());
        }
        b.rowval.push(j);
        b.nzval.push(v);
        Ok(())
    })?;
    while b.colptr.len() < nx + 1 {
        b.colptr.push(b.rowval.len());
    }
    s.rhs.clear();
    s.rhs.extend_from_slice(&frame.generalized_forces);
    let rhs = &mut s.rhs;
    for_each_passive_term(frame, |j, v| {
        rhs[j] += v;
        Ok(())
    })?;
    s.weights.clear();
    s.lower.clear();
    s.upper.clear();
    for i in 0..nx {
        s.weights.push(weight(model, i));
        let (l, u) = bounds(model, i);
        s.lower.push(l);
        s.upper.push(u);
    }
    let qp = DiagonalQp {
        matrix: &s.matrix,
        rhs: &s.rhs,
        weights: &s.weights,
        lower: &s.lower,
        upper: &s.upper,
    };
    Ok(match s.solver.solve(&qp)? {
        ActiveSetOutcome::Solved { iterations } => Some(frame_result(
            model,
            frame,
            s.solver.x(),
            s.solver.multipliers(),
            (
                Status::Solved,
                iterations,
                s.solver.kkt(),
                QpMethod::ActiveSet,
            ),
        )),
        ActiveSetOutcome::Unsolved { .. } => None,
    })
}

/// Builds the conic problem of one frame into `pb` (variables: `[a, u]`, then for p ≠ 2 the
/// epigraph variables `t`).
///
/// # Errors
/// As [`StaticOptModel::validate`] and [`StaticOptFrame::validate`].
pub fn build_static_optimization(
    pb: &mut ProblemBuilder,
    model: &StaticOptModel,
    frame: &StaticOptFrame,
) -> Result<()> {
    model.validate()?;
    frame.validate(model)?;
    let nx = model.nactuator();
    let p = model.activation_exponent;
    let quadratic = p == 2.0;
    pb.reset(if quadratic { nx } else { 2 * nx });
    // DOF equalities: B x = τ − r F_pas
    let first = pb.add_rows(RowKind::Equal, frame.generalized_forces.iter().copied())?;
    for_each_entry(model, frame, |j, i, v| pb.add_entry(first + j, i, v))?;
    for_each_passive_term(frame, |j, v| pb.add_rhs(first + j, v))?;
    // bounds
    for i in 0..nx {
        let (l, u) = bounds(model, i);
        pb.bounds(i, l, u)?;
    }
    // objective
    if quadratic {
        for i in 0..nx {
            pb.add_quadratic(i, i, weight(model, i))?;
        }
    } else {
        // t_i ≥ |x_i|^p  ⇔  t_i^(1/p) · 1^(1 − 1/p) ≥ |x_i|
        for i in 0..nx {
            let t = nx + i;
            pb.add_linear(t, weight(model, i))?;
            pb.power_cone(
                1.0 / p,
                [(&[(t, 1.0)], 0.0), (&[], 1.0), (&[(i, 1.0)], 0.0)],
            )?;
        }
    }
    Ok(())
}

/// Solves static optimisation for one frame, reusing `pb`'s buffers (those of the active-set
/// path too). With p = 2 and [`QpMethod::ActiveSet`] (the default) by the active-set method,
/// falling back to clarabel when it cannot solve the frame; otherwise by clarabel.
///
/// # Errors
/// Input errors as [`build_static_optimization`] (and [`SolverSettings::validate`]); solver
/// outcomes as [`solve`] — in particular [`OptimError::Infeasible`] when the muscles and
/// reserves cannot produce τ within their bounds.
pub fn static_optimization_with(
    pb: &mut ProblemBuilder,
    model: &StaticOptModel,
    frame: &StaticOptFrame,
    settings: &SolverSettings,
) -> Result<StaticOptResult> {
    if model.activation_exponent == 2.0 && settings.qp_method == QpMethod::ActiveSet {
        settings.validate()?;
        model.validate()?;
        frame.validate(model)?;
        if let Some(r) = solve_active_set(&mut pb.dense_qp, model, frame)? {
            return Ok(r);
        }
    }
    build_static_optimization(pb, model, frame)?;
    let sol = solve(pb.assemble(), settings)?;
    let nx = model.nactuator();
    Ok(frame_result(
        model,
        frame,
        &sol.x[..nx],
        &sol.z[..model.ndof],
        (sol.status, sol.iterations, sol.kkt, QpMethod::Clarabel),
    ))
}

/// Solves static optimisation for one frame.
///
/// # Example
/// One DOF, two muscles with moment arms 0.05 m and 0.02 m, active force 1000 N each, no
/// passive force, τ = 10 N·m. With p = 2 the optimum is the pseudo-inverse
/// `a = Bᵀτ/(BBᵀ)` with B = (50, 20): a = (50, 20)·10/2900 = (0.172414, 0.068966).
/// ```
/// use optim::{static_optimization, SolverSettings, SparseMatrix, StaticOptFrame, StaticOptModel};
/// let model = StaticOptModel::new(1, 2);
/// let frame = StaticOptFrame {
///     moment_arms: SparseMatrix::from_dense_row_major(1, 2, &[0.05, 0.02])?,
///     active_force: vec![1000.0, 1000.0],
///     passive_force: vec![0.0, 0.0],
///     generalized_forces: vec![10.0],
///     reserve_arms: None,
/// };
/// let r = static_optimization(&model, &frame, &SolverSettings::default())?;
/// assert!((r.activations[0] - 500.0 / 2900.0).abs() < 1e-8);
/// assert!((r.activations[1] - 200.0 / 2900.0).abs() < 1e-8);
/// # Ok::<(), optim::OptimError>(())
/// ```
///
/// # Errors
/// As [`static_optimization_with`].
pub fn static_optimization(
    model: &StaticOptModel,
    frame: &StaticOptFrame,
    settings: &SolverSettings,
) -> Result<StaticOptResult> {
    let mut pb = ProblemBuilder::new(model.nactuator());
    static_optimization_with(&mut pb, model, frame, settings)
}

/// Solves every frame in parallel (rayon, one problem builder per worker); results are in
/// frame order and bit-identical at any thread count. Errors are tagged with their frame.
pub fn static_optimization_batch(
    model: &StaticOptModel,
    frames: &[StaticOptFrame],
    settings: &SolverSettings,
) -> Vec<Result<StaticOptResult>> {
    solve_batch(frames, |pb, f| {
        static_optimization_with(pb, model, f, settings)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn one_dof(tau: f64) -> (StaticOptModel, StaticOptFrame) {
        let model = StaticOptModel::new(1, 2);
        let frame = StaticOptFrame {
            moment_arms: SparseMatrix::from_dense_row_major(1, 2, &[0.05, 0.02]).unwrap(),
            active_force: vec![1000.0, 1000.0],
            passive_force: vec![0.0, 0.0],
            generalized_forces: vec![tau],
            reserve_arms: None,
        };
        (model, frame)
    }

    #[test]
    fn power_exponent_closed_form() {
        // min a1^p + a2^p, 50 a1 + 20 a2 = 10 → p a_i^(p−1) = λ B_i → a_i ∝ B_i^(1/(p−1))
        // Σ a^p is small (~1e-3), so clarabel's default absolute gap 1e-8 would stop early
        let settings = SolverSettings {
            tol_gap_abs: 1e-12,
            tol_gap_rel: 1e-12,
            tol_feas: 1e-10,
            ..SolverSettings::default()
        };
        for p in [3.0, 1.5, 4.0] {
            let (mut model, frame) = one_dof(10.0);
            model.activation_exponent = p;
            let r = static_optimization(&model, &frame, &settings).unwrap();
            let b = [50.0_f64, 20.0];
            let c: Vec<f64> = b.iter().map(|bi| bi.powf(1.0 / (p - 1.0))).collect();
            let s = 10.0 / (b[0] * c[0] + b[1] * c[1]);
            let expect = [c[0] * s, c[1] * s];
            let obj = expect[0].powf(p) + expect[1].powf(p);
            // the objective is flat along the constraint, so the power-cone argmin is only
            // accurate to about √(gap): 1e-5 relative on a, 1e-8 relative on the objective
            for i in 0..2 {
                assert!(
                    (r.activations[i] - expect[i]).abs() < 1e-5 * expect[i],
                    "p={p} i={i}: {} vs {}",
                    r.activations[i],
                    expect[i]
                );
            }
            assert!(
                (r.objective - obj).abs() < 1e-8 * obj,
                "p={p}: {} vs {obj}",
                r.objective
            );
            assert!(r.max_torque_error < 1e-7, "{}", r.max_torque_error);
        }
    }

    #[test]
    fn bound_becomes_active() {
        // τ = 40: unbounded optimum a1 = 0.6897 < 1; τ = 60 → pseudo-inverse a1 = 1.034 > 1, so
        // a1 = 1 and a2 = (60 − 50)/20 = 0.5
        let (model, frame) = one_dof(60.0);
        let r = static_optimization(&model, &frame, &SolverSettings::default()).unwrap();
        assert!(
            (r.activations[0] - 1.0).abs() < 1e-7 && (r.activations[1] - 0.5).abs() < 1e-7,
            "{:?}",
            r.activations
        );
    }

    #[test]
    fn infeasible_when_capacity_exceeded() {
        // max torque 50 + 20 = 70 N·m
        let (model, frame) = one_dof(80.0);
        let e = static_optimization(&model, &frame, &SolverSettings::default()).unwrap_err();
        assert!(matches!(e, OptimError::Infeasible { .. }), "{e}");
        // a reserve makes it feasible: residual 10 N·m
        let (mut model, frame) = one_dof(80.0);
        model.reserves.push(Reserve::new(0, 1.0));
        let r = static_optimization(&model, &frame, &SolverSettings::default()).unwrap();
        assert!(r.max_torque_error < 1e-7);
        assert!(r.reserve_forces[0] > 9.9, "{:?}", r.reserve_forces);
    }

    #[test]
    fn reserve_arms_act_on_several_dofs() {
        // one muscle on DOF 0 and a residual whose unit force acts on both DOFs with arms
        // (1, 2) and optimal force 10: τ₁ = 10 needs u = 0.5 exactly (only the residual
        // reaches DOF 1), then DOF 0 needs 50 a + 10·0.5·1 = 5 → a = 0
        let mut model = StaticOptModel::new(2, 1);
        model.min_activation[0] = 0.0;
        model.reserves.push(Reserve::new(0, 10.0));
        let frame = StaticOptFrame {
            moment_arms: SparseMatrix::from_dense_row_major(2, 1, &[0.05, 0.0]).unwrap(),
            active_force: vec![1000.0],
            passive_force: vec![0.0],
            generalized_forces: vec![5.0, 10.0],
            reserve_arms: Some(SparseMatrix::from_dense_row_major(2, 1, &[1.0, 2.0]).unwrap()),
        };
        let r = static_optimization(&model, &frame, &SolverSettings::default()).unwrap();
        assert!((r.reserve_controls[0] - 0.5).abs() < 1e-8, "{r:?}");
        assert!(r.activations[0].abs() < 1e-7, "{r:?}");
        assert!(r.max_torque_error < 1e-7);
        // arms of the wrong shape are rejected
        let mut bad = frame.clone();
        bad.reserve_arms = Some(SparseMatrix::from_dense_row_major(1, 1, &[1.0]).unwrap());
        assert!(static_optimization(&model, &bad, &SolverSettings::default()).is_err());
    }

    #[test]
    fn bad_input_names_row() {
        let (model, mut frame) = one_dof(1.0);
        frame.active_force[1] = -5.0;
        let e = static_optimization(&model, &frame, &SolverSettings::default()).unwrap_err();
        assert!(
            matches!(&e, OptimError::OutOfRange { row: 1, what, .. } if what == "active_force"),
            "{e}"
        );
        let (model, mut frame) = one_dof(1.0);
        frame.generalized_forces[0] = f64::NAN;
        let e = static_optimization(&model, &frame, &SolverSettings::default()).unwrap_err();
        assert!(matches!(&e, OptimError::NonFinite { row: 0, .. }), "{e}");
        let (mut model, frame) = one_dof(1.0);
        model.min_activation[0] = -0.1;
        let e = static_optimization(&model, &frame, &SolverSettings::default()).unwrap_err();
        assert!(matches!(&e, OptimError::OutOfRange { row: 0, .. }), "{e}");
        let (mut model, frame) = one_dof(1.0);
        model.reserves.push(Reserve::new(3, 1.0));
        let e = static_optimization(&model, &frame, &SolverSettings::default()).unwrap_err();
        assert!(matches!(&e, OptimError::Index { index: 3, .. }), "{e}");
        let frames = vec![one_dof(1.0).1, {
            let mut f = one_dof(1.0).1;
            f.passive_force.pop();
            f
        }];
        let out = static_optimization_batch(
            &StaticOptModel::new(1, 2),
            &frames,
            &SolverSettings::default(),
        );
        assert!(out[0].is_ok());
        let e = out[1].as_ref().unwrap_err();
        assert_eq!(e.frame(), Some(1));
        assert!(e.to_string().starts_with("frame 1: `passive_force`"), "{e}");
    }
}
