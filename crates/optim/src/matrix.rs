//! A validated sparse matrix in compressed-column (CSC) form, the input type for moment-arm
//! matrices and other per-frame maps.

use serde::{Deserialize, Serialize};

use crate::error::{FrameTag, OptimError, Result};

/// A sparse `nrows × ncols` matrix in CSC form: column `j` holds the entries
/// `rowval[colptr[j]..colptr[j+1]]` (strictly increasing rows) with values `nzval[..]`.
///
/// # Example
/// ```
/// use optim::SparseMatrix;
/// // [[1, 0], [2, 3]]
/// let m = SparseMatrix::from_dense_row_major(2, 2, &[1.0, 0.0, 2.0, 3.0])?;
/// assert_eq!(m.colptr, vec![0, 2, 3]);
/// let mut y = [0.0; 2];
/// m.mul_vec(&[1.0, 1.0], &mut y);
/// assert_eq!(y, [1.0, 5.0]);
/// # Ok::<(), optim::OptimError>(())
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SparseMatrix {
    /// Number of rows.
    pub nrows: usize,
    /// Number of columns.
    pub ncols: usize,
    /// Column pointers, length `ncols + 1`, non-decreasing, `colptr[0] = 0`.
    pub colptr: Vec<usize>,
    /// Row index of each stored entry, strictly increasing within a column.
    pub rowval: Vec<usize>,
    /// Value of each stored entry (finite).
    pub nzval: Vec<f64>,
}

impl SparseMatrix {
    /// Builds from a dense row-major array, dropping exact zeros.
    ///
    /// # Errors
    /// [`OptimError::Dimension`] if `data.len() != nrows·ncols`; [`OptimError::NonFinite`]
    /// (row = flat index) for NaN/∞.
    pub fn from_dense_row_major(nrows: usize, ncols: usize, data: &[f64]) -> Result<Self> {
        crate::error::check_len("dense matrix", data.len(), nrows * ncols)?;
        crate::error::check_finite("dense matrix", data)?;
        let mut colptr = Vec::with_capacity(ncols + 1);
        let mut rowval = Vec::new();
        let mut nzval = Vec::new();
        colptr.push(0);
        for j in 0..ncols {
            for i in 0..nrows {
                let v = data[i * ncols + j];
                if v != 0.0 {
                    rowval.push(i);
                    nzval.push(v);
                }
            }
            colptr.push(rowval.len());
        }
        Ok(Self {
            nrows,
            ncols,
            colptr,
            rowval,
            nzval,
        })
    }

    /// Builds from `(row, col, value)` triplets in any order; duplicates are summed.
    ///
    /// # Errors
    /// [`OptimError::Index`] for an index out of range, [`OptimError::NonFinite`].
    pub fn from_triplets(
        nrows: usize,
        ncols: usize,
        triplets: &[(usize, usize, f64)],
    ) -> Result<Self> {
        for (k, &(i, j, v)) in triplets.iter().enumerate() {
            if i >= nrows {
                return Err(OptimError::Index {
                    frame: FrameTag(None),
                    what: "triplet row".into(),
                    row: k,
                    index: i,
                    len: nrows,
                });
            }
            if j >= ncols {
                return Err(OptimError::Index {
                    frame: FrameTag(None),
                    what: "triplet column".into(),
                    row: k,
                    index: j,
                    len: ncols,
                });
            }
            if !v.is_finite() {
                return Err(OptimError::NonFinite {
                    frame: FrameTag(None),
                    what: "triplet value".into(),
                    row: k,
                    value: v,
                });
            }
        }
        let mut order: Vec<usize> = (0..triplets.len()).collect();
        order.sort_by_key(|&k| (triplets[k].1, triplets[k].0));
        let mut colptr = vec![0; ncols + 1];
        let mut rowval: Vec<usize> = Vec::with_capacity(triplets.len());
        let mut nzval: Vec<f64> = Vec::with_capacity(triplets.len());
        let mut last: Option<(usize, usize)> = None;
        for &k in &order {
            let (i, j, v) = triplets[k];
            if last == Some((i, j)) {
                if let Some(x) = nzval.last_mut() {
                    *x += v;
                }
            } else {
                rowval.push(i);
                nzval.push(v);
                colptr[j + 1] += 1;
                last = Some((i, j));
            }
        }
        for j in 0..ncols {
            colptr[j + 1] += colptr[j];
        }
        Ok(Self {
            nrows,
            ncols,
            colptr,
            rowval,
            nzval,
        })
    }

