//! Static optimisation over a motion, as OpenSim's `AnalyzeTool` with a `StaticOptimization`
//! analysis computes it, solved per frame with [`optim`] and frames in parallel.
//!
//! What OpenSim does, and so what this does (OpenSim 4.6, `AnalyzeTool::loadStatesFromFile`,
//! `StaticOptimization::begin/record`, `StaticOptimizationTarget`):
//! 1. the coordinates are optionally padded and low-pass filtered, converted to radians and
//!    fitted with quintic GCV splines; the speeds are the splines' derivatives at the rows;
//! 2. the target accelerations are the derivatives of a *second* set of quintic GCV splines
//!    fitted to those speeds (not the second derivative of the first set);
//! 3. a frame is solved at the first and last row of the time range and at every row whose
//!    index (in the possibly padded table) is a multiple of `step_interval`;
//! 4. per frame: minimise Σ |xᵢ|ᵖ over muscle activations and the controls of the other
//!    actuators, each muscle contributing `a · F₀ f_L f_V cos α` (rigid tendon, at the
//!    frame's length and lengthening speed; no passive force — OpenSim overrides each muscle's
//!    force) and each actuator `u · optimal_force` along its generalized-force direction,
//!    so that the generalized forces equal inverse dynamics at the target accelerations with
//!    gravity, the external loads and the model's other forces; locked and dependent
//!    (coupled) coordinates carry no equation, dependents being folded onto their
//!    independent coordinate.
//!
//! OpenSim states the equality at the acceleration level (`M⁻¹`), which is the same linear
//! constraint. It evaluates `f_L`, `f_V` from the muscle's *state* (fibre length and
//! activation from the model defaults): for rigid-tendon-equivalent results this module uses
//! the rigid-tendon fibre length, as the SO problem is defined.

use std::sync::atomic::{AtomicUsize, Ordering};

use nalgebra::Vector3;
use optim::{
    ProblemBuilder, Reserve, SolverSettings, SparseMatrix, StaticOptFrame, StaticOptModel,
    static_optimization_with,
};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::dynamics::{AppliedLoad, DynamicsData};
use crate::error::{MusculoskeletalError, Result};
use crate::model::Model;
use crate::motion::{GcvSplineSet, ProcessedCoordinates, Storage};
use crate::osim::ActuatorDescription;
use crate::paths::PathData;
use crate::tools::{CoordinateMap, LoadsAt};

pub use crate::tools::{BadFrame, SkippedFrame};

/// Options of [`static_optimization`], with OpenSim's defaults.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StaticOptimizationOptions {
    /// Activation exponent p > 1 (`activation_exponent`, default 2).
    pub activation_exponent: f64,
    /// Scale each muscle's force by f_L f_V cos α (`use_muscle_physiology`, default true);
    /// otherwise a muscle's force per unit activation is F₀.
    pub use_muscle_physiology: bool,
    /// Low-pass cut-off for the coordinates (Hz); `None`: no filtering (OpenSim's −1).
    pub lowpass_cutoff: Option<f64>,
    /// First and last time (s) of the frames; `None`: the whole motion.
    pub time_range: Option<(f64, f64)>,
    /// Solve every `step_interval`-th row (OpenSim's `step_interval`, default 1).
    pub step_interval: usize,
    /// What to do with a frame that cannot be solved.
    pub on_bad_frame: BadFrame,
    /// Interior-point settings.
    pub solver: SolverSettings,
}

impl Default for StaticOptimizationOptions {
    fn default() -> Self {
        StaticOptimizationOptions {
            activation_exponent: 2.0,
            use_muscle_physiology: true,
            lowpass_cutoff: None,
            time_range: None,
            step_interval: 1,
            on_bad_frame: BadFrame::Fail,
            solver: SolverSettings::default(),
        }
    }
}

