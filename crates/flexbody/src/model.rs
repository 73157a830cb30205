//! Model descriptions (serde) of planar rigid–flexible multibody systems in absolute
//! coordinates: bodies, markers (body points), constraints and forces.
//!
//! Coordinates: a rigid body has (x, y, θ) of its centre of mass; a floating-frame flexible
//! body has (R_x, R_y, θ) of its reference frame followed by its elastic coordinates q_f
//! (nodal DOFs left free by the reference conditions, or modal amplitudes).

use serde::{Deserialize, Serialize};

use crate::beam::StraightBeam;
use crate::function::TimeFunction;

/// A planar rigid body, frame at the centre of mass.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RigidBody {
    /// Name used in errors and results.
    pub name: String,
    /// Mass (kg), > 0.
    pub mass: f64,
    /// Moment of inertia about the centre of mass, out of plane (kg·m²), > 0.
    pub inertia: f64,
    /// Initial position of the centre of mass (m).
    pub position: [f64; 2],
    /// Initial angle (rad).
    pub angle: f64,
    /// Initial velocity of the centre of mass (m/s).
    pub velocity: [f64; 2],
    /// Initial angular velocity (rad/s).
    pub angular_velocity: f64,
}

/// A nodal DOF of a planar beam node.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum NodeDof {
    /// Axial displacement u_x (body frame).
    Axial,
    /// Transverse displacement u_y (body frame).
    Transverse,
    /// Section rotation θ_z.
    Rotation,
}

impl NodeDof {
    /// Index within the node's three planar DOFs.
    pub fn index(self) -> usize {
        match self {
            Self::Axial => 0,
            Self::Transverse => 1,
            Self::Rotation => 2,
        }
    }
}

/// How the floating reference frame is attached to the deformation: the nodal DOFs held at
/// zero (which removes the rigid-body modes from q_f).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum ReferenceConditions {
    /// Tangent frame: all three DOFs of `node` are zero (clamped-free modes).
    Clamped {
        /// The clamped node (usually 0).
        node: usize,
    },
    /// Chord frame: axial and transverse DOFs of `first` and the transverse DOF of `last` are
    /// zero (pinned–pinned modes).
    Chord {
        /// Node at the frame origin.
        first: usize,
        /// Node on the frame's x axis.
        last: usize,
    },
    /// Any list of (node, DOF) held at zero.
    Custom(Vec<(usize, NodeDof)>),
}

/// Optional reduction of the elastic coordinates.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Reduction {
    /// All nodal DOFs left by the reference conditions.
    None,
    /// The lowest `count` normal modes of the beam with the reference conditions applied
    /// (clamped–free modes for [`ReferenceConditions::Clamped`]).
    Modes {
        /// Number of modes kept.
        count: usize,
    },
    /// Craig–Bampton: static constraint modes of the `interface` nodes (all three DOFs each)
    /// plus `count` fixed-interface normal modes.
    CraigBampton {
        /// Boundary nodes whose DOFs stay physical (besides the reference conditions).
        interface: Vec<usize>,
        /// Number of fixed-interface modes kept.
        count: usize,
    },
}

/// A floating-frame-of-reference flexible body: a straight Timoshenko beam along the body x
/// axis from (0, 0) to (L, 0), deformation `r = R + A (ū₀ + S q_f)`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FlexibleBody {
    /// Name used in errors and results.
    pub name: String,
    /// Beam geometry, mesh and section.
    pub beam: StraightBeam,
    /// Reference conditions of the floating frame.
    pub reference: ReferenceConditions,
    /// Modal reduction (default: none).
    pub reduction: Reduction,
    /// Include the quadratic axial strain ε̄ = u′ + ½ v′² (element-averaged; geometric /
    /// centrifugal stiffening). Without it the linear FFRF model misses stiffening and
    /// diverges in fast rotation. It needs the axial nodal DOFs to represent foreshortening:
    /// with [`Reduction::Modes`] keep enough axial modes or it locks (over-stiffens).
    pub geometric_stiffening: bool,
    /// Stiffness-proportional (Rayleigh) damping coefficient β (s): damping force β K q̇_f.
    pub stiffness_damping: f64,
    /// Initial frame position (m).
    pub position: [f64; 2],
    /// Initial frame angle (rad).
    pub angle: f64,
    /// Initial frame velocity (m/s).
    pub velocity: [f64; 2],
    /// Initial frame angular velocity (rad/s).
    pub angular_velocity: f64,
}

