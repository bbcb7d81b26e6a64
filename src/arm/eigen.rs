//! The lowest modes of an arm's pencil (K, M), in the arm's chain coordinates.
//!
//! Subspace iteration on K⁻¹M, Rayleigh-Ritz in the trial space, each eigenvalue the
//! Rayleigh quotient of its vector; the dense inverse form for the smallest models. Solves
//! with K are those of the block-diagonal chain stiffness K_c, and M acts as Tᵀ M T (see
//! [`super::chain`]). Rigid-body modes (a free hub's, a free joint's) are each one chain
//! coordinate, which the solves hold at zero and the iteration keeps the trial vectors
//! M-orthogonal to.

use super::chain::Chain;
use super::ArmModes;
use crate::error::{Error, Result};
use nalgebra::{DMatrix, DVector};

/// Which eigensolver an arm's modes come from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum ArmEigensolver {
    /// The arm's own subspace iteration (nalgebra), the default.
    #[default]
    Own,
    /// The link's solver ([`crate::analysis::modal::solve_pencil_modes`]) on the arm's
    /// pencil: the one solver both models are to share.
    Shared,
}

/// An arm's M as nodal (row, column, value) entries (duplicates summed) over `n` DOFs,
/// with the chain coordinates its solves work in (K is the chain's block-diagonal K_c).
pub(crate) struct Pencil {
    pub n: usize,
    pub mass: Vec<(usize, usize, f64)>,
    /// The chain coordinates of the rigid modes (free hubs and joints), along which K is
    /// singular: held at zero by the solves.
    pub held: Vec<usize>,
    pub chain: Chain,
    /// The chain coordinates of rigid bodies (rigid links), zero in every motion: the
    /// modes live on the others.
    pub fixed: Vec<usize>,
}

impl Pencil {
    /// The pencil of assembled mass entries (duplicates summed, see [`merged`]), the rigid
    /// modes' chain coordinates and the chain.
    pub fn new(n: usize, mass: Vec<(usize, usize, f64)>, held: Vec<usize>, chain: Chain) -> Pencil {
        let fixed = chain.rigid_coordinates();
        Pencil {
            n,
            mass: merged(mass),
            held,
            chain,
            fixed,
        }
    }

    /// The chain coordinates that move (all but the rigid bodies').
    fn free_coordinates(&self) -> Vec<usize> {
        let mut free = vec![true; self.n];
        self.fixed.iter().for_each(|&d| free[d] = false);
        (0..self.n).filter(|&d| free[d]).collect()
    }

    /// Zero the rigid bodies' chain coordinates of every column.
    fn constrain(&self, x: &mut DMatrix<f64>) {
        for &d in &self.fixed {
            x.row_mut(d).fill(0.0);
        }
    }

    /// Tᵀ M T X: M on chain vectors.
    pub(crate) fn mass_times(&self, x: &DMatrix<f64>) -> DMatrix<f64> {
        let q = Chain::columns(x, |c| self.chain.to_nodal(c));
        let mq = entries_times(&self.mass, &q);
        Chain::columns(&mq, |g| self.chain.to_chain_forces(g))
    }

    /// K_c X.
    fn stiffness_times(&self, x: &DMatrix<f64>) -> DMatrix<f64> {
        Chain::columns(x, |c| self.chain.stiffness_times(c))
    }

    /// T as a dense matrix (column j: the nodal motion of chain coordinate j alone).
    pub fn dense_chain_map(&self) -> DMatrix<f64> {
        Chain::columns(&DMatrix::identity(self.n, self.n), |c| {
            self.chain.to_nodal(c)
        })
    }

    /// K_c as a dense matrix.
    pub fn dense_chain_stiffness(&self) -> DMatrix<f64> {
        self.stiffness_times(&DMatrix::identity(self.n, self.n))
    }

    /// The rigid modes in chain coordinates: each its held coordinate's unit vector (the
    /// free joint turning, nothing else deforming).
    pub(crate) fn rigid_modes(&self) -> Vec<Vec<f64>> {
        self.held
            .iter()
            .map(|h| {
                let mut e = vec![0.0; self.n];
                e[*h] = 1.0;
                e
            })
            .collect()
    }

    /// The lowest `count` modes: subspace iteration on K⁻¹M for all but the smallest
    /// models, which the dense inverse form solves directly; shapes in nodal DOFs.
    pub fn lowest_modes(&self, count: usize) -> Result<ArmModes> {
        self.lowest_modes_by(count, ArmEigensolver::Own)
    }

