//! Variable-order (1–5), variable-step BDF (Gear's method) for the multibody DAE in the
//! stabilised index-2 form of Gear, Gupta & Leimkuhler (1985):
//!
//! ```text
//! q̇ = v − C_qᵀ μ,   M(q) v̇ = Q(q, v, t) − C_qᵀ λ,   C(q, t) = 0,   C_q v + C_t = 0
//! ```
//!
//! The exact solution has μ = 0, so q, v and λ are those of `M q̈ + C_qᵀλ = Q`, `C = 0`;
//! both the position and the velocity constraints hold at every step (no drift).
//!
//! The method is DASSL's (Brenan, Campbell & Petzold, *Numerical Solution of Initial-Value
//! Problems in Differential-Algebraic Equations*, SIAM 1996, ch. 5; routine DDASTP of
//! Petzold's DASSL): fixed-leading-coefficient BDF in modified divided differences φ*,
//! predictor = interpolation of the last k+1 values, corrector = modified Newton on
//! `G(t, y, cⱼ(y − y⁽⁰⁾) + ẏ⁽⁰⁾) = 0` with cⱼ = −α_s/h, local error estimate
//! `cₖ‖y − y⁽⁰⁾‖`, order selection from the terms (k+1)·σ·‖∇ᵏ⁺¹y‖ of orders k−2…k+1, step ratio
//! `(2 est + 10⁻⁴)^(−1/(k+1))` limited to [½, 2] (0.9 on decrease), the initial doubling
//! phase, and the same failure handling (¼ on Newton failure, 0.25…0.9 on the first error
//! test failure, ¼ after, order 1 after three). As DASSL does for index-2 systems (and
//! DASPK's option to exclude algebraic variables), λ and μ are left out of the error test
//! and of the Newton norm: they are interpolated and predicted with the others but their
//! error is one order lower and does not propagate into q and v.
//!
//! Newton unknowns y = (q, v, λ, μ). The iteration matrix `∂G/∂y + cⱼ ∂G/∂ẏ` has the
//! analytic C_q (and C_qᵀ) in the λ, μ columns and the constraint rows' v columns, the
//! analytic `cⱼ I` and `cⱼ M(q)`, and forward differences of the residual in the q and v
//! columns for (M v̇)_q, Q_q, Q_v, (C_qᵀλ)_q, (C_qᵀμ)_q and (C_q v)_q — the same
//! tangent-by-residual-difference as the generalized-α integrator. It is kept across steps
//! while cⱼ stays within a factor (1 ± ¼)/(1 ∓ ¼) of the value it was built with
//! (the residual is scaled by 2/(1 + cⱼ/cⱼ,old) to compensate), and rebuilt when Newton fails.

use nalgebra::{DMatrix, DVector, Dyn, LU};
use serde::{Deserialize, Serialize};

use crate::error::FlexError;
use crate::integrator::{Scheme, Solution, State, Stats, check_finite, sample};
use crate::system::{Data, MechanicalSystem, Model};

/// Highest BDF order (BDF6 and up are not zero-stable).
const MAX_ORDER: usize = 5;
/// Newton iterations per attempt (DASSL's MAXIT).
const MAX_NEWTON: usize = 4;
/// Relative change of cⱼ tolerated before the iteration matrix is rebuilt (DASSL's XRATE).
const CJ_RATE: f64 = 0.25;

