//! Patellar tendon reflex on gait2392: a quadriceps (femoral-nerve) tension pulse extends the
//! hanging knee, a hamstring pulse flexes it, and bad input gives typed errors.
#![allow(clippy::print_stderr)]

use apps::neuromuscular::reflex::{
    NegativeTensions, ReflexError, ReflexResult, ReflexSettings, TensionPulse, simulate_reflex,
};
use musculoskeletal::Model;

const MODEL: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../assets/opensim/gait2392/subject01_simbody.osim"
);

/// gait2392's femoral-nerve muscles of the right leg (L2–L4): quadriceps, sartorius (a knee
/// flexor), iliacus and pectineus (hip flexors; the hip is held).
const FEMORAL: [&str; 7] = [
    "rect_fem_r",
    "vas_med_r",
    "vas_int_r",
    "vas_lat_r",
    "sar_r",
    "iliacus_r",
    "pect_r",
];
const HAMSTRINGS: [&str; 4] = ["semimem_r", "semiten_r", "bifemlh_r", "bifemsh_r"];

fn model() -> Model {
    Model::import(MODEL).unwrap()
}

fn short() -> ReflexSettings {
    ReflexSettings {
        duration: 0.4,
        step: 1e-3,
        snapshot_times: vec![0.0, 0.1, 0.2, 0.3],
        ..Default::default()
    }
}

fn run(model: &Model, muscles: &[&str], fraction: f64) -> ReflexResult {
    let pulse = TensionPulse::half_sine(model, muscles, fraction, 0.02, 0.1).unwrap();
    simulate_reflex(model, &short(), |t| pulse.tensions(t)).unwrap()
}

fn finite(r: &ReflexResult) -> bool {
    r.knee_angle_deg
        .iter()
        .chain(&r.knee_torque_active)
        .chain(&r.knee_torque_passive)
        .chain(r.coordinates.iter().flatten())
        .chain(r.snapshots.iter().flat_map(|s| s.points.iter().flatten()))
        .all(|v| v.is_finite())
}

#[test]
fn quadriceps_pulse_extends_the_knee_and_hamstrings_flex_it() {
    let model = model();
    let quad = run(&model, &FEMORAL, 0.1);
    eprintln!(
        "quadriceps 10% F0: start {:.2}°, peak extension {:.2}° at {:.3} s, peak torque {:.2} N·m, passive at start {:.2} N·m",
        quad.initial_knee_deg,
        quad.peak_extension_deg,
        quad.peak_time,
        quad.knee_torque_active
            .iter()
            .copied()
            .fold(f64::MIN, f64::max),
        quad.knee_torque_passive[0]
    );
    assert!(finite(&quad));
    // gait2392's knee is negative in flexion: extension raises the angle toward 0
    assert!(!quad.knee_flexion_positive);
    assert!(
        quad.peak_extension_deg > 10.0,
        "{}",
        quad.peak_extension_deg
    );
    let peak = quad.knee_angle_deg.iter().copied().fold(f64::MIN, f64::max);
    assert!(peak > quad.initial_knee_deg + 10.0);
    // the stimulus torque extends (positive along knee_angle_r) while the pulse is on
    assert!(quad.knee_torque_active.iter().all(|t| *t >= -1e-9));
    // the leg rests before the pulse (equilibrium start)
    let before = quad.time.iter().position(|t| *t >= 0.02).unwrap();
    let drift = (quad.knee_angle_deg[before] - quad.initial_knee_deg).abs();
    assert!(drift < 1e-6, "drift before the pulse {drift}°");
    assert_eq!(quad.snapshots.len(), 4);

    let ham = run(&model, &HAMSTRINGS, 0.1);
    eprintln!(
        "hamstrings 10% F0: peak extension {:.2}°, peak flexion {:.2}°",
        ham.peak_extension_deg, ham.peak_flexion_deg
    );
    assert!(finite(&ham));
    assert!(ham.peak_extension_deg < 1e-6, "{}", ham.peak_extension_deg);
    assert!(ham.peak_flexion_deg > 5.0, "{}", ham.peak_flexion_deg);
}

/// With gait2392's rigid-tendon passive forces the seated knee is very stiff (kilonewtons of
/// opposing hamstring and vastus force): it rests at its equilibrium, and the quadriceps pulse
/// still extends it, by less.
#[test]
fn passive_forces_stiffen_the_knee_but_it_still_extends() {
    let model = model();
    let pulse = TensionPulse::half_sine(&model, &FEMORAL, 0.1, 0.02, 0.1).unwrap();
    let s = ReflexSettings {
        passive_forces: true,
        ..short()
    };
    let r = simulate_reflex(&model, &s, |t| pulse.tensions(t)).unwrap();
    eprintln!(
        "with passive forces: start {:.2}°, peak extension {:.2}° at {:.3} s, passive knee torque at start {:.2} N·m",
        r.initial_knee_deg, r.peak_extension_deg, r.peak_time, r.knee_torque_passive[0]
    );
    assert!(finite(&r));
    let before = r.time.iter().position(|t| *t >= 0.02).unwrap();
    assert!((r.knee_angle_deg[before] - r.initial_knee_deg).abs() < 1e-6);
    assert!(r.knee_torque_passive[0].abs() > 0.5, "passive forces act");
    assert!(r.peak_extension_deg > 0.5 && r.peak_extension_deg < 10.0);
}

