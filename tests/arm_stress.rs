//! Stresses in planar arms under static loads: against closed forms (P L c/I at a
//! cantilever's root, P/A along it, self-weight, an elbow that loads the first link
//! axially and in bending at once), the KS bound, and the gradient against central
//! differences.

mod common;
use common::*;
use linkopt::arm::stress::ArmStress;
use linkopt::arm::{Arm, ArmBase, ArmJoint, StaticLoad};
use linkopt::fem::*;

fn clamped(links: Vec<Link>, joints: Vec<ArmJoint>) -> Arm {
    Arm {
        base: ArmBase::Clamped,
        links,
        joints,
        payload: Payload::default(),
    }
}

const RHO: f64 = 50.0;

fn stress(
    arm: &Arm,
    angles: &[f64],
    load: &StaticLoad,
    reference: f64,
    gradient: bool,
) -> ArmStress {
    let system = arm.assemble(angles).unwrap();
    let r = system.tip_deflection(load).unwrap();
    system
        .stress(arm, load, &r, RHO, reference, gradient)
        .unwrap()
}

/// A, I and the half depth c of a uniform link.
fn section(link: &Link) -> (f64, f64, f64) {
    let p = link.element_properties(0);
    (
        p.section.area_m2,
        p.section.inertia_m4,
        0.5 * link.design[0],
    )
}

#[test]
fn a_cantilever_arm_carries_its_closed_form_stresses_whichever_way_it_points() {
    let link = thesis_link(20);
    let length = link.length_m();
    let (area, inertia, c) = section(&link);
    let arm = clamped(vec![link], vec![]);
    let p = 2.5;
    let root = p * length * c / inertia;
    for angle in [0.0, 0.7, -2.3] {
        let (s, co) = f64::sin_cos(angle);
        // Across the link: the root moment P L, σ = P L c/I; the KS value bounds it from
        // above within σ_ref ln(4n)/ρ.
        let across = stress(
            &arm,
            &[angle],
            &StaticLoad::tip_force(vec![-p * s, p * co]),
            root,
            false,
        );
        println!("angle {angle}: across {:.1e}", rel(across.maximum_pa, root));
        assert!(
            rel(across.maximum_pa, root) < 1e-13,
            "{} vs {root}",
            across.maximum_pa
        );
        assert!(across.ks_pa >= across.maximum_pa);
        assert!(across.ks_pa <= across.maximum_pa + root * (4.0 * 20.0_f64).ln() / RHO);
        // Along it: P/A everywhere.
        let along = stress(
            &arm,
            &[angle],
            &StaticLoad::tip_force(vec![p * co, p * s]),
            root,
            false,
        );
        println!(
            "angle {angle}: along {:.1e}",
            rel(along.maximum_pa, p / area)
        );
        assert!(
            rel(along.maximum_pa, p / area) < 1e-12,
            "{}",
            along.maximum_pa
        );
    }
}

#[test]
fn self_weight_and_a_payload_stress_the_root_as_in_closed_form() {
    // Inclined at θ: the weight across the link gives the root moment (q L²/2 + m g L) cos θ,
    // the weight along it the axial force (q L + m g) sin θ (compression when the link
    // points up).
    let link = thesis_link(20);
    let length = link.length_m();
    let (area, inertia, c) = section(&link);
    let p = link.element_properties(0);
    let g = 9.81;
    let q = p.density_kg_m3 * area * g;
    let mut arm = clamped(vec![link], vec![]);
    arm.payload.mass_kg = 0.3;
    let load = StaticLoad {
        tip_force_n: vec![0.0, 0.0],
        gravity_m_s2: vec![0.0, -g],
    };
    for angle in [0.0, 0.4, -1.1] {
        let (s, co) = f64::sin_cos(angle);
        let moment = (q * length * length / 2.0 + 0.3 * g * length) * co;
        let axial = (q * length + 0.3 * g) * s;
        let expected = axial.abs() / area + moment.abs() * c / inertia;
        let got = stress(&arm, &[angle], &load, expected, false).maximum_pa;
        println!("self-weight at {angle}: {:.1e}", rel(got, expected));
        assert!(rel(got, expected) < 1e-12, "{got} vs {expected}");
    }
}

