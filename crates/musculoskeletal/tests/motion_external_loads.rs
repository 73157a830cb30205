//! ExternalLoads XML (3.x/4.x layouts) and their force, point and torque at given times against
//! OpenSim 4.6's `ExternalForce::get{Force,Point,Torque}AtTime` (fixtures from
//! `scripts/reference/motion_coordinates.py`).
#![allow(clippy::print_stderr)]

use std::path::Path;

use musculoskeletal::motion::{ExternalLoads, ExternalLoadsData, MotionError, Storage};

const ASSETS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets");

fn check_against_opensim(xml: &str, fixture: &str) -> f64 {
    let loads = ExternalLoads::from_file(format!("{ASSETS}/{xml}")).unwrap();
    let data = ExternalLoadsData::from_loads(&loads).unwrap();
    let reference = Storage::from_file(format!("{ASSETS}/{fixture}")).unwrap();
    assert_eq!(reference.ncol(), 9 * data.forces.len());
    // labels are <force name>_<force|point|torque>_<x|y|z>
    for (k, f) in data.forces.iter().enumerate() {
        assert!(reference.labels()[9 * k].starts_with(&f.name));
    }
    let mut worst = 0.0f64;
    for (i, &t) in reference.time().iter().enumerate() {
        let row = reference.row(i).unwrap();
        for (k, load) in data.at(t).iter().enumerate() {
            let parts = [load.force, load.point, load.torque];
            for (p, v) in parts.iter().enumerate() {
                let v = v.expect("gait2392 and walk3d give force, point and torque");
                for c in 0..3 {
                    let r = row[9 * k + 3 * p + c];
                    // relative to the magnitude, with 1 N / 1 m / 1 N·m as floor (zero channels
                    // come out as ±1e-270 from both programs)
                    worst = worst.max((v[c] - r).abs() / r.abs().max(1.0));
                }
            }
        }
    }
    worst
}

#[test]
fn gait2392_loads_match_opensim() {
    let loads =
        ExternalLoads::from_file(format!("{ASSETS}/opensim/gait2392/subject01_walk1_grf.xml"))
            .unwrap();
    assert_eq!(loads.document_version, Some(20302));
    assert_eq!(loads.forces.len(), 2);
    let f = &loads.forces[1];
    assert_eq!(f.name, "ExternalForce_2");
    assert!(f.enabled, "<isDisabled> false");
    assert_eq!(f.applied_to_body, "calcn_l");
    assert_eq!(f.force_expressed_in_body, "ground");
    assert_eq!(f.point_expressed_in_body, "ground");
    assert_eq!(f.force_identifier.as_deref(), Some("1_ground_force_v"));
    assert_eq!(f.point_identifier.as_deref(), Some("1_ground_force_p"));
    assert_eq!(f.torque_identifier.as_deref(), Some("1_ground_torque_"));
    assert_eq!(f.data_source_name, None, "Unassigned");
    assert!(
        loads
            .datafile
            .as_ref()
            .unwrap()
            .ends_with("gait2392/subject01_walk1_grf.mot")
    );
    let worst = check_against_opensim(
        "opensim/gait2392/subject01_walk1_grf.xml",
        "reference/motion/gait2392_grf_at_times.sto",
    );
    eprintln!("gait2392 external loads vs OpenSim: max relative difference {worst:.3e}");
    assert!(worst <= 1e-12, "{worst:e}");
}

#[test]
fn walk3d_loads_match_opensim() {
    let worst = check_against_opensim(
        "opensim/walk3d/grf_walk.xml",
        "reference/motion/walk3d_grf_at_times.sto",
    );
    eprintln!("walk3d external loads vs OpenSim: max relative difference {worst:.3e}");
    assert!(worst <= 1e-12, "{worst:e}");
}

