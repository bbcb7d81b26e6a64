//! IPOPT behind the `ipopt` feature (`IPOPT_NO_PKG_CONFIG=1 cargo test --release --features
//! ipopt --test ipopt`; `.ci/run` runs it where the system's IPOPT can be installed).
#![cfg(feature = "ipopt")]

use linkopt::app::bench::{solve, solve_with};
use linkopt::optim::adapters::ipopt::IpoptSolver;
use linkopt::optim::Status;
use linkopt::spec::Problem;
use std::path::Path;

fn problem(name: &str) -> Problem {
    Problem::from_path(Path::new(&format!("problems/{name}.toml"))).unwrap()
}

/// IPOPT's optimum against linkopt's SQP's on `name`: converged, feasible, the same value.
fn reaches_the_sqp_optimum(name: &str) {
    let p = problem(name);
    let ours = solve(&p).unwrap();
    let r = solve_with(&p, &IpoptSolver::default()).unwrap();
    let gap = (r.objective - ours.objective) / ours.objective.abs();
    println!(
        "{name}: {:?}, gap {gap:e}, violation {:e}, {} iterations, {} evaluations",
        r.status, r.max_violation, r.effort.iterations, r.effort.evaluations
    );
    assert_eq!(r.status, Status::Converged, "{name}");
    assert!(r.effort.iterations > 0, "{name}: no iteration counted");
    assert!(gap.abs() < 1e-6, "{name}: gap {gap:e}");
    assert!(
        r.max_violation < 1e-6,
        "{name}: violation {:e}",
        r.max_violation
    );
}

#[test]
fn ipopt_reaches_svanbergs_optimum_with_inequalities() {
    reaches_the_sqp_optimum("svanberg-cantilever-5");
}

#[test]
fn ipopt_reaches_prob_i_with_its_mass_equality() {
    reaches_the_sqp_optimum("thesis-prob1-min-tip-deflection");
}

#[test]
fn ipopt_reaches_the_frequency_optimum() {
    reaches_the_sqp_optimum("thesis-prob2-max-beam-f1");
}

#[test]
fn bench_runs_ipopt() {
    let dir = std::env::temp_dir().join(format!("linkopt-ipopt-{}", std::process::id()));
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_linkopt"))
        .args([
            "bench",
            "problems/svanberg-cantilever-5.toml",
            "--solvers",
            "sqp,ipopt",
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
    let row = csv
        .lines()
        .find(|l| l.starts_with("ipopt,"))
        .unwrap_or_else(|| panic!("no ipopt row: {csv}"));
    assert!(row.contains(",converged,"), "{row}");
    std::fs::remove_dir_all(&dir).unwrap();
}
