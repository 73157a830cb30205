//! Thelen 2003 closed-form curves (OpenSim `Thelen2003Muscle`).
//!
//! Source: Thelen DG (2003) "Adjustment of muscle mechanics model parameters to simulate dynamic
//! contractions in older adults", J Biomech Eng 125(1), eqs. 1–7; OpenSim 4.6
//! `OpenSim/Actuators/Thelen2003Muscle.cpp` for the defaults, the exact toe-region constants
//! and the linear extrapolation of the force–velocity relation.

use crate::HillCurves;
use crate::MuscleError;

/// Thelen 2003 curve parameters. [`Default`] is OpenSim 4.6's set; the paper's values differ in
/// `tendon_strain_at_one_norm_force` (0.033), `passive_shape` (4) and
/// `max_lengthening_force` (1.8).
///
/// * active: f_L(l̃) = exp(−(l̃ − 1)²/γ);
/// * passive: f_PE(l̃) = (exp(k_PE(l̃ − 1)/ε₀ᴹ) − 1)/(exp(k_PE) − 1) for l̃ > 1, else 0;
/// * tendon, x = l̃ᵀ − 1: 0 for x ≤ 0, F_toe(exp(3x/ε_toe) − 1)/(e³ − 1) for x ≤ ε_toe,
///   k_lin(x − ε_toe) + F_toe beyond, with F_toe = 0.33, ε_toe = 99ε₀e³/(166e³ − 67),
///   k_lin = 0.67/(ε₀ − ε_toe);
/// * force–velocity: eqs. 6–7 solved for the force, with f_V linearly extrapolated below 0 and
///   above `linear_extrapolation_threshold`·F_len. f_V depends on activation through the
///   factor 0.25 + 0.75a.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ThelenCurves {
    /// Active shape factor γ (OpenSim `KshapeActive`). Default: 0.45.
    pub active_shape: f64,
    /// Passive exponential shape k_PE (OpenSim `KshapePassive`). Default: 5.
    pub passive_shape: f64,
    /// Passive fibre strain ε₀ᴹ at one normalised force (OpenSim `FmaxMuscleStrain`).
    /// Default: 0.6.
    pub passive_strain_at_one_norm_force: f64,
    /// Tendon strain ε₀ᵀ at one normalised force (OpenSim `FmaxTendonStrain`). Default: 0.04.
    pub tendon_strain_at_one_norm_force: f64,
    /// Force–velocity shape A_f (OpenSim `Af`). Default: 0.25.
    pub velocity_shape: f64,
    /// Maximum normalised lengthening force F_len (OpenSim `Flen`), > 1. Default: 1.4.
    pub max_lengthening_force: f64,
    /// Fraction of F_len above which f_V is extrapolated linearly
    /// (OpenSim `fv_linear_extrap_threshold`), in (1/F_len, 1). Default: 0.95.
    pub linear_extrapolation_threshold: f64,
}

impl Default for ThelenCurves {
    fn default() -> Self {
        Self {
            active_shape: 0.45,
            passive_shape: 5.0,
            passive_strain_at_one_norm_force: 0.6,
            tendon_strain_at_one_norm_force: 0.04,
            velocity_shape: 0.25,
            max_lengthening_force: 1.4,
            linear_extrapolation_threshold: 0.95,
        }
    }
}

const TOE_FORCE: f64 = 0.33;
const TOE_SHAPE: f64 = 3.0;
/// e³, exp(TOE_SHAPE).
const E3: f64 = 20.085_536_923_187_668;

