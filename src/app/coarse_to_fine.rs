//! Coarse-to-fine starts: the optimum on half the elements as the start on all of them.
//!
//! A profile's optimum can hold a feature one element wide, and then the same feature one
//! element further along is a local optimum of its own. The bandwidth f2 − f1 is the plain
//! case: its optimum thins the link to a near-hinge (a waist) in one element, and with
//! the waist in element 5, 6 or 7 of the section 3.6 link (n = 20, ≤ 1.3 M, µ = 0.05) the
//! SQP converges to 102.34, 104.96 or 106.02 Hz, each a KKT point. A path from the uniform
//! start places the waist in its first two or three steps, where its model knows least
//! (which element it picks moved with the curvature model and the move limit, and no
//! setting picked the best one everywhere), and never moves it again.
//!
//! On ⌊n/2⌋ elements the candidate places are half as many and twice as far apart, and
//! the coarse optimum's profile, sampled at the fine elements' midpoints, starts the fine
//! run near the best of them. The coarse run is itself started the same way, down to
//! [`COARSEST_ELEMENTS`] (grid sequencing, as multigrid methods start a fine grid).
//!
//! Measured on the thesis quality suite (`bench --suite thesis`, 100 problems, the SQP
//! from each problem's own start against SLSQP, the SQP with BFGS and the augmented
//! Lagrangian from the same start): the SQP ended more than 1e-4 below one of them on 7
//! problems without the coarse starts and on none with them, and its mean gap to the best
//! objective known fell from 3.5e-3 to 4.0e-4. Starting from the coarse optimum alone
//! (one level, 20 → 10) left three problems below a peer; changing the curvature model or
//! the move limit instead left three to seven.
//!
//! The levels cost time: on the 16 shipped thesis-link problems the median run took 1.55 ×
//! as long as from the file's start alone (0.79 … 1.70 ×; the 20-element runs take
//! 0.3 … 14 ms), still 0.13 … 0.80 × the slsqp crate's time in the same run.
//!
//! A coarse level that cannot be set up (too few elements for the modes asked for), fails
//! or does not converge leaves the start as it was at that level; the levels run are
//! reported (`summary.json`'s `coarse_levels`). `coarse_to_fine = false` in `[optimise]`
//! turns the coarse starts off.

use crate::error::Result;
use crate::optim::{Optimizer, Sqp, SqpSettings, Status};
use crate::spec::Problem;
use crate::study::StudyProblem;
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// The fewest elements a coarse level has: a level of n elements is run where
/// ⌊n/2⌋ ≥ this.
pub const COARSEST_ELEMENTS: usize = 5;

/// The coarse levels' tolerances: they only place the fine run's start. Looser ones
/// (1e-3) saved 3 % of the time on the 16 shipped thesis-link problems and raised the
/// suite's mean gap to the best known from 4.0e-4 to 4.4e-4.
const COARSE_TOLERANCE: f64 = 1e-5;
const COARSE_ACCEPTABLE_TOLERANCE: f64 = 1e-4;

/// A coarse level gets at most this many iterations: it only places a start, and a hard
/// one must not cost more than the run it serves. Max f1 with d ≥ 0.01 d at 400 elements
/// converges in 113 iterations (0.9 s) from the uniform start; its 100-element level ends
/// infeasible after 42 iterations and its 200-element level used all 300, which made the
/// run 6.9 s long (1.6 s with the cap).
/// The committed results' levels converge in at most 41.
const COARSE_MAX_ITERATIONS: usize = 60;

/// One coarse level's run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CoarseLevel {
    pub elements: usize,
    pub status: Status,
    pub iterations: usize,
    pub evaluations: usize,
    /// Kept out of the files, which are the same bytes for the same input (the summary's
    /// `wall_time_s` includes it).
    #[serde(skip, default)]
    pub wall_time_s: f64,
}

