//! Other optimisers behind the same `Optimizer` trait reach the same optima as linkopt's
//! SQP where they converge.

use linkopt::app::bench::{solve, solve_with};
use linkopt::optim::adapters::Slsqp;
use linkopt::optim::{Optimizer, Status};
use linkopt::spec::Problem;
use std::path::Path;

#[test]
fn slsqp_reaches_the_sqp_optima_of_prob_i_and_prob_ii() {
    for name in [
        "thesis-prob1-min-tip-deflection",
        "thesis-prob2-max-beam-f1",
    ] {
        let p = Problem::from_path(Path::new(&format!("problems/{name}.toml"))).unwrap();
        let ours = solve(&p).unwrap();
        let slsqp = Slsqp::default();
        assert_eq!(slsqp.name(), "slsqp");
        let theirs = solve_with(&p, &slsqp).unwrap();
        assert_eq!(ours.status, Status::Converged, "{name}");
        assert_eq!(theirs.status, Status::Converged, "{name}");
        let gap = (ours.objective - theirs.objective) / theirs.objective.abs();
        assert!(
            gap.abs() <= 1e-6,
            "{name}: {} vs {}",
            ours.objective,
            theirs.objective
        );
        // The mass equality, given to SLSQP as two inequalities, holds.
        assert!(
            theirs.max_violation <= 1e-8,
            "{name}: {}",
            theirs.max_violation
        );
        assert!(theirs.effort.evaluations > 0 && theirs.effort.gradient_evaluations > 0);
    }
}

#[test]
fn cobyla_reaches_the_sqp_optimum_of_prob_i_without_gradients() {
    use linkopt::optim::adapters::Cobyla;
    let p = Problem::from_path(Path::new("problems/thesis-prob1-min-tip-deflection.toml")).unwrap();
    let ours = solve(&p).unwrap();
    let cobyla = Cobyla::default();
    assert_eq!(cobyla.name(), "cobyla");
    let theirs = solve_with(&p, &cobyla).unwrap();
    // Derivative-free: no gradient is ever asked for; about 1500 evaluations reach the
    // optimum the SQP certifies (measured: 1468, relative gap 1e-14).
    assert_eq!(theirs.effort.gradient_evaluations, 0);
    assert_eq!(theirs.status, linkopt::optim::Status::Converged);
    let gap = (theirs.objective - ours.objective) / ours.objective.abs();
    assert!(
        gap.abs() <= 1e-8,
        "{} vs {}",
        theirs.objective,
        ours.objective
    );
    assert!(theirs.max_violation <= 1e-6, "{}", theirs.max_violation);
}
