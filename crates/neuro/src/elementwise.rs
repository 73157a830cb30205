//! Vectorised element-wise kernels: `tanh` and `exp` accurate to a few ulp, and the FastICA
//! contrasts built on them.
//!
//! Why not `f64::tanh`: the platform's libm is called once per element (no SIMD), and after
//! faer's AVX-512 products the legacy-SSE code of glibc's `tanh` runs ~20× slower (measured:
//! 25 M calls 0.27 s of CPU before a 1190 × 1190 product, 5.5 s after), which made `tanh`
//! 65 % of a 94-component FastICA. These kernels are branch-free scalar code that the
//! compiler vectorises inside [`pulp::Arch::dispatch`] (AVX2/AVX-512 when present, with the
//! same operations and rounding on every instruction set: no fused multiply–add, fixed
//! summation order), so results do not depend on the machine's SIMD width.

/// `1.5 · 2⁵²`: adding and subtracting it rounds an f64 of magnitude < 2⁵¹ to the nearest
/// integer, which is then readable from the low mantissa bits.
const SHIFTER: f64 = 6_755_399_441_055_744.0;
/// `ln 2` split (fdlibm) so that `k · LN2_HI` is exact for |k| < 2¹¹.
const LN2_HI: f64 = f64::from_bits(0x3fe6_2e42_fee0_0000);
const LN2_LO: f64 = f64::from_bits(0x3dea_39ef_3579_3c76);
/// `1/(j+2)!` for j = 11 down to 0 (Horner order).
const EXPM1_COEFFICIENTS: [f64; 12] = [
    1.0 / 6_227_020_800.0,
    1.0 / 479_001_600.0,
    1.0 / 39_916_800.0,
    1.0 / 3_628_800.0,
    1.0 / 362_880.0,
    1.0 / 40_320.0,
    1.0 / 5_040.0,
    1.0 / 720.0,
    1.0 / 120.0,
    1.0 / 24.0,
    1.0 / 6.0,
    1.0 / 2.0,
];
/// Lanes of the independent partial sums (one AVX-512 register).
const LANES: usize = 8;

/// `(2^k, expm1(r))` with `y = k ln 2 + r`, |r| ≤ ln 2 / 2, for `y` in [−708, 708].
#[inline(always)]
fn reduce(y: f64) -> (f64, f64) {
    let t = y * std::f64::consts::LOG2_E + SHIFTER;
    let k = t - SHIFTER;
    // the low bits of t hold k in two's complement; k + 1023 ∈ [1, 2046] is the exponent of 2^k
    let scale = f64::from_bits(t.to_bits().wrapping_add(1023) << 52);
    let r = (y - k * LN2_HI) - k * LN2_LO;
    // expm1(r) = r + r² Σ_{j≥0} r^j/(j+2)!, truncated after r^13/13!: error < 1e-17·|r|
    let mut q = EXPM1_COEFFICIENTS[0];
    for c in &EXPM1_COEFFICIENTS[1..] {
        q = q * r + c;
    }
    (scale, r + (r * r) * q)
}

/// `tanh(x)` within 4 ulp (NaN stays NaN).
#[inline(always)]
pub(crate) fn tanh(x: f64) -> f64 {
    // tanh|x| = −e/(e + 2) with e = expm1(−2|x|) ∈ (−1, 0]: no cancellation for small |x|;
    // tanh(20) rounds to 1, so larger |x| are clamped (a NaN fails the test and stays NaN)
    let a = x.abs();
    let a = if a > 20.0 { 20.0 } else { a };
    let (scale, p) = reduce(-2.0 * a);
    // expm1(y) = 2^k (expm1(r) + 1) − 1, with 2^k − 1 exact
    let e = scale * p + (scale - 1.0);
    (-e / (e + 2.0)).copysign(x)
}

/// `exp(y)` for y ≤ 0 within 2 ulp; 0 below −708 (where exp(y) < 4e-308).
#[inline(always)]
pub(crate) fn exp_nonpositive(y: f64) -> f64 {
    let underflow = y < -708.0;
    let (scale, p) = reduce(if underflow { 0.0 } else { y });
    if underflow { 0.0 } else { scale * p + scale }
}

/// The logistic function `1/(1 + e^{−x})` within 4 ulp (NaN stays NaN).
#[inline(always)]
pub(crate) fn sigmoid(x: f64) -> f64 {
    // with e = exp(−|x|) ∈ (0, 1]: 1/(1 + e) for x ≥ 0, e/(1 + e) for x < 0 (no overflow)
    let e = exp_nonpositive(-x.abs());
    let num = if x < 0.0 { e } else { 1.0 };
    num / (1.0 + e)
}

