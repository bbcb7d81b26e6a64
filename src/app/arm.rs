//! `linkopt arm`: the frequencies of a planar or spatial arm in every configuration of its
//! sweep, its damped modes and time responses, and with `[*.optimise]` its links optimised
//! for the worst configuration.

use crate::arm::damping::DampedModes;
use crate::arm::design::{ArmDesignProblem, DesignableArm};
use crate::arm::response::{ArmResponse, ArmSimulation};
use crate::arm::spatial::SpatialArm;
use crate::arm::Arm;
use crate::error::Result;
use crate::spec::{ArmOptimise, ArmProblem, SpatialArmProblem};

/// The frequencies of an arm over its configurations.
#[derive(Clone, Debug)]
pub struct ArmRun {
    /// Joint angles of each configuration, degrees.
    pub configurations_deg: Vec<Vec<f64>>,
    /// The lowest frequencies of each configuration, Hz.
    pub frequencies_hz: Vec<Vec<f64>>,
    /// With dampers: the damped modes of each configuration.
    pub damped: Option<Vec<crate::arm::damping::DampedModes>>,
    /// With an `[arm.simulation]`: the motion about the file's configuration.
    pub response: Option<crate::arm::response::ArmResponse>,
}

impl ArmRun {
    fn new(configurations: &[Vec<f64>], frequencies_hz: Vec<Vec<f64>>) -> ArmRun {
        ArmRun {
            configurations_deg: configurations
                .iter()
                .map(|c| c.iter().map(|a| a.to_degrees()).collect())
                .collect(),
            frequencies_hz,
            damped: None,
            response: None,
        }
    }
}

/// The frequencies of every configuration of a planar or spatial arm file, without its
/// dampers or motion: what `linkopt analyse` reports of an arm.
pub fn frequencies(problem: &crate::spec::AnyProblem) -> Result<Option<ArmRun>> {
    use crate::spec::AnyProblem;
    Ok(match problem {
        AnyProblem::Arm(p) => Some(planar_sweep(p, &p.configurations())?),
        AnyProblem::SpatialArm(p) => Some(spatial_sweep(p, &p.arm, &p.configurations())?),
        AnyProblem::Link(_) => None,
    })
}

/// Analyse every configuration of `problem` (in parallel, in order).
pub fn run(problem: &ArmProblem) -> Result<ArmRun> {
    let configurations = problem.configurations();
    let mut run = planar_sweep(problem, &configurations)?;
    let (arm, damping, modes) = (&problem.arm, &problem.damping, problem.modes);
    let damped = |angles: &[f64]| arm.damped_modes(damping, angles, modes);
    let simulate = |angles: &[f64], sim: &ArmSimulation| arm.simulate(damping, angles, modes, sim);
    add_dynamics(
        &mut run,
        (&configurations, &problem.angles_deg, &problem.file),
        (!damping.is_none()).then_some(&damped),
        problem
            .simulation
            .as_ref()
            .map(|sim| (sim, &simulate as &Simulate)),
    )?;
    Ok(run)
}

/// Analyse every configuration of a spatial arm file with `arm` (in parallel, in order).
pub fn run_spatial(problem: &SpatialArmProblem, arm: &SpatialArm) -> Result<ArmRun> {
    let configurations = problem.configurations();
    let mut run = spatial_sweep(problem, arm, &configurations)?;
    let (damping, modes) = (&problem.drive_damping_nms_per_rad, problem.modes);
    let damped = |angles: &[f64]| arm.damped_modes(damping, angles, modes);
    let simulate = |angles: &[f64], sim: &ArmSimulation| arm.simulate(damping, angles, modes, sim);
    add_dynamics(
        &mut run,
        (&configurations, &problem.angles_deg, &problem.file),
        damping.iter().any(|&c| c > 0.0).then_some(&damped),
        problem
            .simulation
            .as_ref()
            .map(|sim| (sim, &simulate as &Simulate)),
    )?;
    Ok(run)
}

