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

/// Columns fitted together: the matrix `B + p·E` does not depend on the data, so columns whose
/// smoothing searches ask for the same `p` (with error variance 0 all of them, for the whole
/// halving bracket) share one decomposition, and their solves run side by side.
const LANES: usize = 4;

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
        self.check_column(y, what)?;
        check_smoothing(smoothing, what)?;
        let mut out = [self.unfitted()];
        self.fit_group::<1>(&[y], smoothing, &mut out);
        let [spline] = out;
        Ok(spline)
    }

    /// Fits every column of `columns` (each of length `n`), in parallel; `what(j)` names column
    /// `j` in errors.
    pub(crate) fn fit_columns(
        &self,
        columns: &[&[f64]],
        smoothing: Smoothing,
        what: impl Fn(usize) -> String,
    ) -> Result<Vec<GcvSpline>> {
        for (j, y) in columns.iter().enumerate() {
            self.check_column(y, &what(j))?;
        }
        if !columns.is_empty() {
            check_smoothing(smoothing, &what(0))?;
        }
        use rayon::prelude::*;
        let mut out = vec![self.unfitted(); columns.len()];
        out.par_chunks_mut(LANES)
            .zip(columns.par_chunks(LANES))
            .for_each(|(out, ys)| self.fit_group::<LANES>(ys, smoothing, out));
        Ok(out)
    }

    fn check_column(&self, y: &[f64], what: &str) -> Result<()> {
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
        Ok(())
    }

    /// The spline on these knots before its coefficients are filled in.
    fn unfitted(&self) -> GcvSpline {
        GcvSpline {
            half_order: self.m,
            x: self.x.clone(),
            coefficients: vec![0.0; self.n],
            smoothing_parameter: 0.0,
            mean_squared_residual: 0.0,
        }
    }

    /// Fits up to `L` checked columns `ys` into `out` (same length), with the band operations
    /// specialised for the half order.
    fn fit_group<const L: usize>(
        &self,
        ys: &[&[f64]],
        smoothing: Smoothing,
        out: &mut [GcvSpline],
    ) {
        match self.m {
            1 => self.fit_lanes::<1, 3, 1, L>(ys, smoothing, out),
            2 => self.fit_lanes::<2, 5, 3, L>(ys, smoothing, out),
            3 => self.fit_lanes::<3, 7, 5, L>(ys, smoothing, out),
            _ => self.fit_lanes::<4, 9, 7, L>(ys, smoothing, out),
        }
    }

    /// GCVSPL's smoothing search (`W = 2M + 1`, `BW = 2M − 1` the band widths of E and B) for
    /// up to `L` columns at once. Each round evaluates the criterion (GCVSPL's SPLC) at the
    /// parameter the first unfinished column asks for, for every column asking for that same
    /// parameter; per column the arithmetic, operation order included, is SPLC's.
    fn fit_lanes<const M: usize, const W: usize, const BW: usize, const L: usize>(
        &self,
        ys: &[&[f64]],
        smoothing: Smoothing,
        out: &mut [GcvSpline],
    ) {
        debug_assert!(W == 2 * M + 1 && BW == 2 * M - 1 && ys.len() <= L);
        let n = self.n;
        let (b, _) = self.b.as_chunks::<BW>();
        let (we, _) = self.we.as_chunks::<W>();
        let mut y = vec![[0.0; L]; n];
        for (j, col) in ys.iter().enumerate() {
            for (row, &v) in y.iter_mut().zip(col.iter()) {
                row[j] = v;
            }
        }
        let mut c = vec![[0.0; L]; n];
        let mut band = vec![[0.0; W]; n];
        // with a zero error variance (OpenSim's setting) the criterion is the residual alone,
        // and a given parameter needs no criterion: the trace is skipped
        let needs_trace = match smoothing {
            Smoothing::ErrorVariance(v) => v != 0.0,
            Smoothing::Gcv => true,
            Smoothing::Parameter(_) => false,
        };
        let mut searches: Vec<Search> =
            ys.iter().map(|_| Search::new(smoothing, self.el)).collect();
        while let Some(p) = searches.iter().find(|s| !s.finished()).map(|s| s.p) {
            let (dp, reported) = self.bounded_parameter(p);
            assemble::<M, W, BW>(&mut band, b, we, dp);
            band_decompose::<M, W>(&mut band);
            band_solve::<M, W, L>(&band, &y, &mut c);
            let trn = if needs_trace {
                band_trace_inverse::<M>(&self.we, band.as_flattened_mut(), n as isize) * dp
                    / n as f64
            } else {
                f64::NAN
            };
            let esn = mean_squared_residual::<M, BW, L>(b, &y, &c);
            for (j, (s, out)) in searches.iter_mut().zip(out.iter_mut()).enumerate() {
                if s.finished() || s.p.to_bits() != p.to_bits() {
                    continue;
                }
                if s.advance(criterion(smoothing, esn[j], trn), reported) {
                    for (o, r) in out.coefficients.iter_mut().zip(&c) {
                        *o = r[j];
                    }
                    out.smoothing_parameter = reported;
                    out.mean_squared_residual = esn[j];
                }
            }
        }
    }

    /// SPLC's clamp of the smoothing parameter to `[1e-15, 1e15] / ē`: the parameter used and
    /// the one reported (0 at the lower bound).
    fn bounded_parameter(&self, p: f64) -> (f64, f64) {
        const EPS: f64 = 1e-15;
        let el = self.el;
        let (mut dp, mut reported) = (p, p);
        let pel = p * el;
        if pel < EPS {
            dp = EPS / el;
            reported = 0.0;
        }
        if pel * EPS > 1.0 {
            dp = 1.0 / (el * EPS);
            reported = dp;
        }
        (dp, reported)
    }
}

