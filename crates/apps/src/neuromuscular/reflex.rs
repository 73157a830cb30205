//! Patellar tendon reflex (study B, step 6): wire tensions as a function of time → joint
//! torques `τ = R(q) f` → held-pose forward dynamics of the free leg coordinates, from a seated
//! pose with the rest of the body held. The knee must jerk forward (extend).
//!
//! # Set-up
//! * **Pose** ([`ReflexSettings::pose`]): the model's default coordinates with overrides by
//!   name. The default is seated: `hip_flexion_r` = `hip_flexion_l` = 90° (thigh horizontal)
//!   and `knee_angle_r` = `knee_angle_l` = −90° (gait2392's knee is negative in flexion,
//!   range −120°…10°), so the shank hangs vertically, as in the clinical test.
//! * **Free coordinates** ([`ReflexSettings::free`], default `knee_angle_r`): integrated by
//!   [`musculoskeletal::forward_dynamics`] (RK4, couplers folded: a model whose patella is a
//!   coupled coordinate moves it with the knee); every other coordinate is held.
//! * **Forces**: the caller's tensions `f(t)` (N, one per model muscle, pulls ≥ 0), gravity,
//!   the range limit, and optionally ([`ReflexSettings::passive_forces`], off by default) each
//!   muscle's passive force (rigid-tendon Hill model: `F₀ (f_PE(l̃) + β ṽ) cos α` from the path
//!   length and lengthening speed, clamped at ≥ 0; zero when the path is shorter than the
//!   tendon slack length). Off by default because in the seated pose gait2392's rigid-tendon
//!   passive forces are far outside physiology (measured: `bifemlh_r` 4.3 kN, `semimem_r`
//!   3.9 kN, `vas_lat_r` 2.9 kN, `vas_int_r` 1.6 kN at hip 90°, knee −88.5°): the opposing
//!   hamstrings and vasti make the knee so stiff that a 10 % F₀ quadriceps pulse extends it by
//!   only 1.9° (27–30° without them).
//! * **Start** (default): the static equilibrium of the free coordinates under gravity (and
//!   passive forces, when on) near the pose (damped Newton on the accelerations), so that the
//!   leg rests before the stimulus.
//!
//! # Output
//! [`ReflexResult`]: the free coordinates over time, the knee torque of the muscles (active and
//! passive), peak extension and its time, stick-figure snapshots of the leg, and
//! [`ReflexResult::write_report`] for the figures (SVG + PNG) and an [`HtmlSection`].
//!
//! ```
//! use apps::neuromuscular::reflex::{ReflexSettings, TensionPulse, simulate_reflex};
//! let model = musculoskeletal::Model::import(concat!(env!("CARGO_MANIFEST_DIR"),
//!     "/../../assets/opensim/gait2392/subject01_simbody.osim"))?;
//! let quadriceps = ["rect_fem_r", "vas_med_r", "vas_int_r", "vas_lat_r"];
//! // 10 % of F₀ for 100 ms from t = 20 ms
//! let pulse = TensionPulse::half_sine(&model, &quadriceps, 0.1, 0.02, 0.1)?;
//! let settings = ReflexSettings { duration: 0.2, step: 1e-3, ..Default::default() };
//! let result = simulate_reflex(&model, &settings, |t| pulse.tensions(t))?;
//! assert!(result.peak_extension_deg > 5.0); // the knee jerks forward
//! # Ok::<(), apps::neuromuscular::reflex::ReflexError>(())
//! ```

use std::fmt::Write as _;
use std::path::Path;

use musculoskeletal::forward_dynamics::{
    ForwardDynamicsData, RangeLimit, SimulationSettings, generalized_forces,
};
use musculoskeletal::{DynamicsData, Model, MusculoskeletalError, PathData};
use serde::{Deserialize, Serialize};

use crate::report::{
    HtmlSection, LinePlot, PALETTE, ReportError, Series, encode_rgb_png, escape, html_table,
    write_file,
};