/// Applies `f` to every element of `u` in place and returns the sum of the second output,
/// summed in [`LANES`] fixed partial sums so that the loop vectorises.
#[inline(always)]
fn map_and_sum(u: &mut [f64], f: impl Fn(f64) -> (f64, f64) + Copy) -> f64 {
    let mut acc = [0.0; LANES];
    let mut chunks = u.chunks_exact_mut(LANES);
    for chunk in &mut chunks {
        for (x, a) in chunk.iter_mut().zip(acc.iter_mut()) {
            let (g, dg) = f(*x);
            *x = g;
            *a += dg;
        }
    }
    for (x, a) in chunks.into_remainder().iter_mut().zip(acc.iter_mut()) {
        let (g, dg) = f(*x);
        *x = g;
        *a += dg;
    }
    acc.iter().sum()
}

/// The element-wise operations, run by [`Kernel`] under the best instruction set.
#[derive(Clone, Copy)]
enum Op {
    /// `u ← tanh(αu)`, returns `Σ α(1 − tanh²(αu))`.
    LogCosh(f64),
    /// `u ← u exp(−u²/2)`, returns `Σ (1 − u²) exp(−u²/2)`.
    Exp,
    /// `u ← u³`, returns `Σ 3u²`.
    Cube,
    /// `u ← tanh(u)`, returns 0.
    Tanh,
    /// `u ← 1/(1 + e^{−u})`, returns 0.
    Sigmoid,
}

struct Kernel<'a> {
    u: &'a mut [f64],
    op: Op,
}

impl pulp::WithSimd for Kernel<'_> {
    type Output = f64;

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) -> f64 {
        match self.op {
            Op::LogCosh(alpha) => map_and_sum(self.u, |x| {
                let t = tanh(alpha * x);
                (t, alpha * (1.0 - t * t))
            }),
            Op::Exp => map_and_sum(self.u, |x| {
                let x2 = x * x;
                let e = exp_nonpositive(-0.5 * x2);
                (x * e, (1.0 - x2) * e)
            }),
            Op::Cube => map_and_sum(self.u, |x| {
                let x2 = x * x;
                (x * x2, 3.0 * x2)
            }),
            Op::Tanh => {
                self.u.iter_mut().for_each(|x| *x = tanh(*x));
                0.0
            }
            Op::Sigmoid => {
                self.u.iter_mut().for_each(|x| *x = sigmoid(*x));
                0.0
            }
        }
    }
}

fn run(u: &mut [f64], op: Op) -> f64 {
    pulp::Arch::new().dispatch(Kernel { u, op })
}

/// `u ← tanh(αu)`, returns `Σ α(1 − tanh²(αu))` (the logcosh contrast's `g` and `Σ g′`).
pub(crate) fn logcosh_in_place(u: &mut [f64], alpha: f64) -> f64 {
    run(u, Op::LogCosh(alpha))
}

/// `u ← u exp(−u²/2)`, returns `Σ (1 − u²) exp(−u²/2)`.
pub(crate) fn exp_contrast_in_place(u: &mut [f64]) -> f64 {
    run(u, Op::Exp)
}

/// `u ← u³`, returns `Σ 3u²`.
pub(crate) fn cube_in_place(u: &mut [f64]) -> f64 {
    run(u, Op::Cube)
}

/// `u ← tanh(u)` in place.
pub(crate) fn tanh_in_place(u: &mut [f64]) {
    run(u, Op::Tanh);
}

