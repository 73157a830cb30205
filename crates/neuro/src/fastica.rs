//! FastICA (Hyvärinen 1999; Hyvärinen & Oja 2000) on faer.
//!
//! The data `X` (p channels × n frames) is whitened to `z = K (X − mean)` (see
//! [`crate::whitening`]) and an orthogonal `W` (k × k) is found by the fixed-point iteration
//! `w⁺ = E{z g(wᵀz)} − E{g′(wᵀz)} w`, either for all rows at once followed by symmetric
//! decorrelation `W ← (W Wᵀ)^{-1/2} W` ([`IcaAlgorithm::Symmetric`]) or one row at a time
//! with Gram–Schmidt against the rows already found ([`IcaAlgorithm::Deflation`]).
//! The iteration, its convergence test and the final unit-variance scaling are those of
//! scikit-learn's `FastICA` (`sklearn/decomposition/_fastica.py`), so the same whitened input
//! and initial matrix give the same components.

use faer::diag::Diag;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::evd::{ComputeEigenvectors, self_adjoint_evd, self_adjoint_evd_scratch};
use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, MatMut, MatRef, Par, get_global_parallelism};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::elementwise;
use crate::error::{NeuroError, Result};
use crate::linalg::{check_finite, check_shape, gaussian_matrix, serde_mat};
use crate::whitening::{Whitening, WhiteningSettings, whiten, whiten_full_rank};

/// Frames per component below which separation is unreliable (synthetic tests with 1190
/// channels × 1344 frames fail from ~70 components on, i.e. below ~20 frames per component).
pub const MIN_FRAMES_PER_COMPONENT: usize = 20;

/// The non-quadratic contrast `G` and its derivative `g`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Contrast {
    /// `G(u) = log cosh(a u)/a`, `g = tanh(a u)`: general purpose; `a` in [1, 2].
    LogCosh {
        /// The scale `a` (scikit-learn's `alpha`), default 1.
        alpha: f64,
    },
    /// `G(u) = −exp(−u²/2)`, `g = u exp(−u²/2)`: very super-Gaussian sources, robust to outliers.
    Exp,
    /// `G(u) = u⁴/4`, `g = u³`: kurtosis; fast but sensitive to outliers.
    Cube,
}

impl Default for Contrast {
    fn default() -> Self {
        Contrast::LogCosh { alpha: 1.0 }
    }
}

impl Contrast {
    /// Applies `g` in place to `u` and returns the sum of `g′` over it.
    #[inline]
    fn apply(self, u: &mut [f64]) -> f64 {
        match self {
            Contrast::LogCosh { alpha } => elementwise::logcosh_in_place(u, alpha),
            Contrast::Exp => elementwise::exp_contrast_in_place(u),
            Contrast::Cube => elementwise::cube_in_place(u),
        }
    }
}

/// How the rows of the unmixing rotation are found.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum IcaAlgorithm {
    /// All rows at once with symmetric decorrelation (scikit-learn's `parallel`). Default.
    #[default]
    Symmetric,
    /// One row at a time, Gram–Schmidt against the earlier rows (errors accumulate).
    Deflation,
}

/// Settings of [`fast_ica`]. Defaults are scikit-learn's.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FastIcaSettings {
    /// Number of components k; `None` keeps the numerical rank. Default `None`.
    pub n_components: Option<usize>,
    /// Symmetric or deflation. Default symmetric.
    pub algorithm: IcaAlgorithm,
    /// Contrast function. Default `LogCosh { alpha: 1 }`.
    pub contrast: Contrast,
    /// Iteration limit (per component in deflation). Default 200.
    pub max_iter: usize,
    /// Convergence tolerance on `max |1 − |⟨w⁺, w⟩||`. Default 1e-4.
    pub tol: f64,
    /// Seed of the Gaussian initial matrix. Default 0.
    pub seed: u64,
    /// Whitening settings.
    pub whitening: WhiteningSettings,
}

