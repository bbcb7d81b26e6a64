//! Cross-sections of a link and their dependence on the design variable.
//!
//! Each element of a link carries one design variable `x` (a diameter, an outer diameter or
//! a height, in metres). A section kind turns `x` into the area `A(x)` and second moment of
//! area `I(x)` that the beam element needs, together with `dA/dx` and `dI/dx` for the
//! sensitivities.

use crate::error::{require_positive, Error, Result};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Area and second moment of area of one section, with their derivatives with respect to the
/// section's design variable.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SectionProperties {
    /// A in m².
    pub area_m2: f64,
    /// I in m⁴ (bending about the axis normal to the plane of motion).
    pub inertia_m4: f64,
    /// dA/dx in m.
    pub d_area: f64,
    /// dI/dx in m³.
    pub d_inertia: f64,
}

/// How the wall of a hollow circular section is fixed while its outer diameter varies.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Wall {
    /// Wall thickness t = ratio · D, so the section scales uniformly (0 < ratio < 0.5).
    ThicknessRatio(f64),
    /// A fixed wall thickness t in metres (the outer diameter must exceed 2t).
    Thickness(f64),
}

/// The kind of cross-section shared by all elements of a link.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Section {
    /// Solid circle; design variable: diameter d. A = πd²/4, I = πd⁴/64.
    SolidCircular,
    /// Circular tube; design variable: outer diameter D.
    HollowCircular(Wall),
    /// Rectangle of fixed width b (out of the plane of bending); design variable: height h.
    /// A = b·h, I = b·h³/12.
    Rectangular { width_m: f64 },
}

impl Section {
    /// Check the section's own parameters.
    pub fn validate(&self) -> Result<()> {
        match *self {
            Section::SolidCircular => Ok(()),
            Section::HollowCircular(Wall::ThicknessRatio(r)) => {
                require_positive("section.wall_thickness_ratio", r)?;
                if r >= 0.5 {
                    return Err(Error::invalid(
                        "section.wall_thickness_ratio",
                        format!("must be below 0.5 (a ratio of 0.5 is a solid section), got {r}"),
                    ));
                }
                Ok(())
            }
            Section::HollowCircular(Wall::Thickness(t)) => {
                require_positive("section.wall_thickness_m", t)
            }
            Section::Rectangular { width_m } => require_positive("section.width_m", width_m),
        }
    }

    /// The smallest admissible value of the design variable (exclusive): zero, or twice the
    /// wall thickness of a tube with a fixed wall.
    pub fn min_design(&self) -> f64 {
        match *self {
            Section::HollowCircular(Wall::Thickness(t)) => 2.0 * t,
            _ => 0.0,
        }
    }

