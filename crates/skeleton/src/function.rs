//! Scalar functions of one coordinate, as used by custom-joint transform axes and by
//! coordinate couplings: constant, linear, natural cubic spline, OpenSim's `SimmSpline`,
//! polynomial.

use crate::SkeletonError;
use serde::{Deserialize, Serialize};

/// A scalar function y = f(x) of one coordinate (x in rad or m, y in rad or m).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum Function {
    /// y = value.
    Constant {
        /// The value.
        value: f64,
    },
    /// y = slope·x + intercept.
    Linear {
        /// dy/dx.
        slope: f64,
        /// y at x = 0.
        intercept: f64,
    },
    /// Natural cubic spline through the points (y'' = 0 at both ends); linear extrapolation
    /// outside [x₀, xₙ₋₁] with the end slopes (C² everywhere).
    NaturalCubicSpline {
        /// Knots, strictly increasing, at least 2.
        x: Vec<f64>,
        /// Values at the knots.
        y: Vec<f64>,
    },
    /// OpenSim's `SimmSpline` (Forsythe–Malcolm–Moler cubic spline whose end third
    /// derivatives match divided differences); linear extrapolation with the end slopes.
    SimmSpline {
        /// Knots, strictly increasing, at least 2.
        x: Vec<f64>,
        /// Values at the knots.
        y: Vec<f64>,
    },
    /// OpenSim's `PiecewiseLinearFunction`: straight segments between the points, linear
    /// extrapolation with the end segments' slopes.
    PiecewiseLinear {
        /// Knots, strictly increasing, at least 2.
        x: Vec<f64>,
        /// Values at the knots.
        y: Vec<f64>,
    },
    /// y = Σ cₖ xᵏ (coefficients in increasing power).
    Polynomial {
        /// c₀, c₁, c₂, ...
        coefficients: Vec<f64>,
    },
    /// y = scale · function(x) (OpenSim's `MultiplierFunction`, used by scaled models).
    Multiplier {
        /// The factor.
        scale: f64,
        /// The scaled function.
        function: Box<Function>,
    },
}

/// A validated function ready for evaluation (splines hold their cubic coefficients).
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Compiled {
    Constant(f64),
    Linear(f64, f64),
    /// Piecewise cubic y_k + b_k dx + c_k dx² + d_k dx³ on [x_k, x_{k+1}].
    Cubic {
        x: Vec<f64>,
        y: Vec<f64>,
        b: Vec<f64>,
        c: Vec<f64>,
        d: Vec<f64>,
    },
    Polynomial(Vec<f64>),
    Scaled(f64, Box<Compiled>),
}

impl Function {
    /// Checks the parameters and precomputes spline coefficients.
    pub(crate) fn compile(&self, element: &str) -> Result<Compiled, SkeletonError> {
        let bad = |what: &'static str, value: f64| SkeletonError::InvalidParameter {
            element: element.to_string(),
            what,
            value,
        };
        let finite = |v: &[f64], what: &'static str| -> Result<(), SkeletonError> {
            match v.iter().find(|c| !c.is_finite()) {
                Some(c) => Err(bad(what, *c)),
                None => Ok(()),
            }
        };
        match self {
            Function::Constant { value } => {
                finite(&[*value], "constant function value")?;
                Ok(Compiled::Constant(*value))
            }
            Function::Linear { slope, intercept } => {
                finite(&[*slope, *intercept], "linear function coefficient")?;
                Ok(Compiled::Linear(*slope, *intercept))
            }
            Function::Polynomial { coefficients } => {
                finite(coefficients, "polynomial coefficient")?;
                Ok(Compiled::Polynomial(coefficients.clone()))
            }
            Function::Multiplier { scale, function } => {
                finite(&[*scale], "multiplier scale")?;
                Ok(Compiled::Scaled(
                    *scale,
                    Box::new(function.compile(element)?),
                ))
            }
            Function::NaturalCubicSpline { x, y }
            | Function::SimmSpline { x, y }
            | Function::PiecewiseLinear { x, y } => {
                finite(x, "spline knot")?;
                finite(y, "spline value")?;
                if x.len() < 2 || x.len() != y.len() {
                    return Err(bad(
                        "spline point count (need ≥ 2 knots, as many values)",
                        x.len() as f64,
                    ));
                }
                if let Some(w) = x.windows(2).find(|w| w[1] <= w[0]) {
                    return Err(bad("spline knots (must increase strictly)", w[1]));
                }
                let (b, c, d) = match self {
                    Function::SimmSpline { .. } => simm_coefficients(x, y),
                    Function::PiecewiseLinear { .. } => linear_coefficients(x, y),
                    _ => natural_coefficients(x, y),
                };
                Ok(Compiled::Cubic {
                    x: x.clone(),
                    y: y.clone(),
                    b,
                    c,
                    d,
                })
            }
        }
    }
}

