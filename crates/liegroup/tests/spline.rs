//! The cumulative cubic B-spline on SO(3) and SE(3): closed forms (one-parameter subgroups,
//! the Euclidean B-spline of pure translations), analytic body velocity and acceleration
//! against central differences of the evaluated poses, C² continuity across knots,
//! interpolation of keys, serde, and typed errors on bad input.

use liegroup::{CubicBSpline, LieError, LieGroup, SE3, SO3, SplineSample};
use nalgebra::{Vector3, Vector6};

mod common;
use common::Rng;

/// A random walk of `n` rotations with steps of up to `step` rad per axis.
fn so3_walk(rng: &mut Rng, n: usize, step: f64) -> Vec<SO3> {
    let mut p = SO3::exp(&(rng.vec3() * 3.0));
    let mut points = vec![p];
    for _ in 1..n {
        p = p.compose(&SO3::exp(&(rng.vec3() * step)));
        points.push(p);
    }
    points
}

/// A random walk of `n` poses with steps of up to `step` (m and rad) per coordinate.
fn se3_walk(rng: &mut Rng, n: usize, step: f64) -> Vec<SE3> {
    let mut p = SE3::exp(&(rng.vec6() * 2.0));
    let mut points = vec![p];
    for _ in 1..n {
        p = p.compose(&SE3::exp(&(rng.vec6() * step)));
        points.push(p);
    }
    points
}

/// Times to test: random ones, the knots, and points 1e-9 … 1e-4 of a segment from knots.
fn test_times<G: LieGroup>(spline: &CubicBSpline<G>, rng: &mut Rng) -> Vec<f64> {
    let (t0, dt) = (spline.start_time(), spline.knot_spacing());
    let mut times: Vec<f64> = (0..300)
        .map(|_| t0 + rng.unit() * (spline.end_time() - t0))
        .collect();
    for i in 0..=spline.segment_count() {
        let knot = t0 + i as f64 * dt;
        for offset in [0.0, 1e-9, -1e-9, 1e-6, -1e-6, 1e-4, -1e-4] {
            times.push(knot + offset * dt);
        }
    }
    times.retain(|&t| t >= spline.start_time() && t <= spline.end_time());
    times
}

// ---------------------------------------------------------------------------------------
// closed forms

/// Control points A·exp(kξ) on a one-parameter subgroup give X(t) = A exp(((t−t0)/dt + 1)ξ),
/// body velocity ξ/dt and zero acceleration, at every time including knots and both ends.
fn check_subgroup<G: LieGroup>(base: G, xi: G::Tangent, norm: impl Fn(&G::Tangent) -> f64) {
    let (t0, dt, n) = (1.3, 0.25, 9);
    let points: Vec<G> = (0..n).map(|k| base.plus(&(xi * k as f64))).collect();
    let spline = CubicBSpline::new(t0, dt, points).unwrap();
    assert_eq!(spline.end_time(), t0 + 6.0 * dt);
    let mut rng = Rng(11);
    let (mut pose_err, mut vel_err, mut acc_err) = (0.0_f64, 0.0_f64, 0.0_f64);
    for t in test_times(&spline, &mut rng) {
        let s = spline.evaluate(t).unwrap();
        let expected = base.plus(&(xi * ((t - t0) / dt + 1.0)));
        pose_err = pose_err.max(norm(&s.pose.minus(&expected)));
        vel_err = vel_err.max(norm(&(s.velocity - xi * (1.0 / dt))) / norm(&xi) * dt);
        acc_err = acc_err.max(norm(&s.acceleration) / norm(&xi) * dt);
    }
    assert!(pose_err < 1e-14, "pose error {pose_err:e}");
    assert!(vel_err < 1e-14, "relative velocity error {vel_err:e}");
    assert!(
        acc_err < 1e-13,
        "acceleration {acc_err:e} · |ξ|/dt², expected 0"
    );
}

#[test]
fn one_parameter_subgroup_so3() {
    let base = SO3::exp(&Vector3::new(0.4, -1.2, 2.0));
    check_subgroup(base, Vector3::new(0.15, -0.25, 0.35), |v| v.norm());
}

