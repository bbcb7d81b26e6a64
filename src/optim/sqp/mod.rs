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
mod step;

use super::hessian::{Curvature, HessianKind, SecantModel};
use super::merit::{max_violation, Scaling};
use super::qp::{QpSolution, QpSubproblems};
pub use super::settings::SqpSettings;
use super::{
    ConstraintKind, Effort, Iteration, Kkt, NlpProblem, OptimisationResult, Optimizer, Status,
    Values,
};
use crate::error::{Error, Result};
use crate::linalg::dot;
use finish::finish;
use kkt::{measure_kkt, stalled_status};
use point::Point;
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
        let n = problem.dimension();
        let kinds = problem.constraint_kinds();
        let (lower, upper) = problem.bounds();
        if x0.len() != n {
            return Err(Error::invalid(
                "x0",
                format!("has {} entries for {n} variables", x0.len()),
            ));
        }
        for i in 0..n {
            if lower[i].is_nan() || upper[i].is_nan() || lower[i] > upper[i] {
                return Err(Error::invalid(
                    format!("bounds[{i}]"),
                    format!("lower bound {} exceeds upper bound {}", lower[i], upper[i]),
                ));
            }
        }
        let eq: Vec<usize> = (0..kinds.len())
            .filter(|&i| kinds[i] == ConstraintKind::Equality)
            .collect();
        let ineq: Vec<usize> = (0..kinds.len())
            .filter(|&i| kinds[i] == ConstraintKind::Inequality)
            .collect();
        let mut effort = Effort::default();
        let x: Vec<f64> = x0
            .iter()
            .zip(lower.iter().zip(&upper))
            .map(|(v, (l, u))| v.clamp(*l, *u))
            .collect();

        let t = Instant::now();
        let first = problem.values(&x).and_then(|v| {
            problem.accept(&x)?;
            Ok((v, problem.gradients(&x)?))
        });
        effort.evaluation_time_s += t.elapsed().as_secs_f64();
        effort.evaluations += 1;
        effort.gradient_evaluations += 1;
        let (values0, grads0) = first?;
        let inf_norm = |v: &[f64]| v.iter().fold(0.0_f64, |m, a| m.max(a.abs()));
        let scaling = Scaling {
            objective: 1.0 / inf_norm(&grads0.objective).max(1e-8),
            constraints: grads0
                .jacobian
                .iter()
                .map(|row| 1.0 / inf_norm(row).max(1e-8))
                .collect(),
        };
        let make_point = |x, values, grads| Point::new(x, values, grads, &scaling);
        let mut point = make_point(x, values0, grads0);
        if !point.f.is_finite() || point.c.iter().any(|v| !v.is_finite()) {
            return Ok(finish(
                Status::EvaluationFailed,
                &point,
                None,
                &scaling,
                &kinds,
                Kkt::default(),
                Vec::new(),
                effort,
                start,
            ));
        }

        let mut dense = match s.hessian {
            HessianKind::Auto | HessianKind::Exact | HessianKind::Bfgs => n <= s.dense_limit,
            HessianKind::DenseBfgs => true,
            HessianKind::Diagonal => false,
        };
        let auto = matches!(s.hessian, HessianKind::Auto | HessianKind::Exact);
        let mut exact = auto && dense;
        let curved: Vec<bool> = problem.linear_variables().iter().map(|l| !l).collect();
        // The curvature is learnt in y = √x for the problem's square-root variables (and
        // y = x, D = 1 for the others and when the setting is off) and used in x as
        // D B_y D, D = dy/dx = 1/(2√x).
        let sqrt_vars = problem.sqrt_variables();
        let use_sqrt = s.sqrt_curvature && sqrt_vars.iter().any(|&b| b);
        let dy_dx = |x: &[f64]| -> Vec<f64> {
            x.iter()
                .zip(&sqrt_vars)
                .map(|(&v, &sq)| {
                    if use_sqrt && sq {
                        0.5 / v.max(1e-300).sqrt()
                    } else {
                        1.0
                    }
                })
                .collect()
        };
        let to_y = |x: &[f64]| -> Vec<f64> {
            x.iter()
                .zip(&sqrt_vars)
                .map(|(&v, &sq)| if use_sqrt && sq { v.max(0.0).sqrt() } else { v })
                .collect()
        };
        // The exact model's curvature is taken in the reciprocals of the same positive
        // variables (see `step::exact_curvature`).
        let reciprocal: Vec<bool> = sqrt_vars
            .iter()
            .map(|&sq| sq && s.reciprocal_curvature)
            .collect();
        let mut curvature = SecantModel::new(Curvature::identity_on(&curved, dense));
        let mut move_limit = s.move_limit;
        let mut qp = QpSubproblems::new(n, eq.len(), ineq.len(), s.qp_warm_start);
        let mut mu: f64 = 1.0;
        let mut history = Vec::new();
        let mut status = Status::MaxIterations;
        let mut last_qp: Option<QpSolution> = None;
        let mut kkt = Kkt::default();

        for iteration in 0..s.max_iterations {
            effort.iterations = iteration;
            let (step_lower, step_upper) =
                step::step_box(&point.x, &lower, &upper, &curved, move_limit);
            // The exact model needs the Lagrangian's multipliers, the last QP's: from the
            // second iteration on, and only those of a QP whose linearised constraints
            // were compatible (an elastic QP's multipliers are its penalty ρ on every
            // violated row, not the Lagrangian's).
            let known = last_qp
                .as_ref()
                .filter(|q| q.elastic_violation <= s.feasibility_tolerance);
            // Above the dense limit, a run the diagonal model has not converged in
            // `exact_after` iterations asks for the exact model (see `SqpSettings`).
            let late_exact = auto && !exact && iteration >= s.exact_after && n <= s.exact_limit;
            // The first iteration has no multipliers yet: the objective's own Hessian
            // serves where it is convex (see `step::ModelMultipliers::NoneYet`).
            let lambda_known = known.map(|q| step::multipliers(kinds.len(), &eq, &ineq, q));
            let multipliers = match &lambda_known {
                Some(lambda) if exact || late_exact => Some(step::ModelMultipliers::Qp(lambda)),
                None if exact && iteration == 0 => Some(step::ModelMultipliers::NoneYet),
                _ => None,
            };
            let exact_model = match multipliers {
                Some(m) => step::exact_curvature(
                    &mut *problem,
                    &point,
                    m,
                    &scaling,
                    &kinds,
                    (&lower, &upper),
                    &curved,
                    &reciprocal,
                    &mut effort,
                )?,
                None => None,
            };
            if exact_model.is_some() && !dense {
                // The switch: the QP's P becomes dense, and so does the BFGS fallback
                // (where the Hessian cannot be had at a later point).
                dense = true;
                exact = true;
                curvature.densify();
            }
            let used_exact = exact_model.is_some();
            let model = match exact_model {
                Some(model) => model,
                None => curvature.current().scaled(&dy_dx(&point.x)),
            }
            .sparsest();
            let sol = step::solve_qp(
                &mut qp,
                &model,
                &point,
                (&eq, &ineq),
                (&step_lower, &step_upper, &curved),
                s.elastic_penalty,
                &mut effort,
            )?;
            let qp_ok = matches!(
                sol.status,
                clarabel::solver::SolverStatus::Solved
                    | clarabel::solver::SolverStatus::AlmostSolved
            );

            let lambda = step::multipliers(kinds.len(), &eq, &ineq, &sol);
            kkt = measure_kkt(&point, &lambda, &sol, &kinds, &lower, &upper);
            let record = |step: f64, evaluations: usize, mu: f64| Iteration {
                iteration,
                objective: point.values.objective,
                max_violation: max_violation(&kinds, &point.values.constraints),
                kkt_error: kkt.error(),
                step_length: step,
                qp_status: format!("{:?} ({})", sol.status, sol.route),
                qp_iterations: sol.iterations,
                penalty: mu,
                evaluations,
            };
            // The step to the next iterate, or the status the run ends with here.
            let next: std::result::Result<(Vec<f64>, Values, f64), Stop> = 'step: {
                if !qp_ok {
                    break 'step Err(Stop::Recorded(Status::QpFailed));
                }
                if converged(&kkt, s) {
                    break 'step Err(Stop::Recorded(Status::Converged));
                }
                // Penalty parameter: never decreased, so the merit stays the same function
                // between iterations once it is large enough.
                let lambda_max = lambda.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
                mu = mu.max(1.1 * lambda_max + 1e-3);
                let d = &sol.step;
                let (slope, v0) = step::merit_slope(&point, d, &kinds, mu);
                if slope >= 0.0 || dot(d, d) == 0.0 {
                    // No descent: at this accuracy the point is as good as the QP can tell.
                    break 'step Err(Stop::Recorded(stalled_status(&sol, &kkt, s)));
                }
                let searched = line_search::search(
                    &mut *problem,
                    &line_search::Search {
                        point: &point,
                        d,
                        slope,
                        phi0: point.f + mu * v0,
                        mu,
                        lambda: &lambda,
                        kinds: &kinds,
                        scaling: &scaling,
                        lower: &lower,
                        upper: &upper,
                        settings: s,
                    },
                    &mut effort,
                )?;
                let Some((accepted, last)) = searched else {
                    // As `acceptable_tolerance` says: a point that meets the acceptable
                    // tolerances where no step reduces the merit function is converged
                    // (bounds 1e-9 apart ended `line-search-failed` at their optimum).
                    break 'step Err(match stalled_status(&sol, &kkt, s) {
                        Status::Converged => Stop::Recorded(Status::Converged),
                        _ => Stop::Unrecorded(Status::LineSearchFailed),
                    });
                };
                // A step too small to change x measurably is no progress either: at the
                // precision of the function values the merit function is flat here.
                let negligible = |x: &[f64]| {
                    x.iter()
                        .zip(&point.x)
                        .all(|(a, b)| (a - b).abs() <= 1e-13 * (1.0 + b.abs()))
                };
                match (accepted, last) {
                    (true, Some((x, v))) if !negligible(&x) => {
                        let alpha = step_ratio(&point.x, &x, d);
                        Ok((x, v, alpha))
                    }
                    _ => Err(Stop::Recorded(stalled_status(&sol, &kkt, s))),
                }
            };
            let (new_x, new_values, it_alpha) = match next {
                Ok(step) => step,
                Err(Stop::Recorded(st)) => {
                    // End the run at this iterate, recording its last row.
                    status = st;
                    let it = record(0.0, effort.evaluations, mu);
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
            let d = &sol.step;
            // Adapt the move limit like a trust-region radius.
            let hit_limit = step::hit_move_limit(
                d,
                &point.x,
                (&step_lower, &step_upper),
                &lower,
                &upper,
                &curved,
            );
            if it_alpha < 0.999 {
                move_limit = (0.5 * move_limit).max(1e-4);
            } else if hit_limit {
                move_limit = (2.0 * move_limit).min(s.move_limit);
            }
            let it = record(it_alpha, effort.evaluations, mu);
            observe(&it);
            history.push(it);

            let t = Instant::now();
            let grads = problem
                .accept(&new_x)
                .and_then(|_| problem.gradients(&new_x));
            effort.evaluation_time_s += t.elapsed().as_secs_f64();
            effort.gradient_evaluations += 1;
            let grads = match grads {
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
            let kkt_new = measure_kkt(&new_point, &lambda, &sol, &kinds, &lower, &upper);
            if converged(&kkt_new, s) {
                kkt = kkt_new;
                point = new_point;
                let it = Iteration {
                    iteration: iteration + 1,
                    objective: point.values.objective,
                    max_violation: max_violation(&kinds, &point.values.constraints),
                    kkt_error: kkt.error(),
                    step_length: 0.0,
                    qp_status: LAST_QP_MULTIPLIERS.into(),
                    qp_iterations: 0,
                    penalty: mu,
                    evaluations: effort.evaluations,
                };
                observe(&it);
                history.push(it);
                last_qp = Some(sol);
                effort.iterations = iteration + 1;
                status = Status::Converged;
                break;
            }
            // Damped BFGS on the change of the Lagrangian gradient (same multipliers).
            let (step, y) = step::secant_pair(&point, &new_point, &lambda, &curved, &to_y, &dy_dx);
            if used_exact {
                curvature.defer(step, y);
            } else {
                curvature.update(&step, &y);
            }
            point = new_point;
            last_qp = Some(sol);
            effort.iterations = iteration + 1;
        }
        Ok(finish(
            status,
            &point,
            last_qp.as_ref(),
            &scaling,
            &kinds,
            kkt,
            history,
            effort,
            start,
        ))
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