    /// [`Pencil::lowest_modes`] by the solver chosen.
    pub fn lowest_modes_by(&self, count: usize, solver: ArmEigensolver) -> Result<ArmModes> {
        let mut modes = match solver {
            ArmEigensolver::Own => self.lowest_chain_modes(count)?,
            ArmEigensolver::Shared => self.lowest_chain_modes_shared(count)?,
        };
        for shape in &mut modes.shapes {
            *shape = self.chain.to_nodal(shape);
        }
        Ok(modes)
    }

    /// [`Pencil::lowest_modes`] with the shapes in chain coordinates.
    pub fn lowest_chain_modes(&self, count: usize) -> Result<ArmModes> {
        // Rigid links' coordinates do not move: the arm has this many DOFs.
        let n = self.n - self.fixed.len();
        if count == 0 || count > n {
            return Err(Error::invalid(
                "modes",
                format!("asks for {count} modes of an arm with {n} DOFs"),
            ));
        }
        let width = (2 * count).max(count + 4);
        if self.held.is_empty() && 3 * width >= n {
            return self.lowest_modes_dense(count);
        }
        if width + self.held.len() > n {
            return Err(Error::invalid(
                "modes",
                format!(
                    "asks for {count} modes of an arm with {n} DOFs and {} rigid-body modes",
                    self.held.len()
                ),
            ));
        }
        self.lowest_modes_subspace(count, width)
    }

    /// The lowest `count` modes by the modal solver of links
    /// ([`crate::analysis::modal::solve_pencil_modes`]), shapes in chain coordinates: the
    /// same pencil through the one solver both models are to share. It agrees with
    /// [`Pencil::lowest_chain_modes`] to rounding (`tests/one_modal_solver.rs`: eigenvalues
    /// to 1e-12) but takes 1.22 times as long on the two-link arm (300 DOFs, 4 modes:
    /// criterion medians 630 µs against 517 µs in one run of `benches/arm.rs`), so the
    /// arm's own iteration stays the default until it is as fast.
    pub(crate) fn lowest_chain_modes_shared(&self, count: usize) -> Result<ArmModes> {
        let settings = crate::analysis::modal::ModalSettings {
            tolerance: 1e-10,
            ..Default::default()
        };
        let modes = crate::analysis::modal::solve_pencil_modes(self, count, &settings, None)?;
        let r = modes.rigid_body_modes;
        Ok(ArmModes {
            eigenvalues: modes.eigenvalues[r..].to_vec(),
            shapes: modes.chain_shapes[r..].to_vec(),
        })
    }

    /// The static displacements u = T K_c⁻¹ Tᵀ f of K u = f for each right-hand side f,
    /// in chain coordinates and in nodal DOFs. Refused where the arm is a mechanism (a free
    /// hub or joint): it has no static equilibrium under a general load.
    pub fn static_displacements(&self, loads: &[Vec<f64>]) -> Result<Vec<(Vec<f64>, Vec<f64>)>> {
        if !self.held.is_empty() {
            return Err(Error::Singular {
                reason: format!(
                    "a static response needs every hub and joint sprung: this arm has {} \
                     free (a mechanism, in equilibrium under no general load)",
                    self.held.len()
                ),
            });
        }
        if let Some(f) = loads.iter().find(|f| f.len() != self.n) {
            return Err(Error::invalid(
                "load",
                format!("has {} entries for {} DOFs", f.len(), self.n),
            ));
        }
        Ok(loads
            .iter()
            .map(|f| {
                let mut g = self.chain.to_chain_forces(f);
                self.chain.solve_in_place(&mut g);
                let u = self.chain.to_nodal(&g);
                (g, u)
            })
            .collect())
    }

