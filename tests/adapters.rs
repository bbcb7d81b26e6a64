//! Other optimisers behind the same `Optimizer` trait reach the same optima as linkopt's
//! SQP where they converge.

use linkopt::bench::{solve, solve_with};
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
