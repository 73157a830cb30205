//! De Groote–Fregly 2016 closed-form curves (OpenSim `DeGrooteFregly2016Muscle`).
//!
//! Source: De Groote F, Kinney AL, Rao AV, Fregly BJ (2016) "Evaluation of direct collocation
//! optimal control problem formulations for solving the muscle redundancy problem",
//! Ann Biomed Eng 44(10), supplementary material; OpenSim 4.6
//! `OpenSim/Actuators/DeGrooteFregly2016Muscle.h` for the corrected constants.

use crate::HillCurves;
use crate::MuscleError;

/// De Groote–Fregly 2016 curve constants.
///
/// * active force–length: f_L(l̃) = Σᵢ b1ᵢ·exp(−½(x − b2ᵢ)²/(b3ᵢ + b4ᵢx)²), x = (l̃ − 1)/s + 1;
/// * passive: f_PE(l̃) = (exp(k_PE(l̃ − 1)/e₀) − c)/(exp(k_PE) − c), c = exp(k_PE(l̃_min − 1)/e₀);
/// * force–velocity: f_V(ṽ) = d1·ln(d2ṽ + d3 + √((d2ṽ + d3)² + 1)) + d4;
/// * tendon: f_T(l̃ᵀ) = c1·exp(k_T(l̃ᵀ − c2)) − c3.
///
/// [`Default`] is OpenSim's corrected set ([`DeGrooteCurves::opensim`]); the published
/// constants are [`DeGrooteCurves::paper`].
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DeGrooteCurves {
    /// Gaussian-like terms of f_L, rows (b1, b2, b3, b4) for i = 1..3.
    pub active_coefficients: [[f64; 4]; 3],
    /// Width scale s of f_L (OpenSim `active_force_width_scale`). Default: 1.
    pub active_force_width_scale: f64,
    /// Exponential shape k_PE of f_PE. Default: 4.
    pub passive_shape: f64,
    /// Fibre strain e₀ at which f_PE = 1 (OpenSim `passive_fiber_strain_at_one_norm_force`).
    /// Default: 0.6.
    pub passive_strain_at_one_norm_force: f64,
    /// Normalised fibre length l̃_min at which f_PE = 0. Default: 0.2.
    pub passive_min_norm_fiber_length: f64,
    /// Force–velocity constants (d1, d2, d3, d4).
    pub velocity_coefficients: [f64; 4],
    /// Tendon constants (c1, c2, c3).
    pub tendon_coefficients: [f64; 3],
    /// Tendon stiffness k_T. OpenSim: ln((1 + c3)/c1)/(1 + ε₀ᵀ − c2) with ε₀ᵀ = 0.049, i.e.
    /// 36.566520…; paper: 35.
    pub tendon_stiffness: f64,
}

impl Default for DeGrooteCurves {
    fn default() -> Self {
        Self::opensim()
    }
}

const OPENSIM_B: [[f64; 4]; 3] = [
    [
        0.815_067_113_424_354_2,
        1.055_033_428_970_575,
        0.162_384_573_599_574,
        0.063_303_448_465_465,
    ],
    [
        0.433_004_984_392_647,
        0.716_775_413_397_760,
        -0.029_947_116_970_696,
        0.200_356_847_296_188,
    ],
    [0.1, 1.0, 0.353_553_390_593_274, 0.0],
];

impl DeGrooteCurves {
    /// OpenSim 4.6 constants: b11 = 0.8150671134243542 (f_L(1) = 1),
    /// d1 = −0.3211346127989808, d2 = −8.149, d3 = −0.374, d4 = 0.8825327733249912
    /// (f_V(−1) = 0, f_V(0) = 1), c = (0.2, 1, 0.2) (f_T(1) = 0) and k_T from a tendon strain
    /// of 0.049 at one normalised force.
    #[must_use]
    pub fn opensim() -> Self {
        let mut curves = Self {
            active_coefficients: OPENSIM_B,
            active_force_width_scale: 1.0,
            passive_shape: 4.0,
            passive_strain_at_one_norm_force: 0.6,
            passive_min_norm_fiber_length: 0.2,
            velocity_coefficients: [
                -0.321_134_612_798_980_8,
                -8.149,
                -0.374,
                0.882_532_773_324_991_2,
            ],
            tendon_coefficients: [0.2, 1.0, 0.2],
            tendon_stiffness: 0.0,
        };
        curves.set_tendon_strain_at_one_norm_force(0.049);
        curves
    }

