//! The wire-path model (immutable, serde), its reusable workspace [`WrapData`], the solve
//! entry point [`solve_path`] and the exact length derivatives.

use liegroup::SE3;
use nalgebra::{Vector3, Vector6};
use serde::{Deserialize, Serialize};

use crate::closed_form::{straight, wrap_capsule, wrap_cylinder, wrap_sphere};
use crate::error::WrapError;
use crate::ngv::{self, Workspace};
use crate::surface::Surface;

/// One wrapping obstacle: a surface in its own frame plus optional hints.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Obstacle {
    /// Name used in error messages.
    pub name: String,
    /// Shape and dimensions (obstacle frame).
    pub surface: Surface,
    /// Side hint (obstacle frame): a direction that selects which side of the obstacle the
    /// wire passes when it wraps (like OpenSim's wrap quadrant or MuJoCo's side site). Exact
    /// for the closed forms (the way around whose arc midpoint lies toward `side`); for the
    /// Newton solver it places the cold-start contact (closed-form side on the sphere and
    /// cylinder, tracking point shifted toward `side` otherwise), after which the solver
    /// follows the path continuously. `None`: the shorter way (closed forms) or the side of
    /// the straight line (solver).
    pub side: Option<Vector3<f64>>,
    /// Initial contact point hint (obstacle frame, need not be on the surface), used when
    /// the solver starts without a warm start. `None`: the point of the straight line
    /// closest to the surface.
    pub contact_hint: Option<Vector3<f64>>,
}

impl Obstacle {
    /// An obstacle without hints.
    pub fn new(name: impl Into<String>, surface: Surface) -> Self {
        Self {
            name: name.into(),
            surface,
            side: None,
            contact_hint: None,
        }
    }

    /// Sets the side hint (obstacle frame).
    pub fn with_side(mut self, side: Vector3<f64>) -> Self {
        self.side = Some(side);
        self
    }

    /// Sets the initial contact hint (obstacle frame).
    pub fn with_contact_hint(mut self, hint: Vector3<f64>) -> Self {
        self.contact_hint = Some(hint);
        self
    }
}

/// A wire from point 0 (origin) through via points to point `npoint − 1` (insertion); span
/// k runs from point k to point k + 1 over the obstacles `spans[k]`, in that order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WirePath {
    /// Path name.
    pub name: String,
    /// Obstacles (indices are `ObstacleId`s into this list).
    pub obstacles: Vec<Obstacle>,
    /// Per span, the ordered obstacle indices it may wrap over; length `npoint − 1`.
    pub spans: Vec<Vec<usize>>,
}

/// Solver settings. Defaults follow Simbody's `CableSpan` where they exist.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct WrapSettings {
    /// Path-error tolerance: largest sine of the misalignment angle between a straight
    /// segment and the geodesic at a contact point. Default: 1e-12.
    pub tolerance: f64,
    /// Newton iteration limit per span. Default: 50.
    pub max_iterations: usize,
    /// Largest Newton step, as an angle (rad); lengths are capped at this angle times the
    /// obstacle's length scale. Default: 10° (Simbody).
    pub max_step_angle: f64,
    /// Largest integrator step for ellipsoid and torus geodesics (order-8 Gragg–Bulirsch–
    /// Stoer steps), as a fraction of the obstacle's smallest radius of curvature. Default:
    /// 0.2 (geodesic end points within about 1e-10 of the converged integration on unit-size
    /// obstacles).
    pub integrator_step: f64,
    /// Use the closed-form tangent–arc–tangent solution for a span with a single sphere or
    /// cylinder. Default: true.
    pub closed_form: bool,
    /// Start from the previous solution stored in [`WrapData`]. Default: true.
    pub warm_start: bool,
}

