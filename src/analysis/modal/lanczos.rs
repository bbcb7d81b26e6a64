//! Shift-invert Lanczos (shift 0) on the same operator as the subspace iteration:
//! A = K⁺M in chain coordinates, symmetric in the M inner product, whose largest
//! eigenvalues μ = 1/λ are the lowest modes.
//!
//! # Method
//! From one start vector q₀ (‖q₀‖_M = 1): w = A q_j, α_j = q_jᵀ M w,
//! w ← w − α_j q_j − β_{j−1} q_{j−1}, reorthogonalised against every earlier q (twice, in
//! the M inner product, so that no copies of converged modes appear), β_j = ‖w‖_M,
//! q_{j+1} = w/β_j. The Ritz pairs (θ, s) of the tridiagonal T_j have residuals
//! ‖A x − θ x‖_M = β_j |s_j| (s_j the last entry of s); a wanted pair has converged when
//! that residual over θ is below the tolerance, the same measure as the subspace
//! iteration's ‖λ K⁺M x − x‖_M. Each step costs one solve and one mass product, against
//! the subspace iteration's p of each per iteration.
//!
//! The Ritz vectors are a start, not the answer: where one mode lies decades below the
//! others (a payload 10⁴ times the link's mass) every Krylov vector is dominated by it and
//! the higher Ritz vectors keep parts of it at rounding size times that ratio, which
//! their Rayleigh quotients show (5 % low in mode 4 at 10⁶, measured); the recurrence also
//! leaves rounding-sized parts of the highest modes, which the element-energy quotient
//! weighs by λ_high/λ. The subspace iteration started from them removes both in its one
//! or two iterations and certifies convergence by its own test.

use super::ChainPencil;
use super::{remove_rigid, subspace_width, Found, ModalSettings};
use crate::error::{Error, Result};
use crate::linalg::{axpy, dot};
use nalgebra::DMatrix;

