//! The musculotendon unit: parameters, curve family, tendon and activation model, and the
//! rigid-tendon force quantities the optimisers need.

use crate::curves::{CurveConstants, Kernel, with_kernel};
use crate::{
    ActivationDynamics, CurveFamily, HillCurves, MuscleError, MuscleParameters, TendonCompliance,
};

/// The serialised description of a [`Musculotendon`]: everything but the derived constants.
/// Deserialising a `Musculotendon` goes through this struct and validates it.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MusculotendonSpec {
    /// Name used in every error message.
    pub name: String,
    /// F₀, l₀ᴹ, lₛᵀ, α₀, v_max.
    pub parameters: MuscleParameters,
    /// Curve family and its constants. Default: De Groote (OpenSim constants).
    #[serde(default)]
    pub curves: CurveFamily,
    /// Rigid or compliant tendon. Default: compliant.
    #[serde(default)]
    pub tendon: TendonCompliance,
    /// Activation dynamics. Default: De Groote's with smoothing 10.
    #[serde(default)]
    pub activation: ActivationDynamics,
    /// Normalised fibre damping β ≥ 0: a passive force β·ṽ·F₀ in parallel with the fibre
    /// (OpenSim `fiber_damping`). Default: 0.
    #[serde(default)]
    pub fiber_damping: f64,
    /// Maximum pennation angle α_max (rad), in (α₀, π/2]; with α₀ > 0 it sets the minimum
    /// fibre length h/sin α_max of the fixed-width model (OpenSim `maximum_pennation_angle`).
    /// Default: acos(0.1) = 84.26°.
    #[serde(default = "default_max_pennation")]
    pub maximum_pennation_angle: f64,
}

fn default_max_pennation() -> f64 {
    0.1_f64.acos()
}

/// One Hill-type musculotendon unit: an immutable, validated model.
///
/// Built with [`Musculotendon::new`] (or [`Musculotendon::from_spec`], or deserialised from
/// a [`MusculotendonSpec`]), changed only through the validating `with_*` builders, so the
/// derived constants it caches (fibre width, maximum fibre speed, minimum fibre length) always
/// match its parameters.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(try_from = "MusculotendonSpec", into = "MusculotendonSpec")]
pub struct Musculotendon {
    spec: MusculotendonSpec,
    /// h = l₀ᴹ sin α₀ (m).
    fiber_width: f64,
    /// v_max·l₀ᴹ (m/s).
    max_fiber_speed: f64,
    /// Minimum fibre length (m).
    min_fiber_length: f64,
    /// Minimum fibre length along the tendon (m).
    min_fiber_length_along: f64,
    /// h² (m²).
    fiber_width_squared: f64,
    /// 1/l₀ᴹ (1/m).
    inv_optimal_fiber_length: f64,
    /// 1/lₛᵀ (1/m).
    inv_tendon_slack_length: f64,
    /// 1/(v_max·l₀ᴹ) (s/m).
    inv_max_fiber_speed: f64,
    /// Cached curve constants.
    constants: CurveConstants,
}

impl TryFrom<MusculotendonSpec> for Musculotendon {
    type Error = MuscleError;
    fn try_from(spec: MusculotendonSpec) -> Result<Self, MuscleError> {
        Self::from_spec(spec)
    }
}

impl From<Musculotendon> for MusculotendonSpec {
    fn from(muscle: Musculotendon) -> Self {
        muscle.spec
    }
}

/// Fibre kinematics and curve values at one fibre length along the tendon.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FiberState {
    /// Fibre length lᴹ (m).
    pub fiber_length: f64,
    /// Normalised fibre length l̃ = lᴹ/l₀ᴹ.
    pub norm_fiber_length: f64,
    /// cos α of the pennation angle.
    pub cos_pennation: f64,
    /// Normalised fibre velocity ṽ = vᴹ/(v_max·l₀ᴹ), negative when shortening.
    pub norm_fiber_velocity: f64,
    /// Active force–length multiplier f_L(l̃).
    pub active_force_length: f64,
    /// Force–velocity multiplier f_V(ṽ) (Thelen's at the activation used).
    pub force_velocity: f64,
    /// Passive fibre force f_PE(l̃) (units of F₀).
    pub passive_force: f64,
}

