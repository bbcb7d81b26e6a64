//! An augmented-Lagrangian method whose unconstrained subproblems are solved by argmin's
//! L-BFGS with a Moré–Thuente line search, as an [`Optimizer`].
//!
//! The constraints enter the Powell–Hestenes–Rockafellar augmented Lagrangian
//!
//! ```text
//!   L_ρ(x; λ) = f + Σ_eq (λ_i c_i + ½ρ c_i²) + Σ_in (max(0, λ_i + ρ c_i)² − λ_i²) / 2ρ,
//! ```
//!
//! and the bounds by the change of variables x = l + (u − l)(1 − cos y)/2, which keeps
//! every point L-BFGS tries inside the bounds (the finite-element model is not defined
//! at negative areas) and makes a bound an ordinary stationary point in y. After each
//! subproblem λ ← λ + ρc (clipped at 0 for inequalities); ρ grows tenfold whenever the
//! violation has not fallen to a quarter. argmin evaluates cost and gradient at the same
//! trial points, so the adapter accepts every point whose gradient it is asked for, as
//! the SLSQP adapter does.

use super::{final_row, result_without_multipliers, start, Evaluations};
use crate::error::Result;
use crate::optim::merit::max_violation;
use crate::optim::{ConstraintKind, Iteration, NlpProblem, OptimisationResult, Optimizer, Status};
use argmin::core::{CostFunction, Executor, Gradient, State, TerminationReason};
use argmin::solver::linesearch::MoreThuenteLineSearch;
use argmin::solver::quasinewton::LBFGS;
use std::cell::RefCell;
use std::time::Instant;

/// The augmented-Lagrangian method with its controls.
#[derive(Clone, Copy, Debug)]
pub struct AugmentedLagrangian {
    /// Most subproblems (outer iterations).
    pub max_outer_iterations: usize,
    /// Most L-BFGS iterations per subproblem.
    pub max_inner_iterations: u64,
    /// L-BFGS memory.
    pub memory: usize,
    /// Initial penalty ρ.
    pub initial_penalty: f64,
    /// Largest violation (scaled) of a converged result.
    pub feasibility_tolerance: f64,
    /// Subproblem gradient tolerance at the end (it starts 10⁴ times looser).
    pub gradient_tolerance: f64,
}

impl Default for AugmentedLagrangian {
    fn default() -> Self {
        AugmentedLagrangian {
            max_outer_iterations: 30,
            max_inner_iterations: 1000,
            memory: 10,
            initial_penalty: 10.0,
            feasibility_tolerance: 1e-8,
            gradient_tolerance: 1e-8,
        }
    }
}

/// The map y ↦ x onto the box, and its derivative.
#[derive(Clone)]
struct BoxMap {
    bounds: Vec<(f64, f64)>,
}

impl BoxMap {
    fn x(&self, y: &[f64]) -> Vec<f64> {
        y.iter()
            .zip(&self.bounds)
            .map(|(y, (l, u))| l + (u - l) * 0.5 * (1.0 - y.cos()))
            .collect()
    }

    fn dx_dy(&self, y: &[f64]) -> Vec<f64> {
        y.iter()
            .zip(&self.bounds)
            .map(|(y, (l, u))| (u - l) * 0.5 * y.sin())
            .collect()
    }

    /// y of a point inside the box (kept off the bounds, where dx/dy vanishes).
    fn y(&self, x: &[f64]) -> Vec<f64> {
        x.iter()
            .zip(&self.bounds)
            .map(|(x, (l, u))| {
                let t = ((x - l) / (u - l)).clamp(1e-6, 1.0 - 1e-6);
                (1.0 - 2.0 * t).acos()
            })
            .collect()
    }
}

/// One subproblem: L_ρ(x(y); λ) for argmin.
struct Subproblem<'c, 'p> {
    cache: &'c RefCell<Evaluations<'p>>,
    map: BoxMap,
    kinds: Vec<ConstraintKind>,
    lambda: Vec<f64>,
    rho: f64,
}

fn failed() -> argmin::core::Error {
    argmin::core::Error::msg("the problem could not be evaluated at a trial point")
}

impl Subproblem<'_, '_> {
    /// The multiplier each constraint's gradient is weighted with in ∇L_ρ, and the term it
    /// adds to L_ρ.
    fn weight_and_term(&self, i: usize, c: f64) -> (f64, f64) {
        let (l, rho) = (self.lambda[i], self.rho);
        match self.kinds[i] {
            ConstraintKind::Equality => (l + rho * c, l * c + 0.5 * rho * c * c),
            ConstraintKind::Inequality => {
                let shifted = (l + rho * c).max(0.0);
                (shifted, (shifted * shifted - l * l) / (2.0 * rho))
            }
        }
    }
}

