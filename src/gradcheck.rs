//! `linkopt check-gradients`: every analytic sensitivity of a problem's link against
//! central differences, at a perturbed design.

use crate::analysis::{solve_modes, solve_static, tip_force, ModalSettings};
use crate::error::Result;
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
