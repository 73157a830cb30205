//! `sinew neuromuscular`: study B end to end on the bundled data — the 520-muscle full-body
//! model driven by the walk3d kinematics, wire tensions by the contact QP and the relaxed LP,
//! the contact QP validated against force plates, tensions against static optimisation and
//! EMG, ICA of the tensions, the masked ramus network, and the patellar-reflex simulation.

use std::path::{Path, PathBuf};
use std::time::Instant;

use musculoskeletal::motion::Storage;
use musculoskeletal::osim::ActuatorDescription;
use musculoskeletal::static_optimization::{StaticOptimizationOptions, static_optimization};
use musculoskeletal::tensions::{TensionAnalysis, TensionOptions, correlation};
use musculoskeletal::tools::{CoordinateMap, CoordinateSpread};
use musculoskeletal::{AppliedLoad, Model};
use nalgebra::Vector3;
use neuro::faer::Mat;
use serde::{Deserialize, Serialize};

use crate::cli::say;
use crate::error::Result;
use crate::neuromuscular::ica::{IcaStudy, IcaStudyOptions, ica_study};
use crate::neuromuscular::innervation::InnervationTable;
use crate::neuromuscular::network::{NetworkOptions, NetworkStudy, network_study};
use crate::neuromuscular::reflex::{
    NegativeTensions, ReflexResult, ReflexSettings, simulate_reflex,
};
use crate::report::{HtmlSection, LinePlot, Series, escape, html_table, write_file};
use crate::tensions::{GroupsArg, TensionInputs, analyse};

/// The bundled data directory (`assets/` of the source tree this binary was built from).
pub fn bundled_assets() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets"))
}

/// EMG channels of walk3d (right leg) and the full-body model's wires they record.
pub const EMG_MUSCLES: [(&str, &[&str]); 10] = [
    ("soleus", &["soleus_r"]),
    ("gastrocnemius", &["gasmed_r", "gaslat140_r"]),
    ("tibialis_anterior", &["tibant_r"]),
    ("medial_hamstrings", &["semimem_r", "semiten_r"]),
    ("biceps_femoris", &["bflh140_r", "bfsh140_r"]),
    ("vastus_lateralis", &["vaslat140_r"]),
    ("vastus_medius", &["vasmed_r"]),
    ("rectus_femoris", &["recfem_r"]),
    ("gluteus_maximus", &["glmax1_r", "glmax2_r", "glmax3_r"]),
    ("gluteus_medius", &["glmed1_r", "glmed2_r", "glmed3_r"]),
];

/// An EMG channel and the wires it records: (channel label, wire names).
pub type EmgChannel = (String, Vec<String>);

/// One EMG channel against the summed tensions of its wires.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EmgComparison {
    /// EMG channel.
    pub channel: String,
    /// Wires summed.
    pub wires: Vec<String>,
    /// Pearson r of the LP tensions with the EMG envelope (at the tension frames).
    pub lp_correlation: f64,
    /// Pearson r of the static-optimisation forces with the EMG (at the SO frames).
    pub so_correlation: f64,
    /// Time of the EMG peak (s).
    pub emg_peak_time: f64,
    /// Time of the LP tension peak (s).
    pub lp_peak_time: f64,
}

/// LP tensions against static optimisation on the same model and frames.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SoComparison {
    /// Frames compared.
    pub frames: usize,
    /// Wires active (peak > 1 N) in either.
    pub active_wires: usize,
    /// Median over those wires of the per-wire Pearson r.
    pub median_correlation: f64,
    /// Σ tensions over wires and frames, LP / SO.
    pub total_ratio: f64,
    /// Largest |Σ r F − τ| of SO (N·m), with its reserves.
    pub so_max_torque_error: f64,
    /// Mean over frames of Σ |reserve torque| (N·m): what the muscles leave to the reserves.
    pub reserve_mean: f64,
}