#[test]
fn one_parameter_subgroup_se3() {
    let base = SE3::exp(&Vector6::new(1.0, -2.0, 0.5, 0.4, -1.2, 2.0));
    check_subgroup(base, Vector6::new(0.3, 0.1, -0.2, 0.15, -0.25, 0.35), |v| {
        v.norm()
    });
}

/// With identity rotations SE(3) is the abelian group ℝ³: the cumulative spline must be the
/// ordinary cubic B-spline Σ b_k(u) p_{i+k} with the non-cumulative basis
/// b = ((1−u)³, 3u³ − 6u² + 4, −3u³ + 3u² + 3u + 1, u³)/6 and its polynomial derivatives.
#[test]
fn pure_translations_give_the_euclidean_b_spline() {
    let mut rng = Rng(3);
    let (t0, dt) = (-0.5, 0.3);
    let p: Vec<Vector3<f64>> = (0..8).map(|_| rng.vec3() * 2.0).collect();
    let points = p.iter().map(|t| SE3::new(SO3::identity(), *t)).collect();
    let spline = CubicBSpline::new(t0, dt, points).unwrap();
    let mut worst = 0.0_f64;
    for t in test_times(&spline, &mut rng) {
        let s = (t - t0) / dt;
        let i = (s.floor() as usize).min(spline.segment_count() - 1);
        let u = s - i as f64;
        let b = [
            (1.0 - u).powi(3),
            3.0 * u.powi(3) - 6.0 * u * u + 4.0,
            -3.0 * u.powi(3) + 3.0 * u * u + 3.0 * u + 1.0,
            u.powi(3),
        ];
        let db = [
            -3.0 * (1.0 - u).powi(2),
            9.0 * u * u - 12.0 * u,
            -9.0 * u * u + 6.0 * u + 3.0,
            3.0 * u * u,
        ];
        let ddb = [6.0 * (1.0 - u), 18.0 * u - 12.0, -18.0 * u + 6.0, 6.0 * u];
        let blend = |w: &[f64; 4]| (0..4).map(|k| p[i + k] * w[k] / 6.0).sum::<Vector3<f64>>();
        let sample = spline.evaluate(t).unwrap();
        let (pos, vel, acc) = (blend(&b), blend(&db) / dt, blend(&ddb) / (dt * dt));
        assert_eq!(sample.pose.rotation, SO3::identity());
        worst = worst.max((sample.pose.translation - pos).norm());
        worst = worst.max((sample.velocity.fixed_rows::<3>(0) - vel).norm() * dt);
        worst = worst.max((sample.acceleration.fixed_rows::<3>(0) - acc).norm() * dt * dt);
        assert_eq!(sample.velocity.fixed_rows::<3>(3).norm(), 0.0);
        assert_eq!(sample.acceleration.fixed_rows::<3>(3).norm(), 0.0);
    }
    assert!(
        worst < 1e-14,
        "error {worst:e} (m, m per segment, m per segment²)"
    );
}

/// At the knot t0 + i·dt (u = 0 of segment i) the cumulative form reduces to the blend
/// P_{i+1} exp(−d_i/6) exp(d_{i+1}/6), computed here from the control points.
#[test]
fn knot_values_are_the_blend_of_control_points() {
    let mut rng = Rng(5);
    let points = so3_walk(&mut rng, 10, 0.9);
    let spline = CubicBSpline::new(0.0, 0.1, points.clone()).unwrap();
    let mut worst = 0.0_f64;
    for i in 0..=spline.segment_count() {
        let d_before = points[i].between(&points[i + 1]).log();
        let d_after = points[i + 1].between(&points[i + 2]).log();
        let expected = points[i + 1]
            .compose(&SO3::exp(&(-d_before / 6.0)))
            .compose(&SO3::exp(&(d_after / 6.0)));
        let x = spline.pose(0.1 * i as f64).unwrap();
        worst = worst.max(x.minus(&expected).norm());
    }
    assert!(worst < 1e-14, "knot error {worst:e} rad");
}

// ---------------------------------------------------------------------------------------
// derivatives against central differences of the evaluated poses

/// Largest error of velocity and acceleration relative to the largest magnitude over the
/// samples.
struct FdErrors {
    velocity: f64,
    acceleration_from_poses: f64,
    acceleration_from_velocity: f64,
}