    /// The rigid modes M-orthonormalised (Gram-Schmidt): each q_k with M q_k.
    fn rigid_basis(&self) -> Result<Vec<(DVector<f64>, DVector<f64>)>> {
        let n = self.n;
        let mut rigid: Vec<(DVector<f64>, DVector<f64>)> = Vec::new();
        for r in self.rigid_modes() {
            let mut q = DVector::from_column_slice(&r);
            let mr = self.mass_times(&DMatrix::from_column_slice(n, 1, q.as_slice()));
            let own = q.dot(&DVector::from_column_slice(mr.as_slice()));
            for (p, mp) in &rigid {
                let a = mp.dot(&q);
                q.axpy(-a, p, 1.0);
            }
            let mq = self.mass_times(&DMatrix::from_column_slice(n, 1, q.as_slice()));
            let mq = DVector::from_column_slice(mq.as_slice());
            let norm = q.dot(&mq);
            if norm.is_nan() || norm <= 1e-12 * own {
                return Err(Error::Numerical {
                    routine: "arm eigensolver",
                    reason: "two rigid-body modes coincide (free joints at one point with \
                             no inertia between them)"
                        .into(),
                });
            }
            let s = norm.sqrt();
            rigid.push((q / s, mq / s));
        }
        Ok(rigid)
    }

    /// The first `count` columns of `x` (with `mx` = M x) as M-normalised pairs (λ the
    /// Rayleigh quotient), and their largest relative residual ‖K x − λ M x‖ / ‖K x‖.
    fn ritz_pairs(
        &self,
        x: &DMatrix<f64>,
        mx: &DMatrix<f64>,
        count: usize,
    ) -> (Vec<(f64, Vec<f64>)>, f64) {
        let kx = self.stiffness_times(x);
        let mut pairs: Vec<(f64, Vec<f64>)> = Vec::with_capacity(count);
        let mut residual: f64 = 0.0;
        for c in 0..count {
            let m = x.column(c).dot(&mx.column(c));
            let lambda = x.column(c).dot(&kx.column(c)) / m;
            // A rigid body's coordinates carry the reactions that hold them, not a
            // residual.
            let mut rc = kx.column(c) - mx.column(c) * lambda;
            self.fixed.iter().for_each(|&d| rc[d] = 0.0);
            let r = rc.norm() / kx.column(c).norm();
            residual = residual.max(r);
            let phi: Vec<f64> = x.column(c).iter().map(|v| v / m.sqrt()).collect();
            pairs.push((lambda, phi));
        }
        (pairs, residual)
    }

