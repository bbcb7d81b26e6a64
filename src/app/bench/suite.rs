//! The quality suite: problems on which an optimiser's answer, not only its time, is
//! judged (`linkopt bench --suite thesis`).
//!
//! The `thesis` suite is the section 3.6 link (0.75 m, d = 10 mm aluminium, hub
//! J_h = 0.003 kg m², a = 15 mm) under every combination of
//!
//! * objective: beam f1, f2, f3, the bandwidth f2 − f1, system f1, static tip deflection;
//! * diameter bounds: 0.5 … 2 d, 0.2 … 3 d;
//! * mass rule: = M, ≤ 1.3 M;
//! * payload: µ = 0, 0.05, 0.2;
//!
//! at n = 20 elements (72 problems), the six objectives again at n = 10 and n = 100
//! (0.2 … 3 d, = M, µ = 0.05; 12 problems), and the other shipped single-link
//! optimisation problems (buckling, stress, other supports, tubes, payload ranges; 16):
//! 100 problems. Each has a best objective known (`problems/suites/thesis-best-known.csv`):
//! the best any solver reached from the problem's own start, or the best of many starts,
//! with how it was found.

use super::compare::{
    best_feasible, compare_solvers, multistart_row, set_best_known, BenchProblem, SolverChoice,
    SolverRow, SOLVED_GAP,
};
use crate::error::{Error, Result};
use crate::spec::Problem;
use serde::{Deserialize, Serialize};

/// The suites `bench --suite` knows.
pub const SUITES: [&str; 1] = ["thesis"];

/// The objectives of the thesis suite: (name, `[optimise]` lines).
const OBJECTIVES: [(&str, &str); 6] = [
    (
        "beam-f1",
        "objective = \"max-frequency\"\nconfiguration = \"beam\"\nmode = 1",
    ),
    (
        "beam-f2",
        "objective = \"max-frequency\"\nconfiguration = \"beam\"\nmode = 2",
    ),
    (
        "beam-f3",
        "objective = \"max-frequency\"\nconfiguration = \"beam\"\nmode = 3",
    ),
    (
        "bandwidth",
        "objective = \"max-bandwidth\"\nconfiguration = \"beam\"\nmode = 1",
    ),
    (
        "system-f1",
        "objective = \"max-frequency\"\nconfiguration = \"system\"\nmode = 1",
    ),
    ("tip-deflection", "objective = \"min-tip-deflection\""),
];

/// Diameter bounds as ratios of the uniform diameter.
const BOUNDS: [(f64, f64); 2] = [(0.5, 2.0), (0.2, 3.0)];
/// Mass rules: (name, `mass`, `mass_factor`).
const MASS_RULES: [(&str, &str, f64); 2] = [("=M", "equal", 1.0), ("<=1.3M", "at-most", 1.3)];
const PAYLOADS: [f64; 3] = [0.0, 0.05, 0.2];

/// The section 3.6 link and its analysis settings, without an `[optimise]` section.
const LINK: &str = r#"
[link]
length_m = 0.75
elements = ELEMENTS

[link.material]
youngs_modulus_pa = 71.1e9
density_kg_m3 = 2710.0

[link.section]
kind = "solid-circular"
diameter_m = 0.010

[hub]
inertia_kg_m2 = 0.003
radius_m = 0.015

[analysis]
modes = 4
tip_force_n = 1.0
"#;

/// The name of one generated problem: objective, bounds, mass rule, payload, elements.
fn variant_name(objective: &str, bounds: (f64, f64), mass: &str, mu: f64, n: usize) -> String {
    format!("{objective}:{}-{}d:{mass}:mu{mu}:n{n}", bounds.0, bounds.1)
}

fn variant(
    objective: (&str, &str),
    bounds: (f64, f64),
    mass: (&str, &str, f64),
    mu: f64,
    n: usize,
) -> Result<(String, Problem)> {
    let name = variant_name(objective.0, bounds, mass.0, mu, n);
    let text = format!(
        "title = \"{name}\"\n{}\n[optimise]\n{}\npayload_ratio = {mu:?}\nmass = \"{}\"\n\
         mass_factor = {:?}\nlower_bound_ratio = {:?}\nupper_bound_ratio = {:?}\n",
        LINK.replace("ELEMENTS", &n.to_string()),
        objective.1,
        mass.1,
        mass.2,
        bounds.0,
        bounds.1
    );
    Problem::from_toml(&text, &format!("suite thesis: {name}")).map(|p| (name, p))
}

/// The problems of the suite `name`, in a fixed order.
pub fn suite_problems(name: &str) -> Result<Vec<(String, Problem)>> {
    if name != "thesis" {
        return Err(Error::argument(
            "--suite",
            format!("unknown suite '{name}' (known: {})", SUITES.join(", ")),
        ));
    }
    let mut problems = Vec::new();
    for objective in OBJECTIVES {
        for bounds in BOUNDS {
            for mass in MASS_RULES {
                for mu in PAYLOADS {
                    problems.push(variant(objective, bounds, mass, mu, 20)?);
                }
            }
        }
    }
    for n in [10, 100] {
        for objective in OBJECTIVES {
            problems.push(variant(objective, BOUNDS[1], MASS_RULES[0], 0.05, n)?);
        }
    }
    for (name, text) in crate::shipped::SUITE_PROBLEMS {
        problems.push((
            name.to_string(),
            Problem::from_toml(text, &format!("problems/{name}.toml"))?,
        ));
    }
    Ok(problems)
}

