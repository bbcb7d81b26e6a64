//! Responses: the quantities a study optimises or constrains, each a value and its
//! gradient in the design variables, evaluated on an analysed case.
//!
//! | name | response |
//! |---|---|
//! | `mass_kg` | link mass Σ ρ A_e h_e |
//! | `beam_f{k}_hz`, `system_f{k}_hz` | elastic frequency k of the cantilever / the hub configuration |
//! | `beam_f{k+1}_minus_f{k}_hz` | bandwidth between adjacent frequencies |
//! | `beam_f{j}_over_f{k}` | frequency ratio f_j / f_k |
//! | `tip_deflection_m` | static tip deflection of the cantilever under the tip force |
//! | `compliance_j` | compliance fᵀu of the same load (= force × tip deflection) |
//! | `bending_stress_pa` | KS-smoothed largest outer-fibre bending stress of the cantilever under the tip force (`analysis.stress_ks_parameter`) |
//! | `buckling_load_factor` | critical load factor of the vertical cantilever under `analysis.buckling_tip_load_n`, the payload's weight and the self weight at `analysis.gravity_m_s2` |
//! | `dynamic_tip_deflection_m` | p-norm over the time steps of the `[simulation]` of the tip deflection in the hub frame (a smooth upper bound of its maximum) |
//! | `residual_vibration_m` | the same from `residual_from_s` to the end |
//!
//! Gradients: frequencies by the simple-eigenvalue formula (see [`crate::sensitivity`]),
//! ∂(f_j − f_k) and ∂(f_j/f_k) = (∂f_j − (f_j/f_k) ∂f_k)/f_k by the chain rule, the static
//! responses by the adjoint of the tip load, the dynamic ones by direct differentiation of
//! the time-stepping scheme ([`crate::dynamics::gradient`]). Responses that only depend on the link
//! (mass, and the static ones while loads do not depend on the payload) are evaluated on
//! the first case only.

use super::cases::CaseAnalysis;
use crate::error::{Error, Result};
use crate::sensitivity::{frequency_gradient, tip_deflection_gradient};
use nalgebra::DMatrix;

/// What a response's value is read from: the analyses of a case, during an optimisation
/// ([`CaseAnalysis`]) or in a report of a problem's cases (`app::analyse::CaseReport`).
pub trait Analysed {
    fn link_mass_kg(&self) -> f64;
    /// Elastic frequencies (Hz) of a configuration, ascending (empty where not analysed).
    fn frequencies_hz(&self, c: Configuration) -> Vec<f64>;
    /// Static tip deflection under the tip force, m.
    fn tip_deflection_m(&self) -> f64;
    /// Compliance fᵀu of the tip force, J.
    fn compliance_j(&self) -> f64;
    /// KS-smoothed largest bending stress under the tip force, Pa (NaN where not analysed).
    fn bending_stress_pa(&self) -> f64;
    /// The exact largest bending stress of element `e` (0-based), Pa (NaN where not
    /// analysed).
    fn element_stress_pa(&self, _e: usize) -> f64 {
        f64::NAN
    }
    /// Critical buckling load factor (NaN where not analysed).
    fn buckling_load_factor(&self) -> f64;
    /// The p-norm of the simulated tip deflection over the run (`residual`: from the
    /// residual window on), m; NaN where not simulated.
    fn dynamic_response_m(&self, residual: bool) -> f64;
}

impl Analysed for CaseAnalysis {
    fn link_mass_kg(&self) -> f64 {
        self.link_mass_kg
    }
    fn frequencies_hz(&self, c: Configuration) -> Vec<f64> {
        CaseAnalysis::frequencies_hz(self, c)
    }
    fn tip_deflection_m(&self) -> f64 {
        self.statics().tip_deflection_m
    }
    fn compliance_j(&self) -> f64 {
        self.statics().compliance_j
    }
    fn bending_stress_pa(&self) -> f64 {
        self.stress().map_or(f64::NAN, |s| s.value)
    }
    fn element_stress_pa(&self, e: usize) -> f64 {
        self.stress()
            .and_then(|s| s.element_maxima.get(e).copied())
            .unwrap_or(f64::NAN)
    }
    fn buckling_load_factor(&self) -> f64 {
        self.buckling().map_or(f64::NAN, |b| b.load_factor)
    }
    fn dynamic_response_m(&self, residual: bool) -> f64 {
        let d = self.dynamics();
        if residual {
            d.residual.value
        } else {
            d.tip_deflection.value
        }
    }
}

/// Which configuration a frequency belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Configuration {
    /// The clamped link (thesis: beam frequency).
    Beam,
    /// The link on its hub (thesis: system frequency).
    System,
}

