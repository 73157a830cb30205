//! Forward dynamics with a chosen set of coordinates free and every other coordinate held
//! (prescribed constant, zero speed and acceleration), and a fixed-step RK4 simulation.
//!
//! # Method
//! Let `u` be the speeds of the free (independent) coordinates. Every coordinate speed follows
//! from them, `q̇ = G(q) u`: column j of `G` has 1 at free coordinate j, `f′(q_i)·G[i, j]` at
//! each dependent `d = f(q_i)` of a `CoordinateCouplerConstraint` (chains fold in coupler
//! order), and 0 elsewhere (held coordinates, and dependents of held ones, do not move). The
//! accelerations are `q̈ = G u̇ + γ` with `γ_d = f″(q_i) q̇_i² + f′(q_i) γ_i`. Projecting the
//! equations of motion `M q̈ + h(q, q̇) = τ + τ_c(q, q̇) + (constraint forces)` onto the
//! motion that the held coordinates and couplers allow (Kane / Lagrange: the constraint
//! forces do no work along `G`) gives
//!
//! ```text
//! (Gᵀ M G) u̇ = Gᵀ (τ + τ_c − M γ − h)
//! ```
//!
//! The right side is `Gᵀ (τ − ID(q, q̇, γ))`, with `ID` the model's [`Model::inverse_dynamics`]
//! (RNEA: gravity, velocity terms, the `ExpressionBasedCoordinateForce`s τ_c) at accelerations
//! that are zero on every independent coordinate, and `Gᵀ` applied by
//! [`Model::fold_onto_independent`]. `M` comes from the skeleton's CRBA; `Gᵀ M G` (free × free,
//! symmetric positive definite) is factored by Cholesky. This is exact for any subset of free
//! coordinates, including the knee of models whose patella is a coupled coordinate
//! (Rajagopal 2016, the full-body model), and it reduces to `M_ff⁻¹ (τ_f − bias_f)` when no
//! free coordinate drives a dependent. Spline-driven translations inside an OpenSim
//! `CustomJoint` (gait2392's knee) are part of the joint's motion subspace and need nothing
//! extra.
//!
//! # Applied forces
//! The caller supplies generalized forces per coordinate (OpenSim order) through a callback
//! — e.g. muscle tensions mapped by the moment arms, `τ = R f`
//! ([`Model::tension_generalized_forces`]). Gravity and the model's
//! `ExpressionBasedCoordinateForce`s are always included. OpenSim `CoordinateLimitForce`s are
//! not imported (the import report lists them); instead [`RangeLimit`] optionally adds a
//! one-sided spring–damper on each free coordinate outside its `range`.
//!
//! # Integration
//! Classical fourth-order Runge–Kutta with a fixed step on (q_free, u). With no applied
//! forces and no limit, mechanical energy is conserved; the tests measure its drift and the
//! fourth-order convergence. Caveat: OpenSim `SimmSpline`s (gait2392's knee translations) are
//! only C¹ — f″ jumps at the knots, so the joint's bias acceleration jumps and a fixed-step
//! method is first order across a knot. Measured on gait2392: between knots, 4th order and
//! 4e-12 rad from OpenSim 4.6 at 1 ms; a 1 s swing across many knots drifts by 3.3e-5 of the
//! peak kinetic energy at 1 ms, and is 1.2e-6 rad from OpenSim at 0.1 ms.
//!
//! ```
//! use musculoskeletal::Model;
//! use musculoskeletal::forward_dynamics::{ForwardDynamicsData, SimulationSettings};
//! let model = Model::import(concat!(env!("CARGO_MANIFEST_DIR"),
//!     "/../../assets/opensim/arm26/arm26.osim"))?;
//! let mut data = ForwardDynamicsData::new(&model, &["r_elbow_flex"])?;
//! let q0 = model.default_coordinates();
//! let settings = SimulationSettings { duration: 0.05, step: 1e-3, ..Default::default() };
//! // no applied forces: the forearm swings under gravity with the shoulder held
//! let traj = model.simulate(&mut data, &settings, &q0, &[0.0], |_t, _q, _qdot, tau: &mut [f64]| {
//!     tau.fill(0.0);
//!     Ok::<(), musculoskeletal::MusculoskeletalError>(())
//! })?;
//! assert_eq!(traj.time.len(), 51);
//! let e0 = traj.kinetic_energy[0] + traj.potential_energy[0];
//! let e1 = traj.kinetic_energy[50] + traj.potential_energy[50];
//! assert!((e1 - e0).abs() < 1e-9);
//! # Ok::<(), musculoskeletal::MusculoskeletalError>(())
//! ```

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use crate::dynamics::DynamicsData;
use crate::error::{MusculoskeletalError, Result};
use crate::model::Model;
use crate::paths::PathData;