/// `u ← 1/(1 + e^{−u})` in place.
pub(crate) fn sigmoid_in_place(u: &mut [f64]) {
    run(u, Op::Sigmoid);
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ulps(a: f64, b: f64) -> f64 {
        if a == b {
            return 0.0;
        }
        // distance in units of the spacing at the larger magnitude (handles both signs)
        let m = a.abs().max(b.abs()).max(f64::MIN_POSITIVE);
        (a - b).abs() / (m * f64::EPSILON)
    }

    /// Points from 1e-300 to 40 in both signs, log-spaced and dense around the kernel's
    /// branch points (the polynomial's |r| = ln 2 / 2 boundaries sit at every multiple of
    /// ln 2 / 4 in x).
    fn points() -> Vec<f64> {
        let mut xs = vec![0.0, -0.0, 20.0, 19.06, 1e-308, 5e-324];
        let m = 200_000;
        for i in 0..m {
            let t = i as f64 / m as f64;
            let x = 10f64.powf(-300.0 + 301.6 * t);
            xs.push(x);
            xs.push(-x);
            xs.push(-25.0 + 50.0 * t);
        }
        xs
    }

    /// Against the platform libm (≤ 1 ulp): within 4 ulp, so ≤ 5 ulp of the exact value.
    #[test]
    fn tanh_matches_libm() {
        let mut worst: f64 = 0.0;
        for x in points() {
            let e = ulps(tanh(x), x.tanh());
            worst = worst.max(e);
            assert!(
                e <= 4.0,
                "tanh({x:e}) = {} vs {} ({e} ulp)",
                tanh(x),
                x.tanh()
            );
        }
        assert!(tanh(f64::NAN).is_nan());
        assert_eq!(tanh(f64::INFINITY), 1.0);
        assert_eq!(tanh(f64::NEG_INFINITY), -1.0);
        assert!(tanh(-0.0).is_sign_negative());
        let mut v: Vec<f64> = points();
        let reference: Vec<f64> = v.iter().map(|x| tanh(*x)).collect();
        tanh_in_place(&mut v);
        assert_eq!(
            v, reference,
            "dispatched kernel equals the scalar one bit for bit"
        );
        assert!(worst > 0.0);
    }

    #[test]
    fn exp_matches_libm() {
        for i in 0..=200_000 {
            let y = -750.0 * (i as f64 / 200_000.0).powi(3);
            let (ours, reference) = (exp_nonpositive(y), y.exp());
            if y < -708.0 {
                assert!(ours == 0.0 && reference < 4e-308);
            } else {
                assert!(
                    ulps(ours, reference) <= 2.0,
                    "exp({y}) = {ours} vs {reference}"
                );
            }
        }
        assert_eq!(exp_nonpositive(0.0), 1.0);
        assert!(exp_nonpositive(f64::NAN).is_nan());
    }

    #[test]
    fn sigmoid_matches_libm() {
        for x in points() {
            // the reference formula itself rounds three times (≤ 2.5 ulp); below 1e-300 ours
            // flushes exp to 0 (absolute error < 1e-300)
            let reference = 1.0 / (1.0 + (-x).exp());
            if reference > 1e-300 {
                let e = ulps(sigmoid(x), reference);
                assert!(
                    e <= 6.0,
                    "sigmoid({x:e}) = {} vs {reference} ({e} ulp)",
                    sigmoid(x)
                );
            } else {
                assert!(sigmoid(x) < 1e-300);
            }
        }
        assert!(sigmoid(f64::NAN).is_nan());
        let mut v = points();
        let reference: Vec<f64> = v.iter().map(|x| sigmoid(*x)).collect();
        sigmoid_in_place(&mut v);
        assert_eq!(v, reference);
    }

    /// The contrasts' `g` and `Σ g′` equal their closed forms through libm to round-off.
    #[test]
    fn contrasts_match_closed_forms() {
        let u: Vec<f64> = (0..1001).map(|i| (i as f64 - 500.0) * 0.013).collect();
        let n = u.len() as f64;
        for alpha in [1.0, 1.5, 2.0] {
            let mut g = u.clone();
            let s = logcosh_in_place(&mut g, alpha);
            let s_ref: f64 = u
                .iter()
                .map(|x| alpha * (1.0 - (alpha * x).tanh().powi(2)))
                .sum();
            assert!((s - s_ref).abs() < 1e-13 * n, "{s} vs {s_ref}");
            for (gi, x) in g.iter().zip(&u) {
                assert!((gi - (alpha * x).tanh()).abs() < 1e-15);
            }
        }
        let mut g = u.clone();
        let s = exp_contrast_in_place(&mut g);
        let s_ref: f64 = u.iter().map(|x| (1.0 - x * x) * (-x * x / 2.0).exp()).sum();
        assert!((s - s_ref).abs() < 1e-13 * n);
        for (gi, x) in g.iter().zip(&u) {
            assert!((gi - x * (-x * x / 2.0).exp()).abs() < 1e-15);
        }
        let mut g = u.clone();
        let s = cube_in_place(&mut g);
        let s_ref: f64 = u.iter().map(|x| 3.0 * x * x).sum();
        assert!((s - s_ref).abs() < 1e-12 * s_ref);
        for (gi, x) in g.iter().zip(&u) {
            assert!((gi - x * x * x).abs() <= 1e-15 * x.abs().powi(3));
        }
    }
}
