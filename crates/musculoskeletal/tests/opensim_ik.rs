//! Marker inverse kinematics against OpenSim: gait2392 `subject01_walk1.trc` with
//! `subject01_Setup_IK.xml` and arm26 elbow flexion, compared with OpenSim 4.6's
//! InverseKinematicsTool on the same files (fixtures from `scripts/reference/ik_opensim.py`)
//! and with the reference `.mot` files shipped with the models; setup parsing; bad input.
//!
//! Every test solves whole trials (121 frames each); the dev-profile run takes well under a
//! second per trial.
#![allow(clippy::print_stderr)]

use std::path::{Path, PathBuf};

use musculoskeletal::Model;
use musculoskeletal::MusculoskeletalError;
use musculoskeletal::ik::{
    BadFrame, CoordinateTarget, IkData, IkOptions, IkProblem, IkSolution, IkTaskSet,
    InverseKinematicsSetup, solve,
};
use musculoskeletal::motion::{MarkerData, Storage};

const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../");

fn asset(p: &str) -> PathBuf {
    PathBuf::from(format!("{ROOT}assets/{p}"))
}

fn gait_setup() -> InverseKinematicsSetup {
    InverseKinematicsSetup::from_file(asset("opensim/gait2392/subject01_Setup_IK.xml")).unwrap()
}

fn gait() -> (Model, MarkerData, InverseKinematicsSetup) {
    let model = Model::import(asset("opensim/gait2392/subject01_simbody.osim")).unwrap();
    let trc = MarkerData::from_file(asset("opensim/gait2392/subject01_walk1.trc")).unwrap();
    (model, trc, gait_setup())
}

fn options(setup: &InverseKinematicsSetup) -> IkOptions {
    IkOptions {
        accuracy: setup.accuracy,
        time_range: setup.time_range,
        ..IkOptions::default()
    }
}

fn arm26_tasks(model: &Model) -> IkTaskSet {
    IkTaskSet::uniform(model.description().markers.iter().map(|m| m.name.as_str()))
}

/// Per coordinate of `ours`: (name, RMS, max |difference|) against `reference` on the rows
/// whose times agree to 1e-6 s (degrees for rotations, metres for translations).
fn differences(model: &Model, ours: &Storage, reference: &Storage) -> Vec<(String, f64, f64)> {
    let mut out = Vec::new();
    for (j, label) in ours.labels().iter().enumerate() {
        let col = reference
            .coordinate_column(label)
            .unwrap_or_else(|| panic!("{label}"));
        let (mut sum, mut max, mut n) = (0.0, 0.0f64, 0);
        for (i, &t) in ours.time().iter().enumerate() {
            let Some(r) = reference.time().iter().position(|&s| (s - t).abs() < 1e-6) else {
                continue;
            };
            let d = ours.row(i).unwrap()[j] - reference.row(r).unwrap()[col];
            sum += d * d;
            max = max.max(d.abs());
            n += 1;
        }
        assert!(n > 0, "no common times for {label}");
        let _ = model;
        out.push((label.clone(), (sum / n as f64).sqrt(), max));
    }
    out
}

/// Asserts RMS ≤ 0.5° per rotation and ≤ 1 mm per translation (the issue's bounds), printing
/// the worst of each kind.
fn assert_close(model: &Model, ours: &Storage, reference: &Storage, what: &str) {
    let d = differences(model, ours, reference);
    let (mut rot, mut tra) = (("", 0.0f64, 0.0f64), ("", 0.0f64, 0.0f64));
    for (name, rms, max) in &d {
        let k = model.coordinate_index(name).unwrap();
        if model.is_rotational(k) {
            assert!(*rms <= 0.5, "{what}: {name} RMS {rms}° (max {max}°)");
            if *rms > rot.1 {
                rot = (name, *rms, *max);
            }
        } else {
            assert!(*rms <= 1e-3, "{what}: {name} RMS {rms} m (max {max} m)");
            if *rms > tra.1 {
                tra = (name, *rms, *max);
            }
        }
    }
    eprintln!(
        "{what}: worst rotation {} RMS {:.4}° (max {:.4}°); worst translation {} RMS {:.3e} m \
         (max {:.3e} m)",
        rot.0, rot.1, rot.2, tra.0, tra.1, tra.2
    );
}