    fn lowest_modes_subspace(&self, count: usize, width: usize) -> Result<ArmModes> {
        let n = self.n;
        let failure = |reason: String| Error::Numerical {
            routine: "arm eigensolver",
            reason,
        };
        let mul_m = |x: &DMatrix<f64>| self.mass_times(x);
        let mul_k = |x: &DMatrix<f64>| self.stiffness_times(x);
        // Deterministic, well-spread start vectors.
        let mut seed = crate::linalg::XorShift::from_state(0x9E37_79B9_7F4A_7C15);
        let mut next = || seed.centred();
        let mut x = DMatrix::<f64>::from_fn(n, width, |_, _| next());
        self.constrain(&mut x);
        let rigid = self.rigid_basis()?;
        // x ← x − Σ q_k (q_kᵀ M x), column by column.
        let deflate = |x: &mut DMatrix<f64>| {
            for (q, mq) in &rigid {
                for j in 0..x.ncols() {
                    let a = mq.dot(&x.column(j));
                    let mut col = x.column_mut(j);
                    col.axpy(-a, q, 1.0);
                }
            }
        };
        deflate(&mut x);
        let mut previous = vec![f64::INFINITY; count];
        let mut settled = 0;
        let mut residuals: Vec<f64> = Vec::new();
        // M X, carried from one iteration to the next as (M Y) Z.
        let mut mx = mul_m(&x);
        for _ in 0..500 {
            let mut y = mx.clone();
            for j in 0..width {
                self.chain.solve_in_place(y.column_mut(j).as_mut_slice());
            }
            deflate(&mut y);
            // Rayleigh-Ritz: Yᵀ K Y = Yᵀ M X, Yᵀ M Y.
            let my = mul_m(&y);
            let kr = y.transpose() * &mx;
            let mr = y.transpose() * &my;
            let kr = (&kr + kr.transpose()) * 0.5;
            let mr = (&mr + mr.transpose()) * 0.5;
            // The Ritz pairs of (Kr, Mr); where the trial vectors have become numerically
            // dependent (a mode far below the others swamps them all after one solve), the
            // pairs of the independent part, and the trial space refilled with fresh vectors.
            let (z, values) = match ritz(&kr, &mr) {
                Some((z, values)) => {
                    x = &y * &z;
                    mx = &my * &z;
                    (z, values)
                }
                None => {
                    // Orthonormal columns Q spanning Y (Householder QR keeps the small
                    // components to their own relative accuracy), then Rayleigh-Ritz on
                    // (QᵀKQ, QᵀMQ) with K applied to Q.
                    let q = y.clone().qr().q();
                    let mq = mul_m(&q);
                    let kq = mul_k(&q);
                    let kr = q.transpose() * kq;
                    let mr = q.transpose() * &mq;
                    let kr = (&kr + kr.transpose()) * 0.5;
                    let mr = (&mr + mr.transpose()) * 0.5;
                    let (z, values) = ritz(&kr, &mr).unwrap_or_else(|| ritz_independent(&kr, &mr));
                    x = &q * &z;
                    mx = &mq * &z;
                    (z, values)
                }
            };
            if values.len() < count {
                return Err(failure("trial vectors became dependent".into()));
            }
            if z.ncols() < width {
                // Refill the trial space with fresh vectors.
                let kept = z.ncols();
                let mut fresh = DMatrix::<f64>::from_fn(n, width - kept, |_, _| next());
                self.constrain(&mut fresh);
                deflate(&mut fresh);
                let m_fresh = mul_m(&fresh);
                x = DMatrix::from_fn(n, width, |r, c| {
                    if c < kept {
                        x[(r, c)]
                    } else {
                        fresh[(r, c - kept)]
                    }
                });
                mx = DMatrix::from_fn(n, width, |r, c| {
                    if c < kept {
                        mx[(r, c)]
                    } else {
                        m_fresh[(r, c - kept)]
                    }
                });
            }
            let theta: Vec<f64> = values.into_iter().take(count).collect();
            let change = theta
                .iter()
                .zip(&previous)
                .map(|(t, p)| ((t - p) / t).abs())
                .fold(0.0_f64, f64::max);
            previous = theta;
            settled = if change < 1e-11 { settled + 1 } else { 0 };
            // The inverse-iteration residual ‖K x − λ M x‖ / ‖K x‖ of every wanted vector
            // decides: below 1e-10 the Rayleigh quotients are exact to rounding; Ritz values
            // that stop moving (three iterations below 1e-11), or a residual that stops
            // falling (five iterations without halving, below 1e-6), are at the floor of
            // the working coordinates' rounding (global ones lose digits: see src/arm).
            let (mut pairs, residual) = self.ritz_pairs(&x, &mx, count);
            residuals.push(residual);
            let k = residuals.len();
            let stalled = k > 5 && residual > 0.5 * residuals[k - 6];
            if residual < 1e-10 || settled >= 3 || (stalled && residual < 1e-6) {
                pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
                return Ok(ArmModes {
                    eigenvalues: pairs.iter().map(|p| p.0).collect(),
                    shapes: pairs.into_iter().map(|p| p.1).collect(),
                });
            }
        }
        Err(failure(
            "the subspace iteration did not settle in 500 iterations".into(),
        ))
    }

    /// The dense inverse form: with K = L Lᵀ, the largest eigenvalues μ of L⁻¹ M L⁻ᵀ are
    /// 1/λ of the lowest modes, φ = L⁻ᵀ y; λ is then the Rayleigh quotient of φ.
    fn lowest_modes_dense(&self, count: usize) -> Result<ArmModes> {
        let failure = |reason: &str| Error::Numerical {
            routine: "arm eigensolver",
            reason: reason.to_string(),
        };
        // Columns of the moving coordinates only (every coordinate but rigid bodies').
        let free = self.free_coordinates();
        let basis =
            DMatrix::<f64>::from_fn(
                self.n,
                free.len(),
                |r, c| {
                    if free[c] == r {
                        1.0
                    } else {
                        0.0
                    }
                },
            );
        let n = free.len();
        let (stiffness, mass) = (
            basis.transpose() * self.stiffness_times(&basis),
            basis.transpose() * self.mass_times(&basis),
        );
        let k = (&stiffness + stiffness.transpose()) * 0.5;
        let chol = nalgebra::Cholesky::new(k.clone()).ok_or_else(|| Error::Singular {
            reason: "the arm's stiffness is not positive definite: a mechanism (a joint or \
                     base without stiffness) is not modelled"
                .to_string(),
        })?;
        let l = chol.l();
        let li = l
            .clone()
            .solve_lower_triangular(&DMatrix::identity(n, n))
            .ok_or_else(|| failure("the Cholesky factor is singular"))?;
        let a = &li * &mass * li.transpose();
        let a = (&a + a.transpose()) * 0.5;
        let eig = nalgebra::SymmetricEigen::new(a);
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by(|&i, &j| eig.eigenvalues[j].total_cmp(&eig.eigenvalues[i]));
        let mut pairs: Vec<(f64, Vec<f64>)> = Vec::with_capacity(count);
        for &i in order.iter().take(count) {
            let y: DVector<f64> = eig.eigenvectors.column(i).into_owned();
            let phi = li.transpose() * y;
            let m = (phi.transpose() * &mass * &phi)[(0, 0)];
            if !(m.is_finite() && m > 0.0) {
                return Err(failure("a mode has no kinetic energy"));
            }
            let phi = phi / m.sqrt();
            let lambda = (phi.transpose() * &k * &phi)[(0, 0)];
            pairs.push((lambda, (&basis * phi).iter().copied().collect()));
        }
        pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
        Ok(ArmModes {
            eigenvalues: pairs.iter().map(|p| p.0).collect(),
            shapes: pairs.into_iter().map(|p| p.1).collect(),
        })
    }
}

