//! Articulated-body algorithm for forward dynamics, in the world frame (Featherstone, RBDA
//! 2008, Table 7.1; world-frame variant as in Pinocchio 3), so articulated inertias are
//! accumulated without per-joint 6×6 transforms.

use crate::SkeletonError;
use crate::crba::world_subspaces;
use crate::data::{Data, check_data, check_fext, check_q, check_v};
use crate::joint;
use crate::model::Model;
use crate::spatial::{Force, Motion};
use nalgebra::{DVector, Matrix3, Matrix6, Vector3, Vector6};

/// Forward dynamics q̈ = M(q)⁻¹ (τ − C(q, v) v − g(q)) by the articulated-body algorithm.
///
/// # Arguments
/// * `q` — configuration (dim nq); `v` — velocity (dim nv); `tau` — generalised forces (dim nv).
///
/// # Returns
/// `data.ddq` (dim nv). Also leaves poses and `data.jacobian` current.
///
/// # Errors
/// Wrong lengths, non-finite entries, zero quaternions, or a singular joint-space
/// articulated inertia ([`SkeletonError::NotPositiveDefinite`]).
///
/// # Example
/// A 2 kg point-like bob at 0.5 m, released horizontal: q̈ = −g / l = −19.62 rad/s².
/// ```
/// # use skeleton::{Model, Data, aba};
/// # use nalgebra::DVector;
/// let model = Model::from_json(r#"{"bodies": [{"name": "bob", "mass": 2.0, "com": [0, 0, -0.5],
///     "inertia": [1e-12, 1e-12, 1e-12, 0, 0, 0],
///     "joint": {"name": "hinge", "parent": "world", "type": "revolute", "axis": [1, 0, 0]}}]}"#).unwrap();
/// let mut data = Data::new(&model);
/// let q = DVector::from_vec(vec![std::f64::consts::FRAC_PI_2]);
/// let ddq = aba(&model, &mut data, &q, &DVector::zeros(1), &DVector::zeros(1)).unwrap();
/// assert!((ddq[0] + 9.81 / 0.5).abs() < 1e-9);
/// ```
pub fn aba<'a>(
    model: &Model,
    data: &'a mut Data,
    q: &DVector<f64>,
    v: &DVector<f64>,
    tau: &DVector<f64>,
) -> Result<&'a DVector<f64>, SkeletonError> {
    check_data(model, data)?;
    check_q(model, q)?;
    check_v(model, v, "v")?;
    check_v(model, tau, "tau")?;
    pass(
        model,
        data,
        q.as_slice(),
        v.as_slice(),
        tau.as_slice(),
        None,
    )?;
    Ok(&data.ddq)
}

/// [`aba`] with external spatial forces `fext[i]` on body i (length nbody + 1, entry 0
/// ignored), each in body i's description frame B, moment about B's origin.
///
/// # Errors
/// As [`aba`], plus wrong length or non-finite `fext`.
pub fn aba_with_external_forces<'a>(
    model: &Model,
    data: &'a mut Data,
    q: &DVector<f64>,
    v: &DVector<f64>,
    tau: &DVector<f64>,
    fext: &[Force],
) -> Result<&'a DVector<f64>, SkeletonError> {
    check_data(model, data)?;
    check_q(model, q)?;
    check_v(model, v, "v")?;
    check_v(model, tau, "tau")?;
    check_fext(model, fext)?;
    pass(
        model,
        data,
        q.as_slice(),
        v.as_slice(),
        tau.as_slice(),
        Some(fext),
    )?;
    Ok(&data.ddq)
}

