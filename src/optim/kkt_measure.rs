//! A KKT error that does not depend on which optimiser produced the point: the multipliers
//! are estimated afresh at the final point from the problem's own gradients, so that
//! solvers that report multipliers (linkopt's SQP) and solvers that do not (SLSQP, COBYLA,
//! OC, the augmented Lagrangian) are judged by one rule.
//!
//! With r(w) = ∇f + Jᵀλ − z_l + z_u the Lagrangian gradient, w = (λ, z_l, z_u) the
//! multipliers and s the slack each multiplier pairs with (|c_i| for an inequality,
//! x − l and u − x for the bounds, 0 for an equality), the estimate solves
//!
//! ```text
//!     minimise ½‖r(w)‖² + ½‖diag(s) w‖²   subject to  λ_ineq ≥ 0,  z_l ≥ 0,  z_u ≥ 0,
//! ```
//!
//! a convex QP (clarabel), refined by an exact least-squares solve on the multipliers it
//! leaves positive. The measures are then ‖r‖∞, max |s·w| and the largest violation, in
//! the program's scaled units, as the SQP states its own.

use super::merit::max_violation;
use super::{ConstraintKind, Kkt, NlpProblem};
use crate::error::{Error, Result};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};

/// Slacks above this are treated as this (an infinite bound pairs with a zero multiplier).
const LARGEST_SLACK: f64 = 1e6;

/// The problem's first-order data at one point.
struct Data {
    g: Vec<f64>,
    jac: Vec<Vec<f64>>,
    /// Complementarity weights of (λ, z_l, z_u).
    slack: Vec<f64>,
    /// Which multipliers are sign-constrained (all but the equalities' λ).
    signed: Vec<bool>,
}

impl Data {
    fn m(&self) -> usize {
        self.jac.len()
    }

    fn n(&self) -> usize {
        self.g.len()
    }

    /// The Lagrangian gradient r(w).
    fn residual(&self, w: &[f64]) -> Vec<f64> {
        let (m, n) = (self.m(), self.n());
        let mut r = self.g.clone();
        for (row, l) in self.jac.iter().zip(w) {
            for (ri, ji) in r.iter_mut().zip(row) {
                *ri += l * ji;
            }
        }
        for k in 0..n {
            r[k] += w[m + n + k] - w[m + k];
        }
        r
    }

    fn kkt(&self, w: &[f64], feasibility: f64) -> Kkt {
        let r = self.residual(w);
        Kkt {
            stationarity: r.iter().fold(0.0, |a, v| a.max(v.abs())),
            feasibility,
            complementarity: w
                .iter()
                .zip(&self.slack)
                .fold(0.0, |a, (w, s)| a.max((w * s).abs())),
        }
    }

    /// Entry (i, j) of P = AᵀA + diag(s²), A = [Jᵀ | −I | I].
    fn p_entry(&self, i: usize, j: usize) -> f64 {
        let (m, n) = (self.m(), self.n());
        let column = |k: usize| -> Column {
            if k < m {
                Column::Lambda(k)
            } else if k < m + n {
                Column::Bound(k - m, -1.0)
            } else {
                Column::Bound(k - m - n, 1.0)
            }
        };
        let v = match (column(i), column(j)) {
            (Column::Lambda(a), Column::Lambda(b)) => {
                crate::linalg::dot(&self.jac[a], &self.jac[b])
            }
            (Column::Lambda(a), Column::Bound(k, sign))
            | (Column::Bound(k, sign), Column::Lambda(a)) => sign * self.jac[a][k],
            (Column::Bound(a, sa), Column::Bound(b, sb)) => {
                if a == b {
                    sa * sb
                } else {
                    0.0
                }
            }
        };
        if i == j {
            v + self.slack[i] * self.slack[i]
        } else {
            v
        }
    }

    /// Aᵀ∇f.
    fn q(&self) -> Vec<f64> {
        let mut q: Vec<f64> = self
            .jac
            .iter()
            .map(|row| crate::linalg::dot(row, &self.g))
            .collect();
        q.extend(self.g.iter().map(|g| -g));
        q.extend(self.g.iter().copied());
        q
    }
}

enum Column {
    Lambda(usize),
    /// Bound multiplier of variable k, entering r with this sign.
    Bound(usize, f64),
}

