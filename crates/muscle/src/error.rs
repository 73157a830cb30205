//! The error type of the crate.

/// Everything that can go wrong when building a musculotendon model or evaluating it on user
/// input. Every variant names the muscle (the empty string for a curve set built on its own)
/// and the offending parameter or state together with its value.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum MuscleError {
    /// A parameter that must be strictly positive is not (or is NaN).
    #[error("muscle `{muscle}`: {parameter} = {value} must be > 0")]
    NonPositive {
        /// Muscle name.
        muscle: String,
        /// Parameter name, e.g. "optimal_fiber_length".
        parameter: &'static str,
        /// Value given.
        value: f64,
    },
    /// A parameter outside its valid range (or NaN).
    #[error("muscle `{muscle}`: {parameter} = {value} must be {requirement}")]
    OutOfRange {
        /// Muscle name.
        muscle: String,
        /// Parameter name, e.g. "pennation_angle_at_optimal".
        parameter: &'static str,
        /// Value given.
        value: f64,
        /// What the value must satisfy, e.g. "in [0, π/2)".
        requirement: &'static str,
    },
    /// A state (length, velocity, activation) that is NaN or ±∞.
    #[error("muscle `{muscle}`: {quantity} = {value} is not finite")]
    NonFinite {
        /// Muscle name.
        muscle: String,
        /// Which input, e.g. "musculotendon_length".
        quantity: &'static str,
        /// Value given.
        value: f64,
    },
    /// The tendon slack length is not shorter than the musculotendon length, so the fibre
    /// would have zero or negative length.
    #[error(
        "muscle `{muscle}`: tendon_slack_length = {tendon_slack_length} m is not shorter than \
         the musculotendon length {musculotendon_length} m"
    )]
    TendonSlackTooLong {
        /// Muscle name.
        muscle: String,
        /// Tendon slack length (m).
        tendon_slack_length: f64,
        /// Musculotendon length given (m).
        musculotendon_length: f64,
    },
    /// The parameters of a quintic Bézier curve (Millard 2012 family) do not define a valid
    /// curve.
    #[error(
        "muscle `{muscle}`: {curve} curve parameter {parameter} = {value} must be {requirement}"
    )]
    InvalidCurve {
        /// Muscle name.
        muscle: String,
        /// Curve, e.g. "active_force_length".
        curve: &'static str,
        /// Parameter, e.g. "curviness".
        parameter: &'static str,
        /// Value given.
        value: f64,
        /// What it must satisfy.
        requirement: &'static str,
    },
    /// The compliant-tendon equilibrium solve did not converge.
    #[error(
        "muscle `{muscle}`: tendon equilibrium did not converge in {iterations} iterations \
         (residual {residual:e} in units of max isometric force, fibre length {fiber_length} m)"
    )]
    NoConvergence {
        /// Muscle name.
        muscle: String,
        /// Final force residual, normalised by the max isometric force.
        residual: f64,
        /// Iterations spent.
        iterations: usize,
        /// Last fibre length iterate (m).
        fiber_length: f64,
    },
    /// A batch input slice of [`crate::MuscleSet`] does not have one entry per muscle.
    #[error("muscle set of {expected} muscles: {quantity} has {got} entries")]
    BatchLength {
        /// Which slice, e.g. "musculotendon_lengths".
        quantity: &'static str,
        /// Number of muscles in the set.
        expected: usize,
        /// Entries given.
        got: usize,
    },
}

impl MuscleError {
    /// The same error with the muscle name replaced (used when a curve set validated on its
    /// own is attached to a named muscle). [`MuscleError::BatchLength`] names no muscle and is
    /// returned unchanged.
    #[must_use]
    pub fn with_muscle(mut self, name: &str) -> Self {
        let slot = match &mut self {
            Self::NonPositive { muscle, .. }
            | Self::OutOfRange { muscle, .. }
            | Self::NonFinite { muscle, .. }
            | Self::TendonSlackTooLong { muscle, .. }
            | Self::InvalidCurve { muscle, .. }
            | Self::NoConvergence { muscle, .. } => muscle,
            Self::BatchLength { .. } => return self,
        };
        name.clone_into(slot);
        self
    }
}
