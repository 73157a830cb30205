//! Study C: the wheeled-suspension mobile rigid–flexible manipulator (`sinew manipulator`).
//!
//! Yang, Liu, Dong, Li & Yuan (2014) compare four arms on the same wheeled, suspended
//! platform driven at v = 0.3 m/s over a road bump for 0.145 s: SFLM (serial, flexible
//! links), SFLJM (serial, flexible links and joints), PRM (five-bar, rigid) and PFLJM
//! (five-bar, flexible links and joints). Each configuration is a TOML file
//! ([`ManipulatorConfig`], bundled ones in `assets/manipulator/`); [`run`] builds each
//! model in `flexbody` ([`model::build`]), settles it statically on its suspension, drives
//! the actuated joints along the rigid inverse kinematics of one minimum-jerk end-effector
//! task, integrates the index-3 DAE with generalized-α, and records joint angles and rates,
//! the end-effector path and its error against the rigid, stationary-base reference, link
//! tip deflections, actuator torques (−λ of the drivers from the constrained dynamics at each
//! sample: the inverse dynamics of the prescribed joint motion) and the platform motion.
//! It also runs the suspension check (platform alone against the closed-form linear
//! quarter car) and a parameter sweep (speed, payload, joint stiffness) in parallel.
//!
//! ```no_run
//! let results = apps::manipulator::run(&[], std::path::Path::new("manipulator"), true)?;
//! let section = apps::manipulator::report_section(&results)?;
//! assert_eq!(results.configs.len(), 4);
//! # let _ = section;
//! # Ok::<(), apps::error::AppError>(())
//! ```

pub mod config;
pub mod model;

use std::path::{Path, PathBuf};
use std::time::Instant;

use flexbody::{Bdf, GeneralizedAlpha, Model, consistent_state, simulate, static_equilibrium};
use nalgebra::{DMatrix, DVector, Vector2};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

pub use config::{ArmKind, IntegratorKind, ManipulatorConfig};
pub use model::{BuildOptions, Built, build};

use crate::cli::{ensure_dir, progress, say};
use crate::error::Result;
use crate::report::{HtmlSection, LinePlot, Series, Stroke, Table, html_table};

/// Output sampling interval (s).
const OUTPUT_INTERVAL: f64 = 5e-4;

/// Summary numbers of one configuration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ConfigSummary {
    /// Configuration name.
    pub name: String,
    /// Description.
    pub description: String,
    /// Source file.
    pub file: String,
    /// Generalised coordinates and constraint equations.
    pub size: (usize, usize),
    /// Peak world end-effector error against the rigid stationary-base reference (m).
    pub peak_error: f64,
    /// RMS of that error over the run (m).
    pub rms_error: f64,
    /// Peak end-effector error in the platform frame (arm deformation only) (m).
    pub peak_arm_error: f64,
    /// Peak change of the platform-frame error from its static value at t = 0 (the dynamic
    /// part of the arm's deformation error) (m).
    pub peak_dynamic_arm_error: f64,
    /// Peak |torque| of the two actuators (N·m).
    pub peak_torque: [f64; 2],
    /// Peak |tip deflection| over the links (m) (0 for rigid links).
    pub peak_deflection: f64,
    /// Peak platform heave from its static equilibrium (m).
    pub peak_heave: f64,
    /// Peak platform pitch from its static equilibrium (deg).
    pub peak_pitch_deg: f64,
    /// Largest position-constraint residual over the run.
    pub max_constraint_residual: f64,
    /// Static end-effector sag at t = 0 (platform frame, m).
    pub static_sag: f64,
    /// Integrator steps, Newton iterations, iteration matrices.
    pub work: (usize, usize, usize),
    /// Wall time of build + statics + integration + torques (s).
    pub seconds: f64,
}

/// One configuration's result: summary and time histories.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ConfigRun {
    /// Summary.
    pub summary: ConfigSummary,
    /// Time histories (column names with units).
    pub histories: Table,
}

/// Suspension check: platform alone against the closed-form linear quarter car.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SuspensionCheck {
    /// Single-spring estimate of the paper's numbers, 20 kg on (K_s, C_s): (ω rad/s, ζ).
    pub single_spring: (f64, f64),
    /// Oscillatory quarter-car modes (sprung mass/2, wheel, K_s, C_s, K_t, C_t):
    /// (ω_n rad/s, ζ) from the closed-form state matrix.
    pub modes: Vec<(f64, f64)>,
    /// Real (overdamped) eigenvalues of that state matrix (1/s).
    pub real_eigenvalues: Vec<f64>,
    /// Max |simulated − exp(A t) x₀| of the heave over 1 s, relative to the initial offset.
    pub max_relative_deviation: f64,
    /// Time, simulated heave and closed-form heave (m), for the plot.
    pub trace: Vec<[f64; 3]>,
}

