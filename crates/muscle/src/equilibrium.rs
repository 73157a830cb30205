//! Compliant-tendon equilibrium: the fibre length at which fibre force along the tendon
//! equals tendon force, for a given musculotendon length, lengthening speed and activation.
//!
//! Unknown: the fibre length along the tendon x = lᴹ cos α, so that lᵀ = l_MT − x,
//! lᴹ = √(x² + h²). Velocity: the tendon is taken as stationary (ḟ_T = 0, as OpenSim's
//! `DeGrooteFregly2016Muscle::computeInitialFiberEquilibrium`), so vᴹ = v_MT·cos α.
//! Residual, in units of F₀:
//!
//! r(x) = (a·f_L(l̃)·f_V(ṽ) + f_PE(l̃) + β·ṽ)·cos α − f_T(l̃ᵀ).
//!
//! It is solved by Newton's method safeguarded by bisection on the bracket
//! [x_min, l_MT − lₛᵀ] (fibre at its minimum length … tendon at slack length).

use crate::curves::with_kernel;
use crate::{FiberState, HillCurves, MuscleError, Musculotendon};

/// How the equilibrium ended.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EquilibriumStatus {
    /// |r| ≤ tolerance·max(1, f_T) at an interior fibre length, or — only at extreme forces —
    /// the root bracketed to floating-point resolution in fibre length. (The status of
    /// [`Equilibrium::default`].)
    #[default]
    Converged,
    /// The fibre cannot pull with the tendon at its slack length (e.g. zero activation and a
    /// short fibre): the tendon is slack, lᵀ = lₛᵀ, and the tendon force is f_T(1)·F₀
    /// (0 for the OpenSim curves).
    TendonSlack,
    /// Even at its minimum length (pennation limit) the fibre pulls harder than the tendon
    /// at that length: the fibre is clamped at its minimum length, as OpenSim's
    /// `Warning_FiberAtLowerBound`.
    FiberAtLowerBound,
}

/// Solver settings of [`Musculotendon::equilibrium_with`].
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EquilibriumSettings {
    /// Tolerance on |r| in units of F₀, relative to f_T where the tendon force exceeds F₀:
    /// converged when |r| ≤ tolerance·max(1, f_T). Default: 1e-10.
    pub force_tolerance: f64,
    /// Cap on residual evaluations (each one Newton or bisection step). Default: 100.
    pub max_iterations: usize,
}

impl Default for EquilibriumSettings {
    fn default() -> Self {
        Self {
            force_tolerance: 1e-10,
            max_iterations: 100,
        }
    }
}

/// The equilibrium state of a compliant-tendon muscle.
///
/// [`Default`] (all lengths and forces zero) is a placeholder for output buffers; as a warm
/// start ([`crate::MuscleSet::equilibria_from`]) its zero fibre length means a cold start.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Equilibrium {
    /// How the solve ended.
    pub status: EquilibriumStatus,
    /// Fibre kinematics and curve values at the solution.
    pub fiber: FiberState,
    /// Tendon length lᵀ (m).
    pub tendon_length: f64,
    /// Tendon force F₀·f_T(l̃ᵀ) (N).
    pub tendon_force: f64,
    /// Fibre force along the tendon F₀·(a f_L f_V + f_PE + βṽ)·cos α (N).
    pub fiber_force_along_tendon: f64,
    /// Final residual r in units of F₀.
    pub residual: f64,
    /// Residual evaluations used, the checks of the bracket ends (tendon at slack length,
    /// fibre at its minimum length) included.
    pub iterations: usize,
}

/// Residual r(x) (units of F₀) and dr/dx (1/m).
struct Residual {
    r: f64,
    dr: f64,
    /// Fibre state at x (reused for the result).
    fiber: FiberState,
    /// f_T(l̃ᵀ).
    ft: f64,
    /// df_T/dl̃ᵀ.
    dft: f64,
}

