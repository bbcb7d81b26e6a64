//! Static tip deflections of arms: against PL³/3EI and its relatives for planar and
//! spatial cantilevers, a joint spring in series, the gradients of a deflection limit
//! against central differences, and designs that keep the limit.

mod common;
use common::*;
use linkopt::arm::design::{ArmDesignProblem, DesignableArm};
use linkopt::arm::frame3d::FrameSection;
use linkopt::arm::spatial::{SpatialArm, SpatialJoint, SpatialJointKind, SpatialLink};
use linkopt::arm::{Arm, ArmBase, ArmJoint, StaticLoad};
use linkopt::fem::*;
use linkopt::optim::{NlpProblem, Optimizer, Sqp, SqpSettings, Status};

fn clamped(links: Vec<Link>, joints: Vec<ArmJoint>) -> Arm {
    Arm {
        base: ArmBase::Clamped,
        links,
        joints,
        payload: Payload::default(),
    }
}

/// E I and E A of a uniform link.
fn rigidities(link: &Link) -> (f64, f64) {
    let p = link.element_properties(0);
    (
        p.youngs_modulus_pa * p.section.inertia_m4,
        p.youngs_modulus_pa * p.section.area_m2,
    )
}

/// The tip deflection along `force` of `arm` at `angles` (no design change).
fn deflection<A: DesignableArm>(arm: &A, angles: &[f64], force: &[f64]) -> f64 {
    loaded(arm, angles, &StaticLoad::tip_force(force.to_vec()))
}

fn loaded<A: DesignableArm>(arm: &A, angles: &[f64], load: &StaticLoad) -> f64 {
    arm.tip_deflection(arm, angles, load).unwrap().0
}

#[test]
fn a_one_link_arm_deflects_as_a_cantilever_whichever_way_it_points() {
    let link = thesis_link(20);
    let length = link.length_m();
    let (ei, ea) = rigidities(&link);
    let arm = clamped(vec![link], vec![]);
    let p = 2.5;
    for angle in [0.0, 0.7, -2.3] {
        let (s, c) = f64::sin_cos(angle);
        // Across the link: P L³/3EI (exact at the nodes of Hermite elements); along it:
        // P L/EA.
        let across = deflection(&arm, &[angle], &[-p * s, p * c]);
        assert!(
            rel(across, p * length.powi(3) / (3.0 * ei)) < 1e-14,
            "{across} vs {}",
            p * length.powi(3) / (3.0 * ei)
        );
        let along = deflection(&arm, &[angle], &[p * c, p * s]);
        assert!(rel(along, p * length / ea) < 1e-14, "{along}");
        println!(
            "angle {angle}: across {:.1e}, along {:.1e}",
            rel(across, p * length.powi(3) / (3.0 * ei)),
            rel(along, p * length / ea)
        );
    }
}

#[test]
fn two_links_welded_in_line_deflect_as_one_and_a_joint_spring_adds_in_series() {
    let half = Link::uniform(
        0.5,
        Material::thesis_aluminium(),
        Section::SolidCircular,
        10,
        0.012,
    )
    .unwrap();
    let (ei, _) = rigidities(&half);
    let p = 1.0;
    let welded = clamped(vec![half.clone(), half.clone()], vec![ArmJoint::Rigid]);
    let d = deflection(&welded, &[0.0, 0.0], &[0.0, p]);
    println!("welded {:.1e}", rel(d, p / (3.0 * ei)));
    assert!(rel(d, p / (3.0 * ei)) < 1e-14, "{d}");
    // A revolute spring k at mid-length turns the outer half by P (L/2)/k: the tip moves
    // P (L/2)²/k more.
    let k = 40.0;
    let sprung = clamped(
        vec![half.clone(), half],
        vec![ArmJoint::Revolute {
            stiffness_nm_per_rad: k,
            mass_kg: 0.3,
            inertia_kg_m2: 1e-3,
        }],
    );
    let d = deflection(&sprung, &[0.0, 0.0], &[0.0, p]);
    let expected = p / (3.0 * ei) + p * 0.25 / k;
    println!("sprung {:.1e}", rel(d, expected));
    assert!(rel(d, expected) < 1e-14, "{d} vs {expected}");
    // Bent at the joint by 90°: a force along the first link's axis bends only the
    // second link, and the spring turns it; the first link carries it axially.
    let d = deflection(&sprung, &[0.0, std::f64::consts::FRAC_PI_2], &[-p, 0.0]);
    let (_, ea) = rigidities(&sprung.links[0]);
    // The force's moment P L/2 about the joint also bends the first link: its tip turns
    // by P (L/2)(L/2)/EI, carrying the second link round by that angle.
    let expected = p * 0.125 / (3.0 * ei) + p * 0.25 / k + p * 0.5 / ea + p * 0.125 / ei;
    println!("bent {:.1e}", rel(d, expected));
    assert!(rel(d, expected) < 1e-14, "{d} vs {expected}");
}