impl WrapSettings {
    /// Checks that the tolerance, step cap and integrator step are finite and > 0 (also run
    /// by [`solve_path`]).
    ///
    /// # Errors
    /// [`WrapError::InvalidSettings`] naming the setting.
    pub fn validate(&self) -> Result<(), WrapError> {
        for (setting, value) in [
            ("tolerance", self.tolerance),
            ("max_step_angle", self.max_step_angle),
            ("integrator_step", self.integrator_step),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(WrapError::InvalidSettings { setting, value });
            }
        }
        Ok(())
    }
}

impl Default for WrapSettings {
    fn default() -> Self {
        Self {
            tolerance: 1e-12,
            max_iterations: 50,
            max_step_angle: 10f64.to_radians(),
            integrator_step: 0.2,
            closed_form: true,
            warm_start: true,
        }
    }
}

/// The wire's contact with one obstacle in one span. World-frame fields are outputs; the
/// obstacle-frame fields are the solver state (the warm start).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Contact {
    /// Obstacle index.
    pub obstacle: usize,
    /// True if the wire touches the obstacle; otherwise the other fields are stale.
    pub active: bool,
    /// First contact point, world frame (m).
    pub start: Vector3<f64>,
    /// Last contact point, world frame (m).
    pub end: Vector3<f64>,
    /// Unit tangent of the geodesic at `start`, world frame.
    pub start_tangent: Vector3<f64>,
    /// Unit tangent of the geodesic at `end`, world frame.
    pub end_tangent: Vector3<f64>,
    /// Geodesic length on the surface (m).
    pub arc_length: f64,
    /// Geodesic start point, obstacle frame (m).
    pub local_start: Vector3<f64>,
    /// Geodesic start tangent, obstacle frame.
    pub local_tangent: Vector3<f64>,
}

impl Contact {
    fn inactive(obstacle: usize) -> Self {
        Self {
            obstacle,
            active: false,
            start: Vector3::zeros(),
            end: Vector3::zeros(),
            start_tangent: Vector3::zeros(),
            end_tangent: Vector3::zeros(),
            arc_length: 0.0,
            local_start: Vector3::zeros(),
            local_tangent: Vector3::zeros(),
        }
    }
}

/// Workspace and results of [`solve_path`] for one [`WirePath`]; sized once by
/// [`WrapData::new`], no allocation afterwards.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WrapData {
    /// Total wire length (m).
    pub length: f64,
    /// Contacts, span after span in path order (`contact_offset[k]..contact_offset[k+1]`
    /// for span k).
    pub contacts: Vec<Contact>,
    /// Start of each span's contacts in `contacts`, length `nspan + 1`.
    pub contact_offset: Vec<usize>,
    /// Per path point, the unit vector toward the previous path point (contact or point),
    /// world frame; zero for the origin. Length `npoint`.
    pub direction_prev: Vec<Vector3<f64>>,
    /// Per path point, the unit vector toward the next path point, world frame; zero for the
    /// insertion. Length `npoint`.
    pub direction_next: Vec<Vector3<f64>>,
    /// ∂L/∂p for each path point's world position (dimensionless), length `npoint`:
    /// `−(direction_prev + direction_next)`.
    pub dlen_dpoint: Vec<Vector3<f64>>,
    /// ∂L/∂ξ for each obstacle's world twist ξ = (v, ω), translation first (v = velocity of
    /// the obstacle-frame origin, ω = angular velocity, both world frame): dL/dt = ∂L/∂ξ · ξ.
    /// Length `nobstacle`; units (1, m).
    pub dlen_dobstacle: Vec<Vector6<f64>>,
    /// Newton iterations of the last solve (summed over spans; 0 for closed forms).
    pub iterations: usize,
    /// Largest remaining path error of the last solve.
    pub residual: f64,
    #[serde(skip)]
    ws: Workspace,
}

