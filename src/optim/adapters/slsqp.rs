//! The `slsqp` crate (Kraft's SLSQP as NLopt ships it, in pure Rust) as an
//! [`Optimizer`].
//!
//! SLSQP asks for the objective and each constraint separately, each with its gradient;
//! the adapter evaluates the problem once per point and serves every callback from that
//! evaluation. The crate takes inequalities only (c ≤ 0), so an equality c = 0 is given
//! as the pair c ≤ 0, −c ≤ 0. SLSQP does not say which points it accepts: the adapter
//! accepts every point whose gradients it is asked for (line-search points included), so
//! mode tracking by shape sees more points than under linkopt's SQP. SLSQP reports no
//! multipliers, so the KKT error of its result is not measured (NaN).

use crate::error::{Error, Result};
use crate::optim::merit::max_violation;
use crate::optim::{
    ConstraintKind, Effort, Gradients, Iteration, Kkt, NlpProblem, OptimisationResult, Optimizer,
    Status, Values,
};
use std::cell::RefCell;
use std::time::Instant;

/// A callback of the `slsqp` crate: value at x, gradient written where asked for.
type Callback<'a> = dyn Fn(&[f64], Option<&mut [f64]>, &mut ()) -> f64 + 'a;

/// SLSQP with its stopping rules.
#[derive(Clone, Copy, Debug)]
pub struct Slsqp {
    /// Most objective evaluations.
    pub max_evaluations: usize,
    /// Stop when the objective changes by less than this, relatively.
    pub ftol_rel: f64,
}

impl Default for Slsqp {
    fn default() -> Self {
        Slsqp {
            max_evaluations: 3000,
            ftol_rel: 1e-10,
        }
    }
}

/// The problem with the evaluation at the last point kept.
struct Cached<'a> {
    problem: &'a mut dyn NlpProblem,
    values: Option<(Vec<f64>, Values)>,
    gradients: Option<(Vec<f64>, Gradients)>,
    effort: Effort,
    failed: bool,
}

impl Cached<'_> {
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

    /// Constraint `i` (of the problem's) with sign `sign`, and its gradient.
    fn constraint(&mut self, x: &[f64], grad: Option<&mut [f64]>, i: usize, sign: f64) -> f64 {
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
}

impl Optimizer for Slsqp {
    fn name(&self) -> &str {
        "slsqp"
    }

    fn minimise(
        &self,
        problem: &mut dyn NlpProblem,
        x0: &[f64],
        observe: &mut dyn FnMut(&Iteration),
    ) -> Result<OptimisationResult> {
        let start = Instant::now();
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
        let bounds: Vec<(f64, f64)> = lower.iter().cloned().zip(upper.iter().cloned()).collect();
        let x: Vec<f64> = x0
            .iter()
            .zip(&bounds)
            .map(|(v, (l, u))| v.clamp(*l, *u))
            .collect();
        let cache = RefCell::new(Cached {
            problem,
            values: None,
            gradients: None,
            effort: Effort::default(),
            failed: false,
        });
        let objective = |x: &[f64], grad: Option<&mut [f64]>, _: &mut ()| -> f64 {
            let mut c = cache.borrow_mut();
            let Some(f) = c.values(x).map(|v| v.objective) else {
                return f64::NAN;
            };
            if let Some(g) = grad {
                match c.gradients(x) {
                    Some(gr) => g.copy_from_slice(&gr.objective),
                    None => return f64::NAN,
                }
            }
            f
        };
        // Inequalities as they are; each equality as a pair.
        let mut rows: Vec<(usize, f64)> = Vec::new();
        for (i, k) in kinds.iter().enumerate() {
            rows.push((i, 1.0));
            if *k == ConstraintKind::Equality {
                rows.push((i, -1.0));
            }
        }
        let constraints: Vec<Box<Callback>> = rows
            .iter()
            .map(|&(i, sign)| {
                let cache = &cache;
                Box::new(move |x: &[f64], g: Option<&mut [f64]>, _: &mut ()| {
                    cache.borrow_mut().constraint(x, g, i, sign)
                }) as Box<Callback>
            })
            .collect();
        let constraint_refs: Vec<&Callback> = constraints.iter().map(|b| b.as_ref()).collect();
        let outcome = slsqp::minimize(
            objective,
            &x,
            &bounds,
            &constraint_refs,
            (),
            self.max_evaluations,
            Some(slsqp::StopTols {
                ftol_rel: self.ftol_rel,
                ..Default::default()
            }),
        );
        drop(constraint_refs);
        drop(constraints);
        let mut cache = cache.into_inner();
        let (status, x_opt) = match outcome {
            Ok((slsqp::SuccessStatus::MaxEvalReached, x, _)) => (Status::MaxIterations, x),
            Ok((_, x, _)) => (Status::Converged, x),
            Err((slsqp::FailStatus::RoundoffLimited, x, _)) => (Status::LineSearchFailed, x),
            Err((_, x, _)) => (Status::EvaluationFailed, x),
        };
        let status = if cache.failed && status == Status::Converged {
            Status::EvaluationFailed
        } else {
            status
        };
        let values = cache
            .values(&x_opt)
            .cloned()
            .ok_or_else(|| Error::Numerical {
                routine: "slsqp",
                reason: "the final point could not be evaluated".into(),
            })?;
        let mut effort = cache.effort;
        effort.iterations = effort.gradient_evaluations;
        effort.wall_time_s = start.elapsed().as_secs_f64();
        let it = Iteration {
            iteration: effort.iterations,
            objective: values.objective,
            max_violation: max_violation(&kinds, &values.constraints),
            kkt_error: f64::NAN,
            step_length: 0.0,
            qp_status: "slsqp".into(),
            qp_iterations: 0,
            penalty: 0.0,
            evaluations: effort.evaluations,
        };
        observe(&it);
        Ok(OptimisationResult {
            status,
            x: x_opt,
            objective: values.objective,
            max_violation: it.max_violation,
            constraints: values.constraints.clone(),
            multipliers: vec![f64::NAN; kinds.len()],
            bound_multipliers_lower: vec![],
            bound_multipliers_upper: vec![],
            kkt: Kkt {
                stationarity: f64::NAN,
                feasibility: it.max_violation,
                complementarity: f64::NAN,
            },
            history: vec![it],
            effort,
        })
    }
}
