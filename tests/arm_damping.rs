//! Dampers at a planar arm's joints and hub: a one-degree-of-freedom arm against its
//! closed form (underdamped and overdamped), the modal solution against the full
//! state-space eigenproblem, no dampers against the undamped modes, and bad input.

mod common;
use common::*;
use linkopt::arm::damping::ArmDamping;
use linkopt::arm::{Arm, ArmBase, ArmJoint};
use linkopt::fem::*;

#[test]
fn a_damped_hub_with_a_rigid_link_is_a_single_oscillator() {
    // J θ̈ + c θ̇ + k θ = 0: ζ = c/(2√(kJ)), f_d = f_n √(1 − ζ²).
    let k = 50.0;
    let arm = rigid_on_hub(k);
    let link = &arm.links[0];
    let l = link.length_m();
    let j = 0.002 + link.mass_kg() * l * l / 3.0 + 0.2 * l * l;
    let fn_hz = (k / j).sqrt() / (2.0 * std::f64::consts::PI);
    for c in [0.0, 0.05, 0.5, 5.0, 20.0] {
        let damping = ArmDamping {
            joints_nms_per_rad: vec![],
            hub_nms_per_rad: c,
        };
        let d = arm.damped_modes(&damping, &[0.3], 1).unwrap();
        let zeta = c / (2.0 * (k * j).sqrt());
        println!(
            "c = {c}: ζ {zeta:.4}, {:.1e} {:.1e}",
            rel(d.natural_hz[0], fn_hz),
            (d.damping_ratios[0] - zeta).abs()
        );
        assert!(
            rel(d.natural_hz[0], fn_hz) < 1e-12,
            "{} vs {fn_hz}",
            d.natural_hz[0]
        );
        assert!(
            (d.damping_ratios[0] - zeta).abs() < 1e-12 * zeta.max(1.0),
            "{}",
            d.damping_ratios[0]
        );
        let fd = if zeta < 1.0 {
            fn_hz * (1.0 - zeta * zeta).sqrt()
        } else {
            0.0
        };
        assert!(
            (d.damped_hz[0] - fd).abs() < 1e-12 * fn_hz,
            "{} vs {fd}",
            d.damped_hz[0]
        );
    }
}

