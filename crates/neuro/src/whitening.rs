//! Centring and PCA whitening of a channels × frames data matrix.
//!
//! The centred data `Xc = X − mean` (p channels × n frames) is factored as `Xc = U D Vᵀ`
//! (thin SVD, or the eigendecomposition of the smaller Gram matrix `Xc Xcᵀ` or `Xcᵀ Xc`;
//! when few components are kept of a large Gram matrix, only its leading eigenpairs by
//! subspace iteration with Rayleigh–Ritz).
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
    /// with variance below ~1e-13 of the largest are treated as rank-deficient. When few
    /// components are kept of a large Gram matrix (k ≤ min(p, n)/8, min(p, n) ≥ 512) only the
    /// leading eigenpairs are computed, as [`WhitenSolver::LeadingEigh`]. Default.
    #[default]
    Auto,
    /// Only the leading `b = k + max(k/2, 16)` eigenpairs of the smaller Gram matrix, by
    /// subspace iteration with Rayleigh–Ritz until the residuals of the k kept pairs are at
    /// rounding level (`‖G u − θ u‖ ≤ 256 ε θ₁`); falls back to the full eigendecomposition
    /// when that takes more than 16 iterations (slowly decaying spectrum). Then
    /// [`Whitening::variances`] holds the b leading variances only and [`Whitening::rank`]
    /// counts only among them (a lower bound of the rank, exact when below b).
    LeadingEigh,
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
    /// Variances along the principal directions (eigenvalues of the covariance, normalised
    /// by n), descending: all min(p, n) of them, or the leading ones computed by
    /// [`WhitenSolver::LeadingEigh`].
    pub variances: Vec<f64>,
    /// Total variance of the centred data (trace of the covariance, normalised by n).
    pub total_variance: f64,
    /// Numerical rank of the centred data (with [`WhitenSolver::LeadingEigh`]: counted among
    /// the computed directions only, so `min(rank, variances.len())`).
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
        let total = self.total_variance;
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
pub fn whiten(
    data: MatRef<'_, f64>,
    ncomponent: usize,
    settings: &WhiteningSettings,
) -> Result<(Whitening, Mat<f64>)> {
    whiten_with(data, ncomponent, settings, true)
}

/// Whitening that keeps every direction of the numerical rank: the full spectrum is needed,
/// so [`WhitenSolver::Auto`] and [`WhitenSolver::LeadingEigh`] use the full
/// eigendecomposition.
pub(crate) fn whiten_full_rank(
    data: MatRef<'_, f64>,
    settings: &WhiteningSettings,
) -> Result<(Whitening, Mat<f64>)> {
    let settings = WhiteningSettings {
        solver: match settings.solver {
            WhitenSolver::LeadingEigh => WhitenSolver::Auto,
            s => s,
        },
        ..*settings
    };
    let (w, _) = whiten_with(data, 1, &settings, false)?;
    whiten_with(data, w.rank, &settings, false)
}

/// Leading eigenpairs are computed instead of all when k ≤ q / `PARTIAL_RATIO` ...
const PARTIAL_RATIO: usize = 8;
/// ... and the Gram matrix has at least this order (below it the full solver is cheap).
const PARTIAL_MIN_ORDER: usize = 512;
/// Subspace iterations before falling back to the full eigendecomposition (each costs about
/// 1/12 of it at the study's size).
const PARTIAL_MAX_ITER: usize = 16;

