//! The bordered matrix of an eigenvector derivative (Nelson's normalisation),
//!
//! ```text
//!   A(λ, b) = [[K − λM, b], [bᵀ, 0]],
//! ```
//!
//! regular for a simple eigenvalue λ when b = Mφ. Its sparsity is fixed by the system's
//! patterns of K and M, so the pattern, the map from K's and M's stored values into it
//! and faer's symbolic LU (column ordering, elimination structure) are computed once per
//! system; each solve refills the values and factorises numerically, with partial
//! pivoting.
//!
//! Measured on a random matrix of the link's band (half-bandwidth 3) with its border and
//! one right-hand side per element plus two, the sizes of 20, 50 and 200 elements: a dense
//! LU 15.1 µs, a sparse LU with its symbolic analysis 26.5 µs, with the symbolic analysis
//! kept 10.9 µs at 41 unknowns (22 right-hand sides); 348 / 82 / 44 µs at 101 (52);
//! 5345 / 865 / 514 µs at 401 (202).

use super::pattern::CscPattern;
use super::System;
use crate::error::{Error, Result};
use faer::linalg::solvers::SolveCore;
use faer::sparse::linalg::solvers::{Lu, SymbolicLu};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};

/// The pattern of A for one system, and its symbolic LU.
pub(crate) struct BorderedPattern {
    pattern: CscPattern,
    /// Slot in A's values of each stored value of K, of M.
    k_slots: Vec<usize>,
    m_slots: Vec<usize>,
    /// Slots of (i, n) and (n, i), the border's column and row.
    border_column: Vec<usize>,
    border_row: Vec<usize>,
    symbolic: SymbolicLu<usize>,
}

fn singular() -> Error {
    Error::Numerical {
        routine: "eigenvalue Hessian",
        reason: "the bordered eigenvector-derivative system is singular (a repeated eigenvalue?)"
            .into(),
    }
}

impl BorderedPattern {
    fn new(system: &System) -> Result<Self> {
        let n = system.n_dofs();
        let (k, m) = (&system.k_pattern, &system.m_pattern);
        let stored = |p: &CscPattern| -> Vec<(usize, usize)> {
            (0..p.n)
                .flat_map(|c| (p.col_ptr[c]..p.col_ptr[c + 1]).map(move |s| (p.row_idx[s], c)))
                .collect()
        };
        let (k_entries, m_entries) = (stored(k), stored(m));
        let border = (0..n).flat_map(|i| [(i, n), (n, i)]);
        let pattern = CscPattern::from_entries(
            n + 1,
            k_entries.iter().chain(&m_entries).copied().chain(border),
        );
        let slot = |(r, c): (usize, usize)| pattern.slot(r, c).expect("an entry of the pattern");
        let k_slots = k_entries.iter().map(|&e| slot(e)).collect();
        let m_slots = m_entries.iter().map(|&e| slot(e)).collect();
        let border_column = (0..n).map(|i| slot((i, n))).collect();
        let border_row = (0..n).map(|i| slot((n, i))).collect();
        let structure = SymbolicSparseColMatRef::new_checked(
            n + 1,
            n + 1,
            &pattern.col_ptr,
            None,
            &pattern.row_idx,
        );
        let symbolic = SymbolicLu::try_new(structure).map_err(|_| singular())?;
        Ok(BorderedPattern {
            pattern,
            k_slots,
            m_slots,
            border_column,
            border_row,
            symbolic,
        })
    }
}

impl System {
    /// Solve A(λ, b) X = R in place for the columns of `rhs` (column-major, n + 1 rows,
    /// n the number of DOFs): X's first n rows are the solutions' DOFs, the last the
    /// multiplier of the border.
    pub fn bordered_solve_in_place(
        &self,
        lambda: f64,
        border: &[f64],
        rhs: &mut [f64],
        columns: usize,
    ) -> Result<()> {
        let n = self.n_dofs();
        if border.len() != n || rhs.len() != (n + 1) * columns {
            return Err(Error::invalid(
                "bordered system",
                format!(
                    "a border of {} and {} right-hand-side values for {n} DOFs and {columns} \
                     columns",
                    border.len(),
                    rhs.len()
                ),
            ));
        }
        let p = match self.bordered.get() {
            Some(p) => p,
            None => {
                let built = BorderedPattern::new(self)?;
                self.bordered.get_or_init(|| built)
            }
        };
        let mut values = vec![0.0; p.pattern.nnz()];
        for (&s, &v) in p.k_slots.iter().zip(&self.k_values) {
            values[s] += v;
        }
        for (&s, &v) in p.m_slots.iter().zip(&self.m_values) {
            values[s] -= lambda * v;
        }
        for i in 0..n {
            values[p.border_column[i]] += border[i];
            values[p.border_row[i]] += border[i];
        }
        let structure = SymbolicSparseColMatRef::new_checked(
            n + 1,
            n + 1,
            &p.pattern.col_ptr,
            None,
            &p.pattern.row_idx,
        );
        let a = SparseColMatRef::new(structure, &values);
        let lu = Lu::try_new_with_symbolic(p.symbolic.clone(), a).map_err(|_| singular())?;
        lu.solve_in_place_with_conj(
            faer::Conj::No,
            faer::MatMut::from_column_major_slice_mut(rhs, n + 1, columns),
        );
        if rhs.iter().all(|v| v.is_finite()) {
            Ok(())
        } else {
            Err(singular())
        }
    }
}
