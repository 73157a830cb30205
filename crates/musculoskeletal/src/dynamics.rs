//! Inverse dynamics: the generalized forces that produce given accelerations under gravity,
//! external loads and the model's coordinate forces — OpenSim's `InverseDynamicsSolver`, which
//! ignores constraints (every coordinate, dependent ones included, gets its own force).

use nalgebra::{DVector, Vector3};
use skeleton::Force;

use crate::error::{MusculoskeletalError, Result};
use crate::model::Model;

/// A load on a body, all in the world (ground) frame: force (N) applied at `point` (m) plus a
/// free `torque` (N·m).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct AppliedLoad {
    /// Skeleton body index ([`Model::body_index`]).
    pub body: usize,
    /// Force (N), world frame.
    pub force: Vector3<f64>,
    /// Point of application (m), world frame.
    pub point: Vector3<f64>,
    /// Free torque (N·m), world frame.
    pub torque: Vector3<f64>,
}

/// Reusable workspace for [`Model::inverse_dynamics`].
#[derive(Debug, Clone)]
pub struct DynamicsData {
    sk: skeleton::Data,
    q: DVector<f64>,
    v: DVector<f64>,
    a: DVector<f64>,
    full: [Vec<f64>; 3],
    fext: Vec<Force>,
    /// Zero speeds/accelerations, and the rest forces τ(q, 0, 0) at `rest_q`, for
    /// [`Model::load_generalized_forces`] (recomputed only when q changes).
    zero: Vec<f64>,
    rest_q: Vec<f64>,
    rest: Vec<f64>,
    /// Generalized forces (N·m or N) in OpenSim coordinate order, from the last call.
    pub tau: Vec<f64>,
}

impl DynamicsData {
    /// A workspace for `model`.
    pub fn new(model: &Model) -> DynamicsData {
        let n = model.skeleton.nv();
        DynamicsData {
            sk: skeleton::Data::new(&model.skeleton),
            q: DVector::zeros(model.skeleton.nq()),
            v: DVector::zeros(n),
            a: DVector::zeros(n),
            full: [
                vec![0.0; model.ncoord()],
                vec![0.0; model.ncoord()],
                vec![0.0; model.ncoord()],
            ],
            fext: vec![Force::zero(); model.skeleton.nbody() + 1],
            zero: vec![0.0; model.ncoord()],
            rest_q: vec![f64::NAN; model.ncoord()],
            rest: vec![0.0; model.ncoord()],
            tau: vec![0.0; model.ncoord()],
        }
    }

    /// The skeleton workspace, posed at the last call's coordinates (for body poses).
    pub fn skeleton_data(&self) -> &skeleton::Data {
        &self.sk
    }
}

impl Model {
    /// Skeleton index of a body by OpenSim name (`ground` is 0).
    pub fn body_index(&self, name: &str) -> Option<usize> {
        if name == "ground" {
            Some(0)
        } else {
            self.skeleton.body_index(name)
        }
    }

    /// Poses the skeleton at `q` (OpenSim order, couplers applied) and returns the pose of
    /// each body's frame in the world, for converting loads given in body frames.
    pub fn body_poses(
        &self,
        data: &mut DynamicsData,
        q: &[f64],
    ) -> Result<Vec<skeleton::Transform>> {
        self.check("coordinates", q)?;
        data.full[0].copy_from_slice(q);
        self.enforce_couplers(&mut data.full[0]);
        for (k, &i) in self.q_index.iter().enumerate() {
            data.q[i] = data.full[0][k];
        }
        skeleton::forward_kinematics(&self.skeleton, &mut data.sk, &data.q)?;
        (0..=self.skeleton.nbody())
            .map(|b| skeleton::body_pose(&self.skeleton, &data.sk, b).map_err(Into::into))
            .collect()
    }