/// One sweep point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepPoint {
    /// Configuration name.
    pub config: String,
    /// Parameter swept (`speed`, `payload`, `joint stiffness scale`).
    pub parameter: String,
    /// Its value.
    pub value: f64,
    /// Peak world end-effector error (m).
    pub peak_error: f64,
}

/// Everything `sinew manipulator` computed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ManipulatorResults {
    /// One run per configuration, in input order.
    pub configs: Vec<ConfigRun>,
    /// Suspension check (from the first configuration's platform).
    pub suspension: Option<SuspensionCheck>,
    /// Parameter sweep.
    pub sweep: Vec<SweepPoint>,
    /// The output directory the files were written to.
    pub out_dir: PathBuf,
    /// Total wall time of the four configurations (s).
    pub seconds: f64,
}

fn rel_angle(model: &Model, q: &[f64], a: &flexbody::Marker, b: &flexbody::Marker) -> f64 {
    model.marker_pose(q, b).1 - model.marker_pose(q, a).1
}

/// Simulates one configuration over `t_end` (s) with `options`.
///
/// # Errors
/// Those of [`build`], static equilibrium and integration (naming the time reached).
pub fn simulate_config(
    cfg: &ManipulatorConfig,
    file: &str,
    options: BuildOptions,
    t_end: f64,
) -> Result<ConfigRun> {
    let clock = Instant::now();
    let built = build(cfg, file, options)?;
    let m = &built.model;
    let (q0, _) = m.initial_state();
    let eq = static_equilibrium(m, &q0, 0.0)?;
    let mut v0 = DVector::zeros(m.nq);
    if !options.stationary {
        for b in 0..m.nbody() {
            v0[m.body_coordinates(b).start] = cfg.simulation.speed;
        }
    }
    let start = consistent_state(m, &eq.q, &v0, 0.0)?;
    let sim = &cfg.simulation;
    let sol = match sim.integrator {
        IntegratorKind::GeneralizedAlpha => {
            let mut settings = GeneralizedAlpha::new(sim.step, sim.spectral_radius);
            settings.output_every = ((OUTPUT_INTERVAL / sim.step).round() as usize).max(1);
            simulate(m, &settings, &start, t_end)?
        }
        IntegratorKind::Bdf => {
            let mut settings = Bdf::new(sim.bdf_tolerance, sim.bdf_tolerance);
            // every accepted step is a sample; the cap keeps them dense enough for the plots
            settings.max_step = Some(OUTPUT_INTERVAL);
            simulate(m, &settings, &start, t_end)?
        }
    };

    let pc = m.body_coordinates(built.platform).start;
    let speed = if options.stationary {
        0.0
    } else {
        cfg.simulation.speed
    };
    let (p_eq, th_eq) = (Vector2::new(eq.q[pc], eq.q[pc + 1]), eq.q[pc + 2]);
    let mount = Vector2::new(0.0, cfg.platform.mount_height);
    let rot = |a: f64| nalgebra::Rotation2::new(a);
    let nlinks = built.links.len();
    let mut columns: Vec<String> = [
        "t (s)",
        "platform x (m)",
        "platform heave (m)",
        "platform pitch (deg)",
    ]
    .iter()
    .map(|s| (*s).to_string())
    .collect();
    let has_arm = built.end_effector.is_some();
    if has_arm {
        for j in 1..=2 {
            columns.push(format!("actuated joint {j} angle (deg)"));
            columns.push(format!("actuated joint {j} rate (deg/s)"));
        }
        if cfg.arm == ArmKind::Parallel {
            for j in ["D", "E"] {
                columns.push(format!("passive link {j} angle (deg)"));
                columns.push(format!("passive link {j} rate (deg/s)"));
            }
        }
        for c in [
            "end effector x (m)",
            "end effector y (m)",
            "reference x (m)",
            "reference y (m)",
            "error x (m)",
            "error y (m)",
            "error (m)",
            "arm error (m)",
            "torque 1 (N m)",
            "torque 2 (N m)",
        ] {
            columns.push(c.to_string());
        }
        for l in &built.links {
            columns.push(format!("{} tip deflection (m)", l.name));
        }
    }
    columns.push("energy (J)".into());
    columns.push("constraint residual".into());
    let mut rows = Vec::with_capacity(sol.samples.len());
    let mut summary = ConfigSummary {
        name: cfg.name.clone(),
        description: cfg.description.clone(),
        file: file.to_string(),
        size: (m.nq, m.nc),
        peak_error: 0.0,
        rms_error: 0.0,
        peak_arm_error: 0.0,
        peak_dynamic_arm_error: 0.0,
        peak_torque: [0.0; 2],
        peak_deflection: 0.0,
        peak_heave: 0.0,
        peak_pitch_deg: 0.0,
        max_constraint_residual: 0.0,
        static_sag: 0.0,
        work: (
            sol.stats.steps,
            sol.stats.newton_iterations,
            sol.stats.jacobians,
        ),
        seconds: 0.0,
    };
    let mut sq_sum = 0.0;
    let mut arm_err0 = Vector2::zeros();
    for s in &sol.samples {
        let q = s.q.as_slice();
        let v = s.v.as_slice();
        let (pp, th) = (Vector2::new(q[pc], q[pc + 1]), q[pc + 2]);
        let heave = pp.y - p_eq.y;
        let pitch = (th - th_eq).to_degrees();
        let mut row = vec![s.t, pp.x, heave, pitch];
        summary.peak_heave = summary.peak_heave.max(heave.abs());
        summary.peak_pitch_deg = summary.peak_pitch_deg.max(pitch.abs());
        if let Some(ee) = &built.end_effector {
            let legs = model::inverse_kinematics(cfg, file, s.t)?;
            let _ = legs;
            // index-3 generalized-α leaves an O(h²) velocity-constraint drift: project the
            // velocities onto C_q q̇ + C_t = 0 before the inverse-dynamics solve
            let lambda = consistent_state(m, &s.q, &s.v, s.t)?.lambda;
            // actuated joint angles: link start relative to its carrier
            let carriers: Vec<(flexbody::Marker, flexbody::Marker)> = match cfg.arm {
                ArmKind::Serial => vec![
                    (
                        flexbody::Marker::local(built.platform, 0.0, cfg.platform.mount_height),
                        built.links[0].start.clone(),
                    ),
                    (built.links[0].end.clone(), built.links[1].start.clone()),
                ],
                ArmKind::Parallel => {
                    let w = 0.5 * cfg.platform.base_width;
                    vec![
                        (
                            flexbody::Marker::local(built.platform, -w, cfg.platform.mount_height),
                            built.links[0].start.clone(),
                        ),
                        (
                            flexbody::Marker::local(built.platform, w, cfg.platform.mount_height),
                            built.links[1].start.clone(),
                        ),
                        (
                            flexbody::Marker::local(built.platform, 0.0, 0.0),
                            built.links[2].start.clone(),
                        ),
                        (
                            flexbody::Marker::local(built.platform, 0.0, 0.0),
                            built.links[3].start.clone(),
                        ),
                    ]
                }
            };
            for (a, b) in &carriers {
                row.push(rel_angle(m, q, a, b).to_degrees());
                let w = m.marker_velocity(q, v, b).1 - m.marker_velocity(q, v, a).1;
                row.push(w.to_degrees());
            }
            let (r_ee, _) = m.marker_pose(q, ee);
            let task = model::task_point(cfg, s.t)[0];
            let reference = p_eq + Vector2::new(speed * s.t, 0.0) + rot(th_eq) * (mount + task);
            let err = r_ee - reference;
            let arm_err = rot(th).inverse() * (r_ee - pp) - (mount + task);
            let tau: Vec<f64> = built
                .drivers
                .iter()
                .map(|&c| -lambda[m.constraint_rows(c).start])
                .collect();
            row.extend([
                r_ee.x,
                r_ee.y,
                reference.x,
                reference.y,
                err.x,
                err.y,
                err.norm(),
                arm_err.norm(),
                tau[0],
                tau[1],
            ]);
            if s.t == 0.0 {
                summary.static_sag = arm_err.norm();
                arm_err0 = arm_err;
            }
            summary.peak_dynamic_arm_error = summary
                .peak_dynamic_arm_error
                .max((arm_err - arm_err0).norm());
            summary.peak_error = summary.peak_error.max(err.norm());
            summary.peak_arm_error = summary.peak_arm_error.max(arm_err.norm());
            sq_sum += err.norm_squared();
            for (peak, t) in summary.peak_torque.iter_mut().zip(&tau) {
                *peak = peak.max(t.abs());
            }
            for l in &built.links {
                let d = l
                    .tip_node
                    .and_then(|n| m.node_deformation(q, l.body, n))
                    .map_or(0.0, |(u, _)| u.y);
                summary.peak_deflection = summary.peak_deflection.max(d.abs());
                row.push(d);
            }
        }
        row.push(s.energy.total());
        row.push(s.position_residual);
        summary.max_constraint_residual = summary.max_constraint_residual.max(s.position_residual);
        rows.push(row);
    }
    let _ = nlinks;
    summary.rms_error = (sq_sum / sol.samples.len() as f64).sqrt();
    summary.seconds = clock.elapsed().as_secs_f64();
    let histories = Table::new(columns, rows)?;
    Ok(ConfigRun { summary, histories })
}

