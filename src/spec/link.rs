//! The `[link]` table: mesh, material and section, checked field by field.
//!
//! Every error names the field as the user wrote it: `link.section.diameter_m` for a
//! uniform value, `link.section.diameters_m[3]` for the fourth entry of a list.

use super::{finite, invalid, LinkSpec, SectionKind, SectionSpec};
use crate::error::{Error, Result};
use crate::fem::{memory, Link, Material, Section, Wall};

/// The field that holds the design value of element `e`, as the file gives it.
#[derive(Clone, Debug)]
pub(crate) struct DesignField {
    /// `link.section.diameter_m` (uniform) or `link.section.diameters_m` (per element).
    name: String,
    per_element: bool,
}

impl DesignField {
    /// A design given per element under `name` (a profile's `design_m` column).
    pub(crate) fn per_element(name: &str) -> DesignField {
        DesignField {
            name: name.to_string(),
            per_element: true,
        }
    }

    pub(crate) fn of(&self, e: usize) -> String {
        if self.per_element {
            format!("{}[{e}]", self.name)
        } else {
            self.name.clone()
        }
    }
}

/// The validated link of a `[link]` table; `modes` sizes the memory estimate.
pub(crate) fn link_of(l: &LinkSpec, modes: usize) -> Result<Link> {
    let length = finite("link.length_m", l.length_m)?;
    if length <= 0.0 {
        return Err(invalid(
            "link.length_m",
            format!("must be positive, got {length}"),
        ));
    }
    let n = match (l.elements, &l.element_lengths_m) {
        (Some(_), Some(_)) => {
            return Err(invalid(
                "link.elements",
                "give either `elements` or `element_lengths_m`, not both",
            ))
        }
        (None, None) => {
            return Err(invalid(
                "link.elements",
                "missing: give `elements` (equal lengths) or `element_lengths_m`",
            ))
        }
        (Some(0), None) => return Err(invalid("link.elements", "must be at least 1, got 0")),
        (Some(n), None) => n,
        (None, Some(h)) => {
            if h.is_empty() {
                return Err(invalid("link.element_lengths_m", "must not be empty"));
            }
            h.len()
        }
    };
    // Before anything of size n is allocated.
    let size_field = if l.elements.is_some() {
        "link.elements"
    } else {
        "link.element_lengths_m"
    };
    memory::check_model_size(n, modes).map_err(|reason| Error::TooLarge {
        file: None,
        field: size_field.to_string(),
        reason,
    })?;
    let element_lengths = match &l.element_lengths_m {
        None => vec![length / n as f64; n],
        Some(h) => {
            for (i, &v) in h.iter().enumerate() {
                let field = format!("link.element_lengths_m[{i}]");
                if finite(&field, v)? <= 0.0 {
                    return Err(invalid(&field, format!("must be positive, got {v}")));
                }
            }
            let sum: f64 = h.iter().sum();
            if (sum - length).abs() > 1e-9 * length {
                return Err(invalid(
                    "link.element_lengths_m",
                    format!("add up to {sum} m but link.length_m is {length} m"),
                ));
            }
            h.clone()
        }
    };
    let material = Material {
        youngs_modulus_pa: finite(
            "link.material.youngs_modulus_pa",
            l.material.youngs_modulus_pa,
        )?,
        density_kg_m3: finite("link.material.density_kg_m3", l.material.density_kg_m3)?,
        shear_modulus_pa: l.material.shear_modulus_pa,
    };
    material
        .validate()
        .map_err(|e| rename(e, |f| format!("link.{f}")))?;
    let (section, design, field) = section_of(&l.section, n)?;
    section
        .validate()
        .map_err(|e| rename(e, |f| format!("link.{f}")))?;
    let min = section.min_design();
    for (e, &x) in design.iter().enumerate() {
        if x <= 0.0 {
            return Err(invalid(&field.of(e), format!("must be positive, got {x}")));
        }
        if x <= min {
            return Err(invalid(
                &field.of(e),
                format!(
                    "{x} m leaves no bore: a tube's outer diameter must exceed twice its wall \
                     thickness (2 × {} m = {min} m)",
                    min / 2.0
                ),
            ));
        }
    }
    let theory = theory_of(l, &material, &section, &design)?;
    let link = Link {
        material,
        section,
        theory,
        element_lengths_m: element_lengths,
        design,
        second_sizes: None,
    };
    check_scales(&link, &field)?;
    link.validate()?;
    Ok(link)
}

