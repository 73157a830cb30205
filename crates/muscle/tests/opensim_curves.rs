//! Curve values and derivatives against OpenSim 4.6 on dense grids.
//!
//! Fixtures: `assets/reference/muscle/{degroote,millard}_curves.csv` and
//! `first_order_activation.csv`, written by `scripts/reference/muscle_opensim.py`.
//!
//! Tolerances (|Δ| ≤ rtol·|ref| + atol):
//! * closed-form curves (De Groote, first-order activation): rtol = 1e-9, atol = 1e-12. The
//!   formulas are the same, so only rounding differs (a few ulps, amplified at most by the
//!   exponentials' condition number, ≲ 1e-13 relative); 1e-9 is the bound.
//! * Bézier curves (Millard): rtol = 1e-6, atol = 1e-9 (value and first derivative),
//!   the bound. Our u solve stops at |x(u) − x| ≤ 100ε like OpenSim's, so agreement is
//!   expected near 1e-12; the bound leaves room for the different root-finder paths.
//!   Second derivatives: rtol = 1e-6, atol = 1e-6 (they reach ~1e3 on the tendon curve).

// the measured maximum errors are printed for the report (visible with --nocapture)
#![allow(clippy::print_stderr)]

mod common;

use common::{MaxError, num, rows};
use muscle::{DeGrooteCurves, FirstOrderActivation, HillCurves, MillardCurves, ThelenCurves};

#[test]
fn degroote_curves_match_opensim() {
    let c = DeGrooteCurves::opensim();
    let (rtol, atol) = (1e-9, 1e-12);
    let mut value_err = MaxError::default();
    let mut deriv_err = MaxError::default();
    let mut n = 0;
    for r in rows("degroote_curves.csv") {
        let x = num(&r[1]);
        let (value, derivative) = (num(&r[2]), num(&r[3]));
        let (ours, dours) = match r[0].as_str() {
            "active_fl" => c.active_force_length_and_derivative(x),
            "passive_fl" => c.passive_force_length_and_derivative(x),
            "force_velocity" => c.force_velocity_and_derivative(x, 1.0),
            "force_velocity_inverse" => (c.force_velocity_inverse(x), f64::NAN),
            "tendon_fl" => c.tendon_force_length_and_derivative(x),
            "tendon_fl_inverse" => (c.tendon_force_length_inverse(x), f64::NAN),
            other => panic!("unknown curve {other}"),
        };
        let at = format!("{} x = {x}", r[0]);
        assert!(
            value_err.check(ours, value, rtol, atol, &at),
            "{at}: {ours} vs {value}"
        );
        if derivative.is_finite() {
            assert!(
                deriv_err.check(dours, derivative, rtol, atol, &at),
                "{at}: d {dours} vs {derivative}"
            );
        }
        n += 1;
    }
    assert_eq!(n, 666);
    eprintln!(
        "De Groote curves vs OpenSim ({n} points): values {value_err:?}, derivatives {deriv_err:?}"
    );
}

#[test]
fn millard_curves_match_opensim() {
    let c = MillardCurves::default();
    let mut value_err = MaxError::default();
    let mut d1_err = MaxError::default();
    let mut d2_err = MaxError::default();
    let mut n = 0;
    for r in rows("millard_curves.csv") {
        let x = num(&r[1]);
        let (value, d1, d2) = (num(&r[2]), num(&r[3]), num(&r[4]));
        let curve = match r[0].as_str() {
            "active_fl" => c.active_curve(),
            "passive_fl" => c.passive_curve(),
            "force_velocity" => c.velocity_curve(),
            "tendon_fl" => c.tendon_curve(),
            other => panic!("unknown curve {other}"),
        };
        let (y, dy, ddy) = curve.evaluate(x);
        let at = format!("{} x = {x}", r[0]);
        assert!(
            value_err.check(y, value, 1e-6, 1e-9, &at),
            "{at}: {y} vs {value}"
        );
        assert!(
            d1_err.check(dy, d1, 1e-6, 1e-9, &at),
            "{at}: dy {dy} vs {d1}"
        );
        assert!(
            d2_err.check(ddy, d2, 1e-6, 1e-6, &at),
            "{at}: d2y {ddy} vs {d2}"
        );
        // the HillCurves interface returns the same numbers
        let (hv, hd) = match r[0].as_str() {
            "active_fl" => c.active_force_length_and_derivative(x),
            "passive_fl" => c.passive_force_length_and_derivative(x),
            "force_velocity" => c.force_velocity_and_derivative(x, 0.3),
            _ => c.tendon_force_length_and_derivative(x),
        };
        assert_eq!((hv, hd), (y, dy));
        n += 1;
    }
    assert_eq!(n, 654);
    eprintln!(
        "Millard curves vs OpenSim ({n} points): values {value_err:?}, d1 {d1_err:?}, d2 {d2_err:?}"
    );
}

#[test]
fn first_order_activation_matches_opensim() {
    let act = FirstOrderActivation::default();
    let mut err = MaxError::default();
    let mut n = 0;
    for r in rows("first_order_activation.csv") {
        let (a, u, dadt) = (num(&r[0]), num(&r[1]), num(&r[2]));
        let ours = act.derivative(a, u);
        let at = format!("a = {a}, u = {u}");
        assert!(
            err.check(ours, dadt, 1e-9, 1e-12, &at),
            "{at}: {ours} vs {dadt}"
        );
        n += 1;
    }
    assert_eq!(n, 231);
    eprintln!("first-order activation vs OpenSim ({n} points): {err:?}");
}

/// Thelen's force–velocity relation against OpenSim's `Thelen2003Muscle` at 828 fibre
/// states of the gait2392 muscles (`gait2392_thelen_force_velocity.csv`): OpenSim's
/// normalised fibre velocity is `calcdlceN(a, f_L, a·f_L·f_V)`, ours
/// [`ThelenCurves::fiber_velocity`]; and our f_V(ṽ) must invert it. All four regions
/// (f_V < 0, concentric, eccentric, eccentric extrapolation) occur. Closed form: 1e-9.
#[test]
fn thelen_force_velocity_matches_opensim() {
    let params: std::collections::HashMap<String, ThelenCurves> = common::gait2392()
        .into_iter()
        .map(|m| (m.name.clone(), m.thelen))
        .collect();
    let mut velocity_err = MaxError::default();
    let mut inverse_err = MaxError::default();
    let mut regions = [0_usize; 4];
    for r in rows("gait2392_thelen_force_velocity.csv") {
        let c = &params[&r[0]];
        let (a, fv, v) = (num(&r[1]), num(&r[2]), num(&r[3]));
        let at = format!("{} a = {a}, f_V = {fv}", r[0]);
        let ours_v = c.fiber_velocity(fv, a);
        assert!(
            velocity_err.check(ours_v, v, 1e-9, 1e-12, &at),
            "{at}: ṽ {ours_v} vs {v}"
        );
        let ours_fv = c.force_velocity(v, a);
        assert!(
            inverse_err.check(ours_fv, fv, 1e-9, 1e-12, &at),
            "{at}: f_V {ours_fv}"
        );
        let knee = c.linear_extrapolation_threshold * c.max_lengthening_force;
        regions[usize::from(fv >= 0.0) + usize::from(fv > 1.0) + usize::from(fv >= knee)] += 1;
    }
    assert!(regions.iter().all(|&n| n > 0), "{regions:?}");
    eprintln!(
        "Thelen f_V vs OpenSim ({} points, regions {regions:?}): ṽ(f_V) {velocity_err:?}, f_V(ṽ) {inverse_err:?}",
        regions.iter().sum::<usize>()
    );
}
