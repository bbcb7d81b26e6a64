//! The `[optimise]` section of a problem file and the [`Formulation`] built from it.
//!
//! Two ways to state the objective, one of which a file uses:
//! * the general form: `maximise = "beam_f1_hz"` or `minimise = "mass_kg"` (any response
//!   of [`crate::study::response`]), over the cases `payload_ratios = [...]` or
//!   `payload_range = { from, to, samples }`, combined by `over_cases = "worst-case"`
//!   (default) or `"weighted-sum"` with `weights`, optionally `relative = true` (each
//!   case's value over the uniform link's), with `[[optimise.constraints]]` tables
//!   `{ response, at_least | at_most | equal, relative, cases }`;
//! * the short form of the first files: `objective = "max-frequency"` (or
//!   `"min-tip-deflection"`, `"max-bandwidth"`) with `configuration`, `mode`,
//!   `payload_ratio` and the tip-deflection limit fields. It means exactly the general form
//!   with one case.
//!
//! Validation runs no analysis: bounds relative to the uniform link's values are resolved
//! when the program is set up.

use super::{finite, invalid, Problem};
use crate::error::Result;
use crate::fem::Payload;
use crate::study::{
    AnalysisCase, Configuration, Constraint, Formulation, MassRule, Objective, OverCases, Relation,
    Response, Sense,
};
use serde::Deserialize;

/// The `[optimise]` section.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OptimiseSpec {
    /// Short form: the goal.
    pub objective: Option<ObjectiveKind>,
    /// Short form: "beam" (clamped) or "system" (on the hub); frequency objectives only.
    pub configuration: Option<ConfigurationKind>,
    /// Short form: mode number (1-based): the frequency to maximise, or the lower mode of
    /// the bandwidth f_{k+1} − f_k.
    pub mode: Option<usize>,
    /// Short form: µ = payload mass / M (M: the mass of the `[link]` as given).
    pub payload_ratio: Option<f64>,
    /// General form: the response to maximise or to minimise.
    pub maximise: Option<String>,
    pub minimise: Option<String>,
    /// The payload cases as ratios µ, or as a range of them.
    pub payload_ratios: Option<Vec<f64>>,
    pub payload_range: Option<RangeSpec>,
    /// The payload cases as tip masses in kg, or as a range of them (µ = mass / M).
    pub payload_masses_kg: Option<Vec<f64>>,
    pub payload_range_kg: Option<RangeSpec>,
    /// "worst-case" (default) or "weighted-sum".
    pub over_cases: Option<OverCasesKind>,
    pub weights: Option<Vec<f64>>,
    /// Each case's value relative to the uniform link's value of that case.
    pub relative: Option<bool>,
    pub constraints: Option<Vec<ConstraintSpec>>,
    /// "equal" (mass = factor·M), "at-most" (mass ≤ factor·M) or "free" (no budget; the
    /// default when the objective is the mass).
    pub mass: Option<MassKind>,
    pub mass_factor: Option<f64>,
    pub tip_deflection_limit_m: Option<f64>,
    /// Tip deflection limit as a multiple of the reference link's.
    pub tip_deflection_limit_ratio: Option<f64>,
    /// Bounds on the design variable as multiples of the reference design, or in metres.
    pub lower_bound_ratio: Option<f64>,
    pub upper_bound_ratio: Option<f64>,
    pub lower_bound_m: Option<f64>,
    pub upper_bound_m: Option<f64>,
    /// Start design (design variable per element, m); the reference link by default.
    pub start_m: Option<Vec<f64>>,
    /// "size" (default: the section's one variable per element) or "height-and-width"
    /// (a rectangular section's height and width per element).
    pub variables: Option<VariablesKind>,
    /// Bounds on the widths with `variables = "height-and-width"`, m.
    pub width_lower_bound_m: Option<f64>,
    pub width_upper_bound_m: Option<f64>,
    /// Limits on every element's height-to-width ratio h/b.
    pub max_height_to_width: Option<f64>,
    pub min_height_to_width: Option<f64>,
    /// Bounds on the wall-thickness ratio t/D with
    /// `variables = "diameter-and-wall-ratio"` (0 < ratio < 0.5).
    pub wall_ratio_lower_bound: Option<f64>,
    pub wall_ratio_upper_bound: Option<f64>,
    /// Follow the objective's mode by its shape (modal assurance criterion) rather than
    /// by its place in the sorted spectrum; max-frequency of one case only.
    pub track_mode: Option<bool>,
    /// Start from the optimum on half the elements (itself started so, down to 5
    /// elements): on by default, see `app::coarse_to_fine`.
    pub coarse_to_fine: Option<bool>,
    pub solver: Option<crate::optim::SqpSettings>,
}