/// The force a rigid-tendon muscle exerts as an affine function of activation:
/// F(a) = gain·a + bias (N).
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ForceAffine {
    /// Force per unit activation F₀·f_L·f_V·cos α (N).
    pub gain: f64,
    /// Activation-independent force F₀·(f_PE + β·ṽ)·cos α (N).
    pub bias: f64,
}

impl ForceAffine {
    /// F(a) = gain·a + bias (N).
    #[must_use]
    pub fn at(&self, activation: f64) -> f64 {
        self.gain * activation + self.bias
    }
}

impl Musculotendon {
    /// A compliant-tendon muscle with De Groote activation dynamics, no damping and
    /// α_max = acos(0.1); validated.
    ///
    /// # Errors
    /// See [`Musculotendon::from_spec`].
    ///
    /// ```
    /// use muscle::{CurveFamily, MuscleParameters, Musculotendon};
    /// let m = Musculotendon::new("soleus", MuscleParameters::default(), CurveFamily::default())?;
    /// assert_eq!(m.name(), "soleus");
    /// # Ok::<(), muscle::MuscleError>(())
    /// ```
    pub fn new(
        name: impl Into<String>,
        parameters: MuscleParameters,
        curves: CurveFamily,
    ) -> Result<Self, MuscleError> {
        Self::from_spec(MusculotendonSpec {
            name: name.into(),
            parameters,
            curves,
            tendon: TendonCompliance::Compliant,
            activation: ActivationDynamics::default(),
            fiber_damping: 0.0,
            maximum_pennation_angle: default_max_pennation(),
        })
    }

    /// Validates a description and derives the cached constants.
    ///
    /// # Errors
    /// [`MuscleError::NonPositive`] / [`MuscleError::OutOfRange`] naming the muscle and the
    /// parameter: see [`MuscleParameters::validate`], the curve family's and the activation
    /// model's `validate`, and β ≥ 0, α_max ∈ (α₀, π/2].
    pub fn from_spec(spec: MusculotendonSpec) -> Result<Self, MuscleError> {
        let name = spec.name.as_str();
        spec.parameters.validate(name)?;
        spec.curves.validate(name)?;
        spec.activation.validate(name)?;
        if !(spec.fiber_damping >= 0.0 && spec.fiber_damping.is_finite()) {
            return Err(MuscleError::OutOfRange {
                muscle: name.to_owned(),
                parameter: "fiber_damping",
                value: spec.fiber_damping,
                requirement: ">= 0",
            });
        }
        let amax = spec.maximum_pennation_angle;
        if !(amax > spec.parameters.pennation_angle_at_optimal
            && amax <= std::f64::consts::FRAC_PI_2)
        {
            return Err(MuscleError::OutOfRange {
                muscle: name.to_owned(),
                parameter: "maximum_pennation_angle",
                value: amax,
                requirement: "in (pennation_angle_at_optimal, π/2]",
            });
        }
        let p = &spec.parameters;
        let fiber_width = p.fiber_width();
        let min_fiber_length = (fiber_width / amax.sin()).max(0.01 * p.optimal_fiber_length);
        let min_fiber_length_along = (min_fiber_length * min_fiber_length
            - fiber_width * fiber_width)
            .max(0.0)
            .sqrt();
        Ok(Self {
            fiber_width,
            max_fiber_speed: p.max_fiber_speed(),
            min_fiber_length,
            min_fiber_length_along,
            fiber_width_squared: fiber_width * fiber_width,
            inv_optimal_fiber_length: 1.0 / p.optimal_fiber_length,
            inv_tendon_slack_length: 1.0 / p.tendon_slack_length,
            inv_max_fiber_speed: 1.0 / p.max_fiber_speed(),
            constants: CurveConstants::of(&spec.curves),
            spec,
        })
    }

    /// The same muscle with another tendon model.
    #[must_use]
    pub fn with_tendon(mut self, tendon: TendonCompliance) -> Self {
        self.spec.tendon = tendon;
        self
    }

