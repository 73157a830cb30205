//! Two-node 3-D Timoshenko beam element: section constants, interdependent-interpolation
//! shape functions, stiffness and consistent mass, and straight-beam meshes.
//!
//! The element is the *interdependent interpolation element* (Reddy 1997; Friedman &
//! Kosmatka 1993): cubic deflection and quadratic section rotation linked through
//! φ = 12 EI / (κ G A Lₑ²). It is exact for the static nodal values of a uniform Timoshenko
//! beam and free of shear locking (φ → 0 gives the Euler–Bernoulli element). Stiffness is the
//! closed-form Przemieniecki matrix; the consistent mass (translational + rotary inertia) is
//! integrated exactly from the same shape functions with 4-point Gauss quadrature.
//!
//! Local node DOFs: `[ux, uy, uz, θx, θy, θz]`, element along local x. Bending in the x–y
//! plane uses (uy, θz) with θz = +uy′ in the Euler–Bernoulli limit; in the x–z plane
//! (uz, θy) with θy = −uz′.

use nalgebra::{DMatrix, SMatrix, SVector};
use serde::{Deserialize, Serialize};

use crate::error::{FlexError, positive};

/// 12 × 12 element matrix.
pub type ElementMatrix = SMatrix<f64, 12, 12>;

/// Gauss–Legendre points on [0, 1] and weights (4 points, exact to degree 7).
pub(crate) const GAUSS4: [(f64, f64); 4] = [
    (0.069_431_844_202_973_71, 0.173_927_422_568_726_93),
    (0.330_009_478_207_571_87, 0.326_072_577_431_273_07),
    (0.669_990_521_792_428_1, 0.326_072_577_431_273_07),
    (0.930_568_155_797_026_3, 0.173_927_422_568_726_93),
];

/// Material and cross-section constants of a uniform beam (SI units).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BeamSection {
    /// Young's modulus E (Pa).
    pub youngs_modulus: f64,
    /// Shear modulus G (Pa).
    pub shear_modulus: f64,
    /// Density ρ (kg/m³).
    pub density: f64,
    /// Cross-section area A (m²).
    pub area: f64,
    /// Second moment of area about local y, I_y (m⁴): bending in the x–z plane.
    pub iy: f64,
    /// Second moment of area about local z, I_z (m⁴): bending in the x–y plane.
    pub iz: f64,
    /// Saint-Venant torsion constant J (m⁴).
    pub torsion_constant: f64,
    /// Shear correction factor κ for shear along local y (Cowper).
    pub shear_factor_y: f64,
    /// Shear correction factor κ for shear along local z (Cowper).
    pub shear_factor_z: f64,
}

impl BeamSection {
    /// Solid rectangle b (along local z) × h (along local y), G = E / (2(1+ν)), Cowper
    /// κ = 10(1+ν)/(12+11ν), torsion constant from the Saint-Venant series (5 terms).
    pub fn rectangle(youngs_modulus: f64, poisson: f64, density: f64, b: f64, h: f64) -> Self {
        let kappa = 10.0 * (1.0 + poisson) / (12.0 + 11.0 * poisson);
        let (a, c) = if b >= h { (b, h) } else { (h, b) };
        // J = a c³ [1/3 − 0.21 (c/a)(1 − c⁴/(12 a⁴))] (Roark), accurate to ~0.5 %.
        let r = c / a;
        let torsion_constant = a * c.powi(3) * (1.0 / 3.0 - 0.21 * r * (1.0 - r.powi(4) / 12.0));
        Self {
            youngs_modulus,
            shear_modulus: youngs_modulus / (2.0 * (1.0 + poisson)),
            density,
            area: b * h,
            iy: h * b.powi(3) / 12.0,
            iz: b * h.powi(3) / 12.0,
            torsion_constant,
            shear_factor_y: kappa,
            shear_factor_z: kappa,
        }
    }

