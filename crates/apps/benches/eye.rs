//! Criterion benches of study A (issue 7 targets: the whole study — moment-arm grids, ten
//! saccades at 1 kHz, static optimisation in both force conventions, forward check — under
//! 2 s on 2 cores; inverse dynamics + static optimisation under 20 µs per frame).
//!
//! * `eye_study_total`: `apps::eye::run` with no output directory (files not written).
//! * `eye_so_frame`: one frame (the peak-velocity frame of the 15° saccade) of inverse
//!   dynamics on SO(3), the six muscle paths, the Millard force maps and the clarabel QP.
//! * `eye_paths`: the six wrapped paths with their gradients at one orientation.

use apps::eye::{
    BUNDLED_MODEL_JSON, DynamicsWorkspace, EyeModel, EyeOptions, EyePlant, ForceConvention,
    InsertionHandling, PathData, SaccadePlan, inverse_dynamics_and_static_optimization, motion,
};
use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;

fn benches(c: &mut Criterion) {
    let model: EyeModel = serde_json::from_str(BUNDLED_MODEL_JSON).expect("bundled model");
    let plant = EyePlant::new(&model, InsertionHandling::AsModelled).expect("plant");
    let planned = motion::plan(&plant, &SaccadePlan::default()).expect("plan");
    let s = planned.saccades[0];
    let peak = planned
        .frames
        .iter()
        .filter(|f| f.t >= s.onset && f.t <= s.onset + s.duration)
        .max_by(|a, b| a.omega.norm().total_cmp(&b.omega.norm()))
        .copied()
        .expect("frame");
    let mut ws = DynamicsWorkspace::new(&plant).expect("workspace");
    c.bench_function("eye_so_frame", |b| {
        b.iter(|| {
            black_box(
                inverse_dynamics_and_static_optimization(
                    &plant,
                    black_box(&peak),
                    ForceConvention::Physical,
                    0.0,
                    &mut ws,
                )
                .map(|d| d.activations[1]),
            )
        })
    });
    let mut data = PathData::new(&plant);
    c.bench_function("eye_paths", |b| {
        b.iter(|| {
            plant
                .evaluate_paths(black_box(&peak.rotation), &mut data)
                .ok();
            black_box(data.states[1].length)
        })
    });
    let mut group = c.benchmark_group("eye_study");
    group.sample_size(10);
    group.bench_function("eye_study_total", |b| {
        b.iter(|| {
            black_box(apps::eye::run(&EyeOptions::default()).map(|s| s.forward_max_error_deg))
        })
    });
    group.finish();
}

criterion_group!(eye, benches);
criterion_main!(eye);
