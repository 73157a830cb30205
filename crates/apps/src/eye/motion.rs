//! Eye movements on SO(3): saccades between gaze targets obeying Listing's law, with the
//! human main-sequence timing, sampled as key orientations and interpolated by the SO(3)
//! cubic B-spline ([`liegroup::CubicBSpline`]) to give R(t), ω(t) and ω̇(t).
//!
//! * **Listing's law.** Every orientation is R = exp(θ n) with n in Listing's plane (⊥ the
//!   primary gaze direction, the joint's third axis). In rotation-vector form
//!   r = tan(θ/2)·n the torsional component r·x̂ is zero. A saccade moves r along the straight
//!   line from r₀ to r₁, so every intermediate orientation is a Listing orientation too.
//! * **Main sequence.** Duration D = 2.2·A + 21 ms (Carpenter; A the amplitude in degrees,
//!   the rotation angle of R₀ᵀR₁); peak velocity interpolated in the normative table
//!   (PMC6143243: 213, 352, 455 °/s at 5, 15, 30°; linearly extrapolated beyond). The
//!   velocity profile is v ∝ (1 − |2τ − 1|ᵏ)² on τ ∈ [0, 1] (zero velocity and acceleration at
//!   both ends), k chosen so that the peak of the profile is the main-sequence value.
//! * **Interpolation.** Keys every `key_interval` s through the whole scan path go to
//!   [`CubicBSpline::interpolate_keys`]; frames are evaluated from the spline at `frame_rate`.

#![allow(clippy::needless_range_loop)]

use liegroup::{CubicBSpline, SO3};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use super::EyeError;
use super::model::EyePlant;

/// Normative horizontal peak saccade velocity (°/s) at 5, 15 and 30° (mean ± SD,
/// 100 healthy subjects, PMC6143243).
pub const MAIN_SEQUENCE_TABLE: [(f64, f64, f64); 3] =
    [(5.0, 213.0, 29.0), (15.0, 352.0, 50.0), (30.0, 455.0, 67.0)];

/// Fewest key orientations per saccade (the spline must resolve the velocity profile).
pub const MIN_KEYS_PER_SACCADE: usize = 8;

/// Main-sequence duration D = 2.2·A + 21 ms (A in degrees), in seconds.
pub fn main_sequence_duration(amplitude_deg: f64) -> f64 {
    (2.2 * amplitude_deg + 21.0) * 1e-3
}

/// Main-sequence peak velocity (°/s) for amplitude A (°): piecewise-linear through
/// [`MAIN_SEQUENCE_TABLE`], extrapolated with the end slopes.
pub fn main_sequence_peak_velocity(amplitude_deg: f64) -> f64 {
    let t = MAIN_SEQUENCE_TABLE;
    let seg = if amplitude_deg <= t[1].0 {
        (t[0], t[1])
    } else {
        (t[1], t[2])
    };
    let (a, b) = seg;
    a.1 + (b.1 - a.1) * (amplitude_deg - a.0) / (b.0 - a.0)
}

/// A gaze direction given by the joint's first two coordinates (degrees): d = exp(h a₁)
/// exp(v a₂) x̂, x̂ the primary gaze direction (the third axis). For UPAT, +h is adduction
/// of the right eye and +v elevation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Gaze {
    /// Horizontal angle (deg), about the first joint axis.
    pub horizontal: f64,
    /// Vertical angle (deg), about the second joint axis.
    pub vertical: f64,
}

impl Gaze {
    /// A gaze direction (degrees).
    pub const fn new(horizontal: f64, vertical: f64) -> Self {
        Self {
            horizontal,
            vertical,
        }
    }
}

/// The planned scan path: gaze targets visited in order from the primary position.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SaccadePlan {
    /// Targets; saccade i goes from target i − 1 (the primary position for i = 0) to i.
    pub targets: Vec<Gaze>,
    /// Fixation before the first saccade (s).
    pub initial_fixation: f64,
    /// Fixation after each saccade (s).
    pub fixation: f64,
    /// Spacing of the key orientations (s).
    pub key_interval: f64,
    /// Frame rate of the sampled motion (Hz).
    pub frame_rate: f64,
}