fn spatial_link(n: usize, direction: [f64; 3]) -> SpatialLink {
    let (b, h) = (0.03, 0.02);
    SpatialLink {
        length_m: 0.8,
        youngs_modulus_pa: 69e9,
        shear_modulus_pa: 26e9,
        density_kg_m3: 2710.0,
        section: FrameSection {
            area_m2: b * h,
            iy_m4: h * b.powi(3) / 12.0,
            iz_m4: b * h.powi(3) / 12.0,
            torsion_m4: b * h * (b * b + h * h) / 12.0,
            fibre_m: None,
        },
        theory: BeamTheory::EulerBernoulli,
        direction,
        z_axis: [0.0, 0.0, 1.0],
        scales: vec![1.0; n],
    }
}

#[test]
fn a_spatial_cantilever_deflects_in_both_planes_as_in_closed_form() {
    let link = spatial_link(16, [1.0, 0.0, 0.0]);
    let (e, l, s) = (link.youngs_modulus_pa, link.length_m, link.section);
    let arm = SpatialArm {
        links: vec![link],
        joints: vec![],
        payload: Payload::default(),
    };
    let p = 3.0;
    let along_y = deflection(&arm, &[], &[0.0, p, 0.0]);
    assert!(
        rel(along_y, p * l.powi(3) / (3.0 * e * s.iz_m4)) < 1e-14,
        "{along_y} vs {}",
        p * l.powi(3) / (3.0 * e * s.iz_m4)
    );
    let along_z = deflection(&arm, &[], &[0.0, 0.0, -p]);
    assert!(
        rel(along_z, p * l.powi(3) / (3.0 * e * s.iy_m4)) < 1e-14,
        "{along_z}"
    );
    let axial = deflection(&arm, &[], &[p, 0.0, 0.0]);
    assert!(rel(axial, p * l / (e * s.area_m2)) < 1e-14, "{axial}");
    println!(
        "spatial: y {:.1e}, z {:.1e}, axial {:.1e}",
        rel(along_y, p * l.powi(3) / (3.0 * e * s.iz_m4)),
        rel(along_z, p * l.powi(3) / (3.0 * e * s.iy_m4)),
        rel(axial, p * l / (e * s.area_m2))
    );
}

fn sprung(link: usize, axis: [f64; 3]) -> SpatialJoint {
    SpatialJoint {
        link,
        axis,
        kind: SpatialJointKind::Sprung {
            translational_n_per_m: 3e9,
            drive_nm_per_rad: 3e5,
            tilt_nm_per_rad: 3e6,
            mass_kg: 0.5,
            inertia_kg_m2: 1e-3,
        },
    }
}

fn two_link_spatial() -> SpatialArm {
    SpatialArm {
        links: vec![
            spatial_link(4, [1.0, 0.0, 0.0]),
            spatial_link(4, [1.0, 0.0, 0.0]),
        ],
        joints: vec![sprung(0, [0.0, 0.0, 1.0]), sprung(1, [0.0, 1.0, 0.0])],
        payload: Payload {
            mass_kg: 1.0,
            ..Payload::default()
        },
    }
}

