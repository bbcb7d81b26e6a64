//! A formulation: the objective, the constraints and the design space of a study, as plain
//! data. [`Formulation::validate`] checks it without running any analysis;
//! [`super::StudyProblem`] turns it into a nonlinear program.
//!
//! * **Objective**: minimise or maximise one response; over several cases either the
//!   worst case (max-min or min-max, in the bound form β ≤ r_j or t ≥ r_j) or a weighted
//!   sum; each case's value optionally relative to the uniform link's value of that case.
//! * **Constraints**: any response ≤, ≥ or = a bound, absolute or relative to the uniform
//!   link's value of the same case, on chosen cases (all by default).
//! * The mass budget (= or ≤ α·M, or free) and bounds on every element's design value.

use super::cases::{AnalysisCase, Needs};
use super::response::{Configuration, Response};
use crate::analysis::modal::check_mode_count;
use crate::error::{Error, Result};
use crate::fem::{EndSupports, Hub, Joint, Link};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Sense {
    Minimise,
    Maximise,
}

/// How an objective combines its values over the cases.
#[derive(Clone, Debug, PartialEq)]
pub enum OverCases {
    /// The worst case: the smallest value when maximising, the largest when minimising.
    WorstCase,
    /// Σ w_j r_j, one weight per case.
    WeightedSum(Vec<f64>),
}

#[derive(Clone, Debug, PartialEq)]
pub struct Objective {
    pub response: Response,
    pub sense: Sense,
    pub over: OverCases,
    /// Each case's value divided by the uniform link's value of that case.
    pub relative: bool,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Relation {
    AtMost,
    AtLeast,
    Equal,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Constraint {
    pub response: Response,
    pub relation: Relation,
    /// The bound, in the response's unit, or a multiple of the uniform link's value where
    /// `relative`.
    pub bound: f64,
    pub relative: bool,
    /// Cases (0-based) the constraint holds for; empty: all.
    pub cases: Vec<usize>,
    /// Where it came from in the problem file, for messages.
    pub field: String,
}

/// Whether the mass budget is an equality, an upper limit, or absent.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MassRule {
    Equal,
    AtMost,
    /// No mass constraint (a minimum-mass objective, say).
    Free,
}

/// A complete study formulation.
#[derive(Clone, Debug)]
pub struct Formulation {
    /// The reference link: its mass M sets the budget, its design the scale of the bounds
    /// and the uniform values of relative objectives and constraints.
    pub reference: Link,
    /// The ends of the beam configuration.
    pub supports: EndSupports,
    pub hub: Option<Hub>,
    pub joint: Option<Joint>,
    pub cases: Vec<AnalysisCase>,
    /// Static tip force, N.
    pub tip_force_n: f64,
    /// ρ of the KS function of the bending-stress response.
    pub stress_ks_parameter: f64,
    /// Tip load (N) and gravity (m/s²) of the buckling response, if the file gives them.
    pub buckling_loads: Option<(f64, f64)>,
    /// Gravity across the link in the static load case, m/s² (0: the tip force alone).
    pub static_gravity_m_s2: f64,
    pub objective: Objective,
    pub constraints: Vec<Constraint>,
    pub mass_rule: MassRule,
    /// Budget = mass_factor · M.
    pub mass_factor: f64,
    /// Bounds on the design variable of every element, m.
    pub lower_m: Vec<f64>,
    pub upper_m: Vec<f64>,
    /// Follow the objective's mode by its shape (single-case frequency objectives).
    pub track_mode: bool,
    /// The simulation of every case (same order as `cases`) and the p-norm exponent, for
    /// dynamic responses; `None` without a `[simulation]`.
    pub dynamics: Option<(Vec<crate::dynamics::Simulation>, f64)>,
    /// Element widths as a second design variable of a rectangular section (the
    /// reference link then carries its widths), with their bounds.
    pub widths: Option<WidthDesign>,
}

/// Which second size of a section is a design variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SecondSize {
    /// A rectangle's width, beside its height.
    Width,
    /// A tube's wall-thickness ratio t/D, beside its outer diameter.
    WallRatio,
}