/// An error of the reflex simulation.
#[derive(Debug, thiserror::Error)]
pub enum ReflexError {
    /// The model or the dynamics failed.
    #[error(transparent)]
    Model(#[from] MusculoskeletalError),
    /// A report file could not be written.
    #[error(transparent)]
    Report(#[from] ReportError),
    /// A coordinate name the model lacks.
    #[error("{context}: model has no coordinate `{name}`")]
    UnknownCoordinate {
        /// Which setting named it.
        context: &'static str,
        /// The name.
        name: String,
    },
    /// A muscle name the model lacks.
    #[error("{context}: model has no muscle `{name}`")]
    UnknownMuscle {
        /// Which input named it.
        context: &'static str,
        /// The name.
        name: String,
    },
    /// A body name the model lacks.
    #[error("stick-figure bodies: model has no body `{name}`")]
    UnknownBody {
        /// The name.
        name: String,
    },
    /// The tension function returned the wrong number of values.
    #[error("tensions at t = {time} s: {found} values, the model has {expected} muscles")]
    TensionCount {
        /// Time of the call (s).
        time: f64,
        /// Muscles in the model.
        expected: usize,
        /// Values returned.
        found: usize,
    },
    /// A tension is NaN or infinite.
    #[error("tensions at t = {time} s: muscle `{muscle}` has tension {value}")]
    NonFiniteTension {
        /// Time (s).
        time: f64,
        /// Muscle.
        muscle: String,
        /// The value.
        value: f64,
    },
    /// A tension is negative (a push) and [`NegativeTensions::Reject`] is set.
    #[error(
        "tensions at t = {time} s: muscle `{muscle}` has tension {value} N < 0 (tensions are pulls; set negative_tensions = clamp to zero them)"
    )]
    NegativeTension {
        /// Time (s).
        time: f64,
        /// Muscle.
        muscle: String,
        /// The value (N).
        value: f64,
    },
    /// A setting is out of its domain.
    #[error("reflex setting `{what}`: {message}")]
    InvalidSetting {
        /// The setting.
        what: &'static str,
        /// What is wrong.
        message: String,
    },
    /// The rest pose (static equilibrium) was not found.
    #[error(
        "no static equilibrium of the free coordinates near the pose after {iterations} Newton steps (largest acceleration {residual:e} rad/s²)"
    )]
    NoEquilibrium {
        /// Steps taken.
        iterations: usize,
        /// Largest remaining acceleration.
        residual: f64,
    },
}

/// Result alias of this module.
pub type Result<T, E = ReflexError> = std::result::Result<T, E>;

/// What to do with a negative tension from the caller.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum NegativeTensions {
    /// Stop with [`ReflexError::NegativeTension`] (default: muscles only pull).
    #[default]
    Reject,
    /// Use zero instead, and count the clamped values ([`ReflexResult::clamped_tensions`]).
    Clamp,
}

/// Settings of [`simulate_reflex`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReflexSettings {
    /// Coordinate overrides on the model's defaults: (name, value in degrees for rotational
    /// coordinates, metres for translational ones).
    pub pose: Vec<(String, f64)>,
    /// Free coordinates (the knee, optionally the ankle …); all others are held.
    pub free: Vec<String>,
    /// The knee coordinate whose extension is measured (must be free).
    pub knee: String,
    /// Whether knee flexion is a positive angle (Rajagopal, full-body model) or negative
    /// (gait2392). `None`: inferred from the knee's range (flexion is the side of the range's
    /// midpoint: gait2392's −120°…10° → negative).
    pub knee_flexion_positive: Option<bool>,
    /// Simulated time (s).
    pub duration: f64,
    /// RK4 step (s).
    pub step: f64,
    /// Add each muscle's passive force to the caller's tensions.
    pub passive_forces: bool,
    /// Start from the static equilibrium of the free coordinates under gravity and passive
    /// forces near the pose (the resting hanging leg); otherwise start at the pose itself.
    pub start_at_equilibrium: bool,
    /// Negative tensions: reject or clamp to zero.
    pub negative_tensions: NegativeTensions,
    /// Optional spring–damper keeping the free coordinates inside their ranges.
    pub range_limit: Option<RangeLimit>,
    /// Bodies whose origins make the stick figure, proximal to distal.
    pub stick_bodies: Vec<String>,
    /// Times of the stick-figure snapshots (s); the nearest recorded sample is drawn.
    pub snapshot_times: Vec<f64>,
}

impl Default for ReflexSettings {
    /// Seated gait2392 (hips 90°, knees −90°), right knee free, 0.8 s at 0.5 ms, no passive
    /// muscle forces, starting at rest, a stiff range limit (1000 N·m/rad, 10 N·m·s/rad over 1°),
    /// snapshots every 0.1 s up to 0.4 s.
    fn default() -> Self {
        Self {
            pose: vec![
                ("hip_flexion_r".into(), 90.0),
                ("hip_flexion_l".into(), 90.0),
                ("knee_angle_r".into(), -90.0),
                ("knee_angle_l".into(), -90.0),
            ],
            free: vec!["knee_angle_r".into()],
            knee: "knee_angle_r".into(),
            knee_flexion_positive: None,
            duration: 0.8,
            step: 5e-4,
            passive_forces: false,
            start_at_equilibrium: true,
            negative_tensions: NegativeTensions::Reject,
            range_limit: Some(RangeLimit {
                stiffness: 1000.0,
                damping: 10.0,
                transition: 1f64.to_radians(),
            }),
            stick_bodies: [
                "pelvis", "femur_r", "tibia_r", "talus_r", "calcn_r", "toes_r",
            ]
            .map(String::from)
            .to_vec(),
            snapshot_times: vec![0.0, 0.1, 0.2, 0.3, 0.4],
        }
    }
}

