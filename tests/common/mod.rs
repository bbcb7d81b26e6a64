//! Shared builders for the integration tests.
#![allow(dead_code)]

use linkopt::analysis::{solve_modes, ModalSettings, Modes};
use linkopt::fem::*;

/// Clamped-free roots βL of 1 + cos βL cosh βL = 0 (extended precision).
pub const CLAMPED_ROOTS: [f64; 4] = [
    1.875_104_068_711_961,
    4.694_091_132_974_175,
    7.854_757_438_237_613,
    10.995_540_734_875_467,
];

/// The thesis' section 3.6 link: L = 0.75 m, d = 10 mm, aluminium.
pub fn thesis_link(n: usize) -> Link {
    Link::uniform(
        0.75,
        Material::thesis_aluminium(),
        Section::SolidCircular,
        n,
        0.01,
    )
    .unwrap()
}

pub fn thesis_hub() -> Hub {
    Hub {
        inertia_kg_m2: 0.003,
        radius_m: 0.015,
    }
}

/// Supports that exercise every kind of DOF the sensitivities see: clamped, a free hub,
/// and a hub on a joint spring with a free rotor.
#[allow(dead_code)]
pub fn sensitivity_supports() -> Vec<Support> {
    vec![
        Support::Clamped,
        Support::Hub {
            hub: thesis_hub(),
            joint: None,
        },
        Support::Hub {
            hub: thesis_hub(),
            joint: Some(Joint {
                stiffness_nm_per_rad: 30.0,
                rotor: Rotor::Free {
                    inertia_kg_m2: 0.002,
                },
            }),
        },
    ]
}

/// EI and ρA of a uniform link.
pub fn beam_constants(link: &Link) -> (f64, f64) {
    let p = link.element_properties(0);
    (
        p.youngs_modulus_pa * p.section.inertia_m4,
        p.density_kg_m3 * p.section.area_m2,
    )
}

/// ω² of root γ for a uniform link.
pub fn eigenvalue_of_root(link: &Link, gamma: f64) -> f64 {
    let (ei, ra) = beam_constants(link);
    gamma.powi(4) * ei / (ra * link.length_m().powi(4))
}

pub fn modes_of(link: Link, support: Support, payload: Payload, count: usize) -> (System, Modes) {
    let system = System::new(&Model::new(link, support, payload).unwrap()).unwrap();
    let modes = solve_modes(&system, count, &ModalSettings::default()).unwrap();
    (system, modes)
}

pub fn rel(a: f64, b: f64) -> f64 {
    ((a - b) / b).abs()
}

/// The lowest `count` sign changes of `f` above `start`, scanned in steps of `step` up to
/// `limit` and refined by bisection to the last bit.
pub fn scan_roots(
    f: impl Fn(f64) -> f64,
    start: f64,
    step: f64,
    limit: f64,
    count: usize,
) -> Vec<f64> {
    let mut out = Vec::new();
    let mut lo = start;
    let mut f_lo = f(lo);
    while out.len() < count && lo < limit {
        let hi = lo + step;
        let f_hi = f(hi);
        if f_lo * f_hi < 0.0 {
            let (mut a, mut b, mut fa) = (lo, hi, f_lo);
            for _ in 0..200 {
                let m = 0.5 * (a + b);
                let fm = f(m);
                if fm * fa <= 0.0 {
                    b = m;
                } else {
                    a = m;
                    fa = fm;
                }
            }
            out.push(0.5 * (a + b));
        }
        lo = hi;
        f_lo = f_hi;
    }
    out
}

/// How far the chain coordinates of an arm are from its nodal assembly: the largest entry
/// of Tᵀ K T − K_c relative to the largest of K_c (T the chain map, K the nodal stiffness,
/// K_c the block-diagonal chain stiffness).
pub fn chain_mismatch(
    t: &nalgebra::DMatrix<f64>,
    k: &nalgebra::DMatrix<f64>,
    kc: &nalgebra::DMatrix<f64>,
) -> f64 {
    let diff = t.transpose() * k * t - kc;
    diff.amax() / kc.amax()
}

/// Every edit (`from` → `to`, the first occurrence) of `text` is refused by `read` (given
/// the edited text, to be read as `bad.toml`) with an error that names the file and
/// `field`.
pub fn assert_edits_refused<T>(
    text: &str,
    edits: &[(&str, &str, &str)],
    read: impl Fn(&str) -> linkopt::Result<T>,
) {
    for (from, to, field) in edits {
        assert!(text.contains(from), "no {from}");
        let err = match read(&text.replacen(from, to, 1)) {
            Ok(_) => panic!("{field}: `{from}` → `{to}` was accepted"),
            Err(e) => e.to_string(),
        };
        assert!(
            err.starts_with("bad.toml") && err.contains(field),
            "{field}: {err}"
        );
    }
}

