//! The link shape-optimisation problems of the thesis as nonlinear programs.
//!
//! # Variables
//! The optimiser works on the area ratios v_e = A_e / A_ref,e of the elements (A_ref the
//! reference link's areas), not on diameters: the link mass Σ ρ h_e A_ref,e v_e is then
//! *linear*, so every QP step keeps a mass equality exactly and the ℓ1 merit function
//! suffers no Maratos effect from it, and all variables are of unit size. Diameters follow
//! from v through [`Section::design_for_area`]; gradients by the chain rule
//! ∂/∂v_e = (A_ref,e / (dA/dx)_e) ∂/∂x_e.
//!
//! # Goals
//! * maximise elastic frequency f_k of the cantilever ("beam") or hub ("system")
//!   configuration, in the bound formulation: maximise β subject to β ≤ f_j/f_ref for
//!   j = k, k+1, so that the objective stays smooth where f_k and f_{k+1} meet;
//! * minimise the static tip deflection under a tip force (cantilever);
//! * maximise the bandwidth f_{k+1} − f_k: maximise β − γ with β ≤ f_j/f_ref (j = k+1, k+2)
//!   and γ ≥ f_j/f_ref (j = k−1, k).
//!
//! Constraints: mass = α·M or mass ≤ α·M (M the reference link's mass), optionally static
//! tip deflection ≤ δ₀; bounds on every diameter.

use crate::analysis::modal::mac;
use crate::analysis::{
    solve_modes_from, solve_static, tip_force, ModalSettings, Modes, StaticResponse,
};
use crate::error::{Error, Result};
use crate::fem::{Hub, Joint, Link, Model, Payload, Section, Support, System};
use crate::optim::{ConstraintKind, Gradients, NlpProblem, Values};
use crate::sensitivity::{frequency_gradient, tip_deflection_gradient};

/// Which configuration a frequency belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Configuration {
    /// The clamped link (thesis: beam frequency).
    Beam,
    /// The link on its hub (thesis: system frequency).
    System,
}

/// What is optimised.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Goal {
    /// Maximise elastic frequency `mode` (1-based).
    MaxFrequency {
        configuration: Configuration,
        mode: usize,
    },
    /// Minimise the static tip deflection of the cantilever under the tip force.
    MinTipDeflection,
    /// Maximise f_{lower_mode+1} − f_{lower_mode} (1-based).
    MaxBandwidth {
        configuration: Configuration,
        lower_mode: usize,
    },
}

impl Goal {
    /// The highest elastic mode (1-based) the goal's quantity involves (0 for none).
    pub fn highest_mode(&self) -> usize {
        match self {
            Goal::MaxFrequency { mode, .. } => *mode,
            Goal::MaxBandwidth { lower_mode, .. } => lower_mode + 1,
            Goal::MinTipDeflection => 0,
        }
    }

    /// Elastic modes the bound formulation evaluates: one above the goal's own, so that
    /// the constraint of a neighbouring mode is there when the two meet.
    pub fn modes_evaluated(&self) -> usize {
        match self {
            Goal::MinTipDeflection => 1,
            _ => self.highest_mode() + 1,
        }
    }
}

/// Whether the mass budget is an equality or an upper limit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MassRule {
    Equal,
    AtMost,
}

/// A complete design problem.
#[derive(Clone, Debug)]
pub struct DesignSpec {
    /// The reference link: its mass M sets the budget, its design the scale of the bounds.
    pub reference: Link,
    pub hub: Option<Hub>,
    pub joint: Option<Joint>,
    /// Payload (its mass is fixed: µ·M).
    pub payload: Payload,
    pub goal: Goal,
    pub mass_rule: MassRule,
    /// Budget = mass_factor · M.
    pub mass_factor: f64,
    pub tip_deflection_limit_m: Option<f64>,
    pub tip_force_n: f64,
    /// Bounds on the design variable of every element, m.
    pub lower_m: Vec<f64>,
    pub upper_m: Vec<f64>,
    /// Follow the goal's mode by its shape (MAC against the last accepted design's mode)
    /// instead of by its place in the sorted spectrum (frequency goals only).
    pub track_mode: bool,
}

