//! Obstacle surfaces in their own frame: implicit function, normal, shape operator, and
//! geodesic shooting with the Jacobi fields the path-error Jacobian needs.
//!
//! Local frames: every surface is centred at the obstacle-frame origin. The cylinder and the
//! torus have their axis along local z. Each surface is written as f(x) = 0 with f < 0 inside,
//! scaled so that |∇f| = 1 on the sphere, cylinder and torus (f is then the signed distance to
//! first order, in m).

use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

use crate::error::WrapError;
use crate::parry_bridge;

/// The shape of an obstacle, dimensions in m, in the obstacle frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Surface {
    /// Sphere of `radius` centred at the origin.
    Sphere {
        /// Radius (m).
        radius: f64,
    },
    /// Infinite circular cylinder of `radius`, axis = local z through the origin.
    Cylinder {
        /// Radius (m).
        radius: f64,
    },
    /// Capped (finite) circular cylinder, axis = local z, |z| ≤ `half_height`, flat end caps
    /// (parry's `Cylinder`). The wire wraps the lateral surface only: a contact geodesic that
    /// would leave it over a cap edge is [`WrapError::OffLateralSurface`] (a wire that may
    /// slide off the end wants a [`Surface::Capsule`]). A straight part that passes beyond
    /// the end does not touch it.
    CappedCylinder {
        /// Radius (m).
        radius: f64,
        /// Half the length of the lateral surface along z (m).
        half_height: f64,
    },
    /// Capsule: the points within `radius` of the axis segment z ∈ [−`half_height`,
    /// `half_height`] (parry's `Capsule`): a cylinder closed by two hemispheres, a C¹
    /// surface whose geodesics are helices on the cylinder and great circles on the caps.
    Capsule {
        /// Radius of the cylinder and the hemispheres (m).
        radius: f64,
        /// Half the length of the cylindrical part (m).
        half_height: f64,
    },
    /// Ellipsoid x²/a² + y²/b² + z²/c² = 1 with `semi_axes` = (a, b, c).
    Ellipsoid {
        /// Semi-axes (a, b, c) along local x, y, z (m).
        semi_axes: Vector3<f64>,
    },
    /// Torus about local z: tube centre circle of radius `major_radius` in the xy plane, tube
    /// radius `minor_radius` < `major_radius`.
    Torus {
        /// Radius of the tube's centre circle (m).
        major_radius: f64,
        /// Tube radius (m).
        minor_radius: f64,
    },
}

/// Implicit-surface quantities at a point: value, gradient, Hessian.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Implicit {
    pub f: f64,
    pub grad: Vector3<f64>,
    pub hess: Matrix3<f64>,
}

/// The end state of a shot geodesic (local frame) and its two binormal Jacobi fields.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Shot {
    /// End point.
    pub point: Vector3<f64>,
    /// Unit tangent at the end.
    pub tangent: Vector3<f64>,
    /// Jacobi field a(l), a'(l) for a(0) = 1, a'(0) = 0 (binormal shift of the start).
    pub shift: (f64, f64),
    /// Jacobi field a(l), a'(l) for a(0) = 0, a'(0) = 1 (rotation of the start tangent).
    pub turn: (f64, f64),
}

