//! Problem files: the serde mirror of `problems/*.toml` and its validation.
//!
//! A problem file names one link, its hub (and optional flexible joint), the payload cases
//! and the analyses wanted. Unknown fields are rejected, so a misspelt key is an error
//! rather than a silently ignored setting. Every validation error names the file, the
//! dotted field path and the reason.
//!
//! ```toml
//! title = "uniform link"
//! [link]
//! length_m = 0.75
//! elements = 20                  # or element_lengths_m = [...]
//! [link.material]
//! youngs_modulus_pa = 71.1e9
//! density_kg_m3 = 2710.0
//! [link.section]
//! kind = "solid-circular"        # "hollow-circular", "rectangular"
//! diameter_m = 0.010             # or diameters_m = [...] per element
//! [hub]
//! inertia_kg_m2 = 0.003
//! radius_m = 0.015
//! [payload]
//! ratios = [0.0, 0.2]            # µ = tip mass / link mass; or masses_kg = [...]
//! [analysis]
//! modes = 4
//! tip_force_n = 1.0
//! ```

use crate::error::{Error, Result};
use crate::fem::{EndSupports, Hub, Joint, Link, Payload, Rotor};
use serde::Deserialize;
use std::path::Path;

mod arm;
mod file;
pub use file::AnyProblem;
pub(crate) mod link;
pub use arm::{AngleSweep, ArmOptimise, ArmProblem};
mod spatial_arm;
pub use spatial_arm::{is_arm_file, is_spatial_arm_file, SpatialArmProblem};
mod optimise;
mod simulation;
mod supports;
pub use optimise::{ConfigurationKind, MassKind, ObjectiveKind, OptimiseSpec, VariablesKind};
pub use simulation::{
    FrequencyResponseSettings, FrequencyResponseSpec, SimulationSettings, SimulationSpec, MAX_STEPS,
};
pub use supports::SupportsSpec;

/// `[pareto]`: the front between two responses, traced by the ε-constraint method on the
/// `[optimise]` section's mass budget, bounds and case.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParetoSpec {
    pub first: ParetoGoal,
    pub second: ParetoGoal,
    /// Points on the front, end points included (default 11).
    pub points: Option<usize>,
}

