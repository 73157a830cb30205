//! The serde model description (JSON or TOML): what a user writes. [`Model::new`] checks it
//! and builds the immutable [`Model`].
//!
//! [`Model::new`]: crate::Model::new
//! [`Model`]: crate::Model

use crate::Function;
use serde::{Deserialize, Serialize};

/// A whole model: bodies in any order (each names its parent), optional extra frames.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelDescription {
    /// Model name.
    #[serde(default)]
    pub name: String,
    /// Gravity in the world frame (m/s²). Default: (0, 0, −9.81).
    #[serde(default = "default_gravity")]
    pub gravity: [f64; 3],
    /// The bodies. Each has exactly one joint to its parent (`world` or another body).
    pub bodies: Vec<BodyDescription>,
    /// Extra frames fixed on bodies (each body also gets a frame named after it).
    #[serde(default)]
    pub frames: Vec<FrameDescription>,
}

fn default_gravity() -> [f64; 3] {
    [0.0, 0.0, -9.81]
}

/// One rigid body and the joint connecting it to its parent.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BodyDescription {
    /// Unique body name (`world` is reserved).
    pub name: String,
    /// Mass (kg), ≥ 0.
    pub mass: f64,
    /// Centre of mass in the body frame (m). Default: origin.
    #[serde(default)]
    pub com: [f64; 3],
    /// Inertia about the centre of mass in body axes (kg·m²), OpenSim order
    /// [Ixx, Iyy, Izz, Ixy, Ixz, Iyz]; must be positive semi-definite.
    pub inertia: [f64; 6],
    /// The joint to the parent.
    pub joint: JointDescription,
}

/// A joint: frame F fixed in the parent, frame M fixed in the child, and the motion of M in F.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JointDescription {
    /// Unique joint name.
    pub name: String,
    /// Parent body name, or `world`.
    pub parent: String,
    /// Joint kind and its parameters.
    #[serde(flatten)]
    pub kind: JointKindDescription,
    /// Pose of the joint frame F in the parent body frame. Default: identity.
    #[serde(default)]
    pub parent_offset: PoseDescription,
    /// Pose of the joint frame M in the child body frame. Default: identity.
    #[serde(default)]
    pub child_offset: PoseDescription,
    /// Coordinates. Revolute and prismatic joints: at most one (default: named after the
    /// joint). Planar: three (x, y, rz; default names `<joint>_x`, `_y`, `_rz`). Custom: all
    /// coordinates its axes use, including coupled ones. Spherical, free, weld: none.
    #[serde(default)]
    pub coordinates: Vec<CoordinateDescription>,
}

/// Joint kinds (serde tag `type`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum JointKindDescription {
    /// Rotation about a fixed axis of F (= of M). nq = nv = 1.
    Revolute {
        /// Axis (normalised when the model is built).
        axis: [f64; 3],
    },
    /// Translation along a fixed axis. nq = nv = 1.
    Prismatic {
        /// Axis (normalised when the model is built).
        axis: [f64; 3],
    },
    /// Rotation only; q is a unit quaternion (x, y, z, w), v the angular velocity in M. nq 4, nv 3.
    Spherical,
    /// Free motion; q = (position of M in F, quaternion (x, y, z, w)), v = (linear, angular)
    /// velocity of M expressed in M. nq 7, nv 6.
    Free,
    /// Rigid attachment. nq = nv = 0.
    Weld,
    /// Motion in the xy-plane of F; q = (x, y, θ about z), v = (vx, vy, ωz) in M. nq = nv = 3.
    Planar,
    /// OpenSim-style custom joint: three rotations (applied in order, each about its axis in
    /// the frame left by the previous rotation) then three translations along axes of F;
    /// each axis amount is a function of one coordinate of this joint (or constant).
    Custom {
        /// Exactly six axes: rotation1..3, translation1..3.
        axes: Vec<TransformAxisDescription>,
    },
}

/// One custom-joint transform axis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TransformAxisDescription {
    /// Axis direction (normalised when built; ignored if the function is constant 0).
    pub axis: [f64; 3],
    /// The coordinate the function reads, or none for a constant.
    #[serde(default)]
    pub coordinate: Option<String>,
    /// The amount (rad or m) as a function of the coordinate.
    pub function: Function,
}

/// A generalised coordinate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CoordinateDescription {
    /// Unique coordinate name.
    pub name: String,
    /// Default value (rad or m), used by `neutral`. Default: 0.
    #[serde(default)]
    pub default: f64,
    /// Range [min, max] (rad or m). Default: unbounded.
    #[serde(default)]
    pub range: Option<[f64; 2]>,
    /// Locked flag (OpenSim `locked`). Default: false.
    #[serde(default)]
    pub locked: bool,
    /// If set, this coordinate is not a degree of freedom: its value is
    /// `function(independent)` (OpenSim's CoordinateCouplerConstraint), with the independent
    /// coordinate in the same custom joint.
    #[serde(default)]
    pub coupled: Option<CouplingDescription>,
}

/// A dependent coordinate's definition.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CouplingDescription {
    /// The independent coordinate's name.
    pub independent: String,
    /// dependent = function(independent).
    pub function: Function,
}

/// A rigid pose: translation (m) and rotation as a quaternion (x, y, z, w), normalised when built.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PoseDescription {
    /// Translation (m). Default: zero.
    #[serde(default)]
    pub translation: [f64; 3],
    /// Rotation quaternion (x, y, z, w). Default: identity.
    #[serde(default = "identity_quaternion")]
    pub rotation: [f64; 4],
}

fn identity_quaternion() -> [f64; 4] {
    [0.0, 0.0, 0.0, 1.0]
}

impl Default for PoseDescription {
    fn default() -> Self {
        Self {
            translation: [0.0; 3],
            rotation: identity_quaternion(),
        }
    }
}

/// A named frame fixed on a body.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FrameDescription {
    /// Unique frame name (distinct from body names too).
    pub name: String,
    /// The body it is fixed on.
    pub body: String,
    /// Pose of the frame in the body frame.
    #[serde(default)]
    pub placement: PoseDescription,
}
