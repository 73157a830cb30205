//! exp, log and composition on SO(3) and SE(3) against Sophus (sophuspy 1.2.0) on random
//! and edge inputs (`assets/reference/liegroup/sophus.json`, made by
//! `scripts/reference/liegroup_sophus.py`).
//!
//! Tolerances: both libraries are accurate to a few ulp, so matrices must agree to 4e-15
//! per entry (translations up to ~10 m: 4e-15 relative to max(1, |t|)) and logarithms to
//! 1e-14 relative to max(1, θ) — the round-trip bound. At exactly θ = π, where ±φ
//! are both logarithms, either sign is accepted, and the result must still map back.

// The measured figures are printed for `cargo test -- --nocapture`.
#![allow(clippy::print_stderr)]

use liegroup::{SE3, SO3};
use nalgebra::{Matrix3, Matrix4, Vector3, Vector6};
use serde::Deserialize;

#[derive(Deserialize)]
struct Fixture {
    generator: String,
    so3_exp: Vec<So3Exp>,
    so3_log: Vec<So3Log>,
    so3_compose: Vec<Compose3>,
    se3_exp: Vec<Se3Exp>,
    se3_log: Vec<Se3Log>,
    se3_compose: Vec<Compose6>,
}
#[derive(Deserialize)]
struct So3Exp {
    phi: Vector3<f64>,
    matrix: [f64; 9],
}
#[derive(Deserialize)]
struct So3Log {
    matrix: [f64; 9],
    phi: Vector3<f64>,
}
#[derive(Deserialize)]
struct Compose3 {
    ma: [f64; 9],
    mb: [f64; 9],
    matrix: [f64; 9],
    log: Vector3<f64>,
}
#[derive(Deserialize)]
struct Se3Exp {
    xi: Vector6<f64>,
    matrix: [f64; 16],
    exact_rotation: [f64; 9],
    exact_translation: Vector3<f64>,
}
#[derive(Deserialize)]
struct Se3Log {
    matrix: [f64; 16],
    xi: Vector6<f64>,
}
#[derive(Deserialize)]
struct Compose6 {
    ma: [f64; 16],
    mb: [f64; 16],
    matrix: [f64; 16],
    log: Vector6<f64>,
}

fn fixture() -> Fixture {
    let text = include_str!("../assets/reference/liegroup/sophus.json");
    let f: Fixture = serde_json::from_str(text).expect("fixture parses");
    assert!(f.generator.starts_with("sophuspy"));
    f
}

fn m3(rows: &[f64; 9]) -> Matrix3<f64> {
    Matrix3::from_row_slice(rows)
}
fn m4(rows: &[f64; 16]) -> Matrix4<f64> {
    Matrix4::from_row_slice(rows)
}

const MAT_TOL: f64 = 4e-15;
const LOG_TOL: f64 = 1e-14;

/// Distance between two rotation vectors, allowing ±φ at θ = π.
fn log_distance(ours: &Vector3<f64>, theirs: &Vector3<f64>) -> f64 {
    let d = (ours - theirs).norm();
    if (theirs.norm() - std::f64::consts::PI).abs() < 1e-12 {
        d.min((ours + theirs).norm())
    } else {
        d
    }
}

#[test]
fn so3_matches_sophus() {
    let f = fixture();
    let mut worst = [0.0_f64; 4];
    for c in &f.so3_exp {
        let e = (SO3::exp(&c.phi).matrix() - m3(&c.matrix)).abs().max();
        worst[0] = worst[0].max(e);
    }
    for c in &f.so3_log {
        let r = SO3::from_matrix(&m3(&c.matrix)).unwrap();
        let e = log_distance(&r.log(), &c.phi) / c.phi.norm().max(1.0);
        worst[1] = worst[1].max(e);
        // and it maps back onto the matrix
        let back = (SO3::exp(&r.log()).matrix() - m3(&c.matrix)).abs().max();
        assert!(
            back < MAT_TOL,
            "exp(log(R)) off by {back:e} for {:?}",
            c.matrix
        );
    }
    for c in &f.so3_compose {
        let ab = SO3::from_matrix(&m3(&c.ma)).unwrap() * SO3::from_matrix(&m3(&c.mb)).unwrap();
        worst[2] = worst[2].max((ab.matrix() - m3(&c.matrix)).abs().max());
        worst[3] = worst[3].max(log_distance(&ab.log(), &c.log) / c.log.norm().max(1.0));
    }
    eprintln!(
        "SO3 vs Sophus: exp {:.2e}, log {:.2e}, compose {:.2e}, log∘compose {:.2e}",
        worst[0], worst[1], worst[2], worst[3]
    );
    assert!(worst[0] <= MAT_TOL && worst[2] <= MAT_TOL, "{worst:?}");
    assert!(worst[1] <= LOG_TOL && worst[3] <= LOG_TOL, "{worst:?}");
}