/// `{ maximise = "beam_f1_hz" }` or `{ minimise = "tip_deflection_m" }`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParetoGoal {
    pub maximise: Option<String>,
    pub minimise: Option<String>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProblemFile {
    pub title: Option<String>,
    pub link: LinkSpec,
    pub hub: Option<HubSpec>,
    pub joint: Option<JointSpec>,
    pub supports: Option<SupportsSpec>,
    pub payload: Option<PayloadSpec>,
    pub analysis: Option<AnalysisSpec>,
    pub optimise: Option<OptimiseSpec>,
    pub pareto: Option<ParetoSpec>,
    pub simulation: Option<SimulationSpec>,
    pub frequency_response: Option<FrequencyResponseSpec>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinkSpec {
    pub length_m: f64,
    pub elements: Option<usize>,
    pub element_lengths_m: Option<Vec<f64>>,
    /// "euler-bernoulli" (default) or "timoshenko".
    pub beam: Option<BeamKind>,
    /// κ of the Timoshenko element (default: Cowper's for the section, 5/6 for a rectangle).
    pub shear_coefficient: Option<f64>,
    pub material: MaterialSpec,
    pub section: SectionSpec,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum BeamKind {
    EulerBernoulli,
    Timoshenko,
    /// A link that does not deform (arms only): its elements carry mass, no stiffness.
    Rigid,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialSpec {
    pub youngs_modulus_pa: f64,
    pub density_kg_m3: f64,
    pub shear_modulus_pa: Option<f64>,
}

/// `[link.section]`. One flat table (rather than a serde enum tagged by `kind`) so that
/// a misspelt key is reported at its own line; which keys belong to which kind is
/// checked in validation.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SectionSpec {
    pub kind: SectionKind,
    pub diameter_m: Option<f64>,
    pub diameters_m: Option<Vec<f64>>,
    pub outer_diameter_m: Option<f64>,
    pub outer_diameters_m: Option<Vec<f64>>,
    pub wall_thickness_ratio: Option<f64>,
    pub wall_thickness_m: Option<f64>,
    pub width_m: Option<f64>,
    pub height_m: Option<f64>,
    pub heights_m: Option<Vec<f64>>,
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SectionKind {
    #[default]
    SolidCircular,
    HollowCircular,
    Rectangular,
}

impl SectionKind {
    fn name(self) -> &'static str {
        match self {
            SectionKind::SolidCircular => "solid-circular",
            SectionKind::HollowCircular => "hollow-circular",
            SectionKind::Rectangular => "rectangular",
        }
    }

    /// The keys a section of this kind takes besides `kind`.
    fn keys(self) -> &'static [&'static str] {
        match self {
            SectionKind::SolidCircular => &["diameter_m", "diameters_m"],
            SectionKind::HollowCircular => &[
                "outer_diameter_m",
                "outer_diameters_m",
                "wall_thickness_ratio",
                "wall_thickness_m",
            ],
            SectionKind::Rectangular => &["width_m", "height_m", "heights_m"],
        }
    }
}

impl SectionSpec {
    /// The keys given, in the order of the struct.
    fn given(&self) -> Vec<&'static str> {
        let mut keys = Vec::new();
        let mut note = |present: bool, key: &'static str| {
            if present {
                keys.push(key)
            }
        };
        note(self.diameter_m.is_some(), "diameter_m");
        note(self.diameters_m.is_some(), "diameters_m");
        note(self.outer_diameter_m.is_some(), "outer_diameter_m");
        note(self.outer_diameters_m.is_some(), "outer_diameters_m");
        note(self.wall_thickness_ratio.is_some(), "wall_thickness_ratio");
        note(self.wall_thickness_m.is_some(), "wall_thickness_m");
        note(self.width_m.is_some(), "width_m");
        note(self.height_m.is_some(), "height_m");
        note(self.heights_m.is_some(), "heights_m");
        keys
    }
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HubSpec {
    pub inertia_kg_m2: f64,
    #[serde(default)]
    pub radius_m: f64,
}

