//! OpenSim's `WrapTorus::wrapLine`: find where the line comes closest to the tube's centre
//! circle, put a cylinder of the tube radius there (axis along the circle's tangent,
//! restricted to the side facing the torus axis) and wrap over that cylinder.
//!
//! The closest point comes from OpenSim's `findClosestPoint`: MINPACK's `lmdif` (one
//! unknown, forward-difference Jacobian with step 1e-5, tolerances 1e-4) on OpenSim's
//! residual (which doubles the circle term of the true derivative of the squared distance,
//! so it is not exactly the closest point), searched from each end of the segment; the
//! candidate nearer the circle (or the one on the quadrant's side) wins.

use super::cylinder;
use super::geometry::{V3, sign, unit_or_zero};
use super::{Action, ClassicQuadrant, LineWrap, Side, SurfaceWrap};
use nalgebra::Matrix3;

/// Length OpenSim gives the local cylinder (m).
const CYLINDER_LENGTH: f64 = 10000.0;

/// Wraps p1→p2 (torus frame: centre circle of radius `outer` in the xy plane) over a torus
/// with tube radius `inner`, restricted to `side`.
pub(crate) fn wrap(p1: &V3, p2: &V3, inner: f64, outer: f64, side: Side, single: bool) -> LineWrap {
    let Some(centre) = closest_circle_point(p1, p2, outer, side) else {
        return LineWrap::action(Action::NoWrap);
    };
    // cylinder frame: x toward the torus axis, y = −z of the torus, z = x × y (the circle's
    // tangent); rows of `to_cyl` are these axes in the torus frame
    let x = unit_or_zero(&(-centre)).0;
    let y = V3::new(0.0, 0.0, -1.0);
    let z = x.cross(&y);
    let to_cyl = Matrix3::from_rows(&[x.transpose(), y.transpose(), z.transpose()]);
    let q1 = to_cyl * (p1 - centre);
    let q2 = to_cyl * (p2 - centre);
    let line = cylinder::wrap(
        &q1,
        &q2,
        inner,
        CYLINDER_LENGTH,
        ClassicQuadrant::Positive(0),
        single,
    );
    // OpenSim reports "wrapped" whatever the cylinder decided; without tangent points the
    // length change is NaN and the segment is never chosen
    let wrap = match line.action {
        Action::Wrapped | Action::Mandatory => line.wrap.map(|w| SurfaceWrap {
            r1: to_cyl.transpose() * w.r1 + centre,
            r2: to_cyl.transpose() * w.r2 + centre,
            arc: w.arc,
        }),
        Action::NoWrap | Action::Inside => None,
    };
    LineWrap {
        action: Action::Wrapped,
        wrap,
    }
}

/// OpenSim's residual for the point p + u·n of the line (n = unit(q − p)).
fn residual(p: &V3, n: &V3, radius: f64, u: f64) -> f64 {
    let c2 = 2.0 * p.dot(n);
    let c3 = p.x * n.x + p.y * n.y;
    let c4 = n.x * n.x + n.y * n.y;
    let c5 = p.x * p.x + p.y * p.y;
    c2 + 2.0 * u
        - 2.0 * radius * (2.0 * c4 * u + 2.0 * c3) / (u * u * c4 + 2.0 * c3 * u + c5).sqrt()
}

/// The point of the circle of `radius` (xy plane) nearest the line, as OpenSim chooses it;
/// `None` if the quadrant rejects both candidates (or the candidate is on the torus axis).
fn closest_circle_point(p1: &V3, p2: &V3, radius: f64, side: Side) -> Option<V3> {
    let (n, len) = unit_or_zero(&(p2 - p1));
    if len == 0.0 {
        return None;
    }
    let u1 = lmdif_1d(|u| residual(p1, &n, radius, u));
    let a1 = p1 + n * u1;
    // and from the other end
    let m = -n;
    let u2 = lmdif_1d(|u| residual(p2, &m, radius, u));
    let a2 = p2 + m * u2;
    let distance = |a: &V3| {
        (a.norm_squared() + radius * radius - 2.0 * radius * (a.x * a.x + a.y * a.y).sqrt())
            .max(0.0)
            .sqrt()
    };
    let use_first = match side.axis_sign() {
        Some((axis, want)) => match (sign(a1[axis]) == want, sign(a2[axis]) == want) {
            (true, true) => distance(&a1) < distance(&a2),
            (true, false) => true,
            (false, true) => false,
            (false, false) => return None,
        },
        None => distance(&a1) < distance(&a2),
    };
    let a = if use_first { a1 } else { a2 };
    let rho = (a.x * a.x + a.y * a.y).sqrt();
    if rho.is_nan() || rho <= 0.0 || rho.is_infinite() {
        return None;
    }
    Some(V3::new(a.x * radius / rho, a.y * radius / rho, 0.0))
}

