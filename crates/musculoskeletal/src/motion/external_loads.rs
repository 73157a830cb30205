//! OpenSim `ExternalLoads` files (3.x and 4.x layouts) and the force, point and torque of each
//! `ExternalForce` at any time, interpolated from the GRF table the way OpenSim does it.

use std::path::{Path, PathBuf};

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use super::error::{MotionError, Result};
use super::filter::cubic_splines;
use super::gcv_spline::GcvSpline;
use super::storage::Storage;
use super::xml::{self, Ctx, child};

/// One `<ExternalForce>`: which body it acts on, the frames its force and point are expressed
/// in, and the column prefixes that hold its data.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ExternalForceSpec {
    /// The component name.
    pub name: String,
    /// `appliesForce` (4.x) or `!isDisabled` (3.x); default `true`.
    pub enabled: bool,
    /// Body the force and torque act on (`calcn_r`).
    pub applied_to_body: String,
    /// Frame the force and torque vectors are expressed in (default `ground`).
    pub force_expressed_in_body: String,
    /// Frame the point of application is expressed in (default `ground`).
    pub point_expressed_in_body: String,
    /// Column prefix of the force (`ground_force_v` → `…vx`, `…vy`, `…vz`), if any.
    pub force_identifier: Option<String>,
    /// Column prefix of the point of application, if any. Without one, OpenSim applies the
    /// force at the origin of `applied_to_body`.
    pub point_identifier: Option<String>,
    /// Column prefix of the free torque, if any.
    pub torque_identifier: Option<String>,
    /// `data_source_name`, if given (`Unassigned` counts as absent).
    pub data_source_name: Option<String>,
}

/// An `ExternalLoads` document: its forces, the data file and the optional model-kinematics
/// file used to move ground-expressed points onto their bodies.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ExternalLoads {
    /// `name` attribute (may be empty).
    pub name: String,
    /// `OpenSimDocument Version` (e.g. 20302, 30000, 40000), if given.
    pub document_version: Option<u32>,
    /// The forces, in file order.
    pub forces: Vec<ExternalForceSpec>,
    /// `<datafile>` resolved against the XML file's directory.
    pub datafile: Option<PathBuf>,
    /// `<external_loads_model_kinematics_file>`, resolved, if given. OpenSim 4.x ignores it
    /// ("not supported anymore"): points are moved to their bodies with the model's current
    /// pose instead.
    pub model_kinematics_file: Option<PathBuf>,
    /// `<lowpass_cutoff_frequency_for_load_kinematics>` (Hz); `None` when absent or negative
    /// (OpenSim: no filtering).
    pub lowpass_cutoff_frequency_for_load_kinematics: Option<f64>,
    /// The XML file read.
    pub source: PathBuf,
}

impl ExternalLoads {
    /// Reads an `ExternalLoads` XML file.
    ///
    /// # Errors
    /// [`MotionError::Io`], [`MotionError::Xml`] (malformed XML, invalid tag names),
    /// [`MotionError::Element`] for a missing `applied_to_body`, an ExternalForce with neither
    /// force nor torque identifier, or a point without a force.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let text = xml::read(path)?;
        Self::parse(&text, path)
    }

    /// Parses the XML text of an `ExternalLoads` file; relative paths resolve against the
    /// directory of `path`.
    ///
    /// # Errors
    /// As [`ExternalLoads::from_file`].
    pub fn parse(text: &str, path: &Path) -> Result<Self> {
        let doc = xml::parse(path, text)?;
        let cx = Ctx { path, doc: &doc };
        let dir = xml::dir_of(path);
        let top = cx.top("ExternalLoads")?;
        let document_version = doc
            .root_element()
            .attribute("Version")
            .and_then(|v| v.trim().parse().ok());
        let mut forces = Vec::new();
        if let Some(objects) = child(top, "objects") {
            for node in objects.children().filter(|c| c.is_element()) {
                if node.tag_name().name() != "ExternalForce" {
                    return Err(cx.err(
                        node,
                        format!(
                            "unsupported load `{}` (only ExternalForce)",
                            node.tag_name().name()
                        ),
                    ));
                }
                forces.push(parse_force(&cx, node)?);
            }
        }
        let cutoff = cx.f64_opt(top, "lowpass_cutoff_frequency_for_load_kinematics")?;
        Ok(ExternalLoads {
            name: top.attribute("name").unwrap_or("").to_string(),
            document_version,
            forces,
            datafile: cx.path(top, "datafile", &dir),
            model_kinematics_file: cx.path(top, "external_loads_model_kinematics_file", &dir),
            lowpass_cutoff_frequency_for_load_kinematics: cutoff.filter(|c| *c >= 0.0),
            source: path.to_path_buf(),
        })
    }

    /// Reads the data file named by `<datafile>`.
    ///
    /// # Errors
    /// [`MotionError::Element`] when the file names no data file; as [`Storage::from_file`].
    pub fn read_datafile(&self) -> Result<Storage> {
        match &self.datafile {
            Some(p) => Storage::from_file(p),
            None => Err(MotionError::Element {
                path: self.source.clone(),
                line: 1,
                element: "ExternalLoads/datafile".into(),
                message: "no data file given".into(),
            }),
        }
    }
}