#[test]
fn rajagopal_and_tutorial_layouts() {
    // 3.x file with kinematics file and its cutoff; the data file lives elsewhere in the
    // original pipeline, so bind the copy next to it explicitly
    let loads =
        ExternalLoads::from_file(format!("{ASSETS}/opensim/rajagopal2016/grf_walk.xml")).unwrap();
    assert_eq!(loads.name, "grf_walk");
    assert_eq!(loads.document_version, Some(30000));
    assert_eq!(
        loads.lowpass_cutoff_frequency_for_load_kinematics,
        Some(6.0)
    );
    assert!(
        loads
            .model_kinematics_file
            .as_ref()
            .unwrap()
            .ends_with("../IK/results_walk/ik_output_walk.mot")
    );
    assert!(
        loads
            .datafile
            .as_ref()
            .unwrap()
            .ends_with("../ExpData/grf_walk.mot")
    );
    assert!(matches!(loads.read_datafile(), Err(MotionError::Io { .. })));
    let grf = Storage::from_file(format!("{ASSETS}/opensim/rajagopal2016/grf_walk.mot")).unwrap();
    let data = ExternalLoadsData::new(&loads, &grf).unwrap();
    assert_eq!(data.forces[0].applied_to_body, "calcn_r");
    assert_eq!(data.forces[1].name, "Left_GRF");
    // at a knot the cubic interpolating spline returns the datum (to rounding)
    let i = 2000;
    let t = grf.time()[i];
    let vy = grf.row(i).unwrap()[grf.column_index("ground_force_r_vy").unwrap()];
    let got = data.at(t)[0].force.unwrap().y;
    assert!(
        (got - vy).abs() <= 1e-9 * vy.abs().max(1.0),
        "{got} vs {vy}"
    );

    // 4.x tutorial file: appliesForce, and the same torque identifier for both feet
    let loads =
        ExternalLoads::from_file(format!("{ASSETS}/opensim/gait2392/so/foot_floor_loads.xml"))
            .unwrap();
    assert_eq!(loads.document_version, Some(40000));
    assert_eq!(loads.forces.len(), 2);
    assert_eq!(
        loads.forces[0].torque_identifier.as_deref(),
        Some("left_foot_torque_")
    );
    assert_eq!(
        loads.forces[1].torque_identifier.as_deref(),
        Some("left_foot_torque_")
    );
    // the 15 s, 9009-row tutorial file: bind the part around the stance phase studied
    let grf = loads.read_datafile().unwrap().time_window(0.4, 2.1);
    assert!(grf.nrow() > 1000 && grf.time()[0] >= 0.4);
    let data = ExternalLoadsData::new(&loads, &grf).unwrap();
    let l = data.at(1.0);
    assert_eq!(l.len(), 2);
    assert_eq!(l[0].torque, l[1].torque);
}

fn parse(xml: &str) -> Result<ExternalLoads, MotionError> {
    ExternalLoads::parse(xml, Path::new("loads.xml"))
}

#[test]
fn bad_loads_are_typed_errors() {
    // malformed XML: line and column
    let e = parse("<OpenSimDocument>\n<ExternalLoads>\n<objects>\n</ExternalLoads>").unwrap_err();
    assert!(matches!(e, MotionError::Xml { line: 4, .. }), "{e}");
    // invalid tag name
    let e = parse(
        "<OpenSimDocument>\n  <ExternalLoads>\n    <HuntCrossleyForce::ContactParametersSet/>\n</ExternalLoads></OpenSimDocument>",
    )
    .unwrap_err();
    assert!(
        matches!(e, MotionError::Xml { line: 3, column: 5, ref message, .. }
            if message.contains("HuntCrossleyForce::ContactParametersSet")),
        "{e}"
    );
    // missing applied_to_body
    let e = parse(
        "<OpenSimDocument><ExternalLoads><objects>\n<ExternalForce name=\"f\"><force_identifier>a</force_identifier></ExternalForce>\n</objects></ExternalLoads></OpenSimDocument>",
    )
    .unwrap_err();
    assert!(
        matches!(e, MotionError::Element { line: 2, ref element, .. } if element == "ExternalLoads/objects/ExternalForce[f]"),
        "{e}"
    );
    // neither force nor torque
    let e = parse(
        "<ExternalLoads><objects><ExternalForce name=\"f\"><applied_to_body>b</applied_to_body></ExternalForce></objects></ExternalLoads>",
    )
    .unwrap_err();
    assert!(matches!(e, MotionError::Element { .. }), "{e}");
    // wrong document
    let e = parse("<OpenSimDocument><Model/></OpenSimDocument>").unwrap_err();
    assert!(matches!(e, MotionError::Element { .. }), "{e}");
    // an identifier that matches no column of the data
    let loads = parse(
        "<ExternalLoads><objects><ExternalForce name=\"f\"><applied_to_body>b</applied_to_body><force_identifier>nope_</force_identifier></ExternalForce></objects></ExternalLoads>",
    )
    .unwrap();
    let grf = Storage::new("g", vec!["a".into()], vec![0.0], vec![1.0], false).unwrap();
    let e = ExternalLoadsData::new(&loads, &grf).unwrap_err();
    assert!(
        matches!(
            e,
            MotionError::Identifier {
                found: 0,
                kind: "force",
                ..
            }
        ),
        "{e}"
    );
}
