//! Spatial arm files: the serde mirror of [`crate::arm::spatial::SpatialArm`] with a
//! configuration, an optional sweep of one joint angle, a study of the element count and
//! the links' optimisation for the worst configuration.
//!
//! ```toml
//! title = "R-R-R arm"
//! [spatial_arm]
//! modes = 3
//! angles_deg = [0.0, 0.0, 0.0]     # one per joint, in the joints' order
//! [spatial_arm.payload]            # optional: mass on the translations, rotary inertia
//! mass_kg = 0.0                    #  on the three rotations
//! [[spatial_arm.links]]
//! length_m = 0.6
//! elements = 3
//! theory = "timoshenko"            # or "euler-bernoulli" (the default), or "rigid" (a
//!                                  #  rigid body: its elements lend only their mass)
//! shear_coefficient = 0.8333       # Timoshenko only (default 5/6)
//! direction = [1.0, 0.0, 0.0]      # the link's axis with every angle zero (base frame)
//! z_axis = [0.0, 0.0, 1.0]         # the section's z axis then (default: the base Z
//!                                  #  across the link, or X for a link along Z)
//! [spatial_arm.links.material]
//! youngs_modulus_pa = 69e9
//! shear_modulus_pa = 26e9
//! density_kg_m3 = 2710.0
//! [spatial_arm.links.section]      # I_y = ∫z² dA resists deflection along z
//! area_m2 = 4.48e-3
//! iy_m4 = 8.287e-6
//! iz_m4 = 2.108e-5
//! torsion_m4 = 2.9367e-5
//! fibre_y_m = 0.035                # optional: the outermost fibres' distances along y
//! fibre_z_m = 0.02                 #  and z (both; needed by a stress limit)
//! [[spatial_arm.joints]]           # in chain order
//! link = 1                         # the joint sits at this link's root (1-based)
//! axis = [0.0, 1.0, 0.0]           # with every angle zero (base frame)
//! kind = "sprung"                  # or "rigid"
//! translational_stiffness_n_per_m = 3e12
//! drive_stiffness_nm_per_rad = 3e10    # about the axis (0: a free joint)
//! tilt_stiffness_nm_per_rad = 3e11     # about the two directions across it
//! mass_kg = 2.0                    # optional: the joint's mass and rotary inertia (a
//! inertia_kg_m2 = 0.01             #  free joint with inertia at the base is a hub)
//! drive_damping_nms_per_rad = 5.0  # optional: a viscous damper on the drive (the sweep
//!                                  #  then also gives the damped modes)
//! [spatial_arm.sweep]              # as [arm.sweep]; `joint` counts joints
//! [spatial_arm.simulation]         # as [arm.simulation]; `joint` (1-based) names the
//!                                  #  sprung joint whose drive the torque acts on (or
//!                                  #  tip_force_direction with three components)
//! [spatial_arm.convergence]        # the sweep again with every link at these counts
//! elements = [1, 2, 3, 6]
//! [spatial_arm.optimise]           # as [arm.optimise]; bounds on the linear size
//! ```

