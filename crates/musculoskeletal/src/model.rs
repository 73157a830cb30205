//! The runtime model: skeleton + coordinate couplers + muscle paths + coordinate forces, built
//! once from an [`OsimModel`] and immutable afterwards.

use std::path::Path;

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use skeleton::{CompiledFunction, NO_DOF};
use wrapping::{ClassicMethod, ClassicQuadrant, ClassicShape, Obstacle, Surface};

use crate::error::{MusculoskeletalError, Result};
use crate::expression::Expression;
use crate::osim::{
    self, CoordinateInfo, MotionType, OsimModel, PathPointKind, Quadrant, WrapShape,
};

/// A dependent coordinate: `q[dependent] = f(q[independent])` (OpenSim coordinate indices).
#[derive(Debug, Clone)]
pub(crate) struct Coupler {
    pub dependent: usize,
    pub independent: usize,
    pub f: CompiledFunction,
}

/// Where a path point is.
#[derive(Debug, Clone)]
pub(crate) enum PointKind {
    Fixed,
    /// Active while `range[0] ≤ q[coordinate] ≤ range[1]`.
    Conditional {
        coordinate: usize,
        range: [f64; 2],
    },
    /// Location components as functions of coordinates.
    Moving(Box<[Option<(usize, CompiledFunction)>; 3]>),
}

#[derive(Debug, Clone)]
pub(crate) struct PointDef {
    /// Skeleton body index (0 = world).
    pub body: usize,
    /// Location in the body's description frame.
    pub local: Vector3<f64>,
    pub kind: PointKind,
}

#[derive(Debug, Clone)]
pub(crate) struct WrapDef {
    pub name: String,
    pub body: usize,
    pub body_from_obstacle: Isometry3<f64>,
    /// The smooth surface for geodesic wrapping.
    pub obstacle: Obstacle,
    /// OpenSim's shape and quadrant for classic wrapping.
    pub classic: (ClassicShape, ClassicQuadrant),
    pub active: bool,
}

/// One muscle's path definition and Hill model.
#[derive(Debug, Clone)]
pub(crate) struct MuscleDef {
    pub name: String,
    pub points: Vec<PointDef>,
    /// (wrap object index, OpenSim 1-based range, ellipsoid method).
    pub wraps: Vec<(usize, [i64; 2], ClassicMethod)>,
    pub unit: muscle::Musculotendon,
    pub applies_force: bool,
}

/// A musculoskeletal model ready for computation.
///
/// Coordinates are indexed in OpenSim's order ([`Model::coordinates`]); every vector of
/// coordinate values, speeds or accelerations passed in or returned uses that order and SI
/// units (rad, m). Dependent coordinates of `CoordinateCouplerConstraint`s are overwritten from
/// their independent coordinate ([`Model::enforce_couplers`]) before any computation.
#[derive(Debug, Clone)]
pub struct Model {
    pub(crate) description: OsimModel,
    pub(crate) skeleton: skeleton::Model,
    /// OpenSim coordinate k → skeleton q (= v) index.
    pub(crate) q_index: Vec<usize>,
    pub(crate) couplers: Vec<Coupler>,
    pub(crate) wraps: Vec<WrapDef>,
    pub(crate) muscles: Vec<MuscleDef>,
    pub(crate) coordinate_forces: Vec<(usize, Expression)>,
    /// Per skeleton body: the last dof supporting it (or `NO_DOF`).
    pub(crate) last_dof: Vec<usize>,
    /// Per skeleton body: the moving body it is welded to (itself if its joint moves; 0 for
    /// bodies welded to the world).
    pub(crate) mobilized: Vec<usize>,
    /// [`Model::points_inside_wrap_obstacles`].
    pub(crate) inside_wraps: Vec<PointInsideWrap>,
}

/// A path point inside one of its path's wrap obstacles in every pose
/// ([`Model::points_inside_wrap_obstacles`]).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PointInsideWrap {
    /// The muscle.
    pub muscle: String,
    /// The path point.
    pub point: String,
    /// The wrap object.
    pub wrap: String,
    /// How deep inside (m, > 0).
    pub depth: f64,
}

impl std::fmt::Display for PointInsideWrap {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "muscle `{}`: path point `{}` lies {:.2} mm inside wrap object `{}`",
            self.muscle,
            self.point,
            self.depth * 1e3,
            self.wrap
        )
    }
}