impl Surface {
    /// Checks that every dimension is finite and strictly positive (and, for the torus,
    /// minor < major).
    ///
    /// # Errors
    /// [`WrapError::DegenerateObstacle`] naming `name` and the dimension.
    pub fn validate(&self, name: &str) -> Result<(), WrapError> {
        let bad = |dimension: &'static str, value: f64| WrapError::DegenerateObstacle {
            obstacle: name.to_string(),
            dimension,
            value,
        };
        let positive = |x: f64| x.is_finite() && x > 0.0;
        match *self {
            Surface::Sphere { radius } | Surface::Cylinder { radius } => {
                if !positive(radius) {
                    return Err(bad("radius", radius));
                }
            }
            Surface::CappedCylinder {
                radius,
                half_height,
            }
            | Surface::Capsule {
                radius,
                half_height,
            } => {
                if !positive(radius) {
                    return Err(bad("radius", radius));
                }
                if !positive(half_height) {
                    return Err(bad("half_height", half_height));
                }
            }
            Surface::Ellipsoid { semi_axes } => {
                for (i, name) in ["semi_axis_x", "semi_axis_y", "semi_axis_z"]
                    .into_iter()
                    .enumerate()
                {
                    if !positive(semi_axes[i]) {
                        return Err(bad(name, semi_axes[i]));
                    }
                }
            }
            Surface::Torus {
                major_radius,
                minor_radius,
            } => {
                if !positive(minor_radius) {
                    return Err(bad("minor_radius", minor_radius));
                }
                if !positive(major_radius) || major_radius <= minor_radius {
                    return Err(bad("major_radius (must exceed minor_radius)", major_radius));
                }
            }
        }
        Ok(())
    }

    /// A length scale of the surface (m): the smallest radius of curvature, used for step caps
    /// and integrator steps.
    pub fn length_scale(&self) -> f64 {
        match *self {
            Surface::Sphere { radius }
            | Surface::Cylinder { radius }
            | Surface::CappedCylinder { radius, .. }
            | Surface::Capsule { radius, .. } => radius,
            Surface::Ellipsoid { semi_axes } => {
                let amin = semi_axes.min();
                amin * amin / semi_axes.max()
            }
            Surface::Torus { minor_radius, .. } => minor_radius,
        }
    }

    /// A typical radius (m) for Newton step caps: the radius, the smallest semi-axis, or the
    /// tube radius.
    pub fn step_scale(&self) -> f64 {
        match *self {
            Surface::Sphere { radius }
            | Surface::Cylinder { radius }
            | Surface::CappedCylinder { radius, .. }
            | Surface::Capsule { radius, .. } => radius,
            Surface::Ellipsoid { semi_axes } => semi_axes.min(),
            Surface::Torus { minor_radius, .. } => minor_radius,
        }
    }

    /// True for the surfaces whose geodesics are closed-form (sphere, cylinders, capsule:
    /// great circles and helices), false for the integrated ones (ellipsoid, torus).
    pub fn is_analytic(&self) -> bool {
        !matches!(self, Surface::Ellipsoid { .. } | Surface::Torus { .. })
    }

    /// Implicit value f (negative inside; ≈ signed distance in m near the surface for the
    /// sphere, cylinder and torus), gradient and Hessian at `x` (local frame).
    pub(crate) fn implicit(&self, x: &Vector3<f64>) -> Implicit {
        match *self {
            Surface::Sphere { radius } => Implicit {
                f: (x.norm_squared() - radius * radius) / (2.0 * radius),
                grad: x / radius,
                hess: Matrix3::identity() / radius,
            },
            Surface::Cylinder { radius } | Surface::CappedCylinder { radius, .. } => Implicit {
                f: (x.x * x.x + x.y * x.y - radius * radius) / (2.0 * radius),
                grad: Vector3::new(x.x, x.y, 0.0) / radius,
                hess: Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, 0.0)) / radius,
            },
            Surface::Capsule {
                radius,
                half_height,
            } => {
                // (d² − R²)/(2R), d = distance to the axis segment: the cylinder's form on
                // the lateral part, the sphere's about the cap centre beyond it
                let v = x - Vector3::new(0.0, 0.0, x.z.clamp(-half_height, half_height));
                let diag = if x.z.abs() <= half_height {
                    Vector3::new(1.0, 1.0, 0.0)
                } else {
                    Vector3::new(1.0, 1.0, 1.0)
                };
                Implicit {
                    f: (v.norm_squared() - radius * radius) / (2.0 * radius),
                    grad: v / radius,
                    hess: Matrix3::from_diagonal(&diag) / radius,
                }
            }
            Surface::Ellipsoid { semi_axes } => {
                let inv2 = semi_axes.map(|a| 1.0 / (a * a));
                // scaled by the smallest semi-axis so that f ≈ distance near the tip of it
                let s = semi_axes.min();
                Implicit {
                    f: 0.5 * s * (x.component_mul(x).dot(&inv2) - 1.0),
                    grad: s * x.component_mul(&inv2),
                    hess: s * Matrix3::from_diagonal(&inv2),
                }
            }
            Surface::Torus {
                major_radius: rr,
                minor_radius: r,
            } => {
                // guard the axis (ρ = 0), where f is not smooth: points there are far outside
                let rho = (x.x * x.x + x.y * x.y).sqrt().max(1e-12 * rr);
                let d = rho - rr;
                let f = (d * d + x.z * x.z - r * r) / (2.0 * r);
                let grad = Vector3::new(d * x.x / rho, d * x.y / rho, x.z) / r;
                let rho3 = rho * rho * rho;
                let hxx = 1.0 - rr / rho + rr * x.x * x.x / rho3;
                let hyy = 1.0 - rr / rho + rr * x.y * x.y / rho3;
                let hxy = rr * x.x * x.y / rho3;
                let hess = Matrix3::new(hxx, hxy, 0.0, hxy, hyy, 0.0, 0.0, 0.0, 1.0) / r;
                Implicit { f, grad, hess }
            }
        }
    }

    /// Implicit value f at `x` (local frame), negative inside. For the capped cylinder this
    /// is the lateral surface's (the one the wire wraps); [`Surface::clearance`] is the
    /// solid's.
    pub fn value(&self, x: &Vector3<f64>) -> f64 {
        self.implicit(x).f
    }

    /// Outward unit normal at (or near) the surface point `x` (local frame).
    pub fn normal(&self, x: &Vector3<f64>) -> Vector3<f64> {
        self.implicit(x).grad.normalize()
    }

    /// Shape operator S = P·H·P/|∇f| at `x` (local frame), P = I − nnᵀ; dn = S·dx for a
    /// tangent displacement dx. Positive semi-definite on convex surfaces.
    pub(crate) fn shape_operator(&self, x: &Vector3<f64>) -> Matrix3<f64> {
        self.normal_and_shape(x).1
    }

    /// [`Surface::normal`] and [`Surface::shape_operator`] at `x` from one evaluation of the
    /// implicit function.
    pub(crate) fn normal_and_shape(&self, x: &Vector3<f64>) -> (Vector3<f64>, Matrix3<f64>) {
        let imp = self.implicit(x);
        let g = imp.grad.norm();
        let n = imp.grad / g;
        let p = Matrix3::identity() - n * n.transpose();
        (n, p * imp.hess * p / g)
    }

    /// Projects `x` onto the surface along the gradient (Newton on f), local frame.
    pub(crate) fn project(&self, x: &Vector3<f64>) -> Vector3<f64> {
        match *self {
            Surface::Sphere { radius } => {
                let n = x.norm();
                if n > 0.0 {
                    x * (radius / n)
                } else {
                    Vector3::new(radius, 0.0, 0.0)
                }
            }
            Surface::Cylinder { radius } | Surface::CappedCylinder { radius, .. } => {
                let rho = (x.x * x.x + x.y * x.y).sqrt();
                if rho > 0.0 {
                    Vector3::new(x.x * radius / rho, x.y * radius / rho, x.z)
                } else {
                    Vector3::new(radius, 0.0, x.z)
                }
            }
            Surface::Capsule {
                radius,
                half_height,
            } => {
                let c = Vector3::new(0.0, 0.0, x.z.clamp(-half_height, half_height));
                let v = x - c;
                let n = v.norm();
                if n > 0.0 {
                    c + v * (radius / n)
                } else {
                    c + Vector3::new(radius, 0.0, 0.0)
                }
            }
            Surface::Torus {
                major_radius: rr,
                minor_radius: r,
            } => {
                let rho = (x.x * x.x + x.y * x.y).sqrt();
                let (cx, cy) = if rho > 0.0 {
                    (x.x / rho, x.y / rho)
                } else {
                    (1.0, 0.0)
                };
                let d = Vector3::new(rho - rr, 0.0, x.z);
                let dn = d.norm();
                let d = if dn > 0.0 {
                    d * (r / dn)
                } else {
                    Vector3::new(r, 0.0, 0.0)
                };
                Vector3::new((rr + d.x) * cx, (rr + d.x) * cy, d.z)
            }
            Surface::Ellipsoid { .. } => {
                let mut y = *x;
                for _ in 0..20 {
                    let imp = self.implicit(&y);
                    let g2 = imp.grad.norm_squared();
                    let step = imp.f / g2;
                    y -= imp.grad * step;
                    if step.abs() < 1e-15 * self.length_scale() {
                        break;
                    }
                }
                y
            }
        }
    }

    /// Signed clearance (m) of `x` (local frame) from the obstacle's solid, negative inside:
    /// the exact distance by parry for the sphere, cylinders and capsule, the implicit value
    /// (≈ distance near the surface) for the ellipsoid and torus.
    pub fn clearance(&self, x: &Vector3<f64>) -> f64 {
        parry_bridge::signed_distance(self, x).unwrap_or_else(|| self.value(x))
    }

    /// If the segment a → b (local frame) enters the obstacle's solid, its point of closest
    /// approach (the tracking point where a touchdown starts): by parry for the sphere,
    /// cylinders and capsule (ray cast; closest point to the centre or axis segment), by
    /// minimising the implicit function along the segment on the ellipsoid (closed form) and
    /// torus (sampling and golden section). `None` if the segment stays outside.
    pub fn segment_entry(&self, a: &Vector3<f64>, b: &Vector3<f64>) -> Option<Vector3<f64>> {
        if let Some(hit) = parry_bridge::segment_entry(self, a, b) {
            return hit;
        }
        let d = b - a;
        let s = match *self {
            Surface::Ellipsoid { semi_axes } => {
                // f is quadratic along a line
                let (qa, qd) = (a.component_div(&semi_axes), d.component_div(&semi_axes));
                let dd = qd.norm_squared();
                if dd > 0.0 {
                    (-qa.dot(&qd) / dd).clamp(0.0, 1.0)
                } else {
                    0.0
                }
            }
            _ => {
                // torus: sample, then golden-section refine around the best sample
                const N: usize = 32;
                let mut best = (0.0, f64::INFINITY);
                for i in 0..=N {
                    let s = i as f64 / N as f64;
                    let v = self.value(&(a + d * s));
                    if v < best.1 {
                        best = (s, v);
                    }
                }
                let (mut lo, mut hi) = (
                    (best.0 - 1.0 / N as f64).max(0.0),
                    (best.0 + 1.0 / N as f64).min(1.0),
                );
                let g = 0.5 * (5f64.sqrt() - 1.0);
                for _ in 0..40 {
                    let m1 = hi - g * (hi - lo);
                    let m2 = lo + g * (hi - lo);
                    if self.value(&(a + d * m1)) < self.value(&(a + d * m2)) {
                        hi = m2;
                    } else {
                        lo = m1;
                    }
                }
                0.5 * (lo + hi)
            }
        };
        let p = a + d * s;
        (self.value(&p) < 0.0).then_some(p)
    }

    /// Shoots the geodesic from surface point `p0` with unit tangent `t0` over arc length `l`
    /// (may be negative: backwards), local frame. `step` is the integrator step (m) for the
    /// surfaces without a closed form.
    pub(crate) fn shoot(&self, p0: &Vector3<f64>, t0: &Vector3<f64>, l: f64, step: f64) -> Shot {
        match *self {
            Surface::Sphere { radius } => great_circle(&Vector3::zeros(), radius, p0, t0, l),
            Surface::Cylinder { radius } | Surface::CappedCylinder { radius, .. } => {
                helix(radius, p0, t0, l)
            }
            Surface::Capsule {
                radius,
                half_height,
            } => capsule_geodesic(radius, half_height, p0, t0, l),
            Surface::Ellipsoid { .. } => self.integrate_embedded(p0, t0, l, step),
            Surface::Torus {
                major_radius,
                minor_radius,
            } => torus_clairaut(major_radius, minor_radius, p0, t0, l, step),
        }
    }

    /// Geodesic and Jacobi fields integrated in the embedding space (any surface with an
    /// implicit function; the ellipsoid's production path): state (x, t, a₁, a₁′, a₂, a₂′) with
    /// x′ = t, t′ = −(tᵀHt/|∇f|²)∇f (the geodesic equation: the acceleration is normal) and
    /// a″ = −K a, by [`gbs_step`]s of at most `step`, each followed by a projection of x onto
    /// the surface (one Newton step on f) and of t onto the unit tangent.
    pub(crate) fn integrate_embedded(
        &self,
        p0: &Vector3<f64>,
        t0: &Vector3<f64>,
        l: f64,
        step: f64,
    ) -> Shot {
        let nstep = step_count(l, step);
        let h = l / nstep as f64;
        let mut y = [p0.x, p0.y, p0.z, t0.x, t0.y, t0.z, 1.0, 0.0, 0.0, 1.0];
        // the ellipsoid's constants once per shot, not per evaluation
        let rhs = match *self {
            Surface::Ellipsoid { semi_axes: ax } => EmbeddedRhs::Ellipsoid {
                inv2: ax.map(|a| 1.0 / (a * a)),
                k0: 1.0 / (ax.x * ax.y * ax.z).powi(2),
            },
            _ => EmbeddedRhs::Implicit(*self),
        };
        for _ in 0..nstep {
            y = gbs_step(|y| rhs.eval(y), &y, h);
            let x = Vector3::new(y[0], y[1], y[2]);
            let imp = self.implicit(&x);
            let x = x - imp.grad * (imp.f / imp.grad.norm_squared());
            let n = self.normal(&x);
            let t = Vector3::new(y[3], y[4], y[5]);
            let t = (t - n * n.dot(&t)).normalize();
            y[..3].copy_from_slice(x.as_slice());
            y[3..6].copy_from_slice(t.as_slice());
        }
        Shot {
            point: Vector3::new(y[0], y[1], y[2]),
            tangent: Vector3::new(y[3], y[4], y[5]),
            shift: (y[6], y[7]),
            turn: (y[8], y[9]),
        }
    }
}

