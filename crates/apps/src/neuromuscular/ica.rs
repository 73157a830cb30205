//! Study B, step 4: independent component analysis of the wire tensions (Nakamura et al. 2006,
//! Figs. 4–7).
//!
//! [`ica_study`] takes a tension matrix (wires × frames, N), the wire names and the model key of
//! the innervation table, and measures:
//! - the reconstruction error against the number of components N (the paper's Fig. 5, with
//!   N = 94 and 120 where the numerical rank allows; every N above the rank is listed as such,
//!   and every N with fewer than [`MIN_FRAMES_PER_COMPONENT`] frames per component is flagged);
//! - the stability of the chosen decomposition over several FastICA seeds;
//! - `P = C · W_ICA` (C: the 124 rami × wires connectivity of the innervation table, W_ICA the
//!   mixing) and its row peaks: the fraction of rami whose row has one outstanding entry
//!   (largest |entry| ≥ `peak_threshold` × the second largest), beside the same fraction with
//!   the wires of the mixing shuffled (the level a structureless map gives).
//!
//! The chosen number of components N_ICA is by default the number of ramus groups (rami that
//! reach the same wires merged, as the paper's 124 rami → 94 groups).
//!
//! With N below the rank the FastICA rotation does not change the spanned subspace, so the
//! reconstruction from all N components is the PCA truncation: its squared Frobenius error is
//! `n · Σ_{i>N} λᵢ` (λ the covariance eigenvalues). Each point carries that closed form beside
//! the measured error.
//!
//! ```no_run
//! use apps::neuromuscular::ica::{IcaStudyOptions, ica_study};
//! use apps::neuromuscular::innervation::InnervationTable;
//! # fn run(tensions: neuro::faer::MatRef<'_, f64>, wires: &[String]) -> Result<(), Box<dyn std::error::Error>> {
//! let table = InnervationTable::from_csv("assets/neuro/innervation.csv")?;
//! let study = ica_study(tensions, wires, &table, "gait2392", &IcaStudyOptions::default())?;
//! for point in &study.reconstruction {
//!     let _ = (point.n_components, point.mean_relative, point.exceeds_rank);
//! }
//! # Ok(()) }
//! ```

use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

use neuro::faer::{Mat, MatRef};
use neuro::{
    ConstantChannels, FastIcaSettings, IcaDecomposition, IcaWarning, MIN_FRAMES_PER_COMPONENT,
    NeuroError, RowPeak, Stability, WhiteningSettings, fast_ica, innervation_projection,
    reconstruct, reconstruction_error, row_peaks, stability, whiten,
};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::innervation::{InnervationError, InnervationTable, WireInnervation, ramus_groups};
use crate::report::{HtmlSection, LinePlot, ReportError, Series, Stroke, escape, html_table};

/// Component counts of the default reconstruction sweep (the paper's 94 and 120 included).
pub const DEFAULT_COMPONENT_COUNTS: [usize; 10] = [1, 2, 5, 10, 20, 40, 60, 80, 94, 120];

/// Default threshold of an "outstanding" row peak of `P`: the largest |entry| is at least this
/// many times the second largest.
pub const DEFAULT_PEAK_THRESHOLD: f64 = 2.0;

/// Number of components of the paper's main decomposition (94 ramus groups).
pub const PAPER_N_ICA: usize = 94;

