//! Study B, step 5: the three-layer neuromuscular network (Nakamura et al. 2006, Tables II–VI).
//!
//! Input layer: the N_ICA independent signals of the [`IcaStudy`]. Middle layer: one neuron per
//! ramus group (rami reaching the same wires merged), fully connected to the input. Output
//! layer: one neuron per wire, connected only to the ramus groups that innervate it (the
//! innervation table's `C` merged by groups). [`network_study`] trains it on a contiguous block
//! of frames (the paper: 338 frames, 200 iterations), tests it on the other frames, and reads the
//! signs of the middle→output weights: per-ramus tables (L2, L3, L5, S1 by default) and the
//! agonist/antagonist pattern over the model's functional groups (`.osim` ObjectGroups such as
//! `R_knee_ext` / `R_knee_bend`).
//!
//! Error definitions (the paper gives 2.08 % maximum and 1.26 % average without a formula in
//! the text available to us): the relative error of a wire is its RMS error over the frames of
//! the set divided by its peak |tension| over all frames of the trial (one denominator for the
//! training block and the held-out frames, so a wire that is quiet in one set is not inflated);
//! the "maximum" and "average" errors are the maximum and mean of that over wires with a
//! non-zero peak. The peak-error variant (largest |error| / peak |tension|) is reported beside
//! it.
//!
//! Targets are scaled per wire by the wire's peak |tension| on the training block, so every wire
//! weighs the same in the loss (as in the error measure); a positive scale does not change the
//! sign of any weight. [`RamusNetwork::tensions_from_middle`] maps a ramus-group activation to
//! tensions in newtons through the trained middle→output layer (e.g. a unit signal on the groups
//! containing L2–L4 for the patellar reflex).

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

use musculoskeletal::osim::GroupDescription;
use neuro::faer::{Mat, MatRef};
use neuro::{
    Activation, ChannelErrors, Connectivity, MaskedNetwork, SignAgreement, TrainReport,
    TrainSettings, TrainingSet, sign_agreement, train,
};
use serde::{Deserialize, Serialize};

use super::ica::{IcaStudy, Result, StudyError, check_tensions, list_or_none, pct};
use crate::report::{HtmlSection, LinePlot, Series, Stroke, escape, html_table};

/// The paper's training block length (frames of one walk).
pub const PAPER_TRAIN_FRAMES: usize = 338;
/// The paper's maximum error on its training walk (2.08 %).
pub const PAPER_MAX_ERROR: f64 = 0.0208;
/// The paper's average error on its training walk (1.26 %).
pub const PAPER_MEAN_ERROR: f64 = 0.0126;

/// Antagonist pairs of functional-group names (after [`normalise_function`]).
pub const ANTAGONIST_PAIRS: [(&str, &str); 9] = [
    ("hip_flex", "hip_ext"),
    ("hip_add", "hip_abd"),
    ("hip_inrot", "hip_exrot"),
    ("knee_ext", "knee_flex"),
    ("ankle_df", "ankle_pf"),
    ("inverter", "everter"),
    ("back_ext", "back_flex"),
    ("back_rlb", "back_llb"),
    ("back_introt", "back_extrot"),
];

/// Options of [`network_study`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NetworkOptions {
    /// First frame of the training block.
    pub train_start: usize,
    /// Frames in the training block (the paper: 338); the other frames are the test set.
    pub train_frames: usize,
    /// Optimizer and iterations (default: L-BFGS, 200 epochs as the paper's iterations).
    pub train: TrainSettings,
    /// Activation of the ramus (middle) layer.
    pub hidden_activation: Activation,
    /// Activation of the wire (output) layer.
    pub output_activation: Activation,
    /// Seed of the initial weights.
    pub seed: u64,
    /// Rami whose group gets a weight-sign table (the paper's L2, L3, L5, S1).
    pub sign_table_rami: Vec<String>,
}

impl Default for NetworkOptions {
    fn default() -> Self {
        Self {
            train_start: 0,
            train_frames: PAPER_TRAIN_FRAMES,
            train: TrainSettings::default(),
            hidden_activation: Activation::Tanh,
            output_activation: Activation::Linear,
            seed: 0,
            sign_table_rami: [
                "L2_ventral_r",
                "L3_ventral_r",
                "L5_ventral_r",
                "S1_ventral_r",
            ]
            .map(String::from)
            .to_vec(),
        }
    }
}

