//! The De Groote muscles of a [`crate::MuscleSet`] as a structure of arrays, and the
//! four-lane kernels that evaluate them: rigid-tendon fibre states and the compliant-tendon
//! equilibrium solved for four muscles at once.
//!
//! The kernels compute the per-muscle formulas of [`crate::DeGrooteCurves`] and
//! [`Musculotendon`] in the same order, with the exponentials and logarithms of
//! [`crate::lanes`] in place of `std`'s (within 1 ulp of them) and products by cached
//! reciprocals (1/s, d1·d2) in place of two divisions: results agree with the per-muscle
//! functions to a few ulp of each curve value (`tests/batch.rs` bounds them).
//!
//! The equilibrium runs the per-muscle solver's safeguarded Newton iteration in every lane
//! (same start, steps, stopping rule and count of residual evaluations); a lane whose
//! iteration reaches a case the lanes do not handle — the root pushed against the
//! minimum fibre length, a warm start heading to the tendon-slack end, a bracket narrowed to
//! floating-point resolution, the iteration cap, a fibre at its lower bound from the start —
//! is solved again by the per-muscle solver, which also reports its errors. Two groups of
//! lanes iterate side by side, so that the processor overlaps the residual of one with the
//! other's (each round of a group depends on the one before). A group's lanes iterate
//! until the last one stops; on the bench sample that is 5.1 rounds for a mean of 4.5
//! residual evaluations per muscle.

use crate::lanes::{F64s, LANES};
use crate::{
    CurveFamily, DeGrooteCurves, Equilibrium, EquilibriumSettings, EquilibriumStatus, FiberState,
    ForceAffine, MuscleError, Musculotendon,
};

/// De Groote curve constants as the kernels use them (derived from [`DeGrooteCurves`]).
#[derive(Debug, Clone, Copy, PartialEq)]
struct CurveScalars {
    /// (b1, b2, b3, b4) of the three f_L terms.
    active: [[f64; 4]; 3],
    /// 1/s of f_L.
    inv_width_scale: f64,
    /// k_PE/e₀, offset c, 1/(exp(k_PE) − c) and the derivative factor of f_PE.
    passive: [f64; 4],
    /// (d1, d2, d3, d4) of f_V and d1·d2.
    velocity: [f64; 5],
    /// (c1, c2, c3, k_T) of f_T.
    tendon: [f64; 4],
}

impl CurveScalars {
    fn of(c: &DeGrooteCurves) -> Self {
        let (offset, inv_denom, slope) = c.passive_constants();
        let [d1, d2, d3, d4] = c.velocity_coefficients;
        let [c1, c2, c3] = c.tendon_coefficients;
        Self {
            active: c.active_coefficients,
            inv_width_scale: 1.0 / c.active_force_width_scale,
            passive: [
                c.passive_shape / c.passive_strain_at_one_norm_force,
                offset,
                inv_denom,
                slope,
            ],
            velocity: [d1, d2, d3, d4, d1 * d2],
            tendon: [c1, c2, c3, c.tendon_stiffness],
        }
    }
}

/// [`CurveScalars`] of four lanes.
#[derive(Clone, Copy)]
pub(crate) struct CurveLanes {
    active: [[F64s; 4]; 3],
    inv_width_scale: F64s,
    passive: [F64s; 4],
    velocity: [F64s; 5],
    tendon: [F64s; 4],
}

impl CurveLanes {
    /// The lanes of four muscles' constants.
    fn of(lanes: [&CurveScalars; LANES]) -> Self {
        let pick = |f: &dyn Fn(&CurveScalars) -> f64| F64s(lanes.map(f));
        Self {
            active: std::array::from_fn(|i| std::array::from_fn(|k| pick(&|c| c.active[i][k]))),
            inv_width_scale: pick(&|c| c.inv_width_scale),
            passive: std::array::from_fn(|k| pick(&|c| c.passive[k])),
            velocity: std::array::from_fn(|k| pick(&|c| c.velocity[k])),
            tendon: std::array::from_fn(|k| pick(&|c| c.tendon[k])),
        }
    }

