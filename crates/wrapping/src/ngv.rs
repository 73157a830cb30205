//! Natural geodesic variations (Scholz et al. 2015, as in Simbody's `CableSpan`): each
//! contact geodesic is given by its start point, start tangent and length; Newton's method
//! drives the path error (misalignment of the straight segments with the geodesic tangents
//! at both ends of every geodesic, 4 per obstacle) to zero with the analytic Jacobian of the
//! four natural corrections (tangential shift, binormal shift, tangent rotation, length),
//! carried to the geodesic end by the Jacobi fields. The Jacobian is block tridiagonal
//! (obstacle i couples to i ± 1 only); it is stored dense and solved by Gaussian elimination
//! in a preallocated buffer.

use liegroup::SE3;
use nalgebra::{Matrix3, Vector3};

use crate::closed_form::{wrap_capsule, wrap_cylinder, wrap_sphere};
use crate::error::WrapError;
use crate::path::{Contact, WirePath, WrapSettings};
use crate::surface::{Shot, Surface};

/// One active geodesic evaluated in the world frame.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct Geo {
    pub(crate) p0: Vector3<f64>,
    pub(crate) t0: Vector3<f64>,
    pub(crate) n0: Vector3<f64>,
    pub(crate) b0: Vector3<f64>,
    pub(crate) s0: Matrix3<f64>,
    pub(crate) p1: Vector3<f64>,
    pub(crate) t1: Vector3<f64>,
    pub(crate) n1: Vector3<f64>,
    pub(crate) b1: Vector3<f64>,
    pub(crate) s1: Matrix3<f64>,
    pub(crate) shift: (f64, f64),
    pub(crate) turn: (f64, f64),
    pub(crate) length: f64,
}

/// First-order change of one geodesic's end frames for one natural correction.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct Variation {
    pub(crate) dp0: Vector3<f64>,
    pub(crate) dn0: Vector3<f64>,
    pub(crate) db0: Vector3<f64>,
    pub(crate) dp1: Vector3<f64>,
    pub(crate) dn1: Vector3<f64>,
    pub(crate) db1: Vector3<f64>,
}

/// Reusable buffers of the Newton solver, sized for the widest span.
#[derive(Debug, Clone, Default, PartialEq)]
pub(crate) struct Workspace {
    /// Indices (into the span's contacts) of the active geodesics.
    pub(crate) active: Vec<usize>,
    pub(crate) geo: Vec<Geo>,
    pub(crate) var: Vec<[Variation; 4]>,
    /// Path-error Jacobian, row-major 4m × 4m.
    pub(crate) jac: Vec<f64>,
    pub(crate) err: Vec<f64>,
    pub(crate) step: Vec<f64>,
    /// Contact states before a trial step (line search).
    pub(crate) saved: Vec<Contact>,
    /// Per contact of the whole path (not only the span), its last shot geodesic.
    pub(crate) shots: Vec<ShotCache>,
    /// Index in `shots` of the solved span's first contact.
    pub(crate) span_offset: usize,
}

impl Workspace {
    /// Grows the buffers to hold `widest` geodesics per span and `ncontact` contacts
    /// (allocates only if they are smaller, i.e. after deserialising a `WrapData`).
    pub(crate) fn ensure(&mut self, widest: usize, ncontact: usize) {
        if self.geo.len() < widest || self.shots.len() < ncontact {
            *self = Self::new(widest, ncontact);
        }
    }

    pub(crate) fn new(widest: usize, ncontact: usize) -> Self {
        let n = 4 * widest;
        Self {
            active: Vec::with_capacity(widest),
            geo: vec![Geo::default(); widest],
            var: vec![[Variation::default(); 4]; widest],
            jac: vec![0.0; n * n],
            err: vec![0.0; n],
            step: vec![0.0; n],
            saved: Vec::with_capacity(widest),
            shots: vec![ShotCache::default(); ncontact],
            span_offset: 0,
        }
    }
}

fn integrator_step(surface: &Surface, settings: &WrapSettings) -> f64 {
    settings.integrator_step * surface.length_scale()
}