/// `linkopt simulate` of an arm file: its configurations analysed and its
/// `[*.simulation]` run about the file's angles (the optimise section is not run);
/// `None` for a link's file. Errors name the missing section.
pub fn simulate(problem: &crate::spec::AnyProblem) -> Result<Option<ArmRun>> {
    use crate::spec::AnyProblem;
    let (has_simulation, table, file) = match problem {
        AnyProblem::Arm(p) => (p.simulation.is_some(), "arm", &p.file),
        AnyProblem::SpatialArm(p) => (p.simulation.is_some(), "spatial_arm", &p.file),
        AnyProblem::Link(_) => return Ok(None),
    };
    if !has_simulation {
        return Err(crate::Error::invalid(
            format!("{table}.simulation"),
            format!(
                "missing: `simulate` runs the arm's [{table}.simulation] (duration_s and a \
                 torque or a tip force on a joint)"
            ),
        )
        .in_file(file));
    }
    Ok(Some(match problem {
        AnyProblem::Arm(p) => run(p)?,
        AnyProblem::SpatialArm(p) => run_spatial(p, &p.arm)?,
        AnyProblem::Link(_) => unreachable!("a link's file returned above"),
    }))
}

/// The lowest frequencies of an arm in its file's configuration over payload ratios
/// µ = payload mass / M, M the mass of the links the design sizes (rigid links
/// excluded); the payload keeps its inertia and offset.
#[derive(Clone, Debug)]
pub struct PayloadSweep {
    /// M, kg.
    pub reference_mass_kg: f64,
    /// The configuration swept (the file's `angles_deg`).
    pub angles_deg: Vec<f64>,
    /// Per ratio: µ, the payload's mass (kg) and the lowest frequencies (Hz).
    pub rows: Vec<PayloadRow>,
}

/// µ, the payload's mass (kg) and the lowest frequencies (Hz) of one payload ratio.
pub type PayloadRow = (f64, f64, Vec<f64>);

/// `linkopt sweep` of an arm file over `ratios` (in parallel, in order: the rows do not
/// depend on the thread count), `tick` called as each ratio is done; `None` for a link's
/// file.
pub fn payload_sweep(
    problem: &crate::spec::AnyProblem,
    ratios: &[f64],
    tick: &(dyn Fn() + Sync),
) -> Result<Option<PayloadSweep>> {
    use crate::spec::AnyProblem;
    use rayon::prelude::*;
    fn over<A: DesignableArm>(
        arm: &A,
        ratios: &[f64],
        tick: &(dyn Fn() + Sync),
        modes_at: &(dyn Fn(&A) -> Result<Vec<f64>> + Sync),
    ) -> Result<(f64, Vec<PayloadRow>)> {
        let mass = arm.mass_kg();
        let rows = ratios
            .par_iter()
            .map(|&mu| {
                let payload = crate::fem::Payload {
                    mass_kg: mu * mass,
                    ..arm.payload()
                };
                let f = modes_at(&arm.with_payload(payload))?;
                tick();
                Ok((mu, mu * mass, f))
            })
            .collect::<Result<Vec<_>>>()?;
        Ok((mass, rows))
    }
    let (file, angles_deg, swept) = match problem {
        AnyProblem::Arm(p) => {
            let angles: Vec<f64> = p.angles_deg.iter().map(|a| a.to_radians()).collect();
            let modes_at = |a: &Arm| Ok(a.modes(&angles, p.modes)?.frequencies_hz());
            (
                &p.file,
                &p.angles_deg,
                over(&p.arm, ratios, tick, &modes_at),
            )
        }
        AnyProblem::SpatialArm(p) => {
            let angles: Vec<f64> = p.angles_deg.iter().map(|a| a.to_radians()).collect();
            let modes_at = |a: &SpatialArm| Ok(a.modes(&angles, p.modes)?.frequencies_hz());
            (
                &p.file,
                &p.angles_deg,
                over(&p.arm, ratios, tick, &modes_at),
            )
        }
        AnyProblem::Link(_) => return Ok(None),
    };
    let (reference_mass_kg, rows) = swept.map_err(|e| e.in_file(file))?;
    Ok(Some(PayloadSweep {
        reference_mass_kg,
        angles_deg: angles_deg.clone(),
        rows,
    }))
}

/// The frequencies of a planar arm file's configurations.
fn planar_sweep(problem: &ArmProblem, configurations: &[Vec<f64>]) -> Result<ArmRun> {
    let frequencies_hz = problem
        .arm
        .configuration_sweep(configurations, problem.modes)
        .map_err(|e| e.in_file(&problem.file))?;
    Ok(ArmRun::new(configurations, frequencies_hz))
}

/// The frequencies of a spatial arm file's configurations with `arm`.
fn spatial_sweep(
    problem: &SpatialArmProblem,
    arm: &SpatialArm,
    configurations: &[Vec<f64>],
) -> Result<ArmRun> {
    let frequencies_hz = arm
        .configuration_sweep(configurations, problem.modes)
        .map_err(|e| e.in_file(&problem.file))?;
    Ok(ArmRun::new(configurations, frequencies_hz))
}

