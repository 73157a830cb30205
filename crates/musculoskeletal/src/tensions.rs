//! Wire tensions by inverse dynamics over a motion — study B's two-step method (Nakamura,
//! Yamane et al.; `MISSION.md`, study B step 2), on an OpenSim model, frames in parallel:
//!
//! 1. generalized forces τ_G by recursive Newton–Euler from the coordinates (padded, low-pass
//!    filtered and fitted with quintic GCV splines, differentiated — as OpenSim's
//!    `InverseDynamicsTool` does);
//! 2. ground contact forces f_C by the contact QP ([`optim::contact_forces_with`]) using only
//!    the six rows of the floating root joint, over the foot contact points that are down in
//!    that frame ([`ContactSetup`]);
//! 3. `τ' = τ_G − J_Cᵀ f_C`, folded onto the independent coordinates, and the wire tensions by
//!    the relaxed LP ([`optim::tension_with`]): Hill bounds `0 ≤ f ≤ f_max(l, v)` (rigid
//!    tendon, full activation, passive force included), the bias toward f* = 0, and
//!    equalisation inside the model's muscle groups; the torque slack δ_s is reported per
//!    coordinate.
//!
//! With measured external loads the tensions use τ_G with the loads applied (step 2 is then
//! only an estimate, compared with the measured forces foot by foot in
//! [`TensionAnalysis::contact_check`]).

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicUsize, Ordering};

use nalgebra::Vector3;
use optim::{
    ContactFrame, ContactModel, ContactPoint, FrictionModel, ProblemBuilder, SolverSettings,
    SparseMatrix, TensionFrame, TensionModel, TensionObjective, contact_forces_with, tension_with,
};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::dynamics::{AppliedLoad, DynamicsData};
use crate::error::{MusculoskeletalError, Result};
use crate::model::Model;
use crate::motion::{ProcessedCoordinates, Storage};
use crate::paths::PathData;
pub use crate::tools::SkippedFrame;
use crate::tools::{BadFrame, CoordinateMap, LoadsAt};

/// A candidate ground-contact point fixed on a body.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ContactPointSpec {
    /// Point name (e.g. the marker it comes from).
    pub name: String,
    /// Body name.
    pub body: String,
    /// Location in the body frame (m).
    pub location: [f64; 3],
}

/// Where the feet can push on the ground, and when a point counts as down.
///
/// The ground is the plane `x[up] = ground_height` with outward normal `+up` (OpenSim's lab
/// frame: y up, height 0). A point is down in a frame when its height is within `threshold`
/// of the lowest height that point reaches over the motion (so markers glued a few
/// centimetres above the sole work as points); the force acts at the point's projection onto
/// the ground plane.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ContactSetup {
    /// Candidate points.
    pub points: Vec<ContactPointSpec>,
    /// Up axis of the ground frame (0, 1 or 2). Default 1 (y).
    #[serde(default = "default_up")]
    pub up: usize,
    /// Height of the ground plane (m). Default 0.
    #[serde(default)]
    pub ground_height: f64,
    /// Height above its own lowest position below which a point is down (m). Default 0.04.
    #[serde(default = "default_threshold")]
    pub threshold: f64,
    /// Coulomb friction coefficient. Default 0.8.
    #[serde(default = "default_friction")]
    pub friction: f64,
    /// Exact cone or inscribed pyramid.
    #[serde(default)]
    pub friction_model: FrictionModel,
}

fn default_up() -> usize {
    1
}
fn default_threshold() -> f64 {
    0.04
}
fn default_friction() -> f64 {
    0.8
}

impl ContactSetup {
    /// Contact points from the model's markers on the feet: every marker fixed on a body whose
    /// name starts with `calcn` or `toes` (OpenSim's foot segments), with the defaults above.
    ///
    /// # Errors
    /// [`MusculoskeletalError::InvalidInput`] if the model has no such marker.
    pub fn from_foot_markers(model: &Model) -> Result<ContactSetup> {
        let points: Vec<ContactPointSpec> = model
            .description()
            .markers
            .iter()
            .filter_map(|m| {
                let body = m.body.rsplit('/').next().unwrap_or(&m.body);
                (body.starts_with("calcn") || body.starts_with("toes")).then(|| ContactPointSpec {
                    name: m.name.clone(),
                    body: body.to_string(),
                    location: m.location,
                })
            })
            .collect();
        if points.is_empty() {
            return Err(MusculoskeletalError::InvalidInput {
                what: format!("model `{}`", model.description().name),
                message: "no marker on a `calcn*` or `toes*` body to use as a contact point; \
                          give the contact points explicitly"
                    .into(),
            });
        }
        Ok(ContactSetup {
            points,
            up: default_up(),
            ground_height: 0.0,
            threshold: default_threshold(),
            friction: default_friction(),
            friction_model: FrictionModel::default(),
        })
    }

