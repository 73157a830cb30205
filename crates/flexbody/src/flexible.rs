//! Floating-frame-of-reference beam body: elastic basis, inertia shape integrals, stiffness,
//! and the body's mass matrix, quadratic-velocity and elastic forces.
//!
//! With ū = ū₀ + S q_f (body frame) and Ĩ the 90° rotation, the constant shape integrals are
//! m, s₀ = ∫ρū₀, S̄ = ∫ρS, M_ff = ∫ρSᵀS (+ rotary), S̃ = ∫ρSᵀĨS, I₀₀ = ∫ρū₀ᵀū₀,
//! I₀f = ∫ρū₀ᵀS, I₀f~ = ∫ρū₀ᵀĨS and the rotary-inertia terms ∫ρI, ∫ρI N_ψ (Shabana,
//! *Dynamics of Multibody Systems*, ch. 5, planar case).

use nalgebra::{DMatrix, DVector, Matrix2, Vector2};

use crate::beam::{GAUSS4, bending_shape, free_vibration};
use crate::error::FlexError;
use crate::model::{FlexibleBody, Reduction, ReferenceConditions};

/// Precomputed data of one flexible body.
#[derive(Debug, Clone)]
pub(crate) struct FlexibleModel {
    /// Number of elastic coordinates.
    pub nf: usize,
    /// Full nodal DOFs (3 per node) from elastic coordinates: q_full = T q_f.
    pub basis: DMatrix<f64>,
    /// Undeformed node x positions in the body frame (m).
    pub node_x: Vec<f64>,
    pub mass: f64,
    pub s0: Vector2<f64>,
    pub sbar: DMatrix<f64>,
    /// Translational part ∫ρA SᵀS.
    pub mff_t: DMatrix<f64>,
    /// Full elastic mass (translational + rotary).
    pub mff: DMatrix<f64>,
    pub stil: DMatrix<f64>,
    /// I₀₀ including the rotary term ∫ρI.
    pub i00: f64,
    pub i0f: DVector<f64>,
    pub i0ft: DVector<f64>,
    /// Rotary coupling ∫ρI N_ψ T.
    pub ppsi: DVector<f64>,
    /// Elastic stiffness Tᵀ K T.
    pub kff: DMatrix<f64>,
    pub stiffness_damping: f64,
    pub geometric_stiffening: bool,
    /// EA for the stiffening term.
    pub ea: f64,
    /// Per element and Gauss point: (weight·Lₑ, B_u row, B_v row) over the element's six
    /// full DOFs (u₁, v₁, θ₁, u₂, v₂, θ₂).
    pub gauss: Vec<(f64, [f64; 6], [f64; 6])>,
}

fn full_dofs_fixed(body: &FlexibleBody, nnode: usize) -> Result<Vec<usize>, FlexError> {
    let check = |n: usize| {
        if n < nnode {
            Ok(n)
        } else {
            Err(FlexError::IndexOutOfRange {
                element: body.name.clone(),
                what: "reference node",
                index: n,
                len: nnode,
            })
        }
    };
    let mut fixed = match &body.reference {
        ReferenceConditions::Clamped { node } => {
            let n = check(*node)?;
            vec![3 * n, 3 * n + 1, 3 * n + 2]
        }
        ReferenceConditions::Chord { first, last } => {
            let (f, l) = (check(*first)?, check(*last)?);
            vec![3 * f, 3 * f + 1, 3 * l + 1]
        }
        ReferenceConditions::Custom(list) => {
            let mut v = Vec::new();
            for &(n, d) in list {
                v.push(3 * check(n)? + d.index());
            }
            v
        }
    };
    fixed.sort_unstable();
    fixed.dedup();
    Ok(fixed)
}

