//! `linkopt bench --out DIR`: several optimisers on the same problem objects, one row per
//! solver and problem, written as `bench.csv`, `bench.md` and `bench.svg` (a Dolan–Moré
//! performance profile).
//!
//! Every row is judged by the same rules whatever the solver reports of itself: the KKT
//! error is measured afresh at the final point ([`crate::optim::kkt_measure`]), the gap
//! is taken to the best feasible objective any solver reached on that problem in the run,
//! and a problem counts as solved by a solver when its point is feasible and within
//! [`SOLVED_GAP`] of that best.

use super::median;
use crate::error::{Error, Result};
use crate::optim::adapters::{AugmentedLagrangian, Cobyla, OptimalityCriteria, Slsqp};
use crate::optim::{
    kkt_measure, HessianKind, NlpProblem, OptimisationResult, Optimizer, Sqp, SqpSettings,
};
use crate::spec::{ArmProblem, Problem, SpatialArmProblem};
use crate::study::StudyProblem;
use serde::Serialize;
use std::time::Instant;

/// Relative gap to the best objective under which a feasible result counts as solved.
pub const SOLVED_GAP: f64 = 1e-6;
/// Largest violation (scaled) of a feasible result.
pub const FEASIBLE: f64 = 1e-6;
/// Largest problem (variables) the dense comparison solvers (SLSQP, the augmented
/// Lagrangian) are run on.
pub const SMALL_SOLVER_MAX_ELEMENTS: usize = 200;
/// Largest problem COBYLA is run on: its simplex linear algebra costs O(n³) per
/// iteration; at 200 variables one run was still going after 5 minutes, at 100 one takes
/// over 30 s and ends at its evaluation limit.
pub const COBYLA_MAX_ELEMENTS: usize = 50;

/// A problem the comparison runs: a single link's `[optimise]`, or an arm's
/// `[arm.optimise]` / `[spatial_arm.optimise]` (the worst case over its configurations).
#[derive(Clone, Debug)]
pub enum BenchProblem {
    Link(Box<Problem>),
    Arm(Box<ArmProblem>),
    SpatialArm(Box<SpatialArmProblem>),
}

impl BenchProblem {
    /// The design's element count.
    pub fn n_elements(&self) -> usize {
        match self {
            BenchProblem::Link(p) => p.link.n_elements(),
            BenchProblem::Arm(p) => p.arm.flexible_links().map(|l| l.n_elements()).sum(),
            BenchProblem::SpatialArm(p) => p.arm.n_elements(),
        }
    }

    /// linkopt's SQP settings: the file's for a link, the defaults for an arm.
    fn sqp_settings(&self) -> SqpSettings {
        match self {
            BenchProblem::Link(p) => p.sqp_settings(),
            _ => SqpSettings::default(),
        }
    }

    /// A fresh program and its start point.
    pub fn program(&self) -> Result<(Box<dyn NlpProblem>, Vec<f64>)> {
        use crate::app::arm::arm_program;
        let missing = |table: &str| Error::invalid(table, "missing: nothing to optimise");
        Ok(match self {
            BenchProblem::Link(p) => {
                let (spec, start) = p.design_problem()?;
                let (nlp, x0) = StudyProblem::starting_at(spec, &start)?;
                (Box::new(nlp), x0)
            }
            BenchProblem::Arm(p) => {
                let o = p.optimise.as_ref().ok_or_else(|| missing("arm.optimise"))?;
                let mut nlp = arm_program(&p.arm, o, &p.file)?;
                let x0 = nlp.start_point()?;
                (Box::new(nlp), x0)
            }
            BenchProblem::SpatialArm(p) => {
                let o = p
                    .optimise
                    .as_ref()
                    .ok_or_else(|| missing("spatial_arm.optimise"))?;
                let mut nlp = arm_program(&p.arm, o, &p.file)?;
                let x0 = nlp.start_point()?;
                (Box::new(nlp), x0)
            }
        })
    }

