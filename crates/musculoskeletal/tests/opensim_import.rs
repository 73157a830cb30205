//! Every bundled `.osim` imports with OpenSim 4.6's counts (fixtures
//! `assets/reference/musculoskeletal/<model>_counts.json`), and the 520-muscle full-body
//! model's paths match OpenSim.
#![allow(clippy::print_stderr)]

mod common;
use common::{ROOT, json};

use musculoskeletal::{Model, PathData};
use serde_json::Value;

fn counts(model_file: &str, fixture: &str) {
    let model = Model::import(format!("{ROOT}{model_file}")).unwrap();
    let d = model.description();
    let fx = json(fixture);
    let n = |k: &str| fx[k]["count"].as_u64().unwrap() as usize;
    assert_eq!(d.skeleton.bodies.len(), n("bodies"), "bodies");
    assert_eq!(d.coordinates.len(), n("coordinates"), "coordinates");
    assert_eq!(d.muscles.len(), n("muscles"), "muscles");
    assert_eq!(d.couplers.len(), n("constraints"), "constraints");
    assert_eq!(d.wrap_objects.len(), n("wrap_objects"), "wrap objects");
    assert_eq!(
        d.markers.len(),
        fx["markers"].as_u64().unwrap() as usize,
        "markers"
    );
    assert_eq!(
        model.skeleton().nv(),
        fx["nu"].as_u64().unwrap() as usize,
        "mobilities"
    );
    // names and classes in order
    let items = fx["muscles"]["items"].as_array().unwrap();
    for (m, it) in d.muscles.iter().zip(items) {
        assert_eq!(m.name, it["name"].as_str().unwrap());
        assert_eq!(m.class, it["class"].as_str().unwrap());
    }
    let coords = fx["coordinates"]["items"].as_array().unwrap();
    for (c, it) in d.coordinates.iter().zip(coords) {
        assert_eq!(c.name, it["name"].as_str().unwrap());
        assert_eq!(c.locked, it["locked"].as_bool().unwrap(), "{}", c.name);
    }
    let total: f64 = d.skeleton.bodies.iter().map(|b| b.mass).sum();
    assert!(
        (total - fx["total_mass_kg"].as_f64().unwrap()).abs() < 1e-9,
        "mass {total}"
    );
}

#[test]
fn all_bundled_models_import_with_opensim_counts() {
    counts(
        "assets/opensim/gait2392/subject01_simbody.osim",
        "gait2392_counts.json",
    );
    counts("assets/opensim/arm26/arm26.osim", "arm26_counts.json");
    counts(
        "assets/opensim/rajagopal2016/Rajagopal2016.osim",
        "rajagopal2016_counts.json",
    );
    counts(
        "assets/opensim/walk3d/subject_walk_scaled.osim",
        "walk3d_counts.json",
    );
    counts(
        "assets/opensim/fullbody/cyclistFullBodyMuscle.osim",
        "fullbody_counts.json",
    );
}

#[test]
fn upat_eye_models_import() {
    for v in ["v3", "v4"] {
        let m = Model::import(format!(
            "{ROOT}assets/eye/upat/UPAT_Eye_Model_Passive_Pulleys_{v}.osim"
        ))
        .unwrap();
        let d = m.description();
        assert_eq!(
            (
                d.skeleton.bodies.len(),
                d.coordinates.len(),
                d.muscles.len()
            ),
            (2, 6, 6),
            "{v}"
        );
        assert_eq!(d.couplers.len(), 3, "{v}: left eye coupled to the right");
        assert_eq!(d.coordinate_forces.len(), 3, "{v}: passive tissue forces");
        // the plugin-only FixationController is reported, not dropped silently
        assert!(
            d.report
                .skipped
                .iter()
                .any(|s| s.class == "FixationController"),
            "{v}"
        );
    }
}

/// The 520-muscle full-body model (418 ConditionalPathPoints, 60 cylinders, 9 ellipsoids,
/// patella couplers): OpenSim-mode lengths at 21 poses and moment arms at 5 poses to 1e-9 m.
#[test]
fn fullbody_paths_match_opensim() {
    let model = Model::import(format!(
        "{ROOT}assets/opensim/fullbody/cyclistFullBodyMuscle.osim"
    ))
    .unwrap();
    let fx = json("fullbody_poses.json");
    let spanned = fx["spanned"].as_object().unwrap();
    let mut data = PathData::new(&model);
    let (mut worst_l, mut worst_r) = (0.0f64, 0.0f64);
    for pose in fx["poses"].as_array().unwrap() {
        let q: Vec<f64> = pose["q"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        let r = model.moment_arms(&mut data, &q).unwrap().clone();
        for (m, l) in pose["lengths"].as_array().unwrap().iter().enumerate() {
            worst_l = worst_l.max((data.lengths[m] - l.as_f64().unwrap()).abs());
        }
        if let Some(ma) = pose["moment_arms"].as_object() {
            for (name, vals) in ma {
                let m = model.muscle_index(name).unwrap();
                for (c, v) in spanned[name]
                    .as_array()
                    .unwrap()
                    .iter()
                    .zip(vals.as_array().unwrap())
                {
                    let k = model.coordinate_index(c.as_str().unwrap()).unwrap();
                    worst_r = worst_r.max((r[(m, k)] - v.as_f64().unwrap()).abs());
                }
            }
        }
    }
    eprintln!("fullbody: lengths {worst_l:.2e} m, moment arms {worst_r:.2e} m");
    assert!(
        worst_l < 1e-9 && worst_r < 1e-9,
        "lengths {worst_l:e}, moment arms {worst_r:e}"
    );
}

/// Millard curve parameters as OpenSim resolves them (the UPAT v3 muscles use non-default
/// curves and leave optional stiffnesses empty): equal to the parameters OpenSim 4.6 reports,
/// stored in the eye study's fixture (`scripts/reference/eye_model.py`).
#[test]
fn millard_curve_parameters_match_opensim() {
    let m = Model::import(format!(
        "{ROOT}assets/eye/upat/UPAT_Eye_Model_Passive_Pulleys_v3.osim"
    ))
    .unwrap();
    let fx: Value = serde_json::from_str(
        &std::fs::read_to_string(format!("{ROOT}assets/reference/eye/upat_v3_model.json")).unwrap(),
    )
    .unwrap();
    for mu in fx["muscles"].as_array().unwrap() {
        let name = mu["name"].as_str().unwrap();
        let d = m.description().muscle(name).unwrap();
        let muscle::CurveFamily::Millard(c) = &d.spec.curves else {
            panic!("{name}: not Millard")
        };
        let ours = serde_json::to_value(c.parameters()).unwrap();
        for (curve, fields) in mu["curves"].as_object().unwrap() {
            for (k, v) in fields.as_object().unwrap() {
                let a = ours[curve][k].as_f64().unwrap_or(f64::NAN);
                let b = v.as_f64().unwrap();
                assert!(
                    (a - b).abs() <= 1e-12 * (1.0 + b.abs()),
                    "{name} {curve}.{k}: ours {a}, OpenSim {b}"
                );
            }
        }
    }
}