impl Default for FastIcaSettings {
    fn default() -> Self {
        Self {
            n_components: None,
            algorithm: IcaAlgorithm::Symmetric,
            contrast: Contrast::default(),
            max_iter: 200,
            tol: 1e-4,
            seed: 0,
            whitening: WhiteningSettings::default(),
        }
    }
}

impl FastIcaSettings {
    /// Checks the numeric settings.
    pub fn validate(&self) -> Result<()> {
        if let Contrast::LogCosh { alpha } = self.contrast
            && !(1.0..=2.0).contains(&alpha)
        {
            return Err(NeuroError::InvalidSetting {
                name: "contrast.alpha",
                value: alpha.to_string(),
                reason: "must be in [1, 2]",
            });
        }
        if !(self.tol > 0.0 && self.tol.is_finite()) {
            return Err(NeuroError::InvalidSetting {
                name: "tol",
                value: self.tol.to_string(),
                reason: "must be finite and > 0",
            });
        }
        if self.max_iter == 0 {
            return Err(NeuroError::InvalidSetting {
                name: "max_iter",
                value: "0".into(),
                reason: "must be ≥ 1",
            });
        }
        if self.n_components == Some(0) {
            return Err(NeuroError::InvalidSetting {
                name: "n_components",
                value: "0".into(),
                reason: "must be ≥ 1",
            });
        }
        Ok(())
    }
}

/// Soft trouble found during a decomposition; the result is still returned.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum IcaWarning {
    /// Fewer than [`MIN_FRAMES_PER_COMPONENT`] frames per component: separation is likely to
    /// fail (spurious, spike-like components); use fewer components or more frames.
    FewFramesPerComponent {
        /// Frames n.
        frames: usize,
        /// Components k.
        components: usize,
    },
    /// The iteration stopped at the limit before reaching the tolerance.
    NotConverged {
        /// Component (deflation) or `None` (symmetric).
        component: Option<usize>,
        /// Iterations done.
        iterations: usize,
        /// Last change `max |1 − |⟨w⁺, w⟩||`.
        change: f64,
    },
}

/// The rotation found on whitened data: `s = W z`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IcaRotation {
    /// Orthogonal unmixing rotation `W`, k × k (rows are unmixing vectors in whitened space).
    #[serde(with = "serde_mat")]
    pub rotation: Mat<f64>,
    /// Iterations used: one entry (symmetric) or one per component (deflation).
    pub iterations: Vec<usize>,
    /// Whether every iteration reached the tolerance.
    pub converged: bool,
    /// Warnings (non-convergence).
    pub warnings: Vec<IcaWarning>,
}

/// A full decomposition `X ≈ mean + mixing · sources`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IcaDecomposition {
    /// The whitening step.
    pub whitening: Whitening,
    /// The rotation on whitened data.
    pub rotation: IcaRotation,
    /// Unmixing matrix (scikit-learn's `components_`), k × p: `sources = unmixing (X − mean)`.
    #[serde(with = "serde_mat")]
    pub unmixing: Mat<f64>,
    /// Mixing matrix `W_ICA` (scikit-learn's `mixing_`), p × k, the pseudo-inverse of `unmixing`.
    #[serde(with = "serde_mat")]
    pub mixing: Mat<f64>,
    /// Sources, k × n, each with zero mean and unit variance (normalised by n).
    #[serde(with = "serde_mat")]
    pub sources: Mat<f64>,
    /// Warnings collected from whitening to rotation.
    pub warnings: Vec<IcaWarning>,
}

impl IcaDecomposition {
    /// Number of components k.
    pub fn ncomponent(&self) -> usize {
        self.unmixing.nrows()
    }