/// Everything `sinew neuromuscular` computed.
#[derive(Debug, Clone)]
pub struct NeuromuscularResults {
    /// Output directory.
    pub out_dir: PathBuf,
    /// The model's name and file, and the motion file.
    pub model: (String, PathBuf, PathBuf),
    /// Static optimisation every this many frames.
    pub so_step: usize,
    /// Full-body tensions over the walk.
    pub tensions: TensionAnalysis,
    /// Model coordinates the walk drives, and those held at their defaults.
    pub driven: Vec<String>,
    /// Held coordinates.
    pub held: Vec<String>,
    /// Motion coordinates spread over several model coordinates.
    pub spread: Vec<CoordinateSpread>,
    /// gait2392 subject01_walk1 with its force plates (contact validation).
    pub gait2392: TensionAnalysis,
    /// LP vs SO on the full-body model.
    pub so: SoComparison,
    /// LP vs EMG.
    pub emg: Vec<EmgComparison>,
    /// ICA of the tensions.
    pub ica: IcaStudy,
    /// The ramus network.
    pub network: NetworkStudy,
    /// The patellar-reflex simulation.
    pub reflex: ReflexResult,
    /// Stage timings (s).
    pub timings: Vec<(String, f64)>,
}

/// Length of the reflex burst (s).
const BURST: f64 = 0.1;

/// What the study runs on: the bundled full-body setup ([`StudyConfig::bundled`]) or a
/// scaled-down one ([`StudyConfig::gait2392_quick`], for tests).
#[derive(Debug, Clone)]
pub struct StudyConfig {
    /// The `.osim` model.
    pub model: PathBuf,
    /// Its key in the innervation table.
    pub model_key: String,
    /// Coordinates driving it.
    pub motion: PathBuf,
    /// Motion coordinates shared among several model coordinates (applied before matching).
    pub spread: Vec<CoordinateSpread>,
    /// Tension options (range, step).
    pub tension: TensionOptions,
    /// EMG envelopes and the channel → wires map (`None`: no EMG comparison).
    pub emg: Option<(PathBuf, Vec<EmgChannel>)>,
    /// gait2392 model, coordinates and force plates for the contact validation.
    pub contact_validation: (PathBuf, PathBuf, PathBuf),
    /// The innervation table.
    pub innervation: PathBuf,
    /// ICA options.
    pub ica: IcaStudyOptions,
    /// Network options.
    pub network: NetworkOptions,
    /// The quadriceps wires (the reflex signal's sign is chosen toward them).
    pub quadriceps: Vec<String>,
    /// Reflex settings (pose, free knee).
    pub reflex: ReflexSettings,
    /// Static optimisation every this many frames.
    pub so_step: usize,
}

impl StudyConfig {
    /// The 520-muscle full-body model driven by walk3d, every frame; EMG of walk3d.
    pub fn bundled() -> StudyConfig {
        let a = bundled_assets();
        StudyConfig {
            model: a.join("opensim/fullbody/cyclistFullBodyMuscle.osim"),
            model_key: "fullbody".into(),
            motion: a.join("opensim/walk3d/coordinates.sto"),
            spread: lumbar_spread(),
            tension: TensionOptions::default(),
            emg: Some((
                a.join("opensim/walk3d/electromyography.sto"),
                EMG_MUSCLES
                    .iter()
                    .map(|(c, w)| (c.to_string(), w.iter().map(|x| x.to_string()).collect()))
                    .collect(),
            )),
            contact_validation: gait2392_files(),
            innervation: a.join("neuro/innervation.csv"),
            ica: IcaStudyOptions {
                component_counts: vec![5, 10, 20, 40, 60, 94, 120],
                // the full-rank point (≈ 370 components, 26 s) is checked by the tests instead
                include_rank: false,
                ..IcaStudyOptions::default()
            },
            network: NetworkOptions::default(),
            quadriceps: ["recfem_r", "vasmed_r", "vasint_r", "vaslat140_r"]
                .map(String::from)
                .to_vec(),
            // seated: hips and knees flexed 90° (the full-body knee angle is positive in
            // flexion), the right knee free; 0.5 s at 1 ms: the jerk peaks within 0.2 s, and
            // RK4 at 1 ms conserves energy to 3e-5 of the peak kinetic energy on gait2392's
            // knee (musculoskeletal's forward-dynamics tests)
            reflex: ReflexSettings {
                pose: vec![
                    ("hip_flexion_r".into(), 90.0),
                    ("hip_flexion_l".into(), 90.0),
                    ("knee_angle_r".into(), 90.0),
                    ("knee_angle_l".into(), 90.0),
                ],
                negative_tensions: NegativeTensions::Clamp,
                duration: 0.5,
                step: 1e-3,
                ..ReflexSettings::default()
            },
            so_step: 10,
        }
    }