    fn validate(&self) -> Result<()> {
        let bad = |what: &str, message: String| MusculoskeletalError::InvalidInput {
            what: format!("contact setup: {what}"),
            message,
        };
        if self.up > 2 {
            return Err(bad("up", format!("axis {} is not 0, 1 or 2", self.up)));
        }
        for (what, v, ok) in [
            (
                "ground_height",
                self.ground_height,
                self.ground_height.is_finite(),
            ),
            (
                "threshold",
                self.threshold,
                self.threshold.is_finite() && self.threshold >= 0.0,
            ),
            (
                "friction",
                self.friction,
                self.friction.is_finite() && self.friction >= 0.0,
            ),
        ] {
            if !ok {
                return Err(bad(
                    what,
                    format!("{v} is not a finite, non-negative value"),
                ));
            }
        }
        if self.points.is_empty() {
            return Err(bad("points", "no contact point".into()));
        }
        for p in &self.points {
            if !p.location.iter().all(|v| v.is_finite()) {
                return Err(bad(
                    &format!("point `{}`", p.name),
                    format!("location {:?} is not finite", p.location),
                ));
            }
        }
        Ok(())
    }
}

/// Which wires are equalised together (the `E_G` rows of the LP).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum GroupSource {
    /// The model's `ObjectGroup`s of muscles (roles such as `knee_ext_r`). A group that is
    /// the union of smaller groups it contains (e.g. `right_leg`, all muscles of a leg) groups
    /// groups rather than naming a role, and is left out (listed in
    /// [`TensionAnalysis::groups_skipped`]).
    #[default]
    ObjectGroups,
    /// Given groups: (name, member muscle names).
    Named(Vec<(String, Vec<String>)>),
    /// No equalisation.
    None,
}

/// Options of [`tension_analysis`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TensionOptions {
    /// Low-pass cut-off for the coordinates (Hz); `None`: no filtering. Default 6 Hz (the
    /// value of OpenSim's example inverse-dynamics setups).
    pub lowpass_cutoff: Option<f64>,
    /// First and last time (s); `None`: the whole motion.
    pub time_range: Option<(f64, f64)>,
    /// Solve every `step_interval`-th frame (default 1).
    pub step_interval: usize,
    /// Foot contact points; `None`: [`ContactSetup::from_foot_markers`] when the model has a
    /// floating root, no contact otherwise.
    pub contact: Option<ContactSetup>,
    /// Muscle groups for the equalisation rows.
    pub groups: GroupSource,
    /// `a_s`: weight of the torque slack per N·m (or N). Default 1e4: an exact torque costs
    /// 1/r per N·m in tension, so the slack stays zero whenever the wires can produce the
    /// torque through moment arms longer than 0.1 mm.
    pub torque_weight: f64,
    /// `a_f`: weight of the bias slack |f − f*| per N (f* = 0). Default 1.
    pub bias_weight: f64,
    /// `a_m`: weight of each equalisation row |f̄_m − f_k| per N. Default 0.5.
    pub group_weight: f64,
    /// Upper bounds from Hill's model at the frame's length and speed (true, default) or the
    /// maximum isometric force F₀.
    pub hill_bounds: bool,
    /// Largest Hill bound, as a multiple of F₀ (default 3: the eccentric plateau, ~1.8 F₀,
    /// plus the passive force of a fibre stretched to ~1.6 optimal lengths). A pose held far
    /// outside a muscle's range (coordinates the motion does not drive) stretches its fibre
    /// until the exponential passive curve gives bounds of 10⁹ N, which wreck the LP's
    /// conditioning; those bounds are capped and the wires listed in
    /// [`TensionAnalysis::overstretched`].
    pub max_bound: f64,
    /// The paper's LP (default) or the sum-of-squares QP variant.
    pub objective: TensionObjective,
    /// What to do with a frame that cannot be solved (a path failure, a solver failure).
    pub on_bad_frame: BadFrame,
    /// Torque slack above which a frame is listed as not reachable by the wires (N·m or N).
    /// Default 1e-6.
    pub slack_tolerance: f64,
    /// Interior-point settings (default: clarabel's, without iterative refinement).
    pub solver: SolverSettings,
}

impl Default for TensionOptions {
    fn default() -> Self {
        TensionOptions {
            lowpass_cutoff: Some(6.0),
            time_range: None,
            step_interval: 1,
            contact: None,
            groups: GroupSource::default(),
            torque_weight: 1e4,
            bias_weight: 1.0,
            group_weight: 0.5,
            hill_bounds: true,
            max_bound: 3.0,
            objective: TensionObjective::Linear,
            on_bad_frame: BadFrame::Fail,
            slack_tolerance: 1e-6,
            // no iterative refinement: clarabel certifies its tolerances on the true residuals
            // either way, and the KKT solves are most of the LP's time
            solver: SolverSettings {
                refinement_max_iter: 0,
                ..SolverSettings::default()
            },
        }
    }
}

