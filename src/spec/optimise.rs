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
        let modes_needed = goal.modes_evaluated();
        if modes_needed > 2 * n {
            return Err(invalid(
                "optimise.mode",
                format!(
                    "mode {mode} needs {modes_needed} modes but {n} elements have only {}",
                    2 * n
                ),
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
        for e in 0..n {
            if lower_m[e] > upper_m[e] {
                return Err(invalid(
                    "optimise.lower_bound_ratio",
                    format!(
                        "bounds contradict: lower bound {} m exceeds upper bound {} m (element {e})",
                        lower_m[e], upper_m[e]
                    ),
                ));
            }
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
        Ok((
            DesignSpec {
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
            },
            start,
        ))
    }
}
