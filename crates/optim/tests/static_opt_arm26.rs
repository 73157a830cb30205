//! Static optimisation on OpenSim's arm26 (6 Thelen muscles, 2 DOFs, 121 frames) against
//! OpenSim 4.6's own StaticOptimization and against scipy's SLSQP on the same matrices.
//!
//! Fixture `assets/reference/optim/arm26_so.json`, written by
//! `scripts/reference/optim_arm26_opensim.py` from the model's own SO setup (p = 2,
//! use_muscle_physiology, 6-Hz filtered IK, 0.01 ≤ a ≤ 1, no reserves): per frame the moment
//! arms, the force per unit activation and the required generalized forces that OpenSim's SO
//! uses, OpenSim's activations and SLSQP's (ftol 1e-15). Model: opensim-org/opensim-models,
//! CC BY 3.0.
//!
//! Tolerances. SLSQP solves the identical QP tightly and the QP is strictly convex (unique
//! argmin): the default active-set method (exact to rounding) and clarabel with gaps at 1e-12
//! agree with it to 1e-7 (measured ~1e-9, SLSQP's own accuracy); clarabel with its default
//! settings to 1e-5 (measured 1.3e-6: Σa² ≈ 1e-3, so the default absolute gap 1e-8 is
//! loose). OpenSim's IPOPT stops at its convergence criterion 1e-4 with a
//! limited-memory Hessian: its activations satisfy the constraints (checked to 1e-5 N·m) but
//! its objective is 0.02–4.4 % above the optimum, so against OpenSim we assert: our objective
//! ≤ OpenSim's, within 5 % of it, and activations within 5e-3 (measured max 4.4e-3).

use optim::{
    QpMethod, SolverSettings, SparseMatrix, StaticOptFrame, StaticOptModel, static_optimization,
};
use serde_json::Value;

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

#[test]
#[allow(clippy::print_stderr)]
fn arm26_matches_opensim_and_slsqp() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../assets/reference/optim/arm26_so.json"
    );
    let doc: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let mut model = StaticOptModel::new(2, 6);
    model.min_activation = floats(&doc["min_control"]);
    model.max_activation = floats(&doc["max_control"]);
    let frames = doc["frames"].as_array().unwrap();
    assert_eq!(frames.len(), 121);
    // Σa² is ~1e-3 here, so clarabel's default absolute gap 1e-8 stops early (argmin error
    // ~1e-6); the SLSQP comparison uses gaps of 1e-12
    let clarabel = SolverSettings {
        qp_method: QpMethod::Clarabel,
        ..SolverSettings::default()
    };
    let tight = SolverSettings {
        tol_gap_abs: 1e-12,
        tol_gap_rel: 1e-12,
        tol_feas: 1e-10,
        ..clarabel.clone()
    };
    let (mut max_default, mut max_active, mut active_set_frames) = (0.0_f64, 0.0_f64, 0);
    let (mut max_scipy, mut max_opensim, mut max_rel_obj, mut min_rel_obj) =
        (0.0_f64, 0.0_f64, 0.0_f64, f64::MAX);
    for (k, fr) in frames.iter().enumerate() {
        let arms: Vec<f64> = fr["moment_arms"]
            .as_array()
            .unwrap()
            .iter()
            .flat_map(floats)
            .collect();
        let frame = StaticOptFrame {
            moment_arms: SparseMatrix::from_dense_row_major(2, 6, &arms).unwrap(),
            active_force: floats(&fr["active_force"]),
            passive_force: vec![0.0; 6],
            generalized_forces: floats(&fr["tau"]),
            reserve_arms: None,
        };
        let r = static_optimization(&model, &frame, &SolverSettings::default()).unwrap();
        let rc = static_optimization(&model, &frame, &clarabel).unwrap();
        let rt = static_optimization(&model, &frame, &tight).unwrap();
        if r.method == QpMethod::ActiveSet {
            active_set_frames += 1;
        }
        let scipy = floats(&fr["scipy_activations"]);
        let osim = floats(&fr["activations"]);
        let e_scipy = rt
            .activations
            .iter()
            .zip(&scipy)
            .fold(0.0_f64, |m, (a, b)| m.max((a - b).abs()));
        let e_active = r
            .activations
            .iter()
            .zip(&scipy)
            .fold(0.0_f64, |m, (a, b)| m.max((a - b).abs()));
        let e_default = rc
            .activations
            .iter()
            .zip(&scipy)
            .fold(0.0_f64, |m, (a, b)| m.max((a - b).abs()));
        let e_osim = r
            .activations
            .iter()
            .zip(&osim)
            .fold(0.0_f64, |m, (a, b)| m.max((a - b).abs()));
        let obj_osim: f64 = osim.iter().map(|a| a * a).sum();
        let rel = (obj_osim - r.objective) / r.objective;
        assert!(e_scipy < 1e-7, "frame {k}: |a − a_slsqp| = {e_scipy}");
        assert!(
            e_active < 1e-7,
            "frame {k}: active set |a − a_slsqp| = {e_active}"
        );
        assert!(
            e_default < 1e-5,
            "frame {k}: default settings |a − a_slsqp| = {e_default}"
        );
        assert!(e_osim < 5e-3, "frame {k}: |a − a_opensim| = {e_osim}");
        assert!(
            rel > -1e-7 && rel < 0.05,
            "frame {k}: OpenSim objective {obj_osim} vs {}",
            r.objective
        );
        assert!(
            r.max_torque_error < 1e-6,
            "frame {k}: {}",
            r.max_torque_error
        );
        // OpenSim's activations satisfy the same equality (the matrices are OpenSim's)
        let mut tau = [0.0; 2];
        let forces: Vec<f64> = osim
            .iter()
            .zip(&frame.active_force)
            .map(|(a, f)| a * f)
            .collect();
        frame.moment_arms.mul_vec(&forces, &mut tau);
        for (j, (t, g)) in tau.iter().zip(&frame.generalized_forces).enumerate() {
            assert!((t - g).abs() < 1e-5, "frame {k} dof {j}");
        }
        max_scipy = max_scipy.max(e_scipy);
        max_default = max_default.max(e_default);
        max_active = max_active.max(e_active);
        max_opensim = max_opensim.max(e_osim);
        max_rel_obj = max_rel_obj.max(rel);
        min_rel_obj = min_rel_obj.min(rel);
    }
    // every frame is regular (2 DOFs reached by free muscles): none is handed to clarabel
    assert_eq!(active_set_frames, 121);
    eprintln!(
        "arm26, 121 frames: max |a − a_SLSQP| active set {max_active:.2e}, clarabel tight {max_scipy:.2e} (default settings {max_default:.2e}), max |a − a_OpenSim| {max_opensim:.2e}, OpenSim objective above ours by {:.2e}..{:.2e} (relative)",
        min_rel_obj, max_rel_obj
    );
}
