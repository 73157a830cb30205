//! Simeon's flexible slider-crank (Bari IVP test set problem `crank`,
//! [`flexbody::benchmarks::crank`]):
//!
//! 1. the test set's own modal model ([`ModalSliderCrank::test_set`], 7 coordinates, GGL
//!    index-2 form) through our [`Bdf`]: consistent accelerations and multipliers at t = 0
//!    against the test set's y₁₅…y₂₄, and y₁…y₇ at t = 0.1 against the test set's reference
//!    solution (`SOLN` of `crank.f`'s drivers, default `ipar = 0, 0`);
//! 2. the same mechanism with our FE Timoshenko rod ([`fe_slider_crank`]): mesh convergence,
//!    agreement with a many-mode Galerkin model of the continuum rod, and the size of its
//!    difference from the test set's 2-mode model, over t ∈ [0, 0.1].
#![allow(clippy::print_stderr)]
// the test set's values are kept with the digits it prints
#![allow(clippy::excessive_precision)]

use flexbody::benchmarks::crank::{
    CRANK_INITIAL, ModalSliderCrank, fe_initial_state, fe_midpoint_deflection, fe_slider_crank,
    fe_tip_axial,
};
use flexbody::{Bdf, Body, MechanicalSystem, Model, State, constrained_accelerations};
use nalgebra::DVector;

/// Test-set reference solution y₁…y₂₄ at t = 0.1 (index 2, ipar = 0, 0): `crank.f`'s
/// `solut`, as quoted by SciML/SciMLBenchmarks.jl `benchmarks/DAE/slider_crank.jmd` ("IVP
/// Test Set (crank.f, solut subroutine) provides reference values at t = 0.1") and a public
/// C Radau5 driver. y₁ = 15.0000000000000104 shows the index-2 drift of the run that made it.
const REFERENCE: [f64; 24] = [
    0.1500000000000104e+02,
    -0.3311734988256260e+00,
    0.1697373328427860e+00,
    0.1893192899613509e-03,
    0.2375751249879174e-04,
    -0.5323896770569702e-05,
    -0.8363313279112129e-05,
    0.1500000000000000e+03,
    0.6025346755138369e+02,
    -0.8753116326670527e+01,
    -0.3005541400289738e-01,
    -0.5500431812571696e-02,
    0.4974111734266989e-03,
    0.1105560003626645e-02,
    0.0,
    0.6488737541276957e+04,
    0.2167938629509884e+04,
    0.3391137060286523e+02,
    0.1715134772216488e+00,
    -0.1422449408912512e+01,
    0.1003946428124810e+01,
    -0.6232935833287916e+02,
    -0.1637920993367306e+03,
    0.2529857947066878e+02,
];

/// y₁…y₇ at t = 0.1 of a second circulating set (R package deTestSet's `crank`, started
/// from a 9-digit rounding of the initial rates whose velocity constraint is 1.2e-8 m/s off).
/// It differs from `solut` by 2e-6 and 4e-6 relative in y₆, y₇; reported, not asserted.
const OTHER_SET: [f64; 7] = [
    1.500000000000000e+01,
    -3.311734987910881e-01,
    1.697373326718410e-01,
    1.893192460247178e-04,
    2.375751865617931e-05,
    -5.323907988763734e-06,
    -8.363283141616840e-06,
];

/// BDF tolerances of the t = 0.1 run: rtol 1e-10 with an absolute floor of 1e-14 on
/// positions and velocities. The floor must sit well below the elastic states (|y₆| = 5.3e-6:
/// 6 digits need a global error ≲ 5e-12 after ~200 periods of the axial mode). Measured
/// minimum digits over y₁…y₇ (always in y₆ or y₇): 2.5 at (1e-6, 1e-10), 4.0 at
/// (1e-8, 1e-10), 4.9–6.8 at (1e-9, 1e-14) and 6.2–6.8 here (120 000 steps) — the global
/// error is not smooth in the settings: small changes of the start or of the iteration
/// matrix change the step sequence — and 6.6 at (3e-12, 1e-14) (435 000 steps). Tighter runs
/// stall on the round-off of the velocity constraints (ε·l₁Ω ≈ 4e-15 m/s against the elastic
/// rates' weights).
const RTOL: f64 = 1e-10;
const ATOL: f64 = 1e-14;

/// Significant correct digits of x against r: −log₁₀|x/r − 1| (the test set's SCD per
/// component; the SCD of a run is the minimum).
fn digits(x: f64, r: f64) -> f64 {
    -((x - r).abs() / r.abs()).max(1e-17).log10()
}

