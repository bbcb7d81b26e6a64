//! The pieces of one SQP iteration: the move-limited step box, the QP solve, the
//! multipliers, the merit function's slope along the step and the secant pair of the
//! curvature update.

use super::point::Point;
use super::program::Program;
use crate::error::Result;
use crate::linalg::dot;
use crate::optim::hessian::Curvature;
use crate::optim::merit::violation;
use crate::optim::merit::Scaling;
use crate::optim::qp::{QpData, QpSolution, QpSubproblems};
use crate::optim::{ConstraintKind, Effort, NlpProblem};
use std::time::Instant;

/// Bounds on the step d: the variable bounds, and for curved variables the move limit
/// (a fraction of the variable's magnitude, at least 1e-3 of its range).
pub(super) fn step_box(
    x: &[f64],
    lower: &[f64],
    upper: &[f64],
    curved: &[bool],
    move_limit: f64,
) -> (Vec<f64>, Vec<f64>) {
    let n = x.len();
    let limit = |i: usize| move_limit * x[i].abs().max(1e-3 * (upper[i] - lower[i]));
    let step_lower = (0..n)
        .map(|i| {
            let l = lower[i] - x[i];
            if curved[i] {
                l.max(-limit(i))
            } else {
                l
            }
        })
        .collect();
    let step_upper = (0..n)
        .map(|i| {
            let u = upper[i] - x[i];
            if curved[i] {
                u.min(limit(i))
            } else {
                u
            }
        })
        .collect();
    (step_lower, step_upper)
}

/// Whether the step stopped at the move limit (not at a variable bound) anywhere.
pub(super) fn hit_move_limit(
    d: &[f64],
    x: &[f64],
    (step_lower, step_upper): (&[f64], &[f64]),
    lower: &[f64],
    upper: &[f64],
    curved: &[bool],
) -> bool {
    (0..d.len()).any(|i| {
        curved[i]
            && ((d[i] - step_lower[i]).abs() <= 1e-12 * (1.0 + d[i].abs())
                && step_lower[i] > lower[i] - x[i]
                || (d[i] - step_upper[i]).abs() <= 1e-12 * (1.0 + d[i].abs())
                    && step_upper[i] < upper[i] - x[i])
    })
}

/// The multipliers the exact model is built with.
pub(super) enum ModelMultipliers<'a> {
    /// The last QP's, in the constraint order.
    Qp(&'a [f64]),
    /// None yet (the first iteration): zero, so that the model is the objective's own
    /// Hessian (in reciprocal sizes), and only where that is positive definite on the
    /// free variables.
    ///
    /// A convex objective's curvature (a compliance, a tip deflection; a mass, convex in
    /// reciprocal sizes) is a better first model than BFGS's identity: Prob-I 6 → 5
    /// iterations, Prob-I ≤ 1.3 M 6 → 5, the OpenMDAO beam at 50 elements 6 → 5, every
    /// other shipped problem in as many iterations as before. Without the test for
    /// definiteness the bound form's linear objective (a zero Hessian) made the first
    /// model flat, and max f3 went to a lower local optimum (368.47 against 375.21 Hz);
    /// least-squares multipliers in place of zero ones sent the bandwidth to a lower one.
    NoneYet,
}

