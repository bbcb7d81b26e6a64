//! NLopt's SLSQP, MMA and CCSAQ behind the `nlopt` feature (`cargo test --release
//! --features nlopt`; `.ci/run` runs it where cmake can be installed).
#![cfg(feature = "nlopt")]

use linkopt::app::bench::{solve, solve_with};
use linkopt::optim::adapters::nlopt::{NloptMethod, NloptSolver};
use linkopt::optim::Status;
use linkopt::spec::Problem;
use std::path::Path;

fn problem(name: &str) -> Problem {
    Problem::from_path(Path::new(&format!("problems/{name}.toml"))).unwrap()
}

#[test]
fn nlopt_methods_reach_svanbergs_optimum() {
    // An inequality-constrained problem: MMA's own test case.
    let p = problem("svanberg-cantilever-5");
    let ours = solve(&p).unwrap();
    for method in [NloptMethod::Slsqp, NloptMethod::Mma, NloptMethod::Ccsaq] {
        let r = solve_with(&p, &NloptSolver::new(method)).unwrap();
        let gap = (r.objective - ours.objective) / ours.objective.abs();
        println!(
            "{method:?}: {:?}, gap {gap:e}, {} evaluations",
            r.status, r.effort.evaluations
        );
        assert!(
            matches!(r.status, Status::Converged | Status::MaxIterations),
            "{method:?}"
        );
        assert!(
            gap.abs() < 1e-6 && r.max_violation < 1e-6,
            "{method:?}: gap {gap:e}"
        );
    }
}

#[test]
fn nlopt_slsqp_reaches_prob_i_with_its_mass_equality() {
    let p = problem("thesis-prob1-min-tip-deflection");
    let ours = solve(&p).unwrap();
    let r = solve_with(&p, &NloptSolver::new(NloptMethod::Slsqp)).unwrap();
    let gap = (r.objective - ours.objective) / ours.objective.abs();
    assert_eq!(r.status, Status::Converged);
    assert!(gap.abs() < 1e-6, "gap {gap:e}");
}

#[test]
fn bench_runs_the_nlopt_solvers() {
    let dir = std::env::temp_dir().join(format!("linkopt-nlopt-{}", std::process::id()));
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_linkopt"))
        .args([
            "bench",
            "problems/svanberg-cantilever-5.toml",
            "--solvers",
            "sqp,nlopt-slsqp,nlopt-mma,nlopt-ccsaq",
            "--repeat",
            "1",
            "--out",
        ])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let csv = std::fs::read_to_string(dir.join("bench.csv")).unwrap();
    for s in ["nlopt-slsqp", "nlopt-mma", "nlopt-ccsaq"] {
        assert!(csv.contains(s), "{csv}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
