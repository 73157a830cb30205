//! The immutable [`Model`]: topology in depth-first (pre-order) numbering, joint models,
//! placements and inertias, coordinates and frames.

use crate::description::*;
use crate::joint::{AxisInput, CustomJoint, JointKind, TransformAxis};
use crate::spatial::{Inertia, Transform};
use crate::{Function, SkeletonError};
use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};
use std::collections::HashMap;

/// Index of the world body (the root, fixed).
pub const WORLD: usize = 0;
/// Marker for "no parent degree of freedom" in [`Model::dof_parent`].
pub const NO_DOF: usize = usize::MAX;

/// A generalised coordinate of the model.
#[derive(Debug, Clone, PartialEq)]
pub struct Coordinate {
    /// Name.
    pub name: String,
    /// Index of the body whose joint owns it.
    pub body: usize,
    /// Index into q (and v: these joints have nq = nv) for independent coordinates; `None`
    /// for coupled (dependent) coordinates, which are functions of another coordinate.
    pub q_index: Option<usize>,
    /// Default value (rad or m).
    pub default: f64,
    /// Range [min, max] (rad or m); unbounded ends are ±∞.
    pub range: [f64; 2],
    /// OpenSim's locked flag (recorded; see [`Model::lock_velocities`]).
    pub locked: bool,
}

/// A named frame fixed on a body.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Name (body frames are named after their body; `world` is the world frame).
    pub name: String,
    /// The body it is fixed on.
    pub body: usize,
    /// Pose of the frame in the body's description frame B.
    pub body_from_frame: Transform,
    /// Pose of the frame in the body's joint frame M (the internal body frame).
    pub(crate) joint_from_frame: Transform,
}

/// An articulated rigid-body tree, immutable once built.
///
/// Bodies are numbered depth-first (pre-order) from the world (index 0) whatever the order
/// of the description, so each subtree is contiguous and `parent(i) < i`. Every body `i ≥ 1`
/// has one joint to `parent(i)`; its degrees of freedom are `idx_v(i)..idx_v(i) + nv_joint(i)`
/// in v and `idx_q(i)..` in q.
///
/// Internally each body's quantities are expressed in its joint's child frame M (the
/// Pinocchio "joint frame"); [`Frame`]s and `body_from_joint` convert to the description's
/// body frame B.
///
/// Serialises as its [`ModelDescription`]; deserialising runs all the checks of [`Model::new`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "ModelDescription", into = "ModelDescription")]
pub struct Model {
    pub(crate) description: ModelDescription,
    pub(crate) gravity: Vector3<f64>,
    pub(crate) nq: usize,
    pub(crate) nv: usize,
    pub(crate) body_names: Vec<String>,
    pub(crate) joint_names: Vec<String>,
    pub(crate) parent: Vec<usize>,
    pub(crate) joints: Vec<JointKind>,
    /// parent's M frame ← this joint's F frame
    pub(crate) joint_placement: Vec<Transform>,
    /// inertia expressed in M
    pub(crate) inertia: Vec<Inertia>,
    /// B ← M
    pub(crate) body_from_joint: Vec<Transform>,
    pub(crate) idx_q: Vec<usize>,
    pub(crate) idx_v: Vec<usize>,
    pub(crate) dof_parent: Vec<usize>,
    pub(crate) dof_body: Vec<usize>,
    /// offsets of each dof's packed row (its chain of ancestors, itself first), length nv + 1
    pub(crate) dof_row_offset: Vec<usize>,
    pub(crate) subtree_end: Vec<usize>,
    pub(crate) description_index: Vec<usize>,
    pub(crate) coordinates: Vec<Coordinate>,
    pub(crate) frames: Vec<Frame>,
}

impl TryFrom<ModelDescription> for Model {
    type Error = SkeletonError;
    fn try_from(d: ModelDescription) -> Result<Self, SkeletonError> {
        Model::new(d)
    }
}

impl From<Model> for ModelDescription {
    fn from(m: Model) -> Self {
        m.description
    }
}