#[test]
fn se3_matches_sophus() {
    let f = fixture();
    let mut worst = [0.0_f64; 4];
    let scale = |m: &Matrix4<f64>| m.fixed_view::<3, 1>(0, 3).norm().max(1.0);
    // exp: against the exact value everywhere, and against Sophus wherever Sophus itself
    // is within tolerance of the exact value (it is not near θ = 1e-8; those are counted)
    let mut sophus_off = 0;
    let mut worst_exact = 0.0_f64;
    for c in &f.se3_exp {
        let theirs = m4(&c.matrix);
        let mut exact = Matrix4::identity();
        exact
            .fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&m3(&c.exact_rotation));
        exact
            .fixed_view_mut::<3, 1>(0, 3)
            .copy_from(&c.exact_translation);
        let ours = SE3::exp(&c.xi).matrix();
        worst_exact = worst_exact.max((ours - exact).abs().max() / scale(&exact));
        if (theirs - exact).abs().max() / scale(&exact) > MAT_TOL {
            sophus_off += 1;
            continue;
        }
        worst[0] = worst[0].max((ours - theirs).abs().max() / scale(&theirs));
    }
    eprintln!(
        "SE3 exp vs exact {worst_exact:.2e}; Sophus outside tolerance of exact in {sophus_off} of {} cases",
        f.se3_exp.len()
    );
    assert!(worst_exact <= MAT_TOL, "SE3 exp vs exact: {worst_exact:e}");
    assert!(
        sophus_off < f.se3_exp.len() / 4,
        "too few cases left to compare with Sophus"
    );
    for c in &f.se3_log {
        let x = SE3::from_matrix(&m4(&c.matrix)).unwrap();
        let ours = x.log();
        let theta = c.xi.fixed_rows::<3>(3).norm();
        if (theta - std::f64::consts::PI).abs() < 1e-12 {
            // ±φ ambiguity: only the round trip is defined
            let back = (SE3::exp(&ours).matrix() - m4(&c.matrix)).abs().max();
            assert!(
                back <= MAT_TOL * scale(&m4(&c.matrix)),
                "round trip at π: {back:e}"
            );
            continue;
        }
        let e = (ours - c.xi).norm() / c.xi.norm().max(1.0);
        worst[1] = worst[1].max(e);
    }
    for c in &f.se3_compose {
        let ab = SE3::from_matrix(&m4(&c.ma)).unwrap() * SE3::from_matrix(&m4(&c.mb)).unwrap();
        let theirs = m4(&c.matrix);
        worst[2] = worst[2].max((ab.matrix() - theirs).abs().max() / scale(&theirs));
        let theta = c.log.fixed_rows::<3>(3).norm();
        if (theta - std::f64::consts::PI).abs() > 1e-12 {
            worst[3] = worst[3].max((ab.log() - c.log).norm() / c.log.norm().max(1.0));
        }
    }
    eprintln!(
        "SE3 vs Sophus: exp {:.2e}, log {:.2e}, compose {:.2e}, log∘compose {:.2e}",
        worst[0], worst[1], worst[2], worst[3]
    );
    assert!(worst[0] <= MAT_TOL && worst[2] <= MAT_TOL, "{worst:?}");
    assert!(worst[1] <= LOG_TOL && worst[3] <= LOG_TOL, "{worst:?}");
}
