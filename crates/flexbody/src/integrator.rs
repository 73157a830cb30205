//! Index-3 generalized-α integration (Arnold & Brüls 2007) of `M q̈ + C_qᵀλ = Q`, `C = 0`,
//! with Newton on (q̈, λ), consistent initialisation, and energy / constraint-drift monitors.
//!
//! Per step, with a the acceleration-like variable,
//! `(1−α_m) a₊ + α_m a = (1−α_f) q̈₊ + α_f q̈`, `q₊ = q + h v + h²(½−β) a + h²β a₊`,
//! `v₊ = v + h(1−γ) a + hγ a₊`, and Newton solves the residual
//! `[M q̈₊ − Q + C_qᵀλ ; C/β′] = 0` with the iteration matrix
//! `[M + γ′ C_t + β′ K_t , C_qᵀ ; C_q , 0]` (β′ = h²β(1−α_f)/(1−α_m), γ′ = hγ(1−α_f)/(1−α_m));
//! the constraint rows are scaled by 1/β′ so the matrix stays well conditioned as h → 0.
//! K_t and C_t (the tangent stiffness and damping of M q̈ − Q + C_qᵀλ) are taken by forward
//! differences of the residual, C_q is analytic. The matrix is kept between iterations and
//! steps (modified Newton) and refreshed when convergence slows.
//!
//! [`simulate`] runs any [`Scheme`]: [`GeneralizedAlpha`] here, [`Bdf`](crate::bdf::Bdf) in
//! [`bdf`](crate::bdf); both return the same [`Solution`] of [`Sample`]s with energy and
//! constraint-drift monitors.

use nalgebra::{DMatrix, DVector, Dyn, LU};
use serde::{Deserialize, Serialize};

use crate::error::FlexError;
use crate::system::{Data, Energy, MechanicalSystem, Model, check_constraint_rank};

/// Generalized-α settings (plain fields with defaults).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GeneralizedAlpha {
    /// Time step h (s). Default: 1e-4.
    pub step: f64,
    /// Spectral radius at infinite frequency ρ∞ ∈ [0, 1]: 1 = no numerical dissipation,
    /// 0 = asymptotic annihilation. Default: 0.9.
    pub spectral_radius: f64,
    /// Relative Newton tolerance on the position and velocity increments. Default: 1e-10.
    pub rel_tol: f64,
    /// Absolute Newton tolerance on the position (m, rad) and velocity (m/s, rad/s)
    /// increments. Default: 1e-12.
    pub abs_tol: f64,
    /// Newton iterations allowed per attempt. Default: 15.
    pub max_iterations: usize,
    /// Smallest step tried when Newton fails (halving from `step`). Default: `step`/1024.
    pub min_step: f64,
    /// Store every n-th step (the last one is always stored). Default: 1.
    pub output_every: usize,
}

impl Default for GeneralizedAlpha {
    fn default() -> Self {
        Self {
            step: 1e-4,
            spectral_radius: 0.9,
            rel_tol: 1e-10,
            abs_tol: 1e-12,
            max_iterations: 15,
            min_step: 1e-4 / 1024.0,
            output_every: 1,
        }
    }
}

impl GeneralizedAlpha {
    /// Settings with step `h`, ρ∞ = `spectral_radius` and the other defaults
    /// (`min_step` = h/1024).
    pub fn new(step: f64, spectral_radius: f64) -> Self {
        Self {
            step,
            spectral_radius,
            min_step: step / 1024.0,
            ..Self::default()
        }
    }

