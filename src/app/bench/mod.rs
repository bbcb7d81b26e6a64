//! `linkopt bench`: optimiser wall time, iterations and evaluations on the thesis
//! problems, and a scaling study over the element count, each against a baseline measured
//! in the same run (one evaluation of the problem's analyses at the start design).

use crate::error::Result;
use crate::optim::{NlpProblem, OptimisationResult, Optimizer, Sqp};
use crate::spec::Problem;
use crate::study::StudyProblem;
use serde::Serialize;
use std::time::Instant;

/// The optimiser alone on a problem: build the design problem, pick the start point
/// (through the coarse levels, see [`crate::app::coarse_to_fine`]), run the SQP (what
/// `wall_time_s` in `summary.json` times, plus the set-up).
pub fn solve(problem: &Problem) -> Result<OptimisationResult> {
    let settings = problem.sqp_settings();
    let (mut nlp, x0) = sqp_program(problem)?;
    Sqp::new(settings).minimise(&mut nlp, &x0, &mut |_| {})
}

/// The program linkopt's SQP runs on `problem`, and its start point: the file's start
/// design placed by the coarse levels.
pub fn sqp_program(problem: &Problem) -> Result<(StudyProblem, Vec<f64>)> {
    let (spec, start) = problem.design_problem()?;
    let sequenced =
        crate::app::coarse_to_fine::sequenced_start(problem, &start, problem.sqp_settings())?;
    StudyProblem::starting_at(spec, &sequenced.start_m)
}

/// Another optimiser on the same problem object, from the file's start design.
pub fn solve_with(problem: &Problem, optimizer: &dyn Optimizer) -> Result<OptimisationResult> {
    let (spec, start) = problem.design_problem()?;
    let (mut nlp, x0) = StudyProblem::starting_at(spec, &start)?;
    optimizer.minimise(&mut nlp, &x0, &mut |_| {})
}

/// Largest problem (variables) the comparison with SLSQP runs on: its least-squares
/// subproblem is dense, O(n³) per iteration.
pub const SLSQP_MAX_ELEMENTS: usize = 200;

/// The reference run of the `slsqp` crate on the same problem, timed like linkopt's SQP.
#[derive(Clone, Debug, Serialize)]
pub struct ReferenceRun {
    pub solver: String,
    pub status: String,
    pub median_time_s: f64,
    pub iterations: usize,
    pub evaluations: usize,
    /// The objective as the program states it (scaled, lower is better).
    pub objective: f64,
    pub max_violation: f64,
}

/// Median wall time (s) of one evaluation of values and gradients at the start design.
pub fn evaluation_baseline(problem: &Problem, repeats: usize) -> Result<f64> {
    let (spec, start) = problem.design_problem()?;
    let (mut nlp, x0) = StudyProblem::starting_at(spec, &start)?;
    let mut times = Vec::with_capacity(repeats);
    for k in 0..repeats {
        // Perturb the point so that no cached analysis is reused.
        let mut x = x0.clone();
        x[0] *= 1.0 + 1e-9 * (k + 1) as f64;
        let t = Instant::now();
        nlp.values(&x)?;
        nlp.gradients(&x)?;
        times.push(t.elapsed().as_secs_f64());
    }
    Ok(median(&mut times))
}

pub fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n == 0 {
        return f64::NAN;
    }
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// One row of the benchmark report.
#[derive(Clone, Debug, Serialize)]
pub struct BenchRow {
    pub problem: String,
    pub n_elements: usize,
    pub status: String,
    pub repeats: usize,
    /// Median optimiser wall time, s.
    pub median_time_s: f64,
    pub iterations: usize,
    pub evaluations: usize,
    /// Median time of one evaluation (values + gradients) at the start design, s.
    pub baseline_evaluation_s: f64,
    /// median_time_s / baseline_evaluation_s.
    pub time_in_evaluations: f64,
    pub qp_time_share: f64,
    /// linkopt's program objective (scaled, lower is better).
    pub objective: f64,
    pub max_violation: f64,
    /// SLSQP on the same problem object in the same run (up to [`SLSQP_MAX_ELEMENTS`]).
    pub slsqp: Option<ReferenceRun>,
    /// median_time_s / slsqp.median_time_s.
    pub time_ratio_to_slsqp: Option<f64>,
    /// (objective − slsqp objective) / |slsqp objective|: negative where linkopt's SQP
    /// found the better point.
    pub objective_gap_to_slsqp: Option<f64>,
}

