//! Static optimisation against the weighted pseudo-inverse closed form, KKT residuals, and
//! batch determinism.

#![allow(clippy::needless_range_loop)]

use optim::sample::{SplitMix64, static_opt_instance};
use optim::{
    QpMethod, SolverSettings, StaticOptFrame, StaticOptModel, Status, static_optimization,
    static_optimization_batch,
};

/// Solves the SPD system `M y = r` (n × n, row-major) by Cholesky.
fn cholesky_solve(n: usize, m: &[f64], r: &[f64]) -> Vec<f64> {
    let mut l = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..=i {
            let mut s = m[i * n + j];
            for k in 0..j {
                s -= l[i * n + k] * l[j * n + k];
            }
            l[i * n + j] = if i == j { s.sqrt() } else { s / l[j * n + j] };
        }
    }
    let mut y = r.to_vec();
    for i in 0..n {
        for k in 0..i {
            y[i] -= l[i * n + k] * y[k];
        }
        y[i] /= l[i * n + i];
    }
    for i in (0..n).rev() {
        for k in i + 1..n {
            y[i] -= l[k * n + i] * y[k];
        }
        y[i] /= l[i * n + i];
    }
    y
}

/// Dense B = [r·diag(F_act), reserve columns] (ndof × nactuator, row-major).
fn dense_b(model: &StaticOptModel, frame: &StaticOptFrame) -> Vec<f64> {
    let (n, nx) = (model.ndof, model.nactuator());
    let mut b = vec![0.0; n * nx];
    for m in 0..model.nmuscle {
        for (j, r) in frame.moment_arms.column(m) {
            b[j * nx + m] = r * frame.active_force[m];
        }
    }
    for (k, res) in model.reserves.iter().enumerate() {
        b[res.dof * nx + model.nmuscle + k] = res.optimal_force;
    }
    b
}

/// x = W⁻¹Bᵀ(B W⁻¹ Bᵀ)⁻¹ (τ − r F_pas): minimiser of Σ w x² subject to B x = τ − r F_pas.
fn weighted_pseudo_inverse(model: &StaticOptModel, frame: &StaticOptFrame) -> Vec<f64> {
    let (n, nx) = (model.ndof, model.nactuator());
    let b = dense_b(model, frame);
    let w: Vec<f64> = (0..nx)
        .map(|i| {
            if i < model.nmuscle {
                model.weights[i]
            } else {
                model.reserves[i - model.nmuscle].weight
            }
        })
        .collect();
    let mut rhs = frame.generalized_forces.clone();
    for m in 0..model.nmuscle {
        for (j, r) in frame.moment_arms.column(m) {
            rhs[j] -= r * frame.passive_force[m];
        }
    }
    let mut g = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..n {
            g[i * n + j] = (0..nx).map(|k| b[i * nx + k] * b[j * nx + k] / w[k]).sum();
        }
    }
    let y = cholesky_solve(n, &g, &rhs);
    (0..nx)
        .map(|k| (0..n).map(|i| b[i * nx + k] * y[i]).sum::<f64>() / w[k])
        .collect()
}

/// gait2392-size instance (23 DOF, 92 muscles, 6 root reserves) with all moment arms made
/// positive and τ chosen as B W⁻¹ Bᵀ λ (λ > 0), so that the unconstrained optimum has every
/// activation strictly inside (0, 1): no bound is active.
fn interior_instance(seed: u64) -> (StaticOptModel, StaticOptFrame) {
    let (mut model, mut frame) = static_opt_instance(seed, 23, 92);
    frame
        .moment_arms
        .nzval
        .iter_mut()
        .for_each(|v| *v = v.abs() + 0.005);
    let mut rng = SplitMix64(seed ^ 0xABCD);
    model.weights = (0..92).map(|_| 1.0 + rng.uniform()).collect();
    let (n, nx) = (model.ndof, model.nactuator());
    let b = dense_b(&model, &frame);
    let w: Vec<f64> = (0..nx)
        .map(|i| if i < 92 { model.weights[i] } else { 1.0 })
        .collect();
    let lambda: Vec<f64> = (0..n).map(|_| 0.5 + rng.uniform()).collect();
    let mut x: Vec<f64> = (0..nx)
        .map(|k| (0..n).map(|i| b[i * nx + k] * lambda[i]).sum::<f64>() / w[k])
        .collect();
    // scale so the largest muscle activation is 0.6
    let s = 0.6 / x[..92].iter().fold(0.0_f64, |a, v| a.max(*v));
    x.iter_mut().for_each(|v| *v *= s);
    let mut tau = vec![0.0; n];
    for i in 0..n {
        tau[i] = (0..nx).map(|k| b[i * nx + k] * x[k]).sum();
    }
    for m in 0..92 {
        for (j, r) in frame.moment_arms.column(m) {
            tau[j] += r * frame.passive_force[m];
        }
    }
    frame.generalized_forces = tau;
    (model, frame)
}

