//! The per-frame least-squares problem, its workspace and the frame-by-frame driver.

use std::path::PathBuf;

use nalgebra::{DMatrix, DVector, Vector3};
use serde::{Deserialize, Serialize};

use super::BadFrame;
use super::setup::{CoordinateTarget, IkTaskSet, task_error};
use crate::error::{MusculoskeletalError, Result};
use crate::model::Model;
use crate::motion::{GcvSpline, MarkerData, Smoothing, Storage};

/// No free variable (a locked coordinate, or one coupled to a locked one).
const NONE: usize = usize::MAX;

/// Solver settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct IkOptions {
    /// OpenSim's `accuracy`: a frame has converged when no coordinate moves by more than
    /// `1e-3 × accuracy` (rad or m) in a Gauss–Newton step.
    pub accuracy: f64,
    /// First and last time (s); clipped to the marker data, then the nearest frames are taken
    /// (OpenSim's rule).
    pub time_range: (f64, f64),
    /// Iteration limit per frame; a frame that does not converge within it is a bad frame.
    pub max_iterations: usize,
    /// What to do with a bad frame.
    pub on_bad_frame: BadFrame,
}

impl Default for IkOptions {
    fn default() -> Self {
        IkOptions {
            accuracy: 1e-5,
            time_range: (f64::NEG_INFINITY, f64::INFINITY),
            max_iterations: 500,
            on_bad_frame: BadFrame::Fail,
        }
    }
}

/// A model marker tracked against a `.trc` column.
#[derive(Debug, Clone)]
struct TrackedMarker {
    name: String,
    /// Skeleton body (0 = ground).
    body: usize,
    /// Location in the body's joint frame M (m).
    local: Vector3<f64>,
    weight: f64,
    /// Skeleton velocity indices supporting the body.
    chain: Vec<usize>,
}

#[derive(Debug, Clone)]
enum Target {
    Constant(f64),
    Spline(Box<GcvSpline>),
}

#[derive(Debug, Clone)]
struct TrackedCoordinate {
    coordinate: usize,
    sqrt_weight: f64,
    target: Target,
}

/// An inverse-kinematics problem: the tracked markers with their weights and observations,
/// the coordinate tasks, the free coordinates and their bounds. Built once per trial
/// ([`IkProblem::new`]); frames are solved with an [`IkData`] workspace.
#[derive(Debug, Clone)]
pub struct IkProblem {
    model_name: String,
    ncoord: usize,
    markers: Vec<TrackedMarker>,
    tasks: Vec<TrackedCoordinate>,
    /// Free variable → coordinate.
    vars: Vec<usize>,
    /// Coordinate → free variable (`NONE` for locked and dependent ones).
    var_of: Vec<usize>,
    /// Structural root variable of each coordinate (through couplers), `NONE` if fixed.
    root_of: Vec<usize>,
    lower: Vec<f64>,
    upper: Vec<f64>,
    /// Skeleton velocity index → coordinate.
    coord_of_dof: Vec<usize>,
    /// Per variable: the markers that move with it.
    observers: Vec<Vec<usize>>,
    /// Per variable: whether a weighted coordinate task acts on it.
    has_task: Vec<bool>,
    /// Frame data: time, `.trc` frame number, observations (nframe × nmarker).
    times: Vec<f64>,
    frame_numbers: Vec<i64>,
    observed: Vec<Option<Vector3<f64>>>,
    source: PathBuf,
    unobserved: Vec<String>,
}

/// Reusable workspace for one [`IkProblem`] on one [`Model`]: allocated once, nothing in the
/// per-frame loop allocates.
#[derive(Debug, Clone)]
pub struct IkData {
    sk: skeleton::Data,
    qsk: DVector<f64>,
    q: Vec<f64>,
    deriv: Vec<f64>,
    z: Vec<f64>,
    z_trial: Vec<f64>,
    /// Residual scale per marker (√(w/W), 0 when missing) and its observation.
    scale: Vec<f64>,
    obs: Vec<Vector3<f64>>,
    targets: Vec<f64>,
    r: DVector<f64>,
    j: DMatrix<f64>,
    r_trial: DVector<f64>,
    j_trial: DMatrix<f64>,
    h: DMatrix<f64>,
    g: DVector<f64>,
    free: Vec<usize>,
    system: Vec<f64>,
    step: Vec<f64>,
}

/// Marker errors of one solved frame, as OpenSim logs them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FrameErrors {
    /// Frame time (s).
    pub time: f64,
    /// `Frame#` in the `.trc`.
    pub frame_number: i64,
    /// Σ |xₘ − oₘ|² over the markers observed in the frame (m²).
    pub total_squared_error: f64,
    /// √(total / number of markers in use) — OpenSim's definition, in which a marker missing in
    /// the frame counts with zero error (m).
    pub rms: f64,
    /// Largest marker error (m).
    pub max: f64,
    /// The marker with the largest error.
    pub worst_marker: Option<String>,
    /// The weighted objective f(q) at the solution (m² for the marker part).
    pub objective: f64,
    /// Gauss–Newton iterations taken.
    pub iterations: usize,
}

/// A marker missing (blank or NaN) in a frame, dropped for that frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MissingMarker {
    /// Frame time (s).
    pub time: f64,
    /// `Frame#` in the `.trc`.
    pub frame_number: i64,
    /// Marker name.
    pub marker: String,
}

