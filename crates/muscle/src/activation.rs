//! Activation dynamics: excitation u (or e) ↦ activation rate ȧ.

use crate::MuscleError;

/// First-order activation dynamics with activation-dependent time constants
/// (OpenSim `MuscleFirstOrderActivationDynamicModel`, used by Thelen 2003 and Millard 2012):
///
/// ȧ = (u − a)/τ, τ = τ_act·(0.5 + 1.5a) if u > a, else τ_deact/(0.5 + 1.5a),
///
/// with a clamped to [a_min, 1] before use. Defaults are Thelen's (OpenSim 4.6);
/// [`FirstOrderActivation::millard`] gives Millard's 0.010/0.040 s.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FirstOrderActivation {
    /// Activation time constant τ_act (s). Default: 0.015.
    pub activation_time_constant: f64,
    /// Deactivation time constant τ_deact (s). Default: 0.050.
    pub deactivation_time_constant: f64,
    /// Minimum activation a_min, in [0, 1). Default: 0.01.
    pub minimum_activation: f64,
}

impl Default for FirstOrderActivation {
    fn default() -> Self {
        Self {
            activation_time_constant: 0.015,
            deactivation_time_constant: 0.050,
            minimum_activation: 0.01,
        }
    }
}

impl FirstOrderActivation {
    /// Millard 2012's OpenSim defaults: τ_act = 0.010 s, τ_deact = 0.040 s, a_min = 0.01.
    #[must_use]
    pub fn millard() -> Self {
        Self {
            activation_time_constant: 0.010,
            deactivation_time_constant: 0.040,
            minimum_activation: 0.01,
        }
    }

    /// The time constant τ (s) in force at activation a and excitation u.
    ///
    /// ```
    /// let act = muscle::FirstOrderActivation::default();
    /// // rising from rest: τ = 0.015·0.5 = 7.5 ms (a is clamped to a_min = 0.01 first)
    /// assert!((act.time_constant(0.0, 1.0) - 0.015 * (0.5 + 1.5 * 0.01)).abs() < 1e-15);
    /// ```
    #[must_use]
    pub fn time_constant(&self, activation: f64, excitation: f64) -> f64 {
        let a = activation.clamp(self.minimum_activation, 1.0);
        if excitation > a {
            self.activation_time_constant * (0.5 + 1.5 * a)
        } else {
            self.deactivation_time_constant / (0.5 + 1.5 * a)
        }
    }

    /// Activation rate ȧ (1/s) at activation a and excitation u.
    ///
    /// ```
    /// let act = muscle::FirstOrderActivation { minimum_activation: 0.0, ..Default::default() };
    /// // ȧ(a = 0, u = 1) = 1/(0.015·0.5) = 133.33 s⁻¹
    /// assert!((act.derivative(0.0, 1.0) - 1.0 / 0.0075).abs() < 1e-9);
    /// ```
    #[must_use]
    pub fn derivative(&self, activation: f64, excitation: f64) -> f64 {
        let a = activation.clamp(self.minimum_activation, 1.0);
        (excitation - a) / self.time_constant(a, excitation)
    }

    /// Checks the constants.
    ///
    /// # Errors
    /// [`MuscleError::NonPositive`] for a non-positive time constant,
    /// [`MuscleError::OutOfRange`] for a_min outside [0, 1).
    pub fn validate(&self, muscle: &str) -> Result<(), MuscleError> {
        positive(
            muscle,
            "activation_time_constant",
            self.activation_time_constant,
        )?;
        positive(
            muscle,
            "deactivation_time_constant",
            self.deactivation_time_constant,
        )?;
        if !(0.0..1.0).contains(&self.minimum_activation) {
            return Err(MuscleError::OutOfRange {
                muscle: muscle.to_owned(),
                parameter: "minimum_activation",
                value: self.minimum_activation,
                requirement: "in [0, 1)",
            });
        }
        Ok(())
    }
}

/// De Groote et al. 2016 activation dynamics (paper eqs. 1–2; OpenSim
/// `DeGrooteFregly2016Muscle`), with a tanh-smoothed switch between the time constants:
///
/// f = ½·tanh(b(e − a)), z = 0.5 + 1.5a,
/// ȧ = [(f + ½)/(τ_a·z) + (½ − f)·z/τ_d]·(e − a).
///
/// The published smoothing is b = 0.1, so soft that both time constants blend
/// (ȧ(e = 1, a = 0) = 77.06 s⁻¹ instead of 133.3 s⁻¹); the default here is b = 10, as
/// OpenSim recommends.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DeGrooteActivation {
    /// Activation time constant τ_a (s). Default: 0.015.
    pub activation_time_constant: f64,
    /// Deactivation time constant τ_d (s). Default: 0.060.
    pub deactivation_time_constant: f64,
    /// Smoothing b of the switch (OpenSim `activation_dynamics_smoothing`). Default: 10
    /// (published: 0.1).
    pub smoothing: f64,
}

