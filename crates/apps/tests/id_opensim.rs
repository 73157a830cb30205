//! `sinew id` against OpenSim 4.6 and the shipped OpenSim references (fixtures and their
//! provenance: `assets/reference/musculoskeletal/README.md`).
#![allow(clippy::print_stderr)]

use std::path::Path;

use apps::loads::LoadSource;
use musculoskeletal::Model;
use musculoskeletal::motion::Storage;

const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../");

fn path(p: &str) -> String {
    format!("{ROOT}{p}")
}

fn run_id(
    model: &str,
    coords: &str,
    loads: Option<&str>,
    cutoff: Option<f64>,
    range: Option<(f64, f64)>,
) -> Storage {
    let model = Model::import(path(model)).unwrap();
    let motion = Storage::from_file(path(coords)).unwrap();
    let lp = loads.map(path);
    let src = LoadSource::new(&model, lp.as_deref().map(Path::new)).unwrap();
    musculoskeletal::tools::inverse_dynamics(
        &model,
        &motion,
        cutoff,
        range,
        &|t, q| src.at(&model, t, q),
        &|_| {},
    )
    .unwrap()
}

/// Per column (RMS, max |Δ|) of `ours` against `reference` on the common leading rows, which
/// must have the same times.
fn differences(ours: &Storage, reference: &str) -> Vec<(String, f64, f64)> {
    let r = Storage::from_file(path(reference)).unwrap();
    let n = ours.nrow().min(r.nrow());
    for i in 0..n {
        assert!(
            (ours.time()[i] - r.time()[i]).abs() < 1e-6,
            "row {i}: t {} vs {}",
            ours.time()[i],
            r.time()[i]
        );
    }
    let mut out = Vec::new();
    for (j, label) in ours.labels().iter().enumerate() {
        let Ok(k) = r.column_index(label) else {
            continue;
        };
        let (mut ss, mut mx) = (0.0f64, 0.0f64);
        for i in 0..n {
            let d = ours.row(i).unwrap()[j] - r.row(i).unwrap()[k];
            ss += d * d;
            mx = mx.max(d.abs());
        }
        out.push((label.clone(), (ss / n as f64).sqrt(), mx));
    }
    assert!(!out.is_empty(), "no common columns with {reference}");
    out
}

/// gait2392 subject01_walk1 with its GRF and the 6 Hz filter. Against OpenSim 4.6 run on the
/// same setup the pipeline (padding, IIR, GCV spline, loads, RNEA) is the same arithmetic, so
/// the difference is rounding, well below the 8 decimals OpenSim prints (1e-6 N·m).
/// Against the 2012 reference shipped with the data we must stay within OpenSim's own testGait
/// tolerance (RMS 2 N·m); OpenSim 4.6 itself differs from it by up to 0.84 RMS.
#[test]
fn gait2392_id_reproduces_opensim() {
    let tau = run_id(
        "assets/opensim/gait2392/subject01_simbody.osim",
        "assets/opensim/gait2392/subject01_walk1_ik.mot",
        Some("assets/opensim/gait2392/subject01_walk1_grf.xml"),
        Some(6.0),
        Some((0.4, 1.6)),
    );
    assert_eq!(tau.nrow(), 73);
    for (c, rms, max) in differences(
        &tau,
        "assets/reference/musculoskeletal/gait2392_id_opensim46.sto",
    ) {
        assert!(max < 1e-6, "{c}: max {max:e} (rms {rms:e}) vs OpenSim 4.6");
    }
    let vs_ref = differences(
        &tau,
        "assets/opensim/gait2392/reference/InverseDynamicsOutput.sto",
    );
    let worst = vs_ref.iter().fold(0.0f64, |a, c| a.max(c.1));
    eprintln!("gait2392 vs shipped reference: worst column RMS {worst:.4} N·m");
    for (c, rms, _) in &vs_ref {
        assert!(*rms < 2.0, "{c}: RMS {rms} vs reference");
    }
}

/// arm26 elbow flexion, unfiltered, no loads: the shipped reference is OpenSim's unfiltered
/// output (printed to 8 decimals), so agreement to 1e-6 N·m.
#[test]
fn arm26_id_reproduces_opensim() {
    let tau = run_id(
        "assets/opensim/arm26/arm26.osim",
        "assets/opensim/arm26/reference/arm26_InverseKinematics.mot",
        None,
        None,
        None,
    );
    assert_eq!(tau.nrow(), 121);
    for (c, rms, max) in differences(
        &tau,
        "assets/opensim/arm26/reference/arm26_InverseDynamics.sto",
    ) {
        assert!(max < 1e-6, "{c}: max {max:e} (rms {rms:e})");
    }
}

/// walk3d (Rajagopal-derived, patella couplers, 1 kHz) with its GRF, 6 Hz: against the
/// shipped `id_walk.sto`, within OpenSim's testGait tolerance (RMS 2 N·m / N).
#[test]
fn walk3d_id_within_opensim_tolerance() {
    let tau = run_id(
        "assets/opensim/walk3d/subject_walk_scaled.osim",
        "assets/opensim/walk3d/coordinates.sto",
        Some("assets/opensim/walk3d/grf_walk.xml"),
        Some(6.0),
        Some((0.45, 1.8)),
    );
    let d = differences(&tau, "assets/opensim/walk3d/reference/id_walk.sto");
    let worst = d.iter().fold(0.0f64, |a, c| a.max(c.1));
    eprintln!("walk3d vs id_walk.sto: worst column RMS {worst:.4}");
    for (c, rms, _) in &d {
        assert!(*rms < 2.0, "{c}: RMS {rms}");
    }
}
