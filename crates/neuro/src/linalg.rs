//! Small shared helpers: serde for faer matrices, input validation, seeded Gaussian draws.

use faer::{Mat, MatRef};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::error::{NeuroError, Result};

/// Serde for `faer::Mat<f64>` as `{ nrows, ncols, data }` with `data` column-major.
pub(crate) mod serde_mat {
    use faer::Mat;
    use serde::{Deserialize, Deserializer, Serialize, Serializer, de::Error};

    #[derive(Serialize, Deserialize)]
    struct Repr {
        nrows: usize,
        ncols: usize,
        data: Vec<f64>,
    }

    pub(crate) fn serialize<S: Serializer>(m: &Mat<f64>, s: S) -> Result<S::Ok, S::Error> {
        let mut data = Vec::with_capacity(m.nrows() * m.ncols());
        for j in 0..m.ncols() {
            data.extend_from_slice(m.col_as_slice(j));
        }
        Repr {
            nrows: m.nrows(),
            ncols: m.ncols(),
            data,
        }
        .serialize(s)
    }

    pub(crate) fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Mat<f64>, D::Error> {
        let r = Repr::deserialize(d)?;
        if r.data.len() != r.nrows * r.ncols {
            return Err(D::Error::custom(format!(
                "matrix {}×{} needs {} entries, found {}",
                r.nrows,
                r.ncols,
                r.nrows * r.ncols,
                r.data.len()
            )));
        }
        Ok(Mat::from_fn(r.nrows, r.ncols, |i, j| {
            r.data[i + j * r.nrows]
        }))
    }
}

/// Checks that every entry of `m` is finite; the error names the row ("channel") and column.
pub(crate) fn check_finite(what: &'static str, m: MatRef<'_, f64>) -> Result<()> {
    for j in 0..m.ncols() {
        for i in 0..m.nrows() {
            let value = m[(i, j)];
            if !value.is_finite() {
                return Err(NeuroError::NonFinite {
                    what,
                    channel: i,
                    frame: j,
                    value,
                });
            }
        }
    }
    Ok(())
}

/// Checks the shape of `m`.
pub(crate) fn check_shape(
    what: &'static str,
    m: MatRef<'_, f64>,
    expected_rows: usize,
    expected_cols: usize,
) -> Result<()> {
    if m.nrows() != expected_rows || m.ncols() != expected_cols {
        return Err(NeuroError::ShapeMismatch {
            what,
            expected_rows,
            expected_cols,
            found_rows: m.nrows(),
            found_cols: m.ncols(),
        });
    }
    Ok(())
}

/// A `rows × cols` matrix of independent standard normal draws (ChaCha8, Box–Muller), filled
/// column by column; identical for a given seed on every platform.
pub fn gaussian_matrix(rows: usize, cols: usize, seed: u64) -> Mat<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut m = Mat::zeros(rows, cols);
    let mut spare: Option<f64> = None;
    for j in 0..cols {
        for i in 0..rows {
            m[(i, j)] = match spare.take() {
                Some(z) => z,
                None => {
                    // u1 in (0, 1] so the logarithm is finite
                    let u1: f64 = 1.0 - rng.random::<f64>();
                    let u2: f64 = rng.random::<f64>();
                    let r = (-2.0 * u1.ln()).sqrt();
                    let (s, c) = (std::f64::consts::TAU * u2).sin_cos();
                    spare = Some(r * s);
                    r * c
                }
            };
        }
    }
    m
}
