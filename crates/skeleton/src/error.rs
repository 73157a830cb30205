//! The crate's one error type.

/// Everything that can go wrong when building a [`Model`](crate::Model) or calling an algorithm
/// with bad input. Messages name the element (body, joint, coordinate, frame) and the value.
#[derive(Debug, thiserror::Error)]
pub enum SkeletonError {
    /// Two bodies, joints, coordinates or frames share a name (or a body is called `world`).
    #[error("duplicate {kind} name `{name}`")]
    DuplicateName {
        /// What kind of element: "body", "joint", "coordinate" or "frame".
        kind: &'static str,
        /// The repeated name.
        name: String,
    },
    /// A joint names a parent body that does not exist.
    #[error("joint `{joint}` of body `{body}`: unknown parent body `{parent}`")]
    UnknownParent {
        /// The child body.
        body: String,
        /// The joint.
        joint: String,
        /// The parent name that was not found.
        parent: String,
    },
    /// The parent relation has a cycle, so the bodies listed are not connected to `world`.
    #[error("body `{body}` is on a cycle of parent links (not reachable from `world`)")]
    Cycle {
        /// A body on (or below) the cycle.
        body: String,
    },
    /// A body's mass is not finite and ≥ 0 (massless bodies are allowed, e.g. OpenSim's
    /// welded `base` frames).
    #[error("body `{body}`: mass {value} kg must be finite and >= 0")]
    NonPositiveMass {
        /// The body.
        body: String,
        /// The mass given.
        value: f64,
    },
    /// A body's rotational inertia about its centre of mass is not symmetric positive
    /// semi-definite (zero inertia is allowed for massless or point-mass bodies).
    #[error(
        "body `{body}`: inertia about the centre of mass is not positive semi-definite (smallest eigenvalue {value} kg·m²)"
    )]
    NonPositiveInertia {
        /// The body.
        body: String,
        /// The smallest eigenvalue found (or NaN if non-finite).
        value: f64,
    },
    /// A model parameter (offset, axis, com, spline knot...) is not finite or is degenerate.
    #[error("{element}: invalid {what}: {value}")]
    InvalidParameter {
        /// The element path, e.g. "joint `knee_r`".
        element: String,
        /// What is wrong, e.g. "axis (zero length)".
        what: &'static str,
        /// The offending value.
        value: f64,
    },
    /// A custom joint or coupling references a coordinate that does not exist in that joint.
    #[error("joint `{joint}`: unknown coordinate `{coordinate}`")]
    UnknownCoordinate {
        /// The joint.
        joint: String,
        /// The coordinate name.
        coordinate: String,
    },
    /// A joint's coordinate list does not fit its kind.
    #[error("joint `{joint}`: {detail}")]
    InvalidJoint {
        /// The joint.
        joint: String,
        /// What is wrong.
        detail: String,
    },
    /// A frame is attached to a body that does not exist, or a frame name is unknown.
    #[error("unknown frame or body `{name}`")]
    UnknownFrame {
        /// The name.
        name: String,
    },
    /// An input vector has the wrong length.
    #[error("{what}: expected length {expected}, got {got}")]
    DimensionMismatch {
        /// Which argument ("q", "v", "a", "tau", "external forces"...).
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Actual length.
        got: usize,
    },
    /// An input state entry is NaN or infinite (or a quaternion has zero norm).
    #[error("{what}[{index}] (joint `{joint}`) is not finite or not valid: {value}")]
    NonFiniteState {
        /// Which argument ("q", "v", "a", "tau", ...).
        what: &'static str,
        /// The entry.
        index: usize,
        /// The joint that entry belongs to.
        joint: String,
        /// The value.
        value: f64,
    },
    /// A factorisation met a non-positive pivot (the mass matrix is not positive definite).
    #[error(
        "mass matrix not positive definite: pivot {value} at degree of freedom {dof} (joint `{joint}`)"
    )]
    NotPositiveDefinite {
        /// Velocity index of the pivot.
        dof: usize,
        /// The joint owning that degree of freedom.
        joint: String,
        /// The pivot value.
        value: f64,
    },
    /// A JSON model description could not be parsed.
    #[error("model description (JSON): {0}")]
    Json(#[from] serde_json::Error),
    /// A TOML model description could not be parsed.
    #[error("model description (TOML): {0}")]
    Toml(#[from] toml::de::Error),
}
