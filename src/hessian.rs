//! Second-order design sensitivities: Hessians of a simple eigenvalue and of the
//! compliance with respect to the elements' design variables, for the SQP's exact
//! curvature model (`hessian = "exact"`).
//!
//! Every element matrix depends on its own variable only, so ∂²K/∂x_i∂x_j = 0 for i ≠ j.
//!
//! * Simple eigenvalue λ with M-normalised mode φ, λ_j = ∂λ/∂x_j, m_j = φᵀ M_j φ and
//!   r_j = −(K_j − λ M_j − λ_j M) φ:
//!
//!   ```text
//!   ∂²λ/∂x_i∂x_j = δ_ij φᵀ(K_ii − λ M_ii)φ − λ_i m_j − λ_j m_i − 2 r_iᵀ ψ_j,
//!   ```
//!
//!   where ψ_j, M-orthogonal to φ, solves (K − λM) ψ_j = r_j: the eigenvector derivative
//!   is ψ_j − ½ m_j φ. The singular K − λM is bordered by Mφ, which makes the system
//!   regular for a simple λ (Nelson's normalisation by a bordered solve).
//! * Compliance c = fᵀu of K u = f with design-independent f, u_j = K⁻¹ K_j u:
//!
//!   ```text
//!   ∂²c/∂x_i∂x_j = 2 (K_i u)ᵀ K⁻¹ (K_j u) − δ_ij uᵀ K_ii u.
//!   ```
//!
//! The element second derivatives K_ii, M_ii are central differences of the element's
//! analytic first derivatives (relative step 1e-4: truncation of order 1e-8 relative, far
//! below what a curvature model needs). The compliance's solves are block solves (chain
//! coordinates); the eigenvalue's bordered system is a sparse LU (nodal coordinates) whose
//! symbolic analysis each system keeps ([`crate::fem::bordered`]).

use crate::analysis::{Modes, StaticResponse};
use crate::error::{Error, Result};
use crate::fem::{DesignVariable, DofMap, ElementProperties, System};
use crate::sensitivity::eigenvalue_gradient;
use nalgebra::{DMatrix, DVector, Matrix4, Vector4};

/// Relative step of the element-level differences of ∂K_e/∂x_e and ∂M_e/∂x_e.
const ELEMENT_STEP: f64 = 1e-4;

/// Why a system has no Hessian here, or `None` when it has one.
fn unsupported(system: &System) -> Option<&'static str> {
    if system.derivative_variable() != DesignVariable::Primary {
        Some("Hessians are taken with respect to the primary design variable only")
    } else if system.held_tip_directions() > 0 {
        Some("Hessians of a link whose tip is held (pinned or clamped) are not available")
    } else {
        None
    }
}

/// Whether the Hessians here cover `system` (the primary design variable, no held tip).
pub fn available_for(system: &System) -> bool {
    unsupported(system).is_none()
}

fn refuse(reason: &'static str) -> Error {
    Error::invalid("hessian", reason)
}

/// ∂²K_e/∂x_e² and ∂²M_e/∂x_e² by central differences of the analytic derivatives.
fn element_second_derivatives(system: &System, e: usize) -> (Matrix4<f64>, Matrix4<f64>) {
    let (plus, minus, h) = element_neighbours(system, e);
    let element = system.element();
    (
        (element.stiffness_derivative(&plus) - element.stiffness_derivative(&minus)) / (2.0 * h),
        (element.mass_derivative(&plus) - element.mass_derivative(&minus)) / (2.0 * h),
    )
}

/// The stiffness half of [`element_second_derivatives`] (a compliance has no mass term).
fn element_stiffness_second_derivative(system: &System, e: usize) -> Matrix4<f64> {
    let (plus, minus, h) = element_neighbours(system, e);
    let element = system.element();
    (element.stiffness_derivative(&plus) - element.stiffness_derivative(&minus)) / (2.0 * h)
}

/// Element e's properties a central-difference step h above and below its size, and h.
fn element_neighbours(system: &System, e: usize) -> (ElementProperties, ElementProperties, f64) {
    let link = system.link();
    let x = link.design[e];
    let h = ELEMENT_STEP * x.abs().max(1e-12);
    (
        link.element_properties_at(e, x + h),
        link.element_properties_at(e, x - h),
        h,
    )
}

/// out += Sᵀ local for the element map S (u_local = S q).
fn scatter(map: &DofMap, local: &Vector4<f64>, out: &mut [f64]) {
    for (&d, c) in map.dofs.iter().zip(&map.columns) {
        out[d] += c.dot(local);
    }
}

/// ∂²λ/∂x∂x (one row and column per element) of elastic mode `k` (0 = the first non-zero
/// frequency) of `modes`, a simple eigenvalue.
pub fn eigenvalue_hessian(system: &System, modes: &Modes, k: usize) -> Result<DMatrix<f64>> {
    Ok(eigenvalue_hessian_and_gradient(system, modes, k)?.0)
}