/// The trained network with its names and scales: ICA signals → ramus groups → tensions (N).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RamusNetwork {
    /// The masked network (on per-wire scaled targets).
    pub network: MaskedNetwork,
    /// Wire names (outputs).
    pub wires: Vec<String>,
    /// Per-wire scale (peak |tension| on the training block, N; 1 for an all-zero wire).
    pub wire_scale: Vec<f64>,
    /// Ramus groups (indices into `ramus_names`), one per middle neuron.
    pub ramus_groups: Vec<Vec<usize>>,
    /// Group names (rami joined by `+`).
    pub group_names: Vec<String>,
    /// Names of the 124 rami.
    pub ramus_names: Vec<String>,
}

impl RamusNetwork {
    /// Number of ramus groups (middle neurons).
    pub fn ngroup(&self) -> usize {
        self.ramus_groups.len()
    }

    /// The group (middle neuron) containing ramus `name` (e.g. `L3_ventral_r`).
    ///
    /// # Errors
    /// [`StudyError::Ramus`] if the name is unknown or the ramus reaches no wire.
    pub fn group_of(&self, name: &str) -> Result<usize> {
        let r = self
            .ramus_names
            .iter()
            .position(|n| n == name)
            .ok_or_else(|| StudyError::Ramus {
                name: name.to_string(),
                reason: "not a ramus name (e.g. `L3_ventral_r`)",
            })?;
        self.ramus_groups
            .iter()
            .position(|g| g.contains(&r))
            .ok_or_else(|| StudyError::Ramus {
                name: name.to_string(),
                reason: "reaches no wire of this model, so it has no middle neuron",
            })
    }

    /// A middle-layer activation with `value` on the groups containing any of `rami` and zero
    /// elsewhere (the rami that reach no wire are skipped and returned).
    ///
    /// # Errors
    /// [`StudyError::Ramus`] for an unknown ramus name.
    pub fn activation_on(&self, rami: &[&str], value: f64) -> Result<(Vec<f64>, Vec<String>)> {
        let mut a = vec![0.0; self.ngroup()];
        let mut skipped = Vec::new();
        for &name in rami {
            match self.group_of(name) {
                Ok(g) => a[g] = value,
                Err(StudyError::Ramus { reason, .. }) if reason.starts_with("reaches") => {
                    skipped.push(name.to_string());
                }
                Err(e) => return Err(e),
            }
        }
        Ok((a, skipped))
    }

    /// Like [`Self::activation_on`] with unit magnitude, each group's sign chosen so that its
    /// summed weight (N) to the wires `toward` is positive (a group's absolute sign is arbitrary:
    /// flipping a middle neuron's input and output weights gives the same network). For the
    /// patellar reflex: rami L2–L4, toward the quadriceps. A group reaching none of `toward`
    /// keeps +1.
    ///
    /// # Errors
    /// [`StudyError::Ramus`] for an unknown ramus name, [`StudyError::InvalidOption`] for a
    /// wire name that is not an output.
    pub fn activation_toward(
        &self,
        rami: &[&str],
        toward: &[&str],
    ) -> Result<(Vec<f64>, Vec<String>)> {
        let targets: Vec<usize> = toward
            .iter()
            .map(|&w| {
                self.wires
                    .iter()
                    .position(|x| x == w)
                    .ok_or_else(|| StudyError::InvalidOption {
                        name: "toward",
                        value: w.to_string(),
                        reason: "not a wire of the network",
                    })
            })
            .collect::<Result<_>>()?;
        let (mut a, skipped) = self.activation_on(rami, 1.0)?;
        for (g, v) in a.iter_mut().enumerate() {
            if *v != 0.0 {
                let sum: f64 = targets
                    .iter()
                    .filter_map(|&j| self.weight_newtons(g, j))
                    .sum();
                if sum < 0.0 {
                    *v = -1.0;
                }
            }
        }
        Ok((a, skipped))
    }

    /// Wire tensions (N) for the middle-layer (ramus-group) activation `activation`, through the
    /// trained middle→output layer: `f_j = s_j σ₂(Σ_g W₂[j, g] a_g + b₂[j])` with the output
    /// biases `b₂` when `include_bias`, without them otherwise (then a zero activation gives
    /// `s_j σ₂(0)`, zero for a linear or tanh output).
    ///
    /// # Errors
    /// [`StudyError::Activation`] for a wrong length or a non-finite entry.
    pub fn tensions_from_middle(&self, activation: &[f64], include_bias: bool) -> Result<Vec<f64>> {
        let n = self.ngroup();
        if activation.len() != n {
            return Err(StudyError::Activation {
                got: activation.len(),
                expected: n,
                reason: "one entry per ramus group needed",
            });
        }
        if activation.iter().any(|a| !a.is_finite()) {
            return Err(StudyError::Activation {
                got: activation.len(),
                expected: n,
                reason: "entries must be finite",
            });
        }
        let net = &self.network;
        let conn = net.connectivity();
        let w = net.output_weights();
        let params = net.params();
        let b2 = &params[params.len() - net.noutput()..];
        Ok((0..net.noutput())
            .map(|j| {
                let mut u = if include_bias { b2[j] } else { 0.0 };
                for e in conn.wire_entries(j) {
                    u += w[e] * activation[conn.entry_ramus(e)];
                }
                self.wire_scale[j] * activate(net.output_activation, u)
            })
            .collect())
    }