/// Errors of the study-B ICA and network analyses.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// The tension matrix and the wire list disagree.
    #[error("tension matrix has {rows} rows but {wires} wire names are given")]
    WireCount {
        /// Rows of the matrix.
        rows: usize,
        /// Wire names.
        wires: usize,
    },
    /// A tension is NaN or infinite.
    #[error("tension of wire `{wire}` at frame {frame} is {value} (must be finite)")]
    NonFiniteTension {
        /// Wire name.
        wire: String,
        /// Frame index.
        frame: usize,
        /// The value.
        value: f64,
    },
    /// No wire of the matrix has an innervation row for the model.
    #[error("none of the {wires} wires has a row for model `{model}` in the innervation table")]
    NoInnervation {
        /// Model key.
        model: String,
        /// Number of wires.
        wires: usize,
    },
    /// A requested number of components is above the numerical rank of the tensions.
    #[error(
        "{requested} ICA components requested but the tensions ({wires} wires × {frames} frames) have numerical rank {rank}"
    )]
    ComponentsExceedRank {
        /// Components requested.
        requested: usize,
        /// Numerical rank.
        rank: usize,
        /// Wires.
        wires: usize,
        /// Frames.
        frames: usize,
    },
    /// An option has an invalid value.
    #[error("option `{name}` = {value}: {reason}")]
    InvalidOption {
        /// Option name.
        name: &'static str,
        /// Its value.
        value: String,
        /// Why it is invalid.
        reason: &'static str,
    },
    /// The training block does not fit in the frames with held-out frames left.
    #[error(
        "training block of {len} frames from frame {start} does not fit in {frames} frames with at least one held-out frame"
    )]
    TrainingBlock {
        /// First training frame.
        start: usize,
        /// Training frames.
        len: usize,
        /// Frames available.
        frames: usize,
    },
    /// A ramus name is not a ramus of the table, or reaches no wire.
    #[error("ramus `{name}`: {reason}")]
    Ramus {
        /// The name given.
        name: String,
        /// What is wrong.
        reason: &'static str,
    },
    /// A middle-layer activation vector has the wrong length or a non-finite entry.
    #[error(
        "middle-layer activation: {reason} (length {got}, the network has {expected} ramus groups)"
    )]
    Activation {
        /// Length given.
        got: usize,
        /// Ramus groups of the network.
        expected: usize,
        /// What is wrong.
        reason: &'static str,
    },
    /// The ICA or the network failed.
    #[error(transparent)]
    Neuro(#[from] NeuroError),
    /// The innervation table could not give the connectivity.
    #[error(transparent)]
    Innervation(#[from] InnervationError),
    /// A report file could not be written.
    #[error(transparent)]
    Report(#[from] ReportError),
}

/// Result alias of the study-B analyses.
pub type Result<T, E = StudyError> = std::result::Result<T, E>;

/// How N_ICA, the number of components of the main decomposition, is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum ComponentChoice {
    /// The number of ramus groups (the paper: 124 rami → 94 groups → N_ICA = 94). If that is
    /// above the numerical rank, the rank is used and the clamp recorded.
    #[default]
    RamusGroups,
    /// A given number (an error if above the rank).
    Fixed(usize),
}

/// Options of [`ica_study`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IcaStudyOptions {
    /// Component counts of the reconstruction sweep.
    pub component_counts: Vec<usize>,
    /// Add the numerical rank to the sweep (default true): its reconstruction error is zero to
    /// round-off, a check of the whole chain. At full-body size (rank ≈ 370) that one point is
    /// most of the sweep's time.
    pub include_rank: bool,
    /// Choice of N_ICA.
    pub components: ComponentChoice,
    /// FastICA seeds (≥ 3; default 0, 1, 2); the first gives the main decomposition.
    pub seeds: Vec<u64>,
    /// Threshold of an outstanding row peak of `P` (largest / second largest |entry|).
    pub peak_threshold: f64,
    /// Wire shuffles for the peak-fraction baseline (0: none).
    pub baseline_shuffles: usize,
    /// FastICA settings (contrast, iteration limit — default 400 —, tolerance, whitening
    /// solver); `n_components`, `seed` and the constant-channel policy are set by the study.
    /// A decomposition that stops at the limit is flagged (`converged = false`), not hidden.
    pub ica: FastIcaSettings,
}

impl Default for IcaStudyOptions {
    fn default() -> Self {
        Self {
            component_counts: DEFAULT_COMPONENT_COUNTS.to_vec(),
            components: ComponentChoice::RamusGroups,
            include_rank: true,
            seeds: vec![0, 1, 2],
            peak_threshold: DEFAULT_PEAK_THRESHOLD,
            baseline_shuffles: 20,
            ica: FastIcaSettings {
                max_iter: 400,
                ..FastIcaSettings::default()
            },
        }
    }
}

/// One point of the reconstruction-error sweep.
///
/// Relative errors per wire are RMS error / peak |tension| of the wire
/// ([`neuro::ChannelErrors`]); `mean_relative` and `max_relative` are their mean and maximum
/// over wires with a non-zero peak. `relative_frobenius` is ‖F − F̂‖_F / ‖F − mean‖_F.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReconstructionPoint {
    /// Number of components N.
    pub n_components: usize,
    /// Frames per component, frames / N.
    pub frames_per_component: f64,
    /// Whether frames / N < [`MIN_FRAMES_PER_COMPONENT`] (separation unreliable).
    pub few_frames_per_component: bool,
    /// Whether N exceeds the numerical rank (then nothing is computed).
    pub exceeds_rank: bool,
    /// Whether N is the numerical rank.
    pub full_rank: bool,
    /// Mean over wires of the relative error (`None` when N exceeds the rank).
    pub mean_relative: Option<f64>,
    /// Largest relative error over wires.
    pub max_relative: Option<f64>,
    /// Measured ‖F − F̂‖_F / ‖F − mean‖_F.
    pub relative_frobenius: Option<f64>,
    /// The PCA closed form `√(Σ_{i>N} λᵢ / Σ λᵢ)` of the same quantity.
    pub pca_relative_frobenius: Option<f64>,
    /// Whether FastICA reached its tolerance.
    pub converged: Option<bool>,
    /// FastICA iterations.
    pub iterations: Option<usize>,
    /// Wall time of this decomposition (s).
    pub seconds: f64,
}

