//! Musculotendon lengths, lengthening speeds and the moment-arm matrix J(q) = −∂L/∂q.
//!
//! A path is its active points (fixed, conditional within range, moving with their
//! coordinates) joined by straight segments, wrapping over the obstacles of its `PathWrap`s by
//! geodesics (`wrapping`). The derivative of the length is exact: `wrapping` gives ∂L/∂point
//! and ∂L/∂obstacle-twist, and each point or obstacle moves with its body, whose motion per
//! coordinate is a column of the skeleton's world Jacobian. For a point p on body b,
//! ∂p/∂q_j = v_j + ω_j × p for the dofs j supporting b, so ∂L/∂q_j = v_j·F_b + ω_j·M_b with
//! the body's "wire wrench" F_b = Σ g_i, M_b = Σ p_i × g_i accumulated once per body.
//! Couplers fold in by the chain rule: the moment arm about an independent coordinate
//! includes the motion of its dependents (OpenSim's `computeMomentArm` does the same).

use std::collections::HashMap;

use liegroup::SE3;
use nalgebra::{DMatrix, DVector, Isometry3, Vector3, Vector6};
use serde::{Deserialize, Serialize};
use skeleton::{NO_DOF, Transform};
use wrapping::{
    ClassicObstacle, ClassicPath, ClassicState, ClassicWrap, WirePath, WrapData, WrapSettings,
};

use crate::error::{MusculoskeletalError, Result};
use crate::model::{Model, PointKind};

/// How wires wrap over obstacles.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WrapMode {
    /// OpenSim's classic wrap algorithms (`wrapping::classic`): the lengths OpenSim computes,
    /// and its force-based moment arms (which, for wrapped paths, are not exactly −dL/dq of
    /// those lengths). The default, so results match OpenSim.
    #[default]
    OpenSim,
    /// Locally shortest wires by geodesics (`wrapping::solve_path`): the physically shortest
    /// path, and moment arms that are the exact −dL/dq.
    Geodesic,
}

/// Per-muscle workspace of the classic wrap mode.
#[derive(Debug, Clone, Default)]
struct ClassicCache {
    state: ClassicState,
    out: ClassicPath,
    obstacles: Vec<ClassicObstacle>,
    wraps: Vec<ClassicWrap>,
    point_bodies: Vec<usize>,
    obstacle_bodies: Vec<usize>,
}

/// Reusable workspace for path computations (one per thread).
#[derive(Debug, Clone)]
pub struct PathData {
    sk: skeleton::Data,
    q_sk: DVector<f64>,
    q: Vec<f64>,
    world_from_body: Vec<Isometry3<f64>>,
    /// Lengths (m), per muscle.
    pub lengths: Vec<f64>,
    /// Moment arms (m or dimensionless for translational coordinates), muscles × coordinates
    /// in OpenSim order: −dL/dq (total derivative, couplers included).
    pub moment_arms: DMatrix<f64>,
    /// ∂L/∂q in skeleton order, for one muscle.
    grad: Vec<f64>,
    wrench_f: Vec<Vector3<f64>>,
    wrench_m: Vec<Vector3<f64>>,
    touched: Vec<usize>,
    pts: Vec<Vector3<f64>>,
    pt_body: Vec<usize>,
    pt_moving: Vec<usize>,
    caches: Vec<HashMap<u64, (WirePath, WrapData)>>,
    classic: Vec<ClassicCache>,
    /// Wrapping settings (geodesic mode).
    pub settings: WrapSettings,
    /// How wires wrap. Default: [`WrapMode::OpenSim`].
    pub wrap_mode: WrapMode,
}

