//! One modal analysis (lowest four cantilever modes, and the hub system modes) at 20, 200
//! and 2000 elements; also the refill of K and M for a new design. Eigen strategies: the
//! lowest three cantilever modes by subspace iteration and by Lanczos at 20 … 20 000
//! elements, in the same run. Frequency and compliance Hessians beside their gradients.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use linkopt::analysis::{solve_modes, EigenMethod, ModalSettings};
use linkopt::fem::*;
use std::hint::black_box;

fn link(n: usize) -> Link {
    Link::uniform(
        0.75,
        Material::thesis_aluminium(),
        Section::SolidCircular,
        n,
        0.01,
    )
    .unwrap()
}

fn bench_modal(c: &mut Criterion) {
    let mut group = c.benchmark_group("modal");
    group.sample_size(20);
    for n in [20usize, 200, 2000] {
        let hub = Support::Hub {
            hub: Hub {
                inertia_kg_m2: 0.003,
                radius_m: 0.015,
            },
            joint: None,
        };
        for (name, support) in [("clamped", Support::Clamped), ("hub", hub)] {
            let system =
                System::new(&Model::new(link(n), support, Payload::default()).unwrap()).unwrap();
            group.bench_with_input(
                BenchmarkId::new(format!("{name}_4_modes"), n),
                &n,
                |b, _| {
                    b.iter(|| {
                        solve_modes(black_box(&system), 4, &ModalSettings::default()).unwrap()
                    })
                },
            );
        }
        let mut system =
            System::new(&Model::new(link(n), Support::Clamped, Payload::default()).unwrap())
                .unwrap();
        let design: Vec<f64> = (0..n).map(|i| 0.01 + 1e-4 * (i % 7) as f64).collect();
        group.bench_with_input(BenchmarkId::new("refill", n), &n, |b, _| {
            b.iter(|| system.set_design(black_box(&design)).unwrap())
        });
    }
    group.finish();
}

fn bench_eigen_strategies(c: &mut Criterion) {
    let mut group = c.benchmark_group("eigen strategies");
    group.sample_size(10);
    for n in [20usize, 200, 2000, 20_000] {
        let system =
            System::new(&Model::new(link(n), Support::Clamped, Payload::default()).unwrap())
                .unwrap();
        for (name, method) in [
            ("subspace", EigenMethod::Subspace),
            ("lanczos", EigenMethod::Lanczos),
        ] {
            let settings = ModalSettings {
                method,
                ..ModalSettings::default()
            };
            group.bench_with_input(BenchmarkId::new(name, n), &n, |b, _| {
                b.iter(|| solve_modes(black_box(&system), 3, &settings).unwrap())
            });
        }
    }
    group.finish();
}

/// The frequency and compliance Hessians at 20 and 60 elements (the SQP's exact curvature
/// up to its dense limit), beside the gradients they extend as the same-run baseline.
fn bench_hessians(c: &mut Criterion) {
    use linkopt::analysis::{solve_static, tip_force};
    use linkopt::hessian::{compliance_hessian, frequency_hessian};
    use linkopt::sensitivity::{compliance_gradient, frequency_gradient};
    let mut group = c.benchmark_group("hessians");
    group.sample_size(20);
    for n in [20usize, 60, 200] {
        let system =
            System::new(&Model::new(link(n), Support::Clamped, Payload::default()).unwrap())
                .unwrap();
        let modes = solve_modes(&system, 2, &ModalSettings::default()).unwrap();
        let statics = solve_static(&system, &tip_force(&system, 1.0)).unwrap();
        group.bench_with_input(BenchmarkId::new("f1_gradient", n), &n, |b, _| {
            b.iter(|| frequency_gradient(black_box(&system), &modes, 0).unwrap())
        });
        group.bench_with_input(BenchmarkId::new("f1_hessian", n), &n, |b, _| {
            b.iter(|| frequency_hessian(black_box(&system), &modes, 0).unwrap())
        });
        group.bench_with_input(BenchmarkId::new("compliance_gradient", n), &n, |b, _| {
            b.iter(|| compliance_gradient(black_box(&system), &statics))
        });
        group.bench_with_input(BenchmarkId::new("compliance_hessian", n), &n, |b, _| {
            b.iter(|| compliance_hessian(black_box(&system), &statics).unwrap())
        });
    }
    group.finish();
}

criterion_group!(benches, bench_modal, bench_eigen_strategies, bench_hessians);
criterion_main!(benches);
