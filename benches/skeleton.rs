//! skeleton algorithms on the 155-DOF tree (free-flyer + 21 spherical + 86 revolute, the
//! Pinocchio fixture model `assets/reference/skeleton/skeleton155.model.json`) and on the
//! nv-32 humanoid. One call per iteration, random state from the shared SplitMix64 stream.
//! `scripts/bench/skeleton_pinocchio.sh` runs this and Pinocchio's Python bindings on the
//! same models and prints ratios.

use criterion::{Criterion, criterion_group, criterion_main};
use skeleton::sample::{Rng, random_configuration};
use skeleton::*;
use std::hint::black_box;

const SKELETON155: &str = include_str!("../assets/reference/skeleton/skeleton155.model.json");
const HUMANOID32: &str = include_str!("../assets/reference/skeleton/humanoid32.model.json");

fn bench_model(c: &mut Criterion, name: &str, json: &str) {
    let model = Model::from_json(json).expect("fixture model");
    let mut data = Data::new(&model);
    let mut rng = Rng::new(1155);
    let q = random_configuration(&model, &mut rng);
    let v = rng.vector(model.nv(), -1.0, 1.0);
    let a = rng.vector(model.nv(), -1.0, 1.0);
    let tau = rng.vector(model.nv(), -10.0, 10.0);
    c.bench_function(&format!("{name}_rnea"), |b| {
        b.iter(|| {
            rnea(
                &model,
                &mut data,
                black_box(&q),
                black_box(&v),
                black_box(&a),
            )
            .expect("rnea");
        })
    });
    c.bench_function(&format!("{name}_crba"), |b| {
        b.iter(|| {
            crba(&model, &mut data, black_box(&q)).expect("crba");
        })
    });
    c.bench_function(&format!("{name}_aba"), |b| {
        b.iter(|| {
            aba(
                &model,
                &mut data,
                black_box(&q),
                black_box(&v),
                black_box(&tau),
            )
            .expect("aba");
        })
    });
    c.bench_function(&format!("{name}_crba_ldlt"), |b| {
        b.iter(|| {
            crba(&model, &mut data, black_box(&q)).expect("crba");
            ldlt_factor(&model, &mut data).expect("ldlt");
        })
    });
    c.bench_function(&format!("{name}_joint_jacobians"), |b| {
        b.iter(|| {
            compute_joint_jacobians(&model, &mut data, black_box(&q)).expect("jacobians");
        })
    });
}

fn skeleton155(c: &mut Criterion) {
    bench_model(c, "skeleton155", SKELETON155);
}

fn humanoid32(c: &mut Criterion) {
    bench_model(c, "humanoid32", HUMANOID32);
}

criterion_group!(benches, skeleton155, humanoid32);
criterion_main!(benches);
