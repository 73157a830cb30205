//! The [`LieGroup`] trait: what interpolation, splines and generic tests need of a group.

use std::fmt::Debug;
use std::ops::{Add, Mul, Neg, Sub};

/// A matrix Lie group with its tangent space (the Lie algebra in vector form).
///
/// Conventions are those of Solà et al., "A micro Lie theory" (arXiv:1812.01537):
/// `X ⊕ τ = X ∘ exp(τ)` (right plus) and `Y ⊖ X = log(X⁻¹ ∘ Y)` (right minus).
pub trait LieGroup: Copy + Debug + PartialEq {
    /// Tangent vector type (ℝ³ for SO(3), ℝ⁶ for SE(3)).
    type Tangent: Copy
        + Debug
        + PartialEq
        + Add<Output = Self::Tangent>
        + Sub<Output = Self::Tangent>
        + Neg<Output = Self::Tangent>
        + Mul<f64, Output = Self::Tangent>;

    /// Number of degrees of freedom (dimension of the tangent space).
    const DOF: usize;

    /// The identity element.
    fn identity() -> Self;
    /// The zero tangent vector.
    fn zero_tangent() -> Self::Tangent;
    /// Exponential map from the tangent space to the group.
    fn exp(tau: &Self::Tangent) -> Self;
    /// Logarithm: the tangent vector of smallest norm with `exp(log(X)) = X`.
    fn log(&self) -> Self::Tangent;
    /// Composition `self ∘ other`.
    fn compose(&self, other: &Self) -> Self;
    /// Group inverse.
    fn inverse(&self) -> Self;
    /// Adjoint action `Ad_X τ = log(X exp(τ) X⁻¹)` for small τ, a linear map.
    fn adjoint_action(&self, tau: &Self::Tangent) -> Self::Tangent;
    /// Lie bracket `[a, b] = ad_a b`.
    fn bracket(a: &Self::Tangent, b: &Self::Tangent) -> Self::Tangent;

    /// The relative element `self⁻¹ ∘ other`, so that `self ∘ self.between(other) = other`.
    fn between(&self, other: &Self) -> Self {
        self.inverse().compose(other)
    }

    /// Right plus: `self ∘ exp(tau)`.
    fn plus(&self, tau: &Self::Tangent) -> Self {
        self.compose(&Self::exp(tau))
    }

    /// Right minus: `log(other⁻¹ ∘ self)`, the tangent at `other` that leads to `self`.
    fn minus(&self, other: &Self) -> Self::Tangent {
        other.between(self).log()
    }
}

/// Geodesic interpolation `a ∘ exp(t · log(a⁻¹ ∘ b))`.
///
/// `t = 0` gives `a`, `t = 1` gives `b`; values outside [0, 1] extrapolate along the same
/// one-parameter subgroup. Unlike nalgebra's `slerp`, nearly equal endpoints keep their
/// relative motion exactly (no cut-off below ~1e-8 rad). When `a⁻¹b` is a half turn the
/// direction of the path is the one `log` picks.
///
/// ```
/// use liegroup::{interpolate, SO3};
/// use nalgebra::Vector3;
/// let a = SO3::identity();
/// let b = SO3::exp(&Vector3::new(0.0, 0.0, 1e-12));
/// let mid = interpolate(&a, &b, 0.5);
/// assert!((mid.log().z - 5e-13).abs() < 1e-27);
/// ```
pub fn interpolate<G: LieGroup>(a: &G, b: &G, t: f64) -> G {
    debug_assert!(t.is_finite(), "interpolation parameter must be finite");
    a.plus(&(a.between(b).log() * t))
}