/// Estimated against measured ground force, one foot and one axis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ContactCheck {
    /// Foot key (`r`, `l`, or a body name).
    pub foot: String,
    /// Axis of the ground frame (0 = x, 1 = y, 2 = z).
    pub axis: usize,
    /// RMS of estimated − measured over the frames (N).
    pub rms_error: f64,
    /// Largest |estimated − measured| (N).
    pub peak_error: f64,
    /// Largest |measured| (N), for scale.
    pub peak_measured: f64,
    /// Correlation of estimated and measured (NaN-free: 0 when either is constant).
    pub correlation: f64,
}

/// A frame whose torques the wires could not produce exactly.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SlackFrame {
    /// Frame time (s).
    pub time: f64,
    /// Coordinates with slack above the tolerance, with the slack (N·m or N).
    pub coordinates: Vec<(String, f64)>,
}

/// Output of [`tension_analysis`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TensionAnalysis {
    /// `time` + one column per wire (muscle, N).
    pub tensions: Storage,
    /// The same columns: the upper bounds f_max(l, v) of the LP (N).
    pub bounds: Storage,
    /// `time` + the signed torque residual `τ' − R f` per LP coordinate (N·m or N).
    pub residuals: Storage,
    /// `time` + per foot `<foot>_force_{x,y,z}` (N), `<foot>_cop_{x,y,z}` (m; 0 when the
    /// foot carries no load) and `<foot>_torque_{x,y,z}` (the free moment about the CoP, N·m),
    /// then the six root-row residuals `root_<coordinate>` of the
    /// contact QP; `None` without contact.
    pub contact: Option<Storage>,
    /// With measured loads: `time` + per foot `<foot>_measured_{x,y,z}` (N).
    pub measured: Option<Storage>,
    /// With measured loads: per foot and axis, estimated vs measured.
    pub contact_check: Vec<ContactCheck>,
    /// The coordinates of the LP's torque rows (independent, unlocked, not the root).
    pub equations: Vec<String>,
    /// The root joint's coordinates (empty for a model fixed to the ground).
    pub root: Vec<String>,
    /// Equalisation groups used: (name, members).
    pub groups: Vec<(String, Vec<String>)>,
    /// Model groups left out (unions of other groups) or with fewer than two wires.
    pub groups_skipped: Vec<String>,
    /// Largest torque slack over frames and coordinates (N·m or N).
    pub max_slack: f64,
    /// Frames with slack above the tolerance.
    pub slack_frames: Vec<SlackFrame>,
    /// Per wire: the number of frames its path was shorter than the tendon slack length
    /// (f_max = 0: a slack rigid tendon cannot pull). Only wires with a non-zero count.
    pub slack_tendons: Vec<(String, usize)>,
    /// Per wire: the number of frames its Hill bound was capped at
    /// [`TensionOptions::max_bound`]·F₀. Only wires with a non-zero count.
    pub overstretched: Vec<(String, usize)>,
    /// Frames left out.
    pub skipped: Vec<SkippedFrame>,
}

/// The foot key of a body: its side suffix (`_r` → `r`, `_l` → `l`), else its name.
pub fn foot_of(body: &str) -> String {
    if body.ends_with("_r") {
        "r".into()
    } else if body.ends_with("_l") {
        "l".into()
    } else {
        body.to_string()
    }
}

/// The coordinates of the root joint, when it is a free (six-coordinate) joint to ground.
fn root_coordinates(model: &Model) -> Vec<usize> {
    let sk = model.skeleton();
    for b in 1..=sk.nbody() {
        if sk.parent(b) != 0 {
            continue;
        }
        let joint = sk.joint_name(b);
        let coords: Vec<usize> = (0..model.ncoord())
            .filter(|&k| model.coordinates()[k].joint == joint)
            .collect();
        if coords.len() == 6 {
            return coords;
        }
    }
    Vec::new()
}

/// Resolved equalisation groups: (group name, wire indices) per group, and the names skipped.
pub type ResolvedGroups = (Vec<(String, Vec<usize>)>, Vec<String>);