/// The right-hand side of [`Surface::integrate_embedded`]: the ellipsoid with its constants
/// precomputed, or any surface through its implicit function.
#[derive(Debug, Clone, Copy)]
enum EmbeddedRhs {
    Ellipsoid {
        /// (1/a², 1/b², 1/c²).
        inv2: Vector3<f64>,
        /// 1/(a²b²c²).
        k0: f64,
    },
    Implicit(Surface),
}

impl EmbeddedRhs {
    /// Right-hand side of the embedded geodesic and Jacobi equations (see
    /// [`Surface::integrate_embedded`]): closed-form ∇f, tᵀHt and Gaussian curvature K on the
    /// ellipsoid (K = 1/(a²b²c²|x∘a⁻²|⁴)) and torus (K = d/((d² + z²)ρ), d = ρ − R), the
    /// shape operator's on the other surfaces.
    #[inline]
    fn eval(&self, y: &[f64; 10]) -> [f64; 10] {
        let x = Vector3::new(y[0], y[1], y[2]);
        let t = Vector3::new(y[3], y[4], y[5]);
        let (g, tht, k) = match *self {
            EmbeddedRhs::Ellipsoid { inv2, k0 } => {
                let g = x.component_mul(&inv2);
                let g2 = g.norm_squared();
                (g, t.component_mul(&t).dot(&inv2), k0 / (g2 * g2))
            }
            EmbeddedRhs::Implicit(Surface::Torus {
                major_radius: rr, ..
            }) => {
                // f = ((ρ − R)² + z²)/2 (unscaled)
                let rho = (x.x * x.x + x.y * x.y).sqrt().max(1e-12 * rr);
                let d = rho - rr;
                let g = Vector3::new(d * x.x / rho, d * x.y / rho, x.z);
                let txy2 = t.x * t.x + t.y * t.y;
                let radial = (x.x * t.x + x.y * t.y) / rho;
                let tht = t.norm_squared() - rr / rho * (txy2 - radial * radial);
                (g, tht, d / (g.norm_squared() * rho))
            }
            EmbeddedRhs::Implicit(surface) => {
                // the shape operator's terms (the sphere, cylinders and capsule have closed-
                // form geodesics in production; these serve the tests)
                let imp = surface.implicit(&x);
                let n = imp.grad.normalize();
                let s = surface.shape_operator(&x);
                let tp = t - n * n.dot(&t);
                let b = tp.cross(&n);
                let (tt, bb) = (tp.norm_squared().max(1e-300), b.norm_squared().max(1e-300));
                let kt = tp.dot(&(s * tp)) / tt;
                let kb = b.dot(&(s * b)) / bb;
                let tau = tp.dot(&(s * b)) / (tt * bb).sqrt();
                (imp.grad, t.dot(&(imp.hess * t)), kt * kb - tau * tau)
            }
        };
        let dt = g * (-tht / g.norm_squared());
        [
            t.x,
            t.y,
            t.z,
            dt.x,
            dt.y,
            dt.z,
            y[7],
            -k * y[6],
            y[9],
            -k * y[8],
        ]
    }
}