fn pose(p: &PoseDescription, element: &str) -> Result<Transform, SkeletonError> {
    let bad = |what, value| SkeletonError::InvalidParameter {
        element: element.to_string(),
        what,
        value,
    };
    if let Some(v) = p
        .translation
        .iter()
        .chain(p.rotation.iter())
        .find(|v| !v.is_finite())
    {
        return Err(bad("pose entry (not finite)", *v));
    }
    let [x, y, z, w] = p.rotation;
    let n = (x * x + y * y + z * z + w * w).sqrt();
    if n < 1e-12 {
        return Err(bad("pose quaternion (zero norm)", n));
    }
    let q = UnitQuaternion::new_normalize(Quaternion::new(w, x, y, z));
    Ok(Transform::new(
        q.to_rotation_matrix().into_inner(),
        Vector3::from(p.translation),
    ))
}

fn unit_axis(a: &[f64; 3], element: &str) -> Result<Vector3<f64>, SkeletonError> {
    let v = Vector3::from(*a);
    let n = v.norm();
    if !n.is_finite() || n < 1e-12 {
        return Err(SkeletonError::InvalidParameter {
            element: element.to_string(),
            what: "axis (zero or non-finite length)",
            value: n,
        });
    }
    Ok(v / n)
}

impl Model {
    /// Checks a description and builds the model (depth-first renumbering included).
    ///
    /// # Errors
    /// Duplicate names, unknown parents, cycles, negative masses or indefinite inertias, invalid
    /// axes, poses, splines or coordinate lists: each names the element and the value.
    pub fn new(desc: ModelDescription) -> Result<Model, SkeletonError> {
        let nb_desc = desc.bodies.len();
        // names
        let mut body_of: HashMap<&str, usize> = HashMap::new();
        let mut joint_seen: HashMap<&str, ()> = HashMap::new();
        for (k, b) in desc.bodies.iter().enumerate() {
            if b.name == "world" || body_of.insert(b.name.as_str(), k).is_some() {
                return Err(SkeletonError::DuplicateName {
                    kind: "body",
                    name: b.name.clone(),
                });
            }
            if joint_seen.insert(b.joint.name.as_str(), ()).is_some() {
                return Err(SkeletonError::DuplicateName {
                    kind: "joint",
                    name: b.joint.name.clone(),
                });
            }
        }
        // parents (None = world) and children lists in description order
        let mut children: Vec<Vec<usize>> = vec![Vec::new(); nb_desc + 1];
        for (k, b) in desc.bodies.iter().enumerate() {
            let p = if b.joint.parent == "world" {
                0
            } else {
                match body_of.get(b.joint.parent.as_str()) {
                    Some(&p) => p + 1,
                    None => {
                        return Err(SkeletonError::UnknownParent {
                            body: b.name.clone(),
                            joint: b.joint.name.clone(),
                            parent: b.joint.parent.clone(),
                        });
                    }
                }
            };
            children[p].push(k + 1);
        }
        // depth-first pre-order from the world
        let mut order: Vec<usize> = Vec::with_capacity(nb_desc); // description indices
        let mut stack: Vec<usize> = children[0].iter().rev().copied().collect();
        while let Some(n) = stack.pop() {
            order.push(n - 1);
            stack.extend(children[n].iter().rev().copied());
        }
        if order.len() < nb_desc {
            let mut seen = vec![false; nb_desc];
            order.iter().for_each(|&k| seen[k] = true);
            let k = seen.iter().position(|s| !s).unwrap_or(0);
            return Err(SkeletonError::Cycle {
                body: desc.bodies[k].name.clone(),
            });
        }
        let mut new_index = vec![0usize; nb_desc];
        for (i, &k) in order.iter().enumerate() {
            new_index[k] = i + 1;
        }

        let gravity = Vector3::from(desc.gravity);
        if let Some(g) = gravity.iter().find(|g| !g.is_finite()) {
            return Err(SkeletonError::InvalidParameter {
                element: "model".into(),
                what: "gravity",
                value: *g,
            });
        }

        let n = nb_desc + 1;
        let mut m = Model {
            description: desc.clone(),
            gravity,
            nq: 0,
            nv: 0,
            body_names: vec!["world".to_string()],
            joint_names: vec!["world".to_string()],
            parent: vec![0],
            joints: vec![JointKind::Weld],
            joint_placement: vec![Transform::identity()],
            inertia: vec![Inertia {
                mass: 0.0,
                com: Vector3::zeros(),
                inertia_com: Matrix3::zeros(),
            }],
            body_from_joint: vec![Transform::identity()],
            idx_q: vec![0],
            idx_v: vec![0],
            dof_parent: Vec::new(),
            dof_body: Vec::new(),
            dof_row_offset: vec![0],
            subtree_end: vec![n; n],
            description_index: vec![usize::MAX],
            coordinates: Vec::new(),
            frames: Vec::new(),
        };
        let mut coord_names: HashMap<String, ()> = HashMap::new();
        for &k in &order {
            let b = &desc.bodies[k];
            let j = &b.joint;
            let i = m.body_names.len();
            let parent = if j.parent == "world" {
                0
            } else {
                new_index[body_of[j.parent.as_str()]]
            };
            // inertia checks
            if !(b.mass.is_finite() && b.mass >= 0.0) {
                return Err(SkeletonError::NonPositiveMass {
                    body: b.name.clone(),
                    value: b.mass,
                });
            }
            let [ixx, iyy, izz, ixy, ixz, iyz] = b.inertia;
            let ic = Matrix3::new(ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz);
            let min_eig = if ic.iter().all(|v| v.is_finite()) {
                ic.symmetric_eigenvalues().min()
            } else {
                f64::NAN
            };
            if min_eig.is_nan() || min_eig < 0.0 {
                return Err(SkeletonError::NonPositiveInertia {
                    body: b.name.clone(),
                    value: min_eig,
                });
            }
            let com = Vector3::from(b.com);
            if let Some(c) = com.iter().find(|c| !c.is_finite()) {
                return Err(SkeletonError::InvalidParameter {
                    element: format!("body `{}`", b.name),
                    what: "centre of mass",
                    value: *c,
                });
            }
            let el = format!("joint `{}`", j.name);
            let parent_from_f = pose(&j.parent_offset, &el)?;
            let body_from_m = pose(&j.child_offset, &el)?;
            let inertia_b = Inertia {
                mass: b.mass,
                com,
                inertia_com: ic,
            };
            let kind = build_kind(j, &el)?;
            // coordinates
            let (iq, iv) = (m.nq, m.nv);
            let coords = coordinate_list(j, &kind)?;
            for (c, q_index) in coords {
                if coord_names.insert(c.name.clone(), ()).is_some() {
                    return Err(SkeletonError::DuplicateName {
                        kind: "coordinate",
                        name: c.name.clone(),
                    });
                }
                let range = c.range.unwrap_or([f64::NEG_INFINITY, f64::INFINITY]);
                if !c.default.is_finite()
                    || range[0].is_nan()
                    || range[1].is_nan()
                    || range[0] > range[1]
                {
                    return Err(SkeletonError::InvalidParameter {
                        element: format!("coordinate `{}`", c.name),
                        what: "default or range",
                        value: c.default,
                    });
                }
                m.coordinates.push(Coordinate {
                    name: c.name.clone(),
                    body: i,
                    q_index: q_index.map(|l| iq + l),
                    default: c.default,
                    range,
                    locked: c.locked,
                });
            }
            let (nqj, nvj) = (kind.nq(), kind.nv());
            for d in 0..nvj {
                let p = if d > 0 {
                    iv + d - 1
                } else {
                    last_dof_of_ancestors(&m, parent)
                };
                m.dof_parent.push(p);
                m.dof_body.push(i);
            }
            m.body_names.push(b.name.clone());
            m.joint_names.push(j.name.clone());
            m.parent.push(parent);
            m.joints.push(kind);
            m.joint_placement
                .push(m.body_from_joint[parent].inverse().compose(&parent_from_f));
            m.inertia
                .push(inertia_b.transformed(&body_from_m.inverse()));
            m.body_from_joint.push(body_from_m);
            m.idx_q.push(iq);
            m.idx_v.push(iv);
            m.description_index.push(k);
            m.nq += nqj;
            m.nv += nvj;
        }
        // packed ancestor rows for the tree-sparse factorisation
        let mut depth = vec![0usize; m.nv];
        for k in 0..m.nv {
            let p = m.dof_parent[k];
            depth[k] = if p == NO_DOF { 0 } else { depth[p] + 1 };
            let last = m.dof_row_offset[k];
            m.dof_row_offset.push(last + depth[k] + 1);
        }
        // subtree ends (exclusive): pre-order makes subtrees contiguous
        for i in (1..n).rev() {
            let mut e = i + 1;
            while e < n && m.is_ancestor(i, e) {
                e = m.subtree_end[e];
            }
            m.subtree_end[i] = e;
        }
        m.subtree_end[0] = n;
        // frames: world, one per body, then the user's
        let mut frame_names: HashMap<String, ()> = HashMap::new();
        for i in 0..n {
            frame_names.insert(m.body_names[i].clone(), ());
            m.frames.push(Frame {
                name: m.body_names[i].clone(),
                body: i,
                body_from_frame: Transform::identity(),
                joint_from_frame: m.body_from_joint[i].inverse(),
            });
        }
        for f in &desc.frames {
            if frame_names.insert(f.name.clone(), ()).is_some() {
                return Err(SkeletonError::DuplicateName {
                    kind: "frame",
                    name: f.name.clone(),
                });
            }
            let body = m
                .body_index(&f.body)
                .ok_or_else(|| SkeletonError::UnknownFrame {
                    name: f.body.clone(),
                })?;
            let x = pose(&f.placement, &format!("frame `{}`", f.name))?;
            m.frames.push(Frame {
                name: f.name.clone(),
                body,
                body_from_frame: x,
                joint_from_frame: m.body_from_joint[body].inverse().compose(&x),
            });
        }
        Ok(m)
    }