/// OpenSim's q (degrees in its `.mot`) in radians, model order, for the row at `time`.
fn opensim_q(model: &Model, mot: &Storage, time: f64) -> Vec<f64> {
    let r = mot
        .time()
        .iter()
        .position(|&s| (s - time).abs() < 1e-6)
        .unwrap();
    let row = mot.row(r).unwrap();
    model
        .coordinates()
        .iter()
        .enumerate()
        .map(|(k, c)| {
            let v = row[mot.coordinate_column(&c.name).unwrap()];
            if model.is_rotational(k) {
                v.to_radians()
            } else {
                v
            }
        })
        .collect()
}

/// Frame index of the `.trc` at `time`.
fn frame_at(problem: &IkProblem, time: f64) -> usize {
    problem
        .times()
        .iter()
        .position(|&s| (s - time).abs() < 1e-6)
        .unwrap()
}

/// Our marker errors against OpenSim 4.6's, frame by frame: the weighted objective that both
/// minimise is no larger than OpenSim's at its own solution (evaluated by our model, whose
/// marker kinematics agree with OpenSim's to 1e-7 m — checked first), and the unweighted RMS
/// is within 0.01 mm of OpenSim's per frame and no larger on average (the RMS is not the
/// objective, so a frame may trade a µm of RMS for a lower weighted error).
fn assert_errors_no_worse(model: &Model, problem: &IkProblem, ours: &IkSolution, prefix: &str) {
    let mot =
        Storage::from_file(asset(&format!("reference/ik/{prefix}_ik_opensim46.mot"))).unwrap();
    let errors = Storage::from_file(asset(&format!(
        "reference/ik/{prefix}_ik_marker_errors_opensim46.sto"
    )))
    .unwrap();
    let locations = Storage::from_file(asset(&format!(
        "reference/ik/{prefix}_ik_model_marker_locations_opensim46.sto"
    )))
    .unwrap();
    let mut data = IkData::new(model, problem);
    let names: Vec<&str> = problem.marker_names().collect();
    assert_eq!(ours.frames.len(), errors.nrow());
    let (mut fk_worst, mut obj_ratio, mut rms_excess) = (0.0f64, 0.0f64, f64::NEG_INFINITY);
    let (mut sum_ours, mut sum_theirs, mut max_diff) = (0.0, 0.0, 0.0f64);
    for (i, f) in ours.frames.iter().enumerate() {
        assert!((errors.time()[i] - f.time).abs() < 1e-6);
        let q = opensim_q(model, &mot, f.time);
        // forward kinematics of the markers at OpenSim's solution
        let x = problem.marker_positions(model, &mut data, &q).unwrap();
        let row = locations.row(i).unwrap();
        for (m, name) in names.iter().enumerate() {
            for (c, axis) in ["_tx", "_ty", "_tz"].iter().enumerate() {
                let j = locations.column_index(&format!("{name}{axis}")).unwrap();
                fk_worst = fk_worst.max((x[m][c] - row[j]).abs());
            }
        }
        let theirs = problem
            .objective(model, &mut data, frame_at(problem, f.time), &q)
            .unwrap();
        assert!(
            f.objective <= theirs * (1.0 + 1e-9),
            "{prefix} t = {}: objective {} > OpenSim's {}",
            f.time,
            f.objective,
            theirs
        );
        obj_ratio = obj_ratio.max(f.objective / theirs);
        let their_rms = errors.row(i).unwrap()[1];
        rms_excess = rms_excess.max(f.rms - their_rms);
        assert!(
            f.rms <= their_rms + 1e-5,
            "{prefix} t = {}: RMS {} vs OpenSim {}",
            f.time,
            f.rms,
            their_rms
        );
        sum_ours += f.rms;
        sum_theirs += their_rms;
        max_diff = max_diff.max((f.max - errors.row(i).unwrap()[2]).abs());
    }
    assert!(
        fk_worst < 1e-7,
        "{prefix}: marker kinematics differ by {fk_worst} m"
    );
    assert!(
        sum_ours <= sum_theirs * (1.0 + 1e-6),
        "{prefix}: mean RMS {sum_ours} > {sum_theirs}"
    );
    eprintln!(
        "{prefix}: marker FK at OpenSim's q within {fk_worst:.2e} m; objective ours/OpenSim ≤ \
         {obj_ratio:.6}; RMS ours − OpenSim ≤ {:.2e} m per frame; mean RMS {:.4} mm vs {:.4} mm; \
         largest-error difference ≤ {max_diff:.2e} m",
        rms_excess,
        sum_ours / ours.frames.len() as f64 * 1e3,
        sum_theirs / ours.frames.len() as f64 * 1e3
    );
}