/// BDF settings (plain fields with defaults).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Bdf {
    /// Relative local error tolerance on q and v. Default: 1e-8.
    pub rel_tol: f64,
    /// Absolute local error tolerance on q (m, rad) and v (m/s, rad/s). Default: 1e-10.
    pub abs_tol: f64,
    /// Highest order used, 1–5. Default: 5.
    pub max_order: usize,
    /// First step (s); `None` = DASSL's choice min(10⁻³ (t_end − t₀), ½/‖ẏ₀‖), followed by
    /// the doubling phase. Default: `None`.
    pub initial_step: Option<f64>,
    /// Largest step (s); `None` = unlimited. Default: `None`.
    pub max_step: Option<f64>,
    /// Smallest step (s) before the run fails with [`FlexError::StepSizeUnderflow`] (never
    /// below 4 ulp of the time). Default: 1e-14.
    pub min_step: f64,
    /// Accepted steps allowed before [`FlexError::StepLimit`]. Default: 100 000.
    pub max_steps: usize,
    /// Store every n-th accepted step (the last one is always stored). Default: 1.
    /// Ignored when `output_times` is given.
    pub output_every: usize,
    /// Output times (s), increasing, within [t₀, t_end]: when non-empty the solution holds the
    /// initial state and the state at each of these times, from the BDF interpolating
    /// polynomial of the step that covers it (DASSL's DDATRP), plus the final state — so one
    /// run gives a history on a fixed grid without restarts. Default: empty.
    #[serde(default)]
    pub output_times: Vec<f64>,
}

impl Default for Bdf {
    fn default() -> Self {
        Self {
            rel_tol: 1e-8,
            abs_tol: 1e-10,
            max_order: MAX_ORDER,
            initial_step: None,
            max_step: None,
            min_step: 1e-14,
            max_steps: 100_000,
            output_every: 1,
            output_times: Vec::new(),
        }
    }
}

