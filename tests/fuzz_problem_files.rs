//! The problem-file reader and validator under mutated input: every shipped problem file
//! with lines deleted, duplicated or retyped, numbers pushed to extremes and lists made
//! the wrong length. Each mutant must give a valid problem (which then analyses, and runs
//! a short simulation, without a panic) or an error that names its field (or, for TOML
//! syntax, its line), in bounded time. Arm files alike (planar and spatial). A fixed seed keeps CI reproducible; `PROPTEST_CASES` raises the count locally.

use linkopt::spec::Problem;
use linkopt::Error;
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};
use std::time::{Duration, Instant};

/// Values a mutated entry may take: other types, extremes, edge cases.
const VALUES: &[&str] = &[
    "0",
    "-1",
    "1",
    "0.0",
    "-0.0",
    "1e308",
    "-1e308",
    "1e-308",
    "5e-324",
    "nan",
    "inf",
    "-inf",
    "9223372036854775807",
    "-9223372036854775808",
    "1e200",
    "1e-200",
    "\"text\"",
    "\"\"",
    "true",
    "[]",
    "[1.0]",
    "[0.0, -1.0]",
    "{}",
    "{ a = 1 }",
    "2",
    "100",
    "0.5",
    "1e6",
];

#[derive(Clone, Debug)]
enum Mutation {
    Delete(usize),
    Duplicate(usize),
    Retype(usize, usize),
    /// Drop (false) or repeat (true) the last entry of an array value.
    Resize(usize, bool),
    /// Scale a number by a power of ten.
    Scale(usize, i32),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (0usize..64).prop_map(Mutation::Delete),
        (0usize..64).prop_map(Mutation::Duplicate),
        (0usize..64, 0..VALUES.len()).prop_map(|(l, v)| Mutation::Retype(l, v)),
        (0usize..64, any::<bool>()).prop_map(|(l, grow)| Mutation::Resize(l, grow)),
        (0usize..64, -320i32..320).prop_map(|(l, p)| Mutation::Scale(l, p)),
    ]
}

/// Lines of the form `key = value` (the ones a mutation works on besides delete and
/// duplicate).
fn assignment(line: &str) -> Option<(&str, &str)> {
    let t = line.trim_start();
    if t.starts_with('#') || t.starts_with('[') {
        return None;
    }
    line.split_once('=')
}

fn apply(text: &str, m: &Mutation) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let pick = |l: usize| l % lines.len();
    let assignments: Vec<usize> = (0..lines.len())
        .filter(|&i| assignment(&lines[i]).is_some())
        .collect();
    let pick_assignment = |l: usize| assignments[l % assignments.len()];
    match *m {
        Mutation::Delete(l) => {
            let i = pick(l);
            lines.remove(i);
        }
        Mutation::Duplicate(l) => {
            let i = pick(l);
            let line = lines[i].clone();
            lines.insert(i, line);
        }
        Mutation::Retype(l, v) => {
            let i = pick_assignment(l);
            let (key, _) = assignment(&lines[i]).unwrap();
            lines[i] = format!("{key}= {}", VALUES[v]);
        }
        Mutation::Resize(l, grow) => {
            let i = pick_assignment(l);
            let (key, value) = assignment(&lines[i]).unwrap();
            let value = value.trim();
            if let Some(inner) = value.strip_prefix('[').and_then(|v| v.strip_suffix(']')) {
                let mut items: Vec<&str> = inner.split(',').map(str::trim).collect();
                if grow {
                    let last = *items.last().unwrap();
                    items.push(last);
                } else {
                    items.pop();
                }
                lines[i] = format!("{key}= [{}]", items.join(", "));
            }
        }
        Mutation::Scale(l, p) => {
            let i = pick_assignment(l);
            let (key, value) = assignment(&lines[i]).unwrap();
            if let Ok(v) = value.trim().parse::<f64>() {
                lines[i] = format!("{key}= {:e}", v * 10f64.powi(p));
            }
        }
    }
    lines.join("\n") + "\n"
}

