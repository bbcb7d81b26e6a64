//! The finite-element model against closed-form results.

mod common;
use common::*;
use linkopt::analysis::analytic::LinkParameters;
use linkopt::analysis::{solve_static, tip_force};
use linkopt::fem::*;

/// Relative errors of the first four cantilever frequencies with n elements.
fn cantilever_frequency_errors(n: usize) -> Vec<f64> {
    let link = thesis_link(n);
    let (_, modes) = modes_of(link.clone(), Support::Clamped, Payload::default(), 4);
    modes
        .elastic_eigenvalues()
        .iter()
        .zip(CLAMPED_ROOTS)
        .map(|(&l, g)| rel(l.sqrt(), eigenvalue_of_root(&link, g).sqrt()))
        .collect()
}

#[test]
fn cantilever_frequencies_converge_at_the_hermite_rate() {
    let e40 = cantilever_frequency_errors(40);
    // Expected at n = 40: about 3.3e-9, 1.3e-7 and 1e-6.
    assert!(e40[0] <= 1e-8, "f1 error {:e}", e40[0]);
    assert!(e40[1] <= 5e-7, "f2 error {:e}", e40[1]);
    assert!(e40[2] <= 5e-6, "f3 error {:e}", e40[2]);
    assert!(
        e40[0] >= 1e-9,
        "f1 error {:e} is below the discretisation error",
        e40[0]
    );
    // The error falls 16-fold per halving of h. Down to errors of 1e-11 (n = 160) the ratio
    // holds to 2 %, which bounds the eigen solver's own error well below 1e-12.
    let errors: Vec<Vec<f64>> = [10, 20, 40, 80, 160]
        .iter()
        .map(|&n| cantilever_frequency_errors(n))
        .collect();
    for w in errors.windows(2) {
        for mode in 0..2 {
            let ratio = w[0][mode] / w[1][mode];
            assert!(
                (15.7..16.3).contains(&ratio),
                "mode {} ratio {ratio}",
                mode + 1
            );
        }
    }
}

#[test]
fn fine_meshes_keep_machine_precision() {
    // At 2000 elements the discretisation error of f1 is ~1e-15: what remains is rounding.
    let e = cantilever_frequency_errors(2000);
    assert!(e[0] <= 1e-13, "f1 error {:e}", e[0]);
    assert!(e[1] <= 1e-13, "f2 error {:e}", e[1]);
}

#[test]
fn static_tip_deflection_is_exact_at_any_element_count() {
    for n in [1, 7, 20, 200, 2000] {
        let link = thesis_link(n);
        let (ei, _) = beam_constants(&link);
        let system =
            System::new(&Model::new(link, Support::Clamped, Payload::default()).unwrap()).unwrap();
        let r = solve_static(&system, &tip_force(&system, 1.0)).unwrap();
        let l: f64 = 0.75;
        assert!(
            rel(r.tip_deflection_m, l.powi(3) / (3.0 * ei)) <= 1e-13,
            "n = {n}"
        );
        assert!(
            rel(r.tip_slope_rad, l.powi(2) / (2.0 * ei)) <= 1e-13,
            "n = {n}"
        );
        assert!(rel(r.compliance_j, r.tip_deflection_m) <= 1e-15);
    }
}

#[test]
fn static_deflection_under_a_tip_moment_and_a_joint_spring() {
    // A moment M at the tip: deflection ML²/2EI, slope ML/EI; a root spring k adds a rigid
    // rotation M/k.
    let link = thesis_link(13);
    let (ei, _) = beam_constants(&link);
    let k = 50.0;
    let support = Support::Hub {
        hub: Hub {
            inertia_kg_m2: 0.0,
            radius_m: 0.0,
        },
        joint: Some(Joint {
            stiffness_nm_per_rad: k,
            rotor: Rotor::Fixed,
        }),
    };
    let system = System::new(&Model::new(link, support, Payload::default()).unwrap()).unwrap();
    let mut moments = vec![0.0; 14];
    moments[13] = 1.0;
    let load = system.nodal_load(&[], &moments, 0.0);
    let r = solve_static(&system, &load).unwrap();
    let l: f64 = 0.75;
    let hub_angle = r.displacements[system.hub_dof().unwrap()];
    assert!(rel(hub_angle, 1.0 / k) <= 1e-14);
    assert!(rel(r.tip_deflection_m, l * l / (2.0 * ei) + l / k) <= 1e-13);
    assert!(rel(r.tip_slope_rad, l / ei + 1.0 / k) <= 1e-13);
}