impl PathData {
    /// A workspace for `model`.
    pub fn new(model: &Model) -> PathData {
        let nb = model.skeleton.nbody() + 1;
        PathData {
            sk: skeleton::Data::new(&model.skeleton),
            q_sk: DVector::zeros(model.skeleton.nq()),
            q: vec![0.0; model.ncoord()],
            world_from_body: vec![Isometry3::identity(); nb],
            lengths: vec![0.0; model.nmuscle()],
            moment_arms: DMatrix::zeros(model.nmuscle(), model.ncoord()),
            grad: vec![0.0; model.skeleton.nv()],
            wrench_f: vec![Vector3::zeros(); nb],
            wrench_m: vec![Vector3::zeros(); nb],
            touched: Vec::new(),
            pts: Vec::new(),
            pt_body: Vec::new(),
            pt_moving: Vec::new(),
            caches: vec![HashMap::new(); model.nmuscle()],
            classic: vec![ClassicCache::default(); model.nmuscle()],
            settings: WrapSettings::default(),
            wrap_mode: WrapMode::default(),
        }
    }

    /// The coordinates last used (couplers applied).
    pub fn coordinates(&self) -> &[f64] {
        &self.q
    }
}

/// A skeleton transform as an isometry.
pub(crate) fn iso(t: &Transform) -> Isometry3<f64> {
    Isometry3::from_parts(
        t.translation.into(),
        nalgebra::UnitQuaternion::from_rotation_matrix(
            &nalgebra::Rotation3::from_matrix_unchecked(t.rotation),
        ),
    )
}

impl Model {
    /// Poses every body at coordinates `q` (OpenSim order; dependents are overwritten).
    fn pose(&self, data: &mut PathData, q: &[f64], jacobians: bool) -> Result<()> {
        self.check("coordinates", q)?;
        data.q.copy_from_slice(q);
        self.enforce_couplers(&mut data.q);
        for (k, &i) in self.q_index.iter().enumerate() {
            data.q_sk[i] = data.q[k];
        }
        if jacobians {
            skeleton::compute_joint_jacobians(&self.skeleton, &mut data.sk, &data.q_sk)?;
        } else {
            skeleton::forward_kinematics(&self.skeleton, &mut data.sk, &data.q_sk)?;
        }
        for b in 1..data.world_from_body.len() {
            data.world_from_body[b] = iso(&skeleton::body_pose(&self.skeleton, &data.sk, b)?);
        }
        Ok(())
    }