impl FlexibleModel {
    pub(crate) fn new(body: &FlexibleBody) -> Result<Self, FlexError> {
        let beam = &body.beam;
        beam.validate(&body.name)?;
        if !(body.stiffness_damping.is_finite() && body.stiffness_damping >= 0.0) {
            return Err(FlexError::NonPhysical {
                element: body.name.clone(),
                quantity: "stiffness-proportional damping (s), must be >= 0",
                value: body.stiffness_damping,
            });
        }
        let nnode = beam.nodes();
        let nfull = 3 * nnode;
        let (kfull, mfull) = beam.assemble_planar();
        let fixed = full_dofs_fixed(body, nnode)?;
        let free: Vec<usize> = (0..nfull).filter(|i| !fixed.contains(i)).collect();
        let selection = DMatrix::from_fn(
            nfull,
            free.len(),
            |i, j| if free[j] == i { 1.0 } else { 0.0 },
        );
        let basis = match &body.reduction {
            Reduction::None => selection,
            Reduction::Modes { count } => {
                let (_, modes) = free_vibration(&kfull, &mfull, &fixed)?;
                if *count == 0 || *count > modes.ncols() {
                    return Err(FlexError::IndexOutOfRange {
                        element: body.name.clone(),
                        what: "mode count",
                        index: *count,
                        len: modes.ncols(),
                    });
                }
                &selection * modes.columns(0, *count)
            }
            Reduction::CraigBampton { interface, count } => {
                // boundary DOFs: interface nodes (minus reference DOFs)
                let mut boundary = Vec::new();
                for &n in interface {
                    if n >= nnode {
                        return Err(FlexError::IndexOutOfRange {
                            element: body.name.clone(),
                            what: "interface node",
                            index: n,
                            len: nnode,
                        });
                    }
                    boundary.extend((0..3).map(|d| 3 * n + d).filter(|i| !fixed.contains(i)));
                }
                let interior: Vec<usize> = free
                    .iter()
                    .copied()
                    .filter(|i| !boundary.contains(i))
                    .collect();
                let mut held = fixed.clone();
                held.extend(&boundary);
                let (_, modes) = free_vibration(&kfull, &mfull, &held)?;
                if *count > modes.ncols() {
                    return Err(FlexError::IndexOutOfRange {
                        element: body.name.clone(),
                        what: "mode count",
                        index: *count,
                        len: modes.ncols(),
                    });
                }
                let ni = interior.len();
                let kii = DMatrix::from_fn(ni, ni, |i, j| kfull[(interior[i], interior[j])]);
                let kib =
                    DMatrix::from_fn(ni, boundary.len(), |i, j| kfull[(interior[i], boundary[j])]);
                let psi = kii.lu().solve(&(-kib)).ok_or(FlexError::SingularMatrix {
                    time: 0.0,
                    context: "Craig-Bampton constraint modes",
                })?;
                let mut t = DMatrix::zeros(nfull, boundary.len() + count);
                for (j, &b) in boundary.iter().enumerate() {
                    t[(b, j)] = 1.0;
                    for (i, &ii) in interior.iter().enumerate() {
                        t[(ii, j)] = psi[(i, j)];
                    }
                }
                // fixed-interface modes are over `free \ boundary` = interior, in order
                for c in 0..*count {
                    for (i, &ii) in interior.iter().enumerate() {
                        t[(ii, boundary.len() + c)] = modes[(i, c)];
                    }
                }
                t
            }
        };
        let nf = basis.ncols();
        let s = &beam.section;
        let (rho_a, rho_i) = (s.density * s.area, s.density * s.iz);
        let le = beam.element_length();
        let phi = s.shear_parameter(s.iz, s.shear_factor_y, le);
        let mut sbar = DMatrix::zeros(2, nf);
        let mut mff_t = DMatrix::zeros(nf, nf);
        let mut mff_r = DMatrix::zeros(nf, nf);
        let mut stil = DMatrix::zeros(nf, nf);
        let mut i0f = DVector::zeros(nf);
        let mut i0ft = DVector::zeros(nf);
        let mut ppsi = DVector::zeros(nf);
        let (mut mass, mut s0, mut i00) = (0.0, Vector2::zeros(), 0.0);
        let mut gauss = Vec::with_capacity(4 * beam.elements);
        let mut sfull = DMatrix::zeros(3, 6);
        for e in 0..beam.elements {
            let te = basis.rows(3 * e, 6).into_owned();
            for &(xi, w) in &GAUSS4 {
                let (nw, dnw, npsi, _) = bending_shape(xi, le, phi);
                let x = (e as f64 + xi) * le;
                sfull.fill(0.0);
                sfull[(0, 0)] = 1.0 - xi;
                sfull[(0, 3)] = xi;
                for (k, &c) in [1usize, 2, 4, 5].iter().enumerate() {
                    sfull[(1, c)] = nw[k];
                    sfull[(2, c)] = npsi[k];
                }
                let sq = &sfull * &te; // rows: u, v, ψ over q_f
                let (su, sv, sp) = (sq.row(0), sq.row(1), sq.row(2));
                let (wa, wi) = (w * le * rho_a, w * le * rho_i);
                mass += wa;
                s0.x += wa * x;
                i00 += wa * x * x + wi;
                for j in 0..nf {
                    sbar[(0, j)] += wa * su[j];
                    sbar[(1, j)] += wa * sv[j];
                    i0f[j] += wa * x * su[j];
                    // ū₀ᵀĨS with ū₀ = (x, 0), ĨS = (−S_v, S_u)
                    i0ft[j] += -wa * x * sv[j];
                    ppsi[j] += wi * sp[j];
                    for i in 0..nf {
                        mff_t[(i, j)] += wa * (su[i] * su[j] + sv[i] * sv[j]);
                        mff_r[(i, j)] += wi * sp[i] * sp[j];
                        // SᵀĨS: S_iᵀ (−S_v,j, S_u,j)
                        stil[(i, j)] += wa * (-su[i] * sv[j] + sv[i] * su[j]);
                    }
                }
                let bu = [-1.0 / le, 0.0, 0.0, 1.0 / le, 0.0, 0.0];
                let bv = [0.0, dnw[0], dnw[1], 0.0, dnw[2], dnw[3]];
                gauss.push((w * le, bu, bv));
            }
        }
        let kff = basis.transpose() * &kfull * &basis;
        Ok(Self {
            nf,
            node_x: (0..nnode).map(|i| i as f64 * le).collect(),
            mass,
            s0,
            mff: &mff_t + &mff_r,
            mff_t,
            sbar,
            stil,
            i00,
            i0f,
            i0ft,
            ppsi,
            kff,
            stiffness_damping: body.stiffness_damping,
            geometric_stiffening: body.geometric_stiffening,
            ea: s.youngs_modulus * s.area,
            gauss,
            basis,
        })
    }

