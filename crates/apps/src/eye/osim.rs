//! [`EyeModel`] straight from an OpenSim `.osim` file, through `musculoskeletal`'s importer
//! (no OpenSim needed): what `scripts/reference/eye_model.py` extracts with OpenSim's API, read
//! from the file instead. Both UPAT generations load — v3 (3.x layout) and v4 (4.x sockets),
//! which OpenSim 4.6 itself cannot load as shipped; the plugin-only `FixationController` is
//! skipped by the importer like any unmodelled component.
//!
//! What the reader requires, each violation a typed error naming the element: the six
//! extraocular muscles (recognised by their anatomical names, e.g. `r_Lateral_Rectus`, or by
//! the short names LR … IO) as Millard 2012 muscles with exactly three fixed path points
//! (origin, pulley, insertion) and one wrap over the whole path; all insertions on one body,
//! the globe, attached to ground by a custom joint of three rotations that are the identity
//! functions of its three coordinates, no translation, and identity joint frames except the
//! parent frame's position (the centre of rotation); the wrap objects are spheres (or
//! ellipsoids with three equal semi-axes) on the globe; the passive tissue forces are
//! `ExpressionBasedCoordinateForce`s of the form `−k·q − k₃·q³ − c·q̇`, which the reader checks
//! by evaluating the expression (a 12-point least-squares fit whose residual must vanish).

use std::path::Path;

use muscle::{ActivationDynamics, CurveFamily, TendonCompliance};
use musculoskeletal::expression::Expression;
use musculoskeletal::osim::{self, OsimModel, PathPointKind, Quadrant, WrapShape};
use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use skeleton::{Function, JointKindDescription, PoseDescription};

use super::EyeError;
use super::model::{
    EyeJoint, EyeModel, EyeMuscle, FixedPoint, Globe, JointCoordinate, MUSCLE_SHORT_NAMES,
    TissueForce, WrapSurface,
};

/// Anatomical name fragments (lower case, letters only) of the six muscles, in
/// [`MUSCLE_SHORT_NAMES`] order.
const ANATOMICAL: [&str; 6] = [
    "lateralrectus",
    "medialrectus",
    "superiorrectus",
    "inferiorrectus",
    "superioroblique",
    "inferioroblique",
];

/// The (q, q̇) grid on which tissue expressions are fitted (rad, rad/s): the same 4 × 3 points
/// as `scripts/reference/eye_model.py` uses with OpenSim.
const TISSUE_Q: [f64; 4] = [-0.6, -0.3, 0.1, 0.45];
const TISSUE_QDOT: [f64; 3] = [-2.0, 0.5, 3.0];

/// Largest tissue-fit residual accepted, relative to the largest |Q| on the grid: round-off of
/// a 3 × 3 least-squares solve on values of order 1e-3 N·m is ~1e-16 relative.
const TISSUE_FIT_TOLERANCE: f64 = 1e-10;

impl EyeModel {
    /// Reads an eye model from an OpenSim `.osim` file (see the [module docs](self) for what
    /// the file must contain).
    ///
    /// ```
    /// let path = concat!(env!("CARGO_MANIFEST_DIR"),
    ///     "/../../assets/eye/upat/UPAT_Eye_Model_Passive_Pulleys_v4.osim");
    /// let model = apps::eye::EyeModel::from_osim(std::path::Path::new(path))?;
    /// assert_eq!(model.muscles.len(), 6);
    /// assert!((model.globe.radius - 0.012).abs() < 1e-15);
    /// # Ok::<(), apps::eye::EyeError>(())
    /// ```
    ///
    /// # Errors
    /// [`EyeError::Io`], [`EyeError::Parse`] (the importer's message, with file, line and
    /// element), [`EyeError::MissingMuscle`], [`EyeError::InvalidModel`].
    pub fn from_osim(path: &Path) -> Result<Self, EyeError> {
        let text = std::fs::read_to_string(path).map_err(|e| EyeError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        Self::from_osim_str(&text, path)
    }

    /// [`EyeModel::from_osim`] on the file's text; `path` names it in messages.
    ///
    /// # Errors
    /// As [`EyeModel::from_osim`].
    pub fn from_osim_str(text: &str, path: &Path) -> Result<Self, EyeError> {
        let file = path.display().to_string();
        let imported = osim::import_str(text, path).map_err(|e| EyeError::Parse {
            path: file.clone(),
            message: e.to_string(),
        })?;
        from_imported(&imported, &file)
    }

    /// Reads a model file by its extension: `.osim` through [`EyeModel::from_osim`], anything
    /// else as [`EyeModel`] JSON ([`EyeModel::from_json_file`]).
    ///
    /// # Errors
    /// As the reader used.
    pub fn from_file(path: &Path) -> Result<Self, EyeError> {
        let is_osim = path
            .extension()
            .and_then(|e| e.to_str())
            .is_some_and(|e| e.eq_ignore_ascii_case("osim"));
        if is_osim {
            Self::from_osim(path)
        } else {
            Self::from_json_file(path)
        }
    }
}

fn invalid(what: String, value: impl ToString) -> EyeError {
    EyeError::InvalidModel {
        what,
        value: value.to_string(),
    }
}

/// The short name (LR … IO) of a muscle name, if it names one of the six.
fn short_name_of(name: &str) -> Option<&'static str> {
    let letters: String = name
        .chars()
        .filter(char::is_ascii_alphabetic)
        .map(|c| c.to_ascii_lowercase())
        .collect();
    ANATOMICAL
        .iter()
        .position(|a| letters.contains(a))
        .or_else(|| {
            MUSCLE_SHORT_NAMES
                .iter()
                .position(|s| name.eq_ignore_ascii_case(s))
        })
        .map(|i| MUSCLE_SHORT_NAMES[i])
}