/// Shoots the contact's geodesic and expresses it in the world frame.
#[cfg(test)]
pub(crate) fn evaluate(surface: &Surface, pose: &SE3, c: &Contact, step: f64) -> Geo {
    let shot = surface.shoot(&c.local_start, &c.local_tangent, c.arc_length, step);
    to_world(surface, pose, c, &shot)
}

/// [`evaluate`] through the contact's [`ShotCache`].
fn evaluate_cached(
    surface: &Surface,
    pose: &SE3,
    c: &Contact,
    step: f64,
    cache: &mut ShotCache,
) -> Geo {
    let shot = cache.shoot(surface, c, step);
    to_world(surface, pose, c, &shot)
}

/// The geodesic `shot` from the contact's start state, in the world frame.
fn to_world(surface: &Surface, pose: &SE3, c: &Contact, shot: &Shot) -> Geo {
    let r = pose.rotation.matrix();
    let (n0l, s0l) = surface.normal_and_shape(&c.local_start);
    let (n1l, s1l) = surface.normal_and_shape(&shot.point);
    let (t0, n0) = (r * c.local_tangent, r * n0l);
    let (t1, n1) = (r * shot.tangent, r * n1l);
    Geo {
        p0: pose.act(&c.local_start),
        t0,
        n0,
        b0: t0.cross(&n0),
        s0: r * s0l * r.transpose(),
        p1: pose.act(&shot.point),
        t1,
        n1,
        b1: t1.cross(&n1),
        s1: r * s1l * r.transpose(),
        shift: shot.shift,
        turn: shot.turn,
        length: c.arc_length,
    }
}

/// The inputs of one shot: surface, start point and tangent (obstacle frame), length and
/// integrator step.
#[derive(Debug, Clone, Copy, PartialEq)]
struct ShotKey {
    surface: Surface,
    start: Vector3<f64>,
    tangent: Vector3<f64>,
    length: f64,
    step: f64,
}

impl ShotKey {
    fn new(surface: &Surface, c: &Contact, step: f64) -> Self {
        Self {
            surface: *surface,
            start: c.local_start,
            tangent: c.local_tangent,
            length: c.arc_length,
            step,
        }
    }
}

/// The last geodesic shot for one contact (obstacle frame) with the inputs that made it. A
/// warm solve starts from the previous solve's final state, which the cache holds, so its
/// first path-error evaluation needs no integration (on the ellipsoid and torus, where a
/// shot is the bulk of the cost); the obstacle pose is applied afterwards, so a moving
/// obstacle still hits. Exact-equality keys: a hit returns what the last integration (or
/// the first-order update of [`linear_final_step`], flagged) gave for the same inputs.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct ShotCache {
    key: Option<ShotKey>,
    shot: Option<Shot>,
    /// True if `shot` was integrated, false if it is a first-order update of one.
    integrated: bool,
}

impl ShotCache {
    /// The cached geodesic if it was made for this surface, contact state and step.
    fn current(&self, surface: &Surface, c: &Contact, step: f64) -> Option<Shot> {
        if self.key == Some(ShotKey::new(surface, c, step)) {
            self.shot
        } else {
            None
        }
    }

    /// Remembers `shot` as the geodesic of this surface, contact state and step.
    fn store(&mut self, surface: &Surface, c: &Contact, step: f64, shot: Shot, integrated: bool) {
        self.key = Some(ShotKey::new(surface, c, step));
        self.shot = Some(shot);
        self.integrated = integrated;
    }

    /// The contact's geodesic: the cached one if the surface, start state, length and
    /// integrator step are unchanged, else shot and remembered.
    fn shoot(&mut self, surface: &Surface, c: &Contact, step: f64) -> Shot {
        if let Some(shot) = self.current(surface, c, step) {
            return shot;
        }
        let shot = surface.shoot(&c.local_start, &c.local_tangent, c.arc_length, step);
        self.store(surface, c, step, shot, true);
        shot
    }
}