    /// Adds the body's mass matrix (3 + nf square) at `off` into `m`.
    /// `q` is the body's coordinate slice (R_x, R_y, θ, q_f…).
    pub(crate) fn add_mass(&self, q: &[f64], off: usize, m: &mut DMatrix<f64>) {
        let nf = self.nf;
        let qf = &q[3..];
        let a = rotation(q[2]);
        let ai = a * tilde();
        let mr = ai * self.first_moment(qf);
        m[(off, off)] += self.mass;
        m[(off + 1, off + 1)] += self.mass;
        for i in 0..2 {
            m[(off + i, off + 2)] += mr[i];
            m[(off + 2, off + i)] += mr[i];
        }
        let mut mtt = self.i00;
        for j in 0..nf {
            let asj = a * Vector2::new(self.sbar[(0, j)], self.sbar[(1, j)]);
            for i in 0..2 {
                m[(off + i, off + 3 + j)] += asj[i];
                m[(off + 3 + j, off + i)] += asj[i];
            }
            // M_θf = −(I₀f~ + qᵀS̃) + P_ψ
            let mut mtf = -self.i0ft[j] + self.ppsi[j];
            let mut mq = 0.0;
            for i in 0..nf {
                mtf -= qf[i] * self.stil[(i, j)];
                mq += self.mff_t[(j, i)] * qf[i];
                m[(off + 3 + i, off + 3 + j)] += self.mff[(i, j)];
            }
            m[(off + 2, off + 3 + j)] += mtf;
            m[(off + 3 + j, off + 2)] += mtf;
            mtt += qf[j] * (2.0 * self.i0f[j] + mq);
        }
        m[(off + 2, off + 2)] += mtt;
    }

    /// Adds the quadratic-velocity, elastic, damping and gravity forces of the body into
    /// `f[off..off + 3 + nf]`. `work` has length ≥ 2·(3·nodes).
    pub(crate) fn add_forces(
        &self,
        q: &[f64],
        v: &[f64],
        gravity: Vector2<f64>,
        f: &mut [f64],
        work: &mut [f64],
    ) {
        let nf = self.nf;
        let (qf, vf) = (&q[3..], &v[3..]);
        let w = v[2];
        let a = rotation(q[2]);
        let ai = a * tilde();
        let mut ub = self.s0;
        let mut sv = Vector2::zeros();
        for j in 0..nf {
            let sj = Vector2::new(self.sbar[(0, j)], self.sbar[(1, j)]);
            ub += sj * qf[j];
            sv += sj * vf[j];
        }
        // quadratic velocity vector
        let qr = a * ub * (w * w) - ai * sv * (2.0 * w);
        // gravity: ∫ρ Lᵀ g
        let gr = gravity * self.mass;
        let gt = (ai * ub).dot(&gravity);
        let ga = a.transpose() * gravity;
        f[0] += qr.x + gr.x;
        f[1] += qr.y + gr.y;
        let mut qt = 0.0;
        for j in 0..nf {
            let mut mq = 0.0;
            let mut sq = 0.0;
            let mut kq = 0.0;
            let mut kv = 0.0;
            for i in 0..nf {
                mq += self.mff_t[(j, i)] * qf[i];
                sq += self.stil[(j, i)] * vf[i];
                kq += self.kff[(j, i)] * qf[i];
                kv += self.kff[(j, i)] * vf[i];
            }
            let u0 = self.i0f[j] + mq; // ∫ρ S_jᵀ ū
            qt += u0 * vf[j];
            f[3 + j] += w * w * u0 - 2.0 * w * sq - kq - self.stiffness_damping * kv
                + self.sbar[(0, j)] * ga.x
                + self.sbar[(1, j)] * ga.y;
        }
        f[2] += -2.0 * w * qt + gt;
        if self.geometric_stiffening {
            self.add_stiffening_force(qf, &mut f[3..], work);
        }
    }

