//! Study C cross-checked against Exudyn 1.13.6: the bundled SFLM configuration (serial arm,
//! two flexible links, on the wheeled suspended platform driven over the bump) rebuilt in
//! Exudyn with geometrically exact 2-D beams (`scripts/reference/manipulator_exudyn.py`,
//! fixtures `assets/reference/manipulator/exudyn_sflm*.csv`, 32 and 16 elements per link,
//! h = 1e-5 s). Same platform, wheels, struts, suspension, tyre law, road bump, link masses,
//! section and damping, joint drives (closed-form inverse kinematics of the same task),
//! payload, static-equilibrium start; different beam element and beam theory (see
//! `beam_theory_explains_the_deflection_difference`).
#![allow(clippy::print_stderr)]

use apps::manipulator::model::{BuildOptions, build};
use apps::manipulator::{ConfigRun, ManipulatorConfig, config::BUNDLED, simulate_config};
use flexbody::{Body, GeneralizedAlpha, Model, consistent_state, simulate, static_equilibrium};
use nalgebra::{DVector, Rotation2, Vector2};

/// Fixture columns: t, end effector x, y (world), platform x, y, angle, link 1 and link 2 tip
/// deflections (m), torques 1 and 2 (N·m).
type Row = [f64; 10];

fn fixture(name: &str) -> Vec<Row> {
    let path = format!(
        "{}/../../assets/reference/manipulator/{name}",
        env!("CARGO_MANIFEST_DIR")
    );
    std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("{path}: {e}"))
        .lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with('t'))
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            v.try_into().unwrap()
        })
        .collect()
}

fn sflm() -> (ManipulatorConfig, String) {
    let (file, text) = BUNDLED
        .iter()
        .find(|(f, _)| f.ends_with("sflm.toml"))
        .unwrap();
    (
        ManipulatorConfig::from_toml(file, text).unwrap(),
        (*file).to_string(),
    )
}

fn col(run: &ConfigRun, name: &str) -> Vec<f64> {
    run.histories
        .column(name)
        .unwrap_or_else(|| panic!("column {name}"))
}

/// Length of the polyline through the fixture's end-effector positions (m).
fn path_length(rows: &[Row]) -> f64 {
    rows.windows(2)
        .map(|w| (w[1][1] - w[0][1]).hypot(w[1][2] - w[0][2]))
        .sum()
}

/// Max over the samples of |a − b| in column k.
fn max_diff(a: &[Row], b: &[Row], k: usize) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x[k] - y[k]).abs())
        .fold(0.0, f64::max)
}

/// (max, RMS) end-effector distance.
fn ee_diff(a: &[Row], b: &[Row]) -> (f64, f64) {
    let d: Vec<f64> = a
        .iter()
        .zip(b)
        .map(|(x, y)| (x[1] - y[1]).hypot(x[2] - y[2]))
        .collect();
    let rms = (d.iter().map(|x| x * x).sum::<f64>() / d.len() as f64).sqrt();
    (d.iter().copied().fold(0.0, f64::max), rms)
}

fn peak(rows: &[Row], k: usize) -> f64 {
    rows.iter().map(|r| r[k].abs()).fold(0.0, f64::max)
}

