//! The flexible slider-crank of Simeon (1996), problem `crank` of the Bari "Test Set for IVP
//! Solvers" (B. Simeon, `crank.f`, test-set revision `crank.F,v 1.2 2006/10/02`; public
//! copies: tpetzoldt/deSolve `pkg/daeSolve/src/Ex_crank.f`, Python port
//! vick2075/Test-Set-for-IVP-solvers `DAEs/crank.py`), in two forms:
//!
//! * [`ModalSliderCrank`]: the test set's own model in its own coordinates
//!   y = (φ₁, φ₂, x₃, q) — crank angle, rod (chord) angle, slider position and the rod's
//!   elastic coordinates: lateral sine modes sin(nπξ) and one quadratic axial element
//!   (mid and tip nodes), with the full rigid–elastic coupling (the vectors c₁, c₂, c₁₂, c₂₁
//!   and the gyroscopic matrix B of `crank.f`). [`ModalSliderCrank::test_set`] is the test
//!   set exactly (2 modes, its literal π = 3.1415927, its axial mass matrix);
//!   [`ModalSliderCrank::continuum`] is the same Galerkin model with more modes and the
//!   physical axial mass, a semi-analytic reference for the continuum rod. It implements
//!   [`MechanicalSystem`] and runs through our [`Bdf`](crate::Bdf) in the GGL form.
//! * [`fe_slider_crank`]: the same mechanism built from our bodies and joints — rigid crank
//!   driven at φ₁ = Ωt, a floating-frame Timoshenko beam rod (chord frame, [`FlexibleBody`])
//!   and a slider on a line — for comparing our FE rod with the test set's modal one.
//!
//! Defaults of the test set: linear stiffness K q only (`ipar(1) = 0`), no damping
//! (`ipar(2) = 0`), no gravity. The nonlinear stiffness and damping options are not
//! implemented.
//!
//! One property of `crank.f` matters for the comparison: its axial mass matrix is
//! ρAL·[[8, 1], [1, 2]], 15 times the consistent mass ρAL/15·[[8, 1], [1, 2]] of the quadratic
//! element whose stiffness EA/(3L)·[[16, −8], [−8, 7]] and load vectors it uses. It lowers
//! the axial frequencies by √15 (still ≫ the crank's harmonics), so it barely moves the
//! lateral deflection; [`ModalSliderCrank::continuum`] and our FE rod use the physical mass.
//!
//! Initial values: [`CRANK_INITIAL`] are `crank.f`'s `init` (16 digits). Our equations give
//! its accelerations and multipliers to 1e-13 when evaluated with the exact π — the test set
//! evidently generated them that way — and the literal-π residual is what it integrates.
//! Its x₃ is rounded to 9 digits, 2.0e-10 m off the constraint; see
//! [`ModalSliderCrank::initial_state`].

use std::f64::consts::PI;

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use crate::beam::{BeamSection, StraightBeam};
use crate::error::FlexError;
use crate::function::TimeFunction;
use crate::integrator::{State, consistent_state};
use crate::model::{
    Body, Constraint, ConstraintKind, FlexibleBody, Marker, ModelDescription, Reduction,
    ReferenceConditions, RigidBody,
};
use crate::system::{Data, Energy, MechanicalSystem, Model};

