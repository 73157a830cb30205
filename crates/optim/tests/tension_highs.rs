//! The relaxed tension LP and its QP variant against HiGHS on the same instances.
//!
//! Fixture: `assets/reference/optim/tension_highs.json`, written by
//! `scripts/reference/optim_tension_highs.py` (HiGHS 1.16 via highspy). The instances are
//! rebuilt from `optim::sample::tension_instance` (a seed-free SplitMix64 recipe mirrored in
//! the script); the checksums in the fixture prove both sides built the same data. The script
//! builds the LP in the paper's sign convention (f ≤ 0) with explicit δ ≥ 0, so equal
//! objectives also check our sign mapping and the omission of the implied δ ≥ 0 rows.
//!
//! Tolerance 1e-7 relative on the objective: with clarabel's gap tolerances at 1e-10 and
//! HiGHS at feasibility 1e-10 the optimal values agree to ~1e-9 (measured ≤ 5.2e-10 on the
//! LPs, ≤ 6.5e-10 on the QPs), a ≥ 100× margin; the default settings (gap 1e-8) are
//! also asserted at 1e-7. Argmins are not compared (degenerate LPs have
//! many optimal tension vectors; an interior-point method returns the face centre, simplex a
//! vertex).

use optim::sample::tension_instance;
use optim::{SolverSettings, TensionObjective, tension};
use serde_json::Value;

fn fixture() -> Value {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../assets/reference/optim/tension_highs.json"
    );
    let text = std::fs::read_to_string(path).expect("fixture present");
    serde_json::from_str(&text).expect("valid JSON")
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

#[test]
#[allow(clippy::print_stderr)]
fn objectives_equal_highs() {
    let doc = fixture();
    let instances = doc["instances"].as_array().expect("instances");
    assert_eq!(instances.len(), 3);
    for inst in instances {
        let name = inst["name"].as_str().unwrap();
        let seed = inst["seed"].as_u64().unwrap();
        let nwire = inst["nwire"].as_u64().unwrap() as usize;
        let ndof = inst["ndof"].as_u64().unwrap() as usize;
        let (model, frame) = tension_instance(seed, nwire, ndof);
        // same instance as the script: exact counts, sums bit-identical (same order of
        // operations); allow 1e-14 relative in case of a different summation order
        let c = &inst["checksums"];
        assert_eq!(
            c["nnz"].as_u64().unwrap() as usize,
            frame.moment_arms.nzval.len(),
            "{name}"
        );
        assert_eq!(
            c["ngroups"].as_u64().unwrap() as usize,
            model.groups.len(),
            "{name}"
        );
        assert_eq!(
            c["group_rows"].as_u64().unwrap() as usize,
            model.group_rows(),
            "{name}"
        );
        let sums = [
            ("sum_arms", frame.moment_arms.nzval.iter().sum::<f64>()),
            (
                "sum_abs_arms",
                frame.moment_arms.nzval.iter().map(|v| v.abs()).sum::<f64>(),
            ),
            ("sum_tau", frame.tau.iter().sum::<f64>()),
            ("sum_f_max", frame.f_max.iter().sum::<f64>()),
            ("sum_f_star", frame.f_star.iter().sum::<f64>()),
        ];
        for (key, v) in sums {
            let r = c[key].as_f64().unwrap();
            assert!(rel(v, r) <= 1e-14, "{name} {key}: {v} vs {r}");
        }
        // tight gap (1e-10) for the 1e-7 comparison; the defaults are checked too below
        let settings = SolverSettings {
            tol_gap_abs: 1e-10,
            tol_gap_rel: 1e-10,
            ..SolverSettings::default()
        };
        let lp_default = tension(
            &model,
            &frame,
            TensionObjective::Linear,
            &SolverSettings::default(),
        )
        .unwrap();
        // iterative refinement off (the speed setting of the bench) must not change the answer
        let no_refine = SolverSettings {
            refinement_max_iter: 0,
            ..SolverSettings::default()
        };
        let lp_fast = tension(&model, &frame, TensionObjective::Linear, &no_refine).unwrap();
        let lp = tension(&model, &frame, TensionObjective::Linear, &settings).unwrap();
        let qp = tension(&model, &frame, TensionObjective::SumOfSquares, &settings).unwrap();
        let (lp_ref, qp_ref) = (
            inst["lp_objective"].as_f64().unwrap(),
            inst["qp_objective"].as_f64().unwrap(),
        );
        eprintln!(
            "{name}: LP {:.12e} vs HiGHS {lp_ref:.12e} (rel {:.2e}, {} it), QP {:.12e} vs {qp_ref:.12e} (rel {:.2e}, {} it)",
            lp.objective,
            rel(lp.objective, lp_ref),
            lp.iterations,
            qp.objective,
            rel(qp.objective, qp_ref),
            qp.iterations
        );
        eprintln!(
            "{name}: LP with default settings rel {:.2e} ({} it), without iterative refinement rel {:.2e} ({} it)",
            rel(lp_default.objective, lp_ref),
            lp_default.iterations,
            rel(lp_fast.objective, lp_ref),
            lp_fast.iterations
        );
        assert!(
            rel(lp.objective, lp_ref) <= 1e-7,
            "{name} LP {} vs HiGHS {lp_ref}",
            lp.objective
        );
        // clarabel's default relative gap 1e-8 is measured on the equilibrated data, so the
        // unscaled objective error is larger (measured ≤ 5.7e-8): still within 1e-7
        assert!(
            rel(lp_default.objective, lp_ref) <= 1e-7,
            "{name} default LP {}",
            lp_default.objective
        );
        assert!(
            rel(lp_fast.objective, lp_ref) <= 1e-7,
            "{name} LP without refinement {}",
            lp_fast.objective
        );
        assert!(
            rel(qp.objective, qp_ref) <= 1e-7,
            "{name} QP {} vs HiGHS {qp_ref}",
            qp.objective
        );
        // the reported slacks reproduce the objective (they are recomputed from f)
        let lp_terms: f64 = model
            .a_s
            .iter()
            .zip(&lp.torque_slack)
            .map(|(a, d)| a * d)
            .sum::<f64>()
            + model
                .a_f
                .iter()
                .zip(&lp.bias_slack)
                .map(|(a, d)| a * d)
                .sum::<f64>()
            + model
                .a_m
                .iter()
                .zip(&lp.group_slack)
                .map(|(a, d)| a * d)
                .sum::<f64>();
        assert!(
            rel(lp_terms, lp_ref) <= 1e-7,
            "{name}: slack objective {lp_terms} vs {lp_ref}"
        );
        // bounds hold to the solver's feasibility tolerance (1e-8 relative to f_max ≤ 3000 N)
        for (f, fm) in lp.tensions.iter().zip(&frame.f_max) {
            assert!(
                *f >= -1e-5 && *f <= fm + 1e-5,
                "{name}: f = {f}, f_max = {fm}"
            );
        }
        assert!(
            lp.kkt.max() <= 1e-7 && qp.kkt.max() <= 1e-7,
            "{name}: {:?} {:?}",
            lp.kkt,
            qp.kkt
        );
    }
}