/// The bundled SFLM model as `apps` builds it, with the links' geometric stiffening set to
/// `stiffening`, started and integrated as `simulate_config` does; rows in fixture layout.
fn run_flexbody(cfg: &ManipulatorConfig, file: &str, stiffening: bool) -> Vec<Row> {
    let built = build(cfg, file, BuildOptions::default()).unwrap();
    let mut desc = built.model.description.clone();
    for b in &mut desc.bodies {
        if let Body::Flexible(f) = b {
            f.geometric_stiffening = stiffening;
        }
    }
    let m = Model::new(desc).unwrap();
    let (q0, _) = m.initial_state();
    let eq = static_equilibrium(&m, &q0, 0.0).unwrap();
    let mut v0 = DVector::zeros(m.nq);
    for b in 0..m.nbody() {
        v0[m.body_coordinates(b).start] = cfg.simulation.speed;
    }
    let start = consistent_state(&m, &eq.q, &v0, 0.0).unwrap();
    let mut settings = GeneralizedAlpha::new(cfg.simulation.step, cfg.simulation.spectral_radius);
    settings.output_every = 5;
    let sol = simulate(&m, &settings, &start, cfg.simulation.duration).unwrap();
    let ee = built.end_effector.clone().unwrap();
    let pc = m.body_coordinates(built.platform).start;
    sol.samples
        .iter()
        .map(|s| {
            let q = s.q.as_slice();
            let (r, _) = m.marker_pose(q, &ee);
            let lambda = consistent_state(&m, &s.q, &s.v, s.t).unwrap().lambda;
            let tip = |k: usize| {
                let l = &built.links[k];
                m.node_deformation(q, l.body, l.tip_node.unwrap())
                    .unwrap()
                    .0
                    .y
            };
            let tau = |k: usize| -lambda[m.constraint_rows(built.drivers[k]).start];
            [
                s.t,
                r.x,
                r.y,
                q[pc],
                q[pc + 1],
                q[pc + 2],
                tip(0),
                tip(1),
                tau(0),
                tau(1),
            ]
        })
        .collect()
}

