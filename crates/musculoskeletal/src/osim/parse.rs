//! The `.osim` reader (4.x and 3.x layouts).

use std::collections::HashMap;
use std::path::Path;

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use roxmltree::Node;
use skeleton::{
    BodyDescription, CoordinateDescription, Function, JointDescription, JointKindDescription,
    ModelDescription, PoseDescription, TransformAxisDescription,
};

use super::*;
use crate::error::{MusculoskeletalError, Result};
use crate::xml::{self, Ctx, child, elements, set_objects};

/// Reads an `.osim` file.
///
/// ```no_run
/// let model = musculoskeletal::osim::import("assets/opensim/arm26/arm26.osim")?;
/// assert_eq!(model.muscles.len(), 6);
/// # Ok::<(), musculoskeletal::MusculoskeletalError>(())
/// ```
pub fn import(path: impl AsRef<Path>) -> Result<OsimModel> {
    let path = path.as_ref();
    let text = xml::read(path)?;
    import_str(&text, path)
}

/// Parses `.osim` text; `path` is used in error messages only.
pub fn import_str(text: &str, path: &Path) -> Result<OsimModel> {
    let doc = xml::parse(path, text)?;
    let cx = Ctx { path, doc: &doc };
    let root = doc.root_element();
    let (version, model) = if root.tag_name().name() == "OpenSimDocument" {
        let v = root
            .attribute("Version")
            .and_then(|v| v.trim().parse().ok())
            .unwrap_or(40000);
        let m = child(root, "Model").ok_or_else(|| cx.err(root, "no <Model> element"))?;
        (v, m)
    } else if root.tag_name().name() == "Model" {
        (40000, root)
    } else {
        return Err(cx.err(root, "not an OpenSim model: root must be <OpenSimDocument>"));
    };
    Importer::new(cx, version).run(model)
}

/// OpenSim ground name in our descriptions.
const GROUND: &str = "ground";

/// A frame: fixed on a body, at a pose in the body frame.
#[derive(Clone)]
struct Placed {
    body: String,
    body_from_frame: Isometry3<f64>,
}

struct OffsetFrame<'a, 'i> {
    node: Node<'a, 'i>,
    /// Absolute component path (`/jointset/knee_r/femur_r_offset`).
    path: String,
    parent_socket: String,
    local: Isometry3<f64>,
}

struct Importer<'a, 'i> {
    cx: Ctx<'a, 'i>,
    version: u32,
    body_names: Vec<String>,
    frames: Vec<OffsetFrame<'a, 'i>>,
    report: ImportReport,
}

/// Body-fixed XYZ Euler angles (OpenSim's `orientation`) to a rotation.
fn euler_xyz(r: [f64; 3]) -> UnitQuaternion<f64> {
    UnitQuaternion::from_axis_angle(&Vector3::x_axis(), r[0])
        * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), r[1])
        * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), r[2])
}

fn iso(translation: [f64; 3], orientation: [f64; 3]) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::from(Vector3::from(translation)),
        euler_xyz(orientation),
    )
}

fn pose(x: &Isometry3<f64>) -> PoseDescription {
    let q = x.rotation.quaternion();
    PoseDescription {
        translation: x.translation.vector.into(),
        rotation: [q.i, q.j, q.k, q.w],
    }
}

/// Name of a component (the `name` attribute, or empty).
fn name_of(n: Node) -> String {
    n.attribute("name").unwrap_or("").to_string()
}

/// Muscle classes and how they map.
const MUSCLES: &[&str] = &[
    "Thelen2003Muscle",
    "Millard2012EquilibriumMuscle",
    "Millard2012AccelerationMuscle",
    "DeGrooteFregly2016Muscle",
    "RigidTendonMuscle",
    "Thelen2003Muscle_Deprecated",
    "Schutte1993Muscle_Deprecated",
    "Delp1990Muscle_Deprecated",
];

const ACTUATORS: &[&str] = &[
    "CoordinateActuator",
    "ActivationCoordinateActuator",
    "PointActuator",
    "TorqueActuator",
    "PointToPointActuator",
];

/// The last segment of a component path (`/bodyset/pelvis` → `pelvis`).
fn last_segment(path: &str) -> String {
    path.rsplit('/').next().unwrap_or(path).to_string()
}

/// A non-muscle actuator element (`CoordinateActuator`, `PointActuator`, `TorqueActuator`, …)
/// with OpenSim's property defaults.
fn actuator(cx: Ctx, f: Node, applies: bool) -> Result<ActuatorDescription> {
    let class = f.tag_name().name();
    let text = |tag: &str| {
        cx.text(f, tag)
            .or_else(|| cx.text(f, &format!("socket_{tag}")))
            .or_else(|| cx.text(f, &format!("{tag}_connectee_name")))
            .filter(|s| !s.is_empty())
    };
    let flag = |tag: &str, default: bool| cx.bool_opt(f, tag).map(|v| v.unwrap_or(default));
    let (point, direction) = match class {
        "PointActuator" => (
            Some((
                cx.f64_array::<3>(f, "point")?.unwrap_or([0.0; 3]),
                flag("point_is_global", false)?,
            )),
            Some((
                cx.f64_array::<3>(f, "direction")?
                    .unwrap_or([1.0, 0.0, 0.0]),
                flag("force_is_global", false)?,
            )),
        ),
        "TorqueActuator" => (
            None,
            Some((
                cx.f64_array::<3>(f, "axis")?.unwrap_or([0.0, 0.0, 1.0]),
                flag("torque_is_global", true)?,
            )),
        ),
        _ => (None, None),
    };
    if let Some((d, _)) = direction
        && d.iter().all(|v| *v == 0.0)
    {
        return Err(cx.err(f, format!("{class} `{}` has a zero direction", name_of(f))));
    }
    Ok(ActuatorDescription {
        name: name_of(f),
        class: class.to_string(),
        coordinate: cx.text(f, "coordinate").map(str::to_string),
        body: text("body").or_else(|| text("bodyA")).map(last_segment),
        optimal_force: cx.f64_opt(f, "optimal_force")?.unwrap_or(1.0),
        control_range: [
            cx.f64_or_inf(f, "min_control")?
                .unwrap_or(f64::NEG_INFINITY),
            cx.f64_or_inf(f, "max_control")?.unwrap_or(f64::INFINITY),
        ],
        applies_force: applies,
        point,
        direction,
        body_b: text("bodyB").map(last_segment),
    })
}

/// OpenSim's default `min_control` of a muscle class: Thelen and Millard muscles set it to
/// their `minimum_activation` default, 0.01; other muscles keep `Muscle`'s 0.
fn default_min_control(class: &str) -> f64 {
    if class.starts_with("Thelen2003Muscle") || class.starts_with("Millard2012") {
        0.01
    } else {
        0.0
    }
}

/// Whether a force element applies its force (`appliesForce`, or 3.x `isDisabled`).
fn applies_force(cx: Ctx, f: Node) -> Result<bool> {
    Ok(cx.bool_opt(f, "appliesForce")?.unwrap_or(true)
        && !cx.bool_opt(f, "isDisabled")?.unwrap_or(false))
}