/// A second size per element (a rectangle's width, a tube's wall ratio) as design
/// variables beside the depths.
#[derive(Clone, Debug, PartialEq)]
pub struct WidthDesign {
    pub kind: SecondSize,
    /// Bounds on every element's second size (m for a width, a ratio for a wall).
    pub lower_m: Vec<f64>,
    pub upper_m: Vec<f64>,
    /// Limits on the height-to-width ratio h/b of every element (h ≤ r b, linear in b, h).
    pub max_height_to_width: Option<f64>,
    pub min_height_to_width: Option<f64>,
}

impl Objective {
    /// Whether the objective is written in the bound form (auxiliary variables): worst
    /// cases of several values, and every maximised frequency or bandwidth, whose smallest
    /// value is not smooth where modes meet.
    pub fn bound_form(&self, terms: usize) -> bool {
        match self.over {
            OverCases::WeightedSum(_) => false,
            OverCases::WorstCase => {
                terms > 1
                    || (self.sense == Sense::Maximise
                        && matches!(
                            self.response,
                            Response::Frequency { .. } | Response::Bandwidth { .. }
                        ))
            }
        }
    }
}

impl Formulation {
    pub fn n_elements(&self) -> usize {
        self.reference.n_elements()
    }

    /// The cases (0-based) a response is evaluated on: all for case-dependent responses,
    /// the first for the others.
    pub fn cases_of(&self, response: &Response, listed: &[usize]) -> Vec<usize> {
        // With gravity in the static load case the payload's weight makes the static
        // responses differ from case to case.
        let by_case =
            response.depends_on_case() || (response.is_static() && self.static_gravity_m_s2 != 0.0);
        if !by_case {
            return vec![0];
        }
        if listed.is_empty() {
            (0..self.cases.len()).collect()
        } else {
            listed.to_vec()
        }
    }

    /// Elastic modes the objective's rows involve per analysis (its own mode and the one
    /// above it in the bound form; with tracking, room to follow the mode up).
    fn objective_modes(&self) -> usize {
        let o = &self.objective;
        let terms = self.cases_of(&o.response, &[]).len();
        match o.response {
            Response::Frequency { mode, .. } if self.track_mode => {
                (mode + 3).min(2 * self.n_elements()).max(mode)
            }
            Response::Frequency { mode, .. } if o.bound_form(terms) => mode + 1,
            Response::Bandwidth { lower_mode, .. } if o.bound_form(terms) => lower_mode + 2,
            r => r.highest_mode(),
        }
    }

    /// What every case's analysis must deliver, and what only the first case needs
    /// (responses that do not depend on the case).
    pub fn needs(&self, case: usize) -> Needs {
        let mut needs = Needs::default();
        let mut add = |r: &Response, modes: usize, cases: &[usize]| {
            if !cases.contains(&case) {
                return;
            }
            if r.is_static() {
                needs.statics = true;
            }
            if r.is_dynamic() {
                needs.dynamics = true;
            }
            if r.is_buckling() {
                needs.buckling = true;
            }
            if let Some(c) = r.configuration() {
                let m = needs.modes(c);
                *m = (*m).max(modes);
            }
        };
        let o = &self.objective;
        add(
            &o.response,
            self.objective_modes(),
            &self.cases_of(&o.response, &[]),
        );
        for c in &self.constraints {
            add(
                &c.response,
                c.response.highest_mode(),
                &self.cases_of(&c.response, &c.cases),
            );
        }
        needs
    }

    /// Check the formulation against the link without analysing anything: bounds,
    /// mass budget, mode counts, cases and weights. Errors name the problem-file field;
    /// the checks run in this order, so a file with several faults is told the first.
    pub fn validate(&self) -> Result<()> {
        self.check_cases_and_bounds()?;
        self.check_mass_budget()?;
        self.check_loads()?;
        self.check_width_variables()?;
        self.check_sections_and_cases()?;
        self.check_mode_counts()
    }

    /// The objective's response, then every constraint's.
    fn responses(&self) -> impl Iterator<Item = &Response> {
        std::iter::once(&self.objective.response)
            .chain(self.constraints.iter().map(|c| &c.response))
    }