/// The start a run on the problem's own mesh begins from, and the coarse levels that
/// placed it (coarsest first).
#[derive(Clone, Debug)]
pub struct SequencedStart {
    pub start_m: Vec<f64>,
    pub levels: Vec<CoarseLevel>,
}

/// The optimiser time of coarse levels, s.
pub fn wall_time_s(levels: &[CoarseLevel]) -> f64 {
    levels.iter().map(|l| l.wall_time_s).sum()
}

/// Whether the problem's runs start from the coarse optimum (`[optimise] coarse_to_fine`,
/// on by default).
pub fn enabled(problem: &Problem) -> bool {
    problem
        .optimise
        .as_ref()
        .and_then(|o| o.coarse_to_fine)
        .unwrap_or(true)
}

/// The start for `problem` from `start_m` (m per element): the optimum on ⌊n/2⌋ elements
/// (started the same way) sampled at the elements' midpoints, or `start_m` itself where
/// the coarse starts are off, the mesh is too coarse for them, or the coarse level fails.
pub fn sequenced_start(
    problem: &Problem,
    start_m: &[f64],
    settings: SqpSettings,
) -> Result<SequencedStart> {
    sequenced_start_observed(problem, start_m, settings, &mut |_| {})
}

/// As [`sequenced_start`], telling `on_level` each coarse level's element count as it
/// begins (coarsest first), for a progress display.
pub fn sequenced_start_observed(
    problem: &Problem,
    start_m: &[f64],
    settings: SqpSettings,
    on_level: &mut dyn FnMut(usize),
) -> Result<SequencedStart> {
    let unchanged = |levels| SequencedStart {
        start_m: start_m.to_vec(),
        levels,
    };
    let n = problem.link.n_elements();
    if !enabled(problem) || n / 2 < COARSEST_ELEMENTS {
        return Ok(unchanged(Vec::new()));
    }
    let mut coarse = problem.clone();
    if let Some(o) = coarse.optimise.as_mut() {
        o.start_m = Some(start_m.to_vec());
    }
    // A coarse mesh that cannot carry the problem (too few elements for its modes) ends
    // the sequence here.
    let Ok((spec, coarse_start)) = coarse.remesh(n / 2).and_then(|_| coarse.design_problem())
    else {
        return Ok(unchanged(Vec::new()));
    };
    let SequencedStart {
        start_m: coarse_from,
        mut levels,
    } = sequenced_start_observed(&coarse, &coarse_start, settings, on_level)?;
    let reference = spec.reference.clone();
    on_level(n / 2);
    let t = Instant::now();
    let run = (|| {
        let (mut nlp, x0) = StudyProblem::starting_at(spec, &coarse_from)?;
        let coarse_settings = SqpSettings {
            max_iterations: settings.max_iterations.min(COARSE_MAX_ITERATIONS),
            tolerance: settings.tolerance.max(COARSE_TOLERANCE),
            acceptable_tolerance: settings
                .acceptable_tolerance
                .max(COARSE_ACCEPTABLE_TOLERANCE),
            ..settings
        };
        let result = Sqp::new(coarse_settings).minimise(&mut nlp, &x0, &mut |_| {})?;
        let design = nlp.design_of(&result.x[..nlp.n_vars()])?;
        Ok::<_, crate::Error>((result, design))
    })();
    let wall_time_s = t.elapsed().as_secs_f64();
    let Ok((result, design)) = run else {
        levels.push(CoarseLevel {
            elements: n / 2,
            status: Status::EvaluationFailed,
            iterations: 0,
            evaluations: 0,
            wall_time_s,
        });
        return Ok(unchanged(levels));
    };
    levels.push(CoarseLevel {
        elements: n / 2,
        status: result.status,
        iterations: result.effort.iterations,
        evaluations: result.effort.evaluations,
        wall_time_s,
    });
    if result.status != Status::Converged {
        return Ok(unchanged(levels));
    }
    let fine = reference
        .with_design(design)?
        .design_at_midpoints_of(&problem.link);
    Ok(SequencedStart {
        start_m: fine,
        levels,
    })
}
