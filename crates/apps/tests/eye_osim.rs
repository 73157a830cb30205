//! `EyeModel::from_osim` (sinew's own `.osim` importer) against the model OpenSim 4.6 itself
//! reads from the same file (`assets/reference/eye/upat_v3_model.json`, written by
//! `scripts/reference/eye_model.py` through OpenSim's API: Millard curve parameters *in use*,
//! tissue coefficients fitted to OpenSim's evaluated expression forces).
//!
//! Tolerance 1e-12 relative on every number: both sides parse the same decimal strings, so
//! geometry and parameters agree exactly; what is computed (Millard's derived curve
//! parameters, the 3 × 3 tissue fit) differs by round-off (~1e-15 relative).

#![allow(clippy::print_stderr)]

use std::path::{Path, PathBuf};

use apps::eye::{EyeModel, EyePlant, InsertionHandling};
use serde_json::Value;

fn asset(rel: &str) -> PathBuf {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets")).join(rel)
}

/// Walks two JSON trees; numbers within `tol` relative (absolute below 1), strings and
/// booleans equal, except under the keys in `skip`. Returns the worst relative difference.
fn compare(a: &Value, b: &Value, at: &str, skip: &[&str], tol: f64) -> f64 {
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            let mut worst = 0.0_f64;
            for (k, v) in x {
                if skip.contains(&k.as_str()) {
                    continue;
                }
                let w = y
                    .get(k)
                    .unwrap_or_else(|| panic!("{at}.{k}: missing on the right"));
                worst = worst.max(compare(v, w, &format!("{at}.{k}"), skip, tol));
            }
            worst
        }
        (Value::Array(x), Value::Array(y)) => {
            assert_eq!(x.len(), y.len(), "{at}: lengths");
            x.iter()
                .zip(y)
                .enumerate()
                .map(|(i, (v, w))| compare(v, w, &format!("{at}[{i}]"), skip, tol))
                .fold(0.0, f64::max)
        }
        (Value::Number(x), Value::Number(y)) => {
            let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            let e = (x - y).abs() / x.abs().max(y.abs()).max(1.0);
            assert!(e <= tol, "{at}: {x} vs {y} (relative {e:e})");
            e
        }
        _ => {
            assert_eq!(a, b, "{at}");
            0.0
        }
    }
}

fn opensim_v3() -> Value {
    serde_json::from_str(apps::eye::BUNDLED_MODEL_JSON).unwrap()
}

#[test]
fn upat_v3_osim_reads_as_opensim_reads_it() {
    let ours = EyeModel::from_osim(&asset("eye/upat/UPAT_Eye_Model_Passive_Pulleys_v3.osim"))
        .expect("v3 imports");
    let ours = serde_json::to_value(&ours).unwrap();
    // `source` is provenance text; the JSON's extra fields (fit residual, v4 check) are not
    // part of EyeModel and are not visited (the walk goes over our keys)
    let worst = compare(&ours, &opensim_v3(), "model", &["source"], 1e-12);
    eprintln!("v3 .osim vs OpenSim 4.6's reading: worst relative difference {worst:e}");
}

#[test]
fn upat_v4_osim_equals_v3() {
    let v3 =
        EyeModel::from_osim(&asset("eye/upat/UPAT_Eye_Model_Passive_Pulleys_v3.osim")).unwrap();
    let v4 = EyeModel::from_osim(&asset("eye/upat/UPAT_Eye_Model_Passive_Pulleys_v4.osim"))
        .expect("v4 imports (OpenSim 4.6 cannot load it as shipped)");
    let worst = compare(
        &serde_json::to_value(&v4).unwrap(),
        &serde_json::to_value(&v3).unwrap(),
        "model",
        &["source", "name"],
        1e-12,
    );
    eprintln!("v4 vs v3: worst relative difference {worst:e}");
    EyePlant::new(&v4, InsertionHandling::AsModelled).expect("v4 builds a plant");
}

#[test]
fn default_study_runs_on_the_osim_file_with_the_same_moment_arms() {
    let plant = |m: &EyeModel| EyePlant::new(m, InsertionHandling::AsModelled).unwrap();
    let json: EyeModel = serde_json::from_value(opensim_v3()).unwrap();
    let v4 =
        EyeModel::from_osim(&asset("eye/upat/UPAT_Eye_Model_Passive_Pulleys_v4.osim")).unwrap();
    let poses = apps::eye::grid_poses(10.0);
    let a = apps::eye::moment_arms(&plant(&json), &poses).unwrap();
    let b = apps::eye::moment_arms(&plant(&v4), &poses).unwrap();
    let worst = compare(
        &serde_json::to_value(&b).unwrap(),
        &serde_json::to_value(&a).unwrap(),
        "arms",
        &[],
        1e-12,
    );
    eprintln!("moment arms, v4 .osim vs OpenSim-read v3: worst relative difference {worst:e}");
}

#[test]
fn osim_errors_name_the_element() {
    let text =
        std::fs::read_to_string(asset("eye/upat/UPAT_Eye_Model_Passive_Pulleys_v4.osim")).unwrap();
    let p = Path::new("edited.osim");
    // a muscle missing
    let renamed = text.replace("r_Superior_Oblique", "r_Levator");
    let e = EyeModel::from_osim_str(&renamed, p)
        .unwrap_err()
        .to_string();
    assert!(e.contains("SO"), "{e}");
    // a tissue expression of another form
    let bent = text.replacen("-0.002225*q", "-0.002225*sin(q)", 1);
    assert_ne!(bent, text);
    let e = EyeModel::from_osim_str(&bent, p).unwrap_err().to_string();
    assert!(e.contains("tissue force") && e.contains("sin(q)"), "{e}");
    // a file that is not XML
    let e = EyeModel::from_osim_str("<OpenSimDocument", p)
        .unwrap_err()
        .to_string();
    assert!(e.contains("edited.osim"), "{e}");
}
