//! The SQP's exact model on a separable program with a closed-form optimum: the tip
//! deflection of a statically determinate link, Σ k_e / v_e² in area ratios v, at a fixed
//! mass Σ v_e = n. Its Hessian is diagonal, so the model is its own diagonal (no dense
//! QP); its optimum is v_e ∝ k_e^{1/3}.

use linkopt::optim::*;
use linkopt::Result;

/// min Σ k_e v_e⁻² subject to Σ v_e − n = 0, 0.01 ≤ v ≤ 10, with its exact Hessian.
struct Deflection {
    k: Vec<f64>,
}

impl Deflection {
    /// Weights that fall towards the tip like the moment's square (as in a cantilever
    /// under a tip force), spread over two decades.
    fn cantilever(n: usize) -> Self {
        Deflection {
            k: (0..n)
                .map(|e| {
                    let s = 1.0 - (e as f64 + 0.5) / n as f64;
                    s * s + 0.01
                })
                .collect(),
        }
    }

    /// v_e = n k_e^{1/3} / Σ k^{1/3}: stationarity −2 k_e v_e⁻³ + λ = 0 with the mass.
    fn optimum(&self) -> Vec<f64> {
        let n = self.k.len() as f64;
        let sum: f64 = self.k.iter().map(|k| k.cbrt()).sum();
        self.k.iter().map(|k| n * k.cbrt() / sum).collect()
    }
}

impl NlpProblem for Deflection {
    fn dimension(&self) -> usize {
        self.k.len()
    }
    fn bounds(&self) -> (Vec<f64>, Vec<f64>) {
        (vec![0.01; self.k.len()], vec![10.0; self.k.len()])
    }
    fn constraint_kinds(&self) -> Vec<ConstraintKind> {
        vec![ConstraintKind::Equality]
    }
    fn values(&mut self, v: &[f64]) -> Result<Values> {
        Ok(Values {
            objective: self.k.iter().zip(v).map(|(k, v)| k / (v * v)).sum(),
            constraints: vec![v.iter().sum::<f64>() - v.len() as f64],
        })
    }
    fn gradients(&mut self, v: &[f64]) -> Result<Gradients> {
        Ok(Gradients {
            objective: self
                .k
                .iter()
                .zip(v)
                .map(|(k, v)| -2.0 * k / v.powi(3))
                .collect(),
            jacobian: vec![vec![1.0; v.len()]],
        })
    }
    fn sqrt_variables(&self) -> Vec<bool> {
        vec![true; self.k.len()]
    }
    fn lagrangian_hessian(
        &mut self,
        v: &[f64],
        objective_weight: f64,
        _multipliers: &[f64],
    ) -> Result<Option<nalgebra::DMatrix<f64>>> {
        let n = v.len();
        let mut h = nalgebra::DMatrix::zeros(n, n);
        for e in 0..n {
            h[(e, e)] = objective_weight * 6.0 * self.k[e] / v[e].powi(4);
        }
        Ok(Some(h))
    }
}

fn run(n: usize, reciprocal: bool) -> OptimisationResult {
    let settings = SqpSettings {
        reciprocal_curvature: reciprocal,
        ..SqpSettings::default()
    };
    let mut p = Deflection::cantilever(n);
    Sqp::new(settings)
        .minimise(&mut p, &vec![1.0; n], &mut |_| {})
        .unwrap()
}

#[test]
fn the_separable_optimum_is_found_with_and_without_the_reciprocal_model() {
    for n in [5, 20, 60] {
        let want = Deflection::cantilever(n).optimum();
        let mut iterations = Vec::new();
        for reciprocal in [false, true] {
            let r = run(n, reciprocal);
            assert_eq!(r.status, Status::Converged, "n = {n}, {reciprocal}");
            assert!(r.kkt.error() <= 1e-8, "{:?}", r.kkt);
            // A KKT error of 1e-8 leaves sizes within a few 1e-9 of the optimum.
            for (x, w) in r.x.iter().zip(&want) {
                assert!((x - w).abs() <= 1e-7 * w, "n = {n}: {x} against {w}");
            }
            // Every iteration solved one QP; the last point was certified with the
            // previous QP's multipliers, without a QP of its own. The objective is convex,
            // so even the first QP, before any multipliers, had the exact model.
            let last = r.history.last().unwrap();
            assert_eq!(last.qp_status, linkopt::optim::sqp::LAST_QP_MULTIPLIERS);
            assert_eq!(r.effort.qp_solves, r.effort.iterations);
            assert_eq!(r.effort.hessian_evaluations, r.effort.qp_solves);
            iterations.push(r.effort.iterations);
        }
        // Newton in v shrinks the tip's sizes (to 0.35 of the start) past zero and
        // grows the root's by a third per iteration; in reciprocal variables the
        // deflection is a quadratic. Measured: n = 5: 5 → 4, n = 20: 7 → 5, n = 60: 7 → 5
        // (with BFGS's identity as the first model instead of the objective's Hessian,
        // 6 → 4, 7 → 4 and 7 → 4: here the exact first step costs the reciprocal model an
        // iteration, where on the shipped tip-deflection problems it saves one).
        assert!(
            iterations[1] < iterations[0],
            "n = {n}: {iterations:?} iterations without and with the reciprocal model"
        );
    }
}

#[test]
fn the_reciprocal_model_is_the_hessian_at_the_optimum() {
    // Started at the optimum, the first QP's step is zero whatever the model: with B = H
    // there and the exact multipliers the first certified point is the start.
    let n = 20;
    let mut p = Deflection::cantilever(n);
    let start = p.optimum();
    let r = Sqp::new(SqpSettings::default())
        .minimise(&mut p, &start, &mut |_| {})
        .unwrap();
    assert_eq!(r.status, Status::Converged);
    assert!(
        r.effort.iterations <= 2,
        "{} iterations",
        r.effort.iterations
    );
    for (x, w) in r.x.iter().zip(&start) {
        assert!((x - w).abs() <= 1e-12 * w);
    }
}
