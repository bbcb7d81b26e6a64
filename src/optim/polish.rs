//! Polishing an interior-point QP solution on its active set.
//!
//! An interior-point solution stays a little inside every active bound and constraint (by
//! about the solver's tolerance). Near an SQP solution the step, and the decrease it
//! predicts, shrink below that offset, and the step stops being a descent direction. Here
//! the active set is read off the interior-point solution (a bound or inequality is active
//! when its multiplier exceeds its slack) and the equality-constrained QP on that set,
//!
//! ```text
//!   B_FF d_F + g_F + J_AFᵀ λ = −B_F,X d_X      (free variables F, fixed X at their bounds)
//!   J_A d + c_A = 0                             (active constraints A)
//! ```
//!
//! is solved directly, to machine precision. The polished solution is used only if it is
//! consistent: free variables inside their bounds, inactive constraints satisfied and all
//! multipliers of the right sign; otherwise the interior-point solution is kept.

use super::hessian::Curvature;
use super::qp::{QpData, QpSolution};
use crate::linalg::dot;
use nalgebra::{DMatrix, DVector};

/// The polished solution, or `None` when the active-set solve is not consistent.
pub fn polish(data: &QpData, sol: &QpSolution) -> Option<QpSolution> {
    if sol.elastic_violation > 1e-3 {
        return None;
    }
    let n = data.gradient.len();
    let m_in = data.in_values.len();
    let d0 = &sol.step;
    // Fixed variables: at lower (−1), at upper (+1), free (0).
    let mut fixed = vec![0i8; n];
    for i in 0..n {
        let gap_l = d0[i] - data.step_lower[i];
        let gap_u = data.step_upper[i] - d0[i];
        if sol.lower_multipliers[i] > gap_l.max(0.0) && sol.lower_multipliers[i] > 0.0 {
            fixed[i] = -1;
        } else if sol.upper_multipliers[i] > gap_u.max(0.0) && sol.upper_multipliers[i] > 0.0 {
            fixed[i] = 1;
        }
        if data.step_lower[i] == data.step_upper[i] {
            fixed[i] = -1;
        }
    }
    // Active inequalities: those whose multiplier exceeds the slack.
    let mut active_in = vec![false; m_in];
    for k in 0..m_in {
        let slack = -(data.in_values[k] + dot(&data.in_jacobian[k], d0));
        if sol.in_multipliers[k] > slack.max(0.0) && sol.in_multipliers[k] > 0.0 {
            active_in[k] = true;
        }
    }
    // The interior-point solution may misjudge a few members of the active set; each
    // pass moves the variables and constraints that the direct solve shows on the wrong
    // side, as an active-set method would, and solves again.
    for _pass in 0..10 {
        if !independent_at_most(&fixed, &active_in, data.eq_values.len()) {
            return None;
        }
        match solve_on(data, sol, &fixed, &active_in) {
            Ok(p) => return Some(p),
            Err(changes) if !changes.is_empty() => {
                for change in changes {
                    match change {
                        Change::Fix(i, side) => fixed[i] = side,
                        Change::Free(i) => fixed[i] = 0,
                        Change::Activate(k) => active_in[k] = true,
                        Change::Deactivate(k) => active_in[k] = false,
                    }
                }
            }
            Err(_) => return None,
        }
    }
    None
}

/// Whether the active constraints are few enough to be linearly independent: no more
/// than the free variables. More (many payload cases whose constraints nearly coincide,
/// all judged active) make the active-set system singular, and its dense factorisation
/// the run's cost: 1000 payload cases spent 59 % of their time in LU factorisations of
/// systems that could not be solved. The interior-point solution serves there.
fn independent_at_most(fixed: &[i8], active_in: &[bool], equalities: usize) -> bool {
    let free = fixed.iter().filter(|&&f| f == 0).count();
    let active = equalities + active_in.iter().filter(|&&a| a).count();
    active <= free
}

/// A correction of the active set found by a direct solve.
enum Change {
    Fix(usize, i8),
    Free(usize),
    Activate(usize),
    Deactivate(usize),
}