/// The peak of one non-empty row of `P`, with the ramus named.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RamusPeak {
    /// Ramus name, e.g. `L3_ventral_r`.
    pub ramus: String,
    /// Index of its ramus group.
    pub group: usize,
    /// The row peak (row = ramus index in the 124).
    pub peak: RowPeak,
    /// Whether the peak is outstanding (prominence ≥ the threshold).
    pub outstanding: bool,
}

/// `P = C · W_ICA` and its row-peak structure.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ProjectionStudy {
    /// `P`, 124 rami × N_ICA, row by row.
    pub p: Vec<Vec<f64>>,
    /// Peaks of the rows of rami that reach at least one wire.
    pub peaks: Vec<RamusPeak>,
    /// Threshold used for "outstanding" (largest / second largest |entry|).
    pub threshold: f64,
    /// Fraction of non-empty rows with an outstanding peak.
    pub outstanding_fraction: f64,
    /// Number of distinct components that are the outstanding peak of some row.
    pub distinct_peak_components: usize,
    /// Mean outstanding fraction with the wires (rows) of `W_ICA` shuffled (`None`: no shuffles).
    pub shuffled_outstanding_fraction: Option<f64>,
    /// Median prominence over the non-empty rows (∞ rows count as large).
    pub median_prominence: f64,
}

/// Timings of the steps of [`ica_study`] (s, wall clock).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct IcaTimings {
    /// Rank (one whitening).
    pub rank: f64,
    /// The whole reconstruction sweep.
    pub sweep: f64,
    /// The main decomposition.
    pub main: f64,
    /// Stability over the seeds.
    pub stability: f64,
    /// `P` and its peaks (with the shuffled baseline).
    pub projection: f64,
}

/// Result of [`ica_study`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IcaStudy {
    /// Model key of the innervation table.
    pub model: String,
    /// Wire names (rows of the tensions).
    pub wires: Vec<String>,
    /// Frames.
    pub nframe: usize,
    /// Numerical rank of the centred tensions.
    pub rank: usize,
    /// Wires whose tension is constant over all frames (kept, zero loading).
    pub constant_wires: Vec<String>,
    /// The innervation connectivity `C` (124 rami × wires) and the wires without a row.
    pub innervation: WireInnervation,
    /// Ramus groups (indices of the 124 rami), as [`ramus_groups`].
    pub ramus_groups: Vec<Vec<usize>>,
    /// Group names: the rami joined by `+`.
    pub group_names: Vec<String>,
    /// The frames-per-component threshold used for the caveat.
    pub min_frames_per_component: usize,
    /// The reconstruction sweep, by increasing N.
    pub reconstruction: Vec<ReconstructionPoint>,
    /// N_ICA of the main decomposition.
    pub n_ica: usize,
    /// The number asked for when N_ICA was clamped to the rank.
    pub n_ica_clamped_from: Option<usize>,
    /// Frames per component of the main decomposition.
    pub frames_per_component: f64,
    /// The main decomposition (first seed).
    pub decomposition: IcaDecomposition,
    /// Stability over the seeds at N_ICA.
    pub stability: Stability,
    /// `P` and its peaks.
    pub projection: ProjectionStudy,
    /// Step timings.
    pub timings: IcaTimings,
}

impl IcaStudy {
    /// The reconstruction point of N components, if in the sweep.
    pub fn point(&self, n: usize) -> Option<&ReconstructionPoint> {
        self.reconstruction.iter().find(|p| p.n_components == n)
    }

    /// Warnings of the main decomposition, as text.
    pub fn warnings(&self) -> Vec<String> {
        self.decomposition
            .warnings
            .iter()
            .map(|w| match w {
                IcaWarning::FewFramesPerComponent { frames, components } => format!(
                    "{frames} frames for {components} components: {:.1} frames per component, below {MIN_FRAMES_PER_COMPONENT}",
                    *frames as f64 / *components as f64
                ),
                IcaWarning::NotConverged {
                    iterations, change, ..
                } => format!("FastICA stopped after {iterations} iterations (change {change:.2e})"),
            })
            .collect()
    }
}

