//! Spatial algebra: motion and force vectors, rigid transforms, spatial inertias.
//!
//! Ordering: **linear first**, as in Pinocchio and in `liegroup::SE3`'s tangent (ρ, φ).
//! A [`Motion`] is (v, ω): the velocity of the point of the body at the frame origin, and
//! the angular velocity. A [`Force`] is (f, n): the force and the moment about the frame
//! origin. Both are expressed in some frame, carried by the variable's name.

use nalgebra::{Matrix3, Matrix6, Rotation3, UnitQuaternion, Vector3, Vector6};
use serde::{Deserialize, Serialize};
use std::ops::{Add, AddAssign, Mul, Neg, Sub, SubAssign};

/// A spatial motion vector (v, ω): linear part in m/s (or m/s²), angular in rad/s (rad/s²).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Motion {
    /// Linear part v (velocity of the point at the frame origin).
    pub linear: Vector3<f64>,
    /// Angular part ω.
    pub angular: Vector3<f64>,
}

/// A spatial force vector (f, n): force in N, moment about the frame origin in N·m.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Force {
    /// Linear part f.
    pub linear: Vector3<f64>,
    /// Angular part n (moment about the frame origin).
    pub angular: Vector3<f64>,
}

macro_rules! spatial_ops {
    ($t:ident) => {
        impl $t {
            /// Both parts zero.
            #[inline]
            pub fn zero() -> Self {
                Self {
                    linear: Vector3::zeros(),
                    angular: Vector3::zeros(),
                }
            }
            /// From the two parts.
            #[inline]
            pub fn new(linear: Vector3<f64>, angular: Vector3<f64>) -> Self {
                Self { linear, angular }
            }
            /// From a 6-vector (linear first).
            #[inline]
            pub fn from_vector(x: &Vector6<f64>) -> Self {
                Self {
                    linear: Vector3::new(x[0], x[1], x[2]),
                    angular: Vector3::new(x[3], x[4], x[5]),
                }
            }
            /// As a 6-vector (linear first).
            #[inline]
            pub fn to_vector(&self) -> Vector6<f64> {
                let (l, a) = (&self.linear, &self.angular);
                Vector6::new(l.x, l.y, l.z, a.x, a.y, a.z)
            }
        }
        impl Add for $t {
            type Output = Self;
            #[inline]
            fn add(self, o: Self) -> Self {
                Self {
                    linear: self.linear + o.linear,
                    angular: self.angular + o.angular,
                }
            }
        }
        impl Sub for $t {
            type Output = Self;
            #[inline]
            fn sub(self, o: Self) -> Self {
                Self {
                    linear: self.linear - o.linear,
                    angular: self.angular - o.angular,
                }
            }
        }
        impl AddAssign for $t {
            #[inline]
            fn add_assign(&mut self, o: Self) {
                self.linear += o.linear;
                self.angular += o.angular;
            }
        }
        impl SubAssign for $t {
            #[inline]
            fn sub_assign(&mut self, o: Self) {
                self.linear -= o.linear;
                self.angular -= o.angular;
            }
        }
        impl Mul<f64> for $t {
            type Output = Self;
            #[inline]
            fn mul(self, s: f64) -> Self {
                Self {
                    linear: self.linear * s,
                    angular: self.angular * s,
                }
            }
        }
        impl Neg for $t {
            type Output = Self;
            #[inline]
            fn neg(self) -> Self {
                Self {
                    linear: -self.linear,
                    angular: -self.angular,
                }
            }
        }
    };
}
spatial_ops!(Motion);
spatial_ops!(Force);

impl Motion {
    /// Motion cross product `self × m` (the derivative of m in a frame moving with `self`).
    #[inline]
    pub fn cross(&self, m: &Motion) -> Motion {
        Motion {
            linear: self.angular.cross(&m.linear) + self.linear.cross(&m.angular),
            angular: self.angular.cross(&m.angular),
        }
    }
    /// Force cross product `self ×* f`.
    #[inline]
    pub fn cross_force(&self, f: &Force) -> Force {
        Force {
            linear: self.angular.cross(&f.linear),
            angular: self.angular.cross(&f.angular) + self.linear.cross(&f.linear),
        }
    }
    /// Power pairing ⟨self, f⟩ = v·f + ω·n (W).
    #[inline]
    pub fn dot(&self, f: &Force) -> f64 {
        self.linear.dot(&f.linear) + self.angular.dot(&f.angular)
    }
}

/// A rigid transform `a_from_b`: p_a = R p_b + t, with R the orientation of frame b in a and
/// t the position of b's origin in a (m).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Transform {
    /// Rotation matrix R (columns: b's axes in a).
    pub rotation: Matrix3<f64>,
    /// Translation t (m): b's origin in a.
    pub translation: Vector3<f64>,
}

