//! Musculoskeletal models: OpenSim `.osim` import, motion files, musculotendon lengths and
//! moment arms, and inverse dynamics with external loads.

pub mod error;
pub mod expression;
pub mod motion;
pub mod osim;
mod xml;

pub use error::{MusculoskeletalError, Result};
pub mod model;
pub mod paths;

pub use model::{Model, PointInsideWrap};
pub use paths::{PathData, WrapMode};
pub mod dynamics;
pub mod forward_dynamics;

pub use dynamics::{AppliedLoad, DynamicsData};
pub mod ik;
pub mod static_optimization;
pub mod tensions;
pub mod tools;
