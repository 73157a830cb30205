//! The error type of the crate.

/// Everything that can go wrong when building a wire-path model or solving it on user input.
/// Every variant names the element (obstacle name or point index) and the offending value.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum WrapError {
    /// An obstacle dimension that must be strictly positive and finite is not.
    #[error("obstacle `{obstacle}`: {dimension} = {value} must be finite and > 0")]
    DegenerateObstacle {
        /// Obstacle name.
        obstacle: String,
        /// Which dimension, e.g. "radius".
        dimension: &'static str,
        /// Value given.
        value: f64,
    },
    /// A path point lies inside (or on) an obstacle it has to wrap over.
    #[error("obstacle `{obstacle}`: path point {point} is inside (clearance {value} < 0)")]
    PointInsideObstacle {
        /// Obstacle name.
        obstacle: String,
        /// Index of the path point (0 = origin).
        point: usize,
        /// Signed clearance of the point from the obstacle's solid (m, negative inside;
        /// [`crate::Surface::clearance`]).
        value: f64,
    },
    /// A model refers to an obstacle or point that does not exist, or a span list is
    /// inconsistent with the number of points.
    #[error("invalid model: {what} (value {value})")]
    InvalidModel {
        /// What is wrong.
        what: &'static str,
        /// The offending index or count.
        value: usize,
    },
    /// A solver setting is out of range (or NaN).
    #[error("setting {setting} = {value} must be finite and > 0")]
    InvalidSettings {
        /// Setting name, e.g. "integrator_step".
        setting: &'static str,
        /// Value given.
        value: f64,
    },
    /// An input slice has the wrong length.
    #[error("{what}: expected length {expected}, got {got}")]
    DimensionMismatch {
        /// Which input.
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Given length.
        got: usize,
    },
    /// An input coordinate is NaN or infinite.
    #[error("{what} {index} is not finite")]
    NonFinite {
        /// Which input, e.g. "point" or "obstacle pose".
        what: &'static str,
        /// Its index.
        index: usize,
    },
    /// On a capped cylinder the contact geodesic would leave the lateral surface over a cap
    /// edge (the wire slides off the end): the shortest path would run over the sharp edge,
    /// which is not modelled. Use a capsule for a wire that may slide off the end.
    #[error(
        "obstacle `{obstacle}`: contact at z = {z} leaves the lateral surface (half_height {half_height})"
    )]
    OffLateralSurface {
        /// Obstacle name.
        obstacle: String,
        /// Axial coordinate (obstacle frame, m) of the contact end beyond the cap.
        z: f64,
        /// The cylinder's half-height (m).
        half_height: f64,
    },
    /// The Newton iteration on the path error did not converge within the iteration limit.
    #[error(
        "obstacle `{obstacle}`: no convergence after {iterations} iterations, path error {residual}"
    )]
    NoConvergence {
        /// The obstacle with the largest remaining path error.
        obstacle: String,
        /// Iterations run.
        iterations: usize,
        /// Largest remaining path error (sine of the misalignment angle).
        residual: f64,
    },
}