    /// gait2392 (92 muscles) over 0.6–1.4 s of subject01_walk1, no EMG: the whole chain in a
    /// few seconds.
    pub fn gait2392_quick() -> StudyConfig {
        let (model, motion, _) = gait2392_files();
        StudyConfig {
            model,
            model_key: "gait2392".into(),
            motion,
            spread: Vec::new(),
            tension: TensionOptions {
                time_range: Some((0.6, 1.4)),
                ..TensionOptions::default()
            },
            emg: None,
            contact_validation: gait2392_files(),
            innervation: bundled_assets().join("neuro/innervation.csv"),
            ica: IcaStudyOptions {
                component_counts: vec![2, 5, 10],
                ..IcaStudyOptions::default()
            },
            network: NetworkOptions {
                train_frames: 30,
                ..NetworkOptions::default()
            },
            quadriceps: ["rect_fem_r", "vas_med_r", "vas_int_r", "vas_lat_r"]
                .map(String::from)
                .to_vec(),
            reflex: ReflexSettings {
                negative_tensions: NegativeTensions::Clamp,
                duration: 0.4,
                step: 1e-3,
                ..ReflexSettings::default()
            },
            so_step: 5,
        }
    }
}

/// walk3d's single lumbar joint (pelvis → torso: extension, bending, rotation) spread evenly
/// over the full-body model's five lumbar joints L1/L2 … L5/S1. Both models turn these
/// coordinates about the joint frame's z (flexion–extension), x (lateral bending) and y (axial
/// rotation) axes with the same signs; the lumbar joint frames are tilted in the sagittal
/// plane by the lordosis, so the bending and rotation shares are approximate. Even shares are
/// an assumption (the model ships without the lumbar-rhythm couplers of the spine models it
/// derives from) that keeps the total flexion angle; the thoracic joints stay held.
fn lumbar_spread() -> Vec<CoordinateSpread> {
    let levels = ["L1_L2", "L2_L3", "L3_L4", "L4_L5", "L5_S1"];
    [
        ("lumbar_extension", "FE"),
        ("lumbar_bending", "LB"),
        ("lumbar_rotation", "AR"),
    ]
    .into_iter()
    .map(|(source, axis)| CoordinateSpread {
        source: source.into(),
        targets: levels
            .iter()
            .map(|l| (format!("{l}_{axis}"), 1.0 / levels.len() as f64))
            .collect(),
    })
    .collect()
}

/// " (… spread over …)" for the report, or nothing.
fn spread_text(spread: &[CoordinateSpread]) -> String {
    if spread.is_empty() {
        return String::new();
    }
    let parts: Vec<String> = spread
        .iter()
        .map(|s| {
            let targets: Vec<String> = s
                .targets
                .iter()
                .map(|(t, w)| format!("{w:.2} × {t}"))
                .collect();
            format!("{} → {}", s.source, targets.join(" + "))
        })
        .collect();
    format!(
        ", with motion coordinates spread over several model coordinates ({})",
        parts.join("; ")
    )
}

/// gait2392 subject01_walk1: model, coordinates, force plates.
fn gait2392_files() -> (PathBuf, PathBuf, PathBuf) {
    let g = bundled_assets().join("opensim/gait2392");
    (
        g.join("subject01_simbody.osim"),
        g.join("subject01_walk1_ik.mot"),
        g.join("subject01_walk1_grf.xml"),
    )
}

/// Runs study B on the bundled data into `out`.
///
/// # Errors
/// Unreadable bundled files; any stage's error.
pub fn run(out: &Path, quiet: bool) -> Result<NeuromuscularResults> {
    run_with(&StudyConfig::bundled(), out, quiet)
}