impl Default for SaccadePlan {
    /// Ten saccades of 5–40°: horizontal 15 (the UPAT reference), 30, 5, 20, 40 and 30°,
    /// vertical 20°, horizontal 20° at 20° elevation (the half-angle case), and two oblique
    /// ones; 100 ms initial and 150 ms intersaccadic fixations, keys every 1 ms, 1 kHz.
    fn default() -> Self {
        Self {
            targets: vec![
                Gaze::new(15.0, 0.0),
                Gaze::new(-15.0, 0.0),
                Gaze::new(-10.0, 0.0),
                Gaze::new(10.0, 0.0),
                Gaze::new(-30.0, 0.0),
                Gaze::new(0.0, 0.0),
                Gaze::new(0.0, 20.0),
                Gaze::new(20.0, 20.0),
                Gaze::new(0.0, -10.0),
                Gaze::new(-20.0, 15.0),
            ],
            initial_fixation: 0.1,
            fixation: 0.15,
            key_interval: 0.001,
            frame_rate: 1000.0,
        }
    }
}

/// One planned saccade.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Saccade {
    /// Start gaze.
    pub from: Gaze,
    /// End gaze.
    pub to: Gaze,
    /// Onset time (s).
    pub onset: f64,
    /// Duration (s), main sequence.
    pub duration: f64,
    /// Amplitude (deg): rotation angle between the start and end orientations.
    pub amplitude: f64,
    /// Main-sequence peak velocity it was planned for (°/s).
    pub planned_peak_velocity: f64,
    /// Profile exponent k.
    pub profile_exponent: f64,
    /// Rotation vectors r = tan(θ/2)·n of the start and end orientations.
    pub r_start: Vector3<f64>,
    /// See `r_start`.
    pub r_end: Vector3<f64>,
}

/// One frame of the planned motion.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MotionFrame {
    /// Time (s).
    pub t: f64,
    /// Orientation (world_from_globe).
    pub rotation: SO3,
    /// Body angular velocity ω (rad/s).
    pub omega: Vector3<f64>,
    /// Body angular acceleration ω̇ (rad/s²).
    pub omega_dot: Vector3<f64>,
    /// Joint coordinates q (rad).
    pub q: [f64; 3],
    /// Coordinate rates q̇ (rad/s).
    pub qdot: [f64; 3],
}

/// The planned motion: saccades, the spline and its frames.
#[derive(Debug, Clone)]
pub struct PlannedMotion {
    /// The saccades in time order.
    pub saccades: Vec<Saccade>,
    /// The interpolating spline through the key orientations.
    pub spline: CubicBSpline<SO3>,
    /// Frames at the plan's frame rate.
    pub frames: Vec<MotionFrame>,
}

/// Mean of (1 − |x|ᵏ)² over x ∈ [−1, 1]: 1 − 2/(k+1) + 1/(2k+1).
fn profile_mean(k: f64) -> f64 {
    1.0 - 2.0 / (k + 1.0) + 1.0 / (2.0 * k + 1.0)
}

/// Normalised position s(τ) ∈ [0, 1] of the profile with exponent k.
fn profile_position(k: f64, tau: f64) -> f64 {
    let tau = tau.clamp(0.0, 1.0);
    let x = 2.0 * tau - 1.0;
    let f = |x: f64| {
        let a = x.abs();
        x - 2.0 * x.signum() * a.powf(k + 1.0) / (k + 1.0)
            + x.signum() * a.powf(2.0 * k + 1.0) / (2.0 * k + 1.0)
    };
    let f1 = f(1.0);
    (f(x) + f1) / (2.0 * f1)
}

/// Rotation vector r = tan(θ/2)·n of a rotation (θ < π).
pub fn rodrigues(r: &SO3) -> Vector3<f64> {
    let q = r.quaternion();
    let w = if q.w < 0.0 { -1.0 } else { 1.0 };
    Vector3::new(q.i, q.j, q.k) * (w / q.w.abs())
}

/// The rotation of a rotation vector r = tan(θ/2)·n: quaternion ∝ (1, r).
pub fn from_rodrigues(r: &Vector3<f64>) -> SO3 {
    SO3::from_unit_quaternion(UnitQuaternion::new_normalize(Quaternion::new(
        1.0, r.x, r.y, r.z,
    )))
}

