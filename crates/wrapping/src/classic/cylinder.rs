//! OpenSim's `WrapCylinder::wrapLine` and `_make_spiral_path`: planar tangent points slid
//! along the generators onto the plane through both ends and an "apex" on the surface, then a
//! helix between them (not the geodesic when the ends differ in height: the slide is a
//! heuristic), refined by OpenSim's tangency iteration when the path has several wraps.

use super::geometry::{
    V3, closest_between_lines, closest_on_line, rotate_z, segment_plane, sign, unit, unit_or_zero,
};
use super::{Action, LineWrap, Side, SurfaceWrap};
use std::f64::consts::PI;

/// Surface sampling step of OpenSim's spiral (m): the tangency check looks at the first and
/// last sample, so the result depends on it.
const SPIRAL_STEP: f64 = 0.002;
/// Tangency tolerance of the spiral refinement (0.1°).
const TANGENCY: f64 = 0.1 * PI / 180.0;
/// Refinement limit.
const MAX_REFINEMENTS: usize = 100;

const AXIS: V3 = V3::new(0.0, 0.0, 1.0);
const AXIS_POINT: V3 = V3::new(0.0, 0.0, -1.0);

/// The two tangent points of the planar problem from `p`: on the circle at the height of
/// `p`, `foot + r sinθ v ± r cosθ (z × v)` with `v` the radial unit vector of `p`.
fn tangents(p: &V3, foot: &V3, radius: f64) -> (V3, V3, f64) {
    let (v, dist) = unit_or_zero(&(p - foot));
    let along = radius * (radius / dist);
    let centre = foot + v * along;
    let across = (radius * radius - along * along).sqrt();
    let w = AXIS.cross(&v);
    (centre + w * across, centre - w * across, dist)
}

fn angle_between(a: &V3, b: &V3) -> f64 {
    // NaN (never chosen) when rounding pushes the cosine past ±1, as in OpenSim
    (a.dot(b) / (a.norm() * b.norm())).acos()
}

/// Wraps p1→p2 (cylinder frame, axis z, centred) over a cylinder of `radius` and `length`
/// restricted to `side`. `single` is OpenSim's `singleWrap` (the path has one PathWrap): the
/// tangency refinement is then skipped (OpenSim 4.x without a visualizer).
pub(crate) fn wrap(
    p1: &V3,
    p2: &V3,
    radius: f64,
    length: f64,
    side: Side,
    single: bool,
) -> LineWrap {
    let r2_ = radius * radius;
    let radial_sq = |p: &V3| p.x * p.x + p.y * p.y;
    if radial_sq(p1) < r2_ || radial_sq(p2) < r2_ {
        return LineWrap::action(Action::Inside);
    }
    // closest approach of the segment to the cylinder's axis segment
    let half = 0.5 * length;
    let approach =
        closest_between_lines(p1, p2, &V3::new(0.0, 0.0, -half), &V3::new(0.0, 0.0, half));
    let cuts =
        approach.is_some_and(|(a, t, b, _)| (a - b).norm_squared() < r2_ && t > 0.0 && t < 1.0);
    let constrained = side.axis_sign();
    if constrained.is_none() && !cuts {
        return LineWrap::action(Action::NoWrap);
    }
    let mut action = if constrained.is_none() {
        Action::Mandatory
    } else {
        Action::Wrapped
    };
    let p11 = closest_on_line(p1, &AXIS_POINT, &AXIS).0;
    let p22 = closest_on_line(p2, &AXIS_POINT, &AXIS).0;
    let (r1a, r1b, d1) = tangents(p1, &p11, radius);
    let (r2a, r2b, d2) = tangents(p2, &p22, radius);

    let mut far_side = false;
    let mut long_wrap = false;
    let (mut r1, mut r2);
    if let Some((axis, want)) = constrained {
        let (s1, s2) = (sign(p1[axis]), sign(p2[axis]));
        if s1 == want || s2 == want {
            if cuts {
                action = Action::Mandatory;
            } else {
                // the line's point nearest the axis (p1 when the line is parallel to it)
                let near = approach.map_or(*p1, |(a, ..)| a);
                if s1 != s2 && sign(near[axis]) != want {
                    action = Action::Wrapped;
                } else {
                    return LineWrap::action(Action::NoWrap);
                }
            }
        }
        let alpha = angle_between(&(r1a - p11), &(r2b - p22));
        let beta = angle_between(&(r1b - p11), &(r2a - p22));
        let on = |p: &V3| sign(p[axis]) == want;
        // (r1, r2, far side) for the pairing a–b and b–a
        let ab = (r1a, r2b, alpha > beta);
        let ba = (
            r1b,
            r2a,
            alpha.partial_cmp(&beta) != Some(std::cmp::Ordering::Greater),
        );
        let pick = match (on(&r1a), on(&r1b)) {
            (true, true) => {
                if on(&r2a) {
                    ba
                } else {
                    ab
                }
            }
            (true, false) => ab,
            (false, true) => ba,
            (false, false) => {
                if on(&r2a) {
                    ba
                } else if on(&r2b) {
                    ab
                } else if alpha > beta {
                    (r1a, r2b, true)
                } else {
                    (r1b, r2a, true)
                }
            }
        };
        (r1, r2, far_side) = pick;
        let musc = (r1 - p1) + (r2 - p2);
        let out = (r1 - p11) + (r2 - p22);
        long_wrap = out.dot(&musc) < 0.0;
    } else {
        let (u1a, u1b) = (unit(&(r1a - p11)), unit(&(r1b - p11)));
        let (u2a, u2b) = (unit(&(r2a - p22)), unit(&(r2b - p22)));
        let (j1, j2, j3, j4) = (u1a.dot(&u2a), u1a.dot(&u2b), u1b.dot(&u2a), u1b.dot(&u2b));
        (r1, r2) = if j1 > j2 && j1 > j3 && j1 > j4 {
            (r1a, r2a)
        } else if j2 > j3 && j2 > j4 {
            (r1a, r2b)
        } else if j3 > j4 {
            (r1b, r2a)
        } else {
            (r1b, r2b)
        };
    }

    // apex: the surface point under the line, on the axis-normal through the point of the
    // line that divides it in the ratio of the ends' radial distances
    let mid = p1 + (p2 - p1) * (d1 / (d1 + d2));
    let axis_pt = closest_on_line(&mid, &AXIS_POINT, &AXIS).0;
    let normal = unit(&unit(&(p1 - axis_pt)).cross(&unit(&(p2 - axis_pt))));
    if normal != V3::zeros() {
        let vert = unit(&AXIS.cross(&normal));
        let apex1 = axis_pt + vert * radius;
        let apex2 = axis_pt - vert * radius;
        let nearer1 = (mid - apex1).norm_squared() < (mid - apex2).norm_squared();
        let apex = if nearer1 != far_side { apex1 } else { apex2 };
        // slide r1 and r2 along their generators onto the plane (p1, p2, apex), if the
        // intersection lies on the near side of the other end's height
        let plane = unit(&(p1 - apex)).cross(&unit(&(p2 - apex)));
        let (plane, norm) = unit_or_zero(&plane);
        if norm >= f64::EPSILON {
            let d = -p1.dot(&plane);
            if let Some(r1p) = segment_plane(&(r1 - AXIS * 10.0), &(r1 + AXIS * 10.0), &plane, d) {
                let foot = closest_on_line(&r1p, &p11, &p22).0;
                if (foot - p22).norm_squared() < (p11 - p22).norm_squared() {
                    r1 = r1p;
                }
            }
            if let Some(r2p) = segment_plane(&(r2 - AXIS * 10.0), &(r2 + AXIS * 10.0), &plane, d) {
                let foot = closest_on_line(&r2p, &p11, &p22).0;
                if (foot - p11).norm_squared() < (p22 - p11).norm_squared() {
                    r2 = r2p;
                }
            }
        }
    }
    let out_of_length = |p: &V3| p.z < -half || p.z > half;
    if out_of_length(&r1) && out_of_length(&r2) {
        return LineWrap::action(Action::NoWrap);
    }
    let arc = spiral(p1, p2, &mut r1, &mut r2, radius, long_wrap, single);
    LineWrap {
        action,
        wrap: Some(SurfaceWrap { r1, r2, arc }),
    }
}