fn two_link_planar() -> Arm {
    let link = Link::uniform(
        1.0,
        Material::thesis_aluminium(),
        Section::Rectangular { width_m: 0.02 },
        6,
        0.02,
    )
    .unwrap();
    Arm {
        payload: Payload {
            mass_kg: 5.0,
            ..Payload::default()
        },
        ..clamped(
            vec![link.clone(), link],
            vec![ArmJoint::Revolute {
                stiffness_nm_per_rad: 2e4,
                mass_kg: 0.5,
                inertia_kg_m2: 1e-3,
            }],
        )
    }
}

/// Every row of the program's Jacobian against central differences of its values (steps
/// of 1e-4 of each variable), at a design moved off the uniform one: the largest error
/// relative to each row's largest entry, over the frequency rows and over the last
/// `deflection_rows` rows.
fn gradient_errors(
    p: &mut dyn NlpProblem,
    x0: &[f64],
    n_design: usize,
    deflection_rows: usize,
) -> (f64, f64) {
    let mut x = x0.to_vec();
    for (i, v) in x.iter_mut().enumerate().take(n_design) {
        *v *= 1.0 + 0.15 * ((i * 7 % 5) as f64 - 2.0) / 2.0;
    }
    let g = p.gradients(&x).unwrap();
    let m = g.jacobian.len();
    let (mut others, mut deflections) = (0.0_f64, 0.0_f64);
    for j in 0..n_design {
        let h = 1e-4 * x[j];
        let mut xp = x.clone();
        xp[j] += h;
        let plus = p.values(&xp).unwrap();
        xp[j] -= 2.0 * h;
        let minus = p.values(&xp).unwrap();
        for (i, row) in g.jacobian.iter().enumerate() {
            let fd = (plus.constraints[i] - minus.constraints[i]) / (2.0 * h);
            let scale = row.iter().fold(0.0_f64, |a, v| a.max(v.abs()));
            let e = (fd - row[j]).abs() / scale;
            if i + deflection_rows >= m {
                deflections = deflections.max(e);
            } else {
                others = others.max(e);
            }
        }
    }
    println!(
        "gradient errors: frequency and mass rows {others:.1e}, deflection rows {deflections:.1e}"
    );
    (others, deflections)
}

#[test]
fn deflection_limit_gradients_match_central_differences() {
    // Under a tip force and under gravity (whose load grows with the sections: the
    // gradient's mass term), planar and spatial.
    let planar_loads = [
        StaticLoad::tip_force(vec![0.0, -49.05]),
        StaticLoad {
            tip_force_n: vec![0.0, 0.0],
            gravity_m_s2: vec![0.0, -9.81],
        },
    ];
    for load in planar_loads {
        let configurations = vec![vec![0.0, 0.0], vec![0.0, 1.2]];
        let mut p = ArmDesignProblem::new(two_link_planar(), configurations, 1.0, 0.2, 3.0)
            .unwrap()
            .with_deflection_limit(load, 0.05)
            .unwrap();
        // The deflection rows are the last two of seven.
        assert_eq!(p.constraint_kinds().len(), 1 + 2 * 2 + 2);
        let x0 = p.start_point().unwrap();
        let (others, deflections) = gradient_errors(&mut p, &x0, 12, 2);
        assert!(
            others <= 1e-5 && deflections <= 1e-6,
            "{others:e}, {deflections:e}"
        );
    }
    let spatial_loads = [
        StaticLoad::tip_force(vec![0.0, -20.0, -30.0]),
        StaticLoad {
            tip_force_n: vec![10.0, 0.0, 0.0],
            gravity_m_s2: vec![0.0, -3.0, -9.0],
        },
    ];
    for load in spatial_loads {
        let configurations = vec![vec![0.0, 0.4], vec![0.9, -0.3]];
        let mut p = ArmDesignProblem::new(two_link_spatial(), configurations, 1.0, 0.5, 2.0)
            .unwrap()
            .with_frequency_floor(20.0)
            .unwrap()
            .with_deflection_limit(load, 1e-3)
            .unwrap();
        let x0 = p.start_point().unwrap();
        let (others, deflections) = gradient_errors(&mut p, &x0, 8, 2);
        assert!(
            others <= 1e-5 && deflections <= 1e-6,
            "{others:e}, {deflections:e}"
        );
    }
}