#[test]
fn setup_parses_with_opensim_defaults() {
    let s = gait_setup();
    assert_eq!(s.name, "subject01");
    assert_eq!(s.accuracy, 1e-5);
    assert_eq!(s.constraint_weight, 20.0);
    assert_eq!(s.time_range, (0.5, 2.5));
    assert!(s.report_errors);
    assert_eq!(s.tasks.markers.len(), 31);
    assert!(s.tasks.markers.iter().all(|m| m.apply));
    assert_eq!(
        s.tasks
            .markers
            .iter()
            .find(|m| m.name == "R.ASIS")
            .unwrap()
            .weight,
        10.0
    );
    assert_eq!(s.tasks.coordinates.len(), 4);
    for c in &s.tasks.coordinates {
        assert_eq!(
            (c.weight, c.target),
            (1000.0, CoordinateTarget::DefaultValue)
        );
    }
    let dir = asset("opensim/gait2392");
    assert_eq!(
        s.model_file.as_deref(),
        Some(dir.join("subject01_simbody.osim").as_path())
    );
    assert_eq!(
        s.marker_file.as_deref(),
        Some(dir.join("subject01_walk1.trc").as_path())
    );
    assert_eq!(s.coordinate_file, None);
    assert_eq!(
        s.output_motion_file.as_deref(),
        Some(dir.join("subject01_walk1_ik.mot").as_path())
    );
    assert_eq!(
        s.marker_errors_file(),
        dir.join("./").join("subject01_ik_marker_errors.sto")
    );
    // OpenSim's defaults for what a setup leaves out
    let text = r#"<OpenSimDocument Version="40000"><InverseKinematicsTool name="t">
        <IKTaskSet><objects>
          <IKMarkerTask name="a"/>
          <IKCoordinateTask name="k"><value_type>manual_value</value_type><value>0.25</value></IKCoordinateTask>
        </objects></IKTaskSet></InverseKinematicsTool></OpenSimDocument>"#;
    let d = InverseKinematicsSetup::parse(text, Path::new("/x/setup.xml")).unwrap();
    assert_eq!(d.constraint_weight, f64::INFINITY);
    assert_eq!(d.accuracy, 1e-5);
    assert_eq!(d.time_range, (f64::NEG_INFINITY, f64::INFINITY));
    assert!(d.report_errors && !d.report_marker_locations);
    assert_eq!(
        (d.tasks.markers[0].apply, d.tasks.markers[0].weight),
        (true, 0.0)
    );
    assert_eq!(
        d.tasks.coordinates[0].target,
        CoordinateTarget::ManualValue(0.25)
    );
    assert_eq!(d.results_directory, PathBuf::from("/x"));
}