/// The closed-form quarter car: state matrix of [z_s, z_w, ż_s, ż_w] for sprung mass `ms`
/// on (ks, cs) over a wheel `mw` on a tyre (kt, ct).
fn quarter_car(ms: f64, mw: f64, ks: f64, cs: f64, kt: f64, ct: f64) -> DMatrix<f64> {
    let mut a = DMatrix::zeros(4, 4);
    a[(0, 2)] = 1.0;
    a[(1, 3)] = 1.0;
    a[(2, 0)] = -ks / ms;
    a[(2, 1)] = ks / ms;
    a[(2, 2)] = -cs / ms;
    a[(2, 3)] = cs / ms;
    a[(3, 0)] = ks / mw;
    a[(3, 1)] = -(ks + kt) / mw;
    a[(3, 2)] = cs / mw;
    a[(3, 3)] = -(cs + ct) / mw;
    a
}

/// Suspension check of `cfg`'s platform: a symmetric platform (both wheel stations at the
/// rear offset, so heave and pitch decouple and pure heave stays pure heave) released 1 mm
/// above its static equilibrium, against exp(A t) x₀ of the closed-form quarter car.
///
/// # Errors
/// Those of [`build`], statics and integration.
pub fn suspension_check(cfg: &ManipulatorConfig, file: &str) -> Result<SuspensionCheck> {
    let mut c = cfg.clone();
    c.platform.front_wheel_offset = c.platform.rear_wheel_offset;
    c.simulation.speed = 0.0;
    c.road.bump_start = 1e3;
    let built = build(
        &c,
        file,
        BuildOptions {
            arm: false,
            ..BuildOptions::default()
        },
    )?;
    let m = &built.model;
    let (q0, _) = m.initial_state();
    let eq = static_equilibrium(m, &q0, 0.0)?;
    let pc = m.body_coordinates(built.platform).start;
    let wc = m.body_coordinates(built.wheels[0]).start;
    let offset = 1e-3;
    let mut q = eq.q.clone();
    q[pc + 1] += offset;
    let start = consistent_state(m, &q, &DVector::zeros(m.nq), 0.0)?;
    let mut settings = GeneralizedAlpha::new(1e-4, c.simulation.spectral_radius);
    settings.output_every = 20;
    let sol = simulate(m, &settings, &start, 1.0)?;
    let p = &c.platform;
    let a = quarter_car(
        0.5 * p.mass,
        p.wheel_mass,
        p.suspension_stiffness,
        p.suspension_damping,
        p.tyre_stiffness,
        p.tyre_damping,
    );
    let x0 = DVector::from_vec(vec![offset, 0.0, 0.0, 0.0]);
    let mut trace = Vec::new();
    let mut dev: f64 = 0.0;
    for s in &sol.samples {
        let sim = s.q[pc + 1] - eq.q[pc + 1];
        let exact = ((&a * s.t).exp() * &x0)[0];
        dev = dev.max((sim - exact).abs() / offset);
        trace.push([s.t, sim, exact]);
    }
    let _ = wc;
    let mut modes: Vec<(f64, f64)> = a
        .complex_eigenvalues()
        .iter()
        .filter(|l| l.im > 0.0)
        .map(|l| {
            let wn = l.norm();
            (wn, -l.re / wn)
        })
        .collect();
    modes.sort_by(|x, y| x.0.total_cmp(&y.0));
    let mut real_eigenvalues: Vec<f64> = a
        .complex_eigenvalues()
        .iter()
        .filter(|l| l.im == 0.0)
        .map(|l| l.re)
        .collect();
    real_eigenvalues.sort_by(f64::total_cmp);
    let (k, cs, mm) = (p.suspension_stiffness, p.suspension_damping, p.mass);
    let wn = (k / mm).sqrt();
    Ok(SuspensionCheck {
        single_spring: (wn, cs / (2.0 * (k * mm).sqrt())),
        modes,
        real_eigenvalues,
        max_relative_deviation: dev,
        trace,
    })
}

