//! `linkopt simulate`: the file's `[simulation]` and `[frequency_response]` for every
//! payload case of a link, and the files it writes: `response.csv`, `response.svg`,
//! `frf.csv`, `frf.svg` (each pair when its section is there) and `summary.json`.

use crate::dynamics::frf::{
    frequency_response, hub_motion_response, Excitation, FrequencyResponse, Peak,
};
use crate::dynamics::{simulate, summary, History, ResponseSummary};
use crate::error::Result;
use crate::fem::{Link, Model, Support, System};
use crate::plot::{Panel, Series};
use crate::spec::Problem;
use serde::Serialize;
use std::fmt::Write as _;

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

/// `response.csv`: every `stride`-th step (and the last) of every case, with a
/// `payload_ratio` column first when there are several cases.
pub fn response_csv(run: &LinkRun, stride: usize) -> Vec<u8> {
    let several = run.cases.len() > 1;
    let mut s = String::new();
    if several {
        s.push_str("payload_ratio,");
    }
    s.push_str("time_s,hub_angle_deg,hub_rate_deg_s,tip_deflection_m,torque_nm\n");
    for case in &run.cases {
        let Some(h) = &case.history else { continue };
        let last = h.time_s.len() - 1;
        for k in (0..=last).filter(|k| k % stride == 0 || *k == last) {
            if several {
                let _ = write!(s, "{},", case.payload_ratio);
            }
            let _ = writeln!(
                s,
                "{},{:e},{:e},{:e},{:e}",
                h.time_s[k],
                h.hub_angle_rad[k].to_degrees(),
                h.hub_rate_rad_s[k].to_degrees(),
                h.tip_deflection_m[k],
                h.torque_nm[k]
            );
        }
    }
    s.into_bytes()
}

#[derive(Serialize)]
struct CaseSummary<'a> {
    payload_ratio: f64,
    #[serde(flatten)]
    summary: Option<&'a ResponseSummary>,
    #[serde(skip_serializing_if = "Option::is_none")]
    resonance_peaks: Option<&'a [Peak]>,
}

#[derive(Serialize)]
struct LinkSummary<'a> {
    link_mass_kg: f64,
    #[serde(flatten)]
    first: CaseSummary<'a>,
    cases: Vec<CaseSummary<'a>>,
}

fn case_summary(c: &CaseRun) -> CaseSummary<'_> {
    CaseSummary {
        payload_ratio: c.payload_ratio,
        summary: c.summary.as_ref(),
        resonance_peaks: c.frf.as_ref().map(|f| f.peaks.as_slice()),
    }
}

fn link_summary(run: &LinkRun) -> LinkSummary<'_> {
    LinkSummary {
        link_mass_kg: run.link_mass_kg,
        first: case_summary(&run.cases[0]),
        cases: run.cases.iter().map(case_summary).collect(),
    }
}

#[derive(Serialize)]
struct SummaryFile<'a> {
    problem: &'a str,
    title: String,
    /// The profile simulated instead of the file's link, if any.
    design: Option<&'a str>,
    n_elements: usize,
    #[serde(flatten)]
    run: LinkSummary<'a>,
    /// The file's own link under the same torque, when a design was simulated.
    uniform: Option<LinkSummary<'a>>,
}

/// `summary.json`: the first case's figures at the top level, every case under `cases`,
/// and the file's link under `uniform` when `run` is a design.
pub fn summary_json(
    problem: &Problem,
    design: Option<&str>,
    run: &LinkRun,
    uniform: Option<&LinkRun>,
) -> String {
    crate::io::to_json(&SummaryFile {
        problem: &problem.file,
        title: problem.display_title(),
        design,
        n_elements: problem.link.n_elements(),
        run: link_summary(run),
        uniform: uniform.map(link_summary),
    })
}

