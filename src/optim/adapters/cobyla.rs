//! The `cobyla` crate (Powell's derivative-free COBYLA, as NLopt ships it, in pure Rust)
//! as an [`Optimizer`]: it uses values only. The problem is evaluated once per point and
//! every constraint callback served from that evaluation; equalities are given as
//! inequality pairs (the crate takes inequalities c ≤ 0 only). No gradients are asked
//! for, so `accept` is called at the final point only.

use super::{finish, inequality_rows, start, Evaluations};
use crate::error::Result;
use crate::optim::{Iteration, NlpProblem, OptimisationResult, Optimizer, Status};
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
        let started = Instant::now();
        let (kinds, bounds, x) = start(&*problem, x0)?;
        let cache = RefCell::new(Evaluations::new(problem));
        let objective = |x: &[f64], _: &mut ()| -> f64 {
            cache
                .borrow_mut()
                .values(x)
                .map_or(f64::INFINITY, |v| v.objective)
        };
        let rows = inequality_rows(&kinds);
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
        // COBYLA asks for no gradients, so nothing accepted its end point yet.
        cache.final_values(&x_opt, "cobyla")?;
        cache.problem.accept(&x_opt)?;
        finish(
            cache,
            self.name(),
            "cobyla",
            status,
            x_opt,
            &kinds,
            started,
            |e| e.evaluations,
            observe,
        )
    }
}
