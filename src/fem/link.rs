//! A flexible link: its length, material, section kind, mesh and design.

use super::element::ElementProperties;
use super::section::{Section, Wall};
use crate::error::{require_positive, Error, Result};
use serde::{Deserialize, Serialize};

/// Isotropic, linear elastic material.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Material {
    /// Young's modulus E in Pa.
    pub youngs_modulus_pa: f64,
    /// Density ρ in kg/m³.
    pub density_kg_m3: f64,
    /// Shear modulus G in Pa (only shear-deformable elements use it).
    pub shear_modulus_pa: Option<f64>,
}

impl Material {
    /// Aluminium as in the thesis (E = 71.1 GPa, ρ = 2710 kg/m³).
    pub fn thesis_aluminium() -> Self {
        Material {
            youngs_modulus_pa: 71.1e9,
            density_kg_m3: 2710.0,
            shear_modulus_pa: Some(26.2e9),
        }
    }

    pub fn validate(&self) -> Result<()> {
        require_positive("material.youngs_modulus_pa", self.youngs_modulus_pa)?;
        require_positive("material.density_kg_m3", self.density_kg_m3)?;
        if let Some(g) = self.shear_modulus_pa {
            require_positive("material.shear_modulus_pa", g)?;
        }
        Ok(())
    }
}

/// The beam theory of a link's elements.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum BeamTheory {
    /// Slender: no shear deformation, no rotary inertia (thesis eq. 4.1, 4.2).
    #[default]
    EulerBernoulli,
    /// Shear deformation and rotary inertia, with shear coefficient κ (the material's
    /// shear modulus must be given).
    Timoshenko { shear_coefficient: f64 },
    /// A rigid body (links of an arm only): its elements carry the consistent mass of the
    /// section, which for rigid motions is the body's exact kinetic energy (mass ρAL,
    /// inertia ρAL³/3 about the root), and no stiffness.
    Rigid,
}

/// A link split into beam elements, each with its own value of the section's design
/// variable. Node 0 is the root (at the hub or the clamp), node n the tip.
#[derive(Clone, Debug, PartialEq)]
pub struct Link {
    pub material: Material,
    pub section: Section,
    pub theory: BeamTheory,
    /// Element lengths h_e in m, root to tip; their sum is the link length.
    pub element_lengths_m: Vec<f64>,
    /// Design variable of each element in m (diameter, outer diameter or height).
    pub design: Vec<f64>,
    /// The second design variable of each element, where the section has one: a
    /// rectangle's width (m) or a tube's wall-thickness ratio t/D (`None`: the section's
    /// one width or wall everywhere).
    pub second_sizes: Option<Vec<f64>>,
}

/// Which design variable of an element a derivative is taken with respect to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum DesignVariable {
    /// The section's size across the plane of bending (diameter, outer diameter, height).
    #[default]
    Primary,
    /// The second size of the section: a rectangle's width, a tube's wall-thickness ratio.
    Second,
}

impl Link {
    /// Whether the link is a rigid body ([`BeamTheory::Rigid`], arms only).
    pub fn is_rigid(&self) -> bool {
        self.theory == BeamTheory::Rigid
    }

    /// The element of the link's beam theory (a rigid link's elements only lend their
    /// consistent mass: the Euler-Bernoulli element's).
    pub fn element(&self) -> Result<std::sync::Arc<dyn super::BeamElement>> {
        use super::timoshenko::Timoshenko;
        Ok(match self.theory {
            BeamTheory::EulerBernoulli | BeamTheory::Rigid => {
                std::sync::Arc::new(super::EulerBernoulli)
            }
            BeamTheory::Timoshenko { shear_coefficient } => std::sync::Arc::new(Timoshenko {
                shear_modulus_pa: self.material.shear_modulus_pa.ok_or_else(|| {
                    Error::invalid(
                        "link.material.shear_modulus_pa",
                        "missing: the Timoshenko element needs the shear modulus",
                    )
                })?,
                shear_coefficient,
            }),
        })
    }

    /// A uniform link of `n` equal elements, all with design value `x`.
    pub fn uniform(
        length_m: f64,
        material: Material,
        section: Section,
        n: usize,
        x: f64,
    ) -> Result<Self> {
        require_positive("link.length_m", length_m)?;
        if n == 0 {
            return Err(Error::invalid("link.elements", "must be at least 1, got 0"));
        }
        let link = Link {
            material,
            section,
            theory: BeamTheory::EulerBernoulli,
            element_lengths_m: vec![length_m / n as f64; n],
            design: vec![x; n],
            second_sizes: None,
        };
        link.validate()?;
        Ok(link)
    }