/// ∂²λ/∂x∂x and the ∂λ/∂x it is built on.
fn eigenvalue_hessian_and_gradient(
    system: &System,
    modes: &Modes,
    k: usize,
) -> Result<(DMatrix<f64>, Vec<f64>)> {
    if let Some(reason) = unsupported(system) {
        return Err(refuse(reason));
    }
    let i = modes.rigid_body_modes + k;
    if i >= modes.eigenvalues.len() {
        return Err(Error::invalid(
            "mode",
            format!("mode {} was not computed", k + 1),
        ));
    }
    let n = system.n_dofs();
    let lambda = modes.eigenvalues[i];
    let phi = &modes.shapes[i];
    let grad = eigenvalue_gradient(system, lambda, &modes.chain_shapes[i], phi);
    let element = system.element();
    let props = system.element_properties();
    let ne = props.len();
    let mut m_phi = vec![0.0; n];
    system.mass_mul(phi, &mut m_phi);
    let mut m_grad = vec![0.0; ne];
    let mut diagonal = vec![0.0; ne];
    let mut r = DMatrix::<f64>::zeros(n + 1, ne);
    for (e, p) in props.iter().enumerate() {
        let u = system.stiffness_maps()[e].gather(phi);
        let ubar = system.mass_maps()[e].gather(phi);
        let kd = element.stiffness_derivative(p);
        let md = element.mass_derivative(p);
        let (k2, m2) = element_second_derivatives(system, e);
        m_grad[e] = ubar.dot(&(md * ubar));
        diagonal[e] = u.dot(&(k2 * u)) - lambda * ubar.dot(&(m2 * ubar));
        let mut col = vec![0.0; n];
        scatter(&system.stiffness_maps()[e], &(-(kd * u)), &mut col);
        scatter(&system.mass_maps()[e], &(lambda * (md * ubar)), &mut col);
        for (row, (c, mp)) in col.iter().zip(&m_phi).enumerate() {
            r[(row, e)] = c + grad[e] * mp;
        }
    }
    // [[K − λM, Mφ], [φᵀM, 0]] [ψ; μ] = [r; 0], by a sparse LU with partial pivoting:
    // K − λM is banded and the border one row and column, so the factorisation costs
    // O(n) where a dense LU cost O(n³) (the bandwidth objective at 200 elements: up to
    // three such systems of 401 unknowns per iteration, one per row of its bound form
    // with a multiplier).
    let mut psi = r.clone();
    system.bordered_solve_in_place(lambda, &m_phi, psi.as_mut_slice(), ne)?;
    let coupling = r.rows(0, n).transpose() * psi.rows(0, n);
    let mut h = DMatrix::<f64>::zeros(ne, ne);
    for a in 0..ne {
        for b in 0..ne {
            h[(a, b)] =
                -grad[a] * m_grad[b] - grad[b] * m_grad[a] - (coupling[(a, b)] + coupling[(b, a)]);
        }
        h[(a, a)] += diagonal[a];
    }
    Ok((h, grad))
}

/// ∂²f/∂x∂x of the frequency f = √λ/2π of elastic mode `k`:
/// ∂²f = ∂²λ/(4π√λ) − ∂λ ∂λᵀ/(8π λ^{3/2}).
pub fn frequency_hessian(system: &System, modes: &Modes, k: usize) -> Result<DMatrix<f64>> {
    let (h, g) = eigenvalue_hessian_and_gradient(system, modes, k)?;
    let lambda = modes.eigenvalues[modes.rigid_body_modes + k];
    let g = DVector::from_vec(g);
    let pi = std::f64::consts::PI;
    Ok(h / (4.0 * pi * lambda.sqrt()) - (&g * g.transpose()) / (8.0 * pi * lambda.powf(1.5)))
}

/// ∂²c/∂x∂x of the compliance c = fᵀu under design-independent loads (`response` must be
/// the static response of `system` to them).
pub fn compliance_hessian(system: &System, response: &StaticResponse) -> Result<DMatrix<f64>> {
    if let Some(reason) = unsupported(system) {
        return Err(refuse(reason));
    }
    if !system.rigid_modes().is_empty() {
        return Err(Error::Singular {
            reason: "a compliance Hessian on a free hub: the model has a rigid-body mode"
                .to_string(),
        });
    }
    let n = system.n_dofs();
    let u = &response.displacements;
    let element = system.element();
    let props = system.element_properties();
    let ne = props.len();
    // W's column e is K_e u (nodal), built as the rows of Wᵀ.
    let mut wt = DMatrix::<f64>::zeros(ne, n);
    let mut diagonal = vec![0.0; ne];
    let mut column = vec![0.0; n];
    for (e, p) in props.iter().enumerate() {
        let map = &system.stiffness_maps()[e];
        let ue = map.gather(u);
        let k2 = element_stiffness_second_derivative(system, e);
        diagonal[e] = ue.dot(&(k2 * ue));
        column.iter_mut().for_each(|v| *v = 0.0);
        scatter(map, &(element.stiffness_derivative(p) * ue), &mut column);
        for (i, v) in column.iter().enumerate() {
            wt[(e, i)] = *v;
        }
    }
    // (K_i u)ᵀ K⁻¹ (K_j u) = y_iᵀ K_c⁻¹ y_j with y = Tᵀ W in chain coordinates, where K_c
    // is block diagonal: one transformation of all columns (Wᵀ column-major is W row by
    // row), then a block solve per column.
    let mut chain_rows = vec![0.0; n * ne];
    system.nodal_to_chain_forces_rows(wt.as_slice(), &mut chain_rows, ne);
    let y = DMatrix::from_row_slice(n, ne, &chain_rows);
    let mut z = y.clone();
    for mut column in z.column_iter_mut() {
        system.chain_stiffness_solve_in_place(column.as_mut_slice());
    }
    let mut h = (y.transpose() * z) * 2.0;
    h = (&h + h.transpose()) * 0.5;
    for (e, d) in diagonal.iter().enumerate() {
        h[(e, e)] -= d;
    }
    Ok(h)
}
