//! Criterion benches of the `optim` crate (issue 6 targets: gait2392-size static optimisation
//! under 0.5 ms per frame; 1190-wire × 155-DOF tension LP under 20 ms per frame on one core
//! and ≤ HiGHS's cold start on the same instance; batches scale ≥ 1.8× on 2 cores).
//!
//! Instances are the deterministic, physically shaped samples of `optim::sample` (random but
//! shaped like a musculoskeletal model: each wire spans 1–6 consecutive DOFs with moment arms
//! in ±0.05 m, f_max 100–3000 N, torques from random activations), not gait2392 itself:
//! * SO: 23 DOF, 92 muscles + 6 root reserves (`static_opt_instance(1, 23, 92)`), p = 2,
//!   by the default active-set method and by clarabel (`QpMethod::Clarabel`) on the same
//!   instance; and the eye-size SO frame (3 DOF, 6 muscles, `static_opt_eye_instance(1)`);
//! * tension LP/QP: 1190 wires × 155 DOF (`tension_instance(13, 1190, 155)`), the instance
//!   of the HiGHS fixture and of `scripts/bench/optim_highs.py`.
//!
//! Each iteration is a full per-frame solve: input validation, problem assembly (reusing one
//! builder) + solve (clarabel: setup + factorisation + iterations) + result extraction.
//!
//! Batch scaling: the same batches on local rayon pools of 1 and 2 threads (`in_pool`, built
//! once per sample outside the timed loop); the ratio of the two medians is the 2-core
//! speed-up.

use criterion::{Criterion, criterion_group, criterion_main};
use optim::batch::{current_threads, in_pool};
use optim::sample::{static_opt_eye_instance, static_opt_instance, tension_instance};
use optim::{
    ProblemBuilder, QpMethod, SolverSettings, StaticOptFrame, TensionFrame, TensionObjective,
    static_optimization_batch, static_optimization_with, tension_batch, tension_with,
};
use std::hint::black_box;
use std::time::Instant;

fn per_frame(c: &mut Criterion) {
    let settings = SolverSettings::default();
    let clarabel = SolverSettings {
        qp_method: QpMethod::Clarabel,
        ..SolverSettings::default()
    };
    let no_refine = SolverSettings {
        refinement_max_iter: 0,
        ..clarabel.clone()
    };
    let mut pb = ProblemBuilder::new(0);
    for (group, (model, frame)) in [
        ("so_gait2392_size_frame", static_opt_instance(1, 23, 92)),
        ("so_eye_size_frame", static_opt_eye_instance(1)),
    ] {
        let mut g = c.benchmark_group(group);
        for (name, s) in [
            ("active_set", &settings),
            ("clarabel", &clarabel),
            ("clarabel_no_refinement", &no_refine),
        ] {
            let r = static_optimization_with(&mut pb, &model, &frame, s);
            let expect = if name == "active_set" {
                QpMethod::ActiveSet
            } else {
                QpMethod::Clarabel
            };
            assert!(r.is_ok_and(|r| r.method == expect), "{group}/{name}");
            g.bench_function(name, |b| {
                b.iter(|| {
                    black_box(
                        static_optimization_with(&mut pb, &model, black_box(&frame), s)
                            .map(|r| r.objective),
                    )
                })
            });
        }
        g.finish();
    }

    let (tmodel, tframe) = tension_instance(13, 1190, 155);
    let mut g = c.benchmark_group("tension_1190x155");
    g.sample_size(20);
    // iterative refinement off: same certified tolerances (clarabel's termination test uses
    // the true residuals), fewer triangular solves per iteration
    let no_refine = SolverSettings {
        refinement_max_iter: 0,
        ..SolverSettings::default()
    };
    for (name, obj, s) in [
        ("lp_frame", TensionObjective::Linear, &settings),
        (
            "lp_frame_no_refinement",
            TensionObjective::Linear,
            &no_refine,
        ),
        ("qp_frame", TensionObjective::SumOfSquares, &settings),
    ] {
        assert!(tension_with(&mut pb, &tmodel, &tframe, obj, s).is_ok());
        g.bench_function(name, |b| {
            b.iter(|| {
                black_box(
                    tension_with(&mut pb, &tmodel, black_box(&tframe), obj, s).map(|r| r.objective),
                )
            })
        });
    }
    g.finish();
}

fn batch_scaling(c: &mut Criterion) {
    let settings = SolverSettings::default();
    let clarabel = SolverSettings {
        qp_method: QpMethod::Clarabel,
        ..SolverSettings::default()
    };
    // 64 SO frames (different instances of the same model size) and 8 tension-LP frames
    let (model, _) = static_opt_instance(1, 23, 92);
    let so_frames: Vec<StaticOptFrame> = (0..64)
        .map(|s| static_opt_instance(1000 + s, 23, 92).1)
        .collect();
    let (tmodel, _) = tension_instance(13, 1190, 155);
    let t_frames: Vec<TensionFrame> = (0..8)
        .map(|k| {
            let (_, mut f) = tension_instance(13, 1190, 155);
            let s = 1.0 + 0.01 * k as f64;
            f.tau.iter_mut().for_each(|t| *t *= s);
            f
        })
        .collect();
    let mut g = c.benchmark_group("batch");
    g.sample_size(10);
    // the pool is built once per sample (outside the timed part), as `in_pool` builds it
    let timed = |threads: usize, iters: u64, run: &(dyn Fn() -> usize + Sync)| {
        in_pool(threads, || {
            let start = Instant::now();
            for _ in 0..iters {
                black_box(run());
            }
            start.elapsed()
        })
        .unwrap_or_default()
    };
    for threads in [1usize, 2] {
        assert_eq!(in_pool(threads, current_threads).ok(), Some(threads));
        for (name, s) in [("active_set", &settings), ("clarabel", &clarabel)] {
            let run = || static_optimization_batch(&model, &so_frames, s).len();
            g.bench_function(format!("so_64_frames_{name}_{threads}_threads"), |b| {
                b.iter_custom(|iters| timed(threads, iters, &run))
            });
        }
        let run = || tension_batch(&tmodel, &t_frames, TensionObjective::Linear, &settings).len();
        g.bench_function(format!("tension_lp_8_frames_{threads}_threads"), |b| {
            b.iter_custom(|iters| timed(threads, iters, &run))
        });
    }
    g.finish();
}

criterion_group!(benches, per_frame, batch_scaling);
criterion_main!(benches);
