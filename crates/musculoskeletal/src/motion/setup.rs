//! OpenSim tool setup files: `InverseDynamicsTool` and `AnalyzeTool` with a
//! `StaticOptimization` analysis. Relative paths resolve against the setup file's directory,
//! because OpenSim runs a tool from there.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::error::Result;
use super::xml::{self, Ctx, child};

/// An `InverseDynamicsTool` setup.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct InverseDynamicsSetup {
    /// Tool name (the `name` attribute).
    pub name: String,
    /// `model_file`, resolved.
    pub model_file: Option<PathBuf>,
    /// `coordinates_file` (a `.mot` or `.sto`), resolved.
    pub coordinates_file: Option<PathBuf>,
    /// `external_loads_file`, resolved.
    pub external_loads_file: Option<PathBuf>,
    /// `time_range` (s); OpenSim's default is (−∞, ∞).
    pub time_range: (f64, f64),
    /// `lowpass_cutoff_frequency_for_coordinates` (Hz); `None` when negative (no filtering, the
    /// default −1).
    pub lowpass_cutoff_frequency: Option<f64>,
    /// `forces_to_exclude`: force names or groups (`muscles`, `actuators`, `All`).
    pub forces_to_exclude: Vec<String>,
    /// `results_directory`, resolved (default: the setup file's directory).
    pub results_directory: PathBuf,
    /// `results_directory`/`output_gen_force_file` (default `inverse_dynamics.sto`).
    pub output_gen_force_file: PathBuf,
    /// `joints_to_report_body_forces`.
    pub joints_to_report_body_forces: Vec<String>,
    /// `results_directory`/`output_body_forces_file`, if given.
    pub output_body_forces_file: Option<PathBuf>,
    /// The setup file read.
    pub source: PathBuf,
}

/// The `StaticOptimization` analysis of an `AnalyzeTool` setup, with OpenSim's defaults for
/// absent properties.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StaticOptimizationSettings {
    /// Analysis name.
    pub name: String,
    /// `on` (default true).
    pub on: bool,
    /// `start_time` (s), if given.
    pub start_time: Option<f64>,
    /// `end_time` (s), if given.
    pub end_time: Option<f64>,
    /// `step_interval`: every how many frames a result is recorded (default 1).
    pub step_interval: u32,
    /// `in_degrees` (default true): output angles in degrees.
    pub in_degrees: bool,
    /// `use_model_force_set` (default true).
    pub use_model_force_set: bool,
    /// `activation_exponent` p in Σ|aᵢ|ᵖ (default 2).
    pub activation_exponent: f64,
    /// `use_muscle_physiology` (default true): force–length–velocity scaling of each muscle's
    /// optimal force.
    pub use_muscle_physiology: bool,
    /// `optimizer_convergence_criterion` (default 1e-4).
    pub optimizer_convergence_criterion: f64,
    /// `optimizer_max_iterations` (default 100).
    pub optimizer_max_iterations: u32,
}

/// An `AnalyzeTool` setup (the StaticOptimization tool setups of OpenSim's examples).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AnalyzeSetup {
    /// Tool name.
    pub name: String,
    /// `model_file`, resolved.
    pub model_file: Option<PathBuf>,
    /// `replace_force_set` (default false): the force set files replace the model's forces
    /// instead of being appended.
    pub replace_force_set: bool,
    /// `force_set_files`, resolved.
    pub force_set_files: Vec<PathBuf>,
    /// `results_directory`, resolved.
    pub results_directory: PathBuf,
    /// `output_precision` (digits), if given.
    pub output_precision: Option<u32>,
    /// `initial_time` (s), if given.
    pub initial_time: Option<f64>,
    /// `final_time` (s), if given.
    pub final_time: Option<f64>,
    /// `external_loads_file`, resolved.
    pub external_loads_file: Option<PathBuf>,
    /// `states_file`, resolved.
    pub states_file: Option<PathBuf>,
    /// `coordinates_file`, resolved.
    pub coordinates_file: Option<PathBuf>,
    /// `speeds_file`, resolved.
    pub speeds_file: Option<PathBuf>,
    /// `lowpass_cutoff_frequency_for_coordinates` (Hz); `None` when negative.
    pub lowpass_cutoff_frequency: Option<f64>,
    /// The `StaticOptimization` analysis, if the AnalysisSet has one.
    pub static_optimization: Option<StaticOptimizationSettings>,
    /// Class names of the other analyses in the AnalysisSet (not interpreted).
    pub other_analyses: Vec<String>,
    /// The setup file read.
    pub source: PathBuf,
}

fn words(cx: &Ctx, node: roxmltree::Node, tag: &str) -> Vec<String> {
    cx.text(node, tag)
        .map(|s| s.split_whitespace().map(str::to_string).collect())
        .unwrap_or_default()
}

fn cutoff(cx: &Ctx, node: roxmltree::Node) -> Result<Option<f64>> {
    let c = cx.f64_opt(node, "lowpass_cutoff_frequency_for_coordinates")?;
    if let (Some(v), Some(n)) = (c, child(node, "lowpass_cutoff_frequency_for_coordinates"))
        && v.is_infinite()
    {
        return Err(cx.err(n, format!("cutoff {v} Hz is not finite")));
    }
    Ok(c.filter(|v| *v >= 0.0))
}

fn count(cx: &Ctx, node: roxmltree::Node, tag: &str) -> Result<Option<u32>> {
    match cx.i64_opt(node, tag)? {
        None => Ok(None),
        Some(v) => u32::try_from(v).map(Some).map_err(|_| {
            let c = child(node, tag).unwrap_or(node);
            cx.err(c, format!("{v} is not a non-negative count"))
        }),
    }
}