    /// f_L(l̃) and df_L/dl̃.
    #[inline(always)]
    fn active(&self, norm_fiber_length: F64s) -> (F64s, F64s) {
        let one = F64s::splat(1.0);
        let x = (norm_fiber_length - one) * self.inv_width_scale + one;
        let mut f = F64s::splat(0.0);
        let mut df = F64s::splat(0.0);
        for [b1, b2, b3, b4] in self.active {
            let inv_w = one / (b3 + b4 * x);
            let z = (x - b2) * inv_w;
            let g = b1 * (F64s::splat(-0.5) * z * z).exp();
            f = f + g;
            df = df - g * z * (b3 + b2 * b4) * inv_w * inv_w;
        }
        (f, df * self.inv_width_scale)
    }

    /// f_PE(l̃) and df_PE/dl̃.
    #[inline(always)]
    fn passive(&self, norm_fiber_length: F64s) -> (F64s, F64s) {
        let [rate, offset, inv_denom, slope] = self.passive;
        let e = (rate * (norm_fiber_length - F64s::splat(1.0))).exp();
        ((e - offset) * inv_denom, slope * e)
    }

    /// f_V(ṽ) and df_V/dṽ.
    #[inline(always)]
    fn velocity(&self, norm_fiber_velocity: F64s) -> (F64s, F64s) {
        let [d1, d2, d3, d4, d1d2] = self.velocity;
        let t = d2 * norm_fiber_velocity + d3;
        let root = (t * t + F64s::splat(1.0)).sqrt();
        (d1 * (t + root).ln() + d4, d1d2 / root)
    }

    /// f_T(l̃ᵀ) and df_T/dl̃ᵀ.
    #[inline(always)]
    fn tendon(&self, norm_tendon_length: F64s) -> (F64s, F64s) {
        let [c1, c2, c3, k] = self.tendon;
        let e = c1 * (k * (norm_tendon_length - c2)).exp();
        (e - c3, k * e)
    }

    /// Normalised tendon length at tendon force `norm_force` (clamped at 0), the inverse of
    /// f_T: the cold start's first guess ([`CurveFamily::tendon_length_guess`]).
    #[inline(always)]
    fn tendon_length_guess(&self, norm_force: F64s) -> F64s {
        let [c1, c2, c3, k] = self.tendon;
        let f = norm_force.map(|f| f.max(0.0));
        ((f + c3) / c1).ln() / k + c2
    }
}

/// Fibre state of four lanes (the fields of [`FiberState`]).
#[derive(Clone, Copy)]
pub(crate) struct FiberLanes {
    fiber_length: F64s,
    norm_fiber_length: F64s,
    cos_pennation: F64s,
    norm_fiber_velocity: F64s,
    active_force_length: F64s,
    force_velocity: F64s,
    passive_force: F64s,
}

impl FiberLanes {
    fn lane(&self, j: usize) -> FiberState {
        FiberState {
            fiber_length: self.fiber_length.0[j],
            norm_fiber_length: self.norm_fiber_length.0[j],
            cos_pennation: self.cos_pennation.0[j],
            norm_fiber_velocity: self.norm_fiber_velocity.0[j],
            active_force_length: self.active_force_length.0[j],
            force_velocity: self.force_velocity.0[j],
            passive_force: self.passive_force.0[j],
        }
    }
}

/// Equilibrium residual of four lanes (as the per-muscle solver's).
#[derive(Clone, Copy)]
struct ResidualLanes {
    r: F64s,
    dr: F64s,
    ft: F64s,
    dft: F64s,
    fiber: FiberLanes,
}

/// Per-muscle parameters of four lanes.
#[derive(Clone, Copy)]
struct ParameterLanes {
    max_isometric_force: F64s,
    inv_optimal_fiber_length: F64s,
    fiber_width_squared: F64s,
    inv_max_fiber_speed: F64s,
    tendon_slack_length: F64s,
    inv_tendon_slack_length: F64s,
    fiber_damping: F64s,
    min_fiber_length_along: F64s,
}