/// A stick figure of the leg at one time: the world positions (m) of the stick bodies'
/// origins, in [`ReflexSettings::stick_bodies`] order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Snapshot {
    /// Time (s).
    pub time: f64,
    /// Body origins in the world (m).
    pub points: Vec<[f64; 3]>,
}

/// The outcome of [`simulate_reflex`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReflexResult {
    /// Model name.
    pub model: String,
    /// Free coordinate names.
    pub free: Vec<String>,
    /// The knee coordinate.
    pub knee: String,
    /// Whether knee flexion is positive in this model.
    pub knee_flexion_positive: bool,
    /// Sample times (s).
    pub time: Vec<f64>,
    /// Free coordinate values (deg for angles, m otherwise), per sample.
    pub coordinates: Vec<Vec<f64>>,
    /// Knee angle (deg, the model's sign), per sample.
    pub knee_angle_deg: Vec<f64>,
    /// Knee torque of the caller's tensions (N·m, along the knee coordinate), per sample.
    pub knee_torque_active: Vec<f64>,
    /// Knee torque of the passive muscle forces (N·m), per sample (zero when disabled).
    pub knee_torque_passive: Vec<f64>,
    /// Sum of the caller's tensions (N), per sample.
    pub total_tension: Vec<f64>,
    /// Knee angle at t = 0 (deg).
    pub initial_knee_deg: f64,
    /// Largest extension from the start, `±(angle − initial)` with the sign that makes
    /// extension positive (deg); ≤ 0 if the knee only flexed.
    pub peak_extension_deg: f64,
    /// Time of the peak extension (s).
    pub peak_time: f64,
    /// Largest flexion from the start (deg, positive = flexed further).
    pub peak_flexion_deg: f64,
    /// Stick-figure bodies.
    pub stick_bodies: Vec<String>,
    /// Stick figures at the snapshot times.
    pub snapshots: Vec<Snapshot>,
    /// Negative tensions set to zero ([`NegativeTensions::Clamp`]), over all evaluations.
    pub clamped_tensions: usize,
    /// Kinetic + potential energy at the start and end (J), for the record.
    pub energy: [f64; 2],
}

/// A half-sine tension pulse on some muscles: `f_m(t) = a_m sin(π (t − start) / width)` for
/// `start ≤ t ≤ start + width`, zero otherwise, with `a_m` a fraction of each muscle's maximum
/// isometric force. The test stimulus (a stand-in for the network's response to L2–L4).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TensionPulse {
    /// Number of muscles of the model.
    pub nmuscle: usize,
    /// (muscle index, amplitude in N).
    pub amplitudes: Vec<(usize, f64)>,
    /// Onset (s).
    pub start: f64,
    /// Duration (s).
    pub width: f64,
}

impl TensionPulse {
    /// A pulse of `fraction` × F₀ on the named muscles.
    ///
    /// # Errors
    /// [`ReflexError::UnknownMuscle`]; [`ReflexError::InvalidSetting`] for a fraction outside
    /// [0, 1], a negative or non-finite start, or a width that is not finite and > 0.
    pub fn half_sine(
        model: &Model,
        muscles: &[&str],
        fraction: f64,
        start: f64,
        width: f64,
    ) -> Result<TensionPulse> {
        if !(0.0..=1.0).contains(&fraction) {
            return Err(ReflexError::InvalidSetting {
                what: "pulse fraction",
                message: format!("{fraction} is outside [0, 1]"),
            });
        }
        if !(start.is_finite() && start >= 0.0 && width.is_finite() && width > 0.0) {
            return Err(ReflexError::InvalidSetting {
                what: "pulse timing",
                message: format!("start {start} s must be ≥ 0 and width {width} s > 0"),
            });
        }
        let amplitudes = muscles
            .iter()
            .map(|name| {
                let m = model
                    .muscle_index(name)
                    .ok_or_else(|| ReflexError::UnknownMuscle {
                        context: "tension pulse",
                        name: (*name).to_string(),
                    })?;
                let f0 = model.musculotendon(m).parameters().max_isometric_force;
                Ok((m, fraction * f0))
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(TensionPulse {
            nmuscle: model.nmuscle(),
            amplitudes,
            start,
            width,
        })
    }

    /// Tensions at time `t` (N, one per muscle).
    pub fn tensions(&self, t: f64) -> Vec<f64> {
        let mut f = vec![0.0; self.nmuscle];
        let s = (t - self.start) / self.width;
        if (0.0..=1.0).contains(&s) {
            let w = (std::f64::consts::PI * s).sin();
            for &(m, a) in &self.amplitudes {
                f[m] = a * w;
            }
        }
        f
    }
}

/// Per-evaluation muscle forces: moment arms once, passive forces from lengths and speeds.
struct MuscleForces<'m> {
    model: &'m Model,
    path: PathData,
    passive: bool,
    negative: NegativeTensions,
    active: Vec<f64>,
    passive_f: Vec<f64>,
    tau_active: Vec<f64>,
    tau_passive: Vec<f64>,
    clamped: usize,
}

impl<'m> MuscleForces<'m> {
    fn new(model: &'m Model, settings: &ReflexSettings) -> Self {
        let (nm, n) = (model.nmuscle(), model.ncoord());
        Self {
            model,
            path: PathData::new(model),
            passive: settings.passive_forces,
            negative: settings.negative_tensions,
            active: vec![0.0; nm],
            passive_f: vec![0.0; nm],
            tau_active: vec![0.0; n],
            tau_passive: vec![0.0; n],
            clamped: 0,
        }
    }

