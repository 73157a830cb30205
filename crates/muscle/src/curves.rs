//! The four Hill-model curves and the per-muscle choice of curve family.

use crate::{DeGrooteCurves, MillardCurves, MuscleError, ThelenCurves};

/// The dimensionless curves of a Hill-type musculotendon model.
///
/// Arguments are normalised: fibre length l̃ = lᴹ/l₀ᴹ, fibre velocity ṽ = vᴹ/(v_max·l₀ᴹ)
/// (negative when shortening), tendon length l̃ᵀ = lᵀ/lₛᵀ. Values are multiples of F₀.
/// Every `*_and_derivative` returns (value, derivative w.r.t. the first argument).
pub trait HillCurves {
    /// Active force–length multiplier f_L(l̃) and df_L/dl̃.
    fn active_force_length_and_derivative(&self, norm_fiber_length: f64) -> (f64, f64);
    /// Passive fibre force f_PE(l̃) and df_PE/dl̃.
    fn passive_force_length_and_derivative(&self, norm_fiber_length: f64) -> (f64, f64);
    /// Force–velocity multiplier f_V(ṽ) and df_V/dṽ. Only Thelen's depends on `activation`.
    fn force_velocity_and_derivative(
        &self,
        norm_fiber_velocity: f64,
        activation: f64,
    ) -> (f64, f64);
    /// Tendon force f_T(l̃ᵀ) and df_T/dl̃ᵀ.
    fn tendon_force_length_and_derivative(&self, norm_tendon_length: f64) -> (f64, f64);

    /// Active force–length multiplier f_L(l̃).
    fn active_force_length(&self, norm_fiber_length: f64) -> f64 {
        self.active_force_length_and_derivative(norm_fiber_length).0
    }
    /// Passive fibre force f_PE(l̃).
    fn passive_force_length(&self, norm_fiber_length: f64) -> f64 {
        self.passive_force_length_and_derivative(norm_fiber_length)
            .0
    }
    /// Force–velocity multiplier f_V(ṽ).
    fn force_velocity(&self, norm_fiber_velocity: f64, activation: f64) -> f64 {
        self.force_velocity_and_derivative(norm_fiber_velocity, activation)
            .0
    }
    /// Tendon force f_T(l̃ᵀ).
    fn tendon_force_length(&self, norm_tendon_length: f64) -> f64 {
        self.tendon_force_length_and_derivative(norm_tendon_length)
            .0
    }
}

impl<T: HillCurves + ?Sized> HillCurves for &T {
    #[inline]
    fn active_force_length_and_derivative(&self, l: f64) -> (f64, f64) {
        (**self).active_force_length_and_derivative(l)
    }
    #[inline]
    fn passive_force_length_and_derivative(&self, l: f64) -> (f64, f64) {
        (**self).passive_force_length_and_derivative(l)
    }
    #[inline]
    fn force_velocity_and_derivative(&self, v: f64, a: f64) -> (f64, f64) {
        (**self).force_velocity_and_derivative(v, a)
    }
    #[inline]
    fn tendon_force_length_and_derivative(&self, l: f64) -> (f64, f64) {
        (**self).tendon_force_length_and_derivative(l)
    }
}

/// The curve family of one muscle, serialised with a `family` tag
/// (`"de_groote"`, `"thelen"`, `"millard"`).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "family", rename_all = "snake_case")]
pub enum CurveFamily {
    /// De Groote–Fregly 2016 closed-form curves.
    DeGroote(DeGrooteCurves),
    /// Thelen 2003 closed-form curves.
    Thelen(ThelenCurves),
    /// Millard 2012 quintic Bézier curves.
    Millard(MillardCurves),
}

impl Default for CurveFamily {
    fn default() -> Self {
        Self::DeGroote(DeGrooteCurves::default())
    }
}

impl CurveFamily {
    /// Checks the family's constants; `muscle` names the muscle in the error.
    ///
    /// # Errors
    /// The family's own validation error (Millard curves are validated when built).
    pub fn validate(&self, muscle: &str) -> Result<(), MuscleError> {
        match self {
            Self::DeGroote(c) => c.validate(muscle),
            Self::Thelen(c) => c.validate(muscle),
            Self::Millard(_) => Ok(()),
        }
    }

