//! The optimality-criteria (OC) update of structural optimisation, for one linear resource
//! constraint (the mass, or volume) and bounds: at a minimum of f subject to aᵀx = b every
//! variable off its bounds satisfies −∂f/∂x_e = λ a_e, so
//!
//! ```text
//!     x_e ← clamp(x_e · (−∂f/∂x_e / (λ a_e))^η,  x_e − m, x_e + m,  l_e, u_e),
//! ```
//!
//! with λ found by bisection so that the new point meets the constraint (η = ½, move
//! limit m a fraction of x_e). It is the classic update for minimum compliance, whose
//! optimum gives every element off its bounds the same compliance per volume.

use super::{result_without_multipliers, start};
use crate::error::{Error, Result};
use crate::linalg::dot;
use crate::optim::merit::max_violation;
use crate::optim::{
    ConstraintKind, Effort, Iteration, NlpProblem, OptimisationResult, Optimizer, Status,
};
use std::time::Instant;

/// The OC update with its controls.
#[derive(Clone, Copy, Debug)]
pub struct OptimalityCriteria {
    pub max_iterations: usize,
    /// Stop when no variable changes by more than this, relatively.
    pub tolerance: f64,
    /// Damping exponent η.
    pub damping: f64,
    /// Move limit as a fraction of each variable.
    pub move_limit: f64,
}

impl Default for OptimalityCriteria {
    fn default() -> Self {
        OptimalityCriteria {
            max_iterations: 2000,
            tolerance: 1e-12,
            damping: 0.25,
            move_limit: 0.2,
        }
    }
}

impl Optimizer for OptimalityCriteria {
    fn name(&self) -> &str {
        "optimality-criteria"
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
        if kinds.len() != 1 || problem.linear_variables().iter().any(|&l| l) {
            return Err(Error::invalid(
                "optimizer",
                "the optimality-criteria update takes one linear resource constraint and no \
                 auxiliary variables (a compliance or deflection objective at a mass budget)",
            ));
        }
        let mut effort = Effort::default();
        let mut values = problem.values(&x)?;
        effort.evaluations += 1;
        // The constraint aᵀx − b (linear): its gradient and offset from the start.
        problem.accept(&x)?;
        let mut grads = problem.gradients(&x)?;
        effort.gradient_evaluations += 1;
        let a = grads.jacobian[0].clone();
        if a.iter().any(|&v| v.is_nan() || v <= 0.0) {
            return Err(Error::invalid(
                "optimizer",
                "the resource constraint's coefficients must be positive",
            ));
        }
        let offset = values.constraints[0] - dot(&a, &x);
        let equality = kinds[0] == ConstraintKind::Equality;
        let mut history = Vec::new();
        let mut status = Status::MaxIterations;
        for iteration in 0..self.max_iterations {
            effort.iterations = iteration;
            let g = &grads.objective;
            let candidate = |lambda: f64| -> Vec<f64> {
                (0..n)
                    .map(|e| {
                        let ratio = (-g[e]).max(0.0) / (lambda * a[e]);
                        let step = x[e] * ratio.powf(self.damping);
                        let m = self.move_limit * x[e];
                        step.clamp(x[e] - m, x[e] + m)
                            .clamp(bounds[e].0, bounds[e].1)
                    })
                    .collect()
            };
            let residual = |v: &[f64]| dot(&a, v) + offset;
            // λ by bisection on a logarithmic bracket: the resource used falls with λ.
            let (mut lo, mut hi) = (1e-30_f64, 1e30_f64);
            for _ in 0..200 {
                let mid = (lo * hi).sqrt();
                if residual(&candidate(mid)) > 0.0 {
                    lo = mid;
                } else {
                    hi = mid;
                }
                if hi / lo - 1.0 < 1e-15 {
                    break;
                }
            }
            let mut next = candidate((lo * hi).sqrt());
            if !equality && residual(&candidate(1e-30)) <= 0.0 {
                // The budget is not binding: no price on the resource.
                next = candidate(1e-30);
            }
            let change = next
                .iter()
                .zip(&x)
                .map(|(a, b)| ((a - b) / b).abs())
                .fold(0.0, f64::max);
            x = next;
            values = problem.values(&x)?;
            effort.evaluations += 1;
            problem.accept(&x)?;
            grads = problem.gradients(&x)?;
            effort.gradient_evaluations += 1;
            let it = Iteration {
                iteration,
                objective: values.objective,
                max_violation: max_violation(&kinds, &values.constraints),
                kkt_error: f64::NAN,
                step_length: 1.0,
                qp_status: "oc".into(),
                qp_iterations: 0,
                penalty: 0.0,
                evaluations: effort.evaluations,
            };
            observe(&it);
            history.push(it);
            if change <= self.tolerance {
                status = Status::Converged;
                effort.iterations = iteration + 1;
                break;
            }
        }
        effort.wall_time_s = started.elapsed().as_secs_f64();
        Ok(result_without_multipliers(
            status, x, values, &kinds, history, effort,
        ))
    }
}