impl Default for DeGrooteActivation {
    fn default() -> Self {
        Self {
            activation_time_constant: 0.015,
            deactivation_time_constant: 0.060,
            smoothing: 10.0,
        }
    }
}

impl DeGrooteActivation {
    /// Activation rate ȧ (1/s) at activation a and excitation e.
    ///
    /// ```
    /// let published = muscle::DeGrooteActivation { smoothing: 0.1, ..Default::default() };
    /// assert!((published.derivative(0.0, 1.0) - 77.06).abs() < 0.01);
    /// ```
    #[must_use]
    pub fn derivative(&self, activation: f64, excitation: f64) -> f64 {
        let f = 0.5 * (self.smoothing * (excitation - activation)).tanh();
        let z = 0.5 + 1.5 * activation;
        ((f + 0.5) / (self.activation_time_constant * z)
            + (0.5 - f) * z / self.deactivation_time_constant)
            * (excitation - activation)
    }

    /// Checks the constants.
    ///
    /// # Errors
    /// [`MuscleError::NonPositive`] for a non-positive time constant or smoothing.
    pub fn validate(&self, muscle: &str) -> Result<(), MuscleError> {
        positive(
            muscle,
            "activation_time_constant",
            self.activation_time_constant,
        )?;
        positive(
            muscle,
            "deactivation_time_constant",
            self.deactivation_time_constant,
        )?;
        positive(muscle, "smoothing", self.smoothing)
    }
}

/// The activation dynamics of one muscle, serialised with a `model` tag
/// (`"first_order"`, `"de_groote"`).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "model", rename_all = "snake_case")]
pub enum ActivationDynamics {
    /// Thelen/Millard first-order model.
    FirstOrder(FirstOrderActivation),
    /// De Groote's tanh-smoothed model.
    DeGroote(DeGrooteActivation),
}

impl Default for ActivationDynamics {
    fn default() -> Self {
        Self::DeGroote(DeGrooteActivation::default())
    }
}

impl ActivationDynamics {
    /// Activation rate ȧ (1/s) at activation a and excitation u.
    ///
    /// ```
    /// let act = muscle::ActivationDynamics::default();
    /// assert_eq!(act.derivative(0.3, 0.3), 0.0);
    /// ```
    #[must_use]
    pub fn derivative(&self, activation: f64, excitation: f64) -> f64 {
        match self {
            Self::FirstOrder(m) => m.derivative(activation, excitation),
            Self::DeGroote(m) => m.derivative(activation, excitation),
        }
    }

    /// Checks the constants.
    ///
    /// # Errors
    /// See [`FirstOrderActivation::validate`] and [`DeGrooteActivation::validate`].
    pub fn validate(&self, muscle: &str) -> Result<(), MuscleError> {
        match self {
            Self::FirstOrder(m) => m.validate(muscle),
            Self::DeGroote(m) => m.validate(muscle),
        }
    }
}

