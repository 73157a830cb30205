//! The active-set path of static optimisation (p = 2) against clarabel's interior point on
//! the same instances: gait2392-size random but physically shaped frames (23 DOF, 92 muscles,
//! 6 unbounded root reserves; mixed-sign moment arms so that lower bounds are active, scaled
//! torques so that upper bounds are active too, bounded reserves, random weights), the
//! hand-over to clarabel (zero weight, a DOF no actuator reaches, infeasible frames), and the
//! KKT residuals recomputed independently with `kkt_residuals` on the assembled conic
//! problem.
//!
//! Tolerances. The QP is strongly convex (Hessian ≥ 2 min w ≥ 2), so an interior-point
//! iterate with absolute duality gap ε lies within √ε of the argmin: with clarabel's gaps at
//! 1e-14 (objectives ~1–10) that is ≤ 1e-7, hence activations within 1e-7 abs. The
//! active-set solution is exact to rounding: its own relative KKT residuals are asserted
//! ≤ 1e-10 (measured ~1e-15), and its objective may not exceed clarabel's by more than
//! clarabel's gap. Multipliers λ of the DOF rows are compared relative to ‖λ‖∞ at 1e-5:
//! clarabel's dual iterate is accurate to about its feasibility tolerance relative to the
//! dual scale (measured below 1e-7).

#![allow(clippy::print_stderr, clippy::needless_range_loop)]

use optim::sample::{SplitMix64, static_opt_eye_instance, static_opt_instance};
use optim::{
    Kkt, OptimError, ProblemBuilder, QpMethod, Reserve, SolverSettings, SparseMatrix,
    StaticOptFrame, StaticOptModel, StaticOptResult, Status, kkt_residuals, static_optimization,
};

fn tight_clarabel() -> SolverSettings {
    SolverSettings {
        tol_gap_abs: 1e-14,
        tol_gap_rel: 1e-14,
        tol_feas: 1e-12,
        qp_method: QpMethod::Clarabel,
        ..SolverSettings::default()
    }
}

fn inf_norm(v: &[f64]) -> f64 {
    v.iter().fold(0.0_f64, |a, x| a.max(x.abs()))
}

/// The relative KKT residuals of `r` recomputed by `kkt_residuals` on the assembled conic
/// problem, with bound-row multipliers from stationarity on the variables that sit on a bound.
fn conic_kkt(model: &StaticOptModel, frame: &StaticOptFrame, r: &StaticOptResult) -> Kkt {
    let mut pb = ProblemBuilder::new(0);
    optim::static_opt::build_static_optimization(&mut pb, model, frame).unwrap();
    let x: Vec<f64> = r
        .activations
        .iter()
        .chain(&r.reserve_controls)
        .copied()
        .collect();
    let (nm, nx) = (model.nmuscle, model.nactuator());
    let problem = pb.assemble();
    // Bᵀλ from the first ndof rows of A
    let a = problem.a();
    let mut btl = vec![0.0; nx];
    for i in 0..nx {
        for k in a.colptr[i]..a.colptr[i + 1] {
            if a.rowval[k] < model.ndof {
                btl[i] += a.nzval[k] * r.multipliers[a.rowval[k]];
            }
        }
    }
    let mut s = vec![0.0; model.ndof];
    let mut z = r.multipliers.clone();
    for i in 0..nx {
        let (w, l, u) = if i < nm {
            (
                model.weights[i],
                model.min_activation[i],
                model.max_activation[i],
            )
        } else {
            let res = &model.reserves[i - nm];
            (res.weight, res.min_control, res.max_control)
        };
        let nu = -(2.0 * w * x[i] + btl[i]);
        if u.is_finite() {
            s.push(u - x[i]);
            z.push(if x[i] == u { nu.max(0.0) } else { 0.0 });
        }
        if l.is_finite() {
            s.push(x[i] - l);
            z.push(if x[i] == l { (-nu).max(0.0) } else { 0.0 });
        }
    }
    kkt_residuals(problem, &x, &s, &z)
}

