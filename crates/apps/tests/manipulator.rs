//! Study C checks that can fail: the rigid five-bar on a stationary base against its own
//! closed-loop kinematics and a virtual-work computation of the actuator torques; flexible
//! arms converging to the rigid one as E grows; the platform alone against the closed-form
//! quarter car; bad configuration files.
#![allow(clippy::print_stderr)]

use apps::manipulator::model::{BuildOptions, leg, task_point};
use apps::manipulator::{ManipulatorConfig, config::BUNDLED, simulate_config, suspension_check};
use nalgebra::Vector2;

fn bundled(name: &str) -> (ManipulatorConfig, String) {
    let (file, text) = BUNDLED
        .iter()
        .find(|(f, _)| f.ends_with(&format!("{}.toml", name.to_lowercase())))
        .expect("bundled config");
    (
        ManipulatorConfig::from_toml(file, text).expect("valid bundled config"),
        (*file).to_string(),
    )
}

fn col(run: &apps::manipulator::ConfigRun, name: &str) -> Vec<f64> {
    run.histories
        .column(name)
        .unwrap_or_else(|| panic!("column {name}"))
}

fn perp(a: f64) -> Vector2<f64> {
    Vector2::new(-a.sin(), a.cos())
}

fn unit(a: f64) -> Vector2<f64> {
    Vector2::new(a.cos(), a.sin())
}

/// PRM on a stationary base is fully driven (0 DOF): the simulated end effector must follow
/// the task exactly (constraint residual ≤ 1e-10, end effector within 1e-9 m of the task —
/// the quintic Hermite joint tables interpolate the exact IK at 1 ms knots, error ~1e-12),
/// and the actuator torques (−λ of the drivers from the constrained dynamics) must equal an
/// independent virtual-work computation from the closed-form leg kinematics,
/// τⱼ = Σ_b [m_b (a_b − g)·∂v_b/∂θ̇ⱼ + I_b α_b ∂ω_b/∂θ̇ⱼ], within 1e-8 relative (observed 3.6e-11: central differences in the constraint
/// acceleration term).
#[test]
fn rigid_parallel_stationary_base_kinematics_and_torques() {
    let (mut cfg, file) = bundled("PRM");
    cfg.simulation.step = 1e-3;
    let run = simulate_config(
        &cfg,
        &file,
        BuildOptions {
            stationary: true,
            ..BuildOptions::default()
        },
        cfg.simulation.duration,
    )
    .unwrap();
    let s = &run.summary;
    eprintln!(
        "PRM stationary: max |C| {:e}, peak arm error {:e} m, peak torques {:?}",
        s.max_constraint_residual, s.peak_arm_error, s.peak_torque
    );
    assert!(s.max_constraint_residual <= 1e-10);
    assert!(s.peak_arm_error <= 1e-9, "{}", s.peak_arm_error);
    assert!(s.peak_error <= 1e-9, "{}", s.peak_error);

    let l: Vec<(f64, f64)> = cfg.links.link.iter().map(|k| (k.length, k.mass)).collect();
    let w = 0.5 * cfg.platform.base_width;
    let (ba, bb) = (Vector2::new(-w, 0.0), Vector2::new(w, 0.0));
    let g = Vector2::new(0.0, -cfg.simulation.gravity);
    let (mp, ip) = (cfg.simulation.payload, cfg.simulation.payload_inertia);
    let t = col(&run, "t (s)");
    let tau = [col(&run, "torque 1 (N m)"), col(&run, "torque 2 (N m)")];
    let mut worst: f64 = 0.0;
    for (k, &tk) in t.iter().enumerate() {
        let p = task_point(&cfg, tk);
        let left = leg(ba, l[0].0, l[2].0, p, cfg.task.branch).unwrap();
        let right = leg(bb, l[1].0, l[3].0, p, -cfg.task.branch).unwrap();
        let [th1, dth1, ddth1] = left.theta;
        let [ph1, dph1, ddph1] = left.phi;
        let [th2, dth2, ddth2] = right.theta;
        let [ph2, dph2, ddph2] = right.phi;
        let acc = |len: f64, a: f64, da: f64, dda: f64| (perp(a) * dda - unit(a) * (da * da)) * len;
        // accelerations of the body centres and the payload
        let a0 = acc(0.5 * l[0].0, th1, dth1, ddth1);
        let a1 = acc(0.5 * l[1].0, th2, dth2, ddth2);
        let ad = acc(l[0].0, th1, dth1, ddth1);
        let ae = acc(l[1].0, th2, dth2, ddth2);
        let a2 = ad + acc(0.5 * l[2].0, ph1, dph1, ddph1);
        let a3 = ae + acc(0.5 * l[3].0, ph2, dph2, ddph2);
        let ac = p[2];
        for (j, expected) in tau.iter().enumerate() {
            // partial velocities for a unit rate of actuated joint j
            let (vd, ve) = if j == 0 {
                (perp(th1) * l[0].0, Vector2::zeros())
            } else {
                (Vector2::zeros(), perp(th2) * l[1].0)
            };
            // vd + L2 ω2 ⊥2 = ve + L3 ω3 ⊥3
            let m = nalgebra::Matrix2::from_columns(&[perp(ph1) * l[2].0, -perp(ph2) * l[3].0]);
            let om = m.try_inverse().unwrap() * (ve - vd);
            let (w2, w3) = (om[0], om[1]);
            let (w0, w1) = if j == 0 { (1.0, 0.0) } else { (0.0, 1.0) };
            let v0 = perp(th1) * (0.5 * l[0].0 * w0);
            let v1 = perp(th2) * (0.5 * l[1].0 * w1);
            let v2 = vd + perp(ph1) * (0.5 * l[2].0 * w2);
            let v3 = ve + perp(ph2) * (0.5 * l[3].0 * w3);
            let vc = vd + perp(ph1) * (l[2].0 * w2);
            let inertia = |mass: f64, len: f64| mass * len * len / 12.0;
            let virt = l[0].1 * (a0 - g).dot(&v0)
                + inertia(l[0].1, l[0].0) * ddth1 * w0
                + l[1].1 * (a1 - g).dot(&v1)
                + inertia(l[1].1, l[1].0) * ddth2 * w1
                + l[2].1 * (a2 - g).dot(&v2)
                + inertia(l[2].1, l[2].0) * ddph1 * w2
                + l[3].1 * (a3 - g).dot(&v3)
                + inertia(l[3].1, l[3].0) * ddph2 * w3
                + mp * (ac - g).dot(&vc)
                + ip * ddph1 * w2;
            let scale = tau[j].iter().fold(0.0_f64, |a, b| a.max(b.abs()));
            worst = worst.max((expected[k] - virt).abs() / scale);
        }
    }
    eprintln!("torques vs virtual work: max relative difference {worst:e}");
    assert!(worst <= 1e-8, "{worst}");
}

