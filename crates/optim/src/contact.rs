//! Ground-contact forces from the 6 root-joint rows only (study B, step 1).
//!
//! Internal (muscle) forces produce no generalized force on the 6 DOFs of a floating root, so
//! those rows of `τ_G = Jᵀf + J_Cᵀ f_C` read `τ_root = J_{C,root}ᵀ f_C`. With point contacts
//! `f_C = (f_1, …, f_k)`, `f_i ∈ ℝ³` in the world frame, this QP finds
//!
//! ```text
//! minimise    Σ_r w_r e_r² + ε Σ_i ‖f_i‖²
//! subject to  J_{C,root}ᵀ f + e = τ_root                   (6 rows, residual e)
//!             f_i·n_i ≥ 0                                    (unilateral normals)
//!             ‖f_i − (f_i·n_i) n_i‖ ≤ μ_i f_i·n_i            (Cone: second-order cone), or
//!             |f_i·t_{i,1}|, |f_i·t_{i,2}| ≤ (μ_i/√2) f_i·n_i  (Pyramid: inscribed, 4 faces)
//! ```
//!
//! **Centre of pressure.** Each foot is modelled by contact points at the vertices of its
//! support polygon; on flat ground the CoP `Σ p_i f_{n,i} / Σ f_{n,i}` is a convex combination
//! of the vertices (all `f_{n,i} ≥ 0`), so it lies inside the support polygon by construction.
//! [`center_of_pressure`] computes it.

use serde::{Deserialize, Serialize};

use crate::batch::solve_batch;
use crate::conic::{Kkt, ProblemBuilder, RowKind, SolverSettings, Status, solve};
use crate::error::{Result, check_finite, check_len, out_of_range};

/// A contact point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ContactPoint {
    /// Position in the world frame (m).
    pub position: [f64; 3],
    /// Unit outward surface normal in the world frame (normalised on use; must be non-zero).
    pub normal: [f64; 3],
    /// Coulomb friction coefficient μ ≥ 0.
    pub friction: f64,
}

/// Friction model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum FrictionModel {
    /// Exact Coulomb cone as a second-order cone. Default.
    #[default]
    Cone,
    /// Inscribed 4-sided pyramid (`|f_t| ≤ μ/√2 f_n` per tangent axis), a linear model.
    Pyramid,
}

/// Contact model: points, friction model and weights.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ContactModel {
    /// Contact points (k ≥ 1).
    pub points: Vec<ContactPoint>,
    /// Friction model. Default: [`FrictionModel::Cone`].
    pub friction: FrictionModel,
    /// Weights `w_r > 0` of the six squared root-row residuals (1/N² or 1/(N·m)²). Default: 1.
    pub residual_weights: [f64; 6],
    /// Weight ε ≥ 0 of `Σ‖f_i‖²` (1/N²), making the distribution unique. Default: 1e-8.
    pub force_weight: f64,
}

impl ContactModel {
    /// Defaults: Coulomb cone, unit residual weights, ε = 1e-8.
    pub fn new(points: Vec<ContactPoint>) -> Self {
        Self {
            points,
            friction: FrictionModel::Cone,
            residual_weights: [1.0; 6],
            force_weight: 1e-8,
        }
    }

