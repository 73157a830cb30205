//! Held-pose forward dynamics: a closed-form compound pendulum (gait2392's ankle), energy
//! conservation and fourth-order convergence (gait2392's spline knee, Rajagopal's coupled
//! patella), the inverse-dynamics round trip, OpenSim 4.6 on the same swing, and bad input.
#![allow(clippy::print_stderr)]

mod common;
use common::ROOT;

use musculoskeletal::forward_dynamics::{ForwardDynamicsData, RangeLimit, SimulationSettings};
use musculoskeletal::{DynamicsData, Model, MusculoskeletalError};
use nalgebra::{Matrix3, Rotation3, Vector3};

fn gait2392() -> Model {
    Model::import(format!(
        "{ROOT}assets/opensim/gait2392/subject01_simbody.osim"
    ))
    .unwrap()
}

fn rajagopal() -> Model {
    Model::import(format!(
        "{ROOT}assets/opensim/rajagopal2016/Rajagopal2016.osim"
    ))
    .unwrap()
}

/// Default pose with some coordinates set (degrees for angles).
fn pose(model: &Model, set: &[(&str, f64)]) -> Vec<f64> {
    let mut q = model.default_coordinates();
    for (name, v) in set {
        let k = model.coordinate_index(name).unwrap();
        q[k] = if model.is_rotational(k) {
            v.to_radians()
        } else {
            *v
        };
    }
    model.enforce_couplers(&mut q);
    q
}

fn no_forces(
    _t: f64,
    _q: &[f64],
    _qd: &[f64],
    tau: &mut [f64],
) -> Result<(), MusculoskeletalError> {
    tau.fill(0.0);
    Ok(())
}