/// OpenSim's `ground` for the importer's world body.
fn frame_name(body: &str) -> String {
    if body == "world" {
        "ground".to_owned()
    } else {
        body.to_owned()
    }
}

fn is_identity_rotation(p: &PoseDescription) -> bool {
    let [x, y, z, w] = p.rotation;
    x == 0.0 && y == 0.0 && z == 0.0 && w.abs() == 1.0
}

/// Body-fixed XYZ Euler angles (OpenSim's `xyz_body_rotation`) of a quaternion (x, y, z, w).
fn xyz_body_rotation(q: [f64; 4]) -> [f64; 3] {
    let r = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q[3], q[0], q[1], q[2]))
        .to_rotation_matrix();
    let m = r.matrix();
    // R = Rx(a) Ry(b) Rz(c): m02 = sin b, m12 = −sin a cos b, m22 = cos a cos b,
    // m01 = −cos b sin c, m00 = cos b cos c
    let b = m[(0, 2)].clamp(-1.0, 1.0).asin();
    let a = (-m[(1, 2)]).atan2(m[(2, 2)]);
    let c = (-m[(0, 1)]).atan2(m[(0, 0)]);
    [a, b, c]
}

fn quadrant_name(q: Quadrant) -> String {
    let axis = |i: usize| ["x", "y", "z"].get(i).copied().unwrap_or("?");
    match q {
        Quadrant::All => "all".to_owned(),
        Quadrant::Positive(i) => format!("+{}", axis(i)),
        Quadrant::Negative(i) => format!("-{}", axis(i)),
    }
}

