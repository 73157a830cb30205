//! Study A dynamics end to end: inverse dynamics, static optimisation (vs OpenSim 4.6 on the
//! same motion, `assets/reference/eye/upat_v3_static_optimization.json`), the UPAT 15°
//! reference and the LGVI forward check.
#![allow(clippy::print_stderr, clippy::needless_range_loop)]

use apps::eye::{EyeOptions, run_full};

const SO_FIXTURE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../assets/reference/eye/upat_v3_static_optimization.json"
);
const UPAT_STATES: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../assets/eye/upat/UPAT_Eye_Model_Passive_Pulleys_v3_State_h15v0kv0.sto"
);

#[derive(serde::Deserialize)]
struct SoFixture {
    time: Vec<f64>,
    activations: Vec<[f64; 6]>,
}

#[test]
fn study_runs_and_checks_hold() {
    let dir = std::env::temp_dir().join(format!("sinew-eye-test-{}", std::process::id()));
    let options = EyeOptions {
        out_dir: Some(dir.clone()),
        ..EyeOptions::default()
    };
    let r = run_full(&options).unwrap();
    let s = &r.summary;
    eprintln!("{s:#?}");
    // the required torque is met exactly by the optimised forces
    assert!(
        s.max_torque_residual < 1e-9,
        "torque residual {}",
        s.max_torque_residual
    );
    // forward check (LGVI, 4 substeps per frame) within 0.1° of the plan
    assert!(
        s.forward_max_error_deg <= 0.1,
        "forward error {}°",
        s.forward_max_error_deg
    );
    assert!(r.dynamics.iter().all(|d| {
        d.activations
            .iter()
            .all(|a| a.is_finite() && (0.0..=1.0).contains(a))
    }));
    // files
    for f in [
        "eye.html",
        "section.html",
        "eye_motion.sto",
        "dynamics.csv",
        "moment_arms.csv",
        "activations.svg",
        "activations.png",
        "muscle_paths.svg",
    ] {
        assert!(dir.join(f).is_file(), "{f} missing");
    }
    let html = std::fs::read_to_string(dir.join("section.html")).unwrap();
    assert!(html.contains("<section id=\"eye\">") && html.contains("activations.svg"));

    // OpenSim's static optimisation of the same motion and model (F_pas dropped as OpenSim
    // does): activations within 0.01 RMS per muscle
    let fx: SoFixture =
        serde_json::from_str(&std::fs::read_to_string(SO_FIXTURE).unwrap()).unwrap();
    let mut sq = [0.0; 6];
    let mut n = 0;
    for (t, a_os) in fx.time.iter().zip(&fx.activations) {
        let Some(k) = r.motion.frames.iter().position(|f| (f.t - t).abs() < 1e-9) else {
            continue;
        };
        let ours = r.activations_opensim_convention[k];
        for m in 0..6 {
            sq[m] += (ours[m] - a_os[m]).powi(2);
        }
        n += 1;
    }
    assert!(
        n as f64 >= 0.9 * fx.time.len() as f64 && n > 100,
        "{n} matching frames"
    );
    let rms = sq.map(|v| (v / n as f64).sqrt());
    eprintln!("activation RMS vs OpenSim SO over {n} frames: {rms:?}");
    assert!(rms.iter().all(|v| *v <= 0.01), "RMS {rms:?}");

    // UPAT reference: the forward simulation of a 15° adduction ends with MR ≈ 0.088, LR ≈ 0
    let text = std::fs::read_to_string(UPAT_STATES).unwrap();
    let lines: Vec<&str> = text
        .lines()
        .skip_while(|l| l.trim() != "endheader")
        .skip(1)
        .collect();
    let cols: Vec<&str> = lines[0].split_whitespace().collect();
    let col = |name: &str| cols.iter().position(|c| *c == name).unwrap();
    let (imr, ilr, iq) = (
        col("r_Medial_Rectus.activation"),
        col("r_Lateral_Rectus.activation"),
        col("r_eye_add_abd"),
    );
    let last: Vec<Vec<f64>> = lines[1..]
        .iter()
        .map(|l| l.split_whitespace().map(|v| v.parse().unwrap()).collect())
        .filter(|r: &Vec<f64>| r[0] >= 0.7)
        .collect();
    let mean = |i: usize| last.iter().map(|r| r[i]).sum::<f64>() / last.len() as f64;
    let (mr_ref, lr_ref, q_ref) = (mean(imr), mean(ilr), mean(iq));
    let a = s.steady_activations_after_first_saccade;
    eprintln!(
        "UPAT steady (t ≥ 0.7 s): MR {mr_ref:.4}, LR {lr_ref:.4} at {:.2}°; Sinew: MR {:.4}, LR {:.4}",
        q_ref.to_degrees(),
        a[1],
        a[0]
    );
    assert!((q_ref.to_degrees() - 14.9).abs() < 0.1);
    assert!(lr_ref < 1e-3 && a[0] < 1e-3, "LR should be silent");
    // MR: SO (Σa², all six muscles share the load) vs UPAT's PD fixation controller; the
    // tolerance is the spread of UPAT's own steady activations of the other muscles (0.017)
    assert!(
        (a[1] - mr_ref).abs() < 0.017,
        "MR {} vs UPAT {mr_ref}",
        a[1]
    );
    // SINEW_EYE_KEEP=1 keeps the outputs (e.g. eye_motion.sto for
    // scripts/reference/eye_static_optimization.py)
    if std::env::var_os("SINEW_EYE_KEEP").is_none() {
        let _ = std::fs::remove_dir_all(&dir);
    } else {
        eprintln!("outputs kept in {}", dir.display());
    }
}

#[test]
fn model_damping_makes_saccades_infeasible_and_says_when() {
    // the model's tissue viscosity (2e-3 N·m·s/rad) exceeds what the agonist can produce at
    // saccadic speeds: static optimisation reports the first infeasible frame
    let options = EyeOptions {
        tissue_damping_scale: 1.0,
        ..EyeOptions::default()
    };
    let e = run_full(&options).unwrap_err();
    assert!(
        matches!(e, apps::eye::EyeError::Optimization { t, .. } if t > 0.1 && t < 0.2),
        "{e}"
    );
}
