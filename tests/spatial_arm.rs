//! Spatial arms: the frame element against closed-form cantilever bending and torsion, a
//! planar configuration against the planar arm, invariance under a rotation of the whole
//! arm, joint springs between the hinge and the weld, and section-scale gradients against
//! central differences.

mod common;
use common::*;
use linkopt::arm::frame3d::FrameSection;
use linkopt::arm::spatial::{SpatialArm, SpatialJoint, SpatialJointKind, SpatialLink};
use linkopt::arm::{Arm, ArmBase, ArmJoint};
use linkopt::fem::*;
use nalgebra::{Rotation3, Vector3};

const E: f64 = SPATIAL_E;
const G: f64 = SPATIAL_G;
const RHO: f64 = SPATIAL_DENSITY;

fn link(length: f64, n: usize, section: FrameSection, direction: [f64; 3]) -> SpatialLink {
    spatial_link(length, n, section, direction)
}

fn welded(link: usize, axis: [f64; 3]) -> SpatialJoint {
    SpatialJoint {
        link,
        axis,
        kind: SpatialJointKind::Rigid,
    }
}

#[test]
fn a_cantilever_bends_in_both_planes_and_twists_as_in_closed_form() {
    let (b, h, length) = (0.03, 0.02, 1.0);
    let s = rectangle(b, h);
    // 400 elements: the linear torsion element's error is (kh)²/24 = 6.4e-7 there.
    let arm = SpatialArm {
        links: vec![link(length, 400, s, [1.0, 0.0, 0.0])],
        joints: vec![],
        payload: Payload::default(),
    };
    // Bending along y and z up to the fifth root, then torsion at 774 Hz, 8th.
    let f = arm.modes(&[], 8).unwrap().frequencies_hz();
    let bending = |beta: f64, i: f64| {
        beta * beta / (2.0 * std::f64::consts::PI) * (E * i / (RHO * s.area_m2)).sqrt()
            / (length * length)
    };
    // I_z < I_y: the lowest mode bends along y.
    let mut expected = vec![
        bending(1.875_104_068_711_961, s.iz_m4),
        bending(1.875_104_068_711_961, s.iy_m4),
        bending(4.694_091_132_974_175, s.iz_m4),
        bending(4.694_091_132_974_175, s.iy_m4),
        bending(7.854_757_438_237_613, s.iz_m4),
        bending(7.854_757_438_237_613, s.iy_m4),
        bending(10.995_540_734_875_467, s.iz_m4),
        bending(10.995_540_734_875_467, s.iy_m4),
    ];
    let torsion = 1.0 / (4.0 * length) * (G * s.torsion_m4 / (RHO * (s.iy_m4 + s.iz_m4))).sqrt();
    expected.push(torsion);
    expected.sort_by(f64::total_cmp);
    assert!(expected.iter().position(|&e| e == torsion) == Some(7));
    for (a, e) in f.iter().zip(&expected) {
        // Bending converges as h⁴ (measured 3.4e-13 … 4.0e-10 here), the linear torsion
        // element as h² (6.4e-7).
        let bound = if *e == torsion { 2e-6 } else { 1e-9 };
        assert!(rel(*a, *e) < bound, "{a} vs {e}");
    }
}

/// The planar arm of rectangular links whose in-plane modes the spatial arm must have.
fn planar(theory: BeamTheory, n: usize) -> Arm {
    let material = Material {
        youngs_modulus_pa: E,
        density_kg_m3: RHO,
        shear_modulus_pa: Some(G),
    };
    let mut l = Link::uniform(
        0.5,
        material,
        Section::Rectangular { width_m: 0.06 },
        n,
        0.02,
    )
    .unwrap();
    l.theory = theory;
    Arm {
        base: ArmBase::Clamped,
        links: vec![l.clone(), l],
        joints: vec![ArmJoint::Rigid],
        payload: Payload {
            mass_kg: 0.3,
            ..Payload::default()
        },
    }
}

fn spatial(theory: BeamTheory, n: usize) -> SpatialArm {
    // The planar arm's section: b = 0.06 along z, h = 0.02 in the plane.
    let s = rectangle(0.06, 0.02);
    let mut first = link(0.5, n, s, [1.0, 0.0, 0.0]);
    first.theory = theory;
    let second = first.clone();
    SpatialArm {
        links: vec![first, second],
        joints: vec![welded(1, [0.0, 0.0, 1.0])],
        payload: Payload {
            mass_kg: 0.3,
            ..Payload::default()
        },
    }
}

#[test]
fn a_planar_configuration_has_the_planar_arms_modes() {
    for theory in [
        BeamTheory::EulerBernoulli,
        BeamTheory::Timoshenko {
            shear_coefficient: 5.0 / 6.0,
        },
    ] {
        for angle in [0.0, 0.8, -2.1] {
            let expected = planar(theory, 16)
                .modes(&[0.0, angle], 3)
                .unwrap()
                .frequencies_hz();
            // The spatial arm's out-of-plane modes lie between; every in-plane one is there.
            let f = spatial(theory, 16)
                .modes(&[angle], 6)
                .unwrap()
                .frequencies_hz();
            for e in &expected {
                let nearest = f.iter().map(|a| rel(*a, *e)).fold(f64::INFINITY, f64::min);
                assert!(nearest < 1e-14, "{theory:?} at {angle}: {e} not in {f:?}");
            }
        }
    }
}

/// The arm with every direction and axis turned by `r`.
fn turned(arm: &SpatialArm, r: &Rotation3<f64>) -> SpatialArm {
    let t = |v: [f64; 3]| {
        let w = r * Vector3::new(v[0], v[1], v[2]);
        [w[0], w[1], w[2]]
    };
    let mut out = arm.clone();
    for l in &mut out.links {
        l.direction = t(l.direction);
        l.z_axis = t(l.z_axis);
    }
    for j in &mut out.joints {
        j.axis = t(j.axis);
    }
    out
}

