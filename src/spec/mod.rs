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
use crate::fem::{Hub, Joint, Link, Material, Payload, Rotor, Section, Wall};
use serde::Deserialize;
use std::path::Path;

mod optimise;
pub use optimise::{ConfigurationKind, MassKind, ObjectiveKind, OptimiseSpec};

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProblemFile {
    pub title: Option<String>,
    pub link: LinkSpec,
    pub hub: Option<HubSpec>,
    pub joint: Option<JointSpec>,
    pub payload: Option<PayloadSpec>,
    pub analysis: Option<AnalysisSpec>,
    pub optimise: Option<OptimiseSpec>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinkSpec {
    pub length_m: f64,
    pub elements: Option<usize>,
    pub element_lengths_m: Option<Vec<f64>>,
    pub material: MaterialSpec,
    pub section: SectionSpec,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialSpec {
    pub youngs_modulus_pa: f64,
    pub density_kg_m3: f64,
    pub shear_modulus_pa: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum SectionSpec {
    SolidCircular {
        diameter_m: Option<f64>,
        diameters_m: Option<Vec<f64>>,
    },
    HollowCircular {
        outer_diameter_m: Option<f64>,
        outer_diameters_m: Option<Vec<f64>>,
        wall_thickness_ratio: Option<f64>,
        wall_thickness_m: Option<f64>,
    },
    Rectangular {
        width_m: f64,
        height_m: Option<f64>,
        heights_m: Option<Vec<f64>>,
    },
}

#[derive(Debug, Deserialize)]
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

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PayloadSpec {
    pub ratios: Option<Vec<f64>>,
    pub masses_kg: Option<Vec<f64>>,
    #[serde(default)]
    pub inertia_kg_m2: f64,
    #[serde(default)]
    pub offset_m: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AnalysisSpec {
    pub modes: Option<usize>,
    pub tip_force_n: Option<f64>,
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
    pub payloads: Vec<PayloadCase>,
    /// Number of elastic modes to report per configuration.
    pub modes: usize,
    /// Static tip force for the tip-deflection analysis, N.
    pub tip_force_n: f64,
    /// The optimisation block, if any (validated when the design problem is built).
    pub optimise: Option<OptimiseSpec>,
}

impl Problem {
    /// Read and validate a problem file.
    pub fn from_path(path: &Path) -> Result<Problem> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|cause| Error::Io {
            path: path.to_path_buf(),
            cause,
        })?;
        Problem::from_toml(&text, &file)
    }

    /// Parse and validate problem text; `file` names it in messages.
    pub fn from_toml(text: &str, file: &str) -> Result<Problem> {
        let raw: ProblemFile = toml::from_str(text).map_err(|e| Error::Parse {
            file: file.to_string(),
            message: e.to_string().trim_end().to_string(),
        })?;
        raw.validate().map_err(|e| e.in_file(file)).map(|mut p| {
            p.file = file.to_string();
            p
        })
    }

    /// Replace the mesh of the link by `n` equal elements (design sampled at midpoints);
    /// payload masses, bounds, the mass budget and a given start design keep their
    /// meaning (the start design is sampled the same way).
    pub fn remesh(&mut self, n: usize) -> Result<()> {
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

/// One value for every element: either a single uniform value or a list of length n.
fn per_element(
    single: Option<f64>,
    list: Option<Vec<f64>>,
    n: usize,
    single_name: &str,
    list_name: &str,
) -> Result<Vec<f64>> {
    match (single, list) {
        (Some(_), Some(_)) => Err(invalid(
            single_name,
            format!("give either `{single_name}` or `{list_name}`, not both"),
        )),
        (None, None) => Err(invalid(
            single_name,
            format!("missing: give `{single_name}` (uniform) or `{list_name}` (per element)"),
        )),
        (Some(x), None) => Ok(vec![finite(single_name, x)?; n]),
        (None, Some(v)) => {
            if v.len() != n {
                return Err(invalid(
                    list_name,
                    format!("has {} values for {n} elements", v.len()),
                ));
            }
            for (i, &x) in v.iter().enumerate() {
                finite(&format!("{list_name}[{i}]"), x)?;
            }
            Ok(v)
        }
    }
}

impl ProblemFile {
    fn validate(self) -> Result<Problem> {
        let l = &self.link;
        let length = finite("link.length_m", l.length_m)?;
        if length <= 0.0 {
            return Err(invalid(
                "link.length_m",
                format!("must be positive, got {length}"),
            ));
        }
        let element_lengths = match (l.elements, &l.element_lengths_m) {
            (Some(_), Some(_)) => {
                return Err(invalid(
                    "link.elements",
                    "give either `elements` or `element_lengths_m`, not both",
                ))
            }
            (None, None) => {
                return Err(invalid(
                    "link.elements",
                    "missing: give `elements` (equal lengths) or `element_lengths_m`",
                ))
            }
            (Some(0), None) => return Err(invalid("link.elements", "must be at least 1, got 0")),
            (Some(n), None) => vec![length / n as f64; n],
            (None, Some(h)) => {
                if h.is_empty() {
                    return Err(invalid("link.element_lengths_m", "must not be empty"));
                }
                for (i, &v) in h.iter().enumerate() {
                    let field = format!("link.element_lengths_m[{i}]");
                    if finite(&field, v)? <= 0.0 {
                        return Err(invalid(&field, format!("must be positive, got {v}")));
                    }
                }
                let sum: f64 = h.iter().sum();
                if (sum - length).abs() > 1e-9 * length {
                    return Err(invalid(
                        "link.element_lengths_m",
                        format!("add up to {sum} m but link.length_m is {length} m"),
                    ));
                }
                h.clone()
            }
        };
        let n = element_lengths.len();
        let material = Material {
            youngs_modulus_pa: finite(
                "link.material.youngs_modulus_pa",
                l.material.youngs_modulus_pa,
            )?,
            density_kg_m3: finite("link.material.density_kg_m3", l.material.density_kg_m3)?,
            shear_modulus_pa: l.material.shear_modulus_pa,
        };
        material.validate().map_err(prefix("link."))?;
        let (section, design) = match &l.section {
            SectionSpec::SolidCircular {
                diameter_m,
                diameters_m,
            } => (
                Section::SolidCircular,
                per_element(
                    *diameter_m,
                    diameters_m.clone(),
                    n,
                    "link.section.diameter_m",
                    "link.section.diameters_m",
                )?,
            ),
            SectionSpec::HollowCircular {
                outer_diameter_m,
                outer_diameters_m,
                wall_thickness_ratio,
                wall_thickness_m,
            } => {
                let wall = match (wall_thickness_ratio, wall_thickness_m) {
                    (Some(r), None) => Wall::ThicknessRatio(*r),
                    (None, Some(t)) => Wall::Thickness(*t),
                    _ => {
                        return Err(invalid(
                            "link.section.wall_thickness_ratio",
                            "give exactly one of `wall_thickness_ratio` and `wall_thickness_m`",
                        ))
                    }
                };
                (
                    Section::HollowCircular(wall),
                    per_element(
                        *outer_diameter_m,
                        outer_diameters_m.clone(),
                        n,
                        "link.section.outer_diameter_m",
                        "link.section.outer_diameters_m",
                    )?,
                )
            }
            SectionSpec::Rectangular {
                width_m,
                height_m,
                heights_m,
            } => (
                Section::Rectangular { width_m: *width_m },
                per_element(
                    *height_m,
                    heights_m.clone(),
                    n,
                    "link.section.height_m",
                    "link.section.heights_m",
                )?,
            ),
        };
        section.validate().map_err(prefix("link."))?;
        let link = Link {
            material,
            section,
            element_lengths_m: element_lengths,
            design,
        };
        link.validate()?;

        let hub = match &self.hub {
            None => None,
            Some(h) => {
                for (field, v) in [
                    ("hub.inertia_kg_m2", h.inertia_kg_m2),
                    ("hub.radius_m", h.radius_m),
                ] {
                    if finite(field, v)? < 0.0 {
                        return Err(invalid(field, format!("must not be negative, got {v}")));
                    }
                }
                Some(Hub {
                    inertia_kg_m2: h.inertia_kg_m2,
                    radius_m: h.radius_m,
                })
            }
        };
        let joint = match &self.joint {
            None => None,
            Some(j) => {
                if hub.is_none() {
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
                Some(Joint {
                    stiffness_nm_per_rad: k,
                    rotor,
                })
            }
        };

        let link_mass = link.mass_kg();
        let payloads = match &self.payload {
            None => vec![PayloadCase {
                ratio: 0.0,
                payload: Payload::default(),
            }],
            Some(p) => {
                for (field, v) in [
                    ("payload.inertia_kg_m2", p.inertia_kg_m2),
                    ("payload.offset_m", p.offset_m),
                ] {
                    if finite(field, v)? < 0.0 {
                        return Err(invalid(field, format!("must not be negative, got {v}")));
                    }
                }
                let (values, as_ratio, name) = match (&p.ratios, &p.masses_kg) {
                    (Some(r), None) => (r, true, "payload.ratios"),
                    (None, Some(m)) => (m, false, "payload.masses_kg"),
                    _ => return Err(invalid(
                        "payload.ratios",
                        "give exactly one of `ratios` (µ = tip mass / link mass) and `masses_kg`",
                    )),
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
                    cases.push(PayloadCase {
                        ratio,
                        payload: Payload {
                            mass_kg: mass,
                            inertia_kg_m2: p.inertia_kg_m2,
                            offset_m: p.offset_m,
                        },
                    });
                }
                cases
            }
        };
        let modes = self.analysis.as_ref().and_then(|a| a.modes).unwrap_or(4);
        if modes == 0 {
            return Err(invalid("analysis.modes", "must be at least 1, got 0"));
        }
        // The cantilever has the fewest elastic DOFs (2 per element) of the configurations.
        crate::analysis::modal::check_mode_count(modes, 2 * n).map_err(|e| match e {
            Error::Invalid { reason, .. } => invalid("analysis.modes", reason),
            other => other,
        })?;
        let tip_force_n = finite(
            "analysis.tip_force_n",
            self.analysis
                .as_ref()
                .and_then(|a| a.tip_force_n)
                .unwrap_or(1.0),
        )?;
        Ok(Problem {
            file: String::new(),
            title: self.title.unwrap_or_default(),
            link,
            hub,
            joint,
            payloads,
            modes,
            tip_force_n,
            optimise: self.optimise,
        })
    }
}

/// Prefix the field of an [`Error::Invalid`] (for errors raised by model types that only
/// know their local field names).
fn prefix(p: &'static str) -> impl Fn(Error) -> Error {
    move |e| match e {
        Error::Invalid {
            file,
            field,
            reason,
        } => Error::Invalid {
            file,
            field: format!("{p}{field}"),
            reason,
        },
        other => other,
    }
}