/// Reads the actuators of a standalone `ForceSet` file (the `force_set_files` of OpenSim tool
/// setups, e.g. reserve and residual actuators). Muscles and other force classes in the file
/// are not read: they are returned by class and name so the caller can report them.
///
/// # Errors
/// Unreadable file, malformed XML, no `<ForceSet>`, a malformed number or a zero direction
/// (naming the element).
pub fn read_force_set(path: impl AsRef<Path>) -> Result<(Vec<ActuatorDescription>, Vec<String>)> {
    let path = path.as_ref();
    let text = xml::read(path)?;
    let doc = xml::parse(path, &text)?;
    let cx = Ctx { path, doc: &doc };
    let root = doc.root_element();
    let set = if root.tag_name().name() == "ForceSet" {
        root
    } else {
        child(root, "ForceSet").ok_or_else(|| cx.err(root, "no <ForceSet> element"))?
    };
    let mut actuators = Vec::new();
    let mut other = Vec::new();
    if let Some(objects) = child(set, "objects") {
        for f in elements(objects) {
            let class = f.tag_name().name();
            if ACTUATORS.contains(&class) {
                actuators.push(actuator(cx, f, applies_force(cx, f)?)?);
            } else {
                other.push(format!("{class} `{}`", name_of(f)));
            }
        }
    }
    Ok((actuators, other))
}

impl<'a, 'i> Importer<'a, 'i> {
    fn new(cx: Ctx<'a, 'i>, version: u32) -> Self {
        Importer {
            cx,
            version,
            body_names: Vec::new(),
            frames: Vec::new(),
            report: ImportReport::default(),
        }
    }

    fn skip(&mut self, node: Node, reason: impl Into<String>) {
        self.report.skipped.push(SkippedComponent {
            class: node.tag_name().name().to_string(),
            name: name_of(node),
            element: self.cx.element_path(node),
            line: self.cx.line(node),
            reason: reason.into(),
        });
    }

    fn run(mut self, model: Node<'a, 'i>) -> Result<OsimModel> {
        let cx = self.cx;
        let name = name_of(model);
        let gravity = cx
            .f64_array::<3>(model, "gravity")?
            .unwrap_or([0.0, -9.80665, 0.0]);
        let bodies = set_objects(model, "BodySet");
        let old_layout = child(model, "JointSet").is_none()
            && bodies.iter().any(|b| child(*b, "Joint").is_some());
        for b in &bodies {
            if b.tag_name().name() != "Body" {
                return Err(cx.unsupported(*b, "body class"));
            }
            let n = name_of(*b);
            if n.is_empty() {
                return Err(cx.err(*b, "body without a name"));
            }
            if n != GROUND {
                self.body_names.push(n);
            }
        }
        // offset frames anywhere in the model
        for n in model.descendants().filter(|n| n.is_element()) {
            if n.tag_name().name() == "PhysicalOffsetFrame" {
                let parent_socket = cx
                    .text(n, "socket_parent")
                    .or_else(|| cx.text(n, "socket_parent_connectee_name"))
                    .ok_or_else(|| cx.err(n, "offset frame without <socket_parent>"))?
                    .to_string();
                let t = cx.f64_array::<3>(n, "translation")?.unwrap_or_default();
                let r = cx.f64_array::<3>(n, "orientation")?.unwrap_or_default();
                self.frames.push(OffsetFrame {
                    node: n,
                    path: component_path(n),
                    parent_socket,
                    local: iso(t, r),
                });
            }
        }

        // joints and coordinates
        let mut joints: Vec<(Node<'a, 'i>, Option<Node<'a, 'i>>)> = Vec::new(); // (joint, enclosing body)
        if old_layout {
            for b in &bodies {
                if let Some(j) = child(*b, "Joint") {
                    for jj in elements(j) {
                        joints.push((jj, Some(*b)));
                    }
                }
            }
        } else {
            for j in set_objects(model, "JointSet") {
                joints.push((j, None));
            }
        }
        let mut body_desc: HashMap<String, BodyDescription> = HashMap::new();
        let mut coordinates = Vec::new();
        for (j, owner) in &joints {
            let (desc, child_body, coords) = self.joint(*j, *owner)?;
            if child_body == GROUND {
                return Err(cx.err(*j, "reversed joint (ground is the child) is not supported"));
            }
            let bnode = bodies
                .iter()
                .find(|b| name_of(**b) == child_body)
                .copied()
                .ok_or_else(|| {
                    cx.err(
                        *j,
                        format!("child body `{child_body}` is not in the BodySet"),
                    )
                })?;
            if body_desc.contains_key(&child_body) {
                return Err(cx.err(*j, format!("body `{child_body}` is the child of two joints (closed loops are not supported)")));
            }
            let body = self.body(bnode, desc)?;
            body_desc.insert(child_body, body);
            coordinates.extend(coords);
        }
        let mut ordered = Vec::new();
        for (b, n) in bodies.iter().map(|b| (*b, name_of(*b))) {
            if n == GROUND {
                continue;
            }
            match body_desc.remove(&n) {
                Some(d) => ordered.push(d),
                None => return Err(cx.err(b, "body has no joint to a parent")),
            }
        }
        let skeleton = ModelDescription {
            name: name.clone(),
            gravity,
            bodies: ordered,
            frames: Vec::new(),
        };

        // wrap objects (on bodies and ground)
        let mut wrap_objects = Vec::new();
        for owner in bodies.iter().copied().chain(child(model, "Ground")) {
            let body = if owner.tag_name().name() == "Ground" {
                GROUND.to_string()
            } else {
                name_of(owner)
            };
            for w in set_objects(owner, "WrapObjectSet") {
                wrap_objects.push(self.wrap_object(w, &body)?);
            }
        }

        let couplers = self.constraints(model)?;
        let (muscles, actuators, coordinate_forces, groups) = self.forces(model)?;
        let markers = self.markers(model)?;
        for set in ["ControllerSet", "ContactGeometrySet", "ProbeSet"] {
            for c in set_objects(model, set) {
                self.skip(c, format!("{set} components are not modelled"));
            }
        }
        for c in set_objects(model, "ComponentSet") {
            if c.tag_name().name() != "PhysicalOffsetFrame" {
                self.skip(c, "ComponentSet components are not modelled");
            }
        }
        let m = OsimModel {
            name,
            version: self.version,
            skeleton,
            coordinates,
            couplers,
            wrap_objects,
            muscles,
            actuators,
            coordinate_forces,
            groups,
            markers,
            report: self.report,
        };
        validate_references(&m, cx.path)?;
        Ok(m)
    }

