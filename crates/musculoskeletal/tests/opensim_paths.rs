//! Muscle lengths and moment arms against OpenSim 4.6 at random poses (fixtures from
//! `scripts/reference/musculoskeletal_poses.py`; see `assets/reference/musculoskeletal/README.md`).
#![allow(clippy::print_stderr)]

use musculoskeletal::{Model, PathData};
use serde_json::Value;

const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../");

fn fixture(name: &str) -> Value {
    let p = format!("{ROOT}assets/reference/musculoskeletal/{name}_poses.json");
    serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap()
}

/// Per wrap class: (max |ΔL|, max |Δr|) and where.
fn compare(model_file: &str, fixture_name: &str) -> std::collections::BTreeMap<String, (f64, f64, String)> {
    let model = Model::import(format!("{ROOT}{model_file}")).unwrap();
    let fx = fixture(fixture_name);
    let names: Vec<&str> = fx["coordinate_names"].as_array().unwrap().iter().map(|v| v.as_str().unwrap()).collect();
    // OpenSim's coordinate order is ours
    let ours: Vec<&str> = model.coordinates().iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names, ours, "coordinate order");
    let muscles: Vec<&str> = fx["muscle_names"].as_array().unwrap().iter().map(|v| v.as_str().unwrap()).collect();
    let mine: Vec<&str> = model.muscle_names().collect();
    assert_eq!(muscles, mine, "muscle order");
    let classes: Vec<&str> = fx["wrap_class"].as_array().unwrap().iter().map(|v| v.as_str().unwrap()).collect();
    let spanned = fx["spanned"].as_object().unwrap();
    let mut data = PathData::new(&model);
    let mut worst: std::collections::BTreeMap<String, (f64, f64, String)> = Default::default();
    for (pi, pose) in fx["poses"].as_array().unwrap().iter().enumerate() {
        let q: Vec<f64> = pose["q"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
        let r = model.moment_arms(&mut data, &q).unwrap().clone();
        for (m, l) in pose["lengths"].as_array().unwrap().iter().enumerate() {
            let e = (data.lengths[m] - l.as_f64().unwrap()).abs();
            let w = worst.entry(classes[m].to_string()).or_insert((0.0, 0.0, String::new()));
            if e > w.0 {
                w.0 = e;
                w.2 = format!("L {} pose {pi}", muscles[m]);
            }
        }
        if let Some(ma) = pose["moment_arms"].as_object() {
            for (mname, vals) in ma {
                let m = model.muscle_index(mname).unwrap();
                for (ci, v) in spanned[mname].as_array().unwrap().iter().zip(vals.as_array().unwrap()) {
                    let k = model.coordinate_index(ci.as_str().unwrap()).unwrap();
                    let e = (r[(m, k)] - v.as_f64().unwrap()).abs();
                    let w = worst.get_mut(classes[m]).unwrap();
                    if e > w.1 {
                        w.1 = e;
                        w.2 = format!("{} r {mname}/{} pose {pi}: ours {} opensim {}", w.2, ci, r[(m, k)], v);
                    }
                }
            }
        }
    }
    eprintln!("{fixture_name}: {worst:#?}");
    worst
}

/// Unwrapped paths: lengths and moment arms (couplers included) to 1e-9 m — both sides
/// are exact kinematics, so only rounding separates them.
fn assert_unwrapped(w: &std::collections::BTreeMap<String, (f64, f64, String)>) {
    let none = &w["none"];
    assert!(none.0 < 1e-9 && none.1 < 1e-9, "{none:?}");
}

/// Wires over one sphere or cylinder: ours is the shortest (geodesic) wire, OpenSim's classic
/// WrapCylinder is not a geodesic when the wire is pitched along the axis, so ours may only
/// be shorter (never longer by more than rounding).
fn assert_single_wraps_not_longer(model_file: &str, fixture_name: &str) -> f64 {
    let model = Model::import(format!("{ROOT}{model_file}")).unwrap();
    let fx = fixture(fixture_name);
    let wraps = fx["wraps"].as_object().unwrap();
    let mut data = PathData::new(&model);
    let mut worst_shorter: f64 = 0.0;
    for pose in fx["poses"].as_array().unwrap() {
        let q: Vec<f64> = pose["q"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
        model.muscle_lengths(&mut data, &q).unwrap();
        for (m, name) in model.muscle_names().enumerate() {
            let Some(w) = wraps.get(name).and_then(|w| w.as_array()) else { continue };
            let single = w.len() == 1
                && matches!(w[0]["type"].as_str(), Some("WrapCylinder" | "WrapSphere"));
            if !single {
                continue;
            }
            let d = data.lengths[m] - pose["lengths"][m].as_f64().unwrap();
            assert!(d < 1e-9, "{name}: ours {} longer than OpenSim's by {d:e}", data.lengths[m]);
            worst_shorter = worst_shorter.min(d);
        }
    }
    eprintln!("{fixture_name}: single-cylinder wraps shorter than OpenSim by up to {:.3e} m", -worst_shorter);
    worst_shorter
}

#[test]
fn gait2392_paths_match_opensim() {
    assert_unwrapped(&compare("assets/opensim/gait2392/subject01_simbody.osim", "gait2392"));
}

#[test]
fn arm26_paths_match_opensim() {
    let f = "assets/opensim/arm26/arm26.osim";
    assert_unwrapped(&compare(f, "arm26"));
    assert_single_wraps_not_longer(f, "arm26");
}

#[test]
fn rajagopal_paths_match_opensim() {
    let f = "assets/opensim/rajagopal2016/Rajagopal2016.osim";
    assert_unwrapped(&compare(f, "rajagopal2016"));
    assert_single_wraps_not_longer(f, "rajagopal2016");
}

#[test]
fn walk3d_paths_match_opensim() {
    let f = "assets/opensim/walk3d/subject_walk_scaled.osim";
    assert_unwrapped(&compare(f, "walk3d"));
    assert_single_wraps_not_longer(f, "walk3d");
}

#[test]
#[ignore = "diagnostic listing"]
fn list_wrapped_differences() {
    let model = Model::import(format!("{ROOT}assets/opensim/rajagopal2016/Rajagopal2016.osim")).unwrap();
    let fx = fixture("rajagopal2016");
    let wraps = fx["wraps"].as_object().unwrap();
    let mut data = PathData::new(&model);
    for (pi, pose) in fx["poses"].as_array().unwrap().iter().enumerate().take(3) {
        let q: Vec<f64> = pose["q"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
        model.muscle_lengths(&mut data, &q).unwrap();
        for (m, l) in pose["lengths"].as_array().unwrap().iter().enumerate() {
            let name = model.muscle_names().nth(m).unwrap();
            let e = data.lengths[m] - l.as_f64().unwrap();
            if e.abs() > 1e-6 {
                let w: Vec<String> = wraps[name].as_array().unwrap().iter().map(|w| format!("{}({})", w["wrap_object"].as_str().unwrap(), w["quadrant"].as_str().unwrap())).collect();
                eprintln!("pose {pi} {name}: ours {:.6} opensim {:.6} diff {e:+.2e} {w:?}", data.lengths[m], l.as_f64().unwrap());
            }
        }
    }
}
