//! Optimising the link of a problem file: the study's program, the SQP run and the
//! analyses of the optimised and the reference link on every case.

use crate::app::analyse::{analyse_link, CaseReport};
use crate::error::Result;
use crate::fem::Link;
use crate::optim::{Iteration, OptimisationResult, Optimizer, Sqp, SqpSettings};
use crate::spec::Problem;
use crate::study::{Formulation, MassRule, OverCases, Response, Sense, StudyProblem};
use serde::Serialize;

/// An optimised link with its analyses.
#[derive(Clone, Debug)]
pub struct OptimisedDesign {
    pub spec: Formulation,
    pub result: OptimisationResult,
    /// Design variable per element, m.
    pub design_m: Vec<f64>,
    pub start_m: Vec<f64>,
    pub link: Link,
    /// Analyses of the optimised link on the first case.
    pub report: CaseReport,
    /// The same for the reference (uniform) link of mass M.
    pub uniform: CaseReport,
    /// Analyses of the optimised and the uniform link on every case.
    pub cases: Vec<CaseReport>,
    pub uniform_cases: Vec<CaseReport>,
    pub payload_ratio: f64,
    /// Times the goal's mode changed identity between accepted designs (MAC < 0.8).
    pub mode_switches: usize,
    /// The elastic mode (1-based) the goal followed at the optimum.
    pub goal_mode: Option<usize>,
    /// Elements (1-based) whose start value lay outside the bounds and was projected
    /// onto them before the run.
    pub start_projected_elements: Vec<usize>,
    /// The runs of a multi-start, where there were several.
    pub multistart: Option<crate::study::multistart::MultiStartSummary>,
    /// The coarse levels that placed the start (coarsest first; none where they were off
    /// or the mesh too coarse).
    pub coarse_levels: Vec<crate::app::coarse_to_fine::CoarseLevel>,
}

/// Elements (1-based) of `start_m` outside the bounds of `spec`.
pub fn start_outside_bounds(spec: &Formulation, start_m: &[f64]) -> Vec<usize> {
    start_m
        .iter()
        .enumerate()
        .filter(|&(e, &x)| x < spec.lower_m[e] || x > spec.upper_m[e])
        .map(|(e, _)| e + 1)
        .collect()
}

/// The value of a response in a case report (NaN for a mode the report does not hold).
pub fn response_value(response: &Response, r: &CaseReport) -> f64 {
    response.value(r)
}

/// Name of the objective as `summary.json` reports it: the first files' names for one
/// case (`beam_frequency_1_hz`, `beam_bandwidth_1_2_hz`, `tip_deflection_m`), else the
/// response name with how it is combined over the cases.
pub fn objective_name(spec: &Formulation, response: &Response) -> String {
    let o = &spec.objective;
    let terms = spec.cases_of(response, &[]).len();
    if terms == 1 && !o.relative {
        return match *response {
            Response::Frequency {
                configuration,
                mode,
            } => format!("{}_frequency_{mode}_hz", configuration.prefix()),
            Response::Bandwidth {
                configuration,
                lower_mode,
            } => format!(
                "{}_bandwidth_{lower_mode}_{}_hz",
                configuration.prefix(),
                lower_mode + 1
            ),
            r => r.name(),
        };
    }
    let mut name = match (&o.over, o.sense, terms) {
        (OverCases::WeightedSum(_), _, _) => format!("weighted_sum_{}", response.name()),
        (_, _, 1) => response.name(),
        (_, Sense::Maximise, _) => format!("min_over_cases_{}", response.name()),
        (_, Sense::Minimise, _) => format!("max_over_cases_{}", response.name()),
    };
    if o.relative {
        name.push_str("_relative_to_uniform");
    }
    name
}