/// The helix from r1 to r2 (length √((rθ)² + Δz²)); unless `single`, OpenSim's refinement:
/// while the first or last 2 mm sample of the helix is more than 0.1° off tangency with the
/// straight segment, move the tangent point 1.5× toward the intersection of the straight line
/// with the generator, and start again (at most 100 times).
fn spiral(
    p1: &V3,
    p2: &V3,
    r1: &mut V3,
    r2: &mut V3,
    radius: f64,
    long: bool,
    single: bool,
) -> f64 {
    let sense = if long { -1.0 } else { 1.0 };
    let mut refinements = 0;
    loop {
        let axial = r2.z - r1.z;
        let (u, v) = (V3::new(r1.x, r1.y, 0.0), V3::new(r2.x, r2.y, 0.0));
        let mut theta = u.cross(&v).z.atan2(u.dot(&v));
        if long {
            theta = 2.0 * PI - theta;
        }
        let length = (radius * theta).hypot(axial);
        if single {
            return length;
        }
        let samples = ((length / SPIRAL_STEP) as usize).max(1);
        if samples < 2 || refinements >= MAX_REFINEMENTS {
            return length;
        }
        let t = 1.0 / samples as f64;
        let at = |r1: &V3, t: f64| rotate_z(r1, sense * t * theta) + AXIS * (t * axial);
        let first = at(r1, t);
        let moved1 = refine(p1, r1, &first);
        // OpenSim samples the end of the helix after moving r1
        let last = at(r1, 1.0 - t);
        let moved2 = refine(p2, r2, &last);
        if !(moved1 || moved2) {
            return length;
        }
        refinements += 1;
    }
}

/// OpenSim's `_adjust_tangent_point`: compares the angles of p→r and r→w with the axis.
fn refine(p: &V3, r: &mut V3, w: &V3) -> bool {
    let alpha = unit(&(*r - p)).dot(&AXIS).acos();
    let omega = unit(&(w - *r)).dot(&AXIS).acos();
    if (alpha - omega).abs() <= TANGENCY || (alpha - omega).is_nan() {
        return false;
    }
    let pa = closest_on_line(p, r, &AXIS).0;
    let wa = closest_on_line(w, r, &AXIS).0;
    match closest_between_lines(p, w, &pa, &wa) {
        Some((_, _, on_generator, _)) => {
            *r += (on_generator - *r) * 1.5;
            true
        }
        // p, w and the generator parallel: OpenSim reads an unset point here; we stop
        None => false,
    }
}
