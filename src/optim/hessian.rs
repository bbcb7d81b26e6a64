//! Curvature models for the SQP's QP subproblems.
//!
//! A dense damped BFGS matrix gives superlinear convergence but makes clarabel's KKT
//! system dense (its factorisation then grows like n³), so large problems use a diagonal
//! model that keeps the QP sparse.

use nalgebra::DMatrix;
use serde::Deserialize;

/// Which curvature model to use.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum HessianKind {
    /// The problem's own Lagrangian Hessian (see [`super::NlpProblem::lagrangian_hessian`]),
    /// made positive definite on the active constraints ([`Curvature::convexified`]), up to
    /// [`super::SqpSettings::dense_limit`] variables, once a QP with compatible linearised
    /// constraints has given the multipliers; dense BFGS before that and where the problem
    /// has no Hessian, diagonal BFGS beyond the limit (switching to the exact model after
    /// [`super::SqpSettings::exact_after`] unconverged iterations, up to
    /// [`super::SqpSettings::exact_limit`] variables). Without that wait, min mass with
    /// f1 ≥ 40 Hz over five payloads took 293 iterations from its infeasible start (elastic
    /// QPs' multipliers are the penalty ρ), with it 22 (BFGS: 129).
    #[default]
    Auto,
    /// Dense BFGS up to the dense limit, diagonal beyond, whether or not the problem has a
    /// Hessian (the default before the exact model).
    Bfgs,
    DenseBfgs,
    Diagonal,
    /// The same as [`HessianKind::Auto`] (files that name it keep working).
    Exact,
}

/// A positive semi-definite approximation B of the Hessian of the Lagrangian.
///
/// Variables that enter the problem only linearly (the bound variables of a bound
/// formulation) have exactly zero curvature; B is kept zero in their rows and columns,
/// because a positive definite B would keep a spurious curvature there that no secant
/// update removes (measured: sᵀy/sᵀBs stuck at 0.7 and linear convergence on max f1).
#[derive(Clone, Debug)]
pub enum Curvature {
    Dense(DMatrix<f64>),
    Diagonal(Vec<f64>),
}

impl Curvature {
    pub fn identity(n: usize, dense: bool) -> Self {
        if dense {
            Curvature::Dense(DMatrix::identity(n, n))
        } else {
            Curvature::Diagonal(vec![1.0; n])
        }
    }

    /// The identity on the `curved` variables, zero elsewhere.
    pub fn identity_on(curved: &[bool], dense: bool) -> Self {
        let n = curved.len();
        let mut c = Curvature::identity(n, dense);
        c.restrict(curved);
        c
    }

    /// The same model as a dense matrix.
    pub fn densified(self) -> Self {
        match self {
            Curvature::Diagonal(d) => {
                Curvature::Dense(DMatrix::from_diagonal(&nalgebra::DVector::from_vec(d)))
            }
            dense => dense,
        }
    }

    /// Zero the rows and columns of the variables that are not `curved`.
    pub fn restrict(&mut self, curved: &[bool]) {
        match self {
            Curvature::Dense(b) => {
                for i in 0..curved.len() {
                    if !curved[i] {
                        b.row_mut(i).fill(0.0);
                        b.column_mut(i).fill(0.0);
                    }
                }
            }
            Curvature::Diagonal(d) => {
                for i in 0..curved.len() {
                    if !curved[i] {
                        d[i] = 0.0;
                    }
                }
            }
        }
    }

    /// D B D for the diagonal D = diag(`d`): the model in variables x of a model learnt in
    /// variables y with dy/dx = d.
    pub fn scaled(&self, d: &[f64]) -> Curvature {
        match self {
            Curvature::Dense(b) => {
                let mut m = b.clone();
                for i in 0..m.nrows() {
                    for j in 0..m.ncols() {
                        m[(i, j)] *= d[i] * d[j];
                    }
                }
                Curvature::Dense(m)
            }
            Curvature::Diagonal(v) => {
                Curvature::Diagonal(v.iter().zip(d).map(|(b, di)| b * di * di).collect())
            }
        }
    }

