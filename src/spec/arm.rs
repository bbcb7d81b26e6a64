//! Arm files: the serde mirror of a planar arm (links, joints, base, payload, a
//! configuration and an optional sweep of one joint angle) and its validation.
//!
//! ```toml
//! title = "two-link arm"
//! [arm]
//! modes = 3
//! base = "clamped"               # or "hub", with [arm.hub] (inertia_kg_m2, radius_m,
//!                                #  stiffness_nm_per_rad: 0 for a free hub,
//!                                #  damping_nms_per_rad: an optional damper)
//! angles_deg = [0.0, 0.0]        # joint angles: link i to link i − 1 (link 1 to the X axis)
//! [arm.payload]
//! mass_kg = 5.0
//! [[arm.links]]                  # each a [link] table of a problem file (beam =
//!                                #  "rigid": a rigid link, its elements mass only)
//! length_m = 1.0
//! elements = 50
//! [arm.links.material]
//! youngs_modulus_pa = 71.1e9
//! density_kg_m3 = 2715.0
//! [arm.links.section]
//! kind = "rectangular"
//! width_m = 0.02
//! height_m = 0.02
//! [[arm.joints]]                 # one between each pair of links
//! kind = "revolute"              # or "rigid"
//! stiffness_nm_per_rad = 1.0e4    # 0: a free joint (a rigid-body mode, left out)
//! mass_kg = 0.5                  # optional: the joint's mass and rotary inertia
//! inertia_kg_m2 = 1.0e-4
//! damping_nms_per_rad = 2.0      # optional: a viscous damper on the joint's rotation
//! [arm.optimise]                 # the links for the worst case (optional)
//! objective = "max-worst-f1"     # at mass_factor x the mass; or "min-mass" with min_f1_hz
//! configurations_deg = [[0.0, 0.0], [0.0, 90.0]]
//! payloads_kg = [0.0, 5.0]       # each with every configuration (default: [arm.payload])
//! max_tip_deflection_m = 0.01    # optional: the static tip deflection in every case under
//! tip_force_n = [0.0, -49.05]    #   a tip force (N, base frame), gravity on every mass
//! gravity_m_s2 = [0.0, -9.81]    #   (m/s², the deflection then measured along it), or both
//! max_stress_pa = 1.0e8          # optional: the largest stress N/A ± Mc/I in the links under
//! stress_ks_parameter = 50.0     #   the same load in every case (KS-smoothed)
//! [arm.simulation]               # optional: the arm's motion about `angles_deg` under a
//! duration_s = 2.0               #   torque at one joint (numbered as the angles: 1 the
//! time_step_s = 1.0e-3           #   hub, k the joint between links k − 1 and k)
//! joint = 2
//! [arm.simulation.torque]        # as [simulation.torque] of a link file
//! kind = "trapezoidal"
//! amplitude_nm = 5.0
//! duration_s = 0.5
//!                                # or, for `joint` and [arm.simulation.torque], a push
//!                                #   on the tip: tip_force_direction = [0.0, -1.0] and
//!                                #   [arm.simulation.force] with amplitude_n for
//!                                #   amplitude_nm
//! [arm.sweep]                    # frequencies against one joint angle
//! joint = 2
//! from_deg = -150.0
//! to_deg = 150.0
//! samples = 61
//! ```

use super::link::{link_of, rename};
use super::{finite, invalid, non_negative, positive, LinkSpec};
use crate::arm::damping::ArmDamping;
use crate::arm::{Arm, ArmBase, ArmJoint};
use crate::error::{Error, Result};
use crate::fem::{Hub, Payload};
use serde::Deserialize;
use std::path::Path;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ArmFile {
    title: Option<String>,
    arm: ArmSpec,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ArmSpec {
    modes: Option<usize>,
    base: Option<BaseKind>,
    hub: Option<ArmHubSpec>,
    angles_deg: Option<Vec<f64>>,
    payload: Option<ArmPayloadSpec>,
    links: Vec<LinkSpec>,
    #[serde(default)]
    joints: Vec<ArmJointSpec>,
    sweep: Option<SweepSpec>,
    optimise: Option<ArmOptimiseSpec>,
    simulation: Option<ArmSimulationSpec>,
}

/// `[arm.simulation]`: the arm's motion under a torque at one joint or a force on the tip.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct ArmSimulationSpec {
    duration_s: f64,
    time_step_s: Option<f64>,
    /// The driven joint, numbered as the joint angles (1: the hub), with `torque`.
    joint: Option<usize>,
    output_interval_s: Option<f64>,
    torque: Option<crate::spec::simulation::TorqueSpec>,
    /// Or a force on the tip along this direction (base frame), with `force`.
    tip_force_direction: Option<Vec<f64>>,
    force: Option<crate::spec::simulation::ForceSpec>,
}