/// Output of [`static_optimization`], in OpenSim's layouts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StaticOptimization {
    /// `time` + one column per actuator (muscles, then the other actuators, in force-set
    /// order): muscle activations and actuator controls.
    pub activation: Storage,
    /// The same columns: muscle forces `a·F_act` (N) and actuator forces `u·optimal_force`
    /// (N or N·m).
    pub force: Storage,
    /// Largest |Σ r F − τ| over frames and equations (N·m or N).
    pub max_torque_error: f64,
    /// Frames left out (with [`BadFrame::Skip`]).
    pub skipped: Vec<SkippedFrame>,
    /// Coordinates that carry an equation (unlocked, independent), by name.
    pub equations: Vec<String>,
}

/// How one non-muscle actuator produces generalized force.
#[derive(Debug, Clone)]
enum Action {
    /// `CoordinateActuator`: on one coordinate.
    Coordinate(usize),
    /// `PointActuator`: body, point, whether the point is in ground, unit direction,
    /// whether the direction is in ground.
    Point(usize, Vector3<f64>, bool, Vector3<f64>, bool),
    /// `TorqueActuator`: body A, body B (0 = ground), unit axis, whether the axis is in
    /// ground (else in A's frame).
    Torque(usize, usize, Vector3<f64>, bool),
}

/// A resolved non-muscle actuator.
#[derive(Debug, Clone)]
struct Actuator {
    name: String,
    action: Action,
    optimal_force: f64,
    range: [f64; 2],
}

fn resolve(model: &Model, a: &ActuatorDescription) -> Result<Actuator> {
    let what = || format!("{} `{}`", a.class, a.name);
    let body = |name: Option<&String>| -> Result<usize> {
        let name = name.ok_or_else(|| MusculoskeletalError::InvalidInput {
            what: what(),
            message: "names no body".into(),
        })?;
        model
            .body_index(name)
            .ok_or_else(|| MusculoskeletalError::UnknownReference {
                context: what(),
                kind: "body",
                name: name.clone(),
            })
    };
    let unit = |d: [f64; 3]| -> Result<Vector3<f64>> {
        let v = Vector3::from(d);
        let n = v.norm();
        if n > 0.0 && n.is_finite() {
            Ok(v / n)
        } else {
            Err(MusculoskeletalError::InvalidInput {
                what: what(),
                message: format!("direction {d:?} cannot be normalised"),
            })
        }
    };
    let action = match a.class.as_str() {
        "CoordinateActuator" | "ActivationCoordinateActuator" => {
            let c = a.coordinate.as_deref().unwrap_or("");
            Action::Coordinate(model.coordinate_index(c).ok_or_else(|| {
                MusculoskeletalError::UnknownReference {
                    context: what(),
                    kind: "coordinate",
                    name: c.to_string(),
                }
            })?)
        }
        "PointActuator" => {
            let (p, pg) = a.point.unwrap_or(([0.0; 3], false));
            let (d, dg) = a.direction.unwrap_or(([1.0, 0.0, 0.0], false));
            Action::Point(body(a.body.as_ref())?, Vector3::from(p), pg, unit(d)?, dg)
        }
        "TorqueActuator" => {
            let (d, g) = a.direction.unwrap_or(([0.0, 0.0, 1.0], true));
            let b = match &a.body_b {
                Some(n) if n != "ground" => body(Some(n))?,
                _ => 0,
            };
            Action::Torque(body(a.body.as_ref())?, b, unit(d)?, g)
        }
        other => {
            return Err(MusculoskeletalError::InvalidInput {
                what: what(),
                message: format!("static optimisation cannot use actuator class `{other}`"),
            });
        }
    };
    if !(a.optimal_force.is_finite() && a.optimal_force > 0.0) {
        return Err(MusculoskeletalError::InvalidInput {
            what: what(),
            message: format!("optimal_force {} is not positive", a.optimal_force),
        });
    }
    Ok(Actuator {
        name: a.name.clone(),
        action,
        optimal_force: a.optimal_force,
        range: a.control_range,
    })
}

