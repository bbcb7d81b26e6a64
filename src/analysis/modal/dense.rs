//! The dense eigensolver for requests that cover (nearly) the whole spectrum of a model.
//!
//! The elastic problem in chain coordinates, with the rigid-body modes R (M-orthonormal)
//! removed by the projector P = I − R Rᵀ M, is
//!
//! ```text
//!     K_f y = λ M̃_f y,      M̃ = Pᵀ M P,
//! ```
//!
//! over the free (non-rigid) chain coordinates, and each elastic mode is x = P y. It is
//! solved in its inverse form M̃_f y = μ K_f y, μ = 1/λ: with the Cholesky factor of the
//! flexibility K_f⁻¹ = G Gᵀ (block diagonal in chain coordinates, so G is exact to
//! rounding), y = G z turns it into the symmetric standard problem
//!
//! ```text
//!     (Gᵀ M̃_f G) z = μ z,
//! ```
//!
//! whose largest μ (the lowest modes) a dense symmetric eigensolver delivers to a relative
//! accuracy of ε. The eigenvalues are then taken as Rayleigh quotients of element
//! energies, like those of the subspace iteration.

use super::ChainPencil;
use super::{remove_rigid, Found};
use crate::error::{Error, Result};
use crate::linalg::{axpy, dot};
use nalgebra::DMatrix;

/// Chain vectors of the `count` lowest elastic modes, and of the lowest
/// `min(2·count, all)` as a warm start for a later subspace iteration.
pub(super) fn lowest_modes<P: ChainPencil + ?Sized>(
    system: &P,
    count: usize,
    rigid: &[Vec<f64>],
    m_rigid: &[Vec<f64>],
) -> Result<Found> {
    let n = system.n_dofs();
    let rigid_dofs = system.rigid_chain_dofs();
    let free: Vec<usize> = (0..n).filter(|i| !rigid_dofs.contains(i)).collect();
    let nf = free.len();
    let failure = |reason: String| Error::Numerical {
        routine: "dense eigensolver",
        reason,
    };

    // Flexibility K_f⁻¹ and projected mass M̃_f, column by column.
    let mut flexibility = DMatrix::<f64>::zeros(nf, nf);
    let mut mass = DMatrix::<f64>::zeros(nf, nf);
    let mut v = vec![0.0; n];
    let mut w = vec![0.0; n];
    for (j, &dof) in free.iter().enumerate() {
        v.iter_mut().for_each(|a| *a = 0.0);
        v[dof] = 1.0;
        system.chain_stiffness_solve_in_place(&mut v);
        for (i, &row) in free.iter().enumerate() {
            flexibility[(i, j)] = v[row];
        }
        v.iter_mut().for_each(|a| *a = 0.0);
        v[dof] = 1.0;
        remove_rigid(&mut v, rigid, m_rigid);
        system.chain_mass_mul(&v, &mut w);
        for (r, mr) in rigid.iter().zip(m_rigid) {
            axpy(-dot(r, &w), mr, &mut w);
        }
        for (i, &row) in free.iter().enumerate() {
            mass[(i, j)] = w[row];
        }
    }
    let flexibility = (&flexibility + flexibility.transpose()) * 0.5;
    let mass = (&mass + mass.transpose()) * 0.5;
    let held = system.held_directions();
    let g = if held == 0 {
        nalgebra::Cholesky::new(flexibility)
            .ok_or_else(|| failure("the flexibility matrix is not positive definite".into()))?
            .l()
    } else {
        // Held tip directions make the flexibility singular, of rank nf − held exactly:
        // G = V Λ^½ over its nf − held largest eigenpairs.
        let eig = nalgebra::SymmetricEigen::new(flexibility);
        let mut order: Vec<usize> = (0..nf).collect();
        order.sort_by(|&i, &j| eig.eigenvalues[j].total_cmp(&eig.eigenvalues[i]));
        let kept = nf - held;
        let mut g = DMatrix::<f64>::zeros(nf, kept);
        for (k, &i) in order.iter().take(kept).enumerate() {
            let l = eig.eigenvalues[i];
            if !(l.is_finite() && l > 0.0) {
                return Err(failure(format!(
                    "the supported flexibility has a non-positive eigenvalue {l}"
                )));
            }
            g.set_column(k, &(eig.eigenvectors.column(i) * l.sqrt()));
        }
        g
    };
    let nf = g.ncols();
    let a = g.transpose() * &mass * &g;
    let a = (&a + a.transpose()) * 0.5;
    let eig = nalgebra::SymmetricEigen::new(a);
    if eig.eigenvalues.iter().any(|m| !m.is_finite()) {
        return Err(failure("non-finite eigenvalue".into()));
    }
    let mut order: Vec<usize> = (0..nf).collect();
    // Largest μ = 1/λ first: the lowest modes.
    order.sort_by(|&i, &j| eig.eigenvalues[j].total_cmp(&eig.eigenvalues[i]));
    let vector = |k: usize| -> Vec<f64> {
        let y = &g * eig.eigenvectors.column(order[k]);
        let mut x = vec![0.0; n];
        for (i, &row) in free.iter().enumerate() {
            x[row] = y[i];
        }
        remove_rigid(&mut x, rigid, m_rigid);
        x
    };
    let width = (2 * count).min(nf);
    let subspace: Vec<Vec<f64>> = (0..width).map(vector).collect();
    Ok(Found {
        vectors: subspace[..count].to_vec(),
        iterations: 1,
        subspace,
    })
}