    fn body(&mut self, b: Node<'a, 'i>, joint: JointDescription) -> Result<BodyDescription> {
        let cx = self.cx;
        let mass = cx.f64_req(b, "mass")?;
        let com = cx.f64_array::<3>(b, "mass_center")?.unwrap_or_default();
        let inertia = match cx.f64_list(b, "inertia")? {
            Some(v) if v.len() == 6 => [v[0], v[1], v[2], v[3], v[4], v[5]],
            Some(v) => {
                return Err(cx.err(
                    b,
                    format!(
                        "<inertia> needs 6 numbers (Ixx Iyy Izz Ixy Ixz Iyz), found {}",
                        v.len()
                    ),
                ));
            }
            None => {
                // 3.x: separate elements
                let mut i = [0.0; 6];
                for (k, tag) in [
                    "inertia_xx",
                    "inertia_yy",
                    "inertia_zz",
                    "inertia_xy",
                    "inertia_xz",
                    "inertia_yz",
                ]
                .iter()
                .enumerate()
                {
                    i[k] = cx.f64_opt(b, tag)?.unwrap_or(0.0);
                }
                i
            }
        };
        if mass.is_nan() || mass < 0.0 {
            return Err(cx.err(b, format!("negative mass {mass}")));
        }
        Ok(BodyDescription {
            name: name_of(b),
            mass,
            com,
            inertia,
            joint,
        })
    }

    /// Resolves a frame reference written by `owner` (a joint, path point …).
    fn resolve(&mut self, socket: &str, owner: Node) -> Result<Placed> {
        self.resolve_depth(socket, owner, 0)
    }

    fn resolve_depth(&mut self, socket: &str, owner: Node, depth: usize) -> Result<Placed> {
        let cx = self.cx;
        if depth > 32 {
            return Err(cx.err(
                owner,
                format!("frame `{socket}`: offset frames form a cycle"),
            ));
        }
        let s = socket.trim();
        let last = s.rsplit('/').next().unwrap_or(s);
        let is_body = |n: &str| n == GROUND || self.body_names.iter().any(|b| b == n);
        // direct body references
        let body_path = s.strip_prefix("/bodyset/").filter(|r| !r.contains('/'));
        if let Some(b) = body_path.filter(|b| is_body(b)) {
            return Ok(Placed {
                body: b.to_string(),
                body_from_frame: Isometry3::identity(),
            });
        }
        if s == "/ground" || s == GROUND || (!s.contains('/') && is_body(s)) {
            return Ok(Placed {
                body: last.to_string(),
                body_from_frame: Isometry3::identity(),
            });
        }
        // offset frames: exact path, then relative to the owner, then unique name
        let owner_path = component_path(owner);
        let absolute = if s.starts_with('/') {
            s.to_string()
        } else {
            join_path(&owner_path, s)
        };
        let found = self
            .frames
            .iter()
            .position(|f| f.path == absolute)
            .or_else(|| {
                // a name relative to the owner's own frames (4.0 joint sockets)
                let own = format!("{owner_path}/{s}");
                self.frames.iter().position(|f| f.path == own)
            })
            .or_else(|| {
                let named: Vec<usize> = (0..self.frames.len())
                    .filter(|&k| name_of(self.frames[k].node) == last)
                    .collect();
                (named.len() == 1).then(|| named[0])
            });
        if let Some(k) = found {
            let (parent, local, fnode) = (
                self.frames[k].parent_socket.clone(),
                self.frames[k].local,
                self.frames[k].node,
            );
            let p = self.resolve_depth(&parent, fnode, depth + 1)?;
            return Ok(Placed {
                body: p.body,
                body_from_frame: p.body_from_frame * local,
            });
        }
        if is_body(last) {
            self.report.warnings.push(format!(
                "{}: frame `{s}` does not resolve as a path; taken as body `{last}`",
                cx.element_path(owner)
            ));
            return Ok(Placed {
                body: last.to_string(),
                body_from_frame: Isometry3::identity(),
            });
        }
        Err(MusculoskeletalError::UnknownReference {
            context: format!(
                "{}:{}: {}",
                cx.path.display(),
                cx.line(owner),
                cx.element_path(owner)
            ),
            kind: "frame",
            name: s.to_string(),
        })
    }

    fn socket(&self, n: Node<'a, 'i>, tag: &str) -> Option<String> {
        let cx = self.cx;
        cx.text(n, tag)
            .or_else(|| cx.text(n, &format!("{tag}_connectee_name")))
            .map(str::to_string)
    }