    /// Normalised tendon length at which the tendon carries `norm_force` (units of F₀):
    /// exact for De Groote and Thelen, exact above the toe region and approximate (square
    /// root) inside it for Millard. Used as the equilibrium solver's first guess.
    #[must_use]
    pub(crate) fn tendon_length_guess(&self, norm_force: f64) -> f64 {
        let f = norm_force.max(0.0);
        match self {
            Self::DeGroote(c) => c.tendon_force_length_inverse(f),
            Self::Thelen(c) => {
                let (toe, klin) = c.tendon_toe();
                // F_toe = 0.33, k_toe = 3
                if f >= 0.33 {
                    1.0 + toe + (f - 0.33) / klin
                } else {
                    1.0 + toe / 3.0 * (f * (20.085_536_923_187_668 - 1.0) / 0.33).ln_1p()
                }
            }
            Self::Millard(c) => {
                let t = &c.parameters().tendon_force_length;
                let x_toe = 1.0
                    + t.strain_at_one_norm_force
                    + (t.norm_force_at_toe_end - 1.0) / t.stiffness_at_one_norm_force;
                if f >= t.norm_force_at_toe_end {
                    x_toe + (f - t.norm_force_at_toe_end) / t.stiffness_at_one_norm_force
                } else {
                    1.0 + (x_toe - 1.0) * (f / t.norm_force_at_toe_end).sqrt()
                }
            }
        }
    }
}

impl HillCurves for CurveFamily {
    #[inline]
    fn active_force_length_and_derivative(&self, l: f64) -> (f64, f64) {
        match self {
            Self::DeGroote(c) => c.active_force_length_and_derivative(l),
            Self::Thelen(c) => c.active_force_length_and_derivative(l),
            Self::Millard(c) => c.active_force_length_and_derivative(l),
        }
    }
    #[inline]
    fn passive_force_length_and_derivative(&self, l: f64) -> (f64, f64) {
        match self {
            Self::DeGroote(c) => c.passive_force_length_and_derivative(l),
            Self::Thelen(c) => c.passive_force_length_and_derivative(l),
            Self::Millard(c) => c.passive_force_length_and_derivative(l),
        }
    }
    #[inline]
    fn force_velocity_and_derivative(&self, v: f64, a: f64) -> (f64, f64) {
        match self {
            Self::DeGroote(c) => c.force_velocity_and_derivative(v, a),
            Self::Thelen(c) => c.force_velocity_and_derivative(v, a),
            Self::Millard(c) => c.force_velocity_and_derivative(v, a),
        }
    }
    #[inline]
    fn tendon_force_length_and_derivative(&self, l: f64) -> (f64, f64) {
        match self {
            Self::DeGroote(c) => c.tendon_force_length_and_derivative(l),
            Self::Thelen(c) => c.tendon_force_length_and_derivative(l),
            Self::Millard(c) => c.tendon_force_length_and_derivative(l),
        }
    }
}

/// Constants of a curve family that cost a transcendental function or a division to compute,
/// cached by [`crate::Musculotendon`] (whose curves cannot change after construction).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum CurveConstants {
    /// De Groote f_PE offset, reciprocal denominator and slope factor.
    DeGroote((f64, f64, f64)),
    /// Thelen f_PE denominator and tendon toe (ε_toe, k_lin).
    Thelen(f64, (f64, f64)),
    /// Nothing to cache.
    Millard,
}

impl CurveConstants {
    pub(crate) fn of(curves: &CurveFamily) -> Self {
        match curves {
            CurveFamily::DeGroote(c) => Self::DeGroote(c.passive_constants()),
            CurveFamily::Thelen(c) => Self::Thelen(c.passive_denominator(), c.tendon_toe()),
            CurveFamily::Millard(_) => Self::Millard,
        }
    }
}

