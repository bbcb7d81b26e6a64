//! Planar arms of several links: one link equals the single-link model, collinear links
//! joined rigidly equal one link of the summed length, joint springs between the pinned
//! and welded limits, invariance under a rigid rotation of the whole arm, mirror symmetry
//! of the configuration dependence, and a deterministic parallel configuration sweep.

mod common;
use common::*;
use linkopt::analysis::{solve_modes, ModalSettings};
use linkopt::arm::{Arm, ArmBase, ArmJoint};
use linkopt::fem::*;

fn clamped_arm(links: Vec<Link>, joints: Vec<ArmJoint>, payload: Payload) -> Arm {
    Arm {
        base: ArmBase::Clamped,
        links,
        joints,
        payload,
    }
}

/// Elastic frequencies (Hz) of the single-link model.
fn single_link(link: Link, support: Support, payload: Payload, count: usize) -> Vec<f64> {
    let system = System::new(&Model::new(link, support, payload).unwrap()).unwrap();
    solve_modes(&system, count, &ModalSettings::default())
        .unwrap()
        .elastic_frequencies_hz()
}

#[test]
fn one_link_equals_the_single_link_model() {
    let link = thesis_link(20);
    let payload = Payload {
        mass_kg: 0.2 * link.mass_kg(),
        ..Payload::default()
    };
    let expected = single_link(link.clone(), Support::Clamped, payload, 4);
    for angle in [0.0, 0.7, -2.0] {
        let arm = clamped_arm(vec![link.clone()], vec![], payload);
        let f = arm.modes(&[angle], 4).unwrap().frequencies_hz();
        for (a, b) in f.iter().zip(&expected) {
            assert!(rel(*a, *b) < 1e-14, "angle {angle}: {a} vs {b}");
        }
    }
    // On a hub held by a joint spring (seed 001's flexible joint, the hub's radius and
    // inertia included).
    let joint = Joint {
        stiffness_nm_per_rad: 300.0,
        rotor: Rotor::Fixed,
    };
    let expected = single_link(
        link.clone(),
        Support::Hub {
            hub: thesis_hub(),
            joint: Some(joint),
        },
        payload,
        4,
    );
    let arm = Arm {
        base: ArmBase::Hub {
            hub: thesis_hub(),
            stiffness_nm_per_rad: 300.0,
        },
        links: vec![link],
        joints: vec![],
        payload,
    };
    let f = arm.modes(&[0.4], 4).unwrap().frequencies_hz();
    for (a, b) in f.iter().zip(&expected) {
        assert!(rel(*a, *b) < 1e-14, "hub: {a} vs {b}");
    }
}

#[test]
fn collinear_links_joined_rigidly_are_one_link() {
    let whole = thesis_link(20);
    let half = Link::uniform(
        0.375,
        Material::thesis_aluminium(),
        Section::SolidCircular,
        10,
        0.01,
    )
    .unwrap();
    let payload = Payload {
        mass_kg: 0.05,
        ..Payload::default()
    };
    let one = clamped_arm(vec![whole], vec![], payload)
        .modes(&[0.3], 6)
        .unwrap()
        .frequencies_hz();
    let two = clamped_arm(vec![half.clone(), half], vec![ArmJoint::Rigid], payload)
        .modes(&[0.3, 0.0], 6)
        .unwrap()
        .frequencies_hz();
    for (a, b) in one.iter().zip(&two) {
        assert!(rel(*a, *b) < 1e-14, "{a} vs {b}");
    }
}

fn two_link(k: Option<f64>) -> Arm {
    let link = Link::uniform(
        0.5,
        Material::thesis_aluminium(),
        Section::SolidCircular,
        12,
        0.01,
    )
    .unwrap();
    clamped_arm(
        vec![link.clone(), link],
        vec![match k {
            Some(k) => ArmJoint::Revolute {
                stiffness_nm_per_rad: k,
                mass_kg: 0.0,
                inertia_kg_m2: 0.0,
            },
            None => ArmJoint::Rigid,
        }],
        Payload {
            mass_kg: 0.1,
            ..Payload::default()
        },
    )
}

