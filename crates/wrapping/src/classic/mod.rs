//! OpenSim-compatible wrapping: OpenSim's classic `WrapSphere`, `WrapCylinder`,
//! `WrapEllipsoid` and `WrapTorus` as `GeometryPath::applyWrapObjects` applies them, to
//! reproduce OpenSim's muscle lengths and moment arms (not true geodesics; for those use
//! [`crate::solve_path`]).
//!
//! What OpenSim does, and so [`classic_path`]:
//! * Each PathWrap ([`ClassicWrap`], in PathWrapSet order) looks at the path segments between
//!   the first and last active path point of its range — including tangent points already
//!   inserted by other wrap objects — and wraps at most one of them: the first segment whose
//!   wrap is *mandatory* (the straight line cuts the object), otherwise the *wrapped*
//!   candidate with the least length change. Its two tangent points are inserted there.
//! * A segment with an end inside the object does not wrap; a segment over a
//!   quadrant-restricted object may wrap (as a candidate) even when the straight line misses
//!   the object, if its ends straddle the quadrant's axis plane and the line passes on the
//!   inactive side (cylinder, sphere). Sphere and ellipsoid wraps need the line to cut the
//!   object; cylinders without a quadrant too.
//! * With two or more PathWraps the whole set is applied up to 8 times, each wrap starting
//!   from the path the others left, until the length changes by less than 0.5 mm; if in the
//!   first pass the first wrap did not wrap and the second had an end inside its object,
//!   their order is swapped.
//! * Shapes: sphere — great-circle arc in the plane through the line and the centre (a far
//!   side wrap is recorded with a *negative* arc, as OpenSim does); cylinder — planar
//!   tangents slid onto the plane through both ends and a surface "apex", then a helix, and
//!   on paths with several PathWraps OpenSim's 0.1° tangency refinement (driven by its 2 mm
//!   surface sampling); ellipsoid — [`ClassicMethod`] picks a surface point that fixes the
//!   wrapping plane, tangent points by OpenSim's damped Gauss–Newton iteration, the arc as
//!   a polyline of ≤ 499 chords of ~1 mm; torus — a cylinder of the tube radius, restricted
//!   to its side facing the torus axis, placed where the line comes closest to the tube's
//!   centre circle (found, as in OpenSim, by a MINPACK-style Levenberg–Marquardt search).
//! * Length: the straight segments plus the recorded arcs. OpenSim measures the straight
//!   segments with `Point::getLocationInGround`, which caches a tangent point's position the
//!   first time it is asked for in a state and is not refreshed when a later pass of the
//!   multi-object loop moves that tangent point; the arcs and the wrap computations use the
//!   current positions. On paths with two wrap objects this changes lengths (2.1 mm on one
//!   pose of the test fixture; metres where OpenSim's cylinder refinement runs away) and makes
//!   them jump with the pose; it is reproduced here, and [`ClassicPath::tangent_points`] are
//!   those cached positions. With one PathWrap nothing is ever stale.
//! * Gradients (OpenSim's moment-arm semantics, as its `MomentArmSolver`): a unit tension
//!   along each straight segment (directions from the positions above), applied at the
//!   points' current positions, tangent points fixed to their obstacle: dL = Σ over straight
//!   segments of the segment's unit direction · (motion of its far end − motion of its near
//!   end). `dlen_dobstacle` is with respect to the obstacle's world twist (v of the
//!   obstacle-frame origin, ω), translation first, like [`crate::solve_path`]'s. For OpenSim's
//!   exact moment arms where cached positions are stale, declare the bodies
//!   ([`ClassicState::set_bodies`]): OpenSim applies no force across a segment within one body.
//!
//! Where OpenSim's result is NaN or reads unset memory (a line through a sphere's centre,
//! an ellipsoid plane section missed by a sampling ray or a rounding-out-of-range `acos`, a
//! Newton search that does not converge, a singular step in the ellipsoid's tangent
//! iteration, parallel lines in the cylinder's refinement) this module returns a finite
//! result: the sphere case follows OpenSim's effective behaviour (the segment is never
//! chosen), the ellipsoid clamps to the domain, the iterations keep their last finite
//! iterate.
//! OpenSim 4.x without a visualizer is assumed (with one, single-wrap cylinder paths would
//! also be refined).
//!
//! ```
//! use nalgebra::{Isometry3, Vector3};
//! use wrapping::classic::{
//!     ClassicMethod, ClassicObstacle, ClassicQuadrant, ClassicShape, ClassicState, ClassicWrap,
//!     classic_path,
//! };
//! // OpenSim's testWrapCylinder "Perpendicular 1": r = 1, path (2, 0.9, 0) → (−2, 1, 0)
//! let cylinder = ClassicObstacle {
//!     name: "cyl".into(),
//!     shape: ClassicShape::Cylinder { radius: 1.0, length: 10.0 },
//!     quadrant: ClassicQuadrant::All,
//!     method: ClassicMethod::Hybrid,
//!     world_from_obstacle: Isometry3::identity(),
//!     active: true,
//! };
//! let points = [Vector3::new(2.0, 0.9, 0.0), Vector3::new(-2.0, 1.0, 0.0)];
//! let wraps = [ClassicWrap { obstacle: 0, first: 0, last: 1 }];
//! let mut state = ClassicState::default();
//! let path = classic_path(&points, &[cylinder], &wraps, &mut state)?;
//! assert_eq!(path.tangent_points.len(), 1);
//! assert!((path.arc_lengths[0] - 0.0505974872969326).abs() < 1e-12);
//! # Ok::<(), wrapping::WrapError>(())
//! ```