/// A one-sided spring–damper that keeps a free coordinate inside its `range`:
/// beyond the bound by `p > 0` it applies `−k p − c·min(p / transition, 1)·q̇` (pushing back),
/// zero inside the range. The damping ramps in over `transition` so the force is continuous
/// (RK4 keeps its order away from the engagement instant). Stand-in for OpenSim's
/// `CoordinateLimitForce`, which the importer does not read.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RangeLimit {
    /// Stiffness beyond the range (N·m/rad, or N/m for translations), ≥ 0.
    pub stiffness: f64,
    /// Damping when fully engaged (N·m·s/rad or N·s/m), ≥ 0.
    pub damping: f64,
    /// Penetration (rad or m) over which the damping ramps in, > 0.
    pub transition: f64,
}

impl RangeLimit {
    /// The generalized force at value `q`, speed `qdot`, for the range `[lo, hi]`.
    pub fn force(&self, q: f64, qdot: f64, range: [f64; 2]) -> f64 {
        let (p, sign) = if q > range[1] {
            (q - range[1], -1.0)
        } else if q < range[0] {
            (range[0] - q, 1.0)
        } else {
            return 0.0;
        };
        sign * self.stiffness * p - self.damping * (p / self.transition).min(1.0) * qdot
    }

    fn validate(&self) -> Result<()> {
        let ok = |v: f64| v.is_finite() && v >= 0.0;
        if !(ok(self.stiffness)
            && ok(self.damping)
            && self.transition.is_finite()
            && self.transition > 0.0)
        {
            return Err(MusculoskeletalError::InvalidInput {
                what: "range limit".into(),
                message: format!(
                    "stiffness {} and damping {} must be finite and ≥ 0, transition {} finite and > 0",
                    self.stiffness, self.damping, self.transition
                ),
            });
        }
        Ok(())
    }
}

/// Settings of [`Model::simulate`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SimulationSettings {
    /// Simulated time (s), rounded to a whole number of steps.
    pub duration: f64,
    /// RK4 step (s).
    pub step: f64,
    /// Record every `record_every`-th step (≥ 1); the first and last states are always
    /// recorded.
    pub record_every: usize,
    /// Optional range limit on the free coordinates.
    pub range_limit: Option<RangeLimit>,
}

impl Default for SimulationSettings {
    /// 1 s at 1 ms steps, every step recorded, no range limit.
    fn default() -> Self {
        Self {
            duration: 1.0,
            step: 1e-3,
            record_every: 1,
            range_limit: None,
        }
    }
}

