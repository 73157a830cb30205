//! Joint models: the joint transform X_J(q) (frame M in frame F), the motion subspace S(q)
//! (6 × nv, expressed in M, linear rows first), the joint velocity v_J = S q̇ and the bias
//! acceleration c_J = Ṡ q̇ (time derivative of the components in M), plus integration and
//! difference on each joint's configuration manifold.

use crate::function::Compiled;
use crate::spatial::{Motion, Transform, axis_angle};
use liegroup::{SE3, SO3};
use nalgebra::{Matrix3, Matrix6xX, Quaternion, UnitQuaternion, Vector3, Vector6};

/// A built joint kind (see [`JointKindDescription`](crate::JointKindDescription) for meanings).
#[derive(Debug, Clone, PartialEq)]
pub enum JointKind {
    /// Rotation about a unit axis. nq = nv = 1.
    Revolute {
        /// Unit axis, in F and M.
        axis: Vector3<f64>,
    },
    /// Translation along a unit axis. nq = nv = 1.
    Prismatic {
        /// Unit axis, in F and M.
        axis: Vector3<f64>,
    },
    /// Quaternion (x, y, z, w); angular velocity in M. nq 4, nv 3.
    Spherical,
    /// (position in F, quaternion (x, y, z, w)); (linear, angular) velocity in M. nq 7, nv 6.
    Free,
    /// No motion. nq = nv = 0.
    Weld,
    /// (x, y, θ); (vx, vy, ωz) in M. nq = nv = 3.
    Planar,
    /// OpenSim-style custom joint. nq = nv = number of independent coordinates.
    Custom(Box<CustomJoint>),
}

/// Six transform axes of a custom joint: rotations 0..3 then translations 3..6.
#[derive(Debug, Clone, PartialEq)]
pub struct CustomJoint {
    pub(crate) axes: [TransformAxis; 6],
    pub(crate) ndof: usize,
}

/// One axis of a custom joint.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct TransformAxis {
    pub(crate) dir: Vector3<f64>,
    pub(crate) function: Compiled,
    pub(crate) input: AxisInput,
}

/// What an axis function reads.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum AxisInput {
    /// Nothing: the function is evaluated at 0.
    None,
    /// Joint-local degree of freedom.
    Dof(usize),
    /// A dependent coordinate `coupling(u[dof])`.
    Coupled { dof: usize, coupling: Compiled },
}

impl TransformAxis {
    /// (amount s, ds/du, d²s/du², dof index).
    #[inline]
    fn eval(&self, u: &[f64]) -> (f64, f64, f64, usize) {
        match &self.input {
            AxisInput::None => (self.function.eval(0.0).0, 0.0, 0.0, 0),
            AxisInput::Dof(j) => {
                let (s, g, h) = self.function.eval(u[*j]);
                (s, g, h, *j)
            }
            AxisInput::Coupled { dof, coupling } => {
                let (x, dx, ddx) = coupling.eval(u[*dof]);
                let (s, g, h) = self.function.eval(x);
                (s, g * dx, h * dx * dx + g * ddx, *dof)
            }
        }
    }
}

impl JointKind {
    /// Configuration size.
    pub fn nq(&self) -> usize {
        match self {
            JointKind::Revolute { .. } | JointKind::Prismatic { .. } => 1,
            JointKind::Spherical => 4,
            JointKind::Free => 7,
            JointKind::Weld => 0,
            JointKind::Planar => 3,
            JointKind::Custom(c) => c.ndof,
        }
    }
    /// Velocity size.
    pub fn nv(&self) -> usize {
        match self {
            JointKind::Revolute { .. } | JointKind::Prismatic { .. } => 1,
            JointKind::Spherical => 3,
            JointKind::Free => 6,
            JointKind::Weld => 0,
            JointKind::Planar => 3,
            JointKind::Custom(c) => c.ndof,
        }
    }
    /// Index (within the joint's q) of the first quaternion entry, if any.
    pub(crate) fn quaternion_offset(&self) -> Option<usize> {
        match self {
            JointKind::Spherical => Some(0),
            JointKind::Free => Some(3),
            _ => None,
        }
    }
}

/// Rotation matrix of the quaternion (x, y, z, w) after normalisation.
#[inline]
pub(crate) fn quat_matrix(q: &[f64]) -> Matrix3<f64> {
    let n = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
    let (x, y, z, w) = (q[0] / n, q[1] / n, q[2] / n, q[3] / n);
    let (xx, yy, zz) = (x * x, y * y, z * z);
    let (xy, xz, yz, wx, wy, wz) = (x * y, x * z, y * z, w * x, w * y, w * z);
    Matrix3::new(
        1.0 - 2.0 * (yy + zz),
        2.0 * (xy - wz),
        2.0 * (xz + wy),
        2.0 * (xy + wz),
        1.0 - 2.0 * (xx + zz),
        2.0 * (yz - wx),
        2.0 * (xz - wy),
        2.0 * (yz + wx),
        1.0 - 2.0 * (xx + yy),
    )
}