fn parse_force(cx: &Ctx, node: roxmltree::Node) -> Result<ExternalForceSpec> {
    let name = node.attribute("name").unwrap_or("").to_string();
    let enabled = match cx.bool_opt(node, "appliesForce")? {
        Some(a) => a,
        None => !cx.bool_opt(node, "isDisabled")?.unwrap_or(false),
    };
    let applied_to_body = cx
        .text(node, "applied_to_body")
        .ok_or_else(|| cx.err(node, "missing <applied_to_body>"))?
        .to_string();
    let frame = |tag| cx.text(node, tag).unwrap_or("ground").to_string();
    let ident = |tag| cx.text(node, tag).map(str::to_string);
    let spec = ExternalForceSpec {
        name,
        enabled,
        applied_to_body,
        force_expressed_in_body: frame("force_expressed_in_body"),
        point_expressed_in_body: frame("point_expressed_in_body"),
        force_identifier: ident("force_identifier"),
        point_identifier: ident("point_identifier"),
        torque_identifier: ident("torque_identifier"),
        data_source_name: ident("data_source_name"),
    };
    if spec.force_identifier.is_none() && spec.torque_identifier.is_none() {
        return Err(cx.err(node, "neither force_identifier nor torque_identifier"));
    }
    if spec.force_identifier.is_none() && spec.point_identifier.is_some() {
        return Err(cx.err(node, "point_identifier without force_identifier"));
    }
    Ok(spec)
}

/// Interpolation of one data column, chosen by the number of rows as in OpenSim's
/// `ExternalForce`: a constant for 1 row, piecewise linear for 2–3, a cubic interpolating GCV
/// spline for 4 or more.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
enum Channel {
    Constant(f64),
    Linear { time: Vec<f64>, value: Vec<f64> },
    Spline(GcvSpline),
}

impl Channel {
    fn evaluate(&self, t: f64) -> f64 {
        match self {
            Channel::Constant(v) => *v,
            Channel::Spline(s) => s.evaluate(0, t),
            Channel::Linear { time, value } => {
                let n = time.len();
                let i = time.partition_point(|&x| x <= t).clamp(1, n - 1);
                let (t0, t1) = (time[i - 1], time[i]);
                let w = (t - t0) / (t1 - t0);
                value[i - 1] + w * (value[i] - value[i - 1])
            }
        }
    }
}

/// Force, point and torque channels of one ExternalForce.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct ForceChannels {
    force: Option<[Channel; 3]>,
    point: Option<[Channel; 3]>,
    torque: Option<[Channel; 3]>,
}

/// The value of one ExternalForce at one time. Vectors are in the frames named by the
/// corresponding [`ExternalForceSpec`] (`force_expressed_in_body` for force and torque,
/// `point_expressed_in_body` for the point), in the data file's units (N, m, N·m).
///
/// OpenSim applies it (`ExternalForce::implProduceForces`) by expressing force and torque in
/// ground from `force_expressed_in_body`, locating the point — `point_expressed_in_body` to
/// `applied_to_body` at the current pose, or the body origin when there is no point — and
/// applying the force at that station of `applied_to_body` plus the free torque on it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ExternalForceValue {
    /// Force (N), if the ExternalForce has a force identifier.
    pub force: Option<Vector3<f64>>,
    /// Point of application (m), if it has a point identifier.
    pub point: Option<Vector3<f64>>,
    /// Free torque (N·m), if it has a torque identifier.
    pub torque: Option<Vector3<f64>>,
}

/// External loads bound to their data: evaluates every enabled ExternalForce at any time.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ExternalLoadsData {
    /// The enabled forces, in file order; `evaluate_into` fills one [`ExternalForceValue`] per entry.
    pub forces: Vec<ExternalForceSpec>,
    /// The first and last time of the data (s).
    pub time_span: (f64, f64),
    channels: Vec<ForceChannels>,
}

