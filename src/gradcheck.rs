//! `linkopt check-gradients`: every analytic sensitivity of a problem's link against
//! central differences, at a perturbed design.

use crate::analysis::{solve_modes, solve_static, tip_force, ModalSettings};
use crate::error::{Error, Result};
use crate::fem::{Link, Model, Support, System};
use crate::sensitivity::{
    check_gradient, frequency_gradient, mass_gradient, relative_gap, tip_deflection_gradient,
};
use crate::spec::Problem;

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
    let mut s = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
    link.design
        .iter()
        .map(|&x| {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            let u = (s >> 11) as f64 / (1u64 << 53) as f64;
            x * (1.0 + spread * (2.0 * u - 1.0))
        })
        .collect()
}

/// Check mass, tip deflection and the problem's beam and system frequencies at `design`
/// with the first payload case.
pub fn check_problem(problem: &Problem, design: &[f64], step: f64) -> Result<Vec<QuantityCheck>> {
    let link = problem.link.with_design(design.to_vec())?;
    let payload = problem
        .payloads
        .first()
        .map(|c| c.payload)
        .unwrap_or_default();
    let settings = ModalSettings::default();
    let build = |support: Support, x: &[f64]| -> Result<System> {
        System::new(&Model::new(
            link.with_design(x.to_vec())?,
            support,
            payload,
        )?)
    };
    let mut out = Vec::new();
    let clamped = build(Support::Clamped, design)?;
    let c = check_gradient(
        |x| Ok(build(Support::Clamped, x)?.link().mass_kg()),
        design,
        &mass_gradient(&clamped),
        step,
    )?;
    out.push(QuantityCheck {
        quantity: "mass_kg".into(),
        relative_error: c.relative_error,
        note: None,
    });
    let force = problem.tip_force_n;
    let r = solve_static(&clamped, &tip_force(&clamped, force))?;
    let c = check_gradient(
        |x| {
            let s = build(Support::Clamped, x)?;
            Ok(solve_static(&s, &tip_force(&s, force))?.tip_deflection_m)
        },
        design,
        &tip_deflection_gradient(&clamped, &r, force),
        step,
    )?;
    out.push(QuantityCheck {
        quantity: "tip_deflection_m".into(),
        relative_error: c.relative_error,
        note: None,
    });
    let mut configurations = vec![("beam", Support::Clamped)];
    if let Some(hub) = problem.hub {
        configurations.push((
            "system",
            Support::Hub {
                hub,
                joint: problem.joint,
            },
        ));
    }
    let count = problem.modes;
    for (name, support) in configurations {
        let system = build(support, design)?;
        let modes = solve_modes(&system, count, &settings)?;
        for k in 0..count {
            let g = frequency_gradient(&system, &modes, k)?;
            let c =
                check_gradient(
                    |x| {
                        Ok(solve_modes(&build(support, x)?, count, &settings)?
                            .elastic_frequencies_hz()[k])
                    },
                    design,
                    &g,
                    step,
                )?;
            let gap = relative_gap(&modes, k);
            out.push(QuantityCheck {
                quantity: format!("{name}_frequency_{}_hz", k + 1),
                relative_error: c.relative_error,
                note: (gap < 1e-4).then(|| {
                    format!("relative eigenvalue gap {gap:.1e}: a simple-eigenvalue gradient is unreliable")
                }),
            });
        }
    }
    Ok(out)
}
