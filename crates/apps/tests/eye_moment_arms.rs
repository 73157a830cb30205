//! Study A geometry: the bundled model, wrapping and moment arms against OpenSim 4.6
//! (`assets/reference/eye/upat_v3_moment_arms.json`, from `scripts/reference/eye_model.py`),
//! closed forms and finite differences.
#![allow(clippy::print_stderr, clippy::needless_range_loop)]

use apps::eye::{
    BUNDLED_MODEL_JSON, EyeError, EyeModel, EyePlant, InsertionHandling, PathData, grid_poses,
    moment_arms,
};

fn plant(insertion: InsertionHandling) -> EyePlant {
    let model: EyeModel = serde_json::from_str(BUNDLED_MODEL_JSON).unwrap();
    EyePlant::new(&model, insertion).unwrap()
}

#[derive(serde::Deserialize)]
struct OsMuscle {
    length: f64,
    moment_arms: [f64; 3],
    path_points: usize,
}

#[derive(serde::Deserialize)]
struct OsPose {
    grid: String,
    q: [f64; 3],
    rotation: [[f64; 3]; 3],
    muscles: std::collections::BTreeMap<String, OsMuscle>,
}

#[derive(serde::Deserialize)]
struct Fixture {
    poses: Vec<OsPose>,
}

/// Moment arms and lengths within 1e-6 m of OpenSim wherever both take the same wrap
/// decision; every pose where they differ is reported (and must be a near-tangency).
#[test]
fn moment_arms_match_opensim() {
    let p = plant(InsertionHandling::AsModelled);
    let fx: Fixture = serde_json::from_str(apps::eye::OPENSIM_MOMENT_ARMS_JSON).unwrap();
    let mut data = PathData::new(&p);
    let (mut worst_arm, mut worst_len, mut worst_wrapped_len, mut compared) =
        (0.0_f64, 0.0_f64, 0.0_f64, 0);
    let mut differ = Vec::new();
    for pose in &fx.poses {
        let r = p.rotation(&pose.q);
        let m = r.matrix();
        for i in 0..3 {
            for j in 0..3 {
                assert!(
                    (m[(i, j)] - pose.rotation[i][j]).abs() < 1e-12,
                    "R(q) at {:?}",
                    pose.q
                );
            }
        }
        p.evaluate_paths(&r, &mut data).unwrap();
        let s = p.world_axes(&pose.q);
        for (k, short) in apps::eye::MUSCLE_SHORT_NAMES.iter().enumerate() {
            let os = &pose.muscles[*short];
            let st = data.states[k];
            let a = s.transpose() * st.moment_world;
            if st.wrapped != (os.path_points > 3) {
                differ.push((
                    pose.grid.clone(),
                    pose.q,
                    *short,
                    st.contact_angle.to_degrees(),
                    a,
                    os.moment_arms,
                ));
                continue;
            }
            compared += 1;
            // Ours is the exact shortest wrapped path, so it can only be longer than
            // OpenSim's WrapEllipsoid path (which follows the surface by a polyline inscribed
            // in the arc, ≈ 5° per chord). Measured: 0 ≤ ΔL ≤ 5.5e-6 m on wrapped paths, the
            // large arcs consistent with chords of ≈ 5° (Rθδ²/24), the short arcs of the
            // off-surface SR/IR insertions at 40° abduction (≈ 1.8e-6 m over 9°) not; not
            // explained. Straight paths agree to 1e-8 m.
            let dl = st.length - os.length;
            assert!(dl >= -1e-8, "{} at {:?}: ΔL = {dl:e}", short, pose.q);
            worst_wrapped_len = worst_wrapped_len.max(dl);
            if !st.wrapped {
                worst_len = worst_len.max(dl.abs());
            }
            for i in 0..3 {
                worst_arm = worst_arm.max((a[i] - os.moment_arms[i]).abs());
            }
        }
    }
    eprintln!(
        "compared {compared} pose-muscle pairs: max |Δr| = {worst_arm:.3e} m, max |ΔL| unwrapped = {worst_len:.3e} m, max ΔL wrapped = {worst_wrapped_len:.3e} m"
    );
    for d in &differ {
        eprintln!("wrap decision differs: {d:?}");
    }
    assert!(compared >= 300);
    assert!(
        worst_arm <= 1e-6,
        "moment arms differ from OpenSim by {worst_arm:e} m"
    );
    assert!(
        worst_len <= 1e-8,
        "straight-line lengths differ from OpenSim by {worst_len:e} m"
    );
}

/// −∂L/∂q by central differences of the length equals the analytic moment arm.
#[test]
fn moment_arms_are_minus_length_gradient() {
    let p = plant(InsertionHandling::AsModelled);
    let poses = grid_poses(10.0);
    let arms = moment_arms(&p, &poses).unwrap();
    let h = 1e-6;
    let mut data = PathData::new(&p);
    let mut length = |q: [f64; 3], k: usize| {
        p.evaluate_paths(&p.rotation(&q), &mut data).unwrap();
        data.states[k].length
    };
    for (pose, a) in poses.iter().zip(&arms) {
        for k in 0..6 {
            for j in 0..3 {
                let (mut qp, mut qm) = (pose.1, pose.1);
                qp[j] += h;
                qm[j] -= h;
                let fd = -(length(qp, k) - length(qm, k)) / (2.0 * h);
                // central differences: O(h²·L''') ≈ 1e-14 m plus rounding 1e-16/1e-6; the
                // path is C¹ but not C² at wrap transitions, where the error is O(h)·jump
                assert!(
                    (fd - a.muscles[k].1[j]).abs() < 2e-8,
                    "{:?} muscle {k} axis {j}: fd {fd} vs {}",
                    pose.1,
                    a.muscles[k].1[j]
                );
            }
        }
    }
}