    /// Predicted tensions (N, wires × frames) from ICA signals (N_ICA × frames).
    ///
    /// # Errors
    /// [`StudyError::Neuro`] for a wrong number of signals or a non-finite entry.
    pub fn predict(&self, sources: MatRef<'_, f64>) -> Result<Mat<f64>> {
        let mut y = self.network.predict(sources)?;
        for j in 0..y.nrows() {
            for t in 0..y.ncols() {
                y[(j, t)] *= self.wire_scale[j];
            }
        }
        Ok(y)
    }

    /// Middle→output weight of group `group` to wire `wire` in newtons per unit activation
    /// (`None` where anatomy does not connect them).
    pub fn weight_newtons(&self, group: usize, wire: usize) -> Option<f64> {
        self.network
            .output_weight(group, wire)
            .map(|w| w * self.wire_scale.get(wire).copied().unwrap_or(1.0))
    }
}

/// `σ(u)` of the neuro crate's activations.
fn activate(a: Activation, u: f64) -> f64 {
    match a {
        Activation::Linear => u,
        Activation::Tanh => u.tanh(),
        Activation::Sigmoid => 1.0 / (1.0 + (-u).exp()),
    }
}

/// Errors of the network on one set of frames (definitions in the module docs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NetworkErrors {
    /// Frames in the set.
    pub frames: usize,
    /// Largest over wires of RMS error / peak |tension| (the paper's "maximum error").
    pub max_relative: f64,
    /// Mean over wires of RMS error / peak |tension| (the paper's "average error").
    pub mean_relative: f64,
    /// Wire of the largest relative error.
    pub worst_wire: String,
    /// Largest over wires of max |error| / peak |tension|.
    pub max_peak_error: f64,
    /// Mean over wires of max |error| / peak |tension|.
    pub mean_peak_error: f64,
    /// RMS error over all wires and frames (N).
    pub rms_newtons: f64,
}

impl NetworkErrors {
    /// Errors of `predicted` against `reference` (wires × frames), relative to `peak`, the
    /// peak |tension| of each wire over the whole trial.
    fn between(
        wires: &[String],
        reference: MatRef<'_, f64>,
        predicted: MatRef<'_, f64>,
        peak: &[f64],
    ) -> Result<Self> {
        let e = ChannelErrors::between(reference, predicted)?;
        let rel: Vec<(usize, f64, f64)> = (0..reference.nrows())
            .filter(|&j| peak[j] > 0.0)
            .map(|j| (j, e.rms[j] / peak[j], e.max_abs[j] / peak[j]))
            .collect();
        let n = rel.len().max(1) as f64;
        let worst = rel
            .iter()
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .map_or(String::new(), |r| wires[r.0].clone());
        let total_sq: f64 = e.rms.iter().map(|r| r * r).sum();
        Ok(Self {
            frames: reference.ncols(),
            max_relative: rel.iter().map(|r| r.1).fold(0.0, f64::max),
            mean_relative: rel.iter().map(|r| r.1).sum::<f64>() / n,
            worst_wire: worst,
            max_peak_error: rel.iter().map(|r| r.2).fold(0.0, f64::max),
            mean_peak_error: rel.iter().map(|r| r.2).sum::<f64>() / n,
            rms_newtons: (total_sq / e.rms.len().max(1) as f64).sqrt(),
        })
    }
}

/// One row of a weight-sign table: a wire the ramus group reaches.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SignEntry {
    /// Wire name.
    pub wire: String,
    /// Weight in newtons per unit activation.
    pub weight: f64,
    /// Its sign: +1, −1 or 0.
    pub sign: i8,
    /// Functional groups of the model containing the wire.
    pub functions: Vec<String>,
}

/// The weight-sign table of one ramus (the paper's Tables II–VI).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SignTable {
    /// The ramus asked for, e.g. `L3_ventral_r`.
    pub ramus: String,
    /// Its group (middle neuron).
    pub group: usize,
    /// The group's name (all its rami).
    pub group_name: String,
    /// One entry per wire the group reaches, in wire order.
    pub entries: Vec<SignEntry>,
}

