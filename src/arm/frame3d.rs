//! The spatial frame element: a straight two-node beam with axial stretch, torsion and
//! bending in its two principal planes, each bending plane a planar element of
//! [`crate::fem`] (Euler-Bernoulli, or Timoshenko with shear and rotary inertia).
//!
//! # Local DOFs
//! Per node (u, v, w, θx, θy, θz) along the element's principal axes: x along the element,
//! y and z the section's principal axes. Node 1 holds local DOFs 0–5, node 2 6–11.
//! - u: the bar, EA/h·[[1, −1], [−1, 1]], consistent mass ρAh/6·[[2, 1], [1, 2]];
//! - θx: torsion, GJ/h·[[1, −1], [−1, 1]], mass ρI_p h/6·[[2, 1], [1, 2]] (I_p = I_y + I_z,
//!   the section's polar moment, which carries the torsional inertia);
//! - (v, θz): bending in the x–y plane with I_z = ∫y² dA; θz = dv/dx, the planar element's
//!   (w, θ) as they are;
//! - (w, θy): bending in the x–z plane with I_y = ∫z² dA; θy = −dw/dx, so the planar
//!   element's θ is −θy and its rotation rows and columns change sign.
//!
//! # Design variable
//! Every element carries a scale s of its section, geometrically similar to the reference
//! section: A = s A₀ and every second moment (I_y, I_z, J, I_p) = s² times its reference.
//! The mass is linear in s; the derivatives below are with respect to s.

use crate::fem::{BeamElement, ElementProperties, SectionProperties};
use nalgebra::{Matrix4, SMatrix};

/// 12 × 12 element matrices.
pub type Matrix12 = SMatrix<f64, 12, 12>;

/// A section given by its properties (the shape is not needed for the frame element).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameSection {
    /// A in m².
    pub area_m2: f64,
    /// I_y = ∫z² dA in m⁴: bending in the x–z plane (deflection along z).
    pub iy_m4: f64,
    /// I_z = ∫y² dA in m⁴: bending in the x–y plane (deflection along y).
    pub iz_m4: f64,
    /// Saint-Venant torsion constant J in m⁴ (the polar moment for a circle).
    pub torsion_m4: f64,
    /// The distances (c_y, c_z) from the centroid to the outermost fibres along the
    /// section's y and z axes, m (for stresses; scaled as a linear size, √s). The stress
    /// points are the four corners (±c_y, ±c_z): exact for rectangles and I or box
    /// sections, an upper bound for round ones (by up to √2 under skew bending).
    pub fibre_m: Option<[f64; 2]>,
}

/// One element's data: length, material and the section at its scale.
#[derive(Clone, Copy, Debug)]
pub struct FrameElementData {
    pub length_m: f64,
    pub youngs_modulus_pa: f64,
    pub shear_modulus_pa: f64,
    pub density_kg_m3: f64,
    pub reference: FrameSection,
    /// The section's scale s (1: the reference section).
    pub scale: f64,
}

/// Bending-plane element properties with I (the plane's second moment) at scale s and the
/// derivatives dA/ds = A₀, dI/ds = 2 s I₀.
fn plane(d: &FrameElementData, reference_inertia: f64) -> ElementProperties {
    let s = d.scale;
    ElementProperties {
        length_m: d.length_m,
        youngs_modulus_pa: d.youngs_modulus_pa,
        density_kg_m3: d.density_kg_m3,
        section: SectionProperties {
            area_m2: s * d.reference.area_m2,
            inertia_m4: s * s * reference_inertia,
            d_area: d.reference.area_m2,
            d_inertia: 2.0 * s * reference_inertia,
        },
    }
}

/// Which matrices to build: the element's, or their derivatives with respect to s.
#[derive(Clone, Copy, PartialEq)]
enum Part {
    Value,
    Derivative,
}

