//! Closed-form characteristic equations of a uniform link (Reddy et al. 2014), solved with argmin's
//! Brent root finder.
//!
//! # The flexible-link, flexible-joint model
//! A uniform Euler-Bernoulli link of length L, stiffness EI and mass per length ρA is
//! pinned at its root to a hub of rotary inertia I_h, held by a torsional joint spring K to
//! a fixed rotor, and carries a tip mass m_p with rotary inertia I_p. The hub radius is
//! ignored (as in Reddy et al.). With ξ = x/L, γ⁴ = ρA ω² L⁴/EI and the
//! non-dimensional parameters (Reddy et al. eq. 19)
//!
//! ```text
//!   K_k = K L / EI,  K_ih = I_h / I_b,  K_mp = m_p / (ρA L),  K_ip = I_p / I_b,  I_b = ρA L³/3,
//! ```
//!
//! stationarity of `½∫EI φ″² + ½Kφ′(0)² − ½ω²(∫ρAφ² + I_h φ′(0)² + m_p φ(1)² + I_p φ′(1)²)`
//! gives the boundary conditions (derivatives in ξ)
//!
//! ```text
//!   φ(0) = 0,                      φ″(0) = (K_k − K_ih γ⁴/3) φ′(0),
//!   φ″(1) = (K_ip γ⁴/3) φ′(1),     φ‴(1) = −K_mp γ⁴ φ(1).
//! ```
//!
//! With φ = A cos γξ + B sin γξ + C cosh γξ + D sinh γξ these are four linear equations in
//! (A, B, C, D); the characteristic equation is the vanishing of their determinant
//! (Reddy et al. eq. 16–21, re-derived here because the printed form is garbled). K_k = 0 gives
//! the pinned-free roots (with the rigid-body root γ = 0), K_k = ∞ the clamped-free roots.
//!
//! The sensitivity index of a root with respect to the joint stiffness (Reddy et al. eq. 29–30)
//! is `S_k = (K_k/γ)·dγ/dK_k`, with dγ/dK_k = −(∂F/∂K_k)/(∂F/∂γ) from the implicit
//! function theorem on the determinant F.

use crate::error::{Error, Result};
use argmin::core::{CostFunction, Executor};
use argmin::solver::brent::BrentRoot;
use nalgebra::{Matrix4, RowVector4};

/// Non-dimensional parameters of the uniform flexible-link, flexible-joint model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinkParameters {
    /// Relative joint stiffness K_k = K L / EI; `f64::INFINITY` for a clamped root.
    pub joint_stiffness: f64,
    /// Relative hub inertia K_ih = I_h / (ρA L³/3).
    pub hub_inertia: f64,
    /// Relative payload mass K_mp = m_p / (ρA L).
    pub payload_mass: f64,
    /// Relative payload inertia K_ip = I_p / (ρA L³/3).
    pub payload_inertia: f64,
}

impl LinkParameters {
    /// A clamped-free link with a tip mass ratio µ.
    pub fn cantilever_with_tip_mass(mu: f64) -> Self {
        LinkParameters {
            joint_stiffness: f64::INFINITY,
            hub_inertia: 0.0,
            payload_mass: mu,
            payload_inertia: 0.0,
        }
    }

    /// A link on a torsional spring K_k, without hub or payload (Reddy et al., Table 1).
    pub fn on_spring(kk: f64) -> Self {
        LinkParameters {
            joint_stiffness: kk,
            hub_inertia: 0.0,
            payload_mass: 0.0,
            payload_inertia: 0.0,
        }
    }

    fn validate(&self) -> Result<()> {
        for (name, v) in [
            ("joint_stiffness", self.joint_stiffness),
            ("hub_inertia", self.hub_inertia),
            ("payload_mass", self.payload_mass),
            ("payload_inertia", self.payload_inertia),
        ] {
            if v.is_nan() || v < 0.0 || (v.is_infinite() && name != "joint_stiffness") {
                return Err(Error::invalid(
                    name,
                    format!("must be a non-negative number, got {v}"),
                ));
            }
        }
        Ok(())
    }

    /// Whether the link can turn as a rigid body (no joint spring).
    pub fn has_rigid_body_mode(&self) -> bool {
        self.joint_stiffness == 0.0
    }

