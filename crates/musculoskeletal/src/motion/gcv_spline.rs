//! Woltring's generalized cross-validatory spline (GCVSPL, 1986), the spline OpenSim fits to
//! coordinates (`GCVSplineSet(5, …)`, a quintic) and to external-load data (`GCVSpline(3, …)`).
//!
//! The smoothing spline of odd degree `2m − 1` minimises
//! `Σ wᵢ (yᵢ − s(xᵢ))² / n + p ∫ (s⁽ᵐ⁾)²`; its coefficients solve the banded system
//! `(B + p·E) c = y`, where `B` holds the values of the local basis at the knots (half bandwidth
//! `m − 1`) and `E` the divided-difference weights of the penalty (half bandwidth `m`). The
//! smoothing parameter `p` is chosen by a doubling/halving bracket followed by golden-section
//! search on one of Woltring's criteria; OpenSim uses the "known error variance" criterion with
//! variance 0, which drives `p` to its lower bound `1e-15 / ē` (ē the mean absolute entry of
//! `E`): a near-interpolating spline.
//!
//! Source: H. J. Woltring, "A FORTRAN package for generalized, cross-validatory spline smoothing
//! and differentiation", Advances in Engineering Software 8(2):104–113, 1986. The arithmetic
//! (operation order included) follows the published algorithm so that results agree with
//! OpenSim/Simbody to rounding.

use serde::{Deserialize, Serialize};

use super::error::{MotionError, Result};

/// Offset of E(l, i) (l ∈ −m..m, i ∈ 1..n) in column-major band storage (a macro so that the
/// index arithmetic is inlined even in unoptimised builds).
macro_rules! ew {
    ($m:expr, $l:expr, $i:expr) => {
        (($l + $m) + ($i - 1) * (2 * $m + 1)) as usize
    };
}

/// Offset of B(l, i) (l ∈ −m+1..m−1, i ∈ 1..n).
macro_rules! bw {
    ($m:expr, $l:expr, $i:expr) => {
        (($l + $m - 1) + ($i - 1) * (2 * $m - 1)) as usize
    };
}

/// How the smoothing parameter is chosen (GCVSPL's `MD` argument).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Smoothing {
    /// Minimise the true predicted mean squared error for a known error variance (≥ 0). OpenSim's
    /// `GCVSpline`/`GCVSplineSet` use `ErrorVariance(0.0)` (near interpolation).
    ErrorVariance(f64),
    /// Minimise the generalized cross-validation function.
    Gcv,
    /// A given smoothing parameter `p` ≥ 0.
    Parameter(f64),
}

/// The largest supported half order `m` (degree 7), as in OpenSim's `GCVSpline`.
const MAX_HALF_ORDER: usize = 4;

/// A fitted GCV spline of odd degree `2m − 1` through `(x, y)`: knots `x` and coefficients.
/// Evaluation does not allocate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GcvSpline {
    half_order: usize,
    x: Vec<f64>,
    coefficients: Vec<f64>,
    /// The smoothing parameter used (0 when clamped to the lower bound, as GCVSPL reports).
    pub smoothing_parameter: f64,
    /// Mean squared residual `Σ wᵢ (yᵢ − s(xᵢ))² / n`.
    pub mean_squared_residual: f64,
}

/// The parts of the GCVSPL system that depend on the knots only, shared by every column of a
/// table (`GCVSplineSet` fits each column on the same time column).
#[derive(Debug, Clone)]
pub(crate) struct GcvBasis {
    m: usize,
    n: usize,
    x: Vec<f64>,
    /// B(−m+1..m−1, n), column-major.
    b: Vec<f64>,
    /// E(−m..m, n), column-major, divided by the weights.
    we: Vec<f64>,
    /// Mean |E| divided by mean |B|.
    el: f64,
}