/// A checked [`Function`] ready for fast evaluation (spline coefficients precomputed), for
/// users outside joints: path points moving with a coordinate, coordinate couplers.
///
/// ```
/// use skeleton::{CompiledFunction, Function};
/// let f = CompiledFunction::new(&Function::Linear { slope: 2.0, intercept: 1.0 }, "demo").unwrap();
/// assert_eq!(f.eval(3.0), (7.0, 2.0, 0.0));
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct CompiledFunction(Compiled);

impl CompiledFunction {
    /// Checks `function` (finite values, increasing knots); `element` names the owner in errors.
    pub fn new(function: &Function, element: &str) -> Result<CompiledFunction, SkeletonError> {
        function.compile(element).map(CompiledFunction)
    }

    /// (f(x), f′(x), f″(x)).
    #[inline]
    pub fn eval(&self, x: f64) -> (f64, f64, f64) {
        self.0.eval(x)
    }
}

impl Compiled {
    /// (f(x), f'(x), f''(x)).
    #[inline]
    pub(crate) fn eval(&self, t: f64) -> (f64, f64, f64) {
        match self {
            Compiled::Constant(v) => (*v, 0.0, 0.0),
            Compiled::Linear(s, i) => (s * t + i, *s, 0.0),
            Compiled::Polynomial(c) => {
                // Horner for value, first and second derivative
                let (mut p, mut dp, mut ddp) = (0.0, 0.0, 0.0);
                for &ck in c.iter().rev() {
                    ddp = ddp * t + 2.0 * dp;
                    dp = dp * t + p;
                    p = p * t + ck;
                }
                (p, dp, ddp)
            }
            Compiled::Scaled(s, f) => {
                let (y, dy, ddy) = f.eval(t);
                (s * y, s * dy, s * ddy)
            }
            Compiled::Cubic { x, y, b, c, d } => {
                let n = x.len();
                if t < x[0] {
                    return (y[0] + (t - x[0]) * b[0], b[0], 0.0);
                }
                if t > x[n - 1] {
                    return (y[n - 1] + (t - x[n - 1]) * b[n - 1], b[n - 1], 0.0);
                }
                let k = x
                    .partition_point(|&xi| xi <= t)
                    .saturating_sub(1)
                    .min(n - 2);
                let dx = t - x[k];
                (
                    y[k] + dx * (b[k] + dx * (c[k] + dx * d[k])),
                    b[k] + dx * (2.0 * c[k] + 3.0 * dx * d[k]),
                    2.0 * c[k] + 6.0 * dx * d[k],
                )
            }
        }
    }
}

/// Piecewise linear interpolation as a degenerate cubic: slopes only.
fn linear_coefficients(x: &[f64], y: &[f64]) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let n = x.len();
    let mut b: Vec<f64> = x
        .windows(2)
        .zip(y.windows(2))
        .map(|(xw, yw)| (yw[1] - yw[0]) / (xw[1] - xw[0]))
        .collect();
    b.push(b[n - 2]);
    (b, vec![0.0; n], vec![0.0; n])
}

