//! Every Jacobian and adjoint against central finite differences of its definition, at
//! random, near-identity (×1e-8, the small-angle branches) and near-π points; plus the
//! algebraic identities between them (manif's test scheme).
//!
//! Finite differences use step h = 1e-6: truncation O(h²) ≈ 1e-12 and round-off
//! O(ε/h) ≈ 1e-10, so 1e-7 is a bound that a wrong sign or coefficient cannot meet.

use liegroup::{LieGroup, SE3, SO3, se3, so3};
use nalgebra::{Matrix3, Matrix6, SMatrix, SVector, Vector3, Vector6};

const H: f64 = 1e-6;
const TOL: f64 = 1e-7;

mod common;
use common::Rng;

/// Central-difference Jacobian of f: ℝⁿ → ℝᵐ at x.
fn fd<const M: usize, const N: usize>(
    f: impl Fn(&SVector<f64, N>) -> SVector<f64, M>,
    x: &SVector<f64, N>,
) -> SMatrix<f64, M, N> {
    let mut j = SMatrix::<f64, M, N>::zeros();
    for i in 0..N {
        let mut e = SVector::<f64, N>::zeros();
        e[i] = H;
        j.set_column(i, &((f(&(x + e)) - f(&(x - e))) / (2.0 * H)));
    }
    j
}

/// Rotation vectors to test: random, scaled into the small-angle branches, and near π.
fn so3_points() -> Vec<Vector3<f64>> {
    let mut rng = Rng(7);
    let mut pts = Vec::new();
    for _ in 0..20 {
        let v = rng.vec::<3>();
        pts.push(v);
        pts.push(v * 1e-8);
        pts.push(v.normalize() * (std::f64::consts::PI - 1e-3));
        pts.push(v.normalize() * 0.1);
    }
    pts.push(Vector3::zeros());
    pts
}

fn assert_close<const M: usize, const N: usize>(
    what: &str,
    a: &SMatrix<f64, M, N>,
    b: &SMatrix<f64, M, N>,
    tol: f64,
) {
    let err = (a - b).abs().max();
    assert!(
        err <= tol,
        "{what}: max abs error {err:e} > {tol:e}\n{a}\n{b}"
    );
}

#[test]
fn so3_jacobians_match_finite_differences() {
    for phi in so3_points() {
        let r = SO3::exp(&phi);
        // Jr: log(exp(φ)⁻¹ exp(φ + δ))
        let jr = fd(
            |d| r.between(&SO3::exp(&(phi + d))).log(),
            &Vector3::zeros(),
        );
        assert_close("Jr", &so3::right_jacobian(&phi), &jr, TOL);
        // Jl: log(exp(φ + δ) exp(φ)⁻¹)
        let jl = fd(
            |d| SO3::exp(&(phi + d)).compose(&r.inverse()).log(),
            &Vector3::zeros(),
        );
        assert_close("Jl", &so3::left_jacobian(&phi), &jl, TOL);
        // Jr⁻¹: d log(R exp(δ)) / dδ
        let jr_inv = fd(|d| r.plus(d).log(), &Vector3::zeros());
        assert_close("Jr⁻¹", &so3::right_jacobian_inverse(&phi), &jr_inv, TOL);
        // Jl⁻¹: d log(exp(δ) R) / dδ
        let jl_inv = fd(|d| SO3::exp(d).compose(&r).log(), &Vector3::zeros());
        assert_close("Jl⁻¹", &so3::left_jacobian_inverse(&phi), &jl_inv, TOL);
        // Ad: log(R exp(δ) R⁻¹)
        let ad = fd(
            |d| r.compose(&SO3::exp(d)).compose(&r.inverse()).log(),
            &Vector3::zeros(),
        );
        assert_close("Ad", &r.adjoint(), &ad, TOL);
    }
}

#[test]
fn so3_identities() {
    for phi in so3_points() {
        let r = SO3::exp(&phi).matrix();
        let (jl, jr) = (so3::left_jacobian(&phi), so3::right_jacobian(&phi));
        let (jli, jri) = (
            so3::left_jacobian_inverse(&phi),
            so3::right_jacobian_inverse(&phi),
        );
        let i = Matrix3::identity();
        assert_close("Jl = R Jr", &jl, &(r * jr), 1e-14);
        assert_close("Jr(−φ) = Jl(φ)", &so3::right_jacobian(&-phi), &jl, 1e-15);
        assert_close("Jl Jl⁻¹ = I", &(jl * jli), &i, 1e-14);
        assert_close("Jr Jr⁻¹ = I", &(jr * jri), &i, 1e-14);
        assert_close("Ad = Jl Jr⁻¹", &(jl * jri), &r, 1e-14);
        assert_close("vee∘hat", &so3::vee(&so3::hat(&phi)), &phi, 0.0);
    }
}