/// The four natural variations (tangential shift, binormal shift, tangent rotation, length)
/// of a geodesic's end frames.
pub(crate) fn variations(g: &Geo) -> [Variation; 4] {
    let end = |dp1: Vector3<f64>, da: f64| {
        // normal follows the shape operator; tangent turns by the Jacobi field slope and
        // tilts to stay tangent
        let dn1 = g.s1 * dp1;
        let dt1 = g.b1 * da - g.n1 * g.t1.dot(&dn1);
        (dp1, dn1, dt1.cross(&g.n1) + g.t1.cross(&dn1))
    };
    let start = |dp0: Vector3<f64>, dtheta: f64| {
        let dn0 = g.s0 * dp0;
        let dt0 = g.b0 * dtheta - g.n0 * g.t0.dot(&dn0);
        (dp0, dn0, dt0.cross(&g.n0) + g.t0.cross(&dn0))
    };
    let mk = |s: (Vector3<f64>, Vector3<f64>, Vector3<f64>),
              e: (Vector3<f64>, Vector3<f64>, Vector3<f64>)| Variation {
        dp0: s.0,
        dn0: s.1,
        db0: s.2,
        dp1: e.0,
        dn1: e.1,
        db1: e.2,
    };
    [
        mk(start(g.t0, 0.0), end(g.t1, 0.0)),
        mk(start(g.b0, 0.0), end(g.b1 * g.shift.0, g.shift.1)),
        mk(start(Vector3::zeros(), 1.0), end(g.b1 * g.turn.0, g.turn.1)),
        mk(start(Vector3::zeros(), 0.0), end(g.t1, 0.0)),
    ]
}

/// Unit vector and length of `d`, with `fallback` for a zero vector.
fn unit(d: &Vector3<f64>, fallback: &Vector3<f64>) -> (Vector3<f64>, f64) {
    let n = d.norm();
    if n > 1e-300 {
        (d / n, n)
    } else {
        (*fallback, 0.0)
    }
}

/// Path error (4 per active geodesic) and, if `jac`, its Jacobian, for the active geodesics
/// in `ws.geo[..m]` between the span ends `a`, `b`. Returns the largest |error|.
pub(crate) fn path_error(
    ws: &mut Workspace,
    m: usize,
    a: &Vector3<f64>,
    b: &Vector3<f64>,
    jac: bool,
) -> f64 {
    let n = 4 * m;
    if jac {
        for k in 0..m {
            ws.var[k] = variations(&ws.geo[k]);
        }
        ws.jac[..n * n].iter_mut().for_each(|x| *x = 0.0);
    }
    let mut worst: f64 = 0.0;
    for k in 0..m {
        let g = ws.geo[k];
        // incoming segment X → p0
        let x = if k == 0 { *a } else { ws.geo[k - 1].p1 };
        let (e, dl) = unit(&(g.p0 - x), &g.t0);
        ws.err[4 * k] = e.dot(&g.n0);
        ws.err[4 * k + 1] = e.dot(&g.b0);
        // outgoing segment p1 → Y
        let y = if k + 1 == m { *b } else { ws.geo[k + 1].p0 };
        let (f, dr) = unit(&(y - g.p1), &g.t1);
        ws.err[4 * k + 2] = f.dot(&g.n1);
        ws.err[4 * k + 3] = f.dot(&g.b1);
        for i in 0..4 {
            worst = worst.max(ws.err[4 * k + i].abs());
        }
        if !jac {
            continue;
        }
        // δe = (I − eeᵀ)(δp0 − δX)/|d|
        let de = |v: &Vector3<f64>, e: &Vector3<f64>, len: f64| {
            if len > 0.0 {
                (v - e * e.dot(v)) / len
            } else {
                Vector3::zeros()
            }
        };
        for c in 0..4 {
            let v = ws.var[k][c];
            let col = 4 * k + c;
            let d0 = de(&v.dp0, &e, dl);
            ws.jac[(4 * k) * n + col] = d0.dot(&g.n0) + e.dot(&v.dn0);
            ws.jac[(4 * k + 1) * n + col] = d0.dot(&g.b0) + e.dot(&v.db0);
            let d1 = -de(&v.dp1, &f, dr);
            ws.jac[(4 * k + 2) * n + col] = d1.dot(&g.n1) + f.dot(&v.dn1);
            ws.jac[(4 * k + 3) * n + col] = d1.dot(&g.b1) + f.dot(&v.db1);
            if k > 0 {
                // previous geodesic's end moves X
                let vp = ws.var[k - 1][c];
                let col = 4 * (k - 1) + c;
                let d0 = -de(&vp.dp1, &e, dl);
                ws.jac[(4 * k) * n + col] = d0.dot(&g.n0);
                ws.jac[(4 * k + 1) * n + col] = d0.dot(&g.b0);
            }
            if k + 1 < m {
                // next geodesic's start moves Y
                let vn = ws.var[k + 1][c];
                let col = 4 * (k + 1) + c;
                let d1 = de(&vn.dp0, &f, dr);
                ws.jac[(4 * k + 2) * n + col] = d1.dot(&g.n1);
                ws.jac[(4 * k + 3) * n + col] = d1.dot(&g.b1);
            }
        }
    }
    worst
}

