//! OpenSim's `WrapSphere::wrapLine`: a great-circle arc in the plane of the line and the
//! centre, entered only when the straight segment cuts the sphere.

use super::geometry::{V3, acos_clamped, closest_on_line, sign, unit};
use super::{Action, LineWrap, Side, SurfaceWrap};

/// Angle (sine) below which the line counts as passing through the centre.
const THROUGH_CENTRE: f64 = 1e-5;

/// The two tangent points from `p` (outside the sphere) in the plane with normal `n`
/// through the centre: `p + |p| cos a (cos a · y ∓ sin a · z)` with `y` toward the centre.
fn tangents(p: &V3, n: &V3, radius: f64) -> (V3, V3) {
    let y = unit(&(-p));
    let z = n.cross(&y);
    let dist = p.norm();
    let a = (radius / dist).asin();
    let (s, c) = a.sin_cos();
    let k = dist * c;
    (p + (y * c - z * s) * k, p + (y * c + z * s) * k)
}

/// Wraps the segment p1→p2 (sphere frame) over a sphere of `radius` restricted to `side`.
pub(crate) fn wrap(p1: &V3, p2: &V3, radius: f64, side: Side) -> LineWrap {
    if p1.norm() < radius || p2.norm() < radius {
        return LineWrap::action(Action::Inside);
    }
    // the segment must cut the sphere at two parameters in (0, 1)
    let d = p1 - p2;
    let a = d.dot(&d);
    let b = 2.0 * p2.dot(&d);
    let c = p2.dot(p2) - radius * radius;
    let disc = b * b - 4.0 * a * c;
    if disc < 0.0 {
        return LineWrap::action(Action::NoWrap);
    }
    let l1 = (-b + disc.sqrt()) / (2.0 * a);
    let l2 = (-b - disc.sqrt()) / (2.0 * a);
    let inside = |l: f64| 0.0 < l && l < 1.0;
    if !inside(l1) || !inside(l2) || l1 < l2 {
        return LineWrap::action(Action::NoWrap);
    }
    let u = unit(&d); // direction p2 → p1
    let normal = u.cross(&unit(p2));
    if normal.norm() < THROUGH_CENTRE {
        // The plane is undefined. OpenSim falls back to the previous tangent points scaled by
        // an unset factor (NaN), so its length change is NaN and this segment is never chosen:
        // the same as "wrapped, but not a candidate".
        return LineWrap::action(Action::Wrapped);
    }
    let n = unit(&normal);
    let (r1a, r1b) = tangents(p1, &n, radius);
    let (r2a, r2b) = tangents(p2, &n, radius);
    let (u1a, u1b, u2a, u2b) = (unit(&r1a), unit(&r1b), unit(&r2a), unit(&r2b));
    // unconstrained choice: the pair of tangent points closest in angle
    let (j1, j2, j3, j4) = (u1a.dot(&u2a), u1a.dot(&u2b), u1b.dot(&u2a), u1b.dot(&u2b));
    let (mut r1, mut r2) = if j1 > j2 && j1 > j3 && j1 > j4 {
        (r1a, r2a)
    } else if j2 > j3 && j2 > j4 {
        (r1a, r2b)
    } else if j3 > j4 {
        (r1b, r2a)
    } else {
        (r1b, r2b)
    };
    let mut action = Action::Wrapped;
    let mut far_side = false;
    if let Some((axis, want)) = side.axis_sign() {
        let (s1, s2) = (sign(p1[axis]), sign(p2[axis]));
        if s1 == want || s2 == want {
            // an end on the active side: mandatory if the segment cuts the sphere, a
            // candidate if the ends straddle the axis plane and the closest point of the
            // line is on the inactive side, otherwise no wrap
            let (foot, t) = closest_on_line(&V3::zeros(), p1, &u);
            let t = -t; // in metres from p1 toward p2
            if foot.norm_squared() < radius * radius && t > 0.0 && t < 1.0 {
                action = Action::Mandatory;
            } else if s1 != s2 && sign(foot[axis]) != want {
                action = Action::Wrapped;
            } else {
                return LineWrap::action(Action::NoWrap);
            }
        }
        if s1 != want || s2 != want {
            let mut axis_dir = V3::zeros();
            axis_dir[axis] = f64::from(want);
            // tangent points facing the line's "centre of mass", flipped to the active side
            let toward = unit(&(-p1 - p2));
            let (first, other1) = if u1a.dot(&toward) > u1b.dot(&toward) {
                (r1a, r1b)
            } else {
                (r1b, r1a)
            };
            let (second, other2) = if u2a.dot(&toward) > u2b.dot(&toward) {
                (r2a, r2b)
            } else {
                (r2b, r2a)
            };
            r1 = first;
            r2 = second;
            if unit(&((r1 - p1) + (r2 - p2))).dot(&axis_dir) < 0.0 {
                r1 = other1;
                r2 = other2;
            }
            if (r1 + r2).dot(&((r1 - p1) + (r2 - p2))) < 0.0 {
                far_side = true;
            }
        }
    }
    let mut angle = acos_clamped(unit(&r1).dot(&unit(&r2)));
    if far_side {
        // OpenSim's sign convention: the long way round is recorded as a negative arc
        angle = -(2.0 * std::f64::consts::PI - angle);
    }
    LineWrap {
        action,
        wrap: Some(SurfaceWrap {
            r1,
            r2,
            arc: radius * angle,
        }),
    }
}