impl Bdf {
    /// Settings with tolerances `rel_tol`, `abs_tol` and the other defaults.
    pub fn new(rel_tol: f64, abs_tol: f64) -> Self {
        Self {
            rel_tol,
            abs_tol,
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
        let positive = |x: f64| x.is_finite() && x > 0.0;
        if !positive(self.rel_tol) {
            return bad("rel_tol", self.rel_tol, "must be finite and > 0");
        }
        if !positive(self.abs_tol) {
            return bad("abs_tol", self.abs_tol, "must be finite and > 0");
        }
        if !(1..=MAX_ORDER).contains(&self.max_order) {
            return bad("max_order", self.max_order as f64, "must be in 1..=5");
        }
        if let Some(h) = self.initial_step
            && !positive(h)
        {
            return bad("initial_step", h, "must be finite and > 0");
        }
        if let Some(h) = self.max_step
            && !positive(h)
        {
            return bad("max_step", h, "must be finite and > 0");
        }
        if !(self.min_step.is_finite() && self.min_step >= 0.0) {
            return bad("min_step", self.min_step, "must be finite and >= 0");
        }
        if self.max_steps == 0 || self.output_every == 0 {
            return bad(
                "max_steps",
                self.max_steps.min(self.output_every) as f64,
                "counts must be >= 1",
            );
        }
        Ok(())
    }
}

impl Bdf {
    /// Integrates any [`MechanicalSystem`] from a consistent `initial` state (q, v, q̈, λ at
    /// t₀; `initial.a` is unused) to `t_end`: the [`Scheme`] implementation for a [`Model`],
    /// and the entry point for systems in their own coordinates (the test-set benchmarks in
    /// [`crate::benchmarks`]).
    ///
    /// # Errors
    /// [`FlexError::InvalidSetting`], [`FlexError::DimensionMismatch`] for an initial state
    /// of the wrong size, and the run's failures with the time reached:
    /// [`FlexError::StepLimit`], [`FlexError::StepSizeUnderflow`],
    /// [`FlexError::NewtonFailure`], [`FlexError::SingularMatrix`], [`FlexError::NonFinite`].
    pub fn integrate_system<S: MechanicalSystem + ?Sized>(
        &self,
        system: &S,
        initial: &State,
        t_end: f64,
    ) -> Result<Solution, FlexError> {
        self.validate()?;
        if !(t_end.is_finite() && t_end >= initial.t) {
            return Err(FlexError::InvalidSetting {
                name: "t_end",
                value: t_end,
                reason: "must be finite and >= the initial time",
            });
        }
        let times = &self.output_times;
        if let Some(w) = times
            .windows(2)
            .find(|w| w[1].partial_cmp(&w[0]) != Some(std::cmp::Ordering::Greater))
        {
            return Err(FlexError::InvalidSetting {
                name: "output_times",
                value: w[1],
                reason: "must be strictly increasing",
            });
        }
        if let Some(&t) = times
            .iter()
            .find(|&&t| !(t.is_finite() && t >= initial.t && t <= t_end))
        {
            return Err(FlexError::InvalidSetting {
                name: "output_times",
                value: t,
                reason: "must lie within [initial time, t_end]",
            });
        }
        let mut run = BdfRun::new(system, self, initial, t_end)?;
        let mut samples = vec![run.sample()];
        // output times at the initial time are the initial sample
        let mut next = times.partition_point(|&t| t <= initial.t);
        while run.t < t_end {
            if run.stats.steps >= self.max_steps {
                return Err(FlexError::StepLimit {
                    time: run.t,
                    steps: run.stats.steps,
                    t_end,
                });
            }
            run.step(t_end)?;
            if times.is_empty() {
                if run.stats.steps % self.output_every == 0 || run.t >= t_end {
                    samples.push(run.sample());
                }
                continue;
            }
            while next < times.len() && times[next] < run.t {
                samples.push(run.interpolated_sample(times[next]));
                next += 1;
            }
            if run.t >= t_end || (next < times.len() && times[next] == run.t) {
                samples.push(run.sample());
                next += usize::from(next < times.len() && times[next] == run.t);
            }
        }
        Ok(Solution {
            samples,
            stats: run.stats,
        })
    }
}

impl Scheme for Bdf {
    fn integrate(&self, model: &Model, initial: &State, t_end: f64) -> Result<Solution, FlexError> {
        self.integrate_system(model, initial, t_end)
    }
}

/// `G(t, y, ẏ)` of the GGL form into `out`: rows [q̇ − v + C_qᵀμ; M v̇ − Q + C_qᵀλ; C;
/// C_q v + C_t]. Leaves M, Q, C, C_q at y in `data`.
fn residual<S: MechanicalSystem + ?Sized>(
    model: &S,
    data: &mut Data,
    t: f64,
    y: &DVector<f64>,
    yp: &DVector<f64>,
    out: &mut DVector<f64>,
) {
    let (n, nc) = (model.coordinate_count(), model.constraint_count());
    let q = &y.as_slice()[..n];
    let v = &y.as_slice()[n..2 * n];
    model.mass_matrix(q, data);
    model.generalized_forces(q, v, t, data);
    {
        let mut r1 = out.rows_mut(0, n);
        r1.copy_from(&yp.rows(0, n));
        r1 -= y.rows(n, n);
    }
    {
        let mut r2 = out.rows_mut(n, n);
        r2.copy_from(&data.forces);
        r2.gemv(1.0, &data.mass_matrix, &yp.rows(n, n), -1.0);
    }
    if nc > 0 {
        model.constraints(q, t, data);
        model.constraint_jacobian(q, data);
        let jac = &data.jacobian;
        out.rows_mut(0, n)
            .gemv_tr(1.0, jac, &y.rows(2 * n + nc, nc), 1.0);
        out.rows_mut(n, n)
            .gemv_tr(1.0, jac, &y.rows(2 * n, nc), 1.0);
        out.rows_mut(2 * n, nc).copy_from(&data.constraints);
        let mut r4 = out.rows_mut(2 * n + nc, nc);
        r4.copy_from(&data.constraints_t);
        r4.gemv(1.0, jac, &y.rows(n, n), 1.0);
    }
}

/// Why a step attempt failed to converge.
enum Failure {
    Singular,
    Newton,
}

/// One run: DASSL's DDASTP state (1-based arrays as in the Fortran, index 0 unused).
struct BdfRun<'m, S: MechanicalSystem + ?Sized> {
    model: &'m S,
    /// nq and nc of the system.
    nq: usize,
    nc: usize,
    settings: Bdf,
    data: Data,
    /// Differential components (2 nq) of the error test and Newton norm.
    nd: usize,
    t: f64,
    h: f64,
    hold: f64,
    k: usize,
    kold: usize,
    ns: usize,
    /// Initial phase (0): double the step and raise the order until the first rejection.
    iphase: u8,
    psi: [f64; MAX_ORDER + 2],
    alpha: [f64; MAX_ORDER + 2],
    beta: [f64; MAX_ORDER + 2],
    gamma: [f64; MAX_ORDER + 2],
    sigma: [f64; MAX_ORDER + 2],
    /// Modified divided differences φ₁…φ_{k+2} (index 0 unused).
    phi: Vec<DVector<f64>>,
    cj: f64,
    cjold: f64,
    /// Convergence-rate estimate S of the Newton iteration.
    rate_s: f64,
    /// −1: matrix must be rebuilt, 0: just rebuilt, 1: old.
    jcalc: i8,
    lu: Option<LU<f64, Dyn, Dyn>>,
    jac: DMatrix<f64>,
    y: DVector<f64>,
    yp: DVector<f64>,
    delta: DVector<f64>,
    res0: DVector<f64>,
    e: DVector<f64>,
    wt: DVector<f64>,
    t_end: f64,
    last_increment: f64,
    stats: Stats,
}