mod cylinder;
mod ellipsoid;
mod geometry;
mod sphere;
mod torus;

use nalgebra::{Isometry3, Vector3, Vector6};
use serde::{Deserialize, Serialize};

use crate::error::WrapError;
use geometry::V3;

/// Shape and dimensions of a classic wrap object, in its own frame (OpenSim's conventions:
/// centred; cylinder axis z, `length` its full extent; torus in the xy plane).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum ClassicShape {
    /// `WrapSphere`.
    Sphere {
        /// Radius (m).
        radius: f64,
    },
    /// `WrapCylinder`: a wrap counts only if a tangent point lies within ±length/2.
    Cylinder {
        /// Radius (m).
        radius: f64,
        /// Full length along z (m).
        length: f64,
    },
    /// `WrapEllipsoid` (OpenSim's `dimensions`).
    Ellipsoid {
        /// Semi-axes along x, y, z (m).
        semi_axes: Vector3<f64>,
    },
    /// `WrapTorus`: tube radius `inner_radius` around the circle of radius `outer_radius`.
    Torus {
        /// Tube radius (m).
        inner_radius: f64,
        /// Radius of the tube's centre circle (m), > `inner_radius`.
        outer_radius: f64,
    },
}

/// OpenSim's wrap `quadrant`: the half of the object (by the sign of one obstacle-frame
/// coordinate) the wire may wrap over.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum ClassicQuadrant {
    /// `all`.
    All,
    /// `+x`, `+y`, `+z` for axis 0, 1, 2.
    Positive(usize),
    /// `-x`, `-y`, `-z` for axis 0, 1, 2.
    Negative(usize),
}

impl ClassicQuadrant {
    /// (axis, ±1), or `None` for [`ClassicQuadrant::All`].
    fn axis_sign(self) -> Option<(usize, i8)> {
        match self {
            Self::All => None,
            Self::Positive(axis) => Some((axis, 1)),
            Self::Negative(axis) => Some((axis, -1)),
        }
    }
}

type Side = ClassicQuadrant;

/// OpenSim's PathWrap `method`; used by ellipsoids only (how the surface point that fixes the
/// wrapping plane is chosen).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum ClassicMethod {
    /// `hybrid` (OpenSim's default): the chord's crossing of the plane normal to the most
    /// parallel axis, blended with the "fan" average direction for oblique chords.
    Hybrid,
    /// `midpoint`: the surface point closest to the chord's midpoint.
    Midpoint,
    /// `axial`: the chord's crossing of the plane normal to the most parallel axis.
    Axial,
}

