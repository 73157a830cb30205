//! Cross-checks between RNEA, CRBA, LDLᵀ and ABA, and energy identities.

mod common;
use common::*;
use nalgebra::DVector;
use skeleton::sample::Rng;
use skeleton::*;

#[test]
fn rnea_equals_mass_matrix_times_a_plus_nonlinear_effects() {
    let mut worst: f64 = 0.0;
    for model in models() {
        let mut data = Data::new(&model);
        let mut rng = Rng::new(11);
        for k in 0..6 {
            let (q, v, a) = state(&model, &mut rng, k);
            let tau = rnea(&model, &mut data, &q, &v, &a).unwrap().clone();
            let nle = nonlinear_effects(&model, &mut data, &q, &v)
                .unwrap()
                .clone();
            let m = crba(&model, &mut data, &q).unwrap().clone();
            let e = rel(&(&m * &a + &nle), &tau, 1e-300);
            worst = worst.max(e);
            assert!(
                e < 1e-12,
                "{}: |Ma + nle − τ|/|τ| = {e:e}",
                model.description().name
            );
            // columns of M are RNEA differences
            let z = DVector::zeros(model.nv());
            let nle0 = rnea(&model, &mut data, &q, &v, &z).unwrap().clone();
            assert!(rel(&nle0, &nle, 1e-300) < 1e-14);
            // gravity = RNEA at v = a = 0
            let g = gravity_torques(&model, &mut data, &q).unwrap().clone();
            let g2 = rnea(&model, &mut data, &q, &z, &z).unwrap().clone();
            assert!(rel(&g, &g2, 1e-300) < 1e-14);
        }
    }
    assert!(worst > 0.0);
    note("|M a + nle − RNEA(a)|∞/|τ|∞ (4 models × 6 states)", worst);
}

#[test]
fn mass_matrix_columns_are_rnea_differences() {
    // Pinocchio unittest/crba.cpp: M e_k = RNEA(q, v, e_k) − RNEA(q, v, 0)
    let mut worst: f64 = 0.0;
    for model in models() {
        let mut data = Data::new(&model);
        let mut rng = Rng::new(18);
        let (q, v, _) = state(&model, &mut rng, 1);
        let m = crba(&model, &mut data, &q).unwrap().clone();
        let z = DVector::zeros(model.nv());
        let b = rnea(&model, &mut data, &q, &v, &z).unwrap().clone();
        for k in 0..model.nv() {
            let mut e = z.clone();
            e[k] = 1.0;
            let col = rnea(&model, &mut data, &q, &v, &e).unwrap() - &b;
            let err = (col - m.column(k)).amax() / m.amax();
            worst = worst.max(err);
            assert!(
                err < 1e-12,
                "{} column {k}: {err:e}",
                model.description().name
            );
        }
    }
    note("M column vs RNEA difference, relative to max|M|", worst);
}

#[test]
fn mass_matrix_is_symmetric_positive_definite() {
    for model in models() {
        let mut data = Data::new(&model);
        let mut rng = Rng::new(12);
        for k in 0..4 {
            let (q, _, _) = state(&model, &mut rng, k);
            let m = crba(&model, &mut data, &q).unwrap().clone();
            assert_eq!(m, m.transpose());
            let eig = m.clone().symmetric_eigen().eigenvalues;
            assert!(
                eig.min() > 0.0,
                "{}: min eigenvalue {}",
                model.description().name,
                eig.min()
            );
        }
    }
}

#[test]
fn aba_inverts_rnea_and_matches_ldlt_forward_dynamics() {
    let (mut w1, mut w2): (f64, f64) = (0.0, 0.0);
    for model in models() {
        let mut data = Data::new(&model);
        let mut rng = Rng::new(13);
        for k in 0..6 {
            let (q, v, a) = state(&model, &mut rng, k);
            let tau = rnea(&model, &mut data, &q, &v, &a).unwrap().clone();
            let ddq = aba(&model, &mut data, &q, &v, &tau).unwrap().clone();
            let e = rel(&ddq, &a, 1e-300);
            assert!(
                e < 1e-11,
                "{}: |ABA(RNEA(a)) − a|/|a| = {e:e}",
                model.description().name
            );
            let ddq2 = forward_dynamics(&model, &mut data, &q, &v, &tau)
                .unwrap()
                .clone();
            let e2 = rel(&ddq2, &a, 1e-300);
            w1 = w1.max(e);
            w2 = w2.max(e2);
            assert!(
                e2 < 1e-11,
                "{}: LDLᵀ forward dynamics error {e2:e}",
                model.description().name
            );
        }
    }
    note("|ABA(RNEA(a)) − a|∞/|a|∞", w1);
    note("|LDLᵀ forward dynamics(RNEA(a)) − a|∞/|a|∞", w2);
}