impl<'m, S: MechanicalSystem + ?Sized> BdfRun<'m, S> {
    fn new(model: &'m S, settings: &Bdf, s: &State, t_end: f64) -> Result<Self, FlexError> {
        let (n, nc) = (model.coordinate_count(), model.constraint_count());
        let len = 2 * n + 2 * nc;
        if s.q.len() != n || s.v.len() != n || s.qdd.len() != n || s.lambda.len() != nc {
            return Err(FlexError::DimensionMismatch {
                what: "initial state q, v, qdd or lambda",
                got: s.q.len().min(s.v.len()).min(s.qdd.len()),
                expected: n,
            });
        }
        let mut y = DVector::zeros(len);
        y.rows_mut(0, n).copy_from(&s.q);
        y.rows_mut(n, n).copy_from(&s.v);
        y.rows_mut(2 * n, nc).copy_from(&s.lambda);
        let mut yp = DVector::zeros(len);
        yp.rows_mut(0, n).copy_from(&s.v);
        yp.rows_mut(n, n).copy_from(&s.qdd);
        let mut run = Self {
            model,
            nq: n,
            nc,
            settings: settings.clone(),
            data: model.workspace(),
            nd: 2 * n,
            t: s.t,
            h: 0.0,
            hold: 0.0,
            k: 1,
            kold: 0,
            ns: 0,
            iphase: 0,
            psi: [0.0; MAX_ORDER + 2],
            alpha: [0.0; MAX_ORDER + 2],
            beta: [0.0; MAX_ORDER + 2],
            gamma: [0.0; MAX_ORDER + 2],
            sigma: [0.0; MAX_ORDER + 2],
            phi: vec![DVector::zeros(len); MAX_ORDER + 3],
            cj: 0.0,
            cjold: 0.0,
            rate_s: 100.0,
            jcalc: -1,
            lu: None,
            jac: DMatrix::zeros(len, len),
            y,
            yp,
            delta: DVector::zeros(len),
            res0: DVector::zeros(len),
            e: DVector::zeros(len),
            wt: DVector::zeros(2 * n),
            t_end,
            last_increment: 0.0,
            stats: Stats::default(),
        };
        run.update_weights();
        // DASSL's initial step: 10⁻³ of the interval, at most ½/‖ẏ₀‖
        let span = t_end - s.t;
        let mut h = settings.initial_step.unwrap_or(1e-3 * span);
        if settings.initial_step.is_none() {
            let ypnorm = run.norm(&run.yp);
            if ypnorm > 0.5 / h {
                h = 0.5 / ypnorm;
            }
        }
        if let Some(hmax) = settings.max_step {
            h = h.min(hmax);
        }
        run.h = h.min(span.max(f64::MIN_POSITIVE));
        run.psi[1] = run.h;
        run.cj = 1.0 / run.h;
        run.cjold = run.cj;
        run.phi[1].copy_from(&run.y);
        run.phi[2].copy_from(&(&run.yp * run.h));
        Ok(run)
    }

