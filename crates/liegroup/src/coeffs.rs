//! Coefficient functions of the SO(3) and SE(3) Jacobians, accurate for every angle.
//!
//! With θ = |φ| and Φ = hat(φ) the Jacobians are polynomials in Φ whose coefficients are
//! ratios like (1 − cos θ)/θ² that cancel catastrophically in double precision for small θ
//! (see `docs/architecture.md`). Each function here evaluates its coefficient to within a
//! few units in the last place for θ ∈ [0, π] — the test against a 120-digit table in
//! `assets/reference/liegroup/coeffs.csv` requires ≤ 4e-16 relative — by a Taylor series in
//! x = θ² (Horner with fused multiply-adds, leading constant split into two doubles) where
//! the closed form cancels, and the closed form where it does not.
//!
//! | function | closed form | used in |
//! |---|---|---|
//! | [`a`] | (1 − cos θ)/θ² | Jl, Jr |
//! | [`b`] | (θ − sin θ)/θ³ | Jl, Jr, SE(3) Q |
//! | [`c`] | 1/θ² − cot(θ/2)/(2θ) | Jl⁻¹, Jr⁻¹ |
//! | [`q1`] | (θ² + 2 cos θ − 2)/(2θ⁴) | SE(3) Q |
//! | [`q2`] | (2θ − 3 sin θ + θ cos θ)/(2θ⁵) | SE(3) Q |
//!
//! The Taylor coefficients are exact rationals rounded to double, printed by
//! `scripts/reference/liegroup_coeffs.py`.

// The series constants are printed with 17 significant digits, one more than f64 holds,
// so that each literal rounds to the nearest double of the exact rational.
#![allow(clippy::excessive_precision)]

/// Taylor coefficients of (1 − cos θ)/θ² in x = θ²: (−1)ᵏ/(2k+2)!.
const A_SERIES: [f64; 16] = [
    5.0e-1,
    -4.1666666666666667e-2,
    1.3888888888888889e-3,
    -2.4801587301587302e-5,
    2.7557319223985891e-7,
    -2.0876756987868099e-9,
    1.1470745597729725e-11,
    -4.7794773323873853e-14,
    1.5619206968586226e-16,
    -4.1103176233121649e-19,
    8.8967913924505733e-22,
    -1.6117375710961183e-24,
    2.4795962632247975e-27,
    -3.2798892370698379e-30,
    3.7699876288159056e-33,
    -3.8003907548547436e-36,
];

/// Taylor coefficients of (θ − sin θ)/θ³ in x = θ²: (−1)ᵏ/(2k+3)!.
const B_SERIES: [f64; 16] = [
    1.6666666666666667e-1,
    -8.3333333333333333e-3,
    1.9841269841269841e-4,
    -2.7557319223985891e-6,
    2.5052108385441719e-8,
    -1.6059043836821615e-10,
    7.6471637318198165e-13,
    -2.8114572543455208e-15,
    8.2206352466243297e-18,
    -1.9572941063391261e-20,
    3.868170170630684e-23,
    -6.4469502843844734e-26,
    9.1836898637955461e-29,
    -1.1309962886447717e-31,
    1.2161250415535179e-34,
    -1.151633562077195e-37,
];

/// Taylor coefficients of 1/θ² − cot(θ/2)/(2θ) in x = θ²: (−1)ⁿ⁺¹B₂ₙ/(2n)! for n ≥ 1
/// (Bernoulli numbers; radius of convergence θ = 2π, so more terms are needed near π).
const C_SERIES: [f64; 29] = [
    8.3333333333333333e-2,
    1.3888888888888889e-3,
    3.3068783068783069e-5,
    8.2671957671957672e-7,
    2.0876756987868099e-8,
    5.2841901386874932e-10,
    1.3382536530684679e-11,
    3.3896802963225829e-13,
    8.5860620562778446e-15,
    2.1748686985580619e-16,
    5.5090028283602295e-18,
    1.3954464685812523e-19,
    3.5347070396294675e-21,
    8.9535174270375469e-23,
    2.2679524523376831e-24,
    5.7447906688722024e-26,
    1.4551724756148649e-27,
    3.6859949406653102e-29,
    9.3367342570950447e-31,
    2.3650224157006299e-32,
    5.9906717624821343e-34,
    1.5174548844682903e-35,
    3.8437581254541882e-37,
    9.736353072646691e-39,
    2.466247044200681e-40,
    6.2470767418207437e-42,
    1.5824030244644914e-43,
    4.008273685948936e-45,
    1.0153075855569556e-46,
];

/// Taylor coefficients of (θ² + 2 cos θ − 2)/(2θ⁴) in x = θ²: (−1)ʲ/(2j+4)!.
const Q1_SERIES: [f64; 16] = [
    4.1666666666666667e-2,
    -1.3888888888888889e-3,
    2.4801587301587302e-5,
    -2.7557319223985891e-7,
    2.0876756987868099e-9,
    -1.1470745597729725e-11,
    4.7794773323873853e-14,
    -1.5619206968586226e-16,
    4.1103176233121649e-19,
    -8.8967913924505733e-22,
    1.6117375710961183e-24,
    -2.4795962632247975e-27,
    3.2798892370698379e-30,
    -3.7699876288159056e-33,
    3.8003907548547436e-36,
    -3.3871575355211618e-39,
];

