//! Closed-form single-obstacle wraps: a wire between two points over one sphere
//! (tangent–great-circle arc–tangent, in the plane through the centre) or one infinite
//! cylinder (tangent–helix–tangent; the cylinder is developable, so the planar circle wrap of
//! the projections gives the path, and the axial coordinate grows linearly along it).
//!
//! All inputs and outputs are in the obstacle frame (centre at the origin, cylinder axis
//! along z), lengths in m.

use std::f64::consts::PI;

use nalgebra::{Vector2, Vector3};
use serde::{Deserialize, Serialize};

use crate::surface::Surface;

/// A wire between two points over one sphere or cylinder, in the obstacle frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ClosedFormWrap {
    /// Total wire length from the first to the second point (m).
    pub length: f64,
    /// True if the wire touches the obstacle; otherwise it is the straight segment and the
    /// contact fields repeat the end points.
    pub wrapped: bool,
    /// First contact point (tangent point seen from the first point).
    pub contact_start: Vector3<f64>,
    /// Last contact point.
    pub contact_end: Vector3<f64>,
    /// Length of the geodesic on the surface between the contact points (m); 0 if not
    /// wrapped.
    pub arc_length: f64,
    /// Unit direction of the wire leaving the first point (toward the first contact).
    pub direction_start: Vector3<f64>,
    /// Unit direction of the wire arriving at the second point (from the last contact).
    pub direction_end: Vector3<f64>,
}

/// The wrap direction chosen in a plane: counter-clockwise (+1) or clockwise (−1).
fn choose_ccw(ang_ccw: f64, mid_ccw: &Vector2<f64>, hint: Option<&Vector2<f64>>) -> bool {
    match hint {
        Some(h) if h.norm_squared() > 0.0 => h.dot(mid_ccw) >= 0.0,
        _ => ang_ccw <= PI,
    }
}