/// Natural cubic spline: second derivatives m from the tridiagonal system with m₀ = mₙ₋₁ = 0.
fn natural_coefficients(x: &[f64], y: &[f64]) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let n = x.len();
    let h: Vec<f64> = x.windows(2).map(|w| w[1] - w[0]).collect();
    let mut m = vec![0.0; n];
    if n > 2 {
        // Thomas algorithm on rows 1..n-2
        let mut diag = vec![0.0; n];
        let mut rhs = vec![0.0; n];
        for i in 1..n - 1 {
            diag[i] = 2.0 * (h[i - 1] + h[i]);
            rhs[i] = 6.0 * ((y[i + 1] - y[i]) / h[i] - (y[i] - y[i - 1]) / h[i - 1]);
        }
        for i in 2..n - 1 {
            let w = h[i - 1] / diag[i - 1];
            diag[i] -= w * h[i - 1];
            rhs[i] -= w * rhs[i - 1];
        }
        for i in (1..n - 1).rev() {
            let next = if i + 1 < n - 1 { h[i] * m[i + 1] } else { 0.0 };
            m[i] = (rhs[i] - next) / diag[i];
        }
    }
    let mut b = vec![0.0; n];
    let mut c = vec![0.0; n];
    let mut d = vec![0.0; n];
    for i in 0..n - 1 {
        b[i] = (y[i + 1] - y[i]) / h[i] - h[i] * (2.0 * m[i] + m[i + 1]) / 6.0;
        c[i] = 0.5 * m[i];
        d[i] = (m[i + 1] - m[i]) / (6.0 * h[i]);
    }
    let k = n - 2;
    b[n - 1] = b[k] + h[k] * (2.0 * c[k] + 3.0 * h[k] * d[k]);
    (b, c, d)
}