fn from_imported(m: &OsimModel, file: &str) -> Result<EyeModel, EyeError> {
    // the six muscles
    let mut found: [Option<&osim::MuscleDescription>; 6] = [None; 6];
    for md in &m.muscles {
        let Some(short) = short_name_of(&md.name) else {
            continue;
        };
        let k = MUSCLE_SHORT_NAMES
            .iter()
            .position(|s| *s == short)
            .unwrap_or_default();
        if let Some(prev) = found[k] {
            return Err(invalid(
                format!(
                    "muscles `{}` and `{}` (both read as {short})",
                    prev.name, md.name
                ),
                file,
            ));
        }
        found[k] = Some(md);
    }
    let mut muscles_in = Vec::with_capacity(6);
    for (k, md) in found.iter().enumerate() {
        let md = md.ok_or_else(|| EyeError::MissingMuscle {
            model: m.name.clone(),
            muscle: MUSCLE_SHORT_NAMES[k].to_owned(),
        })?;
        muscles_in.push((MUSCLE_SHORT_NAMES[k], md));
    }

    // the globe: the body all insertions are on
    let globe_body = muscles_in[0]
        .1
        .path
        .points
        .last()
        .map(|p| p.body.clone())
        .unwrap_or_default();
    let body = m
        .skeleton
        .bodies
        .iter()
        .find(|b| b.name == globe_body)
        .ok_or_else(|| {
            invalid(
                "globe body (the body of the insertions)".into(),
                &globe_body,
            )
        })?;
    let j = &body.joint;
    let jname = |what: &str| format!("joint `{}` {what}", j.name);
    if frame_name(&j.parent) != "ground" {
        return Err(invalid(
            jname("parent (the eye joint is ground → globe)"),
            &j.parent,
        ));
    }
    if !is_identity_rotation(&j.parent_offset) {
        return Err(invalid(
            jname("parent frame rotation (must be identity)"),
            format!("{:?}", j.parent_offset.rotation),
        ));
    }
    if !is_identity_rotation(&j.child_offset) || j.child_offset.translation != [0.0; 3] {
        return Err(invalid(
            jname("child frame (must be the globe's body frame)"),
            format!("{:?}", j.child_offset),
        ));
    }
    let JointKindDescription::Custom { axes } = &j.kind else {
        return Err(invalid(
            jname("kind (a custom joint of three rotations)"),
            format!("{:?}", j.kind),
        ));
    };
    let mut coordinates = Vec::with_capacity(3);
    for (i, ax) in axes.iter().enumerate() {
        let identity = matches!(ax.function, Function::Linear { slope, intercept } if slope == 1.0 && intercept == 0.0);
        let zero = matches!(ax.function, Function::Constant { value } if value == 0.0);
        if i < 3 {
            let name = ax.coordinate.as_ref().filter(|_| identity).ok_or_else(|| {
                invalid(
                    jname(&format!(
                        "rotation {} (must be the identity function of a coordinate)",
                        i + 1
                    )),
                    format!("{:?} of {:?}", ax.function, ax.coordinate),
                )
            })?;
            let c = m
                .coordinate(name)
                .ok_or_else(|| invalid(jname("coordinate"), name))?;
            let n = Vector3::from(ax.axis).norm();
            coordinates.push(JointCoordinate {
                name: name.clone(),
                axis: ax.axis.map(|a| a / n),
                range: c.range,
                default_value: c.default_value,
            });
        } else if !zero {
            return Err(invalid(
                jname(&format!("translation {} (the globe only rotates)", i - 2)),
                format!("{:?}", ax.function),
            ));
        }
    }
    let [ixx, iyy, izz, ixy, ixz, iyz] = body.inertia;
    let wrap_of = |name: &str| m.wrap_objects.iter().find(|w| w.name == name);

    // wrap surfaces the six muscles use, in model order
    let mut wrap_surfaces = Vec::new();
    for w in &m.wrap_objects {
        if !muscles_in
            .iter()
            .any(|(_, md)| md.path.wraps.iter().any(|pw| pw.wrap_object == w.name))
        {
            continue;
        }
        let (radii, kind) = match w.shape {
            WrapShape::Sphere { radius } => ([radius; 3], "WrapSphere"),
            WrapShape::Ellipsoid { dimensions } => (dimensions, "WrapEllipsoid"),
            _ => {
                return Err(invalid(
                    format!("wrap object `{}` (the globe wraps as a sphere)", w.name),
                    format!("{:?}", w.shape),
                ));
            }
        };
        if w.body != globe_body {
            return Err(invalid(
                format!(
                    "wrap object `{}` body (must be the globe `{globe_body}`)",
                    w.name
                ),
                &w.body,
            ));
        }
        wrap_surfaces.push(WrapSurface {
            name: w.name.clone(),
            frame: frame_name(&w.body),
            centre: w.placement.translation,
            radii,
            xyz_body_rotation: xyz_body_rotation(w.placement.rotation),
            kind: kind.to_owned(),
            quadrant: quadrant_name(w.quadrant),
        });
    }

    // muscles
    let mut muscles = Vec::with_capacity(6);
    for (short, md) in &muscles_in {
        let what = |s: &str| format!("muscle `{}` {s}", md.name);
        let pts = &md.path.points;
        if pts.len() != 3 || pts.iter().any(|p| p.kind != PathPointKind::Fixed) {
            return Err(invalid(
                what("path (three fixed points: origin, pulley, insertion)"),
                format!("{} points", pts.len()),
            ));
        }
        let point = |k: usize| FixedPoint {
            name: pts[k].name.clone(),
            frame: frame_name(&pts[k].body),
            location: pts[k].location,
        };
        let wraps = &md.path.wraps;
        let whole = |r: [i64; 2]| r == [-1, -1] || (r[0] <= 1 && r[1] >= pts.len() as i64);
        if wraps.len() != 1 || !whole(wraps[0].range) {
            return Err(invalid(
                what("wraps (one wrap over the whole path)"),
                format!("{} wraps", wraps.len()),
            ));
        }
        if wrap_of(&wraps[0].wrap_object).is_none() {
            return Err(invalid(what("wrap object"), &wraps[0].wrap_object));
        }
        let spec = &md.spec;
        let CurveFamily::Millard(curves) = &spec.curves else {
            return Err(invalid(
                what("class (study A uses Millard2012EquilibriumMuscle)"),
                &md.class,
            ));
        };
        let (ta, td, amin) = match &spec.activation {
            ActivationDynamics::FirstOrder(a) => (
                a.activation_time_constant,
                a.deactivation_time_constant,
                a.minimum_activation,
            ),
            ActivationDynamics::DeGroote(a) => (
                a.activation_time_constant,
                a.deactivation_time_constant,
                0.0,
            ),
        };
        let p = &spec.parameters;
        muscles.push(EyeMuscle {
            name: md.name.clone(),
            short_name: (*short).to_owned(),
            origin: point(0),
            pulley: point(1),
            insertion: point(2),
            wrap_surface: wraps[0].wrap_object.clone(),
            wrap_method: wraps[0].method.clone(),
            max_isometric_force: p.max_isometric_force,
            optimal_fiber_length: p.optimal_fiber_length,
            tendon_slack_length: p.tendon_slack_length,
            pennation_angle_at_optimal: p.pennation_angle_at_optimal,
            max_contraction_velocity: p.max_contraction_velocity,
            ignore_tendon_compliance: spec.tendon == TendonCompliance::Rigid,
            ignore_activation_dynamics: false,
            fiber_damping: spec.fiber_damping,
            activation_time_constant: ta,
            deactivation_time_constant: td,
            minimum_activation: amin,
            min_control: md.control_range[0],
            max_control: md.control_range[1],
            curves: *curves.parameters(),
        });
    }

    // passive tissue on the three eye coordinates
    let mut tissue = Vec::new();
    for f in &m.coordinate_forces {
        if !coordinates.iter().any(|c| c.name == f.coordinate) {
            continue;
        }
        tissue.push(tissue_force(f)?);
    }

    Ok(EyeModel {
        name: m.name.clone(),
        source: format!("{file}, read by sinew's .osim importer"),
        globe: Globe {
            body: globe_body.clone(),
            centre: j.parent_offset.translation,
            radius: wrap_surfaces.first().map_or(0.0, |w| w.radii[0]),
            mass: body.mass,
            mass_center: body.com,
            inertia: [[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]],
        },
        joint: EyeJoint {
            name: j.name.clone(),
            parent: "ground".to_owned(),
            child: globe_body,
            coordinates,
        },
        wrap_surfaces,
        muscles,
        tissue,
    })
}

