//! Degenerate sizes give results or typed errors, never panics.

use optim::{
    ContactFrame, ContactModel, OptimError, ProblemBuilder, SolverSettings, SparseMatrix,
    StaticOptFrame, StaticOptModel, TensionFrame, TensionModel, TensionObjective, contact_forces,
    solve, static_optimization, tension,
};

#[test]
fn empty_problems() {
    let s = SolverSettings::default();
    let mut pb = ProblemBuilder::new(0);
    let r = solve(pb.assemble(), &s);
    assert!(r.is_ok() || r.is_err());
    // no muscles, no reserves, τ ≠ 0: nothing can produce it
    let model = StaticOptModel::new(2, 0);
    let frame = StaticOptFrame {
        moment_arms: SparseMatrix::from_dense_row_major(2, 0, &[]).unwrap(),
        active_force: vec![],
        passive_force: vec![],
        generalized_forces: vec![1.0, 0.0],
        reserve_arms: None,
    };
    let e = static_optimization(&model, &frame, &s);
    assert!(!matches!(e, Ok(ref r) if r.max_torque_error < 0.5), "{e:?}");
    // no wires: all torque goes to the slack
    let model = TensionModel::uniform(2, 0, vec![], 1.0, 1.0, 1.0);
    let frame = TensionFrame {
        moment_arms: SparseMatrix::from_dense_row_major(2, 0, &[]).unwrap(),
        tau: vec![3.0, -4.0],
        f_max: vec![],
        f_star: vec![],
    };
    let r = tension(&model, &frame, TensionObjective::Linear, &s).unwrap();
    assert!((r.objective - 7.0).abs() < 1e-6, "{}", r.objective);
    // no contact points
    let model = ContactModel::new(vec![]);
    let frame = ContactFrame {
        root_rows: vec![],
        tau_root: [0.0; 6],
    };
    assert!(matches!(
        contact_forces(&model, &frame, &s),
        Err(OptimError::Dimension { .. })
    ));
}

#[test]
fn no_rows() {
    let s = SolverSettings::default();
    // min x² − 2x, no constraints → x = 1
    let mut pb = ProblemBuilder::new(1);
    pb.add_quadratic(0, 0, 1.0).unwrap();
    pb.add_linear(0, -2.0).unwrap();
    let r = solve(pb.assemble(), &s).unwrap();
    assert!((r.x[0] - 1.0).abs() < 1e-7);
    // min x, no constraints → unbounded
    pb.reset(1);
    pb.add_linear(0, 1.0).unwrap();
    assert!(matches!(
        solve(pb.assemble(), &s),
        Err(OptimError::Unbounded { .. })
    ));
    // no variables, infeasible row 0 ≤ −1
    pb.reset(0);
    pb.less_equal([], -1.0).unwrap();
    assert!(matches!(
        solve(pb.assemble(), &s),
        Err(OptimError::Infeasible { .. })
    ));
}