/// Compares the analytic body velocity with (log(X⁻¹X(t+h)) − log(X⁻¹X(t−h)))/2h, and the
/// acceleration with the second difference (log(X⁻¹X(t+h)) + log(X⁻¹X(t−h)))/h² (away from
/// knots, where the third derivative jumps) and with the central difference of the
/// analytic velocity (everywhere, including at knots).
fn fd_errors<G: LieGroup>(
    spline: &CubicBSpline<G>,
    norm: impl Fn(&G::Tangent) -> f64,
    seed: u64,
) -> FdErrors {
    let dt = spline.knot_spacing();
    let h_vel = 1e-6 * dt;
    let h_acc = 2e-4 * dt;
    let h_acc_vel = 1e-7 * dt;
    let mut rng = Rng(seed);
    let times = test_times(spline, &mut rng);
    let samples: Vec<SplineSample<G>> =
        times.iter().map(|&t| spline.evaluate(t).unwrap()).collect();
    let vel_scale = samples
        .iter()
        .map(|s| norm(&s.velocity))
        .fold(0.0, f64::max);
    let acc_scale = samples
        .iter()
        .map(|s| norm(&s.acceleration))
        .fold(0.0, f64::max);
    let mut errors = FdErrors {
        velocity: 0.0,
        acceleration_from_poses: 0.0,
        acceleration_from_velocity: 0.0,
    };
    let inside = |t: f64, h: f64| t - h >= spline.start_time() && t + h <= spline.end_time();
    for (&t, s) in times.iter().zip(&samples) {
        if inside(t, h_vel) {
            let ahead = s.pose.between(&spline.pose(t + h_vel).unwrap()).log();
            let behind = s.pose.between(&spline.pose(t - h_vel).unwrap()).log();
            let fd = (ahead - behind) * (0.5 / h_vel);
            errors.velocity = errors.velocity.max(norm(&(fd - s.velocity)) / vel_scale);
        }
        let u = (t - spline.start_time()) / dt;
        let knot_distance = (u - u.round()).abs() * dt;
        if inside(t, h_acc) && knot_distance > 2.0 * h_acc {
            let ahead = s.pose.between(&spline.pose(t + h_acc).unwrap()).log();
            let behind = s.pose.between(&spline.pose(t - h_acc).unwrap()).log();
            let fd = (ahead + behind) * (1.0 / (h_acc * h_acc));
            let e = norm(&(fd - s.acceleration)) / acc_scale;
            errors.acceleration_from_poses = errors.acceleration_from_poses.max(e);
        }
        if inside(t, h_acc_vel) {
            let ahead = spline.evaluate(t + h_acc_vel).unwrap().velocity;
            let behind = spline.evaluate(t - h_acc_vel).unwrap().velocity;
            let fd = (ahead - behind) * (0.5 / h_acc_vel);
            let e = norm(&(fd - s.acceleration)) / acc_scale;
            errors.acceleration_from_velocity = errors.acceleration_from_velocity.max(e);
        }
    }
    errors
}

fn assert_fd(errors: &FdErrors) {
    assert!(
        errors.velocity < 1e-6,
        "velocity vs FD: {:e}",
        errors.velocity
    );
    assert!(
        errors.acceleration_from_poses < 1e-6,
        "acceleration vs second difference of poses: {:e}",
        errors.acceleration_from_poses
    );
    assert!(
        errors.acceleration_from_velocity < 1e-6,
        "acceleration vs FD of velocity: {:e}",
        errors.acceleration_from_velocity
    );
}

#[test]
fn body_velocity_and_acceleration_match_finite_differences_so3() {
    for seed in 0..4 {
        let mut rng = Rng(100 + seed);
        let spline = CubicBSpline::new(-0.3, 0.07, so3_walk(&mut rng, 12, 0.8)).unwrap();
        assert_fd(&fd_errors(&spline, |v| v.norm(), seed));
    }
}

#[test]
fn body_velocity_and_acceleration_match_finite_differences_se3() {
    for seed in 0..4 {
        let mut rng = Rng(200 + seed);
        let spline = CubicBSpline::new(2.0, 0.2, se3_walk(&mut rng, 12, 0.8)).unwrap();
        assert_fd(&fd_errors(&spline, |v| v.norm(), seed));
    }
}