/// The recorded states of a simulation. Per-sample vectors are over the free coordinates,
/// in the order they were given to [`ForwardDynamicsData::new`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Trajectory {
    /// Names of the free coordinates.
    pub coordinates: Vec<String>,
    /// Sample times (s).
    pub time: Vec<f64>,
    /// Values of the free coordinates (rad or m), per sample.
    pub values: Vec<Vec<f64>>,
    /// Speeds (rad/s or m/s), per sample.
    pub speeds: Vec<Vec<f64>>,
    /// Accelerations (rad/s² or m/s²), per sample.
    pub accelerations: Vec<Vec<f64>>,
    /// Applied generalized forces of the callback folded onto the free coordinates
    /// (N·m or N), per sample.
    pub applied_forces: Vec<Vec<f64>>,
    /// Range-limit forces on the free coordinates (N·m or N), per sample.
    pub limit_forces: Vec<Vec<f64>>,
    /// Kinetic energy of the whole model (J), per sample.
    pub kinetic_energy: Vec<f64>,
    /// Gravitational potential energy (J, zero at the ground origin), per sample.
    pub potential_energy: Vec<f64>,
}

/// Workspace of the held-pose forward dynamics: which coordinates are free, and buffers so
/// that no evaluation allocates.
#[derive(Debug, Clone)]
pub struct ForwardDynamicsData {
    free: Vec<usize>,
    names: Vec<String>,
    dynamics: DynamicsData,
    sk: skeleton::Data,
    q_sk: DVector<f64>,
    v_sk: DVector<f64>,
    /// The simulation's coordinates: held values, and the free ones of the current stage.
    base: Vec<f64>,
    /// Full coordinates, speeds, accelerations (OpenSim order), of the last evaluation.
    q: Vec<f64>,
    qdot: Vec<f64>,
    qddot: Vec<f64>,
    residual: Vec<f64>,
    /// ncoord × nfree
    g: DMatrix<f64>,
    /// nfree × nfree, overwritten by its Cholesky factor
    mass: DMatrix<f64>,
    rhs: Vec<f64>,
    /// Applied generalized forces from the caller (OpenSim order).
    applied: Vec<f64>,
    /// Applied forces folded onto the free coordinates.
    applied_free: Vec<f64>,
    limit_free: Vec<f64>,
    /// Accelerations of the free coordinates from the last call (rad/s² or m/s²).
    pub accelerations: Vec<f64>,
}

impl ForwardDynamicsData {
    /// A workspace for `model` with the coordinates named in `free` free (in that order) and
    /// all others held.
    ///
    /// # Errors
    /// [`MusculoskeletalError::UnknownReference`] for a name the model lacks;
    /// [`MusculoskeletalError::InvalidInput`] for an empty list, a repeated name, or a
    /// dependent (coupled) coordinate — free its independent coordinate instead.
    pub fn new(model: &Model, free: &[&str]) -> Result<ForwardDynamicsData> {
        if free.is_empty() {
            return Err(MusculoskeletalError::InvalidInput {
                what: "free coordinates".into(),
                message: "at least one coordinate must be free".into(),
            });
        }
        let mut idx = Vec::with_capacity(free.len());
        for name in free {
            let k = model.coordinate_index(name).ok_or_else(|| {
                MusculoskeletalError::UnknownReference {
                    context: format!("free coordinates of model `{}`", model.description.name),
                    kind: "coordinate",
                    name: (*name).to_string(),
                }
            })?;
            if idx.contains(&k) {
                return Err(MusculoskeletalError::InvalidInput {
                    what: "free coordinates".into(),
                    message: format!("coordinate `{name}` is listed twice"),
                });
            }
            if let Some(c) = model.couplers.iter().find(|c| c.dependent == k) {
                return Err(MusculoskeletalError::InvalidInput {
                    what: "free coordinates".into(),
                    message: format!(
                        "coordinate `{name}` is set by a coupler from `{}`; free that one instead",
                        model.coordinates()[c.independent].name
                    ),
                });
            }
            idx.push(k);
        }
        let (n, nf) = (model.ncoord(), idx.len());
        Ok(ForwardDynamicsData {
            names: free.iter().map(|s| (*s).to_string()).collect(),
            free: idx,
            dynamics: DynamicsData::new(model),
            sk: skeleton::Data::new(&model.skeleton),
            q_sk: DVector::zeros(model.skeleton.nq()),
            v_sk: DVector::zeros(model.skeleton.nv()),
            base: vec![0.0; n],
            q: vec![0.0; n],
            qdot: vec![0.0; n],
            qddot: vec![0.0; n],
            residual: vec![0.0; n],
            g: DMatrix::zeros(n, nf),
            mass: DMatrix::zeros(nf, nf),
            rhs: vec![0.0; nf],
            applied: vec![0.0; n],
            applied_free: vec![0.0; nf],
            limit_free: vec![0.0; nf],
            accelerations: vec![0.0; nf],
        })
    }

