//! The assembled system `M(q) q̈ + C_qᵀ λ = Q(q, q̇, t)`, `C(q, t) = 0`: a validated [`Model`]
//! built from a [`ModelDescription`], and a reusable [`Data`] workspace.

use nalgebra::{DMatrix, DVector, Vector2};
use serde::{Deserialize, Serialize};

use crate::error::{FlexError, positive};
use crate::flexible::{FlexibleModel, rotation, tilde};
use crate::model::{Body, ConstraintKind, ForceKind, Marker, ModelDescription, Point};

#[derive(Debug, Clone)]
enum BodyKind {
    Rigid { mass: f64, inertia: f64 },
    Flexible(Box<FlexibleModel>),
}

#[derive(Debug, Clone)]
struct BodyModel {
    offset: usize,
    ndof: usize,
    kind: BodyKind,
}

/// A validated planar multibody model, ready for evaluation and integration.
#[derive(Debug, Clone)]
pub struct Model {
    /// The description it was built from.
    pub description: ModelDescription,
    bodies: Vec<BodyModel>,
    /// Number of generalised coordinates.
    pub nq: usize,
    /// Number of constraint equations.
    pub nc: usize,
    /// First equation row of each constraint.
    constraint_row: Vec<usize>,
    max_work: usize,
}

/// Energy split of a state (J).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Energy {
    /// Kinetic energy ½ q̇ᵀ M q̇.
    pub kinetic: f64,
    /// Gravitational potential energy.
    pub gravity: f64,
    /// Strain energy of the flexible bodies.
    pub strain: f64,
    /// Energy stored in springs, flexible joints and tyres.
    pub springs: f64,
}

impl Energy {
    /// Total mechanical energy.
    pub fn total(&self) -> f64 {
        self.kinetic + self.gravity + self.strain + self.springs
    }
}

/// Reusable workspace (sized once from the model).
#[derive(Debug, Clone)]
pub struct Data {
    /// Mass matrix M(q), nq × nq.
    pub mass_matrix: DMatrix<f64>,
    /// Applied + quadratic-velocity forces Q(q, q̇, t), length nq.
    pub forces: DVector<f64>,
    /// Constraint residual C(q, t), length nc.
    pub constraints: DVector<f64>,
    /// Constraint Jacobian C_q, nc × nq.
    pub jacobian: DMatrix<f64>,
    /// Partial time derivative C_t, length nc.
    pub constraints_t: DVector<f64>,
    /// Second partial time derivative C_tt, length nc (the drivers' −f″(t)).
    pub constraints_tt: DVector<f64>,
    pub(crate) work: Vec<f64>,
}

impl Data {
    /// Workspace for `model`.
    pub fn new(model: &Model) -> Self {
        let mut data = Self::sized(model.nq, model.nc);
        data.work = vec![0.0; model.max_work];
        data
    }

    /// Workspace for a system with `nq` coordinates and `nc` constraint equations (no
    /// scratch space; [`MechanicalSystem::workspace`] of systems other than [`Model`]).
    pub fn sized(nq: usize, nc: usize) -> Self {
        Self {
            mass_matrix: DMatrix::zeros(nq, nq),
            forces: DVector::zeros(nq),
            constraints: DVector::zeros(nc),
            jacobian: DMatrix::zeros(nc, nq),
            constraints_t: DVector::zeros(nc),
            constraints_tt: DVector::zeros(nc),
            work: Vec::new(),
        }
    }
}

