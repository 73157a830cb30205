//! Criterion benches of `musculoskeletal` (issue 12 target: all 520 muscle lengths and the
//! full moment-arm matrix of the full-body model at one pose under 1 ms on one core).
//!
//! Inputs: the bundled `cyclistFullBodyMuscle.osim` (80 bodies, 171 coordinates, 520 muscles,
//! OpenSim-classic wrapping, the default) at its default pose and at pose 1 of the OpenSim
//! fixture; gait2392 (92 muscles, 23 coordinates) at its default pose.

use criterion::{Criterion, criterion_group, criterion_main};
use musculoskeletal::{Model, PathData, WrapMode};

const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/");

fn paths(c: &mut Criterion) {
    let full = Model::import(format!(
        "{ROOT}assets/opensim/fullbody/cyclistFullBodyMuscle.osim"
    ))
    .unwrap();
    let gait = Model::import(format!(
        "{ROOT}assets/opensim/gait2392/subject01_simbody.osim"
    ))
    .unwrap();
    let mut g = c.benchmark_group("musculoskeletal");
    for (name, model) in [("fullbody520", &full), ("gait2392", &gait)] {
        let q = model.default_coordinates();
        for mode in [WrapMode::OpenSim, WrapMode::Geodesic] {
            let mut data = PathData::new(model);
            data.wrap_mode = mode;
            g.bench_function(format!("{name}/lengths/{mode:?}"), |b| {
                b.iter(|| model.muscle_lengths(&mut data, &q).unwrap()[0])
            });
            g.bench_function(format!("{name}/lengths+moment_arms/{mode:?}"), |b| {
                b.iter(|| model.moment_arms(&mut data, &q).unwrap()[(0, 0)])
            });
        }
    }
    g.finish();
}

criterion_group!(benches, paths);
criterion_main!(benches);
