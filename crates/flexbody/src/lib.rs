//! Rigid–flexible multibody dynamics in absolute coordinates: floating-frame Timoshenko beam
//! bodies, joints and driving constraints, flexible joints, spring–dampers, tyre contact, and
//! index-3 generalized-α integration with energy and constraint-drift monitors.
//!
//! * [`beam`]: the two-node 3-D Timoshenko element (interdependent interpolation, no shear
//!   locking), consistent mass, straight-beam meshes, modal analysis.
//! * [`model`]: serde descriptions — [`RigidBody`], [`FlexibleBody`] (FFRF beam with reference
//!   conditions, optional modal / Craig–Bampton reduction and geometric stiffening),
//!   [`Marker`]s on any body point or node, [`Constraint`]s (revolute, fixed, prismatic,
//!   point-on-line, angle / point / coordinate drivers) and [`Force`]s (point loads, torques,
//!   spring–dampers, torsional spring–dampers = flexible joints, tyre–road contact).
//! * [`system`]: the validated [`Model`] and its [`Data`] workspace: M(q), Q(q, q̇, t), C(q, t),
//!   the analytic C_q, energies, rank check.
//! * [`statics`]: [`static_equilibrium`] (preloaded starts, static deflections).
//! * [`function`]: prescribed functions of time, including quintic [`TimeFunction::Hermite`]
//!   tables for joint trajectories from inverse kinematics.
//! * [`integrator`]: [`consistent_state`], the [`Scheme`] trait and [`simulate`] for
//!   `M q̈ + C_qᵀλ = Q`, `C = 0`, with generalized-α ([`GeneralizedAlpha`], index 3, fixed
//!   step); λ of a driver is its actuator force or torque (−λ on the driven side).
//! * [`bdf`]: [`Bdf`], variable-order (1–5) variable-step BDF (DASSL's Gear method) on the
//!   stabilised index-2 (Gear–Gupta–Leimkuhler) form, with local error control and optional
//!   interpolated output times; the same [`Solution`] and monitors, for a [`Model`] or any
//!   [`MechanicalSystem`].
//! * [`benchmarks`]: published benchmark models (Andrews' squeezing mechanism; Simeon's
//!   flexible slider-crank in the test set's own coordinates — a [`MechanicalSystem`] run by
//!   [`Bdf::integrate_system`] — and built with our FE rod).
//!
//! The multibody layer is planar (the source paper's mechanisms are planar); the beam
//! element is 3-D and the planar bodies use its in-plane restriction.
//!
//! ```
//! use flexbody::*;
//! // a 1 kg rod (length 1 m) pinned at one end, released horizontally
//! let rod = Body::Rigid(RigidBody {
//!     name: "rod".into(), mass: 1.0, inertia: 1.0 / 12.0, position: [0.5, 0.0], angle: 0.0,
//!     velocity: [0.0, 0.0], angular_velocity: 0.0,
//! });
//! let pin = Constraint {
//!     name: "pin".into(),
//!     kind: ConstraintKind::Revolute { a: Marker::ground(0.0, 0.0), b: Marker::local(0, -0.5, 0.0) },
//! };
//! let model = Model::new(ModelDescription {
//!     bodies: vec![rod], constraints: vec![pin], forces: vec![], gravity: [0.0, -9.81],
//! }).unwrap();
//! let (q, v) = model.initial_state();
//! let start = consistent_state(&model, &q, &v, 0.0).unwrap();
//! // initial angular acceleration m g d / (J + m d²) = 4.905 / (1/3) = 14.715 rad/s²
//! assert!((start.qdd[2] + 14.715).abs() < 1e-9);
//! let sol = simulate(&model, &GeneralizedAlpha::new(1e-3, 0.9), &start, 0.2).unwrap();
//! let last = sol.samples.last().unwrap();
//! assert!(last.position_residual < 1e-10);
//! assert!((last.energy.total() - sol.samples[0].energy.total()).abs() < 1e-5);
//! // the same with BDF at rtol = atol = 1e-9: no drift at position or velocity level
//! let bdf = simulate(&model, &Bdf::new(1e-9, 1e-9), &start, 0.2).unwrap();
//! let end = bdf.samples.last().unwrap();
//! assert!(end.position_residual < 1e-12 && end.velocity_residual < 1e-10);
//! assert!((end.q[2] - last.q[2]).abs() < 1e-5);
//! ```
pub mod bdf;
pub mod beam;
pub mod benchmarks;
mod error;
mod flexible;
pub mod function;
pub mod integrator;
pub mod model;
pub mod statics;
pub mod system;

pub use bdf::Bdf;
pub use error::FlexError;
pub use function::TimeFunction;
pub use integrator::{
    GeneralizedAlpha, Integrator, Sample, Scheme, Solution, State, Stats, consistent_state,
    constrained_accelerations, simulate,
};
pub use model::*;
pub use statics::{Equilibrium, static_equilibrium};
pub use system::{Data, Energy, MechanicalSystem, Model};