/// MINPACK `lmdif` for one residual in one unknown from x = 0, with OpenSim's settings
/// (ftol = xtol = 1e-4, gtol = 0, factor 0.2, mode 1, forward-difference step 1e-5, at most
/// 500 evaluations): the trust-region Levenberg–Marquardt iteration reduced to scalars.
fn lmdif_1d(f: impl Fn(f64) -> f64) -> f64 {
    const FTOL: f64 = 1e-4;
    const XTOL: f64 = 1e-4;
    const FACTOR: f64 = 0.2;
    const STEP: f64 = 1e-5;
    const MAX_EVALUATIONS: usize = 500;
    const MACHEP: f64 = 1.2e-16;
    const DWARF: f64 = 1.0e-38;
    let mut x = 0.0;
    let mut fx = f(x);
    let mut evaluations = 0;
    if !fx.is_finite() {
        return x;
    }
    let mut fnorm = fx.abs();
    let mut par = 0.0_f64;
    let mut diag = 0.0_f64;
    let mut delta = 0.0_f64;
    let mut xnorm = 0.0_f64;
    let mut first = true;
    loop {
        // outer iteration: Jacobian (its QR is r = −J, qᵀf = −f)
        let jac = (f(x + STEP) - fx) / STEP;
        if !jac.is_finite() {
            return x;
        }
        let jnorm = jac.abs();
        if first {
            diag = if jnorm == 0.0 { 1.0 } else { jnorm };
            xnorm = (diag * x).abs();
            delta = FACTOR * xnorm;
            if delta.abs() <= 1e-4 {
                delta = FACTOR;
            }
        }
        let gnorm = if fnorm != 0.0 && jnorm != 0.0 {
            (jac * fx / fnorm / jnorm).abs()
        } else {
            0.0
        };
        if gnorm <= 0.0 {
            return x;
        }
        diag = diag.max(jnorm);
        loop {
            // Levenberg–Marquardt parameter and step (lmpar with n = 1)
            let step = lm_step(jac, fx, diag, delta, &mut par, DWARF);
            let trial = x + step;
            let pnorm = (diag * step).abs();
            if first {
                delta = delta.min(pnorm);
            }
            let ftrial = f(trial);
            evaluations += 1;
            if !ftrial.is_finite() {
                return x;
            }
            let fnorm1 = ftrial.abs();
            let actred = if 0.1 * fnorm1 < fnorm {
                1.0 - (fnorm1 / fnorm).powi(2)
            } else {
                -1.0
            };
            let temp1 = (jac * step).abs() / fnorm;
            let temp2 = par.sqrt() * pnorm / fnorm;
            let prered = temp1 * temp1 + temp2 * temp2 / 0.5;
            let dirder = -(temp1 * temp1 + temp2 * temp2);
            let ratio = if prered != 0.0 { actred / prered } else { 0.0 };
            if ratio <= 0.25 {
                let mut t = if actred >= 0.0 {
                    0.5
                } else {
                    0.5 * dirder / (dirder + 0.5 * actred)
                };
                if 0.1 * fnorm1 >= fnorm || t < 0.1 {
                    t = 0.1;
                }
                delta = t * delta.min(pnorm / 0.1);
                par /= t;
            } else if par == 0.0 || ratio >= 0.75 {
                delta = pnorm / 0.5;
                par *= 0.5;
            }
            if ratio >= 1e-4 {
                x = trial;
                fx = ftrial;
                xnorm = (diag * x).abs();
                fnorm = fnorm1;
                first = false;
            }
            let small = actred.abs() <= FTOL && prered <= FTOL && 0.5 * ratio <= 1.0;
            if small || delta <= XTOL * xnorm {
                return x;
            }
            let tiny = actred.abs() <= MACHEP && prered <= MACHEP && 0.5 * ratio <= 1.0;
            if evaluations >= MAX_EVALUATIONS || tiny || delta <= MACHEP * xnorm || gnorm <= MACHEP
            {
                return x;
            }
            if ratio >= 1e-4 {
                break;
            }
        }
    }
}

/// MINPACK `lmpar` for n = 1: the step −x(par) with x(par) = J f / (J² + par·d²), par chosen
/// so that |d·x| is within 10 % of `delta` (at most 10 iterations).
fn lm_step(jac: f64, fx: f64, diag: f64, delta: f64, par: &mut f64, dwarf: f64) -> f64 {
    if jac == 0.0 {
        *par = 0.0;
        return 0.0;
    }
    let gauss_newton = fx / jac;
    let mut dxnorm = (diag * gauss_newton).abs();
    let mut fp = dxnorm - delta;
    if fp <= 0.1 * delta {
        *par = 0.0;
        return -gauss_newton;
    }
    // bounds on par: parl from the Newton step, paru from the gradient
    let w = diag / jac.abs();
    let mut parl = ((fp / delta) / w) / w;
    let gnorm = (jac * fx).abs() / diag;
    let mut paru = gnorm / delta;
    if paru == 0.0 {
        paru = dwarf / delta.min(0.1);
    }
    *par = par.max(parl).min(paru);
    if *par == 0.0 {
        *par = gnorm / dxnorm;
    }
    let mut x;
    let mut iterations = 0;
    loop {
        iterations += 1;
        if *par == 0.0 {
            *par = dwarf.max(0.001 * paru);
        }
        let d = par.sqrt() * diag;
        let s2 = jac * jac + d * d;
        x = jac * fx / s2;
        dxnorm = (diag * x).abs();
        let previous = fp;
        fp = dxnorm - delta;
        if fp.abs() <= 0.1 * delta
            || (parl == 0.0 && fp <= previous && previous < 0.0)
            || iterations == 10
        {
            break;
        }
        let w = diag / s2.sqrt();
        let parc = ((fp / delta) / w) / w;
        if fp > 0.0 {
            parl = parl.max(*par);
        }
        if fp < 0.0 {
            paru = paru.min(*par);
        }
        *par = parl.max(*par + parc);
    }
    -x
}
