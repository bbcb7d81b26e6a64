//! IPOPT (a primal-dual interior-point method with a filter line search) through the
//! `ipopt` crate, as an [`Optimizer`]; built with the `ipopt` cargo feature, which links
//! the system's IPOPT library.
//!
//! The problems here give first derivatives only, so IPOPT runs with its limited-memory
//! quasi-Newton Hessian. Equalities and inequalities are passed as they are (constraint
//! bounds [0, 0] and (−∞, 0]), the Jacobian as a dense block. As with the other adapters,
//! one evaluation of the problem serves the objective and the constraints at a point, and
//! every point whose gradients are asked for is accepted (IPOPT asks for gradients at the
//! iterates it accepts). IPOPT's own multipliers are not passed on: `bench` measures the
//! KKT error of every solver the same way, from the final point.

use super::{finish, start, Evaluations};
use crate::error::{Error, Result};
use crate::optim::{ConstraintKind, Iteration, NlpProblem, OptimisationResult, Optimizer, Status};
use ipopt::{BasicProblem, ConstrainedProblem, Index, IntermediateCallbackData, Number};
use ipopt::{Ipopt, SolveStatus};
use std::cell::RefCell;
use std::sync::Mutex;
use std::time::Instant;

/// One IPOPT run at a time in the process: the sequential MUMPS that Debian's IPOPT solves
/// its linear systems with keeps global state (two runs on two threads abort in its Fortran
/// runtime), so runs from parallel callers, tests included, queue here.
static ONE_RUN_AT_A_TIME: Mutex<()> = Mutex::new(());

/// IPOPT's bound for "no bound" (its `nlp_lower_bound_inf` default is −1e19).
const NO_BOUND: f64 = 1e20;

/// IPOPT with its stopping rules.
#[derive(Clone, Copy, Debug)]
pub struct IpoptSolver {
    /// IPOPT's `tol`: the scaled NLP error at which it stops.
    pub tolerance: f64,
    /// IPOPT's `constr_viol_tol`: the largest unscaled constraint violation it accepts.
    pub constraint_tolerance: f64,
    /// IPOPT's `acceptable_tol` and `acceptable_constr_viol_tol`: where it stops after
    /// `acceptable_iter` (15) iterations without reaching `tol` (its defaults, 1e-6 and
    /// 1e-2, would call a point 1 % infeasible solved).
    pub acceptable_tolerance: f64,
    /// IPOPT's `bound_relax_factor`: how far, relatively, it lets the variables cross their
    /// bounds (its default 1e-8 leaves the bounds violated by that much at the end).
    pub bound_relax_factor: f64,
    pub max_iterations: i32,
    /// IPOPT's `max_cpu_time`, s.
    pub max_time_s: f64,
}

impl Default for IpoptSolver {
    fn default() -> Self {
        IpoptSolver {
            tolerance: 1e-9,
            constraint_tolerance: 1e-9,
            acceptable_tolerance: 1e-6,
            bound_relax_factor: 0.0,
            max_iterations: 3000,
            max_time_s: 10.0,
        }
    }
}

/// The problem as IPOPT's callbacks see it: a shared evaluation cache, since IPOPT's
/// callbacks take `&self` and evaluating the problem needs it mutably.
struct IpoptNlp<'c, 'p> {
    cache: &'c RefCell<Evaluations<'p>>,
    kinds: &'c [ConstraintKind],
    bounds: &'c [(f64, f64)],
    x0: &'c [f64],
    /// Iterations counted by the intermediate callback.
    iterations: usize,
}

impl BasicProblem for IpoptNlp<'_, '_> {
    fn num_variables(&self) -> usize {
        self.x0.len()
    }

    fn bounds(&self, x_l: &mut [Number], x_u: &mut [Number]) -> bool {
        for ((l, u), (lo, hi)) in x_l.iter_mut().zip(x_u.iter_mut()).zip(self.bounds) {
            *l = lo.max(-NO_BOUND);
            *u = hi.min(NO_BOUND);
        }
        true
    }

    fn initial_point(&self, x: &mut [Number]) -> bool {
        x.copy_from_slice(self.x0);
        true
    }

    fn objective(&self, x: &[Number], _new_x: bool, obj: &mut Number) -> bool {
        *obj = self.cache.borrow_mut().objective_callback(x, None);
        obj.is_finite()
    }

    fn objective_grad(&self, x: &[Number], _new_x: bool, grad_f: &mut [Number]) -> bool {
        let f = self.cache.borrow_mut().objective_callback(x, Some(grad_f));
        f.is_finite() && grad_f.iter().all(|g| g.is_finite())
    }
}

impl ConstrainedProblem for IpoptNlp<'_, '_> {
    fn num_constraints(&self) -> usize {
        self.kinds.len()
    }

    fn num_constraint_jacobian_non_zeros(&self) -> usize {
        self.kinds.len() * self.x0.len()
    }

    fn constraint(&self, x: &[Number], _new_x: bool, g: &mut [Number]) -> bool {
        let mut cache = self.cache.borrow_mut();
        for (i, gi) in g.iter_mut().enumerate() {
            *gi = cache.constraint_callback(x, None, i, 1.0);
        }
        g.iter().all(|v| v.is_finite())
    }

