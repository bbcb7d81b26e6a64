//! The Timoshenko beam element with interdependent interpolation (Friedman & Kosmatka 1993,
//! "An improved two-node Timoshenko beam finite element", Computers & Structures 47(3)):
//! the transverse displacement is cubic and the rotation quadratic, tied so that the
//! element satisfies the homogeneous equilibrium equations exactly. It is free of shear
//! locking and exact for point loads at the nodes of prismatic segments. With
//! Φ = 12 EI / (κ G A h²),
//!
//! ```text
//!               EI      ⎡ 12     6h       −12    6h      ⎤
//!   K_e = ───────────── ⎢ 6h   (4+Φ)h²   −6h   (2−Φ)h²   ⎥
//!          (1+Φ) h³     ⎢−12    −6h       12    −6h      ⎥
//!                       ⎣ 6h   (2−Φ)h²   −6h   (4+Φ)h²   ⎦
//! ```
//!
//! and the consistent mass M_e = M_ρA + M_ρI of translation and rotary inertia (the same
//! reference, eq. 27-28), which reduce to the Euler-Bernoulli matrices as Φ → 0. The
//! design derivatives follow from A(x) and I(x) (Φ depends on both) by forward-mode
//! dual numbers: exact, with no step.

use super::element::{BeamElement, ElementProperties};
use nalgebra::Matrix4;
use std::ops::{Add, Div, Mul, Neg, Sub};

/// A number with its derivative: (value, d/dx).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Dual(f64, f64);

impl Add for Dual {
    type Output = Dual;
    fn add(self, o: Dual) -> Dual {
        Dual(self.0 + o.0, self.1 + o.1)
    }
}
impl Sub for Dual {
    type Output = Dual;
    fn sub(self, o: Dual) -> Dual {
        Dual(self.0 - o.0, self.1 - o.1)
    }
}
impl Mul for Dual {
    type Output = Dual;
    fn mul(self, o: Dual) -> Dual {
        Dual(self.0 * o.0, self.1 * o.0 + self.0 * o.1)
    }
}
impl Div for Dual {
    type Output = Dual;
    fn div(self, o: Dual) -> Dual {
        Dual(self.0 / o.0, (self.1 * o.0 - self.0 * o.1) / (o.0 * o.0))
    }
}
impl Neg for Dual {
    type Output = Dual;
    fn neg(self) -> Dual {
        Dual(-self.0, -self.1)
    }
}

fn c(v: f64) -> Dual {
    Dual(v, 0.0)
}

/// The element with the material's shear modulus and the section's shear coefficient κ.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Timoshenko {
    pub shear_modulus_pa: f64,
    pub shear_coefficient: f64,
}

/// A symmetric 4×4 matrix from its upper triangle (row by row).
fn symmetric(u: [Dual; 10]) -> [[Dual; 4]; 4] {
    let [a, b, c_, d, e, f, g, h, i, j] = u;
    [[a, b, c_, d], [b, e, f, g], [c_, f, h, i], [d, g, i, j]]
}

impl Timoshenko {
    /// Φ = 12 EI / (κ G A h²) with A and I carrying their design derivatives.
    fn phi(&self, p: &ElementProperties, a: Dual, i: Dual) -> Dual {
        let h = p.length_m;
        c(12.0 * p.youngs_modulus_pa) * i
            / (c(self.shear_coefficient * self.shear_modulus_pa * h * h) * a)
    }

    fn area_inertia(p: &ElementProperties) -> (Dual, Dual) {
        (
            Dual(p.section.area_m2, p.section.d_area),
            Dual(p.section.inertia_m4, p.section.d_inertia),
        )
    }

    fn stiffness_dual(&self, p: &ElementProperties) -> [[Dual; 4]; 4] {
        let (a, i) = Self::area_inertia(p);
        let phi = self.phi(p, a, i);
        let h = p.length_m;
        let s = c(p.youngs_modulus_pa) * i / ((c(1.0) + phi) * c(h * h * h));
        let k = symmetric([
            c(12.0),
            c(6.0 * h),
            c(-12.0),
            c(6.0 * h),
            (c(4.0) + phi) * c(h * h),
            c(-6.0 * h),
            (c(2.0) - phi) * c(h * h),
            c(12.0),
            c(-6.0 * h),
            (c(4.0) + phi) * c(h * h),
        ]);
        k.map(|row| row.map(|v| s * v))
    }

