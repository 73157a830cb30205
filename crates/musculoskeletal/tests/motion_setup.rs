//! InverseDynamicsTool and AnalyzeTool (StaticOptimization) setup files, and `.trc` markers.

use std::path::{Path, PathBuf};

use musculoskeletal::motion::{AnalyzeSetup, InverseDynamicsSetup, MarkerData, MotionError};

const ASSETS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets");

fn asset(rel: &str) -> PathBuf {
    PathBuf::from(format!("{ASSETS}/{rel}"))
}

#[test]
fn gait2392_inverse_dynamics_setup() {
    let path = asset("opensim/gait2392/subject01_Setup_InverseDynamics.xml");
    let s = InverseDynamicsSetup::from_file(&path).unwrap();
    let dir = path.parent().unwrap();
    assert_eq!(s.name, "subject01_walk1");
    assert_eq!(s.model_file, Some(dir.join("subject01_simbody.osim")));
    assert_eq!(s.coordinates_file, Some(dir.join("subject01_walk1_ik.mot")));
    assert_eq!(
        s.external_loads_file,
        Some(dir.join("subject01_walk1_grf.xml"))
    );
    assert_eq!(s.time_range, (0.4, 1.6));
    assert_eq!(s.lowpass_cutoff_frequency, Some(6.0));
    assert_eq!(s.forces_to_exclude, vec!["muscles".to_string()]);
    assert_eq!(s.results_directory, dir.join("ResultsInverseDynamics"));
    assert_eq!(
        s.output_gen_force_file,
        dir.join("ResultsInverseDynamics/InverseDynamicsOutput.sto")
    );
    assert!(s.model_file.as_ref().unwrap().is_file());
    assert!(s.coordinates_file.as_ref().unwrap().is_file());
    assert!(s.external_loads_file.as_ref().unwrap().is_file());
}

#[test]
fn static_optimization_setups() {
    let path = asset("opensim/gait2392/so/setup_static_optimization.xml");
    let s = AnalyzeSetup::from_file(&path).unwrap();
    let dir = path.parent().unwrap();
    assert_eq!(s.name, "subject01");
    assert_eq!(
        s.model_file,
        Some(dir.join("subject01_simbody_adjusted.osim"))
    );
    assert!(!s.replace_force_set);
    assert_eq!(
        s.force_set_files,
        vec![dir.join("gait2392_SO_weak_Residual_Actuators.xml")]
    );
    assert_eq!(s.results_directory, dir.join("ResultsStaticOptimization"));
    assert_eq!(s.output_precision, Some(20));
    assert_eq!(s.initial_time, Some(0.5));
    assert_eq!(s.final_time, Some(1.999));
    assert_eq!(
        s.external_loads_file,
        Some(dir.join("foot_floor_loads.xml"))
    );
    assert_eq!(
        s.coordinates_file,
        Some(dir.join("subject01_walk1_Kinematics.sto"))
    );
    assert_eq!(s.states_file, None);
    assert_eq!(s.speeds_file, None);
    assert_eq!(s.lowpass_cutoff_frequency, None, "-1 means no filtering");
    let so = s.static_optimization.as_ref().unwrap();
    assert!(so.on);
    assert_eq!(so.step_interval, 10);
    assert_eq!(so.activation_exponent, 2.0);
    assert!(so.use_muscle_physiology);
    assert!(so.use_model_force_set);
    assert_eq!(so.start_time, Some(0.5));
    assert_eq!(so.optimizer_max_iterations, 100, "default");
    assert_eq!(so.optimizer_convergence_criterion, 1e-4, "default");
    for f in [&s.model_file, &s.coordinates_file, &s.external_loads_file] {
        assert!(f.as_ref().unwrap().is_file(), "{f:?}");
    }
    assert!(s.force_set_files[0].is_file());

    let path = asset("opensim/arm26/arm26_Setup_StaticOptimization.xml");
    let s = AnalyzeSetup::from_file(&path).unwrap();
    let dir = path.parent().unwrap();
    assert_eq!(s.model_file, Some(dir.join("arm26.osim")));
    assert!(s.force_set_files.is_empty());
    assert_eq!(s.external_loads_file, None, "blank");
    assert_eq!(
        s.coordinates_file,
        Some(dir.join("arm26_InverseKinematics.mot"))
    );
    assert_eq!(s.lowpass_cutoff_frequency, Some(6.0));
    assert_eq!((s.initial_time, s.final_time), (Some(0.0), Some(1.0)));
    let so = s.static_optimization.unwrap();
    assert_eq!(so.step_interval, 1);
    assert_eq!(so.activation_exponent, 2.0);
    assert!(so.use_muscle_physiology && so.in_degrees);
}

