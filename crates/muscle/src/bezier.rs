//! C2-continuous curves made of quintic Bézier "corner" segments, as in OpenSim's
//! `SegmentedQuinticBezierToolkit` and `SmoothSegmentedFunction` (Millard et al. 2013,
//! J Biomech Eng 135(2), appendix).
//!
//! Each segment is a parametric pair (x(u), y(u)), u ∈ [0, 1], of quintic Bernstein
//! polynomials. y(x) is evaluated by solving x(u) = x for u (safeguarded Newton) and then
//! dy/dx = y'/x', d²y/dx² = (y''x' − y'x'')/x'³. Outside [x₀, x₁] the curve is continued
//! linearly with the end slopes.

/// Number of intervals of the x(u) table used for the first guess of u.
const TABLE: usize = 16;

/// One quintic Bézier segment: six control points (x, y), plus a table of x(u) and x'(u) at
/// u = i/16 from which the inverse u(x) is first guessed by cubic Hermite interpolation
/// (OpenSim fits a spline to u(x) for the same purpose).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct QuinticSegment {
    /// x coordinates of the control points.
    pub x: [f64; 6],
    /// y coordinates of the control points.
    pub y: [f64; 6],
    /// x(u) at u = i/16 (rebuilt by [`QuinticSegment::new`], not serialised).
    #[serde(skip)]
    table_x: [f64; TABLE + 1],
    /// dx/du at u = i/16.
    #[serde(skip)]
    table_dxdu: [f64; TABLE + 1],
    /// Whether the table is filled.
    #[serde(skip)]
    has_table: bool,
}

/// Why a corner cannot be built (see [`corner`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CornerError {
    /// Curviness outside [0, 1].
    Curviness,
    /// The two end tangents do not meet like a "C"-shaped corner.
    NotCShaped,
}

/// Maps a user curviness k ∈ [0, 1] to the control-point fraction c = 0.1 + 0.8k
/// (OpenSim `SmoothSegmentedFunctionFactory::scaleCurviness`).
#[must_use]
pub fn scale_curviness(curviness: f64) -> f64 {
    0.1 + 0.8 * curviness
}

/// Control points of a quintic Bézier corner from (x0, y0) with slope dydx0 to (x1, y1) with
/// slope dydx1. `c` ∈ [0, 1] is the already-scaled curviness: P1 = P2 = P0 + c(C − P0) and
/// P3 = P4 = P5 + c(C − P5), where C is the intersection of the end tangents (their midpoint in
/// x if the slopes agree to within √ε).
///
/// # Errors
/// [`CornerError::Curviness`] if c ∉ [0, 1]; [`CornerError::NotCShaped`] unless the chord
/// |P0P5| is longer than both |P0C| and |P5C|.
pub fn corner(
    (x0, y0, dydx0): (f64, f64, f64),
    (x1, y1, dydx1): (f64, f64, f64),
    c: f64,
) -> Result<QuinticSegment, CornerError> {
    if !(0.0..=1.0).contains(&c) {
        return Err(CornerError::Curviness);
    }
    // intersection of the two end tangents
    let xc = if (dydx0 - dydx1).abs() > f64::EPSILON.sqrt() {
        (y1 - y0 - x1 * dydx1 + x0 * dydx0) / (dydx0 - dydx1)
    } else {
        0.5 * (x1 + x0)
    };
    let yc = (xc - x1) * dydx1 + y1;
    // C-shape check on the triangle P0, C, P5
    let a = (xc - x0).powi(2) + (yc - y0).powi(2);
    let b = (xc - x1).powi(2) + (yc - y1).powi(2);
    let chord = (x1 - x0).powi(2) + (y1 - y0).powi(2);
    if !(chord > a && chord > b) {
        return Err(CornerError::NotCShaped);
    }
    let x0m = x0 + c * (xc - x0);
    let y0m = y0 + c * (yc - y0);
    let x1m = x1 + c * (xc - x1);
    let y1m = y1 + c * (yc - y1);
    Ok(QuinticSegment::new(
        [x0, x0m, x0m, x1m, x1m, x1],
        [y0, y0m, y0m, y1m, y1m, y1],
    ))
}

