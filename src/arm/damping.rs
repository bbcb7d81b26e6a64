//! Viscous dampers at a planar arm's joints and hub: the damped modes.
//!
//! A damper c (N·m·s/rad) on a joint's relative rotation adds c (θ̇₊ − θ̇₋)²/2 to the
//! dissipation, on the hub's rotation c θ̇_h²/2: C = Σ c_d b_d b_dᵀ with b_d the damper's
//! relative rotation. The damped modes solve (K + s C + s² M) φ = 0; they are found in
//! the space V of the lowest m undamped modes (m = `count` + 4 or all the DOFs there are)
//! and the static responses K⁻¹ b_d to each damper's moment pair, which carry what the
//! left-out modes contribute at low frequency (a static correction: on a sprung two-link
//! arm it takes the lowest mode from 1.9e-6 off the full state-space solution in ω_n and
//! 2.6e-6 in ζ to 1.2e-11 and 4.4e-12). The reduction works in chain coordinates: V is
//! made M-orthonormal there (Gram-Schmidt, twice, M as Tᵀ M T) and K_V = Vᵀ K_c V is a sum
//! of the exact block forms, whatever the accuracy of the higher eigenvectors. With
//! q = V z,
//!
//! ```text
//!   z̈ + D ż + K_V z = 0,   D = Vᵀ C V,   K_V = Vᵀ K V,
//! ```
//!
//! whose state matrix [[0, I], [−K_V, −D]] has the eigenvalues s = −ζ ω_n ± i ω_n √(1 − ζ²),
//! found as the reciprocals of the inverse state matrix's (nalgebra's real Schur form). Each complex pair gives a mode's natural frequency
//! ω_n = |s|, damping ratio ζ = −Re s/|s| and damped frequency Im s; an overdamped mode's
//! two real roots s₁, s₂ (taken in pairs by magnitude) give ω_n = √(s₁ s₂), ζ = −(s₁ + s₂)
//! /(2 ω_n) and no damped frequency. Free joints and a free hub (rigid-body modes, left out
//! of Φ) take no dampers.

use super::Arm;
use crate::error::{Error, Result};
use crate::linalg::dot;
use nalgebra::DMatrix;

/// Dampers on the joints' relative rotations and on the hub's rotation, N·m·s/rad.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ArmDamping {
    /// One per joint of the arm, in order (0 for none; rigid joints take none).
    pub joints_nms_per_rad: Vec<f64>,
    pub hub_nms_per_rad: f64,
}

impl ArmDamping {
    /// Whether there is any damper.
    pub fn is_none(&self) -> bool {
        self.hub_nms_per_rad == 0.0 && self.joints_nms_per_rad.iter().all(|&c| c == 0.0)
    }
}

/// The lowest damped modes of one configuration, by natural frequency.
#[derive(Clone, Debug, PartialEq)]
pub struct DampedModes {
    /// ω_n/2π, Hz.
    pub natural_hz: Vec<f64>,
    /// ζ (1 or more: overdamped).
    pub damping_ratios: Vec<f64>,
    /// Im s/2π, Hz (0 where overdamped).
    pub damped_hz: Vec<f64>,
}

/// The arm in one configuration reduced to a basis V (the lowest undamped modes and
/// static responses, M-orthonormal): z̈ + D ż + K_V z = Vᵀ f for q = V z.
pub(crate) struct ReducedArm {
    pub system: super::ArmSystem,
    /// The basis vectors (nodal DOFs).
    pub basis: Vec<Vec<f64>>,
    /// With free joints, the basis vectors' motion relative to their rigid-body rotations.
    pub relative: Vec<Vec<f64>>,
    /// How many of the first basis vectors are rigid-body motions.
    pub rigid: usize,
    /// K_V = Vᵀ K V and D = Vᵀ C V.
    pub stiffness: DMatrix<f64>,
    pub damping: DMatrix<f64>,
    /// The input's load pattern (DOF, coefficient), where one was asked for: a driven
    /// joint's moment pair (±1), or a tip force's direction on the tip's translations.
    pub actuator: Vec<(usize, f64)>,
}