impl WrapData {
    /// Sizes the workspace for `path`.
    pub fn new(path: &WirePath) -> Self {
        let npoint = path.spans.len() + 1;
        let mut contacts = Vec::new();
        let mut contact_offset = vec![0];
        let mut widest = 0;
        for span in &path.spans {
            contacts.extend(span.iter().map(|&o| Contact::inactive(o)));
            contact_offset.push(contacts.len());
            widest = widest.max(span.len());
        }
        let ncontact = contacts.len();
        Self {
            length: 0.0,
            contacts,
            contact_offset,
            direction_prev: vec![Vector3::zeros(); npoint],
            direction_next: vec![Vector3::zeros(); npoint],
            dlen_dpoint: vec![Vector3::zeros(); npoint],
            dlen_dobstacle: vec![Vector6::zeros(); path.obstacles.len()],
            iterations: 0,
            residual: 0.0,
            ws: Workspace::new(widest, ncontact),
        }
    }

    /// Forgets the warm start: the next solve starts from the hints.
    pub fn reset(&mut self) {
        for c in &mut self.contacts {
            *c = Contact::inactive(c.obstacle);
        }
    }
}

impl WirePath {
    /// A path from its obstacles and spans, checked.
    ///
    /// # Errors
    /// [`WrapError::InvalidModel`] for no span, an unknown obstacle index or an obstacle
    /// repeated within a span; [`WrapError::DegenerateObstacle`] for bad dimensions.
    pub fn new(
        name: impl Into<String>,
        obstacles: Vec<Obstacle>,
        spans: Vec<Vec<usize>>,
    ) -> Result<Self, WrapError> {
        let path = Self {
            name: name.into(),
            obstacles,
            spans,
        };
        path.validate()?;
        Ok(path)
    }

    /// A two-point path over the given obstacles in order.
    ///
    /// # Errors
    /// As [`WirePath::new`].
    pub fn single_span(
        name: impl Into<String>,
        obstacles: Vec<Obstacle>,
    ) -> Result<Self, WrapError> {
        let span = (0..obstacles.len()).collect();
        Self::new(name, obstacles, vec![span])
    }

    /// Number of path points (origin, via points, insertion).
    pub fn npoint(&self) -> usize {
        self.spans.len() + 1
    }

    /// Checks indices and dimensions (also run by [`WirePath::new`]; call it after editing
    /// fields directly).
    ///
    /// # Errors
    /// As [`WirePath::new`].
    pub fn validate(&self) -> Result<(), WrapError> {
        if self.spans.is_empty() {
            return Err(WrapError::InvalidModel {
                what: "a path needs at least one span (two points)",
                value: 0,
            });
        }
        for o in &self.obstacles {
            o.surface.validate(&o.name)?;
        }
        for span in &self.spans {
            for (i, &o) in span.iter().enumerate() {
                if o >= self.obstacles.len() {
                    return Err(WrapError::InvalidModel {
                        what: "obstacle index out of range",
                        value: o,
                    });
                }
                if span[..i].contains(&o) {
                    return Err(WrapError::InvalidModel {
                        what: "obstacle repeated within a span",
                        value: o,
                    });
                }
            }
        }
        Ok(())
    }
}