/// [`assert_edits_refused`] for the arm file `file`: refused when read or, failing that,
/// when its `[arm.optimise]` is set up.
pub fn assert_arm_edits_refused(file: &str, edits: &[(&str, &str, &str)]) {
    let text = std::fs::read_to_string(file).unwrap();
    assert_edits_refused(&text, edits, |t| {
        linkopt::spec::ArmProblem::from_toml(t, "bad.toml")
            .and_then(|p| linkopt::app::arm::optimise(&p).map(|_| ()))
    });
}

/// A one-degree-of-freedom arm: a rigid link of 0.75 m with the thesis link's section and
/// a 0.2 kg payload on a hub of 0.002 kg·m² held by the spring k.
pub fn rigid_on_hub(k: f64) -> linkopt::arm::Arm {
    use linkopt::arm::{Arm, ArmBase};
    let mut link = thesis_link(4);
    link.theory = BeamTheory::Rigid;
    Arm {
        base: ArmBase::Hub {
            hub: Hub {
                inertia_kg_m2: 0.002,
                radius_m: 0.0,
            },
            stiffness_nm_per_rad: k,
        },
        links: vec![link],
        joints: vec![],
        payload: Payload {
            mass_kg: 0.2,
            ..Payload::default()
        },
    }
}

/// Aluminium of the spatial-arm tests: E, G (Pa) and density (kg/m³).
pub const SPATIAL_E: f64 = 69e9;
pub const SPATIAL_G: f64 = 26e9;
pub const SPATIAL_DENSITY: f64 = 2710.0;

/// A rectangular section b (along z) × h (along y): I_z = b h³/12 resists deflection
/// along y, the outermost fibres at h/2 and b/2. The torsion constant is taken as the
/// polar moment (a test value only).
pub fn rectangle(b: f64, h: f64) -> linkopt::arm::frame3d::FrameSection {
    linkopt::arm::frame3d::FrameSection {
        area_m2: b * h,
        iy_m4: h * b.powi(3) / 12.0,
        iz_m4: b * h.powi(3) / 12.0,
        torsion_m4: b * h * (b * b + h * h) / 12.0,
        fibre_m: Some([0.5 * h, 0.5 * b]),
    }
}

/// A uniform Euler-Bernoulli spatial link of `n` elements in the spatial-arm tests'
/// aluminium, its section's z axis along the base Z.
pub fn spatial_link(
    length: f64,
    n: usize,
    section: linkopt::arm::frame3d::FrameSection,
    direction: [f64; 3],
) -> linkopt::arm::spatial::SpatialLink {
    linkopt::arm::spatial::SpatialLink {
        length_m: length,
        youngs_modulus_pa: SPATIAL_E,
        shear_modulus_pa: SPATIAL_G,
        density_kg_m3: SPATIAL_DENSITY,
        section,
        theory: BeamTheory::EulerBernoulli,
        direction,
        z_axis: [0.0, 0.0, 1.0],
        scales: vec![1.0; n],
    }
}

/// A free joint at the root of `link` about `axis`: springs of 1e16 N/m and 1e14 N·m/rad
/// stand in for a rigid connection across it (harmless in chain coordinates; their
/// flexibility, not rounding, sets the differences from the planar models' rigid ones).
pub fn free_spatial_joint(link: usize, axis: [f64; 3]) -> linkopt::arm::spatial::SpatialJoint {
    linkopt::arm::spatial::SpatialJoint {
        link,
        axis,
        kind: linkopt::arm::spatial::SpatialJointKind::Sprung {
            translational_n_per_m: 1e16,
            drive_nm_per_rad: 0.0,
            tilt_nm_per_rad: 1e14,
            mass_kg: 0.0,
            inertia_kg_m2: 0.0,
        },
    }
}

/// The committed `stresses.csv` of `dir` is the one `files` (an arm run's files) holds.
pub fn assert_committed_stresses(files: &[(&str, Vec<u8>)], dir: &std::path::Path) {
    let (_, stresses) = files
        .iter()
        .find(|(name, _)| *name == "stresses.csv")
        .expect("a stress-limited run writes stresses.csv");
    assert_eq!(
        String::from_utf8(stresses.clone()).unwrap(),
        std::fs::read_to_string(dir.join("stresses.csv")).unwrap()
    );
}
