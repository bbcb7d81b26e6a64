//! The optimiser on the thesis problems and over element counts.
//!
//! Each benchmark first prints the run's status, iterations and evaluations (criterion
//! measures the wall time); `linkopt bench` prints the same table without criterion.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use linkopt::bench::solve;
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

criterion_group!(benches, thesis, scaling);
criterion_main!(benches);