/// Compares the default (active-set) solve with tight clarabel on one instance; returns
/// (max |Δa|, max |Δλ|/‖λ‖, iterations) or `None` when both report the same error.
fn compare(model: &StaticOptModel, frame: &StaticOptFrame, label: &str) -> Option<(f64, f64, u32)> {
    let fast = static_optimization(model, frame, &SolverSettings::default());
    let slow = static_optimization(model, frame, &tight_clarabel());
    let (fast, slow) = match (fast, slow) {
        (Ok(f), Ok(s)) => (f, s),
        (Err(a), Err(b)) => {
            assert_eq!(
                std::mem::discriminant(&a),
                std::mem::discriminant(&b),
                "{label}: {a} vs {b}"
            );
            return None;
        }
        (a, b) => panic!("{label}: active set {a:?} vs clarabel {b:?}"),
    };
    assert_eq!(fast.method, QpMethod::ActiveSet, "{label}");
    assert_eq!(slow.method, QpMethod::Clarabel, "{label}");
    assert_eq!(fast.status, Status::Solved, "{label}");
    assert!(fast.kkt.max() <= 1e-10, "{label}: {:?}", fast.kkt);
    // the KKT figures of the result equal an independent recomputation on the conic form
    let k = conic_kkt(model, frame, &fast);
    assert!(k.max() <= 1e-10, "{label}: recomputed {k:?}");
    for (a, b) in [
        (fast.kkt.primal, k.primal),
        (fast.kkt.dual, k.dual),
        (fast.kkt.gap, k.gap),
        (fast.kkt.cone, k.cone),
    ] {
        assert!((a - b).abs() <= 1e-13, "{label}: {:?} vs {k:?}", fast.kkt);
    }
    // bounds hold exactly
    for (i, a) in fast.activations.iter().enumerate() {
        assert!(
            *a >= model.min_activation[i] && *a <= model.max_activation[i],
            "{label}: a[{i}] = {a}"
        );
    }
    let da = fast
        .activations
        .iter()
        .chain(&fast.reserve_controls)
        .zip(slow.activations.iter().chain(&slow.reserve_controls))
        .fold(0.0_f64, |m, (a, b)| m.max((a - b).abs()));
    assert!(da < 1e-7, "{label}: max |a − a_clarabel| = {da}");
    let scale = inf_norm(&slow.multipliers).max(1e-300);
    let dl = fast
        .multipliers
        .iter()
        .zip(&slow.multipliers)
        .fold(0.0_f64, |m, (a, b)| m.max((a - b).abs()))
        / scale;
    assert!(dl < 1e-5, "{label}: multipliers differ by {dl} relative");
    // exact optimum: not above clarabel's objective by more than its gap
    assert!(
        fast.objective <= slow.objective + 1e-12 * (1.0 + slow.objective.abs()),
        "{label}: {} vs {}",
        fast.objective,
        slow.objective
    );
    assert!(fast.max_torque_error < 1e-9, "{label}");
    Some((da, dl, fast.iterations))
}

#[test]
fn agrees_with_clarabel_on_gait_size_instances() {
    let (mut worst_a, mut worst_l, mut max_it, mut sum_it, mut n) = (0.0_f64, 0.0_f64, 0, 0, 0);
    let (mut lower_active, mut upper_active) = (0usize, 0usize);
    for seed in 0..24u64 {
        let (mut model, mut frame) = static_opt_instance(500 + seed, 23, 92);
        let mut rng = SplitMix64(seed ^ 0x5EED);
        match seed % 4 {
            // as drawn: lower bounds active (mixed-sign arms)
            0 => {}
            // larger torques and lower upper bounds: some activations at the upper bound
            1 => {
                frame.generalized_forces[6..]
                    .iter_mut()
                    .for_each(|t| *t *= 3.0);
                model.max_activation = vec![0.6; 92];
            }
            // random weights and non-zero lower bounds
            2 => {
                model.weights = (0..92).map(|_| 0.5 + 2.0 * rng.uniform()).collect();
                model.min_activation = (0..92).map(|_| 0.02 * rng.uniform()).collect();
            }
            // six more root reserves, cheaper and bounded to [0, 0.05]: active on the roots
            // with τ > 5 N·m (upper) or τ < 0 (lower)
            _ => {
                for d in 0..6 {
                    let mut r = Reserve::new(d, 100.0);
                    r.min_control = 0.0;
                    r.max_control = 0.05;
                    r.weight = 0.5;
                    model.reserves.push(r);
                }
            }
        }
        let label = format!("seed {seed}");
        if let Some((da, dl, it)) = compare(&model, &frame, &label) {
            let r = static_optimization(&model, &frame, &SolverSettings::default()).unwrap();
            lower_active += r
                .activations
                .iter()
                .zip(&model.min_activation)
                .filter(|(a, l)| a == l)
                .count();
            upper_active += r
                .activations
                .iter()
                .zip(&model.max_activation)
                .filter(|(a, u)| a == u)
                .count();
            upper_active += r.reserve_controls.iter().filter(|u| **u == 0.05).count();
            worst_a = worst_a.max(da);
            worst_l = worst_l.max(dl);
            max_it = max_it.max(it);
            sum_it += it;
            n += 1;
        }
    }
    eprintln!(
        "{n} solved frames: max |a − a_clarabel| {worst_a:.2e}, max |Δλ|/‖λ‖ {worst_l:.2e}, active-set iterations mean {:.1} max {max_it}; bounds active: {lower_active} lower, {upper_active} upper",
        sum_it as f64 / n as f64
    );
    assert!(n >= 20, "{n}");
    assert!(lower_active > 0 && upper_active > 0);
}

