//! [`EyeModel`]: exactly what study A needs from an eye model file, as plain serde data,
//! and [`EyePlant`], the validated run-time model built from it (Model/Data split: the plant
//! is immutable, [`PathData`] holds the per-evaluation workspace).

use std::path::Path;

use liegroup::{SE3, SO3};
use muscle::{
    CurveFamily, MillardCurveParameters, MillardCurves, MuscleParameters, Musculotendon,
    TendonCompliance,
};
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};
use wrapping::{Obstacle, Surface, WirePath, WrapData, WrapSettings, solve_path};

use super::EyeError;

/// The six extraocular muscles, in the order the study uses everywhere.
pub const MUSCLE_SHORT_NAMES: [&str; 6] = ["LR", "MR", "SR", "IR", "SO", "IO"];

/// A path point fixed in a frame (`ground` or the globe's body).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FixedPoint {
    /// Point name in the model file.
    pub name: String,
    /// Frame it is fixed in: `ground` or the globe body (e.g. `r_eye`).
    pub frame: String,
    /// Location in that frame (m).
    pub location: [f64; 3],
}

/// The globe: a rigid sphere rotating about its centre.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Globe {
    /// Body name (e.g. `r_eye`).
    pub body: String,
    /// Centre of rotation in ground (m).
    pub centre: [f64; 3],
    /// Radius of the wrap sphere (m).
    pub radius: f64,
    /// Mass (kg).
    pub mass: f64,
    /// Centre of mass in the body frame (m); must be the centre (no gravity torque).
    pub mass_center: [f64; 3],
    /// Inertia about the centre, body frame, by rows (kg·m²).
    pub inertia: [[f64; 3]; 3],
}

/// One coordinate of the eye joint: a rotation by q about `axis`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JointCoordinate {
    /// Coordinate name (e.g. `r_eye_add_abd`).
    pub name: String,
    /// Rotation axis in the frame after the previous coordinates' rotations (unit).
    pub axis: [f64; 3],
    /// Allowed range [min, max] (rad).
    pub range: [f64; 2],
    /// Default value (rad).
    pub default_value: f64,
}

/// The eye joint: ground → globe, R = exp(q₁a₁) exp(q₂a₂) exp(q₃a₃) (OpenSim CustomJoint
/// rotation axes applied in order, body-fixed).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EyeJoint {
    /// Joint name.
    pub name: String,
    /// Parent frame (ground).
    pub parent: String,
    /// Child body (the globe).
    pub child: String,
    /// The three rotational coordinates, in order.
    pub coordinates: Vec<JointCoordinate>,
}

/// A wrap surface fixed to the globe.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WrapSurface {
    /// Name used by the muscles.
    pub name: String,
    /// Frame (the globe body).
    pub frame: String,
    /// Centre in that frame (m).
    pub centre: [f64; 3],
    /// Semi-axes (m); the study requires a sphere (three equal radii).
    pub radii: [f64; 3],
    /// Orientation (body-fixed XYZ, rad); irrelevant for a sphere.
    pub xyz_body_rotation: [f64; 3],
    /// Source object kind (e.g. `WrapEllipsoid`).
    pub kind: String,
    /// OpenSim quadrant (`all` = unconstrained).
    pub quadrant: String,
}

