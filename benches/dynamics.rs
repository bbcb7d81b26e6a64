//! One 2 s simulation at Δt = 1e-4 s (20 000 Newmark steps) of the thesis' section 3.6
//! link on its hub under the Table 3.6 sine torque, at 20 and 200 elements, and one
//! evaluation of the dynamic responses with their gradients (20 elements).

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use linkopt::dynamics::gradient::dynamic_gradients;
use linkopt::dynamics::{simulate, Integrator, Simulation, TorqueInput};
use linkopt::fem::*;
use std::hint::black_box;

fn system(n: usize) -> System {
    let link = Link::uniform(
        0.75,
        Material::thesis_aluminium(),
        Section::SolidCircular,
        n,
        0.01,
    )
    .unwrap();
    let hub = Support::Hub {
        hub: Hub {
            inertia_kg_m2: 0.003,
            radius_m: 0.015,
        },
        joint: None,
    };
    System::new(&Model::new(link, hub, Payload::default()).unwrap()).unwrap()
}

fn sine_run(duration_s: f64) -> Simulation {
    Simulation {
        duration_s,
        time_step_s: 1e-4,
        integrator: Integrator::default(),
        rayleigh_alpha: 0.0,
        rayleigh_beta: 0.0,
        modal_damping_ratio: 0.0,
        torque: Some(TorqueInput::Sine {
            amplitude_nm: 0.5,
            duration_s: 0.2,
        }),
        controller: None,
        residual_from_s: 0.2,
        settling_tolerance_m: None,
    }
}

fn bench_dynamics(c: &mut Criterion) {
    let mut group = c.benchmark_group("dynamics");
    group.sample_size(10);
    let sim = sine_run(2.0);
    for n in [20usize, 200] {
        let s = system(n);
        group.bench_with_input(BenchmarkId::new("simulate_2s_dt1e-4", n), &n, |b, _| {
            b.iter(|| simulate(black_box(&s), &sim, &mut |_, _| {}).unwrap())
        });
    }
    let s = system(20);
    group.bench_function("gradients_2s_dt1e-4/20", |b| {
        b.iter(|| dynamic_gradients(black_box(&s), &sim, 100.0).unwrap())
    });
    group.finish();
}

criterion_group!(benches, bench_dynamics);
criterion_main!(benches);
