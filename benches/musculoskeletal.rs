//! Criterion benches of `musculoskeletal` (issue 12 target: all 520 muscle lengths and the
//! full moment-arm matrix of the full-body model at one pose under 1 ms on one core).
//!
//! Inputs: the bundled `cyclistFullBodyMuscle.osim` (80 bodies, 171 coordinates, 520 muscles,
//! OpenSim-classic wrapping, the default) at its default pose and at pose 1 of the OpenSim
//! fixture; gait2392 (92 muscles, 23 coordinates) at its default pose.
//!
//! Static optimisation (issue 13): the whole gait2392 subject01_walk1 example (151 frames,
//! 92 muscles + 6 residuals, measured ground forces; OpenSim's setup) from the parsed model,
//! motion and loads: spline fitting of coordinates and speeds plus every frame's QP.
//!
//! GCV splines: quintic fits (error variance 0, OpenSim's `GCVSplineSet(5, …)`) of every
//! coordinate column of subject01_walk1 — the IK result `subject01_walk1_ik.mot` (211 rows) and
//! the SO input `subject01_walk1_Kinematics.sto` (1500 rows), 23 columns each.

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

fn static_optimization(c: &mut Criterion) {
    use musculoskeletal::motion::Storage;
    use musculoskeletal::static_optimization::{StaticOptimizationOptions, static_optimization};
    let dir = format!("{ROOT}assets/opensim/gait2392/so/");
    let model = Model::import(format!("{dir}subject01_simbody_adjusted.osim")).unwrap();
    let motion = Storage::from_file(format!("{dir}subject01_walk1_Kinematics.sto")).unwrap();
    let mut actuators = model.description().actuators.clone();
    let (reserves, _) = musculoskeletal::osim::read_force_set(format!(
        "{dir}gait2392_SO_weak_Residual_Actuators.xml"
    ))
    .unwrap();
    actuators.extend(reserves);
    let loads = apps::loads::LoadSource::new(
        &model,
        Some(std::path::Path::new(&format!("{dir}foot_floor_loads.xml"))),
    )
    .unwrap();
    let options = StaticOptimizationOptions {
        time_range: Some((0.5, 1.999)),
        step_interval: 10,
        ..StaticOptimizationOptions::default()
    };
    let mut g = c.benchmark_group("static_optimization");
    g.sample_size(10);
    g.bench_function("gait2392/subject01_walk1/151_frames", |b| {
        b.iter(|| {
            static_optimization(
                &model,
                &actuators,
                &motion,
                &|t, q| loads.at(&model, t, q),
                &options,
                &|_| {},
            )
            .unwrap()
            .max_torque_error
        })
    });
    g.finish();
}

fn gcv_splines(c: &mut Criterion) {
    use musculoskeletal::motion::{GcvSplineSet, Storage};
    let mut g = c.benchmark_group("gcv_spline");
    for (name, file) in [
        ("subject01_walk1_ik/211x23", "subject01_walk1_ik.mot"),
        (
            "subject01_walk1_Kinematics/1500x23",
            "so/subject01_walk1_Kinematics.sto",
        ),
    ] {
        let table = Storage::from_file(format!("{ROOT}assets/opensim/gait2392/{file}")).unwrap();
        g.bench_function(format!("{name}/quintic_all_columns"), |b| {
            b.iter(|| GcvSplineSet::fit(5, &table).unwrap().splines[0].smoothing_parameter)
        });
    }
    g.finish();
}

criterion_group!(benches, paths, static_optimization, gcv_splines);
criterion_main!(benches);