/// gait2392's ankle is a fixed-axis hinge: with everything else held, the foot (talus, calcaneus,
/// toes) is a compound pendulum `I θ̈ = a · Σ mᵢ (cᵢ(θ) − p) × g`. The axis a, a point p on it,
/// the centres cᵢ and the inertia about the axis are computed here from the body poses and the
/// file's mass properties only (no dynamics algorithm), and the 1-DOF ODE is integrated with a
/// 10× finer RK4 step. Agreement to 1e-7 rad over 1 s: RK4's global error at h = 1 ms for this
/// ω ≈ 11 rad/s pendulum is ~1e-9 rad; a relative inertia error of 1e-7 would already show.
#[test]
fn ankle_swing_matches_the_compound_pendulum_ode() {
    let model = gait2392();
    let q0 = pose(
        &model,
        &[
            ("hip_flexion_r", 90.0),
            ("knee_angle_r", -90.0),
            ("ankle_angle_r", 25.0),
        ],
    );
    let ka = model.coordinate_index("ankle_angle_r").unwrap();
    let mut dd = DynamicsData::new(&model);
    let foot = ["talus_r", "calcn_r", "toes_r"];
    let bodies = &model.description().skeleton.bodies;
    let poses_at = |dd: &mut DynamicsData, da: f64| {
        let mut q = q0.clone();
        q[ka] += da;
        model.body_poses(dd, &q).unwrap()
    };
    let x0 = poses_at(&mut dd, 0.0);
    let x1 = poses_at(&mut dd, 0.5);
    let tal = model.body_index("talus_r").unwrap();
    // relative motion of the talus: rotation about a through p
    let rrel = x1[tal].rotation * x0[tal].rotation.transpose();
    let t = x1[tal].translation - rrel * x0[tal].translation;
    let (axis, angle) = Rotation3::from_matrix_unchecked(rrel).axis_angle().unwrap();
    assert!(
        (angle - 0.5).abs() < 1e-12,
        "pure rotation by the coordinate"
    );
    let a = axis.into_inner();
    let p = (Matrix3::identity() - rrel).pseudo_inverse(1e-9).unwrap() * t;
    assert!(
        ((Matrix3::identity() - rrel) * p - t).norm() < 1e-12,
        "no translation along a"
    );
    // mass properties of the foot in the world at q0
    let g = model.skeleton().gravity();
    let (mut mass, mut moment, mut inertia) = (0.0, Vector3::zeros(), 0.0);
    for name in foot {
        let b = model.body_index(name).unwrap();
        let desc = bodies.iter().find(|d| d.name == name).unwrap();
        let r = x0[b].rotation;
        let c = x0[b].translation + r * Vector3::from(desc.com);
        let [ixx, iyy, izz, ixy, ixz, iyz] = desc.inertia;
        let ic = Matrix3::new(ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz);
        let d = c - p;
        let d_perp = d - a * a.dot(&d);
        inertia +=
            (a.transpose() * r * ic * r.transpose() * a)[0] + desc.mass * d_perp.norm_squared();
        moment += desc.mass * d;
        mass += desc.mass;
    }
    assert!(mass > 1.0 && inertia > 0.0);
    // I θ̈ = a · (R(a, θ − θ₀) D) × g, D = Σ m (c − p)
    let accel = |th: f64| {
        let rot = Rotation3::from_axis_angle(&nalgebra::Unit::new_unchecked(a), th - q0[ka]);
        a.dot(&(rot * moment).cross(&g)) / inertia
    };
    let (duration, h) = (1.0, 1e-3);
    let mut ode = vec![(q0[ka], 0.0)];
    let (mut th, mut w) = (q0[ka], 0.0);
    let hf = h / 10.0;
    for _ in 0..1000 {
        for _ in 0..10 {
            let (k1x, k1v) = (w, accel(th));
            let (k2x, k2v) = (w + 0.5 * hf * k1v, accel(th + 0.5 * hf * k1x));
            let (k3x, k3v) = (w + 0.5 * hf * k2v, accel(th + 0.5 * hf * k2x));
            let (k4x, k4v) = (w + hf * k3v, accel(th + hf * k3x));
            th += hf / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x);
            w += hf / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
        }
        ode.push((th, w));
    }
    let mut data = ForwardDynamicsData::new(&model, &["ankle_angle_r"]).unwrap();
    let settings = SimulationSettings {
        duration,
        step: h,
        ..Default::default()
    };
    let traj = model
        .simulate(&mut data, &settings, &q0, &[0.0], no_forces)
        .unwrap();
    assert_eq!(traj.time.len(), 1001);
    let mut worst: f64 = 0.0;
    let mut swing: f64 = 0.0;
    for (v, (th, _)) in traj.values.iter().zip(&ode) {
        worst = worst.max((v[0] - th).abs());
        swing = swing.max((v[0] - q0[ka]).abs());
    }
    eprintln!(
        "ankle pendulum: m = {mass:.4} kg, I = {inertia:.6} kg·m², swing {swing:.3} rad, worst |Δθ| = {worst:.3e} rad"
    );
    assert!(swing > 0.3, "the foot swings ({swing} rad)");
    assert!(worst < 1e-7, "FD vs compound-pendulum ODE: {worst:e} rad");
}

/// Worst |Δ| of the free values between two trajectories at common times (`b` sampled
/// `ratio`× more often).
fn worst_difference(
    a: &musculoskeletal::forward_dynamics::Trajectory,
    b: &musculoskeletal::forward_dynamics::Trajectory,
    ratio: usize,
) -> f64 {
    let mut w: f64 = 0.0;
    for (i, va) in a.values.iter().enumerate() {
        for (x, y) in va.iter().zip(&b.values[i * ratio]) {
            w = w.max((x - y).abs());
        }
    }
    w
}

fn energy_drift(t: &musculoskeletal::forward_dynamics::Trajectory) -> (f64, f64) {
    let e0 = t.kinetic_energy[0] + t.potential_energy[0];
    let drift = t
        .kinetic_energy
        .iter()
        .zip(&t.potential_energy)
        .map(|(k, p)| (k + p - e0).abs())
        .fold(0.0, f64::max);
    let ke_max = t.kinetic_energy.iter().copied().fold(0.0, f64::max);
    (drift, ke_max)
}