/// The KKT measures of `problem` at `x`, with multipliers estimated at `x`.
pub fn measure(problem: &mut dyn NlpProblem, x: &[f64]) -> Result<Kkt> {
    let kinds = problem.constraint_kinds();
    let (lower, upper) = problem.bounds();
    let values = problem.values(x)?;
    let grads = problem.gradients(x)?;
    let feasibility = max_violation(&kinds, &values.constraints);
    let mut slack: Vec<f64> = kinds
        .iter()
        .zip(&values.constraints)
        .map(|(k, c)| match k {
            ConstraintKind::Equality => 0.0,
            ConstraintKind::Inequality => c.abs(),
        })
        .collect();
    slack.extend(x.iter().zip(&lower).map(|(x, l)| (x - l).abs()));
    slack.extend(x.iter().zip(&upper).map(|(x, u)| (u - x).abs()));
    slack.iter_mut().for_each(|s| *s = s.min(LARGEST_SLACK));
    let mut signed: Vec<bool> = kinds
        .iter()
        .map(|k| *k == ConstraintKind::Inequality)
        .collect();
    signed.extend(std::iter::repeat_n(true, 2 * x.len()));
    let data = Data {
        g: grads.objective,
        jac: grads.jacobian,
        slack,
        signed,
    };
    let w = estimate(&data)?;
    let mut best = data.kkt(&w, feasibility);
    if let Some(refined) = refine(&data, &w) {
        let k = data.kkt(&refined, feasibility);
        if k.error() < best.error() {
            best = k;
        }
    }
    Ok(best)
}

/// The multipliers by the convex QP.
fn estimate(d: &Data) -> Result<Vec<f64>> {
    let (m, n) = (d.m(), d.n());
    let nv = m + 2 * n;
    // Upper triangle of P, column by column, with its structural non-zeros only.
    let (mut colptr, mut rowval, mut nzval) = (vec![0], Vec::new(), Vec::new());
    for j in 0..nv {
        let rows: Vec<usize> = if j < m {
            (0..=j).collect()
        } else if j < m + n {
            (0..m).chain([j]).collect()
        } else {
            (0..m).chain([j - n, j]).collect()
        };
        for i in rows {
            rowval.push(i);
            nzval.push(d.p_entry(i, j));
        }
        colptr.push(rowval.len());
    }
    let p = CscMatrix::new(nv, nv, colptr, rowval, nzval);
    // −w_k ≤ 0 for the sign-constrained multipliers.
    let signed: Vec<usize> = (0..nv).filter(|&k| d.signed[k]).collect();
    let (mut colptr, mut rowval, mut nzval) = (vec![0], Vec::new(), Vec::new());
    for j in 0..nv {
        if let Ok(row) = signed.binary_search(&j) {
            rowval.push(row);
            nzval.push(-1.0);
        }
        colptr.push(rowval.len());
    }
    let a = CscMatrix::new(signed.len(), nv, colptr, rowval, nzval);
    let b = vec![0.0; signed.len()];
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .tol_gap_abs(1e-16)
        .tol_gap_rel(1e-12)
        .tol_feas(1e-12)
        .max_iter(200)
        .build()
        .expect("valid clarabel settings");
    let cones = [SupportedConeT::NonnegativeConeT(signed.len())];
    let mut solver =
        DefaultSolver::new(&p, &d.q(), &a, &b, &cones, settings).map_err(|e| Error::Numerical {
            routine: "KKT measure",
            reason: format!("clarabel refused the multiplier estimate: {e:?}"),
        })?;
    solver.solve();
    // Any multipliers of the right signs give an upper bound of the KKT error (the measure
    // is the least error over them), so an estimate that clarabel could not finish to its
    // tolerances still measures honestly; only a non-finite one does not. (Max f1 at 500
    // elements had its measure refused before: NaN, now 4.8e-9.)
    let x = &solver.solution.x;
    let usable = x.iter().all(|v| v.is_finite())
        && !matches!(
            solver.solution.status,
            SolverStatus::PrimalInfeasible | SolverStatus::DualInfeasible
        );
    if usable {
        let mut w = x.clone();
        for (k, v) in w.iter_mut().enumerate() {
            if d.signed[k] {
                *v = v.max(0.0);
            }
        }
        Ok(w)
    } else {
        Err(Error::Numerical {
            routine: "KKT measure",
            reason: format!("the multiplier estimate ended {:?}", solver.solution.status),
        })
    }
}

/// The exact minimiser with the multipliers that `w` leaves near zero held at zero (the
/// interior-point answer is accurate only to its tolerances): a least-squares solve on
/// the rest, dropping any multiplier that comes out with the wrong sign and solving again.
fn refine(d: &Data, w: &[f64]) -> Option<Vec<f64>> {
    let scale = w.iter().fold(1.0f64, |a, v| a.max(v.abs()));
    let mut free: Vec<usize> = (0..w.len())
        .filter(|&k| !d.signed[k] || w[k] > 1e-6 * scale)
        .collect();
    let q = d.q();
    for _ in 0..10 {
        if free.is_empty() {
            return None;
        }
        let k = free.len();
        let p = nalgebra::DMatrix::from_fn(k, k, |i, j| d.p_entry(free[i], free[j]));
        let rhs = nalgebra::DVector::from_fn(k, |i, _| -q[free[i]]);
        let sol = p.lu().solve(&rhs)?;
        let wrong: Vec<usize> = (0..k)
            .filter(|&i| d.signed[free[i]] && sol[i] < 0.0)
            .map(|i| free[i])
            .collect();
        if wrong.is_empty() {
            let mut out = vec![0.0; w.len()];
            for (i, &f) in free.iter().enumerate() {
                out[f] = sol[i];
            }
            return Some(out);
        }
        free.retain(|f| !wrong.contains(f));
    }
    None
}