/// Data of `crank.f` (SI units).
pub mod data {
    /// Crank mass (kg) (enters the test set only through gravity, which is zero).
    pub const M1: f64 = 0.36;
    /// Rod mass ρ b h l₂ (kg).
    pub const M2: f64 = 0.151104;
    /// Slider mass (kg).
    pub const M3: f64 = 0.075552;
    /// Crank length (m).
    pub const L1: f64 = 0.15;
    /// Rod length (m).
    pub const L2: f64 = 0.30;
    /// Crank moment of inertia about its pivot (kg m²).
    pub const J1: f64 = 0.002727;
    /// Rod moment of inertia about its crank end, m₂l₂²/3 + ρ I l₂ (kg m²).
    pub const J2: f64 = 0.0045339259;
    /// Young's modulus (Pa).
    pub const E: f64 = 0.20e12;
    /// Poisson's ratio (unused by the test set's Euler–Bernoulli rod; our Timoshenko rod's
    /// shear modulus).
    pub const NU: f64 = 0.30;
    /// Rod section width and height (m).
    pub const B: f64 = 0.008;
    /// Rod section height (m).
    pub const H: f64 = 0.008;
    /// Density (kg/m³).
    pub const RHO: f64 = 7870.0;
    /// Crank speed Ω (rad/s): φ₁ = Ω t.
    pub const OMEGA: f64 = 150.0;
    /// The value of π written in `crank.f` (used in its mode integrals).
    #[allow(clippy::approx_constant)]
    pub const PI_TEST_SET: f64 = 3.1415927;
}

use data::*;

/// The test set's consistent initial values y₁…y₂₄ at t = 0 ("close to smooth motion"):
/// φ₁, φ₂, x₃, q₁…q₄, their rates, their accelerations w, and λ₁…λ₃ — the 16-digit values
/// of `crank.f`'s `init` as carried by the Python port (vick2075/Test-Set-for-IVP-solvers
/// `DAEs/crank.py`) and a public C Radau5 driver ("Initial conditions from crank.f init()").
/// They satisfy the velocity constraints to round-off. (A 9-digit rounding of the rates,
/// with w and λ recomputed from it, also circulates; its rates violate the velocity
/// constraint by 1.2e-8 m/s, which a tight-tolerance index-2 run cannot start from.)
#[allow(clippy::excessive_precision)]
pub const CRANK_INITIAL: [f64; 24] = [
    0.0,
    0.0,
    4.500169330000000e-1,
    0.0,
    0.0,
    1.033398630000000e-5,
    1.693279690000000e-5,
    1.500000000000000e+2,
    -7.499576703969453e+1,
    -2.689386719979040e-6,
    4.448961125815990e-1,
    4.634339319238670e-3,
    -1.785910760000550e-6,
    -2.689386719979040e-6,
    0.0,
    -1.344541576709835e-3,
    -5.062194924490193e+3,
    -6.829725665986310e-5,
    1.813207639590617e-20,
    -4.268463266810281,
    2.098339029337557e-1,
    -6.552727150584648e-8,
    3.824589509350831e+2,
    -4.635908708561371e-9,
];

/// The crank's Galerkin rod model in the test set's coordinates
/// y = (φ₁, φ₂, x₃, a₁…a_N, u_mid, u_tip): N lateral amplitudes of sin(nπξ) (ξ = x/l₂, in
/// the chord frame of the rod) and the axial displacements of the mid and tip nodes of one
/// quadratic element. Constraints (the test set's order and sign, so λ are its λ): the
/// slider's height l₁ sin φ₁ + (l₂ + u_tip) sin φ₂ = 0, its position
/// x₃ − l₁ cos φ₁ − (l₂ + u_tip) cos φ₂ = 0, and the drive φ₁ − Ωt = 0.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModalSliderCrank {
    /// Number of lateral sine modes N.
    pub lateral_modes: usize,
    /// Elastic mass matrix (includes ρ), (N+2)².
    mq: DMatrix<f64>,
    /// Elastic stiffness matrix, (N+2)².
    kq: DMatrix<f64>,
    /// Gyroscopic coupling B (antisymmetric; without ρ): ρ Σ (qᵀB)ᵢ couples φ̇₂ and q̇ᵢ.
    bq: DMatrix<f64>,
    /// ∫ N_axial dV (without ρ).
    c1: DVector<f64>,
    /// ∫ φ_lateral dV.
    c2: DVector<f64>,
    /// ∫ x N_axial dV.
    c12: DVector<f64>,
    /// ∫ x φ_lateral dV.
    c21: DVector<f64>,
}