    /// One run of `optimizer` (the choice `solver`) on a fresh program. linkopt's default
    /// SQP on a link starts where its `optimise` starts, from the coarse levels' optimum
    /// (see [`crate::app::coarse_to_fine`]), their time included; every other solver, the
    /// SQP's variants among them, from the file's start design.
    fn solve(&self, solver: SolverChoice, optimizer: &dyn Optimizer) -> Result<OptimisationResult> {
        let (mut nlp, x0) = match (self, solver) {
            (BenchProblem::Link(p), SolverChoice::Sqp) => {
                let (nlp, x0) = super::sqp_program(p)?;
                (Box::new(nlp) as Box<dyn NlpProblem>, x0)
            }
            _ => self.program()?,
        };
        optimizer.minimise(nlp.as_mut(), &x0, &mut |_| {})
    }
}

/// The optimisers `bench --solvers` knows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SolverChoice {
    /// linkopt's SQP with the problem file's settings (by default the problem's own
    /// Lagrangian Hessian where it has one).
    Sqp,
    /// The same with `hessian = "bfgs"`: the curvature learnt by BFGS.
    SqpBfgs,
    /// The same with `hessian = "exact"` (what the default now does; the name stays).
    SqpExact,
    /// The same with `qp_warm_start = true`: the last QP's active set tried before
    /// clarabel.
    SqpWarm,
    Slsqp,
    Cobyla,
    /// Augmented Lagrangian on argmin's L-BFGS.
    AugLag,
    /// Optimality criteria (one linear resource constraint only).
    Oc,
    /// NLopt's SLSQP, MMA and CCSAQ (built with the `nlopt` feature).
    NloptSlsqp,
    NloptMma,
    NloptCcsaq,
    /// IPOPT with a limited-memory Hessian (built with the `ipopt` feature).
    Ipopt,
}

/// What the `nlopt` feature's build needs.
const NLOPT_BUILD: &str = "cmake builds the NLopt library";
/// What the `ipopt` feature's build needs.
const IPOPT_BUILD: &str = "it links the system's IPOPT: apt-get install coinor-libipopt-dev \
                           libclang-dev, and on Debian set IPOPT_NO_PKG_CONFIG=1";

impl SolverChoice {
    pub const ALL: [SolverChoice; 6] = [
        SolverChoice::Sqp,
        SolverChoice::SqpBfgs,
        SolverChoice::Slsqp,
        SolverChoice::Cobyla,
        SolverChoice::AugLag,
        SolverChoice::Oc,
    ];

    /// Accepted by name but not run by default.
    pub const ALSO: [SolverChoice; 2] = [SolverChoice::SqpExact, SolverChoice::SqpWarm];

