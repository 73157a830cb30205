//! Four-lane `f64` arithmetic for the batch kernels of [`crate::MuscleSet`], with an
//! exponential and a natural logarithm of all four lanes at once.
//!
//! A lane vector is a plain array, and every operation is one branch-free loop over the
//! lanes, inlined into the caller. Run inside [`pulp::Arch::dispatch`] (AVX2 + FMA on x86-64
//! when the processor has them) each loop becomes one vector instruction; elsewhere it is
//! scalar code computing the same thing. The fused multiply–adds of the polynomials are
//! written as [`f64::mul_add`], which rounds once on every target (in hardware or in
//! software), so the results do not depend on the instruction set.
//!
//! Why own kernels: `std`'s `exp`/`ln` call the platform's libm once per value, which keeps
//! the compiler from vectorising anything around them; they were 40 % of a De Groote
//! rigid-tendon force (bench `muscle/floor/4exp_1ln_1000`). [`F64s::exp`] and [`F64s::ln`]
//! are within 1 ulp of `std` on the dense sweeps of the tests below (≈ 0.5 ulp of the
//! exact value, plus std's own rounding).

use std::ops::{Add, Div, Mul, Neg, Sub};

/// Lanes per vector: one AVX2 register of `f64`.
pub(crate) const LANES: usize = 4;

/// Four `f64` lanes.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct F64s(pub(crate) [f64; LANES]);

macro_rules! lane_op {
    ($trait:ident, $method:ident, $op:tt) => {
        impl $trait for F64s {
            type Output = Self;
            #[inline(always)]
            fn $method(self, rhs: Self) -> Self {
                let mut out = self.0;
                for (o, r) in out.iter_mut().zip(rhs.0) {
                    *o $op r;
                }
                Self(out)
            }
        }
    };
}
lane_op!(Add, add, +=);
lane_op!(Sub, sub, -=);
lane_op!(Mul, mul, *=);
lane_op!(Div, div, /=);

impl Neg for F64s {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        self.map(|x| -x)
    }
}

/// 1.5·2⁵²: for |y| < 2⁵¹, `(y + SHIFTER) − SHIFTER` is y rounded to the nearest integer,
/// and the low bits of `y + SHIFTER` hold that integer in two's complement.
const SHIFTER: f64 = 6_755_399_441_055_744.0;
/// 2⁵², whose bit pattern ORed with a small integer n is the double 2⁵² + n.
const TWO_52: f64 = 4_503_599_627_370_496.0;
/// ln 2 = LN2_HI + LN2_LO, with LN2_HI carrying 32 significant bits so that k·LN2_HI is exact
/// for every exponent |k| < 2¹¹.
const LN2_HI: f64 = f64::from_bits(0x3fe6_2e42_fee0_0000);
const LN2_LO: f64 = f64::from_bits(0x3dea_39ef_3579_3c76);
/// Bit pattern of √½ (biased exponent 1022): the logarithm reduces its argument to
/// [√½, √2).
const SQRT_HALF_BITS: u64 = 0x3fe6_a09e_667f_3bcd;
/// Significand field of an `f64`.
const SIGNIFICAND: u64 = (1 << 52) - 1;
/// Arguments above which exp overflows in this kernel (709·log₂e < 1023, so 2ᵏ is a normal
/// number), and below which it returns 0 (exp(−708) ≈ 3.3e−308 is still normal).
const EXP_MAX: f64 = 709.0;
const EXP_MIN: f64 = -708.0;

/// 1/j! for j = 13 down to 2: expm1(r) = r + r²·Σ_{j≥2} r^{j−2}/j!.
const EXPM1_TAIL: [f64; 12] = [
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
    0.5,
];

/// 2/(2k + 1) for k = 10 down to 1: ln(1 + f) = 2s + s·Σ_{k≥1} 2s^{2k}/(2k + 1),
/// s = f/(2 + f).
const ATANH_TAIL: [f64; 10] = [
    2.0 / 21.0,
    2.0 / 19.0,
    2.0 / 17.0,
    2.0 / 15.0,
    2.0 / 13.0,
    2.0 / 11.0,
    2.0 / 9.0,
    2.0 / 7.0,
    2.0 / 5.0,
    2.0 / 3.0,
];

impl F64s {
    /// Every lane `value`.
    #[inline(always)]
    pub(crate) fn splat(value: f64) -> Self {
        Self([value; LANES])
    }

    /// Lanes `column[index[j]]`.
    #[inline(always)]
    pub(crate) fn gather(column: &[f64], index: &[usize; LANES]) -> Self {
        let mut out = [0.0; LANES];
        for (o, &i) in out.iter_mut().zip(index) {
            *o = column[i];
        }
        Self(out)
    }