/// Seed 004's kind of arm: a waist and a shoulder at the root of link 1, an elbow at
/// link 2's, all sprung.
fn rrr(n: usize, theory: BeamTheory) -> SpatialArm {
    let sprung = |link, axis, scale: f64| SpatialJoint {
        link,
        axis,
        kind: SpatialJointKind::Sprung {
            translational_n_per_m: 3e9 * scale,
            drive_nm_per_rad: 3e6 * scale,
            tilt_nm_per_rad: 3e7 * scale,
            mass_kg: 0.0,
            inertia_kg_m2: 0.0,
        },
    };
    let mut first = link(0.6, n, rectangle(0.04, 0.07), [1.0, 0.0, 0.0]);
    let mut second = link(0.72, n, rectangle(0.035, 0.06), [1.0, 0.0, 0.0]);
    first.theory = theory;
    second.theory = theory;
    SpatialArm {
        links: vec![first, second],
        joints: vec![
            sprung(0, [0.0, 1.0, 0.0], 1.0),
            sprung(0, [0.0, 0.0, 1.0], 1.0),
            sprung(1, [0.0, 0.0, 1.0], 0.5),
        ],
        payload: Payload {
            mass_kg: 2.0,
            inertia_kg_m2: 1e-3,
            offset_m: 0.0,
        },
    }
}

#[test]
fn frequencies_do_not_depend_on_where_the_arm_points() {
    let timoshenko = BeamTheory::Timoshenko {
        shear_coefficient: 5.0 / 6.0,
    };
    let arm = rrr(8, timoshenko);
    let angles = [0.4, -0.3, 1.1];
    let f = arm.modes(&angles, 6).unwrap().frequencies_hz();
    let r = Rotation3::from_euler_angles(0.3, -1.2, 2.0);
    let g = turned(&arm, &r).modes(&angles, 6).unwrap().frequencies_hz();
    for (a, b) in f.iter().zip(&g) {
        assert!(rel(*a, *b) < 1e-14, "{a} vs {b}");
    }
    // The waist turns the whole arm: no change; the elbow's mirror image: no change.
    let waist = arm.modes(&[2.0, -0.3, 1.1], 6).unwrap().frequencies_hz();
    // Mirrored in the plane normal to the waist's axis: the shoulder and elbow turn back.
    let mirror = arm.modes(&[0.4, 0.3, -1.1], 6).unwrap().frequencies_hz();
    for ((a, b), c) in f.iter().zip(&waist).zip(&mirror) {
        assert!(rel(*a, *b) < 1e-14, "waist: {a} vs {b}");
        assert!(rel(*a, *c) < 1e-14, "mirror: {a} vs {c}");
    }
    // The elbow does change them.
    let bent = arm.modes(&[0.4, -0.3, 0.0], 6).unwrap().frequencies_hz();
    assert!(rel(bent[0], f[0]) > 1e-3);
}

#[test]
fn joint_springs_run_from_a_hinge_to_a_weld() {
    let arm = |kind| SpatialArm {
        links: vec![
            link(0.5, 10, rectangle(0.03, 0.02), [1.0, 0.0, 0.0]),
            link(0.5, 10, rectangle(0.03, 0.02), [1.0, 0.0, 0.0]),
        ],
        joints: vec![SpatialJoint {
            link: 1,
            axis: [0.0, 0.0, 1.0],
            kind,
        }],
        payload: Payload {
            mass_kg: 0.5,
            ..Payload::default()
        },
    };
    let angles = [0.7];
    let weld = arm(SpatialJointKind::Rigid)
        .modes(&angles, 4)
        .unwrap()
        .frequencies_hz();
    let sprung = |k: f64| {
        arm(SpatialJointKind::Sprung {
            translational_n_per_m: 1e14,
            drive_nm_per_rad: k,
            tilt_nm_per_rad: 1e12,
            mass_kg: 0.0,
            inertia_kg_m2: 0.0,
        })
        .modes(&angles, 4)
        .unwrap()
        .frequencies_hz()
    };
    let stiff = sprung(1e12);
    for (a, b) in stiff.iter().zip(&weld) {
        assert!(rel(*a, *b) < 1e-5, "stiff joint: {a} vs {b}");
    }
    // A soft drive: the first mode is the payload swinging on the joint spring, ω ∝ √k.
    let (soft, softer) = (sprung(0.04), sprung(0.01));
    assert!(soft[0] < 0.1 * weld[0], "{soft:?} {softer:?} {weld:?}");
    assert!(
        (soft[0] / softer[0] - 2.0).abs() < 1e-4,
        "{}",
        soft[0] / softer[0]
    );
}

#[test]
fn section_scale_gradients_match_central_differences() {
    let timoshenko = BeamTheory::Timoshenko {
        shear_coefficient: 5.0 / 6.0,
    };
    let mut arm = rrr(4, timoshenko);
    for (k, s) in arm.links[0].scales.iter_mut().enumerate() {
        *s = 1.0 + 0.1 * k as f64;
    }
    let angles = [0.2, 0.5, 1.3];
    let system = arm.assemble(&angles).unwrap();
    let modes = system.lowest_modes(3).unwrap();
    for mode in 0..3 {
        let g = system.eigenvalue_gradient(&arm, modes.eigenvalues[mode], &modes.shapes[mode]);
        let mut worst: f64 = 0.0;
        for e in 0..arm.n_elements() {
            let (link, local) = if e < 4 { (0, e) } else { (1, e - 4) };
            let step = 1e-5;
            let at = |d: f64| {
                let mut a = arm.clone();
                a.links[link].scales[local] += d;
                a.modes(&angles, 3).unwrap().eigenvalues[mode]
            };
            let fd = (at(step) - at(-step)) / (2.0 * step);
            worst = worst.max((g[e] - fd).abs() / modes.eigenvalues[mode]);
        }
        assert!(worst < 1e-9, "mode {mode}: {worst}");
    }
}