    /// Checks the caller's tensions at time `t` into `self.active`.
    fn take_tensions(&mut self, t: f64, f: &[f64]) -> Result<()> {
        let model = self.model;
        if f.len() != model.nmuscle() {
            return Err(ReflexError::TensionCount {
                time: t,
                expected: model.nmuscle(),
                found: f.len(),
            });
        }
        for (m, (&v, a)) in f.iter().zip(self.active.iter_mut()).enumerate() {
            let name = || model.muscle_names().nth(m).unwrap_or("?").to_string();
            if !v.is_finite() {
                return Err(ReflexError::NonFiniteTension {
                    time: t,
                    muscle: name(),
                    value: v,
                });
            }
            *a = if v < 0.0 {
                match self.negative {
                    NegativeTensions::Reject => {
                        return Err(ReflexError::NegativeTension {
                            time: t,
                            muscle: name(),
                            value: v,
                        });
                    }
                    NegativeTensions::Clamp => {
                        self.clamped += 1;
                        0.0
                    }
                }
            } else if model.applies_force(m) {
                v
            } else {
                0.0
            };
        }
        Ok(())
    }

    /// Generalized forces of the active tensions and of the passive forces at (q, q̇).
    fn evaluate(&mut self, q: &[f64], qdot: &[f64]) -> Result<()> {
        let model = self.model;
        model.moment_arms(&mut self.path, q)?;
        let r = &self.path.moment_arms;
        generalized_forces(r, &self.active, &mut self.tau_active);
        if self.passive {
            for m in 0..model.nmuscle() {
                let mut v = 0.0;
                for (k, qd) in qdot.iter().enumerate() {
                    if *qd != 0.0 && !model.is_dependent(k) {
                        v -= r[(m, k)] * qd;
                    }
                }
                let l = self.path.lengths[m];
                self.passive_f[m] = if model.applies_force(m) {
                    match model.musculotendon(m).force_affine(l, v) {
                        Ok(map) => map.bias.max(0.0),
                        Err(muscle::MuscleError::TendonSlackTooLong { .. }) => 0.0,
                        Err(e) => return Err(MusculoskeletalError::from(e).into()),
                    }
                } else {
                    0.0
                };
            }
            generalized_forces(r, &self.passive_f, &mut self.tau_passive);
        } else {
            self.tau_passive.fill(0.0);
        }
        Ok(())
    }
}

fn coordinate(model: &Model, context: &'static str, name: &str) -> Result<usize> {
    model
        .coordinate_index(name)
        .ok_or_else(|| ReflexError::UnknownCoordinate {
            context,
            name: name.to_string(),
        })
}

fn check_settings(model: &Model, s: &ReflexSettings) -> Result<(Vec<f64>, usize, Vec<usize>)> {
    let bad = |what, message: String| ReflexError::InvalidSetting { what, message };
    if !(s.step.is_finite() && s.step > 0.0 && s.duration.is_finite() && s.duration > 0.0) {
        return Err(bad(
            "duration/step",
            format!(
                "duration {} s and step {} s must be finite and > 0",
                s.duration, s.step
            ),
        ));
    }
    if s.step > s.duration {
        return Err(bad(
            "step",
            format!("step {} s exceeds the duration", s.step),
        ));
    }
    let mut q = model.default_coordinates();
    for (name, v) in &s.pose {
        let k = coordinate(model, "pose", name)?;
        if !v.is_finite() {
            return Err(bad("pose", format!("coordinate `{name}` is {v}")));
        }
        q[k] = if model.is_rotational(k) {
            v.to_radians()
        } else {
            *v
        };
    }
    model.enforce_couplers(&mut q);
    for name in &s.free {
        coordinate(model, "free coordinates", name)?;
    }
    let knee = coordinate(model, "knee", &s.knee)?;
    if !s.free.contains(&s.knee) {
        return Err(bad(
            "knee",
            format!("the knee `{}` must be one of the free coordinates", s.knee),
        ));
    }
    let bodies = s
        .stick_bodies
        .iter()
        .map(|b| {
            model
                .body_index(b)
                .ok_or_else(|| ReflexError::UnknownBody { name: b.clone() })
        })
        .collect::<Result<Vec<_>>>()?;
    if let Some(t) = s
        .snapshot_times
        .iter()
        .find(|t| !(t.is_finite() && **t >= 0.0))
    {
        return Err(bad("snapshot_times", format!("{t} s is not a time ≥ 0")));
    }
    Ok((q, knee, bodies))
}

/// Largest |acceleration| and Newton steps: the free coordinates' static equilibrium under
/// gravity and passive forces (active tensions zero), steps capped at 5° so the search stays
/// near the pose.
fn settle(
    model: &Model,
    fd: &mut ForwardDynamicsData,
    forces: &mut MuscleForces,
    q: &mut [f64],
) -> Result<()> {
    let free = fd.free().to_vec();
    let nf = free.len();
    let zero_u = vec![0.0; nf];
    let zero_qdot = vec![0.0; model.ncoord()];
    forces.active.fill(0.0);
    let accel = |fd: &mut ForwardDynamicsData, forces: &mut MuscleForces, q: &[f64]| {
        forces.evaluate(q, &zero_qdot)?;
        let tau: Vec<f64> = forces.tau_passive.clone();
        Ok::<Vec<f64>, ReflexError>(model.free_accelerations(fd, q, &zero_u, &tau)?.to_vec())
    };
    let cap = 5f64.to_radians();
    let tol = 1e-8;
    let max_iter = 100;
    let mut residual = f64::INFINITY;
    for _ in 0..max_iter {
        let a0 = accel(fd, forces, q)?;
        residual = a0.iter().fold(0.0_f64, |m, a| m.max(a.abs()));
        if residual < tol {
            return Ok(());
        }
        let mut jac = nalgebra::DMatrix::zeros(nf, nf);
        for (c, &k) in free.iter().enumerate() {
            let h = 1e-6;
            q[k] += h;
            let a = accel(fd, forces, q)?;
            q[k] -= h;
            for r in 0..nf {
                jac[(r, c)] = (a[r] - a0[r]) / h;
            }
        }
        let rhs = nalgebra::DVector::from_iterator(nf, a0.iter().map(|a| -a));
        let Some(dx) = jac.lu().solve(&rhs) else {
            break;
        };
        let scale = cap / dx.amax().max(cap);
        for (c, &k) in free.iter().enumerate() {
            q[k] += scale * dx[c];
        }
        model.enforce_couplers(q);
    }
    Err(ReflexError::NoEquilibrium {
        iterations: max_iter,
        residual,
    })
}

/// Runs the reflex: `tensions(t)` gives the wire tensions (N, one per model muscle, in model
/// order) at time t; they are applied through the moment arms with the passive forces, and the
/// free coordinates are integrated from the (settled) seated pose. `tensions` must be a
/// function of t alone: it is called at every RK4 stage and again at the recorded samples (for
/// the torque split), so a stateful source should be sampled into a table first.
///
/// # Errors
/// Unknown coordinate, muscle or body names, invalid settings, tension vectors of the wrong
/// length or with NaN / negative entries (typed, naming the time and the muscle), no rest
/// pose, model errors.
pub fn simulate_reflex(
    model: &Model,
    settings: &ReflexSettings,
    mut tensions: impl FnMut(f64) -> Vec<f64>,
) -> Result<ReflexResult> {
    let (mut q0, knee, bodies) = check_settings(model, settings)?;
    let free: Vec<&str> = settings.free.iter().map(String::as_str).collect();
    let mut fd = ForwardDynamicsData::new(model, &free)?;
    let knee_slot = fd
        .free()
        .iter()
        .position(|&k| k == knee)
        .unwrap_or_default();
    let mut forces = MuscleForces::new(model, settings);
    if settings.start_at_equilibrium {
        settle(model, &mut fd, &mut forces, &mut q0)?;
    }
    let flexion_positive = settings.knee_flexion_positive.unwrap_or_else(|| {
        let [lo, hi] = model.coordinates()[knee].range;
        0.5 * (lo + hi) > 0.0
    });
    let sim = SimulationSettings {
        duration: settings.duration,
        step: settings.step,
        record_every: 1,
        range_limit: settings.range_limit,
    };
    let nf = free.len();
    let u0 = vec![0.0; nf];
    let traj = model.simulate(
        &mut fd,
        &sim,
        &q0,
        &u0,
        |t, q, qdot, tau: &mut [f64]| -> Result<()> {
            let f = tensions(t);
            forces.take_tensions(t, &f)?;
            forces.evaluate(q, qdot)?;
            for ((o, a), p) in tau
                .iter_mut()
                .zip(&forces.tau_active)
                .zip(&forces.tau_passive)
            {
                *o = a + p;
            }
            Ok(())
        },
    )?;
    // post-pass at the samples: the active/passive split, snapshots
    let n = traj.time.len();
    let mut out = ReflexResult {
        model: model.description().name.clone(),
        free: settings.free.clone(),
        knee: settings.knee.clone(),
        knee_flexion_positive: flexion_positive,
        time: traj.time.clone(),
        coordinates: Vec::with_capacity(n),
        knee_angle_deg: Vec::with_capacity(n),
        knee_torque_active: Vec::with_capacity(n),
        knee_torque_passive: Vec::with_capacity(n),
        total_tension: Vec::with_capacity(n),
        initial_knee_deg: 0.0,
        peak_extension_deg: f64::NEG_INFINITY,
        peak_time: 0.0,
        peak_flexion_deg: 0.0,
        stick_bodies: settings.stick_bodies.clone(),
        snapshots: Vec::new(),
        clamped_tensions: 0,
        energy: [0.0; 2],
    };
    let mut dd = DynamicsData::new(model);
    let snap_index: Vec<usize> = settings
        .snapshot_times
        .iter()
        .filter(|t| **t <= traj.time[n - 1] + 0.5 * settings.step)
        .map(|t| ((t / settings.step).round() as usize).min(n - 1))
        .collect();
    let mut q = q0.clone();
    let extension_sign = if flexion_positive { -1.0 } else { 1.0 };
    let clamped_during_run = forces.clamped;
    let mut qdot = vec![0.0; model.ncoord()];
    let (mut ta, mut tp) = (vec![0.0; model.ncoord()], vec![0.0; model.ncoord()]);
    for i in 0..n {
        let t = traj.time[i];
        for (j, &k) in fd.free().iter().enumerate() {
            q[k] = traj.values[i][j];
        }
        model.enforce_couplers(&mut q);
        qdot.fill(0.0);
        for (j, &k) in fd.free().iter().enumerate() {
            qdot[k] = traj.speeds[i][j];
        }
        model.enforce_coupler_rates(&q, &mut qdot, None);
        let f = tensions(t);
        forces.take_tensions(t, &f)?;
        forces.evaluate(&q, &qdot)?;
        ta.copy_from_slice(&forces.tau_active);
        tp.copy_from_slice(&forces.tau_passive);
        model.fold_onto_independent(&q, &mut ta);
        model.fold_onto_independent(&q, &mut tp);
        out.knee_torque_active.push(ta[knee]);
        out.knee_torque_passive.push(tp[knee]);
        out.total_tension.push(forces.active.iter().sum());
        out.coordinates.push(
            fd.free()
                .iter()
                .enumerate()
                .map(|(j, &k)| {
                    let v = traj.values[i][j];
                    if model.is_rotational(k) {
                        v.to_degrees()
                    } else {
                        v
                    }
                })
                .collect(),
        );
        let angle = traj.values[i][knee_slot].to_degrees();
        out.knee_angle_deg.push(angle);
        if i == 0 {
            out.initial_knee_deg = angle;
        }
        let ext = extension_sign * (angle - out.initial_knee_deg);
        if ext > out.peak_extension_deg {
            out.peak_extension_deg = ext;
            out.peak_time = t;
        }
        out.peak_flexion_deg = out.peak_flexion_deg.max(-ext);
        for _ in snap_index.iter().filter(|&&s| s == i) {
            let poses = model.body_poses(&mut dd, &q)?;
            out.snapshots.push(Snapshot {
                time: t,
                points: bodies
                    .iter()
                    .map(|&b| {
                        let p = poses[b].translation;
                        [p.x, p.y, p.z]
                    })
                    .collect(),
            });
        }
    }
    out.clamped_tensions = clamped_during_run;
    out.energy = [
        traj.kinetic_energy[0] + traj.potential_energy[0],
        traj.kinetic_energy[n - 1] + traj.potential_energy[n - 1],
    ];
    Ok(out)
}

impl ReflexResult {
    /// Knee angle over time (deg, model sign).
    pub fn knee_plot(&self) -> LinePlot {
        let mut p = LinePlot::new(
            format!("Patellar reflex: {} ({})", self.knee, self.model),
            "time (s)",
            format!(
                "{} (deg, flexion {})",
                self.knee,
                if self.knee_flexion_positive {
                    "positive"
                } else {
                    "negative"
                }
            ),
        );
        p.series.push(Series::line(
            "knee angle",
            self.time.clone(),
            self.knee_angle_deg.clone(),
        ));
        p
    }