/// The check on one mutant: no panic (the harness catches one), bounded time, and an
/// outcome a user can act on.
fn check(text: &str) -> Result<(), TestCaseError> {
    let start = Instant::now();
    match Problem::from_toml(text, "fuzz.toml") {
        Ok(problem) => {
            // A valid problem of modest size must also analyse, or fail with an error.
            if problem.link.n_elements() <= 400 {
                let _ = linkopt::app::analyse::analyse(&problem);
                // A short simulation (every DOF, Newmark) of a small link, too.
                let short = problem.simulation.as_ref().is_some_and(|s| {
                    problem.link.n_elements() <= 60
                        && s.simulation.duration_s / s.simulation.time_step_s <= 2e4
                });
                if short {
                    let _ = linkopt::app::simulate::run_link(
                        &problem,
                        &problem.link,
                        "link",
                        &mut |_, _| {},
                    );
                }
                if problem.optimise.is_some() {
                    let _ = problem.design_problem();
                }
            }
        }
        Err(e) => assert_actionable(&e)?,
    }
    prop_assert!(
        start.elapsed() < Duration::from_secs(10),
        "took {:?}",
        start.elapsed()
    );
    Ok(())
}

fn config() -> Config {
    Config {
        cases: std::env::var("PROPTEST_CASES")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(600),
        rng_seed: RngSeed::Fixed(0x6c69_6e6b),
        failure_persistence: None,
        ..Config::default()
    }
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn mutated_problem_files_are_read_or_refused_with_a_field(
        file in 0..64usize,
        mutations in proptest::collection::vec(mutation(), 1..4),
    ) {
        let files = link_files();
        let mut text = files[file % files.len()].1.clone();
        for m in &mutations {
            text = apply(&text, m);
        }
        check(&text)?;
    }
}

#[test]
fn every_shipped_file_reads_unchanged() {
    let compiled_in = linkopt::shipped::PROBLEMS
        .iter()
        .map(|(name, text)| (name.to_string(), text.to_string()));
    for (name, text) in compiled_in.chain(link_files()) {
        let p = Problem::from_toml(&text, &name).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(p.warnings.is_empty(), "{name}: {:?}", p.warnings);
        if p.optimise.is_some() {
            p.design_problem().unwrap_or_else(|e| panic!("{name}: {e}"));
        }
    }
}

/// The shipped single-link files (every file in `problems/` but the arms').
fn link_files() -> Vec<(String, String)> {
    shipped_files(|text| {
        !(linkopt::spec::is_arm_file(text) || linkopt::spec::is_spatial_arm_file(text))
    })
}

/// The shipped arm files (planar and spatial).
fn arm_files() -> Vec<(String, String)> {
    shipped_files(|text| {
        linkopt::spec::is_arm_file(text) || linkopt::spec::is_spatial_arm_file(text)
    })
}

/// The files of `problems/` that `keep`, sorted by path.
fn shipped_files(keep: impl Fn(&str) -> bool) -> Vec<(String, String)> {
    let mut files: Vec<(String, String)> = std::fs::read_dir("problems")
        .unwrap()
        .filter_map(|e| {
            let path = e.unwrap().path();
            let text = std::fs::read_to_string(&path).ok()?;
            keep(&text).then(|| (path.display().to_string(), text))
        })
        .collect();
    files.sort();
    files
}

/// An error a user can act on: it names the file and its field (or TOML's line or key).
fn assert_actionable(e: &Error) -> Result<(), TestCaseError> {
    let msg = e.to_string();
    prop_assert!(msg.starts_with("fuzz.toml"), "no file: {msg}");
    match e {
        Error::Invalid { field, .. } | Error::TooLarge { field, .. } => {
            prop_assert!(!field.is_empty(), "no field: {msg}");
        }
        Error::Parse { message, .. } => {
            prop_assert!(
                message.contains("line") || message.contains('`'),
                "neither line nor key: {msg}"
            );
        }
        other => prop_assert!(false, "unexpected kind of error: {other}"),
    }
    Ok(())
}

