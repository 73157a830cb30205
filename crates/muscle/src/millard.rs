//! Millard 2012 curves (OpenSim `Millard2012EquilibriumMuscle`): quintic Bézier curves built
//! from a handful of physiological parameters, following the construction of OpenSim's
//! `SmoothSegmentedFunctionFactory` (Millard M, Uchida T, Seth A, Delp SL (2013) "Flexing
//! computational muscle: modeling and simulation of musculotendon dynamics", J Biomech Eng
//! 135(2)).
//!
//! Parameters are serialised; the Bézier control points are rebuilt (and the parameters
//! re-validated) on deserialisation.

use crate::HillCurves;
use crate::MuscleError;
use crate::bezier::{CornerError, SegmentedCurve, corner, scale_curviness};

/// Parameters of the active force–length curve (OpenSim `ActiveForceLengthCurve`).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ActiveForceLengthParameters {
    /// Normalised fibre length where the curve reaches its minimum on the ascending side.
    /// Default: 0.47 − 0.0259 = 0.4441.
    pub min_norm_active_fiber_length: f64,
    /// Start of the shallow ascending limb. Default: 0.73.
    pub transition_norm_fiber_length: f64,
    /// Normalised fibre length where the descending limb reaches its minimum. Default: 1.8123.
    pub max_norm_active_fiber_length: f64,
    /// Slope of the shallow ascending limb. Default: 0.8616.
    pub shallow_ascending_slope: f64,
    /// Minimum value of the curve. Default: 0.1.
    pub minimum_value: f64,
}

impl Default for ActiveForceLengthParameters {
    fn default() -> Self {
        Self {
            min_norm_active_fiber_length: 0.47 - 0.0259,
            transition_norm_fiber_length: 0.73,
            max_norm_active_fiber_length: 1.8123,
            shallow_ascending_slope: 0.8616,
            minimum_value: 0.1,
        }
    }
}

/// Parameters of the force–velocity curve (OpenSim `ForceVelocityCurve`); velocity is in
/// units of v_max, negative when shortening.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ForceVelocityParameters {
    /// Slope at ṽ = −1. Default: 0.
    pub concentric_slope_at_vmax: f64,
    /// Slope at ṽ = −0.9. Default: 0.25.
    pub concentric_slope_near_vmax: f64,
    /// Slope at ṽ = 0. Default: 5.
    pub isometric_slope: f64,
    /// Slope at ṽ = 1. Default: 0.
    pub eccentric_slope_at_vmax: f64,
    /// Slope at ṽ = 0.9. Default: 0.15.
    pub eccentric_slope_near_vmax: f64,
    /// f_V at ṽ = 1. Default: 1.4.
    pub max_eccentric_velocity_force_multiplier: f64,
    /// Curviness of the concentric side, in [0, 1]. Default: 0.6.
    pub concentric_curviness: f64,
    /// Curviness of the eccentric side, in [0, 1]. Default: 0.9.
    pub eccentric_curviness: f64,
}

impl Default for ForceVelocityParameters {
    fn default() -> Self {
        Self {
            concentric_slope_at_vmax: 0.0,
            concentric_slope_near_vmax: 0.25,
            isometric_slope: 5.0,
            eccentric_slope_at_vmax: 0.0,
            eccentric_slope_near_vmax: 0.15,
            max_eccentric_velocity_force_multiplier: 1.4,
            concentric_curviness: 0.6,
            eccentric_curviness: 0.9,
        }
    }
}

/// Parameters of the passive fibre force–length curve (OpenSim `FiberForceLengthCurve`).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FiberForceLengthParameters {
    /// Fibre strain at which the passive force starts. Default: 0.
    pub strain_at_zero_force: f64,
    /// Fibre strain at one normalised force. Default: 0.7.
    pub strain_at_one_norm_force: f64,
    /// Stiffness of the low-force region. Default: 0.2.
    pub stiffness_at_low_force: f64,
    /// Stiffness at one normalised force. Default: 2/(0.7 − 0) (OpenSim's fitted value).
    pub stiffness_at_one_norm_force: f64,
    /// Curviness in [0, 1]. Default: 0.75.
    pub curviness: f64,
}