/// Checks the tension matrix against the wire list.
pub(crate) fn check_tensions(tensions: MatRef<'_, f64>, wires: &[String]) -> Result<()> {
    if tensions.nrows() != wires.len() {
        return Err(StudyError::WireCount {
            rows: tensions.nrows(),
            wires: wires.len(),
        });
    }
    for j in 0..tensions.ncols() {
        for (i, wire) in wires.iter().enumerate() {
            let v = tensions[(i, j)];
            if !v.is_finite() {
                return Err(StudyError::NonFiniteTension {
                    wire: wire.clone(),
                    frame: j,
                    value: v,
                });
            }
        }
    }
    Ok(())
}

/// The ICA study of the tensions (wires × frames) of `wires` in model `model` of `table`.
///
/// # Errors
/// [`StudyError::WireCount`], [`StudyError::NonFiniteTension`], [`StudyError::NoInnervation`],
/// [`StudyError::InvalidOption`] (fewer than 3 seeds, a zero or non-finite setting),
/// [`StudyError::ComponentsExceedRank`] for a fixed N_ICA above the rank, and the errors of
/// FastICA.
pub fn ica_study(
    tensions: MatRef<'_, f64>,
    wires: &[String],
    table: &InnervationTable,
    model: &str,
    options: &IcaStudyOptions,
) -> Result<IcaStudy> {
    check_tensions(tensions, wires)?;
    if options.seeds.len() < 3 {
        return Err(StudyError::InvalidOption {
            name: "seeds",
            value: format!("{:?}", options.seeds),
            reason: "need ≥ 3 seeds",
        });
    }
    if !(options.peak_threshold.is_finite() && options.peak_threshold > 1.0) {
        return Err(StudyError::InvalidOption {
            name: "peak_threshold",
            value: options.peak_threshold.to_string(),
            reason: "must be finite and > 1",
        });
    }
    if let Some(&0) = options.component_counts.iter().find(|&&n| n == 0) {
        return Err(StudyError::InvalidOption {
            name: "component_counts",
            value: format!("{:?}", options.component_counts),
            reason: "counts must be ≥ 1",
        });
    }
    let innervation = table.connectivity(model, wires)?;
    if innervation.unmatched.len() == wires.len() {
        return Err(StudyError::NoInnervation {
            model: model.to_string(),
            wires: wires.len(),
        });
    }
    let groups = ramus_groups(&innervation.connectivity);
    let group_names: Vec<String> = groups
        .iter()
        .map(|g| {
            g.iter()
                .map(|&r| innervation.ramus_names[r].as_str())
                .collect::<Vec<_>>()
                .join("+")
        })
        .collect();
    let (nwire, nframe) = (tensions.nrows(), tensions.ncols());
    let constant_wires: Vec<String> = (0..nwire)
        .filter(|&i| (1..nframe).all(|j| tensions[(i, j)] == tensions[(i, 0)]))
        .map(|i| wires[i].clone())
        .collect();
    let mut settings = options.ica;
    settings.whitening = WhiteningSettings {
        constant_channels: ConstantChannels::Allow,
        ..settings.whitening
    };
    settings.seed = options.seeds[0];

    let t0 = Instant::now();
    let (white, _) = whiten(tensions, 1, &settings.whitening)?;
    let rank = white.rank;
    let total_var: f64 = white.variances.iter().sum();
    let centred_norm = (nframe as f64 * total_var).sqrt();
    let t_rank = t0.elapsed().as_secs_f64();

    // reconstruction sweep
    let t0 = Instant::now();
    let mut counts = options.component_counts.clone();
    if options.include_rank {
        counts.push(rank);
    }
    counts.sort_unstable();
    counts.dedup();
    // the points are independent: computed in parallel (each point's `seconds` is its own wall
    // time, under the contention of the others)
    let reconstruction = counts
        .par_iter()
        .map(|&n| sweep_point(tensions, &settings, n, rank, total_var, centred_norm))
        .collect::<Result<Vec<_>>>()?;
    let t_sweep = t0.elapsed().as_secs_f64();

    // the main decomposition
    let (n_ica, n_ica_clamped_from) = match options.components {
        ComponentChoice::Fixed(0) => {
            return Err(StudyError::InvalidOption {
                name: "components",
                value: "Fixed(0)".into(),
                reason: "must be ≥ 1",
            });
        }
        ComponentChoice::Fixed(n) if n > rank => {
            return Err(StudyError::ComponentsExceedRank {
                requested: n,
                rank,
                wires: nwire,
                frames: nframe,
            });
        }
        ComponentChoice::Fixed(n) => (n, None),
        ComponentChoice::RamusGroups if groups.len() > rank => (rank, Some(groups.len())),
        ComponentChoice::RamusGroups => (groups.len(), None),
    };
    let main_settings = FastIcaSettings {
        n_components: Some(n_ica),
        ..settings
    };
    let t0 = Instant::now();
    let decomposition = fast_ica(tensions, &main_settings)?;
    let t_main = t0.elapsed().as_secs_f64();
    let t0 = Instant::now();
    let stability = stability(tensions, &main_settings, &options.seeds)?;
    let t_stab = t0.elapsed().as_secs_f64();

    let t0 = Instant::now();
    let projection = projection_study(
        &innervation,
        &groups,
        decomposition.mixing.as_ref(),
        options.peak_threshold,
        options.baseline_shuffles,
    )?;
    let t_proj = t0.elapsed().as_secs_f64();

    Ok(IcaStudy {
        model: model.to_string(),
        wires: wires.to_vec(),
        nframe,
        rank,
        constant_wires,
        innervation,
        ramus_groups: groups,
        group_names,
        min_frames_per_component: MIN_FRAMES_PER_COMPONENT,
        reconstruction,
        n_ica,
        n_ica_clamped_from,
        frames_per_component: nframe as f64 / n_ica as f64,
        decomposition,
        stability,
        projection,
        timings: IcaTimings {
            rank: t_rank,
            sweep: t_sweep,
            main: t_main,
            stability: t_stab,
            projection: t_proj,
        },
    })
}