/// Solves J x = rhs in place (x overwrites rhs) by Gaussian elimination with partial
/// pivoting on the row-major n × n matrix `j` (destroyed). Returns false if singular.
fn gauss_solve(j: &mut [f64], rhs: &mut [f64], n: usize) -> bool {
    let scale = j[..n * n]
        .iter()
        .fold(0.0f64, |m, x| m.max(x.abs()))
        .max(1e-300);
    for col in 0..n {
        let mut piv = col;
        for r in col + 1..n {
            if j[r * n + col].abs() > j[piv * n + col].abs() {
                piv = r;
            }
        }
        if j[piv * n + col].abs() <= 1e-13 * scale {
            return false;
        }
        if piv != col {
            for c in 0..n {
                j.swap(piv * n + c, col * n + c);
            }
            rhs.swap(piv, col);
        }
        let d = j[col * n + col];
        for r in col + 1..n {
            let f = j[r * n + col] / d;
            if f != 0.0 {
                for c in col..n {
                    j[r * n + c] -= f * j[col * n + c];
                }
                rhs[r] -= f * rhs[col];
            }
        }
    }
    for col in (0..n).rev() {
        let mut s = rhs[col];
        for c in col + 1..n {
            s -= j[col * n + c] * rhs[c];
        }
        rhs[col] = s / j[col * n + col];
    }
    true
}

/// Applies the natural correction (α, β, θ, λ) to a contact's obstacle-frame state.
pub(crate) fn apply_correction(surface: &Surface, c: &mut Contact, q: &[f64]) {
    let (alpha, beta, theta, lambda) = (q[0], q[1], q[2], q[3]);
    let p0 = c.local_start;
    let t0 = c.local_tangent;
    let n0 = surface.normal(&p0);
    let b0 = t0.cross(&n0);
    let p = surface.project(&(p0 + t0 * alpha + b0 * beta));
    let t = t0 * theta.cos() + b0 * theta.sin();
    let n = surface.normal(&p);
    c.local_start = p;
    c.local_tangent = (t - n * n.dot(&t)).normalize();
    c.arc_length += lambda;
}

/// The unit tangent at surface point `p` closest to the direction `d` (obstacle frame).
fn tangent_along(surface: &Surface, p: &Vector3<f64>, d: &Vector3<f64>) -> Vector3<f64> {
    let n = surface.normal(p);
    let t = d - n * n.dot(d);
    if t.norm() <= 1e-12 * d.norm().max(1e-300) {
        // direction along the normal: any tangent
        n.cross(&if n.x.abs() < 0.9 {
            Vector3::x()
        } else {
            Vector3::y()
        })
        .normalize()
    } else {
        t.normalize()
    }
}

