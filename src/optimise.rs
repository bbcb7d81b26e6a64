//! Optimising the link of a problem file: the design problem, the SQP run and the analyses
//! of the optimised and the reference link.

use crate::design::{Configuration, DesignSpec, Goal, LinkDesignProblem};
use crate::error::Result;
use crate::fem::Link;
use crate::optim::{Iteration, OptimisationResult, Sqp, SqpSettings};
use crate::report::{analyse_link, CaseReport};
use crate::spec::Problem;
use serde::Serialize;

/// An optimised link with its analyses.
#[derive(Clone, Debug)]
pub struct OptimisedDesign {
    pub spec: DesignSpec,
    pub result: OptimisationResult,
    /// Design variable per element, m.
    pub design_m: Vec<f64>,
    pub start_m: Vec<f64>,
    pub link: Link,
    /// Analyses of the optimised link at the optimisation payload.
    pub report: CaseReport,
    /// The same for the reference (uniform) link of mass M.
    pub uniform: CaseReport,
    pub payload_ratio: f64,
    /// Times the goal's mode changed identity between accepted designs (MAC < 0.8).
    pub mode_switches: usize,
    /// The elastic mode (1-based) the goal followed at the optimum.
    pub goal_mode: Option<usize>,
    /// Elements (1-based) whose start value lay outside the bounds and was projected
    /// onto them before the run.
    pub start_projected_elements: Vec<usize>,
}

/// Elements (1-based) of `start_m` outside the bounds of `spec`.
pub fn start_outside_bounds(spec: &DesignSpec, start_m: &[f64]) -> Vec<usize> {
    start_m
        .iter()
        .enumerate()
        .filter(|&(e, &x)| x < spec.lower_m[e] || x > spec.upper_m[e])
        .map(|(e, _)| e + 1)
        .collect()
}

/// Name, unit and value of the goal's quantity in a report.
pub fn objective_of(goal: &Goal, r: &CaseReport) -> (String, f64) {
    let freqs = |c: &Configuration| -> &[f64] {
        match c {
            Configuration::Beam => &r.beam_frequencies_hz,
            Configuration::System => r.system_frequencies_hz.as_deref().unwrap_or(&[]),
        }
    };
    let prefix = |c: &Configuration| match c {
        Configuration::Beam => "beam",
        Configuration::System => "system",
    };
    match goal {
        Goal::MaxFrequency {
            configuration,
            mode,
        } => (
            format!("{}_frequency_{mode}_hz", prefix(configuration)),
            freqs(configuration)[mode - 1],
        ),
        Goal::MaxBandwidth {
            configuration,
            lower_mode,
        } => {
            let f = freqs(configuration);
            (
                format!(
                    "{}_bandwidth_{}_{}_hz",
                    prefix(configuration),
                    lower_mode,
                    lower_mode + 1
                ),
                f[*lower_mode] - f[lower_mode - 1],
            )
        }
        Goal::MinTipDeflection => ("tip_deflection_m".to_string(), r.tip_deflection_m),
    }
}

/// Run the `[optimise]` section of `problem`, with optional solver settings that override
/// the file's. `observe` sees every iteration.
pub fn optimise(
    problem: &Problem,
    settings: Option<SqpSettings>,
    observe: &mut dyn FnMut(&Iteration),
) -> Result<OptimisedDesign> {
    let (spec, start_m) = problem.design_problem()?;
    let settings = settings
        .or_else(|| problem.optimise.as_ref().and_then(|o| o.solver))
        .unwrap_or_default();
    optimise_spec(problem, spec, &start_m, settings, observe)
}

/// Optimise a design problem from the start design `start_m`.
pub fn optimise_spec(
    problem: &Problem,
    spec: DesignSpec,
    start_m: &[f64],
    settings: SqpSettings,
    observe: &mut dyn FnMut(&Iteration),
) -> Result<OptimisedDesign> {
    let start_projected_elements = start_outside_bounds(&spec, start_m);
    let mut nlp = LinkDesignProblem::new(spec.clone()).map_err(|e| e.in_file(&problem.file))?;
    let start_ratios = nlp.ratios_of(start_m);
    let x0 = nlp.start_point(&start_ratios)?;
    let result = Sqp::new(settings).run(&mut nlp, &x0, observe)?;
    let n = nlp.n_elements();
    let design_m = nlp.design_of(&result.x[..n])?;
    let mode_switches = nlp.mode_switches;
    let goal_mode = nlp.goal_mode_index().map(|k| k + 1);
    let link = spec.reference.with_design(design_m.clone())?;
    let payload_ratio = spec.payload.mass_kg / spec.reference.mass_kg();
    let needed = spec.goal.highest_mode().max(1);
    let mut analysis = problem.clone();
    analysis.modes = analysis.modes.max(needed).max(goal_mode.unwrap_or(0));
    let report = analyse_link(&analysis, &link, payload_ratio, spec.payload)?;
    let uniform = analyse_link(&analysis, &spec.reference, payload_ratio, spec.payload)?;
    Ok(OptimisedDesign {
        start_m: nlp.design_of(&x0[..n])?,
        spec,
        result,
        design_m,
        link,
        report,
        uniform,
        payload_ratio,
        mode_switches,
        goal_mode,
        start_projected_elements,
    })
}