/// Runs study B as `config` says into `out`.
///
/// # Errors
/// Unreadable files; any stage's error.
pub fn run_with(config: &StudyConfig, out: &Path, quiet: bool) -> Result<NeuromuscularResults> {
    crate::cli::ensure_dir(out)?;
    let mut timings = Vec::new();
    let mut clock = Instant::now();
    let mut lap = |name: &str, timings: &mut Vec<(String, f64)>| {
        timings.push((name.to_string(), clock.elapsed().as_secs_f64()));
        clock = Instant::now();
    };

    // 1. the model, the kinematics, tensions
    let (model_path, motion_path) = (&config.model, &config.motion);
    let model = crate::cli::import_model(model_path)?;
    let motion = CoordinateSpread::apply(&config.spread, &Storage::from_file(motion_path)?)?;
    let map = CoordinateMap::new(&model, &motion)?;
    let driven: Vec<String> = model
        .coordinates()
        .iter()
        .zip(&map.columns)
        .filter(|(_, c)| c.is_some())
        .map(|(c, _)| c.name.clone())
        .collect();
    say(format!(
        "neuromuscular: {} ({} muscles, {} coordinates) driven by {} ({} frames): {} coordinates driven, {} held at their defaults",
        model_path.display(),
        model.nmuscle(),
        model.ncoord(),
        motion_path.display(),
        motion.nrow(),
        driven.len(),
        map.missing.len()
    ));
    let inputs = TensionInputs {
        groups: GroupsArg::Model,
        options: config.tension.clone(),
        ..TensionInputs::new(model_path.clone(), motion_path.clone(), out.to_path_buf())
    };
    let tensions = analyse(&model, &motion, &inputs, quiet)?;
    lap("tensions", &mut timings);
    say(format!(
        "neuromuscular: tensions {} frames × {} wires, {} torque rows; max slack {:.2} N·m",
        tensions.tensions.nrow(),
        tensions.tensions.ncol(),
        tensions.equations.len(),
        tensions.max_slack
    ));

    // 2. contact QP against force plates (gait2392 subject01_walk1)
    let (gm, gc, gl) = &config.contact_validation;
    let gait_model = crate::cli::import_model(gm)?;
    let gait_motion = Storage::from_file(gc)?;
    let mut gait_inputs = TensionInputs::new(gm.clone(), gc.clone(), out.to_path_buf());
    gait_inputs.external_loads = Some(gl.clone());
    let gait2392 = analyse(&gait_model, &gait_motion, &gait_inputs, quiet)?;
    lap("gait2392 contact validation", &mut timings);

    // 3. static optimisation on the same model (every 10th frame), with reserves
    let so = so_comparison(&model, &motion, &tensions, config.so_step, quiet)?;
    lap("static optimisation", &mut timings);

    // 4. EMG
    let emg = match &config.emg {
        Some((file, channels)) => emg_comparison(
            &tensions.tensions,
            &so.1,
            &Storage::from_file(file)?,
            channels,
        )?,
        None => Vec::new(),
    };
    let so = so.0;
    lap("EMG comparison", &mut timings);

    // 5. ICA and the network
    let table = InnervationTable::from_csv(&config.innervation)?;
    let wires: Vec<String> = tensions.tensions.labels().to_vec();
    let f = &tensions.tensions;
    let mat = Mat::from_fn(f.ncol(), f.nrow(), |w, t| f.row(t).map_or(0.0, |r| r[w]));
    let ica = ica_study(mat.as_ref(), &wires, &table, &config.model_key, &config.ica)?;
    lap("ICA", &mut timings);
    let network = network_study(
        &ica,
        mat.as_ref(),
        &model.description().groups,
        &config.network,
    )?;
    lap("network", &mut timings);

    // 6. patellar reflex: a unit signal on the ramus groups of L2–L4 through the trained
    // middle→output layer (signs chosen toward the quadriceps), as a 100 ms half-sine burst
    let quadriceps: Vec<&str> = config.quadriceps.iter().map(String::as_str).collect();
    let (activation, _) = network.trained.activation_toward(
        &["L2_ventral_r", "L3_ventral_r", "L4_ventral_r"],
        &quadriceps,
    )?;
    let unit = network.trained.tensions_from_middle(&activation, false)?;
    let settings = &config.reflex;
    let burst = |t: f64| {
        if (0.0..=BURST).contains(&t) {
            (std::f64::consts::PI * t / BURST).sin()
        } else {
            0.0
        }
    };
    let reflex = simulate_reflex(&model, settings, |t| {
        let p = burst(t);
        unit.iter().map(|f| f * p).collect()
    })?;
    lap("patellar reflex", &mut timings);
    say(format!(
        "neuromuscular: patellar reflex from {:.1}°: extends by up to {:.1}° (to {:.1}°) at {:.3} s",
        reflex.initial_knee_deg,
        reflex.peak_extension_deg,
        reflex.initial_knee_deg
            + if reflex.knee_flexion_positive {
                -1.0
            } else {
                1.0
            } * reflex.peak_extension_deg,
        reflex.peak_time
    ));

    let results = NeuromuscularResults {
        out_dir: out.to_path_buf(),
        model: (
            model.description().name.clone(),
            model_path.clone(),
            motion_path.clone(),
        ),
        so_step: config.so_step,
        tensions,
        driven,
        held: map.missing.clone(),
        spread: config.spread.clone(),
        gait2392,
        so,
        emg,
        ica,
        network,
        reflex,
        timings,
    };
    write_outputs(&results, &inputs)?;
    Ok(results)
}