    fn constraint_bounds(&self, g_l: &mut [Number], g_u: &mut [Number]) -> bool {
        for ((l, u), kind) in g_l.iter_mut().zip(g_u.iter_mut()).zip(self.kinds) {
            *l = match kind {
                ConstraintKind::Equality => 0.0,
                ConstraintKind::Inequality => -NO_BOUND,
            };
            *u = 0.0;
        }
        true
    }

    /// The dense Jacobian, row by row.
    fn constraint_jacobian_indices(&self, rows: &mut [Index], cols: &mut [Index]) -> bool {
        let n = self.x0.len();
        for (k, (r, c)) in rows.iter_mut().zip(cols.iter_mut()).enumerate() {
            *r = (k / n) as Index;
            *c = (k % n) as Index;
        }
        true
    }

    fn constraint_jacobian_values(&self, x: &[Number], _new_x: bool, vals: &mut [Number]) -> bool {
        let n = self.x0.len();
        let mut cache = self.cache.borrow_mut();
        for (i, row) in vals.chunks_mut(n).enumerate() {
            let v = cache.constraint_callback(x, Some(row), i, 1.0);
            if !v.is_finite() {
                return false;
            }
        }
        vals.iter().all(|v| v.is_finite())
    }

    // No second derivatives: IPOPT runs with `hessian_approximation = limited-memory`.
    fn num_hessian_non_zeros(&self) -> usize {
        0
    }

    fn hessian_indices(&self, _rows: &mut [Index], _cols: &mut [Index]) -> bool {
        false
    }

    fn hessian_values(
        &self,
        _x: &[Number],
        _new_x: bool,
        _obj_factor: Number,
        _lambda: &[Number],
        _vals: &mut [Number],
    ) -> bool {
        false
    }
}

fn count_iteration(nlp: &mut IpoptNlp, data: IntermediateCallbackData) -> bool {
    nlp.iterations = data.iter_count.max(0) as usize;
    true
}

impl IpoptSolver {
    fn options(&self, solver: &mut Ipopt<IpoptNlp>) -> Result<()> {
        let refused = |name: &str| Error::Numerical {
            routine: "ipopt",
            reason: format!("IPOPT refused its option '{name}'"),
        };
        let strings = [
            ("hessian_approximation", "limited-memory"),
            // The banner and the iteration log would go to standard output.
            ("sb", "yes"),
        ];
        for (name, value) in strings {
            solver
                .set_option(name, value)
                .ok_or_else(|| refused(name))?;
        }
        solver
            .set_option("print_level", 0)
            .ok_or_else(|| refused("print_level"))?;
        solver
            .set_option("max_iter", self.max_iterations)
            .ok_or_else(|| refused("max_iter"))?;
        let numbers = [
            ("tol", self.tolerance),
            ("constr_viol_tol", self.constraint_tolerance),
            ("acceptable_tol", self.acceptable_tolerance),
            ("acceptable_constr_viol_tol", self.acceptable_tolerance),
            ("bound_relax_factor", self.bound_relax_factor),
            ("max_cpu_time", self.max_time_s),
        ];
        for (name, value) in numbers {
            solver
                .set_option(name, value)
                .ok_or_else(|| refused(name))?;
        }
        Ok(())
    }
}

/// linkopt's status for IPOPT's.
fn status_of(status: SolveStatus) -> Status {
    match status {
        SolveStatus::SolveSucceeded | SolveStatus::SolvedToAcceptableLevel => Status::Converged,
        SolveStatus::MaximumIterationsExceeded | SolveStatus::MaximumCpuTimeExceeded => {
            Status::MaxIterations
        }
        SolveStatus::InfeasibleProblemDetected => Status::Infeasible,
        SolveStatus::SearchDirectionBecomesTooSmall | SolveStatus::RestorationFailed => {
            Status::LineSearchFailed
        }
        _ => Status::EvaluationFailed,
    }
}

impl Optimizer for IpoptSolver {
    fn name(&self) -> &str {
        "ipopt"
    }

    fn minimise(
        &self,
        problem: &mut dyn NlpProblem,
        x0: &[f64],
        observe: &mut dyn FnMut(&Iteration),
    ) -> Result<OptimisationResult> {
        // A run that panicked while holding the lock leaves no IPOPT state behind (the
        // solver is dropped on unwinding), so a poisoned lock is taken as it is.
        let _only_run = ONE_RUN_AT_A_TIME
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner());
        let started = Instant::now();
        let (kinds, bounds, x0) = start(&*problem, x0)?;
        let cache = RefCell::new(Evaluations::new(problem));
        let nlp = IpoptNlp {
            cache: &cache,
            kinds: &kinds,
            bounds: &bounds,
            x0: &x0,
            iterations: 0,
        };
        let mut solver = Ipopt::new(nlp).map_err(|e| Error::Numerical {
            routine: "ipopt",
            reason: format!("IPOPT could not set the problem up: {e:?}"),
        })?;
        self.options(&mut solver)?;
        solver.set_intermediate_callback(Some(count_iteration));
        let (status, x, iterations) = {
            let result = solver.solve();
            (
                status_of(result.status),
                result.solver_data.solution.primal_variables.to_vec(),
                result.solver_data.problem.iterations,
            )
        };
        drop(solver);
        let mut cache = cache.into_inner();
        let status = cache.checked(status);
        cache.effort.iterations = iterations;
        finish(
            cache,
            self.name(),
            "ipopt",
            status,
            x,
            &kinds,
            started,
            |e| e.iterations,
            observe,
        )
    }
}