use super::arm::{
    angles_of, configurations_of, optimise_of, parse_toml, payload_of, read_file, sweep_of,
    ArmOptimiseSpec, ArmPayloadSpec, SweepSpec,
};
use super::{finite, invalid, non_negative, AngleSweep, ArmOptimise};
use crate::arm::frame3d::FrameSection;
use crate::arm::spatial::{SpatialArm, SpatialJoint, SpatialJointKind, SpatialLink};
use crate::error::Result;
use crate::fem::BeamTheory;
use serde::Deserialize;
use std::path::Path;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SpatialArmFile {
    title: Option<String>,
    spatial_arm: SpatialArmSpec,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SpatialArmSpec {
    modes: Option<usize>,
    angles_deg: Option<Vec<f64>>,
    payload: Option<ArmPayloadSpec>,
    links: Vec<LinkSpec>,
    #[serde(default)]
    joints: Vec<JointSpec>,
    sweep: Option<SweepSpec>,
    convergence: Option<ConvergenceSpec>,
    optimise: Option<ArmOptimiseSpec>,
    simulation: Option<super::arm::ArmSimulationSpec>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
enum Theory {
    EulerBernoulli,
    Timoshenko,
    Rigid,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct LinkSpec {
    length_m: f64,
    elements: usize,
    theory: Option<Theory>,
    shear_coefficient: Option<f64>,
    direction: Vec<f64>,
    z_axis: Option<Vec<f64>>,
    material: MaterialSpec,
    section: SectionSpec,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct MaterialSpec {
    youngs_modulus_pa: f64,
    shear_modulus_pa: f64,
    density_kg_m3: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SectionSpec {
    area_m2: f64,
    iy_m4: f64,
    iz_m4: f64,
    torsion_m4: f64,
    fibre_y_m: Option<f64>,
    fibre_z_m: Option<f64>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
enum JointKind {
    Rigid,
    Sprung,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct JointSpec {
    link: usize,
    axis: Vec<f64>,
    kind: JointKind,
    translational_stiffness_n_per_m: Option<f64>,
    drive_stiffness_nm_per_rad: Option<f64>,
    tilt_stiffness_nm_per_rad: Option<f64>,
    /// The joint's mass (kg) and rotary inertia (kg·m²), sprung joints only.
    mass_kg: Option<f64>,
    inertia_kg_m2: Option<f64>,
    /// A viscous damper on the drive's rotation, N·m·s/rad (sprung joints with a drive).
    drive_damping_nms_per_rad: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ConvergenceSpec {
    elements: Vec<usize>,
}

/// A validated spatial arm file.
#[derive(Clone, Debug)]
pub struct SpatialArmProblem {
    pub file: String,
    pub title: String,
    pub arm: SpatialArm,
    pub modes: usize,
    /// The configuration: joint angles, degrees.
    pub angles_deg: Vec<f64>,
    pub sweep: Option<AngleSweep>,
    /// Element counts per link for the convergence study (empty: none).
    pub convergence_elements: Vec<usize>,
    pub optimise: Option<ArmOptimise>,
    /// A viscous damper on every joint's drive, N·m·s/rad (0: none).
    pub drive_damping_nms_per_rad: Vec<f64>,
    /// The arm's motion under a drive torque about `angles_deg`.
    pub simulation: Option<crate::arm::response::ArmSimulation>,
}

impl SpatialArmProblem {
    pub fn from_path(path: &Path) -> Result<SpatialArmProblem> {
        let (text, file) = read_file(path)?;
        SpatialArmProblem::from_toml(&text, &file)
    }

    pub fn from_toml(text: &str, file: &str) -> Result<SpatialArmProblem> {
        let raw: SpatialArmFile = parse_toml(text, file)?;
        raw.validate(file).map_err(|e| e.in_file(file))
    }

    /// The configurations of the sweep (radians), or the file's one configuration.
    pub fn configurations(&self) -> Vec<Vec<f64>> {
        configurations_of(&self.angles_deg, self.sweep.as_ref())
    }

    /// The arm with every link meshed into `n` elements of its reference section.
    pub fn arm_with_elements(&self, n: usize) -> SpatialArm {
        let mut arm = self.arm.clone();
        for l in &mut arm.links {
            l.scales = vec![1.0; n];
        }
        arm
    }
}

/// Whether a file describes a spatial arm (a top-level `[spatial_arm]` table).
pub fn is_spatial_arm_file(text: &str) -> bool {
    toml::from_str::<toml::Table>(text).is_ok_and(|t| t.contains_key("spatial_arm"))
}

/// Whether a file describes a planar arm (a top-level `[arm]` table).
pub fn is_arm_file(text: &str) -> bool {
    toml::from_str::<toml::Table>(text).is_ok_and(|t| t.contains_key("arm"))
}

/// A direction in space: exactly three finite components, not all zero.
fn vector3(field: &str, v: &[f64]) -> Result<[f64; 3]> {
    let v: [f64; 3] = v.try_into().map_err(|_| {
        invalid(
            field,
            format!(
                "a direction in space has 3 components (x, y, z), got {}",
                v.len()
            ),
        )
    })?;
    for (i, x) in v.iter().enumerate() {
        finite(&format!("{field}[{i}]"), *x)?;
    }
    if v.iter().all(|x| *x == 0.0) {
        return Err(invalid(field, "must not be the zero vector"));
    }
    Ok(v)
}

/// Every element's stiffness and mass terms must be representable, as for single links:
/// a torsion constant of 1e300 m⁴ overflows G·J and made every frequency 0 Hz. The error
/// names the section or material field whose value pushed the term out of range.
fn check_frame_scales(spec: &LinkSpec, f: &dyn Fn(&str) -> String) -> Result<()> {
    let usable = crate::error::representable;
    let (m, s) = (&spec.material, &spec.section);
    for (name, v) in spec.positive_fields() {
        if !usable(v) {
            return Err(invalid(
                &f(name),
                format!("{v:e} is {}", crate::error::OUT_OF_SCALE),
            ));
        }
    }
    let h = spec.length_m / spec.elements as f64;
    let terms = [
        (
            "axial stiffness E·A/h",
            m.youngs_modulus_pa * s.area_m2 / h,
            "section.area_m2",
        ),
        (
            "bending stiffness 12·E·Iy/h³",
            12.0 * m.youngs_modulus_pa * s.iy_m4 / (h * h * h),
            "section.iy_m4",
        ),
        (
            "bending stiffness 12·E·Iz/h³",
            12.0 * m.youngs_modulus_pa * s.iz_m4 / (h * h * h),
            "section.iz_m4",
        ),
        (
            "torsional stiffness G·J/h",
            m.shear_modulus_pa * s.torsion_m4 / h,
            "section.torsion_m4",
        ),
        (
            "mass ρ·A·h",
            m.density_kg_m3 * s.area_m2 * h,
            "material.density_kg_m3",
        ),
        (
            "rotary inertia ρ·(Iy + Iz)·h",
            m.density_kg_m3 * (s.iy_m4 + s.iz_m4) * h,
            "material.density_kg_m3",
        ),
    ];
    for (what, v, field) in terms {
        if !usable(v) {
            return Err(invalid(
                &f(field),
                format!(
                    "gives an element {what} of {v:e} (E = {:e} Pa, G = {:e} Pa, ρ = {:e} \
                     kg/m³, h = {h:e} m), {}",
                    m.youngs_modulus_pa,
                    m.shear_modulus_pa,
                    m.density_kg_m3,
                    crate::error::OUT_OF_SCALE
                ),
            ));
        }
    }
    Ok(())
}

impl LinkSpec {
    /// The link's scalar fields that must be positive (and within the computable range),
    /// by their names under the link's table.
    fn positive_fields(&self) -> [(&'static str, f64); 8] {
        let (m, s) = (&self.material, &self.section);
        [
            ("length_m", self.length_m),
            ("material.youngs_modulus_pa", m.youngs_modulus_pa),
            ("material.shear_modulus_pa", m.shear_modulus_pa),
            ("material.density_kg_m3", m.density_kg_m3),
            ("section.area_m2", s.area_m2),
            ("section.iy_m4", s.iy_m4),
            ("section.iz_m4", s.iz_m4),
            ("section.torsion_m4", s.torsion_m4),
        ]
    }

    fn link(&self, i: usize) -> Result<SpatialLink> {
        let f = |name: &str| format!("spatial_arm.links[{i}].{name}");
        if self.elements == 0 || self.elements > 100_000 {
            return Err(invalid(
                &f("elements"),
                format!("must be 1 to 100000, got {}", self.elements),
            ));
        }
        let theory = match (
            self.theory.unwrap_or(Theory::EulerBernoulli),
            self.shear_coefficient,
        ) {
            (Theory::EulerBernoulli, Some(_)) => {
                return Err(invalid(
                    &f("shear_coefficient"),
                    "belongs to theory = \"timoshenko\"",
                ))
            }
            (Theory::EulerBernoulli, None) => BeamTheory::EulerBernoulli,
            (Theory::Rigid, Some(_)) => {
                return Err(invalid(
                    &f("shear_coefficient"),
                    "belongs to theory = \"timoshenko\"",
                ))
            }
            (Theory::Rigid, None) => BeamTheory::Rigid,
            (Theory::Timoshenko, k) => {
                let k = finite(&f("shear_coefficient"), k.unwrap_or(5.0 / 6.0))?;
                if !(k > 0.0 && k <= 1.0) {
                    return Err(invalid(
                        &f("shear_coefficient"),
                        format!("must lie in (0, 1], got {k}"),
                    ));
                }
                BeamTheory::Timoshenko {
                    shear_coefficient: k,
                }
            }
        };
        let direction = vector3(&f("direction"), &self.direction)?;
        let z_axis = match &self.z_axis {
            Some(z) => vector3(&f("z_axis"), z)?,
            None => {
                let norm = direction.iter().map(|x| x * x).sum::<f64>().sqrt();
                if (direction[2] / norm).abs() > 1.0 - 1e-9 {
                    [1.0, 0.0, 0.0]
                } else {
                    [0.0, 0.0, 1.0]
                }
            }
        };
        let (m, s) = (&self.material, &self.section);
        for (name, v) in self.positive_fields() {
            if finite(&f(name), v)? <= 0.0 {
                return Err(invalid(&f(name), format!("must be positive, got {v}")));
            }
        }
        check_frame_scales(self, &f)?;
        let fibre_m = match (s.fibre_y_m, s.fibre_z_m) {
            (None, None) => None,
            (Some(y), Some(z)) => {
                for (name, v) in [("section.fibre_y_m", y), ("section.fibre_z_m", z)] {
                    if finite(&f(name), v)? <= 0.0 {
                        return Err(invalid(&f(name), format!("must be positive, got {v}")));
                    }
                }
                Some([y, z])
            }
            (Some(_), None) => {
                return Err(invalid(
                    &f("section.fibre_z_m"),
                    "is needed with fibre_y_m (the outermost fibres along both axes)",
                ))
            }
            (None, Some(_)) => {
                return Err(invalid(
                    &f("section.fibre_y_m"),
                    "is needed with fibre_z_m (the outermost fibres along both axes)",
                ))
            }
        };
        Ok(SpatialLink {
            length_m: self.length_m,
            youngs_modulus_pa: m.youngs_modulus_pa,
            shear_modulus_pa: m.shear_modulus_pa,
            density_kg_m3: m.density_kg_m3,
            section: FrameSection {
                area_m2: s.area_m2,
                iy_m4: s.iy_m4,
                iz_m4: s.iz_m4,
                torsion_m4: s.torsion_m4,
                fibre_m,
            },
            theory,
            direction,
            z_axis,
            scales: vec![1.0; self.elements],
        })
    }
}

impl JointSpec {
    /// The drive damper (N·m·s/rad, 0 for none): on a sprung joint with a drive only.
    fn drive_damping(&self, j: usize) -> Result<f64> {
        let field = format!("spatial_arm.joints[{j}].drive_damping_nms_per_rad");
        let Some(c) = self.drive_damping_nms_per_rad else {
            return Ok(0.0);
        };
        non_negative(&field, c)?;
        if self.kind == JointKind::Rigid {
            return Err(invalid(&field, "a rigid joint takes no damper"));
        }
        Ok(c)
    }

    fn joint(&self, j: usize, links: usize) -> Result<SpatialJoint> {
        let f = |name: &str| format!("spatial_arm.joints[{j}].{name}");
        if self.link == 0 || self.link > links {
            return Err(invalid(
                &f("link"),
                format!("links run from 1 to {links}, got {}", self.link),
            ));
        }
        let axis = vector3(&f("axis"), &self.axis)?;
        let springs = [
            (
                "translational_stiffness_n_per_m",
                self.translational_stiffness_n_per_m,
            ),
            (
                "drive_stiffness_nm_per_rad",
                self.drive_stiffness_nm_per_rad,
            ),
            ("tilt_stiffness_nm_per_rad", self.tilt_stiffness_nm_per_rad),
        ];
        let kind = match self.kind {
            JointKind::Rigid => {
                if let Some((name, _)) = springs.iter().find(|(_, v)| v.is_some()) {
                    return Err(invalid(&f(name), "a rigid joint has no springs"));
                }
                if self.mass_kg.is_some() || self.inertia_kg_m2.is_some() {
                    return Err(invalid(
                        &f("mass_kg"),
                        "joint masses belong to sprung joints (a weld's mass is the links')",
                    ));
                }
                SpatialJointKind::Rigid
            }
            JointKind::Sprung => {
                let mut k = [0.0; 3];
                for (slot, (name, v)) in k.iter_mut().zip(springs) {
                    let v = v.ok_or_else(|| {
                        invalid(&f(name), "missing: a sprung joint needs all three springs")
                    })?;
                    let v = finite(&f(name), v)?;
                    let free_drive = name == "drive_stiffness_nm_per_rad" && v == 0.0;
                    if v <= 0.0 && !free_drive {
                        return Err(invalid(&f(name), format!("must be positive, got {v}")));
                    }
                    *slot = v;
                }
                let mut lumped = [0.0; 2];
                for (slot, (name, v)) in lumped.iter_mut().zip([
                    ("mass_kg", self.mass_kg),
                    ("inertia_kg_m2", self.inertia_kg_m2),
                ]) {
                    let v = finite(&f(name), v.unwrap_or(0.0))?;
                    if v < 0.0 {
                        return Err(invalid(&f(name), format!("must not be negative, got {v}")));
                    }
                    *slot = v;
                }
                SpatialJointKind::Sprung {
                    translational_n_per_m: k[0],
                    drive_nm_per_rad: k[1],
                    tilt_nm_per_rad: k[2],
                    mass_kg: lumped[0],
                    inertia_kg_m2: lumped[1],
                }
            }
        };
        Ok(SpatialJoint {
            link: self.link - 1,
            axis,
            kind,
        })
    }
}

impl SpatialArmFile {
    fn validate(self, file: &str) -> Result<SpatialArmProblem> {
        let a = self.spatial_arm;
        let modes = a.modes.unwrap_or(3);
        if modes == 0 {
            return Err(invalid(
                "spatial_arm.modes",
                "must ask for at least one mode",
            ));
        }
        if a.links.is_empty() {
            return Err(invalid(
                "spatial_arm.links",
                "an arm needs at least one [[spatial_arm.links]]",
            ));
        }
        let links = a
            .links
            .iter()
            .enumerate()
            .map(|(i, l)| l.link(i))
            .collect::<Result<Vec<_>>>()?;
        let joints = a
            .joints
            .iter()
            .enumerate()
            .map(|(j, s)| s.joint(j, links.len()))
            .collect::<Result<Vec<_>>>()?;
        let drive_damping_nms_per_rad = a
            .joints
            .iter()
            .enumerate()
            .map(|(j, s)| s.drive_damping(j))
            .collect::<Result<Vec<_>>>()?;
        let payload = payload_of(a.payload.as_ref(), "spatial_arm")?;
        let simulation = a
            .simulation
            .as_ref()
            .map(|sim| super::arm::simulation_of(sim, "spatial_arm", file, joints.len(), 3))
            .transpose()?;
        let angles_deg = angles_of(a.angles_deg.as_ref(), "spatial_arm", joints.len(), "joints")?;
        let sweep = a
            .sweep
            .as_ref()
            .map(|s| sweep_of(s, "spatial_arm", joints.len()))
            .transpose()?;
        let optimise = a
            .optimise
            .as_ref()
            .map(|o| optimise_of(o, "spatial_arm", joints.len(), "joints"))
            .transpose()?;
        if optimise.as_ref().is_some_and(|o| o.stress_limit.is_some()) {
            if let Some(i) = links
                .iter()
                .position(|l| !l.is_rigid() && l.section.fibre_m.is_none())
            {
                return Err(invalid(
                    &format!("spatial_arm.links[{i}].section.fibre_y_m"),
                    "is needed by spatial_arm.optimise.max_stress_pa (with fibre_z_m: the \
                     outermost fibres along both section axes)",
                ));
            }
        }
        let convergence_elements = match &a.convergence {
            None => Vec::new(),
            Some(c) => {
                if c.elements.is_empty() {
                    return Err(invalid(
                        "spatial_arm.convergence.elements",
                        "must list at least one element count",
                    ));
                }
                if let Some(n) = c.elements.iter().find(|n| **n == 0 || **n > 10_000) {
                    return Err(invalid(
                        "spatial_arm.convergence.elements",
                        format!("counts must be 1 to 10000, got {n}"),
                    ));
                }
                c.elements.clone()
            }
        };
        let arm = SpatialArm {
            links,
            joints,
            payload,
        };
        arm.validate()?;
        let dofs = 6 * (arm.n_elements() + arm.links.len());
        if modes > dofs / 2 {
            return Err(invalid(
                "spatial_arm.modes",
                format!("asks for {modes} modes of an arm with about {dofs} DOFs"),
            ));
        }
        Ok(SpatialArmProblem {
            file: file.to_string(),
            title: self.title.unwrap_or_default(),
            arm,
            modes,
            angles_deg,
            sweep,
            convergence_elements,
            optimise,
            drive_damping_nms_per_rad,
            simulation,
        })
    }
}