/// A body of the system.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Body {
    /// Rigid body.
    Rigid(RigidBody),
    /// Floating-frame flexible beam body.
    Flexible(FlexibleBody),
}

impl Body {
    /// The body's name.
    pub fn name(&self) -> &str {
        match self {
            Self::Rigid(b) => &b.name,
            Self::Flexible(b) => &b.name,
        }
    }
}

/// Where a marker sits on its body.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Point {
    /// A point fixed in the body (reference) frame (m); on a flexible body it follows the
    /// frame, not the deformation.
    Local([f64; 2]),
    /// A node of a flexible body (follows the deformation; its angle includes the section
    /// rotation).
    Node(usize),
}

/// A body point with an orientation: ground (`body = None`) or a point of a body.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Marker {
    /// Body index into [`ModelDescription::bodies`], `None` for ground.
    pub body: Option<usize>,
    /// The point.
    pub point: Point,
}

impl Marker {
    /// A ground point (m).
    pub fn ground(x: f64, y: f64) -> Self {
        Self {
            body: None,
            point: Point::Local([x, y]),
        }
    }
    /// A point fixed in body `body` at (x, y) in its frame (m).
    pub fn local(body: usize, x: f64, y: f64) -> Self {
        Self {
            body: Some(body),
            point: Point::Local([x, y]),
        }
    }
    /// Node `node` of flexible body `body`.
    pub fn node(body: usize, node: usize) -> Self {
        Self {
            body: Some(body),
            point: Point::Node(node),
        }
    }
}

/// Kinematic constraints `C(q, t) = 0`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum ConstraintKind {
    /// Revolute (pin) joint: the two markers coincide (2 equations).
    Revolute {
        /// First side.
        a: Marker,
        /// Second side.
        b: Marker,
    },
    /// Fixed joint: coincident markers and α_b − α_a = `angle` (3 equations).
    Fixed {
        /// First side.
        a: Marker,
        /// Second side.
        b: Marker,
        /// Relative angle (rad).
        angle: f64,
    },
    /// Prismatic joint: b moves along `axis` (in a's frame) through a, with α_b − α_a =
    /// `angle` (2 equations).
    Prismatic {
        /// Guide side.
        a: Marker,
        /// Slider side.
        b: Marker,
        /// Sliding direction in a's frame (need not be unit).
        axis: [f64; 2],
        /// Relative angle (rad).
        angle: f64,
    },
    /// Slot joint (point on line): b stays on the line through a along `axis` (1 equation).
    PointOnLine {
        /// Line side.
        a: Marker,
        /// Point side.
        b: Marker,
        /// Line direction in a's frame.
        axis: [f64; 2],
    },
    /// Driving constraint on a relative angle: α_b − α_a − f(t) = 0.
    AngleDriver {
        /// Reference side.
        a: Marker,
        /// Driven side.
        b: Marker,
        /// Prescribed relative angle (rad).
        function: TimeFunction,
    },
    /// Driving constraint on a point: dᵀ r_p − f(t) = 0 (e.g. `r_p − v t − c = 0`).
    PointDriver {
        /// The driven point.
        marker: Marker,
        /// World direction d (normalised internally).
        direction: [f64; 2],
        /// Prescribed position (m).
        function: TimeFunction,
    },
    /// Driving constraint on one generalised coordinate of a body: q_i − f(t) = 0.
    CoordinateDriver {
        /// Body index.
        body: usize,
        /// Coordinate index within the body (0 = x, 1 = y, 2 = θ, 3.. = elastic).
        coordinate: usize,
        /// Prescribed value.
        function: TimeFunction,
    },
}