fn isometry(p: &skeleton::PoseDescription) -> Isometry3<f64> {
    let [x, y, z, w] = p.rotation;
    Isometry3::from_parts(
        Translation3::from(Vector3::from(p.translation)),
        UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(w, x, y, z)),
    )
}

/// How far a point (obstacle frame) lies inside OpenSim's wrap shape (m; ≤ 0 outside). The
/// cylinder is OpenSim's finite one; the ellipsoid depth is the scaled-radius excess times the
/// smallest semi-axis (exact for a sphere, a lower bound otherwise — the sign is what counts).
fn depth_inside(shape: &ClassicShape, x: &Vector3<f64>) -> f64 {
    match *shape {
        ClassicShape::Sphere { radius } => radius - x.norm(),
        ClassicShape::Cylinder { radius, length } => {
            (radius - x.xy().norm()).min(0.5 * length - x.z.abs())
        }
        ClassicShape::Ellipsoid { semi_axes } => {
            (1.0 - x.component_div(&semi_axes).norm()) * semi_axes.min()
        }
        ClassicShape::Torus {
            inner_radius,
            outer_radius,
        } => inner_radius - Vector3::new(x.xy().norm() - outer_radius, x.z, 0.0).norm(),
    }
}

impl Model {
    /// Imports an `.osim` file and builds the model.
    ///
    /// # Errors
    /// The file's own errors (with line and element), or [`MusculoskeletalError::InFile`]
    /// wrapping what [`Model::new`] rejects.
    pub fn import(path: impl AsRef<Path>) -> Result<Model> {
        let path = path.as_ref();
        Model::new(osim::import(path)?).map_err(|e| MusculoskeletalError::InFile {
            path: path.to_path_buf(),
            source: Box::new(e),
        })
    }

