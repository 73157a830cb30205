//! Quality measures: Amari index, component matching, per-channel reconstruction errors and
//! the stability of FastICA over seeds.

use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, MatRef, get_global_parallelism};
use serde::{Deserialize, Serialize};

use crate::error::{NeuroError, Result};
use crate::fastica::{FastIcaSettings, IcaDecomposition, ica_rotation, whiten_for};
use crate::linalg::{check_finite, check_shape, gaussian_matrix};

/// Normalised Amari index of a square matrix `P`, in [0, 1]; 0 iff `P` is a scaled permutation.
///
/// `d = Σᵢ(Σⱼ|pᵢⱼ|/maxₖ|pᵢₖ| − 1) + Σⱼ(Σᵢ|pᵢⱼ|/maxₖ|pₖⱼ| − 1)`, divided by `2k(k − 1)`
/// (Amari, Cichocki & Yang, NIPS 1996). A zero row or column counts as the worst case (k − 1).
///
/// ```
/// let p = faer::mat![[0.0, 2.0], [-1.0, 0.0]];
/// assert_eq!(neuro::amari_index(p.as_ref()).unwrap(), 0.0);
/// let q = faer::mat![[1.0, 1.0], [1.0, 1.0]];
/// assert_eq!(neuro::amari_index(q.as_ref()).unwrap(), 1.0);
/// ```
///
/// # Errors
/// [`NeuroError::ShapeMismatch`] if `P` is not square, [`NeuroError::NonFinite`].
pub fn amari_index(p: MatRef<'_, f64>) -> Result<f64> {
    let k = p.nrows();
    check_shape("Amari matrix", p, k, k)?;
    check_finite("Amari matrix", p)?;
    if k < 2 {
        return Ok(0.0);
    }
    let worst = (k - 1) as f64;
    let mut d = 0.0;
    for i in 0..k {
        let (sum, max) = (0..k).fold((0.0, 0.0_f64), |(s, m), j| {
            (s + p[(i, j)].abs(), m.max(p[(i, j)].abs()))
        });
        d += if max > 0.0 { sum / max - 1.0 } else { worst };
    }
    for j in 0..k {
        let (sum, max) = (0..k).fold((0.0, 0.0_f64), |(s, m), i| {
            (s + p[(i, j)].abs(), m.max(p[(i, j)].abs()))
        });
        d += if max > 0.0 { sum / max - 1.0 } else { worst };
    }
    Ok(d / (2.0 * k as f64 * worst))
}

/// Amari index of `unmixing · mixing` (k × p times p × k): how far an estimated unmixing is
/// from inverting a known mixing.
///
/// # Errors
/// [`NeuroError::ShapeMismatch`] unless the shapes are k × p and p × k.
pub fn amari_index_unmixing(unmixing: MatRef<'_, f64>, mixing: MatRef<'_, f64>) -> Result<f64> {
    check_shape("mixing", mixing, unmixing.ncols(), unmixing.nrows())?;
    let mut p = Mat::zeros(unmixing.nrows(), mixing.ncols());
    matmul(
        p.as_mut(),
        Accum::Replace,
        unmixing,
        mixing,
        1.0,
        get_global_parallelism(),
    );
    amari_index(p.as_ref())
}

/// Amari index between two mixing matrices `a` and `b` (both p × k): of `pinv(a) · b`.
///
/// # Errors
/// [`NeuroError::ShapeMismatch`] if the shapes differ, [`NeuroError::Decomposition`].
pub fn amari_index_mixings(a: MatRef<'_, f64>, b: MatRef<'_, f64>) -> Result<f64> {
    check_shape("second mixing", b, a.nrows(), a.ncols())?;
    check_finite("first mixing", a)?;
    let svd = a.thin_svd().map_err(|_| NeuroError::Decomposition {
        what: "SVD of the mixing",
    })?;
    let pinv = svd.pseudoinverse();
    amari_index_unmixing(pinv.as_ref(), b)
}

/// Pearson correlations between the rows of `a` (ka × n) and of `b` (kb × n), ka × kb.
///
/// # Errors
/// [`NeuroError::ShapeMismatch`] if the frame counts differ, [`NeuroError::NonFinite`].
pub fn row_correlations(a: MatRef<'_, f64>, b: MatRef<'_, f64>) -> Result<Mat<f64>> {
    check_shape("second signals", b, b.nrows(), a.ncols())?;
    check_finite("first signals", a)?;
    check_finite("second signals", b)?;
    let sa = standardized(a);
    let sb = standardized(b);
    let mut c = Mat::zeros(a.nrows(), b.nrows());
    matmul(
        c.as_mut(),
        Accum::Replace,
        sa.as_ref(),
        sb.transpose(),
        1.0,
        get_global_parallelism(),
    );
    Ok(c)
}

/// Rows scaled to zero mean and unit Euclidean norm (zero rows stay zero).
fn standardized(a: MatRef<'_, f64>) -> Mat<f64> {
    let n = a.ncols() as f64;
    let mut s = a.to_owned();
    for i in 0..a.nrows() {
        let mean = a.row(i).iter().sum::<f64>() / n;
        let norm = a
            .row(i)
            .iter()
            .map(|x| (x - mean) * (x - mean))
            .sum::<f64>()
            .sqrt();
        let f = if norm > 0.0 { 1.0 / norm } else { 0.0 };
        s.row_mut(i).iter_mut().for_each(|x| *x = (*x - mean) * f);
    }
    s
}

