//! Study A motion: Listing's law, the half-angle rule, main-sequence timing and the SO(3)
//! spline, checked against closed forms and the normative main sequence.

#![allow(clippy::field_reassign_with_default)]

use apps::eye::motion::{
    MAIN_SEQUENCE_TABLE, half_angle_deviation_deg, listing_orientation, listing_torsion_deg,
    orientation_at, plan,
};
use apps::eye::{
    BUNDLED_MODEL_JSON, EyeError, EyeModel, EyePlant, Gaze, InsertionHandling, SaccadePlan,
};

fn plant() -> EyePlant {
    let model: EyeModel = serde_json::from_str(BUNDLED_MODEL_JSON).unwrap();
    EyePlant::new(&model, InsertionHandling::AsModelled).unwrap()
}

/// Every planned frame obeys Listing's law (zero torsion of the rotation vector) and its
/// angular velocity lies in the half-angle plane; the spline reproduces the exact plan.
#[test]
fn listing_law_and_half_angle_rule() {
    let p = plant();
    let m = plan(&p, &SaccadePlan::default()).unwrap();
    let mut max_torsion: f64 = 0.0;
    let mut max_dev: f64 = 0.0;
    let mut max_spline: f64 = 0.0;
    for f in &m.frames {
        max_torsion = max_torsion.max(listing_torsion_deg(&p, &f.rotation).abs());
        if f.omega.norm().to_degrees() > 5.0 {
            max_dev = max_dev.max(half_angle_deviation_deg(&p, f).abs());
        }
        let exact = orientation_at(&m.saccades, f.t);
        max_spline = max_spline.max(exact.between(&f.rotation).angle().to_degrees());
    }
    // the keys are exact Listing orientations; between keys the C² spline departs from the
    // straight line in rotation-vector space by O(h⁴ r'''') — measured ≈ 1e-4° at 2 ms keys
    assert!(max_torsion < 2e-3, "Listing torsion {max_torsion}°");
    assert!(max_spline < 2e-3, "spline vs plan {max_spline}°");
    // ω in the plane normal to the bisector of primary and gaze: exact for the plan, up to
    // the spline's velocity error for the frames
    assert!(max_dev < 0.05, "half-angle deviation {max_dev}°");
}

/// From 20° elevation a horizontal movement tilts the velocity axis by 10° (eye.md §3.4:
/// r = (0, 0, tan 10°) in this frame, ω ∝ ŷ − tan10°·x̂).
#[test]
fn half_angle_tilt_at_20_degrees_elevation() {
    let p = plant();
    let mut pl = SaccadePlan::default();
    pl.targets = vec![Gaze::new(0.0, 20.0), Gaze::new(20.0, 20.0)];
    let m = plan(&p, &pl).unwrap();
    let s = m.saccades[1];
    let onset = m
        .frames
        .iter()
        .find(|f| f.t > s.onset && f.omega.norm().to_degrees() > 1.0)
        .unwrap();
    let w = onset.rotation.act(&onset.omega);
    let tilt = w.x.abs().atan2(w.y.abs()).to_degrees();
    assert!((tilt - 10.0).abs() < 0.01, "tilt {tilt}°");
    // the closed form of the reference: ω for r = (0, 0, tan 10°), ṙ = ŷ
    let r = nalgebra::Vector3::new(0.0, 0.0, 10f64.to_radians().tan());
    let rd = nalgebra::Vector3::new(0.0, 1.0, 0.0);
    let w = (rd + r.cross(&rd)) * 2.0 / (1.0 + r.norm_squared());
    assert!(((-w.x).atan2(w.y).to_degrees() - 10.0).abs() < 1e-12);
}

/// Duration 2.2·A + 21 ms; peak |ω| of the interpolated motion within the normative
/// mean ± SD at 5, 15 and 30°.
#[test]
fn main_sequence_timing() {
    let p = plant();
    for (amp, mean, sd) in MAIN_SEQUENCE_TABLE {
        let mut pl = SaccadePlan::default();
        pl.targets = vec![Gaze::new(amp, 0.0)];
        let m = plan(&p, &pl).unwrap();
        let s = m.saccades[0];
        assert!((s.amplitude - amp).abs() < 1e-9);
        assert!((s.duration - (2.2 * amp + 21.0) * 1e-3).abs() < 1e-15);
        let peak = m
            .frames
            .iter()
            .map(|f| f.omega.norm().to_degrees())
            .fold(0.0, f64::max);
        assert!(
            (peak - mean).abs() < sd,
            "{amp}°: peak {peak} °/s, normative {mean} ± {sd}"
        );
        // the motion starts and ends at rest: |ω| below 1 °/s at onset and offset frames
        let at = |t: f64| {
            m.frames
                .iter()
                .min_by(|a, b| (a.t - t).abs().total_cmp(&(b.t - t).abs()))
                .unwrap()
        };
        assert!(at(s.onset).omega.norm().to_degrees() < 1.0);
        assert!(at(s.onset + s.duration).omega.norm().to_degrees() < 1.0);
    }
}

#[test]
fn bad_plans_are_refused() {
    let p = plant();
    let mut pl = SaccadePlan::default();
    pl.targets = vec![Gaze::new(45.0, 0.0)];
    let e = plan(&p, &pl).unwrap_err();
    assert!(
        matches!(&e, EyeError::GazeOutOfRange { coordinate, .. } if coordinate == "r_eye_add_abd"),
        "{e}"
    );
    // Listing orientation of an extreme oblique gaze needs Fick torsion beyond ±10°
    let e = listing_orientation(&p, &Gaze::new(38.0, 38.0)).unwrap_err();
    assert!(
        matches!(&e, EyeError::GazeOutOfRange { coordinate, .. } if coordinate == "r_eye_inc_exc"),
        "{e}"
    );
    let mut pl = SaccadePlan::default();
    pl.key_interval = 0.01;
    let e = plan(&p, &pl).unwrap_err();
    assert!(matches!(e, EyeError::Spline { .. }), "{e}");
    let mut pl = SaccadePlan::default();
    pl.targets.clear();
    assert!(matches!(plan(&p, &pl), Err(EyeError::InvalidPlan { .. })));
    let mut pl = SaccadePlan::default();
    pl.frame_rate = f64::NAN;
    assert!(matches!(plan(&p, &pl), Err(EyeError::InvalidPlan { .. })));
}