/// `response.svg`: hub angle and tip deflection against time, every link and case
/// overlaid (the thesis' Fig. 3.34, 3.35).
pub fn response_svg(title: &str, runs: &[&LinkRun]) -> Result<Vec<u8>> {
    let several = runs.iter().any(|r| r.cases.len() > 1);
    let mut angle = Vec::new();
    let mut tip = Vec::new();
    for run in runs {
        for case in &run.cases {
            let label = if several {
                format!("{}, µ = {}", run.label, case.payload_ratio)
            } else {
                run.label.clone()
            };
            let Some(h) = &case.history else { continue };
            // About 2000 points a curve are plenty for the eye.
            let stride = (h.time_s.len() / 2000).max(1);
            let pick = |values: &[f64], scale: f64| -> Vec<(f64, f64)> {
                (0..h.time_s.len())
                    .step_by(stride)
                    .map(|k| (h.time_s[k], values[k] * scale))
                    .collect()
            };
            angle.push(Series {
                label: label.clone(),
                points: pick(&h.hub_angle_rad, 180.0 / std::f64::consts::PI),
            });
            tip.push(Series {
                label,
                points: pick(&h.tip_deflection_m, 1e3),
            });
        }
    }
    crate::plot::panels_svg(
        title,
        &[
            Panel {
                x_desc: "time (s)".into(),
                y_desc: "hub angle (°)".into(),
                series: angle,
            },
            Panel {
                x_desc: "time (s)".into(),
                y_desc: "tip deflection in the hub frame (mm)".into(),
                series: tip,
            },
        ],
    )
}

/// `frf.csv`: one row per frequency of every case, `payload_ratio` first when there are
/// several cases.
pub fn frf_csv(run: &LinkRun) -> Vec<u8> {
    let several = run.cases.len() > 1;
    let mut s = String::new();
    if several {
        s.push_str("payload_ratio,");
    }
    let motion = run.cases.iter().any(|c| {
        c.frf
            .as_ref()
            .is_some_and(|f| f.excitation == Excitation::HubMotion)
    });
    s.push_str(if motion {
        "frequency_hz,tip_amplitude_m_per_rad,tip_phase_deg\n"
    } else {
        "frequency_hz,tip_amplitude_m_per_nm,tip_phase_deg,hub_amplitude_rad_per_nm\n"
    });
    for case in &run.cases {
        let Some(f) = &case.frf else { continue };
        for k in 0..f.frequency_hz.len() {
            if several {
                let _ = write!(s, "{},", case.payload_ratio);
            }
            let _ = write!(
                s,
                "{},{:e},{:e}",
                f.frequency_hz[k], f.tip_amplitude[k], f.tip_phase_deg[k]
            );
            match f.hub_amplitude.get(k) {
                Some(h) => {
                    let _ = writeln!(s, ",{h:e}");
                }
                None => s.push('\n'),
            }
        }
    }
    s.into_bytes()
}

/// `frf.svg`: log₁₀ of the tip and hub amplitudes per unit torque against frequency.
pub fn frf_svg(title: &str, runs: &[&LinkRun]) -> Result<Vec<u8>> {
    let several = runs.iter().any(|r| r.cases.len() > 1);
    let (mut tip, mut hub) = (Vec::new(), Vec::new());
    for run in runs {
        for case in &run.cases {
            let Some(f) = &case.frf else { continue };
            let label = if several {
                format!("{}, µ = {}", run.label, case.payload_ratio)
            } else {
                run.label.clone()
            };
            let curve = |v: &[f64]| -> Vec<(f64, f64)> {
                f.frequency_hz
                    .iter()
                    .zip(v)
                    .map(|(x, y)| (*x, y.log10()))
                    .collect()
            };
            tip.push(Series {
                label: label.clone(),
                points: curve(&f.tip_amplitude),
            });
            if !f.hub_amplitude.is_empty() {
                hub.push(Series {
                    label,
                    points: curve(&f.hub_amplitude),
                });
            }
        }
    }
    let mut panels = vec![Panel {
        x_desc: "frequency (Hz)".into(),
        y_desc: if hub.is_empty() {
            "log₁₀ tip deflection per hub angle (m/rad)".into()
        } else {
            "log₁₀ tip deflection per torque (m/N·m)".into()
        },
        series: tip,
    }];
    if !hub.is_empty() {
        panels.push(Panel {
            x_desc: "frequency (Hz)".into(),
            y_desc: "log₁₀ hub angle per torque (rad/N·m)".into(),
            series: hub,
        });
    }
    crate::plot::panels_svg(title, &panels)
}