/// Entries merged to one per position, column by column: duplicates summed in the order
/// they were given (deterministic), exact zeros dropped.
pub(crate) fn merged(mut entries: Vec<(usize, usize, f64)>) -> Vec<(usize, usize, f64)> {
    // A stable sort keeps the order of each position's contributions.
    entries.sort_by_key(|&(r, c, _)| (c, r));
    let mut out: Vec<(usize, usize, f64)> = Vec::with_capacity(entries.len() / 2);
    for (r, c, v) in entries {
        match out.last_mut() {
            Some(last) if last.0 == r && last.1 == c => last.2 += v,
            _ => out.push((r, c, v)),
        }
    }
    out.retain(|e| e.2 != 0.0);
    out
}

/// The product of an entry list with the columns of `x`.
fn entries_times(entries: &[(usize, usize, f64)], x: &DMatrix<f64>) -> DMatrix<f64> {
    let mut y = DMatrix::<f64>::zeros(x.nrows(), x.ncols());
    for &(r, c, v) in entries {
        for j in 0..x.ncols() {
            y[(r, j)] += v * x[(c, j)];
        }
    }
    y
}

/// The dense matrix of an entry list.
pub(crate) fn dense(n: usize, entries: &[(usize, usize, f64)]) -> DMatrix<f64> {
    let mut a = DMatrix::<f64>::zeros(n, n);
    for &(r, c, v) in entries {
        a[(r, c)] += v;
    }
    a
}

/// Ritz pairs of the small pencil (Kr, Mr) by Mr = L Lᵀ: Z (columns M-orthonormal, by
/// ascending value) and the values; None if Mr is not positive definite.
fn ritz(kr: &DMatrix<f64>, mr: &DMatrix<f64>) -> Option<(DMatrix<f64>, Vec<f64>)> {
    let width = kr.nrows();
    let chol = nalgebra::Cholesky::new(mr.clone())?;
    let li = chol
        .l()
        .solve_lower_triangular(&DMatrix::identity(width, width))?;
    let a = &li * kr * li.transpose();
    let eig = nalgebra::SymmetricEigen::new((&a + a.transpose()) * 0.5);
    let mut order: Vec<usize> = (0..width).collect();
    order.sort_by(|&i, &j| eig.eigenvalues[i].total_cmp(&eig.eigenvalues[j]));
    let z = DMatrix::<f64>::from_fn(width, width, |r, c| {
        (li.transpose() * eig.eigenvectors.column(order[c]))[r]
    });
    Some((z, order.iter().map(|&i| eig.eigenvalues[i]).collect()))
}

