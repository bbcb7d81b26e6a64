//! The unimodal thesis problems reach the same optimum from random feasible starts.

use linkopt::app::optimise::optimise_spec;
use linkopt::optim::{SqpSettings, Status};
use linkopt::spec::Problem;
use std::path::Path;

/// Ten start designs: the reference diameters times factors in [0.4, 1.8] from a fixed
/// pseudo-random sequence (the optimiser rescales each to the mass budget).
fn random_starts(reference: &[f64], seed: u64) -> Vec<Vec<f64>> {
    let mut s = seed | 1;
    let mut next = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    (0..10)
        .map(|_| reference.iter().map(|d| d * (0.4 + 1.4 * next())).collect())
        .collect()
}

fn same_optimum(name: &str) {
    let problem = Problem::from_path(Path::new(&format!("problems/{name}.toml"))).unwrap();
    let (spec, start) = problem.design_problem().unwrap();
    let settings = SqpSettings::default();
    let base = optimise_spec(&problem, spec.clone(), &start, settings, &mut |_| {}).unwrap();
    assert_eq!(base.result.status, Status::Converged);
    for (k, x0) in random_starts(&spec.reference.design, 7 + name.len() as u64)
        .into_iter()
        .enumerate()
    {
        let d = optimise_spec(&problem, spec.clone(), &x0, settings, &mut |_| {}).unwrap();
        assert_eq!(d.result.status, Status::Converged, "{name} start {k}");
        let rel = ((d.result.objective - base.result.objective) / base.result.objective).abs();
        assert!(
            rel <= 1e-8,
            "{name} start {k}: objective {} vs {}",
            d.result.objective,
            base.result.objective
        );
        let worst = d
            .design_m
            .iter()
            .zip(&base.design_m)
            .map(|(a, b)| ((a - b) / b).abs())
            .fold(0.0, f64::max);
        assert!(
            worst <= 1e-3,
            "{name} start {k}: designs differ by {worst:e}"
        );
    }
}

#[test]
fn prob1_from_random_starts() {
    same_optimum("thesis-prob1-min-tip-deflection");
}

#[test]
fn prob2_from_random_starts() {
    same_optimum("thesis-prob2-max-beam-f1");
}

#[test]
fn prob3_from_random_starts() {
    same_optimum("thesis-prob3-max-system-f1");
}

#[test]
fn prob3_at_1_3m_from_random_starts() {
    // The optimum that falls short of the thesis' printed figure is the same from every
    // start: evidence that it is the optimum of this formulation.
    same_optimum("thesis-prob3-max-system-f1-1.3M");
}
