//! SO(3), the group of 3-D rotations, stored as a unit quaternion.
//!
//! Tangent vectors are rotation vectors φ = θ·axis (rad). `exp` and `log` go through the
//! quaternion (half-angle sine/cosine and `atan2`), which is accurate at every angle
//! including θ → 0 and θ = π; the Jacobian coefficients come from [`crate::coeffs`].

use nalgebra::{Matrix3, Quaternion, Rotation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use crate::coeffs;
use crate::error::{LieError, check_finite};
use crate::group::LieGroup;

/// Default tolerance on |RᵀR − I|_F when a matrix is accepted as a rotation. Loose enough
/// for matrices printed with eight significant digits, tight enough to refuse non-rotations.
pub const DEFAULT_ORTHOGONALITY_TOLERANCE: f64 = 1e-6;

/// Below this θ² the quaternion exponential uses its Taylor series (truncation < 1e-25).
const EXP_SERIES_THETA_SQ: f64 = 1e-8;
/// Below this |v|² the logarithm uses its Taylor series (truncation < 1e-32).
const LOG_SERIES_NORM_SQ: f64 = 1e-16;

/// A rotation in SO(3).
///
/// ```
/// use liegroup::SO3;
/// use nalgebra::Vector3;
/// // a quarter turn about z maps x onto y
/// let r = SO3::exp(&Vector3::new(0.0, 0.0, std::f64::consts::FRAC_PI_2));
/// let y = r * Vector3::x();
/// assert!((y - Vector3::y()).norm() < 1e-15);
/// assert!((r.log().z - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "QuaternionWxyz", into = "QuaternionWxyz")]
pub struct SO3 {
    q: UnitQuaternion<f64>,
}

/// Serialized form of a rotation: the unit quaternion with scalar part `w` first.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct QuaternionWxyz {
    /// Scalar part cos(θ/2).
    pub w: f64,
    /// Vector part, x.
    pub x: f64,
    /// Vector part, y.
    pub y: f64,
    /// Vector part, z.
    pub z: f64,
}

impl From<SO3> for QuaternionWxyz {
    #[inline]
    fn from(r: SO3) -> Self {
        let q = r.q.quaternion();
        Self {
            w: q.w,
            x: q.i,
            y: q.j,
            z: q.k,
        }
    }
}

impl TryFrom<QuaternionWxyz> for SO3 {
    type Error = LieError;
    #[inline]
    fn try_from(q: QuaternionWxyz) -> Result<Self, LieError> {
        SO3::try_from_quaternion(Quaternion::new(q.w, q.x, q.y, q.z))
    }
}

impl Default for SO3 {
    #[inline]
    fn default() -> Self {
        Self::identity()
    }
}

impl SO3 {
    /// The identity rotation.
    #[inline]
    pub fn identity() -> Self {
        Self {
            q: UnitQuaternion::identity(),
        }
    }

    /// Wraps a unit quaternion (trusted to be finite and of unit norm).
    #[inline]
    pub fn from_unit_quaternion(q: UnitQuaternion<f64>) -> Self {
        debug_assert!(
            q.coords.iter().all(|c| c.is_finite()),
            "non-finite quaternion"
        );
        Self { q }
    }

    /// Normalises an arbitrary quaternion into a rotation.
    ///
    /// # Errors
    /// [`LieError::NonFinite`] for NaN/∞ components, [`LieError::DegenerateQuaternion`]
    /// when the norm is below 1e-150.
    #[inline]
    pub fn try_from_quaternion(q: Quaternion<f64>) -> Result<Self, LieError> {
        check_finite("quaternion", q.coords.as_slice())?;
        let norm = q.norm();
        if norm < 1e-150 {
            return Err(LieError::DegenerateQuaternion { norm });
        }
        // already unit within rounding: keep it bit for bit (exact serde round trips)
        let q = if (norm - 1.0).abs() <= 4.0 * f64::EPSILON {
            q
        } else {
            q / norm
        };
        Ok(Self {
            q: UnitQuaternion::new_unchecked(q),
        })
    }

    /// Builds a rotation from a 3×3 matrix, checking it with
    /// [`DEFAULT_ORTHOGONALITY_TOLERANCE`]; the nearest rotation is returned (via the
    /// quaternion, robust at θ = π).
    ///
    /// # Errors
    /// [`LieError::NonFinite`], [`LieError::NotOrthogonal`] (with the residual),
    /// [`LieError::Reflection`].
    #[inline]
    pub fn from_matrix(m: &Matrix3<f64>) -> Result<Self, LieError> {
        Self::from_matrix_with_tolerance(m, DEFAULT_ORTHOGONALITY_TOLERANCE)
    }

