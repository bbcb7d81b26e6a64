//! The `cobyla` crate (Powell's derivative-free COBYLA, as NLopt ships it, in pure Rust)
//! as an [`Optimizer`]: it uses values only. The problem is evaluated once per point and
//! every constraint callback served from that evaluation; equalities are given as
//! inequality pairs (the crate takes inequalities c ≤ 0 only). No gradients are asked
//! for, so `accept` is called at the final point only.

use crate::error::{Error, Result};
use crate::optim::merit::max_violation;
use crate::optim::{
    ConstraintKind, Effort, Iteration, Kkt, NlpProblem, OptimisationResult, Optimizer, Status,
    Values,
};
use std::cell::RefCell;
use std::time::Instant;

/// COBYLA with its stopping rules.
#[derive(Clone, Copy, Debug)]
pub struct Cobyla {
    pub max_evaluations: usize,
    /// Initial trust-region radius, in the (unit-size) variables.
    pub initial_radius: f64,
    /// Stop when the variables change by less than this, relatively.
    pub xtol_rel: f64,
}

impl Default for Cobyla {
    fn default() -> Self {
        Cobyla {
            max_evaluations: 20_000,
            initial_radius: 0.1,
            xtol_rel: 1e-10,
        }
    }
}

/// A callback of the `cobyla` crate.
type Callback<'a> = dyn Fn(&[f64], &mut ()) -> f64 + 'a;

struct Cached<'a> {
    problem: &'a mut dyn NlpProblem,
    last: Option<(Vec<f64>, Values)>,
    effort: Effort,
}

impl Cached<'_> {
    fn values(&mut self, x: &[f64]) -> Option<&Values> {
        if self.last.as_ref().is_none_or(|(at, _)| at != x) {
            let t = Instant::now();
            let v = self.problem.values(x);
            self.effort.evaluation_time_s += t.elapsed().as_secs_f64();
            self.effort.evaluations += 1;
            self.last = Some((x.to_vec(), v.ok()?));
        }
        self.last.as_ref().map(|(_, v)| v)
    }
}

impl Optimizer for Cobyla {
    fn name(&self) -> &str {
        "cobyla"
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
            last: None,
            effort: Effort::default(),
        });
        let objective = |x: &[f64], _: &mut ()| -> f64 {
            cache
                .borrow_mut()
                .values(x)
                .map_or(f64::INFINITY, |v| v.objective)
        };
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
                Box::new(move |x: &[f64], _: &mut ()| {
                    cache
                        .borrow_mut()
                        .values(x)
                        .map_or(f64::INFINITY, |v| sign * v.constraints[i])
                }) as Box<Callback>
            })
            .collect();
        let refs: Vec<&Callback> = constraints.iter().map(|b| b.as_ref()).collect();
        let outcome = cobyla::minimize(
            objective,
            &x,
            &bounds,
            &refs,
            (),
            self.max_evaluations,
            cobyla::RhoBeg::All(self.initial_radius),
            Some(cobyla::StopTols {
                xtol_rel: self.xtol_rel,
                ..Default::default()
            }),
        );
        drop(refs);
        drop(constraints);
        let mut cache = cache.into_inner();
        let (status, x_opt) = match outcome {
            Ok((cobyla::SuccessStatus::MaxEvalReached, x, _)) => (Status::MaxIterations, x),
            Ok((_, x, _)) => (Status::Converged, x),
            Err((cobyla::FailStatus::RoundoffLimited, x, _)) => (Status::LineSearchFailed, x),
            Err((_, x, _)) => (Status::EvaluationFailed, x),
        };
        let values = cache
            .values(&x_opt)
            .cloned()
            .ok_or_else(|| Error::Numerical {
                routine: "cobyla",
                reason: "the final point could not be evaluated".into(),
            })?;
        cache.problem.accept(&x_opt)?;
        let mut effort = cache.effort;
        effort.iterations = effort.evaluations;
        effort.wall_time_s = start.elapsed().as_secs_f64();
        let violation = max_violation(&kinds, &values.constraints);
        let it = Iteration {
            iteration: effort.iterations,
            objective: values.objective,
            max_violation: violation,
            kkt_error: f64::NAN,
            step_length: 0.0,
            qp_status: "cobyla".into(),
            qp_iterations: 0,
            penalty: 0.0,
            evaluations: effort.evaluations,
        };
        observe(&it);
        Ok(OptimisationResult {
            status,
            x: x_opt,
            objective: values.objective,
            max_violation: violation,
            constraints: values.constraints.clone(),
            multipliers: vec![f64::NAN; kinds.len()],
            bound_multipliers_lower: vec![],
            bound_multipliers_upper: vec![],
            kkt: Kkt {
                stationarity: f64::NAN,
                feasibility: violation,
                complementarity: f64::NAN,
            },
            history: vec![it],
            effort,
        })
    }
}