impl ModalSliderCrank {
    /// The test set's model exactly as in `crank.f`: 2 lateral modes, π = 3.1415927 in the
    /// mode integrals, axial mass ρAL·[[8, 1], [1, 2]].
    pub fn test_set() -> Self {
        Self::build(2, PI_TEST_SET, 1.0)
    }

    /// The test set's model with `pi` in place of its literal 3.1415927 in the mode
    /// integrals (ports of `crank.f` that write the exact π; the difference of 2.7e-8 moves
    /// the elastic coordinates at t = 0.1 in their 6th digit).
    pub fn test_set_with_pi(pi: f64) -> Self {
        Self::build(2, pi, 1.0)
    }

    /// The same Galerkin model with `lateral_modes` sine modes, the exact π and the
    /// consistent axial mass of the quadratic element (ρAL/15·[[8, 1], [1, 2]]): a
    /// semi-analytic model of the continuum Euler–Bernoulli rod (the axial field's nodal
    /// values are exact for its quasi-static loads). With `rotary_inertia` the sections'
    /// rotary inertia ρI ∫ v̇′² dx is added (a Rayleigh beam): ρI (kπ)²/(2l) on each mode's
    /// diagonal. It has no coupling with the rod's rotation in the chord frame
    /// (ρI φ̇₂ ∫ v̇′ dx = ρI φ̇₂ [v̇]₀ˡ = 0) and no quadratic-velocity terms (it does not
    /// depend on q); the rigid rotation's ρIl is already in J₂.
    ///
    /// # Errors
    /// [`FlexError::InvalidSetting`] for `lateral_modes` = 0.
    pub fn continuum(lateral_modes: usize, rotary_inertia: bool) -> Result<Self, FlexError> {
        if lateral_modes == 0 {
            return Err(FlexError::InvalidSetting {
                name: "lateral_modes",
                value: 0.0,
                reason: "must be >= 1",
            });
        }
        let mut model = Self::build(lateral_modes, PI, 1.0 / 15.0);
        if rotary_inertia {
            let rho_i = RHO * B * H.powi(3) / 12.0;
            for i in 0..lateral_modes {
                let kpi = (i + 1) as f64 * PI;
                model.mq[(i, i)] += rho_i * kpi * kpi / (2.0 * L2);
            }
        }
        Ok(model)
    }

    /// Galerkin matrices for `n` lateral modes sin(kπξ), the axial element's nodes after
    /// them, with `pi` in the integrals and the axial mass scaled by `axial_mass` relative to
    /// `crank.f`'s.
    fn build(n: usize, pi: f64, axial_mass: f64) -> Self {
        let ne = n + 2;
        let (mid, tip) = (n, n + 1);
        let area = B * H;
        let fac_m = RHO * area * L2;
        let fac_k = E * area / L2;
        let fac_b = area * L2;
        let mut mq = DMatrix::zeros(ne, ne);
        let mut kq = DMatrix::zeros(ne, ne);
        let mut bq = DMatrix::zeros(ne, ne);
        let mut c1 = DVector::zeros(ne);
        let mut c2 = DVector::zeros(ne);
        let mut c12 = DVector::zeros(ne);
        let mut c21 = DVector::zeros(ne);
        for i in 0..n {
            let k = (i + 1) as f64;
            let sign = if i % 2 == 0 { 1.0 } else { -1.0 }; // (−1)^(k+1)
            let kpi = k * pi;
            mq[(i, i)] = 0.5 * fac_m;
            // ∫ EI φ″² dx = EI (kπ)⁴/(2 l³) = E b h/l · (kπ)⁴/24 · (h/l)², as crank.f writes
            // it for k = 1, 2
            kq[(i, i)] = fac_k * kpi.powi(4) / 24.0 * (H / L2).powi(2);
            // ∫₀¹ sin kπξ = (1 − (−1)^k)/(kπ), ∫₀¹ ξ sin kπξ = (−1)^(k+1)/(kπ)
            c2[i] = fac_b * (1.0 + sign) / kpi;
            c21[i] = L2 * fac_b * sign / kpi;
            // ∫₀¹ N_mid sin kπξ with N_mid = 4ξ(1 − ξ): 8 (1 − (−1)^k)/(kπ)³;
            // ∫₀¹ N_tip sin kπξ with N_tip = ξ(2ξ − 1): (−1)^(k+1)/(kπ) − 4 (1 + (−1)^(k+1))/(kπ)³
            let n_mid = 8.0 * (1.0 + sign) / kpi.powi(3);
            let n_tip = sign / kpi - 4.0 * (1.0 + sign) / kpi.powi(3);
            bq[(i, mid)] = -fac_b * n_mid;
            bq[(i, tip)] = -fac_b * n_tip;
            bq[(mid, i)] = fac_b * n_mid;
            bq[(tip, i)] = fac_b * n_tip;
        }
        mq[(mid, mid)] = axial_mass * 8.0 * fac_m;
        mq[(mid, tip)] = axial_mass * fac_m;
        mq[(tip, mid)] = axial_mass * fac_m;
        mq[(tip, tip)] = axial_mass * 2.0 * fac_m;
        kq[(mid, mid)] = 16.0 / 3.0 * fac_k;
        kq[(mid, tip)] = -8.0 / 3.0 * fac_k;
        kq[(tip, mid)] = -8.0 / 3.0 * fac_k;
        kq[(tip, tip)] = 7.0 / 3.0 * fac_k;
        c1[mid] = fac_b * 2.0 / 3.0;
        c1[tip] = fac_b / 6.0;
        c12[mid] = L2 * fac_b / 3.0;
        c12[tip] = L2 * fac_b / 6.0;
        Self {
            lateral_modes: n,
            mq,
            kq,
            bq,
            c1,
            c2,
            c12,
            c21,
        }
    }