#[test]
fn bad_spatial_arms_are_refused_by_name() {
    let mut arm = rrr(3, BeamTheory::EulerBernoulli);
    arm.links[1].z_axis = [2.0, 0.0, 0.0];
    let e = arm.modes(&[0.0; 3], 2).unwrap_err().to_string();
    assert!(e.contains("spatial_arm.links[1].z_axis"), "{e}");
    let mut arm = rrr(3, BeamTheory::EulerBernoulli);
    arm.joints.swap(0, 2);
    let e = arm.modes(&[0.0; 3], 2).unwrap_err().to_string();
    assert!(e.contains("spatial_arm.joints[1].link"), "{e}");
    let mut arm = rrr(3, BeamTheory::EulerBernoulli);
    arm.links[0].section.iy_m4 = -1.0;
    let e = arm.modes(&[0.0; 3], 2).unwrap_err().to_string();
    assert!(e.contains("section.iy_m4"), "{e}");
    let e = rrr(3, BeamTheory::EulerBernoulli)
        .modes(&[0.0; 2], 2)
        .unwrap_err()
        .to_string();
    assert!(e.contains("2 joint angles for 3 joints"), "{e}");
}

const RRR: &str = "problems/rrr-spatial-arm.toml";

#[test]
fn the_committed_rrr_arm_results_are_what_the_code_produces() {
    use linkopt::app::arm::{convergence, optimise_spatial, run_spatial};
    use linkopt::output::arm::{convergence_csv, frequencies_csv, spatial_design_csv};
    let p = linkopt::spec::SpatialArmProblem::from_path(std::path::Path::new(RRR)).unwrap();
    let dir = std::path::Path::new("results/arm/rrr-spatial-arm");
    let same = |fresh: Vec<u8>, name: &str| {
        let saved = std::fs::read(dir.join(name)).unwrap();
        assert_eq!(
            String::from_utf8(fresh).unwrap(),
            String::from_utf8(saved).unwrap(),
            "{name}"
        );
    };
    let run = run_spatial(&p, &p.arm).unwrap();
    same(frequencies_csv(&run).unwrap(), "frequencies.csv");
    let study = convergence(&p).unwrap();
    same(convergence_csv(&study).unwrap(), "convergence.csv");
    let design = optimise_spatial(&p).unwrap().unwrap();
    assert_eq!(design.result.status, linkopt::optim::Status::Converged);
    same(spatial_design_csv(&design).unwrap(), "design.csv");
    // The mass is kept and the worst f1 over the five elbow angles rises.
    assert!(rel(design.arm.mass_kg(), p.arm.mass_kg()) < 1e-9);
    assert!(design.worst_f1_hz > 1.5 * design.reference_worst_f1_hz);
    // The paper: "three elements for each link ... are a reasonable choice". Here 3
    // two-node elements per link are within 5.3e-4 of 20 in f1 and f2 and 1.9e-3 in f3 at
    // every elbow angle (measured), converging from above as h².
    let at = |n: usize| &study.iter().find(|(k, _)| *k == n).unwrap().1;
    for (a, b) in at(3).frequencies_hz.iter().zip(&at(20).frequencies_hz) {
        for (k, bound) in [(0, 1e-3), (1, 1e-3), (2, 3e-3)] {
            assert!(
                a[k] > b[k] && rel(a[k], b[k]) < bound,
                "{} vs {}",
                a[k],
                b[k]
            );
        }
    }
    // Straight, the first mode bends out of the plane at 78 Hz (the paper: "about 100 Hz
    // for a small rotation angle"); folding the elbow raises it, symmetric about 180°.
    let f1: Vec<f64> = run.frequencies_hz.iter().map(|f| f[0]).collect();
    assert!((70.0..90.0).contains(&f1[0]), "{}", f1[0]);
    let n = f1.len();
    for i in 0..n {
        assert!(rel(f1[i], f1[n - 1 - i]) < 1e-14);
    }
    assert!(f1[n / 2] > 2.0 * f1[0]);
}

#[test]
fn the_rrr_arms_joint_springs_barely_move_its_frequencies() {
    // The paper's Fig. 6 leaves joint elasticity out; with its joint springs f1 and f2 move
    // by less than 0.5 % at every elbow angle tried.
    let p = linkopt::spec::SpatialArmProblem::from_path(std::path::Path::new(RRR)).unwrap();
    let mut welded = p.arm.clone();
    for j in &mut welded.joints {
        j.kind = SpatialJointKind::Rigid;
    }
    for elbow in [0.0_f64, 60.0, 120.0, 180.0] {
        let angles = [0.0, 0.0, elbow.to_radians()];
        let a = p.arm.modes(&angles, 2).unwrap().frequencies_hz();
        let b = welded.modes(&angles, 2).unwrap().frequencies_hz();
        for k in 0..2 {
            assert!(
                a[k] < b[k] && rel(a[k], b[k]) < 5e-3,
                "{elbow}: {} vs {}",
                a[k],
                b[k]
            );
        }
    }
}

#[test]
fn bad_spatial_arm_files_are_refused_by_field() {
    let text = std::fs::read_to_string(RRR).unwrap();
    assert_edits_refused(
        &text,
        &[
            (
                "area_m2 = 4.48e-3",
                "area_m2 = -4.48e-3",
                "spatial_arm.links[0].section.area_m2",
            ),
            ("link = 2", "link = 3", "spatial_arm.joints[2].link"),
            (
                "drive_stiffness_nm_per_rad = 3.0e10\n",
                "",
                "spatial_arm.joints[0].drive_stiffness_nm_per_rad",
            ),
            ("joint = 3", "joint = 4", "spatial_arm.sweep.joint"),
            (
                "angles_deg = [0.0, 0.0, 0.0]",
                "angles_deg = [0.0, 0.0]",
                "spatial_arm.angles_deg",
            ),
            (
                "[0.0, 0.0, 45.0]",
                "[0.0, 45.0]",
                "spatial_arm.optimise.configurations_deg[1]",
            ),
            (
                "elements = [1, 2",
                "elements = [0, 2",
                "spatial_arm.convergence.elements",
            ),
            (
                "z_axis = [0.0, 0.0, 1.0]",
                "z_axis = [2.0, 0.0, 0.0]",
                "spatial_arm.links[0].z_axis",
            ),
            ("modes = 3", "modes = 3\nmodez = 3", "modez"),
            (
                "shear_coefficient = 0.8333333333333334",
                "shear_coefficient = 1.5",
                "spatial_arm.links[0].shear_coefficient",
            ),
            (
                "theory = \"timoshenko\"",
                "theory = \"rigid\"",
                "spatial_arm.links[0].shear_coefficient",
            ),
        ],
        |t| linkopt::spec::SpatialArmProblem::from_toml(t, "bad.toml"),
    );
}