    /// Lengths (m) of all muscle paths at coordinates `q` into `data.lengths`.
    ///
    /// # Errors
    /// Wrong size or non-finite `q`; a wrap that fails to converge (names the muscle).
    pub fn muscle_lengths<'a>(&self, data: &'a mut PathData, q: &[f64]) -> Result<&'a [f64]> {
        self.pose(data, q, false)?;
        for m in 0..self.muscles.len() {
            data.lengths[m] = self.path_length(data, m, false)?;
        }
        Ok(&data.lengths)
    }

    /// Lengths and the moment-arm matrix (muscles × coordinates, −dL/dq) at `q`.
    ///
    /// # Errors
    /// As [`Model::muscle_lengths`].
    pub fn moment_arms<'a>(&self, data: &'a mut PathData, q: &[f64]) -> Result<&'a DMatrix<f64>> {
        self.pose(data, q, true)?;
        for m in 0..self.muscles.len() {
            data.lengths[m] = self.path_length(data, m, true)?;
            self.fold_gradient(data, m);
        }
        Ok(&data.moment_arms)
    }

    /// Lengthening speeds (m/s) at `q`, `qdot`: dL/dt = −Σ_k r_k q̇_k over independent
    /// coordinates. Also leaves lengths and moment arms in `data`.
    pub fn lengthening_speeds(
        &self,
        data: &mut PathData,
        q: &[f64],
        qdot: &[f64],
    ) -> Result<Vec<f64>> {
        self.check("speeds", qdot)?;
        self.moment_arms(data, q)?;
        let mut v = vec![0.0; self.nmuscle()];
        for (m, vm) in v.iter_mut().enumerate() {
            for (k, qd) in qdot.iter().enumerate() {
                if !self.is_dependent(k) {
                    *vm -= data.moment_arms[(m, k)] * qd;
                }
            }
        }
        Ok(v)
    }

    /// From `data.grad` (∂L/∂q, skeleton order) to row m of the moment-arm matrix.
    fn fold_gradient(&self, data: &mut PathData, m: usize) {
        for k in 0..self.ncoord() {
            data.moment_arms[(m, k)] = -data.grad[self.q_index[k]];
        }
        // dependents move with their independent coordinate; process in reverse
        // dependency order so chains fold completely
        for c in self.couplers.iter().rev() {
            let d1 = c.f.eval(data.q[c.independent]).1;
            let dep = data.moment_arms[(m, c.dependent)];
            data.moment_arms[(m, c.independent)] += d1 * dep;
        }
        // a dependent coordinate's moment arm is taken along the constraint, as OpenSim's
        // MomentArmSolver does: −dL/dq_d = r_i / f′ (zero where f′ = 0)
        for c in &self.couplers {
            let d1 = c.f.eval(data.q[c.independent]).1;
            data.moment_arms[(m, c.dependent)] = if d1.abs() > 1e-12 {
                data.moment_arms[(m, c.independent)] / d1
            } else {
                0.0
            };
        }
    }

    /// Length of muscle m; with `gradient`, leaves ∂L/∂q (skeleton order) in `data.grad`.
    fn path_length(&self, data: &mut PathData, m: usize, gradient: bool) -> Result<f64> {
        let def = &self.muscles[m];
        data.pts.clear();
        data.pt_body.clear();
        data.pt_moving.clear();
        let mut mask = 0u64;
        for (i, p) in def.points.iter().enumerate() {
            let local = match &p.kind {
                PointKind::Fixed => p.local,
                PointKind::Conditional { coordinate, range } => {
                    let v = data.q[*coordinate];
                    if v < range[0] || v > range[1] {
                        continue;
                    }
                    p.local
                }
                PointKind::Moving(c) => {
                    let mut l = p.local;
                    for (k, f) in c.iter().enumerate() {
                        if let Some((coord, f)) = f {
                            l[k] = f.eval(data.q[*coord]).0;
                        }
                    }
                    data.pt_moving.push(data.pts.len());
                    l
                }
            };
            if i < 64 {
                mask |= 1 << i;
            }
            data.pts
                .push((data.world_from_body[p.body] * nalgebra::Point3::from(local)).coords);
            data.pt_body.push(i);
        }
        let n = data.pts.len();
        if n < 2 {
            return Err(MusculoskeletalError::InvalidInput {
                what: format!("muscle `{}`", def.name),
                message: format!("only {n} path point(s) active at this pose"),
            });
        }
        // straight segments, or the wrapped path
        let active_wraps: Vec<usize> = (0..def.wraps.len())
            .filter(|&w| self.wraps[def.wraps[w].0].active)
            .collect();
        let mut g: Vec<Vector3<f64>> = vec![Vector3::zeros(); n];
        let mut obstacle_grad: Vec<(usize, Vector6<f64>)> = Vec::new();
        let straight = active_wraps.is_empty()
            || (0..def.wraps.len()).all(|w| !self.wraps[def.wraps[w].0].active);
        let length = if !def.wraps.is_empty() && data.wrap_mode == WrapMode::OpenSim {
            self.classic_length(data, m, n, &mut g, &mut obstacle_grad)?
        } else if straight {
            let mut l = 0.0;
            for i in 0..n - 1 {
                let d = data.pts[i + 1] - data.pts[i];
                let len = d.norm();
                if len > 0.0 {
                    let u = d / len;
                    g[i] -= u;
                    g[i + 1] += u;
                }
                l += len;
            }
            l
        } else {
            // spans: each wrap goes on the first segment of its range (OpenSim's ranges in
            // the models we read cover one segment, or the wire meets the obstacle on one)
            let mut spans: Vec<Vec<usize>> = vec![Vec::new(); n - 1];
            let mut key = mask;
            let mut used = Vec::with_capacity(active_wraps.len());
            for &w in &active_wraps {
                let (obj, range, _) = def.wraps[w];
                // OpenSim: no wrap over an obstacle that contains an end of the segment
                if let Some(span) = self.wrap_span(data, def, obj, range, n) {
                    spans[span].push(used.len());
                    key = key
                        .wrapping_mul(1_000_003)
                        .wrapping_add((span as u64) << 8 | w as u64);
                    used.push(w);
                }
            }
            let active_wraps = used;
            let obstacles: Vec<wrapping::Obstacle> = active_wraps
                .iter()
                .map(|&w| self.wraps[def.wraps[w].0].obstacle.clone())
                .collect();
            let poses: Vec<SE3> = active_wraps
                .iter()
                .map(|&w| {
                    let o = &self.wraps[def.wraps[w].0];
                    let x = data.world_from_body[o.body] * o.body_from_obstacle;
                    SE3::from_isometry(&x)
                })
                .collect();
            let cache = &mut data.caches[m];
            let entry = match cache.entry(key) {
                std::collections::hash_map::Entry::Occupied(e) => e.into_mut(),
                std::collections::hash_map::Entry::Vacant(v) => {
                    let path =
                        WirePath::new(def.name.clone(), obstacles, spans).map_err(|source| {
                            MusculoskeletalError::Wrap {
                                muscle: def.name.clone(),
                                source,
                            }
                        })?;
                    let wd = WrapData::new(&path);
                    v.insert((path, wd))
                }
            };
            let (path, wd) = entry;
            // a warm start from a distant pose can fail where a cold start succeeds
            let l = match wrapping::solve_path(path, wd, &data.pts, &poses, &data.settings) {
                Ok(l) => l,
                Err(_) => {
                    wd.reset();
                    wrapping::solve_path(path, wd, &data.pts, &poses, &data.settings).map_err(
                        |source| MusculoskeletalError::Wrap {
                            muscle: def.name.clone(),
                            source,
                        },
                    )?
                }
            };
            if gradient {
                g.copy_from_slice(&wd.dlen_dpoint);
                for (slot, &w) in active_wraps.iter().enumerate() {
                    obstacle_grad.push((def.wraps[w].0, wd.dlen_dobstacle[slot]));
                }
            }
            l
        };
        if !length.is_finite() {
            return Err(MusculoskeletalError::InvalidInput {
                what: format!("muscle `{}`", def.name),
                message: format!("path length is {length}"),
            });
        }
        if gradient {
            self.length_gradient(data, m, &g, &obstacle_grad);
        }
        Ok(length)
    }

    /// Length by OpenSim's classic wrapping; fills the point and obstacle gradients.
    fn classic_length(
        &self,
        data: &mut PathData,
        m: usize,
        n: usize,
        g: &mut [Vector3<f64>],
        obstacle_grad: &mut Vec<(usize, Vector6<f64>)>,
    ) -> Result<f64> {
        let def = &self.muscles[m];
        let cache = &mut data.classic[m];
        if cache.obstacles.len() != def.wraps.len() {
            cache.obstacles = def
                .wraps
                .iter()
                .map(|&(obj, _, method)| {
                    let o = &self.wraps[obj];
                    ClassicObstacle {
                        name: o.name.clone(),
                        shape: o.classic.0,
                        quadrant: o.classic.1,
                        method,
                        world_from_obstacle: Isometry3::identity(),
                        active: o.active,
                    }
                })
                .collect();
        }
        cache.wraps.clear();
        cache.obstacle_bodies.clear();
        for (i, &(obj, range, _)) in def.wraps.iter().enumerate() {
            let o = &self.wraps[obj];
            cache.obstacles[i].world_from_obstacle =
                data.world_from_body[o.body] * o.body_from_obstacle;
            cache.obstacle_bodies.push(self.mobilized[o.body]);
            // first and last active point within OpenSim's 1-based range
            let (lo, hi) = wrap_range(range, def.points.len());
            let first = data.pt_body.iter().position(|&p| p >= lo && p <= hi);
            let last = data.pt_body.iter().rposition(|&p| p >= lo && p <= hi);
            let (first, last) = match (first, last) {
                (Some(f), Some(l)) => (f, l),
                _ => (1, 0), // no active point in range: OpenSim stops wrapping here
            };
            cache.wraps.push(ClassicWrap {
                obstacle: i,
                first,
                last,
            });
        }
        cache.point_bodies.clear();
        cache.point_bodies.extend(
            data.pt_body
                .iter()
                .map(|&p| self.mobilized[def.points[p].body]),
        );
        cache
            .state
            .set_bodies(&cache.point_bodies, &cache.obstacle_bodies);
        wrapping::classic_path_into(
            &data.pts,
            &cache.obstacles,
            &cache.wraps,
            &mut cache.state,
            &mut cache.out,
        )
        .map_err(|source| MusculoskeletalError::Wrap {
            muscle: def.name.clone(),
            source,
        })?;
        g[..n].copy_from_slice(&cache.out.dlen_dpoint[..n]);
        for (i, &(obj, _, _)) in def.wraps.iter().enumerate() {
            obstacle_grad.push((obj, cache.out.dlen_dobstacle[i]));
        }
        Ok(cache.out.length)
    }

    /// Which segment (index into the active points) a wrap applies to.
    fn wrap_span(
        &self,
        data: &PathData,
        def: &crate::model::MuscleDef,
        obj: usize,
        range: [i64; 2],
        n: usize,
    ) -> Option<usize> {
        let (lo, hi) = wrap_range(range, def.points.len());
        // active indices of the range ends
        let first = data.pt_body.iter().position(|&i| i >= lo).unwrap_or(0);
        let last = data.pt_body.iter().rposition(|&i| i <= hi).unwrap_or(n - 1);
        let o = &self.wraps[obj];
        let x = data.world_from_body[o.body] * o.body_from_obstacle;
        let local = |i: usize| x.inverse_transform_point(&data.pts[i].into()).coords;
        let outside = |s: usize| {
            point_clearance(&o.obstacle.surface, &local(s)) > 0.0
                && point_clearance(&o.obstacle.surface, &local(s + 1)) > 0.0
        };
        if last <= first + 1 {
            let s = first.min(n - 2);
            return outside(s).then_some(s);
        }
        // several segments: the first one the straight wire passes through (OpenSim's
        // "mandatory wrap"), else the one passing closest to the obstacle
        let mut best: Option<(f64, usize)> = None;
        for s in first..last {
            if !outside(s) {
                continue;
            }
            let clearance = segment_clearance(&o.obstacle.surface, &local(s), &local(s + 1));
            if clearance < 0.0 {
                return Some(s);
            }
            if best.is_none_or(|b| clearance < b.0) {
                best = Some((clearance, s));
            }
        }
        best.map(|b| b.1)
    }

    /// Accumulates ∂L/∂q (skeleton order) from point and obstacle gradients.
    fn length_gradient(
        &self,
        data: &mut PathData,
        m: usize,
        g: &[Vector3<f64>],
        og: &[(usize, Vector6<f64>)],
    ) {
        let def = &self.muscles[m];
        data.grad.iter_mut().for_each(|x| *x = 0.0);
        for &b in &data.touched {
            data.wrench_f[b] = Vector3::zeros();
            data.wrench_m[b] = Vector3::zeros();
        }
        data.touched.clear();
        let add = |data: &mut PathData, b: usize, f: Vector3<f64>, mo: Vector3<f64>| {
            if b == 0 {
                return;
            }
            if !data.touched.contains(&b) {
                data.touched.push(b);
            }
            data.wrench_f[b] += f;
            data.wrench_m[b] += mo;
        };
        for (i, gi) in g.iter().enumerate() {
            let b = def.points[data.pt_body[i]].body;
            let p = data.pts[i];
            add(data, b, *gi, p.cross(gi));
        }
        for (obj, gw) in og {
            let o = &self.wraps[*obj];
            let c = (data.world_from_body[o.body] * o.body_from_obstacle)
                .translation
                .vector;
            let gv: Vector3<f64> = gw.fixed_rows::<3>(0).into();
            let gw_: Vector3<f64> = gw.fixed_rows::<3>(3).into();
            add(data, o.body, gv, c.cross(&gv) + gw_);
        }
        let dof_parent = self.skeleton.dof_parent();
        let jac = &data.sk.jacobian;
        for t in 0..data.touched.len() {
            let b = data.touched[t];
            let (f, mo) = (data.wrench_f[b], data.wrench_m[b]);
            let mut j = self.last_dof[b];
            while j != NO_DOF {
                let col = jac.column(j);
                data.grad[j] += col[0] * f.x
                    + col[1] * f.y
                    + col[2] * f.z
                    + col[3] * mo.x
                    + col[4] * mo.y
                    + col[5] * mo.z;
                j = dof_parent[j];
            }
        }
        // moving points: their location also changes with their coordinates
        for &i in &data.pt_moving {
            let p = &def.points[data.pt_body[i]];
            if let PointKind::Moving(c) = &p.kind {
                let r = data.world_from_body[p.body].rotation;
                for (k, f) in c.iter().enumerate() {
                    if let Some((coord, f)) = f {
                        let d = f.eval(data.q[*coord]).1;
                        let dl = r * Vector3::ith(k, d);
                        data.grad[self.q_index[*coord]] += g[i].dot(&dl);
                    }
                }
            }
        }
    }
}