#[test]
fn bad_setups_are_typed_errors() {
    let p = Path::new("setup.xml");
    let e = InverseDynamicsSetup::parse(
        "<OpenSimDocument>\n<InverseDynamicsTool>\n<time_range>0.4 x</time_range>\n</InverseDynamicsTool></OpenSimDocument>",
        p,
    )
    .unwrap_err();
    assert!(
        matches!(e, MotionError::Element { line: 3, ref element, .. } if element == "InverseDynamicsTool/time_range"),
        "{e}"
    );
    let e = InverseDynamicsSetup::parse(
        "<InverseDynamicsTool><time_range>2 1</time_range></InverseDynamicsTool>",
        p,
    )
    .unwrap_err();
    assert!(matches!(e, MotionError::Element { .. }), "{e}");
    let e = InverseDynamicsSetup::parse(
        "<InverseDynamicsTool><lowpass_cutoff_frequency_for_coordinates>NaN</lowpass_cutoff_frequency_for_coordinates></InverseDynamicsTool>",
        p,
    )
    .unwrap_err();
    assert!(matches!(e, MotionError::Element { .. }), "{e}");
    let e = AnalyzeSetup::parse(
        "<AnalyzeTool>\n<AnalysisSet><objects>\n<StaticOptimization>\n<use_muscle_physiology>sometimes</use_muscle_physiology>\n</StaticOptimization></objects></AnalysisSet></AnalyzeTool>",
        p,
    )
    .unwrap_err();
    assert!(matches!(e, MotionError::Element { line: 4, .. }), "{e}");
    // a setup file of another tool
    let e = AnalyzeSetup::parse(
        "<OpenSimDocument><InverseDynamicsTool/></OpenSimDocument>",
        p,
    )
    .unwrap_err();
    assert!(e.to_string().contains("no <AnalyzeTool>"), "{e}");
    // malformed and invalid tag names
    let e = AnalyzeSetup::parse("<AnalyzeTool><model_file>a</model_file>", p).unwrap_err();
    assert!(matches!(e, MotionError::Xml { .. }), "{e}");
    let e = AnalyzeSetup::parse(
        "<AnalyzeTool>\n<HuntCrossleyForce::ContactParameters/></AnalyzeTool>",
        p,
    )
    .unwrap_err();
    assert!(
        matches!(
            e,
            MotionError::Xml {
                line: 2,
                column: 1,
                ..
            }
        ),
        "{e}"
    );
    let e = InverseDynamicsSetup::from_file("/nonexistent/setup.xml").unwrap_err();
    assert!(matches!(e, MotionError::Io { .. }));
}

#[test]
fn trc_files_read_in_metres() {
    let m = MarkerData::from_file(asset("opensim/gait2392/subject01_walk1.trc")).unwrap();
    assert_eq!((m.nframe(), m.nmarker()), (151, 41));
    assert_eq!(m.data_rate, 60.0);
    assert_eq!(m.units, "mm");
    assert_eq!(m.marker_names[0], "R.ASIS");
    // first frame R.ASIS: 617.247620 1055.275020 170.781980 mm
    let p = m.position(0, 0).unwrap();
    assert!((p.x - 0.61724762).abs() < 1e-15 && (p.y - 1.05527502).abs() < 1e-15);
    assert!(m.valid.iter().all(|v| *v));
    assert_eq!(m.time[1], 0.017);

    let m = MarkerData::from_file(asset("opensim/walk3d/markers_walk.trc")).unwrap();
    assert_eq!((m.nframe(), m.nmarker()), (238, 41));
    assert_eq!(m.data_rate, 100.0);
    let m = MarkerData::from_file(asset("opensim/arm26/arm26_elbow_flex.trc")).unwrap();
    assert_eq!((m.nframe(), m.nmarker()), (121, 3));
    assert_eq!(m.marker_index("r_radius_styloid"), Some(2));
    assert!(MarkerData::from_file(asset("opensim/rajagopal2016/motion_capture_walk.trc")).is_ok());
}

