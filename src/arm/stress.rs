//! The largest stress in a planar arm's links under a static load, smoothed over the
//! element ends by a Kreisselmeier–Steinhauser (KS) function, and its gradient.
//!
//! A frame element carries an axial force N and a bending moment M; at each end the
//! outer fibres carry σ = N/A ± M c/I (c the half depth: every depth variable of linkopt
//! is one). The end forces are f = K_e u_e − f_q in the element's axes, u_e its
//! deformation in chain coordinates (the end node relative to the rigid extension of the
//! root: (0, 0, 0, δu, δw, δθ), free of the root's rigid motion) and f_q = M_e a the
//! consistent load of its self-weight; N(0) = −f₁, M(0) = −f₃, N(h) = f₄, M(h) = f₆, exact
//! at the nodes under uniform element loads for Euler-Bernoulli and Timoshenko elements.
//! With s_j = σ_j/σ_ref over both fibres of both ends of every element,
//!
//! ```text
//!   σ_KS = (σ_ref/ρ) ln Σ_j (e^{ρ s_j} + e^{−ρ s_j}),   max |σ_j| ≤ σ_KS ≤ max |σ_j| + σ_ref ln(4n)/ρ,
//! ```
//!
//! σ_ref fixed for a problem. The gradient adds the explicit term (through A, c/I, ∂K_e
//! and ∂f_q) and the adjoint of the static solve in chain coordinates, K_c ψ = ∂σ_KS/∂c:
//! ψ_eᵀ(∂f_{q,e} − ∂K_e u_e) per element, the load term with the nodal ψ = T ψ_c.

use super::{frame_derivatives, Arm, ArmSystem, StaticLoad, StaticResponse};
use crate::error::Result;
use nalgebra::{Matrix6, Vector6};

/// The stress of one static solution.
#[derive(Clone, Debug, PartialEq)]
pub struct ArmStress {
    /// σ_KS, Pa.
    pub ks_pa: f64,
    /// max_j |σ_j|, Pa.
    pub maximum_pa: f64,
    /// ∂σ_KS/∂x over the flexible links' element design values (where asked for).
    pub gradient: Vec<f64>,
}

/// One fibre at one element end: σ, ∂σ/∂c of the element's end node's D chain
/// coordinates (3 in a planar arm, 6 in a spatial one), the element's index among the
/// design elements, those chain coordinates and the explicit ∂σ/∂x.
pub(super) struct Fibre<const D: usize> {
    pub stress: f64,
    pub d_chain: [f64; D],
    pub design: usize,
    pub chain: [usize; D],
    pub explicit: f64,
}

/// The aggregate of a set of fibres: σ_KS, the exact maximum and, where asked for, the
/// explicit part of ∂σ_KS/∂x over the design elements and the adjoint load ∂σ_KS/∂c on
/// the `n` chain coordinates (before the solve K_c ψ = ∂σ_KS/∂c).
pub(super) struct Aggregate {
    pub ks_pa: f64,
    pub maximum_pa: f64,
    pub explicit: Vec<f64>,
    pub adjoint_load: Vec<f64>,
}

pub(super) fn aggregate<const D: usize>(
    fibres: &[Fibre<D>],
    rho: f64,
    reference_pa: f64,
    n: usize,
    gradient: bool,
) -> Aggregate {
    let s: Vec<f64> = fibres.iter().map(|f| f.stress / reference_pa).collect();
    let (value, weights) = crate::analysis::stress::ks(&s, rho);
    let maximum_pa = fibres.iter().fold(0.0_f64, |m, f| m.max(f.stress.abs()));
    let (mut explicit, mut adjoint_load) = (Vec::new(), Vec::new());
    if gradient {
        explicit = vec![0.0; fibres.last().map_or(0, |f| f.design + 1)];
        adjoint_load = vec![0.0; n];
        for (f, w) in fibres.iter().zip(&weights) {
            // ∂σ_KS/∂σ_j = w_j (the σ_ref of s_j cancels the one in front).
            explicit[f.design] += w * f.explicit;
            for (d, v) in f.chain.iter().zip(f.d_chain) {
                adjoint_load[*d] += w * v;
            }
        }
    }
    Aggregate {
        ks_pa: reference_pa * value,
        maximum_pa,
        explicit,
        adjoint_load,
    }
}

