//! Musculoskeletal models: OpenSim .osim import, motion files, muscle lengths, moment arms, inverse dynamics
