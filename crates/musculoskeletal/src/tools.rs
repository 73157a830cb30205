//! OpenSim-like analyses over whole motions: muscle lengths and moment arms per frame
//! (MuscleAnalysis) and inverse dynamics per frame (InverseDynamicsTool). Frames run in
//! parallel (rayon), each thread with its own workspace.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::dynamics::{AppliedLoad, DynamicsData};
use crate::error::{MusculoskeletalError, Result};
use crate::model::Model;
use crate::motion::{ProcessedCoordinates, Storage};
use crate::paths::PathData;

/// What a tool does with a frame it cannot solve (IK: a coordinate left undetermined because
/// its markers are missing in that frame, nothing observed, no convergence; static
/// optimisation: an infeasible frame, a muscle shorter than its tendon, a path failure).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BadFrame {
    /// Stop with an error naming the file, the frame, its time and the cause.
    #[default]
    Fail,
    /// Leave the frame out of the output and list it (IK warm-starts the next frame from the
    /// last solved one).
    Skip,
}

impl std::str::FromStr for BadFrame {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.to_ascii_lowercase().as_str() {
            "fail" => Ok(BadFrame::Fail),
            "skip" => Ok(BadFrame::Skip),
            _ => Err(format!("`{s}`: expected `skip` or `fail`")),
        }
    }
}

impl std::fmt::Display for BadFrame {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            BadFrame::Fail => "fail",
            BadFrame::Skip => "skip",
        })
    }
}

/// A frame left out of a tool's output ([`BadFrame::Skip`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SkippedFrame {
    /// Frame time (s).
    pub time: f64,
    /// Why it could not be solved.
    pub reason: String,
}

impl BadFrame {
    /// Applies the policy to a frame `tool` could not solve: an error naming the tool and the
    /// frame's time ([`BadFrame::Fail`]), or the frame listed in `skipped`.
    ///
    /// # Errors
    /// [`MusculoskeletalError::InvalidInput`] with [`BadFrame::Fail`].
    pub fn apply(
        self,
        tool: &str,
        frame: SkippedFrame,
        skipped: &mut Vec<SkippedFrame>,
    ) -> Result<()> {
        match self {
            BadFrame::Fail => Err(MusculoskeletalError::InvalidInput {
                what: format!("{tool} frame t = {}", frame.time),
                message: frame.reason,
            }),
            BadFrame::Skip => {
                skipped.push(frame);
                Ok(())
            }
        }
    }
}

/// The error of a tool that solved no frame.
pub(crate) fn nothing_solved(tool: &str, skipped: &[SkippedFrame]) -> MusculoskeletalError {
    MusculoskeletalError::InvalidInput {
        what: tool.into(),
        message: format!("no frame could be solved ({} skipped)", skipped.len()),
    }
}

/// One motion coordinate shared among several model coordinates: `target = weight × source`
/// for each target (e.g. a single-joint lumbar angle spread over a spine model's five
/// intervertebral joints). Applied to the motion before it is matched to the model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CoordinateSpread {
    /// The motion's coordinate (plain name or `/jointset/…/<name>/value`).
    pub source: String,
    /// Model coordinates and their shares of the source angle or length.
    pub targets: Vec<(String, f64)>,
}

impl CoordinateSpread {
    /// The motion with one column added per target of every spread.
    ///
    /// # Errors
    /// [`MusculoskeletalError::InvalidInput`] naming the file when a source coordinate is not
    /// in the motion; [`MusculoskeletalError::Motion`] for a target that already is.
    pub fn apply(spreads: &[CoordinateSpread], motion: &Storage) -> Result<Storage> {
        let mut extra = Vec::new();
        for s in spreads {
            let j = motion.coordinate_column(&s.source).ok_or_else(|| {
                MusculoskeletalError::InvalidInput {
                    what: motion
                        .source()
                        .map_or_else(|| motion.name().to_string(), |p| p.display().to_string()),
                    message: format!("no column for coordinate `{}` to spread", s.source),
                }
            })?;
            extra.extend(s.targets.iter().map(|(t, w)| (t.clone(), j, *w)));
        }
        Ok(motion.with_scaled_columns(&extra)?)
    }
}

/// Which motion column feeds each model coordinate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CoordinateMap {
    /// Per model coordinate (OpenSim order): the motion column, or `None` (held at its
    /// default value, zero speed).
    pub columns: Vec<Option<usize>>,
    /// Model coordinates the motion lacks.
    pub missing: Vec<String>,
    /// Motion columns that are not model coordinates (ignored).
    pub unused: Vec<String>,
}