    pub fn name(&self) -> &'static str {
        match self {
            SolverChoice::Sqp => "sqp",
            SolverChoice::SqpBfgs => "sqp-bfgs",
            SolverChoice::SqpExact => "sqp-exact",
            SolverChoice::SqpWarm => "sqp-warm",
            SolverChoice::Slsqp => "slsqp",
            SolverChoice::Cobyla => "cobyla",
            SolverChoice::AugLag => "auglag",
            SolverChoice::Oc => "oc",
            SolverChoice::NloptSlsqp => "nlopt-slsqp",
            SolverChoice::NloptMma => "nlopt-mma",
            SolverChoice::NloptCcsaq => "nlopt-ccsaq",
            SolverChoice::Ipopt => "ipopt",
        }
    }

    /// The solvers behind a cargo feature, with the feature and what its build needs.
    pub const OPTIONAL: [(SolverChoice, &'static str, &'static str); 4] = [
        (SolverChoice::NloptSlsqp, "nlopt", NLOPT_BUILD),
        (SolverChoice::NloptMma, "nlopt", NLOPT_BUILD),
        (SolverChoice::NloptCcsaq, "nlopt", NLOPT_BUILD),
        (SolverChoice::Ipopt, "ipopt", IPOPT_BUILD),
    ];

    /// The choice named `name` (as on the command line).
    pub fn parse(name: &str) -> Result<SolverChoice> {
        if let Some((s, feature, build)) = Self::OPTIONAL.into_iter().find(|s| s.0.name() == name) {
            if s.built() {
                return Ok(s);
            }
            return Err(Error::argument(
                "--solvers",
                format!(
                    "'{name}' needs the {feature} feature: cargo build --release --features \
                     {feature} ({build})"
                ),
            ));
        }
        Self::ALL
            .into_iter()
            .chain(Self::ALSO)
            .find(|s| s.name() == name)
            .ok_or_else(|| {
                let known: Vec<&str> = Self::ALL
                    .iter()
                    .chain(Self::ALSO.iter())
                    .chain(Self::OPTIONAL.iter().map(|s| &s.0))
                    .map(|s| s.name())
                    .collect();
                Error::argument(
                    "--solvers",
                    format!("unknown solver '{name}' (known: {})", known.join(", ")),
                )
            })
    }

    /// Whether this build has the solver.
    pub fn built(&self) -> bool {
        let feature = Self::OPTIONAL.iter().find(|o| o.0 == *self).map(|o| o.1);
        let compiled = [
            ("nlopt", cfg!(feature = "nlopt")),
            ("ipopt", cfg!(feature = "ipopt")),
        ];
        feature.is_none_or(|f| compiled.iter().any(|&(name, on)| name == f && on))
    }

    /// Whether the solver is run on a problem of `n` elements.
    fn runs_at(&self, n: usize) -> bool {
        match self {
            SolverChoice::Sqp
            | SolverChoice::SqpBfgs
            | SolverChoice::SqpExact
            | SolverChoice::SqpWarm => true,
            SolverChoice::Oc => true,
            SolverChoice::Cobyla => n <= COBYLA_MAX_ELEMENTS,
            // MMA and CCSAQ are O(n) per iteration; NLopt's SLSQP is dense like the crate's.
            SolverChoice::NloptMma | SolverChoice::NloptCcsaq => true,
            // The dense Jacobian and limited-memory Hessian are O(n m) per iteration.
            SolverChoice::Ipopt => true,
            _ => n <= SMALL_SOLVER_MAX_ELEMENTS,
        }
    }

    fn optimizer(&self, problem: &BenchProblem) -> Box<dyn Optimizer> {
        match self {
            SolverChoice::Sqp => Box::new(Sqp::new(problem.sqp_settings())),
            SolverChoice::SqpBfgs => Box::new(Sqp::new(SqpSettings {
                hessian: HessianKind::Bfgs,
                ..problem.sqp_settings()
            })),
            SolverChoice::SqpExact => Box::new(Sqp::new(SqpSettings {
                hessian: HessianKind::Exact,
                ..problem.sqp_settings()
            })),
            SolverChoice::SqpWarm => Box::new(Sqp::new(SqpSettings {
                qp_warm_start: true,
                ..problem.sqp_settings()
            })),
            SolverChoice::Slsqp => Box::new(Slsqp::default()),
            SolverChoice::Cobyla => Box::new(Cobyla::default()),
            SolverChoice::AugLag => Box::new(AugmentedLagrangian::default()),
            SolverChoice::Oc => Box::new(OptimalityCriteria::default()),
            #[cfg(feature = "nlopt")]
            SolverChoice::NloptSlsqp => nlopt_solver(NloptMethod::Slsqp),
            #[cfg(feature = "nlopt")]
            SolverChoice::NloptMma => nlopt_solver(NloptMethod::Mma),
            #[cfg(feature = "nlopt")]
            SolverChoice::NloptCcsaq => nlopt_solver(NloptMethod::Ccsaq),
            #[cfg(not(feature = "nlopt"))]
            SolverChoice::NloptSlsqp | SolverChoice::NloptMma | SolverChoice::NloptCcsaq => {
                unreachable!("refused by SolverChoice::parse without the nlopt feature")
            }
            #[cfg(feature = "ipopt")]
            SolverChoice::Ipopt => Box::new(crate::optim::adapters::ipopt::IpoptSolver::default()),
            #[cfg(not(feature = "ipopt"))]
            SolverChoice::Ipopt => {
                unreachable!("refused by SolverChoice::parse without the ipopt feature")
            }
        }
    }
}