    /// Lanes `column[start..start + LANES]`.
    #[inline(always)]
    pub(crate) fn load(column: &[f64], start: usize) -> Self {
        let mut out = [0.0; LANES];
        out.copy_from_slice(&column[start..start + LANES]);
        Self(out)
    }

    /// `f` of every lane (a plain loop: `array::map` is not inlined, and code outside the
    /// dispatcher's context is compiled without the vector instructions).
    #[inline(always)]
    pub(crate) fn map(self, f: impl Fn(f64) -> f64) -> Self {
        let mut out = self.0;
        for o in &mut out {
            *o = f(*o);
        }
        Self(out)
    }

    /// Lane-wise √.
    #[inline(always)]
    pub(crate) fn sqrt(self) -> Self {
        self.map(f64::sqrt)
    }

    /// Lane-wise `self·a + b`, rounded once.
    #[inline(always)]
    pub(crate) fn mul_add(self, a: Self, b: Self) -> Self {
        let mut out = self.0;
        for ((o, a), b) in out.iter_mut().zip(a.0).zip(b.0) {
            *o = o.mul_add(a, b);
        }
        Self(out)
    }

    /// Horner's rule with fused multiply–adds: Σ cᵢ·x^{n−1−i}, coefficients from the
    /// highest power down.
    #[inline(always)]
    fn horner(self, coefficients: &[f64]) -> Self {
        let mut p = Self::splat(coefficients[0]);
        for &c in &coefficients[1..] {
            p = p.mul_add(self, Self::splat(c));
        }
        p
    }

    /// Lanes of `if key < threshold { below } else { self }` (false for NaN keys).
    #[inline(always)]
    pub(crate) fn where_below(self, key: Self, threshold: f64, below: Self) -> Self {
        let mut out = self.0;
        for ((o, k), b) in out.iter_mut().zip(key.0).zip(below.0) {
            if k < threshold {
                *o = b;
            }
        }
        Self(out)
    }

    /// Lanes of `if key > threshold { above } else { self }` (false for NaN keys).
    #[inline(always)]
    fn where_above(self, key: Self, threshold: f64, above: Self) -> Self {
        let mut out = self.0;
        for ((o, k), a) in out.iter_mut().zip(key.0).zip(above.0) {
            if k > threshold {
                *o = a;
            }
        }
        Self(out)
    }

    /// Lanes of `if key == value { equal } else { self }`.
    #[inline(always)]
    fn where_equal(self, key: Self, value: f64, equal: f64) -> Self {
        let mut out = self.0;
        for (o, k) in out.iter_mut().zip(key.0) {
            if k == value {
                *o = equal;
            }
        }
        Self(out)
    }

    /// Lanes of `if key >= 0 { self } else { NaN }` (NaN keys give NaN).
    #[inline(always)]
    fn nan_unless_non_negative(self, key: Self) -> Self {
        let mut out = self.0;
        for (o, k) in out.iter_mut().zip(key.0) {
            if k < 0.0 || k.is_nan() {
                *o = f64::NAN;
            }
        }
        Self(out)
    }

    /// 2ᵏ from `k + SHIFTER` (k an integer in [−1022, 1023]): the low 12 bits of the
    /// significand hold k in two's complement, shifted into the exponent field and biased.
    #[inline(always)]
    fn exp2_of_shifted(self) -> Self {
        let mut out = self.0;
        for o in &mut out {
            *o = f64::from_bits((o.to_bits() << 52).wrapping_add(1023 << 52));
        }
        Self(out)
    }

    /// (m, e + 1022) with x = 2ᵉ·m, m ∈ [√½, √2), for positive normal x: subtracting √½'s
    /// significand from the bits borrows from the exponent exactly when the significand is
    /// below √½'s, i.e. when m would otherwise land in [√½/2, √½). The biased exponent
    /// (≤ 2046) becomes a double through the bits of 2⁵² + n.
    #[inline(always)]
    fn split_at_sqrt_half(self) -> (Self, Self) {
        let mut m = self.0;
        let mut e = self.0;
        for (m, e) in m.iter_mut().zip(&mut e) {
            let shifted = m.to_bits().wrapping_sub(SQRT_HALF_BITS & SIGNIFICAND);
            *m = f64::from_bits((shifted & SIGNIFICAND) + SQRT_HALF_BITS);
            *e = f64::from_bits(TWO_52.to_bits() | (shifted >> 52)) - TWO_52;
        }
        (Self(m), Self(e))
    }