    /// Number of elastic coordinates N + 2.
    fn elastic(&self) -> usize {
        self.lateral_modes + 2
    }

    /// Index (into y) of the tip's axial displacement, the one that enters the constraints.
    fn tip(&self) -> usize {
        3 + self.lateral_modes + 1
    }

    /// Transverse deflection of the rod's midpoint in its chord frame, Σ aₖ sin(kπ/2) (m),
    /// from coordinates `q`.
    pub fn midpoint_deflection(&self, q: &[f64]) -> f64 {
        (0..self.lateral_modes)
            .map(|i| q[3 + i] * ((i + 1) as f64 * PI / 2.0).sin())
            .sum()
    }

    /// Axial displacement of the rod's tip (m) from coordinates `q`.
    pub fn tip_axial(&self, q: &[f64]) -> f64 {
        q[self.tip()]
    }

    /// The test set's initial state ([`CRANK_INITIAL`]; higher modes zero) with q̈ and λ
    /// from our equations of motion ([`consistent_state`]).
    ///
    /// x₃ is put on its constraint, x₃ = l₁ cos φ₁ + (l₂ + u_tip) cos φ₂ = 0.4500169327969:
    /// the test set's 9-digit x₃ = 0.450016933 is 2.0e-10 m off it. x₃ enters neither M nor f,
    /// so in the test set's index-2 form it is just x₃(0) + ∫ẋ₃ and its reference y₃ carries
    /// the offset (1.2e-9 relative at t = 0.1); our GGL form holds C = 0 at every step and
    /// cannot start off it. Every other value is the test set's.
    ///
    /// # Errors
    /// Those of [`consistent_state`].
    pub fn initial_state(&self) -> Result<State, FlexError> {
        let nq = self.coordinate_count();
        let mut q = DVector::zeros(nq);
        let mut v = DVector::zeros(nq);
        for i in 0..3 {
            q[i] = CRANK_INITIAL[i];
            v[i] = CRANK_INITIAL[7 + i];
        }
        let n = self.lateral_modes;
        for (j, target) in [(0, 3), (1, 4), (2, 3 + n), (3, 4 + n)] {
            // test-set elastic coordinate j → ours (the second mode only if N ≥ 2)
            if j == 1 && n < 2 {
                continue;
            }
            q[target] = CRANK_INITIAL[3 + j];
            v[target] = CRANK_INITIAL[10 + j];
        }
        let tip = self.tip();
        q[2] = L1 * q[0].cos() + (L2 + q[tip]) * q[1].cos();
        consistent_state(self, &q, &v, 0.0)
    }
}