    /// Builds the runtime model from an imported description.
    ///
    /// # Errors
    /// Anything the skeleton rejects, unknown bodies, coordinates or wrap objects, invalid
    /// functions or muscle parameters, coupler cycles.
    pub fn new(description: OsimModel) -> Result<Model> {
        let skeleton = skeleton::Model::new(description.skeleton.clone())?;
        let coords = &description.coordinates;
        let coord_index = |name: &str, context: &str| -> Result<usize> {
            coords.iter().position(|c| c.name == name).ok_or_else(|| {
                MusculoskeletalError::UnknownReference {
                    context: context.to_string(),
                    kind: "coordinate",
                    name: name.to_string(),
                }
            })
        };
        let mut q_index = Vec::with_capacity(coords.len());
        for c in coords {
            let sc = skeleton
                .coordinates()
                .iter()
                .find(|s| s.name == c.name)
                .and_then(|s| s.q_index)
                .ok_or_else(|| MusculoskeletalError::UnknownReference {
                    context: format!("model `{}` skeleton", description.name),
                    kind: "coordinate",
                    name: c.name.clone(),
                })?;
            q_index.push(sc);
        }
        // couplers, ordered so that a dependent is computed after its independent
        let mut couplers = Vec::new();
        for c in &description.couplers {
            let ctx = format!("constraint `{}`", c.name);
            couplers.push(Coupler {
                dependent: coord_index(&c.dependent, &ctx)?,
                independent: coord_index(&c.independent, &ctx)?,
                f: CompiledFunction::new(&c.function, &ctx)?,
            });
        }
        let mut ordered: Vec<Coupler> = Vec::new();
        while !couplers.is_empty() {
            let ready = couplers
                .iter()
                .position(|c| !couplers.iter().any(|d| d.dependent == c.independent));
            match ready {
                Some(k) => ordered.push(couplers.remove(k)),
                None => {
                    return Err(MusculoskeletalError::InvalidInput {
                        what: format!("model `{}`", description.name),
                        message: "coordinate couplers form a cycle".into(),
                    });
                }
            }
        }
        let body_index = |name: &str, context: &str| -> Result<usize> {
            if name == "ground" {
                return Ok(0);
            }
            skeleton
                .body_index(name)
                .ok_or_else(|| MusculoskeletalError::UnknownReference {
                    context: context.to_string(),
                    kind: "body",
                    name: name.to_string(),
                })
        };
        let mut wraps = Vec::new();
        for w in &description.wrap_objects {
            let ctx = format!("wrap object `{}`", w.name);
            let surface = match w.shape {
                WrapShape::Sphere { radius } => Surface::Sphere { radius },
                WrapShape::Cylinder { radius, .. } => Surface::Cylinder { radius },
                // a sphere given as an ellipsoid (the UPAT eye) wraps in closed form
                WrapShape::Ellipsoid {
                    dimensions: [a, b, c],
                } if a == b && b == c => Surface::Sphere { radius: a },
                WrapShape::Ellipsoid { dimensions } => Surface::Ellipsoid {
                    semi_axes: Vector3::from(dimensions),
                },
                WrapShape::Torus {
                    inner_radius,
                    outer_radius,
                } => Surface::Torus {
                    major_radius: outer_radius,
                    minor_radius: inner_radius,
                },
            };
            let mut obstacle = Obstacle::new(w.name.clone(), surface);
            let quadrant = match w.quadrant {
                Quadrant::All => ClassicQuadrant::All,
                Quadrant::Positive(a) => {
                    obstacle = obstacle.with_side(Vector3::ith(a, 1.0));
                    ClassicQuadrant::Positive(a)
                }
                Quadrant::Negative(a) => {
                    obstacle = obstacle.with_side(Vector3::ith(a, -1.0));
                    ClassicQuadrant::Negative(a)
                }
            };
            let shape = match w.shape {
                WrapShape::Sphere { radius } => ClassicShape::Sphere { radius },
                WrapShape::Cylinder { radius, length } => ClassicShape::Cylinder { radius, length },
                WrapShape::Ellipsoid { dimensions } => ClassicShape::Ellipsoid {
                    semi_axes: Vector3::from(dimensions),
                },
                WrapShape::Torus {
                    inner_radius,
                    outer_radius,
                } => ClassicShape::Torus {
                    inner_radius,
                    outer_radius,
                },
            };
            wraps.push(WrapDef {
                name: w.name.clone(),
                body: body_index(&w.body, &ctx)?,
                body_from_obstacle: isometry(&w.placement),
                obstacle,
                classic: (shape, quadrant),
                active: w.active,
            });
        }
        let mut muscles = Vec::new();
        for m in &description.muscles {
            let ctx = format!("muscle `{}`", m.name);
            let mut points = Vec::new();
            for p in &m.path.points {
                let pctx = format!("{ctx} point `{}`", p.name);
                let kind = match &p.kind {
                    PathPointKind::Fixed => PointKind::Fixed,
                    PathPointKind::Conditional { coordinate, range } => PointKind::Conditional {
                        coordinate: coord_index(coordinate, &pctx)?,
                        range: *range,
                    },
                    PathPointKind::Moving { components } => {
                        let mut out: [Option<(usize, CompiledFunction)>; 3] = [None, None, None];
                        for (k, c) in components.iter().enumerate() {
                            if let Some(c) = c {
                                out[k] = Some((
                                    coord_index(&c.coordinate, &pctx)?,
                                    CompiledFunction::new(&c.function, &pctx)?,
                                ));
                            }
                        }
                        PointKind::Moving(Box::new(out))
                    }
                };
                points.push(PointDef {
                    body: body_index(&p.body, &pctx)?,
                    local: Vector3::from(p.location),
                    kind,
                });
            }
            let mut mw = Vec::new();
            for w in &m.path.wraps {
                let k = wraps
                    .iter()
                    .position(|o: &WrapDef| o.name == w.wrap_object)
                    .ok_or_else(|| MusculoskeletalError::UnknownReference {
                        context: ctx.clone(),
                        kind: "wrap object",
                        name: w.wrap_object.clone(),
                    })?;
                let method = match w.method.to_ascii_lowercase().as_str() {
                    "midpoint" => ClassicMethod::Midpoint,
                    "axial" => ClassicMethod::Axial,
                    _ => ClassicMethod::Hybrid,
                };
                mw.push((k, w.range, method));
            }
            muscles.push(MuscleDef {
                name: m.name.clone(),
                points,
                wraps: mw,
                unit: muscle::Musculotendon::from_spec(m.spec.clone())?,
                applies_force: m.applies_force,
            });
        }
        let mut coordinate_forces = Vec::new();
        for f in &description.coordinate_forces {
            coordinate_forces.push((
                coord_index(&f.coordinate, &format!("force `{}`", f.name))?,
                Expression::parse(&f.expression)?,
            ));
        }
        // last supporting dof of each body
        let nb = skeleton.nbody();
        let mut last_dof = vec![NO_DOF; nb + 1];
        let mut mobilized = vec![0; nb + 1];
        for b in 1..=nb {
            mobilized[b] = if skeleton.joint(b).nv() > 0 {
                b
            } else {
                mobilized[skeleton.parent(b)]
            };
            let nv_b = skeleton.joint(b).nv();
            last_dof[b] = if nv_b > 0 {
                skeleton.idx_v(b) + nv_b - 1
            } else {
                last_dof[skeleton.parent(b)]
            };
        }
        let mut model = Model {
            inside_wraps: Vec::new(),
            description,
            skeleton,
            q_index,
            couplers: ordered,
            wraps,
            muscles,
            coordinate_forces,
            last_dof,
            mobilized,
        };
        model.inside_wraps = model.find_points_inside_wraps()?;
        Ok(model)
    }

