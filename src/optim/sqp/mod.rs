//! Sequential quadratic programming with an ℓ1 merit function.
//!
//! Each iteration solves the QP of [`super::qp`] at x_k with curvature B_k, measures the KKT
//! conditions at x_k with the QP's multipliers, and (unless converged) takes the step
//! x_{k+1} = x_k + α d_k, where α comes from argmin's backtracking line search with the
//! Armijo condition on
//!
//! ```text
//!   φ(x) = f(x) + μ (Σ|c_E(x)| + Σ max(0, c_I(x))),   μ ≥ 1.1·max|λ|,
//! ```
//!
//! whose directional derivative along the QP step is D = ∇fᵀd − μ(v(x_k) − v_lin(d)) < 0
//! (v the ℓ1 violation, v_lin that of the linearised constraints). B is then updated by
//! damped BFGS from the change of the Lagrangian gradient. A new point that already meets
//! the KKT tolerances with the last QP's multipliers ends the run there: for a Newton step
//! those multipliers are the new point's to second order, and the QP that would only
//! confirm them (the sixth of Prob-I's, which now takes five) is saved.
//!
//! Objective and constraints are scaled by the ∞-norms of their gradients at the start
//! point so that every function enters the QP with unit-size gradients; the problem's
//! variables are expected to be of unit size (the link design problems use area ratios).

mod finish;
mod kkt;
mod line_search;
mod point;
mod program;
mod step;

use super::hessian::{Curvature, HessianKind, SecantModel};
use super::merit::{max_violation, Scaling};
use super::qp::{QpSolution, QpSubproblems};
pub use super::settings::SqpSettings;
use super::{
    ConstraintKind, Effort, Iteration, Kkt, NlpProblem, OptimisationResult, Optimizer, Status,
    Values,
};
use crate::error::Result;
use crate::linalg::dot;
use finish::finish;
use kkt::stalled_status;
use point::Point;
use program::Program;
use std::time::Instant;

/// Why a run ends at an iterate: with its history row written (the usual case), or
/// without (the line search itself failed).
enum Stop {
    Recorded(Status),
    Unrecorded(Status),
}

/// The SQP solver.
#[derive(Clone, Debug, Default)]
pub struct Sqp {
    pub settings: SqpSettings,
}

impl Optimizer for Sqp {
    fn name(&self) -> &str {
        "sqp-clarabel"
    }

    fn minimise(
        &self,
        problem: &mut dyn NlpProblem,
        x0: &[f64],
        observe: &mut dyn FnMut(&Iteration),
    ) -> Result<OptimisationResult> {
        self.run(problem, x0, observe)
    }
}

impl Sqp {
    pub fn new(settings: SqpSettings) -> Self {
        Sqp { settings }
    }