/// A cold-start geodesic (start, tangent, length) between the neighbours `xl`, `yl`
/// (obstacle frame) from the closed form on the sphere and cylinder. `None` on the other
/// surfaces or if the closed form does not wrap.
fn closed_form_guess(
    surface: &Surface,
    xl: &Vector3<f64>,
    yl: &Vector3<f64>,
    side: Option<&Vector3<f64>>,
) -> Option<(Vector3<f64>, Vector3<f64>, f64)> {
    let w = match *surface {
        Surface::Sphere { radius } => wrap_sphere(xl, yl, radius, side),
        Surface::Cylinder { radius } | Surface::CappedCylinder { radius, .. } => {
            wrap_cylinder(xl, yl, radius, side)
        }
        Surface::Capsule {
            radius,
            half_height,
        } => match wrap_capsule(xl, yl, radius, half_height, side) {
            Some(w) => w,
            None => {
                // the wrap crosses a seam: start from the cylinder's, its start moved onto
                // the capsule
                let w = wrap_cylinder(xl, yl, radius, side);
                if !w.wrapped {
                    return None;
                }
                let p = surface.project(&w.contact_start);
                let t = tangent_along(surface, &p, &w.direction_start);
                return Some((p, t, w.arc_length));
            }
        },
        // the ellipsoid and torus start from the hint or the tracking point (a scaled-sphere
        // guess on the ellipsoid led to other stationary paths than Simbody's)
        Surface::Ellipsoid { .. } | Surface::Torus { .. } => return None,
    };
    w.wrapped
        .then_some((w.contact_start, w.direction_start, w.arc_length))
}

/// Starts a zero-length geodesic where the segment x → y (world) comes closest to the
/// obstacle (shifted toward the side hint), if the segment enters it. Returns true if
/// activated.
fn touchdown(
    path: &WirePath,
    c: &mut Contact,
    pose: &SE3,
    x: &Vector3<f64>,
    y: &Vector3<f64>,
) -> bool {
    let ob = &path.obstacles[c.obstacle];
    let inv = pose.inverse();
    let (xl, yl) = (inv.act(x), inv.act(y));
    let Some(closest) = ob.surface.segment_entry(&xl, &yl) else {
        return false;
    };
    if let Some((p, t, l)) = closed_form_guess(&ob.surface, &xl, &yl, ob.side.as_ref()) {
        c.local_start = p;
        c.local_tangent = t;
        c.arc_length = l;
        c.active = true;
        return true;
    }
    let d = yl - xl;
    let mut guess = closest;
    if let Some(side) = ob.side {
        let sn = side.norm();
        if sn > 0.0 {
            guess += side * (ob.surface.step_scale() / sn);
        }
    }
    c.local_start = ob.surface.project(&guess);
    c.local_tangent = tangent_along(&ob.surface, &c.local_start, &d);
    c.arc_length = 0.0;
    c.active = true;
    true
}

/// On a capped cylinder, [`WrapError::OffLateralSurface`] if the contact coordinate `z`
/// (obstacle frame) lies beyond a cap (by more than 1e-9 of the radius: a contact on the
/// edge itself is fine); a helix's z is monotonic, so its two ends decide.
pub(crate) fn check_lateral(ob: &crate::path::Obstacle, z: f64) -> Result<(), WrapError> {
    if let Surface::CappedCylinder {
        radius,
        half_height,
    } = ob.surface
        && z.abs() > half_height + 1e-9 * radius
    {
        return Err(WrapError::OffLateralSurface {
            obstacle: ob.name.clone(),
            z,
            half_height,
        });
    }
    Ok(())
}

/// Evaluates the span's active geodesics into `ws.geo` (through the shot caches).
fn evaluate_active(
    path: &WirePath,
    contacts: &[Contact],
    poses: &[SE3],
    settings: &WrapSettings,
    ws: &mut Workspace,
) {
    for k in 0..ws.active.len() {
        let ci = ws.active[k];
        let c = &contacts[ci];
        let s = &path.obstacles[c.obstacle].surface;
        let cache = &mut ws.shots[ws.span_offset + ci];
        ws.geo[k] = evaluate_cached(
            s,
            &poses[c.obstacle],
            c,
            integrator_step(s, settings),
            cache,
        );
    }
}

/// A Newton step whose largest correction q (rad; lengths over the obstacle's step scale)
/// has q² below `LINEAR_STEP` × tolerance is applied to the geodesics to first order (see
/// [`linear_final_step`]): the neglected second-order change of the path error, about q²
/// times the (order-one) second derivatives of the geodesic end, is then a small fraction of
/// the tolerance.
const LINEAR_STEP: f64 = 1e-4;