/// A classic wrap object with its current pose.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ClassicObstacle {
    /// Name used in error messages.
    pub name: String,
    /// Shape and dimensions.
    pub shape: ClassicShape,
    /// Quadrant restriction.
    pub quadrant: ClassicQuadrant,
    /// Ellipsoid method (OpenSim stores it on the PathWrap; ignored by the other shapes).
    pub method: ClassicMethod,
    /// Pose of the obstacle frame in the world (OpenSim: body pose × wrap object's
    /// `translation` and `xyz_body_rotation`).
    pub world_from_obstacle: Isometry3<f64>,
    /// OpenSim's `active`: an inactive object never wraps.
    pub active: bool,
}

/// One PathWrap: obstacle index and the range of path points it considers, as 0-based,
/// inclusive indices into the *active* points passed to [`classic_path`] (the first and last
/// active point within the PathWrap's `range`; the whole path for `range = -1 -1`).
/// `first > last` encodes a range without active points: OpenSim then stops applying wrap
/// objects for this evaluation, and so does [`classic_path`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct ClassicWrap {
    /// Index into the obstacles.
    pub obstacle: usize,
    /// First active point considered.
    pub first: usize,
    /// Last active point considered.
    pub last: usize,
}

/// The result of one evaluation.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ClassicPath {
    /// Path length (m): straight segments plus arcs.
    pub length: f64,
    /// ∂L/∂(point) for every path point (world frame).
    pub dlen_dpoint: Vec<Vector3<f64>>,
    /// ∂L/∂(obstacle twist) for every obstacle: (v, ω), translation first, world frame.
    pub dlen_dobstacle: Vec<Vector6<f64>>,
    /// The wraps that occurred, in path order: (obstacle, first tangent point, second
    /// tangent point), world frame, as OpenSim reports them (`getLocationInGround`: on paths
    /// with several wrap objects, possibly the position cached in an earlier pass).
    pub tangent_points: Vec<(usize, Vector3<f64>, Vector3<f64>)>,
    /// Arc length over the obstacle for each entry of `tangent_points` (m; negative for
    /// OpenSim's far-side sphere wraps).
    pub arc_lengths: Vec<f64>,
}

/// What `wrapLine` decided for one segment (OpenSim's `WrapAction`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
enum Action {
    #[default]
    NoWrap,
    Inside,
    Wrapped,
    Mandatory,
}

/// Tangent points (obstacle frame) and arc length of one wrap.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
struct SurfaceWrap {
    r1: V3,
    r2: V3,
    arc: f64,
}

/// One `wrapLine` call's outcome: `wrap` is `None` when there is nothing to insert
/// (including OpenSim's "wrapped" results whose length change is NaN, never chosen).
#[derive(Debug, Clone, Copy)]
struct LineWrap {
    action: Action,
    wrap: Option<SurfaceWrap>,
}

impl LineWrap {
    fn action(action: Action) -> Self {
        Self { action, wrap: None }
    }
}

/// A node of the current path: an active path point or a tangent point of a PathWrap.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
enum Node {
    Point(usize),
    Tangent { wrap: usize, second: bool },
}

/// Per-path workspace, reusable across evaluations (no allocation once sized): the current
/// path and, per PathWrap, the wrap chosen last time (OpenSim's `previousWrap`). OpenSim
/// reads the previous wrap only in degenerate configurations where its use yields NaN or an
/// unset value (see the module docs), so results do not depend on evaluation history; the
/// previous wraps are kept for inspection ([`ClassicState::previous_wrap`]).
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct ClassicState {
    #[serde(skip)]
    nodes: Vec<Node>,
    #[serde(skip)]
    wraps: Vec<Option<SurfaceWrap>>,
    /// Per PathWrap, the two tangent points' positions as OpenSim's length sees them.
    #[serde(skip)]
    frozen: Vec<[Option<V3>; 2]>,
    previous: Vec<Option<SurfaceWrap>>,
    #[serde(skip)]
    order: Vec<usize>,
    #[serde(skip)]
    actions: Vec<Action>,
    /// Optional rigid-body ids of the points and obstacles (see [`ClassicState::set_bodies`]).
    bodies: Option<(Vec<usize>, Vec<usize>)>,
}