/// The chain vectors of the `count` lowest elastic modes by Lanczos, with the largest
/// true residual of the wanted pairs (see the end of the recurrence).
pub(super) fn lanczos<P: ChainPencil + ?Sized>(
    system: &P,
    count: usize,
    settings: &ModalSettings,
    rigid: &[Vec<f64>],
    m_rigid: &[Vec<f64>],
) -> Result<(Found, f64)> {
    let n = system.n_dofs();
    let elastic = n - rigid.len() - system.held_directions();
    let max_steps = elastic.min(40 * count + 60);
    let mut scratch = vec![0.0; 2 * n];
    let mass = |x: &[f64], out: &mut Vec<f64>, scratch: &mut Vec<f64>| {
        out.resize(n, 0.0);
        system.chain_mass_mul_with(x, out, scratch);
    };
    // q₀: the same deterministic start as the subspace iteration's first vector.
    let mut seed = crate::linalg::XorShift::from_state(0x9E37_79B9_7F4A_7C15);
    let mut w: Vec<f64> = (0..n).map(|_| seed.centred()).collect();
    system.project_onto_supports(&mut w);
    remove_rigid(&mut w, rigid, m_rigid);
    let mut mw = Vec::new();
    mass(&w, &mut mw, &mut scratch);
    let norm = dot(&w, &mw).sqrt();
    let mut q: Vec<Vec<f64>> = vec![w.iter().map(|a| a / norm).collect()];
    let mut mq: Vec<Vec<f64>> = vec![mw.iter().map(|a| a / norm).collect()];
    let mut alpha: Vec<f64> = Vec::new();
    let mut beta: Vec<f64> = Vec::new();
    let failure = |reason: String| Error::Numerical {
        routine: "Lanczos",
        reason,
    };
    for j in 0..max_steps {
        // w = K⁺ (M q_j), with no load on the rigid-body coordinates.
        let mut b = mq[j].clone();
        for (v, mv) in rigid.iter().zip(m_rigid) {
            axpy(-dot(v, &b), mv, &mut b);
        }
        system.chain_stiffness_solve_in_place(&mut b);
        let mut w = b;
        remove_rigid(&mut w, rigid, m_rigid);
        let a = dot(&mq[j], &w);
        alpha.push(a);
        axpy(-a, &q[j], &mut w);
        if j > 0 {
            axpy(-beta[j - 1], &q[j - 1], &mut w);
        }
        for _pass in 0..2 {
            for (qi, mqi) in q.iter().zip(&mq) {
                let c = dot(mqi, &w);
                axpy(-c, qi, &mut w);
            }
        }
        mass(&w, &mut mw, &mut scratch);
        let b_next = dot(&w, &mw).max(0.0).sqrt();
        // Ritz pairs of T_j, largest θ first.
        let k = j + 1;
        let t = DMatrix::from_fn(k, k, |r, c| {
            if r == c {
                alpha[r]
            } else if r == c + 1 {
                beta[c]
            } else if c == r + 1 {
                beta[r]
            } else {
                0.0
            }
        });
        let eig = nalgebra::SymmetricEigen::new(t);
        let mut order: Vec<usize> = (0..k).collect();
        order.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
        let exhausted = k == max_steps || b_next <= 1e-14 * eig.eigenvalues.amax();
        let converged = k >= count
            && order.iter().take(count).all(|&i| {
                let theta = eig.eigenvalues[i];
                theta > 0.0
                    && b_next * eig.eigenvectors[(k - 1, i)].abs() <= settings.tolerance * theta
            });
        if converged || exhausted {
            if k < count {
                return Err(failure(format!(
                    "the Krylov space closed after {k} steps, below the {count} modes asked for"
                )));
            }
            if !converged && k == max_steps {
                return Err(failure(format!(
                    "no convergence to {:e} in {k} steps",
                    settings.tolerance
                )));
            }
            // Ritz vectors x_i = Q s_i: the wanted ones, then the next ones as a warm
            // start for a later subspace iteration.
            let ritz = |i: usize| -> Vec<f64> {
                let mut x = vec![0.0; n];
                for (r, qr) in q.iter().enumerate().take(k) {
                    axpy(eig.eigenvectors[(r, i)], qr, &mut x);
                }
                x
            };
            let keep = subspace_width(count).min(k);
            let subspace: Vec<Vec<f64>> = order.iter().take(keep).map(|&i| ritz(i)).collect();
            // The true residual of each wanted pair, from one more application of K⁺M:
            // ‖y − θ x‖_M / θ with y = K⁺M x, the subspace iteration's measure. Accepted,
            // the pairs return y (normalised), in which the highest modes' rounding is
            // damped by λ/λ_high.
            let mut vectors = Vec::with_capacity(count);
            let mut worst: f64 = 0.0;
            for (x, &i) in subspace.iter().zip(&order).take(count) {
                let theta = eig.eigenvalues[i];
                let mut mx = Vec::new();
                mass(x, &mut mx, &mut scratch);
                let mut y = mx.clone();
                for (v, mv) in rigid.iter().zip(m_rigid) {
                    axpy(-dot(v, &y), mv, &mut y);
                }
                system.chain_stiffness_solve_in_place(&mut y);
                remove_rigid(&mut y, rigid, m_rigid);
                let mut my = Vec::new();
                mass(&y, &mut my, &mut scratch);
                // ‖d‖²_M with d = y − θx and M d = My − θ Mx, term by term (the expanded
                // form yᵀMy − 2θ yᵀMx + θ² xᵀMx cancels to rounding at 1e-8).
                let r2: f64 = (0..n)
                    .map(|i| (y[i] - theta * x[i]) * (my[i] - theta * mx[i]))
                    .sum();
                worst = worst.max(r2.max(0.0).sqrt() / theta);
                vectors.push(y);
            }
            return Ok(Found {
                vectors,
                iterations: k,
                subspace,
            })
            .map(|f| (f, worst));
        }
        beta.push(b_next);
        q.push(w.iter().map(|a| a / b_next).collect());
        mq.push(mw.iter().map(|a| a / b_next).collect());
    }
    Err(failure("no steps taken".to_string()))
}
