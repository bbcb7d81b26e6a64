//! Other optimisers behind the [`super::Optimizer`] trait, for benchmarks, and what their
//! adapters share: the evaluation cache that serves per-function callbacks from one
//! evaluation of the problem, the start point, equalities as inequality pairs, and a
//! result without multipliers (these optimisers report none, so no KKT error is measured).

pub mod auglag;
pub mod cobyla;
#[cfg(feature = "ipopt")]
pub mod ipopt;
#[cfg(feature = "nlopt")]
pub mod nlopt;
pub mod oc;
pub mod slsqp;

pub use self::auglag::AugmentedLagrangian;
pub use self::cobyla::Cobyla;
pub use self::oc::OptimalityCriteria;
pub use self::slsqp::Slsqp;

use crate::error::{Error, Result};
use crate::optim::merit::max_violation;
use crate::optim::{
    ConstraintKind, Effort, Gradients, Iteration, Kkt, NlpProblem, OptimisationResult, Status,
    Values,
};
use std::time::Instant;

/// The problem with its values and gradients at the last point kept.
struct Evaluations<'a> {
    problem: &'a mut dyn NlpProblem,
    values: Option<(Vec<f64>, Values)>,
    gradients: Option<(Vec<f64>, Gradients)>,
    effort: Effort,
    /// Whether any evaluation failed.
    failed: bool,
}

impl<'a> Evaluations<'a> {
    fn new(problem: &'a mut dyn NlpProblem) -> Self {
        Evaluations {
            problem,
            values: None,
            gradients: None,
            effort: Effort::default(),
            failed: false,
        }
    }

    fn values(&mut self, x: &[f64]) -> Option<&Values> {
        if self.values.as_ref().is_none_or(|(at, _)| at != x) {
            let t = Instant::now();
            let v = self.problem.values(x);
            self.effort.evaluation_time_s += t.elapsed().as_secs_f64();
            self.effort.evaluations += 1;
            match v {
                Ok(v) => self.values = Some((x.to_vec(), v)),
                Err(_) => {
                    self.failed = true;
                    return None;
                }
            }
        }
        self.values.as_ref().map(|(_, v)| v)
    }

    /// The gradients at x, accepting x first.
    fn gradients(&mut self, x: &[f64]) -> Option<&Gradients> {
        if self.gradients.as_ref().is_none_or(|(at, _)| at != x) {
            let t = Instant::now();
            let g = self
                .problem
                .accept(x)
                .and_then(|_| self.problem.gradients(x));
            self.effort.evaluation_time_s += t.elapsed().as_secs_f64();
            self.effort.gradient_evaluations += 1;
            match g {
                Ok(g) => self.gradients = Some((x.to_vec(), g)),
                Err(_) => {
                    self.failed = true;
                    return None;
                }
            }
        }
        self.gradients.as_ref().map(|(_, g)| g)
    }

    /// The objective at x, with its gradient written to `grad` where asked for: the
    /// callback of gradient-based optimisers (NaN where an evaluation fails).
    fn objective_callback(&mut self, x: &[f64], grad: Option<&mut [f64]>) -> f64 {
        let Some(f) = self.values(x).map(|v| v.objective) else {
            return f64::NAN;
        };
        if let Some(g) = grad {
            match self.gradients(x) {
                Some(gr) => g.copy_from_slice(&gr.objective),
                None => return f64::NAN,
            }
        }
        f
    }

    /// `sign` × constraint `i` at x, with its gradient written to `grad` where asked for.
    fn constraint_callback(
        &mut self,
        x: &[f64],
        grad: Option<&mut [f64]>,
        i: usize,
        sign: f64,
    ) -> f64 {
        let Some(v) = self.values(x).map(|v| v.constraints[i]) else {
            return f64::NAN;
        };
        if let Some(g) = grad {
            match self.gradients(x) {
                Some(j) => g
                    .iter_mut()
                    .zip(&j.jacobian[i])
                    .for_each(|(a, b)| *a = sign * b),
                None => return f64::NAN,
            }
        }
        sign * v
    }

