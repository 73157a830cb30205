//! [`CubicBSpline::interpolate_keys`]: the C² spline through given poses at uniform times.

use nalgebra::{SMatrix, SVector};

use super::{CubicBSpline, check_grid};
use crate::error::LieError;
use crate::group::LieGroup;

/// Minimum number of keys for [`CubicBSpline::interpolate_keys`].
const MIN_KEYS: usize = 2;
/// Newton iteration limit of the interpolation solve.
const MAX_FIT_ITERATIONS: usize = 50;
/// Convergence tolerance of the interpolation solve, in log distance, relative to
/// max(1, largest |log key|).
const FIT_TOLERANCE: f64 = 1e-13;

impl<G, const D: usize> CubicBSpline<G>
where
    G: LieGroup<Tangent = SVector<f64, D>>,
{
    /// A spline that passes through `keys[k]` at time t0 + k·dt for every k (an
    /// interpolating C² curve).
    ///
    /// With m keys the spline has m + 2 control points Q₀ … Q_{m+1} and the domain
    /// [t0, t0 + (m−1)·dt]. At knot k the curve equals Q_k exp(5/6·d_k) exp(1/6·d_{k+1})
    /// = Q_{k+1} exp(−d_k/6) exp(d_{k+1}/6), so the m key equations leave two end
    /// conditions free. The **natural** end condition is used: equal increments at each end,
    /// d₀ = d₁ and d_m = d_{m−1}, i.e. Q₀ = Q₁ Q₂⁻¹ Q₁ and Q_{m+1} = Q_m Q_{m−1}⁻¹ Q_m. It makes
    /// the body acceleration zero at both end times and gives Q₁ = key₀, Q_m = key_{m−1}
    /// exactly; two keys give the geodesic at constant velocity.
    ///
    /// The interior control points Q₂ … Q_{m−1} solve the m − 2 interior key equations
    /// log(X(t_k)⁻¹ key_k) = 0 by Newton's method started at the keys, with a block-tridiagonal
    /// Jacobian (central differences of the residuals, step 1e-6; each key equation involves
    /// three consecutive control points) and a backtracking line search on the sum of squared
    /// residuals. It stops when every key's log distance is ≤ 1e-13·max(1, maxₖ |log key_k|),
    /// typically after 4 or 5 Newton steps for 1 rad between keys.
    ///
    /// A rotation increment between control points must stay below π (d_k is a logarithm),
    /// and the control polygon of a B-spline overshoots zigzagging keys by up to 3×: keys
    /// that turn back and forth by more than about 1 rad per step may have no interpolating
    /// spline, and the solve then reports [`LieError::NoConvergence`]. Steady motions are
    /// not limited this way.
    ///
    /// # Arguments
    /// * `t0` - time of the first key (s), also the start of the domain.
    /// * `dt` - time between keys (s).
    /// * `keys` - m ≥ 2 poses.
    ///
    /// # Errors
    /// * [`LieError::NonFinite`], [`LieError::InvalidParameter`] for `t0`, `dt` as in
    ///   [`CubicBSpline::new`];
    /// * [`LieError::TooFewPoints`] for fewer than 2 keys;
    /// * [`LieError::NoConvergence`] with the largest remaining log distance if Newton's
    ///   method stalls or needs more than 50 iterations.
    ///
    /// ```
    /// use liegroup::{SO3, spline::CubicBSpline};
    /// use nalgebra::Vector3;
    /// let keys = [
    ///     SO3::identity(),
    ///     SO3::exp(&Vector3::new(0.3, 0.0, 0.0)),
    ///     SO3::exp(&Vector3::new(0.3, 0.4, 0.0)),
    /// ];
    /// let spline = CubicBSpline::interpolate_keys(1.0, 0.1, &keys).unwrap();
    /// for (k, key) in keys.iter().enumerate() {
    ///     let x = spline.pose(1.0 + 0.1 * k as f64).unwrap();
    ///     assert!(key.minus(&x).norm() < 1e-12);
    /// }
    /// ```
    pub fn interpolate_keys(t0: f64, dt: f64, keys: &[G]) -> Result<Self, LieError> {
        Self::interpolate_keys_with(t0, dt, keys, MAX_FIT_ITERATIONS)
    }

    /// [`CubicBSpline::interpolate_keys`] with a chosen iteration limit.
    fn interpolate_keys_with(
        t0: f64,
        dt: f64,
        keys: &[G],
        max_iterations: usize,
    ) -> Result<Self, LieError> {
        check_grid(t0, dt)?;
        let m = keys.len();
        if m < MIN_KEYS {
            return Err(LieError::TooFewPoints {
                what: "key poses",
                needed: MIN_KEYS,
                got: m,
            });
        }
        let scale = keys.iter().map(|k| k.log().norm()).fold(1.0_f64, f64::max);
        let tolerance = FIT_TOLERANCE * scale;

        // control points Q₀ … Q_{m+1}, Q_{k+1} started at key k
        let mut q = Vec::with_capacity(m + 2);
        q.push(keys[0]);
        q.extend_from_slice(keys);
        q.push(keys[m - 1]);
        let mut r = vec![SVector::<f64, D>::zeros(); m];
        let (mut max_residual, mut sum_sq) = knot_residuals(&mut q, keys, &mut r);

        // unknowns Q₂ … Q_{m−1}; row i is the equation of key i + 1
        let unknowns = m - 2;
        let mut system = BlockTridiagonal::<D>::new(unknowns);
        let mut trial = q.clone();
        let mut trial_r = r.clone();
        let mut iterations = 0;
        while iterations < max_iterations {
            iterations += 1;
            if max_residual <= tolerance {
                return Self::new(t0, dt, q);
            }
            // Newton step: J δ = −r with right perturbations Q_j exp(δ_j)
            for i in 0..unknowns {
                let k = i + 1;
                for (block, j) in [(0, k), (1, k + 1), (2, k + 2)] {
                    // Q₁ and Q_m are fixed
                    if j < 2 || j > m - 1 {
                        continue;
                    }
                    let jac = residual_jacobian(&q[k..k + 3], block, &keys[k]);
                    match block {
                        0 => system.lower[i] = jac,
                        1 => system.diagonal[i] = jac,
                        _ => system.upper[i] = jac,
                    }
                }
                system.rhs[i] = -r[k];
            }
            let Some(delta) = system.solve() else {
                break;
            };
            // backtracking line search on the sum of squared residuals
            let mut step = 1.0;
            let mut accepted = false;
            for _ in 0..30 {
                trial.copy_from_slice(&q);
                for (i, d) in delta.iter().enumerate() {
                    trial[i + 2] = q[i + 2].plus(&(d * step));
                }
                let (trial_max, trial_sum) = knot_residuals(&mut trial, keys, &mut trial_r);
                if trial_sum < sum_sq {
                    std::mem::swap(&mut q, &mut trial);
                    std::mem::swap(&mut r, &mut trial_r);
                    (max_residual, sum_sq) = (trial_max, trial_sum);
                    accepted = true;
                    break;
                }
                step *= 0.5;
            }
            if !accepted {
                break;
            }
        }
        if max_residual <= tolerance {
            return Self::new(t0, dt, q);
        }
        Err(LieError::NoConvergence {
            what: "cubic B-spline interpolation of keys",
            iterations,
            residual: max_residual,
        })
    }
}