impl Default for FiberForceLengthParameters {
    fn default() -> Self {
        Self {
            strain_at_zero_force: 0.0,
            strain_at_one_norm_force: 0.7,
            stiffness_at_low_force: 0.2,
            stiffness_at_one_norm_force: 2.0 / 0.7,
            curviness: 0.75,
        }
    }
}

/// Parameters of the tendon force–length curve (OpenSim `TendonForceLengthCurve`).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TendonForceLengthParameters {
    /// Tendon strain at one normalised force. Default: 0.049.
    pub strain_at_one_norm_force: f64,
    /// Stiffness at one normalised force. Default: 1.375/0.049 (OpenSim's fitted value).
    pub stiffness_at_one_norm_force: f64,
    /// Normalised force at the end of the toe region. Default: 2/3.
    pub norm_force_at_toe_end: f64,
    /// Curviness in [0, 1]. Default: 0.5.
    pub curviness: f64,
}

impl Default for TendonForceLengthParameters {
    fn default() -> Self {
        Self {
            strain_at_one_norm_force: 0.049,
            stiffness_at_one_norm_force: 1.375 / 0.049,
            norm_force_at_toe_end: 2.0 / 3.0,
            curviness: 0.5,
        }
    }
}

/// All four Millard curve parameter sets; the serialised form of [`MillardCurves`].
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MillardCurveParameters {
    /// Active force–length.
    pub active_force_length: ActiveForceLengthParameters,
    /// Force–velocity.
    pub force_velocity: ForceVelocityParameters,
    /// Passive fibre force–length.
    pub fiber_force_length: FiberForceLengthParameters,
    /// Tendon force–length.
    pub tendon_force_length: TendonForceLengthParameters,
}

/// Millard 2012 curves: the parameters and the Bézier curves built from them.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(try_from = "MillardCurveParameters", into = "MillardCurveParameters")]
pub struct MillardCurves {
    parameters: MillardCurveParameters,
    active: SegmentedCurve,
    velocity: SegmentedCurve,
    passive: SegmentedCurve,
    tendon: SegmentedCurve,
}

impl Default for MillardCurves {
    fn default() -> Self {
        // OpenSim's defaults satisfy every construction check (tested)
        Self::new(MillardCurveParameters::default()).unwrap_or_else(|_| unreachable!())
    }
}

impl TryFrom<MillardCurveParameters> for MillardCurves {
    type Error = MuscleError;
    fn try_from(parameters: MillardCurveParameters) -> Result<Self, MuscleError> {
        Self::new(parameters)
    }
}

impl From<MillardCurves> for MillardCurveParameters {
    fn from(curves: MillardCurves) -> Self {
        curves.parameters
    }
}

/// Checks a requirement, producing [`MuscleError::InvalidCurve`].
fn require(
    ok: bool,
    curve: &'static str,
    parameter: &'static str,
    value: f64,
    requirement: &'static str,
) -> Result<(), MuscleError> {
    if ok {
        Ok(())
    } else {
        Err(MuscleError::InvalidCurve {
            muscle: String::new(),
            curve,
            parameter,
            value,
            requirement,
        })
    }
}

fn curviness_ok(curve: &'static str, parameter: &'static str, k: f64) -> Result<(), MuscleError> {
    require((0.0..=1.0).contains(&k), curve, parameter, k, "in [0, 1]")
}

/// Builds one corner, turning a geometric failure into a curve error.
fn corner_of(
    curve: &'static str,
    start: (f64, f64, f64),
    end: (f64, f64, f64),
    c: f64,
) -> Result<crate::bezier::QuinticSegment, MuscleError> {
    corner(start, end, c).map_err(|e| MuscleError::InvalidCurve {
        muscle: String::new(),
        curve,
        parameter: "corner",
        value: start.0,
        requirement: match e {
            CornerError::Curviness => "a curviness in [0, 1]",
            CornerError::NotCShaped => "consistent with a C-shaped Bézier corner",
        },
    })
}

const ROOT_EPS: f64 = 1.490_116_119_384_765_6e-8; // √ε