impl MechanicalSystem for ModalSliderCrank {
    fn coordinate_count(&self) -> usize {
        3 + self.elastic()
    }

    fn constraint_count(&self) -> usize {
        3
    }

    /// `crank.f`'s AM: crank and rod rotations with the rod's rigid inertia, the slider mass,
    /// and the rigid–elastic coupling through c₁, c₂ (crank), c₁₂, c₂₁, B and M_q (rod).
    fn mass_matrix(&self, q: &[f64], data: &mut Data) {
        let ne = self.elastic();
        let e = DVector::from_column_slice(&q[3..3 + ne]);
        let (s12, c12) = (q[0] - q[1]).sin_cos();
        let m = &mut data.mass_matrix;
        m.fill(0.0);
        m[(0, 0)] = J1 + M2 * L1 * L1;
        m[(0, 1)] =
            0.5 * L1 * L2 * M2 * c12 + RHO * L1 * (s12 * self.c2.dot(&e) + c12 * self.c1.dot(&e));
        m[(1, 1)] = J2 + e.dot(&(&self.mq * &e)) + 2.0 * RHO * self.c12.dot(&e);
        m[(2, 2)] = M3;
        let qtb = self.bq.tr_mul(&e);
        for i in 0..ne {
            m[(0, 3 + i)] = RHO * L1 * (-s12 * self.c1[i] + c12 * self.c2[i]);
            m[(1, 3 + i)] = RHO * self.c21[i] + RHO * qtb[i];
            for j in 0..ne {
                m[(3 + i, 3 + j)] = self.mq[(i, j)];
            }
        }
        for i in 0..3 + ne {
            for j in 0..i {
                m[(i, j)] = m[(j, i)];
            }
        }
    }

    /// `crank.f`'s f: centrifugal and Coriolis terms of the rigid motion, their elastic
    /// superposition (f^e), the elastic Coriolis/centrifugal terms (Γ), and −K q.
    fn generalized_forces(&self, q: &[f64], v: &[f64], _t: f64, data: &mut Data) {
        let ne = self.elastic();
        let e = DVector::from_column_slice(&q[3..3 + ne]);
        let ed = DVector::from_column_slice(&v[3..3 + ne]);
        let (s12, c12) = (q[0] - q[1]).sin_cos();
        let (w1, w2) = (v[0], v[1]);
        let mq_e = &self.mq * &e;
        let bq_ed = &self.bq * &ed;
        let (c1e, c2e) = (self.c1.dot(&e), self.c2.dot(&e));
        let (c1ed, c2ed) = (self.c1.dot(&ed), self.c2.dot(&ed));
        let f = data.forces.as_mut_slice();
        f[0] = -0.5 * L1 * L2 * M2 * w2 * w2 * s12 + RHO * L1 * w2 * w2 * (-s12 * c1e + c12 * c2e)
            - 2.0 * RHO * L1 * w2 * (c12 * c1ed + s12 * c2ed);
        // ρ q̇ᵀ B q̇ vanishes (B is antisymmetric); kept as in crank.f
        f[1] = 0.5 * L1 * L2 * M2 * w1 * w1 * s12 + RHO * L1 * w1 * w1 * (s12 * c1e - c12 * c2e)
            - 2.0 * RHO * w2 * self.c12.dot(&ed)
            - 2.0 * w2 * ed.dot(&mq_e)
            - RHO * ed.dot(&bq_ed);
        f[2] = 0.0;
        let kq_e = &self.kq * &e;
        for i in 0..ne {
            f[3 + i] = w2 * w2 * mq_e[i]
                + RHO
                    * (w2 * w2 * self.c12[i]
                        + L1 * w1 * w1 * (c12 * self.c1[i] + s12 * self.c2[i])
                        + 2.0 * w2 * bq_ed[i])
                - kq_e[i];
        }
    }