/// Ritz pairs on the part of the trial space that Mr resolves: with Mr = V D Vᵀ, the
/// directions with D above 1e-12 max D, scaled by D^(−1/2). Fewer columns than Mr.
fn ritz_independent(kr: &DMatrix<f64>, mr: &DMatrix<f64>) -> (DMatrix<f64>, Vec<f64>) {
    let e = nalgebra::SymmetricEigen::new(mr.clone());
    let top = e.eigenvalues.iter().copied().fold(0.0_f64, f64::max);
    let kept: Vec<usize> = (0..mr.nrows())
        .filter(|&i| e.eigenvalues[i] > 1e-12 * top)
        .collect();
    if kept.is_empty() {
        // Nothing resolved (a trial space of zeros, or values that overflowed): no pairs,
        // which the caller reports.
        return (DMatrix::zeros(mr.nrows(), 0), Vec::new());
    }
    let b = DMatrix::<f64>::from_fn(mr.nrows(), kept.len(), |r, c| {
        e.eigenvectors[(r, kept[c])] / e.eigenvalues[kept[c]].sqrt()
    });
    let a = b.transpose() * kr * &b;
    let eig = nalgebra::SymmetricEigen::new((&a + a.transpose()) * 0.5);
    let mut order: Vec<usize> = (0..kept.len()).collect();
    order.sort_by(|&i, &j| eig.eigenvalues[i].total_cmp(&eig.eigenvalues[j]));
    let z = DMatrix::<f64>::from_fn(mr.nrows(), kept.len(), |r, c| {
        (&b * eig.eigenvectors.column(order[c]))[r]
    });
    (z, order.iter().map(|&i| eig.eigenvalues[i]).collect())
}

/// y = M q for an entry list (duplicates merged).
fn entries_mul(entries: &[(usize, usize, f64)], q: &[f64], y: &mut [f64]) {
    y.iter_mut().for_each(|v| *v = 0.0);
    for &(r, c, v) in entries {
        y[r] += v * q[c];
    }
}

/// The arm in the one modal solver's terms: its rigid-body modes are the free hubs' and
/// joints' coordinates, its held directions the rigid bodies' coordinates.
impl crate::analysis::modal::ChainPencil for Pencil {
    fn n_dofs(&self) -> usize {
        self.n
    }
    fn rigid_chain_dofs(&self) -> &[usize] {
        &self.held
    }
    fn held_directions(&self) -> usize {
        self.fixed.len()
    }
    fn project_onto_supports(&self, c: &mut [f64]) {
        self.fixed.iter().for_each(|&d| c[d] = 0.0);
    }
    fn chain_stiffness_solve_in_place(&self, c: &mut [f64]) {
        self.chain.solve_in_place(c);
    }
    fn chain_stiffness_mul(&self, c: &[f64], y: &mut [f64]) {
        y.copy_from_slice(&self.chain.stiffness_times(c));
    }
    fn chain_mass_mul_with(&self, c: &[f64], y: &mut [f64], scratch: &mut [f64]) {
        let (q, f) = scratch.split_at_mut(self.n);
        self.chain.to_nodal_into(c, q);
        entries_mul(&self.mass, q, f);
        self.chain.to_chain_forces_in(f, y);
    }
    fn chain_mass_mul_rows(&self, x: &[f64], y: &mut [f64], width: usize, scratch: &mut [f64]) {
        // Column by column through the chain recursions, all columns at once through M (each
        // entry loaded once for every column).
        let n = self.n;
        let (q, f) = scratch.split_at_mut(n * width);
        let mut column = vec![0.0; n];
        let mut nodal = vec![0.0; n];
        for j in 0..width {
            for i in 0..n {
                column[i] = x[i * width + j];
            }
            self.chain.to_nodal_into(&column, &mut nodal);
            for i in 0..n {
                q[i * width + j] = nodal[i];
            }
        }
        f.iter_mut().for_each(|v| *v = 0.0);
        for &(r, c, v) in &self.mass {
            let (row, col) = (
                &mut f[r * width..(r + 1) * width],
                &q[c * width..(c + 1) * width],
            );
            for (a, b) in row.iter_mut().zip(col) {
                *a += v * b;
            }
        }
        for j in 0..width {
            for i in 0..n {
                column[i] = f[i * width + j];
            }
            self.chain.to_chain_forces_in(&mut column, &mut nodal);
            for i in 0..n {
                y[i * width + j] = nodal[i];
            }
        }
    }
    fn chain_stiffness_energy2(&self, c: &[f64]) -> f64 {
        self.chain.strain_energy2(c)
    }
    fn chain_mass_energy2(&self, c: &[f64]) -> f64 {
        let q = self.chain.to_nodal(c);
        self.mass.iter().map(|&(r, k, v)| q[r] * v * q[k]).sum()
    }
    fn chain_to_nodal(&self, c: &[f64], q: &mut [f64]) {
        self.chain.to_nodal_into(c, q);
    }
}