/// Taylor coefficients of (2θ − 3 sin θ + θ cos θ)/(2θ⁵) in x = θ²: (−1)ʲ(j+1)/(2j+5)!.
const Q2_SERIES: [f64; 16] = [
    8.3333333333333333e-3,
    -3.9682539682539683e-4,
    8.2671957671957672e-6,
    -1.0020843354176688e-7,
    8.0295219184108073e-10,
    -4.5882982390918899e-12,
    1.9680200780418645e-14,
    -6.5765081972994638e-17,
    1.7615646957052135e-19,
    -3.868170170630684e-22,
    7.0916453128229207e-25,
    -1.1020427836554655e-27,
    1.4702951752382032e-30,
    -1.7025750581749251e-33,
    1.7274503431157925e-36,
    -1.5484148733811026e-39,
];

/// Low parts of the leading constants: `c0 = hi + lo` exactly to ~32 digits, where `hi` is
/// the double nearest to c0 (the first entry of each series).
const LO_SIXTH: f64 = 9.25185853854297e-18;
const LO_TWELFTH: f64 = 4.625929269271485e-18;
const LO_TWENTYFOURTH: f64 = 2.3129646346357427e-18;
const LO_ONE_HUNDRED_TWENTIETH: f64 = 1.1564823173178714e-19;

/// Largest θ at which the series are used; above it the closed forms do not cancel.
const SERIES_MAX_THETA: f64 = 3.2;
/// The same for [`a`], whose alternating series loses more to rounding near π than the
/// half-angle form ½(sin(θ/2)/(θ/2))², which never cancels.
const A_SERIES_MAX_THETA: f64 = 1.0;
/// The same for [`c`], whose series converges only for θ < 2π and slows down past π.
const C_SERIES_MAX_THETA: f64 = 3.15;

/// Σ series[k]·xᵏ with the leading constant as `series[0] + lo`: Horner on the tail, then
/// the small correction `lo` and one final rounding of the sum with the leading term.
#[inline]
fn series(coeffs: &[f64], lo: f64, x: f64) -> f64 {
    let Some((head, tail)) = coeffs.split_first() else {
        return 0.0;
    };
    let mut acc = 0.0_f64;
    for &ck in tail.iter().rev() {
        acc = acc * x + ck;
    }
    head + (acc * x + lo)
}

/// Number of Taylor terms needed at x = θ² for a series whose k-th term falls like
/// (x/ρ)ᵏ·ratio: chosen by tiers so that the truncation error stays below 1e-19 relative.
#[inline]
fn terms(x: f64, tiers: &[(f64, usize)], all: usize) -> usize {
    for &(x_max, n) in tiers {
        if x <= x_max {
            return n;
        }
    }
    all
}

/// Tiers (x = θ² upper bound, number of terms) for the factorial-type series a, b, q1, q2.
const FACTORIAL_TIERS: [(f64, usize); 5] = [(1e-4, 4), (1e-2, 6), (0.25, 8), (1.0, 10), (4.0, 13)];
/// Tiers for the Bernoulli-type series c (convergence ratio x/(4π²)).
const BERNOULLI_TIERS: [(f64, usize); 5] = [(1e-4, 4), (1e-2, 6), (0.25, 10), (1.0, 13), (4.0, 19)];

/// (1 − cos θ)/θ², the coefficient of Φ in the left Jacobian. Tends to 1/2 as θ → 0.
///
/// ```
/// let a = liegroup::coeffs::a(1e-9);
/// assert_eq!(a, 0.5);
/// assert!((liegroup::coeffs::a(std::f64::consts::PI) - 2.0 / 9.869604401089358).abs() < 1e-16);
/// ```
#[inline]
pub fn a(theta: f64) -> f64 {
    let x = theta * theta;
    if theta < A_SERIES_MAX_THETA {
        let n = terms(x, &FACTORIAL_TIERS, A_SERIES.len());
        series(&A_SERIES[..n], 0.0, x)
    } else {
        // 2 sin²(θ/2)/θ² = ½ (sin h / h)², h = θ/2: no cancellation anywhere
        let h = 0.5 * theta;
        let sinc = h.sin() / h;
        0.5 * sinc * sinc
    }
}

/// (θ − sin θ)/θ³, the coefficient of Φ² in the left Jacobian. Tends to 1/6 as θ → 0.
#[inline]
pub fn b(theta: f64) -> f64 {
    let x = theta * theta;
    if theta < SERIES_MAX_THETA {
        let n = terms(x, &FACTORIAL_TIERS, B_SERIES.len());
        series(&B_SERIES[..n], LO_SIXTH, x)
    } else {
        (theta - theta.sin()) / (x * theta)
    }
}