fn build_active(p: &ActiveForceLengthParameters) -> Result<SegmentedCurve, MuscleError> {
    const CURVE: &str = "active_force_length";
    let (x0, x1, x2, x3) = (
        p.min_norm_active_fiber_length,
        p.transition_norm_fiber_length,
        1.0,
        p.max_norm_active_fiber_length,
    );
    let (ylow, dydx) = (p.minimum_value, p.shallow_ascending_slope);
    require(x0 >= 0.0, CURVE, "min_norm_active_fiber_length", x0, ">= 0")?;
    require(
        x1 > x0 + ROOT_EPS && x2 > x1 + ROOT_EPS,
        CURVE,
        "transition_norm_fiber_length",
        x1,
        "in (min_norm_active_fiber_length, 1)",
    )?;
    require(
        x3 > x2 + ROOT_EPS,
        CURVE,
        "max_norm_active_fiber_length",
        x3,
        "> 1",
    )?;
    require(ylow >= 0.0, CURVE, "minimum_value", ylow, ">= 0")?;
    require(
        dydx >= 0.0 && dydx < (1.0 - ylow) / (x2 - x1),
        CURVE,
        "shallow_ascending_slope",
        dydx,
        "in [0, (1 − minimum_value)/(1 − transition_norm_fiber_length))",
    )?;
    // OpenSim's ActiveForceLengthCurve always uses curviness 1
    let c = scale_curviness(1.0);
    // knot points of the five corners
    let x_delta = 0.05 * x2;
    let xs = x2 - x_delta;
    let y1 = 1.0 - dydx * (xs - x1);
    let dydx01 = 1.25 * y1 / (x1 - x0);
    let x01 = x0 + 0.5 * (x1 - x0);
    let y01 = 0.5 * y1;
    let x1s = x1 + 0.5 * (xs - x1);
    let y1s = y1 + 0.5 * (1.0 - y1);
    let x23 = (x2 + x_delta) + 0.5 * (x3 - (x2 + x_delta));
    let y23 = 0.5;
    let dydx23 = -1.0 / ((x3 - x_delta) - (x2 + x_delta));
    let knots = [
        (x0, ylow, 0.0),
        (x01, y01, dydx01),
        (x1s, y1s, dydx),
        (x2, 1.0, 0.0),
        (x23, y23, dydx23),
        (x3, ylow, 0.0),
    ];
    let mut segments = Vec::with_capacity(5);
    for pair in knots.windows(2) {
        segments.push(corner_of(CURVE, pair[0], pair[1], c)?);
    }
    Ok(SegmentedCurve {
        segments,
        slope_start: 0.0,
        slope_end: 0.0,
    })
}

fn build_velocity(p: &ForceVelocityParameters) -> Result<SegmentedCurve, MuscleError> {
    const CURVE: &str = "force_velocity";
    let fmax = p.max_eccentric_velocity_force_multiplier;
    require(
        fmax > 1.0,
        CURVE,
        "max_eccentric_velocity_force_multiplier",
        fmax,
        "> 1",
    )?;
    let (dc, dnc) = (p.concentric_slope_at_vmax, p.concentric_slope_near_vmax);
    let (de, dne) = (p.eccentric_slope_at_vmax, p.eccentric_slope_near_vmax);
    require(
        (0.0..1.0).contains(&dc),
        CURVE,
        "concentric_slope_at_vmax",
        dc,
        "in [0, 1)",
    )?;
    require(
        dnc > dc && dnc <= 1.0,
        CURVE,
        "concentric_slope_near_vmax",
        dnc,
        "in (concentric_slope_at_vmax, 1]",
    )?;
    require(
        p.isometric_slope > 1.0,
        CURVE,
        "isometric_slope",
        p.isometric_slope,
        "> 1",
    )?;
    require(
        de >= 0.0 && de < fmax - 1.0,
        CURVE,
        "eccentric_slope_at_vmax",
        de,
        "in [0, max_eccentric_velocity_force_multiplier − 1)",
    )?;
    require(
        dne >= de && dne < fmax - 1.0,
        CURVE,
        "eccentric_slope_near_vmax",
        dne,
        "in [eccentric_slope_at_vmax, max_eccentric_velocity_force_multiplier − 1)",
    )?;
    curviness_ok(CURVE, "concentric_curviness", p.concentric_curviness)?;
    curviness_ok(CURVE, "eccentric_curviness", p.eccentric_curviness)?;
    let cc = scale_curviness(p.concentric_curviness);
    let ce = scale_curviness(p.eccentric_curviness);
    let (xc, yc) = (-1.0, 0.0);
    let xnc = -0.9;
    let ync = yc + 0.5 * dnc * (xnc - xc) + 0.5 * dc * (xnc - xc);
    let (xe, ye) = (1.0, fmax);
    let xne = 0.9;
    let yne = ye + 0.5 * dne * (xne - xe) + 0.5 * de * (xne - xe);
    let iso = (0.0, 1.0, p.isometric_slope);
    let segments = vec![
        corner_of(CURVE, (xc, yc, dc), (xnc, ync, dnc), cc)?,
        corner_of(CURVE, (xnc, ync, dnc), iso, cc)?,
        corner_of(CURVE, iso, (xne, yne, dne), ce)?,
        corner_of(CURVE, (xne, yne, dne), (xe, ye, de), ce)?,
    ];
    Ok(SegmentedCurve {
        segments,
        slope_start: dc,
        slope_end: de,
    })
}