fn build(element: &dyn BeamElement, d: &FrameElementData, part: Part) -> (Matrix12, Matrix12) {
    let s = d.scale;
    let h = d.length_m;
    let r = &d.reference;
    let polar = r.iy_m4 + r.iz_m4;
    // Axial and torsional terms: A and the second moments at s, or their s-derivatives.
    let (area, second) = match part {
        Part::Value => (s * r.area_m2, s * s),
        Part::Derivative => (r.area_m2, 2.0 * s),
    };
    let ea = d.youngs_modulus_pa * area / h;
    let rah = d.density_kg_m3 * area * h;
    let gj = d.shear_modulus_pa * second * r.torsion_m4 / h;
    let rih = d.density_kg_m3 * second * polar * h;
    let mut k = Matrix12::zeros();
    let mut m = Matrix12::zeros();
    for (a, b, kv, mv) in [
        (0, 0, 1.0, 2.0),
        (1, 1, 1.0, 2.0),
        (0, 1, -1.0, 1.0),
        (1, 0, -1.0, 1.0),
    ] {
        k[(6 * a, 6 * b)] += ea * kv;
        m[(6 * a, 6 * b)] += rah * mv / 6.0;
        k[(6 * a + 3, 6 * b + 3)] += gj * kv;
        m[(6 * a + 3, 6 * b + 3)] += rih * mv / 6.0;
    }
    // The two bending planes: local DOFs of the planar (w₁, θ₁, w₂, θ₂) and their signs.
    for (inertia, dofs, signs) in [
        (r.iz_m4, [1usize, 5, 7, 11], [1.0, 1.0, 1.0, 1.0]),
        (r.iy_m4, [2usize, 4, 8, 10], [1.0, -1.0, 1.0, -1.0]),
    ] {
        let p = plane(d, inertia);
        let (kb, mb): (Matrix4<f64>, Matrix4<f64>) = match part {
            Part::Value => (element.stiffness(&p), element.mass(&p)),
            Part::Derivative => (
                element.stiffness_derivative(&p),
                element.mass_derivative(&p),
            ),
        };
        for i in 0..4 {
            for j in 0..4 {
                let sign = signs[i] * signs[j];
                k[(dofs[i], dofs[j])] += sign * kb[(i, j)];
                m[(dofs[i], dofs[j])] += sign * mb[(i, j)];
            }
        }
    }
    (k, m)
}

/// K_e and M_e in local DOFs.
pub fn matrices(element: &dyn BeamElement, d: &FrameElementData) -> (Matrix12, Matrix12) {
    build(element, d, Part::Value)
}

/// ∂K_e/∂s and ∂M_e/∂s in local DOFs.
pub fn derivatives(element: &dyn BeamElement, d: &FrameElementData) -> (Matrix12, Matrix12) {
    build(element, d, Part::Derivative)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fem::timoshenko::Timoshenko;
    use crate::fem::EulerBernoulli;

    fn data(scale: f64) -> FrameElementData {
        FrameElementData {
            length_m: 0.2,
            youngs_modulus_pa: 69e9,
            shear_modulus_pa: 26e9,
            density_kg_m3: 2710.0,
            reference: FrameSection {
                area_m2: 4.48e-3,
                iy_m4: 8.287e-6,
                iz_m4: 2.108e-5,
                torsion_m4: 2.9367e-5,
                fibre_m: None,
            },
            scale,
        }
    }

    #[test]
    fn rigid_motions_store_no_strain_energy() {
        let element = Timoshenko {
            shear_modulus_pa: 26e9,
            shear_coefficient: 5.0 / 6.0,
        };
        let (k, _) = matrices(&element, &data(1.3));
        let h = 0.2;
        // Translations along x, y, z; rotations about x, y (w = −x θy), z (v = x θz).
        let mut motions = Vec::new();
        for c in 0..4 {
            let mut u = nalgebra::SVector::<f64, 12>::zeros();
            u[c] = 1.0;
            u[6 + c] = 1.0;
            motions.push(u);
        }
        let mut ry = nalgebra::SVector::<f64, 12>::zeros();
        ry[4] = 1.0;
        ry[10] = 1.0;
        ry[8] = -h;
        motions.push(ry);
        let mut rz = nalgebra::SVector::<f64, 12>::zeros();
        rz[5] = 1.0;
        rz[11] = 1.0;
        rz[7] = h;
        motions.push(rz);
        let scale = k.abs().max();
        for u in motions {
            assert!(
                (k * u).abs().max() < 1e-12 * scale,
                "{}",
                (k * u).abs().max()
            );
        }
    }

    #[test]
    fn derivatives_match_central_differences() {
        for element in [
            &EulerBernoulli as &dyn BeamElement,
            &Timoshenko {
                shear_modulus_pa: 26e9,
                shear_coefficient: 5.0 / 6.0,
            },
        ] {
            let (s, step) = (0.8, 1e-6);
            let (dk, dm) = derivatives(element, &data(s));
            let (kp, mp) = matrices(element, &data(s + step));
            let (km, mm) = matrices(element, &data(s - step));
            let fk = (kp - km) / (2.0 * step);
            let fm = (mp - mm) / (2.0 * step);
            assert!((dk - fk).abs().max() < 1e-6 * dk.abs().max());
            assert!((dm - fm).abs().max() < 1e-6 * dm.abs().max());
        }
    }
}