/// Number of integrator steps of at most `step` over arc length `l` (at least one; bounded,
/// so that a runaway length cannot hang the solver).
fn step_count(l: f64, step: f64) -> usize {
    ((l.abs() / step).ceil() as usize).clamp(1, 1_000_000)
}

/// Substep sequences of [`gbs_step`]: n = 2, 4, …, 2·`GBS_COLUMNS` midpoint substeps,
/// extrapolated to order 2·`GBS_COLUMNS` = 8 (17 right-hand-side evaluations per step).
const GBS_COLUMNS: usize = 4;

/// One Gragg–Bulirsch–Stoer step of y′ = f(y) over `h` from `y0`: the modified midpoint rule
/// (Euler start, no smoothing) with n = 2, 4, …, 2K substeps, whose error has an expansion in
/// even powers of h/n for even n (Gragg 1965), extrapolated to h/n → 0 by Aitken–Neville
/// (Hairer, Nørsett & Wanner, Solving ODEs I, II.9): order 2K. A fixed step count keeps the
/// shot a smooth function of its inputs, which Newton's method on the path error needs.
pub(crate) fn gbs_step<const N: usize>(
    f: impl Fn(&[f64; N]) -> [f64; N],
    y0: &[f64; N],
    h: f64,
) -> [f64; N] {
    let f0 = f(y0);
    // table[k] holds the extrapolation T(j, k) of the latest row j
    let mut table = [[0.0; N]; GBS_COLUMNS];
    for j in 0..GBS_COLUMNS {
        let n = 2 * (j + 1);
        let hs = h / n as f64;
        let mut prev = *y0;
        let mut z = *y0;
        for i in 0..N {
            z[i] += hs * f0[i];
        }
        for _ in 1..n {
            let fz = f(&z);
            for i in 0..N {
                let next = prev[i] + 2.0 * hs * fz[i];
                prev[i] = z[i];
                z[i] = next;
            }
        }
        let mut cur = z;
        for (k, row) in table.iter_mut().enumerate().take(j) {
            // T(j, k + 1) = T(j, k) + (T(j, k) − T(j − 1, k))/((n_j/n_{j−k−1})² − 1)
            let ratio = n as f64 / (2 * (j - k)) as f64;
            let w = 1.0 / (ratio * ratio - 1.0);
            for (ti, ci) in row.iter_mut().zip(cur.iter_mut()) {
                let next = *ci + (*ci - *ti) * w;
                *ti = *ci;
                *ci = next;
            }
        }
        table[j] = cur;
    }
    table[GBS_COLUMNS - 1]
}

