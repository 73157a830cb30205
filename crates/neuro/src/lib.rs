//! FastICA of muscle tensions and the anatomically masked three-layer network (study B,
//! steps 4–6: Nakamura, Yamane et al., "Macroscopic modeling and identification of the human
//! neuromuscular network").
//!
//! - [`whiten`]: centring and PCA whitening (eigendecomposition of the smaller Gram matrix —
//!   only its leading eigenpairs when few components are kept — or thin SVD), with dimension
//!   reduction and rank checks.
//! - [`fast_ica`]: FastICA, symmetric or deflation, logcosh/exp/cube contrasts, matching
//!   scikit-learn's `FastICA` on the same input and initial matrix; [`amuse`] and [`sobi`]:
//!   second-order methods for smooth, temporally correlated signals.
//! - [`metrics`]: Amari index, component matching, per-channel reconstruction error, stability
//!   over seeds.
//! - [`MaskedNetwork`]: input (ICA signals) → middle (spinal rami, fully connected) → output
//!   (wires, only where the ramus × wire [`Connectivity`] allows), trained full-batch with Adam
//!   or L-BFGS by [`train`]; [`analysis`]: `P = C · W_ICA` row peaks and weight-sign tables.
//!
//! Data matrices are channels × frames (the paper's `f = W_ICA s`: tensions of p wires over n
//! frames). All dense linear algebra is faer's.
//!
//! # Example
//! Separate two mixed sources, then learn the tensions from them through a masked network:
//! ```
//! use faer::Mat;
//! use neuro::*;
//! let n = 2000;
//! let s = Mat::from_fn(2, n, |i, j| {
//!     let t = j as f64 * 0.01;
//!     if i == 0 { (3.0 * t).sin().signum() } else { (1.3 * t).fract() - 0.5 }
//! });
//! let a = faer::mat![[1.0, 0.2], [0.4, 1.0], [0.7, 0.7]];
//! let tensions = &a * &s;
//! let ica = fast_ica(tensions.as_ref(), &FastIcaSettings { n_components: Some(2), ..Default::default() })?;
//! assert!(amari_index_unmixing(ica.unmixing.as_ref(), a.as_ref())? < 0.02);
//!
//! // two rami; ramus 0 reaches wires 0 and 2, ramus 1 wires 1 and 2
//! let c = Connectivity::from_pairs(2, 3, &[(0, 0), (0, 2), (1, 1), (1, 2)])?;
//! let mut net = MaskedNetwork::new(2, c, Activation::Linear, Activation::Linear, 0)?;
//! let set = TrainingSet::new(ica.sources.as_ref(), tensions.as_ref())?;
//! let report = train(&mut net, &set, &TrainSettings::default())?;
//! assert!(net.evaluate(&set)?.max_relative < 1e-3);
//! assert_eq!(net.output_weight(1, 0), None); // forbidden by the mask
//! # let _ = report;
//! # Ok::<(), neuro::NeuroError>(())
//! ```

/// The faer version this crate's API uses (matrices in and out are `faer::Mat`/`MatRef`).
pub use faer;

pub mod analysis;
mod connectivity;
mod elementwise;
mod error;
mod fastica;
mod linalg;
pub mod metrics;
mod network;
mod sobi;
mod train;
mod whitening;

pub use analysis::{
    RowPeak, SignAgreement, WireWeight, innervation_projection, ramus_weights, row_peaks,
    sign_agreement,
};
pub use connectivity::Connectivity;
pub use error::{NeuroError, Result};
pub use fastica::{
    Contrast, FastIcaSettings, IcaAlgorithm, IcaDecomposition, IcaRotation, IcaWarning,
    MIN_FRAMES_PER_COMPONENT, fast_ica, fast_ica_with_init, ica_rotation,
};
pub use linalg::gaussian_matrix;
pub use metrics::{
    ChannelErrors, ComponentMatch, ComponentStability, Stability, amari_index, amari_index_mixings,
    amari_index_unmixing, components_by_variance, match_components, reconstruct,
    reconstruction_error, row_correlations, stability,
};
pub use network::{Activation, MaskedNetwork, NetworkData, TrainingSet};
pub use sobi::{SecondOrderSettings, amuse, sobi};
pub use train::{
    AdamSettings, LbfgsSettings, Optimizer, TrainReport, TrainSettings, TrainStatus, train,
};
pub use whitening::{ConstantChannels, WhitenSolver, Whitening, WhiteningSettings, whiten};