#[test]
fn setup_errors_name_file_line_and_element() {
    let bad = [
        ("<time_range>2 1</time_range>", "time_range"),
        ("<accuracy>0</accuracy>", "accuracy"),
        (
            "<IKTaskSet><objects><IKCoordinateTask name=\"k\"><value_type>guess</value_type>\
             </IKCoordinateTask></objects></IKTaskSet>",
            "value_type",
        ),
        (
            "<IKTaskSet><objects><IKMarkerTask name=\"a\"><weight>-1</weight></IKMarkerTask>\
             </objects></IKTaskSet>",
            "weight",
        ),
        (
            "<IKTaskSet><objects><IKOrientationTask name=\"a\"/></objects></IKTaskSet>",
            "IKOrientationTask",
        ),
    ];
    for (inner, element) in bad {
        let text = format!("<InverseKinematicsTool name=\"t\">\n{inner}\n</InverseKinematicsTool>");
        let e = InverseKinematicsSetup::parse(&text, Path::new("s.xml")).unwrap_err();
        let msg = e.to_string();
        assert!(
            matches!(e, MusculoskeletalError::Element { line: 2, .. }),
            "{msg}"
        );
        assert!(
            msg.starts_with("s.xml:2:") && msg.contains(element),
            "{msg}"
        );
    }
    let e = InverseKinematicsSetup::parse("<AnalyzeTool/>", Path::new("s.xml")).unwrap_err();
    assert!(e.to_string().contains("InverseKinematicsTool"), "{e}");
}

/// gait2392 with OpenSim's example setup: coordinates against the shipped reference `.mot`
/// (an older OpenSim's output) and against OpenSim 4.6 on the same files, within the issue's
/// 0.5° / 1 mm RMS; marker errors no worse than OpenSim 4.6's.
#[test]
fn gait2392_subject01_walk1() {
    let (model, trc, setup) = gait();
    let problem = IkProblem::new(&model, &trc, &setup.tasks, None).unwrap();
    assert_eq!(problem.nmarker(), 31);
    let s = solve(&model, &problem, &options(&setup), &|_| {}).unwrap();
    assert_eq!(s.frames.len(), 121);
    assert!(s.skipped.is_empty() && s.missing.is_empty() && s.unobserved.is_empty());
    let q = &s.coordinates;
    assert_eq!(q.name(), "Coordinates");
    assert!(q.in_degrees());
    let names: Vec<&str> = model
        .coordinates()
        .iter()
        .map(|c| c.name.as_str())
        .collect();
    assert_eq!(q.labels(), names.as_slice());
    assert!((q.time()[0] - 0.5).abs() < 1e-12 && (q.time()[120] - 2.5).abs() < 1e-12);
    let shipped =
        Storage::from_file(asset("opensim/gait2392/reference/subject01_walk1_ik.mot")).unwrap();
    assert!(shipped.in_degrees());
    assert_close(
        &model,
        q,
        &shipped,
        "gait2392 vs reference/subject01_walk1_ik.mot",
    );
    let os46 = Storage::from_file(asset("reference/ik/gait2392_ik_opensim46.mot")).unwrap();
    assert_close(&model, q, &os46, "gait2392 vs OpenSim 4.6");
    assert_errors_no_worse(&model, &problem, &s, "gait2392");
    // the written .mot reads back, in degrees, with OpenSim's header keys
    let dir = tempdir("gait");
    let out = dir.join("walk_ik.mot");
    q.write_sto_protecting(&out, &[]).unwrap();
    let back = Storage::from_file(&out).unwrap();
    assert!(back.in_degrees() && back.nrow() == 121 && back.labels() == q.labels());
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(text.starts_with("Coordinates\nversion=1\nnRows=121\nnColumns=24\ninDegrees=yes\n"));
    let errors = s.marker_errors().unwrap();
    assert_eq!(
        errors.labels(),
        [
            "total_squared_error",
            "marker_error_RMS",
            "marker_error_max"
        ]
    );
    // never over an input
    let e = q.write_sto_protecting(&out, &[out.as_path()]).unwrap_err();
    assert!(e.to_string().contains("refusing to overwrite"), "{e}");
    let _ = std::fs::remove_dir_all(dir);
}

