//! The SQP's quadratic subproblem, solved by clarabel.
//!
//! In the step d (and elastic slacks p, q, w ≥ 0 that keep it feasible when the linearised
//! constraints are incompatible):
//!
//! ```text
//!   minimise   ½ dᵀ B d + gᵀ d + ρ Σ(p + q) + ρ Σ w
//!   subject to c_E + J_E d = p − q            (ZeroCone rows)
//!              c_I + J_I d ≤ w                (NonnegativeCone rows)
//!              l − x ≤ d ≤ u − x,  p, q, w ≥ 0
//! ```
//!
//! The clarabel problem is built once: the sparsity of P (dense upper triangle or
//! diagonal) and of A is fixed, and later iterations only refill values through
//! `update_P/A/q/b` (presolve is off so that clarabel accepts updates). If a refilled solve
//! fails, the subproblem is rebuilt from scratch once, since clarabel's equilibration is
//! computed from the first data it saw.

use super::hessian::Curvature;
use crate::error::{Error, Result};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};

/// Data of one subproblem.
pub struct QpData<'a> {
    pub curvature: &'a Curvature,
    pub gradient: &'a [f64],
    pub eq_values: &'a [f64],
    pub eq_jacobian: &'a [Vec<f64>],
    pub in_values: &'a [f64],
    pub in_jacobian: &'a [Vec<f64>],
    /// l − x and u − x.
    pub step_lower: &'a [f64],
    pub step_upper: &'a [f64],
    /// Penalty ρ on the elastic slacks.
    pub elastic_penalty: f64,
}

/// Solution of one subproblem.
#[derive(Clone, Debug)]
pub struct QpSolution {
    pub step: Vec<f64>,
    pub eq_multipliers: Vec<f64>,
    pub in_multipliers: Vec<f64>,
    pub lower_multipliers: Vec<f64>,
    pub upper_multipliers: Vec<f64>,
    /// Σ of the elastic slacks: the ℓ1 violation of the linearised constraints at d.
    pub elastic_violation: f64,
    pub status: SolverStatus,
    /// Interior-point iterations, over both solves when the tight one was needed.
    pub iterations: u32,
    /// How the solution was obtained: "polished", "tight+polished" or "tight".
    pub route: &'static str,
}

/// A reusable QP subproblem of fixed dimensions.
pub struct QpSubproblem {
    n: usize,
    m_eq: usize,
    m_in: usize,
    dense: bool,
    p_pattern: (Vec<usize>, Vec<usize>),
    a_pattern: (Vec<usize>, Vec<usize>),
    /// Reusable clarabel solvers: [loose, tight].
    solvers: [Option<DefaultSolver<f64>>; 2],
}

impl QpSubproblem {
    pub fn new(n: usize, m_eq: usize, m_in: usize, dense: bool) -> Self {
        let nv = n + 2 * m_eq + m_in;
        // P: upper triangle of B in the d block.
        let mut colptr = vec![0];
        let mut rowval = Vec::new();
        for j in 0..nv {
            if j < n {
                if dense {
                    rowval.extend(0..=j);
                } else {
                    rowval.push(j);
                }
            }
            colptr.push(rowval.len());
        }
        let p_pattern = (colptr, rowval);
        // A: rows [eq (m_eq) | in (m_in) | upper (n) | lower (n) | slack ≥ 0 (2m_eq + m_in)].
        let (r_up, r_lo, r_sl) = (m_eq + m_in, m_eq + m_in + n, m_eq + m_in + 2 * n);
        let mut colptr = vec![0];
        let mut rowval = Vec::new();
        for j in 0..n {
            rowval.extend(0..m_eq + m_in);
            rowval.push(r_up + j);
            rowval.push(r_lo + j);
            colptr.push(rowval.len());
        }
        for k in 0..2 * m_eq {
            rowval.push(k % m_eq.max(1));
            rowval.push(r_sl + k);
            colptr.push(rowval.len());
        }
        for k in 0..m_in {
            rowval.push(m_eq + k);
            rowval.push(r_sl + 2 * m_eq + k);
            colptr.push(rowval.len());
        }
        QpSubproblem {
            n,
            m_eq,
            m_in,
            dense,
            p_pattern,
            a_pattern: (colptr, rowval),
            solvers: [None, None],
        }
    }

    /// Loose settings only need to reveal the active set for [`super::polish`]; tight ones
    /// serve when polishing fails. Near convergence the QP's optimal value is tiny (of the
    /// order of the squared step), so the tight absolute gap tolerance is far below it.
    fn settings(tight: bool) -> DefaultSettings<f64> {
        let (gap_abs, rel) = if tight { (1e-15, 1e-11) } else { (1e-5, 1e-3) };
        DefaultSettingsBuilder::default()
            .verbose(false)
            .presolve_enable(false)
            .tol_gap_abs(gap_abs)
            .tol_gap_rel(rel)
            .tol_feas(rel)
            .tol_ktratio(if tight { 1e-8 } else { 1e-2 })
            .max_step_fraction(if tight { 0.99 } else { 0.999 })
            .max_iter(100)
            // Iterative refinement of the KKT solves buys accuracy the polish supplies
            // anyway; without it a loose solve is about a quarter faster (measured on the
            // thesis problems and at 2000 elements).
            .iterative_refinement_enable(tight)
            .build()
            .expect("valid clarabel settings")
    }