    /// Solid circle of diameter d, G = E / (2(1+ν)), Cowper κ = 6(1+ν)/(7+6ν), J = π d⁴/32.
    pub fn circle(youngs_modulus: f64, poisson: f64, density: f64, diameter: f64) -> Self {
        let kappa = 6.0 * (1.0 + poisson) / (7.0 + 6.0 * poisson);
        let i = std::f64::consts::PI * diameter.powi(4) / 64.0;
        Self {
            youngs_modulus,
            shear_modulus: youngs_modulus / (2.0 * (1.0 + poisson)),
            density,
            area: std::f64::consts::PI * diameter * diameter / 4.0,
            iy: i,
            iz: i,
            torsion_constant: 2.0 * i,
            shear_factor_y: kappa,
            shear_factor_z: kappa,
        }
    }

    /// Checks that every constant is finite and > 0; `element` names the owner in errors.
    pub fn validate(&self, element: &str) -> Result<(), FlexError> {
        positive(element, "Young's modulus E (Pa)", self.youngs_modulus)?;
        positive(element, "shear modulus G (Pa)", self.shear_modulus)?;
        positive(element, "density rho (kg/m^3)", self.density)?;
        positive(element, "section area A (m^2)", self.area)?;
        positive(element, "second moment I_y (m^4)", self.iy)?;
        positive(element, "second moment I_z (m^4)", self.iz)?;
        positive(element, "torsion constant J (m^4)", self.torsion_constant)?;
        positive(element, "shear factor kappa_y", self.shear_factor_y)?;
        positive(element, "shear factor kappa_z", self.shear_factor_z)
    }

    /// Shear parameter φ = 12 E I / (κ G A L²) of the bending plane with second moment `i`
    /// and shear factor `kappa`, for an element of length `length`.
    pub fn shear_parameter(&self, i: f64, kappa: f64, length: f64) -> f64 {
        12.0 * self.youngs_modulus * i / (kappa * self.shear_modulus * self.area * length * length)
    }
}

/// Interdependent-interpolation shape functions of one bending plane at ξ = x/L ∈ [0, 1],
/// for the DOFs (w₁, ψ₁, w₂, ψ₂) with ψ the section rotation (ψ = w′ when φ = 0).
///
/// Returns (N_w, N_w′, N_ψ, N_ψ′), derivatives with respect to x.
pub fn bending_shape(xi: f64, length: f64, phi: f64) -> ([f64; 4], [f64; 4], [f64; 4], [f64; 4]) {
    let (l, p) = (length, phi);
    let d = 1.0 / (1.0 + p);
    let (x2, x3) = (xi * xi, xi * xi * xi);
    let nw = [
        d * (2.0 * x3 - 3.0 * x2 - p * xi + 1.0 + p),
        d * l * (x3 - (2.0 + 0.5 * p) * x2 + (1.0 + 0.5 * p) * xi),
        d * (-2.0 * x3 + 3.0 * x2 + p * xi),
        d * l * (x3 - (1.0 - 0.5 * p) * x2 - 0.5 * p * xi),
    ];
    let dnw = [
        d * (6.0 * x2 - 6.0 * xi - p) / l,
        d * (3.0 * x2 - (4.0 + p) * xi + 1.0 + 0.5 * p),
        d * (-6.0 * x2 + 6.0 * xi + p) / l,
        d * (3.0 * x2 - (2.0 - p) * xi - 0.5 * p),
    ];
    let npsi = [
        6.0 * d / l * (x2 - xi),
        d * (3.0 * x2 - (4.0 + p) * xi + 1.0 + p),
        -6.0 * d / l * (x2 - xi),
        d * (3.0 * x2 - (2.0 - p) * xi),
    ];
    let dnpsi = [
        6.0 * d / (l * l) * (2.0 * xi - 1.0),
        d * (6.0 * xi - 4.0 - p) / l,
        -6.0 * d / (l * l) * (2.0 * xi - 1.0),
        d * (6.0 * xi - 2.0 + p) / l,
    ];
    (nw, dnw, npsi, dnpsi)
}

/// Closed-form 4 × 4 bending stiffness (Przemieniecki) for DOFs (w₁, ψ₁, w₂, ψ₂).
pub fn bending_stiffness(ei: f64, length: f64, phi: f64) -> SMatrix<f64, 4, 4> {
    let l = length;
    let c = ei / ((1.0 + phi) * l * l * l);
    let (a, b) = ((4.0 + phi) * l * l, (2.0 - phi) * l * l);
    SMatrix::<f64, 4, 4>::new(
        12.0,
        6.0 * l,
        -12.0,
        6.0 * l, //
        6.0 * l,
        a,
        -6.0 * l,
        b, //
        -12.0,
        -6.0 * l,
        12.0,
        -6.0 * l, //
        6.0 * l,
        b,
        -6.0 * l,
        a,
    ) * c
}

