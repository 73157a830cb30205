//! OpenSim's `WrapEllipsoid::wrapLine`: a wrapping plane through both ends and a surface
//! point `c1` (chosen by the hybrid, midpoint or axial method), tangent points found in that
//! plane by OpenSim's damped Gauss–Newton iteration (stopped at a squared residual of 1e-8,
//! so only roughly tangent), and the arc as a polyline of ≤ 499 chords of about 1 mm on the
//! plane section. It is not a geodesic. All work is in OpenSim's normalised coordinates
//! (scaled by 3 / (a + b + c)).

use super::geometry::{V3, acos_clamped, sign, unit};
use super::{Action, ClassicMethod, LineWrap, Side, SurfaceWrap};
use nalgebra::{Matrix4, Vector4};
use std::f64::consts::PI;

/// `|p|² − 1` tolerance for "inside" and "on the surface".
const SURFACE_TOL: f64 = 1e-4;
/// Stop value of the tangent-point iteration (sum of squared residuals).
const TANGENT_TINY: f64 = 1e-8;
/// Hybrid method: below this |cos| between the line and its most parallel axis, the fan
/// alone decides c1; above `MU_BLEND_MAX`, the axis-plane ("Frans") point alone.
const MU_BLEND_MIN: f64 = 0.7073;
const MU_BLEND_MAX: f64 = 0.9;
/// Fan samples along the chord.
const FAN_SAMPLES: usize = 300;
/// Fade-out of the axis-plane point near the chord ends.
const SV_BOUNDARY_BLEND: f64 = 0.3;
/// Chord length of the surface polyline (m) and its largest segment count.
const SEGMENT: f64 = 0.001;
const MAX_SEGMENTS: usize = 499;
/// "Near a coordinate plane" tolerance of the closest-point routine.
const ROUNDOFF: f64 = 2e-13;

