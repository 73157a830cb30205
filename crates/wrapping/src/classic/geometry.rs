//! Small line/plane helpers shared by the classic wrap objects, with OpenSim's (SIMM's)
//! conventions: a sign function that maps 0 to +1, normalisation that returns the zero vector
//! below machine epsilon, and the tolerances of `WrapMath`.

use nalgebra::Vector3;

pub(crate) type V3 = Vector3<f64>;

/// Denominator below which two lines count as parallel (SIMM's `ROUNDOFF_ERROR`).
pub(crate) const ROUNDOFF: f64 = 2e-13;
/// Tolerance of the segment–plane intersection (`LINE_EPSILON`).
const LINE_EPSILON: f64 = 1e-5;

/// +1 for x ≥ 0, −1 otherwise (NaN gives −1, as SIMM's `DSIGN`).
pub(crate) fn sign(x: f64) -> i8 {
    if x >= 0.0 { 1 } else { -1 }
}

/// The unit vector along `v` and |v|; the zero vector when |v| < machine epsilon.
pub(crate) fn unit_or_zero(v: &V3) -> (V3, f64) {
    let n = v.norm();
    if n >= f64::EPSILON {
        (v / n, n)
    } else {
        (V3::zeros(), n)
    }
}

pub(crate) fn unit(v: &V3) -> V3 {
    unit_or_zero(v).0
}

/// Closest point to `p` on the line through `on` with direction `dir` (not necessarily
/// unit, zero allowed: then `on`), and its parameter in units of |dir|.
pub(crate) fn closest_on_line(p: &V3, on: &V3, dir: &V3) -> (V3, f64) {
    let (v1, mag) = unit_or_zero(&(p - on));
    let (v2, mag2) = unit_or_zero(dir);
    let t = v1.dot(&v2) * mag;
    (on + v2 * t, t / mag2)
}

/// Closest points of the lines p1→p2 and p3→p4: (point on the first, its parameter as a
/// fraction of p1→p2, point on the second, its fraction of p3→p4). `None` if parallel.
pub(crate) fn closest_between_lines(
    p1: &V3,
    p2: &V3,
    p3: &V3,
    p4: &V3,
) -> Option<(V3, f64, V3, f64)> {
    let (d1, mag1) = unit_or_zero(&(p2 - p1));
    let (d2, mag2) = unit_or_zero(&(p4 - p3));
    let cross = d1.cross(&d2);
    let denom = cross.norm_squared();
    if denom.abs() <= ROUNDOFF {
        return None;
    }
    let w = p3 - p1;
    // Cramer's rule on the 3×3 systems (w; d; d1×d2)
    let t = w.dot(&d1.cross(&cross)) / denom;
    let s = w.dot(&d2.cross(&cross)) / denom;
    Some((p1 + d1 * s, s / mag1, p3 + d2 * t, t / mag2))
}

/// Intersection of the segment a→b with the plane n·x + d = 0 (within the segment up to
/// `LINE_EPSILON` of its parameter); `None` when nearly parallel or outside.
pub(crate) fn segment_plane(a: &V3, b: &V3, n: &V3, d: f64) -> Option<V3> {
    let v = b - a;
    let dot = v.dot(n);
    if dot.abs() < LINE_EPSILON {
        return None;
    }
    let t = (-d - n.dot(a)) / dot;
    if !(-LINE_EPSILON..=1.0 + LINE_EPSILON).contains(&t) {
        return None;
    }
    Some(a + v * t)
}

/// Rotation of `v` about the z axis by `angle`.
pub(crate) fn rotate_z(v: &V3, angle: f64) -> V3 {
    let (s, c) = angle.sin_cos();
    V3::new(c * v.x - s * v.y, s * v.x + c * v.y, v.z)
}

/// acos clamped to its domain (rounding can push a dot product of unit vectors past ±1).
pub(crate) fn acos_clamped(x: f64) -> f64 {
    x.clamp(-1.0, 1.0).acos()
}