/// The equalisation groups of `source` as indices into `wires` (model muscle indices): members
/// sorted and deduplicated, groups of fewer than two wires skipped, and — for the model's own
/// ObjectGroups — a group made only of smaller groups skipped too (a group of groups).
///
/// # Errors
/// [`MusculoskeletalError::UnknownReference`] for a named member that is not among `wires`.
pub fn resolve_groups(
    model: &Model,
    wires: &[usize],
    source: &GroupSource,
) -> Result<ResolvedGroups> {
    let index = |name: &str| {
        wires
            .iter()
            .position(|&m| model.description().muscles[m].name == name)
    };
    let mut skipped = Vec::new();
    let raw: Vec<(String, Vec<usize>)> = match source {
        GroupSource::None => Vec::new(),
        GroupSource::Named(groups) => groups
            .iter()
            .map(|(name, members)| {
                let idx = members
                    .iter()
                    .map(|m| {
                        index(m).ok_or_else(|| MusculoskeletalError::UnknownReference {
                            context: format!("muscle group `{name}`"),
                            kind: "muscle",
                            name: m.clone(),
                        })
                    })
                    .collect::<Result<Vec<_>>>()?;
                Ok((name.clone(), idx))
            })
            .collect::<Result<_>>()?,
        GroupSource::ObjectGroups => model
            .description()
            .groups
            .iter()
            .map(|g| {
                (
                    g.name.clone(),
                    g.members.iter().filter_map(|m| index(m)).collect(),
                )
            })
            .collect(),
    };
    let mut groups = Vec::new();
    for (i, (name, mut members)) in raw.iter().cloned().enumerate() {
        members.sort_unstable();
        members.dedup();
        if members.len() < 2 {
            skipped.push(name);
            continue;
        }
        if matches!(source, GroupSource::ObjectGroups) {
            // the union of the smaller groups it contains covers it: a group of groups
            let mut covered = vec![false; members.len()];
            for (j, (_, other)) in raw.iter().enumerate() {
                if j != i
                    && !other.is_empty()
                    && other.len() < members.len()
                    && other.iter().all(|w| members.contains(w))
                {
                    for w in other {
                        if let Ok(p) = members.binary_search(w) {
                            covered[p] = true;
                        }
                    }
                }
            }
            if covered.iter().all(|&c| c) {
                skipped.push(name);
                continue;
            }
        }
        groups.push((name, members));
    }
    Ok((groups, skipped))
}

/// Per-thread workspace.
struct Work {
    paths: PathData,
    dynamics: DynamicsData,
    pb: ProblemBuilder,
    q: Vec<f64>,
    u: Vec<f64>,
    a: Vec<f64>,
    raw: [Vec<f64>; 3],
    /// Generalized force of a unit world force (OpenSim order), per active point and axis.
    g: Vec<Vec<f64>>,
}

/// One solved frame.
struct Solved {
    tensions: Vec<f64>,
    f_max: Vec<f64>,
    residual: Vec<f64>,
    /// Per foot (in `feet` order): force, CoP; then the six root residuals.
    contact: Vec<f64>,
    measured: Vec<f64>,
    slack_tendons: Vec<usize>,
    overstretched: Vec<usize>,
}

/// Everything the frames share.
struct Shared<'a> {
    model: &'a Model,
    processed: &'a ProcessedCoordinates,
    map: &'a CoordinateMap,
    wires: &'a [usize],
    equations: &'a [usize],
    root: &'a [usize],
    contact: Option<&'a ContactSetup>,
    /// Per contact point: skeleton body index, lowest height over the motion.
    point_body: &'a [usize],
    lowest: &'a [f64],
    feet: &'a [String],
    point_foot: &'a [usize],
    tension_model: &'a TensionModel,
    loads: Option<&'a LoadsAt<'a>>,
    options: &'a TensionOptions,
}