impl Default for Transform {
    fn default() -> Self {
        Self::identity()
    }
}

impl Transform {
    /// The identity.
    #[inline]
    pub fn identity() -> Self {
        Self {
            rotation: Matrix3::identity(),
            translation: Vector3::zeros(),
        }
    }
    /// From rotation and translation.
    #[inline]
    pub fn new(rotation: Matrix3<f64>, translation: Vector3<f64>) -> Self {
        Self {
            rotation,
            translation,
        }
    }
    /// From a `liegroup::SE3`.
    #[inline]
    pub fn from_se3(x: &liegroup::SE3) -> Self {
        Self {
            rotation: x.rotation.matrix(),
            translation: x.translation,
        }
    }
    /// To a `liegroup::SE3` (the rotation goes through a unit quaternion).
    pub fn to_se3(&self) -> liegroup::SE3 {
        let q =
            UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(self.rotation));
        liegroup::SE3::new(liegroup::SO3::from_unit_quaternion(q), self.translation)
    }
    /// Composition `self * other` (a_from_b * b_from_c = a_from_c).
    #[inline]
    pub fn compose(&self, o: &Transform) -> Transform {
        Transform {
            rotation: self.rotation * o.rotation,
            translation: self.rotation * o.translation + self.translation,
        }
    }
    /// The inverse b_from_a.
    #[inline]
    pub fn inverse(&self) -> Transform {
        let rt = self.rotation.transpose();
        Transform {
            rotation: rt,
            translation: -(rt * self.translation),
        }
    }
    /// `self.inverse().compose(o)` without forming the inverse.
    #[inline]
    pub fn inverse_compose(&self, o: &Transform) -> Transform {
        let rt = self.rotation.transpose();
        Transform {
            rotation: rt * o.rotation,
            translation: rt * (o.translation - self.translation),
        }
    }
    /// Point p_b ↦ p_a.
    #[inline]
    pub fn act_point(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.rotation * p + self.translation
    }
    /// Motion expressed in b ↦ the same motion expressed in a.
    #[inline]
    pub fn act_motion(&self, m: &Motion) -> Motion {
        let w = self.rotation * m.angular;
        Motion {
            linear: self.rotation * m.linear + self.translation.cross(&w),
            angular: w,
        }
    }
    /// Motion expressed in a ↦ expressed in b.
    #[inline]
    pub fn inv_act_motion(&self, m: &Motion) -> Motion {
        let r = &self.rotation;
        Motion {
            linear: r.tr_mul(&(m.linear - self.translation.cross(&m.angular))),
            angular: r.tr_mul(&m.angular),
        }
    }
    /// Force expressed in b ↦ expressed in a.
    #[inline]
    pub fn act_force(&self, f: &Force) -> Force {
        let fl = self.rotation * f.linear;
        Force {
            linear: fl,
            angular: self.rotation * f.angular + self.translation.cross(&fl),
        }
    }
    /// Force expressed in a ↦ expressed in b.
    #[inline]
    pub fn inv_act_force(&self, f: &Force) -> Force {
        let r = &self.rotation;
        Force {
            linear: r.tr_mul(&f.linear),
            angular: r.tr_mul(&(f.angular - self.translation.cross(&f.linear))),
        }
    }
    /// The 6×6 motion-transform matrix (linear first): [[R, t̂R], [0, R]].
    pub fn motion_matrix(&self) -> Matrix6<f64> {
        let mut m = Matrix6::zeros();
        m.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.rotation);
        m.fixed_view_mut::<3, 3>(3, 3).copy_from(&self.rotation);
        m.fixed_view_mut::<3, 3>(0, 3)
            .copy_from(&(hat(&self.translation) * self.rotation));
        m
    }
}

/// The skew matrix with hat(a) b = a × b.
#[inline]
pub fn hat(a: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -a.z, a.y, a.z, 0.0, -a.x, -a.y, a.x, 0.0)
}

/// Rotation by `angle` (rad) about the unit `axis` (Rodrigues): c I + s â + (1 − c) a aᵀ.
#[inline]
pub(crate) fn axis_angle(axis: &Vector3<f64>, angle: f64) -> Matrix3<f64> {
    let (s, c) = angle.sin_cos();
    let t = 1.0 - c;
    let (x, y, z) = (axis.x, axis.y, axis.z);
    let (tx, ty, tz) = (t * x, t * y, t * z);
    let (sx, sy, sz) = (s * x, s * y, s * z);
    Matrix3::new(
        c + tx * x,
        tx * y - sz,
        tx * z + sy,
        tx * y + sz,
        c + ty * y,
        ty * z - sx,
        tx * z - sy,
        ty * z + sx,
        c + tz * z,
    )
}