impl Actuator {
    /// The actuator's generalized force per unit force at `q` (OpenSim order, unfolded).
    /// `poses`: the world pose of every body at `q` (needed by point and torque actuators).
    fn generalized_force(
        &self,
        model: &Model,
        data: &mut DynamicsData,
        q: &[f64],
        poses: &[skeleton::Transform],
        out: &mut [f64],
    ) -> Result<()> {
        out.iter_mut().for_each(|o| *o = 0.0);
        let load = match &self.action {
            Action::Coordinate(k) => {
                out[*k] = 1.0;
                return Ok(());
            }
            Action::Point(b, p, pg, d, dg) => {
                let x = &poses[*b];
                AppliedLoad {
                    body: *b,
                    force: if *dg { *d } else { x.rotation * d },
                    point: if *pg {
                        *p
                    } else {
                        x.rotation * p + x.translation
                    },
                    torque: Vector3::zeros(),
                }
            }
            Action::Torque(a, b, axis, g) => {
                let t = if *g { *axis } else { poses[*a].rotation * axis };
                let on_a = AppliedLoad {
                    body: *a,
                    force: Vector3::zeros(),
                    point: Vector3::zeros(),
                    torque: t,
                };
                let on_b = AppliedLoad {
                    body: *b,
                    torque: -t,
                    ..on_a
                };
                return model.load_generalized_forces(data, q, &[on_a, on_b], out);
            }
        };
        model.load_generalized_forces(data, q, &[load], out)
    }
}

/// Per-thread workspace.
struct Work {
    paths: PathData,
    dynamics: DynamicsData,
    pb: ProblemBuilder,
    q: Vec<f64>,
    u: Vec<f64>,
    a: Vec<f64>,
    g: Vec<f64>,
    /// Target accelerations of the motion's columns.
    acc: Vec<f64>,
}