#[inline]
fn set_col(s: &mut Matrix6xX<f64>, col: usize, lin: &Vector3<f64>, ang: &Vector3<f64>) {
    let mut c = s.column_mut(col);
    c[0] = lin.x;
    c[1] = lin.y;
    c[2] = lin.z;
    c[3] = ang.x;
    c[4] = ang.y;
    c[5] = ang.z;
}

/// Joint kinematics at (q, q̇): returns (X_J = F_from_M, v_J, c_J) and writes the S columns
/// `col..col + nv` of `s`. With `qd = None`, v_J and c_J are zero.
pub(crate) fn calc(
    kind: &JointKind,
    q: &[f64],
    qd: Option<&[f64]>,
    s: &mut Matrix6xX<f64>,
    col: usize,
) -> (Transform, Motion, Motion) {
    let z = Vector3::zeros();
    let zero = Motion::zero();
    match kind {
        JointKind::Revolute { axis } => {
            set_col(s, col, &z, axis);
            let vj = qd.map_or(zero, |d| Motion::new(z, axis * d[0]));
            (Transform::new(axis_angle(axis, q[0]), z), vj, zero)
        }
        JointKind::Prismatic { axis } => {
            set_col(s, col, axis, &z);
            let vj = qd.map_or(zero, |d| Motion::new(axis * d[0], z));
            (Transform::new(Matrix3::identity(), axis * q[0]), vj, zero)
        }
        JointKind::Spherical => {
            for k in 0..3 {
                set_col(s, col + k, &z, &Vector3::ith(k, 1.0));
            }
            let vj = qd.map_or(zero, |d| Motion::new(z, Vector3::new(d[0], d[1], d[2])));
            (Transform::new(quat_matrix(q), z), vj, zero)
        }
        JointKind::Free => {
            for k in 0..3 {
                set_col(s, col + k, &Vector3::ith(k, 1.0), &z);
                set_col(s, col + 3 + k, &z, &Vector3::ith(k, 1.0));
            }
            let vj = qd.map_or(zero, |d| {
                Motion::new(
                    Vector3::new(d[0], d[1], d[2]),
                    Vector3::new(d[3], d[4], d[5]),
                )
            });
            (
                Transform::new(quat_matrix(&q[3..7]), Vector3::new(q[0], q[1], q[2])),
                vj,
                zero,
            )
        }
        JointKind::Weld => (Transform::identity(), zero, zero),
        JointKind::Planar => {
            set_col(s, col, &Vector3::x(), &z);
            set_col(s, col + 1, &Vector3::y(), &z);
            set_col(s, col + 2, &z, &Vector3::z());
            let vj = qd.map_or(zero, |d| {
                Motion::new(Vector3::new(d[0], d[1], 0.0), Vector3::new(0.0, 0.0, d[2]))
            });
            let (sn, cs) = q[2].sin_cos();
            let r = Matrix3::new(cs, -sn, 0.0, sn, cs, 0.0, 0.0, 0.0, 1.0);
            (Transform::new(r, Vector3::new(q[0], q[1], 0.0)), vj, zero)
        }
        JointKind::Custom(c) => calc_custom(c, q, qd, s, col),
    }
}

fn calc_custom(
    c: &CustomJoint,
    u: &[f64],
    ud: Option<&[f64]>,
    s: &mut Matrix6xX<f64>,
    col: usize,
) -> (Transform, Motion, Motion) {
    let ev: [(f64, f64, f64, usize); 6] = std::array::from_fn(|k| c.axes[k].eval(u));
    let a: [Vector3<f64>; 6] = std::array::from_fn(|k| c.axes[k].dir);
    let r0 = axis_angle(&a[0], ev[0].0);
    let r1 = axis_angle(&a[1], ev[1].0);
    let r2 = axis_angle(&a[2], ev[2].0);
    let r = r0 * r1 * r2;
    let t = a[3] * ev[3].0 + a[4] * ev[4].0 + a[5] * ev[5].0;
    // directions in M: angular for rotations, linear for translations
    let b1 = r2.tr_mul(&a[1]);
    let b0 = r2.tr_mul(&r1.tr_mul(&a[0]));
    let dirs: [Motion; 6] = [
        Motion::new(Vector3::zeros(), b0),
        Motion::new(Vector3::zeros(), b1),
        Motion::new(Vector3::zeros(), a[2]),
        Motion::new(r.tr_mul(&a[3]), Vector3::zeros()),
        Motion::new(r.tr_mul(&a[4]), Vector3::zeros()),
        Motion::new(r.tr_mul(&a[5]), Vector3::zeros()),
    ];
    // S columns: ds/du weighted directions, summed per degree of freedom
    for j in 0..c.ndof {
        s.column_mut(col + j).fill(0.0);
    }
    for k in 0..6 {
        let (_, g, _, dof) = ev[k];
        if g != 0.0 && dof < c.ndof {
            let mut colv = s.column_mut(col + dof);
            colv += dirs[k].to_vector() * g;
        }
    }
    let x = Transform::new(r, t);
    let Some(ud) = ud else {
        return (x, Motion::zero(), Motion::zero());
    };
    // amounts' first and (bias) second time derivatives
    let sd: [f64; 6] = std::array::from_fn(|k| {
        if c.ndof > 0 {
            ev[k].1 * ud[ev[k].3]
        } else {
            0.0
        }
    });
    let sdd: [f64; 6] = std::array::from_fn(|k| {
        if c.ndof > 0 {
            ev[k].2 * ud[ev[k].3] * ud[ev[k].3]
        } else {
            0.0
        }
    });
    let mut vj = Motion::zero();
    for k in 0..6 {
        vj += dirs[k] * sd[k];
    }
    // angular bias: differentiate w_M = r2ᵀ(r1ᵀ a0 ṡ0 + a1 ṡ1) + a2 ṡ2 in moving components
    let w_a = a[0] * sd[0];
    let w_b = r1.tr_mul(&w_a) + a[1] * sd[1];
    let wd_b =
        -(a[1] * sd[1]).cross(&r1.tr_mul(&w_a)) + r1.tr_mul(&(a[0] * sdd[0])) + a[1] * sdd[1];
    let wd_m = -(a[2] * sd[2]).cross(&r2.tr_mul(&w_b)) + r2.tr_mul(&wd_b) + a[2] * sdd[2];
    // linear bias: d/dt (Rᵀ ṫ) = −ω × v + Rᵀ ẗ
    let tdd = a[3] * sdd[3] + a[4] * sdd[4] + a[5] * sdd[5];
    let vd = -vj.angular.cross(&vj.linear) + r.tr_mul(&tdd);
    (x, vj, Motion::new(vd, wd_m))
}