    /// OpenSim indices of the free coordinates, in the order given.
    pub fn free(&self) -> &[usize] {
        &self.free
    }

    /// Names of the free coordinates.
    pub fn free_names(&self) -> &[String] {
        &self.names
    }

    /// Full coordinate values (couplers applied) of the last evaluation.
    pub fn coordinates(&self) -> &[f64] {
        &self.q
    }

    /// Full coordinate speeds (held ones zero, dependents from the couplers) of the last
    /// evaluation.
    pub fn speeds(&self) -> &[f64] {
        &self.qdot
    }

    /// Full coordinate accelerations (held ones zero, dependents from the couplers) of the
    /// last [`Model::free_accelerations`].
    pub fn full_accelerations(&self) -> &[f64] {
        &self.qddot
    }
}

/// In-place Cholesky solve of the SPD matrix `a` (overwritten by L) with `b` (overwritten by
/// the solution). Returns the index and value of a non-positive pivot.
fn cholesky_solve(a: &mut DMatrix<f64>, b: &mut [f64]) -> std::result::Result<(), (usize, f64)> {
    let n = b.len();
    for j in 0..n {
        let mut d = a[(j, j)];
        for k in 0..j {
            d -= a[(j, k)] * a[(j, k)];
        }
        if !(d > 0.0 && d.is_finite()) {
            return Err((j, d));
        }
        let d = d.sqrt();
        a[(j, j)] = d;
        for i in j + 1..n {
            let mut s = a[(i, j)];
            for k in 0..j {
                s -= a[(i, k)] * a[(j, k)];
            }
            a[(i, j)] = s / d;
        }
    }
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= a[(i, k)] * b[k];
        }
        b[i] = s / a[(i, i)];
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in i + 1..n {
            s -= a[(k, i)] * b[k];
        }
        b[i] = s / a[(i, i)];
    }
    Ok(())
}

/// `out = Rᵀ f`: the generalized forces (one per coordinate) of tensions `f` (one per muscle)
/// through a moment-arm matrix `R` (muscles × coordinates, as [`Model::moment_arms`] returns).
/// Sizes are the caller's responsibility (extra entries are ignored).
pub fn generalized_forces(moment_arms: &DMatrix<f64>, tensions: &[f64], out: &mut [f64]) {
    out.fill(0.0);
    for (m, f) in tensions.iter().enumerate().take(moment_arms.nrows()) {
        if *f != 0.0 {
            for (k, o) in out.iter_mut().enumerate().take(moment_arms.ncols()) {
                *o += moment_arms[(m, k)] * f;
            }
        }
    }
}