impl Configuration {
    pub fn prefix(self) -> &'static str {
        match self {
            Configuration::Beam => "beam",
            Configuration::System => "system",
        }
    }
}

/// A response of a case (modes 1-based, elastic modes only).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Response {
    Mass,
    Frequency {
        configuration: Configuration,
        mode: usize,
    },
    /// f_{lower_mode+1} − f_{lower_mode}.
    Bandwidth {
        configuration: Configuration,
        lower_mode: usize,
    },
    /// f_upper / f_lower.
    FrequencyRatio {
        configuration: Configuration,
        upper: usize,
        lower: usize,
    },
    TipDeflection,
    Compliance,
    /// KS-smoothed largest bending stress under the tip force.
    BendingStress,
    /// The exact largest bending stress of one element (0-based), for per-element limits.
    ElementStress {
        element: usize,
    },
    /// Critical load factor of linear buckling.
    BucklingLoadFactor,
    /// p-norm of the simulated tip deflection over the run.
    DynamicTipDeflection,
    /// The same over the residual window.
    ResidualVibration,
}

impl Response {
    /// The name used in problem files and output columns.
    pub fn name(&self) -> String {
        match *self {
            Response::Mass => "mass_kg".into(),
            Response::Frequency {
                configuration,
                mode,
            } => format!("{}_f{mode}_hz", configuration.prefix()),
            Response::Bandwidth {
                configuration,
                lower_mode,
            } => format!(
                "{}_f{}_minus_f{lower_mode}_hz",
                configuration.prefix(),
                lower_mode + 1
            ),
            Response::FrequencyRatio {
                configuration,
                upper,
                lower,
            } => format!("{}_f{upper}_over_f{lower}", configuration.prefix()),
            Response::TipDeflection => "tip_deflection_m".into(),
            Response::Compliance => "compliance_j".into(),
            Response::BendingStress => "bending_stress_pa".into(),
            Response::ElementStress { element } => {
                format!("element_{}_bending_stress_pa", element + 1)
            }
            Response::BucklingLoadFactor => "buckling_load_factor".into(),
            Response::DynamicTipDeflection => "dynamic_tip_deflection_m".into(),
            Response::ResidualVibration => "residual_vibration_m".into(),
        }
    }

    /// Parse a response name (see the module table); `field` names it in errors.
    pub fn parse(name: &str, field: &str) -> Result<Response> {
        let bad = || {
            Error::invalid(
                field,
                format!(
                    "unknown response `{name}`; responses are mass_kg, beam_f1_hz (or system_…), \
                     beam_f2_minus_f1_hz, beam_f2_over_f1, tip_deflection_m, compliance_j, \
                     bending_stress_pa, buckling_load_factor, dynamic_tip_deflection_m, residual_vibration_m"
                ),
            )
        };
        match name {
            "mass_kg" => return Ok(Response::Mass),
            "tip_deflection_m" => return Ok(Response::TipDeflection),
            "compliance_j" => return Ok(Response::Compliance),
            "bending_stress_pa" => return Ok(Response::BendingStress),
            "buckling_load_factor" => return Ok(Response::BucklingLoadFactor),
            "dynamic_tip_deflection_m" => return Ok(Response::DynamicTipDeflection),
            "residual_vibration_m" => return Ok(Response::ResidualVibration),
            _ => {}
        }
        if let Some(k) = name
            .strip_prefix("element_")
            .and_then(|r| r.strip_suffix("_bending_stress_pa"))
        {
            return match k.parse::<usize>() {
                Ok(k) if k >= 1 => Ok(Response::ElementStress { element: k - 1 }),
                _ => Err(bad()),
            };
        }
        let (configuration, rest) = if let Some(r) = name.strip_prefix("beam_") {
            (Configuration::Beam, r)
        } else if let Some(r) = name.strip_prefix("system_") {
            (Configuration::System, r)
        } else {
            return Err(bad());
        };
        let mode = |s: &str| -> Result<usize> {
            let k: usize = s
                .strip_prefix('f')
                .and_then(|k| k.parse().ok())
                .ok_or_else(bad)?;
            if k == 0 {
                return Err(Error::invalid(field, "modes are numbered from 1"));
            }
            Ok(k)
        };
        // The objective names of summary.json, accepted as aliases.
        if let Some(k) = rest
            .strip_prefix("frequency_")
            .and_then(|r| r.strip_suffix("_hz"))
        {
            return Ok(Response::Frequency {
                configuration,
                mode: mode(&format!("f{k}"))?,
            });
        }
        if let Some(r) = rest.strip_suffix("_hz") {
            if let Some((a, b)) = r.split_once("_minus_") {
                let (upper, lower) = (mode(a)?, mode(b)?);
                if upper != lower + 1 {
                    return Err(Error::invalid(
                        field,
                        format!(
                            "`{name}`: a bandwidth is between adjacent modes, f{} − f{lower}",
                            lower + 1
                        ),
                    ));
                }
                return Ok(Response::Bandwidth {
                    configuration,
                    lower_mode: lower,
                });
            }
            return Ok(Response::Frequency {
                configuration,
                mode: mode(r)?,
            });
        }
        if let Some((a, b)) = rest.split_once("_over_") {
            return Ok(Response::FrequencyRatio {
                configuration,
                upper: mode(a)?,
                lower: mode(b)?,
            });
        }
        Err(bad())
    }