/// A group of [`LANES`] lanes.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Group {
    /// Muscle index of each lane (padding lanes repeat the last muscle).
    muscles: [usize; LANES],
    /// Lanes that are muscles, not padding (1..=LANES).
    count: usize,
    /// The first muscle if the lanes are consecutive muscles (contiguous loads).
    first: Option<usize>,
    /// Palette entry of the lanes' curves, if they share one.
    shared_curves: Option<usize>,
}

/// The per-muscle inputs of a batch call (indexed like the set's muscles): musculotendon
/// lengths (m) and speeds (m/s), and activations (1 where `None`: maximum tensions, affine
/// maps).
#[derive(Clone, Copy)]
pub(crate) struct Inputs<'a> {
    pub(crate) lengths: &'a [f64],
    pub(crate) speeds: &'a [f64],
    pub(crate) activations: Option<&'a [f64]>,
}

/// Lane inputs (musculotendon lengths, speeds, activations) of one group.
#[derive(Clone, Copy)]
pub(crate) struct StateLanes {
    lengths: F64s,
    speeds: F64s,
    activations: F64s,
}

/// The De Groote muscles of a set, column by column, in groups of [`LANES`] (the last group
/// padded by repeating its last muscle).
#[derive(Debug, Clone, Default, PartialEq)]
pub(crate) struct DeGrooteColumns {
    groups: Vec<Group>,
    /// Distinct curve constants, and the entry of each lane.
    palette: Vec<CurveScalars>,
    curve: Vec<usize>,
    max_isometric_force: Vec<f64>,
    inv_optimal_fiber_length: Vec<f64>,
    fiber_width_squared: Vec<f64>,
    inv_max_fiber_speed: Vec<f64>,
    tendon_slack_length: Vec<f64>,
    inv_tendon_slack_length: Vec<f64>,
    fiber_damping: Vec<f64>,
    min_fiber_length_along: Vec<f64>,
}

impl DeGrooteColumns {
    /// The columns of the De Groote muscles of `muscles` (in index order).
    pub(crate) fn of(muscles: &[Musculotendon]) -> Self {
        let degroote: Vec<(usize, &DeGrooteCurves)> = muscles
            .iter()
            .enumerate()
            .filter_map(|(i, m)| match m.curves() {
                CurveFamily::DeGroote(c) => Some((i, c)),
                _ => None,
            })
            .collect();
        let mut columns = Self::default();
        for chunk in degroote.chunks(LANES) {
            let count = chunk.len();
            let muscles_of_group: [usize; LANES] =
                std::array::from_fn(|j| chunk[j.min(count - 1)].0);
            let mut entries = [0; LANES];
            for (j, entry) in entries.iter_mut().enumerate() {
                let (i, curves) = chunk[j.min(count - 1)];
                let scalars = CurveScalars::of(curves);
                *entry = columns
                    .palette
                    .iter()
                    .position(|p| *p == scalars)
                    .unwrap_or_else(|| {
                        columns.palette.push(scalars);
                        columns.palette.len() - 1
                    });
                let m = &muscles[i];
                let p = m.parameters();
                columns.curve.push(*entry);
                columns.max_isometric_force.push(p.max_isometric_force);
                columns
                    .inv_optimal_fiber_length
                    .push(m.inv_optimal_fiber_length());
                columns.fiber_width_squared.push(m.fiber_width_squared());
                columns.inv_max_fiber_speed.push(m.inv_max_fiber_speed());
                columns.tendon_slack_length.push(p.tendon_slack_length);
                columns
                    .inv_tendon_slack_length
                    .push(m.inv_tendon_slack_length());
                columns.fiber_damping.push(m.fiber_damping());
                columns
                    .min_fiber_length_along
                    .push(m.minimum_fiber_length_along());
            }
            let first = muscles_of_group[0];
            let consecutive =
                count == LANES && (0..LANES).all(|j| muscles_of_group[j] == first + j);
            columns.groups.push(Group {
                muscles: muscles_of_group,
                count,
                first: consecutive.then_some(first),
                shared_curves: entries
                    .iter()
                    .all(|&e| e == entries[0])
                    .then_some(entries[0]),
            });
        }
        columns
    }

    /// Whether the set has no De Groote muscle.
    pub(crate) fn is_empty(&self) -> bool {
        self.groups.is_empty()
    }