    fn constraints(&self, q: &[f64], t: f64, data: &mut Data) {
        let r = L2 + q[self.tip()];
        let (s1, c1) = q[0].sin_cos();
        let (s2, c2) = q[1].sin_cos();
        data.constraints[0] = L1 * s1 + r * s2;
        data.constraints[1] = q[2] - L1 * c1 - r * c2;
        data.constraints[2] = q[0] - OMEGA * t;
        data.constraints_t.fill(0.0);
        data.constraints_t[2] = -OMEGA;
        data.constraints_tt.fill(0.0);
    }

    fn constraint_jacobian(&self, q: &[f64], data: &mut Data) {
        let tip = self.tip();
        let r = L2 + q[tip];
        let (s1, c1) = q[0].sin_cos();
        let (s2, c2) = q[1].sin_cos();
        let g = &mut data.jacobian;
        g.fill(0.0);
        g[(0, 0)] = L1 * c1;
        g[(0, 1)] = r * c2;
        g[(0, tip)] = s2;
        g[(1, 0)] = L1 * s1;
        g[(1, 1)] = r * s2;
        g[(1, 2)] = 1.0;
        g[(1, tip)] = -c2;
        g[(2, 0)] = 1.0;
    }

    /// Analytic γ (`crank.f`'s acceleration-level constraints ALC without the G w part):
    /// with r = l₂ + u_tip, γ₁ = l₁ sin φ₁ φ̇₁² + r sin φ₂ φ̇₂² − 2 φ̇₂ cos φ₂ u̇_tip,
    /// γ₂ = −(l₁ cos φ₁ φ̇₁² + r cos φ₂ φ̇₂² + 2 φ̇₂ sin φ₂ u̇_tip), γ₃ = 0. (The differenced
    /// default loses ~1e-7 in γ here: C_q q̇ ≈ l₁Ω = 22.5 m/s while φ̈₂(0) ≈ 1e-3 rad/s².)
    fn constraint_gamma(
        &self,
        q: &DVector<f64>,
        v: &DVector<f64>,
        _t: f64,
        _data: &mut Data,
    ) -> DVector<f64> {
        let tip = self.tip();
        let r = L2 + q[tip];
        let (s1, c1) = q[0].sin_cos();
        let (s2, c2) = q[1].sin_cos();
        let (w1, w2, ud) = (v[0], v[1], v[tip]);
        DVector::from_column_slice(&[
            L1 * s1 * w1 * w1 + r * s2 * w2 * w2 - 2.0 * w2 * c2 * ud,
            -(L1 * c1 * w1 * w1 + r * c2 * w2 * w2 + 2.0 * w2 * s2 * ud),
            0.0,
        ])
    }

    /// ½ q̇ᵀ M q̇ and the strain energy ½ qᵀ K q.
    fn energy(&self, q: &[f64], v: &[f64], data: &mut Data) -> Energy {
        self.mass_matrix(q, data);
        let vv = DVector::from_column_slice(v);
        let ne = self.elastic();
        let e = DVector::from_column_slice(&q[3..3 + ne]);
        Energy {
            kinetic: 0.5 * vv.dot(&(&data.mass_matrix * &vv)),
            strain: 0.5 * e.dot(&(&self.kq * &e)),
            ..Energy::default()
        }
    }

    fn coordinate_owner(&self, index: usize) -> String {
        match index {
            0 => "crank (phi1)".into(),
            1 => "rod (phi2)".into(),
            2 => "slider (x3)".into(),
            _ => format!("rod elastic coordinate {}", index - 2),
        }
    }
}

/// Index of the rod in [`fe_slider_crank`]'s bodies (crank 0, rod 1, slider 2).
pub const FE_ROD: usize = 1;

