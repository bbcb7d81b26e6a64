//! The SQP solver on small problems with known solutions, with both curvature models.

use linkopt::optim::*;
use linkopt::{Error, Result};

/// A problem given by closures.
struct Closure<F, G> {
    n: usize,
    lower: Vec<f64>,
    upper: Vec<f64>,
    kinds: Vec<ConstraintKind>,
    values: F,
    gradients: G,
}

impl<F, G> NlpProblem for Closure<F, G>
where
    F: FnMut(&[f64]) -> Result<Values>,
    G: FnMut(&[f64]) -> Result<Gradients>,
{
    fn dimension(&self) -> usize {
        self.n
    }
    fn bounds(&self) -> (Vec<f64>, Vec<f64>) {
        (self.lower.clone(), self.upper.clone())
    }
    fn constraint_kinds(&self) -> Vec<ConstraintKind> {
        self.kinds.clone()
    }
    fn values(&mut self, x: &[f64]) -> Result<Values> {
        (self.values)(x)
    }
    fn gradients(&mut self, x: &[f64]) -> Result<Gradients> {
        (self.gradients)(x)
    }
}

/// Both curvature models, each with both ways of backtracking.
fn both_models() -> [SqpSettings; 4] {
    let with = |hessian, backtracking| SqpSettings {
        hessian,
        backtracking,
        ..SqpSettings::default()
    };
    [
        with(HessianKind::DenseBfgs, Backtracking::Halving),
        with(HessianKind::DenseBfgs, Backtracking::Interpolating),
        with(HessianKind::Diagonal, Backtracking::Halving),
        with(HessianKind::Diagonal, Backtracking::Interpolating),
    ]
}

/// Hock-Schittkowski problem 71: min x1 x4 (x1 + x2 + x3) + x3 subject to
/// x1 x2 x3 x4 ≥ 25, Σ xi² = 40, 1 ≤ xi ≤ 5; f* = 17.0140173, x* = (1, 4.743, 3.82115, 1.37941).
#[test]
fn hock_schittkowski_71() {
    for settings in both_models() {
        let mut p = Closure {
            n: 4,
            lower: vec![1.0; 4],
            upper: vec![5.0; 4],
            kinds: vec![ConstraintKind::Inequality, ConstraintKind::Equality],
            values: |x: &[f64]| {
                Ok(Values {
                    objective: x[0] * x[3] * (x[0] + x[1] + x[2]) + x[2],
                    constraints: vec![
                        25.0 - x[0] * x[1] * x[2] * x[3],
                        x.iter().map(|v| v * v).sum::<f64>() - 40.0,
                    ],
                })
            },
            gradients: |x: &[f64]| {
                Ok(Gradients {
                    objective: vec![
                        x[3] * (2.0 * x[0] + x[1] + x[2]),
                        x[0] * x[3],
                        x[0] * x[3] + 1.0,
                        x[0] * (x[0] + x[1] + x[2]),
                    ],
                    jacobian: vec![
                        vec![
                            -x[1] * x[2] * x[3],
                            -x[0] * x[2] * x[3],
                            -x[0] * x[1] * x[3],
                            -x[0] * x[1] * x[2],
                        ],
                        x.iter().map(|v| 2.0 * v).collect(),
                    ],
                })
            },
        };
        let r = Sqp::new(settings)
            .minimise(&mut p, &[1.0, 5.0, 5.0, 1.0], &mut |_| {})
            .unwrap();
        assert_eq!(
            r.status,
            Status::Converged,
            "{:?}: {:?}",
            settings.hessian,
            r.kkt
        );
        assert!((r.objective - 17.014_017_3).abs() < 1e-6, "{}", r.objective);
        for (a, b) in r.x.iter().zip([1.0, 4.742_999_6, 3.821_149_9, 1.379_408_3]) {
            assert!((a - b).abs() < 1e-5, "{:?}", r.x);
        }
        assert!(r.max_violation <= 1e-9);
        // Multipliers: the inequality is active (λ > 0), and KKT holds with them.
        assert!(r.multipliers[0] > 0.0);
    }
}