const TRC_HEAD: &str = "PathFileType\t4\t(X/Y/Z)\tx.trc\n\
DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames\n\
100\t100\t2\t2\tUNITS\t100\t1\t2\n\
Frame#\tTime\tA\t\t\tB\t\t\t\n\
\t\tX1\tY1\tZ1\tX2\tY2\tZ2\t\n\n";

fn trc(units: &str, rows: &str) -> Result<MarkerData, MotionError> {
    MarkerData::parse(
        &format!("{}{rows}", TRC_HEAD.replace("UNITS", units)),
        Path::new("x.trc"),
    )
}

#[test]
fn trc_missing_markers_and_bad_rows() {
    // B missing in frame 1 (blank fields), NaN text in frame 2 for A
    let m = trc(
        "m",
        "1\t0.00\t1\t2\t3\t\t\t\t\n2\t0.01\tNaN\tNaN\tNaN\t4\t5\t6\n",
    )
    .unwrap();
    assert_eq!(m.position(0, 0).unwrap().z, 3.0);
    assert!(m.position(0, 1).is_none() && !m.valid[1]);
    assert!(m.position(1, 0).is_none());
    assert_eq!(m.position(1, 1).unwrap().x, 4.0);
    assert!(m.positions.iter().all(|p| p.iter().all(|v| v.is_finite())));
    // units
    let cm = trc("cm", "1\t0\t1\t2\t3\t4\t5\t6\n").unwrap();
    assert!((cm.position(0, 1).unwrap().z - 0.06).abs() < 1e-15);
    let e = trc("furlong", "1\t0\t1\t2\t3\t4\t5\t6\n").unwrap_err();
    assert!(
        matches!(e, MotionError::Header { line: 3, ref key, .. } if key == "Units"),
        "{e}"
    );
    // too few / too many fields, line named
    let e = trc("mm", "1\t0\t1\t2\t3\t4\t5\t6\n2\t0.01\t1\t2\t3\t4\t5\n").unwrap_err();
    assert!(
        matches!(
            e,
            MotionError::ColumnCount {
                line: 8,
                expected: 8,
                found: 7,
                ..
            }
        ),
        "{e}"
    );
    let e = trc("mm", "1\t0\t1\t2\t3\t4\t5\t6\t7\n").unwrap_err();
    assert!(
        matches!(
            e,
            MotionError::ColumnCount {
                line: 7,
                found: 9,
                ..
            }
        ),
        "{e}"
    );
    // partly blank marker, bad number, infinite value
    let e = trc("mm", "1\t0\t1\t\t3\t4\t5\t6\n").unwrap_err();
    assert!(matches!(e, MotionError::Syntax { line: 7, .. }), "{e}");
    let e = trc("mm", "1\t0\t1\t2\t3\t4\tfive\t6\n").unwrap_err();
    assert!(
        matches!(e, MotionError::BadValue { line: 7, ref column, .. } if column == "B.Y"),
        "{e}"
    );
    let e = trc("mm", "1\t0\t1\t2\t3\t4\tinf\t6\n").unwrap_err();
    assert!(matches!(e, MotionError::BadValue { .. }), "{e}");
    // NumMarkers disagrees with the names
    let bad = TRC_HEAD
        .replace("UNITS", "mm")
        .replace("100\t100\t2\t2", "100\t100\t2\t3");
    let e = MarkerData::parse(
        &format!("{bad}1\t0\t1\t2\t3\t4\t5\t6\n"),
        Path::new("x.trc"),
    )
    .unwrap_err();
    assert!(
        matches!(e, MotionError::Header { ref key, .. } if key == "NumMarkers"),
        "{e}"
    );
}
