//! FastICA, AMUSE/SOBI and the ICA metrics against scikit-learn, closed forms and known mixings.
#![allow(clippy::print_stderr)]

mod common;

use common::*;
use faer::{Mat, MatRef};
use neuro::*;

fn case_settings(case: &serde_json::Value, tol: f64, max_iter: usize, k: usize) -> FastIcaSettings {
    FastIcaSettings {
        n_components: Some(k),
        algorithm: match case["algorithm"].as_str().unwrap() {
            "parallel" => IcaAlgorithm::Symmetric,
            _ => IcaAlgorithm::Deflation,
        },
        contrast: match case["fun"].as_str().unwrap() {
            "logcosh" => Contrast::LogCosh { alpha: 1.0 },
            "exp" => Contrast::Exp,
            _ => Contrast::Cube,
        },
        tol,
        max_iter,
        whitening: WhiteningSettings {
            solver: WhitenSolver::Svd,
            ..Default::default()
        },
        ..Default::default()
    }
}

/// Rows of `ours` matched to rows of `reference` (by correlation of the sources), with signs.
fn permutation_and_signs(
    reference_sources: MatRef<'_, f64>,
    our_sources: MatRef<'_, f64>,
) -> Vec<(usize, f64)> {
    let m = match_components(reference_sources, our_sources).unwrap();
    m.iter()
        .map(|c| {
            assert!(c.correlation.abs() > 0.999999, "unmatched component {c:?}");
            (c.estimate, c.correlation.signum())
        })
        .collect()
}

/// scikit-learn's `_ica_par`/`_ica_def` on its own whitened input from the same `w_init` and
/// our `ica_rotation` on that input agree to 1e-9 per entry.
///
/// Tolerance: both run the same fixed-point map in double precision to tol 1e-12; the
/// iterates differ only by rounding (observed ≲ 1e-13), so 1e-9 leaves room for BLAS-order
/// effects while any algorithmic difference (a wrong contrast derivative, a missing
/// decorrelation) moves entries by ≥ 1e-3.
#[test]
fn rotation_matches_sklearn_on_same_whitened_input() {
    let fx = fixture("sklearn_fastica.json");
    let z = json_mat(&fx["whitened"]);
    let w_init = json_mat(&fx["w_init"]);
    let k = z.nrows();
    for case in fx["cases"].as_array().unwrap() {
        let settings = case_settings(
            case,
            fx["tol"].as_f64().unwrap(),
            fx["max_iter"].as_u64().unwrap() as usize,
            k,
        );
        let rot = ica_rotation(z.as_ref(), w_init.as_ref(), &settings).unwrap();
        let reference = json_mat(&case["rotation"]);
        let diff = max_abs_diff(rot.rotation.as_ref(), reference.as_ref());
        let ref_iters: Vec<usize> = case["rotation_n_iter"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_u64().unwrap() as usize)
            .collect();
        eprintln!(
            "{} {}: max |W − W_sklearn| = {diff:.2e}, iterations {:?} vs {:?}",
            case["algorithm"], case["fun"], rot.iterations, ref_iters
        );
        assert!(diff < 1e-9, "{}/{}: {diff}", case["algorithm"], case["fun"]);
        assert!(rot.converged);
        // scikit-learn reports the largest per-component count in deflation mode
        assert_eq!(rot.iterations.iter().max(), ref_iters.iter().max());
    }
}

