//! The largest bending stress along the link under its static load (a tip force and, with
//! gravity across the link, its own weight and the payload's), smoothed by a
//! Kreisselmeier–Steinhauser (KS) function over the element ends, and its gradient.
//!
//! At each end of element e the outer-fibre stress is σ = M c/I, with c = x_e/2 the half
//! depth (diameter, outer diameter or height: every depth variable of linkopt is one) and M
//! the end moment from the element's end forces K_e u_e − f_q in its chain coordinates (its
//! deformation (c_w, c_θ) relative to the rigid extension of its root, free of the
//! cancellation nodal values suffer); for the Euler-Bernoulli element under end loads this
//! is E I κ with κ₀ = (6c_w/h − 2c_θ)/h and κ₁ = (−6c_w/h + 4c_θ)/h. With s_j = σ_j/σ_ref,
//!
//! ```text
//!   σ_KS = (σ_ref/ρ) ln Σ_j (e^{ρ s_j} + e^{−ρ s_j}),   max |σ_j| ≤ σ_KS ≤ max |σ_j| + σ_ref ln(4n)/ρ,
//! ```
//!
//! where σ_ref = F L (x₀/2)/I₀ is the root stress of the reference link (fixed for a
//! problem, so that ρ is dimensionless). The gradient adds the explicit term (through
//! c/I, ∂K_e/∂x and the load's ∂q/∂x) and the adjoint of the static solve,
//! K_c ψ = ∂σ_KS/∂c, ψᵀ(∂f/∂x_e − (∂K/∂x_e)c).

use super::statics::StaticResponse;
use crate::error::Result;
use crate::fem::{Link, System};

/// The stress values of one static solution.
#[derive(Clone, Debug, PartialEq)]
pub struct BendingStress {
    /// σ_KS, Pa.
    pub value: f64,
    /// max_j |σ_j|, Pa.
    pub maximum: f64,
    /// The larger |σ| of each element's two ends, Pa: the exact per-element responses.
    pub element_maxima: Vec<f64>,
}

/// σ_ref = F L (x₀/2) / I₀ of `link` under a tip force `force_n`, with half the link's
/// weight at `gravity_m_s2` added to F (the root moment of its own weight is mgL/2): the
/// scale of the KS aggregate.
pub fn stress_scale(link: &Link, force_n: f64, gravity_m_s2: f64) -> f64 {
    let p = link.element_properties(0);
    let force = force_n + 0.5 * link.mass_kg() * gravity_m_s2;
    (force * link.length_m() * 0.5 * link.design[0] / p.section.inertia_m4).abs()
}

/// (σ_j at both ends of every element, ∂σ_j/∂(c_w, c_θ), element, explicit ∂σ_j/∂x) in
/// element order.
///
/// The end moments are the element's end forces, f = K_e u_e − f_q (f_q the consistent
/// load of its self weight q = ρAg): M(0) = −f₂, M(h) = f₄. This holds for every element
/// kind (the Timoshenko element's shear-flexible K_e included) and is exact at the nodes
/// under uniform element loads, where the curvature of the interpolation would miss the
/// load's q h²/12. σ = M c / I with c the half depth; its explicit design derivative comes
/// from ∂K_e/∂x, ∂A/∂x, ∂I/∂x and ∂c/∂x of the system's derivative variable.
///
/// The explicit derivative (the last entry) is computed only with `derivatives` (0
/// otherwise): the values alone need no ∂K_e/∂x.
fn end_stresses(
    system: &System,
    statics: &StaticResponse,
    gravity_m_s2: f64,
    derivatives: bool,
) -> Vec<(f64, [f64; 2], usize, f64)> {
    let c = &statics.chain_displacements;
    let element = system.element();
    let mut out = Vec::with_capacity(2 * system.link().n_elements());
    // ∂(half depth)/∂x: ½ for the depth itself, 0 for a width.
    let d_half_depth = match system.derivative_variable() {
        crate::fem::DesignVariable::Primary => 0.5,
        crate::fem::DesignVariable::Second => 0.0,
    };
    for (e, p) in system.element_properties().iter().enumerate() {
        let h = p.length_m;
        let half_depth = 0.5 * system.link().design[e];
        let (i, di) = (p.section.inertia_m4, p.section.d_inertia);
        let scale = half_depth / i;
        let d_scale = d_half_depth / i - half_depth * di / (i * i);
        let k = element.stiffness(p);
        let dk = if derivatives {
            element.stiffness_derivative(p)
        } else {
            nalgebra::Matrix4::zeros()
        };
        let u = system.element_chain_vector(e, c);
        // The load's fixed-end moment q h²/12 at both ends (with the signs of M).
        let q = p.density_kg_m3 * p.section.area_m2 * gravity_m_s2;
        let dq = p.density_kg_m3 * p.section.d_area * gravity_m_s2;
        for (row, sign) in [(1usize, -1.0), (3usize, 1.0)] {
            let moment = sign * (k.row(row) * u)[0] + q * h * h / 12.0;
            let d_moment = sign * (dk.row(row) * u)[0] + dq * h * h / 12.0;
            out.push((
                scale * moment,
                [scale * sign * k[(row, 2)], scale * sign * k[(row, 3)]],
                e,
                d_scale * moment + scale * d_moment,
            ));
        }
    }
    out
}