    /// A converged status demoted to an evaluation failure if any evaluation failed.
    fn checked(&self, status: Status) -> Status {
        if self.failed && status == Status::Converged {
            Status::EvaluationFailed
        } else {
            status
        }
    }

    /// The values at the final point `x` of a run by `routine`.
    fn final_values(&mut self, x: &[f64], routine: &'static str) -> Result<Values> {
        self.values(x).cloned().ok_or_else(|| Error::Numerical {
            routine,
            reason: "the final point could not be evaluated".into(),
        })
    }
}

/// What every adapter starts from: the constraint kinds, the bounds as pairs, and x0.
type Start = (Vec<ConstraintKind>, Vec<(f64, f64)>, Vec<f64>);

/// The constraint kinds, the bounds as pairs and `x0` clamped into them.
fn start(problem: &dyn NlpProblem, x0: &[f64]) -> Result<Start> {
    let kinds = problem.constraint_kinds();
    let (lower, upper) = problem.bounds();
    if x0.len() != problem.dimension() {
        return Err(Error::invalid(
            "x0",
            format!(
                "has {} entries for {} variables",
                x0.len(),
                problem.dimension()
            ),
        ));
    }
    let bounds: Vec<(f64, f64)> = lower.into_iter().zip(upper).collect();
    let x = x0
        .iter()
        .zip(&bounds)
        .map(|(v, (l, u))| v.clamp(*l, *u))
        .collect();
    Ok((kinds, bounds, x))
}

/// (constraint, sign) of the inequalities c ≤ 0 that stand for the problem's constraints:
/// an inequality as it is, an equality c = 0 as the pair c ≤ 0, −c ≤ 0.
fn inequality_rows(kinds: &[ConstraintKind]) -> Vec<(usize, f64)> {
    let mut rows = Vec::new();
    for (i, k) in kinds.iter().enumerate() {
        rows.push((i, 1.0));
        if *k == ConstraintKind::Equality {
            rows.push((i, -1.0));
        }
    }
    rows
}

/// The history row of a run that reports only its end point.
fn final_row(name: &str, values: &Values, kinds: &[ConstraintKind], effort: &Effort) -> Iteration {
    Iteration {
        iteration: effort.iterations,
        objective: values.objective,
        max_violation: max_violation(kinds, &values.constraints),
        kkt_error: f64::NAN,
        step_length: 0.0,
        qp_status: name.into(),
        qp_iterations: 0,
        penalty: 0.0,
        evaluations: effort.evaluations,
    }
}

/// The end of a run that reports only its final point: the values at `x`, the effort with
/// `iterations` taken from it, one history row (shown to `observe`), no multipliers.
#[allow(clippy::too_many_arguments)]
fn finish(
    mut cache: Evaluations,
    name: &str,
    routine: &'static str,
    status: Status,
    x: Vec<f64>,
    kinds: &[ConstraintKind],
    started: Instant,
    iterations: fn(&Effort) -> usize,
    observe: &mut dyn FnMut(&Iteration),
) -> Result<OptimisationResult> {
    let values = cache.final_values(&x, routine)?;
    let mut effort = cache.effort;
    effort.iterations = iterations(&effort);
    effort.wall_time_s = started.elapsed().as_secs_f64();
    let it = final_row(name, &values, kinds, &effort);
    observe(&it);
    Ok(result_without_multipliers(
        status,
        x,
        values,
        kinds,
        vec![it],
        effort,
    ))
}

/// The result of a run without multipliers: its KKT error is not measured (NaN).
fn result_without_multipliers(
    status: Status,
    x: Vec<f64>,
    values: Values,
    kinds: &[ConstraintKind],
    history: Vec<Iteration>,
    effort: Effort,
) -> OptimisationResult {
    let violation = max_violation(kinds, &values.constraints);
    OptimisationResult {
        status,
        x,
        objective: values.objective,
        max_violation: violation,
        multipliers: vec![f64::NAN; kinds.len()],
        constraints: values.constraints,
        bound_multipliers_lower: vec![],
        bound_multipliers_upper: vec![],
        kkt: Kkt {
            stationarity: f64::NAN,
            feasibility: violation,
            complementarity: f64::NAN,
        },
        history,
        effort,
    }
}