/// The knot value of the cumulative spline with control points `a`, `b`, `c`,
/// a exp(5/6·log(a⁻¹b)) exp(1/6·log(b⁻¹c)), and its right residual log(X⁻¹ key).
#[inline]
fn knot_residual<G: LieGroup>(a: &G, b: &G, c: &G, key: &G) -> G::Tangent {
    let x = a
        .compose(&G::exp(&(a.between(b).log() * (5.0 / 6.0))))
        .compose(&G::exp(&(b.between(c).log() * (1.0 / 6.0))));
    x.between(key).log()
}

/// Applies the natural end conditions to `q` (m + 2 control points) and fills `r` with the
/// residuals at the m keys; returns (largest norm, sum of squared norms).
fn knot_residuals<G, const D: usize>(
    q: &mut [G],
    keys: &[G],
    r: &mut [SVector<f64, D>],
) -> (f64, f64)
where
    G: LieGroup<Tangent = SVector<f64, D>>,
{
    let m = keys.len();
    // natural end conditions: d₀ = d₁, d_m = d_{m−1}
    q[0] = q[1].compose(&q[2].inverse()).compose(&q[1]);
    q[m + 1] = q[m].compose(&q[m - 1].inverse()).compose(&q[m]);
    let (mut max, mut sum) = (0.0_f64, 0.0);
    for (k, (key, rk)) in keys.iter().zip(r.iter_mut()).enumerate() {
        *rk = knot_residual(&q[k], &q[k + 1], &q[k + 2], key);
        let sq = rk.norm_squared();
        max = max.max(sq.sqrt());
        sum += sq;
    }
    // NaN compares false everywhere: report it as an infinite residual
    if max.is_nan() || sum.is_nan() {
        return (f64::INFINITY, f64::INFINITY);
    }
    (max, sum)
}

/// Central-difference Jacobian of the knot residual of `abc` (3 control points) with
/// respect to a right perturbation of control point `which`.
fn residual_jacobian<G, const D: usize>(abc: &[G], which: usize, key: &G) -> SMatrix<f64, D, D>
where
    G: LieGroup<Tangent = SVector<f64, D>>,
{
    const H: f64 = 1e-6;
    let mut jac = SMatrix::<f64, D, D>::zeros();
    for col in 0..D {
        let mut e = SVector::<f64, D>::zeros();
        e[col] = H;
        let (mut plus, mut minus) = ([abc[0], abc[1], abc[2]], [abc[0], abc[1], abc[2]]);
        plus[which] = abc[which].plus(&e);
        minus[which] = abc[which].plus(&-e);
        let rp = knot_residual(&plus[0], &plus[1], &plus[2], key);
        let rm = knot_residual(&minus[0], &minus[1], &minus[2], key);
        jac.set_column(col, &((rp - rm) * (0.5 / H)));
    }
    jac
}