/// One agonist/antagonist sign check of a ramus group.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SignCheck {
    /// Group (middle neuron).
    pub group: usize,
    /// Group name.
    pub group_name: String,
    /// Agonist functional group (model name, e.g. `R_knee_ext`).
    pub agonist_group: String,
    /// Antagonist functional group (model name, e.g. `R_knee_bend`).
    pub antagonist_group: String,
    /// Agonist wires the ramus group reaches (not also in the antagonist group).
    pub agonists: Vec<String>,
    /// Antagonist wires it reaches (not also in the agonist group).
    pub antagonists: Vec<String>,
    /// The sign pattern.
    pub agreement: SignAgreement,
    /// Whether all agonists share a sign and all antagonists have the opposite one.
    pub holds: bool,
    /// Probability that it holds with independent random signs, `2^{1 − a − b}`.
    pub chance: f64,
}

/// Summary of all sign checks.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SignSummary {
    /// Checks made.
    pub checks: usize,
    /// Checks where the paper's pattern holds.
    pub holds: usize,
    /// Expected number holding with random signs.
    pub expected_by_chance: f64,
    /// Checks with at least one antagonist.
    pub with_antagonists: usize,
    /// Of those, the ones where the pattern holds.
    pub with_antagonists_hold: usize,
    /// Mean over checks of the fraction of agonists with the agonists' sign.
    pub mean_agonists_same_sign: f64,
    /// Mean over the checks with antagonists of the fraction of antagonists of opposite sign.
    pub mean_antagonists_opposite_sign: f64,
}

/// Measured tension of one wire beside the prediction, over all frames.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WireTrace {
    /// Wire.
    pub wire: String,
    /// Measured tension (N).
    pub measured: Vec<f64>,
    /// Network prediction (N).
    pub predicted: Vec<f64>,
}

/// Timings of [`network_study`] (s, wall clock).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct NetworkTimings {
    /// Training.
    pub train: f64,
    /// Evaluation and sign analysis.
    pub analysis: f64,
}

/// Result of [`network_study`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NetworkStudy {
    /// Model key.
    pub model: String,
    /// Inputs (N_ICA).
    pub ninput: usize,
    /// Middle neurons (ramus groups).
    pub ngroup: usize,
    /// Outputs (wires).
    pub nwire: usize,
    /// Middle→output connections allowed by anatomy.
    pub nconnection: usize,
    /// Trainable parameters.
    pub nparam: usize,
    /// Training frames `start..end`.
    pub train_block: (usize, usize),
    /// Training outcome.
    pub train_report: TrainReport,
    /// Errors on the training block.
    pub train_errors: NetworkErrors,
    /// Errors on the held-out frames.
    pub test_errors: NetworkErrors,
    /// The paper's (maximum, average) errors on its training walk.
    pub paper_errors: (f64, f64),
    /// Weight-sign tables.
    pub sign_tables: Vec<SignTable>,
    /// Rami asked for a table that reach no wire of the model.
    pub sign_tables_missing: Vec<String>,
    /// Agonist/antagonist checks over all groups.
    pub sign_checks: Vec<SignCheck>,
    /// Their summary.
    pub sign_summary: SignSummary,
    /// Whether the model has functional groups usable for the checks.
    pub functional_groups_found: bool,
    /// Traces of the worst test wire and the first wire of the first table.
    pub traces: Vec<WireTrace>,
    /// The trained network.
    pub trained: RamusNetwork,
    /// Timings.
    pub timings: NetworkTimings,
}

/// Mean of the values (0 for none).
fn mean(values: impl Iterator<Item = f64>) -> f64 {
    let (sum, n) = values.fold((0.0, 0usize), |(s, n), v| (s + v, n + 1));
    if n == 0 { 0.0 } else { sum / n as f64 }
}

/// Splits a functional group name into (function, side): `R_knee_bend` → (`knee_flex`, `r`),
/// `hip_flex_l` → (`hip_flex`, `l`), `back_ext` → (`back_ext`, none). Lower case; `knee_bend`
/// is read as `knee_flex`.
pub fn normalise_function(name: &str) -> (String, Option<char>) {
    let lower = name.to_ascii_lowercase();
    let (core, side) = if let Some(rest) = lower.strip_prefix("r_") {
        (rest.to_string(), Some('r'))
    } else if let Some(rest) = lower.strip_prefix("l_") {
        (rest.to_string(), Some('l'))
    } else if let Some(rest) = lower.strip_suffix("_r") {
        (rest.to_string(), Some('r'))
    } else if let Some(rest) = lower.strip_suffix("_l") {
        (rest.to_string(), Some('l'))
    } else {
        (lower, None)
    };
    let core = if core == "knee_bend" {
        "knee_flex".to_string()
    } else {
        core
    };
    (core, side)
}