#[derive(Debug, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RotorKind {
    Fixed,
    Free,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointSpec {
    pub stiffness_nm_per_rad: f64,
    pub rotor: RotorKind,
    pub rotor_inertia_kg_m2: Option<f64>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PayloadSpec {
    pub ratios: Option<Vec<f64>>,
    pub masses_kg: Option<Vec<f64>>,
    #[serde(default)]
    pub inertia_kg_m2: f64,
    #[serde(default)]
    pub offset_m: f64,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AnalysisSpec {
    pub modes: Option<usize>,
    pub tip_force_n: Option<f64>,
    /// ρ of the KS function that smooths the largest bending stress (default 50).
    pub stress_ks_parameter: Option<f64>,
    /// Compressive tip load of the buckling analysis, N (the payload's weight is added).
    pub buckling_tip_load_n: Option<f64>,
    /// Gravity along the link towards the root for the buckling analysis, m/s².
    pub gravity_m_s2: Option<f64>,
    /// Gravity across the link in the static load case, m/s², in the direction of a
    /// positive tip force: the link's own weight and the payload's join the tip force
    /// (0 by default: the tip force alone).
    pub static_gravity_m_s2: Option<f64>,
}

/// One payload case: the tip mass and its ratio to the link's mass.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PayloadCase {
    /// µ = m_tip / reference link mass.
    pub ratio: f64,
    pub payload: Payload,
}

/// A validated problem, ready to build models from.
#[derive(Clone, Debug)]
pub struct Problem {
    /// The file it came from, for messages.
    pub file: String,
    pub title: String,
    /// The link as specified (the reference link of the mass budget).
    pub link: Link,
    pub hub: Option<Hub>,
    pub joint: Option<Joint>,
    /// The ends of the beam configuration (clamped-free unless `[supports]` says so).
    pub supports: EndSupports,
    pub payloads: Vec<PayloadCase>,
    /// Number of elastic modes to report per configuration.
    pub modes: usize,
    /// Static tip force for the tip-deflection analysis, N.
    pub tip_force_n: f64,
    /// ρ of the KS function of `bending_stress_pa`.
    pub stress_ks_parameter: f64,
    /// Tip load (N) and gravity (m/s²) of the buckling analysis, when given.
    pub buckling_loads: Option<(f64, f64)>,
    /// Gravity across the link in the static load case, m/s² (0: the tip force alone).
    pub static_gravity_m_s2: f64,
    /// The optimisation block, if any (validated when the design problem is built).
    pub optimise: Option<OptimiseSpec>,
    /// The Pareto study, if any (validated when the front is traced).
    pub pareto: Option<ParetoSpec>,
    /// The hub-torque simulation, if any (validated with the file).
    pub simulation: Option<SimulationSettings>,
    /// The harmonic-torque response, if any (validated with the file).
    pub frequency_response: Option<FrequencyResponseSettings>,
    /// What the file says that linkopt accepts but does not act on (shown to the user).
    pub warnings: Vec<String>,
    /// SHA-256 of the file's text: the identity of the problem that shards record.
    pub source_sha256: String,
}

/// Problems built in code rather than read from a file: the file's tables as plain data,
/// every field not set left at its default (what an absent key means in a file).
///
/// ```
/// use linkopt::spec::{HubSpec, LinkSpec, MaterialSpec, ProblemFile};
///
/// let mut file = ProblemFile::new(LinkSpec::solid_circular(
///     0.75,
///     20,
///     0.010,
///     MaterialSpec::new(71.1e9, 2710.0),
/// ));
/// file.hub = Some(HubSpec { inertia_kg_m2: 0.003, radius_m: 0.015 });
/// let problem = file.into_problem("uniform link").unwrap();
/// assert_eq!(problem.link.n_elements(), 20);
/// // 0.75 m × π (5 mm)² × 2710 kg/m³
/// assert!((problem.link.mass_kg() - 0.159_632_18).abs() < 1e-8);
/// ```
impl ProblemFile {
    /// A problem of one link, nothing else set (a clamped cantilever, no payload).
    pub fn new(link: LinkSpec) -> ProblemFile {
        ProblemFile {
            link,
            ..ProblemFile::default()
        }
    }

    /// Validate the problem as a file with these tables would be; `name` stands for the
    /// file in messages and outputs. Its identity (what shards record) is the SHA-256 of
    /// the tables as given.
    pub fn into_problem(self, name: &str) -> Result<Problem> {
        let identity = crate::study::shard::sha256_hex(format!("{self:?}").as_bytes());
        let mut problem = self.validate(None).map_err(|e| e.in_file(name))?;
        problem.file = name.to_string();
        problem.source_sha256 = identity;
        Ok(problem)
    }
}

impl LinkSpec {
    /// A solid circular link of `elements` equal elements and one diameter.
    pub fn solid_circular(
        length_m: f64,
        elements: usize,
        diameter_m: f64,
        material: MaterialSpec,
    ) -> LinkSpec {
        LinkSpec {
            length_m,
            elements: Some(elements),
            material,
            section: SectionSpec {
                kind: SectionKind::SolidCircular,
                diameter_m: Some(diameter_m),
                ..SectionSpec::default()
            },
            ..LinkSpec::default()
        }
    }
}

impl MaterialSpec {
    /// An isotropic material of Young's modulus E (Pa) and density ρ (kg/m³).
    pub fn new(youngs_modulus_pa: f64, density_kg_m3: f64) -> MaterialSpec {
        MaterialSpec {
            youngs_modulus_pa,
            density_kg_m3,
            shear_modulus_pa: None,
        }
    }
}

impl Problem {
    /// The title for plots and tables: the file's `title`, or the file name without one.
    pub fn display_title(&self) -> String {
        title_or_name(&self.title, &self.file)
    }

    /// The SQP settings of `[optimise.solver]`, the defaults where the file has none.
    pub fn sqp_settings(&self) -> crate::optim::SqpSettings {
        self.optimise
            .as_ref()
            .and_then(|o| o.solver)
            .unwrap_or_default()
    }

    /// Read and validate a problem file.
    pub fn from_path(path: &Path) -> Result<Problem> {
        let file = path.display().to_string();
        let text = crate::io::read_input(path)?;
        Problem::from_toml(&text, &file)
    }

    /// Parse and validate problem text; `file` names it in messages.
    pub fn from_toml(text: &str, file: &str) -> Result<Problem> {
        let raw: ProblemFile = toml::from_str(text).map_err(|e| Error::Parse {
            file: file.to_string(),
            message: e.to_string().trim_end().to_string(),
        })?;
        let base = Path::new(file).parent();
        raw.validate(base)
            .map_err(|e| e.in_file(file))
            .map(|mut p| {
                p.file = file.to_string();
                p.source_sha256 = source_identity(text, &p);
                p
            })
    }

    /// Replace the mesh of the link by `n` equal elements (design sampled at midpoints);
    /// payload masses, bounds, the mass budget and a given start design keep their
    /// meaning (the start design is sampled the same way).
    pub fn remesh(&mut self, n: usize) -> Result<()> {
        let argument = |reason: String| Error::argument("--elements", reason);
        if n == 0 {
            return Err(argument("must be at least 1, got 0".into()));
        }
        crate::fem::memory::check_model_size(n, self.modes).map_err(argument)?;
        crate::analysis::modal::check_mode_count(self.modes, 2 * n).map_err(|e| match e {
            Error::Invalid { reason, .. } => argument(format!(
                "{n} elements are too few for the {} modes of analysis.modes: {reason}",
                self.modes
            )),
            other => other,
        })?;
        let old = self.link.clone();
        self.link = old.remeshed(n).map_err(|e| e.in_file(&self.file))?;
        if let Some(start) = self.optimise.as_mut().and_then(|o| o.start_m.as_mut()) {
            if start.len() == old.n_elements() {
                let resampled = old
                    .with_design(start.clone())
                    .and_then(|l| l.remeshed(n))
                    .map_err(|e| e.in_file(&self.file))?;
                *start = resampled.design;
            }
        }
        Ok(())
    }
}

pub(crate) fn invalid(field: &str, reason: impl Into<String>) -> Error {
    Error::invalid(field, reason)
}

pub(crate) fn finite(field: &str, v: f64) -> Result<f64> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(invalid(field, format!("must be a finite number, got {v}")))
    }
}

