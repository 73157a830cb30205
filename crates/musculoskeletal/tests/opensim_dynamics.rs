//! Inverse dynamics and lengthening speeds against OpenSim 4.6 (fixtures from
//! `scripts/reference/musculoskeletal_id.py` and `musculoskeletal_poses.py`).

mod common;
use common::{ROOT, floats, json};

use musculoskeletal::{DynamicsData, Model, PathData};

/// `InverseDynamicsSolver.solve` at random (q, q̇, q̈), gravity only: both sides are exact
/// recursive dynamics, so they agree to rounding (1e-9 N·m relative to the 1e3 N scale).
fn gravity_id(model_file: &str, fixture: &str) {
    let model = Model::import(format!("{ROOT}{model_file}")).unwrap();
    let fx = json(fixture);
    let names: Vec<&str> = fx["coordinate_names"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    let ours: Vec<&str> = model
        .coordinates()
        .iter()
        .map(|c| c.name.as_str())
        .collect();
    assert_eq!(names, ours);
    let mut data = DynamicsData::new(&model);
    let mut worst: f64 = 0.0;
    for s in fx["samples"].as_array().unwrap() {
        let tau = model
            .inverse_dynamics(
                &mut data,
                &floats(&s["q"]),
                &floats(&s["qdot"]),
                &floats(&s["qddot"]),
                &[],
            )
            .unwrap();
        for (a, b) in tau.iter().zip(floats(&s["generalized_forces"])) {
            worst = worst.max((a - b).abs() / (1.0 + b.abs()));
        }
    }
    assert!(
        worst < 1e-9,
        "{fixture}: worst relative difference {worst:e}"
    );
}

#[test]
fn gait2392_gravity_id_matches_opensim() {
    gravity_id(
        "assets/opensim/gait2392/subject01_simbody.osim",
        "gait2392_id_gravity.json",
    );
}

#[test]
fn arm26_gravity_id_matches_opensim() {
    gravity_id("assets/opensim/arm26/arm26.osim", "arm26_id_gravity.json");
}

/// Lengthening speeds `getLengtheningSpeed` at random (q, q̇) for unwrapped muscles.
#[test]
fn gait2392_lengthening_speeds_match_opensim() {
    let model = Model::import(format!(
        "{ROOT}assets/opensim/gait2392/subject01_simbody.osim"
    ))
    .unwrap();
    let fx = json("gait2392_velocity.json");
    let mut data = PathData::new(&model);
    let samples = fx["samples"].as_array().unwrap();
    for s in samples {
        let v = model
            .lengthening_speeds(&mut data, &floats(&s["q"]), &floats(&s["u"]))
            .unwrap();
        let expect = floats(&s["lengthening_speeds"]);
        for (m, (a, b)) in v.iter().zip(&expect).enumerate() {
            assert!((a - b).abs() < 1e-9, "muscle {m}: ours {a}, OpenSim {b}");
        }
    }
}