    fn update_weights(&mut self) {
        for i in 0..self.nd {
            self.wt[i] = self.settings.rel_tol * self.y[i].abs() + self.settings.abs_tol;
        }
    }

    fn sample(&mut self) -> crate::integrator::Sample {
        let (n, nc) = (self.nq, self.nc);
        let q = self.y.rows(0, n).into_owned();
        let v = self.y.rows(n, n).into_owned();
        let lambda = self.y.rows(2 * n, nc).into_owned();
        sample(self.model, &mut self.data, self.t, &q, &v, &lambda)
    }

    /// The output sample at `tout` ≤ t from the interpolating polynomial of the last step
    /// (DASSL's DDATRP: y(tout) = Σⱼ cⱼ φⱼ with c₁ = 1, cⱼ₊₁ = cⱼ (tout − t + ψⱼ₋₁)/ψⱼ,
    /// ψ₀ = 0, over the k + 1 differences of the order k just used).
    fn interpolated_sample(&mut self, tout: f64) -> crate::integrator::Sample {
        let (n, nc) = (self.nq, self.nc);
        let dt = tout - self.t;
        let mut y = self.phi[1].clone();
        let mut c = 1.0;
        let mut gamma = dt / self.psi[1];
        for j in 2..=self.kold + 1 {
            c *= gamma;
            gamma = (dt + self.psi[j - 1]) / self.psi[j];
            y.axpy(c, &self.phi[j], 1.0);
        }
        let q = y.rows(0, n).into_owned();
        let v = y.rows(n, n).into_owned();
        let lambda = y.rows(2 * n, nc).into_owned();
        sample(self.model, &mut self.data, tout, &q, &v, &lambda)
    }

    /// Weighted root-mean-square norm over the differential components (DASSL's DDANRM).
    fn norm(&self, x: &DVector<f64>) -> f64 {
        let s: f64 = (0..self.nd).map(|i| (x[i] / self.wt[i]).powi(2)).sum();
        (s / self.nd as f64).sqrt()
    }

    /// ∂G/∂y + cⱼ ∂G/∂ẏ at (t, y, ẏ), factorized. `res0` holds G there.
    fn build_matrix(&mut self) -> Result<(), Failure> {
        let (n, nc) = (self.nq, self.nc);
        let len = 2 * n + 2 * nc;
        let model = self.model;
        self.jac.fill(0.0);
        let sq = f64::EPSILON.sqrt();
        // Floor of the increments: 100 ε of the largest coordinate (velocity) of the block.
        // DASSL's √ε·max(|y|, |h ẏ|, wt) alone gives 1e-17 for a small elastic coordinate
        // under a 1e-9 weight, while the residual rows it enters (joint positions ~0.1 m,
        // velocity constraints ~10 m/s) carry round-off ~ε·0.1: the difference column is
        // then noise and Newton diverges (seen on the FE slider-crank at atol = 1e-9). With
        // the floor the round-off part of each column stays below 1 %, which modified Newton
        // tolerates; the floor is below DASSL's increment for every coordinate that is not
        // far smaller than the largest one, so those columns are unchanged.
        let floor = |block: std::ops::Range<usize>| {
            100.0 * f64::EPSILON * self.y.rows(block.start, block.len()).amax()
        };
        let floors = [floor(0..n), floor(n..2 * n)];
        for j in 0..2 * n {
            let yj = self.y[j];
            let del = sq * yj.abs().max((self.h * self.yp[j]).abs()).max(self.wt[j]);
            let del = del.max(floors[j / n]);
            let del = (yj + del) - yj;
            self.y[j] = yj + del;
            residual(
                model,
                &mut self.data,
                self.t,
                &self.y,
                &self.yp,
                &mut self.delta,
            );
            self.y[j] = yj;
            for i in 0..len {
                self.jac[(i, j)] = (self.delta[i] - self.res0[i]) / del;
            }
        }
        // analytic parts at y: cⱼ I, cⱼ M, and C_q, C_qᵀ in the multiplier columns
        residual(
            model,
            &mut self.data,
            self.t,
            &self.y,
            &self.yp,
            &mut self.delta,
        );
        let cj = self.cj;
        for i in 0..n {
            self.jac[(i, i)] += cj;
            for j in 0..n {
                self.jac[(n + i, n + j)] += cj * self.data.mass_matrix[(i, j)];
            }
        }
        if nc > 0 {
            let jq = &self.data.jacobian;
            for r in 0..nc {
                for i in 0..n {
                    self.jac[(n + i, 2 * n + r)] = jq[(r, i)];
                    self.jac[(i, 2 * n + nc + r)] = jq[(r, i)];
                }
            }
        }
        self.stats.jacobians += 1;
        let lu = self.jac.clone().lu();
        if !lu.is_invertible() {
            self.lu = None;
            return Err(Failure::Singular);
        }
        self.lu = Some(lu);
        Ok(())
    }