    /// Minimise `problem` from `x0`, calling `observe` after every iteration (for progress
    /// display); returns the result with its status.
    pub fn run(
        &self,
        problem: &mut dyn NlpProblem,
        x0: &[f64],
        observe: &mut dyn FnMut(&Iteration),
    ) -> Result<OptimisationResult> {
        self.settings.validate()?;
        let start = Instant::now();
        let s = &self.settings;
        let (program, x) = Program::new(&*problem, s, x0)?;
        let n = x.len();
        let kinds = &program.kinds;
        let mut effort = Effort::default();

        let (values0, grads0) = evaluate_start(&mut *problem, &x, &mut effort)?;
        let scaling = Scaling::from_start(&grads0);
        let make_point = |x, values, grads| Point::new(x, values, grads, &scaling);
        let mut point = make_point(x, values0, grads0);
        let end = |status, point: &Point, qp: Option<&QpSolution>, kkt, history, effort| {
            finish(
                status, point, qp, &scaling, kinds, kkt, history, effort, start,
            )
        };
        if !point.f.is_finite() || point.c.iter().any(|v| !v.is_finite()) {
            return Ok(end(
                Status::EvaluationFailed,
                &point,
                None,
                Kkt::default(),
                Vec::new(),
                effort,
            ));
        }

        let fixed = Fixed {
            program: &program,
            scaling: &scaling,
            s,
        };
        let mut model = Model::new(s, &program.curved);
        let mut move_limit = s.move_limit;
        let mut qp = QpSubproblems::new(n, program.eq.len(), program.ineq.len(), s.qp_warm_start);
        let mut mu: f64 = 1.0;
        let mut history = Vec::new();
        let mut status = Status::MaxIterations;
        let mut last_qp: Option<QpSolution> = None;
        let mut kkt = Kkt::default();

        let record =
            |iteration, point: &Point, kkt: &Kkt, sol: &QpSolution, step, evaluations, mu| {
                row(iteration, point, kinds, kkt, sol, step, evaluations, mu)
            };
        for iteration in 0..s.max_iterations {
            effort.iterations = iteration;
            let (step_lower, step_upper) = program.step_box(&point.x, move_limit);
            let (sol, used_exact) = model.subproblem(
                &mut *problem,
                &fixed,
                &point,
                (last_qp.as_ref(), iteration),
                &mut qp,
                (&step_lower, &step_upper),
                &mut effort,
            )?;
            let lambda = program.multipliers(&sol);
            kkt = program.kkt(&point, &lambda, &sol);
            let next = next_iterate(
                &mut *problem,
                &fixed,
                (&point, &sol, &lambda, &kkt),
                &mut mu,
                &mut effort,
            )?;
            let (new_x, new_values, it_alpha) = match next {
                Ok(step) => step,
                Err(Stop::Recorded(st)) => {
                    // End the run at this iterate, recording its last row.
                    status = st;
                    let it = record(iteration, &point, &kkt, &sol, 0.0, effort.evaluations, mu);
                    observe(&it);
                    history.push(it);
                    last_qp = Some(sol);
                    break;
                }
                Err(Stop::Unrecorded(st)) => {
                    status = st;
                    break;
                }
            };
            // Adapt the move limit like a trust-region radius.
            let hit_limit = program.hit_move_limit(&sol.step, &point.x, (&step_lower, &step_upper));
            move_limit = adapted_move_limit(move_limit, it_alpha, hit_limit, s);
            let it = record(
                iteration,
                &point,
                &kkt,
                &sol,
                it_alpha,
                effort.evaluations,
                mu,
            );
            observe(&it);
            history.push(it);

            let grads = match accept(&mut *problem, &new_x, &mut effort) {
                Ok(g) => g,
                Err(_) => {
                    status = Status::EvaluationFailed;
                    last_qp = Some(sol);
                    break;
                }
            };
            let new_point = make_point(new_x, new_values, grads);
            // The new point may already be a KKT point with the QP's multipliers, which
            // for a full Newton step are those of the new point to second order: then it
            // is certified without a further QP (and the Hessian that QP would need).
            let kkt_new = program.kkt(&new_point, &lambda, &sol);
            if converged(&kkt_new, s) {
                kkt = kkt_new;
                point = new_point;
                let it = Iteration {
                    qp_status: LAST_QP_MULTIPLIERS.into(),
                    qp_iterations: 0,
                    ..record(
                        iteration + 1,
                        &point,
                        &kkt,
                        &sol,
                        0.0,
                        effort.evaluations,
                        mu,
                    )
                };
                observe(&it);
                history.push(it);
                last_qp = Some(sol);
                effort.iterations = iteration + 1;
                status = Status::Converged;
                break;
            }
            // Damped BFGS on the change of the Lagrangian gradient (same multipliers).
            let (step, y) = step::secant_pair(&point, &new_point, &lambda, &program);
            model.learn(step, y, used_exact);
            point = new_point;
            last_qp = Some(sol);
            effort.iterations = iteration + 1;
        }
        Ok(end(status, &point, last_qp.as_ref(), kkt, history, effort))
    }
}

/// The curvature model across iterations: the secant (BFGS) model, dense or diagonal,
/// and whether the problem's exact Hessian serves instead.
struct Model {
    dense: bool,
    exact: bool,
    /// Whether the settings let the run choose the exact model.
    auto: bool,
    secant: SecantModel,
}

impl Model {
    fn new(s: &SqpSettings, curved: &[bool]) -> Model {
        let n = curved.len();
        let dense = match s.hessian {
            HessianKind::Auto | HessianKind::Exact | HessianKind::Bfgs => n <= s.dense_limit,
            HessianKind::DenseBfgs => true,
            HessianKind::Diagonal => false,
        };
        let auto = matches!(s.hessian, HessianKind::Auto | HessianKind::Exact);
        Model {
            dense,
            exact: auto && dense,
            auto,
            secant: SecantModel::new(Curvature::identity_on(curved, dense)),
        }
    }