/// Wraps p1→p2 (ellipsoid frame) over the ellipsoid `semi` restricted to `side`.
pub(crate) fn wrap(p1m: &V3, p2m: &V3, semi: &V3, side: Side, method: ClassicMethod) -> LineWrap {
    let factor = 3.0 / (semi.x + semi.y + semi.z);
    let p1 = p1m * factor;
    let p2 = p2m * factor;
    let a = semi * factor;
    let level = |p: &V3| p.component_div(&a).norm_squared() - 1.0;
    let (p1e, p2e) = (level(&p1), level(&p2));
    if p1e < -SURFACE_TOL || p2e < -SURFACE_TOL {
        return LineWrap::action(Action::Inside);
    }
    let p1p2 = p1 - p2;
    if (unit(&p1).dot(&unit(&p2)) - 1.0).abs() < SURFACE_TOL {
        // both ends in the same direction from the centre
        return LineWrap::action(Action::NoWrap);
    }
    let f1 = p1p2.component_div(&a);
    let f2 = p2.component_div(&a);
    let (aa, bb, cc) = (f1.dot(&f1), 2.0 * f1.dot(&f2), f2.dot(&f2) - 1.0);
    let disc = bb * bb - 4.0 * aa * cc;
    if disc < 0.0 {
        return LineWrap::action(Action::NoWrap);
    }
    let l1 = (-bb + disc.sqrt()) / (2.0 * aa);
    let l2 = (-bb - disc.sqrt()) / (2.0 * aa);
    if !(0.0 < l1 && l1 < 1.0 && 0.0 < l2 && l2 < 1.0) {
        return LineWrap::action(Action::NoWrap);
    }
    // entry and exit of the chord
    let e1 = p2 + p1p2 * l1;
    let e2 = p2 + p1p2 * l2;
    let chord = e2 - e1;

    // ---- wrapping plane: the surface point c1 ----
    let mut mu = unit(&p1p2).abs();
    let best = if mu[1] > mu[0] { 1 } else { 0 };
    let best = if mu[2] > mu[best] { 2 } else { best };
    let t_best = -e1[best] / chord[best];
    let mut c1 = V3::zeros();
    let mut fan_weight = f64::NEG_INFINITY;
    let hybrid = method == ClassicMethod::Hybrid;
    if method == ClassicMethod::Midpoint {
        c1 = closest_point(&a, &(e1 + (e2 - e1) * 0.5), None);
    } else {
        if hybrid && mu[best] > MU_BLEND_MIN {
            // fade the axis-plane point out when it nears the chord's ends
            let s = if !(0.0..=1.0).contains(&t_best) {
                0.0
            } else if t_best < SV_BOUNDARY_BLEND {
                t_best / SV_BOUNDARY_BLEND
            } else if t_best > 1.0 - SV_BOUNDARY_BLEND {
                (1.0 - t_best) / SV_BOUNDARY_BLEND
            } else {
                1.0
            };
            if s < 1.0 {
                mu[best] = MU_BLEND_MIN + s * (mu[best] - MU_BLEND_MIN);
            }
        }
        if method == ClassicMethod::Axial || mu[best] > MU_BLEND_MIN {
            // the chord's crossing of the plane normal to the most parallel axis
            c1 = closest_point(&a, &(e1 + chord * t_best), Some(best));
        }
        if hybrid && mu[best] < MU_BLEND_MAX {
            // the fan: mean direction from chord samples to their closest surface points
            let mid = e1 + chord * 0.5;
            let mut blades = V3::zeros();
            for i in 1..FAN_SAMPLES - 1 {
                let s = e1 + chord * (i as f64 / FAN_SAMPLES as f64);
                blades += unit(&(closest_point(&a, &s, None) - s));
            }
            let fan_point = mid + unit(&blades);
            if mu[best] <= MU_BLEND_MIN {
                c1 = closest_point(&a, &fan_point, None);
                fan_weight = 1.0;
            } else {
                let tt = (mu[best] - MU_BLEND_MIN) / (MU_BLEND_MAX - MU_BLEND_MIN);
                let fan_c1 = closest_point(&a, &fan_point, None);
                let blend = c1 * tt + fan_c1 * (1.0 - tt);
                c1 = closest_point(&a, &blend, None);
                fan_weight = 1.0 - tt;
            }
        }
    }
    let start_at_c1 = method != ClassicMethod::Axial || (t_best > 0.0 && t_best < 1.0);
    let (mut r1, mut r2) = if start_at_c1 { (c1, c1) } else { (e1, e2) };
    if let Some((axis, want)) = side.axis_sign()
        && sign(c1[axis]) != want
    {
        // mirror c1 to the active half; with the fan, pull it back toward the axis plane
        let original = c1;
        c1[axis] = -c1[axis];
        r1 = c1;
        r2 = c1;
        // (OpenSim's fallback weight for the axis-plane-only case never applies: its test
        // compares −∞ with −∞ by subtraction)
        if fan_weight > 0.0 {
            let w = fan_weight.min(1.0);
            let bisection = 0.5 * (original[axis] + c1[axis]);
            c1[axis] += w * (bisection - c1[axis]);
            c1 = closest_point(&a, &c1, None);
        }
    }
    let vs = unit(&p1p2.cross(&(p1 - c1)));
    let vs4 = -vs.dot(&c1);
    tangent_point(p1e, &mut r1, &p1, &a, &vs, vs4);
    tangent_point(p2e, &mut r2, &p2, &a, &vs, vs4);
    let mut arc = plane_arc(&r1, &r2, &a, &vs, vs4, false, factor);
    if side.axis_sign().is_some() && arc.points > 2 {
        // wrong-way wrap: the first or last chord doubles back on the straight segment
        let back1 = unit(&(p1 - r1)).dot(&unit(&(arc.first - r1))) > 0.0;
        let back2 = unit(&(p2 - r2)).dot(&unit(&(arc.last - r2))) > 0.0;
        if back1 || back2 {
            arc = plane_arc(&r1, &r2, &a, &vs, vs4, true, factor);
        }
    }
    LineWrap {
        action: Action::Mandatory,
        wrap: Some(SurfaceWrap {
            r1: r1 / factor,
            r2: r2 / factor,
            arc: arc.length / factor,
        }),
    }
}

/// The polyline over the plane section between r1 and r2.
struct PlaneArc {
    /// Length (normalised units).
    length: f64,
    /// Number of polyline points including r1 and r2.
    points: usize,
    /// First and last interior points (r2 and r1 when there are none).
    first: V3,
    last: V3,
}

