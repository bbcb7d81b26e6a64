//! `linkopt check-gradients`: every analytic sensitivity of a problem's link against
//! central differences, at a perturbed design.

use crate::analysis::ModalSettings;
use crate::error::{Error, Result};
use crate::fem::Link;
use crate::sensitivity::{check_gradient, check_gradient_extrapolated, relative_gap};
use crate::spec::{Problem, VariablesKind};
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
    /// The largest relative error this check may show and pass.
    pub tolerance: f64,
    /// Where the reference differences needed a larger step than the one asked for (the
    /// value's rounding at this design, magnified by the small step), that step.
    pub reference_step: Option<f64>,
}

/// The largest relative step the reference differences may fall back to.
const LARGEST_REFERENCE_STEP: f64 = 1e-2;

/// Central differences of `f` against `g` at `step` (extrapolated where `extrapolate`),
/// and, where that exceeds `tolerance`, again with Richardson-extrapolated differences at
/// 10 and 100 times the step (up to [`LARGEST_REFERENCE_STEP`]); the smallest error wins,
/// with the step that gave it when it was not `step`.
///
/// Why: the reference's own error is its truncation, which grows with the step, plus the
/// value's rounding divided by the step. At strongly graded designs (spread 0.9 gives 19×
/// size ratios, 10⁵× stiffness ratios) a static tip deflection carries rounding of about
/// 1e-12 of itself and a 20 000-step simulation about 1e-9, which a step of 1e-6 (1e-4)
/// turns into errors of 2e-6 (1e-5) although the analytic gradient is right: the error
/// fell as 1/step (1e-7: 2.7e-5, 1e-6: 2.4e-6, 1e-5: 1.8e-7, 1e-4: 1.7e-8 on
/// `sprung-link-min-tip-deflection --seed 2 --spread 0.9`). A wrong gradient fails at
/// every step: the smallest error over the steps is still at least its own error less
/// the reference's.
fn check_with_fallback(
    mut f: impl FnMut(&[f64]) -> Result<f64>,
    x: &[f64],
    g: &[f64],
    step: f64,
    extrapolate: bool,
    tolerance: f64,
) -> Result<(crate::sensitivity::GradientCheck, Option<f64>)> {
    let first = if extrapolate {
        check_gradient_extrapolated(&mut f, x, g, step)?
    } else {
        check_gradient(&mut f, x, g, step)?
    };
    let mut best = (first, None);
    for factor in [10.0, 100.0] {
        if best.0.relative_error <= tolerance {
            break;
        }
        let larger = step * factor;
        if larger > LARGEST_REFERENCE_STEP * (1.0 + 1e-12) {
            break;
        }
        let c = check_gradient_extrapolated(&mut f, x, g, larger)?;
        // NaN never wins, and never hides a NaN first check.
        if c.relative_error < best.0.relative_error {
            best = (c, Some(larger));
        }
    }
    Ok(best)
}

/// The largest relative error a check may show and pass.
pub const TOLERANCE: f64 = 1e-6;

/// The same for the responses of a simulation: central differences through thousands of
/// time steps carry rounding of about 1e-11 of the value, which at a workable step leaves
/// an error floor of a few 1e-6 (measured on `thesis-3.6-sine-torque`, 20 000 steps;
/// tests/dynamics.rs checks shorter runs against extrapolated differences to 1e-6).
pub const DYNAMIC_TOLERANCE: f64 = 1e-5;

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
    let passed = checks
        .iter()
        .filter(|c| c.note.is_none())
        .all(|c| c.relative_error <= c.tolerance);
    (worst, passed)
}