impl Arm {
    /// The arm at `angles_rad` with the dampers `damping`, reduced to the lowest `count` + 4
    /// undamped modes and the static responses to each damper's moment pair and to the
    /// load pattern of `input`.
    pub(crate) fn reduced(
        &self,
        damping: &ArmDamping,
        angles_rad: &[f64],
        count: usize,
        input: Option<&super::response::ArmInput>,
    ) -> Result<ReducedArm> {
        if damping.joints_nms_per_rad.len() != self.joints.len() {
            return Err(Error::invalid(
                "arm.joints",
                format!(
                    "{} joint dampers for {} joints",
                    damping.joints_nms_per_rad.len(),
                    self.joints.len()
                ),
            ));
        }
        let system = self.assemble(angles_rad)?;
        let actuator = match input {
            Some(super::response::ArmInput::JointTorque { joint }) => {
                system.joint_pattern(*joint, "arm.simulation.joint")?
            }
            Some(super::response::ArmInput::TipForce { direction }) => {
                let tip: Vec<&[(usize, f64)]> = system.tip.iter().map(|t| t.as_slice()).collect();
                super::response::tip_force_pattern(&tip, direction)
            }
            None => Vec::new(),
        };
        let loads: Vec<Vec<(usize, f64)>> = (!actuator.is_empty())
            .then(|| actuator.clone())
            .into_iter()
            .collect();
        // Each damper: its value and its relative rotation as (DOF, ±1) entries.
        let mut dampers: Vec<(f64, Vec<(usize, f64)>)> = Vec::new();
        if damping.hub_nms_per_rad > 0.0 {
            let hub = system.joint_pattern(1, "arm.hub.damping_nms_per_rad")?;
            dampers.push((damping.hub_nms_per_rad, hub));
        }
        for (j, &c) in damping.joints_nms_per_rad.iter().enumerate() {
            if c > 0.0 {
                let field = format!("arm.joints[{j}].damping_nms_per_rad");
                dampers.push((c, system.joint_pattern(j + 2, &field)?));
            }
        }
        let Reduction {
            basis,
            relative,
            rigid,
            stiffness,
            damping,
        } = reduce(&system.pencil, count, &dampers, &loads)?;
        Ok(ReducedArm {
            system,
            basis,
            relative,
            rigid,
            stiffness,
            damping,
            actuator,
        })
    }

    /// The lowest `count` damped modes at `angles_rad` with the dampers `damping`.
    pub fn damped_modes(
        &self,
        damping: &ArmDamping,
        angles_rad: &[f64],
        count: usize,
    ) -> Result<DampedModes> {
        let reduced = self.reduced(damping, angles_rad, count, None)?;
        damped_modes_of(&reduced.stiffness, &reduced.damping, count, reduced.rigid)
    }
}