/// OpenSim's `CalcDistanceOnEllipsoid`: rays from the point `a0` where the plane meets the
/// coordinate axis most normal to it, rotated in the plane from r1 toward r2 in equal angle
/// steps (the long way when `far`), intersected with the surface.
fn plane_arc(r1: &V3, r2: &V3, a: &V3, vs: &V3, vs4: f64, far: bool, factor: f64) -> PlaneArc {
    let chord = (r1 - r2).norm() / factor;
    if chord < SEGMENT {
        return PlaneArc {
            length: chord * factor,
            points: 2,
            first: *r2,
            last: *r1,
        };
    }
    let segments = ((chord / SEGMENT) as usize).min(MAX_SEGMENTS);
    let imax = if vs[1].abs() > vs[0].abs() { 1 } else { 0 };
    let imax = if vs[2].abs() > vs[imax].abs() {
        2
    } else {
        imax
    };
    let mut a0 = V3::zeros();
    a0[imax] = -vs4 / vs[imax];
    let ar1 = unit(&(r1 - a0));
    let ar2 = unit(&(r2 - a0));
    let phi0 = acos_clamped(ar1.dot(&ar2));
    let dphi = if far { -(2.0 * PI - phi0) } else { phi0 } / segments as f64;
    let z = unit(&ar1.cross(&ar2));
    let y = z.cross(&ar1);
    let f2 = a0.component_div(a);
    let mut length = 0.0;
    let mut prev = *r1;
    let (mut first, mut last) = (*r2, *r1);
    for i in 0..segments.saturating_sub(1) {
        let phi = (i + 1) as f64 * dphi;
        let ray = ar1 * phi.cos() + y * phi.sin();
        let f1 = ray.component_div(a);
        let (aa, bb, cc) = (f1.dot(&f1), 2.0 * f1.dot(&f2), f2.dot(&f2) - 1.0);
        // a0 outside the section (OpenSim: NaN) is clamped to the tangent ray
        let mu = (-bb + (bb * bb - 4.0 * aa * cc).max(0.0).sqrt()) / (2.0 * aa);
        let s = a0 + ray * mu;
        if i == 0 {
            first = s;
        }
        last = s;
        length += (s - prev).norm();
        prev = s;
    }
    length += (r2 - prev).norm();
    PlaneArc {
        length,
        points: segments + 1,
        first,
        last,
    }
}

/// OpenSim's `calcTangentPoint`: moves `r` (starting on the surface) to the point of the
/// plane (vs, vs4) on the surface whose tangent plane contains `p`, by a damped Gauss–Newton
/// iteration on four residuals (plane, surface, tangent-plane offset at r and at p) with
/// OpenSim's damping schedule, step scaling 1/16 and line search.
fn tangent_point(pe: f64, r: &mut V3, p: &V3, a: &V3, vs: &V3, vs4: f64) {
    if pe.abs() < SURFACE_TOL {
        *r = *p;
        return;
    }
    let a2 = a.component_mul(a);
    let residuals = |r: &V3, d: f64| {
        let n = (r * 2.0).component_div(&a2);
        Vector4::new(
            vs.dot(r) + vs4,
            r.component_div(a).norm_squared() - 1.0,
            n.dot(r) + d,
            n.dot(p) + d,
        )
    };
    let mut d = -(*r * 2.0).component_div(&a2).dot(r);
    let mut e = residuals(r, d);
    let mut ssq = e.norm_squared();
    let mut ssq_old;
    let mut alpha = 0.01;
    let pm = unit(p);
    for _ in 0..50 {
        if ssq <= TANGENT_TINY {
            break;
        }
        // Jacobian transpose: rows are the unknowns (r, d), columns the residuals
        let mut jt = Matrix4::zeros();
        for i in 0..3 {
            jt[(i, 0)] = vs[i];
            jt[(i, 1)] = 2.0 * r[i] / a2[i];
            jt[(i, 2)] = 4.0 * r[i] / a2[i];
            jt[(i, 3)] = 2.0 * p[i] / a2[i];
        }
        jt[(3, 2)] = 1.0;
        jt[(3, 3)] = 1.0;
        let pcos = unit(&(p - *r)).dot(&pm);
        let damp = if pcos > 0.1 {
            1.0 - pcos.powi(100)
        } else {
            1.0
        };
        let g = -(jt * e);
        let mut normal = jt * jt.transpose();
        let diag = normal.diagonal();
        let mut step = Vector4::zeros();
        // raise the damping until a step does not increase the residual (the steps add up)
        ssq_old = ssq;
        let mut tries = 0;
        while ssq >= ssq_old && tries < 1000 {
            for i in 0..4 {
                normal[(i, i)] = diag[i] * (1.0 + alpha);
            }
            let Some(inv) = normal.try_inverse() else {
                // singular normal equations: keep the current point
                return;
            };
            step = inv * g * (damp / 16.0);
            *r += step.xyz();
            d += step[3];
            e = residuals(r, d);
            ssq_old = ssq;
            ssq = e.norm_squared();
            alpha *= 4.0;
            tries += 1;
        }
        alpha /= 8.0;
        // then extend the last step by doubling while the residual keeps falling
        let mut scale = 0.5;
        tries = 0;
        while ssq <= ssq_old && tries < 1000 {
            scale *= 2.0;
            *r += step.xyz() * scale;
            d += step[3] * scale;
            e = residuals(r, d);
            ssq_old = ssq;
            ssq = e.norm_squared();
            tries += 1;
        }
        *r -= step.xyz() * scale;
        d -= step[3] * scale;
        e = residuals(r, d);
        ssq = e.norm_squared();
    }
}

