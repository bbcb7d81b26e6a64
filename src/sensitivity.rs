//! Analytic design sensitivities, assembled element by element, and a central-difference
//! checker.
//!
//! * Mass: ∂m/∂x_e = ρ h_e dA/dx_e.
//! * Simple eigenvalue λ with M-normalised mode φ:
//!   `∂λ/∂x_e = φ_eᵀ (∂K_e/∂x_e) φ_e − λ φ̄_eᵀ (∂M_e/∂x_e) φ̄_e`, where φ_e is the
//!   element's elastic motion (chain coordinates, see [`crate::fem::chain`]) and φ̄_e its
//!   absolute motion; frequency f = √λ/2π gives ∂f = ∂λ/(8π² f).
//! * Linear output z = gᵀu of K u = f (loads independent of the design), by the adjoint
//!   K ψ = g: `∂z/∂x_e = −ψ_eᵀ (∂K_e/∂x_e) u_e`. The compliance fᵀu and the tip deflection
//!   under a tip load are the self-adjoint cases ψ = u and ψ = u/P.
//!
//! A simple-eigenvalue gradient is wrong where two eigenvalues meet: [`relative_gap`]
//! measures how close a mode is to its neighbours so callers can tell.

use crate::analysis::{Modes, StaticResponse};
use crate::error::{Error, Result};
use crate::fem::System;
use nalgebra::Vector4;

/// Elastic (chain) and absolute (nodal) local vectors of element e.
fn element_vectors(
    system: &System,
    e: usize,
    chain: &[f64],
    nodal: &[f64],
) -> (Vector4<f64>, Vector4<f64>) {
    (
        system.element_chain_vector(e, chain),
        system.mass_maps()[e].gather(nodal),
    )
}

/// ∂m/∂x for every element.
pub fn mass_gradient(system: &System) -> Vec<f64> {
    system.mass_gradient()
}

/// ∂λ/∂x for eigenvalue `lambda` with M-normalised shape (`chain`, `nodal`).
pub fn eigenvalue_gradient(system: &System, lambda: f64, chain: &[f64], nodal: &[f64]) -> Vec<f64> {
    let element = system.element();
    system
        .element_properties()
        .iter()
        .enumerate()
        .map(|(e, p)| {
            let (u, ubar) = element_vectors(system, e, chain, nodal);
            element.stiffness_derivative_form(p, &u, &u)
                - lambda * element.mass_derivative_form(p, &ubar)
        })
        .collect()
}

/// ∂f/∂x (Hz/m) of elastic mode `k` (0 = the first non-zero frequency) of `modes`.
pub fn frequency_gradient(system: &System, modes: &Modes, k: usize) -> Result<Vec<f64>> {
    let i = modes.rigid_body_modes + k;
    if i >= modes.eigenvalues.len() {
        return Err(Error::invalid(
            "mode",
            format!("mode {} was not computed", k + 1),
        ));
    }
    let lambda = modes.eigenvalues[i];
    let f = lambda.sqrt() / (2.0 * std::f64::consts::PI);
    let scale = 1.0 / (8.0 * std::f64::consts::PI * std::f64::consts::PI * f);
    Ok(
        eigenvalue_gradient(system, lambda, &modes.chain_shapes[i], &modes.shapes[i])
            .into_iter()
            .map(|g| g * scale)
            .collect(),
    )
}

/// ∂z/∂x of the linear output z = gᵀu, given the static state `u` and the adjoint state
/// `psi` (K ψ = g), both in chain coordinates.
pub fn adjoint_gradient(system: &System, u_chain: &[f64], psi_chain: &[f64]) -> Vec<f64> {
    let element = system.element();
    system
        .element_properties()
        .iter()
        .enumerate()
        .map(|(e, p)| {
            let u = system.element_chain_vector(e, u_chain);
            let psi = system.element_chain_vector(e, psi_chain);
            -element.stiffness_derivative_form(p, &psi, &u)
        })
        .collect()
}

/// ∂(fᵀu)/∂x, the compliance gradient −u_eᵀ ∂K_e u_e.
pub fn compliance_gradient(system: &System, response: &StaticResponse) -> Vec<f64> {
    adjoint_gradient(
        system,
        &response.chain_displacements,
        &response.chain_displacements,
    )
}

/// ∂(tip deflection)/∂x under a tip force `force_n` (the response must be to that load):
/// the tip deflection is the compliance divided by the force.
pub fn tip_deflection_gradient(
    system: &System,
    response: &StaticResponse,
    force_n: f64,
) -> Vec<f64> {
    compliance_gradient(system, response)
        .into_iter()
        .map(|g| g / force_n)
        .collect()
}

/// ∂(fᵀu)/∂x for a load with self weight at `gravity_m_s2`: 2uᵀ∂f/∂x − uᵀ∂K/∂x u.
pub fn compliance_gradient_with_weight(
    system: &System,
    response: &StaticResponse,
    gravity_m_s2: f64,
) -> Vec<f64> {
    let load =
        crate::analysis::self_weight_derivative_work(system, &response.displacements, gravity_m_s2);
    compliance_gradient(system, response)
        .into_iter()
        .zip(load)
        .map(|(k, f)| k + 2.0 * f)
        .collect()
}