#[test]
fn report_files_are_written() {
    let model = model();
    let quad = run(&model, &FEMORAL, 0.1);
    let dir = std::env::temp_dir().join(format!("sinew-reflex-{}", std::process::id()));
    let sec = quad.write_report(&dir).unwrap();
    for f in [
        "reflex_knee_angle.svg",
        "reflex_knee_angle.png",
        "reflex_knee_torque.svg",
        "reflex_knee_torque.png",
        "reflex_snapshots.svg",
        "reflex_snapshots.png",
        "reflex_result.json",
    ] {
        let bytes = std::fs::read(dir.join(f)).unwrap();
        assert!(bytes.len() > 100, "{f}");
    }
    let svg = quad.snapshots_svg();
    assert!(svg.contains("<polyline") && !svg.contains("NaN"));
    assert!(&quad.snapshots_png()[1..4] == b"PNG");
    let html = sec.to_html();
    assert!(html.contains("reflex_snapshots.svg") && html.contains("peak extension"));
    let back: ReflexResult =
        serde_json::from_str(&std::fs::read_to_string(dir.join("reflex_result.json")).unwrap())
            .unwrap();
    assert_eq!(back, quad);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_input_gives_typed_errors() {
    let model = model();
    let n = model.nmuscle();
    let s = ReflexSettings {
        duration: 0.01,
        ..short()
    };
    let e = simulate_reflex(&model, &s, |_| vec![0.0; n - 1]).unwrap_err();
    assert!(
        matches!(e, ReflexError::TensionCount { expected, found, .. } if expected == n && found == n - 1),
        "{e}"
    );
    let k = model.muscle_index("vas_lat_r").unwrap();
    let e = simulate_reflex(&model, &s, |_| {
        let mut f = vec![0.0; n];
        f[k] = f64::NAN;
        f
    })
    .unwrap_err();
    assert!(
        matches!(&e, ReflexError::NonFiniteTension { muscle, .. } if muscle == "vas_lat_r"),
        "{e}"
    );
    let push = |_t: f64| {
        let mut f = vec![0.0; n];
        f[k] = -5.0;
        f
    };
    let e = simulate_reflex(&model, &s, push).unwrap_err();
    assert!(
        matches!(&e, ReflexError::NegativeTension { muscle, .. } if muscle == "vas_lat_r"),
        "{e}"
    );
    let clamp = ReflexSettings {
        negative_tensions: NegativeTensions::Clamp,
        ..s.clone()
    };
    let r = simulate_reflex(&model, &clamp, push).unwrap();
    assert!(r.clamped_tensions > 0);
    for (bad, what) in [
        (
            ReflexSettings {
                free: vec!["knee_angle_q".into()],
                ..s.clone()
            },
            "knee_angle_q",
        ),
        (
            ReflexSettings {
                pose: vec![("hip_flex".into(), 90.0)],
                ..s.clone()
            },
            "hip_flex",
        ),
        (
            ReflexSettings {
                knee: "knee".into(),
                ..s.clone()
            },
            "knee",
        ),
    ] {
        let e = simulate_reflex(&model, &bad, |_| vec![0.0; n]).unwrap_err();
        assert!(
            matches!(&e, ReflexError::UnknownCoordinate { name, .. } if name == what),
            "{e}"
        );
    }
    let e = simulate_reflex(
        &model,
        &ReflexSettings {
            stick_bodies: vec!["shin".into()],
            ..s.clone()
        },
        |_| vec![0.0; n],
    )
    .unwrap_err();
    assert!(matches!(e, ReflexError::UnknownBody { .. }), "{e}");
    let e = simulate_reflex(
        &model,
        &ReflexSettings {
            free: vec!["ankle_angle_r".into()],
            ..s.clone()
        },
        |_| vec![0.0; n],
    )
    .unwrap_err();
    assert!(matches!(e, ReflexError::InvalidSetting { .. }), "{e}");
    let e = simulate_reflex(
        &model,
        &ReflexSettings {
            step: f64::NAN,
            ..s.clone()
        },
        |_| vec![0.0; n],
    )
    .unwrap_err();
    assert!(matches!(e, ReflexError::InvalidSetting { .. }), "{e}");
    assert!(matches!(
        TensionPulse::half_sine(&model, &["vastus"], 0.1, 0.0, 0.1),
        Err(ReflexError::UnknownMuscle { .. })
    ));
    assert!(TensionPulse::half_sine(&model, &FEMORAL, 1.5, 0.0, 0.1).is_err());
}

/// Rajagopal 2016 (the knee of the full-body model): flexion is positive and the patella is a
/// coupled coordinate of the knee. The same quadriceps pulse extends the knee (the angle
/// decreases toward 0), with the flexion sign inferred from the knee's range.
#[test]
fn rajagopal_knee_with_coupled_patella_extends() {
    let model = Model::import(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../assets/opensim/rajagopal2016/Rajagopal2016.osim"
    ))
    .unwrap();
    let s = ReflexSettings {
        pose: vec![
            ("hip_flexion_r".into(), 90.0),
            ("hip_flexion_l".into(), 90.0),
            ("knee_angle_r".into(), 90.0),
            ("knee_angle_l".into(), 90.0),
        ],
        ..short()
    };
    let quad = ["recfem_r", "vasint_r", "vaslat_r", "vasmed_r"];
    let pulse = TensionPulse::half_sine(&model, &quad, 0.1, 0.02, 0.1).unwrap();
    let r = simulate_reflex(&model, &s, |t| pulse.tensions(t)).unwrap();
    eprintln!(
        "Rajagopal quadriceps 10% F0: start {:.2}°, peak extension {:.2}° at {:.3} s",
        r.initial_knee_deg, r.peak_extension_deg, r.peak_time
    );
    assert!(finite(&r));
    assert!(r.knee_flexion_positive);
    let lowest = r.knee_angle_deg.iter().copied().fold(f64::MAX, f64::min);
    assert!(
        lowest < r.initial_knee_deg - 10.0,
        "angle falls toward 0: {lowest}"
    );
    assert!(r.peak_extension_deg > 10.0);
}