/// Two flexible links of 6 elements, a sprung elbow, on a sprung hub.
fn two_link() -> Arm {
    let link = Link::uniform(
        0.5,
        Material::thesis_aluminium(),
        Section::SolidCircular,
        6,
        0.012,
    )
    .unwrap();
    Arm {
        base: ArmBase::Hub {
            hub: Hub {
                inertia_kg_m2: 0.003,
                radius_m: 0.02,
            },
            stiffness_nm_per_rad: 400.0,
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
    }
}

/// The lowest three damped modes of `arm` at (0.2, 0.9) rad with a hub damper of 0.3 and
/// an elbow damper of 0.05 N·m·s/rad, and its dense K, M and the dampers' C in nodal DOFs
/// (the hub's rotation is DOF 0; the elbow's relative rotation the difference of the two
/// rotation DOFs that only its spring couples).
fn damped_and_dense(
    arm: &Arm,
) -> (
    linkopt::arm::damping::DampedModes,
    nalgebra::DMatrix<f64>,
    nalgebra::DMatrix<f64>,
    nalgebra::DMatrix<f64>,
) {
    let damping = ArmDamping {
        joints_nms_per_rad: vec![0.05],
        hub_nms_per_rad: 0.3,
    };
    let angles = [0.2, 0.9];
    let d = arm.damped_modes(&damping, &angles, 3).unwrap();
    let system = arm.assemble(&angles).unwrap();
    let (k, m) = (system.dense_stiffness(), system.dense_mass());
    let n = k.nrows();
    let mut c = nalgebra::DMatrix::<f64>::zeros(n, n);
    c[(0, 0)] += 0.3;
    let (a, b) = arm_spring_dofs(&k, arm);
    for (r, s, v) in [(a, a, 1.0), (b, b, 1.0), (a, b, -1.0), (b, a, -1.0)] {
        c[(r, s)] += 0.05 * v;
    }
    (d, k, m, c)
}

#[test]
fn the_modal_solution_matches_the_full_state_space_eigenproblem() {
    // The lowest modes from the basis of the lowest count + 4 undamped modes and the
    // dampers' static responses against the eigenvalues of the whole state-space
    // problem.
    let (d, k, m, c) = damped_and_dense(&two_link());
    let n = k.nrows();
    // The inverse state matrix [[−K⁻¹C, −K⁻¹M], [I, 0]], whose largest eigenvalues
    // μ = 1/s are the lowest modes' (the state matrix itself would resolve them only to
    // its norm, ω_max², times the rounding).
    let ki = k.clone().try_inverse().unwrap();
    let mut inverse = nalgebra::DMatrix::<f64>::zeros(2 * n, 2 * n);
    inverse.view_mut((0, 0), (n, n)).copy_from(&(-&ki * &c));
    inverse.view_mut((0, n), (n, n)).copy_from(&(-&ki * &m));
    inverse
        .view_mut((n, 0), (n, n))
        .copy_from(&nalgebra::DMatrix::identity(n, n));
    let full = oscillating(
        nalgebra::Schur::new(inverse)
            .complex_eigenvalues()
            .iter()
            .map(|mu| mu.inv()),
    );
    // Measured: 1.9e-13 … 2.0e-9 and 3.2e-12 … 5.0e-9 (1.9e-6 and 2.6e-6 in the lowest
    // mode without the static correction).
    assert_lowest_three_match(&d, &full, "sprung hub");
}

/// The oscillating roots s (Im s > 0) as (ω_n, ζ), by ω_n.
fn oscillating(roots: impl Iterator<Item = nalgebra::Complex<f64>>) -> Vec<(f64, f64)> {
    let mut pairs: Vec<(f64, f64)> = roots
        .filter(|s| s.im > 0.0)
        .map(|s| (s.norm(), -s.re / s.norm()))
        .collect();
    pairs.sort_by(|x, y| x.0.total_cmp(&y.0));
    pairs
}

/// The lowest three damped modes against the whole state-space problem's (ω_n, ζ):
/// f_n to 1e-8, ζ to 1e-7.
fn assert_lowest_three_match(
    d: &linkopt::arm::damping::DampedModes,
    full: &[(f64, f64)],
    label: &str,
) {
    for i in 0..3 {
        let wn = 2.0 * std::f64::consts::PI * d.natural_hz[i];
        println!(
            "{label}, mode {}: f_n {:.4} Hz, ζ {:.5}: {:.1e}, {:.1e}",
            i + 1,
            d.natural_hz[i],
            d.damping_ratios[i],
            rel(wn, full[i].0),
            rel(d.damping_ratios[i], full[i].1)
        );
        assert!(rel(wn, full[i].0) < 1e-8, "mode {i}: {wn} vs {}", full[i].0);
        assert!(rel(d.damping_ratios[i], full[i].1) < 1e-7, "mode {i}");
    }
}

/// The two rotation DOFs joined by the elbow's spring: the pair (a, b) whose entries
/// change by ±k when the elbow's stiffness changes.
fn arm_spring_dofs(k: &nalgebra::DMatrix<f64>, arm: &Arm) -> (usize, usize) {
    let mut stiffer = arm.clone();
    stiffer.joints = vec![ArmJoint::Revolute {
        stiffness_nm_per_rad: 81.0,
        mass_kg: 0.1,
        inertia_kg_m2: 1e-4,
    }];
    let k2 = stiffer.assemble(&[0.2, 0.9]).unwrap().dense_stiffness();
    let diff = k2 - k;
    let mut dofs = (0..diff.nrows()).filter(|&i| (diff[(i, i)] - 1.0).abs() < 1e-6);
    (dofs.next().unwrap(), dofs.next().unwrap())
}

#[test]
fn without_dampers_the_damped_modes_are_the_undamped_ones() {
    let arm = two_link();
    let damping = ArmDamping {
        joints_nms_per_rad: vec![0.0],
        hub_nms_per_rad: 0.0,
    };
    let d = arm.damped_modes(&damping, &[0.2, 0.9], 3).unwrap();
    let f = arm.modes(&[0.2, 0.9], 3).unwrap().frequencies_hz();
    for i in 0..3 {
        assert!(
            rel(d.natural_hz[i], f[i]) < 1e-12,
            "{} vs {}",
            d.natural_hz[i],
            f[i]
        );
        assert!(rel(d.damped_hz[i], f[i]) < 1e-12);
        assert!(d.damping_ratios[i].abs() < 1e-12);
    }
}

#[test]
fn a_damped_arm_file_writes_its_damping_table_and_refuses_bad_dampers() {
    let text = std::fs::read_to_string("problems/two-link-arm-square-20mm.toml").unwrap();
    let sprung = text.replacen(
        "kind = \"rigid\"",
        "kind = \"revolute\"\nstiffness_nm_per_rad = 2.0e4\ndamping_nms_per_rad = 20.0",
        1,
    );
    let p = linkopt::spec::ArmProblem::from_toml(&sprung, "damped.toml").unwrap();
    let run = linkopt::app::arm::run(&p).unwrap();
    let files =
        linkopt::output::arm::arm_files::<Arm>(&p.view(), &run, None, |_| unreachable!()).unwrap();
    let (_, table) = files
        .iter()
        .find(|(name, _)| *name == "damping.csv")
        .unwrap();
    let table = String::from_utf8(table.clone()).unwrap();
    assert!(
        table.starts_with("angle_1_deg,angle_2_deg,zeta_1,fd_1_hz,fn_1_hz,zeta_2"),
        "{table}"
    );
    assert_eq!(table.lines().count(), 1 + 101);
    let (_, summary) = files
        .iter()
        .find(|(name, _)| *name == "summary.json")
        .unwrap();
    let summary = String::from_utf8(summary.clone()).unwrap();
    assert!(summary.contains("\"least_damping_ratio\""), "{summary}");
    assert_arm_edits_refused(
        "problems/two-link-arm-square-20mm.toml",
        &[
            (
                "kind = \"rigid\"",
                "kind = \"rigid\"\ndamping_nms_per_rad = 1.0",
                "arm.joints[0].damping_nms_per_rad",
            ),
            (
                "kind = \"rigid\"",
                "kind = \"revolute\"\nstiffness_nm_per_rad = 1.0\ndamping_nms_per_rad = -1.0",
                "arm.joints[0].damping_nms_per_rad",
            ),
        ],
    );
}

#[test]
fn a_damped_free_hub_has_the_full_state_spaces_vibration_modes() {
    // The two-link arm on a free hub with a hub damper (a motor's viscous friction) and a
    // damped elbow: the modal solution (rigid rotation, modes, static responses) against
    // the whole state-space problem, whose roots also hold the rigid rotation's 0 and the
    // decay of its velocity (real), which the damped modes leave out.
    let mut arm = two_link();
    if let ArmBase::Hub {
        stiffness_nm_per_rad,
        ..
    } = &mut arm.base
    {
        *stiffness_nm_per_rad = 0.0;
    }
    let (d, k, m, c) = damped_and_dense(&arm);
    let n = k.nrows();
    // A = [[0, I], [−M⁻¹K, −M⁻¹C]] through (A − σI)⁻¹, σ below the lowest mode.
    let mi = m.clone().try_inverse().unwrap();
    let mut state = nalgebra::DMatrix::<f64>::zeros(2 * n, 2 * n);
    state
        .view_mut((0, n), (n, n))
        .copy_from(&nalgebra::DMatrix::identity(n, n));
    state.view_mut((n, 0), (n, n)).copy_from(&(-&mi * &k));
    state.view_mut((n, n), (n, n)).copy_from(&(-&mi * &c));
    let sigma = -2.0 * std::f64::consts::PI * d.natural_hz[0];
    let shifted = &state - nalgebra::DMatrix::<f64>::identity(2 * n, 2 * n) * sigma;
    let full = oscillating(
        nalgebra::Schur::new(shifted.try_inverse().unwrap())
            .complex_eigenvalues()
            .iter()
            .map(|mu| mu.inv() + sigma),
    );
    assert_lowest_three_match(&d, &full, "free hub");
    assert!(d.damping_ratios[..3].iter().all(|&z| z > 1e-4));
}
