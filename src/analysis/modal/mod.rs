//! Lowest natural frequencies and mass-normalised mode shapes: K φ = λ M φ, λ = ω².
//!
//! # Method
//! Subspace iteration on the inverse problem M φ = (1/λ) K φ: with p trial vectors X,
//!
//! 1. `Y = K⁺ M X` — one sparse Cholesky solve per vector, K⁺ being the inverse of K over
//!    the free DOFs (rigid-body modes grounded), followed by an M-orthogonal projection that
//!    removes the rigid-body modes;
//! 2. the Rayleigh-Ritz problem in span(Y): `(Yᵀ M X) z = θ (Yᵀ M Y) z` — note that
//!    `Yᵀ K Y = Yᵀ M X`, so K is never multiplied, only solved with;
//! 3. `X ← Y Z`, repeated until every wanted Ritz pair has an inverse-iteration residual
//!    `‖θ K⁺ M x − x‖_M` below the tolerance.
//!
//! Working with K⁻¹ M keeps the lowest modes at the top of the spectrum of the iteration
//! operator, where rounding is relative to them; reducing through a Cholesky factor of M
//! would measure their error against the highest eigenvalue instead (ε·λ_max/λ₁, which is
//! 1e-8 at 20 elements). Each eigenvalue is finally taken as the Rayleigh quotient
//! `Σ_e u_eᵀ K_e u_e / Σ_e u_eᵀ M_e u_e` assembled from element energies, a sum of
//! non-negative terms that keeps relative accuracy however ill-conditioned K is.
//!
//! Rigid-body modes (a free hub) are known exactly from the model; they are reported with
//! eigenvalue exactly 0 and never enter the iteration, so mode counting cannot be upset by
//! a near-zero eigenvalue of rounding size.

use crate::error::{Error, Result};
use crate::fem::System;
use crate::linalg::{axpy, dot};
use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, Par};
use nalgebra::DMatrix;

mod dense;
mod lanczos;
mod pencil;
pub use pencil::ChainPencil;

/// How a cold start (no warm-start subspace) begins.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum EigenMethod {
    /// By size: Lanczos from [`LANCZOS_MIN_DOFS`] elastic DOFs, random vectors below
    /// (a warm start is always used as given).
    #[default]
    Auto,
    /// Subspace iteration from pseudo-random vectors.
    Subspace,
    /// Shift-invert Lanczos for the start of the subspace iteration (see `lanczos.rs`).
    Lanczos,
}

/// From this many elastic DOFs a cold start runs Lanczos. Measured (`benches/modal.rs`,
/// lowest 3 cantilever modes, medians of one run): Lanczos, its pairs accepted, takes
/// 0.65×, 0.57×, 0.58× and 0.69× the subspace iteration's time at 20, 200, 2000 and
/// 20 000 elements (32.4 ms against 47.2 ms at 20 000), the eigenvalues agreeing to
/// 6e-15. Below this size the subspace iteration stays the default all the same: the
/// committed results were made with it, and switching moves optimisation paths by an
/// iteration here and there (the optima agree to 1e-9).
pub const LANCZOS_MIN_DOFS: usize = 1000;

/// Controls of the eigen solver.
#[derive(Clone, Copy, Debug)]
pub struct ModalSettings {
    /// Stop when every wanted mode has an inverse-iteration residual ‖θ K⁺Mx − x‖_M
    /// below this (the eigenvalue error is of the order of its square).
    pub tolerance: f64,
    pub max_iterations: usize,
    /// The solver of a cold start.
    pub method: EigenMethod,
}

impl Default for ModalSettings {
    fn default() -> Self {
        ModalSettings {
            tolerance: 1e-11,
            max_iterations: 300,
            method: EigenMethod::Auto,
        }
    }
}

/// Natural modes of a system, rigid-body modes first.
#[derive(Clone, Debug)]
pub struct Modes {
    /// Eigenvalues λ = ω² in rad²/s², ascending; exactly 0 for rigid-body modes.
    pub eigenvalues: Vec<f64>,
    /// Mode shapes over all DOFs (nodal coordinates), each with φᵀ M φ = 1.
    pub shapes: Vec<Vec<f64>>,
    /// The same shapes in chain coordinates (see [`crate::fem::chain`]), where element
    /// strain energies and their design derivatives are free of cancellation.
    pub chain_shapes: Vec<Vec<f64>>,
    /// How many of the leading modes are rigid-body modes.
    pub rigid_body_modes: usize,
    /// Subspace iterations used (Lanczos steps where Lanczos' pairs were accepted).
    pub iterations: usize,
    /// The final trial subspace (chain coordinates): a warm start for a nearby design.
    pub subspace: Vec<Vec<f64>>,
}