    /// Assembles unmixing, mixing and unit-variance sources from a whitening, its whitened
    /// signals `z` (k × n) and a rotation. Used by FastICA and by the second-order methods.
    #[allow(clippy::needless_range_loop)]
    pub(crate) fn assemble(
        whitening: Whitening,
        z: MatRef<'_, f64>,
        rotation: IcaRotation,
    ) -> Self {
        let par = get_global_parallelism();
        let (k, n) = (z.nrows(), z.ncols());
        let mut sources = Mat::zeros(k, n);
        matmul(
            sources.as_mut(),
            Accum::Replace,
            rotation.rotation.as_ref(),
            z,
            1.0,
            par,
        );
        // unit-variance scaling, as scikit-learn's whiten='unit-variance'
        let mut scale = vec![1.0; k];
        for (c, sc) in scale.iter_mut().enumerate() {
            let row = sources.row(c);
            let mean = row.iter().sum::<f64>() / n as f64;
            let var = row.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / n as f64;
            if var > 0.0 {
                *sc = var.sqrt();
            }
        }
        for j in 0..n {
            for c in 0..k {
                sources[(c, j)] /= scale[c];
            }
        }
        let mut unmixing = Mat::zeros(k, whitening.nchannel());
        matmul(
            unmixing.as_mut(),
            Accum::Replace,
            rotation.rotation.as_ref(),
            whitening.whitening.as_ref(),
            1.0,
            par,
        );
        for c in 0..k {
            unmixing.row_mut(c).iter_mut().for_each(|x| *x /= scale[c]);
        }
        // pinv(D⁻¹ W K) = pinv(K) Wᵀ D for orthogonal W and full-row-rank K
        let mut mixing = Mat::zeros(whitening.nchannel(), k);
        matmul(
            mixing.as_mut(),
            Accum::Replace,
            whitening.dewhitening.as_ref(),
            rotation.rotation.transpose(),
            1.0,
            par,
        );
        for c in 0..k {
            mixing.col_mut(c).iter_mut().for_each(|x| *x *= scale[c]);
        }
        let mut warnings = Vec::new();
        if n < MIN_FRAMES_PER_COMPONENT * k {
            warnings.push(IcaWarning::FewFramesPerComponent {
                frames: n,
                components: k,
            });
        }
        warnings.extend(rotation.warnings.iter().cloned());
        Self {
            whitening,
            rotation,
            unmixing,
            mixing,
            sources,
            warnings,
        }
    }
}

/// FastICA of `data` (p channels × n frames) with a seeded Gaussian initial matrix.
///
/// # Example
/// Two independent sources (a square wave and a sawtooth) mixed into three channels are
/// recovered up to order and sign:
/// ```
/// use faer::Mat;
/// use neuro::{FastIcaSettings, fast_ica};
/// let n = 2000;
/// let s = Mat::from_fn(2, n, |i, j| {
///     let t = j as f64 * 0.01;
///     if i == 0 { (3.0 * t).sin().signum() } else { (t * 1.3).fract() - 0.5 }
/// });
/// let a = faer::mat![[1.0, 0.5], [0.3, 1.0], [0.6, 0.8]];
/// let x = &a * &s;
/// let settings = FastIcaSettings { n_components: Some(2), tol: 1e-8, ..Default::default() };
/// let ica = fast_ica(x.as_ref(), &settings).unwrap();
/// let amari = neuro::amari_index_unmixing(ica.unmixing.as_ref(), a.as_ref()).unwrap();
/// assert!(amari < 0.02);
/// ```
///
/// # Errors
/// Invalid settings, and every error of [`whiten`].
pub fn fast_ica(data: MatRef<'_, f64>, settings: &FastIcaSettings) -> Result<IcaDecomposition> {
    settings.validate()?;
    let (whitening, z) = whiten_for(data, settings)?;
    let k = z.nrows();
    let w_init = gaussian_matrix(k, k, settings.seed);
    let rotation = ica_rotation(z.as_ref(), w_init.as_ref(), settings)?;
    Ok(IcaDecomposition::assemble(whitening, z.as_ref(), rotation))
}