#[cfg(feature = "nlopt")]
use crate::optim::adapters::nlopt::{NloptMethod, NloptSolver};

#[cfg(feature = "nlopt")]
fn nlopt_solver(method: NloptMethod) -> Box<dyn Optimizer> {
    Box::new(NloptSolver::new(method))
}

/// One row of `bench.csv`: one solver on one problem.
#[derive(Clone, Debug, Serialize)]
pub struct SolverRow {
    pub solver: String,
    /// The problem file's stem (with `@N` when remeshed to N elements).
    pub problem: String,
    pub n_elements: usize,
    /// The solver's status, `skipped` where it is not run at this size, or
    /// `not-applicable` where it does not take this kind of problem.
    pub status: String,
    /// The program's objective (scaled, lower is better; the same scaling for every solver).
    pub objective: f64,
    /// The best feasible objective of any solver on this problem in the run.
    pub best_known: f64,
    /// (objective − best_known) / |best_known|.
    pub gap: f64,
    /// KKT error measured at the final point with freshly estimated multipliers.
    pub kkt_error: f64,
    pub max_violation: f64,
    pub iterations: usize,
    pub evaluations: usize,
    pub gradient_evaluations: usize,
    /// Median wall time over the repeats, s.
    pub wall_time_s: f64,
    /// Timed runs: the repeats asked for, or one where a run took [`TIMED_ONCE_ABOVE_S`]
    /// or longer.
    pub repeats: usize,
    /// Feasible and within [`SOLVED_GAP`] of the best.
    pub solved: bool,
    /// `gap` by its suite name: to the best objective any solver reached from the same
    /// start in this run (a multi-start row is not one of them).
    pub gap_same_start: f64,
    /// (objective − best known) / |best known|: to the best objective known for the
    /// problem, the suite's committed value or a better one found in this run (a
    /// multi-start row's included); without a suite, the run's best.
    pub gap_best_known: f64,
}

impl SolverRow {
    /// Feasible (violation ≤ [`FEASIBLE`]) with a finite objective: a row that can hold
    /// the best objective.
    pub fn is_feasible(&self) -> bool {
        self.max_violation <= FEASIBLE && self.objective.is_finite()
    }

    fn not_run(solver: SolverChoice, problem: &str, n: usize, status: &str) -> SolverRow {
        SolverRow {
            solver: solver.name().into(),
            problem: problem.into(),
            n_elements: n,
            status: status.into(),
            objective: f64::NAN,
            best_known: f64::NAN,
            gap: f64::NAN,
            kkt_error: f64::NAN,
            max_violation: f64::NAN,
            iterations: 0,
            evaluations: 0,
            gradient_evaluations: 0,
            wall_time_s: f64::NAN,
            repeats: 0,
            solved: false,
            gap_same_start: f64::NAN,
            gap_best_known: f64::NAN,
        }
    }
}

/// A run shorter than this (s) is taken as a warm-up and the next run of the same solver
/// is timed instead; a longer one is timed as it is. Timed straight after COBYLA's run (a
/// second of other code and data), the SQP's Prob-I run took 0.33-0.49 ms against
/// 0.24-0.31 ms after its own, SLSQP's 0.53 against 0.52: a cold start costs a fixed few
/// tenths of a millisecond, which matters for short runs only.
pub const WARM_UP_BELOW_S: f64 = 0.05;

/// A solver whose timed run takes this long (s) or longer is timed once: its median would
/// cost minutes (COBYLA, the augmented Lagrangian on the larger problems) and a run this
/// long varies by a few per cent, not by the factor of the short ones.
pub const TIMED_ONCE_ABOVE_S: f64 = 1.0;