/// Static optimisation of `model` over the coordinates in `motion` with the non-muscle
/// `actuators` (the model's own and those of a setup's `force_set_files`); `loads(t, q)`
/// gives the external loads. `progress` is called with the fraction of frames done.
///
/// # Errors
/// An unknown body or coordinate of an actuator; as [`ProcessedCoordinates::new`] and
/// [`CoordinateMap::new`]; with [`BadFrame::Fail`], the first frame that cannot be solved
/// (infeasible, a muscle shorter than its tendon slack length, a path failure), naming its
/// time; no frame left to write.
pub fn static_optimization(
    model: &Model,
    actuators: &[ActuatorDescription],
    motion: &Storage,
    loads: &LoadsAt<'_>,
    options: &StaticOptimizationOptions,
    progress: &(dyn Fn(f64) + Sync),
) -> Result<StaticOptimization> {
    let actuators: Vec<Actuator> = actuators
        .iter()
        .filter(|a| a.applies_force)
        .map(|a| resolve(model, a))
        .collect::<Result<_>>()?;
    let muscles: Vec<usize> = (0..model.nmuscle())
        .filter(|&m| model.applies_force(m))
        .collect();
    let (nc, nm, na) = (model.ncoord(), muscles.len(), actuators.len());
    let equations: Vec<usize> = (0..nc)
        .filter(|&k| !model.is_dependent(k) && !model.coordinates()[k].locked)
        .collect();

    // 1–2. states as AnalyzeTool forms them, target accelerations as StaticOptimization does
    let rot = |l: &str| {
        model
            .coordinate_index(l)
            .is_some_and(|k| model.is_rotational(k))
    };
    let range = options
        .time_range
        .unwrap_or((f64::NEG_INFINITY, f64::INFINITY));
    let processed = ProcessedCoordinates::new(motion, options.lowpass_cutoff, rot, range)?;
    let table = &processed.table;
    let map = CoordinateMap::new(model, table)?;
    let ncol = table.ncol();
    let mut speeds = vec![0.0; table.nrow() * ncol];
    for (i, &t) in table.time().iter().enumerate() {
        processed.evaluate_into(1, t, &mut speeds[i * ncol..(i + 1) * ncol]);
    }
    let speed_table = Storage::new(
        "speeds",
        table.labels().to_vec(),
        table.time().to_vec(),
        speeds,
        false,
    )?;
    let speed_splines = GcvSplineSet::fit(5, &speed_table)?;

    // 3. the rows OpenSim records
    let time = table.time();
    let first = table.find_index(time[0].max(range.0));
    let last = table
        .find_index(time[time.len() - 1].min(range.1))
        .max(first);
    let step = options.step_interval.max(1);
    let rows: Vec<usize> = (first..=last)
        .filter(|&i| i == first || i == last || i.is_multiple_of(step))
        .collect();

    let mut so = StaticOptModel::new(equations.len(), nm);
    so.activation_exponent = options.activation_exponent;
    for (j, &m) in muscles.iter().enumerate() {
        let [lo, hi] = model.description().muscles[m].control_range;
        so.min_activation[j] = lo.max(0.0);
        so.max_activation[j] = hi;
    }
    so.reserves = actuators
        .iter()
        .map(|a| Reserve {
            dof: 0,
            optimal_force: a.optimal_force,
            min_control: a.range[0],
            max_control: a.range[1],
            weight: 1.0,
        })
        .collect();

    // 4. every frame
    let done = AtomicUsize::new(0);
    let nt = rows.len();
    let solved: Vec<std::result::Result<Solved, SkippedFrame>> = rows
        .par_iter()
        .map_init(
            || Work {
                paths: PathData::new(model),
                dynamics: DynamicsData::new(model),
                pb: ProblemBuilder::new(nm + na),
                q: vec![0.0; nc],
                u: vec![0.0; nc],
                a: vec![0.0; nc],
                g: vec![0.0; nc],
                acc: vec![0.0; ncol],
            },
            |w, &i| {
                let t = time[i];
                let r = solve_frame(
                    model,
                    &FrameInput {
                        map: &map,
                        row: table.row(i).unwrap_or(&[]),
                        speeds: speed_table.row(i).unwrap_or(&[]),
                        splines: &speed_splines,
                        time: t,
                        muscles: &muscles,
                        actuators: &actuators,
                        equations: &equations,
                        so: &so,
                        loads,
                        options,
                    },
                    w,
                )
                .map_err(|e| SkippedFrame {
                    time: t,
                    reason: e.to_string(),
                });
                let n = done.fetch_add(1, Ordering::Relaxed) + 1;
                if n.is_multiple_of(16) || n == nt {
                    progress(n as f64 / nt as f64);
                }
                r
            },
        )
        .collect();

    // the error of a bad frame names the motion file it came from
    let tool = match motion.source() {
        Some(p) => format!("{}: static optimisation", p.display()),
        None => "static optimisation".to_string(),
    };
    let mut skipped = Vec::new();
    let (mut times, mut act, mut force) = (Vec::new(), Vec::new(), Vec::new());
    let mut max_torque_error = 0.0_f64;
    for (&i, r) in rows.iter().zip(solved) {
        match r {
            Ok((a, f, e)) => {
                times.push(time[i]);
                act.extend(a);
                force.extend(f);
                max_torque_error = max_torque_error.max(e);
            }
            Err(s) => options.on_bad_frame.apply(&tool, s, &mut skipped)?,
        }
    }
    if times.is_empty() {
        return Err(crate::tools::nothing_solved(&tool, &skipped));
    }
    let labels: Vec<String> = muscles
        .iter()
        .map(|&m| model.description().muscles[m].name.clone())
        .chain(actuators.iter().map(|a| a.name.clone()))
        .collect();
    Ok(StaticOptimization {
        activation: Storage::new(
            "Static Optimization",
            labels.clone(),
            times.clone(),
            act,
            false,
        )?,
        force: Storage::new("Static Optimization", labels, times, force, false)?,
        max_torque_error,
        skipped,
        equations: equations
            .iter()
            .map(|&k| model.coordinates()[k].name.clone())
            .collect(),
    })
}

/// One solved frame: activations and controls, forces, largest torque error.
type Solved = (Vec<f64>, Vec<f64>, f64);

/// Everything one frame needs besides the workspace.
struct FrameInput<'a> {
    map: &'a CoordinateMap,
    row: &'a [f64],
    speeds: &'a [f64],
    splines: &'a GcvSplineSet,
    time: f64,
    muscles: &'a [usize],
    actuators: &'a [Actuator],
    equations: &'a [usize],
    so: &'a StaticOptModel,
    loads: &'a LoadsAt<'a>,
    options: &'a StaticOptimizationOptions,
}

