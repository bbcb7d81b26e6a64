//! Stresses in spatial arms under static loads: a cantilever's corner stress against
//! closed form in both bending planes with an axial force, a planar configuration
//! against the planar arm, and the gradient against central differences.

mod common;
use common::*;
use linkopt::arm::spatial::{SpatialArm, SpatialJoint, SpatialJointKind};
use linkopt::arm::stress::ArmStress;
use linkopt::arm::{Arm, ArmBase, ArmJoint, StaticLoad};
use linkopt::fem::*;

const RHO: f64 = 50.0;

fn stress(
    arm: &SpatialArm,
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

#[test]
fn a_cantilever_carries_its_closed_form_corner_stress() {
    // Along X, section y = Y, z = Z: a tip force (F_x, F_y, F_z) gives at the root
    // N = F_x, |M_z| = |F_y| L, |M_y| = |F_z| L, the largest corner stress
    // F_x/A + |F_y| L c_y/I_z + |F_z| L c_z/I_y.
    let (b, h, length) = (0.03, 0.02, 0.8);
    let s = rectangle(b, h);
    let arm = SpatialArm {
        links: vec![spatial_link(length, 12, s, [1.0, 0.0, 0.0])],
        joints: vec![],
        payload: Payload::default(),
    };
    let [cy, cz] = s.fibre_m.unwrap();
    for force in [[0.0, 3.0, 0.0], [0.0, 0.0, -2.0], [40.0, -3.0, 2.0]] {
        let expected = force[0] / s.area_m2
            + force[1].abs() * length * cy / s.iz_m4
            + force[2].abs() * length * cz / s.iy_m4;
        let load = StaticLoad::tip_force(force.to_vec());
        let r = stress(&arm, &[], &load, expected, false);
        println!("{force:?}: {:.1e}", rel(r.maximum_pa, expected));
        assert!(
            rel(r.maximum_pa, expected) < 1e-12,
            "{force:?}: {} against {expected}",
            r.maximum_pa
        );
        assert!(r.ks_pa >= r.maximum_pa);
        assert!(r.ks_pa <= r.maximum_pa + expected * (8.0 * 12.0_f64).ln() / RHO);
    }
}

#[test]
fn a_planar_configuration_has_the_planar_arms_stresses() {
    // Two links in the X-Y plane, the elbow sprung about Z; section b = 0.06 across the
    // plane, h = 0.02 in it. In the plane M_y = 0, so each planar fibre value is two of
    // the spatial corners': the same maximum, and σ_KS higher by exactly σ_ref ln 2/ρ.
    let material = Material {
        youngs_modulus_pa: SPATIAL_E,
        density_kg_m3: SPATIAL_DENSITY,
        shear_modulus_pa: Some(SPATIAL_G),
    };
    let l = Link::uniform(
        0.5,
        material,
        Section::Rectangular { width_m: 0.06 },
        10,
        0.02,
    )
    .unwrap();
    let k = 5e4;
    let planar = Arm {
        base: ArmBase::Clamped,
        links: vec![l.clone(), l],
        joints: vec![ArmJoint::Revolute {
            stiffness_nm_per_rad: k,
            mass_kg: 0.0,
            inertia_kg_m2: 0.0,
        }],
        payload: Payload {
            mass_kg: 0.3,
            ..Payload::default()
        },
    };
    let first = spatial_link(0.5, 10, rectangle(0.06, 0.02), [1.0, 0.0, 0.0]);
    let elbow = SpatialJoint {
        link: 1,
        axis: [0.0, 0.0, 1.0],
        kind: SpatialJointKind::Sprung {
            translational_n_per_m: 1e16,
            drive_nm_per_rad: k,
            tilt_nm_per_rad: 1e14,
            mass_kg: 0.0,
            inertia_kg_m2: 0.0,
        },
    };
    let spatial = SpatialArm {
        links: vec![first.clone(), first],
        joints: vec![elbow],
        payload: planar.payload,
    };
    let reference = 1e7;
    for angle in [0.0, 0.9] {
        let (pf, sf) = (vec![3.0, -20.0], vec![3.0, -20.0, 0.0]);
        let (pg, sg) = (vec![0.0, -9.81], vec![0.0, -9.81, 0.0]);
        let p_load = StaticLoad {
            tip_force_n: pf,
            gravity_m_s2: pg,
        };
        let s_load = StaticLoad {
            tip_force_n: sf,
            gravity_m_s2: sg,
        };
        let system = planar.assemble(&[0.0, angle]).unwrap();
        let r = system.tip_deflection(&p_load).unwrap();
        let p = system
            .stress(&planar, &p_load, &r, RHO, reference, false)
            .unwrap();
        let s = stress(&spatial, &[angle], &s_load, reference, false);
        println!(
            "{angle}: maximum {:.1e}, KS {:.1e}",
            rel(s.maximum_pa, p.maximum_pa),
            rel(s.ks_pa - reference * 2.0_f64.ln() / RHO, p.ks_pa)
        );
        assert!(
            rel(s.maximum_pa, p.maximum_pa) < 1e-12,
            "{angle}: {} against {}",
            s.maximum_pa,
            p.maximum_pa
        );
        let shift = reference * 2.0_f64.ln() / RHO;
        assert!(
            (s.ks_pa - p.ks_pa - shift).abs() < 1e-12 * p.ks_pa,
            "{angle}: {} against {} + {shift}",
            s.ks_pa,
            p.ks_pa
        );
    }
}

#[test]
fn the_stress_gradient_matches_central_differences() {
    // Two tapered links out of every base plane, sprung joints, gravity and a skew tip
    // force, Euler-Bernoulli and Timoshenko.
    for theory in [
        BeamTheory::EulerBernoulli,
        BeamTheory::Timoshenko {
            shear_coefficient: 5.0 / 6.0,
        },
    ] {
        let sprung = |link, axis| SpatialJoint {
            link,
            axis,
            kind: SpatialJointKind::Sprung {
                translational_n_per_m: 3e9,
                drive_nm_per_rad: 3e4,
                tilt_nm_per_rad: 3e5,
                mass_kg: 0.2,
                inertia_kg_m2: 1e-4,
            },
        };
        let mut first = spatial_link(0.6, 5, rectangle(0.03, 0.05), [1.0, 0.0, 0.0]);
        let mut second = spatial_link(0.5, 5, rectangle(0.025, 0.04), [1.0, 0.0, 0.0]);
        for (e, s) in first.scales.iter_mut().enumerate() {
            *s = 1.2 - 0.08 * e as f64;
        }
        for (e, s) in second.scales.iter_mut().enumerate() {
            *s = 0.9 + 0.05 * e as f64;
        }
        first.theory = theory;
        second.theory = theory;
        let arm = SpatialArm {
            links: vec![first, second],
            joints: vec![
                sprung(0, [0.0, 0.0, 1.0]),
                sprung(0, [0.0, 1.0, 0.0]),
                sprung(1, [0.0, 1.0, 0.0]),
            ],
            payload: Payload {
                mass_kg: 1.5,
                inertia_kg_m2: 1e-3,
                offset_m: 0.0,
            },
        };
        let load = StaticLoad {
            tip_force_n: vec![3.0, -5.0, 4.0],
            gravity_m_s2: vec![0.0, 0.0, -9.81],
        };
        let angles = [0.4, -0.3, 1.1];
        let base = stress(&arm, &angles, &load, 1e7, true);
        assert_eq!(base.gradient.len(), 10);
        let largest = base.gradient.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        let mut worst: f64 = 0.0;
        for k in 0..10 {
            let (l, e) = (k / 5, k % 5);
            let h = 1e-6 * arm.links[l].scales[e];
            let at = |d: f64| {
                let mut a = arm.clone();
                a.links[l].scales[e] += d;
                stress(&a, &angles, &load, 1e7, false).ks_pa
            };
            let fd = (at(h) - at(-h)) / (2.0 * h);
            worst = worst.max((fd - base.gradient[k]).abs() / largest);
        }
        println!("{theory:?}: stress gradient error {worst:.1e} of the largest entry");
        assert!(worst < 1e-6, "{worst:e}");
    }
}

const FILE: &str = "problems/spatial-two-link-arm-stress-limit.toml";

#[test]
fn the_committed_stress_limited_spatial_arm_is_what_the_code_produces() {
    use linkopt::app::arm::optimise_spatial;
    use linkopt::output::arm::{arm_files, spatial_design_csv};
    let p = linkopt::spec::SpatialArmProblem::from_path(std::path::Path::new(FILE)).unwrap();
    let design = optimise_spatial(&p).unwrap().unwrap();
    assert_eq!(design.result.status, linkopt::optim::Status::Converged);
    let ([limit, before, after], rho) = design.stress_pa.unwrap();
    // The uniform arm straight: the root carries (m g L + ρ A g L²/2) c/I, L = 2 m, as in
    // the planar problem.
    let s = &p.arm.links[0].section;
    let c = s.fibre_m.unwrap()[1];
    let root = (5.0 * 9.81 * 2.0 + 2715.0 * s.area_m2 * 9.81 * 2.0) * c / s.iy_m4;
    assert!(rel(before, root) < 1e-12, "{before} vs {root}");
    // The KS row binds: the largest stress lies below the limit by less than the KS bound.
    assert!(after <= limit && after >= limit * (1.0 - (16.0 * 100.0_f64).ln() / rho));
    assert!(design.arm.mass_kg() < 0.8 * p.arm.mass_kg());
    let dir = std::path::Path::new("results/arm/spatial-two-link-arm-stress-limit");
    let saved = std::fs::read_to_string(dir.join("design.csv")).unwrap();
    let fresh = spatial_design_csv(&design).unwrap();
    assert_eq!(String::from_utf8(fresh).unwrap(), saved);
    let files = arm_files(&p.view(), &design.sweep, Some(&design), spatial_design_csv).unwrap();
    assert_committed_stresses(&files, dir);
}

#[test]
fn a_stress_limit_needs_both_fibre_distances() {
    let text = std::fs::read_to_string(FILE).unwrap();
    assert_edits_refused(
        &text,
        &[
            (
                "fibre_y_m = 0.01\nfibre_z_m = 0.01\n",
                "",
                "spatial_arm.links[0].section.fibre_y_m",
            ),
            (
                "fibre_z_m = 0.01\n",
                "",
                "spatial_arm.links[0].section.fibre_z_m",
            ),
            (
                "fibre_y_m = 0.01",
                "fibre_y_m = -0.01",
                "spatial_arm.links[0].section.fibre_y_m",
            ),
        ],
        |t| linkopt::spec::SpatialArmProblem::from_toml(t, "bad.toml"),
    );
}