    /// Lanes of `column` for group `g`.
    #[inline(always)]
    fn lanes(column: &[f64], g: usize) -> F64s {
        F64s::load(column, g * LANES)
    }

    #[inline(always)]
    fn parameters(&self, g: usize) -> ParameterLanes {
        ParameterLanes {
            max_isometric_force: Self::lanes(&self.max_isometric_force, g),
            inv_optimal_fiber_length: Self::lanes(&self.inv_optimal_fiber_length, g),
            fiber_width_squared: Self::lanes(&self.fiber_width_squared, g),
            inv_max_fiber_speed: Self::lanes(&self.inv_max_fiber_speed, g),
            tendon_slack_length: Self::lanes(&self.tendon_slack_length, g),
            inv_tendon_slack_length: Self::lanes(&self.inv_tendon_slack_length, g),
            fiber_damping: Self::lanes(&self.fiber_damping, g),
            min_fiber_length_along: Self::lanes(&self.min_fiber_length_along, g),
        }
    }

    /// Sets `lanes` to the curve lanes of group `g`; `entry` is the palette entry they hold
    /// (None: mixed), so that a run of groups sharing one entry builds them once.
    #[inline(always)]
    fn load_curves(&self, g: usize, lanes: &mut CurveLanes, entry: &mut Option<usize>) {
        let shared = self.groups[g].shared_curves;
        if shared.is_none() || shared != *entry {
            *lanes = CurveLanes::of(std::array::from_fn(|j| {
                &self.palette[self.curve[g * LANES + j]]
            }));
            *entry = shared;
        }
    }

    /// A starting value for [`Self::load_curves`] (no entry loaded).
    fn first_curves() -> (CurveLanes, Option<usize>) {
        let placeholder = CurveScalars::of(&DeGrooteCurves::default());
        (CurveLanes::of([&placeholder; LANES]), None)
    }

    /// Lanes of the per-muscle slice `values` for group `g`.
    #[inline(always)]
    fn inputs(&self, values: &[f64], g: usize) -> F64s {
        let group = &self.groups[g];
        match group.first {
            Some(first) => F64s::load(values, first),
            None => F64s::gather(values, &group.muscles),
        }
    }

    #[inline(always)]
    fn states(&self, g: usize, inputs: Inputs<'_>) -> StateLanes {
        StateLanes {
            lengths: self.inputs(inputs.lengths, g),
            speeds: self.inputs(inputs.speeds, g),
            activations: inputs
                .activations
                .map_or(F64s::splat(1.0), |a| self.inputs(a, g)),
        }
    }

    /// Rigid-tendon fibre states of group `g` ([`Musculotendon::rigid_tendon_state`]).
    #[inline(always)]
    fn rigid_fiber(p: &ParameterLanes, c: &CurveLanes, s: &StateLanes) -> FiberLanes {
        Self::fiber(p, c, s.lengths - p.tendon_slack_length, s.speeds).0
    }

    /// Fibre state at fibre length along the tendon `along`, with df_L/dl̃, df_V/dṽ and
    /// df_PE/dl̃ (the per-muscle `fiber_state_along` / `residual_with`).
    #[inline(always)]
    fn fiber(
        p: &ParameterLanes,
        c: &CurveLanes,
        along: F64s,
        speeds: F64s,
    ) -> (FiberLanes, [F64s; 4]) {
        let lm = (along * along + p.fiber_width_squared).sqrt();
        let inv_lm = F64s::splat(1.0) / lm;
        // a division, not x·(1/lᴹ): cos α is exactly 1 without pennation
        let cos = along / lm;
        let lnorm = lm * p.inv_optimal_fiber_length;
        let vscale = speeds * p.inv_max_fiber_speed;
        let vnorm = vscale * cos;
        let (fl, dfl) = c.active(lnorm);
        let (fv, dfv) = c.velocity(vnorm);
        let (fpe, dfpe) = c.passive(lnorm);
        (
            FiberLanes {
                fiber_length: lm,
                norm_fiber_length: lnorm,
                cos_pennation: cos,
                norm_fiber_velocity: vnorm,
                active_force_length: fl,
                force_velocity: fv,
                passive_force: fpe,
            },
            [dfl, dfv, dfpe, inv_lm],
        )
    }

