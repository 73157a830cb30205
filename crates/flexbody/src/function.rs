//! Prescribed functions of time for driving constraints and loads.

use serde::{Deserialize, Serialize};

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
}

impl TimeFunction {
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
        }
    }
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
        // spin-up: continuous at Ts and θ(Ts) = Ωs Ts / 2
        let f = &fs[3];
        assert!((f.eval(15.0).0 - 45.0).abs() < 1e-12 && (f.eval(15.0).1 - 6.0).abs() < 1e-12);
    }
}