/// One extraocular muscle: path (origin, fixed pulley, insertion), wrap surface and
/// Millard 2012 parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EyeMuscle {
    /// Full name (e.g. `r_Medial_Rectus`).
    pub name: String,
    /// LR, MR, SR, IR, SO or IO.
    pub short_name: String,
    /// Origin (annulus of Zinn; for the IO the orbital floor), fixed in ground.
    pub origin: FixedPoint,
    /// Fixed pulley (for the SO the trochlea), fixed in ground.
    pub pulley: FixedPoint,
    /// Insertion, fixed on the globe.
    pub insertion: FixedPoint,
    /// Name of the wrap surface.
    pub wrap_surface: String,
    /// Source wrap method (informative; OpenSim `axial`).
    pub wrap_method: String,
    /// F₀ (N).
    pub max_isometric_force: f64,
    /// l₀ᴹ (m).
    pub optimal_fiber_length: f64,
    /// lₛᵀ (m).
    pub tendon_slack_length: f64,
    /// α₀ (rad).
    pub pennation_angle_at_optimal: f64,
    /// v_max (optimal fibre lengths per second).
    pub max_contraction_velocity: f64,
    /// Rigid tendon (the study requires it, as UPAT has).
    pub ignore_tendon_compliance: bool,
    /// Activation dynamics ignored in the source model (informational: the study has no
    /// activation dynamics; [`EyeModel::from_osim`] does not read it and sets `false`).
    #[serde(default)]
    pub ignore_activation_dynamics: bool,
    /// Normalised fibre damping.
    pub fiber_damping: f64,
    /// Activation time constant (s).
    pub activation_time_constant: f64,
    /// Deactivation time constant (s).
    pub deactivation_time_constant: f64,
    /// Minimum activation.
    pub minimum_activation: f64,
    /// Lower control bound in use (OpenSim's Millard raises it to 0.01 when the model says
    /// 0); OpenSim's static optimisation bounds the activation by it. Default 0.
    #[serde(default)]
    pub min_control: f64,
    /// Upper control bound. Default 1.
    #[serde(default = "one")]
    pub max_control: f64,
    /// Millard curve parameters in use (after the source program filled defaults).
    pub curves: MillardCurveParameters,
}

/// Passive orbital tissue on one coordinate: generalized force
/// Q = −k·q − k₃·q³ − c·q̇ (OpenSim `ExpressionBasedCoordinateForce`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TissueForce {
    /// Force name.
    pub name: String,
    /// Coordinate it acts on.
    pub coordinate: String,
    /// Source expression, for the record.
    pub expression: String,
    /// k (N·m/rad).
    pub stiffness: f64,
    /// k₃ (N·m/rad³).
    pub cubic_stiffness: f64,
    /// c (N·m·s/rad).
    pub damping: f64,
}

/// Everything study A needs from an eye model (UPAT v3/v4): globe, joint, wrap surfaces,
/// six muscles and passive tissue. Read from an OpenSim `.osim` by [`EyeModel::from_osim`], or
/// from its JSON form ([`EyeModel::from_json_file`]; `scripts/reference/eye_model.py` writes
/// it with OpenSim into `assets/reference/eye/upat_v3_model.json`; unknown fields are ignored).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EyeModel {
    /// Model name.
    pub name: String,
    /// Provenance.
    #[serde(default)]
    pub source: String,
    /// The globe.
    pub globe: Globe,
    /// The eye joint.
    pub joint: EyeJoint,
    /// Wrap surfaces.
    pub wrap_surfaces: Vec<WrapSurface>,
    /// The muscles (the six of [`MUSCLE_SHORT_NAMES`], any order).
    pub muscles: Vec<EyeMuscle>,
    /// Passive tissue, one per coordinate.
    pub tissue: Vec<TissueForce>,
}

impl EyeModel {
    /// Reads a model from its JSON form.
    ///
    /// # Errors
    /// [`EyeError::Io`] or [`EyeError::Parse`] naming the file.
    pub fn from_json_file(path: &Path) -> Result<Self, EyeError> {
        let text = std::fs::read_to_string(path).map_err(|e| EyeError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        serde_json::from_str(&text).map_err(|e| EyeError::Parse {
            path: path.display().to_string(),
            message: e.to_string(),
        })
    }
}

/// How the insertions that lie off the wrap sphere are treated.
///
/// In UPAT the MR, SR and IR insertions lie 0.9–1.0 mm outside the 12 mm sphere. The path
/// is then a tangent from the insertion to the sphere, a great-circle arc, and a tangent to
/// the pulley — or a straight segment when the line clears the sphere — exactly what
/// OpenSim computes on the model as written (`AsModelled`, the default). `ProjectToSphere`
/// moves each insertion radially onto the sphere (Miller–Robinson's idealisation): the
/// moment-arm magnitude is then exactly R while the muscle touches the globe.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum InsertionHandling {
    /// Insertions where the model puts them (off-surface tangent segments).
    #[default]
    AsModelled,
    /// Insertions projected radially onto the sphere.
    ProjectToSphere,
}

