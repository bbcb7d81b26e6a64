//! Seed 002's two-link arm (2 × 50 elements, 5 kg payload): the sweep of 100 elbow angles
//! (lowest 4 modes each) against one configuration, and the optimisation of both links for
//! the worst of 8 elbow angles against that for one, in the same run; seed 004's spatial
//! R-R-R arm (2 × 10 Timoshenko frame elements, three sprung joints): one configuration and
//! its sweep of 73 elbow angles. Also the two-link arm's static tip deflection under gravity
//! in one configuration (beside its modes), and with a sprung, damped elbow its damped modes
//! in one configuration and 3 s of an elbow move; and one assembled configuration's modes
//! by the arm's own eigensolver and by the link's.

use criterion::{criterion_group, criterion_main, Criterion};
use linkopt::spec::ArmProblem;
use std::hint::black_box;

fn arm(c: &mut Criterion) {
    let p = ArmProblem::from_path(std::path::Path::new(
        "problems/two-link-arm-square-20mm.toml",
    ))
    .expect("the shipped arm file");
    let configurations: Vec<Vec<f64>> = (0..100)
        .map(|i| vec![0.0, (-150.0 + 3.0 * i as f64).to_radians()])
        .collect();
    let mut group = c.benchmark_group("arm");
    group.sample_size(20);
    group.bench_function("one configuration", |b| {
        b.iter(|| black_box(p.arm.modes(&configurations[30], 4).unwrap()))
    });
    // The same assembled configuration through the arm's own eigensolver and through the
    // link's (the one both models are to share), back to back.
    let assembled = p.arm.assemble(&configurations[30]).unwrap();
    for solver in [
        linkopt::arm::eigen::ArmEigensolver::Own,
        linkopt::arm::eigen::ArmEigensolver::Shared,
    ] {
        group.bench_function(format!("eigensolver {solver:?}, one configuration"), |b| {
            b.iter(|| black_box(assembled.lowest_modes_by(4, solver).unwrap()))
        });
    }
    group.bench_function("sweep of 100 configurations", |b| {
        b.iter(|| black_box(p.arm.configuration_sweep(&configurations, 4).unwrap()))
    });
    let gravity = linkopt::arm::StaticLoad {
        tip_force_n: vec![0.0, 0.0],
        gravity_m_s2: vec![0.0, -9.81],
    };
    group.bench_function("tip deflection under gravity, one configuration", |b| {
        use linkopt::arm::design::DesignableArm;
        b.iter(|| {
            black_box(
                p.arm
                    .tip_deflection(&p.arm, &configurations[30], &gravity)
                    .unwrap(),
            )
        })
    });
    // Optimising both links for the worst of 8 elbow angles against for one angle.
    let optimise = |configurations: &[Vec<f64>]| {
        use linkopt::arm::design::ArmDesignProblem;
        use linkopt::optim::{Optimizer, Sqp, SqpSettings};
        let mut nlp =
            ArmDesignProblem::new(p.arm.clone(), configurations.to_vec(), 1.0, 0.2, 3.0).unwrap();
        let x0 = nlp.start_point().unwrap();
        Sqp::new(SqpSettings::default())
            .minimise(&mut nlp, &x0, &mut |_| {})
            .unwrap()
    };
    let eight: Vec<Vec<f64>> = (0..8)
        .map(|i| vec![0.0, (20.0 * i as f64).to_radians()])
        .collect();
    group.bench_function("optimise for one configuration", |b| {
        b.iter(|| black_box(optimise(&eight[..1])))
    });
    group.bench_function("optimise for the worst of 8 configurations", |b| {
        b.iter(|| black_box(optimise(&eight)))
    });
    // The arm with its servo elbow and damper: damped modes of one configuration (beside
    // its undamped modes above) and 3 s of an elbow move at 1 ms steps.
    let damped = ArmProblem::from_path(std::path::Path::new(
        "problems/two-link-arm-elbow-move.toml",
    ))
    .expect("the shipped elbow-move file");
    group.bench_function("damped modes, one configuration", |b| {
        b.iter(|| {
            black_box(
                damped
                    .arm
                    .damped_modes(&damped.damping, &configurations[30], 4)
                    .unwrap(),
            )
        })
    });
    let sim = damped.simulation.clone().expect("a simulation");
    group.bench_function("elbow move, 3000 steps", |b| {
        b.iter(|| {
            black_box(
                damped
                    .arm
                    .simulate(&damped.damping, &[0.0, 0.0], 4, &sim)
                    .unwrap(),
            )
        })
    });
    group.finish();
}

fn spatial_arm(c: &mut Criterion) {
    let p = linkopt::spec::SpatialArmProblem::from_path(std::path::Path::new(
        "problems/rrr-spatial-arm.toml",
    ))
    .expect("the shipped spatial arm file");
    let configurations = p.configurations();
    let mut group = c.benchmark_group("spatial arm");
    group.sample_size(20);
    group.bench_function("one configuration", |b| {
        b.iter(|| black_box(p.arm.modes(&configurations[10], 3).unwrap()))
    });
    group.bench_function("sweep of 73 configurations", |b| {
        b.iter(|| black_box(p.arm.configuration_sweep(&configurations, 3).unwrap()))
    });
    group.finish();
}

criterion_group!(benches, arm, spatial_arm);
criterion_main!(benches);