/// A frame left out under [`BadFrame::Skip`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SkippedFrame {
    /// Frame time (s).
    pub time: f64,
    /// `Frame#` in the `.trc`.
    pub frame_number: i64,
    /// Why it could not be solved.
    pub reason: String,
}

/// The result of [`solve`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IkSolution {
    /// `Coordinates`: time + every model coordinate in model order, rotations in degrees
    /// (`inDegrees=yes`), translations in metres — OpenSim's `.mot` layout.
    pub coordinates: Storage,
    /// Marker errors per solved frame.
    pub frames: Vec<FrameErrors>,
    /// Frames left out (only under [`BadFrame::Skip`]).
    pub skipped: Vec<SkippedFrame>,
    /// Markers dropped for single frames because the `.trc` has no position there.
    pub missing: Vec<MissingMarker>,
    /// Free coordinates that no marker and no coordinate task moves (held at their initial
    /// value, as OpenSim leaves them).
    pub unobserved: Vec<String>,
    /// Names of the markers in use, in `.trc` order.
    pub markers: Vec<String>,
}

impl IkSolution {
    /// OpenSim's `<name>_ik_marker_errors.sto` table: `total_squared_error`,
    /// `marker_error_RMS`, `marker_error_max` per solved frame.
    ///
    /// # Errors
    /// None in practice (the values are finite); [`MusculoskeletalError::Motion`] otherwise.
    pub fn marker_errors(&self) -> Result<Storage> {
        let time = self.frames.iter().map(|f| f.time).collect();
        let values = self
            .frames
            .iter()
            .flat_map(|f| [f.total_squared_error, f.rms, f.max])
            .collect();
        Ok(Storage::new(
            "Model Marker Errors from IK",
            vec![
                "total_squared_error".into(),
                "marker_error_RMS".into(),
                "marker_error_max".into(),
            ],
            time,
            values,
            false,
        )?)
    }
}

/// Why a frame could not be solved.
enum FrameFailure {
    Bad(String),
    Error(MusculoskeletalError),
}

impl From<MusculoskeletalError> for FrameFailure {
    fn from(e: MusculoskeletalError) -> Self {
        FrameFailure::Error(e)
    }
}

impl From<skeleton::SkeletonError> for FrameFailure {
    fn from(e: skeleton::SkeletonError) -> Self {
        FrameFailure::Error(e.into())
    }
}