/// Solves the locally shortest wire path for the given point positions and obstacle poses,
/// filling `data` (length, contacts, directions, exact length gradients) and returning the
/// length (m).
///
/// # Arguments
/// * `points`: world positions of the path points (m), length `path.npoint()`.
/// * `world_from_obstacle`: obstacle poses, length `path.obstacles.len()`.
///
/// A span with one sphere or cylinder uses the closed form (if `settings.closed_form`);
/// otherwise the natural-geodesic-variation Newton solver runs, warm-started from `data`.
///
/// # Errors
/// Size mismatch, non-finite input, a point inside an obstacle of its span (by more than
/// 1e-9 of the obstacle's size; points on the surface are allowed), or no convergence (the
/// error names the worst obstacle and its path error). The length is never NaN: on error
/// `data.length` and the gradients keep the previous solution, and the failing span's warm
/// start is cleared so that the next call starts from the hints.
///
/// # Example
/// ```
/// use liegroup::SE3;
/// use nalgebra::Vector3;
/// use wrapping::{solve_path, Obstacle, Surface, WirePath, WrapData, WrapSettings};
/// let path = WirePath::single_span("w", vec![Obstacle::new("ball", Surface::Sphere { radius: 1.0 })])?;
/// let mut data = WrapData::new(&path);
/// let pts = [Vector3::new(2.0, 0.1, 0.0), Vector3::new(-2.0, 0.1, 0.0)];
/// let l = solve_path(&path, &mut data, &pts, &[SE3::identity()], &WrapSettings::default())?;
/// // two tangents √(|p|² − 1) plus the arc θ − 2·acos(1/|p|)
/// let d = (4.0f64 + 0.01).sqrt();
/// let theta = std::f64::consts::PI - 2.0 * (0.1f64 / 2.0).atan();
/// let expected = 2.0 * (d * d - 1.0).sqrt() + theta - 2.0 * (1.0 / d).acos();
/// assert!((l - expected).abs() < 1e-13);
/// # Ok::<(), wrapping::WrapError>(())
/// ```
pub fn solve_path(
    path: &WirePath,
    data: &mut WrapData,
    points: &[Vector3<f64>],
    world_from_obstacle: &[SE3],
    settings: &WrapSettings,
) -> Result<f64, WrapError> {
    settings.validate()?;
    path.validate()?;
    check_data(path, data)?;
    check_inputs(path, points, world_from_obstacle)?;
    if !settings.warm_start {
        data.reset();
    }
    data.iterations = 0;
    data.residual = 0.0;
    let widest = path.spans.iter().map(Vec::len).max().unwrap_or(0);
    data.ws.ensure(widest, data.contacts.len());
    for (k, span) in path.spans.iter().enumerate() {
        let (a, b) = (points[k], points[k + 1]);
        let range = data.contact_offset[k]..data.contact_offset[k + 1];
        let contacts = &mut data.contacts[range];
        let closed = settings.closed_form
            && span.len() == 1
            && path.obstacles[span[0]].surface.is_analytic()
            && closed_form_span(path, contacts, &a, &b, world_from_obstacle)?;
        if !closed && !span.is_empty() {
            data.ws.span_offset = data.contact_offset[k];
            let solved = ngv::solve_span(
                path,
                contacts,
                &a,
                &b,
                world_from_obstacle,
                settings,
                &mut data.ws,
            );
            let (it, res) = match solved {
                Ok(v) => v,
                Err(e) => {
                    // no warm start from a failed iterate
                    contacts
                        .iter_mut()
                        .for_each(|c| *c = Contact::inactive(c.obstacle));
                    return Err(e);
                }
            };
            data.iterations += it;
            data.residual = data.residual.max(res);
        }
    }
    let previous = data.length;
    fill_outputs(path, data, points, world_from_obstacle);
    if !data.length.is_finite() {
        // defensive: should not occur for validated input
        data.length = previous;
        data.reset();
        return Err(WrapError::NoConvergence {
            obstacle: path.name.clone(),
            iterations: data.iterations,
            residual: f64::INFINITY,
        });
    }
    Ok(data.length)
}

/// `data` must have been built by [`WrapData::new`] for this path.
fn check_data(path: &WirePath, data: &WrapData) -> Result<(), WrapError> {
    let mut ok = data.contact_offset.len() == path.spans.len() + 1
        && data.dlen_dobstacle.len() == path.obstacles.len()
        && data.dlen_dpoint.len() == path.npoint()
        && data.direction_prev.len() == path.npoint()
        && data.direction_next.len() == path.npoint();
    if ok {
        for (k, span) in path.spans.iter().enumerate() {
            let (a, b) = (data.contact_offset[k], data.contact_offset[k + 1]);
            ok &= b >= a
                && b - a == span.len()
                && data
                    .contacts
                    .get(a..b)
                    .is_some_and(|cs| cs.iter().zip(span).all(|(c, &o)| c.obstacle == o));
        }
    }
    if ok {
        Ok(())
    } else {
        Err(WrapError::InvalidModel {
            what: "WrapData was not built for this path (use WrapData::new)",
            value: data.contacts.len(),
        })
    }
}