/// arm26 elbow flexion (every model marker at weight 1, no setup): against the shipped
/// reference and OpenSim 4.6.
#[test]
fn arm26_elbow_flexion() {
    let a = "opensim/arm26/";
    let model = Model::import(asset(&format!("{a}arm26.osim"))).unwrap();
    let trc = MarkerData::from_file(asset(&format!("{a}arm26_elbow_flex.trc"))).unwrap();
    let problem = IkProblem::new(&model, &trc, &arm26_tasks(&model), None).unwrap();
    let s = solve(&model, &problem, &IkOptions::default(), &|_| {}).unwrap();
    assert_eq!(s.frames.len(), 121);
    let shipped =
        Storage::from_file(asset(&format!("{a}reference/arm26_InverseKinematics.mot"))).unwrap();
    assert_close(&model, &s.coordinates, &shipped, "arm26 vs reference");
    let os46 = Storage::from_file(asset("reference/ik/arm26_ik_opensim46.mot")).unwrap();
    assert_close(&model, &s.coordinates, &os46, "arm26 vs OpenSim 4.6");
    // the flexion actually happens: from about 0° to about 90° and more
    let elbow = s.coordinates.column_by_label("r_elbow_flex").unwrap();
    let (lo, hi) = elbow
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), &v| (a.min(v), b.max(v)));
    assert!(lo < 5.0 && hi > 90.0, "{lo} .. {hi}");
    assert_errors_no_worse(&model, &problem, &s, "arm26");
}

/// arm26 text with r_shoulder_elev locked and, if `clamp`, r_elbow_flex clamped to
/// [0.3, 2.2689] rad with default 0.3 (the variant `ik_opensim.py` solves with OpenSim 4.6).
fn arm26_variant(clamp: bool) -> Model {
    let path = asset("opensim/arm26/arm26.osim");
    let mut text = std::fs::read_to_string(&path).unwrap();
    let edit = |text: &mut String, coordinate: &str, from: &str, to: &str| {
        let start = text
            .find(&format!("<Coordinate name=\"{coordinate}\">"))
            .unwrap();
        let at = start + text[start..].find(from).unwrap();
        text.replace_range(at..at + from.len(), to);
    };
    edit(
        &mut text,
        "r_shoulder_elev",
        "<locked>false</locked>",
        "<locked>true</locked>",
    );
    if clamp {
        edit(
            &mut text,
            "r_elbow_flex",
            "<clamped>false</clamped>",
            "<clamped>true</clamped>",
        );
        edit(&mut text, "r_elbow_flex", "<range>0 ", "<range>0.3 ");
        edit(
            &mut text,
            "r_elbow_flex",
            "<default_value>0</default_value>",
            "<default_value>0.3</default_value>",
        );
    }
    let desc = musculoskeletal::osim::import_str(&text, &path).unwrap();
    let c = desc.coordinate("r_elbow_flex").unwrap();
    assert_eq!(
        c.clamped && c.range[0] == 0.3 && c.default_value == 0.3,
        clamp
    );
    assert!(desc.coordinate("r_shoulder_elev").unwrap().locked);
    Model::new(desc).unwrap()
}

