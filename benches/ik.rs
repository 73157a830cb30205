//! Criterion benches of `musculoskeletal::ik` (issue 13: faster than OpenSim 4.6's
//! InverseKinematicsTool on the same files; `scripts/bench/ik_opensim.sh` runs both).
//!
//! Inputs: gait2392 `subject01_walk1.trc` with `subject01_Setup_IK.xml` (121 frames,
//! 0.5–2.5 s, 31 weighted markers, 4 coordinate tasks, 23 coordinates), and arm26
//! `arm26_elbow_flex.trc` (121 frames, 3 markers at weight 1, 2 coordinates).
//! * `ik/gait2392/solve`: the whole trial, problem built (what OpenSim's per-frame loop does);
//! * `ik/gait2392/tool`: import the model, `.trc` and setup, solve, write the `.mot` and the
//!   marker errors — what `InverseKinematicsTool.run()` does;
//! * `ik/arm26/solve`: the whole arm26 trial.

use criterion::{Criterion, criterion_group, criterion_main};
use musculoskeletal::Model;
use musculoskeletal::ik::{IkOptions, IkProblem, IkTaskSet, InverseKinematicsSetup, solve};
use musculoskeletal::motion::MarkerData;

const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/");

fn gait_tool(dir: &std::path::Path) -> usize {
    let g = format!("{ROOT}assets/opensim/gait2392/");
    let setup = InverseKinematicsSetup::from_file(format!("{g}subject01_Setup_IK.xml")).unwrap();
    let model = Model::import(format!("{g}subject01_simbody.osim")).unwrap();
    let trc = MarkerData::from_file(format!("{g}subject01_walk1.trc")).unwrap();
    let problem = IkProblem::new(&model, &trc, &setup.tasks, None).unwrap();
    let options = IkOptions {
        accuracy: setup.accuracy,
        time_range: setup.time_range,
        ..IkOptions::default()
    };
    let s = solve(&model, &problem, &options, &|_| {}).unwrap();
    s.coordinates.write_sto(dir.join("ik.mot")).unwrap();
    s.marker_errors()
        .unwrap()
        .write_sto(dir.join("errors.sto"))
        .unwrap();
    s.frames.len()
}

fn ik(c: &mut Criterion) {
    let g = format!("{ROOT}assets/opensim/gait2392/");
    let setup = InverseKinematicsSetup::from_file(format!("{g}subject01_Setup_IK.xml")).unwrap();
    let gait = Model::import(format!("{g}subject01_simbody.osim")).unwrap();
    let gait_trc = MarkerData::from_file(format!("{g}subject01_walk1.trc")).unwrap();
    let gait_problem = IkProblem::new(&gait, &gait_trc, &setup.tasks, None).unwrap();
    let gait_options = IkOptions {
        accuracy: setup.accuracy,
        time_range: setup.time_range,
        ..IkOptions::default()
    };
    let a = format!("{ROOT}assets/opensim/arm26/");
    let arm = Model::import(format!("{a}arm26.osim")).unwrap();
    let arm_trc = MarkerData::from_file(format!("{a}arm26_elbow_flex.trc")).unwrap();
    let arm_tasks = IkTaskSet::uniform(arm.description().markers.iter().map(|m| m.name.as_str()));
    let arm_problem = IkProblem::new(&arm, &arm_trc, &arm_tasks, None).unwrap();
    let dir = std::env::temp_dir().join(format!("sinew-bench-ik-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();

    let mut group = c.benchmark_group("ik");
    group.sample_size(20);
    group.bench_function("gait2392/solve", |b| {
        b.iter(|| {
            solve(&gait, &gait_problem, &gait_options, &|_| {})
                .unwrap()
                .frames
                .len()
        })
    });
    group.bench_function("gait2392/tool", |b| b.iter(|| gait_tool(&dir)));
    group.bench_function("arm26/solve", |b| {
        b.iter(|| {
            solve(&arm, &arm_problem, &IkOptions::default(), &|_| {})
                .unwrap()
                .frames
                .len()
        })
    });
    group.finish();
    let _ = std::fs::remove_dir_all(&dir);
}

criterion_group!(benches, ik);
criterion_main!(benches);
