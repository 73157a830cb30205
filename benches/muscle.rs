//! Criterion benches of the `muscle` crate (issue 4 targets: 1000 compliant-tendon equilibria
//! under 100 µs, 1000 rigid-tendon force evaluations under 10 µs, on one core).
//!
//! The 1000 muscles have deterministic quasi-random parameters in physiological ranges
//! (F₀ 200–2200 N, l₀ᴹ 0.04–0.16 m, lₛᵀ 0.02–0.37 m, α₀ 0–0.35 rad; no file I/O), at
//! musculotendon lengths lₛᵀ + (0.7…1.3)·l₀ᴹ cos α₀, speeds ±0.1 m/s, activations 0.05–0.95.
//! The loops sum the results so nothing is optimised away; before timing, the bench asserts
//! that all 1000 equilibria converge and all 1000 rigid-tendon forces evaluate.
//!
//! Beside each per-muscle loop (cold- and warm-started equilibria, rigid-tendon forces), the
//! same 1000 muscles and states through the batch API ([`MuscleSet`]): cold-start
//! equilibria, warm-started equilibria (from the solution of the previous 10 ms step,
//! l_MT − v_MT·0.01 s) and rigid-tendon forces. The per-muscle loops are what the batch ran
//! before its De Groote lane kernels, so their ratio to the batch figures is the speed-up,
//! measured in one session. `muscle/floor` times
//! the transcendental functions alone (4 exp + 1 ln per muscle, the minimum of a De Groote
//! rigid-tendon force), the floor under the rigid-tendon figure.

use criterion::{Criterion, criterion_group, criterion_main};
use muscle::{
    CurveFamily, Equilibrium, EquilibriumSettings, MillardCurves, MuscleParameters, MuscleSet,
    Musculotendon, TendonCompliance, ThelenCurves,
};
use std::hint::black_box;

/// 1000 muscles of one curve family with deterministic, physiological parameters and states
/// (musculotendon length, speed, activation).
fn sample(curves: &CurveFamily) -> (Vec<Musculotendon>, Vec<[f64; 3]>) {
    let mut muscles = Vec::with_capacity(1000);
    let mut states = Vec::with_capacity(1000);
    for i in 0..1000_u32 {
        let t = f64::from(i);
        // quasi-random fractions in [0, 1)
        let q1 = (t * 0.618_033_988_749_895).fract();
        let q2 = (t * 0.754_877_666_246_693).fract();
        let q3 = (t * 0.569_840_290_998_053).fract();
        let parameters = MuscleParameters {
            max_isometric_force: 200.0 + 2000.0 * q1,
            optimal_fiber_length: 0.04 + 0.12 * q2,
            tendon_slack_length: 0.02 + 0.35 * q3,
            pennation_angle_at_optimal: 0.35 * q1,
            max_contraction_velocity: 10.0,
        };
        let Ok(m) = Musculotendon::new(format!("m{i}"), parameters, curves.clone()) else {
            continue;
        };
        let lmt = parameters.tendon_slack_length
            + parameters.optimal_fiber_length
                * parameters.pennation_angle_at_optimal.cos()
                * (0.7 + 0.6 * q2);
        states.push([lmt, 0.2 * (q3 - 0.5), 0.05 + 0.9 * q1]);
        muscles.push(m);
    }
    (muscles, states)
}

fn bench_family(c: &mut Criterion, label: &str, curves: &CurveFamily) {
    let (muscles, states) = sample(curves);
    assert_eq!(muscles.len(), 1000);
    for (m, s) in muscles.iter().zip(&states) {
        let eq = m.equilibrium(s[0], s[1], s[2]);
        assert!(
            matches!(eq, Ok(ref e) if e.status == muscle::EquilibriumStatus::Converged),
            "{label} {}: {eq:?}",
            m.name()
        );
        assert!(m.rigid_tendon_force(s[0], s[1], s[2]).is_ok());
    }
    c.bench_function(&format!("muscle/{label}/equilibrium_compliant_1000"), |b| {
        b.iter(|| {
            let mut sum = 0.0;
            for (m, s) in muscles.iter().zip(&states) {
                if let Ok(eq) = m.equilibrium(black_box(s[0]), black_box(s[1]), black_box(s[2])) {
                    sum += eq.tendon_force;
                }
            }
            black_box(sum)
        });
    });
    // the per-muscle warm start from the previous 10 ms step's solution (what the batch's
    // `equilibria_from` ran before the De Groote lanes)
    let settings = EquilibriumSettings::default();
    let previous: Vec<Equilibrium> = muscles
        .iter()
        .zip(&states)
        .map(|(m, s)| {
            m.equilibrium(s[0] - 0.01 * s[1], s[1], s[2])
                .expect("previous step")
        })
        .collect();
    c.bench_function(
        &format!("muscle/{label}/equilibrium_compliant_warm_1000"),
        |b| {
            b.iter(|| {
                let mut sum = 0.0;
                for ((m, s), p) in muscles.iter().zip(&states).zip(&previous) {
                    let guess = (s[0] - p.tendon_length).hypot(m.fiber_width());
                    if let Ok(eq) = m.equilibrium_from(
                        black_box(s[0]),
                        black_box(s[1]),
                        black_box(s[2]),
                        guess,
                        &settings,
                    ) {
                        sum += eq.tendon_force;
                    }
                }
                black_box(sum)
            });
        },
    );
    let rigid: Vec<Musculotendon> = muscles
        .iter()
        .cloned()
        .map(|m| m.with_tendon(TendonCompliance::Rigid))
        .collect();
    c.bench_function(&format!("muscle/{label}/force_rigid_1000"), |b| {
        b.iter(|| {
            let mut sum = 0.0;
            for (m, s) in rigid.iter().zip(&states) {
                if let Ok(f) =
                    m.rigid_tendon_force(black_box(s[0]), black_box(s[1]), black_box(s[2]))
                {
                    sum += f;
                }
            }
            black_box(sum)
        });
    });
}