    /// Equilibrium residual at fibre length along the tendon `x` (per-muscle
    /// `residual_with`).
    #[inline(always)]
    fn residual(p: &ParameterLanes, c: &CurveLanes, s: &StateLanes, x: F64s) -> ResidualLanes {
        let (fiber, [dfl, dfv, dfpe, inv_lm]) = Self::fiber(p, c, x, s.speeds);
        let a = s.activations;
        let (ft, dft) = c.tendon((s.lengths - x) * p.inv_tendon_slack_length);
        let (fl, fv, fpe) = (
            fiber.active_force_length,
            fiber.force_velocity,
            fiber.passive_force,
        );
        let (cos, vnorm) = (fiber.cos_pennation, fiber.norm_fiber_velocity);
        let vscale = s.speeds * p.inv_max_fiber_speed;
        let beta = p.fiber_damping;
        let fm = a * fl * fv + fpe + beta * vnorm;
        let dcos = p.fiber_width_squared * inv_lm * inv_lm * inv_lm;
        let dfm = (a * dfl * fv + dfpe) * cos * p.inv_optimal_fiber_length
            + (a * fl * dfv + beta) * vscale * dcos;
        ResidualLanes {
            r: fm * cos - ft,
            dr: dfm * cos + fm * dcos + dft * p.inv_tendon_slack_length,
            ft,
            dft,
            fiber,
        }
    }

    /// Rigid-tendon forces F₀·(a·f_L·f_V + f_PE + β·ṽ)·cos α (N) of the De Groote muscles
    /// (states already validated; activation 1 if `activations` is None: maximum tensions).
    #[inline(always)]
    pub(crate) fn rigid_tendon_forces(&self, inputs: Inputs<'_>, forces: &mut [f64]) {
        let (mut c, mut entry) = Self::first_curves();
        for (g, group) in self.groups.iter().enumerate() {
            let p = self.parameters(g);
            self.load_curves(g, &mut c, &mut entry);
            let s = self.states(g, inputs);
            let f = Self::rigid_fiber(&p, &c, &s);
            let force = p.max_isometric_force
                * (s.activations * f.active_force_length * f.force_velocity
                    + f.passive_force
                    + p.fiber_damping * f.norm_fiber_velocity)
                * f.cos_pennation;
            scatter(group, force, forces);
        }
    }

    /// Affine maps a ↦ F of the De Groote muscles (states already validated).
    #[inline(always)]
    pub(crate) fn force_affines(&self, inputs: Inputs<'_>, maps: &mut [ForceAffine]) {
        let (mut c, mut entry) = Self::first_curves();
        for (g, group) in self.groups.iter().enumerate() {
            let p = self.parameters(g);
            self.load_curves(g, &mut c, &mut entry);
            let s = self.states(g, inputs);
            let f = Self::rigid_fiber(&p, &c, &s);
            let gain =
                p.max_isometric_force * f.active_force_length * f.force_velocity * f.cos_pennation;
            let bias = p.max_isometric_force
                * (f.passive_force + p.fiber_damping * f.norm_fiber_velocity)
                * f.cos_pennation;
            for j in 0..group.count {
                maps[group.muscles[j]] = ForceAffine {
                    gain: gain.0[j],
                    bias: bias.0[j],
                };
            }
        }
    }

