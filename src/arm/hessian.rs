//! Second derivatives of an arm's eigenvalues over its design variables, for the SQP's
//! exact curvature model.
//!
//! Every element matrix depends on its own variable only (∂²K/∂x_i∂x_j = 0 for i ≠ j).
//! For a simple eigenvalue λ with M-normalised mode φ, λ_j = ∂λ/∂x_j, m_j = φᵀ M_j φ and
//! r_j = −(K_j − λ M_j − λ_j M) φ (Nelson's method, as for a link in [`crate::hessian`]):
//!
//! ```text
//! ∂²λ/∂x_i∂x_j = δ_ij φᵀ(K_ii − λ M_ii)φ − λ_i m_j − λ_j m_i − 2 r_iᵀ ψ_j,
//! ```
//!
//! where ψ_j, M-orthogonal to φ, solves (K − λM) ψ_j = r_j: the singular K − λM bordered
//! by Mφ is regular for a simple λ. The arm's nodal K and M are sparse (a band per link),
//! so the bordered system is solved by faer's sparse LU, one factorisation per mode and
//! every right-hand side at once. The system is the arm's nodal one, so the model it
//! serves must carry every constraint in K and M (a spatial arm's rigid links are held
//! by its chain coordinates instead and have no Hessian here).

use crate::error::{Error, Result};
use faer::linalg::solvers::SolveCore;
use faer::sparse::{SparseColMat, Triplet};
use nalgebra::DMatrix;

/// (row, column, value) entries of a nodal matrix (repeated positions add up).
pub(crate) type Entries = [(usize, usize, f64)];

/// What design variable j gives at a mode (λ, φ).
pub(crate) struct VariableTerms {
    /// (K_j − λ M_j) φ over the nodal DOFs.
    pub force: Vec<f64>,
    /// m_j = φᵀ M_j φ.
    pub mass_form: f64,
    /// φᵀ(K_jj − λ M_jj)φ.
    pub second_form: f64,
}

/// Relative step of the element-level central differences of ∂K_e/∂x and ∂M_e/∂x: the
/// truncation is of order 1e-8 relative, far below what a curvature model needs.
pub(crate) const ELEMENT_STEP: f64 = 1e-4;

fn singular() -> Error {
    Error::Numerical {
        routine: "arm eigenvalue Hessian",
        reason: "the bordered eigenvector-derivative system is singular (a repeated eigenvalue?)"
            .into(),
    }
}

/// ∇²λ over the variables of `terms` (see the module doc), for the eigenvalue `lambda`
/// of the pencil of nodal entries (`stiffness`, `mass`) over `n` DOFs, with M-normalised
/// mode `phi` and gradient `gradient`.
pub(crate) fn eigenvalue_hessian(
    n: usize,
    (stiffness, mass): (&Entries, &Entries),
    (lambda, phi): (f64, &[f64]),
    gradient: &[f64],
    terms: &[VariableTerms],
) -> Result<DMatrix<f64>> {
    let nv = terms.len();
    let mut m_phi = vec![0.0; n];
    for &(r, c, v) in mass {
        m_phi[r] += v * phi[c];
    }
    let mut triplets: Vec<Triplet<usize, usize, f64>> =
        Vec::with_capacity(stiffness.len() + mass.len() + 2 * n);
    triplets.extend(stiffness.iter().map(|&(r, c, v)| Triplet::new(r, c, v)));
    triplets.extend(
        mass.iter()
            .map(|&(r, c, v)| Triplet::new(r, c, -lambda * v)),
    );
    for (i, &b) in m_phi.iter().enumerate() {
        if b != 0.0 {
            triplets.push(Triplet::new(i, n, b));
            triplets.push(Triplet::new(n, i, b));
        }
    }
    let a = SparseColMat::<usize, f64>::try_new_from_triplets(n + 1, n + 1, &triplets)
        .map_err(|_| singular())?;
    let lu = a.sp_lu().map_err(|_| singular())?;
    // The right-hand sides r_j (and 0 for the border's row), column-major.
    let rows = n + 1;
    let mut r = vec![0.0; rows * nv];
    for (j, t) in terms.iter().enumerate() {
        let column = &mut r[j * rows..j * rows + n];
        for i in 0..n {
            column[i] = gradient[j] * m_phi[i] - t.force[i];
        }
    }
    let mut psi = r.clone();
    lu.solve_in_place_with_conj(
        faer::Conj::No,
        faer::MatMut::from_column_major_slice_mut(&mut psi, rows, nv),
    );
    if psi.iter().any(|v| !v.is_finite()) {
        return Err(singular());
    }
    let mut h = DMatrix::<f64>::zeros(nv, nv);
    for i in 0..nv {
        let ri = &r[i * rows..i * rows + n];
        for j in 0..nv {
            let pj = &psi[j * rows..j * rows + n];
            let coupling: f64 = ri.iter().zip(pj).map(|(a, b)| a * b).sum();
            h[(i, j)] = -gradient[i] * terms[j].mass_form
                - gradient[j] * terms[i].mass_form
                - 2.0 * coupling;
        }
        h[(i, i)] += terms[i].second_form;
    }
    Ok((&h + h.transpose()) * 0.5)
}

/// The Hessian of √λ from λ's gradient g and Hessian H: H/(2√λ) − g gᵀ/(4 λ^{3/2}).
pub(crate) fn square_root_hessian(lambda: f64, g: &[f64], h: &DMatrix<f64>) -> DMatrix<f64> {
    let root = lambda.sqrt();
    let n = g.len();
    DMatrix::from_fn(n, n, |i, j| {
        h[(i, j)] / (2.0 * root) - g[i] * g[j] / (4.0 * lambda * root)
    })
}