    pub fn configuration(&self) -> Option<Configuration> {
        match *self {
            Response::Frequency { configuration, .. }
            | Response::Bandwidth { configuration, .. }
            | Response::FrequencyRatio { configuration, .. } => Some(configuration),
            _ => None,
        }
    }

    /// The highest elastic mode the response involves (0 for none).
    pub fn highest_mode(&self) -> usize {
        match *self {
            Response::Frequency { mode, .. } => mode,
            Response::Bandwidth { lower_mode, .. } => lower_mode + 1,
            Response::FrequencyRatio { upper, lower, .. } => upper.max(lower),
            _ => 0,
        }
    }

    /// Whether the response needs the static analysis.
    pub fn is_static(&self) -> bool {
        matches!(
            self,
            Response::TipDeflection
                | Response::Compliance
                | Response::BendingStress
                | Response::ElementStress { .. }
        )
    }

    /// Whether the response needs the buckling analysis of the case.
    pub fn is_buckling(&self) -> bool {
        matches!(self, Response::BucklingLoadFactor)
    }

    /// Whether the response needs the simulation of the case.
    pub fn is_dynamic(&self) -> bool {
        matches!(
            self,
            Response::DynamicTipDeflection | Response::ResidualVibration
        )
    }

    /// Whether the value changes with the payload case (frequencies and motions do; the
    /// mass and the static responses to a tip force do not).
    pub fn depends_on_case(&self) -> bool {
        self.configuration().is_some() || self.is_dynamic() || self.is_buckling()
    }

    /// The response's value on an analysed case (`mass_kg`: the link's); NaN for a mode
    /// the analysis does not hold.
    pub fn value(&self, a: &dyn Analysed) -> f64 {
        let at = |f: &[f64], k: usize| f.get(k - 1).copied().unwrap_or(f64::NAN);
        match *self {
            Response::Mass => a.link_mass_kg(),
            Response::Frequency {
                configuration,
                mode,
            } => at(&a.frequencies_hz(configuration), mode),
            Response::Bandwidth {
                configuration,
                lower_mode,
            } => {
                let f = a.frequencies_hz(configuration);
                at(&f, lower_mode + 1) - at(&f, lower_mode)
            }
            Response::FrequencyRatio {
                configuration,
                upper,
                lower,
            } => {
                let f = a.frequencies_hz(configuration);
                at(&f, upper) / at(&f, lower)
            }
            Response::TipDeflection => a.tip_deflection_m(),
            Response::Compliance => a.compliance_j(),
            Response::BendingStress => a.bending_stress_pa(),
            Response::ElementStress { element } => a.element_stress_pa(element),
            Response::BucklingLoadFactor => a.buckling_load_factor(),
            Response::DynamicTipDeflection => a.dynamic_response_m(false),
            Response::ResidualVibration => a.dynamic_response_m(true),
        }
    }