/// The bundled SFLM, exactly as `sinew manipulator` runs it (4 interdependent-interpolation
/// Timoshenko elements per link, linear floating frame, h = 1e-4, ρ∞ = 0.8), against the
/// converged Exudyn model over 0–0.145 s at the 291 output times.
///
/// End-effector trajectory (world) within 1 %: max |r_ours − r_Exudyn| divided by the length
/// of the Exudyn end-effector path (72.6 mm). The path length is the trajectory's own scale:
/// the arm's reach (1 m) would make any error look small, and the path (task 0.1 m in the
/// platform frame, platform travel 43.5 mm, pitch 3.9° on the suspension) is what the
/// trajectory covers. Observed 0.37 % (0.27 mm; RMS 0.19 mm). The same 1 % bound holds for
/// the study's headline output, the error against the rigid stationary-base reference (peak
/// 75.2 mm, observed difference 0.15 mm = 0.20 %), and for the dynamic platform pitch (peak
/// change 3.88°, observed 0.015° = 0.38 %). The static actuator torques (t = 0, lever arms
/// of the deflected arm) agree within 0.1 % (observed 0.04 %): the static deflection
/// difference of 0.18 mm changes the ~0.5 m lever arms by that order. The Exudyn reference itself is converged: 16 → 32
/// elements moves its end effector by 1.4e-5 m, 2 % of the 1 % bound; so is ours (8 elements
/// per link or h = 2e-5 move it by < 1e-7 m): the difference is the model, not the mesh.
#[test]
fn sflm_end_effector_matches_exudyn() {
    let (cfg, file) = sflm();
    let exu = fixture("exudyn_sflm.csv");
    let exu16 = fixture("exudyn_sflm_16el_h1e-05.csv");
    let run = simulate_config(
        &cfg,
        &file,
        BuildOptions::default(),
        cfg.simulation.duration,
    )
    .unwrap();
    let t = col(&run, "t (s)");
    assert_eq!(t.len(), exu.len());
    let cols = [
        "end effector x (m)",
        "end effector y (m)",
        "platform x (m)",
        "link 1 tip deflection (m)",
        "link 2 tip deflection (m)",
        "torque 1 (N m)",
        "torque 2 (N m)",
        "error (m)",
        "platform pitch (deg)",
    ]
    .map(|c| col(&run, c));
    let ours: Vec<Row> = (0..t.len())
        .map(|i| {
            let c = |k: usize| cols[k][i];
            // platform y and angle are not in the histories; columns 4 and 5 unused here
            [t[i], c(0), c(1), c(2), 0.0, 0.0, c(3), c(4), c(5), c(6)]
        })
        .collect();
    for (a, b) in ours.iter().zip(&exu) {
        assert!(
            (a[0] - b[0]).abs() < 1e-9,
            "sample times {} vs {}",
            a[0],
            b[0]
        );
    }
    let path = path_length(&exu);
    let (max_ee, rms_ee) = ee_diff(&ours, &exu);
    let (conv_ee, _) = ee_diff(&exu16, &exu);

    // the study's error against the rigid stationary-base reference, from Exudyn's own
    // static equilibrium (platform pose at t = 0)
    let (p_eq, th_eq) = (Vector2::new(exu[0][3], exu[0][4]), exu[0][5]);
    let mount = Vector2::new(0.0, cfg.platform.mount_height);
    let mut peak_err: f64 = 0.0;
    let mut err_diff: f64 = 0.0;
    let mut peak_pitch: f64 = 0.0;
    let mut pitch_diff: f64 = 0.0;
    for (i, r) in exu.iter().enumerate() {
        let task = apps::manipulator::model::task_point(&cfg, r[0])[0];
        let reference = p_eq
            + Vector2::new(cfg.simulation.speed * r[0], 0.0)
            + Rotation2::new(th_eq) * (mount + task);
        let e = (Vector2::new(r[1], r[2]) - reference).norm();
        peak_err = peak_err.max(e);
        err_diff = err_diff.max((e - cols[7][i]).abs());
        let pitch = (r[5] - th_eq).to_degrees();
        peak_pitch = peak_pitch.max(pitch.abs());
        pitch_diff = pitch_diff.max((pitch - cols[8][i]).abs());
    }
    let torque0 = [
        (ours[0][8] - exu[0][8]).abs() / exu[0][8].abs(),
        (ours[0][9] - exu[0][9]).abs() / exu[0][9].abs(),
    ];
    eprintln!(
        "SFLM vs Exudyn: end effector max {:.4} mm ({:.3} % of the {:.1} mm path), RMS {:.4} mm; Exudyn 16 vs 32 elements {:.2e} m",
        1e3 * max_ee,
        100.0 * max_ee / path,
        1e3 * path,
        1e3 * rms_ee,
        conv_ee
    );
    eprintln!(
        "  error vs rigid reference: peak {:.3} mm (ours {:.3}), max difference {:.4} mm ({:.3} %); pitch change peak {:.4} deg, max difference {:.5} deg ({:.3} %)",
        1e3 * peak_err,
        1e3 * run.summary.peak_error,
        1e3 * err_diff,
        100.0 * err_diff / peak_err,
        peak_pitch,
        pitch_diff,
        100.0 * pitch_diff / peak_pitch
    );
    eprintln!(
        "  tip deflection max difference link 1 {:.4} mm (peak {:.3}), link 2 {:.4} mm (peak {:.3}); torque max difference {:.3} / {:.3} N m (peaks {:.2} / {:.2}); static torques {:.4} % / {:.4} %",
        1e3 * max_diff(&ours, &exu, 6),
        1e3 * peak(&exu, 6),
        1e3 * max_diff(&ours, &exu, 7),
        1e3 * peak(&exu, 7),
        max_diff(&ours, &exu, 8),
        max_diff(&ours, &exu, 9),
        peak(&exu, 8),
        peak(&exu, 9),
        100.0 * torque0[0],
        100.0 * torque0[1]
    );
    assert!(max_diff(&ours, &exu, 3) < 1e-12, "platform drive x = v t");
    assert!(path > 0.05, "the end effector must move: {path}");
    assert!(max_ee <= 0.01 * path, "{max_ee} vs path {path}");
    assert!(err_diff <= 0.01 * peak_err, "{err_diff} vs {peak_err}");
    assert!(
        pitch_diff <= 0.01 * peak_pitch,
        "{pitch_diff} vs {peak_pitch}"
    );
    assert!(torque0.iter().all(|&r| r <= 1e-3), "{torque0:?}");
    assert!(
        conv_ee <= 0.05 * 0.01 * path,
        "Exudyn mesh convergence {conv_ee}"
    );
}