impl GcvBasis {
    /// Prepares the fit of degree `degree` (odd, 1…7) on knots `x` (strictly increasing, at
    /// least `degree + 1` of them), all weights 1.
    pub(crate) fn new(degree: usize, x: &[f64], what: &str) -> Result<Self> {
        if degree.is_multiple_of(2) || degree > 2 * MAX_HALF_ORDER - 1 {
            return Err(MotionError::InvalidArgument {
                what: format!("{what}: spline degree"),
                message: format!("{degree} is not one of 1, 3, 5, 7"),
            });
        }
        let m = degree.div_ceil(2);
        let n = x.len();
        if n < 2 * m {
            return Err(MotionError::TooFewSamples {
                what: format!("{what}: degree-{degree} GCV spline"),
                found: n,
                needed: 2 * m,
            });
        }
        if let Some(i) = x.iter().position(|v| !v.is_finite()) {
            return Err(MotionError::InvalidArgument {
                what: format!("{what}: knot {i}"),
                message: format!("{} is not finite", x[i]),
            });
        }
        if let Some(i) = (1..n).find(|&i| x[i] <= x[i - 1]) {
            return Err(MotionError::Time {
                path: None,
                row: i,
                time: x[i],
                previous: x[i - 1],
            });
        }
        let (b, bl) = basis(m, x);
        let (we, el) = penalty(m, x, &vec![1.0; n]);
        Ok(GcvBasis {
            m,
            n,
            x: x.to_vec(),
            b,
            we,
            el: el / bl,
        })
    }

    /// Fits one column `y` (length `n`).
    pub(crate) fn fit(&self, y: &[f64], smoothing: Smoothing, what: &str) -> Result<GcvSpline> {
        if y.len() != self.n {
            return Err(MotionError::InvalidArgument {
                what: what.to_string(),
                message: format!("{} values for {} knots", y.len(), self.n),
            });
        }
        if let Some(v) = y.iter().find(|v| !v.is_finite()) {
            return Err(MotionError::InvalidArgument {
                what: what.to_string(),
                message: format!("value {v} is not finite"),
            });
        }
        let (mode, val) = match smoothing {
            Smoothing::ErrorVariance(v) => (3, v),
            Smoothing::Gcv => (2, 0.0),
            Smoothing::Parameter(p) => (1, p),
        };
        if !(val.is_finite() && val >= 0.0) {
            return Err(MotionError::InvalidArgument {
                what: format!("{what}: smoothing"),
                message: format!("{val} must be finite and ≥ 0"),
            });
        }
        let mut work = FitWork {
            bwe: vec![0.0; (2 * self.m + 1) * self.n],
            c: vec![0.0; self.n],
            stat: [0.0; 7],
        };
        let criterion = |r: f64, work: &mut FitWork| self.splc(y, mode, val, r, work);
        let mut r1;
        if mode == 1 {
            r1 = val;
        } else {
            // bracket the minimum by halving / doubling, then golden-section search on p
            r1 = 1.0 / self.el;
            let mut r2 = r1 * 2.0;
            let mut gf2 = criterion(r2, &mut work);
            let mut done = false;
            loop {
                let gf1 = criterion(r1, &mut work);
                if gf1 > gf2 {
                    break;
                }
                if work.stat[4] <= 0.0 {
                    done = true;
                    break;
                }
                r2 = r1;
                gf2 = gf1;
                r1 /= 2.0;
            }
            if !done {
                let mut r3 = r2 * 2.0;
                loop {
                    let gf3 = criterion(r3, &mut work);
                    if gf3 > gf2 {
                        break;
                    }
                    // GCVSPL's bound 999999999999999.88, i.e. this binary64 value
                    if work.stat[4] >= 999_999_999_999_999.9 {
                        done = true;
                        break;
                    }
                    // (GCVSPL also moves r2 up here; it is reset before it is read)
                    gf2 = gf3;
                    r3 *= 2.0;
                }
                if !done {
                    const GOLDEN: f64 = 1.618033983;
                    r2 = r3;
                    let mut alpha = (r2 - r1) / GOLDEN;
                    let mut r4 = r1 + alpha;
                    r3 = r2 - alpha;
                    let mut gf3 = criterion(r3, &mut work);
                    let mut gf4 = criterion(r4, &mut work);
                    loop {
                        if gf3 <= gf4 {
                            r2 = r4;
                            let err = (r2 - r1) / (r1 + r2);
                            if err * err + 1.0 == 1.0 || err <= 1e-6 {
                                break;
                            }
                            r4 = r3;
                            gf4 = gf3;
                            alpha /= GOLDEN;
                            r3 = r2 - alpha;
                            gf3 = criterion(r3, &mut work);
                        } else {
                            r1 = r3;
                            let err = (r2 - r1) / (r1 + r2);
                            if err * err + 1.0 == 1.0 || err <= 1e-6 {
                                break;
                            }
                            r3 = r4;
                            gf3 = gf4;
                            alpha /= GOLDEN;
                            r4 = r1 + alpha;
                            gf4 = criterion(r4, &mut work);
                        }
                    }
                    r1 = (r1 + r2) / 2.0;
                }
            }
        }
        criterion(r1, &mut work);
        Ok(GcvSpline {
            half_order: self.m,
            x: self.x.clone(),
            coefficients: work.c,
            smoothing_parameter: work.stat[4],
            mean_squared_residual: work.stat[2],
        })
    }