fn pass(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    v: &[f64],
    tau: &[f64],
    fext: Option<&[Force]>,
) -> Result<(), SkeletonError> {
    let nb = model.nbody();
    // pass 1 (root to leaves): poses, world velocities, bias accelerations and forces
    for i in 1..=nb {
        let (iq, iv) = (model.idx_q[i], model.idx_v[i]);
        let kind = &model.joints[i];
        let nv = kind.nv();
        let (xj, vj, cj) = joint::calc(
            kind,
            &q[iq..iq + kind.nq()],
            Some(&v[iv..iv + nv]),
            &mut data.motion_subspace,
            iv,
        );
        let p = model.parent[i];
        let li = model.joint_placement[i].compose(&xj);
        data.parent_from_body[i] = li;
        let x = data.world_from_body[p].compose(&li);
        data.world_from_body[i] = x;
        let ovj = x.act_motion(&vj);
        let ov = data.world_velocity[p] + ovj;
        data.world_velocity[i] = ov;
        data.world_bias_acc[i] = ov.cross(&ovj) + x.act_motion(&cj);
        let oi = model.inertia[i].transformed(&x);
        data.world_inertia[i] = oi.matrix();
        let mut pa = ov.cross_force(&oi.mul_motion(&ov));
        if let Some(fe) = fext {
            pa -= x
                .compose(&model.body_from_joint[i].inverse())
                .act_force(&fe[i]);
        }
        data.world_bias_force[i] = pa;
    }
    world_subspaces(model, data);
    // pass 2 (leaves to root): articulated inertias and bias forces
    for i in (1..=nb).rev() {
        let iv = model.idx_v[i];
        let nv = model.joints[i].nv();
        let y = data.world_inertia[i];
        let pa = data.world_bias_force[i].to_vector();
        if nv == 1 {
            // one degree of freedom: scalar D = sᵀ Y s
            let s = Vector6::from_column_slice(&data.jacobian.as_slice()[6 * iv..6 * iv + 6]);
            let u = y * s;
            let d = s.dot(&u);
            if d.is_nan() || d <= 0.0 {
                return Err(SkeletonError::NotPositiveDefinite {
                    dof: iv,
                    joint: model.joint_names[i].clone(),
                    value: d,
                });
            }
            let dinv = 1.0 / d;
            let uv = tau[iv] - s.dot(&pa);
            data.aba_u.set_column(iv, &u);
            data.aba_uvec[iv] = uv;
            data.aba_dinv[i][(0, 0)] = dinv;
            let p = model.parent[i];
            if p != 0 {
                let ia = y - (u * dinv) * u.transpose();
                let pa_new = pa + ia * data.world_bias_acc[i].to_vector() + u * (dinv * uv);
                data.world_inertia[p] += ia;
                data.world_bias_force[p] += Force::from_vector(&pa_new);
            }
            continue;
        }
        let mut dmat = Matrix6::identity();
        for c in 0..nv {
            let u = y * data.jacobian.fixed_view::<6, 1>(0, iv + c);
            data.aba_u.set_column(iv + c, &u);
            data.aba_uvec[iv + c] =
                tau[iv + c] - data.jacobian.fixed_view::<6, 1>(0, iv + c).dot(&pa);
        }
        for c in 0..nv {
            for d in 0..nv {
                dmat[(c, d)] = data
                    .jacobian
                    .fixed_view::<6, 1>(0, iv + c)
                    .dot(&data.aba_u.fixed_view::<6, 1>(0, iv + d));
            }
        }
        let dinv = if nv == 1 {
            let mut m = Matrix6::zeros();
            m[(0, 0)] = 1.0 / dmat[(0, 0)];
            if dmat[(0, 0)].is_nan() || dmat[(0, 0)] <= 0.0 {
                return Err(SkeletonError::NotPositiveDefinite {
                    dof: iv,
                    joint: model.joint_names[i].clone(),
                    value: dmat[(0, 0)],
                });
            }
            m
        } else if nv == 0 {
            Matrix6::zeros()
        } else if nv == 3 {
            // spherical joints: invert the 3 × 3 block directly
            let d3: Matrix3<f64> = dmat.fixed_view::<3, 3>(0, 0).into_owned();
            match d3.cholesky() {
                Some(ch) => {
                    let mut m = Matrix6::zeros();
                    m.fixed_view_mut::<3, 3>(0, 0).copy_from(&ch.inverse());
                    m
                }
                None => {
                    return Err(SkeletonError::NotPositiveDefinite {
                        dof: iv,
                        joint: model.joint_names[i].clone(),
                        value: d3.determinant(),
                    });
                }
            }
        } else {
            match dmat.cholesky() {
                Some(ch) => {
                    let mut m = ch.inverse();
                    // keep only the joint block
                    for r in 0..6 {
                        for c in 0..6 {
                            if r >= nv || c >= nv {
                                m[(r, c)] = 0.0;
                            }
                        }
                    }
                    m
                }
                None => {
                    return Err(SkeletonError::NotPositiveDefinite {
                        dof: iv,
                        joint: model.joint_names[i].clone(),
                        value: dmat.determinant(),
                    });
                }
            }
        };
        data.aba_dinv[i] = dinv;
        let p = model.parent[i];
        if p != 0 {
            // Ia = Y − U D⁻¹ Uᵀ,  pa' = pA + Ia c + U D⁻¹ u
            let mut ia = y;
            let mut pa_new = pa;
            for c in 0..nv {
                let mut w = Vector6::zeros(); // (U D⁻¹)_c
                let mut du = 0.0;
                for d in 0..nv {
                    w += data.aba_u.fixed_view::<6, 1>(0, iv + d) * dinv[(d, c)];
                    du += dinv[(c, d)] * data.aba_uvec[iv + d];
                }
                ia -= w * data.aba_u.fixed_view::<6, 1>(0, iv + c).transpose();
                pa_new += data.aba_u.fixed_view::<6, 1>(0, iv + c) * du;
            }
            pa_new += ia * data.world_bias_acc[i].to_vector();
            data.world_inertia[p] += ia;
            data.world_bias_force[p] += Force::from_vector(&pa_new);
        }
    }
    // pass 3 (root to leaves): accelerations
    data.world_acc[0] = Motion::new(-model.gravity, nalgebra::Vector3::zeros());
    for i in 1..=nb {
        let iv = model.idx_v[i];
        let nv = model.joints[i].nv();
        let p = model.parent[i];
        let a = (data.world_acc[p] + data.world_bias_acc[i]).to_vector();
        if nv == 1 {
            let js = data.jacobian.as_slice();
            let us = data.aba_u.as_slice();
            let (s, u) = (&js[6 * iv..6 * iv + 6], &us[6 * iv..6 * iv + 6]);
            let ua =
                u[0] * a[0] + u[1] * a[1] + u[2] * a[2] + u[3] * a[3] + u[4] * a[4] + u[5] * a[5];
            let qdd = data.aba_dinv[i][(0, 0)] * (data.aba_uvec[iv] - ua);
            data.ddq[iv] = qdd;
            data.world_acc[i] = Motion::new(
                Vector3::new(a[0] + s[0] * qdd, a[1] + s[1] * qdd, a[2] + s[2] * qdd),
                Vector3::new(a[3] + s[3] * qdd, a[4] + s[4] * qdd, a[5] + s[5] * qdd),
            );
            continue;
        }
        let dinv = &data.aba_dinv[i];
        let mut acc = a;
        for c in 0..nv {
            let mut s = 0.0;
            for d in 0..nv {
                s += dinv[(c, d)]
                    * (data.aba_uvec[iv + d] - data.aba_u.fixed_view::<6, 1>(0, iv + d).dot(&a));
            }
            data.ddq[iv + c] = s;
            acc += data.jacobian.fixed_view::<6, 1>(0, iv + c) * s;
        }
        data.world_acc[i] = Motion::from_vector(&acc);
    }
    Ok(())
}