    /// Muscle torques on the knee over time (N·m).
    pub fn torque_plot(&self) -> LinePlot {
        let mut p = LinePlot::new(
            format!("Muscle torque on {}", self.knee),
            "time (s)",
            "generalized force (N·m)",
        );
        p.series.push(Series::line(
            "stimulus (R f)",
            self.time.clone(),
            self.knee_torque_active.clone(),
        ));
        p.series.push(Series::line(
            "passive",
            self.time.clone(),
            self.knee_torque_passive.clone(),
        ));
        p
    }

    /// Snapshot geometry in a side view: (horizontal = world x, vertical = world y) relative
    /// to the first body of the first snapshot, and the common bounds.
    fn side_view(&self) -> (Vec<Vec<(f64, f64)>>, [f64; 4]) {
        let origin = self
            .snapshots
            .first()
            .and_then(|s| s.points.first())
            .copied()
            .unwrap_or([0.0; 3]);
        let mut b = [
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ];
        let lines: Vec<Vec<(f64, f64)>> = self
            .snapshots
            .iter()
            .map(|s| {
                s.points
                    .iter()
                    .map(|p| {
                        let (x, y) = (p[0] - origin[0], p[1] - origin[1]);
                        b = [b[0].min(x), b[1].max(x), b[2].min(y), b[3].max(y)];
                        (x, y)
                    })
                    .collect()
            })
            .collect();
        if !b[0].is_finite() {
            b = [-0.5, 0.5, -0.5, 0.5];
        }
        (lines, b)
    }