impl IkProblem {
    /// Builds the problem of tracking `markers` with `model` under `tasks` (OpenSim's rules):
    /// with at least one applied marker task only those markers are tracked, at their weights;
    /// with none, every `.trc` marker the model has, at weight 1. Applied coordinate tasks
    /// add `weight · (q − target)² / 2`; `from_file` targets come from `coordinates` (degrees
    /// converted when the file says `inDegrees=yes`), splined as OpenSim does (quintic GCV,
    /// error variance 0). Tasks on locked coordinates are dropped (the coordinate is held).
    ///
    /// # Errors
    /// A task naming a marker the model or the `.trc` lacks, or an unknown coordinate
    /// ([`MusculoskeletalError::Element`] naming the setup file, line and task; or
    /// [`MusculoskeletalError::UnknownReference`] naming the `.trc`); a `from_file` task without
    /// a coordinate file or without its column; no marker to track; an empty `.trc`.
    pub fn new(
        model: &Model,
        markers: &MarkerData,
        tasks: &IkTaskSet,
        coordinates: Option<&Storage>,
    ) -> Result<IkProblem> {
        let trc_name = markers
            .source
            .clone()
            .unwrap_or_else(|| PathBuf::from("<markers>"));
        if markers.nframe() == 0 {
            return Err(MusculoskeletalError::InvalidInput {
                what: trc_name.display().to_string(),
                message: "the marker file has no frames".into(),
            });
        }
        let desc = model.description();
        let sk = model.skeleton();
        // markers: (trc column, model marker, weight), in .trc order
        let applied: Vec<_> = tasks.markers.iter().filter(|t| t.apply).collect();
        let mut chosen: Vec<(usize, usize, f64)> = Vec::new();
        if applied.is_empty() {
            for (col, name) in markers.marker_names.iter().enumerate() {
                if let Some(m) = desc.markers.iter().position(|d| &d.name == name) {
                    chosen.push((col, m, 1.0));
                }
            }
        } else {
            for t in &applied {
                let Some(m) = desc.markers.iter().position(|d| d.name == t.name) else {
                    return Err(task_error(
                        tasks,
                        "IKMarkerTask",
                        &t.name,
                        t.line,
                        format!("model `{}` has no marker `{}`", desc.name, t.name),
                    ));
                };
                let Some(col) = markers.marker_index(&t.name) else {
                    return Err(match &tasks.source {
                        Some(_) => task_error(
                            tasks,
                            "IKMarkerTask",
                            &t.name,
                            t.line,
                            format!(
                                "marker file {} has no marker `{}`",
                                trc_name.display(),
                                t.name
                            ),
                        ),
                        None => MusculoskeletalError::UnknownReference {
                            context: trc_name.display().to_string(),
                            kind: "marker",
                            name: t.name.clone(),
                        },
                    });
                };
                if !chosen.iter().any(|c| c.0 == col) {
                    chosen.push((col, m, t.weight));
                }
            }
            chosen.sort_by_key(|c| c.0);
        }
        if chosen.is_empty() {
            return Err(MusculoskeletalError::InvalidInput {
                what: trc_name.display().to_string(),
                message: format!("no marker of the file is a marker of model `{}`", desc.name),
            });
        }
        // degrees of freedom
        let nc = model.ncoord();
        let mut coord_of_dof = vec![NONE; sk.nv()];
        for k in 0..nc {
            coord_of_dof[model.skeleton_index(k)] = k;
        }
        let mut var_of = vec![NONE; nc];
        let mut vars = Vec::new();
        let (mut lower, mut upper) = (Vec::new(), Vec::new());
        for (k, c) in model.coordinates().iter().enumerate() {
            if c.locked || model.is_dependent(k) {
                continue;
            }
            var_of[k] = vars.len();
            vars.push(k);
            let (lo, hi) = if c.clamped {
                (c.range[0].min(c.range[1]), c.range[0].max(c.range[1]))
            } else {
                (f64::NEG_INFINITY, f64::INFINITY)
            };
            lower.push(lo);
            upper.push(hi);
        }
        let mut root_of = var_of.clone();
        for cp in &model.couplers {
            root_of[cp.dependent] = root_of[cp.independent];
        }
        let mut tracked = Vec::with_capacity(chosen.len());
        let mut observed = Vec::with_capacity(markers.nframe() * chosen.len());
        for i in 0..markers.nframe() {
            for &(col, _, _) in &chosen {
                observed.push(markers.position(i, col));
            }
        }
        for &(_, m, weight) in &chosen {
            let d = &desc.markers[m];
            let body = model.body_index(&d.body).ok_or_else(|| {
                MusculoskeletalError::UnknownReference {
                    context: format!("marker `{}`", d.name),
                    kind: "body",
                    name: d.body.clone(),
                }
            })?;
            let p = Vector3::from(d.location);
            let (local, chain) = if body == 0 {
                (p, Vec::new())
            } else {
                let mut chain = Vec::new();
                let mut b = body;
                while b != 0 {
                    let iv = sk.idx_v(b);
                    chain.extend(iv..iv + sk.joint(b).nv());
                    b = sk.parent(b);
                }
                (sk.body_from_joint(body).inverse().act_point(&p), chain)
            };
            tracked.push(TrackedMarker {
                name: d.name.clone(),
                body,
                local,
                weight,
                chain,
            });
        }
        // coordinate tasks
        let mut table = coordinates.cloned();
        if let Some(t) = table.as_mut() {
            t.convert_degrees_to_radians(|l| {
                model
                    .coordinate_index(l)
                    .is_some_and(|k| model.is_rotational(k))
            });
        }
        let mut ctasks = Vec::new();
        for t in tasks.coordinates.iter().filter(|t| t.apply) {
            let Some(k) = model.coordinate_index(&t.name) else {
                return Err(task_error(
                    tasks,
                    "IKCoordinateTask",
                    &t.name,
                    t.line,
                    format!("model `{}` has no coordinate `{}`", desc.name, t.name),
                ));
            };
            let target = match t.target {
                CoordinateTarget::DefaultValue => {
                    Target::Constant(model.coordinates()[k].default_value)
                }
                CoordinateTarget::ManualValue(v) => Target::Constant(v),
                CoordinateTarget::FromFile => {
                    let Some(table) = table.as_ref() else {
                        return Err(task_error(
                            tasks,
                            "IKCoordinateTask",
                            &t.name,
                            t.line,
                            "value_type is from_file but the setup names no coordinate_file".into(),
                        ));
                    };
                    let Some(col) = table.coordinate_column(&t.name) else {
                        return Err(MusculoskeletalError::UnknownReference {
                            context: table.source().map_or_else(
                                || table.name().to_string(),
                                |p| p.display().to_string(),
                            ),
                            kind: "coordinate column",
                            name: t.name.clone(),
                        });
                    };
                    let y: Vec<f64> = table.column(col).collect();
                    let spline = GcvSpline::fit(5, table.time(), &y, Smoothing::ErrorVariance(0.0))
                        .map_err(|e| MusculoskeletalError::InvalidInput {
                            what: format!("coordinate task `{}`", t.name),
                            message: e.to_string(),
                        })?;
                    Target::Spline(Box::new(spline))
                }
            };
            if root_of[k] == NONE {
                continue; // a locked coordinate is held; its task cannot act
            }
            ctasks.push(TrackedCoordinate {
                coordinate: k,
                sqrt_weight: t.weight.sqrt(),
                target,
            });
        }
        // which markers and tasks move each variable
        let nv = vars.len();
        let mut observers = vec![Vec::new(); nv];
        for (mi, m) in tracked.iter().enumerate() {
            for &c in &m.chain {
                let k = coord_of_dof[c];
                if k != NONE && root_of[k] != NONE && !observers[root_of[k]].contains(&mi) {
                    observers[root_of[k]].push(mi);
                }
            }
        }
        let mut has_task = vec![false; nv];
        for t in &ctasks {
            if t.sqrt_weight > 0.0 {
                has_task[root_of[t.coordinate]] = true;
            }
        }
        let unobserved = (0..nv)
            .filter(|&v| !has_task[v] && observers[v].iter().all(|&m| tracked[m].weight <= 0.0))
            .map(|v| model.coordinates()[vars[v]].name.clone())
            .collect();
        Ok(IkProblem {
            model_name: desc.name.clone(),
            ncoord: nc,
            markers: tracked,
            tasks: ctasks,
            vars,
            var_of,
            root_of,
            lower,
            upper,
            coord_of_dof,
            observers,
            has_task,
            times: markers.time.clone(),
            frame_numbers: markers.frame_numbers.clone(),
            observed,
            source: trc_name,
            unobserved,
        })
    }