fn check_inputs(path: &WirePath, points: &[Vector3<f64>], poses: &[SE3]) -> Result<(), WrapError> {
    if points.len() != path.npoint() {
        return Err(WrapError::DimensionMismatch {
            what: "points",
            expected: path.npoint(),
            got: points.len(),
        });
    }
    if poses.len() != path.obstacles.len() {
        return Err(WrapError::DimensionMismatch {
            what: "world_from_obstacle",
            expected: path.obstacles.len(),
            got: poses.len(),
        });
    }
    if let Some(i) = points.iter().position(|p| !p.iter().all(|c| c.is_finite())) {
        return Err(WrapError::NonFinite {
            what: "point",
            index: i,
        });
    }
    if let Some(i) = poses.iter().position(|x| {
        !x.translation.iter().all(|c| c.is_finite())
            || !x.rotation.quaternion().coords.iter().all(|c| c.is_finite())
    }) {
        return Err(WrapError::NonFinite {
            what: "obstacle pose",
            index: i,
        });
    }
    // every point must be outside the obstacles of its adjacent spans
    for (k, span) in path.spans.iter().enumerate() {
        for &o in span {
            let ob = &path.obstacles[o];
            let inv = poses[o].inverse();
            for i in [k, k + 1] {
                // points on the surface (an insertion on the globe) are fine: tolerance
                // 1e-9 of the obstacle size
                let v = ob.surface.clearance(&inv.act(&points[i]));
                if v < -1e-9 * ob.surface.step_scale() {
                    return Err(WrapError::PointInsideObstacle {
                        obstacle: ob.name.clone(),
                        point: i,
                        value: v,
                    });
                }
            }
        }
    }
    Ok(())
}

/// The closed-form solution of a span with one sphere, cylinder or capsule obstacle; false
/// if there is none (a capsule wrap crossing a seam), for the solver to run.
///
/// # Errors
/// [`WrapError::OffLateralSurface`] for a capped-cylinder wrap beyond a cap.
fn closed_form_span(
    path: &WirePath,
    contacts: &mut [Contact],
    a: &Vector3<f64>,
    b: &Vector3<f64>,
    poses: &[SE3],
) -> Result<bool, WrapError> {
    let c = &mut contacts[0];
    let ob = &path.obstacles[c.obstacle];
    let x = &poses[c.obstacle];
    let inv = x.inverse();
    let (al, bl) = (inv.act(a), inv.act(b));
    let side = ob.side.as_ref();
    let w = match ob.surface {
        Surface::Sphere { radius } => wrap_sphere(&al, &bl, radius, side),
        Surface::Cylinder { radius } => wrap_cylinder(&al, &bl, radius, side),
        Surface::CappedCylinder { radius, .. } => {
            if ob.surface.segment_entry(&al, &bl).is_some() {
                let w = wrap_cylinder(&al, &bl, radius, side);
                ngv::check_lateral(ob, w.contact_start.z)?;
                ngv::check_lateral(ob, w.contact_end.z)?;
                w
            } else {
                // passes beyond the end
                straight(&al, &bl)
            }
        }
        Surface::Capsule {
            radius,
            half_height,
        } => match wrap_capsule(&al, &bl, radius, half_height, side) {
            Some(w) => w,
            None => return Ok(false),
        },
        Surface::Ellipsoid { .. } | Surface::Torus { .. } => return Ok(false),
    };
    c.active = w.wrapped;
    if w.wrapped {
        let r = x.rotation;
        c.local_start = w.contact_start;
        c.local_tangent = w.direction_start;
        c.arc_length = w.arc_length;
        c.start = x.act(&w.contact_start);
        c.end = x.act(&w.contact_end);
        c.start_tangent = r.act(&w.direction_start);
        c.end_tangent = r.act(&w.direction_end);
    }
    Ok(true)
}