/// The objective's value over the cases' reports (relative values against `uniform`).
pub fn objective_value(
    spec: &Formulation,
    response: &Response,
    reports: &[CaseReport],
    uniform: &[CaseReport],
) -> f64 {
    let o = &spec.objective;
    let values: Vec<f64> = spec
        .cases_of(response, &[])
        .into_iter()
        .map(|j| {
            let v = response_value(response, &reports[j]);
            if o.relative {
                v / response_value(&o.response, &uniform[j])
            } else {
                v
            }
        })
        .collect();
    match (&o.over, o.sense) {
        (OverCases::WeightedSum(w), _) => values.iter().zip(w).map(|(v, w)| v * w).sum(),
        (OverCases::WorstCase, Sense::Maximise) => {
            values.iter().cloned().fold(f64::INFINITY, f64::min)
        }
        (OverCases::WorstCase, Sense::Minimise) => {
            values.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
        }
    }
}

/// Run the `[optimise]` section of `problem`, with optional solver settings that override
/// the file's. `observe` sees every iteration.
pub fn optimise(
    problem: &Problem,
    settings: Option<SqpSettings>,
    observe: &mut dyn FnMut(&Iteration),
) -> Result<OptimisedDesign> {
    optimise_observed(problem, settings, observe, &mut |_| {})
}

/// As [`optimise`], telling `on_level` each coarse level's element count as it begins
/// (see [`crate::app::coarse_to_fine`]); `observe` sees the iterations on the problem's
/// own mesh.
pub fn optimise_observed(
    problem: &Problem,
    settings: Option<SqpSettings>,
    observe: &mut dyn FnMut(&Iteration),
    on_level: &mut dyn FnMut(usize),
) -> Result<OptimisedDesign> {
    let (spec, start_m) = problem.design_problem()?;
    let settings = settings.unwrap_or_else(|| problem.sqp_settings());
    optimise_sequenced(problem, spec, &start_m, settings, observe, on_level)
}

/// Optimise a formulation of `problem` from `start_m` placed by the coarse levels (see
/// [`crate::app::coarse_to_fine`]; `on_level` is told each level as it begins), the levels
/// reported with the design.
pub fn optimise_sequenced(
    problem: &Problem,
    spec: Formulation,
    start_m: &[f64],
    settings: SqpSettings,
    observe: &mut dyn FnMut(&Iteration),
    on_level: &mut dyn FnMut(usize),
) -> Result<OptimisedDesign> {
    let sequenced =
        crate::app::coarse_to_fine::sequenced_start_observed(problem, start_m, settings, on_level)?;
    let projected = start_outside_bounds(&spec, start_m);
    let mut design = optimise_spec(problem, spec, &sequenced.start_m, settings, observe)?;
    // Projected elements are the given start's, not the coarse levels' (which are in bounds).
    design.start_projected_elements = projected;
    design.coarse_levels = sequenced.levels;
    Ok(design)
}

/// Optimise a formulation from the start design `start_m`.
pub fn optimise_spec(
    problem: &Problem,
    spec: Formulation,
    start_m: &[f64],
    settings: SqpSettings,
    observe: &mut dyn FnMut(&Iteration),
) -> Result<OptimisedDesign> {
    let start_projected_elements = start_outside_bounds(&spec, start_m);
    let mut nlp = StudyProblem::new(spec.clone()).map_err(|e| e.in_file(&problem.file))?;
    let start_ratios = nlp.ratios_of(start_m);
    let x0 = nlp.start_point(&start_ratios)?;
    let optimizer: &dyn Optimizer = &Sqp::new(settings);
    let result = optimizer.minimise(&mut nlp, &x0, observe)?;
    let n = nlp.n_vars();
    let design_m = nlp.design_of(&result.x[..n])?;
    let mode_switches = nlp.mode_switches;
    let goal_mode = nlp.goal_mode_index().map(|k| k + 1);
    let link = spec.reference.with_design(design_m.clone())?.with_widths(
        nlp.widths_of(&result.x[..n])
            .or(spec.reference.second_sizes.clone()),
    )?;
    // Enough modes for every response the formulation names.
    let mut needed = spec.objective.response.highest_mode();
    for c in &spec.constraints {
        needed = needed.max(c.response.highest_mode());
    }
    let mut analysis = problem.clone();
    analysis.modes = analysis.modes.max(needed).max(goal_mode.unwrap_or(0));
    let mut cases = Vec::with_capacity(spec.cases.len());
    let mut uniform_cases = Vec::with_capacity(spec.cases.len());
    for case in &spec.cases {
        cases.push(analyse_link(
            &analysis,
            &link,
            case.payload_ratio,
            case.payload,
        )?);
        uniform_cases.push(analyse_link(
            &analysis,
            &spec.reference,
            case.payload_ratio,
            case.payload,
        )?);
    }
    Ok(OptimisedDesign {
        start_m: nlp.design_of(&x0[..n])?,
        payload_ratio: spec.cases[0].payload_ratio,
        report: cases[0].clone(),
        uniform: uniform_cases[0].clone(),
        cases,
        uniform_cases,
        spec,
        result,
        design_m,
        link,
        mode_switches,
        goal_mode,
        start_projected_elements,
        multistart: None,
        coarse_levels: Vec::new(),
    })
}

