//! Comparisons, summary figures and the files of study A (data, figures, HTML).

#![allow(clippy::needless_range_loop)]

use std::path::Path;

use liegroup::SE3;
use nalgebra::Vector3;
use serde::Deserialize;

use super::dynamics::{ForwardCheck, FrameDynamics};
use super::model::{EyePlant, MUSCLE_SHORT_NAMES, PathData};
use super::motion::{PlannedMotion, half_angle_deviation_deg, listing_torsion_deg};
use super::{EyeError, EyeResults, EyeSummary, OPENSIM_MOMENT_ARMS_JSON, SaccadeFigures};
use crate::report::{
    HtmlSection, LinePlot, Polyline3, Projection3, Series, Stroke, Table, html_page, html_table,
    write_file_protecting,
};

/// The files written by a run and its HTML section.
#[derive(Debug, Clone)]
pub struct EyeReport {
    /// The section (figure paths relative to the output directory).
    pub section: HtmlSection,
    /// Files written (relative names).
    pub files: Vec<String>,
}

#[derive(Deserialize)]
struct OsMuscle {
    length: f64,
    moment_arms: [f64; 3],
    path_points: usize,
}

#[derive(Deserialize)]
struct OsPose {
    grid: String,
    q: [f64; 3],
    rotation: [[f64; 3]; 3],
    muscles: std::collections::BTreeMap<String, OsMuscle>,
}

#[derive(Deserialize)]
struct OsFixture {
    poses: Vec<OsPose>,
}

/// One pose and muscle: (grid, q, muscle, our length, OpenSim length, our moment arms,
/// OpenSim's, whether both take the same wrap decision).
pub type ComparisonRow = (String, [f64; 3], String, f64, f64, [f64; 3], [f64; 3], bool);

/// Per pose and muscle: ours vs OpenSim.
#[derive(Debug, Clone)]
pub struct OpenSimComparison {
    /// (grid, q, muscle, our length, OpenSim length, our arms, OpenSim arms, wrap agrees).
    pub rows: Vec<ComparisonRow>,
    /// Largest |Δ moment arm| over the rows whose wrap/unwrap decision agrees (m).
    pub max_diff_geodesic: f64,
    /// Largest |Δ length| over the same rows (m).
    pub max_length_diff: f64,
    /// Largest |ΔR| (Frobenius) of the globe orientation at the fixture poses.
    pub max_rotation_diff: f64,
    /// Rows where OpenSim wraps and we do not, or the reverse.
    pub disagreements: usize,
}

/// Compares the plant's lengths and moment arms with the bundled OpenSim fixture.
///
/// # Errors
/// [`EyeError::Parse`] if the fixture is unreadable, [`EyeError::Wrap`].
pub fn compare_with_opensim(plant: &EyePlant) -> Result<Option<OpenSimComparison>, EyeError> {
    let fx: OsFixture =
        serde_json::from_str(OPENSIM_MOMENT_ARMS_JSON).map_err(|e| EyeError::Parse {
            path: "bundled upat_v3_moment_arms.json".into(),
            message: e.to_string(),
        })?;
    let mut data = PathData::new(plant);
    let mut cmp = OpenSimComparison {
        rows: Vec::new(),
        max_diff_geodesic: 0.0,
        max_length_diff: 0.0,
        max_rotation_diff: 0.0,
        disagreements: 0,
    };
    for pose in &fx.poses {
        let r = plant.rotation(&pose.q);
        let m = r.matrix();
        let d = (0..3)
            .flat_map(|i| (0..3).map(move |j| (i, j)))
            .map(|(i, j)| (m[(i, j)] - pose.rotation[i][j]).powi(2))
            .sum::<f64>()
            .sqrt();
        cmp.max_rotation_diff = cmp.max_rotation_diff.max(d);
        plant.evaluate_paths(&r, &mut data)?;
        let s = plant.world_axes(&pose.q);
        for (k, short) in MUSCLE_SHORT_NAMES.iter().enumerate() {
            let Some(os) = pose.muscles.get(*short) else {
                continue;
            };
            let st = data.states[k];
            let a = s.transpose() * st.moment_world;
            let ours = [a.x, a.y, a.z];
            let agree = st.wrapped == (os.path_points > 3);
            if agree {
                for i in 0..3 {
                    cmp.max_diff_geodesic = cmp
                        .max_diff_geodesic
                        .max((ours[i] - os.moment_arms[i]).abs());
                }
                cmp.max_length_diff = cmp.max_length_diff.max((st.length - os.length).abs());
            } else {
                cmp.disagreements += 1;
            }
            cmp.rows.push((
                pose.grid.clone(),
                pose.q,
                (*short).to_owned(),
                st.length,
                os.length,
                ours,
                os.moment_arms,
                agree,
            ));
        }
    }
    Ok(Some(cmp))
}