/// Consistent 4 × 4 bending mass, ∫ ρA N_wᵀN_w + ρI N_ψᵀN_ψ dx, integrated exactly.
pub fn bending_mass(rho_a: f64, rho_i: f64, length: f64, phi: f64) -> SMatrix<f64, 4, 4> {
    let mut m = SMatrix::<f64, 4, 4>::zeros();
    for &(xi, w) in &GAUSS4 {
        let (nw, _, npsi, _) = bending_shape(xi, length, phi);
        let nw = SVector::<f64, 4>::from(nw);
        let npsi = SVector::<f64, 4>::from(npsi);
        m += (nw * nw.transpose() * rho_a + npsi * npsi.transpose() * rho_i) * (w * length);
    }
    m
}

/// Indices into the 12 element DOFs of the two bending planes, with the sign that maps the
/// rotation DOF to ψ: x–y plane (uy, θz) and x–z plane (uz, −θy).
const PLANE_XY: ([usize; 4], [f64; 4]) = ([1, 5, 7, 11], [1.0, 1.0, 1.0, 1.0]);
const PLANE_XZ: ([usize; 4], [f64; 4]) = ([2, 4, 8, 10], [1.0, -1.0, 1.0, -1.0]);

fn scatter4(target: &mut ElementMatrix, block: &SMatrix<f64, 4, 4>, plane: ([usize; 4], [f64; 4])) {
    let (idx, sign) = plane;
    for i in 0..4 {
        for j in 0..4 {
            target[(idx[i], idx[j])] += sign[i] * sign[j] * block[(i, j)];
        }
    }
}

/// 12 × 12 element stiffness in local coordinates (axial, torsion, two shear-deformable
/// bending planes).
pub fn element_stiffness(section: &BeamSection, length: f64) -> ElementMatrix {
    let s = section;
    let mut k = ElementMatrix::zeros();
    let ka = s.youngs_modulus * s.area / length;
    let kt = s.shear_modulus * s.torsion_constant / length;
    for (i, j, v) in [(0, 0, ka), (6, 6, ka), (0, 6, -ka), (6, 0, -ka)] {
        k[(i, j)] += v;
    }
    for (i, j, v) in [(3, 3, kt), (9, 9, kt), (3, 9, -kt), (9, 3, -kt)] {
        k[(i, j)] += v;
    }
    let phi_y = s.shear_parameter(s.iz, s.shear_factor_y, length);
    let phi_z = s.shear_parameter(s.iy, s.shear_factor_z, length);
    scatter4(
        &mut k,
        &bending_stiffness(s.youngs_modulus * s.iz, length, phi_y),
        PLANE_XY,
    );
    scatter4(
        &mut k,
        &bending_stiffness(s.youngs_modulus * s.iy, length, phi_z),
        PLANE_XZ,
    );
    k
}

/// 12 × 12 consistent element mass in local coordinates (translational and rotary inertia,
/// polar inertia ρ(I_y + I_z) for torsion).
pub fn element_mass(section: &BeamSection, length: f64) -> ElementMatrix {
    let s = section;
    let mut m = ElementMatrix::zeros();
    let rho_a = s.density * s.area;
    let ma = rho_a * length / 6.0;
    let mt = s.density * (s.iy + s.iz) * length / 6.0;
    for (i, j) in [(0, 6), (3, 9)] {
        let c = if i == 0 { ma } else { mt };
        m[(i, i)] += 2.0 * c;
        m[(j, j)] += 2.0 * c;
        m[(i, j)] += c;
        m[(j, i)] += c;
    }
    let phi_y = s.shear_parameter(s.iz, s.shear_factor_y, length);
    let phi_z = s.shear_parameter(s.iy, s.shear_factor_z, length);
    scatter4(
        &mut m,
        &bending_mass(rho_a, s.density * s.iz, length, phi_y),
        PLANE_XY,
    );
    scatter4(
        &mut m,
        &bending_mass(rho_a, s.density * s.iy, length, phi_z),
        PLANE_XZ,
    );
    m
}