#[test]
fn free_joints_turn_without_stiffness() {
    // Springs of 1e16 N/m and 1e14 N·m/rad stand in for the planar models' rigid
    // connections (harmless in chain coordinates); their flexibility, not rounding, leaves
    // the differences of up to 1.7e-11 below (1e-9 with 1e13 and 1e11).
    let free = free_spatial_joint;
    // A free waist about Z at the root of one link along X: pinned-free in the X-Y plane
    // (I_z), still clamped out of it by the tilt springs (I_y).
    let (b, h, length) = (0.03, 0.02, 1.0);
    let s = rectangle(b, h);
    let arm = SpatialArm {
        links: vec![link(length, 200, s, [1.0, 0.0, 0.0])],
        joints: vec![free(0, [0.0, 0.0, 1.0])],
        payload: Payload::default(),
    };
    let f = arm.modes(&[0.3], 4).unwrap().frequencies_hz();
    let bending = |beta: f64, i: f64| {
        beta * beta / (2.0 * std::f64::consts::PI) * (E * i / (RHO * s.area_m2)).sqrt()
            / (length * length)
    };
    let mut expected = vec![
        bending(3.926_602_312_047_919, s.iz_m4),
        bending(7.068_582_745_628_732, s.iz_m4),
        bending(1.875_104_068_711_961, s.iy_m4),
        bending(4.694_091_132_974_175, s.iy_m4),
    ];
    expected.sort_by(f64::total_cmp);
    for (a, e) in f.iter().zip(&expected) {
        assert!(rel(*a, *e) < 1e-6, "{a} vs {e}");
    }
    // A free elbow in the plane: the planar arm's modes with a free revolute joint.
    assert_free_elbows_agree(
        spatial(BeamTheory::EulerBernoulli, 16),
        planar(BeamTheory::EulerBernoulli, 16),
        1e-10,
    );
}

/// Both arms with their elbow made free (the spatial one about Z) have the same in-plane
/// modes to `bound`.
fn assert_free_elbows_agree(mut bent: SpatialArm, mut flat: Arm, bound: f64) {
    bent.joints = vec![free_spatial_joint(1, [0.0, 0.0, 1.0])];
    flat.joints = vec![ArmJoint::Revolute {
        stiffness_nm_per_rad: 0.0,
        mass_kg: 0.0,
        inertia_kg_m2: 0.0,
    }];
    for angle in [0.0, 0.8] {
        let expected = flat.modes(&[0.0, angle], 3).unwrap().frequencies_hz();
        let f = bent.modes(&[angle], 6).unwrap().frequencies_hz();
        assert_in_plane(&expected, &f, bound, &format!("free elbow at {angle}"));
    }
}

#[test]
fn the_lightest_rrr_arm_keeps_100_hz() {
    use linkopt::app::arm::optimise_spatial;
    use linkopt::output::arm::{frequencies_csv, spatial_design_csv};
    let p = linkopt::spec::SpatialArmProblem::from_path(std::path::Path::new(
        "problems/rrr-spatial-arm-min-mass.toml",
    ))
    .unwrap();
    let design = optimise_spatial(&p).unwrap().unwrap();
    assert_eq!(design.result.status, linkopt::optim::Status::Converged);
    let dir = std::path::Path::new("results/arm/rrr-spatial-arm-min-mass");
    let saved = std::fs::read_to_string(dir.join("design.csv")).unwrap();
    assert_eq!(
        String::from_utf8(spatial_design_csv(&design).unwrap()).unwrap(),
        saved
    );
    let saved = std::fs::read_to_string(dir.join("optimised_frequencies.csv")).unwrap();
    assert_eq!(
        String::from_utf8(frequencies_csv(&design.sweep).unwrap()).unwrap(),
        saved
    );
    // On the floor at the straight arm, above it over the whole turn of the elbow, at
    // about half the paper's mass (7.21 of 13.92 kg).
    assert!(
        (design.worst_f1_hz - 100.0).abs() < 1e-6,
        "{}",
        design.worst_f1_hz
    );
    let lowest = design
        .sweep
        .frequencies_hz
        .iter()
        .map(|f| f[0])
        .fold(f64::INFINITY, f64::min);
    assert!(lowest > 100.0 - 1e-6, "{lowest}");
    assert!(design.arm.mass_kg() < 0.55 * p.arm.mass_kg());
}