    /// Check every value; errors name the offending field.
    pub fn validate(&self) -> Result<()> {
        self.material.validate()?;
        self.section.validate()?;
        if self.element_lengths_m.is_empty() {
            return Err(Error::invalid("link.elements", "must be at least 1, got 0"));
        }
        for (e, &h) in self.element_lengths_m.iter().enumerate() {
            // Field names are formatted only for a value that fails (see validate_design).
            if !(h.is_finite() && h > 0.0) {
                require_positive(&format!("link.element_lengths_m[{e}]"), h)?;
            }
        }
        if self.design.len() != self.element_lengths_m.len() {
            return Err(Error::invalid(
                "link.design",
                format!(
                    "has {} values for {} elements",
                    self.design.len(),
                    self.element_lengths_m.len()
                ),
            ));
        }
        if let Some(sizes) = &self.second_sizes {
            let (field, max) = match self.section {
                Section::Rectangular { .. } => ("link.section.widths_m", f64::INFINITY),
                Section::HollowCircular(Wall::ThicknessRatio(_)) => {
                    ("link.section.wall_thickness_ratios", 0.5)
                }
                _ => {
                    return Err(Error::invalid(
                        "link.section",
                        "a second size per element belongs to a rectangle (widths) or a tube \
                         with a wall-thickness ratio",
                    ))
                }
            };
            if sizes.len() != self.element_lengths_m.len() {
                return Err(Error::invalid(
                    field,
                    format!(
                        "has {} values for {} elements",
                        sizes.len(),
                        self.element_lengths_m.len()
                    ),
                ));
            }
            for (e, &b) in sizes.iter().enumerate() {
                if !(b.is_finite() && b > 0.0) {
                    require_positive(&format!("{field}[{e}]"), b)?;
                }
                if !(b.is_finite() && b < max) {
                    return Err(Error::invalid(
                        format!("{field}[{e}]"),
                        format!("must be finite and below {max}, got {b}"),
                    ));
                }
            }
        }
        self.validate_design(&self.design)
    }

    /// The section of element `e` (its own width where widths vary).
    pub fn section_of(&self, e: usize) -> Section {
        match (&self.second_sizes, self.section) {
            (Some(w), Section::Rectangular { .. }) => Section::Rectangular { width_m: w[e] },
            (Some(r), Section::HollowCircular(Wall::ThicknessRatio(_))) => {
                Section::HollowCircular(Wall::ThicknessRatio(r[e]))
            }
            (_, s) => s,
        }
    }

    /// Whether the elements have a second design variable (their widths).
    pub fn has_width_variables(&self) -> bool {
        self.second_sizes.is_some()
    }

    /// Check a design vector against the section kind (finite, above the smallest
    /// admissible value).
    pub fn validate_design(&self, design: &[f64]) -> Result<()> {
        let name = self.section.design_name();
        let min = self.section.min_design();
        for (e, &x) in design.iter().enumerate() {
            // The field name is formatted only for a value that fails (this runs on every
            // evaluation; formatting 2000 names cost a tenth of a 2000-element one).
            if !(x.is_finite() && x > 0.0) {
                require_positive(&format!("link.section.{name}[{e}]"), x)?;
            }
            if x <= min {
                return Err(Error::invalid(
                    format!("link.section.{name}[{e}]"),
                    format!("must exceed twice the wall thickness ({min}), got {x}"),
                ));
            }
        }
        Ok(())
    }

    pub fn n_elements(&self) -> usize {
        self.element_lengths_m.len()
    }

    pub fn length_m(&self) -> f64 {
        self.element_lengths_m.iter().sum()
    }

    /// Axial positions of the n + 1 nodes, measured from the root.
    pub fn node_positions_m(&self) -> Vec<f64> {
        let mut x = Vec::with_capacity(self.n_elements() + 1);
        let mut s = 0.0;
        x.push(0.0);
        for &h in &self.element_lengths_m {
            s += h;
            x.push(s);
        }
        x
    }

    /// Properties of element `e` at design value `x`.
    pub fn element_properties_at(&self, e: usize, x: f64) -> ElementProperties {
        ElementProperties {
            length_m: self.element_lengths_m[e],
            youngs_modulus_pa: self.material.youngs_modulus_pa,
            density_kg_m3: self.material.density_kg_m3,
            section: self.section_of(e).properties(x),
        }
    }

    /// Properties of element `e` at the current design with the derivatives (d_area,
    /// d_inertia) taken with respect to `variable`.
    pub fn element_properties_for(&self, e: usize, variable: DesignVariable) -> ElementProperties {
        let mut p = self.element_properties(e);
        if variable == DesignVariable::Second {
            let x = self.design[e];
            match self.section_of(e) {
                // A = b h, I = b h³/12: both linear in b.
                Section::Rectangular { .. } => {
                    p.section.d_area = x;
                    p.section.d_inertia = x.powi(3) / 12.0;
                }
                // A = πD²/4 (1 − k²), I = πD⁴/64 (1 − k⁴) with k = 1 − 2r.
                Section::HollowCircular(Wall::ThicknessRatio(r)) => {
                    let k = 1.0 - 2.0 * r;
                    p.section.d_area = std::f64::consts::PI * x * x * k;
                    p.section.d_inertia = std::f64::consts::PI * x.powi(4) * k.powi(3) / 8.0;
                }
                _ => {
                    p.section.d_area = 0.0;
                    p.section.d_inertia = 0.0;
                }
            }
        }
        p
    }

