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
//! The QP is first solved as it stands (no slacks); the elastic form serves only when that
//! fails, as it does when the linearised constraints are incompatible.
//!
//! Each clarabel problem is built once: the sparsity of P (dense upper triangle or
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
    /// Interior-point iterations, over every solve the route took.
    pub iterations: u32,
    /// How the solution was obtained: "polished" (the plain QP), "elastic+polished",
    /// "tight+polished" or "tight" ("interior-point" before the polish).
    pub route: &'static str,
}

/// The sparsity of one form of the subproblem: with or without the elastic slacks.
struct Layout {
    elastic: bool,
    /// Number of variables (d, then the slacks p, q, w).
    columns: usize,
    /// Number of rows of A.
    rows: usize,
    p_pattern: (Vec<usize>, Vec<usize>),
    a_pattern: (Vec<usize>, Vec<usize>),
}

impl Layout {
    fn new(n: usize, m_eq: usize, m_in: usize, dense: bool, elastic: bool) -> Self {
        let slacks = if elastic { 2 * m_eq + m_in } else { 0 };
        let columns = n + slacks;
        // P: upper triangle of B in the d block.
        let mut colptr = vec![0];
        let mut rowval = Vec::new();
        for j in 0..columns {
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
        // A: rows [eq (m_eq) | in (m_in) | upper (n) | lower (n) | slack ≥ 0 (slacks)].
        let (r_up, r_lo, r_sl) = (m_eq + m_in, m_eq + m_in + n, m_eq + m_in + 2 * n);
        let mut colptr = vec![0];
        let mut rowval = Vec::new();
        for j in 0..n {
            rowval.extend(0..m_eq + m_in);
            rowval.push(r_up + j);
            rowval.push(r_lo + j);
            colptr.push(rowval.len());
        }
        if elastic {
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
        }
        Layout {
            elastic,
            columns,
            rows: r_sl + slacks,
            p_pattern,
            a_pattern: (colptr, rowval),
        }
    }

    /// The values of P, q, A and b in this layout's patterns.
    fn values(&self, data: &QpData) -> (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>) {
        let n = data.gradient.len();
        let (m_eq, m_in) = (data.eq_values.len(), data.in_values.len());
        let slacks = self.columns - n;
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
        q.extend(std::iter::repeat_n(data.elastic_penalty, slacks));
        let mut a = Vec::with_capacity(self.a_pattern.1.len());
        for j in 0..n {
            a.extend(data.eq_jacobian.iter().map(|row| row[j]));
            a.extend(data.in_jacobian.iter().map(|row| row[j]));
            a.push(1.0);
            a.push(-1.0);
        }
        if self.elastic {
            for k in 0..2 * m_eq {
                a.push(if k < m_eq { -1.0 } else { 1.0 });
                a.push(-1.0);
            }
            for _ in 0..m_in {
                a.push(-1.0);
                a.push(-1.0);
            }
        }
        let mut b: Vec<f64> = data.eq_values.iter().map(|c| -c).collect();
        b.extend(data.in_values.iter().map(|c| -c));
        b.extend_from_slice(data.step_upper);
        b.extend(data.step_lower.iter().map(|l| -l));
        b.extend(std::iter::repeat_n(0.0, slacks));
        (p, q, a, b)
    }
}

/// A polished solution as the QP's: a consistent polish is a certificate of optimality for
/// the convex QP (primal feasible, stationary on its active set, multipliers of the right
/// sign), whatever the interior-point status (or warm guess) that suggested the active set.
fn certified(p: QpSolution, route: &'static str, iterations: u32) -> QpSolution {
    QpSolution {
        status: SolverStatus::Solved,
        route,
        iterations,
        ..p
    }
}

/// A reusable QP subproblem of fixed dimensions.
pub struct QpSubproblem {
    n: usize,
    m_eq: usize,
    m_in: usize,
    dense: bool,
    /// [plain, elastic].
    layouts: [Layout; 2],
    /// Reusable clarabel solvers, by layout and then [loose, tight].
    solvers: [[Option<DefaultSolver<f64>>; 2]; 2],
    /// Whether the warm-start predictor is on (see [`QpSubproblem::with_warm_start`]).
    warm_start: bool,
    /// With it, the last solution, whose active set the next subproblem tries first.
    last: Option<QpSolution>,
}

impl QpSubproblem {
    pub fn new(n: usize, m_eq: usize, m_in: usize, dense: bool) -> Self {
        QpSubproblem {
            n,
            m_eq,
            m_in,
            dense,
            layouts: [
                Layout::new(n, m_eq, m_in, dense, false),
                Layout::new(n, m_eq, m_in, dense, true),
            ],
            solvers: [[None, None], [None, None]],
            warm_start: false,
            last: None,
        }
    }