/// The sweep of `configs` (indices of serial and parallel flexible configurations):
/// platform speed, payload and joint-stiffness scale, each run independently in parallel.
///
/// # Errors
/// The first failing run's error.
pub fn sweep(configs: &[(ManipulatorConfig, String)]) -> Result<Vec<SweepPoint>> {
    let mut jobs = Vec::new();
    for (cfg, file) in configs {
        for v in [0.0, 0.15, 0.3, 0.6, 1.0] {
            let mut c = cfg.clone();
            c.simulation.speed = v;
            jobs.push((c, file.clone(), "speed (m/s)", v, 1.0));
        }
        for p in [0.0, 1.5, 3.0, 4.5, 6.0] {
            let mut c = cfg.clone();
            c.simulation.payload = p;
            jobs.push((c, file.clone(), "payload (kg)", p, 1.0));
        }
        if cfg.flexible_joints {
            for s in [0.25, 0.5, 1.0, 2.0, 4.0] {
                let mut c = cfg.clone();
                for k in &mut c.joints.stiffness {
                    *k *= s;
                }
                jobs.push((c, file.clone(), "joint stiffness K_j scale (-)", s, 1.0));
            }
        }
    }
    jobs.par_iter()
        .map(|(c, file, name, value, _)| {
            let run = simulate_config(c, file, BuildOptions::default(), c.simulation.duration)?;
            Ok(SweepPoint {
                config: c.name.clone(),
                parameter: (*name).to_string(),
                value: *value,
                peak_error: run.summary.peak_error,
            })
        })
        .collect()
}

