//! Compliant-tendon equilibrium against OpenSim 4.6 `Model::equilibrateMuscles` on the 92
//! muscles of gait2392 (subject01_simbody.osim), at 2 poses × 3 activations.
//!
//! Fixtures: `assets/reference/muscle/gait2392_{muscles,thelen_equilibrium,degroote_equilibrium}.csv`
//! from `scripts/reference/muscle_opensim.py`.
//!
//! * Thelen2003Muscle with each muscle's own curve parameters, at zero speed (OpenSim's Thelen
//!   initialisation splits non-zero speeds between fibre and tendon by a stiffness heuristic,
//!   which is not an equilibrium of a defined problem, so only static states are compared).
//! * The same muscles as DeGrooteFregly2016Muscle (core parameters copied, OpenSim's De Groote
//!   curve defaults), including a pose with non-zero lengthening speeds: OpenSim solves
//!   the residual with ḟ_T = 0, the same problem as ours.
//! * The same muscles as undamped Millard2012EquilibriumMuscle (OpenSim curve defaults, except
//!   that OpenSim's classic-Hill mode raises the force–velocity end slopes to half the
//!   near-v_max slopes, 0.125 and 0.075, which we mirror), at zero speed (Millard's
//!   initialisation is static).
//!
//! OpenSim's own fibre length, put into our residual, must give |r| ≤ 1e-8 (units of F₀, its
//! stopping rule) plus the effect of the fixture rounding. This shows that the remaining
//! differences are OpenSim's solver tolerance (our solve stops at |r| ≤ 1e-10).
//!
//! The curve multipliers and pennation angle OpenSim reports at its own equilibrium fibre
//! length are also compared with ours evaluated at that same length: closed-form (Thelen,
//! De Groote, pennation) to |Δ| ≤ 1e-9·|ref| + 1e-12, Bézier (Millard) to 1e-6·|ref| + 1e-9;
//! so is our tendon curve at OpenSim's tendon length against OpenSim's tendon force (same
//! tolerances in units of F₀, plus the effect of the fixture rounding on l̃ᵀ).
//! The fixtures carry 12 significant digits (rounding ≤ 5e-12 relative); where a check
//! evaluates our function at OpenSim's rounded outputs, the rounding's effect (derivative ×
//! rounding) is added to the absolute tolerance.
//!
//! Tolerances, from OpenSim's own stopping rules: OpenSim's Thelen Newton stops at a force
//! error below 1e-8·F₀ and De Groote's bisection at a normalised tendon-force interval of
//! 1e-10, so its tendon force carries an error up to ~1e-8·F₀. We require
//! |ΔF_T| ≤ 1e-6·|F_T| + 1e-8·F₀ and |Δlᴹ| ≤ 1e-6·lᴹ (the 1e-6 relative).

// the measured maximum errors are printed for the report (visible with --nocapture)
#![allow(clippy::print_stderr)]

mod common;

use common::{MaxError, gait2392, num, rows};
use muscle::{EquilibriumStatus, HillCurves};
use std::collections::HashMap;

/// Relative rounding of the 12-significant-digit fixture values.
const ROUNDING: f64 = 5e-12;

#[derive(Clone, Copy, PartialEq)]
enum Family {
    Thelen,
    DeGroote,
    Millard,
}

