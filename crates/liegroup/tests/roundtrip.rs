//! exp/log round trips over the whole angle range, the log edge cases from other
//! libraries' issue trackers, interpolation of nearly equal elements, serde, and bad input.

use liegroup::{LieError, LieGroup, SE3, SO3, interpolate};
use nalgebra::{Matrix3, Matrix4, Quaternion, Vector3, Vector6};
use proptest::prelude::*;
use std::f64::consts::PI;

/// The issue's bound: 1e-14 relative to max(1, θ).
const ROUND_TRIP: f64 = 1e-14;

fn axis() -> impl Strategy<Value = Vector3<f64>> {
    (-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64)
        .prop_filter("non-degenerate axis", |(x, y, z)| {
            x * x + y * y + z * z > 1e-4
        })
        .prop_map(|(x, y, z)| Vector3::new(x, y, z).normalize())
}

/// Angles log-uniform over [1e-12, π], plus exactly π and π − 1e-9.
fn angle() -> impl Strategy<Value = f64> {
    prop_oneof![
        8 => (-12.0..PI.log10()).prop_map(|e: f64| 10f64.powf(e)),
        1 => Just(PI),
        1 => Just(PI - 1e-9),
    ]
}

/// Distance of two logs, accepting −φ when θ is within rounding of π (both are logs).
fn log_error(got: &Vector3<f64>, want: &Vector3<f64>) -> f64 {
    let d = (got - want).norm();
    if (want.norm() - PI).abs() < 1e-14 {
        d.min((got + want).norm())
    } else {
        d
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn so3_log_exp_round_trip(axis in axis(), theta in angle()) {
        let phi = axis * theta;
        let err = log_error(&SO3::exp(&phi).log(), &phi) / theta.max(1.0);
        prop_assert!(err <= ROUND_TRIP, "θ = {theta:e}: {err:e}");
    }

    #[test]
    fn so3_exp_log_round_trip(axis in axis(), theta in angle()) {
        let r = SO3::exp(&(axis * theta));
        let back = SO3::exp(&r.log());
        prop_assert!((back.matrix() - r.matrix()).abs().max() <= ROUND_TRIP);
        // and through the matrix: from_matrix(R).log() is the same rotation
        let m = SO3::from_matrix(&r.matrix()).unwrap();
        prop_assert!(log_error(&m.log(), &r.log()) <= ROUND_TRIP * theta.max(1.0));
    }

    #[test]
    fn se3_round_trips(axis in axis(), theta in angle(), rho in (-5.0..5.0f64, -5.0..5.0f64, -5.0..5.0f64)) {
        let phi = axis * theta;
        let xi = Vector6::new(rho.0, rho.1, rho.2, phi.x, phi.y, phi.z);
        let x = SE3::exp(&xi);
        let back = SE3::exp(&x.log());
        let scale = xi.norm().max(1.0);
        prop_assert!((back.matrix() - x.matrix()).abs().max() <= ROUND_TRIP * scale);
        if (theta - PI).abs() > 1e-12 {
            let err = (x.log() - xi).norm() / scale;
            prop_assert!(err <= ROUND_TRIP, "θ = {theta:e}: {err:e}");
        }
    }

    #[test]
    fn composition_is_associative_and_inverse_cancels(a in axis(), b in axis(), ta in angle(), tb in angle()) {
        let (x, y) = (SO3::exp(&(a * ta)), SO3::exp(&(b * tb)));
        let e = (x.compose(&x.inverse()).matrix() - Matrix3::identity()).abs().max();
        prop_assert!(e <= 4e-15);
        prop_assert!((x.compose(&x.between(&y)).matrix() - y.matrix()).abs().max() <= 4e-15);
        let v = Vector3::new(0.3, -2.0, 1.5);
        prop_assert!(((x * y) * v - x * (y * v)).norm() <= 1e-14);
    }
}

/// Rotation matrices from issue trackers where other libraries' log failed.
#[test]
fn log_of_known_hard_matrices() {
    let s = std::f64::consts::FRAC_1_SQRT_2;
    let cases: [(Matrix3<f64>, Vector3<f64>); 4] = [
        // half turn about x (ManipulaPy #42, ommpc #5)
        (
            Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, -1.0)),
            Vector3::new(PI, 0.0, 0.0),
        ),
        // half turn about (1, −1, 0)/√2, symmetric R (Pinocchio #1647)
        (
            Matrix3::new(0.0, -1.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, -1.0),
            Vector3::new(s * PI, -s * PI, 0.0),
        ),
        // pytorch3d #413: expected ±(0, 2.2214, 2.2214)
        (
            Matrix3::new(-1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 1.0, 0.0),
            Vector3::new(0.0, s * PI, s * PI),
        ),
        // identity with a 1e-12 perturbation (acos of a value > 1 gave NaN elsewhere)
        (
            {
                let mut m = Matrix3::identity();
                m[(0, 0)] += 1e-12;
                m
            },
            Vector3::zeros(),
        ),
    ];
    for (m, want) in cases {
        let r = SO3::from_matrix(&m).unwrap();
        let got = r.log();
        assert!(got.iter().all(|v| v.is_finite()));
        assert!(
            log_error(&got, &want) < 1e-15,
            "log({m}) = {got}, want ±{want}"
        );
        // the axis is the real one: exp(log R) = R (up to the 1e-12 perturbation, which
        // projecting onto SO(3) removes)
        let back = (SO3::exp(&got).matrix() - m).abs().max();
        assert!(back <= 1e-12 + 1e-15, "exp(log R) off by {back:e}");
    }
    // quaternion with w = 0 (pypose #172: π about x must not become 0)
    let q = SO3::try_from_quaternion(Quaternion::new(0.0, 1.0, 0.0, 0.0)).unwrap();
    assert_eq!(q.log(), Vector3::new(PI, 0.0, 0.0));
    assert_eq!(q.angle(), PI);
}