/// Optimise from `starts` start designs in parallel (see [`crate::study::multistart`])
/// and keep the best; `on_done` is called as each start finishes (from any thread).
pub fn optimise_multistart(
    problem: &Problem,
    starts: usize,
    seed: u64,
    shard: crate::study::shard::Shard,
    on_done: &(dyn Fn() + Sync),
) -> Result<OptimisedDesign> {
    use crate::study::multistart::{
        best_and_distinct, start_design, MultiStartSummary, StartOutcome,
    };
    use rayon::prelude::*;
    if starts == 0 {
        return Err(crate::Error::argument(
            "--starts",
            "must be at least 1, got 0",
        ));
    }
    let (spec, file_start) = problem.design_problem()?;
    let settings = problem.sqp_settings();
    super::parallel_outer_loop();
    shard.check_items(starts, "starts")?;
    let share = shard.range(starts);
    let runs: Vec<Result<OptimisedDesign>> = (share.start + 1..=share.end)
        .into_par_iter()
        .map(|k| {
            let x0 = start_design(&file_start, &spec.reference.design, seed, k);
            // Start 1 (the file's) is the single run, coarse levels and all; the random
            // starts begin on the full mesh, where their element-by-element variety is
            // (sampled through the coarse levels, 16 starts no longer found the bandwidth's
            // best waist, 106.02 Hz on the ≤ 1.3 M, µ = 0.05 link).
            let d = if k == 1 {
                optimise_sequenced(
                    problem,
                    spec.clone(),
                    &x0,
                    settings,
                    &mut |_| {},
                    &mut |_| {},
                )
            } else {
                optimise_spec(problem, spec.clone(), &x0, settings, &mut |_| {})
            };
            on_done();
            d
        })
        .collect();
    let runs: Vec<OptimisedDesign> = runs.into_iter().collect::<Result<_>>()?;
    let outcomes: Vec<StartOutcome> = runs
        .iter()
        .enumerate()
        .map(|(i, d)| StartOutcome {
            start: share.start + i + 1,
            status: d.result.status,
            objective: d.result.objective,
            iterations: d.result.effort.iterations,
        })
        .collect();
    let (best, distinct_optima) = best_and_distinct(&outcomes);
    let best_start = outcomes[best].start;
    let mut chosen = runs.into_iter().nth(best).expect("a run per start");
    chosen.multistart = Some(MultiStartSummary {
        starts,
        seed,
        shard: (!shard.is_whole()).then_some(shard),
        distinct_optima,
        best_start,
        outcomes,
        study: (!shard.is_whole()).then(|| {
            crate::study::shard::StudyIdentity::new(
                &problem.source_sha256,
                problem.link.n_elements(),
                shard.count,
            )
        }),
        files_sha256: None,
    });
    Ok(chosen)
}

