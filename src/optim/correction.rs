//! The second-order correction of an SQP step.
//!
//! Near a solution with curved active constraints the full SQP step d lowers the objective
//! by O(‖d‖²) but raises the violation by O(‖d‖²) too, so an ℓ1 merit function with a
//! large penalty rejects it and the line search crawls (the Maratos effect). The correction
//! projects x + d back onto the active constraints,
//!
//! ```text
//!     d_c = −J_Aᵀ (J_A J_Aᵀ)⁻¹ c_A(x + d),
//! ```
//!
//! the least-norm step that removes the active constraints' violation at x + d to first
//! order, with J_A the (scaled) Jacobian rows of the equalities and of the inequalities
//! whose QP multiplier is positive, restricted to the variables not held at a bound. The
//! corrected point is tried once before backtracking.

use super::ConstraintKind;
use nalgebra::{DMatrix, DVector};

/// The correction step at the full-step point `x_full`, or `None` where there is nothing
/// to correct or the active rows are dependent.
pub(crate) fn second_order_correction(
    jacobian: &[Vec<f64>],
    kinds: &[ConstraintKind],
    multipliers: &[f64],
    constraints_at_full: &[f64],
    x_full: &[f64],
    lower: &[f64],
    upper: &[f64],
) -> Option<Vec<f64>> {
    let n = x_full.len();
    let lambda_max = multipliers.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    let active: Vec<usize> = (0..kinds.len())
        .filter(|&i| match kinds[i] {
            ConstraintKind::Equality => true,
            ConstraintKind::Inequality => multipliers[i] > 1e-10 * lambda_max.max(1.0),
        })
        .collect();
    if active.is_empty() {
        return None;
    }
    let at_bound = |j: usize| {
        let tol = 1e-12 * (1.0 + x_full[j].abs());
        x_full[j] - lower[j] <= tol || upper[j] - x_full[j] <= tol
    };
    let free: Vec<usize> = (0..n).filter(|&j| !at_bound(j)).collect();
    if free.is_empty() {
        return None;
    }
    let j_a = DMatrix::from_fn(active.len(), free.len(), |r, c| {
        jacobian[active[r]][free[c]]
    });
    let residual =
        DVector::from_iterator(active.len(), active.iter().map(|&i| constraints_at_full[i]));
    if residual.iter().all(|v| *v == 0.0) {
        return None;
    }
    let gram = &j_a * j_a.transpose();
    let y = gram.cholesky()?.solve(&residual);
    let step = -(j_a.transpose() * y);
    if step.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let mut out = vec![0.0; n];
    for (k, &j) in free.iter().enumerate() {
        out[j] = step[k];
    }
    Some(out)
}
