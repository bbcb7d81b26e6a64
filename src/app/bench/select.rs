//! Which problems `bench` times: the files given (each read and checked before anything is
//! timed) or the shipped ones, and the scaling study's meshes. What is passed over is
//! reported through `note`, a line at a time, in the order the files were given.

use super::compare::BenchProblem;
use crate::app::read::{link_problem, remeshed, warning_lines};
use crate::error::{Error, Result};
use crate::spec::{AnyProblem, Problem};
use std::path::{Path, PathBuf};

/// The name a file's rows carry: its stem.
fn stem(file: &Path) -> String {
    file.file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default()
}

/// A link problem the speed benchmark can time: one with an [optimise] section that sets
/// up. Its warnings, or why it is passed over, go to `note`.
fn benchable(
    file: &Path,
    problem: Problem,
    note: &mut dyn FnMut(String),
) -> Result<Option<(String, Problem)>> {
    warning_lines(file, &problem)
        .into_iter()
        .for_each(&mut *note);
    if problem.optimise.is_none() {
        note(format!(
            "note: {}: no [optimise] section, not benchmarked",
            file.display()
        ));
        return Ok(None);
    }
    problem
        .design_problem()
        .map_err(|e| e.while_doing("setting up the optimisation of", file))?;
    Ok(Some((stem(file), problem)))
}

fn nothing_to_benchmark(sections: &str) -> Error {
    Error::argument(
        "FILES",
        format!("none of the files has {sections}: nothing to benchmark"),
    )
}

/// The link problems `bench` (without `--out`) times: the files given, or the shipped
/// problems that have an [optimise] section.
pub fn speed_problems(
    files: &[PathBuf],
    note: &mut dyn FnMut(String),
) -> Result<Vec<(String, Problem)>> {
    if files.is_empty() {
        return super::shipped_optimisation_problems();
    }
    let mut problems = Vec::with_capacity(files.len());
    for f in files {
        problems.extend(benchable(f, link_problem(f, None)?, note)?);
    }
    if problems.is_empty() {
        return Err(nothing_to_benchmark("an [optimise] section"));
    }
    Ok(problems)
}

/// The problems the solver comparison runs: the files given, single links and arms alike,
/// or the shipped single-link ones.
pub fn comparison_problems(
    files: &[PathBuf],
    note: &mut dyn FnMut(String),
) -> Result<Vec<(String, BenchProblem)>> {
    let mut problems = Vec::new();
    if files.is_empty() {
        problems.extend(
            speed_problems(&[], note)?
                .into_iter()
                .map(|(n, p)| (n, BenchProblem::Link(Box::new(p)))),
        );
    }
    for f in files {
        let no_arm_section = || {
            format!(
                "note: {}: no [arm.optimise] or [spatial_arm.optimise] section, not benchmarked",
                f.display()
            )
        };
        match AnyProblem::from_path(f).map_err(|e| e.while_doing("reading", f))? {
            AnyProblem::SpatialArm(p) if p.optimise.is_some() => {
                problems.push((stem(f), BenchProblem::SpatialArm(p)))
            }
            AnyProblem::Arm(p) if p.optimise.is_some() => {
                problems.push((stem(f), BenchProblem::Arm(p)))
            }
            AnyProblem::SpatialArm(_) | AnyProblem::Arm(_) => note(no_arm_section()),
            AnyProblem::Link(p) => {
                if let Some((n, p)) = benchable(f, remeshed(f, *p, None)?, note)? {
                    problems.push((n, BenchProblem::Link(Box::new(p))));
                }
            }
        }
    }
    if problems.is_empty() {
        return Err(nothing_to_benchmark("an optimisation section"));
    }
    Ok(problems)
}

/// One scaling problem at one element count.
pub struct ScalingCase {
    pub name: String,
    pub n_elements: usize,
    pub problem: Problem,
}

/// The scaling study's problems (max beam f1, min tip deflection) re-meshed to each count
/// in `counts`, problem by problem. A count that cannot be meshed is blamed on `--scaling`
/// (the re-meshing itself names `--elements`, which `bench` does not have).
pub fn scaling_cases(counts: &[usize]) -> Result<Vec<ScalingCase>> {
    if counts.is_empty() {
        return Ok(Vec::new());
    }
    let mut cases = Vec::with_capacity(2 * counts.len());
    for (name, problem) in super::scaling_problems()? {
        for &n in counts {
            let mut problem = problem.clone();
            problem.remesh(n).map_err(|e| match e {
                Error::Invalid { reason, .. }
                | Error::TooLarge { reason, .. }
                | Error::Argument { reason, .. } => {
                    Error::argument(format!("--scaling {n}"), reason)
                }
                other => other,
            })?;
            cases.push(ScalingCase {
                name: name.clone(),
                n_elements: n,
                problem,
            });
        }
    }
    Ok(cases)
}