/// A constrained mechanical system `M(q) q̈ + C_qᵀλ = Q(q, q̇, t)`, `C(q, t) = 0` in any
/// coordinates: everything the [`Bdf`](crate::bdf::Bdf) integrator, the consistent
/// accelerations and the output monitors evaluate. [`Model`] (absolute coordinates built from
/// bodies, joints and forces) is one; a published benchmark in its own coordinates, such as
/// the test set's modal slider-crank
/// [`ModalSliderCrank`](crate::benchmarks::crank::ModalSliderCrank), is another, so it runs
/// through the same integrator instead of a separate solver.
pub trait MechanicalSystem {
    /// Number of generalised coordinates nq.
    fn coordinate_count(&self) -> usize;
    /// Number of constraint equations nc.
    fn constraint_count(&self) -> usize;
    /// A workspace sized for this system.
    fn workspace(&self) -> Data {
        Data::sized(self.coordinate_count(), self.constraint_count())
    }
    /// Fills `data.mass_matrix` with M(q).
    fn mass_matrix(&self, q: &[f64], data: &mut Data);
    /// Fills `data.forces` with Q(q, q̇, t) (applied, elastic and quadratic-velocity forces).
    fn generalized_forces(&self, q: &[f64], v: &[f64], t: f64, data: &mut Data);
    /// Fills `data.constraints` with C(q, t), `data.constraints_t` with ∂C/∂t and
    /// `data.constraints_tt` with ∂²C/∂t² (C_qt must vanish: C_t independent of q).
    fn constraints(&self, q: &[f64], t: f64, data: &mut Data);
    /// Fills `data.jacobian` with C_q(q).
    fn constraint_jacobian(&self, q: &[f64], data: &mut Data);
    /// γ = −(C_q q̇)_q q̇ − C_tt, the right-hand side of the acceleration constraints
    /// C_q q̈ = γ (used for consistent accelerations and multipliers, not by the BDF).
    ///
    /// Default: the convective part from central differences of C_q q̇ along q̇ (at fixed
    /// t), C_tt analytic. Keeping the time derivative analytic matters where a prescribed
    /// function's jerk jumps (the start and end of a table), which a difference in t would
    /// smear. The difference loses ~ε‖C_q q̇‖/δ to round-off (δ ≈ 10⁻⁶/‖q̇‖∞): systems with
    /// small accelerations among large velocities override it with the analytic γ.
    fn constraint_gamma(
        &self,
        q: &DVector<f64>,
        v: &DVector<f64>,
        t: f64,
        data: &mut Data,
    ) -> DVector<f64> {
        let eps = 1e-6 / (1.0 + v.amax());
        let mut cdot = |s: f64| {
            let qs = q + v * s;
            self.constraint_jacobian(qs.as_slice(), data);
            &data.jacobian * v
        };
        let convective = (cdot(eps) - cdot(-eps)) / (2.0 * eps);
        self.constraints(q.as_slice(), t, data);
        -convective - &data.constraints_tt
    }
    /// Energy of a state (monitor only). May use `data.mass_matrix` as scratch.
    fn energy(&self, q: &[f64], v: &[f64], data: &mut Data) -> Energy;
    /// Name of what owns coordinate `index` (a body), for error messages.
    fn coordinate_owner(&self, index: usize) -> String;
    /// Name of the constraint that owns equation `row`, and the equation within it, for
    /// error messages. Default: ("equation {row}", 0).
    fn constraint_label(&self, row: usize) -> (String, usize) {
        (format!("equation {row}"), 0)
    }
}

impl MechanicalSystem for Model {
    fn coordinate_count(&self) -> usize {
        self.nq
    }
    fn constraint_count(&self) -> usize {
        self.nc
    }
    fn workspace(&self) -> Data {
        Data::new(self)
    }
    fn mass_matrix(&self, q: &[f64], data: &mut Data) {
        Model::mass_matrix(self, q, data)
    }
    fn generalized_forces(&self, q: &[f64], v: &[f64], t: f64, data: &mut Data) {
        Model::generalized_forces(self, q, v, t, data)
    }
    fn constraints(&self, q: &[f64], t: f64, data: &mut Data) {
        Model::constraints(self, q, t, data)
    }
    fn constraint_jacobian(&self, q: &[f64], data: &mut Data) {
        Model::constraint_jacobian(self, q, data)
    }
    fn energy(&self, q: &[f64], v: &[f64], data: &mut Data) -> Energy {
        Model::energy(self, q, v, data)
    }
    fn coordinate_owner(&self, index: usize) -> String {
        (0..self.nbody())
            .find(|&b| self.body_coordinates(b).contains(&index))
            .map_or_else(|| "?".to_string(), |b| self.body_name(b).to_string())
    }
    fn constraint_label(&self, row: usize) -> (String, usize) {
        let (name, eq) = self.constraint_of_row(row);
        (name.to_string(), eq)
    }
}

fn equations(kind: &ConstraintKind) -> usize {
    match kind {
        ConstraintKind::Revolute { .. } | ConstraintKind::Prismatic { .. } => 2,
        ConstraintKind::Fixed { .. } => 3,
        _ => 1,
    }
}