#[test]
#[allow(clippy::print_stderr)]
fn equals_weighted_pseudo_inverse_when_no_bound_is_active() {
    for seed in [1, 2, 3] {
        let (model, frame) = interior_instance(seed);
        let closed = weighted_pseudo_inverse(&model, &frame);
        assert!(
            closed[..92].iter().all(|a| *a > 1e-3 && *a < 1.0),
            "instance must be interior"
        );
        // the default active-set method; clarabel with default settings (relative gap 1e-8)
        // and tight ones (1e-11)
        let clarabel = SolverSettings {
            qp_method: QpMethod::Clarabel,
            ..SolverSettings::default()
        };
        let tight = SolverSettings {
            tol_gap_abs: 1e-11,
            tol_gap_rel: 1e-11,
            tol_feas: 1e-10,
            ..clarabel.clone()
        };
        let max_err = |settings: &SolverSettings| {
            let r = static_optimization(&model, &frame, settings).unwrap();
            assert_eq!(r.status, Status::Solved);
            let got: Vec<f64> = r
                .activations
                .iter()
                .chain(&r.reserve_controls)
                .copied()
                .collect();
            (
                got.iter()
                    .zip(&closed)
                    .fold(0.0_f64, |m, (a, b)| m.max((a - b).abs())),
                r,
            )
        };
        let (err_active, ra) = max_err(&SolverSettings::default());
        let (err_default, r) = max_err(&clarabel);
        let (err_tight, rt) = max_err(&tight);
        eprintln!(
            "seed {seed}: max |a − a_pinv| = {err_active:.2e} (active set, {} iterations, KKT max {:.2e}); clarabel {err_default:.2e} (default), {err_tight:.2e} (tight); KKT max {:.2e} / {:.2e}; {} / {} iterations",
            ra.iterations,
            ra.kkt.max(),
            r.kkt.max(),
            rt.kkt.max(),
            r.iterations,
            rt.iterations
        );
        // no bound is active, so the active-set answer is the closed form itself (its first
        // iterate, the minimum-norm start): both are Cholesky solves of the same 23 × 23
        // system B W⁻¹ Bᵀ, differing by rounding (measured ≤ 4.2e-16); assert 1e-10
        assert_eq!(ra.method, QpMethod::ActiveSet);
        assert_eq!(ra.iterations, 0);
        assert!(err_active < 1e-10, "seed {seed}: {err_active}");
        assert!(ra.kkt.max() <= 1e-10, "seed {seed}: {:?}", ra.kkt);
        // Σ w a² is strongly convex (Hessian ≥ 2 min w = 2), so |a − a*|² ≤ gap_abs: the
        // interior-point argmin error scales like the square root of the duality gap, and the
        // inactive bound rows leave a barrier bias of the same order. With the default relative
        // gap 1e-8 (objective ~10) measured errors are 1e-8 to 1.3e-6: assert 1e-5. With the
        // gap at 1e-11 assert 1e-7.
        assert!(err_default < 1e-5, "seed {seed}: {err_default}");
        assert!(err_tight < 1e-7, "seed {seed}: {err_tight}");
        assert!(rt.kkt.max() <= 1e-7, "seed {seed}: {:?}", rt.kkt);
        assert!(r.kkt.max() <= 1e-7, "seed {seed}: {:?}", r.kkt);
        assert!(r.max_torque_error < 1e-6, "{}", r.max_torque_error);
    }
}

#[test]
fn bounds_active_on_mixed_sign_instance() {
    // random-sign moment arms: the pseudo-inverse has negative activations, the QP clamps them
    let (model, frame) = static_opt_instance(5, 23, 92);
    let closed = weighted_pseudo_inverse(&model, &frame);
    assert!(closed[..92].iter().any(|a| *a < 0.0));
    let r = static_optimization(&model, &frame, &SolverSettings::default()).unwrap();
    assert!(
        r.activations
            .iter()
            .all(|a| *a >= -1e-8 && *a <= 1.0 + 1e-8)
    );
    assert!(r.kkt.max() <= 1e-7, "{:?}", r.kkt);
    assert!(r.max_torque_error < 1e-6, "{}", r.max_torque_error);
    // the clamped optimum costs more than the unconstrained one
    let w = |i: usize| if i < 92 { model.weights[i] } else { 1.0 };
    let pinv_obj: f64 = closed.iter().enumerate().map(|(i, x)| w(i) * x * x).sum();
    assert!(r.objective > pinv_obj);
}

#[test]
fn batch_is_in_frame_order_and_thread_count_independent() {
    let frames: Vec<(StaticOptModel, StaticOptFrame)> = (0..12)
        .map(|s| static_opt_instance(100 + s, 23, 92))
        .collect();
    let model = frames[0].0.clone();
    let frames: Vec<StaticOptFrame> = frames.into_iter().map(|(_, f)| f).collect();
    let settings = SolverSettings::default();
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| static_optimization_batch(&model, &frames, &settings))
    };
    let one = run(1);
    for threads in [2, 3] {
        assert_eq!(one, run(threads), "{threads} threads");
    }
    // frame order: each equals the single-frame solve
    for (f, r) in frames.iter().zip(&one) {
        assert_eq!(
            r.as_ref().unwrap(),
            &static_optimization(&model, f, &settings).unwrap()
        );
    }
}