#[test]
fn a_deflection_limit_on_a_mechanism_is_refused_by_field() {
    let mut arm = two_link_planar();
    arm.joints = vec![ArmJoint::Revolute {
        stiffness_nm_per_rad: 0.0,
        mass_kg: 0.0,
        inertia_kg_m2: 0.0,
    }];
    let err = ArmDesignProblem::new(arm, vec![vec![0.0, 0.0]], 1.0, 0.2, 3.0)
        .unwrap()
        .with_deflection_limit(StaticLoad::tip_force(vec![0.0, -1.0]), 0.01)
        .err()
        .unwrap()
        .to_string();
    assert!(
        err.contains("max_tip_deflection_m") && err.contains("free"),
        "{err}"
    );
    let err = ArmDesignProblem::new(two_link_planar(), vec![vec![0.0, 0.0]], 1.0, 0.2, 3.0)
        .unwrap()
        .with_deflection_limit(StaticLoad::tip_force(vec![0.0, 0.0, -1.0]), 0.01)
        .err()
        .unwrap()
        .to_string();
    assert!(err.contains("tip_force_n"), "{err}");
    // A spatial arm's free joint, named by the spatial arm's table.
    let mut spatial = two_link_spatial();
    spatial.joints[1].kind = SpatialJointKind::Sprung {
        translational_n_per_m: 3e9,
        drive_nm_per_rad: 0.0,
        tilt_nm_per_rad: 3e6,
        mass_kg: 0.5,
        inertia_kg_m2: 1e-3,
    };
    let err = ArmDesignProblem::new(spatial, vec![vec![0.0, 0.0]], 1.0, 0.5, 2.0)
        .unwrap()
        .with_deflection_limit(StaticLoad::tip_force(vec![0.0, 0.0, -1.0]), 0.01)
        .err()
        .unwrap()
        .to_string();
    assert!(
        err.contains("spatial_arm.optimise.max_tip_deflection_m") && err.contains("free"),
        "{err}"
    );
}

#[test]
fn designs_keep_the_deflection_limit() {
    // The lightest arm whose worst f1 stays at the uniform arm's, without and then with a
    // tip deflection limit under the payload's weight below what that design gives.
    let force = vec![0.0, -49.05];
    let configurations = vec![vec![0.0, 0.0], vec![0.0, 1.57]];
    let sqp = Sqp::new(SqpSettings::default());
    let program =
        || ArmDesignProblem::new(two_link_planar(), configurations.clone(), 1.0, 0.2, 3.0);
    let mut probe = program()
        .unwrap()
        .with_deflection_limit(StaticLoad::tip_force(force.clone()), 1.0)
        .unwrap();
    let n = probe.n_design();
    let ones = vec![1.0; n];
    let floor = probe.worst_f1_hz(&ones).unwrap();
    let reference = probe.worst_tip_deflection_m(&ones).unwrap().unwrap();
    let mut light = program().unwrap().with_frequency_floor(floor).unwrap();
    let x0 = light.start_point().unwrap();
    let a = sqp.minimise(&mut light, &x0, &mut |_| {}).unwrap();
    assert_eq!(a.status, Status::Converged);
    let at_light = probe.worst_tip_deflection_m(&a.x).unwrap().unwrap();
    let limit = 0.8 * at_light;
    let mut limited = program()
        .unwrap()
        .with_frequency_floor(floor)
        .unwrap()
        .with_deflection_limit(StaticLoad::tip_force(force), limit)
        .unwrap();
    let x0 = limited.start_point().unwrap();
    let b = sqp.minimise(&mut limited, &x0, &mut |_| {}).unwrap();
    let worst = limited.worst_tip_deflection_m(&b.x).unwrap().unwrap();
    let f1 = limited.worst_f1_hz(&b.x).unwrap();
    println!(
        "floor {floor:.6} Hz; deflection: uniform {reference:.6e} m, lightest {at_light:.6e} m, \
         limit {limit:.6e} m, limited {worst:.6e} m; mass ratio {:.6} → {:.6}; worst f1 \
         {f1:.6} Hz; {} iterations, KKT {:.1e}",
        a.objective,
        b.objective,
        b.effort.iterations,
        b.kkt.error()
    );
    assert_eq!(b.status, Status::Converged);
    assert!(b.kkt.error() < 1e-8, "{:e}", b.kkt.error());
    // The limit binds, the floor holds, and keeping the limit costs mass.
    assert!(rel(worst, limit) < 1e-8, "{worst} vs {limit}");
    assert!(f1 >= floor * (1.0 - 1e-9), "{f1} < {floor}");
    assert!(b.objective > a.objective);
}

