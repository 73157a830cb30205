//! Study A: the extraocular muscle–eyeball system on SO(3) (`sinew eye`).
//!
//! Pipeline ([`run`]):
//! 1. the eye model ([`EyeModel`], read from an OpenSim `.osim` by [`EyeModel::from_osim`] —
//!    bundled: UPAT v4 — or from its JSON form) is validated into an [`EyePlant`]; the reader
//!    is tested against UPAT v3 as OpenSim 4.6 itself reads it (every number within 1e-16
//!    relative), and v4 reads identically to v3;
//! 2. each muscle's path origin → pulley → insertion wraps the 12 mm globe by the
//!    closed-form geodesic of [`wrapping::solve_path`] (exact gradients);
//! 3. moment arms −∂L/∂q over the horizontal, vertical, oblique and torsional gaze grids;
//! 4. a scan path of ten saccades obeying Listing's law with main-sequence timing, key
//!    orientations interpolated by the SO(3) cubic B-spline ([`motion`]);
//! 5. inverse dynamics on SO(3) and static optimisation of the six activations per frame,
//!    forward check with the LGVI ([`dynamics`]);
//! 6. CSV/.sto data, SVG/PNG figures and an HTML section ([`EyeReport`]).
//!
//! # Modelling choices to know
//! * **Off-surface insertions.** MR, SR and IR insert 0.9–1.0 mm outside the wrap sphere.
//!   By default ([`InsertionHandling::AsModelled`]) the insertion is a path point like any
//!   other: the wire leaves it along the tangent to the sphere (or runs straight when the line
//!   to the pulley clears the sphere), which is what OpenSim does with the model as written;
//!   the MR moment arm then exceeds R (up to 13.0 mm) in adduction, where the MR unwraps.
//!   [`InsertionHandling::ProjectToSphere`] projects the insertions radially onto the sphere.
//! * **Tissue viscosity.** The model's tissue damping (2e-3 N·m·s/rad) needs ≈ 0.012 N·m at a
//!   15° saccade's peak velocity, more than the agonist can produce when shortening that fast
//!   (F₀·R·f_V ≈ 0.007 N·m): static optimisation is infeasible. The UPAT authors' own saccade
//!   simulations (`…_State_h15v0kv0.sto`, "kv0") set it to 0; so does the default
//!   [`EyeOptions::tissue_damping_scale`] = 0. The elastic terms are kept.
//! * **Passive fibre force.** The physical model (and the forward check) include it;
//!   OpenSim's static optimisation drops it, so the OpenSim comparison uses
//!   [`ForceConvention::OpenSim`].
//!
//! ```no_run
//! let summary = apps::eye::run(&apps::eye::EyeOptions::default())?;
//! assert!(summary.forward_max_error_deg <= 0.1);
//! # Ok::<(), apps::eye::EyeError>(())
//! ```

pub mod dynamics;
pub mod model;
pub mod motion;
mod osim;
mod output;

use std::path::PathBuf;
use std::time::Instant;

use serde::{Deserialize, Serialize};

pub use dynamics::{
    DynamicsWorkspace, ForceConvention, ForwardCheck, FrameDynamics, forward_check,
    inverse_dynamics_and_static_optimization,
};
pub use model::{
    EyeModel, EyeMuscle, EyePlant, InsertionHandling, MUSCLE_SHORT_NAMES, MusclePathState, PathData,
};
pub use motion::{Gaze, MotionFrame, PlannedMotion, Saccade, SaccadePlan};
pub use output::EyeReport;

use crate::report::HtmlSection;

/// The bundled eye model file, UPAT v4 (`assets/eye/upat/UPAT_Eye_Model_Passive_Pulleys_v4.osim`),
/// which [`run`] reads through [`EyeModel::from_osim_str`] unless given another model.
pub const BUNDLED_MODEL_OSIM: &str =
    include_str!("../../../../assets/eye/upat/UPAT_Eye_Model_Passive_Pulleys_v4.osim");

/// Name of the bundled model file in messages.
const BUNDLED_MODEL_NAME: &str = "bundled UPAT_Eye_Model_Passive_Pulleys_v4.osim";

/// UPAT v3 as OpenSim 4.6 reads it (`assets/reference/eye/upat_v3_model.json`, written by
/// `scripts/reference/eye_model.py`): the reference the `.osim` reader is tested against
/// (v4's geometry and muscles equal v3's).
pub const BUNDLED_MODEL_JSON: &str =
    include_str!("../../../../assets/reference/eye/upat_v3_model.json");

/// OpenSim 4.6's moment arms on UPAT v3 at the grid poses (`assets/reference/eye/upat_v3_moment_arms.json`).
pub const OPENSIM_MOMENT_ARMS_JSON: &str =
    include_str!("../../../../assets/reference/eye/upat_v3_moment_arms.json");

