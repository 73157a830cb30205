//! The crate's one error type.
//!
//! Input errors name the frame (when the call was part of a batch), the input and the row;
//! solver outcomes other than "solved" are typed variants carrying clarabel's iteration count
//! and residuals, so that a caller can tell an infeasible instance from a numerical stall.

use std::fmt;

use serde::{Deserialize, Serialize};

/// Frame index of a batched solve, or `None` for a single solve. Displays as `"frame 3: "` or
/// as nothing.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub struct FrameTag(pub Option<usize>);

impl fmt::Display for FrameTag {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.0 {
            Some(i) => write!(f, "frame {i}: "),
            None => Ok(()),
        }
    }
}

/// Why clarabel stopped without a certified solution or certificate.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Stall {
    /// `AlmostSolved`: the reduced tolerances (clarabel defaults 5e-5 gap, 1e-4 feasibility)
    /// were met but not the full ones; an error only under
    /// [`AlmostSolvedPolicy::Reject`](crate::AlmostSolvedPolicy::Reject).
    AlmostSolved,
    /// `MaxIterations`: the iteration limit was reached.
    MaxIterations,
    /// `MaxTime`: the time limit was reached.
    MaxTime,
    /// `NumericalError`: the KKT factorisation failed.
    NumericalError,
    /// `InsufficientProgress`: the step length or the residuals stopped improving (clarabel
    /// reverts to the previous iterate before reporting this; see Clarabel.rs issue #216).
    InsufficientProgress,
    /// `CallbackTerminated` or `Unsolved`: stopped by a callback, or never ran.
    Other,
}

/// Every failure of this crate.
#[derive(Debug, Clone, PartialEq, thiserror::Error, Serialize, Deserialize)]
pub enum OptimError {
    /// An input has the wrong length or shape.
    #[error("{frame}`{what}` has length {got}, expected {expected}")]
    Dimension {
        /// Frame of a batch, if any.
        frame: FrameTag,
        /// Name of the input.
        what: String,
        /// Expected length.
        expected: usize,
        /// Length given.
        got: usize,
    },
    /// An input holds NaN or ±∞ where a finite value is needed.
    #[error("{frame}`{what}` row {row}: non-finite value {value}")]
    NonFinite {
        /// Frame of a batch, if any.
        frame: FrameTag,
        /// Name of the input.
        what: String,
        /// Row (element index) of the offending value.
        row: usize,
        /// The value.
        #[serde(with = "crate::serde_inf")]
        value: f64,
    },
    /// A bound, weight or force scale that must be ≥ 0 (or > 0) is not.
    #[error("{frame}`{what}` row {row}: value {value} must be {requirement}")]
    OutOfRange {
        /// Frame of a batch, if any.
        frame: FrameTag,
        /// Name of the input.
        what: String,
        /// Row (element index) of the offending value.
        row: usize,
        /// The value.
        #[serde(with = "crate::serde_inf")]
        value: f64,
        /// What the value must satisfy, e.g. `">= 0"`.
        requirement: String,
    },
    /// A lower bound exceeds its upper bound.
    #[error("{frame}`{what}` row {row}: lower bound {lower} > upper bound {upper}")]
    CrossedBounds {
        /// Frame of a batch, if any.
        frame: FrameTag,
        /// Name of the input.
        what: String,
        /// Row (variable index).
        row: usize,
        /// Lower bound.
        #[serde(with = "crate::serde_inf")]
        lower: f64,
        /// Upper bound.
        #[serde(with = "crate::serde_inf")]
        upper: f64,
    },
    /// An index (a DOF, a wire, a column) is out of range.
    #[error("{frame}`{what}` row {row}: index {index} out of range 0..{len}")]
    Index {
        /// Frame of a batch, if any.
        frame: FrameTag,
        /// Name of the input.
        what: String,
        /// Row (element index) holding the index.
        row: usize,
        /// The index.
        index: usize,
        /// Exclusive upper limit.
        len: usize,
    },
    /// A muscle group has no members (or a member twice).
    #[error("{frame}group {group}: {reason}")]
    BadGroup {
        /// Frame of a batch, if any.
        frame: FrameTag,
        /// Group index.
        group: usize,
        /// What is wrong.
        reason: String,
    },
    /// clarabel proved the problem (primal) infeasible: no point satisfies the constraints.
    #[error("{frame}problem is infeasible{} ({iterations} iterations)", if *.almost { " (to reduced tolerance)" } else { "" })]
    Infeasible {
        /// Frame of a batch, if any.
        frame: FrameTag,
        /// `true` for clarabel's `AlmostPrimalInfeasible`.
        almost: bool,
        /// Interior-point iterations.
        iterations: u32,
    },
    /// clarabel proved the problem unbounded (dual infeasible): the objective decreases
    /// without limit along a feasible ray.
    #[error("{frame}problem is unbounded{} ({iterations} iterations)", if *.almost { " (to reduced tolerance)" } else { "" })]
    Unbounded {
        /// Frame of a batch, if any.
        frame: FrameTag,
        /// `true` for clarabel's `AlmostDualInfeasible`.
        almost: bool,
        /// Interior-point iterations.
        iterations: u32,
    },
    /// clarabel stopped without solution or certificate.
    #[error(
        "{frame}solver stopped: {reason:?} after {iterations} iterations (primal residual {r_prim:e}, dual residual {r_dual:e})"
    )]
    NotConverged {
        /// Frame of a batch, if any.
        frame: FrameTag,
        /// Why it stopped.
        reason: Stall,
        /// Interior-point iterations.
        iterations: u32,
        /// clarabel's scaled primal residual at the returned iterate.
        #[serde(with = "crate::serde_inf")]
        r_prim: f64,
        /// clarabel's scaled dual residual at the returned iterate.
        #[serde(with = "crate::serde_inf")]
        r_dual: f64,
    },
    /// clarabel refused the problem data or the settings (should not occur for problems built
    /// by this crate; the message is clarabel's).
    #[error("{frame}clarabel setup failed: {message}")]
    Setup {
        /// Frame of a batch, if any.
        frame: FrameTag,
        /// clarabel's message.
        message: String,
    },
}