    /// Pixel mapping of the side view: equal scale on both axes in a `w × h` panel.
    fn mapping(b: [f64; 4], w: f64, h: f64, margin: f64) -> impl Fn(f64, f64) -> (f64, f64) {
        let span = (b[1] - b[0]).max(b[3] - b[2]).max(1e-6);
        let s = (w.min(h) - 2.0 * margin) / span;
        let (cx, cy) = (0.5 * (b[0] + b[1]), 0.5 * (b[2] + b[3]));
        move |x, y| (w / 2.0 + (x - cx) * s, h / 2.0 - (y - cy) * s)
    }

    /// Stick figures of the leg at the snapshot times, side view (anterior to the right, up
    /// is up), equal scale, as SVG.
    pub fn snapshots_svg(&self) -> String {
        let (w, h, legend) = (420.0, 420.0, 120.0);
        let (lines, b) = self.side_view();
        let map = Self::mapping(b, w, h, 30.0);
        let mut s = String::new();
        let _ = writeln!(
            s,
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="{}" height="{h}" viewBox="0 0 {} {h}" font-family="sans-serif" font-size="11">"#,
            w + legend,
            w + legend
        );
        let _ = writeln!(
            s,
            r#"<rect width="{}" height="{h}" fill="white"/><text x="{}" y="16" text-anchor="middle" font-size="13">{}</text>"#,
            w + legend,
            w / 2.0,
            escape(&format!(
                "Leg snapshots, side view ({})",
                self.stick_bodies.join(" – ")
            ))
        );
        for (k, (pts, snap)) in lines.iter().zip(&self.snapshots).enumerate() {
            let colour = PALETTE[k % PALETTE.len()];
            let path: String = pts
                .iter()
                .map(|&(x, y)| {
                    let (px, py) = map(x, y);
                    format!("{px:.1},{py:.1} ")
                })
                .collect();
            let _ = writeln!(
                s,
                r#"<polyline fill="none" stroke="{colour}" stroke-width="2.5" points="{path}"/>"#
            );
            for &(x, y) in pts {
                let (px, py) = map(x, y);
                let _ = writeln!(
                    s,
                    r#"<circle cx="{px:.1}" cy="{py:.1}" r="3" fill="{colour}"/>"#
                );
            }
            let ly = 40.0 + 16.0 * k as f64;
            let _ = writeln!(
                s,
                r#"<line x1="{}" y1="{ly}" x2="{}" y2="{ly}" stroke="{colour}" stroke-width="2.5"/><text x="{}" y="{}">t = {:.3} s</text>"#,
                w + 5.0,
                w + 25.0,
                w + 30.0,
                ly + 4.0,
                snap.time
            );
        }
        s.push_str("</svg>\n");
        s
    }