    fn validate(&self) -> Result<(), FlexError> {
        let bad = |name, value, reason| {
            Err(FlexError::InvalidSetting {
                name,
                value,
                reason,
            })
        };
        if !(self.step.is_finite() && self.step > 0.0) {
            return bad("step", self.step, "must be finite and > 0");
        }
        if !(0.0..=1.0).contains(&self.spectral_radius) {
            return bad("spectral_radius", self.spectral_radius, "must be in [0, 1]");
        }
        if !(self.min_step > 0.0 && self.min_step <= self.step) {
            return bad("min_step", self.min_step, "must be in (0, step]");
        }
        if !(self.rel_tol > 0.0 && self.abs_tol > 0.0) {
            return bad("rel_tol", self.rel_tol, "tolerances must be > 0");
        }
        if self.max_iterations == 0 || self.output_every == 0 {
            return bad(
                "max_iterations",
                self.max_iterations as f64,
                "counts must be >= 1",
            );
        }
        Ok(())
    }
}

/// A state of the DAE: time, coordinates, velocities, accelerations, multipliers and the
/// generalized-α acceleration-like variable.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct State {
    /// Time (s).
    pub t: f64,
    /// Coordinates, length nq.
    pub q: DVector<f64>,
    /// Velocities, length nq.
    pub v: DVector<f64>,
    /// Accelerations q̈, length nq.
    pub qdd: DVector<f64>,
    /// Lagrange multipliers, length nc (constraint forces are −C_qᵀλ; the torque or force a
    /// driver applies to its driven side is −λ).
    pub lambda: DVector<f64>,
    /// Generalized-α acceleration-like variable a, length nq.
    pub a: DVector<f64>,
}

/// One stored output sample with its monitors.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Sample {
    /// Time (s).
    pub t: f64,
    /// Coordinates.
    pub q: DVector<f64>,
    /// Velocities.
    pub v: DVector<f64>,
    /// Lagrange multipliers.
    pub lambda: DVector<f64>,
    /// Energy split.
    pub energy: Energy,
    /// Position-constraint drift ‖C‖∞.
    pub position_residual: f64,
    /// Velocity-constraint drift ‖C_q q̇ + C_t‖∞ (index-3 methods do not enforce it).
    pub velocity_residual: f64,
}

/// Work counters of a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Stats {
    /// Accepted steps.
    pub steps: usize,
    /// Newton iterations.
    pub newton_iterations: usize,
    /// Iteration-matrix evaluations and factorizations.
    pub jacobians: usize,
    /// Failed attempts (step halved).
    pub rejected: usize,
}

/// Result of [`simulate`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Solution {
    /// Stored samples (the initial state first).
    pub samples: Vec<Sample>,
    /// Work counters.
    pub stats: Stats,
}

impl Solution {
    /// The constraint-drift monitors over all samples: the largest position residual |C| and
    /// the largest velocity residual |C_q v + C_t|.
    pub fn max_residuals(&self) -> (f64, f64) {
        self.samples.iter().fold((0.0, 0.0), |(p, v), s| {
            (p.max(s.position_residual), v.max(s.velocity_residual))
        })
    }
}

fn lu_solve(
    m: &mut DMatrix<f64>,
    b: &mut DVector<f64>,
    t: f64,
    context: &'static str,
) -> Result<(), FlexError> {
    let lu = m.clone().lu();
    if !lu.solve_mut(b) || b.iter().any(|x| !x.is_finite()) {
        return Err(FlexError::SingularMatrix { time: t, context });
    }
    Ok(())
}