/// A rigid body's spatial inertia: mass, centre of mass and rotational inertia about the
/// centre of mass, all expressed in one frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Inertia {
    /// Mass (kg).
    pub mass: f64,
    /// Centre of mass in the frame (m).
    pub com: Vector3<f64>,
    /// Rotational inertia about the centre of mass, frame axes (kg·m²).
    pub inertia_com: Matrix3<f64>,
}

impl Inertia {
    /// Momentum `I·m`: f = m(v − c×ω), n = I_c ω + c × f.
    #[inline]
    pub fn mul_motion(&self, m: &Motion) -> Force {
        let f = (m.linear - self.com.cross(&m.angular)) * self.mass;
        Force {
            linear: f,
            angular: self.inertia_com * m.angular + self.com.cross(&f),
        }
    }
    /// The same inertia expressed in frame a, given `a_from_self`.
    #[inline]
    pub fn transformed(&self, a_from_b: &Transform) -> Inertia {
        let r = &a_from_b.rotation;
        Inertia {
            mass: self.mass,
            com: a_from_b.act_point(&self.com),
            inertia_com: r * self.inertia_com * r.transpose(),
        }
    }
    /// 6×6 matrix (linear first): [[m I, −m ĉ], [m ĉ, I_c − m ĉ ĉ]].
    #[inline]
    pub fn matrix(&self) -> Matrix6<f64> {
        let mut out = Matrix6::zeros();
        let c = hat(&self.com);
        let mc = c * self.mass;
        out.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&(Matrix3::identity() * self.mass));
        out.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-mc));
        out.fixed_view_mut::<3, 3>(3, 0).copy_from(&mc);
        out.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&(self.inertia_com - mc * c));
        out
    }
    /// Kinetic energy ½ mᵀ I m (J) of the body moving with m.
    #[inline]
    pub fn kinetic_energy(&self, m: &Motion) -> f64 {
        0.5 * m.dot(&self.mul_motion(m))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> (Transform, Motion, Force, Inertia) {
        let r = axis_angle(&Vector3::new(0.3, -0.5, 0.8).normalize(), 0.7);
        let x = Transform::new(r, Vector3::new(0.1, -0.2, 0.3));
        let m = Motion::new(Vector3::new(1.0, 2.0, -0.5), Vector3::new(-0.3, 0.4, 0.9));
        let f = Force::new(Vector3::new(0.2, -1.0, 0.6), Vector3::new(0.7, 0.1, -0.4));
        let i = Inertia {
            mass: 2.0,
            com: Vector3::new(0.05, -0.1, 0.2),
            inertia_com: Matrix3::new(0.3, 0.01, 0.02, 0.01, 0.2, -0.03, 0.02, -0.03, 0.25),
        };
        (x, m, f, i)
    }

    #[test]
    fn transforms_match_matrices_and_preserve_power() {
        let (x, m, f, i) = sample();
        let xm = x.motion_matrix();
        assert!((x.act_motion(&m).to_vector() - xm * m.to_vector()).norm() < 1e-14);
        // Rodrigues agrees with the exponential map
        let a = Vector3::new(0.3, -0.5, 0.8).normalize();
        let r_exp = liegroup::SO3::exp(&(a * 0.7)).matrix();
        assert!((axis_angle(&a, 0.7) - r_exp).amax() < 1e-15);
        let back = x.inv_act_motion(&x.act_motion(&m));
        assert!((back.to_vector() - m.to_vector()).norm() < 1e-14);
        let fb = x.inv_act_force(&x.act_force(&f));
        assert!((fb.to_vector() - f.to_vector()).norm() < 1e-14);
        // power is frame independent
        assert!((x.act_motion(&m).dot(&x.act_force(&f)) - m.dot(&f)).abs() < 1e-14);
        // inertia matrix equals mul_motion, and transforms consistently
        assert!((i.matrix() * m.to_vector() - i.mul_motion(&m).to_vector()).norm() < 1e-14);
        let it = i.transformed(&x);
        let lhs = it.mul_motion(&x.act_motion(&m));
        let rhs = x.act_force(&i.mul_motion(&m));
        assert!((lhs.to_vector() - rhs.to_vector()).norm() < 1e-13);
        // cross products are equivariant
        let n = Motion::new(Vector3::new(0.3, 0.1, 0.2), Vector3::new(0.5, -0.6, 0.1));
        let c1 = x.act_motion(&m.cross(&n));
        let c2 = x.act_motion(&m).cross(&x.act_motion(&n));
        assert!((c1.to_vector() - c2.to_vector()).norm() < 1e-14);
    }
}
