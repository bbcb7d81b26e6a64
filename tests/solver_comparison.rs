//! The solver comparison: the solver-independent KKT measure, Svanberg's cantilever against
//! its closed form, the augmented-Lagrangian solver, and `bench --out`.

use linkopt::app::bench::compare::{compare_solvers, BenchProblem, SolverChoice};
use linkopt::app::bench::{solve, solve_with};
use linkopt::optim::adapters::AugmentedLagrangian;
use linkopt::optim::{kkt_measure, ConstraintKind, Gradients, NlpProblem, Status, Values};
use linkopt::spec::Problem;
use std::path::Path;
use std::process::Command;

/// min (x1 − 2)² + (x2 + 1)² s.t. x1 + x2 ≤ 1, 0 ≤ x ≤ 10: optimum (1, 0) with λ = 2 on
/// the constraint and 4 on the lower bound of x2.
struct Quadratic;

impl NlpProblem for Quadratic {
    fn dimension(&self) -> usize {
        2
    }
    fn bounds(&self) -> (Vec<f64>, Vec<f64>) {
        (vec![0.0; 2], vec![10.0; 2])
    }
    fn constraint_kinds(&self) -> Vec<ConstraintKind> {
        vec![ConstraintKind::Inequality]
    }
    fn values(&mut self, x: &[f64]) -> linkopt::Result<Values> {
        Ok(Values {
            objective: (x[0] - 2.0).powi(2) + (x[1] + 1.0).powi(2),
            constraints: vec![x[0] + x[1] - 1.0],
        })
    }
    fn gradients(&mut self, x: &[f64]) -> linkopt::Result<Gradients> {
        Ok(Gradients {
            objective: vec![2.0 * (x[0] - 2.0), 2.0 * (x[1] + 1.0)],
            jacobian: vec![vec![1.0, 1.0]],
        })
    }
}

#[test]
fn the_kkt_measure_is_zero_at_a_kkt_point_and_not_elsewhere() {
    let at_optimum = kkt_measure::measure(&mut Quadratic, &[1.0, 0.0]).unwrap();
    assert!(at_optimum.error() < 1e-12, "{at_optimum:?}");
    // Off the constraint the constraint multiplier must vanish (complementarity) or the
    // gradient cannot be cancelled: either way the measure sees it.
    let inside = kkt_measure::measure(&mut Quadratic, &[0.9, 0.0]).unwrap();
    assert!(inside.error() > 1e-2, "{inside:?}");
    // An infeasible point shows its violation.
    let outside = kkt_measure::measure(&mut Quadratic, &[1.2, 0.0]).unwrap();
    assert!((outside.feasibility - 0.2).abs() < 1e-12, "{outside:?}");
}

#[test]
fn the_measure_agrees_with_the_sqp_at_its_optimum() {
    let p = Problem::from_path(Path::new("problems/thesis-prob2-max-beam-f1.toml")).unwrap();
    let p = BenchProblem::Link(Box::new(p));
    let rows = compare_solvers("prob2", &p, &[SolverChoice::Sqp], 1, &mut |_| {}).unwrap();
    let r = &rows[0];
    assert_eq!(r.status, "converged");
    assert!(r.kkt_error <= 1e-8, "measured KKT error {}", r.kkt_error);
    assert!(r.solved && r.gap == 0.0);
}

/// 0.0624 (Σ c_j^¼)^{4/3}: with x_j = k c_j^¼ the constraint holds with equality at
/// k = (Σ c_j^¼)^{1/3} and the stationarity 0.0624 = 3μ c_j / x_j⁴ is the same for all j.
fn svanberg_optimum() -> (f64, Vec<f64>) {
    let c = [61.0f64, 37.0, 19.0, 7.0, 1.0];
    let s: f64 = c.iter().map(|c| c.powf(0.25)).sum();
    let k = s.powf(1.0 / 3.0);
    (
        0.0624 * s.powf(4.0 / 3.0),
        c.iter().map(|c| k * c.powf(0.25)).collect(),
    )
}

#[test]
fn svanberg_cantilever_reaches_its_closed_form_optimum() {
    let (best, heights) = svanberg_optimum();
    assert!((best - 1.33996).abs() < 5e-6, "closed form {best}");
    let p = Problem::from_path(Path::new("problems/svanberg-cantilever-5.toml")).unwrap();
    let r = solve(&p).unwrap();
    assert_eq!(r.status, Status::Converged);
    let (spec, _) = p.design_problem().unwrap();
    let nlp = linkopt::study::StudyProblem::new(spec).unwrap();
    let design = nlp.design_of(&r.x).unwrap();
    for (d, h) in design.iter().zip(&heights) {
        assert!((d - h).abs() < 1e-7 * h, "{design:?} vs {heights:?}");
    }
    // Width 1, segment length 1, density 0.0624.
    let mass = 0.0624 * design.iter().sum::<f64>();
    assert!((mass - best).abs() < 1e-9 * best, "{mass} vs {best}");
}