/// SO on `model` at every 10th frame, with the contact QP's ground forces as external loads
/// and a reserve on the root and every coordinate the LP has a torque row for (optimal force
/// 1 N·m: a reserve costs what a fully active muscle does, so the muscles carry what they
/// can), compared wire by wire with the LP tensions.
fn so_comparison(
    model: &Model,
    motion: &Storage,
    lp: &TensionAnalysis,
    step: usize,
    quiet: bool,
) -> Result<(SoComparison, Storage)> {
    // the model's coordinate actuators (its PointToPointActuators on the ribs are not an
    // actuator class static optimisation takes), then the reserves
    let mut actuators: Vec<ActuatorDescription> = model
        .description()
        .actuators
        .iter()
        .filter(|a| a.class == "CoordinateActuator")
        .cloned()
        .collect();
    let own = actuators.len();
    for name in lp.root.iter().chain(&lp.equations) {
        actuators.push(ActuatorDescription {
            name: format!("reserve_{name}"),
            class: "CoordinateActuator".into(),
            coordinate: Some(name.clone()),
            body: None,
            optimal_force: 1.0,
            control_range: [-f64::INFINITY, f64::INFINITY],
            applies_force: true,
            point: None,
            direction: None,
            body_b: None,
        });
    }
    let options = StaticOptimizationOptions {
        lowpass_cutoff: TensionOptions::default().lowpass_cutoff,
        time_range: lp
            .tensions
            .time()
            .first()
            .zip(lp.tensions.time().last())
            .map(|(a, b)| (*a, *b)),
        step_interval: step,
        ..StaticOptimizationOptions::default()
    };
    // the ground forces of the contact QP, per foot at its CoP with the free moment, on the
    // foot's calcaneus (the LP's frames and SO's are the same rows of the same splines)
    let contact = lp.contact.as_ref();
    let feet: Vec<(usize, usize)> = ["r", "l"]
        .iter()
        .filter_map(|f| {
            let col = contact?.column_index(&format!("{f}_force_x")).ok()?;
            Some((model.body_index(&format!("calcn_{f}"))?, col))
        })
        .collect();
    let loads = |t: f64, _q: &[f64]| -> musculoskeletal::Result<Vec<AppliedLoad>> {
        let Some(c) = contact else {
            return Ok(Vec::new());
        };
        let i = c
            .time()
            .partition_point(|x| *x < t - 1e-9)
            .min(c.nrow() - 1);
        let row = c.row(i).unwrap_or(&[]);
        let v = |j: usize| Vector3::new(row[j], row[j + 1], row[j + 2]);
        Ok(feet
            .iter()
            .map(|&(body, col)| AppliedLoad {
                body,
                force: v(col),
                point: v(col + 3),
                torque: v(col + 6),
            })
            .collect())
    };
    let bar = crate::cli::progress(quiet, "static opt.");
    let so = static_optimization(model, &actuators, motion, &loads, &options, &|f| {
        bar.set_position((f * 1000.0) as u64)
    })?;
    bar.finish_and_clear();
    let nm = lp.tensions.ncol();
    let mut rs = Vec::new();
    let (mut sum_lp, mut sum_so) = (0.0, 0.0);
    let rows: Vec<usize> = so
        .force
        .time()
        .iter()
        .filter_map(|t| lp.tensions.time().iter().position(|x| (x - t).abs() < 1e-9))
        .collect();
    for w in 0..nm {
        let a: Vec<f64> = rows
            .iter()
            .map(|&i| lp.tensions.row(i).map_or(0.0, |r| r[w]))
            .collect();
        let b: Vec<f64> = (0..so.force.nrow())
            .map(|i| so.force.row(i).map_or(0.0, |r| r[w]))
            .collect();
        sum_lp += a.iter().sum::<f64>();
        sum_so += b.iter().sum::<f64>();
        let peak = a.iter().chain(&b).fold(0.0_f64, |m, x| m.max(x.abs()));
        if peak > 1.0 {
            rs.push(correlation(&a, &b));
        }
    }
    rs.sort_by(f64::total_cmp);
    let median = if rs.is_empty() { 0.0 } else { rs[rs.len() / 2] };
    // reserves: the columns after the model's own actuators
    let first_reserve = nm + own;
    let mut reserve = 0.0;
    for i in 0..so.force.nrow() {
        let r = so.force.row(i).unwrap_or(&[]);
        reserve += r[first_reserve..].iter().map(|x| x.abs()).sum::<f64>();
    }
    let so_muscles = Storage::new(
        "Static Optimization",
        lp.tensions.labels().to_vec(),
        so.force.time().to_vec(),
        (0..so.force.nrow())
            .flat_map(|i| so.force.row(i).unwrap_or(&[])[..nm].to_vec())
            .collect(),
        false,
    )?;
    Ok((
        SoComparison {
            frames: rows.len(),
            active_wires: rs.len(),
            median_correlation: median,
            total_ratio: if sum_so > 0.0 { sum_lp / sum_so } else { 0.0 },
            so_max_torque_error: so.max_torque_error,
            reserve_mean: reserve / so.force.nrow().max(1) as f64,
        },
        so_muscles,
    ))
}

