//! Floating-frame flexible bodies: shape integrals, static deflection, energy conservation,
//! modal reduction, spin-up beam stiffening, and the Exudyn flexible-pendulum cross-check.
#![allow(clippy::print_stderr)]

use flexbody::beam::{BeamSection, StraightBeam};
use flexbody::{
    Body, Constraint, ConstraintKind, Data, FlexibleBody, GeneralizedAlpha, Marker, Model,
    ModelDescription, Reduction, ReferenceConditions, Solution, TimeFunction, consistent_state,
    simulate,
};

/// ρA = 1 kg/m, ρI = 5e-5 kg m, EI = 50 N m², EA = 1e6 N, κGA = 3.333e5 N, L = 1 m.
fn pendulum_beam(elements: usize) -> StraightBeam {
    StraightBeam {
        length: 1.0,
        elements,
        section: BeamSection {
            youngs_modulus: 1e9,
            shear_modulus: 4e8,
            density: 1000.0,
            area: 1e-3,
            iy: 5e-8,
            iz: 5e-8,
            torsion_constant: 1e-7,
            shear_factor_y: 5.0 / 6.0,
            shear_factor_z: 5.0 / 6.0,
        },
    }
}

fn flexible(
    name: &str,
    beam: StraightBeam,
    reduction: Reduction,
    stiffening: bool,
) -> FlexibleBody {
    FlexibleBody {
        name: name.into(),
        beam,
        reference: ReferenceConditions::Clamped { node: 0 },
        reduction,
        geometric_stiffening: stiffening,
        stiffness_damping: 0.0,
        position: [0.0, 0.0],
        angle: 0.0,
        velocity: [0.0, 0.0],
        angular_velocity: 0.0,
    }
}

fn flexible_pendulum(reduction: Reduction) -> ModelDescription {
    flexible_pendulum_with(reduction, true)
}

fn flexible_pendulum_with(reduction: Reduction, stiffening: bool) -> ModelDescription {
    ModelDescription {
        bodies: vec![Body::Flexible(flexible(
            "beam",
            pendulum_beam(10),
            reduction,
            stiffening,
        ))],
        constraints: vec![Constraint {
            name: "pin".into(),
            kind: ConstraintKind::Revolute {
                a: Marker::ground(0.0, 0.0),
                b: Marker::node(0, 0),
            },
        }],
        forces: vec![],
        gravity: [0.0, -9.81],
    }
}

fn run(d: ModelDescription, h: f64, rho: f64, t_end: f64) -> (Model, Solution) {
    let model = Model::new(d).unwrap();
    let (q, v) = model.initial_state();
    let s0 = consistent_state(&model, &q, &v, 0.0).unwrap();
    let sol = simulate(&model, &GeneralizedAlpha::new(h, rho), &s0, t_end).unwrap();
    (model, sol)
}

fn tip(model: &Model, q: &[f64], body: usize, node: usize) -> nalgebra::Vector2<f64> {
    model.marker_pose(q, &Marker::node(body, node)).0
}

/// The bench fixture `flexible_pendulum.model.json` is this test model (serde format check).
#[test]
fn json_fixture_is_the_test_model() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../assets/reference/flexbody/flexible_pendulum.model.json"
    );
    let d: ModelDescription =
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    assert_eq!(d, flexible_pendulum(Reduction::None));
}

/// Undeformed FFRF inertia equals the rigid beam's: m = ρAL, first moment ρAL²/2,
/// ∫ρ x² + ρI = ρAL³/3 + ρI·L about the frame origin.
#[test]
fn shape_integrals_match_rigid_beam() {
    let model = Model::new(flexible_pendulum(Reduction::None)).unwrap();
    let mut data = Data::new(&model);
    let (q, _) = model.initial_state();
    model.mass_matrix(q.as_slice(), &mut data);
    let m = &data.mass_matrix;
    let close = |a: f64, b: f64| (a - b).abs() < 1e-12 * b.abs().max(1.0);
    assert!(close(m[(0, 0)], 1.0) && close(m[(1, 1)], 1.0));
    assert!(close(m[(1, 2)], 0.5) && m[(0, 2)].abs() < 1e-15);
    assert!(close(m[(2, 2)], 1.0 / 3.0 + 5e-5), "{}", m[(2, 2)]);
    // symmetric
    assert!((m - m.transpose()).amax() < 1e-15);
}