/// Fits `Q = −k·q − k₃·q³ − c·q̇` to the expression on [`TISSUE_Q`] × [`TISSUE_QDOT`] and checks
/// the fit is exact.
fn tissue_force(f: &osim::ExpressionForceDescription) -> Result<TissueForce, EyeError> {
    let what = || format!("tissue force `{}` expression", f.name);
    let e = Expression::parse(&f.expression).map_err(|err| invalid(what(), err))?;
    let mut normal = Matrix3::zeros();
    let mut rhs = Vector3::zeros();
    let mut samples = Vec::with_capacity(TISSUE_Q.len() * TISSUE_QDOT.len());
    for q in TISSUE_Q {
        for qd in TISSUE_QDOT {
            let row = Vector3::new(q, q * q * q, qd);
            let value = e.eval(q, qd);
            if !value.is_finite() {
                return Err(invalid(
                    what(),
                    format!("{} = {value} at q = {q}, qdot = {qd}", f.expression),
                ));
            }
            normal += row * row.transpose();
            rhs += row * value;
            samples.push((row, value));
        }
    }
    let x = normal
        .cholesky()
        .map(|c| c.solve(&rhs))
        .ok_or_else(|| invalid(what(), "fit is singular"))?;
    let scale = samples.iter().fold(0.0_f64, |s, (_, v)| s.max(v.abs()));
    let residual = samples
        .iter()
        .fold(0.0_f64, |r, (row, v)| r.max((row.dot(&x) - v).abs()));
    if residual > TISSUE_FIT_TOLERANCE * scale.max(f64::MIN_POSITIVE) {
        return Err(invalid(
            format!("{} (must be −k·q − k₃·q³ − c·qdot)", what()),
            format!("`{}`: fit residual {residual:e} N·m", f.expression),
        ));
    }
    Ok(TissueForce {
        name: f.name.clone(),
        coordinate: f.coordinate.clone(),
        expression: f.expression.clone(),
        stiffness: -x[0],
        cubic_stiffness: -x[1],
        damping: -x[2],
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn short_names_from_anatomical_and_short_names() {
        assert_eq!(short_name_of("r_Lateral_Rectus"), Some("LR"));
        assert_eq!(short_name_of("Superior Oblique"), Some("SO"));
        assert_eq!(short_name_of("io"), Some("IO"));
        assert_eq!(short_name_of("r_Levator"), None);
    }

    #[test]
    fn xyz_body_rotation_inverts_the_euler_composition() {
        let (a, b, c) = (0.3, -0.7, 1.1);
        let r = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), a)
            * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), b)
            * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), c);
        let q = r.quaternion();
        let e = xyz_body_rotation([q.i, q.j, q.k, q.w]);
        for (x, y) in e.iter().zip([a, b, c]) {
            assert!((x - y).abs() < 1e-14, "{e:?}");
        }
    }
}
