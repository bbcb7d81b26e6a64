//! Seed 003's rigid–flexible double link (thesis chapter 4): a rigid first link on a free
//! hub, a free elbow, a flexible second link. Two rigid-body modes; the elastic modes
//! against a dense solve of the same model, a welded elbow against a single link on an
//! enlarged hub, a heavy shoulder against the pinned-free link, and the file.

mod common;
use common::*;
use linkopt::analysis::{solve_modes, ModalSettings};
use linkopt::arm::{Arm, ArmBase, ArmJoint};
use linkopt::fem::*;

/// The rigid first link: solid circular aluminium, 0.3 m, 20 mm across.
fn rigid_link() -> Link {
    let mut l = Link::uniform(
        0.3,
        Material::thesis_aluminium(),
        Section::SolidCircular,
        2,
        0.02,
    )
    .unwrap();
    l.theory = BeamTheory::Rigid;
    l
}

fn double_link(hub_inertia: f64, elbow: ArmJoint, n: usize, payload: Payload) -> Arm {
    Arm {
        base: ArmBase::Hub {
            hub: Hub {
                inertia_kg_m2: hub_inertia,
                radius_m: 0.015,
            },
            stiffness_nm_per_rad: 0.0,
        },
        links: vec![rigid_link(), thesis_link(n)],
        joints: vec![elbow],
        payload,
    }
}

const FREE: ArmJoint = ArmJoint::Revolute {
    stiffness_nm_per_rad: 0.0,
    mass_kg: 0.0,
    inertia_kg_m2: 0.0,
};

#[test]
fn a_welded_elbow_makes_the_rigid_link_part_of_the_hub() {
    let payload = Payload {
        mass_kg: 0.05,
        ..Payload::default()
    };
    let arm = double_link(0.003, ArmJoint::Rigid, 20, payload);
    let f = arm.modes(&[0.0, 0.0], 3).unwrap().frequencies_hz();
    // The rigid link from r = a to a + L₁ adds ρA((a + L₁)³ − a³)/3 to the hub's inertia
    // and L₁ to its radius.
    let (a, l1) = (0.015_f64, 0.3_f64);
    let r = rigid_link();
    let rho_a = r.element_properties(0).density_kg_m3 * r.element_properties(0).section.area_m2;
    let hub = Hub {
        inertia_kg_m2: 0.003 + rho_a * ((a + l1).powi(3) - a.powi(3)) / 3.0,
        radius_m: a + l1,
    };
    let system = System::new(
        &Model::new(thesis_link(20), Support::Hub { hub, joint: None }, payload).unwrap(),
    )
    .unwrap();
    let expected = solve_modes(&system, 3, &ModalSettings::default())
        .unwrap()
        .elastic_frequencies_hz();
    for (x, e) in f.iter().zip(&expected) {
        assert!(rel(*x, *e) < 1e-14, "{x} vs {e}");
    }
}

#[test]
fn a_free_elbow_leaves_two_rigid_body_modes_out_of_the_elastic_ones() {
    let arm = double_link(0.003, FREE, 8, Payload::default());
    for elbow in [0.0, 0.9] {
        let system = arm.assemble(&[0.0, elbow]).unwrap();
        let f = system.lowest_modes(3).unwrap().eigenvalues;
        // The dense pencil: L⁻¹ K L⁻ᵀ with M = L Lᵀ.
        let m = nalgebra::Cholesky::new(system.dense_mass()).unwrap();
        let li = m
            .l()
            .solve_lower_triangular(&nalgebra::DMatrix::identity(
                system.n_dofs(),
                system.n_dofs(),
            ))
            .unwrap();
        let a = &li * system.dense_stiffness() * li.transpose();
        let mut all: Vec<f64> = nalgebra::SymmetricEigen::new((&a + a.transpose()) * 0.5)
            .eigenvalues
            .iter()
            .copied()
            .collect();
        all.sort_by(f64::total_cmp);
        // Two rigid-body modes, at the dense solve's rounding of 1e-9 of λ₃ at most.
        assert!(
            all[0].abs() < 1e-9 * all[2] && all[1].abs() < 1e-9 * all[2],
            "{all:?}"
        );
        for (x, e) in f.iter().zip(&all[2..]) {
            assert!(rel(*x, *e) < 1e-9, "elbow {elbow}: {x} vs {e}");
        }
    }
}

