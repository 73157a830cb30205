//! `sinew ik`: marker inverse kinematics from flags or an OpenSim IK setup file.
//!
//! `sinew ik --model M.osim --markers T.trc [--setup S.xml] [--out Q.mot]
//! [--marker-errors E.sto] [--time-range A B] [--on-bad-frame skip|fail]` solves with the
//! setup's tasks, accuracy, time range and coordinate file when a setup is given (model and
//! markers from the flags), otherwise with every model marker of the `.trc` at weight 1;
//! `sinew ik --setup S.xml` runs an OpenSim `InverseKinematicsTool` setup as is (paths relative
//! to it; `output_motion_file`, and `<name>_ik_marker_errors.sto` in `results_directory` when
//! `report_errors`). Outputs are written only after every frame is solved, each atomically,
//! and never over an input file.

use std::path::{Path, PathBuf};

use musculoskeletal::ik::{IkOptions, IkProblem, IkSolution, IkTaskSet, InverseKinematicsSetup};
use musculoskeletal::motion::{MarkerData, Storage};

pub use musculoskeletal::ik::BadFrame;

use crate::cli::{ensure_dir, progress, say};
use crate::error::{AppError, Result};

/// Everything `sinew ik` takes from flags.
#[derive(Debug, Clone)]
pub struct IkArgs<'a> {
    /// The `.osim` model.
    pub model: &'a Path,
    /// The `.trc` marker trajectories.
    pub markers: &'a Path,
    /// An IK setup whose tasks, accuracy, time range and coordinate file apply.
    pub setup: Option<&'a Path>,
    /// The output `.mot`.
    pub out: &'a Path,
    /// First and last time (s); overrides the setup's.
    pub time_range: Option<(f64, f64)>,
    /// Where to write OpenSim's marker-error table, if anywhere.
    pub marker_errors: Option<&'a Path>,
    /// What to do with a frame that cannot be solved.
    pub on_bad_frame: BadFrame,
}

/// One resolved run.
struct Job {
    model: PathBuf,
    markers: PathBuf,
    tasks: Option<IkTaskSet>,
    coordinate_file: Option<PathBuf>,
    options: IkOptions,
    out: PathBuf,
    marker_errors: Option<PathBuf>,
    setup: Option<PathBuf>,
}

/// `sinew ik` from flags (marker errors not written, the setup's or the whole time range).
pub fn ik(
    model: &Path,
    markers: &Path,
    setup: Option<&Path>,
    out: &Path,
    on_bad_frame: BadFrame,
    quiet: bool,
) -> Result<()> {
    ik_with(
        &IkArgs {
            model,
            markers,
            setup,
            out,
            time_range: None,
            marker_errors: None,
            on_bad_frame,
        },
        quiet,
    )
}

/// `sinew ik` from flags, with every option.
pub fn ik_with(args: &IkArgs<'_>, quiet: bool) -> Result<()> {
    let mut options = IkOptions {
        on_bad_frame: args.on_bad_frame,
        ..IkOptions::default()
    };
    let (tasks, coordinate_file) = match args.setup {
        Some(path) => {
            let s = InverseKinematicsSetup::from_file(path)?;
            options.accuracy = s.accuracy;
            options.time_range = s.time_range;
            (Some(s.tasks), s.coordinate_file)
        }
        None => (None, None),
    };
    if let Some(r) = args.time_range {
        options.time_range = r;
    }
    run(
        Job {
            model: args.model.to_path_buf(),
            markers: args.markers.to_path_buf(),
            tasks,
            coordinate_file,
            options,
            out: args.out.to_path_buf(),
            marker_errors: args.marker_errors.map(Path::to_path_buf),
            setup: args.setup.map(Path::to_path_buf),
        },
        quiet,
    )
}

/// `sinew ik --setup`: an OpenSim InverseKinematicsTool setup file run as is.
pub fn ik_setup(setup: &Path, on_bad_frame: BadFrame, quiet: bool) -> Result<()> {
    let s = InverseKinematicsSetup::from_file(setup)?;
    let missing = |what: &str| {
        AppError::Usage(format!(
            "{}: the setup names no {what} (give --model and --markers instead)",
            setup.display()
        ))
    };
    let model = s.model_file.clone().ok_or_else(|| missing("model_file"))?;
    let markers = s
        .marker_file
        .clone()
        .ok_or_else(|| missing("marker_file"))?;
    let out = s.output_motion_file.clone().unwrap_or_else(|| {
        s.results_directory.join(format!(
            "{}_ik.mot",
            if s.name.is_empty() { "ik" } else { &s.name }
        ))
    });
    run(
        Job {
            model,
            markers,
            coordinate_file: s.coordinate_file.clone(),
            options: IkOptions {
                accuracy: s.accuracy,
                time_range: s.time_range,
                on_bad_frame,
                ..IkOptions::default()
            },
            out,
            marker_errors: s.report_errors.then(|| s.marker_errors_file()),
            tasks: Some(s.tasks),
            setup: Some(setup.to_path_buf()),
        },
        quiet,
    )
}