/// The full pipeline (centring, SVD whitening, rotation, unit-variance scaling) from the raw
/// data and the same `w_init` gives scikit-learn's `components_`, `mixing_` and sources up to
/// order and sign within 1e-6 of each matrix's largest entry (the tolerance; whitening
/// by a different SVD adds rounding of order 1e-14·cond, observed differences are ~1e-12).
#[test]
fn full_pipeline_matches_sklearn() {
    let fx = fixture("sklearn_fastica.json");
    let x = json_mat(&fx["x"]);
    let w_init = json_mat(&fx["w_init"]);
    let k = w_init.nrows();
    for case in fx["cases"].as_array().unwrap() {
        let settings = case_settings(
            case,
            fx["tol"].as_f64().unwrap(),
            fx["max_iter"].as_u64().unwrap() as usize,
            k,
        );
        let ica = fast_ica_with_init(x.as_ref(), w_init.as_ref(), &settings).unwrap();
        let ref_s = json_mat(&case["sources"]);
        let ref_u = json_mat(&case["components"]);
        let ref_a = json_mat(&case["mixing"]);
        let ref_mean = &case["mean"];
        let perm = permutation_and_signs(ref_s.as_ref(), ica.sources.as_ref());
        let s = Mat::from_fn(k, ref_s.ncols(), |i, j| {
            perm[i].1 * ica.sources[(perm[i].0, j)]
        });
        let u = Mat::from_fn(k, ref_u.ncols(), |i, j| {
            perm[i].1 * ica.unmixing[(perm[i].0, j)]
        });
        let a = Mat::from_fn(ref_a.nrows(), k, |i, j| {
            perm[j].1 * ica.mixing[(i, perm[j].0)]
        });
        let scale = |m: &Mat<f64>| {
            max_abs_diff(m.as_ref(), Mat::<f64>::zeros(m.nrows(), m.ncols()).as_ref())
        };
        let ds = max_abs_diff(s.as_ref(), ref_s.as_ref()) / scale(&ref_s);
        let du = max_abs_diff(u.as_ref(), ref_u.as_ref()) / scale(&ref_u);
        let da = max_abs_diff(a.as_ref(), ref_a.as_ref()) / scale(&ref_a);
        let dm = ica
            .whitening
            .mean
            .iter()
            .enumerate()
            .map(|(i, m)| (m - ref_mean[i].as_f64().unwrap()).abs())
            .fold(0.0, f64::max);
        let identity_order = perm.iter().enumerate().all(|(i, p)| p.0 == i);
        eprintln!(
            "{} {}: relative max diff sources {ds:.1e}, components {du:.1e}, mixing {da:.1e}, mean {dm:.1e}; same order: {identity_order}",
            case["algorithm"], case["fun"]
        );
        assert!(ds < 1e-6 && du < 1e-6 && da < 1e-6 && dm < 1e-12);
        // Amari index against the true mixing equals sklearn's
        let true_a = json_mat(&fx["true_mixing"]);
        let amari = amari_index_unmixing(ica.unmixing.as_ref(), true_a.as_ref()).unwrap();
        assert!((amari - case["amari_vs_true"].as_f64().unwrap()).abs() < 1e-9);
    }
}

/// The Amari index formula against the fixture's independent numpy evaluation.
#[test]
fn amari_index_matches_numpy() {
    let fx = fixture("sklearn_fastica.json");
    let p = json_mat(&fx["amari_check"]["p"]);
    let ours = amari_index(p.as_ref()).unwrap();
    let reference = fx["amari_check"]["amari"].as_f64().unwrap();
    assert!((ours - reference).abs() < 1e-14, "{ours} vs {reference}");
    // invariant under row/column permutation and scaling
    let q = Mat::from_fn(5, 5, |i, j| -3.0 * p[((i + 2) % 5, (j + 1) % 5)]);
    assert!((amari_index(q.as_ref()).unwrap() - ours).abs() < 1e-14);
}

/// Separation statistics of a decomposition against the true sources and mixing.
fn separation(s: &Mat<f64>, a: &Mat<f64>, d: &IcaDecomposition) -> (f64, f64, f64) {
    let amari = amari_index_unmixing(d.unmixing.as_ref(), a.as_ref()).unwrap();
    let corr: Vec<f64> = match_components(s.as_ref(), d.sources.as_ref())
        .unwrap()
        .iter()
        .map(|c| c.correlation.abs())
        .collect();
    let min = corr.iter().copied().fold(1.0, f64::min);
    let mean = corr.iter().sum::<f64>() / corr.len() as f64;
    (amari, mean, min)
}

