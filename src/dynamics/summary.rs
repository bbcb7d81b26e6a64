//! The figures a motion is judged by: hub angle at the end of the torque and at the end
//! of the run, the largest tip deflection and when it occurs, the residual vibration after
//! the torque, and the settling time.

use super::{History, Simulation};
use serde::Serialize;

/// Summary of one simulated history. Angles in degrees, as the thesis gives them.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ResponseSummary {
    /// Hub angle at the end of the open-loop torque (at `residual_from_s` without one).
    pub hub_angle_end_of_torque_deg: f64,
    pub hub_angle_final_deg: f64,
    /// Largest |hub angle| over the run, with its sign.
    pub hub_angle_max_deg: f64,
    /// Largest |tip deflection| in the hub frame over the run, m.
    pub max_tip_deflection_m: f64,
    pub max_tip_deflection_time_s: f64,
    /// Largest |tip deflection| from `residual_from_s` to the end of the run, m.
    pub residual_amplitude_m: f64,
    /// When the residual vibration is measured from, s.
    pub residual_from_s: f64,
    /// The tolerance the settling time refers to, m.
    pub settling_tolerance_m: f64,
    /// The last time |tip deflection| exceeds the tolerance (0 if it never does; `None`
    /// if it still does at the end of the run).
    pub settling_time_s: Option<f64>,
    /// Largest |torque| applied, N·m.
    pub max_torque_nm: f64,
    /// Largest |work − (kinetic + strain + dissipated)| over the run relative to the
    /// largest energy: the integrator's energy error (0 for average acceleration up to
    /// rounding; HHT-α and the energy-based term add to it).
    pub energy_balance_error: f64,
    pub time_step_s: f64,
    pub steps: usize,
}

fn index_at(h: &History, t: f64) -> usize {
    let dt = if h.time_s.len() > 1 {
        h.time_s[1] - h.time_s[0]
    } else {
        1.0
    };
    ((t / dt).round().max(0.0) as usize).min(h.time_s.len() - 1)
}

/// The summary of `h`, simulated under `sim`.
pub fn summarise(h: &History, sim: &Simulation) -> ResponseSummary {
    let deg = 180.0 / std::f64::consts::PI;
    let end_of_torque = sim
        .torque
        .as_ref()
        .map_or(sim.residual_from_s, |t| t.end_s());
    let (mut max_y, mut max_t) = (0.0f64, 0.0);
    for (y, t) in h.tip_deflection_m.iter().zip(&h.time_s) {
        if y.abs() > max_y.abs() {
            max_y = *y;
            max_t = *t;
        }
    }
    let hub_max = h
        .hub_angle_rad
        .iter()
        .fold(0.0f64, |m, v| if v.abs() > m.abs() { *v } else { m });
    let from = index_at(h, sim.residual_from_s);
    let residual = h.tip_deflection_m[from..]
        .iter()
        .fold(0.0f64, |m, v| m.max(v.abs()));
    let tolerance = sim.settling_tolerance_m.unwrap_or(0.05 * max_y.abs());
    let last_out = h.tip_deflection_m.iter().rposition(|y| y.abs() > tolerance);
    let settling_time_s = match last_out {
        None => Some(0.0),
        Some(i) if i + 1 == h.time_s.len() => None,
        Some(i) => Some(h.time_s[i + 1]),
    };
    let scale = h
        .work_j
        .iter()
        .chain(&h.kinetic_j)
        .chain(&h.strain_j)
        .fold(0.0f64, |m, v| m.max(v.abs()))
        .max(f64::MIN_POSITIVE);
    let energy_error = (0..h.time_s.len())
        .map(|k| (h.work_j[k] - h.kinetic_j[k] - h.strain_j[k] - h.dissipated_j[k]).abs())
        .fold(0.0f64, f64::max)
        / scale;
    ResponseSummary {
        hub_angle_end_of_torque_deg: h.hub_angle_rad[index_at(h, end_of_torque)] * deg,
        hub_angle_final_deg: h.hub_angle_rad.last().copied().unwrap_or(0.0) * deg,
        hub_angle_max_deg: hub_max * deg,
        max_tip_deflection_m: max_y.abs(),
        max_tip_deflection_time_s: max_t,
        residual_amplitude_m: residual,
        residual_from_s: sim.residual_from_s,
        settling_tolerance_m: tolerance,
        settling_time_s,
        max_torque_nm: h.torque_nm.iter().fold(0.0f64, |m, v| m.max(v.abs())),
        energy_balance_error: energy_error,
        time_step_s: sim.time_step_s,
        steps: h.time_s.len() - 1,
    }
}