    /// The paper's (and MuscleRedundancySolver's) original constants: b11 = 0.814483478343008,
    /// d1..d4 = 1.475·(−0.215812499592629), 0.25·(−32.5966241739010),
    /// −1.12412150864786 + 0.75, 0.912644059915004 − 0.027, tendon
    /// f_T = exp(35(l̃ᵀ − 0.995))/5 − 0.25.
    #[must_use]
    pub fn paper() -> Self {
        let mut b = OPENSIM_B;
        b[0][0] = 0.814_483_478_343_008;
        Self {
            active_coefficients: b,
            velocity_coefficients: [
                1.475 * -0.215_812_499_592_629,
                0.25 * -32.596_624_173_901_0,
                -1.124_121_508_647_86 + 0.75,
                0.912_644_059_915_004 - 0.027,
            ],
            tendon_coefficients: [0.2, 0.995, 0.25],
            tendon_stiffness: 35.0,
            ..Self::opensim()
        }
    }

    /// Sets k_T so that f_T(1 + ε₀ᵀ) = 1 (OpenSim's `tendon_strain_at_one_norm_force`).
    pub fn set_tendon_strain_at_one_norm_force(&mut self, strain: f64) {
        let [c1, c2, c3] = self.tendon_coefficients;
        self.tendon_stiffness = ((1.0 + c3) / c1).ln() / (1.0 + strain - c2);
    }

    /// Checks the constants; `muscle` names the muscle in the error.
    ///
    /// # Errors
    /// [`MuscleError::NonPositive`] for a non-positive width scale, passive shape, passive
    /// strain, tendon c1 or tendon stiffness; [`MuscleError::OutOfRange`] for a non-finite
    /// coefficient or d1 = 0 or d2 = 0.
    pub fn validate(&self, muscle: &str) -> Result<(), MuscleError> {
        let positive = [
            ("active_force_width_scale", self.active_force_width_scale),
            ("passive_shape", self.passive_shape),
            (
                "passive_strain_at_one_norm_force",
                self.passive_strain_at_one_norm_force,
            ),
            ("tendon_coefficients[0]", self.tendon_coefficients[0]),
            ("tendon_stiffness", self.tendon_stiffness),
        ];
        for (parameter, value) in positive {
            if !(value > 0.0 && value.is_finite()) {
                return Err(MuscleError::NonPositive {
                    muscle: muscle.to_owned(),
                    parameter,
                    value,
                });
            }
        }
        let all_finite = self
            .active_coefficients
            .iter()
            .flatten()
            .all(|c| c.is_finite())
            && self.velocity_coefficients.iter().all(|c| c.is_finite())
            && self.tendon_coefficients.iter().all(|c| c.is_finite())
            && self.passive_min_norm_fiber_length.is_finite();
        if !all_finite {
            return Err(MuscleError::OutOfRange {
                muscle: muscle.to_owned(),
                parameter: "coefficients",
                value: f64::NAN,
                requirement: "finite",
            });
        }
        for (parameter, value) in [
            ("velocity_coefficients[0]", self.velocity_coefficients[0]),
            ("velocity_coefficients[1]", self.velocity_coefficients[1]),
        ] {
            if value == 0.0 {
                return Err(MuscleError::OutOfRange {
                    muscle: muscle.to_owned(),
                    parameter,
                    value,
                    requirement: "non-zero",
                });
            }
        }
        Ok(())
    }

    /// Inverse force–velocity curve ṽ(f_V) = (sinh((f_V − d4)/d1) − d3)/d2 (units of v_max).
    ///
    /// ```
    /// let c = muscle::DeGrooteCurves::opensim();
    /// assert!(c.force_velocity_inverse(1.0).abs() < 1e-12);
    /// ```
    #[must_use]
    pub fn force_velocity_inverse(&self, force_velocity_multiplier: f64) -> f64 {
        let [d1, d2, d3, d4] = self.velocity_coefficients;
        (((force_velocity_multiplier - d4) / d1).sinh() - d3) / d2
    }

    /// Inverse tendon curve l̃ᵀ(f_T) = ln((f_T + c3)/c1)/k_T + c2 (NaN for f_T ≤ −c3).
    ///
    /// ```
    /// let c = muscle::DeGrooteCurves::opensim();
    /// assert!((c.tendon_force_length_inverse(1.0) - 1.049).abs() < 1e-12);
    /// ```
    #[must_use]
    pub fn tendon_force_length_inverse(&self, norm_tendon_force: f64) -> f64 {
        let [c1, c2, c3] = self.tendon_coefficients;
        ((norm_tendon_force + c3) / c1).ln() / self.tendon_stiffness + c2
    }
}