/// Locked coordinates are held at their default value; clamped ones stay in range, on the
/// bound exactly where the unconstrained optimum lies beyond it (OpenSim's L-BFGS-B stops a
/// little inside there — its gap is printed — at a higher objective, checked), and equal to
/// the unclamped solution elsewhere.
#[test]
fn arm26_locked_and_clamped() {
    let model = arm26_variant(true);
    let trc = MarkerData::from_file(asset("opensim/arm26/arm26_elbow_flex.trc")).unwrap();
    let problem = IkProblem::new(&model, &trc, &arm26_tasks(&model), None).unwrap();
    assert_eq!(
        problem.free_coordinates(&model).collect::<Vec<_>>(),
        ["r_elbow_flex"]
    );
    let s = solve(&model, &problem, &IkOptions::default(), &|_| {}).unwrap();
    let shoulder = s.coordinates.column_by_label("r_shoulder_elev").unwrap();
    assert!(shoulder.iter().all(|&v| v == 0.0));
    let elbow = s.coordinates.column_by_label("r_elbow_flex").unwrap();
    let bound = 0.3f64.to_degrees();
    assert!(elbow.iter().all(|&v| v >= bound - 1e-12));
    let on_bound = elbow.iter().filter(|&&v| (v - bound).abs() < 1e-9).count();
    assert!(on_bound >= 10, "{on_bound} frames on the bound");
    let os46 = Storage::from_file(asset("reference/ik/arm26_clamped_ik_opensim46.mot")).unwrap();
    let theirs = os46.column_by_label("r_elbow_flex").unwrap();
    let (mut worst, mut gap): (f64, f64) = (0.0, 0.0);
    for (i, (&a, &b)) in elbow.iter().zip(&theirs).enumerate() {
        assert!(b >= bound - 1e-6, "OpenSim leaves the range at row {i}");
        if (a - bound).abs() < 1e-9 {
            gap = gap.max(b - bound);
        }
        worst = worst.max((a - b).abs());
    }
    assert_close(
        &model,
        &s.coordinates,
        &os46,
        "arm26 clamped vs OpenSim 4.6",
    );
    assert_errors_no_worse(&model, &problem, &s, "arm26_clamped");
    // away from the bound, the clamped problem has the solution of the unclamped one
    let free = arm26_variant(false);
    let fp = IkProblem::new(&free, &trc, &arm26_tasks(&free), None).unwrap();
    let fs = solve(&free, &fp, &IkOptions::default(), &|_| {}).unwrap();
    let free_elbow = fs.coordinates.column_by_label("r_elbow_flex").unwrap();
    let mut compared = 0;
    for i in 0..elbow.len() {
        if free_elbow[i] > bound + 0.5 {
            assert!((elbow[i] - free_elbow[i]).abs() < 1e-6, "row {i}");
            compared += 1;
        } else if free_elbow[i] < bound {
            assert!((elbow[i] - bound).abs() < 1e-9, "row {i}");
        }
    }
    assert!(compared > 50);
    eprintln!(
        "arm26 clamped: {on_bound} frames on the bound (OpenSim up to {gap:.4}° inside); max \
         |ours − OpenSim| {worst:.4}°; {compared} frames equal to the unclamped solution"
    );
}

fn tempdir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sinew-ik-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The arm26 `.trc` with marker `marker` blank in the frames `frames` (0-based data rows).
fn arm26_trc_with_gaps(marker: usize, frames: &[usize]) -> MarkerData {
    let path = asset("opensim/arm26/arm26_elbow_flex.trc");
    let text = std::fs::read_to_string(&path).unwrap();
    let mut out = String::new();
    let mut row = 0;
    for (n, line) in text.lines().enumerate() {
        if n >= 6 && !line.trim().is_empty() {
            let mut f: Vec<&str> = line.split('\t').collect();
            if frames.contains(&row) {
                // blank in the first gap frame, NaN in the others: both mean "missing"
                let missing = if row == frames[0] { "" } else { "NaN" };
                for c in 0..3 {
                    f[2 + 3 * marker + c] = missing;
                }
            }
            out.push_str(&f.join("\t"));
            row += 1;
        } else {
            out.push_str(line);
        }
        out.push('\n');
    }
    MarkerData::parse(&out, Path::new("gaps.trc")).unwrap()
}