/// The lowest `count` damped modes (by natural frequency) of z̈ + D ż + K_V z = 0, from
/// the eigenvalues μ = 1/s of the inverse state matrix [[−K_V⁻¹D, −K_V⁻¹], [I, 0]]: the
/// lowest modes are its largest eigenvalues, resolved to their own relative accuracy
/// (the state matrix itself would resolve them only to its norm, the basis' highest ω²,
/// times the rounding: 2.7e-7 in the third frequency of a 44-vector basis).
///
/// With `rigid` > 0 the first `rigid` basis vectors are rigid-body motions (free joints),
/// on which K_V is zero: see [`free_roots`].
pub(crate) fn damped_modes_of(
    stiffness: &DMatrix<f64>,
    damping: &DMatrix<f64>,
    count: usize,
    rigid: usize,
) -> Result<DampedModes> {
    let roots = if rigid == 0 {
        let m = stiffness.nrows();
        let k = stiffness
            .clone()
            .cholesky()
            .ok_or_else(|| Error::Singular {
                reason: "the arm's reduced stiffness is not positive definite".to_string(),
            })?;
        let mut inverse = DMatrix::<f64>::zeros(2 * m, 2 * m);
        inverse
            .view_mut((0, 0), (m, m))
            .copy_from(&(-k.solve(damping)));
        inverse.view_mut((0, m), (m, m)).copy_from(&(-k.inverse()));
        inverse
            .view_mut((m, 0), (m, m))
            .copy_from(&DMatrix::identity(m, m));
        nalgebra::Schur::new(inverse)
            .complex_eigenvalues()
            .iter()
            .map(|mu| mu.inv())
            .collect()
    } else {
        free_roots(stiffness, damping, rigid)?
    };
    let mut pairs: Vec<(f64, f64, f64)> = Vec::new();
    let mut real: Vec<f64> = Vec::new();
    for s in roots.iter() {
        // A real root: exactly so in the Schur form, or within the rounding of its size.
        if s.im.abs() <= 1e-12 * s.norm() {
            real.push(s.re);
        } else if s.im > 0.0 {
            let wn = s.norm();
            pairs.push((wn, -s.re / wn, s.im));
        }
    }
    real.sort_by(|a, b| b.total_cmp(a));
    for r in real.chunks(2) {
        if let [s1, s2] = r {
            let wn = (s1 * s2).sqrt();
            pairs.push((wn, -(s1 + s2) / (2.0 * wn), 0.0));
        }
    }
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
    pairs.truncate(count);
    let hz = |w: f64| w / (2.0 * std::f64::consts::PI);
    Ok(DampedModes {
        natural_hz: pairs.iter().map(|p| hz(p.0)).collect(),
        damping_ratios: pairs.iter().map(|p| p.1).collect(),
        damped_hz: pairs.iter().map(|p| hz(p.2)).collect(),
    })
}

/// The roots of the vibration modes of an arm with free joints, the rigid-body motions
/// left out.
///
/// K_V is zero on the `rigid` first coordinates z_r, so they do not enter the equations;
/// the state y = (z_e, ż) of the elastic positions and every velocity obeys
///
/// ```text
///   ż_e = w_e,   ẇ = −K_V[:, e] z_e − D w,   w = ż = (w_r, w_e),
/// ```
///
/// whose roots are the damped modes plus one real root per free joint: the decay of its
/// rigid-body velocity through the dampers (0 without one). They are found from the
/// inverse of A_y − σI (σ = −ω₁, ω₁² the least eigenvalue of K_ee, so that the lowest
/// modes are again the largest eigenvalues); the `rigid` real roots whose eigenvectors
/// move the rigid-body velocities most are the rigid ones and are dropped.
fn free_roots(
    stiffness: &DMatrix<f64>,
    damping: &DMatrix<f64>,
    rigid: usize,
) -> Result<Vec<nalgebra::Complex<f64>>> {
    let m = stiffness.nrows();
    let e = m - rigid;
    let k_ee = stiffness.view((rigid, rigid), (e, e)).into_owned();
    let least = nalgebra::SymmetricEigen::new(k_ee.clone())
        .eigenvalues
        .iter()
        .fold(f64::INFINITY, |a, &v| a.min(v));
    if least.is_nan() || least <= 0.0 {
        return Err(Error::Singular {
            reason: "the arm's reduced elastic stiffness is not positive definite".to_string(),
        });
    }
    let sigma = -least.sqrt();
    let size = e + m;
    // In the balanced positions s_j z_j, s_j = √K_jj (the same roots): the stiff joint
    // springs' static responses put entries of order 10¹² in K_V, which unbalanced cost
    // the undamped modes' ζ up to 1e-10 in rounding.
    let scale: Vec<f64> = (0..e).map(|j| k_ee[(j, j)].max(least).sqrt()).collect();
    let mut a = DMatrix::<f64>::zeros(size, size);
    for i in 0..e {
        a[(i, e + rigid + i)] = scale[i];
    }
    for i in 0..m {
        for j in 0..e {
            a[(e + i, j)] = -stiffness[(i, rigid + j)] / scale[j];
        }
        for j in 0..m {
            a[(e + i, e + j)] = -damping[(i, j)];
        }
    }
    let shifted = &a - DMatrix::<f64>::identity(size, size) * sigma;
    let inverse = shifted.try_inverse().ok_or_else(|| Error::Singular {
        reason: "the arm's shifted state matrix is singular".to_string(),
    })?;
    let roots: Vec<nalgebra::Complex<f64>> = nalgebra::Schur::new(inverse)
        .complex_eigenvalues()
        .iter()
        .map(|mu| mu.inv() + sigma)
        .collect();
    // The share of a real root's eigenvector (the null vector of A_y − sI) in the rigid
    // velocities.
    let rigid_share = |s: f64| -> f64 {
        let svd = (&a - DMatrix::<f64>::identity(size, size) * s).svd(false, true);
        let v_t = svd.v_t.expect("Vᵀ was requested");
        let k = svd
            .singular_values
            .iter()
            .enumerate()
            .min_by(|x, y| x.1.total_cmp(y.1))
            .map_or(0, |(k, _)| k);
        let v = v_t.row(k);
        let velocity: f64 = (0..m).map(|i| v[e + i] * v[e + i]).sum();
        let free: f64 = (0..rigid).map(|i| v[e + i] * v[e + i]).sum();
        if velocity > 0.0 {
            free / velocity
        } else {
            0.0
        }
    };
    let mut real: Vec<(usize, f64)> = roots
        .iter()
        .enumerate()
        .filter(|(_, s)| s.im.abs() <= 1e-12 * s.norm())
        .map(|(i, s)| (i, rigid_share(s.re)))
        .collect();
    real.sort_by(|x, y| y.1.total_cmp(&x.1));
    let dropped: Vec<usize> = real.iter().take(rigid).map(|(i, _)| *i).collect();
    Ok(roots
        .into_iter()
        .enumerate()
        .filter(|(i, _)| !dropped.contains(i))
        .map(|(_, s)| s)
        .collect())
}