/// SFLM with E scaled ×1, ×10, ×100, ×1000 against the rigid serial arm on the same moving
/// platform: the peak end-effector difference must fall monotonically (≈ 1/scale: the static
/// and dynamic deflections are ∝ 1/EI) and be below 1 % of the ×1 value at ×1000.
#[test]
fn flexible_arm_converges_to_rigid() {
    let (mut cfg, file) = bundled("SFLM");
    cfg.simulation.step = 2e-4;
    let t_end = 0.06;
    let mut rigid = cfg.clone();
    rigid.flexible_links = false;
    let reference = simulate_config(&rigid, &file, BuildOptions::default(), t_end).unwrap();
    let (rx, ry) = (
        col(&reference, "end effector x (m)"),
        col(&reference, "end effector y (m)"),
    );
    let mut diffs = Vec::new();
    for scale in [1.0, 10.0, 100.0, 1000.0] {
        let run = simulate_config(
            &cfg,
            &file,
            BuildOptions {
                stiffness_scale: scale,
                ..BuildOptions::default()
            },
            t_end,
        )
        .unwrap();
        let (x, y) = (
            col(&run, "end effector x (m)"),
            col(&run, "end effector y (m)"),
        );
        let d = x
            .iter()
            .zip(&y)
            .zip(rx.iter().zip(&ry))
            .map(|((a, b), (c, e))| ((a - c).powi(2) + (b - e).powi(2)).sqrt())
            .fold(0.0, f64::max);
        diffs.push(d);
    }
    eprintln!("peak |EE flexible - EE rigid| for E x1, x10, x100, x1000: {diffs:?}");
    for w in diffs.windows(2) {
        assert!(w[1] < w[0], "{diffs:?}");
    }
    assert!(diffs[3] < 0.01 * diffs[0], "{diffs:?}");
}

