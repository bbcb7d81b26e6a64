//! The problem a single-link command runs on: read, refused with a reason when the file
//! holds an arm, re-meshed to `--elements`, with the words the errors carry.

use crate::error::{Error, Result};
use crate::spec::{AnyProblem, Problem};
use std::path::Path;

/// The single-link problem in `file`, re-meshed to `elements` if given. An arm file is
/// refused, naming the commands that take one.
pub fn link_problem(file: &Path, elements: Option<usize>) -> Result<Problem> {
    match AnyProblem::from_path(file).map_err(|e| e.while_doing("reading", file))? {
        AnyProblem::Link(problem) => remeshed(file, *problem, elements),
        AnyProblem::Arm(_) | AnyProblem::SpatialArm(_) => Err(Error::Parse {
            file: file.display().to_string(),
            message: "an arm file: this command takes a single link's file so far; `linkopt \
                      arm FILE --out DIR` analyses and optimises an arm (`analyse`, \
                      `optimise` with `--starts`, `simulate`, `sweep`, `check-gradients` \
                      and `bench --solvers` take arm files too)"
                .into(),
        }),
    }
}

/// `problem` (read from `file`) re-meshed to `elements` equal elements, if given.
pub fn remeshed(file: &Path, mut problem: Problem, elements: Option<usize>) -> Result<Problem> {
    if let Some(n) = elements {
        problem
            .remesh(n)
            .map_err(|e| e.while_doing("re-meshing", file))?;
    }
    Ok(problem)
}

/// The problem's warnings as printed lines, each naming its file.
pub fn warning_lines(file: &Path, problem: &Problem) -> Vec<String> {
    problem
        .warnings
        .iter()
        .map(|w| format!("warning: {}: {w}", file.display()))
        .collect()
}