    /// Lane-wise eˣ, within 1 ulp of `std` (tests). Arguments below −708 give 0 (the
    /// exact value is below 3.3e−308) and above 709 give +∞ (the exact value is above
    /// 8.2e307); NaN stays NaN.
    #[inline(always)]
    pub(crate) fn exp(self) -> Self {
        let splat = Self::splat;
        // x = k·ln 2 + r, |r| ≤ ln 2/2 (Cody–Waite: k·LN2_HI is exact, so is x − k·LN2_HI);
        // outside [EXP_MIN, EXP_MAX] (where 2ᵏ would not be normal) the result is replaced
        // at the end; NaN stays NaN through r
        let x = self;
        let shifted = x.mul_add(splat(std::f64::consts::LOG2_E), splat(SHIFTER));
        let minus_k = splat(SHIFTER) - shifted;
        let r = minus_k.mul_add(splat(LN2_LO), minus_k.mul_add(splat(LN2_HI), x));
        // truncation after r¹³/13!: the next term is below r¹⁴/14! ≤ 4.1e−18 (0.03 ulp of
        // eʳ ≥ 1/√2)
        let expm1 = (r * r).mul_add(r.horner(&EXPM1_TAIL), r);
        let scale = shifted.exp2_of_shifted();
        expm1
            .mul_add(scale, scale)
            .where_above(self, EXP_MAX, splat(f64::INFINITY))
            .where_below(self, EXP_MIN, splat(0.0))
    }