/// gait2392's knee translations are `SimmSpline`s of the angle: C¹ only (f″ jumps at the
/// knots), so the joint's bias acceleration jumps there and RK4 drops to first order across a
/// knot. Between knots (knee −80° … −70°; hip at 74° so the shank hangs near −75.5°) the
/// dynamics are smooth: energy is conserved to 1e-9 of the peak kinetic energy and halving the
/// step divides the error by ≈ 16 (12–20 accepted).
#[test]
fn knee_and_ankle_conserve_energy_and_converge_at_fourth_order_between_knots() {
    let model = gait2392();
    let q0 = pose(
        &model,
        &[
            ("hip_flexion_r", 74.0),
            ("knee_angle_r", -73.0),
            ("ankle_angle_r", 2.0),
        ],
    );
    // start 3° off the hanging equilibrium of both joints (Newton on the accelerations)
    let free = ["knee_angle_r", "ankle_angle_r"];
    let mut q0 = q0;
    let mut data = ForwardDynamicsData::new(&model, &free).unwrap();
    let ks: Vec<usize> = data.free().to_vec();
    let zero = vec![0.0; model.ncoord()];
    for _ in 0..50 {
        let a0 = model
            .free_accelerations(&mut data, &q0, &[0.0, 0.0], &zero)
            .unwrap()
            .to_vec();
        let mut jac = nalgebra::Matrix2::zeros();
        for (c, &k) in ks.iter().enumerate() {
            let mut q = q0.clone();
            q[k] += 1e-6;
            let a = model
                .free_accelerations(&mut data, &q, &[0.0, 0.0], &zero)
                .unwrap();
            for r in 0..2 {
                jac[(r, c)] = (a[r] - a0[r]) / 1e-6;
            }
        }
        let dx = jac
            .lu()
            .solve(&nalgebra::Vector2::new(-a0[0], -a0[1]))
            .unwrap();
        let cap = 5f64.to_radians() / dx.amax().max(5f64.to_radians());
        for (c, &k) in ks.iter().enumerate() {
            q0[k] += cap * dx[c];
        }
    }
    let a = model
        .free_accelerations(&mut data, &q0, &[0.0, 0.0], &zero)
        .unwrap();
    assert!(a.iter().all(|a| a.abs() < 1e-9), "equilibrium: {a:?}");
    eprintln!(
        "hanging equilibrium: knee {:.3}°, ankle {:.3}°",
        q0[ks[0]].to_degrees(),
        q0[ks[1]].to_degrees()
    );
    for &k in &ks {
        q0[k] += 3f64.to_radians();
    }
    let run = |h: f64| {
        let mut data = ForwardDynamicsData::new(&model, &free).unwrap();
        let s = SimulationSettings {
            duration: 1.0,
            step: h,
            ..Default::default()
        };
        model
            .simulate(&mut data, &s, &q0, &[0.0, 0.0], no_forces)
            .unwrap()
    };
    let (t4, t2, t1) = (run(8e-3), run(4e-3), run(2e-3));
    let knee = t1.values.iter().map(|v| v[0].to_degrees());
    let (lo, hi) = knee.fold((f64::MAX, f64::MIN), |(a, b), k| (a.min(k), b.max(k)));
    assert!(
        lo > -80.0 && hi < -70.0,
        "knee stays between knots: {lo}..{hi}°"
    );
    let (drift, ke_max) = energy_drift(&t1);
    let e42 = worst_difference(&t4, &t2, 2);
    let e21 = worst_difference(&t2, &t1, 2);
    eprintln!(
        "gait2392 knee+ankle between knots: knee {lo:.2}..{hi:.2}°, KE_max {ke_max:.4} J, drift {drift:.3e} J ({:.2e} rel), Δ(8,4 ms) {e42:.3e}, Δ(4,2 ms) {e21:.3e}, ratio {:.2}",
        drift / ke_max,
        e42 / e21
    );
    assert!(ke_max > 0.01, "the leg swings ({ke_max} J)");
    assert!(drift < 1e-9 * ke_max, "energy drift {drift:e} J");
    let ratio = e42 / e21;
    assert!((12.0..20.0).contains(&ratio), "convergence ratio {ratio}");
}

