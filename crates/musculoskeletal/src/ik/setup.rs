//! The OpenSim `InverseKinematicsTool` setup file and its `IKTaskSet`, with OpenSim's defaults
//! for absent properties. Relative paths resolve against the setup file's directory, because
//! OpenSim runs the tool from there.

use std::path::{Path, PathBuf};

use roxmltree::Node;
use serde::{Deserialize, Serialize};

use crate::error::{MusculoskeletalError, Result};
use crate::motion::xml::dir_of;
use crate::xml::{self, Ctx, child, elements};

/// An `IKMarkerTask`: track the experimental marker of this name with this weight.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MarkerTask {
    /// Marker name (in the model and the `.trc`).
    pub name: String,
    /// `apply` (OpenSim default true).
    pub apply: bool,
    /// `weight` (OpenSim default 0).
    pub weight: f64,
    /// Line of the task in its file (0 when built in code), for error messages.
    pub line: u32,
}

/// Where an `IKCoordinateTask` takes its target value from (`value_type`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CoordinateTarget {
    /// `default_value`: the coordinate's `default_value` in the model.
    DefaultValue,
    /// `manual_value`: the task's `value` (rad or m, as OpenSim reads it).
    ManualValue(f64),
    /// `from_file`: the `coordinate_file` column of this name, splined (quintic GCV, as
    /// OpenSim) and evaluated at each frame time.
    FromFile,
}

/// An `IKCoordinateTask`: keep a coordinate near a target value with this weight.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CoordinateTask {
    /// Coordinate name.
    pub name: String,
    /// `apply` (OpenSim default true).
    pub apply: bool,
    /// `weight` (OpenSim default 0).
    pub weight: f64,
    /// The target.
    pub target: CoordinateTarget,
    /// Line of the task in its file (0 when built in code).
    pub line: u32,
}

/// An `IKTaskSet`: marker and coordinate tasks in file order.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct IkTaskSet {
    /// Marker tasks.
    pub markers: Vec<MarkerTask>,
    /// Coordinate tasks.
    pub coordinates: Vec<CoordinateTask>,
    /// The file the tasks were read from, if any (setup file or a separate task-set file).
    pub source: Option<PathBuf>,
}

/// An `InverseKinematicsTool` setup.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct InverseKinematicsSetup {
    /// Tool name (the `name` attribute; OpenSim names the marker-error file after it).
    pub name: String,
    /// `model_file`, resolved.
    pub model_file: Option<PathBuf>,
    /// `marker_file` (`.trc`), resolved.
    pub marker_file: Option<PathBuf>,
    /// `coordinate_file` (`.mot`/`.sto`) for `from_file` coordinate tasks, resolved.
    pub coordinate_file: Option<PathBuf>,
    /// `constraint_weight` (default ∞: constraints enforced exactly).
    pub constraint_weight: f64,
    /// `accuracy` (default 1e-5).
    pub accuracy: f64,
    /// `time_range` (s); default (−∞, ∞), clipped to the marker data.
    pub time_range: (f64, f64),
    /// `report_errors` (default true): write `<name>_ik_marker_errors.sto`.
    pub report_errors: bool,
    /// `report_marker_locations` (default false).
    pub report_marker_locations: bool,
    /// `output_motion_file`, resolved against the setup's directory (where OpenSim writes it).
    pub output_motion_file: Option<PathBuf>,
    /// `results_directory`, resolved (default: the setup file's directory).
    pub results_directory: PathBuf,
    /// The tasks.
    pub tasks: IkTaskSet,
    /// The setup file read.
    pub source: PathBuf,
}

/// Trimmed text of child `tag`; `None` when absent, empty, or OpenSim's `Unassigned`.
fn opt_text<'a>(cx: &Ctx<'a, '_>, node: Node<'a, '_>, tag: &str) -> Option<&'a str> {
    cx.text(node, tag)
        .filter(|s| !s.is_empty() && *s != "Unassigned")
}

/// A number that may be `Inf`/`Infinity` (OpenSim writes both), not NaN.
fn number(cx: &Ctx, node: Node, tag: &str) -> Result<Option<f64>> {
    let Some(c) = child(node, tag) else {
        return Ok(None);
    };
    let s = c.text().unwrap_or("").trim();
    if s.is_empty() || s == "Unassigned" {
        return Ok(None);
    }
    let v = match s.to_ascii_lowercase().as_str() {
        "inf" | "+inf" | "infinity" | "+infinity" => f64::INFINITY,
        "-inf" | "-infinity" => f64::NEG_INFINITY,
        _ => s
            .parse::<f64>()
            .map_err(|_| cx.err(c, format!("expected a number, found `{s}`")))?,
    };
    if v.is_nan() {
        return Err(cx.err(c, format!("`{s}` is not a number")));
    }
    Ok(Some(v))
}

