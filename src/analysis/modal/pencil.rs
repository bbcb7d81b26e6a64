//! The pencil (K, M) as the modal solver sees it: a model in chain coordinates, where
//! solves with K are small independent block solves and M is applied as Tᵀ M T. A link
//! ([`crate::fem::System`]) and an arm (its own chain, in `crate::arm`) both provide it,
//! so one solver (subspace iteration, Lanczos, the dense inverse form) serves both.

use crate::fem::System;

/// A model's stiffness and mass in chain coordinates.
///
/// Chain vectors have one entry per nodal DOF ([`ChainPencil::n_dofs`]); the nodal motion
/// of a chain vector c is q = T c ([`ChainPencil::chain_to_nodal`]).
pub trait ChainPencil {
    /// Chain coordinates (as many as nodal DOFs).
    fn n_dofs(&self) -> usize;

    /// The chain coordinates of rigid-body modes (a free hub's, a free joint's): K_c is
    /// zero along each, and [`ChainPencil::chain_stiffness_solve_in_place`] sets them to
    /// zero.
    fn rigid_chain_dofs(&self) -> &[usize];

    /// Directions held rigidly (pinned or clamped tips, rigid bodies' coordinates), which
    /// leave the elastic spectrum.
    fn held_directions(&self) -> usize;

    /// Project a chain vector onto the motions the held directions allow.
    fn project_onto_supports(&self, c: &mut [f64]);

    /// c ← K_c⁺ c, rigid-body coordinates zero, the held directions satisfied.
    fn chain_stiffness_solve_in_place(&self, c: &mut [f64]);

    /// y = K_c c.
    fn chain_stiffness_mul(&self, c: &[f64], y: &mut [f64]);

    /// y = M_c c = Tᵀ M T c, with caller-owned scratch of 2·n_dofs values.
    fn chain_mass_mul_with(&self, c: &[f64], y: &mut [f64], scratch: &mut [f64]);

    /// y = M_c c.
    fn chain_mass_mul(&self, c: &[f64], y: &mut [f64]) {
        let mut scratch = vec![0.0; 2 * self.n_dofs()];
        self.chain_mass_mul_with(c, y, &mut scratch);
    }

    /// Y = M_c X for `width` chain vectors stored row by row (entry (i, j) at
    /// i·width + j); `scratch` holds 2·n_dofs·width values.
    fn chain_mass_mul_rows(&self, x: &[f64], y: &mut [f64], width: usize, scratch: &mut [f64]);

    /// cᵀ K_c c as a sum of non-negative terms (element strain energies, springs), which
    /// keeps its relative accuracy however ill-conditioned K is.
    fn chain_stiffness_energy2(&self, c: &[f64]) -> f64;

    /// cᵀ M_c c.
    fn chain_mass_energy2(&self, c: &[f64]) -> f64;

    /// q = T c.
    fn chain_to_nodal(&self, c: &[f64], q: &mut [f64]);
}

impl ChainPencil for System {
    fn n_dofs(&self) -> usize {
        System::n_dofs(self)
    }
    fn rigid_chain_dofs(&self) -> &[usize] {
        System::rigid_chain_dofs(self)
    }
    fn held_directions(&self) -> usize {
        self.held_tip_directions()
    }
    fn project_onto_supports(&self, c: &mut [f64]) {
        System::project_onto_supports(self, c)
    }
    fn chain_stiffness_solve_in_place(&self, c: &mut [f64]) {
        System::chain_stiffness_solve_in_place(self, c)
    }
    fn chain_stiffness_mul(&self, c: &[f64], y: &mut [f64]) {
        System::chain_stiffness_mul(self, c, y)
    }
    fn chain_mass_mul_with(&self, c: &[f64], y: &mut [f64], scratch: &mut [f64]) {
        System::chain_mass_mul_with(self, c, y, scratch)
    }
    fn chain_mass_mul(&self, c: &[f64], y: &mut [f64]) {
        System::chain_mass_mul(self, c, y)
    }
    fn chain_mass_mul_rows(&self, x: &[f64], y: &mut [f64], width: usize, scratch: &mut [f64]) {
        System::chain_mass_mul_rows(self, x, y, width, scratch)
    }
    fn chain_stiffness_energy2(&self, c: &[f64]) -> f64 {
        System::chain_stiffness_energy2(self, c)
    }
    fn chain_mass_energy2(&self, c: &[f64]) -> f64 {
        System::chain_mass_energy2(self, c)
    }
    fn chain_to_nodal(&self, c: &[f64], q: &mut [f64]) {
        System::chain_to_nodal(self, c, q)
    }
}