/// A large swing of gait2392's knee and ankle (knee −50° → beyond −120°) crosses many spline
/// knots: energy drift over 1 s at h = 1 ms is measured at 3.3e-5 of the peak kinetic energy
/// and bounded here by 1e-4; with a C∞ knee (Rajagopal, below) the drift is 1e-6 or better.
#[test]
fn large_knee_swing_energy_drift_across_spline_knots() {
    let model = gait2392();
    let q0 = pose(
        &model,
        &[
            ("hip_flexion_r", 90.0),
            ("knee_angle_r", -50.0),
            ("ankle_angle_r", 10.0),
        ],
    );
    let mut data = ForwardDynamicsData::new(&model, &["knee_angle_r", "ankle_angle_r"]).unwrap();
    let s = SimulationSettings::default();
    let t = model
        .simulate(&mut data, &s, &q0, &[0.0, 0.0], no_forces)
        .unwrap();
    let (drift, ke_max) = energy_drift(&t);
    eprintln!(
        "gait2392 large swing: KE_max {ke_max:.4} J, drift {drift:.3e} J ({:.2e} rel)",
        drift / ke_max
    );
    assert!(ke_max > 1.0, "the leg swings ({ke_max} J)");
    assert!(drift < 1e-4 * ke_max, "energy drift {drift:e} J");
}

/// ID of the FD result gives back the applied forces on the free coordinates: for random
/// states and applied forces, `fold(ID(q, q̇, q̈) − τ)` vanishes on the free coordinates to
/// 1e-9 N·m relative (CRBA and RNEA are separate algorithms; only rounding remains).
fn id_round_trip(model: &Model, free: &[&str], q0: &[f64]) -> f64 {
    let mut data = ForwardDynamicsData::new(model, free).unwrap();
    let mut dd = DynamicsData::new(model);
    let mut rng = skeleton::sample::Rng::new(11);
    let mut worst: f64 = 0.0;
    for _ in 0..20 {
        let mut q = q0.to_vec();
        for &k in data.free() {
            q[k] += rng.uniform(-0.3, 0.3);
        }
        let u: Vec<f64> = (0..free.len()).map(|_| rng.uniform(-5.0, 5.0)).collect();
        let tau: Vec<f64> = (0..model.ncoord())
            .map(|_| rng.uniform(-50.0, 50.0))
            .collect();
        model.free_accelerations(&mut data, &q, &u, &tau).unwrap();
        let (qf, qdf, qddf) = (
            data.coordinates().to_vec(),
            data.speeds().to_vec(),
            data.full_accelerations().to_vec(),
        );
        let id = model
            .inverse_dynamics(&mut dd, &qf, &qdf, &qddf, &[])
            .unwrap();
        let mut r: Vec<f64> = id.iter().zip(&tau).map(|(a, b)| a - b).collect();
        model.fold_onto_independent(&qf, &mut r);
        let scale = 1.0 + tau.iter().fold(0.0_f64, |m, t| m.max(t.abs()));
        for &k in data.free() {
            worst = worst.max(r[k].abs() / scale);
        }
    }
    worst
}

#[test]
fn inverse_dynamics_of_the_result_gives_back_the_forces() {
    let model = gait2392();
    let q0 = pose(&model, &[("hip_flexion_r", 90.0), ("knee_angle_r", -90.0)]);
    let w = id_round_trip(
        &model,
        &[
            "hip_flexion_r",
            "knee_angle_r",
            "ankle_angle_r",
            "lumbar_extension",
        ],
        &q0,
    );
    eprintln!("gait2392 ID round trip: {w:.3e}");
    assert!(w < 1e-9, "{w:e}");
}