/// One point of the reconstruction sweep: FastICA with `n` components (nothing above the rank).
fn sweep_point(
    tensions: MatRef<'_, f64>,
    settings: &FastIcaSettings,
    n: usize,
    rank: usize,
    total_var: f64,
    centred_norm: f64,
) -> Result<ReconstructionPoint> {
    let nframe = tensions.ncols();
    let fpc = nframe as f64 / n as f64;
    let mut point = ReconstructionPoint {
        n_components: n,
        frames_per_component: fpc,
        few_frames_per_component: fpc < MIN_FRAMES_PER_COMPONENT as f64,
        exceeds_rank: n > rank,
        full_rank: n == rank,
        mean_relative: None,
        max_relative: None,
        relative_frobenius: None,
        pca_relative_frobenius: None,
        converged: None,
        iterations: None,
        seconds: 0.0,
    };
    if n > rank {
        return Ok(point);
    }
    let ts = Instant::now();
    let dec = fast_ica(
        tensions,
        &FastIcaSettings {
            n_components: Some(n),
            ..*settings
        },
    )?;
    let errors = reconstruction_error(tensions, &dec, None)?;
    let x = reconstruct(&dec, None)?;
    point.relative_frobenius = Some(frobenius_diff(tensions, x.as_ref()) / centred_norm);
    let tail: f64 = dec.whitening.variances.iter().skip(n).sum();
    point.pca_relative_frobenius = Some((tail.max(0.0) / total_var).sqrt());
    point.mean_relative = Some(errors.mean_relative);
    point.max_relative = Some(errors.max_relative);
    point.converged = Some(dec.rotation.converged);
    point.iterations = Some(dec.rotation.iterations.iter().sum());
    point.seconds = ts.elapsed().as_secs_f64();
    Ok(point)
}

/// ‖a − b‖_F.
fn frobenius_diff(a: MatRef<'_, f64>, b: MatRef<'_, f64>) -> f64 {
    let mut s = 0.0;
    for j in 0..a.ncols() {
        for i in 0..a.nrows() {
            let d = a[(i, j)] - b[(i, j)];
            s += d * d;
        }
    }
    s.sqrt()
}