impl Modes {
    /// Natural frequencies in Hz of all modes (rigid ones at 0).
    pub fn frequencies_hz(&self) -> Vec<f64> {
        self.eigenvalues
            .iter()
            .map(|&l| l.max(0.0).sqrt() / (2.0 * std::f64::consts::PI))
            .collect()
    }

    /// Natural frequencies in Hz of the elastic modes only: the first entry is the
    /// fundamental beam frequency of a cantilever or the system frequency of a free hub.
    pub fn elastic_frequencies_hz(&self) -> Vec<f64> {
        self.frequencies_hz()[self.rigid_body_modes..].to_vec()
    }

    /// Eigenvalues of the elastic modes.
    pub fn elastic_eigenvalues(&self) -> &[f64] {
        &self.eigenvalues[self.rigid_body_modes..]
    }

    /// Shapes of the elastic modes.
    pub fn elastic_shapes(&self) -> &[Vec<f64>] {
        &self.shapes[self.rigid_body_modes..]
    }
}

/// The rigid-body modes and the lowest `count` elastic modes of `system`.
pub fn solve_modes(system: &System, count: usize, settings: &ModalSettings) -> Result<Modes> {
    solve_modes_from(system, count, settings, None)
}

/// As [`solve_modes`], starting the subspace iteration from `start` (typically
/// [`Modes::subspace`] of a nearby design), which saves most iterations inside an
/// optimisation loop. The start only changes how fast the iteration converges.
pub fn solve_modes_from(
    system: &System,
    count: usize,
    settings: &ModalSettings,
    start: Option<&[Vec<f64>]>,
) -> Result<Modes> {
    solve_pencil_modes(system, count, settings, start)
}

/// The rigid-body modes and the lowest `count` elastic modes of any model in chain
/// coordinates (a link's [`System`], an arm's pencil), optionally from the start subspace
/// `start`: the one modal solver of linkopt.
pub fn solve_pencil_modes<P: ChainPencil + ?Sized>(
    system: &P,
    count: usize,
    settings: &ModalSettings,
    start: Option<&[Vec<f64>]>,
) -> Result<Modes> {
    let n = system.n_dofs();
    let rigid = mass_orthonormal_rigid_modes(system);
    // Rigid-body modes and held tip directions take DOFs from the elastic spectrum.
    let r = rigid.len() + system.held_directions();
    check_mode_count(count, n - r)?;
    let m_rigid: Vec<Vec<f64>> = rigid.iter().map(|v| chain_mass(system, v)).collect();
    if uses_dense_solver(count, n - r) {
        let found = dense::lowest_modes(system, count, &rigid, &m_rigid)?;
        return finish(system, found, &rigid);
    }
    let lanczos = start.is_none()
        && match settings.method {
            EigenMethod::Auto => n - r >= LANCZOS_MIN_DOFS,
            EigenMethod::Subspace => false,
            EigenMethod::Lanczos => true,
        };
    // Lanczos pairs whose true residual passes the tolerance are the answer; otherwise
    // they start the subspace iteration (see `lanczos.rs`), which starts cold should
    // Lanczos fail.
    let accelerated = if lanczos {
        lanczos::lanczos(system, count, settings, &rigid, &m_rigid).ok()
    } else {
        None
    };
    if let Some((found, residual)) = &accelerated {
        if *residual <= settings.tolerance {
            return finish(system, found.clone(), &rigid);
        }
    }
    let start = accelerated
        .as_ref()
        .map_or(start, |(f, _)| Some(f.subspace.as_slice()));
    let found = subspace_iteration(system, count, settings, start, &rigid, &m_rigid);
    match found {
        Ok(found) => finish(system, found, &rigid),
        // Where the iteration cannot settle (a spectrum of extreme spread), the dense
        // solver of a model this size is the reliable answer.
        Err(Error::Numerical { .. }) if n - r <= DENSE_MAX_DOFS => {
            let mut found = dense::lowest_modes(system, count, &rigid, &m_rigid)?;
            found.iterations += settings.max_iterations;
            finish(system, found, &rigid)
        }
        Err(e) => Err(e),
    }
}

