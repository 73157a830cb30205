//! The `sinew` command line: argument parsing, progress bars and one-line errors.
#![allow(clippy::print_stdout, clippy::print_stderr)]

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};

use crate::error::{AppError, Result};
use musculoskeletal::tools::BadFrame;

/// Musculoskeletal biomechanics and rigid–flexible multibody dynamics.
#[derive(Debug, Parser)]
#[command(name = "sinew", version, about, propagate_version = true)]
pub struct Cli {
    /// Do not draw progress bars.
    #[arg(long, global = true)]
    pub quiet: bool,
    /// Refuse models with path points inside their own wrap obstacles (such wraps never
    /// engage; by default a warning, as OpenSim runs them).
    #[arg(long, global = true)]
    pub strict: bool,
    /// The command.
    #[command(subcommand)]
    pub command: Command,
}

/// Commands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Muscle lengths and moment arms over a motion (OpenSim MuscleAnalysis layout).
    Analyze {
        /// The `.osim` model.
        #[arg(long)]
        model: PathBuf,
        /// Coordinates (`.mot` or `.sto`).
        #[arg(long)]
        coordinates: PathBuf,
        /// Output directory (created).
        #[arg(long, default_value = "analyze")]
        out: PathBuf,
    },
    /// Inverse dynamics over a motion (OpenSim InverseDynamicsTool).
    Id {
        /// An OpenSim InverseDynamicsTool setup file, run as is (paths relative to it).
        #[arg(long, conflicts_with_all = ["model", "coordinates"])]
        setup: Option<PathBuf>,
        /// The `.osim` model.
        #[arg(long, required_unless_present = "setup")]
        model: Option<PathBuf>,
        /// Coordinates (`.mot` or `.sto`).
        #[arg(long, required_unless_present = "setup")]
        coordinates: Option<PathBuf>,
        /// External loads (`ExternalLoads` XML).
        #[arg(long)]
        external_loads: Option<PathBuf>,
        /// Low-pass cut-off for the coordinates (Hz); none by default.
        #[arg(long)]
        lowpass: Option<f64>,
        /// First and last time (s) of the frames to solve; default: the whole motion.
        #[arg(long, num_args = 2, value_names = ["START", "END"])]
        time_range: Option<Vec<f64>>,
        /// Output `.sto`.
        #[arg(long, default_value = "inverse_dynamics.sto")]
        out: PathBuf,
    },
    /// Static optimisation over a motion (OpenSim AnalyzeTool + StaticOptimization).
    So {
        /// An OpenSim AnalyzeTool setup with a StaticOptimization analysis, run as is (paths
        /// relative to it).
        #[arg(long, conflicts_with_all = ["model", "coordinates"])]
        setup: Option<PathBuf>,
        /// The `.osim` model.
        #[arg(long, required_unless_present = "setup")]
        model: Option<PathBuf>,
        /// Coordinates (`.mot` or `.sto`).
        #[arg(long, required_unless_present = "setup")]
        coordinates: Option<PathBuf>,
        /// External loads (`ExternalLoads` XML).
        #[arg(long)]
        external_loads: Option<PathBuf>,
        /// `ForceSet` file(s) of reserve/residual actuators, appended to the model's.
        #[arg(long)]
        actuators: Vec<PathBuf>,
        /// Low-pass cut-off for the coordinates (Hz); none by default.
        #[arg(long)]
        lowpass: Option<f64>,
        /// Activation exponent p of Σ aᵖ.
        #[arg(long, default_value_t = 2.0)]
        exponent: f64,
        /// First and last time (s) of the frames; default: the whole motion.
        #[arg(long, num_args = 2, value_names = ["START", "END"])]
        time_range: Option<Vec<f64>>,
        /// Solve every N-th row of the motion (OpenSim's step_interval).
        #[arg(long, default_value_t = 1)]
        step_interval: usize,
        /// Output directory; default: `so`, or the setup's `results_directory`.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Prefix of the output files; default: the setup's name, or the model file's stem.
        #[arg(long)]
        name: Option<String>,
        /// What to do with a frame that cannot be solved: `fail` or `skip`.
        #[arg(long, default_value = "fail")]
        on_bad_frame: BadFrame,
    },
    /// Wire tensions by inverse dynamics: contact QP on the root rows, then the relaxed LP with
    /// Hill bounds and group equalisation (study B's method).
    Tensions {
        /// The `.osim` model.
        #[arg(long)]
        model: PathBuf,
        /// Coordinates (`.mot` or `.sto`).
        #[arg(long)]
        coordinates: PathBuf,
        /// Measured external loads (`ExternalLoads` XML); the contact QP's estimate is then
        /// compared with them.
        #[arg(long)]
        external_loads: Option<PathBuf>,
        /// Contact points (TOML: `[[points]]` with `name`, `body`, `location`; optional `up`,
        /// `ground_height`, `threshold`, `friction`); default: the model's foot markers.
        #[arg(long)]
        contact: Option<PathBuf>,
        /// Equalisation groups: `model` (ObjectGroups), `strands`, `none`, or a TOML file of
        /// `[[group]]` tables with `name` and `members`.
        #[arg(long, default_value = "model")]
        groups: crate::tensions::GroupsArg,
        /// Low-pass cut-off for the coordinates (Hz); 0 for none.
        #[arg(long, default_value_t = 6.0)]
        lowpass: f64,
        /// First and last time (s) of the frames; default: the whole motion.
        #[arg(long, num_args = 2, value_names = ["START", "END"])]
        time_range: Option<Vec<f64>>,
        /// Solve every N-th frame.
        #[arg(long, default_value_t = 1)]
        step_interval: usize,
        /// Output directory.
        #[arg(long, default_value = "tensions")]
        out: PathBuf,
        /// What to do with a frame that cannot be solved: `fail` or `skip`.
        #[arg(long, default_value = "fail")]
        on_bad_frame: BadFrame,
    },
    /// Marker inverse kinematics (OpenSim InverseKinematicsTool).
    Ik {
        /// An OpenSim IK setup: alone, run as is; with --model/--markers, its tasks, accuracy,
        /// time range and coordinate file apply.
        #[arg(long)]
        setup: Option<PathBuf>,
        /// The `.osim` model.
        #[arg(long, required_unless_present = "setup")]
        model: Option<PathBuf>,
        /// Marker trajectories (`.trc`).
        #[arg(long, required_unless_present = "setup")]
        markers: Option<PathBuf>,
        /// Output coordinates (`.mot`, degrees).
        #[arg(long, default_value = "ik.mot")]
        out: PathBuf,
        /// Also write OpenSim's marker-error table here.
        #[arg(long)]
        marker_errors: Option<PathBuf>,
        /// First and last time (s) of the frames; default: the whole trial.
        #[arg(long, num_args = 2, value_names = ["START", "END"])]
        time_range: Option<Vec<f64>>,
        /// What to do with a frame that cannot be solved: `fail` or `skip`.
        #[arg(long, default_value = "fail")]
        on_bad_frame: BadFrame,
    },
    /// Study B: the whole-body neuromuscular network on the bundled data (full-body model,
    /// walk3d kinematics, tensions, contact validation, SO and EMG, ICA, ramus network).
    Neuromuscular {
        /// Output directory.
        #[arg(long, default_value = "neuromuscular")]
        out: PathBuf,
    },
    /// Study C: the wheeled-suspension mobile rigid–flexible manipulator, four configurations.
    Manipulator {
        /// Configuration TOML file(s); default: the four bundled ones (SFLM, SFLJM, PRM, PFLJM).
        #[arg(long)]
        config: Vec<PathBuf>,
        /// Output directory.
        #[arg(long, default_value = "manipulator")]
        out: PathBuf,
    },
    /// Study A: the extraocular muscles and the eyeball on SO(3) (UPAT eye model).
    Eye {
        /// Eye model: an OpenSim `.osim` file or `EyeModel` JSON (default: the bundled UPAT v4 `.osim`).
        #[arg(long)]
        model: Option<PathBuf>,
        /// Output directory.
        #[arg(long, default_value = "eye")]
        out: PathBuf,
    },
    /// Runs every study on the bundled data and writes `DIR/index.html`.
    Reproduce {
        /// Output directory.
        #[arg(long, default_value = "reproduce")]
        out: PathBuf,
    },
}