/// Section kind, design per element and the design's field name.
fn section_of(s: &SectionSpec, n: usize) -> Result<(Section, Vec<f64>, DesignField)> {
    let kind = s.kind;
    for key in s.given() {
        if !kind.keys().contains(&key) {
            return Err(invalid(
                &format!("link.section.{key}"),
                format!(
                    "is not a field of a {} section (its fields: {})",
                    kind.name(),
                    kind.keys().join(", ")
                ),
            ));
        }
    }
    let (section, single, list, single_name, list_name) = match kind {
        SectionKind::SolidCircular => (
            Section::SolidCircular,
            s.diameter_m,
            &s.diameters_m,
            "diameter_m",
            "diameters_m",
        ),
        SectionKind::HollowCircular => {
            let wall = match (s.wall_thickness_ratio, s.wall_thickness_m) {
                (Some(r), None) => Wall::ThicknessRatio(r),
                (None, Some(t)) => Wall::Thickness(t),
                _ => {
                    return Err(invalid(
                        "link.section.wall_thickness_ratio",
                        "give exactly one of `wall_thickness_ratio` and `wall_thickness_m`",
                    ))
                }
            };
            (
                Section::HollowCircular(wall),
                s.outer_diameter_m,
                &s.outer_diameters_m,
                "outer_diameter_m",
                "outer_diameters_m",
            )
        }
        SectionKind::Rectangular => {
            let width = s.width_m.ok_or_else(|| {
                invalid(
                    "link.section.width_m",
                    "missing: a rectangular section needs its width",
                )
            })?;
            (
                Section::Rectangular { width_m: width },
                s.height_m,
                &s.heights_m,
                "height_m",
                "heights_m",
            )
        }
    };
    let single_field = format!("link.section.{single_name}");
    let list_field = format!("link.section.{list_name}");
    let (design, field) = match (single, list) {
        (Some(_), Some(_)) => {
            return Err(invalid(
                &single_field,
                format!("give either `{single_name}` or `{list_name}`, not both"),
            ))
        }
        (None, None) => {
            return Err(invalid(
                &single_field,
                format!("missing: give `{single_name}` (uniform) or `{list_name}` (per element)"),
            ))
        }
        (Some(x), None) => (
            vec![finite(&single_field, x)?; n],
            DesignField {
                name: single_field,
                per_element: false,
            },
        ),
        (None, Some(v)) => {
            if v.len() != n {
                return Err(invalid(
                    &list_field,
                    format!("has {} values for {n} elements", v.len()),
                ));
            }
            for (i, &x) in v.iter().enumerate() {
                finite(&format!("{list_field}[{i}]"), x)?;
            }
            (
                v.clone(),
                DesignField {
                    name: list_field,
                    per_element: true,
                },
            )
        }
    };
    Ok((section, design, field))
}

/// Every element's section, stiffness and mass must be representable: a diameter of
/// 1e200 m overflows the area, a length of 1e-300 m the stiffness EI/h³. The error names
/// the field whose value pushed the quantity out of range.
pub(crate) fn check_scales(link: &Link, design: &DesignField) -> Result<()> {
    let usable = crate::error::representable;
    for e in 0..link.n_elements() {
        let p = link.element_properties(e);
        let (a, i) = (p.section.area_m2, p.section.inertia_m4);
        if !(usable(a) && usable(i)) {
            return Err(invalid(
                &design.of(e),
                format!(
                    "{:e} m gives a section area of {a:e} m² and second moment {i:e} m⁴, \
                     {}",
                    link.design[e],
                    crate::error::OUT_OF_SCALE
                ),
            ));
        }
        let ei = p.youngs_modulus_pa * i;
        let rho_a = p.density_kg_m3 * a;
        for (what, v, field) in [
            (
                "bending stiffness EI",
                ei,
                "link.material.youngs_modulus_pa",
            ),
            ("mass per length ρA", rho_a, "link.material.density_kg_m3"),
        ] {
            if !usable(v) {
                return Err(invalid(
                    field,
                    format!(
                        "with element {e}'s section the {what} is {v:e}, {}",
                        crate::error::OUT_OF_SCALE
                    ),
                ));
            }
        }
        let h = p.length_m;
        let (k, m) = (ei / (h * h * h), rho_a * h);
        if !(usable(k) && usable(m) && usable(ei / h)) {
            return Err(invalid(
                "link.length_m",
                format!(
                    "element {e} of {h:e} m gives an element stiffness EI/h³ = {k:e} N/m and \
                     mass ρAh = {m:e} kg, {}",
                    crate::error::OUT_OF_SCALE
                ),
            ));
        }
    }
    let mass = link.mass_kg();
    if !usable(mass) {
        return Err(invalid(
            &design.name,
            format!("the link's mass comes to {mass:e} kg"),
        ));
    }
    Ok(())
}