/// OpenSim's 1-based PathWrap `range` (−1 or 0: the path end) as 0-based, inclusive indices
/// into a path of `npts` points.
pub(crate) fn wrap_range(range: [i64; 2], npts: usize) -> (usize, usize) {
    let last = npts as i64 - 1;
    let lo = if range[0] < 1 {
        0
    } else {
        (range[0] - 1).min(last)
    };
    let hi = if range[1] < 1 {
        last
    } else {
        (range[1] - 1).min(last)
    };
    (lo as usize, hi as usize)
}

/// Signed clearance of a point from a surface (obstacle frame): negative inside.
fn point_clearance(s: &wrapping::Surface, a: &Vector3<f64>) -> f64 {
    segment_clearance(s, a, a)
}

/// Signed clearance of segment a–b from a surface (obstacle frame): negative if the segment
/// enters it. Sphere, cylinder and ellipsoid in closed form; torus by sampling.
fn segment_clearance(s: &wrapping::Surface, a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    use wrapping::Surface;
    let closest = |a: Vector3<f64>, b: Vector3<f64>| -> Vector3<f64> {
        let d = b - a;
        let t = if d.norm_squared() > 0.0 {
            (-a.dot(&d) / d.norm_squared()).clamp(0.0, 1.0)
        } else {
            0.0
        };
        a + d * t
    };
    match s {
        Surface::Sphere { radius } => closest(*a, *b).norm() - radius,
        Surface::Cylinder { radius } => {
            let (a2, b2) = (Vector3::new(a.x, a.y, 0.0), Vector3::new(b.x, b.y, 0.0));
            closest(a2, b2).norm() - radius
        }
        Surface::Ellipsoid { semi_axes } => {
            let sa = a.component_div(semi_axes);
            let sb = b.component_div(semi_axes);
            (closest(sa, sb).norm() - 1.0) * semi_axes.min()
        }
        other => (0..=64)
            .map(|k| other.clearance(&(a + (b - a) * (k as f64 / 64.0))))
            .fold(f64::INFINITY, f64::min),
    }
}