    /// Names of the tracked markers, in `.trc` order.
    pub fn marker_names(&self) -> impl Iterator<Item = &str> {
        self.markers.iter().map(|m| m.name.as_str())
    }

    /// Weights of the tracked markers, in the order of [`IkProblem::marker_names`].
    pub fn marker_weights(&self) -> impl Iterator<Item = f64> + '_ {
        self.markers.iter().map(|m| m.weight)
    }

    /// Number of tracked markers.
    pub fn nmarker(&self) -> usize {
        self.markers.len()
    }

    /// Frame times of the marker data (s).
    pub fn times(&self) -> &[f64] {
        &self.times
    }

    /// Names of the free coordinates (not locked, not dependent), the unknowns.
    pub fn free_coordinates<'m>(&self, model: &'m Model) -> impl Iterator<Item = &'m str> {
        self.vars
            .iter()
            .map(move |&k| model.coordinates()[k].name.as_str())
    }

    /// The frames `[first, last]` that `time_range` selects: clipped to the data, then the
    /// nearest frames (ties to the later one), as OpenSim's tool does.
    ///
    /// # Errors
    /// [`MusculoskeletalError::InvalidInput`] when the range ends before the data starts or
    /// starts after it ends, or is not ordered.
    pub fn frame_range(&self, time_range: (f64, f64)) -> Result<(usize, usize)> {
        let t = &self.times;
        let (first, last) = (t[0], t[t.len() - 1]);
        let start = time_range.0.max(first);
        let end = time_range.1.min(last);
        if time_range.0.is_nan() || time_range.1.is_nan() || end < start {
            return Err(MusculoskeletalError::InvalidInput {
                what: format!("{}: time range", self.source.display()),
                message: format!(
                    "{} .. {} s selects no frame of the data ({} .. {} s)",
                    time_range.0, time_range.1, first, last
                ),
            });
        }
        let nearest = |x: f64| {
            let i = t.partition_point(|&v| v < x);
            if i == t.len() {
                t.len() - 1
            } else if i == 0 || t[i] - x <= x - t[i - 1] {
                i
            } else {
                i - 1
            }
        };
        Ok((nearest(start), nearest(end)))
    }

    fn check_model(&self, model: &Model) -> Result<()> {
        if model.ncoord() != self.ncoord || model.description().name != self.model_name {
            return Err(MusculoskeletalError::InvalidInput {
                what: format!("model `{}`", model.description().name),
                message: format!(
                    "the problem was built for model `{}` ({} coordinates)",
                    self.model_name, self.ncoord
                ),
            });
        }
        Ok(())
    }

    /// Sets `d.q` from `z` (fixed coordinates from `base`), couplers applied, and the
    /// derivative of each coordinate with respect to its root variable.
    fn pose(&self, model: &Model, d: &mut IkData, base: &[f64], z: &[f64]) {
        d.q.copy_from_slice(base);
        for (v, &k) in self.vars.iter().enumerate() {
            d.q[k] = z[v];
        }
        for (k, dv) in d.deriv.iter_mut().enumerate() {
            *dv = if self.var_of[k] == NONE { 0.0 } else { 1.0 };
        }
        for cp in &model.couplers {
            let (value, slope, _) = cp.f.eval(d.q[cp.independent]);
            d.q[cp.dependent] = value;
            d.deriv[cp.dependent] = slope * d.deriv[cp.independent];
        }
        for (k, &v) in d.q.iter().enumerate() {
            d.qsk[model.skeleton_index(k)] = v;
        }
    }

    /// Residuals (and Jacobian) at `z` into the trial buffers; returns ½|r|².
    fn evaluate(&self, model: &Model, d: &mut IkData, base: &[f64], z: &[f64]) -> Result<f64> {
        self.pose(model, d, base, z);
        skeleton::compute_joint_jacobians(model.skeleton(), &mut d.sk, &d.qsk)?;
        d.j_trial.fill(0.0);
        for (mi, m) in self.markers.iter().enumerate() {
            let s = d.scale[mi];
            let row = 3 * mi;
            if s == 0.0 {
                for c in 0..3 {
                    d.r_trial[row + c] = 0.0;
                }
                continue;
            }
            let x = if m.body == 0 {
                m.local
            } else {
                d.sk.world_from_body[m.body].act_point(&m.local)
            };
            let e = (x - d.obs[mi]) * s;
            for c in 0..3 {
                d.r_trial[row + c] = e[c];
            }
            for &dof in &m.chain {
                let k = self.coord_of_dof[dof];
                if k == NONE {
                    continue;
                }
                let v = self.root_of[k];
                if v == NONE || d.deriv[k] == 0.0 {
                    continue;
                }
                let col = d.sk.jacobian.column(dof);
                let lin = Vector3::new(col[0], col[1], col[2]);
                let ang = Vector3::new(col[3], col[4], col[5]);
                let u = (lin + ang.cross(&x)) * (s * d.deriv[k]);
                for c in 0..3 {
                    d.j_trial[(row + c, v)] += u[c];
                }
            }
        }
        let base_row = 3 * self.markers.len();
        for (ti, t) in self.tasks.iter().enumerate() {
            let k = t.coordinate;
            let row = base_row + ti;
            d.r_trial[row] = t.sqrt_weight * (d.q[k] - d.targets[ti]);
            let v = self.root_of[k];
            if v != NONE {
                d.j_trial[(row, v)] += t.sqrt_weight * d.deriv[k];
            }
        }
        Ok(0.5 * d.r_trial.norm_squared())
    }

    /// Loads frame `i`'s observations and targets into `d`; returns the missing markers'
    /// indices count and the cause if the frame is ill-posed.
    fn load_frame(&self, d: &mut IkData, i: usize) -> Option<String> {
        let nm = self.markers.len();
        let mut wsum = 0.0;
        for (mi, m) in self.markers.iter().enumerate() {
            match self.observed[i * nm + mi] {
                Some(p) => {
                    d.obs[mi] = p;
                    wsum += m.weight;
                    d.scale[mi] = m.weight;
                }
                None => {
                    d.obs[mi] = Vector3::zeros();
                    d.scale[mi] = 0.0;
                }
            }
        }
        for s in d.scale.iter_mut() {
            *s = if wsum > 0.0 { (*s / wsum).sqrt() } else { 0.0 };
        }
        let t = self.times[i];
        for (ti, task) in self.tasks.iter().enumerate() {
            d.targets[ti] = match &task.target {
                Target::Constant(v) => *v,
                Target::Spline(s) => s.evaluate(0, t),
            };
        }
        if wsum <= 0.0 && !self.tasks.iter().any(|t| t.sqrt_weight > 0.0) {
            return Some("no tracked marker is observed in this frame".into());
        }
        // a coordinate some marker moves must still be moved by an observed one
        for (v, obs) in self.observers.iter().enumerate() {
            if self.has_task[v] || obs.is_empty() {
                continue;
            }
            let weighted: Vec<usize> = obs
                .iter()
                .copied()
                .filter(|&m| self.markers[m].weight > 0.0)
                .collect();
            if !weighted.is_empty() && weighted.iter().all(|&m| d.scale[m] == 0.0) {
                let names: Vec<&str> = weighted
                    .iter()
                    .map(|&m| self.markers[m].name.as_str())
                    .collect();
                return Some(format!(
                    "coordinate #{} is not determined: markers `{}` are all missing",
                    self.vars[v],
                    names.join("`, `")
                ));
            }
        }
        None
    }

    /// Weighted objective f(q) of frame `frame` at coordinates `q` (OpenSim order; free
    /// coordinates read from `q`, fixed ones too): the quantity the solver minimises.
    ///
    /// # Errors
    /// Wrong sizes, non-finite values, a frame out of range, a model other than the problem's.
    pub fn objective(
        &self,
        model: &Model,
        data: &mut IkData,
        frame: usize,
        q: &[f64],
    ) -> Result<f64> {
        self.check_model(model)?;
        model.check("coordinates", q)?;
        self.check_frame(frame)?;
        self.load_frame(data, frame);
        let z: Vec<f64> = self.vars.iter().map(|&k| q[k]).collect();
        self.evaluate(model, data, q, &z)
    }

    /// Model marker positions (world, m) at coordinates `q`, in the order of
    /// [`IkProblem::marker_names`].
    ///
    /// # Errors
    /// Wrong sizes or non-finite values; a model other than the problem's.
    pub fn marker_positions(
        &self,
        model: &Model,
        data: &mut IkData,
        q: &[f64],
    ) -> Result<Vec<Vector3<f64>>> {
        self.check_model(model)?;
        model.check("coordinates", q)?;
        let z: Vec<f64> = self.vars.iter().map(|&k| q[k]).collect();
        self.pose(model, data, q, &z);
        skeleton::forward_kinematics(model.skeleton(), &mut data.sk, &data.qsk)?;
        Ok(self
            .markers
            .iter()
            .map(|m| {
                if m.body == 0 {
                    m.local
                } else {
                    data.sk.world_from_body[m.body].act_point(&m.local)
                }
            })
            .collect())
    }

    fn check_frame(&self, frame: usize) -> Result<()> {
        if frame >= self.times.len() {
            return Err(MusculoskeletalError::InvalidInput {
                what: format!("{}: frame", self.source.display()),
                message: format!("index {frame} out of range ({} frames)", self.times.len()),
            });
        }
        Ok(())
    }

    /// Solves frame `frame`, warm-started from `q` (OpenSim order; locked coordinates keep
    /// their values in `q`), and leaves the solution in `q` (couplers applied). Returns the
    /// frame's marker errors.
    ///
    /// # Errors
    /// [`MusculoskeletalError::InvalidInput`] naming the `.trc`, the frame and its time when
    /// the frame is ill-posed (see [`BadFrame`]) or does not converge; wrong sizes.
    pub fn solve_frame(
        &self,
        model: &Model,
        data: &mut IkData,
        frame: usize,
        q: &mut [f64],
        options: &IkOptions,
    ) -> Result<FrameErrors> {
        self.check_model(model)?;
        model.check("coordinates", q)?;
        self.check_frame(frame)?;
        match self.solve_unchecked(model, data, frame, q, options) {
            Ok(e) => Ok(e),
            Err(FrameFailure::Error(e)) => Err(e),
            Err(FrameFailure::Bad(reason)) => Err(self.bad_frame(frame, &reason)),
        }
    }

    fn bad_frame(&self, frame: usize, reason: &str) -> MusculoskeletalError {
        MusculoskeletalError::InvalidInput {
            what: format!(
                "{}: frame {} (t = {} s)",
                self.source.display(),
                self.frame_numbers[frame],
                self.times[frame]
            ),
            message: reason.to_string(),
        }
    }

    fn name_coordinates(&self, model: &Model, reason: String) -> String {
        // "coordinate #k" → the coordinate's name
        match reason.strip_prefix("coordinate #") {
            Some(rest) => {
                let (num, tail) = rest.split_at(rest.find(' ').unwrap_or(rest.len()));
                match num.parse::<usize>() {
                    Ok(k) if k < model.ncoord() => {
                        format!("coordinate `{}`{}", model.coordinates()[k].name, tail)
                    }
                    _ => reason,
                }
            }
            None => reason,
        }
    }

    fn solve_unchecked(
        &self,
        model: &Model,
        d: &mut IkData,
        frame: usize,
        q: &mut [f64],
        options: &IkOptions,
    ) -> std::result::Result<FrameErrors, FrameFailure> {
        if let Some(reason) = self.load_frame(d, frame) {
            return Err(FrameFailure::Bad(self.name_coordinates(model, reason)));
        }
        let nv = self.vars.len();
        for (v, &k) in self.vars.iter().enumerate() {
            d.z[v] = q[k].clamp(self.lower[v], self.upper[v]);
        }
        let xtol = 1e-3 * options.accuracy;
        let mut z = std::mem::take(&mut d.z);
        let mut cost = self.evaluate(model, d, q, &z)?;
        std::mem::swap(&mut d.r, &mut d.r_trial);
        std::mem::swap(&mut d.j, &mut d.j_trial);
        d.h.gemm_tr(1.0, &d.j, &d.j, 0.0);
        d.g.gemv_tr(1.0, &d.j, &d.r, 0.0);
        let max_diag = (0..nv).map(|i| d.h[(i, i)]).fold(0.0, f64::max);
        let mut mu = 1e-9 * max_diag.max(1e-12);
        let mut nu = 2.0;
        let mut iterations = 0;
        let mut converged = nv == 0;
        while !converged && iterations < options.max_iterations {
            iterations += 1;
            // free set: variables not pinned at a bound by the gradient
            d.free.clear();
            for (v, &zv) in z.iter().enumerate() {
                let at_lower = zv <= self.lower[v] && d.g[v] > 0.0;
                let at_upper = zv >= self.upper[v] && d.g[v] < 0.0;
                if !(at_lower || at_upper) {
                    d.free.push(v);
                }
            }
            let gmax = d.free.iter().map(|&v| d.g[v].abs()).fold(0.0, f64::max);
            if gmax <= 1e-14 * (1.0 + cost) {
                converged = true;
                break;
            }
            let nf = d.free.len();
            let floor = 1e-12 * max_diag.max(1e-12);
            for (a, &va) in d.free.iter().enumerate() {
                for (b, &vb) in d.free.iter().enumerate() {
                    d.system[a * nf + b] = d.h[(va, vb)];
                }
                d.system[a * nf + a] += mu * d.h[(va, va)].max(floor);
                d.step[a] = -d.g[va];
            }
            if !cholesky_solve(&mut d.system[..nf * nf], &mut d.step[..nf], nf) {
                mu *= nu;
                nu *= 2.0;
                continue;
            }
            d.z_trial.copy_from_slice(&z);
            let mut step_max: f64 = 0.0;
            for (a, &v) in d.free.iter().enumerate() {
                let x = (z[v] + d.step[a]).clamp(self.lower[v], self.upper[v]);
                step_max = step_max.max((x - z[v]).abs());
                d.z_trial[v] = x;
            }
            if step_max <= xtol {
                converged = true;
                break;
            }
            // predicted decrease of the damped model for the (projected) step
            let mut pred = 0.0;
            for &v in &d.free {
                let dv = d.z_trial[v] - z[v];
                let mut hd = 0.0;
                for &w in &d.free {
                    hd += d.h[(v, w)] * (d.z_trial[w] - z[w]);
                }
                pred -= dv * (d.g[v] + 0.5 * hd);
            }
            let trial = std::mem::take(&mut d.z_trial);
            let cost_trial = self.evaluate(model, d, q, &trial);
            d.z_trial = trial;
            let cost_trial = cost_trial?;
            let actual = cost - cost_trial;
            if cost_trial.is_finite() && actual > 0.0 {
                let rho = if pred > 0.0 { actual / pred } else { 1.0 };
                std::mem::swap(&mut z, &mut d.z_trial);
                std::mem::swap(&mut d.r, &mut d.r_trial);
                std::mem::swap(&mut d.j, &mut d.j_trial);
                d.h.gemm_tr(1.0, &d.j, &d.j, 0.0);
                d.g.gemv_tr(1.0, &d.j, &d.r, 0.0);
                let stalled = actual <= 1e-15 * cost;
                cost = cost_trial;
                mu *= (1.0 - (2.0 * rho - 1.0).powi(3)).max(1.0 / 3.0);
                nu = 2.0;
                if stalled {
                    converged = true;
                }
            } else if actual == 0.0 || (actual < 0.0 && -actual <= 1e-15 * cost) {
                // no representable improvement: at the optimum to rounding
                converged = true;
            } else {
                mu *= nu;
                nu *= 2.0;
            }
        }
        d.z = z;
        if !converged {
            return Err(FrameFailure::Bad(format!(
                "no convergence in {} iterations (objective {cost:e})",
                options.max_iterations
            )));
        }
        if !cost.is_finite() {
            return Err(FrameFailure::Bad(format!("objective is {cost}")));
        }
        // the solution, couplers applied (d.q is the last evaluated pose, which may be a
        // rejected trial: pose again)
        let z = std::mem::take(&mut d.z);
        self.pose(model, d, q, &z);
        d.z = z;
        q.copy_from_slice(&d.q);
        skeleton::forward_kinematics(model.skeleton(), &mut d.sk, &d.qsk)?;
        let (mut total, mut max, mut worst) = (0.0, 0.0, None);
        for (mi, m) in self.markers.iter().enumerate() {
            if self.observed[frame * self.markers.len() + mi].is_none() {
                continue;
            }
            let x = if m.body == 0 {
                m.local
            } else {
                d.sk.world_from_body[m.body].act_point(&m.local)
            };
            let e2 = (x - d.obs[mi]).norm_squared();
            total += e2;
            if e2 > max {
                max = e2;
                worst = Some(mi);
            }
        }
        Ok(FrameErrors {
            time: self.times[frame],
            frame_number: self.frame_numbers[frame],
            total_squared_error: total,
            rms: (total / self.markers.len() as f64).sqrt(),
            max: max.sqrt(),
            worst_marker: worst.map(|m| self.markers[m].name.clone()),
            objective: cost,
            iterations,
        })
    }
}