/// The equality-constrained QP on the given active set, or every inconsistency found
/// (none when the system cannot be solved at all).
fn solve_on(
    data: &QpData,
    sol: &QpSolution,
    fixed: &[i8],
    active_in: &[bool],
) -> Result<QpSolution, Vec<Change>> {
    let n = data.gradient.len();
    let (m_eq, m_in) = (data.eq_values.len(), data.in_values.len());
    let mut rows: Vec<(&[f64], f64)> = Vec::new();
    for k in 0..m_eq {
        rows.push((&data.eq_jacobian[k], data.eq_values[k]));
    }
    for k in 0..m_in {
        if active_in[k] {
            rows.push((&data.in_jacobian[k], data.in_values[k]));
        }
    }
    let mut d = vec![0.0; n];
    for i in 0..n {
        d[i] = match fixed[i] {
            -1 => data.step_lower[i],
            1 => data.step_upper[i],
            _ => 0.0,
        };
    }
    // A free variable without curvature, cost or active row (the auxiliary variables of
    // payload cases that are not the worst) is undetermined by the QP: any value that keeps
    // the inactive rows satisfied is optimal, and the equality system would be singular.
    // It stays where the interior-point solution put it.
    let parked: Vec<bool> = (0..n)
        .map(|i| {
            fixed[i] == 0
                && data.gradient[i] == 0.0
                && data.curvature.is_zero_at(i)
                && rows.iter().all(|(row, _)| row[i] == 0.0)
        })
        .collect();
    for i in 0..n {
        if parked[i] {
            d[i] = sol.step[i].clamp(data.step_lower[i], data.step_upper[i]);
        }
    }
    let free: Vec<usize> = (0..n).filter(|&i| fixed[i] == 0 && !parked[i]).collect();
    // An active row without entries on the free variables (a section row whose two
    // variables both sit on bounds) constrains nothing the system solves for: it is left
    // out with a zero multiplier, provided the fixed values satisfy it.
    let active_rows = rows;
    let kept: Vec<usize> = (0..active_rows.len())
        .filter(|&r| free.iter().any(|&i| active_rows[r].0[i] != 0.0))
        .collect();
    let rows: Vec<(&[f64], f64)> = kept.iter().map(|&r| active_rows[r]).collect();
    let bd_fixed = data.curvature.times(&d); // B d with free entries still zero
                                             // Right-hand sides with the fixed part moved over.
    let rhs_stat: Vec<f64> = free
        .iter()
        .map(|&i| -data.gradient[i] - bd_fixed[i])
        .collect();
    let rhs_cons: Vec<f64> = rows.iter().map(|(row, c)| -c - dot(row, &d)).collect();
    let system = ActiveSystem {
        free: &free,
        rows: &rows,
        rhs_stat: &rhs_stat,
        rhs_cons: &rhs_cons,
    };
    let lambda = match data.curvature {
        Curvature::Dense(b) => system.solve_dense(b, &mut d),
        Curvature::Diagonal(diag) => system.solve_diagonal(diag, &mut d),
    }
    .ok_or_else(Vec::new)?;
    if d.iter().chain(&lambda).any(|v| !v.is_finite()) {
        return Err(Vec::new());
    }
    let mut lambda_all = vec![0.0; active_rows.len()];
    for (&r, l) in kept.iter().zip(&lambda) {
        lambda_all[r] = *l;
    }
    let tol = 1e-9;
    let left_out = (0..active_rows.len()).filter(|r| !kept.contains(r));
    for r in left_out {
        let (row, c) = active_rows[r];
        let value = c + dot(row, &d);
        if (r < m_eq && value.abs() > tol) || value > tol {
            return Err(Vec::new());
        }
    }
    let lambda = lambda_all;
    let mut changes = Vec::new();
    // Consistency checks.
    let scale = 1.0 + data.gradient.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    for &i in &free {
        if d[i] < data.step_lower[i] - tol {
            changes.push(Change::Fix(i, -1));
        } else if d[i] > data.step_upper[i] + tol {
            changes.push(Change::Fix(i, 1));
        }
    }
    let mut eq_multipliers = vec![0.0; m_eq];
    let mut in_multipliers = vec![0.0; m_in];
    let mut r = 0;
    for item in eq_multipliers.iter_mut() {
        *item = lambda[r];
        r += 1;
    }
    for k in 0..m_in {
        if active_in[k] {
            if lambda[r] < -tol * scale {
                changes.push(Change::Deactivate(k));
            }
            in_multipliers[k] = lambda[r].max(0.0);
            r += 1;
        } else if data.in_values[k] + dot(&data.in_jacobian[k], &d) > tol {
            changes.push(Change::Activate(k));
        }
    }
    let (lower_multipliers, upper_multipliers) = bound_multipliers(
        data,
        fixed,
        &d,
        (&eq_multipliers, &in_multipliers),
        tol * scale,
        &mut changes,
    );
    if !changes.is_empty() {
        return Err(changes);
    }
    Ok(QpSolution {
        step: d,
        eq_multipliers,
        in_multipliers,
        lower_multipliers,
        upper_multipliers,
        elastic_violation: 0.0,
        status: sol.status,
        iterations: sol.iterations,
        route: sol.route,
    })
}