    /// A positive definite model from an exact (possibly indefinite) Lagrangian Hessian H.
    ///
    /// The variables split into the free ones F (curved, not at a bound) and those at a
    /// bound, whose steps the active bounds hold at zero:
    ///
    /// ```text
    ///   B_FF = H_FF + τ Σ_k n_k n_kᵀ,   B_bb = τ I,   B_Fb = 0,   τ = max |H_ij|,
    /// ```
    ///
    /// where the n_k are an orthonormal basis of what the active constraints fix of a step's
    /// free part ([`curved_normals`]). On the null space of the active constraints and
    /// bounds, where the SQP's steps converge, B is H, so the local convergence is
    /// Newton's. An indefinite H is typical of maximised frequencies (the objective is
    /// concave across the mass budget); where B_FF is not safely positive definite (away
    /// from a solution), the eigenvalues of B_FF are reflected and floored at 10⁻⁶ of the
    /// largest. Adding τ on the bound variables' diagonal instead of decoupling them left
    /// B indefinite at Prob-III's optimum (the thin tip elements at the bound couple
    /// strongly to the rest), and curvature along the rows' own normals was spurious where
    /// a row has a linear variable: both gave linear convergence (measured with the
    /// negative eigenvalues floored instead of reflected: the KKT error falling by 0.42 per
    /// iteration on Prob-III, 0.62 on the bandwidth; reflected, 35 iterations on Prob-III
    /// and 36 to a lower local optimum of the bandwidth).
    /// Rows and columns of the linear variables are zero, as in every model here.
    pub fn convexified(
        h: &DMatrix<f64>,
        active_rows: &[&[f64]],
        at_bound: &[bool],
        curved: &[bool],
    ) -> Curvature {
        let n = h.nrows();
        let sym = (h + h.transpose()) * 0.5;
        let top = sym.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        let tau = if top > 0.0 { top } else { 1.0 };
        let free: Vec<bool> = (0..n).map(|i| curved[i] && !at_bound[i]).collect();
        let idx: Vec<usize> = (0..n).filter(|&i| free[i]).collect();
        let m = idx.len();
        if let Some(diagonal) = separable_diagonal(&sym, &idx, 1e-9 * tau) {
            // A separable Lagrangian (the tip deflection of a statically determinate link,
            // a compliance: Σ c_e / I_e) that is positive on the free variables is its own
            // convex model. The active rows' term below would only make B dense: on the
            // equalities' null space, where the step lies, it adds nothing.
            let mut d = vec![0.0; n];
            for (&i, v) in idx.iter().zip(diagonal) {
                d[i] = v;
            }
            for i in 0..n {
                if curved[i] && at_bound[i] {
                    d[i] = tau;
                }
            }
            return Curvature::Diagonal(d);
        }
        let mut sub = DMatrix::from_fn(m, m, |a, c| sym[(idx[a], idx[c])]);
        let linear: Vec<bool> = curved.iter().map(|c| !c).collect();
        for normal in curved_normals(active_rows, &free, &linear) {
            for a in 0..m {
                for c in 0..m {
                    sub[(a, c)] += tau * normal[a] * normal[c];
                }
            }
        }
        // Safely positive definite is the usual case near a solution (an
        // eigen-decomposition saved).
        if !safely_definite(&sub, tau) {
            let eig = nalgebra::SymmetricEigen::new(sub);
            let largest = eig.eigenvalues.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
            let floor = 1e-6 * if largest > 0.0 { largest } else { 1.0 };
            let values = eig.eigenvalues.map(|v| v.abs().max(floor));
            let vectors = &eig.eigenvectors;
            let r = vectors * DMatrix::from_diagonal(&values) * vectors.transpose();
            sub = (&r + r.transpose()) * 0.5;
        }
        let mut b = DMatrix::<f64>::zeros(n, n);
        for (a, &i) in idx.iter().enumerate() {
            for (c, &j) in idx.iter().enumerate() {
                b[(i, j)] = sub[(a, c)];
            }
        }
        for i in 0..n {
            if curved[i] && at_bound[i] {
                b[(i, i)] = tau;
            }
        }
        Curvature::Dense(b)
    }