impl InverseDynamicsSetup {
    /// Reads an `InverseDynamicsTool` setup file.
    ///
    /// # Errors
    /// [`super::MotionError::Io`], [`super::MotionError::Xml`], [`super::MotionError::Element`]
    /// (no `<InverseDynamicsTool>`, a malformed number, a time range that is not two ordered
    /// numbers).
    pub fn from_file(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let text = xml::read(path)?;
        Self::parse(&text, path)
    }

    /// Parses setup XML text; relative paths resolve against the directory of `path`.
    ///
    /// # Errors
    /// As [`InverseDynamicsSetup::from_file`].
    pub fn parse(text: &str, path: &Path) -> Result<Self> {
        let doc = xml::parse(path, text)?;
        let cx = Ctx { path, doc: &doc };
        let dir = xml::dir_of(path);
        let tool = cx.top("InverseDynamicsTool")?;
        let time_range = match cx.f64_list(tool, "time_range")? {
            None => (f64::NEG_INFINITY, f64::INFINITY),
            Some(v) if v.is_empty() => (f64::NEG_INFINITY, f64::INFINITY),
            Some(v) if v.len() == 2 && v[0] <= v[1] => (v[0], v[1]),
            Some(v) => {
                let n = child(tool, "time_range").unwrap_or(tool);
                return Err(cx.err(n, format!("expected two ordered times, found {v:?}")));
            }
        };
        let results_directory = cx
            .path(tool, "results_directory", &dir)
            .unwrap_or(dir.clone());
        let out = |tag: &str| cx.text(tool, tag).map(|s| results_directory.join(s));
        Ok(InverseDynamicsSetup {
            name: tool.attribute("name").unwrap_or("").to_string(),
            model_file: cx.path(tool, "model_file", &dir),
            coordinates_file: cx.path(tool, "coordinates_file", &dir),
            external_loads_file: cx.path(tool, "external_loads_file", &dir),
            time_range,
            lowpass_cutoff_frequency: cutoff(&cx, tool)?,
            forces_to_exclude: words(&cx, tool, "forces_to_exclude"),
            output_gen_force_file: out("output_gen_force_file")
                .unwrap_or_else(|| results_directory.join("inverse_dynamics.sto")),
            joints_to_report_body_forces: words(&cx, tool, "joints_to_report_body_forces"),
            output_body_forces_file: out("output_body_forces_file"),
            results_directory,
            source: path.to_path_buf(),
        })
    }
}

impl AnalyzeSetup {
    /// Reads an `AnalyzeTool` setup file.
    ///
    /// # Errors
    /// As [`InverseDynamicsSetup::from_file`], for `<AnalyzeTool>`.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let text = xml::read(path)?;
        Self::parse(&text, path)
    }

    /// Parses setup XML text; relative paths resolve against the directory of `path`.
    ///
    /// # Errors
    /// As [`AnalyzeSetup::from_file`].
    pub fn parse(text: &str, path: &Path) -> Result<Self> {
        let doc = xml::parse(path, text)?;
        let cx = Ctx { path, doc: &doc };
        let dir = xml::dir_of(path);
        let tool = cx.top("AnalyzeTool")?;
        let mut static_optimization = None;
        let mut other_analyses = Vec::new();
        if let Some(objects) = child(tool, "AnalysisSet").and_then(|s| child(s, "objects")) {
            for a in objects.children().filter(|c| c.is_element()) {
                if a.tag_name().name() != "StaticOptimization" {
                    other_analyses.push(a.tag_name().name().to_string());
                    continue;
                }
                static_optimization = Some(StaticOptimizationSettings {
                    name: a
                        .attribute("name")
                        .unwrap_or("StaticOptimization")
                        .to_string(),
                    on: cx.bool_opt(a, "on")?.unwrap_or(true),
                    start_time: cx.f64_opt(a, "start_time")?,
                    end_time: cx.f64_opt(a, "end_time")?,
                    step_interval: count(&cx, a, "step_interval")?.unwrap_or(1),
                    in_degrees: cx.bool_opt(a, "in_degrees")?.unwrap_or(true),
                    use_model_force_set: cx.bool_opt(a, "use_model_force_set")?.unwrap_or(true),
                    activation_exponent: cx.f64_opt(a, "activation_exponent")?.unwrap_or(2.0),
                    use_muscle_physiology: cx.bool_opt(a, "use_muscle_physiology")?.unwrap_or(true),
                    optimizer_convergence_criterion: cx
                        .f64_opt(a, "optimizer_convergence_criterion")?
                        .unwrap_or(1e-4),
                    optimizer_max_iterations: count(&cx, a, "optimizer_max_iterations")?
                        .unwrap_or(100),
                });
            }
        }
        Ok(AnalyzeSetup {
            name: tool.attribute("name").unwrap_or("").to_string(),
            model_file: cx.path(tool, "model_file", &dir),
            replace_force_set: cx.bool_opt(tool, "replace_force_set")?.unwrap_or(false),
            force_set_files: words(&cx, tool, "force_set_files")
                .into_iter()
                .map(|f| dir.join(f))
                .collect(),
            results_directory: cx
                .path(tool, "results_directory", &dir)
                .unwrap_or(dir.clone()),
            output_precision: count(&cx, tool, "output_precision")?,
            initial_time: cx.f64_opt(tool, "initial_time")?,
            final_time: cx.f64_opt(tool, "final_time")?,
            external_loads_file: cx.path(tool, "external_loads_file", &dir),
            states_file: cx.path(tool, "states_file", &dir),
            coordinates_file: cx.path(tool, "coordinates_file", &dir),
            speeds_file: cx.path(tool, "speeds_file", &dir),
            lowpass_cutoff_frequency: cutoff(&cx, tool)?,
            static_optimization,
            other_analyses,
            source: path.to_path_buf(),
        })
    }
}
