//! Centring and PCA whitening of a channels × frames data matrix.
//!
//! The centred data `Xc = X − mean` (p channels × n frames) is factored as `Xc = U D Vᵀ`
//! (thin SVD, or the eigendecomposition of the smaller Gram matrix `Xc Xcᵀ` or `Xcᵀ Xc`).
//! Keeping the top k directions, the whitening matrix is `K = √n · D_k⁻¹ U_kᵀ` (k × p), so
//! `z = K Xc` has identity covariance (normalised by n), exactly as scikit-learn's FastICA
//! (`whiten='unit-variance'`), including its sign convention: the first entry of every
//! column of `U` is made non-negative.

use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, MatRef, Side, get_global_parallelism};
use serde::{Deserialize, Serialize};

use crate::error::{NeuroError, Result};
use crate::linalg::{check_finite, serde_mat};

/// How the principal directions are computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum WhitenSolver {
    /// Eigendecomposition of the smaller Gram matrix (`Xc Xcᵀ` when channels ≤ frames, else
    /// `Xcᵀ Xc`): the fastest for every shape. It squares the condition number, so directions
    /// with variance below ~1e-13 of the largest are treated as rank-deficient. Default.
    #[default]
    Auto,
    /// Eigendecomposition of the channel covariance `Xc Xcᵀ` (p × p) whatever the shape.
    CovarianceEigh,
    /// Thin SVD of `Xc`: slower, but resolves directions down to ~1e-16 of the largest.
    Svd,
}

/// What to do with channels that are constant over all frames (e.g. wires never loaded).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum ConstantChannels {
    /// Return [`NeuroError::ConstantChannel`] naming the first one. Default.
    #[default]
    Reject,
    /// Keep them: after centring they are zero and carry no variance, so they get zero
    /// loading in every component and are reconstructed exactly.
    Allow,
}

/// Settings of the whitening step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct WhiteningSettings {
    /// Factorization used (default: [`WhitenSolver::Auto`]).
    pub solver: WhitenSolver,
    /// Policy for constant channels (default: [`ConstantChannels::Reject`]).
    pub constant_channels: ConstantChannels,
}

/// A fitted PCA whitening: `z = whitening · (x − mean)`, `x ≈ mean + dewhitening · z`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Whitening {
    /// Channel means, length p.
    pub mean: Vec<f64>,
    /// Whitening matrix `K = √n D_k⁻¹ U_kᵀ`, k × p.
    #[serde(with = "serde_mat")]
    pub whitening: Mat<f64>,
    /// Its pseudo-inverse `U_k D_k / √n`, p × k.
    #[serde(with = "serde_mat")]
    pub dewhitening: Mat<f64>,
    /// All variances along the principal directions (eigenvalues of the covariance,
    /// normalised by n), descending, length min(p, n).
    pub variances: Vec<f64>,
    /// Numerical rank of the centred data.
    pub rank: usize,
}

impl Whitening {
    /// Number of channels p.
    pub fn nchannel(&self) -> usize {
        self.mean.len()
    }

    /// Number of kept components k.
    pub fn ncomponent(&self) -> usize {
        self.whitening.nrows()
    }

    /// Fraction of the total variance carried by the kept components, in [0, 1].
    pub fn explained_variance_ratio(&self) -> f64 {
        let total: f64 = self.variances.iter().sum();
        if total <= 0.0 {
            return 0.0;
        }
        self.variances[..self.ncomponent()].iter().sum::<f64>() / total
    }

    /// Whitened signals `z = K (x − mean)` of a p × n' data matrix, k × n'.
    pub fn transform(&self, data: MatRef<'_, f64>) -> Result<Mat<f64>> {
        crate::linalg::check_shape("data", data, self.nchannel(), data.ncols())?;
        check_finite("data", data)?;
        let centred = centred_copy(data, &self.mean);
        let mut z = Mat::zeros(self.ncomponent(), data.ncols());
        matmul(
            z.as_mut(),
            Accum::Replace,
            self.whitening.as_ref(),
            centred.as_ref(),
            1.0,
            get_global_parallelism(),
        );
        Ok(z)
    }
}

/// Checks a channels × frames data matrix: shape, finiteness and (per `policy`) constant
/// channels.
pub(crate) fn validate_data(data: MatRef<'_, f64>, policy: ConstantChannels) -> Result<()> {
    let (p, n) = (data.nrows(), data.ncols());
    if p == 0 || n < 2 {
        return Err(NeuroError::EmptyData {
            channels: p,
            frames: n,
        });
    }
    check_finite("data", data)?;
    if policy == ConstantChannels::Reject {
        for i in 0..p {
            let first = data[(i, 0)];
            if (1..n).all(|j| data[(i, j)] == first) {
                return Err(NeuroError::ConstantChannel {
                    channel: i,
                    value: first,
                });
            }
        }
    }
    Ok(())
}

/// Channel means of a channels × frames matrix.
pub(crate) fn channel_means(data: MatRef<'_, f64>) -> Vec<f64> {
    let n = data.ncols() as f64;
    let mut mean = vec![0.0; data.nrows()];
    for j in 0..data.ncols() {
        for (i, m) in mean.iter_mut().enumerate() {
            *m += data[(i, j)];
        }
    }
    mean.iter_mut().for_each(|m| *m /= n);
    mean
}