impl ClassicState {
    /// A workspace (sized on first use).
    pub fn new() -> Self {
        Self::default()
    }

    /// Declares which rigid body (mobilized body: bodies welded together count as one) each
    /// path point and each obstacle is fixed to, for the gradients. OpenSim's
    /// `MomentArmSolver` applies no tension across a straight segment whose ends are on the
    /// same body; [`classic_path`] then skips such segments too. This matters only where
    /// OpenSim's cached tangent-point positions (see [`ClassicPath::tangent_points`]) differ
    /// from the current ones, i.e. on some paths with several wrap objects; otherwise those
    /// segments contribute nothing anyway. Both slices must match the next calls' point and
    /// obstacle counts (checked there); `set_bodies(&[], &[])` clears.
    pub fn set_bodies(&mut self, points: &[usize], obstacles: &[usize]) {
        self.bodies = if points.is_empty() && obstacles.is_empty() {
            None
        } else {
            Some((points.to_vec(), obstacles.to_vec()))
        };
    }

    fn same_body(&self, wraps: &[ClassicWrap], a: Node, b: Node) -> bool {
        let Some((points, obstacles)) = &self.bodies else {
            return false;
        };
        let body = |n: Node| match n {
            Node::Point(i) => points[i],
            Node::Tangent { wrap, .. } => obstacles[wraps[wrap].obstacle],
        };
        body(a) == body(b)
    }

    /// Tangent points (obstacle frame) and arc length of the wrap PathWrap `wrap` chose in
    /// the last evaluation, if it wrapped.
    pub fn previous_wrap(&self, wrap: usize) -> Option<(Vector3<f64>, Vector3<f64>, f64)> {
        self.previous
            .get(wrap)
            .copied()
            .flatten()
            .map(|w| (w.r1, w.r2, w.arc))
    }
}

/// Length change of the convergence test between passes (m).
const PASS_TOLERANCE: f64 = 0.0005;
/// Passes over the PathWrapSet when it has two or more entries.
const MAX_PASSES: usize = 8;

fn validate(
    points: &[V3],
    obstacles: &[ClassicObstacle],
    wraps: &[ClassicWrap],
) -> Result<(), WrapError> {
    if points.len() < 2 {
        return Err(WrapError::InvalidModel {
            what: "a path needs at least two active points",
            value: points.len(),
        });
    }
    for (i, p) in points.iter().enumerate() {
        if !p.iter().all(|c| c.is_finite()) {
            return Err(WrapError::NonFinite {
                what: "point",
                index: i,
            });
        }
    }
    for (k, ob) in obstacles.iter().enumerate() {
        let pose = &ob.world_from_obstacle;
        if !(pose.translation.vector.iter().all(|c| c.is_finite())
            && pose.rotation.coords.iter().all(|c| c.is_finite()))
        {
            return Err(WrapError::NonFinite {
                what: "obstacle pose",
                index: k,
            });
        }
        let positive = |dimension: &'static str, value: f64| {
            if value.is_finite() && value > 0.0 {
                Ok(())
            } else {
                Err(WrapError::DegenerateObstacle {
                    obstacle: ob.name.clone(),
                    dimension,
                    value,
                })
            }
        };
        match ob.shape {
            ClassicShape::Sphere { radius } => positive("radius", radius)?,
            ClassicShape::Cylinder { radius, length } => {
                positive("radius", radius)?;
                positive("length", length)?;
            }
            ClassicShape::Ellipsoid { semi_axes } => {
                positive("semi-axis x", semi_axes.x)?;
                positive("semi-axis y", semi_axes.y)?;
                positive("semi-axis z", semi_axes.z)?;
            }
            ClassicShape::Torus {
                inner_radius,
                outer_radius,
            } => {
                positive("inner_radius", inner_radius)?;
                positive("outer_radius", outer_radius)?;
                positive("outer_radius − inner_radius", outer_radius - inner_radius)?;
            }
        }
        if let Some((axis, _)) = ob.quadrant.axis_sign()
            && axis > 2
        {
            return Err(WrapError::InvalidModel {
                what: "quadrant axis (0, 1 or 2)",
                value: axis,
            });
        }
    }
    for w in wraps {
        if w.obstacle >= obstacles.len() {
            return Err(WrapError::InvalidModel {
                what: "wrap obstacle index",
                value: w.obstacle,
            });
        }
        if w.first <= w.last && w.last >= points.len() {
            return Err(WrapError::InvalidModel {
                what: "wrap range point index",
                value: w.last,
            });
        }
    }
    Ok(())
}