impl DesignSpec {
    /// Number of elastic modes the design problem computes per analysis: what problem
    /// validation checks against the model, so that the two cannot disagree.
    pub fn modes_needed(&self) -> usize {
        match self.goal {
            // Room for the tracked mode to move up the spectrum, as far as there are
            // modes (a cantilever of n elements has 2n).
            Goal::MaxFrequency { mode, .. } if self.track_mode => {
                (mode + 3).min(2 * self.reference.n_elements()).max(mode)
            }
            goal => goal.modes_evaluated(),
        }
    }
}

/// Frequencies (Hz) with their shapes, per configuration.
struct ModalState {
    modes: Modes,
}

/// Cached analyses at the current point.
struct State {
    v: Vec<f64>,
    beam: Option<ModalState>,
    system: Option<ModalState>,
    statics: Option<StaticResponse>,
}

/// A [`DesignSpec`] as an [`NlpProblem`] in the area ratios v (plus the bound variables
/// of the frequency goals).
pub struct LinkDesignProblem {
    pub spec: DesignSpec,
    section: Section,
    reference_area: Vec<f64>,
    element_mass_per_ratio: Vec<f64>,
    reference_mass: f64,
    /// Reference values that make the scaled functions O(1).
    f_ref: f64,
    tip_ref: f64,
    clamped: System,
    on_hub: Option<System>,
    state: Option<State>,
    modal: ModalSettings,
    /// Shape (nodal coordinates) of the goal's mode at the last accepted design.
    goal_shape: Option<Vec<f64>>,
    /// Times the goal's mode changed identity (MAC < 0.8 with its shape at the previous
    /// accepted design): a sign that frequencies crossed.
    pub mode_switches: usize,
}

fn configuration_of(goal: &Goal) -> Option<Configuration> {
    match goal {
        Goal::MaxFrequency { configuration, .. } | Goal::MaxBandwidth { configuration, .. } => {
            Some(*configuration)
        }
        Goal::MinTipDeflection => None,
    }
}

