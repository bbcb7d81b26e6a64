//! The step along the QP direction: the full step, its second-order correction, or
//! argmin's backtracking line search with the Armijo condition on the ℓ1 merit function.

use super::point::Point;
use super::SqpSettings;
use crate::error::{Error, Result};
use crate::optim::correction::second_order_correction;
use crate::optim::merit::{violation, Merit, Scaling};
use crate::optim::settings::Backtracking;
use crate::optim::{ConstraintKind, Effort, NlpProblem, Values};
use argmin::core::{CostFunction, Executor, State, TerminationReason, TerminationStatus};
use argmin::solver::linesearch::condition::ArmijoCondition;
use argmin::solver::linesearch::BacktrackingLineSearch;
use std::cell::{Cell, RefCell};

/// A point the search evaluated, with its values.
pub(super) type Trial = (Vec<f64>, Values);

/// What the search needs of the iteration.
pub(super) struct Search<'a> {
    pub point: &'a Point,
    /// The QP step.
    pub d: &'a [f64],
    /// The merit function's slope along d (negative).
    pub slope: f64,
    /// The merit function at the point.
    pub phi0: f64,
    /// The penalty parameter.
    pub mu: f64,
    /// The QP's multipliers in the constraint order (for the correction's active set).
    pub lambda: &'a [f64],
    pub kinds: &'a [ConstraintKind],
    pub scaling: &'a Scaling,
    pub lower: &'a [f64],
    pub upper: &'a [f64],
    pub settings: &'a SqpSettings,
}

/// Search along the step: `None` where the line search itself failed, else whether a
/// point was accepted and the last point evaluated (the accepted one when accepted).
/// Evaluations and their time are added to `effort`.
pub(super) fn search(
    problem: &mut dyn NlpProblem,
    input: &Search,
    effort: &mut Effort,
) -> Result<Option<(bool, Option<Trial>)>> {
    let Search {
        point,
        d,
        slope,
        phi0,
        mu,
        lambda,
        kinds,
        scaling,
        lower,
        upper,
        settings: s,
    } = *input;
    let d_norm2: f64 = d.iter().map(|v| v * v).sum();
    let merit = Merit {
        problem: RefCell::new(problem),
        kinds,
        scaling,
        lower,
        upper,
        mu,
        evaluations: Cell::new(0),
        eval_time: Cell::new(0.0),
        last: RefCell::new(None),
    };
    // The full step first; where the merit function rejects it, the step with its
    // second-order correction (see `correction`), before any backtracking.
    let full: Vec<f64> = point.x.iter().zip(d).map(|(x, di)| x + di).collect();
    // Where the predicted decrease is below the merit function's rounding, its values
    // cannot tell a better point from a worse one: the step counts as sufficient unless
    // it raises the merit beyond that rounding (backtracking there only shortens steps
    // that the KKT test still needs).
    let rounding = 1e-14 * (1.0 + phi0.abs());
    let sufficient =
        |phi: f64| phi <= phi0 + s.armijo * slope || (-slope <= rounding && phi <= phi0 + rounding);
    let mut direct: Option<(Vec<f64>, Values)> = None;
    let phi_full = merit.cost(&full).map_err(argmin_error)?;
    if sufficient(phi_full) {
        direct = merit.last.borrow_mut().take();
    } else if s.second_order_correction {
        let at_full = merit.last.borrow().clone();
        if let Some((x_full, v_full)) = at_full {
            let c_full: Vec<f64> = v_full
                .constraints
                .iter()
                .zip(&scaling.constraints)
                .map(|(v, sc)| v * sc)
                .collect();
            // Only the Maratos signature calls for it: the full step worsened the
            // violation. Where the objective alone rejects the step (a poor curvature
            // model) a correction costs an evaluation and gains nothing: max f1 at 500
            // elements took 273 evaluations with it tried on every rejected step, 193 with
            // this test and 122 without any correction, while min-mass-f1-40hz needs it
            // (300 iterations unconverged without, 172 with this test; 239 when it is
            // also confined to nearly feasible points).
            let worsened = violation(kinds, &c_full) > violation(kinds, &point.c);
            let correction = if worsened {
                second_order_correction(&point.jac, kinds, lambda, &c_full, &x_full, lower, upper)
            } else {
                None
            };
            if let Some(dc) = correction {
                let x_soc: Vec<f64> = x_full.iter().zip(&dc).map(|(x, c)| x + c).collect();
                let phi_soc = merit.cost(&x_soc).map_err(argmin_error)?;
                if sufficient(phi_soc) {
                    direct = merit.last.borrow_mut().take();
                }
            }
        }
    }
    let (merit, accepted) = match direct {
        Some(found) => {
            *merit.last.borrow_mut() = Some(found);
            (Some(merit), true)
        }
        None if s.backtracking == Backtracking::Interpolating => {
            let accepted = interpolating_backtracking(&merit, point, d, phi0, phi_full, slope, s)?;
            (Some(merit), accepted)
        }
        None => halving_backtracking(merit, point, d, slope, phi0, d_norm2, s)?,
    };
    let Some(merit) = merit else {
        return Ok(None);
    };
    effort.evaluations += merit.evaluations.get();
    effort.evaluation_time_s += merit.eval_time.get();
    let last = merit.last.into_inner();
    Ok(Some((accepted, last)))
}

