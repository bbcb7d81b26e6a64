//! The linear frequency response to a harmonic hub torque τ = T e^{iωt}: with every mode
//! of the model (M-orthonormal shapes φ_k, eigenvalues ω_k²) and proportional damping,
//!
//! ```text
//!   q̂(ω) = Σ_k φ_k (φ_kᵀ f) / (ω_k² − ω² + i ω c_k),
//! ```
//!
//! c_k = 2 ζ ω_k for a modal damping ratio ζ, or α + β ω_k² for Rayleigh damping
//! C = αM + βK (exact: both keep the modes uncoupled). Amplitudes are per unit torque:
//! the tip deflection in the hub frame (m/N·m) and the hub angle (rad/N·m).
//!
//! The response to a prescribed harmonic hub motion θ = Θ e^{iωt} (seed 000's excitation)
//! is the same sum over the modes of the link with its root held (the cantilever), under
//! the inertial load ω² M_eh Θ of the hub's motion on the elastic DOFs; amplitudes are per
//! radian of hub motion, and its peaks are the beam frequencies. Resonance
//! peaks are the local maxima of the tip amplitude on the grid, each refined by Brent's
//! method (argmin) between its neighbours, that lie within [`RESONANCE_BAND`] of a natural
//! frequency.

use crate::analysis::modal::{max_mode_count, solve_modes, ModalSettings};
use crate::error::{Error, Result};
use crate::fem::System;
use argmin::core::{CostFunction, Executor, State};
use argmin::solver::brent::BrentOpt;
use serde::Serialize;

/// How the modes are damped.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Damping {
    /// The same ratio ζ for every elastic mode (the rigid mode undamped).
    Modal { ratio: f64 },
    /// C = α M + β K.
    Rayleigh { alpha: f64, beta: f64 },
}

/// What drives the link.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Excitation {
    /// A harmonic hub torque; amplitudes per N·m.
    HubTorque,
    /// A prescribed harmonic hub angle; amplitudes per rad.
    HubMotion,
}

/// The response on a frequency grid, and its peaks.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FrequencyResponse {
    pub excitation: Excitation,
    pub frequency_hz: Vec<f64>,
    /// |tip deflection| per unit torque, m/(N·m) (per unit hub angle, m/rad, under hub
    /// motion).
    pub tip_amplitude: Vec<f64>,
    /// Phase of the tip deflection against the torque, degrees.
    pub tip_phase_deg: Vec<f64>,
    /// |hub angle| per unit torque, rad/(N·m) (empty under hub motion, where it is given).
    pub hub_amplitude: Vec<f64>,
    pub peaks: Vec<Peak>,
}

/// How close (relative) a maximum of the response must lie to a natural frequency to be
/// listed as a resonance peak.
pub const RESONANCE_BAND: f64 = 0.05;

/// A resonance peak of the tip amplitude.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Peak {
    pub frequency_hz: f64,
    pub tip_amplitude: f64,
    /// The natural frequency of the system nearest to the peak, Hz.
    pub nearest_natural_frequency_hz: f64,
}

/// The modal data the response is summed from.
struct ModalSum {
    /// (ω_k², c_k, φ_k[tip] g_k, φ_k[hub] g_k).
    terms: Vec<(f64, f64, f64, f64)>,
    /// The load grows as ω² (an inertial load of prescribed motion).
    inertial: bool,
}

impl ModalSum {
    /// (tip, hub) complex amplitudes at ω, as (re, im) pairs.
    fn at(&self, omega: f64) -> ((f64, f64), (f64, f64)) {
        let (mut tip, mut hub) = ((0.0, 0.0), (0.0, 0.0));
        for &(w2, c, t, h) in &self.terms {
            // 1 / (a + i b) = (a − i b) / (a² + b²).
            let (a, b) = (w2 - omega * omega, omega * c);
            let d = a * a + b * b;
            let (re, im) = (a / d, -b / d);
            tip.0 += t * re;
            tip.1 += t * im;
            hub.0 += h * re;
            hub.1 += h * im;
        }
        if self.inertial {
            let w2 = omega * omega;
            tip = (tip.0 * w2, tip.1 * w2);
            hub = (hub.0 * w2, hub.1 * w2);
        }
        (tip, hub)
    }

    fn tip_amplitude(&self, omega: f64) -> f64 {
        let ((re, im), _) = self.at(omega);
        re.hypot(im)
    }
}

/// −|tip amplitude| at a frequency in Hz, for Brent's method.
struct NegativeTip<'a>(&'a ModalSum);

impl CostFunction for NegativeTip<'_> {
    type Param = f64;
    type Output = f64;
    fn cost(&self, f: &f64) -> std::result::Result<f64, argmin::core::Error> {
        Ok(-self.0.tip_amplitude(2.0 * std::f64::consts::PI * f))
    }
}

/// The response of `system` (on a hub) at `frequencies_hz` (ascending, positive).
pub fn frequency_response(
    system: &System,
    damping: Damping,
    frequencies_hz: &[f64],
) -> Result<FrequencyResponse> {
    let hub = system.hub_dof().ok_or_else(|| {
        Error::invalid("hub", "the response to a hub torque needs a [hub] section")
    })?;
    let tip = system.tip_dofs().0;
    let elastic = system.n_dofs() - system.rigid_modes().len();
    let modes = solve_modes(system, max_mode_count(elastic), &ModalSettings::default())?;
    let load: Vec<f64> = (0..system.n_dofs())
        .map(|i| if i == hub { 1.0 } else { 0.0 })
        .collect();
    let sum = modal_sum(&modes, damping, &load, tip, Some(hub), false);
    respond(sum, &modes, Excitation::HubTorque, frequencies_hz)
}

