//! SE(3), rigid-body motions, stored as a rotation [`SO3`] and a translation.
//!
//! Tangent vectors are ξ = (ρ, φ) ∈ ℝ⁶, **translational part first** (as Sophus, manif and
//! Barfoot), with exp(ξ) = (exp(φ), Jl(φ)ρ). Matrices acting on tangents use the same
//! block order; the Jacobians are Barfoot's (State Estimation for Robotics, 2017, §7.1.5).

use nalgebra::{Isometry3, Matrix3, Matrix4, Matrix6, Point3, Translation3, Vector3, Vector6};
use serde::{Deserialize, Serialize};

use crate::coeffs;
use crate::error::{LieError, check_finite};
use crate::group::LieGroup;
use crate::so3::{self, SO3, hat};

/// A rigid-body motion (pose) in SE(3): `p ↦ R p + t`.
///
/// ```
/// use liegroup::SE3;
/// use nalgebra::{Vector3, Vector6};
/// // a pure translation by (1, 2, 3)
/// let x = SE3::exp(&Vector6::new(1.0, 2.0, 3.0, 0.0, 0.0, 0.0));
/// assert_eq!(x.act(&Vector3::zeros()), Vector3::new(1.0, 2.0, 3.0));
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct SE3 {
    /// Rotation part R.
    pub rotation: SO3,
    /// Translation part t (m).
    pub translation: Vector3<f64>,
}

/// Splits ξ into (ρ, φ).
#[inline]
fn split(xi: &Vector6<f64>) -> (Vector3<f64>, Vector3<f64>) {
    (
        xi.fixed_rows::<3>(0).into_owned(),
        xi.fixed_rows::<3>(3).into_owned(),
    )
}

/// Joins (ρ, φ) into ξ.
#[inline]
fn join(rho: &Vector3<f64>, phi: &Vector3<f64>) -> Vector6<f64> {
    Vector6::new(rho.x, rho.y, rho.z, phi.x, phi.y, phi.z)
}

/// 6×6 block matrix [[a, b], [0, d]].
#[inline]
fn upper_block(a: &Matrix3<f64>, b: &Matrix3<f64>, d: &Matrix3<f64>) -> Matrix6<f64> {
    let mut m = Matrix6::zeros();
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(a);
    m.fixed_view_mut::<3, 3>(0, 3).copy_from(b);
    m.fixed_view_mut::<3, 3>(3, 3).copy_from(d);
    m
}

impl SE3 {
    /// The identity motion.
    #[inline]
    pub fn identity() -> Self {
        Self {
            rotation: SO3::identity(),
            translation: Vector3::zeros(),
        }
    }

    /// A motion from its rotation and translation (m).
    #[inline]
    pub fn new(rotation: SO3, translation: Vector3<f64>) -> Self {
        debug_assert!(
            translation.iter().all(|c| c.is_finite()),
            "non-finite translation"
        );
        Self {
            rotation,
            translation,
        }
    }

    /// From a nalgebra isometry (trusted to hold a unit quaternion).
    #[inline]
    pub fn from_isometry(iso: &Isometry3<f64>) -> Self {
        Self::new(
            SO3::from_unit_quaternion(iso.rotation),
            iso.translation.vector,
        )
    }

    /// The nalgebra isometry.
    #[inline]
    pub fn to_isometry(&self) -> Isometry3<f64> {
        Isometry3::from_parts(
            Translation3::from(self.translation),
            *self.rotation.quaternion(),
        )
    }

    /// From a 4×4 homogeneous matrix, checking the rotation block as [`SO3::from_matrix`].
    ///
    /// # Errors
    /// [`LieError::NonFinite`], [`LieError::NotHomogeneous`], and the errors of
    /// [`SO3::from_matrix`].
    #[inline]
    pub fn from_matrix(m: &Matrix4<f64>) -> Result<Self, LieError> {
        check_finite("homogeneous matrix (column-major)", m.as_slice())?;
        let row = [m[(3, 0)], m[(3, 1)], m[(3, 2)], m[(3, 3)]];
        if row != [0.0, 0.0, 0.0, 1.0] {
            return Err(LieError::NotHomogeneous { row });
        }
        let rotation = SO3::from_matrix(&m.fixed_view::<3, 3>(0, 0).into_owned())?;
        Ok(Self::new(rotation, m.fixed_view::<3, 1>(0, 3).into_owned()))
    }