    /// A joint: its description, child body name and coordinates.
    fn joint(
        &mut self,
        j: Node<'a, 'i>,
        owner: Option<Node<'a, 'i>>,
    ) -> Result<(JointDescription, String, Vec<CoordinateInfo>)> {
        let cx = self.cx;
        let jname = name_of(j);
        let class = j.tag_name().name().to_string();
        let (parent, child_frame) = match owner {
            Some(body) => {
                let pb = cx
                    .text(j, "parent_body")
                    .ok_or_else(|| cx.err(j, "missing <parent_body>"))?
                    .to_string();
                let lp = cx
                    .f64_array::<3>(j, "location_in_parent")?
                    .unwrap_or_default();
                let op = cx
                    .f64_array::<3>(j, "orientation_in_parent")?
                    .unwrap_or_default();
                let l = cx.f64_array::<3>(j, "location")?.unwrap_or_default();
                let o = cx.f64_array::<3>(j, "orientation")?.unwrap_or_default();
                (
                    Placed {
                        body: pb,
                        body_from_frame: iso(lp, op),
                    },
                    Placed {
                        body: name_of(body),
                        body_from_frame: iso(l, o),
                    },
                )
            }
            None => {
                let ps = self
                    .socket(j, "socket_parent_frame")
                    .ok_or_else(|| cx.err(j, "missing <socket_parent_frame>"))?;
                let cs = self
                    .socket(j, "socket_child_frame")
                    .ok_or_else(|| cx.err(j, "missing <socket_child_frame>"))?;
                (self.resolve(&ps, j)?, self.resolve(&cs, j)?)
            }
        };
        let coord_nodes: Vec<Node> = match owner {
            Some(_) => set_objects(j, "CoordinateSet"),
            None => child(j, "coordinates")
                .map(|c| elements(c).collect())
                .unwrap_or_default(),
        };
        let mut names = Vec::new();
        let mut coords = Vec::new();
        for c in &coord_nodes {
            let n = name_of(*c);
            if n.is_empty() {
                return Err(cx.err(*c, "coordinate without a name"));
            }
            let default = cx.f64_opt(*c, "default_value")?.unwrap_or(0.0);
            let range = cx.f64_array::<2>(*c, "range")?.unwrap_or([-1e3, 1e3]);
            if range[0] > range[1] {
                return Err(cx.err(
                    *c,
                    format!("range [{}, {}] is reversed", range[0], range[1]),
                ));
            }
            let locked = cx.bool_opt(*c, "locked")?.unwrap_or(false);
            let clamped = cx.bool_opt(*c, "clamped")?.unwrap_or(false);
            let mt = match cx.text(*c, "motion_type") {
                Some("translational") => Some(MotionType::Translational),
                Some("rotational") => Some(MotionType::Rotational),
                _ => None,
            };
            names.push(n.clone());
            coords.push((n, default, range, locked, clamped, mt, *c));
        }
        let need = |k: usize| -> Result<()> {
            if coords.len() != k {
                return Err(cx.err(
                    j,
                    format!("{class} needs {k} coordinates, found {}", coords.len()),
                ));
            }
            Ok(())
        };
        let axis = |a: [f64; 3], c: Option<usize>| TransformAxisDescription {
            axis: a,
            coordinate: c.map(|k| names[k].clone()),
            function: match c {
                Some(_) => Function::Linear {
                    slope: 1.0,
                    intercept: 0.0,
                },
                None => Function::Constant { value: 0.0 },
            },
        };
        let (x, y, z) = ([1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]);
        // per coordinate: rotational?
        let mut rotational = vec![false; coords.len()];
        let kind = match class.as_str() {
            "WeldJoint" => {
                need(0)?;
                JointKindDescription::Weld
            }
            "PinJoint" => {
                need(1)?;
                rotational[0] = true;
                JointKindDescription::Revolute { axis: z }
            }
            "SliderJoint" => {
                need(1)?;
                JointKindDescription::Prismatic { axis: x }
            }
            "BallJoint" | "GimbalJoint" => {
                need(3)?;
                rotational = vec![true; 3];
                JointKindDescription::Custom {
                    axes: vec![
                        axis(x, Some(0)),
                        axis(y, Some(1)),
                        axis(z, Some(2)),
                        axis(x, None),
                        axis(y, None),
                        axis(z, None),
                    ],
                }
            }
            "UniversalJoint" => {
                need(2)?;
                rotational = vec![true; 2];
                JointKindDescription::Custom {
                    axes: vec![
                        axis(x, Some(0)),
                        axis(y, Some(1)),
                        axis(z, None),
                        axis(x, None),
                        axis(y, None),
                        axis(z, None),
                    ],
                }
            }
            "FreeJoint" => {
                need(6)?;
                rotational = vec![true, true, true, false, false, false];
                JointKindDescription::Custom {
                    axes: vec![
                        axis(x, Some(0)),
                        axis(y, Some(1)),
                        axis(z, Some(2)),
                        axis(x, Some(3)),
                        axis(y, Some(4)),
                        axis(z, Some(5)),
                    ],
                }
            }
            "PlanarJoint" => {
                need(3)?;
                rotational[0] = true;
                JointKindDescription::Custom {
                    axes: vec![
                        axis(z, Some(0)),
                        axis(x, None),
                        axis(y, None),
                        axis(x, Some(1)),
                        axis(y, Some(2)),
                        axis(z, None),
                    ],
                }
            }
            "CustomJoint" => {
                let st = child(j, "SpatialTransform")
                    .ok_or_else(|| cx.err(j, "CustomJoint without <SpatialTransform>"))?;
                let mut axes: Vec<Option<TransformAxisDescription>> = vec![None; 6];
                let slot = [
                    "rotation1",
                    "rotation2",
                    "rotation3",
                    "translation1",
                    "translation2",
                    "translation3",
                ];
                for ta in elements(st).filter(|e| e.tag_name().name() == "TransformAxis") {
                    let tn = name_of(ta);
                    let k = slot
                        .iter()
                        .position(|s| *s == tn)
                        .ok_or_else(|| cx.err(ta, format!("unknown transform axis `{tn}`")))?;
                    let a = cx
                        .f64_array::<3>(ta, "axis")?
                        .ok_or_else(|| cx.err(ta, "missing <axis>"))?;
                    let cnames: Vec<&str> = cx
                        .text(ta, "coordinates")
                        .map(|s| s.split_whitespace().collect())
                        .unwrap_or_default();
                    if cnames.len() > 1 {
                        return Err(cx.err(
                            ta,
                            "a transform axis driven by several coordinates is not supported",
                        ));
                    }
                    let f = self.function_in(ta)?;
                    let (coordinate, function) = match (cnames.first(), f) {
                        (Some(c), Some(f)) => {
                            let ci = names.iter().position(|n| n == c).ok_or_else(|| {
                                cx.err(
                                    ta,
                                    format!("coordinate `{c}` is not a coordinate of this joint"),
                                )
                            })?;
                            if k < 3 && !matches!(f, Function::Constant { .. }) {
                                rotational[ci] = true;
                            }
                            (Some(c.to_string()), f)
                        }
                        (Some(c), None) => {
                            return Err(cx.err(ta, format!("axis reads `{c}` but has no function")));
                        }
                        (None, Some(Function::Constant { value })) => {
                            (None, Function::Constant { value })
                        }
                        (None, Some(f)) => {
                            // OpenSim evaluates a function without a coordinate at 0 (scaled
                            // models wrap constant offsets in MultiplierFunction)
                            let value = skeleton::CompiledFunction::new(&f, &cx.element_path(ta))?
                                .eval(0.0)
                                .0;
                            (None, Function::Constant { value })
                        }
                        (None, None) => (None, Function::Constant { value: 0.0 }),
                    };
                    axes[k] = Some(TransformAxisDescription {
                        axis: a,
                        coordinate,
                        function,
                    });
                }
                let default_axes = [x, y, z, x, y, z];
                JointKindDescription::Custom {
                    axes: axes
                        .into_iter()
                        .enumerate()
                        .map(|(k, a)| {
                            a.unwrap_or(TransformAxisDescription {
                                axis: default_axes[k],
                                coordinate: None,
                                function: Function::Constant { value: 0.0 },
                            })
                        })
                        .collect(),
                }
            }
            _ => return Err(cx.unsupported(j, "joint type")),
        };
        let mut infos = Vec::new();
        let mut cdesc = Vec::new();
        for (k, (n, default, range, locked, clamped, mt, _)) in coords.into_iter().enumerate() {
            let motion_type = mt.unwrap_or(if rotational[k] {
                MotionType::Rotational
            } else {
                MotionType::Translational
            });
            infos.push(CoordinateInfo {
                name: n.clone(),
                joint: jname.clone(),
                motion_type,
                default_value: default,
                range,
                locked,
                clamped,
            });
            cdesc.push(CoordinateDescription {
                name: n,
                default,
                range: Some(range),
                locked,
                coupled: None,
            });
        }
        let world = |b: String| if b == GROUND { "world".to_string() } else { b };
        let child_body = child_frame.body.clone();
        let desc = JointDescription {
            name: jname,
            parent: world(parent.body),
            kind,
            parent_offset: pose(&parent.body_from_frame),
            child_offset: pose(&child_frame.body_from_frame),
            coordinates: cdesc,
        };
        Ok((desc, child_body, infos))
    }

    /// The function element inside `n` (directly, or wrapped in `<function>`), if any.
    fn function_in(&mut self, n: Node<'a, 'i>) -> Result<Option<Function>> {
        for c in elements(n) {
            let tag = c.tag_name().name();
            if FUNCTIONS.contains(&tag) {
                return self.function(c).map(Some);
            }
            if UNSUPPORTED_FUNCTIONS.contains(&tag) {
                return Err(self.cx.unsupported(c, "function"));
            }
        }
        for wrapper in [
            "function",
            "coupled_coordinates_function",
            "x_location",
            "y_location",
            "z_location",
        ] {
            if let Some(w) = child(n, wrapper)
                && let Some(f) = self.function_in(w)?
            {
                return Ok(Some(f));
            }
        }
        Ok(None)
    }