fn check_smoothing(smoothing: Smoothing, what: &str) -> Result<()> {
    let val = match smoothing {
        Smoothing::ErrorVariance(v) | Smoothing::Parameter(v) => v,
        Smoothing::Gcv => 0.0,
    };
    if !(val.is_finite() && val >= 0.0) {
        return Err(MotionError::InvalidArgument {
            what: format!("{what}: smoothing"),
            message: format!("{val} must be finite and ≥ 0"),
        });
    }
    Ok(())
}

/// SPLC's criterion from the mean squared residual `esn` and `trn = p·tr(E (B + p·E)⁻¹) / n`.
fn criterion(smoothing: Smoothing, esn: f64, trn: f64) -> f64 {
    match smoothing {
        Smoothing::ErrorVariance(v) => {
            if v == 0.0 {
                esn
            } else {
                esn - v * (trn * 2.0 - 1.0)
            }
        }
        Smoothing::Gcv => esn / trn / trn,
        Smoothing::Parameter(_) => 0.0,
    }
}

/// Where GCVSPL's search for the smoothing parameter stands: a bracket by halving / doubling,
/// then golden-section search. A state machine, so that columns can be searched side by side;
/// the steps and comparisons are GCVSPL's.
#[derive(Debug, Clone, Copy)]
struct Search {
    phase: Phase,
    /// The parameter of the evaluation asked for.
    p: f64,
    r1: f64,
    r2: f64,
    r3: f64,
    r4: f64,
    alpha: f64,
    gf2: f64,
    gf3: f64,
    gf4: f64,
}

/// What the evaluation at [`Search::p`] is for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Phase {
    /// The upper end `2/ē` of the first bracket.
    Start,
    /// Halving `r1`.
    Halve,
    /// Doubling `r3`.
    Double,
    /// The first interior point `r3` of the golden section.
    FirstR3,
    /// The first interior point `r4`.
    FirstR4,
    /// A new `r3`.
    R3,
    /// A new `r4`.
    R4,
    /// The fit at the chosen parameter.
    Fit,
    /// The last evaluation was the fit.
    Finished,
}

impl Search {
    const GOLDEN: f64 = 1.618033983;

    fn new(smoothing: Smoothing, el: f64) -> Self {
        let mut s = Search {
            phase: Phase::Start,
            p: 0.0,
            r1: 1.0 / el,
            r2: 0.0,
            r3: 0.0,
            r4: 0.0,
            alpha: 0.0,
            gf2: 0.0,
            gf3: 0.0,
            gf4: 0.0,
        };
        if let Smoothing::Parameter(p) = smoothing {
            s.ask(Phase::Fit, p);
        } else {
            s.r2 = s.r1 * 2.0;
            s.ask(Phase::Start, s.r2);
        }
        s
    }

    fn finished(&self) -> bool {
        self.phase == Phase::Finished
    }

    fn ask(&mut self, phase: Phase, p: f64) -> bool {
        self.phase = phase;
        self.p = p;
        false
    }

    /// Fits at `p`; the evaluation just made is that fit if it was at `p` (the result is the
    /// same bits).
    fn fit_at(&mut self, p: f64) -> bool {
        if p.to_bits() == self.p.to_bits() {
            self.phase = Phase::Finished;
            true
        } else {
            self.ask(Phase::Fit, p)
        }
    }