    /// Lane-wise ln x, within 1 ulp of `std` (tests): −∞ at 0, +∞ at +∞, NaN below 0 and
    /// for NaN; subnormal arguments included.
    #[inline(always)]
    pub(crate) fn ln(self) -> Self {
        let splat = Self::splat;
        // subnormals: scale by 2⁵⁴ first
        let scaled = self.where_below(
            self,
            f64::MIN_POSITIVE,
            self * splat(18_014_398_509_481_984.0),
        );
        let bias = splat(1022.0).where_below(self, f64::MIN_POSITIVE, splat(1022.0 + 54.0));
        let (m, biased) = scaled.split_at_sqrt_half();
        let e = biased - bias;
        // ln m = ln(1 + f) = f − s·(f − R), s = f/(2 + f), R = Σ_{k≥1} 2s^{2k}/(2k + 1);
        // f = m − 1 is exact; |s| ≤ 0.1716, truncation after s²⁰: below s²²·2/23 relative to
        // 2s, 6e−19
        let f = m - splat(1.0);
        let s = f / (splat(2.0) + f);
        let w = s * s;
        let tail = w * w.horner(&ATANH_TAIL);
        let low = e.mul_add(splat(LN2_LO), -(s * (f - tail)));
        e.mul_add(splat(LN2_HI), f + low)
            .where_equal(self, f64::INFINITY, f64::INFINITY)
            .where_equal(self, 0.0, f64::NEG_INFINITY)
            .nan_unless_non_negative(self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Distance in units in the last place between two finite doubles of the same sign
    /// (0 for equal values, including equal infinities).
    fn ulps(a: f64, b: f64) -> u64 {
        if a == b {
            return 0;
        }
        assert!(
            a.is_finite() && b.is_finite() && a.is_sign_positive() == b.is_sign_positive(),
            "{a} vs {b}"
        );
        a.to_bits().abs_diff(b.to_bits())
    }

    fn max_ulps(xs: impl Iterator<Item = f64>, ours: fn(F64s) -> F64s, std: fn(f64) -> f64) -> u64 {
        let mut worst = 0;
        let xs: Vec<f64> = xs.collect();
        for chunk in xs.chunks(LANES) {
            let mut lanes = [chunk[0]; LANES];
            lanes[..chunk.len()].copy_from_slice(chunk);
            let got = ours(F64s(lanes));
            for (&x, &y) in chunk.iter().zip(&got.0) {
                let d = ulps(y, std(x));
                assert!(d <= 1, "{x}: {y} vs std {}", std(x));
                worst = worst.max(d);
            }
        }
        worst
    }

    /// A deterministic stream of 64-bit values (SplitMix64).
    fn bits(n: usize, mut state: u64) -> impl Iterator<Item = u64> {
        (0..n).map(move |_| {
            state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = state;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            z ^ (z >> 31)
        })
    }

    // the kernels round near the exact value (≤ ~0.5 ulp from the truncated series and the
    // final rounding); std's libm is within 0.5–1 ulp too, so the two may differ by 1 ulp
    // where the exact value lies near a rounding boundary, never more
    #[test]
    fn exp_within_one_ulp_of_std() {
        // 2·10⁶ points uniformly over the normal range, 10⁶ around 0 (|r| small, k = 0 and
        // ±1) and every integer multiple of ln 2/64 (reduction boundaries)
        let dense = (0..2_000_000).map(|i| EXP_MIN + (EXP_MAX - EXP_MIN) * f64::from(i) / 2e6);
        let small = (0..1_000_000).map(|i| (f64::from(i) - 5e5) * 1e-6);
        let boundaries = (-65_000..65_000).map(|i| f64::from(i) * std::f64::consts::LN_2 / 64.0);
        let random = bits(1_000_000, 1).map(|b| {
            // uniform in [EXP_MIN, EXP_MAX]
            EXP_MIN + (EXP_MAX - EXP_MIN) * (b >> 11) as f64 / (1u64 << 53) as f64
        });
        let worst = max_ulps(
            dense.chain(small).chain(boundaries).chain(random),
            F64s::exp,
            f64::exp,
        );
        assert!(worst <= 1);
        // limits
        let edge = F64s([EXP_MAX + 1e-9, EXP_MIN - 1e-9, f64::NAN, -1e300]).exp();
        assert_eq!(edge.0[0], f64::INFINITY);
        assert_eq!(edge.0[1], 0.0);
        assert!(edge.0[2].is_nan());
        assert_eq!(edge.0[3], 0.0);
        let edge = F64s([EXP_MAX, EXP_MIN, 0.0, -0.0]).exp();
        assert!(ulps(edge.0[0], EXP_MAX.exp()) <= 1 && ulps(edge.0[1], EXP_MIN.exp()) <= 1);
        assert_eq!((edge.0[2], edge.0[3]), (1.0, 1.0));
    }

    #[test]
    fn ln_within_one_ulp_of_std() {
        // every binade of the positive doubles (subnormals included) at 200 points, 10⁶
        // points on [0.5, 2] (the reduced range, where ln x → 0 at 1), 10⁶ within 1e−6 of
        // 1, and 10⁶ random positive bit patterns
        let binades = (-1074..1024)
            .flat_map(|e| (0..200).map(move |i| 2f64.powi(e) * (1.0 + f64::from(i) / 200.0)));
        let reduced = (0..1_000_000).map(|i| 0.5 + 1.5 * f64::from(i) / 1e6);
        let near_one = (0..1_000_000).map(|i| 1.0 + (f64::from(i) - 5e5) * 2e-12);
        let random = bits(1_000_000, 2)
            .map(|b| f64::from_bits(b >> 1))
            .filter(|x| x.is_finite() && *x > 0.0);
        let worst = max_ulps(
            binades
                .filter(|x| *x > 0.0 && x.is_finite())
                .chain(reduced)
                .chain(near_one)
                .chain(random),
            F64s::ln,
            f64::ln,
        );
        assert!(worst <= 1);
        let edge = F64s([0.0, -1.0, f64::INFINITY, f64::NAN]).ln();
        assert_eq!(edge.0[0], f64::NEG_INFINITY);
        assert!(edge.0[1].is_nan());
        assert_eq!(edge.0[2], f64::INFINITY);
        assert!(edge.0[3].is_nan());
        assert_eq!(F64s::splat(1.0).ln().0[0], 0.0);
        assert_eq!(
            F64s::splat(f64::MIN_POSITIVE / 8.0).ln().0[0],
            (f64::MIN_POSITIVE / 8.0).ln()
        );
    }

    // the lane operations run under the dispatcher give the same bits as outside it
    #[test]
    fn dispatched_kernels_equal_the_plain_ones() {
        struct Run<'a>(&'a [f64]);
        impl pulp::WithSimd for Run<'_> {
            type Output = Vec<f64>;
            #[inline(always)]
            fn with_simd<S: pulp::Simd>(self, _: S) -> Vec<f64> {
                self.0
                    .chunks_exact(LANES)
                    .flat_map(|c| {
                        let x = F64s::load(c, 0);
                        let y = x.exp() + (x * x + F64s::splat(1.0)).ln();
                        y.0
                    })
                    .collect()
            }
        }
        let xs: Vec<f64> = (0..4096).map(|i| f64::from(i) * 0.01 - 20.0).collect();
        let dispatched = pulp::Arch::new().dispatch(Run(&xs));
        let plain: Vec<f64> = xs
            .chunks_exact(LANES)
            .flat_map(|c| {
                let x = F64s::load(c, 0);
                (x.exp() + (x * x + F64s::splat(1.0)).ln()).0
            })
            .collect();
        assert_eq!(dispatched, plain);
    }
}