#[test]
fn joint_masses_and_a_hub_match_the_planar_models() {
    // Stiff springs for rigid connections, as in `free_joints_turn_without_stiffness`.
    let sprung = |link, drive: f64, mass_kg: f64, inertia_kg_m2: f64| SpatialJoint {
        link,
        axis: [0.0, 0.0, 1.0],
        kind: SpatialJointKind::Sprung {
            translational_n_per_m: 1e16,
            drive_nm_per_rad: drive,
            tilt_nm_per_rad: 1e14,
            mass_kg,
            inertia_kg_m2,
        },
    };
    // An elbow spring with the joint's mass and inertia: the planar arm's revolute joint.
    let mut bent = spatial(BeamTheory::EulerBernoulli, 16);
    bent.joints = vec![sprung(1, 300.0, 0.4, 2e-3)];
    let mut flat = planar(BeamTheory::EulerBernoulli, 16);
    flat.joints = vec![ArmJoint::Revolute {
        stiffness_nm_per_rad: 300.0,
        mass_kg: 0.4,
        inertia_kg_m2: 2e-3,
    }];
    let expected = flat.modes(&[0.0, 0.6], 3).unwrap().frequencies_hz();
    let f = bent.modes(&[0.6], 6).unwrap().frequencies_hz();
    for e in &expected {
        let nearest = f.iter().map(|a| rel(*a, *e)).fold(f64::INFINITY, f64::min);
        assert!(nearest < 1e-10, "{e} not in {f:?}");
    }
    // A free waist with inertia is a hub: the link's system frequencies in its plane.
    let thesis = thesis_link(100);
    let p = thesis.element_properties(0);
    let d = 0.01_f64;
    let circle = FrameSection {
        area_m2: p.section.area_m2,
        iy_m4: p.section.inertia_m4,
        iz_m4: p.section.inertia_m4,
        torsion_m4: std::f64::consts::PI * d.powi(4) / 32.0,
        fibre_m: None,
    };
    let mut l = link(0.75, 100, circle, [1.0, 0.0, 0.0]);
    l.youngs_modulus_pa = p.youngs_modulus_pa;
    l.density_kg_m3 = p.density_kg_m3;
    let arm = SpatialArm {
        links: vec![l],
        joints: vec![sprung(0, 0.0, 0.0, 0.003)],
        payload: Payload::default(),
    };
    let f = arm.modes(&[0.0], 6).unwrap().frequencies_hz();
    let hub = Hub {
        inertia_kg_m2: 0.003,
        radius_m: 0.0,
    };
    let system = System::new(
        &Model::new(
            thesis,
            Support::Hub { hub, joint: None },
            Payload::default(),
        )
        .unwrap(),
    )
    .unwrap();
    let expected = linkopt::analysis::solve_modes(&system, 2, &Default::default())
        .unwrap()
        .elastic_frequencies_hz();
    for e in &expected {
        let nearest = f.iter().map(|a| rel(*a, *e)).fold(f64::INFINITY, f64::min);
        assert!(nearest < 1e-10, "{e} not in {f:?}");
    }
}

#[test]
fn a_2000_element_spatial_link_keeps_the_single_links_accuracy() {
    // The thesis link (circular, 2000 elements) pointing along a skew direction: its
    // bending frequencies come in pairs equal to the single-link model's, and a tip force
    // across it deflects it by P L³/3EI, both to 1e-12 (measured 2.5e-15 and 1.4e-14 in
    // chain coordinates; solved in global ones, the 400-element cantilever lost 4.5e-8).
    let thesis = thesis_link(2000);
    let p = thesis.element_properties(0);
    let d = 0.01_f64;
    let circle = FrameSection {
        area_m2: p.section.area_m2,
        iy_m4: p.section.inertia_m4,
        iz_m4: p.section.inertia_m4,
        torsion_m4: std::f64::consts::PI * d.powi(4) / 32.0,
        fibre_m: None,
    };
    let direction = [1.0, 2.0, -0.5];
    let mut l = link(0.75, 2000, circle, direction);
    l.youngs_modulus_pa = p.youngs_modulus_pa;
    l.density_kg_m3 = p.density_kg_m3;
    let arm = SpatialArm {
        links: vec![l],
        joints: vec![],
        payload: Payload::default(),
    };
    let f = arm.modes(&[], 4).unwrap().frequencies_hz();
    let system =
        System::new(&Model::new(thesis.clone(), Support::Clamped, Payload::default()).unwrap())
            .unwrap();
    let expected = linkopt::analysis::solve_modes(&system, 2, &Default::default())
        .unwrap()
        .elastic_frequencies_hz();
    for (k, e) in expected.iter().enumerate() {
        for a in &f[2 * k..2 * k + 2] {
            assert!(rel(*a, *e) < 1e-12, "{a} vs {e}");
        }
    }
    // A force across the link: along Z minus its component along the link.
    let axis = nalgebra::Vector3::from(direction).normalize();
    let across = (nalgebra::Vector3::z() - axis * axis.z).normalize() * 2.0;
    let load = linkopt::arm::StaticLoad::tip_force(across.as_slice().to_vec());
    let deflection = arm
        .assemble(&[])
        .unwrap()
        .tip_deflection(&load)
        .unwrap()
        .deflection_m;
    let ei = p.youngs_modulus_pa * p.section.inertia_m4;
    let cantilever = 2.0 * 0.75_f64.powi(3) / (3.0 * ei);
    assert!(
        rel(deflection, cantilever) < 1e-12,
        "{deflection} vs {cantilever}"
    );
}

#[test]
fn the_chain_coordinates_diagonalise_the_nodal_stiffness() {
    // Seed 004's arm layout (waist and shoulder in series, an elbow), bent and turned.
    let arm = rrr(
        4,
        BeamTheory::Timoshenko {
            shear_coefficient: 5.0 / 6.0,
        },
    );
    let system = arm.assemble(&[0.4, -0.3, 1.1]).unwrap();
    let (t, kc) = system.dense_chain();
    let (k, _) = system.dense_pencil();
    let mismatch = chain_mismatch(&t, &k, &kc);
    assert!(mismatch < 1e-12, "{mismatch:e}");
}

/// The spatial arm in its plane with a sprung elbow drive about Z (300 N·m/rad, stiff
/// springs across it) and the planar arm with the same elbow spring.
fn elbow_pair() -> (SpatialArm, Arm) {
    let elbow = SpatialJoint {
        link: 1,
        axis: [0.0, 0.0, 1.0],
        kind: SpatialJointKind::Sprung {
            translational_n_per_m: 1e16,
            drive_nm_per_rad: 300.0,
            tilt_nm_per_rad: 1e14,
            mass_kg: 0.0,
            inertia_kg_m2: 0.0,
        },
    };
    let mut bent = spatial(BeamTheory::EulerBernoulli, 16);
    bent.joints = vec![elbow];
    let mut flat = planar(BeamTheory::EulerBernoulli, 16);
    flat.joints = vec![ArmJoint::Revolute {
        stiffness_nm_per_rad: 300.0,
        mass_kg: 0.0,
        inertia_kg_m2: 0.0,
    }];
    (bent, flat)
}