/// Applies the wrap objects to the path the way OpenSim 4.x's
/// `GeometryPath::applyWrapObjects` does and returns the length, the gradients and the
/// tangent points. `points`: the active path points (world, m); `wraps`: the PathWrapSet in
/// order. Allocates the result; [`classic_path_into`] reuses one.
///
/// # Errors
/// [`WrapError::InvalidModel`] for fewer than two points, a wrap naming a missing obstacle or
/// point, or a quadrant axis > 2; [`WrapError::DegenerateObstacle`] for a dimension that is
/// not finite and positive (or a torus with outer ≤ inner radius); [`WrapError::NonFinite`]
/// for a NaN or infinite point or pose.
pub fn classic_path(
    points: &[Vector3<f64>],
    obstacles: &[ClassicObstacle],
    wraps: &[ClassicWrap],
    state: &mut ClassicState,
) -> Result<ClassicPath, WrapError> {
    let mut out = ClassicPath::default();
    classic_path_into(points, obstacles, wraps, state, &mut out)?;
    Ok(out)
}

/// [`classic_path`] writing into `out` (its vectors are reused: no allocation once sized).
///
/// # Errors
/// As [`classic_path`].
pub fn classic_path_into(
    points: &[Vector3<f64>],
    obstacles: &[ClassicObstacle],
    wraps: &[ClassicWrap],
    state: &mut ClassicState,
    out: &mut ClassicPath,
) -> Result<(), WrapError> {
    validate(points, obstacles, wraps)?;
    if let Some((pb, ob)) = &state.bodies {
        if pb.len() != points.len() {
            return Err(WrapError::DimensionMismatch {
                what: "point bodies",
                expected: points.len(),
                got: pb.len(),
            });
        }
        if ob.len() != obstacles.len() {
            return Err(WrapError::DimensionMismatch {
                what: "obstacle bodies",
                expected: obstacles.len(),
                got: ob.len(),
            });
        }
    }
    let nw = wraps.len();
    state.wraps.clear();
    state.wraps.resize(nw, None);
    state.frozen.clear();
    state.frozen.resize(nw, [None; 2]);
    state.previous.resize(nw, None);
    state.previous.truncate(nw);
    state.order.clear();
    state.order.extend(0..nw);
    state.actions.clear();
    state.actions.resize(nw, Action::NoWrap);
    state.nodes.clear();
    state.nodes.extend((0..points.len()).map(Node::Point));
    let ctx = Ctx {
        points,
        obstacles,
        wraps,
    };

    ctx.apply_wraps(state);

    // length and gradients of the final path
    out.length = ctx.path_length(state);
    out.dlen_dpoint.clear();
    out.dlen_dpoint.resize(points.len(), Vector3::zeros());
    out.dlen_dobstacle.clear();
    out.dlen_dobstacle.resize(obstacles.len(), Vector6::zeros());
    out.tangent_points.clear();
    out.arc_lengths.clear();
    for k in 1..state.nodes.len() {
        let (na, nb) = (state.nodes[k - 1], state.nodes[k]);
        if ctx.same_obstacle(na, nb) || state.same_body(wraps, na, nb) {
            continue;
        }
        let (a, b) = (ctx.ground(state, na), ctx.ground(state, nb));
        let (u, len) = geometry::unit_or_zero(&(b - a));
        if len == 0.0 {
            continue;
        }
        // moving the far end along u lengthens, the near end shortens; OpenSim's
        // MomentArmSolver applies the unit tension along the cached directions at the
        // tangent points' current locations
        let (xa, xb) = (ctx.current(state, na), ctx.current(state, nb));
        for (node, g, x) in [(na, -u, xa), (nb, u, xb)] {
            match node {
                Node::Point(i) => out.dlen_dpoint[i] += g,
                Node::Tangent { wrap, .. } => {
                    let ob = wraps[wrap].obstacle;
                    let c = obstacles[ob].world_from_obstacle.translation.vector;
                    let w = (x - c).cross(&g);
                    let grad = &mut out.dlen_dobstacle[ob];
                    for j in 0..3 {
                        grad[j] += g[j];
                        grad[3 + j] += w[j];
                    }
                }
            }
        }
    }
    for k in 0..state.nodes.len() {
        let node = state.nodes[k];
        if let Node::Tangent {
            wrap,
            second: false,
        } = node
            && let Some(w) = state.wraps[wrap]
        {
            let r1 = ctx.ground(state, node);
            let r2 = ctx.ground(state, Node::Tangent { wrap, second: true });
            out.tangent_points.push((wraps[wrap].obstacle, r1, r2));
            out.arc_lengths.push(w.arc);
        }
    }
    Ok(())
}

