//! `sinew so`: OpenSim static optimisation from flags or an AnalyzeTool setup file.

use std::path::{Path, PathBuf};

use musculoskeletal::motion::{AnalyzeSetup, Storage};
use musculoskeletal::static_optimization::{
    BadFrame, StaticOptimization, StaticOptimizationOptions, static_optimization,
};

use crate::cli::{ensure_dir, progress, say};
use crate::error::{AppError, Result};

/// What `sinew so` runs on.
#[derive(Debug, Clone)]
pub struct SoInputs {
    /// The `.osim` model.
    pub model: PathBuf,
    /// Coordinates (`.mot`/`.sto`).
    pub coordinates: PathBuf,
    /// External loads (`ExternalLoads` XML).
    pub external_loads: Option<PathBuf>,
    /// `ForceSet` files with reserve/residual actuators, appended to the model's.
    pub actuators: Vec<PathBuf>,
    /// Output directory.
    pub out: PathBuf,
    /// Prefix of the output files (`<name>_StaticOptimization_activation.sto`).
    pub name: String,
    /// Solver options (exponent, filtering, time range, step interval, bad frames).
    pub options: StaticOptimizationOptions,
}

impl SoInputs {
    /// Inputs from an OpenSim `AnalyzeTool` setup with a `StaticOptimization` analysis;
    /// paths are relative to the setup file, as OpenSim resolves them.
    ///
    /// # Errors
    /// An unreadable or malformed setup; a setup without model, coordinates or a
    /// StaticOptimization analysis, or with options this tool does not implement
    /// (`states_file`, `speeds_file`, `replace_force_set`, `use_model_force_set = false`).
    pub fn from_setup(setup: &Path, on_bad_frame: BadFrame) -> Result<SoInputs> {
        let s = AnalyzeSetup::from_file(setup)?;
        let fail = |m: String| AppError::Usage(format!("{}: {m}", setup.display()));
        let so = s
            .static_optimization
            .as_ref()
            .ok_or_else(|| fail("the AnalysisSet has no StaticOptimization".into()))?;
        if s.states_file.is_some() || s.speeds_file.is_some() {
            return Err(fail(
                "states_file / speeds_file are not supported; give coordinates_file".into(),
            ));
        }
        if s.replace_force_set {
            return Err(fail("replace_force_set = true is not supported".into()));
        }
        if !so.use_model_force_set {
            return Err(fail("use_model_force_set = false is not supported".into()));
        }
        let range = match (s.initial_time, s.final_time) {
            (None, None) => None,
            (a, b) => Some((a.unwrap_or(f64::NEG_INFINITY), b.unwrap_or(f64::INFINITY))),
        };
        Ok(SoInputs {
            model: s
                .model_file
                .clone()
                .ok_or_else(|| fail("no model_file".into()))?,
            coordinates: s
                .coordinates_file
                .clone()
                .ok_or_else(|| fail("no coordinates_file".into()))?,
            external_loads: s.external_loads_file.clone(),
            actuators: s.force_set_files.clone(),
            out: s.results_directory.clone(),
            name: s.name.clone(),
            options: StaticOptimizationOptions {
                activation_exponent: so.activation_exponent,
                use_muscle_physiology: so.use_muscle_physiology,
                lowpass_cutoff: s.lowpass_cutoff_frequency,
                time_range: range,
                step_interval: so.step_interval.max(1) as usize,
                on_bad_frame,
                ..StaticOptimizationOptions::default()
            },
        })
    }
}

/// Runs static optimisation and writes `<out>/<name>_StaticOptimization_{activation,force}.sto`.
///
/// # Errors
/// Unreadable inputs; unknown bodies or coordinates of actuators; an unsolvable frame with
/// [`BadFrame::Fail`]; an output path that is one of the inputs.
pub fn so(inputs: &SoInputs, quiet: bool) -> Result<StaticOptimization> {
    let model = crate::cli::import_model(&inputs.model)?;
    let motion = Storage::from_file(&inputs.coordinates)?;
    let mut actuators = model.description().actuators.clone();
    for file in &inputs.actuators {
        let (found, other) = musculoskeletal::osim::read_force_set(file)?;
        if !other.is_empty() {
            return Err(AppError::Usage(format!(
                "{}: only actuators are read from force-set files; found {}",
                file.display(),
                other.join(", ")
            )));
        }
        // name the file for a reference the model lacks (the solver only knows the actuator)
        for a in &found {
            let unknown = match (&a.coordinate, &a.body) {
                (Some(c), _) if model.coordinate_index(c).is_none() => Some(("coordinate", c)),
                (_, Some(b)) if model.body_index(b).is_none() => Some(("body", b)),
                _ => None,
            };
            if let Some((kind, name)) = unknown {
                return Err(AppError::Usage(format!(
                    "{}: {} `{}`: unknown {kind} `{name}` (not in model `{}`)",
                    file.display(),
                    a.class,
                    a.name,
                    model.description().name
                )));
            }
        }
        actuators.extend(found);
    }
    let loads = crate::loads::LoadSource::new(&model, inputs.external_loads.as_deref())?;
    let bar = progress(quiet, "static opt.");
    let result = static_optimization(
        &model,
        &actuators,
        &motion,
        &|t, q| loads.at(&model, t, q),
        &inputs.options,
        &|f| bar.set_position((f * 1000.0) as u64),
    )?;
    bar.finish_and_clear();
    ensure_dir(&inputs.out)?;
    let mut read: Vec<&Path> = vec![&inputs.model, &inputs.coordinates];
    read.extend(inputs.external_loads.as_deref());
    read.extend(inputs.actuators.iter().map(PathBuf::as_path));
    for (table, kind) in [(&result.activation, "activation"), (&result.force, "force")] {
        let path = inputs
            .out
            .join(format!("{}_StaticOptimization_{kind}.sto", inputs.name));
        table.write_sto_protecting(path, &read)?;
    }
    say(format!(
        "so: {} frames × {} actuators ({} equations), max |Σ r F − τ| = {:.2e}, {} frames skipped → {}",
        result.activation.nrow(),
        result.activation.ncol(),
        result.equations.len(),
        result.max_torque_error,
        result.skipped.len(),
        inputs.out.display()
    ));
    for s in &result.skipped {
        say(format!("so: skipped t = {}: {}", s.time, s.reason));
    }
    Ok(result)
}