    /// Predictor and modified Newton corrector at the current coefficients (DDASTP 300–375).
    fn correct(&mut self) -> Result<(), Failure> {
        let kp1 = self.k + 1;
        loop {
            // predict
            self.y.copy_from(&self.phi[1]);
            self.yp.fill(0.0);
            for j in 2..=kp1 {
                self.y += &self.phi[j];
                self.yp.axpy(self.gamma[j], &self.phi[j], 1.0);
            }
            let pnorm = self.norm(&self.y);
            residual(
                self.model,
                &mut self.data,
                self.t,
                &self.y,
                &self.yp,
                &mut self.delta,
            );
            if self.jcalc == -1 {
                self.res0.copy_from(&self.delta);
                self.jcalc = 0;
                self.cjold = self.cj;
                self.rate_s = 100.0;
                self.build_matrix()?;
                self.delta.copy_from(&self.res0);
            }
            self.e.fill(0.0);
            let mut m = 0;
            let mut oldnrm = 0.0;
            let converged = loop {
                self.delta *= 2.0 / (1.0 + self.cj / self.cjold);
                let Some(lu) = &self.lu else {
                    return Err(Failure::Singular);
                };
                if !lu.solve_mut(&mut self.delta) {
                    return Err(Failure::Singular);
                }
                self.y -= &self.delta;
                self.e -= &self.delta;
                self.yp.axpy(-self.cj, &self.delta, 1.0);
                self.stats.newton_iterations += 1;
                let delnrm = self.norm(&self.delta);
                self.last_increment = delnrm;
                if !delnrm.is_finite() || self.delta.iter().any(|x| !x.is_finite()) {
                    break false;
                }
                if delnrm <= 100.0 * f64::EPSILON * pnorm {
                    break true;
                }
                if m == 0 {
                    oldnrm = delnrm;
                } else {
                    let rate = (delnrm / oldnrm).powf(1.0 / m as f64);
                    if rate > 0.9 {
                        break false;
                    }
                    self.rate_s = rate / (1.0 - rate);
                }
                if self.rate_s * delnrm <= 0.33 {
                    break true;
                }
                m += 1;
                if m >= MAX_NEWTON {
                    break false;
                }
                residual(
                    self.model,
                    &mut self.data,
                    self.t,
                    &self.y,
                    &self.yp,
                    &mut self.delta,
                );
            };
            if converged {
                self.jcalc = 1;
                return Ok(());
            }
            if self.jcalc == 0 {
                return Err(Failure::Newton);
            }
            // the matrix was old: rebuild it and retry the same step
            self.jcalc = -1;
        }
    }