/// SplitMix64 step (a small deterministic generator for the wire shuffles).
fn splitmix64(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// Fraction of the non-empty rows (`rows`) of `p` whose peak is outstanding.
fn outstanding_fraction(peaks: &[RowPeak], rows: &[usize], threshold: f64) -> f64 {
    if rows.is_empty() {
        return 0.0;
    }
    let n = rows
        .iter()
        .filter(|&&r| peaks[r].prominence >= threshold)
        .count();
    n as f64 / rows.len() as f64
}

/// `P = C · W_ICA`, its row peaks and the shuffled-wire baseline.
fn projection_study(
    innervation: &WireInnervation,
    groups: &[Vec<usize>],
    mixing: MatRef<'_, f64>,
    threshold: f64,
    shuffles: usize,
) -> Result<ProjectionStudy> {
    let c = &innervation.connectivity;
    let p = innervation_projection(c, mixing)?;
    let peaks = row_peaks(p.as_ref());
    let rows: Vec<usize> = (0..c.nramus())
        .filter(|&r| !c.ramus_entries(r).is_empty())
        .collect();
    let group_of = |r: usize| groups.iter().position(|g| g.contains(&r)).unwrap_or(0);
    let named: Vec<RamusPeak> = rows
        .iter()
        .map(|&r| RamusPeak {
            ramus: innervation.ramus_names[r].clone(),
            group: group_of(r),
            peak: peaks[r],
            outstanding: peaks[r].prominence >= threshold,
        })
        .collect();
    let mut distinct: Vec<usize> = named
        .iter()
        .filter(|p| p.outstanding)
        .map(|p| p.peak.column)
        .collect();
    distinct.sort_unstable();
    distinct.dedup();
    let mut prominences: Vec<f64> = named.iter().map(|p| p.peak.prominence).collect();
    prominences.sort_by(f64::total_cmp);
    let median_prominence = if prominences.is_empty() {
        0.0
    } else if prominences.len() % 2 == 1 {
        prominences[prominences.len() / 2]
    } else {
        let k = prominences.len() / 2;
        0.5 * (prominences[k - 1] + prominences[k])
    };
    let shuffled_outstanding_fraction = if shuffles == 0 {
        None
    } else {
        let nwire = mixing.nrows();
        let mut perm: Vec<usize> = (0..nwire).collect();
        let mut state = 0x5eed_u64;
        let mut sum = 0.0;
        for _ in 0..shuffles {
            for i in (1..nwire).rev() {
                let j = (splitmix64(&mut state) % (i as u64 + 1)) as usize;
                perm.swap(i, j);
            }
            let shuffled = Mat::from_fn(nwire, mixing.ncols(), |i, k| mixing[(perm[i], k)]);
            let ps = innervation_projection(c, shuffled.as_ref())?;
            sum += outstanding_fraction(&row_peaks(ps.as_ref()), &rows, threshold);
        }
        Some(sum / shuffles as f64)
    };
    Ok(ProjectionStudy {
        p: (0..p.nrows())
            .map(|i| (0..p.ncols()).map(|k| p[(i, k)]).collect())
            .collect(),
        outstanding_fraction: outstanding_fraction(&peaks, &rows, threshold),
        peaks: named,
        threshold,
        distinct_peak_components: distinct.len(),
        shuffled_outstanding_fraction,
        median_prominence,
    })
}

/// Formats a fraction as a percentage with two decimals.
pub(crate) fn pct(x: f64) -> String {
    format!("{:.2} %", 100.0 * x)
}

/// SVG heat map of |P| for the non-empty rami: rows normalised by their largest |entry|, rami
/// ordered by their peak component, components as columns; outstanding peaks outlined.
pub fn projection_heatmap_svg(study: &IcaStudy) -> String {
    let proj = &study.projection;
    let mut rows: Vec<&RamusPeak> = proj.peaks.iter().collect();
    rows.sort_by_key(|p| (p.peak.column, p.peak.row));
    let ncol = study.n_ica.max(1);
    let cell_w = (720.0 / ncol as f64).clamp(3.0, 24.0);
    let cell_h = 10.0;
    let (left, top) = (130.0, 40.0);
    let width = left + cell_w * ncol as f64 + 20.0;
    let height = top + cell_h * rows.len() as f64 + 40.0;
    let mut s = String::new();
    let _ = write!(
        s,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{width:.0}\" height=\"{height:.0}\" font-family=\"sans-serif\" font-size=\"9\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n<text x=\"{left}\" y=\"20\" font-size=\"13\">|P| = |C·W_ICA| per ramus (row-normalised), N_ICA = {}; outlined: outstanding peak (≥ {} × second)</text>\n",
        study.n_ica, proj.threshold
    );
    for (k, rp) in rows.iter().enumerate() {
        let row = &proj.p[rp.peak.row];
        let max = row.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        let y = top + cell_h * k as f64;
        let _ = writeln!(
            s,
            "<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"end\">{}</text>",
            left - 4.0,
            y + cell_h - 2.0,
            escape(&rp.ramus)
        );
        for (c, v) in row.iter().enumerate() {
            let a = if max > 0.0 { v.abs() / max } else { 0.0 };
            let shade = (255.0 * (1.0 - a)).round() as u8;
            let x = left + cell_w * c as f64;
            let outline = if rp.outstanding && c == rp.peak.column {
                " stroke=\"#e15759\" stroke-width=\"1.5\""
            } else {
                ""
            };
            let _ = writeln!(
                s,
                "<rect x=\"{x:.1}\" y=\"{y:.1}\" width=\"{cell_w:.1}\" height=\"{cell_h:.1}\" fill=\"rgb({shade},{shade},255)\"{outline}/>"
            );
        }
    }
    let _ = writeln!(
        s,
        "<text x=\"{left}\" y=\"{:.1}\">ICA component (0 … {})</text>\n</svg>",
        height - 15.0,
        ncol - 1
    );
    s
}

/// Writes the ICA figures and tables into `dir` and returns the report section.
///
/// Files: `ica_reconstruction.{svg,png,csv}`, `ica_peaks.{svg,png}`, `ica_projection.svg`,
/// `ica_projection.csv` (P), `ica_stability.csv`.
///
/// # Errors
/// [`StudyError::Report`] naming the file.
pub fn write_ica_report(study: &IcaStudy, dir: &Path) -> Result<HtmlSection> {
    let mut sec = HtmlSection::new(
        "study-b-ica",
        "Study B — ICA of the wire tensions (paper Figs. 4–7)",
    );
    sec.paragraph(&format!(
        "Model `{}`: {} wires × {} frames, numerical rank {}. Constant wires (zero loading): {}. Wires without an innervation row: {}.",
        study.model,
        study.wires.len(),
        study.nframe,
        study.rank,
        list_or_none(&study.constant_wires),
        list_or_none(&study.innervation.unmatched),
    ));
    // sweep
    let mut csv = String::from(
        "n_components,frames_per_component,few_frames,exceeds_rank,mean_relative,max_relative,relative_frobenius,pca_relative_frobenius,converged,iterations,seconds\n",
    );
    let opt = |v: Option<f64>| v.map_or(String::new(), |x| format!("{x:.6e}"));
    let mut rows = Vec::new();
    for p in &study.reconstruction {
        let _ = writeln!(
            csv,
            "{},{:.3},{},{},{},{},{},{},{},{},{:.4}",
            p.n_components,
            p.frames_per_component,
            p.few_frames_per_component,
            p.exceeds_rank,
            opt(p.mean_relative),
            opt(p.max_relative),
            opt(p.relative_frobenius),
            opt(p.pca_relative_frobenius),
            p.converged.map_or(String::new(), |c| c.to_string()),
            p.iterations.map_or(String::new(), |c| c.to_string()),
            p.seconds
        );
        let note = if p.exceeds_rank {
            format!("above the rank {}: not computed", study.rank)
        } else if p.few_frames_per_component {
            format!("below {MIN_FRAMES_PER_COMPONENT} frames/component")
        } else {
            String::new()
        };
        rows.push(vec![
            p.n_components.to_string(),
            format!("{:.1}", p.frames_per_component),
            p.mean_relative.map_or("—".into(), pct),
            p.max_relative.map_or("—".into(), pct),
            p.relative_frobenius.map_or("—".into(), pct),
            p.pca_relative_frobenius.map_or("—".into(), pct),
            note,
        ]);
    }
    crate::report::write_file(&dir.join("ica_reconstruction.csv"), csv)?;
    let computed: Vec<&ReconstructionPoint> = study
        .reconstruction
        .iter()
        .filter(|p| !p.exceeds_rank)
        .collect();
    let xs: Vec<f64> = computed.iter().map(|p| p.n_components as f64).collect();
    let mut plot = LinePlot::new(
        "Reconstruction error vs number of ICA components",
        "components N",
        "error (%)",
    );
    plot.series.push(Series::line(
        "mean over wires (RMS / peak)",
        xs.clone(),
        computed
            .iter()
            .map(|p| 100.0 * p.mean_relative.unwrap_or(f64::NAN))
            .collect(),
    ));
    plot.series.push(Series::line(
        "max over wires (RMS / peak)",
        xs.clone(),
        computed
            .iter()
            .map(|p| 100.0 * p.max_relative.unwrap_or(f64::NAN))
            .collect(),
    ));
    plot.series.push(
        Series::line(
            "‖F−F̂‖/‖F−mean‖ (PCA closed form)",
            xs,
            computed
                .iter()
                .map(|p| 100.0 * p.pca_relative_frobenius.unwrap_or(f64::NAN))
                .collect(),
        )
        .with_stroke(Stroke::Dashed),
    );
    let svg = plot.write(dir, "ica_reconstruction")?;
    sec.heading("Reconstruction error vs N (paper Fig. 5)");
    sec.figure(
        &svg,
        "Reconstruction error of the tensions from N ICA components",
    );
    sec.raw(html_table(
        &[
            "N",
            "frames/N",
            "mean rel.",
            "max rel.",
            "‖F−F̂‖/‖F−F̄‖",
            "PCA closed form",
            "note",
        ],
        &rows,
    ));
    sec.paragraph(&format!(
        "Relative error of a wire: RMS error over frames / peak |tension| of the wire; mean and maximum over wires. Frames-per-component caveat: below {MIN_FRAMES_PER_COMPONENT} frames per component FastICA separation is unreliable (spurious spike-like components); {} of the {} computed points are below it. N above the rank ({}) cannot be decomposed: {}.",
        computed.iter().filter(|p| p.few_frames_per_component).count(),
        computed.len(),
        study.rank,
        list_or_none(
            &study
                .reconstruction
                .iter()
                .filter(|p| p.exceeds_rank)
                .map(|p| p.n_components.to_string())
                .collect::<Vec<_>>()
        ),
    ));
    // main decomposition and stability
    sec.heading("Main decomposition and stability over seeds");
    let st = &study.stability;
    sec.paragraph(&format!(
        "N_ICA = {}{} ({} ramus groups from {} innervated rami), {:.1} frames per component{}. Stability over seeds {:?}: mean |correlation| of matched components {:.3}, smallest {:.3}, {} of {} components with mean |correlation| ≥ 0.95. Warnings: {}.",
        study.n_ica,
        study
            .n_ica_clamped_from
            .map_or(String::new(), |n| format!(" (clamped from {n} groups to the rank)")),
        study.ramus_groups.len(),
        study.ramus_groups.iter().map(Vec::len).sum::<usize>(),
        study.frames_per_component,
        if study.frames_per_component < MIN_FRAMES_PER_COMPONENT as f64 {
            format!(" — below {MIN_FRAMES_PER_COMPONENT}: the components are not reliable independent sources")
        } else {
            String::new()
        },
        st.seeds,
        st.mean_abs_correlation,
        st.min_abs_correlation,
        st.stable_components,
        st.components.len(),
        list_or_none(&study.warnings()),
    ));
    let mut scsv = String::from("component,mean_abs_correlation,min_abs_correlation\n");
    for (k, c) in st.components.iter().enumerate() {
        let _ = writeln!(
            scsv,
            "{k},{:.6},{:.6}",
            c.mean_abs_correlation, c.min_abs_correlation
        );
    }
    crate::report::write_file(&dir.join("ica_stability.csv"), scsv)?;
    // projection
    let pr = &study.projection;
    let mut pcsv = String::from("ramus");
    for k in 0..study.n_ica {
        let _ = write!(pcsv, ",c{k}");
    }
    pcsv.push('\n');
    for (r, row) in pr.p.iter().enumerate() {
        pcsv.push_str(&study.innervation.ramus_names[r]);
        for v in row {
            let _ = write!(pcsv, ",{v:.6e}");
        }
        pcsv.push('\n');
    }
    crate::report::write_file(&dir.join("ica_projection.csv"), pcsv)?;
    crate::report::write_file(
        &dir.join("ica_projection.svg"),
        projection_heatmap_svg(study),
    )?;
    let mut sorted: Vec<f64> = pr
        .peaks
        .iter()
        .map(|p| p.peak.prominence.min(1e3))
        .collect();
    sorted.sort_by(|a, b| b.total_cmp(a));
    let mut peaks = LinePlot::new(
        "Row-peak prominence of P = C·W_ICA",
        "rami (sorted)",
        "largest / second largest |P_ik|",
    );
    let xs: Vec<f64> = (0..sorted.len()).map(|i| i as f64).collect();
    peaks
        .series
        .push(Series::line("rami", xs.clone(), sorted).with_stroke(Stroke::Markers));
    peaks.series.push(
        Series::line(
            "threshold",
            vec![0.0, xs.last().copied().unwrap_or(0.0)],
            vec![pr.threshold; 2],
        )
        .with_stroke(Stroke::Dashed),
    );
    let psvg = peaks.write(dir, "ica_peaks")?;
    sec.heading("P = C·W_ICA and its row peaks (paper Figs. 6–7)");
    sec.figure("ica_projection.svg", "|P| per ramus, row-normalised");
    sec.figure(&psvg, "Prominence of the row peaks of P");
    sec.paragraph(&format!(
        "A row has an outstanding peak when its largest |entry| is at least {} times the second largest. {} of the {} innervated rami ({}) have one, on {} distinct components; with the wires of W_ICA shuffled the fraction is {}. Median prominence {:.2}. Rami of one group have identical rows.",
        pr.threshold,
        pr.peaks.iter().filter(|p| p.outstanding).count(),
        pr.peaks.len(),
        pct(pr.outstanding_fraction),
        pr.distinct_peak_components,
        pr.shuffled_outstanding_fraction
            .map_or("not computed".into(), pct),
        pr.median_prominence,
    ));
    let t = &study.timings;
    sec.paragraph(&format!(
        "Timings (s): rank {:.3}, sweep {:.3}, main decomposition {:.3}, stability {:.3}, projection {:.3}.",
        t.rank, t.sweep, t.main, t.stability, t.projection
    ));
    Ok(sec)
}

/// `a, b, c` or `none`.
pub(crate) fn list_or_none(items: &[String]) -> String {
    if items.is_empty() {
        "none".into()
    } else {
        items.join(", ")
    }
}
