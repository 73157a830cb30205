//! The masked three-layer network: gradient against finite differences, the mask, teacher
//! recovery, determinism, analysis helpers and bad input.
#![allow(clippy::print_stderr)]

use faer::Mat;
use neuro::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A random ramus × wire mask where each wire has 1–3 rami (like spinal innervation).
fn random_mask(nramus: usize, nwire: usize, seed: u64) -> Connectivity {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut pairs = Vec::new();
    for w in 0..nwire {
        let first = rng.random_range(0..nramus);
        let count = rng.random_range(1..=3usize);
        for c in 0..count {
            pairs.push(((first + c) % nramus, w));
        }
    }
    Connectivity::from_pairs(nramus, nwire, &pairs).unwrap()
}

fn smooth_inputs(nin: usize, t: usize, seed: u64) -> Mat<f64> {
    let phase = gaussian_matrix(nin, 2, seed);
    Mat::from_fn(nin, t, |i, j| {
        let tt = j as f64 * 0.05;
        (tt * (1.0 + 0.37 * i as f64) + phase[(i, 0)]).sin()
            + 0.3 * (tt * 2.3 + phase[(i, 1)]).cos()
    })
}

/// Central differences with step h·max(1, |θ|); returns max |g − g_fd| / max|g|.
fn gradient_check(net: &MaskedNetwork, set: &TrainingSet, l2: f64) -> f64 {
    let mut data = NetworkData::new(net, set.nframe());
    let mut g = vec![0.0; net.nparam()];
    net.loss_and_gradient(set, &mut data, l2, &mut g).unwrap();
    let mut probe = net.clone();
    let mut scratch = vec![0.0; net.nparam()];
    let base = net.params().to_vec();
    let mut worst = 0.0_f64;
    let gmax = g.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
    for i in 0..base.len() {
        let h = 1e-5 * base[i].abs().max(1.0);
        let mut p = base.clone();
        p[i] = base[i] + h;
        probe.set_params(&p).unwrap();
        let lp = probe
            .loss_and_gradient(set, &mut data, l2, &mut scratch)
            .unwrap();
        p[i] = base[i] - h;
        probe.set_params(&p).unwrap();
        let lm = probe
            .loss_and_gradient(set, &mut data, l2, &mut scratch)
            .unwrap();
        let fd = (lp - lm) / (2.0 * h);
        worst = worst.max((fd - g[i]).abs() / gmax);
    }
    worst
}

/// The analytic gradient equals central finite differences to 1e-6 relative (to the largest
/// gradient entry) for every activation pair, with and without L2. Step 1e-5: truncation
/// error ~h²·|L'''| ≈ 1e-10, rounding ~eps·L/h ≈ 1e-11, so 1e-6 fails for any real bug.
#[test]
fn gradient_matches_finite_differences() {
    let (nin, nmid, nout, t) = (5, 4, 9, 23);
    let mask = random_mask(nmid, nout, 1);
    let x = smooth_inputs(nin, t, 2);
    let y = Mat::from_fn(nout, t, |i, j| ((i * 7 + j * 3) % 11) as f64 / 11.0 - 0.3);
    let set = TrainingSet::new(x.as_ref(), y.as_ref()).unwrap();
    for (hid, out) in [
        (Activation::Tanh, Activation::Linear),
        (Activation::Sigmoid, Activation::Tanh),
        (Activation::Linear, Activation::Sigmoid),
        (Activation::Tanh, Activation::Tanh),
    ] {
        let mut net = MaskedNetwork::new(nin, mask.clone(), hid, out, 3).unwrap();
        // non-zero biases so that every parameter block is exercised away from 0
        let mut p = net.params().to_vec();
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        p.iter_mut()
            .for_each(|v| *v += 0.2 * (rng.random::<f64>() - 0.5));
        net.set_params(&p).unwrap();
        for l2 in [0.0, 0.03] {
            let err = gradient_check(&net, &set, l2);
            eprintln!("{hid:?}/{out:?} l2={l2}: max relative gradient error {err:.2e}");
            assert!(err < 1e-6, "{hid:?}/{out:?} l2={l2}: {err}");
        }
    }
}