    /// At least one case; one finite, ordered bound per element above the section's least
    /// admissible size.
    fn check_cases_and_bounds(&self) -> Result<()> {
        let link = &self.reference;
        let n = link.n_elements();
        if self.cases.is_empty() {
            return Err(Error::invalid(
                "optimise.payload_ratios",
                "must list at least one case",
            ));
        }
        if self.lower_m.len() != n || self.upper_m.len() != n {
            return Err(Error::invalid(
                "optimise.bounds",
                "need one bound per element",
            ));
        }
        let min = link.section.min_design();
        for e in 0..n {
            let (l, u) = (self.lower_m[e], self.upper_m[e]);
            if !(l.is_finite() && u.is_finite()) {
                return Err(Error::invalid(
                    "optimise.bounds",
                    format!("element {e}: bounds must be finite"),
                ));
            }
            if l <= min {
                return Err(Error::invalid(
                    "optimise.lower_bound",
                    format!(
                        "element {e}: a lower bound of {l} m leaves no admissible {}: it must \
                         exceed {min} m",
                        link.section.design_name()
                    ),
                ));
            }
            if l > u {
                return Err(Error::invalid(
                    "optimise.bounds",
                    format!("element {e}: lower bound {l} m exceeds upper bound {u} m"),
                ));
            }
        }
        Ok(())
    }

    /// A positive mass factor whose budget the bounds can meet.
    fn check_mass_budget(&self) -> Result<()> {
        let link = &self.reference;
        let n = link.n_elements();
        if !(self.mass_factor.is_finite() && self.mass_factor > 0.0) {
            return Err(Error::invalid(
                "optimise.mass_factor",
                format!("must be positive, got {}", self.mass_factor),
            ));
        }
        let mass_at = |xs: &[f64]| -> f64 {
            (0..n)
                .map(|e| {
                    link.material.density_kg_m3
                        * link.element_lengths_m[e]
                        * link.section.properties(xs[e]).area_m2
                })
                .sum()
        };
        let (m_lo, m_hi) = match &self.widths {
            // A = b h of a rectangle, πD²τ(1 − τ) of a tube: at the bounds' corners.
            Some(w) => {
                let at = |h: &[f64], b: &[f64]| -> f64 {
                    (0..n)
                        .map(|e| {
                            let area = match w.kind {
                                SecondSize::Width => h[e] * b[e],
                                SecondSize::WallRatio => {
                                    std::f64::consts::PI * h[e] * h[e] * b[e] * (1.0 - b[e])
                                }
                            };
                            link.material.density_kg_m3 * link.element_lengths_m[e] * area
                        })
                        .sum()
                };
                (at(&self.lower_m, &w.lower_m), at(&self.upper_m, &w.upper_m))
            }
            None => (mass_at(&self.lower_m), mass_at(&self.upper_m)),
        };
        let budget = self.mass_factor * link.mass_kg();
        match self.mass_rule {
            MassRule::Equal if budget < m_lo * (1.0 - 1e-12) || budget > m_hi * (1.0 + 1e-12) => {
                return Err(Error::invalid(
                    "optimise.mass_factor",
                    format!(
                        "infeasible mass budget: {budget:.6} kg lies outside the {m_lo:.6} … {m_hi:.6} kg that the diameter bounds allow"
                    ),
                ))
            }
            MassRule::AtMost if budget < m_lo * (1.0 - 1e-12) => {
                return Err(Error::invalid(
                    "optimise.mass_factor",
                    format!("infeasible mass budget: {budget:.6} kg is below the {m_lo:.6} kg of the lower bounds"),
                ))
            }
            _ => {}
        }
        Ok(())
    }