pub(crate) fn non_negative(field: &str, v: f64) -> Result<f64> {
    if finite(field, v)? < 0.0 {
        return Err(invalid(field, format!("must not be negative, got {v}")));
    }
    Ok(v)
}

pub(crate) fn positive(field: &str, v: f64) -> Result<f64> {
    if finite(field, v)? <= 0.0 {
        return Err(invalid(field, format!("must be positive, got {v}")));
    }
    Ok(v)
}

impl ProblemFile {
    fn validate(self, base: Option<&Path>) -> Result<Problem> {
        let modes = self.analysis.as_ref().and_then(|a| a.modes).unwrap_or(4);
        let link = link::link_of(&self.link, modes)?;
        if link.is_rigid() {
            return Err(invalid(
                "link.beam",
                "a rigid link belongs to an arm ([[arm.links]]); a single link must deform",
            ));
        }
        let n = link.n_elements();
        let mut warnings = Vec::new();
        if self.link.material.shear_modulus_pa.is_some()
            && self.link.beam != Some(BeamKind::Timoshenko)
        {
            warnings.push(
                "link.material.shear_modulus_pa is not used: the Euler-Bernoulli element \
                 ignores shear deformation (beam = \"timoshenko\" uses it)"
                    .to_string(),
            );
        }

        let hub = self.hub.as_ref().map(HubSpec::validate).transpose()?;
        let joint = match &self.joint {
            None => None,
            Some(j) => Some(j.validate(hub.is_some())?),
        };

        let supports = match &self.supports {
            None => EndSupports::default(),
            Some(s) => s.validate()?,
        };
        let link_mass = link.mass_kg();
        let payloads = match &self.payload {
            None => vec![PayloadCase {
                ratio: 0.0,
                payload: Payload::default(),
            }],
            Some(p) => p.cases(link_mass)?,
        };
        // The hub's reach enters the mass matrix beside the link's own terms.
        if let Some(h) = &hub {
            let heaviest = payloads
                .iter()
                .map(|c| c.payload.mass_kg)
                .fold(0.0, f64::max);
            let reach = h.radius_m + link.length_m();
            let about_axis = (link_mass + heaviest) * reach * reach;
            if !(about_axis.is_finite() && about_axis <= crate::error::SCALE_LIMIT) {
                return Err(invalid(
                    "hub.radius_m",
                    format!(
                        "{:e} m puts the link's tip {reach:e} m from the hub's axis: its rotary \
                         inertia about the axis, {about_axis:e} kg m², is {}",
                        h.radius_m,
                        crate::error::OUT_OF_SCALE
                    ),
                ));
            }
        }
        // The cantilever has the fewest elastic DOFs (2 per element) of the configurations.
        crate::analysis::modal::check_mode_count(modes, 2 * n).map_err(|e| match e {
            Error::Invalid { reason, .. } => invalid("analysis.modes", reason),
            other => other,
        })?;
        let AnalysisSettings {
            tip_force_n,
            stress_ks_parameter,
            buckling_loads,
            static_gravity_m_s2,
        } = analysis_settings(self.analysis.as_ref(), &supports)?;
        let simulation = match &self.simulation {
            None => None,
            Some(s) => {
                if hub.is_none() {
                    return Err(invalid(
                        "simulation",
                        "a simulation drives the hub with a torque: add a [hub] section",
                    ));
                }
                Some(s.validate(base)?)
            }
        };
        let frequency_response = match &self.frequency_response {
            None => None,
            Some(f) => {
                if hub.is_none() {
                    return Err(invalid(
                        "frequency_response",
                        "the response to a hub torque needs a [hub] section",
                    ));
                }
                Some(f.validate()?)
            }
        };
        Ok(Problem {
            file: String::new(),
            title: self.title.unwrap_or_default(),
            link,
            hub,
            joint,
            supports,
            payloads,
            modes,
            tip_force_n,
            stress_ks_parameter,
            buckling_loads,
            static_gravity_m_s2,
            optimise: self.optimise,
            pareto: self.pareto,
            simulation,
            frequency_response,
            warnings,
            source_sha256: String::new(),
        })
    }
}