/// From the solved contacts: length, point directions and the exact gradients.
fn fill_outputs(path: &WirePath, data: &mut WrapData, points: &[Vector3<f64>], poses: &[SE3]) {
    let mut length = 0.0;
    for g in &mut data.dlen_dobstacle {
        *g = Vector6::zeros();
    }
    for v in data
        .direction_prev
        .iter_mut()
        .chain(data.direction_next.iter_mut())
    {
        *v = Vector3::zeros();
    }
    for k in 0..path.spans.len() {
        // walk the span: point k, active contacts, point k + 1
        let mut prev = points[k];
        let mut prev_obstacle: Option<usize> = None;
        let mut prev_tangent: Option<Vector3<f64>> = None;
        let mut first = true;
        let range = data.contact_offset[k]..data.contact_offset[k + 1];
        for ci in range.clone().chain(std::iter::once(usize::MAX)) {
            let (next, next_obstacle, after) = if ci == usize::MAX {
                (points[k + 1], None, None)
            } else {
                let c = &data.contacts[ci];
                if !c.active {
                    continue;
                }
                (
                    c.start,
                    Some(c.obstacle),
                    Some((c.end, c.arc_length, c.end_tangent)),
                )
            };
            // straight segment prev → next, unit direction u; a (numerically) zero segment,
            // e.g. an insertion on the surface, takes the adjacent geodesic's tangent
            let d = next - prev;
            let len = d.norm();
            length += len;
            let (tangent, near) = if ci == usize::MAX {
                (prev_tangent, prev_obstacle)
            } else {
                (Some(data.contacts[ci].start_tangent), next_obstacle)
            };
            let eps = near.map_or(0.0, |o| 1e-6 * path.obstacles[o].surface.step_scale());
            let u = match tangent {
                Some(t) if len <= eps => t,
                _ if len > 0.0 => d / len,
                _ => Vector3::zeros(),
            };
            if first {
                data.direction_next[k] = u;
                first = false;
            }
            // dL = u·(δnext − δprev); contact points move with their obstacle
            for (o, pt, sign) in [(prev_obstacle, prev, -1.0), (next_obstacle, next, 1.0)] {
                if let Some(o) = o {
                    let r = pt - poses[o].translation;
                    let g = &mut data.dlen_dobstacle[o];
                    let gv = u * sign;
                    let gw = r.cross(&u) * sign;
                    *g += Vector6::new(gv.x, gv.y, gv.z, gw.x, gw.y, gw.z);
                }
            }
            if ci == usize::MAX {
                data.direction_prev[k + 1] = -u;
            } else if let Some((end, arc, end_tangent)) = after {
                length += arc;
                prev = end;
                prev_obstacle = next_obstacle;
                prev_tangent = Some(end_tangent);
            }
        }
    }
    for i in 0..data.dlen_dpoint.len() {
        data.dlen_dpoint[i] = -(data.direction_prev[i] + data.direction_next[i]);
    }
    data.length = length;
}

