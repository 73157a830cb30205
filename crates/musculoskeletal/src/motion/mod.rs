//! Motion data and tool setups in OpenSim's file formats: time-series tables (`.sto`, `.mot`),
//! marker trajectories (`.trc`), external loads (`ExternalLoads` XML with its GRF table), and the
//! InverseDynamicsTool / AnalyzeTool (StaticOptimization) setup files; plus OpenSim's coordinate
//! processing (padding, zero-phase Butterworth low-pass, quintic GCV spline for q, q̇, q̈).
//!
//! Everything inside is SI (m, s, N, N·m, rad); degrees and millimetres are converted at the
//! edge. Values handed on are finite: missing markers carry a validity flag, and NaN or infinite
//! numbers in a file are errors naming the file, line and column.
//!
//! # Example
//! ```
//! use musculoskeletal::motion::Storage;
//! use std::path::Path;
//! let text = "Coordinates\nversion=1\nnRows=2\nnColumns=2\ninDegrees=yes\nendheader\n\
//!             time\tknee_angle_r\n0.0\t90\n0.1\t45\n";
//! let mut q = Storage::parse(text, Path::new("inline.mot"), true).unwrap();
//! q.convert_degrees_to_radians(|label| label.starts_with("knee"));
//! let knee = q.column_by_label("knee_angle_r").unwrap();
//! assert!((knee[0] - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
//! ```

mod error;
mod external_loads;
mod filter;
mod gcv_spline;
mod setup;
mod storage;
mod trc;
pub(crate) mod xml;

pub use error::{MotionError, Result};
pub use external_loads::{ExternalForceSpec, ExternalForceValue, ExternalLoads, ExternalLoadsData};
pub use filter::{ProcessedCoordinates, lowpass_iir, pad_signal};
pub use gcv_spline::{GcvSpline, GcvSplineSet, Smoothing};
pub use setup::{AnalyzeSetup, InverseDynamicsSetup, StaticOptimizationSettings};
pub use storage::{Storage, refuse_overwriting_input, write_atomic};
pub use trc::MarkerData;