    /// The boundary-condition matrix at γ and its derivative with respect to γ.
    ///
    /// Rows: φ(0); the root condition, scaled by 1/√(γ² + κ²); tip moment and tip shear,
    /// scaled by 1/cosh γ. The scalings are positive, so they change neither the roots nor
    /// the sign pattern, and keep the determinant bounded.
    fn matrices(&self, g: f64) -> (Matrix4<f64>, Matrix4<f64>, RowVector4<f64>) {
        let (s, c, sh, ch) = (g.sin(), g.cos(), g.sinh(), g.cosh());
        // Values at ξ = 1 of φ, φ′/γ, φ″/γ², φ‴/γ³ for the four basis functions.
        let f0 = RowVector4::new(c, s, ch, sh);
        let f1 = RowVector4::new(-s, c, sh, ch);
        let f2 = RowVector4::new(-c, -s, ch, sh);
        let f3 = RowVector4::new(s, -c, sh, ch);
        let g3 = g * g * g;
        let q = self.payload_inertia * g3 / 3.0;
        let dq = self.payload_inertia * g * g;
        let m = self.payload_mass * g;
        let dm = self.payload_mass;
        let tip_moment = f2 - f1 * q;
        let d_tip_moment = f3 - f1 * dq - f2 * q;
        let tip_shear = f3 + f0 * m;
        let d_tip_shear = f0 + f0 * dm + f1 * m;

        let (root, d_root, root_dkk) = if self.joint_stiffness.is_infinite() {
            let r = RowVector4::new(0.0, -1.0, 0.0, -1.0);
            (r, RowVector4::zeros(), RowVector4::zeros())
        } else {
            // γ·φ″(0)/γ² − κ·φ′(0)/γ with κ = K_k − K_ih γ⁴/3.
            let kappa = self.joint_stiffness - self.hub_inertia * g.powi(4) / 3.0;
            let dkappa = -4.0 * self.hub_inertia * g3 / 3.0;
            let norm = (g * g + kappa * kappa).sqrt();
            (
                RowVector4::new(-g, -kappa, g, -kappa) / norm,
                RowVector4::new(-1.0, -dkappa, 1.0, -dkappa) / norm,
                RowVector4::new(0.0, -1.0, 0.0, -1.0) / norm,
            )
        };
        let base = RowVector4::new(1.0, 0.0, 1.0, 0.0);
        let mut a = Matrix4::zeros();
        a.set_row(0, &base);
        a.set_row(1, &root);
        a.set_row(2, &(tip_moment / ch));
        a.set_row(3, &(tip_shear / ch));
        let mut da = Matrix4::zeros();
        da.set_row(1, &d_root);
        da.set_row(2, &(d_tip_moment / ch));
        da.set_row(3, &(d_tip_shear / ch));
        (a, da, root_dkk)
    }

    /// The characteristic function F(γ), zero at the roots.
    pub fn characteristic(&self, gamma: f64) -> f64 {
        self.matrices(gamma).0.determinant()
    }

    /// ∂F/∂γ and ∂F/∂K_k at γ (Jacobi's formula, one row at a time).
    fn derivatives(&self, gamma: f64) -> (f64, f64) {
        let (a, da, root_dkk) = self.matrices(gamma);
        let mut d_gamma = 0.0;
        for i in 1..4 {
            let mut b = a;
            b.set_row(i, &da.row(i).into_owned());
            d_gamma += b.determinant();
        }
        let mut b = a;
        b.set_row(1, &root_dkk);
        (d_gamma, b.determinant())
    }

    /// The lowest `count` roots γ = βL, ascending; γ = 0 first when the link has a
    /// rigid-body mode (K_k = 0).
    pub fn roots(&self, count: usize) -> Result<Vec<f64>> {
        self.validate()?;
        let mut roots = Vec::with_capacity(count);
        if self.has_rigid_body_mode() && count > 0 {
            roots.push(0.0);
        }
        let step = 0.01;
        let mut lo = 1e-3;
        let mut f_lo = self.characteristic(lo);
        while roots.len() < count {
            let hi = lo + step;
            let f_hi = self.characteristic(hi);
            if f_lo == 0.0 {
                roots.push(lo);
            } else if f_lo * f_hi < 0.0 {
                roots.push(self.refine(lo, hi)?);
            }
            if hi > 1e3 {
                return Err(Error::Numerical {
                    routine: "characteristic roots",
                    reason: format!("found only {} roots below γ = 1000", roots.len()),
                });
            }
            lo = hi;
            f_lo = f_hi;
        }
        Ok(roots)
    }