#[test]
fn the_committed_deflection_limited_arm_is_what_the_code_produces() {
    let file = "problems/two-link-arm-deflection-limit.toml";
    let p = linkopt::spec::ArmProblem::from_path(std::path::Path::new(file)).unwrap();
    let design = linkopt::app::arm::optimise(&p).unwrap().unwrap();
    assert_eq!(design.result.status, Status::Converged);
    let [limit, before, after] = design.tip_deflection_m.unwrap();
    // The uniform arm sags 138 mm; the design holds the 100 mm limit, lighter than the
    // uniform arm and with its worst f1 above the floor.
    assert!(
        before > 0.13 && rel(after, limit) < 1e-8,
        "{before} {after} {limit}"
    );
    assert!(design.worst_f1_hz >= 1.278 * (1.0 - 1e-9));
    let fresh = linkopt::output::arm::design_csv(&design).unwrap();
    let saved = std::fs::read("results/arm/two-link-arm-deflection-limit/design.csv").unwrap();
    assert_eq!(
        String::from_utf8(fresh).unwrap(),
        String::from_utf8(saved).unwrap()
    );
    // tip_deflections.csv: every case, the optimised sag within the limit, the straight
    // arm's on it, the values those of the run (12 significant digits).
    let table =
        std::fs::read_to_string("results/arm/two-link-arm-deflection-limit/tip_deflections.csv")
            .unwrap();
    let rows: Vec<Vec<f64>> = table
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), design.case_deflections.len());
    for (row, (angles, payload, before, after)) in rows.iter().zip(&design.case_deflections) {
        assert!(rel(row[1], angles[1]) < 1e-9 || angles[1] == 0.0);
        assert!(rel(row[2], *payload) < 1e-12 && rel(row[3], *before) < 1e-11);
        assert!(rel(row[4], *after) < 1e-11 && row[4] <= row[5] * (1.0 + 1e-9));
    }
    assert!(rel(rows[0][4], limit) < 1e-8);
    let summary =
        std::fs::read_to_string("results/arm/two-link-arm-deflection-limit/summary.json").unwrap();
    for key in [
        "\"max_tip_deflection_m\"",
        "\"reference_worst_tip_deflection_m\"",
        "\"worst_tip_deflection_m\"",
    ] {
        assert!(summary.contains(key), "{key}");
    }
}

#[test]
fn bad_deflection_limits_are_refused_by_field() {
    assert_arm_edits_refused(
        "problems/two-link-arm-deflection-limit.toml",
        &[
            (
                "gravity_m_s2 = [0.0, -9.81]\n",
                "",
                "arm.optimise.tip_force_n",
            ),
            (
                "max_tip_deflection_m = 0.1\n",
                "",
                "arm.optimise.max_tip_deflection_m",
            ),
            (
                "gravity_m_s2 = [0.0, -9.81]",
                "gravity_m_s2 = [0.0, -9.81, 1.0]",
                "arm.optimise.gravity_m_s2",
            ),
            (
                "gravity_m_s2 = [0.0, -9.81]",
                "gravity_m_s2 = [0.0, 0.0]",
                "arm.optimise.tip_force_n",
            ),
            (
                "gravity_m_s2 = [0.0, -9.81]",
                "gravity_m_s2 = [0.0, -9.81]\ntip_force_n = [1.0, nan]",
                "arm.optimise.tip_force_n",
            ),
            (
                "max_tip_deflection_m = 0.1",
                "max_tip_deflection_m = -0.1",
                "arm.optimise.max_tip_deflection_m",
            ),
            (
                "kind = \"rigid\"",
                "kind = \"revolute\"\nstiffness_nm_per_rad = 0.0",
                "arm.optimise.max_tip_deflection_m",
            ),
        ],
    );
}

