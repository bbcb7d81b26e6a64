//! Viscous dampers at a planar arm's joints and hub: the damped modes.
//!
//! A damper c (N·m·s/rad) on a joint's relative rotation adds c (θ̇₊ − θ̇₋)²/2 to the
//! dissipation, on the hub's rotation c θ̇_h²/2: C = Σ c_d b_d b_dᵀ with b_d the damper's
//! relative rotation. The damped modes solve (K + s C + s² M) φ = 0; they are found in
//! the space V of the lowest m undamped modes (m = `count` + 4 or all the DOFs there are)
//! and the static responses K⁻¹ b_d to each damper's moment pair, which carry what the
//! left-out modes contribute at low frequency (a static correction: on a sprung two-link
//! arm it takes the lowest mode from 1.9e-6 off the full state-space solution in ω_n and
//! 2.6e-6 in ζ to 5.6e-12 and 2.0e-10). V is made
//! M-orthonormal (Gram-Schmidt, twice), and K V is carried along exactly (K φ = λ M φ,
//! K K⁻¹b = b) rather than taken from the nodal K. With q = V z,
//!
//! ```text
//!   z̈ + D ż + K_V z = 0,   D = Vᵀ C V,   K_V = Vᵀ K V,
//! ```
//!
//! whose state matrix [[0, I], [−K_V, −D]] has the eigenvalues s = −ζ ω_n ± i ω_n √(1 − ζ²)
//! (nalgebra's real Schur form). Each complex pair gives a mode's natural frequency
//! ω_n = |s|, damping ratio ζ = −Re s/|s| and damped frequency Im s; an overdamped mode's
//! two real roots s₁, s₂ (taken in pairs by magnitude) give ω_n = √(s₁ s₂), ζ = −(s₁ + s₂)
//! /(2 ω_n) and no damped frequency. Free joints and a free hub (rigid-body modes, left out
//! of Φ) take no dampers.

use super::Arm;
use crate::error::{Error, Result};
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
    /// K_V = Vᵀ K V and D = Vᵀ C V.
    pub stiffness: DMatrix<f64>,
    pub damping: DMatrix<f64>,
    /// The driven joint's moment pair (DOF, ±1), where one was asked for.
    pub actuator: Vec<(usize, f64)>,
}

/// A moment pair on a rotation and its counterpart: +1 on `after`, −1 on `own`.
fn moment_pair(own: Option<usize>, after: usize) -> Vec<(usize, f64)> {
    let mut b = vec![(after, 1.0)];
    b.extend(own.map(|o| (o, -1.0)));
    b
}

impl Arm {
    /// The moment pair (DOF, ±1) that actuator `at` applies: 0 the hub, j the j-th joint
    /// (1-based), `field` naming it in errors.
    fn actuator(system: &super::ArmSystem, at: usize, field: &str) -> Result<Vec<(usize, f64)>> {
        if at == 0 {
            let hub = system
                .hub_rotation
                .ok_or_else(|| Error::invalid(field, "a clamped base has no hub to drive"))?;
            return Ok(vec![(hub, 1.0)]);
        }
        match system.joint_rotations.get(at - 1) {
            Some(Some((own, after))) => Ok(moment_pair(*own, *after)),
            Some(None) => Err(Error::invalid(field, format!("joint {at} is rigid"))),
            None => Err(Error::invalid(
                field,
                format!("the arm has {} joints", system.joint_rotations.len()),
            )),
        }
    }

