//! What the SQP holds fixed for a whole run: the problem's shape and bounds and the
//! variables its curvature is learnt in.

use super::kkt::measure_kkt;
use super::point::Point;
use super::{step, SqpSettings};
use crate::error::{Error, Result};
use crate::optim::qp::QpSolution;
use crate::optim::Kkt;
use crate::optim::{ConstraintKind, NlpProblem};

pub(super) struct Program {
    pub kinds: Vec<ConstraintKind>,
    /// Indices of the equality and of the inequality constraints.
    pub eq: Vec<usize>,
    pub ineq: Vec<usize>,
    pub lower: Vec<f64>,
    pub upper: Vec<f64>,
    /// The variables with curvature (all but the problem's linear ones).
    pub curved: Vec<bool>,
    /// The variables whose curvature the secant model learns in y = √x, D = dy/dx =
    /// 1/(2√x) (the others in y = x), and uses in x as D B_y D.
    in_square_root: Vec<bool>,
    /// The variables whose exact curvature is taken in their reciprocals (see
    /// `step::exact_curvature`).
    pub reciprocal: Vec<bool>,
}

impl Program {
    /// The program of `problem`, and `x0` within its bounds; refused where `x0` has the
    /// wrong length or a bound pair is NaN or reversed.
    pub fn new(
        problem: &dyn NlpProblem,
        s: &SqpSettings,
        x0: &[f64],
    ) -> Result<(Program, Vec<f64>)> {
        let n = problem.dimension();
        let kinds = problem.constraint_kinds();
        let (lower, upper) = problem.bounds();
        if x0.len() != n {
            return Err(Error::invalid(
                "x0",
                format!("has {} entries for {n} variables", x0.len()),
            ));
        }
        for i in 0..n {
            if lower[i].is_nan() || upper[i].is_nan() || lower[i] > upper[i] {
                return Err(Error::invalid(
                    format!("bounds[{i}]"),
                    format!("lower bound {} exceeds upper bound {}", lower[i], upper[i]),
                ));
            }
        }
        let of_kind = |kind: ConstraintKind| -> Vec<usize> {
            (0..kinds.len()).filter(|&i| kinds[i] == kind).collect()
        };
        let (eq, ineq) = (
            of_kind(ConstraintKind::Equality),
            of_kind(ConstraintKind::Inequality),
        );
        let x = x0
            .iter()
            .zip(lower.iter().zip(&upper))
            .map(|(v, (l, u))| v.clamp(*l, *u))
            .collect();
        let curved = problem.linear_variables().iter().map(|l| !l).collect();
        let sqrt_vars = problem.sqrt_variables();
        let use_sqrt = s.sqrt_curvature && sqrt_vars.iter().any(|&b| b);
        let in_square_root = sqrt_vars.iter().map(|&sq| sq && use_sqrt).collect();
        let reciprocal = sqrt_vars
            .iter()
            .map(|&sq| sq && s.reciprocal_curvature)
            .collect();
        let program = Program {
            kinds,
            eq,
            ineq,
            lower,
            upper,
            curved,
            in_square_root,
            reciprocal,
        };
        Ok((program, x))
    }

    /// D = dy/dx of the secant model's variables at `x`.
    pub fn dy_dx(&self, x: &[f64]) -> Vec<f64> {
        x.iter()
            .zip(&self.in_square_root)
            .map(|(&v, &sq)| if sq { 0.5 / v.max(1e-300).sqrt() } else { 1.0 })
            .collect()
    }

    /// y(x), the secant model's variables.
    pub fn to_y(&self, x: &[f64]) -> Vec<f64> {
        x.iter()
            .zip(&self.in_square_root)
            .map(|(&v, &sq)| if sq { v.max(0.0).sqrt() } else { v })
            .collect()
    }

    /// The step box at `x` (see [`step::step_box`]).
    pub fn step_box(&self, x: &[f64], move_limit: f64) -> (Vec<f64>, Vec<f64>) {
        step::step_box(x, &self.lower, &self.upper, &self.curved, move_limit)
    }

    /// Whether the step `d` from `x` stopped at the move limit of its box.
    pub fn hit_move_limit(&self, d: &[f64], x: &[f64], step_box: (&[f64], &[f64])) -> bool {
        step::hit_move_limit(d, x, step_box, &self.lower, &self.upper, &self.curved)
    }

    /// The constraint multipliers of a QP's solution, in the problem's order.
    pub fn multipliers(&self, sol: &QpSolution) -> Vec<f64> {
        step::multipliers(self.kinds.len(), &self.eq, &self.ineq, sol)
    }

    /// The KKT measures at `point` with the QP's multipliers.
    pub fn kkt(&self, point: &Point, lambda: &[f64], sol: &QpSolution) -> Kkt {
        measure_kkt(point, lambda, sol, &self.kinds, &self.lower, &self.upper)
    }
}