    /// As [`SO3::from_matrix`] with a chosen tolerance on |RᵀR − I|_F.
    ///
    /// # Errors
    /// As [`SO3::from_matrix`].
    #[inline]
    pub fn from_matrix_with_tolerance(m: &Matrix3<f64>, tolerance: f64) -> Result<Self, LieError> {
        check_finite("rotation matrix (column-major)", m.as_slice())?;
        let residual = (m.transpose() * m - Matrix3::identity()).norm();
        if residual > tolerance {
            return Err(LieError::NotOrthogonal {
                residual,
                tolerance,
            });
        }
        let determinant = m.determinant();
        if determinant <= 0.0 {
            return Err(LieError::Reflection { determinant });
        }
        let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*m));
        Self::try_from_quaternion(q.into_inner())
    }

    /// Exponential map: the rotation by angle |φ| about φ/|φ|.
    ///
    /// Precondition: `phi` finite (checked by a debug assertion).
    #[inline]
    pub fn exp(phi: &Vector3<f64>) -> Self {
        Self::exp_and_half_sinc(phi).0
    }

    /// exp(φ) and k = sin(θ/2)/θ, from which (1 − cos θ)/θ² = 2k² follows without
    /// cancellation (SE(3) exp reuses it, and the quaternion's w = cos(θ/2)).
    #[inline]
    pub(crate) fn exp_and_half_sinc(phi: &Vector3<f64>) -> (Self, f64) {
        debug_assert!(
            phi.iter().all(|c| c.is_finite()),
            "SO3::exp of non-finite {phi:?}"
        );
        let theta_sq = phi.norm_squared();
        let (w, k) = if theta_sq < EXP_SERIES_THETA_SQ {
            // cos(θ/2) and sin(θ/2)/θ by their Taylor series
            (
                1.0 - theta_sq * (1.0 / 8.0) + theta_sq * theta_sq * (1.0 / 384.0),
                0.5 - theta_sq * (1.0 / 48.0) + theta_sq * theta_sq * (1.0 / 3840.0),
            )
        } else {
            let theta = theta_sq.sqrt();
            let (s, c) = (0.5 * theta).sin_cos();
            (c, s / theta)
        };
        let q = UnitQuaternion::new_unchecked(Quaternion::new(w, k * phi.x, k * phi.y, k * phi.z));
        (Self { q }, k)
    }

    /// Logarithm: the rotation vector φ with |φ| ∈ [0, π] and `exp(φ) = self`.
    ///
    /// At exactly θ = π both ±φ are logarithms; the one returned follows the sign of the
    /// stored quaternion's vector part.
    #[inline]
    pub fn log(&self) -> Vector3<f64> {
        let q = self.q.quaternion();
        // q and −q are the same rotation: take w ≥ 0 so that θ ≤ π
        let (w, v) = if q.w < 0.0 {
            (-q.w, -q.imag())
        } else {
            (q.w, q.imag())
        };
        let n_sq = v.norm_squared();
        let k = if n_sq < LOG_SERIES_NORM_SQ {
            // 2 atan2(n, w)/n = (2/w)(1 − n²/(3w²) + …); w ≈ 1 here
            2.0 / w * (1.0 - n_sq / (3.0 * w * w))
        } else {
            let n = n_sq.sqrt();
            2.0 * n.atan2(w) / n
        };
        v * k
    }

    /// Rotation angle θ ∈ [0, π] (rad), computed with `atan2` (accurate at all angles).
    #[inline]
    pub fn angle(&self) -> f64 {
        let q = self.q.quaternion();
        2.0 * q.imag().norm().atan2(q.w.abs())
    }

    /// The unit quaternion.
    #[inline]
    pub fn quaternion(&self) -> &UnitQuaternion<f64> {
        &self.q
    }

    /// The rotation matrix R.
    #[inline]
    pub fn matrix(&self) -> Matrix3<f64> {
        self.q.to_rotation_matrix().into_inner()
    }

    /// The inverse rotation Rᵀ.
    #[inline]
    pub fn inverse(&self) -> Self {
        Self {
            q: self.q.inverse(),
        }
    }

    /// Composition `self ∘ other` (matrix product R_self · R_other).
    #[inline]
    pub fn compose(&self, other: &Self) -> Self {
        Self {
            q: self.q * other.q,
        }
    }

    /// The relative rotation `self⁻¹ ∘ other`.
    #[inline]
    pub fn between(&self, other: &Self) -> Self {
        Self {
            q: self.q.inverse() * other.q,
        }
    }

    /// Rotates a vector: R·v.
    #[inline]
    pub fn act(&self, v: &Vector3<f64>) -> Vector3<f64> {
        self.q * v
    }

    /// The adjoint matrix Ad_R = R (so that R exp(φ) Rᵀ = exp(Rφ)).
    #[inline]
    pub fn adjoint(&self) -> Matrix3<f64> {
        self.matrix()
    }

    /// Right plus: `self ∘ exp(phi)`.
    #[inline]
    pub fn plus(&self, phi: &Vector3<f64>) -> Self {
        self.compose(&Self::exp(phi))
    }

    /// Right minus: `log(other⁻¹ ∘ self)`.
    #[inline]
    pub fn minus(&self, other: &Self) -> Vector3<f64> {
        other.between(self).log()
    }

    /// Geodesic interpolation `self ∘ exp(t·log(self⁻¹ ∘ other))`; see [`crate::interpolate`].
    #[inline]
    pub fn interpolate(&self, other: &Self, t: f64) -> Self {
        crate::group::interpolate(self, other, t)
    }
}

