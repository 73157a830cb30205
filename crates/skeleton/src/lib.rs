//! Articulated rigid-body trees: an immutable [`Model`] and a reusable [`Data`] workspace,
//! with forward kinematics, Jacobians, centre of mass, RNEA, CRBA, a tree-sparse LDLᵀ, ABA and
//! energies — Pinocchio's algorithms with MuJoCo-style flat, documented data.
//!
//! # Conventions
//! * **Units**: SI (m, kg, s, N, N·m, rad).
//! * **Spatial vectors are linear first**: a [`Motion`] is (v, ω), a [`Force`] is (f, n), as in
//!   Pinocchio and in `liegroup::SE3`'s tangent (ρ, φ) (Featherstone writes (ω, v)).
//! * **Numbering**: body 0 is the world; bodies are renumbered depth-first (pre-order) when
//!   the model is built, so `parent(i) < i` and subtrees are contiguous
//!   ([`Model::is_depth_first`]). Body i's joint owns `q[idx_q(i)..]` and `v[idx_v(i)..]`.
//! * **Frames**: each body's quantities live in its joint's child frame M (Pinocchio's joint
//!   frame); [`Data::velocity`] etc. are expressed there ("local"). The description's body
//!   frame B differs from M by the joint's `child_offset`. Joint Jacobians
//!   ([`Data::jacobian`]) are in the world frame; [`frame_jacobian`] converts (see
//!   [`ReferenceFrame`]).
//! * **Quaternions** are stored (x, y, z, w) in q (as Pinocchio). Free joints: q = (position of
//!   M in F, quaternion), v = (linear, angular) velocity of M in M. Spherical: v = ω in M.
//!   Kinematics normalises quaternions; zero ones are an error.
//! * **Errors**: every public entry point checks sizes and finiteness and returns a
//!   [`SkeletonError`] naming the element and value; nothing panics on user input, nothing
//!   prints, and no algorithm allocates after [`Data::new`].
//!
//! # Joints
//! Revolute, prismatic, spherical (nq 4, nv 3), free (nq 7, nv 6), weld, planar (nq = nv = 3)
//! and OpenSim-style custom joints: three rotations then three translations, each amount a
//! [`Function`] (constant, linear, natural cubic spline, OpenSim `SimmSpline`, piecewise linear, polynomial,
//! multiplier) of one coordinate of the joint. A coordinate may be *coupled* (OpenSim's
//! CoordinateCouplerConstraint): a function of an independent coordinate of the same joint,
//! and then it is not a degree of freedom.
//!
//! # Algorithms (one module each)
//! [`forward_kinematics`] (and `_velocity`, `_acceleration`), [`compute_joint_jacobians`],
//! [`frame_jacobian`], [`frame_jdot_v`], [`center_of_mass`], [`com_jacobian`], [`rnea`]
//! (with [`rnea_with_external_forces`], [`nonlinear_effects`], [`gravity_torques`]), [`crba`],
//! [`ldlt_factor`]/[`ldlt_solve`]/[`forward_dynamics`] (tree-sparse LDLᵀ), [`aba`],
//! [`kinetic_energy`], [`potential_energy`], [`integrate`], [`difference`], [`neutral`].
//!
//! # Limitations
//! * Couplings only between coordinates of one custom joint; a coupler across joints (or a
//!   function of several coordinates on one axis) is not supported.
//! * `locked` and `range` are recorded, not enforced by the dynamics
//!   ([`Model::lock_velocities`] zeroes locked velocities on request).
//! * No rotor inertia (armature), joint damping, or analytic derivatives of the algorithms.
//! * `Model`'s index getters (`parent(i)`, `joint(i)`, ...) panic on an out-of-range index,
//!   like slice indexing; algorithm entry points return errors instead.
//!
//! # Example
//! ```
//! use skeleton::{Model, Data, rnea, crba, aba};
//! use nalgebra::DVector;
//! let model = Model::new(skeleton::sample::humanoid_random(1)).unwrap();
//! let mut data = Data::new(&model);
//! let mut rng = skeleton::sample::Rng::new(7);
//! let q = skeleton::sample::random_configuration(&model, &mut rng);
//! let v = rng.vector(model.nv(), -1.0, 1.0);
//! let a = rng.vector(model.nv(), -1.0, 1.0);
//! let tau = rnea(&model, &mut data, &q, &v, &a).unwrap().clone();
//! let ddq = aba(&model, &mut data, &q, &v, &tau).unwrap();
//! assert!((ddq - &a).norm() < 1e-9 * a.norm());
//! ```

#![forbid(unsafe_code)]

mod aba;
mod com;
mod configuration;
mod crba;
mod data;
pub mod description;
mod energy;
mod error;
mod function;
mod jacobian;
pub mod joint;
mod kinematics;
mod ldlt;
mod model;
mod rnea;
pub mod sample;
pub mod spatial;

pub use aba::{aba, aba_with_external_forces};
pub use com::{center_of_mass, com_jacobian};
pub use configuration::{difference, integrate, neutral};
pub use crba::crba;
pub use data::Data;
pub use description::{
    BodyDescription, CoordinateDescription, CouplingDescription, FrameDescription,
    JointDescription, JointKindDescription, ModelDescription, PoseDescription,
    TransformAxisDescription,
};
pub use energy::{kinetic_energy, potential_energy};
pub use error::SkeletonError;
pub use function::{CompiledFunction, Function};
pub use jacobian::{compute_joint_jacobians, frame_jacobian, frame_jdot_v};
pub use joint::JointKind;
pub use kinematics::{
    ReferenceFrame, body_pose, forward_kinematics, forward_kinematics_acceleration,
    forward_kinematics_velocity, frame_acceleration, frame_pose, frame_velocity,
};
pub use ldlt::{forward_dynamics, ldlt_factor, ldlt_solve};
pub use model::{Coordinate, Frame, Model, NO_DOF, WORLD};
pub use rnea::{gravity_torques, nonlinear_effects, rnea, rnea_with_external_forces};
pub use spatial::{Force, Inertia, Motion, Transform};