/// The damped modes of an arm kind at the angles (rad).
type Damped<'a> = dyn Fn(&[f64]) -> Result<DampedModes> + Sync + 'a;

/// A simulation of an arm kind: the motion about the angles (rad) under a simulation.
type Simulate<'a> = dyn Fn(&[f64], &ArmSimulation) -> Result<ArmResponse> + 'a;

/// Add to `run` the damped modes of every configuration (in parallel, in order) where
/// `damped` is given, and the motion about the file's angles where a simulation is;
/// `(configurations, angles_deg, file)` of the file, whose name the errors carry.
fn add_dynamics(
    run: &mut ArmRun,
    (configurations, angles_deg, file): (&[Vec<f64>], &[f64], &str),
    damped: Option<&Damped>,
    simulation: Option<(&ArmSimulation, &Simulate)>,
) -> Result<()> {
    use rayon::prelude::*;
    if let Some(damped) = damped {
        let modes = configurations
            .par_iter()
            .map(|angles| damped(angles))
            .collect::<Result<Vec<_>>>()
            .map_err(|e| e.in_file(file))?;
        run.damped = Some(modes);
    }
    if let Some((sim, simulate)) = simulation {
        let angles: Vec<f64> = angles_deg.iter().map(|a| a.to_radians()).collect();
        run.response = Some(simulate(&angles, sim).map_err(|e| e.in_file(file))?);
    }
    Ok(())
}

/// The sweep of a spatial arm file at every element count of its convergence study.
pub fn convergence(problem: &SpatialArmProblem) -> Result<Vec<(usize, ArmRun)>> {
    problem
        .convergence_elements
        .iter()
        .map(|&n| {
            let arm = problem.arm_with_elements(n);
            Ok((n, spatial_sweep(problem, &arm, &problem.configurations())?))
        })
        .collect()
}

/// The outcome of `[arm.optimise]` (or `[spatial_arm.optimise]`).
#[derive(Clone, Debug)]
pub struct ArmDesignRun<A = Arm> {
    pub result: crate::optim::OptimisationResult,
    /// The optimised arm.
    pub arm: A,
    /// The lowest f1 over the optimised configurations, reference and optimised arm, Hz.
    pub reference_worst_f1_hz: f64,
    pub worst_f1_hz: f64,
    /// The reference arm's mass (of the links the design sizes), kg.
    pub reference_mass_kg: f64,
    /// The frequency floor of a minimum-mass design, Hz.
    pub min_f1_hz: Option<f64>,
    /// With a deflection limit: the limit (m) and the largest static tip deflection over
    /// the cases, reference and optimised arm (m).
    pub tip_deflection_m: Option<[f64; 3]>,
    /// With a deflection limit, every case (joint angles in degrees, payload in kg) with
    /// its tip deflection, reference and optimised arm (m).
    pub case_deflections: Vec<(Vec<f64>, f64, f64, f64)>,
    /// With a stress limit: the limit and the largest stress over the cases, reference and
    /// optimised arm (Pa), and the KS parameter of its aggregate.
    pub stress_pa: Option<([f64; 3], f64)>,
    /// With a stress limit, every case with its largest stress, reference and optimised
    /// arm (Pa).
    pub case_stresses: Vec<(Vec<f64>, f64, f64, f64)>,
    /// The optimised arm over the file's configurations (as `frequencies.csv`).
    pub sweep: ArmRun,
    /// With several starts: each start's outcome and which one is reported.
    pub multistart: Option<crate::study::multistart::MultiStartSummary>,
}

/// The worst-case program of `o` for `reference` (errors name `file`).
pub fn arm_program<A: DesignableArm>(
    reference: &A,
    o: &ArmOptimise,
    file: &str,
) -> Result<ArmDesignProblem<A>> {
    let mut nlp = ArmDesignProblem::new(
        reference.clone(),
        o.configurations_rad.clone(),
        o.mass_factor,
        o.lower_bound_ratio,
        o.upper_bound_ratio,
    )
    .map_err(|e| e.in_file(file))?;
    if !o.payloads_kg.is_empty() {
        let payloads = o
            .payloads_kg
            .iter()
            .map(|&mass_kg| crate::fem::Payload {
                mass_kg,
                ..reference.payload()
            })
            .collect();
        nlp = nlp.with_payloads(payloads).map_err(|e| e.in_file(file))?;
    }
    if let Some(f) = o.min_f1_hz {
        nlp = nlp.with_frequency_floor(f).map_err(|e| e.in_file(file))?;
    }
    if let Some((load, max)) = &o.deflection_limit {
        nlp = nlp
            .with_deflection_limit(load.clone(), *max)
            .map_err(|e| e.in_file(file))?;
    }
    if let Some((load, max, rho)) = &o.stress_limit {
        nlp = nlp
            .with_stress_limit(load.clone(), *max, *rho)
            .map_err(|e| e.in_file(file))?;
    }
    Ok(nlp)
}