/// Applies the Newton step in `ws.step` with the geodesic ends moved to first order instead
/// of integrated anew: each contact's start state exactly ([`apply_correction`]), its end
/// point and tangent by the natural variations of the current shot (`ws.var`, the Jacobi
/// fields of the Jacobian just solved; the Jacobi fields themselves are kept), only from
/// integrated shots. This is the last Newton step of a warm solve, so it saves one
/// integration per solve. Returns the path
/// error, recomputed from the moved geometry, if within the tolerance (the first-order shots
/// are then cached as the contacts' geodesics); otherwise restores the contacts and clears
/// their caches for the line search and returns `None`.
fn linear_final_step(
    path: &WirePath,
    contacts: &mut [Contact],
    a: &Vector3<f64>,
    b: &Vector3<f64>,
    poses: &[SE3],
    settings: &WrapSettings,
    ws: &mut Workspace,
) -> Option<f64> {
    let m = ws.active.len();
    let slot = |ws: &Workspace, k: usize| ws.span_offset + ws.active[k];
    // every current geodesic must be the cached shot the variations were taken of, and an
    // integrated one (first-order updates do not chain, so their error stays one q²)
    for k in 0..m {
        let c = &contacts[ws.active[k]];
        let s = &path.obstacles[c.obstacle].surface;
        let cache = &ws.shots[slot(ws, k)];
        cache.current(s, c, integrator_step(s, settings))?;
        if !cache.integrated {
            return None;
        }
    }
    for k in 0..m {
        let ci = ws.active[k];
        let o = contacts[ci].obstacle;
        let surface = &path.obstacles[o].surface;
        let step = integrator_step(surface, settings);
        let old = ws.shots[slot(ws, k)].current(surface, &contacts[ci], step)?;
        let g = ws.geo[k];
        let q = [
            ws.step[4 * k],
            ws.step[4 * k + 1],
            ws.step[4 * k + 2],
            ws.step[4 * k + 3],
        ];
        // world-frame first-order motion of the end point and tangent (t = n × b)
        let (mut dp1, mut dt1) = (Vector3::zeros(), Vector3::zeros());
        for (v, qc) in ws.var[k].iter().zip(q) {
            dp1 += v.dp1 * qc;
            dt1 += (v.dn1.cross(&g.b1) + g.n1.cross(&v.db1)) * qc;
        }
        apply_correction(surface, &mut contacts[ci], &q);
        let rt = poses[o].rotation.matrix().transpose();
        let point = surface.project(&(old.point + rt * dp1));
        let n = surface.normal(&point);
        let t = old.tangent + rt * dt1;
        let shot = Shot {
            point,
            tangent: (t - n * n.dot(&t)).normalize(),
            ..old
        };
        let s = slot(ws, k);
        ws.shots[s].store(surface, &contacts[ci], step, shot, false);
        ws.geo[k] = to_world(surface, &poses[o], &contacts[ci], &shot);
    }
    let residual = path_error(ws, m, a, b, false);
    if residual <= settings.tolerance {
        return Some(residual);
    }
    for k in 0..m {
        let s = slot(ws, k);
        contacts[ws.active[k]] = ws.saved[k];
        ws.shots[s] = ShotCache::default();
    }
    None
}