fn build_passive(p: &FiberForceLengthParameters) -> Result<SegmentedCurve, MuscleError> {
    const CURVE: &str = "fiber_force_length";
    let (e0, e1) = (p.strain_at_zero_force, p.strain_at_one_norm_force);
    let (klow, kiso) = (p.stiffness_at_low_force, p.stiffness_at_one_norm_force);
    require(e0.is_finite(), CURVE, "strain_at_zero_force", e0, "finite")?;
    require(
        e1 > e0,
        CURVE,
        "strain_at_one_norm_force",
        e1,
        "> strain_at_zero_force",
    )?;
    require(
        kiso > 1.0 / (e1 - e0),
        CURVE,
        "stiffness_at_one_norm_force",
        kiso,
        "> 1/(strain_at_one_norm_force − strain_at_zero_force)",
    )?;
    require(
        klow > 0.0 && klow < 1.0 / (e1 - e0),
        CURVE,
        "stiffness_at_low_force",
        klow,
        "in (0, 1/(strain_at_one_norm_force − strain_at_zero_force))",
    )?;
    curviness_ok(CURVE, "curviness", p.curviness)?;
    let c = scale_curviness(p.curviness);
    let x_zero = 1.0 + e0;
    let x_iso = 1.0 + e1;
    let delta = (0.1 / kiso).min(0.1 * (x_iso - x_zero));
    let x_low = x_zero + delta;
    let x_foot = x_zero + 0.5 * (x_low - x_zero);
    let y_low = klow * (x_low - x_foot);
    let segments = vec![
        corner_of(CURVE, (x_zero, 0.0, 0.0), (x_low, y_low, klow), c)?,
        corner_of(CURVE, (x_low, y_low, klow), (x_iso, 1.0, kiso), c)?,
    ];
    Ok(SegmentedCurve {
        segments,
        slope_start: 0.0,
        slope_end: kiso,
    })
}

fn build_tendon(p: &TendonForceLengthParameters) -> Result<SegmentedCurve, MuscleError> {
    const CURVE: &str = "tendon_force_length";
    let (e_iso, k_iso, f_toe) = (
        p.strain_at_one_norm_force,
        p.stiffness_at_one_norm_force,
        p.norm_force_at_toe_end,
    );
    require(e_iso > 0.0, CURVE, "strain_at_one_norm_force", e_iso, "> 0")?;
    require(
        f_toe > 0.0 && f_toe < 1.0,
        CURVE,
        "norm_force_at_toe_end",
        f_toe,
        "in (0, 1)",
    )?;
    require(
        k_iso > 1.0 / e_iso,
        CURVE,
        "stiffness_at_one_norm_force",
        k_iso,
        "> 1/strain_at_one_norm_force",
    )?;
    curviness_ok(CURVE, "curviness", p.curviness)?;
    let c = scale_curviness(p.curviness);
    let x_iso = 1.0 + e_iso;
    let x_toe = (f_toe - 1.0) / k_iso + x_iso;
    let x_foot = 1.0 + (x_toe - 1.0) / 10.0;
    let y_toe_mid = 0.5 * f_toe;
    let x_toe_mid = (y_toe_mid - 1.0) / k_iso + x_iso;
    let dydx_toe_mid = y_toe_mid / (x_toe_mid - x_foot);
    let x_toe_ctrl = x_foot + 0.5 * (x_toe_mid - x_foot);
    let y_toe_ctrl = dydx_toe_mid * (x_toe_ctrl - x_foot);
    let ctrl = (x_toe_ctrl, y_toe_ctrl, dydx_toe_mid);
    let segments = vec![
        corner_of(CURVE, (1.0, 0.0, 0.0), ctrl, c)?,
        corner_of(CURVE, ctrl, (x_toe, f_toe, k_iso), c)?,
    ];
    Ok(SegmentedCurve {
        segments,
        slope_start: 0.0,
        slope_end: k_iso,
    })
}