impl HubSpec {
    /// The hub: non-negative inertia and radius, the inertia within scale.
    fn validate(&self) -> Result<Hub> {
        let h = self;
        non_negative("hub.inertia_kg_m2", h.inertia_kg_m2)?;
        non_negative("hub.radius_m", h.radius_m)?;
        if h.inertia_kg_m2 > crate::error::SCALE_LIMIT {
            return Err(invalid(
                "hub.inertia_kg_m2",
                format!(
                    "{:e} kg m² is {}",
                    h.inertia_kg_m2,
                    crate::error::OUT_OF_SCALE
                ),
            ));
        }
        Ok(Hub {
            inertia_kg_m2: h.inertia_kg_m2,
            radius_m: h.radius_m,
        })
    }
}

impl JointSpec {
    /// The joint between the hub and the link (`has_hub`: the file has a [hub]).
    fn validate(&self, has_hub: bool) -> Result<Joint> {
        let j = self;
        let hub_is_none = !has_hub;
        if hub_is_none {
            return Err(invalid(
                "joint",
                "a joint drives the hub: add a [hub] section",
            ));
        }
        let k = finite("joint.stiffness_nm_per_rad", j.stiffness_nm_per_rad)?;
        if k <= 0.0 {
            return Err(invalid(
                "joint.stiffness_nm_per_rad",
                format!("must be positive (leave out [joint] for a free hub), got {k}"),
            ));
        }
        let rotor = match (&j.rotor, j.rotor_inertia_kg_m2) {
            (RotorKind::Fixed, None) => Rotor::Fixed,
            (RotorKind::Fixed, Some(_)) => {
                return Err(invalid(
                    "joint.rotor_inertia_kg_m2",
                    "a fixed rotor has no inertia to give",
                ))
            }
            (RotorKind::Free, None) => {
                return Err(invalid(
                    "joint.rotor_inertia_kg_m2",
                    "missing: a free rotor needs its inertia",
                ))
            }
            (RotorKind::Free, Some(i)) => {
                if finite("joint.rotor_inertia_kg_m2", i)? <= 0.0 {
                    return Err(invalid(
                        "joint.rotor_inertia_kg_m2",
                        format!("must be positive, got {i}"),
                    ));
                }
                Rotor::Free { inertia_kg_m2: i }
            }
        };
        Ok(Joint {
            stiffness_nm_per_rad: k,
            rotor,
        })
    }
}