/// Newton iterations on the active geodesics of one span. Returns (iterations, residual).
fn newton(
    path: &WirePath,
    contacts: &mut [Contact],
    a: &Vector3<f64>,
    b: &Vector3<f64>,
    poses: &[SE3],
    settings: &WrapSettings,
    ws: &mut Workspace,
) -> Result<(usize, f64), WrapError> {
    let m = ws.active.len();
    let n = 4 * m;
    let mut residual = f64::INFINITY;
    // the line search leaves ws.geo evaluated at the accepted state
    let mut fresh = false;
    for it in 0..=settings.max_iterations {
        if !fresh {
            evaluate_active(path, contacts, poses, settings, ws);
        }
        fresh = false;
        residual = path_error(ws, m, a, b, true);
        if !residual.is_finite() {
            break;
        }
        if residual <= settings.tolerance {
            return Ok((it, residual));
        }
        if it == settings.max_iterations {
            break;
        }
        for i in 0..n {
            ws.step[i] = -ws.err[i];
        }
        if !gauss_solve(&mut ws.jac, &mut ws.step, n) {
            // singular: regularised retry (Levenberg)
            path_error(ws, m, a, b, true);
            for i in 0..n {
                ws.jac[i * n + i] += 1e-8;
                ws.step[i] = -ws.err[i];
            }
            if !gauss_solve(&mut ws.jac, &mut ws.step, n) {
                break;
            }
        }
        // cap the step at max_step_angle (lengths scaled by each obstacle's length scale)
        let mut factor: f64 = 1.0;
        // the largest correction in the same units (rad)
        let mut size: f64 = 0.0;
        for k in 0..m {
            let scale = path.obstacles[contacts[ws.active[k]].obstacle]
                .surface
                .step_scale();
            let cap = settings.max_step_angle;
            let q = &ws.step[4 * k..4 * k + 4];
            for (i, &qi) in q.iter().enumerate() {
                let (lim, angle) = if i == 2 {
                    (cap, qi.abs())
                } else {
                    (cap * scale, qi.abs() / scale)
                };
                size = size.max(angle);
                if qi.abs() > lim {
                    factor = factor.min(lim / qi.abs());
                }
            }
        }
        ws.saved.clear();
        for k in 0..m {
            ws.saved.push(contacts[ws.active[k]]);
        }
        if size * size <= LINEAR_STEP * settings.tolerance
            && let Some(r) = linear_final_step(path, contacts, a, b, poses, settings, ws)
        {
            return Ok((it + 1, r));
        }
        // backtracking line search on the path-error norm
        let norm0: f64 = ws.err[..n].iter().map(|e| e * e).sum();
        for _ in 0..8 {
            for k in 0..m {
                let ci = ws.active[k];
                contacts[ci] = ws.saved[k];
                let o = contacts[ci].obstacle;
                let mut q = [0.0; 4];
                for (qi, si) in q.iter_mut().zip(&ws.step[4 * k..4 * k + 4]) {
                    *qi = si * factor;
                }
                apply_correction(&path.obstacles[o].surface, &mut contacts[ci], &q);
            }
            evaluate_active(path, contacts, poses, settings, ws);
            path_error(ws, m, a, b, false);
            let norm: f64 = ws.err[..n].iter().map(|e| e * e).sum();
            if norm < norm0 {
                fresh = true;
                break;
            }
            factor *= 0.5;
        }
    }
    // worst obstacle for the error message
    let mut worst = (0usize, 0.0f64);
    for k in 0..m {
        for i in 0..4 {
            let e = ws.err[4 * k + i].abs();
            // NaN errors count as the worst
            if e.is_nan() || e > worst.1 {
                worst = (k, e);
            }
        }
    }
    let o = contacts[ws.active[worst.0]].obstacle;
    Err(WrapError::NoConvergence {
        obstacle: path.obstacles[o].name.clone(),
        iterations: settings.max_iterations,
        residual: if residual.is_finite() {
            worst.1
        } else {
            f64::INFINITY
        },
    })
}