/// The velocity is the body one: for a spline rotating about a fixed world axis while the
/// base is tilted, the world angular velocity R ω is the same for every base.
#[test]
fn velocity_is_expressed_in_the_body_frame() {
    let xi = Vector3::new(0.0, 0.0, 0.2);
    let base = SO3::exp(&Vector3::new(1.0, 0.5, -0.3));
    // P_k = exp(kξ) A: rotation about the world z axis applied after A
    let points: Vec<SO3> = (0..6)
        .map(|k| SO3::exp(&(xi * f64::from(k))).compose(&base))
        .collect();
    let spline = CubicBSpline::new(0.0, 0.5, points).unwrap();
    for t in [0.0, 0.3, 0.77, 1.5] {
        let s = spline.evaluate(t).unwrap();
        let world = s.pose.act(&s.velocity);
        assert!((world - xi / 0.5).norm() < 1e-14, "world ω = {world:?}");
        assert!((s.velocity - base.inverse().act(&xi) / 0.5).norm() < 1e-14);
    }
}

// ---------------------------------------------------------------------------------------
// continuity

/// Pose, velocity and acceleration are continuous across every knot (C²), the third
/// derivative is not: the jump of the acceleration over [τ − ε, τ + ε] shrinks with ε.
fn check_c2<G: LieGroup>(spline: &CubicBSpline<G>, norm: impl Fn(&G::Tangent) -> f64) {
    let dt = spline.knot_spacing();
    let eps = 1e-9 * dt;
    for i in 1..spline.segment_count() {
        let knot = spline.start_time() + i as f64 * dt;
        let (a, b) = (
            spline.evaluate(knot - eps).unwrap(),
            spline.evaluate(knot + eps).unwrap(),
        );
        let vel = norm(&a.velocity);
        let acc = norm(&a.acceleration);
        // first-order changes over 2ε, plus rounding
        assert!(
            norm(&a.pose.minus(&b.pose)) < 3.0 * eps * vel + 1e-14,
            "pose jump at knot {i}"
        );
        assert!(norm(&(a.velocity - b.velocity)) < 3.0 * eps * acc + 1e-12 * vel);
        assert!(
            norm(&(a.acceleration - b.acceleration)) < 1e-6 * acc,
            "acceleration jump at knot {i}"
        );
    }
}

#[test]
fn c2_across_knots() {
    let mut rng = Rng(9);
    check_c2(
        &CubicBSpline::new(0.0, 0.05, so3_walk(&mut rng, 15, 1.0)).unwrap(),
        |v| v.norm(),
    );
    check_c2(
        &CubicBSpline::new(0.0, 0.05, se3_walk(&mut rng, 15, 1.0)).unwrap(),
        |v| v.norm(),
    );
}

// ---------------------------------------------------------------------------------------
// interpolation of keys

/// The interpolating spline passes through every key at its time (≤ 1e-12 log distance),
/// its end control points are the end keys and its acceleration vanishes at both ends
/// (natural end condition).
fn check_interpolation<G: LieGroup>(
    t0: f64,
    dt: f64,
    keys: &[G],
    spline: &CubicBSpline<G>,
    norm: impl Fn(&G::Tangent) -> f64,
) -> f64 {
    let m = keys.len();
    assert_eq!(spline.control_points().len(), m + 2);
    assert_eq!(spline.start_time(), t0);
    assert!((spline.end_time() - (t0 + (m - 1) as f64 * dt)).abs() < 1e-12);
    assert_eq!(spline.control_points()[1], keys[0]);
    assert_eq!(spline.control_points()[m], keys[m - 1]);
    let mut worst = 0.0_f64;
    for (k, key) in keys.iter().enumerate() {
        let t = (t0 + k as f64 * dt).min(spline.end_time());
        worst = worst.max(norm(&key.minus(&spline.pose(t).unwrap())));
    }
    assert!(worst < 1e-12, "key error {worst:e}");
    let start = spline.evaluate(spline.start_time()).unwrap();
    let end = spline.evaluate(spline.end_time()).unwrap();
    let scale = norm(&start.velocity).max(norm(&end.velocity)) / dt;
    assert!(
        norm(&start.acceleration) < 1e-12 * scale,
        "start acceleration {:?}",
        start.acceleration
    );
    assert!(
        norm(&end.acceleration) < 1e-12 * scale,
        "end acceleration {:?}",
        end.acceleration
    );
    worst
}