/// Largest model (elastic DOFs) solved by the dense eigensolver: O(n³) work, 3000 DOFs
/// take a few seconds.
pub const DENSE_MAX_DOFS: usize = 3000;

/// Trial vectors of the subspace iteration for `count` wanted modes. Mode k converges like
/// (λ_k/λ_{p+1}) per iteration; for beams (λ ∝ k⁴) p = 2k is ample.
fn subspace_width(count: usize) -> usize {
    (2 * count).max(count + 4)
}

/// Whether `count` modes of a model with `elastic_dofs` elastic DOFs go to the dense
/// solver: when the subspace would span (nearly) the whole space anyway.
fn uses_dense_solver(count: usize, elastic_dofs: usize) -> bool {
    subspace_width(count) >= elastic_dofs
}

/// The most elastic modes [`solve_modes`] computes for a model with `elastic_dofs`
/// elastic DOFs: all of them up to [`DENSE_MAX_DOFS`], else as many as the subspace
/// iteration takes.
pub fn max_mode_count(elastic_dofs: usize) -> usize {
    if elastic_dofs <= DENSE_MAX_DOFS {
        elastic_dofs
    } else {
        (elastic_dofs - 1) / 2
    }
}

/// Check a mode count against [`max_mode_count`]: the one rule that problem validation
/// and the solver share.
pub fn check_mode_count(count: usize, elastic_dofs: usize) -> Result<()> {
    if count == 0 {
        return Err(Error::invalid("modes", "must ask for at least one mode"));
    }
    let max = max_mode_count(elastic_dofs);
    if count > max {
        let why = if count <= elastic_dofs {
            format!(
                "; more than half of a model's spectrum needs the dense eigensolver, used up to {DENSE_MAX_DOFS} DOFs"
            )
        } else {
            " (add elements)".to_string()
        };
        return Err(Error::invalid(
            "modes",
            format!("asks for {count} elastic modes but a model with {elastic_dofs} elastic DOFs gives at most {max}{why}"),
        ));
    }
    Ok(())
}

/// What an eigensolver hands to [`finish`].
#[derive(Clone)]
struct Found {
    /// Chain vectors of the wanted elastic modes (any scale).
    vectors: Vec<Vec<f64>>,
    iterations: usize,
    /// The final trial subspace, for warm starts.
    subspace: Vec<Vec<f64>>,
}