/// A deliberately wrong model of the gradient is caught by the same check (the test can fail).
#[test]
fn gradient_check_detects_a_wrong_derivative() {
    let (nin, nmid, nout, t) = (3, 3, 4, 17);
    let mask = random_mask(nmid, nout, 5);
    let x = smooth_inputs(nin, t, 6);
    let y = Mat::from_fn(nout, t, |i, j| (i as f64 - j as f64 * 0.1).sin());
    let set = TrainingSet::new(x.as_ref(), y.as_ref()).unwrap();
    let net = MaskedNetwork::new(nin, mask, Activation::Tanh, Activation::Linear, 7).unwrap();
    let mut data = NetworkData::new(&net, t);
    let mut g = vec![0.0; net.nparam()];
    let l0 = net.loss_and_gradient(&set, &mut data, 0.0, &mut g).unwrap();
    // the loss at a tiny step along −g must drop by ≈ ε‖g‖²; along +g it must rise
    let eps = 1e-6;
    let gg: f64 = g.iter().map(|v| v * v).sum();
    let mut probe = net.clone();
    let p: Vec<f64> = net
        .params()
        .iter()
        .zip(&g)
        .map(|(w, gv)| w - eps * gv)
        .collect();
    probe.set_params(&p).unwrap();
    let l1 = probe
        .loss_and_gradient(&set, &mut data, 0.0, &mut vec![0.0; net.nparam()])
        .unwrap();
    assert!(((l0 - l1) / (eps * gg) - 1.0).abs() < 1e-4);
    // a gradient with one entry's sign flipped fails the directional test
    let mut wrong = g.clone();
    let imax = (0..g.len())
        .max_by(|&a, &b| g[a].abs().total_cmp(&g[b].abs()))
        .unwrap();
    wrong[imax] = -wrong[imax];
    let dot: f64 = wrong.iter().zip(&g).map(|(a, b)| a * b).sum();
    assert!(((l0 - l1) / (eps * dot) - 1.0).abs() > 1e-2);
}

/// Forbidden middle→output weights stay exactly zero through training: the dense export has
/// zeros exactly where C has none, before and after Adam and L-BFGS.
#[test]
fn mask_is_respected_exactly() {
    let (nin, nmid, nout, t) = (6, 5, 20, 60);
    let mask = random_mask(nmid, nout, 8);
    let x = smooth_inputs(nin, t, 9);
    let y = Mat::from_fn(nout, t, |i, j| ((i as f64) * 0.3 + j as f64 * 0.07).cos());
    let set = TrainingSet::new(x.as_ref(), y.as_ref()).unwrap();
    for optimizer in [
        Optimizer::Adam(AdamSettings::default()),
        Optimizer::Lbfgs(LbfgsSettings::default()),
    ] {
        let mut net =
            MaskedNetwork::new(nin, mask.clone(), Activation::Tanh, Activation::Linear, 10)
                .unwrap();
        let settings = TrainSettings {
            optimizer,
            epochs: 50,
            ..Default::default()
        };
        let report = train(&mut net, &set, &settings).unwrap();
        assert!(report.final_loss < report.loss_history[0]);
        let w2 = net.dense_output_weights();
        let mut nonzero_allowed = 0;
        for j in 0..nout {
            for r in 0..nmid {
                if mask.is_connected(r, j) {
                    nonzero_allowed += (w2[(j, r)] != 0.0) as usize;
                } else {
                    assert_eq!(
                        w2[(j, r)].to_bits(),
                        0.0f64.to_bits(),
                        "forbidden ({r}, {j}) = {}",
                        w2[(j, r)]
                    );
                    assert_eq!(net.output_weight(r, j), None);
                }
            }
        }
        assert_eq!(nonzero_allowed, mask.nnz());
        // the output of a wire does not depend on a ramus that does not reach it:
        // perturb every input weight of a ramus and check the unreached wires are unchanged
        let r = 0;
        let before = net.predict(x.as_ref()).unwrap();
        let mut p = net.params().to_vec();
        for i in 0..nin {
            p[i + r * nin] += 0.5;
        }
        net.set_params(&p).unwrap();
        let after = net.predict(x.as_ref()).unwrap();
        for j in 0..nout {
            let reached = mask.is_connected(r, j);
            let changed = (0..t).any(|f| before[(j, f)] != after[(j, f)]);
            assert_eq!(reached, changed, "wire {j}");
        }
    }
}