/// A named constraint.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Constraint {
    /// Name used in errors (e.g. the joint letter of a mechanism drawing).
    pub name: String,
    /// What it constrains.
    pub kind: ConstraintKind,
}

/// A cosine bump of a road profile: h = H/2 (1 − cos(2π (x − x₀)/ℓ)) for x₀ ≤ x ≤ x₀ + ℓ.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Bump {
    /// Start x₀ (m).
    pub start: f64,
    /// Length ℓ (m), > 0.
    pub length: f64,
    /// Height H (m).
    pub height: f64,
}

/// A road: flat at `level` plus bumps.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RoadProfile {
    /// Height of the flat road (m).
    pub level: f64,
    /// Bumps (may overlap; heights add).
    pub bumps: Vec<Bump>,
}

impl RoadProfile {
    /// Road height and slope at x.
    pub fn height(&self, x: f64) -> (f64, f64) {
        let (mut h, mut dh) = (self.level, 0.0);
        for b in &self.bumps {
            if x >= b.start && x <= b.start + b.length {
                let w = std::f64::consts::TAU / b.length;
                let (s, c) = (w * (x - b.start)).sin_cos();
                h += 0.5 * b.height * (1.0 - c);
                dh += 0.5 * b.height * w * s;
            }
        }
        (h, dh)
    }
}

/// Applied forces.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum ForceKind {
    /// Constant world force (N) at a marker.
    PointLoad {
        /// Where it acts.
        marker: Marker,
        /// Force (N), world frame.
        force: [f64; 2],
    },
    /// Constant torque (N·m) on the marker's orientation (body or node rotation).
    Torque {
        /// Where it acts.
        marker: Marker,
        /// Torque (N·m).
        torque: f64,
    },
    /// Linear spring–damper between two markers, tension positive:
    /// F = k (ℓ − ℓ₀) + c ℓ̇.
    SpringDamper {
        /// First end.
        a: Marker,
        /// Second end.
        b: Marker,
        /// Stiffness k (N/m), ≥ 0.
        stiffness: f64,
        /// Damping c (N·s/m), ≥ 0.
        damping: f64,
        /// Free length ℓ₀ (m).
        free_length: f64,
    },
    /// Flexible joint: torsional spring–damper between the orientations of two markers,
    /// τ = k (α_b − α_a − α₀) + c (α̇_b − α̇_a), acting −τ on b and +τ on a.
    RotationalSpringDamper {
        /// First side.
        a: Marker,
        /// Second side.
        b: Marker,
        /// Stiffness k (N·m/rad), ≥ 0.
        stiffness: f64,
        /// Damping c (N·m·s/rad), ≥ 0.
        damping: f64,
        /// Unloaded relative angle α₀ (rad).
        angle: f64,
    },
    /// Tyre–road contact: a radial (vertical) spring–damper between a wheel centre and a road
    /// profile, F_y = max(0, k δ + c δ̇) with penetration δ = radius − (y − h(x)).
    TyreContact {
        /// Wheel centre.
        wheel: Marker,
        /// Unloaded tyre radius (m).
        radius: f64,
        /// Radial stiffness (N/m).
        stiffness: f64,
        /// Radial damping (N·s/m).
        damping: f64,
        /// The road.
        road: RoadProfile,
    },
}

/// A named force element.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Force {
    /// Name used in errors and energy reports.
    pub name: String,
    /// What it is.
    pub kind: ForceKind,
}

/// A complete planar system description (serde; JSON or TOML).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct ModelDescription {
    /// Bodies, indexed by position.
    pub bodies: Vec<Body>,
    /// Constraints, in equation order.
    pub constraints: Vec<Constraint>,
    /// Force elements.
    pub forces: Vec<Force>,
    /// Gravity (m/s²), world frame.
    pub gravity: [f64; 2],
}