    /// ∂(value)/∂x over the element design values x (m).
    pub fn gradient(&self, a: &CaseAnalysis) -> Result<Vec<f64>> {
        let freq = |c: Configuration, k: usize| -> Result<Vec<f64>> {
            let (system, modes) = a.modal(c);
            frequency_gradient(system, modes, k - 1)
        };
        Ok(match *self {
            Response::Mass => a.clamped.mass_gradient(),
            Response::Frequency {
                configuration,
                mode,
            } => freq(configuration, mode)?,
            Response::Bandwidth {
                configuration,
                lower_mode,
            } => {
                let hi = freq(configuration, lower_mode + 1)?;
                let lo = freq(configuration, lower_mode)?;
                hi.iter().zip(&lo).map(|(a, b)| a - b).collect()
            }
            Response::FrequencyRatio {
                configuration,
                upper,
                lower,
            } => {
                let f = a.frequencies_hz(configuration);
                let (fu, fl) = (f[upper - 1], f[lower - 1]);
                let gu = freq(configuration, upper)?;
                let gl = freq(configuration, lower)?;
                gu.iter()
                    .zip(&gl)
                    .map(|(u, l)| (u - fu / fl * l) / fl)
                    .collect()
            }
            // Under a tip force alone the tip deflection is the compliance over the force;
            // with weight its own adjoint is solved.
            Response::TipDeflection if a.static_gravity_m_s2() == 0.0 => {
                tip_deflection_gradient(&a.clamped, a.statics(), a.tip_force_n)
            }
            Response::TipDeflection => crate::sensitivity::tip_deflection_gradient_with_weight(
                &a.clamped,
                a.statics(),
                a.static_gravity_m_s2(),
            ),
            Response::Compliance => crate::sensitivity::compliance_gradient_with_weight(
                &a.clamped,
                a.statics(),
                a.static_gravity_m_s2(),
            ),
            Response::BendingStress => {
                let (rho, sigma_ref) = a.stress_parameters();
                crate::analysis::stress::bending_stress_gradient(
                    &a.clamped,
                    a.statics(),
                    rho,
                    sigma_ref,
                    a.static_gravity_m_s2(),
                )?
            }
            Response::ElementStress { element } => {
                crate::analysis::stress::element_stress_gradient(
                    &a.clamped,
                    a.statics(),
                    element,
                    a.static_gravity_m_s2(),
                )?
            }
            Response::BucklingLoadFactor => {
                let b = a.buckling().ok_or_else(|| {
                    Error::invalid("buckling", "the case was not analysed for buckling")
                })?;
                crate::analysis::buckling::load_factor_gradient(&a.clamped, b, a.gravity_m_s2())
            }
            Response::DynamicTipDeflection => {
                a.dynamic_gradients()?.tip_deflection.gradient.clone()
            }
            Response::ResidualVibration => a.dynamic_gradients()?.residual.gradient.clone(),
        })
    }
}

impl Response {
    /// Whether linkopt has ∂²r/∂x∂x for this response on this case: frequencies,
    /// bandwidths, and the compliance and tip deflection under a tip force alone, on a link
    /// whose tip is not held. Mass is linear in the area ratios and is the caller's.
    pub fn has_hessian(&self, a: &CaseAnalysis) -> bool {
        let system = match self.configuration() {
            Some(c) => a.modal(c).0,
            None => &a.clamped,
        };
        let kind = match self {
            Response::Frequency { .. } | Response::Bandwidth { .. } => true,
            Response::Compliance | Response::TipDeflection => a.static_gravity_m_s2() == 0.0,
            _ => false,
        };
        kind && crate::hessian::available_for(system)
    }

    /// ∂²r/∂x∂x over the element design variables where [`Self::has_hessian`], `None`
    /// for the others.
    pub fn hessian(&self, a: &CaseAnalysis) -> Result<Option<DMatrix<f64>>> {
        if !self.has_hessian(a) {
            return Ok(None);
        }
        let freq = |c: Configuration, k: usize| -> Result<DMatrix<f64>> {
            let (system, modes) = a.modal(c);
            crate::hessian::frequency_hessian(system, modes, k - 1)
        };
        Ok(match *self {
            Response::Frequency {
                configuration,
                mode,
            } => Some(freq(configuration, mode)?),
            Response::Bandwidth {
                configuration,
                lower_mode,
            } => Some(freq(configuration, lower_mode + 1)? - freq(configuration, lower_mode)?),
            Response::Compliance => {
                Some(crate::hessian::compliance_hessian(&a.clamped, a.statics())?)
            }
            Response::TipDeflection => {
                Some(crate::hessian::compliance_hessian(&a.clamped, a.statics())? / a.tip_force_n)
            }
            _ => None,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for r in [
            Response::Mass,
            Response::TipDeflection,
            Response::Compliance,
            Response::BendingStress,
            Response::ElementStress { element: 4 },
            Response::BucklingLoadFactor,
            Response::DynamicTipDeflection,
            Response::ResidualVibration,
            Response::Frequency {
                configuration: Configuration::System,
                mode: 3,
            },
            Response::Bandwidth {
                configuration: Configuration::Beam,
                lower_mode: 1,
            },
            Response::FrequencyRatio {
                configuration: Configuration::Beam,
                upper: 2,
                lower: 1,
            },
        ] {
            assert_eq!(Response::parse(&r.name(), "f").unwrap(), r);
        }
        assert_eq!(
            Response::parse("beam_frequency_2_hz", "f").unwrap(),
            Response::parse("beam_f2_hz", "f").unwrap()
        );
        assert!(Response::parse("beam_f0_hz", "f").is_err());
        assert!(Response::parse("beam_f3_minus_f1_hz", "f").is_err());
        assert!(Response::parse("weight", "f").is_err());
    }
}
