//! Bad input gives typed errors naming the element and the value; serde round trips.

use nalgebra::DVector;
use skeleton::*;

fn two_bodies(parent_of_b: &str, parent_of_a: &str) -> String {
    format!(
        r#"{{"bodies": [
      {{"name": "a", "mass": 1.0, "inertia": [0.1, 0.1, 0.1, 0, 0, 0], "joint": {{"name": "ja", "parent": "{parent_of_a}", "type": "revolute", "axis": [0, 0, 1]}}}},
      {{"name": "b", "mass": 1.0, "inertia": [0.1, 0.1, 0.1, 0, 0, 0], "joint": {{"name": "jb", "parent": "{parent_of_b}", "type": "spherical"}}}}]}}"#
    )
}

#[test]
fn unknown_parent_names_body_joint_and_parent() {
    let e = Model::from_json(&two_bodies("nowhere", "world")).unwrap_err();
    assert!(
        matches!(&e, SkeletonError::UnknownParent { body, parent, .. } if body == "b" && parent == "nowhere")
    );
    assert!(e.to_string().contains("nowhere") && e.to_string().contains("jb"));
}

#[test]
fn cycle_is_detected() {
    let e = Model::from_json(&two_bodies("a", "b")).unwrap_err();
    assert!(matches!(e, SkeletonError::Cycle { .. }), "{e}");
}