    fn mass_dual(&self, p: &ElementProperties) -> [[Dual; 4]; 4] {
        let (a, i) = Self::area_inertia(p);
        let phi = self.phi(p, a, i);
        let (h, rho) = (p.length_m, p.density_kg_m3);
        let p2 = phi * phi;
        let one = c(1.0) + phi;
        // Translation: ρAh / (210 (1+Φ)²) × [...]
        let t = c(rho * h) * a / (c(210.0) * one * one);
        let q = |x: f64, y: f64, z: f64| c(x) * p2 + c(y) * phi + c(z);
        let translation = symmetric([
            q(70.0, 147.0, 78.0),
            q(35.0, 77.0, 44.0) * c(h / 4.0),
            q(35.0, 63.0, 27.0),
            -q(35.0, 63.0, 26.0) * c(h / 4.0),
            q(7.0, 14.0, 8.0) * c(h * h / 4.0),
            q(35.0, 63.0, 26.0) * c(h / 4.0),
            -q(7.0, 14.0, 6.0) * c(h * h / 4.0),
            q(70.0, 147.0, 78.0),
            -q(35.0, 77.0, 44.0) * c(h / 4.0),
            q(7.0, 14.0, 8.0) * c(h * h / 4.0),
        ]);
        // Rotary inertia: ρI / (30 (1+Φ)² h) × [...]
        let r = c(rho) * i / (c(30.0 * h) * one * one);
        let b = (c(3.0) - c(15.0) * phi) * c(h);
        let rotary = symmetric([
            c(36.0),
            b,
            c(-36.0),
            b,
            q(10.0, 5.0, 4.0) * c(h * h),
            -b,
            q(5.0, -5.0, -1.0) * c(h * h),
            c(36.0),
            -b,
            q(10.0, 5.0, 4.0) * c(h * h),
        ]);
        let mut m = [[c(0.0); 4]; 4];
        for r_ in 0..4 {
            for k in 0..4 {
                m[r_][k] = t * translation[r_][k] + r * rotary[r_][k];
            }
        }
        m
    }
}

fn part(m: [[Dual; 4]; 4], derivative: bool) -> Matrix4<f64> {
    Matrix4::from_fn(|r, k| if derivative { m[r][k].1 } else { m[r][k].0 })
}

impl BeamElement for Timoshenko {
    fn stiffness(&self, p: &ElementProperties) -> Matrix4<f64> {
        part(self.stiffness_dual(p), false)
    }
    fn mass(&self, p: &ElementProperties) -> Matrix4<f64> {
        part(self.mass_dual(p), false)
    }
    fn stiffness_derivative(&self, p: &ElementProperties) -> Matrix4<f64> {
        part(self.stiffness_dual(p), true)
    }
    fn mass_derivative(&self, p: &ElementProperties) -> Matrix4<f64> {
        part(self.mass_dual(p), true)
    }
}

/// Shear coefficients κ (Cowper 1966, "The shear coefficient in Timoshenko's beam theory",
/// J. Appl. Mech. 33) with Poisson's ratio ν: solid circle 6(1+ν)/(7+6ν); tube of radius
/// ratio m = r_i/r_o 6(1+ν)(1+m²)² / ((7+6ν)(1+m²)² + (20+12ν)m²); and the solid rectangle's
/// 5/6 of seed 002 (after its refs. [34], [35]).
pub mod shear {
    pub fn solid_circle(nu: f64) -> f64 {
        6.0 * (1.0 + nu) / (7.0 + 6.0 * nu)
    }

    pub fn tube(nu: f64, m: f64) -> f64 {
        let s = (1.0 + m * m).powi(2);
        6.0 * (1.0 + nu) * s / ((7.0 + 6.0 * nu) * s + (20.0 + 12.0 * nu) * m * m)
    }

