//! The files of a simulation: `response.csv` and `response.svg` (time histories),
//! `frf.csv` and `frf.svg` (frequency responses) and `summary.json`.

use crate::app::simulate::{CaseRun, LinkRun};
use crate::dynamics::frf::{Excitation, Peak};
use crate::dynamics::ResponseSummary;
use crate::error::Result;
use crate::output::plot::{Panel, Series};
use crate::spec::Problem;
use serde::Serialize;
use std::fmt::Write as _;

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
    crate::output::plot::panels_svg(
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
    crate::output::plot::panels_svg(title, &panels)
}

/// Every file a simulation's result set may hold, in the order written.
pub const FILES: [&str; 5] = [
    "response.csv",
    "response.svg",
    "frf.csv",
    "frf.svg",
    "summary.json",
];

/// A simulation's result set: the time histories and their plot where the file has a
/// `[simulation]`, the frequency responses and theirs where it has a
/// `[frequency_response]`, and `summary.json`. `main` is the run reported (a design's, or
/// the file's link), `reference` the file's link beside a design.
pub fn files(
    problem: &Problem,
    design_name: Option<&str>,
    main: &LinkRun,
    reference: Option<&LinkRun>,
) -> Result<Vec<(&'static str, Vec<u8>)>> {
    let plotted: Vec<&LinkRun> = reference.into_iter().chain([main]).collect();
    let title = problem.display_title();
    let mut files = Vec::new();
    if problem.simulation.is_some() {
        let stride = crate::app::simulate::output_stride(problem);
        files.push((FILES[0], response_csv(main, stride)));
        files.push((FILES[1], response_svg(&title, &plotted)?));
    }
    if problem.frequency_response.is_some() {
        files.push((FILES[2], frf_csv(main)));
        files.push((FILES[3], frf_svg(&title, &plotted)?));
    }
    files.push((
        FILES[4],
        summary_json(problem, design_name, main, reference).into_bytes(),
    ));
    Ok(files)
}
