//! Marker inverse kinematics (OpenSim InverseKinematicsTool): weighted least squares over
//! markers and coordinate tasks, frame by frame.
//!
//! Each frame minimises OpenSim's (Simbody Assembler's) objective
//!
//! ```text
//! f(q) = Σₘ wₘ |xₘ(q) − oₘ|² / (2 Σₘ wₘ)  +  Σ꜀ w꜀ (q꜀ − v꜀)² / 2
//! ```
//!
//! over the markers `m` observed in that frame (model marker `xₘ`, experimental `oₘ`, weights
//! from the `IKMarkerTask`s; a marker blank or NaN in the `.trc` is dropped for that frame, as
//! OpenSim does) and the coordinate tasks `c` (target `default_value`, `manual_value` or a
//! quintic GCV spline of the `coordinate_file` column). The free variables are the coordinates
//! that are neither locked (held at `default_value`) nor dependent (set by their
//! `CoordinateCouplerConstraint`, i.e. constraints enforced exactly, OpenSim's
//! `constraint_weight = ∞`); `clamped` coordinates stay within their `range`.
//!
//! The solver is a projected Levenberg–Marquardt (Gauss–Newton with Marquardt damping; bound
//! variables leave the step while the gradient pushes them outward) on the analytic Jacobian:
//! ∂xₘ/∂q from the skeleton's world joint Jacobian (custom-joint function derivatives
//! included), chained through coupler derivatives f′ for dependent coordinates. Frames are
//! solved in time order, each warm-started from the previous solution (the first from the
//! default pose), exactly as OpenSim's `track`: that makes the result independent of thread
//! count and a frame costs well under a millisecond, so the sequence is not parallelised.
//!
//! # Example
//! ```
//! use musculoskeletal::ik::{IkOptions, IkProblem, IkTaskSet, solve};
//! use musculoskeletal::motion::MarkerData;
//! use musculoskeletal::Model;
//! let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/opensim/arm26");
//! let model = Model::import(format!("{dir}/arm26.osim")).unwrap();
//! let trc = MarkerData::from_file(format!("{dir}/arm26_elbow_flex.trc")).unwrap();
//! // no setup: every model marker found in the .trc at weight 1
//! let tasks = IkTaskSet::uniform(model.description().markers.iter().map(|m| m.name.as_str()));
//! let problem = IkProblem::new(&model, &trc, &tasks, None).unwrap();
//! let options = IkOptions { time_range: (0.0, 0.1), ..IkOptions::default() };
//! let result = solve(&model, &problem, &options, &|_| {}).unwrap();
//! assert_eq!(result.coordinates.labels(), ["r_shoulder_elev", "r_elbow_flex"]);
//! assert!(result.frames.iter().all(|f| f.rms < 0.01)); // metres
//! ```

mod setup;
mod solver;

pub use setup::{CoordinateTarget, CoordinateTask, IkTaskSet, InverseKinematicsSetup, MarkerTask};
pub use solver::{
    FrameErrors, IkData, IkOptions, IkProblem, IkSolution, MissingMarker, SkippedFrame, solve,
};

pub use crate::tools::BadFrame;