/// Run every solver of `solvers` on `problem` `repeats` times (once where a run takes
/// [`TIMED_ONCE_ABOVE_S`] or longer); `progress` is told each row as it is finished.
///
/// The repeats are interleaved (one run of every solver, then the next round), so that a
/// drift in the machine's speed (another tenant, the clock) falls on every solver alike
/// and the same-run ratios stay fair: run solver by solver, a slow spell during one
/// solver's block moved a ratio by up to 1.5× on this machine. Each timed run of a short
/// solve follows an untimed run of the same solver, so that every solver is timed with
/// its own code and data in the caches whatever ran before it (see [`WARM_UP_BELOW_S`]).
pub fn compare_solvers(
    name: &str,
    problem: &BenchProblem,
    solvers: &[SolverChoice],
    repeats: usize,
    progress: &mut dyn FnMut(&SolverRow),
) -> Result<Vec<SolverRow>> {
    if repeats == 0 {
        return Err(Error::argument("--repeat", "must be at least 1, got 0"));
    }
    let n = problem.n_elements();
    /// One solver's runs so far.
    struct Runs {
        solver: SolverChoice,
        optimizer: Option<Box<dyn Optimizer>>,
        times: Vec<f64>,
        last: Option<OptimisationResult>,
        /// Why it has no row of results ("skipped", "not-applicable").
        not_run: Option<&'static str>,
    }
    let mut runs: Vec<Runs> = solvers
        .iter()
        .map(|&solver| {
            let runs_here = solver.runs_at(n);
            Runs {
                solver,
                optimizer: runs_here.then(|| solver.optimizer(problem)),
                times: Vec::with_capacity(repeats),
                last: None,
                not_run: (!runs_here).then_some("skipped"),
            }
        })
        .collect();
    for _ in 0..repeats {
        // A solver whose timed run took `TIMED_ONCE_ABOVE_S` or more is not run again.
        let more = |r: &&mut Runs| {
            r.not_run.is_none() && r.times.last().is_none_or(|&t| t < TIMED_ONCE_ABOVE_S)
        };
        for run in runs.iter_mut().filter(more) {
            let optimizer = run.optimizer.as_ref().expect("a solver that runs");
            // A short run was a warm-up: the next one is timed (see `WARM_UP_BELOW_S`).
            let timed = |problem: &BenchProblem| {
                let t = Instant::now();
                problem
                    .solve(run.solver, optimizer.as_ref())
                    .map(|r| (r, t.elapsed()))
            };
            let outcome = match timed(problem) {
                Ok((_, elapsed)) if elapsed.as_secs_f64() < WARM_UP_BELOW_S => timed(problem),
                other => other,
            };
            match outcome {
                Ok((r, elapsed)) => {
                    run.times.push(elapsed.as_secs_f64());
                    run.last = Some(r);
                }
                // An optimiser that refuses the problem's form (OC with a nonlinear
                // constraint) is a row, not the end of the benchmark.
                Err(Error::Invalid { .. }) if run.solver == SolverChoice::Oc => {
                    run.not_run = Some("not-applicable");
                }
                Err(e) => return Err(e),
            }
        }
    }
    let mut rows = Vec::with_capacity(runs.len());
    for mut run in runs {
        let solver = run.solver;
        let (Some(r), None) = (run.last.take(), run.not_run) else {
            let row = SolverRow::not_run(solver, name, n, run.not_run.unwrap_or("skipped"));
            progress(&row);
            rows.push(row);
            continue;
        };
        let kkt_error = measured_kkt_error(problem, &r.x);
        let row = SolverRow {
            solver: solver.name().into(),
            problem: name.into(),
            n_elements: n,
            status: r.status.as_str().into(),
            objective: r.objective,
            best_known: f64::NAN,
            gap: f64::NAN,
            kkt_error,
            max_violation: r.max_violation,
            iterations: r.effort.iterations,
            evaluations: r.effort.evaluations,
            gradient_evaluations: r.effort.gradient_evaluations,
            repeats: run.times.len(),
            wall_time_s: median(&mut run.times),
            solved: false,
            gap_same_start: f64::NAN,
            gap_best_known: f64::NAN,
        };
        progress(&row);
        rows.push(row);
    }
    let best = best_feasible(&rows);
    for r in &mut rows {
        if best.is_finite() && r.objective.is_finite() {
            r.best_known = best;
            r.gap = relative_gap(r.objective, best);
            r.solved = r.is_feasible() && r.gap <= SOLVED_GAP;
            r.gap_same_start = r.gap;
            r.gap_best_known = r.gap;
        }
    }
    Ok(rows)
}