/// The inputs of one evaluation.
struct Ctx<'a> {
    points: &'a [V3],
    obstacles: &'a [ClassicObstacle],
    wraps: &'a [ClassicWrap],
}

impl Ctx<'_> {
    /// Both nodes are tangent points on the same obstacle: a surface arc, not a straight
    /// segment.
    fn same_obstacle(&self, a: Node, b: Node) -> bool {
        match (a, b) {
            (Node::Tangent { wrap: i, .. }, Node::Tangent { wrap: j, .. }) => {
                self.wraps[i].obstacle == self.wraps[j].obstacle
            }
            _ => false,
        }
    }

    /// Current position (world): what OpenSim's wrap objects see (`getLocation`).
    fn current(&self, state: &ClassicState, node: Node) -> V3 {
        match node {
            Node::Point(i) => self.points[i],
            Node::Tangent { wrap, second } => {
                let w = state.wraps[wrap].unwrap_or_default();
                let local = if second { w.r2 } else { w.r1 };
                self.world(wrap, &local)
            }
        }
    }

    fn world(&self, wrap: usize, local: &V3) -> V3 {
        let pose = &self.obstacles[self.wraps[wrap].obstacle].world_from_obstacle;
        pose.transform_point(&(*local).into()).coords
    }

    /// Position in ground as OpenSim's lengths see it (`Point::getLocationInGround`): a
    /// tangent point's is cached the first time it is asked for during one evaluation and
    /// not updated when a later pass moves the point (OpenSim's cache is not invalidated by
    /// `PathWrapPoint::setLocation`). Reproduced because it changes lengths on paths with
    /// several wrap objects.
    fn ground(&self, state: &mut ClassicState, node: Node) -> V3 {
        match node {
            Node::Point(i) => self.points[i],
            Node::Tangent { wrap, second } => {
                let fresh = self.current(state, node);
                *state.frozen[wrap][usize::from(second)].get_or_insert(fresh)
            }
        }
    }

    /// OpenSim's `calcLengthAfterPathComputation`: straight segments, and between two
    /// tangent points of the same obstacle the arc recorded on the second one.
    fn path_length(&self, state: &mut ClassicState) -> f64 {
        let mut length = 0.0;
        let mut a = self.ground(state, state.nodes[0]);
        for k in 1..state.nodes.len() {
            let (na, nb) = (state.nodes[k - 1], state.nodes[k]);
            let b = self.ground(state, nb);
            if self.same_obstacle(na, nb) {
                if let Node::Tangent { wrap, second: true } = nb {
                    length += state.wraps[wrap].map_or(0.0, |w| w.arc);
                }
            } else {
                length += (b - a).norm();
            }
            a = b;
        }
        length
    }

    /// OpenSim's `applyWrapObjects`.
    fn apply_wraps(&self, state: &mut ClassicState) {
        let nw = self.wraps.len();
        if nw == 0 {
            return;
        }
        let passes = if nw < 2 { 1 } else { MAX_PASSES };
        let mut last_length = f64::INFINITY;
        for pass in 0..passes {
            for i in 0..nw {
                state.actions[i] = Action::NoWrap;
                let w = state.order[i];
                remove_tangents(&mut state.nodes, w);
                let spec = self.wraps[w];
                let ob = &self.obstacles[spec.obstacle];
                if !ob.active {
                    continue;
                }
                if spec.first > spec.last {
                    // no active point in the range: OpenSim returns from applyWrapObjects
                    return;
                }
                let find =
                    |p: usize, nodes: &[Node]| nodes.iter().position(|n| *n == Node::Point(p));
                let (Some(start), Some(end)) = (
                    find(spec.first, &state.nodes),
                    find(spec.last, &state.nodes),
                ) else {
                    return;
                };
                let inverse = ob.world_from_obstacle.inverse();
                let mut best: Option<(usize, SurfaceWrap)> = None;
                let mut least_change = f64::INFINITY;
                for k in start..end {
                    let (na, nb) = (state.nodes[k], state.nodes[k + 1]);
                    if self.same_obstacle(na, nb) {
                        continue;
                    }
                    let pa = inverse
                        .transform_point(&self.current(state, na).into())
                        .coords;
                    let pb = inverse
                        .transform_point(&self.current(state, nb).into())
                        .coords;
                    let line = wrap_line(&pa, &pb, ob, nw == 1);
                    state.actions[i] = line.action;
                    match (line.action, line.wrap) {
                        (Action::Mandatory, wrap) => {
                            best = wrap.map(|sw| (k + 1, sw));
                            state.previous[w] = wrap;
                            break;
                        }
                        (Action::Wrapped, Some(sw)) => {
                            // OpenSim's calcPathLengthChange (ends as getLocationInGround)
                            let (ga, gb) = (self.ground(state, na), self.ground(state, nb));
                            let (r1, r2) = (self.world(w, &sw.r1), self.world(w, &sw.r2));
                            let change =
                                (ga - r1).norm() + sw.arc + (gb - r2).norm() - (ga - gb).norm();
                            if change < least_change {
                                best = Some((k + 1, sw));
                                state.previous[w] = Some(sw);
                                least_change = change;
                            }
                        }
                        _ => {}
                    }
                }
                match best {
                    Some((at, sw)) => {
                        state.wraps[w] = Some(sw);
                        state.nodes.insert(
                            at,
                            Node::Tangent {
                                wrap: w,
                                second: false,
                            },
                        );
                        state.nodes.insert(
                            at + 1,
                            Node::Tangent {
                                wrap: w,
                                second: true,
                            },
                        );
                    }
                    None => {
                        state.wraps[w] = None;
                        state.previous[w] = None;
                    }
                }
            }
            let length = self.path_length(state);
            if (length - last_length).abs() < PASS_TOLERANCE {
                break;
            }
            last_length = length;
            if pass == 0
                && nw > 1
                && state.actions[0] == Action::NoWrap
                && state.actions[1] == Action::Inside
            {
                // OpenSim swaps the first two PathWraps and drops the first one's points
                state.order[0] = 1;
                state.order[1] = 0;
                remove_tangents(&mut state.nodes, 0);
            }
        }
    }
}

fn remove_tangents(nodes: &mut Vec<Node>, wrap: usize) {
    nodes.retain(|n| !matches!(n, Node::Tangent { wrap: w, .. } if *w == wrap));
}

/// OpenSim's `wrapLine` of each shape, on a segment in the obstacle frame.
fn wrap_line(p1: &V3, p2: &V3, ob: &ClassicObstacle, single: bool) -> LineWrap {
    match ob.shape {
        ClassicShape::Sphere { radius } => sphere::wrap(p1, p2, radius, ob.quadrant),
        ClassicShape::Cylinder { radius, length } => {
            cylinder::wrap(p1, p2, radius, length, ob.quadrant, single)
        }
        ClassicShape::Ellipsoid { semi_axes } => {
            ellipsoid::wrap(p1, p2, &semi_axes, ob.quadrant, ob.method)
        }
        ClassicShape::Torus {
            inner_radius,
            outer_radius,
        } => torus::wrap(p1, p2, inner_radius, outer_radius, ob.quadrant, single),
    }
}
