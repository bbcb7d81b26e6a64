//! The largest normal stress in a spatial arm's flexible links under a static load,
//! KS-smoothed as in planar arms (see [`super::stress`]), and its gradient.
//!
//! A spatial frame element carries at each end an axial force N and bending moments M_y,
//! M_z (torsion and shear are left out of the normal stress). At a section point (y, z),
//!
//! ```text
//!   σ = N/A + M_y z/I_y − M_z y/I_z,
//! ```
//!
//! taken at the four corners (±c_y, ±c_z) of the section's outermost fibres: the extreme
//! points of rectangles and I or box sections; for a round section a bound, above the
//! true largest stress by up to √2 when both moments are equal. The end forces are
//! f = K_e u_e − f_q in the element's axes, u_e its deformation in chain coordinates (the
//! end node relative to the rigid extension of its root: (0, …, 0, δt, δr)) and f_q =
//! M_e a the consistent load of its self-weight; N(0) = −f₁, M_y(0) = −f₅, M_z(0) = −f₆,
//! N(h) = f₇, M_y(h) = f₁₁, M_z(h) = f₁₂. Sections are similar (A = s A₀, I = s² I₀,
//! c = √s c₀), so c/I = c₀/(I₀ s^{3/2}). The gradient is the planar arm's: the explicit
//! term through A, c/I, ∂K_e and ∂f_q, and the adjoint of the static solve in chain
//! coordinates, K_c ψ = ∂σ_KS/∂c.

use super::frame3d::{self, Matrix12};
use super::spatial::{SpatialArm, SpatialSystem};
use super::stress::{aggregate, Aggregate, ArmStress, Fibre};
use super::{StaticLoad, StaticResponse};
use crate::error::{Error, Result};
use nalgebra::{SVector, Vector3};

type Vector12 = SVector<f64, 12>;

impl SpatialSystem {
    /// σ_KS (KS parameter `rho`, scale `reference_pa`), the exact largest corner stress
    /// and, with `gradient`, ∂σ_KS/∂s over the flexible links' section scales from one
    /// more solve, for the static solution `r` of `load`. Every flexible link's section
    /// needs its fibre distances.
    pub fn stress(
        &self,
        arm: &SpatialArm,
        load: &StaticLoad,
        r: &StaticResponse,
        rho: f64,
        reference_pa: f64,
        gradient: bool,
    ) -> Result<ArmStress> {
        let gravity = load
            .has_gravity()
            .then(|| Vector3::from_column_slice(&load.gravity_m_s2));
        let mut fibres: Vec<Fibre<6>> = Vec::new();
        // Per design element: its index among all elements, its deformation u_e,
        // ∂K_e/∂s, ∂M_e/∂s.
        let mut forms: Vec<(usize, Vector12, Matrix12, Matrix12)> = Vec::new();
        let (mut k, mut design) = (0, 0);
        for (i, link) in arm.links.iter().enumerate() {
            if link.is_rigid() {
                k += link.n_elements();
                continue;
            }
            let [cy, cz] = link.section.fibre_m.ok_or_else(|| {
                Error::invalid(
                    format!("spatial_arm.links[{i}].section.fibre_y_m"),
                    "a stress needs the section's outermost fibres (fibre_y_m, fibre_z_m)",
                )
            })?;
            let element = link.bending_element();
            for e in 0..link.n_elements() {
                let data = link.element_data(e);
                let place = &self.places[k];
                let (ke, me) = (&self.element_stiffness[k], &self.element_mass[k]);
                let (dk, dm) = if gradient {
                    frame3d::derivatives(element.as_ref(), &data)
                } else {
                    (Matrix12::zeros(), Matrix12::zeros())
                };
                let end = place.end_node_dofs();
                let u = chain_deformation(&r.chain_displacements, end);
                let a = gravity
                    .as_ref()
                    .map_or_else(Vector12::zeros, |g| place.local_acceleration(g));
                let f = ke * u - me * a;
                let df = dk * u - dm * a;
                let s = data.scale;
                let reference = &link.section;
                let area = s * reference.area_m2;
                // c/I about each axis and its s-derivative (−3/2 of it over s).
                let bending = |c: f64, inertia: f64| c / (inertia * s.powf(1.5));
                let (by, bz) = (bending(cz, reference.iy_m4), bending(cy, reference.iz_m4));
                // (rows of N, M_y, M_z; sign): −f at the root end, f at the far end.
                for (rows, sign) in [([0usize, 4, 5], -1.0), ([6, 10, 11], 1.0)] {
                    let [n, my, mz] = rows.map(|row| sign * f[row]);
                    let [dn, dmy, dmz] = rows.map(|row| sign * df[row]);
                    for (fy, fz) in [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)] {
                        // σ = N/A + fz M_y c_z/I_y + fy M_z c_y/I_z over the corners.
                        fibres.push(Fibre {
                            stress: n / area + fz * my * by + fy * mz * bz,
                            d_chain: std::array::from_fn(|j| {
                                let col = 6 + j;
                                sign * (ke[(rows[0], col)] / area
                                    + fz * ke[(rows[1], col)] * by
                                    + fy * ke[(rows[2], col)] * bz)
                            }),
                            design,
                            chain: end,
                            explicit: dn / area - n / (area * s)
                                + fz * (dmy * by - 1.5 * my * by / s)
                                + fy * (dmz * bz - 1.5 * mz * bz / s),
                        });
                    }
                }
                if gradient {
                    forms.push((k, u, dk, dm));
                }
                k += 1;
                design += 1;
            }
        }
        let Aggregate {
            ks_pa,
            maximum_pa,
            explicit: mut g,
            adjoint_load: mut psi,
        } = aggregate(&fibres, rho, reference_pa, self.n_dofs(), gradient);
        if gradient {
            self.pencil.chain.solve_in_place(&mut psi);
            let nodal = self.pencil.chain.to_nodal(&psi);
            for (gk, (k, u, dk, dm)) in g.iter_mut().zip(&forms) {
                let place = &self.places[*k];
                let psi_e = chain_deformation(&psi, place.end_node_dofs());
                *gk -= (psi_e.transpose() * dk * u)[(0, 0)];
                if let Some(a) = &gravity {
                    let w = place.local(&nodal);
                    *gk += (w.transpose() * dm * place.local_acceleration(a))[(0, 0)];
                }
            }
        }
        Ok(ArmStress {
            ks_pa,
            maximum_pa,
            gradient: g,
        })
    }
}

/// An element's local deformation (0, …, 0, δt, δr) from chain coordinates.
fn chain_deformation(c: &[f64], end: [usize; 6]) -> Vector12 {
    let mut u = Vector12::zeros();
    for (j, d) in end.iter().enumerate() {
        u[6 + j] = c[*d];
    }
    u
}