/// One muscle of the plant: its musculotendon and path geometry (globe-centred frame).
#[derive(Debug, Clone)]
pub struct PlantMuscle {
    /// Short name (LR …).
    pub short_name: String,
    /// Musculotendon (rigid tendon, Millard curves).
    pub unit: Musculotendon,
    /// Origin in ground, relative to the globe centre (m).
    pub origin: Vector3<f64>,
    /// Pulley in ground, relative to the globe centre (m).
    pub pulley: Vector3<f64>,
    /// Insertion in the globe body frame, relative to the centre (m).
    pub insertion: Vector3<f64>,
    /// The wire path (two spans, the sphere on both, as OpenSim's PathWrap range −1..−1).
    pub path: WirePath,
    /// Control (activation) bounds [min, max] of the source model.
    pub control_range: [f64; 2],
}

/// The validated run-time eye: inertia, joint axes and ranges, muscles, tissue.
#[derive(Debug, Clone)]
pub struct EyePlant {
    /// Model name.
    pub name: String,
    /// Globe radius (m).
    pub radius: f64,
    /// Inertia about the centre (body frame).
    pub body: liegroup::integrators::RigidBody,
    /// Joint axes a₁, a₂, a₃ (each in the frame after the previous rotations).
    pub axes: [Vector3<f64>; 3],
    /// Coordinate names.
    pub coordinate_names: [String; 3],
    /// Coordinate ranges (rad).
    pub ranges: [[f64; 2]; 3],
    /// Muscles in the order of [`MUSCLE_SHORT_NAMES`].
    pub muscles: Vec<PlantMuscle>,
    /// Tissue (k, k₃, c) per coordinate.
    pub tissue: [[f64; 3]; 3],
    /// Wrap settings (closed-form sphere).
    pub wrap_settings: WrapSettings,
}

/// Per-muscle result of a path evaluation at one orientation.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct MusclePathState {
    /// Musculotendon length origin → pulley → insertion (m).
    pub length: f64,
    /// Moment vector m = g × I (world frame, m): the torque about the centre per newton of
    /// tension; −∂L/∂θ about a unit world axis a is a·m.
    pub moment_world: Vector3<f64>,
    /// Arc of contact on the globe (rad; 0 if the span pulley → insertion is straight).
    pub contact_angle: f64,
    /// Whether the pulley → insertion span touches the globe.
    pub wrapped: bool,
}

/// Reusable workspace of path evaluations (one [`WrapData`] per muscle).
#[derive(Debug, Clone)]
pub struct PathData {
    data: Vec<WrapData>,
    /// Last results, per muscle.
    pub states: Vec<MusclePathState>,
}

impl PathData {
    /// A workspace for `plant`.
    pub fn new(plant: &EyePlant) -> Self {
        Self {
            data: plant
                .muscles
                .iter()
                .map(|m| WrapData::new(&m.path))
                .collect(),
            states: vec![MusclePathState::default(); plant.muscles.len()],
        }
    }

    /// The wrapping workspace of muscle `i` (contacts, for drawing paths).
    pub fn wrap_data(&self, i: usize) -> &WrapData {
        &self.data[i]
    }
}

fn one() -> f64 {
    1.0
}

fn v3(a: &[f64; 3]) -> Vector3<f64> {
    Vector3::new(a[0], a[1], a[2])
}

fn finite(what: String, values: &[f64]) -> Result<(), EyeError> {
    match values.iter().find(|v| !v.is_finite()) {
        Some(&value) => Err(EyeError::InvalidModel {
            what,
            value: value.to_string(),
        }),
        None => Ok(()),
    }
}

