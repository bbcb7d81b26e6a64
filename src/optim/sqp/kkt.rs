//! Optimality measures and the verdict on an iterate where no step makes progress.

use super::point::Point;
use super::SqpSettings;
use crate::optim::merit::max_violation;
use crate::optim::qp::QpSolution;
use crate::optim::{ConstraintKind, Kkt, Status};

/// The outcome when no step makes progress: infeasible if the QP could not satisfy its
/// linearised constraints, converged if the point meets the acceptable tolerances (the
/// merit function is flat at the precision of the function values), else a failed line
/// search.
pub(super) fn stalled_status(sol: &QpSolution, kkt: &Kkt, s: &SqpSettings) -> Status {
    if sol.elastic_violation > s.feasibility_tolerance {
        Status::Infeasible
    } else if acceptable(kkt, s) {
        Status::Converged
    } else {
        Status::LineSearchFailed
    }
}

/// Whether the KKT measures meet the acceptable tolerances.
pub(super) fn acceptable(kkt: &Kkt, s: &SqpSettings) -> bool {
    kkt.stationarity <= s.acceptable_tolerance
        && kkt.complementarity <= s.acceptable_tolerance
        && kkt.feasibility <= s.feasibility_tolerance
}

/// Slack beyond which a bound's multiplier is read as zero (the variables are of unit
/// size, see the module of [`super`]).
const FAR_BOUND: f64 = 1.0;

/// KKT measures at `point` with the QP's multipliers.
pub(super) fn measure_kkt(
    point: &Point,
    lambda: &[f64],
    sol: &QpSolution,
    kinds: &[ConstraintKind],
    lower: &[f64],
    upper: &[f64],
) -> Kkt {
    let n = point.x.len();
    let mut r = point.g.clone();
    for (row, l) in point.jac.iter().zip(lambda) {
        for (ri, ji) in r.iter_mut().zip(row) {
            *ri += l * ji;
        }
    }
    let mut complementarity: f64 = 0.0;
    for i in 0..n {
        let (zl, zu) = (
            sol.lower_multipliers[i].max(0.0),
            sol.upper_multipliers[i].max(0.0),
        );
        let (sl, su) = ((point.x[i] - lower[i]).abs(), (upper[i] - point.x[i]).abs());
        // A bound farther than the variables' unit scale is inactive: its multiplier is
        // the QP's rounding, which counts less in the stationarity (at its own size) than
        // multiplied by the slack. (Bounds 1e-9 apart left the auxiliary bound variable's
        // multiplier 3.6e-9 on its bound 999 away: complementarity 3.6e-6, and the trivial
        // optimum ended `line-search-failed`.)
        let (zl, zu) = (
            if sl > FAR_BOUND { 0.0 } else { zl },
            if su > FAR_BOUND { 0.0 } else { zu },
        );
        r[i] += zu - zl;
        complementarity = complementarity.max(zl * sl).max(zu * su);
    }
    for ((k, c), l) in kinds.iter().zip(&point.c).zip(lambda) {
        if *k == ConstraintKind::Inequality {
            complementarity = complementarity.max((l * c).abs());
        }
    }
    Kkt {
        stationarity: r.iter().fold(0.0, |m, v| m.max(v.abs())),
        feasibility: max_violation(kinds, &point.c),
        complementarity,
    }
}