#[test]
fn a_free_elbow_on_a_heavy_shoulder_is_a_pinned_free_link() {
    // Pinned-free roots of tan βL = tanh βL (seed 001, Table 1 at K_k = 0).
    let roots = [3.926_602_312_047_919, 7.068_582_745_628_732];
    let arm = double_link(1e9, FREE, 100, Payload::default());
    let f = arm.modes(&[0.0, 0.4], 2).unwrap().frequencies_hz();
    let (ei, rho_a) = beam_constants(&thesis_link(1));
    for (x, beta) in f.iter().zip(roots) {
        let e =
            beta * beta / (0.75_f64 * 0.75) * (ei / rho_a).sqrt() / (2.0 * std::f64::consts::PI);
        assert!(rel(*x, e) < 1e-7, "{x} vs {e}");
    }
}

#[test]
fn rigid_links_belong_to_arms() {
    let text = std::fs::read_to_string("problems/thesis-prob3-max-system-f1.toml").unwrap();
    let text = text.replace("elements = 20", "elements = 20\nbeam = \"rigid\"");
    let err = linkopt::spec::Problem::from_toml(&text, "bad.toml")
        .unwrap_err()
        .to_string();
    assert!(
        err.starts_with("bad.toml") && err.contains("link.beam"),
        "{err}"
    );
}

#[test]
fn the_committed_double_link_results_are_what_the_code_produces() {
    use linkopt::app::arm::{optimise, run};
    use linkopt::output::arm::{design_csv, frequencies_csv};
    let p = linkopt::spec::ArmProblem::from_path(std::path::Path::new(
        "problems/rigid-flexible-double-link.toml",
    ))
    .unwrap();
    let dir = std::path::Path::new("results/arm/rigid-flexible-double-link");
    let same = |fresh: Vec<u8>, name: &str| {
        let saved = std::fs::read(dir.join(name)).unwrap();
        assert_eq!(
            String::from_utf8(fresh).unwrap(),
            String::from_utf8(saved).unwrap(),
            "{name}"
        );
    };
    let sweep = run(&p).unwrap();
    same(frequencies_csv(&sweep).unwrap(), "frequencies.csv");
    // Symmetric in the elbow angle; the straight arm's f1 the highest.
    let f1: Vec<f64> = sweep.frequencies_hz.iter().map(|f| f[0]).collect();
    let n = f1.len();
    for i in 0..n {
        assert!(rel(f1[i], f1[n - 1 - i]) < 1e-9);
    }
    assert!(f1.iter().all(|&f| f <= f1[n / 2]));
    let design = optimise(&p).unwrap().unwrap();
    assert_eq!(design.result.status, linkopt::optim::Status::Converged);
    same(design_csv(&design).unwrap(), "design.csv");
    // The flexible link's mass is kept, the rigid link untouched, and the worst f1 over
    // the four elbow angles raised by a quarter.
    assert!(rel(design.arm.links[1].mass_kg(), p.arm.links[1].mass_kg()) < 1e-9);
    assert_eq!(design.arm.links[0], p.arm.links[0]);
    assert!(design.worst_f1_hz > 1.2 * design.reference_worst_f1_hz);
}

#[test]
fn the_chain_coordinates_diagonalise_the_nodal_stiffness() {
    // A free hub, a rigid link and a free elbow: T carries the rigid link's nodes along
    // and K_c has zeros on the two mechanisms' own rotations.
    let system = double_link(0.003, FREE, 8, Payload::default())
        .assemble(&[0.4, -1.1])
        .unwrap();
    let (t, kc) = system.dense_chain();
    let mismatch = chain_mismatch(&t, &system.dense_stiffness(), &kc);
    assert!(mismatch < 1e-12, "{mismatch:e}");
}