/// Linear interpolation of column `j` of `s` at `t` (clamped at the ends).
fn interpolate(s: &Storage, j: usize, t: f64) -> f64 {
    let time = s.time();
    let k = time.partition_point(|x| *x < t);
    let v = |i: usize| s.row(i).map_or(0.0, |r| r[j]);
    if k == 0 {
        return v(0);
    }
    if k >= time.len() {
        return v(time.len() - 1);
    }
    let (t0, t1) = (time[k - 1], time[k]);
    let a = if t1 > t0 { (t - t0) / (t1 - t0) } else { 0.0 };
    v(k - 1) * (1.0 - a) + v(k) * a
}

fn emg_comparison(
    lp: &Storage,
    so: &Storage,
    emg: &Storage,
    channels: &[EmgChannel],
) -> Result<Vec<EmgComparison>> {
    let mut out = Vec::new();
    for (channel, wires) in channels {
        let j = emg.column_index(channel)?;
        let cols: Vec<usize> = wires
            .iter()
            .map(|w| lp.column_index(w))
            .collect::<std::result::Result<_, _>>()?;
        let sum = |s: &Storage, i: usize| {
            s.row(i)
                .map_or(0.0, |r| cols.iter().map(|&c| r[c]).sum::<f64>())
        };
        let lp_sum: Vec<f64> = (0..lp.nrow()).map(|i| sum(lp, i)).collect();
        let e_lp: Vec<f64> = lp.time().iter().map(|&t| interpolate(emg, j, t)).collect();
        let so_sum: Vec<f64> = (0..so.nrow()).map(|i| sum(so, i)).collect();
        let e_so: Vec<f64> = so.time().iter().map(|&t| interpolate(emg, j, t)).collect();
        let argmax = |v: &[f64]| {
            v.iter()
                .enumerate()
                .fold(
                    (0, f64::NEG_INFINITY),
                    |b, (i, x)| if *x > b.1 { (i, *x) } else { b },
                )
                .0
        };
        out.push(EmgComparison {
            channel: channel.to_string(),
            wires: wires.iter().map(|w| w.to_string()).collect(),
            lp_correlation: correlation(&lp_sum, &e_lp),
            so_correlation: correlation(&so_sum, &e_so),
            emg_peak_time: lp.time()[argmax(&e_lp)],
            lp_peak_time: lp.time()[argmax(&lp_sum)],
        });
    }
    Ok(out)
}

fn file_name(p: &Path) -> String {
    p.file_name().map_or_else(
        || p.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    )
}