    fn function(&mut self, f: Node<'a, 'i>) -> Result<Function> {
        let cx = self.cx;
        let xy = |cx: &Ctx<'a, 'i>| -> Result<(Vec<f64>, Vec<f64>)> {
            let x = cx
                .f64_list(f, "x")?
                .ok_or_else(|| cx.err(f, "missing <x>"))?;
            let y = cx
                .f64_list(f, "y")?
                .ok_or_else(|| cx.err(f, "missing <y>"))?;
            if x.len() != y.len() || x.len() < 2 {
                return Err(cx.err(
                    f,
                    format!(
                        "needs ≥ 2 points and as many x as y (found {} x, {} y)",
                        x.len(),
                        y.len()
                    ),
                ));
            }
            if let Some(w) = x.windows(2).find(|w| w[1] <= w[0]) {
                return Err(cx.err(
                    f,
                    format!("x values must increase strictly ({} then {})", w[0], w[1]),
                ));
            }
            Ok((x, y))
        };
        Ok(match f.tag_name().name() {
            "Constant" => Function::Constant {
                value: cx.f64_req(f, "value")?,
            },
            "LinearFunction" => {
                let c = cx
                    .f64_list(f, "coefficients")?
                    .unwrap_or_else(|| vec![1.0, 0.0]);
                if c.len() != 2 {
                    return Err(cx.err(
                        f,
                        format!(
                            "LinearFunction needs 2 coefficients (slope, intercept), found {}",
                            c.len()
                        ),
                    ));
                }
                Function::Linear {
                    slope: c[0],
                    intercept: c[1],
                }
            }
            "SimmSpline" => {
                let (x, y) = xy(&cx)?;
                Function::SimmSpline { x, y }
            }
            "NaturalCubicSpline" => {
                let (x, y) = xy(&cx)?;
                Function::NaturalCubicSpline { x, y }
            }
            "PiecewiseLinearFunction" => {
                let (x, y) = xy(&cx)?;
                Function::PiecewiseLinear { x, y }
            }
            "PolynomialFunction" => {
                // OpenSim lists coefficients from the highest power down
                let mut c = cx
                    .f64_list(f, "coefficients")?
                    .ok_or_else(|| cx.err(f, "missing <coefficients>"))?;
                c.reverse();
                Function::Polynomial { coefficients: c }
            }
            "MultiplierFunction" => {
                let scale = cx.f64_opt(f, "scale")?.unwrap_or(1.0);
                let inner = self
                    .function_in(f)?
                    .ok_or_else(|| cx.err(f, "MultiplierFunction without an inner function"))?;
                Function::Multiplier {
                    scale,
                    function: Box::new(inner),
                }
            }
            _ => return Err(cx.unsupported(f, "function")),
        })
    }

    fn wrap_object(&mut self, w: Node<'a, 'i>, body: &str) -> Result<WrapObjectDescription> {
        let cx = self.cx;
        let t = cx.f64_array::<3>(w, "translation")?.unwrap_or_default();
        let r = cx
            .f64_array::<3>(w, "xyz_body_rotation")?
            .unwrap_or_default();
        let positive = |v: f64, what: &str| -> Result<f64> {
            if v > 0.0 {
                Ok(v)
            } else {
                Err(cx.err(w, format!("{what} must be > 0, found {v}")))
            }
        };
        let shape = match w.tag_name().name() {
            "WrapSphere" => WrapShape::Sphere {
                radius: positive(cx.f64_req(w, "radius")?, "radius")?,
            },
            "WrapCylinder" => WrapShape::Cylinder {
                radius: positive(cx.f64_req(w, "radius")?, "radius")?,
                length: cx.f64_opt(w, "length")?.unwrap_or(1.0),
            },
            "WrapEllipsoid" => {
                let d = cx
                    .f64_array::<3>(w, "dimensions")?
                    .ok_or_else(|| cx.err(w, "missing <dimensions>"))?;
                for v in d {
                    positive(v, "dimension")?;
                }
                WrapShape::Ellipsoid { dimensions: d }
            }
            "WrapTorus" => WrapShape::Torus {
                inner_radius: positive(cx.f64_req(w, "inner_radius")?, "inner_radius")?,
                outer_radius: positive(cx.f64_req(w, "outer_radius")?, "outer_radius")?,
            },
            _ => return Err(cx.unsupported(w, "wrap object")),
        };
        let quadrant = match cx.text(w, "quadrant").unwrap_or("all") {
            "all" | "" => Quadrant::All,
            q => {
                let (sign, axis) = q.split_at(if q.starts_with(['-', '+']) { 1 } else { 0 });
                let a = match axis {
                    "x" => 0,
                    "y" => 1,
                    "z" => 2,
                    _ => return Err(cx.err(w, format!("unknown quadrant `{q}`"))),
                };
                if sign == "-" {
                    Quadrant::Negative(a)
                } else {
                    Quadrant::Positive(a)
                }
            }
        };
        Ok(WrapObjectDescription {
            name: name_of(w),
            body: body.to_string(),
            placement: pose(&iso(t, r)),
            shape,
            quadrant,
            active: cx.bool_opt(w, "active")?.unwrap_or(true),
        })
    }

    fn constraints(&mut self, model: Node<'a, 'i>) -> Result<Vec<CouplerDescription>> {
        let cx = self.cx;
        let mut out = Vec::new();
        for c in set_objects(model, "ConstraintSet") {
            if c.tag_name().name() != "CoordinateCouplerConstraint" {
                self.skip(c, "only CoordinateCouplerConstraint is modelled");
                continue;
            }
            let enforced = cx.bool_opt(c, "isEnforced")?.unwrap_or(true)
                && !cx.bool_opt(c, "isDisabled")?.unwrap_or(false);
            if !enforced {
                self.skip(c, "constraint is not enforced");
                continue;
            }
            let ind: Vec<&str> = cx
                .text(c, "independent_coordinate_names")
                .map(|s| s.split_whitespace().collect())
                .unwrap_or_default();
            if ind.len() != 1 {
                return Err(cx.err(
                    c,
                    format!(
                        "needs exactly one independent coordinate, found {}",
                        ind.len()
                    ),
                ));
            }
            let dep = cx
                .text(c, "dependent_coordinate_name")
                .filter(|s| !s.is_empty())
                .ok_or_else(|| cx.err(c, "missing <dependent_coordinate_name>"))?;
            let fnode = child(c, "coupled_coordinates_function")
                .ok_or_else(|| cx.err(c, "missing <coupled_coordinates_function>"))?;
            let function = self
                .function_in(fnode)?
                .ok_or_else(|| cx.err(fnode, "no function inside"))?;
            out.push(CouplerDescription {
                name: name_of(c),
                independent: ind[0].to_string(),
                dependent: dep.to_string(),
                function,
            });
        }
        Ok(out)
    }