impl Model {
    /// Validates `description` and precomputes the flexible bodies' shape integrals.
    ///
    /// # Errors
    /// [`FlexError::NonPhysical`] for non-positive masses, inertias, material or section
    /// constants, negative spring or damper constants; [`FlexError::IndexOutOfRange`] for
    /// markers on missing bodies or nodes.
    pub fn new(description: ModelDescription) -> Result<Self, FlexError> {
        let mut bodies = Vec::with_capacity(description.bodies.len());
        let mut offset = 0;
        let mut max_work = 0;
        for b in &description.bodies {
            let kind = match b {
                Body::Rigid(r) => {
                    positive(&r.name, "mass (kg)", r.mass)?;
                    positive(&r.name, "moment of inertia (kg m^2)", r.inertia)?;
                    BodyKind::Rigid {
                        mass: r.mass,
                        inertia: r.inertia,
                    }
                }
                Body::Flexible(f) => {
                    let fm = FlexibleModel::new(f)?;
                    max_work = max_work.max(2 * fm.basis.nrows());
                    BodyKind::Flexible(Box::new(fm))
                }
            };
            let ndof = match &kind {
                BodyKind::Rigid { .. } => 3,
                BodyKind::Flexible(f) => 3 + f.nf,
            };
            bodies.push(BodyModel { offset, ndof, kind });
            offset += ndof;
        }
        let mut model = Self {
            description,
            bodies,
            nq: offset,
            nc: 0,
            constraint_row: Vec::new(),
            max_work,
        };
        let mut row = 0;
        for c in &model.description.constraints {
            model.constraint_row.push(row);
            row += equations(&c.kind);
            let check = |m: &Marker| model.check_marker(&c.name, m);
            if let ConstraintKind::AngleDriver { function, .. }
            | ConstraintKind::PointDriver { function, .. }
            | ConstraintKind::CoordinateDriver { function, .. } = &c.kind
            {
                function.validate(&c.name)?;
            }
            match &c.kind {
                ConstraintKind::Revolute { a, b }
                | ConstraintKind::Fixed { a, b, .. }
                | ConstraintKind::AngleDriver { a, b, .. } => {
                    check(a)?;
                    check(b)?;
                }
                ConstraintKind::Prismatic { a, b, axis, .. }
                | ConstraintKind::PointOnLine { a, b, axis } => {
                    check(a)?;
                    check(b)?;
                    positive(&c.name, "axis length", Vector2::from(*axis).norm())?;
                }
                ConstraintKind::PointDriver {
                    marker, direction, ..
                } => {
                    check(marker)?;
                    positive(
                        &c.name,
                        "direction length",
                        Vector2::from(*direction).norm(),
                    )?;
                }
                ConstraintKind::CoordinateDriver {
                    body, coordinate, ..
                } => {
                    let b = model.body(&c.name, *body)?;
                    if *coordinate >= b.ndof {
                        return Err(FlexError::IndexOutOfRange {
                            element: c.name.clone(),
                            what: "body coordinate",
                            index: *coordinate,
                            len: b.ndof,
                        });
                    }
                }
            }
        }
        model.nc = row;
        let nonneg = |name: &str, q: &'static str, v: f64| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(FlexError::NonPhysical {
                    element: name.to_string(),
                    quantity: q,
                    value: v,
                })
            }
        };
        for f in &model.description.forces {
            let check = |m: &Marker| model.check_marker(&f.name, m);
            match &f.kind {
                ForceKind::PointLoad { marker, .. } | ForceKind::Torque { marker, .. } => {
                    check(marker)?
                }
                ForceKind::SpringDamper {
                    a,
                    b,
                    stiffness,
                    damping,
                    ..
                }
                | ForceKind::RotationalSpringDamper {
                    a,
                    b,
                    stiffness,
                    damping,
                    ..
                } => {
                    check(a)?;
                    check(b)?;
                    nonneg(&f.name, "stiffness (must be >= 0)", *stiffness)?;
                    nonneg(&f.name, "damping (must be >= 0)", *damping)?;
                }
                ForceKind::TyreContact {
                    wheel,
                    radius,
                    stiffness,
                    damping,
                    road,
                } => {
                    check(wheel)?;
                    positive(&f.name, "tyre radius (m)", *radius)?;
                    positive(&f.name, "tyre stiffness (N/m)", *stiffness)?;
                    nonneg(&f.name, "tyre damping (must be >= 0)", *damping)?;
                    for b in &road.bumps {
                        positive(&f.name, "bump length (m)", b.length)?;
                    }
                }
            }
        }
        Ok(model)
    }

    fn body(&self, element: &str, index: usize) -> Result<&BodyModel, FlexError> {
        self.bodies.get(index).ok_or(FlexError::IndexOutOfRange {
            element: element.to_string(),
            what: "body",
            index,
            len: self.bodies.len(),
        })
    }

    fn check_marker(&self, element: &str, m: &Marker) -> Result<(), FlexError> {
        match (m.body, &m.point) {
            (None, Point::Local(_)) => Ok(()),
            (None, Point::Node(n)) => Err(FlexError::IndexOutOfRange {
                element: element.to_string(),
                what: "ground node",
                index: *n,
                len: 0,
            }),
            (Some(b), p) => {
                let body = self.body(element, b)?;
                match (p, &body.kind) {
                    (Point::Local(_), _) => Ok(()),
                    (Point::Node(n), BodyKind::Flexible(f)) if *n < f.node_x.len() => Ok(()),
                    (Point::Node(n), BodyKind::Flexible(f)) => Err(FlexError::IndexOutOfRange {
                        element: element.to_string(),
                        what: "node",
                        index: *n,
                        len: f.node_x.len(),
                    }),
                    (Point::Node(n), BodyKind::Rigid { .. }) => Err(FlexError::IndexOutOfRange {
                        element: format!(
                            "{element} (rigid body `{}`)",
                            self.description.bodies[b].name()
                        ),
                        what: "node",
                        index: *n,
                        len: 0,
                    }),
                }
            }
        }
    }

    /// Coordinate offset and count of body `index` (panics if out of range).
    pub fn body_coordinates(&self, index: usize) -> std::ops::Range<usize> {
        let b = &self.bodies[index];
        b.offset..b.offset + b.ndof
    }

    /// Index of the constraint named `name` (the first one with that name).
    pub fn constraint_index(&self, name: &str) -> Option<usize> {
        self.description
            .constraints
            .iter()
            .position(|c| c.name == name)
    }

    /// Equation rows (into C and λ) of constraint `index` (panics if out of range).
    pub fn constraint_rows(&self, index: usize) -> std::ops::Range<usize> {
        let r = self.constraint_row[index];
        r..r + equations(&self.description.constraints[index].kind)
    }

    /// Name of the constraint that owns equation `row`, and the equation within it.
    pub fn constraint_of_row(&self, row: usize) -> (&str, usize) {
        let i = self.constraint_row.partition_point(|&r| r <= row) - 1;
        (
            &self.description.constraints[i].name,
            row - self.constraint_row[i],
        )
    }

    /// Initial coordinates and velocities from the description (elastic coordinates zero).
    pub fn initial_state(&self) -> (DVector<f64>, DVector<f64>) {
        let mut q = DVector::zeros(self.nq);
        let mut v = DVector::zeros(self.nq);
        for (b, bm) in self.description.bodies.iter().zip(&self.bodies) {
            let (p, a, vel, w) = match b {
                Body::Rigid(r) => (r.position, r.angle, r.velocity, r.angular_velocity),
                Body::Flexible(f) => (f.position, f.angle, f.velocity, f.angular_velocity),
            };
            let o = bm.offset;
            q[o] = p[0];
            q[o + 1] = p[1];
            q[o + 2] = a;
            v[o] = vel[0];
            v[o + 1] = vel[1];
            v[o + 2] = w;
        }
        (q, v)
    }

    /// Position and angle of a marker at coordinates `q`.
    pub fn marker_pose(&self, q: &[f64], m: &Marker) -> (Vector2<f64>, f64) {
        let Some(bi) = m.body else {
            let Point::Local(p) = m.point else {
                return (Vector2::zeros(), 0.0);
            };
            return (Vector2::from(p), 0.0);
        };
        let b = &self.bodies[bi];
        let qb = &q[b.offset..b.offset + b.ndof];
        let r0 = Vector2::new(qb[0], qb[1]);
        let a = rotation(qb[2]);
        match (&m.point, &b.kind) {
            (Point::Local(p), _) => (r0 + a * Vector2::from(*p), qb[2]),
            (Point::Node(n), BodyKind::Flexible(f)) => {
                let (u, rot) = f.node_deformation(*n, &qb[3..]);
                (r0 + a * (Vector2::new(f.node_x[*n], 0.0) + u), qb[2] + rot)
            }
            (Point::Node(_), BodyKind::Rigid { .. }) => (r0, qb[2]),
        }
    }

    /// Visits the marker Jacobian column by column: `visit(coordinate, ∂r/∂q_i, ∂α/∂q_i)`.
    fn marker_jacobian(
        &self,
        q: &[f64],
        m: &Marker,
        mut visit: impl FnMut(usize, Vector2<f64>, f64),
    ) {
        let Some(bi) = m.body else { return };
        let b = &self.bodies[bi];
        let o = b.offset;
        let qb = &q[o..o + b.ndof];
        let a = rotation(qb[2]);
        let ai = a * tilde();
        visit(o, Vector2::new(1.0, 0.0), 0.0);
        visit(o + 1, Vector2::new(0.0, 1.0), 0.0);
        match (&m.point, &b.kind) {
            (Point::Local(p), _) => visit(o + 2, ai * Vector2::from(*p), 1.0),
            (Point::Node(n), BodyKind::Flexible(f)) => {
                let (u, _) = f.node_deformation(*n, &qb[3..]);
                visit(o + 2, ai * (Vector2::new(f.node_x[*n], 0.0) + u), 1.0);
                for j in 0..f.nf {
                    let s = Vector2::new(f.basis[(3 * n, j)], f.basis[(3 * n + 1, j)]);
                    visit(o + 3 + j, a * s, f.basis[(3 * n + 2, j)]);
                }
            }
            (Point::Node(_), BodyKind::Rigid { .. }) => visit(o + 2, Vector2::zeros(), 1.0),
        }
    }

    /// Velocity and angular velocity of a marker.
    pub fn marker_velocity(&self, q: &[f64], v: &[f64], m: &Marker) -> (Vector2<f64>, f64) {
        let (mut rv, mut w) = (Vector2::zeros(), 0.0);
        self.marker_jacobian(q, m, |i, dr, da| {
            rv += dr * v[i];
            w += da * v[i];
        });
        (rv, w)
    }

    fn add_marker_load(&self, q: &[f64], m: &Marker, f: Vector2<f64>, tau: f64, out: &mut [f64]) {
        self.marker_jacobian(q, m, |i, dr, da| out[i] += dr.dot(&f) + da * tau);
    }

    /// Fills `data.mass_matrix` with M(q).
    pub fn mass_matrix(&self, q: &[f64], data: &mut Data) {
        let m = &mut data.mass_matrix;
        m.fill(0.0);
        for b in &self.bodies {
            let o = b.offset;
            match &b.kind {
                BodyKind::Rigid { mass, inertia } => {
                    m[(o, o)] = *mass;
                    m[(o + 1, o + 1)] = *mass;
                    m[(o + 2, o + 2)] = *inertia;
                }
                BodyKind::Flexible(f) => f.add_mass(&q[o..o + b.ndof], o, m),
            }
        }
    }

    /// Fills `data.forces` with Q(q, q̇, t): gravity, quadratic-velocity, elastic and damping
    /// forces of the bodies, and all force elements.
    pub fn generalized_forces(&self, q: &[f64], v: &[f64], _t: f64, data: &mut Data) {
        let g = Vector2::from(self.description.gravity);
        let out = data.forces.as_mut_slice();
        out.fill(0.0);
        for b in &self.bodies {
            let o = b.offset;
            match &b.kind {
                BodyKind::Rigid { mass, .. } => {
                    out[o] += mass * g.x;
                    out[o + 1] += mass * g.y;
                }
                BodyKind::Flexible(f) => {
                    let r = o..o + b.ndof;
                    f.add_forces(&q[r.clone()], &v[r.clone()], g, &mut out[r], &mut data.work)
                }
            }
        }
        for force in &self.description.forces {
            match &force.kind {
                ForceKind::PointLoad { marker, force } => {
                    self.add_marker_load(q, marker, Vector2::from(*force), 0.0, out)
                }
                ForceKind::Torque { marker, torque } => {
                    self.add_marker_load(q, marker, Vector2::zeros(), *torque, out)
                }
                ForceKind::SpringDamper {
                    a,
                    b,
                    stiffness,
                    damping,
                    free_length,
                } => {
                    let (ra, _) = self.marker_pose(q, a);
                    let (rb, _) = self.marker_pose(q, b);
                    let d = rb - ra;
                    let l = d.norm();
                    if l > 1e-14 {
                        let e = d / l;
                        let (va, _) = self.marker_velocity(q, v, a);
                        let (vb, _) = self.marker_velocity(q, v, b);
                        let tension = stiffness * (l - free_length) + damping * e.dot(&(vb - va));
                        self.add_marker_load(q, a, e * tension, 0.0, out);
                        self.add_marker_load(q, b, -e * tension, 0.0, out);
                    }
                }
                ForceKind::RotationalSpringDamper {
                    a,
                    b,
                    stiffness,
                    damping,
                    angle,
                } => {
                    let (_, aa) = self.marker_pose(q, a);
                    let (_, ab) = self.marker_pose(q, b);
                    let (_, wa) = self.marker_velocity(q, v, a);
                    let (_, wb) = self.marker_velocity(q, v, b);
                    let tau = stiffness * (ab - aa - angle) + damping * (wb - wa);
                    self.add_marker_load(q, a, Vector2::zeros(), tau, out);
                    self.add_marker_load(q, b, Vector2::zeros(), -tau, out);
                }
                ForceKind::TyreContact {
                    wheel,
                    radius,
                    stiffness,
                    damping,
                    road,
                } => {
                    let (r, _) = self.marker_pose(q, wheel);
                    let (h, dh) = road.height(r.x);
                    let pen = radius - (r.y - h);
                    if pen > 0.0 {
                        let (rv, _) = self.marker_velocity(q, v, wheel);
                        let pen_rate = -rv.y + dh * rv.x;
                        let fy = (stiffness * pen + damping * pen_rate).max(0.0);
                        self.add_marker_load(q, wheel, Vector2::new(0.0, fy), 0.0, out);
                    }
                }
            }
        }
    }

    /// Fills `data.constraints` with C(q, t), `data.constraints_t` with ∂C/∂t and
    /// `data.constraints_tt` with ∂²C/∂t² (C_t does not depend on q for any constraint
    /// kind, so C_qt = 0).
    pub fn constraints(&self, q: &[f64], t: f64, data: &mut Data) {
        let c = data.constraints.as_mut_slice();
        let ct = data.constraints_t.as_mut_slice();
        let ctt = data.constraints_tt.as_mut_slice();
        ct.fill(0.0);
        ctt.fill(0.0);
        for (con, &row) in self
            .description
            .constraints
            .iter()
            .zip(&self.constraint_row)
        {
            match &con.kind {
                ConstraintKind::Revolute { a, b } | ConstraintKind::Fixed { a, b, .. } => {
                    let (ra, aa) = self.marker_pose(q, a);
                    let (rb, ab) = self.marker_pose(q, b);
                    c[row] = ra.x - rb.x;
                    c[row + 1] = ra.y - rb.y;
                    if let ConstraintKind::Fixed { angle, .. } = con.kind {
                        c[row + 2] = ab - aa - angle;
                    }
                }
                ConstraintKind::Prismatic { a, b, axis, angle } => {
                    let (ra, aa) = self.marker_pose(q, a);
                    let (rb, ab) = self.marker_pose(q, b);
                    let n = rotation(aa) * tilde() * Vector2::from(*axis).normalize();
                    c[row] = n.dot(&(rb - ra));
                    c[row + 1] = ab - aa - angle;
                }
                ConstraintKind::PointOnLine { a, b, axis } => {
                    let (ra, aa) = self.marker_pose(q, a);
                    let (rb, _) = self.marker_pose(q, b);
                    let n = rotation(aa) * tilde() * Vector2::from(*axis).normalize();
                    c[row] = n.dot(&(rb - ra));
                }
                ConstraintKind::AngleDriver { a, b, function } => {
                    let (_, aa) = self.marker_pose(q, a);
                    let (_, ab) = self.marker_pose(q, b);
                    let (f, df, ddf) = function.eval(t);
                    c[row] = ab - aa - f;
                    ct[row] = -df;
                    ctt[row] = -ddf;
                }
                ConstraintKind::PointDriver {
                    marker,
                    direction,
                    function,
                } => {
                    let (r, _) = self.marker_pose(q, marker);
                    let (f, df, ddf) = function.eval(t);
                    c[row] = Vector2::from(*direction).normalize().dot(&r) - f;
                    ct[row] = -df;
                    ctt[row] = -ddf;
                }
                ConstraintKind::CoordinateDriver {
                    body,
                    coordinate,
                    function,
                } => {
                    let (f, df, ddf) = function.eval(t);
                    c[row] = q[self.bodies[*body].offset + coordinate] - f;
                    ct[row] = -df;
                    ctt[row] = -ddf;
                }
            }
        }
    }

    /// Fills `data.jacobian` with the analytic constraint Jacobian C_q(q).
    pub fn constraint_jacobian(&self, q: &[f64], data: &mut Data) {
        let jac = &mut data.jacobian;
        jac.fill(0.0);
        let ex = Vector2::new(1.0, 0.0);
        let ey = Vector2::new(0.0, 1.0);
        for (con, &row) in self
            .description
            .constraints
            .iter()
            .zip(&self.constraint_row)
        {
            match &con.kind {
                ConstraintKind::Revolute { a, b } | ConstraintKind::Fixed { a, b, .. } => {
                    let fixed = matches!(con.kind, ConstraintKind::Fixed { .. });
                    self.marker_jacobian(q, a, |i, dr, da| {
                        jac[(row, i)] += dr.dot(&ex);
                        jac[(row + 1, i)] += dr.dot(&ey);
                        if fixed {
                            jac[(row + 2, i)] -= da;
                        }
                    });
                    self.marker_jacobian(q, b, |i, dr, da| {
                        jac[(row, i)] -= dr.dot(&ex);
                        jac[(row + 1, i)] -= dr.dot(&ey);
                        if fixed {
                            jac[(row + 2, i)] += da;
                        }
                    });
                }
                ConstraintKind::Prismatic { a, b, axis, .. }
                | ConstraintKind::PointOnLine { a, b, axis } => {
                    let prismatic = matches!(con.kind, ConstraintKind::Prismatic { .. });
                    let (ra, aa) = self.marker_pose(q, a);
                    let (rb, _) = self.marker_pose(q, b);
                    let e = rotation(aa) * Vector2::from(*axis).normalize();
                    let n = tilde() * e;
                    let d = rb - ra;
                    // ∂n/∂α_a = −e
                    let dn = -e.dot(&d);
                    self.marker_jacobian(q, a, |i, dr, da| {
                        jac[(row, i)] += -n.dot(&dr) + dn * da;
                        if prismatic {
                            jac[(row + 1, i)] -= da;
                        }
                    });
                    self.marker_jacobian(q, b, |i, dr, da| {
                        jac[(row, i)] += n.dot(&dr);
                        if prismatic {
                            jac[(row + 1, i)] += da;
                        }
                    });
                }
                ConstraintKind::AngleDriver { a, b, .. } => {
                    self.marker_jacobian(q, a, |i, _, da| jac[(row, i)] -= da);
                    self.marker_jacobian(q, b, |i, _, da| jac[(row, i)] += da);
                }
                ConstraintKind::PointDriver {
                    marker, direction, ..
                } => {
                    let d = Vector2::from(*direction).normalize();
                    self.marker_jacobian(q, marker, |i, dr, _| jac[(row, i)] += d.dot(&dr));
                }
                ConstraintKind::CoordinateDriver {
                    body, coordinate, ..
                } => {
                    jac[(row, self.bodies[*body].offset + coordinate)] = 1.0;
                }
            }
        }
    }

    /// Energy of a state. Uses `data.mass_matrix` as scratch.
    pub fn energy(&self, q: &[f64], v: &[f64], data: &mut Data) -> Energy {
        self.mass_matrix(q, data);
        let vv = DVector::from_column_slice(v);
        let kinetic = 0.5 * vv.dot(&(&data.mass_matrix * &vv));
        let g = Vector2::from(self.description.gravity);
        let (mut gravity, mut strain, mut springs) = (0.0, 0.0, 0.0);
        for b in &self.bodies {
            let o = b.offset;
            let r = Vector2::new(q[o], q[o + 1]);
            match &b.kind {
                BodyKind::Rigid { mass, .. } => gravity -= mass * g.dot(&r),
                BodyKind::Flexible(f) => {
                    let qf = &q[o + 3..o + b.ndof];
                    gravity -= g.dot(&(r * f.mass + rotation(q[o + 2]) * f.first_moment(qf)));
                    strain += f.strain_energy(qf);
                }
            }
        }
        for force in &self.description.forces {
            match &force.kind {
                ForceKind::SpringDamper {
                    a,
                    b,
                    stiffness,
                    free_length,
                    ..
                } => {
                    let l = (self.marker_pose(q, b).0 - self.marker_pose(q, a).0).norm();
                    springs += 0.5 * stiffness * (l - free_length).powi(2);
                }
                ForceKind::RotationalSpringDamper {
                    a,
                    b,
                    stiffness,
                    angle,
                    ..
                } => {
                    let d = self.marker_pose(q, b).1 - self.marker_pose(q, a).1 - angle;
                    springs += 0.5 * stiffness * d * d;
                }
                ForceKind::TyreContact {
                    wheel,
                    radius,
                    stiffness,
                    road,
                    ..
                } => {
                    let (r, _) = self.marker_pose(q, wheel);
                    let pen = radius - (r.y - road.height(r.x).0);
                    if pen > 0.0 {
                        springs += 0.5 * stiffness * pen * pen;
                    }
                }
                ForceKind::PointLoad { marker, force } => {
                    springs -= Vector2::from(*force).dot(&self.marker_pose(q, marker).0);
                }
                ForceKind::Torque { marker, torque } => {
                    springs -= torque * self.marker_pose(q, marker).1
                }
            }
        }
        Energy {
            kinetic,
            gravity,
            strain,
            springs,
        }
    }

    /// Checks that C_q has full row rank at `q`; names the first dependent constraint.
    ///
    /// # Errors
    /// [`FlexError::RedundantConstraints`].
    pub fn check_constraint_rank(&self, q: &[f64], data: &mut Data) -> Result<(), FlexError> {
        check_constraint_rank(self, q, data)
    }

    /// Names of the bodies, in index order.
    pub fn body_name(&self, index: usize) -> &str {
        self.description.bodies[index].name()
    }

    /// Number of bodies.
    pub fn nbody(&self) -> usize {
        self.bodies.len()
    }

    /// Deformation (u_x, u_y, θ) of node `node` of flexible body `body` in its frame.
    pub fn node_deformation(
        &self,
        q: &[f64],
        body: usize,
        node: usize,
    ) -> Option<(Vector2<f64>, f64)> {
        let b = self.bodies.get(body)?;
        match &b.kind {
            BodyKind::Flexible(f) if node < f.node_x.len() => {
                Some(f.node_deformation(node, &q[b.offset + 3..b.offset + b.ndof]))
            }
            _ => None,
        }
    }
}