#[test]
fn interpolate_keys_passes_through_every_key_so3() {
    let mut rng = Rng(21);
    for m in [2, 3, 4, 7, 30, 100] {
        let keys = so3_walk(&mut rng, m, 0.6);
        let spline = CubicBSpline::interpolate_keys(0.25, 0.02, &keys).unwrap();
        check_interpolation(0.25, 0.02, &keys, &spline, |v| v.norm());
    }
}

#[test]
fn interpolate_keys_passes_through_every_key_se3() {
    let mut rng = Rng(22);
    for m in [2, 3, 5, 30] {
        let keys = se3_walk(&mut rng, m, 0.6);
        let spline = CubicBSpline::interpolate_keys(-1.0, 0.5, &keys).unwrap();
        check_interpolation(-1.0, 0.5, &keys, &spline, |v| v.norm());
    }
}

/// Steady fast rotation (2.5 rad between keys about a wandering axis) still interpolates.
#[test]
fn interpolate_keys_with_large_steady_steps() {
    let mut keys = vec![SO3::identity()];
    for k in 0..20 {
        let axis = Vector3::new(1.0, 0.3 * (f64::from(k) * 0.4).sin(), 0.2).normalize();
        let last = keys[keys.len() - 1];
        keys.push(last.compose(&SO3::exp(&(axis * 2.5))));
    }
    let spline = CubicBSpline::interpolate_keys(0.0, 0.1, &keys).unwrap();
    check_interpolation(0.0, 0.1, &keys, &spline, |v| v.norm());
}

/// Keys on a one-parameter subgroup are interpolated by that subgroup at constant velocity;
/// two keys give the geodesic between them.
#[test]
fn interpolate_keys_on_a_subgroup_is_the_geodesic() {
    let xi = Vector6::new(0.3, -0.1, 0.2, 0.5, 0.2, -0.4);
    let base = SE3::exp(&Vector6::new(1.0, 2.0, 3.0, -0.3, 0.2, 0.1));
    for m in [2, 6] {
        let keys: Vec<SE3> = (0..m).map(|k| base.plus(&(xi * f64::from(k)))).collect();
        let spline = CubicBSpline::interpolate_keys(0.0, 0.5, &keys).unwrap();
        for j in 0..=50 {
            let t = spline.end_time() * f64::from(j) / 50.0;
            let s = spline.evaluate(t).unwrap();
            assert!(s.pose.minus(&base.plus(&(xi * (t / 0.5)))).norm() < 1e-13);
            assert!((s.velocity - xi / 0.5).norm() < 1e-12);
            assert!(s.acceleration.norm() < 1e-11);
        }
    }
}

/// Keys that zigzag by nearly π need control-point increments beyond π, which no
/// cumulative spline has: the solve reports that instead of returning a wrong curve.
#[test]
fn interpolate_keys_reports_impossible_zigzag() {
    let keys: Vec<SO3> = (0..8)
        .map(|k| SO3::exp(&Vector3::new(if k % 2 == 0 { 1.5 } else { -1.5 }, 0.0, 0.0)))
        .collect();
    match CubicBSpline::interpolate_keys(0.0, 1.0, &keys) {
        Err(LieError::NoConvergence { residual, .. }) => assert!(residual > 1e-6),
        other => panic!("expected NoConvergence, got {other:?}"),
    }
}

// ---------------------------------------------------------------------------------------
// bad input, domain, serde