/// Subspace iteration: the chain vectors of the `count` wanted modes.
fn subspace_iteration<P: ChainPencil + ?Sized>(
    system: &P,
    count: usize,
    settings: &ModalSettings,
    start: Option<&[Vec<f64>]>,
    rigid: &[Vec<f64>],
    m_rigid: &[Vec<f64>],
) -> Result<Found> {
    let n = system.n_dofs();
    let r = rigid.len() + system.held_directions();
    let p = subspace_width(count).min(n - r);

    // Deterministic, well-spread start vectors.
    let mut seed = crate::linalg::XorShift::from_state(0x9E37_79B9_7F4A_7C15);
    let mut x = Mat::<f64>::from_fn(n, p, |_, _| seed.centred());
    if let Some(start) = start {
        for (c, v) in start.iter().take(p).enumerate() {
            if v.len() == n && v.iter().all(|a| a.is_finite()) {
                x.col_as_slice_mut(c).copy_from_slice(v);
            }
        }
    }
    for c in 0..p {
        system.project_onto_supports(x.col_as_slice_mut(c));
        remove_rigid(x.col_as_slice_mut(c), rigid, m_rigid);
    }

    let mut theta: Vec<f64> = vec![f64::INFINITY; p];
    let mut mx = Mat::<f64>::zeros(n, p);
    let mut b = Mat::<f64>::zeros(n, p);
    let mut y = Mat::<f64>::zeros(n, p);
    let mut my = Mat::<f64>::zeros(n, p);
    let mut d = vec![0.0; n];
    let mut md = vec![0.0; n];
    let mut block = BlockBuffers::new(n, p);
    block.mass_mul(system, &x, &mut mx);
    let mut iterations = 0;
    let mut residuals: Vec<f64> = Vec::new();
    // The wanted Ritz values of the last three iterations.
    let mut ritz_history: Vec<Vec<f64>> = Vec::new();
    loop {
        iterations += 1;
        for c in 0..p {
            // B = M X in the range of K (no load on the rigid-body coordinates), then
            // Y = K⁺ B, M-orthogonal to the rigid-body modes.
            let bc = b.col_as_slice_mut(c);
            bc.copy_from_slice(mx.col_as_slice(c));
            for (v, mv) in rigid.iter().zip(m_rigid) {
                axpy(-dot(v, bc), mv, bc);
            }
            let yc = y.col_as_slice_mut(c);
            yc.copy_from_slice(b.col_as_slice(c));
            system.chain_stiffness_solve_in_place(yc);
            remove_rigid(yc, rigid, m_rigid);
        }
        block.mass_mul(system, &y, &mut my);
        // Residuals of the current Ritz pairs: ‖θ y − x‖_M for the wanted modes, with
        // M(θy − x) = θ·My − Mx from products already at hand. The residual has a
        // rounding floor that grows with the conditioning of the design (about 1e-11 for
        // a link with a near-hinge); once it stops falling below 1e-7 the pairs are as
        // accurate as the arithmetic allows.
        let converged = iterations > 1 && {
            let mut worst: f64 = 0.0;
            for c in 0..count {
                let (yc, xc) = (y.col_as_slice(c), x.col_as_slice(c));
                let (myc, mxc) = (my.col_as_slice(c), mx.col_as_slice(c));
                for i in 0..n {
                    d[i] = theta[c] * yc[i] - xc[i];
                    md[i] = theta[c] * myc[i] - mxc[i];
                }
                worst = worst.max(dot(&d, &md).max(0.0).sqrt());
            }
            residuals.push(worst);
            let k = residuals.len();
            let stalled = k > 4 && worst > 0.5 * residuals[k - 4];
            // A spectrum of extreme spread (a payload 1e4 times the link's mass) puts the
            // residual's floor higher, at 1e-5 and above, while the Ritz values agree to
            // the last digits: then the residual measures rounding, not error.
            let settled = ritz_history.len() >= 3
                && (0..count).all(|c| {
                    ritz_history
                        .iter()
                        .all(|t: &Vec<f64>| (t[c] - theta[c]).abs() <= 1e-12 * theta[c].abs())
                });
            worst <= settings.tolerance || (stalled && (worst < 1e-7 || settled))
        };
        if iterations > 1 {
            if ritz_history.len() == 3 {
                ritz_history.remove(0);
            }
            ritz_history.push(theta[..count].to_vec());
        }
        // Rayleigh-Ritz in span(Y): Yᵀ K Y = Yᵀ B and Yᵀ M Y. Once X holds approximate
        // eigenvectors, Y's columns are nearly M-orthogonal and only differ in scale, so a
        // diagonal scaling makes Yᵀ M Y close to I. From random starts (the first
        // iteration) they all lean towards the first mode instead; then Y is
        // M-orthonormalised explicitly first.
        let mut ritz_pair = scaled_ritz(&y, &b, &my)?;
        if ritz_pair.is_none() {
            orthonormalise(system, &mut y, &mut b, &mut my, rigid, m_rigid, &mut seed)?;
            ritz_pair = scaled_ritz(&y, &b, &my)?;
        }
        let (values, z) = ritz_pair.ok_or_else(|| Error::Numerical {
            routine: "subspace iteration",
            reason: "trial vectors stayed linearly dependent".to_string(),
        })?;
        // X ← Y Z and M X = (M Y) Z.
        matmul(
            x.as_mut(),
            Accum::Replace,
            y.as_ref(),
            z.as_ref(),
            1.0,
            Par::Seq,
        );
        matmul(
            mx.as_mut(),
            Accum::Replace,
            my.as_ref(),
            z.as_ref(),
            1.0,
            Par::Seq,
        );
        theta = values;
        if converged {
            break;
        }
        if iterations >= settings.max_iterations {
            return Err(Error::Numerical {
                routine: "subspace iteration",
                reason: format!(
                    "no convergence to {:e} in {} iterations",
                    settings.tolerance, settings.max_iterations
                ),
            });
        }
    }

    Ok(Found {
        vectors: (0..count).map(|c| x.col_as_slice(c).to_vec()).collect(),
        iterations,
        subspace: (0..p).map(|c| x.col_as_slice(c).to_vec()).collect(),
    })
}