    /// Checks the points and weights.
    ///
    /// # Errors
    /// [`crate::OptimError::Dimension`] for no points, [`crate::OptimError::NonFinite`],
    /// [`crate::OptimError::OutOfRange`] (negative μ or weight, zero normal; `row` = point).
    pub fn validate(&self) -> Result<()> {
        if self.points.is_empty() {
            return Err(crate::OptimError::Dimension {
                frame: Default::default(),
                what: "contact points".into(),
                expected: 1,
                got: 0,
            });
        }
        for (i, p) in self.points.iter().enumerate() {
            if let Some(&v) = p.position.iter().find(|v| !v.is_finite()) {
                return Err(crate::OptimError::NonFinite {
                    frame: Default::default(),
                    what: "contact position".into(),
                    row: i,
                    value: v,
                });
            }
            let nn = p.normal.iter().map(|x| x * x).sum::<f64>();
            if !(nn.is_finite() && nn > 0.0) {
                return Err(out_of_range(
                    "contact normal (squared norm)",
                    i,
                    nn,
                    "finite and > 0",
                ));
            }
            if !(p.friction.is_finite() && p.friction >= 0.0) {
                return Err(out_of_range("friction", i, p.friction, "finite and >= 0"));
            }
        }
        for (r, &w) in self.residual_weights.iter().enumerate() {
            if !(w.is_finite() && w > 0.0) {
                return Err(out_of_range("residual_weights", r, w, "finite and > 0"));
            }
        }
        if !(self.force_weight.is_finite() && self.force_weight >= 0.0) {
            return Err(out_of_range(
                "force_weight",
                0,
                self.force_weight,
                "finite and >= 0",
            ));
        }
        Ok(())
    }

    /// The 6 × 3k root rows (row-major) for a root whose generalized force is the world-frame
    /// wrench (force; moment about `reference`) of the contact forces: rows 0–2 sum the forces,
    /// rows 3–5 sum `(p_i − reference) × f_i`.
    pub fn world_wrench_rows(&self, reference: [f64; 3]) -> Vec<f64> {
        let k = self.points.len();
        let nc = 3 * k;
        let mut rows = vec![0.0; 6 * nc];
        for (i, p) in self.points.iter().enumerate() {
            let d = [
                p.position[0] - reference[0],
                p.position[1] - reference[1],
                p.position[2] - reference[2],
            ];
            let c = 3 * i;
            for a in 0..3 {
                rows[a * nc + c + a] = 1.0;
            }
            // d × f = (d_y f_z − d_z f_y, d_z f_x − d_x f_z, d_x f_y − d_y f_x)
            rows[3 * nc + c + 1] = -d[2];
            rows[3 * nc + c + 2] = d[1];
            rows[4 * nc + c] = d[2];
            rows[4 * nc + c + 2] = -d[0];
            rows[5 * nc + c] = -d[1];
            rows[5 * nc + c + 1] = d[0];
        }
        rows
    }
}

/// Per-frame data.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ContactFrame {
    /// The 6 root rows of `J_Cᵀ`, row-major `6 × 3k` (see [`ContactModel::world_wrench_rows`]).
    pub root_rows: Vec<f64>,
    /// Root generalized forces `τ_root` from inverse dynamics (N and N·m).
    pub tau_root: [f64; 6],
}

/// Solution of one frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ContactResult {
    /// Contact forces, one world-frame vector (N) per point.
    pub forces: Vec<[f64; 3]>,
    /// Normal components `f_i·n_i` (N), ≥ 0.
    pub normal_forces: Vec<f64>,
    /// Root residual `e = τ_root − J_{C,root}ᵀ f`.
    pub residual: [f64; 6],
    /// Optimal objective.
    pub objective: f64,
    /// Solved or AlmostSolved.
    pub status: Status,
    /// Interior-point iterations.
    pub iterations: u32,
    /// Relative KKT residuals of the conic problem.
    pub kkt: Kkt,
}

/// Orthonormal tangents of unit normal `n`.
fn tangents(n: [f64; 3]) -> ([f64; 3], [f64; 3]) {
    let a = if n[0].abs() < 0.9 {
        [1.0, 0.0, 0.0]
    } else {
        [0.0, 1.0, 0.0]
    };
    // t1 = normalise(a − (a·n) n), t2 = n × t1
    let an = a[0] * n[0] + a[1] * n[1] + a[2] * n[2];
    let mut t1 = [a[0] - an * n[0], a[1] - an * n[1], a[2] - an * n[2]];
    let l = (t1[0] * t1[0] + t1[1] * t1[1] + t1[2] * t1[2]).sqrt();
    t1.iter_mut().for_each(|x| *x /= l);
    let t2 = [
        n[1] * t1[2] - n[2] * t1[1],
        n[2] * t1[0] - n[0] * t1[2],
        n[0] * t1[1] - n[1] * t1[0],
    ];
    (t1, t2)
}