/// Runs the program; errors become one line on stderr and exit code 1.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(&cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            // one line: multi-line messages (TOML's source snippets) are joined
            let text = e.to_string();
            let line: Vec<&str> = text
                .lines()
                .map(str::trim)
                .filter(|l| !l.trim_matches(['|', '^', ' ']).is_empty())
                .collect();
            eprintln!("sinew: error: {}", line.join(" "));
            ExitCode::FAILURE
        }
    }
}

/// A progress bar on stderr (hidden with `--quiet` or when stderr is not a terminal).
pub(crate) fn progress(quiet: bool, label: &str) -> ProgressBar {
    let bar = if quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(1000)
    };
    bar.set_style(
        ProgressStyle::with_template("{msg:>14} [{bar:40}] {percent:>3}% {elapsed_precise}")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    bar.set_message(label.to_string());
    bar
}

/// `--strict`, for [`import_model`].
static STRICT: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Imports an `.osim` model for a command: path points inside their own wrap obstacles are an
/// error with `--strict` and otherwise one warning line on stderr naming the file and points.
pub(crate) fn import_model(path: &Path) -> Result<musculoskeletal::Model> {
    let model = musculoskeletal::Model::import(path)?;
    if STRICT.load(std::sync::atomic::Ordering::Relaxed) {
        model.refuse_points_inside_wraps().map_err(|e| {
            musculoskeletal::MusculoskeletalError::InFile {
                path: path.to_path_buf(),
                source: Box::new(e),
            }
        })?;
    }
    let inside = model.points_inside_wrap_obstacles();
    if !inside.is_empty() {
        let list: Vec<String> = inside.iter().map(ToString::to_string).collect();
        eprintln!(
            "sinew: warning: {}: {} path point(s) inside their own wrap obstacles, so those wraps never engage (as in OpenSim; --strict refuses): {}",
            path.display(),
            inside.len(),
            list.join("; ")
        );
    }
    Ok(model)
}

