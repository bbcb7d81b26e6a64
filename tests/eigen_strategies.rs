//! The two eigensolvers agree: Lanczos against the subspace iteration on every support,
//! with a payload of extreme mass, with the Timoshenko element, and on a pinned-free link
//! with its rigid-body mode; and both against the closed-form cantilever at 20 000
//! elements.

mod common;
use common::*;
use linkopt::analysis::{mac, solve_modes, EigenMethod, ModalSettings, Modes};
use linkopt::fem::*;

fn modes(system: &System, count: usize, method: EigenMethod) -> Modes {
    let settings = ModalSettings {
        method,
        ..ModalSettings::default()
    };
    solve_modes(system, count, &settings).unwrap()
}

fn systems() -> Vec<(String, System)> {
    let n = 300;
    let mut out = Vec::new();
    let hub = |joint| Support::Hub {
        hub: thesis_hub(),
        joint,
    };
    let supports = [
        ("clamped", Support::Clamped),
        ("free hub", hub(None)),
        (
            "sprung hub",
            hub(Some(Joint {
                stiffness_nm_per_rad: 40.0,
                rotor: Rotor::Free {
                    inertia_kg_m2: 0.01,
                },
            })),
        ),
        ("pinned", Support::pinned(None)),
    ];
    let payload = Payload {
        mass_kg: 0.03,
        inertia_kg_m2: 2e-5,
        offset_m: 0.02,
    };
    for (name, support) in supports {
        let model = Model::new(thesis_link(n), support, payload).unwrap();
        out.push((name.to_string(), System::new(&model).unwrap()));
    }
    for (name, tip) in [
        ("pinned-pinned", Tip::Pinned),
        ("clamped-clamped", Tip::Clamped),
    ] {
        let root = if name == "pinned-pinned" {
            Support::pinned(None)
        } else {
            Support::Clamped
        };
        let model = Model::new(thesis_link(n), root, Payload::default())
            .unwrap()
            .with_tip(tip)
            .unwrap();
        out.push((name.to_string(), System::new(&model).unwrap()));
    }
    let heavy = Payload {
        mass_kg: 1e4 * thesis_link(1).mass_kg(),
        ..Payload::default()
    };
    let model = Model::new(thesis_link(n), Support::Clamped, heavy).unwrap();
    out.push(("heavy payload".to_string(), System::new(&model).unwrap()));
    let mut thick = thesis_link(n);
    thick.material.shear_modulus_pa = Some(26.7e9);
    thick.theory = BeamTheory::Timoshenko {
        shear_coefficient: 0.9,
    };
    let model = Model::new(thick, Support::Clamped, Payload::default()).unwrap();
    out.push(("Timoshenko".to_string(), System::new(&model).unwrap()));
    out
}

#[test]
fn lanczos_and_the_subspace_iteration_find_the_same_modes() {
    for (name, system) in systems() {
        let a = modes(&system, 4, EigenMethod::Subspace);
        let b = modes(&system, 4, EigenMethod::Lanczos);
        assert_eq!(a.rigid_body_modes, b.rigid_body_modes, "{name}");
        for (k, (x, y)) in a.eigenvalues.iter().zip(&b.eigenvalues).enumerate() {
            if k < a.rigid_body_modes {
                assert_eq!((*x, *y), (0.0, 0.0), "{name}");
                continue;
            }
            assert!(rel(*y, *x) < 1e-12, "{name}, mode {k}: {y} vs {x}");
            let m = mac(&system, &a.shapes[k], &b.shapes[k]);
            assert!(m > 1.0 - 1e-10, "{name}, mode {k}: MAC {m}");
        }
    }
}

#[test]
fn both_solvers_reach_the_closed_form_cantilever_at_20000_elements() {
    let system = System::new(
        &Model::new(thesis_link(20_000), Support::Clamped, Payload::default()).unwrap(),
    )
    .unwrap();
    let (ei, rho_a) = beam_constants(&thesis_link(1));
    for method in [
        EigenMethod::Subspace,
        EigenMethod::Lanczos,
        EigenMethod::Auto,
    ] {
        let m = modes(&system, 3, method);
        for (lambda, beta) in m.eigenvalues.iter().zip(CLAMPED_ROOTS) {
            let omega = beta * beta / (0.75_f64 * 0.75) * (ei / rho_a).sqrt();
            // Measured 6e-15 at worst (both solvers); the discretisation error is 1e-17.
            assert!(
                rel(lambda.sqrt(), omega) < 1e-13,
                "{method:?}: {}",
                rel(lambda.sqrt(), omega)
            );
        }
    }
}

#[test]
fn a_payload_a_million_times_the_links_mass_falls_back_to_the_iteration() {
    // Lanczos' pairs keep parts of the dominant payload mode there (their true residual is
    // 0.045 at 300 elements); the subspace iteration started from them gives the characteristic
    // equation's roots.
    use linkopt::analysis::analytic::LinkParameters;
    let link = thesis_link(300);
    let roots = LinkParameters::cantilever_with_tip_mass(1e6)
        .roots(4)
        .unwrap();
    let payload = Payload {
        mass_kg: 1e6 * link.mass_kg(),
        ..Payload::default()
    };
    let system =
        System::new(&Model::new(link.clone(), Support::Clamped, payload).unwrap()).unwrap();
    let m = modes(&system, 4, EigenMethod::Lanczos);
    for (lambda, root) in m.eigenvalues.iter().zip(roots) {
        let exact = eigenvalue_of_root(&link, root);
        // The discretisation error of mode 4 at 300 elements is 1.9e-9.
        assert!(rel(*lambda, exact) < 5e-9, "{lambda} vs {exact}");
    }
}