#[test]
fn joint_stiffness_runs_from_a_soft_hinge_to_a_weld() {
    let angles = [0.2, 0.9];
    let rigid = two_link(None).modes(&angles, 3).unwrap().frequencies_hz();
    let mut previous = vec![0.0; 3];
    for k in [1e-2, 1.0, 1e2, 1e4, 1e6, 1e9] {
        let f = two_link(Some(k))
            .modes(&angles, 3)
            .unwrap()
            .frequencies_hz();
        for m in 0..3 {
            // Stiffer joints raise every frequency, never beyond the welded arm's.
            assert!(
                f[m] > previous[m],
                "k = {k}, mode {}: {} after {}",
                m + 1,
                f[m],
                previous[m]
            );
            assert!(
                f[m] <= rigid[m] * (1.0 + 1e-12),
                "k = {k}: {} above {}",
                f[m],
                rigid[m]
            );
        }
        previous = f;
    }
    // A very stiff joint is the weld to O(1/k).
    for m in 0..3 {
        assert!(
            rel(previous[m], rigid[m]) < 1e-6,
            "{} vs {}",
            previous[m],
            rigid[m]
        );
    }
    // A very soft joint leaves the second link swinging on a hinge: its first frequency
    // falls like √k.
    let f1 = two_link(Some(1e-2))
        .modes(&angles, 1)
        .unwrap()
        .frequencies_hz()[0];
    let f2 = two_link(Some(4e-2))
        .modes(&angles, 1)
        .unwrap()
        .frequencies_hz()[0];
    assert!((f2 / f1 - 2.0).abs() < 1e-3, "{}", f2 / f1);
}

#[test]
fn frequencies_depend_on_the_joint_angles_only() {
    let arm = two_link(Some(50.0));
    let base = arm.modes(&[0.0, 0.8], 4).unwrap().frequencies_hz();
    // A rigid rotation of the whole arm changes nothing.
    let turned = arm.modes(&[1.3, 0.8], 4).unwrap().frequencies_hz();
    // The mirror configuration has the same frequencies.
    let mirrored = arm.modes(&[0.0, -0.8], 4).unwrap().frequencies_hz();
    // In chain coordinates the base angle enters only through M: both hold to rounding.
    for m in 0..4 {
        assert!(
            rel(turned[m], base[m]) < 1e-14,
            "{} vs {}",
            turned[m],
            base[m]
        );
        assert!(
            rel(mirrored[m], base[m]) < 1e-14,
            "{} vs {}",
            mirrored[m],
            base[m]
        );
    }
    // The joint angle couples bending and axial motion: the frequencies change with it.
    let straight = arm.modes(&[0.0, 0.0], 4).unwrap().frequencies_hz();
    assert!(
        rel(straight[0], base[0]) > 1e-3,
        "{} vs {}",
        straight[0],
        base[0]
    );
}

#[test]
fn the_configuration_sweep_is_deterministic_and_ordered() {
    let arm = two_link(Some(50.0));
    let configurations: Vec<Vec<f64>> = (0..24)
        .map(|i| vec![0.0, -1.5 + 3.0 * i as f64 / 23.0])
        .collect();
    let parallel = arm.configuration_sweep(&configurations, 3).unwrap();
    let one_thread = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap()
        .install(|| arm.configuration_sweep(&configurations, 3).unwrap());
    assert_eq!(parallel, one_thread);
    for (angles, f) in configurations.iter().zip(&parallel) {
        let own = arm.modes(angles, 3).unwrap().frequencies_hz();
        assert_eq!(&own, f);
    }
}