    /// Compliant-tendon equilibria of the De Groote muscles (states already validated),
    /// warm-started from `states` if `warm`. Returns the error of the first muscle (lowest
    /// index) whose per-muscle fallback fails.
    #[inline(always)]
    pub(crate) fn equilibria(
        &self,
        muscles: &[Musculotendon],
        inputs: Inputs<'_>,
        settings: &EquilibriumSettings,
        warm: bool,
        states: &mut [Equilibrium],
    ) -> Option<(usize, MuscleError)> {
        let mut first_error: Option<(usize, MuscleError)> = None;
        let (mut c0, mut entry0) = Self::first_curves();
        let (mut c1, mut entry1) = Self::first_curves();
        // two groups at a time: their rounds are independent, so the processor overlaps
        // one group's residual with the other's (each round depends on the one before)
        for g in (0..self.groups.len()).step_by(2) {
            // the last group of an odd count runs with an idle copy of itself
            let (g1, idle) = if g + 1 < self.groups.len() {
                (g + 1, false)
            } else {
                (g, true)
            };
            self.load_curves(g, &mut c0, &mut entry0);
            self.load_curves(g1, &mut c1, &mut entry1);
            let mut a = GroupSolve::new(
                &self.groups[g],
                self.parameters(g),
                &c0,
                self.states(g, inputs),
                warm,
                false,
                states,
            );
            let mut b = GroupSolve::new(
                &self.groups[g1],
                self.parameters(g1),
                &c1,
                self.states(g1, inputs),
                warm,
                idle,
                states,
            );
            while a.active() || b.active() {
                let (ra, rb) = (a.residual(), b.residual());
                a.advance(&ra, settings, states);
                b.advance(&rb, settings, states);
            }
            for i in a.fallbacks().chain(b.fallbacks()) {
                let m = &muscles[i];
                let (l, v) = (inputs.lengths[i], inputs.speeds[i]);
                let act = inputs.activations.map_or(1.0, |a| a[i]);
                let solved = if warm {
                    m.equilibrium_from(l, v, act, warm_guess(m, l, &states[i]), settings)
                } else {
                    m.equilibrium_with(l, v, act, settings)
                };
                match solved {
                    Ok(eq) => states[i] = eq,
                    Err(e) => {
                        if first_error.as_ref().is_none_or(|(k, _)| i < *k) {
                            first_error = Some((i, e));
                        }
                    }
                }
            }
        }
        first_error
    }
}

/// The fibre length guess of a warm start from a previous solution (0: cold start): the
/// previous tendon length kept, the change of musculotendon length given to the fibre.
pub(crate) fn warm_guess(
    m: &Musculotendon,
    musculotendon_length: f64,
    previous: &Equilibrium,
) -> f64 {
    if previous.tendon_length > 0.0 {
        (musculotendon_length - previous.tendon_length).hypot(m.fiber_width())
    } else {
        0.0
    }
}

/// Writes the real lanes of `values` to their muscles' entries of `out`.
#[inline(always)]
fn scatter(group: &Group, values: F64s, out: &mut [f64]) {
    match group.first {
        Some(first) => out[first..first + LANES].copy_from_slice(&values.0),
        None => {
            for j in 0..group.count {
                out[group.muscles[j]] = values.0[j];
            }
        }
    }
}

/// Where a lane of the equilibrium solve stands.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Stage {
    /// Cold start: the residual at the tendon-slack end is being evaluated.
    Slack,
    /// The residual at the iterate is being evaluated.
    Newton,
    /// Solved and written.
    Done,
    /// Left to the per-muscle solver.
    Fallback,
}

/// One safeguarded Newton step of every lane from the residual at `x` (the per-muscle
/// `solve_equilibrium` loop body, as lane vectors): the bracket narrowed by the residual's
/// sign, the Newton iterate, and the next iterate — Newton's if it stays inside the bracket
/// and is at most half the step before it, the bracket's midpoint otherwise.
#[derive(Clone, Copy)]
struct NewtonStep {
    lo: F64s,
    hi: F64s,
    newton: F64s,
    next: F64s,
    previous_step: F64s,
    /// tol·max(1, f_T): converged where |r| is at most this.
    limit: F64s,
}

#[inline(always)]
fn newton_step(
    res: &ResidualLanes,
    x: F64s,
    lo: F64s,
    hi: F64s,
    previous_step: F64s,
    tol: f64,
) -> NewtonStep {
    let limit = F64s::splat(tol) * res.ft.map(|f| f.max(1.0));
    let lo = lo.where_below(res.r, 0.0, x);
    let hi = x.where_below(res.r, 0.0, hi);
    let step = res.r / res.dr;
    let newton = x - step;
    let bisection = F64s::splat(0.5) * (lo + hi);
    let mut next = bisection;
    for j in 0..LANES {
        if newton.0[j] > lo.0[j]
            && newton.0[j] < hi.0[j]
            && 2.0 * step.0[j].abs() <= previous_step.0[j].abs()
        {
            next.0[j] = newton.0[j];
        }
    }
    NewtonStep {
        lo,
        hi,
        newton,
        next,
        previous_step: next - x,
        limit,
    }
}

