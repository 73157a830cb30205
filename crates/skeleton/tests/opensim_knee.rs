//! gait2392's knee_r (rotation plus SimmSpline translations of the knee angle, scaled by a
//! MultiplierFunction) and hip_r (three successive rotations, offset parent frame) reproduce
//! OpenSim 4.6's child-in-parent body pose within 1e-9 m / 1e-9 rad, and the child's spatial
//! velocity relative to the parent within 1e-9 m/s / rad/s. Fixture:
//! `assets/reference/skeleton/gait2392_knee_hip.json` from
//! `scripts/reference/skeleton_opensim_knee.py` (model data CC BY 3.0, opensim-org/opensim-models).

use liegroup::SO3;
use nalgebra::{DVector, Matrix3, Vector3};
use serde_json::Value;
use skeleton::*;

#[test]
#[allow(clippy::print_stderr)]
fn gait2392_knee_and_hip_match_opensim() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../assets/reference/skeleton/gait2392_knee_hip.json"
    );
    let reference: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let desc: ModelDescription = serde_json::from_value(reference["model"].clone()).unwrap();
    let model = Model::new(desc).unwrap();
    let mut data = Data::new(&model);
    let (mut worst_p, mut worst_r, mut worst_v) = (0.0f64, 0.0f64, 0.0f64);
    let samples = reference["samples"].as_array().unwrap();
    for s in samples {
        let mut q = neutral(&model);
        let mut v = DVector::zeros(model.nv());
        for (name, x) in s["coordinates"].as_object().unwrap() {
            let c = model
                .coordinates()
                .iter()
                .find(|c| &c.name == name)
                .unwrap();
            // these joints have nq = nv, so the q index is also the v index
            q[c.q_index.unwrap()] = x.as_f64().unwrap();
            v[c.q_index.unwrap()] = s["speeds"][name].as_f64().unwrap();
        }
        forward_kinematics_velocity(&model, &mut data, &q, &v).unwrap();
        let body = model.body_index(s["body"].as_str().unwrap()).unwrap();
        let x = body_pose(&model, &data, body).unwrap();
        let r: Vec<f64> = s["rotation"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        let r_ref = Matrix3::from_row_slice(&r);
        let p: Vec<f64> = s["translation"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        let dp = (x.translation - Vector3::from_column_slice(&p)).amax();
        let dr = SO3::from_matrix_with_tolerance(&(x.rotation.transpose() * r_ref), 1e-6)
            .unwrap()
            .log()
            .norm();
        // spatial velocity of the child body origin relative to the parent, parent axes
        let vel = frame_velocity(&model, &data, body, ReferenceFrame::LocalWorldAligned).unwrap();
        let lin = &s["velocity_in_parent"]["linear"];
        let ang = &s["velocity_in_parent"]["angular"];
        let vref = |j: &Value| Vector3::from_fn(|i, _| j[i].as_f64().unwrap());
        let dv = (vel.linear - vref(lin))
            .amax()
            .max((vel.angular - vref(ang)).amax());
        worst_v = worst_v.max(dv);
        assert!(
            dv < 1e-9,
            "{} velocity at {}: {dv:e}",
            s["joint"],
            s["coordinates"]
        );
        worst_p = worst_p.max(dp);
        worst_r = worst_r.max(dr);
        assert!(
            dp < 1e-9 && dr < 1e-9,
            "{} at {}: {dp:e} m, {dr:e} rad",
            s["joint"],
            s["coordinates"]
        );
    }
    assert!(samples.len() >= 60);
    // the knee really translates along its splines: several mm in x, cm in y over the samples
    let knee_y: Vec<f64> = samples
        .iter()
        .filter(|s| s["joint"] == "knee_r")
        .map(|s| s["translation"][1].as_f64().unwrap())
        .collect();
    let spread = knee_y.iter().cloned().fold(f64::MIN, f64::max)
        - knee_y.iter().cloned().fold(f64::MAX, f64::min);
    assert!(spread > 0.02, "knee y translation spread {spread} m");
    eprintln!(
        "gait2392 knee_r/hip_r vs OpenSim {}: worst {worst_p:.2e} m, {worst_r:.2e} rad, velocity {worst_v:.2e} m/s or rad/s over {} samples",
        reference["opensim_version"],
        samples.len()
    );
}