/// The in-plane (x–y) DOFs of a node among its six: (ux, uy, θz).
pub const PLANAR_NODE_DOFS: [usize; 3] = [0, 1, 5];

/// A straight uniform beam along local x from 0 to `length`, divided into `elements` equal
/// two-node Timoshenko elements (nodes 0..=elements).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StraightBeam {
    /// Beam length (m).
    pub length: f64,
    /// Number of elements (≥ 1).
    pub elements: usize,
    /// Material and section.
    pub section: BeamSection,
}

impl StraightBeam {
    /// Checks the section, the length and the element count; `element` names the beam.
    pub fn validate(&self, element: &str) -> Result<(), FlexError> {
        self.section.validate(element)?;
        positive(element, "beam length (m)", self.length)?;
        if self.elements == 0 {
            return Err(FlexError::NonPhysical {
                element: element.to_string(),
                quantity: "number of elements",
                value: 0.0,
            });
        }
        Ok(())
    }

    /// Number of nodes.
    pub fn nodes(&self) -> usize {
        self.elements + 1
    }

    /// Element length (m).
    pub fn element_length(&self) -> f64 {
        self.length / self.elements as f64
    }

    /// Assembled 3-D stiffness and mass (6 DOFs per node, node-major), unconstrained.
    pub fn assemble_3d(&self) -> (DMatrix<f64>, DMatrix<f64>) {
        let n = 6 * self.nodes();
        let le = self.element_length();
        let (ke, me) = (
            element_stiffness(&self.section, le),
            element_mass(&self.section, le),
        );
        let mut k = DMatrix::zeros(n, n);
        let mut m = DMatrix::zeros(n, n);
        for e in 0..self.elements {
            let o = 6 * e;
            for i in 0..12 {
                for j in 0..12 {
                    k[(o + i, o + j)] += ke[(i, j)];
                    m[(o + i, o + j)] += me[(i, j)];
                }
            }
        }
        (k, m)
    }

    /// Assembled planar (x–y) stiffness and mass: 3 DOFs (ux, uy, θz) per node, node-major.
    /// The same element matrices as [`Self::assemble_3d`], restricted to the plane.
    pub fn assemble_planar(&self) -> (DMatrix<f64>, DMatrix<f64>) {
        let n = 3 * self.nodes();
        let le = self.element_length();
        let (ke, me) = (
            element_stiffness(&self.section, le),
            element_mass(&self.section, le),
        );
        let local: [usize; 6] = [0, 1, 5, 6, 7, 11];
        let mut k = DMatrix::zeros(n, n);
        let mut m = DMatrix::zeros(n, n);
        for e in 0..self.elements {
            let o = 3 * e;
            for (a, &i) in local.iter().enumerate() {
                for (b, &j) in local.iter().enumerate() {
                    k[(o + a, o + b)] += ke[(i, j)];
                    m[(o + a, o + b)] += me[(i, j)];
                }
            }
        }
        (k, m)
    }
}