#[test]
fn bad_arms_are_refused_by_name() {
    let mut arm = two_link(Some(50.0));
    arm.joints.clear();
    let msg = arm.modes(&[0.0, 0.0], 2).unwrap_err().to_string();
    assert!(msg.contains("arm.joints"), "{msg}");
    let arm = two_link(Some(-1.0));
    let msg = arm.modes(&[0.0, 0.0], 2).unwrap_err().to_string();
    assert!(msg.contains("arm.joints[0].stiffness_nm_per_rad"), "{msg}");
    let msg = two_link(Some(1.0))
        .modes(&[0.0], 2)
        .unwrap_err()
        .to_string();
    assert!(msg.contains("configuration"), "{msg}");
    let msg = two_link(Some(1.0))
        .modes(&[0.0, f64::NAN], 2)
        .unwrap_err()
        .to_string();
    assert!(msg.contains("configuration"), "{msg}");
}

#[test]
fn a_straight_two_link_arm_equals_the_single_link_of_its_length() {
    // Seed 002's arm at zero elbow angle: 2 × 50 welded elements against the 100-element
    // link of 2 m, to rounding (the chain coordinates of both, see src/arm).
    let p = linkopt::spec::ArmProblem::from_path(std::path::Path::new(
        "problems/two-link-arm-square-20mm.toml",
    ))
    .unwrap();
    let arm = p.arm.modes(&[0.0, 0.0], 4).unwrap().frequencies_hz();
    let first = &p.arm.links[0];
    let link = Link::uniform(2.0, first.material, first.section, 100, 0.02).unwrap();
    let expected = single_link(link, Support::Clamped, p.arm.payload, 4);
    for (a, b) in arm.iter().zip(&expected) {
        assert!(rel(*a, *b) < 1e-14, "{a} vs {b}");
    }
}

#[test]
fn the_committed_arm_sweep_is_what_the_code_produces() {
    let p = linkopt::spec::ArmProblem::from_path(std::path::Path::new(
        "problems/two-link-arm-square-20mm.toml",
    ))
    .unwrap();
    let run = linkopt::app::arm::run(&p).unwrap();
    let fresh = linkopt::output::arm::frequencies_csv(&run).unwrap();
    let saved = std::fs::read("results/arm/two-link-arm-square-20mm/frequencies.csv").unwrap();
    assert_eq!(
        String::from_utf8(fresh).unwrap(),
        String::from_utf8(saved).unwrap()
    );
    // The elbow angle changes f1 by a factor 1.94 over ±150° (straight arm lowest).
    let f1: Vec<f64> = run.frequencies_hz.iter().map(|f| f[0]).collect();
    let (lo, hi) = f1
        .iter()
        .fold((f64::INFINITY, 0.0_f64), |(l, h), &v| (l.min(v), h.max(v)));
    assert!(hi / lo > 1.5, "{lo} … {hi}");
    let straight = run
        .configurations_deg
        .iter()
        .position(|c| c[1].abs() < 1e-9)
        .unwrap();
    assert_eq!(f1[straight], lo);
    // The optimised arm: converged, its worst f1 over the four elbow angles raised, its
    // committed design what the code produces.
    let design = linkopt::app::arm::optimise(&p).unwrap().unwrap();
    assert_eq!(design.result.status, linkopt::optim::Status::Converged);
    assert!(design.worst_f1_hz > 1.3 * design.reference_worst_f1_hz);
    let fresh = linkopt::output::arm::design_csv(&design).unwrap();
    let saved = std::fs::read("results/arm/two-link-arm-square-20mm/design.csv").unwrap();
    assert_eq!(
        String::from_utf8(fresh).unwrap(),
        String::from_utf8(saved).unwrap()
    );
}