    /// The same stick figures rasterised (no text) as an RGB PNG.
    pub fn snapshots_png(&self) -> Vec<u8> {
        let (w, h) = (420usize, 420usize);
        let mut img = vec![255u8; w * h * 3];
        let (lines, b) = self.side_view();
        let map = Self::mapping(b, w as f64, h as f64, 30.0);
        let mut put = |x: f64, y: f64, c: [u8; 3]| {
            let (xi, yi) = (x.round(), y.round());
            if xi >= 0.0 && yi >= 0.0 && (xi as usize) < w && (yi as usize) < h {
                let i = (yi as usize * w + xi as usize) * 3;
                img[i..i + 3].copy_from_slice(&c);
            }
        };
        for (k, pts) in lines.iter().enumerate() {
            let hex = PALETTE[k % PALETTE.len()];
            let c = |i: usize| u8::from_str_radix(&hex[i..i + 2], 16).unwrap_or(0);
            let rgb = [c(1), c(3), c(5)];
            for seg in pts.windows(2) {
                let (a, bb) = (map(seg[0].0, seg[0].1), map(seg[1].0, seg[1].1));
                let steps =
                    ((bb.0 - a.0).abs().max((bb.1 - a.1).abs()).ceil() as usize).clamp(1, 10_000);
                for i in 0..=steps {
                    let f = i as f64 / steps as f64;
                    let (x, y) = (a.0 + (bb.0 - a.0) * f, a.1 + (bb.1 - a.1) * f);
                    for (dx, dy) in [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)] {
                        put(x + dx, y + dy, rgb);
                    }
                }
            }
            for &(x, y) in pts {
                let (px, py) = map(x, y);
                for dx in -3..=3 {
                    for dy in -3..=3 {
                        if dx * dx + dy * dy <= 9 {
                            put(px + f64::from(dx), py + f64::from(dy), rgb);
                        }
                    }
                }
            }
        }
        encode_rgb_png(w as u32, h as u32, &img)
    }