    #[allow(clippy::type_complexity)]
    fn forces(
        &mut self,
        model: Node<'a, 'i>,
    ) -> Result<(
        Vec<MuscleDescription>,
        Vec<ActuatorDescription>,
        Vec<ExpressionForceDescription>,
        Vec<GroupDescription>,
    )> {
        let cx = self.cx;
        let (mut muscles, mut actuators, mut cforces) = (Vec::new(), Vec::new(), Vec::new());
        for f in set_objects(model, "ForceSet") {
            let class = f.tag_name().name();
            let applies = applies_force(cx, f)?;
            if MUSCLES.contains(&class) {
                muscles.push(self.muscle(f, applies)?);
            } else if ACTUATORS.contains(&class) {
                actuators.push(actuator(cx, f, applies)?);
            } else if class == "ExpressionBasedCoordinateForce" {
                let coordinate = cx
                    .text(f, "coordinate")
                    .filter(|s| !s.is_empty())
                    .ok_or_else(|| cx.err(f, "missing <coordinate>"))?;
                let expression = cx.text(f, "expression").unwrap_or("0").to_string();
                crate::expression::Expression::parse(&expression)?;
                cforces.push(ExpressionForceDescription {
                    name: name_of(f),
                    coordinate: coordinate.to_string(),
                    expression,
                });
            } else {
                self.skip(f, "force class not modelled");
            }
        }
        let mut groups = Vec::new();
        if let Some(g) = child(model, "ForceSet").and_then(|s| child(s, "groups")) {
            for og in elements(g).filter(|e| e.tag_name().name() == "ObjectGroup") {
                groups.push(GroupDescription {
                    name: name_of(og),
                    members: cx
                        .text(og, "members")
                        .map(|s| s.split_whitespace().map(str::to_string).collect())
                        .unwrap_or_default(),
                });
            }
        }
        Ok((muscles, actuators, cforces, groups))
    }

    fn muscle(&mut self, f: Node<'a, 'i>, applies: bool) -> Result<MuscleDescription> {
        use muscle::{
            ActivationDynamics, CurveFamily, DeGrooteActivation, DeGrooteCurves,
            FirstOrderActivation, MillardCurves, MuscleParameters, MusculotendonSpec,
            TendonCompliance, ThelenCurves,
        };
        let cx = self.cx;
        let name = name_of(f);
        let class = f.tag_name().name().to_string();
        let d = MuscleParameters::default();
        let parameters = MuscleParameters {
            max_isometric_force: cx
                .f64_opt(f, "max_isometric_force")?
                .unwrap_or(d.max_isometric_force),
            optimal_fiber_length: cx
                .f64_opt(f, "optimal_fiber_length")?
                .unwrap_or(d.optimal_fiber_length),
            tendon_slack_length: cx
                .f64_opt(f, "tendon_slack_length")?
                .unwrap_or(d.tendon_slack_length),
            pennation_angle_at_optimal: cx
                .f64_opt(f, "pennation_angle_at_optimal")?
                .or(cx.f64_opt(f, "pennation_angle")?)
                .unwrap_or(d.pennation_angle_at_optimal),
            max_contraction_velocity: cx.f64_opt(f, "max_contraction_velocity")?.unwrap_or(10.0),
        };
        let rigid = cx.bool_opt(f, "ignore_tendon_compliance")?.unwrap_or(false);
        let tendon = if rigid || class == "RigidTendonMuscle" {
            TendonCompliance::Rigid
        } else {
            TendonCompliance::Compliant
        };
        let first_order = |ta: f64, td: f64, amin: f64| {
            ActivationDynamics::FirstOrder(FirstOrderActivation {
                activation_time_constant: ta,
                deactivation_time_constant: td,
                minimum_activation: amin,
            })
        };
        let (curves, activation, damping) = match class.as_str() {
            "Thelen2003Muscle"
            | "Thelen2003Muscle_Deprecated"
            | "Schutte1993Muscle_Deprecated"
            | "Delp1990Muscle_Deprecated" => {
                if class != "Thelen2003Muscle" {
                    self.report.warnings.push(format!(
                        "muscle `{name}`: deprecated class {class} mapped to Thelen2003 curves"
                    ));
                }
                let t = ThelenCurves::default();
                let c = ThelenCurves {
                    active_shape: cx.f64_opt(f, "KshapeActive")?.unwrap_or(t.active_shape),
                    passive_shape: cx.f64_opt(f, "KshapePassive")?.unwrap_or(t.passive_shape),
                    passive_strain_at_one_norm_force: cx
                        .f64_opt(f, "FmaxMuscleStrain")?
                        .unwrap_or(t.passive_strain_at_one_norm_force),
                    tendon_strain_at_one_norm_force: cx
                        .f64_opt(f, "FmaxTendonStrain")?
                        .unwrap_or(t.tendon_strain_at_one_norm_force),
                    velocity_shape: cx.f64_opt(f, "Af")?.unwrap_or(t.velocity_shape),
                    max_lengthening_force: cx
                        .f64_opt(f, "Flen")?
                        .unwrap_or(t.max_lengthening_force),
                    linear_extrapolation_threshold: cx
                        .f64_opt(f, "fv_linear_extrap_threshold")?
                        .unwrap_or(t.linear_extrapolation_threshold),
                };
                let a = FirstOrderActivation::default();
                (
                    CurveFamily::Thelen(c),
                    first_order(
                        cx.f64_opt(f, "activation_time_constant")?
                            .unwrap_or(a.activation_time_constant),
                        cx.f64_opt(f, "deactivation_time_constant")?
                            .unwrap_or(a.deactivation_time_constant),
                        cx.f64_opt(f, "minimum_activation")?
                            .unwrap_or(a.minimum_activation),
                    ),
                    0.0,
                )
            }
            "Millard2012EquilibriumMuscle" | "Millard2012AccelerationMuscle" => {
                let curves = MillardCurves::new(self.millard_curves(f)?)
                    .map_err(|e| cx.err(f, format!("Millard curves: {e}")))?;
                (
                    CurveFamily::Millard(curves),
                    first_order(
                        cx.f64_opt(f, "activation_time_constant")?.unwrap_or(0.01),
                        cx.f64_opt(f, "deactivation_time_constant")?.unwrap_or(0.04),
                        cx.f64_opt(f, "minimum_activation")?.unwrap_or(0.01),
                    ),
                    cx.f64_opt(f, "fiber_damping")?.unwrap_or(0.1),
                )
            }
            "DeGrooteFregly2016Muscle" => {
                let a = DeGrooteActivation::default();
                (
                    CurveFamily::DeGroote(DeGrooteCurves::default()),
                    ActivationDynamics::DeGroote(DeGrooteActivation {
                        activation_time_constant: cx
                            .f64_opt(f, "activation_time_constant")?
                            .unwrap_or(a.activation_time_constant),
                        deactivation_time_constant: cx
                            .f64_opt(f, "deactivation_time_constant")?
                            .unwrap_or(a.deactivation_time_constant),
                        smoothing: a.smoothing,
                    }),
                    cx.f64_opt(f, "fiber_damping")?.unwrap_or(0.0),
                )
            }
            _ => {
                self.report.warnings.push(format!(
                    "muscle `{name}`: {class} mapped to De Groote curves with a rigid tendon"
                ));
                (
                    CurveFamily::DeGroote(DeGrooteCurves::default()),
                    ActivationDynamics::default(),
                    0.0,
                )
            }
        };
        let spec = MusculotendonSpec {
            name: name.clone(),
            parameters,
            curves,
            tendon,
            activation,
            fiber_damping: damping,
            maximum_pennation_angle: cx
                .f64_opt(f, "maximum_pennation_angle")?
                .unwrap_or(0.1_f64.acos()),
        };
        // validate now so errors name the element
        muscle::Musculotendon::from_spec(spec.clone()).map_err(|e| cx.err(f, e.to_string()))?;
        let gp =
            child(f, "GeometryPath").ok_or_else(|| cx.err(f, "muscle without <GeometryPath>"))?;
        let mut points = Vec::new();
        for p in set_objects(gp, "PathPointSet") {
            points.push(self.path_point(p)?);
        }
        if points.len() < 2 {
            return Err(cx.err(
                gp,
                format!("a path needs at least 2 points, found {}", points.len()),
            ));
        }
        let mut wraps = Vec::new();
        for w in set_objects(gp, "PathWrapSet") {
            let wrap_object = cx
                .text(w, "wrap_object")
                .filter(|s| !s.is_empty())
                .ok_or_else(|| cx.err(w, "missing <wrap_object>"))?
                .to_string();
            let range = match cx.f64_array::<2>(w, "range")? {
                Some([a, b]) => [a as i64, b as i64],
                None => [-1, -1],
            };
            wraps.push(PathWrapDescription {
                wrap_object,
                method: cx.text(w, "method").unwrap_or("hybrid").to_string(),
                range,
            });
        }
        // OpenSim's `Muscle::updateFromXMLNode`: in files older than 30513 a muscle's
        // min_control of 0 (max_control of 1) is taken as never updated and dropped, so the
        // class default applies (UPAT v3's Millard muscles: 0 in the file, 0.01 in use)
        let old_file = self.version < 30513;
        let min_control = cx
            .f64_or_inf(f, "min_control")?
            .filter(|&v| !(old_file && v == 0.0))
            .unwrap_or(default_min_control(&class));
        let max_control = cx.f64_or_inf(f, "max_control")?.unwrap_or(1.0);
        Ok(MuscleDescription {
            name,
            class,
            applies_force: applies,
            spec,
            control_range: [min_control, max_control],
            path: PathDescription { points, wraps },
        })
    }