/// The exact curvature model at `point`: the problem's Lagrangian Hessian for the scaled
/// functions (objective weight and multipliers times their scale factors) with the
/// multipliers of the last QP (or none yet, see [`ModelMultipliers`]), convexified on the
/// constraints that QP found active and the variables at their bounds, with the curvature
/// of the `reciprocal` variables taken in their reciprocals ([`add_reciprocal_curvature`]);
/// `None` where the problem has no Hessian (or it fails here). Its time goes to the
/// evaluations.
#[allow(clippy::too_many_arguments)]
pub(super) fn exact_curvature(
    problem: &mut dyn NlpProblem,
    point: &Point,
    multipliers: ModelMultipliers,
    scaling: &Scaling,
    kinds: &[ConstraintKind],
    (lower, upper): (&[f64], &[f64]),
    curved: &[bool],
    reciprocal: &[bool],
    effort: &mut Effort,
) -> Result<Option<Curvature>> {
    let zero;
    let (multipliers, first) = match multipliers {
        ModelMultipliers::Qp(lambda) => (lambda, false),
        ModelMultipliers::NoneYet => {
            zero = vec![0.0; kinds.len()];
            (zero.as_slice(), true)
        }
    };
    let weights: Vec<f64> = multipliers
        .iter()
        .zip(&scaling.constraints)
        .map(|(l, s)| l * s)
        .collect();
    let t = Instant::now();
    let h = problem.lagrangian_hessian(&point.x, scaling.objective, &weights);
    effort.evaluation_time_s += t.elapsed().as_secs_f64();
    // A problem without a Hessian answers `None` before computing anything.
    if !matches!(h, Ok(None)) {
        effort.hessian_evaluations += 1;
    }
    // The Hessian is only a model: where it cannot be had at this point (a repeated
    // eigenvalue makes the eigenvector-derivative system singular), BFGS stands in.
    let Ok(Some(mut h)) = h else {
        return Ok(None);
    };
    add_reciprocal_curvature(&mut h, point, multipliers, reciprocal);
    let active: Vec<&[f64]> = point
        .jac
        .iter()
        .zip(kinds.iter().zip(multipliers))
        .filter(|(_, (k, l))| **k == ConstraintKind::Equality || **l > 0.0)
        .map(|(row, _)| row.as_slice())
        .collect();
    let at_bound: Vec<bool> = (0..point.x.len())
        .map(|i| point.x[i] <= lower[i] || point.x[i] >= upper[i])
        .collect();
    if first && !definite_on_free(&h, &at_bound, curved) {
        return Ok(None);
    }
    Ok(Some(Curvature::convexified(&h, &active, &at_bound, curved)))
}

/// Whether the symmetric part of `h` is safely positive definite on the curved variables
/// off their bounds (a Cholesky factor with no pivot below 10⁻⁹ of its largest entry).
fn definite_on_free(h: &nalgebra::DMatrix<f64>, at_bound: &[bool], curved: &[bool]) -> bool {
    let free: Vec<usize> = (0..h.nrows())
        .filter(|&i| curved[i] && !at_bound[i])
        .collect();
    let sub = nalgebra::DMatrix::from_fn(free.len(), free.len(), |a, b| {
        0.5 * (h[(free[a], free[b])] + h[(free[b], free[a])])
    });
    let top = sub.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    top > 0.0 && crate::optim::hessian::safely_definite(&sub, top)
}

/// The Lagrangian's Hessian H in the variables v as the Newton model of the `reciprocal`
/// ones taken in y = 1/v: with v = 1/y, dv/dy = −v² and d²v/dy² = 2v³, the Hessian in y,
/// D H D + diag(∂L/∂v · d²v/dy²) with D = diag(dv/dy), mapped back to v is
///
/// ```text
///   B = H + 2 diag(∂L/∂v_i / v_i)      (∂L/∂v = ∇f + Σ λ_j ∇c_j at the QP's multipliers)
/// ```
///
/// The QP stays in v, where the mass is linear; only its curvature is that of the
/// quadratic model in y. Where a free variable is stationary (∂L/∂v_i = 0, at every KKT
/// point) B is H, so the local convergence is Newton's. Stiffness-like responses are
/// close to linear in reciprocal sizes (a statically determinate link's tip deflection
/// Σ c_e/v_e² is quadratic in them), so far from the optimum the model's steps are better:
/// Newton in v overshoots a size that must shrink (past zero, caught by the move limit
/// only) and grows one that must grow by a third per iteration. Measured on the 20-element
/// thesis problems (iterations with B = H → with the reciprocal model, the same optima):
/// Prob-I 8 → 6, Prob-I ≤ 1.3 M 7 → 6, Prob-II 10 → 8, Prob-II ≤ 1.3 M 10 → 8, µ = 0.2
/// 8 → 7, Prob-III 11 → 9, Prob-III ≤ 1.3 M 11 → 8, max f1 9 → 7, f2 9 → 8, f3 12 → 11,
/// bandwidth 10 → 10; the OpenMDAO beam at 50 elements 8 → 6, min mass with f1 ≥ 40 Hz
/// at 60 elements 122 → 59. One instance went the other way: the bandwidth at 40
/// elements converged to a lower local optimum (89.81 against 91.11 Hz; the problem has
/// several). Exponents between (the model in √v, in ln v) helped less; y = v⁻² and v⁻³
/// did worse than y = v.
fn add_reciprocal_curvature(
    h: &mut nalgebra::DMatrix<f64>,
    point: &Point,
    multipliers: &[f64],
    reciprocal: &[bool],
) {
    if !reciprocal.iter().any(|&r| r) {
        return;
    }
    let mut dl_dv = point.g.clone();
    for (row, l) in point.jac.iter().zip(multipliers) {
        for (g, r) in dl_dv.iter_mut().zip(row) {
            *g += l * r;
        }
    }
    for (i, &v) in point.x.iter().enumerate() {
        if reciprocal[i] && v > 0.0 {
            h[(i, i)] += 2.0 * dl_dv[i] / v;
        }
    }
}