/// Rajagopal 2016: the patella (`knee_angle_r_beta`) is a coupled coordinate of the knee.
/// Freeing the knee must move it through the coupler: the ID round trip holds on the folded
/// knee equation, and the energy (which includes the patella's motion) is conserved.
#[test]
fn coupled_patella_round_trip_and_energy() {
    let model = rajagopal();
    let kb = model.coordinate_index("knee_angle_r_beta").unwrap();
    assert!(model.is_dependent(kb));
    let q0 = pose(&model, &[("hip_flexion_r", 90.0), ("knee_angle_r", 60.0)]);
    let w = id_round_trip(&model, &["knee_angle_r", "ankle_angle_r"], &q0);
    eprintln!("Rajagopal ID round trip: {w:.3e}");
    assert!(w < 1e-9, "{w:e}");
    let mut data = ForwardDynamicsData::new(&model, &["knee_angle_r"]).unwrap();
    let s = SimulationSettings {
        duration: 0.5,
        step: 1e-3,
        ..Default::default()
    };
    let t = model
        .simulate(&mut data, &s, &q0, &[0.0], no_forces)
        .unwrap();
    let (drift, ke_max) = energy_drift(&t);
    eprintln!("Rajagopal knee swing: KE_max {ke_max:.4} J, drift {drift:.3e} J");
    assert!(ke_max > 1.0);
    assert!(drift < 1e-6 * ke_max, "energy drift {drift:e} J");
    // the bad choice is refused with the coupler named
    let e = ForwardDynamicsData::new(&model, &["knee_angle_r_beta"]).unwrap_err();
    assert!(e.to_string().contains("knee_angle_r"), "{e}");
}

/// A range limit stops the knee near its bound, and damping dissipates energy.
#[test]
fn range_limit_holds_the_knee_inside_its_range() {
    let model = gait2392();
    let kk = model.coordinate_index("knee_angle_r").unwrap();
    let hi = model.coordinates()[kk].range[1];
    // thigh horizontal, shank kicked forward hard
    let q0 = pose(&model, &[("hip_flexion_r", 90.0), ("knee_angle_r", -30.0)]);
    let mut data = ForwardDynamicsData::new(&model, &["knee_angle_r"]).unwrap();
    let s = SimulationSettings {
        duration: 0.5,
        step: 5e-4,
        range_limit: Some(RangeLimit {
            stiffness: 5000.0,
            damping: 20.0,
            transition: 0.5f64.to_radians(),
        }),
        ..Default::default()
    };
    let t = model
        .simulate(&mut data, &s, &q0, &[12.0], no_forces)
        .unwrap();
    let peak = t.values.iter().map(|v| v[0]).fold(f64::MIN, f64::max);
    let engaged = t.limit_forces.iter().any(|f| f[0] < -1.0);
    eprintln!(
        "knee peak {:.2}° (bound {:.2}°)",
        peak.to_degrees(),
        hi.to_degrees()
    );
    assert!(engaged, "the limit engaged");
    let last = t.values.last().unwrap()[0];
    assert!(peak > hi && peak < hi + 10f64.to_radians(), "peak {peak}");
    assert!(last < hi, "pushed back inside: {last}");
    // without the limit the knee swings far past the bound
    let free = SimulationSettings {
        range_limit: None,
        ..s
    };
    let t = model
        .simulate(&mut data, &free, &q0, &[12.0], no_forces)
        .unwrap();
    let peak_free = t.values.iter().map(|v| v[0]).fold(f64::MIN, f64::max);
    eprintln!("knee peak without limit {:.2}°", peak_free.to_degrees());
    assert!(peak_free > hi + 30f64.to_radians());
}

