//! The crate's error type.

/// Everything that can go wrong in `neuro`: bad input data, bad settings, shape mismatches and
/// failed factorizations. Messages name the channel, frame, dimension or setting concerned.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NeuroError {
    /// The data matrix has no channels or too few frames to estimate a covariance.
    #[error("data has {channels} channels × {frames} frames: need ≥ 1 channel and ≥ 2 frames")]
    EmptyData {
        /// Number of channels (rows).
        channels: usize,
        /// Number of frames (columns).
        frames: usize,
    },
    /// A data entry is NaN or infinite.
    #[error("{what}: channel {channel}, frame {frame} is {value} (must be finite)")]
    NonFinite {
        /// Which matrix (e.g. "data", "targets").
        what: &'static str,
        /// Channel (row) index.
        channel: usize,
        /// Frame (column) index.
        frame: usize,
        /// The offending value.
        value: f64,
    },
    /// A channel has zero variance (it is constant over all frames).
    #[error("channel {channel} is constant (value {value}) over all frames")]
    ConstantChannel {
        /// Channel (row) index.
        channel: usize,
        /// Its constant value.
        value: f64,
    },
    /// More components were requested than the centred data has independent directions.
    #[error(
        "{requested} components requested but the centred data ({channels} channels × {frames} frames) has numerical rank {rank}"
    )]
    TooManyComponents {
        /// Components requested.
        requested: usize,
        /// Numerical rank of the centred data.
        rank: usize,
        /// Number of channels.
        channels: usize,
        /// Number of frames.
        frames: usize,
    },
    /// A matrix or vector has the wrong shape.
    #[error("{what}: expected {expected_rows}×{expected_cols}, found {found_rows}×{found_cols}")]
    ShapeMismatch {
        /// Which argument.
        what: &'static str,
        /// Expected number of rows.
        expected_rows: usize,
        /// Expected number of columns.
        expected_cols: usize,
        /// Actual number of rows.
        found_rows: usize,
        /// Actual number of columns.
        found_cols: usize,
    },
    /// An index (channel, ramus, wire…) is outside its range.
    #[error("{what} index {index} out of range (must be < {len})")]
    IndexOutOfRange {
        /// What is indexed.
        what: &'static str,
        /// The index given.
        index: usize,
        /// The valid length.
        len: usize,
    },
    /// A wire is not innervated by the ramus named (no connection in the mask).
    #[error("wire {wire} is not connected to ramus {ramus}")]
    NotConnected {
        /// Ramus (middle neuron) index.
        ramus: usize,
        /// Wire (output neuron) index.
        wire: usize,
    },
    /// A setting has an invalid value.
    #[error("setting `{name}` = {value}: {reason}")]
    InvalidSetting {
        /// Setting name.
        name: &'static str,
        /// The value given (formatted).
        value: String,
        /// Why it is invalid.
        reason: &'static str,
    },
    /// A dense factorization (eigendecomposition or SVD) did not converge.
    #[error("{what} did not converge")]
    Decomposition {
        /// Which decomposition.
        what: &'static str,
    },
}

/// Result alias for `neuro`.
pub type Result<T> = std::result::Result<T, NeuroError>;