    /// Parses a JSON [`ModelDescription`] and builds the model.
    ///
    /// # Errors
    /// [`SkeletonError::Json`] for syntax, or any error of [`Model::new`].
    pub fn from_json(text: &str) -> Result<Model, SkeletonError> {
        let d: ModelDescription = serde_json::from_str(text)?;
        Model::new(d)
    }

    /// Parses a TOML [`ModelDescription`] and builds the model.
    ///
    /// # Errors
    /// [`SkeletonError::Toml`] for syntax, or any error of [`Model::new`].
    pub fn from_toml(text: &str) -> Result<Model, SkeletonError> {
        let d: ModelDescription = toml::from_str(text)?;
        Model::new(d)
    }

    // Index getters below follow slice semantics: they panic on an index out of range
    // (bodies 0..=nbody, frames 0..frames().len()); the algorithms never do.

    /// The description the model was built from.
    pub fn description(&self) -> &ModelDescription {
        &self.description
    }
    /// Configuration size nq.
    pub fn nq(&self) -> usize {
        self.nq
    }
    /// Velocity size nv.
    pub fn nv(&self) -> usize {
        self.nv
    }
    /// Number of bodies, world excluded (bodies are indexed 1..=nbody; 0 is the world).
    pub fn nbody(&self) -> usize {
        self.body_names.len() - 1
    }
    /// Gravity in the world frame (m/s²).
    pub fn gravity(&self) -> Vector3<f64> {
        self.gravity
    }
    /// Body name (index 0 is `world`).
    pub fn body_name(&self, i: usize) -> &str {
        &self.body_names[i]
    }
    /// Joint name of body i.
    pub fn joint_name(&self, i: usize) -> &str {
        &self.joint_names[i]
    }
    /// Body index by name (`world` is 0).
    pub fn body_index(&self, name: &str) -> Option<usize> {
        self.body_names.iter().position(|n| n == name)
    }
    /// Parent body of body i (the world's parent is itself).
    pub fn parent(&self, i: usize) -> usize {
        self.parent[i]
    }
    /// Joint kind of body i.
    pub fn joint(&self, i: usize) -> &JointKind {
        &self.joints[i]
    }
    /// First index of body i's joint in q.
    pub fn idx_q(&self, i: usize) -> usize {
        self.idx_q[i]
    }
    /// First index of body i's joint in v.
    pub fn idx_v(&self, i: usize) -> usize {
        self.idx_v[i]
    }
    /// Parent of each degree of freedom (length nv; [`NO_DOF`] for roots): the previous dof
    /// of the same joint, or the last dof of the nearest moving ancestor.
    pub fn dof_parent(&self) -> &[usize] {
        &self.dof_parent
    }
    /// One past the last body of body i's subtree (subtrees are contiguous).
    pub fn subtree_end(&self, i: usize) -> usize {
        self.subtree_end[i]
    }
    /// Index in the description's `bodies` of body i (i ≥ 1).
    pub fn description_index(&self, i: usize) -> usize {
        self.description_index[i]
    }
    /// Spatial inertia of body i expressed in its joint frame M.
    pub fn inertia(&self, i: usize) -> &Inertia {
        &self.inertia[i]
    }
    /// Pose of body i's joint frame M in its description frame B.
    pub fn body_from_joint(&self, i: usize) -> &Transform {
        &self.body_from_joint[i]
    }
    /// Total mass (kg).
    pub fn total_mass(&self) -> f64 {
        self.inertia.iter().map(|i| i.mass).sum()
    }
    /// The coordinates.
    pub fn coordinates(&self) -> &[Coordinate] {
        &self.coordinates
    }
    /// The frames: `world` (index 0), one per body (index = body index), then the user's.
    pub fn frames(&self) -> &[Frame] {
        &self.frames
    }
    /// Frame index by name.
    pub fn frame_index(&self, name: &str) -> Option<usize> {
        self.frames.iter().position(|f| f.name == name)
    }
    /// True if body a is an ancestor of (or equal to) body b.
    pub fn is_ancestor(&self, a: usize, mut b: usize) -> bool {
        while b > a {
            b = self.parent[b];
        }
        a == b
    }
    /// Checks the depth-first invariants: parent(i) < i and contiguous subtrees.
    pub fn is_depth_first(&self) -> bool {
        (1..self.parent.len())
            .all(|i| self.parent[i] < i && (i..self.subtree_end[i]).all(|j| self.is_ancestor(i, j)))
            && self
                .dof_parent
                .iter()
                .enumerate()
                .all(|(k, &p)| p == NO_DOF || p < k)
    }
    /// Sets to zero the velocities of locked coordinates (v: length nv). The dynamics
    /// algorithms do not impose locks themselves.
    ///
    /// # Errors
    /// `v` not of length nv.
    pub fn lock_velocities(&self, v: &mut [f64]) -> Result<(), SkeletonError> {
        if v.len() != self.nv {
            return Err(SkeletonError::DimensionMismatch {
                what: "v",
                expected: self.nv,
                got: v.len(),
            });
        }
        for c in &self.coordinates {
            if let (true, Some(k)) = (c.locked, c.q_index) {
                let i = c.body;
                v[self.idx_v[i] + (k - self.idx_q[i])] = 0.0;
            }
        }
        Ok(())
    }
}