#[test]
fn a_damped_drive_in_the_plane_damps_as_the_planar_arms_elbow() {
    // The spatial arm in its plane with a sprung elbow about Z and a drive damper against
    // the planar arm with the same elbow spring and damper: every in-plane damped mode
    // (stiff springs stand in for the planar rigid connections, as above).
    let (bent, flat) = elbow_pair();
    let damping = linkopt::arm::damping::ArmDamping {
        joints_nms_per_rad: vec![0.2],
        hub_nms_per_rad: 0.0,
    };
    // Both bases hold the in-plane modes well beyond the three compared (the spatial one
    // also the out-of-plane modes between them), so that the truncation of the basis
    // (1e-8 … 5e-7 in the third mode's ζ with the lowest 7 to 10) does not hide the
    // comparison.
    let mut expected = flat.damped_modes(&damping, &[0.0, 0.6], 12).unwrap();
    expected.natural_hz.truncate(3);
    let f = bent.damped_modes(&[0.2], &[0.6], 24).unwrap();
    let mut worst: (f64, f64) = (0.0, 0.0);
    for (fe, ze) in expected.natural_hz.iter().zip(&expected.damping_ratios) {
        let k = (0..f.natural_hz.len())
            .min_by(|&a, &b| rel(f.natural_hz[a], *fe).total_cmp(&rel(f.natural_hz[b], *fe)))
            .unwrap();
        worst.0 = worst.0.max(rel(f.natural_hz[k], *fe));
        worst.1 = worst.1.max(rel(f.damping_ratios[k], *ze));
    }
    println!("damped drive: f_n {:.1e}, ζ {:.1e}", worst.0, worst.1);
    // Measured: 1.1e-11 and 9.6e-10.
    assert!(worst.0 < 1e-10 && worst.1 < 1e-8, "{worst:?}");
    assert!(expected.damping_ratios[..3].iter().all(|&z| z > 1e-4));
}

#[test]
fn a_spatial_file_with_drive_dampers_writes_its_damping_table() {
    let text = std::fs::read_to_string("problems/rrr-spatial-arm.toml").unwrap();
    let damped = text.replacen(
        "drive_stiffness_nm_per_rad = 1.0e10",
        "drive_stiffness_nm_per_rad = 1.0e10\ndrive_damping_nms_per_rad = 2.0e6",
        1,
    );
    let p = linkopt::spec::SpatialArmProblem::from_toml(&damped, "damped.toml").unwrap();
    let run = linkopt::app::arm::run_spatial(&p, &p.arm).unwrap();
    let damped_modes = run.damped.as_ref().unwrap();
    assert_eq!(damped_modes.len(), run.frequencies_hz.len());
    // The damped modes' natural frequencies stay near the undamped ones; modes the elbow
    // does not turn in stay undamped (to rounding), the one it turns in is damped.
    for (d, f) in damped_modes.iter().zip(&run.frequencies_hz) {
        assert!(
            rel(d.natural_hz[0], f[0]) < 1e-2,
            "{} vs {}",
            d.natural_hz[0],
            f[0]
        );
        assert!(
            d.damping_ratios.iter().all(|&z| z >= -1e-12),
            "{:?}",
            d.damping_ratios
        );
    }
    assert!(damped_modes
        .iter()
        .any(|d| d.damping_ratios.iter().any(|&z| z > 1e-6)));
    let field = "spatial_arm.joints[0].drive_damping_nms_per_rad";
    let bad = text.replacen(
        "kind = \"sprung\"",
        "kind = \"sprung\"\ndrive_damping_nms_per_rad = -1.0",
        1,
    );
    let err = linkopt::spec::SpatialArmProblem::from_toml(&bad, "bad.toml")
        .unwrap_err()
        .to_string();
    assert!(err.contains(field) && err.starts_with("bad.toml"), "{err}");
    // A free waist with a damper (a motor's viscous friction): damped modes without the
    // rigid-body rotation, every one damped no less than zero to rounding (the modes the
    // waist does not turn in: ζ ≥ −4.2e-16 measured over the sweep; −1.0e-10 before the
    // state's positions were balanced).
    let free = text.replacen(
        "drive_stiffness_nm_per_rad = 3.0e10",
        "drive_stiffness_nm_per_rad = 0.0\ndrive_damping_nms_per_rad = 1.0",
        1,
    );
    let p = linkopt::spec::SpatialArmProblem::from_toml(&free, "free.toml").unwrap();
    let run = linkopt::app::arm::run_spatial(&p, &p.arm).unwrap();
    for d in run.damped.as_ref().unwrap() {
        assert!(d.natural_hz.iter().all(|&f| f > 1.0), "{:?}", d.natural_hz);
        assert!(
            d.damping_ratios.iter().all(|&z| z >= -1e-12),
            "{:?} {:?}",
            d.natural_hz,
            d.damping_ratios
        );
    }
}

/// A trapezoidal elbow move of `amplitude_nm` (1 s, 0.4 s torque) on joint `joint`.
fn elbow_move(joint: usize, amplitude_nm: f64) -> linkopt::arm::response::ArmSimulation {
    linkopt::arm::response::ArmSimulation {
        duration_s: 1.0,
        time_step_s: 1e-3,
        output_every: 10,
        input: linkopt::arm::response::ArmInput::JointTorque { joint },
        torque: linkopt::dynamics::TorqueInput::Trapezoidal {
            amplitude_nm,
            duration_s: 0.4,
            rise_fraction: 0.25,
        },
    }
}

/// The largest difference between a planar and a spatial series of tip displacements
/// (X, Y against X, Y, Z: the spatial one out of the plane counts in full).
fn in_plane_difference(planar: &[Vec<f64>], spatial: &[Vec<f64>]) -> f64 {
    planar.iter().zip(spatial).fold(0.0_f64, |worst, (a, b)| {
        worst
            .max((a[0] - b[0]).abs())
            .max((a[1] - b[1]).abs())
            .max(b[2].abs())
    })
}