#[test]
fn tip_mass_roots_match_the_closed_form() {
    // Roots of 1 + cos β cosh β + µβ(cos β sinh β − sin β cosh β) = 0:
    // µ = 0.05 → 1.791171, µ = 0.2 → 1.616400.
    for (mu, printed) in [(0.05, 1.791171), (0.2, 1.616400)] {
        let root = LinkParameters::cantilever_with_tip_mass(mu)
            .roots(1)
            .unwrap()[0];
        assert!((root - printed).abs() <= 5e-7, "µ = {mu}: {root}");
        // The FE model with the same tip mass, at 80 elements.
        let link = thesis_link(80);
        let payload = Payload {
            mass_kg: mu * link.mass_kg(),
            ..Payload::default()
        };
        let (_, modes) = modes_of(link.clone(), Support::Clamped, payload, 1);
        let f_fe = modes.elastic_eigenvalues()[0].sqrt();
        let f_exact = eigenvalue_of_root(&link, root).sqrt();
        assert!(
            rel(f_fe, f_exact) <= 1e-9,
            "µ = {mu}: {:e}",
            rel(f_fe, f_exact)
        );
    }
}

#[test]
fn tip_rotary_inertia_matches_the_closed_form() {
    // A tip payload with mass and rotary inertia: K_mp = 0.3, K_ip = 0.1.
    let link = thesis_link(80);
    let (_, ra) = beam_constants(&link);
    let ib = ra * 0.75f64.powi(3) / 3.0;
    let payload = Payload {
        mass_kg: 0.3 * ra * 0.75,
        inertia_kg_m2: 0.1 * ib,
        offset_m: 0.0,
    };
    let params = LinkParameters {
        payload_mass: 0.3,
        payload_inertia: 0.1,
        ..LinkParameters::cantilever_with_tip_mass(0.0)
    };
    let roots = params.roots(3).unwrap();
    let (_, modes) = modes_of(link.clone(), Support::Clamped, payload, 3);
    for (l, g) in modes.elastic_eigenvalues().iter().zip(roots) {
        let r = rel(l.sqrt(), eigenvalue_of_root(&link, g).sqrt());
        assert!(r <= 1e-7, "root {g}: {r:e}");
    }
    // Rotary inertia alone lowers the second mode more than the first (Reddy et al.'s finding).
    let only_inertia = LinkParameters {
        payload_inertia: 0.5,
        ..LinkParameters::cantilever_with_tip_mass(0.0)
    }
    .roots(2)
    .unwrap();
    let drop1 = 1.0 - only_inertia[0] / CLAMPED_ROOTS[0];
    let drop2 = 1.0 - only_inertia[1] / CLAMPED_ROOTS[1];
    assert!(drop2 > drop1, "{drop1} {drop2}");
}

#[test]
fn payload_offset_acts_through_a_rigid_arm() {
    // A point mass m at offset e beyond the tip: its kinetic energy is that of the tip
    // translation w + e·θ, so the mass matrix gains m·[1 e; e e²] on the tip DOFs.
    let link = thesis_link(4);
    let base =
        System::new(&Model::new(link.clone(), Support::Clamped, Payload::default()).unwrap())
            .unwrap()
            .dense_mass();
    let (m, e) = (0.02, 0.05);
    let payload = Payload {
        mass_kg: m,
        inertia_kg_m2: 0.0,
        offset_m: e,
    };
    let system = System::new(&Model::new(link, Support::Clamped, payload).unwrap()).unwrap();
    let with = system.dense_mass();
    let (w, t) = system.tip_dofs();
    for ((i, j), v) in [
        ((w, w), m),
        ((w, t), m * e),
        ((t, w), m * e),
        ((t, t), m * e * e),
    ] {
        assert!((with[i][j] - base[i][j] - v).abs() <= 1e-15, "({i}, {j})");
    }
}

#[test]
fn a_static_load_on_a_free_hub_is_a_singular_model_error() {
    let support = Support::Hub {
        hub: thesis_hub(),
        joint: None,
    };
    let system =
        System::new(&Model::new(thesis_link(10), support, Payload::default()).unwrap()).unwrap();
    let e = solve_static(&system, &tip_force(&system, 1.0)).unwrap_err();
    assert!(matches!(e, linkopt::Error::Singular { .. }), "{e}");
    assert!(e.to_string().contains("rigid-body mode"), "{e}");
    // A zero joint stiffness is refused before any model is built.
    let zero = Support::Hub {
        hub: thesis_hub(),
        joint: Some(Joint {
            stiffness_nm_per_rad: 0.0,
            rotor: Rotor::Fixed,
        }),
    };
    let e = Model::new(thesis_link(10), zero, Payload::default()).unwrap_err();
    assert!(e.to_string().contains("joint.stiffness_nm_per_rad"), "{e}");
}