    fn values(&self, data: &QpData) -> (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>) {
        let (n, m_eq, m_in) = (self.n, self.m_eq, self.m_in);
        let mut p = Vec::with_capacity(self.p_pattern.1.len());
        match data.curvature {
            Curvature::Dense(b) => {
                for j in 0..n {
                    for i in 0..=j {
                        p.push(b[(i, j)]);
                    }
                }
            }
            Curvature::Diagonal(d) => p.extend_from_slice(d),
        }
        let mut q = data.gradient.to_vec();
        q.extend(std::iter::repeat_n(data.elastic_penalty, 2 * m_eq + m_in));
        let mut a = Vec::with_capacity(self.a_pattern.1.len());
        for j in 0..n {
            a.extend(data.eq_jacobian.iter().map(|row| row[j]));
            a.extend(data.in_jacobian.iter().map(|row| row[j]));
            a.push(1.0);
            a.push(-1.0);
        }
        for k in 0..2 * m_eq {
            a.push(if k < m_eq { -1.0 } else { 1.0 });
            a.push(-1.0);
        }
        for _ in 0..m_in {
            a.push(-1.0);
            a.push(-1.0);
        }
        let mut b: Vec<f64> = data.eq_values.iter().map(|c| -c).collect();
        b.extend(data.in_values.iter().map(|c| -c));
        b.extend_from_slice(data.step_upper);
        b.extend(data.step_lower.iter().map(|l| -l));
        b.extend(std::iter::repeat_n(0.0, 2 * m_eq + m_in));
        (p, q, a, b)
    }

    fn build(
        &self,
        p: Vec<f64>,
        q: &[f64],
        a: Vec<f64>,
        b: &[f64],
        tight: bool,
    ) -> Result<DefaultSolver<f64>> {
        let nv = self.n + 2 * self.m_eq + self.m_in;
        let rows = self.m_eq + self.m_in + 2 * self.n + 2 * self.m_eq + self.m_in;
        let pm = CscMatrix::new(
            nv,
            nv,
            self.p_pattern.0.clone(),
            self.p_pattern.1.clone(),
            p,
        );
        let am = CscMatrix::new(
            rows,
            nv,
            self.a_pattern.0.clone(),
            self.a_pattern.1.clone(),
            a,
        );
        let mut cones = Vec::new();
        if self.m_eq > 0 {
            cones.push(SupportedConeT::ZeroConeT(self.m_eq));
        }
        cones.push(SupportedConeT::NonnegativeConeT(rows - self.m_eq));
        DefaultSolver::new(&pm, q, &am, b, &cones, Self::settings(tight)).map_err(|e| {
            Error::Numerical {
                routine: "QP subproblem",
                reason: format!("clarabel refused the problem: {e:?}"),
            }
        })
    }

    /// Solve the subproblem for `data`: a loose interior-point solve polished on its active
    /// set, or, if that polish is inconsistent, a tight solve (polished if possible).
    pub fn solve(&mut self, data: &QpData) -> Result<QpSolution> {
        if data.curvature.is_dense() != self.dense {
            return Err(Error::invalid(
                "curvature",
                "does not match the QP's structure",
            ));
        }
        // A consistent polish is a certificate of optimality for the convex QP (primal
        // feasible, stationary on its active set, multipliers of the right sign), whatever
        // the interior-point status that suggested the active set.
        let certified = |p: QpSolution, route| QpSolution {
            status: clarabel::solver::SolverStatus::Solved,
            route,
            ..p
        };
        let loose = self.solve_ipm(data, false)?;
        if let Some(p) = super::polish::polish(data, &loose) {
            return Ok(certified(p, "polished"));
        }
        let mut tight = self.solve_ipm(data, true)?;
        tight.iterations += loose.iterations;
        Ok(match super::polish::polish(data, &tight) {
            Some(p) => certified(p, "tight+polished"),
            None => QpSolution {
                route: "tight",
                ..tight
            },
        })
    }

    fn solve_ipm(&mut self, data: &QpData, tight: bool) -> Result<QpSolution> {
        let slot = usize::from(tight);
        let (p, q, a, b) = self.values(data);
        let reused = match self.solvers[slot].as_mut() {
            Some(solver) => {
                let ok = solver.update_P(&p).is_ok()
                    && solver.update_A(&a).is_ok()
                    && solver.update_q(&q).is_ok()
                    && solver.update_b(&b).is_ok();
                if ok {
                    solver.solve();
                    matches!(
                        solver.solution.status,
                        SolverStatus::Solved | SolverStatus::AlmostSolved
                    )
                } else {
                    false
                }
            }
            None => false,
        };
        if !reused {
            let mut solver = self.build(p, &q, a, &b, tight)?;
            solver.solve();
            self.solvers[slot] = Some(solver);
        }
        let sol = &self.solvers[slot]
            .as_ref()
            .expect("solver just built")
            .solution;
        let (n, m_eq, m_in) = (self.n, self.m_eq, self.m_in);
        let z = &sol.z;
        let x = &sol.x;
        let elastic_violation = x[n..].iter().map(|v| v.max(0.0)).sum();
        Ok(QpSolution {
            step: x[..n].to_vec(),
            eq_multipliers: z[..m_eq].to_vec(),
            in_multipliers: z[m_eq..m_eq + m_in].to_vec(),
            upper_multipliers: z[m_eq + m_in..m_eq + m_in + n].to_vec(),
            lower_multipliers: z[m_eq + m_in + n..m_eq + m_in + 2 * n].to_vec(),
            elastic_violation,
            status: sol.status,
            iterations: sol.iterations,
            route: "interior-point",
        })
    }
}