fn unit(v: [f64; 3]) -> [f64; 3] {
    let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    [v[0] / l, v[1] / l, v[2] / l]
}

/// Builds one frame's QP into `pb` (variables `[f (3k), e (6)]`).
///
/// # Errors
/// As [`ContactModel::validate`]; [`crate::OptimError::Dimension`] for `root_rows` not
/// 6 × 3k; [`crate::OptimError::NonFinite`] (`row` = flat index).
pub fn build_contact(
    pb: &mut ProblemBuilder,
    model: &ContactModel,
    frame: &ContactFrame,
) -> Result<()> {
    model.validate()?;
    let k = model.points.len();
    let nc = 3 * k;
    check_len("root_rows", frame.root_rows.len(), 6 * nc)?;
    check_finite("root_rows", &frame.root_rows)?;
    check_finite("tau_root", &frame.tau_root)?;
    pb.reset(nc + 6);
    for c in 0..nc {
        pb.add_quadratic(c, c, model.force_weight)?;
    }
    for r in 0..6 {
        pb.add_quadratic(nc + r, nc + r, model.residual_weights[r])?;
    }
    // J_rootᵀ f + e = τ_root
    let eq = pb.add_rows(RowKind::Equal, frame.tau_root.iter().copied())?;
    for r in 0..6 {
        for c in 0..nc {
            let v = frame.root_rows[r * nc + c];
            if v != 0.0 {
                pb.add_entry(eq + r, c, v)?;
            }
        }
        pb.add_entry(eq + r, nc + r, 1.0)?;
    }
    for (i, p) in model.points.iter().enumerate() {
        let n = unit(p.normal);
        let (t1, t2) = tangents(n);
        let c = 3 * i;
        let dot = |v: [f64; 3]| [(c, v[0]), (c + 1, v[1]), (c + 2, v[2])];
        // unilateral: f·n ≥ 0
        pb.greater_equal(dot(n), 0.0)?;
        let mu = p.friction;
        match model.friction {
            FrictionModel::Cone => {
                let mn = [n[0] * mu, n[1] * mu, n[2] * mu];
                pb.second_order_cone(&[(&dot(mn), 0.0), (&dot(t1), 0.0), (&dot(t2), 0.0)])?;
            }
            FrictionModel::Pyramid => {
                let m = mu / std::f64::consts::SQRT_2;
                for t in [t1, t2] {
                    // ±f·t − m f·n ≤ 0
                    for s in [1.0, -1.0] {
                        let row = [
                            s * t[0] - m * n[0],
                            s * t[1] - m * n[1],
                            s * t[2] - m * n[2],
                        ];
                        pb.less_equal(dot(row), 0.0)?;
                    }
                }
            }
        }
    }
    Ok(())
}

/// Solves one frame, reusing `pb`'s buffers.
///
/// # Errors
/// As [`build_contact`] and [`solve`].
pub fn contact_forces_with(
    pb: &mut ProblemBuilder,
    model: &ContactModel,
    frame: &ContactFrame,
    settings: &SolverSettings,
) -> Result<ContactResult> {
    build_contact(pb, model, frame)?;
    let sol = solve(pb.assemble(), settings)?;
    let k = model.points.len();
    let forces: Vec<[f64; 3]> = (0..k)
        .map(|i| [sol.x[3 * i], sol.x[3 * i + 1], sol.x[3 * i + 2]])
        .collect();
    let normal_forces = model
        .points
        .iter()
        .zip(&forces)
        .map(|(p, f)| {
            let n = unit(p.normal);
            f[0] * n[0] + f[1] * n[1] + f[2] * n[2]
        })
        .collect();
    let mut residual = [0.0; 6];
    residual.copy_from_slice(&sol.x[3 * k..3 * k + 6]);
    Ok(ContactResult {
        forces,
        normal_forces,
        residual,
        objective: sol.objective,
        status: sol.status,
        iterations: sol.iterations,
        kkt: sol.kkt,
    })
}