/// The slider-crank built from our bodies and joints, with the rod a floating-frame
/// Timoshenko beam of `elements` elements (chord frame: u = v = 0 at node 0, v = 0 at the
/// tip, so its frame angle is the test set's φ₂ and its nodal deflections are in the same
/// frame), 0.008 × 0.008 m steel, l₂ = 0.3 m, ρ = 7870, E = 2e11, ν = 0.3 (Cowper κ),
/// linear strain (no geometric stiffening, the test set's `ipar(1) = 0`), no damping.
///
/// Crank: rigid, pinned at the origin with its centre of mass on the pivot and J₁ about it
/// (driven, so only J₁ about the pivot matters; m₁ loads only the pivot), angle driver
/// φ₁ = Ωt. Slider: a point mass m₃ pinned to the rod's tip node and sliding on the x axis
/// (its inertia is irrelevant: the guide holds its angle). Bodies start in the test set's
/// configuration at t = 0 with zero deformation; [`fe_initial_state`] adds the test set's
/// initial deformation.
///
/// # Errors
/// [`FlexError::InvalidSetting`] unless `elements` is even and ≥ 2 (a node at the midpoint).
pub fn fe_slider_crank(elements: usize) -> Result<ModelDescription, FlexError> {
    if elements < 2 || !elements.is_multiple_of(2) {
        return Err(FlexError::InvalidSetting {
            name: "elements",
            value: elements as f64,
            reason: "must be even and >= 2 (a node at the rod's midpoint)",
        });
    }
    let v_phi2 = CRANK_INITIAL[8];
    let crank = Body::Rigid(RigidBody {
        name: "crank".into(),
        mass: M1,
        inertia: J1,
        position: [0.0, 0.0],
        angle: 0.0,
        velocity: [0.0, 0.0],
        angular_velocity: OMEGA,
    });
    let rod = Body::Flexible(FlexibleBody {
        name: "rod".into(),
        beam: StraightBeam {
            length: L2,
            elements,
            section: BeamSection::rectangle(E, NU, RHO, B, H),
        },
        reference: ReferenceConditions::Chord {
            first: 0,
            last: elements,
        },
        reduction: Reduction::None,
        geometric_stiffening: false,
        stiffness_damping: 0.0,
        position: [L1, 0.0],
        angle: 0.0,
        velocity: [0.0, L1 * OMEGA],
        angular_velocity: v_phi2,
    });
    let slider = Body::Rigid(RigidBody {
        name: "slider".into(),
        mass: M3,
        inertia: M3 * 1e-4,
        // on the joint with the initial tip displacement (as in `ModalSliderCrank::initial_state`)
        position: [L1 + L2 + CRANK_INITIAL[6], 0.0],
        angle: 0.0,
        velocity: [CRANK_INITIAL[9], 0.0],
        angular_velocity: 0.0,
    });
    let c = |name: &str, kind| Constraint {
        name: name.into(),
        kind,
    };
    let constraints = vec![
        c(
            "crank pivot",
            ConstraintKind::Revolute {
                a: Marker::ground(0.0, 0.0),
                b: Marker::local(0, 0.0, 0.0),
            },
        ),
        c(
            "crank drive",
            ConstraintKind::AngleDriver {
                a: Marker::ground(0.0, 0.0),
                b: Marker::local(0, 0.0, 0.0),
                function: TimeFunction::Linear {
                    slope: OMEGA,
                    offset: 0.0,
                },
            },
        ),
        c(
            "crank-rod pin",
            ConstraintKind::Revolute {
                a: Marker::local(0, L1, 0.0),
                b: Marker::node(FE_ROD, 0),
            },
        ),
        c(
            "rod-slider pin",
            ConstraintKind::Revolute {
                a: Marker::node(FE_ROD, elements),
                b: Marker::local(2, 0.0, 0.0),
            },
        ),
        c(
            "slider guide",
            ConstraintKind::Prismatic {
                a: Marker::ground(0.0, 0.0),
                b: Marker::local(2, 0.0, 0.0),
                axis: [1.0, 0.0],
                angle: 0.0,
            },
        ),
    ];
    Ok(ModelDescription {
        bodies: vec![crank, rod, slider],
        constraints,
        forces: vec![],
        gravity: [0.0, 0.0],
    })
}