    /// Writes the figures (`reflex_knee_angle`, `reflex_knee_torque`, `reflex_snapshots`, each
    /// `.svg` + `.png`) and `reflex_result.json` into `dir`, and returns the report section
    /// (figure paths relative to `dir`).
    ///
    /// # Errors
    /// [`ReflexError::Report`] naming the file.
    pub fn write_report(&self, dir: &Path) -> Result<HtmlSection> {
        let knee = self.knee_plot().write(dir, "reflex_knee_angle")?;
        let torque = self.torque_plot().write(dir, "reflex_knee_torque")?;
        write_file(&dir.join("reflex_snapshots.svg"), self.snapshots_svg())?;
        write_file(&dir.join("reflex_snapshots.png"), self.snapshots_png())?;
        let json = serde_json::to_string_pretty(self).map_err(|e| ReportError::Io {
            path: dir.join("reflex_result.json"),
            message: e.to_string(),
        })?;
        write_file(&dir.join("reflex_result.json"), json)?;
        let mut sec = HtmlSection::new("reflex", "Patellar tendon reflex");
        sec.paragraph(&format!(
            "Model {}: wire tensions f(t) → generalized forces R(q) f (plus passive muscle forces) → forward dynamics of {} with every other coordinate held (RK4, {} s). The knee starts at {:.1}° and extends by up to {:.1}° at t = {:.3} s.",
            self.model,
            self.free.join(", "),
            self.time.last().copied().unwrap_or(0.0),
            self.initial_knee_deg,
            self.peak_extension_deg,
            self.peak_time
        ));
        let peak_active = self
            .knee_torque_active
            .iter()
            .copied()
            .fold(0.0_f64, |m, v| if v.abs() > m.abs() { v } else { m });
        sec.raw(html_table(
            &["quantity", "value"],
            &[
                vec![
                    "initial knee angle (deg)".into(),
                    format!("{:.2}", self.initial_knee_deg),
                ],
                vec![
                    "peak extension (deg)".into(),
                    format!("{:.2}", self.peak_extension_deg),
                ],
                vec!["time of peak (s)".into(), format!("{:.4}", self.peak_time)],
                vec![
                    "largest extra flexion (deg)".into(),
                    format!("{:.2}", self.peak_flexion_deg),
                ],
                vec![
                    "peak stimulus knee torque (N·m)".into(),
                    format!("{peak_active:.2}"),
                ],
                vec![
                    "negative tensions clamped".into(),
                    self.clamped_tensions.to_string(),
                ],
            ],
        ));
        sec.figure(&knee, "Knee angle after the stimulus");
        sec.figure(&torque, "Muscle torque on the knee");
        sec.figure(
            "reflex_snapshots.svg",
            "Leg stick figures (side view) at the snapshot times",
        );
        Ok(sec)
    }
}