    /// The sections and loads the responses need: a hub for system frequencies, a tip
    /// force (or gravity) for static responses, elements that exist for element stresses.
    fn check_loads(&self) -> Result<()> {
        let n = self.reference.n_elements();
        let needs_hub = |r: &Response| r.configuration() == Some(Configuration::System);
        if self.hub.is_none()
            && (needs_hub(&self.objective.response)
                || self.constraints.iter().any(|c| needs_hub(&c.response)))
        {
            return Err(Error::invalid(
                "optimise.configuration",
                "a system frequency needs a [hub] section",
            ));
        }
        // The compliance fᵀu = F²/k is the same for ±F (OpenMDAO's beam example pulls
        // with −1 N), so it needs a load, of either sign; the tip deflection and the
        // stresses are measured along a positive force.
        let static_responses: Vec<&Response> = std::iter::once(&self.objective.response)
            .chain(self.constraints.iter().map(|c| &c.response))
            .filter(|r| r.is_static())
            .collect();
        let signed = static_responses
            .iter()
            .any(|r| !matches!(r, Response::Compliance));
        let unloaded = if signed {
            self.tip_force_n <= 0.0
        } else {
            self.tip_force_n == 0.0
        };
        if !static_responses.is_empty() && unloaded && self.static_gravity_m_s2 == 0.0 {
            return Err(Error::invalid(
                "analysis.tip_force_n",
                if signed {
                    format!(
                        "is {} N, but a tip deflection or stress of the [optimise] section is \
                         measured along this force: give a positive force (1 N by default)",
                        self.tip_force_n
                    )
                } else {
                    "is 0 N, but the compliance of the [optimise] section is the work of this \
                     force: give a non-zero force (1 N by default)"
                        .to_string()
                },
            ));
        }
        if let Some(r) = self
            .responses()
            .find(|r| matches!(r, Response::ElementStress { element } if *element >= n))
        {
            return Err(Error::invalid(
                "optimise.constraints",
                format!("{} names an element beyond the link's {n}", r.name()),
            ));
        }
        Ok(())
    }

    /// Width (or wall-ratio) variables: their section, their bounds and ratio limits.
    fn check_width_variables(&self) -> Result<()> {
        let n = self.reference.n_elements();
        if let Some(w) = &self.widths {
            if self.reference.second_sizes.is_none() {
                return Err(Error::invalid(
                    "optimise.variables",
                    "width variables need a rectangular section with element widths",
                ));
            }
            if let Some(r) = self.responses().find(|r| r.is_dynamic()) {
                return Err(Error::invalid(
                    "optimise.variables",
                    format!(
                        "{} has no width gradient yet: optimise heights only",
                        r.name()
                    ),
                ));
            }
            if w.lower_m.len() != n || w.upper_m.len() != n {
                return Err(Error::invalid(
                    "optimise.width_lower_bound_m",
                    "need one width bound per element",
                ));
            }
            for e in 0..n {
                let (l, u) = (w.lower_m[e], w.upper_m[e]);
                if !(l.is_finite() && u.is_finite() && l > 0.0 && l <= u) {
                    return Err(Error::invalid(
                        "optimise.width_lower_bound_m",
                        format!(
                            "element {e}: width bounds {l} … {u} m must be positive, finite \
                             and ordered"
                        ),
                    ));
                }
            }
            for (field, r) in [
                ("optimise.max_height_to_width", w.max_height_to_width),
                ("optimise.min_height_to_width", w.min_height_to_width),
            ] {
                if let Some(r) = r {
                    if !(r.is_finite() && r > 0.0) {
                        return Err(Error::invalid(field, format!("must be positive, got {r}")));
                    }
                }
            }
            if let (Some(lo), Some(hi)) = (w.min_height_to_width, w.max_height_to_width) {
                if lo > hi {
                    return Err(Error::invalid(
                        "optimise.min_height_to_width",
                        format!("{lo} exceeds max_height_to_width {hi}"),
                    ));
                }
            }
        }
        Ok(())
    }

