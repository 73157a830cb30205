//! The five scalar parameters every Hill-type musculotendon unit has.

use crate::MuscleError;

/// Architecture parameters of one musculotendon unit (OpenSim's `Muscle` properties).
///
/// Defaults are OpenSim's base `Muscle` defaults.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MuscleParameters {
    /// Maximum isometric force F₀ (N). Default: 1000.
    pub max_isometric_force: f64,
    /// Optimal fibre length l₀ᴹ (m). Default: 0.1.
    pub optimal_fiber_length: f64,
    /// Tendon slack length lₛᵀ (m). Default: 0.2.
    pub tendon_slack_length: f64,
    /// Pennation angle at optimal fibre length α₀ (rad), in [0, π/2). Default: 0.
    pub pennation_angle_at_optimal: f64,
    /// Maximum contraction velocity v_max in optimal fibre lengths per second (l₀ᴹ/s).
    /// Default: 10.
    pub max_contraction_velocity: f64,
}

impl Default for MuscleParameters {
    fn default() -> Self {
        Self {
            max_isometric_force: 1000.0,
            optimal_fiber_length: 0.1,
            tendon_slack_length: 0.2,
            pennation_angle_at_optimal: 0.0,
            max_contraction_velocity: 10.0,
        }
    }
}

impl MuscleParameters {
    /// Checks every field; `muscle` names the muscle in the error.
    ///
    /// # Errors
    /// [`MuscleError::NonPositive`] for F₀, l₀ᴹ, lₛᵀ or v_max ≤ 0 (or NaN);
    /// [`MuscleError::OutOfRange`] for α₀ outside [0, π/2).
    pub fn validate(&self, muscle: &str) -> Result<(), MuscleError> {
        let positive = [
            ("max_isometric_force", self.max_isometric_force),
            ("optimal_fiber_length", self.optimal_fiber_length),
            ("tendon_slack_length", self.tendon_slack_length),
            ("max_contraction_velocity", self.max_contraction_velocity),
        ];
        for (parameter, value) in positive {
            // `!(v > 0)` also catches NaN
            if !(value > 0.0 && value.is_finite()) {
                return Err(MuscleError::NonPositive {
                    muscle: muscle.to_owned(),
                    parameter,
                    value,
                });
            }
        }
        let alpha = self.pennation_angle_at_optimal;
        if !(0.0..std::f64::consts::FRAC_PI_2).contains(&alpha) {
            return Err(MuscleError::OutOfRange {
                muscle: muscle.to_owned(),
                parameter: "pennation_angle_at_optimal",
                value: alpha,
                requirement: "in [0, π/2) rad",
            });
        }
        Ok(())
    }

    /// Fibre width of the fixed-width pennation model, h = l₀ᴹ·sin α₀ (m).
    #[must_use]
    pub fn fiber_width(&self) -> f64 {
        self.optimal_fiber_length * self.pennation_angle_at_optimal.sin()
    }

    /// Maximum fibre shortening speed v_max·l₀ᴹ (m/s).
    #[must_use]
    pub fn max_fiber_speed(&self) -> f64 {
        self.max_contraction_velocity * self.optimal_fiber_length
    }
}