    /// The diagonal model where a dense one is diagonal to rounding
    /// ([`SEPARABLE_TOLERANCE`]): the same QP, whose KKT system clarabel then factorises
    /// sparse (a 20-variable QP with one equality: 14 µs diagonal against 37 µs dense). The
    /// dense BFGS model's first step (the identity) is one.
    pub fn sparsest(self) -> Curvature {
        match self {
            Curvature::Dense(b) => {
                let all: Vec<usize> = (0..b.nrows()).collect();
                match separable_diagonal(&b, &all, 0.0) {
                    Some(d) => Curvature::Diagonal(d),
                    None => Curvature::Dense(b),
                }
            }
            diagonal => diagonal,
        }
    }

    /// Whether variable i has no curvature at all (its row of B is zero).
    pub fn is_zero_at(&self, i: usize) -> bool {
        match self {
            Curvature::Dense(b) => b.row(i).iter().all(|&v| v == 0.0),
            Curvature::Diagonal(d) => d[i] == 0.0,
        }
    }

    pub fn is_dense(&self) -> bool {
        matches!(self, Curvature::Dense(_))
    }

    /// B v.
    pub fn times(&self, v: &[f64]) -> Vec<f64> {
        match self {
            Curvature::Dense(b) => (b * nalgebra::DVector::from_column_slice(v))
                .iter()
                .copied()
                .collect(),
            Curvature::Diagonal(d) => d.iter().zip(v).map(|(a, b)| a * b).collect(),
        }
    }

    /// Update with step `s` and Lagrangian-gradient change `y`, using Powell's damping so
    /// that B stays positive definite: y is replaced by r = θy + (1 − θ)Bs with θ chosen so
    /// that sᵀr ≥ 0.2 sᵀBs. On the first update B is first rescaled to (yᵀy / sᵀy)·I
    /// (Shanno-Phua), which sets the size of the model from measured curvature.
    pub fn update(&mut self, s: &[f64], y: &[f64], first: bool) {
        let ss: f64 = s.iter().map(|a| a * a).sum();
        if ss == 0.0 || !ss.is_finite() {
            return;
        }
        let sy: f64 = s.iter().zip(y).map(|(a, b)| a * b).sum();
        let yy: f64 = y.iter().map(|a| a * a).sum();
        if first {
            // Along a step of negative curvature the Shanno-Phua factor is undefined; the
            // size of the gradient change per unit step still sets the model's scale.
            let gamma = if sy > 0.0 { yy / sy } else { (yy / ss).sqrt() };
            match self {
                Curvature::Dense(b) => {
                    for i in 0..b.nrows() {
                        if b[(i, i)] != 0.0 {
                            b[(i, i)] = gamma;
                        }
                    }
                }
                Curvature::Diagonal(d) => {
                    d.iter_mut().filter(|v| **v != 0.0).for_each(|v| *v = gamma)
                }
            }
        }
        let bs = self.times(s);
        let sbs: f64 = s.iter().zip(&bs).map(|(a, b)| a * b).sum();
        if sbs <= 0.0 || !sbs.is_finite() {
            return;
        }
        let theta = if sy >= 0.2 * sbs {
            1.0
        } else {
            0.8 * sbs / (sbs - sy)
        };
        let r: Vec<f64> = y
            .iter()
            .zip(&bs)
            .map(|(yi, bi)| theta * yi + (1.0 - theta) * bi)
            .collect();
        let sr: f64 = s.iter().zip(&r).map(|(a, b)| a * b).sum();
        if sr <= 0.0 || !sr.is_finite() {
            return;
        }
        match self {
            Curvature::Dense(b) => {
                let bs = nalgebra::DVector::from_column_slice(&bs);
                let r = nalgebra::DVector::from_column_slice(&r);
                *b -= &bs * bs.transpose() / sbs;
                *b += &r * r.transpose() / sr;
                // Keep it exactly symmetric.
                let t = b.transpose();
                *b = (&*b + t) * 0.5;
            }
            Curvature::Diagonal(d) => {
                // The diagonal of the BFGS update: B_ii − (B_ii s_i)²/sᵀBs + r_i²/sᵀr, which
                // stays positive because B_ii s_i² ≤ sᵀBs.
                let max = d.iter().cloned().fold(0.0, f64::max);
                for i in 0..d.len() {
                    if d[i] == 0.0 {
                        continue;
                    }
                    let v = d[i] - (bs[i] * bs[i]) / sbs + r[i] * r[i] / sr;
                    d[i] = v.max(1e-10 * max).max(f64::MIN_POSITIVE);
                }
                // The diagonal of the update does not satisfy the secant condition; scaled
                // so that sᵀ D s = sᵀ r, the model has the measured curvature along the
                // last step. Without this the tail of max f1 at 2000 elements accepted
                // steps of α ≈ 0.12–0.2 one after another (the model ~7 times too flat
                // along them): 75 iterations and 163 evaluations, against 43 and 74.
                let sds: f64 = s.iter().zip(d.iter()).map(|(a, b)| a * a * b).sum();
                if sds > 0.0 && sds.is_finite() {
                    let scale = sr / sds;
                    d.iter_mut().for_each(|v| *v *= scale);
                }
            }
        }
    }
}