#[test]
fn a_bent_elbow_loads_the_first_link_in_tension_and_bending_at_once() {
    // Elbow at 90°, a force along the first link's axis at the tip: the first link
    // carries N = P and the moment P L₂ along its whole length, the second link the
    // moment P L₂ at its root: σ_max = P/A + P L₂ c/I, in the first link.
    let half = Link::uniform(
        0.5,
        Material::thesis_aluminium(),
        Section::Rectangular { width_m: 0.02 },
        10,
        0.012,
    )
    .unwrap();
    let (area, inertia, c) = section(&half);
    let arm = clamped(
        vec![half.clone(), half],
        vec![ArmJoint::Revolute {
            stiffness_nm_per_rad: 40.0,
            mass_kg: 0.3,
            inertia_kg_m2: 1e-3,
        }],
    );
    let p = 3.0;
    let expected = p / area + p * 0.5 * c / inertia;
    let got = stress(
        &arm,
        &[0.0, std::f64::consts::FRAC_PI_2],
        &StaticLoad::tip_force(vec![p, 0.0]),
        expected,
        false,
    )
    .maximum_pa;
    println!("bent elbow: {:.1e}", rel(got, expected));
    assert!(rel(got, expected) < 1e-12, "{got} vs {expected}");
}

#[test]
fn the_stress_gradient_matches_central_differences() {
    // A tapered two-link arm, sprung elbow bent, under gravity and a tip force, with
    // Euler-Bernoulli and Timoshenko links.
    for theory in [
        BeamTheory::EulerBernoulli,
        BeamTheory::Timoshenko {
            shear_coefficient: 5.0 / 6.0,
        },
    ] {
        let mut link = Link::uniform(
            0.6,
            Material::thesis_aluminium(),
            Section::Rectangular { width_m: 0.02 },
            6,
            0.015,
        )
        .unwrap();
        link.theory = theory;
        let design: Vec<f64> = (0..6).map(|e| 0.02 - 0.0015 * e as f64).collect();
        let link = link.with_design(design).unwrap();
        let mut arm = clamped(
            vec![link.clone(), link],
            vec![ArmJoint::Revolute {
                stiffness_nm_per_rad: 2e3,
                mass_kg: 0.2,
                inertia_kg_m2: 1e-4,
            }],
        );
        arm.payload.mass_kg = 1.0;
        let load = StaticLoad {
            tip_force_n: vec![3.0, -5.0],
            gravity_m_s2: vec![0.0, -9.81],
        };
        let angles = [0.3, 1.1];
        let base = stress(&arm, &angles, &load, 1e7, true);
        let mut worst: f64 = 0.0;
        for k in 0..12 {
            let (l, e) = (k / 6, k % 6);
            let h = 1e-6 * arm.links[l].design[e];
            let at = |d: f64| {
                let mut a = arm.clone();
                let mut design = a.links[l].design.clone();
                design[e] += d;
                a.links[l] = a.links[l].with_design(design).unwrap();
                stress(&a, &angles, &load, 1e7, false).ks_pa
            };
            let fd = (at(h) - at(-h)) / (2.0 * h);
            worst = worst.max(
                (fd - base.gradient[k]).abs()
                    / base.gradient.iter().fold(0.0_f64, |m, v| m.max(v.abs())),
            );
        }
        println!("{theory:?}: stress gradient error {worst:.1e} of the largest entry");
        assert!(worst < 1e-6, "{worst:e}");
    }
}

#[test]
fn the_stress_rows_of_the_design_problem_match_central_differences() {
    use linkopt::arm::design::ArmDesignProblem;
    use linkopt::optim::NlpProblem;
    // A coarse two-link arm (6 elements a link, sprung elbow), two configurations, the
    // stress under gravity and a tip force: every row against central differences over
    // the area ratios.
    let link = Link::uniform(
        1.0,
        Material::thesis_aluminium(),
        Section::Rectangular { width_m: 0.02 },
        6,
        0.02,
    )
    .unwrap();
    let mut arm = clamped(
        vec![link.clone(), link],
        vec![ArmJoint::Revolute {
            stiffness_nm_per_rad: 2e4,
            mass_kg: 0.5,
            inertia_kg_m2: 1e-3,
        }],
    );
    arm.payload.mass_kg = 5.0;
    let load = StaticLoad {
        tip_force_n: vec![0.0, -10.0],
        gravity_m_s2: vec![0.0, -9.81],
    };
    for floor in [None, Some(1.0)] {
        let mut p = ArmDesignProblem::new(
            arm.clone(),
            vec![vec![0.0, 0.0], vec![0.4, 1.2]],
            1.0,
            0.2,
            3.0,
        )
        .unwrap()
        .with_stress_limit(load.clone(), 60e6, 50.0)
        .unwrap();
        if let Some(f) = floor {
            p = p.with_frequency_floor(f).unwrap();
        }
        let mut x = p.start_point().unwrap();
        for (i, v) in x.iter_mut().enumerate().take(12) {
            *v *= 1.0 + 0.15 * ((i * 7 % 5) as f64 - 2.0) / 2.0;
        }
        let g = p.gradients(&x).unwrap();
        let rows = g.jacobian.len();
        let mut worst: f64 = 0.0;
        for j in 0..12 {
            let h = 1e-6 * x[j];
            let mut xp = x.clone();
            xp[j] += h;
            let plus = p.values(&xp).unwrap();
            xp[j] -= 2.0 * h;
            let minus = p.values(&xp).unwrap();
            // The last two rows are the stress rows.
            for i in rows - 2..rows {
                let fd = (plus.constraints[i] - minus.constraints[i]) / (2.0 * h);
                let scale = g.jacobian[i].iter().fold(0.0_f64, |a, v| a.max(v.abs()));
                worst = worst.max((fd - g.jacobian[i][j]).abs() / scale);
            }
        }
        println!("floor {floor:?}: stress rows against central differences {worst:.1e}");
        assert!(worst < 1e-6, "{worst:e}");
    }
}