/// FastICA of `data` from a given initial matrix `w_init` (k × k, k = the number of
/// components), e.g. to reproduce another program's run.
///
/// # Errors
/// As [`fast_ica`], plus [`NeuroError::ShapeMismatch`] for `w_init`.
pub fn fast_ica_with_init(
    data: MatRef<'_, f64>,
    w_init: MatRef<'_, f64>,
    settings: &FastIcaSettings,
) -> Result<IcaDecomposition> {
    settings.validate()?;
    let settings = FastIcaSettings {
        n_components: Some(settings.n_components.unwrap_or(w_init.nrows())),
        ..*settings
    };
    let (whitening, z) = whiten_for(data, &settings)?;
    let rotation = ica_rotation(z.as_ref(), w_init, &settings)?;
    Ok(IcaDecomposition::assemble(whitening, z.as_ref(), rotation))
}

/// Whitening with the component count of `settings` (or the full rank).
pub(crate) fn whiten_for(
    data: MatRef<'_, f64>,
    settings: &FastIcaSettings,
) -> Result<(Whitening, Mat<f64>)> {
    match settings.n_components {
        Some(k) => whiten(data, k, &settings.whitening),
        None => whiten_full_rank(data, &settings.whitening),
    }
}

/// The FastICA rotation on already whitened signals `z` (k × n) from `w_init` (k × k).
///
/// Only `algorithm`, `contrast`, `max_iter` and `tol` of `settings` are used.
///
/// # Errors
/// [`NeuroError::ShapeMismatch`] for `w_init`, [`NeuroError::NonFinite`] for `z` or `w_init`,
/// invalid settings.
pub fn ica_rotation(
    z: MatRef<'_, f64>,
    w_init: MatRef<'_, f64>,
    settings: &FastIcaSettings,
) -> Result<IcaRotation> {
    settings.validate()?;
    let k = z.nrows();
    check_shape("w_init", w_init, k, k)?;
    check_finite("whitened data", z)?;
    check_finite("w_init", w_init)?;
    if z.ncols() < 2 {
        return Err(NeuroError::EmptyData {
            channels: k,
            frames: z.ncols(),
        });
    }
    Ok(match settings.algorithm {
        IcaAlgorithm::Symmetric => symmetric(z, w_init, settings),
        IcaAlgorithm::Deflation => deflation(z, w_init, settings),
    })
}

/// Workspace of the symmetric decorrelation `W ← (W Wᵀ)^{-1/2} W`.
struct Decorrelation {
    gram: Mat<f64>,
    eigvecs: Mat<f64>,
    eigvals: Diag<f64>,
    scaled: Mat<f64>,
    inv_sqrt: Mat<f64>,
    out: Mat<f64>,
    buffer: MemBuffer,
    par: Par,
}

impl Decorrelation {
    fn new(k: usize, par: Par) -> Self {
        Self {
            gram: Mat::zeros(k, k),
            eigvecs: Mat::zeros(k, k),
            eigvals: Diag::zeros(k),
            scaled: Mat::zeros(k, k),
            inv_sqrt: Mat::zeros(k, k),
            out: Mat::zeros(k, k),
            buffer: MemBuffer::new(self_adjoint_evd_scratch::<f64>(
                k,
                ComputeEigenvectors::Yes,
                par,
                Default::default(),
            )),
            par,
        }
    }

    /// Replaces `w` by `(w wᵀ)^{-1/2} w`.
    fn apply(&mut self, mut w: MatMut<'_, f64>) {
        let k = w.nrows();
        matmul(
            self.gram.as_mut(),
            Accum::Replace,
            w.as_ref(),
            w.as_ref().transpose(),
            1.0,
            self.par,
        );
        let ok = self_adjoint_evd(
            self.gram.as_ref(),
            self.eigvals.as_mut(),
            Some(self.eigvecs.as_mut()),
            self.par,
            MemStack::new(&mut self.buffer),
            Default::default(),
        );
        if ok.is_err() {
            // the k × k symmetric eigensolver does not fail on finite input; keep w as is
            return;
        }
        for c in 0..k {
            let s = self.eigvals[c].max(f64::MIN_POSITIVE);
            let f = 1.0 / s.sqrt();
            for r in 0..k {
                self.scaled[(r, c)] = self.eigvecs[(r, c)] * f;
            }
        }
        matmul(
            self.inv_sqrt.as_mut(),
            Accum::Replace,
            self.scaled.as_ref(),
            self.eigvecs.transpose(),
            1.0,
            self.par,
        );
        matmul(
            self.out.as_mut(),
            Accum::Replace,
            self.inv_sqrt.as_ref(),
            w.as_ref(),
            1.0,
            self.par,
        );
        w.copy_from(self.out.as_ref());
    }
}