    /// Path points that lie inside one of their path's wrap obstacles in *every* pose: fixed or
    /// conditional points moving rigidly with the obstacle (same body, or bodies welded
    /// together). No pose brings them out, so every wrap of that span is skipped (OpenSim's
    /// behaviour: a wrap with an end point inside does not engage) and the obstacle never
    /// acts on the muscle — usually a modelling slip (walk3d's `gasmed_r-P1` lies 0.9 mm inside
    /// `GasMed_at_condyles_r`). Found when the model is built; the model still loads, as in
    /// OpenSim, and callers decide whether to warn or refuse.
    pub fn points_inside_wrap_obstacles(&self) -> &[PointInsideWrap] {
        &self.inside_wraps
    }

    /// Refuses a model with [points inside their own wrap obstacles](Self::points_inside_wrap_obstacles),
    /// for callers that treat them as errors.
    ///
    /// # Errors
    /// [`MusculoskeletalError::PointInsideWrapObstacle`] for the first one.
    pub fn refuse_points_inside_wraps(&self) -> Result<()> {
        match self.inside_wraps.first() {
            None => Ok(()),
            Some(p) => Err(MusculoskeletalError::PointInsideWrapObstacle {
                muscle: p.muscle.clone(),
                point: p.point.clone(),
                wrap: p.wrap.clone(),
                depth: p.depth,
            }),
        }
    }

    fn find_points_inside_wraps(&self) -> Result<Vec<PointInsideWrap>> {
        let mut found = Vec::new();
        if self.muscles.iter().all(|m| m.wraps.is_empty()) {
            return Ok(found);
        }
        let mut sk = skeleton::Data::new(&self.skeleton);
        skeleton::forward_kinematics(&self.skeleton, &mut sk, &skeleton::neutral(&self.skeleton))?;
        let pose = |b: usize| -> Result<Isometry3<f64>> {
            Ok(crate::paths::iso(&skeleton::body_pose(
                &self.skeleton,
                &sk,
                b,
            )?))
        };
        for (m, def) in self.muscles.iter().zip(&self.description.muscles) {
            for &(w, range, _) in &m.wraps {
                let wrap = &self.wraps[w];
                if !wrap.active {
                    continue;
                }
                let (lo, hi) = crate::paths::wrap_range(range, m.points.len());
                let world_from_obstacle = pose(wrap.body)? * wrap.body_from_obstacle;
                for (p, desc) in m.points[lo..=hi].iter().zip(&def.path.points[lo..=hi]) {
                    if matches!(p.kind, PointKind::Moving(_))
                        || self.mobilized[p.body] != self.mobilized[wrap.body]
                    {
                        continue;
                    }
                    let x = world_from_obstacle
                        .inverse_transform_point(&(pose(p.body)? * nalgebra::Point3::from(p.local)))
                        .coords;
                    let depth = depth_inside(&wrap.classic.0, &x);
                    if depth > 0.0 {
                        found.push(PointInsideWrap {
                            muscle: m.name.clone(),
                            point: desc.name.clone(),
                            wrap: wrap.name.clone(),
                            depth,
                        });
                    }
                }
            }
        }
        Ok(found)
    }