/// ∂(tip deflection)/∂x for a load with self weight at `gravity_m_s2`: the adjoint
/// ψ = K⁻¹ e_tip of a unit tip force, ψᵀ(∂f/∂x − ∂K/∂x u).
pub fn tip_deflection_gradient_with_weight(
    system: &System,
    response: &StaticResponse,
    gravity_m_s2: f64,
) -> Vec<f64> {
    let unit = crate::analysis::tip_force(system, 1.0);
    let mut psi_chain = vec![0.0; unit.len()];
    system.nodal_to_chain_forces(&unit, &mut psi_chain);
    system.chain_stiffness_solve_in_place(&mut psi_chain);
    let mut psi = vec![0.0; unit.len()];
    system.chain_to_nodal(&psi_chain, &mut psi);
    let load = crate::analysis::self_weight_derivative_work(system, &psi, gravity_m_s2);
    adjoint_gradient(system, &response.chain_displacements, &psi_chain)
        .into_iter()
        .zip(load)
        .map(|(k, f)| k + f)
        .collect()
}

/// The smallest relative distance of elastic eigenvalue `k` to its computed neighbours,
/// min |λ_k − λ_j| / λ_k. Below ~1e-6 a simple-eigenvalue gradient is unreliable.
pub fn relative_gap(modes: &Modes, k: usize) -> f64 {
    let l = modes.elastic_eigenvalues();
    let mut gap = f64::INFINITY;
    if k > 0 {
        gap = gap.min((l[k] - l[k - 1]).abs());
    }
    if k + 1 < l.len() {
        gap = gap.min((l[k + 1] - l[k]).abs());
    }
    gap / l[k]
}

/// Worst normwise relative error ‖g − g_fd‖ / ‖g‖ of an analytic gradient against central
/// differences with relative step `step`.
pub fn check_gradient(
    f: impl FnMut(&[f64]) -> Result<f64>,
    x: &[f64],
    analytic: &[f64],
    step: f64,
) -> Result<GradientCheck> {
    check_gradient_with(f, x, analytic, step, false)
}

/// As [`check_gradient`], with the central differences at h and h/2 extrapolated
/// (Richardson, (4 D(h/2) − D(h))/3) to cancel their h² error: for responses whose rounding
/// needs a large step, such as those of a simulation.
pub fn check_gradient_extrapolated(
    f: impl FnMut(&[f64]) -> Result<f64>,
    x: &[f64],
    analytic: &[f64],
    step: f64,
) -> Result<GradientCheck> {
    check_gradient_with(f, x, analytic, step, true)
}

fn check_gradient_with(
    mut f: impl FnMut(&[f64]) -> Result<f64>,
    x: &[f64],
    analytic: &[f64],
    step: f64,
    extrapolate: bool,
) -> Result<GradientCheck> {
    if !(step.is_finite() && step > 0.0) {
        return Err(Error::invalid(
            "step",
            format!("a finite-difference step must be a positive number, got {step}"),
        ));
    }
    let mut fd = vec![0.0; x.len()];
    let mut xp = x.to_vec();
    for i in 0..x.len() {
        let h = step * x[i].abs().max(1e-12);
        let mut central = |h: f64| -> Result<f64> {
            xp[i] = x[i] + h;
            let fp = f(&xp)?;
            xp[i] = x[i] - h;
            let fm = f(&xp)?;
            xp[i] = x[i];
            Ok((fp - fm) / (2.0 * h))
        };
        fd[i] = if extrapolate {
            let (d1, d2) = (central(h)?, central(0.5 * h)?);
            (4.0 * d2 - d1) / 3.0
        } else {
            central(h)?
        };
    }
    let norm = |v: &[f64]| v.iter().map(|a| a * a).sum::<f64>().sqrt();
    let diff: Vec<f64> = analytic.iter().zip(&fd).map(|(a, b)| a - b).collect();
    // NaN must survive the maximum (f64::max would drop it and report a perfect check).
    let worst_component =
        analytic
            .iter()
            .zip(&fd)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, |m: f64, v| {
                if m.is_nan() || v.is_nan() {
                    f64::NAN
                } else {
                    m.max(v)
                }
            });
    Ok(GradientCheck {
        relative_error: norm(&diff) / norm(analytic).max(1e-300),
        worst_component_error: worst_component / norm(analytic).max(1e-300),
        finite_difference: fd,
    })
}

/// Outcome of [`check_gradient`].
#[derive(Clone, Debug)]
pub struct GradientCheck {
    /// ‖g − g_fd‖₂ / ‖g‖₂.
    pub relative_error: f64,
    /// max_i |g_i − g_fd,i| / ‖g‖₂.
    pub worst_component_error: f64,
    pub finite_difference: Vec<f64>,
}