/// The Listing orientation looking along gaze `g`: the rotation taking the primary
/// direction to the gaze direction about an axis in Listing's plane.
///
/// # Errors
/// [`EyeError::GazeOutOfRange`] when the orientation's joint coordinates leave the model's
/// ranges.
pub fn listing_orientation(plant: &EyePlant, g: &Gaze) -> Result<SO3, EyeError> {
    let deg = std::f64::consts::PI / 180.0;
    let primary = plant.axes[2];
    let d = SO3::exp(&(plant.axes[0] * (g.horizontal * deg)))
        .compose(&SO3::exp(&(plant.axes[1] * (g.vertical * deg))))
        .act(&primary);
    let axis = primary.cross(&d);
    let s = axis.norm();
    let c = primary.dot(&d);
    let r = if s < 1e-15 {
        SO3::identity()
    } else {
        SO3::exp(&(axis / s * s.atan2(c)))
    };
    let q = plant.coordinates(&r)?;
    check_range(
        plant,
        &q,
        &format!("gaze target ({}°, {}°)", g.horizontal, g.vertical),
    )?;
    Ok(r)
}

fn check_range(plant: &EyePlant, q: &[f64; 3], what: &str) -> Result<(), EyeError> {
    for k in 0..3 {
        let [lo, hi] = plant.ranges[k];
        if !(q[k] >= lo - 1e-12 && q[k] <= hi + 1e-12) {
            return Err(EyeError::GazeOutOfRange {
                what: what.to_owned(),
                coordinate: plant.coordinate_names[k].clone(),
                value: q[k],
                min: lo,
                max: hi,
            });
        }
    }
    Ok(())
}