/// Benchmark `problem` (named `name` in the report) at its own element count or at
/// `elements`, `repeats` ≥ 1 times.
pub fn bench_problem(
    name: &str,
    problem: &Problem,
    elements: Option<usize>,
    repeats: usize,
) -> Result<BenchRow> {
    if repeats == 0 {
        return Err(crate::Error::argument(
            "--repeat",
            "must be at least 1, got 0",
        ));
    }
    let mut problem = problem.clone();
    if let Some(n) = elements {
        problem.remesh(n)?;
    }
    let mut times = Vec::with_capacity(repeats);
    let mut last = None;
    for _ in 0..repeats {
        let t = Instant::now();
        let r = solve(&problem)?;
        times.push(t.elapsed().as_secs_f64());
        last = Some(r);
    }
    let r = last.expect("at least one run");
    let median_time_s = median(&mut times);
    let baseline = evaluation_baseline(&problem, 5)?;
    let slsqp = if problem.link.n_elements() <= SLSQP_MAX_ELEMENTS {
        let optimizer = crate::optim::adapters::Slsqp::default();
        let mut times = Vec::with_capacity(repeats);
        let mut last = None;
        for _ in 0..repeats {
            let t = Instant::now();
            let run = solve_with(&problem, &optimizer)?;
            times.push(t.elapsed().as_secs_f64());
            last = Some(run);
        }
        let run = last.expect("at least one run");
        Some(ReferenceRun {
            solver: optimizer.name().to_string(),
            status: run.status.as_str().to_string(),
            median_time_s: median(&mut times),
            iterations: run.effort.iterations,
            evaluations: run.effort.evaluations,
            objective: run.objective,
            max_violation: run.max_violation,
        })
    } else {
        None
    };
    Ok(BenchRow {
        problem: name.to_string(),
        n_elements: problem.link.n_elements(),
        status: r.status.as_str().to_string(),
        repeats,
        median_time_s,
        iterations: r.effort.iterations,
        evaluations: r.effort.evaluations,
        baseline_evaluation_s: baseline,
        time_in_evaluations: median_time_s / baseline,
        qp_time_share: r.effort.qp_time_s / r.effort.wall_time_s,
        objective: r.objective,
        max_violation: r.max_violation,
        time_ratio_to_slsqp: slsqp.as_ref().map(|s| median_time_s / s.median_time_s),
        objective_gap_to_slsqp: slsqp
            .as_ref()
            .map(|s| (r.objective - s.objective) / s.objective.abs().max(1e-300)),
        slsqp,
    })
}

/// The shipped problems with an `[optimise]` section, by name: what `linkopt bench` times
/// when it is given no files.
pub fn shipped_optimisation_problems() -> Result<Vec<(String, Problem)>> {
    crate::shipped::PROBLEMS
        .iter()
        .map(|(name, text)| {
            Problem::from_toml(text, &format!("problems/{name}.toml"))
                .map(|p| (name.to_string(), p))
        })
        .filter(|r| !matches!(r, Ok((_, p)) if p.optimise.is_none()))
        .collect()
}

/// The two problems of the scaling study (max beam f1, min tip deflection), shipped.
pub fn scaling_problems() -> Result<Vec<(String, Problem)>> {
    [
        "thesis-prob2-max-beam-f1",
        "thesis-prob1-min-tip-deflection",
    ]
    .iter()
    .map(|name| {
        let text = crate::shipped::problem_text(name).expect("a shipped problem");
        Problem::from_toml(text, &format!("problems/{name}.toml")).map(|p| (name.to_string(), p))
    })
    .collect()
}

pub mod compare;
pub mod select;
pub mod suite;
