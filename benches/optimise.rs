//! The optimiser on the thesis problems and over element counts, and one QP subproblem.
//!
//! Each benchmark first prints the run's status, iterations and evaluations (criterion
//! measures the wall time); `linkopt bench` prints the same table without criterion.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use linkopt::app::bench::solve;
use linkopt::spec::Problem;
use std::path::Path;

fn load(name: &str, elements: Option<usize>) -> Problem {
    let mut p = Problem::from_path(Path::new(&format!("problems/{name}.toml"))).unwrap();
    if let Some(n) = elements {
        p.remesh(n).unwrap();
    }
    p
}

fn report(label: &str, p: &Problem) {
    let r = solve(p).unwrap();
    eprintln!(
        "{label}: {} after {} iterations, {} evaluations",
        r.status.as_str(),
        r.effort.iterations,
        r.effort.evaluations
    );
}

fn thesis(c: &mut Criterion) {
    let mut group = c.benchmark_group("thesis");
    group.sample_size(10);
    for name in [
        "thesis-prob1-min-tip-deflection",
        "thesis-prob1-min-tip-deflection-1.3M",
        "thesis-prob2-max-beam-f1",
        "thesis-prob2-max-beam-f1-mu0.2",
        "thesis-prob2-max-beam-f1-1.3M",
        "thesis-prob3-max-system-f1",
        "thesis-prob3-max-system-f1-1.3M",
        "thesis-3.7.5-max-f1",
        "thesis-3.7.5-max-f2",
        "thesis-3.7.5-max-f3",
        "thesis-3.7.5-max-bandwidth",
    ] {
        let p = load(name, None);
        report(name, &p);
        group.bench_function(name, |b| b.iter(|| solve(&p).unwrap()));
    }
    group.finish();
}

fn scaling(c: &mut Criterion) {
    let mut group = c.benchmark_group("scaling");
    group.sample_size(10);
    for (name, sizes) in [
        (
            "thesis-prob1-min-tip-deflection",
            &[20usize, 100, 500, 2000][..],
        ),
        // At 2000 elements max f1 runs into its iteration limit (about 6 s); see README.
        ("thesis-prob2-max-beam-f1", &[20, 100, 500][..]),
    ] {
        for &n in sizes {
            let p = load(name, Some(n));
            report(&format!("{name} n={n}"), &p);
            group.bench_with_input(BenchmarkId::new(name, n), &n, |b, _| {
                b.iter(|| solve(&p).unwrap())
            });
        }
    }
    group.finish();
}

/// One QP subproblem of the SQP's form (n variables, the mass equality, 2n bound rows;
/// dense BFGS-like or diagonal curvature), solved by clarabel and polished: a fresh
/// subproblem (clarabel's set-up included) against the same one reused with new values,
/// as the SQP does from its second iteration on.
fn qp(c: &mut Criterion) {
    use linkopt::optim::hessian::Curvature;
    use linkopt::optim::qp::{QpData, QpSubproblem};
    let mut group = c.benchmark_group("qp");
    group.sample_size(20);
    for (n, dense) in [(20usize, true), (20, false), (200, false)] {
        let curvature = if dense {
            let mut b = nalgebra::DMatrix::<f64>::identity(n, n);
            for i in 0..n - 1 {
                b[(i, i + 1)] = 0.3;
                b[(i + 1, i)] = 0.3;
            }
            Curvature::Dense(b)
        } else {
            Curvature::Diagonal((0..n).map(|i| 1.0 + 0.1 * i as f64).collect())
        };
        let gradient: Vec<f64> = (0..n).map(|i| (0.37 * i as f64).sin()).collect();
        let eq_jacobian = vec![(0..n).map(|i| 1.0 + 0.01 * i as f64).collect::<Vec<_>>()];
        let (lower, upper) = (vec![-0.3; n], vec![0.3; n]);
        let data = QpData {
            curvature: &curvature,
            gradient: &gradient,
            eq_values: &[0.01],
            eq_jacobian: &eq_jacobian,
            in_values: &[],
            in_jacobian: &[],
            step_lower: &lower,
            step_upper: &upper,
            elastic_penalty: 100.0,
        };
        let label = format!("{}_{n}", if dense { "dense" } else { "diagonal" });
        group.bench_with_input(BenchmarkId::new("fresh", &label), &n, |b, _| {
            b.iter(|| {
                QpSubproblem::new(n, 1, 0, dense)
                    .solve(std::hint::black_box(&data))
                    .unwrap()
            })
        });
        let mut reused = QpSubproblem::new(n, 1, 0, dense);
        reused.solve(&data).unwrap();
        group.bench_with_input(BenchmarkId::new("reused", &label), &n, |b, _| {
            b.iter(|| reused.solve(std::hint::black_box(&data)).unwrap())
        });
    }
    group.finish();
}

criterion_group!(benches, thesis, scaling, qp);
criterion_main!(benches);