/// Errors of study A, each naming the element and value.
#[derive(Debug, thiserror::Error)]
pub enum EyeError {
    /// A model file could not be read.
    #[error("cannot read eye model `{path}`: {message}")]
    Io {
        /// File.
        path: String,
        /// OS error.
        message: String,
    },
    /// A model file is not a valid eye model.
    #[error("eye model `{path}` is not valid: {message}")]
    Parse {
        /// File.
        path: String,
        /// Parser message.
        message: String,
    },
    /// One of the six extraocular muscles is missing.
    #[error("eye model `{model}` has no muscle `{muscle}` (needs LR, MR, SR, IR, SO, IO)")]
    MissingMuscle {
        /// Model name.
        model: String,
        /// Missing short name.
        muscle: String,
    },
    /// An element of the model is unusable.
    #[error("eye model: {what} = {value}")]
    InvalidModel {
        /// Element and requirement.
        what: String,
        /// Offending value.
        value: String,
    },
    /// Muscle parameters rejected by the `muscle` crate, or a muscle state it cannot evaluate.
    #[error("muscle `{muscle}`: {message}")]
    Muscle {
        /// Muscle.
        muscle: String,
        /// Reason.
        message: String,
    },
    /// The wrap solver failed.
    #[error("wrapping of muscle `{muscle}`: {message}")]
    Wrap {
        /// Muscle.
        muscle: String,
        /// Reason.
        message: String,
    },
    /// A gaze target or planned orientation is outside the joint's range.
    #[error(
        "{what}: coordinate `{coordinate}` = {value} rad is outside the model's range [{min}, {max}]"
    )]
    GazeOutOfRange {
        /// Which target or frame.
        what: String,
        /// Coordinate.
        coordinate: String,
        /// Value (rad).
        value: f64,
        /// Range minimum (rad).
        min: f64,
        /// Range maximum (rad).
        max: f64,
    },
    /// A bad saccade plan.
    #[error("saccade plan: {what} = {value}")]
    InvalidPlan {
        /// Element.
        what: String,
        /// Value.
        value: f64,
    },
    /// The SO(3) spline could not be built (e.g. fewer key orientations than needed).
    #[error("SO(3) spline through the key orientations: {message}")]
    Spline {
        /// Reason.
        message: String,
    },
    /// Static optimisation failed at a frame.
    #[error("static optimisation at t = {t} s: {message}")]
    Optimization {
        /// Frame time (s).
        t: f64,
        /// Reason.
        message: String,
    },
    /// The forward simulation failed.
    #[error("forward check near t = {t} s: {message}")]
    Forward {
        /// Time (s).
        t: f64,
        /// Reason.
        message: String,
    },
    /// Writing outputs failed.
    #[error(transparent)]
    Report(#[from] crate::report::ReportError),
}

/// A progress callback: (stage name, fraction done in [0, 1]).
pub type Progress<'a> = &'a (dyn Fn(&str, f64) + Sync);

/// Options of [`run`].
pub struct EyeOptions<'a> {
    /// Model file: OpenSim `.osim` or [`EyeModel`] JSON (by extension); `None`: the bundled
    /// UPAT v4 `.osim`.
    pub model: Option<PathBuf>,
    /// Output directory; `None`: compute only, write nothing.
    pub out_dir: Option<PathBuf>,
    /// The scan path.
    pub plan: SaccadePlan,
    /// Treatment of off-surface insertions.
    pub insertion: InsertionHandling,
    /// Factor on the model's tissue damping (default 0, as UPAT's saccade runs; see the
    /// module docs).
    pub tissue_damping_scale: f64,
    /// LGVI steps per frame in the forward check (default 4: 0.25 ms at 1 kHz).
    pub forward_substeps: usize,
    /// Progress callback (stage name, fraction done in [0, 1]).
    pub progress: Option<Progress<'a>>,
}

impl Default for EyeOptions<'_> {
    fn default() -> Self {
        Self {
            model: None,
            out_dir: None,
            plan: SaccadePlan::default(),
            insertion: InsertionHandling::AsModelled,
            tissue_damping_scale: 0.0,
            forward_substeps: 4,
            progress: None,
        }
    }
}

/// Measured main-sequence figures of one planned saccade.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SaccadeFigures {
    /// Amplitude (deg).
    pub amplitude_deg: f64,
    /// Planned duration (ms).
    pub duration_ms: f64,
    /// Peak |ω| of the interpolated motion (°/s).
    pub peak_velocity_deg_s: f64,
    /// Main-sequence peak velocity (°/s).
    pub main_sequence_peak_deg_s: f64,
}