impl Musculotendon {
    /// Equilibrium residual r(x) (units of F₀) and its derivative dr/dx (1/m) at fibre length
    /// along the tendon `x` (m); see the module documentation. No validation.
    ///
    /// ```
    /// use muscle::{CurveFamily, MuscleParameters, Musculotendon};
    /// let m = Musculotendon::new("m", MuscleParameters::default(), CurveFamily::default())?;
    /// // fibre at optimal length, tendon at slack: r = a + f_PE(1) − f_T(1) = 0.5 + 0.0182288…
    /// let (r, _) = m.equilibrium_residual(0.1, 0.3, 0.0, 0.5);
    /// assert!((r - 0.518_228_8).abs() < 1e-6);
    /// # Ok::<(), muscle::MuscleError>(())
    /// ```
    #[must_use]
    pub fn equilibrium_residual(
        &self,
        x: f64,
        musculotendon_length: f64,
        musculotendon_speed: f64,
        activation: f64,
    ) -> (f64, f64) {
        let r = self.residual(x, musculotendon_length, musculotendon_speed, activation);
        (r.r, r.dr)
    }

    #[inline]
    fn residual(&self, x: f64, lmt: f64, vmt: f64, a: f64) -> Residual {
        with_kernel!(self.kernel(), k => self.residual_with(&k, x, lmt, vmt, a))
    }

    /// [`Musculotendon::residual`] with the family's kernel.
    #[inline]
    fn residual_with<K: HillCurves>(
        &self,
        curves: &K,
        x: f64,
        lmt: f64,
        vmt: f64,
        a: f64,
    ) -> Residual {
        let h2 = self.fiber_width_squared();
        let inv_l0 = self.inv_optimal_fiber_length();
        let inv_lsl = self.inv_tendon_slack_length();
        let lm = (x * x + h2).sqrt();
        let inv_lm = 1.0 / lm;
        // a division, not x·(1/lᴹ): cos α is then exactly 1 without pennation
        let cos = x / lm;
        let lnorm = lm * inv_l0;
        let vscale = vmt * self.inv_max_fiber_speed();
        let vnorm = vscale * cos;
        let (fl, dfl) = curves.active_force_length_and_derivative(lnorm);
        let (fv, dfv) = curves.force_velocity_and_derivative(vnorm, a);
        let (fpe, dfpe) = curves.passive_force_length_and_derivative(lnorm);
        let (ft, dft) = curves.tendon_force_length_and_derivative((lmt - x) * inv_lsl);
        let beta = self.fiber_damping();
        let fm = a * fl * fv + fpe + beta * vnorm;
        // chain rule through l̃(x), cos α(x) and ṽ(x)
        let dcos = h2 * inv_lm * inv_lm * inv_lm;
        let dfm = (a * dfl * fv + dfpe) * cos * inv_l0 + (a * fl * dfv + beta) * vscale * dcos;
        Residual {
            r: fm * cos - ft,
            dr: dfm * cos + fm * dcos + dft * inv_lsl,
            fiber: FiberState {
                fiber_length: lm,
                norm_fiber_length: lnorm,
                cos_pennation: cos,
                norm_fiber_velocity: vnorm,
                active_force_length: fl,
                force_velocity: fv,
                passive_force: fpe,
            },
            ft,
            dft,
        }
    }