impl EyePlant {
    /// Validates `model` and builds the plant.
    ///
    /// # Errors
    /// [`EyeError::MissingMuscle`] if one of the six muscles is absent,
    /// [`EyeError::InvalidModel`] naming the element and value for: a joint that is not three
    /// rotations ground → globe, a wrap surface that is not a sphere centred on the globe,
    /// a point fixed in an unexpected frame or inside the sphere, a compliant tendon,
    /// missing tissue, non-finite numbers; [`EyeError::Muscle`] for bad muscle parameters.
    pub fn new(model: &EyeModel, insertion: InsertionHandling) -> Result<Self, EyeError> {
        let g = &model.globe;
        let invalid = |what: String, value: String| EyeError::InvalidModel { what, value };
        finite("globe".into(), &[g.radius, g.mass])?;
        if g.radius <= 0.0 {
            return Err(invalid("globe radius (m)".into(), g.radius.to_string()));
        }
        if g.mass_center.iter().zip(&g.centre).any(|(a, b)| a != b)
            && v3(&g.mass_center).norm() > 0.0
        {
            return Err(invalid(
                "globe centre of mass (must be the centre of rotation)".into(),
                format!("{:?}", g.mass_center),
            ));
        }
        let inertia = Matrix3::from_fn(|r, c| g.inertia[r][c]);
        let body = liegroup::integrators::RigidBody::new(inertia)
            .map_err(|e| invalid("globe inertia".into(), e.to_string()))?;
        let j = &model.joint;
        if j.coordinates.len() != 3 {
            return Err(invalid(
                format!(
                    "joint `{}`: number of rotational coordinates (a ball/custom eye joint has 3)",
                    j.name
                ),
                j.coordinates.len().to_string(),
            ));
        }
        if j.child != g.body {
            return Err(invalid(
                format!("joint `{}` child (expected the globe `{}`)", j.name, g.body),
                j.child.clone(),
            ));
        }
        let mut axes = [Vector3::zeros(); 3];
        let mut ranges = [[0.0; 2]; 3];
        let mut coordinate_names: [String; 3] = Default::default();
        for (k, c) in j.coordinates.iter().enumerate() {
            finite(
                format!("coordinate `{}`", c.name),
                &[c.axis[0], c.axis[1], c.axis[2], c.range[0], c.range[1]],
            )?;
            let a = v3(&c.axis);
            if (a.norm() - 1.0).abs() > 1e-9 {
                return Err(invalid(
                    format!("coordinate `{}` axis (must be unit)", c.name),
                    format!("{:?}", c.axis),
                ));
            }
            if c.range[0] >= c.range[1] {
                return Err(invalid(
                    format!("coordinate `{}` range", c.name),
                    format!("{:?}", c.range),
                ));
            }
            axes[k] = a;
            ranges[k] = c.range;
            coordinate_names[k] = c.name.clone();
        }
        let centre = v3(&g.centre);
        let mut muscles = Vec::with_capacity(6);
        for short in MUSCLE_SHORT_NAMES {
            let m = model
                .muscles
                .iter()
                .find(|m| m.short_name == short)
                .ok_or_else(|| EyeError::MissingMuscle {
                    model: model.name.clone(),
                    muscle: short.to_owned(),
                })?;
            let wrap = model
                .wrap_surfaces
                .iter()
                .find(|w| w.name == m.wrap_surface)
                .ok_or_else(|| {
                    invalid(
                        format!("muscle `{}`: wrap surface", m.name),
                        m.wrap_surface.clone(),
                    )
                })?;
            if wrap.radii.iter().any(|r| (r - g.radius).abs() > 1e-12)
                || v3(&wrap.centre).norm() > 1e-12
            {
                return Err(invalid(
                    format!(
                        "wrap surface `{}` (must be a sphere of the globe radius at its centre)",
                        wrap.name
                    ),
                    format!("radii {:?}, centre {:?}", wrap.radii, wrap.centre),
                ));
            }
            if wrap.frame != g.body {
                return Err(invalid(
                    format!("wrap surface `{}` frame", wrap.name),
                    wrap.frame.clone(),
                ));
            }
            for (p, frame) in [
                (&m.origin, &j.parent),
                (&m.pulley, &j.parent),
                (&m.insertion, &g.body),
            ] {
                if &p.frame != frame {
                    return Err(invalid(
                        format!(
                            "muscle `{}` point `{}` frame (expected `{frame}`)",
                            m.name, p.name
                        ),
                        p.frame.clone(),
                    ));
                }
                finite(
                    format!("muscle `{}` point `{}`", m.name, p.name),
                    &p.location,
                )?;
            }
            if !m.ignore_tendon_compliance {
                return Err(invalid(
                    format!(
                        "muscle `{}` tendon (the study needs a rigid tendon)",
                        m.name
                    ),
                    "compliant".into(),
                ));
            }
            let origin = v3(&m.origin.location) - centre;
            let pulley = v3(&m.pulley.location) - centre;
            let mut ins = v3(&m.insertion.location);
            if insertion == InsertionHandling::ProjectToSphere {
                ins *= g.radius / ins.norm();
            }
            for (p, pt) in [
                (&origin, &m.origin),
                (&pulley, &m.pulley),
                (&ins, &m.insertion),
            ] {
                if p.norm() < g.radius * (1.0 - 1e-12) {
                    return Err(invalid(
                        format!(
                            "muscle `{}` point `{}` distance from the globe centre (m; inside the sphere)",
                            m.name, pt.name
                        ),
                        p.norm().to_string(),
                    ));
                }
            }
            let curves = MillardCurves::new(m.curves).map_err(|e| EyeError::Muscle {
                muscle: m.name.clone(),
                message: e.to_string(),
            })?;
            let unit = Musculotendon::new(
                m.name.clone(),
                MuscleParameters {
                    max_isometric_force: m.max_isometric_force,
                    optimal_fiber_length: m.optimal_fiber_length,
                    tendon_slack_length: m.tendon_slack_length,
                    pennation_angle_at_optimal: m.pennation_angle_at_optimal,
                    max_contraction_velocity: m.max_contraction_velocity,
                },
                CurveFamily::Millard(curves),
            )
            .and_then(|u| u.with_fiber_damping(m.fiber_damping))
            .map_err(|e| EyeError::Muscle {
                muscle: m.name.clone(),
                message: e.to_string(),
            })?
            .with_tendon(TendonCompliance::Rigid);
            let obstacle = Obstacle::new(wrap.name.clone(), Surface::Sphere { radius: g.radius });
            let path = WirePath::new(m.name.clone(), vec![obstacle], vec![vec![0], vec![0]])
                .map_err(|e| invalid(format!("muscle `{}` wrap path", m.name), e.to_string()))?;
            if !(m.min_control >= 0.0 && m.min_control < m.max_control && m.max_control <= 1.0) {
                return Err(invalid(
                    format!("muscle `{}` control range (0 ≤ min < max ≤ 1)", m.name),
                    format!("[{}, {}]", m.min_control, m.max_control),
                ));
            }
            muscles.push(PlantMuscle {
                control_range: [m.min_control, m.max_control],
                short_name: short.to_owned(),
                unit,
                origin,
                pulley,
                insertion: ins,
                path,
            });
        }
        let mut tissue = [[0.0; 3]; 3];
        for (k, name) in coordinate_names.iter().enumerate() {
            let t = model
                .tissue
                .iter()
                .find(|t| &t.coordinate == name)
                .ok_or_else(|| {
                    invalid(
                        format!("passive tissue force on coordinate `{name}`"),
                        "missing".into(),
                    )
                })?;
            finite(
                format!("tissue `{}`", t.name),
                &[t.stiffness, t.cubic_stiffness, t.damping],
            )?;
            tissue[k] = [t.stiffness, t.cubic_stiffness, t.damping];
        }
        Ok(Self {
            name: model.name.clone(),
            radius: g.radius,
            body,
            axes,
            coordinate_names,
            ranges,
            muscles,
            tissue,
            wrap_settings: WrapSettings::default(),
        })
    }

