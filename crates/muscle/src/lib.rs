//! Hill-type musculotendon models: force–length–velocity curves, rigid and compliant tendon,
//! activation dynamics and the force bounds the optimisers need.
//!
//! * Curve families ([`CurveFamily`], selectable per muscle): De Groote–Fregly 2016
//!   ([`DeGrooteCurves`], OpenSim's corrected constants by default, the paper's as
//!   [`DeGrooteCurves::paper`]), Thelen 2003 ([`ThelenCurves`], OpenSim defaults) and
//!   Millard 2012 ([`MillardCurves`], quintic Bézier curves from OpenSim's default
//!   parameters). All implement [`HillCurves`]: values and first derivatives.
//! * [`Musculotendon`]: parameters ([`MuscleParameters`]: F₀, l₀ᴹ, lₛᵀ, α₀, v_max),
//!   fixed-width pennation, rigid-tendon force ([`Musculotendon::rigid_tendon_force`]), the
//!   affine map a ↦ F ([`Musculotendon::force_affine`]), the maximum tension
//!   ([`Musculotendon::max_tension`]) and the compliant-tendon equilibrium
//!   ([`Musculotendon::equilibrium`]).
//! * [`MuscleSet`]: the batch API — many validated muscles evaluated in one call into
//!   caller-owned slices (rigid-tendon forces, affine maps, maximum tensions, equilibria
//!   from a cold or a warm start), no allocation and no re-validation per call; De Groote
//!   muscles are stored as a structure of arrays and evaluated four at a time (vectorised
//!   exp/ln, lane-parallel Newton iteration), agreeing with the per-muscle functions to
//!   rounding.
//! * Activation dynamics ([`ActivationDynamics`]): first order with activation-dependent
//!   time constants ([`FirstOrderActivation`]) and De Groote's tanh-smoothed form
//!   ([`DeGrooteActivation`]).
//!
//! Units are SI: lengths in m, speeds in m/s, forces in N, time constants in s, angles in
//! rad. Normalised quantities: l̃ = lᴹ/l₀ᴹ, ṽ = vᴹ/(v_max·l₀ᴹ) (negative when shortening),
//! l̃ᵀ = lᵀ/lₛᵀ; curve values are multiples of F₀.
//!
//! # Conventions, and where they differ from OpenSim
//!
//! * Compliant-tendon equilibrium takes the tendon as stationary (ḟ_T = 0), so the fibre
//!   velocity along the tendon is the musculotendon speed: the same problem as OpenSim's
//!   `DeGrooteFregly2016Muscle::computeInitialFiberEquilibrium`. OpenSim's Thelen and Millard
//!   initialisations instead split a non-zero speed by a stiffness heuristic (Thelen) or
//!   solve statically (Millard); at zero speed all agree (tested on gait2392's 92 muscles).
//! * Activation is used as given (0 allowed); OpenSim's Thelen/Millard clamp it to
//!   a_min = 0.01 in their force computations. [`FirstOrderActivation`] clamps like OpenSim.
//! * The minimum fibre length is max(h/sin α_max, 0.01·l₀ᴹ) for every family; OpenSim's
//!   Millard also bounds it by the active curve's minimum length. This only matters at
//!   [`EquilibriumStatus::FiberAtLowerBound`].
//! * [`MillardCurves`] are the curve classes' defaults. OpenSim's `Millard2012EquilibriumMuscle`
//!   adjusts them by mode (undamped: force–velocity end slopes raised to half the near-v_max
//!   slopes; damped: active minimum value and a_min set to 0); build the matching
//!   [`MillardCurveParameters`] to reproduce a mode.
//! * Thelen's f_V depends on activation, so [`Musculotendon::force_affine`] is exact for it
//!   only at a = 1 or ṽ = 0.
//!
//! ```
//! use muscle::{CurveFamily, HillCurves, MuscleParameters, Musculotendon};
//! let m = Musculotendon::new("vas_int_r", MuscleParameters::default(), CurveFamily::default())?;
//! // OpenSim's De Groote test value f_PE(1) = 0.0182288…
//! assert!((m.curves().passive_force_length(1.0) - 0.018_228_8).abs() < 1e-7);
//! # Ok::<(), muscle::MuscleError>(())
//! ```

pub mod activation;
mod batch;
pub mod bezier;
pub mod curves;
pub mod degroote;
pub mod equilibrium;
pub mod error;
mod lanes;
pub mod millard;
pub mod musculotendon;
pub mod params;
pub mod set;
pub mod tendon;
pub mod thelen;

pub use activation::{ActivationDynamics, DeGrooteActivation, FirstOrderActivation};
pub use curves::{CurveFamily, HillCurves};
pub use degroote::DeGrooteCurves;
pub use equilibrium::{Equilibrium, EquilibriumSettings, EquilibriumStatus};
pub use error::MuscleError;
pub use millard::{
    ActiveForceLengthParameters, FiberForceLengthParameters, ForceVelocityParameters,
    MillardCurveParameters, MillardCurves, TendonForceLengthParameters,
};
pub use musculotendon::{FiberState, ForceAffine, Musculotendon, MusculotendonSpec};
pub use params::MuscleParameters;
pub use set::MuscleSet;
pub use tendon::TendonCompliance;
pub use thelen::ThelenCurves;

#[cfg(test)]
mod test_support {
    /// |a − b| ≤ tol, with a message naming the quantity.
    pub(crate) fn close(a: f64, b: f64, tol: f64, what: &str) {
        assert!((a - b).abs() <= tol, "{what}: {a} vs {b} (tol {tol:e})");
    }
}