/// A missing marker that leaves a coordinate undetermined makes a bad frame: `fail` names the
/// file, the frame, its time, the coordinate and the marker; `skip` leaves the frame out and
/// solves the rest as before. A marker missing while others still determine every coordinate
/// is dropped for that frame (OpenSim) and listed.
#[test]
fn missing_markers_and_bad_frames() {
    let model = Model::import(asset("opensim/arm26/arm26.osim")).unwrap();
    let tasks = arm26_tasks(&model);
    // r_radius_styloid is the only marker on the forearm: without it the elbow is free
    let trc = arm26_trc_with_gaps(2, &[40, 41]);
    assert!(trc.position(40, 2).is_none());
    let problem = IkProblem::new(&model, &trc, &tasks, None).unwrap();
    let e = solve(&model, &problem, &IkOptions::default(), &|_| {}).unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("gaps.trc: frame 41 (t = 0.3333")
            && msg.contains("r_elbow_flex")
            && msg.contains("r_radius_styloid"),
        "{msg}"
    );
    let skip = IkOptions {
        on_bad_frame: BadFrame::Skip,
        ..IkOptions::default()
    };
    let s = solve(&model, &problem, &skip, &|_| {}).unwrap();
    assert_eq!(s.frames.len(), 119);
    assert_eq!(s.skipped.len(), 2);
    assert_eq!(s.skipped[0].frame_number, 41);
    assert_eq!(s.missing.len(), 2);
    assert!(
        s.coordinates
            .time()
            .iter()
            .all(|t| (t - 40.0 / 120.0).abs() > 1e-9)
    );
    let full = MarkerData::from_file(asset("opensim/arm26/arm26_elbow_flex.trc")).unwrap();
    let fp = IkProblem::new(&model, &full, &tasks, None).unwrap();
    let reference = solve(&model, &fp, &IkOptions::default(), &|_| {}).unwrap();
    let d = differences(&model, &s.coordinates, &reference.coordinates);
    assert!(d.iter().all(|(_, _, max)| *max < 1e-4), "{d:?}");

    // gait2392: Sternum missing in one frame; the trunk stays determined by the acromia and
    // the head
    let (gm, gtrc, setup) = gait();
    let col = gtrc.marker_index("Sternum").unwrap();
    let mut holes = gtrc.clone();
    let frame = frame_at(
        &IkProblem::new(&gm, &gtrc, &setup.tasks, None).unwrap(),
        1.0,
    );
    let nm = holes.nmarker();
    holes.valid[frame * nm + col] = false;
    let gp = IkProblem::new(&gm, &holes, &setup.tasks, None).unwrap();
    let opts = IkOptions {
        time_range: (0.95, 1.05),
        ..options(&setup)
    };
    let s = solve(&gm, &gp, &opts, &|_| {}).unwrap();
    assert!(s.skipped.is_empty());
    assert_eq!(s.missing.len(), 1);
    assert_eq!(
        (s.missing[0].marker.as_str(), s.missing[0].frame_number),
        ("Sternum", 61)
    );
    assert_eq!(s.frames.len(), 7);
}