/// Least frames per block of the symmetric iteration (`⌊n / 320⌋` blocks, at least one):
/// the blocks are fixed by the data size alone, so the summation order (and thus the
/// result) does not depend on the number of threads, and stay large enough for efficient
/// products (1344 frames: 4 blocks of 336).
const MIN_FRAMES_PER_BLOCK: usize = 320;

/// One block of frames of the symmetric fixed-point step, with its own buffers.
struct FrameBlock {
    /// This block's frames × components slice of `zᵀ`.
    zt: Mat<f64>,
    /// Projections `zᵀ Wᵀ` (frames × components), overwritten by `g` of them.
    proj: Mat<f64>,
    /// Partial `g(W z) zᵀ` over this block, k × k.
    partial: Mat<f64>,
    /// Partial sums of `g′` per component.
    sum_dg: Vec<f64>,
}

impl FrameBlock {
    /// `partial = g(W z_b) z_bᵀ`, `sum_dg = Σ_b g′(W z_b)` (sequential products: the blocks
    /// are what runs in parallel).
    fn step(&mut self, w: MatRef<'_, f64>, contrast: Contrast) {
        matmul(
            self.proj.as_mut(),
            Accum::Replace,
            self.zt.as_ref(),
            w.transpose(),
            1.0,
            Par::Seq,
        );
        for (c, s) in self.sum_dg.iter_mut().enumerate() {
            *s = contrast.apply(self.proj.col_as_slice_mut(c));
        }
        matmul(
            self.partial.as_mut(),
            Accum::Replace,
            self.proj.transpose(),
            self.zt.as_ref(),
            1.0,
            Par::Seq,
        );
    }
}

fn symmetric(
    z: MatRef<'_, f64>,
    w_init: MatRef<'_, f64>,
    settings: &FastIcaSettings,
) -> IcaRotation {
    let (k, n) = (z.nrows(), z.ncols());
    let contrast = settings.contrast;
    // k × k work is too small to gain from threads
    let mut dec = Decorrelation::new(k, Par::Seq);
    // the frames are cut into fixed blocks run as rayon tasks: a thread that finds no free
    // helper runs the blocks itself, so under load this degrades to sequential instead of
    // waiting at fine-grained barriers (faer's threaded products of this size were measured
    // 4× slower than sequential on a loaded 2-core machine)
    let nblock = (n / MIN_FRAMES_PER_BLOCK).max(1);
    let mut blocks: Vec<FrameBlock> = (0..nblock)
        .map(|b| {
            let (start, end) = (b * n / nblock, (b + 1) * n / nblock);
            FrameBlock {
                // frames × components copy, so both products read contiguous columns
                zt: z.subcols(start, end - start).transpose().to_owned(),
                proj: Mat::zeros(end - start, k),
                partial: Mat::zeros(k, k),
                sum_dg: vec![0.0; k],
            }
        })
        .collect();
    let mut w = w_init.to_owned();
    dec.apply(w.as_mut());
    let mut w_new = Mat::<f64>::zeros(k, k);
    let mut mean_dg = vec![0.0; k];
    let inv_n = 1.0 / n as f64;
    let mut iterations = 0;
    let mut change = f64::INFINITY;
    while iterations < settings.max_iter {
        iterations += 1;
        let wr = w.as_ref();
        blocks
            .par_iter_mut()
            .with_max_len(1)
            .for_each(|b| b.step(wr, contrast));
        // W⁺ = g(Wz) zᵀ / n − diag(E g′) W, block sums in a fixed order
        for (r, m) in mean_dg.iter_mut().enumerate() {
            *m = blocks.iter().map(|b| b.sum_dg[r]).sum::<f64>() * inv_n;
        }
        for c in 0..k {
            for r in 0..k {
                let acc: f64 = blocks.iter().map(|b| b.partial[(r, c)]).sum();
                w_new[(r, c)] = acc * inv_n - mean_dg[r] * w[(r, c)];
            }
        }
        dec.apply(w_new.as_mut());
        change = (0..k)
            .map(|r| {
                let dot: f64 = (0..k).map(|c| w_new[(r, c)] * w[(r, c)]).sum();
                (dot.abs() - 1.0).abs()
            })
            .fold(0.0, f64::max);
        std::mem::swap(&mut w, &mut w_new);
        if change < settings.tol {
            break;
        }
    }
    let converged = change < settings.tol;
    let warnings = if converged {
        Vec::new()
    } else {
        vec![IcaWarning::NotConverged {
            component: None,
            iterations,
            change,
        }]
    };
    IcaRotation {
        rotation: w,
        iterations: vec![iterations],
        converged,
        warnings,
    }
}