/// The test set's initial deformation as fields along the rod, ξ = x/l₂: lateral
/// v = q₁ sin πξ + q₂ sin 2πξ, section rotation θ = v′, axial u = q₃ 4ξ(1 − ξ) + q₄ ξ(2ξ − 1);
/// from `e` = q₁…q₄ (or their rates). Returns (u, v, θ) at x.
fn test_set_fields(e: &[f64], x: f64) -> [f64; 3] {
    let xi = x / L2;
    let (s1, c1) = (PI * xi).sin_cos();
    let (s2, c2) = (2.0 * PI * xi).sin_cos();
    [
        e[2] * 4.0 * xi * (1.0 - xi) + e[3] * xi * (2.0 * xi - 1.0),
        e[0] * s1 + e[1] * s2,
        PI / L2 * (e[0] * c1 + 2.0 * e[1] * c2),
    ]
}

/// Consistent initial state of an [`fe_slider_crank`] model: the description's rigid state
/// (the test set's φ₁, φ₂, x₃ and rates) plus the test set's initial deformation and
/// deformation rate ([`CRANK_INITIAL`] q₁…q₄, q̇₁…q̇₄) interpolated at the nodes (θ = v′),
/// then made consistent by [`consistent_state`] (it moves nothing but round-off: the fields
/// satisfy the joints).
///
/// # Errors
/// [`FlexError::IndexOutOfRange`] if body [`FE_ROD`] is not a flexible body, and those of
/// [`consistent_state`].
pub fn fe_initial_state(model: &Model) -> Result<State, FlexError> {
    let (mut q, mut v) = model.initial_state();
    let range = model.body_coordinates(FE_ROD);
    let Some(Body::Flexible(rod)) = model.description.bodies.get(FE_ROD) else {
        return Err(FlexError::IndexOutOfRange {
            element: "fe_initial_state".into(),
            what: "flexible rod body",
            index: FE_ROD,
            len: model.nbody(),
        });
    };
    let nodes = rod.beam.nodes();
    let dx = rod.beam.element_length();
    let e0 = &CRANK_INITIAL[3..7];
    let e1 = &CRANK_INITIAL[10..14];
    // the elastic coordinates are nodal DOFs (no reduction): find each one's node and
    // component by probing, then set it from the fields
    let mut probe = q.clone();
    for j in range.start + 3..range.end {
        probe.rows_mut(range.start + 3, range.len() - 3).fill(0.0);
        probe[j] = 1.0;
        for node in 0..nodes {
            let Some((u, rot)) = model.node_deformation(probe.as_slice(), FE_ROD, node) else {
                continue;
            };
            let values = [u.x, u.y, rot];
            if let Some(c) = values.iter().position(|&x| x != 0.0) {
                let x = node as f64 * dx;
                q[j] = test_set_fields(e0, x)[c];
                v[j] = test_set_fields(e1, x)[c];
                break;
            }
        }
    }
    consistent_state(model, &q, &v, 0.0)
}

/// Transverse deflection of the FE rod's midpoint node in its chord frame (m).
pub fn fe_midpoint_deflection(model: &Model, q: &[f64]) -> Option<f64> {
    let Some(Body::Flexible(rod)) = model.description.bodies.get(FE_ROD) else {
        return None;
    };
    let mid = rod.beam.elements / 2;
    model.node_deformation(q, FE_ROD, mid).map(|(u, _)| u.y)
}

/// Axial displacement of the FE rod's tip node in its chord frame (m).
pub fn fe_tip_axial(model: &Model, q: &[f64]) -> Option<f64> {
    let Some(Body::Flexible(rod)) = model.description.bodies.get(FE_ROD) else {
        return None;
    };
    model
        .node_deformation(q, FE_ROD, rod.beam.elements)
        .map(|(u, _)| u.x)
}