impl CoordinateMap {
    /// Matches a motion's columns to the model's coordinates by name (plain names or
    /// `/jointset/…/<name>/value` paths). Dependent coordinates are always computed from
    /// their couplers, whatever the file says.
    ///
    /// # Errors
    /// [`MusculoskeletalError::InvalidInput`] when the motion has no rows or no column matches
    /// any coordinate.
    pub fn new(model: &Model, motion: &Storage) -> Result<CoordinateMap> {
        let file = || {
            motion
                .source()
                .map_or_else(|| motion.name().to_string(), |p| p.display().to_string())
        };
        if motion.nrow() == 0 {
            return Err(MusculoskeletalError::InvalidInput {
                what: file(),
                message: "the motion has no rows (nothing after the column labels)".into(),
            });
        }
        let mut columns = Vec::new();
        let mut missing = Vec::new();
        for (k, c) in model.coordinates().iter().enumerate() {
            let col = motion.coordinate_column(&c.name);
            if col.is_none() && !model.is_dependent(k) {
                missing.push(c.name.clone());
            }
            columns.push(col);
        }
        let used: Vec<usize> = columns.iter().flatten().copied().collect();
        let unused = motion
            .labels()
            .iter()
            .enumerate()
            .filter(|(j, _)| !used.contains(j))
            .map(|(_, l)| l.clone())
            .collect();
        if used.is_empty() {
            return Err(MusculoskeletalError::InvalidInput {
                what: file(),
                message: format!(
                    "no column matches a coordinate of model `{}`",
                    model.description().name
                ),
            });
        }
        Ok(CoordinateMap {
            columns,
            missing,
            unused,
        })
    }

    /// Fills `q` (OpenSim order) from one row of values (radians).
    pub fn fill(&self, model: &Model, row: &[f64], q: &mut [f64]) {
        for (k, col) in self.columns.iter().enumerate() {
            q[k] = match col {
                Some(j) => row[*j],
                None => model.coordinates()[k].default_value,
            };
        }
    }
}

/// Output of [`analyze`]: lengths and moment arms in OpenSim's MuscleAnalysis layout.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Analysis {
    /// `time` + one column per muscle (m).
    pub lengths: Storage,
    /// Per coordinate some muscle spans: (coordinate, table with one column per muscle).
    pub moment_arms: Vec<(String, Storage)>,
}

/// Muscle lengths and moment arms at every row of `motion` (coordinates; degrees converted
/// if the file says `inDegrees=yes`). `progress` is called with the fraction done.
///
/// # Errors
/// As [`CoordinateMap::new`] and [`Model::moment_arms`] (naming the frame time).
pub fn analyze(
    model: &Model,
    motion: &Storage,
    progress: &(dyn Fn(f64) + Sync),
) -> Result<Analysis> {
    let mut motion = motion.clone();
    if motion.in_degrees() {
        let rot = |l: &str| {
            model
                .coordinate_index(l)
                .is_some_and(|k| model.is_rotational(k))
        };
        motion.convert_degrees_to_radians(rot);
    }
    let map = CoordinateMap::new(model, &motion)?;
    let (nm, nc, nt) = (model.nmuscle(), model.ncoord(), motion.nrow());
    let done = std::sync::atomic::AtomicUsize::new(0);
    let frames: Vec<(Vec<f64>, Vec<f64>)> = (0..nt)
        .into_par_iter()
        .map_init(
            || (PathData::new(model), vec![0.0; nc]),
            |(data, q), i| {
                let row = motion.row(i).unwrap_or(&[]);
                map.fill(model, row, q);
                let r = model
                    .moment_arms(data, q)
                    .map_err(|e| MusculoskeletalError::InvalidInput {
                        what: format!("frame t = {}", motion.time()[i]),
                        message: e.to_string(),
                    })?
                    .as_slice()
                    .to_vec();
                let n = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
                if n.is_multiple_of(16) || n == nt {
                    progress(n as f64 / nt as f64);
                }
                Ok((data.lengths.clone(), r))
            },
        )
        .collect::<Result<_>>()?;
    let names: Vec<String> = model.muscle_names().map(str::to_string).collect();
    let time = motion.time().to_vec();
    let lengths: Vec<f64> = frames.iter().flat_map(|(l, _)| l.iter().copied()).collect();
    let mut out = Analysis {
        lengths: Storage::new(
            "MuscleAnalysis_Length",
            names.clone(),
            time.clone(),
            lengths,
            false,
        )?,
        moment_arms: Vec::new(),
    };
    for k in 0..nc {
        // column-major nm × nc: entry (m, k) at k * nm + m
        let spans = frames
            .iter()
            .any(|(_, r)| (0..nm).any(|m| r[k * nm + m] != 0.0));
        if !spans {
            continue;
        }
        let values: Vec<f64> = frames
            .iter()
            .flat_map(|(_, r)| (0..nm).map(move |m| r[k * nm + m]))
            .collect();
        let name = model.coordinates()[k].name.clone();
        let table = Storage::new(
            format!("MuscleAnalysis_MomentArm_{name}"),
            names.clone(),
            time.clone(),
            values,
            false,
        )?;
        out.moment_arms.push((name, table));
    }
    Ok(out)
}

