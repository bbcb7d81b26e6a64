//! `linkopt bench`: optimiser wall time, iterations and evaluations on the thesis
//! problems, and a scaling study over the element count, each against a baseline measured
//! in the same run (one evaluation of the problem's analyses at the start design).

use crate::error::Result;
use crate::optim::{NlpProblem, OptimisationResult, Optimizer, Sqp};
use crate::spec::Problem;
use crate::study::StudyProblem;
use serde::Serialize;
use std::time::Instant;

/// The optimiser alone on a problem: build the design problem, pick the start point, run
/// the SQP (what `wall_time_s` in `summary.json` times, plus the set-up).
pub fn solve(problem: &Problem) -> Result<OptimisationResult> {
    let (spec, start) = problem.design_problem()?;
    let settings = problem
        .optimise
        .as_ref()
        .and_then(|o| o.solver)
        .unwrap_or_default();
    let mut nlp = StudyProblem::new(spec)?;
    let ratios = nlp.ratios_of(&start);
    let x0 = nlp.start_point(&ratios)?;
    let optimizer: &dyn Optimizer = &Sqp::new(settings);
    optimizer.minimise(&mut nlp, &x0, &mut |_| {})
}

/// Median wall time (s) of one evaluation of values and gradients at the start design.
pub fn evaluation_baseline(problem: &Problem, repeats: usize) -> Result<f64> {
    let (spec, start) = problem.design_problem()?;
    let mut nlp = StudyProblem::new(spec)?;
    let ratios = nlp.ratios_of(&start);
    let x0 = nlp.start_point(&ratios)?;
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