/// Key figures of a run (what `sinew reproduce` prints).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EyeSummary {
    /// Model name.
    pub model: String,
    /// Number of motion frames.
    pub frames: usize,
    /// Saccades.
    pub saccades: Vec<SaccadeFigures>,
    /// Largest |moment arm − OpenSim| over the grid poses where both wrap the same way (m);
    /// `None` for a model other than the bundled one.
    pub moment_arm_max_diff_vs_opensim: Option<f64>,
    /// Largest |Listing torsion| over all frames (deg).
    pub max_listing_torsion_deg: f64,
    /// Largest deviation of ω from the half-angle plane over the saccades (deg).
    pub max_half_angle_deviation_deg: f64,
    /// Tilt of the velocity axis at the onset of the horizontal saccade from 20° elevation
    /// (deg; half-angle rule: 10°), if the plan has one.
    pub half_angle_tilt_deg: Option<f64>,
    /// Steady activations (physical model) at the end of the fixation after the first
    /// saccade, LR … IO.
    pub steady_activations_after_first_saccade: [f64; 6],
    /// Largest torque residual of static optimisation (N·m).
    pub max_torque_residual: f64,
    /// Largest forward-check error (deg).
    pub forward_max_error_deg: f64,
    /// Mean wall time of one frame's inverse dynamics and static optimisation (µs). Measured
    /// time is printed, never written: it is not serialised, so output files are
    /// byte-identical between runs.
    #[serde(skip)]
    pub static_optimization_us_per_frame: f64,
    /// Wall time of the whole study (s), outputs included (not serialised).
    #[serde(skip)]
    pub total_seconds: f64,
    /// Wall time per stage (name, s) (not serialised).
    #[serde(skip)]
    pub stage_seconds: Vec<(String, f64)>,
}

/// The moment arms of the six muscles at one pose.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PoseMomentArms {
    /// Grid name.
    pub grid: String,
    /// Coordinates (rad).
    pub q: [f64; 3],
    /// Per muscle: length (m), moment arms about the three coordinates (m), contact arc (rad,
    /// 0 when unwrapped), wrapped flag.
    pub muscles: Vec<(f64, [f64; 3], f64, bool)>,
}

/// Everything a run computes (for tests and the report).
#[derive(Debug, Clone)]
pub struct EyeResults {
    /// The plant.
    pub plant: EyePlant,
    /// Moment arms on the grids.
    pub moment_arms: Vec<PoseMomentArms>,
    /// The planned motion.
    pub motion: PlannedMotion,
    /// Per-frame dynamics, physical convention.
    pub dynamics: Vec<FrameDynamics>,
    /// Per-frame activations, OpenSim convention (no passive fibre force).
    pub activations_opensim_convention: Vec<[f64; 6]>,
    /// Forward check.
    pub forward: ForwardCheck,
    /// Summary.
    pub summary: EyeSummary,
}

/// The grid poses (rad): horizontal and vertical −40…40° every `step` degrees, oblique
/// (±15, ±30)², torsion ±5, ±10°.
pub fn grid_poses(step_deg: f64) -> Vec<(String, [f64; 3])> {
    let d = std::f64::consts::PI / 180.0;
    let n = (80.0 / step_deg).round() as i64;
    let mut out = Vec::new();
    for i in 0..=n {
        out.push((
            "horizontal".to_owned(),
            [(-40.0 + i as f64 * step_deg) * d, 0.0, 0.0],
        ));
    }
    for i in 0..=n {
        out.push((
            "vertical".to_owned(),
            [0.0, (-40.0 + i as f64 * step_deg) * d, 0.0],
        ));
    }
    for h in [-30.0, -15.0, 15.0, 30.0] {
        for v in [-30.0, -15.0, 15.0, 30.0] {
            out.push(("oblique".to_owned(), [h * d, v * d, 0.0]));
        }
    }
    for t in [-10.0, -5.0, 5.0, 10.0] {
        out.push(("torsion".to_owned(), [0.0, 0.0, t * d]));
    }
    out
}

/// Moment arms −∂L/∂q of every muscle at each pose.
///
/// # Errors
/// [`EyeError::Wrap`].
pub fn moment_arms(
    plant: &EyePlant,
    poses: &[(String, [f64; 3])],
) -> Result<Vec<PoseMomentArms>, EyeError> {
    let mut data = PathData::new(plant);
    let mut out = Vec::with_capacity(poses.len());
    for (grid, q) in poses {
        let r = plant.rotation(q);
        plant.evaluate_paths(&r, &mut data)?;
        let s = plant.world_axes(q);
        let muscles = data
            .states
            .iter()
            .map(|st| {
                let a = s.transpose() * st.moment_world;
                (st.length, [a.x, a.y, a.z], st.contact_angle, st.wrapped)
            })
            .collect();
        out.push(PoseMomentArms {
            grid: grid.clone(),
            q: *q,
            muscles,
        });
    }
    Ok(out)
}

fn report(progress: Option<Progress<'_>>, stage: &str, f: f64) {
    if let Some(p) = progress {
        p(stage, f);
    }
}

