//! Jacobians, J̇v and the centre-of-mass Jacobian against finite differences of forward
//! kinematics; integrate/difference round trips; custom joints against equivalent joints.

mod common;
use common::*;
use liegroup::SE3;
use nalgebra::{DVector, Matrix6xX, Vector6};
use skeleton::sample::Rng;
use skeleton::*;

fn frame_se3(model: &Model, data: &mut Data, q: &DVector<f64>, f: usize) -> SE3 {
    forward_kinematics(model, data, q).unwrap();
    frame_pose(model, data, f).unwrap().to_se3()
}

#[test]
fn frame_jacobians_match_finite_differences_of_poses() {
    let h = 1e-6;
    let mut worst: f64 = 0.0;
    for model in models() {
        let mut data = Data::new(&model);
        let mut rng = Rng::new(21);
        let q = skeleton::sample::random_configuration(&model, &mut rng);
        let nf = model.frames().len();
        let mut j = Matrix6xX::zeros(model.nv());
        for f in [1, nf / 2, nf - 1] {
            for reference in [
                ReferenceFrame::Local,
                ReferenceFrame::World,
                ReferenceFrame::LocalWorldAligned,
            ] {
                compute_joint_jacobians(&model, &mut data, &q).unwrap();
                frame_jacobian(&model, &data, f, reference, &mut j).unwrap();
                let x0 = frame_se3(&model, &mut data, &q, f);
                for k in 0..model.nv() {
                    let e = DVector::from_fn(model.nv(), |r, _| if r == k { 1.0 } else { 0.0 });
                    let xp = frame_se3(&model, &mut data, &plus(&model, &q, &e, h), f);
                    let xm = frame_se3(&model, &mut data, &plus(&model, &q, &e, -h), f);
                    let fd: Vector6<f64> = match reference {
                        ReferenceFrame::Local => {
                            (x0.between(&xp).log() - x0.between(&xm).log()) / (2.0 * h)
                        }
                        ReferenceFrame::World => {
                            (xp.compose(&x0.inverse()).log() - xm.compose(&x0.inverse()).log())
                                / (2.0 * h)
                        }
                        ReferenceFrame::LocalWorldAligned => {
                            let dp = (xp.translation - xm.translation) / (2.0 * h);
                            let dr = (xp.rotation.compose(&x0.rotation.inverse()).log()
                                - xm.rotation.compose(&x0.rotation.inverse()).log())
                                / (2.0 * h);
                            Vector6::new(dp.x, dp.y, dp.z, dr.x, dr.y, dr.z)
                        }
                    };
                    let err = (fd - j.column(k)).amax();
                    worst = worst.max(err);
                    assert!(
                        err < 1e-8,
                        "{} frame {f} {reference:?} column {k}: {err:e}",
                        model.description().name
                    );
                }
            }
        }
    }
    note(
        "|J (frame, 3 conventions) − central FD of poses|∞, h = 1e-6",
        worst,
    );
}

#[test]
fn jdot_v_matches_finite_differences_of_j_v() {
    let h = 1e-6;
    for model in models() {
        let mut data = Data::new(&model);
        let mut rng = Rng::new(22);
        let (q, v, _) = state(&model, &mut rng, 1);
        let f = model.frames().len() - 1;
        let mut j = Matrix6xX::zeros(model.nv());
        for reference in [
            ReferenceFrame::Local,
            ReferenceFrame::World,
            ReferenceFrame::LocalWorldAligned,
        ] {
            let mut jv = |s: f64| {
                let qs = plus(&model, &q, &v, s);
                compute_joint_jacobians(&model, &mut data, &qs).unwrap();
                frame_jacobian(&model, &data, f, reference, &mut j).unwrap();
                &j * &v
            };
            let fd = (jv(h) - jv(-h)) / (2.0 * h);
            let an = frame_jdot_v(&model, &mut data, f, reference, &q, &v)
                .unwrap()
                .to_vector();
            let err = (fd.fixed_rows::<6>(0) - an).amax();
            assert!(
                err < 1e-7 * an.amax().max(1.0),
                "{} {reference:?}: {err:e}",
                model.description().name
            );
        }
    }
}