/// The analysis keys of a report, as they appear in `summary.json`.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct AnalysisSummary {
    pub mass_kg: f64,
    pub beam_frequencies_hz: Vec<f64>,
    pub system_frequencies_hz: Option<Vec<f64>>,
    pub tip_deflection_m: f64,
}

impl From<&CaseReport> for AnalysisSummary {
    fn from(r: &CaseReport) -> Self {
        AnalysisSummary {
            mass_kg: r.mass_kg,
            beam_frequencies_hz: r.beam_frequencies_hz.clone(),
            system_frequencies_hz: r.system_frequencies_hz.clone(),
            tip_deflection_m: r.tip_deflection_m,
        }
    }
}

/// The content of `summary.json`.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Summary {
    pub problem: String,
    pub title: String,
    pub status: String,
    /// The goal's quantity at the optimum (Hz or m, see `objective_name`).
    pub objective: f64,
    pub objective_name: String,
    /// The same quantity for the reference uniform link.
    pub uniform_objective: f64,
    /// objective / uniform_objective.
    pub objective_ratio: f64,
    pub iterations: usize,
    pub evaluations: usize,
    pub gradient_evaluations: usize,
    pub kkt_error: f64,
    pub stationarity: f64,
    pub complementarity: f64,
    /// Largest constraint violation (mass relative to M; tip deflection relative to its
    /// limit; bound-formulation rows relative to the reference frequency).
    pub max_violation: f64,
    /// Optimiser wall time, start-up and file writing excluded.
    pub wall_time_s: f64,
    pub n_elements: usize,
    pub payload_ratio: f64,
    pub mass_budget_kg: f64,
    pub mass_kg: f64,
    pub beam_frequencies_hz: Vec<f64>,
    pub system_frequencies_hz: Option<Vec<f64>>,
    pub tip_deflection_m: f64,
    pub uniform: AnalysisSummary,
    /// Times the objective's mode changed identity between accepted designs.
    pub mode_switches: usize,
    /// The elastic mode (1-based, sorted by frequency) the objective refers to at the
    /// optimum; differs from the file's `mode` only with `track_mode`.
    pub goal_mode: Option<usize>,
    /// Elements (1-based) whose start value lay outside the bounds and was projected onto
    /// them.
    pub start_projected_elements: Vec<usize>,
    pub design_m: Vec<f64>,
}

impl OptimisedDesign {
    /// The goal as the optimum refers to it: with mode tracking, the mode found by shape.
    pub fn reported_goal(&self) -> Goal {
        match (self.spec.goal, self.goal_mode) {
            (Goal::MaxFrequency { configuration, .. }, Some(mode)) if self.spec.track_mode => {
                Goal::MaxFrequency {
                    configuration,
                    mode,
                }
            }
            (goal, _) => goal,
        }
    }

    pub fn summary(&self, problem: &Problem) -> Summary {
        let (name, value) = objective_of(&self.reported_goal(), &self.report);
        let (_, uniform_value) = objective_of(&self.spec.goal, &self.uniform);
        let r = &self.result;
        Summary {
            problem: problem.file.clone(),
            title: problem.title.clone(),
            status: r.status.as_str().to_string(),
            objective: value,
            objective_name: name,
            uniform_objective: uniform_value,
            objective_ratio: value / uniform_value,
            iterations: r.effort.iterations,
            evaluations: r.effort.evaluations,
            gradient_evaluations: r.effort.gradient_evaluations,
            kkt_error: r.kkt.error(),
            stationarity: r.kkt.stationarity,
            complementarity: r.kkt.complementarity,
            max_violation: r.max_violation,
            wall_time_s: r.effort.wall_time_s,
            n_elements: self.link.n_elements(),
            payload_ratio: self.payload_ratio,
            mass_budget_kg: self.spec.mass_factor * self.spec.reference.mass_kg(),
            mass_kg: self.report.mass_kg,
            beam_frequencies_hz: self.report.beam_frequencies_hz.clone(),
            system_frequencies_hz: self.report.system_frequencies_hz.clone(),
            tip_deflection_m: self.report.tip_deflection_m,
            uniform: AnalysisSummary::from(&self.uniform),
            mode_switches: self.mode_switches,
            goal_mode: self.goal_mode,
            start_projected_elements: self.start_projected_elements.clone(),
            design_m: self.design_m.clone(),
        }
    }
}
