//! OpenMDAO's beam optimisation example against its discrete closed form.
//!
//! For a cantilever under a tip load P the Hermite elements are exact, so the compliance
//! is C = Σ_e 12 a_e / (b h_e³) with a_e = P² ∫_e (L − x)² dx / E. Minimising C at the
//! volume V = Σ b l_e h_e gives, by the Lagrange condition, the same compliance per
//! volume in every element above its lower bound: h_e ∝ (a_e / l_e)^{1/4} there, the
//! others at the bound (found by fixing the elements that fall below it until none do).

use linkopt::app::optimise::optimise;
use linkopt::optim::Status;
use linkopt::spec::Problem;
use std::path::Path;

/// The discrete optimum's heights and compliance (E = 1, L = 1, P = 1).
fn closed_form(n: usize, width: f64, volume: f64, lower: f64) -> (Vec<f64>, f64) {
    let l = 1.0 / n as f64;
    let a: Vec<f64> = (0..n)
        .map(|e| {
            let (x0, x1) = (e as f64 * l, (e + 1) as f64 * l);
            ((1.0 - x0).powi(3) - (1.0 - x1).powi(3)) / 3.0
        })
        .collect();
    let mut at_bound = vec![false; n];
    loop {
        let shape: Vec<f64> = a.iter().map(|ae| (ae / l).powf(0.25)).collect();
        let fixed: f64 = (0..n)
            .filter(|&e| at_bound[e])
            .map(|_| width * l * lower)
            .sum();
        let free: f64 = (0..n)
            .filter(|&e| !at_bound[e])
            .map(|e| width * l * shape[e])
            .sum();
        let k = (volume - fixed) / free;
        let h: Vec<f64> = (0..n)
            .map(|e| if at_bound[e] { lower } else { k * shape[e] })
            .collect();
        let below: Vec<usize> = (0..n).filter(|&e| !at_bound[e] && h[e] < lower).collect();
        if below.is_empty() {
            let c = (0..n).map(|e| 12.0 * a[e] / (width * h[e].powi(3))).sum();
            return (h, c);
        }
        for e in below {
            at_bound[e] = true;
        }
    }
}

#[test]
fn the_optimiser_finds_the_closed_form_optimum() {
    for n in [50, 200] {
        let p = Problem::from_path(Path::new(&format!("problems/openmdao-beam-{n}.toml"))).unwrap();
        let d = optimise(&p, None, &mut |_| {}).unwrap();
        assert_eq!(d.result.status, Status::Converged, "n = {n}");
        let (h, c) = closed_form(n, 0.1, 0.01, 0.01);
        let s = d.summary(&p);
        assert_eq!(s.objective_name, "compliance_j");
        assert!(
            (s.objective - c).abs() <= 1e-8 * c,
            "n = {n}: {} against {c}",
            s.objective
        );
        // The uniform link's compliance is PL³/3EI = 40 000.
        assert!((s.uniform_objective - 4e4).abs() <= 1e-8 * 4e4);
        let worst = d
            .design_m
            .iter()
            .zip(&h)
            .map(|(a, b)| ((a - b) / b).abs())
            .fold(0.0, f64::max);
        assert!(worst <= 1e-5, "n = {n}: heights differ by {worst:e}");
        assert!((d.report.mass_kg - 0.01).abs() <= 1e-14);
    }
}

#[test]
fn the_optimality_criteria_update_reaches_the_same_optimum() {
    use linkopt::optim::adapters::OptimalityCriteria;
    use linkopt::optim::Optimizer;
    let p = Problem::from_path(Path::new("problems/openmdao-beam-50.toml")).unwrap();
    let oc = OptimalityCriteria::default();
    let r = linkopt::app::bench::solve_with(&p, &oc).unwrap();
    assert_eq!(oc.name(), "optimality-criteria");
    assert_eq!(r.status, Status::Converged);
    // The program's objective is the compliance over the uniform link's (40 000).
    let (_, c) = closed_form(50, 0.1, 0.01, 0.01);
    assert!(
        (r.objective * 4e4 - c).abs() <= 1e-8 * c,
        "{} vs {c}",
        r.objective * 4e4
    );
    assert!(r.max_violation <= 1e-12);
    // It refuses a problem outside its reach (the bound form of a frequency objective).
    let f1 = Problem::from_path(Path::new("problems/thesis-prob2-max-beam-f1.toml")).unwrap();
    assert!(linkopt::app::bench::solve_with(&f1, &oc).is_err());
}
