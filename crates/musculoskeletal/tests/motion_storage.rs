//! `.sto`/`.mot` reading in every header dialect, the writer, and the OpenSim round trip.

use std::path::{Path, PathBuf};

use musculoskeletal::motion::{MotionError, Storage};

const ASSETS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets");

fn asset(rel: &str) -> PathBuf {
    PathBuf::from(format!("{ASSETS}/{rel}"))
}

fn tmp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sinew-motion-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn every_shipped_table_reads() {
    // (file, rows, data columns, inDegrees, first time, last time)
    let cases: &[(&str, usize, usize, bool, f64, f64)] = &[
        (
            "opensim/gait2392/subject01_walk1_ik.mot",
            211,
            23,
            true,
            0.5,
            4.0,
        ),
        (
            "opensim/gait2392/subject01_walk1_grf.mot",
            1501,
            18,
            true,
            0.0,
            2.5,
        ),
        (
            "opensim/gait2392/reference/InverseDynamicsOutput.sto",
            73,
            23,
            false,
            0.39999934,
            1.59999886,
        ),
        // old SIMM header after a Storage header; .mot without version → degrees
        (
            "opensim/gait2392/reference/subject01_walk1_ik.mot",
            211,
            164,
            true,
            0.5,
            4.0,
        ),
        // SIMM header only: name / datacolumns / datarows / range
        (
            "opensim/gait2392/so/subject01_walk1_grf.mot",
            9009,
            18,
            true,
            0.0,
            15.0133,
        ),
        (
            "opensim/gait2392/so/subject01_walk1_Kinematics.sto",
            1500,
            23,
            true,
            0.5,
            1.999,
        ),
        // TimeSeriesTable v3 header with component-path labels
        (
            "opensim/walk3d/coordinates.sto",
            1350,
            31,
            false,
            0.45,
            1.799,
        ),
        ("opensim/walk3d/grf_walk.mot", 4778, 18, false, 0.0, 2.3885),
        (
            "opensim/walk3d/reference/id_walk.sto",
            1350,
            31,
            false,
            0.45,
            1.799,
        ),
        (
            "opensim/rajagopal2016/grf_walk.mot",
            4778,
            18,
            false,
            0.0,
            2.3885,
        ),
        (
            "opensim/arm26/reference/arm26_InverseKinematics.mot",
            121,
            2,
            true,
            0.0,
            1.0,
        ),
        (
            "opensim/arm26/reference/arm26_InverseDynamics.sto",
            121,
            2,
            false,
            0.0,
            1.0,
        ),
    ];
    for &(rel, nrow, ncol, deg, t0, t1) in cases {
        let s = Storage::from_file(asset(rel)).unwrap_or_else(|e| panic!("{rel}: {e}"));
        assert_eq!(s.nrow(), nrow, "{rel} rows");
        assert_eq!(s.ncol(), ncol, "{rel} columns");
        assert_eq!(s.in_degrees(), deg, "{rel} inDegrees");
        assert!(
            (s.time()[0] - t0).abs() < 1e-9,
            "{rel} first time {}",
            s.time()[0]
        );
        assert!(
            (s.time()[nrow - 1] - t1).abs() < 1e-6,
            "{rel} last time {}",
            s.time()[nrow - 1]
        );
    }
}

#[test]
fn header_values_and_lookup() {
    let s = Storage::from_file(asset("opensim/walk3d/coordinates.sto")).unwrap();
    assert_eq!(s.name(), "Coordinates");
    assert_eq!(s.header_value("DataType"), Some("double"));
    assert_eq!(s.header_value("version"), Some("3"));
    let j = s.coordinate_column("knee_angle_r").unwrap();
    assert_eq!(s.labels()[j], "/jointset/walker_knee_r/knee_angle_r/value");
    assert!(s.coordinate_column("no_such_coordinate").is_none());
    assert_eq!(
        s.warnings().len(),
        1,
        "nColumns=40 over 32 columns is OpenSim's own slip"
    );
    // first row, first value: 0.001606593553352076 (pelvis_tilt)
    assert_eq!(s.row(0).unwrap()[0], 0.001606593553352076);

    let g = Storage::from_file(asset("opensim/gait2392/so/subject01_walk1_grf.mot")).unwrap();
    assert_eq!(g.name(), "subject01_walk1_grf.mot");
    assert_eq!(g.header_value("datarows"), Some("9009"));
    assert_eq!(g.header_value("range"), Some("0.000000 15.013300"));
    let fy = g.column_by_label("right_foot_force_vy").unwrap();
    assert_eq!(fy[0], 745.46611415);

    let err = g.column_index("no_such_column").unwrap_err();
    assert!(
        matches!(err, MotionError::UnknownLabel { ref label, .. } if label == "no_such_column")
    );
    assert!(err.to_string().contains("subject01_walk1_grf.mot"), "{err}");
}