/// Planar circle wrap of the points `p`, `q` (|p|, |q| > r) about a circle of radius `r` at
/// the origin. Returns (planar length, wrapped, tangent angle 1, tangent angle 2, arc angle
/// (signed: + ccw), distance from p to tangent 1).
fn circle_wrap(
    p: &Vector2<f64>,
    q: &Vector2<f64>,
    r: f64,
    hint: Option<&Vector2<f64>>,
) -> (f64, bool, f64, f64, f64, f64) {
    let (dp, dq) = (p.norm(), q.norm());
    let straight = (q - p).norm();
    // does the segment enter the disk?
    let d = q - p;
    let dd = d.norm_squared();
    let s = if dd > 0.0 {
        (-p.dot(&d) / dd).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let closest = (p + d * s).norm();
    if closest >= r {
        return (straight, false, 0.0, 0.0, 0.0, straight);
    }
    let (phi_p, phi_q) = (p.y.atan2(p.x), q.y.atan2(q.x));
    let ang_ccw = (phi_q - phi_p).rem_euclid(2.0 * PI);
    let mid = phi_p + 0.5 * ang_ccw;
    let mid_ccw = Vector2::new(mid.cos(), mid.sin());
    // tangent lengths and tangent angles acos(R/d), written with atan2 so that both stay
    // consistent (and well conditioned) for points on or near the surface
    let (tp, tq) = (
        ((dp - r) * (dp + r)).max(0.0).sqrt(),
        ((dq - r) * (dq + r)).max(0.0).sqrt(),
    );
    let (ap, aq) = (tp.atan2(r), tq.atan2(r));
    if choose_ccw(ang_ccw, &mid_ccw, hint) {
        let arc = (ang_ccw - ap - aq).max(0.0);
        (
            tp + tq + r * arc,
            true,
            phi_p + ap,
            phi_p + ap + arc,
            arc,
            tp,
        )
    } else {
        let arc = (2.0 * PI - ang_ccw - ap - aq).max(0.0);
        (
            tp + tq + r * arc,
            true,
            phi_p - ap,
            phi_p - ap - arc,
            -arc,
            tp,
        )
    }
}

/// The unwrapped wire: the straight segment p → q.
pub(crate) fn straight(p: &Vector3<f64>, q: &Vector3<f64>) -> ClosedFormWrap {
    let d = q - p;
    let l = d.norm();
    let u = if l > 0.0 { d / l } else { Vector3::zeros() };
    ClosedFormWrap {
        length: l,
        wrapped: false,
        contact_start: *q,
        contact_end: *p,
        arc_length: 0.0,
        direction_start: u,
        direction_end: u,
    }
}

/// Shortest wire from `p` to `q` over a sphere of `radius` centred at the origin
/// (sphere frame). The wire wraps only if the straight segment enters the sphere; it then
/// runs in the plane through the centre, `p` and `q`: L = √(p²−R²) + √(q²−R²) + R·(θ − acos(R/p)
/// − acos(R/q)), θ = ∠pOq.
///
/// `side`: optional direction (sphere frame) selecting which way around the centre the wire
/// goes when it wraps (the arc whose midpoint is on the side of `side`, as MuJoCo's side
/// site); `None` takes the shorter way. If `p`, `q` and the centre are collinear with the
/// centre between them, the plane is the one containing `side` (or an arbitrary one: every
/// plane gives the same length).
///
/// Precondition: |p| > R and |q| > R (checked by [`crate::solve_path`]; here a point inside is
/// treated as on the surface).
///
/// ```
/// use nalgebra::Vector3;
/// use wrapping::wrap_sphere;
/// // unit sphere, points at distance 2 on opposite sides: two tangents √3 and a half circle
/// // minus the two tangent angles acos(1/2) = π/3: L = 2√3 + (π − 2π/3)
/// let w = wrap_sphere(&Vector3::new(2.0, 0.0, 0.0), &Vector3::new(-2.0, 0.0, 0.0), 1.0,
///                     Some(&Vector3::new(0.0, 1.0, 0.0)));
/// let expected = 2.0 * 3f64.sqrt() + std::f64::consts::PI / 3.0;
/// assert!((w.length - expected).abs() < 1e-14);
/// assert!(w.contact_start.y > 0.0); // went over +y, as asked
/// ```
pub fn wrap_sphere(
    p: &Vector3<f64>,
    q: &Vector3<f64>,
    radius: f64,
    side: Option<&Vector3<f64>>,
) -> ClosedFormWrap {
    let (np, nq) = (p.norm().max(radius), q.norm().max(radius));
    // plane basis: e1 along p, e2 ⟂ e1 toward q (or toward the side hint if collinear)
    let e1 = p / np;
    let mut n = p.cross(q);
    if n.norm() <= 1e-12 * np * nq {
        if p.dot(q) > 0.0 {
            return straight(p, q);
        }
        n = side
            .map(|h| e1.cross(h))
            .filter(|v| v.norm() > 1e-12)
            .unwrap_or_else(|| {
                let a = if e1.x.abs() < 0.9 {
                    Vector3::x()
                } else {
                    Vector3::y()
                };
                e1.cross(&a)
            });
    }
    let n = n.normalize();
    let e2 = n.cross(&e1);
    let p2 = Vector2::new(np, 0.0);
    let q2 = Vector2::new(q.dot(&e1), q.dot(&e2)) * (nq / q.norm().max(f64::MIN_POSITIVE));
    let h2 = side.map(|h| Vector2::new(h.dot(&e1), h.dot(&e2)));
    let (length, wrapped, a1, a2, arc, _) = circle_wrap(&p2, &q2, radius, h2.as_ref());
    if !wrapped {
        return straight(p, q);
    }
    let at = |a: f64| (e1 * a.cos() + e2 * a.sin()) * radius;
    let sign = arc.signum();
    let tangent = |a: f64| (e2 * a.cos() - e1 * a.sin()) * sign;
    let (t1, t2) = (at(a1), at(a2));
    ClosedFormWrap {
        length,
        wrapped: true,
        contact_start: t1,
        contact_end: t2,
        arc_length: radius * arc.abs(),
        direction_start: unit_or(&(t1 - p), &tangent(a1), 1e-6 * radius),
        direction_end: unit_or(&(q - t2), &tangent(a2), 1e-6 * radius),
    }
}

/// `v` normalised, or `fallback` if `v` is shorter than `eps` (a point on or within rounding
/// of the surface, where the tangent length √(2Rδ) amplifies rounding; the fallback, the
/// geodesic tangent at the same contact point, is the same direction in exact arithmetic).
fn unit_or(v: &Vector3<f64>, fallback: &Vector3<f64>, eps: f64) -> Vector3<f64> {
    let n = v.norm();
    if n > eps { v / n } else { *fallback }
}

/// Shortest wire from `p` to `q` over an infinite cylinder of `radius` with axis along z
/// (cylinder frame). The projections onto the xy plane give a planar circle wrap of length
/// L_xy; the cylinder is developable, so the wire has one slope and L = √(L_xy² + Δz²); the
/// contact part is a helix.
///
/// `side`: optional direction (cylinder frame; its z part is ignored) choosing which way
/// around the axis the wire goes when it wraps; `None` takes the shorter way.
///
/// Precondition: both points at a distance > R from the axis.
///
/// ```
/// use nalgebra::Vector3;
/// use wrapping::wrap_cylinder;
/// // OpenSim testWrapCylinder "Perpendicular 1": r = 1, (2, 0.9, 0) → (−2, 1, 0);
/// // OpenSim reports the helix (arc) length 0.0505974872969326
/// let w = wrap_cylinder(&Vector3::new(2.0, 0.9, 0.0), &Vector3::new(-2.0, 1.0, 0.0), 1.0, None);
/// assert!((w.arc_length - 0.0505974872969326).abs() < 1e-12);
/// ```
pub fn wrap_cylinder(
    p: &Vector3<f64>,
    q: &Vector3<f64>,
    radius: f64,
    side: Option<&Vector3<f64>>,
) -> ClosedFormWrap {
    let (p2, q2) = (Vector2::new(p.x, p.y), Vector2::new(q.x, q.y));
    let h2 = side.map(|h| Vector2::new(h.x, h.y));
    let (lxy, wrapped, a1, a2, arc, d1) = circle_wrap(&p2, &q2, radius, h2.as_ref());
    if !wrapped || lxy <= 0.0 {
        return straight(p, q);
    }
    let dz = q.z - p.z;
    let z1 = p.z + dz * d1 / lxy;
    let z2 = p.z + dz * (d1 + radius * arc.abs()) / lxy;
    let t1 = Vector3::new(radius * a1.cos(), radius * a1.sin(), z1);
    let t2 = Vector3::new(radius * a2.cos(), radius * a2.sin(), z2);
    let arc_length = (radius * arc).hypot(z2 - z1);
    let sign = arc.signum();
    let slope = dz / lxy;
    let tangent = |a: f64| {
        Vector3::new(-a.sin() * sign, a.cos() * sign, slope) / (1.0 + slope * slope).sqrt()
    };
    ClosedFormWrap {
        length: lxy.hypot(dz),
        wrapped: true,
        contact_start: t1,
        contact_end: t2,
        arc_length,
        direction_start: unit_or(&(t1 - p), &tangent(a1), 1e-6 * radius),
        direction_end: unit_or(&(q - t2), &tangent(a2), 1e-6 * radius),
    }
}

/// Shortest wire from `p` to `q` over a capsule of `radius` whose cylindrical part spans
/// z ∈ [−`half_height`, `half_height`] (capsule frame), where a closed form exists: the
/// straight line if it does not enter the capsule (parry ray cast), the cylinder wrap
/// ([`wrap_cylinder`]) if its helix lies on the cylindrical part, or the sphere wrap
/// ([`wrap_sphere`]) about a cap centre if its arc lies on that hemisphere. In each case the
/// tangents lie in a supporting plane of the convex capsule, so they stay outside it.
/// `None` if the wrap crosses a seam circle z = ±`half_height` ([`crate::solve_path`] then
/// runs the solver on the composed geodesic).
///
/// `side` as in [`wrap_cylinder`] and [`wrap_sphere`]. Precondition: both points outside.
///
/// ```
/// use nalgebra::Vector3;
/// use wrapping::{wrap_capsule, wrap_sphere};
/// // over the top cap of a capsule (radius 1, half-height 2): the sphere wrap about (0, 0, 2)
/// let (p, q) = (Vector3::new(2.0, 0.0, 3.0), Vector3::new(-2.0, 0.0, 3.0));
/// let w = wrap_capsule(&p, &q, 1.0, 2.0, None).unwrap();
/// let c = Vector3::new(0.0, 0.0, 2.0);
/// let s = wrap_sphere(&(p - c), &(q - c), 1.0, None);
/// assert!((w.length - s.length).abs() < 1e-15 && w.wrapped);
/// ```
pub fn wrap_capsule(
    p: &Vector3<f64>,
    q: &Vector3<f64>,
    radius: f64,
    half_height: f64,
    side: Option<&Vector3<f64>>,
) -> Option<ClosedFormWrap> {
    let surface = Surface::Capsule {
        radius,
        half_height,
    };
    if surface.segment_entry(p, q).is_none() {
        return Some(straight(p, q));
    }
    let w = wrap_cylinder(p, q, radius, side);
    let on_lateral = |z: f64| z.abs() <= half_height;
    if w.wrapped && on_lateral(w.contact_start.z) && on_lateral(w.contact_end.z) {
        return Some(w);
    }
    for cap in [1.0, -1.0] {
        let c = Vector3::new(0.0, 0.0, cap * half_height);
        let s = wrap_sphere(&(p - c), &(q - c), radius, side);
        if !s.wrapped {
            continue;
        }
        // the arc lies on the hemisphere iff its ends and its midpoint do
        let half = 0.5 * s.arc_length / radius;
        let mid = s.contact_start * half.cos() + s.direction_start * (radius * half.sin());
        let tol = -1e-12 * radius;
        if [s.contact_start, s.contact_end, mid]
            .iter()
            .all(|x| cap * x.z >= tol)
        {
            return Some(ClosedFormWrap {
                contact_start: s.contact_start + c,
                contact_end: s.contact_end + c,
                ..s
            });
        }
    }
    None
}