    /// Orientation R(q) = exp(q₁a₁) exp(q₂a₂) exp(q₃a₃) (world_from_globe).
    pub fn rotation(&self, q: &[f64; 3]) -> SO3 {
        SO3::exp(&(self.axes[0] * q[0]))
            * SO3::exp(&(self.axes[1] * q[1]))
            * SO3::exp(&(self.axes[2] * q[2]))
    }

    /// The world-frame joint axes at `q`: ω_world = Σ axisᵢ q̇ᵢ (columns of S(q)).
    pub fn world_axes(&self, q: &[f64; 3]) -> Matrix3<f64> {
        let r1 = SO3::exp(&(self.axes[0] * q[0]));
        let r12 = r1 * SO3::exp(&(self.axes[1] * q[1]));
        Matrix3::from_columns(&[self.axes[0], r1.act(&self.axes[1]), r12.act(&self.axes[2])])
    }

    /// Coordinates q of an orientation (inverse of [`EyePlant::rotation`]) for orthonormal
    /// axes forming a Tait–Bryan sequence (a₁, a₂, a₃ distinct basis axes), the branch with
    /// |q₂| < π/2.
    ///
    /// # Errors
    /// [`EyeError::InvalidModel`] if the axes are not a permutation of the basis axes.
    pub fn coordinates(&self, r: &SO3) -> Result<[f64; 3], EyeError> {
        let idx: Vec<usize> = self
            .axes
            .iter()
            .filter_map(|a| (0..3).find(|&i| (a[i] - 1.0).abs() < 1e-12))
            .collect();
        if idx.len() != 3 || idx[0] == idx[1] || idx[1] == idx[2] || idx[0] == idx[2] {
            return Err(EyeError::InvalidModel {
                what: "eye joint axes (must be three distinct positive basis axes)".into(),
                value: format!("{:?}", self.axes),
            });
        }
        let (i, j, k) = (idx[0], idx[1], idx[2]);
        // sign of the permutation (i, j, k)
        let eps = if (j + 3 - i) % 3 == 1 { 1.0 } else { -1.0 };
        let m = r.matrix();
        // R = R_i(a) R_j(b) R_k(c): m[i][k] = eps·sin b (Tait–Bryan)
        let b = (eps * m[(i, k)]).clamp(-1.0, 1.0).asin();
        let a = (-eps * m[(j, k)]).atan2(m[(k, k)]);
        let c = (-eps * m[(i, j)]).atan2(m[(i, i)]);
        Ok([a, b, c])
    }