    /// The four Millard curve sub-objects; absent properties take OpenSim's defaults, and
    /// empty optional ones OpenSim's derived values (fibre stiffness 2/(ε₁ − ε₀) at one
    /// normalised force, 0.2 at low force, curviness 0.75; tendon stiffness 1.375/ε₀, toe-end
    /// force 2/3, curviness 0.5).
    fn millard_curves(&mut self, f: Node<'a, 'i>) -> Result<muscle::MillardCurveParameters> {
        let cx = self.cx;
        let mut p = muscle::MillardCurveParameters::default();
        // sets `value` from a non-empty <tag>; false when absent or empty
        let get = |node: Option<Node<'a, 'i>>, tag: &str, value: &mut f64| -> Result<bool> {
            let Some(n) = node else { return Ok(false) };
            match cx.text(n, tag) {
                Some(t) if !t.is_empty() => {
                    *value = cx.f64_req(n, tag)?;
                    Ok(true)
                }
                _ => Ok(false),
            }
        };
        let a = child(f, "ActiveForceLengthCurve");
        let al = &mut p.active_force_length;
        get(
            a,
            "min_norm_active_fiber_length",
            &mut al.min_norm_active_fiber_length,
        )?;
        get(
            a,
            "transition_norm_fiber_length",
            &mut al.transition_norm_fiber_length,
        )?;
        get(
            a,
            "max_norm_active_fiber_length",
            &mut al.max_norm_active_fiber_length,
        )?;
        get(
            a,
            "shallow_ascending_slope",
            &mut al.shallow_ascending_slope,
        )?;
        get(a, "minimum_value", &mut al.minimum_value)?;
        let v = child(f, "ForceVelocityCurve");
        let fv = &mut p.force_velocity;
        get(
            v,
            "concentric_slope_at_vmax",
            &mut fv.concentric_slope_at_vmax,
        )?;
        get(
            v,
            "concentric_slope_near_vmax",
            &mut fv.concentric_slope_near_vmax,
        )?;
        get(v, "isometric_slope", &mut fv.isometric_slope)?;
        get(
            v,
            "eccentric_slope_at_vmax",
            &mut fv.eccentric_slope_at_vmax,
        )?;
        get(
            v,
            "eccentric_slope_near_vmax",
            &mut fv.eccentric_slope_near_vmax,
        )?;
        get(
            v,
            "max_eccentric_velocity_force_multiplier",
            &mut fv.max_eccentric_velocity_force_multiplier,
        )?;
        get(v, "concentric_curviness", &mut fv.concentric_curviness)?;
        get(v, "eccentric_curviness", &mut fv.eccentric_curviness)?;
        let l = child(f, "FiberForceLengthCurve");
        let fl = &mut p.fiber_force_length;
        get(l, "strain_at_zero_force", &mut fl.strain_at_zero_force)?;
        get(
            l,
            "strain_at_one_norm_force",
            &mut fl.strain_at_one_norm_force,
        )?;
        if !get(l, "stiffness_at_low_force", &mut fl.stiffness_at_low_force)? {
            fl.stiffness_at_low_force = 0.2;
        }
        if !get(
            l,
            "stiffness_at_one_norm_force",
            &mut fl.stiffness_at_one_norm_force,
        )? {
            fl.stiffness_at_one_norm_force =
                2.0 / (fl.strain_at_one_norm_force - fl.strain_at_zero_force);
        }
        if !get(l, "curviness", &mut fl.curviness)? {
            fl.curviness = 0.75;
        }
        let t = child(f, "TendonForceLengthCurve");
        let tl = &mut p.tendon_force_length;
        get(
            t,
            "strain_at_one_norm_force",
            &mut tl.strain_at_one_norm_force,
        )?;
        if !get(
            t,
            "stiffness_at_one_norm_force",
            &mut tl.stiffness_at_one_norm_force,
        )? {
            tl.stiffness_at_one_norm_force = 1.375 / tl.strain_at_one_norm_force;
        }
        if !get(t, "norm_force_at_toe_end", &mut tl.norm_force_at_toe_end)? {
            tl.norm_force_at_toe_end = 2.0 / 3.0;
        }
        if !get(t, "curviness", &mut tl.curviness)? {
            tl.curviness = 0.5;
        }
        Ok(p)
    }