fn boolean(cx: &Ctx, node: Node, tag: &str) -> Result<Option<bool>> {
    match child(node, tag).map(|c| (c, c.text().unwrap_or("").trim())) {
        None | Some((_, "")) => Ok(None),
        Some(_) => cx.bool_opt(node, tag),
    }
}

impl IkTaskSet {
    /// Every marker of `names` at weight 1, applied: OpenSim's default when a setup has no
    /// marker tasks (and the GUI's for a new setup).
    pub fn uniform<'a>(names: impl IntoIterator<Item = &'a str>) -> IkTaskSet {
        IkTaskSet {
            markers: names
                .into_iter()
                .map(|n| MarkerTask {
                    name: n.to_string(),
                    apply: true,
                    weight: 1.0,
                    line: 0,
                })
                .collect(),
            coordinates: Vec::new(),
            source: None,
        }
    }

    /// Reads the tasks of an `<IKTaskSet>` element (or of the file its `file` attribute names,
    /// resolved against `dir`).
    fn parse_node(cx: &Ctx, set: Node, dir: &Path) -> Result<IkTaskSet> {
        if let Some(file) = set.attribute("file").map(str::trim)
            && !file.is_empty()
            && file != "Unassigned"
        {
            return IkTaskSet::from_file(dir.join(file));
        }
        let mut out = IkTaskSet {
            source: Some(cx.path.to_path_buf()),
            ..IkTaskSet::default()
        };
        let Some(objects) = child(set, "objects") else {
            return Ok(out);
        };
        for task in elements(objects) {
            let name = task.attribute("name").unwrap_or("").trim().to_string();
            let line = cx.line(task);
            let apply = boolean(cx, task, "apply")?.unwrap_or(true);
            let weight = number(cx, task, "weight")?.unwrap_or(0.0);
            if !weight.is_finite() || weight < 0.0 {
                let w = child(task, "weight").unwrap_or(task);
                return Err(cx.err(w, format!("weight {weight} is not a finite number ≥ 0")));
            }
            if name.is_empty() {
                return Err(cx.err(task, "task without a name"));
            }
            match task.tag_name().name() {
                "IKMarkerTask" => out.markers.push(MarkerTask {
                    name,
                    apply,
                    weight,
                    line,
                }),
                "IKCoordinateTask" => {
                    let kind = opt_text(cx, task, "value_type").unwrap_or("default_value");
                    let target = match kind.to_ascii_lowercase().as_str() {
                        "default_value" => CoordinateTarget::DefaultValue,
                        "manual_value" => {
                            let v = number(cx, task, "value")?.unwrap_or(0.0);
                            if !v.is_finite() {
                                let n = child(task, "value").unwrap_or(task);
                                return Err(cx.err(n, format!("value {v} is not finite")));
                            }
                            CoordinateTarget::ManualValue(v)
                        }
                        "from_file" => CoordinateTarget::FromFile,
                        other => {
                            let n = child(task, "value_type").unwrap_or(task);
                            return Err(cx.err(
                                n,
                                format!(
                                    "unknown value_type `{other}` (default_value, manual_value \
                                     or from_file)"
                                ),
                            ));
                        }
                    };
                    out.coordinates.push(CoordinateTask {
                        name,
                        apply,
                        weight,
                        target,
                        line,
                    });
                }
                other => {
                    return Err(cx.err(
                        task,
                        format!("unknown task class `{other}` (IKMarkerTask or IKCoordinateTask)"),
                    ));
                }
            }
        }
        Ok(out)
    }

    /// Reads a stand-alone task-set file (`<OpenSimDocument><IKTaskSet>…` or `<IKTaskSet>…`).
    ///
    /// # Errors
    /// [`MusculoskeletalError::Io`], [`MusculoskeletalError::Xml`],
    /// [`MusculoskeletalError::Element`] (no `<IKTaskSet>`, a malformed number or value type,
    /// a task without a name).
    pub fn from_file(path: impl AsRef<Path>) -> Result<IkTaskSet> {
        let path = path.as_ref();
        let text = xml::read(path)?;
        let doc = xml::parse(path, &text)?;
        let cx = Ctx { path, doc: &doc };
        let set = top(&cx, "IKTaskSet")?;
        IkTaskSet::parse_node(&cx, set, &dir_of(path))
    }
}

/// The element `tag`: the root itself or a child of the `OpenSimDocument` root.
fn top<'a, 'i>(cx: &Ctx<'a, 'i>, tag: &str) -> Result<Node<'a, 'i>> {
    let root = cx.doc.root_element();
    if root.tag_name().name() == tag {
        return Ok(root);
    }
    child(root, tag).ok_or_else(|| {
        let found = elements(root).next().map_or_else(
            || root.tag_name().name().to_string(),
            |c| c.tag_name().name().to_string(),
        );
        cx.err(root, format!("no <{tag}> element (found <{found}>)"))
    })
}

