//! OpenSim `.osim` import into native, serde-described models.
//!
//! [`import`] reads a 4.x file (`Version` ≥ 30500: `JointSet`, `PhysicalOffsetFrame` sockets)
//! or a 3.x file (joints nested in their child body, `location_in_parent`), and returns an
//! [`OsimModel`]: the rigid-body tree as a [`skeleton::ModelDescription`] (every OpenSim
//! coordinate is a degree of freedom there, as in OpenSim's `InverseDynamicsSolver`, which
//! ignores constraints), the coordinates in OpenSim order, the coordinate couplers, wrap
//! objects, muscles with their geometry paths and musculotendon parameters, other actuators,
//! coordinate forces, groups and markers. Components the importer does not model are listed in
//! [`OsimModel::report`], never dropped silently.
//!
//! Conventions: OpenSim's `ground` is the skeleton's `world`; orientations are body-fixed XYZ
//! Euler angles (OpenSim's), converted to quaternions; SI units as in the file.

mod parse;

use serde::{Deserialize, Serialize};
use skeleton::{Function, ModelDescription, PoseDescription};

pub use parse::{import, import_str, read_force_set};

/// A model read from an `.osim` file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OsimModel {
    /// Model name.
    pub name: String,
    /// `OpenSimDocument` version (e.g. 40000, 30000).
    pub version: u32,
    /// The rigid-body tree (bodies, joints, offsets, all coordinates as degrees of freedom).
    pub skeleton: ModelDescription,
    /// Coordinates in OpenSim's order (joint order, then order within the joint).
    pub coordinates: Vec<CoordinateInfo>,
    /// `CoordinateCouplerConstraint`s: dependent = f(independent).
    pub couplers: Vec<CouplerDescription>,
    /// Wrap objects, on bodies or ground.
    pub wrap_objects: Vec<WrapObjectDescription>,
    /// Muscles (every class with a `GeometryPath` and Hill parameters).
    pub muscles: Vec<MuscleDescription>,
    /// Actuators that are not muscles (coordinate, point, torque actuators).
    pub actuators: Vec<ActuatorDescription>,
    /// `ExpressionBasedCoordinateForce`s.
    pub coordinate_forces: Vec<ExpressionForceDescription>,
    /// Force groups (`ForceSet/groups/ObjectGroup`).
    pub groups: Vec<GroupDescription>,
    /// Markers.
    pub markers: Vec<MarkerDescription>,
    /// What was not imported, and warnings.
    pub report: ImportReport,
}

/// Whether a coordinate is an angle or a length (decides degree conversion in motion files).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MotionType {
    /// An angle (rad).
    Rotational,
    /// A length (m).
    Translational,
}

/// One OpenSim coordinate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CoordinateInfo {
    /// Name.
    pub name: String,
    /// The joint that owns it.
    pub joint: String,
    /// Rotational or translational.
    pub motion_type: MotionType,
    /// `default_value` (rad or m).
    pub default_value: f64,
    /// `range` [min, max].
    pub range: [f64; 2],
    /// `locked`.
    pub locked: bool,
    /// `clamped`.
    pub clamped: bool,
}

/// `CoordinateCouplerConstraint`: `dependent = function(independent)`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CouplerDescription {
    /// Constraint name.
    pub name: String,
    /// Independent coordinate.
    pub independent: String,
    /// Dependent coordinate.
    pub dependent: String,
    /// The coupling function.
    pub function: Function,
}

/// Shape of a wrap object.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum WrapShape {
    /// `WrapSphere`.
    Sphere {
        /// Radius (m).
        radius: f64,
    },
    /// `WrapCylinder` (axis along local z).
    Cylinder {
        /// Radius (m).
        radius: f64,
        /// Length (m) along the axis (OpenSim wraps as if infinite).
        length: f64,
    },
    /// `WrapEllipsoid`.
    Ellipsoid {
        /// Semi-axes (m).
        dimensions: [f64; 3],
    },
    /// `WrapTorus` (axis along local z).
    Torus {
        /// Tube radius (m), OpenSim `inner_radius`.
        inner_radius: f64,
        /// Centre-line radius (m), OpenSim `outer_radius`.
        outer_radius: f64,
    },
}

/// OpenSim's `quadrant`: the half-space the wire must wrap in, or all.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Quadrant {
    /// No restriction.
    All,
    /// `+x`, `+y`, `+z` (axis 0, 1, 2).
    Positive(usize),
    /// `-x`, `-y`, `-z`.
    Negative(usize),
}

/// A wrap object fixed on a body.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WrapObjectDescription {
    /// Name (unique in the model).
    pub name: String,
    /// Body name (`ground` for the ground).
    pub body: String,
    /// Pose in the body frame.
    pub placement: PoseDescription,
    /// Shape.
    pub shape: WrapShape,
    /// Quadrant restriction.
    pub quadrant: Quadrant,
    /// `active`.
    pub active: bool,
}