/// The point of the ellipsoid (semi-axes `a`) closest to `p` (Eberly, Graphics Gems IV, as in
/// OpenSim): near a coordinate plane (or on the plane normal to `axis`) the 2-D ellipse
/// problem in that plane, otherwise Newton on the sextic in the Lagrange parameter. If Newton
/// does not converge in 64 steps, the last iterate (OpenSim keeps its previous output).
fn closest_point(a: &V3, p: &V3, axis: Option<usize>) -> V3 {
    let axis = axis.or_else(|| {
        // near several coordinate planes: the section with the smallest radii
        let mut best: Option<(usize, f64)> = None;
        for i in 0..3 {
            if p[i].abs() <= ROUNDOFF {
                let sum = a.sum() - a[i];
                if best.is_none_or(|(_, s)| s > sum) {
                    best = Some((i, sum));
                }
            }
        }
        best.map(|(i, _)| i)
    });
    match axis {
        Some(0) => {
            let (y, z) = closest_on_ellipse(a.y, a.z, p.y, p.z);
            V3::new(p.x, y, z)
        }
        Some(1) => {
            let (z, x) = closest_on_ellipse(a.z, a.x, p.z, p.x);
            V3::new(x, p.y, z)
        }
        Some(_) => {
            let (x, y) = closest_on_ellipse(a.x, a.y, p.x, p.y);
            V3::new(x, y, p.z)
        }
        None => {
            let a2 = a.component_mul(a);
            let w = a2.component_mul(&p.component_mul(p));
            let mut t = if p.component_div(a).norm_squared() < 1.0 {
                0.0
            } else {
                a.max() * p.norm()
            };
            let mut q = a2.add_scalar(t);
            for _ in 0..64 {
                q = a2.add_scalar(t);
                let (pp, qq, rr) = (q.x, q.y, q.z);
                let (p2, q2, r2) = (pp * pp, qq * qq, rr * rr);
                let f = p2 * q2 * r2 - w.x * q2 * r2 - w.y * p2 * r2 - w.z * p2 * q2;
                if f.abs() < 1e-9 {
                    break;
                }
                let (pq, pr, qr) = (pp * qq, pp * rr, qq * rr);
                let fp = 2.0
                    * (pp * qq * rr * (qr + pr + pq)
                        - w.x * qr * (qq + rr)
                        - w.y * pr * (pp + rr)
                        - w.z * pq * (pp + qq));
                t -= f / fp;
            }
            a2.component_mul(p).component_div(&q)
        }
    }
}

/// The point of the ellipse (x/a)² + (y/b)² = 1 closest to (u, v).
fn closest_on_ellipse(a: f64, b: f64, u: f64, v: f64) -> (f64, f64) {
    let (a2, b2) = (a * a, b * b);
    let (near_x, near_y) = (u.abs() <= ROUNDOFF, v.abs() <= ROUNDOFF);
    if near_x && near_y {
        return if a < b {
            (if u < 0.0 { -a } else { a }, v)
        } else {
            (u, if v < 0.0 { -b } else { b })
        };
    }
    if near_x {
        if a >= b || v.abs() >= b - a2 / b {
            return (u, if v >= 0.0 { b } else { -b });
        }
        let y = b2 * v / (b2 - a2);
        let ydb = y / b;
        return (a * (1.0 - ydb * ydb).abs().sqrt(), y);
    }
    if near_y {
        if b >= a || u.abs() >= a - b2 / a {
            return (if u >= 0.0 { a } else { -a }, v);
        }
        let x = a2 * u / (a2 - b2);
        let xda = x / a;
        return (x, b * (1.0 - xda * xda).abs().sqrt());
    }
    let (a2u2, b2v2) = (a2 * u * u, b2 * v * v);
    let mut t = if (u / a).powi(2) + (v / b).powi(2) < 1.0 {
        0.0
    } else {
        a.max(b) * u.hypot(v)
    };
    let (mut p, mut q) = (t + a2, t + b2);
    for _ in 0..64 {
        p = t + a2;
        q = t + b2;
        let f = p * p * q * q - a2u2 * q * q - b2v2 * p * p;
        if f.abs() < 1e-9 {
            break;
        }
        let fp = 2.0 * (p * q * (p + q) - a2u2 * q - b2v2 * p);
        t -= f / fp;
    }
    (a2 * u / p, b2 * v / q)
}