/// The step box with each linear variable's side tightened to what the linearised
/// constraints imply (twice it, plus 10⁻³): a row c + J d ≤ 0 with J_i > 0 and no other
/// linear variable gives d_i ≤ (|c| + Σ_{j≠i} |J_j| max(|l_j|, |u_j|)) / J_i over the box
/// of the others (J_i < 0 bounds d_i below; an equality row both ways). The QP's feasible
/// set is unchanged, but the bound formulation's auxiliary variables lose their wide
/// placeholder bounds ([0, 10³] for a goal of order 1), which had set clarabel's starting
/// point (μ₀ of order 10⁴): 5.03 interior-point iterations per QP over the eleven thesis
/// problems against 6.70 without (320 QPs), for the same steps. (Capping the step at the variable's magnitude
/// instead did as well there but could bind, and then changed the path: max f1 at 400
/// elements with 0.01 d bounds ended line-search-failed.)
fn implied_box(
    (lower, upper): (&[f64], &[f64]),
    curved: &[bool],
    (ce, je): (&[f64], &[Vec<f64>]),
    (ci, ji): (&[f64], &[Vec<f64>]),
) -> (Vec<f64>, Vec<f64>) {
    let (mut lower, mut upper) = (lower.to_vec(), upper.to_vec());
    let reach: Vec<f64> = lower
        .iter()
        .zip(&upper)
        .map(|(l, u)| l.abs().max(u.abs()))
        .collect();
    let rows = je
        .iter()
        .zip(ce)
        .map(|(r, c)| (r, c, true))
        .chain(ji.iter().zip(ci).map(|(r, c)| (r, c, false)));
    let mut implied_lo = vec![f64::INFINITY; lower.len()];
    let mut implied_hi = vec![f64::INFINITY; lower.len()];
    for (row, c, equality) in rows {
        let linear: Vec<usize> = (0..row.len())
            .filter(|&j| !curved[j] && row[j] != 0.0)
            .collect();
        let &[i] = linear.as_slice() else {
            continue;
        };
        let rest: f64 = (0..row.len())
            .filter(|&j| j != i)
            .map(|j| row[j].abs() * reach[j])
            .sum();
        let bound = (c.abs() + rest) / row[i].abs();
        if equality || row[i] > 0.0 {
            implied_hi[i] = implied_hi[i].min(bound);
        }
        if equality || row[i] < 0.0 {
            implied_lo[i] = implied_lo[i].min(bound);
        }
    }
    for i in 0..lower.len() {
        if implied_hi[i].is_finite() {
            upper[i] = upper[i].min(2.0 * implied_hi[i] + 1e-3);
        }
        if implied_lo[i].is_finite() {
            lower[i] = lower[i].max(-(2.0 * implied_lo[i] + 1e-3));
        }
    }
    (lower, upper)
}

/// The QP at `point` with curvature `curvature`, over the step box (the linear variables'
/// sides tightened by [`implied_box`]); its time and count go to `effort`.
pub(super) fn solve_qp(
    qp: &mut QpSubproblems,
    curvature: &Curvature,
    point: &Point,
    (eq, ineq): (&[usize], &[usize]),
    (step_lower, step_upper, curved): (&[f64], &[f64], &[bool]),
    elastic_penalty: f64,
    effort: &mut Effort,
) -> Result<QpSolution> {
    let rows = |idx: &[usize]| -> (Vec<f64>, Vec<Vec<f64>>) {
        (
            idx.iter().map(|&i| point.c[i]).collect(),
            idx.iter().map(|&i| point.jac[i].clone()).collect(),
        )
    };
    let (ce, je) = rows(eq);
    let (ci, ji) = rows(ineq);
    let t = Instant::now();
    let (step_lower, step_upper) =
        implied_box((step_lower, step_upper), curved, (&ce, &je), (&ci, &ji));
    let data = QpData {
        curvature,
        gradient: &point.g,
        eq_values: &ce,
        eq_jacobian: &je,
        in_values: &ci,
        in_jacobian: &ji,
        step_lower: &step_lower,
        step_upper: &step_upper,
        elastic_penalty,
    };
    let sol = qp.solve(&data)?;
    effort.qp_time_s += t.elapsed().as_secs_f64();
    effort.qp_solves += 1;
    Ok(sol)
}