/// The modes from converged chain vectors of the elastic modes: eigenvalues as
/// Rayleigh quotients of element energies, shapes M-normalised, in nodal coordinates.
fn finish<P: ChainPencil + ?Sized>(system: &P, found: Found, rigid: &[Vec<f64>]) -> Result<Modes> {
    let Found {
        vectors,
        iterations,
        subspace,
    } = found;
    let r = rigid.len();
    let mut elastic: Vec<(f64, Vec<f64>, Vec<f64>)> = Vec::with_capacity(vectors.len());
    for mut c in vectors {
        // On the held directions' null space to rounding of the vector itself: the
        // Rayleigh quotient is only stationary there, so a violation left over from the
        // solves (rounding of their larger intermediate terms) would enter λ to first
        // order.
        system.project_onto_supports(&mut c);
        let s = 1.0 / system.chain_mass_energy2(&c).sqrt();
        c.iter_mut().for_each(|a| *a *= s);
        let lambda = system.chain_stiffness_energy2(&c) / system.chain_mass_energy2(&c);
        if !lambda.is_finite() {
            return Err(Error::Numerical {
                routine: "subspace iteration",
                reason: format!("non-finite eigenvalue {lambda}"),
            });
        }
        let (q, c) = to_nodal(system, c);
        elastic.push((lambda, q, c));
    }
    elastic.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut eigenvalues = vec![0.0; r];
    let (mut shapes, mut chain_shapes): (Vec<_>, Vec<_>) =
        rigid.iter().map(|c| to_nodal(system, c.clone())).unzip();
    for (l, q, c) in elastic {
        eigenvalues.push(l);
        shapes.push(q);
        chain_shapes.push(c);
    }
    Ok(Modes {
        eigenvalues,
        shapes,
        chain_shapes,
        rigid_body_modes: r,
        iterations,
        subspace,
    })
}

/// Modal assurance criterion (aᵀMb)² / ((aᵀMa)(bᵀMb)) of two shapes in nodal
/// coordinates of `system`: 1 for the same shape, 0 for M-orthogonal ones.
pub fn mac(system: &System, a: &[f64], b: &[f64]) -> f64 {
    let mut mb = vec![0.0; b.len()];
    system.mass_mul(b, &mut mb);
    let mut ma = vec![0.0; a.len()];
    system.mass_mul(a, &mut ma);
    let ab: f64 = a.iter().zip(&mb).map(|(x, y)| x * y).sum();
    let aa: f64 = a.iter().zip(&ma).map(|(x, y)| x * y).sum();
    let bb: f64 = b.iter().zip(&mb).map(|(x, y)| x * y).sum();
    ab * ab / (aa * bb)
}

