//! External loads and tool setups for the commands: OpenSim `ExternalLoads` bound to the model
//! (body names resolved once) and evaluated per frame in the world frame.

use std::path::{Path, PathBuf};

use musculoskeletal::motion::{ExternalLoads, ExternalLoadsData, InverseDynamicsSetup};
use musculoskeletal::{AppliedLoad, DynamicsData, Model, MusculoskeletalError};
use nalgebra::Vector3;

use crate::error::Result;

/// One ExternalForce with its bodies resolved: (applied to, force frame, point frame).
struct Bound {
    applied: usize,
    force_frame: usize,
    point_frame: usize,
}

/// Where a tool's external loads come from.
pub struct LoadSource {
    data: Option<(ExternalLoadsData, Vec<Bound>)>,
}

impl LoadSource {
    /// Loads from an `ExternalLoads` file (its data file read and splined), or none.
    ///
    /// # Errors
    /// Unreadable or malformed files; a body the model does not have (naming the force).
    pub fn new(model: &Model, file: Option<&Path>) -> Result<LoadSource> {
        let Some(file) = file else {
            return Ok(LoadSource { data: None });
        };
        let loads = ExternalLoads::from_file(file)?;
        let data = ExternalLoadsData::from_loads(&loads)?;
        let body = |name: &str, force: &str| -> Result<usize> {
            model.body_index(name).ok_or_else(|| {
                MusculoskeletalError::UnknownReference {
                    context: format!("{}: ExternalForce `{force}`", file.display()),
                    kind: "body",
                    name: name.to_string(),
                }
                .into()
            })
        };
        let mut bound = Vec::new();
        for f in &data.forces {
            bound.push(Bound {
                applied: body(&f.applied_to_body, &f.name)?,
                force_frame: body(&f.force_expressed_in_body, &f.name)?,
                point_frame: body(&f.point_expressed_in_body, &f.name)?,
            });
        }
        Ok(LoadSource {
            data: Some((data, bound)),
        })
    }

    /// First and last time of the load data (s), if there are loads.
    pub fn time_span(&self) -> Option<(f64, f64)> {
        self.data.as_ref().map(|(d, _)| d.time_span)
    }

    /// The loads at time `t` in the world frame, with the model at coordinates `q`.
    ///
    /// # Errors
    /// As [`Model::body_poses`].
    pub fn at(
        &self,
        model: &Model,
        t: f64,
        q: &[f64],
    ) -> musculoskeletal::Result<Vec<AppliedLoad>> {
        let Some((data, bound)) = &self.data else {
            return Ok(Vec::new());
        };
        let values = data.at(t);
        let need_pose = bound
            .iter()
            .any(|b| b.force_frame != 0 || b.point_frame != 0)
            || values.iter().any(|v| v.point.is_none());
        let poses = if need_pose {
            let mut d = DynamicsData::new(model);
            Some(model.body_poses(&mut d, q)?)
        } else {
            None
        };
        let mut out = Vec::with_capacity(values.len());
        for (v, b) in values.iter().zip(bound) {
            let rot = |frame: usize, x: Vector3<f64>| match (&poses, frame) {
                (Some(p), f) if f != 0 => p[f].rotation * x,
                _ => x,
            };
            let force = rot(b.force_frame, v.force.unwrap_or_default());
            let torque = rot(b.force_frame, v.torque.unwrap_or_default());
            let point = match (v.point, &poses) {
                (Some(p), Some(poses)) if b.point_frame != 0 => poses[b.point_frame].act_point(&p),
                (Some(p), _) => p,
                // no point: the applied-to body's origin
                (None, Some(poses)) => poses[b.applied].translation,
                (None, None) => Vector3::zeros(),
            };
            out.push(AppliedLoad {
                body: b.applied,
                force,
                point,
                torque,
            });
        }
        Ok(out)
    }
}

/// An InverseDynamicsTool setup, paths resolved.
pub struct IdSetup {
    /// Model file.
    pub model: PathBuf,
    /// Coordinates file.
    pub coordinates: PathBuf,
    /// External loads file.
    pub external_loads: Option<PathBuf>,
    /// Low-pass cut-off (Hz).
    pub lowpass: Option<f64>,
    /// Time range.
    pub time_range: Option<(f64, f64)>,
    /// Output file.
    pub output: PathBuf,
}

/// Reads an InverseDynamicsTool setup (paths relative to the setup file).
///
/// # Errors
/// Unreadable or malformed setup; no model or coordinates file named in it.
pub fn id_setup(setup: &Path) -> Result<IdSetup> {
    let s = InverseDynamicsSetup::from_file(setup)?;
    let missing = |what: &str| {
        crate::error::AppError::Usage(format!("{}: the setup names no {what}", setup.display()))
    };
    Ok(IdSetup {
        model: s.model_file.clone().ok_or_else(|| missing("model_file"))?,
        coordinates: s
            .coordinates_file
            .clone()
            .ok_or_else(|| missing("coordinates_file"))?,
        external_loads: s.external_loads_file.clone(),
        lowpass: s.lowpass_cutoff_frequency,
        time_range: Some(s.time_range),
        output: s.output_gen_force_file.clone(),
    })
}