    /// Brent's method on a bracket [lo, hi] of F.
    fn refine(&self, lo: f64, hi: f64) -> Result<f64> {
        let solver = BrentRoot::new(lo, hi, 1e-15);
        let result = Executor::new(Characteristic(*self), solver)
            .configure(|s| s.max_iters(200))
            .run()
            .map_err(|e| Error::Numerical {
                routine: "Brent root",
                reason: e.to_string(),
            })?;
        result.state().best_param.ok_or_else(|| Error::Numerical {
            routine: "Brent root",
            reason: "no root returned".to_string(),
        })
    }

    /// Sensitivity index S_k = (K_k/γ)·dγ/dK_k of a root (Reddy et al. eq. 30).
    ///
    /// For the rigid-body root γ = 0 of a link without spring, this is the limit 1/4 of a
    /// pendulum on a vanishing spring (γ⁴ ∝ K_k); for a clamped root it is 0.
    pub fn joint_sensitivity(&self, gamma: f64) -> f64 {
        if self.joint_stiffness.is_infinite() {
            return 0.0;
        }
        if gamma == 0.0 {
            return 0.25;
        }
        let (d_gamma, d_kk) = self.derivatives(gamma);
        -self.joint_stiffness / gamma * d_kk / d_gamma
    }
}

/// Angular frequency ω = γ²/L² · √(EI/ρA) of root γ (Reddy et al. eq. 24).
pub fn angular_frequency(gamma: f64, length_m: f64, ei: f64, mass_per_length: f64) -> f64 {
    gamma * gamma / (length_m * length_m) * (ei / mass_per_length).sqrt()
}

struct Characteristic(LinkParameters);

impl CostFunction for Characteristic {
    type Param = f64;
    type Output = f64;
    fn cost(&self, gamma: &f64) -> std::result::Result<f64, argmin::core::Error> {
        Ok(self.0.characteristic(*gamma))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn angular_frequency_of_the_first_clamped_root() {
        // The thesis' section 3.6 link: f1 = 12.7391 Hz exactly.
        let ei = 71.1e9 * std::f64::consts::PI * 0.01f64.powi(4) / 64.0;
        let rho_a = 2710.0 * std::f64::consts::PI * 0.01 * 0.01 / 4.0;
        let root = LinkParameters::cantilever_with_tip_mass(0.0)
            .roots(1)
            .unwrap()[0];
        let f = angular_frequency(root, 0.75, ei, rho_a) / (2.0 * std::f64::consts::PI);
        assert!((f - 12.7391).abs() < 5e-5, "{f}");
    }

    #[test]
    fn jacobi_derivative_matches_central_difference() {
        let p = LinkParameters {
            joint_stiffness: 7.0,
            hub_inertia: 0.3,
            payload_mass: 0.2,
            payload_inertia: 0.1,
        };
        // At a root the positive row scalings drop out of the derivatives.
        let roots = p.roots(3).unwrap();
        for &g in &roots {
            let h = 1e-6;
            let fd = (p.characteristic(g + h) - p.characteristic(g - h)) / (2.0 * h);
            let (a, _) = p.derivatives(g);
            assert!((fd - a).abs() <= 1e-6 * a.abs(), "{fd} {a}");
            let dk = 1e-6 * p.joint_stiffness;
            let pp = LinkParameters {
                joint_stiffness: p.joint_stiffness + dk,
                ..p
            };
            let pm = LinkParameters {
                joint_stiffness: p.joint_stiffness - dk,
                ..p
            };
            let fdk = (pp.characteristic(g) - pm.characteristic(g)) / (2.0 * dk);
            let (_, b) = p.derivatives(g);
            assert!((fdk - b).abs() <= 1e-6 * b.abs(), "{fdk} {b}");
        }
    }
}