/// Small vibration of the pinned FFRF beam (no gravity) about rest: the linearised system
/// (M from the model, K = −∂Q/∂q by central differences, pin via the frame DOFs) must have the
/// pinned–free beam frequencies, βL = 3.9266023, 7.0685828, 10.2101761 — a check of the
/// rigid–elastic coupling blocks M_θf and of M_ff against a closed form (Euler–Bernoulli;
/// the section is made shear-rigid with ρI/ρA = 5e-6 m², so Timoshenko effects are ≈ −4e-5),
/// within 1e-3 with 10 elements (observed −5.3e-5, −1.3e-5, +3.7e-4).
#[test]
fn pinned_ffrf_beam_has_pinned_free_frequencies() {
    let mut d = flexible_pendulum(Reduction::None);
    d.gravity = [0.0, 0.0];
    // same EI and ρA, but shear-rigid and with negligible rotary inertia
    if let Body::Flexible(b) = &mut d.bodies[0] {
        b.beam.section.area = 1e-2;
        b.beam.section.density = 100.0;
        b.beam.section.shear_modulus = 4e10;
    }
    let model = Model::new(d).unwrap();
    let mut data = Data::new(&model);
    let (q, v) = model.initial_state();
    model.mass_matrix(q.as_slice(), &mut data);
    let n = model.nq;
    // the pin removes R_x, R_y (node 0 is the frame origin): keep θ and q_f
    let keep: Vec<usize> = (2..n).collect();
    let m = nalgebra::DMatrix::from_fn(keep.len(), keep.len(), |i, j| {
        data.mass_matrix[(keep[i], keep[j])]
    });
    let mut k = nalgebra::DMatrix::zeros(keep.len(), keep.len());
    for (j, &c) in keep.iter().enumerate() {
        let h = 1e-7;
        let mut qp = q.clone();
        qp[c] += h;
        model.generalized_forces(qp.as_slice(), v.as_slice(), 0.0, &mut data);
        let fp = data.forces.clone();
        qp[c] -= 2.0 * h;
        model.generalized_forces(qp.as_slice(), v.as_slice(), 0.0, &mut data);
        for (i, &r) in keep.iter().enumerate() {
            k[(i, j)] = -(fp[r] - data.forces[r]) / (2.0 * h);
        }
    }
    let k = (&k + k.transpose()) * 0.5;
    // θ has no stiffness: add a tiny shift to keep the pencil definite, then remove it
    let shift = 1.0;
    let (om, _) = flexbody::beam::free_vibration(&(k + &m * shift), &m, &[]).unwrap();
    let om: Vec<f64> = om.iter().map(|w| (w * w - shift).max(0.0).sqrt()).collect();
    let c = (50.0_f64 / 1.0).sqrt();
    assert!(om[0] < 1e-3, "rigid rotation mode {}", om[0]);
    for (i, bl) in [
        3.926_602_312_047_919,
        7.068_582_745_628_732,
        10.210_176_122_813_031,
    ]
    .iter()
    .enumerate()
    {
        let exact = bl * bl * c;
        eprintln!("pinned-free mode {}: {} vs {exact} rad/s", i + 1, om[i + 1]);
        // FE frequencies converge from above; 10 elements give < 1e-3 up to the third mode
        assert!(
            om[i + 1] > exact * (1.0 - 1e-4),
            "mode {} below the exact value",
            i + 1
        );
        assert!(
            (om[i + 1] / exact - 1.0).abs() < 1e-3,
            "mode {}: {} vs {exact}",
            i + 1,
            om[i + 1]
        );
    }
}