/// Makes (q, v) consistent with the constraints at time t (minimum-norm Newton on positions,
/// projection of velocities) and computes consistent q̈ and λ from
/// `[M C_qᵀ; C_q 0][q̈; λ] = [Q; γ]`.
///
/// # Errors
/// [`FlexError::RedundantConstraints`] when C_q is rank deficient,
/// [`FlexError::AssemblyFailed`] when the positions cannot be assembled,
/// [`FlexError::SingularMatrix`] when the augmented mass matrix is singular.
pub fn consistent_state<S: MechanicalSystem + ?Sized>(
    model: &S,
    q: &DVector<f64>,
    v: &DVector<f64>,
    t: f64,
) -> Result<State, FlexError> {
    let (n, nc) = (model.coordinate_count(), model.constraint_count());
    if q.len() != n || v.len() != n {
        return Err(FlexError::DimensionMismatch {
            what: "initial q or v",
            got: q.len().min(v.len()),
            expected: n,
        });
    }
    let mut data = model.workspace();
    let mut q = q.clone();
    let mut v = v.clone();
    if nc > 0 {
        check_constraint_rank(model, q.as_slice(), &mut data)?;
        let mut iterations = 0;
        loop {
            model.constraints(q.as_slice(), t, &mut data);
            let res = data.constraints.amax();
            let scale = 1.0 + q.amax();
            if res <= 1e-13 * scale {
                break;
            }
            if iterations >= 50 || !res.is_finite() {
                let row = data.constraints.iamax();
                return Err(FlexError::AssemblyFailed {
                    constraint: model.constraint_label(row).0,
                    residual: res,
                    iterations,
                });
            }
            model.constraint_jacobian(q.as_slice(), &mut data);
            let jac = &data.jacobian;
            let mut g = jac * jac.transpose();
            let mut y = data.constraints.clone();
            lu_solve(&mut g, &mut y, t, "assembly (C_q C_qᵀ)")?;
            q -= jac.transpose() * y;
            iterations += 1;
        }
        check_constraint_rank(model, q.as_slice(), &mut data)?;
        model.constraint_jacobian(q.as_slice(), &mut data);
        let jac = data.jacobian.clone();
        let mut y = &jac * &v + &data.constraints_t;
        let mut g = &jac * jac.transpose();
        lu_solve(&mut g, &mut y, t, "velocity projection")?;
        v -= jac.transpose() * y;
    }
    let (qdd, lambda) = consistent_accelerations(model, &mut data, &q, &v, t)?;
    Ok(State {
        t,
        a: qdd.clone(),
        qdd,
        lambda,
        q,
        v,
    })
}

/// Constrained dynamics at a state: solves `[M C_qᵀ; C_q 0][q̈; λ] = [Q; γ]` at (q, v, t)
/// and returns (q̈, λ). For a fully driven system (no free degree of freedom) this is the
/// inverse dynamics: −λ of each driver is the force or torque it must apply.
///
/// # Errors
/// [`FlexError::DimensionMismatch`] for wrong lengths, [`FlexError::SingularMatrix`] when
/// the augmented matrix is singular (redundant constraints or a singular configuration).
pub fn constrained_accelerations<S: MechanicalSystem + ?Sized>(
    model: &S,
    data: &mut Data,
    q: &DVector<f64>,
    v: &DVector<f64>,
    t: f64,
) -> Result<(DVector<f64>, DVector<f64>), FlexError> {
    let n = model.coordinate_count();
    if q.len() != n || v.len() != n || data.forces.len() != n {
        return Err(FlexError::DimensionMismatch {
            what: "constrained_accelerations q, v or workspace",
            got: q.len().min(v.len()).min(data.forces.len()),
            expected: n,
        });
    }
    consistent_accelerations(model, data, q, v, t)
}

/// Solves `[M C_qᵀ; C_q 0][q̈; λ] = [Q; γ]` at (q, v, t).
fn consistent_accelerations<S: MechanicalSystem + ?Sized>(
    model: &S,
    data: &mut Data,
    q: &DVector<f64>,
    v: &DVector<f64>,
    t: f64,
) -> Result<(DVector<f64>, DVector<f64>), FlexError> {
    let (n, nc) = (model.coordinate_count(), model.constraint_count());
    model.mass_matrix(q.as_slice(), data);
    model.generalized_forces(q.as_slice(), v.as_slice(), t, data);
    let mut aug = DMatrix::zeros(n + nc, n + nc);
    aug.view_mut((0, 0), (n, n)).copy_from(&data.mass_matrix);
    let mut rhs = DVector::zeros(n + nc);
    rhs.rows_mut(0, n).copy_from(&data.forces);
    if nc > 0 {
        let gamma = model.constraint_gamma(q, v, t, data);
        model.constraint_jacobian(q.as_slice(), data);
        aug.view_mut((n, 0), (nc, n)).copy_from(&data.jacobian);
        aug.view_mut((0, n), (n, nc))
            .copy_from(&data.jacobian.transpose());
        rhs.rows_mut(n, nc).copy_from(&gamma);
    }
    lu_solve(
        &mut aug,
        &mut rhs,
        t,
        "augmented mass matrix [M C_qᵀ; C_q 0]",
    )?;
    Ok((rhs.rows(0, n).into_owned(), rhs.rows(n, nc).into_owned()))
}

