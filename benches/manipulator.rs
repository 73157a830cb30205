//! Study C (manipulator): each bundled configuration simulated over its full 0.145 s
//! (generalized-α, h = 1e-4 s, 1450 steps; static equilibrium start; torques by
//! constrained dynamics at every 0.5 ms sample), one bench per configuration, and the four
//! run in parallel as `sinew manipulator` does.
#![allow(missing_docs)]

use apps::manipulator::config::BUNDLED;
use apps::manipulator::{BuildOptions, ManipulatorConfig, simulate_config};
use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;

fn benches(c: &mut Criterion) {
    let cfgs: Vec<(ManipulatorConfig, String)> = BUNDLED
        .iter()
        .map(|(f, t)| {
            (
                ManipulatorConfig::from_toml(f, t).expect("bundled"),
                (*f).to_string(),
            )
        })
        .collect();
    let mut g = c.benchmark_group("manipulator");
    g.sample_size(10);
    for (cfg, file) in &cfgs {
        g.bench_function(cfg.name.as_str(), |b| {
            b.iter(|| {
                black_box(
                    simulate_config(cfg, file, BuildOptions::default(), cfg.simulation.duration)
                        .expect("run"),
                )
            })
        });
    }
    g.bench_function("all_four_parallel", |b| {
        b.iter(|| {
            std::thread::scope(|s| {
                let handles: Vec<_> = cfgs
                    .iter()
                    .map(|(cfg, file)| {
                        s.spawn(move || {
                            simulate_config(
                                cfg,
                                file,
                                BuildOptions::default(),
                                cfg.simulation.duration,
                            )
                            .expect("run")
                        })
                    })
                    .collect();
                for h in handles {
                    black_box(h.join().expect("thread"));
                }
            })
        })
    });
    g.finish();
}

criterion_group!(group, benches);
criterion_main!(group);