/// Torus geodesic reduced by Clairaut's relation: with v the tube angle, u the azimuth and
/// r = R + a·cos v the distance from the axis, r²u′ = c (= r·sin ψ, ψ the angle from the
/// meridian) is constant, so u is a quadrature u′ = c/r² and v obeys the one-degree-of-
/// freedom a·v″ = −c² sin v/r³; the Jacobi fields obey a″ = −K a, K = cos v/(a·r). State
/// (cos v, sin v, v′, u − u₀, a₁, a₁′, a₂, a₂′), cos v and sin v carried so that the
/// right-hand side needs one division and no trigonometry; no projection (the state stays
/// on the surface by construction), [`gbs_step`]s of at most `step`.
fn torus_clairaut(
    rr: f64,
    a: f64,
    p0: &Vector3<f64>,
    t0: &Vector3<f64>,
    l: f64,
    step: f64,
) -> Shot {
    // start: azimuth and tube angle from the point, (u′, v′) from the tangent
    let rho = (p0.x * p0.x + p0.y * p0.y).sqrt().max(1e-12 * rr);
    let (cu, su) = (p0.x / rho, p0.y / rho);
    let (d, z) = (rho - rr, p0.z);
    let hv = (d * d + z * z).sqrt().max(1e-300);
    let (cv, sv) = (d / hv, z / hv);
    let (tu, tv) = (
        -su * t0.x + cu * t0.y,
        -sv * (cu * t0.x + su * t0.y) + cv * t0.z,
    );
    let tn = (tu * tu + tv * tv).sqrt().max(1e-300);
    let c = (rr + a * cv) * tu / tn;
    let rhs = |y: &[f64; 8]| {
        let ir = 1.0 / (rr + a * y[0]);
        let q = c * ir;
        let k = y[0] * ir / a;
        [
            -y[1] * y[2],
            y[0] * y[2],
            -q * q * ir * y[1] / a,
            q * ir,
            y[5],
            -k * y[4],
            y[7],
            -k * y[6],
        ]
    };
    let nstep = step_count(l, step);
    let h = l / nstep as f64;
    let mut y = [cv, sv, tv / (tn * a), 0.0, 1.0, 0.0, 0.0, 1.0];
    for _ in 0..nstep {
        y = gbs_step(rhs, &y, h);
        let s = 1.0 / (y[0] * y[0] + y[1] * y[1]).sqrt();
        y[0] *= s;
        y[1] *= s;
    }
    let (sd, cd) = y[3].sin_cos();
    let (cu, su) = (cu * cd - su * sd, su * cd + cu * sd);
    let (cv, sv) = (y[0], y[1]);
    let r = rr + a * cv;
    let e_u = Vector3::new(-su, cu, 0.0);
    let e_v = Vector3::new(-sv * cu, -sv * su, cv);
    Shot {
        point: Vector3::new(r * cu, r * su, a * sv),
        tangent: (e_u * (c / r) + e_v * (a * y[2])).normalize(),
        shift: (y[4], y[5]),
        turn: (y[6], y[7]),
    }
}