impl OptimError {
    /// The same error, tagged with frame `i` of a batch.
    #[must_use]
    pub fn in_frame(mut self, i: usize) -> Self {
        let tag = match &mut self {
            Self::Dimension { frame, .. }
            | Self::NonFinite { frame, .. }
            | Self::OutOfRange { frame, .. }
            | Self::CrossedBounds { frame, .. }
            | Self::Index { frame, .. }
            | Self::BadGroup { frame, .. }
            | Self::Infeasible { frame, .. }
            | Self::Unbounded { frame, .. }
            | Self::NotConverged { frame, .. }
            | Self::Setup { frame, .. } => frame,
        };
        *tag = FrameTag(Some(i));
        self
    }

    /// The frame this error was tagged with, if any.
    pub fn frame(&self) -> Option<usize> {
        match self {
            Self::Dimension { frame, .. }
            | Self::NonFinite { frame, .. }
            | Self::OutOfRange { frame, .. }
            | Self::CrossedBounds { frame, .. }
            | Self::Index { frame, .. }
            | Self::BadGroup { frame, .. }
            | Self::Infeasible { frame, .. }
            | Self::Unbounded { frame, .. }
            | Self::NotConverged { frame, .. }
            | Self::Setup { frame, .. } => frame.0,
        }
    }
}

/// Shorthand for this crate's results.
pub type Result<T> = std::result::Result<T, OptimError>;

// input checks shared by the builders ------------------------------------------------------

pub(crate) fn check_len(what: &str, got: usize, expected: usize) -> Result<()> {
    if got == expected {
        Ok(())
    } else {
        Err(OptimError::Dimension {
            frame: FrameTag(None),
            what: what.to_owned(),
            expected,
            got,
        })
    }
}

pub(crate) fn check_finite(what: &str, v: &[f64]) -> Result<()> {
    match v.iter().position(|x| !x.is_finite()) {
        None => Ok(()),
        Some(row) => Err(OptimError::NonFinite {
            frame: FrameTag(None),
            what: what.to_owned(),
            row,
            value: v[row],
        }),
    }
}

/// Every entry finite and `>= 0` (`strict = false`) or `> 0` (`strict = true`).
pub(crate) fn check_nonneg(what: &str, v: &[f64], strict: bool) -> Result<()> {
    check_finite(what, v)?;
    let bad = |x: f64| if strict { x <= 0.0 } else { x < 0.0 };
    match v.iter().position(|&x| bad(x)) {
        None => Ok(()),
        Some(row) => Err(OptimError::OutOfRange {
            frame: FrameTag(None),
            what: what.to_owned(),
            row,
            value: v[row],
            requirement: if strict { "> 0" } else { ">= 0" }.to_owned(),
        }),
    }
}

pub(crate) fn out_of_range(what: &str, row: usize, value: f64, requirement: &str) -> OptimError {
    OptimError::OutOfRange {
        frame: FrameTag(None),
        what: what.to_owned(),
        row,
        value,
        requirement: requirement.to_owned(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_tag_is_shown_and_settable() {
        let e = check_len("tau", 3, 4).unwrap_err();
        assert_eq!(e.to_string(), "`tau` has length 3, expected 4");
        let e = e.in_frame(7);
        assert_eq!(e.frame(), Some(7));
        assert_eq!(e.to_string(), "frame 7: `tau` has length 3, expected 4");
    }

    #[test]
    fn nan_names_row() {
        let e = check_finite("f_max", &[1.0, f64::NAN]).unwrap_err();
        assert!(matches!(e, OptimError::NonFinite { row: 1, .. }), "{e}");
        let e = check_nonneg("f_max", &[1.0, 2.0, -1.0], false).unwrap_err();
        assert!(matches!(e, OptimError::OutOfRange { row: 2, .. }), "{e}");
    }
}