/// Why the link deflections differ more than the end effector (2.3 % and 4.3 % of their
/// peaks with the product model): the 14 mm links carry axial forces (payload weight and
/// inertia, ~20–80 N against an Euler load of ~1000 N), and Exudyn's geometrically exact
/// beam couples them with bending, flexbody's linear floating frame does not. Switching on
/// flexbody's geometric stiffening (quadratic axial strain) in the same model must (a) bring
/// the static deflections at t = 0 within 0.1 % of Exudyn's, Richardson-extrapolated from 16
/// and 32 elements (its element converges as O(h²); ours is exact for nodal loads) — observed
/// 0.007 % and 0.03 % against 1.2 % and 2.7 % without — and (b) reduce the end-effector
/// difference (observed 0.27 → 0.08 mm) and both tip-deflection differences (0.29 → 0.11 mm,
/// 0.31 → 0.14 mm). The remaining dynamic difference, ~2 % of the link 2 deflection late in
/// the deceleration, is not isolated further (presumably geometric non-linearity beyond the
/// element-averaged quadratic axial strain of flexbody's stiffening term).
#[test]
fn beam_theory_explains_the_deflection_difference() {
    let (cfg, file) = sflm();
    let exu = fixture("exudyn_sflm.csv");
    let exu16 = fixture("exudyn_sflm_16el_h1e-05.csv");
    let linear = run_flexbody(&cfg, &file, false);
    let stiff = run_flexbody(&cfg, &file, true);
    assert_eq!(linear.len(), exu.len());
    let extrapolated = |k: usize| exu[0][k] + (exu[0][k] - exu16[0][k]) / 3.0;
    let static_rel =
        |rows: &[Row], k: usize| (rows[0][k] - extrapolated(k)).abs() / extrapolated(k).abs();
    let (lin_ee, _) = ee_diff(&linear, &exu);
    let (stiff_ee, stiff_rms) = ee_diff(&stiff, &exu);
    eprintln!(
        "static tip deflections vs Exudyn (extrapolated {:.5} / {:.5} mm): linear {:.3} % / {:.3} %, stiffened {:.4} % / {:.4} %",
        1e3 * extrapolated(6),
        1e3 * extrapolated(7),
        100.0 * static_rel(&linear, 6),
        100.0 * static_rel(&linear, 7),
        100.0 * static_rel(&stiff, 6),
        100.0 * static_rel(&stiff, 7)
    );
    eprintln!(
        "dynamic max differences, linear -> stiffened: end effector {:.4} -> {:.4} mm (RMS {:.4}), tip 1 {:.4} -> {:.4} mm, tip 2 {:.4} -> {:.4} mm, torque 1 {:.3} -> {:.3} N m, torque 2 {:.3} -> {:.3} N m",
        1e3 * lin_ee,
        1e3 * stiff_ee,
        1e3 * stiff_rms,
        1e3 * max_diff(&linear, &exu, 6),
        1e3 * max_diff(&stiff, &exu, 6),
        1e3 * max_diff(&linear, &exu, 7),
        1e3 * max_diff(&stiff, &exu, 7),
        max_diff(&linear, &exu, 8),
        max_diff(&stiff, &exu, 8),
        max_diff(&linear, &exu, 9),
        max_diff(&stiff, &exu, 9)
    );
    for k in [6, 7] {
        assert!(
            static_rel(&stiff, k) <= 1e-3,
            "column {k}: {}",
            static_rel(&stiff, k)
        );
        assert!(
            max_diff(&stiff, &exu, k) < max_diff(&linear, &exu, k),
            "column {k}"
        );
    }
    assert!(stiff_ee < lin_ee, "{stiff_ee} vs {lin_ee}");
}