/// Trains and analyses the network on the tensions (wires × frames, N) that `ica` decomposed.
///
/// `functional_groups` are the model's muscle groups (e.g. `OsimModel::groups`); members that
/// are not wires are ignored, and an empty list skips the agonist/antagonist checks (stated in
/// the result).
///
/// # Errors
/// [`StudyError::WireCount`] / [`StudyError::NonFiniteTension`] if `tensions` is not the matrix
/// `ica` was computed from (shape), [`StudyError::TrainingBlock`], [`StudyError::Ramus`] for an
/// unknown table ramus, and the network's errors.
pub fn network_study(
    ica: &IcaStudy,
    tensions: MatRef<'_, f64>,
    functional_groups: &[GroupDescription],
    options: &NetworkOptions,
) -> Result<NetworkStudy> {
    check_tensions(tensions, &ica.wires)?;
    let nframe = tensions.ncols();
    if nframe != ica.nframe {
        return Err(StudyError::InvalidOption {
            name: "tensions",
            value: format!("{nframe} frames"),
            reason: "not the frame count the ICA study was computed on",
        });
    }
    let (start, len) = (options.train_start, options.train_frames);
    let end = start.saturating_add(len);
    if len == 0 || end > nframe || len >= nframe {
        return Err(StudyError::TrainingBlock {
            start,
            len,
            frames: nframe,
        });
    }
    let wires = &ica.wires;
    let nwire = wires.len();
    let sources = ica.decomposition.sources.as_ref();
    let nin = sources.nrows();

    // group × wire mask
    let c = &ica.innervation.connectivity;
    let mut pairs = Vec::new();
    for (g, group) in ica.ramus_groups.iter().enumerate() {
        for &e in c.ramus_entries(group[0]) {
            pairs.push((g, c.entry_wire(e)));
        }
    }
    let mask = Connectivity::from_pairs(ica.ramus_groups.len(), nwire, &pairs)?;

    // scaled training targets
    let wire_scale: Vec<f64> = (0..nwire)
        .map(|j| {
            let p = (start..end).fold(0.0_f64, |m, t| m.max(tensions[(j, t)].abs()));
            if p > 0.0 { p } else { 1.0 }
        })
        .collect();
    let x_train = Mat::from_fn(nin, len, |i, t| sources[(i, start + t)]);
    let y_train = Mat::from_fn(nwire, len, |j, t| tensions[(j, start + t)] / wire_scale[j]);
    let set = TrainingSet::new(x_train.as_ref(), y_train.as_ref())?;
    let mut network = MaskedNetwork::new(
        nin,
        mask,
        options.hidden_activation,
        options.output_activation,
        options.seed,
    )?;
    let t0 = Instant::now();
    let train_report = train(&mut network, &set, &options.train)?;
    let t_train = t0.elapsed().as_secs_f64();

    let t0 = Instant::now();
    let trained = RamusNetwork {
        network,
        wires: wires.clone(),
        wire_scale,
        ramus_groups: ica.ramus_groups.clone(),
        group_names: ica.group_names.clone(),
        ramus_names: ica.innervation.ramus_names.clone(),
    };
    let predicted = trained.predict(sources)?;
    let f_train = Mat::from_fn(nwire, len, |j, t| tensions[(j, start + t)]);
    let p_train = Mat::from_fn(nwire, len, |j, t| predicted[(j, start + t)]);
    let peak: Vec<f64> = (0..nwire)
        .map(|j| (0..nframe).fold(0.0_f64, |m, t| m.max(tensions[(j, t)].abs())))
        .collect();
    let train_errors = NetworkErrors::between(wires, f_train.as_ref(), p_train.as_ref(), &peak)?;
    let test_frames: Vec<usize> = (0..nframe).filter(|t| !(start..end).contains(t)).collect();
    let f_test = Mat::from_fn(nwire, test_frames.len(), |j, k| {
        tensions[(j, test_frames[k])]
    });
    let p_test = Mat::from_fn(nwire, test_frames.len(), |j, k| {
        predicted[(j, test_frames[k])]
    });
    let test_errors = NetworkErrors::between(wires, f_test.as_ref(), p_test.as_ref(), &peak)?;

    // functional groups: wire → group names
    let wire_index: BTreeMap<&str, usize> = wires
        .iter()
        .enumerate()
        .map(|(j, w)| (w.as_str(), j))
        .collect();
    let groups: Vec<(String, String, Option<char>, Vec<usize>)> = functional_groups
        .iter()
        .map(|g| {
            let (f, side) = normalise_function(&g.name);
            let members: Vec<usize> = g
                .members
                .iter()
                .filter_map(|m| wire_index.get(m.as_str()).copied())
                .collect();
            (g.name.clone(), f, side, members)
        })
        .filter(|g| !g.3.is_empty())
        .collect();
    let functions_of = |j: usize| -> Vec<String> {
        groups
            .iter()
            .filter(|g| g.3.contains(&j))
            .map(|g| g.0.clone())
            .collect()
    };
    let sign = |w: f64| -> i8 {
        if w > 0.0 {
            1
        } else if w < 0.0 {
            -1
        } else {
            0
        }
    };
    let conn = trained.network.connectivity();
    let reach = |g: usize| -> Vec<usize> {
        conn.ramus_entries(g)
            .iter()
            .map(|&e| conn.entry_wire(e))
            .collect()
    };

    let mut sign_tables = Vec::new();
    let mut sign_tables_missing = Vec::new();
    for name in &options.sign_table_rami {
        let g = match trained.group_of(name) {
            Ok(g) => g,
            Err(StudyError::Ramus { reason, .. }) if reason.starts_with("reaches") => {
                sign_tables_missing.push(name.clone());
                continue;
            }
            Err(e) => return Err(e),
        };
        let entries = reach(g)
            .into_iter()
            .map(|j| {
                let w = trained.weight_newtons(g, j).unwrap_or(0.0);
                SignEntry {
                    wire: wires[j].clone(),
                    weight: w,
                    sign: sign(w),
                    functions: functions_of(j),
                }
            })
            .collect();
        sign_tables.push(SignTable {
            ramus: name.clone(),
            group: g,
            group_name: trained.group_names[g].clone(),
            entries,
        });
    }

    let mut sign_checks = Vec::new();
    for g in 0..trained.ngroup() {
        let reached = reach(g);
        for (fa, fb) in ANTAGONIST_PAIRS {
            for ga in groups.iter().filter(|x| x.1 == fa) {
                for gb in groups.iter().filter(|x| x.1 == fb && x.2 == ga.2) {
                    let ag: Vec<usize> = reached
                        .iter()
                        .copied()
                        .filter(|j| ga.3.contains(j) && !gb.3.contains(j))
                        .collect();
                    let an: Vec<usize> = reached
                        .iter()
                        .copied()
                        .filter(|j| gb.3.contains(j) && !ga.3.contains(j))
                        .collect();
                    // orient the pair so that the agonists are the larger side reached
                    let (ag, an, na, nb) = if an.len() > ag.len() {
                        (an, ag, &gb.0, &ga.0)
                    } else {
                        (ag, an, &ga.0, &gb.0)
                    };
                    if ag.is_empty() || (an.is_empty() && ag.len() < 2) {
                        continue;
                    }
                    let agreement = sign_agreement(&trained.network, g, &ag, &an)?;
                    let holds = agreement.agonist_sign != 0.0
                        && agreement.agonists_same_sign == 1.0
                        && agreement.antagonists_opposite_sign == 1.0;
                    sign_checks.push(SignCheck {
                        group: g,
                        group_name: trained.group_names[g].clone(),
                        agonist_group: na.clone(),
                        antagonist_group: nb.clone(),
                        agonists: ag.iter().map(|&j| wires[j].clone()).collect(),
                        antagonists: an.iter().map(|&j| wires[j].clone()).collect(),
                        agreement,
                        holds,
                        chance: 0.5_f64.powi((ag.len() + an.len()) as i32 - 1),
                    });
                }
            }
        }
    }
    let sign_summary = SignSummary {
        checks: sign_checks.len(),
        holds: sign_checks.iter().filter(|c| c.holds).count(),
        expected_by_chance: sign_checks.iter().map(|c| c.chance).sum(),
        with_antagonists: sign_checks
            .iter()
            .filter(|c| !c.antagonists.is_empty())
            .count(),
        with_antagonists_hold: sign_checks
            .iter()
            .filter(|c| !c.antagonists.is_empty() && c.holds)
            .count(),
        mean_agonists_same_sign: mean(sign_checks.iter().map(|c| c.agreement.agonists_same_sign)),
        mean_antagonists_opposite_sign: mean(
            sign_checks
                .iter()
                .filter(|c| !c.antagonists.is_empty())
                .map(|c| c.agreement.antagonists_opposite_sign),
        ),
    };

    let mut trace_wires: Vec<usize> = Vec::new();
    if let Some(j) = wires.iter().position(|w| *w == test_errors.worst_wire) {
        trace_wires.push(j);
    }
    if let Some(e) = sign_tables.first().and_then(|t| t.entries.first())
        && let Some(j) = wires.iter().position(|w| *w == e.wire)
        && !trace_wires.contains(&j)
    {
        trace_wires.push(j);
    }
    let traces = trace_wires
        .iter()
        .map(|&j| WireTrace {
            wire: wires[j].clone(),
            measured: (0..nframe).map(|t| tensions[(j, t)]).collect(),
            predicted: (0..nframe).map(|t| predicted[(j, t)]).collect(),
        })
        .collect();
    let t_analysis = t0.elapsed().as_secs_f64();

    Ok(NetworkStudy {
        model: ica.model.clone(),
        ninput: nin,
        ngroup: trained.ngroup(),
        nwire,
        nconnection: trained.network.connectivity().nnz(),
        nparam: trained.network.nparam(),
        train_block: (start, end),
        train_report,
        train_errors,
        test_errors,
        paper_errors: (PAPER_MAX_ERROR, PAPER_MEAN_ERROR),
        sign_tables,
        sign_tables_missing,
        sign_checks,
        sign_summary,
        functional_groups_found: !groups.is_empty(),
        traces,
        trained,
        timings: NetworkTimings {
            train: t_train,
            analysis: t_analysis,
        },
    })
}

