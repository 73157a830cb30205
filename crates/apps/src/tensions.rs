//! `sinew tensions`: wire tensions by inverse dynamics, the contact QP on the root rows and the
//! relaxed tension LP (study B's method), written as OpenSim `.sto` tables.

use std::path::{Path, PathBuf};

use musculoskeletal::Model;
use musculoskeletal::motion::Storage;
use musculoskeletal::tensions::{
    ContactSetup, GroupSource, TensionAnalysis, TensionOptions, strand_groups, tension_analysis,
};
use musculoskeletal::tools::CoordinateMap;
use serde::Deserialize;

use crate::cli::{ensure_dir, progress, say};
use crate::error::{AppError, Result};

/// Where the equalisation groups come from (`--groups`).
#[derive(Debug, Clone, PartialEq)]
pub enum GroupsArg {
    /// The model's ObjectGroups (default).
    Model,
    /// Wires of one muscle split into strands (same name without digits).
    Strands,
    /// No equalisation.
    None,
    /// A TOML file: `[[group]]` tables with `name` and `members`.
    File(PathBuf),
}

impl std::str::FromStr for GroupsArg {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, Self::Err> {
        Ok(match s {
            "model" => GroupsArg::Model,
            "strands" => GroupsArg::Strands,
            "none" => GroupsArg::None,
            path => GroupsArg::File(PathBuf::from(path)),
        })
    }
}

/// A groups file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct GroupsFile {
    group: Vec<GroupEntry>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct GroupEntry {
    name: String,
    members: Vec<String>,
}

/// Parses a groups file (`[[group]]` tables with `name` and `members`) and checks every member
/// against `model`, naming `file` and the group on error: (group name, member names).
///
/// # Errors
/// [`AppError::Usage`] for malformed TOML (with its position) or an unknown muscle.
pub fn parse_groups(file: &Path, text: &str, model: &Model) -> Result<Vec<(String, Vec<String>)>> {
    let groups = parse_toml::<GroupsFile>(file, text)?.group;
    // name the file for a member the model lacks (the analysis only knows the group)
    for g in &groups {
        if let Some(m) = g.members.iter().find(|m| model.muscle_index(m).is_none()) {
            return Err(AppError::Usage(format!(
                "{}: group `{}`: unknown muscle `{m}` (not in model `{}`)",
                file.display(),
                g.name,
                model.description().name
            )));
        }
    }
    Ok(groups.into_iter().map(|g| (g.name, g.members)).collect())
}