/// Reads the configurations (`configs` empty: the four bundled ones).
///
/// # Errors
/// Those of [`ManipulatorConfig::from_file`] / [`ManipulatorConfig::from_toml`].
pub fn load_configs(configs: &[PathBuf]) -> Result<Vec<(ManipulatorConfig, String)>> {
    if configs.is_empty() {
        config::BUNDLED
            .iter()
            .map(|(file, text)| {
                Ok((
                    ManipulatorConfig::from_toml(file, text)?,
                    (*file).to_string(),
                ))
            })
            .collect()
    } else {
        configs
            .iter()
            .map(|p| Ok((ManipulatorConfig::from_file(p)?, p.display().to_string())))
            .collect()
    }
}

/// `sinew manipulator`: runs `configs` (empty: the four bundled ones) over their full
/// duration, the suspension check and the sweep; writes `<name>.csv`/`.sto` time histories,
/// `summary.json`, `sweep.csv`, SVG/PNG plots and `index.html` into `out`.
///
/// # Errors
/// Configuration errors naming the file, key and value; model, integration and I/O errors.
pub fn run(configs: &[PathBuf], out: &Path, quiet: bool) -> Result<ManipulatorResults> {
    ensure_dir(out)?;
    let cfgs = load_configs(configs)?;
    let bar = progress(quiet, "manipulator");
    let clock = Instant::now();
    let runs: Vec<ConfigRun> = cfgs
        .par_iter()
        .map(|(c, f)| simulate_config(c, f, BuildOptions::default(), c.simulation.duration))
        .collect::<Result<_>>()?;
    let seconds = clock.elapsed().as_secs_f64();
    bar.set_position(400);
    let suspension = match cfgs.first() {
        Some((c, f)) => Some(suspension_check(c, f)?),
        None => None,
    };
    bar.set_position(500);
    let flex: Vec<(ManipulatorConfig, String)> = cfgs
        .iter()
        .filter(|(c, _)| c.flexible_links)
        .cloned()
        .collect();
    let sweep = sweep(&flex)?;
    bar.set_position(900);
    let results = ManipulatorResults {
        configs: runs,
        suspension,
        sweep,
        out_dir: out.to_path_buf(),
        seconds,
    };
    write_outputs(&results, out, configs)?;
    bar.finish_and_clear();
    let line: Vec<String> = results
        .configs
        .iter()
        .map(|r| {
            format!(
                "{} peak error {:.2} mm, peak torque {:.1}/{:.1} N·m",
                r.summary.name,
                1e3 * r.summary.peak_error,
                r.summary.peak_torque[0],
                r.summary.peak_torque[1]
            )
        })
        .collect();
    say(format!(
        "manipulator: {} in {:.2} s; outputs in {}",
        line.join("; "),
        seconds,
        out.display()
    ));
    Ok(results)
}