    /// Compliant-tendon equilibrium with default [`EquilibriumSettings`].
    ///
    /// # Arguments
    /// * `musculotendon_length` — l_MT (m), must exceed lₛᵀ;
    /// * `musculotendon_speed` — l̇_MT (m/s), positive when lengthening;
    /// * `activation` — a ∈ [0, 1] (no minimum is imposed here; zero is allowed).
    ///
    /// # Errors
    /// [`MuscleError::NonFinite`] / [`MuscleError::OutOfRange`] for bad states,
    /// [`MuscleError::TendonSlackTooLong`] if lₛᵀ ≥ l_MT, [`MuscleError::NoConvergence`]
    /// (with the residual) if the iteration cap is hit.
    ///
    /// ```
    /// use muscle::{CurveFamily, EquilibriumStatus, MuscleParameters, Musculotendon};
    /// let m = Musculotendon::new("m", MuscleParameters::default(), CurveFamily::default())?;
    /// // passive De Groote muscle: the fibre settles where f_PE(l̃) = f_T(l̃ᵀ)
    /// let eq = m.equilibrium(0.32, 0.0, 0.0)?;
    /// assert_eq!(eq.status, EquilibriumStatus::Converged);
    /// assert!((eq.tendon_force - eq.fiber_force_along_tendon).abs() < 1e-6);
    /// assert!((eq.fiber.fiber_length + eq.tendon_length - 0.32).abs() < 1e-12);
    /// # Ok::<(), muscle::MuscleError>(())
    /// ```
    pub fn equilibrium(
        &self,
        musculotendon_length: f64,
        musculotendon_speed: f64,
        activation: f64,
    ) -> Result<Equilibrium, MuscleError> {
        self.equilibrium_with(
            musculotendon_length,
            musculotendon_speed,
            activation,
            &EquilibriumSettings::default(),
        )
    }

    /// Compliant-tendon equilibrium with explicit settings; see [`Musculotendon::equilibrium`].
    ///
    /// # Errors
    /// As [`Musculotendon::equilibrium`].
    pub fn equilibrium_with(
        &self,
        musculotendon_length: f64,
        musculotendon_speed: f64,
        activation: f64,
        settings: &EquilibriumSettings,
    ) -> Result<Equilibrium, MuscleError> {
        self.solve_equilibrium(
            musculotendon_length,
            musculotendon_speed,
            activation,
            None,
            settings,
        )
    }

    /// Compliant-tendon equilibrium started from a fibre length guess (m), typically the
    /// previous solution of a time or optimisation step (a warm start). Same problem,
    /// tolerance and errors as [`Musculotendon::equilibrium_with`]; from a guess near the
    /// solution it needs fewer residual evaluations than the cold start. A guess
    /// that is not finite or not inside the feasible fibre lengths is ignored (cold start).
    /// Where the residual has several roots the warm start may converge to a different one
    /// than the cold start (the one next to the guess).
    ///
    /// # Errors
    /// As [`Musculotendon::equilibrium`].
    ///
    /// ```
    /// use muscle::{CurveFamily, EquilibriumSettings, MuscleParameters, Musculotendon};
    /// let m = Musculotendon::new("m", MuscleParameters::default(), CurveFamily::default())?;
    /// let settings = EquilibriumSettings::default();
    /// let cold = m.equilibrium(0.31, 0.0, 0.5)?;
    /// let warm = m.equilibrium_from(0.3101, 0.0, 0.5, cold.fiber.fiber_length, &settings)?;
    /// assert!(warm.iterations < cold.iterations);
    /// # Ok::<(), muscle::MuscleError>(())
    /// ```
    pub fn equilibrium_from(
        &self,
        musculotendon_length: f64,
        musculotendon_speed: f64,
        activation: f64,
        fiber_length_guess: f64,
        settings: &EquilibriumSettings,
    ) -> Result<Equilibrium, MuscleError> {
        self.solve_equilibrium(
            musculotendon_length,
            musculotendon_speed,
            activation,
            Some(fiber_length_guess),
            settings,
        )
    }

