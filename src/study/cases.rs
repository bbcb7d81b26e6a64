//! Analysis cases: a payload on the link, analysed as a cantilever ("beam") and, where the
//! problem has a hub, on its hub ("system"), under the static tip force.

use crate::analysis::{
    solve_modes_from, solve_static, static_load, ModalSettings, Modes, StaticResponse,
};
use crate::dynamics::gradient::{dynamic_gradients, dynamic_responses, DynamicGradients};
use crate::dynamics::Simulation;
use crate::error::{Error, Result};
use crate::fem::{EndSupports, Hub, Joint, Link, Model, Payload, Support, System};

use super::response::Configuration;

/// The KS parameter of the bending-stress response when the problem file gives none.
pub const DEFAULT_STRESS_KS: f64 = 50.0;

/// One analysis case.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AnalysisCase {
    /// µ = payload mass / reference link mass.
    pub payload_ratio: f64,
    pub payload: Payload,
}

/// What a case's analysis must deliver.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Needs {
    /// Elastic modes of the cantilever (0: none).
    pub beam_modes: usize,
    /// Elastic modes on the hub (0: none).
    pub system_modes: usize,
    pub statics: bool,
    /// The simulation and its design derivatives.
    pub dynamics: bool,
    /// The buckling analysis.
    pub buckling: bool,
}

impl Needs {
    /// The union of two needs.
    pub fn with(self, other: Needs) -> Needs {
        Needs {
            beam_modes: self.beam_modes.max(other.beam_modes),
            system_modes: self.system_modes.max(other.system_modes),
            statics: self.statics || other.statics,
            dynamics: self.dynamics || other.dynamics,
            buckling: self.buckling || other.buckling,
        }
    }

    pub fn modes(&mut self, c: Configuration) -> &mut usize {
        match c {
            Configuration::Beam => &mut self.beam_modes,
            Configuration::System => &mut self.system_modes,
        }
    }
}

/// A case's systems and their analyses at the latest design.
pub struct CaseAnalysis {
    pub case: AnalysisCase,
    pub tip_force_n: f64,
    pub link_mass_kg: f64,
    pub clamped: System,
    /// The link on the hub (validated with the case), whose system is assembled when an
    /// analysis first needs it: a goal on the cantilever alone (a tip deflection, a beam
    /// frequency) never does: assembling it lazily took a 20-element Prob-I run's setup
    /// from 0.059 to 0.034 ms.
    hub_model: Option<Model>,
    on_hub: Option<System>,
    /// The design variable of the derivatives, for a hub system assembled later.
    derivative: Option<crate::fem::DesignVariable>,
    beam: Option<Modes>,
    system: Option<Modes>,
    statics: Option<StaticResponse>,
    /// The case's simulation and the p-norm exponent, for dynamic responses.
    simulation: Option<(Simulation, f64)>,
    /// KS parameter ρ and reference stress σ_ref of the bending-stress response.
    stress_parameters: (f64, f64),
    /// The bending stress at the last design, computed when first asked for (most goals
    /// have no stress response).
    stress: std::cell::OnceCell<Option<crate::analysis::stress::BendingStress>>,
    /// Second sizes per element to analyse with, where they are design variables.
    second_sizes: Option<Vec<f64>>,
    /// Gravity across the link in the static load case (self weight and payload weight),
    /// m/s²; 0 for the tip force alone.
    static_gravity_m_s2: f64,
    /// Tip load (N, the payload's weight added) and gravity of the buckling analysis.
    buckling_loads: (f64, f64),
    buckling: Option<crate::analysis::buckling::Buckling>,
    /// The dynamic responses' values at the last design (no gradients: most evaluations
    /// are line-search points that need none).
    dynamics: Option<DynamicGradients>,
    /// Their gradients, computed when first asked for at this design.
    dynamic_gradients: std::cell::OnceCell<DynamicGradients>,
}