/// A convex quadratic with a linear equality: the exact solution from the KKT system.
#[test]
fn quadratic_with_linear_equality() {
    let n = 6;
    let diag: Vec<f64> = (0..n).map(|i| 1.0 + i as f64).collect();
    for settings in both_models() {
        let d = diag.clone();
        let d2 = diag.clone();
        let mut p = Closure {
            n,
            lower: vec![-10.0; n],
            upper: vec![10.0; n],
            kinds: vec![ConstraintKind::Equality],
            values: move |x: &[f64]| {
                Ok(Values {
                    objective: x.iter().zip(&d).map(|(v, a)| 0.5 * a * v * v - v).sum(),
                    constraints: vec![x.iter().sum::<f64>() - 1.0],
                })
            },
            gradients: move |x: &[f64]| {
                Ok(Gradients {
                    objective: x.iter().zip(&d2).map(|(v, a)| a * v - 1.0).collect(),
                    jacobian: vec![vec![1.0; n]],
                })
            },
        };
        let r = Sqp::new(settings)
            .minimise(&mut p, &[0.0; 6], &mut |_| {})
            .unwrap();
        assert_eq!(r.status, Status::Converged);
        // x_i = (1 − λ)/a_i with Σ x_i = 1.
        let s: f64 = diag.iter().map(|a| 1.0 / a).sum();
        let lambda = 1.0 - 1.0 / s;
        for (x, a) in r.x.iter().zip(&diag) {
            assert!((x - (1.0 - lambda) / a).abs() < 1e-7, "{:?}", r.x);
        }
        assert!(
            (r.multipliers[0] - lambda).abs() < 1e-6,
            "{}",
            r.multipliers[0]
        );
    }
}

/// Only bounds active, an inactive inequality: the bound multipliers carry the KKT.
#[test]
fn active_bounds_and_an_inactive_constraint() {
    for settings in both_models() {
        let mut p = Closure {
            n: 3,
            lower: vec![0.0; 3],
            upper: vec![1.0; 3],
            kinds: vec![ConstraintKind::Inequality],
            values: |x: &[f64]| {
                Ok(Values {
                    objective: x.iter().map(|v| (v - 2.0) * (v - 2.0)).sum(),
                    constraints: vec![x.iter().sum::<f64>() - 100.0],
                })
            },
            gradients: |x: &[f64]| {
                Ok(Gradients {
                    objective: x.iter().map(|v| 2.0 * (v - 2.0)).collect(),
                    jacobian: vec![vec![1.0; 3]],
                })
            },
        };
        let r = Sqp::new(settings)
            .minimise(&mut p, &[0.5; 3], &mut |_| {})
            .unwrap();
        assert_eq!(r.status, Status::Converged);
        for x in &r.x {
            assert!((x - 1.0).abs() < 1e-9);
        }
        assert_eq!(r.multipliers[0], 0.0);
        // z_u = −∂f/∂x = 2 at x = 1 (in the problem's own units).
        for z in &r.bound_multipliers_upper {
            assert!((z - 2.0).abs() < 1e-6, "{z}");
        }
    }
}

/// Contradictory constraints end with a status, not a panic or an error.
#[test]
fn incompatible_constraints_are_reported_as_infeasible() {
    let mut p = Closure {
        n: 1,
        lower: vec![-10.0],
        upper: vec![10.0],
        kinds: vec![ConstraintKind::Inequality, ConstraintKind::Inequality],
        values: |x: &[f64]| {
            Ok(Values {
                objective: x[0] * x[0],
                constraints: vec![2.0 - x[0], x[0] - 1.0],
            })
        },
        gradients: |_: &[f64]| {
            Ok(Gradients {
                objective: vec![0.0],
                jacobian: vec![vec![-1.0], vec![1.0]],
            })
        },
    };
    let r = Sqp::default()
        .minimise(&mut p, &[0.0], &mut |_| {})
        .unwrap();
    assert_eq!(r.status, Status::Infeasible, "{:?}", r.status);
    assert!(r.max_violation > 0.1);
}

/// A failing evaluation on part of the domain is an unacceptable trial point, not an abort.
#[test]
fn failed_evaluations_make_the_line_search_back_off() {
    let mut p = Closure {
        n: 1,
        lower: vec![-10.0],
        upper: vec![10.0],
        kinds: vec![],
        values: |x: &[f64]| {
            if x[0] > 1.5 {
                return Err(Error::invalid("x", "outside the model's domain"));
            }
            Ok(Values {
                objective: (x[0] - 1.0).powi(2),
                constraints: vec![],
            })
        },
        gradients: |x: &[f64]| {
            Ok(Gradients {
                objective: vec![2.0 * (x[0] - 1.0)],
                jacobian: vec![],
            })
        },
    };
    let r = Sqp::default()
        .minimise(&mut p, &[-8.0], &mut |_| {})
        .unwrap();
    assert_eq!(r.status, Status::Converged);
    assert!((r.x[0] - 1.0).abs() < 1e-7);
}

#[test]
fn settings_are_validated() {
    let bad = SqpSettings {
        tolerance: -1.0,
        ..SqpSettings::default()
    };
    let e = bad.validate().unwrap_err();
    assert!(e.to_string().contains("optimise.solver.tolerance"));
    let bad = SqpSettings {
        armijo: 0.7,
        ..SqpSettings::default()
    };
    assert!(bad.validate().is_err());
}