fn read_toml<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T> {
    let text = std::fs::read_to_string(path).map_err(|source| AppError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    parse_toml(path, &text)
}

/// TOML `text` of `file` as a `T`, the error naming the file.
fn parse_toml<T: serde::de::DeserializeOwned>(file: &Path, text: &str) -> Result<T> {
    toml::from_str(text).map_err(|e| AppError::Usage(format!("{}: {e}", file.display())))
}

/// What `sinew tensions` runs on.
#[derive(Debug, Clone)]
pub struct TensionInputs {
    /// The `.osim` model.
    pub model: PathBuf,
    /// Coordinates (`.mot`/`.sto`).
    pub coordinates: PathBuf,
    /// Measured external loads (`ExternalLoads` XML); without them the contact QP supplies
    /// the ground forces.
    pub external_loads: Option<PathBuf>,
    /// Contact points (TOML in [`ContactSetup`]'s layout); default: the model's foot markers.
    pub contact: Option<PathBuf>,
    /// Equalisation groups.
    pub groups: GroupsArg,
    /// Output directory.
    pub out: PathBuf,
    /// Options (filtering, range, weights, bad frames).
    pub options: TensionOptions,
}

impl TensionInputs {
    /// Inputs with the default options.
    pub fn new(model: PathBuf, coordinates: PathBuf, out: PathBuf) -> TensionInputs {
        TensionInputs {
            model,
            coordinates,
            external_loads: None,
            contact: None,
            groups: GroupsArg::Model,
            out,
            options: TensionOptions::default(),
        }
    }
}

/// Runs the tension analysis on a model already loaded (the study pipeline calls this).
///
/// # Errors
/// As [`tension_analysis`]; an unreadable contact or groups file.
pub fn analyse(
    model: &Model,
    motion: &Storage,
    inputs: &TensionInputs,
    quiet: bool,
) -> Result<TensionAnalysis> {
    let mut options = inputs.options.clone();
    if let Some(c) = &inputs.contact {
        options.contact = Some(read_toml::<ContactSetup>(c)?);
    }
    options.groups = match &inputs.groups {
        GroupsArg::Model => GroupSource::ObjectGroups,
        GroupsArg::Strands => GroupSource::Named(strand_groups(model)),
        GroupsArg::None => GroupSource::None,
        GroupsArg::File(f) => {
            let text = std::fs::read_to_string(f).map_err(|source| AppError::Io {
                path: f.clone(),
                source,
            })?;
            GroupSource::Named(parse_groups(f, &text, model)?)
        }
    };
    let loads = crate::loads::LoadSource::new(model, inputs.external_loads.as_deref())?;
    if let (None, Some((l0, l1)), [m0, .., m1]) =
        (options.time_range, loads.time_span(), motion.time())
    {
        // frames outside the measured loads would get extrapolated forces
        let (a, b) = (m0.max(l0), m1.min(l1));
        if a > *m0 || b < *m1 {
            say(format!(
                "tensions: frames limited to {a}–{b} s, where both the motion and the external loads have data"
            ));
        }
        options.time_range = Some((a, b));
    }
    let bar = progress(quiet, "tensions");
    let at = |t: f64, q: &[f64]| loads.at(model, t, q);
    let result = tension_analysis(
        model,
        motion,
        inputs.external_loads.is_some().then_some(&at as _),
        &options,
        &|f| bar.set_position((f * 1000.0) as u64),
    )?;
    bar.finish_and_clear();
    Ok(result)
}

/// Runs `sinew tensions` and writes `tensions.sto`, `tension_bounds.sto`, `residuals.sto`, `contact_forces.sto`
/// (with a floating root), `measured_ground_forces.sto` (with loads) and `summary.json` into
/// the output directory.
///
/// # Errors
/// As [`analyse`]; an output path that is one of the inputs.
pub fn tensions(inputs: &TensionInputs, quiet: bool) -> Result<TensionAnalysis> {
    let model = crate::cli::import_model(&inputs.model)?;
    let motion = Storage::from_file(&inputs.coordinates)?;
    let map = CoordinateMap::new(&model, &motion)?;
    if !map.missing.is_empty() {
        say(format!(
            "tensions: held at their default values (not in {}): {}",
            inputs.coordinates.display(),
            map.missing.join(", ")
        ));
    }
    if !map.unused.is_empty() {
        say(format!(
            "tensions: columns of {} that are not coordinates of the model (ignored): {}",
            inputs.coordinates.display(),
            map.unused.join(", ")
        ));
    }
    let result = analyse(&model, &motion, inputs, quiet)?;
    write(&result, inputs, &map)?;
    say(format!(
        "tensions: {} frames × {} wires ({} torque rows, {} groups), max torque slack {:.2e}, {} frames with slack, {} skipped → {}",
        result.tensions.nrow(),
        result.tensions.ncol(),
        result.equations.len(),
        result.groups.len(),
        result.max_slack,
        result.slack_frames.len(),
        result.skipped.len(),
        inputs.out.display()
    ));
    for c in &result.contact_check {
        say(format!(
            "tensions: foot {} axis {}: estimated − measured RMS {:.1} N, peak {:.1} N (peak measured {:.1} N), r = {:.3}",
            c.foot,
            ["x", "y", "z"][c.axis],
            c.rms_error,
            c.peak_error,
            c.peak_measured,
            c.correlation
        ));
    }
    for s in &result.skipped {
        say(format!("tensions: skipped t = {}: {}", s.time, s.reason));
    }
    Ok(result)
}

/// Writes the tables and the summary, never over an input.
fn write(result: &TensionAnalysis, inputs: &TensionInputs, map: &CoordinateMap) -> Result<()> {
    ensure_dir(&inputs.out)?;
    let mut read: Vec<&Path> = vec![&inputs.model, &inputs.coordinates];
    read.extend(inputs.external_loads.as_deref());
    read.extend(inputs.contact.as_deref());
    if let GroupsArg::File(f) = &inputs.groups {
        read.push(f);
    }
    result
        .tensions
        .write_sto_protecting(inputs.out.join("tensions.sto"), &read)?;
    result
        .bounds
        .write_sto_protecting(inputs.out.join("tension_bounds.sto"), &read)?;
    result
        .residuals
        .write_sto_protecting(inputs.out.join("residuals.sto"), &read)?;
    if let Some(c) = &result.contact {
        c.write_sto_protecting(inputs.out.join("contact_forces.sto"), &read)?;
    }
    if let Some(m) = &result.measured {
        m.write_sto_protecting(inputs.out.join("measured_ground_forces.sto"), &read)?;
    }
    let summary = serde_json::json!({
        "frames": result.tensions.nrow(),
        "wires": result.tensions.ncol(),
        "equations": result.equations,
        "root": result.root,
        "held_coordinates": map.missing,
        "unused_columns": map.unused,
        "groups": result.groups,
        "groups_skipped": result.groups_skipped,
        "max_torque_slack": result.max_slack,
        "slack_frames": result.slack_frames,
        "slack_tendons": result.slack_tendons,
        "overstretched": result.overstretched,
        "contact_check": result.contact_check,
        "skipped": result.skipped,
    });
    let text =
        serde_json::to_string_pretty(&summary).map_err(|e| AppError::Usage(e.to_string()))?;
    crate::report::write_file_protecting(&inputs.out.join("summary.json"), text, &read)?;
    Ok(())
}