    /// Takes the criterion `gf` and the reported parameter of the evaluation at [`Search::p`];
    /// true when that evaluation is the fit.
    fn advance(&mut self, gf: f64, reported: f64) -> bool {
        match self.phase {
            Phase::Start => {
                self.gf2 = gf;
                self.ask(Phase::Halve, self.r1)
            }
            Phase::Halve => {
                if gf > self.gf2 {
                    self.r3 = self.r2 * 2.0;
                    self.ask(Phase::Double, self.r3)
                } else if reported <= 0.0 {
                    self.fit_at(self.r1)
                } else {
                    self.r2 = self.r1;
                    self.gf2 = gf;
                    self.r1 /= 2.0;
                    self.ask(Phase::Halve, self.r1)
                }
            }
            Phase::Double => {
                if gf > self.gf2 {
                    self.r2 = self.r3;
                    self.alpha = (self.r2 - self.r1) / Self::GOLDEN;
                    self.r4 = self.r1 + self.alpha;
                    self.r3 = self.r2 - self.alpha;
                    self.ask(Phase::FirstR3, self.r3)
                // GCVSPL's bound 999999999999999.88, i.e. this binary64 value
                } else if reported >= 999_999_999_999_999.9 {
                    self.fit_at(self.r1)
                } else {
                    // (GCVSPL also moves r2 up here; it is reset before it is read)
                    self.gf2 = gf;
                    self.r3 *= 2.0;
                    self.ask(Phase::Double, self.r3)
                }
            }
            Phase::FirstR3 => {
                self.gf3 = gf;
                self.ask(Phase::FirstR4, self.r4)
            }
            Phase::FirstR4 | Phase::R4 => {
                self.gf4 = gf;
                self.golden_step()
            }
            Phase::R3 => {
                self.gf3 = gf;
                self.golden_step()
            }
            Phase::Fit | Phase::Finished => {
                self.phase = Phase::Finished;
                true
            }
        }
    }