/// Value and first two derivatives (w.r.t. u) of a quintic Bernstein polynomial.
#[inline]
fn bernstein5(p: &[f64; 6], u: f64) -> (f64, f64, f64) {
    let s = 1.0 - u;
    // first and second forward differences of the control points
    let d1 = [
        p[1] - p[0],
        p[2] - p[1],
        p[3] - p[2],
        p[4] - p[3],
        p[5] - p[4],
    ];
    let d2 = [d1[1] - d1[0], d1[2] - d1[1], d1[3] - d1[2], d1[4] - d1[3]];
    let (u2, s2) = (u * u, s * s);
    let (u3, s3) = (u2 * u, s2 * s);
    let (u4, s4) = (u3 * u, s3 * s);
    let value = s4 * s * p[0]
        + 5.0 * s4 * u * p[1]
        + 10.0 * s3 * u2 * p[2]
        + 10.0 * s2 * u3 * p[3]
        + 5.0 * s * u4 * p[4]
        + u4 * u * p[5];
    let first = 5.0
        * (s4 * d1[0]
            + 4.0 * s3 * u * d1[1]
            + 6.0 * s2 * u2 * d1[2]
            + 4.0 * s * u3 * d1[3]
            + u4 * d1[4]);
    let second = 20.0 * (s3 * d2[0] + 3.0 * s2 * u * d2[1] + 3.0 * s * u2 * d2[2] + u3 * d2[3]);
    (value, first, second)
}

/// Absolute tolerance on x(u) − x of the u solve (OpenSim: 100ε).
const U_TOL: f64 = 100.0 * f64::EPSILON;
/// Iteration cap of the u solve; bisection alone needs ~52 halvings of [0, 1].
const U_MAX_ITER: usize = 80;

impl QuinticSegment {
    /// A segment from its control points; tabulates x(u) for the inverse's first guess.
    #[must_use]
    pub fn new(x: [f64; 6], y: [f64; 6]) -> Self {
        let mut table_x = [0.0; TABLE + 1];
        let mut table_dxdu = [0.0; TABLE + 1];
        for i in 0..=TABLE {
            let (xu, dxu, _) = bernstein5(&x, i as f64 / TABLE as f64);
            table_x[i] = xu;
            table_dxdu[i] = dxu;
        }
        Self {
            x,
            y,
            table_x,
            table_dxdu,
            has_table: true,
        }
    }

    /// First guess of u(x) and a bracket [lo, hi] that contains it: cubic Hermite
    /// interpolation of the inverse on the table interval holding x.
    #[inline]
    fn guess(&self, x: f64, increasing: bool) -> (f64, f64, f64) {
        if !self.has_table {
            let (x0, x5) = (self.x[0], self.x[5]);
            let u = if x5 != x0 {
                ((x - x0) / (x5 - x0)).clamp(0.0, 1.0)
            } else {
                0.5
            };
            return (u, 0.0, 1.0);
        }
        let t = &self.table_x;
        // binary search of the interval [t[i], t[i+1]] holding x (x(u) is monotone)
        let (mut a, mut b) = (0_usize, TABLE);
        while b - a > 1 {
            let m = (a + b) / 2;
            if (t[m] <= x) == increasing {
                a = m;
            } else {
                b = m;
            }
        }
        let (ua, ub) = (a as f64 / TABLE as f64, b as f64 / TABLE as f64);
        let dx = t[b] - t[a];
        let s = (x - t[a]) / dx;
        if !(0.0..=1.0).contains(&s) {
            // x outside the table (rounding at the ends): search the whole segment
            return (0.5 * (ua + ub), 0.0, 1.0);
        }
        // Hermite basis in s, with du/dx = 1/x'(u) at the ends, scaled by the interval
        let (ma, mb) = (dx / self.table_dxdu[a], dx / self.table_dxdu[b]);
        let (s2, s3) = (s * s, s * s * s);
        let du = ub - ua;
        let mut u = ua + du * (3.0 * s2 - 2.0 * s3);
        if ma.is_finite() && mb.is_finite() {
            u += (s3 - 2.0 * s2 + s) * ma + (s3 - s2) * mb;
        }
        if !(u >= ua && u <= ub) {
            u = ua + s * du;
        }
        (u, ua, ub)
    }

    /// Parameter u ∈ [0, 1] with x(u) = x, for x inside the segment's x range.
    ///
    /// Newton's method from the tabulated Hermite guess, kept inside a bracket that is
    /// halved whenever a Newton step leaves it; x(u) is monotone on a C-shaped corner.
    #[must_use]
    pub fn parameter_at(&self, x: f64) -> f64 {
        let increasing = self.x[5] >= self.x[0];
        let (mut u, mut lo, mut hi) = self.guess(x, increasing);
        for _ in 0..U_MAX_ITER {
            let (xu, dxu, _) = bernstein5(&self.x, u);
            let f = xu - x;
            if f.abs() <= U_TOL {
                return u;
            }
            // shrink the bracket: x(u) increases with u when x5 > x0
            if (f < 0.0) == increasing {
                lo = u;
            } else {
                hi = u;
            }
            let newton = if dxu != 0.0 { u - f / dxu } else { f64::NAN };
            u = if newton > lo && newton < hi {
                newton
            } else {
                0.5 * (lo + hi)
            };
            if hi - lo <= f64::EPSILON {
                return u;
            }
        }
        u
    }

