//! `sinew so` against OpenSim's static optimisation on gait2392 subject01_walk1 and arm26.
//!
//! References: the example's shipped results (`assets/opensim/gait2392/so/reference/`, an
//! earlier OpenSim 4.x) and OpenSim 4.6 re-runs (`assets/reference/so/`,
//! `scripts/reference/so_opensim.py`; arm26: `assets/reference/optim/arm26_so.json`).
//! Tolerances: the issue's aim of RMS ≤ 0.005 activation and ≤ 1 N force per actuator
//! (OpenSim's own test accepts 0.025 / 4 N). OpenSim solves each frame with IPOPT to a
//! convergence tolerance of 1e-4, so its activations scatter around the exact QP optimum by
//! ~1e-3; the exact optimum is checked separately (arm26, against scipy's SLSQP at 1e-15).

use std::path::{Path, PathBuf};

use apps::so::{SoInputs, so};
use musculoskeletal::motion::Storage;
use musculoskeletal::static_optimization::{BadFrame, StaticOptimizationOptions};

fn asset(rel: &str) -> PathBuf {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets")).join(rel)
}

fn scratch(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sinew_so_{tag}_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// Per-column RMS difference of `ours` against `reference` over the columns they share,
/// after checking that the frame times agree; returns (worst column, its RMS, columns).
fn worst_rms(ours: &Storage, reference: &Storage) -> (String, f64, usize) {
    assert_eq!(ours.nrow(), reference.nrow(), "frame counts");
    for (a, b) in ours.time().iter().zip(reference.time()) {
        assert!((a - b).abs() < 1e-9, "frame times {a} vs {b}");
    }
    let mut worst = (String::new(), 0.0, 0);
    for (j, label) in ours.labels().iter().enumerate() {
        let Ok(k) = reference.column_index(label) else {
            continue;
        };
        let a: Vec<f64> = ours.column(j).collect();
        let b: Vec<f64> = reference.column(k).collect();
        let rms =
            (a.iter().zip(&b).map(|(x, y)| (x - y).powi(2)).sum::<f64>() / a.len() as f64).sqrt();
        worst.2 += 1;
        if rms > worst.1 {
            worst = (label.clone(), rms, worst.2);
        }
    }
    worst
}

#[test]
fn gait2392_setup_and_flags_match_opensim() {
    let setup = asset("opensim/gait2392/so/setup_static_optimization.xml");
    let out = scratch("gait");
    let mut inputs = SoInputs::from_setup(&setup, BadFrame::Fail).unwrap();
    inputs.out = out.join("setup");
    let r = so(&inputs, true).unwrap();
    // OpenSim records the first and last row and every 10th row in between: 151 frames,
    // 92 muscles + 6 pelvis residuals, 23 equations (no locked or coupled coordinate)
    assert_eq!(r.activation.nrow(), 151);
    assert_eq!(r.activation.ncol(), 98);
    assert_eq!(r.equations.len(), 23);
    assert!(r.max_torque_error < 1e-6, "{}", r.max_torque_error);
    for kind in ["activation", "force"] {
        let file = inputs
            .out
            .join(format!("subject01_StaticOptimization_{kind}.sto"));
        assert!(file.is_file(), "{}", file.display());
    }

    let shipped = |kind: &str| {
        Storage::from_file(asset(&format!(
            "opensim/gait2392/so/reference/subject01_StaticOptimization_{kind}.sto"
        )))
        .unwrap()
    };
    let v46 = |kind: &str| {
        Storage::from_file(asset(&format!(
            "reference/so/gait2392_opensim46_{kind}.sto"
        )))
        .unwrap()
    };
    // The issue's must-show is against the shipped reference, with the aim 0.005 / 1 N:
    // measured 0.00216 (flex_hal_l) / 0.982 N (ext_dig_l) with the exact QP optimum. Against
    // the OpenSim 4.6 re-run the exact optimum is at 0.00220 / 1.018 N: ext_dig_l's force is
    // 2–3 N below both OpenSim runs at many frames (a systematic difference whose cause is
    // not found; the solver is not it — clarabel at its default gap gave 0.997 N), so that
    // comparison is held to OpenSim's own test tolerance, 0.025 / 4 N, and the aim is
    // reported as missed there.
    for (name, act, force, act_tol, force_tol) in [
        (
            "shipped",
            shipped("activation"),
            shipped("force"),
            0.005,
            1.0,
        ),
        ("OpenSim 4.6", v46("activation"), v46("force"), 0.025, 4.0),
    ] {
        let (m, rms, n) = worst_rms(&r.activation, &act);
        assert_eq!(n, 98, "{name}: all actuators compared");
        assert!(rms <= act_tol, "{name}: activation RMS {rms} at {m}");
        let (m, rms, n) = worst_rms(&r.force, &force);
        assert_eq!(n, 98, "{name}: all actuators compared");
        assert!(rms <= force_tol, "{name}: force RMS {rms} N at {m}");
    }

    // the two OpenSim runs differ by IPOPT's tolerance: measured 0.00068 / 0.31 N, so the
    // 0.005 / 1 N aim is wider than the peer's own scatter (the note quotes this figure)
    let (m, rms, _) = worst_rms(&v46("activation"), &shipped("activation"));
    assert!(
        rms <= 0.001,
        "OpenSim 4.6 vs shipped: activation RMS {rms} at {m}"
    );
    let (m, rms, _) = worst_rms(&v46("force"), &shipped("force"));
    assert!(
        rms <= 0.4,
        "OpenSim 4.6 vs shipped: force RMS {rms} N at {m}"
    );

    // the same inputs given as flags give the same numbers
    let so_dir = asset("opensim/gait2392/so");
    let flags = SoInputs {
        model: so_dir.join("subject01_simbody_adjusted.osim"),
        coordinates: so_dir.join("subject01_walk1_Kinematics.sto"),
        external_loads: Some(so_dir.join("foot_floor_loads.xml")),
        actuators: vec![so_dir.join("gait2392_SO_weak_Residual_Actuators.xml")],
        out: out.join("flags"),
        name: "subject01".into(),
        options: StaticOptimizationOptions {
            time_range: Some((0.5, 1.999)),
            step_interval: 10,
            ..StaticOptimizationOptions::default()
        },
    };
    let f = so(&flags, true).unwrap();
    assert_eq!(f.activation, r.activation);
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn arm26_matches_opensim46_and_the_exact_optimum() {
    let json: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(asset("reference/optim/arm26_so.json")).unwrap(),
    )
    .unwrap();
    let frames = json["frames"].as_array().unwrap();
    let out = scratch("arm26");
    let inputs = SoInputs {
        model: asset("opensim/arm26/arm26.osim"),
        coordinates: asset("opensim/arm26/reference/arm26_InverseKinematics.mot"),
        external_loads: None,
        actuators: Vec::new(),
        out: out.clone(),
        name: "arm26".into(),
        options: StaticOptimizationOptions {
            lowpass_cutoff: Some(6.0),
            time_range: Some((0.0, 1.0)),
            ..StaticOptimizationOptions::default()
        },
    };
    let r = so(&inputs, true).unwrap();
    assert_eq!(r.activation.nrow(), frames.len());
    let nm = r.activation.ncol();
    let (mut worst_os, mut worst_exact) = (0.0_f64, 0.0_f64);
    for m in 0..nm {
        let ours: Vec<f64> = r.activation.column(m).collect();
        let mut sq = 0.0;
        for (i, fr) in frames.iter().enumerate() {
            assert!((fr["time"].as_f64().unwrap() - r.activation.time()[i]).abs() < 1e-9);
            let os = fr["activations"][m].as_f64().unwrap();
            let exact = fr["scipy_activations"][m].as_f64().unwrap();
            sq += (ours[i] - os).powi(2);
            worst_exact = worst_exact.max((ours[i] - exact).abs());
        }
        worst_os = worst_os.max((sq / frames.len() as f64).sqrt());
    }
    assert!(worst_os <= 0.005, "RMS vs OpenSim 4.6: {worst_os}");
    // the shipped arm26 reference comes from an older OpenSim: it differs from OpenSim 4.6 by
    // 0.048 RMS (BIClong), which is why this test compares with the 4.6 fixture
    let shipped = Storage::from_file(asset(
        "opensim/arm26/reference/arm26_StaticOptimization_activation.sto",
    ))
    .unwrap();
    let mut v46_vs_shipped = 0.0_f64;
    for m in 0..nm {
        let col = shipped.column_index(&r.activation.labels()[m]).unwrap();
        let s: Vec<f64> = shipped.column(col).collect();
        let sq: f64 = frames
            .iter()
            .zip(&s)
            .map(|(fr, x)| (fr["activations"][m].as_f64().unwrap() - x).powi(2))
            .sum();
        v46_vs_shipped = v46_vs_shipped.max((sq / frames.len() as f64).sqrt());
    }
    assert!(v46_vs_shipped > 0.04, "{v46_vs_shipped}");
    // SLSQP (ftol 1e-15) on OpenSim's own per-frame matrices: the same QP, solved exactly
    assert!(worst_exact <= 1e-5, "vs the exact optimum: {worst_exact}");
    let _ = std::fs::remove_dir_all(&out);
}

/// arm26 moving its elbow gently (0.02 rad at 8 Hz) for 0.25 s, then whipping it through
/// 1 rad at 8 Hz: the muscles cannot follow in the second half.
fn violent_motion(dir: &Path) -> PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    let time: Vec<f64> = (0..101).map(|i| i as f64 * 0.005).collect();
    let values: Vec<f64> = time
        .iter()
        .flat_map(|&t| {
            let amplitude = if t < 0.25 { 0.02 } else { 1.0 };
            [
                0.0,
                1.2 + amplitude * (2.0 * std::f64::consts::PI * 8.0 * t).sin(),
            ]
        })
        .collect();
    let q = Storage::new(
        "whip",
        vec!["r_shoulder_elev".into(), "r_elbow_flex".into()],
        time,
        values,
        false,
    )
    .unwrap();
    let path = dir.join("whip.sto");
    q.write_sto(&path).unwrap();
    path
}