/// The case: 50 known sources × 1344 frames mixed into 1190 channels (1 % noise).
/// Sources half on/off (±1) and half uniform: Amari ≤ 0.05 and mean best |corr| ≥ 0.99.
/// With half Laplace, half uniform sources (less non-Gaussian) the Amari bound still holds;
/// their correlations (mean ≈ 0.978) are printed, not asserted: 1344 frames is the
/// finite-sample limit for 50 such sources.
#[test]
fn known_mixing_1190_channels_50_sources() {
    let (p, k, n) = (1190, 50, 1344);
    let a = gaussian_mixing(p, k, 2);
    let settings = FastIcaSettings {
        n_components: Some(k),
        seed: 4,
        ..Default::default()
    };

    let u = laplace_uniform_sources(k, n, 1);
    let s = Mat::from_fn(k, n, |i, j| {
        if i % 2 == 1 {
            u[(i, j)]
        } else {
            u[(i, j)].signum()
        }
    });
    let x = mix(&a, &s, 0.01, 3);
    let ica = fast_ica(x.as_ref(), &settings).unwrap();
    let (amari, mean, min) = separation(&s, &a, &ica);
    eprintln!(
        "1190×1344→50 on/off+uniform: Amari {amari:.4}, |corr| mean {mean:.4} min {min:.4}, iterations {:?}",
        ica.rotation.iterations
    );
    assert!(amari <= 0.05, "Amari {amari}");
    assert!(mean >= 0.99, "mean |corr| {mean}");
    assert!(ica.warnings.is_empty(), "{:?}", ica.warnings);

    let x = mix(&a, &u, 0.01, 3);
    let ica = fast_ica(x.as_ref(), &settings).unwrap();
    let (amari, mean, min) = separation(&u, &a, &ica);
    eprintln!(
        "1190×1344→50 Laplace+uniform: Amari {amari:.4}, |corr| mean {mean:.4} min {min:.4}, iterations {:?}",
        ica.rotation.iterations
    );
    assert!(amari <= 0.05, "Amari {amari}");
}

/// Below ~20 frames per component the decomposition warns (and separation is poor).
#[test]
fn few_frames_per_component_warns() {
    let (p, k, n) = (120, 30, 400);
    let s = laplace_uniform_sources(k, n, 5);
    let a = gaussian_mixing(p, k, 6);
    let x = mix(&a, &s, 0.01, 7);
    let ica = fast_ica(
        x.as_ref(),
        &FastIcaSettings {
            n_components: Some(k),
            ..Default::default()
        },
    )
    .unwrap();
    assert!(ica.warnings.iter().any(|w| matches!(
        w,
        IcaWarning::FewFramesPerComponent {
            frames: 400,
            components: 30
        }
    )));
    let stab = stability(
        x.as_ref(),
        &FastIcaSettings {
            n_components: Some(k),
            ..Default::default()
        },
        &[1, 2, 3],
    )
    .unwrap();
    eprintln!(
        "120×400→30: stability mean {:.3} min {:.3}",
        stab.mean_abs_correlation, stab.min_abs_correlation
    );
}

/// Stability over seeds: identical for a well-posed problem, low when k is far too large.
#[test]
fn stability_over_seeds() {
    let (p, k, n) = (60, 8, 3000);
    let s = laplace_uniform_sources(k, n, 8);
    let a = gaussian_mixing(p, k, 9);
    let x = mix(&a, &s, 0.01, 10);
    let settings = FastIcaSettings {
        n_components: Some(k),
        tol: 1e-8,
        ..Default::default()
    };
    let stab = stability(x.as_ref(), &settings, &[11, 12, 13, 14, 15]).unwrap();
    eprintln!(
        "60×3000→8: stability mean {:.6} min {:.6}",
        stab.mean_abs_correlation, stab.min_abs_correlation
    );
    assert_eq!(stab.stable_components, k);
    assert!(stab.min_abs_correlation > 0.999);

    // Gaussian data has no independent directions: the runs disagree
    let g = gaussian_matrix(p, n, 16);
    let stab_g = stability(
        g.as_ref(),
        &FastIcaSettings {
            n_components: Some(k),
            ..Default::default()
        },
        &[1, 2, 3],
    )
    .unwrap();
    eprintln!(
        "Gaussian 60×3000→8: stability mean {:.3}",
        stab_g.mean_abs_correlation
    );
    assert!(stab_g.mean_abs_correlation < stab.mean_abs_correlation - 0.05);
}