    /// Evaluates every muscle path at orientation `r` (world_from_globe), filling
    /// `data.states`. Lengths, moment vectors and contact arcs come from
    /// [`wrapping::solve_path`] (closed-form sphere, exact gradients).
    ///
    /// # Errors
    /// [`EyeError::Wrap`] naming the muscle.
    pub fn evaluate_paths(&self, r: &SO3, data: &mut PathData) -> Result<(), EyeError> {
        let obstacle = [SE3::identity()];
        for (i, m) in self.muscles.iter().enumerate() {
            let ins = r.act(&m.insertion);
            let pts = [m.origin, m.pulley, ins];
            let wd = &mut data.data[i];
            let length =
                solve_path(&m.path, wd, &pts, &obstacle, &self.wrap_settings).map_err(|e| {
                    EyeError::Wrap {
                        muscle: m.short_name.clone(),
                        message: e.to_string(),
                    }
                })?;
            let g = wd.dlen_dpoint[2];
            // the last contact belongs to the span pulley → insertion
            let last = wd.contacts.last().filter(|c| c.active);
            data.states[i] = MusclePathState {
                length,
                moment_world: g.cross(&ins),
                contact_angle: last.map_or(0.0, |c| c.arc_length / self.radius),
                wrapped: last.is_some(),
            };
        }
        Ok(())
    }

    /// Generalized tissue forces Q(q, q̇) on the three coordinates (N·m), with the damping
    /// multiplied by `damping_scale`.
    pub fn tissue_forces(&self, q: &[f64; 3], qdot: &[f64; 3], damping_scale: f64) -> Vector3<f64> {
        Vector3::from_fn(|k, _| {
            let [kp, k3, c] = self.tissue[k];
            -kp * q[k] - k3 * q[k].powi(3) - c * damping_scale * qdot[k]
        })
    }
}
