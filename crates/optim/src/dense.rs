//! Small dense Cholesky factorisation and solve, row-major, in place and allocation-free: the
//! ndof × ndof systems of the active-set QP and of `musculoskeletal`'s IK steps.
//!
//! ```
//! // A = [[4, 2], [2, 3]], b = (2, 1): x = (0.5, 0)
//! let mut a = [4.0, 2.0, 2.0, 3.0];
//! assert!(optim::dense::cholesky_in_place(&mut a, 2, |_| 0.0));
//! let mut b = [2.0, 1.0];
//! optim::dense::cholesky_solve(&a, 2, &mut b);
//! assert!((b[0] - 0.5).abs() < 1e-15 && b[1].abs() < 1e-15);
//! ```

/// Overwrites the lower triangle of the row-major `n × n` SPD matrix `a` with its Cholesky
/// factor L (A = L Lᵀ). Returns false, leaving `a` partly factored, when a pivot is not finite
/// or not above `min_pivot(j)` (0 for plain positive definiteness; a relative floor to reject
/// near-singular systems).
pub fn cholesky_in_place(a: &mut [f64], n: usize, min_pivot: impl Fn(usize) -> f64) -> bool {
    for j in 0..n {
        let mut d = a[j * n + j];
        for k in 0..j {
            d -= a[j * n + k] * a[j * n + k];
        }
        if !(d.is_finite() && d > min_pivot(j)) {
            return false;
        }
        let d = d.sqrt();
        a[j * n + j] = d;
        for i in j + 1..n {
            let mut s = a[i * n + j];
            for k in 0..j {
                s -= a[i * n + k] * a[j * n + k];
            }
            a[i * n + j] = s / d;
        }
    }
    true
}

/// Solves `L Lᵀ z = r` in place (`r` becomes z) with the factor from [`cholesky_in_place`].
pub fn cholesky_solve(l: &[f64], n: usize, r: &mut [f64]) {
    for i in 0..n {
        let mut s = r[i];
        for k in 0..i {
            s -= l[i * n + k] * r[k];
        }
        r[i] = s / l[i * n + i];
    }
    for i in (0..n).rev() {
        let mut s = r[i];
        for k in i + 1..n {
            s -= l[k * n + i] * r[k];
        }
        r[i] = s / l[i * n + i];
    }
}