impl ThelenCurves {
    /// Checks the parameters; `muscle` names the muscle in the error.
    ///
    /// # Errors
    /// [`MuscleError::NonPositive`] for a non-positive shape or strain;
    /// [`MuscleError::OutOfRange`] for F_len ≤ 1 or a threshold outside (1/F_len, 1).
    pub fn validate(&self, muscle: &str) -> Result<(), MuscleError> {
        let positive = [
            ("active_shape", self.active_shape),
            ("passive_shape", self.passive_shape),
            (
                "passive_strain_at_one_norm_force",
                self.passive_strain_at_one_norm_force,
            ),
            (
                "tendon_strain_at_one_norm_force",
                self.tendon_strain_at_one_norm_force,
            ),
            ("velocity_shape", self.velocity_shape),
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
        if !(self.max_lengthening_force > 1.0 && self.max_lengthening_force.is_finite()) {
            return Err(MuscleError::OutOfRange {
                muscle: muscle.to_owned(),
                parameter: "max_lengthening_force",
                value: self.max_lengthening_force,
                requirement: "> 1",
            });
        }
        let t = self.linear_extrapolation_threshold;
        if !(t > 1.0 / self.max_lengthening_force && t < 1.0) {
            return Err(MuscleError::OutOfRange {
                muscle: muscle.to_owned(),
                parameter: "linear_extrapolation_threshold",
                value: t,
                requirement: "in (1/max_lengthening_force, 1)",
            });
        }
        Ok(())
    }

    /// Toe-region end strain ε_toe = 99ε₀e³/(166e³ − 67) = 0.608616·ε₀ and linear stiffness
    /// k_lin = 0.67/(ε₀ − ε_toe) of the tendon curve.
    #[must_use]
    pub fn tendon_toe(&self) -> (f64, f64) {
        let e0 = self.tendon_strain_at_one_norm_force;
        let e3 = E3;
        let toe = 99.0 * e0 * e3 / (166.0 * e3 - 67.0);
        (toe, 0.67 / (e0 - toe))
    }

    /// Normalised fibre velocity ṽ (units of v_max) at force–velocity multiplier f_V and
    /// activation a: Thelen eqs. 6–7 with OpenSim's linear extrapolation (`calcdlceN`).
    ///
    /// ```
    /// let c = muscle::ThelenCurves::default();
    /// // concentric: ṽ = (f − 1)/(1 + f/A_f) at a = 1
    /// assert!((c.fiber_velocity(0.5, 1.0) + 1.0 / 6.0).abs() < 1e-12);
    /// ```
    #[must_use]
    pub fn fiber_velocity(&self, force_velocity_multiplier: f64, activation: f64) -> f64 {
        let f = force_velocity_multiplier;
        let af = self.velocity_shape;
        let flen = self.max_lengthening_force;
        let k = 0.25 + 0.75 * activation;
        let c = (2.0 + 2.0 / af) / (flen - 1.0);
        let f_ecc = self.linear_extrapolation_threshold * flen;
        if f <= 0.0 {
            -k + k * (1.0 + 1.0 / af) * f
        } else if f <= 1.0 {
            k * (f - 1.0) / (1.0 + f / af)
        } else if f < f_ecc {
            k * (f - 1.0) / (c * (flen - f))
        } else {
            let (v0, slope) = self.eccentric_knee(k);
            v0 + slope * (f - f_ecc)
        }
    }

    /// Velocity and slope dṽ/df_V at the start of the eccentric linear extrapolation.
    fn eccentric_knee(&self, k: f64) -> (f64, f64) {
        let af = self.velocity_shape;
        let flen = self.max_lengthening_force;
        let c = (2.0 + 2.0 / af) / (flen - 1.0);
        let f0 = self.linear_extrapolation_threshold * flen;
        let b = c * (flen - f0);
        (k * (f0 - 1.0) / b, k / b + k * (f0 - 1.0) * c / (b * b))
    }
}

impl ThelenCurves {
    /// exp(k_PE) − 1, the denominator of f_PE, cached by [`crate::Musculotendon`].
    pub(crate) fn passive_denominator(&self) -> f64 {
        self.passive_shape.exp() - 1.0
    }