/// Cantilever clamped to ground (fixed joint at node 0), gravity, stiffness-proportional
/// damping: settles at the Timoshenko static tip deflection qL⁴/8EI + qL²/2κGA (the
/// interdependent element with consistent loads is nodally exact).
#[test]
fn ffrf_cantilever_settles_at_static_deflection() {
    let mut body = flexible("cantilever", pendulum_beam(4), Reduction::None, false);
    body.stiffness_damping = 0.08; // ζ ≈ 1 on the first mode (ω₁ ≈ 25 rad/s)
    let d = ModelDescription {
        bodies: vec![Body::Flexible(body)],
        constraints: vec![Constraint {
            name: "clamp".into(),
            kind: ConstraintKind::Fixed {
                a: Marker::ground(0.0, 0.0),
                b: Marker::node(0, 0),
                angle: 0.0,
            },
        }],
        forces: vec![],
        gravity: [0.0, -9.81],
    };
    let (model, sol) = run(d, 1e-2, 0.0, 3.0);
    let q = &sol.samples.last().unwrap().q;
    let w = 9.81 * 1.0;
    let exact = -(w / (8.0 * 50.0) + w / (2.0 * 1e6 / 3.0));
    let got = tip(&model, q.as_slice(), 0, 4).y;
    eprintln!("static tip {got} vs {exact}");
    assert!((got / exact - 1.0).abs() < 1e-6, "{got} vs {exact}");
}

/// Undamped, unforced-but-gravity flexible pendulum with ρ∞ = 1: total energy constant to
/// integrator accuracy (relative to m g L/2) over 1 s, constraints exact.
#[test]
fn flexible_pendulum_conserves_energy() {
    let (_, sol) = run(flexible_pendulum(Reduction::None), 5e-4, 1.0, 1.0);
    let e0 = sol.samples[0].energy.total();
    let scale = 9.81 * 0.5;
    let drift = sol
        .samples
        .iter()
        .map(|s| (s.energy.total() - e0).abs())
        .fold(0.0, f64::max)
        / scale;
    let strain = sol
        .samples
        .iter()
        .map(|s| s.energy.strain)
        .fold(0.0, f64::max);
    let cmax = sol.max_residuals().0;
    eprintln!(
        "energy drift {drift:e}, max strain energy {strain:e} J, |C| {cmax:e}, {:?}",
        sol.stats
    );
    assert!(strain > 1e-3, "the beam must actually deform");
    assert!(drift < 1e-4, "{drift:e}");
    assert!(cmax < 1e-10);
}

fn exudyn_fixture(file: &str) -> Vec<[f64; 3]> {
    let path = format!(
        "{}/../../assets/reference/flexbody/{file}",
        env!("CARGO_MANIFEST_DIR")
    );
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with('t'))
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            [v[0], v[1], v[2]]
        })
        .collect()
}

/// Linear interpolation of the tip trajectory at time t.
fn tip_at(model: &Model, sol: &Solution, t: f64) -> nalgebra::Vector2<f64> {
    let k = sol
        .samples
        .partition_point(|s| s.t < t)
        .clamp(1, sol.samples.len() - 1);
    let (a, b) = (&sol.samples[k - 1], &sol.samples[k]);
    let s = ((t - a.t) / (b.t - a.t)).clamp(0.0, 1.0);
    tip(model, a.q.as_slice(), 0, 10) * (1.0 - s) + tip(model, b.q.as_slice(), 0, 10) * s
}