fn time(t: &Table) -> Vec<f64> {
    t.column("t (s)").unwrap_or_default()
}

/// Writes the CSV/.sto histories, JSON summary, plots and `index.html`, never replacing one
/// of the `configs` read.
fn write_outputs(results: &ManipulatorResults, out: &Path, configs: &[PathBuf]) -> Result<()> {
    let inputs: Vec<&Path> = configs.iter().map(PathBuf::as_path).collect();
    let write = |name: &str, contents: String| {
        crate::report::write_file_protecting(&out.join(name), contents, &inputs)
    };
    for r in &results.configs {
        let stem = r.summary.name.to_lowercase();
        write(&format!("{stem}.csv"), r.histories.to_csv())?;
        write(
            &format!("{stem}.sto"),
            r.histories.to_sto(&r.summary.name, false),
        )?;
    }
    let json = serde_json::to_string_pretty(results)
        .map_err(|e| crate::error::AppError::Usage(format!("summary.json: {e}")))?;
    write("summary.json", json)?;
    let mut sweep_csv = String::from("config,parameter,value,peak error (m)\n");
    for p in &results.sweep {
        sweep_csv.push_str(&format!(
            "{},{},{},{}\n",
            p.config, p.parameter, p.value, p.peak_error
        ));
    }
    write("sweep.csv", sweep_csv)?;
    let section = report_section(results)?;
    write(
        "index.html",
        crate::report::html_page("Study C: mobile rigid–flexible manipulator", &[section]),
    )?;
    Ok(())
}

/// Overlay of one column of every configuration.
fn overlay(
    results: &ManipulatorResults,
    name: &str,
    title: &str,
    y_label: &str,
    scale: f64,
) -> LinePlot {
    let mut plot = LinePlot::new(title, "t (s)", y_label);
    for (k, r) in results.configs.iter().enumerate() {
        if let Some(y) = r.histories.column(name) {
            plot.series.push(
                Series::line(
                    &r.summary.name,
                    time(&r.histories),
                    y.iter().map(|v| v * scale).collect(),
                )
                .with_colour(k),
            );
        }
    }
    plot
}

