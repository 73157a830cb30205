//! [`CubicBSpline::fit`]: the least-squares spline through timed pose samples.

use nalgebra::{SMatrix, SVector};

use super::{CubicBSpline, cumulative_basis};
use crate::error::LieError;
use crate::group::LieGroup;

/// Iteration limit of the least-squares fit.
const LSQ_MAX_ITERATIONS: usize = 100;
/// Step tolerance of the least-squares fit, relative to max(1, largest |log sample|).
const LSQ_STEP_TOLERANCE: f64 = 1e-10;

impl<G, const D: usize> CubicBSpline<G>
where
    G: LieGroup<Tangent = SVector<f64, D>>,
{
    /// The least-squares spline with `n_control` control points on the knots t0 + k·dt:
    /// the control points minimise Σ_s |log(X(t_s)⁻¹ X_s)|² over the samples (t_s, X_s).
    ///
    /// Levenberg–Marquardt (Gauss–Newton with damping) on right perturbations
    /// P_k exp(δ_k). Each sample depends on the 4 control points of its segment, so the
    /// normal equations are banded (4·DOF − 1 sub-diagonals) and are solved by a banded
    /// Cholesky factorisation in O(n·DOF³). The residual Jacobians are central differences
    /// (step 1e-6), which moves the optimum by ~1e-10 of the residual size. Control points
    /// start at the pose of the sample nearest in time to their knot; a control point that
    /// no sample depends on keeps that start value. Stops when the largest step is
    /// ≤ 1e-10·max(1, maxₛ |log X_s|).
    ///
    /// # Arguments
    /// * `t0` - start of the domain (s).
    /// * `dt` - knot spacing (s).
    /// * `n_control` - number of control points n ≥ 4; the domain is [t0, t0 + (n−3)·dt].
    /// * `samples` - (time (s), pose) pairs, at least one, every time inside the domain.
    ///
    /// # Errors
    /// * as [`CubicBSpline::new`] for `t0`, `dt`, `n_control`;
    /// * [`LieError::TooFewPoints`] for no samples;
    /// * [`LieError::OutOfDomain`] for a sample time outside the domain (or NaN);
    /// * [`LieError::NoConvergence`] with the root-mean-square residual if the iteration
    ///   does not settle in 100 iterations.
    ///
    /// ```
    /// use liegroup::{SO3, spline::CubicBSpline};
    /// use nalgebra::Vector3;
    /// // samples of a steady rotation about z at 0.5 rad/s, fitted with 6 control points
    /// let samples: Vec<(f64, SO3)> = (0..=30)
    ///     .map(|k| {
    ///         let t = 0.1 * f64::from(k);
    ///         (t, SO3::exp(&Vector3::new(0.0, 0.0, 0.5 * t)))
    ///     })
    ///     .collect();
    /// let spline = CubicBSpline::fit(0.0, 1.0, 6, &samples).unwrap();
    /// let s = spline.evaluate(1.234).unwrap();
    /// assert!((s.pose.log() - Vector3::new(0.0, 0.0, 0.617)).norm() < 1e-9);
    /// assert!((s.velocity - Vector3::new(0.0, 0.0, 0.5)).norm() < 1e-9);
    /// ```
    pub fn fit(t0: f64, dt: f64, n_control: usize, samples: &[(f64, G)]) -> Result<Self, LieError> {
        // validates t0, dt and n_control, and gives the segment lookup
        let spline = Self::new(t0, dt, vec![G::identity(); n_control])?;
        if samples.is_empty() {
            return Err(LieError::TooFewPoints {
                what: "samples",
                needed: 1,
                got: 0,
            });
        }
        let located = samples
            .iter()
            .map(|(t, _)| spline.locate(*t))
            .collect::<Result<Vec<_>, _>>()?;
        let scale = samples
            .iter()
            .map(|(_, x)| x.log().norm())
            .fold(1.0_f64, f64::max);
        let step_tolerance = LSQ_STEP_TOLERANCE * scale;

        // start: the sample nearest in time to each control point's knot t0 + (k − 1)·dt
        let mut order: Vec<usize> = (0..samples.len()).collect();
        order.sort_by(|&a, &b| samples[a].0.total_cmp(&samples[b].0));
        let mut p: Vec<G> = (0..n_control)
            .map(|k| {
                let knot = t0 + (k as f64 - 1.0) * dt;
                let after = order.partition_point(|&s| samples[s].0 < knot);
                let candidates = [after.checked_sub(1), (after < order.len()).then_some(after)];
                let nearest = candidates
                    .into_iter()
                    .flatten()
                    .min_by(|&a, &b| {
                        let da = (samples[order[a]].0 - knot).abs();
                        let db = (samples[order[b]].0 - knot).abs();
                        da.total_cmp(&db)
                    })
                    .map_or(0, |i| order[i]);
                samples[nearest].1
            })
            .collect();

        let cost_of = |p: &[G]| -> f64 {
            let c: f64 = samples
                .iter()
                .zip(&located)
                .map(|((_, x), &(i, u))| sample_residual(&p[i..i + 4], u, x).norm_squared())
                .sum();
            if c.is_nan() { f64::INFINITY } else { c }
        };
        let mut cost = cost_of(&p);
        let mut normal = BandedSystem::new(n_control * D, 4 * D - 1);
        let mut lambda = 1e-4;
        let mut trial = p.clone();
        let mut iterations = 0;
        while iterations < LSQ_MAX_ITERATIONS {
            iterations += 1;
            // normal equations JᵀJ δ = −Jᵀr, block band of width 4
            normal.clear();
            for ((_, x), &(i, u)) in samples.iter().zip(&located) {
                let r = sample_residual(&p[i..i + 4], u, x);
                let jac: [SMatrix<f64, D, D>; 4] =
                    std::array::from_fn(|a| sample_jacobian(&p[i..i + 4], u, x, a));
                for a in 0..4 {
                    let ga = jac[a].transpose() * r;
                    for row in 0..D {
                        normal.rhs[(i + a) * D + row] -= ga[row];
                    }
                    for b in 0..=a {
                        let block = jac[a].transpose() * jac[b];
                        for row in 0..D {
                            for col in 0..D {
                                let (gr, gc) = ((i + a) * D + row, (i + b) * D + col);
                                if gc <= gr {
                                    *normal.at(gr, gc) += block[(row, col)];
                                }
                            }
                        }
                    }
                }
            }
            // damped solves until the cost decreases
            let max_diagonal = (0..n_control * D)
                .map(|k| *normal.at(k, k))
                .fold(0.0, f64::max);
            let floor = 1e-12 * max_diagonal.max(f64::MIN_POSITIVE);
            let mut accepted = false;
            while lambda < 1e12 {
                let Some(delta) = normal.solve_damped(lambda, floor) else {
                    lambda *= 10.0;
                    continue;
                };
                let mut largest = 0.0_f64;
                for (k, (target, start)) in trial.iter_mut().zip(&p).enumerate() {
                    let d = SVector::<f64, D>::from_column_slice(&delta[k * D..(k + 1) * D]);
                    largest = largest.max(d.norm());
                    *target = start.plus(&d);
                }
                if largest <= step_tolerance && lambda <= 1.0 {
                    // at a stationary point: the step is rounding noise
                    return Self::new(t0, dt, p);
                }
                let trial_cost = cost_of(&trial);
                if trial_cost < cost {
                    std::mem::swap(&mut p, &mut trial);
                    cost = trial_cost;
                    lambda = (lambda * 0.3).max(1e-12);
                    accepted = true;
                    break;
                }
                lambda *= 10.0;
            }
            if !accepted {
                break;
            }
        }
        Err(LieError::NoConvergence {
            what: "least-squares cubic B-spline fit",
            iterations,
            residual: (cost / samples.len() as f64).sqrt(),
        })
    }
}