    /// Element axial strain ε̄ = u′ + (1/Lₑ)∫½v′² dx (averaged over the element, which avoids
    /// membrane locking of the linear-u / cubic-v pair), its gradient over the element's six
    /// DOFs, and u′.
    fn element_strain(&self, e: usize, full: &[f64]) -> (f64, f64, [f64; 6]) {
        let o = 3 * e;
        let g0 = GAUSS4.len() * e;
        let (_, bu, _) = &self.gauss[g0];
        let du: f64 = (0..6).map(|k| bu[k] * full[o + k]).sum();
        let (mut eps, mut grad) = (du, *bu);
        let le: f64 = self.gauss[g0..g0 + GAUSS4.len()].iter().map(|g| g.0).sum();
        for (wl, _, bv) in &self.gauss[g0..g0 + GAUSS4.len()] {
            let dv: f64 = (0..6).map(|k| bv[k] * full[o + k]).sum();
            let w = wl / le;
            eps += w * 0.5 * dv * dv;
            for k in 0..6 {
                grad[k] += w * dv * bv[k];
            }
        }
        (eps, du, grad)
    }

    /// Extra elastic force of the quadratic axial strain:
    /// −∂/∂q [½ EA Lₑ (ε̄² − u′²)] summed over elements.
    fn add_stiffening_force(&self, qf: &[f64], f: &mut [f64], work: &mut [f64]) {
        let nfull = self.basis.nrows();
        let (full, gfull) = work.split_at_mut(nfull);
        let gfull = &mut gfull[..nfull];
        for (i, x) in full.iter_mut().enumerate() {
            *x = (0..self.nf).map(|j| self.basis[(i, j)] * qf[j]).sum();
        }
        gfull.fill(0.0);
        let nel = self.gauss.len() / GAUSS4.len();
        for e in 0..nel {
            let (eps, du, grad) = self.element_strain(e, full);
            let le: f64 = self.gauss[GAUSS4.len() * e..GAUSS4.len() * (e + 1)]
                .iter()
                .map(|g| g.0)
                .sum();
            let bu = self.gauss[GAUSS4.len() * e].1;
            for k in 0..6 {
                gfull[3 * e + k] += self.ea * le * (eps * grad[k] - du * bu[k]);
            }
        }
        for (j, fj) in f.iter_mut().enumerate().take(self.nf) {
            *fj -= (0..nfull)
                .map(|i| self.basis[(i, j)] * gfull[i])
                .sum::<f64>();
        }
    }

    /// Strain energy ½ q_fᵀ K q_f (+ the stiffening part) (J).
    pub(crate) fn strain_energy(&self, qf: &[f64]) -> f64 {
        let q = DVector::from_column_slice(qf);
        let mut e = 0.5 * q.dot(&(&self.kff * &q));
        if self.geometric_stiffening {
            let full = &self.basis * &q;
            let nel = self.gauss.len() / GAUSS4.len();
            for el in 0..nel {
                let (eps, du, _) = self.element_strain(el, full.as_slice());
                let le: f64 = self.gauss[GAUSS4.len() * el..GAUSS4.len() * (el + 1)]
                    .iter()
                    .map(|g| g.0)
                    .sum();
                e += 0.5 * self.ea * le * (eps * eps - du * du);
            }
        }
        e
    }

    /// Node displacement (u_x, u_y) and section rotation from q_f.
    pub(crate) fn node_deformation(&self, node: usize, qf: &[f64]) -> (Vector2<f64>, f64) {
        let mut u = Vector2::zeros();
        let mut r = 0.0;
        for (j, &x) in qf.iter().enumerate().take(self.nf) {
            u.x += self.basis[(3 * node, j)] * x;
            u.y += self.basis[(3 * node + 1, j)] * x;
            r += self.basis[(3 * node + 2, j)] * x;
        }
        (u, r)
    }

    /// First moment of mass ∫ρ ū = s₀ + S̄ q_f in the body frame (kg·m).
    pub(crate) fn first_moment(&self, qf: &[f64]) -> Vector2<f64> {
        let mut ub = self.s0;
        for (j, &x) in qf.iter().enumerate().take(self.nf) {
            ub.x += self.sbar[(0, j)] * x;
            ub.y += self.sbar[(1, j)] * x;
        }
        ub
    }
}

/// Planar rotation matrix A(θ).
pub(crate) fn rotation(theta: f64) -> Matrix2<f64> {
    let (s, c) = theta.sin_cos();
    Matrix2::new(c, -s, s, c)
}

/// Ĩ = [[0, −1], [1, 0]], so dA/dθ = A Ĩ.
pub(crate) fn tilde() -> Matrix2<f64> {
    Matrix2::new(0.0, -1.0, 1.0, 0.0)
}
