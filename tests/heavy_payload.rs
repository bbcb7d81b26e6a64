//! Heavy payloads are physical (a light arm carrying a large load): the eigen solver must
//! deliver the lowest modes of a link whose tip mass is up to 10⁶ times its own, where the
//! spectrum spans many decades. Checked against the characteristic equation of a
//! cantilever with a tip mass, and of a free hub with a tip mass.

mod common;
use common::*;
use linkopt::analysis::analytic::LinkParameters;
use linkopt::fem::*;

#[test]
fn cantilever_with_a_tip_mass_up_to_a_million_times_its_own() {
    let link = thesis_link(200);
    for mu in [1e2, 1e4, 1e5, 1e6] {
        let roots = LinkParameters::cantilever_with_tip_mass(mu)
            .roots(4)
            .unwrap();
        let payload = Payload {
            mass_kg: mu * link.mass_kg(),
            ..Payload::default()
        };
        let (_, modes) = modes_of(link.clone(), Support::Clamped, payload, 4);
        for (k, &root) in roots.iter().enumerate() {
            let exact = eigenvalue_of_root(&link, root);
            let fe = modes.elastic_eigenvalues()[k];
            // The discretisation error of mode 4 at 200 elements is about 1e-8.
            assert!(
                rel(fe, exact) <= 5e-8,
                "µ = {mu:e}, mode {}: {fe} against {exact} ({:e})",
                k + 1,
                rel(fe, exact)
            );
        }
    }
}

#[test]
fn free_hub_with_a_tip_mass_up_to_a_million_times_the_link() {
    let link = thesis_link(200);
    let (_, ra) = beam_constants(&link);
    let l: f64 = 0.75;
    let kih = 2.0;
    let hub = Hub {
        inertia_kg_m2: kih * ra * l.powi(3) / 3.0,
        radius_m: 0.0,
    };
    for mu in [1e4, 1e6] {
        let roots = LinkParameters {
            joint_stiffness: 0.0,
            hub_inertia: kih,
            payload_mass: mu,
            payload_inertia: 0.0,
        }
        .roots(4)
        .unwrap();
        let payload = Payload {
            mass_kg: mu * link.mass_kg(),
            ..Payload::default()
        };
        let support = Support::Hub { hub, joint: None };
        let (_, modes) = modes_of(link.clone(), support, payload, 3);
        assert_eq!(modes.rigid_body_modes, 1);
        // roots[0] is the rigid-body root γ = 0.
        for k in 0..3 {
            let exact = eigenvalue_of_root(&link, roots[k + 1]);
            let fe = modes.elastic_eigenvalues()[k];
            assert!(
                rel(fe, exact) <= 5e-8,
                "µ = {mu:e}, mode {}: {fe} against {exact} ({:e})",
                k + 1,
                rel(fe, exact)
            );
        }
    }
}

#[test]
fn every_mode_of_a_small_model_is_available() {
    // As many modes as the model has DOFs: the dense solver answers, and its lowest
    // modes agree with the subspace iteration's.
    for n in [1, 2, 5, 20, 60] {
        let link = thesis_link(n);
        let (_, all) = modes_of(link.clone(), Support::Clamped, Payload::default(), 2 * n);
        assert_eq!(all.elastic_eigenvalues().len(), 2 * n);
        assert!(all.elastic_eigenvalues().windows(2).all(|w| w[0] <= w[1]));
        if n >= 20 {
            let (_, few) = modes_of(link, Support::Clamped, Payload::default(), 3);
            for k in 0..3 {
                let (a, b) = (all.elastic_eigenvalues()[k], few.elastic_eigenvalues()[k]);
                assert!(
                    rel(a, b) <= 1e-13,
                    "n = {n}, mode {}: {:e}",
                    k + 1,
                    rel(a, b)
                );
            }
        }
        // On a free hub: 2n elastic modes beside the rigid one.
        let support = Support::Hub {
            hub: thesis_hub(),
            joint: None,
        };
        let (_, hub) = modes_of(thesis_link(n), support, Payload::default(), 2 * n);
        assert_eq!(hub.elastic_eigenvalues().len(), 2 * n);
        assert!(hub.elastic_eigenvalues()[0] > 0.0);
    }
}