impl MillardCurves {
    /// Builds the four Bézier curves.
    ///
    /// # Errors
    /// [`MuscleError::InvalidCurve`] (with an empty muscle name) naming the curve and the
    /// parameter that violates OpenSim's construction requirements.
    ///
    /// ```
    /// use muscle::{HillCurves, MillardCurves, MillardCurveParameters};
    /// let c = MillardCurves::new(MillardCurveParameters::default())?;
    /// // the active curve peaks at 1 at optimal length; f_V(0) = 1
    /// assert!((c.active_force_length(1.0) - 1.0).abs() < 1e-12);
    /// assert!((c.force_velocity(0.0, 1.0) - 1.0).abs() < 1e-12);
    /// # Ok::<(), muscle::MuscleError>(())
    /// ```
    pub fn new(parameters: MillardCurveParameters) -> Result<Self, MuscleError> {
        Ok(Self {
            active: build_active(&parameters.active_force_length)?,
            velocity: build_velocity(&parameters.force_velocity)?,
            passive: build_passive(&parameters.fiber_force_length)?,
            tendon: build_tendon(&parameters.tendon_force_length)?,
            parameters,
        })
    }

    /// The parameters the curves were built from.
    #[must_use]
    pub fn parameters(&self) -> &MillardCurveParameters {
        &self.parameters
    }

    /// The active force–length Bézier curve (value, first and second derivative via
    /// [`SegmentedCurve::evaluate`]).
    #[must_use]
    pub fn active_curve(&self) -> &SegmentedCurve {
        &self.active
    }

    /// The force–velocity Bézier curve.
    #[must_use]
    pub fn velocity_curve(&self) -> &SegmentedCurve {
        &self.velocity
    }

    /// The passive fibre force–length Bézier curve.
    #[must_use]
    pub fn passive_curve(&self) -> &SegmentedCurve {
        &self.passive
    }

    /// The tendon force–length Bézier curve.
    #[must_use]
    pub fn tendon_curve(&self) -> &SegmentedCurve {
        &self.tendon
    }
}

impl HillCurves for MillardCurves {
    fn active_force_length_and_derivative(&self, norm_fiber_length: f64) -> (f64, f64) {
        self.active.value_and_derivative(norm_fiber_length)
    }

    fn passive_force_length_and_derivative(&self, norm_fiber_length: f64) -> (f64, f64) {
        self.passive.value_and_derivative(norm_fiber_length)
    }

    fn force_velocity_and_derivative(
        &self,
        norm_fiber_velocity: f64,
        _activation: f64,
    ) -> (f64, f64) {
        self.velocity.value_and_derivative(norm_fiber_velocity)
    }

