//! Nonlinear programming: the problem interface, an SQP solver whose QP subproblems are
//! solved by clarabel, and the result types.
//!
//! A problem is
//!
//! ```text
//!   minimise f(x)  subject to  c_i(x) = 0 (equalities),  c_j(x) ≤ 0 (inequalities),  l ≤ x ≤ u,
//! ```
//!
//! stated by implementing [`NlpProblem`]: values and gradients are asked for separately so
//! that a line search pays only for values. An evaluation may fail (an `Err`); the solver
//! then treats the point as unacceptable and backtracks instead of aborting.

pub mod adapters;
mod correction;
pub mod hessian;
pub mod kkt_measure;
mod merit;
pub mod polish;
pub mod qp;
mod settings;
pub mod sqp;

pub use hessian::HessianKind;
pub use settings::Backtracking;
pub use sqp::{Sqp, SqpSettings};

use crate::error::Result;
use serde::Serialize;

/// Whether a constraint is c(x) = 0 or c(x) ≤ 0.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ConstraintKind {
    Equality,
    Inequality,
}

/// Objective and constraint values at a point.
#[derive(Clone, Debug, PartialEq)]
pub struct Values {
    pub objective: f64,
    pub constraints: Vec<f64>,
}

/// Objective gradient and constraint Jacobian (one dense row per constraint) at a point.
#[derive(Clone, Debug, PartialEq)]
pub struct Gradients {
    pub objective: Vec<f64>,
    pub jacobian: Vec<Vec<f64>>,
}

/// A smooth nonlinear program.
pub trait NlpProblem {
    fn dimension(&self) -> usize;
    /// Lower and upper bounds on x.
    fn bounds(&self) -> (Vec<f64>, Vec<f64>);
    fn constraint_kinds(&self) -> Vec<ConstraintKind>;
    fn values(&mut self, x: &[f64]) -> Result<Values>;
    fn gradients(&mut self, x: &[f64]) -> Result<Gradients>;
    /// `x` is accepted as the next iterate (and the start point is accepted first).
    /// Every optimiser calls this before asking for the gradients there, so that a
    /// problem can do what belongs to accepted points only: follow a mode by its shape,
    /// count mode switches. Trial points of a line search are never accepted. By default
    /// nothing is done.
    fn accept(&mut self, _x: &[f64]) -> Result<()> {
        Ok(())
    }
    /// Variables that enter objective and constraints only linearly (their curvature is
    /// zero); by default none.
    fn linear_variables(&self) -> Vec<bool> {
        vec![false; self.dimension()]
    }
    /// Positive variables whose curvature is better learnt in their square root (area
    /// ratios, whose square roots are diameter ratios); by default none.
    fn sqrt_variables(&self) -> Vec<bool> {
        vec![false; self.dimension()]
    }
    /// The Hessian of the Lagrangian σ∇²f(x) + Σᵢ λᵢ∇²cᵢ(x) at `x`, where the problem can
    /// compute it; `None` (the default) where it cannot, and the optimiser learns the
    /// curvature itself.
    fn lagrangian_hessian(
        &mut self,
        _x: &[f64],
        _objective_weight: f64,
        _multipliers: &[f64],
    ) -> Result<Option<nalgebra::DMatrix<f64>>> {
        Ok(None)
    }
}

/// How an optimisation run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Status {
    /// Stationarity, feasibility and complementarity below their tolerances (or below the
    /// acceptable tolerances where the function values allow no further progress).
    Converged,
    /// The iteration limit was reached first.
    MaxIterations,
    /// The constraints could not be satisfied: the elastic QP kept a violation that the
    /// solver could not reduce.
    Infeasible,
    /// The line search found no acceptable step along a descent direction.
    LineSearchFailed,
    /// A QP subproblem could not be solved.
    QpFailed,
    /// An evaluation failed at the start point or produced non-finite values.
    EvaluationFailed,
}

impl Status {
    pub fn as_str(&self) -> &'static str {
        match self {
            Status::Converged => "converged",
            Status::MaxIterations => "max-iterations",
            Status::Infeasible => "infeasible",
            Status::LineSearchFailed => "line-search-failed",
            Status::QpFailed => "qp-failed",
            Status::EvaluationFailed => "evaluation-failed",
        }
    }
}