#[test]
fn bad_arm_files_are_refused_by_field() {
    assert_arm_edits_refused(
        "problems/two-link-arm-square-20mm.toml",
        &[
            (
                "kind = \"rigid\"",
                "kind = \"revolute\"",
                "arm.joints[0].stiffness_nm_per_rad",
            ),
            ("joint = 2", "joint = 3", "arm.sweep.joint"),
            ("samples = 101", "samples = 1", "arm.sweep.samples"),
            (
                "angles_deg = [0.0, 0.0]",
                "angles_deg = [0.0]",
                "arm.angles_deg",
            ),
            ("base = \"clamped\"", "base = \"hub\"", "arm.hub"),
            (
                "length_m = 1.0\nelements = 50",
                "length_m = -1.0\nelements = 50",
                "arm.links[0].length_m",
            ),
            ("mass_kg = 5.0", "mass_kg = -5.0", "arm.payload.mass_kg"),
            ("modes = 4", "modes = 4\nmodez = 3", "modez"),
            (
                "mass_factor = 1.0",
                "mass_factor = 1.0\npayloads_kg = [1.0, -2.0]",
                "arm.optimise.payloads_kg[1]",
            ),
            (
                "mass_factor = 1.0",
                "mass_factor = 1.0\npayloads_kg = []",
                "arm.optimise.payloads_kg",
            ),
            (
                "[0.0, 135.0]]",
                "[0.0]]",
                "arm.optimise.configurations_deg[3]",
            ),
        ],
    );
}

/// A coarse version of seed 002's arm for the design tests (2 × 8 elements).
fn coarse_arm() -> Arm {
    let link = Link::uniform(
        1.0,
        Material {
            youngs_modulus_pa: 71.1e9,
            density_kg_m3: 2715.0,
            shear_modulus_pa: None,
        },
        Section::Rectangular { width_m: 0.02 },
        8,
        0.02,
    )
    .unwrap();
    clamped_arm(
        vec![link.clone(), link],
        vec![ArmJoint::Rigid],
        Payload {
            mass_kg: 5.0,
            ..Payload::default()
        },
    )
}

#[test]
fn arm_design_gradients_match_central_differences() {
    use linkopt::arm::design::ArmDesignProblem;
    use linkopt::optim::NlpProblem;
    let configurations = vec![vec![0.0, 0.0], vec![0.0, 1.2]];
    let mut p = ArmDesignProblem::new(coarse_arm(), configurations, 1.0, 0.2, 3.0).unwrap();
    let mut x = p.start_point().unwrap();
    for (i, v) in x.iter_mut().enumerate().take(16) {
        *v *= 1.0 + 0.1 * ((i * 7 % 5) as f64 - 2.0) / 2.0;
    }
    let g = p.gradients(&x).unwrap();
    let m = g.jacobian.len();
    // Steps of 1e-5: the eigenvalues carry rounding of about 1e-15 relative (chain
    // coordinates, see src/arm), which the step amplifies to 1e-10; the truncation error
    // is of the order of the step squared.
    let mut worst: f64 = 0.0;
    for j in 0..16 {
        let h = 1e-5 * x[j];
        let mut xp = x.clone();
        xp[j] += h;
        let plus = p.values(&xp).unwrap();
        xp[j] -= 2.0 * h;
        let minus = p.values(&xp).unwrap();
        for i in 0..m {
            let fd = (plus.constraints[i] - minus.constraints[i]) / (2.0 * h);
            let scale = g.jacobian[i].iter().fold(0.0_f64, |a, v| a.max(v.abs()));
            worst = worst.max((fd - g.jacobian[i][j]).abs() / scale);
            assert!(
                (fd - g.jacobian[i][j]).abs() <= 1e-8 * scale,
                "row {i}, variable {j}: {} vs {fd}",
                g.jacobian[i][j]
            );
        }
    }
    println!("largest gradient error {worst:.1e} of each row's largest entry");
}