fn positive(muscle: &str, parameter: &'static str, value: f64) -> Result<(), MuscleError> {
    if value > 0.0 && value.is_finite() {
        Ok(())
    } else {
        Err(MuscleError::NonPositive {
            muscle: muscle.to_owned(),
            parameter,
            value,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::test_support::close;

    // optim_muscle.md §4.4: 7.5, 25, 25 and 97.1 ms (Thelen/OpenSim defaults, a_min = 0 for
    // the a = 0 case)
    #[test]
    fn time_constants() {
        let m = FirstOrderActivation {
            minimum_activation: 0.0,
            ..Default::default()
        };
        close(m.time_constant(0.0, 1.0), 0.0075, 1e-15, "τ(u=1, a=0)");
        close(m.time_constant(1.0, 1.0), 0.025, 1e-15, "τ(u=1, a=1)");
        close(m.time_constant(1.0, 0.0), 0.025, 1e-15, "τ(u=0, a=1)");
        close(m.time_constant(0.01, 0.0), 0.0971, 5e-5, "τ(u=0, a=0.01)");
    }

    /// Classical RK4 of ȧ = f(a) over [0, t] with n steps.
    fn rk4(f: impl Fn(f64) -> f64, a0: f64, t: f64, n: usize) -> f64 {
        let dt = t / n as f64;
        let mut a = a0;
        for _ in 0..n {
            let k1 = f(a);
            let k2 = f(a + 0.5 * dt * k1);
            let k3 = f(a + 0.5 * dt * k2);
            let k4 = f(a + dt * k3);
            a += dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
        }
        a
    }

    /// Closed-form activation step response a(t) for u > a₀: the solution of
    /// t/τ_act = (0.5 + 1.5u)·ln((u − a₀)/(u − a)) − 1.5(a − a₀), found by bisection.
    fn activation_closed_form(tau: f64, u: f64, a0: f64, t: f64) -> f64 {
        let time = |a: f64| tau * ((0.5 + 1.5 * u) * ((u - a0) / (u - a)).ln() - 1.5 * (a - a0));
        let (mut lo, mut hi) = (a0, u);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if time(mid) < t { lo = mid } else { hi = mid }
        }
        0.5 * (lo + hi)
    }

    /// Closed-form deactivation a(t) for u < a₀: with K = exp((0.5 + 1.5u)t/τ_d)·
    /// (0.5 + 1.5a₀)/(a₀ − u), a = (0.5 + K·u)/(K − 1.5).
    fn deactivation_closed_form(tau: f64, u: f64, a0: f64, t: f64) -> f64 {
        let k = ((0.5 + 1.5 * u) * t / tau).exp() * (0.5 + 1.5 * a0) / (a0 - u);
        (0.5 + k * u) / (k - 1.5)
    }

    // RK4 with dt = 1e-5 s against τ ≥ 7.5 ms: global error ~ (dt/τ)⁴ ≈ 1e-12; tolerance 1e-9
    #[test]
    fn first_order_step_responses_match_closed_form() {
        let m = FirstOrderActivation {
            minimum_activation: 0.0,
            ..Default::default()
        };
        for (u, a0) in [(1.0, 0.0), (0.6, 0.05), (0.3, 0.2)] {
            for t in [0.002, 0.01, 0.05] {
                let num = rk4(|a| m.derivative(a, u), a0, t, (t / 1e-5) as usize);
                let exact = activation_closed_form(m.activation_time_constant, u, a0, t);
                close(
                    num,
                    exact,
                    1e-9,
                    &format!("activation u = {u}, a0 = {a0}, t = {t}"),
                );
            }
        }
        for (u, a0) in [(0.0, 1.0), (0.2, 0.9), (0.05, 0.3)] {
            for t in [0.005, 0.03, 0.2] {
                let num = rk4(|a| m.derivative(a, u), a0, t, (t / 1e-5) as usize);
                let exact = deactivation_closed_form(m.deactivation_time_constant, u, a0, t);
                close(
                    num,
                    exact,
                    1e-9,
                    &format!("deactivation u = {u}, a0 = {a0}, t = {t}"),
                );
            }
        }
    }

    // ȧ(e = 1, a = 0): 77.06 s⁻¹ with the published b = 0.1 and 1/(0.015·0.5) with b = 10
    // (optim_muscle.md §4.3)
    #[test]
    fn degroote_rates() {
        let published = DeGrooteActivation {
            smoothing: 0.1,
            ..Default::default()
        };
        close(published.derivative(0.0, 1.0), 77.06, 5e-3, "b = 0.1");
        close(
            DeGrooteActivation::default().derivative(0.0, 1.0),
            1.0 / 0.0075,
            1e-5,
            "b = 10",
        );
    }

    // with a switch so sharp that tanh(b(e − a)) = ±1 exactly in f64 while |e − a| ≥ 0.05,
    // De Groote's model is the first-order model with τ_a, τ_d: its step response follows the
    // same closed forms (tolerance as above)
    #[test]
    fn sharp_degroote_step_matches_first_order_closed_form() {
        let dg = DeGrooteActivation {
            smoothing: 1e3,
            ..Default::default()
        };
        // up from 0 to e = 1, until a ≈ 0.8
        let t = 0.01;
        let num = rk4(|a| dg.derivative(a, 1.0), 0.0, t, 1000);
        let exact = activation_closed_form(0.015, 1.0, 0.0, t);
        assert!(exact < 0.95);
        close(num, exact, 1e-9, "activation");
        // down from 1 to e = 0, until a ≈ 0.3
        let t = 0.05;
        let num = rk4(|a| dg.derivative(a, 0.0), 1.0, t, 5000);
        let exact = deactivation_closed_form(0.060, 0.0, 1.0, t);
        assert!(exact > 0.05);
        close(num, exact, 1e-9, "deactivation");
    }

    #[test]
    fn opensim_clamps_activation() {
        let m = FirstOrderActivation::default();
        assert_eq!(m.derivative(-1.0, 0.5), m.derivative(0.01, 0.5));
        assert_eq!(m.derivative(2.0, 0.5), m.derivative(1.0, 0.5));
    }

    #[test]
    fn validation_and_serde() {
        let bad = ActivationDynamics::FirstOrder(FirstOrderActivation {
            deactivation_time_constant: 0.0,
            ..Default::default()
        });
        assert!(matches!(
            bad.validate("m"),
            Err(MuscleError::NonPositive {
                parameter: "deactivation_time_constant",
                ..
            })
        ));
        for act in [
            ActivationDynamics::default(),
            ActivationDynamics::FirstOrder(FirstOrderActivation::millard()),
        ] {
            let json = serde_json::to_string(&act).expect("serialise");
            assert_eq!(
                serde_json::from_str::<ActivationDynamics>(&json).expect("parse"),
                act
            );
        }
    }
}