    fn path_point(&mut self, p: Node<'a, 'i>) -> Result<PathPointDescription> {
        let cx = self.cx;
        let name = name_of(p);
        let socket = self
            .socket(p, "socket_parent_frame")
            .or_else(|| cx.text(p, "body").map(str::to_string))
            .ok_or_else(|| cx.err(p, "path point without <socket_parent_frame> or <body>"))?;
        let placed = self.resolve(&socket, p)?;
        let local = cx.f64_array::<3>(p, "location")?.unwrap_or_default();
        let coordinate_of = |tag: &str| -> Option<String> {
            cx.text(p, &format!("socket_{tag}"))
                .or_else(|| cx.text(p, &format!("socket_{tag}_connectee_name")))
                .or_else(|| cx.text(p, tag))
                .filter(|s| !s.is_empty())
                .map(|s| s.rsplit('/').next().unwrap_or(s).to_string())
        };
        let kind = match p.tag_name().name() {
            "PathPoint" => PathPointKind::Fixed,
            "ConditionalPathPoint" => {
                let coordinate = coordinate_of("coordinate")
                    .ok_or_else(|| cx.err(p, "ConditionalPathPoint without a coordinate"))?;
                let range = cx
                    .f64_array::<2>(p, "range")?
                    .ok_or_else(|| cx.err(p, "missing <range>"))?;
                PathPointKind::Conditional { coordinate, range }
            }
            "MovingPathPoint" => {
                let mut components: [Option<MovingComponent>; 3] = [None, None, None];
                for (k, axis) in ["x", "y", "z"].iter().enumerate() {
                    let tag = format!("{axis}_location");
                    if let Some(n) = child(p, &tag) {
                        let function = self
                            .function_in(n)?
                            .ok_or_else(|| cx.err(n, "no function inside"))?;
                        let coordinate = coordinate_of(&format!("{axis}_coordinate"))
                            .ok_or_else(|| cx.err(p, format!("{tag} has no {axis}_coordinate")))?;
                        components[k] = Some(MovingComponent {
                            coordinate,
                            function,
                        });
                    }
                }
                PathPointKind::Moving { components }
            }
            _ => return Err(cx.unsupported(p, "path point")),
        };
        // points are stored in the body frame
        let location: [f64; 3] = match kind {
            PathPointKind::Moving { .. } if placed.body_from_frame != Isometry3::identity() => {
                return Err(cx.err(p, "a MovingPathPoint on an offset frame is not supported"));
            }
            _ => (placed.body_from_frame * nalgebra::Point3::from(Vector3::from(local)))
                .coords
                .into(),
        };
        Ok(PathPointDescription {
            name,
            body: placed.body,
            location,
            kind,
        })
    }

    fn markers(&mut self, model: Node<'a, 'i>) -> Result<Vec<MarkerDescription>> {
        let cx = self.cx;
        let mut out = Vec::new();
        for m in set_objects(model, "MarkerSet") {
            let socket = self
                .socket(m, "socket_parent_frame")
                .or_else(|| cx.text(m, "body").map(str::to_string))
                .ok_or_else(|| cx.err(m, "marker without a frame"))?;
            let placed = self.resolve(&socket, m)?;
            let local = cx.f64_array::<3>(m, "location")?.unwrap_or_default();
            out.push(MarkerDescription {
                name: name_of(m),
                body: placed.body,
                location: (placed.body_from_frame * nalgebra::Point3::from(Vector3::from(local)))
                    .coords
                    .into(),
                fixed: cx.bool_opt(m, "fixed")?.unwrap_or(false),
            });
        }
        Ok(out)
    }
}

const FUNCTIONS: &[&str] = &[
    "Constant",
    "LinearFunction",
    "SimmSpline",
    "NaturalCubicSpline",
    "PiecewiseLinearFunction",
    "PolynomialFunction",
    "MultiplierFunction",
];

const UNSUPPORTED_FUNCTIONS: &[&str] = &[
    "GCVSpline",
    "StepFunction",
    "Sine",
    "PiecewiseConstantFunction",
    "LinearFunctionMultiVariate",
    "FunctionBasedPath",
    "MultivariatePolynomialFunction",
    "ExpressionBasedFunction",
];

/// Component path of an element: the names of its named component ancestors, with OpenSim's
/// set names (`/bodyset/femur_r/…`, `/jointset/knee_r/femur_r_offset`).
fn component_path(n: Node) -> String {
    let mut parts = Vec::new();
    for a in n.ancestors().filter(|a| a.is_element()) {
        let tag = a.tag_name().name();
        match tag {
            "Model" | "OpenSimDocument" => break,
            "BodySet" | "JointSet" | "ForceSet" | "ConstraintSet" | "MarkerSet"
            | "ComponentSet" | "ControllerSet" => parts.push(tag.to_lowercase()),
            "Ground" => parts.push("ground".to_string()),
            _ => {
                if let Some(name) = a.attribute("name") {
                    parts.push(name.to_string());
                }
            }
        }
    }
    parts.reverse();
    format!("/{}", parts.join("/"))
}

/// `base` + relative `rel` (with `..`).
fn join_path(base: &str, rel: &str) -> String {
    let mut parts: Vec<&str> = base.split('/').filter(|s| !s.is_empty()).collect();
    for p in rel.split('/') {
        match p {
            "" | "." => {}
            ".." => {
                parts.pop();
            }
            _ => parts.push(p),
        }
    }
    format!("/{}", parts.join("/"))
}

/// Checks names across components (coordinates of couplers, path points and forces; wrap
/// objects of paths; group members).
fn validate_references(m: &OsimModel, path: &Path) -> Result<()> {
    let coord = |name: &str, context: String| -> Result<()> {
        if m.coordinates.iter().any(|c| c.name == name) {
            Ok(())
        } else {
            Err(MusculoskeletalError::UnknownReference {
                context,
                kind: "coordinate",
                name: name.to_string(),
            })
        }
    };
    let file = path.display();
    for c in &m.couplers {
        coord(&c.independent, format!("{file}: constraint `{}`", c.name))?;
        coord(&c.dependent, format!("{file}: constraint `{}`", c.name))?;
    }
    for f in &m.coordinate_forces {
        coord(&f.coordinate, format!("{file}: force `{}`", f.name))?;
    }
    for a in &m.actuators {
        if let Some(c) = &a.coordinate {
            coord(c, format!("{file}: actuator `{}`", a.name))?;
        }
    }
    for mu in &m.muscles {
        for p in &mu.path.points {
            let ctx = || format!("{file}: muscle `{}` point `{}`", mu.name, p.name);
            match &p.kind {
                PathPointKind::Fixed => {}
                PathPointKind::Conditional { coordinate, .. } => coord(coordinate, ctx())?,
                PathPointKind::Moving { components } => {
                    for c in components.iter().flatten() {
                        coord(&c.coordinate, ctx())?;
                    }
                }
            }
        }
        for w in &mu.path.wraps {
            if !m.wrap_objects.iter().any(|o| o.name == w.wrap_object) {
                return Err(MusculoskeletalError::UnknownReference {
                    context: format!("{file}: muscle `{}`", mu.name),
                    kind: "wrap object",
                    name: w.wrap_object.clone(),
                });
            }
        }
    }
    Ok(())
}
