//! Sinew: musculoskeletal biomechanics and rigid–flexible multibody dynamics.
//!
//! This facade re-exports the workspace crates so that `sinew::liegroup::SO3`
//! works from one dependency. Each crate is also usable on its own.

pub use flexbody;
pub use liegroup;
pub use muscle;
pub use musculoskeletal;
pub use neuro;
pub use optim;
pub use skeleton;
pub use wrapping;