    /// Generalized forces τ (OpenSim order) with M(q) q̈ + C(q, q̇) q̇ + g(q) = τ + τ_coord(q, q̇)
    /// plus Σ Jᵀ·loads: the forces the actuators must supply. Dependent coordinates, speeds
    /// and accelerations are set from the couplers first; `ExpressionBasedCoordinateForce`s
    /// are applied forces (OpenSim's `forces_to_exclude = muscles` keeps them). Muscles apply
    /// no force here (OpenSim's ID setups exclude them).
    ///
    /// # Errors
    /// Wrong sizes or non-finite values (naming the coordinate), a load on an unknown body or
    /// with non-finite entries.
    pub fn inverse_dynamics<'a>(
        &self,
        data: &'a mut DynamicsData,
        q: &[f64],
        qdot: &[f64],
        qddot: &[f64],
        loads: &[AppliedLoad],
    ) -> Result<&'a [f64]> {
        self.check("coordinates", q)?;
        self.check("speeds", qdot)?;
        self.check("accelerations", qddot)?;
        let [fq, fv, fa] = &mut data.full;
        fq.copy_from_slice(q);
        fv.copy_from_slice(qdot);
        fa.copy_from_slice(qddot);
        self.enforce_couplers(fq);
        self.enforce_coupler_rates(fq, fv, Some(fa));
        for (k, &i) in self.q_index.iter().enumerate() {
            data.q[i] = fq[k];
            data.v[i] = fv[k];
            data.a[i] = fa[k];
        }
        for f in data.fext.iter_mut() {
            *f = Force::zero();
        }
        if !loads.is_empty() {
            skeleton::forward_kinematics(&self.skeleton, &mut data.sk, &data.q)?;
            for (n, l) in loads.iter().enumerate() {
                if l.body == 0 {
                    continue; // a load on ground does nothing
                }
                if l.body > self.skeleton.nbody() {
                    return Err(MusculoskeletalError::InvalidInput {
                        what: format!("load {n}"),
                        message: format!("body index {} out of range", l.body),
                    });
                }
                if !(l
                    .force
                    .iter()
                    .chain(l.point.iter())
                    .chain(l.torque.iter())
                    .all(|v| v.is_finite()))
                {
                    return Err(MusculoskeletalError::InvalidInput {
                        what: format!("load {n} on `{}`", self.skeleton.body_name(l.body)),
                        message: "non-finite force, point or torque".into(),
                    });
                }
                let x = skeleton::body_pose(&self.skeleton, &data.sk, l.body)?;
                let rt = x.rotation.transpose();
                let f = rt * l.force;
                let p = rt * (l.point - x.translation);
                let n_b = p.cross(&f) + rt * l.torque;
                let acc = &mut data.fext[l.body];
                acc.linear += f;
                acc.angular += n_b;
            }
        }
        let tau = skeleton::rnea_with_external_forces(
            &self.skeleton,
            &mut data.sk,
            &data.q,
            &data.v,
            &data.a,
            &data.fext,
        )?;
        for (k, &i) in self.q_index.iter().enumerate() {
            data.tau[k] = tau[i];
        }
        for (k, e) in &self.coordinate_forces {
            data.tau[*k] -= e.eval(fq[*k], fv[*k]);
        }
        Ok(&data.tau)
    }

    /// Generalized forces (OpenSim order, N·m or N) that `loads` apply at coordinates `q`:
    /// `Jᵀ F` summed over the loads, i.e. what the loads contribute to the equations of motion.
    /// Computed from the linearity of RNEA in the external forces (the difference of two
    /// inverse dynamics at rest), so it covers every joint type and coupler the model has.
    ///
    /// # Errors
    /// As [`Model::inverse_dynamics`].
    pub fn load_generalized_forces(
        &self,
        data: &mut DynamicsData,
        q: &[f64],
        loads: &[AppliedLoad],
        out: &mut [f64],
    ) -> Result<()> {
        // the buffers leave `data` while it is borrowed by the solver (no allocation)
        let zero = std::mem::take(&mut data.zero);
        let mut rest = std::mem::take(&mut data.rest);
        let result = (|| {
            if data.rest_q.as_slice() != q {
                rest.copy_from_slice(self.inverse_dynamics(data, q, &zero, &zero, &[])?);
                data.rest_q.copy_from_slice(q);
            }
            let loaded = self.inverse_dynamics(data, q, &zero, &zero, loads)?;
            for ((o, a), b) in out.iter_mut().zip(&rest).zip(loaded) {
                *o = a - b;
            }
            Ok(())
        })();
        data.zero = zero;
        data.rest = rest;
        result
    }

    /// Folds generalized forces `tau` (OpenSim order, one per coordinate) onto the
    /// independent coordinates of the couplers: τ_i += f′(q_i) τ_d, as the moment arms are
    /// folded ([`Model::moment_arms`]), so that `Σ r F = τ` holds on independent coordinates
    /// of a coupled model. Dependent entries are left as they were.
    pub fn fold_onto_independent(&self, q: &[f64], tau: &mut [f64]) {
        for c in self.couplers.iter().rev() {
            let d1 = c.f.eval(q[c.independent]).1;
            tau[c.independent] += d1 * tau[c.dependent];
        }
    }
}