    /// Responses against the supports and sections they need, the weights of a weighted
    /// sum, mode tracking's scope and the constraints' bounds and cases.
    fn check_sections_and_cases(&self) -> Result<()> {
        if self.supports.tip.is_held() {
            if let Some(r) = self.responses().find(|r| r.is_static()) {
                return Err(Error::invalid(
                    "optimise.objective",
                    format!(
                        "{} is measured under a tip force, which the held tip of \
                         [supports] carries itself: it needs a free or sprung tip",
                        r.name()
                    ),
                ));
            }
        }
        if let OverCases::WeightedSum(w) = &self.objective.over {
            let terms = self.cases_of(&self.objective.response, &[]).len();
            if w.len() != terms {
                return Err(Error::invalid(
                    "optimise.weights",
                    format!("has {} weights for {terms} cases", w.len()),
                ));
            }
            if w.iter().any(|v| !(v.is_finite() && *v >= 0.0)) || w.iter().all(|v| *v == 0.0) {
                return Err(Error::invalid(
                    "optimise.weights",
                    "must be non-negative numbers, not all zero",
                ));
            }
        }
        let dynamic_field = std::iter::once((&self.objective.response, "optimise.objective"))
            .chain(
                self.constraints
                    .iter()
                    .map(|c| (&c.response, c.field.as_str())),
            )
            .find(|(r, _)| r.is_dynamic());
        if let Some((r, field)) = dynamic_field {
            if self.hub.is_none() || self.dynamics.is_none() {
                return Err(Error::invalid(
                    field,
                    format!(
                        "`{}` is a response of the motion on the hub: it needs a [hub] and a \
                         [simulation] section",
                        r.name()
                    ),
                ));
            }
        }
        let buckling_field = std::iter::once((&self.objective.response, "optimise.objective"))
            .chain(
                self.constraints
                    .iter()
                    .map(|c| (&c.response, c.field.as_str())),
            )
            .find(|(r, _)| r.is_buckling());
        if let Some((_, field)) = buckling_field {
            if self.buckling_loads.is_none() {
                return Err(Error::invalid(
                    field,
                    "`buckling_load_factor` needs its loads: give analysis.buckling_tip_load_n \
                     and/or analysis.gravity_m_s2",
                ));
            }
        }
        if self.track_mode
            && !(matches!(self.objective.response, Response::Frequency { .. })
                && self.objective.sense == Sense::Maximise
                && self.cases.len() == 1)
        {
            return Err(Error::invalid(
                "optimise.track_mode",
                "mode tracking applies to max-frequency objectives of one case only",
            ));
        }
        for c in &self.constraints {
            if !(c.bound.is_finite() && c.bound > 0.0) {
                return Err(Error::invalid(
                    &c.field,
                    format!("the bound must be a positive number, got {}", c.bound),
                ));
            }
            if let Some(&k) = c.cases.iter().find(|&&k| k >= self.cases.len()) {
                return Err(Error::invalid(
                    &c.field,
                    format!(
                        "names case {} but the problem has {}",
                        k + 1,
                        self.cases.len()
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Mode counts, by the solver's own rule.
    fn check_mode_counts(&self) -> Result<()> {
        let n = self.reference.n_elements();
        // Mode counts, by the solver's own rule; the cantilever has the fewest elastic
        // DOFs (2n) of the two configurations.
        let check = |modes: usize, field: &str, why: &str| -> Result<()> {
            if modes == 0 {
                return Ok(());
            }
            check_mode_count(modes, 2 * n).map_err(|e| {
                let reason = match e {
                    Error::Invalid { reason, .. } => reason,
                    other => other.to_string(),
                };
                Error::invalid(field, format!("{why}: {reason}"))
            })
        };
        let why = match self.objective.response {
            Response::Frequency { mode, .. } if self.track_mode => format!(
                "mode {mode} with track_mode (which follows the mode through the {} modes above it)",
                self.objective_modes() - mode
            ),
            Response::Frequency { mode, .. } => {
                format!("mode {mode} (the bound formulation also evaluates the mode above it)")
            }
            r => format!("{} needs {} modes", r.name(), self.objective_modes()),
        };
        check(self.objective_modes(), "optimise.mode", &why)?;
        for c in &self.constraints {
            check(
                c.response.highest_mode(),
                &c.field,
                &format!(
                    "{} needs {} modes",
                    c.response.name(),
                    c.response.highest_mode()
                ),
            )?;
        }
        Ok(())
    }
}
