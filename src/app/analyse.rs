//! The standard analyses of a problem: mass, beam and system frequencies, tip deflection.

use crate::analysis::{solve_modes, solve_static, ModalSettings};
use crate::error::Result;
use crate::fem::{Link, Model, Payload, Support, System};
use crate::spec::Problem;
use serde::Serialize;

/// The analyses of one link for one payload case. Field names are part of the JSON output
/// of `linkopt analyse --json` and stay stable.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct CaseReport {
    /// µ = payload mass / reference link mass.
    pub payload_ratio: f64,
    pub payload_mass_kg: f64,
    pub n_elements: usize,
    /// Link mass (payload excluded).
    pub mass_kg: f64,
    /// Natural frequencies of the clamped link (the cantilever), ascending.
    pub beam_frequencies_hz: Vec<f64>,
    /// Non-zero natural frequencies of the link on its hub (and joint); the first is the
    /// thesis' "system frequency". `None` when the problem has no hub.
    pub system_frequencies_hz: Option<Vec<f64>>,
    /// Rigid-body modes of the hub configuration (at 0 Hz, not listed above).
    pub rigid_body_modes: usize,
    /// Static tip deflection of the clamped link under the tip force.
    pub tip_deflection_m: f64,
    pub tip_slope_rad: f64,
    pub tip_force_n: f64,
    /// The KS-smoothed largest bending stress under the static load, Pa (the response
    /// `bending_stress_pa`), and the exact largest.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub bending_stress_pa: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_bending_stress_pa: Option<f64>,
    /// Critical load factor of linear buckling under the file's buckling loads.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub buckling_load_factor: Option<f64>,
    /// With a `[simulation]`: the p-norm over time steps of the tip deflection in the hub
    /// frame (the response `dynamic_tip_deflection_m`), and its exact maximum.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub dynamic_tip_deflection_m: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_dynamic_tip_deflection_m: Option<f64>,
    /// The same from `residual_from_s` on (the response `residual_vibration_m`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub residual_vibration_m: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_residual_vibration_m: Option<f64>,
}

/// Analyse `link` with `payload` on the problem's supports.
pub fn analyse_link(
    problem: &Problem,
    link: &Link,
    payload_ratio: f64,
    payload: Payload,
) -> Result<CaseReport> {
    let settings = ModalSettings::default();
    let clamped = System::new(&problem.supports.model(link.clone(), payload)?)?;
    let beam = solve_modes(&clamped, problem.modes, &settings)?;
    let stat = solve_static(
        &clamped,
        &crate::analysis::static_load(
            &clamped,
            problem.tip_force_n,
            problem.static_gravity_m_s2,
            &payload,
        ),
    )?;
    let stress = crate::analysis::stress::bending_stress(
        &clamped,
        &stat,
        problem.stress_ks_parameter,
        crate::analysis::stress::stress_scale(
            &problem.link,
            problem.tip_force_n,
            problem.static_gravity_m_s2,
        ),
        problem.static_gravity_m_s2,
    )
    .ok();
    let mut dynamics = None;
    let (system_frequencies_hz, rigid_body_modes) = match problem.hub {
        Some(hub) => {
            let support = Support::Hub {
                hub,
                joint: problem.joint,
            };
            let sys = System::new(&Model::new(link.clone(), support, payload)?)?;
            let modes = solve_modes(&sys, problem.modes, &settings)?;
            if let Some(s) = &problem.simulation {
                let sim = problem.simulation_with_payload(link, payload.mass_kg)?;
                dynamics = Some(crate::dynamics::gradient::dynamic_responses(
                    &sys,
                    &sim,
                    s.aggregation_exponent,
                    false,
                )?);
            }
            (Some(modes.elastic_frequencies_hz()), modes.rigid_body_modes)
        }
        None => (None, 0),
    };
    Ok(CaseReport {
        payload_ratio,
        payload_mass_kg: payload.mass_kg,
        n_elements: link.n_elements(),
        mass_kg: link.mass_kg(),
        beam_frequencies_hz: beam.elastic_frequencies_hz(),
        system_frequencies_hz,
        rigid_body_modes,
        tip_deflection_m: stat.tip_deflection_m,
        tip_slope_rad: stat.tip_slope_rad,
        tip_force_n: problem.tip_force_n,
        bending_stress_pa: stress.as_ref().map(|s| s.value),
        max_bending_stress_pa: stress.as_ref().map(|s| s.maximum),
        buckling_load_factor: match problem.buckling_loads {
            Some((tip, g)) => Some(
                crate::analysis::buckling::critical_load_factor(
                    &clamped,
                    tip + payload.mass_kg * g,
                    g,
                )?
                .load_factor,
            ),
            None => None,
        },
        dynamic_tip_deflection_m: dynamics.as_ref().map(|d| d.tip_deflection.value),
        max_dynamic_tip_deflection_m: dynamics.as_ref().map(|d| d.tip_deflection.maximum),
        residual_vibration_m: dynamics.as_ref().map(|d| d.residual.value),
        max_residual_vibration_m: dynamics.as_ref().map(|d| d.residual.maximum),
    })
}

/// Analyse the problem's link for every payload case.
pub fn analyse(problem: &Problem) -> Result<Vec<CaseReport>> {
    analyse_with_progress(problem, &mut |_| {})
}

/// As [`analyse`], calling `done(k)` after the k-th case (1-based).
pub fn analyse_with_progress(
    problem: &Problem,
    done: &mut dyn FnMut(usize),
) -> Result<Vec<CaseReport>> {
    let mut out = Vec::with_capacity(problem.payloads.len());
    for (k, case) in problem.payloads.iter().enumerate() {
        out.push(analyse_link(
            problem,
            &problem.link,
            case.ratio,
            case.payload,
        )?);
        done(k + 1);
    }
    Ok(out)
}

/// A report answers every response as the analysis it was made from does.
impl crate::study::Analysed for CaseReport {
    fn link_mass_kg(&self) -> f64 {
        self.mass_kg
    }
    fn frequencies_hz(&self, c: crate::study::Configuration) -> Vec<f64> {
        match c {
            crate::study::Configuration::Beam => self.beam_frequencies_hz.clone(),
            crate::study::Configuration::System => {
                self.system_frequencies_hz.clone().unwrap_or_default()
            }
        }
    }
    fn tip_deflection_m(&self) -> f64 {
        self.tip_deflection_m
    }
    fn compliance_j(&self) -> f64 {
        self.tip_force_n * self.tip_deflection_m
    }
    fn bending_stress_pa(&self) -> f64 {
        self.bending_stress_pa.unwrap_or(f64::NAN)
    }
    fn buckling_load_factor(&self) -> f64 {
        self.buckling_load_factor.unwrap_or(f64::NAN)
    }
    fn dynamic_response_m(&self, residual: bool) -> f64 {
        if residual {
            self.residual_vibration_m
        } else {
            self.dynamic_tip_deflection_m
        }
        .unwrap_or(f64::NAN)
    }
}