/// The equilibrium solve of one group in progress (the per-muscle `solve_equilibrium`, lane
/// by lane): lanes it solves are written to the states, the others left to the per-muscle
/// solver ([`Stage::Fallback`]).
struct GroupSolve<'a> {
    group: &'a Group,
    p: ParameterLanes,
    c: &'a CurveLanes,
    s: StateLanes,
    x_min: F64s,
    x_slack: F64s,
    stage: [Stage; LANES],
    /// Current iterate, bracket and last step.
    x: F64s,
    lo: F64s,
    hi: F64s,
    previous_step: F64s,
    /// Residual evaluations so far, counted as the per-muscle solver does.
    iteration: [usize; LANES],
    /// Whether the tendon-slack end has been evaluated (a cold start begins there).
    upper_checked: [bool; LANES],
}

impl<'a> GroupSolve<'a> {
    /// The start of every lane: a warm start at the previous tendon length (if given and
    /// feasible), otherwise a cold start at the tendon-slack end; `idle` marks every lane
    /// done (a placeholder partner of the last group).
    #[inline(always)]
    fn new(
        group: &'a Group,
        p: ParameterLanes,
        c: &'a CurveLanes,
        s: StateLanes,
        warm: bool,
        idle: bool,
        states: &[Equilibrium],
    ) -> Self {
        let x_min = p.min_fiber_length_along;
        let x_slack = s.lengths - p.tendon_slack_length;
        let mut solve = Self {
            group,
            p,
            c,
            s,
            x_min,
            x_slack,
            stage: [if idle { Stage::Done } else { Stage::Slack }; LANES],
            x: x_slack,
            lo: x_min,
            hi: x_slack,
            previous_step: x_slack - x_min,
            iteration: [1; LANES],
            upper_checked: [true; LANES],
        };
        for j in 0..LANES {
            if idle {
                break;
            }
            if x_slack.0[j] <= x_min.0[j] {
                // fibre at its lower bound whatever the forces
                solve.stage[j] = Stage::Fallback;
                continue;
            }
            if warm {
                let previous = states[group.muscles[j]].tendon_length;
                let guess = s.lengths.0[j] - previous;
                if previous > 0.0 && guess > x_min.0[j] && guess < x_slack.0[j] {
                    solve.x.0[j] = guess;
                    solve.stage[j] = Stage::Newton;
                    solve.upper_checked[j] = false;
                }
            }
        }
        solve
    }

    /// Whether a lane still iterates.
    #[inline(always)]
    fn active(&self) -> bool {
        self.stage
            .iter()
            .any(|&st| matches!(st, Stage::Slack | Stage::Newton))
    }

    /// The residual at the current iterates.
    #[inline(always)]
    fn residual(&self) -> ResidualLanes {
        DeGrooteColumns::residual(&self.p, self.c, &self.s, self.x)
    }

    /// Writes lane `j`'s solution at the current iterate (padding lanes are not written).
    #[inline(always)]
    fn finish(
        &mut self,
        states: &mut [Equilibrium],
        res: &ResidualLanes,
        j: usize,
        status: EquilibriumStatus,
        iterations: usize,
    ) {
        self.stage[j] = Stage::Done;
        if j < self.group.count {
            let f0 = self.p.max_isometric_force.0[j];
            states[self.group.muscles[j]] = Equilibrium {
                status,
                fiber: res.fiber.lane(j),
                tendon_length: self.s.lengths.0[j] - self.x.0[j],
                tendon_force: f0 * res.ft.0[j],
                fiber_force_along_tendon: f0 * (res.r.0[j] + res.ft.0[j]),
                residual: res.r.0[j],
                iterations,
            };
        }
    }