impl PayloadSpec {
    /// The payload cases, each as a ratio µ and a tip mass of the link of mass `link_mass`.
    fn cases(&self, link_mass: f64) -> Result<Vec<PayloadCase>> {
        let p = self;
        non_negative("payload.inertia_kg_m2", p.inertia_kg_m2)?;
        non_negative("payload.offset_m", p.offset_m)?;
        let (values, as_ratio, name) = match (&p.ratios, &p.masses_kg) {
            (Some(r), None) => (r, true, "payload.ratios"),
            (None, Some(m)) => (m, false, "payload.masses_kg"),
            _ => {
                return Err(invalid(
                    "payload.ratios",
                    "give exactly one of `ratios` (µ = tip mass / link mass) and `masses_kg`",
                ))
            }
        };
        if values.is_empty() {
            return Err(invalid(name, "must list at least one case"));
        }
        let mut cases = Vec::with_capacity(values.len());
        for (i, &v) in values.iter().enumerate() {
            let field = format!("{name}[{i}]");
            if finite(&field, v)? < 0.0 {
                return Err(invalid(&field, format!("must not be negative, got {v}")));
            }
            let (ratio, mass) = if as_ratio {
                (v, v * link_mass)
            } else {
                (v / link_mass, v)
            };
            if !(ratio.is_finite() && mass.is_finite()) {
                return Err(invalid(
                    &field,
                    format!(
                        "{v:e} gives a payload of {mass:e} kg, {ratio:e} times the \
                         link's {link_mass:e} kg: outside the range of double precision"
                    ),
                ));
            }
            // The payload enters the mass matrix beside the link's own terms.
            let rotary = p.inertia_kg_m2 + mass * p.offset_m * p.offset_m;
            if mass > crate::error::SCALE_LIMIT || rotary > crate::error::SCALE_LIMIT {
                return Err(invalid(
                    &field,
                    format!(
                        "gives a payload of {mass:e} kg (rotary inertia {rotary:e} \
                         kg m²), {}",
                        crate::error::OUT_OF_SCALE
                    ),
                ));
            }
            cases.push(PayloadCase {
                ratio,
                payload: Payload {
                    mass_kg: mass,
                    inertia_kg_m2: p.inertia_kg_m2,
                    offset_m: p.offset_m,
                },
            });
        }
        Ok(cases)
    }
}