    /// One evaluation of the criterion at smoothing parameter `p` (GCVSPL's SPLC): solves for
    /// the coefficients and returns the criterion value.
    fn splc(&self, y: &[f64], mode: i32, val: f64, p: f64, w: &mut FitWork) -> f64 {
        const EPS: f64 = 1e-15;
        let (m, n) = (self.m as isize, self.n as isize);
        let el = self.el;
        let mut dp = p;
        w.stat[4] = p;
        let pel = p * el;
        if pel < EPS {
            dp = EPS / el;
            w.stat[4] = 0.0;
        }
        if pel * EPS > 1.0 {
            dp = 1.0 / (el * EPS);
            w.stat[4] = dp;
        }
        // bwe = B + p·E on the band
        for i in 1..=n {
            let km = -(m.min(i - 1));
            let kp = m.min(n - i);
            for l in km..=kp {
                let e = self.we[ew!(m, l, i)];
                w.bwe[ew!(m, l, i)] = if l.abs() == m {
                    dp * e
                } else {
                    self.b[bw!(m, l, i)] + dp * e
                };
            }
        }
        band_decompose(&mut w.bwe, m, n);
        band_solve(&w.bwe, y, &mut w.c, m, n);
        // with a zero error variance (OpenSim's setting) the criterion is the residual alone:
        // the trace changes nothing the fit returns, so it is skipped
        w.stat[3] = if mode == 3 && val == 0.0 {
            f64::NAN
        } else {
            band_trace_inverse(&self.we, &mut w.bwe, m, n) * dp
        };
        let trn = w.stat[3] / n as f64;
        // residual mean square
        let mut esn = 0.0;
        for i in 1..=n {
            let mut dt = -y[(i - 1) as usize];
            let km = -((m - 1).min(i - 1));
            let kp = (m - 1).min(n - i);
            for l in km..=kp {
                dt += self.b[bw!(m, l, i)] * w.c[(i + l - 1) as usize];
            }
            esn += dt * dt;
        }
        esn /= n as f64;
        w.stat[6] = esn / trn;
        w.stat[1] = w.stat[6] / trn;
        w.stat[2] = esn;
        if mode == 3 {
            w.stat[5] = if val == 0.0 {
                esn
            } else {
                esn - val * (trn * 2.0 - 1.0)
            };
            w.stat[5]
        } else {
            w.stat[5] = w.stat[6] - esn;
            if mode == 2 { w.stat[1] } else { 0.0 }
        }
    }
}

struct FitWork {
    bwe: Vec<f64>,
    c: Vec<f64>,
    /// GCVSPL's WK(1..6): GCV value, mean squared residual, trace, p, criterion, variance.
    stat: [f64; 7],
}