    /// f_PE and its derivative with a precomputed [`ThelenCurves::passive_denominator`].
    #[inline]
    pub(crate) fn passive_with(&self, norm_fiber_length: f64, denom: f64) -> (f64, f64) {
        if norm_fiber_length <= 1.0 {
            return (0.0, 0.0);
        }
        let k = self.passive_shape;
        let e0 = self.passive_strain_at_one_norm_force;
        let e = (k * (norm_fiber_length - 1.0) / e0).exp();
        ((e - 1.0) / denom, k / e0 * e / denom)
    }
}

impl HillCurves for ThelenCurves {
    #[inline]
    fn active_force_length_and_derivative(&self, norm_fiber_length: f64) -> (f64, f64) {
        let d = norm_fiber_length - 1.0;
        let f = (-d * d / self.active_shape).exp();
        (f, -2.0 * d / self.active_shape * f)
    }

    #[inline]
    fn passive_force_length_and_derivative(&self, norm_fiber_length: f64) -> (f64, f64) {
        self.passive_with(norm_fiber_length, self.passive_denominator())
    }

    /// Force–velocity multiplier at normalised fibre velocity ṽ (units of v_max, negative
    /// when shortening) and activation a: the exact inverse of [`ThelenCurves::fiber_velocity`].
    #[inline]
    fn force_velocity_and_derivative(
        &self,
        norm_fiber_velocity: f64,
        activation: f64,
    ) -> (f64, f64) {
        let v = norm_fiber_velocity;
        let af = self.velocity_shape;
        let flen = self.max_lengthening_force;
        let k = 0.25 + 0.75 * activation;
        let c = (2.0 + 2.0 / af) / (flen - 1.0);
        if v <= -k {
            // concentric linear extrapolation below f_V = 0
            let slope = k * (1.0 + 1.0 / af);
            return ((v + k) / slope, 1.0 / slope);
        }
        if v <= 0.0 {
            // v(1 + f/A_f) = k(f − 1)
            let den = k - v / af;
            return ((k + v) / den, k * (1.0 + 1.0 / af) / (den * den));
        }
        let (v0, slope) = self.eccentric_knee(k);
        if v < v0 {
            // v·c(F_len − f) = k(f − 1)
            let den = k + v * c;
            return ((k + v * c * flen) / den, c * k * (flen - 1.0) / (den * den));
        }
        let f0 = self.linear_extrapolation_threshold * flen;
        (f0 + (v - v0) / slope, 1.0 / slope)
    }