/// log Σ (e^{ρ s} + e^{−ρ s}) with the largest exponent factored out, and the weights
/// ∂/∂s_j of (1/ρ) times it.
pub(crate) fn ks(s: &[f64], rho: f64) -> (f64, Vec<f64>) {
    let top = s.iter().fold(0.0f64, |m, v| m.max(v.abs())) * rho;
    let terms: Vec<(f64, f64)> = s
        .iter()
        .map(|v| ((rho * v - top).exp(), (-rho * v - top).exp()))
        .collect();
    let sum: f64 = terms.iter().map(|(a, b)| a + b).sum();
    let value = (top + sum.ln()) / rho;
    let weights = terms.iter().map(|(a, b)| (a - b) / sum).collect();
    (value, weights)
}

/// σ_KS and the exact maximum under a static load whose self weight is at
/// `gravity_m_s2` (0 without).
pub fn bending_stress(
    system: &System,
    statics: &StaticResponse,
    rho: f64,
    sigma_ref: f64,
    gravity_m_s2: f64,
) -> Result<BendingStress> {
    let ends = end_stresses(system, statics, gravity_m_s2, false);
    let s: Vec<f64> = ends.iter().map(|e| e.0 / sigma_ref).collect();
    let (value, _) = ks(&s, rho);
    Ok(BendingStress {
        value: sigma_ref * value,
        maximum: ends.iter().fold(0.0f64, |m, e| m.max(e.0.abs())),
        element_maxima: ends
            .chunks(2)
            .map(|pair| pair[0].0.abs().max(pair[1].0.abs()))
            .collect(),
    })
}

/// ∂σ_e/∂x of the exact stress of element `e`: |σ| at the end where it is larger (the
/// root end of an element under a tip force; where both ends carry the same stress the
/// derivative is a one-sided one). One adjoint solve.
pub fn element_stress_gradient(
    system: &System,
    statics: &StaticResponse,
    element: usize,
    gravity_m_s2: f64,
) -> Result<Vec<f64>> {
    let ends = end_stresses(system, statics, gravity_m_s2, true);
    let (a, b) = (&ends[2 * element], &ends[2 * element + 1]);
    let end = if a.0.abs() >= b.0.abs() { a } else { b };
    let sign = if end.0 < 0.0 { -1.0 } else { 1.0 };
    let mut psi = vec![0.0; system.n_dofs()];
    let [w, t] = system.element_chain_dofs(element);
    psi[w] = sign * end.1[0];
    psi[t] = sign * end.1[1];
    system.chain_stiffness_solve_in_place(&mut psi);
    let mut g = implicit_gradient(system, statics, &psi, gravity_m_s2);
    g[element] += sign * end.3;
    Ok(g)
}

/// ∂σ_KS/∂x over the element design values, for a static load whose self weight is at
/// `gravity_m_s2` (0 without).
pub fn bending_stress_gradient(
    system: &System,
    statics: &StaticResponse,
    rho: f64,
    sigma_ref: f64,
    gravity_m_s2: f64,
) -> Result<Vec<f64>> {
    let ends = end_stresses(system, statics, gravity_m_s2, true);
    let s: Vec<f64> = ends.iter().map(|e| e.0 / sigma_ref).collect();
    let (_, w) = ks(&s, rho);
    let n = system.link().n_elements();
    let mut explicit = vec![0.0; n];
    let mut psi = vec![0.0; system.n_dofs()];
    for ((_, dc, e, dx), w) in ends.iter().zip(&w) {
        // ∂σ_KS/∂σ_j = w_j (the σ_ref of s_j cancels the one in front).
        explicit[*e] += w * dx;
        let [deflection, slope] = system.element_chain_dofs(*e);
        psi[deflection] += w * dc[0];
        psi[slope] += w * dc[1];
    }
    system.chain_stiffness_solve_in_place(&mut psi);
    let implicit = implicit_gradient(system, statics, &psi, gravity_m_s2);
    Ok(explicit.iter().zip(&implicit).map(|(a, b)| a + b).collect())
}

/// ψᵀ(∂f/∂x − ∂K/∂x u) for the chain adjoint ψ: the stiffness term and, with self
/// weight, the load's.
fn implicit_gradient(
    system: &System,
    statics: &StaticResponse,
    psi_chain: &[f64],
    gravity_m_s2: f64,
) -> Vec<f64> {
    let mut g =
        crate::sensitivity::adjoint_gradient(system, &statics.chain_displacements, psi_chain);
    if gravity_m_s2 != 0.0 {
        let mut psi = vec![0.0; psi_chain.len()];
        system.chain_to_nodal(psi_chain, &mut psi);
        let load = crate::analysis::self_weight_derivative_work(system, &psi, gravity_m_s2);
        g.iter_mut().zip(load).for_each(|(a, b)| *a += b);
    }
    g
}