/// Solves one frame.
fn solve_frame(model: &Model, f: &FrameInput<'_>, w: &mut Work) -> Result<Solved> {
    f.map.fill(model, f.row, &mut w.q);
    model.enforce_couplers(&mut w.q);
    f.splines.evaluate_into(1, f.time, &mut w.acc);
    for (k, col) in f.map.columns.iter().enumerate() {
        w.u[k] = col.map_or(0.0, |j| f.speeds[j]);
        w.a[k] = col.map_or(0.0, |j| w.acc[j]);
    }
    model.enforce_coupler_rates(&w.q, &mut w.u, Some(&mut w.a));

    // generalized forces the actuators must supply
    let applied = (f.loads)(f.time, &w.q)?;
    let mut tau = model
        .inverse_dynamics(&mut w.dynamics, &w.q, &w.u, &w.a, &applied)?
        .to_vec();
    model.fold_onto_independent(&w.q, &mut tau);

    // muscles: moment arms and force per unit activation
    model.moment_arms(&mut w.paths, &w.q)?;
    let (r, lengths) = (&w.paths.moment_arms, &w.paths.lengths);
    let mut triplets = Vec::new();
    let mut active = Vec::with_capacity(f.muscles.len());
    for (j, &m) in f.muscles.iter().enumerate() {
        let mut speed = 0.0;
        for (k, &e) in f.equations.iter().enumerate() {
            let arm = r[(m, e)];
            if arm != 0.0 {
                triplets.push((k, j, arm));
            }
        }
        for k in 0..model.ncoord() {
            if !model.is_dependent(k) {
                speed -= r[(m, k)] * w.u[k];
            }
        }
        let unit = model.musculotendon(m);
        active.push(if f.options.use_muscle_physiology {
            unit.force_affine(lengths[m], speed)
                .map_err(|e| MusculoskeletalError::InvalidInput {
                    what: format!("muscle `{}`", unit.name()),
                    message: e.to_string(),
                })?
                .gain
                // shortening faster than v_max: f_V < 0 in Thelen's extrapolation; the muscle
                // can produce no force there
                .max(0.0)
        } else {
            unit.parameters().max_isometric_force
        });
    }
    let moment_arms = SparseMatrix::from_triplets(f.equations.len(), f.muscles.len(), &triplets)?;

    // other actuators: generalized force per unit force, folded onto the equations
    let poses = if f
        .actuators
        .iter()
        .any(|a| !matches!(a.action, Action::Coordinate(_)))
    {
        model.body_poses(&mut w.dynamics, &w.q)?
    } else {
        Vec::new()
    };
    let mut arms = Vec::new();
    for (k, a) in f.actuators.iter().enumerate() {
        a.generalized_force(model, &mut w.dynamics, &w.q, &poses, &mut w.g)?;
        model.fold_onto_independent(&w.q, &mut w.g);
        for (row, &e) in f.equations.iter().enumerate() {
            if w.g[e] != 0.0 {
                arms.push((row, k, w.g[e]));
            }
        }
    }
    let frame = StaticOptFrame {
        moment_arms,
        active_force: active.clone(),
        passive_force: vec![0.0; f.muscles.len()],
        generalized_forces: f.equations.iter().map(|&e| tau[e]).collect(),
        reserve_arms: Some(SparseMatrix::from_triplets(
            f.equations.len(),
            f.actuators.len(),
            &arms,
        )?),
    };
    let sol = static_optimization_with(&mut w.pb, f.so, &frame, &f.options.solver)?;
    let controls: Vec<f64> = sol
        .activations
        .iter()
        .chain(&sol.reserve_controls)
        .copied()
        .collect();
    let forces: Vec<f64> = sol
        .muscle_forces
        .iter()
        .chain(&sol.reserve_forces)
        .copied()
        .collect();
    Ok((controls, forces, sol.max_torque_error))
}
