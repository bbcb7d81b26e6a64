//! Problems built in Rust code, without a problem file, are the problems the files
//! describe: the same link and formulation give the committed optimum, the same arm and
//! optimisation compare equal.

use linkopt::arm::{Arm, ArmBase, ArmJoint};
use linkopt::fem::{Link, Material, Payload, Section};
use linkopt::spec::{
    ArmOptimise, ArmProblem, ConfigurationKind, HubSpec, LinkSpec, MassKind, MaterialSpec,
    ObjectiveKind, OptimiseSpec, ProblemFile,
};
use std::path::Path;

fn prob2_in_code() -> ProblemFile {
    let mut file = ProblemFile::new(LinkSpec::solid_circular(
        0.75,
        20,
        0.010,
        MaterialSpec::new(71.1e9, 2710.0),
    ));
    file.hub = Some(HubSpec {
        inertia_kg_m2: 0.003,
        radius_m: 0.015,
    });
    file.optimise = Some(OptimiseSpec {
        objective: Some(ObjectiveKind::MaxFrequency),
        configuration: Some(ConfigurationKind::Beam),
        mode: Some(1),
        payload_ratio: Some(0.0),
        mass: Some(MassKind::Equal),
        mass_factor: Some(1.0),
        lower_bound_ratio: Some(0.2),
        upper_bound_ratio: Some(3.0),
        ..OptimiseSpec::default()
    });
    file
}

#[test]
fn a_link_built_in_code_reaches_the_committed_prob2_optimum() {
    let problem = prob2_in_code().into_problem("prob-II in code").unwrap();
    let design = linkopt::app::optimise::optimise(&problem, None, &mut |_| {}).unwrap();
    let summary = design.summary(&problem);
    let text = std::fs::read_to_string("results/thesis-prob2-max-beam-f1/summary.json").unwrap();
    let committed: serde_json::Value = serde_json::from_str(&text).unwrap();
    let objective = committed["objective"].as_f64().unwrap();
    assert_eq!(summary.status, linkopt::optim::Status::Converged);
    assert!(
        ((summary.objective - objective) / objective).abs() < 1e-9,
        "{} against the committed {objective}",
        summary.objective
    );
    assert_eq!(
        summary.iterations as u64,
        committed["iterations"].as_u64().unwrap()
    );
    let committed_design = committed["design_m"].as_array().unwrap();
    for (x, c) in summary.design_m.iter().zip(committed_design) {
        assert!((x - c.as_f64().unwrap()).abs() < 1e-6 * 0.010);
    }
}

#[test]
fn a_link_built_in_code_is_refused_as_its_file_would_be() {
    let mut file = prob2_in_code();
    file.link.section.diameter_m = Some(-0.01);
    let e = file.into_problem("bad link").unwrap_err().to_string();
    assert!(e.contains("bad link"), "{e}");
    assert!(e.contains("diameter_m"), "{e}");
}

#[test]
fn an_arm_built_in_code_is_the_arm_of_its_file() {
    let aluminium = Material {
        youngs_modulus_pa: 71.1e9,
        density_kg_m3: 2715.0,
        shear_modulus_pa: None,
    };
    let link = Link::uniform(
        1.0,
        aluminium,
        Section::Rectangular { width_m: 0.02 },
        50,
        0.02,
    )
    .unwrap();
    let arm = Arm {
        base: ArmBase::Clamped,
        links: vec![link.clone(), link],
        joints: vec![ArmJoint::Rigid],
        payload: Payload {
            mass_kg: 5.0,
            ..Payload::default()
        },
    };
    let configurations: Vec<Vec<f64>> = [0.0, 45.0, 90.0, 135.0]
        .iter()
        .map(|&a| vec![0.0, a])
        .collect();
    let in_code = ArmProblem::new("two-link arm in code", arm)
        .unwrap()
        .with_optimise(ArmOptimise::max_worst_f1(&configurations));
    let file = ArmProblem::from_path(Path::new("problems/two-link-arm-square-20mm.toml")).unwrap();
    assert_eq!(in_code.arm, file.arm);
    assert_eq!(in_code.optimise, file.optimise);
    assert_eq!(in_code.angles_deg, file.angles_deg);
    assert_eq!(in_code.modes, file.modes);
}

#[test]
fn an_arm_that_cannot_be_built_is_refused_with_its_name() {
    let aluminium = Material {
        youngs_modulus_pa: 71.1e9,
        density_kg_m3: 2715.0,
        shear_modulus_pa: None,
    };
    let link = Link::uniform(1.0, aluminium, Section::SolidCircular, 10, 0.02).unwrap();
    // Two links need one joint between them.
    let arm = Arm {
        base: ArmBase::Clamped,
        links: vec![link.clone(), link],
        joints: vec![],
        payload: Payload::default(),
    };
    let e = ArmProblem::new("jointless", arm).unwrap_err().to_string();
    assert!(e.contains("jointless"), "{e}");
}