impl InverseKinematicsSetup {
    /// Reads an `InverseKinematicsTool` setup file (OpenSim 3.x or 4.x).
    ///
    /// # Errors
    /// [`MusculoskeletalError::Io`], [`MusculoskeletalError::Xml`],
    /// [`MusculoskeletalError::Element`] (no `<InverseKinematicsTool>`, a malformed number,
    /// a time range that is not two ordered numbers, an accuracy ≤ 0, a bad task).
    pub fn from_file(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let text = xml::read(path)?;
        Self::parse(&text, path)
    }

    /// Parses setup XML text; relative paths resolve against the directory of `path`.
    ///
    /// # Errors
    /// As [`InverseKinematicsSetup::from_file`].
    pub fn parse(text: &str, path: &Path) -> Result<Self> {
        let doc = xml::parse(path, text)?;
        let cx = Ctx { path, doc: &doc };
        let dir = dir_of(path);
        let tool = top(&cx, "InverseKinematicsTool")?;
        let file = |tag: &str| opt_text(&cx, tool, tag).map(|s| dir.join(s));
        let time_range = match child(tool, "time_range") {
            None => (f64::NEG_INFINITY, f64::INFINITY),
            Some(n) => {
                let raw = n.text().unwrap_or("");
                let mut v = Vec::new();
                for w in raw.split_whitespace() {
                    let x = match w.to_ascii_lowercase().as_str() {
                        "inf" | "infinity" | "+inf" => f64::INFINITY,
                        "-inf" | "-infinity" => f64::NEG_INFINITY,
                        _ => w
                            .parse::<f64>()
                            .map_err(|_| cx.err(n, format!("expected a number, found `{w}`")))?,
                    };
                    v.push(x);
                }
                match v.as_slice() {
                    [] => (f64::NEG_INFINITY, f64::INFINITY),
                    [a, b] if a <= b => (*a, *b),
                    _ => {
                        return Err(cx.err(
                            n,
                            format!("expected two ordered times, found `{}`", raw.trim()),
                        ));
                    }
                }
            }
        };
        let accuracy = number(&cx, tool, "accuracy")?.unwrap_or(1e-5);
        if !(accuracy > 0.0 && accuracy.is_finite()) {
            let n = child(tool, "accuracy").unwrap_or(tool);
            return Err(cx.err(n, format!("accuracy {accuracy} is not a positive number")));
        }
        let constraint_weight = number(&cx, tool, "constraint_weight")?.unwrap_or(f64::INFINITY);
        if constraint_weight.is_nan() || constraint_weight < 0.0 {
            let n = child(tool, "constraint_weight").unwrap_or(tool);
            return Err(cx.err(
                n,
                format!("constraint weight {constraint_weight} is negative"),
            ));
        }
        let tasks = match child(tool, "IKTaskSet") {
            Some(set) => IkTaskSet::parse_node(&cx, set, &dir)?,
            None => IkTaskSet::default(),
        };
        Ok(InverseKinematicsSetup {
            name: tool.attribute("name").unwrap_or("").to_string(),
            model_file: file("model_file"),
            marker_file: file("marker_file"),
            coordinate_file: file("coordinate_file"),
            constraint_weight,
            accuracy,
            time_range,
            report_errors: boolean(&cx, tool, "report_errors")?.unwrap_or(true),
            report_marker_locations: boolean(&cx, tool, "report_marker_locations")?
                .unwrap_or(false),
            output_motion_file: file("output_motion_file"),
            results_directory: file("results_directory").unwrap_or_else(|| dir.clone()),
            tasks,
            source: path.to_path_buf(),
        })
    }

    /// Where OpenSim writes the marker errors: `results_directory/<name>_ik_marker_errors.sto`.
    pub fn marker_errors_file(&self) -> PathBuf {
        self.results_directory
            .join(format!("{}_ik_marker_errors.sto", self.name))
    }
}

/// An error naming a task of a task set (file, line, element) — unknown names found when the
/// tasks meet the model and the marker data.
pub(crate) fn task_error(
    tasks: &IkTaskSet,
    kind: &str,
    name: &str,
    line: u32,
    message: String,
) -> MusculoskeletalError {
    match &tasks.source {
        Some(path) => MusculoskeletalError::Element {
            path: path.clone(),
            line,
            element: format!("IKTaskSet/objects/{kind}[{name}]"),
            message,
        },
        None => MusculoskeletalError::InvalidInput {
            what: format!("{kind} `{name}`"),
            message,
        },
    }
}
