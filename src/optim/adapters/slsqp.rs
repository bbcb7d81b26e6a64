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

use super::{finish, inequality_rows, start, Evaluations};
use crate::error::Result;
use crate::optim::{Iteration, NlpProblem, OptimisationResult, Optimizer, Status};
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
        let started = Instant::now();
        let (kinds, bounds, x) = start(&*problem, x0)?;
        let cache = RefCell::new(Evaluations::new(problem));
        let objective = |x: &[f64], grad: Option<&mut [f64]>, _: &mut ()| -> f64 {
            cache.borrow_mut().objective_callback(x, grad)
        };
        let rows = inequality_rows(&kinds);
        let constraints: Vec<Box<Callback>> = rows
            .iter()
            .map(|&(i, sign)| {
                let cache = &cache;
                Box::new(move |x: &[f64], g: Option<&mut [f64]>, _: &mut ()| {
                    cache.borrow_mut().constraint_callback(x, g, i, sign)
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
        let cache = cache.into_inner();
        let (status, x_opt) = match outcome {
            Ok((slsqp::SuccessStatus::MaxEvalReached, x, _)) => (Status::MaxIterations, x),
            Ok((_, x, _)) => (Status::Converged, x),
            Err((slsqp::FailStatus::RoundoffLimited, x, _)) => (Status::LineSearchFailed, x),
            Err((_, x, _)) => (Status::EvaluationFailed, x),
        };
        let status = cache.checked(status);
        finish(
            cache,
            self.name(),
            "slsqp",
            status,
            x_opt,
            &kinds,
            started,
            |e| e.gradient_evaluations,
            observe,
        )
    }
}