/// How many starts an arm's optimisation runs from, and the seed of the random ones (see
/// [`crate::study::multistart`]): start 1 is the program's own start, starts 2 … N
/// multiply the reference ratios element by element by seeded factors in [0.4, 1.8] and
/// are then projected onto the bounds and scaled to the mass budget.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Starts {
    pub count: usize,
    pub seed: u64,
}

impl Default for Starts {
    fn default() -> Self {
        Starts { count: 1, seed: 1 }
    }
}

/// Optimise `reference` for `o` with linkopt's SQP from every start of `starts` (in
/// parallel, the best kept: see [`crate::study::multistart::best_and_distinct`]); `sweep`
/// analyses the optimised arm over the file's configurations. `observe` sees the
/// iterations of a single start; `on_done` is called as each start of a multi-start ends.
fn optimise_arm<A: DesignableArm>(
    reference: &A,
    o: &ArmOptimise,
    file: &str,
    starts: Starts,
    sweep: impl FnOnce(&A) -> Result<ArmRun>,
    observe: &mut dyn FnMut(&crate::optim::Iteration),
    on_done: &(dyn Fn() + Sync),
) -> Result<ArmDesignRun<A>> {
    use crate::optim::{Optimizer, Sqp, SqpSettings};
    use crate::study::multistart::{
        best_and_distinct, start_design, MultiStartSummary, StartOutcome,
    };
    use rayon::prelude::*;
    if starts.count == 0 {
        return Err(crate::Error::argument(
            "--starts",
            "must be at least 1, got 0",
        ));
    }
    if starts.count == 1 {
        let mut nlp = arm_program(reference, o, file)?;
        let x0 = nlp.start_point()?;
        let result = Sqp::new(SqpSettings::default()).minimise(&mut nlp, &x0, observe)?;
        return finish(reference, o, nlp, result, None, sweep);
    }
    let runs: Vec<Result<(ArmDesignProblem<A>, crate::optim::OptimisationResult)>> = (1..=starts
        .count)
        .into_par_iter()
        .map(|k| {
            let mut nlp = arm_program(reference, o, file)?;
            let x0 = if k == 1 {
                nlp.start_point()?
            } else {
                let ones = vec![1.0; nlp.n_design()];
                nlp.start_from(&start_design(&ones, &ones, starts.seed, k))?
            };
            let result = Sqp::new(SqpSettings::default()).minimise(&mut nlp, &x0, &mut |_| {});
            on_done();
            Ok((nlp, result?))
        })
        .collect();
    let runs: Vec<_> = runs.into_iter().collect::<Result<_>>()?;
    let outcomes: Vec<StartOutcome> = runs
        .iter()
        .enumerate()
        .map(|(i, (_, r))| StartOutcome {
            start: i + 1,
            status: r.status,
            objective: r.objective,
            iterations: r.effort.iterations,
        })
        .collect();
    let (best, distinct_optima) = best_and_distinct(&outcomes);
    let summary = MultiStartSummary {
        starts: starts.count,
        seed: starts.seed,
        shard: None,
        distinct_optima,
        best_start: outcomes[best].start,
        outcomes,
        study: None,
        files_sha256: None,
    };
    let (nlp, result) = runs.into_iter().nth(best).expect("a run per start");
    finish(reference, o, nlp, result, Some(summary), sweep)
}

