//! The ramus × wire connectivity matrix `C` (1 where a spinal ramus innervates a wire),
//! stored sparse in both orientations.

use serde::{Deserialize, Serialize};

use crate::error::{NeuroError, Result};

/// Sparse ramus × wire connectivity. Entries are numbered in wire-major order (by wire, then
/// by ramus); this numbering is the order of the network's middle→output weights.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(try_from = "ConnectivityRepr", into = "ConnectivityRepr")]
pub struct Connectivity {
    nramus: usize,
    nwire: usize,
    /// Entries of wire j are `wire_ptr[j]..wire_ptr[j + 1]`, length nwire + 1.
    wire_ptr: Vec<usize>,
    /// Ramus of each entry, length nnz.
    entry_ramus: Vec<usize>,
    /// Wire of each entry, length nnz.
    entry_wire: Vec<usize>,
    /// Entries of ramus i are `ramus_entries[ramus_ptr[i]..ramus_ptr[i + 1]]`, length nramus + 1.
    ramus_ptr: Vec<usize>,
    /// Entry numbers grouped by ramus, length nnz.
    ramus_entries: Vec<usize>,
}

#[derive(Serialize, Deserialize)]
struct ConnectivityRepr {
    nramus: usize,
    nwire: usize,
    /// (ramus, wire) pairs.
    pairs: Vec<(usize, usize)>,
}

impl From<Connectivity> for ConnectivityRepr {
    fn from(c: Connectivity) -> Self {
        let pairs = c.pairs().collect();
        Self {
            nramus: c.nramus,
            nwire: c.nwire,
            pairs,
        }
    }
}

impl TryFrom<ConnectivityRepr> for Connectivity {
    type Error = NeuroError;
    fn try_from(r: ConnectivityRepr) -> Result<Self> {
        Connectivity::from_pairs(r.nramus, r.nwire, &r.pairs)
    }
}

impl Connectivity {
    /// Builds `C` from (ramus, wire) pairs; duplicates are merged.
    ///
    /// ```
    /// let c = neuro::Connectivity::from_pairs(2, 3, &[(0, 0), (1, 2), (0, 1), (1, 1)]).unwrap();
    /// assert_eq!(c.nnz(), 4);
    /// assert_eq!(c.wire_rami(1), &[0, 1]);
    /// assert!(!c.is_connected(0, 2));
    /// ```
    ///
    /// # Errors
    /// [`NeuroError::IndexOutOfRange`] for a ramus ≥ `nramus` or wire ≥ `nwire`.
    pub fn from_pairs(nramus: usize, nwire: usize, pairs: &[(usize, usize)]) -> Result<Self> {
        for &(r, w) in pairs {
            if r >= nramus {
                return Err(NeuroError::IndexOutOfRange {
                    what: "ramus",
                    index: r,
                    len: nramus,
                });
            }
            if w >= nwire {
                return Err(NeuroError::IndexOutOfRange {
                    what: "wire",
                    index: w,
                    len: nwire,
                });
            }
        }
        let mut sorted: Vec<(usize, usize)> = pairs.iter().map(|&(r, w)| (w, r)).collect();
        sorted.sort_unstable();
        sorted.dedup();
        let mut wire_ptr = vec![0; nwire + 1];
        for &(w, _) in &sorted {
            wire_ptr[w + 1] += 1;
        }
        for j in 0..nwire {
            wire_ptr[j + 1] += wire_ptr[j];
        }
        let entry_ramus: Vec<usize> = sorted.iter().map(|&(_, r)| r).collect();
        let entry_wire: Vec<usize> = sorted.iter().map(|&(w, _)| w).collect();
        let mut ramus_ptr = vec![0; nramus + 1];
        for &r in &entry_ramus {
            ramus_ptr[r + 1] += 1;
        }
        for i in 0..nramus {
            ramus_ptr[i + 1] += ramus_ptr[i];
        }
        let mut fill = ramus_ptr.clone();
        let mut ramus_entries = vec![0; entry_ramus.len()];
        for (e, &r) in entry_ramus.iter().enumerate() {
            ramus_entries[fill[r]] = e;
            fill[r] += 1;
        }
        Ok(Self {
            nramus,
            nwire,
            wire_ptr,
            entry_ramus,
            entry_wire,
            ramus_ptr,
            ramus_entries,
        })
    }

    /// Builds `C` from a dense nramus × nwire 0/1 matrix (any non-zero entry is a connection).
    ///
    /// # Errors
    /// [`NeuroError::NonFinite`] for NaN or infinite entries.
    pub fn from_dense(c: faer::MatRef<'_, f64>) -> Result<Self> {
        crate::linalg::check_finite("connectivity", c)?;
        let mut pairs = Vec::new();
        for w in 0..c.ncols() {
            for r in 0..c.nrows() {
                if c[(r, w)] != 0.0 {
                    pairs.push((r, w));
                }
            }
        }
        Self::from_pairs(c.nrows(), c.ncols(), &pairs)
    }

    /// Number of rami (rows of `C`, middle neurons).
    pub fn nramus(&self) -> usize {
        self.nramus
    }

    /// Number of wires (columns of `C`, output neurons).
    pub fn nwire(&self) -> usize {
        self.nwire
    }

    /// Number of connections.
    pub fn nnz(&self) -> usize {
        self.entry_ramus.len()
    }

    /// Rami innervating wire `wire`, ascending. Panics-free: an out-of-range wire gives `&[]`.
    pub fn wire_rami(&self, wire: usize) -> &[usize] {
        if wire >= self.nwire {
            return &[];
        }
        &self.entry_ramus[self.wire_ptr[wire]..self.wire_ptr[wire + 1]]
    }

    /// Entry numbers (weight indices) of wire `wire`, as a range.
    pub fn wire_entries(&self, wire: usize) -> std::ops::Range<usize> {
        if wire >= self.nwire {
            return 0..0;
        }
        self.wire_ptr[wire]..self.wire_ptr[wire + 1]
    }

    /// Entry numbers of the connections of ramus `ramus`, in wire order.
    pub fn ramus_entries(&self, ramus: usize) -> &[usize] {
        if ramus >= self.nramus {
            return &[];
        }
        &self.ramus_entries[self.ramus_ptr[ramus]..self.ramus_ptr[ramus + 1]]
    }

    /// Ramus of entry `e`.
    pub fn entry_ramus(&self, e: usize) -> usize {
        self.entry_ramus[e]
    }

    /// Wire of entry `e`.
    pub fn entry_wire(&self, e: usize) -> usize {
        self.entry_wire[e]
    }

    /// Entry number of the connection (ramus, wire), if it exists.
    pub fn entry(&self, ramus: usize, wire: usize) -> Option<usize> {
        let range = self.wire_entries(wire);
        let start = range.start;
        self.entry_ramus[range]
            .binary_search(&ramus)
            .ok()
            .map(|k| start + k)
    }

    /// Whether ramus `ramus` innervates wire `wire`.
    pub fn is_connected(&self, ramus: usize, wire: usize) -> bool {
        self.entry(ramus, wire).is_some()
    }

    /// All (ramus, wire) pairs in entry order.
    pub fn pairs(&self) -> impl Iterator<Item = (usize, usize)> + '_ {
        self.entry_ramus
            .iter()
            .zip(&self.entry_wire)
            .map(|(&r, &w)| (r, w))
    }

    /// `wire_ptr` (length nwire + 1), for kernels.
    pub(crate) fn wire_ptr(&self) -> &[usize] {
        &self.wire_ptr
    }
}