    /// The same muscle with other activation dynamics.
    ///
    /// # Errors
    /// The activation model's validation error.
    pub fn with_activation(mut self, activation: ActivationDynamics) -> Result<Self, MuscleError> {
        activation.validate(&self.spec.name)?;
        self.spec.activation = activation;
        Ok(self)
    }

    /// The same muscle with normalised fibre damping β.
    ///
    /// # Errors
    /// [`MuscleError::OutOfRange`] unless β ≥ 0.
    pub fn with_fiber_damping(mut self, fiber_damping: f64) -> Result<Self, MuscleError> {
        self.spec.fiber_damping = fiber_damping;
        Self::from_spec(self.spec)
    }

    /// The same muscle with maximum pennation angle α_max (rad).
    ///
    /// # Errors
    /// [`MuscleError::OutOfRange`] unless α₀ < α_max ≤ π/2.
    pub fn with_maximum_pennation_angle(mut self, angle: f64) -> Result<Self, MuscleError> {
        self.spec.maximum_pennation_angle = angle;
        Self::from_spec(self.spec)
    }

    /// The muscle's name.
    #[must_use]
    pub fn name(&self) -> &str {
        &self.spec.name
    }

    /// F₀, l₀ᴹ, lₛᵀ, α₀, v_max.
    #[must_use]
    pub fn parameters(&self) -> &MuscleParameters {
        &self.spec.parameters
    }

    /// The curve family.
    #[must_use]
    pub fn curves(&self) -> &CurveFamily {
        &self.spec.curves
    }

    /// The tendon model.
    #[must_use]
    pub fn tendon(&self) -> TendonCompliance {
        self.spec.tendon
    }

    /// The activation dynamics.
    #[must_use]
    pub fn activation(&self) -> &ActivationDynamics {
        &self.spec.activation
    }

    /// Normalised fibre damping β.
    #[must_use]
    pub fn fiber_damping(&self) -> f64 {
        self.spec.fiber_damping
    }

    /// Maximum pennation angle α_max (rad).
    #[must_use]
    pub fn maximum_pennation_angle(&self) -> f64 {
        self.spec.maximum_pennation_angle
    }

    /// The full description.
    #[must_use]
    pub fn spec(&self) -> &MusculotendonSpec {
        &self.spec
    }

    /// Fibre width of the fixed-width pennation model h = l₀ᴹ sin α₀ (m).
    #[must_use]
    pub fn fiber_width(&self) -> f64 {
        self.fiber_width
    }

    /// Minimum fibre length of the fixed-width pennation model (m):
    /// max(h/sin α_max, 0.01·l₀ᴹ) with h = l₀ᴹ sin α₀.
    #[must_use]
    pub fn minimum_fiber_length(&self) -> f64 {
        self.min_fiber_length
    }

    /// Minimum fibre length along the tendon √(l_min² − h²) (m).
    pub(crate) fn minimum_fiber_length_along(&self) -> f64 {
        self.min_fiber_length_along
    }