/// A viscous damper: its value and the (DOF, coefficient) entries of the rotation it
/// damps.
pub(crate) type Damper = (f64, Vec<(usize, f64)>);

/// The pencil reduced to its lowest `count` + 4 modes and the static responses to each
/// damper's pattern and to each of `loads`, M-orthonormal (see the module notes): the
/// basis (nodal DOFs), K_V and D. The reduction works in chain coordinates, where K_V =
/// Vᵀ K_c V is a sum of the exact block forms and no eigenvector needs to be exact.
pub(crate) fn reduce(
    pencil: &super::eigen::Pencil,
    count: usize,
    dampers: &[Damper],
    loads: &[Vec<(usize, f64)>],
) -> Result<Reduction> {
    let n = pencil.n;
    let chain = &pencil.chain;
    let modes = pencil.lowest_chain_modes((count + 4).min(n))?;
    let m_times = |v: &[f64]| -> Vec<f64> {
        pencil
            .mass_times(&DMatrix::from_column_slice(n, 1, v))
            .as_slice()
            .to_vec()
    };
    // Each pattern's generalised forces on the chain coordinates, Tᵀ b.
    let forces = |b: &[(usize, f64)]| {
        let mut f = vec![0.0; n];
        for &(d, s) in b {
            f[d] += s;
        }
        chain.to_chain_forces(&f)
    };
    let moments: Vec<Vec<f64>> = dampers.iter().map(|(_, b)| forces(b)).collect();
    let mut basis: Vec<Vec<f64>> = Vec::new();
    let add = |mut u: Vec<f64>, basis: &mut Vec<Vec<f64>>| {
        let original = dot(&u, &m_times(&u)).sqrt();
        for _ in 0..2 {
            for v in basis.iter() {
                let a = dot(v, &m_times(&u));
                u.iter_mut().zip(v).for_each(|(x, y)| *x -= a * y);
            }
        }
        let norm = dot(&u, &m_times(&u)).sqrt();
        // A vector the basis already spans adds nothing.
        if norm > 1e-8 * original {
            u.iter_mut().for_each(|x| *x /= norm);
            basis.push(u);
        }
    };
    // A free hub's or joint's rigid-body motion first (its held coordinate's unit vector,
    // which the elastic modes are M-orthogonal to), then the elastic modes.
    let rigid = pencil.rigid_modes();
    for r in &rigid {
        add(r.clone(), &mut basis);
    }
    let rigid_count = basis.len();
    let rigid_mass: Vec<Vec<f64>> = basis.iter().map(|r| m_times(r)).collect();
    for shape in modes.shapes {
        add(shape, &mut basis);
    }
    for f in moments
        .iter()
        .cloned()
        .chain(loads.iter().map(|b| forces(b)))
    {
        // On a mechanism the static response is the inertia-relief one: the part of the
        // load that accelerates the rigid-body motion, M R Rᵀ f (R M-orthonormal), is taken
        // off, which leaves f ⊥ R, consistent with K_c's held coordinates.
        let mut u = f;
        for (r, mr) in basis[..rigid_count].iter().zip(&rigid_mass) {
            let a = dot(r, &u);
            u.iter_mut().zip(mr).for_each(|(x, y)| *x -= a * y);
        }
        chain.solve_in_place(&mut u);
        add(u, &mut basis);
    }
    let m = basis.len();
    let k_basis: Vec<Vec<f64>> = basis.iter().map(|v| chain.stiffness_times(v)).collect();
    // Each damper's relative rotation in every basis vector: (Tᵀ b)·v.
    let rotations: Vec<Vec<f64>> = moments
        .iter()
        .map(|f| basis.iter().map(|v| dot(f, v)).collect())
        .collect();
    let stiffness = DMatrix::from_fn(m, m, |i, j| {
        0.5 * (dot(&basis[i], &k_basis[j]) + dot(&basis[j], &k_basis[i]))
    });
    let damping = DMatrix::from_fn(m, m, |i, j| {
        dampers
            .iter()
            .zip(&rotations)
            .map(|((c, _), r)| c * r[i] * r[j])
            .sum()
    });
    // The motion relative to the free joints' rigid-body rotations: the chain vector with
    // the held coordinates at zero (the deformation seen from the turning hub and links).
    let relative = if pencil.held.is_empty() {
        Vec::new()
    } else {
        basis
            .iter()
            .map(|v| {
                let mut c = v.clone();
                for &h in &pencil.held {
                    c[h] = 0.0;
                }
                chain.to_nodal(&c)
            })
            .collect()
    };
    Ok(Reduction {
        basis: basis.iter().map(|v| chain.to_nodal(v)).collect(),
        relative,
        rigid: rigid_count,
        stiffness,
        damping,
    })
}

