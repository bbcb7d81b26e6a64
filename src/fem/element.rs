//! Beam elements: stiffness and mass matrices of one element and their derivatives.
//!
//! Each element has two nodes with a transverse deflection `w` and a slope `θ = dw/dx`, so
//! its local vector is `u = [w₁, θ₁, w₂, θ₂]`. Elements are kept behind the
//! [`BeamElement`] trait so that an element with shear deformation can be added without
//! touching assembly.

use super::section::SectionProperties;
use nalgebra::{Matrix2, Matrix4, Vector4};

/// Everything an element needs to know about its piece of the link.
#[derive(Clone, Copy, Debug)]
pub struct ElementProperties {
    /// Element length h in m.
    pub length_m: f64,
    /// Young's modulus E in Pa.
    pub youngs_modulus_pa: f64,
    /// Density ρ in kg/m³.
    pub density_kg_m3: f64,
    /// Area, second moment of area and their derivatives with respect to the design variable.
    pub section: SectionProperties,
}

/// A two-node beam element in bending.
pub trait BeamElement: Send + Sync {
    /// Element stiffness matrix K_e (N/m, N, N·m per unit of the local DOFs).
    fn stiffness(&self, p: &ElementProperties) -> Matrix4<f64>;
    /// Element consistent mass matrix M_e (kg, kg·m, kg·m²).
    fn mass(&self, p: &ElementProperties) -> Matrix4<f64>;
    /// ∂K_e/∂x, the derivative with respect to the element's design variable.
    fn stiffness_derivative(&self, p: &ElementProperties) -> Matrix4<f64>;
    /// ∂M_e/∂x.
    fn mass_derivative(&self, p: &ElementProperties) -> Matrix4<f64>;
    /// `uᵀ K_e u`, twice the strain energy of the element for local displacements `u`.
    ///
    /// Elements override this to evaluate it without the cancellation that `uᵀ K_e u`
    /// suffers when `u` is close to a rigid motion of the element (as it is for every element
    /// of a fine mesh): the lowest eigenvalues are taken as Rayleigh quotients of these sums.
    fn strain_energy2(&self, p: &ElementProperties, u: &Vector4<f64>) -> f64 {
        (u.transpose() * self.stiffness(p) * u)[(0, 0)]
    }
    /// `aᵀ (∂K_e/∂x) b`, the design derivative of the element's strain bilinear form: what
    /// eigenvalue and adjoint sensitivities assemble element by element.
    fn stiffness_derivative_form(
        &self,
        p: &ElementProperties,
        a: &Vector4<f64>,
        b: &Vector4<f64>,
    ) -> f64 {
        (a.transpose() * self.stiffness_derivative(p) * b)[(0, 0)]
    }
    /// `uᵀ (∂M_e/∂x) u`.
    fn mass_derivative_form(&self, p: &ElementProperties, u: &Vector4<f64>) -> f64 {
        (u.transpose() * self.mass_derivative(p) * u)[(0, 0)]
    }
    /// Flexibility of the element as a cantilever clamped at its first node: the inverse of
    /// the (w₂, θ₂) block of K_e. The solvers in chain coordinates apply it (see
    /// [`crate::fem::chain`]).
    fn clamped_flexibility(&self, p: &ElementProperties) -> Matrix2<f64> {
        let k = self.stiffness(p);
        let block = Matrix2::new(k[(2, 2)], k[(2, 3)], k[(3, 2)], k[(3, 3)]);
        block
            .try_inverse()
            .unwrap_or_else(|| Matrix2::from_element(f64::NAN))
    }
}