/// `[arm.optimise]`: maximise the lowest f1 over the configurations at the arm's mass.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct ArmOptimiseSpec {
    /// "max-worst-f1" (the default) or "min-mass" (with `min_f1_hz`).
    objective: Option<ArmObjectiveKind>,
    min_f1_hz: Option<f64>,
    configurations_deg: Vec<Vec<f64>>,
    /// Payload masses, kg, each analysed in every configuration (the arm's own payload
    /// by default).
    payloads_kg: Option<Vec<f64>>,
    mass_factor: Option<f64>,
    lower_bound_ratio: Option<f64>,
    upper_bound_ratio: Option<f64>,
    /// A static tip deflection limit in every case (m), under `tip_force_n`.
    max_tip_deflection_m: Option<f64>,
    /// The tip force of the deflection limit, N, in the base frame ([F_X, F_Y] for a
    /// planar arm, [F_X, F_Y, F_Z] for a spatial one).
    tip_force_n: Option<Vec<f64>>,
    /// Gravity on every mass of the arm (links, joints, payload), m/s², in the base frame:
    /// the deflection is then measured along it.
    gravity_m_s2: Option<Vec<f64>>,
    /// A stress limit in every case (Pa), under the same load.
    max_stress_pa: Option<f64>,
    /// The KS parameter of the stress limit (default 50).
    stress_ks_parameter: Option<f64>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
enum ArmObjectiveKind {
    MaxWorstF1,
    MinMass,
}

