//! `linkopt simulate`: the file's `[simulation]` and `[frequency_response]` for every
//! payload case of a link, and the files it writes: `response.csv`, `response.svg`,
//! `frf.csv`, `frf.svg` (each pair when its section is there) and `summary.json`.

use crate::dynamics::frf::{
    frequency_response, hub_motion_response, Excitation, FrequencyResponse,
};
use crate::dynamics::{simulate, summary, History, ResponseSummary};
use crate::error::Result;
use crate::fem::{Link, Model, Support, System};
use crate::spec::Problem;

/// One payload case simulated.
#[derive(Clone, Debug)]
pub struct CaseRun {
    pub payload_ratio: f64,
    /// The time history and its summary, with a `[simulation]`.
    pub history: Option<History>,
    pub summary: Option<ResponseSummary>,
    /// The harmonic response, with a `[frequency_response]`.
    pub frf: Option<FrequencyResponse>,
}

/// Every payload case of one link.
#[derive(Clone, Debug)]
pub struct LinkRun {
    /// "uniform" for the file's link, the profile's file name for a design.
    pub label: String,
    pub link_mass_kg: f64,
    pub cases: Vec<CaseRun>,
}

/// Bytes a simulation keeps per time step and payload case (its histories): measured 97 B
/// (peak resident memory of 200 000 and 800 000 steps, two cases, 76 and 192 MB), with a
/// quarter again as margin.
const BYTES_PER_STEP_AND_CASE: f64 = 120.0;

/// Refuse, before anything runs, a simulation of `runs` links (the file's, and a design
/// beside it) whose histories would not fit in the memory the machine has: 20 million
/// steps of two cases need about 4 GB.
pub fn check_memory(problem: &Problem, runs: usize) -> Result<()> {
    let Some(settings) = &problem.simulation else {
        return Ok(());
    };
    let sim = &settings.simulation;
    let steps = (sim.duration_s / sim.time_step_s).ceil();
    let cases = problem.payloads.len() as f64;
    let need = steps * cases * runs as f64 * BYTES_PER_STEP_AND_CASE;
    match crate::fem::memory::available_bytes() {
        Some(have) if need > have => Err(crate::Error::TooLarge {
            file: Some(problem.file.clone()),
            field: "simulation.time_step_s".into(),
            reason: format!(
                "{steps:.0} steps × {cases} payload cases × {runs} run(s) would need about {} \
                 of memory for their histories, more than the {} this machine has available: \
                 take a longer step or a shorter duration_s",
                crate::fem::memory::human(need),
                crate::fem::memory::human(have)
            ),
        }),
        _ => Ok(()),
    }
}

/// Simulate `link` (the file's or a design on the same mesh) in every payload case of
/// `problem`. `progress(done, total)` counts time steps over all cases.
pub fn run_link(
    problem: &Problem,
    link: &Link,
    label: &str,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<LinkRun> {
    let hub = problem.hub.ok_or_else(|| {
        crate::Error::invalid(
            "hub",
            "a simulation drives the hub with a torque: add a [hub] section",
        )
    })?;
    let mut cases = Vec::with_capacity(problem.payloads.len());
    let mut done = 0;
    let mut total = 0;
    if problem.simulation.is_some() {
        for k in 0..problem.payloads.len() {
            total += problem.simulation_for(k, link)?.steps();
        }
    }
    for (k, case) in problem.payloads.iter().enumerate() {
        let model = Model::new(
            link.clone(),
            Support::Hub {
                hub,
                joint: problem.joint,
            },
            case.payload,
        )?;
        let system = System::new(&model)?;
        let (history, summary) = match &problem.simulation {
            Some(_) => {
                let sim = problem.simulation_for(k, link)?;
                let h = simulate(&system, &sim, &mut |step, _| progress(done + step, total))?;
                done += sim.steps();
                let s = summary::summarise(&h, &sim);
                (Some(h), Some(s))
            }
            None => (None, None),
        };
        let frf = match &problem.frequency_response {
            None => None,
            Some(f) => Some(match f.excitation {
                Excitation::HubTorque => frequency_response(&system, f.damping, &f.frequencies_hz)?,
                Excitation::HubMotion => {
                    let clamped =
                        System::new(&Model::new(link.clone(), Support::Clamped, case.payload)?)?;
                    hub_motion_response(&system, &clamped, f.damping, &f.frequencies_hz)?
                }
            }),
        };
        cases.push(CaseRun {
            payload_ratio: case.ratio,
            history,
            summary,
            frf,
        });
    }
    Ok(LinkRun {
        label: label.to_string(),
        link_mass_kg: link.mass_kg(),
        cases,
    })
}

/// Steps between rows of `response.csv`.
pub fn output_stride(problem: &Problem) -> usize {
    problem.simulation.as_ref().map_or(1, |s| {
        ((s.output_interval_s / s.simulation.time_step_s).round() as usize).max(1)
    })
}