fn se3_points() -> Vec<Vector6<f64>> {
    let mut rng = Rng(11);
    so3_points()
        .into_iter()
        .map(|phi| {
            let rho = rng.vec::<3>() * 2.0;
            Vector6::new(rho.x, rho.y, rho.z, phi.x, phi.y, phi.z)
        })
        .collect()
}

#[test]
fn se3_jacobians_match_finite_differences() {
    for xi in se3_points() {
        let x = SE3::exp(&xi);
        let z = Vector6::zeros();
        let jr = fd(|d| x.between(&SE3::exp(&(xi + d))).log(), &z);
        assert_close("Jr6", &se3::right_jacobian6(&xi), &jr, TOL);
        let jl = fd(|d| SE3::exp(&(xi + d)).compose(&x.inverse()).log(), &z);
        assert_close("Jl6", &se3::left_jacobian6(&xi), &jl, TOL);
        let jr_inv = fd(|d| x.plus(d).log(), &z);
        assert_close("Jr6⁻¹", &se3::right_jacobian6_inverse(&xi), &jr_inv, TOL);
        let jl_inv = fd(|d| SE3::exp(d).compose(&x).log(), &z);
        assert_close("Jl6⁻¹", &se3::left_jacobian6_inverse(&xi), &jl_inv, TOL);
        let ad = fd(|d| x.compose(&SE3::exp(d)).compose(&x.inverse()).log(), &z);
        assert_close("Ad6", &x.adjoint(), &ad, TOL);
        // the adjoint action of the trait is the adjoint matrix
        let eta = Vector6::new(0.3, -0.1, 0.2, 0.5, 0.4, -0.6);
        assert_close(
            "Ad·η",
            &LieGroup::adjoint_action(&x, &eta),
            &(x.adjoint() * eta),
            1e-14,
        );
        // the bracket is the derivative of the adjoint: d/dt Ad_exp(tξ) η at 0 = ad_ξ η
        let dad = fd(
            |t| SE3::exp(&(xi * t[0])).adjoint() * eta,
            &nalgebra::Vector1::new(0.0),
        );
        assert_close(
            "ad",
            &SE3::bracket(&xi, &eta),
            &dad.column(0).into_owned(),
            TOL,
        );
        assert_close(
            "ad matrix",
            &(se3::small_adjoint(&xi) * eta),
            &SE3::bracket(&xi, &eta),
            1e-15,
        );
    }
}

#[test]
fn se3_identities() {
    for xi in se3_points() {
        let ad = SE3::exp(&xi).adjoint();
        let (jl, jr) = (se3::left_jacobian6(&xi), se3::right_jacobian6(&xi));
        let i = Matrix6::identity();
        assert_close("Jl = Ad Jr", &jl, &(ad * jr), 1e-13);
        assert_close(
            "Jl Jl⁻¹ = I",
            &(jl * se3::left_jacobian6_inverse(&xi)),
            &i,
            1e-13,
        );
        assert_close(
            "Jr Jr⁻¹ = I",
            &(jr * se3::right_jacobian6_inverse(&xi)),
            &i,
            1e-13,
        );
        assert_close("vee6∘hat6", &se3::vee6(&se3::hat6(&xi)), &xi, 0.0);
    }
}

#[test]
fn so3_bracket_is_derivative_of_adjoint() {
    for phi in so3_points() {
        let eta = Vector3::new(0.3, -0.7, 0.2);
        let dad = fd(
            |t| SO3::exp(&(phi * t[0])).act(&eta),
            &nalgebra::Vector1::new(0.0),
        );
        assert_close(
            "ad3",
            &SO3::bracket(&phi, &eta),
            &dad.column(0).into_owned(),
            TOL,
        );
    }
}

/// The small-angle branch (θ ≈ 1e-8 and below the series thresholds) agrees with the
/// closed form evaluated just above its threshold, scaled: no sign slip like manif #223 or
/// sophus-rs's Jl.
#[test]
fn small_angle_branch_is_consistent() {
    let axis = Vector3::new(0.48, -0.6, 0.64);
    for &theta in &[
        1e-12,
        1e-9,
        1e-8,
        1e-5,
        0.099_999_999,
        0.1,
        0.100_000_001,
        0.5,
        0.500_000_001,
    ] {
        let phi = axis * theta;
        let jl = so3::left_jacobian(&phi);
        // first order: I + ½Φ
        let first = Matrix3::identity() + so3::hat(&phi) * 0.5;
        assert!(
            (jl - first).abs().max() <= theta * theta,
            "Jl at θ = {theta}"
        );
        let jli = so3::left_jacobian_inverse(&phi);
        let first_inv = Matrix3::identity() - so3::hat(&phi) * 0.5;
        assert!(
            (jli - first_inv).abs().max() <= theta * theta,
            "Jl⁻¹ at θ = {theta}"
        );
    }
}