/// The QP's multipliers in the constraint order (inequalities' clipped at 0).
pub(super) fn multipliers(
    n_constraints: usize,
    eq: &[usize],
    ineq: &[usize],
    sol: &QpSolution,
) -> Vec<f64> {
    let mut lambda = vec![0.0; n_constraints];
    for (k, &i) in eq.iter().enumerate() {
        lambda[i] = sol.eq_multipliers[k];
    }
    for (k, &i) in ineq.iter().enumerate() {
        lambda[i] = sol.in_multipliers[k].max(0.0);
    }
    lambda
}

/// The ℓ1 merit function's slope along d, D = ∇fᵀd − μ(v(x) − v_lin(d)), and the
/// violation v(x). The violation the step removes is taken from the linearised
/// constraints at d: the QP's elastic slacks carry interior-point noise of its tolerance,
/// which would otherwise decide the sign of a tiny slope.
pub(super) fn merit_slope(
    point: &Point,
    d: &[f64],
    kinds: &[ConstraintKind],
    mu: f64,
) -> (f64, f64) {
    let v0 = violation(kinds, &point.c);
    let linearised: Vec<f64> = point
        .c
        .iter()
        .zip(&point.jac)
        .map(|(c, row)| c + dot(row, d))
        .collect();
    let v_lin = violation(kinds, &linearised);
    (dot(&point.g, d) - mu * (v0 - v_lin).max(0.0), v0)
}

/// The secant pair (s, y) of the curvature update on the curved variables, in the
/// program's variables y(x) with diagonal dy/dx ([`Program::dy_dx`]): s = y(x₊) − y(x)
/// and the change of the Lagrangian gradient (same multipliers) with respect to y,
/// ∇_y L = ∇_x L / (dy/dx).
pub(super) fn secant_pair(
    point: &Point,
    new_point: &Point,
    lambda: &[f64],
    program: &Program,
) -> (Vec<f64>, Vec<f64>) {
    let curved = &program.curved;
    let lag = |p: &Point| -> Vec<f64> {
        let mut g = p.g.clone();
        for (row, l) in p.jac.iter().zip(lambda) {
            for (gi, ri) in g.iter_mut().zip(row) {
                *gi += l * ri;
            }
        }
        let d = program.dy_dx(&p.x);
        g.iter().zip(&d).map(|(a, b)| a / b).collect()
    };
    let (g_new, g_old) = (lag(new_point), lag(point));
    let (y_new, y_old) = (program.to_y(&new_point.x), program.to_y(&point.x));
    let n = point.x.len();
    let step = (0..n)
        .map(|i| if curved[i] { y_new[i] - y_old[i] } else { 0.0 })
        .collect();
    let y = (0..n)
        .map(|i| if curved[i] { g_new[i] - g_old[i] } else { 0.0 })
        .collect();
    (step, y)
}

#[cfg(test)]
mod tests {
    use super::implied_box;

    #[test]
    fn linear_variables_get_the_bounds_their_rows_imply() {
        // d₀ curved in [−0.5, 0.5]; d₁ linear with placeholder bounds [−1, 999] in the
        // bound row d₁ − 2 d₀ − 0.1 ≤ 0 (c = −0.1, J = (−2, 1)): d₁ ≤ (0.1 + 2·0.5)/1 = 1.1,
        // relaxed to 2·1.1 + 10⁻³; nothing bounds it below. d₂, linear and in no row
        // alone (the row with two linear variables is skipped), keeps its bounds.
        let (lower, upper) = ([-0.5, -1.0, -1.0], [0.5, 999.0, 999.0]);
        let curved = [true, false, false];
        let rows = vec![vec![-2.0, 1.0, 0.0], vec![0.0, 1.0, -1.0]];
        let (lo, hi) = implied_box((&lower, &upper), &curved, (&[], &[]), (&[-0.1, 0.0], &rows));
        assert_eq!(lo, vec![-0.5, -1.0, -1.0]);
        assert_eq!(hi[0], 0.5);
        assert!((hi[1] - 2.201).abs() < 1e-14, "{hi:?}");
        assert_eq!(hi[2], 999.0);
        // An equality row bounds both ways.
        let lower = [-0.5, -999.0, -999.0];
        let (lo, hi) = implied_box((&lower, &upper), &curved, (&[-0.1], &rows[..1]), (&[], &[]));
        assert!((lo[1] + 2.201).abs() < 1e-14 && (hi[1] - 2.201).abs() < 1e-14);
    }
}