/// Reusable generalized-α stepper (workspace sized once).
#[derive(Debug)]
pub struct Integrator<'m> {
    model: &'m Model,
    settings: GeneralizedAlpha,
    data: Data,
    alpha_m: f64,
    alpha_f: f64,
    beta: f64,
    gamma: f64,
    iteration: DMatrix<f64>,
    lu: Option<(LU<f64, Dyn, Dyn>, f64)>,
    residual: DVector<f64>,
    residual0: DVector<f64>,
    q: DVector<f64>,
    v: DVector<f64>,
    qp: DVector<f64>,
    vp: DVector<f64>,
    qdd: DVector<f64>,
    lambda: DVector<f64>,
    a_new: DVector<f64>,
    previous_qdd: DVector<f64>,
    previous_lambda: DVector<f64>,
    previous_step: f64,
    /// Work counters so far.
    pub stats: Stats,
    last_increment: f64,
}

impl<'m> Integrator<'m> {
    /// New stepper for `model`.
    ///
    /// # Errors
    /// [`FlexError::InvalidSetting`].
    pub fn new(model: &'m Model, settings: GeneralizedAlpha) -> Result<Self, FlexError> {
        settings.validate()?;
        let r = settings.spectral_radius;
        let alpha_m = (2.0 * r - 1.0) / (r + 1.0);
        let alpha_f = r / (r + 1.0);
        let gamma = 0.5 + alpha_f - alpha_m;
        let beta = 0.25 * (gamma + 0.5).powi(2);
        let (n, nc) = (model.nq, model.nc);
        let z = || DVector::zeros(n);
        Ok(Self {
            model,
            settings,
            data: Data::new(model),
            alpha_m,
            alpha_f,
            beta,
            gamma,
            iteration: DMatrix::zeros(n + nc, n + nc),
            lu: None,
            residual: DVector::zeros(n + nc),
            residual0: DVector::zeros(n + nc),
            q: z(),
            v: z(),
            qp: z(),
            vp: z(),
            qdd: z(),
            lambda: DVector::zeros(nc),
            a_new: z(),
            previous_qdd: z(),
            previous_lambda: DVector::zeros(nc),
            previous_step: 0.0,
            stats: Stats::default(),
            last_increment: 0.0,
        })
    }

    /// Residual `[M q̈ − Q + C_qᵀλ ; C/β′]` at (q, v) from `self.q`, `self.v`, into `out`.
    fn residual_at(
        &mut self,
        q: &DVector<f64>,
        v: &DVector<f64>,
        t: f64,
        bp: f64,
        out_first: bool,
    ) {
        let (n, nc) = (self.model.nq, self.model.nc);
        let model = self.model;
        let d = &mut self.data;
        model.mass_matrix(q.as_slice(), d);
        model.generalized_forces(q.as_slice(), v.as_slice(), t, d);
        let out = if out_first {
            &mut self.residual
        } else {
            &mut self.residual0
        };
        out.rows_mut(0, n)
            .copy_from(&(&d.mass_matrix * &self.qdd - &d.forces));
        if nc > 0 {
            model.constraint_jacobian(q.as_slice(), d);
            model.constraints(q.as_slice(), t, d);
            let ct = d.jacobian.tr_mul(&self.lambda);
            let mut r1 = out.rows_mut(0, n);
            r1 += ct;
            out.rows_mut(n, nc).copy_from(&(&d.constraints / bp));
        }
    }