    /// The curves with their cached constants.
    #[inline]
    pub(crate) fn kernel(&self) -> Kernel<'_> {
        Kernel::new(&self.spec.curves, self.constants)
    }

    /// h² (m²).
    #[inline]
    pub(crate) fn fiber_width_squared(&self) -> f64 {
        self.fiber_width_squared
    }

    /// 1/l₀ᴹ (1/m).
    #[inline]
    pub(crate) fn inv_optimal_fiber_length(&self) -> f64 {
        self.inv_optimal_fiber_length
    }

    /// 1/lₛᵀ (1/m).
    #[inline]
    pub(crate) fn inv_tendon_slack_length(&self) -> f64 {
        self.inv_tendon_slack_length
    }

    /// 1/(v_max·l₀ᴹ) (s/m).
    #[inline]
    pub(crate) fn inv_max_fiber_speed(&self) -> f64 {
        self.inv_max_fiber_speed
    }

    /// Checks a state: finite lengths and speeds, activation in [0, 1], l_MT > lₛᵀ.
    pub(crate) fn check_state(
        &self,
        musculotendon_length: f64,
        musculotendon_speed: f64,
        activation: f64,
    ) -> Result<(), MuscleError> {
        let name = || self.spec.name.clone();
        for (quantity, value) in [
            ("musculotendon_length", musculotendon_length),
            ("musculotendon_speed", musculotendon_speed),
            ("activation", activation),
        ] {
            if !value.is_finite() {
                return Err(MuscleError::NonFinite {
                    muscle: name(),
                    quantity,
                    value,
                });
            }
        }
        if !(0.0..=1.0).contains(&activation) {
            return Err(MuscleError::OutOfRange {
                muscle: name(),
                parameter: "activation",
                value: activation,
                requirement: "in [0, 1]",
            });
        }
        let slack = self.spec.parameters.tendon_slack_length;
        if musculotendon_length <= slack {
            return Err(MuscleError::TendonSlackTooLong {
                muscle: name(),
                tendon_slack_length: slack,
                musculotendon_length,
            });
        }
        Ok(())
    }

    /// Fibre state at fibre length along the tendon `along` (m) with the tendon stationary,
    /// so that the fibre velocity along the tendon equals the musculotendon speed:
    /// vᴹ = v_MT·cos α.
    #[inline]
    pub(crate) fn fiber_state_along(
        &self,
        along: f64,
        musculotendon_speed: f64,
        activation: f64,
    ) -> FiberState {
        with_kernel!(self.kernel(), k => self.fiber_state_with(&k, along, musculotendon_speed, activation))
    }

    /// [`Musculotendon::fiber_state_along`] with the family's kernel.
    #[inline]
    fn fiber_state_with<K: HillCurves>(
        &self,
        curves: &K,
        along: f64,
        musculotendon_speed: f64,
        activation: f64,
    ) -> FiberState {
        let fiber_length = (along * along + self.fiber_width_squared).sqrt();
        let cos_pennation = along / fiber_length;
        let norm_fiber_length = fiber_length * self.inv_optimal_fiber_length;
        let norm_fiber_velocity = musculotendon_speed * cos_pennation * self.inv_max_fiber_speed;
        let active_force_length = curves.active_force_length(norm_fiber_length);
        let force_velocity = curves.force_velocity(norm_fiber_velocity, activation);
        let passive_force = curves.passive_force_length(norm_fiber_length);
        FiberState {
            fiber_length,
            norm_fiber_length,
            cos_pennation,
            norm_fiber_velocity,
            active_force_length,
            force_velocity,
            passive_force,
        }
    }

    /// Rigid-tendon fibre state at musculotendon length `musculotendon_length` (m) and
    /// lengthening speed `musculotendon_speed` (m/s); f_V is evaluated at `activation`
    /// (only Thelen's depends on it).
    ///
    /// # Errors
    /// [`MuscleError::NonFinite`], [`MuscleError::OutOfRange`] (activation) or
    /// [`MuscleError::TendonSlackTooLong`] if lₛᵀ ≥ l_MT.
    pub fn rigid_tendon_state(
        &self,
        musculotendon_length: f64,
        musculotendon_speed: f64,
        activation: f64,
    ) -> Result<FiberState, MuscleError> {
        self.check_state(musculotendon_length, musculotendon_speed, activation)?;
        let along = musculotendon_length - self.spec.parameters.tendon_slack_length;
        Ok(self.fiber_state_along(along, musculotendon_speed, activation))
    }

    /// Rigid-tendon musculotendon force (N) at activation a:
    /// F = F₀·(a·f_L·f_V + f_PE + β·ṽ)·cos α.
    ///
    /// # Errors
    /// As [`Musculotendon::rigid_tendon_state`].
    ///
    /// ```
    /// use muscle::{CurveFamily, MuscleParameters, Musculotendon};
    /// // F₀ = 1000 N, l₀ = 0.1 m, lₛᵀ = 0.2 m, no pennation: at l_MT = 0.3 m the fibre is at
    /// // optimal length, so at rest F = 1000·(a·1·1 + f_PE(1)) with De Groote's
    /// // f_PE(1) = 0.0182288…
    /// let m = Musculotendon::new("m", MuscleParameters::default(), CurveFamily::default())?;
    /// let f = m.rigid_tendon_force(0.3, 0.0, 0.5)?;
    /// assert!((f - 1000.0 * (0.5 + 0.018_228_8)).abs() < 1e-3);
    /// # Ok::<(), muscle::MuscleError>(())
    /// ```
    pub fn rigid_tendon_force(
        &self,
        musculotendon_length: f64,
        musculotendon_speed: f64,
        activation: f64,
    ) -> Result<f64, MuscleError> {
        let s = self.rigid_tendon_state(musculotendon_length, musculotendon_speed, activation)?;
        Ok(self.spec.parameters.max_isometric_force
            * (activation * s.active_force_length * s.force_velocity
                + s.passive_force
                + self.spec.fiber_damping * s.norm_fiber_velocity)
            * s.cos_pennation)
    }

    /// The affine map a ↦ F(a) = gain·a + bias of the rigid-tendon force (static
    /// optimisation). Exact for De Groote and Millard curves; Thelen's f_V depends on a,
    /// so there f_V is taken at a = 1 (exact at a = 1 and whenever ṽ = 0).
    ///
    /// # Errors
    /// As [`Musculotendon::rigid_tendon_state`].
    ///
    /// ```
    /// use muscle::{CurveFamily, MuscleParameters, Musculotendon};
    /// let m = Musculotendon::new("m", MuscleParameters::default(), CurveFamily::default())?;
    /// let map = m.force_affine(0.3, 0.0)?;
    /// assert!((map.gain - 1000.0).abs() < 1e-9); // f_L(1) = f_V(0) = 1
    /// # Ok::<(), muscle::MuscleError>(())
    /// ```
    pub fn force_affine(
        &self,
        musculotendon_length: f64,
        musculotendon_speed: f64,
    ) -> Result<ForceAffine, MuscleError> {
        let s = self.rigid_tendon_state(musculotendon_length, musculotendon_speed, 1.0)?;
        let f0 = self.spec.parameters.max_isometric_force;
        Ok(ForceAffine {
            gain: f0 * s.active_force_length * s.force_velocity * s.cos_pennation,
            bias: f0
                * (s.passive_force + self.spec.fiber_damping * s.norm_fiber_velocity)
                * s.cos_pennation,
        })
    }

    /// Maximum tension Hill's model allows at this length and speed (rigid tendon, a = 1):
    /// f_max = F₀·(f_L·f_V + f_PE + β·ṽ)·cos α (N). The upper bound of the whole-body
    /// tension LP. With a compliant tendon, the corresponding bound is
    /// `tendon_force(l_MT, v_MT, 1.0)` (equilibrium at full activation).
    ///
    /// # Errors
    /// As [`Musculotendon::rigid_tendon_state`].
    ///
    /// ```
    /// use muscle::{CurveFamily, MuscleParameters, Musculotendon};
    /// let m = Musculotendon::new("m", MuscleParameters::default(), CurveFamily::default())?;
    /// assert!((m.max_tension(0.3, 0.0)? - 1018.2288).abs() < 1e-3);
    /// # Ok::<(), muscle::MuscleError>(())
    /// ```
    pub fn max_tension(
        &self,
        musculotendon_length: f64,
        musculotendon_speed: f64,
    ) -> Result<f64, MuscleError> {
        self.rigid_tendon_force(musculotendon_length, musculotendon_speed, 1.0)
    }

    /// Tendon force (N) with the muscle's own tendon model: the rigid-tendon force, or the
    /// tendon force of the compliant equilibrium ([`Musculotendon::equilibrium`]).
    ///
    /// # Errors
    /// As [`Musculotendon::rigid_tendon_state`] or [`Musculotendon::equilibrium`].
    pub fn tendon_force(
        &self,
        musculotendon_length: f64,
        musculotendon_speed: f64,
        activation: f64,
    ) -> Result<f64, MuscleError> {
        match self.spec.tendon {
            TendonCompliance::Rigid => {
                self.rigid_tendon_force(musculotendon_length, musculotendon_speed, activation)
            }
            TendonCompliance::Compliant => Ok(self
                .equilibrium(musculotendon_length, musculotendon_speed, activation)?
                .tendon_force),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{DeGrooteCurves, MillardCurves, ThelenCurves};

    fn families() -> [CurveFamily; 4] {
        [
            CurveFamily::DeGroote(DeGrooteCurves::opensim()),
            CurveFamily::DeGroote(DeGrooteCurves::paper()),
            CurveFamily::Thelen(ThelenCurves::default()),
            CurveFamily::Millard(MillardCurves::default()),
        ]
    }

    fn pennate() -> MuscleParameters {
        MuscleParameters {
            max_isometric_force: 800.0,
            optimal_fiber_length: 0.06,
            tendon_slack_length: 0.25,
            pennation_angle_at_optimal: 0.3,
            max_contraction_velocity: 10.0,
        }
    }

    #[test]
    fn bad_parameters_are_typed_errors_naming_muscle_and_parameter() {
        let cases: [(&str, MuscleParameters); 5] = [
            (
                "optimal_fiber_length",
                MuscleParameters {
                    optimal_fiber_length: 0.0,
                    ..pennate()
                },
            ),
            (
                "optimal_fiber_length",
                MuscleParameters {
                    optimal_fiber_length: -0.1,
                    ..pennate()
                },
            ),
            (
                "max_isometric_force",
                MuscleParameters {
                    max_isometric_force: 0.0,
                    ..pennate()
                },
            ),
            (
                "max_isometric_force",
                MuscleParameters {
                    max_isometric_force: f64::NAN,
                    ..pennate()
                },
            ),
            (
                "tendon_slack_length",
                MuscleParameters {
                    tendon_slack_length: -1.0,
                    ..pennate()
                },
            ),
        ];
        for (parameter, p) in cases {
            let err = Musculotendon::new("soleus_r", p, CurveFamily::default()).unwrap_err();
            match &err {
                MuscleError::NonPositive {
                    muscle,
                    parameter: got,
                    ..
                } => {
                    assert_eq!(muscle, "soleus_r");
                    assert_eq!(*got, parameter);
                }
                other => panic!("unexpected {other:?}"),
            }
            let text = err.to_string();
            assert!(
                text.contains("soleus_r") && text.contains(parameter),
                "{text}"
            );
        }
        let p = MuscleParameters {
            pennation_angle_at_optimal: 1.6,
            ..pennate()
        };
        assert!(matches!(
            Musculotendon::new("m", p, CurveFamily::default()),
            Err(MuscleError::OutOfRange {
                parameter: "pennation_angle_at_optimal",
                ..
            })
        ));
    }

    #[test]
    fn bad_states_are_typed_errors() {
        let m = Musculotendon::new("tib_ant_l", pennate(), CurveFamily::default()).expect("valid");
        // tendon slack length 0.25 m longer than the musculotendon length
        for result in [
            m.rigid_tendon_force(0.2, 0.0, 0.5).map(|_| ()),
            m.equilibrium(0.2, 0.0, 0.5).map(|_| ()),
            m.max_tension(0.25, 0.0).map(|_| ()),
        ] {
            match result {
                Err(MuscleError::TendonSlackTooLong {
                    muscle,
                    tendon_slack_length,
                    ..
                }) => {
                    assert_eq!(muscle, "tib_ant_l");
                    assert_eq!(tendon_slack_length, 0.25);
                }
                other => panic!("unexpected {other:?}"),
            }
        }
        for (lmt, v, a, quantity) in [
            (f64::NAN, 0.0, 0.5, "musculotendon_length"),
            (0.3, f64::INFINITY, 0.5, "musculotendon_speed"),
            (0.3, 0.0, f64::NAN, "activation"),
        ] {
            for result in [
                m.rigid_tendon_force(lmt, v, a).map(|_| ()),
                m.equilibrium(lmt, v, a).map(|_| ()),
            ] {
                assert!(
                    matches!(&result, Err(MuscleError::NonFinite { muscle, quantity: q, .. })
                        if muscle == "tib_ant_l" && *q == quantity),
                    "{result:?}"
                );
            }
        }
        assert!(matches!(
            m.equilibrium(0.3, 0.0, 1.5),
            Err(MuscleError::OutOfRange {
                parameter: "activation",
                ..
            })
        ));
    }

    // at l_MT = lₛᵀ + l₀ᴹ cos α₀ (rigid tendon) the fibre is at optimal length, and at rest
    // F = F₀(a·f_L(1)·f_V(0) + f_PE(1))·cos α₀
    #[test]
    fn rigid_force_at_optimal_length() {
        for curves in families() {
            let p = pennate();
            let m = Musculotendon::new("m", p, curves.clone()).expect("valid");
            let lmt =
                p.tendon_slack_length + p.optimal_fiber_length * p.pennation_angle_at_optimal.cos();
            let s = m.rigid_tendon_state(lmt, 0.0, 0.7).expect("state");
            assert!((s.norm_fiber_length - 1.0).abs() < 1e-12);
            assert!((s.cos_pennation - p.pennation_angle_at_optimal.cos()).abs() < 1e-12);
            let expected = p.max_isometric_force
                * (0.7 * curves.active_force_length(1.0) * curves.force_velocity(0.0, 0.7)
                    + curves.passive_force_length(1.0))
                * p.pennation_angle_at_optimal.cos();
            let f = m.rigid_tendon_force(lmt, 0.0, 0.7).expect("force");
            assert!(
                (f - expected).abs() <= 1e-12 * expected.abs(),
                "{f} vs {expected}"
            );
        }
    }

    // gain·a + bias equals the force for every activation (exact where f_V does not depend on
    // a); max tension is the force at a = 1
    #[test]
    fn affine_map_and_max_tension() {
        for curves in families() {
            let thelen = matches!(curves, CurveFamily::Thelen(_));
            let m = Musculotendon::new("m", pennate(), curves)
                .and_then(|m| m.with_fiber_damping(0.1))
                .expect("valid");
            for (lmt, v) in [(0.30, 0.0), (0.32, -0.2), (0.29, 0.15)] {
                let map = m.force_affine(lmt, v).expect("map");
                let fmax = m.max_tension(lmt, v).expect("fmax");
                assert!((map.at(1.0) - fmax).abs() <= 1e-12 * fmax.abs().max(1.0));
                for a in [0.0, 0.25, 0.6, 1.0] {
                    let f = m.rigid_tendon_force(lmt, v, a).expect("force");
                    if !thelen || v == 0.0 || a == 1.0 {
                        assert!(
                            (map.at(a) - f).abs() <= 1e-12 * f.abs().max(1.0),
                            "{f} vs {}",
                            map.at(a)
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn serde_round_trip_per_family() {
        for curves in families() {
            let m = Musculotendon::new("rect_fem_r", pennate(), curves)
                .expect("valid")
                .with_tendon(TendonCompliance::Rigid);
            let json = serde_json::to_string(&m).expect("serialise");
            let back: Musculotendon = serde_json::from_str(&json).expect("deserialise");
            assert_eq!(back, m);
        }
        // defaults fill in everything but name and parameters
        let json = r#"{"name": "m", "parameters": {"max_isometric_force": 100.0,
            "optimal_fiber_length": 0.1, "tendon_slack_length": 0.2,
            "pennation_angle_at_optimal": 0.0, "max_contraction_velocity": 10.0}}"#;
        let m: Musculotendon = serde_json::from_str(json).expect("parse");
        // deserialising validates
        let bad = json.replace(
            "\"optimal_fiber_length\": 0.1",
            "\"optimal_fiber_length\": 0.0",
        );
        assert_ne!(bad, json);
        let err = serde_json::from_str::<Musculotendon>(&bad)
            .unwrap_err()
            .to_string();
        assert!(err.contains("optimal_fiber_length"), "{err}");
        assert_eq!(m.curves(), &CurveFamily::default());
        assert_eq!(m.tendon(), TendonCompliance::Compliant);
        assert!((m.maximum_pennation_angle() - 0.1_f64.acos()).abs() < 1e-15);
        let json = r#"{"family": "thelen", "active_shape": 0.5, "passive_shape": 4.0,
            "passive_strain_at_one_norm_force": 0.6, "tendon_strain_at_one_norm_force": 0.033,
            "velocity_shape": 0.3, "max_lengthening_force": 1.8,
            "linear_extrapolation_threshold": 0.95}"#;
        let c: CurveFamily = serde_json::from_str(json).expect("thelen family");
        assert!(matches!(c, CurveFamily::Thelen(t) if t.active_shape == 0.5));
    }
}