/// A teacher network with the same mask generates the targets; a student from another seed
/// recovers them to the floating-point floor of the training error (L-BFGS). Adam is
/// first-order: in 200 epochs it only reduces the loss ~15× here (printed); the assertion
/// asks for 10×.
#[test]
fn teacher_network_is_recovered() {
    let (nin, nmid, nout, t) = (8, 6, 40, 200);
    let mask = random_mask(nmid, nout, 11);
    let teacher =
        MaskedNetwork::new(nin, mask.clone(), Activation::Tanh, Activation::Linear, 12).unwrap();
    let x = smooth_inputs(nin, t, 13);
    let y = teacher.predict(x.as_ref()).unwrap();
    let set = TrainingSet::new(x.as_ref(), y.as_ref()).unwrap();

    let mut student =
        MaskedNetwork::new(nin, mask.clone(), Activation::Tanh, Activation::Linear, 14).unwrap();
    let settings = TrainSettings {
        epochs: 3000,
        ..Default::default()
    };
    let report = train(&mut student, &set, &settings).unwrap();
    let err = student.evaluate(&set).unwrap();
    eprintln!(
        "teacher {nin}→{nmid}→{nout}, {t} frames, L-BFGS: {:?} after {} epochs, loss {:.3e} → {:.3e}, max rel err {:.2e}, mean {:.2e}",
        report.status,
        report.epochs,
        report.loss_history[0],
        report.final_loss,
        err.max_relative,
        err.mean_relative
    );
    assert!(report.final_loss < 1e-12 * report.loss_history[0].max(1.0));
    assert!(err.max_relative < 1e-5);
    // the loss history of L-BFGS never increases
    assert!(report.loss_history.windows(2).all(|w| w[1] <= w[0]));

    let mut student =
        MaskedNetwork::new(nin, mask, Activation::Tanh, Activation::Linear, 14).unwrap();
    let adam = TrainSettings {
        optimizer: Optimizer::Adam(AdamSettings::default()),
        epochs: 200,
        ..Default::default()
    };
    let report = train(&mut student, &set, &adam).unwrap();
    let err = student.evaluate(&set).unwrap();
    eprintln!(
        "Adam 200 epochs: loss {:.3e}, max rel err {:.3}, mean {:.3}",
        report.final_loss, err.max_relative, err.mean_relative
    );
    assert!(report.final_loss < 0.1 * report.loss_history[0]);
}

/// Same seed and data: bit-identical weights; serde round trip keeps them.
#[test]
fn training_is_deterministic_and_serializable() {
    let (nin, nmid, nout, t) = (4, 4, 12, 50);
    let mask = random_mask(nmid, nout, 15);
    let x = smooth_inputs(nin, t, 16);
    let y = Mat::from_fn(nout, t, |i, j| ((i + j) as f64 * 0.1).sin());
    let set = TrainingSet::new(x.as_ref(), y.as_ref()).unwrap();
    let run = || {
        let mut net = MaskedNetwork::new(
            nin,
            mask.clone(),
            Activation::Sigmoid,
            Activation::Linear,
            17,
        )
        .unwrap();
        train(
            &mut net,
            &set,
            &TrainSettings {
                epochs: 30,
                ..Default::default()
            },
        )
        .unwrap();
        net
    };
    let a = run();
    let b = run();
    assert!(
        a.params()
            .iter()
            .zip(b.params())
            .all(|(x, y)| x.to_bits() == y.to_bits())
    );
    let json = serde_json::to_string(&a).unwrap();
    let back: MaskedNetwork = serde_json::from_str(&json).unwrap();
    assert_eq!(a, back);
}