/// Solves the contact QP for one frame.
///
/// # Example
/// A 10 kg body with its centre of mass 1 m above the middle of two contact points 0.2 m
/// apart: each carries half the weight, 49.033 N (g = 9.80665 m/s²).
/// ```
/// use optim::{contact_forces, ContactFrame, ContactModel, ContactPoint, SolverSettings};
/// let pt = |x: f64| ContactPoint { position: [x, 0.0, 0.0], normal: [0.0, 0.0, 1.0], friction: 0.8 };
/// let model = ContactModel::new(vec![pt(-0.1), pt(0.1)]);
/// let com = [0.0, 0.0, 1.0];
/// let frame = ContactFrame {
///     root_rows: model.world_wrench_rows(com),
///     // the contacts must supply the weight, with zero moment about the CoM
///     tau_root: [0.0, 0.0, 10.0 * 9.80665, 0.0, 0.0, 0.0],
/// };
/// let r = contact_forces(&model, &frame, &SolverSettings::default())?;
/// assert!((r.normal_forces[0] - 49.03325).abs() < 1e-5);
/// assert!((r.normal_forces[1] - 49.03325).abs() < 1e-5);
/// # Ok::<(), optim::OptimError>(())
/// ```
///
/// # Errors
/// As [`contact_forces_with`].
pub fn contact_forces(
    model: &ContactModel,
    frame: &ContactFrame,
    settings: &SolverSettings,
) -> Result<ContactResult> {
    let mut pb = ProblemBuilder::new(0);
    contact_forces_with(&mut pb, model, frame, settings)
}

/// Solves every frame in parallel (see [`solve_batch`]).
pub fn contact_forces_batch(
    model: &ContactModel,
    frames: &[ContactFrame],
    settings: &SolverSettings,
) -> Vec<Result<ContactResult>> {
    solve_batch(frames, |pb, f| contact_forces_with(pb, model, f, settings))
}

/// Centre of pressure `Σ p_i f_{n,i} / Σ f_{n,i}` of the normal forces (m, world frame), or
/// `None` when the total normal force is not positive or the lengths differ.
pub fn center_of_pressure(points: &[ContactPoint], normal_forces: &[f64]) -> Option<[f64; 3]> {
    if points.len() != normal_forces.len() {
        return None;
    }
    let total: f64 = normal_forces.iter().sum();
    if total.is_nan() || total <= 0.0 {
        return None;
    }
    let mut c = [0.0; 3];
    for (p, &f) in points.iter().zip(normal_forces) {
        for a in 0..3 {
            c[a] += p.position[a] * f / total;
        }
    }
    Some(c)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tangents_are_orthonormal() {
        for n in [
            [0.0, 0.0, 1.0],
            unit([1.0, 0.2, 0.1]),
            unit([0.3, -0.5, 0.8]),
        ] {
            let (a, b) = tangents(n);
            let d = |u: [f64; 3], v: [f64; 3]| u[0] * v[0] + u[1] * v[1] + u[2] * v[2];
            assert!(d(a, n).abs() < 1e-15 && d(b, n).abs() < 1e-15 && d(a, b).abs() < 1e-15);
            assert!((d(a, a) - 1.0).abs() < 1e-15 && (d(b, b) - 1.0).abs() < 1e-15);
        }
    }

    #[test]
    fn bad_input() {
        let mut model = ContactModel::new(vec![ContactPoint {
            position: [0.0; 3],
            normal: [0.0, 0.0, 1.0],
            friction: -0.1,
        }]);
        let frame = ContactFrame {
            root_rows: model.world_wrench_rows([0.0; 3]),
            tau_root: [0.0; 6],
        };
        assert!(contact_forces(&model, &frame, &SolverSettings::default()).is_err());
        model.points[0].friction = 0.5;
        let bad = ContactFrame {
            root_rows: vec![0.0; 5],
            tau_root: [0.0; 6],
        };
        assert!(matches!(
            contact_forces(&model, &bad, &SolverSettings::default()),
            Err(crate::OptimError::Dimension { .. })
        ));
    }
}