    /// The solver behind [`Musculotendon::equilibrium_with`] (`guess` = None) and
    /// [`Musculotendon::equilibrium_from`].
    fn solve_equilibrium(
        &self,
        musculotendon_length: f64,
        musculotendon_speed: f64,
        activation: f64,
        guess: Option<f64>,
        settings: &EquilibriumSettings,
    ) -> Result<Equilibrium, MuscleError> {
        use EquilibriumStatus::{Converged, FiberAtLowerBound, TendonSlack};
        self.check_state(musculotendon_length, musculotendon_speed, activation)?;
        let (lmt, vmt, a) = (musculotendon_length, musculotendon_speed, activation);
        let tol = settings.force_tolerance;
        let lsl = self.parameters().tendon_slack_length;

        // bracket: fibre at its minimum length .. tendon at its slack length
        let x_min = self.minimum_fiber_length_along();
        let x_slack = lmt - lsl;
        if x_slack <= x_min {
            let res = self.residual(x_min, lmt, vmt, a);
            return Ok(self.finish(x_min, lmt, &res, FiberAtLowerBound, 0));
        }
        let (lo_bound, mut lo, mut hi) = (x_min, x_min, x_slack);

        // warm start: the guess's residual sign halves the bracket; the tendon-slack end is
        // only evaluated if the iteration heads there (as the lower end)
        let warm = guess
            .map(|l| (l * l - self.fiber_width_squared()).max(0.0).sqrt())
            .filter(|&x| x > lo && x < hi);
        let mut upper_checked = warm.is_none();
        let (mut x, mut res, first_iteration) = if let Some(x) = warm {
            (x, self.residual(x, lmt, vmt, a), 1)
        } else {
            // tendon at slack length: r > 0 unless the fibre cannot pull
            let at_slack = self.residual(x_slack, lmt, vmt, a);
            if at_slack.r <= 0.0 {
                return Ok(self.finish(x_slack, lmt, &at_slack, TendonSlack, 1));
            }
            if at_slack.r <= tol {
                return Ok(self.finish(x_slack, lmt, &at_slack, Converged, 1));
            }
            // first guess: the tendon stretched to carry the rigid-tendon fibre force
            let rigid_force = at_slack.r + at_slack.ft;
            let mut x = lmt - lsl * self.curves().tendon_length_guess(rigid_force);
            if !(x > lo && x < hi) {
                x = 0.5 * (lo + hi);
            } else {
                // one Newton step on the fibre force linearised at the slack length against
                // the exact tendon curve: accounts for the fibre shortening as the tendon
                // stretches (about half a residual evaluation saved on average)
                let fiber_stiffness = at_slack.dr - at_slack.dft * self.inv_tendon_slack_length();
                let lt = (lmt - x) * self.inv_tendon_slack_length();
                let (ft, dft) =
                    with_kernel!(self.kernel(), k => k.tendon_force_length_and_derivative(lt));
                let phi = rigid_force + fiber_stiffness * (x - x_slack) - ft;
                let dphi = fiber_stiffness + dft * self.inv_tendon_slack_length();
                let refined = x - phi / dphi;
                if dphi > 0.0 && refined > lo && refined < hi {
                    x = refined;
                }
            }
            (x, self.residual(x, lmt, vmt, a), 2)
        };

        // safeguarded Newton (as Numerical Recipes' rtsafe): bisect when the Newton step leaves
        // the bracket or is not less than half the step before it, which catches the slow
        // crawl of Newton up a stiff exponential tendon curve. The sign at the lower end is
        // only checked if the iteration heads there.
        let mut previous_step = hi - lo;
        let mut lower_checked = false;
        // evaluations of the bracket ends made inside the loop
        let mut probes = 0;
        for iteration in first_iteration..=settings.max_iterations {
            if res.r.abs() <= tol * res.ft.max(1.0) {
                return Ok(self.finish(x, lmt, &res, Converged, iteration + probes));
            }
            if res.r < 0.0 {
                lo = x;
            } else {
                hi = x;
            }
            let step = res.r / res.dr;
            let newton = x - step;
            // (a NaN Newton step also triggers the checks)
            if !lower_checked && lo == lo_bound && (newton <= lo || newton.is_nan()) {
                lower_checked = true;
                probes += 1;
                let at_bound = self.residual(lo_bound, lmt, vmt, a);
                if at_bound.r >= 0.0 {
                    return Ok(self.finish(
                        lo_bound,
                        lmt,
                        &at_bound,
                        FiberAtLowerBound,
                        iteration + probes,
                    ));
                }
            }
            if !upper_checked && hi == x_slack && (newton >= hi || newton.is_nan()) {
                upper_checked = true;
                probes += 1;
                let at_slack = self.residual(x_slack, lmt, vmt, a);
                if at_slack.r <= 0.0 {
                    return Ok(self.finish(
                        x_slack,
                        lmt,
                        &at_slack,
                        TendonSlack,
                        iteration + probes,
                    ));
                }
                if at_slack.r <= tol {
                    return Ok(self.finish(x_slack, lmt, &at_slack, Converged, iteration + probes));
                }
            }
            let next = if newton > lo && newton < hi && 2.0 * step.abs() <= previous_step.abs() {
                newton
            } else {
                0.5 * (lo + hi)
            };
            previous_step = next - x;
            x = next;
            if hi - lo <= 4.0 * f64::EPSILON * hi.abs() {
                // bracket exhausted in floating point
                if !upper_checked && hi == x_slack {
                    let at_slack = self.residual(x_slack, lmt, vmt, a);
                    if at_slack.r <= 0.0 {
                        return Ok(self.finish(
                            x_slack,
                            lmt,
                            &at_slack,
                            TendonSlack,
                            iteration + probes + 1,
                        ));
                    }
                }
                if lo == lo_bound {
                    let at_bound = self.residual(lo_bound, lmt, vmt, a);
                    if at_bound.r >= 0.0 {
                        return Ok(self.finish(
                            lo_bound,
                            lmt,
                            &at_bound,
                            FiberAtLowerBound,
                            iteration + probes + 1,
                        ));
                    }
                }
                // a sign change inside a bracket this narrow is the root to floating-point
                // resolution (the curves are continuous)
                let last = self.residual(x, lmt, vmt, a);
                return Ok(self.finish(x, lmt, &last, Converged, iteration + probes + 1));
            }
            res = self.residual(x, lmt, vmt, a);
        }
        Err(self.no_convergence(res.r, settings.max_iterations, x))
    }