    /// Try the last solution's active set first: the equality-constrained QP on it is
    /// solved directly (the polish) and, where that solution passes the full QP's
    /// optimality check (feasible, stationary, multipliers of the right sign), clarabel is
    /// not called. Off by default: with it clarabel no longer solves every subproblem.
    pub fn with_warm_start(mut self, on: bool) -> Self {
        self.warm_start = on;
        self
    }

    /// The previous solution as an interior-point-like guess for `data`: its bounds and
    /// inequalities that were active marked so (a positive multiplier and the step on the
    /// bound), the rest inactive.
    fn warm_guess(&self, data: &QpData) -> Option<QpSolution> {
        let prev = self.last.as_ref()?;
        let n = data.gradient.len();
        let mut step = vec![0.0; n];
        let mut lower = vec![0.0; n];
        let mut upper = vec![0.0; n];
        for i in 0..n {
            if prev.lower_multipliers[i] > 0.0 {
                step[i] = data.step_lower[i];
                lower[i] = 1.0;
            } else if prev.upper_multipliers[i] > 0.0 {
                step[i] = data.step_upper[i];
                upper[i] = 1.0;
            } else {
                step[i] = prev.step[i].clamp(data.step_lower[i], data.step_upper[i]);
            }
        }
        let in_multipliers = prev
            .in_multipliers
            .iter()
            .map(|&l| if l > 0.0 { f64::INFINITY } else { 0.0 })
            .collect();
        Some(QpSolution {
            step,
            eq_multipliers: prev.eq_multipliers.clone(),
            in_multipliers,
            lower_multipliers: lower,
            upper_multipliers: upper,
            elastic_violation: 0.0,
            status: SolverStatus::Solved,
            iterations: 0,
            route: "warm",
        })
    }