/// Runs the whole study and returns everything it computed.
///
/// # Errors
/// Any [`EyeError`]: bad model or plan, infeasible static optimisation, failed forward
/// check, unwritable outputs.
pub fn run_full(options: &EyeOptions) -> Result<EyeResults, EyeError> {
    let start = Instant::now();
    let mut stages = Vec::new();
    let mut lap = {
        let mut last = Instant::now();
        move |name: &str, stages: &mut Vec<(String, f64)>| {
            let now = Instant::now();
            stages.push((name.to_owned(), (now - last).as_secs_f64()));
            last = now;
        }
    };
    let p = options.progress;
    report(p, "model", 0.0);
    let bundled = options.model.is_none();
    let model = match &options.model {
        Some(path) => EyeModel::from_file(path)?,
        None => EyeModel::from_osim_str(BUNDLED_MODEL_OSIM, BUNDLED_MODEL_NAME.as_ref())?,
    };
    let plant = EyePlant::new(&model, options.insertion)?;
    if !(options.tissue_damping_scale.is_finite() && options.tissue_damping_scale >= 0.0) {
        return Err(EyeError::InvalidModel {
            what: "tissue damping scale (finite, ≥ 0)".into(),
            value: options.tissue_damping_scale.to_string(),
        });
    }
    lap("model", &mut stages);
    report(p, "moment arms", 0.05);
    let poses = grid_poses(1.0);
    let arms = moment_arms(&plant, &poses)?;
    let diff = if bundled && options.insertion == InsertionHandling::AsModelled {
        output::compare_with_opensim(&plant)?.map(|c| c.max_diff_geodesic)
    } else {
        None
    };
    lap("moment arms", &mut stages);
    report(p, "saccades", 0.15);
    let motion = motion::plan(&plant, &options.plan)?;
    lap("saccade planning", &mut stages);
    report(p, "static optimisation", 0.25);
    let mut ws = DynamicsWorkspace::new(&plant)?;
    let n = motion.frames.len();
    let mut dynamics = Vec::with_capacity(n);
    let so_start = Instant::now();
    for (i, f) in motion.frames.iter().enumerate() {
        dynamics.push(inverse_dynamics_and_static_optimization(
            &plant,
            f,
            ForceConvention::Physical,
            options.tissue_damping_scale,
            &mut ws,
        )?);
        if i % 200 == 0 {
            report(p, "static optimisation", 0.25 + 0.3 * i as f64 / n as f64);
        }
    }
    let so_us = so_start.elapsed().as_secs_f64() * 1e6 / n.max(1) as f64;
    let mut act_os = Vec::with_capacity(n);
    for f in &motion.frames {
        act_os.push(
            inverse_dynamics_and_static_optimization(
                &plant,
                f,
                ForceConvention::OpenSim,
                options.tissue_damping_scale,
                &mut ws,
            )?
            .activations,
        );
    }
    lap(
        "inverse dynamics + static optimisation (both conventions)",
        &mut stages,
    );
    report(p, "forward check", 0.6);
    let activations: Vec<[f64; 6]> = dynamics.iter().map(|d| d.activations).collect();
    let forward = forward_check(
        &plant,
        &motion.frames,
        &activations,
        options.tissue_damping_scale,
        options.forward_substeps,
    )?;
    lap("forward check (LGVI)", &mut stages);
    report(p, "summary", 0.85);
    let summary = output::summarise(&plant, &motion, &dynamics, &forward, diff, so_us);
    let mut results = EyeResults {
        plant,
        moment_arms: arms,
        motion,
        dynamics,
        activations_opensim_convention: act_os,
        forward,
        summary,
    };
    if let Some(dir) = &options.out_dir {
        report(p, "outputs", 0.9);
        output::write_outputs(&results, dir, options.model.as_deref().as_slice())?;
        lap("outputs", &mut stages);
    }
    results.summary.stage_seconds = stages;
    results.summary.total_seconds = start.elapsed().as_secs_f64();
    report(p, "done", 1.0);
    Ok(results)
}

/// Runs the whole study (see the [module docs](self)) and returns its key figures; with
/// `options.out_dir` set, writes data, figures and `eye.html` (and `section.html`, the
/// fragment for `sinew reproduce`) there.
///
/// # Errors
/// As [`run_full`].
pub fn run(options: &EyeOptions) -> Result<EyeSummary, EyeError> {
    run_full(options).map(|r| r.summary)
}

/// The HTML report section of a finished run whose outputs are in `dir` (figure paths are
/// relative to `dir`; use [`HtmlSection::with_prefix`] to embed it elsewhere).
///
/// # Errors
/// [`EyeError::Report`] if the section file cannot be read back.
pub fn report_section(results: &EyeResults) -> Result<HtmlSection, EyeError> {
    output::section(results)
}