    /// Positions and velocities from the current q̈ (Newmark formulas).
    fn update_kinematics(&mut self, state: &State, h: f64) {
        let (am, af) = (self.alpha_m, self.alpha_f);
        self.a_new
            .copy_from(&((&state.qdd * af - &state.a * am + &self.qdd * (1.0 - af)) / (1.0 - am)));
        self.q.copy_from(
            &(&state.q
                + &state.v * h
                + &state.a * (h * h * (0.5 - self.beta))
                + &self.a_new * (h * h * self.beta)),
        );
        self.v.copy_from(
            &(&state.v + &state.a * (h * (1.0 - self.gamma)) + &self.a_new * (h * self.gamma)),
        );
    }

    fn build_iteration_matrix(
        &mut self,
        state: &State,
        h: f64,
        bp: f64,
        gp: f64,
    ) -> Result<(), FlexError> {
        let (n, nc) = (self.model.nq, self.model.nc);
        let t = state.t + h;
        self.update_kinematics(state, h);
        let (q0, v0) = (self.q.clone(), self.v.clone());
        self.residual_at(&q0, &v0, t, bp, false);
        self.iteration.fill(0.0);
        // M + β′K_t + γ′C_t by forward differences in q̈ (q and v follow through β′, γ′)
        for j in 0..n {
            let dq = 1e-8 * (1.0 + q0[j].abs());
            let delta = dq / bp;
            self.qp.copy_from(&q0);
            self.vp.copy_from(&v0);
            self.qp[j] += bp * delta;
            self.vp[j] += gp * delta;
            self.qdd[j] += delta;
            let (qp, vp) = (self.qp.clone(), self.vp.clone());
            self.residual_at(&qp, &vp, t, bp, true);
            self.qdd[j] -= delta;
            for i in 0..n {
                self.iteration[(i, j)] = (self.residual[i] - self.residual0[i]) / delta;
            }
        }
        if nc > 0 {
            self.model
                .constraint_jacobian(q0.as_slice(), &mut self.data);
            self.iteration
                .view_mut((n, 0), (nc, n))
                .copy_from(&self.data.jacobian);
            self.iteration
                .view_mut((0, n), (n, nc))
                .copy_from(&self.data.jacobian.transpose());
        }
        self.stats.jacobians += 1;
        let lu = self.iteration.clone().lu();
        if !lu.is_invertible() {
            return Err(FlexError::SingularMatrix {
                time: t,
                context: "generalized-α iteration matrix",
            });
        }
        self.lu = Some((lu, h));
        Ok(())
    }