    fn no_convergence(&self, residual: f64, iterations: usize, x: f64) -> MuscleError {
        let h = self.fiber_width();
        MuscleError::NoConvergence {
            muscle: self.name().to_owned(),
            residual,
            iterations,
            fiber_length: (x * x + h * h).sqrt(),
        }
    }

    fn finish(
        &self,
        x: f64,
        lmt: f64,
        res: &Residual,
        status: EquilibriumStatus,
        iterations: usize,
    ) -> Equilibrium {
        let f0 = self.parameters().max_isometric_force;
        Equilibrium {
            status,
            fiber: res.fiber,
            tendon_length: lmt - x,
            tendon_force: f0 * res.ft,
            fiber_force_along_tendon: f0 * (res.r + res.ft),
            residual: res.r,
            iterations,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{
        CurveFamily, DeGrooteCurves, MillardCurves, MuscleParameters, TendonCompliance,
        ThelenCurves,
    };

    fn families() -> [CurveFamily; 4] {
        [
            CurveFamily::DeGroote(DeGrooteCurves::opensim()),
            CurveFamily::DeGroote(DeGrooteCurves::paper()),
            CurveFamily::Thelen(ThelenCurves::default()),
            CurveFamily::Millard(MillardCurves::default()),
        ]
    }

    fn muscle(curves: CurveFamily, alpha: f64) -> Musculotendon {
        let p = MuscleParameters {
            max_isometric_force: 1200.0,
            optimal_fiber_length: 0.08,
            tendon_slack_length: 0.3,
            pennation_angle_at_optimal: alpha,
            max_contraction_velocity: 10.0,
        };
        Musculotendon::new("gastroc", p, curves)
            .and_then(|m| m.with_fiber_damping(0.05))
            .expect("valid")
    }

    // dr/dx against central differences, h = 1e-8 m on x ≈ 0.05 m: relative truncation
    // (h/x)² ≈ 1e-13 times curve third derivatives, rounding ε|r|/h ≈ 1e-8: tolerance
    // 1e-5·(1 + |dr/dx|)
    #[test]
    fn residual_derivative_equals_central_differences() {
        let h = 1e-8;
        for curves in families() {
            for alpha in [0.0, 0.4] {
                let m = muscle(curves.clone(), alpha);
                for (lmt, v, a) in [
                    (0.37, 0.0, 0.5),
                    (0.385, -0.3, 1.0),
                    (0.36, 0.2, 0.1),
                    (0.39, 0.05, 0.0),
                ] {
                    for k in 1..20 {
                        let x = 0.02 + 0.004 * f64::from(k) + 1.3e-4;
                        let (_, dr) = m.equilibrium_residual(x, lmt, v, a);
                        let fd = (m.equilibrium_residual(x + h, lmt, v, a).0
                            - m.equilibrium_residual(x - h, lmt, v, a).0)
                            / (2.0 * h);
                        assert!(
                            (dr - fd).abs() <= 1e-5 * (1.0 + dr.abs()),
                            "x = {x}, state ({lmt}, {v}, {a}): {dr} vs {fd}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn equilibrium_balances_forces_and_lengths() {
        for curves in families() {
            for alpha in [0.0, 0.4] {
                let m = muscle(curves.clone(), alpha);
                for (lmt, v, a) in [
                    (0.37, 0.0, 0.5),
                    (0.385, -0.3, 1.0),
                    (0.36, 0.2, 0.1),
                    (0.39, 0.05, 0.0),
                ] {
                    let eq = m.equilibrium(lmt, v, a).expect("equilibrium");
                    assert_eq!(eq.status, EquilibriumStatus::Converged);
                    let f0 = m.parameters().max_isometric_force;
                    assert!((eq.tendon_force - eq.fiber_force_along_tendon).abs() <= 1e-10 * f0);
                    let along = eq.fiber.fiber_length * eq.fiber.cos_pennation;
                    assert!((along + eq.tendon_length - lmt).abs() < 1e-14);
                    let h = m.fiber_width();
                    assert!(
                        (eq.fiber.fiber_length * (1.0 - eq.fiber.cos_pennation.powi(2)).sqrt() - h)
                            .abs()
                            < 1e-12
                    );
                    // the fibre moves with the musculotendon speed along the tendon
                    let v_fibre = eq.fiber.norm_fiber_velocity * m.parameters().max_fiber_speed();
                    assert!((v_fibre - v * eq.fiber.cos_pennation).abs() < 1e-14);
                    // bit-identical on repetition
                    assert_eq!(m.equilibrium(lmt, v, a).expect("again"), eq);
                }
            }
        }
    }

    // a very stiff tendon makes the compliant equilibrium approach the rigid-tendon force
    #[test]
    fn stiff_tendon_approaches_rigid_tendon() {
        let mut c = DeGrooteCurves::opensim();
        c.set_tendon_strain_at_one_norm_force(1e-5);
        let m = muscle(CurveFamily::DeGroote(c), 0.3);
        let rigid = m.clone().with_tendon(TendonCompliance::Rigid);
        for a in [0.2, 0.8] {
            let lmt = 0.375;
            let compliant = m.tendon_force(lmt, 0.0, a).expect("compliant");
            let inextensible = rigid.tendon_force(lmt, 0.0, a).expect("rigid");
            // tendon strain ≤ 1e-5·F/F₀ changes the fibre length by ≤ 3e-6 m, the force by
            // ≤ |dF/dlᴹ|·3e-6 ≈ 1e-3 relative
            assert!(
                (compliant - inextensible).abs() <= 2e-3 * inextensible,
                "{compliant} vs {inextensible}"
            );
        }
    }

    #[test]
    fn zero_activation_and_slack_tendon() {
        // Thelen: no passive force below optimal length, so with a = 0 and a short
        // musculotendon the tendon is slack and carries nothing
        let m = muscle(CurveFamily::Thelen(ThelenCurves::default()), 0.2);
        let eq = m.equilibrium(0.36, 0.0, 0.0).expect("slack");
        assert_eq!(eq.status, EquilibriumStatus::TendonSlack);
        assert_eq!(eq.tendon_force, 0.0);
        assert_eq!(eq.tendon_length, m.parameters().tendon_slack_length);
        // stretched passive muscle: the passive fibre force holds the tendon
        let eq = m.equilibrium(0.42, 0.0, 0.0).expect("passive");
        assert_eq!(eq.status, EquilibriumStatus::Converged);
        assert!(eq.tendon_force > 0.0 && eq.fiber.norm_fiber_length > 1.0);
        // De Groote and Millard at a = 0 on a short musculotendon: tiny positive forces
        for curves in [
            CurveFamily::default(),
            CurveFamily::Millard(MillardCurves::default()),
        ] {
            let m = muscle(curves, 0.2);
            let eq = m.equilibrium(0.36, 0.0, 0.0).expect("a = 0");
            assert!(
                eq.tendon_force >= 0.0
                    && eq.tendon_force < 0.05 * m.parameters().max_isometric_force
            );
        }
    }

    #[test]
    fn fibre_at_lower_bound() {
        let m = muscle(CurveFamily::default(), 0.4);
        let lmin = m.minimum_fiber_length();
        let lmt =
            m.parameters().tendon_slack_length + 0.5 * lmin * m.maximum_pennation_angle().cos();
        let eq = m.equilibrium(lmt, 0.0, 1.0).expect("clamped");
        assert_eq!(eq.status, EquilibriumStatus::FiberAtLowerBound);
        assert!((eq.fiber.fiber_length - lmin).abs() < 1e-12);
    }

    // robustness sweep: every family, pennation 0 and 0.5 rad, musculotendon lengths from just
    // above lₛᵀ to lₛᵀ + 5l₀ᴹ, speeds up to ±10 m/s (±12.5 v_max·l₀ᴹ), activations 0 … 1:
    // always a result (never NoConvergence), and converged states balance to the tolerance
    #[test]
    fn sweep_always_solves() {
        let mut counts = [0_usize; 3];
        for curves in families() {
            for alpha in [0.0, 0.5] {
                let m = muscle(curves.clone(), alpha);
                for i in 0..=50 {
                    // up to lₛᵀ + 5l₀ᴹ (extreme tendon strains) in the last ten steps
                    let extra = if i > 40 {
                        0.032 * f64::from(i - 40)
                    } else {
                        0.0
                    };
                    let lmt = 0.3 + 1e-4 + 0.004 * f64::from(i.min(40)) + extra;
                    for v in [-10.0, -1.0, -0.3, 0.0, 0.2, 1.0, 10.0] {
                        for a in [0.0, 0.01, 0.5, 1.0] {
                            let eq = m.equilibrium(lmt, v, a).unwrap_or_else(|e| panic!("{e}"));
                            counts[eq.status as usize] += 1;
                            if eq.status == EquilibriumStatus::Converged {
                                let ft = eq.tendon_force / m.parameters().max_isometric_force;
                                // tolerance, or bracket collapse: |r| ≲ |dr/dx|·4ε·x
                                let x = lmt - eq.tendon_length;
                                let (_, dr) = m.equilibrium_residual(x, lmt, v, a);
                                let resolution = dr.abs() * 8.0 * f64::EPSILON * lmt;
                                assert!(
                                    eq.residual.abs() <= 1e-10 * ft.max(1.0) + resolution,
                                    "{lmt} {v} {a}: {eq:?}"
                                );
                            }
                        }
                    }
                }
            }
        }
        // all three outcomes occur in the sweep
        assert!(counts.iter().all(|&c| c > 0), "{counts:?}");
    }

    #[test]
    fn iteration_cap_is_an_error_with_the_residual() {
        let m = muscle(CurveFamily::default(), 0.2);
        let settings = EquilibriumSettings {
            force_tolerance: 1e-14,
            max_iterations: 1,
        };
        match m.equilibrium_with(0.385, 0.0, 0.7, &settings) {
            Err(MuscleError::NoConvergence {
                muscle,
                residual,
                iterations,
                ..
            }) => {
                assert_eq!(muscle, "gastroc");
                assert_eq!(iterations, 1);
                assert!(residual.is_finite() && residual.abs() > 1e-14);
            }
            other => panic!("unexpected {other:?}"),
        }
    }
}
