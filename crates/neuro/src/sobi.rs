//! Second-order blind identification of temporally correlated sources: AMUSE (one lag,
//! Tong et al. 1991) and SOBI (joint diagonalisation of several lags, Belouchrani et al. 1997).
//!
//! After whitening, the symmetrised lagged covariances `C_τ = ½(R_τ + R_τᵀ)`,
//! `R_τ = Σ_t z_t z_{t+τ}ᵀ/(n − τ)`, of independent sources are diagonal in the source basis.
//! AMUSE takes the eigenvectors of one `C_τ`; SOBI finds the rotation that makes all `C_τ` as
//! diagonal as possible by Jacobi sweeps (Cardoso & Souloumiac 1996). Unlike FastICA this uses
//! the time structure, not non-Gaussianity, so it suits smooth signals like muscle tensions.

use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, MatRef, Side, get_global_parallelism};
use serde::{Deserialize, Serialize};

use crate::error::{NeuroError, Result};
use crate::fastica::{FastIcaSettings, IcaDecomposition, IcaRotation, IcaWarning, whiten_for};
use crate::whitening::WhiteningSettings;

/// Settings of [`amuse`] and [`sobi`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SecondOrderSettings {
    /// Number of components; `None` keeps the numerical rank. Default `None`.
    pub n_components: Option<usize>,
    /// Time lags in frames, each in 1..n. AMUSE uses the first only. Default `1..=10`.
    pub lags: Vec<usize>,
    /// Jacobi sweep limit of SOBI. Default 100.
    pub max_sweeps: usize,
    /// A sweep whose rotations all have |sin θ| below this ends SOBI. Default 1e-10.
    pub tol: f64,
    /// Whitening settings.
    pub whitening: WhiteningSettings,
}

impl Default for SecondOrderSettings {
    fn default() -> Self {
        Self {
            n_components: None,
            lags: (1..=10).collect(),
            max_sweeps: 100,
            tol: 1e-10,
            whitening: WhiteningSettings::default(),
        }
    }
}

fn validate(settings: &SecondOrderSettings, frames: usize) -> Result<()> {
    if settings.lags.is_empty() {
        return Err(NeuroError::InvalidSetting {
            name: "lags",
            value: "[]".into(),
            reason: "need ≥ 1 lag",
        });
    }
    if let Some(&bad) = settings.lags.iter().find(|&&l| l == 0 || l + 1 >= frames) {
        return Err(NeuroError::InvalidSetting {
            name: "lags",
            value: bad.to_string(),
            reason: "each lag must be in 1..frames−1",
        });
    }
    if !(settings.tol > 0.0 && settings.tol.is_finite()) {
        return Err(NeuroError::InvalidSetting {
            name: "tol",
            value: settings.tol.to_string(),
            reason: "must be finite and > 0",
        });
    }
    Ok(())
}

/// Symmetrised lagged covariance `C_τ` of whitened signals `z` (k × n).
fn lagged_covariance(z: MatRef<'_, f64>, lag: usize) -> Mat<f64> {
    let (k, n) = (z.nrows(), z.ncols());
    let m = n - lag;
    let mut r = Mat::zeros(k, k);
    matmul(
        r.as_mut(),
        Accum::Replace,
        z.subcols(0, m),
        z.subcols(lag, m).transpose(),
        1.0 / m as f64,
        get_global_parallelism(),
    );
    Mat::from_fn(k, k, |i, j| 0.5 * (r[(i, j)] + r[(j, i)]))
}

fn whiten_second_order(
    data: MatRef<'_, f64>,
    settings: &SecondOrderSettings,
) -> Result<(crate::whitening::Whitening, Mat<f64>)> {
    let ica = FastIcaSettings {
        n_components: settings.n_components,
        whitening: settings.whitening,
        ..Default::default()
    };
    ica.validate()?;
    crate::whitening::validate_data(data, settings.whitening.constant_channels)?;
    validate(settings, data.ncols())?;
    whiten_for(data, &ica)
}