#[test]
fn ldlt_matches_dense_solve() {
    for model in models() {
        let mut data = Data::new(&model);
        let mut rng = Rng::new(14);
        let (q, _, _) = state(&model, &mut rng, 1);
        let m = crba(&model, &mut data, &q).unwrap().clone();
        ldlt_factor(&model, &mut data).unwrap();
        let b = rng.vector(model.nv(), -1.0, 1.0);
        let mut x = b.clone();
        ldlt_solve(&model, &data, &mut x).unwrap();
        let dense = m.clone().cholesky().unwrap().solve(&b);
        assert!(rel(&x, &dense, 1e-300) < 1e-11);
        assert!(rel(&(&m * &x), &b, 1e-300) < 1e-12);
    }
}

#[test]
fn kinetic_energy_is_half_v_m_v() {
    let mut worst: f64 = 0.0;
    for model in models() {
        let mut data = Data::new(&model);
        let mut rng = Rng::new(15);
        for k in 1..5 {
            let (q, v, _) = state(&model, &mut rng, k);
            let m = crba(&model, &mut data, &q).unwrap().clone();
            let ke = kinetic_energy(&model, &mut data, &q, &v).unwrap();
            let quad = 0.5 * v.dot(&(&m * &v));
            worst = worst.max(((ke - quad) / ke).abs());
            assert!(
                ((ke - quad) / ke).abs() < 1e-13,
                "{}: {ke} vs {quad}",
                model.description().name
            );
        }
    }
    note("|½vᵀMv − Σ body KE|/KE", worst);
}

#[test]
fn power_balance_de_dt_equals_tau_dot_v() {
    // along q(t) = q ⊕ (v t + ½ a t²), v(t) = v + a t with a = ABA(τ): dE/dt = τ·v
    let mut worst: f64 = 0.0;
    for model in models() {
        let mut data = Data::new(&model);
        let mut rng = Rng::new(16);
        for k in 1..4 {
            let (q, v, _) = state(&model, &mut rng, k);
            let tau = rng.vector(model.nv(), -5.0, 5.0);
            let a = aba(&model, &mut data, &q, &v, &tau).unwrap().clone();
            let h = 2e-4;
            let mut energy = |s: f64| {
                let dq = &v * s + &a * (0.5 * s * s);
                let qs = plus(&model, &q, &dq, 1.0);
                let vs = &v + &a * s;
                kinetic_energy(&model, &mut data, &qs, &vs).unwrap()
                    + potential_energy(&model, &mut data, &qs).unwrap()
            };
            // central difference with one Richardson step (truncation O(h⁴))
            let d1 = (energy(h) - energy(-h)) / (2.0 * h);
            let d2 = (energy(0.5 * h) - energy(-0.5 * h)) / h;
            let de = (4.0 * d2 - d1) / 3.0;
            let p = tau.dot(&v);
            let scale = tau.abs().dot(&v.abs());
            worst = worst.max((de - p).abs() / scale);
            assert!(
                (de - p).abs() < 1e-9 * scale,
                "{}: dE/dt {de} vs τ·v {p}",
                model.description().name
            );
        }
    }
    note("|dE/dt (FD) − τ·v| / Σ|τ||v|", worst);
}

#[test]
fn external_forces_enter_as_jacobian_transpose() {
    for model in models() {
        let mut data = Data::new(&model);
        let mut rng = Rng::new(17);
        let (q, v, a) = state(&model, &mut rng, 2);
        let nb = model.nbody();
        let fext: Vec<Force> = (0..=nb)
            .map(|_| Force::from_vector(&nalgebra::Vector6::from_fn(|_, _| rng.uniform(-3.0, 3.0))))
            .collect();
        let tau0 = rnea(&model, &mut data, &q, &v, &a).unwrap().clone();
        let tau = rnea_with_external_forces(&model, &mut data, &q, &v, &a, &fext)
            .unwrap()
            .clone();
        compute_joint_jacobians(&model, &mut data, &q).unwrap();
        let mut expect = tau0.clone();
        let mut j = nalgebra::Matrix6xX::zeros(model.nv());
        for (i, fi) in fext.iter().enumerate().skip(1) {
            frame_jacobian(&model, &data, i, ReferenceFrame::Local, &mut j).unwrap();
            expect -= j.transpose() * fi.to_vector();
        }
        assert!(rel(&tau, &expect, 1e-300) < 1e-12);
        // ABA with the same forces inverts it
        let ddq = aba_with_external_forces(&model, &mut data, &q, &v, &tau, &fext)
            .unwrap()
            .clone();
        assert!(rel(&ddq, &a, 1e-300) < 1e-11);
    }
}