/// The local basis at the knots (GCVSPL's BASIS): B(−m+1..m−1, n) and its mean |entry|.
fn basis(m: usize, xs: &[f64]) -> (Vec<f64>, f64) {
    let n = xs.len() as isize;
    let mi = m as isize;
    let mut b = vec![0.0; (2 * m - 1) * xs.len()];
    let x = |i: isize| xs[(i - 1) as usize];
    if m == 1 {
        for i in 1..=n {
            b[bw!(mi, 0, i)] = 1.0;
        }
        return (b, 1.0);
    }
    let mm1 = mi - 1;
    let mp1 = mi + 1;
    let m2 = 2 * mi;
    // q(1−m..m), stored at q[j + m − 1]
    let mut q = [0.0f64; 2 * MAX_HALF_ORDER];
    let qi = |j: isize| (j + mi - 1) as usize;
    for l in 1..=n {
        for j in -mm1..=mi {
            q[qi(j)] = 0.0;
        }
        q[qi(mm1)] = 1.0;
        if l != 1 && l != n {
            q[qi(mm1)] = 1.0 / (x(l + 1) - x(l - 1));
        }
        let arg = x(l);
        for i in 3..=m2 {
            let mut ir = mp1 - i;
            let mut v = q[qi(ir)];
            if l < i {
                for j in (l + 1)..=i {
                    let u = v;
                    v = q[qi(ir + 1)];
                    q[qi(ir)] = u + (x(j) - arg) * v;
                    ir += 1;
                }
            }
            let j1 = (l - i + 1).max(1);
            let j2 = (l - 1).min(n - i);
            if j1 <= j2 {
                if i < m2 {
                    for j in j1..=j2 {
                        let y = x(i + j);
                        let u = v;
                        v = q[qi(ir + 1)];
                        q[qi(ir)] = u + (v - u) * (y - arg) / (y - x(j));
                        ir += 1;
                    }
                } else {
                    for j in j1..=j2 {
                        let u = v;
                        v = q[qi(ir + 1)];
                        q[qi(ir)] = (arg - x(j)) * u + (x(i + j) - arg) * v;
                        ir += 1;
                    }
                }
            }
            let nmip1 = n - i + 1;
            if nmip1 < l {
                for j in nmip1..=(l - 1) {
                    let u = v;
                    v = q[qi(ir + 1)];
                    q[qi(ir)] = (arg - x(j)) * u + v;
                    ir += 1;
                }
            }
        }
        for j in -mm1..=mm1 {
            b[bw!(mi, j, l)] = q[qi(j)];
        }
    }
    for i in 1..=mm1 {
        for k in i..=mm1 {
            b[bw!(mi, -k, i)] = 0.0;
            b[bw!(mi, k, n + 1 - i)] = 0.0;
        }
    }
    let mut bl = 0.0;
    for i in 1..=n {
        for k in -mm1..=mm1 {
            bl += b[bw!(mi, k, i)].abs();
        }
    }
    (b, bl / n as f64)
}

/// The penalty's divided-difference weights (GCVSPL's PREP): E(−m..m, n) / wᵢ and its mean
/// |entry|.
fn penalty(m: usize, xs: &[f64], w: &[f64]) -> (Vec<f64>, f64) {
    let n = xs.len() as isize;
    let m = m as isize;
    let x = |i: isize| xs[(i - 1) as usize];
    let m2 = 2 * m;
    let mp1 = m + 1;
    let m2m1 = m2 - 1;
    let m2p1 = m2 + 1;
    let nm = n - m;
    // 1-based flat storage we[1..=(2m+1)n]
    let mut we = vec![0.0; (m2p1 * n + 1) as usize];
    let mut f1 = -1.0f64;
    if m != 1 {
        for i in 2..=m {
            f1 = -f1 * i as f64;
        }
        for i in mp1..=m2m1 {
            f1 *= i as f64;
        }
    }
    let mut i1 = 1isize;
    let mut i2 = m;
    let mut jm = mp1;
    for j in 1..=n {
        let mut inc = m2p1;
        let f;
        if j > nm {
            f1 = -f1;
            f = f1;
        } else if j < mp1 {
            inc = 1;
            f = f1;
        } else {
            f = f1 * (x(j + m) - x(j - m));
        }
        if j > mp1 {
            i1 += 1;
        }
        if i2 < n {
            i2 += 1;
        }
        let mut jj = jm;
        let mut ff = f;
        let y = x(i1);
        let i1p1 = i1 + 1;
        for i in i1p1..=i2 {
            ff /= y - x(i);
        }
        we[jj as usize] = ff;
        jj += m2;
        let i2m1 = i2 - 1;
        if i1p1 <= i2m1 {
            for l in i1p1..=i2m1 {
                ff = f;
                let y = x(l);
                for i in i1..=(l - 1) {
                    ff /= y - x(i);
                }
                for i in (l + 1)..=i2 {
                    ff /= y - x(i);
                }
                we[jj as usize] = ff;
                jj += m2;
            }
        }
        ff = f;
        let y = x(i2);
        for i in i1..=i2m1 {
            ff /= y - x(i);
        }
        we[jj as usize] = ff;
        jm += inc;
    }
    let mut kl = 1isize;
    let n2m = m2p1 * n + 1;
    for i in 1..=m {
        let ku = kl + m - i;
        for k in kl..=ku {
            we[k as usize] = 0.0;
            we[(n2m - k) as usize] = 0.0;
        }
        kl += m2p1;
    }
    let mut jj = 0usize;
    let mut el = 0.0;
    for i in 1..=n {
        let wi = w[(i - 1) as usize];
        for _ in 1..=m2p1 {
            jj += 1;
            we[jj] /= wi;
            el += we[jj].abs();
        }
    }
    we.remove(0);
    (we, el / n as f64)
}

