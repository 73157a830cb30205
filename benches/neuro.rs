//! Criterion benches of `neuro`: FastICA at the study's size (1190 wires × 1344 frames → 94
//! components) and 200 training epochs of the 94 → 94 → 1190 masked network on 338 frames.
#![allow(missing_docs)]

use criterion::{Criterion, criterion_group, criterion_main};
use neuro::faer::Mat;
use neuro::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// 1190 × 1344 mixture of 120 Laplace/uniform sources with 1 % noise.
fn tensions() -> Mat<f64> {
    let (p, n, m) = (1190, 1344, 120);
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let s = Mat::from_fn(m, n, |i, _| {
        let u: f64 = rng.random();
        if i % 2 == 0 {
            let v = u - 0.5;
            -v.signum() * (1.0 - 2.0 * v.abs()).max(f64::MIN_POSITIVE).ln()
        } else {
            2.0 * u - 1.0
        }
    });
    let a = gaussian_matrix(p, m, 2);
    let noise = gaussian_matrix(p, n, 3);
    let mut x = &a * &s;
    for j in 0..n {
        for i in 0..p {
            x[(i, j)] += 0.01 * noise[(i, j)];
        }
    }
    x
}

/// 94 rami × 1190 wires, 1–3 rami per wire.
fn innervation() -> Connectivity {
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let mut pairs = Vec::new();
    for w in 0..1190 {
        let first = rng.random_range(0..94);
        for c in 0..rng.random_range(1..=3usize) {
            pairs.push(((first + c) % 94, w));
        }
    }
    Connectivity::from_pairs(94, 1190, &pairs).unwrap()
}

fn bench_fastica(c: &mut Criterion) {
    let x = tensions();
    let settings = FastIcaSettings {
        n_components: Some(94),
        ..Default::default()
    };
    let mut g = c.benchmark_group("neuro_fastica");
    g.sample_size(10);
    g.bench_function("whiten_1190x1344_to_94", |b| {
        b.iter(|| whiten(x.as_ref(), 94, &settings.whitening).unwrap())
    });
    g.bench_function("fast_ica_1190x1344_to_94", |b| {
        b.iter(|| fast_ica(x.as_ref(), &settings).unwrap())
    });
    g.finish();
}

fn bench_network(c: &mut Criterion) {
    let (nin, t) = (94, 338);
    let mask = innervation();
    let x = Mat::from_fn(nin, t, |i, j| {
        ((j as f64) * 0.05 * (1.0 + 0.03 * i as f64)).sin()
    });
    let teacher =
        MaskedNetwork::new(nin, mask.clone(), Activation::Tanh, Activation::Linear, 5).unwrap();
    let y = teacher.predict(x.as_ref()).unwrap();
    let set = TrainingSet::new(x.as_ref(), y.as_ref()).unwrap();
    let net0 = MaskedNetwork::new(nin, mask, Activation::Tanh, Activation::Linear, 6).unwrap();
    let mut g = c.benchmark_group("neuro_network");
    g.sample_size(10);
    let mut data = NetworkData::new(&net0, t);
    let mut grad = vec![0.0; net0.nparam()];
    g.bench_function("loss_and_gradient_94x94x1190_338", |b| {
        b.iter(|| {
            net0.loss_and_gradient(&set, &mut data, 0.0, &mut grad)
                .unwrap()
        })
    });
    for (name, optimizer) in [
        (
            "train_adam_200_epochs_94x94x1190_338",
            Optimizer::Adam(AdamSettings::default()),
        ),
        (
            "train_lbfgs_200_epochs_94x94x1190_338",
            Optimizer::Lbfgs(LbfgsSettings::default()),
        ),
    ] {
        let settings = TrainSettings {
            optimizer,
            epochs: 200,
            grad_tol: 0.0,
            ..Default::default()
        };
        g.bench_function(name, |b| {
            b.iter(|| {
                let mut net = net0.clone();
                train(&mut net, &set, &settings).unwrap()
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench_fastica, bench_network);
criterion_main!(benches);