#[allow(non_snake_case, clippy::needless_range_loop)]
fn whiten_with(
    data: MatRef<'_, f64>,
    ncomponent: usize,
    settings: &WhiteningSettings,
    allow_partial: bool,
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
    let total_variance = Xc
        .col_iter()
        .map(|c| c.iter().map(|x| x * x).sum::<f64>())
        .sum::<f64>()
        / n as f64;

    // principal directions U (p × m, or fewer leading ones) and singular values d (descending)
    let (mut U, d, squared) = if settings.solver == WhitenSolver::Svd {
        let svd = Xc
            .thin_svd()
            .map_err(|_| NeuroError::Decomposition { what: "thin SVD" })?;
        let d: Vec<f64> = (0..m).map(|i| svd.S()[i]).collect();
        (svd.U().to_owned(), d, false)
    } else {
        // the channel covariance Xc Xcᵀ, or the frame Gram matrix Xcᵀ Xc when it is smaller
        let channel_gram = settings.solver == WhitenSolver::CovarianceEigh || p <= n;
        let q = if channel_gram { p } else { n };
        let mut G = Mat::zeros(q, q);
        let (lhs, rhs) = if channel_gram {
            (Xc.as_ref(), Xc.transpose())
        } else {
            (Xc.transpose(), Xc.as_ref())
        };
        matmul(G.as_mut(), Accum::Replace, lhs, rhs, 1.0, par);
        let partial = match settings.solver {
            WhitenSolver::LeadingEigh => true,
            WhitenSolver::Auto => {
                allow_partial && PARTIAL_RATIO * ncomponent <= q && q >= PARTIAL_MIN_ORDER
            }
            _ => false,
        };
        let leading = if partial {
            leading_eigenpairs(G.as_ref(), ncomponent, par)?
        } else {
            None
        };
        let (vecs, vals) = match leading {
            Some(pairs) => pairs,
            None => all_eigenpairs(G.as_ref(), m)?,
        };
        let d: Vec<f64> = vals.iter().map(|v| v.max(0.0).sqrt()).collect();
        if channel_gram {
            (vecs, d, true)
        } else {
            // frames < channels: U = Xc V / d
            let mut U = Mat::zeros(p, vecs.ncols());
            matmul(
                U.as_mut(),
                Accum::Replace,
                Xc.as_ref(),
                vecs.as_ref(),
                1.0,
                par,
            );
            for c in 0..U.ncols() {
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
    for c in 0..U.ncols() {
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
            total_variance,
            rank,
        },
        z,
    ))
}

/// The top `m` eigenpairs of the symmetric `g` (descending), from its full eigendecomposition.
fn all_eigenpairs(g: MatRef<'_, f64>, m: usize) -> Result<(Mat<f64>, Vec<f64>)> {
    let q = g.nrows();
    let evd = g
        .self_adjoint_eigen(Side::Lower)
        .map_err(|_| NeuroError::Decomposition {
            what: "Gram eigendecomposition",
        })?;
    let vecs = Mat::from_fn(q, m, |i, c| evd.U()[(i, q - 1 - c)]);
    let vals = (0..m).map(|c| evd.S()[q - 1 - c]).collect();
    Ok((vecs, vals))
}

/// The leading `b = k + max(k/2, 16)` eigenpairs of the symmetric positive semi-definite `g`
/// (descending) by subspace iteration with Rayleigh–Ritz, or `None` when the k leading
/// residuals `‖g u − θ u‖` do not reach `256 ε θ₁` within [`PARTIAL_MAX_ITER`] iterations
/// (or b is not smaller than the order).
///
/// Each iteration multiplies the orthonormal basis Q by g, takes the Ritz pairs of
/// `Qᵀ g Q` and re-orthonormalises `g Q S` (its columns ordered by Ritz value); the start is
/// `g Ω` for a seeded Gaussian Ω, so the result is deterministic.
fn leading_eigenpairs(
    g: MatRef<'_, f64>,
    k: usize,
    par: faer::Par,
) -> Result<Option<(Mat<f64>, Vec<f64>)>> {
    let q = g.nrows();
    let b = k + (k / 2).max(16);
    if b >= q {
        return Ok(None);
    }
    let failed = || NeuroError::Decomposition {
        what: "Rayleigh–Ritz eigendecomposition",
    };
    let omega = crate::linalg::gaussian_matrix(q, b, 0x5eed);
    let mut y = Mat::zeros(q, b);
    matmul(y.as_mut(), Accum::Replace, g, omega.as_ref(), 1.0, par);
    let mut basis = y.qr().compute_thin_Q();
    let mut h = Mat::zeros(b, b);
    let mut vecs = Mat::zeros(q, b);
    let mut gvecs = Mat::zeros(q, b);
    let tol = 256.0 * f64::EPSILON;
    for _ in 0..PARTIAL_MAX_ITER {
        matmul(y.as_mut(), Accum::Replace, g, basis.as_ref(), 1.0, par);
        matmul(
            h.as_mut(),
            Accum::Replace,
            basis.transpose(),
            y.as_ref(),
            1.0,
            par,
        );
        let evd = h.self_adjoint_eigen(Side::Lower).map_err(|_| failed())?;
        // Ritz vectors and their images, ordered by descending Ritz value
        let s = Mat::from_fn(b, b, |i, c| evd.U()[(i, b - 1 - c)]);
        let theta: Vec<f64> = (0..b).map(|c| evd.S()[b - 1 - c]).collect();
        matmul(
            vecs.as_mut(),
            Accum::Replace,
            basis.as_ref(),
            s.as_ref(),
            1.0,
            par,
        );
        matmul(
            gvecs.as_mut(),
            Accum::Replace,
            y.as_ref(),
            s.as_ref(),
            1.0,
            par,
        );
        if theta[0].is_nan() || theta[0] <= 0.0 {
            return Ok(None);
        }
        let residual = (0..k)
            .map(|c| {
                gvecs
                    .col(c)
                    .iter()
                    .zip(vecs.col(c).iter())
                    .map(|(gv, v)| (gv - theta[c] * v).powi(2))
                    .sum::<f64>()
                    .sqrt()
            })
            .fold(0.0, f64::max);
        if residual <= tol * theta[0] {
            return Ok(Some((vecs, theta)));
        }
        basis = gvecs.qr().compute_thin_Q();
    }
    Ok(None)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::gaussian_matrix;

    /// 640 channels × 700 frames: 60 sources with scales decaying as 0.92^i (distinct
    /// variance gaps of ~15 %) mixed by a Gaussian matrix, plus 1e-3 noise.
    fn decaying_spectrum() -> Mat<f64> {
        let (p, n, r) = (640, 700, 60);
        let s = gaussian_matrix(r, n, 1);
        let a = gaussian_matrix(p, r, 2);
        let noise = gaussian_matrix(p, n, 3);
        let scaled = Mat::from_fn(r, n, |i, j| s[(i, j)] * 0.92f64.powi(i as i32));
        let mut x = &a * &scaled;
        x += noise * faer::Scale(1e-3);
        x
    }

    fn max_abs(m: MatRef<'_, f64>) -> f64 {
        m.col_iter()
            .flat_map(|c| c.iter().copied().collect::<Vec<_>>())
            .fold(0.0, |a, b| a.max(b.abs()))
    }

    /// The leading eigenpairs equal the full eigendecomposition's: the projector onto the k
    /// kept directions to 1e-10 (it is unique for the gap θ_k > θ_{k+1}; rounding of the
    /// full solver is ~1e-14), the variances to 1e-12 relative, and the whitening matrices
    /// and signals to 1e-10 relative (each direction is unique up to the sign convention).
    #[test]
    fn leading_eigenpairs_match_full_decomposition() {
        let x = decaying_spectrum();
        let k = 30;
        let solver = |solver| WhiteningSettings {
            solver,
            ..Default::default()
        };
        let (full, z_full) = whiten(x.as_ref(), k, &solver(WhitenSolver::CovarianceEigh)).unwrap();
        let (lead, z_lead) = whiten(x.as_ref(), k, &solver(WhitenSolver::LeadingEigh)).unwrap();
        let (auto, z_auto) = whiten(x.as_ref(), k, &solver(WhitenSolver::Auto)).unwrap();
        assert_eq!(lead.variances.len(), k + 16);
        assert_eq!(full.variances.len(), 640);
        assert_eq!(
            (&auto, &z_auto),
            (&lead, &z_lead),
            "Auto takes the leading solver here"
        );

        let projector = |w: &Whitening| &w.dewhitening * &w.whitening;
        let dp = max_abs((projector(&full) - projector(&lead)).as_ref());
        assert!(dp < 1e-10, "projector differs by {dp:e}");
        for (a, b) in full.variances.iter().zip(&lead.variances).take(k) {
            assert!((a - b).abs() <= 1e-12 * a, "{a} vs {b}");
        }
        let scale = max_abs(full.whitening.as_ref());
        let dk = max_abs((&full.whitening - &lead.whitening).as_ref());
        assert!(
            dk < 1e-10 * scale,
            "whitening differs by {dk:e} (scale {scale:e})"
        );
        let dz = max_abs((&z_full - &z_lead).as_ref());
        assert!(dz < 1e-10 * max_abs(z_full.as_ref()), "z differs by {dz:e}");
        assert!((full.total_variance - lead.total_variance).abs() <= 1e-12 * full.total_variance);
        assert!((full.explained_variance_ratio() - lead.explained_variance_ratio()).abs() < 1e-12);
        assert_eq!(full.rank, 640);
        assert_eq!(lead.rank, k + 16);
    }

    /// A flat (Marchenko–Pastur) spectrum has no gap to converge on: the subspace iteration
    /// gives up and the full eigendecomposition is used, with the same result.
    #[test]
    fn flat_spectrum_falls_back_to_full_decomposition() {
        let x = gaussian_matrix(600, 650, 4);
        let mut g = Mat::zeros(600, 600);
        let c = centred_copy(x.as_ref(), &channel_means(x.as_ref()));
        matmul(
            g.as_mut(),
            Accum::Replace,
            c.as_ref(),
            c.transpose(),
            1.0,
            faer::Par::Seq,
        );
        assert!(
            leading_eigenpairs(g.as_ref(), 20, faer::Par::Seq)
                .unwrap()
                .is_none()
        );
        let settings = |solver| WhiteningSettings {
            solver,
            ..Default::default()
        };
        let lead = whiten(x.as_ref(), 20, &settings(WhitenSolver::LeadingEigh)).unwrap();
        let full = whiten(x.as_ref(), 20, &settings(WhitenSolver::CovarianceEigh)).unwrap();
        assert_eq!(lead, full);
    }

    /// 600 channels spanning 10 directions: the leading solver finds the rank among its
    /// computed directions and rejects 12 components, as the full solver does.
    #[test]
    fn leading_solver_detects_rank_deficiency() {
        let x = &gaussian_matrix(600, 10, 5) * &gaussian_matrix(10, 700, 6);
        for solver in [WhitenSolver::LeadingEigh, WhitenSolver::CovarianceEigh] {
            let settings = WhiteningSettings {
                solver,
                ..Default::default()
            };
            let err = whiten(x.as_ref(), 12, &settings).unwrap_err();
            assert!(
                matches!(
                    err,
                    NeuroError::TooManyComponents {
                        rank: 10,
                        requested: 12,
                        ..
                    }
                ),
                "{solver:?}: {err}"
            );
            assert_eq!(
                whiten(x.as_ref(), 10, &settings).unwrap().0.ncomponent(),
                10
            );
        }
    }
}
