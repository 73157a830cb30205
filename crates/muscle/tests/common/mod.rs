//! Fixture loading shared by the OpenSim comparison tests.

#![allow(dead_code)]

use muscle::{
    ActivationDynamics, CurveFamily, DeGrooteCurves, FirstOrderActivation, MillardCurveParameters,
    MillardCurves, MuscleParameters, Musculotendon, ThelenCurves,
};

/// Path of a fixture in `assets/reference/muscle/` (made by
/// `scripts/reference/muscle_opensim.py` with OpenSim 4.6).
pub fn fixture(name: &str) -> String {
    format!(
        "{}/../../assets/reference/muscle/{name}",
        env!("CARGO_MANIFEST_DIR")
    )
}

/// Rows of a CSV fixture (header dropped), split on commas.
pub fn rows(name: &str) -> Vec<Vec<String>> {
    let path = fixture(name);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    text.lines()
        .skip(1)
        .filter(|l| !l.is_empty())
        .map(|l| l.split(',').map(str::to_owned).collect())
        .collect()
}

pub fn num(s: &str) -> f64 {
    s.parse().unwrap_or_else(|e| panic!("{s}: {e}"))
}

/// Largest error seen, for the report printed by each test.
#[derive(Debug, Default)]
pub struct MaxError {
    pub rel: f64,
    pub abs: f64,
    pub at: String,
}

impl MaxError {
    /// Records |ours − reference|; returns whether |Δ| ≤ rtol·|reference| + atol.
    pub fn check(&mut self, ours: f64, reference: f64, rtol: f64, atol: f64, at: &str) -> bool {
        let d = (ours - reference).abs();
        let rel = d / reference.abs().max(f64::MIN_POSITIVE);
        if d > self.abs {
            self.abs = d;
        }
        if reference.abs() > 1e-3 && rel > self.rel {
            self.rel = rel;
            self.at = at.to_owned();
        }
        d <= rtol * reference.abs() + atol
    }
}

/// One gait2392 muscle: name, core parameters and Thelen curve parameters from
/// `gait2392_muscles.csv`.
pub struct Gait2392Muscle {
    pub name: String,
    pub parameters: MuscleParameters,
    pub thelen: ThelenCurves,
    pub maximum_pennation_angle: f64,
}

pub fn gait2392() -> Vec<Gait2392Muscle> {
    rows("gait2392_muscles.csv")
        .into_iter()
        .map(|r| Gait2392Muscle {
            name: r[0].clone(),
            parameters: MuscleParameters {
                max_isometric_force: num(&r[1]),
                optimal_fiber_length: num(&r[2]),
                tendon_slack_length: num(&r[3]),
                pennation_angle_at_optimal: num(&r[4]),
                max_contraction_velocity: num(&r[5]),
            },
            thelen: ThelenCurves {
                tendon_strain_at_one_norm_force: num(&r[6]),
                passive_strain_at_one_norm_force: num(&r[7]),
                active_shape: num(&r[8]),
                passive_shape: num(&r[9]),
                velocity_shape: num(&r[10]),
                max_lengthening_force: num(&r[11]),
                linear_extrapolation_threshold: num(&r[12]),
            },
            maximum_pennation_angle: num(&r[13]),
        })
        .collect()
}

impl Gait2392Muscle {
    pub fn thelen_muscle(&self) -> Musculotendon {
        Musculotendon::new(
            self.name.clone(),
            self.parameters,
            CurveFamily::Thelen(self.thelen),
        )
        .and_then(|m| m.with_maximum_pennation_angle(self.maximum_pennation_angle))
        .expect("valid gait2392 parameters")
    }

    pub fn degroote_muscle(&self) -> Musculotendon {
        Musculotendon::new(
            self.name.clone(),
            self.parameters,
            CurveFamily::DeGroote(DeGrooteCurves::opensim()),
        )
        .expect("valid gait2392 parameters")
    }

    /// Millard2012EquilibriumMuscle as OpenSim configures it without fibre damping: curve
    /// defaults, except that OpenSim's classic-Hill mode raises the force–velocity end slopes
    /// to half the near-v_max slopes.
    pub fn millard_muscle(&self) -> Musculotendon {
        let mut p = MillardCurveParameters::default();
        p.force_velocity.concentric_slope_at_vmax =
            0.5 * p.force_velocity.concentric_slope_near_vmax;
        p.force_velocity.eccentric_slope_at_vmax = 0.5 * p.force_velocity.eccentric_slope_near_vmax;
        let curves = CurveFamily::Millard(MillardCurves::new(p).expect("valid Millard curves"));
        Musculotendon::new(self.name.clone(), self.parameters, curves)
            .expect("valid gait2392 parameters")
            .with_activation(ActivationDynamics::FirstOrder(
                FirstOrderActivation::millard(),
            ))
            .expect("valid activation")
    }
}