/// A block-tridiagonal linear system with D×D blocks, solved by block Thomas elimination.
struct BlockTridiagonal<const D: usize> {
    /// Sub-diagonal blocks (row i couples to unknown i − 1; entry 0 unused).
    lower: Vec<SMatrix<f64, D, D>>,
    /// Diagonal blocks.
    diagonal: Vec<SMatrix<f64, D, D>>,
    /// Super-diagonal blocks (row i couples to unknown i + 1; last entry unused).
    upper: Vec<SMatrix<f64, D, D>>,
    /// Right-hand side.
    rhs: Vec<SVector<f64, D>>,
}

impl<const D: usize> BlockTridiagonal<D> {
    fn new(n: usize) -> Self {
        Self {
            lower: vec![SMatrix::zeros(); n],
            diagonal: vec![SMatrix::zeros(); n],
            upper: vec![SMatrix::zeros(); n],
            rhs: vec![SVector::zeros(); n],
        }
    }

    /// The solution, or `None` if a pivot block is singular.
    fn solve(&self) -> Option<Vec<SVector<f64, D>>> {
        let n = self.diagonal.len();
        // forward: W_i = D′_i⁻¹ U_i, y_i = D′_i⁻¹ g_i with D′_i = D_i − L_i W_{i−1}
        let mut w = Vec::with_capacity(n);
        let mut y: Vec<SVector<f64, D>> = Vec::with_capacity(n);
        for i in 0..n {
            let (pivot, g) = if i == 0 {
                (self.diagonal[0], self.rhs[0])
            } else {
                (
                    self.diagonal[i] - self.lower[i] * w[i - 1],
                    self.rhs[i] - self.lower[i] * y[i - 1],
                )
            };
            w.push(solve_dense(pivot, self.upper[i])?);
            y.push(solve_dense(pivot, g)?);
        }
        // back substitution: δ_i = y_i − W_i δ_{i+1}
        for i in (0..n.saturating_sub(1)).rev() {
            y[i] = y[i] - w[i] * y[i + 1];
        }
        Some(y)
    }
}

/// Solves A X = B by Gaussian elimination with partial pivoting; `None` if A is singular.
fn solve_dense<const D: usize, const C: usize>(
    mut a: SMatrix<f64, D, D>,
    mut b: SMatrix<f64, D, C>,
) -> Option<SMatrix<f64, D, C>> {
    let scale = a.amax();
    for col in 0..D {
        let (offset, max) = a
            .view((col, col), (D - col, 1))
            .iter()
            .map(|v| v.abs())
            .enumerate()
            .fold(
                (0, 0.0_f64),
                |best, (i, v)| if v > best.1 { (i, v) } else { best },
            );
        if max.is_nan() || max <= 1e-14 * scale {
            return None;
        }
        let p = col + offset;
        a.swap_rows(col, p);
        b.swap_rows(col, p);
        for row in col + 1..D {
            let f = a[(row, col)] / a[(col, col)];
            if f != 0.0 {
                for c in col..D {
                    a[(row, c)] -= f * a[(col, c)];
                }
                for c in 0..C {
                    b[(row, c)] -= f * b[(col, c)];
                }
            }
        }
    }
    for col in (0..D).rev() {
        for c in 0..C {
            let mut v = b[(col, c)];
            for k in col + 1..D {
                v -= a[(col, k)] * b[(k, c)];
            }
            b[(col, c)] = v / a[(col, col)];
        }
    }
    Some(b)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::SO3;
    use nalgebra::Vector3;

    /// An iteration limit too small to converge reports NoConvergence with its residual.
    #[test]
    fn interpolation_reports_no_convergence() {
        let mut keys = vec![SO3::identity()];
        for _ in 0..6 {
            let last = keys[keys.len() - 1];
            keys.push(last.compose(&SO3::exp(
                &(Vector3::new(0.4, -0.3 * (keys.len() as f64).sin(), 0.2)),
            )));
        }
        match CubicBSpline::interpolate_keys_with(0.0, 1.0, &keys, 1) {
            Err(LieError::NoConvergence {
                iterations,
                residual,
                ..
            }) => {
                assert_eq!(iterations, 1);
                assert!(residual > 1e-13 && residual.is_finite());
            }
            other => panic!("expected NoConvergence, got {other:?}"),
        }
        assert!(CubicBSpline::interpolate_keys(0.0, 1.0, &keys).is_ok());
    }
}