/// `payload_range = { from = 0.0, to = 0.2, samples = 5 }`: equally spaced ratios.
#[derive(Clone, Copy, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RangeSpec {
    pub from: f64,
    pub to: f64,
    pub samples: usize,
}

/// One `[[optimise.constraints]]` table.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConstraintSpec {
    pub response: String,
    pub at_least: Option<f64>,
    pub at_most: Option<f64>,
    pub equal: Option<f64>,
    /// The bound is a multiple of the uniform link's value of the same case.
    pub relative: Option<bool>,
    /// Case numbers (1-based) the constraint holds for; all by default.
    pub cases: Option<Vec<usize>>,
    /// `bending_stress_pa` only: one exact constraint per element instead of the KS
    /// aggregate (for small meshes).
    pub per_element: Option<bool>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum VariablesKind {
    Size,
    HeightAndWidth,
    DiameterAndWallRatio,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ObjectiveKind {
    MaxFrequency,
    MinTipDeflection,
    MaxBandwidth,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ConfigurationKind {
    Beam,
    System,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MassKind {
    Equal,
    AtMost,
    Free,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum OverCasesKind {
    WorstCase,
    WeightedSum,
}

/// The constraints of `[optimise]`: the short form's tip deflection limit and the
/// general form's list (a per-element stress limit as one row per element).
fn constraints_of(o: &OptimiseSpec, n: usize, cases: usize) -> Result<Vec<Constraint>> {
    let mut constraints = Vec::new();
    let tip_limit =
        match (o.tip_deflection_limit_m, o.tip_deflection_limit_ratio) {
            (Some(_), Some(_)) => return Err(invalid(
                "optimise.tip_deflection_limit_m",
                "give either `tip_deflection_limit_m` or `tip_deflection_limit_ratio`, not both",
            )),
            (Some(v), None) => Some((v, false, "optimise.tip_deflection_limit_m")),
            (None, Some(r)) => Some((r, true, "optimise.tip_deflection_limit_ratio")),
            (None, None) => None,
        };
    if let Some((v, relative, field)) = tip_limit {
        if finite(field, v)? <= 0.0 {
            return Err(invalid(field, format!("must be positive, got {v}")));
        }
        constraints.push(Constraint {
            response: Response::TipDeflection,
            relation: Relation::AtMost,
            bound: v,
            relative,
            cases: vec![],
            field: field.to_string(),
        });
    }
    for (i, c) in o.constraints.iter().flatten().enumerate() {
        let constraint = constraint_of(c, i, cases)?;
        if c.per_element == Some(true) {
            if constraint.response != Response::BendingStress {
                return Err(invalid(
                    &format!("optimise.constraints[{i}].per_element"),
                    "applies to response = \"bending_stress_pa\" only",
                ));
            }
            constraints.extend((0..n).map(|element| Constraint {
                response: Response::ElementStress { element },
                ..constraint.clone()
            }));
        } else {
            constraints.push(constraint);
        }
    }
    Ok(constraints)
}

/// The start design: the file's, or `optimise.start_m` (one positive value per element).
fn start_of(o: &OptimiseSpec, design: &[f64]) -> Result<Vec<f64>> {
    let n = design.len();
    Ok(match &o.start_m {
        None => design.to_vec(),
        Some(s) => {
            if s.len() != n {
                return Err(invalid(
                    "optimise.start_m",
                    format!("has {} values for {n} elements", s.len()),
                ));
            }
            for (i, &v) in s.iter().enumerate() {
                let field = format!("optimise.start_m[{i}]");
                if finite(&field, v)? <= 0.0 {
                    return Err(invalid(&field, format!("must be positive, got {v}")));
                }
            }
            s.clone()
        }
    })
}

/// The payload forms `[optimise]` gives, by key, in the order they are told apart.
fn payload_forms_given(o: &OptimiseSpec) -> Vec<&'static str> {
    [
        ("payload_ratio", o.payload_ratio.is_some()),
        ("payload_ratios", o.payload_ratios.is_some()),
        ("payload_range", o.payload_range.is_some()),
        ("payload_masses_kg", o.payload_masses_kg.is_some()),
        ("payload_range_kg", o.payload_range_kg.is_some()),
    ]
    .into_iter()
    .filter(|(_, given)| *given)
    .map(|(key, _)| key)
    .collect()
}

/// The field that gives an optimisation's payload cases: `[optimise]`'s, or the
/// `[payload]` section's where it names none (two forms at once are refused before).
fn cases_field(o: &OptimiseSpec) -> String {
    match payload_forms_given(o).first() {
        Some(key) => format!("optimise.{key}"),
        None => "payload".into(),
    }
}

impl Problem {
    /// The formulation of the `[optimise]` section and its start design (m).
    pub fn design_problem(&self) -> Result<(Formulation, Vec<f64>)> {
        self.build_formulation().map_err(|e| e.in_file(&self.file))
    }

    fn build_formulation(&self) -> Result<(Formulation, Vec<f64>)> {
        let o = self
            .optimise
            .as_ref()
            .ok_or_else(|| invalid("optimise", "missing: the file has no [optimise] section"))?;
        let link = &self.link;
        let n = link.n_elements();
        let objective = objective_of(o)?;
        let cases = self.cases_of(o)?;
        crate::fem::memory::check_case_count(n, self.modes, cases.len()).map_err(|reason| {
            crate::Error::TooLarge {
                file: None,
                field: cases_field(o),
                reason,
            }
        })?;
        let constraints = constraints_of(o, n, cases.len())?;
        let mass_rule = match o.mass {
            Some(MassKind::Equal) => MassRule::Equal,
            Some(MassKind::AtMost) => MassRule::AtMost,
            Some(MassKind::Free) => MassRule::Free,
            None if objective.response == Response::Mass => MassRule::Free,
            None => MassRule::Equal,
        };
        if objective.response == Response::Mass && mass_rule == MassRule::Equal {
            return Err(invalid(
                "optimise.mass",
                "\"equal\" fixes the mass that the objective minimises: use \"free\" or \"at-most\"",
            ));
        }
        let mass_factor = finite("optimise.mass_factor", o.mass_factor.unwrap_or(1.0))?;
        if mass_factor <= 0.0 {
            return Err(invalid(
                "optimise.mass_factor",
                format!("must be positive, got {mass_factor}"),
            ));
        }
        let (lower_m, upper_m) = self.bounds_of(o)?;
        let start = start_of(o, &link.design)?;
        if let Some(settings) = &o.solver {
            settings.validate()?;
        }
        // Formulation::validate says where tracking applies.
        let track_mode = o.track_mode.unwrap_or(false);
        // The gains of a controller, where the file asks for the rigid-system ones, are
        // those of the reference link: the law does not change with the design.
        let dynamics = match &self.simulation {
            Some(s) if self.hub.is_some() => Some((
                cases
                    .iter()
                    .map(|c| self.simulation_with_payload(link, c.payload.mass_kg))
                    .collect::<Result<Vec<_>>>()?,
                s.aggregation_exponent,
            )),
            _ => None,
        };
        let (reference, widths) = self.width_variables(o)?;
        let formulation = Formulation {
            reference,
            supports: self.supports,
            hub: self.hub,
            joint: self.joint,
            cases,
            tip_force_n: self.tip_force_n,
            stress_ks_parameter: self.stress_ks_parameter,
            buckling_loads: self.buckling_loads,
            static_gravity_m_s2: self.static_gravity_m_s2,
            objective,
            constraints,
            mass_rule,
            mass_factor,
            lower_m,
            upper_m,
            track_mode,
            dynamics,
            widths,
        };
        // The formulation names the objective's mode `optimise.mode`, the short form's
        // field; in the general form the mode is part of the response's name.
        let objective_field = match (&o.maximise, &o.minimise) {
            (Some(_), _) => Some("optimise.maximise"),
            (_, Some(_)) => Some("optimise.minimise"),
            _ => None,
        };
        formulation
            .validate()
            .map_err(|e| match (e, objective_field) {
                (
                    crate::Error::Invalid {
                        file,
                        field,
                        reason,
                    },
                    Some(name),
                ) if field == "optimise.mode" => crate::Error::Invalid {
                    file,
                    field: name.to_string(),
                    reason,
                },
                (e, _) => e,
            })?;
        Ok((formulation, start))
    }

    /// The payload cases: the short form's one `payload_ratio`, or the general form's list
    /// or range of ratios or of masses in kg. Where `[optimise]` names none, the cases of
    /// the file's `[payload]` section (µ = 0 alone without one): a payload the file states
    /// is optimised for, never silently dropped.
    fn cases_of(&self, o: &OptimiseSpec) -> Result<Vec<AnalysisCase>> {
        let reference_mass = self.link.mass_kg();
        let given = payload_forms_given(o);
        if given.len() > 1 {
            return Err(invalid(
                &format!("optimise.{}", given[1]),
                format!(
                    "give one of `payload_ratio`, `payload_ratios`, `payload_range`, \
                     `payload_masses_kg` and `payload_range_kg`; the section has {}",
                    given
                        .iter()
                        .map(|g| format!("`{g}`"))
                        .collect::<Vec<_>>()
                        .join(" and ")
                ),
            ));
        }
        // (value, whether it is a mass in kg, field)
        let values: Vec<(f64, bool, String)> = if let Some(mu) = o.payload_ratio {
            vec![(mu, false, "optimise.payload_ratio".into())]
        } else if let Some(list) = &o.payload_ratios {
            listed(list, false, "optimise.payload_ratios")?
        } else if let Some(list) = &o.payload_masses_kg {
            listed(list, true, "optimise.payload_masses_kg")?
        } else if let Some(r) = &o.payload_range {
            ranged(r, false, "optimise.payload_range")?
        } else if let Some(r) = &o.payload_range_kg {
            ranged(r, true, "optimise.payload_range_kg")?
        } else {
            // The [payload] section's cases, already validated with its fields.
            return Ok(self
                .payloads
                .iter()
                .map(|c| AnalysisCase {
                    payload_ratio: c.ratio,
                    payload: c.payload,
                })
                .collect());
        };
        let base = self.payloads.first().map(|c| c.payload).unwrap_or_default();
        values
            .into_iter()
            .map(|(v, in_kg, field)| {
                let v = finite(&field, v)?;
                if v < 0.0 {
                    return Err(invalid(&field, format!("must not be negative, got {v}")));
                }
                let (mu, mass) = if in_kg {
                    (v / reference_mass, v)
                } else {
                    (v, v * reference_mass)
                };
                if !(mu.is_finite() && mass.is_finite()) {
                    return Err(invalid(
                        &field,
                        format!(
                            "{v:e} gives a payload of {mass:e} kg, {mu:e} times the link's \
                             {reference_mass:e} kg: outside the range of double precision"
                        ),
                    ));
                }
                Ok(AnalysisCase {
                    payload_ratio: mu,
                    payload: Payload {
                        mass_kg: mass,
                        ..base
                    },
                })
            })
            .collect()
    }

    /// The bounds on every element's design value, m.
    fn bounds_of(&self, o: &OptimiseSpec) -> Result<(Vec<f64>, Vec<f64>)> {
        let link = &self.link;
        let n = link.n_elements();
        let bound = |ratio: Option<f64>,
                     metres: Option<f64>,
                     name: &str,
                     default: f64|
         -> Result<Vec<f64>> {
            match (ratio, metres) {
                (Some(_), Some(_)) => Err(invalid(
                    &format!("optimise.{name}_bound_ratio"),
                    format!("give either `{name}_bound_ratio` or `{name}_bound_m`, not both"),
                )),
                (None, Some(m)) => {
                    let field = format!("optimise.{name}_bound_m");
                    if finite(&field, m)? <= 0.0 {
                        return Err(invalid(&field, format!("must be positive, got {m}")));
                    }
                    Ok(vec![m; n])
                }
                (r, None) => {
                    let r = r.unwrap_or(default);
                    let field = format!("optimise.{name}_bound_ratio");
                    if finite(&field, r)? <= 0.0 {
                        return Err(invalid(&field, format!("must be positive, got {r}")));
                    }
                    Ok(link.design.iter().map(|d| d * r).collect())
                }
            }
        };
        let lower_m = bound(o.lower_bound_ratio, o.lower_bound_m, "lower", 0.2)?;
        let upper_m = bound(o.upper_bound_ratio, o.upper_bound_m, "upper", 3.0)?;
        // Name the bounds as the file gives them (a default ratio by its value).
        let named = |ratio: Option<f64>, metres: Option<f64>, name: &str, default: f64| match (
            ratio, metres,
        ) {
            (_, Some(m)) => (format!("optimise.{name}_bound_m"), format!("{m} m")),
            (Some(r), None) => (format!("optimise.{name}_bound_ratio"), format!("{r}")),
            (None, None) => (
                format!("optimise.{name}_bound_ratio"),
                format!("{default} (the default)"),
            ),
        };
        let (lower_field, lower_given) = named(o.lower_bound_ratio, o.lower_bound_m, "lower", 0.2);
        let (upper_field, upper_given) = named(o.upper_bound_ratio, o.upper_bound_m, "upper", 3.0);
        let min = link.section.min_design();
        for e in 0..n {
            if lower_m[e] <= min {
                return Err(invalid(
                    &lower_field,
                    format!(
                        "{lower_given} gives element {e} a lower bound of {} m, which leaves no \
                         bore: a tube's outer diameter must exceed twice its wall thickness \
                         ({min} m)",
                        lower_m[e]
                    ),
                ));
            }
            if lower_m[e] > upper_m[e] {
                return Err(invalid(
                    &lower_field,
                    format!(
                        "bounds contradict: {lower_field} = {lower_given} gives element {e} a \
                         lower bound of {} m, above the {} m of {upper_field} = {upper_given}",
                        lower_m[e], upper_m[e]
                    ),
                ));
            }
        }
        Ok((lower_m, upper_m))
    }
}

/// The objective, from the general or the short form.
fn objective_of(o: &OptimiseSpec) -> Result<Objective> {
    let general = o.maximise.is_some() || o.minimise.is_some();
    if o.objective.is_some() && general {
        return Err(invalid(
            "optimise.objective",
            "give either `objective` (short form) or `maximise` / `minimise`, not both",
        ));
    }
    if general {
        for (given, field) in [
            (o.configuration.is_some(), "optimise.configuration"),
            (o.mode.is_some(), "optimise.mode"),
        ] {
            if given {
                return Err(invalid(
                    field,
                    "belongs to the short form (`objective = ...`); with `maximise` / \
                     `minimise` the response name says it (for example \"system_f2_hz\")",
                ));
            }
        }
        let (name, sense, field) = match (&o.maximise, &o.minimise) {
            (Some(_), Some(_)) => {
                return Err(invalid(
                    "optimise.maximise",
                    "give either `maximise` or `minimise`, not both",
                ))
            }
            (Some(r), None) => (r, Sense::Maximise, "optimise.maximise"),
            (None, Some(r)) => (r, Sense::Minimise, "optimise.minimise"),
            (None, None) => unreachable!("one is given"),
        };
        let response = Response::parse(name, field)?;
        let over = match (o.over_cases.unwrap_or(OverCasesKind::WorstCase), &o.weights) {
            (OverCasesKind::WorstCase, None) => OverCases::WorstCase,
            (OverCasesKind::WorstCase, Some(_)) => {
                return Err(invalid(
                    "optimise.weights",
                    "weights belong to over_cases = \"weighted-sum\"",
                ))
            }
            (OverCasesKind::WeightedSum, Some(w)) => OverCases::WeightedSum(w.clone()),
            (OverCasesKind::WeightedSum, None) => {
                return Err(invalid(
                    "optimise.weights",
                    "missing: over_cases = \"weighted-sum\" needs one weight per case",
                ))
            }
        };
        return Ok(Objective {
            response,
            sense,
            over,
            relative: o.relative.unwrap_or(false),
        });
    }
    let kind = o.objective.ok_or_else(|| {
        invalid(
            "optimise.maximise",
            "missing: give `maximise = \"RESPONSE\"` or `minimise = \"RESPONSE\"` (or the short \
             form `objective = ...`)",
        )
    })?;
    for (given, field) in [
        (o.over_cases.is_some(), "optimise.over_cases"),
        (o.weights.is_some(), "optimise.weights"),
        (o.relative.is_some(), "optimise.relative"),
    ] {
        if given {
            return Err(invalid(
                field,
                "belongs to the general form: use `maximise` / `minimise` with it",
            ));
        }
    }
    let configuration = match o.configuration {
        None | Some(ConfigurationKind::Beam) => Configuration::Beam,
        Some(ConfigurationKind::System) => Configuration::System,
    };
    let mode = o.mode.unwrap_or(1);
    if mode == 0 {
        return Err(invalid("optimise.mode", "modes are numbered from 1"));
    }
    let (response, sense) = match kind {
        ObjectiveKind::MaxFrequency => (
            Response::Frequency {
                configuration,
                mode,
            },
            Sense::Maximise,
        ),
        ObjectiveKind::MaxBandwidth => (
            Response::Bandwidth {
                configuration,
                lower_mode: mode,
            },
            Sense::Maximise,
        ),
        ObjectiveKind::MinTipDeflection => {
            if o.configuration.is_some() || o.mode.is_some() {
                return Err(invalid(
                    "optimise.configuration",
                    "min-tip-deflection is a static cantilever goal: leave out configuration and mode",
                ));
            }
            (Response::TipDeflection, Sense::Minimise)
        }
    };
    Ok(Objective {
        response,
        sense,
        over: OverCases::WorstCase,
        relative: false,
    })
}

impl Problem {
    /// The reference link and the second-size variables of `variables =
    /// "height-and-width"` or `"diameter-and-wall-ratio"`.
    fn width_variables(
        &self,
        o: &OptimiseSpec,
    ) -> Result<(crate::fem::Link, Option<crate::study::WidthDesign>)> {
        use crate::fem::{Section, Wall};
        use crate::study::SecondSize;
        let n = self.link.n_elements();
        let rectangle_fields = [
            ("optimise.width_lower_bound_m", o.width_lower_bound_m),
            ("optimise.width_upper_bound_m", o.width_upper_bound_m),
            ("optimise.max_height_to_width", o.max_height_to_width),
            ("optimise.min_height_to_width", o.min_height_to_width),
        ];
        let tube_fields = [
            ("optimise.wall_ratio_lower_bound", o.wall_ratio_lower_bound),
            ("optimise.wall_ratio_upper_bound", o.wall_ratio_upper_bound),
        ];
        let variables = o.variables.unwrap_or(VariablesKind::Size);
        let stray = |fields: &[(&'static str, Option<f64>)], owner: &str| -> Result<()> {
            match fields.iter().find(|(_, v)| v.is_some()) {
                Some((field, _)) => Err(invalid(
                    field,
                    format!("belongs to variables = \"{owner}\""),
                )),
                None => Ok(()),
            }
        };
        if variables != VariablesKind::HeightAndWidth {
            stray(&rectangle_fields, "height-and-width")?;
        }
        if variables != VariablesKind::DiameterAndWallRatio {
            stray(&tube_fields, "diameter-and-wall-ratio")?;
        }
        let (kind, reference, lo_field, lo, hi) = match (variables, self.link.section) {
            (VariablesKind::Size, _) => return Ok((self.link.clone(), None)),
            (VariablesKind::HeightAndWidth, Section::Rectangular { width_m }) => (
                SecondSize::Width,
                width_m,
                "optimise.width_lower_bound_m",
                o.width_lower_bound_m,
                o.width_upper_bound_m,
            ),
            (
                VariablesKind::DiameterAndWallRatio,
                Section::HollowCircular(Wall::ThicknessRatio(r)),
            ) => (
                SecondSize::WallRatio,
                r,
                "optimise.wall_ratio_lower_bound",
                o.wall_ratio_lower_bound,
                o.wall_ratio_upper_bound,
            ),
            (VariablesKind::HeightAndWidth, _) => {
                return Err(invalid(
                    "optimise.variables",
                    "\"height-and-width\" needs a rectangular section (kind = \"rectangular\")",
                ))
            }
            (VariablesKind::DiameterAndWallRatio, _) => {
                return Err(invalid(
                    "optimise.variables",
                    "\"diameter-and-wall-ratio\" needs a hollow circular section with a \
                     wall_thickness_ratio",
                ))
            }
        };
        for (field, v) in rectangle_fields.iter().chain(&tube_fields) {
            if let Some(v) = v {
                if finite(field, *v)? <= 0.0 {
                    return Err(invalid(field, format!("must be positive, got {v}")));
                }
            }
        }
        let (lo, hi) = match (lo, hi) {
            (Some(lo), Some(hi)) => (lo, hi),
            _ => {
                return Err(invalid(
                    lo_field,
                    "second-size variables need both a lower and an upper bound",
                ))
            }
        };
        if lo > hi {
            return Err(invalid(
                lo_field,
                format!("{lo} exceeds the upper bound {hi}"),
            ));
        }
        if kind == SecondSize::WallRatio && hi >= 0.5 {
            return Err(invalid(
                "optimise.wall_ratio_upper_bound",
                format!("must be below 0.5 (a solid section), got {hi}"),
            ));
        }
        let reference_link = self.link.with_widths(Some(vec![reference; n]))?;
        Ok((
            reference_link,
            Some(crate::study::WidthDesign {
                kind,
                lower_m: vec![lo; n],
                upper_m: vec![hi; n],
                max_height_to_width: o.max_height_to_width,
                min_height_to_width: o.min_height_to_width,
            }),
        ))
    }
}

fn constraint_of(c: &ConstraintSpec, i: usize, n_cases: usize) -> Result<Constraint> {
    let field = format!("optimise.constraints[{i}]");
    let response = Response::parse(&c.response, &format!("{field}.response"))?;
    let (relation, bound, key) = match (c.at_least, c.at_most, c.equal) {
        (Some(b), None, None) => (Relation::AtLeast, b, "at_least"),
        (None, Some(b), None) => (Relation::AtMost, b, "at_most"),
        (None, None, Some(b)) => (Relation::Equal, b, "equal"),
        _ => {
            return Err(invalid(
                &field,
                "give exactly one of `at_least`, `at_most` and `equal`",
            ))
        }
    };
    let bound_field = format!("{field}.{key}");
    if finite(&bound_field, bound)? <= 0.0 {
        return Err(invalid(
            &bound_field,
            format!("must be positive, got {bound}"),
        ));
    }
    let cases = match &c.cases {
        None => vec![],
        Some(list) => {
            let mut out = Vec::with_capacity(list.len());
            for &k in list {
                if k == 0 || k > n_cases {
                    return Err(invalid(
                        &format!("{field}.cases"),
                        format!("case numbers run from 1 to {n_cases}, got {k}"),
                    ));
                }
                out.push(k - 1);
            }
            out
        }
    };
    Ok(Constraint {
        response,
        relation,
        bound,
        relative: c.relative.unwrap_or(false),
        cases,
        field: bound_field,
    })
}

/// The cases of a `payload_ratios` or `payload_masses_kg` list, each with its field.
fn listed(list: &[f64], in_kg: bool, field: &str) -> Result<Vec<(f64, bool, String)>> {
    if list.is_empty() {
        return Err(invalid(field, "must list at least one case"));
    }
    Ok(list
        .iter()
        .enumerate()
        .map(|(i, &v)| (v, in_kg, format!("{field}[{i}]")))
        .collect())
}

/// The equally spaced cases of a `payload_range` or `payload_range_kg`.
fn ranged(r: &RangeSpec, in_kg: bool, field: &str) -> Result<Vec<(f64, bool, String)>> {
    let (from, to) = (finite(field, r.from)?, finite(field, r.to)?);
    if r.samples == 0 || (r.samples == 1 && from != to) || to < from {
        return Err(invalid(
            field,
            format!(
                "needs from ≤ to and at least 2 samples (1 when from = to), got from = {from}, \
                 to = {to}, samples = {}",
                r.samples
            ),
        ));
    }
    if r.samples > 1000 {
        return Err(invalid(field, "more than 1000 samples"));
    }
    Ok((0..r.samples)
        .map(|i| {
            let t = if r.samples == 1 {
                0.0
            } else {
                i as f64 / (r.samples - 1) as f64
            };
            (from + t * (to - from), in_kg, field.to_string())
        })
        .collect())
}