    /// The imported description (names, parameters, import report).
    pub fn description(&self) -> &OsimModel {
        &self.description
    }

    /// The rigid-body model (its q order differs from OpenSim's; see [`Model::skeleton_index`]).
    pub fn skeleton(&self) -> &skeleton::Model {
        &self.skeleton
    }

    /// Coordinates in OpenSim order.
    pub fn coordinates(&self) -> &[CoordinateInfo] {
        &self.description.coordinates
    }

    /// Number of coordinates.
    pub fn ncoord(&self) -> usize {
        self.q_index.len()
    }

    /// Index of a coordinate by name.
    pub fn coordinate_index(&self, name: &str) -> Option<usize> {
        self.description
            .coordinates
            .iter()
            .position(|c| c.name == name)
    }

    /// Skeleton q/v index of OpenSim coordinate `k`.
    pub fn skeleton_index(&self, k: usize) -> usize {
        self.q_index[k]
    }

    /// Whether coordinate `k` is set by a coupler.
    pub fn is_dependent(&self, k: usize) -> bool {
        self.couplers.iter().any(|c| c.dependent == k)
    }

    /// Whether coordinate `k` is an angle.
    pub fn is_rotational(&self, k: usize) -> bool {
        self.description.coordinates[k].motion_type == MotionType::Rotational
    }

    /// Muscle names in model order.
    pub fn muscle_names(&self) -> impl Iterator<Item = &str> {
        self.muscles.iter().map(|m| m.name.as_str())
    }

    /// Number of muscles.
    pub fn nmuscle(&self) -> usize {
        self.muscles.len()
    }

    /// Index of a muscle by name.
    pub fn muscle_index(&self, name: &str) -> Option<usize> {
        self.muscles.iter().position(|m| m.name == name)
    }

    /// Whether muscle `k` applies force (OpenSim `appliesForce`; disabled muscles still have
    /// paths).
    pub fn applies_force(&self, k: usize) -> bool {
        self.muscles[k].applies_force
    }

    /// The Hill model of muscle `k`.
    pub fn musculotendon(&self, k: usize) -> &muscle::Musculotendon {
        &self.muscles[k].unit
    }

    /// Default coordinate values (OpenSim `default_value`), couplers applied.
    pub fn default_coordinates(&self) -> Vec<f64> {
        let mut q: Vec<f64> = self
            .description
            .coordinates
            .iter()
            .map(|c| c.default_value)
            .collect();
        self.enforce_couplers(&mut q);
        q
    }

    /// Sets every dependent coordinate from its independent one.
    pub fn enforce_couplers(&self, q: &mut [f64]) {
        for c in &self.couplers {
            q[c.dependent] = c.f.eval(q[c.independent]).0;
        }
    }

    /// Sets dependent speeds (and, given accelerations, dependent accelerations) consistently
    /// with the couplers: q̇_d = f′ q̇_i, q̈_d = f″ q̇_i² + f′ q̈_i.
    pub fn enforce_coupler_rates(&self, q: &[f64], qdot: &mut [f64], qddot: Option<&mut [f64]>) {
        match qddot {
            Some(a) => {
                for c in &self.couplers {
                    let (_, d1, d2) = c.f.eval(q[c.independent]);
                    let v = qdot[c.independent];
                    a[c.dependent] = d2 * v * v + d1 * a[c.independent];
                    qdot[c.dependent] = d1 * v;
                }
            }
            None => {
                for c in &self.couplers {
                    qdot[c.dependent] = c.f.eval(q[c.independent]).1 * qdot[c.independent];
                }
            }
        }
    }

    /// Checks a coordinate-order vector's length and finiteness.
    pub(crate) fn check(&self, what: &str, x: &[f64]) -> Result<()> {
        if x.len() != self.ncoord() {
            return Err(MusculoskeletalError::InvalidInput {
                what: what.to_string(),
                message: format!(
                    "expected {} values (one per coordinate), found {}",
                    self.ncoord(),
                    x.len()
                ),
            });
        }
        if let Some(k) = x.iter().position(|v| !v.is_finite()) {
            return Err(MusculoskeletalError::InvalidInput {
                what: what.to_string(),
                message: format!(
                    "coordinate `{}` is {}",
                    self.description.coordinates[k].name, x[k]
                ),
            });
        }
        Ok(())
    }
}