/// Check the command-line options of a gradient check against the link: a positive,
/// finite step small enough to keep the differenced designs admissible (≤ 0.1), and a
/// spread in [0, 1) that keeps every perturbed design value admissible.
pub fn validate_options(link: &Link, step: f64, spread: f64) -> Result<()> {
    validate_step_and_spread(step, spread)?;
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

/// The options every check shares: a finite relative step in (0, 0.1] and a spread in
/// [0, 1).
pub fn validate_step_and_spread(step: f64, spread: f64) -> Result<()> {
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
    Ok(())
}

/// The factors 1 + spread·(2u − 1), u uniform on [0, 1) from a fixed pseudo-random
/// sequence, that perturb a design value by value.
fn perturbation_factors(spread: f64, seed: u64) -> impl FnMut() -> f64 {
    let mut rng = crate::linalg::XorShift::new(seed);
    move || 1.0 + spread * (2.0 * rng.unit() - 1.0)
}

/// A design within ±`spread` of the problem's, from a fixed pseudo-random sequence.
pub fn perturbed_design(link: &Link, spread: f64, seed: u64) -> Vec<f64> {
    let mut factor = perturbation_factors(spread, seed);
    link.design.iter().map(|&x| x * factor()).collect()
}

/// Check every response of [`crate::study::response`] at `design` on the first payload
/// case: mass, tip deflection, compliance, the problem's beam and system frequencies, the
/// bandwidths between adjacent ones and the ratios f_k / f_1, and with a `[simulation]` the
/// dynamic responses.
pub fn check_problem(problem: &Problem, design: &[f64], step: f64) -> Result<Vec<QuantityCheck>> {
    let checker = Checker::new(problem, design)?;
    let responses = responses_of(problem, checker.simulation.is_some());
    let at = checker.analysed_for(design, checker.needs)?;
    let static_responses: Vec<Response> = responses
        .iter()
        .filter(|r| !r.is_dynamic())
        .copied()
        .collect();
    let mut out = Vec::new();
    for r in responses {
        out.push(checker.first_order(&at, r, design, step)?);
    }
    out.extend(checker.second_order(&at, &static_responses, design, step)?);
    if let Some(widths) = &checker.widths {
        out.extend(checker.against_widths(&static_responses, design, widths, step)?);
    }
    Ok(out)
}

/// With widths as design variables: widths varied from element to element around the
/// section's (deterministically), so that no symmetry hides an error.
fn varied_widths(problem: &Problem) -> Option<Vec<f64>> {
    let n = problem.link.n_elements();
    let varied = |base: f64| {
        (0..n)
            .map(|e| base * (1.0 + 0.1 * ((e * 7 % 5) as f64 - 2.0)))
            .collect()
    };
    match (
        problem.optimise.as_ref().and_then(|o| o.variables),
        problem.link.section,
    ) {
        (Some(VariablesKind::HeightAndWidth), crate::fem::Section::Rectangular { width_m }) => {
            Some(varied(width_m))
        }
        (
            Some(VariablesKind::DiameterAndWallRatio),
            crate::fem::Section::HollowCircular(crate::fem::Wall::ThicknessRatio(r)),
        ) => Some(varied(r)),
        _ => None,
    }
}

/// The responses a problem's link has: the mass; unless a held tip carries the tip force
/// itself, the static ones (with the exact stresses of the root and tip elements); the
/// buckling load factor and the dynamic responses where the file asks for them; and every
/// configuration's frequencies, bandwidths and ratios to the first.
fn responses_of(problem: &Problem, dynamic: bool) -> Vec<Response> {
    let n = problem.link.n_elements();
    let count = problem.modes;
    let mut responses = vec![Response::Mass];
    if !problem.supports.tip.is_held() {
        responses.extend([Response::TipDeflection, Response::Compliance]);
        responses.push(Response::BendingStress);
        responses.push(Response::ElementStress { element: 0 });
        if n > 1 {
            responses.push(Response::ElementStress { element: n - 1 });
        }
    }
    if problem.buckling_loads.is_some() {
        responses.push(Response::BucklingLoadFactor);
    }
    if dynamic {
        responses.push(Response::DynamicTipDeflection);
        responses.push(Response::ResidualVibration);
    }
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
    responses
}

/// The analyses a check differences: the problem's link at the design (with varied widths
/// where they are variables), on the first payload case.
struct Checker<'a> {
    problem: &'a Problem,
    link: Link,
    widths: Option<Vec<f64>>,
    case: AnalysisCase,
    needs: Needs,
    /// The simulation of the first case and the p-norm exponent, where the problem has
    /// one and a hub to drive (its dynamic responses are checked then).
    simulation: Option<(crate::dynamics::Simulation, f64)>,
    settings: ModalSettings,
}