impl ArmSystem {
    /// σ_KS (KS parameter `rho`, scale `reference_pa`), the exact maximum and, with
    /// `gradient`, ∂σ_KS/∂x from one more solve, for the static solution `r` of `load`.
    pub fn stress(
        &self,
        arm: &Arm,
        load: &StaticLoad,
        r: &StaticResponse,
        rho: f64,
        reference_pa: f64,
        gradient: bool,
    ) -> Result<ArmStress> {
        let (fibres, derivatives) = self.fibres(arm, load, r, gradient)?;
        let Aggregate {
            ks_pa,
            maximum_pa,
            explicit: mut g,
            adjoint_load: mut psi,
        } = aggregate(&fibres, rho, reference_pa, self.n_dofs(), gradient);
        if !gradient {
            return Ok(ArmStress {
                ks_pa,
                maximum_pa,
                gradient: Vec::new(),
            });
        }
        self.pencil.chain.solve_in_place(&mut psi);
        let nodal = self.pencil.chain.to_nodal(&psi);
        let gravity = load.has_gravity().then_some(load.gravity_m_s2.as_slice());
        for (gk, (k, dk, dm)) in g.iter_mut().zip(&derivatives) {
            let end = self.element_ends[*k].expect("a design element has an end node");
            let (psi_e, u) = (
                chain_deformation(&psi, end),
                chain_deformation(&r.chain_displacements, end),
            );
            *gk -= (psi_e.transpose() * dk * u)[(0, 0)];
            if let Some(a) = gravity {
                let w = self.maps[*k].gather(&nodal);
                *gk += (w.transpose() * dm * self.local_acceleration(*k, a))[(0, 0)];
            }
        }
        Ok(ArmStress {
            ks_pa,
            maximum_pa,
            gradient: g,
        })
    }

    /// Both fibres of both ends of every design element and, with `derivatives`, every
    /// design element's index among all elements with its ∂K_e/∂x_e, ∂M_e/∂x_e (for the
    /// adjoint term).
    fn fibres(
        &self,
        arm: &Arm,
        load: &StaticLoad,
        r: &StaticResponse,
        derivatives: bool,
    ) -> Result<(Vec<Fibre<3>>, Vec<ElementDerivatives>)> {
        let mut out = Vec::new();
        let mut forms = Vec::new();
        let (mut k, mut design) = (0, 0);
        for link in &arm.links {
            if link.is_rigid() {
                k += link.n_elements();
                continue;
            }
            let element = link.element()?;
            for e in 0..link.n_elements() {
                let p = link.element_properties(e);
                let (ke, me) = &self.element_matrices[k];
                let (dk, dm) = if derivatives {
                    frame_derivatives(element.as_ref(), &p)
                } else {
                    (Matrix6::zeros(), Matrix6::zeros())
                };
                let end = self.element_ends[k].expect("a flexible element has an end node");
                let u = chain_deformation(&r.chain_displacements, end);
                let a = if load.has_gravity() {
                    self.local_acceleration(k, &load.gravity_m_s2)
                } else {
                    Vector6::zeros()
                };
                let f = ke * u - me * a;
                let df = dk * u - dm * a;
                let (area, d_area) = (p.section.area_m2, p.section.d_area);
                let (inertia, d_inertia) = (p.section.inertia_m4, p.section.d_inertia);
                let half_depth = 0.5 * link.design[e];
                let bending = half_depth / inertia;
                let d_bending = 0.5 / inertia - half_depth * d_inertia / (inertia * inertia);
                // (axial row, moment row, sign): N and M at the root end are −f₁, −f₃,
                // at the far end f₄, f₆.
                for (axial, moment, sign) in [(0usize, 2usize, -1.0), (3, 5, 1.0)] {
                    let (n, m) = (sign * f[axial], sign * f[moment]);
                    let (dn, dm_) = (sign * df[axial], sign * df[moment]);
                    for fibre in [1.0, -1.0] {
                        out.push(Fibre {
                            stress: n / area + fibre * m * bending,
                            d_chain: std::array::from_fn(|i| {
                                sign * (ke[(axial, 3 + i)] / area
                                    + fibre * ke[(moment, 3 + i)] * bending)
                            }),
                            design,
                            chain: end,
                            explicit: dn / area - n * d_area / (area * area)
                                + fibre * (dm_ * bending + m * d_bending),
                        });
                    }
                }
                if derivatives {
                    forms.push((k, dk, dm));
                }
                k += 1;
                design += 1;
            }
        }
        Ok((out, forms))
    }
}

/// A design element's index among all the arm's elements with ∂K_e/∂x_e and ∂M_e/∂x_e.
type ElementDerivatives = (usize, Matrix6<f64>, Matrix6<f64>);

/// An element's local deformation (0, 0, 0, δu, δw, δθ) from chain coordinates.
fn chain_deformation(c: &[f64], end: [usize; 3]) -> Vector6<f64> {
    Vector6::new(0.0, 0.0, 0.0, c[end[0]], c[end[1]], c[end[2]])
}
