//! Anatomical reading of the results: `P = C · W_ICA` and its row peaks (which ICA component
//! each spinal ramus maps to), and per-ramus tables of the signs of the trained middle→output
//! weights (agonists on one nerve share a sign, antagonists take the opposite one).

use faer::{Mat, MatRef};
use serde::{Deserialize, Serialize};

use crate::connectivity::Connectivity;
use crate::error::{NeuroError, Result};
use crate::linalg::{check_finite, check_shape};
use crate::network::MaskedNetwork;

/// `P = C · W_ICA` (n_rami × k) for the connectivity `C` (n_rami × n_wires) and the ICA mixing
/// `W_ICA` (n_wires × k): row i sums the mixing rows of the wires that ramus i innervates.
///
/// # Errors
/// [`NeuroError::ShapeMismatch`] if `mixing` does not have one row per wire,
/// [`NeuroError::NonFinite`].
pub fn innervation_projection(
    connectivity: &Connectivity,
    mixing: MatRef<'_, f64>,
) -> Result<Mat<f64>> {
    check_shape(
        "mixing (wires × components)",
        mixing,
        connectivity.nwire(),
        mixing.ncols(),
    )?;
    check_finite("mixing", mixing)?;
    let mut p = Mat::zeros(connectivity.nramus(), mixing.ncols());
    for (r, w) in connectivity.pairs() {
        for c in 0..mixing.ncols() {
            p[(r, c)] += mixing[(w, c)];
        }
    }
    Ok(p)
}

/// The outstanding entry of one row of `P`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RowPeak {
    /// Row (ramus).
    pub row: usize,
    /// Column (ICA component) of the largest |entry|.
    pub column: usize,
    /// That entry (signed).
    pub value: f64,
    /// Largest |entry| over the second largest (∞ if the rest are zero, 0 for a zero row):
    /// a large ratio means a one-to-one ramus–component map.
    pub prominence: f64,
}

/// Peak of every row of `p` by absolute value.
pub fn row_peaks(p: MatRef<'_, f64>) -> Vec<RowPeak> {
    (0..p.nrows())
        .map(|i| {
            let (mut best, mut second, mut col) = (0.0_f64, 0.0_f64, 0);
            for j in 0..p.ncols() {
                let a = p[(i, j)].abs();
                if a > best {
                    second = best;
                    best = a;
                    col = j;
                } else if a > second {
                    second = a;
                }
            }
            let prominence = if best == 0.0 {
                0.0
            } else if second == 0.0 {
                f64::INFINITY
            } else {
                best / second
            };
            let value = if p.ncols() > 0 { p[(i, col)] } else { 0.0 };
            RowPeak {
                row: i,
                column: col,
                value,
                prominence,
            }
        })
        .collect()
}

/// One trained middle→output weight.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct WireWeight {
    /// Wire (output neuron).
    pub wire: usize,
    /// Weight from the ramus to the wire.
    pub weight: f64,
}

/// The weights from ramus `ramus` to each wire it innervates, in wire order (the paper's
/// per-ramus tables for L2, L3, L5, S1).
///
/// # Errors
/// [`NeuroError::IndexOutOfRange`] for a ramus ≥ n_mid.
pub fn ramus_weights(network: &MaskedNetwork, ramus: usize) -> Result<Vec<WireWeight>> {
    let conn = network.connectivity();
    if ramus >= conn.nramus() {
        return Err(NeuroError::IndexOutOfRange {
            what: "ramus",
            index: ramus,
            len: conn.nramus(),
        });
    }
    let w = network.output_weights();
    Ok(conn
        .ramus_entries(ramus)
        .iter()
        .map(|&e| WireWeight {
            wire: conn.entry_wire(e),
            weight: w[e],
        })
        .collect())
}

/// Sign pattern of one ramus over an agonist group and its antagonists.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SignAgreement {
    /// Sign of the summed agonist weights (+1, −1, or 0).
    pub agonist_sign: f64,
    /// Fraction of agonists whose weight has `agonist_sign`.
    pub agonists_same_sign: f64,
    /// Fraction of antagonists whose weight has the opposite sign (1 if there are none).
    pub antagonists_opposite_sign: f64,
}

/// Checks the paper's reading of the weights of ramus `ramus`: `agonists` (wires acting
/// together) should share one sign and `antagonists` take the other.
///
/// # Errors
/// [`NeuroError::IndexOutOfRange`], [`NeuroError::NotConnected`] for a wire the ramus does not
/// reach, [`NeuroError::InvalidSetting`] for an empty agonist list.
pub fn sign_agreement(
    network: &MaskedNetwork,
    ramus: usize,
    agonists: &[usize],
    antagonists: &[usize],
) -> Result<SignAgreement> {
    let n_mid = network.nhidden();
    if ramus >= n_mid {
        return Err(NeuroError::IndexOutOfRange {
            what: "ramus",
            index: ramus,
            len: n_mid,
        });
    }
    if agonists.is_empty() {
        return Err(NeuroError::InvalidSetting {
            name: "agonists",
            value: "[]".into(),
            reason: "need ≥ 1 wire",
        });
    }
    let weight = |wire: usize| -> Result<f64> {
        if wire >= network.noutput() {
            return Err(NeuroError::IndexOutOfRange {
                what: "wire",
                index: wire,
                len: network.noutput(),
            });
        }
        network
            .output_weight(ramus, wire)
            .ok_or(NeuroError::NotConnected { ramus, wire })
    };
    let ag: Vec<f64> = agonists.iter().map(|&w| weight(w)).collect::<Result<_>>()?;
    let an: Vec<f64> = antagonists
        .iter()
        .map(|&w| weight(w))
        .collect::<Result<_>>()?;
    let total: f64 = ag.iter().sum();
    let sign = if total > 0.0 {
        1.0
    } else if total < 0.0 {
        -1.0
    } else {
        0.0
    };
    let same = ag.iter().filter(|&&w| w * sign > 0.0).count() as f64 / ag.len() as f64;
    let opposite = if an.is_empty() {
        1.0
    } else {
        an.iter().filter(|&&w| w * sign < 0.0).count() as f64 / an.len() as f64
    };
    Ok(SignAgreement {
        agonist_sign: sign,
        agonists_same_sign: same,
        antagonists_opposite_sign: opposite,
    })
}