/// The response of the link to a prescribed hub motion: `on_hub` gives the coupling of the
/// hub angle to the elastic DOFs, `clamped` (the same link, payload and mesh with its root
/// held) the modes.
pub fn hub_motion_response(
    on_hub: &System,
    clamped: &System,
    damping: Damping,
    frequencies_hz: &[f64],
) -> Result<FrequencyResponse> {
    let hub = on_hub.hub_dof().ok_or_else(|| {
        Error::invalid("hub", "the response to a hub motion needs a [hub] section")
    })?;
    let nodes = on_hub.node_dofs();
    if nodes.len() != clamped.n_dofs() {
        return Err(Error::invalid(
            "frequency_response.excitation",
            "hub motion is prescribed for a link clamped to its hub (no joint)",
        ));
    }
    let mut unit = vec![0.0; on_hub.n_dofs()];
    unit[hub] = 1.0;
    let mut column = vec![0.0; on_hub.n_dofs()];
    on_hub.mass_mul(&unit, &mut column);
    // M_eh on the elastic DOFs, which are the clamped system's in the same order; the load
    // is −M_eh θ̈ = ω² M_eh Θ.
    let load: Vec<f64> = column[nodes].to_vec();
    let modes = solve_modes(
        clamped,
        max_mode_count(clamped.n_dofs()),
        &ModalSettings::default(),
    )?;
    let sum = modal_sum(&modes, damping, &load, clamped.tip_dofs().0, None, true);
    respond(sum, &modes, Excitation::HubMotion, frequencies_hz)
}

/// The modal sum of `modes` under `load`, read at `tip` (and `hub`).
fn modal_sum(
    modes: &crate::analysis::Modes,
    damping: Damping,
    load: &[f64],
    tip: usize,
    hub: Option<usize>,
    inertial: bool,
) -> ModalSum {
    let terms = modes
        .shapes
        .iter()
        .zip(&modes.eigenvalues)
        .enumerate()
        .map(|(k, (phi, &w2))| {
            let w2 = w2.max(0.0);
            let c = match damping {
                Damping::Modal { ratio } if k >= modes.rigid_body_modes => 2.0 * ratio * w2.sqrt(),
                Damping::Modal { .. } => 0.0,
                Damping::Rayleigh { alpha, beta } => alpha + beta * w2,
            };
            let g: f64 = phi.iter().zip(load).map(|(a, b)| a * b).sum();
            (w2, c, phi[tip] * g, hub.map_or(0.0, |h| phi[h] * g))
        })
        .collect();
    ModalSum { terms, inertial }
}

/// The response of `sum` on the grid and its peaks (against the elastic frequencies of
/// `modes`).
fn respond(
    sum: ModalSum,
    modes: &crate::analysis::Modes,
    excitation: Excitation,
    frequencies_hz: &[f64],
) -> Result<FrequencyResponse> {
    let two_pi = 2.0 * std::f64::consts::PI;
    let mut out = FrequencyResponse {
        excitation,
        frequency_hz: frequencies_hz.to_vec(),
        tip_amplitude: Vec::with_capacity(frequencies_hz.len()),
        tip_phase_deg: Vec::with_capacity(frequencies_hz.len()),
        hub_amplitude: Vec::with_capacity(frequencies_hz.len()),
        peaks: Vec::new(),
    };
    for &f in frequencies_hz {
        let ((tr, ti), (hr, hi)) = sum.at(two_pi * f);
        out.tip_amplitude.push(tr.hypot(ti));
        out.tip_phase_deg.push(ti.atan2(tr).to_degrees());
        if excitation == Excitation::HubTorque {
            out.hub_amplitude.push(hr.hypot(hi));
        }
    }
    let natural = modes.elastic_frequencies_hz();
    let a = &out.tip_amplitude;
    for i in 1..a.len().saturating_sub(1) {
        if a[i] > a[i - 1] && a[i] >= a[i + 1] {
            let (lo, hi) = (frequencies_hz[i - 1], frequencies_hz[i + 1]);
            let solver = BrentOpt::new(lo, hi).set_tolerance(1e-12, 1e-12);
            let refined = Executor::new(NegativeTip(&sum), solver)
                .configure(|s| s.param(frequencies_hz[i]).max_iters(100))
                .run()
                .ok()
                .and_then(|r| r.state().get_best_param().copied())
                .unwrap_or(frequencies_hz[i]);
            let nearest = natural
                .iter()
                .copied()
                .min_by(|x, y| (x - refined).abs().total_cmp(&(y - refined).abs()))
                .unwrap_or(f64::NAN);
            // A maximum far from every natural frequency is no resonance (under hub
            // motion the ω² load lifts the response between modes into such humps).
            let resonant = (refined - nearest).abs() <= RESONANCE_BAND * nearest;
            if !resonant {
                continue;
            }
            out.peaks.push(Peak {
                frequency_hz: refined,
                tip_amplitude: sum.tip_amplitude(two_pi * refined),
                nearest_natural_frequency_hz: nearest,
            });
        }
    }
    Ok(out)
}

/// `points` frequencies from `from_hz` to `to_hz`, evenly spaced.
pub fn grid(from_hz: f64, to_hz: f64, points: usize) -> Vec<f64> {
    if points < 2 {
        return vec![from_hz];
    }
    (0..points)
        .map(|k| from_hz + (to_hz - from_hz) * k as f64 / (points - 1) as f64)
        .collect()
}