impl std::fmt::Display for Status {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// The optimality measures at a point, in the solver's scaled units.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Kkt {
    /// ‖∇f + Σ λ_i ∇c_i + z‖∞ (z: bound multipliers).
    pub stationarity: f64,
    /// Largest constraint violation (scaled).
    pub feasibility: f64,
    /// Largest |multiplier × slack| over inequalities and bounds.
    pub complementarity: f64,
}

impl Kkt {
    /// The conditions that miss the full tolerances of `settings` (none at a certified
    /// point), each with its value and tolerance: what a run that ended `converged` at the
    /// acceptable level could not certify.
    pub fn uncertified(&self, settings: &SqpSettings) -> Vec<String> {
        [
            ("stationarity", self.stationarity, settings.tolerance),
            ("complementarity", self.complementarity, settings.tolerance),
            (
                "feasibility",
                self.feasibility,
                settings.feasibility_tolerance,
            ),
        ]
        .into_iter()
        .filter(|&(_, value, tolerance)| value.is_nan() || value > tolerance)
        .map(|(name, value, tolerance)| format!("{name} {value:.1e} > {tolerance:.0e}"))
        .collect()
    }

    /// The largest of the three measures.
    pub fn error(&self) -> f64 {
        self.stationarity
            .max(self.feasibility)
            .max(self.complementarity)
    }
}

/// One row of the iteration history.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Iteration {
    pub iteration: usize,
    /// Objective at the iterate (unscaled).
    pub objective: f64,
    /// Largest constraint violation at the iterate (unscaled).
    pub max_violation: f64,
    pub kkt_error: f64,
    /// Step length accepted by the line search after this iterate's QP (0 at the end).
    pub step_length: f64,
    pub qp_status: String,
    pub qp_iterations: u32,
    /// ℓ1 penalty parameter of the merit function.
    pub penalty: f64,
    /// Function evaluations so far.
    pub evaluations: usize,
}

/// Counts and times of a run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Effort {
    pub iterations: usize,
    /// Evaluations of objective and constraint values.
    pub evaluations: usize,
    /// Evaluations of gradients.
    pub gradient_evaluations: usize,
    pub qp_solves: usize,
    /// Evaluations of the Lagrangian's Hessian (the SQP's exact curvature model).
    pub hessian_evaluations: usize,
    /// Wall time of the whole run, s.
    pub wall_time_s: f64,
    /// Part of it spent in evaluations, s.
    pub evaluation_time_s: f64,
    /// Part of it spent in QP solves, s.
    pub qp_time_s: f64,
}

/// The outcome of an optimisation run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct OptimisationResult {
    pub status: Status,
    pub x: Vec<f64>,
    pub objective: f64,
    pub constraints: Vec<f64>,
    /// Multipliers of the constraints (≥ 0 for inequalities), unscaled.
    pub multipliers: Vec<f64>,
    /// Multipliers of the lower and upper bounds (≥ 0), unscaled.
    pub bound_multipliers_lower: Vec<f64>,
    pub bound_multipliers_upper: Vec<f64>,
    pub kkt: Kkt,
    /// Largest constraint violation, unscaled.
    pub max_violation: f64,
    pub history: Vec<Iteration>,
    pub effort: Effort,
}

/// An optimiser of [`NlpProblem`]s: what `optimise`, `bench` and the studies call, so that
/// solvers can be swapped and compared. `observe` sees every iteration; an implementation
/// calls [`NlpProblem::accept`] at the start point and at every accepted iterate.
pub trait Optimizer {
    fn name(&self) -> &str;
    fn minimise(
        &self,
        problem: &mut dyn NlpProblem,
        x0: &[f64],
        observe: &mut dyn FnMut(&Iteration),
    ) -> Result<OptimisationResult>;
}

#[cfg(test)]
mod kkt_tests {
    use super::*;

    #[test]
    fn a_point_names_the_conditions_it_misses_at_the_full_tolerances() {
        let s = SqpSettings::default();
        let certified = Kkt {
            stationarity: 1e-9,
            feasibility: 1e-10,
            complementarity: 0.0,
        };
        assert!(certified.uncertified(&s).is_empty());
        let acceptable = Kkt {
            stationarity: 1.9e-7,
            feasibility: 2e-9,
            complementarity: f64::NAN,
        };
        assert_eq!(
            acceptable.uncertified(&s),
            [
                "stationarity 1.9e-7 > 1e-8",
                "complementarity NaN > 1e-8",
                "feasibility 2.0e-9 > 1e-9"
            ]
        );
    }
}