    /// One attempt at a step of size h from `state`; Ok(true) if Newton converged.
    fn try_step(&mut self, state: &State, h: f64) -> Result<bool, FlexError> {
        let (n, nc) = (self.model.nq, self.model.nc);
        let scale = (1.0 - self.alpha_f) / (1.0 - self.alpha_m);
        let bp = h * h * self.beta * scale;
        let gp = h * self.gamma * scale;
        let t = state.t + h;
        // predictor: linear extrapolation of q̈ and λ from the last accepted step of equal size
        if self.previous_step == h {
            self.qdd.copy_from(&(&state.qdd * 2.0 - &self.previous_qdd));
            self.lambda
                .copy_from(&(&state.lambda * 2.0 - &self.previous_lambda));
        } else {
            self.qdd.copy_from(&state.qdd);
            self.lambda.copy_from(&state.lambda);
        }
        if self
            .lu
            .as_ref()
            .is_none_or(|(_, hl)| (hl - h).abs() > 1e-14 * h)
        {
            self.build_iteration_matrix(state, h, bp, gp)?;
        }
        let mut refreshed = false;
        let mut prev = f64::INFINITY;
        let mut it = 0;
        loop {
            self.update_kinematics(state, h);
            let (q, v) = (self.q.clone(), self.v.clone());
            self.residual_at(&q, &v, t, bp, true);
            let Some((lu, _)) = &self.lu else {
                return Err(FlexError::SingularMatrix {
                    time: t,
                    context: "generalized-α iteration matrix",
                });
            };
            let mut dx = -self.residual.clone();
            if !lu.solve_mut(&mut dx) {
                return Err(FlexError::SingularMatrix {
                    time: t,
                    context: "generalized-α iteration matrix",
                });
            }
            let mut err: f64 = 0.0;
            for i in 0..n {
                self.qdd[i] += dx[i];
                // position and velocity increments against their tolerances (index 3: a
                // position error δ becomes a velocity error ≈ 2δ/h, so both are checked)
                let tol_q = self.settings.abs_tol + self.settings.rel_tol * self.q[i].abs();
                let tol_v = self.settings.abs_tol + self.settings.rel_tol * self.v[i].abs();
                err = err
                    .max((bp * dx[i]).abs() / tol_q)
                    .max((gp * dx[i]).abs() / tol_v);
            }
            for k in 0..nc {
                self.lambda[k] += dx[n + k];
            }
            it += 1;
            self.stats.newton_iterations += 1;
            self.last_increment = err;
            // contraction rate of the (modified) Newton iteration; the remaining error is
            // about err·θ/(1 − θ) (Hairer & Wanner, IV.8)
            let theta = if it > 1 { err / prev } else { 0.0 };
            let converged = err.is_finite()
                && (err <= 1e-3 || (theta < 1.0 && err * theta / (1.0 - theta) <= 1.0));
            if converged && (it > 1 || err <= 1e-3) {
                if theta > 0.1 {
                    // slow: refresh the matrix for the next step
                    self.lu = None;
                }
                self.update_kinematics(state, h);
                return Ok(true);
            }
            let slow = !err.is_finite() || theta >= 0.9 || it >= self.settings.max_iterations;
            if slow {
                if refreshed {
                    return Ok(false);
                }
                self.qdd.copy_from(&state.qdd);
                self.lambda.copy_from(&state.lambda);
                self.build_iteration_matrix(state, h, bp, gp)?;
                refreshed = true;
                it = 0;
                prev = f64::INFINITY;
                continue;
            }
            prev = err;
        }
    }

    /// Advances `state` by h (halving on Newton failure down to `min_step`).
    ///
    /// # Errors
    /// [`FlexError::StepSizeUnderflow`], [`FlexError::SingularMatrix`], [`FlexError::NonFinite`].
    pub fn step(&mut self, state: &mut State, h: f64) -> Result<(), FlexError> {
        if self.try_step(state, h)? {
            check_finite(
                self.model,
                state.t + h,
                self.q.as_slice(),
                self.v.as_slice(),
            )?;
            self.previous_qdd.copy_from(&state.qdd);
            self.previous_lambda.copy_from(&state.lambda);
            self.previous_step = h;
            state.t += h;
            state.q.copy_from(&self.q);
            state.v.copy_from(&self.v);
            state.a.copy_from(&self.a_new);
            state.qdd.copy_from(&self.qdd);
            state.lambda.copy_from(&self.lambda);
            self.stats.steps += 1;
            return Ok(());
        }
        self.stats.rejected += 1;
        let half = 0.5 * h;
        if half < self.settings.min_step * (1.0 - 1e-12) {
            return Err(FlexError::StepSizeUnderflow {
                time: state.t,
                step: half,
                min_step: self.settings.min_step,
                residual: self.last_increment,
            });
        }
        self.step(state, half)?;
        self.step(state, half)
    }

    /// Sets the acceleration-like variable of a consistent state to a ≈ q̈(t + (α_m − α_f) h),
    /// which keeps the start second-order accurate in λ and q̈ (Arnold & Brüls 2007, §4).
    ///
    /// # Errors
    /// [`FlexError::SingularMatrix`] from the consistent-acceleration solve.
    pub fn start(&mut self, state: &mut State) -> Result<(), FlexError> {
        let delta = (self.alpha_m - self.alpha_f) * self.settings.step;
        if delta == 0.0 {
            state.a.copy_from(&state.qdd);
            return Ok(());
        }
        let q = &state.q + &state.v * delta + &state.qdd * (0.5 * delta * delta);
        let v = &state.v + &state.qdd * delta;
        let qdd = consistent_accelerations(self.model, &mut self.data, &q, &v, state.t + delta)?;
        state.a.copy_from(&qdd.0);
        Ok(())
    }

