//! `sinew tensions` on gait2392 subject01_walk1 (OpenSim's example data with its measured
//! ground reaction forces): the LP balances the torques, the tensions stay in their Hill
//! bounds, the contact QP's forces balance the root rows and track the force plates.

use std::path::PathBuf;

use apps::tensions::{GroupsArg, TensionInputs, analyse, tensions};
use musculoskeletal::Model;
use musculoskeletal::motion::Storage;
use musculoskeletal::tensions::{TensionAnalysis, TensionOptions};

fn asset(p: &str) -> PathBuf {
    PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../assets/opensim/gait2392/"
    ))
    .join(p)
}

fn inputs(loads: bool) -> TensionInputs {
    let mut i = TensionInputs::new(
        asset("subject01_simbody.osim"),
        asset("subject01_walk1_ik.mot"),
        std::env::temp_dir().join("sinew-tensions-test"),
    );
    if loads {
        i.external_loads = Some(asset("subject01_walk1_grf.xml"));
    }
    // one stride of the right foot: heel strike ≈ 0.6 s, next ≈ 1.7 s; every 2nd frame
    i.options = TensionOptions {
        time_range: Some((0.6, 1.8)),
        step_interval: 2,
        ..TensionOptions::default()
    };
    i
}

fn run(loads: bool) -> (Model, TensionAnalysis) {
    let i = inputs(loads);
    let model = Model::import(&i.model).unwrap();
    let motion = Storage::from_file(&i.coordinates).unwrap();
    let r = analyse(&model, &motion, &i, true).unwrap();
    (model, r)
}

fn column(s: &Storage, label: &str) -> Vec<f64> {
    s.column_by_label(label).unwrap()
}

#[test]
fn measured_loads_torques_balanced_within_bounds() {
    let (_, r) = run(true);
    assert!(r.tensions.nrow() > 30);
    // the wires can produce every torque of gait2392's legs and back: zero slack
    assert!(r.max_slack <= 1e-6, "max slack {}", r.max_slack);
    assert!(r.slack_frames.is_empty());
    for i in 0..r.tensions.nrow() {
        let (f, b) = (r.tensions.row(i).unwrap(), r.bounds.row(i).unwrap());
        for (j, (f, b)) in f.iter().zip(b).enumerate() {
            // interior-point solutions sit within ~1e-8 relative of their bounds
            assert!(
                *f >= -1e-6 && *f <= b + 1e-6 * b.max(1.0),
                "frame {i} wire {} tension {f} bound {b}",
                r.tensions.labels()[j]
            );
        }
    }
    assert_eq!(r.root.len(), 6);
    assert!(!r.groups.is_empty());
}

/// The QP's estimate against the force plates, foot by foot. The bounds were fixed from the
/// whole 0.5–2.5 s trial (vertical RMS 57/54 N against peaks of 803/810 N, r = 0.988/0.990):
/// the estimate carries the model's and the kinematics' errors (segment inertias, marker
/// noise), so a few per cent of body weight is what it can reach.
#[test]
fn contact_qp_tracks_force_plates() {
    let (_, r) = run(true);
    assert_eq!(r.contact_check.len(), 6);
    for c in &r.contact_check {
        if c.axis == 1 {
            assert!(
                c.rms_error < 0.10 * c.peak_measured,
                "foot {} vertical RMS {} vs peak {}",
                c.foot,
                c.rms_error,
                c.peak_measured
            );
            assert!(
                c.correlation > 0.95,
                "foot {} r = {}",
                c.foot,
                c.correlation
            );
        }
        if c.axis == 0 {
            // anterior–posterior shear: the sign changes (braking, propulsion) are followed
            assert!(
                c.correlation > 0.7,
                "foot {} shear r = {}",
                c.foot,
                c.correlation
            );
        }
    }
}