/// Writes the network figures and tables into `dir` and returns the report section.
///
/// Files: `network_loss.{svg,png}`, `network_trace_<wire>.{svg,png}`, `network_signs.csv`,
/// `network_sign_checks.csv`.
///
/// # Errors
/// [`StudyError::Report`] naming the file.
pub fn write_network_report(study: &NetworkStudy, dir: &Path) -> Result<HtmlSection> {
    let mut sec = HtmlSection::new(
        "study-b-network",
        "Study B — the three-layer neuromuscular network (paper step 5, Tables II–VI)",
    );
    let (s, e) = study.train_block;
    sec.paragraph(&format!(
        "{} ICA signals → {} ramus groups (fully connected) → {} wires through {} anatomical connections; {} parameters. Trained on frames {s}..{e} ({} frames), {} epochs ({} loss evaluations, stopped: {:?}), tested on the other {} frames. The ICA that gives the input signals saw all frames; only the network's training is restricted to the block.",
        study.ninput,
        study.ngroup,
        study.nwire,
        study.nconnection,
        study.nparam,
        e - s,
        study.train_report.epochs,
        study.train_report.evaluations,
        study.train_report.status,
        study.test_errors.frames,
    ));
    let row = |name: &str, r: &NetworkErrors| {
        vec![
            name.to_string(),
            r.frames.to_string(),
            pct(r.max_relative),
            pct(r.mean_relative),
            pct(r.max_peak_error),
            pct(r.mean_peak_error),
            format!("{:.2}", r.rms_newtons),
            r.worst_wire.clone(),
        ]
    };
    sec.raw(html_table(
        &[
            "set",
            "frames",
            "max error",
            "average error",
            "max peak error",
            "mean peak error",
            "RMS (N)",
            "worst wire",
        ],
        &[
            row("training block", &study.train_errors),
            row("held-out frames", &study.test_errors),
            vec![
                "paper (training walk)".into(),
                "338".into(),
                pct(study.paper_errors.0),
                pct(study.paper_errors.1),
                "—".into(),
                "—".into(),
                "—".into(),
                "—".into(),
            ],
        ],
    ));
    sec.paragraph(
        "Error of a wire: RMS error over the set's frames / peak |tension| of the wire over the whole trial; maximum and average over wires (the paper does not give its formula in the text available to us). Peak error: largest |error| / peak |tension|.",
    );
    let mut loss = LinePlot::new("Training loss", "epoch", "log10 loss");
    loss.series.push(Series::line(
        "loss",
        (0..study.train_report.loss_history.len())
            .map(|i| i as f64)
            .collect(),
        study
            .train_report
            .loss_history
            .iter()
            .map(|l| l.max(1e-300).log10())
            .collect(),
    ));
    let lsvg = loss.write(dir, "network_loss")?;
    sec.figure(&lsvg, "Training loss per epoch");
    for tr in &study.traces {
        let mut p = LinePlot::new(
            format!("{}: measured and network tension", tr.wire),
            "frame",
            "tension (N)",
        );
        let xs: Vec<f64> = (0..tr.measured.len()).map(|i| i as f64).collect();
        p.series
            .push(Series::line("measured", xs.clone(), tr.measured.clone()));
        p.series
            .push(Series::line("network", xs, tr.predicted.clone()).with_stroke(Stroke::Dashed));
        let top = tr
            .measured
            .iter()
            .chain(&tr.predicted)
            .fold(0.0_f64, |m, v| m.max(*v));
        p.series.push(
            Series::line(
                "training block",
                vec![s as f64, s as f64, e as f64 - 1.0, e as f64 - 1.0],
                vec![0.0, top, top, 0.0],
            )
            .with_stroke(Stroke::Dashed),
        );
        let stem: String = tr
            .wire
            .chars()
            .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
            .collect();
        let svg = p.write(dir, &format!("network_trace_{stem}"))?;
        sec.figure(&svg, &format!("Tension of {} over all frames", tr.wire));
    }
    // sign tables
    sec.heading("Weight signs of the rami groups (paper Tables II–VI)");
    let mut csv = String::from("ramus,group,wire,weight_N,sign,functions\n");
    for t in &study.sign_tables {
        let rows: Vec<Vec<String>> = t
            .entries
            .iter()
            .map(|en| {
                let _ = writeln!(
                    csv,
                    "{},{},{},{:.6e},{},{}",
                    t.ramus,
                    t.group_name,
                    en.wire,
                    en.weight,
                    en.sign,
                    en.functions.join(";")
                );
                vec![
                    en.wire.clone(),
                    format!("{:.3}", en.weight),
                    match en.sign {
                        1 => "+".into(),
                        -1 => "−".into(),
                        _ => "0".into(),
                    },
                    en.functions.join(", "),
                ]
            })
            .collect();
        sec.raw(format!(
            "<p><b>{}</b> (group {}: {})</p>\n",
            escape(&t.ramus),
            t.group,
            escape(&t.group_name)
        ));
        sec.raw(html_table(
            &["wire", "weight (N per unit)", "sign", "functional groups"],
            &rows,
        ));
    }
    crate::report::write_file(&dir.join("network_signs.csv"), csv)?;
    if !study.sign_tables_missing.is_empty() {
        sec.paragraph(&format!(
            "Rami without a table (they reach no wire of this model): {}.",
            list_or_none(&study.sign_tables_missing)
        ));
    }
    // checks
    let sm = &study.sign_summary;
    let mut ccsv = String::from(
        "group,agonist_group,antagonist_group,agonists,antagonists,agonist_sign,agonists_same_sign,antagonists_opposite_sign,holds,chance\n",
    );
    for c in &study.sign_checks {
        let _ = writeln!(
            ccsv,
            "{},{},{},{},{},{},{:.4},{:.4},{},{:.4}",
            c.group_name,
            c.agonist_group,
            c.antagonist_group,
            c.agonists.join(";"),
            c.antagonists.join(";"),
            c.agreement.agonist_sign,
            c.agreement.agonists_same_sign,
            c.agreement.antagonists_opposite_sign,
            c.holds,
            c.chance
        );
    }
    crate::report::write_file(&dir.join("network_sign_checks.csv"), ccsv)?;
    sec.heading("Agonist/antagonist sign pattern");
    if study.functional_groups_found {
        sec.paragraph(&format!(
            "For every ramus group and every antagonist pair of the model's functional groups on one side ({}), the wires it reaches in each: the paper's pattern (agonists share a sign, antagonists take the other) holds in {} of {} checks (random independent signs would give {:.1}); in {} of the {} checks with antagonists reached. On average {} of a check's agonists share the agonists' sign and {} of its antagonists have the opposite sign. The absolute sign of a group is arbitrary (the middle activation can flip with it), so only the pattern within a group is meaningful; our tensions are positive pulls, the paper's negative. Details: network_sign_checks.csv.",
            ANTAGONIST_PAIRS
                .iter()
                .map(|(a, b)| format!("{a}/{b}"))
                .collect::<Vec<_>>()
                .join(", "),
            sm.holds,
            sm.checks,
            sm.expected_by_chance,
            sm.with_antagonists_hold,
            sm.with_antagonists,
            pct(sm.mean_agonists_same_sign),
            pct(sm.mean_antagonists_opposite_sign),
        ));
    } else {
        sec.paragraph(
            "The model has no functional groups naming its wires: the agonist/antagonist pattern was not checked.",
        );
    }
    sec.paragraph(&format!(
        "Timings (s): training {:.3}, evaluation and analysis {:.3}.",
        study.timings.train, study.timings.analysis
    ));
    Ok(sec)
}

/// Writes both study-B sections (ICA then network) into `dir` and returns them as one section.
///
/// # Errors
/// As [`super::ica::write_ica_report`] and [`write_network_report`].
pub fn write_report(ica: &IcaStudy, network: &NetworkStudy, dir: &Path) -> Result<HtmlSection> {
    let mut sec = super::ica::write_ica_report(ica, dir)?;
    let net = write_network_report(network, dir)?;
    sec.id = "study-b-ica-network".into();
    sec.title = "Study B — ICA and the neuromuscular network".into();
    sec.raw(format!("<h3>{}</h3>\n", escape(&net.title)));
    sec.blocks.extend(net.blocks);
    Ok(sec)
}