#[test]
fn degrees_to_radians_only_rotational_columns() {
    let mut s = Storage::from_file(asset("opensim/gait2392/subject01_walk1_ik.mot")).unwrap();
    let before = s.clone();
    s.convert_degrees_to_radians(|l| !l.starts_with("pelvis_t"));
    assert!(!s.in_degrees());
    let knee = s.column_index("knee_angle_r").unwrap();
    let tx = s.column_index("pelvis_tx").unwrap();
    for i in 0..s.nrow() {
        let (a, b) = (s.row(i).unwrap(), before.row(i).unwrap());
        assert_eq!(a[knee], b[knee] * (std::f64::consts::PI / 180.0));
        assert_eq!(a[tx], b[tx]);
    }
    // a second call does nothing
    let once = s.clone();
    s.convert_degrees_to_radians(|_| true);
    assert_eq!(s, once);
}

fn roundtrip_table() -> Storage {
    let labels = vec![
        "knee_angle_r".to_string(),
        "pelvis_tx".to_string(),
        "/forceset/soleus_r|length".to_string(),
        "tiny".to_string(),
        "huge".to_string(),
    ];
    let n = 25;
    let time: Vec<f64> = (0..n).map(|i| 0.4 + i as f64 / 60.0).collect();
    let mut values = Vec::new();
    for (i, t) in time.iter().enumerate() {
        let x = i as f64;
        values.extend_from_slice(&[
            -60.0 * (3.0 * t).sin(),
            0.1 * t - 1.0 / 3.0,
            std::f64::consts::PI * (1.0 + 1e-3 * x),
            1.234e-17 * (x - 12.0),
            6.02214076e23 * (x + 0.5),
        ]);
    }
    let mut s = Storage::new("sinew round trip", labels, time, values, true).unwrap();
    s.set_in_degrees(true);
    s
}

const ROUNDTRIP: &str = "reference/motion/roundtrip_written_by_sinew.sto";

#[test]
fn writer_output_is_the_committed_fixture() {
    let s = roundtrip_table();
    let text = s.to_sto_string();
    if std::env::var_os("SINEW_WRITE_MOTION_FIXTURES").is_some() {
        s.write_sto(asset(ROUNDTRIP)).unwrap();
    }
    let committed = std::fs::read_to_string(asset(ROUNDTRIP)).unwrap();
    assert_eq!(
        text, committed,
        "writer output changed; regenerate the round-trip fixture"
    );
    // and our reader reads our writer exactly
    let back = Storage::parse(&text, Path::new("x.sto"), false).unwrap();
    assert_eq!(back.time(), s.time());
    assert_eq!(back.values(), s.values());
    assert_eq!(back.labels(), s.labels());
    assert!(back.in_degrees());
}

#[test]
fn opensim_reads_our_sto_back() {
    // values read by opensim.Storage and opensim.TimeSeriesTable (4.6) from the file above,
    // written by scripts/reference/motion_roundtrip.py
    let ours = roundtrip_table();
    for (rel, flag) in [
        (
            "reference/motion/roundtrip_read_by_opensim_storage.sto",
            true,
        ),
        ("reference/motion/roundtrip_read_by_opensim_table.sto", true),
    ] {
        let theirs = Storage::from_file(asset(rel)).unwrap();
        assert_eq!(theirs.labels(), ours.labels(), "{rel}");
        assert_eq!(theirs.time(), ours.time(), "{rel}: times not bit-identical");
        assert_eq!(
            theirs.values(),
            ours.values(),
            "{rel}: values not bit-identical"
        );
        assert_eq!(theirs.in_degrees(), flag, "{rel}: inDegrees");
    }
}