/// Checks that C_q of `system` has full row rank at `q`; names the first dependent
/// constraint ([`MechanicalSystem::constraint_label`]).
///
/// # Errors
/// [`FlexError::RedundantConstraints`].
pub(crate) fn check_constraint_rank<S: MechanicalSystem + ?Sized>(
    system: &S,
    q: &[f64],
    data: &mut Data,
) -> Result<(), FlexError> {
    let nc = system.constraint_count();
    if nc == 0 {
        return Ok(());
    }
    system.constraint_jacobian(q, data);
    let jac = &data.jacobian;
    let scale = jac.abs().max().max(1e-300);
    let svd = jac.clone().svd(false, false);
    let rank = svd
        .singular_values
        .iter()
        .filter(|&&s| s > 1e-10 * scale)
        .count();
    if rank == nc {
        return Ok(());
    }
    // first row that is dependent on the ones before it
    let mut basis: Vec<DVector<f64>> = Vec::new();
    for r in 0..nc {
        let mut row = jac.row(r).transpose();
        let norm0 = row.norm();
        for b in &basis {
            let p = b.dot(&row);
            row -= b * p;
        }
        if row.norm() <= 1e-10 * norm0.max(scale) {
            let (name, eq) = system.constraint_label(r);
            return Err(FlexError::RedundantConstraints {
                constraint: name,
                equation: eq,
                rank,
                rows: nc,
            });
        }
        let n = row.norm();
        basis.push(row / n);
    }
    Ok(())
}