    /// The arm at `angles_rad` with the dampers `damping`, reduced to the lowest `count` + 4
    /// undamped modes and the static responses to each damper's moment pair and to the
    /// moment pair of `actuator` (0 the hub, j the j-th joint; with the field that names it).
    pub(crate) fn reduced(
        &self,
        damping: &ArmDamping,
        angles_rad: &[f64],
        count: usize,
        actuator: Option<(usize, &str)>,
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
        let actuator = match actuator {
            Some((at, field)) => Arm::actuator(&system, at, field)?,
            None => Vec::new(),
        };
        let loads: Vec<Vec<(usize, f64)>> = (!actuator.is_empty())
            .then(|| actuator.clone())
            .into_iter()
            .collect();
        // Each damper: its value and its relative rotation as (DOF, ±1) entries.
        let mut dampers: Vec<(f64, Vec<(usize, f64)>)> = Vec::new();
        if damping.hub_nms_per_rad > 0.0 {
            let hub = system.hub_rotation.ok_or_else(|| {
                Error::invalid("arm.hub.damping_nms_per_rad", "a clamped base has no hub")
            })?;
            dampers.push((damping.hub_nms_per_rad, vec![(hub, 1.0)]));
        }
        for (j, &c) in damping.joints_nms_per_rad.iter().enumerate() {
            if c == 0.0 {
                continue;
            }
            let Some((own, after)) = system.joint_rotations[j] else {
                return Err(Error::invalid(
                    format!("arm.joints[{j}].damping_nms_per_rad"),
                    "a rigid joint takes no damper",
                ));
            };
            dampers.push((c, moment_pair(own, after)));
        }
        let driven = !(dampers.is_empty() && loads.is_empty());
        if driven && !system.pencil.held.is_empty() {
            return Err(Error::invalid(
                "arm.joints",
                "dampers and loads on an arm with a free hub or joint are not modelled (its \
                 rigid-body modes are left out of the modal basis)",
            ));
        }
        let n = system.n_dofs();
        let modes = system.lowest_modes((count + 4).min(n))?;
        let mass = &system.pencil.mass;
        let m_times = |v: &[f64]| -> Vec<f64> {
            let mut out = vec![0.0; v.len()];
            for &(r, c, x) in mass {
                out[r] += x * v[c];
            }
            out
        };
        // The basis, M-orthonormal, each vector with its image under K.
        let mut basis: Vec<(Vec<f64>, Vec<f64>)> = modes
            .shapes
            .iter()
            .zip(&modes.eigenvalues)
            .map(|(phi, l)| (phi.clone(), m_times(phi).iter().map(|x| l * x).collect()))
            .collect();
        let dense = |b: &[(usize, f64)]| {
            let mut f = vec![0.0; n];
            for &(d, s) in b {
                f[d] += s;
            }
            f
        };
        let moments: Vec<Vec<f64>> = dampers.iter().map(|(_, b)| dense(b)).collect();
        let patterns: Vec<Vec<f64>> = moments
            .iter()
            .cloned()
            .chain(loads.iter().map(|b| dense(b)))
            .collect();
        if !patterns.is_empty() {
            let statics = system.pencil.static_displacements(&patterns)?;
            for ((_, mut u), b) in statics.into_iter().zip(&patterns) {
                let mut ku = b.clone();
                let original = dot(&u, &m_times(&u)).sqrt();
                for _ in 0..2 {
                    for (v, kv) in &basis {
                        let a = dot(v, &m_times(&u));
                        u.iter_mut().zip(v).for_each(|(x, y)| *x -= a * y);
                        ku.iter_mut().zip(kv).for_each(|(x, y)| *x -= a * y);
                    }
                }
                let norm = dot(&u, &m_times(&u)).sqrt();
                // A static response the basis already spans adds nothing.
                if norm > 1e-8 * original {
                    u.iter_mut().for_each(|x| *x /= norm);
                    ku.iter_mut().for_each(|x| *x /= norm);
                    basis.push((u, ku));
                }
            }
        }
        let m = basis.len();
        // Each damper's relative rotation in every basis vector.
        let relative: Vec<Vec<f64>> = moments
            .iter()
            .map(|b| basis.iter().map(|(v, _)| dot(b, v)).collect())
            .collect();
        let stiffness = DMatrix::from_fn(m, m, |i, j| {
            0.5 * (dot(&basis[i].0, &basis[j].1) + dot(&basis[j].0, &basis[i].1))
        });
        let damping = DMatrix::from_fn(m, m, |i, j| {
            dampers
                .iter()
                .zip(&relative)
                .map(|((c, _), r)| c * r[i] * r[j])
                .sum()
        });
        Ok(ReducedArm {
            system,
            basis: basis.into_iter().map(|(v, _)| v).collect(),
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
        let a = reduced.state_matrix();
        let m = reduced.basis.len();
        let roots = nalgebra::Schur::new(a).complex_eigenvalues();
        let mut pairs: Vec<(f64, f64, f64)> = Vec::with_capacity(m);
        let mut real: Vec<f64> = Vec::new();
        let scale = roots.iter().fold(0.0_f64, |s, r| s.max(r.norm()));
        for s in roots.iter() {
            if s.im.abs() <= 1e-12 * scale {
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
}

impl ReducedArm {
    /// The state matrix [[0, I], [−K_V, −D]] of (z, ż).
    pub fn state_matrix(&self) -> DMatrix<f64> {
        let m = self.basis.len();
        let mut a = DMatrix::<f64>::zeros(2 * m, 2 * m);
        for i in 0..m {
            a[(i, m + i)] = 1.0;
            for j in 0..m {
                a[(m + i, j)] = -self.stiffness[(i, j)];
                a[(m + i, m + j)] = -self.damping[(i, j)];
            }
        }
        a
    }
}

pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}
