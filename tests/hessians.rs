//! Second-order sensitivities against central differences of the analytic gradients.

mod common;
use common::*;
use linkopt::analysis::{solve_modes, solve_static, tip_force, ModalSettings};
use linkopt::fem::*;
use linkopt::hessian::{compliance_hessian, frequency_hessian};
use linkopt::sensitivity::{compliance_gradient, frequency_gradient};

const N: usize = 10;

fn system_at(section: Section, support: Support, design: &[f64]) -> System {
    let mut link = Link::uniform(0.75, Material::thesis_aluminium(), section, N, 0.01).unwrap();
    link.design = design.to_vec();
    let payload = Payload {
        mass_kg: 0.02,
        inertia_kg_m2: 1e-5,
        offset_m: 0.01,
    };
    System::new(&Model::new(link, support, payload).unwrap()).unwrap()
}

/// A tapered, uneven design (diameters 6 … 16 mm).
fn design() -> Vec<f64> {
    (0..N)
        .map(|e| 0.016 - 0.001 * e as f64 + 0.0015 * ((e * 7) % 3) as f64)
        .collect()
}

/// Largest entry of |H − H_fd| relative to the largest entry of H, with H_fd the central
/// differences (relative step `h`) of `gradient`.
fn hessian_error(
    h: &nalgebra::DMatrix<f64>,
    gradient: impl Fn(&[f64]) -> Vec<f64>,
    x: &[f64],
    step: f64,
) -> f64 {
    let n = x.len();
    let scale = h.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    let mut worst: f64 = 0.0;
    for j in 0..n {
        let dx = step * x[j];
        let mut plus = x.to_vec();
        plus[j] += dx;
        let mut minus = x.to_vec();
        minus[j] -= dx;
        let (gp, gm) = (gradient(&plus), gradient(&minus));
        for i in 0..n {
            let fd = (gp[i] - gm[i]) / (2.0 * dx);
            worst = worst.max((h[(i, j)] - fd).abs());
        }
    }
    worst / scale
}

fn supports() -> Vec<Support> {
    vec![
        Support::Clamped,
        Support::Hub {
            hub: thesis_hub(),
            joint: None,
        },
        Support::Hub {
            hub: thesis_hub(),
            joint: Some(Joint {
                stiffness_nm_per_rad: 30.0,
                rotor: Rotor::Free {
                    inertia_kg_m2: 0.002,
                },
            }),
        },
    ]
}

const SECTIONS: [Section; 3] = [
    Section::SolidCircular,
    Section::HollowCircular(Wall::Thickness(0.001)),
    Section::Rectangular { width_m: 0.012 },
];

#[test]
fn frequency_hessians_match_differences_of_the_gradients() {
    let x = design();
    for section in SECTIONS {
        for support in supports() {
            let system = system_at(section, support, &x);
            let modes = solve_modes(&system, 3, &ModalSettings::default()).unwrap();
            for k in 0..3 {
                let h = frequency_hessian(&system, &modes, k).unwrap();
                assert!((&h - h.transpose()).abs().max() <= 1e-12 * h.abs().max());
                let error = hessian_error(
                    &h,
                    |d| {
                        let s = system_at(section, support, d);
                        let m = solve_modes(&s, 3, &ModalSettings::default()).unwrap();
                        frequency_gradient(&s, &m, k).unwrap()
                    },
                    &x,
                    1e-5,
                );
                assert!(
                    error <= 1e-7,
                    "{section:?} {support:?} mode {}: {error:e}",
                    k + 1
                );
            }
        }
    }
}

#[test]
fn compliance_hessians_match_differences_of_the_gradients() {
    let x = design();
    for section in SECTIONS {
        let system = system_at(section, Support::Clamped, &x);
        let response = solve_static(&system, &tip_force(&system, 1.0)).unwrap();
        let h = compliance_hessian(&system, &response).unwrap();
        let error = hessian_error(
            &h,
            |d| {
                let s = system_at(section, Support::Clamped, d);
                compliance_gradient(&s, &solve_static(&s, &tip_force(&s, 1.0)).unwrap())
            },
            &x,
            1e-5,
        );
        assert!(error <= 1e-7, "{section:?}: {error:e}");
    }
}

#[test]
fn held_tips_are_refused_by_name() {
    let x = design();
    let support = Support::Clamped;
    let mut link = Link::uniform(
        0.75,
        Material::thesis_aluminium(),
        Section::SolidCircular,
        N,
        0.01,
    )
    .unwrap();
    link.design = x;
    let model = Model::new(link, support, Payload::default())
        .unwrap()
        .with_tip(Tip::Pinned)
        .unwrap();
    let system = System::new(&model).unwrap();
    let modes = solve_modes(&system, 2, &ModalSettings::default()).unwrap();
    let err = frequency_hessian(&system, &modes, 0)
        .unwrap_err()
        .to_string();
    assert!(err.contains("hessian") && err.contains("held"), "{err}");
}