/// OpenSim `SimmSpline::calcCoefficients` (Forsythe, Malcolm & Moler, "Computer Methods for
/// Mathematical Computations", 1977, `spline`), transcribed.
#[allow(clippy::many_single_char_names)]
fn simm_coefficients(x: &[f64], y: &[f64]) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let n = x.len();
    let mut b = vec![0.0; n];
    let mut c = vec![0.0; n];
    let mut d = vec![0.0; n];
    if n < 3 {
        b[0] = (y[1] - y[0]) / (x[1] - x[0]);
        b[1] = b[0];
        return (b, c, d);
    }
    let nm1 = n - 1;
    let nm2 = n - 2;
    // tridiagonal system: b diagonal, d off-diagonal, c right-hand side
    d[0] = x[1] - x[0];
    c[1] = (y[1] - y[0]) / d[0];
    for i in 1..nm1 {
        d[i] = x[i + 1] - x[i];
        b[i] = 2.0 * (d[i - 1] + d[i]);
        c[i + 1] = (y[i + 1] - y[i]) / d[i];
        c[i] = c[i + 1] - c[i];
    }
    // end conditions: third derivatives from divided differences
    b[0] = -d[0];
    b[nm1] = -d[nm2];
    c[0] = 0.0;
    c[nm1] = 0.0;
    if n > 3 {
        let d31 = x[3] - x[1];
        let d20 = x[2] - x[0];
        let d1 = x[nm1] - x[n - 3];
        let d2 = x[nm2] - x[n - 4];
        let d30 = x[3] - x[0];
        let d3 = x[nm1] - x[n - 4];
        c[0] = c[2] / d31 - c[1] / d20;
        c[nm1] = c[nm2] / d1 - c[n - 3] / d2;
        c[0] = c[0] * d[0] * d[0] / d30;
        c[nm1] = -c[nm1] * d[nm2] * d[nm2] / d3;
    }
    // forward elimination
    for i in 1..n {
        let t = d[i - 1] / b[i - 1];
        b[i] -= t * d[i - 1];
        c[i] -= t * c[i - 1];
    }
    // back substitution
    c[nm1] /= b[nm1];
    for j in 0..nm1 {
        let i = nm2 - j;
        c[i] = (c[i] - d[i] * c[i + 1]) / b[i];
    }
    // polynomial coefficients
    b[nm1] = (y[nm1] - y[nm2]) / d[nm2] + d[nm2] * (c[nm2] + 2.0 * c[nm1]);
    for i in 0..nm1 {
        b[i] = (y[i + 1] - y[i]) / d[i] - d[i] * (c[i + 1] + 2.0 * c[i]);
        d[i] = (c[i + 1] - c[i]) / d[i];
        c[i] *= 3.0;
    }
    c[nm1] *= 3.0;
    d[nm1] = d[nm2];
    (b, c, d)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn natural_spline_interpolates_and_is_c2_with_linear_tails() {
        let f = Function::NaturalCubicSpline {
            x: vec![0.0, 0.5, 1.5, 2.0],
            y: vec![1.0, -0.3, 0.8, 0.2],
        }
        .compile("test")
        .unwrap();
        for (xi, yi) in [(0.0, 1.0), (0.5, -0.3), (1.5, 0.8), (2.0, 0.2)] {
            assert!((f.eval(xi).0 - yi).abs() < 1e-15);
        }
        // second derivative zero at the ends, continuous at knots
        assert!(f.eval(0.0).2.abs() < 1e-12 && f.eval(2.0).2.abs() < 1e-12);
        for k in [0.5, 1.5] {
            let (l, r) = (f.eval(k - 1e-10), f.eval(k + 1e-10));
            assert!((l.1 - r.1).abs() < 1e-8 && (l.2 - r.2).abs() < 1e-8);
        }
        // derivatives agree with central differences
        for t in [-0.5, 0.2, 0.9, 1.7, 2.6] {
            let h = 1e-6;
            let fd1 = (f.eval(t + h).0 - f.eval(t - h).0) / (2.0 * h);
            let fd2 = (f.eval(t + h).1 - f.eval(t - h).1) / (2.0 * h);
            assert!((fd1 - f.eval(t).1).abs() < 1e-8, "{t}");
            assert!((fd2 - f.eval(t).2).abs() < 1e-6, "{t}");
        }
    }

    #[test]
    fn simm_spline_reproduces_a_cubic_exactly() {
        // FMM end conditions make the spline exact for cubics
        let x: Vec<f64> = vec![-1.0, -0.2, 0.3, 1.0, 1.8, 2.5];
        let p = |t: f64| 0.3 - 0.5 * t + 0.8 * t * t - 0.2 * t * t * t;
        let y = x.iter().map(|&t| p(t)).collect();
        let f = Function::SimmSpline { x, y }.compile("test").unwrap();
        for t in [-0.9, 0.0, 0.77, 2.2] {
            assert!((f.eval(t).0 - p(t)).abs() < 1e-13, "{t}");
        }
    }

    #[test]
    fn piecewise_linear_interpolates_and_extrapolates_with_end_slopes() {
        let f = Function::PiecewiseLinear {
            x: vec![0.0, 1.0, 3.0],
            y: vec![0.0, 2.0, 1.0],
        }
        .compile("t")
        .unwrap();
        assert_eq!(f.eval(0.5), (1.0, 2.0, 0.0));
        assert_eq!(f.eval(2.0), (1.5, -0.5, 0.0));
        assert_eq!(f.eval(-1.0), (-2.0, 2.0, 0.0));
        assert_eq!(f.eval(5.0), (0.0, -0.5, 0.0));
    }

    #[test]
    fn polynomial_and_bad_knots() {
        let f = Function::Polynomial {
            coefficients: vec![1.0, 2.0, 3.0],
        }
        .compile("t")
        .unwrap();
        assert_eq!(f.eval(2.0), (17.0, 14.0, 6.0));
        let e = Function::NaturalCubicSpline {
            x: vec![0.0, 0.0],
            y: vec![1.0, 2.0],
        }
        .compile("joint `k`");
        assert!(matches!(e, Err(SkeletonError::InvalidParameter { .. })));
    }
}
