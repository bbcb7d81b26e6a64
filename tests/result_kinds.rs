//! Every file in a committed result set is one its kind declares (`output::*::FILES`), so
//! that a later run replaces the directory whatever optional files the earlier one wrote.

use std::path::Path;

fn names(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

fn declared(dir: &Path, kind: &[&str]) {
    for name in names(dir) {
        assert!(
            kind.contains(&name.as_str()),
            "{}: {name} is not among {kind:?}",
            dir.display()
        );
    }
}

#[test]
fn committed_arm_result_sets_hold_only_declared_files() {
    let mut seen = 0;
    for entry in std::fs::read_dir("results/arm").unwrap() {
        declared(&entry.unwrap().path(), &linkopt::output::arm::FILES);
        seen += 1;
    }
    assert!(seen >= 8, "{seen} arm result sets");
}

#[test]
fn committed_optimisation_and_bench_result_sets_hold_only_declared_files() {
    for entry in std::fs::read_dir("results").unwrap() {
        let dir = entry.unwrap().path();
        if !dir.is_dir() {
            continue;
        }
        let files = names(&dir);
        if files.iter().any(|f| f == "profile.csv") {
            declared(&dir, &linkopt::output::profile::RESULT_FILES);
        } else if files.iter().any(|f| f == "bench.csv") {
            declared(&dir, &linkopt::output::bench::FILES);
        } else if files.iter().any(|f| f == "pareto.csv") {
            declared(&dir, &linkopt::output::pareto::PARETO_FILES);
        }
    }
}

#[test]
fn committed_simulation_result_sets_hold_only_declared_files() {
    let mut seen = 0;
    for entry in std::fs::read_dir("results/simulate").unwrap() {
        let dir = entry.unwrap().path();
        if dir.is_dir() {
            declared(&dir, &linkopt::output::simulate::FILES);
            seen += 1;
        }
    }
    assert!(seen >= 4, "{seen} simulation result sets");
}