#[test]
fn an_elbow_move_in_the_plane_moves_as_the_planar_arm() {
    // The spatial arm in its plane, a sprung and damped elbow drive about Z, driven
    // through a trapezoidal move, against the planar arm with the same elbow.
    let (bent, flat) = elbow_pair();
    let damping = linkopt::arm::damping::ArmDamping {
        joints_nms_per_rad: vec![0.2],
        hub_nms_per_rad: 0.0,
    };
    let planar_run = flat
        .simulate(&damping, &[0.0, 0.6], 12, &elbow_move(2, 2.0))
        .unwrap();
    let spatial_run = bent
        .simulate(&[0.2], &[0.6], 24, &elbow_move(1, 2.0))
        .unwrap();
    let peak = planar_run.tip_maxima_m().0;
    let worst = in_plane_difference(&planar_run.tip_m, &spatial_run.tip_m);
    println!(
        "elbow move in the plane: {:.1e} of the peak {peak:.3e} m",
        worst / peak
    );
    // Measured: 1.5e-12.
    assert!(worst < 1e-10 * peak, "{worst:e}");
}

#[test]
fn a_spatial_file_with_a_simulation_writes_its_response() {
    let text = std::fs::read_to_string("problems/rrr-spatial-arm.toml").unwrap();
    let head = &text[..text.find("[spatial_arm.sweep]").unwrap()];
    let file = format!(
        "{head}[spatial_arm.simulation]\nduration_s = 0.2\ntime_step_s = 1.0e-4\njoint = 3\n\
         [spatial_arm.simulation.torque]\nkind = \"bang-bang\"\namplitude_nm = 50.0\nduration_s = 0.05\n"
    );
    let p = linkopt::spec::SpatialArmProblem::from_toml(&file, "move.toml").unwrap();
    let run = linkopt::app::arm::run_spatial(&p, &p.arm).unwrap();
    let files =
        linkopt::output::arm::arm_files::<SpatialArm>(&p.view(), &run, None, |_| unreachable!())
            .unwrap();
    let (_, csv) = files.iter().find(|(n, _)| *n == "response.csv").unwrap();
    let csv = String::from_utf8(csv.clone()).unwrap();
    assert!(
        csv.starts_with("time_s,torque_nm,tip_x_m,tip_y_m,tip_z_m,joint_rotation_rad\n"),
        "{csv:.100}"
    );
    let (all, residual) = run.response.as_ref().unwrap().tip_maxima_m();
    assert!(all > 0.0 && residual > 0.0 && residual <= all);
    let bad = file.replacen("joint = 3", "joint = 4", 1);
    let err = linkopt::spec::SpatialArmProblem::from_toml(&bad, "bad.toml")
        .unwrap_err()
        .to_string();
    assert!(err.contains("spatial_arm.simulation.joint"), "{err}");
}

#[test]
fn a_free_elbow_driven_in_the_plane_moves_as_the_planar_arms() {
    // Both elbows free (no drive spring), no dampers: a trapezoidal elbow torque turns the
    // outer link about the elbow and it rings; the spatial arm in its plane against the
    // planar arm, the tip in the base frame and relative to the elbow's rigid rotation.
    let (mut bent, mut flat) = elbow_pair();
    if let SpatialJointKind::Sprung {
        drive_nm_per_rad, ..
    } = &mut bent.joints[0].kind
    {
        *drive_nm_per_rad = 0.0;
    }
    flat.joints = vec![ArmJoint::Revolute {
        stiffness_nm_per_rad: 0.0,
        mass_kg: 0.0,
        inertia_kg_m2: 0.0,
    }];
    let none = linkopt::arm::damping::ArmDamping {
        joints_nms_per_rad: vec![0.0],
        hub_nms_per_rad: 0.0,
    };
    // The bases differ (the spatial one holds the out-of-plane modes too), and the
    // deflection converges with them: measured 1.0e-4, 2.8e-5, 9.4e-9 and 5.1e-10 of its
    // peak with the lowest 6, 12, 20 and 30 planar modes (twice as many spatial), the
    // tip in the base frame 1.5e-9, 6.8e-11, 9.8e-14 and 9.6e-14.
    let planar_run = flat
        .simulate(&none, &[0.0, 0.6], 20, &elbow_move(2, 0.5))
        .unwrap();
    let spatial_run = bent
        .simulate(&[0.0], &[0.6], 40, &elbow_move(1, 0.5))
        .unwrap();
    let peak = planar_run.tip_maxima_m().0;
    let (deflection_peak, _) = planar_run.relative_maxima_m().unwrap();
    let swept = in_plane_difference(&planar_run.tip_m, &spatial_run.tip_m);
    let relative = in_plane_difference(&planar_run.relative_tip_m, &spatial_run.relative_tip_m);
    println!(
        "free elbow move: {:.1e} of the tip's peak {peak:.3e} m, {:.1e} of the deflection's \
         {deflection_peak:.3e} m",
        swept / peak,
        relative / deflection_peak
    );
    assert!(swept < 1e-11 * peak, "{swept:e}");
    assert!(relative < 1e-7 * deflection_peak, "{relative:e}");
    // The outer link turns far more than it bends.
    assert!(deflection_peak < 0.1 * peak);
}

/// The in-plane frequencies `expected` are among `f` to `bound`.
fn assert_in_plane(expected: &[f64], f: &[f64], bound: f64, what: &str) {
    for e in expected {
        let nearest = f.iter().map(|a| rel(*a, *e)).fold(f64::INFINITY, f64::min);
        assert!(nearest < bound, "{what}: {e} not in {f:?} ({nearest:e})");
    }
}

#[test]
fn a_rigid_link_in_the_plane_has_the_planar_arms_modes() {
    // The first link rigid, welded (clamped base) and on a free elbow.
    let mut flat = planar(BeamTheory::EulerBernoulli, 16);
    flat.links[0].theory = BeamTheory::Rigid;
    let mut bent = spatial(BeamTheory::EulerBernoulli, 16);
    bent.links[0].theory = BeamTheory::Rigid;
    for angle in [0.0, 0.8, -2.1] {
        let expected = flat.modes(&[0.0, angle], 3).unwrap().frequencies_hz();
        let f = bent.modes(&[angle], 6).unwrap().frequencies_hz();
        assert_in_plane(&expected, &f, 1e-13, &format!("welded at {angle}"));
    }
    // A free elbow: the rigid link stands still, the flexible one turns about it. The
    // joint's 1e16 N/m and 1e14 N·m/rad springs stand in for the planar joint's rigid
    // connection: their flexibility leaves 2.0e-10 on the third mode (1724 Hz).
    assert_free_elbows_agree(bent, flat, 5e-10);
}