/// Tables and the summary into the output directory.
fn write_outputs(r: &NeuromuscularResults, inputs: &TensionInputs) -> Result<()> {
    let read: Vec<&Path> = vec![&inputs.model, &inputs.coordinates];
    let out = &r.out_dir;
    r.tensions
        .tensions
        .write_sto_protecting(out.join("tensions.sto"), &read)?;
    r.tensions
        .residuals
        .write_sto_protecting(out.join("residuals.sto"), &read)?;
    if let Some(c) = &r.tensions.contact {
        c.write_sto_protecting(out.join("contact_forces.sto"), &read)?;
    }
    if let Some(c) = &r.gait2392.contact {
        c.write_sto_protecting(out.join("gait2392_contact_forces.sto"), &read)?;
    }
    if let Some(m) = &r.gait2392.measured {
        m.write_sto_protecting(out.join("gait2392_measured_ground_forces.sto"), &read)?;
    }
    let summary = serde_json::json!({
        "driven_coordinates": r.driven,
        "held_coordinates": r.held,
        "frames": r.tensions.tensions.nrow(),
        "wires": r.tensions.tensions.ncol(),
        "torque_rows": r.tensions.equations,
        "groups": r.tensions.groups,
        "groups_skipped": r.tensions.groups_skipped,
        "max_torque_slack": r.tensions.max_slack,
        "frames_with_slack": r.tensions.slack_frames.len(),
        "overstretched": r.tensions.overstretched,
        "slack_tendons": r.tensions.slack_tendons,
        "gait2392_contact_check": r.gait2392.contact_check,
        "so_comparison": r.so,
        "emg": r.emg,
        "reflex_initial_knee_deg": r.reflex.initial_knee_deg,
        "reflex_peak_extension_deg": r.reflex.peak_extension_deg,
        "reflex_peak_extension_time": r.reflex.peak_time,
        "timings_s": r.timings,
    });
    let text = serde_json::to_string_pretty(&summary)
        .map_err(|e| crate::error::AppError::Usage(e.to_string()))?;
    write_file(&out.join("summary.json"), text)?;
    Ok(())
}