/// The report section (figures written next to `index.html` in `results.out_dir`).
///
/// # Errors
/// [`crate::error::AppError::Report`] when a plot cannot be written.
pub fn report_section(results: &ManipulatorResults) -> Result<HtmlSection> {
    let dir = &results.out_dir;
    let mut sec = HtmlSection::new(
        "manipulator",
        "Study C — wheeled-suspension mobile rigid–flexible manipulator",
    );
    sec.paragraph(
        "Four arms (SFLM, SFLJM, PRM, PFLJM; Yang et al. 2014) on the same wheeled, suspended platform driven at constant speed over a cosine road bump, all following one minimum-jerk end-effector task through the rigid inverse kinematics of their actuated joints. Index-3 generalized-α (flexbody), static equilibrium start, torques from the constrained dynamics at each sample. The error is the world end-effector position minus the rigid, stationary-base reference (the task carried by the settled platform moving at v); the arm error is the same in the platform frame (deformation only).",
    );
    let mut rows = Vec::new();
    for r in &results.configs {
        let s = &r.summary;
        rows.push(vec![
            s.name.clone(),
            format!("{} / {}", s.size.0, s.size.1),
            format!("{:.3}", 1e3 * s.static_sag),
            format!("{:.3}", 1e3 * s.peak_error),
            format!("{:.3}", 1e3 * s.rms_error),
            format!("{:.3}", 1e3 * s.peak_arm_error),
            format!("{:.3}", 1e3 * s.peak_dynamic_arm_error),
            format!("{:.3}", 1e3 * s.peak_deflection),
            format!("{:.2}", s.peak_torque[0]),
            format!("{:.2}", s.peak_torque[1]),
            format!("{:.3}", 1e3 * s.peak_heave),
            format!("{:.3}", s.peak_pitch_deg),
            format!("{:.1e}", s.max_constraint_residual),
            format!("{}", s.work.0),
            format!("{:.3}", s.seconds),
        ]);
    }
    sec.raw(html_table(
        &[
            "config",
            "nq / nc",
            "static sag (mm)",
            "peak error (mm)",
            "RMS error (mm)",
            "peak arm error (mm)",
            "peak dynamic arm error (mm)",
            "peak tip deflection (mm)",
            "peak τ1 (N·m)",
            "peak τ2 (N·m)",
            "peak heave (mm)",
            "peak pitch (°)",
            "max |C|",
            "steps",
            "wall (s)",
        ],
        &rows,
    ));
    let find = |n: &str| {
        results
            .configs
            .iter()
            .find(|r| r.summary.name == n)
            .map(|r| &r.summary)
    };
    if let (Some(p), Some(s)) = (find("PFLJM"), find("SFLJM")) {
        let verdict = if p.peak_error < s.peak_error {
            "more"
        } else {
            "less"
        };
        let sflm = find("SFLM").map_or(String::new(), |x| {
            format!(" (SFLM {:.2} mm)", 1e3 * x.peak_error)
        });
        let arm = if p.peak_arm_error < s.peak_arm_error {
            "smaller"
        } else {
            "larger"
        };
        let dynamic = if p.peak_dynamic_arm_error < s.peak_dynamic_arm_error {
            "smaller"
        } else {
            "larger"
        };
        sec.paragraph(&format!(
            "Paper's conclusion checked: with the same speed, payload and task the parallel flexible manipulator (PFLJM) is {verdict} precise than the serial flexible one in the world frame — peak end-effector error {:.2} mm against {:.2} mm for SFLJM{sflm}; RMS {:.2} mm against {:.2} mm. Most of the world error is the platform's pitch on its soft suspension (reaction of the accelerating arm), common to all four arms. In the platform frame (deformation only) PFLJM's peak error is {arm} ({:.2} mm against {:.2} mm), mostly its static sag under gravity and payload ({:.2} mm against {:.2} mm); the dynamic part, the change from that static sag during the motion, is {dynamic} ({:.2} mm against {:.2} mm).",
            1e3 * p.peak_error,
            1e3 * s.peak_error,
            1e3 * p.rms_error,
            1e3 * s.rms_error,
            1e3 * p.peak_arm_error,
            1e3 * s.peak_arm_error,
            1e3 * p.static_sag,
            1e3 * s.static_sag,
            1e3 * p.peak_dynamic_arm_error,
            1e3 * s.peak_dynamic_arm_error
        ));
    }
    let mut figs: Vec<(LinePlot, &str, &str)> = Vec::new();
    for j in 1..=2 {
        figs.push((
            overlay(results, &format!("actuated joint {j} angle (deg)"), &format!("Actuated joint {j} angle"), "angle (deg)", 1.0),
            "angle",
            "Actuated joint angles (cf. paper Figs. 5–9): serial θ₁ absolute and θ₂ relative; parallel left and right actuated links.",
        ));
    }
    for j in ["D", "E"] {
        figs.push((
            overlay(
                results,
                &format!("passive link {j} angle (deg)"),
                &format!("Passive link {j} angle (parallel arms)"),
                "angle (deg)",
                1.0,
            ),
            "passive",
            "Passive link angles of the five-bar.",
        ));
    }
    figs.push((
        overlay(
            results,
            "error (m)",
            "End-effector error vs rigid stationary-base reference",
            "error (mm)",
            1e3,
        ),
        "error",
        "End-effector error magnitude (cf. Fig. 11).",
    ));
    figs.push((
        overlay(
            results,
            "error y (m)",
            "Vertical end-effector error",
            "error y (mm)",
            1e3,
        ),
        "error_y",
        "Vertical component of the end-effector error.",
    ));
    for j in 1..=2 {
        figs.push((
            overlay(
                results,
                &format!("torque {j} (N m)"),
                &format!("Driving torque {j}"),
                "torque (N·m)",
                1.0,
            ),
            "torque",
            "Driving torques by inverse dynamics (cf. Fig. 12).",
        ));
        figs.push((
            overlay(
                results,
                &format!("actuated joint {j} rate (deg/s)"),
                &format!("Actuated joint {j} angular velocity"),
                "rate (deg/s)",
                1.0,
            ),
            "rate",
            "Angular velocities of the actuated joints (cf. Figs. 13–14).",
        ));
    }
    figs.push((
        overlay(
            results,
            "platform heave (m)",
            "Platform heave from static equilibrium",
            "heave (mm)",
            1e3,
        ),
        "heave",
        "Platform heave over the bump.",
    ));
    figs.push((
        overlay(
            results,
            "platform pitch (deg)",
            "Platform pitch from static equilibrium",
            "pitch (deg)",
            1.0,
        ),
        "pitch",
        "Platform pitch.",
    ));
    // end-effector trajectory relative to the moving reference origin
    let mut traj = LinePlot::new(
        "End-effector path in the platform frame (cf. Fig. 10)",
        "x (m)",
        "y (m)",
    );
    for (k, r) in results.configs.iter().enumerate() {
        let h = &r.histories;
        if let (Some(x), Some(y), Some(rx), Some(ry)) = (
            h.column("end effector x (m)"),
            h.column("end effector y (m)"),
            h.column("reference x (m)"),
            h.column("reference y (m)"),
        ) {
            let px = h.column("platform x (m)").unwrap_or_default();
            let xs: Vec<f64> = x.iter().zip(&px).map(|(a, b)| a - b).collect();
            traj.series
                .push(Series::line(&r.summary.name, xs, y.clone()).with_colour(k));
            if k == 0 {
                let rxs: Vec<f64> = rx.iter().zip(&px).map(|(a, b)| a - b).collect();
                traj.series.push(
                    Series::line("rigid reference", rxs, ry)
                        .with_stroke(Stroke::Dashed)
                        .with_colour(9),
                );
            }
        }
    }
    figs.push((
        traj,
        "path",
        "End-effector path relative to the platform's x position (world y).",
    ));
    for (i, (plot, stem, caption)) in figs.iter().enumerate() {
        if plot.series.is_empty() {
            continue;
        }
        let file = plot.write(dir, &format!("manipulator_{i:02}_{stem}"))?;
        sec.figure(&file, caption);
    }
    if let Some(s) = &results.suspension {
        sec.heading("Suspension check (platform alone)");
        let modes: Vec<String> = s
            .modes
            .iter()
            .map(|(w, z)| format!("ω = {w:.3} rad/s, ζ = {z:.3}"))
            .collect();
        sec.paragraph(&format!(
            "Single spring with the paper's numbers (20 kg on K_s, C_s): ω = {:.3} rad/s, ζ = {:.3}. Our platform has two wheels, so each strut carries half the body: closed-form quarter-car (10 kg on K_s, C_s over 1 kg on K_t, C_t) oscillatory mode(s): {}; overdamped wheel-hop eigenvalues {:.2?} 1/s. The simulated platform (symmetric stations, released 1 mm above equilibrium) follows exp(A t) x₀ of that quarter car within {:.2e} of the offset over 1 s.",
            s.single_spring.0,
            s.single_spring.1,
            modes.join("; "),
            s.real_eigenvalues,
            s.max_relative_deviation
        ));
        let mut plot = LinePlot::new(
            "Platform free heave: flexbody vs closed form",
            "t (s)",
            "heave (mm)",
        );
        let t: Vec<f64> = s.trace.iter().map(|r| r[0]).collect();
        plot.series.push(Series::line(
            "flexbody",
            t.clone(),
            s.trace.iter().map(|r| 1e3 * r[1]).collect(),
        ));
        plot.series.push(
            Series::line(
                "exp(A t) x₀",
                t,
                s.trace.iter().map(|r| 1e3 * r[2]).collect(),
            )
            .with_stroke(Stroke::Dashed),
        );
        let file = plot.write(dir, "manipulator_suspension")?;
        sec.figure(
            &file,
            "Free heave of the platform against the closed-form quarter car.",
        );
    }
    if !results.sweep.is_empty() {
        sec.heading("Parameter sweep");
        let mut params: Vec<&str> = results.sweep.iter().map(|p| p.parameter.as_str()).collect();
        params.dedup();
        params.sort_unstable();
        params.dedup();
        for (i, param) in params.iter().enumerate() {
            let mut plot = LinePlot::new(
                format!("Peak end-effector error vs {param}"),
                *param,
                "peak error (mm)",
            );
            let mut names: Vec<&str> = results.sweep.iter().map(|p| p.config.as_str()).collect();
            names.sort_unstable();
            names.dedup();
            for (k, n) in names.iter().enumerate() {
                let pts: Vec<&SweepPoint> = results
                    .sweep
                    .iter()
                    .filter(|p| p.parameter == *param && p.config == *n)
                    .collect();
                if pts.is_empty() {
                    continue;
                }
                plot.series.push(
                    Series::line(
                        *n,
                        pts.iter().map(|p| p.value).collect(),
                        pts.iter().map(|p| 1e3 * p.peak_error).collect(),
                    )
                    .with_colour(k),
                );
            }
            let file = plot.write(dir, &format!("manipulator_sweep_{i}"))?;
            sec.figure(
                &file,
                &format!("Sweep over {param} (other parameters as configured)."),
            );
        }
    }
    sec.paragraph("Time histories: <name>.csv / .sto; summary.json; sweep.csv. Unknown values of the damaged paper tables are documented in each TOML file.");
    Ok(sec)
}
