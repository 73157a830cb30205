//! Agreement with Pinocchio 4 (`pip install pin`) on a humanoid-like model (nv 32) and on a
//! 155-DOF tree (free-flyer + 21 spherical + 86 revolute), both built from the same JSON
//! description in both programs. Fixtures and generator: `assets/reference/skeleton/`,
//! `scripts/reference/skeleton_pinocchio.py`. States come from the shared SplitMix64 stream.

use nalgebra::{DVector, Matrix6xX};
use serde_json::Value;
use skeleton::sample::{Rng, random_configuration};
use skeleton::*;

const TOL: f64 = 1e-10;

fn load(name: &str) -> (Model, Value) {
    let dir = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../assets/reference/skeleton/"
    );
    let model =
        Model::from_json(&std::fs::read_to_string(format!("{dir}{name}.model.json")).unwrap())
            .unwrap();
    let reference: Value = serde_json::from_str(
        &std::fs::read_to_string(format!("{dir}{name}.pinocchio.json")).unwrap(),
    )
    .unwrap();
    (model, reference)
}

fn vec_of(v: &Value) -> DVector<f64> {
    DVector::from_iterator(
        v.as_array().unwrap().len(),
        v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()),
    )
}

/// Worst relative error per quantity, ‖ours − pin‖∞ / ‖pin‖∞.
#[derive(Default)]
struct Worst(Vec<(&'static str, f64)>);

impl Worst {
    fn check(&mut self, what: &'static str, ours: &DVector<f64>, theirs: &DVector<f64>) {
        assert_eq!(ours.len(), theirs.len(), "{what}");
        let e = (ours - theirs).amax() / theirs.amax().max(1e-300);
        assert!(e < TOL, "{what}: relative error {e:e}");
        match self.0.iter_mut().find(|(w, _)| *w == what) {
            Some((_, m)) => *m = m.max(e),
            None => self.0.push((what, e)),
        }
    }
}

fn col_major(j: &Matrix6xX<f64>) -> DVector<f64> {
    DVector::from_column_slice(j.as_slice())
}

#[allow(clippy::print_stderr)]
fn compare(name: &str) {
    let (model, reference) = load(name);
    assert_eq!(model.nv() as u64, reference["nv"].as_u64().unwrap());
    assert_eq!(model.nq() as u64, reference["nq"].as_u64().unwrap());
    // described in depth-first order already: numbering is the description's
    assert!((1..=model.nbody()).all(|i| model.description_index(i) == i - 1));
    let frames: Vec<usize> = reference["frames"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| model.frame_index(f.as_str().unwrap()).unwrap())
        .collect();
    let (nv, nq) = (model.nv(), model.nq());
    let mut data = Data::new(&model);
    let mut rng = Rng::new(reference["seed"].as_u64().unwrap());
    let states = reference["states"].as_array().unwrap();
    assert!(states.len() >= 20);
    let mut worst = Worst::default();
    let mut j = Matrix6xX::zeros(nv);
    for (k, s) in states.iter().enumerate() {
        let q = random_configuration(&model, &mut rng);
        let v = rng.vector(nv, -1.0, 1.0);
        let a = rng.vector(nv, -1.0, 1.0);
        let tau_in = rng.vector(nv, -10.0, 10.0);
        let w = rng.vector(nv, -1.0, 1.0);
        let y = rng.vector(6, -1.0, 1.0);
        if k == 0 {
            assert_eq!(
                q,
                vec_of(&reference["first_q"]),
                "the two random streams differ"
            );
            assert_eq!(q.len(), nq);
        }
        worst.check(
            "rnea",
            rnea(&model, &mut data, &q, &v, &a).unwrap(),
            &vec_of(&s["rnea"]),
        );
        worst.check(
            "nle",
            nonlinear_effects(&model, &mut data, &q, &v).unwrap(),
            &vec_of(&s["nle"]),
        );
        worst.check(
            "aba",
            aba(&model, &mut data, &q, &v, &tau_in).unwrap(),
            &vec_of(&s["aba"]),
        );
        let m = crba(&model, &mut data, &q).unwrap().clone();
        let jw = compute_joint_jacobians(&model, &mut data, &q)
            .unwrap()
            .clone();
        let full = s.get("crba_upper").is_some();
        if full {
            let upper = DVector::from_iterator(
                nv * (nv + 1) / 2,
                (0..nv)
                    .flat_map(|r| (r..nv).map(move |c| (r, c)))
                    .map(|(r, c)| m[(r, c)]),
            );
            worst.check("crba", &upper, &vec_of(&s["crba_upper"]));
            worst.check(
                "jacobian_world",
                &col_major(&jw),
                &vec_of(&s["jacobian_world"]),
            );
        } else {
            worst.check("crba (diagonal)", &m.diagonal(), &vec_of(&s["crba_diag"]));
            worst.check("crba (M w)", &(&m * &w), &vec_of(&s["crba_times_w"]));
            worst.check(
                "jacobian_world (J^T y)",
                &(jw.transpose() * &y),
                &vec_of(&s["jacobian_world_t_y"]),
            );
        }
        for (n, &f) in frames.iter().enumerate() {
            frame_jacobian(&model, &data, f, ReferenceFrame::Local, &mut j).unwrap();
            if full {
                worst.check(
                    "frame_jacobian_local",
                    &col_major(&j),
                    &vec_of(&s["frame_jacobian_local"][n]),
                );
            } else {
                worst.check(
                    "frame_jacobian_local (J^T y)",
                    &(j.transpose() * &y),
                    &vec_of(&s["frame_jacobian_local_t_y"][n]),
                );
            }
            let jd = frame_jdot_v(&model, &mut data, f, ReferenceFrame::Local, &q, &v)
                .unwrap()
                .to_vector();
            worst.check(
                "frame_jdot_v_local",
                &DVector::from_column_slice(jd.as_slice()),
                &vec_of(&s["frame_jdot_v_local"][n]),
            );
            let jd = frame_jdot_v(
                &model,
                &mut data,
                f,
                ReferenceFrame::LocalWorldAligned,
                &q,
                &v,
            )
            .unwrap()
            .to_vector();
            worst.check(
                "frame_jdot_v_lwa",
                &DVector::from_column_slice(jd.as_slice()),
                &vec_of(&s["frame_jdot_v_lwa"][n]),
            );
        }
        let c = center_of_mass(&model, &mut data, &q).unwrap();
        worst.check(
            "com",
            &DVector::from_column_slice(c.as_slice()),
            &vec_of(&s["com"]),
        );
        let jc = com_jacobian(&model, &mut data, &q).unwrap().clone();
        if full {
            worst.check(
                "com_jacobian",
                &DVector::from_column_slice(jc.as_slice()),
                &vec_of(&s["com_jacobian"]),
            );
        } else {
            worst.check(
                "com_jacobian (J w)",
                &DVector::from_column_slice((&jc * &w).as_slice()),
                &vec_of(&s["com_jacobian"]),
            );
        }
        let ke = kinetic_energy(&model, &mut data, &q, &v).unwrap();
        worst.check(
            "kinetic_energy",
            &DVector::from_element(1, ke),
            &DVector::from_element(1, s["kinetic_energy"].as_f64().unwrap()),
        );
        let pe = potential_energy(&model, &mut data, &q).unwrap();
        worst.check(
            "potential_energy",
            &DVector::from_element(1, pe),
            &DVector::from_element(1, s["potential_energy"].as_f64().unwrap()),
        );
    }
    for (what, e) in &worst.0 {
        eprintln!(
            "{name} vs Pinocchio {}: {what} worst relative error {e:.2e} over {} states",
            reference["pinocchio_version"],
            states.len()
        );
    }
}

#[test]
fn humanoid32_matches_pinocchio() {
    compare("humanoid32");
}

#[test]
fn skeleton155_matches_pinocchio() {
    compare("skeleton155");
}