    /// The 4×4 homogeneous matrix [[R, t], [0, 1]].
    #[inline]
    pub fn matrix(&self) -> Matrix4<f64> {
        let mut m = Matrix4::identity();
        m.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&self.rotation.matrix());
        m.fixed_view_mut::<3, 1>(0, 3).copy_from(&self.translation);
        m
    }

    /// Exponential map of ξ = (ρ, φ): rotation exp(φ), translation Jl(φ)ρ.
    ///
    /// Precondition: `xi` finite (debug assertion).
    #[inline]
    pub fn exp(xi: &Vector6<f64>) -> Self {
        let (rho, phi) = split(xi);
        let (rotation, half_sinc) = SO3::exp_and_half_sinc(&phi);
        // t = Jl(φ)ρ = ρ + a φ×ρ + b φ×(φ×ρ), with a = (1 − cos θ)/θ² = 2 (sin(θ/2)/θ)²
        // and b from the same half-angle sine and cosine
        let a = 2.0 * half_sinc * half_sinc;
        let theta = phi.norm();
        let b = coeffs::b_from_half_angle(theta, half_sinc * theta, rotation.quaternion().w);
        let phi_x_rho = phi.cross(&rho);
        let translation = rho + phi_x_rho * a + phi.cross(&phi_x_rho) * b;
        Self {
            rotation,
            translation,
        }
    }

    /// Logarithm ξ = (Jl(φ)⁻¹ t, φ) with φ = log R, |φ| ≤ π.
    #[inline]
    pub fn log(&self) -> Vector6<f64> {
        let phi = self.rotation.log();
        let theta = phi.norm();
        let t = &self.translation;
        // c from the quaternion's |w| = cos(θ/2) and |v| = sin(θ/2)
        let q = self.rotation.quaternion();
        let c = coeffs::c_from_half_angle(theta, q.imag().norm(), q.w.abs());
        // ρ = Jl⁻¹(φ) t = t − ½ φ×t + c φ×(φ×t)
        let phi_x_t = phi.cross(t);
        let rho = t - phi_x_t * 0.5 + phi.cross(&phi_x_t) * c;
        join(&rho, &phi)
    }

    /// The inverse motion (Rᵀ, −Rᵀt).
    #[inline]
    pub fn inverse(&self) -> Self {
        let r_inv = self.rotation.inverse();
        Self {
            rotation: r_inv,
            translation: -r_inv.act(&self.translation),
        }
    }

    /// Composition `self ∘ other`: (R₁R₂, R₁t₂ + t₁).
    #[inline]
    pub fn compose(&self, other: &Self) -> Self {
        Self {
            rotation: self.rotation.compose(&other.rotation),
            translation: self.rotation.act(&other.translation) + self.translation,
        }
    }

    /// The relative motion `self⁻¹ ∘ other`.
    #[inline]
    pub fn between(&self, other: &Self) -> Self {
        let r_inv = self.rotation.inverse();
        Self {
            rotation: r_inv.compose(&other.rotation),
            translation: r_inv.act(&(other.translation - self.translation)),
        }
    }

    /// Transforms a point: R p + t.
    #[inline]
    pub fn act(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.rotation.act(p) + self.translation
    }

    /// Transforms a nalgebra point: R p + t.
    #[inline]
    pub fn act_point(&self, p: &Point3<f64>) -> Point3<f64> {
        Point3::from(self.act(&p.coords))
    }

    /// The 6×6 adjoint [[R, t^R], [0, R]] (acting on (ρ, φ)).
    #[inline]
    pub fn adjoint(&self) -> Matrix6<f64> {
        let r = self.rotation.matrix();
        upper_block(&r, &(hat(&self.translation) * r), &r)
    }

    /// Right plus: `self ∘ exp(xi)`.
    #[inline]
    pub fn plus(&self, xi: &Vector6<f64>) -> Self {
        self.compose(&Self::exp(xi))
    }

    /// Right minus: `log(other⁻¹ ∘ self)`.
    #[inline]
    pub fn minus(&self, other: &Self) -> Vector6<f64> {
        other.between(self).log()
    }

    /// Geodesic interpolation `self ∘ exp(t·log(self⁻¹ ∘ other))` (a screw motion); see
    /// [`crate::interpolate`].
    #[inline]
    pub fn interpolate(&self, other: &Self, t: f64) -> Self {
        crate::group::interpolate(self, other, t)
    }
}

impl std::ops::Mul for SE3 {
    type Output = SE3;
    #[inline]
    fn mul(self, rhs: SE3) -> SE3 {
        self.compose(&rhs)
    }
}

impl std::ops::Mul<Vector3<f64>> for SE3 {
    type Output = Vector3<f64>;
    #[inline]
    fn mul(self, rhs: Vector3<f64>) -> Vector3<f64> {
        self.act(&rhs)
    }
}

