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

/// Study B's tension inverse dynamics (`musculoskeletal::tensions`, contact QP + relaxed LP) on
/// the full-body model driven by walk3d, every 50th frame (27 frames, so a sample is a few
/// seconds), at the model's size (520 wires) and scaled to the paper's 1190 wires by splitting
/// the 335 strongest muscles into three strands each (F₀/3 per strand, same path):
/// 520 − 335 + 3·335 = 1190.
fn tensions(c: &mut Criterion) {
    use musculoskeletal::motion::Storage;
    use musculoskeletal::tensions::{TensionOptions, tension_analysis};
    let full = Model::import(format!(
        "{ROOT}assets/opensim/fullbody/cyclistFullBodyMuscle.osim"
    ))
    .unwrap();
    let mut desc = full.description().clone();
    let mut order: Vec<usize> = (0..desc.muscles.len()).collect();
    let f0 = |m: &musculoskeletal::osim::MuscleDescription| m.spec.parameters.max_isometric_force;
    order.sort_by(|&a, &b| f0(&desc.muscles[b]).total_cmp(&f0(&desc.muscles[a])));
    for &m in &order[..335] {
        let base = desc.muscles[m].clone();
        desc.muscles[m].spec.parameters.max_isometric_force /= 3.0;
        for k in 2..=3 {
            let mut strand = base.clone();
            strand.name = format!("{}_strand{k}", base.name);
            strand.spec.name = strand.name.clone();
            strand.spec.parameters.max_isometric_force /= 3.0;
            desc.muscles.push(strand);
        }
    }
    let split = Model::new(desc).unwrap();
    assert_eq!(split.nmuscle(), 1190);
    let motion =
        Storage::from_file(format!("{ROOT}assets/opensim/walk3d/coordinates.sto")).unwrap();
    let options = TensionOptions {
        step_interval: 50,
        ..TensionOptions::default()
    };
    let mut g = c.benchmark_group("tensions_fullbody_walk3d_27_frames");
    g.sample_size(10);
    for (name, model) in [("520_wires", &full), ("1190_wires", &split)] {
        g.bench_function(name, |b| {
            b.iter(|| {
                tension_analysis(model, &motion, None, &options, &|_| {})
                    .unwrap()
                    .max_slack
            })
        });
    }
    g.finish();
}

criterion_group!(benches, paths, static_optimization, gcv_splines, tensions);
criterion_main!(benches);