#[test]
fn bad_construction_input_is_a_typed_error() {
    let points = vec![SO3::identity(); 4];
    for dt in [0.0, -0.1, -0.0] {
        assert!(matches!(
            CubicBSpline::new(0.0, dt, points.clone()),
            Err(LieError::InvalidParameter { name: "dt", .. })
        ));
    }
    for dt in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        assert!(matches!(
            CubicBSpline::new(0.0, dt, points.clone()),
            Err(LieError::NonFinite { .. })
        ));
    }
    for t0 in [f64::NAN, f64::INFINITY] {
        assert!(matches!(
            CubicBSpline::new(t0, 1.0, points.clone()),
            Err(LieError::NonFinite { .. })
        ));
    }
    assert!(matches!(
        CubicBSpline::new(0.0, 1e308, vec![SO3::identity(); 6]),
        Err(LieError::InvalidParameter { name: "dt", .. })
    ));
    for n in [0, 1, 3] {
        assert_eq!(
            CubicBSpline::new(0.0, 1.0, vec![SE3::identity(); n]),
            Err(LieError::TooFewPoints {
                what: "control points",
                needed: 4,
                got: n
            })
        );
    }
    for n in [0, 1] {
        assert!(matches!(
            CubicBSpline::interpolate_keys(0.0, 1.0, &vec![SO3::identity(); n]),
            Err(LieError::TooFewPoints { needed: 2, .. })
        ));
    }
    let keys = [SO3::identity(); 3];
    assert!(matches!(
        CubicBSpline::interpolate_keys(0.0, -1.0, &keys),
        Err(LieError::InvalidParameter { .. })
    ));
    assert!(matches!(
        CubicBSpline::interpolate_keys(f64::NAN, 1.0, &keys),
        Err(LieError::NonFinite { .. })
    ));
}

#[test]
fn times_outside_the_domain_are_a_typed_error() {
    let spline = CubicBSpline::new(1.0, 0.5, vec![SO3::identity(); 6]).unwrap();
    assert_eq!((spline.start_time(), spline.end_time()), (1.0, 2.5));
    // both ends are inside
    assert!(spline.evaluate(1.0).is_ok());
    assert!(spline.evaluate(2.5).is_ok());
    for t in [
        1.0 - 1e-12,
        2.5 + 1e-12,
        -5.0,
        100.0,
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
    ] {
        match spline.evaluate(t) {
            Err(LieError::OutOfDomain { start, end, .. }) => assert_eq!((start, end), (1.0, 2.5)),
            other => panic!("t = {t}: expected OutOfDomain, got {other:?}"),
        }
        assert!(matches!(spline.pose(t), Err(LieError::OutOfDomain { .. })));
    }
}

#[test]
fn serde_round_trip_and_validation() {
    let mut rng = Rng(31);
    let spline = CubicBSpline::new(0.5, 0.1, se3_walk(&mut rng, 6, 0.5)).unwrap();
    let json = serde_json::to_string(&spline).unwrap();
    let back: CubicBSpline<SE3> = serde_json::from_str(&json).unwrap();
    assert_eq!(back.control_points(), spline.control_points());
    assert_eq!(back.evaluate(0.73).unwrap(), spline.evaluate(0.73).unwrap());

    let sample = spline.evaluate(0.6).unwrap();
    let sample_back: SplineSample<SE3> =
        serde_json::from_str(&serde_json::to_string(&sample).unwrap()).unwrap();
    assert_eq!(sample_back, sample);

    // deserialising validates like `new`
    let so3 = CubicBSpline::new(0.0, 1.0, vec![SO3::identity(); 4]).unwrap();
    let json = serde_json::to_string(&so3).unwrap();
    assert!(json.contains("\"dt\":1.0"), "{json}");
    assert!(
        serde_json::from_str::<CubicBSpline<SO3>>(&json.replace("\"dt\":1.0", "\"dt\":-1.0"))
            .is_err()
    );
    let three = serde_json::to_string(&vec![SO3::identity(); 3]).unwrap();
    let short = format!("{{\"t0\":0.0,\"dt\":1.0,\"control_points\":{three}}}");
    assert!(serde_json::from_str::<CubicBSpline<SO3>>(&short).is_err());
}

/// Same input, bit-identical output.
#[test]
fn evaluation_is_deterministic() {
    let mut rng = Rng(41);
    let a = CubicBSpline::new(0.0, 0.1, so3_walk(&mut rng, 8, 0.7)).unwrap();
    let b = a.clone();
    for k in 0..50 {
        let t = 0.5 * f64::from(k) / 50.0;
        assert_eq!(a.evaluate(t).unwrap(), b.evaluate(t).unwrap());
    }
}

// ---------------------------------------------------------------------------------------
// least-squares fit

/// Σ_s |log(X(t_s)⁻¹ X_s)|², the cost `fit` minimises.
fn fit_cost<G: LieGroup>(
    spline: &CubicBSpline<G>,
    samples: &[(f64, G)],
    norm: impl Fn(&G::Tangent) -> f64,
) -> f64 {
    samples
        .iter()
        .map(|(t, x)| norm(&x.minus(&spline.pose(*t).unwrap())).powi(2))
        .sum()
}