impl Model {
    /// Generalized forces of muscle tensions, `τ = R(q) f` (OpenSim order, N·m or N), with
    /// `R` the moment-arm matrix at `q` ([`Model::moment_arms`], couplers folded). Tensions
    /// are pulls in N, one per muscle in model order.
    ///
    /// # Errors
    /// Wrong sizes, non-finite values (naming the muscle), path errors.
    pub fn tension_generalized_forces(
        &self,
        path: &mut PathData,
        q: &[f64],
        tensions: &[f64],
        out: &mut [f64],
    ) -> Result<()> {
        if tensions.len() != self.nmuscle() || out.len() != self.ncoord() {
            return Err(MusculoskeletalError::InvalidInput {
                what: "muscle tensions".into(),
                message: format!(
                    "expected {} tensions and {} outputs, found {} and {}",
                    self.nmuscle(),
                    self.ncoord(),
                    tensions.len(),
                    out.len()
                ),
            });
        }
        if let Some(m) = tensions.iter().position(|f| !f.is_finite()) {
            return Err(MusculoskeletalError::InvalidInput {
                what: "muscle tensions".into(),
                message: format!(
                    "muscle `{}` has tension {}",
                    self.muscles[m].name, tensions[m]
                ),
            });
        }
        let r = self.moment_arms(path, q)?;
        generalized_forces(r, tensions, out);
        Ok(())
    }

    /// Writes the full coordinates (couplers applied) and speeds (`q̇ = G u`) for values `q`
    /// (OpenSim order; the free entries are the state, the others the held values) and free
    /// speeds `u` into `data`.
    fn expand_state(&self, data: &mut ForwardDynamicsData, q: &[f64], u: &[f64]) -> Result<()> {
        self.check("coordinates", q)?;
        if u.len() != data.free.len() {
            return Err(MusculoskeletalError::InvalidInput {
                what: "free speeds".into(),
                message: format!(
                    "expected {} values (one per free coordinate), found {}",
                    data.free.len(),
                    u.len()
                ),
            });
        }
        if let Some(j) = u.iter().position(|v| !v.is_finite()) {
            return Err(MusculoskeletalError::InvalidInput {
                what: "free speeds".into(),
                message: format!("coordinate `{}` has speed {}", data.names[j], u[j]),
            });
        }
        data.q.copy_from_slice(q);
        self.enforce_couplers(&mut data.q);
        data.qdot.fill(0.0);
        for (j, &k) in data.free.iter().enumerate() {
            data.qdot[k] = u[j];
        }
        self.enforce_coupler_rates(&data.q, &mut data.qdot, None);
        Ok(())
    }

