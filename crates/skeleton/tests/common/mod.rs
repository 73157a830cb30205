//! Shared helpers for the skeleton tests: sample models and random states.
#![allow(dead_code)]

use nalgebra::DVector;
use skeleton::sample::{Rng, humanoid_random, mixed_random, random_configuration};
use skeleton::{Model, integrate};

/// The test models: two humanoid-like ones and two mixed trees with every joint kind.
pub fn models() -> Vec<Model> {
    vec![
        Model::new(humanoid_random(1)).unwrap(),
        Model::new(humanoid_random(2)).unwrap(),
        Model::new(mixed_random(3, 20)).unwrap(),
        Model::new(mixed_random(4, 35)).unwrap(),
    ]
}

/// (q, v, a) random state; the first state of each model has v = 0.
pub fn state(model: &Model, rng: &mut Rng, k: usize) -> (DVector<f64>, DVector<f64>, DVector<f64>) {
    let q = random_configuration(model, rng);
    let v = if k == 0 {
        DVector::zeros(model.nv())
    } else {
        rng.vector(model.nv(), -1.0, 1.0)
    };
    let a = rng.vector(model.nv(), -1.0, 1.0);
    (q, v, a)
}

/// q ⊕ v·dt (allocates; tests only).
pub fn plus(model: &Model, q: &DVector<f64>, v: &DVector<f64>, dt: f64) -> DVector<f64> {
    let mut out = q.clone();
    integrate(model, q, v, dt, &mut out).unwrap();
    out
}

/// ‖a − b‖∞ / max(‖b‖∞, floor).
pub fn rel(a: &DVector<f64>, b: &DVector<f64>, floor: f64) -> f64 {
    (a - b).amax() / b.amax().max(floor)
}

/// Prints a measured worst error (shown with `cargo test -- --nocapture`).
#[allow(clippy::print_stderr)]
pub fn note(what: &str, worst: f64) {
    eprintln!("{what}: worst {worst:.2e}");
}
