//! The `[optimise]` section of a problem file and the design problem built from it.

use super::{finite, invalid, Problem};
use crate::error::Result;
use serde::Deserialize;

/// The `[optimise]` section.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OptimiseSpec {
    pub objective: ObjectiveKind,
    /// "beam" (clamped) or "system" (on the hub); frequency objectives only.
    pub configuration: Option<ConfigurationKind>,
    /// Mode number (1-based): the frequency to maximise, or the lower mode of the
    /// bandwidth f_{k+1} − f_k.
    pub mode: Option<usize>,
    /// µ = payload mass / M (M: the mass of the [link] as given).
    pub payload_ratio: Option<f64>,
    /// "equal" (mass = factor·M) or "at-most" (mass ≤ factor·M).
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
    /// Follow the objective's mode by its shape (modal assurance criterion) rather than
    /// by its place in the sorted spectrum; max-frequency only.
    pub track_mode: Option<bool>,
    pub solver: Option<crate::optim::SqpSettings>,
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
}

impl Problem {
    /// The design problem of the `[optimise]` section and its start design (m).
    pub fn design_problem(&self) -> Result<(crate::design::DesignSpec, Vec<f64>)> {
        self.build_design_problem()
            .map_err(|e| e.in_file(&self.file))
    }

    fn build_design_problem(&self) -> Result<(crate::design::DesignSpec, Vec<f64>)> {
        use crate::design::{Configuration, DesignSpec, Goal, MassRule};
        let o = self
            .optimise
            .as_ref()
            .ok_or_else(|| invalid("optimise", "missing: the file has no [optimise] section"))?;
        let link = &self.link;
        let n = link.n_elements();
        let configuration = match o.configuration {
            None | Some(ConfigurationKind::Beam) => Configuration::Beam,
            Some(ConfigurationKind::System) => Configuration::System,
        };
        let mode = o.mode.unwrap_or(1);
        if mode == 0 {
            return Err(invalid("optimise.mode", "modes are numbered from 1"));
        }
        let goal = match o.objective {
            ObjectiveKind::MaxFrequency => Goal::MaxFrequency {
                configuration,
                mode,
            },
            ObjectiveKind::MaxBandwidth => Goal::MaxBandwidth {
                configuration,
                lower_mode: mode,
            },
            ObjectiveKind::MinTipDeflection => {
                if o.configuration.is_some() || o.mode.is_some() {
                    return Err(invalid(
                        "optimise.configuration",
                        "min-tip-deflection is a static cantilever goal: leave out configuration and mode",
                    ));
                }
                Goal::MinTipDeflection
            }
        };
        if configuration == Configuration::System && self.hub.is_none() {
            return Err(invalid(
                "optimise.configuration",
                "\"system\" needs a [hub] section",
            ));
        }
        let reference_mass = link.mass_kg();
        let mu = finite("optimise.payload_ratio", o.payload_ratio.unwrap_or(0.0))?;
        if mu < 0.0 {
            return Err(invalid(
                "optimise.payload_ratio",
                format!("must not be negative, got {mu}"),
            ));
        }
        let base_payload = self.payloads.first().map(|c| c.payload).unwrap_or_default();
        let payload = crate::fem::Payload {
            mass_kg: mu * reference_mass,
            ..base_payload
        };
        let mass_rule = match o.mass.unwrap_or(MassKind::Equal) {
            MassKind::Equal => MassRule::Equal,
            MassKind::AtMost => MassRule::AtMost,
        };
        let mass_factor = finite("optimise.mass_factor", o.mass_factor.unwrap_or(1.0))?;
        if mass_factor <= 0.0 {
            return Err(invalid(
                "optimise.mass_factor",
                format!("must be positive, got {mass_factor}"),
            ));
        }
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
        let tip_deflection_used = o.objective == ObjectiveKind::MinTipDeflection
            || o.tip_deflection_limit_m.is_some()
            || o.tip_deflection_limit_ratio.is_some();
        if tip_deflection_used && self.tip_force_n <= 0.0 {
            return Err(invalid(
                "analysis.tip_force_n",
                format!(
                    "is {} N, but the tip deflection the [optimise] section {} is measured \
                     under this force: give a positive force (1 N by default)",
                    self.tip_force_n,
                    if o.objective == ObjectiveKind::MinTipDeflection {
                        "minimises"
                    } else {
                        "limits"
                    }
                ),
            ));
        }
        let tip_ref = {
            let system = crate::fem::System::new(&crate::fem::Model::new(
                link.clone(),
                crate::fem::Support::Clamped,
                payload,
            )?)?;
            crate::analysis::solve_static(
                &system,
                &crate::analysis::tip_force(&system, self.tip_force_n),
            )?
            .tip_deflection_m
        };
        let tip_deflection_limit_m = match (o.tip_deflection_limit_m, o.tip_deflection_limit_ratio)
        {
            (Some(_), Some(_)) => return Err(invalid(
                "optimise.tip_deflection_limit_m",
                "give either `tip_deflection_limit_m` or `tip_deflection_limit_ratio`, not both",
            )),
            (Some(v), None) => Some((v, "optimise.tip_deflection_limit_m")),
            (None, Some(r)) => Some((r * tip_ref, "optimise.tip_deflection_limit_ratio")),
            (None, None) => None,
        };
        if let Some((v, field)) = tip_deflection_limit_m {
            if finite(field, v)? <= 0.0 {
                return Err(invalid(field, format!("must be positive, got {v}")));
            }
        }
        let start = match &o.start_m {
            None => link.design.clone(),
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
        };
        if let Some(settings) = &o.solver {
            settings.validate()?;
        }
        let track_mode = o.track_mode.unwrap_or(false);
        if track_mode && o.objective != ObjectiveKind::MaxFrequency {
            return Err(invalid(
                "optimise.track_mode",
                "mode tracking applies to max-frequency objectives only",
            ));
        }
        let spec = DesignSpec {
            reference: link.clone(),
            hub: self.hub,
            joint: self.joint,
            payload,
            goal,
            mass_rule,
            mass_factor,
            tip_deflection_limit_m: tip_deflection_limit_m.map(|(v, _)| v),
            tip_force_n: self.tip_force_n,
            lower_m,
            upper_m,
            track_mode,
        };
        // The cantilever has the fewest elastic DOFs (2n) of the two configurations.
        crate::analysis::modal::check_mode_count(spec.modes_needed(), 2 * n).map_err(|e| {
            let reason = match e {
                crate::Error::Invalid { reason, .. } => reason,
                other => other.to_string(),
            };
            let why = if track_mode {
                format!("mode {mode} with track_mode (which follows the mode through the {} modes above it)", spec.modes_needed() - mode)
            } else {
                format!("mode {mode} (the bound formulation also evaluates the mode above it)")
            };
            invalid("optimise.mode", format!("{why}: {reason}"))
        })?;
        Ok((spec, start))
    }
}
