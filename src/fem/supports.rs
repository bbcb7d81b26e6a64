//! Supports at the tip, in chain coordinates: springs and held directions as a low-rank
//! update of the block-diagonal chain stiffness.
//!
//! The tip's absolute deflection and rotation are linear in the chain coordinates,
//! `w_tip = a_wᵀ c` and `θ_tip = a_θᵀ c`, where `a = Tᵀ e` is the chain image of a unit
//! tip force or moment. A spring k on such a direction adds `k a aᵀ` to K_c; a held
//! direction is the limit k → ∞. With the rows U (one per supported direction) and
//! D = diag(1/k), zero where held, Woodbury's identity gives
//!
//! ```text
//!   (K_c + Uᵀ D⁻¹ U)⁻¹ = K_c⁻¹ − Z S⁻¹ Zᵀ,    Z = K_c⁻¹ Uᵀ,    S = D + U Z,
//! ```
//!
//! which stays finite in the held limit (S is invertible with D = 0) and is then the
//! flexibility of the constrained link: its results satisfy `U_held c = 0` to rounding.
//! A solve costs the block-diagonal solve, which keeps its exactness at any mesh size,
//! plus m dot products and m updates.
//!
//! # Rigid-body coordinates
//! A pinned root without a spring (or a free hub) leaves a chain coordinate without
//! stiffness, so K_c⁻¹ does not exist, although a tip support removes the rigid motion.
//! That coordinate is grounded by a spring ρ that is taken away again as an extra row
//! e with D = −1/ρ: `K_c = (K_c + ρ e eᵀ) − ρ e eᵀ`. Its diagonal entry of S is
//! `−1/ρ + eᵀ(K_c + ρ e eᵀ)⁻¹ e = −1/ρ + 1/ρ`, exactly zero, and the result does not
//! depend on ρ; ρ is chosen so that the grounded and the elastic parts of S have one size.

use super::system::System;
use crate::error::{Error, Result};
use crate::linalg::dot;
use nalgebra::DMatrix;

/// The most rows an update has: the tip's two directions and one grounded rigid-body
/// coordinate (a model has at most one).
const MAX_ROWS: usize = 4;

/// What one row of the update stands for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum RowKind {
    /// A held direction (D = 0).
    Held,
    /// A spring of this stiffness (D = 1/k).
    Spring(f64),
    /// The removal of the grounding spring of a rigid-body coordinate (D = −1/ρ).
    Ground,
}

/// The low-rank update of the chain stiffness that the tip supports make.
#[derive(Clone, Debug)]
pub(crate) struct TipSupports {
    /// Rows of U in chain coordinates.
    rows: Vec<Vec<f64>>,
    kinds: Vec<RowKind>,
    /// The rows of held directions.
    held: Vec<usize>,
    /// Chain coordinates without stiffness, grounded by ρ in the block solve.
    pub(crate) grounded: Vec<usize>,
    pub(crate) rho: f64,
    /// Z = K_ρ⁻¹ Uᵀ at the current design, one column per row.
    z: Vec<Vec<f64>>,
    /// S⁻¹ at the current design.
    s_inv: DMatrix<f64>,
    /// (C Z_C)⁻¹ over the held rows C (their columns Z_C of Z), for the projection.
    held_inv: DMatrix<f64>,
}

impl TipSupports {
    /// The rows of a tip held or sprung with stiffnesses (kt, kr) (0 free, ∞ held), and
    /// the rigid-body coordinates they ground. `None` for a free tip.
    pub(crate) fn new(system: &System, kt: f64, kr: f64, rigid: &[usize]) -> Option<Self> {
        let n = system.link.n_elements();
        let mut rows = Vec::new();
        let mut kinds = Vec::new();
        for (k, force, moment) in [(kt, 1.0, 0.0), (kr, 0.0, 1.0)] {
            if k == 0.0 {
                continue;
            }
            let mut forces = vec![0.0; n + 1];
            let mut moments = vec![0.0; n + 1];
            forces[n] = force;
            moments[n] = moment;
            let nodal = system.nodal_load(&forces, &moments, 0.0);
            let mut row = vec![0.0; system.n_dofs];
            system.nodal_to_chain_forces(&nodal, &mut row);
            rows.push(row);
            kinds.push(if k.is_infinite() {
                RowKind::Held
            } else {
                RowKind::Spring(k)
            });
        }
        if rows.is_empty() {
            return None;
        }
        for &g in rigid {
            let mut row = vec![0.0; system.n_dofs];
            row[g] = 1.0;
            rows.push(row);
            kinds.push(RowKind::Ground);
        }
        let m = rows.len();
        debug_assert!(m <= MAX_ROWS);
        let held = (0..m).filter(|&i| kinds[i] == RowKind::Held).collect();
        Some(TipSupports {
            rows,
            kinds,
            held,
            grounded: rigid.to_vec(),
            rho: 1.0,
            z: Vec::new(),
            s_inv: DMatrix::zeros(m, m),
            held_inv: DMatrix::zeros(0, 0),
        })
    }