/// The pose of the cumulative spline with the 4 control points `p` at normalised time `u`.
#[inline]
fn blend<G: LieGroup>(p: &[G], u: f64) -> G {
    let (b, _, _) = cumulative_basis(u);
    let mut x = p[0];
    for j in 0..3 {
        x = x.compose(&G::exp(&(p[j].between(&p[j + 1]).log() * b[j])));
    }
    x
}

/// The right residual log(X(u)⁻¹ x) of a sample on the segment with control points `p`.
#[inline]
fn sample_residual<G: LieGroup>(p: &[G], u: f64, x: &G) -> G::Tangent {
    blend(p, u).between(x).log()
}

/// Central-difference Jacobian of [`sample_residual`] with respect to a right perturbation
/// of control point `which` (0 … 3).
fn sample_jacobian<G, const D: usize>(p: &[G], u: f64, x: &G, which: usize) -> SMatrix<f64, D, D>
where
    G: LieGroup<Tangent = SVector<f64, D>>,
{
    const H: f64 = 1e-6;
    let mut jac = SMatrix::<f64, D, D>::zeros();
    for col in 0..D {
        let mut e = SVector::<f64, D>::zeros();
        e[col] = H;
        let (mut plus, mut minus) = ([p[0], p[1], p[2], p[3]], [p[0], p[1], p[2], p[3]]);
        plus[which] = p[which].plus(&e);
        minus[which] = p[which].plus(&-e);
        let rp = sample_residual(&plus, u, x);
        let rm = sample_residual(&minus, u, x);
        jac.set_column(col, &((rp - rm) * (0.5 / H)));
    }
    jac
}