/// A matched pair of components.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ComponentMatch {
    /// Row in the reference signals.
    pub reference: usize,
    /// Row in the estimated signals.
    pub estimate: usize,
    /// Signed correlation of the pair.
    pub correlation: f64,
}

/// Matches the rows of `reference` (kr × n) to rows of `estimate` (ke × n) one-to-one by
/// decreasing |correlation| (greedy: the best remaining pair first), ignoring order and sign.
///
/// Returns one match per reference row while estimates remain, sorted by reference row.
///
/// # Errors
/// As [`row_correlations`].
pub fn match_components(
    reference: MatRef<'_, f64>,
    estimate: MatRef<'_, f64>,
) -> Result<Vec<ComponentMatch>> {
    let c = row_correlations(reference, estimate)?;
    let (kr, ke) = (c.nrows(), c.ncols());
    let mut pairs: Vec<(usize, usize)> =
        (0..kr).flat_map(|i| (0..ke).map(move |j| (i, j))).collect();
    pairs.sort_by(|&(a, b), &(x, y)| {
        c[(x, y)]
            .abs()
            .total_cmp(&c[(a, b)].abs())
            .then((a, b).cmp(&(x, y)))
    });
    let mut used_r = vec![false; kr];
    let mut used_e = vec![false; ke];
    let mut out = Vec::with_capacity(kr.min(ke));
    for (i, j) in pairs {
        if !used_r[i] && !used_e[j] {
            used_r[i] = true;
            used_e[j] = true;
            out.push(ComponentMatch {
                reference: i,
                estimate: j,
                correlation: c[(i, j)],
            });
        }
    }
    out.sort_by_key(|m| m.reference);
    Ok(out)
}

/// Per-channel errors of an approximation of a channels × frames matrix.
///
/// The relative error of a channel is its RMS error divided by the channel's peak |value|
/// (for tensions: the peak tension). Channels whose reference is identically zero have no
/// relative error (`None`) and are left out of the maximum and mean.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ChannelErrors {
    /// RMS error per channel.
    pub rms: Vec<f64>,
    /// Largest absolute error per channel.
    pub max_abs: Vec<f64>,
    /// RMS error / peak |reference| per channel.
    pub relative: Vec<Option<f64>>,
    /// Largest relative error over channels (0 if none defined).
    pub max_relative: f64,
    /// Mean relative error over channels (0 if none defined).
    pub mean_relative: f64,
}

impl ChannelErrors {
    /// Errors of `approx` against `reference` (both channels × frames).
    ///
    /// # Errors
    /// [`NeuroError::ShapeMismatch`], [`NeuroError::NonFinite`].
    pub fn between(reference: MatRef<'_, f64>, approx: MatRef<'_, f64>) -> Result<Self> {
        check_shape(
            "approximation",
            approx,
            reference.nrows(),
            reference.ncols(),
        )?;
        check_finite("reference", reference)?;
        check_finite("approximation", approx)?;
        let (p, n) = (reference.nrows(), reference.ncols());
        let mut sq = vec![0.0; p];
        let mut max_abs = vec![0.0_f64; p];
        let mut peak = vec![0.0_f64; p];
        for j in 0..n {
            for i in 0..p {
                let e = approx[(i, j)] - reference[(i, j)];
                sq[i] += e * e;
                max_abs[i] = max_abs[i].max(e.abs());
                peak[i] = peak[i].max(reference[(i, j)].abs());
            }
        }
        let rms: Vec<f64> = sq.iter().map(|s| (s / n.max(1) as f64).sqrt()).collect();
        let relative: Vec<Option<f64>> = rms
            .iter()
            .zip(&peak)
            .map(|(&r, &pk)| (pk > 0.0).then(|| r / pk))
            .collect();
        let defined: Vec<f64> = relative.iter().flatten().copied().collect();
        let max_relative = defined.iter().copied().fold(0.0, f64::max);
        let mean_relative = if defined.is_empty() {
            0.0
        } else {
            defined.iter().sum::<f64>() / defined.len() as f64
        };
        Ok(Self {
            rms,
            max_abs,
            relative,
            max_relative,
            mean_relative,
        })
    }
}