/// The platform alone, symmetric wheel stations, released 1 mm above equilibrium, follows
/// the closed-form quarter-car response exp(A t) x₀ within 1 % of the offset over 1 s (the
/// generalized-α phase/amplitude error at h = 1e-4 is ~1e-5; the remainder is geometric
/// non-linearity of the 1 mm motion, ~1e-3); the single-spring figure of the paper's numbers
/// is ω = 10 rad/s, ζ = 0.5.
#[test]
fn platform_suspension_matches_quarter_car() {
    let (cfg, file) = bundled("PRM");
    let s = suspension_check(&cfg, &file).unwrap();
    eprintln!(
        "single spring {:?}; quarter-car modes {:?}, real eigenvalues {:?}; max relative deviation {:e}",
        s.single_spring, s.modes, s.real_eigenvalues, s.max_relative_deviation
    );
    assert!((s.single_spring.0 - 10.0).abs() < 1e-12 && (s.single_spring.1 - 0.5).abs() < 1e-12);
    // body mode oscillatory, wheel hop overdamped with these tyre numbers
    assert_eq!(s.modes.len(), 1);
    assert_eq!(s.real_eigenvalues.len(), 2);
    assert!(
        s.max_relative_deviation < 1e-2,
        "{}",
        s.max_relative_deviation
    );
}

/// Bad input: missing key, non-physical value, task outside the workspace, a loop that
/// cannot be assembled — each error names the file, the key and the value.
#[test]
fn bad_configurations_are_reported() {
    let (_, text) = BUNDLED[3];
    let missing = text.replace("payload = 3.0", "");
    let e = ManipulatorConfig::from_toml("bad.toml", &missing)
        .unwrap_err()
        .to_string();
    assert!(e.contains("bad.toml") && e.contains("payload"), "{e}");
    let negative = text.replace("youngs_modulus = 0.7e11", "youngs_modulus = -1.0");
    let e = ManipulatorConfig::from_toml("neg.toml", &negative)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("neg.toml") && e.contains("links.youngs_modulus") && e.contains("-1"),
        "{e}"
    );
    let far = text.replace("end = [0.05, 0.75]", "end = [0.05, 3.0]");
    let cfg = ManipulatorConfig::from_toml("far.toml", &far).unwrap();
    let e = simulate_config(&cfg, "far.toml", BuildOptions::default(), 0.01)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("far.toml") && e.contains("task") && e.contains("cannot be assembled"),
        "{e}"
    );
    let (_, serial) = BUNDLED[0];
    let far = serial.replace("start = [-0.05, 0.75]", "start = [-0.05, 1.5]");
    let cfg = ManipulatorConfig::from_toml("reach.toml", &far).unwrap();
    let e = simulate_config(&cfg, "reach.toml", BuildOptions::default(), 0.01)
        .unwrap_err()
        .to_string();
    assert!(e.contains("reach.toml") && e.contains("workspace"), "{e}");
    let links = serial.replace(
        "[[links.link]]\nname = \"link 2\"",
        "[[links.linkx]]\nname = \"link 2\"",
    );
    assert!(ManipulatorConfig::from_toml("links.toml", &links).is_err());
}

/// The whole study (four configurations, suspension check, sweep) writes its histories,
/// plots and report; every number in the summary is finite and the flexible arms deflect.
#[test]
fn full_study_writes_outputs() {
    let dir = std::env::temp_dir().join(format!("sinew-manipulator-{}", std::process::id()));
    let results = apps::manipulator::run(&[], &dir, true).unwrap();
    assert_eq!(results.configs.len(), 4);
    for r in &results.configs {
        let s = &r.summary;
        eprintln!(
            "{}: nq {} nc {}, sag {:.3} mm, peak error {:.3} mm (RMS {:.3}), arm {:.3} mm (dynamic {:.3}), deflection {:.3} mm, torques {:.2} / {:.2} N m, heave {:.3} mm, pitch {:.4} deg, |C| {:.1e}, steps {:?}, {:.3} s",
            s.name,
            s.size.0,
            s.size.1,
            1e3 * s.static_sag,
            1e3 * s.peak_error,
            1e3 * s.rms_error,
            1e3 * s.peak_arm_error,
            1e3 * s.peak_dynamic_arm_error,
            1e3 * s.peak_deflection,
            s.peak_torque[0],
            s.peak_torque[1],
            1e3 * s.peak_heave,
            s.peak_pitch_deg,
            s.max_constraint_residual,
            s.work,
            s.seconds
        );
        assert!(r.histories.rows.iter().flatten().all(|v| v.is_finite()));
        assert!(s.max_constraint_residual < 1e-9, "{}", s.name);
        assert!((s.peak_deflection > 1e-4) == s.name.starts_with('S') || s.name == "PFLJM");
        let stem = s.name.to_lowercase();
        assert!(
            dir.join(format!("{stem}.csv")).exists() && dir.join(format!("{stem}.sto")).exists()
        );
    }
    for p in &results.sweep {
        eprintln!(
            "sweep {} {} = {}: peak error {:.3} mm",
            p.config,
            p.parameter,
            p.value,
            1e3 * p.peak_error
        );
    }
    assert!(!results.sweep.is_empty());
    assert!(dir.join("index.html").exists() && dir.join("summary.json").exists());
    let html = std::fs::read_to_string(dir.join("index.html")).unwrap();
    assert!(html.contains("PFLJM") && html.contains("<img"));
    let _ = std::fs::remove_dir_all(&dir);
}