/// Ritz values and coefficients from span(Y) with `kx = K Y` and `my = M Y`, after scaling
/// Y's columns to unit M-norm. `None` when the scaled Gram matrix is too ill-conditioned
/// for its Cholesky factor to be trusted (condition above ~1e8).
fn scaled_ritz(y: &Mat<f64>, ky: &Mat<f64>, my: &Mat<f64>) -> Result<Option<(Vec<f64>, Mat<f64>)>> {
    let p = y.ncols();
    let gram = transpose_times(y, my);
    let stiff = transpose_times(y, ky);
    let mut scale = vec![0.0; p];
    for (c, s) in scale.iter_mut().enumerate() {
        let g = gram[(c, c)];
        if !(g.is_finite() && g > 0.0) {
            return Err(Error::Numerical {
                routine: "subspace iteration",
                reason: format!("trial vector {c} collapsed (M-norm² = {g})"),
            });
        }
        *s = 1.0 / g.sqrt();
    }
    let sym =
        |m: &Mat<f64>, i: usize, j: usize| 0.5 * (m[(i, j)] + m[(j, i)]) * scale[i] * scale[j];
    let a = DMatrix::from_fn(p, p, |i, j| sym(&stiff, i, j));
    let b = DMatrix::from_fn(p, p, |i, j| sym(&gram, i, j));
    let chol = match nalgebra::Cholesky::new(b) {
        Some(c) => c,
        None => return Ok(None),
    };
    let l = chol.l();
    if l.diagonal().min() < 1e-4 {
        return Ok(None);
    }
    let l_inv = match l.solve_lower_triangular(&DMatrix::identity(p, p)) {
        Some(m) => m,
        None => return Ok(None),
    };
    let c = &l_inv * a * l_inv.transpose();
    let c = (&c + c.transpose()) * 0.5;
    let eig = nalgebra::SymmetricEigen::new(c);
    let mut order: Vec<usize> = (0..p).collect();
    order.sort_by(|&i, &j| eig.eigenvalues[i].total_cmp(&eig.eigenvalues[j]));
    let values = order.iter().map(|&i| eig.eigenvalues[i]).collect();
    let v = DMatrix::from_fn(p, p, |i, j| eig.eigenvectors[(i, order[j])]);
    let z = l_inv.transpose() * v;
    Ok(Some((
        values,
        Mat::from_fn(p, p, |i, j| z[(i, j)] * scale[i]),
    )))
}

/// Aᵀ B, sequentially (the result must not depend on the thread count).
fn transpose_times(a: &Mat<f64>, b: &Mat<f64>) -> Mat<f64> {
    let mut out = Mat::<f64>::zeros(a.ncols(), b.ncols());
    matmul(
        out.as_mut(),
        Accum::Replace,
        a.transpose(),
        b.as_ref(),
        1.0,
        Par::Seq,
    );
    out
}

/// Row-major buffers for multiplying all trial vectors by M_c at once.
struct BlockBuffers {
    width: usize,
    rows_in: Vec<f64>,
    rows_out: Vec<f64>,
    scratch: Vec<f64>,
}

impl BlockBuffers {
    fn new(n: usize, width: usize) -> Self {
        BlockBuffers {
            width,
            rows_in: vec![0.0; n * width],
            rows_out: vec![0.0; n * width],
            scratch: vec![0.0; 2 * n * width],
        }
    }

    /// out = M_c a for column-major n × width matrices.
    fn mass_mul<P: ChainPencil + ?Sized>(&mut self, system: &P, a: &Mat<f64>, out: &mut Mat<f64>) {
        let w = self.width;
        for c in 0..w {
            for (i, v) in a.col_as_slice(c).iter().enumerate() {
                self.rows_in[i * w + c] = *v;
            }
        }
        system.chain_mass_mul_rows(&self.rows_in, &mut self.rows_out, w, &mut self.scratch);
        for c in 0..w {
            for (i, v) in out.col_as_slice_mut(c).iter_mut().enumerate() {
                *v = self.rows_out[i * w + c];
            }
        }
    }
}