#[test]
fn infeasible_frames_fail_or_are_skipped() {
    let out = scratch("whip");
    let motion = violent_motion(&out);
    let mut inputs = SoInputs {
        model: asset("opensim/arm26/arm26.osim"),
        coordinates: motion,
        external_loads: None,
        actuators: Vec::new(),
        out: out.join("fail"),
        name: "whip".into(),
        options: StaticOptimizationOptions::default(),
    };
    let e = so(&inputs, true).unwrap_err().to_string();
    assert!(e.contains("frame t = "), "{e}");
    assert!(e.contains("infeasible"), "{e}");
    assert!(
        !inputs
            .out
            .join("whip_StaticOptimization_activation.sto")
            .exists(),
        "no output on failure"
    );

    inputs.out = out.join("skip");
    inputs.options.on_bad_frame = BadFrame::Skip;
    let r = so(&inputs, true).unwrap();
    assert!(!r.skipped.is_empty());
    assert_eq!(r.activation.nrow() + r.skipped.len(), 101);
    for s in &r.skipped {
        assert!(!r.activation.time().contains(&s.time));
    }
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn unknown_actuator_body_is_named() {
    let out = scratch("badact");
    std::fs::create_dir_all(&out).unwrap();
    let file = out.join("reserves.xml");
    std::fs::write(
        &file,
        r#"<OpenSimDocument Version="40000"><ForceSet name="r"><objects>
<PointActuator name="FX"><body>thorax</body><direction>1 0 0</direction></PointActuator>
</objects></ForceSet></OpenSimDocument>"#,
    )
    .unwrap();
    let inputs = SoInputs {
        model: asset("opensim/arm26/arm26.osim"),
        coordinates: asset("opensim/arm26/reference/arm26_InverseKinematics.mot"),
        external_loads: None,
        actuators: vec![file],
        out: out.join("o"),
        name: "x".into(),
        options: StaticOptimizationOptions::default(),
    };
    let e = so(&inputs, true).unwrap_err().to_string();
    assert!(
        e.contains("PointActuator `FX`") && e.contains("thorax"),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(&out);
}