/// The bound multipliers from the stationarity residual of the fixed variables, with a
/// change freeing every variable whose residual has the wrong sign (beyond `tol`).
fn bound_multipliers(
    data: &QpData,
    fixed: &[i8],
    d: &[f64],
    (eq_multipliers, in_multipliers): (&[f64], &[f64]),
    tol: f64,
    changes: &mut Vec<Change>,
) -> (Vec<f64>, Vec<f64>) {
    let n = d.len();
    let bd = data.curvature.times(d);
    let mut lower_multipliers = vec![0.0; n];
    let mut upper_multipliers = vec![0.0; n];
    for i in 0..n {
        if fixed[i] == 0 {
            continue;
        }
        let mut res = bd[i] + data.gradient[i];
        for (k, row) in data.eq_jacobian.iter().enumerate() {
            res += row[i] * eq_multipliers[k];
        }
        for (k, row) in data.in_jacobian.iter().enumerate() {
            res += row[i] * in_multipliers[k];
        }
        // Stationarity: res + z_u − z_l = 0.
        if fixed[i] < 0 {
            if res < -tol {
                changes.push(Change::Free(i));
            }
            lower_multipliers[i] = res.max(0.0);
        } else {
            if res > tol {
                changes.push(Change::Free(i));
            }
            upper_multipliers[i] = (-res).max(0.0);
        }
    }
    (lower_multipliers, upper_multipliers)
}

/// The equality-constrained QP on an active set: the free variables, the active rows
/// (gradient, value), and the right-hand sides of stationarity (on the free variables)
/// and of the rows, with the fixed variables' part moved over.
struct ActiveSystem<'a> {
    free: &'a [usize],
    rows: &'a [(&'a [f64], f64)],
    rhs_stat: &'a [f64],
    rhs_cons: &'a [f64],
}

impl ActiveSystem<'_> {
    /// With a dense B: the KKT system [B_FF Jᵀ; J 0] solved whole. Writes the free
    /// variables' step into `d`; returns the rows' multipliers.
    fn solve_dense(&self, b: &DMatrix<f64>, d: &mut [f64]) -> Option<Vec<f64>> {
        let (free, rows) = (self.free, self.rows);
        let (nf, m) = (free.len(), rows.len());
        let size = nf + m;
        let mut k = DMatrix::zeros(size, size);
        for (a, &i) in free.iter().enumerate() {
            for (c, &j) in free.iter().enumerate() {
                k[(a, c)] = b[(i, j)];
            }
            for (r, (row, _)) in rows.iter().enumerate() {
                k[(a, nf + r)] = row[i];
                k[(nf + r, a)] = row[i];
            }
        }
        let rhs = DVector::from_iterator(size, self.rhs_stat.iter().chain(self.rhs_cons).copied());
        let x = solve_small(k, rhs)?;
        for (a, &i) in free.iter().enumerate() {
            d[i] = x[a];
        }
        Some((0..m).map(|r| x[nf + r]).collect())
    }

    /// With a diagonal B: free variables with curvature (P) are eliminated; those without
    /// (Z, the few linear variables) stay in a small dense system with the multipliers.
    fn solve_diagonal(&self, diag: &[f64], d: &mut [f64]) -> Option<Vec<f64>> {
        let (free, rows) = (self.free, self.rows);
        let (rhs_stat, rhs_cons) = (self.rhs_stat, self.rhs_cons);
        let m = rows.len();
        let (p, z): (Vec<usize>, Vec<usize>) = free.iter().partition(|&&i| diag[i] > 0.0);
        let nz = z.len();
        let size = m + nz;
        let mut k = DMatrix::zeros(size, size);
        let mut rhs = DVector::zeros(size);
        let mut position = vec![usize::MAX; d.len()];
        for (a, &i) in free.iter().enumerate() {
            position[i] = a;
        }
        let free_pos = |i: usize| position[i];
        for r in 0..m {
            let (row_r, _) = rows[r];
            for s in 0..m {
                let (row_s, _) = rows[s];
                k[(r, s)] = -p
                    .iter()
                    .map(|&i| row_r[i] * row_s[i] / diag[i])
                    .sum::<f64>();
            }
            for (c, &i) in z.iter().enumerate() {
                k[(r, m + c)] = row_r[i];
                k[(m + c, r)] = row_r[i];
            }
            rhs[r] = rhs_cons[r]
                - p.iter()
                    .map(|&i| row_r[i] * rhs_stat[free_pos(i)] / diag[i])
                    .sum::<f64>();
        }
        for (c, &i) in z.iter().enumerate() {
            rhs[m + c] = rhs_stat[free_pos(i)];
        }
        let x = solve_small(k, rhs)?;
        let lambda: Vec<f64> = (0..m).map(|r| x[r]).collect();
        for &i in &p {
            let jl: f64 = rows
                .iter()
                .zip(&lambda)
                .map(|((row, _), l)| row[i] * l)
                .sum();
            d[i] = (rhs_stat[free_pos(i)] - jl) / diag[i];
        }
        for (c, &i) in z.iter().enumerate() {
            d[i] = x[m + c];
        }
        Some(lambda)
    }
}