/// In-place Cholesky solve of the SPD system `a x = b` (row-major n × n); `b` becomes x.
/// Returns false when `a` is not numerically positive definite.
fn cholesky_solve(a: &mut [f64], b: &mut [f64], n: usize) -> bool {
    if !optim::dense::cholesky_in_place(a, n, |_| 0.0) {
        return false;
    }
    optim::dense::cholesky_solve(a, n, b);
    true
}

impl IkData {
    /// A workspace for `problem` on `model`.
    pub fn new(model: &Model, problem: &IkProblem) -> IkData {
        let nv = problem.vars.len();
        let nm = problem.markers.len();
        let nres = 3 * nm + problem.tasks.len();
        IkData {
            sk: skeleton::Data::new(model.skeleton()),
            qsk: DVector::zeros(model.skeleton().nq()),
            q: vec![0.0; model.ncoord()],
            deriv: vec![0.0; model.ncoord()],
            z: vec![0.0; nv],
            z_trial: vec![0.0; nv],
            scale: vec![0.0; nm],
            obs: vec![Vector3::zeros(); nm],
            targets: vec![0.0; problem.tasks.len()],
            r: DVector::zeros(nres),
            j: DMatrix::zeros(nres, nv),
            r_trial: DVector::zeros(nres),
            j_trial: DMatrix::zeros(nres, nv),
            h: DMatrix::zeros(nv, nv),
            g: DVector::zeros(nv),
            free: Vec::with_capacity(nv),
            system: vec![0.0; nv * nv],
            step: vec![0.0; nv],
        }
    }
}