/// The analyses of one case, as `summary.json` lists them under `cases`.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct CaseSummary {
    pub payload_ratio: f64,
    pub payload_mass_kg: f64,
    pub beam_frequencies_hz: Vec<f64>,
    pub system_frequencies_hz: Option<Vec<f64>>,
    pub tip_deflection_m: f64,
    /// With a `[simulation]` (see [`CaseReport`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub dynamic_tip_deflection_m: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_dynamic_tip_deflection_m: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub residual_vibration_m: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_residual_vibration_m: Option<f64>,
    /// With buckling loads in `[analysis]`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub buckling_load_factor: Option<f64>,
}

impl From<&CaseReport> for CaseSummary {
    fn from(r: &CaseReport) -> Self {
        CaseSummary {
            payload_ratio: r.payload_ratio,
            payload_mass_kg: r.payload_mass_kg,
            beam_frequencies_hz: r.beam_frequencies_hz.clone(),
            system_frequencies_hz: r.system_frequencies_hz.clone(),
            tip_deflection_m: r.tip_deflection_m,
            dynamic_tip_deflection_m: r.dynamic_tip_deflection_m,
            max_dynamic_tip_deflection_m: r.max_dynamic_tip_deflection_m,
            residual_vibration_m: r.residual_vibration_m,
            max_residual_vibration_m: r.max_residual_vibration_m,
            buckling_load_factor: r.buckling_load_factor,
        }
    }
}

/// The analysis keys of a report, as they appear in `summary.json`.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct AnalysisSummary {
    pub mass_kg: f64,
    pub beam_frequencies_hz: Vec<f64>,
    pub system_frequencies_hz: Option<Vec<f64>>,
    pub tip_deflection_m: f64,
    /// Every case of the formulation.
    pub cases: Vec<CaseSummary>,
}

/// The content of `summary.json`.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Summary {
    pub problem: String,
    pub title: String,
    pub status: crate::optim::Status,
    /// The objective's value at the optimum (its unit is that of the response; see
    /// `objective_name`).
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
    /// Largest constraint violation (mass relative to M; constraints relative to their
    /// bounds; bound-formulation rows relative to the reference value).
    pub max_violation: f64,
    /// Optimiser wall time (the coarse levels' included), start-up and file writing
    /// excluded.
    pub wall_time_s: f64,
    pub n_elements: usize,
    /// µ of the first case.
    pub payload_ratio: f64,
    /// The mass budget, kg (`null` where the mass is free).
    pub mass_budget_kg: Option<f64>,
    pub mass_kg: f64,
    /// Analyses of the first case.
    pub beam_frequencies_hz: Vec<f64>,
    pub system_frequencies_hz: Option<Vec<f64>>,
    pub tip_deflection_m: f64,
    /// Analyses of every case.
    pub cases: Vec<CaseSummary>,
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
    /// The element widths, where they are design variables.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub widths_m: Option<Vec<f64>>,
    /// The elements' wall-thickness ratios t/D, where they are design variables.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub wall_thickness_ratios: Option<Vec<f64>>,
    /// Multi-start runs only: how many starts, how many distinct optima, which start won,
    /// and every start's outcome.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub starts: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub distinct_optima: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub best_start: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub multistart: Option<crate::study::multistart::MultiStartSummary>,
    /// A `converged` run certified only at the acceptable level (the merit function flat
    /// at the precision of the function values): the conditions that miss the full
    /// tolerances, as "stationarity 8.0e-7 > 1e-8". Absent where the run is certified or
    /// did not converge (its status says so).
    #[serde(skip_serializing_if = "Vec::is_empty", default)]
    pub uncertified: Vec<String>,
    /// The coarse levels whose optimum started the run (coarsest first); `iterations`,
    /// `evaluations` and the KKT figures above are the run's on the problem's own mesh.
    #[serde(skip_serializing_if = "Vec::is_empty", default)]
    pub coarse_levels: Vec<crate::app::coarse_to_fine::CoarseLevel>,
}