/// A simulation of at most 20 000 steps (run within the check's time bound).
fn short(sim: &linkopt::arm::response::ArmSimulation) -> bool {
    sim.duration_s / sim.time_step_s <= 2e4
}

/// The design program's start point, values and gradients, or an actionable error.
fn first_evaluation<A: linkopt::arm::design::DesignableArm>(
    program: linkopt::Result<linkopt::arm::design::ArmDesignProblem<A>>,
) -> Result<(), TestCaseError> {
    use linkopt::optim::NlpProblem;
    match program {
        Ok(mut nlp) => {
            if let Ok(x) = nlp.start_point() {
                let _ = nlp.values(&x).and_then(|_| nlp.gradients(&x));
            }
            Ok(())
        }
        // A model the numbers make singular or overflow is an analysis failure, which the
        // command line reports with the file's name.
        Err(Error::Singular { .. } | Error::Numerical { .. }) => Ok(()),
        Err(e) => assert_actionable(&e),
    }
}

/// An arm mutant: read, and where valid and modest, its modes in its configuration, its
/// simulation and its design program's first evaluation (or clear errors), in bounded
/// time.
fn check_arm(text: &str) -> Result<(), TestCaseError> {
    let start = Instant::now();
    let radians = |deg: &[f64]| deg.iter().map(|a| a.to_radians()).collect::<Vec<_>>();
    if linkopt::spec::is_spatial_arm_file(text) {
        match linkopt::spec::SpatialArmProblem::from_toml(text, "fuzz.toml") {
            Ok(p) if p.arm.n_elements() <= 200 && p.modes <= 12 => {
                let angles = radians(&p.angles_deg);
                let _ = p.arm.modes(&angles, p.modes);
                if let Some(sim) = p.simulation.as_ref().filter(|s| short(s)) {
                    let _ = p
                        .arm
                        .simulate(&p.drive_damping_nms_per_rad, &angles, p.modes, sim);
                }
                if let Some(o) = &p.optimise {
                    first_evaluation(linkopt::app::arm::arm_program(&p.arm, o, "fuzz.toml"))?;
                }
            }
            Ok(_) => {}
            Err(e) => assert_actionable(&e)?,
        }
    } else {
        match linkopt::spec::ArmProblem::from_toml(text, "fuzz.toml") {
            Ok(p)
                if p.arm.links.iter().map(|l| l.n_elements()).sum::<usize>() <= 200
                    && p.modes <= 12 =>
            {
                let angles = radians(&p.angles_deg);
                let _ = p.arm.modes(&angles, p.modes);
                if let Some(sim) = p.simulation.as_ref().filter(|s| short(s)) {
                    let _ = p.arm.simulate(&p.damping, &angles, p.modes, sim);
                }
                if let Some(o) = &p.optimise {
                    first_evaluation(linkopt::app::arm::arm_program(&p.arm, o, "fuzz.toml"))?;
                }
            }
            Ok(_) => {}
            Err(e) => assert_actionable(&e)?,
        }
    }
    prop_assert!(
        start.elapsed() < Duration::from_secs(10),
        "took {:?}",
        start.elapsed()
    );
    Ok(())
}

proptest! {
    #![proptest_config(Config { cases: config().cases / 2, ..config() })]

    #[test]
    fn mutated_arm_files_are_read_or_refused_with_a_field(
        file in 0..64usize,
        mutations in proptest::collection::vec(mutation(), 1..4),
    ) {
        let files = arm_files();
        let (_, text) = &files[file % files.len()];
        let mut text = text.clone();
        for m in &mutations {
            text = apply(&text, m);
        }
        check_arm(&text)?;
    }
}