#[test]
fn minimum_mass_designs_keep_the_frequency_floor() {
    use linkopt::arm::design::ArmDesignProblem;
    use linkopt::optim::{NlpProblem, Optimizer, Sqp, SqpSettings, Status};
    let configurations = vec![vec![0.0, 0.0], vec![0.0, 1.2]];
    let reference = coarse_arm();
    let mut p = ArmDesignProblem::new(reference.clone(), configurations, 1.0, 0.2, 3.0)
        .unwrap()
        .with_frequency_floor(1.0)
        .unwrap();
    let x0 = p.start_point().unwrap();
    assert_eq!(x0.len(), 16);
    // The rows: mass over the reference mass, then 1 − √λ_k/ω_min per case and mode,
    // against central differences at a perturbed design.
    let x: Vec<f64> = (0..16)
        .map(|i| 1.0 + 0.1 * ((i * 7 % 5) as f64 - 2.0) / 2.0)
        .collect();
    let g = p.gradients(&x).unwrap();
    for j in 0..16 {
        let h = 1e-4 * x[j];
        let mut xp = x.clone();
        xp[j] += h;
        let plus = p.values(&xp).unwrap();
        xp[j] -= 2.0 * h;
        let minus = p.values(&xp).unwrap();
        let fd = (plus.objective - minus.objective) / (2.0 * h);
        assert!((fd - g.objective[j]).abs() <= 1e-9 * g.objective[j].abs());
        for (i, row) in g.jacobian.iter().enumerate() {
            let fd = (plus.constraints[i] - minus.constraints[i]) / (2.0 * h);
            let scale = row.iter().fold(0.0_f64, |a, v| a.max(v.abs()));
            assert!((fd - row[j]).abs() <= 1e-5 * scale, "row {i}, variable {j}");
        }
    }
    // The reference's worst f1 is 1.278 Hz: a 1 Hz floor lets the links lose mass, and
    // the optimum sits on the floor.
    let before = p.worst_f1_hz(&x0).unwrap();
    let result = Sqp::new(SqpSettings::default())
        .minimise(&mut p, &x0, &mut |_| {})
        .unwrap();
    assert_eq!(result.status, Status::Converged);
    let after = p.worst_f1_hz(&result.x).unwrap();
    assert!(before > 1.27, "{before}");
    assert!((after - 1.0).abs() < 1e-6, "{after}");
    let mass = p.mass_kg(&result.x);
    let reference_mass: f64 = reference.links.iter().map(|l| l.mass_kg()).sum();
    assert!(mass < 0.8 * reference_mass, "{mass} of {reference_mass}");
}

#[test]
fn optimising_for_the_worst_configuration_raises_it() {
    use linkopt::arm::design::ArmDesignProblem;
    use linkopt::optim::{Optimizer, Sqp, SqpSettings, Status};
    let configurations: Vec<Vec<f64>> = [0.0_f64, 45.0, 90.0, 135.0]
        .iter()
        .map(|a| vec![0.0, a.to_radians()])
        .collect();
    let mut p = ArmDesignProblem::new(coarse_arm(), configurations, 1.0, 0.2, 3.0).unwrap();
    let x0 = p.start_point().unwrap();
    let before = p.worst_f1_hz(&x0[..16]).unwrap();
    let result = Sqp::new(SqpSettings::default())
        .minimise(&mut p, &x0, &mut |_| {})
        .unwrap();
    assert_eq!(result.status, Status::Converged, "{:?}", result.kkt);
    let after = p.worst_f1_hz(&result.x[..16]).unwrap();
    assert!(after > 1.2 * before, "{before} -> {after}");
    // The mass is the reference arm's.
    let arm = p.arm_at(&result.x[..16]).unwrap();
    let mass: f64 = arm.links.iter().map(|l| l.mass_kg()).sum();
    let reference: f64 = coarse_arm().links.iter().map(|l| l.mass_kg()).sum();
    assert!(
        (mass - reference).abs() < 1e-12 * reference,
        "{mass} vs {reference}"
    );
}