/// AMUSE: eigenvectors of the lagged covariance at `settings.lags[0]`, components ordered by
/// decreasing eigenvalue (autocorrelation at that lag).
///
/// # Errors
/// Invalid lags, and the errors of [`crate::whiten`].
pub fn amuse(data: MatRef<'_, f64>, settings: &SecondOrderSettings) -> Result<IcaDecomposition> {
    let (whitening, z) = whiten_second_order(data, settings)?;
    let c = lagged_covariance(z.as_ref(), settings.lags[0]);
    let k = c.nrows();
    let evd = c
        .self_adjoint_eigen(Side::Lower)
        .map_err(|_| NeuroError::Decomposition {
            what: "lagged covariance eigendecomposition",
        })?;
    let rotation = Mat::from_fn(k, k, |r, col| evd.U()[(col, k - 1 - r)]);
    let rot = IcaRotation {
        rotation,
        iterations: vec![1],
        converged: true,
        warnings: Vec::new(),
    };
    Ok(IcaDecomposition::assemble(whitening, z.as_ref(), rot))
}

/// SOBI: joint approximate diagonalisation of the lagged covariances at `settings.lags`.
///
/// # Errors
/// Invalid lags or tolerance, and the errors of [`crate::whiten`].
pub fn sobi(data: MatRef<'_, f64>, settings: &SecondOrderSettings) -> Result<IcaDecomposition> {
    let (whitening, z) = whiten_second_order(data, settings)?;
    let mut cs: Vec<Mat<f64>> = settings
        .lags
        .iter()
        .map(|&l| lagged_covariance(z.as_ref(), l))
        .collect();
    let k = z.nrows();
    let mut v = Mat::<f64>::identity(k, k);
    let mut sweeps = 0;
    let mut converged = false;
    let mut largest_sin = 0.0_f64;
    while sweeps < settings.max_sweeps {
        sweeps += 1;
        let mut rotated = false;
        largest_sin = 0.0;
        for p in 0..k {
            for q in p + 1..k {
                // 2 × 2 Gram of [C_pp − C_qq, C_pq + C_qp] over the set
                let (mut g00, mut g01, mut g11) = (0.0, 0.0, 0.0);
                for c in &cs {
                    let a = c[(p, p)] - c[(q, q)];
                    let b = c[(p, q)] + c[(q, p)];
                    g00 += a * a;
                    g01 += a * b;
                    g11 += b * b;
                }
                let ton = g00 - g11;
                let toff = 2.0 * g01;
                let theta = 0.5 * toff.atan2(ton + (ton * ton + toff * toff).sqrt());
                let (s, co) = theta.sin_cos();
                largest_sin = largest_sin.max(s.abs());
                if s.abs() <= settings.tol {
                    continue;
                }
                rotated = true;
                for c in cs.iter_mut() {
                    for j in 0..k {
                        let (a, b) = (c[(p, j)], c[(q, j)]);
                        c[(p, j)] = co * a + s * b;
                        c[(q, j)] = -s * a + co * b;
                    }
                    for i in 0..k {
                        let (a, b) = (c[(i, p)], c[(i, q)]);
                        c[(i, p)] = co * a + s * b;
                        c[(i, q)] = -s * a + co * b;
                    }
                }
                for i in 0..k {
                    let (a, b) = (v[(i, p)], v[(i, q)]);
                    v[(i, p)] = co * a + s * b;
                    v[(i, q)] = -s * a + co * b;
                }
            }
        }
        if !rotated {
            converged = true;
            break;
        }
    }
    let warnings = if converged {
        Vec::new()
    } else {
        vec![IcaWarning::NotConverged {
            component: None,
            iterations: sweeps,
            change: largest_sin,
        }]
    };
    let rot = IcaRotation {
        rotation: v.transpose().to_owned(),
        iterations: vec![sweeps],
        converged,
        warnings,
    };
    Ok(IcaDecomposition::assemble(whitening, z.as_ref(), rot))
}
