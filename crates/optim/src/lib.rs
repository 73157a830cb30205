//! LP/QP on [clarabel](https://crates.io/crates/clarabel) for muscle-force estimation.
//!
//! * [`active_set`]: a dense dual active-set solver for `min Σ w x²` subject to `Bx = b` and
//!   bounds — the default for static optimisation with p = 2 (exact to rounding, a few µs at
//!   gait size), falling back to clarabel when degenerate or infeasible ([`QpMethod`]).
//! * [`conic`]: a thin typed layer over clarabel — a sparse problem builder
//!   ([`ProblemBuilder`], CSC assembly, bounds as cone rows), settings, and checked results
//!   ([`Solution`] with status, objective, primal/dual, recomputed KKT residuals, iterations);
//!   every status other than "solved" is a typed [`OptimError`].
//! * [`static_opt`]: static optimisation (OpenSim's definition), `Σ w aᵖ` with p = 2 as a QP
//!   and p ≠ 2 through power cones, affine muscle forces, reserves, activation bounds.
//! * [`tension`](mod@tension): the relaxed wire-tension LP of study B (torque slack, bias toward f*,
//!   tension bounds, group equalisation) and its sum-of-squares QP variant.
//! * [`contact`]: the ground-contact QP from the 6 root rows (friction cones as second-order
//!   cones or a pyramid, unilateral normals, CoP in the support polygon).
//! * [`batch`]: rayon over frames, results in frame order, bit-identical at any thread count.
//!
//! Units are SI (N, N·m, m). Library code never panics on valid or invalid user input and
//! never prints.

// index loops over several parallel arrays read better than zipped iterators in the kernels
#![allow(clippy::needless_range_loop)]

pub mod active_set;
pub mod batch;
pub mod conic;
pub mod contact;
pub mod dense;
pub mod error;
pub mod matrix;
pub mod sample;
mod serde_inf;
pub mod static_opt;
pub mod tension;

pub use batch::solve_batch;
pub use conic::{
    AlmostSolvedPolicy, Cone, ConicProblem, Kkt, ProblemBuilder, QpMethod, RowKind, Solution,
    SolverSettings, Status, kkt_residuals, solve,
};
pub use contact::{
    ContactFrame, ContactModel, ContactPoint, ContactResult, FrictionModel, center_of_pressure,
    contact_forces, contact_forces_batch, contact_forces_with,
};
pub use error::{FrameTag, OptimError, Result, Stall};
pub use matrix::SparseMatrix;
pub use static_opt::{
    Reserve, StaticOptFrame, StaticOptModel, StaticOptResult, static_optimization,
    static_optimization_batch, static_optimization_with,
};
pub use tension::{
    TensionFrame, TensionModel, TensionObjective, TensionResult, tension, tension_batch,
    tension_with,
};
