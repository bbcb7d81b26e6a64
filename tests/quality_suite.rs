//! The quality suite (`bench --suite thesis`) and the coarse-to-fine starts that keep the
//! SQP from stopping below its peers.

mod support;
use linkopt::app::bench::suite::{best_known, suite_problems};
use support::{run, s, scratch, stderr};

/// The case: the section 3.6 link's bandwidth, ≤ 1.3 M, µ = 0.05, 0.2 … 3 d, n = 20.
const BANDWIDTH: &str = "bandwidth:0.2-3d:<=1.3M:mu0.05:n20";

fn suite_problem(name: &str) -> linkopt::spec::Problem {
    suite_problems("thesis")
        .unwrap()
        .into_iter()
        .find(|(n, _)| n == name)
        .unwrap()
        .1
}

#[test]
fn the_bandwidth_reaches_at_least_what_slsqp_reaches_from_the_same_start() {
    let p = suite_problem(BANDWIDTH);
    let d = linkopt::app::optimise::optimise(&p, None, &mut |_| {}).unwrap();
    assert_eq!(d.result.status, linkopt::optim::Status::Converged);
    assert!(d.result.kkt.error() <= 1e-8, "{:?}", d.result.kkt);
    let hz = d.objective_values().0;
    // From the uniform start the slsqp crate reaches 102.34 Hz, scipy's SLSQP and the
    // augmented Lagrangian 104.96 Hz (the waist in element 6); so does the single run. The
    // best of 16 starts puts the waist in element 7, 106.02 Hz.
    assert!((hz - 104.9604).abs() <= 1e-3, "{hz} Hz");
    // From the uniform start alone the path stops at the lower 102.34 Hz.
    let mut uniform = p.clone();
    uniform.optimise.as_mut().unwrap().coarse_to_fine = Some(false);
    let u = linkopt::app::optimise::optimise(&uniform, None, &mut |_| {}).unwrap();
    assert!((u.objective_values().0 - 102.3434).abs() <= 1e-3);
    assert!(u.coarse_levels.is_empty());
    assert_eq!(
        d.coarse_levels
            .iter()
            .map(|l| l.elements)
            .collect::<Vec<_>>(),
        [5, 10]
    );
}

#[test]
fn every_suite_problem_has_a_committed_best_known_objective() {
    let known = best_known("thesis").unwrap();
    let problems = suite_problems("thesis").unwrap();
    assert_eq!(known.len(), problems.len());
    for ((name, _), k) in problems.iter().zip(&known) {
        assert_eq!(name, &k.problem);
        assert!(k.objective.is_finite(), "{name}");
        assert!(!k.found_by.is_empty(), "{name}");
    }
}

#[test]
fn a_suite_run_writes_both_gaps_and_the_best_known_table() {
    let dir = scratch("suite").join("out");
    let o = run(&[
        "bench",
        "--suite",
        "thesis",
        "--only",
        BANDWIDTH,
        "--solvers",
        "sqp,slsqp",
        "--repeat",
        "1",
        "--out",
        s(&dir),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let mut reader = csv::Reader::from_path(dir.join("bench.csv")).unwrap();
    let headers = reader.headers().unwrap().clone();
    let column = |name: &str| headers.iter().position(|h| h == name).unwrap();
    let (solver, gap_same, gap_best) = (
        column("solver"),
        column("gap_same_start"),
        column("gap_best_known"),
    );
    let rows: Vec<csv::StringRecord> = reader.records().map(|r| r.unwrap()).collect();
    assert_eq!(rows.len(), 2);
    let value = |r: &csv::StringRecord, c: usize| r[c].parse::<f64>().unwrap();
    let sqp = rows.iter().find(|r| &r[solver] == "sqp").unwrap();
    let slsqp = rows.iter().find(|r| &r[solver] == "slsqp").unwrap();
    // The SQP is the best from the same start, SLSQP 2.5 % below it.
    assert_eq!(value(sqp, gap_same), 0.0);
    assert!(value(slsqp, gap_same) > 0.02, "{}", value(slsqp, gap_same));
    // The best known is the 16 starts' 106.02 Hz, 1.0 % above the single run's 104.96.
    let to_best = value(sqp, gap_best);
    assert!(
        (to_best - (1.0 - 104.9604 / 106.0213)).abs() <= 1e-4,
        "{to_best}"
    );
    assert!(value(slsqp, gap_best) > to_best);
    let md = std::fs::read_to_string(dir.join("bench.md")).unwrap();
    assert!(md.contains("gap to best known"), "{md}");
    assert!(md.contains("| sqp | 1/1 |"), "{md}");
    // The table after the run: every problem of the suite, this one unchanged.
    let table = std::fs::read_to_string(dir.join("best_known.csv")).unwrap();
    assert_eq!(table.lines().count(), 1 + 100);
    let committed = best_known("thesis").unwrap();
    let line = table.lines().find(|l| l.starts_with(BANDWIDTH)).unwrap();
    let mine = committed.iter().find(|k| k.problem == BANDWIDTH).unwrap();
    assert!(line.contains(&mine.found_by), "{line}");
}

#[test]
fn suite_arguments_that_cannot_work_are_refused() {
    let dir = scratch("refused").join("out");
    for (args, expected) in [
        (vec!["--suite", "nope"], "unknown suite 'nope'"),
        (
            vec!["--suite", "thesis", "--only", "no-such"],
            "no problem of the suite",
        ),
        (
            vec![
                "--suite",
                "thesis",
                "problems/thesis-prob2-max-beam-f1.toml",
            ],
            "give no files",
        ),
        (vec!["--starts", "4"], "belong to a suite run"),
        (
            vec!["--suite", "thesis", "--starts", "0"],
            "--starts: must be at least 1",
        ),
    ] {
        let mut all = vec!["bench", "--out", s(&dir), "--repeat", "1"];
        all.extend(args.iter().copied());
        let o = run(&all);
        assert_eq!(o.status.code(), Some(1), "{args:?}");
        assert!(stderr(&o).contains(expected), "{args:?}: {}", stderr(&o));
        assert!(!dir.exists(), "{args:?} wrote {}", dir.display());
    }
    let o = run(&["bench", "--suite", "thesis"]);
    assert!(stderr(&o).contains("needs --out DIR"), "{}", stderr(&o));
}

#[test]
fn each_coarse_level_is_announced_as_it_begins_coarsest_first() {
    let p = suite_problem("beam-f1:0.2-3d:=M:mu0.05:n100");
    let mut announced = Vec::new();
    let mut iterations = 0;
    let d =
        linkopt::app::optimise::optimise_observed(&p, None, &mut |_| iterations += 1, &mut |n| {
            announced.push(n)
        })
        .unwrap();
    let levels: Vec<usize> = d.coarse_levels.iter().map(|l| l.elements).collect();
    assert_eq!(announced, [6, 12, 25, 50]);
    assert_eq!(announced, levels);
    // The iterations observed are the full mesh's.
    assert_eq!(iterations, d.result.history.len());
}