/// Plans the scan path: saccades, keys, spline and frames.
///
/// # Errors
/// [`EyeError::InvalidPlan`] for no targets or bad timing values, [`EyeError::GazeOutOfRange`]
/// for a target (or a planned frame) outside the joint ranges, [`EyeError::Spline`] when the
/// spline cannot be built (fewer key orientations than it needs, or no convergence).
pub fn plan(plant: &EyePlant, plan: &SaccadePlan) -> Result<PlannedMotion, EyeError> {
    let bad = |what: &str, value: f64| EyeError::InvalidPlan {
        what: what.to_owned(),
        value,
    };
    if plan.targets.is_empty() {
        return Err(bad("number of gaze targets", 0.0));
    }
    for (what, v) in [
        ("initial fixation (s)", plan.initial_fixation),
        ("fixation (s)", plan.fixation),
    ] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(bad(what, v));
        }
    }
    if !(plan.key_interval.is_finite() && plan.key_interval > 0.0) {
        return Err(bad("key interval (s)", plan.key_interval));
    }
    if !(plan.frame_rate.is_finite() && plan.frame_rate > 0.0) {
        return Err(bad("frame rate (Hz)", plan.frame_rate));
    }
    let mut saccades = Vec::with_capacity(plan.targets.len());
    let mut from = Gaze::new(0.0, 0.0);
    let mut r_from = listing_orientation(plant, &from)?;
    let mut t = plan.initial_fixation;
    for to in &plan.targets {
        let r_to = listing_orientation(plant, to)?;
        let amplitude = r_from.between(&r_to).angle().to_degrees();
        if amplitude.is_nan() || amplitude < 1.0 {
            return Err(bad("saccade amplitude (deg; at least 1°)", amplitude));
        }
        let duration = main_sequence_duration(amplitude);
        let keys_in_saccade = (duration / plan.key_interval).floor() as usize + 1;
        if keys_in_saccade < MIN_KEYS_PER_SACCADE {
            return Err(EyeError::Spline {
                message: format!(
                    "the {amplitude:.1}° saccade to ({}°, {}°) lasts {:.1} ms and gets {keys_in_saccade} key orientations at the \
                     {:.1} ms key interval; at least {MIN_KEYS_PER_SACCADE} are needed to resolve its velocity profile",
                    to.horizontal,
                    to.vertical,
                    duration * 1e3,
                    plan.key_interval * 1e3
                ),
            });
        }
        let peak = main_sequence_peak_velocity(amplitude);
        // mean/peak of the profile = A/(V·D)
        let target = amplitude / (peak * duration);
        let (mut lo, mut hi) = (2.0, 200.0);
        if !(target > profile_mean(lo) && target < profile_mean(hi)) {
            return Err(bad(
                "mean-to-peak velocity ratio of the main sequence (unreachable)",
                target,
            ));
        }
        for _ in 0..100 {
            let mid = 0.5 * (lo + hi);
            if profile_mean(mid) < target {
                lo = mid
            } else {
                hi = mid
            }
        }
        saccades.push(Saccade {
            from,
            to: *to,
            onset: t,
            duration,
            amplitude,
            planned_peak_velocity: peak,
            profile_exponent: 0.5 * (lo + hi),
            r_start: rodrigues(&r_from),
            r_end: rodrigues(&r_to),
        });
        t += duration + plan.fixation;
        from = *to;
        r_from = r_to;
    }
    let end = t;
    // keys on a uniform grid covering [0, end]
    let n_keys = (end / plan.key_interval).ceil() as usize + 1;
    let keys: Vec<SO3> = (0..n_keys)
        .map(|i| orientation_at(&saccades, i as f64 * plan.key_interval))
        .collect();
    let spline = CubicBSpline::interpolate_keys(0.0, plan.key_interval, &keys).map_err(|e| {
        EyeError::Spline {
            message: e.to_string(),
        }
    })?;
    let dt = 1.0 / plan.frame_rate;
    let n_frames =
        ((end / dt).floor() as usize).min(((spline.end_time()) / dt).floor() as usize) + 1;
    let mut frames = Vec::with_capacity(n_frames);
    for i in 0..n_frames {
        let t = i as f64 * dt;
        let s = spline.evaluate(t).map_err(|e| EyeError::Spline {
            message: e.to_string(),
        })?;
        let q = plant.coordinates(&s.pose)?;
        check_range(plant, &q, &format!("planned frame at t = {t} s"))?;
        let sm = plant.world_axes(&q);
        let w_world = s.pose.act(&s.velocity);
        let qdot = sm
            .lu()
            .solve(&w_world)
            .ok_or_else(|| bad("joint Jacobian singular at planned frame (s)", t))?;
        frames.push(MotionFrame {
            t,
            rotation: s.pose,
            omega: s.velocity,
            omega_dot: s.acceleration,
            q,
            qdot: [qdot.x, qdot.y, qdot.z],
        });
    }
    Ok(PlannedMotion {
        saccades,
        spline,
        frames,
    })
}

/// The exact (pre-spline) planned orientation at time t.
pub fn orientation_at(saccades: &[Saccade], t: f64) -> SO3 {
    let mut r = saccades.first().map_or(Vector3::zeros(), |s| s.r_start);
    for s in saccades {
        if t >= s.onset {
            let tau = (t - s.onset) / s.duration;
            let p = profile_position(s.profile_exponent, tau);
            r = s.r_start + (s.r_end - s.r_start) * p;
        }
    }
    from_rodrigues(&r)
}

/// Torsion of an orientation in Listing's coordinates: the angle (deg) of the rotation
/// vector's component along the primary direction, 2·atan(r·x̂).
pub fn listing_torsion_deg(plant: &EyePlant, r: &SO3) -> f64 {
    2.0 * rodrigues(r).dot(&plant.axes[2]).atan().to_degrees()
}

/// Half-angle rule: the angle (deg) between the world angular velocity and the plane whose
/// normal bisects the primary and the current gaze directions (0 for Listing motions).
pub fn half_angle_deviation_deg(plant: &EyePlant, frame: &MotionFrame) -> f64 {
    let primary = plant.axes[2];
    let gaze = frame.rotation.act(&primary);
    let normal = (primary + gaze).normalize();
    let w = frame.rotation.act(&frame.omega);
    let n = w.norm();
    if n == 0.0 {
        0.0
    } else {
        (w.dot(&normal) / n).clamp(-1.0, 1.0).asin().to_degrees()
    }
}
