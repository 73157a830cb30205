//! The crate's one error type.

/// Everything that can go wrong when building a model or integrating it. Messages name the
/// element (section, body, constraint) and the offending value, and integration failures the
/// time reached.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FlexError {
    /// A material or section constant is not finite and > 0 (E, G, ρ, A, I, J, κ).
    #[error("{element}: {quantity} = {value} must be finite and > 0")]
    NonPhysical {
        /// The element (section, body, force) that carries the value.
        element: String,
        /// The quantity, with its unit.
        quantity: &'static str,
        /// The value given.
        value: f64,
    },
    /// A body, node, coordinate or marker index does not exist.
    #[error("{element}: {what} index {index} out of range (have {len})")]
    IndexOutOfRange {
        /// The element that refers to the index.
        element: String,
        /// What kind of index.
        what: &'static str,
        /// The index given.
        index: usize,
        /// How many exist.
        len: usize,
    },
    /// A vector passed in has the wrong length.
    #[error("{what}: length {got}, expected {expected}")]
    DimensionMismatch {
        /// Which argument.
        what: &'static str,
        /// Length given.
        got: usize,
        /// Length expected.
        expected: usize,
    },
    /// The constraint Jacobian does not have full row rank: a constraint is redundant with
    /// the ones before it (or the configuration is singular).
    #[error(
        "constraint `{constraint}` (equation {equation}) is redundant or the configuration is singular: constraint Jacobian rank {rank} < {rows} rows"
    )]
    RedundantConstraints {
        /// The first constraint whose equations are linearly dependent on the earlier ones.
        constraint: String,
        /// The equation of that constraint (0-based) that is dependent.
        equation: usize,
        /// The numerical rank of the full constraint Jacobian.
        rank: usize,
        /// The number of constraint equations.
        rows: usize,
    },
    /// The position constraints could not be satisfied (initial assembly).
    #[error(
        "assembly failed: constraint residual {residual:e} after {iterations} iterations (largest in `{constraint}`)"
    )]
    AssemblyFailed {
        /// The constraint with the largest residual.
        constraint: String,
        /// The final residual norm.
        residual: f64,
        /// Iterations used.
        iterations: usize,
    },
    /// The iteration matrix (or the augmented mass matrix) is singular.
    #[error("singular iteration matrix at t = {time} s ({context})")]
    SingularMatrix {
        /// Simulation time.
        time: f64,
        /// Where it happened.
        context: &'static str,
    },
    /// Newton did not converge even at the smallest allowed step.
    #[error(
        "step size underflow at t = {time} s: step {step:e} s < minimum {min_step:e} s (Newton residual {residual:e})"
    )]
    StepSizeUnderflow {
        /// Time reached.
        time: f64,
        /// The step that failed.
        step: f64,
        /// The smallest step allowed by the settings.
        min_step: f64,
        /// Last Newton increment norm.
        residual: f64,
    },
    /// The corrector (Newton) iteration of an implicit multistep method kept failing: the
    /// step was cut `failures` times in a row without convergence.
    #[error(
        "Newton iteration failed {failures} times in a row at t = {time} s (last step {step:e} s, weighted increment {increment:e})"
    )]
    NewtonFailure {
        /// Time reached.
        time: f64,
        /// The last step tried.
        step: f64,
        /// Consecutive convergence failures.
        failures: usize,
        /// Weighted norm of the last Newton increment.
        increment: f64,
    },
    /// The step budget of a variable-step run was used up before the end time.
    #[error("step limit {steps} reached at t = {time} s (end time {t_end} s)")]
    StepLimit {
        /// Time reached.
        time: f64,
        /// Accepted steps taken.
        steps: usize,
        /// The requested end time.
        t_end: f64,
    },
    /// The solution became non-finite (NaN or ∞).
    #[error("non-finite state at t = {time} s in body `{body}`")]
    NonFinite {
        /// Time reached.
        time: f64,
        /// The body whose coordinates are not finite.
        body: String,
    },
    /// Invalid integrator or solver setting.
    #[error("setting `{name}` = {value} is invalid: {reason}")]
    InvalidSetting {
        /// The setting.
        name: &'static str,
        /// Its value.
        value: f64,
        /// Why.
        reason: &'static str,
    },
}

/// Checks that `value` is finite and > 0.
pub(crate) fn positive(element: &str, quantity: &'static str, value: f64) -> Result<(), FlexError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(FlexError::NonPhysical {
            element: element.to_string(),
            quantity,
            value,
        })
    }
}