/// External loads at time t with the model at coordinates q (world frame).
pub type LoadsAt<'a> = dyn Fn(f64, &[f64]) -> Result<Vec<AppliedLoad>> + Sync + 'a;

/// Inverse dynamics over a motion, as OpenSim's InverseDynamicsTool: coordinates padded and
/// low-pass filtered (if `cutoff_hz`), fitted with quintic GCV splines, differentiated, and
/// evaluated at the motion's frame times within `time_range`; `loads(t, data, q)` gives the
/// external loads at time t (world frame; `data` is posed at `q`). Output columns are named
/// `<coordinate>_moment` / `<coordinate>_force` like OpenSim's.
///
/// # Errors
/// As [`ProcessedCoordinates::new`], [`CoordinateMap::new`], [`Model::inverse_dynamics`].
pub fn inverse_dynamics(
    model: &Model,
    motion: &Storage,
    cutoff_hz: Option<f64>,
    time_range: Option<(f64, f64)>,
    loads: &LoadsAt<'_>,
    progress: &(dyn Fn(f64) + Sync),
) -> Result<Storage> {
    let rot = |l: &str| {
        model
            .coordinate_index(l)
            .is_some_and(|k| model.is_rotational(k))
    };
    // the range is applied after padding, as OpenSim does (a padded, filtered motion has
    // frames before its first row)
    let range = time_range.unwrap_or((f64::NEG_INFINITY, f64::INFINITY));
    let processed = ProcessedCoordinates::new(motion, cutoff_hz, rot, range)?;
    let map = CoordinateMap::new(model, &processed.table)?;
    let nc = model.ncoord();
    let ncol = processed.table.ncol();
    let nt = processed.frame_times.len();
    let done = std::sync::atomic::AtomicUsize::new(0);
    let rows: Vec<Vec<f64>> = processed
        .frame_times
        .par_iter()
        .map_init(
            || {
                (
                    DynamicsData::new(model),
                    [vec![0.0; ncol], vec![0.0; ncol], vec![0.0; ncol]],
                    [vec![0.0; nc], vec![0.0; nc], vec![0.0; nc]],
                )
            },
            |(data, raw, full), &time| {
                for (d, out) in raw.iter_mut().enumerate() {
                    processed.evaluate_into(d, time, out);
                }
                map.fill(model, &raw[0], &mut full[0]);
                for d in 1..3 {
                    for (k, col) in map.columns.iter().enumerate() {
                        full[d][k] = col.map_or(0.0, |j| raw[d][j]);
                    }
                }
                let applied = loads(time, &full[0])?;
                let tau = model.inverse_dynamics(data, &full[0], &full[1], &full[2], &applied)?;
                let n = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
                if n.is_multiple_of(16) || n == nt {
                    progress(n as f64 / nt as f64);
                }
                Ok(tau.to_vec())
            },
        )
        .collect::<Result<_>>()?;
    let labels = model
        .coordinates()
        .iter()
        .enumerate()
        .map(|(k, c)| {
            format!(
                "{}_{}",
                c.name,
                if model.is_rotational(k) {
                    "moment"
                } else {
                    "force"
                }
            )
        })
        .collect();
    let values = rows.into_iter().flatten().collect();
    Ok(Storage::new(
        "Inverse Dynamics",
        labels,
        processed.frame_times.clone(),
        values,
        false,
    )?)
}