    fn golden_step(&mut self) -> bool {
        let converged = |r1: f64, r2: f64| {
            let err = (r2 - r1) / (r1 + r2);
            err * err + 1.0 == 1.0 || err <= 1e-6
        };
        if self.gf3 <= self.gf4 {
            self.r2 = self.r4;
            if converged(self.r1, self.r2) {
                return self.fit_at((self.r1 + self.r2) / 2.0);
            }
            self.r4 = self.r3;
            self.gf4 = self.gf3;
            self.alpha /= Self::GOLDEN;
            self.r3 = self.r2 - self.alpha;
            self.ask(Phase::R3, self.r3)
        } else {
            self.r1 = self.r3;
            if converged(self.r1, self.r2) {
                return self.fit_at((self.r1 + self.r2) / 2.0);
            }
            self.r3 = self.r4;
            self.gf3 = self.gf4;
            self.alpha /= Self::GOLDEN;
            self.r4 = self.r1 + self.alpha;
            self.ask(Phase::R4, self.r4)
        }
    }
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

/// `B + p·E` on the band, row `i` of `band` holding E(−M..M, i) (`W = 2M + 1`, `BW = 2M − 1`).
/// The entries outside the matrix are 0 in both `b` and `we`, and so here.
fn assemble<const M: usize, const W: usize, const BW: usize>(
    band: &mut [[f64; W]],
    b: &[[f64; BW]],
    we: &[[f64; W]],
    dp: f64,
) {
    for ((row, b), e) in band.iter_mut().zip(b).zip(we) {
        row[0] = dp * e[0];
        for l in 1..W - 1 {
            row[l] = b[l - 1] + dp * e[l];
        }
        row[W - 1] = dp * e[W - 1];
    }
}

/// In-place LU decomposition of a band matrix E(−M..M, n) without pivoting (GCVSPL's BANDET).
fn band_decompose<const M: usize, const W: usize>(e: &mut [[f64; W]]) {
    let n = e.len();
    for i in 0..n {
        let (mi, lm) = (M.min(i), M.min(n - 1 - i));
        if mi == M && lm == M {
            // away from the ends: the loop bounds are constants
            decompose_row::<M, W>(e, i, M, M);
        } else {
            decompose_row::<M, W>(e, i, mi, lm);
        }
    }
}

/// Row `i` (0-based) of [`band_decompose`], `mi` = min(M, i), `lm` = min(M, n − 1 − i).
#[inline(always)]
fn decompose_row<const M: usize, const W: usize>(
    e: &mut [[f64; W]],
    i: usize,
    mi: usize,
    lm: usize,
) {
    let mut di = e[i][M];
    for k in 1..=mi {
        di -= e[i][M - k] * e[i - k][M + k];
    }
    e[i][M] = di;
    for l in 1..=lm {
        let mut dl = e[i + l][M - l];
        let km = (M - l).min(mi);
        if km >= 1 {
            let mut du = e[i][M + l];
            for k in 1..=km {
                du -= e[i][M - k] * e[i - k][M + l + k];
                dl -= e[i + l][M - l - k] * e[i - k][M + k];
            }
            e[i][M + l] = du;
        }
        e[i + l][M - l] = dl / di;
    }
}

/// Solves `E c = y` with the decomposed band matrix for `L` right-hand sides at once
/// (GCVSPL's BANSOL per column).
fn band_solve<const M: usize, const W: usize, const L: usize>(
    e: &[[f64; W]],
    y: &[[f64; L]],
    c: &mut [[f64; L]],
) {
    let n = e.len();
    c[0] = y[0];
    for i in 1..n {
        if i >= M {
            forward_row::<M, W, L>(e, y, c, i, M);
        } else {
            forward_row::<M, W, L>(e, y, c, i, i);
        }
    }
    let d = e[n - 1][M];
    for v in &mut c[n - 1] {
        *v /= d;
    }
    for i in (0..n - 1).rev() {
        if n - 1 - i >= M {
            backward_row::<M, W, L>(e, c, i, M);
        } else {
            backward_row::<M, W, L>(e, c, i, n - 1 - i);
        }
    }
}

/// Forward substitution for row `i`, `mi` = min(M, i).
#[inline(always)]
fn forward_row<const M: usize, const W: usize, const L: usize>(
    e: &[[f64; W]],
    y: &[[f64; L]],
    c: &mut [[f64; L]],
    i: usize,
    mi: usize,
) {
    let mut d = y[i];
    for l in 1..=mi {
        let (f, cl) = (e[i][M - l], c[i - l]);
        for (d, cl) in d.iter_mut().zip(cl) {
            *d -= f * cl;
        }
    }
    c[i] = d;
}

/// Back substitution for row `i`, `mi` = min(M, n − 1 − i).
#[inline(always)]
fn backward_row<const M: usize, const W: usize, const L: usize>(
    e: &[[f64; W]],
    c: &mut [[f64; L]],
    i: usize,
    mi: usize,
) {
    let mut d = c[i];
    for l in 1..=mi {
        let (f, cl) = (e[i][M + l], c[i + l]);
        for (d, cl) in d.iter_mut().zip(cl) {
            *d -= f * cl;
        }
    }
    let p = e[i][M];
    for (c, d) in c[i].iter_mut().zip(d) {
        *c = d / p;
    }
}

/// `Σ (yᵢ − s(xᵢ))² / n` per column, `s(xᵢ) = Σₗ B(l, i) c_{i+l}` (SPLC's residual).
fn mean_squared_residual<const M: usize, const BW: usize, const L: usize>(
    b: &[[f64; BW]],
    y: &[[f64; L]],
    c: &[[f64; L]],
) -> [f64; L] {
    let n = b.len();
    let mut esn = [0.0; L];
    for i in 0..n {
        let (km, kp) = ((M - 1).min(i), (M - 1).min(n - 1 - i));
        if km == M - 1 && kp == M - 1 {
            residual_row::<M, BW, L>(b, y, c, &mut esn, i, M - 1, M - 1);
        } else {
            residual_row::<M, BW, L>(b, y, c, &mut esn, i, km, kp);
        }
    }
    for v in &mut esn {
        *v /= n as f64;
    }
    esn
}

/// Row `i` of [`mean_squared_residual`], the basis band clipped to `i − km ..= i + kp`.
#[inline(always)]
fn residual_row<const M: usize, const BW: usize, const L: usize>(
    b: &[[f64; BW]],
    y: &[[f64; L]],
    c: &[[f64; L]],
    esn: &mut [f64; L],
    i: usize,
    km: usize,
    kp: usize,
) {
    let mut dt = y[i].map(|v| -v);
    for k in (i - km)..=(i + kp) {
        let (f, ck) = (b[i][k + M - 1 - i], c[k]);
        for (dt, ck) in dt.iter_mut().zip(ck) {
            *dt += f * ck;
        }
    }
    for (s, dt) in esn.iter_mut().zip(dt) {
        *s += dt * dt;
    }
}

/// Central band of the inverse of the decomposed matrix `e` (flat, overwritten) and
/// `trace(B·E⁻¹)` with `b` = the penalty band (GCVSPL's TRINV).
fn band_trace_inverse<const M: usize>(b: &[f64], e: &mut [f64], n: isize) -> f64 {
    let m = M as isize;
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
        let columns: Vec<Vec<f64>> = (0..storage.ncol())
            .map(|j| storage.column(j).collect())
            .collect();
        let columns: Vec<&[f64]> = columns.iter().map(Vec::as_slice).collect();
        let splines = basis.fit_columns(&columns, Smoothing::ErrorVariance(0.0), |j| {
            format!("{what} column `{}`", storage.labels()[j])
        })?;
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