/// The Euler-Bernoulli element with Hermite cubic shape functions (thesis eq. 4.1, 4.2)
/// and consistent mass.
///
/// With ξ = x/h the shape functions are N₁ = 1 − 3ξ² + 2ξ³, N₂ = h(ξ − 2ξ² + ξ³),
/// N₃ = 3ξ² − 2ξ³, N₄ = h(ξ³ − ξ²). Then
///
/// ```text
///          EI  ⎡ 12   6h  −12   6h ⎤             ρAh ⎡ 156   22h   54  −13h ⎤
///   K_e = ──── ⎢ 6h  4h²  −6h  2h² ⎥      M_e = ──── ⎢ 22h   4h²  13h  −3h² ⎥
///          h³  ⎢−12  −6h   12  −6h ⎥             420 ⎢  54   13h  156  −22h ⎥
///              ⎣ 6h  2h²  −6h  4h² ⎦                 ⎣−13h  −3h² −22h   4h² ⎦
/// ```
///
/// (thesis eq. 4.16 for K_e). Both are linear in EI and ρA, so their derivatives with
/// respect to the design variable are the same matrices scaled by E·dI/dx and ρ·dA/dx.
#[derive(Clone, Copy, Debug, Default)]
pub struct EulerBernoulli;

impl EulerBernoulli {
    /// K_e for EI = 1.
    fn unit_stiffness(h: f64) -> Matrix4<f64> {
        let (h2, h3) = (h * h, h * h * h);
        Matrix4::new(
            12.0,
            6.0 * h,
            -12.0,
            6.0 * h,
            6.0 * h,
            4.0 * h2,
            -6.0 * h,
            2.0 * h2,
            -12.0,
            -6.0 * h,
            12.0,
            -6.0 * h,
            6.0 * h,
            2.0 * h2,
            -6.0 * h,
            4.0 * h2,
        ) / h3
    }

    /// M_e for ρA = 1.
    fn unit_mass(h: f64) -> Matrix4<f64> {
        let h2 = h * h;
        Matrix4::new(
            156.0,
            22.0 * h,
            54.0,
            -13.0 * h,
            22.0 * h,
            4.0 * h2,
            13.0 * h,
            -3.0 * h2,
            54.0,
            13.0 * h,
            156.0,
            -22.0 * h,
            -13.0 * h,
            -3.0 * h2,
            -22.0 * h,
            4.0 * h2,
        ) * (h / 420.0)
    }

    /// Curvatures w″ at the two ends of the element for local displacements `u`.
    ///
    /// w″(0) = (6(w₂ − w₁)/h − 4θ₁ − 2θ₂)/h and w″(h) = (−6(w₂ − w₁)/h + 2θ₁ + 4θ₂)/h;
    /// the curvature is linear along the element.
    pub fn end_curvatures(h: f64, u: &Vector4<f64>) -> (f64, f64) {
        let chord = (u[2] - u[0]) / h;
        let k0 = (6.0 * chord - 4.0 * u[1] - 2.0 * u[3]) / h;
        let k1 = (-6.0 * chord + 2.0 * u[1] + 4.0 * u[3]) / h;
        (k0, k1)
    }
}

impl BeamElement for EulerBernoulli {
    fn stiffness(&self, p: &ElementProperties) -> Matrix4<f64> {
        Self::unit_stiffness(p.length_m) * (p.youngs_modulus_pa * p.section.inertia_m4)
    }

    fn mass(&self, p: &ElementProperties) -> Matrix4<f64> {
        Self::unit_mass(p.length_m) * (p.density_kg_m3 * p.section.area_m2)
    }

    fn stiffness_derivative(&self, p: &ElementProperties) -> Matrix4<f64> {
        Self::unit_stiffness(p.length_m) * (p.youngs_modulus_pa * p.section.d_inertia)
    }

    fn mass_derivative(&self, p: &ElementProperties) -> Matrix4<f64> {
        Self::unit_mass(p.length_m) * (p.density_kg_m3 * p.section.d_area)
    }

    /// `∫ EI (w″)² dx` for a curvature varying linearly from κ₀ to κ₁:
    /// EI·h·(κ₀² + κ₀κ₁ + κ₁²)/3, written as the sum of squares
    /// EI·h·(¾(κ₀ + κ₁)² + ¼(κ₀ − κ₁)²)/3 so that no term cancels.
    /// Closed form: tip deflection and rotation of a cantilever of length h under a unit
    /// tip force and moment, `[[h³/3, h²/2], [h²/2, h]] / EI`.
    fn clamped_flexibility(&self, p: &ElementProperties) -> Matrix2<f64> {
        let h = p.length_m;
        let ei = p.youngs_modulus_pa * p.section.inertia_m4;
        Matrix2::new(h * h * h / 3.0, h * h / 2.0, h * h / 2.0, h) / ei
    }