/// A reduction by [`reduce`]: the basis V (nodal DOFs), K_V and D.
pub(crate) struct Reduction {
    pub basis: Vec<Vec<f64>>,
    /// Where the arm has free joints: each basis vector's motion relative to their
    /// rigid-body rotations (nodal DOFs); empty otherwise.
    pub relative: Vec<Vec<f64>>,
    /// How many of the first basis vectors are rigid-body motions (K_V is zero on them).
    pub rigid: usize,
    pub stiffness: DMatrix<f64>,
    pub damping: DMatrix<f64>,
}

impl ReducedArm {
    /// The state matrix of (z, ż) (see [`state_matrix`]).
    pub fn state_matrix(&self) -> DMatrix<f64> {
        state_matrix(&self.stiffness, &self.damping)
    }
}

/// The state matrix [[0, I], [−K_V, −D]] of (z, ż).
pub(crate) fn state_matrix(stiffness: &DMatrix<f64>, damping: &DMatrix<f64>) -> DMatrix<f64> {
    let m = stiffness.nrows();
    let mut a = DMatrix::<f64>::zeros(2 * m, 2 * m);
    for i in 0..m {
        a[(i, m + i)] = 1.0;
        for j in 0..m {
            a[(m + i, j)] = -stiffness[(i, j)];
            a[(m + i, m + j)] = -damping[(i, j)];
        }
    }
    a
}