    pub fn rectangle() -> f64 {
        5.0 / 6.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fem::element::EulerBernoulli;
    use crate::fem::section::SectionProperties;

    fn props(x: f64) -> ElementProperties {
        let d = x;
        let area = std::f64::consts::PI * d * d / 4.0;
        let inertia = std::f64::consts::PI * d.powi(4) / 64.0;
        ElementProperties {
            length_m: 0.05,
            youngs_modulus_pa: 71.1e9,
            density_kg_m3: 2710.0,
            section: SectionProperties {
                area_m2: area,
                inertia_m4: inertia,
                d_area: std::f64::consts::PI * d / 2.0,
                d_inertia: std::f64::consts::PI * d.powi(3) / 16.0,
            },
        }
    }

    const ELEMENT: Timoshenko = Timoshenko {
        shear_modulus_pa: 26.7e9,
        shear_coefficient: 0.9,
    };

    #[test]
    fn tends_to_euler_bernoulli_as_the_shear_stiffness_grows() {
        let p = props(0.01);
        let stiff = Timoshenko {
            shear_modulus_pa: 1e30,
            ..ELEMENT
        };
        let (kt, ke) = (stiff.stiffness(&p), EulerBernoulli.stiffness(&p));
        assert!((kt - ke).norm() < 1e-12 * ke.norm());
        // The mass keeps the rotary inertia, which the Euler-Bernoulli element leaves out.
        let rotary = (stiff.mass(&p) - EulerBernoulli.mass(&p)).norm();
        let expected = p.density_kg_m3 * p.section.inertia_m4 / p.length_m;
        // ‖ρI/(30h) [36 … ]‖ ≈ 2.4 ρI/h.
        assert!(
            rotary > 2.0 * expected && rotary < 3.0 * expected,
            "{rotary} {expected}"
        );
    }

    #[test]
    fn derivatives_match_central_differences() {
        let x = 0.012;
        let h = 1e-6 * x;
        for (analytic, f) in [
            (
                ELEMENT.stiffness_derivative(&props(x)),
                (ELEMENT.stiffness(&props(x + h)) - ELEMENT.stiffness(&props(x - h))) / (2.0 * h),
            ),
            (
                ELEMENT.mass_derivative(&props(x)),
                (ELEMENT.mass(&props(x + h)) - ELEMENT.mass(&props(x - h))) / (2.0 * h),
            ),
        ] {
            assert!(
                (analytic - f).norm() < 1e-7 * analytic.norm(),
                "{analytic} vs {f}"
            );
        }
    }

    /// The interdependent shape functions (Friedman & Kosmatka 1993, eq. 18-19) at ξ = x/h:
    /// (N_w, N_θ).
    fn shapes(xi: f64, h: f64, phi: f64) -> ([f64; 4], [f64; 4]) {
        let d = 1.0 + phi;
        let w = [
            (2.0 * xi.powi(3) - 3.0 * xi * xi - phi * xi + 1.0 + phi) / d,
            h * (xi.powi(3) - (2.0 + phi / 2.0) * xi * xi + (1.0 + phi / 2.0) * xi) / d,
            -(2.0 * xi.powi(3) - 3.0 * xi * xi - phi * xi) / d,
            h * (xi.powi(3) - (1.0 - phi / 2.0) * xi * xi - phi / 2.0 * xi) / d,
        ];
        let t = [
            6.0 * (xi * xi - xi) / (d * h),
            (3.0 * xi * xi - (4.0 + phi) * xi + 1.0 + phi) / d,
            -6.0 * (xi * xi - xi) / (d * h),
            (3.0 * xi * xi - (2.0 - phi) * xi) / d,
        ];
        (w, t)
    }

    #[test]
    fn mass_is_the_consistent_mass_of_the_shape_functions() {
        // ρA ∫ N_wᵀ N_w dx + ρI ∫ N_θᵀ N_θ dx by 6-point Gauss–Legendre (exact for these
        // degree-6 integrands).
        let p = props(0.02);
        let h = p.length_m;
        let phi = 12.0 * p.youngs_modulus_pa * p.section.inertia_m4
            / (ELEMENT.shear_coefficient * ELEMENT.shear_modulus_pa * p.section.area_m2 * h * h);
        let nodes = [
            (0.238_619_186_083_197, 0.467_913_934_572_691),
            (0.6612093864662645, 0.3607615730481386),
            (0.932_469_514_203_152, 0.171_324_492_379_170),
        ];
        let mut m = Matrix4::zeros();
        for (x, wgt) in nodes.iter().flat_map(|&(x, w)| [(x, w), (-x, w)]) {
            let xi = 0.5 * (x + 1.0);
            let (nw, nt) = shapes(xi, h, phi);
            for r in 0..4 {
                for k in 0..4 {
                    m[(r, k)] += 0.5
                        * h
                        * wgt
                        * (p.density_kg_m3 * p.section.area_m2 * nw[r] * nw[k]
                            + p.density_kg_m3 * p.section.inertia_m4 * nt[r] * nt[k]);
                }
            }
        }
        let closed = ELEMENT.mass(&p);
        assert!(
            (m - closed).norm() < 1e-12 * closed.norm(),
            "{m} vs {closed} (Φ = {phi})"
        );
    }

    #[test]
    fn shear_coefficients() {
        assert!((shear::solid_circle(0.3) - 0.8864).abs() < 1e-4);
        // A tube of vanishing bore is the solid circle; a thin tube tends to 0.5 (ν = 0).
        assert!((shear::tube(0.3, 0.0) - shear::solid_circle(0.3)).abs() < 1e-15);
        assert!((shear::tube(0.0, 1.0) - 0.5).abs() < 1e-12);
    }
}
