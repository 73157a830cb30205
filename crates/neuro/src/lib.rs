//! FastICA of muscle tensions and the anatomically masked three-layer network