/// The `[analysis]` settings: the tip force of the static case, the KS parameter of the
/// stress aggregate, the buckling loads (refused where the supports cannot buckle) and
/// the static gravity.
fn analysis_settings(
    analysis: Option<&AnalysisSpec>,
    supports: &EndSupports,
) -> Result<AnalysisSettings> {
    let tip_force_n = finite(
        "analysis.tip_force_n",
        analysis.and_then(|a| a.tip_force_n).unwrap_or(1.0),
    )?;
    let stress_ks_parameter = match analysis.and_then(|a| a.stress_ks_parameter) {
        None => crate::study::cases::DEFAULT_STRESS_KS,
        Some(r) => {
            if !(finite("analysis.stress_ks_parameter", r)? >= 1.0 && r <= 1e4) {
                return Err(invalid(
                    "analysis.stress_ks_parameter",
                    format!("must be from 1 to 10000, got {r}"),
                ));
            }
            r
        }
    };
    let buckling_loads = {
        let a = analysis;
        let (tip, g) = (
            a.and_then(|a| a.buckling_tip_load_n),
            a.and_then(|a| a.gravity_m_s2),
        );
        match (tip, g) {
            (None, None) => None,
            (tip, g) => {
                let tip = finite("analysis.buckling_tip_load_n", tip.unwrap_or(0.0))?;
                let g = finite("analysis.gravity_m_s2", g.unwrap_or(0.0))?;
                if tip < 0.0 || g < 0.0 || (tip == 0.0 && g == 0.0) {
                    return Err(invalid(
                        "analysis.buckling_tip_load_n",
                        "the buckling loads must be compressive: a non-negative tip load \
                             and gravity, not both zero",
                    ));
                }
                Some((tip, g))
            }
        }
    };
    if buckling_loads.is_some()
        && supports.root == crate::fem::Support::pinned(None)
        && supports.tip == crate::fem::Tip::Free
    {
        return Err(invalid(
            "analysis.buckling_tip_load_n",
            "a column on a pinned root with a free tip turns freely and has no buckling \
                 load: hold its tip, sprung or pinned, or give the root a spring",
        ));
    }
    let static_gravity_m_s2 = finite(
        "analysis.static_gravity_m_s2",
        analysis.and_then(|a| a.static_gravity_m_s2).unwrap_or(0.0),
    )?;
    Ok(AnalysisSettings {
        tip_force_n,
        stress_ks_parameter,
        buckling_loads,
        static_gravity_m_s2,
    })
}

/// The validated `[analysis]` settings (see [`analysis_settings`]).
struct AnalysisSettings {
    tip_force_n: f64,
    stress_ks_parameter: f64,
    buckling_loads: Option<(f64, f64)>,
    static_gravity_m_s2: f64,
}

/// The title for plots and tables: `title`, or the file's name where it has none.
pub fn title_or_name(title: &str, file: &str) -> String {
    if title.is_empty() { file } else { title }.to_string()
}

/// SHA-256 of what a problem is: the file's text and the data of the files it reads (a
/// torque table's points, as read), so that a table edited between two shards makes them
/// pieces of different studies.
fn source_identity(text: &str, problem: &Problem) -> String {
    let mut bytes = text.as_bytes().to_vec();
    let table = problem
        .simulation
        .as_ref()
        .and_then(|s| s.simulation.torque.as_ref());
    if let Some(crate::dynamics::TorqueInput::Table { points }) = table {
        bytes.extend_from_slice(b"\0torque table");
        for (t, v) in points {
            bytes.extend_from_slice(&t.to_le_bytes());
            bytes.extend_from_slice(&v.to_le_bytes());
        }
    }
    crate::study::shard::sha256_hex(&bytes)
}