/// Solve a small dense system (empty systems have the empty solution).
fn solve_small(k: DMatrix<f64>, rhs: DVector<f64>) -> Option<DVector<f64>> {
    if rhs.is_empty() {
        return Some(rhs);
    }
    k.lu().solve(&rhs)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::optim::hessian::Curvature;

    /// min ½‖d‖² subject to `rows` copies of 1 − d₀ − d₁ ≤ 0 (optimum d = (½, ½)), from
    /// an interior-point answer a little inside the constraint.
    fn polish_with_copies(rows: usize) -> Option<QpSolution> {
        let curvature = Curvature::identity(2, true);
        let gradient = [0.0, 0.0];
        let in_values = vec![1.0; rows];
        let in_jacobian = vec![vec![-1.0, -1.0]; rows];
        let (lower, upper) = ([-10.0, -10.0], [10.0, 10.0]);
        let data = QpData {
            curvature: &curvature,
            gradient: &gradient,
            eq_values: &[],
            eq_jacobian: &[],
            in_values: &in_values,
            in_jacobian: &in_jacobian,
            step_lower: &lower,
            step_upper: &upper,
            elastic_penalty: 1e3,
        };
        let sol = QpSolution {
            step: vec![0.5 + 1e-9, 0.5 + 1e-9],
            eq_multipliers: vec![],
            in_multipliers: vec![0.5 / rows as f64; rows],
            lower_multipliers: vec![0.0; 2],
            upper_multipliers: vec![0.0; 2],
            elastic_violation: 0.0,
            status: clarabel::solver::SolverStatus::Solved,
            iterations: 5,
            route: "test",
        };
        polish(&data, &sol)
    }

    #[test]
    fn one_active_row_is_polished_to_machine_precision() {
        let p = polish_with_copies(1).expect("polished");
        assert!(
            p.step.iter().all(|d| (d - 0.5).abs() < 1e-15),
            "{:?}",
            p.step
        );
        assert!((p.in_multipliers[0] - 0.5).abs() < 1e-15);
    }

    #[test]
    fn more_active_rows_than_free_variables_keep_the_interior_point_answer() {
        // Three copies of one row are dependent: the active-set system is singular. The
        // answer is no polish either way (a factorisation would fail too); what the count
        // decides is that none is attempted, which the assertions below pin down.
        assert!(polish_with_copies(3).is_none());
        assert!(!independent_at_most(&[0, 0], &[true, true, true], 0));
        assert!(independent_at_most(&[0, 0], &[true, true, false], 0));
        assert!(!independent_at_most(&[1, 0], &[true, true], 0));
    }
}