#[test]
fn description_order_does_not_change_the_dynamics() {
    // shuffle the bodies of a random tree: the model renumbers depth-first; results per
    // joint (matched by joint name) are unchanged
    let d = skeleton::sample::mixed_random(21, 25);
    let mut shuffled = d.clone();
    let mut rng = Rng::new(5);
    for k in (1..shuffled.bodies.len()).rev() {
        let j = (rng.next_u64() % (k as u64 + 1)) as usize;
        shuffled.bodies.swap(k, j);
    }
    let (ma, mb) = (Model::new(d).unwrap(), Model::new(shuffled).unwrap());
    assert!(ma.is_depth_first() && mb.is_depth_first());
    // the shuffled description was not in depth-first order: the builder renumbered it
    assert!((1..=mb.nbody()).any(|i| mb.description_index(i) != i - 1));
    let (mut da, mut db) = (Data::new(&ma), Data::new(&mb));
    let (q, v, a) = state(&ma, &mut rng, 1);
    // map a's per-joint slices to b's layout
    let map = |x: &DVector<f64>, velocity: bool| {
        let mut y = DVector::zeros(x.len());
        for i in 1..=ma.nbody() {
            let j = mb.body_index(ma.body_name(i)).unwrap();
            let (n, sa, sb) = if velocity {
                (ma.joint(i).nv(), ma.idx_v(i), mb.idx_v(j))
            } else {
                (ma.joint(i).nq(), ma.idx_q(i), mb.idx_q(j))
            };
            y.rows_mut(sb, n).copy_from(&x.rows(sa, n));
        }
        y
    };
    let ta = rnea(&ma, &mut da, &q, &v, &a).unwrap().clone();
    let tb = rnea(
        &mb,
        &mut db,
        &map(&q, false),
        &map(&v, true),
        &map(&a, true),
    )
    .unwrap()
    .clone();
    assert!(rel(&map(&ta, true), &tb, 1e-300) < 1e-13);
    // the mass matrices agree entry by entry after the permutation (Pinocchio's CRBA is
    // silently wrong on non-depth-first numberings: liegroup.md §4.1)
    let m_a = crba(&ma, &mut da, &q).unwrap().clone();
    let m_b = crba(&mb, &mut db, &map(&q, false)).unwrap().clone();
    for c in 0..ma.nv() {
        let col = map(&m_a.column(c).into_owned(), true);
        let e = map(
            &DVector::from_fn(ma.nv(), |r, _| if r == c { 1.0 } else { 0.0 }),
            true,
        );
        let cb = e.iter().position(|x| *x == 1.0).unwrap();
        assert!((col - m_b.column(cb)).amax() < 1e-13);
    }
    let ka = kinetic_energy(&ma, &mut da, &q, &v).unwrap();
    let kb = kinetic_energy(&mb, &mut db, &map(&q, false), &map(&v, true)).unwrap();
    assert!(((ka - kb) / ka).abs() < 1e-14);
}

#[test]
fn power_balance_per_joint_kind() {
    // one chain root(free) → body of each kind → revolute, so each joint model's S and c_J are exercised
    let base = skeleton::sample::mixed_random(3, 7);
    for k in 1..base.bodies.len() {
        let mut d = base.clone();
        let mut b = d.bodies[k].clone();
        b.joint.parent = "root".into();
        let mut tip = d.bodies[1].clone();
        tip.name = "tip".into();
        tip.joint.name = "tip_joint".into();
        tip.joint.parent = b.name.clone();
        tip.joint.kind = JointKindDescription::Revolute {
            axis: [0.3, 0.5, 0.8],
        };
        tip.joint.coordinates.clear();
        d.bodies = vec![d.bodies[0].clone(), b.clone(), tip];
        let model = Model::new(d).unwrap();
        let mut data = Data::new(&model);
        let mut rng = Rng::new(16);
        let (q, v, _) = state(&model, &mut rng, 1);
        let tau = rng.vector(model.nv(), -5.0, 5.0);
        let a = aba(&model, &mut data, &q, &v, &tau).unwrap().clone();
        let h = 2e-4;
        let mut energy = |s: f64| {
            let dq = &v * s + &a * (0.5 * s * s);
            let qs = plus(&model, &q, &dq, 1.0);
            let vs = &v + &a * s;
            kinetic_energy(&model, &mut data, &qs, &vs).unwrap()
                + potential_energy(&model, &mut data, &qs).unwrap()
        };
        // central difference with one Richardson step (truncation O(h⁴))
        let d1 = (energy(h) - energy(-h)) / (2.0 * h);
        let d2 = (energy(0.5 * h) - energy(-0.5 * h)) / h;
        let de = (4.0 * d2 - d1) / 3.0;
        let p = tau.dot(&v);
        let scale = tau.abs().dot(&v.abs());
        assert!(
            (de - p).abs() < 1e-9 * scale,
            "{:?}: dE/dt {de} vs τ·v {p}",
            b.joint.kind
        );
    }
}

#[test]
fn results_are_bit_identical_across_runs_and_fresh_workspaces() {
    let model = Model::new(skeleton::sample::mixed_random(9, 30)).unwrap();
    let mut rng = Rng::new(19);
    let (q, v, a) = state(&model, &mut rng, 1);
    let run = |data: &mut Data| {
        let tau = rnea(&model, data, &q, &v, &a).unwrap().clone();
        let m = crba(&model, data, &q).unwrap().clone();
        let ddq = aba(&model, data, &q, &v, &tau).unwrap().clone();
        (tau, m, ddq)
    };
    let mut d1 = Data::new(&model);
    let first = run(&mut d1);
    let again = run(&mut d1);
    let fresh = run(&mut Data::new(&model));
    assert_eq!(first, again);
    assert_eq!(first, fresh);
}