/// The outcome of the run that ended at `result` on `nlp`: the worst f1, the limited
/// responses of every case before and after, the optimised arm and its sweep.
fn finish<A: DesignableArm>(
    reference: &A,
    o: &ArmOptimise,
    mut nlp: ArmDesignProblem<A>,
    result: crate::optim::OptimisationResult,
    multistart: Option<crate::study::multistart::MultiStartSummary>,
    sweep: impl FnOnce(&A) -> Result<ArmRun>,
) -> Result<ArmDesignRun<A>> {
    let n = nlp.n_design();
    let reference_worst_f1_hz = nlp.worst_f1_hz(&vec![1.0; n])?;
    let reference_cases = nlp.case_tip_deflections_m(&vec![1.0; n])?;
    let reference_stresses = nlp.case_stresses_pa(&vec![1.0; n])?;
    let worst_f1_hz = nlp.worst_f1_hz(&result.x[..n])?;
    // A limited response: [limit, worst before, worst after] and every case (angles in
    // degrees, payload, before, after).
    let cases = nlp.case_list();
    let limited = |limit: Option<f64>, before: Option<Vec<f64>>, after: Option<Vec<f64>>| {
        let (Some(limit), Some(before), Some(after)) = (limit, before, after) else {
            return (None, Vec::new());
        };
        let worst = |v: &[f64]| v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let summary = [limit, worst(&before), worst(&after)];
        let rows = cases
            .iter()
            .zip(before.into_iter().zip(after))
            .map(|((angles, payload), (b, a))| {
                (
                    angles.iter().map(|x| x.to_degrees()).collect(),
                    *payload,
                    b,
                    a,
                )
            })
            .collect();
        (Some(summary), rows)
    };
    let (tip_deflection_m, case_deflections) = limited(
        o.deflection_limit.as_ref().map(|(_, max)| *max),
        reference_cases,
        nlp.case_tip_deflections_m(&result.x[..n])?,
    );
    let (stress_summary, case_stresses) = limited(
        o.stress_limit.as_ref().map(|(_, max, _)| *max),
        reference_stresses,
        nlp.case_stresses_pa(&result.x[..n])?,
    );
    let stress_pa = stress_summary.zip(o.stress_limit.as_ref().map(|(_, _, rho)| *rho));
    let arm = nlp.arm_at(&result.x[..n])?;
    Ok(ArmDesignRun {
        result,
        reference_mass_kg: reference.mass_kg(),
        min_f1_hz: o.min_f1_hz,
        tip_deflection_m,
        case_deflections,
        stress_pa,
        case_stresses,
        sweep: sweep(&arm)?,
        arm,
        reference_worst_f1_hz,
        worst_f1_hz,
        multistart,
    })
}

/// Run `[arm.optimise]`, if the file has one, with linkopt's SQP.
pub fn optimise(problem: &ArmProblem) -> Result<Option<ArmDesignRun>> {
    optimise_from(problem, Starts::default(), &mut |_| {}, &|| {})
}

/// [`optimise`] from every start of `starts` (see [`Starts`]; the best run is reported,
/// with every start's outcome), calling `observe` after every iteration of a single start
/// and `on_done` as each start of a multi-start ends (for progress display).
pub fn optimise_from(
    problem: &ArmProblem,
    starts: Starts,
    observe: &mut dyn FnMut(&crate::optim::Iteration),
    on_done: &(dyn Fn() + Sync),
) -> Result<Option<ArmDesignRun>> {
    let Some(o) = &problem.optimise else {
        return Ok(None);
    };
    let sweep = |arm: &Arm| {
        run(&ArmProblem {
            arm: arm.clone(),
            ..problem.clone()
        })
    };
    optimise_arm(
        &problem.arm,
        o,
        &problem.file,
        starts,
        sweep,
        observe,
        on_done,
    )
    .map(Some)
}

/// Run `[spatial_arm.optimise]`, if the file has one, with linkopt's SQP.
pub fn optimise_spatial(problem: &SpatialArmProblem) -> Result<Option<ArmDesignRun<SpatialArm>>> {
    optimise_spatial_from(problem, Starts::default(), &mut |_| {}, &|| {})
}

/// [`optimise_spatial`] from every start of `starts` (see [`optimise_from`]).
pub fn optimise_spatial_from(
    problem: &SpatialArmProblem,
    starts: Starts,
    observe: &mut dyn FnMut(&crate::optim::Iteration),
    on_done: &(dyn Fn() + Sync),
) -> Result<Option<ArmDesignRun<SpatialArm>>> {
    let Some(o) = &problem.optimise else {
        return Ok(None);
    };
    let sweep = |arm: &SpatialArm| run_spatial(problem, arm);
    optimise_arm(
        &problem.arm,
        o,
        &problem.file,
        starts,
        sweep,
        observe,
        on_done,
    )
    .map(Some)
}