#[test]
fn the_committed_stress_limited_arm_is_what_the_code_produces() {
    let file = "problems/two-link-arm-stress-limit.toml";
    let p = linkopt::spec::ArmProblem::from_path(std::path::Path::new(file)).unwrap();
    let design = linkopt::app::arm::optimise(&p).unwrap().unwrap();
    assert_eq!(design.result.status, linkopt::optim::Status::Converged);
    assert!(design.result.kkt.error() < 1e-8);
    let ([limit, before, after], rho) = design.stress_pa.unwrap();
    // The uniform arm's root stress when straight: (m g L + ρ A g L²/2) c/I.
    let (area, inertia, c) = section(&p.arm.links[0]);
    let density = p.arm.links[0].element_properties(0).density_kg_m3;
    let root = (5.0 * 9.81 * 2.0 + density * area * 9.81 * 2.0) * c / inertia;
    assert!(rel(before, root) < 1e-12, "{before} vs {root}");
    // The KS row binds: the largest stress lies below the limit by less than the KS
    // bound σ_max ln(8n)/ρ.
    assert!(after <= limit && after >= limit * (1.0 - (8.0 * 100.0_f64).ln() / rho));
    let mass = |a: &Arm| a.links.iter().map(Link::mass_kg).sum::<f64>();
    assert!(mass(&design.arm) < 0.9 * mass(&p.arm));
    let dir = std::path::Path::new("results/arm/two-link-arm-stress-limit");
    let saved = std::fs::read_to_string(dir.join("design.csv")).unwrap();
    let fresh = linkopt::output::arm::design_csv(&design).unwrap();
    assert_eq!(String::from_utf8(fresh).unwrap(), saved);
    let view = p.view();
    let files = linkopt::output::arm::arm_files(
        &view,
        &design.sweep,
        Some(&design),
        linkopt::output::arm::design_csv,
    )
    .unwrap();
    assert_committed_stresses(&files, dir);
}

#[test]
fn bad_stress_limits_are_refused_by_field() {
    assert_arm_edits_refused(
        "problems/two-link-arm-stress-limit.toml",
        &[
            (
                "max_stress_pa = 60.0e6",
                "max_stress_pa = -60.0e6",
                "arm.optimise.max_stress_pa",
            ),
            (
                "max_stress_pa = 60.0e6",
                "max_stress_pa = nan",
                "arm.optimise.max_stress_pa",
            ),
            (
                "gravity_m_s2 = [0.0, -9.81]\n",
                "",
                "arm.optimise.tip_force_n",
            ),
            (
                "stress_ks_parameter = 200.0",
                "stress_ks_parameter = 0.5",
                "arm.optimise.stress_ks_parameter",
            ),
            (
                "max_stress_pa = 60.0e6\n",
                "",
                "arm.optimise.stress_ks_parameter",
            ),
        ],
    );
    // Spatial arms do not have stress limits yet: refused by the field.
    let text = std::fs::read_to_string("problems/rrr-spatial-arm-min-mass.toml").unwrap();
    let text = text.replacen(
        "[spatial_arm.optimise]",
        "[spatial_arm.optimise]\nmax_stress_pa = 1.0e8\ntip_force_n = [0.0, 0.0, -100.0]",
        1,
    );
    let err = linkopt::spec::SpatialArmProblem::from_toml(&text, "bad.toml")
        .unwrap_err()
        .to_string();
    assert!(err.contains("spatial_arm.optimise.max_stress_pa"), "{err}");
}