/// The summary figures of a run.
pub fn summarise(
    plant: &EyePlant,
    motion: &PlannedMotion,
    dynamics: &[FrameDynamics],
    forward: &ForwardCheck,
    moment_arm_diff: Option<f64>,
    so_us: f64,
) -> EyeSummary {
    let frames = &motion.frames;
    let dt = if frames.len() > 1 {
        frames[1].t - frames[0].t
    } else {
        1e-3
    };
    let mut saccades = Vec::new();
    let mut max_dev: f64 = 0.0;
    let mut tilt = None;
    for s in &motion.saccades {
        let i0 = (s.onset / dt).floor() as usize;
        let i1 =
            (((s.onset + s.duration) / dt).ceil() as usize).min(frames.len().saturating_sub(1));
        let mut peak: f64 = 0.0;
        for f in frames.get(i0..=i1).unwrap_or(&[]) {
            let w = f.omega.norm().to_degrees();
            peak = peak.max(w);
            if w > 5.0 {
                max_dev = max_dev.max(half_angle_deviation_deg(plant, f).abs());
            }
        }
        if tilt.is_none()
            && s.from.vertical == 20.0
            && s.to.vertical == 20.0
            && s.from.horizontal != s.to.horizontal
        {
            // first frame after onset moving at more than 1 °/s
            if let Some(f) = frames
                .get(i0..=i1)
                .unwrap_or(&[])
                .iter()
                .find(|f| f.omega.norm().to_degrees() > 1.0)
            {
                let w = f.rotation.act(&f.omega);
                let (vert, prim) = (plant.axes[0], plant.axes[2]);
                tilt = Some(w.dot(&prim).abs().atan2(w.dot(&vert).abs()).to_degrees());
            }
        }
        saccades.push(SaccadeFigures {
            amplitude_deg: s.amplitude,
            duration_ms: s.duration * 1e3,
            peak_velocity_deg_s: peak,
            main_sequence_peak_deg_s: s.planned_peak_velocity,
        });
    }
    let max_torsion = frames
        .iter()
        .map(|f| listing_torsion_deg(plant, &f.rotation).abs())
        .fold(0.0, f64::max);
    let steady = motion
        .saccades
        .get(1)
        .map(|s| s.onset - dt)
        .or_else(|| frames.last().map(|f| f.t))
        .and_then(|t| dynamics.iter().rev().find(|d| d.t <= t + 1e-12))
        .map_or([0.0; 6], |d| d.activations);
    EyeSummary {
        model: plant.name.clone(),
        frames: frames.len(),
        saccades,
        moment_arm_max_diff_vs_opensim: moment_arm_diff,
        max_listing_torsion_deg: max_torsion,
        max_half_angle_deviation_deg: max_dev,
        half_angle_tilt_deg: tilt,
        steady_activations_after_first_saccade: steady,
        max_torque_residual: dynamics.iter().map(|d| d.torque_error).fold(0.0, f64::max),
        forward_max_error_deg: forward.max_error_deg,
        static_optimization_us_per_frame: so_us,
        total_seconds: 0.0,
        stage_seconds: Vec::new(),
    }
}

/// Paper (Wang & Guo) Table 4: moment arm (mm) per muscle, LR … IO order.
const PAPER_TABLE4_MM: [f64; 6] = [11.74, 10.71, 10.35, 11.91, 8.85, 11.92];