/// De Groote curves with their cached constants.
#[derive(Clone, Copy)]
pub(crate) struct DeGrooteKernel<'a> {
    pub(crate) curves: &'a DeGrooteCurves,
    pub(crate) passive: (f64, f64, f64),
}

/// Thelen curves with their cached constants.
#[derive(Clone, Copy)]
pub(crate) struct ThelenKernel<'a> {
    pub(crate) curves: &'a ThelenCurves,
    pub(crate) passive_denominator: f64,
    pub(crate) toe: (f64, f64),
}

/// A curve family together with its cached constants: what the hot paths evaluate. The
/// hot paths match on it once and run a body monomorphised for the family
/// (see [`with_kernel!`]).
#[derive(Clone, Copy)]
pub(crate) enum Kernel<'a> {
    /// De Groote–Fregly 2016.
    DeGroote(DeGrooteKernel<'a>),
    /// Thelen 2003.
    Thelen(ThelenKernel<'a>),
    /// Millard 2012 (nothing cached).
    Millard(&'a MillardCurves),
}

impl<'a> Kernel<'a> {
    /// The kernel of `curves` with `constants` (which must be [`CurveConstants::of`] them).
    #[inline]
    pub(crate) fn new(curves: &'a CurveFamily, constants: CurveConstants) -> Self {
        match (curves, constants) {
            (CurveFamily::DeGroote(c), CurveConstants::DeGroote(passive)) => {
                Self::DeGroote(DeGrooteKernel { curves: c, passive })
            }
            (CurveFamily::Thelen(c), CurveConstants::Thelen(passive_denominator, toe)) => {
                Self::Thelen(ThelenKernel {
                    curves: c,
                    passive_denominator,
                    toe,
                })
            }
            (CurveFamily::DeGroote(c), _) => Self::DeGroote(DeGrooteKernel {
                curves: c,
                passive: c.passive_constants(),
            }),
            (CurveFamily::Thelen(c), _) => Self::Thelen(ThelenKernel {
                curves: c,
                passive_denominator: c.passive_denominator(),
                toe: c.tendon_toe(),
            }),
            (CurveFamily::Millard(c), _) => Self::Millard(c),
        }
    }
}

/// Runs `$body` with `$k` bound to the family-specific kernel (a type implementing
/// [`HillCurves`]), so that the body is compiled once per family without per-curve dispatch.
macro_rules! with_kernel {
    ($kernel:expr, $k:ident => $body:expr) => {
        match $kernel {
            $crate::curves::Kernel::DeGroote($k) => $body,
            $crate::curves::Kernel::Thelen($k) => $body,
            $crate::curves::Kernel::Millard($k) => $body,
        }
    };
}
pub(crate) use with_kernel;

impl HillCurves for DeGrooteKernel<'_> {
    #[inline]
    fn active_force_length_and_derivative(&self, l: f64) -> (f64, f64) {
        self.curves.active_force_length_and_derivative(l)
    }
    #[inline]
    fn passive_force_length_and_derivative(&self, l: f64) -> (f64, f64) {
        self.curves.passive_with(l, self.passive)
    }
    #[inline]
    fn force_velocity_and_derivative(&self, v: f64, a: f64) -> (f64, f64) {
        self.curves.force_velocity_and_derivative(v, a)
    }
    #[inline]
    fn tendon_force_length_and_derivative(&self, l: f64) -> (f64, f64) {
        self.curves.tendon_force_length_and_derivative(l)
    }
}

impl HillCurves for ThelenKernel<'_> {
    #[inline]
    fn active_force_length_and_derivative(&self, l: f64) -> (f64, f64) {
        self.curves.active_force_length_and_derivative(l)
    }
    #[inline]
    fn passive_force_length_and_derivative(&self, l: f64) -> (f64, f64) {
        self.curves.passive_with(l, self.passive_denominator)
    }
    #[inline]
    fn force_velocity_and_derivative(&self, v: f64, a: f64) -> (f64, f64) {
        self.curves.force_velocity_and_derivative(v, a)
    }
    #[inline]
    fn tendon_force_length_and_derivative(&self, l: f64) -> (f64, f64) {
        self.curves.tendon_with(l, self.toe)
    }
}
