//! The error type of the crate.

/// Everything that can go wrong when building group elements or splines from user data,
/// or when an iterative integrator step fails.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum LieError {
    /// An input contained NaN or ±∞.
    #[error("{what}: non-finite value {value}")]
    NonFinite {
        /// Which input (e.g. "rotation matrix entry (1, 2)").
        what: String,
        /// The offending value.
        value: f64,
    },
    /// A matrix given as a rotation is not orthogonal within the tolerance.
    #[error(
        "rotation matrix is not orthogonal: |RᵀR − I|_F = {residual:e} exceeds the tolerance {tolerance:e}"
    )]
    NotOrthogonal {
        /// Frobenius norm of RᵀR − I.
        residual: f64,
        /// The tolerance it was checked against.
        tolerance: f64,
    },
    /// A matrix given as a rotation has negative determinant (a reflection).
    #[error("matrix is a reflection, not a rotation: det = {determinant}")]
    Reflection {
        /// Its determinant.
        determinant: f64,
    },
    /// A quaternion too close to zero to be normalised.
    #[error("quaternion of norm {norm:e} cannot be normalised to a rotation")]
    DegenerateQuaternion {
        /// Its norm.
        norm: f64,
    },
    /// A homogeneous matrix whose last row is not (0, 0, 0, 1).
    #[error("homogeneous matrix has last row {row:?}, expected [0, 0, 0, 1]")]
    NotHomogeneous {
        /// The last row as given.
        row: [f64; 4],
    },
    /// A parameter outside its valid range.
    #[error("{name} = {value} is invalid: must be {requirement}")]
    InvalidParameter {
        /// Parameter name.
        name: &'static str,
        /// Value given.
        value: f64,
        /// What it must satisfy.
        requirement: &'static str,
    },
    /// Too few control points or keys for a spline.
    #[error("a spline needs at least {needed} {what}, got {got}")]
    TooFewPoints {
        /// "control points" or "key orientations".
        what: &'static str,
        /// Minimum count.
        needed: usize,
        /// Count given.
        got: usize,
    },
    /// An evaluation time outside the domain of a spline.
    #[error("time {t} s is outside the spline's domain [{start}, {end}] s")]
    OutOfDomain {
        /// Requested time (s).
        t: f64,
        /// First valid time (s).
        start: f64,
        /// Last valid time (s).
        end: f64,
    },
    /// An implicit solve (integrator step, spline fit) did not converge.
    #[error("{what} did not converge in {iterations} iterations (residual {residual:e})")]
    NoConvergence {
        /// Which solve.
        what: &'static str,
        /// Iterations performed.
        iterations: usize,
        /// Residual norm at the last iterate.
        residual: f64,
    },
}

/// Returns `Err(NonFinite)` naming the first non-finite entry of `values`.
pub(crate) fn check_finite(what: &str, values: &[f64]) -> Result<(), LieError> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => Err(LieError::NonFinite {
            what: format!("{what} entry {i}"),
            value: values[i],
        }),
    }
}