fn run(cli: &Cli) -> Result<()> {
    STRICT.store(cli.strict, std::sync::atomic::Ordering::Relaxed);
    match &cli.command {
        Command::Eye { model, out } => {
            crate::studies::eye(model.clone(), out, cli.quiet).map(|_| ())
        }
        Command::Reproduce { out } => crate::studies::reproduce(out, cli.quiet),
        Command::So {
            setup,
            model,
            coordinates,
            external_loads,
            actuators,
            lowpass,
            exponent,
            time_range,
            step_interval,
            out,
            name,
            on_bad_frame,
        } => {
            let inputs = match setup {
                Some(s) => {
                    let mut inputs = crate::so::SoInputs::from_setup(s, *on_bad_frame)?;
                    if let Some(o) = out {
                        inputs.out = o.clone();
                    }
                    if let Some(n) = name {
                        inputs.name = n.clone();
                    }
                    inputs
                }
                None => {
                    let (Some(m), Some(c)) = (model, coordinates) else {
                        return Err(AppError::Usage(
                            "--model and --coordinates are required without --setup".into(),
                        ));
                    };
                    let default_name = m
                        .file_stem()
                        .map_or_else(|| "sinew".into(), |s| s.to_string_lossy().into_owned());
                    crate::so::SoInputs {
                        model: m.clone(),
                        coordinates: c.clone(),
                        external_loads: external_loads.clone(),
                        actuators: actuators.clone(),
                        out: out.clone().unwrap_or_else(|| PathBuf::from("so")),
                        name: name.clone().unwrap_or(default_name),
                        options: musculoskeletal::static_optimization::StaticOptimizationOptions {
                            activation_exponent: *exponent,
                            lowpass_cutoff: lowpass.filter(|c| *c > 0.0),
                            time_range: time_range.as_ref().map(|r| (r[0], r[1])),
                            step_interval: *step_interval,
                            on_bad_frame: *on_bad_frame,
                            ..Default::default()
                        },
                    }
                }
            };
            crate::so::so(&inputs, cli.quiet).map(|_| ())
        }
        Command::Ik {
            setup,
            model,
            markers,
            out,
            marker_errors,
            time_range,
            on_bad_frame,
        } => match (model, markers, setup) {
            (Some(m), Some(k), s) => crate::ik::ik_with(
                &crate::ik::IkArgs {
                    model: m,
                    markers: k,
                    setup: s.as_deref(),
                    out,
                    time_range: time_range.as_ref().map(|r| (r[0], r[1])),
                    marker_errors: marker_errors.as_deref(),
                    on_bad_frame: *on_bad_frame,
                },
                cli.quiet,
            ),
            (None, None, Some(s)) => crate::ik::ik_setup(s, *on_bad_frame, cli.quiet),
            _ => Err(AppError::Usage(
                "--model and --markers go together (or --setup alone)".into(),
            )),
        },
        Command::Tensions {
            model,
            coordinates,
            external_loads,
            contact,
            groups,
            lowpass,
            time_range,
            step_interval,
            out,
            on_bad_frame,
        } => {
            let mut inputs = crate::tensions::TensionInputs::new(
                model.clone(),
                coordinates.clone(),
                out.clone(),
            );
            inputs.external_loads = external_loads.clone();
            inputs.contact = contact.clone();
            inputs.groups = groups.clone();
            inputs.options.lowpass_cutoff = Some(*lowpass).filter(|c| *c > 0.0);
            inputs.options.time_range = time_range.as_ref().map(|r| (r[0], r[1]));
            inputs.options.step_interval = *step_interval;
            inputs.options.on_bad_frame = *on_bad_frame;
            crate::tensions::tensions(&inputs, cli.quiet).map(|_| ())
        }
        Command::Neuromuscular { out } => {
            let r = crate::neuromuscular::study::run(out, cli.quiet)?;
            let page = crate::report::html_page(
                "Sinew: study B",
                &[crate::neuromuscular::study::report_section(&r)?],
            );
            crate::report::write_file(&out.join("index.html"), page)?;
            say(format!(
                "neuromuscular: report in {}",
                out.join("index.html").display()
            ));
            Ok(())
        }
        Command::Manipulator { config, out } => {
            crate::manipulator::run(config, out, cli.quiet).map(|_| ())
        }
        Command::Analyze {
            model,
            coordinates,
            out,
        } => crate::tools::analyze(model, coordinates, out, cli.quiet),
        Command::Id {
            setup,
            model,
            coordinates,
            external_loads,
            lowpass,
            time_range,
            out,
        } => match setup {
            Some(s) => crate::tools::id_setup(s, cli.quiet),
            None => {
                let (Some(m), Some(c)) = (model, coordinates) else {
                    return Err(AppError::Usage(
                        "--model and --coordinates are required without --setup".into(),
                    ));
                };
                let range = time_range.as_ref().map(|r| (r[0], r[1]));
                crate::tools::id(
                    m,
                    c,
                    external_loads.as_deref(),
                    *lowpass,
                    range,
                    out,
                    cli.quiet,
                )
            }
        },
    }
}

/// Prints one summary line on stdout (the CLI's only stdout output besides reports).
pub(crate) fn say(line: impl AsRef<str>) {
    println!("{}", line.as_ref());
}

/// Creates `dir` (and parents), naming it on failure.
pub(crate) fn ensure_dir(dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|source| AppError::Io {
        path: dir.to_path_buf(),
        source,
    })
}
