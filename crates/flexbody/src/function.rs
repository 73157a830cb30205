//! Prescribed functions of time for driving constraints and loads.

use serde::{Deserialize, Serialize};

use crate::error::FlexError;

/// A scalar function of time f(t) with analytic first and second derivatives.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum TimeFunction {
    /// f = c.
    Constant(f64),
    /// f = slope·t + offset (the paper's platform drive `r_p − v t − c = 0`).
    Linear {
        /// Rate (unit/s).
        slope: f64,
        /// Value at t = 0.
        offset: f64,
    },
    /// f = offset + amplitude·sin(ω t + phase).
    Sine {
        /// Amplitude.
        amplitude: f64,
        /// Circular frequency ω (rad/s).
        omega: f64,
        /// Phase (rad).
        phase: f64,
        /// Mean value.
        offset: f64,
    },
    /// f = Σ cₖ tᵏ (coefficients from degree 0 upwards).
    Polynomial(Vec<f64>),
    /// Smooth spin-up (Kane, Ryan & Banerjee 1987): for t ≤ Tₛ,
    /// θ = (Ωₛ/Tₛ)[t²/2 + (Tₛ/2π)²(cos(2πt/Tₛ) − 1)], afterwards θ = Ωₛ(t − Tₛ/2).
    SpinUp {
        /// Final angular rate Ωₛ (rad/s).
        final_rate: f64,
        /// Spin-up time Tₛ (s).
        duration: f64,
    },
    /// Piecewise quintic Hermite interpolation of knots (tₖ, fₖ, f′ₖ, f″ₖ): C² and exact at
    /// the knots, for trajectories sampled from inverse kinematics with their rates and
    /// accelerations. Outside [t₀, tₙ] the end knot's quadratic Taylor polynomial is used.
    Hermite {
        /// Knot times (s), strictly increasing, at least two.
        times: Vec<f64>,
        /// (f, f′, f″) at each knot.
        values: Vec<[f64; 3]>,
    },
}

impl TimeFunction {
    /// Checks the function's data (finite numbers; Hermite knots strictly increasing and
    /// matching the values); `element` names the owner in errors.
    ///
    /// # Errors
    /// [`FlexError::NonPhysical`] naming the element and the offending value.
    pub fn validate(&self, element: &str) -> Result<(), FlexError> {
        let bad = |quantity: &'static str, value: f64| {
            Err(FlexError::NonPhysical {
                element: element.to_string(),
                quantity,
                value,
            })
        };
        let finite = |quantity: &'static str, v: &[f64]| {
            v.iter()
                .find(|x| !x.is_finite())
                .map_or(Ok(()), |&x| bad(quantity, x))
        };
        match self {
            Self::Constant(c) => finite("constant value", &[*c]),
            Self::Linear { slope, offset } => {
                finite("linear function coefficient", &[*slope, *offset])
            }
            Self::Sine {
                amplitude,
                omega,
                phase,
                offset,
            } => finite("sine parameter", &[*amplitude, *omega, *phase, *offset]),
            Self::Polynomial(c) => finite("polynomial coefficient", c),
            Self::SpinUp {
                final_rate,
                duration,
            } => {
                finite("spin-up final rate (rad/s)", &[*final_rate])?;
                if duration.is_finite() && *duration > 0.0 {
                    Ok(())
                } else {
                    bad("spin-up duration (s), must be > 0", *duration)
                }
            }
            Self::Hermite { times, values } => {
                if times.len() < 2 || times.len() != values.len() {
                    return bad(
                        "Hermite knot count (needs >= 2 times, one (f, f', f'') per time)",
                        times.len() as f64,
                    );
                }
                finite("Hermite knot time (s)", times)?;
                for v in values {
                    finite("Hermite knot value", v)?;
                }
                for w in times.windows(2) {
                    if w[1] <= w[0] {
                        return bad("Hermite knot time (s), must increase strictly", w[1]);
                    }
                }
                Ok(())
            }
        }
    }

    /// (f, f′, f″) at time t.
    pub fn eval(&self, t: f64) -> (f64, f64, f64) {
        match self {
            Self::Constant(c) => (*c, 0.0, 0.0),
            Self::Linear { slope, offset } => (slope * t + offset, *slope, 0.0),
            Self::Sine {
                amplitude,
                omega,
                phase,
                offset,
            } => {
                let (s, c) = (omega * t + phase).sin_cos();
                (
                    offset + amplitude * s,
                    amplitude * omega * c,
                    -amplitude * omega * omega * s,
                )
            }
            Self::Polynomial(c) => {
                let (mut f, mut df, mut ddf) = (0.0, 0.0, 0.0);
                for (k, &ck) in c.iter().enumerate().rev() {
                    let kf = k as f64;
                    f = f * t + ck;
                    if k >= 1 {
                        df = df * t + kf * ck;
                    }
                    if k >= 2 {
                        ddf = ddf * t + kf * (kf - 1.0) * ck;
                    }
                }
                (f, df, ddf)
            }
            Self::SpinUp {
                final_rate,
                duration,
            } => {
                let (om, ts) = (*final_rate, *duration);
                if t <= ts {
                    let w = std::f64::consts::TAU / ts;
                    let (s, c) = (w * t).sin_cos();
                    let f = om / ts * (t * t / 2.0 + (c - 1.0) / (w * w));
                    let df = om / ts * (t - s / w);
                    let ddf = om / ts * (1.0 - c);
                    (f, df, ddf)
                } else {
                    (om * (t - ts / 2.0), om, 0.0)
                }
            }
            Self::Hermite { times, values } => hermite(times, values, t),
        }
    }
}