/// The validated `[arm.optimise]`.
#[derive(Clone, Debug, PartialEq)]
pub struct ArmOptimise {
    /// Configurations (joint angles, rad) whose lowest f1 is maximised.
    pub configurations_rad: Vec<Vec<f64>>,
    /// Payload masses (kg) of the cases; empty: the arm's own payload.
    pub payloads_kg: Vec<f64>,
    /// The frequency floor (Hz) of a minimum-mass design; None: the highest worst f1 at
    /// `mass_factor` times the file's mass.
    pub min_f1_hz: Option<f64>,
    pub mass_factor: f64,
    pub lower_bound_ratio: f64,
    pub upper_bound_ratio: f64,
    /// The static load (tip force, gravity) and the largest tip deflection under it (m)
    /// in every case.
    pub deflection_limit: Option<(crate::arm::StaticLoad, f64)>,
    /// The static load, the largest stress in the links under it (Pa) in every case and
    /// the KS parameter of its aggregate.
    pub stress_limit: Option<(crate::arm::StaticLoad, f64, f64)>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
enum BaseKind {
    Clamped,
    Hub,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ArmHubSpec {
    inertia_kg_m2: f64,
    #[serde(default)]
    radius_m: f64,
    stiffness_nm_per_rad: f64,
    /// A viscous damper on the hub's rotation, N·m·s/rad.
    damping_nms_per_rad: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct ArmPayloadSpec {
    #[serde(default)]
    mass_kg: f64,
    #[serde(default)]
    inertia_kg_m2: f64,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
enum JointKind {
    Revolute,
    Rigid,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ArmJointSpec {
    kind: JointKind,
    stiffness_nm_per_rad: Option<f64>,
    /// The joint's mass (kg) and rotary inertia (kg·m²), revolute joints only.
    mass_kg: Option<f64>,
    inertia_kg_m2: Option<f64>,
    /// A viscous damper on the joint's relative rotation, N·m·s/rad (revolute joints).
    damping_nms_per_rad: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct SweepSpec {
    joint: usize,
    from_deg: f64,
    to_deg: f64,
    samples: usize,
}

/// A sweep of one joint angle, the others held at the file's configuration.
#[derive(Clone, Debug, PartialEq)]
pub struct AngleSweep {
    /// The joint (0-based) whose angle varies.
    pub joint: usize,
    pub angles_deg: Vec<f64>,
}

/// A validated arm file.
#[derive(Clone, Debug)]
pub struct ArmProblem {
    pub file: String,
    pub title: String,
    pub arm: Arm,
    pub modes: usize,
    /// The configuration: joint angles, degrees.
    pub angles_deg: Vec<f64>,
    pub sweep: Option<AngleSweep>,
    pub optimise: Option<ArmOptimise>,
    /// Dampers at the joints and the hub (none by default): the sweep then also gives
    /// the damped modes.
    pub damping: crate::arm::damping::ArmDamping,
    /// The arm's motion under a joint torque about `angles_deg`.
    pub simulation: Option<crate::arm::response::ArmSimulation>,
}

/// Arm problems built in code: an [`Arm`] of links and joints, the defaults of a file
/// that sets nothing else.
///
/// ```
/// use linkopt::arm::{Arm, ArmBase, ArmJoint};
/// use linkopt::fem::{Link, Material, Payload, Section};
/// use linkopt::spec::{ArmOptimise, ArmProblem};
///
/// let material = Material {
///     youngs_modulus_pa: 71.1e9,
///     density_kg_m3: 2710.0,
///     shear_modulus_pa: None,
/// };
/// let link = Link::uniform(0.5, material, Section::SolidCircular, 10, 0.010).unwrap();
/// let arm = Arm {
///     base: ArmBase::Clamped,
///     links: vec![link.clone(), link],
///     joints: vec![ArmJoint::Rigid],
///     payload: Payload::default(),
/// };
/// let problem = ArmProblem::new("two welded links", arm)
///     .unwrap()
///     .with_optimise(ArmOptimise::max_worst_f1(&[vec![0.0, 0.0]]));
/// assert_eq!(problem.angles_deg, [0.0, 0.0]);
/// ```
impl ArmProblem {
    /// The arm in its straight configuration (every joint angle 0), four modes, no sweep,
    /// no optimisation, no damping, no simulation; `title` names it in messages and
    /// outputs.
    pub fn new(title: &str, arm: Arm) -> Result<ArmProblem> {
        arm.validate().map_err(|e| e.in_file(title))?;
        let angles = arm.links.len();
        Ok(ArmProblem {
            file: title.to_string(),
            title: title.to_string(),
            arm,
            modes: 4,
            angles_deg: vec![0.0; angles],
            sweep: None,
            optimise: None,
            damping: crate::arm::damping::ArmDamping::default(),
            simulation: None,
        })
    }

    /// The same problem with this optimisation.
    pub fn with_optimise(self, optimise: ArmOptimise) -> ArmProblem {
        ArmProblem {
            optimise: Some(optimise),
            ..self
        }
    }
}

impl ArmOptimise {
    /// The highest worst first frequency over `configurations_deg` (joint angles, degrees)
    /// at the arm's own mass and payload, each element's size between 0.2 and 3 times the
    /// reference's: the defaults of `[arm.optimise]`.
    pub fn max_worst_f1(configurations_deg: &[Vec<f64>]) -> ArmOptimise {
        ArmOptimise {
            configurations_rad: configurations_deg
                .iter()
                .map(|c| c.iter().map(|a| a.to_radians()).collect())
                .collect(),
            payloads_kg: Vec::new(),
            min_f1_hz: None,
            mass_factor: 1.0,
            lower_bound_ratio: 0.2,
            upper_bound_ratio: 3.0,
            deflection_limit: None,
            stress_limit: None,
        }
    }
}

impl ArmProblem {
    pub fn from_path(path: &Path) -> Result<ArmProblem> {
        let (text, file) = read_file(path)?;
        ArmProblem::from_toml(&text, &file)
    }

    pub fn from_toml(text: &str, file: &str) -> Result<ArmProblem> {
        let raw: ArmFile = parse_toml(text, file)?;
        raw.validate(file).map_err(|e| e.in_file(file))
    }

    /// The configurations of the sweep (radians), or the file's one configuration.
    pub fn configurations(&self) -> Vec<Vec<f64>> {
        configurations_of(&self.angles_deg, self.sweep.as_ref())
    }
}

/// The configurations (radians) of a sweep from `angles_deg`, or that one configuration.
pub(super) fn configurations_of(angles_deg: &[f64], sweep: Option<&AngleSweep>) -> Vec<Vec<f64>> {
    let base: Vec<f64> = angles_deg.iter().map(|a| a.to_radians()).collect();
    match sweep {
        None => vec![base],
        Some(s) => s
            .angles_deg
            .iter()
            .map(|a| {
                let mut c = base.clone();
                c[s.joint] = a.to_radians();
                c
            })
            .collect(),
    }
}

/// Joint `i` of the file (0-based), its damper added to `damping`.
fn joint_of(i: usize, j: &ArmJointSpec, damping: &mut ArmDamping) -> Result<ArmJoint> {
    let damper = |field: &str, v: Option<f64>| non_negative(field, v.unwrap_or(0.0));
    let field = format!("arm.joints[{i}].damping_nms_per_rad");
    if j.kind == JointKind::Rigid && j.damping_nms_per_rad.is_some() {
        return Err(invalid(&field, "a rigid joint takes no damper"));
    }
    damping
        .joints_nms_per_rad
        .push(damper(&field, j.damping_nms_per_rad)?);
    let field = format!("arm.joints[{i}].stiffness_nm_per_rad");
    if j.kind == JointKind::Rigid && (j.mass_kg.is_some() || j.inertia_kg_m2.is_some()) {
        return Err(invalid(
            &format!("arm.joints[{i}].mass_kg"),
            "joint masses belong to revolute joints (a weld's mass is the links')",
        ));
    }
    let mut lumped = [0.0; 2];
    for (slot, (name, v)) in lumped
        .iter_mut()
        .zip([("mass_kg", j.mass_kg), ("inertia_kg_m2", j.inertia_kg_m2)])
    {
        let f = format!("arm.joints[{i}].{name}");
        let v = finite(&f, v.unwrap_or(0.0))?;
        if v < 0.0 {
            return Err(invalid(&f, format!("must not be negative, got {v}")));
        }
        *slot = v;
    }
    Ok(match (j.kind, j.stiffness_nm_per_rad) {
        (JointKind::Rigid, None) => ArmJoint::Rigid,
        (JointKind::Rigid, Some(_)) => {
            return Err(invalid(&field, "a rigid joint has no stiffness"))
        }
        (JointKind::Revolute, None) => {
            return Err(invalid(
                &field,
                "missing: a revolute joint needs its spring",
            ))
        }
        (JointKind::Revolute, Some(k)) => {
            if finite(&field, k)? < 0.0 {
                return Err(invalid(
                    &field,
                    format!("must not be negative (0: a free joint), got {k}"),
                ));
            }
            ArmJoint::Revolute {
                stiffness_nm_per_rad: k,
                mass_kg: lumped[0],
                inertia_kg_m2: lumped[1],
            }
        }
    })
}

/// The file's base (`base`, `[arm.hub]`), the hub's damper set in `damping`.
fn base_of(
    base: Option<BaseKind>,
    hub: Option<&ArmHubSpec>,
    damping: &mut ArmDamping,
) -> Result<ArmBase> {
    Ok(match (base.unwrap_or(BaseKind::Clamped), hub) {
        (BaseKind::Clamped, None) => ArmBase::Clamped,
        (BaseKind::Clamped, Some(_)) => {
            return Err(invalid("arm.hub", "belongs to base = \"hub\""))
        }
        (BaseKind::Hub, None) => {
            return Err(invalid(
                "arm.hub",
                "missing: base = \"hub\" needs an [arm.hub]",
            ))
        }
        (BaseKind::Hub, Some(h)) => {
            non_negative("arm.hub.inertia_kg_m2", h.inertia_kg_m2)?;
            non_negative("arm.hub.radius_m", h.radius_m)?;
            let k = finite("arm.hub.stiffness_nm_per_rad", h.stiffness_nm_per_rad)?;
            if k < 0.0 {
                return Err(invalid(
                    "arm.hub.stiffness_nm_per_rad",
                    format!("must not be negative (0: a free hub), got {k}"),
                ));
            }
            damping.hub_nms_per_rad = non_negative(
                "arm.hub.damping_nms_per_rad",
                h.damping_nms_per_rad.unwrap_or(0.0),
            )?;
            ArmBase::Hub {
                hub: Hub {
                    inertia_kg_m2: h.inertia_kg_m2,
                    radius_m: h.radius_m,
                },
                stiffness_nm_per_rad: k,
            }
        }
    })
}

impl ArmFile {
    fn validate(self, file: &str) -> Result<ArmProblem> {
        let a = self.arm;
        let modes = a.modes.unwrap_or(3);
        if modes == 0 {
            return Err(invalid("arm.modes", "must ask for at least one mode"));
        }
        if a.links.is_empty() {
            return Err(invalid(
                "arm.links",
                "an arm needs at least one [[arm.links]]",
            ));
        }
        let mut links = Vec::with_capacity(a.links.len());
        for (i, l) in a.links.iter().enumerate() {
            let link = link_of(l, modes).map_err(|e| {
                rename(e, |f| {
                    format!("arm.links[{i}].{}", f.trim_start_matches("link."))
                })
            })?;
            links.push(link);
        }
        // Each link fits on its own; the arm's one model holds them all.
        let total: usize = links.iter().map(|l| l.n_elements()).sum();
        crate::fem::memory::check_model_size(total, modes).map_err(|reason| Error::TooLarge {
            file: None,
            field: "arm.links".into(),
            reason: format!("the links' {reason}"),
        })?;
        if a.joints.len() + 1 != links.len() {
            return Err(invalid(
                "arm.joints",
                format!(
                    "{} [[arm.joints]] for {} links: give one between each pair",
                    a.joints.len(),
                    links.len()
                ),
            ));
        }
        let mut damping = ArmDamping::default();
        let joints = a
            .joints
            .iter()
            .enumerate()
            .map(|(i, j)| joint_of(i, j, &mut damping))
            .collect::<Result<Vec<_>>>()?;
        let base = base_of(a.base, a.hub.as_ref(), &mut damping)?;
        let payload = payload_of(a.payload.as_ref(), "arm")?;
        let angles_deg = angles_of(a.angles_deg.as_ref(), "arm", links.len(), "links")?;
        let sweep = a
            .sweep
            .as_ref()
            .map(|sw| sweep_of(sw, "arm", links.len()))
            .transpose()?;
        let optimise = a
            .optimise
            .as_ref()
            .map(|o| optimise_of(o, "arm", links.len(), "links"))
            .transpose()?;
        let simulation = a
            .simulation
            .as_ref()
            .map(|sim| simulation_of(sim, "arm", file, links.len(), 2))
            .transpose()?;
        let arm = Arm {
            base,
            links,
            joints,
            payload,
        };
        arm.validate()?;
        let dofs: usize = arm.links.iter().map(|l| 3 * l.n_elements()).sum();
        if modes > dofs {
            return Err(invalid(
                "arm.modes",
                format!("asks for {modes} modes of an arm with about {dofs} DOFs"),
            ));
        }
        Ok(ArmProblem {
            file: file.to_string(),
            title: self.title.unwrap_or_default(),
            arm,
            modes,
            angles_deg,
            sweep,
            optimise,
            damping,
            simulation,
        })
    }
}

/// A validated `[<prefix>.simulation]` of an arm of `joints` joint angles (a table
/// torque's file is read relative to `file`'s folder).
pub(super) fn simulation_of(
    sim: &ArmSimulationSpec,
    prefix: &str,
    file: &str,
    joints: usize,
    dimension: usize,
) -> Result<crate::arm::response::ArmSimulation> {
    use crate::arm::response::ArmInput;
    let duration = positive(&format!("{prefix}.simulation.duration_s"), sim.duration_s)?;
    let h = positive(
        &format!("{prefix}.simulation.time_step_s"),
        sim.time_step_s.unwrap_or(1e-3),
    )?;
    let steps = (duration / h).round();
    if !(1.0..=crate::spec::simulation::MAX_STEPS as f64).contains(&steps) {
        return Err(invalid(
            &format!("{prefix}.simulation.time_step_s"),
            format!(
                "{steps} steps over {duration} s: between 1 and {} are run",
                crate::spec::simulation::MAX_STEPS
            ),
        ));
    }
    let output_every = match sim.output_interval_s {
        None => ((steps / 2000.0).round() as usize).max(1),
        Some(dt) => {
            let every =
                (positive(&format!("{prefix}.simulation.output_interval_s"), dt)? / h).round();
            if every < 1.0 {
                return Err(invalid(
                    &format!("{prefix}.simulation.output_interval_s"),
                    format!("{dt} s is shorter than the time step {h} s"),
                ));
            }
            every as usize
        }
    };
    let base = Path::new(file).parent();
    let field = |name: &str| format!("{prefix}.simulation.{name}");
    let (input, torque) = match (
        &sim.joint,
        &sim.torque,
        &sim.tip_force_direction,
        &sim.force,
    ) {
        (Some(joint), Some(torque), None, None) => {
            if !(1..=joints).contains(joint) {
                return Err(invalid(
                    &field("joint"),
                    format!("must name a joint 1 … {joints}, got {joint}"),
                ));
            }
            (
                ArmInput::JointTorque { joint: *joint },
                torque.validate_as(base, &field("torque"))?,
            )
        }
        (None, None, Some(direction), Some(force)) => {
            let name = field("tip_force_direction");
            arm_vector(&name, direction, dimension)?;
            let norm = direction.iter().map(|v| v * v).sum::<f64>().sqrt();
            if norm == 0.0 {
                return Err(invalid(&name, "must not be the zero vector"));
            }
            (
                ArmInput::TipForce {
                    direction: direction.iter().map(|v| v / norm).collect(),
                },
                force.validate_as(base, &field("force"))?,
            )
        }
        (Some(_), None, ..) => {
            return Err(invalid(&field("torque"), "missing: the joint's torque"))
        }
        (None, Some(_), ..) => {
            return Err(invalid(
                &field("joint"),
                "missing: the joint the torque drives",
            ))
        }
        (None, None, Some(_), None) => {
            return Err(invalid(&field("force"), "missing: the tip force's history"))
        }
        (None, None, None, Some(_)) => {
            return Err(invalid(
                &field("tip_force_direction"),
                "missing: the direction of the tip force",
            ))
        }
        (None, None, None, None) => {
            return Err(invalid(
                &field("joint"),
                "missing: a simulation drives a joint (`joint` and `torque`) or pushes the \
                 tip (`tip_force_direction` and `force`)",
            ))
        }
        (Some(_), Some(_), ..) => {
            return Err(invalid(
                &field("tip_force_direction"),
                "one input at a time: a joint torque or a tip force, not both",
            ))
        }
    };
    Ok(crate::arm::response::ArmSimulation {
        duration_s: duration,
        time_step_s: h,
        output_every,
        input,
        torque,
    })
}

/// A vector in an arm's base frame: `dimension` (2 planar, 3 spatial) finite components.
fn arm_vector(field: &str, v: &[f64], dimension: usize) -> Result<()> {
    if v.len() != dimension {
        return Err(invalid(
            field,
            format!(
                "has {} components; a {} arm's has {dimension}",
                v.len(),
                if dimension == 2 { "planar" } else { "spatial" }
            ),
        ));
    }
    for &x in v {
        finite(field, x)?;
    }
    Ok(())
}

/// A validated `[<prefix>.sweep]` over one of `angles` joint angles.
pub(super) fn sweep_of(s: &SweepSpec, prefix: &str, angles: usize) -> Result<AngleSweep> {
    if s.joint == 0 || s.joint > angles {
        return Err(invalid(
            &format!("{prefix}.sweep.joint"),
            format!("joints run from 1 to {}, got {}", angles, s.joint),
        ));
    }
    let (from, to) = (
        finite(&format!("{prefix}.sweep.from_deg"), s.from_deg)?,
        finite(&format!("{prefix}.sweep.to_deg"), s.to_deg)?,
    );
    if !(2..=10_000).contains(&s.samples) || to <= from {
        return Err(invalid(
            &format!("{prefix}.sweep.samples"),
            format!(
                "needs from_deg < to_deg and 2 to 10000 samples, got {from} … {to} \
                     with {}",
                s.samples
            ),
        ));
    }
    let step = (to - from) / (s.samples - 1) as f64;
    Ok(AngleSweep {
        joint: s.joint - 1,
        angles_deg: (0..s.samples).map(|i| from + step * i as f64).collect(),
    })
}

/// A validated `[<prefix>.optimise]` whose configurations have `angles` angles (one per
/// `what`: links or joints).
pub(super) fn optimise_of(
    o: &ArmOptimiseSpec,
    prefix: &str,
    angles: usize,
    what: &str,
) -> Result<ArmOptimise> {
    let configurations_rad = optimised_configurations(o, prefix, angles, what)?;
    let mass_factor = finite(
        &format!("{prefix}.optimise.mass_factor"),
        o.mass_factor.unwrap_or(1.0),
    )?;
    if mass_factor <= 0.0 {
        return Err(invalid(
            &format!("{prefix}.optimise.mass_factor"),
            format!("must be positive, got {mass_factor}"),
        ));
    }
    let lo = finite(
        &format!("{prefix}.optimise.lower_bound_ratio"),
        o.lower_bound_ratio.unwrap_or(0.2),
    )?;
    let hi = finite(
        &format!("{prefix}.optimise.upper_bound_ratio"),
        o.upper_bound_ratio.unwrap_or(3.0),
    )?;
    if !(lo > 0.0 && lo <= 1.0 && hi >= 1.0) {
        return Err(invalid(
            &format!("{prefix}.optimise.lower_bound_ratio"),
            format!("bounds {lo} … {hi} must hold the file's design (lo ≤ 1 ≤ hi)"),
        ));
    }
    let payloads_kg = payloads_of(o, prefix)?;
    let min_f1_hz = frequency_floor_of(o, prefix)?;
    let (deflection_limit, stress_limit) = limits_of(o, prefix)?;
    Ok(ArmOptimise {
        configurations_rad,
        payloads_kg,
        min_f1_hz,
        mass_factor,
        lower_bound_ratio: lo,
        upper_bound_ratio: hi,
        deflection_limit,
        stress_limit,
    })
}

/// The configurations optimised for, each of `angles` angles (degrees in the file,
/// radians out).
fn optimised_configurations(
    o: &ArmOptimiseSpec,
    prefix: &str,
    angles: usize,
    what: &str,
) -> Result<Vec<Vec<f64>>> {
    if o.configurations_deg.is_empty() {
        return Err(invalid(
            &format!("{prefix}.optimise.configurations_deg"),
            "must list at least one configuration",
        ));
    }
    let mut configurations_rad = Vec::with_capacity(o.configurations_deg.len());
    for (i, c) in o.configurations_deg.iter().enumerate() {
        let field = format!("{prefix}.optimise.configurations_deg[{i}]");
        if c.len() != angles {
            return Err(invalid(
                &field,
                format!("has {} angles for {} {what}", c.len(), angles),
            ));
        }
        let mut rad = Vec::with_capacity(c.len());
        for &x in c {
            rad.push(finite(&field, x)?.to_radians());
        }
        configurations_rad.push(rad);
    }
    Ok(configurations_rad)
}

/// The payload cases in kg (empty: the arm's own payload).
fn payloads_of(o: &ArmOptimiseSpec, prefix: &str) -> Result<Vec<f64>> {
    let mut payloads_kg = Vec::new();
    for (i, &m) in o.payloads_kg.iter().flatten().enumerate() {
        let field = format!("{prefix}.optimise.payloads_kg[{i}]");
        if finite(&field, m)? < 0.0 {
            return Err(invalid(&field, format!("must not be negative, got {m}")));
        }
        if m > crate::error::SCALE_LIMIT {
            return Err(invalid(
                &field,
                format!("{m:e} kg is {}", crate::error::OUT_OF_SCALE),
            ));
        }
        payloads_kg.push(m);
    }
    if o.payloads_kg.as_ref().is_some_and(|p| p.is_empty()) {
        return Err(invalid(
            &format!("{prefix}.optimise.payloads_kg"),
            "must list at least one payload (leave it out for the arm's own)",
        ));
    }
    Ok(payloads_kg)
}

/// The frequency floor of a minimum-mass design (none for the worst-f1 objective, which
/// takes none).
fn frequency_floor_of(o: &ArmOptimiseSpec, prefix: &str) -> Result<Option<f64>> {
    let objective = o.objective.unwrap_or(ArmObjectiveKind::MaxWorstF1);
    match (objective, o.min_f1_hz) {
        (ArmObjectiveKind::MaxWorstF1, None) => Ok(None),
        (ArmObjectiveKind::MaxWorstF1, Some(_)) => Err(invalid(
            &format!("{prefix}.optimise.min_f1_hz"),
            "belongs to objective = \"min-mass\"",
        )),
        (ArmObjectiveKind::MinMass, None) => Err(invalid(
            &format!("{prefix}.optimise.min_f1_hz"),
            "missing: objective = \"min-mass\" needs the frequency floor",
        )),
        (ArmObjectiveKind::MinMass, Some(f)) => {
            let field = format!("{prefix}.optimise.min_f1_hz");
            if finite(&field, f)? <= 0.0 {
                return Err(invalid(&field, format!("must be positive, got {f}")));
            }
            if o.mass_factor.is_some() {
                return Err(invalid(
                    &format!("{prefix}.optimise.mass_factor"),
                    "belongs to objective = \"max-worst-f1\" (a minimum-mass design has no budget)",
                ));
            }
            Ok(Some(f))
        }
    }
}

/// A deflection limit on the worst tip deflection, a stress limit, or both.
type Limits = (
    Option<(crate::arm::StaticLoad, f64)>,
    Option<(crate::arm::StaticLoad, f64, f64)>,
);

/// The static load and the deflection and stress limits it is the load of: the load and
/// a limit need each other.
fn limits_of(o: &ArmOptimiseSpec, prefix: &str) -> Result<Limits> {
    let dimension = if prefix == "arm" { 2 } else { 3 };
    let vector_of = |name: &str, v: &Option<Vec<f64>>| -> Result<Option<Vec<f64>>> {
        let Some(v) = v else { return Ok(None) };
        arm_vector(&format!("{prefix}.optimise.{name}"), v, dimension)?;
        Ok(Some(v.clone()))
    };
    let force = vector_of("tip_force_n", &o.tip_force_n)?;
    let gravity = vector_of("gravity_m_s2", &o.gravity_m_s2)?;
    if o.stress_ks_parameter.is_some() && o.max_stress_pa.is_none() {
        return Err(invalid(
            &format!("{prefix}.optimise.stress_ks_parameter"),
            "belongs to max_stress_pa",
        ));
    }
    let has_load = force.is_some() || gravity.is_some();
    let limits = o.max_tip_deflection_m.is_some() || o.max_stress_pa.is_some();
    if limits && !has_load {
        let limit = if o.max_tip_deflection_m.is_some() {
            "max_tip_deflection_m"
        } else {
            "max_stress_pa"
        };
        return Err(invalid(
            &format!("{prefix}.optimise.tip_force_n"),
            format!("missing: {limit} needs a load (tip_force_n, gravity_m_s2 or both)"),
        ));
    }
    if has_load && !limits {
        return Err(invalid(
            &format!("{prefix}.optimise.max_tip_deflection_m"),
            "missing: tip_force_n and gravity_m_s2 are the load of a tip deflection limit \
             (or of max_stress_pa)",
        ));
    }
    if !has_load {
        return Ok((None, None));
    }
    let zero = vec![0.0; dimension];
    let load = crate::arm::StaticLoad {
        tip_force_n: force.unwrap_or_else(|| zero.clone()),
        gravity_m_s2: gravity.unwrap_or(zero),
    };
    load.check(dimension).map_err(|e| match e {
        Error::Invalid { field, reason, .. } => {
            invalid(&format!("{prefix}.optimise.{field}"), reason)
        }
        other => other,
    })?;
    let optimise_positive = |name: &str, v: f64| positive(&format!("{prefix}.optimise.{name}"), v);
    let deflection_limit = match o.max_tip_deflection_m {
        Some(max) => Some((
            load.clone(),
            optimise_positive("max_tip_deflection_m", max)?,
        )),
        None => None,
    };
    let stress_limit = match o.max_stress_pa {
        Some(max) => {
            let rho = o.stress_ks_parameter.unwrap_or(50.0);
            let field = format!("{prefix}.optimise.stress_ks_parameter");
            if !(finite(&field, rho)? >= 1.0 && rho <= 1e4) {
                return Err(invalid(&field, format!("must lie in 1 … 1e4, got {rho}")));
            }
            Some((load.clone(), optimise_positive("max_stress_pa", max)?, rho))
        }
        None => None,
    };
    Ok((deflection_limit, stress_limit))
}

/// A validated `[<prefix>.payload]` (none: no payload).
pub(super) fn payload_of(p: Option<&ArmPayloadSpec>, prefix: &str) -> Result<Payload> {
    let Some(p) = p else {
        return Ok(Payload::default());
    };
    for (name, v) in [("mass_kg", p.mass_kg), ("inertia_kg_m2", p.inertia_kg_m2)] {
        let field = format!("{prefix}.payload.{name}");
        if finite(&field, v)? < 0.0 {
            return Err(invalid(&field, format!("must not be negative, got {v}")));
        }
        if v > crate::error::SCALE_LIMIT {
            return Err(invalid(
                &field,
                format!("{v:e} is {}", crate::error::OUT_OF_SCALE),
            ));
        }
    }
    Ok(Payload {
        mass_kg: p.mass_kg,
        inertia_kg_m2: p.inertia_kg_m2,
        offset_m: 0.0,
    })
}

/// A validated `<prefix>.angles_deg`: `count` finite angles, one per `what` (zeros when
/// left out).
pub(super) fn angles_of(
    v: Option<&Vec<f64>>,
    prefix: &str,
    count: usize,
    what: &str,
) -> Result<Vec<f64>> {
    let Some(v) = v else {
        return Ok(vec![0.0; count]);
    };
    let field = format!("{prefix}.angles_deg");
    if v.len() != count {
        return Err(invalid(
            &field,
            format!("has {} angles for {count} {what}", v.len()),
        ));
    }
    for (i, &x) in v.iter().enumerate() {
        finite(&format!("{field}[{i}]"), x)?;
    }
    Ok(v.clone())
}

/// A file's text and its name as errors give it.
pub(super) fn read_file(path: &Path) -> Result<(String, String)> {
    let text = crate::io::read_input(path)?;
    Ok((text, path.display().to_string()))
}

/// The serde mirror of a TOML file, a syntax or schema error naming `file`.
pub(super) fn parse_toml<T: serde::de::DeserializeOwned>(text: &str, file: &str) -> Result<T> {
    toml::from_str(text).map_err(|e| Error::Parse {
        file: file.to_string(),
        message: e.to_string().trim_end().to_string(),
    })
}