fn last_dof_of_ancestors(m: &Model, mut b: usize) -> usize {
    while b != 0 {
        let nv = m.joints[b].nv();
        if nv > 0 {
            return m.idx_v[b] + nv - 1;
        }
        b = m.parent[b];
    }
    NO_DOF
}

fn build_kind(j: &JointDescription, el: &str) -> Result<JointKind, SkeletonError> {
    Ok(match &j.kind {
        JointKindDescription::Revolute { axis } => JointKind::Revolute {
            axis: unit_axis(axis, el)?,
        },
        JointKindDescription::Prismatic { axis } => JointKind::Prismatic {
            axis: unit_axis(axis, el)?,
        },
        JointKindDescription::Spherical => JointKind::Spherical,
        JointKindDescription::Free => JointKind::Free,
        JointKindDescription::Weld => JointKind::Weld,
        JointKindDescription::Planar => JointKind::Planar,
        JointKindDescription::Custom { axes } => {
            if axes.len() != 6 {
                return Err(SkeletonError::InvalidJoint {
                    joint: j.name.clone(),
                    detail: format!("custom joint needs 6 axes, got {}", axes.len()),
                });
            }
            // independent coordinates are the degrees of freedom, in order
            let indep: Vec<&CoordinateDescription> = j
                .coordinates
                .iter()
                .filter(|c| c.coupled.is_none())
                .collect();
            let dof_of = |name: &str| indep.iter().position(|c| c.name == name);
            let mut built = Vec::with_capacity(6);
            for (k, a) in axes.iter().enumerate() {
                let input = match &a.coordinate {
                    None => AxisInput::None,
                    Some(name) => match dof_of(name) {
                        Some(d) => AxisInput::Dof(d),
                        None => {
                            let c = j.coordinates.iter().find(|c| &c.name == name).ok_or_else(
                                || SkeletonError::UnknownCoordinate {
                                    joint: j.name.clone(),
                                    coordinate: name.clone(),
                                },
                            )?;
                            // `find` above succeeded and it is not independent: it is coupled
                            let cp = c.coupled.as_ref().ok_or_else(|| {
                                SkeletonError::UnknownCoordinate {
                                    joint: j.name.clone(),
                                    coordinate: name.clone(),
                                }
                            })?;
                            let dof = dof_of(&cp.independent).ok_or_else(|| {
                                SkeletonError::UnknownCoordinate {
                                    joint: j.name.clone(),
                                    coordinate: cp.independent.clone(),
                                }
                            })?;
                            AxisInput::Coupled {
                                dof,
                                coupling: cp
                                    .function
                                    .compile(&format!("coordinate `{}` coupling", c.name))?,
                            }
                        }
                    },
                };
                let function = a.function.compile(&format!("{el} axis {k}"))?;
                let dir = match (&a.function, &input) {
                    (Function::Constant { value }, AxisInput::None)
                        if *value == 0.0 && Vector3::from(a.axis).norm() == 0.0 =>
                    {
                        Vector3::x()
                    }
                    _ => unit_axis(&a.axis, el)?,
                };
                built.push(TransformAxis {
                    dir,
                    function,
                    input,
                });
            }
            let axes: [TransformAxis; 6] =
                built.try_into().map_err(|_| SkeletonError::InvalidJoint {
                    joint: j.name.clone(),
                    detail: "axes".into(),
                })?;
            JointKind::Custom(Box::new(CustomJoint {
                axes,
                ndof: indep.len(),
            }))
        }
    })
}

