//! Timoshenko element against closed forms: static tip deflection with shear, cantilever
//! natural frequencies (Euler–Bernoulli βL and the exact Timoshenko clamped–free solution).
#![allow(clippy::print_stderr)]

use flexbody::beam::{BeamSection, StraightBeam, free_vibration};
use nalgebra::{DVector, Matrix4};

/// Tip load P along local y (and z) on a cantilever: δ = PL³/3EI + PL/κGA. The
/// interdependent-interpolation element is nodally exact, so any mesh gives machine
/// precision; the check covers slender (L/h = 1000, locking-prone) to stubby (L/h = 5) beams.
#[test]
fn cantilever_tip_deflection_with_shear_no_locking() {
    for &slenderness in &[5.0, 20.0, 100.0, 1000.0] {
        for &ne in &[1usize, 2, 4, 8] {
            let h = 0.025;
            let l = slenderness * h;
            let section = BeamSection::rectangle(20.02e10, 0.3, 7800.0, 0.012, h);
            let beam = StraightBeam {
                length: l,
                elements: ne,
                section: section.clone(),
            };
            let (k, _) = beam.assemble_3d();
            let n = k.nrows();
            let free: Vec<usize> = (6..n).collect();
            let kf =
                nalgebra::DMatrix::from_fn(free.len(), free.len(), |i, j| k[(free[i], free[j])]);
            let p = 1.0;
            for (dir, i_bend, kappa) in [
                (1usize, section.iz, section.shear_factor_y),
                (2, section.iy, section.shear_factor_z),
            ] {
                let mut f = DVector::zeros(free.len());
                f[n - 6 + dir - 6] = p;
                let u = kf.clone().lu().solve(&f).expect("regular");
                let e = section.youngs_modulus;
                let exact = p * l.powi(3) / (3.0 * e * i_bend)
                    + p * l / (kappa * section.shear_modulus * section.area);
                let got = u[n - 6 + dir - 6];
                let rel = (got / exact - 1.0).abs();
                assert!(
                    rel < 1e-9,
                    "L/h {slenderness}, {ne} el, dir {dir}: {got} vs {exact} ({rel:e})"
                );
            }
        }
    }
}

/// Clamped–free bending frequencies (rad/s) of the planar assembly with the axial DOFs held,
/// i.e. pure x–y bending modes.
fn planar_bending_omegas(beam: &StraightBeam) -> Vec<f64> {
    let (k, m) = beam.assemble_planar();
    let mut fixed = vec![0, 1, 2];
    fixed.extend((1..beam.nodes()).map(|i| 3 * i));
    free_vibration(&k, &m, &fixed).expect("modal").0
}

/// Slender beam (L/h = 1000): Euler–Bernoulli βL = 1.8751041, 4.6940911, 7.8547574; the
/// first three modes within 0.1 % with 20 elements (shear and rotary inertia contribute
/// < 1e-5 here).
#[test]
fn slender_cantilever_matches_euler_bernoulli() {
    let h = 0.01;
    let section = BeamSection::rectangle(2.1e11, 0.3, 7850.0, 0.02, h);
    let beam = StraightBeam {
        length: 1000.0 * h,
        elements: 20,
        section: section.clone(),
    };
    let om = planar_bending_omegas(&beam);
    let l = beam.length;
    let c =
        (section.youngs_modulus * section.iz / (section.density * section.area * l.powi(4))).sqrt();
    for (i, bl) in [
        1.875_104_068_711_961,
        4.694_091_132_974_175,
        7.854_757_438_237_613,
    ]
    .iter()
    .enumerate()
    {
        let exact = bl * bl * c;
        let rel = (om[i] / exact - 1.0).abs();
        eprintln!("EB mode {}: {} vs {} rad/s ({rel:e})", i + 1, om[i], exact);
        assert!(rel < 1e-3, "mode {}: {rel:e}", i + 1);
    }
}

/// Determinant of the exact clamped–free Timoshenko boundary-value problem at ω
/// (flexbody.md §2.2).
fn timoshenko_det(omega: f64, ei: f64, kga: f64, rho_a: f64, rho_i: f64, l: f64) -> f64 {
    let w2 = omega * omega;
    let (qa, qb, qc) = (
        kga * ei,
        (kga * rho_i + rho_a * ei) * w2,
        rho_a * w2 * (rho_i * w2 - kga),
    );
    let disc = (qb * qb - 4.0 * qa * qc).sqrt();
    let a = ((-qb + disc) / (2.0 * qa)).sqrt();
    let b = ((qb + disc) / (2.0 * qa)).sqrt();
    let c = rho_a * w2 / kga;
    let (aa, ab) = ((a * a + c) / a, (c - b * b) / b);
    let (ch, sh, co, si) = ((a * l).cosh(), (a * l).sinh(), (b * l).cos(), (b * l).sin());
    // W = A1 cosh + A2 sinh + A3 cos + A4 sin; ψ = aa (A1 sinh + A2 cosh) + ab (A3 sin − A4 cos)
    let psi_l = [aa * sh, aa * ch, ab * si, -ab * co];
    let m = Matrix4::new(
        1.0,
        0.0,
        1.0,
        0.0, //
        0.0,
        aa,
        0.0,
        -ab, //
        aa * a * ch,
        aa * a * sh,
        ab * b * co,
        ab * b * si, //
        a * sh - psi_l[0],
        a * ch - psi_l[1],
        -b * si - psi_l[2],
        b * co - psi_l[3],
    );
    m.determinant() / (ch * ch)
}