#[test]
fn bad_input_gives_typed_errors() {
    let model = gait2392();
    assert!(matches!(
        ForwardDynamicsData::new(&model, &["knee_angle_x"]),
        Err(MusculoskeletalError::UnknownReference { ref name, .. }) if name == "knee_angle_x"
    ));
    assert!(ForwardDynamicsData::new(&model, &[]).is_err());
    let e = ForwardDynamicsData::new(&model, &["knee_angle_r", "knee_angle_r"]).unwrap_err();
    assert!(e.to_string().contains("twice"), "{e}");
    let mut data = ForwardDynamicsData::new(&model, &["knee_angle_r"]).unwrap();
    let q = model.default_coordinates();
    let n = model.ncoord();
    let e = model
        .free_accelerations(&mut data, &q, &[0.0, 0.0], &vec![0.0; n])
        .unwrap_err();
    assert!(e.to_string().contains("free speeds"), "{e}");
    let e = model
        .free_accelerations(&mut data, &q[1..], &[0.0], &vec![0.0; n])
        .unwrap_err();
    assert!(e.to_string().contains("coordinates"), "{e}");
    let mut tau = vec![0.0; n];
    tau[3] = f64::NAN;
    let e = model
        .free_accelerations(&mut data, &q, &[0.0], &tau)
        .unwrap_err();
    assert!(e.to_string().contains("pelvis_tx"), "{e}");
    let e = model
        .free_accelerations(&mut data, &q, &[f64::INFINITY], &vec![0.0; n])
        .unwrap_err();
    assert!(e.to_string().contains("knee_angle_r"), "{e}");
    for s in [
        SimulationSettings {
            step: 0.0,
            ..Default::default()
        },
        SimulationSettings {
            duration: f64::NAN,
            ..Default::default()
        },
        SimulationSettings {
            record_every: 0,
            ..Default::default()
        },
        SimulationSettings {
            range_limit: Some(RangeLimit {
                stiffness: -1.0,
                damping: 0.0,
                transition: 0.01,
            }),
            ..Default::default()
        },
    ] {
        let e = model
            .simulate(&mut data, &s, &q, &[0.0], no_forces)
            .unwrap_err();
        assert!(
            matches!(e, MusculoskeletalError::InvalidInput { .. }),
            "{e}"
        );
    }
    // a callback's non-finite force is caught and named
    let s = SimulationSettings {
        duration: 0.01,
        ..Default::default()
    };
    let e = model
        .simulate(&mut data, &s, &q, &[0.0], |_t, _q, _qd, tau: &mut [f64]| {
            tau.fill(0.0);
            tau[9] = f64::NAN;
            Ok::<(), MusculoskeletalError>(())
        })
        .unwrap_err();
    assert!(e.to_string().contains("knee_angle_r"), "{e}");
    // wrong tension count
    let mut path = musculoskeletal::PathData::new(&model);
    let mut out = vec![0.0; n];
    assert!(
        model
            .tension_generalized_forces(&mut path, &q, &[1.0], &mut out)
            .is_err()
    );
}

/// OpenSim 4.6 on the same problem (every other coordinate locked, muscles disabled, released
/// from rest; `scripts/reference/musculoskeletal_forward_dynamics.py`, RK-Merson at 1e-12).
/// Between knots our RK4 at 1 ms is 4th-order accurate (step-halving error ~1e-10 rad, above):
/// measured 4e-12 rad, required 1e-9. Across knots (C¹ splines: first order for fixed steps)
/// we run at 0.1 ms, where the first-order error is ~1e-6 rad: measured 1.2e-6, required 1e-5.
#[test]
fn held_pose_swing_matches_opensim() {
    let model = gait2392();
    let fx = common::json("gait2392_forward_dynamics.json");
    for (case, step, tol) in [
        ("knee_between_knots", 1e-3, 1e-9),
        ("knee_ankle_large_swing", 1e-4, 1e-5),
    ] {
        let c = &fx["cases"][case];
        let free: Vec<&str> = c["free"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_str().unwrap())
            .collect();
        let mut q0 = model.default_coordinates();
        for (k, info) in model.coordinates().iter().enumerate() {
            q0[k] = c["start"][&info.name].as_f64().unwrap();
        }
        let mut data = ForwardDynamicsData::new(&model, &free).unwrap();
        let s = SimulationSettings {
            duration: 1.0,
            step,
            record_every: (0.01 / step).round() as usize,
            range_limit: None,
        };
        let u0 = vec![0.0; free.len()];
        let t = model.simulate(&mut data, &s, &q0, &u0, no_forces).unwrap();
        let times = common::floats(&c["time"]);
        assert_eq!(t.time.len(), times.len());
        let mut worst: f64 = 0.0;
        for (i, v) in c["values"].as_array().unwrap().iter().enumerate() {
            assert!((t.time[i] - times[i]).abs() < 1e-9);
            for (a, b) in t.values[i].iter().zip(common::floats(v)) {
                worst = worst.max((a - b).abs());
            }
        }
        eprintln!("{case}: worst |Δ| vs OpenSim {worst:.3e} rad");
        assert!(worst < tol, "{case}: {worst:e} rad");
    }
}