/// Great circle on the sphere of `radius` about `centre`: p(s) = c + cos(s/R)(p0 − c) +
/// R sin(s/R) t0, Jacobi fields cos/sin (K = 1/R²).
fn great_circle(
    centre: &Vector3<f64>,
    radius: f64,
    p0: &Vector3<f64>,
    t0: &Vector3<f64>,
    l: f64,
) -> Shot {
    let q = p0 - centre;
    let (sn, cs) = (l / radius).sin_cos();
    Shot {
        point: centre + q * cs + t0 * (radius * sn),
        tangent: t0 * cs - q * (sn / radius),
        shift: (cs, -sn / radius),
        turn: (radius * sn, cs),
    }
}

/// Helix on the cylinder of `radius` about local z: constant slope, the angle advances by
/// c·s/R; Jacobi fields linear (K = 0).
fn helix(radius: f64, p0: &Vector3<f64>, t0: &Vector3<f64>, l: f64) -> Shot {
    let phi0 = p0.y.atan2(p0.x);
    let e_phi = Vector3::new(-phi0.sin(), phi0.cos(), 0.0);
    let c = t0.dot(&e_phi);
    let h = t0.z;
    let phi = phi0 + c * l / radius;
    let (sp, cp) = phi.sin_cos();
    Shot {
        point: Vector3::new(radius * cp, radius * sp, p0.z + h * l),
        tangent: Vector3::new(-c * sp, c * cp, h),
        shift: (1.0, 0.0),
        turn: (l, 1.0),
    }
}