/// Roots of the exact determinant near the Euler–Bernoulli frequencies (scan + bisection).
fn timoshenko_exact(n: usize, ei: f64, kga: f64, rho_a: f64, rho_i: f64, l: f64) -> Vec<f64> {
    let c = (ei / (rho_a * l.powi(4))).sqrt();
    let bl = [
        1.875_104_068_711_961,
        4.694_091_132_974_175,
        7.854_757_438_237_613,
        10.995_540_734_875_467,
    ];
    let f = |w: f64| timoshenko_det(w, ei, kga, rho_a, rho_i, l);
    let mut roots = Vec::new();
    for b in bl.iter().take(n) {
        let eb = b * b * c;
        let (mut lo, mut hi) = (0.0, 0.0);
        let steps = 4000;
        let mut prev = (0.6 * eb, f(0.6 * eb));
        for s in 1..=steps {
            let w = 0.6 * eb + 0.4 * eb * 1.0001 * f64::from(s) / f64::from(steps);
            let v = f(w);
            if v.signum() != prev.1.signum() {
                (lo, hi) = (prev.0, w);
            }
            prev = (w, v);
        }
        assert!(hi > 0.0, "no root below EB mode");
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if f(mid).signum() == f(lo).signum() {
                lo = mid
            } else {
                hi = mid
            }
        }
        roots.push(0.5 * (lo + hi));
    }
    roots
}

/// Target link of the study (E = 0.7e11 Pa, d = 14 mm, ρ = 2700, ν = 0.33, κ = 0.8886):
/// FE modes 1–4 against the exact Timoshenko solution (≤ 0.1 % with 40 elements), and the
/// exact solution against the tabulated values of flexbody.md §2.2 (5 digits), including the
/// shear effect −4…−8 % on modes 3–4 of the 0.2 m link.
#[test]
fn stubby_link_matches_exact_timoshenko() {
    let section = BeamSection::circle(0.7e11, 0.33, 2700.0, 0.014);
    let ei = section.youngs_modulus * section.iz;
    let kga = section.shear_factor_y * section.shear_modulus * section.area;
    let (rho_a, rho_i) = (section.density * section.area, section.density * section.iz);
    let table: [(f64, &[f64], &[f64]); 2] = [
        (
            0.20,
            &[248.61, 1532.40, 4183.47, 7921.20],
            &[249.31, 1562.42, 4374.83, 8572.91],
        ),
        (
            0.65,
            &[23.597, 147.65, 412.35, 805.02],
            &[23.604, 147.92, 414.19, 811.64],
        ),
    ];
    for (l, timo_hz, eb_hz) in table {
        let exact = timoshenko_exact(4, ei, kga, rho_a, rho_i, l);
        let beam = StraightBeam {
            length: l,
            elements: 40,
            section: section.clone(),
        };
        let om = planar_bending_omegas(&beam);
        for i in 0..4 {
            let f_exact = exact[i] / std::f64::consts::TAU;
            let f_fe = om[i] / std::f64::consts::TAU;
            eprintln!(
                "L {l}: mode {} FE {f_fe:.3} Hz, exact {f_exact:.3} Hz, table {} Hz",
                i + 1,
                timo_hz[i]
            );
            assert!(
                (f_exact / timo_hz[i] - 1.0).abs() < 1e-4,
                "exact vs table mode {}",
                i + 1
            );
            assert!(
                (f_fe / f_exact - 1.0).abs() < 1e-3,
                "FE vs exact mode {}",
                i + 1
            );
        }
        if l < 0.3 {
            // shear + rotary inertia lower modes 3–4 of the short link by 4–8 % vs EB
            let r3 = exact[2] / std::f64::consts::TAU / eb_hz[2];
            let r4 = exact[3] / std::f64::consts::TAU / eb_hz[3];
            assert!(
                (0.95..0.97).contains(&r3) && (0.91..0.94).contains(&r4),
                "{r3} {r4}"
            );
        }
    }
}