/// Samples every tenth of a segment (both ends included).
fn dense_samples<G: LieGroup>(spline: &CubicBSpline<G>) -> Vec<(f64, G)> {
    let n = 10 * spline.segment_count();
    (0..=n)
        .map(|k| {
            let t = spline.start_time()
                + (spline.end_time() - spline.start_time()) * k as f64 / n as f64;
            (t, spline.pose(t).unwrap())
        })
        .collect()
}

/// Fitting the samples of a spline with its own knots gives back its control points.
#[test]
fn fit_recovers_the_control_points_of_a_sampled_spline() {
    let mut rng = Rng(51);
    let truth = CubicBSpline::new(0.4, 0.2, so3_walk(&mut rng, 9, 0.6)).unwrap();
    let fitted = CubicBSpline::fit(0.4, 0.2, 9, &dense_samples(&truth)).unwrap();
    let worst = truth
        .control_points()
        .iter()
        .zip(fitted.control_points())
        .map(|(a, b)| a.minus(b).norm())
        .fold(0.0, f64::max);
    assert!(worst < 1e-8, "SO3 control point error {worst:e}");

    let truth = CubicBSpline::new(-1.0, 0.5, se3_walk(&mut rng, 9, 0.6)).unwrap();
    let fitted = CubicBSpline::fit(-1.0, 0.5, 9, &dense_samples(&truth)).unwrap();
    let worst = truth
        .control_points()
        .iter()
        .zip(fitted.control_points())
        .map(|(a, b)| a.minus(b).norm())
        .fold(0.0, f64::max);
    assert!(worst < 1e-8, "SE3 control point error {worst:e}");
}

/// With noisy samples the fit is a least-squares optimum: its cost is below that of the
/// spline the samples came from, and no perturbation of a control point lowers it.
#[test]
fn fit_of_noisy_samples_is_a_least_squares_optimum() {
    let mut rng = Rng(52);
    let truth = CubicBSpline::new(0.0, 0.1, se3_walk(&mut rng, 10, 0.5)).unwrap();
    let samples: Vec<(f64, SE3)> = dense_samples(&truth)
        .into_iter()
        .map(|(t, x)| (t, x.plus(&(rng.vec6() * 1e-3))))
        .collect();
    let fitted = CubicBSpline::fit(0.0, 0.1, 10, &samples).unwrap();
    let cost = fit_cost(&fitted, &samples, |v| v.norm());
    assert!(cost < fit_cost(&truth, &samples, |v| v.norm()));
    let mut points = fitted.control_points().to_vec();
    for k in 0..points.len() {
        for axis in 0..6 {
            for sign in [-1.0, 1.0] {
                let original = points[k];
                let mut e = Vector6::zeros();
                e[axis] = sign * 1e-5;
                points[k] = original.plus(&e);
                let perturbed = CubicBSpline::new(0.0, 0.1, points.clone()).unwrap();
                // first-order change is zero at the optimum; second order is ~1e-10·cost scale
                let change = fit_cost(&perturbed, &samples, |v| v.norm()) - cost;
                assert!(
                    change > -1e-14,
                    "control point {k}, axis {axis}: cost falls by {change:e}"
                );
                points[k] = original;
            }
        }
    }
}

#[test]
fn fit_bad_input_is_a_typed_error() {
    let samples = [(0.5, SO3::identity()), (1.0, SO3::identity())];
    assert!(matches!(
        CubicBSpline::fit(0.0, 1.0, 3, &samples),
        Err(LieError::TooFewPoints { needed: 4, .. })
    ));
    assert!(matches!(
        CubicBSpline::<SO3>::fit(0.0, 1.0, 5, &[]),
        Err(LieError::TooFewPoints {
            what: "samples",
            ..
        })
    ));
    assert!(matches!(
        CubicBSpline::fit(0.0, 0.0, 5, &samples),
        Err(LieError::InvalidParameter { .. })
    ));
    for t in [-0.1, 2.5, f64::NAN] {
        assert!(matches!(
            CubicBSpline::fit(0.0, 1.0, 5, &[(t, SO3::identity())]),
            Err(LieError::OutOfDomain { .. })
        ));
    }
}