fn centred_copy(data: MatRef<'_, f64>, mean: &[f64]) -> Mat<f64> {
    Mat::from_fn(data.nrows(), data.ncols(), |i, j| data[(i, j)] - mean[i])
}

/// Centres and whitens `data` (p channels × n frames) onto its top `ncomponent` principal
/// directions.
///
/// Returns the fitted [`Whitening`] and the whitened signals `z` (k × n, identity covariance).
///
/// # Errors
/// [`NeuroError::EmptyData`], [`NeuroError::NonFinite`], [`NeuroError::ConstantChannel`]
/// (unless allowed), [`NeuroError::InvalidSetting`] for `ncomponent == 0`,
/// [`NeuroError::TooManyComponents`] when `ncomponent` exceeds the numerical rank.
#[allow(non_snake_case, clippy::needless_range_loop)]
pub fn whiten(
    data: MatRef<'_, f64>,
    ncomponent: usize,
    settings: &WhiteningSettings,
) -> Result<(Whitening, Mat<f64>)> {
    validate_data(data, settings.constant_channels)?;
    let (p, n) = (data.nrows(), data.ncols());
    if ncomponent == 0 {
        return Err(NeuroError::InvalidSetting {
            name: "n_components",
            value: "0".into(),
            reason: "must be ≥ 1",
        });
    }
    let par = get_global_parallelism();
    let mean = channel_means(data);
    let Xc = centred_copy(data, &mean);
    let m = p.min(n);

    // principal directions U (p × m) and singular values d (descending)
    let (mut U, d, squared) = match (settings.solver, p <= n) {
        (WhitenSolver::Svd, _) => {
            let svd = Xc
                .thin_svd()
                .map_err(|_| NeuroError::Decomposition { what: "thin SVD" })?;
            let d: Vec<f64> = (0..m).map(|i| svd.S()[i]).collect();
            (svd.U().to_owned(), d, false)
        }
        (WhitenSolver::CovarianceEigh, _) | (WhitenSolver::Auto, true) => {
            let mut G = Mat::zeros(p, p);
            matmul(
                G.as_mut(),
                Accum::Replace,
                Xc.as_ref(),
                Xc.transpose(),
                1.0,
                par,
            );
            let evd = G
                .self_adjoint_eigen(Side::Lower)
                .map_err(|_| NeuroError::Decomposition {
                    what: "covariance eigendecomposition",
                })?;
            let mut U = Mat::zeros(p, m);
            let mut d = vec![0.0; m];
            for c in 0..m {
                let src = p - 1 - c;
                d[c] = evd.S()[src].max(0.0).sqrt();
                U.col_mut(c).copy_from(evd.U().col(src));
            }
            (U, d, true)
        }
        (WhitenSolver::Auto, false) => {
            // frames < channels: eigendecomposition of the frame Gram matrix, U = Xc V / d
            let mut G = Mat::zeros(n, n);
            matmul(
                G.as_mut(),
                Accum::Replace,
                Xc.transpose(),
                Xc.as_ref(),
                1.0,
                par,
            );
            let evd = G
                .self_adjoint_eigen(Side::Lower)
                .map_err(|_| NeuroError::Decomposition {
                    what: "Gram eigendecomposition",
                })?;
            let mut V = Mat::zeros(n, m);
            let mut d = vec![0.0; m];
            for c in 0..m {
                let src = n - 1 - c;
                d[c] = evd.S()[src].max(0.0).sqrt();
                V.col_mut(c).copy_from(evd.U().col(src));
            }
            let mut U = Mat::zeros(p, m);
            matmul(
                U.as_mut(),
                Accum::Replace,
                Xc.as_ref(),
                V.as_ref(),
                1.0,
                par,
            );
            for c in 0..m {
                let s = if d[c] > 0.0 { 1.0 / d[c] } else { 0.0 };
                U.col_mut(c).iter_mut().for_each(|x| *x *= s);
            }
            (U, d, true)
        }
    };

    // numerical rank: a Gram eigendecomposition resolves d² to ~eps·d_max², an SVD d to ~eps·d_max
    let dmax = d.first().copied().unwrap_or(0.0);
    let eps = f64::EPSILON * (p.max(n) as f64);
    let threshold = if squared {
        dmax * (10.0 * eps).sqrt()
    } else {
        dmax * 10.0 * eps
    };
    let rank = d.iter().take_while(|&&x| x > threshold && x > 0.0).count();
    if ncomponent > rank {
        return Err(NeuroError::TooManyComponents {
            requested: ncomponent,
            rank,
            channels: p,
            frames: n,
        });
    }

    // sign convention of scikit-learn: first entry of each direction non-negative
    for c in 0..m {
        if U[(0, c)] < 0.0 {
            U.col_mut(c).iter_mut().for_each(|x| *x = -*x);
        }
    }

    let k = ncomponent;
    let sqrt_n = (n as f64).sqrt();
    let whitening = Mat::from_fn(k, p, |c, i| U[(i, c)] * sqrt_n / d[c]);
    let dewhitening = Mat::from_fn(p, k, |i, c| U[(i, c)] * d[c] / sqrt_n);
    let mut z = Mat::zeros(k, n);
    matmul(
        z.as_mut(),
        Accum::Replace,
        whitening.as_ref(),
        Xc.as_ref(),
        1.0,
        par,
    );
    let variances = d.iter().map(|x| x * x / n as f64).collect();
    Ok((
        Whitening {
            mean,
            whitening,
            dewhitening,
            variances,
            rank,
        },
        z,
    ))
}