/// Quintic Hermite interpolation (see [`TimeFunction::Hermite`]); `times` is non-empty.
fn hermite(times: &[f64], values: &[[f64; 3]], t: f64) -> (f64, f64, f64) {
    let n = times.len().min(values.len());
    if n == 0 {
        return (0.0, 0.0, 0.0);
    }
    let taylor = |k: usize| {
        let [f, d, dd] = values[k];
        let dt = t - times[k];
        (f + d * dt + 0.5 * dd * dt * dt, d + dd * dt, dd)
    };
    if n == 1 || t <= times[0] {
        return taylor(0);
    }
    if t >= times[n - 1] {
        return taylor(n - 1);
    }
    let k = times[..n].partition_point(|&x| x <= t).clamp(1, n - 1) - 1;
    let h = times[k + 1] - times[k];
    let s = (t - times[k]) / h;
    let [p0, v0, a0] = values[k];
    let [p1, v1, a1] = values[k + 1];
    let (v0, v1, a0, a1) = (v0 * h, v1 * h, a0 * h * h, a1 * h * h);
    // f(s) = Σ cₖ sᵏ from the quintic Hermite basis
    let c = [
        p0,
        v0,
        0.5 * a0,
        -10.0 * p0 - 6.0 * v0 - 1.5 * a0 + 0.5 * a1 - 4.0 * v1 + 10.0 * p1,
        15.0 * p0 + 8.0 * v0 + 1.5 * a0 - a1 + 7.0 * v1 - 15.0 * p1,
        -6.0 * p0 - 3.0 * v0 - 0.5 * a0 + 0.5 * a1 - 3.0 * v1 + 6.0 * p1,
    ];
    let (mut f, mut df, mut ddf) = (0.0, 0.0, 0.0);
    for (i, &ci) in c.iter().enumerate().rev() {
        let fi = i as f64;
        f = f * s + ci;
        if i >= 1 {
            df = df * s + fi * ci;
        }
        if i >= 2 {
            ddf = ddf * s + fi * (fi - 1.0) * ci;
        }
    }
    (f, df / h, ddf / (h * h))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Analytic derivatives against central differences.
    #[test]
    fn derivatives_match_finite_differences() {
        let fs = [
            TimeFunction::Linear {
                slope: 0.3,
                offset: 1.0,
            },
            TimeFunction::Sine {
                amplitude: 0.2,
                omega: 3.0,
                phase: 0.1,
                offset: 0.5,
            },
            TimeFunction::Polynomial(vec![1.0, -2.0, 0.5, 0.25]),
            TimeFunction::SpinUp {
                final_rate: 6.0,
                duration: 15.0,
            },
        ];
        for f in &fs {
            for &t in &[0.3, 7.0, 16.0] {
                let h = 1e-5;
                let (_, d, dd) = f.eval(t);
                let fd = (f.eval(t + h).0 - f.eval(t - h).0) / (2.0 * h);
                let fdd = (f.eval(t + h).1 - f.eval(t - h).1) / (2.0 * h);
                assert!(
                    (d - fd).abs() < 1e-7 * (1.0 + d.abs()),
                    "{f:?} t {t}: {d} vs {fd}"
                );
                assert!(
                    (dd - fdd).abs() < 1e-7 * (1.0 + dd.abs()),
                    "{f:?} t {t}: {dd} vs {fdd}"
                );
            }
        }
        // Hermite: exact at the knots, C² across them, matches finite differences
        let knots = [0.0, 0.05, 0.12, 0.2];
        let g = |t: f64| {
            [
                (3.0 * t).sin(),
                3.0 * (3.0 * t).cos(),
                -9.0 * (3.0 * t).sin(),
            ]
        };
        let hf = TimeFunction::Hermite {
            times: knots.to_vec(),
            values: knots.iter().map(|&t| g(t)).collect(),
        };
        assert!(hf.validate("h").is_ok());
        for &t in &knots {
            let (a, b, c) = hf.eval(t);
            let e = g(t);
            assert!(
                (a - e[0]).abs() < 1e-14 && (b - e[1]).abs() < 1e-12 && (c - e[2]).abs() < 1e-10
            );
        }
        for &t in &[0.01, 0.07, 0.15, 0.25] {
            let h = 1e-6;
            let (_, d, dd) = hf.eval(t);
            let fd = (hf.eval(t + h).0 - hf.eval(t - h).0) / (2.0 * h);
            let fdd = (hf.eval(t + h).1 - hf.eval(t - h).1) / (2.0 * h);
            assert!((d - fd).abs() < 1e-7 && (dd - fdd).abs() < 1e-5, "t {t}");
            // interpolation error of a smooth function is small inside the knots
            if t < 0.2 {
                assert!((hf.eval(t).0 - g(t)[0]).abs() < 1e-5, "t {t}");
            }
        }
        let bad = TimeFunction::Hermite {
            times: vec![0.0, 0.0],
            values: vec![[0.0; 3]; 2],
        };
        assert!(bad.validate("drive").is_err());
        // spin-up: continuous at Ts and θ(Ts) = Ωs Ts / 2
        let f = &fs[3];
        assert!((f.eval(15.0).0 - 45.0).abs() < 1e-12 && (f.eval(15.0).1 - 6.0).abs() < 1e-12);
    }
}