/// The BFGS model of a run, with the secant pairs of iterations that used the exact model
/// kept aside: the model is only a fallback there (for a point where the Hessian cannot be
/// had), so its updates are applied, in order, when it is next asked for. The arithmetic
/// is that of updating every iteration; a run that never falls back never pays for them
/// (a dense 20-variable update is about a microsecond, 2 % of Prob-I's run).
#[derive(Clone, Debug)]
pub struct SecantModel {
    model: Curvature,
    pending: Vec<(Vec<f64>, Vec<f64>)>,
    first: bool,
}

impl SecantModel {
    pub fn new(model: Curvature) -> Self {
        SecantModel {
            model,
            pending: Vec::new(),
            first: true,
        }
    }

    /// Update with the secant pair (s, y) now ([`Curvature::update`]).
    pub fn update(&mut self, s: &[f64], y: &[f64]) {
        self.flush();
        self.model.update(s, y, self.first);
        self.first = false;
    }

    /// Keep (s, y) for the next time the model is asked for.
    pub fn defer(&mut self, s: Vec<f64>, y: Vec<f64>) {
        self.pending.push((s, y));
    }

    /// The model with every pair applied.
    pub fn current(&mut self) -> &Curvature {
        self.flush();
        &self.model
    }

    /// The same model as a dense matrix (pending pairs kept for it).
    pub fn densify(&mut self) {
        let model = std::mem::replace(&mut self.model, Curvature::Diagonal(Vec::new()));
        self.model = model.densified();
    }

    fn flush(&mut self) {
        for (s, y) in std::mem::take(&mut self.pending) {
            self.model.update(&s, &y, self.first);
            self.first = false;
        }
    }
}

/// Whether the symmetric `m` is safely positive definite: a Cholesky factor with no pivot
/// below 10⁻⁹ `scale`.
pub(crate) fn safely_definite(m: &DMatrix<f64>, scale: f64) -> bool {
    m.clone()
        .cholesky()
        .is_some_and(|l| l.l().diagonal().iter().all(|d| d * d >= 1e-9 * scale))
}

/// Off-diagonal entries of a symmetric matrix below this fraction of the geometric mean
/// of their diagonal entries are taken as the rounding of an exactly separable function:
/// the tip-deflection Hessians of the thesis link (20 elements) and of the 50-element
/// OpenMDAO beam, computed by the adjoint formulas, have off-diagonal ratios of 1e-12 to
/// 2e-11; a coupled Hessian (a frequency's) has ratios of order 10⁻² to 1.
pub const SEPARABLE_TOLERANCE: f64 = 1e-9;

/// The diagonal of `h` restricted to the variables `idx`, where that block is separable to
/// rounding (|h_ij| ≤ [`SEPARABLE_TOLERANCE`] √(h_ii h_jj) for i ≠ j) and its diagonal is
/// above `floor` (positive definite, safely so); `None` otherwise.
fn separable_diagonal(h: &DMatrix<f64>, idx: &[usize], floor: f64) -> Option<Vec<f64>> {
    let diagonal: Vec<f64> = idx.iter().map(|&i| h[(i, i)]).collect();
    // Above the floor, or exactly zero where the floor is zero (a variable without
    // curvature); NaN is neither.
    let admissible = |v: f64| v > floor || (floor == 0.0 && v == 0.0);
    if !diagonal.iter().all(|&v| admissible(v)) {
        return None;
    }
    for (a, &i) in idx.iter().enumerate() {
        for (c, &j) in idx.iter().enumerate().skip(a + 1) {
            // h_ij² ≤ tol² h_ii h_jj, without a square root per pair.
            let limit = SEPARABLE_TOLERANCE * SEPARABLE_TOLERANCE * diagonal[a] * diagonal[c];
            let (hij, hji) = (h[(i, j)], h[(j, i)]);
            if !(hij * hij <= limit && hji * hji <= limit) {
                return None;
            }
        }
    }
    Some(diagonal)
}