#[test]
fn one_link_on_a_free_hub_has_the_system_frequencies() {
    // The thesis' system configuration: the link on a freely turning hub (one rigid-body
    // mode, kept out of the reported frequencies).
    let link = thesis_link(20);
    let payload = Payload {
        mass_kg: 0.05 * link.mass_kg(),
        ..Payload::default()
    };
    let expected = single_link(
        link.clone(),
        Support::Hub {
            hub: thesis_hub(),
            joint: None,
        },
        payload,
        4,
    );
    let arm = Arm {
        base: ArmBase::Hub {
            hub: thesis_hub(),
            stiffness_nm_per_rad: 0.0,
        },
        links: vec![link.clone()],
        joints: vec![],
        payload,
    };
    for angle in [0.0, 0.9] {
        let f = arm.modes(&[angle], 4).unwrap().frequencies_hz();
        for (a, b) in f.iter().zip(&expected) {
            assert!(rel(*a, *b) < 1e-14, "angle {angle}: {a} vs {b}");
        }
    }
    // Two links on a free hub, elbow bent: still no zero frequency among the reported.
    let half = Link::uniform(
        0.375,
        Material::thesis_aluminium(),
        Section::SolidCircular,
        10,
        0.01,
    )
    .unwrap();
    let two = Arm {
        base: ArmBase::Hub {
            hub: thesis_hub(),
            stiffness_nm_per_rad: 0.0,
        },
        links: vec![half.clone(), half],
        joints: vec![ArmJoint::Revolute {
            stiffness_nm_per_rad: 20.0,
            mass_kg: 0.0,
            inertia_kg_m2: 0.0,
        }],
        payload,
    };
    let f = two.modes(&[0.3, 1.0], 3).unwrap().frequencies_hz();
    assert!(f[0] > 0.1, "{f:?}");
}

/// Seed 000's three-link arm in dimensional form: a sprung hub, two flexible joints with
/// mass and inertia, a payload; `scale` multiplies one parameter.
fn three_link(parameter: &str, scale: f64) -> Arm {
    let s = |name: &str| if name == parameter { scale } else { 1.0 };
    let link = |e_scale: f64, rho_scale: f64| {
        let mut m = Material::thesis_aluminium();
        m.youngs_modulus_pa *= e_scale;
        m.density_kg_m3 *= rho_scale;
        Link::uniform(0.5, m, Section::SolidCircular, 10, 0.01).unwrap()
    };
    let joint = ArmJoint::Revolute {
        stiffness_nm_per_rad: 50.0 * s("joint stiffness"),
        mass_kg: 0.1 * s("joint mass"),
        inertia_kg_m2: 1e-4 * s("joint inertia"),
    };
    Arm {
        base: ArmBase::Hub {
            hub: Hub {
                inertia_kg_m2: 0.01,
                radius_m: 0.02,
            },
            stiffness_nm_per_rad: 50.0,
        },
        links: vec![
            link(1.0, 1.0),
            link(s("flexural rigidity"), s("mass density")),
            link(s("flexural rigidity"), s("mass density")),
        ],
        joints: vec![joint, joint],
        payload: Payload {
            mass_kg: 0.1 * s("payload"),
            ..Payload::default()
        },
    }
}

#[test]
fn seed_000_three_link_trends() {
    // Seed 000 (section 5.3 a): the eigenfrequencies fall as the payload, the joint
    // inertias, the links' mass density and the joint masses grow, and rise with the
    // links' flexural rigidity and the joint stiffness. Its figures show mode shapes and
    // responses rather than frequency values, so the trends are what is reproduced: each
    // parameter doubled (links 2 and 3 for rigidity and density), first four frequencies,
    // in a bent configuration.
    let angles = [0.2, 0.6, -0.4];
    let base = three_link("", 1.0)
        .modes(&angles, 4)
        .unwrap()
        .frequencies_hz();
    for (parameter, rises) in [
        ("payload", false),
        ("joint inertia", false),
        ("mass density", false),
        ("joint mass", false),
        ("flexural rigidity", true),
        ("joint stiffness", true),
    ] {
        let f = three_link(parameter, 2.0)
            .modes(&angles, 4)
            .unwrap()
            .frequencies_hz();
        for k in 0..4 {
            let change = f[k] / base[k] - 1.0;
            assert!(
                if rises { change > 1e-6 } else { change < -1e-6 },
                "{parameter} doubled: f{} {} -> {} ({change:+.2e})",
                k + 1,
                base[k],
                f[k]
            );
        }
    }
}