/// The 3-D polyline of muscle `i` after `evaluate_paths` (origin, pulley, tangent, arc,
/// insertion), in mm.
fn polyline(plant: &EyePlant, data: &PathData, i: usize, ins: Vector3<f64>) -> Vec<[f64; 3]> {
    let m = &plant.muscles[i];
    let wd = data.wrap_data(i);
    let mm = |v: Vector3<f64>| [v.x * 1e3, v.y * 1e3, v.z * 1e3];
    let mut pts = vec![mm(m.origin), mm(m.pulley)];
    let poses = [SE3::identity()];
    if let Some(c) = wd.contacts.last().filter(|c| c.active) {
        let mut arc = [Vector3::zeros(); 16];
        let idx = wd.contacts.len() - 1;
        if wrapping::geodesic_points(&m.path, wd, idx, &poses, &plant.wrap_settings, &mut arc) {
            pts.extend(arc.iter().map(|p| mm(*p)));
        } else {
            pts.push(mm(c.start));
            pts.push(mm(c.end));
        }
    }
    pts.push(mm(ins));
    pts
}

/// Writes every output file and the HTML pages into `dir`, never replacing one of `inputs`.
///
/// # Errors
/// [`EyeError::Report`], [`EyeError::Wrap`].
pub fn write_outputs(
    results: &EyeResults,
    dir: &Path,
    inputs: &[&Path],
) -> Result<EyeReport, EyeError> {
    let write =
        |name: &str, contents: String| write_file_protecting(&dir.join(name), contents, inputs);
    let plant = &results.plant;
    let deg = 180.0 / std::f64::consts::PI;
    let mut files = Vec::new();
    // moment arms on the grids
    let mut cols = vec![
        "grid".to_owned(),
        "q1_deg".into(),
        "q2_deg".into(),
        "q3_deg".into(),
    ];
    for m in MUSCLE_SHORT_NAMES {
        for c in ["length_mm", "r1_mm", "r2_mm", "r3_mm", "contact_deg"] {
            cols.push(format!("{m}_{c}"));
        }
    }
    let grid_code = |g: &str| match g {
        "horizontal" => 0.0,
        "vertical" => 1.0,
        "oblique" => 2.0,
        _ => 3.0,
    };
    let rows: Vec<Vec<f64>> = results
        .moment_arms
        .iter()
        .map(|p| {
            let mut r = vec![grid_code(&p.grid), p.q[0] * deg, p.q[1] * deg, p.q[2] * deg];
            for (l, a, c, _) in &p.muscles {
                r.extend([l * 1e3, a[0] * 1e3, a[1] * 1e3, a[2] * 1e3, c * deg]);
            }
            r
        })
        .collect();
    let t = Table::new(cols, rows)?;
    write("moment_arms.csv", t.to_csv())?;
    files.push("moment_arms.csv".to_owned());

    // motion (.sto for OpenSim and kinematics csv)
    let frames = &results.motion.frames;
    let names = &plant.coordinate_names;
    let mut cols = vec!["time".to_owned()];
    cols.extend(names.iter().cloned());
    cols.extend(names.iter().map(|n| n.replacen("r_", "l_", 1)));
    let rows = frames
        .iter()
        .map(|f| vec![f.t, f.q[0], f.q[1], f.q[2], f.q[0], f.q[1], f.q[2]])
        .collect();
    write(
        "eye_motion.sto",
        Table::new(cols, rows)?.to_sto("eye_motion", false),
    )?;
    files.push("eye_motion.sto".to_owned());
    let cols = [
        "t",
        "q1",
        "q2",
        "q3",
        "qdot1",
        "qdot2",
        "qdot3",
        "wx",
        "wy",
        "wz",
        "wdx",
        "wdy",
        "wdz",
        "listing_torsion_deg",
    ]
    .map(String::from)
    .to_vec();
    let rows = frames
        .iter()
        .map(|f| {
            vec![
                f.t,
                f.q[0],
                f.q[1],
                f.q[2],
                f.qdot[0],
                f.qdot[1],
                f.qdot[2],
                f.omega.x,
                f.omega.y,
                f.omega.z,
                f.omega_dot.x,
                f.omega_dot.y,
                f.omega_dot.z,
                listing_torsion_deg(plant, &f.rotation),
            ]
        })
        .collect();
    write("kinematics.csv", Table::new(cols, rows)?.to_csv())?;
    files.push("kinematics.csv".to_owned());

    // dynamics and activations
    let mut cols: Vec<String> = [
        "t",
        "tau_x",
        "tau_y",
        "tau_z",
        "tau_q1",
        "tau_q2",
        "tau_q3",
        "tissue_q1",
        "tissue_q2",
        "tissue_q3",
    ]
    .map(String::from)
    .to_vec();
    for m in MUSCLE_SHORT_NAMES {
        cols.push(format!("{m}_activation"));
    }
    for m in MUSCLE_SHORT_NAMES {
        cols.push(format!("{m}_activation_opensim_convention"));
    }
    for m in MUSCLE_SHORT_NAMES {
        cols.push(format!("{m}_force_N"));
    }
    let rows = results
        .dynamics
        .iter()
        .zip(&results.activations_opensim_convention)
        .map(|(d, a2)| {
            let mut r = vec![
                d.t,
                d.torque_body.x,
                d.torque_body.y,
                d.torque_body.z,
                d.torque_coordinates.x,
                d.torque_coordinates.y,
                d.torque_coordinates.z,
                d.tissue.x,
                d.tissue.y,
                d.tissue.z,
            ];
            r.extend(d.activations);
            r.extend(a2);
            r.extend(d.forces);
            r
        })
        .collect();
    write("dynamics.csv", Table::new(cols, rows)?.to_csv())?;
    files.push("dynamics.csv".to_owned());
    let f = &results.forward;
    let rows =
        f.t.iter()
            .zip(&f.error_deg)
            .map(|(t, e)| vec![*t, *e])
            .collect();
    write(
        "forward_check.csv",
        Table::new(vec!["t".into(), "error_deg".into()], rows)?.to_csv(),
    )?;
    files.push("forward_check.csv".to_owned());

    // figures
    let fig = |plot: &LinePlot, stem: &str, files: &mut Vec<String>| -> Result<String, EyeError> {
        let svg = plot.write(dir, stem)?;
        files.push(svg.clone());
        files.push(format!("{stem}.png"));
        Ok(svg)
    };
    let cmp = compare_with_opensim(plant)?;
    let mut figs = Vec::new();
    for (grid, k, title) in [
        (
            "horizontal",
            0usize,
            "Moment arms about the horizontal axis vs horizontal gaze (+ = adduction)",
        ),
        (
            "vertical",
            1,
            "Moment arms about the vertical axis vs vertical gaze (+ = elevation)",
        ),
    ] {
        let mut plot = LinePlot::new(title, "gaze (deg)", "moment arm −∂L/∂q (mm)");
        for (i, m) in MUSCLE_SHORT_NAMES.iter().enumerate() {
            let pts: Vec<_> = results
                .moment_arms
                .iter()
                .filter(|p| p.grid == grid)
                .collect();
            let x = pts.iter().map(|p| p.q[k] * deg).collect();
            let y = pts.iter().map(|p| p.muscles[i].1[k] * 1e3).collect();
            plot.series.push(Series::line(*m, x, y).with_colour(i));
            if let Some(c) = &cmp {
                let rows: Vec<_> = c.rows.iter().filter(|r| r.0 == grid && r.2 == *m).collect();
                plot.series.push(
                    Series::line(
                        format!("{m} OpenSim"),
                        rows.iter().map(|r| r.1[k] * deg).collect(),
                        rows.iter().map(|r| r.6[k] * 1e3).collect(),
                    )
                    .with_stroke(Stroke::Markers)
                    .with_colour(i),
                );
            }
        }
        figs.push((
            fig(&plot, &format!("moment_arms_{grid}"), &mut files)?,
            title.to_owned(),
        ));
    }
    let t: Vec<f64> = frames.iter().map(|f| f.t).collect();
    let mut plot = LinePlot::new(
        "Body angular velocity ω(t) of the planned scan path",
        "t (s)",
        "ω (deg/s)",
    );
    for (k, n) in ["ω_x (torsion)", "ω_y (horizontal)", "ω_z (vertical)"]
        .iter()
        .enumerate()
    {
        plot.series.push(Series::line(
            *n,
            t.clone(),
            frames.iter().map(|f| f.omega[k] * deg).collect(),
        ));
    }
    figs.push((
        fig(&plot, "omega", &mut files)?,
        "ω(t) from the SO(3) spline".to_owned(),
    ));
    let mut plot = LinePlot::new(
        "Required torque τ = Jω̇ + ω×Jω − τ_tissue (body frame)",
        "t (s)",
        "τ (mN·m)",
    );
    for (k, n) in ["τ_x", "τ_y", "τ_z"].iter().enumerate() {
        plot.series.push(Series::line(
            *n,
            t.clone(),
            results
                .dynamics
                .iter()
                .map(|d| d.torque_body[k] * 1e3)
                .collect(),
        ));
    }
    figs.push((
        fig(&plot, "torque", &mut files)?,
        "τ(t) from inverse dynamics on SO(3)".to_owned(),
    ));
    let mut plot = LinePlot::new(
        "Activations from static optimisation (dashed: OpenSim convention, no passive fibre force)",
        "t (s)",
        "activation",
    );
    for (i, m) in MUSCLE_SHORT_NAMES.iter().enumerate() {
        plot.series.push(
            Series::line(
                *m,
                t.clone(),
                results.dynamics.iter().map(|d| d.activations[i]).collect(),
            )
            .with_colour(i),
        );
        plot.series.push(
            Series::line(
                format!("{m} (F_pas = 0)"),
                t.clone(),
                results
                    .activations_opensim_convention
                    .iter()
                    .map(|a| a[i])
                    .collect(),
            )
            .with_stroke(Stroke::Dashed)
            .with_colour(i),
        );
    }
    figs.push((
        fig(&plot, "activations", &mut files)?,
        "Activations vs time".to_owned(),
    ));
    let mut plot = LinePlot::new(
        "Forward check: LGVI under the optimised muscle forces",
        "t (s)",
        "orientation error (deg)",
    );
    plot.series.push(Series::line(
        "|log(R_planᵀ R_sim)|",
        f.t.clone(),
        f.error_deg.clone(),
    ));
    figs.push((
        fig(&plot, "forward_error", &mut files)?,
        "Forward-check error".to_owned(),
    ));
    // 3-D paths
    let mut proj = Projection3::new(
        "Muscle paths (mm) at primary, 30° adduction, 30° abduction, 20° elevation",
        vec![
            ("front (z right, y up)".into(), 2, 1.0, 1, 1.0),
            ("top (z right, x forward)".into(), 2, 1.0, 0, 1.0),
            ("side (x forward, y up)".into(), 0, 1.0, 1, 1.0),
        ],
    );
    proj.sphere = Some(([0.0; 3], plant.radius * 1e3));
    proj.panel = 320;
    let d = 1.0 / deg;
    let mut data = PathData::new(plant);
    for q in [
        [0.0, 0.0, 0.0],
        [30.0 * d, 0.0, 0.0],
        [-30.0 * d, 0.0, 0.0],
        [0.0, 20.0 * d, 0.0],
    ] {
        let r = plant.rotation(&q);
        plant.evaluate_paths(&r, &mut data)?;
        for (i, m) in MUSCLE_SHORT_NAMES.iter().enumerate() {
            let ins = r.act(&plant.muscles[i].insertion);
            proj.polylines.push(Polyline3 {
                name: (*m).to_owned(),
                points: polyline(plant, &data, i, ins),
                colour: i,
            });
        }
    }
    write("muscle_paths.svg", proj.to_svg())?;
    files.push("muscle_paths.svg".to_owned());

    let mut report = EyeReport {
        section: HtmlSection::default(),
        files,
    };
    report.section = build_section(results, cmp.as_ref(), &figs);
    write("section.html", report.section.to_html())?;
    write(
        "eye.html",
        html_page(
            "Sinew — study A: extraocular muscles on SO(3)",
            std::slice::from_ref(&report.section),
        ),
    )?;
    write(
        "summary.json",
        serde_json::to_string_pretty(&results.summary).unwrap_or_default(),
    )?;
    report
        .files
        .extend(["section.html", "eye.html", "summary.json"].map(String::from));
    Ok(report)
}