/// The joint's coordinates with their local q index (None for coupled ones), filling in
/// default names.
fn coordinate_list(
    j: &JointDescription,
    kind: &JointKind,
) -> Result<Vec<(CoordinateDescription, Option<usize>)>, SkeletonError> {
    let named = |name: String| CoordinateDescription {
        name,
        default: 0.0,
        range: None,
        locked: false,
        coupled: None,
    };
    let bad = |detail: String| SkeletonError::InvalidJoint {
        joint: j.name.clone(),
        detail,
    };
    let cs = &j.coordinates;
    let plain = |n: usize| -> Result<(), SkeletonError> {
        if cs.iter().any(|c| c.coupled.is_some()) {
            return Err(bad("only custom joints may have coupled coordinates".into()));
        }
        if !cs.is_empty() && cs.len() != n {
            return Err(bad(format!("expected {n} coordinates, got {}", cs.len())));
        }
        Ok(())
    };
    Ok(match kind {
        JointKind::Revolute { .. } | JointKind::Prismatic { .. } => {
            plain(1)?;
            let c = cs.first().cloned().unwrap_or_else(|| named(j.name.clone()));
            vec![(c, Some(0))]
        }
        JointKind::Planar => {
            plain(3)?;
            if cs.is_empty() {
                ["x", "y", "rz"]
                    .iter()
                    .enumerate()
                    .map(|(k, s)| (named(format!("{}_{s}", j.name)), Some(k)))
                    .collect()
            } else {
                cs.iter()
                    .cloned()
                    .enumerate()
                    .map(|(k, c)| (c, Some(k)))
                    .collect()
            }
        }
        JointKind::Spherical | JointKind::Free | JointKind::Weld => {
            if !cs.is_empty() {
                return Err(bad(
                    "spherical, free and weld joints take no coordinates".into()
                ));
            }
            Vec::new()
        }
        JointKind::Custom(_) => {
            let mut k = 0;
            let mut out = Vec::new();
            for c in cs {
                if let Some(cp) = &c.coupled {
                    if !cs
                        .iter()
                        .any(|o| o.name == cp.independent && o.coupled.is_none())
                    {
                        return Err(SkeletonError::UnknownCoordinate {
                            joint: j.name.clone(),
                            coordinate: cp.independent.clone(),
                        });
                    }
                    out.push((c.clone(), None));
                } else {
                    out.push((c.clone(), Some(k)));
                    k += 1;
                }
            }
            out
        }
    })
}