    /// Monitors of a state.
    pub fn sample(&mut self, state: &State) -> Sample {
        sample(
            self.model,
            &mut self.data,
            state.t,
            &state.q,
            &state.v,
            &state.lambda,
        )
    }
}

/// The output sample of (t, q, v, λ) with its energy and constraint-drift monitors (shared
/// by every [`Scheme`]).
pub(crate) fn sample<S: MechanicalSystem + ?Sized>(
    model: &S,
    d: &mut Data,
    t: f64,
    q: &DVector<f64>,
    v: &DVector<f64>,
    lambda: &DVector<f64>,
) -> Sample {
    let energy = model.energy(q.as_slice(), v.as_slice(), d);
    let (mut pos, mut vel) = (0.0, 0.0);
    if model.constraint_count() > 0 {
        model.constraints(q.as_slice(), t, d);
        model.constraint_jacobian(q.as_slice(), d);
        pos = d.constraints.amax();
        vel = (&d.jacobian * v + &d.constraints_t).amax();
    }
    Sample {
        t,
        q: q.clone(),
        v: v.clone(),
        lambda: lambda.clone(),
        energy,
        position_residual: pos,
        velocity_residual: vel,
    }
}

/// [`FlexError::NonFinite`] naming the body of the first non-finite coordinate or velocity.
pub(crate) fn check_finite<S: MechanicalSystem + ?Sized>(
    model: &S,
    t: f64,
    q: &[f64],
    v: &[f64],
) -> Result<(), FlexError> {
    for i in 0..model.coordinate_count() {
        if !q[i].is_finite() || !v[i].is_finite() {
            return Err(FlexError::NonFinite {
                time: t,
                body: model.coordinate_owner(i),
            });
        }
    }
    Ok(())
}

/// A time-integration scheme for `M q̈ + C_qᵀλ = Q`, `C = 0`: the settings of one method
/// ([`GeneralizedAlpha`] or [`Bdf`](crate::bdf::Bdf)), run by [`simulate`].
pub trait Scheme {
    /// Integrates `model` from a consistent `initial` state to `t_end`.
    ///
    /// # Errors
    /// The method's typed failures, with the time reached.
    fn integrate(&self, model: &Model, initial: &State, t_end: f64) -> Result<Solution, FlexError>;
}

impl Scheme for GeneralizedAlpha {
    /// Fixed steps h (the last one shortened to land on `t_end`).
    fn integrate(&self, model: &Model, initial: &State, t_end: f64) -> Result<Solution, FlexError> {
        let mut integ = Integrator::new(model, self.clone())?;
        let mut state = initial.clone();
        integ.start(&mut state)?;
        let mut samples = vec![integ.sample(&state)];
        let h = self.step;
        let nsteps = ((t_end - state.t) / h - 1e-9).ceil().max(0.0) as usize;
        for k in 0..nsteps {
            let hk = if k + 1 == nsteps { t_end - state.t } else { h };
            integ.step(&mut state, hk)?;
            if (k + 1) % self.output_every == 0 || k + 1 == nsteps {
                samples.push(integ.sample(&state));
            }
        }
        Ok(Solution {
            samples,
            stats: integ.stats,
        })
    }
}

/// Integrates `model` from a consistent `initial` state to `t_end` with the scheme
/// `settings`: [`GeneralizedAlpha`] (fixed steps, the last one shortened to land on
/// `t_end`) or [`Bdf`](crate::bdf::Bdf) (variable order and step).
///
/// # Errors
/// Those of the scheme ([`Integrator::new`] and [`Integrator::step`] for generalized-α), with
/// the time reached.
pub fn simulate<S: Scheme + ?Sized>(
    model: &Model,
    settings: &S,
    initial: &State,
    t_end: f64,
) -> Result<Solution, FlexError> {
    settings.integrate(model, initial, t_end)
}