impl LinkDesignProblem {
    pub fn new(spec: DesignSpec) -> Result<Self> {
        let link = &spec.reference;
        let n = link.n_elements();
        if spec.lower_m.len() != n || spec.upper_m.len() != n {
            return Err(Error::invalid(
                "optimise.bounds",
                "need one bound per element",
            ));
        }
        for e in 0..n {
            let (l, u) = (spec.lower_m[e], spec.upper_m[e]);
            if !(l.is_finite() && u.is_finite()) {
                return Err(Error::invalid(
                    "optimise.bounds",
                    format!("element {e}: bounds must be finite"),
                ));
            }
            if l <= link.section.min_design() {
                return Err(Error::invalid(
                    "optimise.lower_bound",
                    format!(
                        "element {e}: a lower bound of {l} m leaves no admissible {}: it must \
                         exceed {} m (twice the wall thickness of the tube)",
                        link.section.design_name(),
                        link.section.min_design()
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
        if !(spec.mass_factor.is_finite() && spec.mass_factor > 0.0) {
            return Err(Error::invalid(
                "optimise.mass_factor",
                format!("must be positive, got {}", spec.mass_factor),
            ));
        }
        let section = link.section;
        let reference_area: Vec<f64> = link
            .design
            .iter()
            .map(|&x| section.properties(x).area_m2)
            .collect();
        let element_mass_per_ratio: Vec<f64> = (0..n)
            .map(|e| link.material.density_kg_m3 * link.element_lengths_m[e] * reference_area[e])
            .collect();
        let reference_mass = link.mass_kg();
        // Mass bounds implied by the diameter bounds: the budget must lie between them.
        let mass_at = |xs: &[f64]| -> f64 {
            (0..n)
                .map(|e| {
                    link.material.density_kg_m3
                        * link.element_lengths_m[e]
                        * section.properties(xs[e]).area_m2
                })
                .sum()
        };
        let (m_lo, m_hi) = (mass_at(&spec.lower_m), mass_at(&spec.upper_m));
        let budget = spec.mass_factor * reference_mass;
        match spec.mass_rule {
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
        let clamped = System::new(&Model::new(link.clone(), Support::Clamped, spec.payload)?)?;
        let on_hub = match spec.hub {
            Some(hub) => Some(System::new(&Model::new(
                link.clone(),
                Support::Hub {
                    hub,
                    joint: spec.joint,
                },
                spec.payload,
            )?)?),
            None => None,
        };
        if configuration_of(&spec.goal) == Some(Configuration::System) && on_hub.is_none() {
            return Err(Error::invalid(
                "optimise.configuration",
                "a system frequency needs a [hub]",
            ));
        }
        match spec.goal {
            Goal::MaxFrequency { mode: 0, .. } => {
                return Err(Error::invalid("optimise.mode", "modes are numbered from 1"))
            }
            Goal::MaxBandwidth { lower_mode: 0, .. } => {
                return Err(Error::invalid("optimise.mode", "modes are numbered from 1"))
            }
            _ => {}
        }
        let mut problem = LinkDesignProblem {
            spec,
            section,
            reference_area,
            element_mass_per_ratio,
            reference_mass,
            f_ref: 1.0,
            tip_ref: 1.0,
            clamped,
            on_hub,
            state: None,
            modal: ModalSettings::default(),
            goal_shape: None,
            mode_switches: 0,
        };
        // Reference values at the reference link.
        let ones = vec![1.0; n];
        problem.analyse(&ones)?;
        let state = problem.state.as_ref().expect("just analysed");
        problem.tip_ref = state.statics.as_ref().map_or(1.0, |s| s.tip_deflection_m);
        if let Some(c) = configuration_of(&problem.spec.goal) {
            let k = problem.first_mode_needed();
            let modes = problem.modes_of(c).expect("analysed");
            let (f, shape) = (
                modes.elastic_frequencies_hz()[k],
                modes.elastic_shapes()[k].clone(),
            );
            problem.f_ref = f;
            problem.goal_shape = Some(shape);
        }
        Ok(problem)
    }

    pub fn n_elements(&self) -> usize {
        self.spec.reference.n_elements()
    }

    /// Number of bound variables appended to the area ratios.
    fn n_aux(&self) -> usize {
        match self.spec.goal {
            Goal::MaxFrequency { .. } => 1,
            Goal::MaxBandwidth { .. } => 2,
            Goal::MinTipDeflection => 0,
        }
    }

    /// Lowest (0-based) elastic mode the goal looks at.
    fn first_mode_needed(&self) -> usize {
        match self.spec.goal {
            Goal::MaxFrequency { mode, .. } => mode - 1,
            Goal::MaxBandwidth { lower_mode, .. } => lower_mode - 1,
            Goal::MinTipDeflection => 0,
        }
    }

    fn modes_needed(&self) -> usize {
        self.spec.modes_needed()
    }

    /// Diameters (design values) of area ratios v.
    pub fn design_of(&self, v: &[f64]) -> Result<Vec<f64>> {
        v.iter()
            .zip(&self.reference_area)
            .map(|(&r, &a)| {
                if !(r.is_finite() && r > 0.0) {
                    return Err(Error::invalid(
                        "design",
                        format!("area ratio {r} is not positive"),
                    ));
                }
                self.section.design_for_area(r * a)
            })
            .collect()
    }

    /// Area ratios of design values x.
    pub fn ratios_of(&self, x: &[f64]) -> Vec<f64> {
        x.iter()
            .zip(&self.reference_area)
            .map(|(&d, &a)| self.section.properties(d).area_m2 / a)
            .collect()
    }

    pub fn mass_of_ratios(&self, v: &[f64]) -> f64 {
        v.iter()
            .zip(&self.element_mass_per_ratio)
            .map(|(a, b)| a * b)
            .sum()
    }

    fn modes_of(&self, c: Configuration) -> Option<&Modes> {
        let s = self.state.as_ref()?;
        match c {
            Configuration::Beam => s.beam.as_ref().map(|m| &m.modes),
            Configuration::System => s.system.as_ref().map(|m| &m.modes),
        }
    }

    /// Run the analyses the goal and constraints need at ratios v (cached).
    fn analyse(&mut self, v: &[f64]) -> Result<()> {
        if self.state.as_ref().is_some_and(|s| s.v == v) {
            return Ok(());
        }
        let design = self.design_of(v)?;
        let needs_static = matches!(self.spec.goal, Goal::MinTipDeflection)
            || self.spec.tip_deflection_limit_m.is_some()
            || self.state.is_none();
        let count = self.modes_needed();
        let mut beam = None;
        let mut system = None;
        let mut statics = None;
        self.clamped.set_design(&design)?;
        if needs_static {
            statics = Some(solve_static(
                &self.clamped,
                &tip_force(&self.clamped, self.spec.tip_force_n),
            )?);
        }
        let want = configuration_of(&self.spec.goal);
        // Warm starts from the last analysed design: consecutive designs of an
        // optimisation are close, so the previous subspace is nearly invariant.
        let warm = |m: Option<&ModalState>| m.map(|m| m.modes.subspace.clone());
        let previous_beam = warm(self.state.as_ref().and_then(|s| s.beam.as_ref()));
        let previous_system = warm(self.state.as_ref().and_then(|s| s.system.as_ref()));
        if want == Some(Configuration::Beam) || self.state.is_none() {
            beam = Some(ModalState {
                modes: solve_modes_from(
                    &self.clamped,
                    count,
                    &self.modal,
                    previous_beam.as_deref(),
                )?,
            });
        }
        if let Some(sys) = self.on_hub.as_mut() {
            if want == Some(Configuration::System) || self.state.is_none() {
                sys.set_design(&design)?;
                system = Some(ModalState {
                    modes: solve_modes_from(sys, count, &self.modal, previous_system.as_deref())?,
                });
            }
        }
        self.state = Some(State {
            v: v.to_vec(),
            beam,
            system,
            statics,
        });
        Ok(())
    }

    /// The goal's frequencies f_j / f_ref for the modes the bound formulation uses.
    fn scaled_frequencies(&self, modes: &Modes, js: &[usize]) -> Vec<f64> {
        let f = modes.elastic_frequencies_hz();
        js.iter().map(|&j| f[j] / self.f_ref).collect()
    }

    /// The elastic mode (0-based) of `modes` whose shape matches the goal's mode at the
    /// last accepted design best, by the modal assurance criterion.
    fn tracked_index(&self, modes: &Modes, system: &System) -> usize {
        let k = self.first_mode_needed();
        let Some(reference) = self.goal_shape.as_ref() else {
            return k;
        };
        let shapes = modes.elastic_shapes();
        (0..shapes.len())
            .map(|j| (j, mac(system, reference, &shapes[j])))
            .fold(
                (k, -1.0),
                |best, (j, m)| if m > best.1 { (j, m) } else { best },
            )
            .0
    }

    fn goal_system(&self, c: Configuration) -> &System {
        match c {
            Configuration::Beam => &self.clamped,
            Configuration::System => self.on_hub.as_ref().expect("hub system"),
        }
    }

    /// (upper-side modes, lower-side modes) of the bound formulation, 0-based.
    fn bound_modes(&self) -> (Vec<usize>, Vec<usize>) {
        match self.spec.goal {
            Goal::MaxFrequency {
                configuration,
                mode,
            } if self.spec.track_mode => {
                let j = match self.modes_of(configuration) {
                    Some(m) => self.tracked_index(m, self.goal_system(configuration)),
                    None => mode - 1,
                };
                (vec![j], vec![])
            }
            Goal::MaxFrequency { mode, .. } => (vec![mode - 1, mode], vec![]),
            Goal::MaxBandwidth { lower_mode, .. } => {
                let k = lower_mode - 1;
                let lower = if k > 0 { vec![k - 1, k] } else { vec![k] };
                (vec![k + 1, k + 2], lower)
            }
            Goal::MinTipDeflection => (vec![], vec![]),
        }
    }

    /// A feasible start: the given ratios scaled to the mass budget and clipped to bounds.
    pub fn start_point(&mut self, v: &[f64]) -> Result<Vec<f64>> {
        let (lo, hi) = self.bounds();
        let n = self.n_elements();
        let mut v: Vec<f64> = (0..n).map(|e| v[e].clamp(lo[e], hi[e])).collect();
        let budget = self.spec.mass_factor * self.reference_mass;
        let must_scale = match self.spec.mass_rule {
            MassRule::Equal => true,
            MassRule::AtMost => self.mass_of_ratios(&v) > budget,
        };
        if must_scale {
            // Scale towards the budget; repeat because clipping moves the mass.
            for _ in 0..60 {
                let m = self.mass_of_ratios(&v);
                if (m - budget).abs() <= 1e-14 * budget {
                    break;
                }
                let s = budget / m;
                for e in 0..n {
                    v[e] = (v[e] * s).clamp(lo[e], hi[e]);
                }
            }
        }
        self.analyse(&v)?;
        let mut x = v;
        let (upper, lower) = self.bound_modes();
        if let Some(c) = configuration_of(&self.spec.goal) {
            let modes = self.modes_of(c).expect("analysed").clone();
            let up = self.scaled_frequencies(&modes, &upper);
            x.push(up.iter().cloned().fold(f64::INFINITY, f64::min));
            if !lower.is_empty() {
                let low = self.scaled_frequencies(&modes, &lower);
                x.push(low.iter().cloned().fold(0.0, f64::max));
            }
        }
        Ok(x)
    }
}

impl LinkDesignProblem {
    /// Gradients are asked for at accepted points only: there the goal's mode shape is
    /// compared with the previous one (a mode switch when MAC < 0.8) and becomes the new
    /// reference for tracking.
    fn accept_goal_shape(&mut self) {
        let Some(c) = configuration_of(&self.spec.goal) else {
            return;
        };
        let Some(modes) = self.modes_of(c) else {
            return;
        };
        let system = self.goal_system(c);
        let j = if self.spec.track_mode {
            self.tracked_index(modes, system)
        } else {
            self.first_mode_needed()
        };
        let shape = modes.elastic_shapes()[j].clone();
        if let Some(previous) = &self.goal_shape {
            if mac(system, previous, &shape) < 0.8 {
                self.mode_switches += 1;
            }
        }
        self.goal_shape = Some(shape);
    }

    /// The elastic mode (0-based) the goal follows at the last analysed design.
    pub fn goal_mode_index(&self) -> Option<usize> {
        let (upper, lower) = self.bound_modes();
        match self.spec.goal {
            Goal::MaxFrequency { .. } => upper.first().copied(),
            Goal::MaxBandwidth { .. } => lower.last().copied(),
            Goal::MinTipDeflection => None,
        }
    }
}

impl NlpProblem for LinkDesignProblem {
    fn dimension(&self) -> usize {
        self.n_elements() + self.n_aux()
    }

    fn bounds(&self) -> (Vec<f64>, Vec<f64>) {
        let mut lo = self.ratios_of(&self.spec.lower_m);
        let mut hi = self.ratios_of(&self.spec.upper_m);
        for _ in 0..self.n_aux() {
            lo.push(0.0);
            hi.push(1e3);
        }
        (lo, hi)
    }

    fn linear_variables(&self) -> Vec<bool> {
        let mut v = vec![false; self.n_elements()];
        v.resize(self.dimension(), true);
        v
    }

    fn constraint_kinds(&self) -> Vec<ConstraintKind> {
        let mut k = vec![match self.spec.mass_rule {
            MassRule::Equal => ConstraintKind::Equality,
            MassRule::AtMost => ConstraintKind::Inequality,
        }];
        if self.spec.tip_deflection_limit_m.is_some() {
            k.push(ConstraintKind::Inequality);
        }
        let (upper, lower) = self.bound_modes();
        k.extend(std::iter::repeat_n(
            ConstraintKind::Inequality,
            upper.len() + lower.len(),
        ));
        k
    }

    fn values(&mut self, x: &[f64]) -> Result<Values> {
        let n = self.n_elements();
        self.analyse(&x[..n])?;
        let budget = self.spec.mass_factor * self.reference_mass;
        let mut constraints = vec![(self.mass_of_ratios(&x[..n]) - budget) / self.reference_mass];
        let state = self.state.as_ref().expect("analysed");
        if let Some(limit) = self.spec.tip_deflection_limit_m {
            let tip = state
                .statics
                .as_ref()
                .expect("static analysis")
                .tip_deflection_m;
            constraints.push(tip / limit - 1.0);
        }
        let (upper, lower) = self.bound_modes();
        let objective = match (self.spec.goal, configuration_of(&self.spec.goal)) {
            (Goal::MinTipDeflection, _) => {
                state
                    .statics
                    .as_ref()
                    .expect("static analysis")
                    .tip_deflection_m
                    / self.tip_ref
            }
            (goal, Some(c)) => {
                let modes = self.modes_of(c).expect("analysed");
                let beta = x[n];
                for f in self.scaled_frequencies(modes, &upper) {
                    constraints.push(beta - f);
                }
                if let Goal::MaxBandwidth { .. } = goal {
                    let gamma = x[n + 1];
                    for f in self.scaled_frequencies(modes, &lower) {
                        constraints.push(f - gamma);
                    }
                    -(beta - gamma)
                } else {
                    -beta
                }
            }
            _ => unreachable!("frequency goals have a configuration"),
        };
        Ok(Values {
            objective,
            constraints,
        })
    }

    fn gradients(&mut self, x: &[f64]) -> Result<Gradients> {
        let n = self.n_elements();
        self.analyse(&x[..n])?;
        self.accept_goal_shape();
        let dim = self.dimension();
        let design = self.design_of(&x[..n])?;
        // ∂x_e/∂v_e = A_ref,e / (dA/dx)_e.
        let dx_dv: Vec<f64> = design
            .iter()
            .zip(&self.reference_area)
            .map(|(&d, &a)| a / self.section.properties(d).d_area)
            .collect();
        let to_ratio = |g: Vec<f64>| -> Vec<f64> {
            let mut out: Vec<f64> = g.iter().zip(&dx_dv).map(|(a, b)| a * b).collect();
            out.resize(dim, 0.0);
            out
        };
        let mut mass_row: Vec<f64> = self
            .element_mass_per_ratio
            .iter()
            .map(|m| m / self.reference_mass)
            .collect();
        mass_row.resize(dim, 0.0);
        let mut jacobian = vec![mass_row];
        let state = self.state.as_ref().expect("analysed");
        let tip_grad = || -> Vec<f64> {
            let s = state.statics.as_ref().expect("static analysis");
            to_ratio(tip_deflection_gradient(
                &self.clamped,
                s,
                self.spec.tip_force_n,
            ))
        };
        if let Some(limit) = self.spec.tip_deflection_limit_m {
            jacobian.push(tip_grad().into_iter().map(|g| g / limit).collect());
        }
        let (upper, lower) = self.bound_modes();
        let mut objective = vec![0.0; dim];
        match configuration_of(&self.spec.goal) {
            None => {
                objective = tip_grad().into_iter().map(|g| g / self.tip_ref).collect();
            }
            Some(c) => {
                let (system, modes) = match c {
                    Configuration::Beam => (&self.clamped, self.modes_of(c).expect("analysed")),
                    Configuration::System => (
                        self.on_hub.as_ref().expect("hub system"),
                        self.modes_of(c).expect("analysed"),
                    ),
                };
                let freq_grad = |j: usize| -> Result<Vec<f64>> {
                    let g = frequency_gradient(system, modes, j)?;
                    Ok(to_ratio(g.into_iter().map(|v| v / self.f_ref).collect()))
                };
                for &j in &upper {
                    let mut row: Vec<f64> = freq_grad(j)?.into_iter().map(|v| -v).collect();
                    row[n] = 1.0;
                    jacobian.push(row);
                }
                for &j in &lower {
                    let mut row = freq_grad(j)?;
                    row[n + 1] = -1.0;
                    jacobian.push(row);
                }
                objective[n] = -1.0;
                if !lower.is_empty() {
                    objective[n + 1] = 1.0;
                }
            }
        }
        Ok(Gradients {
            objective,
            jacobian,
        })
    }
}