/// 1/θ² − (1 + cos θ)/(2θ sin θ) = (1 − (θ/2) cot(θ/2))/θ², the coefficient of Φ² in the
/// inverse Jacobians. Tends to 1/12 as θ → 0, equals 1/π² at π, singular at θ = 2π.
#[inline]
pub fn c(theta: f64) -> f64 {
    let x = theta * theta;
    if theta < C_SERIES_MAX_THETA {
        let n = terms(x, &BERNOULLI_TIERS, C_SERIES.len());
        series(&C_SERIES[..n], LO_TWELFTH, x)
    } else {
        let h = 0.5 * theta;
        (1.0 - h * h.cos() / h.sin()) / x
    }
}

/// Below this θ the half-angle variants fall back to the full-precision series.
const HALF_ANGLE_MIN_THETA: f64 = 1.0;

/// [`b`] from the already known half-angle sine and cosine (as in SE(3) exp), without
/// calling a trigonometric function: the series below θ = 1, (θ − 2 sin(θ/2) cos(θ/2))/θ³
/// above, where the cancellation costs a few ulp (measured ≤ 8.9e-16 relative).
/// Meant for terms that are a small part of their result, like b·φ×(φ×ρ) in Jl(φ)ρ.
#[inline]
pub fn b_from_half_angle(theta: f64, sin_half: f64, cos_half: f64) -> f64 {
    if theta < HALF_ANGLE_MIN_THETA {
        b(theta)
    } else {
        (theta - 2.0 * sin_half * cos_half) / (theta * theta * theta)
    }
}

/// [`c`] from the half-angle sine and cosine (as in SE(3) log, where they are the
/// quaternion's parts): the series below θ = 1, (1 − (θ/2) cos(θ/2)/sin(θ/2))/θ² above
/// (measured ≤ 1.5e-15 relative). Meant for terms that are a small part of their result,
/// like c·φ×(φ×t) in Jl⁻¹(φ)t.
#[inline]
pub fn c_from_half_angle(theta: f64, sin_half: f64, cos_half: f64) -> f64 {
    if theta < HALF_ANGLE_MIN_THETA {
        c(theta)
    } else {
        (1.0 - 0.5 * theta * cos_half / sin_half) / (theta * theta)
    }
}

/// (θ² + 2 cos θ − 2)/(2θ⁴), a coefficient of the SE(3) Jacobian block Q. Tends to 1/24.
#[inline]
pub fn q1(theta: f64) -> f64 {
    let x = theta * theta;
    if theta < SERIES_MAX_THETA {
        let n = terms(x, &FACTORIAL_TIERS, Q1_SERIES.len());
        series(&Q1_SERIES[..n], LO_TWENTYFOURTH, x)
    } else {
        (x + 2.0 * theta.cos() - 2.0) / (2.0 * x * x)
    }
}

/// (2θ − 3 sin θ + θ cos θ)/(2θ⁵), a coefficient of the SE(3) Jacobian block Q. Tends to 1/120.
#[inline]
pub fn q2(theta: f64) -> f64 {
    let x = theta * theta;
    if theta < SERIES_MAX_THETA {
        let n = terms(x, &FACTORIAL_TIERS, Q2_SERIES.len());
        series(&Q2_SERIES[..n], LO_ONE_HUNDRED_TWENTIETH, x)
    } else {
        let (s, co) = theta.sin_cos();
        (2.0 * theta - 3.0 * s + theta * co) / (2.0 * x * x * theta)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The golden table of `docs/reference` (mpmath, 120 digits) at the listed angles.
    #[test]
    fn golden_rows() {
        let rows = [
            (
                1.0,
                0.45969769413186028,
                0.15852901519210349,
                0.08475613914377404,
            ),
            (
                2.0,
                0.3540367091367856,
                0.13633782164678979,
                0.089476846016417324,
            ),
            (
                3.0,
                0.2211102774000495,
                0.10588444414593084,
                0.09929197039400237,
            ),
        ];
        for (t, ea, eb, ec) in rows {
            assert!(((a(t) - ea) / ea).abs() < 4e-16, "a({t})");
            assert!(((b(t) - eb) / eb).abs() < 4e-16, "b({t})");
            assert!(((c(t) - ec) / ec).abs() < 4e-16, "c({t})");
        }
    }

    /// Beyond the series range the closed forms take over continuously.
    #[test]
    fn continuous_at_series_limit() {
        let lo = SERIES_MAX_THETA * (1.0 - 1e-15);
        let hi = SERIES_MAX_THETA * (1.0 + 1e-15);
        for f in [b, q1, q2] {
            let (l, h) = (f(lo), f(hi));
            assert!(((l - h) / l).abs() < 1e-14, "jump {l} vs {h}");
        }
        let (l, h) = (
            a(A_SERIES_MAX_THETA * (1.0 - 1e-15)),
            a(A_SERIES_MAX_THETA * (1.0 + 1e-15)),
        );
        assert!(((l - h) / l).abs() < 1e-14, "jump of a: {l} vs {h}");
        let (l, h) = (
            c(C_SERIES_MAX_THETA * (1.0 - 1e-15)),
            c(C_SERIES_MAX_THETA * (1.0 + 1e-15)),
        );
        assert!(((l - h) / l).abs() < 1e-14, "jump of c: {l} vs {h}");
    }
}