/// Wire tensions, contact forces and torque residuals at every frame of `motion`
/// (coordinates), with the measured external `loads` if given. `progress` is called with the
/// fraction of frames done.
///
/// # Errors
/// As [`ProcessedCoordinates::new`] and [`CoordinateMap::new`]; a contact point on an unknown
/// body, an invalid contact setup or group; with [`BadFrame::Fail`], the first frame that
/// cannot be solved, naming its time; no frame left.
pub fn tension_analysis(
    model: &Model,
    motion: &Storage,
    loads: Option<&LoadsAt<'_>>,
    options: &TensionOptions,
    progress: &(dyn Fn(f64) + Sync),
) -> Result<TensionAnalysis> {
    let wires: Vec<usize> = (0..model.nmuscle())
        .filter(|&m| model.applies_force(m))
        .collect();
    let root = root_coordinates(model);
    let equations: Vec<usize> = (0..model.ncoord())
        .filter(|&k| !model.is_dependent(k) && !model.coordinates()[k].locked && !root.contains(&k))
        .collect();
    let (groups, groups_skipped) = resolve_groups(model, &wires, &options.groups)?;
    let contact = match (&options.contact, root.is_empty()) {
        (Some(c), _) => Some(c.clone()),
        (None, false) => Some(ContactSetup::from_foot_markers(model)?),
        (None, true) => None,
    };
    if let Some(c) = &contact {
        c.validate()?;
    }
    let point_body: Vec<usize> = contact
        .iter()
        .flat_map(|c| &c.points)
        .map(|p| {
            model
                .body_index(&p.body)
                .ok_or_else(|| MusculoskeletalError::UnknownReference {
                    context: format!("contact point `{}`", p.name),
                    kind: "body",
                    name: p.body.clone(),
                })
        })
        .collect::<Result<_>>()?;
    let mut feet: Vec<String> = Vec::new();
    let point_foot: Vec<usize> = contact
        .iter()
        .flat_map(|c| &c.points)
        .map(|p| {
            let f = foot_of(&p.body);
            feet.iter().position(|x| *x == f).unwrap_or_else(|| {
                feet.push(f);
                feet.len() - 1
            })
        })
        .collect();

    // 1. coordinates as the InverseDynamicsTool processes them
    let rot = |l: &str| {
        model
            .coordinate_index(l)
            .is_some_and(|k| model.is_rotational(k))
    };
    // the motion's own rows by default (a filtered motion is padded beyond them)
    let (t0, t1) = match motion.time() {
        [] => (f64::NEG_INFINITY, f64::INFINITY),
        t => (t[0], t[t.len() - 1]),
    };
    let range = options.time_range.unwrap_or((t0, t1));
    let processed = ProcessedCoordinates::new(motion, options.lowpass_cutoff, rot, range)?;
    let map = CoordinateMap::new(model, &processed.table)?;
    let step = options.step_interval.max(1);
    let times: Vec<f64> = processed
        .frame_times
        .iter()
        .copied()
        .step_by(step)
        .collect();

    // the lowest height each contact point reaches over the frames
    let (nc, ncol) = (model.ncoord(), processed.table.ncol());
    let lowest: Vec<f64> = match &contact {
        None => Vec::new(),
        Some(c) => {
            let heights: Vec<Vec<f64>> = times
                .par_iter()
                .map_init(
                    || (DynamicsData::new(model), vec![0.0; ncol], vec![0.0; nc]),
                    |(data, raw, q), &t| {
                        processed.evaluate_into(0, t, raw);
                        map.fill(model, raw, q);
                        let poses = model.body_poses(data, q)?;
                        Ok(c.points
                            .iter()
                            .zip(&point_body)
                            .map(|(p, &b)| poses[b].act_point(&Vector3::from(p.location))[c.up])
                            .collect())
                    },
                )
                .collect::<Result<_>>()?;
            (0..c.points.len())
                .map(|i| heights.iter().map(|h| h[i]).fold(f64::INFINITY, f64::min))
                .collect()
        }
    };

    let tension_model = TensionModel::uniform(
        equations.len(),
        wires.len(),
        groups.iter().map(|(_, m)| m.clone()).collect(),
        options.torque_weight,
        options.bias_weight,
        options.group_weight,
    );
    tension_model.validate()?;
    let shared = Shared {
        model,
        processed: &processed,
        map: &map,
        wires: &wires,
        equations: &equations,
        root: &root,
        contact: contact.as_ref(),
        point_body: &point_body,
        lowest: &lowest,
        feet: &feet,
        point_foot: &point_foot,
        tension_model: &tension_model,
        loads,
        options,
    };

    // 2–3. every frame
    let done = AtomicUsize::new(0);
    let nt = times.len();
    let solved: Vec<std::result::Result<Solved, SkippedFrame>> = times
        .par_iter()
        .map_init(
            || Work {
                paths: PathData::new(model),
                dynamics: DynamicsData::new(model),
                pb: ProblemBuilder::new(0),
                q: vec![0.0; nc],
                u: vec![0.0; nc],
                a: vec![0.0; nc],
                raw: [vec![0.0; ncol], vec![0.0; ncol], vec![0.0; ncol]],
                g: Vec::new(),
            },
            |w, &t| {
                let r = solve_frame(&shared, t, w).map_err(|e| SkippedFrame {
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

    // collect
    let mut skipped = Vec::new();
    let (mut out_t, mut ten, mut bnd, mut res, mut con, mut mea) = (
        Vec::new(),
        Vec::new(),
        Vec::new(),
        Vec::new(),
        Vec::new(),
        Vec::new(),
    );
    let mut slack_count = vec![0usize; wires.len()];
    let mut stretch_count = vec![0usize; wires.len()];
    let mut slack_frames = Vec::new();
    let mut max_slack = 0.0_f64;
    for (&t, r) in times.iter().zip(solved) {
        match r {
            Ok(s) => {
                let over: Vec<(String, f64)> = s
                    .residual
                    .iter()
                    .zip(&equations)
                    .filter(|(r, _)| r.abs() > options.slack_tolerance)
                    .map(|(r, &k)| (model.coordinates()[k].name.clone(), *r))
                    .collect();
                if !over.is_empty() {
                    slack_frames.push(SlackFrame {
                        time: t,
                        coordinates: over,
                    });
                }
                max_slack = s.residual.iter().fold(max_slack, |m, r| m.max(r.abs()));
                for &j in &s.slack_tendons {
                    slack_count[j] += 1;
                }
                for &j in &s.overstretched {
                    stretch_count[j] += 1;
                }
                out_t.push(t);
                ten.extend(s.tensions);
                bnd.extend(s.f_max);
                res.extend(s.residual);
                con.extend(s.contact);
                mea.extend(s.measured);
            }
            Err(s) => {
                let tool = motion.source().map_or_else(
                    || "tension".to_string(),
                    |p| format!("{}: tension", p.display()),
                );
                options.on_bad_frame.apply(&tool, s, &mut skipped)?
            }
        }
    }
    if out_t.is_empty() {
        return Err(crate::tools::nothing_solved("tension analysis", &skipped));
    }
    let name = |m: usize| model.description().muscles[m].name.clone();
    let coord = |k: usize| model.coordinates()[k].name.clone();
    let wire_names: Vec<String> = wires.iter().map(|&m| name(m)).collect();
    let tensions = Storage::new("Tensions", wire_names.clone(), out_t.clone(), ten, false)?;
    let bounds = Storage::new(
        "Tension bounds",
        wire_names.clone(),
        out_t.clone(),
        bnd,
        false,
    )?;
    let residuals = Storage::new(
        "Torque residuals",
        equations.iter().map(|&k| coord(k)).collect(),
        out_t.clone(),
        res,
        false,
    )?;
    let axes = ["x", "y", "z"];
    let contact_table = match contact {
        None => None,
        Some(_) => {
            let mut labels = Vec::new();
            for f in &feet {
                for kind in ["force", "cop", "torque"] {
                    for a in axes {
                        labels.push(format!("{f}_{kind}_{a}"));
                    }
                }
            }
            labels.extend(root.iter().map(|&k| format!("root_{}", coord(k))));
            Some(Storage::new(
                "Contact forces",
                labels,
                out_t.clone(),
                con,
                false,
            )?)
        }
    };
    let (measured, contact_check) = match (&contact_table, loads) {
        (Some(estimated), Some(_)) => {
            let labels = feet
                .iter()
                .flat_map(|f| axes.iter().map(move |a| format!("{f}_measured_{a}")))
                .collect();
            let m = Storage::new("Measured ground forces", labels, out_t.clone(), mea, false)?;
            let checks = contact_checks(estimated, &m, &feet);
            (Some(m), checks)
        }
        _ => (None, Vec::new()),
    };
    let counted = |counts: &[usize]| -> Vec<(String, usize)> {
        wire_names
            .iter()
            .zip(counts)
            .filter(|(_, c)| **c > 0)
            .map(|(n, c)| (n.clone(), *c))
            .collect()
    };
    let slack_tendons = counted(&slack_count);
    let overstretched = counted(&stretch_count);
    Ok(TensionAnalysis {
        tensions,
        bounds,
        residuals,
        contact: contact_table,
        measured,
        contact_check,
        equations: equations.iter().map(|&k| coord(k)).collect(),
        root: root.iter().map(|&k| coord(k)).collect(),
        groups: groups
            .into_iter()
            .map(|(n, m)| (n, m.into_iter().map(|j| wire_names[j].clone()).collect()))
            .collect(),
        groups_skipped,
        max_slack,
        slack_frames,
        slack_tendons,
        overstretched,
        skipped,
    })
}

/// Estimated vs measured, per foot and axis.
fn contact_checks(estimated: &Storage, measured: &Storage, feet: &[String]) -> Vec<ContactCheck> {
    let n = estimated.nrow();
    let mut out = Vec::new();
    for (fi, f) in feet.iter().enumerate() {
        for axis in 0..3 {
            let je = fi * 9 + axis;
            let jm = fi * 3 + axis;
            let e: Vec<f64> = (0..n)
                .map(|i| estimated.row(i).map_or(0.0, |r| r[je]))
                .collect();
            let m: Vec<f64> = measured.column(jm).collect();
            let d: Vec<f64> = e.iter().zip(&m).map(|(a, b)| a - b).collect();
            let rms = (d.iter().map(|x| x * x).sum::<f64>() / n as f64).sqrt();
            out.push(ContactCheck {
                foot: f.clone(),
                axis,
                rms_error: rms,
                peak_error: d.iter().fold(0.0, |a, x| a.max(x.abs())),
                peak_measured: m.iter().fold(0.0, |a, x| a.max(x.abs())),
                correlation: correlation(&e, &m),
            });
        }
    }
    out
}

/// Pearson correlation, 0 when either series is constant.
pub fn correlation(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    if n == 0 {
        return 0.0;
    }
    let ma = a[..n].iter().sum::<f64>() / n as f64;
    let mb = b[..n].iter().sum::<f64>() / n as f64;
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for i in 0..n {
        let (x, y) = (a[i] - ma, b[i] - mb);
        sab += x * y;
        saa += x * x;
        sbb += y * y;
    }
    if saa > 0.0 && sbb > 0.0 {
        sab / (saa * sbb).sqrt()
    } else {
        0.0
    }
}

/// One foot's loaded contact points, their forces (N) and normal forces (N), in one frame.
type FootLoad = (Vec<ContactPoint>, Vec<[f64; 3]>, Vec<f64>);

/// Solves one frame.
fn solve_frame(s: &Shared<'_>, t: f64, w: &mut Work) -> Result<Solved> {
    let model = s.model;
    for (d, out) in w.raw.iter_mut().enumerate() {
        s.processed.evaluate_into(d, t, out);
    }
    s.map.fill(model, &w.raw[0], &mut w.q);
    for (k, col) in s.map.columns.iter().enumerate() {
        w.u[k] = col.map_or(0.0, |j| w.raw[1][j]);
        w.a[k] = col.map_or(0.0, |j| w.raw[2][j]);
    }
    model.enforce_couplers(&mut w.q);
    model.enforce_coupler_rates(&w.q, &mut w.u, Some(&mut w.a));

    // inverse dynamics without the measured loads (what the contacts must supply) …
    let mut tau = model
        .inverse_dynamics(&mut w.dynamics, &w.q, &w.u, &w.a, &[])?
        .to_vec();
    // … and the measured loads, per foot
    let applied: Vec<AppliedLoad> = match s.loads {
        Some(l) => l(t, &w.q)?,
        None => Vec::new(),
    };
    let mut measured = Vec::new();
    if s.loads.is_some() && s.contact.is_some() {
        measured = vec![0.0; 3 * s.feet.len()];
        for l in &applied {
            let foot = foot_of(model.skeleton().body_name(l.body));
            if let Some(fi) = s.feet.iter().position(|f| *f == foot) {
                for a in 0..3 {
                    measured[3 * fi + a] += l.force[a];
                }
            }
        }
    }

    // 2. contact QP on the root rows
    let mut contact_out = Vec::new();
    if let Some(c) = s.contact {
        let poses = model.body_poses(&mut w.dynamics, &w.q)?;
        let mut points = Vec::new();
        let mut which = Vec::new();
        for (i, p) in c.points.iter().enumerate() {
            let x = poses[s.point_body[i]].act_point(&Vector3::from(p.location));
            if x[c.up] - s.lowest[i] <= c.threshold {
                let mut pos = [x[0], x[1], x[2]];
                pos[c.up] = c.ground_height;
                let mut normal = [0.0; 3];
                normal[c.up] = 1.0;
                points.push(ContactPoint {
                    position: pos,
                    normal,
                    friction: c.friction,
                });
                which.push(i);
            }
        }
        let mut foot_points: Vec<FootLoad> = vec![FootLoad::default(); s.feet.len()];
        let mut root_residual = vec![0.0; s.root.len()];
        let tau_root: Vec<f64> = s.root.iter().map(|&k| tau[k]).collect();
        if points.is_empty() {
            root_residual.copy_from_slice(&tau_root);
        } else {
            let k = points.len();
            w.g.resize_with(3 * k, || vec![0.0; model.ncoord()]);
            for (n, p) in points.iter().enumerate() {
                for a in 0..3 {
                    let mut force = Vector3::zeros();
                    force[a] = 1.0;
                    let load = AppliedLoad {
                        body: s.point_body[which[n]],
                        force,
                        point: Vector3::from(p.position),
                        torque: Vector3::zeros(),
                    };
                    model.load_generalized_forces(
                        &mut w.dynamics,
                        &w.q,
                        &[load],
                        &mut w.g[3 * n + a],
                    )?;
                }
            }
            let mut rows = vec![0.0; 6 * 3 * k];
            for (r, &kr) in s.root.iter().enumerate() {
                for col in 0..3 * k {
                    rows[r * 3 * k + col] = w.g[col][kr];
                }
            }
            let mut cm = ContactModel::new(points);
            cm.friction = c.friction_model;
            let frame = ContactFrame {
                root_rows: rows,
                tau_root: tau_root.clone().try_into().map_err(|_| {
                    MusculoskeletalError::InvalidInput {
                        what: "root joint".into(),
                        message: "does not have six coordinates".into(),
                    }
                })?,
            };
            let sol = contact_forces_with(&mut w.pb, &cm, &frame, &s.options.solver)?;
            root_residual.copy_from_slice(&sol.residual);
            if s.loads.is_none() {
                // τ' = τ_G − J_Cᵀ f_C
                for (col, gcol) in w.g.iter().take(3 * k).enumerate() {
                    let f = sol.forces[col / 3][col % 3];
                    for (t, g) in tau.iter_mut().zip(gcol) {
                        *t -= g * f;
                    }
                }
            }
            for (n, f) in sol.forces.iter().enumerate() {
                let foot = &mut foot_points[s.point_foot[which[n]]];
                foot.0.push(cm.points[n].clone());
                foot.1.push(*f);
                foot.2.push(sol.normal_forces[n]);
            }
        }
        for (points, forces, normals) in &foot_points {
            let force: Vector3<f64> = forces.iter().map(|f| Vector3::from(*f)).sum();
            contact_out.extend(force.iter());
            let cop = if normals.iter().sum::<f64>() > 1e-9 {
                optim::center_of_pressure(points, normals)
                    .map_or_else(Vector3::zeros, Vector3::from)
            } else {
                Vector3::zeros()
            };
            contact_out.extend(cop.iter());
            // the free moment about the CoP, as in an OpenSim ground-reaction file
            let torque: Vector3<f64> = points
                .iter()
                .zip(forces)
                .map(|(p, f)| (Vector3::from(p.position) - cop).cross(&Vector3::from(*f)))
                .sum();
            contact_out.extend(torque.iter());
        }
        contact_out.extend(root_residual);
    }
    if s.loads.is_some() {
        // the tensions balance the dynamics with the measured loads applied
        tau.copy_from_slice(model.inverse_dynamics(&mut w.dynamics, &w.q, &w.u, &w.a, &applied)?);
    }
    model.fold_onto_independent(&w.q, &mut tau);

    // 3. tension LP
    model.moment_arms(&mut w.paths, &w.q)?;
    let (r, lengths) = (&w.paths.moment_arms, &w.paths.lengths);
    let mut triplets = Vec::new();
    let mut f_max = Vec::with_capacity(s.wires.len());
    let mut slack_tendons = Vec::new();
    let mut overstretched = Vec::new();
    for (j, &m) in s.wires.iter().enumerate() {
        for (row, &e) in s.equations.iter().enumerate() {
            let arm = r[(m, e)];
            // below 1 nm the arm is round-off of a path that does not cross the joint
            if arm.abs() > 1e-9 {
                triplets.push((row, j, arm));
            }
        }
        let unit = model.musculotendon(m);
        f_max.push(if s.options.hill_bounds {
            let mut speed = 0.0;
            for k in 0..model.ncoord() {
                if !model.is_dependent(k) {
                    speed -= r[(m, k)] * w.u[k];
                }
            }
            let cap = s.options.max_bound * unit.parameters().max_isometric_force;
            match unit.max_tension(lengths[m], speed) {
                Ok(f) if f > cap => {
                    overstretched.push(j);
                    cap
                }
                Ok(f) => f.max(0.0),
                Err(muscle::MuscleError::TendonSlackTooLong { .. }) => {
                    slack_tendons.push(j);
                    0.0
                }
                Err(e) => {
                    return Err(MusculoskeletalError::InvalidInput {
                        what: format!("muscle `{}`", unit.name()),
                        message: e.to_string(),
                    });
                }
            }
        } else {
            unit.parameters().max_isometric_force
        });
    }
    let frame = TensionFrame {
        moment_arms: SparseMatrix::from_triplets(s.equations.len(), s.wires.len(), &triplets)?,
        tau: s.equations.iter().map(|&e| tau[e]).collect(),
        f_max,
        f_star: vec![0.0; s.wires.len()],
    };
    let sol = tension_with(
        &mut w.pb,
        s.tension_model,
        &frame,
        s.options.objective,
        &s.options.solver,
    )?;
    let mut rf = vec![0.0; s.equations.len()];
    frame.moment_arms.mul_vec(&sol.tensions, &mut rf);
    let residual = frame.tau.iter().zip(&rf).map(|(t, x)| t - x).collect();
    Ok(Solved {
        tensions: sol.tensions,
        f_max: frame.f_max,
        residual,
        contact: contact_out,
        measured,
        slack_tendons,
        overstretched,
    })
}

/// Groups of wires by name stem: the strands of one muscle split into several wires
/// (`glmed1_r`, `glmed2_r`, `glmed3_r` → `glmed_r`), for [`GroupSource::Named`]. Digits are
/// removed from the name; stems with a single wire are left out.
pub fn strand_groups(model: &Model) -> Vec<(String, Vec<String>)> {
    let mut by_stem: BTreeMap<String, Vec<String>> = BTreeMap::new();
    for name in model.muscle_names() {
        let stem: String = name.chars().filter(|c| !c.is_ascii_digit()).collect();
        by_stem.entry(stem).or_default().push(name.to_string());
    }
    by_stem.into_iter().filter(|(_, m)| m.len() > 1).collect()
}