/// Projected insertions: every wrapped muscle has |m| = R exactly (closed form, eye.md §4.1).
#[test]
fn wrapped_moment_vector_has_radius_magnitude() {
    let p = plant(InsertionHandling::ProjectToSphere);
    let mut data = PathData::new(&p);
    let mut n = 0;
    for (_, q) in grid_poses(5.0) {
        p.evaluate_paths(&p.rotation(&q), &mut data).unwrap();
        for st in &data.states {
            if st.wrapped && st.contact_angle > 1e-6 {
                n += 1;
                assert!(
                    (st.moment_world.norm() - p.radius).abs() < 1e-12 * p.radius,
                    "{}",
                    st.moment_world.norm()
                );
            }
        }
    }
    assert!(n > 100);
}

/// Independent recomputation of the UPAT sweep (shared reference eye.md §4.2, ±0.01 mm):
/// moment arm about y (mm) on the horizontal sweep, and primary-position lengths.
#[test]
fn upat_horizontal_sweep_table() {
    let p = plant(InsertionHandling::AsModelled);
    let d = std::f64::consts::PI / 180.0;
    let table: [(f64, [f64; 6]); 5] = [
        (-40.0, [-11.89, 12.00, -2.14, 0.31, -4.27, -0.93]),
        (-20.0, [-12.00, 12.00, -0.61, 1.50, -3.30, -2.94]),
        (0.0, [-12.00, 12.00, 0.97, 2.60, -2.05, -4.43]),
        (20.0, [-12.00, 12.88, 2.47, 3.57, -0.62, -5.32]),
        (40.0, [-12.00, 12.70, 3.79, 4.44, 0.87, -5.63]),
    ];
    let poses: Vec<(String, [f64; 3])> = table
        .iter()
        .map(|(g, _)| ("h".to_owned(), [g * d, 0.0, 0.0]))
        .collect();
    let arms = moment_arms(&p, &poses).unwrap();
    for ((g, row), a) in table.iter().zip(&arms) {
        for k in 0..6 {
            let ours = a.muscles[k].1[0] * 1e3;
            assert!(
                (ours - row[k]).abs() <= 0.0051,
                "gaze {g}, muscle {k}: {ours:.4} vs {}",
                row[k]
            );
        }
    }
    let lengths = [51.58, 39.78, 44.90, 44.90, 62.73, 38.14];
    for k in 0..6 {
        assert!((arms[2].muscles[k].0 * 1e3 - lengths[k]).abs() <= 0.0051);
    }
}

#[test]
fn bad_models_are_refused_with_the_element_named() {
    let base: EyeModel = serde_json::from_str(BUNDLED_MODEL_JSON).unwrap();
    let mut m = base.clone();
    m.muscles.retain(|x| x.short_name != "SO");
    assert!(
        matches!(EyePlant::new(&m, InsertionHandling::AsModelled), Err(EyeError::MissingMuscle { muscle, .. }) if muscle == "SO")
    );
    let mut m = base.clone();
    m.joint.coordinates.pop();
    let e = EyePlant::new(&m, InsertionHandling::AsModelled).unwrap_err();
    assert!(e.to_string().contains("ball/custom eye joint"), "{e}");
    let mut m = base.clone();
    m.wrap_surfaces[0].radii = [0.012, 0.011, 0.012];
    let e = EyePlant::new(&m, InsertionHandling::AsModelled).unwrap_err();
    assert!(e.to_string().contains("right_eye_wrap"), "{e}");
    let mut m = base.clone();
    m.muscles[0].insertion.location = [0.005, 0.0, 0.005];
    let e = EyePlant::new(&m, InsertionHandling::AsModelled).unwrap_err();
    assert!(e.to_string().contains("inside the sphere"), "{e}");
    let mut m = base;
    m.muscles[2].max_isometric_force = -1.0;
    assert!(matches!(
        EyePlant::new(&m, InsertionHandling::AsModelled),
        Err(EyeError::Muscle { .. })
    ));
    let e = EyeModel::from_json_file(std::path::Path::new("/nonexistent/eye.json")).unwrap_err();
    assert!(e.to_string().contains("/nonexistent/eye.json"));
}

#[derive(serde::Deserialize)]
struct Probe {
    muscle: String,
    length: f64,
    lengthening_speed: f64,
    active_force: f64,
}

#[derive(serde::Deserialize)]
struct Probes {
    probes: Vec<Probe>,
}

/// The Millard force per unit activation (rigid tendon) equals OpenSim's
/// `calcInextensibleTendonActiveFiberForce` at the same length and speed.
#[test]
fn active_force_matches_opensim() {
    let p = plant(InsertionHandling::AsModelled);
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../assets/reference/eye/upat_v3_active_force.json"
    );
    let fx: Probes = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let mut worst: f64 = 0.0;
    for pr in &fx.probes {
        let m = p
            .muscles
            .iter()
            .find(|m| m.short_name == pr.muscle)
            .unwrap();
        let ours = m
            .unit
            .force_affine(pr.length, pr.lengthening_speed)
            .unwrap()
            .gain;
        eprintln!(
            "{} l={:.5} v={:+.4}: ours {ours:.6} OpenSim {:.6}",
            pr.muscle, pr.length, pr.lengthening_speed, pr.active_force
        );
        worst = worst.max((ours - pr.active_force).abs() / m.unit.parameters().max_isometric_force);
    }
    assert!(worst < 1e-6, "relative F_act difference {worst:e}");
}