/// In-place LU decomposition of a band matrix E(−m..m, n) without pivoting (GCVSPL's BANDET).
fn band_decompose(e: &mut [f64], m: isize, n: isize) {
    for i in 1..=n {
        let mut di = e[ew!(m, 0, i)];
        let mi = m.min(i - 1);
        if mi >= 1 {
            for k in 1..=mi {
                di -= e[ew!(m, -k, i)] * e[ew!(m, k, i - k)];
            }
            e[ew!(m, 0, i)] = di;
        }
        let lm = m.min(n - i);
        if lm >= 1 {
            for l in 1..=lm {
                let mut dl = e[ew!(m, -l, i + l)];
                let km = (m - l).min(i - 1);
                if km >= 1 {
                    let mut du = e[ew!(m, l, i)];
                    for k in 1..=km {
                        du -= e[ew!(m, -k, i)] * e[ew!(m, l + k, i - k)];
                        dl -= e[ew!(m, -l - k, l + i)] * e[ew!(m, k, i - k)];
                    }
                    e[ew!(m, l, i)] = du;
                }
                e[ew!(m, -l, i + l)] = dl / di;
            }
        }
    }
}

/// Solves `E c = y` with the decomposed band matrix (GCVSPL's BANSOL).
fn band_solve(e: &[f64], y: &[f64], c: &mut [f64], m: isize, n: isize) {
    let cu = |i: isize| (i - 1) as usize;
    c[0] = y[0];
    for i in 2..=n {
        let mi = m.min(i - 1);
        let mut d = y[cu(i)];
        for l in 1..=mi {
            d -= e[ew!(m, -l, i)] * c[cu(i - l)];
        }
        c[cu(i)] = d;
    }
    c[cu(n)] /= e[ew!(m, 0, n)];
    for i in (1..n).rev() {
        let mi = m.min(n - i);
        let mut d = c[cu(i)];
        for l in 1..=mi {
            d -= e[ew!(m, l, i)] * c[cu(i + l)];
        }
        c[cu(i)] = d / e[ew!(m, 0, i)];
    }
}

