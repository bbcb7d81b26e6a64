//! Pareto fronts between two responses by the ε-constraint method.
//!
//! The end points are the two single-objective optima: A optimises the first response,
//! B the second. The second response's values there, s_A and s_B, span the front; the N − 2
//! interior points optimise the first response subject to the second being no worse than
//! ε_i, for ε_i equally spaced between s_A and s_B. Each interior run starts from the
//! blend of the two end designs at its ε's fraction of the way from A to B, so every point
//! depends only on the end points: the points run in parallel, and any subset of them
//! (a shard) gives the same rows as the whole front.

use crate::app::optimise::{optimise_spec, response_value, OptimisedDesign};
use crate::error::{Error, Result};
use crate::optim::SqpSettings;
use crate::spec::{ParetoGoal, Problem};
use crate::study::formulation::{Constraint, Formulation, Objective, OverCases, Relation, Sense};
use crate::study::response::Response;
use rayon::prelude::*;

/// A response with the direction it is optimised in.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Goal {
    pub response: Response,
    pub sense: Sense,
}

impl Goal {
    fn of(g: &ParetoGoal, field: &str) -> Result<Goal> {
        match (&g.maximise, &g.minimise) {
            (Some(r), None) => Ok(Goal {
                response: Response::parse(r, &format!("{field}.maximise"))?,
                sense: Sense::Maximise,
            }),
            (None, Some(r)) => Ok(Goal {
                response: Response::parse(r, &format!("{field}.minimise"))?,
                sense: Sense::Minimise,
            }),
            _ => Err(Error::invalid(
                field,
                "give exactly one of `maximise` and `minimise`",
            )),
        }
    }
}

/// A traced front's set-up.
#[derive(Clone, Debug)]
pub struct ParetoStudy {
    pub first: Goal,
    pub second: Goal,
    pub points: usize,
    /// The `[optimise]` formulation whose mass budget, bounds and case the front keeps.
    pub base: Formulation,
    pub start_m: Vec<f64>,
    pub settings: SqpSettings,
}

/// One point of the front.
#[derive(Clone, Debug)]
pub struct ParetoPoint {
    /// 1-based, from the first response's optimum to the second's.
    pub point: usize,
    /// The bound on the second response (`None` at the end points).
    pub epsilon: Option<f64>,
    pub design: OptimisedDesign,
    pub first_value: f64,
    pub second_value: f64,
}

impl ParetoStudy {
    /// The study of the problem's `[pareto]` section.
    pub fn of(problem: &Problem) -> Result<ParetoStudy> {
        let in_file = |e: Error| e.in_file(&problem.file);
        let spec = problem.pareto.as_ref().ok_or_else(|| {
            in_file(Error::invalid(
                "pareto",
                "missing: the file has no [pareto] section",
            ))
        })?;
        let first = Goal::of(&spec.first, "pareto.first").map_err(in_file)?;
        let second = Goal::of(&spec.second, "pareto.second").map_err(in_file)?;
        if first.response == second.response {
            return Err(in_file(Error::invalid(
                "pareto.second",
                "must differ from the first response",
            )));
        }
        let points = spec.points.unwrap_or(11);
        if !(2..=1000).contains(&points) {
            return Err(in_file(Error::invalid(
                "pareto.points",
                format!("must lie in 2 … 1000, got {points}"),
            )));
        }
        let (base, start_m) = problem.design_problem()?;
        if base.cases.len() != 1 {
            return Err(in_file(Error::invalid(
                "optimise.payload_ratios",
                "a Pareto front is traced for one payload case",
            )));
        }
        let settings = problem.sqp_settings();
        let study = ParetoStudy {
            first,
            second,
            points,
            base,
            start_m,
            settings,
        };
        // Both end formulations must be valid before anything runs.
        study.formulation(first, None).validate().map_err(in_file)?;
        study
            .formulation(second, None)
            .validate()
            .map_err(in_file)?;
        Ok(study)
    }

    /// The base formulation optimising `goal`, with the ε-constraint on the second
    /// response where given.
    fn formulation(&self, goal: Goal, epsilon: Option<f64>) -> Formulation {
        let mut f = self.base.clone();
        f.objective = Objective {
            response: goal.response,
            sense: goal.sense,
            over: OverCases::WorstCase,
            relative: false,
        };
        f.track_mode = false;
        if let Some(e) = epsilon {
            f.constraints.push(Constraint {
                response: self.second.response,
                relation: match self.second.sense {
                    Sense::Minimise => Relation::AtMost,
                    Sense::Maximise => Relation::AtLeast,
                },
                bound: e,
                relative: false,
                cases: vec![],
                field: "pareto.second".into(),
            });
        }
        f
    }

    /// The two end points (the first response's optimum, then the second's).
    pub fn end_points(&self, problem: &Problem) -> Result<(ParetoPoint, ParetoPoint)> {
        super::parallel_outer_loop();
        let mut ends = [self.first, self.second]
            .par_iter()
            .map(|&goal| {
                optimise_spec(
                    problem,
                    self.formulation(goal, None),
                    &self.start_m,
                    self.settings,
                    &mut |_| {},
                )
            })
            .collect::<Vec<_>>()
            .into_iter();
        let a = ends.next().expect("two ends")?;
        let b = ends.next().expect("two ends")?;
        Ok((self.point(1, None, a), self.point(self.points, None, b)))
    }

    fn point(&self, point: usize, epsilon: Option<f64>, design: OptimisedDesign) -> ParetoPoint {
        ParetoPoint {
            point,
            epsilon,
            first_value: response_value(&self.first.response, &design.report),
            second_value: response_value(&self.second.response, &design.report),
            design,
        }
    }

    /// The points `which` (1-based) of the front, in parallel, given its end points;
    /// `on_done` is called as each finishes.
    pub fn trace(
        &self,
        problem: &Problem,
        ends: &(ParetoPoint, ParetoPoint),
        which: &[usize],
        on_done: &(dyn Fn() + Sync),
    ) -> Result<Vec<ParetoPoint>> {
        super::parallel_outer_loop();
        let (a, b) = ends;
        let (s_a, s_b) = (a.second_value, b.second_value);
        let last = self.points;
        let results: Vec<Result<ParetoPoint>> = which
            .par_iter()
            .map(|&i| {
                let r = if i == 1 {
                    Ok(a.clone())
                } else if i == last {
                    Ok(b.clone())
                } else {
                    let t = (i - 1) as f64 / (last - 1) as f64;
                    let epsilon = s_a + t * (s_b - s_a);
                    let start: Vec<f64> = a
                        .design
                        .design_m
                        .iter()
                        .zip(&b.design.design_m)
                        .map(|(x, y)| (1.0 - t) * x + t * y)
                        .collect();
                    optimise_spec(
                        problem,
                        self.formulation(self.first, Some(epsilon)),
                        &start,
                        self.settings,
                        &mut |_| {},
                    )
                    .map(|d| self.point(i, Some(epsilon), d))
                };
                on_done();
                r
            })
            .collect();
        results.into_iter().collect()
    }
}