    pub(crate) fn has_held(&self) -> bool {
        !self.held.is_empty()
    }

    /// How many directions are held (the rank the constraints take from the model).
    pub(crate) fn held_count(&self) -> usize {
        self.held.len()
    }

    /// Z and S⁻¹ for the design now in `system` (its flexibilities up to date); `solve`
    /// is the block-diagonal solve with the grounding ρ of `self`.
    pub(crate) fn update(&mut self, solve: impl Fn(&TipSupports, &mut [f64])) -> Result<()> {
        if !self.grounded.is_empty() {
            // ρ: the grounded coefficients' size over the elastic flexibility of the rows.
            let mut coefficient = 0.0;
            let mut flexibility = 0.0;
            self.rho = f64::INFINITY;
            for (row, kind) in self.rows.iter().zip(&self.kinds) {
                if *kind == RowKind::Ground {
                    continue;
                }
                let mut x = row.clone();
                solve(self, &mut x);
                flexibility += dot(row, &x);
                coefficient += self.grounded.iter().map(|&g| row[g] * row[g]).sum::<f64>();
            }
            self.rho = if flexibility > 0.0 && coefficient > 0.0 {
                coefficient / flexibility
            } else {
                1.0
            };
        }
        let m = self.rows.len();
        self.z = self
            .rows
            .iter()
            .map(|row| {
                let mut x = row.clone();
                solve(self, &mut x);
                x
            })
            .collect();
        let mut s = DMatrix::<f64>::zeros(m, m);
        for i in 0..m {
            for j in 0..=i {
                let v = 0.5 * (dot(&self.rows[i], &self.z[j]) + dot(&self.rows[j], &self.z[i]));
                s[(i, j)] = v;
                s[(j, i)] = v;
            }
            s[(i, i)] += match self.kinds[i] {
                RowKind::Held => 0.0,
                RowKind::Spring(k) => 1.0 / k,
                RowKind::Ground => -1.0 / self.rho,
            };
        }
        self.s_inv = s
            .clone()
            .full_piv_lu()
            .try_inverse()
            .filter(|inv| inv.iter().all(|v| v.is_finite()))
            .ok_or_else(|| Error::Singular {
                reason: format!(
                    "the tip supports and the root leave the link free to move \
                     (support matrix {s:?} is singular)"
                ),
            })?;
        if self.held.is_empty() {
            return Ok(());
        }
        // C Z_C is S's block of the held rows (their D is 0).
        self.held_inv = s
            .select_rows(&self.held)
            .select_columns(&self.held)
            .full_piv_lu()
            .try_inverse()
            .filter(|inv| inv.iter().all(|v| v.is_finite()))
            .ok_or_else(|| Error::Singular {
                reason: "the held tip directions are not independent".to_string(),
            })?;
        Ok(())
    }

    /// x ← x − Z_C (C Z_C)⁻¹ C x over the held rows C: an (oblique) projection onto the
    /// motions the held directions allow, which leaves those motions unchanged.
    pub(crate) fn project(&self, x: &mut [f64]) {
        let held = &self.held;
        let mut t = [0.0; MAX_ROWS];
        for (a, &i) in held.iter().enumerate() {
            t[a] = dot(&self.rows[i], x);
        }
        for (b, &j) in held.iter().enumerate() {
            let u: f64 = (0..held.len()).map(|a| self.held_inv[(b, a)] * t[a]).sum();
            for (xi, zi) in x.iter_mut().zip(&self.z[j]) {
                *xi -= u * zi;
            }
        }
    }

    /// x ← x − Z S⁻¹ (U x): after a block solve, the supported solve.
    pub(crate) fn correct(&self, x: &mut [f64]) {
        // No allocation: this runs once per solve, inside the eigensolver's loop.
        let m = self.rows.len();
        let mut t = [0.0; MAX_ROWS];
        for (ti, r) in t.iter_mut().zip(&self.rows) {
            *ti = dot(r, x);
        }
        for j in 0..m {
            let u: f64 = (0..m).map(|i| self.s_inv[(j, i)] * t[i]).sum();
            for (xi, zi) in x.iter_mut().zip(&self.z[j]) {
                *xi -= u * zi;
            }
        }
    }

    /// y += Σ k a (aᵀ x) over the springs.
    pub(crate) fn add_spring_forces(&self, x: &[f64], y: &mut [f64]) {
        for (row, kind) in self.rows.iter().zip(&self.kinds) {
            if let RowKind::Spring(k) = *kind {
                let a = k * dot(row, x);
                for (yi, ri) in y.iter_mut().zip(row) {
                    *yi += a * ri;
                }
            }
        }
    }

    /// Σ k (aᵀ c)² over the springs.
    pub(crate) fn spring_energy2(&self, c: &[f64]) -> f64 {
        self.rows
            .iter()
            .zip(&self.kinds)
            .map(|(row, kind)| match *kind {
                RowKind::Spring(k) => k * dot(row, c).powi(2),
                _ => 0.0,
            })
            .sum()
    }
}