    /// Checks the CSC invariants and that every value is finite; `what` names the input in
    /// the error.
    ///
    /// # Errors
    /// [`OptimError::Dimension`] for a wrong shape or `colptr`, [`OptimError::Index`] for a row
    /// index out of range or not increasing within its column (`row` = column index),
    /// [`OptimError::NonFinite`] (`row` = the entry's row).
    pub fn validate(&self, what: &str, nrows: usize, ncols: usize) -> Result<()> {
        crate::error::check_len(&format!("{what} rows"), self.nrows, nrows)?;
        crate::error::check_len(&format!("{what} columns"), self.ncols, ncols)?;
        crate::error::check_len(&format!("{what} colptr"), self.colptr.len(), ncols + 1)?;
        let nnz = self.rowval.len();
        crate::error::check_len(&format!("{what} nzval"), self.nzval.len(), nnz)?;
        if self.colptr[0] != 0
            || self.colptr[ncols] != nnz
            || self.colptr.windows(2).any(|w| w[0] > w[1])
        {
            return Err(OptimError::Dimension {
                frame: FrameTag(None),
                what: format!("{what} colptr (last entry; must be non-decreasing from 0)"),
                expected: nnz,
                got: self.colptr[ncols],
            });
        }
        for j in 0..ncols {
            let mut prev: Option<usize> = None;
            for k in self.colptr[j]..self.colptr[j + 1] {
                let i = self.rowval[k];
                if i >= nrows || prev.is_some_and(|p| p >= i) {
                    return Err(OptimError::Index {
                        frame: FrameTag(None),
                        what: format!("{what} row index in column"),
                        row: j,
                        index: i,
                        len: nrows,
                    });
                }
                prev = Some(i);
                let v = self.nzval[k];
                if !v.is_finite() {
                    return Err(OptimError::NonFinite {
                        frame: FrameTag(None),
                        what: format!("{what} (column {j})"),
                        row: i,
                        value: v,
                    });
                }
            }
        }
        Ok(())
    }

    /// Entries of column `j` as `(row, value)` (none if `j` is out of range or the matrix is
    /// malformed).
    pub fn column(&self, j: usize) -> impl Iterator<Item = (usize, f64)> + '_ {
        let (a, b) = match (self.colptr.get(j), self.colptr.get(j + 1)) {
            (Some(&a), Some(&b)) if a <= b => (a, b),
            _ => (0, 0),
        };
        let rows = self.rowval.get(a..b).unwrap_or(&[]);
        let vals = self.nzval.get(a..b).unwrap_or(&[]);
        rows.iter().copied().zip(vals.iter().copied())
    }

    /// `y = M x` (`x`: length `ncols`, `y`: length `nrows`; entries beyond either length are
    /// ignored).
    pub fn mul_vec(&self, x: &[f64], y: &mut [f64]) {
        y.iter_mut().for_each(|v| *v = 0.0);
        for (j, &xj) in x.iter().enumerate().take(self.ncols) {
            for (i, v) in self.column(j) {
                if let Some(yi) = y.get_mut(i) {
                    *yi += v * xj;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn triplets_equal_dense() {
        let d = SparseMatrix::from_dense_row_major(2, 3, &[1.0, 0.0, 2.0, 0.0, 3.0, 4.0]).unwrap();
        let t = SparseMatrix::from_triplets(
            2,
            3,
            &[
                (1, 2, 4.0),
                (0, 0, 1.0),
                (0, 2, 1.5),
                (1, 1, 3.0),
                (0, 2, 0.5),
            ],
        )
        .unwrap();
        assert_eq!(d, t);
        d.validate("m", 2, 3).unwrap();
    }

    #[test]
    fn validate_names_problem() {
        let mut m = SparseMatrix::from_dense_row_major(2, 2, &[1.0, 0.0, 2.0, 3.0]).unwrap();
        assert!(matches!(
            m.validate("J", 3, 2),
            Err(OptimError::Dimension { .. })
        ));
        m.nzval[1] = f64::NAN;
        let e = m.validate("J", 2, 2).unwrap_err();
        assert!(matches!(e, OptimError::NonFinite { row: 1, .. }), "{e}");
        m.nzval[1] = 1.0;
        m.rowval[1] = 0;
        assert!(matches!(
            m.validate("J", 2, 2),
            Err(OptimError::Index { row: 0, .. })
        ));
    }
}