/// Solves one span: touchdown of obstacles the straight parts enter, Newton, lift-off of
/// geodesics whose length turned negative, repeated until the contact set is stable.
pub(crate) fn solve_span(
    path: &WirePath,
    contacts: &mut [Contact],
    a: &Vector3<f64>,
    b: &Vector3<f64>,
    poses: &[SE3],
    settings: &WrapSettings,
    ws: &mut Workspace,
) -> Result<(usize, f64), WrapError> {
    let mut iterations = 0;
    let mut residual = 0.0;
    let mut need_solve = true;
    for pass in 0..8 {
        let mut changed = false;
        if pass == 0 {
            // cold obstacles (never solved since the last reset: zero tangent) with a contact
            // hint start in contact there (as in Simbody), with the tangent from the previous
            // to the next initial path point; a lifted-off obstacle waits for touchdown
            for c in contacts.iter_mut() {
                let cold = !c.active && c.local_tangent == Vector3::zeros();
                if let (true, Some(h)) = (cold, path.obstacles[c.obstacle].contact_hint) {
                    c.local_start = path.obstacles[c.obstacle].surface.project(&h);
                    c.local_tangent = Vector3::zeros();
                    c.arc_length = 0.0;
                    c.active = true;
                    changed = true;
                }
            }
            for i in 0..contacts.len() {
                if !contacts[i].active || contacts[i].local_tangent != Vector3::zeros() {
                    continue;
                }
                let x = contacts[..i]
                    .iter()
                    .rev()
                    .find(|c| c.active)
                    .map(|c| poses[c.obstacle].act(&c.local_start))
                    .unwrap_or(*a);
                let y = contacts[i + 1..]
                    .iter()
                    .find(|c| c.active)
                    .map(|c| poses[c.obstacle].act(&c.local_start))
                    .unwrap_or(*b);
                let c = &mut contacts[i];
                let ob = &path.obstacles[c.obstacle];
                let inv = poses[c.obstacle].inverse();
                let (xl, yl) = (inv.act(&x), inv.act(&y));
                // the hint chooses the side of the closed-form guess where there is one
                let side = ob.side.or(ob.contact_hint);
                if let Some((p, t, l)) = closed_form_guess(&ob.surface, &xl, &yl, side.as_ref()) {
                    c.local_start = p;
                    c.local_tangent = t;
                    c.arc_length = l;
                } else {
                    c.local_tangent = tangent_along(&ob.surface, &c.local_start, &(yl - xl));
                }
            }
        }
        // touchdown: an inactive obstacle whose straight part enters it becomes active
        for i in 0..contacts.len() {
            if contacts[i].active {
                continue;
            }
            let x = match contacts[..i].iter().rposition(|c| c.active) {
                Some(j) => {
                    let c = &contacts[j];
                    let s = &path.obstacles[c.obstacle].surface;
                    let cache = &mut ws.shots[ws.span_offset + j];
                    let step = integrator_step(s, settings);
                    evaluate_cached(s, &poses[c.obstacle], c, step, cache).p1
                }
                None => *a,
            };
            let y = contacts[i + 1..]
                .iter()
                .find(|c| c.active)
                .map(|c| poses[c.obstacle].act(&c.local_start))
                .unwrap_or(*b);
            let o = contacts[i].obstacle;
            changed |= touchdown(path, &mut contacts[i], &poses[o], &x, &y);
        }
        if !changed && !need_solve {
            break;
        }
        ws.active.clear();
        for (i, c) in contacts.iter().enumerate() {
            if c.active {
                ws.active.push(i);
            }
        }
        if ws.active.is_empty() {
            need_solve = false;
            break;
        }
        let (it, res) = newton(path, contacts, a, b, poses, settings, ws)?;
        iterations += it;
        residual = res;
        // lift-off: a geodesic of negative length means the straight line clears it
        need_solve = false;
        for &i in &ws.active {
            if contacts[i].arc_length < 0.0 {
                contacts[i].active = false;
                need_solve = true;
            }
        }
        if !need_solve {
            // world-frame outputs of the converged geodesics
            for k in 0..ws.active.len() {
                let g = ws.geo[k];
                let c = &mut contacts[ws.active[k]];
                let ob = &path.obstacles[c.obstacle];
                let end = poses[c.obstacle].inverse().act(&g.p1);
                check_lateral(ob, c.local_start.z)?;
                check_lateral(ob, end.z)?;
                c.start = g.p0;
                c.end = g.p1;
                c.start_tangent = g.t0;
                c.end_tangent = g.t1;
            }
        }
    }
    if need_solve {
        // the contact set kept changing (touchdown/lift-off cycle)
        let o = contacts[0].obstacle;
        return Err(WrapError::NoConvergence {
            obstacle: path.obstacles[o].name.clone(),
            iterations,
            residual: f64::INFINITY,
        });
    }
    Ok((iterations, residual))
}
