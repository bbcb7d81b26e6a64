//! Settings of the SQP solver.

use super::hessian::HessianKind;
use crate::error::{Error, Result};
use serde::Deserialize;

/// How the SQP's line search shortens a rejected step.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Backtracking {
    /// Halve α until the Armijo condition holds (argmin's backtracking line search).
    #[default]
    Halving,
    /// Safeguarded quadratic interpolation of the merit function: each trial cuts α to
    /// between a tenth and a half of the last. Measured against halving (with the
    /// secant-scaled diagonal model): max f1 at 2000 elements 43 against 47 iterations,
    /// but it ended at the merit's rounding floor (KKT 3.6e-7, where halving reached
    /// 9.5e-9), and the 50-segment stepped cantilever took 60 against 35 iterations.
    Interpolating,
}

/// Controls of the SQP solver; every field has a default.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SqpSettings {
    pub max_iterations: usize,
    /// Tolerance on the scaled stationarity and complementarity.
    pub tolerance: f64,
    /// A point whose KKT measures are below this counts as converged when no step can
    /// reduce the merit function any further at the precision of the function values
    /// (the line search fails there); the reported KKT error says how close it came.
    pub acceptable_tolerance: f64,
    /// Tolerance on the scaled constraint violation.
    pub feasibility_tolerance: f64,
    pub hessian: HessianKind,
    /// With `hessian = auto`, problems up to this many variables use the dense model (the
    /// exact Hessian, or dense BFGS where the problem has none) from the start.
    pub dense_limit: usize,
    /// With `hessian = auto`, a problem above the dense limit but with at most
    /// `exact_limit` variables switches from the diagonal model to its exact Hessian (dense)
    /// once `exact_after` iterations have not converged. The diagonal model converges in
    /// tens of iterations where it converges at all, at a small fraction of the dense
    /// model's cost per iteration; where it has not by then, the path is long and only the
    /// exact curvature keeps it within the iteration limit (the bandwidth with a payload
    /// µ = 1 at 200 elements: 300 iterations unconverged with the diagonal model, converged
    /// after 50 + 203 with the switch).
    pub exact_after: usize,
    pub exact_limit: usize,
    /// Armijo constant of the line search.
    pub armijo: f64,
    pub max_backtracks: u64,
    /// Penalty on the elastic slacks of the QP, relative to the scaled objective.
    pub elastic_penalty: f64,
    /// Move limit: no step changes a (curved) variable by more than this fraction of its
    /// magnitude. It is halved after a backtracking line search and doubled back (up to
    /// this value) after a full step that hit it, like a trust region; it keeps the
    /// quasi-Newton model from leaping into regions it knows nothing about (thin-walled
    /// near-hinges when maximising a higher frequency).
    pub move_limit: f64,
    /// Try the step with a second-order correction before backtracking where the merit
    /// function rejects the full step (see `optim::correction`).
    pub second_order_correction: bool,
    /// How the line search shortens a rejected step.
    pub backtracking: Backtracking,
    /// Learn the curvature in the square roots of the variables the problem names (the
    /// area ratios: diameter-like variables), see `NlpProblem::sqrt_variables`.
    pub sqrt_curvature: bool,
    /// Take the exact model's curvature in the reciprocals of the problem's positive
    /// (square-root) variables: B = H + 2 diag(∂L/∂v / v), which is H at a KKT point (see
    /// `optim::sqp::step`). Fewer iterations on ten of the eleven thesis problems, the same
    /// on the bandwidth.
    pub reciprocal_curvature: bool,
    /// Try the last QP's active set before calling clarabel, and keep its solution when it
    /// passes the full QP's optimality check (see `QpSubproblem::with_warm_start`). Off by
    /// default: clarabel then solves every subproblem.
    pub qp_warm_start: bool,
}

impl Default for SqpSettings {
    fn default() -> Self {
        SqpSettings {
            max_iterations: 300,
            tolerance: 1e-8,
            acceptable_tolerance: 1e-6,
            feasibility_tolerance: 1e-9,
            hessian: HessianKind::Auto,
            dense_limit: 64,
            exact_after: 50,
            exact_limit: 256,
            armijo: 1e-4,
            max_backtracks: 40,
            elastic_penalty: 1e2,
            move_limit: 0.5,
            second_order_correction: true,
            backtracking: Backtracking::Halving,
            sqrt_curvature: true,
            reciprocal_curvature: true,
            qp_warm_start: false,
        }
    }
}

impl SqpSettings {
    /// Check the settings; errors name the field.
    pub fn validate(&self) -> Result<()> {
        let positive = |name: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(Error::invalid(
                    format!("optimise.solver.{name}"),
                    format!("must be a positive number, got {v}"),
                ))
            }
        };
        positive("tolerance", self.tolerance)?;
        positive("acceptable_tolerance", self.acceptable_tolerance)?;
        positive("feasibility_tolerance", self.feasibility_tolerance)?;
        positive("armijo", self.armijo)?;
        positive("elastic_penalty", self.elastic_penalty)?;
        positive("move_limit", self.move_limit)?;
        if self.armijo >= 0.5 {
            return Err(Error::invalid(
                "optimise.solver.armijo",
                format!("must be below 0.5, got {}", self.armijo),
            ));
        }
        if self.max_iterations == 0 {
            return Err(Error::invalid(
                "optimise.solver.max_iterations",
                "must be at least 1",
            ));
        }
        Ok(())
    }
}