fn build_section(
    results: &EyeResults,
    cmp: Option<&OpenSimComparison>,
    figs: &[(String, String)],
) -> HtmlSection {
    let s = &results.summary;
    let plant = &results.plant;
    let mut sec = HtmlSection::new(
        "eye",
        "Study A — extraocular muscle–eyeball system on SO(3)",
    );
    sec.paragraph(&format!(
        "Model {} (UPAT eye model, Filip, Stanev & Moustakas 2018, CC BY 4.0): globe radius {} mm, six Millard 2012 muscles with fixed pulleys, \
         geodesic (closed-form sphere) wrapping; {} frames at 1 kHz over {} saccades; static optimisation Σa² per frame; LGVI forward check.",
        plant.name,
        plant.radius * 1e3,
        s.frames,
        s.saccades.len()
    ));
    sec.heading("Key figures");
    let mut rows = vec![
        vec![
            "forward-check error (max)".into(),
            format!("{:.4}°", s.forward_max_error_deg),
            "≤ 0.1°".into(),
        ],
        vec![
            "Listing torsion (max |·|)".into(),
            format!("{:.2e}°", s.max_listing_torsion_deg),
            "0".into(),
        ],
        vec![
            "deviation from the half-angle plane (max)".into(),
            format!("{:.2e}°", s.max_half_angle_deviation_deg),
            "0".into(),
        ],
        vec![
            "static optimisation torque residual".into(),
            format!("{:.1e} N·m", s.max_torque_residual),
            "0".into(),
        ],
    ];
    if let Some(t) = s.half_angle_tilt_deg {
        rows.push(vec![
            "velocity-axis tilt, horizontal saccade from 20° elevation".into(),
            format!("{t:.3}°"),
            "10° (half-angle rule)".into(),
        ]);
    }
    if let Some(d) = s.moment_arm_max_diff_vs_opensim {
        rows.push(vec![
            "moment arms vs OpenSim 4.6 (max |Δ|, same wrap decision)".into(),
            format!("{:.2e} m", d),
            "≤ 1e-6 m".into(),
        ]);
    }
    let a = s.steady_activations_after_first_saccade;
    rows.push(vec![
        "steady activations after the 15° adduction (MR, LR)".into(),
        format!("{:.4}, {:.4}", a[1], a[0]),
        "UPAT forward simulation: ≈ 0.088, 0".into(),
    ]);
    sec.raw(html_table(&["quantity", "Sinew", "reference"], &rows));
    sec.heading("Main sequence");
    let rows: Vec<Vec<String>> = s
        .saccades
        .iter()
        .map(|x| {
            vec![
                format!("{:.1}", x.amplitude_deg),
                format!("{:.1}", x.duration_ms),
                format!("{:.0}", x.peak_velocity_deg_s),
                format!("{:.0}", x.main_sequence_peak_deg_s),
            ]
        })
        .collect();
    sec.raw(html_table(
        &[
            "amplitude (°)",
            "duration (ms) = 2.2A + 21",
            "peak |ω| (°/s)",
            "main sequence (°/s)",
        ],
        &rows,
    ));
    if let Some(c) = cmp {
        sec.heading("Moment arms vs OpenSim (UPAT v3, OpenSim 4.6)");
        sec.paragraph(&format!(
            "{} pose–muscle pairs; max |Δ moment arm| = {:.2e} m and max |Δ length| = {:.2e} m where both wrap the same way; {} pairs where OpenSim's \
             WrapEllipsoid and the geodesic disagree on wrapping (listed below).",
            c.rows.len(),
            c.max_diff_geodesic,
            c.max_length_diff,
            c.disagreements
        ));
        let rows: Vec<Vec<String>> = c
            .rows
            .iter()
            .filter(|r| {
                !r.7 || r.0 == "horizontal" && (r.1[0].to_degrees().round() as i64) % 20 == 0
            })
            .map(|r| {
                vec![
                    r.0.clone(),
                    format!(
                        "{:.0}/{:.0}/{:.0}",
                        r.1[0].to_degrees(),
                        r.1[1].to_degrees(),
                        r.1[2].to_degrees()
                    ),
                    r.2.clone(),
                    format!("{:.4}", r.5[0] * 1e3),
                    format!("{:.4}", r.6[0] * 1e3),
                    format!("{:.4}", r.5[1] * 1e3),
                    format!("{:.4}", r.6[1] * 1e3),
                    if r.7 { "same".into() } else { "differs".into() },
                ]
            })
            .collect();
        sec.raw(html_table(
            &[
                "grid",
                "q (°)",
                "muscle",
                "r₁ ours (mm)",
                "r₁ OpenSim",
                "r₂ ours",
                "r₂ OpenSim",
                "wrap",
            ],
            &rows,
        ));
    }
    sec.heading("The paper's Table 4");
    if let Some(p) = results.moment_arms.iter().find(|p| p.q == [0.0; 3]) {
        let rows: Vec<Vec<String>> = MUSCLE_SHORT_NAMES
            .iter()
            .enumerate()
            .map(|(i, m)| {
                let a = p.muscles[i].1;
                let norm = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt() * 1e3;
                // the grid pose whose moment-arm norm comes closest to the paper's value
                let best = results
                    .moment_arms
                    .iter()
                    .min_by(|x, y| {
                        let n = |p: &super::PoseMomentArms| {
                            let a = p.muscles[i].1;
                            ((a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt() * 1e3
                                - PAPER_TABLE4_MM[i])
                                .abs()
                        };
                        n(x).total_cmp(&n(y))
                    })
                    .map_or(String::new(), |b| {
                        let a = b.muscles[i].1;
                        format!(
                            "{} {:.0}/{:.0}/{:.0}°: {:.2}",
                            b.grid,
                            b.q[0].to_degrees(),
                            b.q[1].to_degrees(),
                            b.q[2].to_degrees(),
                            (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt() * 1e3
                        )
                    });
                vec![
                    (*m).to_owned(),
                    format!("{:.2}", PAPER_TABLE4_MM[i]),
                    format!("{norm:.2}"),
                    best,
                ]
            })
            .collect();
        sec.raw(html_table(
            &[
                "muscle",
                "paper Table 4 (mm)",
                "UPAT at primary, |r_q| (mm)",
                "closest grid pose, |r_q| (mm)",
            ],
            &rows,
        ));
        sec.paragraph(
            "With UPAT's geometry every muscle that touches the 12 mm globe has a moment vector of magnitude exactly R = 12 mm, so the paper's \
             8.85–11.92 mm are not reproduced at the primary position; the pose and frame of its Table 4 are not stated. The closest grid pose is \
             listed for each muscle; it is a coincidence of magnitude, not evidence of the paper's pose.",
        );
    }
    sec.heading("Figures");
    for (src, cap) in figs {
        sec.figure(src, cap);
    }
    sec.figure(
        "muscle_paths.svg",
        "Muscle paths over the globe at four gazes (orthographic views)",
    );
    sec.paragraph(
        "Modelling choices: insertions as modelled (MR, SR, IR lie 0.9–1.0 mm outside the sphere; the wire leaves them \
         along the tangent), tissue damping off as in UPAT's saccade runs, passive fibre force included (OpenSim's static optimisation drops it: dashed). \
         Timings are printed by the command, not written here (outputs are byte-identical between runs); see docs/benchmarks.md.",
    );
    sec
}

/// The report section of a run.
///
/// # Errors
/// [`EyeError::Wrap`] (when recomputing the OpenSim comparison).
pub fn section(results: &EyeResults) -> Result<HtmlSection, EyeError> {
    let cmp = compare_with_opensim(&results.plant)?;
    let figs: Vec<(String, String)> = [
        "moment_arms_horizontal",
        "moment_arms_vertical",
        "omega",
        "torque",
        "activations",
        "forward_error",
    ]
    .iter()
    .map(|s| (format!("{s}.svg"), (*s).replace('_', " ")))
    .collect();
    Ok(build_section(results, cmp.as_ref(), &figs))
}