/// P = C·W_ICA, its row peaks and the sign tables on a constructed case with known answers.
#[test]
fn analysis_helpers() {
    // 3 rami, 4 wires: ramus 0 → wires 0, 1; ramus 1 → wire 2; ramus 2 → wires 2, 3
    let c = Connectivity::from_pairs(3, 4, &[(0, 0), (0, 1), (1, 2), (2, 2), (2, 3)]).unwrap();
    let mixing = faer::mat![[1.0, 0.1], [2.0, 0.0], [0.0, -3.0], [0.5, 1.0]];
    let p = innervation_projection(&c, mixing.as_ref()).unwrap();
    let expected = faer::mat![[3.0, 0.1], [0.0, -3.0], [0.5, -2.0]];
    assert_eq!(p, expected);
    let peaks = row_peaks(p.as_ref());
    assert_eq!(
        (peaks[0].column, peaks[1].column, peaks[2].column),
        (0, 1, 1)
    );
    assert!((peaks[0].prominence - 30.0).abs() < 1e-12);
    assert_eq!(peaks[1].prominence, f64::INFINITY);
    assert_eq!(peaks[2].value, -2.0);

    let mut net =
        MaskedNetwork::new(2, c.clone(), Activation::Tanh, Activation::Linear, 0).unwrap();
    let mut params = net.params().to_vec();
    let off = 2 * 3 + 3;
    // entry order is by wire: (0,0), (0,1), (1,2), (2,2), (2,3)
    params[off..off + 5].copy_from_slice(&[-0.7, -0.2, 0.4, 0.9, -0.3]);
    net.set_params(&params).unwrap();
    let table = ramus_weights(&net, 2).unwrap();
    assert_eq!(
        table,
        vec![
            WireWeight {
                wire: 2,
                weight: 0.9
            },
            WireWeight {
                wire: 3,
                weight: -0.3
            }
        ]
    );
    let agree = sign_agreement(&net, 0, &[0, 1], &[]).unwrap();
    assert_eq!((agree.agonist_sign, agree.agonists_same_sign), (-1.0, 1.0));
    let agree = sign_agreement(&net, 2, &[2], &[3]).unwrap();
    assert_eq!(
        (agree.agonists_same_sign, agree.antagonists_opposite_sign),
        (1.0, 1.0)
    );
    assert_eq!(
        sign_agreement(&net, 1, &[0], &[]).unwrap_err(),
        NeuroError::NotConnected { ramus: 1, wire: 0 }
    );
}

#[test]
fn bad_input_gives_typed_errors() {
    let c = Connectivity::from_pairs(2, 3, &[(0, 0), (1, 1), (1, 2)]).unwrap();
    assert_eq!(
        Connectivity::from_pairs(2, 3, &[(2, 0)]).unwrap_err(),
        NeuroError::IndexOutOfRange {
            what: "ramus",
            index: 2,
            len: 2
        }
    );
    assert_eq!(
        Connectivity::from_pairs(2, 3, &[(0, 3)]).unwrap_err(),
        NeuroError::IndexOutOfRange {
            what: "wire",
            index: 3,
            len: 3
        }
    );
    let net = MaskedNetwork::new(4, c, Activation::Tanh, Activation::Linear, 0).unwrap();
    // targets for 5 wires against a 3-wire mask
    let x = Mat::from_fn(4, 10, |i, j| (i + j) as f64);
    let y = Mat::<f64>::zeros(5, 10);
    let set = TrainingSet::new(x.as_ref(), y.as_ref()).unwrap();
    let err = net.evaluate(&set).unwrap_err();
    assert!(
        matches!(
            err,
            NeuroError::ShapeMismatch {
                expected_cols: 3,
                found_cols: 5,
                ..
            }
        ),
        "{err}"
    );
    let mut net2 = net.clone();
    assert!(matches!(
        train(&mut net2, &set, &TrainSettings::default()),
        Err(NeuroError::ShapeMismatch { .. })
    ));
    // wrong input count
    let x3 = Mat::<f64>::zeros(3, 10);
    assert!(matches!(
        net.predict(x3.as_ref()),
        Err(NeuroError::ShapeMismatch { what: "inputs", .. })
    ));
    // frame count mismatch, NaN
    let y9 = Mat::<f64>::zeros(3, 9);
    assert!(matches!(
        TrainingSet::new(x.as_ref(), y9.as_ref()),
        Err(NeuroError::ShapeMismatch {
            what: "targets",
            ..
        })
    ));
    let mut yn = Mat::<f64>::zeros(3, 10);
    yn[(2, 4)] = f64::NAN;
    assert!(matches!(
        TrainingSet::new(x.as_ref(), yn.as_ref()),
        Err(NeuroError::NonFinite {
            what: "targets",
            channel: 2,
            frame: 4,
            ..
        })
    ));
    // bad settings
    let bad = TrainSettings {
        optimizer: Optimizer::Adam(AdamSettings {
            learning_rate: -1.0,
            ..Default::default()
        }),
        ..Default::default()
    };
    assert!(matches!(
        bad.validate(),
        Err(NeuroError::InvalidSetting {
            name: "adam.learning_rate",
            ..
        })
    ));
    let mut wrong_len = net.clone();
    assert!(matches!(
        wrong_len.set_params(&[0.0; 3]),
        Err(NeuroError::ShapeMismatch { .. })
    ));
}