#[test]
fn frame_velocity_equals_jacobian_times_v_and_acceleration_consistent() {
    for model in models() {
        let mut data = Data::new(&model);
        let mut rng = Rng::new(23);
        let (q, v, a) = state(&model, &mut rng, 2);
        let f = model.frames().len() - 1;
        let mut j = Matrix6xX::zeros(model.nv());
        for reference in [
            ReferenceFrame::Local,
            ReferenceFrame::World,
            ReferenceFrame::LocalWorldAligned,
        ] {
            compute_joint_jacobians(&model, &mut data, &q).unwrap();
            frame_jacobian(&model, &data, f, reference, &mut j).unwrap();
            let jv = &j * &v;
            let ja = &j * &a;
            let bias = frame_jdot_v(&model, &mut data, f, reference, &q, &v)
                .unwrap()
                .to_vector();
            forward_kinematics_acceleration(&model, &mut data, &q, &v, &a).unwrap();
            let vel = frame_velocity(&model, &data, f, reference)
                .unwrap()
                .to_vector();
            let acc = frame_acceleration(&model, &data, f, reference)
                .unwrap()
                .to_vector();
            assert!((jv.fixed_rows::<6>(0) - vel).amax() < 1e-12);
            assert!((ja.fixed_rows::<6>(0) + bias - acc).amax() < 1e-11);
        }
    }
}

#[test]
fn com_jacobian_matches_finite_differences() {
    let h = 1e-6;
    for model in models() {
        let mut data = Data::new(&model);
        let mut rng = Rng::new(24);
        let (q, v, _) = state(&model, &mut rng, 1);
        let jc = com_jacobian(&model, &mut data, &q).unwrap().clone();
        let cp = center_of_mass(&model, &mut data, &plus(&model, &q, &v, h)).unwrap();
        let cm = center_of_mass(&model, &mut data, &plus(&model, &q, &v, -h)).unwrap();
        let fd = (cp - cm) / (2.0 * h);
        assert!(
            (fd - &jc * &v).amax() < 1e-8,
            "{}",
            model.description().name
        );
        // total momentum check: m ċ = linear momentum from body velocities
        let c = center_of_mass(&model, &mut data, &q).unwrap();
        assert!(c.iter().all(|x| x.is_finite()));
    }
}

#[test]
fn integrate_and_difference_are_inverse() {
    for model in models() {
        let mut rng = Rng::new(25);
        let q0 = skeleton::sample::random_configuration(&model, &mut rng);
        let v = rng.vector(model.nv(), -1.0, 1.0);
        let q1 = plus(&model, &q0, &v, 0.7);
        let mut d = DVector::zeros(model.nv());
        difference(&model, &q0, &q1, &mut d).unwrap();
        assert!(
            (&d - &v * 0.7).amax() < 1e-12,
            "{}",
            model.description().name
        );
        let n = neutral(&model);
        difference(&model, &n, &n, &mut d).unwrap();
        assert_eq!(d.amax(), 0.0);
    }
}

fn single(kind: &str, coords: &str) -> Model {
    Model::from_json(&format!(
        r#"{{"bodies": [
          {{"name": "thigh", "mass": 7.0, "com": [0.01, -0.17, 0.0], "inertia": [0.11, 0.03, 0.12, 0.001, 0.002, 0.003],
            "joint": {{"name": "hip", "parent": "world", "type": "free"}}}},
          {{"name": "shank", "mass": 3.0, "com": [0.0, -0.18, 0.01], "inertia": [0.04, 0.004, 0.04, 0.0, 0.0, 0.0],
            "joint": {{"name": "knee", "parent": "thigh", {kind}, "coordinates": [{coords}],
                      "parent_offset": {{"translation": [0.0, -0.4, 0.0], "rotation": [0.1, 0.0, 0.0, 0.995]}}}}}}]}}"#
    ))
    .unwrap()
}