/// An orthonormal basis (over the `free` variables, in their order) of the directions the
/// active rows fix in a step's free part d_c; the other variables' steps are the linear
/// variables' d_l (free to move) or held at zero by an active bound.
///
/// A linearised active row a_cᵀd_c + a_lᵀd_l = 0 that involves a linear variable (the
/// bound form's β ≤ f/s) does not constrain d_c: the linear variable takes up any change.
/// What the rows fix of d_c is P A_c d_c = 0, P the projector onto the complement of the
/// range of A_l (the combinations of rows in which the linear variables cancel: the mass
/// row itself; β ≤ f₁/s and β ≤ f₂/s together fix (∇f₁ − ∇f₂)ᵀd_c). Curvature added
/// along the rows' own curved parts instead (as a first version did) is spurious on the
/// null space: the bandwidth problem converged linearly (the KKT error falling by 0.62
/// per iteration, 48 iterations, with the negative eigenvalues floored; 36 iterations to a
/// lower local optimum with them reflected).
fn curved_normals(active_rows: &[&[f64]], free: &[bool], linear: &[bool]) -> Vec<Vec<f64>> {
    let k = active_rows.len();
    if k == 0 {
        return Vec::new();
    }
    let n = free.len();
    let ci: Vec<usize> = (0..n).filter(|&i| free[i]).collect();
    let li: Vec<usize> = (0..n).filter(|&i| linear[i]).collect();
    let scale = active_rows
        .iter()
        .flat_map(|r| r.iter())
        .fold(0.0_f64, |m, v| m.max(v.abs()));
    if scale == 0.0 || ci.is_empty() {
        return Vec::new();
    }
    let tol = 1e-10 * scale;
    let a_c = DMatrix::from_fn(k, ci.len(), |r, c| active_rows[r][ci[c]]);
    let a_l = DMatrix::from_fn(k, li.len(), |r, c| active_rows[r][li[c]]);
    let mut projector = DMatrix::<f64>::identity(k, k);
    if a_l.iter().any(|v| *v != 0.0) {
        let svd = a_l.svd(true, false);
        let u = svd.u.expect("U was requested");
        for (j, &sigma) in svd.singular_values.iter().enumerate() {
            if sigma > tol {
                let col = u.column(j);
                projector -= col * col.transpose();
            }
        }
    }
    let fixed = projector * a_c;
    let svd = fixed.svd(false, true);
    let v_t = svd.v_t.expect("Vᵀ was requested");
    svd.singular_values
        .iter()
        .enumerate()
        .filter(|(_, &sigma)| sigma > tol)
        .map(|(j, _)| v_t.row(j).iter().copied().collect())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn convexification_keeps_the_hessian_on_the_active_constraints_null_space() {
        // H's curved block [[1, 2], [2, 1]] (eigenvalues 3, −1) with the equality
        // x₀ − x₁ = 0 active: along its null space z = (1, 1), zᵀHz = 6. The third variable
        // is linear (its row and column come out zero) and couples to x₀ in H by 5.
        let mut h = DMatrix::zeros(3, 3);
        h[(0, 0)] = 1.0;
        h[(1, 1)] = 1.0;
        h[(0, 1)] = 2.0;
        h[(1, 0)] = 2.0;
        h[(2, 0)] = 5.0;
        h[(0, 2)] = 5.0;
        let row = [1.0, -1.0, 0.0];
        let curved = [true, true, false];
        let Curvature::Dense(b) = Curvature::convexified(&h, &[&row], &[false; 3], &curved) else {
            panic!("dense")
        };
        // τ = max |H_ij| = 5: B = H + τ a aᵀ/‖a‖² on the curved block, positive definite
        // and with the same zᵀBz.
        let want = [[3.5, -0.5], [-0.5, 3.5]];
        for i in 0..2 {
            for j in 0..2 {
                assert!((b[(i, j)] - want[i][j]).abs() < 1e-14, "{b}");
            }
            assert_eq!(b[(2, i)], 0.0);
            assert_eq!(b[(i, 2)], 0.0);
        }
        let z = nalgebra::DVector::from_vec(vec![1.0, 1.0, 0.0]);
        assert!(((z.transpose() * &b * &z)[0] - 6.0).abs() < 1e-13);
        // With nothing active the negative eigenvalue is reflected: B = |H| on the block,
        // V diag(3, 1) Vᵀ = [[2, 1], [1, 2]].
        let Curvature::Dense(b) = Curvature::convexified(&h, &[], &[false; 3], &curved) else {
            panic!("dense")
        };
        let want = [[2.0, 1.0], [1.0, 2.0]];
        for i in 0..2 {
            for j in 0..2 {
                assert!((b[(i, j)] - want[i][j]).abs() < 1e-14, "{b}");
            }
        }
    }

    #[test]
    fn rows_with_a_linear_variable_add_no_curvature() {
        // Curved x₀, x₁ and the bound form's β (linear). Active: the mass row x₀ + x₁ and
        // the bound row β − (0.3 x₀ − 0.7 x₁) ≤ 0, which β alone can satisfy. Only the mass
        // row fixes a direction of (d₀, d₁): B = H + τ (1, 1)(1, 1)ᵀ/2 with τ = 2.
        let h = DMatrix::from_row_slice(3, 3, &[2.0, 0.5, 0.0, 0.5, 1.0, 0.0, 0.0, 0.0, 0.0]);
        let mass = [1.0, 1.0, 0.0];
        let bound = [-0.3, 0.7, 1.0];
        let curved = [true, true, false];
        let Curvature::Dense(b) =
            Curvature::convexified(&h, &[&mass, &bound], &[false; 3], &curved)
        else {
            panic!("dense")
        };
        let want = [[3.0, 1.5], [1.5, 2.0]];
        for i in 0..2 {
            for j in 0..2 {
                assert!((b[(i, j)] - want[i][j]).abs() < 1e-14, "{b}");
            }
        }
        // Two active bound rows on the same β (β ≤ x₀ and β ≤ x₁) fix the difference of
        // their curved parts, (d₀ − d₁) = 0: one normal, (1, −1)/√2.
        let r1 = [-1.0, 0.0, 1.0];
        let r2 = [0.0, -1.0, 1.0];
        let normals = curved_normals(&[&r1, &r2], &curved, &[false, false, true]);
        assert_eq!(normals.len(), 1);
        let half = 0.5_f64.sqrt();
        assert!((normals[0][0].abs() - half).abs() < 1e-14);
        assert!((normals[0][0] + normals[0][1]).abs() < 1e-14, "{normals:?}");
    }

    #[test]
    fn variables_at_a_bound_are_decoupled() {
        // x₁ at its bound couples to x₀ by 4 in H; the model keeps H on the free x₀ and
        // gives x₁ the curvature τ = 4 alone, so it is positive definite whatever the
        // coupling (H itself is indefinite: eigenvalues 1 ± 4). With one free variable
        // the model is diagonal.
        let h = DMatrix::from_row_slice(2, 2, &[1.0, 4.0, 4.0, 1.0]);
        let Curvature::Diagonal(b) = Curvature::convexified(&h, &[], &[false, true], &[true, true])
        else {
            panic!("diagonal")
        };
        assert_eq!(b, vec![1.0, 4.0]);
        // Two free variables coupled by the third, at its bound: still separable.
        let h = DMatrix::from_row_slice(3, 3, &[2.0, 0.0, 1.0, 0.0, 3.0, 1.0, 1.0, 1.0, 1.0]);
        let b = Curvature::convexified(&h, &[], &[false, false, true], &[true; 3]);
        assert!(matches!(b, Curvature::Diagonal(ref d) if d == &vec![2.0, 3.0, 3.0]));
    }

    #[test]
    fn a_separable_hessian_is_its_own_diagonal_model() {
        // diag(2, 3, 5) with off-diagonal rounding of 10⁻¹³ of the diagonal, one active
        // equality over all three: the model is the diagonal (the equality's curvature
        // would only make it dense), whatever the row.
        let mut h = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![2.0, 3.0, 5.0]));
        h[(0, 1)] = 3e-13;
        h[(1, 0)] = 2e-13;
        h[(2, 1)] = -4e-13;
        let row = [1.0, 1.0, 1.0];
        let b = Curvature::convexified(&h, &[&row], &[false; 3], &[true; 3]);
        assert!(
            matches!(b, Curvature::Diagonal(ref d) if d == &vec![2.0, 3.0, 5.0]),
            "{b:?}"
        );
        // A coupling of 10⁻⁶ of the diagonal is curvature, not rounding: dense, with the
        // equality's term.
        h[(0, 1)] = 1e-6 * 6f64.sqrt();
        h[(1, 0)] = h[(0, 1)];
        assert!(Curvature::convexified(&h, &[&row], &[false; 3], &[true; 3]).is_dense());
        // Separable but indefinite (a maximised frequency's concavity): convexified dense.
        let h = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![2.0, -3.0, 5.0]));
        assert!(Curvature::convexified(&h, &[&row], &[false; 3], &[true; 3]).is_dense());
    }

    #[test]
    fn the_sparsest_form_of_a_diagonal_dense_model_is_diagonal() {
        let b = Curvature::identity_on(&[true, false, true], true).sparsest();
        assert!(matches!(b, Curvature::Diagonal(ref d) if d == &vec![1.0, 0.0, 1.0]));
        // A BFGS matrix after an update along a diagonal direction stays dense.
        let mut b = Curvature::identity(2, true);
        b.update(&[1.0, 1.0], &[2.0, 1.0], false);
        assert!(b.sparsest().is_dense());
    }

    #[test]
    fn bfgs_learns_a_quadratic() {
        // f = ½ xᵀ A x with A = diag(1, 10, 100): after n exact-line-search-free updates
        // along the axes, B reproduces A s for those steps.
        let a = [1.0, 10.0, 100.0];
        let mut b = Curvature::identity(3, true);
        for (k, first) in [(0, true), (1, false), (2, false)] {
            let mut s = vec![0.0; 3];
            s[k] = 0.1;
            let y: Vec<f64> = s.iter().zip(&a).map(|(x, a)| x * a).collect();
            b.update(&s, &y, first);
            let bs = b.times(&s);
            for i in 0..3 {
                assert!((bs[i] - y[i]).abs() <= 1e-12 * a[2]);
            }
        }
        let mut d = Curvature::identity(3, false);
        for (k, first) in [(0, true), (1, false), (2, false)] {
            let mut s = vec![0.0; 3];
            s[k] = 0.1;
            let y: Vec<f64> = s.iter().zip(&a).map(|(x, a)| x * a).collect();
            d.update(&s, &y, first);
        }
        if let Curvature::Diagonal(v) = d {
            for i in 0..3 {
                assert!((v[i] - a[i]).abs() <= 1e-9 * a[i], "{v:?}");
            }
        }
    }

    #[test]
    fn the_diagonal_model_has_the_measured_curvature_along_the_step() {
        // A coupled quadratic, A = [[4, 1], [1, 2]]: the diagonal of the BFGS update alone
        // misses sᵀAs along a diagonal step; scaled, sᵀDs = sᵀy exactly.
        let mut d = Curvature::identity(2, false);
        let s = [0.3, -0.2];
        let y = [4.0 * 0.3 + 1.0 * -0.2, 1.0 * 0.3 + 2.0 * -0.2];
        d.update(&s, &y, false);
        let Curvature::Diagonal(v) = d else {
            unreachable!()
        };
        let sds = v[0] * s[0] * s[0] + v[1] * s[1] * s[1];
        let sy = s[0] * y[0] + s[1] * y[1];
        assert!((sds - sy).abs() <= 1e-15 * sy, "{sds} vs {sy}");
        assert!(v.iter().all(|&x| x > 0.0));
    }

    #[test]
    fn damping_keeps_positive_definiteness() {
        let mut b = Curvature::identity(2, true);
        b.update(&[1.0, 0.0], &[-5.0, 0.0], false);
        if let Curvature::Dense(m) = b {
            assert!(m.symmetric_eigenvalues().min() > 0.0);
        }
    }
}