/// The study-B section of the `reproduce` report (figures written into the output directory).
///
/// # Errors
/// A figure or table that cannot be written.
pub fn report_section(r: &NeuromuscularResults) -> Result<HtmlSection> {
    let dir = &r.out_dir;
    let mut sec = HtmlSection::new(
        "neuromuscular",
        "Study B — whole-body neuromuscular network",
    );
    let t = &r.tensions;
    sec.paragraph(&format!(
        "The OpenSim model `{}` ({} wires; {}) driven by the coordinates of {} ({} frames, {:.2}–{:.2} s), matched by name{}: {} driven, {} held at the model's defaults ({}). Per frame: inverse dynamics (RNEA) of the 6 Hz-filtered, GCV-splined coordinates; ground contact forces by the QP on the six pelvis rows over the foot-marker points that are down; tensions by the relaxed LP (a_s = 10⁴ per N·m, a_f = 1 per N, f* = 0, a_m = 0.5 per N, Hill bounds f_max(l, v) at full activation capped at 3 F₀) with equalisation inside the model's {} muscle groups ({} group(s) of groups left out: {}).",
        escape(&r.model.0),
        t.tensions.ncol(),
        escape(&file_name(&r.model.1)),
        escape(&file_name(&r.model.2)),
        t.tensions.nrow(),
        t.tensions.time().first().copied().unwrap_or(0.0),
        t.tensions.time().last().copied().unwrap_or(0.0),
        escape(&spread_text(&r.spread)),
        r.driven.len(),
        r.held.len(),
        escape(&r.held.join(", ")),
        t.groups.len(),
        t.groups_skipped.len(),
        escape(&t.groups_skipped.join(", ")),
    ));
    sec.paragraph(&format!(
        "Largest torque slack δ_s: {:.3} N·m; {} of {} frames have slack above 10⁻⁶ on some coordinate (rows the wires cannot serve: held trunk and rib joints, see residuals.sto). {} wire(s) had their Hill bound capped (fibres stretched by the held poses).",
        t.max_slack,
        t.slack_frames.len(),
        t.tensions.nrow(),
        t.overstretched.len()
    ));

    // contact validation
    sec.heading("Contact QP against force plates (gait2392 subject01_walk1)");
    let rows: Vec<Vec<String>> = r
        .gait2392
        .contact_check
        .iter()
        .map(|c| {
            vec![
                c.foot.clone(),
                ["x (anterior)", "y (vertical)", "z (lateral)"][c.axis].to_string(),
                format!("{:.1}", c.rms_error),
                format!("{:.1}", c.peak_error),
                format!("{:.1}", c.peak_measured),
                format!("{:.3}", c.correlation),
            ]
        })
        .collect();
    sec.raw(html_table(
        &[
            "foot",
            "axis",
            "RMS error (N)",
            "peak error (N)",
            "peak measured (N)",
            "r",
        ],
        &rows,
    ));
    if let (Some(c), Some(m)) = (&r.gait2392.contact, &r.gait2392.measured) {
        let mut plot = LinePlot::new(
            "gait2392: vertical ground force, QP estimate vs force plates",
            "time (s)",
            "force (N)",
        );
        for (k, foot) in ["r", "l"].iter().enumerate() {
            if let (Ok(e), Ok(me)) = (
                c.column_by_label(&format!("{foot}_force_y")),
                m.column_by_label(&format!("{foot}_measured_y")),
            ) {
                plot.series.push(
                    Series::line(format!("{foot} estimated"), c.time().to_vec(), e).with_colour(k),
                );
                plot.series.push(
                    Series::line(format!("{foot} measured"), m.time().to_vec(), me)
                        .with_colour(k)
                        .with_stroke(crate::report::Stroke::Dashed),
                );
            }
        }
        let f = plot.write(dir, "gait2392_contact")?;
        sec.figure(&f, "Vertical ground reaction force per foot: contact QP on the pelvis rows (solid) and the measured force plates (dashed).");
    }

    // tensions
    let mut plot = LinePlot::new("Full-body tensions (right leg)", "time (s)", "tension (N)");
    for (k, w) in [
        "glmax2_r",
        "vasmed_r",
        "recfem_r",
        "soleus_r",
        "tibant_r",
        "semimem_r",
    ]
    .iter()
    .enumerate()
    {
        if let Ok(v) = t.tensions.column_by_label(w) {
            plot.series
                .push(Series::line(*w, t.tensions.time().to_vec(), v).with_colour(k));
        }
    }
    let f = plot.write(dir, "fullbody_tensions")?;
    sec.figure(&f, "LP tensions of six right-leg wires over the walk.");

    // SO and EMG
    let s = &r.so;
    sec.heading("Against static optimisation and EMG");
    sec.paragraph(&format!(
        "Static optimisation (OpenSim semantics, Σa², rigid tendon) on the same model every {}th frame ({} frames), with the contact QP's ground forces as loads, with a 1 N·m reserve on each LP row: median per-wire correlation with the LP tensions {:.3} over {} active wires; Σ LP tensions / Σ SO forces = {:.3}; SO's largest torque error {:.2e} N·m; mean Σ|reserve| {:.1} N·m per frame.",
        r.so_step, s.frames, s.median_correlation, s.active_wires, s.total_ratio, s.so_max_torque_error, s.reserve_mean
    ));
    let rows: Vec<Vec<String>> = r
        .emg
        .iter()
        .map(|e| {
            vec![
                e.channel.clone(),
                e.wires.join(" + "),
                format!("{:.3}", e.lp_correlation),
                format!("{:.3}", e.so_correlation),
                format!("{:.3}", e.emg_peak_time),
                format!("{:.3}", e.lp_peak_time),
            ]
        })
        .collect();
    sec.raw(html_table(
        &[
            "EMG channel",
            "wires",
            "r (LP)",
            "r (SO)",
            "EMG peak (s)",
            "LP peak (s)",
        ],
        &rows,
    ));
    sec.paragraph("EMG: the processed walk3d envelopes (right leg), interpolated at the tension frames. Tensions from inverse dynamics with minimal-tension objectives are not expected to follow EMG closely (no activation dynamics, no co-contraction); the table states what they show.");

    let ica_net = crate::neuromuscular::network::write_report(&r.ica, &r.network, dir)?;
    let reflex = r.reflex.write_report(dir)?;
    let mut timing = String::from("Stage timings: ");
    for (name, s) in &r.timings {
        timing.push_str(&format!("{name} {s:.1} s; "));
    }
    sec.paragraph(&timing);
    sec.raw(ica_net.to_html());
    sec.heading("Patellar tendon reflex");
    sec.paragraph(&format!(
        "A unit signal on the ramus groups of L2, L3 and L4 (right), as a {:.0} ms half-sine burst, through the trained middle→output layer gives wire tensions (negative outputs clamped to zero: {} values); their torques Rᵀf drive the right knee of the seated full-body model (hips and knees at 90°, everything else held; forward dynamics with the coupled patella). From the hanging equilibrium at {:.1}° the knee {} by {:.1}° (peak at {:.3} s).",
        BURST * 1e3,
        r.reflex.clamped_tensions,
        r.reflex.initial_knee_deg,
        if r.reflex.peak_extension_deg > 0.0 { "extends" } else { "does not extend; it moves" },
        r.reflex.peak_extension_deg.abs(),
        r.reflex.peak_time
    ));
    sec.raw(reflex.to_html());
    Ok(sec)
}