/// Solves every frame of `options.time_range` in time order, each warm-started from the
/// previous solution and the first from the model's default pose (clamped coordinates
/// clipped into range), as OpenSim's InverseKinematicsTool does. `progress` gets the fraction
/// done.
///
/// # Errors
/// Under [`BadFrame::Fail`], the first bad frame ([`MusculoskeletalError::InvalidInput`]
/// naming the `.trc`, the frame number, its time and the cause); a time range selecting no
/// frame; a model other than the problem's. Under [`BadFrame::Skip`], an error only when
/// every frame is bad.
pub fn solve(
    model: &Model,
    problem: &IkProblem,
    options: &IkOptions,
    progress: &dyn Fn(f64),
) -> Result<IkSolution> {
    problem.check_model(model)?;
    if !(options.accuracy > 0.0 && options.accuracy.is_finite()) {
        return Err(MusculoskeletalError::InvalidInput {
            what: "accuracy".into(),
            message: format!("{} is not a positive number", options.accuracy),
        });
    }
    let (first, last) = problem.frame_range(options.time_range)?;
    let mut data = IkData::new(model, problem);
    let mut q = model.default_coordinates();
    let mut good = q.clone();
    let nc = model.ncoord();
    let nframes = last - first + 1;
    let mut time = Vec::with_capacity(nframes);
    let mut values = Vec::with_capacity(nframes * nc);
    let mut frames = Vec::with_capacity(nframes);
    let mut skipped = Vec::new();
    let mut missing = Vec::new();
    let nm = problem.markers.len();
    for i in first..=last {
        for (mi, m) in problem.markers.iter().enumerate() {
            if problem.observed[i * nm + mi].is_none() {
                missing.push(MissingMarker {
                    time: problem.times[i],
                    frame_number: problem.frame_numbers[i],
                    marker: m.name.clone(),
                });
            }
        }
        match problem.solve_unchecked(model, &mut data, i, &mut q, options) {
            Ok(e) => {
                good.copy_from_slice(&q);
                time.push(problem.times[i]);
                for (k, &v) in q.iter().enumerate() {
                    values.push(if model.is_rotational(k) {
                        v.to_degrees()
                    } else {
                        v
                    });
                }
                frames.push(e);
            }
            Err(FrameFailure::Error(e)) => return Err(e),
            Err(FrameFailure::Bad(reason)) => {
                let reason = problem.name_coordinates(model, reason);
                if options.on_bad_frame == BadFrame::Fail {
                    return Err(problem.bad_frame(i, &reason));
                }
                skipped.push(SkippedFrame {
                    time: problem.times[i],
                    frame_number: problem.frame_numbers[i],
                    reason,
                });
                q.copy_from_slice(&good);
            }
        }
        let n = i - first + 1;
        if n.is_multiple_of(16) || n == nframes {
            progress(n as f64 / nframes as f64);
        }
    }
    if frames.is_empty() {
        let s = &skipped[0];
        return Err(MusculoskeletalError::InvalidInput {
            what: format!("{}", problem.source.display()),
            message: format!(
                "no frame could be solved; the first, frame {} (t = {} s): {}",
                s.frame_number, s.time, s.reason
            ),
        });
    }
    let labels = model.coordinates().iter().map(|c| c.name.clone()).collect();
    let coordinates = Storage::new("Coordinates", labels, time, values, true)?;
    Ok(IkSolution {
        coordinates,
        frames,
        skipped,
        missing,
        unobserved: problem.unobserved.clone(),
        markers: problem.markers.iter().map(|m| m.name.clone()).collect(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ik::{CoordinateTask, IkTaskSet};
    use crate::osim::MarkerDescription;

    /// The analytic Jacobian (skeleton joint Jacobian, custom-joint spline derivatives, coupler
    /// slopes) against central differences of the residuals, on the walk3d model: custom knees
    /// with spline translations and patellae whose coordinates are `CoordinateCouplerConstraint`
    /// dependents; a probe marker on the right patella and a task on its dependent coordinate
    /// exercise the coupler chain rule.
    #[test]
    fn jacobian_matches_central_differences() {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../assets/opensim/walk3d/subject_walk_scaled.osim"
        );
        let mut desc = crate::osim::import(path).unwrap();
        desc.markers.push(MarkerDescription {
            name: "patella_probe".into(),
            body: "patella_r".into(),
            location: [0.03, 0.02, 0.01],
            fixed: false,
        });
        let model = Model::new(desc).unwrap();
        let k_beta = model.coordinate_index("knee_angle_r_beta").unwrap();
        assert!(model.is_dependent(k_beta));
        let names: Vec<String> = model
            .description()
            .markers
            .iter()
            .map(|m| m.name.clone())
            .collect();
        let n = names.len();
        let trc = MarkerData {
            header: Vec::new(),
            data_rate: 100.0,
            units: "m".into(),
            marker_names: names.clone(),
            frame_numbers: vec![1],
            time: vec![0.0],
            positions: (0..n)
                .map(|i| Vector3::new(0.1 * (i as f64).sin(), 1.0, 0.05 * i as f64))
                .collect(),
            valid: vec![true; n],
            source: None,
        };
        let mut tasks = IkTaskSet::uniform(names.iter().map(String::as_str));
        for (i, t) in tasks.markers.iter_mut().enumerate() {
            t.weight = 1.0 + (i % 3) as f64;
        }
        for (name, weight, value) in [("knee_angle_r_beta", 4.0, 0.3), ("pelvis_tx", 2.0, 0.1)] {
            tasks.coordinates.push(CoordinateTask {
                name: name.into(),
                apply: true,
                weight,
                target: CoordinateTarget::ManualValue(value),
                line: 0,
            });
        }
        let problem = IkProblem::new(&model, &trc, &tasks, None).unwrap();
        let mut d = IkData::new(&model, &problem);
        assert!(problem.load_frame(&mut d, 0).is_none());
        let mut q = model.default_coordinates();
        for (k, v) in q.iter_mut().enumerate() {
            *v += 0.2 * ((k as f64) * 1.7).sin();
        }
        model.enforce_couplers(&mut q);
        let z: Vec<f64> = problem.vars.iter().map(|&k| q[k]).collect();
        problem.evaluate(&model, &mut d, &q, &z).unwrap();
        let j = d.j_trial.clone();
        let h = 1e-6;
        let mut worst: f64 = 0.0;
        for v in 0..z.len() {
            let mut zp = z.clone();
            zp[v] += h;
            problem.evaluate(&model, &mut d, &q, &zp).unwrap();
            let rp = d.r_trial.clone();
            zp[v] -= 2.0 * h;
            problem.evaluate(&model, &mut d, &q, &zp).unwrap();
            let fd = (rp - &d.r_trial) / (2.0 * h);
            worst = worst.max((fd - j.column(v)).amax());
        }
        assert!(
            worst < 1e-8,
            "analytic vs central-difference Jacobian: {worst}"
        );
        // the probe rows move with knee_angle_r through the coupler
        let probe = problem
            .marker_names()
            .position(|m| m == "patella_probe")
            .unwrap();
        let kv = problem.var_of[model.coordinate_index("knee_angle_r").unwrap()];
        assert!((0..3).any(|c| j[(3 * probe + c, kv)].abs() > 1e-3));
    }
}
