//! Innervation table: each muscle of a model mapped to its nerve and spinal roots (ventral rami).