#[test]
fn unknown_names_and_bad_ranges_are_errors() {
    let (model, trc, setup) = gait();
    let path = asset("opensim/gait2392/subject01_Setup_IK.xml");
    let text = std::fs::read_to_string(&path).unwrap();
    // a marker the model lacks (the .trc has it: `R.Bar` is not in either)
    let renamed = text.replacen(
        "<IKMarkerTask name=\"Sternum\">",
        "<IKMarkerTask name=\"Sternum2\">",
        1,
    );
    let s = InverseKinematicsSetup::parse(&renamed, &path).unwrap();
    let e = IkProblem::new(&model, &trc, &s.tasks, None).unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("subject01_Setup_IK.xml:")
            && msg.contains("IKMarkerTask[Sternum2]")
            && msg.contains("has no marker `Sternum2`"),
        "{msg}"
    );
    // a model marker the .trc lacks
    let mut no_col = trc.clone();
    let k = no_col.marker_index("Sternum").unwrap();
    no_col.marker_names[k] = "Sternum_renamed".into();
    let e = IkProblem::new(&model, &no_col, &setup.tasks, None).unwrap_err();
    assert!(
        e.to_string().contains("marker file") && e.to_string().contains("`Sternum`"),
        "{e}"
    );
    // an unknown coordinate
    let renamed = text.replacen(
        "<IKCoordinateTask name=\"mtp_angle_r\">",
        "<IKCoordinateTask name=\"mtp_r\">",
        1,
    );
    let s = InverseKinematicsSetup::parse(&renamed, &path).unwrap();
    let e = IkProblem::new(&model, &trc, &s.tasks, None).unwrap_err();
    assert!(
        e.to_string().contains("IKCoordinateTask[mtp_r]")
            && e.to_string().contains("no coordinate"),
        "{e}"
    );
    // from_file without a coordinate file
    let renamed = text.replacen(
        "<value_type>default_value</value_type>",
        "<value_type>from_file</value_type>",
        1,
    );
    let s = InverseKinematicsSetup::parse(&renamed, &path).unwrap();
    let e = IkProblem::new(&model, &trc, &s.tasks, None).unwrap_err();
    assert!(e.to_string().contains("coordinate_file"), "{e}");
    // a time range outside the data
    let p = IkProblem::new(&model, &trc, &setup.tasks, None).unwrap();
    let opts = IkOptions {
        time_range: (5.0, 6.0),
        ..IkOptions::default()
    };
    let e = solve(&model, &p, &opts, &|_| {}).unwrap_err();
    assert!(e.to_string().contains("time range"), "{e}");
    // OpenSim's frame selection: clipped, then the nearest frames
    assert_eq!(p.frame_range((0.505, 2.49)).unwrap(), (30, 149));
    assert_eq!(
        p.frame_range((f64::NEG_INFINITY, f64::INFINITY)).unwrap(),
        (0, 150)
    );
}

/// `from_file` coordinate tasks: targets from a coordinates file (degrees converted, splined);
/// a heavy weight pulls the solution onto the file's values, and a file without the column is
/// an error naming it.
#[test]
fn coordinate_tasks_from_file() {
    let a = "opensim/arm26/";
    let model = Model::import(asset(&format!("{a}arm26.osim"))).unwrap();
    let trc = MarkerData::from_file(asset(&format!("{a}arm26_elbow_flex.trc"))).unwrap();
    let target =
        Storage::from_file(asset(&format!("{a}reference/arm26_InverseKinematics.mot"))).unwrap();
    let mut tasks = arm26_tasks(&model);
    tasks.coordinates.push(musculoskeletal::ik::CoordinateTask {
        name: "r_elbow_flex".into(),
        apply: true,
        weight: 1e6,
        target: CoordinateTarget::FromFile,
        line: 0,
    });
    // targets 10° above the reference
    let mut shifted = target.clone();
    let j = shifted.column_index("r_elbow_flex").unwrap();
    let n = shifted.ncol();
    let labels = shifted.labels().to_vec();
    let mut values = shifted.values().to_vec();
    for row in values.chunks_exact_mut(n) {
        row[j] += 10.0;
    }
    shifted = Storage::new("shifted", labels, shifted.time().to_vec(), values, true).unwrap();
    let p = IkProblem::new(&model, &trc, &tasks, Some(&shifted)).unwrap();
    let s = solve(&model, &p, &IkOptions::default(), &|_| {}).unwrap();
    let ours = s.coordinates.column_by_label("r_elbow_flex").unwrap();
    let want = shifted.column_by_label("r_elbow_flex").unwrap();
    let worst = ours
        .iter()
        .zip(&want)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(worst < 0.05, "{worst}°");
    let without = Storage::new(
        "none",
        vec!["x".into()],
        vec![0.0, 1.0],
        vec![0.0, 0.0],
        false,
    )
    .unwrap();
    let e = IkProblem::new(&model, &trc, &tasks, Some(&without)).unwrap_err();
    assert!(e.to_string().contains("r_elbow_flex"), "{e}");
}