    #[inline]
    fn tendon_force_length_and_derivative(&self, norm_tendon_length: f64) -> (f64, f64) {
        self.tendon_with(norm_tendon_length, self.tendon_toe())
    }
}

impl ThelenCurves {
    /// f_T and its derivative with a precomputed [`ThelenCurves::tendon_toe`].
    #[inline]
    pub(crate) fn tendon_with(
        &self,
        norm_tendon_length: f64,
        (toe, klin): (f64, f64),
    ) -> (f64, f64) {
        let x = norm_tendon_length - 1.0;
        if x > toe {
            (klin * (x - toe) + TOE_FORCE, klin)
        } else if x > 0.0 {
            let scale = TOE_FORCE / (E3 - 1.0);
            let e = (TOE_SHAPE * x / toe).exp();
            (scale * (e - 1.0), scale * TOE_SHAPE / toe * e)
        } else {
            (0.0, 0.0)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::test_support::close;

    // optim_muscle.md §4.4 (computed from OpenSim's formulas), quoted to 6 digits
    #[test]
    fn reference_values() {
        let c = ThelenCurves::default();
        close(c.active_force_length(0.5), 0.573753, 5e-7, "f_L(0.5)");
        close(c.active_force_length(1.5), 0.573753, 5e-7, "f_L(1.5)");
        close(c.passive_force_length(1.3), 0.075858, 5e-7, "f_PE(1.3)");
        close(c.passive_force_length(1.6), 1.0, 1e-12, "f_PE(1.6)");
        close(c.tendon_force_length(1.02), 0.186028, 5e-7, "f_SE(1.02)");
        close(c.tendon_force_length(1.04), 1.0, 1e-12, "f_SE(1.04)");
        let (toe, klin) = c.tendon_toe();
        close(toe / 0.04, 0.608616, 5e-7, "ε_toe/ε₀");
        close(klin * 0.04, 1.711872, 5e-7, "k_lin·ε₀");
        close(c.fiber_velocity(0.0, 1.0), -1.0, 1e-12, "ṽ(F = 0)");
        close(c.fiber_velocity(0.5, 1.0), -0.16667, 5e-6, "ṽ(F = 0.5)");
        close(c.fiber_velocity(1.2, 1.0), 0.04, 1e-12, "ṽ(F = 1.2)");
    }

    #[test]
    fn force_velocity_inverts_fiber_velocity() {
        let c = ThelenCurves::default();
        for a in [0.0, 0.01, 0.3, 1.0] {
            for i in 0..=210 {
                let f = -0.5 + 0.01 * f64::from(i);
                let v = c.fiber_velocity(f, a);
                close(
                    c.force_velocity(v, a),
                    f,
                    1e-12,
                    &format!("f_V(ṽ({f}), a = {a})"),
                );
            }
        }
    }

    #[test]
    fn continuous_across_the_velocity_regions() {
        let c = ThelenCurves::default();
        let e = 1e-9;
        for a in [0.0, 0.5, 1.0] {
            let k = 0.25 + 0.75 * a;
            let (v0, _) = c.eccentric_knee(k);
            for knot in [-k, 0.0, v0] {
                let (f1, d1) = c.force_velocity_and_derivative(knot - e, a);
                let (f2, d2) = c.force_velocity_and_derivative(knot + e, a);
                // values 2e apart: they may differ by 2e·slope
                close(
                    f1,
                    f2,
                    2.0 * e * (d1.abs() + d2.abs()) + 1e-12,
                    &format!("f_V at {knot}"),
                );
                // the slope is continuous where OpenSim extrapolates; at ṽ = 0 Thelen's
                // eccentric branch is twice as steep as the concentric one
                if knot != 0.0 {
                    close(d1, d2, 1e-6 * d1.abs(), &format!("f_V' at {knot}"));
                } else {
                    close(d2 / d1, 2.0, 1e-6, "eccentric/concentric slope at ṽ = 0");
                }
            }
        }
    }

    // central differences, h = 1e-6, away from the kinks (ṽ = 0, l̃ = 1, l̃ᵀ = 1):
    // tolerance 1e-7·(1 + |f'|) as for De Groote
    /// A curve as (value, derivative) of its argument.
    type Curve<'a> = &'a dyn Fn(f64) -> (f64, f64);

    #[test]
    fn derivatives_equal_central_differences() {
        let c = ThelenCurves::default();
        let h = 1e-6;
        for i in 0..=80 {
            let l = 0.4 + 0.015 * f64::from(i) + 1e-3;
            let v = -1.3 + 0.03 * f64::from(i) + 1e-3;
            let lt = 0.99 + 0.001 * f64::from(i) + 1e-4;
            let checks: [(&str, Curve, f64); 4] = [
                ("f_L", &|x| c.active_force_length_and_derivative(x), l),
                ("f_PE", &|x| c.passive_force_length_and_derivative(x), l),
                ("f_V", &|x| c.force_velocity_and_derivative(x, 0.4), v),
                ("f_T", &|x| c.tendon_force_length_and_derivative(x), lt),
            ];
            for (name, f, x) in checks {
                let fd = (f(x + h).0 - f(x - h).0) / (2.0 * h);
                let d = f(x).1;
                close(d, fd, 1e-7 * (1.0 + d.abs()), &format!("{name}'({x})"));
            }
        }
    }

    #[test]
    fn validation_names_the_parameter() {
        let c = ThelenCurves {
            max_lengthening_force: 1.0,
            ..Default::default()
        };
        assert!(matches!(
            c.validate("x"),
            Err(MuscleError::OutOfRange {
                parameter: "max_lengthening_force",
                ..
            })
        ));
        let c = ThelenCurves {
            tendon_strain_at_one_norm_force: 0.0,
            ..Default::default()
        };
        assert!(matches!(
            c.validate("x"),
            Err(MuscleError::NonPositive {
                parameter: "tendon_strain_at_one_norm_force",
                ..
            })
        ));
    }
}