#[test]
fn duplicate_names_are_rejected() {
    let s = two_bodies("a", "world").replace(r#""name": "b""#, r#""name": "a""#);
    assert!(matches!(
        Model::from_json(&s).unwrap_err(),
        SkeletonError::DuplicateName { kind: "body", .. }
    ));
    let s = two_bodies("a", "world").replace(r#""name": "jb""#, r#""name": "ja""#);
    assert!(matches!(
        Model::from_json(&s).unwrap_err(),
        SkeletonError::DuplicateName { kind: "joint", .. }
    ));
    let s = two_bodies("a", "world").replace(r#""name": "b""#, r#""name": "world""#);
    assert!(matches!(
        Model::from_json(&s).unwrap_err(),
        SkeletonError::DuplicateName { .. }
    ));
}

#[test]
fn non_positive_inertia_and_mass_are_rejected_with_the_value() {
    let s = two_bodies("a", "world").replacen(
        "[0.1, 0.1, 0.1, 0, 0, 0]",
        "[0.1, 0.1, 0.1, 0.5, 0, 0]",
        1,
    );
    let e = Model::from_json(&s).unwrap_err();
    assert!(
        matches!(&e, SkeletonError::NonPositiveInertia { body, value } if body == "a" && *value < 0.0),
        "{e}"
    );
    let s = two_bodies("a", "world").replacen(r#""mass": 1.0"#, r#""mass": -2.0"#, 1);
    let e = Model::from_json(&s).unwrap_err();
    assert!(
        matches!(&e, SkeletonError::NonPositiveMass { body, value } if body == "a" && *value == -2.0)
    );
    assert!(e.to_string().contains("-2"));
}

#[test]
fn bad_axes_coordinates_and_splines_are_rejected() {
    let s = two_bodies("a", "world").replace(r#""axis": [0, 0, 1]"#, r#""axis": [0, 0, 0]"#);
    assert!(matches!(
        Model::from_json(&s).unwrap_err(),
        SkeletonError::InvalidParameter { .. }
    ));
    let s = two_bodies("a", "world").replace(
        r#""type": "spherical""#,
        r#""type": "spherical", "coordinates": [{"name": "x"}]"#,
    );
    assert!(matches!(
        Model::from_json(&s).unwrap_err(),
        SkeletonError::InvalidJoint { .. }
    ));
    assert!(matches!(
        Model::from_json("{ not json").unwrap_err(),
        SkeletonError::Json(_)
    ));
}

#[test]
fn non_finite_and_wrongly_sized_states_are_errors_naming_the_joint() {
    let m = Model::from_json(&two_bodies("a", "world")).unwrap();
    let mut d = Data::new(&m);
    let mut q = neutral(&m);
    let z = DVector::zeros(m.nv());
    q[0] = f64::NAN;
    let e = rnea(&m, &mut d, &q, &z, &z).unwrap_err();
    assert!(
        matches!(&e, SkeletonError::NonFiniteState { what: "q", index: 0, joint, .. } if joint == "ja"),
        "{e}"
    );
    let q = neutral(&m);
    let mut v = z.clone();
    v[2] = f64::INFINITY;
    let e = aba(&m, &mut d, &q, &v, &z).unwrap_err();
    assert!(
        matches!(&e, SkeletonError::NonFiniteState { what: "v", index: 2, joint, .. } if joint == "jb"),
        "{e}"
    );
    let short = DVector::zeros(1);
    assert!(matches!(
        crba(&m, &mut d, &short).unwrap_err(),
        SkeletonError::DimensionMismatch {
            what: "q",
            expected: 5,
            got: 1
        }
    ));
    let mut q0 = neutral(&m);
    q0.rows_mut(1, 4).fill(0.0);
    assert!(matches!(
        crba(&m, &mut d, &q0).unwrap_err(),
        SkeletonError::NonFiniteState { .. }
    ));
    assert!(matches!(
        rnea_with_external_forces(&m, &mut d, &q, &z, &z, &[]).unwrap_err(),
        SkeletonError::DimensionMismatch { .. }
    ));
}

#[test]
fn model_serde_round_trip_json_and_toml() {
    let m = Model::new(skeleton::sample::mixed_random(8, 15)).unwrap();
    let text = serde_json::to_string(&m).unwrap();
    let back: Model = serde_json::from_str(&text).unwrap();
    assert_eq!(back, m);
    let toml_text = r#"
        name = "pendulum"
        [[bodies]]
        name = "bob"
        mass = 2.0
        com = [0.0, 0.0, -0.5]
        inertia = [0.01, 0.01, 0.01, 0.0, 0.0, 0.0]
        [bodies.joint]
        name = "hinge"
        parent = "world"
        type = "revolute"
        axis = [1.0, 0.0, 0.0]
    "#;
    let m = Model::from_toml(toml_text).unwrap();
    assert_eq!((m.nq(), m.nv(), m.nbody()), (1, 1, 1));
    // deserialising an invalid description fails with the model error
    let bad = two_bodies("a", "b");
    assert!(serde_json::from_str::<Model>(&bad).is_err());
}

#[test]
fn data_of_another_model_and_bad_frame_indices_are_errors() {
    let m = Model::from_json(&two_bodies("a", "world")).unwrap();
    let other = Model::new(skeleton::sample::humanoid_random(1)).unwrap();
    let mut wrong = Data::new(&other);
    let q = neutral(&m);
    let z = DVector::zeros(m.nv());
    assert!(matches!(
        rnea(&m, &mut wrong, &q, &z, &z).unwrap_err(),
        SkeletonError::DimensionMismatch { .. }
    ));
    assert!(matches!(
        ldlt_factor(&m, &mut wrong).unwrap_err(),
        SkeletonError::DimensionMismatch { .. }
    ));
    let mut d = Data::new(&m);
    forward_kinematics(&m, &mut d, &q).unwrap();
    assert!(matches!(
        frame_pose(&m, &d, 99).unwrap_err(),
        SkeletonError::UnknownFrame { .. }
    ));
    assert!(matches!(
        body_pose(&m, &d, 3).unwrap_err(),
        SkeletonError::UnknownFrame { .. }
    ));
    assert!(frame_velocity(&m, &d, 2, ReferenceFrame::Local).is_ok());
    let mut v = vec![0.0; 1];
    assert!(m.lock_velocities(&mut v).is_err());
}
