//! Every analytic sensitivity against central finite differences, at random designs.

mod common;
use common::*;
use linkopt::analysis::{solve_modes, solve_static, tip_force, ModalSettings};
use linkopt::fem::*;
use linkopt::sensitivity::*;
use proptest::prelude::*;

const N: usize = 12;

fn payload() -> Payload {
    Payload {
        mass_kg: 0.02,
        inertia_kg_m2: 1e-5,
        offset_m: 0.01,
    }
}

fn system_at(section: Section, support: Support, design: &[f64]) -> System {
    let mut link = Link::uniform(0.75, Material::thesis_aluminium(), section, N, 0.01).unwrap();
    link.design = design.to_vec();
    System::new(&Model::new(link, support, payload()).unwrap()).unwrap()
}

fn design_strategy() -> impl Strategy<Value = Vec<f64>> {
    prop::collection::vec(0.004..0.02f64, N)
}

const SECTIONS: [Section; 3] = [
    Section::SolidCircular,
    Section::HollowCircular(Wall::Thickness(0.001)),
    Section::Rectangular { width_m: 0.012 },
];

proptest! {
    #![proptest_config(ProptestConfig { cases: 6, ..ProptestConfig::default() })]

    #[test]
    fn frequency_gradients(design in design_strategy()) {
        for section in SECTIONS {
            for support in sensitivity_supports() {
                let system = system_at(section, support, &design);
                let modes = solve_modes(&system, 3, &ModalSettings::default()).unwrap();
                for k in 0..3 {
                    if relative_gap(&modes, k) < 1e-3 {
                        continue;
                    }
                    let g = frequency_gradient(&system, &modes, k).unwrap();
                    let check = check_gradient(
                        |x| {
                            let s = system_at(section, support, x);
                            Ok(solve_modes(&s, 3, &ModalSettings::default())?.elastic_frequencies_hz()[k])
                        },
                        &design,
                        &g,
                        1e-6,
                    )
                    .unwrap();
                    prop_assert!(check.relative_error <= 1e-6,
                        "{section:?} {support:?} mode {}: {:e}", k + 1, check.relative_error);
                }
            }
        }
    }

    #[test]
    fn static_gradients(design in design_strategy()) {
        for section in SECTIONS {
            // Tip deflection of the cantilever (self-adjoint).
            let system = system_at(section, Support::Clamped, &design);
            let r = solve_static(&system, &tip_force(&system, 1.0)).unwrap();
            let g = tip_deflection_gradient(&system, &r, 1.0);
            let check = check_gradient(
                |x| {
                    let s = system_at(section, Support::Clamped, x);
                    Ok(solve_static(&s, &tip_force(&s, 1.0))?.tip_deflection_m)
                },
                &design,
                &g,
                1e-6,
            )
            .unwrap();
            prop_assert!(check.relative_error <= 1e-6, "tip deflection: {:e}", check.relative_error);

            // A general linear output through the adjoint: the absolute tip slope under a
            // tip force, on a hub held by a joint spring (rotor fixed).
            let spring = Support::Hub {
                hub: thesis_hub(),
                joint: Some(Joint { stiffness_nm_per_rad: 30.0, rotor: Rotor::Fixed }),
            };
            let system = system_at(section, spring, &design);
            let load = tip_force(&system, 1.0);
            let u = solve_static(&system, &load).unwrap();
            let mut moments = vec![0.0; N + 1];
            moments[N] = 1.0;
            let adjoint_load = system.nodal_load(&[], &moments, 0.0);
            let psi = solve_static(&system, &adjoint_load).unwrap();
            let g = adjoint_gradient(&system, &u.chain_displacements, &psi.chain_displacements);
            let check = check_gradient(
                |x| {
                    let s = system_at(section, spring, x);
                    Ok(solve_static(&s, &tip_force(&s, 1.0))?.tip_slope_rad)
                },
                &design,
                &g,
                1e-6,
            )
            .unwrap();
            prop_assert!(check.relative_error <= 1e-6, "tip slope: {:e}", check.relative_error);
        }
    }

    #[test]
    fn mass_gradient_is_exact(design in design_strategy()) {
        for section in SECTIONS {
            let system = system_at(section, Support::Clamped, &design);
            let g = mass_gradient(&system);
            let check = check_gradient(
                |x| Ok(system_at(section, Support::Clamped, x).link().mass_kg()),
                &design,
                &g,
                1e-6,
            )
            .unwrap();
            prop_assert!(check.relative_error <= 1e-8, "{:e}", check.relative_error);
        }
    }
}

#[test]
fn close_eigenvalues_are_flagged() {
    // A uniform cantilever has well separated modes.
    let (_, modes) = modes_of(thesis_link(20), Support::Clamped, Payload::default(), 3);
    assert!(relative_gap(&modes, 0) > 1.0);
}