    /// Name of the design variable, for tables and file headers.
    pub fn design_name(&self) -> &'static str {
        match self {
            Section::SolidCircular => "diameter_m",
            Section::HollowCircular(_) => "outer_diameter_m",
            Section::Rectangular { .. } => "height_m",
        }
    }

    /// The size of the section across the plane of bending (its diameter or height): what a
    /// profile plot draws. For every kind this is the design variable itself.
    pub fn depth(&self, x: f64) -> f64 {
        x
    }

    /// A, I and their derivatives at design value `x` (which the caller has validated to be
    /// above [`Section::min_design`]).
    pub fn properties(&self, x: f64) -> SectionProperties {
        match *self {
            Section::SolidCircular => SectionProperties {
                area_m2: PI * x * x / 4.0,
                inertia_m4: PI * x.powi(4) / 64.0,
                d_area: PI * x / 2.0,
                d_inertia: PI * x.powi(3) / 16.0,
            },
            Section::HollowCircular(Wall::ThicknessRatio(r)) => {
                // Inner diameter (1 - 2r)·D: both A and I keep the solid section's power law.
                let k = 1.0 - 2.0 * r;
                let fa = 1.0 - k * k;
                let fi = 1.0 - k.powi(4);
                SectionProperties {
                    area_m2: fa * PI * x * x / 4.0,
                    inertia_m4: fi * PI * x.powi(4) / 64.0,
                    d_area: fa * PI * x / 2.0,
                    d_inertia: fi * PI * x.powi(3) / 16.0,
                }
            }
            Section::HollowCircular(Wall::Thickness(t)) => {
                let di = x - 2.0 * t;
                SectionProperties {
                    // π/4 (D² − (D−2t)²) = π t (D − t), written without the cancellation.
                    area_m2: PI * t * (x - t),
                    inertia_m4: PI / 64.0 * (x.powi(4) - di.powi(4)),
                    d_area: PI * t,
                    d_inertia: PI / 16.0 * (x.powi(3) - di.powi(3)),
                }
            }
            Section::Rectangular { width_m: b } => SectionProperties {
                area_m2: b * x,
                inertia_m4: b * x.powi(3) / 12.0,
                d_area: b,
                d_inertia: b * x * x / 4.0,
            },
        }
    }

    /// The design value that gives area `area_m2` (used to build the uniform reference link
    /// of a given mass). Returns an error if no admissible value exists.
    pub fn design_for_area(&self, area_m2: f64) -> Result<f64> {
        require_positive("area", area_m2)?;
        Ok(match *self {
            Section::SolidCircular => (4.0 * area_m2 / PI).sqrt(),
            Section::HollowCircular(Wall::ThicknessRatio(r)) => {
                let k = 1.0 - 2.0 * r;
                (4.0 * area_m2 / (PI * (1.0 - k * k))).sqrt()
            }
            Section::HollowCircular(Wall::Thickness(t)) => area_m2 / (PI * t) + t,
            Section::Rectangular { width_m } => area_m2 / width_m,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check_derivatives(section: Section, x: f64) {
        let h = 1e-6 * x;
        let p = section.properties(x);
        let (pp, pm) = (section.properties(x + h), section.properties(x - h));
        let da = (pp.area_m2 - pm.area_m2) / (2.0 * h);
        let di = (pp.inertia_m4 - pm.inertia_m4) / (2.0 * h);
        assert!(
            (da - p.d_area).abs() <= 1e-8 * p.d_area.abs(),
            "{section:?} dA"
        );
        assert!(
            (di - p.d_inertia).abs() <= 1e-8 * p.d_inertia.abs(),
            "{section:?} dI"
        );
    }

    #[test]
    fn derivatives_match_central_differences() {
        for s in [
            Section::SolidCircular,
            Section::HollowCircular(Wall::ThicknessRatio(0.1)),
            Section::HollowCircular(Wall::Thickness(0.001)),
            Section::Rectangular { width_m: 0.02 },
        ] {
            check_derivatives(s, 0.01);
        }
    }

    #[test]
    fn tube_formulas_agree() {
        // A 10 mm tube with 1 mm wall, by ratio and by thickness.
        let a = Section::HollowCircular(Wall::ThicknessRatio(0.1)).properties(0.01);
        let b = Section::HollowCircular(Wall::Thickness(0.001)).properties(0.01);
        assert!((a.area_m2 - b.area_m2).abs() < 1e-18);
        assert!((a.inertia_m4 - b.inertia_m4).abs() < 1e-22);
        let solid = Section::SolidCircular.properties(0.01);
        let hole = Section::SolidCircular.properties(0.008);
        assert!((a.area_m2 - (solid.area_m2 - hole.area_m2)).abs() < 1e-18);
    }

    #[test]
    fn design_for_area_inverts_area() {
        for s in [
            Section::SolidCircular,
            Section::HollowCircular(Wall::ThicknessRatio(0.2)),
            Section::HollowCircular(Wall::Thickness(0.0005)),
            Section::Rectangular { width_m: 0.03 },
        ] {
            let x = s.design_for_area(s.properties(0.012).area_m2).unwrap();
            assert!((x - 0.012).abs() < 1e-15, "{s:?}");
        }
    }
}