fn run(mut job: Job, quiet: bool) -> Result<()> {
    let model = crate::cli::import_model(&job.model)?;
    let trc = MarkerData::from_file(&job.markers)?;
    let coordinates = job
        .coordinate_file
        .as_deref()
        .map(Storage::from_file)
        .transpose()?;
    // without a setup: every model marker the trial has, weight 1 (OpenSim's GUI default)
    let tasks = job.tasks.take().unwrap_or_else(|| {
        let (seen, unseen): (Vec<&str>, Vec<&str>) = model
            .description()
            .markers
            .iter()
            .map(|m| m.name.as_str())
            .partition(|n| trc.marker_index(n).is_some());
        if !unseen.is_empty() {
            say(format!(
                "ik: {} model markers are not in {} and are not tracked: {}",
                unseen.len(),
                job.markers.display(),
                unseen.join(", ")
            ));
        }
        IkTaskSet::uniform(seen)
    });
    let problem = IkProblem::new(&model, &trc, &tasks, coordinates.as_ref())?;
    let bar = progress(quiet, "inverse kin.");
    let solution = musculoskeletal::ik::solve(&model, &problem, &job.options, &|f| {
        bar.set_position((f * 1000.0) as u64)
    });
    bar.finish_and_clear();
    let solution = solution?;
    let mut inputs: Vec<&Path> = vec![&job.model, &job.markers];
    inputs.extend(job.setup.as_deref());
    inputs.extend(job.coordinate_file.as_deref());
    for file in std::iter::once(&job.out).chain(job.marker_errors.iter()) {
        if let Some(dir) = file.parent().filter(|d| !d.as_os_str().is_empty()) {
            ensure_dir(dir)?;
        }
    }
    if let Some(path) = &job.marker_errors {
        solution
            .marker_errors()?
            .write_sto_protecting(path, &inputs)?;
    }
    solution
        .coordinates
        .write_sto_protecting(&job.out, &inputs)?;
    report(&solution, problem.nmarker(), &job);
    Ok(())
}

/// The summary lines: frames, marker errors, dropped markers, skipped frames.
fn report(s: &IkSolution, nmarker: usize, job: &Job) {
    let f = &s.frames;
    let (t0, t1) = (f[0].time, f[f.len() - 1].time);
    let mean_rms = f.iter().map(|e| e.rms).sum::<f64>() / f.len() as f64;
    let worst_rms = f
        .iter()
        .max_by(|a, b| a.rms.total_cmp(&b.rms))
        .unwrap_or(&f[0]);
    let worst = f
        .iter()
        .max_by(|a, b| a.max.total_cmp(&b.max))
        .unwrap_or(&f[0]);
    say(format!(
        "ik: {} frames ({t0} .. {t1} s), {nmarker} markers → {}; marker RMS mean {:.2} mm, \
         worst {:.2} mm at t = {} s; largest error {:.2} mm ({}, t = {} s)",
        f.len(),
        job.out.display(),
        mean_rms * 1e3,
        worst_rms.rms * 1e3,
        worst_rms.time,
        worst.max * 1e3,
        worst.worst_marker.as_deref().unwrap_or("-"),
        worst.time,
    ));
    if let Some(p) = &job.marker_errors {
        say(format!("ik: marker errors → {}", p.display()));
    }
    if let Some(m) = s.missing.first() {
        say(format!(
            "ik: {} marker positions missing in {} were dropped for their frames (first: `{}` \
             in frame {}, t = {} s)",
            s.missing.len(),
            job.markers.display(),
            m.marker,
            m.frame_number,
            m.time
        ));
    }
    for k in &s.skipped {
        say(format!(
            "ik: skipped frame {} (t = {} s) of {}: {}",
            k.frame_number,
            k.time,
            job.markers.display(),
            k.reason
        ));
    }
    if !s.unobserved.is_empty() {
        say(format!(
            "ik: warning: no marker or task moves {} (held at the initial value)",
            s.unobserved.join(", ")
        ));
    }
}