/// Central band of the inverse of the decomposed matrix `e` (overwritten) and
/// `trace(B·E⁻¹)` with `b` = the penalty band (GCVSPL's TRINV).
fn band_trace_inverse(b: &[f64], e: &mut [f64], m: isize, n: isize) -> f64 {
    e[ew!(m, 0, n)] = 1.0 / e[ew!(m, 0, n)];
    for i in (1..n).rev() {
        let mi = m.min(n - i);
        let mut dd = 1.0 / e[ew!(m, 0, i)];
        for k in 1..=mi {
            e[ew!(m, k, n)] = e[ew!(m, k, i)] * dd;
            e[ew!(m, -k, 1)] = e[ew!(m, -k, k + i)];
        }
        dd += dd;
        for j in (1..=mi).rev() {
            let mut du = 0.0;
            let mut dl = 0.0;
            for k in 1..=mi {
                du -= e[ew!(m, k, n)] * e[ew!(m, j - k, i + k)];
                dl -= e[ew!(m, -k, 1)] * e[ew!(m, k - j, i + j)];
            }
            e[ew!(m, j, i)] = du;
            e[ew!(m, -j, j + i)] = dl;
            dd -= e[ew!(m, j, n)] * dl + e[ew!(m, -j, 1)] * du;
        }
        e[ew!(m, 0, i)] = dd / 2.0;
    }
    let mut dd = 0.0;
    for i in 1..=n {
        let mn = -(m.min(i - 1));
        let mp = m.min(n - i);
        for k in mn..=mp {
            dd += b[ew!(m, k, i)] * e[ew!(m, -k, k + i)];
        }
    }
    for k in 1..=m {
        e[ew!(m, k, n)] = 0.0;
        e[ew!(m, -k, 1)] = 0.0;
    }
    dd
}

impl GcvSpline {
    /// Fits a GCV spline of odd degree `degree` (1, 3, 5 or 7) through `(x, y)`.
    ///
    /// # Errors
    /// [`MotionError::InvalidArgument`] for a bad degree, sizes or non-finite values,
    /// [`MotionError::TooFewSamples`] for fewer than `degree + 1` points,
    /// [`MotionError::Time`] when `x` is not strictly increasing.
    ///
    /// # Example
    /// An interpolating quintic reproduces a quadratic and its derivatives:
    /// ```
    /// use musculoskeletal::motion::{GcvSpline, Smoothing};
    /// let x: Vec<f64> = (0..12).map(|i| i as f64 * 0.1).collect();
    /// let y: Vec<f64> = x.iter().map(|t| 3.0 * t * t).collect();
    /// let s = GcvSpline::fit(5, &x, &y, Smoothing::ErrorVariance(0.0)).unwrap();
    /// assert!((s.evaluate(0, 0.55) - 3.0 * 0.55 * 0.55).abs() < 1e-6);
    /// assert!((s.evaluate(2, 0.55) - 6.0).abs() < 1e-3);
    /// ```
    pub fn fit(degree: usize, x: &[f64], y: &[f64], smoothing: Smoothing) -> Result<Self> {
        GcvBasis::new(degree, x, "GCV spline")?.fit(y, smoothing, "GCV spline")
    }

    /// The spline degree `2m − 1`.
    pub fn degree(&self) -> usize {
        2 * self.half_order - 1
    }

    /// The knots (the data abscissae).
    pub fn knots(&self) -> &[f64] {
        &self.x
    }

    /// The spline coefficients, one per knot.
    pub fn coefficients(&self) -> &[f64] {
        &self.coefficients
    }