    /// One accepted step (DDASTP), landing exactly on `t_end` when it is reached.
    fn step(&mut self, t_end: f64) -> Result<(), FlexError> {
        if let Some(hmax) = self.settings.max_step {
            self.h = self.h.min(hmax);
        }
        let mut land = false;
        if self.t + 1.0001 * self.h >= t_end {
            self.h = t_end - self.t;
            land = true;
        }
        let hmin = self
            .settings
            .min_step
            .max(4.0 * f64::EPSILON * self.t.abs().max(self.t_end.abs()));
        let (mut nef, mut ncf, mut nsf) = (0usize, 0usize, 0usize);
        loop {
            let (k, h) = (self.k, self.h);
            let kp1 = k + 1;
            if h != self.hold || k != self.kold {
                self.ns = 0;
            }
            self.ns = (self.ns + 1).min(self.kold + 2);
            let nsp1 = self.ns + 1;
            if kp1 >= self.ns {
                self.beta[1] = 1.0;
                self.alpha[1] = 1.0;
                let mut temp1 = h;
                self.gamma[1] = 0.0;
                self.sigma[1] = 1.0;
                for i in 2..=kp1 {
                    let temp2 = self.psi[i - 1];
                    self.psi[i - 1] = temp1;
                    self.beta[i] = self.beta[i - 1] * self.psi[i - 1] / temp2;
                    temp1 = temp2 + h;
                    self.alpha[i] = h / temp1;
                    self.sigma[i] = (i - 1) as f64 * self.sigma[i - 1] * self.alpha[i];
                    self.gamma[i] = self.gamma[i - 1] + self.alpha[i - 1] / h;
                }
                self.psi[kp1] = temp1;
            }
            let (mut alphas, mut alpha0) = (0.0, 0.0);
            for i in 1..=k {
                alphas -= 1.0 / i as f64;
                alpha0 -= self.alpha[i];
            }
            let cjlast = self.cj;
            self.cj = -alphas / h;
            let ck = (self.alpha[kp1] + alphas - alpha0)
                .abs()
                .max(self.alpha[kp1]);
            let ratio = self.cj / self.cjold;
            let lo = (1.0 - CJ_RATE) / (1.0 + CJ_RATE);
            if ratio < lo || ratio > 1.0 / lo {
                self.jcalc = -1;
            }
            if self.cj != cjlast {
                self.rate_s = 100.0;
            }
            if kp1 >= nsp1 {
                for j in nsp1..=kp1 {
                    let b = self.beta[j];
                    self.phi[j] *= b;
                }
            }
            let told = self.t;
            self.t = if land { t_end } else { told + h };

            let outcome = self.correct();
            // error test (DDASTP 400–430)
            let mut knew = k;
            let mut est = 0.0;
            let (mut terk, mut terkm1, mut erkm1) = (0.0, 0.0, 0.0);
            let accepted = match outcome {
                Ok(()) => {
                    let enorm = self.norm(&self.e);
                    let erk = self.sigma[k + 1] * enorm;
                    terk = (k + 1) as f64 * erk;
                    est = erk;
                    if k > 1 {
                        self.delta.copy_from(&self.phi[kp1]);
                        self.delta += &self.e;
                        erkm1 = self.sigma[k] * self.norm(&self.delta);
                        terkm1 = k as f64 * erkm1;
                        let lower = if k > 2 {
                            self.delta += &self.phi[k];
                            let erkm2 = self.sigma[k - 1] * self.norm(&self.delta);
                            let terkm2 = (k - 1) as f64 * erkm2;
                            terkm1.max(terkm2) <= terk
                        } else {
                            terkm1 <= 0.5 * terk
                        };
                        if lower {
                            knew = k - 1;
                            est = erkm1;
                        }
                    }
                    ck * enorm <= 1.0
                }
                Err(_) => false,
            };
            if accepted {
                let n = self.nq;
                let y = self.y.as_slice();
                check_finite(self.model, self.t, &y[..n], &y[n..2 * n])?;
                self.accept(k, knew, est, terk, terkm1, erkm1);
                self.stats.steps += 1;
                self.update_weights();
                return Ok(());
            }
            // failure: restore t, φ, ψ (DDASTP 600–640)
            self.stats.rejected += 1;
            if outcome.is_err() {
                self.jcalc = -1;
            }
            self.iphase = 1;
            self.t = told;
            land = false;
            if kp1 >= nsp1 {
                for j in nsp1..=kp1 {
                    let b = 1.0 / self.beta[j];
                    self.phi[j] *= b;
                }
            }
            for i in 2..=kp1 {
                self.psi[i - 1] = self.psi[i] - h;
            }
            let r = match outcome {
                Err(Failure::Singular) => {
                    nsf += 1;
                    if nsf >= 3 || 0.25 * h < hmin {
                        return Err(FlexError::SingularMatrix {
                            time: told,
                            context: "BDF iteration matrix (GGL index-2 form)",
                        });
                    }
                    0.25
                }
                Err(Failure::Newton) => {
                    ncf += 1;
                    if ncf >= 10 || 0.25 * h < hmin {
                        return Err(FlexError::NewtonFailure {
                            time: told,
                            step: h,
                            failures: ncf,
                            increment: self.last_increment,
                        });
                    }
                    0.25
                }
                Ok(()) => {
                    nef += 1;
                    let r = match nef {
                        1 => {
                            self.k = knew;
                            (0.9 * (2.0 * est + 1e-4).powf(-1.0 / (knew + 1) as f64))
                                .clamp(0.25, 0.9)
                        }
                        2 => {
                            self.k = knew;
                            0.25
                        }
                        _ => {
                            self.k = 1;
                            0.25
                        }
                    };
                    if r * h < hmin {
                        return Err(FlexError::StepSizeUnderflow {
                            time: told,
                            step: r * h,
                            min_step: hmin,
                            residual: self.last_increment,
                        });
                    }
                    r
                }
            };
            self.h = r * h;
            if self.kold == 0 {
                self.psi[1] = self.h;
                self.phi[2] *= r;
            }
        }
    }

