//! The exact response of the undamped discrete model to an open-loop torque, by modal
//! superposition over every mode (rigid and elastic): with M-orthonormal shapes φ_k and
//! g_k = φ_kᵀ f (f the unit hub torque load), each modal coordinate obeys
//! η̈_k + ω_k² η_k = g_k τ(t) from rest, solved in closed form:
//!
//! * sine A sin Ωt on [0, T]: η = g A (sin Ωt − (Ω/ω) sin ωt)/(ω² − Ω²) (ω ≠ Ω;
//!   g A (sin Ωt − Ωt cos Ωt)/(2Ω²) at resonance, g A (t − sin(Ωt)/Ω)/Ω for the rigid
//!   mode), free vibration from the state at T afterwards;
//! * piecewise-linear torques: on each piece τ = p + s(t − t_i), so η is the quasi-static
//!   (p + s(t − t_i))/ω² plus free vibration matching the state at t_i (a cubic in t for
//!   the rigid mode).
//!
//! Nothing is discretised in time, so this is the reference the integrator converges to.

use super::torque::TorqueInput;
use crate::analysis::modal::{max_mode_count, solve_modes, ModalSettings};
use crate::error::{Error, Result};
use crate::fem::System;

/// Hub angle (rad) and tip deflection in the hub frame (m) at each of `times`.
pub fn exact_response(
    system: &System,
    torque: &TorqueInput,
    times: &[f64],
) -> Result<(Vec<f64>, Vec<f64>)> {
    let hub = system.hub_dof().ok_or_else(|| {
        Error::invalid(
            "hub",
            "a simulation drives the hub with a torque: add a [hub] section",
        )
    })?;
    let rigid = system.rigid_modes().len();
    let elastic = system.n_dofs() - rigid;
    let modes = solve_modes(system, max_mode_count(elastic), &ModalSettings::default())?;
    if modes.shapes.len() != system.n_dofs() {
        return Err(Error::Numerical {
            routine: "modal superposition",
            reason: format!(
                "needs all {} modes, the eigensolver gives {}",
                system.n_dofs(),
                modes.shapes.len()
            ),
        });
    }
    let tip = system.tip_dofs().0;
    let mut hub_angle = vec![0.0; times.len()];
    let mut tip_deflection = vec![0.0; times.len()];
    for (shape, &lambda) in modes.shapes.iter().zip(&modes.eigenvalues) {
        let g = shape[hub];
        let omega = lambda.max(0.0).sqrt();
        for (i, &t) in times.iter().enumerate() {
            let eta = g * unit_modal_response(omega, torque, t);
            hub_angle[i] += shape[hub] * eta;
            tip_deflection[i] += shape[tip] * eta;
        }
    }
    Ok((hub_angle, tip_deflection))
}

/// (η, η̇) at t of η̈ + ω²η = τ(t) from rest.
fn unit_modal_response(omega: f64, torque: &TorqueInput, t: f64) -> f64 {
    match torque {
        TorqueInput::Sine {
            amplitude_nm,
            duration_s,
        } => {
            let big = 2.0 * std::f64::consts::PI / duration_s;
            let (eta, rate) = sine_forced(omega, big, t.min(*duration_s));
            let scaled = (amplitude_nm * eta, amplitude_nm * rate);
            if t <= *duration_s {
                scaled.0
            } else {
                free(omega, scaled, t - duration_s).0
            }
        }
        other => piecewise_linear(omega, &other.breakpoints(), t),
    }
}

/// Response to sin Ωt from rest, at t.
fn sine_forced(omega: f64, big: f64, t: f64) -> (f64, f64) {
    if omega == 0.0 {
        return (
            (t - (big * t).sin() / big) / big,
            (1.0 - (big * t).cos()) / big,
        );
    }
    if ((omega - big) / big).abs() < 1e-9 {
        let w = big;
        return (
            ((w * t).sin() - w * t * (w * t).cos()) / (2.0 * w * w),
            t * (w * t).sin() / 2.0,
        );
    }
    let d = omega * omega - big * big;
    (
        ((big * t).sin() - big / omega * (omega * t).sin()) / d,
        (big * (big * t).cos() - big * (omega * t).cos()) / d,
    )
}

/// Free vibration over a time s from the state (η, η̇).
fn free(omega: f64, (eta, rate): (f64, f64), s: f64) -> (f64, f64) {
    if omega == 0.0 {
        return (eta + rate * s, rate);
    }
    let (sn, cs) = (omega * s).sin_cos();
    (eta * cs + rate / omega * sn, -eta * omega * sn + rate * cs)
}

/// Response to the piecewise-linear torque through `points` (zero outside), at t.
fn piecewise_linear(omega: f64, points: &[(f64, f64)], t: f64) -> f64 {
    let mut state = (0.0, 0.0);
    let mut now = points.first().map_or(0.0, |p| p.0).max(0.0);
    if t <= now {
        return 0.0;
    }
    for w in points.windows(2) {
        let ((t0, v0), (t1, v1)) = (w[0], w[1]);
        if t1 <= t0 {
            continue;
        }
        let end = t1.min(t);
        let slope = (v1 - v0) / (t1 - t0);
        state = linear_piece(omega, state, v0, slope, end - t0);
        now = end;
        if t <= t1 {
            return state.0;
        }
    }
    free(omega, state, t - now).0
}

/// State after a time s under τ = p + q·(elapsed), from `state`.
fn linear_piece(omega: f64, (eta, rate): (f64, f64), p: f64, q: f64, s: f64) -> (f64, f64) {
    if omega == 0.0 {
        return (
            eta + rate * s + p * s * s / 2.0 + q * s.powi(3) / 6.0,
            rate + p * s + q * s * s / 2.0,
        );
    }
    let w2 = omega * omega;
    // η = (p + q τ)/ω² + A cos ωτ + B sin ωτ.
    let a = eta - p / w2;
    let b = (rate - q / w2) / omega;
    let (sn, cs) = (omega * s).sin_cos();
    (
        (p + q * s) / w2 + a * cs + b * sn,
        q / w2 - a * omega * sn + b * omega * cs,
    )
}
