//! flexbody: whole simulations with the generalized-α and BDF integrators.
//! * `flexible_pendulum_10el`: the Exudyn cross-check model
//!   (`assets/reference/flexbody/flexible_pendulum.model.json`: 10 Timoshenko elements, 33
//!   coordinates, 2 constraints), h = 5e-4 s, 1 s (2000 steps) — the same model, elements and
//!   steps as `scripts/reference/flexbody_exudyn_pendulum.py`; `scripts/bench/flexbody_exudyn.py`
//!   prints the ratio.
//! * `rigid_pendulum_1s`: one rigid body, h = 1e-3 s, 1000 steps.
//! * `andrews_bdf_0.03s`: Andrews' squeezing mechanism (7 bodies, 21 coordinates, 20
//!   constraints; Bari test set) to t = 0.03 s with BDF at rtol = atol = ANDREWS_TOL, the
//!   tolerance at which `crates/flexbody/tests/andrews.rs` measures ≥ 8 digits in every angle.
//! * `crank_bdf_0.1s`: Simeon's flexible slider-crank (Bari test set `crank`, the test set's
//!   own 7-coordinate modal model, 3 constraints) to t = 0.1 s with BDF at rtol = CRANK_RTOL,
//!   atol = CRANK_ATOL, the tolerances at which `crates/flexbody/tests/crank.rs` measures
//!   ≥ 6 digits in y₁…y₇ against the test set's reference.
#![allow(missing_docs)]

use criterion::{Criterion, criterion_group, criterion_main};
use flexbody::*;
use std::hint::black_box;

const ANDREWS_TOL: f64 = 1e-10;
const CRANK_RTOL: f64 = 1e-10;
const CRANK_ATOL: f64 = 1e-14;

const PENDULUM: &str = include_str!("../assets/reference/flexbody/flexible_pendulum.model.json");

fn run(model: &Model, h: f64, t_end: f64) -> Solution {
    let (q, v) = model.initial_state();
    let s0 = consistent_state(model, &q, &v, 0.0).expect("consistent");
    let mut settings = GeneralizedAlpha::new(h, 0.9);
    settings.output_every = 100;
    simulate(model, &settings, &s0, t_end).expect("simulate")
}

fn benches(c: &mut Criterion) {
    let desc: ModelDescription = serde_json::from_str(PENDULUM).expect("fixture");
    let model = Model::new(desc).expect("model");
    let mut g = c.benchmark_group("flexbody");
    g.sample_size(10);
    g.bench_function("flexible_pendulum_10el", |b| {
        b.iter(|| black_box(run(&model, 5e-4, 1.0)))
    });
    let rigid = Model::new(ModelDescription {
        bodies: vec![Body::Rigid(RigidBody {
            name: "rod".into(),
            mass: 1.0,
            inertia: 1.0 / 12.0,
            position: [0.5, 0.0],
            angle: 0.0,
            velocity: [0.0, 0.0],
            angular_velocity: 0.0,
        })],
        constraints: vec![Constraint {
            name: "pin".into(),
            kind: ConstraintKind::Revolute {
                a: Marker::ground(0.0, 0.0),
                b: Marker::local(0, -0.5, 0.0),
            },
        }],
        forces: vec![],
        gravity: [0.0, -9.81],
    })
    .expect("model");
    g.bench_function("rigid_pendulum_1s", |b| {
        b.iter(|| black_box(run(&rigid, 1e-3, 1.0)))
    });
    let andrews = Model::new(flexbody::benchmarks::andrews(
        flexbody::benchmarks::ANDREWS_INITIAL_ANGLES,
    ))
    .expect("model");
    let (q, v) = andrews.initial_state();
    let s0 = consistent_state(&andrews, &q, &v, 0.0).expect("consistent");
    let mut bdf = Bdf::new(ANDREWS_TOL, ANDREWS_TOL);
    bdf.output_every = usize::MAX;
    g.bench_function("andrews_bdf_0.03s", |b| {
        b.iter(|| black_box(simulate(&andrews, &bdf, &s0, 0.03).expect("simulate")))
    });
    let crank = flexbody::benchmarks::crank::ModalSliderCrank::test_set();
    let c0 = crank.initial_state().expect("consistent");
    let mut bdf = Bdf::new(CRANK_RTOL, CRANK_ATOL);
    bdf.output_every = usize::MAX;
    bdf.max_steps = 1_000_000;
    g.bench_function("crank_bdf_0.1s", |b| {
        b.iter(|| black_box(bdf.integrate_system(&crank, &c0, 0.1).expect("integrate")))
    });
    g.finish();
}

criterion_group!(group, benches);
criterion_main!(group);