#[test]
fn the_spatial_arm_takes_a_three_component_tip_force() {
    use linkopt::spec::SpatialArmProblem;
    let text = std::fs::read_to_string("problems/rrr-spatial-arm.toml").unwrap();
    let with = |force: &str| {
        text.replacen(
            "mass_factor = 1.0",
            &format!("mass_factor = 1.0\nmax_tip_deflection_m = 1.3e-4\ntip_force_n = {force}"),
            1,
        )
    };
    let err = SpatialArmProblem::from_toml(&with("[0.0, -100.0]"), "bad.toml")
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("spatial_arm.optimise.tip_force_n") && err.contains("3"),
        "{err}"
    );
    // 100 N down at the tip of seed 004's arm: its worst sag over the elbow angles kept at
    // 0.13 mm (the uniform arm sags 0.14 mm, the unconstrained optimum 0.16 mm) while the
    // worst f1 is maximised at the same mass.
    let p = SpatialArmProblem::from_toml(&with("[0.0, 0.0, -100.0]"), "ok.toml").unwrap();
    let design = linkopt::app::arm::optimise_spatial(&p).unwrap().unwrap();
    let [limit, before, after] = design.tip_deflection_m.unwrap();
    println!(
        "R-R-R: sag {:.4} -> {:.4} mm (limit {:.4} mm), worst f1 {:.2} -> {:.2} Hz, {:?} in {} iterations",
        before * 1e3,
        after * 1e3,
        limit * 1e3,
        design.reference_worst_f1_hz,
        design.worst_f1_hz,
        design.result.status,
        design.result.effort.iterations
    );
    assert_eq!(design.result.status, Status::Converged);
    // The limit binds, and costs some of the unconstrained optimum's 179.12 Hz.
    assert!(rel(after, limit) < 1e-8, "{after} vs {limit}");
    assert!(design.worst_f1_hz > 2.0 * design.reference_worst_f1_hz && design.worst_f1_hz < 179.1);
}

#[test]
fn gravity_sags_a_cantilever_by_its_weight_and_its_payloads() {
    // Self-weight q = ρ A g: q L⁴/8EI (exact at the nodes with work-equivalent loads);
    // a payload m adds m g L³/3EI; measured along gravity whichever way the link points.
    let link = thesis_link(20);
    let (ei, _) = rigidities(&link);
    let length = link.length_m();
    let p = link.element_properties(0);
    let q = p.density_kg_m3 * p.section.area_m2 * 9.81;
    let mut arm = clamped(vec![link], vec![]);
    for angle in [0.0, 0.4, -1.1] {
        let g = 9.81;
        let load = StaticLoad {
            tip_force_n: vec![0.0, 0.0],
            gravity_m_s2: vec![0.0, -g],
        };
        let d = loaded(&arm, &[angle], &load);
        let cos: f64 = f64::cos(angle);
        // Gravity's component across the link bends it; the one along it stretches it.
        let (_, ea) = rigidities(&arm.links[0]);
        let sin: f64 = f64::sin(angle);
        let expected = q * cos * cos * length.powi(4) / (8.0 * ei)
            + q * sin * sin * length * length / (2.0 * ea);
        println!("self-weight at {angle}: {:.1e}", rel(d, expected));
        assert!(rel(d, expected) < 1e-14, "{d} vs {expected}");
    }
    arm.payload.mass_kg = 0.3;
    let load = StaticLoad {
        tip_force_n: vec![0.0, -2.0],
        gravity_m_s2: vec![0.0, -9.81],
    };
    let d = loaded(&arm, &[0.0], &load);
    let expected =
        q * length.powi(4) / (8.0 * ei) + (0.3 * 9.81 + 2.0) * length.powi(3) / (3.0 * ei);
    println!(
        "self-weight, payload and tip force: {:.1e}",
        rel(d, expected)
    );
    assert!(rel(d, expected) < 1e-14, "{d} vs {expected}");

    // The spatial cantilever under gravity along −Z: q L⁴/8EI_y.
    let link = spatial_link(16, [1.0, 0.0, 0.0]);
    let (e, l, s, rho) = (
        link.youngs_modulus_pa,
        link.length_m,
        link.section,
        link.density_kg_m3,
    );
    let spatial = SpatialArm {
        links: vec![link],
        joints: vec![],
        payload: Payload {
            mass_kg: 0.5,
            ..Payload::default()
        },
    };
    let load = StaticLoad {
        tip_force_n: vec![0.0; 3],
        gravity_m_s2: vec![0.0, 0.0, -9.81],
    };
    let d = loaded(&spatial, &[], &load);
    let q = rho * s.area_m2 * 9.81;
    let expected =
        q * l.powi(4) / (8.0 * e * s.iy_m4) + 0.5 * 9.81 * l.powi(3) / (3.0 * e * s.iy_m4);
    println!("spatial self-weight and payload: {:.1e}", rel(d, expected));
    assert!(rel(d, expected) < 1e-14, "{d} vs {expected}");
}