/// Exact length rate dL/dt (m/s) of the path solved last in `data`, from the point velocities
/// (world, m/s, length `npoint`) and the obstacle twists (world (v, ω), translation first,
/// length `nobstacle`). Exact because the solved path is stationary (envelope theorem): the
/// contact points' slip along the surfaces does not change the length to first order.
///
/// # Errors
/// [`WrapError::DimensionMismatch`] for wrong slice lengths.
///
/// # Example
/// ```
/// use liegroup::SE3;
/// use nalgebra::{Vector3, Vector6};
/// use wrapping::{length_rate, solve_path, Obstacle, Surface, WirePath, WrapData, WrapSettings};
/// // a wire over a unit cylinder (axis z) from (2, 0.5, 0) to (−2, 0.5, 0): spinning the
/// // cylinder about its own axis does not change the length
/// let path = WirePath::single_span("w", vec![Obstacle::new("c", Surface::Cylinder { radius: 1.0 })])?;
/// let mut data = WrapData::new(&path);
/// let pts = [Vector3::new(2.0, 0.5, 0.0), Vector3::new(-2.0, 0.5, 0.0)];
/// solve_path(&path, &mut data, &pts, &[SE3::identity()], &WrapSettings::default())?;
/// let still = [Vector3::zeros(); 2];
/// let spin = [Vector6::new(0.0, 0.0, 0.0, 0.0, 0.0, 1.0)];
/// assert!(length_rate(&data, &still, &spin)?.abs() < 1e-12);
/// // moving the insertion along the wire's end direction lengthens it at unit rate
/// let u = -data.direction_prev[1];
/// let rate = length_rate(&data, &[Vector3::zeros(), u], &[Vector6::zeros()])?;
/// assert!((rate - 1.0).abs() < 1e-12);
/// # Ok::<(), wrapping::WrapError>(())
/// ```
pub fn length_rate(
    data: &WrapData,
    point_velocities: &[Vector3<f64>],
    obstacle_twists: &[Vector6<f64>],
) -> Result<f64, WrapError> {
    if point_velocities.len() != data.dlen_dpoint.len() {
        return Err(WrapError::DimensionMismatch {
            what: "point_velocities",
            expected: data.dlen_dpoint.len(),
            got: point_velocities.len(),
        });
    }
    if obstacle_twists.len() != data.dlen_dobstacle.len() {
        return Err(WrapError::DimensionMismatch {
            what: "obstacle_twists",
            expected: data.dlen_dobstacle.len(),
            got: obstacle_twists.len(),
        });
    }
    let mut rate = 0.0;
    for (g, v) in data.dlen_dpoint.iter().zip(point_velocities) {
        rate += g.dot(v);
    }
    for (g, xi) in data.dlen_dobstacle.iter().zip(obstacle_twists) {
        rate += g.dot(xi);
    }
    Ok(rate)
}

/// Samples the geodesic of contact `contact` (index into `data.contacts`) of the path solved
/// last: fills `out` with points (world, m) evenly spaced in arc length from its start to its
/// end (`out.len()` ≥ 2 points; nothing is written for an inactive contact). Returns false if
/// the contact is inactive or out of range.
///
/// Precondition: `world_from_obstacle` are the poses of the last [`solve_path`].
///
/// ```
/// use liegroup::SE3;
/// use nalgebra::Vector3;
/// use wrapping::{geodesic_points, solve_path, Obstacle, Surface, WirePath, WrapData, WrapSettings};
/// let path = WirePath::single_span("w", vec![Obstacle::new("s", Surface::Sphere { radius: 1.0 })])?;
/// let mut data = WrapData::new(&path);
/// let pts = [Vector3::new(2.0, 0.1, 0.0), Vector3::new(-2.0, 0.1, 0.0)];
/// let poses = [SE3::identity()];
/// solve_path(&path, &mut data, &pts, &poses, &WrapSettings::default())?;
/// let mut arc = [Vector3::zeros(); 9];
/// assert!(geodesic_points(&path, &data, 0, &poses, &WrapSettings::default(), &mut arc));
/// assert!(arc.iter().all(|p| (p.norm() - 1.0).abs() < 1e-12)); // on the sphere
/// assert!((arc[8] - data.contacts[0].end).norm() < 1e-12);
/// # Ok::<(), wrapping::WrapError>(())
/// ```
pub fn geodesic_points(
    path: &WirePath,
    data: &WrapData,
    contact: usize,
    world_from_obstacle: &[SE3],
    settings: &WrapSettings,
    out: &mut [Vector3<f64>],
) -> bool {
    let Some(c) = data.contacts.get(contact) else {
        return false;
    };
    let (Some(ob), Some(x)) = (
        path.obstacles.get(c.obstacle),
        world_from_obstacle.get(c.obstacle),
    ) else {
        return false;
    };
    if !c.active || out.len() < 2 {
        return false;
    }
    let step = settings.integrator_step * ob.surface.length_scale();
    let n = out.len() - 1;
    for (i, p) in out.iter_mut().enumerate() {
        let s = c.arc_length * i as f64 / n as f64;
        *p = x.act(
            &ob.surface
                .shoot(&c.local_start, &c.local_tangent, s, step)
                .point,
        );
    }
    true
}