#[test]
fn the_augmented_lagrangian_reaches_the_sqp_optima() {
    for name in ["svanberg-cantilever-5", "openmdao-beam-50"] {
        let p = Problem::from_path(Path::new(&format!("problems/{name}.toml"))).unwrap();
        let ours = solve(&p).unwrap();
        let theirs = solve_with(&p, &AugmentedLagrangian::default()).unwrap();
        assert_eq!(theirs.status, Status::Converged, "{name}");
        let gap = (theirs.objective - ours.objective) / ours.objective.abs();
        assert!(gap.abs() < 1e-6, "{name}: gap {gap:e}");
        assert!(theirs.max_violation < 1e-8, "{name}");
    }
}

fn linkopt() -> Command {
    Command::new(env!("CARGO_BIN_EXE_linkopt"))
}

#[test]
fn bench_out_writes_the_comparison_files() {
    let dir = std::env::temp_dir().join(format!("linkopt-bench-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let out = linkopt()
        .args([
            "bench",
            "problems/svanberg-cantilever-5.toml",
            "problems/openmdao-beam-50.toml",
            "--solvers",
            "sqp,oc,auglag",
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
    let mut reader = csv::Reader::from_path(dir.join("bench.csv")).unwrap();
    let header: Vec<String> = reader.headers().unwrap().iter().map(String::from).collect();
    for column in [
        "solver",
        "problem",
        "status",
        "objective",
        "best_known",
        "gap",
        "kkt_error",
        "max_violation",
        "iterations",
        "evaluations",
        "gradient_evaluations",
        "wall_time_s",
    ] {
        assert!(
            header.iter().any(|h| h == column),
            "missing column {column}"
        );
    }
    let rows: Vec<csv::StringRecord> = reader.records().map(|r| r.unwrap()).collect();
    assert_eq!(rows.len(), 6);
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let find = |solver: &str, problem: &str| {
        rows.iter()
            .find(|r| &r[col("solver")] == solver && &r[col("problem")] == problem)
            .unwrap()
            .clone()
    };
    assert_eq!(
        &find("oc", "svanberg-cantilever-5")[col("status")],
        "not-applicable"
    );
    let oc = find("oc", "openmdao-beam-50");
    assert_eq!(&oc[col("status")], "converged");
    let gap: f64 = oc[col("gap")].parse().unwrap();
    assert!(gap.abs() < 1e-6, "OC gap {gap}");
    let md = std::fs::read_to_string(dir.join("bench.md")).unwrap();
    assert!(
        md.contains("| svanberg-cantilever-5 | 5 | sqp | converged |"),
        "{md}"
    );
    let svg = std::fs::read_to_string(dir.join("bench.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("auglag"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bench_refuses_unknown_solvers_and_solvers_without_out() {
    let out = linkopt()
        .args([
            "bench",
            "--solvers",
            "sqp,snopt",
            "--out",
            "/tmp/never-written",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--solvers") && err.contains("snopt"), "{err}");
    assert!(!Path::new("/tmp/never-written").exists());
    let out = linkopt()
        .args(["bench", "--solvers", "sqp"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--out"));
}

#[test]
#[cfg(not(feature = "nlopt"))]
fn nlopt_solvers_say_which_feature_they_need() {
    let out = linkopt()
        .args([
            "bench",
            "--solvers",
            "nlopt-mma",
            "--out",
            "/tmp/never-written-nlopt",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--features nlopt"), "{err}");
}

#[test]
#[cfg(not(feature = "ipopt"))]
fn ipopt_says_which_feature_and_library_it_needs() {
    let out = linkopt()
        .args([
            "bench",
            "--solvers",
            "ipopt",
            "--out",
            "/tmp/never-written-ipopt",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--features ipopt"), "{err}");
    assert!(err.contains("coinor-libipopt-dev"), "{err}");
    assert!(!Path::new("/tmp/never-written-ipopt").exists());
}

#[test]
fn arms_are_compared_like_links() {
    // The rigid-flexible double link's worst-case program: linkopt's SQP and SLSQP reach
    // the same optimum, measured by the same KKT rule; OC does not take it.
    let p =
        linkopt::spec::ArmProblem::from_path(Path::new("problems/rigid-flexible-double-link.toml"))
            .unwrap();
    let p = BenchProblem::Arm(Box::new(p));
    assert_eq!(p.n_elements(), 20);
    let solvers = [SolverChoice::Sqp, SolverChoice::Slsqp, SolverChoice::Oc];
    let rows = compare_solvers("double-link", &p, &solvers, 1, &mut |_| {}).unwrap();
    assert!(rows[0].solved && rows[1].solved, "{rows:?}");
    assert!(rows[0].kkt_error <= 1e-8, "{}", rows[0].kkt_error);
    assert!((rows[0].objective - rows[1].objective).abs() <= 1e-6 * rows[0].objective.abs());
    assert_eq!(rows[2].status, "not-applicable");
    // A spatial arm file without [spatial_arm.optimise] is no benchmark.
    let text = std::fs::read_to_string("problems/rrr-spatial-arm.toml").unwrap();
    let cut = text.find("[spatial_arm.optimise]").unwrap();
    let dir = std::env::temp_dir().join(format!("linkopt-arm-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("no-optimise.toml");
    std::fs::write(&file, &text[..cut]).unwrap();
    let out = linkopt()
        .args(["bench", "--solvers", "sqp", "--out"])
        .arg(dir.join("out"))
        .arg(&file)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("not benchmarked") && err.contains("nothing to benchmark"),
        "{err}"
    );
    assert!(!dir.join("out").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}