#[test]
fn eye_size_frames_agree() {
    // 3 DOF, 6 muscles in antagonist pairs, bounds [0.01, 1], no reserves (the eye study's
    // shape), torques scaled up to 3× so that more bounds become active
    let (mut solved, mut worst_a, mut max_it) = (0, 0.0_f64, 0);
    for k in 0..40u64 {
        let (model, mut frame) = static_opt_eye_instance(k);
        let s = 1.0 + k as f64 / 20.0;
        frame.generalized_forces.iter_mut().for_each(|t| *t *= s);
        if let Some((da, _, it)) = compare(&model, &frame, &format!("eye frame {k}")) {
            solved += 1;
            worst_a = worst_a.max(da);
            max_it = max_it.max(it);
        }
    }
    eprintln!(
        "eye size: {solved}/40 frames solved, max |a − a_clarabel| {worst_a:.2e}, max {max_it} iterations"
    );
    assert!(solved >= 30, "{solved}");
}

#[test]
fn hands_over_to_clarabel_when_degenerate() {
    let (mut model, frame) = static_opt_instance(7, 23, 92);
    // a zero weight: not strictly convex, clarabel solves it
    model.weights[3] = 0.0;
    let r = static_optimization(&model, &frame, &SolverSettings::default()).unwrap();
    assert_eq!(r.method, QpMethod::Clarabel);
    let c = static_optimization(
        &model,
        &frame,
        &SolverSettings {
            qp_method: QpMethod::Clarabel,
            ..SolverSettings::default()
        },
    )
    .unwrap();
    assert_eq!(r, c);
    // a DOF that nothing reaches: with τ = 0 there it is redundant (dropped by the active
    // set: the 1-DOF closed form), with τ ≠ 0 infeasible (clarabel's certificate)
    let model = StaticOptModel::new(2, 2);
    let mut frame = StaticOptFrame {
        moment_arms: SparseMatrix::from_dense_row_major(2, 2, &[0.05, 0.02, 0.0, 0.0]).unwrap(),
        active_force: vec![1000.0, 1000.0],
        passive_force: vec![0.0, 0.0],
        generalized_forces: vec![10.0, 0.0],
        reserve_arms: None,
    };
    let r = static_optimization(&model, &frame, &SolverSettings::default()).unwrap();
    assert_eq!(r.method, QpMethod::ActiveSet);
    assert!((r.activations[0] - 500.0 / 2900.0).abs() < 1e-15, "{r:?}");
    assert!((r.activations[1] - 200.0 / 2900.0).abs() < 1e-15, "{r:?}");
    assert!(compare(&model, &frame, "empty DOF").is_some());
    frame.generalized_forces[1] = 1.0;
    let e = static_optimization(&model, &frame, &SolverSettings::default()).unwrap_err();
    assert!(matches!(e, OptimError::Infeasible { .. }), "{e}");
}

#[test]
fn infeasible_gait_frame_is_reported_as_clarabel_does() {
    // bounded reserves and root torques beyond their capacity
    let (mut model, mut frame) = static_opt_instance(11, 23, 92);
    for r in &mut model.reserves {
        r.min_control = -0.1;
        r.max_control = 0.1;
    }
    frame.generalized_forces[2] = 50.0; // reserve 2 reaches 10 N·m at most
    let fast = static_optimization(&model, &frame, &SolverSettings::default()).unwrap_err();
    let slow = static_optimization(
        &model,
        &frame,
        &SolverSettings {
            qp_method: QpMethod::Clarabel,
            ..SolverSettings::default()
        },
    )
    .unwrap_err();
    assert!(matches!(fast, OptimError::Infeasible { .. }), "{fast}");
    assert_eq!(fast, slow, "{fast} / {slow}");
    // unbounded reserves on the root: feasible again, solved by the active set
    model
        .reserves
        .extend((0..6).map(|d| Reserve::new(d, 100.0)));
    let r = static_optimization(&model, &frame, &SolverSettings::default()).unwrap();
    assert_eq!(r.method, QpMethod::ActiveSet);
    assert!(r.kkt.max() <= 1e-10, "{:?}", r.kkt);
}