/// Seed 002's arm (the shipped deflection-limited file) with its `[arm.optimise]` section
/// replaced: eight elbow angles 0 … 140°, sag under gravity at most `limit_m`, and the
/// given objective lines.
fn eight_angle_sag_problem(objective: &str, limit_m: f64) -> linkopt::spec::ArmProblem {
    let file = "problems/two-link-arm-deflection-limit.toml";
    let text = std::fs::read_to_string(file).unwrap();
    let head = &text[..text.find("[arm.optimise]").unwrap()];
    let text = format!(
        "{head}[arm.optimise]\n{objective}\nmax_tip_deflection_m = {limit_m}\n\
         gravity_m_s2 = [0.0, -9.81]\nconfigurations_deg = [[0.0, 0.0], [0.0, 20.0], \
         [0.0, 40.0], [0.0, 60.0], [0.0, 80.0], [0.0, 100.0], [0.0, 120.0], [0.0, 140.0]]\n\
         lower_bound_ratio = 0.2\nupper_bound_ratio = 3.0\n"
    );
    linkopt::spec::ArmProblem::from_toml(&text, file).unwrap()
}

#[test]
fn a_sag_limit_at_a_fixed_mass_is_kept_where_it_can_be_and_called_infeasible_where_not() {
    use linkopt::app::arm::optimise;
    // Inactive at the optimum (the best f1 design sags 89.0 mm): converged, to the
    // design without a limit.
    let loose = optimise(&eight_angle_sag_problem(
        "objective = \"max-worst-f1\"",
        0.1,
    ))
    .unwrap()
    .unwrap();
    assert_eq!(
        loose.result.status,
        Status::Converged,
        "{:?}",
        loose.result.kkt
    );
    assert!(
        loose.result.kkt.error() < 1e-8,
        "{:e}",
        loose.result.kkt.error()
    );
    let [_, _, sag] = loose.tip_deflection_m.unwrap();
    assert!(sag > 0.0885 && sag < 0.0895, "{sag}");
    // The lightest links that sag at most 80 mm weigh more than the arm (2.252 against
    // 2.172 kg): at the arm's mass no design sags that little, and the fixed-mass run
    // says so, ending where the sag is least (88.97 mm).
    let light = optimise(&eight_angle_sag_problem(
        "objective = \"min-mass\"\nmin_f1_hz = 0.5",
        0.08,
    ))
    .unwrap()
    .unwrap();
    assert_eq!(light.result.status, Status::Converged);
    let mass = light.arm.links.iter().map(|l| l.mass_kg()).sum::<f64>();
    assert!(mass > 1.03 * light.reference_mass_kg, "{mass}");
    let tight = optimise(&eight_angle_sag_problem(
        "objective = \"max-worst-f1\"",
        0.08,
    ))
    .unwrap()
    .unwrap();
    assert_eq!(tight.result.status, Status::Infeasible);
    let [_, _, least] = tight.tip_deflection_m.unwrap();
    assert!(least > 0.0885 && least < sag, "{least} vs {sag}");
}