    /// Loose settings only need to reveal the active set for [`super::polish`]; tight ones
    /// serve when polishing fails. The loose gap tolerances (10⁻³ absolute, 10⁻¹ relative)
    /// stop clarabel once the active set shows: over the eleven thesis problems 5.03
    /// interior-point iterations per QP against 5.57 with 10⁻⁵ / 10⁻³ (320 QPs), the same
    /// polished steps. Near convergence the QP's optimal value is tiny (of the
    /// order of the squared step), so the tight absolute gap tolerance is far below it.
    fn settings(tight: bool) -> DefaultSettings<f64> {
        let (gap_abs, gap_rel, feas) = if tight {
            (1e-15, 1e-11, 1e-11)
        } else {
            (1e-3, 1e-1, 1e-3)
        };
        DefaultSettingsBuilder::default()
            .verbose(false)
            .presolve_enable(false)
            .tol_gap_abs(gap_abs)
            .tol_gap_rel(gap_rel)
            .tol_feas(feas)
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

    fn build(
        &self,
        layout: &Layout,
        (p, q, a, b): (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>),
        tight: bool,
    ) -> Result<DefaultSolver<f64>> {
        let (columns, rows) = (layout.columns, layout.rows);
        let pm = CscMatrix::new(
            columns,
            columns,
            layout.p_pattern.0.clone(),
            layout.p_pattern.1.clone(),
            p,
        );
        let am = CscMatrix::new(
            rows,
            columns,
            layout.a_pattern.0.clone(),
            layout.a_pattern.1.clone(),
            a,
        );
        let mut cones = Vec::new();
        if self.m_eq > 0 {
            cones.push(SupportedConeT::ZeroConeT(self.m_eq));
        }
        cones.push(SupportedConeT::NonnegativeConeT(rows - self.m_eq));
        DefaultSolver::new(&pm, &q, &am, &b, &cones, Self::settings(tight)).map_err(|e| {
            Error::Numerical {
                routine: "QP subproblem",
                reason: format!("clarabel refused the problem: {e:?}"),
            }
        })
    }

    /// Solve the subproblem for `data`: a loose interior-point solve of the QP as it
    /// stands, polished on its active set; if that fails (the linearised constraints may
    /// be incompatible), the elastic QP, loose and polished, then tight (polished if
    /// possible).
    ///
    /// The slacks stay out of the first solve because their penalty ρ dominates an
    /// interior-point method's starting point (costs of order ρ against a QP value that
    /// shrinks with the squared step): on the thesis frequency problems the plain QP
    /// takes fewer interior-point iterations for the same polished step, which is the
    /// elastic QP's own solution whenever the multipliers are below ρ.
    pub fn solve(&mut self, data: &QpData) -> Result<QpSolution> {
        if data.curvature.is_dense() != self.dense {
            return Err(Error::invalid(
                "curvature",
                "does not match the QP's structure",
            ));
        }
        if let Some(p) = self
            .warm_guess(data)
            .and_then(|guess| super::polish::polish(data, &guess))
        {
            let p = certified(p, "warm", 0);
            self.last = Some(p.clone());
            return Ok(p);
        }
        let solved = self.solve_cold(data)?;
        if self.warm_start {
            self.last = Some(solved.clone());
        }
        Ok(solved)
    }

    /// [`QpSubproblem::solve`] with clarabel: plain, then elastic, then tight.
    fn solve_cold(&mut self, data: &QpData) -> Result<QpSolution> {
        let plain = self.solve_ipm(data, false, false)?;
        let mut spent = plain.iterations;
        if let Some(p) = super::polish::polish(data, &plain) {
            return Ok(certified(p, "polished", spent));
        }
        // Without constraints the elastic form is the plain one.
        let elastic = self.m_eq + self.m_in > 0;
        if elastic {
            let loose = self.solve_ipm(data, true, false)?;
            spent += loose.iterations;
            if let Some(p) = super::polish::polish(data, &loose) {
                return Ok(certified(p, "elastic+polished", spent));
            }
        }
        let mut tight = self.solve_ipm(data, elastic, true)?;
        tight.iterations += spent;
        let iterations = tight.iterations;
        Ok(match super::polish::polish(data, &tight) {
            Some(p) => certified(p, "tight+polished", iterations),
            None => QpSolution {
                route: "tight",
                ..tight
            },
        })
    }

    /// One interior-point solve in the plain or elastic layout.
    fn solve_ipm(&mut self, data: &QpData, elastic: bool, tight: bool) -> Result<QpSolution> {
        let layout = &self.layouts[usize::from(elastic)];
        let values = layout.values(data);
        let slot = &mut self.solvers[usize::from(elastic)][usize::from(tight)];
        let reused = match slot.as_mut() {
            Some(solver) => {
                let (p, q, a, b) = &values;
                let ok = solver.update_P(p).is_ok()
                    && solver.update_A(a).is_ok()
                    && solver.update_q(q).is_ok()
                    && solver.update_b(b).is_ok();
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
            let mut solver = self.build(layout, values, tight)?;
            solver.solve();
            self.solvers[usize::from(elastic)][usize::from(tight)] = Some(solver);
        }
        let sol = &self.solvers[usize::from(elastic)][usize::from(tight)]
            .as_ref()
            .expect("solver just built")
            .solution;
        let (n, m_eq, m_in) = (self.n, self.m_eq, self.m_in);
        let z = &sol.z;
        let x = &sol.x;
        let solved = matches!(
            sol.status,
            SolverStatus::Solved | SolverStatus::AlmostSolved
        );
        // Without slacks a QP that did not solve is taken as violating its linearised
        // constraints (the polish refuses it and the elastic QP follows).
        let elastic_violation = if elastic {
            x[n..].iter().map(|v| v.max(0.0)).sum()
        } else if solved {
            0.0
        } else {
            f64::INFINITY
        };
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

/// The subproblems of one run, one per structure of P, each built when a model of its
/// structure first comes: a dense run's exact model is diagonal where the Lagrangian is
/// separable ([`Curvature::sparsest`]), and clarabel's KKT system should then be sparse.
pub struct QpSubproblems {
    n: usize,
    m_eq: usize,
    m_in: usize,
    warm_start: bool,
    /// [diagonal, dense].
    slots: [Option<QpSubproblem>; 2],
}

impl QpSubproblems {
    pub fn new(n: usize, m_eq: usize, m_in: usize, warm_start: bool) -> Self {
        QpSubproblems {
            n,
            m_eq,
            m_in,
            warm_start,
            slots: [None, None],
        }
    }

    /// Solve the subproblem for `data` in the structure of its curvature.
    pub fn solve(&mut self, data: &QpData) -> Result<QpSolution> {
        let dense = data.curvature.is_dense();
        let (n, m_eq, m_in, warm) = (self.n, self.m_eq, self.m_in, self.warm_start);
        self.slots[usize::from(dense)]
            .get_or_insert_with(|| QpSubproblem::new(n, m_eq, m_in, dense).with_warm_start(warm))
            .solve(data)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// min ½‖d‖² + gᵀd subject to d₀ + d₁ = c (one equality), d₀ ≤ c₀ (one inequality),
    /// within the box: the data of a two-variable QP.
    fn data<'a>(
        curvature: &'a Curvature,
        gradient: &'a [f64],
        eq: (&'a [f64], &'a [Vec<f64>]),
        ineq: (&'a [f64], &'a [Vec<f64>]),
        bounds: (&'a [f64], &'a [f64]),
    ) -> QpData<'a> {
        QpData {
            curvature,
            gradient,
            eq_values: eq.0,
            eq_jacobian: eq.1,
            in_values: ineq.0,
            in_jacobian: ineq.1,
            step_lower: bounds.0,
            step_upper: bounds.1,
            elastic_penalty: 100.0,
        }
    }

    #[test]
    fn a_warm_start_reuses_the_active_set_and_agrees_with_clarabel() {
        // d₀ + d₁ = 1 and d₀ ≤ 0.1 (active for g = 0 and nearby gradients), then a
        // gradient that frees the inequality: every warm solution equals the cold one.
        let b = Curvature::identity(2, true);
        let (ce, je) = ([-1.0], vec![vec![1.0, 1.0]]);
        let (ci, ji) = ([-0.1], vec![vec![1.0, 0.0]]);
        let (lo, hi) = ([-5.0, -5.0], [5.0, 5.0]);
        let mut warm = QpSubproblem::new(2, 1, 1, true).with_warm_start(true);
        let mut cold = QpSubproblem::new(2, 1, 1, true);
        let mut routes = Vec::new();
        for g in [[0.0, 0.0], [0.05, -0.02], [-0.1, 0.3], [1.0, -2.0]] {
            let qp_data = data(&b, &g, (&ce, &je), (&ci, &ji), (&lo, &hi));
            let (w, c) = (warm.solve(&qp_data).unwrap(), cold.solve(&qp_data).unwrap());
            routes.push(w.route);
            for (a, b) in w.step.iter().zip(&c.step) {
                assert!(
                    (a - b).abs() < 1e-14,
                    "{g:?}: {:?} against {:?}",
                    w.step,
                    c.step
                );
            }
            assert!((w.eq_multipliers[0] - c.eq_multipliers[0]).abs() < 1e-14);
            assert!((w.in_multipliers[0] - c.in_multipliers[0]).abs() < 1e-14);
        }
        // The first needs clarabel; the next two keep the active set; the last frees the
        // inequality, which the polish's active-set correction finds from the warm guess.
        assert_eq!(routes, ["polished", "warm", "warm", "warm"]);
        assert!(cold.last.is_none());
    }

    #[test]
    fn a_compatible_qp_is_solved_without_slacks_to_its_closed_form() {
        for dense in [true, false] {
            let b = Curvature::identity(2, dense);
            let g = [1.0, -2.0];
            // d₀ + d₁ = 1 (c_E = −1) and d₀ ≤ 0.1 (c_I = −0.1): unconstrained by the
            // inequality the equality-constrained minimiser is d = (−1, 2); the
            // inequality is inactive there.
            let (ce, je) = ([-1.0], vec![vec![1.0, 1.0]]);
            let (ci, ji) = ([-0.1], vec![vec![1.0, 0.0]]);
            let (lo, hi) = ([-5.0, -5.0], [5.0, 5.0]);
            let qp_data = data(&b, &g, (&ce, &je), (&ci, &ji), (&lo, &hi));
            let mut qp = QpSubproblem::new(2, 1, 1, dense);
            let sol = qp.solve(&qp_data).unwrap();
            assert_eq!(sol.route, "polished");
            assert_eq!(sol.elastic_violation, 0.0);
            assert!((sol.step[0] + 1.0).abs() < 1e-14, "{:?}", sol.step);
            assert!((sol.step[1] - 2.0).abs() < 1e-14, "{:?}", sol.step);
            // Stationarity: d + g + λ (1, 1) = 0 gives λ = 0.
            assert!(sol.eq_multipliers[0].abs() < 1e-14);
            // The same solver reused with other values: with g = 0 the minimiser on the
            // equality, (½, ½), breaks d₀ ≤ 0.1, so d = (0.1, 0.9) with the inequality
            // active: d + λ(1, 1) + ν(1, 0) = 0 gives λ = −0.9, ν = 0.8.
            let g2 = [0.0, 0.0];
            let sol = qp
                .solve(&data(&b, &g2, (&ce, &je), (&ci, &ji), (&lo, &hi)))
                .unwrap();
            assert_eq!(sol.route, "polished");
            assert!((sol.step[0] - 0.1).abs() < 1e-14, "{:?}", sol.step);
            assert!((sol.step[1] - 0.9).abs() < 1e-14, "{:?}", sol.step);
            assert!((sol.eq_multipliers[0] + 0.9).abs() < 1e-14);
            assert!((sol.in_multipliers[0] - 0.8).abs() < 1e-14);
        }
    }

    #[test]
    fn a_variable_the_qp_leaves_undetermined_does_not_stop_the_polish() {
        // (d₀, t): curvature 1 on d₀ only, cost −d₀, and t only in the inactive row
        // t ≤ 5: every t ≤ 5 in the box is optimal, d₀ = 1.
        let mut b = nalgebra::DMatrix::zeros(2, 2);
        b[(0, 0)] = 1.0;
        let b = Curvature::Dense(b);
        let g = [-1.0, 0.0];
        let (ce, je) = ([-1.0], vec![vec![1.0, 0.0]]);
        let (ci, ji) = ([-5.0], vec![vec![0.0, 1.0]]);
        let (lo, hi) = ([-10.0, -10.0], [10.0, 10.0]);
        // d₀ = 1 is also the equality d₀ − 1 = 0 (c_E = −1): the polish must solve
        // for d₀ and λ with t out of the system.
        let mut qp = QpSubproblem::new(2, 1, 1, true);
        let sol = qp
            .solve(&data(&b, &g, (&ce, &je), (&ci, &ji), (&lo, &hi)))
            .unwrap();
        assert_eq!(sol.route, "polished");
        assert!((sol.step[0] - 1.0).abs() < 1e-14, "{:?}", sol.step);
        assert!(
            sol.step[1] <= 5.0 + 1e-9 && sol.step[1] >= -10.0,
            "{:?}",
            sol.step
        );
        // Stationarity in d₀: d₀ − 1 + λ = 0.
        assert!(sol.eq_multipliers[0].abs() < 1e-14);
    }

    #[test]
    fn a_row_on_fixed_variables_only_is_left_out_of_the_polish() {
        // Both d₀ and d₁ pushed to their upper bounds 1, where d₀ + d₁ ≤ 2 is active as
        // well (a degenerate corner: the row's multiplier and the bounds' are not
        // unique); d₂ is free with d₂ = ½. The polish gives the row a zero multiplier and
        // the bounds the rest: 1 − 10 + z_u = 0, z_u = 9.
        let b = Curvature::identity(3, true);
        let g = [-10.0, -10.0, -0.5];
        let (ce, je): ([f64; 0], Vec<Vec<f64>>) = ([], vec![]);
        let (ci, ji) = ([-2.0], vec![vec![1.0, 1.0, 0.0]]);
        let (lo, hi) = ([-1.0, -1.0, -1.0], [1.0, 1.0, 1.0]);
        let qp_data = data(&b, &g, (&ce, &je), (&ci, &ji), (&lo, &hi));
        // An interior-point answer that splits the multiplier between the row and the
        // bounds, so that the polish sees the row as active.
        let interior = QpSolution {
            step: vec![1.0, 1.0, 0.5],
            eq_multipliers: vec![],
            in_multipliers: vec![5.0],
            lower_multipliers: vec![0.0; 3],
            upper_multipliers: vec![4.0, 4.0, 0.0],
            elastic_violation: 0.0,
            status: SolverStatus::Solved,
            iterations: 5,
            route: "interior-point",
        };
        let sol = super::super::polish::polish(&qp_data, &interior).expect("polished");
        for (d, want) in sol.step.iter().zip([1.0, 1.0, 0.5]) {
            assert!((d - want).abs() < 1e-14, "{:?}", sol.step);
        }
        assert_eq!(sol.in_multipliers[0], 0.0);
        for z in &sol.upper_multipliers[..2] {
            assert!((z - 9.0).abs() < 1e-12, "{:?}", sol.upper_multipliers);
        }
    }

    #[test]
    fn incompatible_linearised_constraints_go_to_the_elastic_qp() {
        // d₀ + d₁ = 10 cannot be met inside |d| ≤ 1: the elastic QP takes the step that
        // violates it least (d = (1, 1)) and reports the violation 10 − 2 = 8.
        let b = Curvature::identity(2, true);
        let g = [0.0, 0.0];
        let (ce, je) = ([-10.0], vec![vec![1.0, 1.0]]);
        let (ci, ji): ([f64; 0], Vec<Vec<f64>>) = ([], vec![]);
        let (lo, hi) = ([-1.0, -1.0], [1.0, 1.0]);
        let mut qp = QpSubproblem::new(2, 1, 0, true);
        let sol = qp
            .solve(&data(&b, &g, (&ce, &je), (&ci, &ji), (&lo, &hi)))
            .unwrap();
        assert_ne!(sol.route, "polished");
        assert!((sol.elastic_violation - 8.0).abs() < 1e-6, "{sol:?}");
        for d in &sol.step {
            assert!((d - 1.0).abs() < 1e-6, "{:?}", sol.step);
        }
    }
}
