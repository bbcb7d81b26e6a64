//! The link's modal solver on an arm's pencil (`ArmEigensolver::Shared`) gives the modes of
//! the arm's own solver: planar arms clamped and on a sprung hub, with a rigid link, a free
//! hub (a rigid-body mode) and a spatial arm, eigenvalues to 1e-12 and M-normalised shapes
//! that match up to sign.

use linkopt::arm::eigen::ArmEigensolver;
use linkopt::arm::ArmModes;
use linkopt::spec::{ArmProblem, SpatialArmProblem};
use std::path::Path;

fn agree(own: &ArmModes, shared: &ArmModes, what: &str) {
    assert_eq!(own.eigenvalues.len(), shared.eigenvalues.len(), "{what}");
    for (k, (a, b)) in own.eigenvalues.iter().zip(&shared.eigenvalues).enumerate() {
        let gap = ((a - b) / a).abs();
        assert!(
            gap < 1e-12,
            "{what}: mode {}: {a} against {b} ({gap:.1e})",
            k + 1
        );
    }
    // Shapes: the lowest mode (well separated in every case here) up to sign.
    let (u, v) = (&own.shapes[0], &shared.shapes[0]);
    let scale = u.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
    let same: f64 = u
        .iter()
        .zip(v)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    let opposite: f64 = u
        .iter()
        .zip(v)
        .map(|(a, b)| (a + b).abs())
        .fold(0.0, f64::max);
    assert!(
        same.min(opposite) < 1e-7 * scale,
        "{what}: first shapes differ by {:.1e} of {scale:.1e}",
        same.min(opposite)
    );
}

/// Both solvers on one assembled configuration of any arm kind.
macro_rules! both_agree {
    ($system:expr, $modes:expr, $what:expr) => {{
        let system = $system;
        let own = system.lowest_modes_by($modes, ArmEigensolver::Own).unwrap();
        let shared = system
            .lowest_modes_by($modes, ArmEigensolver::Shared)
            .unwrap();
        agree(&own, &shared, $what);
        shared
    }};
}

fn planar(file: &str, angles_deg: &[&[f64]]) {
    let p = ArmProblem::from_path(Path::new(file)).unwrap();
    for angles in angles_deg {
        let rad: Vec<f64> = angles.iter().map(|a| a.to_radians()).collect();
        both_agree!(
            p.arm.assemble(&rad).unwrap(),
            p.modes,
            &format!("{file} at {angles:?}")
        );
    }
}

#[test]
fn a_clamped_two_link_arm() {
    planar(
        "problems/two-link-arm-square-20mm.toml",
        &[&[0.0, 0.0], &[0.0, 45.0], &[0.0, 135.0]],
    );
}

#[test]
fn a_rigid_link_on_a_flexible_one() {
    planar("problems/rigid-flexible-double-link.toml", &[&[0.0, 30.0]]);
}

#[test]
fn an_arm_on_its_sprung_hub_with_a_sprung_elbow() {
    planar("problems/two-link-arm-elbow-move.toml", &[&[0.0, 60.0]]);
}

#[test]
fn a_spatial_rrr_arm() {
    let p = SpatialArmProblem::from_path(Path::new("problems/rrr-spatial-arm.toml")).unwrap();
    for c in p.configurations().iter().step_by(18) {
        both_agree!(
            p.arm.assemble(c).unwrap(),
            p.modes,
            &format!("rrr arm at {c:?}")
        );
    }
}

#[test]
fn an_arm_on_a_free_hub_keeps_its_rigid_body_mode_out() {
    use linkopt::arm::{Arm, ArmBase, ArmJoint};
    use linkopt::fem::{Hub, Link, Material, Payload, Section};
    let link = Link::uniform(
        0.5,
        Material::thesis_aluminium(),
        Section::SolidCircular,
        8,
        0.012,
    )
    .unwrap();
    let arm = Arm {
        base: ArmBase::Hub {
            hub: Hub {
                inertia_kg_m2: 0.003,
                radius_m: 0.02,
            },
            stiffness_nm_per_rad: 0.0,
        },
        links: vec![link.clone(), link],
        joints: vec![ArmJoint::Revolute {
            stiffness_nm_per_rad: 80.0,
            mass_kg: 0.1,
            inertia_kg_m2: 1e-4,
        }],
        payload: Payload {
            mass_kg: 0.1,
            ..Payload::default()
        },
    };
    let shared = both_agree!(arm.assemble(&[0.2, 0.9]).unwrap(), 4, "free hub");
    assert!(shared.eigenvalues[0] > 1.0, "{:?}", shared.eigenvalues);
}