/// M-orthonormalise Y by modified Gram-Schmidt, twice, recomputing K y and M y of every
/// column from the finished vector rather than carrying them through the column
/// operations: where the columns all lean towards one mode (a heavy payload makes the
/// first mode dominate every trial vector by a factor λ₂/λ₁ of 10⁸), carried products
/// keep that dominant part's rounding and the orthogonalised remainder is lost. A column
/// with no direction of its own left is replaced by a fresh pseudo-random one.
fn orthonormalise<P: ChainPencil + ?Sized>(
    system: &P,
    y: &mut Mat<f64>,
    ky: &mut Mat<f64>,
    my: &mut Mat<f64>,
    rigid: &[Vec<f64>],
    m_rigid: &[Vec<f64>],
    seed: &mut crate::linalg::XorShift,
) -> Result<()> {
    let p = y.ncols();
    // Against the finished columns k < c, whose M y_k is exact to rounding.
    let project_out = |y: &mut Mat<f64>, my: &Mat<f64>, c: usize| {
        for _pass in 0..2 {
            for k in 0..c {
                let a = dot(my.col_as_slice(k), y.col_as_slice(c));
                let (src, dst) = two_columns(y, k, c);
                axpy(-a, src, dst);
            }
        }
    };
    let scale_of = |y: &Mat<f64>, c: usize| -> f64 {
        y.col_as_slice(c)
            .iter()
            .fold(0.0_f64, |m, v| m.max(v.abs()))
    };
    for c in 0..p {
        let before = scale_of(y, c);
        project_out(y, my, c);
        remove_rigid(y.col_as_slice_mut(c), rigid, m_rigid);
        let left = scale_of(y, c);
        if !(before.is_finite() && left.is_finite()) {
            return Err(Error::Numerical {
                routine: "subspace iteration",
                reason: format!("trial vector {c} is not finite"),
            });
        }
        // Nothing of its own left: less than rounding of what was projected away.
        if left <= 1e-13 * before || left == 0.0 {
            let col = y.col_as_slice_mut(c);
            col.iter_mut().for_each(|v| *v = seed.centred());
            system.project_onto_supports(col);
            remove_rigid(col, rigid, m_rigid);
            project_out(y, my, c);
            remove_rigid(y.col_as_slice_mut(c), rigid, m_rigid);
        }
        system.chain_mass_mul(y.col_as_slice(c), my.col_as_slice_mut(c));
        let norm2 = dot(y.col_as_slice(c), my.col_as_slice(c));
        if !(norm2.is_finite() && norm2 > 0.0) {
            return Err(Error::Numerical {
                routine: "subspace iteration",
                reason: format!("trial vector {c} collapsed (M-norm² = {norm2})"),
            });
        }
        let s = 1.0 / norm2.sqrt();
        for m in [&mut *y, &mut *my] {
            m.col_as_slice_mut(c).iter_mut().for_each(|v| *v *= s);
        }
        system.chain_stiffness_mul(y.col_as_slice(c), ky.col_as_slice_mut(c));
    }
    Ok(())
}

/// Column k (read) and column c (write) of `m`, k ≠ c.
fn two_columns(m: &mut Mat<f64>, k: usize, c: usize) -> (&[f64], &mut [f64]) {
    let (src, dst) = m.as_mut().two_cols_mut(k, c);
    let contiguous = "columns of an owned matrix are contiguous";
    (
        src.try_as_col_major_mut().expect(contiguous).as_slice_mut(),
        dst.try_as_col_major_mut().expect(contiguous).as_slice_mut(),
    )
}

/// Nodal coordinates of chain vector `c`, with the sign of both fixed so that the nodal
/// entry of largest magnitude is positive.
fn to_nodal<P: ChainPencil + ?Sized>(system: &P, mut c: Vec<f64>) -> (Vec<f64>, Vec<f64>) {
    let mut q = vec![0.0; c.len()];
    system.chain_to_nodal(&c, &mut q);
    let big = q
        .iter()
        .fold(0.0_f64, |b, &a| if a.abs() > b.abs() { a } else { b });
    if big < 0.0 {
        q.iter_mut().for_each(|a| *a = -*a);
        c.iter_mut().for_each(|a| *a = -*a);
    }
    (q, c)
}

/// The model's rigid-body modes in chain coordinates, made M-orthonormal.
fn mass_orthonormal_rigid_modes<P: ChainPencil + ?Sized>(system: &P) -> Vec<Vec<f64>> {
    let n = system.n_dofs();
    let mut out: Vec<Vec<f64>> = Vec::new();
    for &dof in system.rigid_chain_dofs() {
        let mut v = vec![0.0; n];
        v[dof] = 1.0;
        for u in &out {
            let a = dot(&chain_mass(system, u), &v);
            axpy(-a, u, &mut v);
        }
        let s = 1.0 / system.chain_mass_energy2(&v).sqrt();
        v.iter_mut().for_each(|a| *a *= s);
        out.push(v);
    }
    out
}

pub(crate) fn chain_mass<P: ChainPencil + ?Sized>(system: &P, v: &[f64]) -> Vec<f64> {
    let mut out = vec![0.0; v.len()];
    system.chain_mass_mul(v, &mut out);
    out
}

/// v ← v − Σ r (rᵀ M v) for M-orthonormal rigid modes r.
pub(crate) fn remove_rigid(v: &mut [f64], rigid: &[Vec<f64>], m_rigid: &[Vec<f64>]) {
    for (r, mr) in rigid.iter().zip(m_rigid) {
        let a = dot(mr, v);
        axpy(-a, r, v);
    }
}
