//! NLopt's gradient-based local optimisers (SLSQP, MMA, CCSAQ) through the `nlopt` crate, as
//! an [`Optimizer`]; built with the `nlopt` cargo feature.
//!
//! As with the other adapters, one evaluation of the problem serves the objective and every
//! constraint callback at a point, and every point whose gradients are asked for is
//! accepted. SLSQP takes the equalities as they are; MMA and CCSAQ take inequalities only,
//! so an equality c = 0 is given to them as the pair c ≤ 0, −c ≤ 0 (on which NLopt's MMA is
//! known to stall). NLopt reports no multipliers; `bench` measures the KKT error itself.

use super::{finish, inequality_rows, start, Evaluations};
use crate::error::{Error, Result};
use crate::optim::{ConstraintKind, Iteration, NlpProblem, OptimisationResult, Optimizer, Status};
use nlopt::{Algorithm, FailState, Nlopt, SuccessState, Target};
use std::cell::RefCell;
use std::time::Instant;

/// Which NLopt algorithm.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NloptMethod {
    Slsqp,
    Mma,
    Ccsaq,
}

/// An NLopt algorithm with its stopping rules.
#[derive(Clone, Copy, Debug)]
pub struct NloptSolver {
    pub method: NloptMethod,
    pub max_evaluations: u32,
    pub ftol_rel: f64,
    pub xtol_rel: f64,
    /// Feasibility tolerance given with every constraint.
    pub constraint_tolerance: f64,
    /// Wall-time limit, s: NLopt's MMA was seen to run for minutes without reaching its
    /// evaluation limit (on the bandwidth problem over payload cases).
    pub max_time_s: f64,
}

impl NloptSolver {
    pub fn new(method: NloptMethod) -> Self {
        NloptSolver {
            method,
            max_evaluations: 3000,
            ftol_rel: 1e-10,
            xtol_rel: 1e-10,
            constraint_tolerance: 1e-9,
            max_time_s: 10.0,
        }
    }
}

impl Optimizer for NloptSolver {
    fn name(&self) -> &str {
        match self.method {
            NloptMethod::Slsqp => "nlopt-slsqp",
            NloptMethod::Mma => "nlopt-mma",
            NloptMethod::Ccsaq => "nlopt-ccsaq",
        }
    }

    fn minimise(
        &self,
        problem: &mut dyn NlpProblem,
        x0: &[f64],
        observe: &mut dyn FnMut(&Iteration),
    ) -> Result<OptimisationResult> {
        let started = Instant::now();
        let (kinds, bounds, mut x) = start(&*problem, x0)?;
        let n = x.len();
        let cache = RefCell::new(Evaluations::new(problem));
        let objective = |x: &[f64], grad: Option<&mut [f64]>, _: &mut ()| -> f64 {
            cache.borrow_mut().objective_callback(x, grad)
        };
        let algorithm = match self.method {
            NloptMethod::Slsqp => Algorithm::Slsqp,
            NloptMethod::Mma => Algorithm::Mma,
            NloptMethod::Ccsaq => Algorithm::Ccsaq,
        };
        let refused = |what: &str| Error::Numerical {
            routine: "nlopt",
            reason: format!("NLopt refused {what}"),
        };
        let mut opt = Nlopt::new(algorithm, n, objective, Target::Minimize, ());
        let (lower, upper): (Vec<f64>, Vec<f64>) = bounds.iter().copied().unzip();
        opt.set_lower_bounds(&lower)
            .map_err(|_| refused("the bounds"))?;
        opt.set_upper_bounds(&upper)
            .map_err(|_| refused("the bounds"))?;
        opt.set_maxeval(self.max_evaluations)
            .and_then(|_| opt.set_ftol_rel(self.ftol_rel))
            .and_then(|_| opt.set_xtol_rel(self.xtol_rel))
            .and_then(|_| opt.set_maxtime(self.max_time_s))
            .map_err(|_| refused("the stopping rules"))?;
        let native_equalities = self.method == NloptMethod::Slsqp;
        let rows: Vec<(usize, f64, bool)> = if native_equalities {
            kinds
                .iter()
                .enumerate()
                .map(|(i, k)| (i, 1.0, *k == ConstraintKind::Equality))
                .collect()
        } else {
            inequality_rows(&kinds)
                .into_iter()
                .map(|(i, s)| (i, s, false))
                .collect()
        };
        for &(i, sign, equality) in &rows {
            let cache = &cache;
            let f = move |x: &[f64], g: Option<&mut [f64]>, _: &mut ()| {
                cache.borrow_mut().constraint_callback(x, g, i, sign)
            };
            let added = if equality {
                opt.add_equality_constraint(f, (), self.constraint_tolerance)
            } else {
                opt.add_inequality_constraint(f, (), self.constraint_tolerance)
            };
            added.map_err(|_| refused("a constraint"))?;
        }
        let outcome = opt.optimize(&mut x);
        drop(opt);
        let cache = cache.into_inner();
        let status = match outcome {
            Ok((SuccessState::MaxEvalReached, _)) | Ok((SuccessState::MaxTimeReached, _)) => {
                Status::MaxIterations
            }
            Ok(_) => Status::Converged,
            Err((FailState::RoundoffLimited, _)) => Status::LineSearchFailed,
            Err(_) => Status::EvaluationFailed,
        };
        let status = cache.checked(status);
        finish(
            cache,
            self.name(),
            "nlopt",
            status,
            x,
            &kinds,
            started,
            |e| e.gradient_evaluations,
            observe,
        )
    }
}