#[test]
fn writer_is_atomic_and_never_overwrites_its_input() {
    let dir = tmp_dir("write");
    let input = dir.join("input.sto");
    roundtrip_table().write_sto(&input).unwrap();
    let s = Storage::from_file(&input).unwrap();
    let err = s.write_sto(&input).unwrap_err();
    assert!(matches!(err, MotionError::OverwriteInput { .. }), "{err}");
    // a protected path is refused too
    let other = dir.join("other.sto");
    std::fs::write(&other, "x").unwrap();
    let err = s
        .write_sto_protecting(&other, &[other.as_path()])
        .unwrap_err();
    assert!(matches!(err, MotionError::OverwriteInput { .. }));
    // writing elsewhere works and leaves no temporary file
    let out = dir.join("out.sto");
    s.write_sto(&out).unwrap();
    assert_eq!(Storage::from_file(&out).unwrap().values(), s.values());
    let names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(names.iter().all(|n| !n.ends_with(".tmp")), "{names:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

fn parse(text: &str) -> Result<Storage, MotionError> {
    Storage::parse(text, Path::new("bad.sto"), false)
}

#[test]
fn bad_tables_are_typed_errors_with_lines() {
    let head = "t\nversion=1\nnRows=2\nnColumns=3\ninDegrees=no\nendheader\ntime\ta\tb\n";
    // a row with fewer values
    let e = parse(&format!("{head}0\t1\t2\n0.1\t1\n")).unwrap_err();
    assert!(
        matches!(
            e,
            MotionError::ColumnCount {
                line: 9,
                expected: 3,
                found: 2,
                ..
            }
        ),
        "{e}"
    );
    assert!(e.to_string().starts_with("bad.sto:9:"), "{e}");
    // a row with more values
    let e = parse(&format!("{head}0\t1\t2\t3\n0.1\t1\t2\n")).unwrap_err();
    assert!(
        matches!(
            e,
            MotionError::ColumnCount {
                line: 8,
                found: 4,
                ..
            }
        ),
        "{e}"
    );
    // NaN and Inf
    for bad in ["nan", "NaN", "inf", "-Infinity"] {
        let e = parse(&format!("{head}0\t1\t2\n0.1\t{bad}\t2\n")).unwrap_err();
        assert!(
            matches!(e, MotionError::BadValue { line: 9, ref column, .. } if column == "a"),
            "{bad}: {e}"
        );
    }
    // not a number
    let e = parse(&format!("{head}0\t1\t2\n0.1\t1\tx2\n")).unwrap_err();
    assert!(
        matches!(e, MotionError::BadValue { ref column, .. } if column == "b"),
        "{e}"
    );
    // nRows disagrees: OpenSim reads on, so do we, with a warning naming the line
    let s = parse(&format!("{head}0\t1\t2\n")).unwrap();
    assert_eq!(s.warnings().len(), 1);
    assert!(
        s.warnings()[0].starts_with("bad.sto:3: header `nRows` says 2"),
        "{:?}",
        s.warnings()
    );
    // a count that is not a number is an error
    let e = parse("t\nnColumns=four\nendheader\ntime\ta\tb\n0\t1\t2\n").unwrap_err();
    assert!(matches!(e, MotionError::Header { line: 2, .. }), "{e}");
    // no endheader
    let e = parse("t\nversion=1\ntime\ta\n0\t1\n").unwrap_err();
    assert!(matches!(e, MotionError::Syntax { .. }), "{e}");
    // no labels
    let e = parse("t\nendheader\n\n").unwrap_err();
    assert!(matches!(e, MotionError::Syntax { .. }), "{e}");
    // time going backwards
    let e = parse("t\nendheader\ntime\ta\n0.2\t1\n0.1\t1\n").unwrap_err();
    assert!(matches!(e, MotionError::Syntax { line: 5, .. }), "{e}");
    // an empty label between two others
    let e = parse("t\nendheader\ntime\ta\t\tb\n0\t1\t2\t3\n").unwrap_err();
    assert!(matches!(e, MotionError::Syntax { line: 3, .. }), "{e}");
    // bad inDegrees
    let e = parse("t\ninDegrees=maybe\nendheader\ntime\ta\n0\t1\n").unwrap_err();
    assert!(matches!(e, MotionError::Header { line: 2, .. }), "{e}");
    // a missing file names the path
    let e = Storage::from_file("/nonexistent/q.mot").unwrap_err();
    assert!(matches!(e, MotionError::Io { .. }) && e.to_string().contains("/nonexistent/q.mot"));
    // constructor checks
    assert!(Storage::new("x", vec!["a".into()], vec![0.0], vec![f64::NAN], false).is_err());
    assert!(Storage::new("x", vec!["a".into()], vec![0.0, 1.0], vec![1.0], false).is_err());
}

#[test]
fn header_dialects() {
    // spaces instead of tabs, space-padded fields, blank line before labels, Angles line
    let simm = "my motion\nnRows=2\nnColumns=2\n\n# SIMM Motion File Header:\nname my motion\n\
                datacolumns 2\ndatarows 2\nrange 0.0 0.1\nendheader\n\n  time   knee\n   0.0   10\n   0.1   20\n";
    let s = Storage::parse(simm, Path::new("a.mot"), true).unwrap();
    assert!(s.in_degrees(), ".mot without version is in degrees");
    assert_eq!(s.name(), "my motion");
    assert_eq!(s.column_by_label("knee").unwrap(), vec![10.0, 20.0]);
    let s = Storage::parse(simm, Path::new("a.sto"), false).unwrap();
    assert!(!s.in_degrees());
    let angles = "x\nAngles are in degrees.\nendheader\ntime a\n0 1\n";
    assert!(
        Storage::parse(angles, Path::new("a.sto"), false)
            .unwrap()
            .in_degrees()
    );
    // CRLF line ends and trailing tabs
    let crlf = "x\r\nversion=1\t\t\r\ninDegrees=yes\t\r\nendheader\r\ntime\ta\t\r\n0\t1\t\r\n";
    let s = Storage::parse(crlf, Path::new("a.sto"), false).unwrap();
    assert!(s.in_degrees());
    assert_eq!(s.values(), &[1.0]);
}

#[test]
fn a_coordinate_spread_adds_its_weighted_copies() {
    use musculoskeletal::tools::CoordinateSpread;
    let walk = Storage::from_file(asset("opensim/walk3d/coordinates.sto")).unwrap();
    let spread = [CoordinateSpread {
        source: "lumbar_extension".into(),
        targets: vec![("L1_L2_FE".into(), 0.2), ("L5_S1_FE".into(), 0.8)],
    }];
    let out = CoordinateSpread::apply(&spread, &walk).unwrap();
    assert_eq!(out.ncol(), walk.ncol() + 2);
    assert_eq!(out.nrow(), walk.nrow());
    assert_eq!(out.source(), walk.source());
    let j = walk.coordinate_column("lumbar_extension").unwrap();
    let src: Vec<f64> = walk.column(j).collect();
    let a = out.column_by_label("L1_L2_FE").unwrap();
    let b = out.column_by_label("L5_S1_FE").unwrap();
    assert!(src.iter().any(|x| x.abs() > 1e-3), "a moving lumbar angle");
    for ((s, a), b) in src.iter().zip(&a).zip(&b) {
        // one multiplication each: exact up to its rounding
        assert!((a - 0.2 * s).abs() <= 1e-16 && (b - 0.8 * s).abs() <= 1e-16);
    }
    // the original columns are untouched
    for k in 0..walk.ncol() {
        assert!(walk.column(k).eq(out.column(k)));
    }
    // a missing source names the file; a target that is already a column is refused
    let missing = [CoordinateSpread {
        source: "no_such".into(),
        targets: vec![("x".into(), 1.0)],
    }];
    let e = CoordinateSpread::apply(&missing, &walk).unwrap_err();
    assert!(
        e.to_string().contains("coordinates.sto") && e.to_string().contains("no_such"),
        "{e}"
    );
    let label = walk.labels()[0].clone();
    let twice = [CoordinateSpread {
        source: "lumbar_extension".into(),
        targets: vec![(label, 1.0)],
    }];
    assert!(CoordinateSpread::apply(&twice, &walk).is_err());
}