    fn tendon_force_length_and_derivative(&self, norm_tendon_length: f64) -> (f64, f64) {
        self.tendon.value_and_derivative(norm_tendon_length)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::test_support::close;

    // the points and slopes the construction passes through exactly
    #[test]
    fn defaults_pass_through_their_knots() {
        let c = MillardCurves::default();
        close(c.active_force_length(1.0), 1.0, 1e-12, "f_L(1)");
        close(c.active_force_length(0.4441), 0.1, 1e-12, "f_L(min)");
        close(c.active_force_length(1.8123), 0.1, 1e-12, "f_L(max)");
        close(c.active_force_length(0.2), 0.1, 1e-12, "f_L below range");
        close(c.force_velocity(-1.0, 1.0), 0.0, 1e-12, "f_V(-1)");
        close(c.force_velocity(0.0, 1.0), 1.0, 1e-12, "f_V(0)");
        close(c.force_velocity(1.0, 1.0), 1.4, 1e-12, "f_V(1)");
        close(
            c.force_velocity_and_derivative(0.0, 1.0).1,
            5.0,
            1e-9,
            "f_V'(0)",
        );
        close(c.passive_force_length(1.0), 0.0, 1e-12, "f_PE(1)");
        close(c.passive_force_length(1.7), 1.0, 1e-12, "f_PE(1.7)");
        close(
            c.passive_force_length_and_derivative(1.7).1,
            2.0 / 0.7,
            1e-9,
            "f_PE'(1.7)",
        );
        close(c.tendon_force_length(1.0), 0.0, 1e-12, "f_T(1)");
        close(c.tendon_force_length(1.049), 1.0, 1e-12, "f_T(1.049)");
        close(
            c.tendon_force_length_and_derivative(1.049).1,
            1.375 / 0.049,
            1e-9,
            "f_T'(1.049)",
        );
        // linear continuation beyond the last knot
        close(
            c.tendon_force_length(1.1),
            1.0 + 1.375 / 0.049 * 0.051,
            1e-9,
            "f_T(1.1)",
        );
    }

    // central differences of value (for d1) and of d1 (for d2), h = 1e-7: the tendon's toe
    // corner has |f'''| up to ~1e7, so truncation h²|f'''|/6 ≤ 2e-8; rounding ε|f|/h ≤ 1e-7
    // for |f| ≤ 50: tolerance 1e-7·(1 + |f'|) for d1, 1e-5·(1 + |f''|) for d2
    #[test]
    fn derivatives_equal_central_differences() {
        let c = MillardCurves::default();
        let h = 1e-7;
        let curves = [
            ("f_L", c.active_curve(), 0.42, 1.85),
            ("f_PE", c.passive_curve(), 0.95, 1.75),
            ("f_V", c.velocity_curve(), -1.05, 1.05),
            ("f_T", c.tendon_curve(), 0.995, 1.06),
        ];
        for (name, curve, lo, hi) in curves {
            for i in 0..=200 {
                let x = lo + (hi - lo) * (f64::from(i) + 0.37) / 201.0;
                let (_, d1, d2) = curve.evaluate(x);
                let fd1 = (curve.evaluate(x + h).0 - curve.evaluate(x - h).0) / (2.0 * h);
                let fd2 = (curve.evaluate(x + h).1 - curve.evaluate(x - h).1) / (2.0 * h);
                close(d1, fd1, 1e-7 * (1.0 + d1.abs()), &format!("{name}'({x})"));
                close(d2, fd2, 1e-5 * (1.0 + d2.abs()), &format!("{name}''({x})"));
            }
        }
    }

    #[test]
    fn joins_are_c2() {
        let c = MillardCurves::default();
        for curve in [
            c.active_curve(),
            c.velocity_curve(),
            c.passive_curve(),
            c.tendon_curve(),
        ] {
            for pair in curve.segments.windows(2) {
                let a = pair[0].derivatives_at_parameter(1.0);
                let b = pair[1].derivatives_at_parameter(0.0);
                assert_eq!(pair[0].x[5], pair[1].x[0]);
                close(a.0, b.0, 1e-14, "value");
                close(a.1, b.1, 1e-9 * (1.0 + a.1.abs()), "slope");
                close(a.2, b.2, 1e-9 * (1.0 + a.2.abs()), "curvature");
            }
        }
    }

    #[test]
    fn invalid_parameters_are_named() {
        let mut p = MillardCurveParameters::default();
        p.tendon_force_length.norm_force_at_toe_end = 1.2;
        assert!(matches!(
            MillardCurves::new(p),
            Err(MuscleError::InvalidCurve {
                curve: "tendon_force_length",
                parameter: "norm_force_at_toe_end",
                ..
            })
        ));
        let named = MillardCurves::new(p).map_err(|e| e.with_muscle("soleus_r"));
        assert!(
            matches!(named, Err(MuscleError::InvalidCurve { ref muscle, .. }) if muscle == "soleus_r")
        );
        let mut p = MillardCurveParameters::default();
        p.force_velocity.concentric_curviness = -0.1;
        assert!(matches!(
            MillardCurves::new(p),
            Err(MuscleError::InvalidCurve {
                parameter: "concentric_curviness",
                ..
            })
        ));
    }

    #[test]
    fn serde_rebuilds_and_validates() {
        let c = MillardCurves::default();
        let json = serde_json::to_string(&c).expect("serialise");
        let back: MillardCurves = serde_json::from_str(&json).expect("deserialise");
        assert_eq!(back, c);
        let bad = json.replace("\"curviness\":0.5", "\"curviness\":2.0");
        assert_ne!(bad, json);
        assert!(serde_json::from_str::<MillardCurves>(&bad).is_err());
    }
}
