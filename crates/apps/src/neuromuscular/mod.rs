//! Study B: the whole-body neuromuscular network (`sinew tensions`, `sinew neuromuscular`).

pub mod ica;
pub mod innervation;
pub mod network;
pub mod reflex;
pub mod study;