#[test]
fn the_worst_case_covers_payloads_too() {
    use linkopt::arm::design::ArmDesignProblem;
    use linkopt::optim::{Optimizer, Sqp, SqpSettings, Status};
    let configurations = vec![vec![0.0, 0.0], vec![0.0, 1.5]];
    let payload = |mass_kg: f64| Payload {
        mass_kg,
        ..Payload::default()
    };
    let both = ArmDesignProblem::new(coarse_arm(), configurations.clone(), 1.0, 0.2, 3.0)
        .unwrap()
        .with_payloads(vec![payload(0.0), payload(5.0)]);
    let mut p = both.unwrap();
    let x0 = p.start_point().unwrap();
    // The worst case over both payloads is the heavy one's.
    let heavy = ArmDesignProblem::new(coarse_arm(), configurations, 1.0, 0.2, 3.0)
        .unwrap()
        .worst_f1_hz(&[1.0; 16])
        .unwrap();
    assert!((p.worst_f1_hz(&[1.0; 16]).unwrap() - heavy).abs() < 1e-12 * heavy);
    let result = Sqp::new(SqpSettings::default())
        .minimise(&mut p, &x0, &mut |_| {})
        .unwrap();
    assert_eq!(result.status, Status::Converged, "{:?}", result.kkt);
    assert!(p.worst_f1_hz(&result.x[..16]).unwrap() > 1.2 * heavy);
    // 2 configurations × 2 payloads × 2 modes bound rows, after the mass row.
    assert_eq!(result.constraints.len(), 1 + 8);
}

#[test]
fn a_2000_element_arm_keeps_the_single_links_accuracy() {
    // The chain-coordinate accuracy at a fine mesh: a one-link arm of 2000 elements
    // pointing anywhere against the single-link model (its own chain coordinates), and its
    // static tip deflection under a tip force across it against P L³/3EI (Hermite elements
    // are exact at the nodes), both to 1e-12 (measured: 2.2e-15 and 6.1e-14).
    let link = thesis_link(2000);
    let payload = Payload {
        mass_kg: 0.2 * link.mass_kg(),
        ..Payload::default()
    };
    let expected = single_link(link.clone(), Support::Clamped, payload, 3);
    let arm = clamped_arm(vec![link.clone()], vec![], payload);
    let p = link.element_properties(0);
    let ei = p.youngs_modulus_pa * p.section.inertia_m4;
    let cantilever = 1.5 * link.length_m().powi(3) / (3.0 * ei);
    for angle in [0.0, 0.7, -2.3] {
        let f = arm.modes(&[angle], 3).unwrap().frequencies_hz();
        for (a, b) in f.iter().zip(&expected) {
            assert!(rel(*a, *b) < 1e-12, "angle {angle}: {a} vs {b}");
        }
        let (s, c) = f64::sin_cos(angle);
        let load = linkopt::arm::StaticLoad::tip_force(vec![-1.5 * s, 1.5 * c]);
        let d = arm
            .assemble(&[angle])
            .unwrap()
            .tip_deflection(&load)
            .unwrap()
            .deflection_m;
        assert!(
            rel(d, cantilever) < 1e-12,
            "angle {angle}: {d} vs {cantilever}"
        );
    }
}

#[test]
fn the_chain_coordinates_diagonalise_the_nodal_stiffness() {
    // Tᵀ K T = K_c: the chain map's kinematics (rigid extension, element axes, joints)
    // against the stiffness assembled in nodal X, Y, θ, on a sprung elbow bent in a
    // turned arm.
    let system = two_link(Some(50.0)).assemble(&[0.3, 0.8]).unwrap();
    let (t, kc) = system.dense_chain();
    let mismatch = chain_mismatch(&t, &system.dense_stiffness(), &kc);
    assert!(mismatch < 1e-12, "{mismatch:e}");
    // K_c is block diagonal: each element's end node couples only with itself (3 × 3
    // blocks along the diagonal after the joint's single coordinate).
    for r in 0..kc.nrows() {
        for c in 0..kc.ncols() {
            if kc[(r, c)] != 0.0 {
                assert!(r.abs_diff(c) <= 2, "K_c[{r}, {c}] = {}", kc[(r, c)]);
            }
        }
    }
}
