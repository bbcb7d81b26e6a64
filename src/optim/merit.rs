//! The ℓ1 merit function φ(x) = f(x) + μ (Σ|c_E(x)| + Σ max(0, c_I(x))) of the SQP, as an
//! argmin problem for its backtracking line search.

use super::{ConstraintKind, NlpProblem, Values};
use argmin::core::{CostFunction, Gradient};
use std::cell::{Cell, RefCell};
use std::time::Instant;

/// Scale factors: scaled f = objective·f, scaled c_i = constraints[i]·c_i.
pub(crate) struct Scaling {
    pub objective: f64,
    pub constraints: Vec<f64>,
}

impl Scaling {
    /// Objective and constraints scaled by the ∞-norms of their gradients at the start
    /// point, so that every function enters the QP with unit-size gradients.
    pub fn from_start(grads: &crate::optim::Gradients) -> Scaling {
        let inf_norm = |v: &[f64]| v.iter().fold(0.0_f64, |m, a| m.max(a.abs()));
        Scaling {
            objective: 1.0 / inf_norm(&grads.objective).max(1e-8),
            constraints: grads
                .jacobian
                .iter()
                .map(|row| 1.0 / inf_norm(row).max(1e-8))
                .collect(),
        }
    }
}

/// The violation of each constraint value: |c| for equalities, max(0, c) for inequalities.
fn violations<'a>(kinds: &'a [ConstraintKind], c: &'a [f64]) -> impl Iterator<Item = f64> + 'a {
    kinds.iter().zip(c).map(|(k, v)| match k {
        ConstraintKind::Equality => v.abs(),
        ConstraintKind::Inequality => v.max(0.0),
    })
}

/// ℓ1 violation of constraint values.
pub(crate) fn violation(kinds: &[ConstraintKind], c: &[f64]) -> f64 {
    violations(kinds, c).sum()
}

/// Largest violation of constraint values.
pub(crate) fn max_violation(kinds: &[ConstraintKind], c: &[f64]) -> f64 {
    violations(kinds, c).fold(0.0, f64::max)
}

/// The merit function as an argmin problem (only values are ever asked for: the line
/// search is given the slope at the start point).
pub(crate) struct Merit<'a> {
    pub problem: RefCell<&'a mut dyn NlpProblem>,
    pub kinds: &'a [ConstraintKind],
    pub scaling: &'a Scaling,
    pub lower: &'a [f64],
    pub upper: &'a [f64],
    pub mu: f64,
    pub evaluations: Cell<usize>,
    pub eval_time: Cell<f64>,
    /// The values of the last point evaluated, to reuse when it is accepted.
    pub last: RefCell<Option<(Vec<f64>, Values)>>,
}

impl Merit<'_> {
    fn clip(&self, x: &[f64]) -> Vec<f64> {
        x.iter()
            .zip(self.lower.iter().zip(self.upper))
            .map(|(v, (l, u))| v.clamp(*l, *u))
            .collect()
    }
}

impl CostFunction for Merit<'_> {
    type Param = Vec<f64>;
    type Output = f64;
    fn cost(&self, x: &Vec<f64>) -> std::result::Result<f64, argmin::core::Error> {
        let x = self.clip(x);
        let t = Instant::now();
        let values = self.problem.borrow_mut().values(&x);
        self.eval_time
            .set(self.eval_time.get() + t.elapsed().as_secs_f64());
        self.evaluations.set(self.evaluations.get() + 1);
        // A failed or non-finite evaluation is an unacceptable point, not an abort.
        let Ok(values) = values else {
            return Ok(f64::INFINITY);
        };
        let c: Vec<f64> = values
            .constraints
            .iter()
            .zip(&self.scaling.constraints)
            .map(|(v, s)| v * s)
            .collect();
        let phi = self.scaling.objective * values.objective + self.mu * violation(self.kinds, &c);
        *self.last.borrow_mut() = Some((x, values));
        Ok(if phi.is_finite() { phi } else { f64::INFINITY })
    }
}

impl Gradient for Merit<'_> {
    type Param = Vec<f64>;
    type Gradient = Vec<f64>;
    fn gradient(&self, _: &Vec<f64>) -> std::result::Result<Vec<f64>, argmin::core::Error> {
        Err(argmin::core::Error::msg(
            "the merit line search uses only the slope at its start point",
        ))
    }
}