    /// One round: every iterating lane takes the residual at its iterate and stops
    /// (solved, or left to the per-muscle solver) or moves to its next iterate.
    #[inline(always)]
    fn advance(
        &mut self,
        res: &ResidualLanes,
        settings: &EquilibriumSettings,
        states: &mut [Equilibrium],
    ) {
        use EquilibriumStatus::{Converged, TendonSlack};
        let tol = settings.force_tolerance;
        let first_guess = if self.stage.contains(&Stage::Slack) {
            cold_first_guess(&self.p, self.c, &self.s, res, self.x_min, self.x_slack)
        } else {
            self.x
        };
        let step = newton_step(res, self.x, self.lo, self.hi, self.previous_step, tol);
        for j in 0..LANES {
            let r = res.r.0[j];
            match self.stage[j] {
                Stage::Slack => {
                    // tendon at slack length: r > 0 unless the fibre cannot pull
                    if r <= 0.0 {
                        self.finish(states, res, j, TendonSlack, 1);
                    } else if r <= tol {
                        self.finish(states, res, j, Converged, 1);
                    } else {
                        self.x.0[j] = first_guess.0[j];
                        self.iteration[j] = 2;
                        self.stage[j] = Stage::Newton;
                    }
                }
                Stage::Newton => {
                    if self.iteration[j] > settings.max_iterations {
                        self.stage[j] = Stage::Fallback;
                    } else if r.abs() <= step.limit.0[j] {
                        self.finish(states, res, j, Converged, self.iteration[j]);
                    } else {
                        let (lo, hi, newton) = (step.lo.0[j], step.hi.0[j], step.newton.0[j]);
                        // (a NaN Newton iterate also heads to the bracket ends)
                        let toward_lower =
                            lo == self.x_min.0[j] && (newton <= lo || newton.is_nan());
                        let toward_slack = !self.upper_checked[j]
                            && hi == self.x_slack.0[j]
                            && (newton >= hi || newton.is_nan());
                        let exhausted = hi - lo <= 4.0 * f64::EPSILON * hi.abs();
                        if toward_lower || toward_slack || exhausted {
                            self.stage[j] = Stage::Fallback;
                        } else {
                            self.lo.0[j] = lo;
                            self.hi.0[j] = hi;
                            self.x.0[j] = step.next.0[j];
                            self.previous_step.0[j] = step.previous_step.0[j];
                            self.iteration[j] += 1;
                        }
                    }
                }
                Stage::Done | Stage::Fallback => {}
            }
        }
    }

    /// The muscle indices of the real lanes left to the per-muscle solver.
    #[inline(always)]
    fn fallbacks(&self) -> impl Iterator<Item = usize> + '_ {
        (0..self.group.count)
            .filter(|&j| self.stage[j] == Stage::Fallback)
            .map(|j| self.group.muscles[j])
    }
}

/// The cold start's first iterate from the residual at the tendon-slack end (per-muscle
/// `solve_equilibrium`): the tendon stretched to carry the rigid-tendon fibre force, refined
/// by one Newton step on the fibre force linearised at the slack length against the exact
/// tendon curve; the bracket's midpoint if the guess leaves the bracket.
#[inline(always)]
fn cold_first_guess(
    p: &ParameterLanes,
    c: &CurveLanes,
    s: &StateLanes,
    at_slack: &ResidualLanes,
    x_min: F64s,
    x_slack: F64s,
) -> F64s {
    let rigid_force = at_slack.r + at_slack.ft;
    let x = s.lengths - p.tendon_slack_length * c.tendon_length_guess(rigid_force);
    let fiber_stiffness = at_slack.dr - at_slack.dft * p.inv_tendon_slack_length;
    let (ft, dft) = c.tendon((s.lengths - x) * p.inv_tendon_slack_length);
    let phi = rigid_force + fiber_stiffness * (x - x_slack) - ft;
    let dphi = fiber_stiffness + dft * p.inv_tendon_slack_length;
    let refined = x - phi / dphi;
    let mut first = F64s::splat(0.0);
    for j in 0..LANES {
        let (lo, hi) = (x_min.0[j], x_slack.0[j]);
        first.0[j] = if !(x.0[j] > lo && x.0[j] < hi) {
            0.5 * (lo + hi)
        } else if dphi.0[j] > 0.0 && refined.0[j] > lo && refined.0[j] < hi {
            refined.0[j]
        } else {
            x.0[j]
        };
    }
    first
}