/// The best objective known for one problem of a suite.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BestKnown {
    pub problem: String,
    /// The program's objective (scaled as every solver sees it; lower is better).
    pub objective: f64,
    /// The solvers that reached it (within 1e-6 relative) from the problem's own start,
    /// and `sqp from N starts (seed S)` where the multi-start did.
    pub found_by: String,
}

/// The committed best-known objectives of the suite `name`.
pub fn best_known(name: &str) -> Result<Vec<BestKnown>> {
    let text = match name {
        "thesis" => crate::shipped::THESIS_SUITE_BEST_KNOWN,
        other => {
            return Err(Error::argument(
                "--suite",
                format!("unknown suite '{other}'"),
            ))
        }
    };
    let file = "problems/suites/thesis-best-known.csv";
    csv::Reader::from_reader(text.as_bytes())
        .deserialize()
        .map(|r| {
            r.map_err(|e| Error::Parse {
                file: file.into(),
                message: e.to_string(),
            })
        })
        .collect()
}

/// The best-known table after a run: for each problem the better of the committed value
/// and the run's `found` (a candidate must be feasible to be offered), in the suite's
/// order.
pub fn improved_best_known(
    committed: &[BestKnown],
    found: &[BestKnown],
    order: &[String],
) -> Vec<BestKnown> {
    order
        .iter()
        .filter_map(|name| {
            committed
                .iter()
                .chain(found)
                .filter(|b| &b.problem == name && b.objective.is_finite())
                // The committed value wins ties: it keeps its provenance.
                .fold(None::<&BestKnown>, |best, b| match best {
                    Some(a) if a.objective <= b.objective => Some(a),
                    _ => Some(b),
                })
                .cloned()
        })
        .collect()
}

/// What a suite run gives: a row per solver and problem (and the multi-start rows), and
/// the best-known table as it stands after the run.
pub struct SuiteOutcome {
    pub rows: Vec<SolverRow>,
    pub best_known: Vec<BestKnown>,
}

/// Run `solvers` (and, with `starts` ≥ 2, linkopt's SQP from that many starts) on every
/// problem of the suite `name` whose name contains `only` (every problem when empty);
/// `progress` is told each row as it is finished.
pub fn run_suite(
    name: &str,
    only: &str,
    solvers: &[SolverChoice],
    repeats: usize,
    (starts, seed): (usize, u64),
    progress: &mut dyn FnMut(&SolverRow),
) -> Result<SuiteOutcome> {
    let committed = best_known(name)?;
    let all = suite_problems(name)?;
    let order: Vec<String> = all.iter().map(|(n, _)| n.clone()).collect();
    let problems: Vec<(String, Problem)> =
        all.into_iter().filter(|(n, _)| n.contains(only)).collect();
    if problems.is_empty() {
        return Err(Error::argument(
            "--only",
            format!("no problem of the suite '{name}' has '{only}' in its name"),
        ));
    }
    let mut rows = Vec::new();
    let mut found = Vec::new();
    for (problem_name, problem) in &problems {
        let bench = BenchProblem::Link(Box::new(problem.clone()));
        let mut these = compare_solvers(problem_name, &bench, solvers, repeats, progress)?;
        if starts >= 2 {
            let row = multistart_row(problem_name, problem, starts, seed, &these)?;
            progress(&row);
            these.push(row);
        }
        // The best of this run, with every row that reached it (within the solved gap).
        let best = best_feasible(&these);
        if best.is_finite() {
            let reached: Vec<String> = these
                .iter()
                .filter(|r| r.is_feasible() && (r.objective - best) <= SOLVED_GAP * best.abs())
                .map(|r| match r.solver.strip_prefix("sqp-starts") {
                    Some(k) => format!("sqp from {k} starts (seed {seed})"),
                    None => r.solver.clone(),
                })
                .collect();
            found.push(BestKnown {
                problem: problem_name.clone(),
                objective: best,
                found_by: reached.join(" "),
            });
        }
        let known = committed
            .iter()
            .chain(&found)
            .filter(|b| &b.problem == problem_name)
            .map(|b| b.objective)
            .fold(f64::INFINITY, f64::min);
        set_best_known(&mut these, known);
        rows.extend(these);
    }
    Ok(SuiteOutcome {
        rows,
        best_known: improved_best_known(&committed, &found, &order),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_thesis_suite_has_a_hundred_distinct_problems_that_set_up() {
        let problems = suite_problems("thesis").unwrap();
        assert_eq!(problems.len(), 100);
        let mut names: Vec<&str> = problems.iter().map(|(n, _)| n.as_str()).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), 100);
        for (name, p) in &problems {
            assert!(p.design_problem().is_ok(), "{name} does not set up");
        }
        let (name, p) = &problems[3 * 2 * 2 * 3 + 5];
        assert_eq!(name, "bandwidth:0.5-2d:<=1.3M:mu0.2:n20");
        assert_eq!(p.link.n_elements(), 20);
        assert!(suite_problems("nope").is_err());
    }

    #[test]
    fn a_better_value_found_replaces_the_committed_one_and_ties_keep_it() {
        let b = |p: &str, o: f64, by: &str| BestKnown {
            problem: p.into(),
            objective: o,
            found_by: by.into(),
        };
        let committed = [b("a", -2.0, "old"), b("b", -1.0, "old")];
        let found = [
            b("a", -2.0, "new"),
            b("b", -1.5, "new"),
            b("c", f64::NAN, "new"),
        ];
        let order = ["a".to_string(), "b".into(), "c".into()];
        let merged = improved_best_known(&committed, &found, &order);
        assert_eq!(merged, vec![b("a", -2.0, "old"), b("b", -1.5, "new")]);
    }
}