impl<'a> Checker<'a> {
    fn new(problem: &'a Problem, design: &[f64]) -> Result<Checker<'a>> {
        let widths = varied_widths(problem);
        let link = problem
            .link
            .with_design(design.to_vec())?
            .with_widths(widths.clone())?;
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
        let dynamic = problem.simulation.is_some() && problem.hub.is_some();
        let needs = Needs {
            beam_modes: count,
            system_modes: if problem.hub.is_some() { count } else { 0 },
            statics: !problem.supports.tip.is_held(),
            dynamics: dynamic,
            buckling: problem.buckling_loads.is_some(),
        };
        let simulation = match &problem.simulation {
            Some(s) if dynamic => Some((
                problem.simulation_for(0, &problem.link)?,
                s.aggregation_exponent,
            )),
            _ => None,
        };
        Ok(Checker {
            problem,
            link,
            widths,
            case,
            needs,
            simulation,
            settings: ModalSettings::default(),
        })
    }

    /// `link` analysed at `x` for `needs`.
    fn analysed_on(&self, link: &Link, x: &[f64], needs: Needs) -> Result<CaseAnalysis> {
        let problem = self.problem;
        let mut a = CaseAnalysis::new(
            link,
            problem.supports,
            problem.hub,
            problem.joint,
            self.case,
            problem.tip_force_n,
        )?
        .with_stress_parameters(
            problem.stress_ks_parameter,
            crate::analysis::stress::stress_scale(
                &problem.link,
                problem.tip_force_n,
                problem.static_gravity_m_s2,
            ),
        );
        a = a.with_static_gravity(problem.static_gravity_m_s2);
        if let Some((sim, exponent)) = &self.simulation {
            a = a.with_simulation(sim.clone(), *exponent);
        }
        if let Some((tip, g)) = problem.buckling_loads {
            a = a.with_buckling_loads(tip, g);
        }
        a.analyse(x, needs, &self.settings)?;
        Ok(a)
    }

    fn analysed_for(&self, x: &[f64], needs: Needs) -> Result<CaseAnalysis> {
        self.analysed_on(&self.link, x, needs)
    }

    /// Differences of the static and modal responses need no simulation.
    fn static_needs(&self) -> Needs {
        Needs {
            dynamics: false,
            ..self.needs
        }
    }

    fn analysed(&self, x: &[f64]) -> Result<CaseAnalysis> {
        self.analysed_for(x, self.static_needs())
    }

    /// A dynamic response's value alone (not the derivatives of every step).
    fn dynamic_value(&self, x: &[f64], residual: bool) -> Result<f64> {
        let (sim, exponent) = self.simulation.as_ref().expect("a simulation");
        let hub = self.problem.hub.expect("a hub");
        let model = crate::fem::Model::new(
            self.link.with_design(x.to_vec())?,
            crate::fem::Support::Hub {
                hub,
                joint: self.problem.joint,
            },
            self.case.payload,
        )?;
        let d = crate::dynamics::gradient::dynamic_responses(
            &crate::fem::System::new(&model)?,
            sim,
            *exponent,
            false,
        )?;
        Ok(if residual {
            d.residual.value
        } else {
            d.tip_deflection.value
        })
    }

    /// The gradient of `r` at `at` against central differences.
    fn first_order(
        &self,
        at: &CaseAnalysis,
        r: Response,
        design: &[f64],
        step: f64,
    ) -> Result<QuantityCheck> {
        let g = r.gradient(at)?;
        // A simulation's rounding over thousands of steps is far above that of one
        // analysis: its differences need a larger step, extrapolated (measured: central
        // differences of the dynamic responses settle at a step of 1e-4, to about 1e-7).
        let (step, tolerance) = if r.is_dynamic() {
            (step.max(1e-4), DYNAMIC_TOLERANCE)
        } else {
            (step, TOLERANCE)
        };
        let (c, reference_step) = match r {
            Response::DynamicTipDeflection | Response::ResidualVibration => {
                let residual = r == Response::ResidualVibration;
                check_with_fallback(
                    |x| self.dynamic_value(x, residual),
                    design,
                    &g,
                    step,
                    true,
                    tolerance,
                )?
            }
            r => check_with_fallback(
                |x| Ok(r.value(&self.analysed(x)?)),
                design,
                &g,
                step,
                false,
                tolerance,
            )?,
        };
        Ok(QuantityCheck {
            quantity: quantity_of(r),
            relative_error: c.relative_error,
            tolerance,
            note: gap_note(at, r),
            reference_step,
        })
    }

    /// Second-order sensitivities (the SQP's exact curvature) against central differences
    /// of the analytic gradients, ‖H − H_fd‖_F / ‖H‖_F, where the response has one (a held
    /// tip has none). The differences of gradients need a larger step than those of
    /// values; each differenced design is analysed once for all of them.
    fn second_order(
        &self,
        at: &CaseAnalysis,
        responses: &[Response],
        design: &[f64],
        step: f64,
    ) -> Result<Vec<QuantityCheck>> {
        let hessians: Vec<(Response, nalgebra::DMatrix<f64>)> = responses
            .iter()
            .filter_map(|&r| r.hessian(at).transpose().map(|h| h.map(|h| (r, h))))
            .collect::<Result<_>>()?;
        let n = design.len();
        let mut error2 = vec![0.0; hessians.len()];
        let hessian_step = step.max(1e-5);
        for j in 0..n {
            if hessians.is_empty() {
                break;
            }
            let dx = hessian_step * design[j];
            let (mut plus, mut minus) = (design.to_vec(), design.to_vec());
            plus[j] += dx;
            minus[j] -= dx;
            let (at_plus, at_minus) = (self.analysed(&plus)?, self.analysed(&minus)?);
            for ((r, h), e2) in hessians.iter().zip(&mut error2) {
                let (gp, gm) = (r.gradient(&at_plus)?, r.gradient(&at_minus)?);
                for i in 0..n {
                    *e2 += (h[(i, j)] - (gp[i] - gm[i]) / (2.0 * dx)).powi(2);
                }
            }
        }
        Ok(hessians
            .iter()
            .zip(&error2)
            .map(|((r, h), e2)| QuantityCheck {
                quantity: format!("{} (hessian)", quantity_of(*r)),
                relative_error: (e2 / h.norm_squared()).sqrt(),
                tolerance: TOLERANCE,
                note: gap_note(at, *r),
                reference_step: None,
            })
            .collect())
    }

    /// The same responses' gradients against the widths `w0`.
    fn against_widths(
        &self,
        responses: &[Response],
        design: &[f64],
        w0: &[f64],
        step: f64,
    ) -> Result<Vec<QuantityCheck>> {
        let static_needs = self.static_needs();
        let mut at = self.analysed_for(design, static_needs)?;
        at.set_derivative_variable(crate::fem::DesignVariable::Second);
        let mut out = Vec::new();
        for r in responses {
            let g = r.gradient(&at)?;
            let (c, reference_step) = check_with_fallback(
                |w| {
                    let l = self.link.with_widths(Some(w.to_vec()))?;
                    Ok(r.value(&self.analysed_on(&l, design, static_needs)?))
                },
                w0,
                &g,
                step,
                false,
                TOLERANCE,
            )?;
            out.push(QuantityCheck {
                quantity: format!("{} (second sizes)", r.name()),
                relative_error: c.relative_error,
                tolerance: TOLERANCE,
                note: None,
                reference_step,
            });
        }
        Ok(out)
    }
}

/// Frequencies keep the names this table has always used.
fn quantity_of(r: Response) -> String {
    match r {
        Response::Frequency {
            configuration,
            mode,
        } => format!("{}_frequency_{mode}_hz", configuration.prefix()),
        r => r.name(),
    }
}

/// Simple-eigenvalue sensitivities need the modes involved to stand apart: the note that
/// takes a check out of the verdict where they do not.
fn gap_note(at: &CaseAnalysis, r: Response) -> Option<String> {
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
    gap.filter(|&g| g < 1e-4).map(|g| {
        format!("relative eigenvalue gap {g:.1e}: a simple-eigenvalue gradient is unreliable")
    })
}

/// The gradients of a design program (objective and every constraint row) against central
/// differences of its values at `x`, with the fallback to larger extrapolated steps of
/// [`check_with_fallback`] for a row its step does not resolve. This checks the arm
/// programs, whose responses (worst frequencies over configurations, deflection and
/// stress limits) enter only through the program.
pub fn check_program(
    nlp: &mut dyn crate::optim::NlpProblem,
    x: &[f64],
    step: f64,
) -> Result<Vec<QuantityCheck>> {
    let gradients = nlp.gradients(x)?;
    let rows = 1 + gradients.jacobian.len();
    let mut out = Vec::with_capacity(rows);
    for row in 0..rows {
        let (g, name) = if row == 0 {
            (gradients.objective.clone(), "objective".to_string())
        } else {
            (
                gradients.jacobian[row - 1].clone(),
                format!("constraint {row}"),
            )
        };
        let (c, reference_step) = check_with_fallback(
            |v| {
                let values = nlp.values(v)?;
                Ok(if row == 0 {
                    values.objective
                } else {
                    values.constraints[row - 1]
                })
            },
            x,
            &g,
            step,
            false,
            TOLERANCE,
        )?;
        // A row that does not depend on the variables (a bound on β alone, say) has
        // nothing to check.
        if g.iter().all(|v| *v == 0.0) && c.finite_difference.iter().all(|v| v.abs() < 1e-12) {
            continue;
        }
        out.push(QuantityCheck {
            quantity: name,
            relative_error: c.relative_error,
            tolerance: TOLERANCE,
            note: None,
            reference_step,
        });
    }
    out.extend(lagrangian_hessian_check(nlp, x, step)?);
    Ok(out)
}

/// The program's Lagrangian Hessian, where it has one, against central differences of
/// the Lagrangian's analytic gradient, ‖H − H_fd‖_F / ‖H‖_F, with the objective weight
/// and every multiplier 1 (every nonlinear row takes part), step at least 1e-4 relative.
fn lagrangian_hessian_check(
    nlp: &mut dyn crate::optim::NlpProblem,
    x: &[f64],
    step: f64,
) -> Result<Option<QuantityCheck>> {
    let multipliers = vec![1.0; nlp.constraint_kinds().len()];
    let Some(h) = nlp.lagrangian_hessian(x, 1.0, &multipliers)? else {
        return Ok(None);
    };
    let mut lagrangian_gradient = |v: &[f64]| -> Result<Vec<f64>> {
        nlp.values(v)?;
        let g = nlp.gradients(v)?;
        let mut out = g.objective;
        for row in &g.jacobian {
            out.iter_mut().zip(row).for_each(|(o, r)| *o += r);
        }
        Ok(out)
    };
    // Differences of gradients need a larger step than those of values. On the two-link
    // arm (100 ratios): 2.3e-6 at 1e-5 and 7.7e-7 at 3e-5 (rounding, as 1/step), 2.4e-7
    // at 1e-4, 4.0e-6 at 1e-3 (truncation, as step²).
    let hessian_step = step.max(1e-4);
    let mut error2 = 0.0;
    for j in 0..x.len() {
        let dx = hessian_step * x[j].abs().max(1e-3);
        let (mut plus, mut minus) = (x.to_vec(), x.to_vec());
        plus[j] += dx;
        minus[j] -= dx;
        let (gp, gm) = (lagrangian_gradient(&plus)?, lagrangian_gradient(&minus)?);
        for i in 0..x.len() {
            error2 += (h[(i, j)] - (gp[i] - gm[i]) / (2.0 * dx)).powi(2);
        }
    }
    Ok(Some(QuantityCheck {
        quantity: "lagrangian (hessian)".into(),
        relative_error: (error2 / h.norm_squared()).sqrt(),
        tolerance: TOLERANCE,
        note: None,
        reference_step: None,
    }))
}

/// Check an arm file's design program (`[arm.optimise]` or `[spatial_arm.optimise]` of
/// `reference`) at a perturbed point: each section ratio of its start multiplied as
/// [`perturbed_design`] multiplies a link's sizes and kept within its bounds, the
/// auxiliary variables (the bound β) as they are.
pub fn check_arm_program<A: crate::arm::design::DesignableArm>(
    reference: &A,
    o: &crate::spec::ArmOptimise,
    file: &str,
    spread: f64,
    seed: u64,
    step: f64,
) -> Result<Vec<QuantityCheck>> {
    use crate::optim::NlpProblem;
    validate_step_and_spread(step, spread)?;
    let mut nlp = crate::app::arm::arm_program(reference, o, file)?;
    let start = nlp.start_point()?;
    let n_design = nlp.n_design();
    let (lower, upper) = nlp.bounds();
    let mut factor = perturbation_factors(spread, seed);
    let x: Vec<f64> = start
        .iter()
        .enumerate()
        .map(|(i, &v)| {
            if i < n_design {
                (v * factor()).clamp(lower[i], upper[i])
            } else {
                v
            }
        })
        .collect();
    check_program(&mut nlp, &x, step)
}