/// Same flexible pendulum (10 elements, h = 5e-4, ρ∞ = 0.9) as Exudyn's geometrically exact
/// 2-D beam (`scripts/reference/flexbody_exudyn_pendulum.py`): tip trajectory within 1 % of
/// L over 1 s (observed 0.2 %). The elastic deflection itself (≈ 5 mm peak) differs more,
/// because the elements differ (FFRF interdependent-interpolation Timoshenko vs. Exudyn's
/// linear geometrically exact element, whose bending frequencies are ~1 % off with 10
/// elements, so the 17 Hz elastic oscillation drifts in phase): within 10 % of the peak
/// over the first 0.2 s.
#[test]
fn flexible_pendulum_matches_exudyn() {
    let (model, sol) = run(flexible_pendulum(Reduction::None), 5e-4, 0.9, 1.0);
    let (max_err, max_def, max_def_err, early_def_err) = compare_with_exudyn(
        &model,
        &sol,
        &exudyn_fixture("exudyn_flexible_pendulum.csv"),
    );
    let (err40, _, def_err40, early40) = compare_with_exudyn(
        &model,
        &sol,
        &exudyn_fixture("exudyn_flexible_pendulum_40el.csv"),
    );
    eprintln!(
        "max tip distance to Exudyn {max_err:e} m (L = 1 m); deflection peak {max_def:e}, max diff {max_def_err:e} (t <= 0.2 s: {early_def_err:e}); Exudyn 40 el / h 2.5e-4: tip {err40:e}, deflection {def_err40:e} (t <= 0.2 s: {early40:e})"
    );
    assert!(max_def > 4e-3, "the beam must deform visibly");
    assert!(max_err < 1e-2, "{max_err}");
    assert!(
        early_def_err < 0.1 * max_def,
        "{early_def_err} vs {max_def}"
    );
}

/// (max tip distance, deflection peak, max deflection difference, same for t ≤ 0.2 s).
fn compare_with_exudyn(
    model: &Model,
    sol: &Solution,
    fixture: &[[f64; 3]],
) -> (f64, f64, f64, f64) {
    let mut max_err: f64 = 0.0;
    let mut max_def: f64 = 0.0;
    let mut max_def_err: f64 = 0.0;
    let mut early_def_err: f64 = 0.0;
    for row in fixture {
        let ours = tip_at(model, sol, row[0]);
        let theirs = nalgebra::Vector2::new(row[1], row[2]);
        max_err = max_err.max((ours - theirs).norm());
        // deflection = tip minus where the undeformed beam along the frame axis would be
        let k = sol
            .samples
            .partition_point(|s| s.t < row[0])
            .min(sol.samples.len() - 1);
        let th = sol.samples[k].q[2];
        let axis = nalgebra::Vector2::new(th.cos(), th.sin());
        let n = nalgebra::Vector2::new(-th.sin(), th.cos());
        let d_ours = n.dot(&(ours - axis));
        let d_theirs = n.dot(&(theirs - axis));
        max_def = max_def.max(d_ours.abs());
        max_def_err = max_def_err.max((d_ours - d_theirs).abs());
        if row[0] <= 0.2 {
            early_def_err = early_def_err.max((d_ours - d_theirs).abs());
        }
    }
    (max_err, max_def, max_def_err, early_def_err)
}

/// Modal reduction of the linear FFRF model: 6 clamped–free modes, and Craig–Bampton (tip
/// node interface + 4 modes), reproduce the full-FE tip deformation of the flexible pendulum
/// within 2 % of its peak (the truncated modes carry the rest).
#[test]
fn modal_reduction_reproduces_full_model() {
    let (model, full) = run(
        flexible_pendulum_with(Reduction::None, false),
        1e-3,
        0.9,
        0.6,
    );
    for red in [
        Reduction::Modes { count: 6 },
        Reduction::CraigBampton {
            interface: vec![10],
            count: 4,
        },
    ] {
        let (m2, sol) = run(flexible_pendulum_with(red.clone(), false), 1e-3, 0.9, 0.6);
        let mut err: f64 = 0.0;
        let mut peak: f64 = 0.0;
        for (a, b) in full.samples.iter().zip(&sol.samples) {
            let ua = model.node_deformation(a.q.as_slice(), 0, 10).unwrap().0;
            let ub = m2.node_deformation(b.q.as_slice(), 0, 10).unwrap().0;
            err = err.max((ua - ub).norm());
            peak = peak.max(ua.norm());
        }
        eprintln!(
            "{red:?}: nq {} vs {}, max tip deformation diff {err:e} (peak {peak:e})",
            m2.nq, model.nq
        );
        assert!(err < 2e-2 * peak, "{red:?}: {err} vs {peak}");
    }
}