    /// K_e is linear in I, so `aᵀ ∂K_e b = (dI/dx / I)·aᵀ K_e b`, with the bilinear form
    /// EI·h/3·(κ₀ᵃκ₀ᵇ + ½(κ₀ᵃκ₁ᵇ + κ₁ᵃκ₀ᵇ) + κ₁ᵃκ₁ᵇ) taken from end curvatures.
    fn stiffness_derivative_form(
        &self,
        p: &ElementProperties,
        a: &Vector4<f64>,
        b: &Vector4<f64>,
    ) -> f64 {
        let h = p.length_m;
        let (a0, a1) = Self::end_curvatures(h, a);
        let (b0, b1) = Self::end_curvatures(h, b);
        p.youngs_modulus_pa * p.section.d_inertia * h / 3.0
            * (a0 * b0 + 0.5 * (a0 * b1 + a1 * b0) + a1 * b1)
    }

    fn strain_energy2(&self, p: &ElementProperties, u: &Vector4<f64>) -> f64 {
        let (k0, k1) = Self::end_curvatures(p.length_m, u);
        let (s, d) = (k0 + k1, k0 - k1);
        p.youngs_modulus_pa * p.section.inertia_m4 * p.length_m * (0.75 * s * s + 0.25 * d * d)
            / 3.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fem::section::Section;

    fn props() -> ElementProperties {
        ElementProperties {
            length_m: 0.0375,
            youngs_modulus_pa: 71.1e9,
            density_kg_m3: 2710.0,
            section: Section::SolidCircular.properties(0.01),
        }
    }

    #[test]
    fn matrices_are_symmetric_and_rigid_motions_store_no_energy() {
        let p = props();
        let k = EulerBernoulli.stiffness(&p);
        let m = EulerBernoulli.mass(&p);
        assert!((k - k.transpose()).abs().max() == 0.0);
        assert!((m - m.transpose()).abs().max() == 0.0);
        let h = p.length_m;
        // Translation and rotation about the first node.
        for u in [
            Vector4::new(1.0, 0.0, 1.0, 0.0),
            Vector4::new(0.0, 1.0, h, 1.0),
        ] {
            let f = k * u;
            assert!(f.abs().max() <= 1e-12 * k.abs().max());
        }
        // The mass matrix integrates ρA over the element for a rigid translation.
        let t = Vector4::new(1.0, 0.0, 1.0, 0.0);
        let total = (t.transpose() * m * t)[(0, 0)];
        let exact = p.density_kg_m3 * p.section.area_m2 * h;
        assert!((total - exact).abs() <= 1e-14 * exact);
    }

    #[test]
    fn strain_energy_matches_quadratic_form() {
        let p = props();
        let k = EulerBernoulli.stiffness(&p);
        for u in [
            Vector4::new(1e-3, 0.02, -2e-3, 0.05),
            Vector4::new(0.3, -1.0, 0.1, 2.0),
            Vector4::new(0.0, 1.0, 0.0, -1.0),
        ] {
            let direct = (u.transpose() * k * u)[(0, 0)];
            let energy = EulerBernoulli.strain_energy2(&p, &u);
            assert!(
                (direct - energy).abs() <= 1e-12 * direct.abs(),
                "{direct} {energy}"
            );
        }
    }

    #[test]
    fn derivatives_scale_with_section_derivatives() {
        let mut p = props();
        let x = 0.01;
        let dx = 1e-7;
        p.section = Section::SolidCircular.properties(x + dx);
        let kp = EulerBernoulli.stiffness(&p);
        let mp = EulerBernoulli.mass(&p);
        p.section = Section::SolidCircular.properties(x - dx);
        let km = EulerBernoulli.stiffness(&p);
        let mm = EulerBernoulli.mass(&p);
        p.section = Section::SolidCircular.properties(x);
        let dk = EulerBernoulli.stiffness_derivative(&p);
        let dm = EulerBernoulli.mass_derivative(&p);
        assert!(((kp - km) / (2.0 * dx) - dk).abs().max() <= 1e-7 * dk.abs().max());
        assert!(((mp - mm) / (2.0 * dx) - dm).abs().max() <= 1e-7 * dm.abs().max());
    }
}