    /// y and its first two derivatives w.r.t. x at parameter u.
    #[must_use]
    pub fn derivatives_at_parameter(&self, u: f64) -> (f64, f64, f64) {
        let (_, dx, ddx) = bernstein5(&self.x, u);
        let (y, dy, ddy) = bernstein5(&self.y, u);
        (y, dy / dx, (ddy * dx - dy * ddx) / (dx * dx * dx))
    }
}

/// A curve y(x) of quintic Bézier segments, continued linearly outside [x₀, x₁]
/// (OpenSim `SmoothSegmentedFunction`).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SegmentedCurve {
    /// The segments in increasing x.
    pub segments: Vec<QuinticSegment>,
    /// Slope of the linear continuation below the first segment.
    pub slope_start: f64,
    /// Slope of the linear continuation above the last segment.
    pub slope_end: f64,
}

impl SegmentedCurve {
    /// y(x), dy/dx and d²y/dx². Does not allocate.
    #[must_use]
    pub fn evaluate(&self, x: f64) -> (f64, f64, f64) {
        let (Some(first), Some(last)) = (self.segments.first(), self.segments.last()) else {
            return (f64::NAN, f64::NAN, f64::NAN);
        };
        // linear continuation outside the Bézier range
        if x < first.x[0] {
            let dydx = self.slope_start;
            return (first.y[0] + dydx * (x - first.x[0]), dydx, 0.0);
        }
        if x > last.x[5] {
            let dydx = self.slope_end;
            return (last.y[5] + dydx * (x - last.x[5]), dydx, 0.0);
        }
        if x.is_nan() {
            return (f64::NAN, f64::NAN, f64::NAN);
        }
        let segment = self
            .segments
            .iter()
            .find(|s| x >= s.x[0] && x < s.x[5])
            .unwrap_or(last);
        segment.derivatives_at_parameter(segment.parameter_at(x))
    }

    /// y(x) and dy/dx.
    #[must_use]
    pub fn value_and_derivative(&self, x: f64) -> (f64, f64) {
        let (y, dy, _) = self.evaluate(x);
        (y, dy)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn corner_interpolates_ends_and_slopes() {
        let s = corner((0.0, 0.0, 0.0), (1.0, 1.0, 3.0), 0.5).expect("C-shaped");
        let (y0, d0, dd0) = s.derivatives_at_parameter(0.0);
        let (y1, d1, dd1) = s.derivatives_at_parameter(1.0);
        assert_eq!((y0, y1), (0.0, 1.0));
        assert!(d0.abs() < 1e-15 && (d1 - 3.0).abs() < 1e-12);
        // doubled inner control points: zero curvature at both ends (C2 joins)
        assert!(dd0.abs() < 1e-12 && dd1.abs() < 1e-12);
    }

    #[test]
    fn parameter_inverts_x() {
        let s = corner((0.0, 0.0, 0.0), (1.0, 1.0, 3.0), 0.9).expect("C-shaped");
        for i in 0..=100 {
            let x = f64::from(i) / 100.0;
            let u = s.parameter_at(x);
            assert!((bernstein5(&s.x, u).0 - x).abs() <= U_TOL, "x = {x}");
        }
    }

    // a deserialised segment has no table and falls back to the plain bracketed Newton:
    // same u to the solve tolerance
    #[test]
    fn table_guess_and_plain_solve_agree() {
        let s = corner((0.0, 0.0, 0.0), (1.0, 1.0, 3.0), 0.9).expect("C-shaped");
        let plain: QuinticSegment =
            serde_json::from_str(&serde_json::to_string(&s).expect("ser")).expect("de");
        assert!(!plain.has_table && s.has_table);
        for i in 0..=200 {
            let x = f64::from(i) / 200.0;
            let (a, b) = (s.parameter_at(x), plain.parameter_at(x));
            assert!((a - b).abs() <= 1e-12, "x = {x}: {a} vs {b}");
        }
    }

    #[test]
    fn rejects_bad_corners() {
        // parallel tangents whose midpoint corner lies beyond the chord
        assert_eq!(
            corner((0.0, 0.0, -1.0), (1.0, 1.0, -1.0), 0.5),
            Err(CornerError::NotCShaped)
        );
        assert_eq!(
            corner((0.0, 0.0, 0.0), (1.0, 1.0, 3.0), 1.5),
            Err(CornerError::Curviness)
        );
    }
}