    /// This iteration's QP solved in the step box, with the curvature the model gives
    /// (and whether it was the exact one).
    #[allow(clippy::too_many_arguments)]
    fn subproblem(
        &mut self,
        problem: &mut dyn NlpProblem,
        fixed: &Fixed,
        point: &Point,
        (last_qp, iteration): (Option<&QpSolution>, usize),
        qp: &mut QpSubproblems,
        (step_lower, step_upper): (&[f64], &[f64]),
        effort: &mut Effort,
    ) -> Result<(QpSolution, bool)> {
        let Fixed {
            program,
            scaling,
            s,
        } = *fixed;
        let kinds = &program.kinds;
        // The exact model needs the Lagrangian's multipliers, the last QP's: from the
        // second iteration on, and only those of a QP whose linearised constraints were
        // compatible (an elastic QP's multipliers are its penalty ρ on every violated
        // row, not the Lagrangian's).
        let known = last_qp.filter(|q| q.elastic_violation <= s.feasibility_tolerance);
        // Above the dense limit, a run the diagonal model has not converged in
        // `exact_after` iterations asks for the exact model (see `SqpSettings`).
        let late_exact = self.auto
            && !self.exact
            && iteration >= s.exact_after
            && point.x.len() <= s.exact_limit;
        // The first iteration has no multipliers yet: the objective's own Hessian serves
        // where it is convex (see `step::ModelMultipliers::NoneYet`).
        let lambda_known = known.map(|q| program.multipliers(q));
        let multipliers = match &lambda_known {
            Some(lambda) if self.exact || late_exact => Some(step::ModelMultipliers::Qp(lambda)),
            None if self.exact && iteration == 0 => Some(step::ModelMultipliers::NoneYet),
            _ => None,
        };
        let exact_model = match multipliers {
            Some(m) => step::exact_curvature(
                problem,
                point,
                m,
                scaling,
                kinds,
                (&program.lower, &program.upper),
                &program.curved,
                &program.reciprocal,
                effort,
            )?,
            None => None,
        };
        if exact_model.is_some() && !self.dense {
            // The switch: the QP's P becomes dense, and so does the BFGS fallback (where
            // the Hessian cannot be had at a later point).
            self.dense = true;
            self.exact = true;
            self.secant.densify();
        }
        let used_exact = exact_model.is_some();
        let model = match exact_model {
            Some(model) => model,
            None => self.secant.current().scaled(&program.dy_dx(&point.x)),
        }
        .sparsest();
        let sol = step::solve_qp(
            qp,
            &model,
            point,
            (&program.eq, &program.ineq),
            (step_lower, step_upper, &program.curved),
            s.elastic_penalty,
            effort,
        )?;
        Ok((sol, used_exact))
    }

    /// Learn the secant pair of a step (kept for later where the step's model was exact).
    fn learn(&mut self, step: Vec<f64>, y: Vec<f64>, used_exact: bool) {
        if used_exact {
            self.secant.defer(step, y);
        } else {
            self.secant.update(&step, &y);
        }
    }
}

/// The next iterate: x, its values and the step length that reached it.
type NextIterate = (Vec<f64>, Values, f64);

/// What a run holds fixed: the program, its scaling and the settings.
#[derive(Clone, Copy)]
struct Fixed<'a> {
    program: &'a Program,
    scaling: &'a Scaling,
    s: &'a SqpSettings,
}