impl OptimisedDesign {
    /// The objective's response as the optimum refers to it: with mode tracking, the mode
    /// found by shape.
    pub fn reported_response(&self) -> Response {
        match (self.spec.objective.response, self.goal_mode) {
            (Response::Frequency { configuration, .. }, Some(mode)) if self.spec.track_mode => {
                Response::Frequency {
                    configuration,
                    mode,
                }
            }
            (r, _) => r,
        }
    }

    /// The objective's value at the optimum and for the uniform link.
    pub fn objective_values(&self) -> (f64, f64) {
        let s = &self.spec;
        (
            objective_value(
                s,
                &self.reported_response(),
                &self.cases,
                &self.uniform_cases,
            ),
            objective_value(
                s,
                &s.objective.response,
                &self.uniform_cases,
                &self.uniform_cases,
            ),
        )
    }

    pub fn summary(&self, problem: &Problem) -> Summary {
        let (value, uniform_value) = self.objective_values();
        let r = &self.result;
        let cases: Vec<CaseSummary> = self.cases.iter().map(CaseSummary::from).collect();
        Summary {
            problem: problem.file.clone(),
            title: problem.title.clone(),
            status: r.status,
            objective: value,
            objective_name: objective_name(&self.spec, &self.reported_response()),
            uniform_objective: uniform_value,
            objective_ratio: value / uniform_value,
            iterations: r.effort.iterations,
            evaluations: r.effort.evaluations,
            gradient_evaluations: r.effort.gradient_evaluations,
            kkt_error: r.kkt.error(),
            stationarity: r.kkt.stationarity,
            complementarity: r.kkt.complementarity,
            max_violation: r.max_violation,
            wall_time_s: r.effort.wall_time_s
                + crate::app::coarse_to_fine::wall_time_s(&self.coarse_levels),
            n_elements: self.link.n_elements(),
            payload_ratio: self.payload_ratio,
            mass_budget_kg: (self.spec.mass_rule != MassRule::Free)
                .then(|| self.spec.mass_factor * self.spec.reference.mass_kg()),
            mass_kg: self.report.mass_kg,
            beam_frequencies_hz: self.report.beam_frequencies_hz.clone(),
            system_frequencies_hz: self.report.system_frequencies_hz.clone(),
            tip_deflection_m: self.report.tip_deflection_m,
            cases,
            uniform: AnalysisSummary {
                mass_kg: self.uniform.mass_kg,
                beam_frequencies_hz: self.uniform.beam_frequencies_hz.clone(),
                system_frequencies_hz: self.uniform.system_frequencies_hz.clone(),
                tip_deflection_m: self.uniform.tip_deflection_m,
                cases: self.uniform_cases.iter().map(CaseSummary::from).collect(),
            },
            mode_switches: self.mode_switches,
            goal_mode: self.goal_mode,
            start_projected_elements: self.start_projected_elements.clone(),
            design_m: self.design_m.clone(),
            widths_m: self
                .spec
                .widths
                .as_ref()
                .filter(|w| w.kind == crate::study::SecondSize::Width)
                .and(self.link.second_sizes.clone()),
            wall_thickness_ratios: self
                .spec
                .widths
                .as_ref()
                .filter(|w| w.kind == crate::study::SecondSize::WallRatio)
                .and(self.link.second_sizes.clone()),
            starts: self.multistart.as_ref().map(|m| m.starts),
            distinct_optima: self.multistart.as_ref().map(|m| m.distinct_optima),
            best_start: self.multistart.as_ref().map(|m| m.best_start),
            multistart: self.multistart.clone(),
            coarse_levels: self.coarse_levels.clone(),
            uncertified: if r.status == crate::optim::Status::Converged {
                r.kkt.uncertified(&problem.sqp_settings())
            } else {
                Vec::new()
            },
        }
    }
}