impl DeGrooteCurves {
    /// (offset c, 1/(exp(k_PE) − c), k_PE/(e₀·(exp(k_PE) − c))) of f_PE, cached by
    /// [`crate::Musculotendon`].
    pub(crate) fn passive_constants(&self) -> (f64, f64, f64) {
        let k = self.passive_shape;
        let e0 = self.passive_strain_at_one_norm_force;
        let offset = (k * (self.passive_min_norm_fiber_length - 1.0) / e0).exp();
        let inv_denom = 1.0 / (k.exp() - offset);
        (offset, inv_denom, k / e0 * inv_denom)
    }

    /// f_PE and its derivative with precomputed [`DeGrooteCurves::passive_constants`].
    #[inline]
    pub(crate) fn passive_with(
        &self,
        norm_fiber_length: f64,
        (offset, inv_denom, slope): (f64, f64, f64),
    ) -> (f64, f64) {
        let rate = self.passive_shape / self.passive_strain_at_one_norm_force;
        let e = (rate * (norm_fiber_length - 1.0)).exp();
        ((e - offset) * inv_denom, slope * e)
    }
}

impl HillCurves for DeGrooteCurves {
    #[inline]
    fn active_force_length_and_derivative(&self, norm_fiber_length: f64) -> (f64, f64) {
        let s = self.active_force_width_scale;
        let x = (norm_fiber_length - 1.0) / s + 1.0;
        let mut f = 0.0;
        let mut df = 0.0;
        for &[b1, b2, b3, b4] in &self.active_coefficients {
            let inv_w = 1.0 / (b3 + b4 * x);
            let z = (x - b2) * inv_w;
            let g = b1 * (-0.5 * z * z).exp();
            f += g;
            // with z = d/w, d = x − b2, w = b3 + b4x: d/dx of −½z² is −z(w − d·b4)/w² =
            // −z(b3 + b2·b4)/w²
            df -= g * z * (b3 + b2 * b4) * inv_w * inv_w;
        }
        (f, df / s)
    }

    #[inline]
    fn passive_force_length_and_derivative(&self, norm_fiber_length: f64) -> (f64, f64) {
        self.passive_with(norm_fiber_length, self.passive_constants())
    }

    #[inline]
    fn force_velocity_and_derivative(
        &self,
        norm_fiber_velocity: f64,
        _activation: f64,
    ) -> (f64, f64) {
        let [d1, d2, d3, d4] = self.velocity_coefficients;
        let t = d2 * norm_fiber_velocity + d3;
        let root = (t * t + 1.0).sqrt();
        // asinh(t) = ln(t + √(t² + 1)), written as OpenSim does (t² overflows only past 1e154)
        (d1 * (t + root).ln() + d4, d1 * d2 / root)
    }

