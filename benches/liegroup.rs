//! liegroup primitives side by side with the equivalent nalgebra primitives, in one run.
//!
//! Each benchmark maps a batch of 256 random inputs (angles spread over (0, 3) rad), every
//! result passed through `black_box`, so the figures are per batch;
//! `scripts/bench/liegroup.sh` prints per-call medians and the ratios ours/nalgebra.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use liegroup::integrators::{
    CrouchGrossman3, FreeBody, Lgvi, RigidBody, RigidBodyState, Rkmk4, integrate,
};
use liegroup::{CubicBSpline, SE3, SO3};
use nalgebra::{Isometry3, Point3, UnitQuaternion, Vector3, Vector6};
use std::hint::black_box;

const N: usize = 256;

fn inputs() -> (Vec<Vector3<f64>>, Vec<Vector3<f64>>) {
    // SplitMix64, deterministic
    let mut s = 0x1234_5678_u64;
    let mut next = || {
        s = s.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = s;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    let phis = (0..N)
        .map(|_| Vector3::new(next(), next(), next()).normalize() * (1.5 + 1.5 * next()))
        .collect();
    let pts = (0..N)
        .map(|_| Vector3::new(next(), next(), next()))
        .collect();
    (phis, pts)
}

/// Applies `f` to every input, keeping every result alive.
fn each<T, R>(xs: &[T], f: impl Fn(&T) -> R) {
    for x in xs {
        black_box(f(black_box(x)));
    }
}

fn so3(c: &mut Criterion) {
    let (phis, pts) = inputs();
    let ours: Vec<SO3> = phis.iter().map(SO3::exp).collect();
    let theirs: Vec<UnitQuaternion<f64>> = phis
        .iter()
        .map(|p| UnitQuaternion::from_scaled_axis(*p))
        .collect();
    let our_pairs: Vec<(SO3, SO3)> = ours.windows(2).map(|w| (w[0], w[1])).collect();
    let their_pairs: Vec<_> = theirs.windows(2).map(|w| (w[0], w[1])).collect();
    let our_acts: Vec<_> = ours.iter().copied().zip(pts.iter().copied()).collect();
    let their_acts: Vec<_> = theirs.iter().copied().zip(pts.iter().copied()).collect();
    let mut g = c.benchmark_group("so3");
    g.bench_function(BenchmarkId::new("exp", "sinew"), |b| {
        b.iter(|| each(&phis, SO3::exp))
    });
    g.bench_function(BenchmarkId::new("exp", "nalgebra"), |b| {
        b.iter(|| each(&phis, |p| UnitQuaternion::from_scaled_axis(*p)))
    });
    g.bench_function(BenchmarkId::new("log", "sinew"), |b| {
        b.iter(|| each(&ours, SO3::log))
    });
    g.bench_function(BenchmarkId::new("log", "nalgebra"), |b| {
        b.iter(|| each(&theirs, UnitQuaternion::scaled_axis))
    });
    g.bench_function(BenchmarkId::new("compose", "sinew"), |b| {
        b.iter(|| each(&our_pairs, |(x, y)| *x * *y))
    });
    g.bench_function(BenchmarkId::new("compose", "nalgebra"), |b| {
        b.iter(|| each(&their_pairs, |(x, y)| x * y))
    });
    g.bench_function(BenchmarkId::new("act", "sinew"), |b| {
        b.iter(|| each(&our_acts, |(r, p)| r.act(p)))
    });
    g.bench_function(BenchmarkId::new("act", "nalgebra"), |b| {
        b.iter(|| each(&their_acts, |(r, p)| r * p))
    });
    g.finish();
}

fn se3(c: &mut Criterion) {
    let (phis, pts) = inputs();
    let xis: Vec<Vector6<f64>> = phis
        .iter()
        .zip(&pts)
        .map(|(p, t)| Vector6::new(t.x, t.y, t.z, p.x, p.y, p.z))
        .collect();
    let parts: Vec<(Vector3<f64>, Vector3<f64>)> =
        pts.iter().copied().zip(phis.iter().copied()).collect();
    let ours: Vec<SE3> = xis.iter().map(SE3::exp).collect();
    let theirs: Vec<Isometry3<f64>> = ours.iter().map(SE3::to_isometry).collect();
    let our_pairs: Vec<(SE3, SE3)> = ours.windows(2).map(|w| (w[0], w[1])).collect();
    let their_pairs: Vec<_> = theirs.windows(2).map(|w| (w[0], w[1])).collect();
    let our_acts: Vec<_> = ours.iter().copied().zip(pts.iter().copied()).collect();
    let their_acts: Vec<_> = theirs
        .iter()
        .copied()
        .zip(pts.iter().map(|p| Point3::from(*p)))
        .collect();
    let mut g = c.benchmark_group("se3");
    // nalgebra has no SE(3) exp/log: the nearest primitives build an isometry from a
    // rotation vector and a translation, and read them back
    g.bench_function(BenchmarkId::new("exp", "sinew"), |b| {
        b.iter(|| each(&xis, SE3::exp))
    });
    g.bench_function(BenchmarkId::new("exp", "nalgebra"), |b| {
        b.iter(|| each(&parts, |(t, p)| Isometry3::new(*t, *p)))
    });
    g.bench_function(BenchmarkId::new("log", "sinew"), |b| {
        b.iter(|| each(&ours, SE3::log))
    });
    g.bench_function(BenchmarkId::new("log", "nalgebra"), |b| {
        b.iter(|| {
            each(&theirs, |x| {
                (x.rotation.scaled_axis(), x.translation.vector)
            })
        })
    });
    g.bench_function(BenchmarkId::new("compose", "sinew"), |b| {
        b.iter(|| each(&our_pairs, |(x, y)| *x * *y))
    });
    g.bench_function(BenchmarkId::new("compose", "nalgebra"), |b| {
        b.iter(|| each(&their_pairs, |(x, y)| x * y))
    });
    g.bench_function(BenchmarkId::new("act", "sinew"), |b| {
        b.iter(|| each(&our_acts, |(x, p)| x.act(p)))
    });
    g.bench_function(BenchmarkId::new("act", "nalgebra"), |b| {
        b.iter(|| each(&their_acts, |(x, p)| x * p))
    });
    g.finish();
}

/// Spline evaluation with analytic body velocity and acceleration, at 256 random times on a
/// 65-control-point spline (the target: under 150 ns per SO(3) evaluation).
fn spline(c: &mut Criterion) {
    let (phis, pts) = inputs();
    let rot: Vec<SO3> = phis.iter().take(65).map(|p| SO3::exp(&(p * 0.3))).collect();
    let poses: Vec<SE3> = rot
        .iter()
        .zip(&pts)
        .map(|(r, t)| SE3::new(*r, *t))
        .collect();
    let so3 = CubicBSpline::new(0.0, 0.1, rot).expect("valid spline");
    let se3 = CubicBSpline::new(0.0, 0.1, poses).expect("valid spline");
    let end = so3.end_time();
    let times: Vec<f64> = pts.iter().map(|p| (0.5 + 0.5 * p.x) * end).collect();
    let mut g = c.benchmark_group("spline");
    g.bench_function(BenchmarkId::new("evaluate", "so3"), |b| {
        b.iter(|| each(&times, |t| so3.evaluate(*t)))
    });
    g.bench_function(BenchmarkId::new("evaluate", "se3"), |b| {
        b.iter(|| each(&times, |t| se3.evaluate(*t)))
    });
    g.finish();
}

/// 100 steps (h = 0.01 s) of the free rigid body I = diag(2, 1, 2/3) from
/// m₀ = (cos 1.1, 0, sin 1.1), for each integrator.
fn integrators(c: &mut Criterion) {
    let body = RigidBody::from_principal_moments(Vector3::new(2.0, 1.0, 2.0 / 3.0))
        .expect("valid inertia");
    let m0 = Vector3::new(1.1_f64.cos(), 0.0, 1.1_f64.sin());
    let state = RigidBodyState::new(SO3::identity(), body.angular_velocity_from_momentum(&m0));
    let mut g = c.benchmark_group("integrators");
    g.bench_function(BenchmarkId::new("100_steps", "lgvi"), |b| {
        b.iter(|| {
            integrate(
                &Lgvi::default(),
                &body,
                &FreeBody,
                0.0,
                black_box(&state),
                0.01,
                100,
            )
        })
    });
    g.bench_function(BenchmarkId::new("100_steps", "rkmk4"), |b| {
        b.iter(|| integrate(&Rkmk4, &body, &FreeBody, 0.0, black_box(&state), 0.01, 100))
    });
    g.bench_function(BenchmarkId::new("100_steps", "cg3"), |b| {
        b.iter(|| {
            integrate(
                &CrouchGrossman3,
                &body,
                &FreeBody,
                0.0,
                black_box(&state),
                0.01,
                100,
            )
        })
    });
    g.finish();
}

criterion_group!(benches, so3, se3, spline, integrators);
criterion_main!(benches);