/// Linear interpolation of `y(t)` at `t` on the sample times `ts` (increasing).
fn at(ts: &[f64], ys: &[f64], t: f64) -> f64 {
    let k = ts.partition_point(|&x| x < t).clamp(1, ts.len() - 1);
    let (t0, t1) = (ts[k - 1], ts[k]);
    let w = if t1 > t0 { (t - t0) / (t1 - t0) } else { 0.0 };
    ys[k - 1] + w * (ys[k] - ys[k - 1])
}

/// The two integrators (index-3 generalized-α at the configured fixed step, and the
/// variable-order BDF on the stabilised index-2 form at tolerance 1e-6) solve the same DAE:
/// their end-effector trajectories must agree within 1e-5 m, ten times the BDF's local
/// tolerance on positions (generalized-α's O(h²) error at h = 1e-4 on the arm's ≤ 40 Hz
/// modes is (ωh)² ≈ 6e-4 of millimetre deflections, ~1e-7 m; BDF's samples are interpolated
/// linearly onto generalized-α's 0.5 ms output times, ~1e-7 m more on these paths). The
/// BDF keeps C = 0 to its Newton tolerance, below the local tolerance 1e-6.
#[test]
fn bdf_and_generalized_alpha_agree_on_the_end_effector() {
    for name in ["SFLM", "PRM"] {
        let (cfg, file) = bundled(name);
        let t_end = cfg.simulation.duration;
        let ga = simulate_config(&cfg, &file, BuildOptions::default(), t_end).unwrap();
        let mut bdf_cfg = cfg.clone();
        bdf_cfg.simulation.integrator = apps::manipulator::IntegratorKind::Bdf;
        let bdf = simulate_config(&bdf_cfg, &file, BuildOptions::default(), t_end).unwrap();
        let (tg, tb) = (col(&ga, "t (s)"), col(&bdf, "t (s)"));
        assert!(
            (tb.last().unwrap() - t_end).abs() < 1e-12,
            "{name}: BDF reached t_end"
        );
        let (xg, yg) = (
            col(&ga, "end effector x (m)"),
            col(&ga, "end effector y (m)"),
        );
        let (xb, yb) = (
            col(&bdf, "end effector x (m)"),
            col(&bdf, "end effector y (m)"),
        );
        let path: f64 = xg
            .windows(2)
            .zip(yg.windows(2))
            .map(|(x, y)| (x[1] - x[0]).hypot(y[1] - y[0]))
            .sum();
        let worst = tg
            .iter()
            .enumerate()
            .map(|(i, &t)| (at(&tb, &xb, t) - xg[i]).hypot(at(&tb, &yb, t) - yg[i]))
            .fold(0.0, f64::max);
        eprintln!(
            "{name}: BDF vs generalized-alpha end effector max {:.3e} m = {:.3} % of the {:.4} m path; steps {} vs {}",
            worst,
            100.0 * worst / path,
            path,
            bdf.summary.work.0,
            ga.summary.work.0
        );
        assert!(worst < 1e-5, "{name}: {worst} m of {path} m");
        let residual = bdf.summary.max_constraint_residual;
        assert!(residual < 1e-6, "{name}: constraint residual {residual:e}");
    }
}