/// Without loads the contact forces come from the QP alone. Independent check of the
/// bookkeeping: OpenSim-style inverse dynamics of the same motion (the ID tool, no loads)
/// gives the root forces along ground x, y, z (gait2392's pelvis translations are along the
/// ground axes); they must equal the estimated foot forces plus the QP's root residual.
#[test]
fn contact_forces_balance_the_root_rows() {
    let (model, r) = run(false);
    let i = inputs(false);
    let motion = Storage::from_file(&i.coordinates).unwrap();
    let id = musculoskeletal::tools::inverse_dynamics(
        &model,
        &motion,
        Some(6.0),
        Some((0.6, 1.8)),
        &|_, _| Ok(Vec::new()),
        &|_| {},
    )
    .unwrap();
    let c = r.contact.as_ref().unwrap();
    let mut worst = 0.0_f64;
    for (axis, coord) in ["x", "y", "z"]
        .iter()
        .zip(["pelvis_tx", "pelvis_ty", "pelvis_tz"])
    {
        let total: Vec<f64> = column(c, &format!("r_force_{axis}"))
            .iter()
            .zip(column(c, &format!("l_force_{axis}")))
            .zip(column(c, &format!("root_{coord}")))
            .map(|((a, b), e)| a + b + e)
            .collect();
        let tau = column(&id, &format!("{coord}_force"));
        for (k, &t) in c.time().iter().enumerate() {
            let row = id
                .time()
                .iter()
                .position(|&x| (x - t).abs() < 1e-9)
                .unwrap();
            worst = worst.max((total[k] - tau[row]).abs());
        }
    }
    // same spline derivatives and RNEA: agreement to round-off and solver tolerance
    assert!(worst < 1e-4, "root force mismatch {worst} N");
    // and the residual is small where the feet are down: body weight ≈ 720 N is carried
    let ty = column(c, "root_pelvis_ty");
    let carried = ty.iter().filter(|e| e.abs() < 20.0).count();
    assert!(
        carried * 10 >= ty.len() * 9,
        "{carried} of {} frames",
        ty.len()
    );
}

#[test]
fn writes_tables_and_summary() {
    let mut i = inputs(true);
    i.options.time_range = Some((0.8, 1.0));
    i.out = std::env::temp_dir().join(format!("sinew-tensions-{}", std::process::id()));
    i.groups = GroupsArg::Strands;
    let r = tensions(&i, true).unwrap();
    for f in [
        "tensions.sto",
        "tension_bounds.sto",
        "residuals.sto",
        "contact_forces.sto",
        "measured_ground_forces.sto",
        "summary.json",
    ] {
        assert!(i.out.join(f).is_file(), "{f}");
    }
    let back = Storage::from_file(i.out.join("tensions.sto")).unwrap();
    assert_eq!(back.ncol(), r.tensions.ncol());
    assert_eq!(back.nrow(), r.tensions.nrow());
    let _ = std::fs::remove_dir_all(&i.out);
}

#[test]
fn bad_input_is_named() {
    let model = Model::import(asset("subject01_simbody.osim")).unwrap();
    let motion = Storage::from_file(asset("subject01_walk1_ik.mot")).unwrap();
    // a group naming a muscle the model lacks
    let dir = std::env::temp_dir().join(format!("sinew-tensions-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let groups = dir.join("groups.toml");
    std::fs::write(
        &groups,
        "[[group]]\nname = \"quads\"\nmembers = [\"vas_med_r\", \"vastus_maximus_r\"]\n",
    )
    .unwrap();
    let mut i = inputs(false);
    i.groups = GroupsArg::File(groups);
    let e = analyse(&model, &motion, &i, true).unwrap_err().to_string();
    assert!(e.contains("vastus_maximus_r") && e.contains("quads"), "{e}");
    // a contact point on a body the model lacks
    let contact = dir.join("contact.toml");
    std::fs::write(
        &contact,
        "[[points]]\nname = \"heel\"\nbody = \"hoof_r\"\nlocation = [0.0, 0.0, 0.0]\n",
    )
    .unwrap();
    let mut i = inputs(false);
    i.contact = Some(contact.clone());
    let e = analyse(&model, &motion, &i, true).unwrap_err().to_string();
    assert!(e.contains("hoof_r") && e.contains("heel"), "{e}");
    // a non-physical friction coefficient
    std::fs::write(
        &contact,
        "friction = -1.0\n[[points]]\nname = \"heel\"\nbody = \"calcn_r\"\nlocation = [0.0, 0.0, 0.0]\n",
    )
    .unwrap();
    let e = analyse(&model, &motion, &i, true).unwrap_err().to_string();
    assert!(e.contains("friction") && e.contains("-1"), "{e}");
    // a motion with no coordinate of the model
    let t: Vec<f64> = (0..20).map(|k| k as f64 * 0.1).collect();
    let other = Storage::new("x", vec!["wing_angle".into()], t.clone(), t, false).unwrap();
    let e = analyse(&model, &other, &inputs(false), true)
        .unwrap_err()
        .to_string();
    assert!(e.contains("no column matches"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}