/// Geodesic on the capsule: helix pieces on the cylinder |z| ≤ h and great-circle pieces on
/// the caps, joined where it crosses a seam circle z = ±h. The surface is C¹ (tangent planes
/// agree on the seams) and its curvature is bounded, so the tangent and the Jacobi fields
/// a, a′ are continuous there; the Jacobi transfer matrices of the pieces multiply. A
/// negative length runs the reversed geodesic (tangent −t0, binormal −b).
fn capsule_geodesic(radius: f64, h: f64, p0: &Vector3<f64>, t0: &Vector3<f64>, l: f64) -> Shot {
    if l < 0.0 {
        let s = capsule_geodesic(radius, h, p0, &-t0, -l);
        return Shot {
            point: s.point,
            tangent: -s.tangent,
            shift: (s.shift.0, -s.shift.1),
            turn: (-s.turn.0, s.turn.1),
        };
    }
    let (mut p, mut t, mut rem) = (*p0, *t0, l);
    // Jacobi transfer matrix [[∂a/∂a0, ∂a/∂a0′], [∂a′/∂a0, ∂a′/∂a0′]]
    let mut m = [[1.0, 0.0], [0.0, 1.0]];
    // bounded: each full piece covers at least min(2h, πR)
    for _ in 0..10_000 {
        if rem <= 0.0 {
            break;
        }
        let cap = if p.z > h || (p.z >= h && t.z > 0.0) {
            1.0
        } else if p.z < -h || (p.z <= -h && t.z < 0.0) {
            -1.0
        } else {
            0.0
        };
        let (shot, len, exits) = if cap != 0.0 {
            // height above the seam plane along the great circle: cap·(q_z cos θ + R t_z sin θ)
            // = A cos(θ − φ); the circle returns to the seam at θ = φ + π/2
            let centre = Vector3::new(0.0, 0.0, cap * h);
            let phi = (radius * t.z * cap).atan2((p.z - centre.z) * cap);
            let exit = radius * (phi + std::f64::consts::FRAC_PI_2).max(0.0);
            let len = rem.min(exit);
            (great_circle(&centre, radius, &p, &t, len), len, len < rem)
        } else {
            let exit = if t.z > 0.0 {
                (h - p.z) / t.z
            } else if t.z < 0.0 {
                (-h - p.z) / t.z
            } else {
                f64::INFINITY
            };
            let len = rem.min(exit.max(0.0));
            (helix(radius, &p, &t, len), len, len < rem)
        };
        // m ← piece · m, the piece's matrix being [[shift.0, turn.0], [shift.1, turn.1]]
        let (a, b, c, d) = (shot.shift.0, shot.turn.0, shot.shift.1, shot.turn.1);
        m = [
            [a * m[0][0] + b * m[1][0], a * m[0][1] + b * m[1][1]],
            [c * m[0][0] + d * m[1][0], c * m[0][1] + d * m[1][1]],
        ];
        p = shot.point;
        t = shot.tangent;
        if exits {
            // on the seam exactly, so the next piece starts on the other side
            p.z = p.z.signum() * h;
        }
        rem -= len;
    }
    Shot {
        point: p,
        tangent: t,
        shift: (m[0][0], m[1][0]),
        turn: (m[0][1], m[1][1]),
    }
}