/// (objective − best) / |best|: how far above the best an objective is, relative.
pub fn relative_gap(objective: f64, best: f64) -> f64 {
    (objective - best) / best.abs().max(1e-300)
}

/// The lowest objective among the feasible rows (+∞ where none is).
pub fn best_feasible(rows: &[SolverRow]) -> f64 {
    rows.iter()
        .filter(|r| r.is_feasible())
        .map(|r| r.objective)
        .fold(f64::INFINITY, f64::min)
}

/// Measure every row's `gap_best_known` against `best_known` (ignored unless finite).
pub fn set_best_known(rows: &mut [SolverRow], best_known: f64) {
    if !best_known.is_finite() {
        return;
    }
    for r in rows.iter_mut().filter(|r| r.objective.is_finite()) {
        r.gap_best_known = relative_gap(r.objective, best_known);
    }
}

/// The name of the multi-start row of `starts` starts.
pub fn multistart_name(starts: usize) -> String {
    format!("sqp-starts{starts}")
}

/// linkopt's SQP from `starts` seeded starts (start 1 the file's, see
/// [`crate::study::multistart`]), the best kept, timed once: a row beside the solvers of
/// the same problem, whose `gap_same_start` is measured against them.
pub fn multistart_row(
    name: &str,
    problem: &Problem,
    starts: usize,
    seed: u64,
    same_start: &[SolverRow],
) -> Result<SolverRow> {
    let t = Instant::now();
    let design = crate::app::optimise::optimise_multistart(
        problem,
        starts,
        seed,
        crate::study::shard::Shard::WHOLE,
        &|| {},
    )?;
    let wall_time_s = t.elapsed().as_secs_f64();
    let r = &design.result;
    let x = &r.x;
    let kkt_error = measured_kkt_error(&BenchProblem::Link(Box::new(problem.clone())), x);
    let best = best_feasible(same_start);
    let gap = if best.is_finite() {
        relative_gap(r.objective, best)
    } else {
        f64::NAN
    };
    let mut row = SolverRow {
        solver: multistart_name(starts),
        problem: name.into(),
        n_elements: problem.link.n_elements(),
        status: r.status.as_str().into(),
        objective: r.objective,
        best_known: best,
        gap,
        kkt_error,
        max_violation: r.max_violation,
        // The best start's effort; the wall time is the whole run's.
        iterations: r.effort.iterations,
        evaluations: r.effort.evaluations,
        gradient_evaluations: r.effort.gradient_evaluations,
        wall_time_s,
        repeats: 1,
        solved: false,
        gap_same_start: gap,
        gap_best_known: gap,
    };
    row.solved = row.is_feasible() && gap <= SOLVED_GAP;
    Ok(row)
}

/// The KKT error at `x` on a fresh copy of the problem (NaN where it cannot be measured).
fn measured_kkt_error(problem: &BenchProblem, x: &[f64]) -> f64 {
    let measure = || -> Result<f64> {
        let (mut nlp, _) = problem.program()?;
        nlp.accept(x)?;
        Ok(kkt_measure::measure(nlp.as_mut(), x)?.error())
    };
    measure().unwrap_or(f64::NAN)
}