/// nalgebra's `slerp` returns the start for endpoints closer than ~2e-8 rad (an error of
/// t·d); ours keeps the motion: exactly (relative 1e-15) from the identity, and to the
/// rounding of one composition (absolute 1e-15) from a general start.
#[test]
fn interpolation_of_nearly_equal_rotations() {
    let a = SO3::exp(&Vector3::new(0.4, -0.3, 1.2));
    for d in [1e-20, 1e-16, 1e-12, 1e-9, 1e-6] {
        let delta = Vector3::new(0.6, 0.0, 0.8) * d;
        let from_identity = interpolate(&SO3::identity(), &SO3::exp(&delta), 0.3).log();
        assert!((from_identity - delta * 0.3).norm() <= 1e-15 * d, "d = {d}");
        let b = a.plus(&delta);
        let representable = a.between(&b).log();
        for t in [0.25, 0.5, 0.9] {
            let got = a.between(&interpolate(&a, &b, t)).log();
            assert!(
                (got - representable * t).norm() <= 1e-15,
                "d = {d}, t = {t}"
            );
        }
        let na = a.quaternion().slerp(b.quaternion(), 0.5);
        if d == 1e-9 {
            // nalgebra's slerp has lost the whole motion here; we have not
            assert!(SO3::from_unit_quaternion(na).minus(&a).norm() < 1e-15);
            assert!(a.interpolate(&b, 0.5).minus(&a).norm() > 4e-10);
        }
    }
    let x = SE3::new(a, Vector3::new(1.0, 2.0, 3.0));
    let y = x.plus(&Vector6::new(1e-10, 0.0, 0.0, 0.0, 1e-11, 0.0));
    let mid = x.interpolate(&y, 0.5);
    assert!((mid.minus(&x) - y.minus(&x) * 0.5).norm() < 1e-15);
    assert!((y.minus(&x) - Vector6::new(1e-10, 0.0, 0.0, 0.0, 1e-11, 0.0)).norm() < 1e-15);
    // endpoints are reproduced
    assert_eq!(SO3::interpolate(&a, &a.plus(&delta_of(1.0)), 0.0), a);
}

fn delta_of(s: f64) -> Vector3<f64> {
    Vector3::new(0.1, 0.2, -0.3) * s
}

#[test]
fn serde_round_trip() {
    let x = SE3::exp(&Vector6::new(0.1, 0.2, 0.3, -1.0, 0.5, 2.0));
    let json = serde_json::to_string(&x).unwrap();
    let back: SE3 = serde_json::from_str(&json).unwrap();
    assert_eq!(back, x);
    let r: SO3 = serde_json::from_str(r#"{"w": 0.0, "x": 0.0, "y": 2.0, "z": 0.0}"#).unwrap();
    assert!(
        (r.log() - Vector3::new(0.0, PI, 0.0)).norm() < 1e-15,
        "normalised on read"
    );
    let bad = serde_json::from_str::<SO3>(r#"{"w": 0.0, "x": 0.0, "y": 0.0, "z": 0.0}"#);
    assert!(bad.is_err());
}

#[test]
fn bad_input_is_a_typed_error() {
    let mut m = Matrix3::identity();
    m[(1, 2)] = f64::NAN;
    assert!(matches!(
        SO3::from_matrix(&m),
        Err(LieError::NonFinite { .. })
    ));
    let shear = Matrix3::new(1.0, 0.1, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0);
    match SO3::from_matrix(&shear) {
        Err(LieError::NotOrthogonal { residual, .. }) => assert!((residual - 0.1417).abs() < 1e-3),
        other => panic!("expected NotOrthogonal, got {other:?}"),
    }
    let mirror = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, -1.0));
    assert!(matches!(
        SO3::from_matrix(&mirror),
        Err(LieError::Reflection { .. })
    ));
    assert!(matches!(
        SO3::try_from_quaternion(Quaternion::new(0.0, 0.0, 0.0, 0.0)),
        Err(LieError::DegenerateQuaternion { .. })
    ));
    assert!(matches!(
        SO3::try_from_quaternion(Quaternion::new(1.0, f64::INFINITY, 0.0, 0.0)),
        Err(LieError::NonFinite { .. })
    ));
    let mut h = Matrix4::identity();
    h[(3, 0)] = 0.5;
    assert!(matches!(
        SE3::from_matrix(&h),
        Err(LieError::NotHomogeneous { .. })
    ));
    // errors name the value
    let msg = SO3::from_matrix(&shear).unwrap_err().to_string();
    assert!(msg.contains("1.4"), "{msg}");
}

#[test]
fn generic_code_sees_the_same_group() {
    fn twice<G: LieGroup>(x: &G) -> G {
        x.compose(x)
    }
    let r = SO3::exp(&Vector3::new(0.1, 0.2, 0.3));
    assert!((twice(&r).log() - Vector3::new(0.2, 0.4, 0.6)).norm() < 1e-15);
    assert_eq!(<SE3 as LieGroup>::DOF, 6);
}