/// y₁…y₂₄ of the modal model from a state: q, v, q̈ (from the equations of motion) and λ.
fn test_set_vector(
    system: &ModalSliderCrank,
    t: f64,
    q: &DVector<f64>,
    v: &DVector<f64>,
) -> (DVector<f64>, DVector<f64>) {
    let mut data = system.workspace();
    constrained_accelerations(system, &mut data, q, v, t).unwrap()
}

/// The test set's initial w and λ (`init` of `crank.f`) are reproduced by our equations of
/// motion at its initial positions and velocities. They were evidently generated with the
/// exact π (the residual routine writes 3.1415927, whose 2.7e-8 relative error moves w₃, w₆,
/// w₇ by 5e-11 relative and λ₁ by 3e-6): against [`ModalSliderCrank::test_set_with_pi`] with
/// the exact π every component agrees to 1e-11 relative — round-off of the 10 × 10
/// augmented solve (condition ≈ 1e5) — with an absolute floor of 1e-18 for w₅ (q̈₂), which
/// is zero up to round-off (1.8e-20 in the test set, 2.2e-20 here).
#[test]
fn initial_accelerations_and_multipliers_match_test_set() {
    let literal = ModalSliderCrank::test_set();
    let exact = ModalSliderCrank::test_set_with_pi(std::f64::consts::PI);
    let s0 = literal.initial_state().unwrap();
    let eval = |system: &ModalSliderCrank| -> Vec<f64> {
        let (w, l) = test_set_vector(system, 0.0, &s0.q, &s0.v);
        w.iter().chain(l.iter()).copied().collect()
    };
    let (ours, ours_literal) = (eval(&exact), eval(&literal));
    for i in 0..10 {
        let reference = CRANK_INITIAL[14 + i];
        let err = (ours[i] - reference).abs();
        let tol = 1e-11 * reference.abs() + 1e-18;
        eprintln!(
            "y{}: test set {reference:+.15e} ours (exact pi) {:+.15e} |diff| {err:.2e}; with pi = 3.1415927 {:+.15e}",
            15 + i,
            ours[i],
            ours_literal[i]
        );
        assert!(err <= tol, "y{}: {err:e} > {tol:e}", 15 + i);
    }
}

/// Our BDF (variable order 1–5, GGL index-2 form) from the consistent initial values to
/// t = 0.1: y₁…y₇ to ≥ 6 significant digits (issue 10; measured 13.2 11.4 8.9 8.5 8.0 7.5
/// 6.8), and no drift from the position or velocity constraints. Rates, accelerations and
/// multipliers are reported only: the axial rates y₁₃, y₁₄ carry the undamped axial
/// vibration (ω ≈ 1.4e4 rad/s, ~200 periods), where `solut` and the deTestSet values
/// disagree with each other by 1e-3 relative.
#[test]
fn bdf_reproduces_reference_at_0_1() {
    let system = ModalSliderCrank::test_set();
    let s0 = system.initial_state().unwrap();
    let bdf = Bdf {
        max_steps: 1_000_000,
        ..Bdf::new(RTOL, ATOL)
    };
    let sol = bdf.integrate_system(&system, &s0, 0.1).unwrap();
    let last = sol.samples.last().unwrap();
    assert!((last.t - 0.1).abs() < 1e-15, "t = {}", last.t);
    let (w, lambda) = test_set_vector(&system, last.t, &last.q, &last.v);
    let y: Vec<f64> = last
        .q
        .iter()
        .chain(last.v.iter())
        .chain(w.iter())
        .chain(lambda.iter())
        .copied()
        .collect();
    eprintln!("BDF rtol {RTOL:e} atol {ATOL:e}: {:?}", sol.stats);
    for i in 0..7 {
        eprintln!(
            "y{}: digits against the deTestSet values {:.2}",
            i + 1,
            digits(y[i], OTHER_SET[i])
        );
    }
    let d: Vec<f64> = (0..24)
        .map(|i| {
            if REFERENCE[i] == 0.0 {
                17.0
            } else {
                digits(y[i], REFERENCE[i])
            }
        })
        .collect();
    for i in 0..24 {
        eprintln!(
            "y{:2} = {:+.15e} ref {:+.15e} digits {:.2}",
            i + 1,
            y[i],
            REFERENCE[i],
            d[i]
        );
    }
    for (i, &x) in d[..7].iter().enumerate() {
        assert!(x >= 6.0, "y{}: {x:.2} digits", i + 1);
    }
    // both constraint levels are equations of the GGL form, met at every step to the Newton
    // accuracy, a fraction of the weights rtol·|y| + atol: |φ₁| ≤ 15 rad, |φ̇₁| = 150 rad/s
    let (pos, vel) = sol.max_residuals();
    eprintln!("max |C| {pos:e}, max |C_q v + C_t| {vel:e}");
    assert!(pos <= RTOL * 15.0 && vel <= RTOL * 150.0, "{pos:e} {vel:e}");
}