fn quat_to_so3(q: &[f64]) -> SO3 {
    SO3::from_unit_quaternion(UnitQuaternion::new_normalize(Quaternion::new(
        q[3], q[0], q[1], q[2],
    )))
}

fn so3_to_quat(r: &SO3, out: &mut [f64]) {
    let c = r.quaternion().coords; // (i, j, k, w)
    out[..4].copy_from_slice(&[c[0], c[1], c[2], c[3]]);
}

fn planar_se3(q: &[f64]) -> SE3 {
    SE3::new(
        SO3::exp(&Vector3::new(0.0, 0.0, q[2])),
        Vector3::new(q[0], q[1], 0.0),
    )
}

/// q_out = q ⊕ v·dt for one joint (q, q_out: nq entries; v: nv entries).
pub(crate) fn integrate(kind: &JointKind, q: &[f64], v: &[f64], dt: f64, out: &mut [f64]) {
    match kind {
        JointKind::Spherical => {
            let r = quat_to_so3(q).compose(&SO3::exp(&(Vector3::new(v[0], v[1], v[2]) * dt)));
            so3_to_quat(&r, out);
        }
        JointKind::Free => {
            let m0 = SE3::new(quat_to_so3(&q[3..7]), Vector3::new(q[0], q[1], q[2]));
            let xi = Vector6::new(v[0], v[1], v[2], v[3], v[4], v[5]) * dt;
            let m = m0.compose(&SE3::exp(&xi));
            out[..3].copy_from_slice(m.translation.as_slice());
            so3_to_quat(&m.rotation, &mut out[3..7]);
        }
        JointKind::Planar => {
            let xi = Vector6::new(v[0], v[1], 0.0, 0.0, 0.0, v[2]) * dt;
            let m = planar_se3(q).compose(&SE3::exp(&xi));
            out[0] = m.translation.x;
            out[1] = m.translation.y;
            // rotations about z compose additively
            out[2] = q[2] + v[2] * dt;
        }
        _ => {
            for k in 0..q.len() {
                out[k] = q[k] + v[k] * dt;
            }
        }
    }
}

/// v = q1 ⊖ q0 for one joint: the velocity with integrate(q0, v, 1) = q1.
pub(crate) fn difference(kind: &JointKind, q0: &[f64], q1: &[f64], out: &mut [f64]) {
    match kind {
        JointKind::Spherical => {
            let w = quat_to_so3(q0).between(&quat_to_so3(q1)).log();
            out[..3].copy_from_slice(w.as_slice());
        }
        JointKind::Free => {
            let m0 = SE3::new(quat_to_so3(&q0[3..7]), Vector3::new(q0[0], q0[1], q0[2]));
            let m1 = SE3::new(quat_to_so3(&q1[3..7]), Vector3::new(q1[0], q1[1], q1[2]));
            let xi = m0.between(&m1).log();
            out[..6].copy_from_slice(xi.as_slice());
        }
        JointKind::Planar => {
            let xi = planar_se3(q0).between(&planar_se3(q1)).log();
            out[0] = xi[0];
            out[1] = xi[1];
            out[2] = xi[5];
        }
        _ => {
            for k in 0..q0.len() {
                out[k] = q1[k] - q0[k];
            }
        }
    }
}