/// Kinds of path point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum PathPointKind {
    /// `PathPoint`: fixed in its body.
    Fixed,
    /// `ConditionalPathPoint`: in the path only while the coordinate is within the range.
    Conditional {
        /// The coordinate.
        coordinate: String,
        /// [min, max] (rad or m).
        range: [f64; 2],
    },
    /// `MovingPathPoint`: each location component a function of a coordinate (or constant).
    Moving {
        /// x, y, z components.
        components: [Option<MovingComponent>; 3],
    },
}

/// One moving location component.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MovingComponent {
    /// The coordinate it reads.
    pub coordinate: String,
    /// Component (m) as a function of the coordinate.
    pub function: Function,
}

/// A path point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PathPointDescription {
    /// Name.
    pub name: String,
    /// Body it is fixed on (`ground` allowed).
    pub body: String,
    /// Location in the body frame (m); for moving points, the components without a function.
    pub location: [f64; 3],
    /// Fixed, conditional or moving.
    pub kind: PathPointKind,
}

/// A `PathWrap`: the wire may wrap over `wrap_object` between path points `range`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PathWrapDescription {
    /// The wrap object's name.
    pub wrap_object: String,
    /// OpenSim `method` (hybrid, midpoint, axial): recorded; our paths are geodesics.
    pub method: String,
    /// 1-based first and last path point (OpenSim's `range`; −1 −1 = the whole path).
    pub range: [i64; 2],
}

/// A muscle's geometry path.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PathDescription {
    /// Path points from origin to insertion.
    pub points: Vec<PathPointDescription>,
    /// Wraps in the order OpenSim applies them.
    pub wraps: Vec<PathWrapDescription>,
}

/// A muscle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MuscleDescription {
    /// Name.
    pub name: String,
    /// OpenSim class (`Thelen2003Muscle`, `Millard2012EquilibriumMuscle`, …).
    pub class: String,
    /// `appliesForce` (4.x) / not `isDisabled` (3.x).
    pub applies_force: bool,
    /// Hill model, mapped from the class's properties.
    pub spec: muscle::MusculotendonSpec,
    /// `min_control`, `max_control`.
    pub control_range: [f64; 2],
    /// The path.
    pub path: PathDescription,
}

/// An actuator that is not a muscle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ActuatorDescription {
    /// Name.
    pub name: String,
    /// OpenSim class (`CoordinateActuator`, `PointActuator`, `TorqueActuator`, …).
    pub class: String,
    /// Coordinate (CoordinateActuator).
    pub coordinate: Option<String>,
    /// Body (PointActuator) or first body (TorqueActuator).
    pub body: Option<String>,
    /// `optimal_force`.
    pub optimal_force: f64,
    /// `min_control`, `max_control`.
    pub control_range: [f64; 2],
    /// `appliesForce`.
    pub applies_force: bool,
    /// PointActuator: `point` (m) and `point_is_global` (else in the body frame).
    #[serde(default)]
    pub point: Option<([f64; 3], bool)>,
    /// PointActuator: `direction` and `force_is_global`; TorqueActuator: `axis` and
    /// `torque_is_global` (else in the first body's frame). Normalised when applied.
    #[serde(default)]
    pub direction: Option<([f64; 3], bool)>,
    /// TorqueActuator: `bodyB`, which receives the opposite torque.
    #[serde(default)]
    pub body_b: Option<String>,
}

/// `ExpressionBasedCoordinateForce`: generalized force `expression(q, qdot)` on a coordinate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ExpressionForceDescription {
    /// Name.
    pub name: String,
    /// The coordinate.
    pub coordinate: String,
    /// The formula in `q` and `qdot`.
    pub expression: String,
}

/// A named group of forces.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GroupDescription {
    /// Name.
    pub name: String,
    /// Member names.
    pub members: Vec<String>,
}

/// A marker.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MarkerDescription {
    /// Name.
    pub name: String,
    /// Body (`ground` allowed).
    pub body: String,
    /// Location in the body frame (m).
    pub location: [f64; 3],
    /// `fixed` flag.
    pub fixed: bool,
}

/// A component that was not imported.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct SkippedComponent {
    /// OpenSim class.
    pub class: String,
    /// Its name, if any.
    pub name: String,
    /// Element path.
    pub element: String,
    /// Line in the file.
    pub line: u32,
    /// Why it was skipped.
    pub reason: String,
}

/// The import report: skipped components and warnings.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct ImportReport {
    /// Components not imported.
    pub skipped: Vec<SkippedComponent>,
    /// Mappings that change meaning slightly (older muscle classes, curve parameters not
    /// represented …).
    pub warnings: Vec<String>,
}

impl OsimModel {
    /// The coordinate with this name.
    pub fn coordinate(&self, name: &str) -> Option<&CoordinateInfo> {
        self.coordinates.iter().find(|c| c.name == name)
    }

    /// The muscle with this name.
    pub fn muscle(&self, name: &str) -> Option<&MuscleDescription> {
        self.muscles.iter().find(|m| m.name == name)
    }
}
