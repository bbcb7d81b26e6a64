//! The linear frequency response to a harmonic hub torque τ = T e^{iωt}: with every mode
//! of the model (M-orthonormal shapes φ_k, eigenvalues ω_k²) and proportional damping,
//!
//! ```text
//!   q̂(ω) = Σ_k φ_k (φ_kᵀ f) / (ω_k² − ω² + i ω c_k),
//! ```
//!
//! c_k = 2 ζ ω_k for a modal damping ratio ζ, or α + β ω_k² for Rayleigh damping
//! C = αM + βK (exact: both keep the modes uncoupled). Amplitudes are per unit torque:
//! the tip deflection in the hub frame (m/N·m) and the hub angle (rad/N·m). Resonance
//! peaks are the local maxima of the tip amplitude on the grid, each refined by Brent's
//! method (argmin) between its neighbours.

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

/// The response on a frequency grid, and its peaks.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FrequencyResponse {
    pub frequency_hz: Vec<f64>,
    /// |tip deflection| per unit torque, m/(N·m).
    pub tip_amplitude: Vec<f64>,
    /// Phase of the tip deflection against the torque, degrees.
    pub tip_phase_deg: Vec<f64>,
    /// |hub angle| per unit torque, rad/(N·m).
    pub hub_amplitude: Vec<f64>,
    pub peaks: Vec<Peak>,
}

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
            let g = phi[hub];
            (w2, c, phi[tip] * g, phi[hub] * g)
        })
        .collect();
    let sum = ModalSum { terms };
    let two_pi = 2.0 * std::f64::consts::PI;
    let mut out = FrequencyResponse {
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
        out.hub_amplitude.push(hr.hypot(hi));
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
