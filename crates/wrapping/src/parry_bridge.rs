//! The one bridge to parry3d-f64 (0.31: glam `DVec3` vectors and `DPose3` poses, not
//! nalgebra): vector conversion, the parry shape of each obstacle that parry has (sphere →
//! `Ball`, capsule → `Capsule`, capped cylinder → `Cylinder`; the infinite cylinder → a
//! `Cylinder` long enough for the query), and the three queries the solver asks of them:
//! signed distance of a point to the solid, does a segment enter it, and the segment's
//! closest approach to the shape's core (its centre or axis segment), the tracking point.
//!
//! All points are in the obstacle frame (axis local z). parry's cylinder axis is its y, so
//! the cylinder sits in a pose rotating parry y onto local z.

use nalgebra::Vector3;
use parry3d_f64::math::{Pose, Rotation, Vector as PVec};
use parry3d_f64::query::details::closest_points_segment_segment_with_locations_nD;
use parry3d_f64::query::{PointQuery, Ray, RayCast};
use parry3d_f64::shape::{Ball, Capsule, Cylinder, Segment};

use crate::surface::Surface;

/// nalgebra → glam.
#[inline]
pub(crate) fn to_parry(v: &Vector3<f64>) -> PVec {
    PVec::new(v.x, v.y, v.z)
}

/// glam → nalgebra.
#[inline]
pub(crate) fn from_parry(v: PVec) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}

/// A parry solid for one obstacle, with its core (centre point or axis segment, obstacle
/// frame) for the closest-approach query.
enum Solid {
    Ball(Ball),
    Capsule(Capsule),
    /// Cylinder in parry's frame (axis y) and the pose taking it to the obstacle frame.
    Cylinder(Cylinder, Pose),
}

/// The parry solid of `surface`, or `None` for the ellipsoid and torus (parry has neither).
/// The infinite cylinder becomes a finite one reaching `reach` beyond local z = 0 (m).
fn solid(surface: &Surface, reach: f64) -> Option<Solid> {
    // rotation +90° about x: parry's y axis onto local z
    let y_to_z = || {
        Pose::from_parts(
            PVec::ZERO,
            Rotation::from_rotation_x(std::f64::consts::FRAC_PI_2),
        )
    };
    match *surface {
        Surface::Sphere { radius } => Some(Solid::Ball(Ball::new(radius))),
        Surface::Capsule {
            radius,
            half_height,
        } => Some(Solid::Capsule(Capsule::new_z(half_height, radius))),
        Surface::CappedCylinder {
            radius,
            half_height,
        } => Some(Solid::Cylinder(
            Cylinder::new(half_height, radius),
            y_to_z(),
        )),
        Surface::Cylinder { radius } => {
            Some(Solid::Cylinder(Cylinder::new(reach, radius), y_to_z()))
        }
        Surface::Ellipsoid { .. } | Surface::Torus { .. } => None,
    }
}

/// Half-length of a finite stand-in for the infinite cylinder that contains every point of
/// interest with margin: the radial depth of any point is ≤ radius, the cap depth ≥ 2·radius.
fn reach(surface: &Surface, zmax: f64) -> f64 {
    zmax.abs() + 2.0 * surface.step_scale()
}

/// Signed distance (m) from `x` (obstacle frame) to the boundary of the obstacle's solid,
/// negative inside; `None` where parry has no shape.
pub(crate) fn signed_distance(surface: &Surface, x: &Vector3<f64>) -> Option<f64> {
    let p = to_parry(x);
    let proj = match solid(surface, reach(surface, x.z))? {
        Solid::Ball(s) => s.project_local_point(p, false),
        Solid::Capsule(s) => s.project_local_point(p, false),
        Solid::Cylinder(s, pose) => s.project_point(&pose, p, false),
    };
    let d = (from_parry(proj.point) - x).norm();
    Some(if proj.is_inside { -d } else { d })
}

/// Whether the segment a → b (obstacle frame) enters the obstacle's solid (parry ray cast
/// with time of impact ≤ 1; a segment starting inside counts), and if so its point closest
/// to the shape's core: the centre of the ball, the axis segment of the capsule or cylinder.
/// `None` where parry has no shape; `Some(None)` if the segment stays outside.
pub(crate) fn segment_entry(
    surface: &Surface,
    a: &Vector3<f64>,
    b: &Vector3<f64>,
) -> Option<Option<Vector3<f64>>> {
    let sol = solid(surface, reach(surface, a.z.abs().max(b.z.abs())))?;
    let ray = Ray::new(to_parry(a), to_parry(&(b - a)));
    let (enters, core) = match &sol {
        Solid::Ball(s) => (s.intersects_local_ray(&ray, 1.0), (PVec::ZERO, PVec::ZERO)),
        Solid::Capsule(s) => (
            s.intersects_local_ray(&ray, 1.0),
            (s.segment.a, s.segment.b),
        ),
        Solid::Cylinder(s, pose) => (
            s.intersects_ray(pose, &ray, 1.0),
            (
                PVec::new(0.0, 0.0, -s.half_height),
                PVec::new(0.0, 0.0, s.half_height),
            ),
        ),
    };
    if !enters {
        return Some(None);
    }
    let wire = Segment::new(to_parry(a), to_parry(b));
    let point = if core.0 == core.1 {
        wire.project_local_point(core.0, true).point
    } else {
        let (loc, _) = closest_points_segment_segment_with_locations_nD(
            (&wire.a, &wire.b),
            (&core.0, &core.1),
        );
        wire.point_at(&loc)
    };
    Some(Some(from_parry(point)))
}
