//! Criterion benches of the `muscle` crate (issue 4 targets: 1000 compliant-tendon equilibria
//! under 100 µs, 1000 rigid-tendon force evaluations under 10 µs, on one core).
//!
//! The 1000 muscles have deterministic quasi-random parameters in physiological ranges
//! (F₀ 200–2200 N, l₀ᴹ 0.04–0.16 m, lₛᵀ 0.02–0.37 m, α₀ 0–0.35 rad; no file I/O), at
//! musculotendon lengths lₛᵀ + (0.7…1.3)·l₀ᴹ cos α₀, speeds ±0.1 m/s, activations 0.05–0.95.
//! The loops sum the results so nothing is optimised away; before timing, the bench asserts
//! that all 1000 equilibria converge and all 1000 rigid-tendon forces evaluate.

use criterion::{Criterion, criterion_group, criterion_main};
use muscle::{
    CurveFamily, MillardCurves, MuscleParameters, Musculotendon, TendonCompliance, ThelenCurves,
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

fn benches(c: &mut Criterion) {
    bench_family(c, "degroote", &CurveFamily::default());
    bench_family(c, "thelen", &CurveFamily::Thelen(ThelenCurves::default()));
    bench_family(
        c,
        "millard",
        &CurveFamily::Millard(MillardCurves::default()),
    );
}

criterion_group!(muscle_benches, benches);
criterion_main!(muscle_benches);