    /// Order and step for the next step, and the update of the differences (DDASTP 500–595).
    fn accept(&mut self, k: usize, knew: usize, est: f64, terk: f64, terkm1: f64, erkm1: f64) {
        let kp1 = k + 1;
        let kp2 = k + 2;
        let kdiff = k as isize - self.kold as isize;
        self.kold = k;
        self.hold = self.h;
        let maxord = self.settings.max_order;
        let mut est = est;
        let h = self.h;
        if knew + 1 == k || k == maxord {
            self.iphase = 1;
        }
        if self.iphase == 0 {
            // initial phase: raise the order and double the step
            self.k = kp1;
            self.h = 2.0 * h;
        } else {
            if knew + 1 == k {
                self.k = k - 1;
                est = erkm1;
            } else if !(k == maxord || kp1 >= self.ns || kdiff == 1) {
                self.delta.copy_from(&self.e);
                self.delta -= &self.phi[kp2];
                let erkp1 = self.norm(&self.delta) / (k + 2) as f64;
                let terkp1 = (k + 2) as f64 * erkp1;
                if k == 1 {
                    if terkp1 < 0.5 * terk {
                        self.k = kp1;
                        est = erkp1;
                    }
                } else if terkm1 <= terk.min(terkp1) {
                    self.k = k - 1;
                    est = erkm1;
                } else if terkp1 < terk {
                    self.k = kp1;
                    est = erkp1;
                }
            }
            let r = (2.0 * est + 1e-4).powf(-1.0 / (self.k + 1) as f64);
            if r >= 2.0 {
                self.h = 2.0 * h;
            } else if r <= 1.0 {
                self.h = h * r.clamp(0.5, 0.9);
            }
        }
        // update the differences with the accumulated correction e
        if k < MAX_ORDER.min(maxord) {
            self.phi[kp2].copy_from(&self.e);
        }
        self.phi[kp1] += &self.e;
        for j in (1..kp1).rev() {
            let (lo, hi) = self.phi.split_at_mut(j + 1);
            lo[j] += &hi[0];
        }
    }
}