/// Reconstruction from k components is the rank-k PCA projection: its total squared error is
/// n·Σ(dropped covariance eigenvalues) (Eckart–Young), and from the full rank it is exact.
#[test]
fn reconstruction_error_closed_form() {
    let (p, k, n) = (40, 10, 800);
    let s = smooth_sources(k, n, 20);
    let a = gaussian_mixing(p, k, 21);
    let x = mix(&a, &s, 0.02, 22);
    let ica = fast_ica(
        x.as_ref(),
        &FastIcaSettings {
            n_components: Some(6),
            ..Default::default()
        },
    )
    .unwrap();
    let err = reconstruction_error(x.as_ref(), &ica, None).unwrap();
    let total_sq: f64 = err.rms.iter().map(|r| r * r * n as f64).sum();
    let dropped: f64 = ica.whitening.variances[6..].iter().sum::<f64>() * n as f64;
    eprintln!(
        "reconstruction 6/10 comps: total sq err {total_sq:.6e} vs closed form {dropped:.6e}; max rel {:.4} mean rel {:.4}",
        err.max_relative, err.mean_relative
    );
    assert!((total_sq - dropped).abs() <= 1e-9 * dropped);
    for (rms, max) in err.rms.iter().zip(&err.max_abs) {
        assert!(max >= rms);
    }

    let full = fast_ica(
        x.as_ref(),
        &FastIcaSettings {
            n_components: None,
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(full.ncomponent(), p.min(n));
    let err_full = reconstruction_error(x.as_ref(), &full, None).unwrap();
    assert!(err_full.max_relative < 1e-10, "{}", err_full.max_relative);

    // a subset of components reconstructs less well, ordered by variance
    let order = components_by_variance(&ica);
    let e3 = reconstruction_error(x.as_ref(), &ica, Some(&order[..3])).unwrap();
    assert!(e3.mean_relative > err.mean_relative);
}

/// Smooth, non-negative, periodic tension-like bursts (periods 30–300 frames) with a
/// non-negative mixing: SOBI and AMUSE separate them from their distinct autocorrelations;
/// FastICA does not (the sources are far from independent non-Gaussian i.i.d. signals) and
/// its stability score over seeds says so. All reconstruct the data to the noise level.
#[test]
fn smooth_tension_like_sources() {
    let (p, k, n) = (200, 6, 1344);
    let s = periodic_bursts(k, n, 30);
    let a0 = gaussian_mixing(p, k, 31);
    let a = Mat::from_fn(p, k, |i, j| a0[(i, j)].abs());
    let x = mix(&a, &s, 1e-4, 32);
    let so = SecondOrderSettings {
        n_components: Some(k),
        lags: vec![1, 2, 3, 5, 8, 12, 20, 30, 50],
        ..Default::default()
    };
    let sob = sobi(x.as_ref(), &so).unwrap();
    let amu = amuse(
        x.as_ref(),
        &SecondOrderSettings {
            lags: vec![10],
            ..so.clone()
        },
    )
    .unwrap();
    let fica_settings = FastIcaSettings {
        n_components: Some(k),
        ..Default::default()
    };
    let fica = fast_ica(x.as_ref(), &fica_settings).unwrap();
    let stab = stability(x.as_ref(), &fica_settings, &[1, 2, 3]).unwrap();
    let (am_s, mean_s, min_s) = separation(&s, &a, &sob);
    let (am_a, _, min_a) = separation(&s, &a, &amu);
    let (am_f, mean_f, _) = separation(&s, &a, &fica);
    eprintln!(
        "periodic bursts 200×1344→6: SOBI Amari {am_s:.4} (|corr| mean {mean_s:.4} min {min_s:.4}), AMUSE {am_a:.4} (min {min_a:.4}), FastICA {am_f:.4} (mean {mean_f:.4}, stability {:.3})",
        stab.mean_abs_correlation
    );
    assert!(am_s < 0.02 && min_s > 0.99);
    assert!(am_a < 0.02 && min_a > 0.99);
    // the stability score agrees with the (here unknown to it) true separation quality
    let stable = stab.mean_abs_correlation >= 0.95;
    assert!(
        (am_f > 0.1 && !stable) || (am_f < 0.05 && stable),
        "Amari {am_f}, stability {}",
        stab.mean_abs_correlation
    );
    for d in [&sob, &amu, &fica] {
        let e = reconstruction_error(x.as_ref(), d, None).unwrap();
        assert!(e.max_relative < 1e-3, "{}", e.max_relative);
    }
}

/// Symmetric and deflation agree on a well-posed problem; all three contrasts separate it.
#[test]
fn algorithms_and_contrasts_agree() {
    let (p, k, n) = (30, 6, 4000);
    let s = laplace_uniform_sources(k, n, 40);
    let a = gaussian_mixing(p, k, 41);
    let x = mix(&a, &s, 0.01, 42);
    for algorithm in [IcaAlgorithm::Symmetric, IcaAlgorithm::Deflation] {
        for contrast in [
            Contrast::LogCosh { alpha: 1.0 },
            Contrast::LogCosh { alpha: 1.5 },
            Contrast::Exp,
            Contrast::Cube,
        ] {
            let settings = FastIcaSettings {
                n_components: Some(k),
                algorithm,
                contrast,
                tol: 1e-8,
                max_iter: 1000,
                ..Default::default()
            };
            let ica = fast_ica(x.as_ref(), &settings).unwrap();
            let amari = amari_index_unmixing(ica.unmixing.as_ref(), a.as_ref()).unwrap();
            assert!(amari < 0.03, "{algorithm:?} {contrast:?}: {amari}");
            // sources are white
            let c = row_correlations(ica.sources.as_ref(), ica.sources.as_ref()).unwrap();
            for i in 0..k {
                for j in 0..k {
                    let e = if i == j { 1.0 } else { 0.0 };
                    assert!((c[(i, j)] - e).abs() < 1e-8);
                }
            }
        }
    }
}

/// All whitening solvers give the same whitening (up to rounding) for both shapes.
#[test]
fn whitening_solvers_agree() {
    for (p, n) in [(30, 200), (200, 30)] {
        let x = gaussian_matrix(p, n, 50);
        let k = 10;
        let (w_svd, z_svd) = whiten(
            x.as_ref(),
            k,
            &WhiteningSettings {
                solver: WhitenSolver::Svd,
                ..Default::default()
            },
        )
        .unwrap();
        for solver in [WhitenSolver::Auto, WhitenSolver::CovarianceEigh] {
            let (w, z) = whiten(
                x.as_ref(),
                k,
                &WhiteningSettings {
                    solver,
                    ..Default::default()
                },
            )
            .unwrap();
            assert!(
                max_abs_diff(w.whitening.as_ref(), w_svd.whitening.as_ref()) < 1e-8,
                "{solver:?} {p}×{n}"
            );
            assert!(max_abs_diff(z.as_ref(), z_svd.as_ref()) < 1e-8);
        }
        // identity covariance (normalised by n)
        let zz = &z_svd * z_svd.transpose();
        for i in 0..k {
            for j in 0..k {
                let e = if i == j { n as f64 } else { 0.0 };
                assert!((zz[(i, j)] - e).abs() < 1e-9 * n as f64);
            }
        }
    }
}

#[test]
fn bad_input_gives_typed_errors() {
    let mut x = gaussian_matrix(10, 100, 60);
    // more components than rank: 10 channels spanning only 4 directions
    let low = &gaussian_matrix(10, 4, 61) * &gaussian_matrix(4, 100, 62);
    let err = fast_ica(
        low.as_ref(),
        &FastIcaSettings {
            n_components: Some(6),
            ..Default::default()
        },
    )
    .unwrap_err();
    assert!(
        matches!(
            err,
            NeuroError::TooManyComponents {
                requested: 6,
                rank: 4,
                ..
            }
        ),
        "{err}"
    );
    // rank-deficient but asking within the rank works
    assert!(
        fast_ica(
            low.as_ref(),
            &FastIcaSettings {
                n_components: Some(4),
                ..Default::default()
            }
        )
        .is_ok()
    );
    // more components than frames
    let short = gaussian_matrix(10, 5, 63);
    let err = whiten(short.as_ref(), 6, &WhiteningSettings::default()).unwrap_err();
    assert!(
        matches!(err, NeuroError::TooManyComponents { rank: 4, .. }),
        "{err}"
    );
    // constant channel
    for j in 0..100 {
        x[(7, j)] = 2.5;
    }
    let err = fast_ica(
        x.as_ref(),
        &FastIcaSettings {
            n_components: Some(3),
            ..Default::default()
        },
    )
    .unwrap_err();
    assert_eq!(
        err,
        NeuroError::ConstantChannel {
            channel: 7,
            value: 2.5
        }
    );
    let allow = FastIcaSettings {
        n_components: Some(3),
        whitening: WhiteningSettings {
            constant_channels: ConstantChannels::Allow,
            ..Default::default()
        },
        ..Default::default()
    };
    let ica = fast_ica(x.as_ref(), &allow).unwrap();
    assert!(ica.unmixing.col(7).iter().all(|v| v.abs() < 1e-12));
    // NaN
    x[(3, 42)] = f64::NAN;
    let err = fast_ica(x.as_ref(), &allow).unwrap_err();
    assert!(
        matches!(
            err,
            NeuroError::NonFinite {
                channel: 3,
                frame: 42,
                ..
            }
        ),
        "{err}"
    );
    assert!(err.to_string().contains("channel 3, frame 42"));
    // empty and bad settings
    let empty = Mat::<f64>::zeros(0, 10);
    assert!(matches!(
        fast_ica(empty.as_ref(), &FastIcaSettings::default()),
        Err(NeuroError::EmptyData { .. })
    ));
    let bad = FastIcaSettings {
        contrast: Contrast::LogCosh { alpha: 3.0 },
        ..Default::default()
    };
    assert!(matches!(
        bad.validate(),
        Err(NeuroError::InvalidSetting {
            name: "contrast.alpha",
            ..
        })
    ));
    let z = gaussian_matrix(4, 50, 64);
    let w = gaussian_matrix(3, 3, 65);
    assert!(matches!(
        ica_rotation(z.as_ref(), w.as_ref(), &FastIcaSettings::default()),
        Err(NeuroError::ShapeMismatch { what: "w_init", .. })
    ));
    let so = SecondOrderSettings {
        lags: vec![0],
        ..Default::default()
    };
    assert!(matches!(
        sobi(z.as_ref(), &so),
        Err(NeuroError::InvalidSetting { name: "lags", .. })
    ));
}

#[test]
fn decomposition_serde_round_trip_and_determinism() {
    let s = laplace_uniform_sources(3, 500, 70);
    let a = gaussian_mixing(5, 3, 71);
    let x = mix(&a, &s, 0.01, 72);
    let settings = FastIcaSettings {
        n_components: Some(3),
        ..Default::default()
    };
    let ica = fast_ica(x.as_ref(), &settings).unwrap();
    let again = fast_ica(x.as_ref(), &settings).unwrap();
    assert_eq!(ica, again);
    let json = serde_json::to_string(&ica).unwrap();
    let back: IcaDecomposition = serde_json::from_str(&json).unwrap();
    assert_eq!(ica, back);
}