/// Reconstruction `mean + mixing[:, S] · sources[S, :]` of the data from the components `S`
/// (all of them for `None`), p × n.
///
/// # Errors
/// [`NeuroError::IndexOutOfRange`] for a component index ≥ k.
pub fn reconstruct(
    decomposition: &IcaDecomposition,
    components: Option<&[usize]>,
) -> Result<Mat<f64>> {
    let k = decomposition.ncomponent();
    let all: Vec<usize> = (0..k).collect();
    let sel = components.unwrap_or(&all);
    if let Some(&bad) = sel.iter().find(|&&c| c >= k) {
        return Err(NeuroError::IndexOutOfRange {
            what: "component",
            index: bad,
            len: k,
        });
    }
    let a = Mat::from_fn(decomposition.mixing.nrows(), sel.len(), |i, c| {
        decomposition.mixing[(i, sel[c])]
    });
    let s = Mat::from_fn(sel.len(), decomposition.sources.ncols(), |c, j| {
        decomposition.sources[(sel[c], j)]
    });
    let mean = &decomposition.whitening.mean;
    let mut x = Mat::from_fn(a.nrows(), s.ncols(), |i, _| mean[i]);
    matmul(
        x.as_mut(),
        Accum::Add,
        a.as_ref(),
        s.as_ref(),
        1.0,
        get_global_parallelism(),
    );
    Ok(x)
}

/// Per-channel errors of the reconstruction from the components `S` (all for `None`).
///
/// # Errors
/// As [`reconstruct`] and [`ChannelErrors::between`].
pub fn reconstruction_error(
    data: MatRef<'_, f64>,
    decomposition: &IcaDecomposition,
    components: Option<&[usize]>,
) -> Result<ChannelErrors> {
    let x = reconstruct(decomposition, components)?;
    ChannelErrors::between(data, x.as_ref())
}

/// Components ordered by decreasing variance they carry in the data (squared norm of their
/// mixing column, sources having unit variance).
pub fn components_by_variance(decomposition: &IcaDecomposition) -> Vec<usize> {
    let m = &decomposition.mixing;
    let energy: Vec<f64> = (0..m.ncols())
        .map(|c| m.col(c).iter().map(|x| x * x).sum())
        .collect();
    let mut order: Vec<usize> = (0..m.ncols()).collect();
    order.sort_by(|&a, &b| energy[b].total_cmp(&energy[a]).then(a.cmp(&b)));
    order
}

/// Spread of one reference component over repeated runs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ComponentStability {
    /// Mean |correlation| with its match over the other runs.
    pub mean_abs_correlation: f64,
    /// Smallest |correlation| with its match over the other runs.
    pub min_abs_correlation: f64,
}

/// Stability of FastICA over seeds: the components of the first run are matched in every
/// other run ([`match_components`]) and the |correlations| of the matches summarised.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Stability {
    /// Seeds used (the first is the reference run).
    pub seeds: Vec<u64>,
    /// One entry per component of the reference run.
    pub components: Vec<ComponentStability>,
    /// Mean over components of the mean |correlation|.
    pub mean_abs_correlation: f64,
    /// Smallest |correlation| of any match.
    pub min_abs_correlation: f64,
    /// Number of components whose mean |correlation| is ≥ 0.95.
    pub stable_components: usize,
}

/// Runs FastICA once per seed (whitening once) and scores how reproducible the components are.
///
/// # Errors
/// [`NeuroError::InvalidSetting`] for fewer than 2 seeds, and the errors of
/// [`crate::fast_ica`].
pub fn stability(
    data: MatRef<'_, f64>,
    settings: &FastIcaSettings,
    seeds: &[u64],
) -> Result<Stability> {
    settings.validate()?;
    if seeds.len() < 2 {
        return Err(NeuroError::InvalidSetting {
            name: "seeds",
            value: seeds.len().to_string(),
            reason: "need ≥ 2 seeds",
        });
    }
    let (_, z) = whiten_for(data, settings)?;
    let k = z.nrows();
    let par = get_global_parallelism();
    let mut runs = Vec::with_capacity(seeds.len());
    for &seed in seeds {
        let w0 = gaussian_matrix(k, k, seed);
        let rot = ica_rotation(z.as_ref(), w0.as_ref(), settings)?;
        let mut s = Mat::zeros(k, z.ncols());
        matmul(
            s.as_mut(),
            Accum::Replace,
            rot.rotation.as_ref(),
            z.as_ref(),
            1.0,
            par,
        );
        runs.push(s);
    }
    let mut per: Vec<(f64, f64, usize)> = vec![(0.0, f64::INFINITY, 0); k];
    for run in &runs[1..] {
        for m in match_components(runs[0].as_ref(), run.as_ref())? {
            let c = m.correlation.abs();
            let e = &mut per[m.reference];
            e.0 += c;
            e.1 = e.1.min(c);
            e.2 += 1;
        }
    }
    let components: Vec<ComponentStability> = per
        .iter()
        .map(|&(sum, min, cnt)| ComponentStability {
            mean_abs_correlation: if cnt > 0 { sum / cnt as f64 } else { 0.0 },
            min_abs_correlation: if cnt > 0 { min } else { 0.0 },
        })
        .collect();
    let mean_abs_correlation = components
        .iter()
        .map(|c| c.mean_abs_correlation)
        .sum::<f64>()
        / k as f64;
    let min_abs_correlation = components
        .iter()
        .map(|c| c.min_abs_correlation)
        .fold(1.0, f64::min);
    let stable_components = components
        .iter()
        .filter(|c| c.mean_abs_correlation >= 0.95)
        .count();
    Ok(Stability {
        seeds: seeds.to_vec(),
        components,
        mean_abs_correlation,
        min_abs_correlation,
        stable_components,
    })
}