/// The same error with its field renamed.
pub(crate) fn rename(e: Error, f: impl Fn(&str) -> String) -> Error {
    match e {
        Error::Invalid {
            file,
            field,
            reason,
        } => Error::Invalid {
            file,
            field: f(&field),
            reason,
        },
        Error::TooLarge {
            file,
            field,
            reason,
        } => Error::TooLarge {
            file,
            field: f(&field),
            reason,
        },
        other => other,
    }
}

/// The beam theory of `[link] beam = "euler-bernoulli" | "timoshenko"`, with the shear
/// coefficient given or Cowper's for the section (the rectangle's 5/6 of seed 002).
fn theory_of(
    l: &LinkSpec,
    material: &crate::fem::Material,
    section: &crate::fem::Section,
    design: &[f64],
) -> Result<crate::fem::BeamTheory> {
    use crate::fem::timoshenko::shear;
    use crate::fem::{BeamTheory, Section, Wall};
    match l.beam.unwrap_or(super::BeamKind::EulerBernoulli) {
        super::BeamKind::Rigid => {
            if l.shear_coefficient.is_some() {
                return Err(invalid(
                    "link.shear_coefficient",
                    "applies to beam = \"timoshenko\" only",
                ));
            }
            Ok(BeamTheory::Rigid)
        }
        super::BeamKind::EulerBernoulli => {
            if l.shear_coefficient.is_some() {
                return Err(invalid(
                    "link.shear_coefficient",
                    "applies to beam = \"timoshenko\" only",
                ));
            }
            Ok(BeamTheory::EulerBernoulli)
        }
        super::BeamKind::Timoshenko => {
            let g = material.shear_modulus_pa.ok_or_else(|| {
                invalid(
                    "link.material.shear_modulus_pa",
                    "missing: the Timoshenko element needs the shear modulus",
                )
            })?;
            let g = finite("link.material.shear_modulus_pa", g)?;
            let nu = material.youngs_modulus_pa / (2.0 * g) - 1.0;
            if !(nu > -1.0 && nu <= 0.5) {
                return Err(invalid(
                    "link.material.shear_modulus_pa",
                    format!(
                        "{g} Pa with E = {} Pa gives Poisson's ratio {nu}, outside (-1, 0.5]",
                        material.youngs_modulus_pa
                    ),
                ));
            }
            let kappa = match l.shear_coefficient {
                Some(k) => {
                    if !(finite("link.shear_coefficient", k)? > 0.0 && k <= 1.5) {
                        return Err(invalid(
                            "link.shear_coefficient",
                            format!("must be in (0, 1.5], got {k}"),
                        ));
                    }
                    k
                }
                None => match *section {
                    Section::SolidCircular => shear::solid_circle(nu),
                    Section::HollowCircular(Wall::ThicknessRatio(r)) => {
                        shear::tube(nu, 1.0 - 2.0 * r)
                    }
                    // A fixed wall: the bore ratio of the link as given.
                    Section::HollowCircular(Wall::Thickness(t)) => {
                        shear::tube(nu, 1.0 - 2.0 * t / design[0])
                    }
                    Section::Rectangular { .. } => shear::rectangle(),
                },
            };
            Ok(BeamTheory::Timoshenko {
                shear_coefficient: kappa,
            })
        }
    }
}