    #[inline]
    fn tendon_force_length_and_derivative(&self, norm_tendon_length: f64) -> (f64, f64) {
        let [c1, c2, c3] = self.tendon_coefficients;
        let k = self.tendon_stiffness;
        let e = c1 * (k * (norm_tendon_length - c2)).exp();
        (e - c3, k * e)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::test_support::close;

    // values from OpenSim's testDeGrooteFregly2016Muscle.cpp (lines 206–226) and the
    // reference table of optim_muscle.md §4.4, quoted to 6–7 digits: tolerance half a unit
    // in the last quoted digit
    #[test]
    fn opensim_test_values() {
        let c = DeGrooteCurves::opensim();
        close(c.active_force_length(1.0), 1.0, 1e-12, "f_L(1)");
        close(c.active_force_length(0.5), 0.054112, 5e-7, "f_L(0.5)");
        close(c.active_force_length(0.8), 0.836440, 5e-7, "f_L(0.8)");
        close(c.active_force_length(1.2), 0.793690, 5e-7, "f_L(1.2)");
        close(c.active_force_length(1.5), 0.226149, 5e-7, "f_L(1.5)");
        close(c.force_velocity(-1.0, 1.0), 0.0, 1e-10, "f_V(-1)");
        close(c.force_velocity(-0.5, 1.0), 0.234036, 5e-7, "f_V(-0.5)");
        close(c.force_velocity(0.0, 1.0), 1.0, 1e-12, "f_V(0)");
        close(c.force_velocity(0.5, 1.0), 1.588423, 5e-7, "f_V(0.5)");
        close(c.force_velocity(1.0, 1.0), 1.794343, 5e-7, "f_V(1)");
        close(
            c.force_velocity(1.0, 1.0),
            1.794,
            1e-3,
            "f_V(1), OpenSim's assertion",
        );
        close(c.passive_force_length(1.0), 0.018_228_8, 5e-8, "f_PE(1)");
        close(c.passive_force_length(0.2), 0.0, 1e-15, "f_PE(0.2)");
        close(c.passive_force_length(1.2), 0.069401, 5e-7, "f_PE(1.2)");
        close(c.passive_force_length(1.6), 1.0, 1e-12, "f_PE(1.6)");
        close(c.tendon_stiffness, 36.566520, 5e-7, "k_T");
        close(c.tendon_force_length(1.0), 0.0, 1e-15, "f_T(1)");
        close(c.tendon_force_length(1.049), 1.0, 1e-12, "f_T(1.049)");
        close(c.tendon_force_length(1.02), 0.215569, 5e-7, "f_T(1.02)");
    }

    // the paper's constants: values computed from the published formulas (§4.3)
    #[test]
    fn paper_preset_values() {
        let c = DeGrooteCurves::paper();
        close(c.active_force_length(1.0), 0.999433, 5e-7, "f_L(1)");
        close(c.force_velocity(-1.0, 1.0), 0.01084, 5e-6, "f_V(-1)");
        close(c.force_velocity(0.0, 1.0), 1.002119, 5e-7, "f_V(0)");
        close(c.tendon_force_length(1.0), -0.01175, 5e-6, "f_T(1)");
        // f_T = 1 at about 4.7 % strain
        close(c.tendon_force_length_inverse(1.0), 1.047, 5e-4, "f_T⁻¹(1)");
    }

    // central differences, h = 1e-6: truncation h²·|f'''|/6 ≤ 2e-8 on these grids (|f'''| ≲ 1e5
    // for the tendon exponential), rounding ε|f|/h ≈ 1e-10: tolerance 1e-7·(1 + |f'|)
    /// A curve as (value, derivative) of its argument.
    type Curve<'a> = &'a dyn Fn(f64) -> (f64, f64);

    #[test]
    fn derivatives_equal_central_differences() {
        let h = 1e-6;
        for c in [DeGrooteCurves::opensim(), DeGrooteCurves::paper()] {
            for i in 0..=80 {
                let l = 0.2 + 0.02 * f64::from(i);
                let v = -1.0 + 0.025 * f64::from(i);
                let lt = 0.98 + 0.001 * f64::from(i);
                let checks: [(&str, Curve, f64); 4] = [
                    ("f_L", &|x| c.active_force_length_and_derivative(x), l),
                    ("f_PE", &|x| c.passive_force_length_and_derivative(x), l),
                    ("f_V", &|x| c.force_velocity_and_derivative(x, 0.5), v),
                    ("f_T", &|x| c.tendon_force_length_and_derivative(x), lt),
                ];
                for (name, f, x) in checks {
                    let fd = (f(x + h).0 - f(x - h).0) / (2.0 * h);
                    let d = f(x).1;
                    close(d, fd, 1e-7 * (1.0 + d.abs()), &format!("{name}'({x})"));
                }
            }
        }
    }

    #[test]
    fn inverses_invert() {
        let c = DeGrooteCurves::opensim();
        for i in 0..=40 {
            let v = -1.0 + 0.05 * f64::from(i);
            close(
                c.force_velocity_inverse(c.force_velocity(v, 1.0)),
                v,
                1e-12,
                "f_V⁻¹",
            );
            let lt = 0.99 + 0.002 * f64::from(i);
            close(
                c.tendon_force_length_inverse(c.tendon_force_length(lt)),
                lt,
                1e-12,
                "f_T⁻¹",
            );
        }
    }

    #[test]
    fn validation_names_the_parameter() {
        let c = DeGrooteCurves {
            tendon_stiffness: -1.0,
            ..DeGrooteCurves::opensim()
        };
        assert!(matches!(
            c.validate("x"),
            Err(MuscleError::NonPositive {
                parameter: "tendon_stiffness",
                ..
            })
        ));
        let mut c = DeGrooteCurves::opensim();
        c.velocity_coefficients[1] = 0.0;
        assert!(matches!(
            c.validate("x"),
            Err(MuscleError::OutOfRange {
                parameter: "velocity_coefficients[1]",
                ..
            })
        ));
    }
}