/// argmin's backtracking line search from α = ½ (the full step was evaluated and rejected
/// before), halving α until the Armijo condition holds: `None` for the merit where the
/// search itself failed.
fn halving_backtracking<'a>(
    merit: Merit<'a>,
    point: &Point,
    d: &[f64],
    slope: f64,
    phi0: f64,
    d_norm2: f64,
    s: &SqpSettings,
) -> Result<(Option<Merit<'a>>, bool)> {
    use argmin::solver::linesearch::LineSearch;
    let slope_vector: Vec<f64> = d.iter().map(|v| v * slope / d_norm2).collect();
    let mut search =
        BacktrackingLineSearch::new(ArmijoCondition::new(s.armijo).map_err(argmin_error)?)
            .rho(0.5)
            .map_err(argmin_error)?;
    search.search_direction(d.to_vec());
    search.initial_step_length(0.5).map_err(argmin_error)?;
    let outcome = Executor::new(merit, search)
        .configure(|state| {
            state
                .param(point.x.clone())
                .gradient(slope_vector)
                .cost(phi0)
                .max_iters(s.max_backtracks)
        })
        .run();
    Ok(match outcome {
        Ok(res) => {
            let accepted = matches!(
                res.state().get_termination_status(),
                TerminationStatus::Terminated(TerminationReason::SolverConverged)
            );
            (
                Some(res.problem.problem.expect("problem returned by argmin")),
                accepted,
            )
        }
        Err(_) => (None, false),
    })
}

/// Backtracking by safeguarded quadratic interpolation: after a rejected α with merit
/// φ(α), the next trial is the minimiser of the quadratic through φ(0), φ'(0) and φ(α),
///
/// ```text
///   α⁺ = −φ'(0) α² / (2 (φ(α) − φ(0) − φ'(0) α)),   kept within [α/10, α/2],
/// ```
///
/// so that a step whose merit rose steeply is cut by more than half at once, and one that
/// only just failed is not cut further than halving would. argmin's backtracking has a
/// fixed contraction factor only, and its Moré–Thuente and Hager–Zhang searches need the
/// merit's slope at every trial point, which the ℓ1 merit's kinks and the cost of a
/// gradient evaluation rule out here. Returns whether a point was accepted; the merit keeps
/// the last point evaluated.
fn interpolating_backtracking(
    merit: &Merit,
    point: &Point,
    d: &[f64],
    phi0: f64,
    phi_full: f64,
    slope: f64,
    s: &SqpSettings,
) -> Result<bool> {
    let rounding = 1e-14 * (1.0 + phi0.abs());
    let (mut alpha, mut phi_alpha) = (1.0, phi_full);
    for _ in 0..s.max_backtracks {
        let curvature = phi_alpha - phi0 - slope * alpha;
        let next = if curvature > 0.0 && curvature.is_finite() {
            -slope * alpha * alpha / (2.0 * curvature)
        } else {
            0.5 * alpha
        };
        alpha = next.clamp(0.1 * alpha, 0.5 * alpha);
        let x: Vec<f64> = point
            .x
            .iter()
            .zip(d)
            .map(|(x, di)| x + alpha * di)
            .collect();
        phi_alpha = merit.cost(&x).map_err(argmin_error)?;
        let predicted = alpha * slope;
        if phi_alpha <= phi0 + s.armijo * predicted
            || (-predicted <= rounding && phi_alpha <= phi0 + rounding)
        {
            return Ok(true);
        }
    }
    Ok(false)
}

fn argmin_error(e: argmin::core::Error) -> Error {
    Error::Numerical {
        routine: "line search",
        reason: e.to_string(),
    }
}
