//! `linkopt check-gradients`: every analytic sensitivity of a problem's link against
//! central differences, at a perturbed design.

use crate::analysis::ModalSettings;
use crate::error::{Error, Result};
use crate::fem::Link;
use crate::sensitivity::{check_gradient, relative_gap};
use crate::spec::Problem;
use crate::study::{AnalysisCase, CaseAnalysis, Configuration, Needs, Response};

/// The check of one quantity.
#[derive(Clone, Debug)]
pub struct QuantityCheck {
    pub quantity: String,
    /// ‖g − g_fd‖ / ‖g‖.
    pub relative_error: f64,
    /// Note, e.g. that a mode is too close to its neighbour for a simple-eigenvalue
    /// gradient.
    pub note: Option<String>,
}

/// The largest relative error a check may show and pass.
pub const TOLERANCE: f64 = 1e-6;

/// The verdict over all checks: the worst relative error of the checks that count (those
/// without a note) and whether they all pass. Any NaN or infinite error fails, and is the
/// worst.
pub fn verdict(checks: &[QuantityCheck]) -> (f64, bool) {
    let mut worst: f64 = 0.0;
    for c in checks.iter().filter(|c| c.note.is_none()) {
        let e = c.relative_error;
        if !e.is_finite() {
            return (e, false);
        }
        worst = worst.max(e);
    }
    (worst, worst <= TOLERANCE)
}

/// Check the command-line options of a gradient check against the link: a positive,
/// finite step small enough to keep the differenced designs admissible (≤ 0.1), and a
/// spread in [0, 1) that keeps every perturbed design value admissible.
pub fn validate_options(link: &Link, step: f64, spread: f64) -> Result<()> {
    if !(step.is_finite() && step > 0.0 && step <= 0.1) {
        return Err(Error::argument(
            "--step",
            format!("must be a relative step in (0, 0.1], got {step}"),
        ));
    }
    if !(spread.is_finite() && (0.0..1.0).contains(&spread)) {
        return Err(Error::argument(
            "--spread",
            format!("must lie in [0, 1) so that every diameter stays positive, got {spread}"),
        ));
    }
    let min = link.section.min_design();
    let smallest = link.design.iter().cloned().fold(f64::INFINITY, f64::min);
    // The smallest value a perturbed, then differenced design can take.
    let reach = smallest * (1.0 - spread) * (1.0 - step);
    if reach <= min {
        return Err(Error::argument(
            "--spread",
            format!(
                "{spread} takes the smallest {} of {smallest} m down to {reach} m, below the \
                 {min} m a tube with this wall needs",
                link.section.design_name()
            ),
        ));
    }
    Ok(())
}

/// A design within ±`spread` of the problem's, from a fixed pseudo-random sequence.
pub fn perturbed_design(link: &Link, spread: f64, seed: u64) -> Vec<f64> {
    let mut rng = crate::rng::XorShift::new(seed);
    link.design
        .iter()
        .map(|&x| x * (1.0 + spread * (2.0 * rng.unit() - 1.0)))
        .collect()
}

/// Check every response of [`crate::study::response`] at `design` on the first payload
/// case: mass, tip deflection, compliance, the problem's beam and system frequencies, the
/// bandwidths between adjacent ones and the ratios f_k / f_1.
pub fn check_problem(problem: &Problem, design: &[f64], step: f64) -> Result<Vec<QuantityCheck>> {
    let link = problem.link.with_design(design.to_vec())?;
    let case = problem
        .payloads
        .first()
        .map(|c| AnalysisCase {
            payload_ratio: c.ratio,
            payload: c.payload,
        })
        .unwrap_or(AnalysisCase {
            payload_ratio: 0.0,
            payload: Default::default(),
        });
    let count = problem.modes;
    let needs = Needs {
        beam_modes: count,
        system_modes: if problem.hub.is_some() { count } else { 0 },
        statics: true,
    };
    let settings = ModalSettings::default();
    let analysed = |x: &[f64]| -> Result<CaseAnalysis> {
        let mut a =
            CaseAnalysis::new(&link, problem.hub, problem.joint, case, problem.tip_force_n)?;
        a.analyse(x, needs, &settings)?;
        Ok(a)
    };
    let mut responses = vec![
        Response::Mass,
        Response::TipDeflection,
        Response::Compliance,
    ];
    let mut configurations = vec![Configuration::Beam];
    if problem.hub.is_some() {
        configurations.push(Configuration::System);
    }
    for &configuration in &configurations {
        for mode in 1..=count {
            responses.push(Response::Frequency {
                configuration,
                mode,
            });
        }
        for lower_mode in 1..count {
            responses.push(Response::Bandwidth {
                configuration,
                lower_mode,
            });
        }
        for upper in 2..=count {
            responses.push(Response::FrequencyRatio {
                configuration,
                upper,
                lower: 1,
            });
        }
    }
    let at = analysed(design)?;
    let mut out = Vec::new();
    for r in responses {
        let g = r.gradient(&at)?;
        let c = check_gradient(|x| Ok(r.value(&analysed(x)?)), design, &g, step)?;
        // Simple-eigenvalue gradients need the modes involved to stand apart.
        let gap = r.configuration().map(|conf| {
            let (_, modes) = at.modal(conf);
            let involved: Vec<usize> = match r {
                Response::Frequency { mode, .. } => vec![mode],
                Response::Bandwidth { lower_mode, .. } => vec![lower_mode, lower_mode + 1],
                Response::FrequencyRatio { upper, lower, .. } => vec![upper, lower],
                _ => vec![],
            };
            involved
                .iter()
                .map(|&k| relative_gap(modes, k - 1))
                .fold(f64::INFINITY, f64::min)
        });
        // Frequencies keep the names this table has always used.
        let quantity = match r {
            Response::Frequency {
                configuration,
                mode,
            } => format!("{}_frequency_{mode}_hz", configuration.prefix()),
            r => r.name(),
        };
        out.push(QuantityCheck {
            quantity,
            relative_error: c.relative_error,
            note: gap.filter(|&g| g < 1e-4).map(|g| {
                format!(
                    "relative eigenvalue gap {g:.1e}: a simple-eigenvalue gradient is unreliable"
                )
            }),
        });
    }
    Ok(out)
}