impl LieGroup for SE3 {
    type Tangent = Vector6<f64>;
    const DOF: usize = 6;
    #[inline]
    fn identity() -> Self {
        SE3::identity()
    }
    #[inline]
    fn zero_tangent() -> Vector6<f64> {
        Vector6::zeros()
    }
    #[inline]
    fn exp(tau: &Vector6<f64>) -> Self {
        SE3::exp(tau)
    }
    #[inline]
    fn log(&self) -> Vector6<f64> {
        SE3::log(self)
    }
    #[inline]
    fn compose(&self, other: &Self) -> Self {
        SE3::compose(self, other)
    }
    #[inline]
    fn inverse(&self) -> Self {
        SE3::inverse(self)
    }
    #[inline]
    fn adjoint_action(&self, tau: &Vector6<f64>) -> Vector6<f64> {
        let (rho, phi) = split(tau);
        let r_phi = self.rotation.act(&phi);
        join(
            &(self.rotation.act(&rho) + self.translation.cross(&r_phi)),
            &r_phi,
        )
    }
    #[inline]
    fn bracket(a: &Vector6<f64>, b: &Vector6<f64>) -> Vector6<f64> {
        let ((ra, pa), (rb, pb)) = (split(a), split(b));
        join(&(pa.cross(&rb) + ra.cross(&pb)), &pa.cross(&pb))
    }
    #[inline]
    fn between(&self, other: &Self) -> Self {
        SE3::between(self, other)
    }
}

/// The 4×4 matrix ξ^ = [[φ^, ρ], [0, 0]].
pub fn hat6(xi: &Vector6<f64>) -> Matrix4<f64> {
    let (rho, phi) = split(xi);
    let mut m = Matrix4::zeros();
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(&hat(&phi));
    m.fixed_view_mut::<3, 1>(0, 3).copy_from(&rho);
    m
}

/// Inverse of [`hat6`] (assumes the rotation block is skew-symmetric).
pub fn vee6(m: &Matrix4<f64>) -> Vector6<f64> {
    let phi = so3::vee(&m.fixed_view::<3, 3>(0, 0).into_owned());
    join(&m.fixed_view::<3, 1>(0, 3).into_owned(), &phi)
}

/// The small adjoint ad_ξ = [[φ^, ρ^], [0, φ^]], with ad_ξ η = [ξ, η].
pub fn small_adjoint(xi: &Vector6<f64>) -> Matrix6<f64> {
    let (rho, phi) = split(xi);
    let p = hat(&phi);
    upper_block(&p, &hat(&rho), &p)
}

/// Barfoot's Q(ρ, φ), the upper-right block of the SE(3) left Jacobian.
pub fn q_block(rho: &Vector3<f64>, phi: &Vector3<f64>) -> Matrix3<f64> {
    let theta = phi.norm();
    let (p, r) = (hat(phi), hat(rho));
    let pr = p * r;
    let rp = r * p;
    let prp = pr * p;
    let ppr = p * pr;
    let rpp = rp * p;
    let prpp = prp * p;
    let pprp = p * prp;
    r * 0.5
        + (pr + rp + prp) * coeffs::b(theta)
        + (ppr + rpp - prp * 3.0) * coeffs::q1(theta)
        + (prpp + pprp) * coeffs::q2(theta)
}

/// Left Jacobian of SE(3), [[Jl(φ), Q], [0, Jl(φ)]]: exp(ξ + δ) ≈ exp(Jl δ) exp(ξ).
pub fn left_jacobian6(xi: &Vector6<f64>) -> Matrix6<f64> {
    let (rho, phi) = split(xi);
    let j = so3::left_jacobian(&phi);
    upper_block(&j, &q_block(&rho, &phi), &j)
}

/// Right Jacobian of SE(3), Jr(ξ) = Jl(−ξ): exp(ξ + δ) ≈ exp(ξ) exp(Jr δ).
pub fn right_jacobian6(xi: &Vector6<f64>) -> Matrix6<f64> {
    left_jacobian6(&-xi)
}

/// Inverse of the SE(3) left Jacobian, [[Jl⁻¹, −Jl⁻¹ Q Jl⁻¹], [0, Jl⁻¹]].
pub fn left_jacobian6_inverse(xi: &Vector6<f64>) -> Matrix6<f64> {
    let (rho, phi) = split(xi);
    let j_inv = so3::left_jacobian_inverse(&phi);
    upper_block(&j_inv, &(-j_inv * q_block(&rho, &phi) * j_inv), &j_inv)
}

/// Inverse of the SE(3) right Jacobian, Jr⁻¹(ξ) = Jl⁻¹(−ξ).
pub fn right_jacobian6_inverse(xi: &Vector6<f64>) -> Matrix6<f64> {
    left_jacobian6_inverse(&-xi)
}
