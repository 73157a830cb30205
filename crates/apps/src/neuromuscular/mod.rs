//! Study B: the whole-body neuromuscular network (`sinew tensions`, `sinew neuromuscular`).

pub mod innervation;