/// Mode shapes and circular frequencies of K x = ω² M x on the DOFs not in `fixed`.
///
/// `k`, `m`: symmetric n × n, M positive definite on the free DOFs. Returns the ω (rad/s)
/// ascending and the mass-normalised modes as columns over the *free* DOFs (in order).
pub fn free_vibration(
    k: &DMatrix<f64>,
    m: &DMatrix<f64>,
    fixed: &[usize],
) -> Result<(Vec<f64>, DMatrix<f64>), FlexError> {
    let free: Vec<usize> = (0..k.nrows()).filter(|i| !fixed.contains(i)).collect();
    let nf = free.len();
    let kf = DMatrix::from_fn(nf, nf, |i, j| k[(free[i], free[j])]);
    let mf = DMatrix::from_fn(nf, nf, |i, j| m[(free[i], free[j])]);
    let chol = mf.clone().cholesky().ok_or(FlexError::SingularMatrix {
        time: 0.0,
        context: "mass matrix not positive definite (modal analysis)",
    })?;
    let l = chol.l();
    // A = L⁻¹ K L⁻ᵀ (symmetric)
    let linv_k = l
        .solve_lower_triangular(&kf)
        .ok_or(FlexError::SingularMatrix {
            time: 0.0,
            context: "modal analysis",
        })?;
    let a = l
        .solve_lower_triangular(&linv_k.transpose())
        .ok_or(FlexError::SingularMatrix {
            time: 0.0,
            context: "modal analysis",
        })?;
    let a = (&a + a.transpose()) * 0.5;
    let eig = a.symmetric_eigen();
    let mut order: Vec<usize> = (0..nf).collect();
    order.sort_by(|&i, &j| eig.eigenvalues[i].total_cmp(&eig.eigenvalues[j]));
    let omegas = order
        .iter()
        .map(|&i| eig.eigenvalues[i].max(0.0).sqrt())
        .collect();
    let mut modes = DMatrix::zeros(nf, nf);
    let lt = l.transpose();
    for (c, &i) in order.iter().enumerate() {
        let y = eig.eigenvectors.column(i).into_owned();
        let x = lt
            .solve_upper_triangular(&y)
            .ok_or(FlexError::SingularMatrix {
                time: 0.0,
                context: "modal analysis",
            })?;
        modes.set_column(c, &x);
    }
    Ok((omegas, modes))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The quadrature stiffness ∫ EI ψ′ᵀψ′ + κGA (w′ − ψ)ᵀ(w′ − ψ) of the IIE shape
    /// functions equals the closed-form Przemieniecki matrix (independent derivation).
    #[test]
    fn bending_stiffness_matches_energy_quadrature() {
        let (ei, kga, l) = (3.0, 50.0, 0.7);
        let phi = 12.0 * ei / (kga * l * l);
        let mut kq = SMatrix::<f64, 4, 4>::zeros();
        for &(xi, w) in &GAUSS4 {
            let (_, dnw, npsi, dnpsi) = bending_shape(xi, l, phi);
            let b = SVector::<f64, 4>::from(dnpsi);
            let g = SVector::<f64, 4>::from(dnw) - SVector::<f64, 4>::from(npsi);
            kq += (b * b.transpose() * ei + g * g.transpose() * kga) * (w * l);
        }
        let kc = bending_stiffness(ei, l, phi);
        assert!((kq - kc).norm() < 1e-12 * kc.norm(), "{kq} vs {kc}");
    }

    /// Nodal interpolation: N_w(0) = (1,0,0,0), N_ψ(1) = (0,0,0,1) for any φ.
    #[test]
    fn shape_functions_interpolate_nodes() {
        for phi in [0.0, 0.3, 5.0] {
            let (nw0, _, np0, _) = bending_shape(0.0, 2.0, phi);
            let (nw1, _, np1, _) = bending_shape(1.0, 2.0, phi);
            let close =
                |a: [f64; 4], b: [f64; 4]| a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-14);
            assert!(close(nw0, [1.0, 0.0, 0.0, 0.0]) && close(np0, [0.0, 1.0, 0.0, 0.0]));
            assert!(close(nw1, [0.0, 0.0, 1.0, 0.0]) && close(np1, [0.0, 0.0, 0.0, 1.0]));
        }
    }

    /// The consistent mass integrates rigid translation to the total mass ρAL.
    #[test]
    fn mass_reproduces_rigid_translation() {
        let s = BeamSection::rectangle(2e11, 0.3, 7800.0, 0.02, 0.05);
        let l = 0.3;
        let m = element_mass(&s, l);
        for dir in 0..3 {
            let mut u = SVector::<f64, 12>::zeros();
            u[dir] = 1.0;
            u[6 + dir] = 1.0;
            let mt = (u.transpose() * m * u)[(0, 0)];
            assert!(
                (mt / (s.density * s.area * l) - 1.0).abs() < 1e-13,
                "dir {dir}: {mt}"
            );
        }
    }

    #[test]
    fn non_physical_section_is_rejected() {
        let mut s = BeamSection::circle(7e10, 0.33, 2700.0, 0.014);
        s.youngs_modulus = -1.0;
        let e = s.validate("link 1").unwrap_err();
        assert!(
            e.to_string().contains("link 1") && e.to_string().contains("-1"),
            "{e}"
        );
        let mut s = BeamSection::circle(7e10, 0.33, 2700.0, 0.014);
        s.area = 0.0;
        assert!(matches!(
            s.validate("x"),
            Err(FlexError::NonPhysical { .. })
        ));
    }
}