/// The step to the next iterate (x, its values, the step length), or the status the run
/// ends with here, from the iterate and what its QP found.
fn next_iterate(
    problem: &mut dyn NlpProblem,
    fixed: &Fixed,
    (point, sol, lambda, kkt): (&Point, &QpSolution, &[f64], &Kkt),
    mu: &mut f64,
    effort: &mut Effort,
) -> Result<std::result::Result<NextIterate, Stop>> {
    let Fixed {
        program,
        scaling,
        s,
    } = *fixed;
    let qp_ok = matches!(
        sol.status,
        clarabel::solver::SolverStatus::Solved | clarabel::solver::SolverStatus::AlmostSolved
    );
    if !qp_ok {
        return Ok(Err(Stop::Recorded(Status::QpFailed)));
    }
    if converged(kkt, s) {
        return Ok(Err(Stop::Recorded(Status::Converged)));
    }
    // Penalty parameter: never decreased, so the merit stays the same function between
    // iterations once it is large enough.
    let lambda_max = lambda.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    *mu = mu.max(1.1 * lambda_max + 1e-3);
    let d = &sol.step;
    let (slope, v0) = step::merit_slope(point, d, &program.kinds, *mu);
    if slope >= 0.0 || dot(d, d) == 0.0 {
        // No descent: at this accuracy the point is as good as the QP can tell.
        return Ok(Err(Stop::Recorded(stalled_status(sol, kkt, s))));
    }
    let searched = line_search::search(
        problem,
        &line_search::Search {
            point,
            d,
            slope,
            phi0: point.f + *mu * v0,
            mu: *mu,
            lambda,
            kinds: &program.kinds,
            scaling,
            lower: &program.lower,
            upper: &program.upper,
            settings: s,
        },
        effort,
    )?;
    let Some((accepted, last)) = searched else {
        // As `acceptable_tolerance` says: a point that meets the acceptable tolerances
        // where no step reduces the merit function is converged (bounds 1e-9 apart ended
        // `line-search-failed` at their optimum).
        return Ok(Err(match stalled_status(sol, kkt, s) {
            Status::Converged => Stop::Recorded(Status::Converged),
            _ => Stop::Unrecorded(Status::LineSearchFailed),
        }));
    };
    // A step too small to change x measurably is no progress either: at the precision of
    // the function values the merit function is flat here.
    let negligible = |x: &[f64]| {
        x.iter()
            .zip(&point.x)
            .all(|(a, b)| (a - b).abs() <= 1e-13 * (1.0 + b.abs()))
    };
    Ok(match (accepted, last) {
        (true, Some((x, v))) if !negligible(&x) => {
            let alpha = step_ratio(&point.x, &x, d);
            Ok((x, v, alpha))
        }
        _ => Err(Stop::Recorded(stalled_status(sol, kkt, s))),
    })
}

/// Values and gradients at the start point, which is accepted.
fn evaluate_start(
    problem: &mut dyn NlpProblem,
    x: &[f64],
    effort: &mut Effort,
) -> Result<(Values, crate::optim::Gradients)> {
    let t = Instant::now();
    let first = problem.values(x).and_then(|v| {
        problem.accept(x)?;
        Ok((v, problem.gradients(x)?))
    });
    effort.evaluation_time_s += t.elapsed().as_secs_f64();
    effort.evaluations += 1;
    effort.gradient_evaluations += 1;
    first
}

/// Accept the line search's point (its values are known) and take its gradients.
fn accept(
    problem: &mut dyn NlpProblem,
    x: &[f64],
    effort: &mut Effort,
) -> Result<crate::optim::Gradients> {
    let t = Instant::now();
    let grads = problem.accept(x).and_then(|_| problem.gradients(x));
    effort.evaluation_time_s += t.elapsed().as_secs_f64();
    effort.gradient_evaluations += 1;
    grads
}

/// The move limit after a step of length `alpha`: halved after a shortened step (to no
/// less than 1e-4), doubled (to the setting's) after a full one that reached it.
fn adapted_move_limit(limit: f64, alpha: f64, hit_limit: bool, s: &SqpSettings) -> f64 {
    if alpha < 0.999 {
        (0.5 * limit).max(1e-4)
    } else if hit_limit {
        (2.0 * limit).min(s.move_limit)
    } else {
        limit
    }
}

/// The `qp_status` of a last history row certified with the previous QP's multipliers.
pub const LAST_QP_MULTIPLIERS: &str = "none (the last QP's multipliers)";

/// Whether the KKT measures meet the full tolerances.
fn converged(kkt: &Kkt, s: &SqpSettings) -> bool {
    kkt.stationarity <= s.tolerance
        && kkt.complementarity <= s.tolerance
        && kkt.feasibility <= s.feasibility_tolerance
}

/// The step length α with x_new ≈ x + α d.
fn step_ratio(x: &[f64], x_new: &[f64], d: &[f64]) -> f64 {
    let dd = dot(d, d);
    if dd == 0.0 {
        return 0.0;
    }
    let diff: Vec<f64> = x_new.iter().zip(x).map(|(a, b)| a - b).collect();
    dot(&diff, d) / dd
}

/// The history row of an iterate.
#[allow(clippy::too_many_arguments)]
fn row(
    iteration: usize,
    point: &Point,
    kinds: &[ConstraintKind],
    kkt: &Kkt,
    sol: &QpSolution,
    step: f64,
    evaluations: usize,
    mu: f64,
) -> Iteration {
    Iteration {
        iteration,
        objective: point.values.objective,
        max_violation: max_violation(kinds, &point.values.constraints),
        kkt_error: kkt.error(),
        step_length: step,
        qp_status: format!("{:?} ({})", sol.status, sol.route),
        qp_iterations: sol.iterations,
        penalty: mu,
        evaluations,
    }
}