fn bench_batch(c: &mut Criterion, label: &str, curves: &CurveFamily) {
    let (muscles, states) = sample(curves);
    let set = MuscleSet::new(muscles);
    let lengths: Vec<f64> = states.iter().map(|s| s[0]).collect();
    let speeds: Vec<f64> = states.iter().map(|s| s[1]).collect();
    let activations: Vec<f64> = states.iter().map(|s| s[2]).collect();
    let settings = EquilibriumSettings::default();
    let mut solved = vec![Equilibrium::default(); set.len()];
    set.equilibria(&lengths, &speeds, &activations, &settings, &mut solved)
        .unwrap_or_else(|e| panic!("{label}: {e}"));
    // the previous 10 ms step's solution, as the warm start
    let previous_lengths: Vec<f64> = states.iter().map(|s| s[0] - 0.01 * s[1]).collect();
    let mut previous = vec![Equilibrium::default(); set.len()];
    set.equilibria(
        &previous_lengths,
        &speeds,
        &activations,
        &settings,
        &mut previous,
    )
    .unwrap_or_else(|e| panic!("{label}: {e}"));
    let mut out = vec![Equilibrium::default(); set.len()];
    c.bench_function(&format!("muscle/{label}/batch_equilibria_1000"), |b| {
        b.iter(|| {
            let r = set.equilibria(
                black_box(&lengths),
                black_box(&speeds),
                black_box(&activations),
                &settings,
                &mut out,
            );
            black_box((r.is_ok(), &out));
        });
    });
    c.bench_function(&format!("muscle/{label}/batch_equilibria_warm_1000"), |b| {
        b.iter(|| {
            out.copy_from_slice(&previous);
            let r = set.equilibria_from(
                black_box(&lengths),
                black_box(&speeds),
                black_box(&activations),
                &settings,
                &mut out,
            );
            black_box((r.is_ok(), &out));
        });
    });
    let rigid = MuscleSet::new(
        set.muscles()
            .iter()
            .cloned()
            .map(|m| m.with_tendon(TendonCompliance::Rigid))
            .collect(),
    );
    let mut forces = vec![0.0; set.len()];
    c.bench_function(&format!("muscle/{label}/batch_force_rigid_1000"), |b| {
        b.iter(|| {
            let r = rigid.rigid_tendon_forces(
                black_box(&lengths),
                black_box(&speeds),
                black_box(&activations),
                &mut forces,
            );
            black_box((r.is_ok(), &forces));
        });
    });
}

/// 4 exp + 1 ln on 1000 independent arguments: the transcendental floor of a De Groote
/// rigid-tendon force (three Gaussians of f_L, the exponential of f_PE, the log of f_V).
fn bench_floor(c: &mut Criterion) {
    let xs: Vec<f64> = (0..1000).map(|i| 0.4 + 0.0012 * f64::from(i)).collect();
    c.bench_function("muscle/floor/4exp_1ln_1000", |b| {
        b.iter(|| {
            let mut sum = 0.0;
            for &x in black_box(&xs) {
                sum += (-0.5 * x * x).exp()
                    + (-2.0 * x).exp()
                    + (-4.0 * x * x).exp()
                    + (6.7 * x).exp()
                    + (x + 1.5).ln();
            }
            black_box(sum)
        });
    });
}

fn benches(c: &mut Criterion) {
    for (label, curves) in [
        ("degroote", CurveFamily::default()),
        ("thelen", CurveFamily::Thelen(ThelenCurves::default())),
        ("millard", CurveFamily::Millard(MillardCurves::default())),
    ] {
        bench_family(c, label, &curves);
        bench_batch(c, label, &curves);
    }
    bench_floor(c);
}

criterion_group!(muscle_benches, benches);
criterion_main!(muscle_benches);