impl CaseAnalysis {
    /// The analyses of one case: `link` with the case's payload on `supports` (its beam
    /// configuration) and, with a hub, on the hub.
    pub fn new(
        link: &Link,
        supports: EndSupports,
        hub: Option<Hub>,
        joint: Option<Joint>,
        case: AnalysisCase,
        tip_force_n: f64,
    ) -> Result<Self> {
        let clamped = System::new(&supports.model(link.clone(), case.payload)?)?;
        let hub_model = match hub {
            Some(hub) => Some(Model::new(
                link.clone(),
                Support::Hub { hub, joint },
                case.payload,
            )?),
            None => None,
        };
        Ok(CaseAnalysis {
            case,
            tip_force_n,
            link_mass_kg: link.mass_kg(),
            clamped,
            hub_model,
            on_hub: None,
            derivative: None,
            beam: None,
            system: None,
            statics: None,
            simulation: None,
            dynamics: None,
            dynamic_gradients: std::cell::OnceCell::new(),
            stress_parameters: (
                DEFAULT_STRESS_KS,
                crate::analysis::stress::stress_scale(link, tip_force_n, 0.0),
            ),
            stress: std::cell::OnceCell::new(),
            static_gravity_m_s2: 0.0,
            second_sizes: None,
            buckling_loads: (0.0, 0.0),
            buckling: None,
        })
    }

    /// The case with gravity across the link in its static load case.
    pub fn with_static_gravity(mut self, gravity_m_s2: f64) -> Self {
        self.static_gravity_m_s2 = gravity_m_s2;
        self
    }

    pub fn static_gravity_m_s2(&self) -> f64 {
        self.static_gravity_m_s2
    }

    /// Second sizes per element (widths, wall ratios: a second design variable) for the
    /// analyses that follow; each system takes them with its next design.
    pub fn set_widths(&mut self, widths_m: &[f64]) {
        self.second_sizes = Some(widths_m.to_vec());
    }

    /// Take the gradients of the responses with respect to `variable` (the analyses
    /// themselves do not change).
    pub fn set_derivative_variable(&mut self, variable: crate::fem::DesignVariable) {
        self.clamped.set_derivative_variable(variable);
        self.derivative = Some(variable);
        if let Some(sys) = self.on_hub.as_mut() {
            sys.set_derivative_variable(variable);
        }
    }

    /// The system on the hub at `design`, assembled on first use; `None` without a hub.
    fn hub_system(&mut self, design: &[f64]) -> Result<Option<&mut System>> {
        let Some(model) = &self.hub_model else {
            return Ok(None);
        };
        if self.on_hub.is_none() {
            let mut sys = System::new(model)?;
            if let Some(variable) = self.derivative {
                sys.set_derivative_variable(variable);
            }
            self.on_hub = Some(sys);
        }
        let sys = self.on_hub.as_mut().expect("just assembled");
        sys.set_sizes(design, self.second_sizes.as_deref())?;
        Ok(Some(sys))
    }

    /// The case with the loads of its buckling analysis: a tip load (N) and gravity (m/s²)
    /// acting on the link and, through the tip, on the payload.
    pub fn with_buckling_loads(mut self, tip_load_n: f64, gravity_m_s2: f64) -> Self {
        self.buckling_loads = (
            tip_load_n + self.case.payload.mass_kg * gravity_m_s2,
            gravity_m_s2,
        );
        self
    }

    pub fn gravity_m_s2(&self) -> f64 {
        self.buckling_loads.1
    }

    /// The buckling analysis of the last [`Self::analyse`], if it was needed.
    pub fn buckling(&self) -> Option<&crate::analysis::buckling::Buckling> {
        self.buckling.as_ref()
    }

    /// The case with the bending-stress response's KS parameter and reference stress.
    pub fn with_stress_parameters(mut self, rho: f64, sigma_ref: f64) -> Self {
        self.stress_parameters = (rho, sigma_ref);
        self
    }

    pub fn stress_parameters(&self) -> (f64, f64) {
        self.stress_parameters
    }

    /// The bending stress of the last [`Self::analyse`] (None for links it is not derived
    /// for, or without the static analysis).
    pub fn stress(&self) -> Option<&crate::analysis::stress::BendingStress> {
        self.stress
            .get_or_init(|| {
                let (rho, sigma_ref) = self.stress_parameters;
                let statics = self.statics.as_ref()?;
                crate::analysis::stress::bending_stress(
                    &self.clamped,
                    statics,
                    rho,
                    sigma_ref,
                    self.static_gravity_m_s2,
                )
                .ok()
            })
            .as_ref()
    }