    /// Value (`deriv = 0`) or derivative of order `deriv` at `t` (GCVSPL's SPLDER). Outside the
    /// knots the end polynomial pieces are continued. Derivatives of order ≥ `2m` are 0.
    pub fn evaluate(&self, deriv: usize, t: f64) -> f64 {
        let m = self.half_order as isize;
        let n = self.x.len() as isize;
        let m2 = 2 * m;
        let ider = deriv as isize;
        let k = m2 - ider;
        if k < 1 {
            return 0.0;
        }
        let x = |i: isize| self.x[(i - 1) as usize];
        let c = |i: isize| self.coefficients[(i - 1) as usize];
        // interval: x[l] <= t < x[l+1] (1-based), 0 before the first knot, n from the last
        let l = self.x.partition_point(|&xi| xi <= t) as isize;
        let tt = t;
        let mp1 = m + 1;
        let npm = n + m;
        let m2m1 = m2 - 1;
        let k1 = k - 1;
        let nk = n - k;
        let lk = l - k;
        let lk1 = lk + 1;
        let mut jl = l + 1;
        let ju = l + m2;
        let mut ii = n - m2;
        let mut ml = -l;
        // q(1..2m)
        let mut q = [0.0f64; 2 * MAX_HALF_ORDER + 1];
        let qi = |j: isize| j as usize;
        for j in jl..=ju {
            q[qi(j + ml)] = if j >= mp1 && j <= npm { c(j - m) } else { 0.0 };
        }
        if ider > 0 {
            jl -= m2;
            ml += m2;
            for i in 1..=ider {
                jl += 1;
                ii += 1;
                let j1 = jl.max(1);
                let j2 = l.min(ii);
                let mi = m2 - i;
                let mut j = j2 + 1;
                if j1 <= j2 {
                    for _ in j1..=j2 {
                        j -= 1;
                        let jm = ml + j;
                        q[qi(jm)] = (q[qi(jm)] - q[qi(jm - 1)]) / (x(j + mi) - x(j));
                    }
                }
                if jl >= 1 {
                    continue;
                }
                let i1 = i + 1;
                let mut j = ml + 1;
                if i1 <= ml {
                    for _ in i1..=ml {
                        j -= 1;
                        q[qi(j)] = -q[qi(j - 1)];
                    }
                }
            }
            for j in 1..=k {
                q[qi(j)] = q[qi(j + ider)];
            }
        }
        if k1 >= 1 {
            for i in 1..=k1 {
                let nki = nk + i;
                let mut ir = k;
                let mut jj = l;
                let ki = k - i;
                let nki1 = nki + 1;
                if l >= nki1 {
                    for _ in nki1..=l {
                        q[qi(ir)] = q[qi(ir - 1)] + (tt - x(jj)) * q[qi(ir)];
                        jj -= 1;
                        ir -= 1;
                    }
                }
                let lk1i = lk1 + i;
                let j1 = lk1i.max(1);
                let j2 = l.min(nki);
                if j1 <= j2 {
                    for _ in j1..=j2 {
                        let xjki = x(jj + ki);
                        let z = q[qi(ir)];
                        q[qi(ir)] = z + (xjki - tt) * (q[qi(ir - 1)] - z) / (xjki - x(jj));
                        ir -= 1;
                        jj -= 1;
                    }
                }
                if lk1i <= 0 {
                    let mut jj = ki;
                    let lk1i1 = 1 - lk1i;
                    for _ in 1..=lk1i1 {
                        q[qi(ir)] += (x(jj) - tt) * q[qi(ir - 1)];
                        jj -= 1;
                        ir -= 1;
                    }
                }
            }
        }
        let mut z = q[qi(k)];
        if ider > 0 {
            for j in k..=m2m1 {
                z *= j as f64;
            }
        }
        z
    }
}

/// GCV splines of one degree fitted to every column of a table on its common time column
/// (OpenSim's `GCVSplineSet(degree, storage)`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GcvSplineSet {
    /// Column labels, one per spline.
    pub labels: Vec<String>,
    /// The splines, in column order.
    pub splines: Vec<GcvSpline>,
}

impl GcvSplineSet {
    /// Fits a spline of `degree` to each column of `storage` with OpenSim's settings (unit
    /// weights, error variance 0).
    ///
    /// # Errors
    /// As [`GcvSpline::fit`], naming the column.
    pub fn fit(degree: usize, storage: &super::Storage) -> Result<Self> {
        let what = format!("table `{}`", storage.name());
        let basis = GcvBasis::new(degree, storage.time(), &what)?;
        // columns are independent: fit them in parallel (the smoothing search evaluates the
        // criterion 30–90 times per column)
        use rayon::prelude::*;
        let splines = storage
            .labels()
            .par_iter()
            .enumerate()
            .map(|(j, label)| {
                let y: Vec<f64> = storage.column(j).collect();
                basis.fit(
                    &y,
                    Smoothing::ErrorVariance(0.0),
                    &format!("{what} column `{label}`"),
                )
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(GcvSplineSet {
            labels: storage.labels().to_vec(),
            splines,
        })
    }

    /// Evaluates every spline at `t` (`deriv` = derivative order) into `out` (length = number
    /// of columns; extra entries are left untouched).
    pub fn evaluate_into(&self, deriv: usize, t: f64, out: &mut [f64]) {
        for (o, s) in out.iter_mut().zip(&self.splines) {
            *o = s.evaluate(deriv, t);
        }
    }
}
