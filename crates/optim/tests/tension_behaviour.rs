//! Behaviour of the relaxed tension LP described in study B: the group term equalises
//! tensions inside groups, and LP tensions jump between neighbouring frames of a smooth
//! motion where the QP's do not.

#![allow(clippy::needless_range_loop)]

use optim::sample::tension_instance;
use optim::{SolverSettings, TensionFrame, TensionModel, TensionObjective, tension, tension_batch};

/// Σ over groups and members of |f̄_G − f_k| (N): the within-group spread.
fn spread(model: &TensionModel, f: &[f64]) -> f64 {
    model
        .groups
        .iter()
        .map(|g| {
            let mean = g.iter().map(|&j| f[j]).sum::<f64>() / g.len() as f64;
            g.iter().map(|&j| (f[j] - mean).abs()).sum::<f64>()
        })
        .sum()
}

#[test]
#[allow(clippy::print_stderr)]
fn group_term_reduces_within_group_spread() {
    let (mut model, frame) = tension_instance(12, 100, 30);
    let s = SolverSettings::default();
    let k = model.group_rows();
    model.a_m = vec![0.0; k];
    let without = tension(&model, &frame, TensionObjective::Linear, &s).unwrap();
    model.a_m = vec![1e-3; k];
    let with = tension(&model, &frame, TensionObjective::Linear, &s).unwrap();
    model.a_m = vec![1e-2; k];
    let strong = tension(&model, &frame, TensionObjective::Linear, &s).unwrap();
    let (a, b, c) = (
        spread(&model, &without.tensions),
        spread(&model, &with.tensions),
        spread(&model, &strong.tensions),
    );
    let torque_err =
        |r: &optim::TensionResult| r.torque_slack[6..].iter().fold(0.0_f64, |m, d| m.max(*d));
    eprintln!(
        "within-group spread Σ|f̄−f|: a_m = 0: {a:.1} N, 1e-3: {b:.1} N, 1e-2: {c:.1} N; max torque slack on actuated DOFs {:.2e} / {:.2e} / {:.2e} N·m",
        torque_err(&without),
        torque_err(&with),
        torque_err(&strong)
    );
    // measured 16270 → 8773 → 4294 N: monotone, and at least halved at a_m = 1e-2; the
    // actuated torques are still reproduced (the torque weight 100 dominates)
    assert!(
        b < 0.75 * a && c < b && c < 0.5 * a,
        "spread {a} → {b} → {c}"
    );
    assert!(torque_err(&strong) < 1e-6);
    assert!(torque_err(&with) < 1e-6 && torque_err(&without) < 1e-6);
}

/// Frames of a smooth motion: τ(s) = (1 − s) τ_A + s τ_B for s = k/(n − 1).
fn smooth_frames(n: usize) -> (TensionModel, Vec<TensionFrame>) {
    let (model, a) = tension_instance(21, 100, 30);
    let (_, b) = tension_instance(22, 100, 30);
    // same wires (moment arms, bounds) as A; torques blended from A's and B's torque vectors
    // projected on A's actuated DOFs
    let frames = (0..n)
        .map(|k| {
            let s = k as f64 / (n - 1) as f64;
            let mut f = a.clone();
            for (i, t) in f.tau.iter_mut().enumerate() {
                *t = if i < 6 {
                    0.0
                } else {
                    (1.0 - s) * a.tau[i] + s * b.tau[i]
                };
            }
            f.f_star = vec![0.0; model.nwire];
            f
        })
        .collect();
    (model, frames)
}

/// max over frames and wires of |Δ(f/f_max)| between neighbouring frames.
fn max_jump(frames: &[TensionFrame], results: &[Vec<f64>]) -> f64 {
    let mut m = 0.0_f64;
    for k in 1..results.len() {
        for j in 0..results[k].len() {
            let fm = frames[k].f_max[j];
            m = m.max((results[k][j] - results[k - 1][j]).abs() / fm);
        }
    }
    m
}

#[test]
#[allow(clippy::print_stderr)]
fn lp_tensions_jump_where_qp_tensions_do_not() {
    let n = 60;
    let (mut model, frames) = smooth_frames(n);
    let s = SolverSettings::default();
    // LP: minimal tensions (f* = 0, a_f = 1/f_max), no group term
    model.a_m = vec![0.0; model.group_rows()];
    let lp: Vec<Vec<f64>> = tension_batch(&model, &frames, TensionObjective::Linear, &s)
        .into_iter()
        .map(|r| r.unwrap().tensions)
        .collect();
    // QP: Σ (f/f_max)² + 1e4 Σ δ_s² (the static-optimisation criterion)
    let mut qp_model = model.clone();
    qp_model.a_f = frames[0].f_max.iter().map(|f| 1.0 / (f * f)).collect();
    qp_model.a_s = vec![1e4; model.ndof];
    let qp: Vec<Vec<f64>> = tension_batch(&qp_model, &frames, TensionObjective::SumOfSquares, &s)
        .into_iter()
        .map(|r| r.unwrap().tensions)
        .collect();
    let (jl, jq) = (max_jump(&frames, &lp), max_jump(&frames, &qp));
    // the torque change per frame is the same for both: 1/(n − 1) of τ_B − τ_A
    eprintln!(
        "max |Δ(f/f_max)| between neighbouring frames over {n} frames: LP {jl:.4}, QP {jq:.4} (ratio {:.1})",
        jl / jq
    );
    assert!(jl > 5.0 * jq, "LP {jl} vs QP {jq}");
}

#[test]
fn tension_batch_is_thread_count_independent() {
    let (model, frames) = smooth_frames(12);
    let s = SolverSettings::default();
    let run = |threads: usize| {
        optim::batch::in_pool(threads, || {
            tension_batch(&model, &frames, TensionObjective::Linear, &s)
        })
        .unwrap()
    };
    let one = run(1);
    assert_eq!(one, run(2));
    assert_eq!(one, run(3));
    for (f, r) in frames.iter().zip(&one) {
        assert_eq!(
            r.as_ref().unwrap(),
            &tension(&model, f, TensionObjective::Linear, &s).unwrap()
        );
    }
}

/// With f* = 0 the LP drops the bias slacks (|f − 0| = f for f ≥ 0). The full formulation —
/// every wire with its slack and two rows, forced by f* = 1e-9 N > 0 — is the same LP up to
/// a_f·1e-9 per wire, so objectives and tensions must agree to solver tolerance.
#[test]
fn zero_bias_elimination_is_the_same_lp() {
    let s = SolverSettings::default();
    for seed in [3, 4, 5] {
        let (model, mut frame) = tension_instance(seed, 120, 40);
        frame.f_star = vec![0.0; model.nwire];
        let short = tension(&model, &frame, TensionObjective::Linear, &s).unwrap();
        frame.f_star = vec![1e-9; model.nwire];
        let full = tension(&model, &frame, TensionObjective::Linear, &s).unwrap();
        let rel = (short.objective - full.objective).abs() / full.objective.abs().max(1.0);
        assert!(
            rel < 1e-6,
            "seed {seed}: objective {} vs {}",
            short.objective,
            full.objective
        );
        // the bias slack reported is |f − f*| in both
        for (a, b) in short.bias_slack.iter().zip(&short.tensions) {
            assert!((a - b).abs() < 1e-12);
        }
    }
}