/// A symmetric positive semi-definite banded system (lower band stored) with its
/// right-hand side, solved by banded Cholesky after Levenberg–Marquardt damping.
struct BandedSystem {
    /// Order N.
    n: usize,
    /// Number of sub-diagonals w.
    width: usize,
    /// Lower band: entry (i, j), i − w ≤ j ≤ i, at i·(w + 1) + (i − j).
    band: Vec<f64>,
    /// Right-hand side, length N.
    rhs: Vec<f64>,
    /// Work copy of the band for the factorisation.
    factor: Vec<f64>,
}

impl BandedSystem {
    fn new(n: usize, width: usize) -> Self {
        Self {
            n,
            width,
            band: vec![0.0; n * (width + 1)],
            rhs: vec![0.0; n],
            factor: vec![0.0; n * (width + 1)],
        }
    }

    fn clear(&mut self) {
        self.band.fill(0.0);
        self.rhs.fill(0.0);
    }

    /// Entry (i, j) of the lower band (precondition: i − w ≤ j ≤ i).
    #[inline]
    fn at(&mut self, i: usize, j: usize) -> &mut f64 {
        &mut self.band[i * (self.width + 1) + (i - j)]
    }

    /// Solves (A + λ·diag(A) + floor·I) x = rhs; `None` if the factorisation breaks down.
    fn solve_damped(&mut self, lambda: f64, floor: f64) -> Option<Vec<f64>> {
        let (n, w) = (self.n, self.width);
        let stride = w + 1;
        self.factor.copy_from_slice(&self.band);
        for i in 0..n {
            self.factor[i * stride] *= 1.0 + lambda;
            self.factor[i * stride] += floor;
        }
        // banded Cholesky L Lᵀ, in place
        let l = &mut self.factor;
        for i in 0..n {
            let first = i.saturating_sub(w);
            for j in first..=i {
                let mut sum = l[i * stride + (i - j)];
                for k in first.max(j.saturating_sub(w))..j {
                    sum -= l[i * stride + (i - k)] * l[j * stride + (j - k)];
                }
                if i == j {
                    if !sum.is_finite() || sum <= 0.0 {
                        return None;
                    }
                    l[i * stride] = sum.sqrt();
                } else {
                    l[i * stride + (i - j)] = sum / l[j * stride];
                }
            }
        }
        // forward L y = b, then back Lᵀ x = y
        let mut x = self.rhs.clone();
        for i in 0..n {
            let mut sum = x[i];
            for k in i.saturating_sub(w)..i {
                sum -= l[i * stride + (i - k)] * x[k];
            }
            x[i] = sum / l[i * stride];
        }
        for i in (0..n).rev() {
            let mut sum = x[i];
            for k in i + 1..n.min(i + w + 1) {
                sum -= l[k * stride + (k - i)] * x[k];
            }
            x[i] = sum / l[i * stride];
        }
        Some(x)
    }
}