/// A problem that records the points it is asked to accept and to differentiate.
struct Recording<P> {
    inner: P,
    accepted: Vec<Vec<f64>>,
    differentiated: Vec<Vec<f64>>,
}

impl<P: NlpProblem> NlpProblem for Recording<P> {
    fn dimension(&self) -> usize {
        self.inner.dimension()
    }
    fn bounds(&self) -> (Vec<f64>, Vec<f64>) {
        self.inner.bounds()
    }
    fn constraint_kinds(&self) -> Vec<ConstraintKind> {
        self.inner.constraint_kinds()
    }
    fn values(&mut self, x: &[f64]) -> Result<Values> {
        self.inner.values(x)
    }
    fn gradients(&mut self, x: &[f64]) -> Result<Gradients> {
        self.differentiated.push(x.to_vec());
        self.inner.gradients(x)
    }
    fn accept(&mut self, x: &[f64]) -> Result<()> {
        self.accepted.push(x.to_vec());
        Ok(())
    }
}

#[test]
fn every_iterate_is_accepted_before_its_gradients_are_asked_for() {
    // min (x0 − 1)² + (x1 − 2)² subject to x0 + x1 ≤ 2: x* = (0.5, 1.5).
    let inner = Closure {
        n: 2,
        lower: vec![-10.0; 2],
        upper: vec![10.0; 2],
        kinds: vec![ConstraintKind::Inequality],
        values: |x: &[f64]| {
            Ok(Values {
                objective: (x[0] - 1.0).powi(2) + (x[1] - 2.0).powi(2),
                constraints: vec![x[0] + x[1] - 2.0],
            })
        },
        gradients: |x: &[f64]| {
            Ok(Gradients {
                objective: vec![2.0 * (x[0] - 1.0), 2.0 * (x[1] - 2.0)],
                jacobian: vec![vec![1.0, 1.0]],
            })
        },
    };
    let mut p = Recording {
        inner,
        accepted: vec![],
        differentiated: vec![],
    };
    let mut observed = 0;
    let r = Sqp::default()
        .minimise(&mut p, &[3.0, -4.0], &mut |_| observed += 1)
        .unwrap();
    assert_eq!(r.status, Status::Converged);
    assert!((r.x[0] - 0.5).abs() < 1e-7 && (r.x[1] - 1.5).abs() < 1e-7);
    // The start and every accepted iterate, each once, and gradients only there.
    assert_eq!(p.accepted.len(), r.effort.iterations + 1);
    assert_eq!(p.accepted, p.differentiated);
    assert_eq!(p.accepted.last().unwrap(), &r.x);
    assert_eq!(observed, r.history.len());
}

#[test]
fn the_warm_started_qp_takes_the_same_path_on_the_thesis_problems() {
    // The warm start only skips clarabel where the last active set passes the full QP's
    // optimality check, so the steps are the QPs' own: the same iterates, to rounding.
    use linkopt::optim::{Optimizer, Sqp, SqpSettings};
    for file in [
        "problems/thesis-prob1-min-tip-deflection.toml",
        "problems/thesis-prob2-max-beam-f1.toml",
        "problems/thesis-3.7.5-max-bandwidth.toml",
    ] {
        let problem = linkopt::spec::Problem::from_path(std::path::Path::new(file)).unwrap();
        let settings = problem.sqp_settings();
        let run = |warm| {
            let sqp = Sqp::new(SqpSettings {
                qp_warm_start: warm,
                ..settings
            });
            let optimizer: &dyn Optimizer = &sqp;
            linkopt::app::bench::solve_with(&problem, optimizer).unwrap()
        };
        let (cold, warm) = (run(false), run(true));
        assert_eq!(cold.effort.iterations, warm.effort.iterations, "{file}");
        for (a, b) in cold.x.iter().zip(&warm.x) {
            assert!(
                (a - b).abs() <= 1e-12 * b.abs().max(1.0),
                "{file}: {a} against {b}"
            );
        }
        let warm_steps = warm
            .history
            .iter()
            .filter(|it| it.qp_status.contains("warm"))
            .count();
        // The QPs after the first are warm but where the active set changes (once on
        // Prob-II's path: 7 of its 9 QPs warm); the last row may be a point certified
        // with the last QP's multipliers, without a QP.
        let qps = warm
            .history
            .iter()
            .filter(|it| it.qp_status != linkopt::optim::sqp::LAST_QP_MULTIPLIERS)
            .count();
        assert!(warm_steps + 2 >= qps, "{file}: {warm_steps} of {qps}");
    }
}