impl ExternalLoadsData {
    /// Binds `loads` to the table `data`: each identifier must match exactly three columns by
    /// prefix (OpenSim's rule), taken in file order as x, y, z.
    ///
    /// # Errors
    /// [`MotionError::Identifier`] when an identifier matches other than three columns;
    /// [`MotionError::TooFewSamples`] for an empty table; as [`GcvSpline::fit`].
    ///
    /// # Example
    /// ```
    /// use musculoskeletal::motion::{ExternalLoads, ExternalLoadsData, Storage};
    /// use std::path::Path;
    /// let xml = r#"<OpenSimDocument Version="40000"><ExternalLoads><objects>
    ///   <ExternalForce name="right"><applied_to_body>calcn_r</applied_to_body>
    ///   <force_identifier>f_v</force_identifier><point_identifier>f_p</point_identifier>
    ///   </ExternalForce></objects></ExternalLoads></OpenSimDocument>"#;
    /// let loads = ExternalLoads::parse(xml, Path::new("loads.xml")).unwrap();
    /// let labels = ["f_vx", "f_vy", "f_vz", "f_px", "f_py", "f_pz"].map(String::from).to_vec();
    /// let grf = Storage::new("grf", labels, vec![0.0], vec![1.0, 700.0, 0.0, 0.2, 0.0, 0.1], false)
    ///     .unwrap();
    /// let data = ExternalLoadsData::new(&loads, &grf).unwrap();
    /// let load = data.at(0.0)[0];
    /// assert_eq!(load.force.unwrap().y, 700.0);
    /// assert!(load.torque.is_none());
    /// ```
    pub fn new(loads: &ExternalLoads, data: &Storage) -> Result<Self> {
        if data.nrow() == 0 {
            return Err(MotionError::TooFewSamples {
                what: format!("external loads data `{}`", data.name()),
                found: 0,
                needed: 1,
            });
        }
        let forces: Vec<ExternalForceSpec> =
            loads.forces.iter().filter(|f| f.enabled).cloned().collect();
        // columns shared by several identifiers (the tutorial's `left_foot_torque_` for both
        // feet) are fitted once
        let mut fitted: Vec<(usize, Channel)> = Vec::new();
        let mut channels = Vec::with_capacity(forces.len());
        for spec in &forces {
            let mut bind =
                |id: &Option<String>, kind: &'static str| -> Result<Option<[Channel; 3]>> {
                    let Some(id) = id else { return Ok(None) };
                    let cols = data.columns_with_prefix(id);
                    if cols.len() != 3 {
                        return Err(MotionError::Identifier {
                            path: data.source().map(Path::to_path_buf),
                            force: spec.name.clone(),
                            kind,
                            identifier: id.clone(),
                            found: cols.len(),
                        });
                    }
                    let new: Vec<usize> = cols
                        .iter()
                        .copied()
                        .filter(|j| fitted.iter().all(|(k, _)| k != j))
                        .collect();
                    let new_channels: Vec<Channel> = match data.nrow() {
                        1 => new
                            .iter()
                            .map(|&j| Channel::Constant(data.values()[j]))
                            .collect(),
                        2 | 3 => new
                            .iter()
                            .map(|&j| Channel::Linear {
                                time: data.time().to_vec(),
                                value: data.column(j).collect(),
                            })
                            .collect(),
                        _ => cubic_splines(data, &new)?
                            .into_iter()
                            .map(Channel::Spline)
                            .collect(),
                    };
                    fitted.extend(new.into_iter().zip(new_channels));
                    let ch: Vec<Channel> = cols
                        .iter()
                        .filter_map(|j| fitted.iter().find(|(k, _)| k == j).map(|(_, c)| c.clone()))
                        .collect();
                    let [x, y, z]: [Channel; 3] =
                        ch.try_into().map_err(|_| MotionError::InvalidArgument {
                            what: format!("external force `{}`", spec.name),
                            message: "internal: three channels expected".into(),
                        })?;
                    Ok(Some([x, y, z]))
                };
            channels.push(ForceChannels {
                force: bind(&spec.force_identifier, "force")?,
                point: bind(&spec.point_identifier, "point")?,
                torque: bind(&spec.torque_identifier, "torque")?,
            });
        }
        let t = data.time();
        Ok(ExternalLoadsData {
            forces,
            time_span: (t[0], t[t.len() - 1]),
            channels,
        })
    }

    /// Reads `loads`' data file and binds it (see [`ExternalLoadsData::new`]).
    ///
    /// # Errors
    /// As [`ExternalLoads::read_datafile`] and [`ExternalLoadsData::new`].
    pub fn from_loads(loads: &ExternalLoads) -> Result<Self> {
        let data = loads.read_datafile()?;
        Self::new(loads, &data)
    }

    /// Evaluates every enabled force at time `t` (s) into `out` (one entry per
    /// [`ExternalLoadsData::forces`]; extra entries untouched). Does not allocate. Outside
    /// [`ExternalLoadsData::time_span`] the end pieces are continued, as in OpenSim.
    pub fn evaluate_into(&self, t: f64, out: &mut [ExternalForceValue]) {
        let vec3 = |c: &Option<[Channel; 3]>| {
            c.as_ref()
                .map(|[x, y, z]| Vector3::new(x.evaluate(t), y.evaluate(t), z.evaluate(t)))
        };
        for (o, ch) in out.iter_mut().zip(&self.channels) {
            *o = ExternalForceValue {
                force: vec3(&ch.force),
                point: vec3(&ch.point),
                torque: vec3(&ch.torque),
            };
        }
    }

    /// Every enabled force at time `t` (allocating form of [`ExternalLoadsData::evaluate_into`]).
    pub fn at(&self, t: f64) -> Vec<ExternalForceValue> {
        let mut out = vec![
            ExternalForceValue {
                force: None,
                point: None,
                torque: None
            };
            self.forces.len()
        ];
        self.evaluate_into(t, &mut out);
        out
    }
}