impl CostFunction for Subproblem<'_, '_> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, y: &Vec<f64>) -> std::result::Result<f64, argmin::core::Error> {
        let x = self.map.x(y);
        let mut cache = self.cache.borrow_mut();
        let v = cache.values(&x).ok_or_else(failed)?;
        let mut total = v.objective;
        for (i, &c) in v.constraints.iter().enumerate() {
            total += self.weight_and_term(i, c).1;
        }
        if total.is_finite() {
            Ok(total)
        } else {
            Err(failed())
        }
    }
}

impl Gradient for Subproblem<'_, '_> {
    type Param = Vec<f64>;
    type Gradient = Vec<f64>;

    fn gradient(&self, y: &Vec<f64>) -> std::result::Result<Vec<f64>, argmin::core::Error> {
        let x = self.map.x(y);
        let mut cache = self.cache.borrow_mut();
        let c = cache.values(&x).ok_or_else(failed)?.constraints.clone();
        let g = cache.gradients(&x).ok_or_else(failed)?;
        let mut grad = g.objective.clone();
        for (i, row) in g.jacobian.iter().enumerate() {
            let w = self.weight_and_term(i, c[i]).0;
            if w != 0.0 {
                grad.iter_mut().zip(row).for_each(|(a, b)| *a += w * b);
            }
        }
        grad.iter_mut()
            .zip(self.map.dx_dy(y))
            .for_each(|(a, d)| *a *= d);
        Ok(grad)
    }
}

impl Optimizer for AugmentedLagrangian {
    fn name(&self) -> &str {
        "auglag-lbfgs"
    }

    fn minimise(
        &self,
        problem: &mut dyn NlpProblem,
        x0: &[f64],
        observe: &mut dyn FnMut(&Iteration),
    ) -> Result<OptimisationResult> {
        let started = Instant::now();
        let (kinds, bounds, x_start) = start(&*problem, x0)?;
        let map = BoxMap { bounds };
        let cache = RefCell::new(Evaluations::new(problem));
        let mut y = map.y(&x_start);
        let mut lambda = vec![0.0; kinds.len()];
        let mut rho = self.initial_penalty;
        let mut previous_violation = f64::INFINITY;
        let mut status = Status::MaxIterations;
        let mut inner_iterations = 0;
        let mut history = Vec::new();
        for outer in 0..self.max_outer_iterations {
            // Loose subproblems first, tightening geometrically to the final tolerance.
            let tolerance = (self.gradient_tolerance * 1e4 * 0.1f64.powi(outer as i32))
                .max(self.gradient_tolerance);
            let sub = Subproblem {
                cache: &cache,
                map: map.clone(),
                kinds: kinds.clone(),
                lambda: lambda.clone(),
                rho,
            };
            let solver = LBFGS::new(MoreThuenteLineSearch::new(), self.memory)
                .with_tolerance_grad(tolerance)
                .and_then(|s| s.with_tolerance_cost(0.0))
                .expect("valid L-BFGS tolerances");
            let run = Executor::new(sub, solver)
                .configure(|s| s.param(y.clone()).max_iters(self.max_inner_iterations))
                .run();
            let (y_new, converged_inner) = match run {
                Ok(r) => {
                    let state = r.state();
                    inner_iterations += state.get_iter() as usize;
                    let reason = state.get_termination_reason();
                    (
                        state.get_best_param().cloned().unwrap_or_else(|| y.clone()),
                        matches!(reason, Some(TerminationReason::SolverConverged)),
                    )
                }
                Err(_) => {
                    status = Status::EvaluationFailed;
                    break;
                }
            };
            y = y_new;
            let x = map.x(&y);
            let Some(values) = cache.borrow_mut().values(&x).cloned() else {
                status = Status::EvaluationFailed;
                break;
            };
            let violation = max_violation(&kinds, &values.constraints);
            {
                let c = cache.borrow();
                let mut effort = c.effort;
                effort.iterations = outer + 1;
                let mut row = final_row(self.name(), &values, &kinds, &effort);
                row.penalty = rho;
                observe(&row);
                history.push(row);
            }
            if violation <= self.feasibility_tolerance
                && converged_inner
                && tolerance <= self.gradient_tolerance
            {
                status = Status::Converged;
                break;
            }
            for (i, c) in values.constraints.iter().enumerate() {
                lambda[i] += rho * c;
                if kinds[i] == ConstraintKind::Inequality {
                    lambda[i] = lambda[i].max(0.0);
                }
            }
            if violation > 0.25 * previous_violation {
                rho *= 10.0;
            }
            previous_violation = violation;
        }
        let x = map.x(&y);
        let mut cache = cache.into_inner();
        let values = cache.final_values(&x, "augmented Lagrangian")?;
        let mut effort = cache.effort;
        effort.iterations = inner_iterations;
        effort.wall_time_s = started.elapsed().as_secs_f64();
        Ok(result_without_multipliers(
            status, x, values, &kinds, history, effort,
        ))
    }
}