/// History of (t, midpoint deflection, tip axial displacement, φ₂, x₃) at t = k·dt,
/// k = 0…n, from one `bdf` run with output times (the BDF interpolant between steps).
fn history<S: MechanicalSystem>(
    system: &S,
    start: &State,
    bdf: &Bdf,
    dt: f64,
    n: usize,
    observe: impl Fn(&[f64]) -> [f64; 4],
) -> (Vec<[f64; 5]>, usize) {
    let mut settings = bdf.clone();
    settings.output_times = (1..=n).map(|k| k as f64 * dt).collect();
    let sol = settings
        .integrate_system(system, start, n as f64 * dt)
        .unwrap();
    assert_eq!(sol.samples.len(), n + 1);
    let out = sol
        .samples
        .iter()
        .map(|s| {
            let o = observe(s.q.as_slice());
            [s.t, o[0], o[1], o[2], o[3]]
        })
        .collect();
    (out, sol.stats.steps)
}

/// Output interval and count of the histories over [0, 0.1] (the first bending mode's
/// period is 4.9 ms).
const DT: f64 = 1e-3;
const NOUT: usize = 100;

/// BDF settings of the history comparisons: the deflections compared are ~1e-3 m and the
/// smallest model difference asserted on is 2.5e-7 m, so rtol 1e-6 with an absolute floor of
/// 1e-9 m resolves it by two orders (the FE midpoint history moves by < 1e-9 m between
/// atol 1e-9 and 1e-10, while the finer floor costs 2.4× the time resolving the mesh's
/// axial vibrations).
fn history_bdf() -> Bdf {
    Bdf {
        max_steps: 2_000_000,
        ..Bdf::new(1e-6, 1e-9)
    }
}

fn modal_history(system: &ModalSliderCrank) -> Vec<[f64; 5]> {
    let s0 = system.initial_state().unwrap();
    let clock = std::time::Instant::now();
    let (h, steps) = history(system, &s0, &history_bdf(), DT, NOUT, |q| {
        [
            system.midpoint_deflection(q),
            system.tip_axial(q),
            q[1],
            q[2],
        ]
    });
    eprintln!(
        "modal N = {}: {steps} steps, {:.1?}",
        system.lateral_modes,
        clock.elapsed()
    );
    h
}

fn fe_history(model: &Model) -> Vec<[f64; 5]> {
    let s0 = fe_initial_state(model).unwrap();
    let slider = model.body_coordinates(2).start;
    let rod = model.body_coordinates(1).start;
    let clock = std::time::Instant::now();
    let (h, steps) = history(model, &s0, &history_bdf(), DT, NOUT, |q| {
        [
            fe_midpoint_deflection(model, q).unwrap(),
            fe_tip_axial(model, q).unwrap(),
            q[rod + 2],
            q[slider],
        ]
    });
    eprintln!(
        "FE nq = {}: {steps} steps, {:.1?}",
        model.nq,
        clock.elapsed()
    );
    h
}

/// max over the history of |a − b| in column `c`.
fn max_diff(a: &[[f64; 5]], b: &[[f64; 5]], c: usize) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x[c] - y[c]).abs())
        .fold(0.0, f64::max)
}

fn max_abs(a: &[[f64; 5]], c: usize) -> f64 {
    a.iter().map(|x| x[c].abs()).fold(0.0, f64::max)
}

/// The FE slider-crank with the rod's shear modulus raised `factor`-fold (an
/// Euler–Bernoulli–Rayleigh rod in the limit: no shear, rotary inertia kept).
fn shear_rigid(elements: usize, factor: f64) -> Model {
    let mut desc = fe_slider_crank(elements).unwrap();
    if let Body::Flexible(rod) = &mut desc.bodies[1] {
        rod.beam.section.shear_modulus *= factor;
    }
    Model::new(desc).unwrap()
}

/// The modal histories shared by the FE comparisons: (test set, 8-mode continuum, peak of
/// the test set's midpoint deflection).
fn modal_references() -> (Vec<[f64; 5]>, Vec<[f64; 5]>, f64) {
    let test_set = modal_history(&ModalSliderCrank::test_set());
    let continuum = modal_history(&ModalSliderCrank::continuum(8, true).unwrap());
    let peak = max_abs(&test_set, 1);
    (test_set, continuum, peak)
}

