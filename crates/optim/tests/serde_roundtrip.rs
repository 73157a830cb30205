//! Problem and result types survive a JSON round trip unchanged.

use optim::sample::{static_opt_instance, tension_instance};
use optim::{
    ContactModel, ContactPoint, OptimError, SolverSettings, TensionObjective, static_optimization,
    tension,
};

fn roundtrip<T: serde::Serialize + serde::de::DeserializeOwned + PartialEq + std::fmt::Debug>(
    v: &T,
) {
    let text = serde_json::to_string(v).unwrap();
    let back: T = serde_json::from_str(&text).unwrap();
    assert_eq!(&back, v);
}

#[test]
fn json_roundtrip() {
    let (m, f) = tension_instance(3, 20, 12);
    roundtrip(&m);
    roundtrip(&f);
    roundtrip(&tension(&m, &f, TensionObjective::Linear, &SolverSettings::default()).unwrap());
    let (m, f) = static_opt_instance(4, 10, 12);
    roundtrip(&m);
    roundtrip(&f);
    roundtrip(&static_optimization(&m, &f, &SolverSettings::default()).unwrap());
    roundtrip(&ContactModel::new(vec![ContactPoint {
        position: [0.0; 3],
        normal: [0.0, 0.0, 1.0],
        friction: 0.5,
    }]));
    roundtrip(&SolverSettings::default());
    // settings written before `qp_method` existed read as the default (active set)
    let mut old = serde_json::to_value(SolverSettings::default()).unwrap();
    old.as_object_mut().unwrap().remove("qp_method");
    let back: SolverSettings = serde_json::from_value(old).unwrap();
    assert_eq!(back, SolverSettings::default());
    let e = OptimError::Infeasible {
        frame: optim::FrameTag(Some(2)),
        almost: false,
        iterations: 7,
    };
    roundtrip(&e);
}

#[test]
fn non_finite_values_in_errors_roundtrip() {
    let e = optim::static_optimization(
        &optim::StaticOptModel::new(1, 1),
        &optim::StaticOptFrame {
            moment_arms: optim::SparseMatrix::from_dense_row_major(1, 1, &[0.1]).unwrap(),
            active_force: vec![1.0],
            passive_force: vec![0.0],
            generalized_forces: vec![f64::NEG_INFINITY],
            reserve_arms: None,
        },
        &SolverSettings::default(),
    )
    .unwrap_err();
    assert!(matches!(e, OptimError::NonFinite { row: 0, .. }), "{e}");
    roundtrip(&e);
}