    /// Properties of element `e` at the link's current design.
    pub fn element_properties(&self, e: usize) -> ElementProperties {
        self.element_properties_at(e, self.design[e])
    }

    /// Link mass Σ ρ A_e h_e in kg.
    pub fn mass_kg(&self) -> f64 {
        (0..self.n_elements())
            .map(|e| {
                let p = self.element_properties(e);
                p.density_kg_m3 * p.section.area_m2 * p.length_m
            })
            .sum()
    }

    /// ∂(mass)/∂x_e for every element, in kg/m.
    pub fn mass_gradient(&self) -> Vec<f64> {
        (0..self.n_elements())
            .map(|e| {
                let p = self.element_properties(e);
                p.density_kg_m3 * p.section.d_area * p.length_m
            })
            .collect()
    }

    /// The same link with other second sizes (widths or wall-thickness ratios).
    pub fn with_widths(&self, second_sizes: Option<Vec<f64>>) -> Result<Link> {
        let link = Link {
            second_sizes,
            ..self.clone()
        };
        link.validate()?;
        Ok(link)
    }

    /// The same link with another design.
    pub fn with_design(&self, design: Vec<f64>) -> Result<Link> {
        let link = Link {
            design,
            ..self.clone()
        };
        link.validate()?;
        Ok(link)
    }

    /// For each position (m from the root), the element (0-based) that holds it; a
    /// position on a node goes to the element before it, one beyond the tip to the last.
    fn elements_holding(&self, positions: impl Iterator<Item = f64>) -> Vec<usize> {
        let nodes = self.node_positions_m();
        positions
            .map(|x| {
                nodes[1..]
                    .partition_point(|&p| p < x)
                    .min(self.n_elements() - 1)
            })
            .collect()
    }

    /// This link's design sampled at the midpoints of `other`'s elements: a design for
    /// `other`'s mesh (the link's own length assumed the same).
    pub fn design_at_midpoints_of(&self, other: &Link) -> Vec<f64> {
        let nodes = other.node_positions_m();
        let midpoints = nodes.windows(2).map(|w| 0.5 * (w[0] + w[1]));
        self.elements_holding(midpoints)
            .into_iter()
            .map(|e| self.design[e])
            .collect()
    }

    /// The same link split into `n` equal elements, with the design sampled at the new
    /// element midpoints (used by `--elements` overrides).
    pub fn remeshed(&self, n: usize) -> Result<Link> {
        if n == 0 {
            return Err(Error::invalid("--elements", "must be at least 1, got 0"));
        }
        let h = self.length_m() / n as f64;
        let elements = self.elements_holding((0..n).map(|i| (i as f64 + 0.5) * h));
        let design = elements.iter().map(|&e| self.design[e]).collect();
        let second_sizes = self
            .second_sizes
            .as_ref()
            .map(|w| elements.iter().map(|&e| w[e]).collect());
        let link = Link {
            material: self.material,
            section: self.section,
            theory: self.theory,
            element_lengths_m: vec![h; n],
            design,
            second_sizes,
        };
        link.validate()?;
        Ok(link)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_design_sampled_onto_another_mesh_takes_the_element_at_each_midpoint() {
        let aluminium = Material {
            youngs_modulus_pa: 70e9,
            density_kg_m3: 2700.0,
            shear_modulus_pa: None,
        };
        let coarse = Link::uniform(1.0, aluminium, Section::SolidCircular, 2, 0.01)
            .unwrap()
            .with_design(vec![0.02, 0.01])
            .unwrap();
        // Midpoints 0.125, 0.375, 0.625, 0.875 m.
        let fine = coarse.remeshed(4).unwrap();
        assert_eq!(
            coarse.design_at_midpoints_of(&fine),
            [0.02, 0.02, 0.01, 0.01]
        );
        assert_eq!(fine.design, coarse.design_at_midpoints_of(&fine));
        // Midpoints 0.3, 0.7, 0.9 m of an uneven mesh.
        let uneven = Link {
            element_lengths_m: vec![0.6, 0.2, 0.2],
            design: vec![0.03; 3],
            ..coarse.clone()
        };
        assert_eq!(coarse.design_at_midpoints_of(&uneven), [0.02, 0.01, 0.01]);
    }
}