#[test]
fn a_stiffening_link_tends_to_the_rigid_one() {
    // Both moduli of the first link scaled by s: the frequencies approach the rigid link's
    // as 1/s (the flexible link's compliance), from below.
    let arm = rrr(6, BeamTheory::EulerBernoulli);
    let mut rigid = arm.clone();
    rigid.links[0].theory = BeamTheory::Rigid;
    let angles = [0.2, 0.5, 1.3];
    let target = rigid.modes(&angles, 4).unwrap().frequencies_hz();
    let gap = |s: f64| {
        let mut a = arm.clone();
        a.links[0].youngs_modulus_pa *= s;
        a.links[0].shear_modulus_pa *= s;
        let f = a.modes(&angles, 4).unwrap().frequencies_hz();
        f.iter()
            .zip(&target)
            .map(|(a, t)| {
                assert!(*a <= *t * (1.0 + 1e-12), "{a} above the rigid link's {t}");
                (t - a) / t
            })
            .fold(0.0_f64, f64::max)
    };
    let (g3, g6) = (gap(1e3), gap(1e6));
    assert!(g6 < 1e-5, "{g6:e}");
    let rate = g3 / g6;
    assert!((rate / 1e3 - 1.0).abs() < 0.05, "gap {g3:e} → {g6:e}");
}

#[test]
fn a_rigid_links_section_is_not_designed() {
    use linkopt::arm::design::DesignableArm;
    let timoshenko = BeamTheory::Timoshenko {
        shear_coefficient: 5.0 / 6.0,
    };
    let mut arm = rrr(4, timoshenko);
    arm.links[0].theory = BeamTheory::Rigid;
    let flexible: usize = arm.links[1..].iter().map(|l| l.n_elements()).sum();
    let layout = arm.design_layout(0.5, 2.0).unwrap();
    assert_eq!(layout.lower.len(), flexible);
    let rigid_mass = arm.links[0].mass_kg();
    assert!((DesignableArm::mass_kg(&arm) - (arm.mass_kg() - rigid_mass)).abs() < 1e-15);
    // Gradients of the eigenvalues over the flexible links' scales, against central
    // differences.
    for (k, s) in arm.links[1].scales.iter_mut().enumerate() {
        *s = 1.0 + 0.1 * k as f64;
    }
    let angles = [0.2, 0.5, 1.3];
    let system = arm.assemble(&angles).unwrap();
    let modes = system.lowest_modes(3).unwrap();
    for mode in 0..3 {
        let g = system.eigenvalue_gradient(&arm, modes.eigenvalues[mode], &modes.shapes[mode]);
        assert_eq!(g.len(), flexible);
        let mut worst: f64 = 0.0;
        for (e, ge) in g.iter().enumerate() {
            let step = 1e-5;
            let at = |d: f64| {
                let mut a = arm.clone();
                a.links[1].scales[e] += d;
                a.modes(&angles, 3).unwrap().eigenvalues[mode]
            };
            let fd = (at(step) - at(-step)) / (2.0 * step);
            worst = worst.max((ge - fd).abs() / modes.eigenvalues[mode]);
        }
        assert!(worst < 1e-9, "mode {mode}: {worst}");
    }
}

#[test]
fn small_and_large_solves_agree_with_a_rigid_link() {
    // One element per link: 24 moving DOFs (the rigid link's six do not move), so four
    // modes take the dense solve and two the subspace iteration.
    let mut arm = rrr(1, BeamTheory::EulerBernoulli);
    arm.links[0].theory = BeamTheory::Rigid;
    let angles = [0.2, 0.5, 1.3];
    let dense = arm.modes(&angles, 4).unwrap();
    let subspace = arm.modes(&angles, 2).unwrap();
    for k in 0..2 {
        let (a, b) = (dense.eigenvalues[k], subspace.eigenvalues[k]);
        assert!(rel(a, b) < 1e-12, "mode {k}: {a} against {b}");
    }
    assert!(arm.modes(&angles, 25).is_err());
}

/// A trapezoidal push of `amplitude_n` (1 s, 0.4 s force) on the tip along `direction`.
fn tip_push(direction: &[f64], amplitude_n: f64) -> linkopt::arm::response::ArmSimulation {
    linkopt::arm::response::ArmSimulation {
        input: linkopt::arm::response::ArmInput::TipForce {
            direction: direction.to_vec(),
        },
        ..elbow_move(1, amplitude_n)
    }
}

#[test]
fn a_tip_force_in_the_plane_moves_as_the_planar_arm() {
    let (bent, flat) = elbow_pair();
    let damping = linkopt::arm::damping::ArmDamping {
        joints_nms_per_rad: vec![0.2],
        hub_nms_per_rad: 0.0,
    };
    let planar_run = flat
        .simulate(&damping, &[0.0, 0.6], 12, &tip_push(&[0.6, -0.8], 5.0))
        .unwrap();
    let spatial_run = bent
        .simulate(&[0.2], &[0.6], 24, &tip_push(&[0.6, -0.8, 0.0], 5.0))
        .unwrap();
    let peak = planar_run.tip_maxima_m().0;
    let worst = in_plane_difference(&planar_run.tip_m, &spatial_run.tip_m);
    let along = planar_run
        .joint_rotation_rad
        .iter()
        .zip(&spatial_run.joint_rotation_rad)
        .fold(0.0_f64, |m, (a, b)| m.max((a - b).abs()));
    println!(
        "tip push in the plane: {:.1e} of the peak {peak:.3e} m, along the force {:.1e}",
        worst / peak,
        along / peak
    );
    assert!(worst < 1e-10 * peak, "{worst:e}");
    assert!(along < 1e-10 * peak, "{along:e}");
    // The displacement along the force is the tip's, projected.
    for (tip, a) in planar_run.tip_m.iter().zip(&planar_run.joint_rotation_rad) {
        assert!((0.6 * tip[0] - 0.8 * tip[1] - a).abs() < 1e-15 + 1e-12 * peak);
    }
}