/// The semi-analytic continuum and our FE/FFRF rod with the same physics, over t ∈ [0, 0.1]
/// at 1 ms, in the rod's midpoint deflection v(l/2) (chord frame; the test set's
/// q₁ sin(π/2) + q₂ sin π):
///
/// * the continuum ([`ModalSliderCrank::continuum`]: N sine modes, the consistent axial mass,
///   rotary inertia) converges in N: N = 4 vs 8 differ by ≤ 1e-3 of the peak deflection
///   (measured 2.5e-4);
/// * our FE rod made shear-rigid (G × 1e4: the continuum's Euler–Bernoulli–Rayleigh physics;
///   8 elements) agrees with the 8-mode continuum to ≤ 1e-3 of the peak (measured 1.5e-4,
///   i.e. at the continuum's own modal-truncation level). This checks our FFRF coupling
///   (shape integrals, quadratic-velocity terms, joints) against the Galerkin coupling of
///   `crank.f`, which was derived independently.
#[test]
fn shear_rigid_fe_rod_matches_continuum() {
    let (_, continuum, peak) = modal_references();
    let continuum4 = modal_history(&ModalSliderCrank::continuum(4, true).unwrap());
    let modes = max_diff(&continuum, &continuum4, 1);
    let rigid = fe_history(&shear_rigid(8, 1e4));
    let gap = max_diff(&rigid, &continuum, 1);
    eprintln!(
        "peak {peak:.4e} m; continuum 8 vs 4 modes {:.2e} of peak; shear-rigid FE vs continuum {:.2e}",
        modes / peak,
        gap / peak
    );
    for k in (0..=NOUT).step_by(10) {
        eprintln!(
            "t {:.3} v_mid continuum {:+.6e} shear-rigid FE {:+.6e}",
            continuum[k][0], continuum[k][1], rigid[k][1]
        );
    }
    assert!(modes <= 1e-3 * peak, "modal convergence {modes:e}");
    assert!(gap <= 1e-3 * peak, "shear-rigid FE vs continuum {gap:e}");
}

/// Our physical FE Timoshenko rod (issue 10): the mesh converges (2 → 4 → 8 elements,
/// successive differences shrink, 4 vs 8 ≤ 1e-3 of the peak); it differs from the continuum
/// by its shear flexibility — ½(πr/l)²E/(κG) = 9e-4 on the first bending frequency, 0.11 rad
/// of phase in the free vibration over 0.1 s — held to ≤ 5e-3 of the peak (measured 3.0e-3);
/// and from the test set's own 2-mode model by ≤ 1 % of the peak (measured 3.7e-3): the test
/// set's modal truncation (continuum − test set, measured 3.9e-3) and the shear term, each a
/// few tenths of a percent.
#[test]
fn fe_rod_against_test_set_history() {
    let (test_set, continuum, peak) = modal_references();
    let truncation = max_diff(&continuum, &test_set, 1);
    let fe: Vec<Vec<[f64; 5]>> = [2, 4, 8]
        .iter()
        .map(|&e| fe_history(&Model::new(fe_slider_crank(e).unwrap()).unwrap()))
        .collect();
    let mesh = [max_diff(&fe[0], &fe[1], 1), max_diff(&fe[1], &fe[2], 1)];
    let fe_continuum = max_diff(&fe[2], &continuum, 1);
    let fe_test_set = max_diff(&fe[2], &test_set, 1);
    eprintln!(
        "peak {peak:.4e} m; continuum vs test set {:.2e} of peak; FE mesh 2-4 {:.2e}, 4-8 {:.2e}; FE 8 el vs continuum {:.2e}, vs test set {:.2e}; tip axial vs test set {:.2e} m, phi2 {:.2e} rad, x3 {:.2e} m",
        truncation / peak,
        mesh[0] / peak,
        mesh[1] / peak,
        fe_continuum / peak,
        fe_test_set / peak,
        max_diff(&fe[2], &test_set, 2),
        max_diff(&fe[2], &test_set, 3),
        max_diff(&fe[2], &test_set, 4)
    );
    for k in (0..=NOUT).step_by(10) {
        eprintln!(
            "t {:.3} v_mid test set {:+.5e} continuum {:+.5e} FE 8 el {:+.5e}",
            test_set[k][0], test_set[k][1], continuum[k][1], fe[2][k][1]
        );
    }
    assert!(mesh[1] < mesh[0] && mesh[1] <= 1e-3 * peak, "mesh {mesh:?}");
    assert!(
        fe_continuum <= 5e-3 * peak,
        "FE vs continuum {fe_continuum:e}"
    );
    assert!(fe_test_set <= 1e-2 * peak, "FE vs test set {fe_test_set:e}");
}