impl std::ops::Mul for SO3 {
    type Output = SO3;
    #[inline]
    fn mul(self, rhs: SO3) -> SO3 {
        self.compose(&rhs)
    }
}

impl std::ops::Mul<Vector3<f64>> for SO3 {
    type Output = Vector3<f64>;
    #[inline]
    fn mul(self, rhs: Vector3<f64>) -> Vector3<f64> {
        self.act(&rhs)
    }
}

impl LieGroup for SO3 {
    type Tangent = Vector3<f64>;
    const DOF: usize = 3;
    #[inline]
    fn identity() -> Self {
        SO3::identity()
    }
    #[inline]
    fn zero_tangent() -> Vector3<f64> {
        Vector3::zeros()
    }
    #[inline]
    fn exp(tau: &Vector3<f64>) -> Self {
        SO3::exp(tau)
    }
    #[inline]
    fn log(&self) -> Vector3<f64> {
        SO3::log(self)
    }
    #[inline]
    fn compose(&self, other: &Self) -> Self {
        SO3::compose(self, other)
    }
    #[inline]
    fn inverse(&self) -> Self {
        SO3::inverse(self)
    }
    #[inline]
    fn adjoint_action(&self, tau: &Vector3<f64>) -> Vector3<f64> {
        self.act(tau)
    }
    #[inline]
    fn bracket(a: &Vector3<f64>, b: &Vector3<f64>) -> Vector3<f64> {
        a.cross(b)
    }
    #[inline]
    fn between(&self, other: &Self) -> Self {
        SO3::between(self, other)
    }
}

/// The skew-symmetric matrix φ^ with φ^·v = φ × v.
#[inline]
pub fn hat(phi: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(
        0.0, -phi.z, phi.y, //
        phi.z, 0.0, -phi.x, //
        -phi.y, phi.x, 0.0,
    )
}

/// Inverse of [`hat`]: reads (m₂₁, m₀₂, m₁₀), i.e. assumes `m` is skew-symmetric.
#[inline]
pub fn vee(m: &Matrix3<f64>) -> Vector3<f64> {
    Vector3::new(m[(2, 1)], m[(0, 2)], m[(1, 0)])
}

/// I + s₁Φ + s₂Φ² without forming Φ² by a matrix product.
#[inline]
fn identity_plus(phi: &Vector3<f64>, s1: f64, s2: f64) -> Matrix3<f64> {
    // Φ² = φφᵀ − θ² I
    let theta_sq = phi.norm_squared();
    let mut m = phi * phi.transpose() * s2;
    let d = 1.0 - s2 * theta_sq;
    m[(0, 0)] += d;
    m[(1, 1)] += d;
    m[(2, 2)] += d;
    m + hat(phi) * s1
}

/// Left Jacobian Jl(φ) = I + aΦ + bΦ²: exp(φ + δ) ≈ exp(Jl δ) exp(φ). Also the SE(3)
/// "V" matrix.
pub fn left_jacobian(phi: &Vector3<f64>) -> Matrix3<f64> {
    let theta = phi.norm();
    identity_plus(phi, coeffs::a(theta), coeffs::b(theta))
}

/// Right Jacobian Jr(φ) = Jl(−φ) = I − aΦ + bΦ²: exp(φ + δ) ≈ exp(φ) exp(Jr δ).
pub fn right_jacobian(phi: &Vector3<f64>) -> Matrix3<f64> {
    let theta = phi.norm();
    identity_plus(phi, -coeffs::a(theta), coeffs::b(theta))
}

/// Inverse of the left Jacobian, I − ½Φ + cΦ² (singular at θ = 2π).
pub fn left_jacobian_inverse(phi: &Vector3<f64>) -> Matrix3<f64> {
    identity_plus(phi, -0.5, coeffs::c(phi.norm()))
}

/// Inverse of the right Jacobian, I + ½Φ + cΦ² (singular at θ = 2π): the derivative of
/// log(R exp(δ)) with respect to δ, and dexp⁻¹ for RKMK in the body trivialisation.
pub fn right_jacobian_inverse(phi: &Vector3<f64>) -> Matrix3<f64> {
    identity_plus(phi, 0.5, coeffs::c(phi.norm()))
}
