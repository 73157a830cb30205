//! Muscle lengths and moment arms against OpenSim 4.6 at random poses (fixtures from
//! `scripts/reference/musculoskeletal_poses.py`; see `assets/reference/musculoskeletal/README.md`).
#![allow(clippy::print_stderr)]

mod common;
use common::{ROOT, json};

use musculoskeletal::{Model, PathData, WrapMode};
use serde_json::Value;

fn fixture(name: &str) -> Value {
    json(&format!("{name}_poses.json"))
}

/// Per wrap class: (max |ΔL|, max |Δr|) and where.
fn compare(
    model_file: &str,
    fixture_name: &str,
    mode: WrapMode,
) -> std::collections::BTreeMap<String, (f64, f64, String)> {
    let model = Model::import(format!("{ROOT}{model_file}")).unwrap();
    let fx = fixture(fixture_name);
    let names: Vec<&str> = fx["coordinate_names"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    // OpenSim's coordinate order is ours
    let ours: Vec<&str> = model
        .coordinates()
        .iter()
        .map(|c| c.name.as_str())
        .collect();
    assert_eq!(names, ours, "coordinate order");
    let muscles: Vec<&str> = fx["muscle_names"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    let mine: Vec<&str> = model.muscle_names().collect();
    assert_eq!(muscles, mine, "muscle order");
    let classes: Vec<&str> = fx["wrap_class"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    let spanned = fx["spanned"].as_object().unwrap();
    let mut data = PathData::new(&model);
    data.wrap_mode = mode;
    let mut worst: std::collections::BTreeMap<String, (f64, f64, String)> = Default::default();
    for (pi, pose) in fx["poses"].as_array().unwrap().iter().enumerate() {
        let q: Vec<f64> = pose["q"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        let r = model.moment_arms(&mut data, &q).unwrap().clone();
        for (m, l) in pose["lengths"].as_array().unwrap().iter().enumerate() {
            let e = (data.lengths[m] - l.as_f64().unwrap()).abs();
            let w = worst
                .entry(classes[m].to_string())
                .or_insert((0.0, 0.0, String::new()));
            if e > w.0 {
                w.0 = e;
                w.2 = format!("L {} pose {pi}", muscles[m]);
            }
        }
        if let Some(ma) = pose["moment_arms"].as_object() {
            for (mname, vals) in ma {
                let m = model.muscle_index(mname).unwrap();
                for (ci, v) in spanned[mname]
                    .as_array()
                    .unwrap()
                    .iter()
                    .zip(vals.as_array().unwrap())
                {
                    let k = model.coordinate_index(ci.as_str().unwrap()).unwrap();
                    let e = (r[(m, k)] - v.as_f64().unwrap()).abs();
                    let w = worst.get_mut(classes[m]).unwrap();
                    if e > w.1 {
                        w.1 = e;
                        w.2 = format!(
                            "{} | r {mname}/{} pose {pi}: ours {} opensim {}",
                            w.2.split(" | ").next().unwrap_or(""),
                            ci,
                            r[(m, k)],
                            v
                        );
                    }
                }
            }
        }
    }
    eprintln!("{fixture_name} ({mode:?}): {worst:#?}");
    worst
}

/// OpenSim mode: every path (unwrapped, and over cylinders, ellipsoids …) reproduces
/// OpenSim's lengths and `computeMomentArm` to 1e-9 m: the same kinematics and the same wrap
/// algorithms, so only rounding separates them.
fn assert_all_match(w: &std::collections::BTreeMap<String, (f64, f64, String)>) {
    for (class, e) in w {
        assert!(e.0 < 1e-9 && e.1 < 1e-9, "{class}: {e:?}");
    }
}

/// Wires over one sphere or cylinder in geodesic mode: ours is the shortest (geodesic) wire,
/// OpenSim's classic WrapCylinder is not a geodesic when the wire is pitched along the axis,
/// so ours may only be shorter (never longer by more than rounding). Unwrapped paths agree
/// to 1e-9 m in both modes.
fn assert_geodesic_not_longer(model_file: &str, fixture_name: &str) -> f64 {
    let w = compare(model_file, fixture_name, WrapMode::Geodesic);
    let none = &w["none"];
    assert!(none.0 < 1e-9 && none.1 < 1e-9, "{none:?}");
    let model = Model::import(format!("{ROOT}{model_file}")).unwrap();
    let fx = fixture(fixture_name);
    let wraps = fx["wraps"].as_object().unwrap();
    let mut data = PathData::new(&model);
    data.wrap_mode = WrapMode::Geodesic;
    let mut worst_shorter: f64 = 0.0;
    for pose in fx["poses"].as_array().unwrap() {
        let q: Vec<f64> = pose["q"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        model.muscle_lengths(&mut data, &q).unwrap();
        for (m, name) in model.muscle_names().enumerate() {
            let Some(w) = wraps.get(name).and_then(|w| w.as_array()) else {
                continue;
            };
            let single = w.len() == 1
                && matches!(w[0]["type"].as_str(), Some("WrapCylinder" | "WrapSphere"));
            if !single {
                continue;
            }
            let d = data.lengths[m] - pose["lengths"][m].as_f64().unwrap();
            assert!(
                d < 1e-9,
                "{name}: ours {} longer than OpenSim's by {d:e}",
                data.lengths[m]
            );
            worst_shorter = worst_shorter.min(d);
        }
    }
    eprintln!(
        "{fixture_name}: geodesic single-cylinder wraps shorter than OpenSim by up to {:.3e} m",
        -worst_shorter
    );
    worst_shorter
}

fn check(model_file: &str, fixture_name: &str) {
    assert_all_match(&compare(model_file, fixture_name, WrapMode::OpenSim));
    assert_geodesic_not_longer(model_file, fixture_name);
}

#[test]
fn gait2392_paths_match_opensim() {
    check("assets/opensim/gait2392/subject01_simbody.osim", "gait2392");
}

#[test]
fn arm26_paths_match_opensim() {
    check("assets/opensim/arm26/arm26.osim", "arm26");
}

#[test]
fn rajagopal_paths_match_opensim() {
    check(
        "assets/opensim/rajagopal2016/Rajagopal2016.osim",
        "rajagopal2016",
    );
}

#[test]
fn walk3d_paths_match_opensim() {
    check("assets/opensim/walk3d/subject_walk_scaled.osim", "walk3d");
}

/// Geodesic mode: the moment arms are the exact −dL/dq of the geodesic length. Checked by
/// central differences (h = 1e-6 rad: truncation ~h²·L‴ and rounding ~1e-16/h, both below
/// 1e-8 m) on every wrapped muscle of Rajagopal2016 at 21 poses, skipping kinks (contact
/// changes) where the one-sided differences disagree by more than 1e-5.
#[test]
fn geodesic_moment_arms_are_exact_derivatives() {
    let model = Model::import(format!(
        "{ROOT}assets/opensim/rajagopal2016/Rajagopal2016.osim"
    ))
    .unwrap();
    let fx = fixture("rajagopal2016");
    let wraps = fx["wraps"].as_object().unwrap();
    let spanned = fx["spanned"].as_object().unwrap();
    let mut data = PathData::new(&model);
    data.wrap_mode = WrapMode::Geodesic;
    let (mut checked, mut worst) = (0, 0.0f64);
    for pose in fx["poses"].as_array().unwrap() {
        let q: Vec<f64> = pose["q"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        let r = model.moment_arms(&mut data, &q).unwrap().clone();
        let l0 = data.lengths.clone();
        for (m, name) in model.muscle_names().enumerate() {
            if !wraps.contains_key(name) {
                continue;
            }
            for c in spanned[name].as_array().unwrap() {
                let k = model.coordinate_index(c.as_str().unwrap()).unwrap();
                if model.is_dependent(k) {
                    continue;
                }
                let h = 1e-6;
                let mut qp = q.clone();
                qp[k] += h;
                let lp = model.muscle_lengths(&mut data, &qp).unwrap()[m];
                qp[k] -= 2.0 * h;
                let lm = model.muscle_lengths(&mut data, &qp).unwrap()[m];
                let (right, left) = ((lp - l0[m]) / h, (l0[m] - lm) / h);
                if (right - left).abs() > 1e-5 {
                    continue;
                }
                let fd = -(lp - lm) / (2.0 * h);
                worst = worst.max((r[(m, k)] - fd).abs());
                checked += 1;
            }
        }
    }
    eprintln!("geodesic moment arms vs central differences: {checked} pairs, worst {worst:.2e} m");
    assert!(checked > 500, "{checked}");
    assert!(worst < 1e-7, "{worst:e}");
}