    /// Accelerations `u̇` of the free coordinates (rad/s² or m/s², in `data`'s order) at values
    /// `q` (all coordinates, OpenSim order: held ones at their held values), free speeds `u`,
    /// under gravity, the model's coordinate forces and the applied generalized forces `tau`
    /// (one per coordinate, OpenSim order; forces on dependent coordinates are folded onto
    /// their independent ones, forces on held coordinates are taken by the holding). See the
    /// module documentation for the method. Also leaves the full accelerations in `data`.
    ///
    /// # Errors
    /// Wrong sizes or non-finite entries (naming the coordinate); a mass matrix that is not
    /// positive definite on the free coordinates.
    pub fn free_accelerations<'a>(
        &self,
        data: &'a mut ForwardDynamicsData,
        q: &[f64],
        u: &[f64],
        tau: &[f64],
    ) -> Result<&'a [f64]> {
        self.check("applied generalized forces", tau)?;
        self.expand_state(data, q, u)?;
        data.applied.copy_from_slice(tau);
        data.limit_free.fill(0.0);
        self.solve_free(data)?;
        Ok(&data.accelerations)
    }

    /// The accelerations for the state already in `data.q`, `data.qdot` and the applied forces
    /// in `data.applied` (+ `data.limit_free` on the free coordinates).
    fn solve_free(&self, data: &mut ForwardDynamicsData) -> Result<()> {
        let nf = data.free.len();
        // γ: dependent accelerations at zero independent accelerations
        data.qddot.fill(0.0);
        self.enforce_coupler_rates(&data.q, &mut data.qdot, Some(&mut data.qddot));
        let bias =
            self.inverse_dynamics(&mut data.dynamics, &data.q, &data.qdot, &data.qddot, &[])?;
        for ((r, t), b) in data.residual.iter_mut().zip(&data.applied).zip(bias) {
            *r = t - b;
        }
        self.fold_onto_independent(&data.q, &mut data.residual);
        // applied forces alone, folded (for the record)
        {
            let applied = &mut data.qddot; // scratch: γ is recomputed below
            applied.copy_from_slice(&data.applied);
            self.fold_onto_independent(&data.q, applied);
            for (j, &k) in data.free.iter().enumerate() {
                data.applied_free[j] = applied[k];
            }
        }
        for (j, &k) in data.free.iter().enumerate() {
            data.rhs[j] = data.residual[k] + data.limit_free[j];
        }
        // G
        data.g.fill(0.0);
        for (j, &k) in data.free.iter().enumerate() {
            data.g[(k, j)] = 1.0;
            for c in &self.couplers {
                let gi = data.g[(c.independent, j)];
                if gi != 0.0 {
                    data.g[(c.dependent, j)] = c.f.eval(data.q[c.independent]).1 * gi;
                }
            }
        }
        // Gᵀ M G
        for (k, &i) in self.q_index.iter().enumerate() {
            data.q_sk[i] = data.q[k];
        }
        let m = skeleton::crba(&self.skeleton, &mut data.sk, &data.q_sk)?;
        let n = self.ncoord();
        for a in 0..nf {
            for b in 0..=a {
                let mut s = 0.0;
                for r in 0..n {
                    let gr = data.g[(r, a)];
                    if gr == 0.0 {
                        continue;
                    }
                    let ir = self.q_index[r];
                    for c in 0..n {
                        let gc = data.g[(c, b)];
                        if gc != 0.0 {
                            s += gr * m[(ir, self.q_index[c])] * gc;
                        }
                    }
                }
                data.mass[(a, b)] = s;
                data.mass[(b, a)] = s;
            }
        }
        data.accelerations.copy_from_slice(&data.rhs);
        if let Err((j, pivot)) = cholesky_solve(&mut data.mass, &mut data.accelerations) {
            return Err(MusculoskeletalError::InvalidInput {
                what: "free coordinates".into(),
                message: format!(
                    "mass matrix not positive definite at `{}` (pivot {pivot:e})",
                    data.names[j]
                ),
            });
        }
        if let Some(j) = data.accelerations.iter().position(|a| !a.is_finite()) {
            return Err(MusculoskeletalError::InvalidInput {
                what: "free coordinates".into(),
                message: format!("acceleration of `{}` is not finite", data.names[j]),
            });
        }
        // full accelerations: q̈ = G u̇ + γ
        data.qddot.fill(0.0);
        for (j, &k) in data.free.iter().enumerate() {
            data.qddot[k] = data.accelerations[j];
        }
        self.enforce_coupler_rates(&data.q, &mut data.qdot, Some(&mut data.qddot));
        Ok(())
    }

    /// Kinetic and gravitational potential energy (J) of the whole model at values `q`
    /// (couplers applied) and free speeds `u` (held coordinates at rest).
    ///
    /// # Errors
    /// As [`Model::free_accelerations`].
    pub fn held_pose_energy(
        &self,
        data: &mut ForwardDynamicsData,
        q: &[f64],
        u: &[f64],
    ) -> Result<(f64, f64)> {
        self.expand_state(data, q, u)?;
        self.energy_of_state(data)
    }

    fn energy_of_state(&self, data: &mut ForwardDynamicsData) -> Result<(f64, f64)> {
        for (k, &i) in self.q_index.iter().enumerate() {
            data.q_sk[i] = data.q[k];
            data.v_sk[i] = data.qdot[k];
        }
        let ke = skeleton::kinetic_energy(&self.skeleton, &mut data.sk, &data.q_sk, &data.v_sk)?;
        let pe = skeleton::potential_energy(&self.skeleton, &mut data.sk, &data.q_sk)?;
        Ok((ke, pe))
    }

    /// One evaluation of the state derivative at time `t`: full state from (`data.base`, `x`,
    /// `u`), applied forces from `forces`, range limits, accelerations into
    /// `data.accelerations`.
    fn evaluate<E, F>(
        &self,
        data: &mut ForwardDynamicsData,
        limit: Option<&RangeLimit>,
        t: f64,
        x: &[f64],
        u: &[f64],
        forces: &mut F,
    ) -> std::result::Result<(), E>
    where
        E: From<MusculoskeletalError>,
        F: FnMut(f64, &[f64], &[f64], &mut [f64]) -> std::result::Result<(), E>,
    {
        for (j, &k) in data.free.iter().enumerate() {
            data.base[k] = x[j];
        }
        let base = std::mem::take(&mut data.base);
        let expanded = self.expand_state(data, &base, u);
        data.base = base;
        expanded?;
        forces(t, &data.q, &data.qdot, &mut data.applied)?;
        self.check("applied generalized forces", &data.applied)?;
        for (j, &k) in data.free.iter().enumerate() {
            data.limit_free[j] = match limit {
                Some(l) => l.force(x[j], u[j], self.description.coordinates[k].range),
                None => 0.0,
            };
        }
        self.solve_free(data)?;
        Ok(())
    }

    /// Simulates from values `q0` (all coordinates, OpenSim order; the non-free ones are held
    /// there) and free speeds `u0` with RK4 at `settings.step`, calling
    /// `forces(t, q, q̇, τ)` for the applied generalized forces τ (OpenSim order, one per
    /// coordinate; `q`, `q̇` are full, couplers applied). Returns the recorded trajectory.
    ///
    /// # Errors
    /// Invalid settings or inputs ([`MusculoskeletalError::InvalidInput`]), errors of
    /// `forces` (returned as they are), non-finite accelerations (naming the time).
    pub fn simulate<E, F>(
        &self,
        data: &mut ForwardDynamicsData,
        settings: &SimulationSettings,
        q0: &[f64],
        u0: &[f64],
        mut forces: F,
    ) -> std::result::Result<Trajectory, E>
    where
        E: From<MusculoskeletalError>,
        F: FnMut(f64, &[f64], &[f64], &mut [f64]) -> std::result::Result<(), E>,
    {
        let h = settings.step;
        let bad = |message: String| MusculoskeletalError::InvalidInput {
            what: "simulation settings".into(),
            message,
        };
        if !(h.is_finite() && h > 0.0) {
            return Err(bad(format!("step must be finite and > 0, found {h}")).into());
        }
        if !(settings.duration.is_finite() && settings.duration > 0.0) {
            return Err(bad(format!(
                "duration must be finite and > 0, found {}",
                settings.duration
            ))
            .into());
        }
        let steps = (settings.duration / h).round().max(1.0);
        if steps > 1e8 {
            return Err(bad(format!("{steps:e} steps (duration / step) is too many")).into());
        }
        let steps = steps as usize;
        if settings.record_every == 0 {
            return Err(bad("record_every must be ≥ 1".into()).into());
        }
        if let Some(l) = &settings.range_limit {
            l.validate()?;
        }
        self.expand_state(data, q0, u0)?;
        let limit = settings.range_limit.as_ref();
        let nf = data.free.len();
        data.base.copy_from_slice(q0);
        let mut x: Vec<f64> = data.free.iter().map(|&k| q0[k]).collect();
        let mut u = u0.to_vec();
        let (mut xs, mut us) = (vec![0.0; nf], vec![0.0; nf]);
        let mut kx = [vec![0.0; nf], vec![0.0; nf], vec![0.0; nf], vec![0.0; nf]];
        let mut ku = [vec![0.0; nf], vec![0.0; nf], vec![0.0; nf], vec![0.0; nf]];
        let nrec = steps / settings.record_every + 2;
        let mut traj = Trajectory {
            coordinates: data.names.clone(),
            time: Vec::with_capacity(nrec),
            values: Vec::with_capacity(nrec),
            speeds: Vec::with_capacity(nrec),
            accelerations: Vec::with_capacity(nrec),
            applied_forces: Vec::with_capacity(nrec),
            limit_forces: Vec::with_capacity(nrec),
            kinetic_energy: Vec::with_capacity(nrec),
            potential_energy: Vec::with_capacity(nrec),
        };
        let record = |traj: &mut Trajectory,
                      data: &mut ForwardDynamicsData,
                      t: f64,
                      x: &[f64],
                      u: &[f64]|
         -> Result<()> {
            traj.time.push(t);
            traj.values.push(x.to_vec());
            traj.speeds.push(u.to_vec());
            traj.accelerations.push(data.accelerations.clone());
            traj.applied_forces.push(data.applied_free.clone());
            traj.limit_forces.push(data.limit_free.clone());
            let (ke, pe) = self.energy_of_state(data)?;
            traj.kinetic_energy.push(ke);
            traj.potential_energy.push(pe);
            Ok(())
        };
        for step in 0..=steps {
            let t = step as f64 * h;
            self.evaluate(data, limit, t, &x, &u, &mut forces)?;
            if step % settings.record_every == 0 || step == steps {
                record(&mut traj, data, t, &x, &u)?;
            }
            if step == steps {
                break;
            }
            kx[0].copy_from_slice(&u);
            ku[0].copy_from_slice(&data.accelerations);
            for s in 1..4 {
                let c = if s == 3 { h } else { 0.5 * h };
                for j in 0..nf {
                    xs[j] = x[j] + c * kx[s - 1][j];
                    us[j] = u[j] + c * ku[s - 1][j];
                }
                self.evaluate(data, limit, t + c, &xs, &us, &mut forces)?;
                kx[s].copy_from_slice(&us);
                ku[s].copy_from_slice(&data.accelerations);
            }
            for j in 0..nf {
                x[j] += h / 6.0 * (kx[0][j] + 2.0 * kx[1][j] + 2.0 * kx[2][j] + kx[3][j]);
                u[j] += h / 6.0 * (ku[0][j] + 2.0 * ku[1][j] + 2.0 * ku[2][j] + ku[3][j]);
            }
            if let Some(j) = (0..nf).find(|&j| !(x[j].is_finite() && u[j].is_finite())) {
                return Err(MusculoskeletalError::InvalidInput {
                    what: format!("simulation at t = {:.6} s", t + h),
                    message: format!("coordinate `{}` diverged", data.names[j]),
                }
                .into());
            }
        }
        Ok(traj)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cholesky_solves_and_rejects_indefinite() {
        let mut a = DMatrix::from_row_slice(2, 2, &[4.0, 2.0, 2.0, 3.0]);
        let mut b = [2.0, 1.0];
        cholesky_solve(&mut a, &mut b).unwrap();
        // [4 2; 2 3] x = [2 1] → x = [0.5, 0]
        assert!((b[0] - 0.5).abs() < 1e-15 && b[1].abs() < 1e-15, "{b:?}");
        let mut a = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 1.0]);
        assert_eq!(cholesky_solve(&mut a, &mut [1.0, 1.0]).unwrap_err().0, 1);
    }

    #[test]
    fn range_limit_is_one_sided_and_continuous() {
        let l = RangeLimit {
            stiffness: 100.0,
            damping: 2.0,
            transition: 0.01,
        };
        let r = [-1.0, 0.5];
        assert_eq!(l.force(0.0, 3.0, r), 0.0);
        assert_eq!(l.force(0.5, 3.0, r), 0.0);
        // 0.005 beyond the top, moving outward: spring −0.5, damping −2·0.5·3
        assert!((l.force(0.505, 3.0, r) - (-0.5 - 3.0)).abs() < 1e-12);
        assert!((l.force(-1.1, -1.0, r) - (10.0 + 2.0)).abs() < 1e-12);
    }
}
