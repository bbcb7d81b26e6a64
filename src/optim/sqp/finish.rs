//! The result of a run, unscaled.

use super::point::Point;
use crate::optim::merit::{max_violation, Scaling};
use crate::optim::qp::QpSolution;
use crate::optim::{ConstraintKind, Effort, Iteration, Kkt, OptimisationResult, Status};
use std::time::Instant;

/// The result at `point`: multipliers from the last QP unscaled, the run's counts and
/// wall time.
#[allow(clippy::too_many_arguments)]
pub(super) fn finish(
    status: Status,
    point: &Point,
    qp: Option<&QpSolution>,
    scaling: &Scaling,
    kinds: &[ConstraintKind],
    kkt: Kkt,
    history: Vec<Iteration>,
    mut effort: Effort,
    start: Instant,
) -> OptimisationResult {
    effort.wall_time_s = start.elapsed().as_secs_f64();
    let n = point.x.len();
    let unscale = |v: f64| v / scaling.objective;
    let mut multipliers = vec![0.0; kinds.len()];
    let (mut zl, mut zu) = (vec![0.0; n], vec![0.0; n]);
    if let Some(q) = qp {
        let (mut ie, mut ii) = (0, 0);
        for (i, k) in kinds.iter().enumerate() {
            let scaled = match k {
                ConstraintKind::Equality => {
                    ie += 1;
                    q.eq_multipliers[ie - 1]
                }
                ConstraintKind::Inequality => {
                    ii += 1;
                    q.in_multipliers[ii - 1].max(0.0)
                }
            };
            multipliers[i] = unscale(scaled * scaling.constraints[i]);
        }
        zl = q
            .lower_multipliers
            .iter()
            .map(|v| unscale(v.max(0.0)))
            .collect();
        zu = q
            .upper_multipliers
            .iter()
            .map(|v| unscale(v.max(0.0)))
            .collect();
    }
    OptimisationResult {
        status,
        x: point.x.clone(),
        objective: point.values.objective,
        constraints: point.values.constraints.clone(),
        multipliers,
        bound_multipliers_lower: zl,
        bound_multipliers_upper: zu,
        kkt,
        max_violation: max_violation(kinds, &point.values.constraints),
        history,
        effort,
    }
}