    /// The case with a simulation (on its hub) for the dynamic responses, the maximum over
    /// time steps smoothed by the p-norm of `exponent`.
    pub fn with_simulation(mut self, simulation: Simulation, exponent: f64) -> Self {
        self.simulation = Some((simulation, exponent));
        self
    }

    /// Analyse the case at `design` (m per element) for `needs`, warm-starting the modal
    /// analyses from the previous design's subspaces (consecutive designs of an
    /// optimisation are close, so that subspace is nearly invariant).
    pub fn analyse(&mut self, design: &[f64], needs: Needs, modal: &ModalSettings) -> Result<()> {
        self.clamped
            .set_sizes(design, self.second_sizes.as_deref())?;
        self.link_mass_kg = self.clamped.link().mass_kg();
        self.statics = if needs.statics {
            Some(solve_static(
                &self.clamped,
                &static_load(
                    &self.clamped,
                    self.tip_force_n,
                    self.static_gravity_m_s2,
                    &self.case.payload,
                ),
            )?)
        } else {
            None
        };
        self.stress = std::cell::OnceCell::new();
        self.buckling = if needs.buckling {
            let (tip, g) = self.buckling_loads;
            Some(crate::analysis::buckling::critical_load_factor(
                &self.clamped,
                tip,
                g,
            )?)
        } else {
            None
        };
        let warm = |m: &Option<Modes>| m.as_ref().map(|m| m.subspace.clone());
        self.beam = if needs.beam_modes > 0 {
            let start = warm(&self.beam);
            Some(solve_modes_from(
                &self.clamped,
                needs.beam_modes,
                modal,
                start.as_deref(),
            )?)
        } else {
            None
        };
        self.system = match needs.system_modes {
            0 => None,
            count => {
                let start = warm(&self.system);
                match self.hub_system(design)? {
                    Some(sys) => Some(solve_modes_from(sys, count, modal, start.as_deref())?),
                    None => None,
                }
            }
        };
        self.dynamics = if needs.dynamics {
            let missing = || {
                Error::invalid(
                    "simulation",
                    "a dynamic response needs a [hub] and a [simulation] section",
                )
            };
            // Taken out while the hub system borrows the case, and put back.
            let (sim, exponent) = self.simulation.take().ok_or_else(missing)?;
            let responses = match self.hub_system(design) {
                Ok(Some(sys)) => dynamic_responses(sys, &sim, exponent, false),
                Ok(None) => Err(missing()),
                Err(e) => Err(e),
            };
            self.simulation = Some((sim, exponent));
            Some(responses?)
        } else {
            None
        };
        self.dynamic_gradients = std::cell::OnceCell::new();
        Ok(())
    }

    /// The simulated responses (values only) from the last [`Self::analyse`].
    pub fn dynamics(&self) -> &DynamicGradients {
        self.dynamics.as_ref().expect("dynamics analysed")
    }

    /// The simulated responses with their gradients at the last analysed design: one
    /// forward pass with a derivative per element, run on the first call and kept.
    pub fn dynamic_gradients(&self) -> Result<&DynamicGradients> {
        if let Some(g) = self.dynamic_gradients.get() {
            return Ok(g);
        }
        let (Some(sys), Some((sim, exponent))) = (self.on_hub.as_ref(), &self.simulation) else {
            return Err(Error::invalid(
                "simulation",
                "a dynamic response needs a [hub] and a [simulation] section",
            ));
        };
        let g = dynamic_gradients(sys, sim, *exponent)?;
        Ok(self.dynamic_gradients.get_or_init(|| g))
    }

    /// Elastic frequencies (Hz) of a configuration analysed by the last [`Self::analyse`].
    pub fn frequencies_hz(&self, c: Configuration) -> Vec<f64> {
        self.modal(c).1.elastic_frequencies_hz()
    }

    /// The system and modes of a configuration analysed by the last [`Self::analyse`].
    pub fn modal(&self, c: Configuration) -> (&System, &Modes) {
        match c {
            Configuration::Beam => (
                &self.clamped,
                self.beam.as_ref().expect("beam modes analysed"),
            ),
            Configuration::System => (
                self.on_hub.as_ref().expect("a hub"),
                self.system.as_ref().expect("system modes analysed"),
            ),
        }
    }

    pub fn statics(&self) -> &StaticResponse {
        self.statics.as_ref().expect("static analysis")
    }
}
