//! Lie groups SO(3) and SE(3) for rigid-body mechanics: exp/log, Jacobians, adjoints,
//! interpolation, cumulative B-splines and Lie-group integrators.
//!
//! Every operation is written to keep full double precision at all angles: the Jacobian
//! coefficients ([`coeffs`]) switch to Taylor series where the closed forms cancel, `log`
//! goes through the quaternion and `atan2` (exact at θ = π), and interpolation never cuts
//! off small relative motions.
//!
//! Conventions (Solà et al., "A micro Lie theory", arXiv:1812.01537): right plus
//! `X ⊕ τ = X exp(τ)`; SE(3) tangents are (ρ, φ), translation first.
//!
//! ```
//! use liegroup::{SO3, so3};
//! use nalgebra::Vector3;
//! let phi = Vector3::new(0.3, -0.2, 0.1);
//! let r = SO3::exp(&phi);
//! assert!((r.log() - phi).norm() < 1e-16);
//! // Jl(φ) = R Jr(φ)
//! let jl = so3::left_jacobian(&phi);
//! let jr = so3::right_jacobian(&phi);
//! assert!((jl - r.matrix() * jr).norm() < 1e-15);
//! ```

pub mod coeffs;
mod error;
mod group;
pub mod integrators;
pub mod se3;
pub mod so3;
pub mod spline;

pub use error::LieError;
pub use group::{LieGroup, interpolate};
pub use se3::SE3;
pub use so3::SO3;
pub use spline::{CubicBSpline, SplineSample};