fn spin_up(stiffening: bool) -> ModelDescription {
    // Kane, Ryan & Banerjee 1987 / Simo & Vu-Quoc 1986: EI = 1.4e4, EA = 2.8e7, ρA = 1.2,
    // ρI = 6e-4, GA = 1e7, L = 10 m.
    let beam = StraightBeam {
        length: 10.0,
        elements: 5,
        section: BeamSection {
            youngs_modulus: 7e10,
            shear_modulus: 2.5e10,
            density: 3000.0,
            area: 4e-4,
            iy: 2e-7,
            iz: 2e-7,
            torsion_constant: 4e-7,
            shear_factor_y: 1.0,
            shear_factor_z: 1.0,
        },
    };
    ModelDescription {
        bodies: vec![Body::Flexible(flexible(
            "arm",
            beam,
            Reduction::None,
            stiffening,
        ))],
        constraints: vec![
            Constraint {
                name: "hub".into(),
                kind: ConstraintKind::Revolute {
                    a: Marker::ground(0.0, 0.0),
                    b: Marker::node(0, 0),
                },
            },
            Constraint {
                name: "spin-up".into(),
                kind: ConstraintKind::AngleDriver {
                    a: Marker::ground(0.0, 0.0),
                    b: Marker::node(0, 0),
                    function: TimeFunction::SpinUp {
                        final_rate: 6.0,
                        duration: 15.0,
                    },
                },
            },
        ],
        forces: vec![],
        gravity: [0.0, 0.0],
    }
}

/// Spin-up beam, Ωs = 6 rad/s, Ts = 15 s: with geometric stiffening the tip deflection in the
/// rotating frame peaks near −0.572 m at t ≈ 7 s (flexbody.md §1.3 estimate; ±10 %) and returns
/// near zero after spin-up; without it (linear FFRF) the response diverges once Ω passes the
/// first bending frequency (3.8 rad/s).
#[test]
fn spin_up_beam_needs_geometric_stiffening() {
    let (model, sol) = run(spin_up(true), 1e-2, 0.8, 20.0);
    let defl: Vec<(f64, f64)> = sol
        .samples
        .iter()
        .map(|s| {
            (
                s.t,
                model.node_deformation(s.q.as_slice(), 0, 5).unwrap().0.y,
            )
        })
        .collect();
    let (t_min, v_min) = defl
        .iter()
        .copied()
        .fold((0.0, f64::INFINITY), |a, b| if b.1 < a.1 { b } else { a });
    let late = defl
        .iter()
        .filter(|p| p.0 >= 16.0)
        .map(|p| p.1.abs())
        .fold(0.0, f64::max);
    let at = |t: f64| defl.iter().find(|p| p.0 >= t - 1e-9).unwrap().1;
    eprintln!(
        "with stiffening: min {v_min} m at {t_min} s; v(5) {} v(10) {} v(15) {}; max |v| after 16 s {late}",
        at(5.0),
        at(10.0),
        at(15.0)
    );
    assert!((v_min / -0.572 - 1.0).abs() < 0.1, "{v_min}");
    assert!((6.0..8.0).contains(&t_min), "{t_min}");
    assert!((at(5.0) / -0.469 - 1.0).abs() < 0.1 && (at(10.0) / -0.363 - 1.0).abs() < 0.1);
    assert!(late < 0.05, "{late}");

    let (model, sol) = run(spin_up(false), 1e-2, 0.8, 12.0);
    let v12 = model
        .node_deformation(sol.samples.last().unwrap().q.as_slice(), 0, 5)
        .unwrap()
        .0
        .y;
    eprintln!("without stiffening: v(12 s) = {v12} m");
    assert!(v12.abs() > 5.0, "{v12}");
}