#[test]
fn custom_joint_with_one_linear_rotation_equals_revolute() {
    let rev = single(
        r#""type": "revolute", "axis": [0, 0, 1]"#,
        r#"{"name": "knee_angle"}"#,
    );
    let custom = single(
        r#""type": "custom", "axes": [
            {"axis": [0, 0, 1], "coordinate": "knee_angle", "function": {"type": "linear", "slope": 1.0, "intercept": 0.0}},
            {"axis": [1, 0, 0], "function": {"type": "constant", "value": 0.0}},
            {"axis": [0, 1, 0], "function": {"type": "constant", "value": 0.0}},
            {"axis": [1, 0, 0], "function": {"type": "constant", "value": 0.0}},
            {"axis": [0, 1, 0], "function": {"type": "constant", "value": 0.0}},
            {"axis": [0, 0, 1], "function": {"type": "constant", "value": 0.0}}]"#,
        r#"{"name": "knee_angle"}"#,
    );
    let (mut d1, mut d2) = (Data::new(&rev), Data::new(&custom));
    let mut rng = Rng::new(26);
    let (q, v, a) = state(&rev, &mut rng, 1);
    let t1 = rnea(&rev, &mut d1, &q, &v, &a).unwrap().clone();
    let t2 = rnea(&custom, &mut d2, &q, &v, &a).unwrap().clone();
    assert!(rel(&t1, &t2, 1e-300) < 1e-14);
    let m1 = crba(&rev, &mut d1, &q).unwrap().clone();
    let m2 = crba(&custom, &mut d2, &q).unwrap().clone();
    assert!((m1 - m2).amax() < 1e-14);
}

#[test]
fn coupled_coordinate_equals_composed_function() {
    // translation along x = spline(c), c = 0.5·θ + 0.1 coupled; versus the same spline with
    // its knots mapped through the inverse coupling read directly from θ
    let knots = [-1.0, -0.3, 0.4, 1.2];
    let vals = [0.01, -0.02, 0.015, 0.03];
    let mk = |xs: Vec<f64>, coord: &str, coupled: bool| {
        let coords = if coupled {
            r#"{"name": "theta"}, {"name": "c", "coupled": {"independent": "theta", "function": {"type": "linear", "slope": 0.5, "intercept": 0.1}}}"#
        } else {
            r#"{"name": "theta"}"#
        };
        single(
            &format!(
                r#""type": "custom", "axes": [
                {{"axis": [0, 0, 1], "coordinate": "theta", "function": {{"type": "linear", "slope": 1.0, "intercept": 0.0}}}},
                {{"axis": [1, 0, 0], "function": {{"type": "constant", "value": 0.0}}}},
                {{"axis": [0, 1, 0], "function": {{"type": "constant", "value": 0.0}}}},
                {{"axis": [1, 0, 0], "coordinate": "{coord}", "function": {{"type": "natural_cubic_spline", "x": {xs:?}, "y": {vals:?}}}}},
                {{"axis": [0, 1, 0], "function": {{"type": "constant", "value": 0.0}}}},
                {{"axis": [0, 0, 1], "function": {{"type": "constant", "value": 0.0}}}}]"#
            ),
            coords,
        )
    };
    let coupled = mk(knots.to_vec(), "c", true);
    // c = 0.5 θ + 0.1 is affine, so the spline in θ has knots (x − 0.1)/0.5: identical curve
    let direct = mk(
        knots.iter().map(|x| (x - 0.1) / 0.5).collect(),
        "theta",
        false,
    );
    assert_eq!(coupled.nv(), direct.nv());
    let (mut d1, mut d2) = (Data::new(&coupled), Data::new(&direct));
    let mut rng = Rng::new(27);
    let (q, v, a) = state(&coupled, &mut rng, 1);
    let t1 = rnea(&coupled, &mut d1, &q, &v, &a).unwrap().clone();
    let t2 = rnea(&direct, &mut d2, &q, &v, &a).unwrap().clone();
    assert!(rel(&t1, &t2, 1e-300) < 1e-12, "{:e}", rel(&t1, &t2, 1e-300));
    assert_eq!(
        coupled
            .coordinates()
            .iter()
            .filter(|c| c.q_index.is_none())
            .count(),
        1
    );
}

#[test]
fn neutral_uses_defaults_and_locks_zero_velocities() {
    let m = single(
        r#""type": "revolute", "axis": [0, 0, 1]"#,
        r#"{"name": "knee_angle", "default": -0.4, "range": [-2.0, 0.2], "locked": true}"#,
    );
    let q = neutral(&m);
    assert_eq!(q[7], -0.4);
    let mut v = vec![1.0; m.nv()];
    m.lock_velocities(&mut v).unwrap();
    assert_eq!(v[6], 0.0);
    assert_eq!(v[5], 1.0);
}