fn deflation(
    z: MatRef<'_, f64>,
    w_init: MatRef<'_, f64>,
    settings: &FastIcaSettings,
) -> IcaRotation {
    let (k, n) = (z.nrows(), z.ncols());
    // the per-iteration products are small: threads cost more in synchronisation than they
    // gain (measured 4× slower with 2 threads on a loaded 2-core machine)
    let par = Par::Seq;
    let contrast = settings.contrast;
    let inv_n = 1.0 / n as f64;
    let mut w_all = Mat::<f64>::zeros(k, k);
    let mut w = Mat::<f64>::zeros(k, 1);
    let mut w1 = Mat::<f64>::zeros(k, 1);
    let mut proj = Mat::<f64>::zeros(n, 1);
    let mut coef = vec![0.0; k];
    let mut iterations = Vec::with_capacity(k);
    let mut warnings = Vec::new();
    let mut converged = true;
    for j in 0..k {
        for r in 0..k {
            w[(r, 0)] = w_init[(j, r)];
        }
        normalize(w.col_as_slice_mut(0));
        let mut it = 0;
        let mut change = f64::INFINITY;
        while it < settings.max_iter {
            it += 1;
            matmul(
                proj.as_mut(),
                Accum::Replace,
                z.transpose(),
                w.as_ref(),
                1.0,
                par,
            );
            let sum_dg = contrast.apply(proj.col_as_slice_mut(0));
            // w⁺ = z g(zᵀw)/n − E{g′} w
            matmul(w1.as_mut(), Accum::Replace, z, proj.as_ref(), inv_n, par);
            let m = sum_dg * inv_n;
            for r in 0..k {
                w1[(r, 0)] -= m * w[(r, 0)];
            }
            // Gram–Schmidt against the rows already found
            for (q, cq) in coef.iter_mut().enumerate().take(j) {
                *cq = (0..k).map(|r| w1[(r, 0)] * w_all[(q, r)]).sum();
            }
            for (q, &cq) in coef.iter().enumerate().take(j) {
                for r in 0..k {
                    w1[(r, 0)] -= cq * w_all[(q, r)];
                }
            }
            normalize(w1.col_as_slice_mut(0));
            let dot: f64 = (0..k).map(|r| w1[(r, 0)] * w[(r, 0)]).sum();
            change = (dot.abs() - 1.0).abs();
            std::mem::swap(&mut w, &mut w1);
            if change < settings.tol {
                break;
            }
        }
        if change >= settings.tol {
            converged = false;
            warnings.push(IcaWarning::NotConverged {
                component: Some(j),
                iterations: it,
                change,
            });
        }
        iterations.push(it);
        for r in 0..k {
            w_all[(j, r)] = w[(r, 0)];
        }
    }
    IcaRotation {
        rotation: w_all,
        iterations,
        converged,
        warnings,
    }
}

fn normalize(v: &mut [f64]) {
    let norm = v.iter().map(|x| x * x).sum::<f64>().sqrt();
    if norm > 0.0 {
        v.iter_mut().for_each(|x| *x /= norm);
    }
}