fn compare(file: &str, family: Family) {
    let muscles: HashMap<String, common::Gait2392Muscle> = gait2392()
        .into_iter()
        .map(|m| (m.name.clone(), m))
        .collect();
    assert_eq!(muscles.len(), 92);
    let mut length_err = MaxError::default();
    let mut force_err = MaxError::default();
    let mut curve_err = MaxError::default();
    let mut tendon_err = MaxError::default();
    let mut opensim_residual = 0.0_f64;
    let (mut iterations, mut max_iterations) = (0, 0);
    let mut n = 0;
    let mut moving = 0;
    let (crtol, catol) = if family == Family::Millard {
        (1e-6, 1e-9)
    } else {
        (1e-9, 1e-12)
    };
    for r in rows(file) {
        let g = &muscles[&r[0]];
        let m = match family {
            Family::Thelen => g.thelen_muscle(),
            Family::DeGroote => g.degroote_muscle(),
            Family::Millard => g.millard_muscle(),
        };
        let (a, lmt, vmt) = (num(&r[2]), num(&r[3]), num(&r[4]));
        let (lm_os, ft_os) = (num(&r[5]), num(&r[6]));
        let eq = m.equilibrium(lmt, vmt, a).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(eq.status, EquilibriumStatus::Converged, "{} {}", r[0], r[1]);
        iterations += eq.iterations;
        max_iterations = max_iterations.max(eq.iterations);
        let at = format!("{} {} a = {a}", r[0], r[1]);
        let f0 = g.parameters.max_isometric_force;
        assert!(
            length_err.check(eq.fiber.fiber_length, lm_os, 1e-6, 0.0, &at),
            "{at}: fibre length {} vs OpenSim {lm_os}",
            eq.fiber.fiber_length
        );
        assert!(
            force_err.check(eq.tendon_force, ft_os, 1e-6, 1e-8 * f0, &at),
            "{at}: tendon force {} vs OpenSim {ft_os}",
            eq.tendon_force
        );
        // OpenSim's solution in our residual (units of F₀). OpenSim stops at a force error of
        // 1e-8·F₀; the 12-digit fixture values (relative rounding ≤ 5e-12) move r by at most
        // (|∂r/∂x| + |∂r/∂l_MT|)·5e-12·(l_MT + lᴹ), with ∂r/∂l_MT = −f_T'/lₛᵀ
        let lsl = g.parameters.tendon_slack_length;
        let x_os = (lm_os * lm_os - g.parameters.fiber_width().powi(2)).sqrt();
        let (r_os, dr_os) = m.equilibrium_residual(x_os, lmt, vmt, a);
        let dft_os = m
            .curves()
            .tendon_force_length_and_derivative((lmt - x_os) / lsl)
            .1;
        let rounding = (dr_os.abs() + dft_os.abs() / lsl) * ROUNDING * (lmt + lm_os);
        opensim_residual = opensim_residual.max(r_os.abs());
        assert!(
            r_os.abs() <= 1e-8 + rounding,
            "{}: OpenSim's point has residual {r_os:e} (rounding allowance {rounding:e})",
            r[0]
        );
        // our curves and pennation at OpenSim's fibre length; the input rounding of lᴹ
        // (≤ 5e-12 relative) is worth |f'|·5e-12·l̃, added to the absolute tolerance
        let lnorm = lm_os / g.parameters.optimal_fiber_length;
        let (penn, fl, fpe) = (num(&r[7]), num(&r[8]), num(&r[9]));
        let ours_penn = (g.parameters.fiber_width() / lm_os).asin();
        let dpenn = ours_penn.tan(); // |dα/d ln lᴹ|
        assert!(
            curve_err.check(ours_penn, penn, 1e-9, 1e-12 + dpenn * ROUNDING, &at),
            "{at}: pennation"
        );
        let (ours_fl, dfl) = m.curves().active_force_length_and_derivative(lnorm);
        assert!(
            curve_err.check(
                ours_fl,
                fl,
                crtol,
                catol + dfl.abs() * ROUNDING * lnorm,
                &at
            ),
            "{at}: f_L {ours_fl} vs {fl}"
        );
        let (ours_fpe, dfpe) = m.curves().passive_force_length_and_derivative(lnorm);
        assert!(
            curve_err.check(
                ours_fpe,
                fpe,
                crtol,
                catol + dfpe.abs() * ROUNDING * lnorm,
                &at
            ),
            "{at}: f_PE {ours_fpe} vs {fpe}"
        );
        // our tendon curve at OpenSim's tendon length l_MT − lᴹ cos α against OpenSim's
        // tendon force; the rounded inputs perturb l̃ᵀ by δ ≤ 5e-12·(l_MT + lᴹ)/lₛᵀ (plus the
        // rounding of α), worth |f_T'|·δ·F₀
        let lt_norm = (lmt - lm_os * penn.cos()) / lsl;
        let (ft, dft) = m.curves().tendon_force_length_and_derivative(lt_norm);
        let delta = ROUNDING * (lmt + lm_os * (1.0 + penn * penn.sin())) / lsl;
        assert!(
            tendon_err.check(ft * f0, ft_os, crtol, (dft.abs() * delta + catol) * f0, &at),
            "{at}: f_T {} vs {ft_os}",
            ft * f0
        );
        if vmt != 0.0 {
            moving += 1;
        }
        n += 1;
    }
    assert_eq!(n, 552);
    if family == Family::DeGroote {
        assert!(moving >= 200, "speeds were exercised: {moving}");
    }
    eprintln!(
        "{file}: {n} equilibria ({moving} moving): fibre length {length_err:?}, \
         tendon force {force_err:?}, curves at OpenSim's fibre length {curve_err:?}, \
         tendon curve at OpenSim's tendon length {tendon_err:?}, \
         max |r| (units of F0) of OpenSim's fibre length in our residual {opensim_residual:e}, \
         residual evaluations: mean {:.2}, max {max_iterations}",
        iterations as f64 / n as f64
    );
}

#[test]
fn thelen_equilibrium_matches_opensim_on_gait2392() {
    compare("gait2392_thelen_equilibrium.csv", Family::Thelen);
}

#[test]
fn degroote_equilibrium_matches_opensim_on_gait2392() {
    compare("gait2392_degroote_equilibrium.csv", Family::DeGroote);
}

#[test]
fn millard_equilibrium_matches_opensim_on_gait2392() {
    compare("gait2392_millard_equilibrium.csv", Family::Millard);
}
