//! Problems whose optimisation path is long: above the dense limit the SQP starts with the
//! diagonal curvature model and, where that has not converged after `exact_after`
//! iterations, switches to the problem's exact Hessian. Each must converge within the
//! default iteration limit to the full tolerance.

use linkopt::app::optimise::{optimise, OptimisedDesign};
use linkopt::optim::{SqpSettings, Status};
use linkopt::spec::Problem;

fn problem(name: &str, elements: usize, edits: &[(&str, &str)]) -> Problem {
    let path = format!("problems/{name}.toml");
    let mut text = std::fs::read_to_string(&path).unwrap();
    for (from, to) in edits {
        assert!(text.contains(from), "{path} has no `{from}`");
        text = text.replace(from, to);
    }
    let mut p = Problem::from_toml(&text, &path).unwrap();
    p.remesh(elements).unwrap();
    p
}

fn assert_certified(d: &OptimisedDesign) {
    let r = &d.result;
    let s = SqpSettings::default();
    assert_eq!(r.status, Status::Converged);
    assert!(r.kkt.error() <= s.tolerance, "{:?}", r.kkt);
    assert!(r.effort.iterations < s.max_iterations);
    // Above the dense limit, so only the switch can have asked for Hessians.
    assert!(d.link.n_elements() > s.dense_limit);
    assert!(r.effort.hessian_evaluations > 0);
}

#[test]
fn max_f3_at_100_elements_converges_to_the_full_tolerance() {
    // From the file's uniform start: the path the switch is for (the coarse levels' start
    // shortens it, see the last test).
    let mut p = problem("thesis-3.7.5-max-f3", 100, &[]);
    p.optimise.as_mut().unwrap().coarse_to_fine = Some(false);
    let switched = optimise(&p, None, &mut |_| {}).unwrap();
    assert_certified(&switched);
    // Without the switch the diagonal model takes more than 100 iterations and stops at
    // the acceptable level only (107 iterations, KKT 1.8e-8 when measured).
    let mut diagonal = p.clone();
    let mut settings = p.sqp_settings();
    settings.exact_after = settings.max_iterations;
    diagonal.optimise.as_mut().unwrap().solver = Some(settings);
    let d = optimise(&diagonal, None, &mut |_| {}).unwrap();
    assert_eq!(d.result.effort.hessian_evaluations, 0);
    assert!(d.result.effort.iterations > 100);
    assert!(switched.result.effort.iterations < d.result.effort.iterations);
    let (a, b) = (switched.objective_values().0, d.objective_values().0);
    assert!((a - b).abs() <= 1e-7 * b.abs(), "{a} against {b}");
}

#[test]
fn bandwidth_with_a_payload_as_heavy_as_the_link_at_200_elements() {
    // The diagonal model alone ends at the 300-iteration limit near 77.4 Hz; the optimum
    // is a smooth taper to the 2 mm bound at 70 % of the length.
    let p = problem(
        "thesis-3.7.5-max-bandwidth",
        200,
        &[("payload_ratio = 0.05", "payload_ratio = 1.0")],
    );
    let d = optimise(&p, None, &mut |_| {}).unwrap();
    assert_certified(&d);
    let hz = d.objective_values().0;
    assert!((hz - 82.33171).abs() <= 1e-4, "{hz} Hz");
}

#[test]
fn the_coarse_levels_start_max_f3_at_100_elements_near_its_optimum() {
    let sequenced = problem("thesis-3.7.5-max-f3", 100, &[]);
    let mut uniform = sequenced.clone();
    uniform.optimise.as_mut().unwrap().coarse_to_fine = Some(false);
    let d = optimise(&sequenced, None, &mut |_| {}).unwrap();
    let u = optimise(&uniform, None, &mut |_| {}).unwrap();
    assert_eq!(d.result.status, Status::Converged);
    assert!(d.result.kkt.error() <= SqpSettings::default().tolerance);
    // 100 → 50 → 25 → 12 → 6 elements, each converged.
    let levels: Vec<usize> = d.coarse_levels.iter().map(|l| l.elements).collect();
    assert_eq!(levels, [6, 12, 25, 50]);
    assert!(d
        .coarse_levels
        .iter()
        .all(|l| l.status == Status::Converged));
    assert!(u.coarse_levels.is_empty());
    // Fewer iterations on the full mesh, and no worse an optimum.
    assert!(
        d.result.effort.iterations < u.result.effort.iterations,
        "{} against {}",
        d.result.effort.iterations,
        u.result.effort.iterations
    );
    let (a, b) = (d.objective_values().0, u.objective_values().0);
    assert!(a >= b * (1.0 - 1e-9), "{a} against {b}");
}

#[test]
fn coarse_levels_that_do_not_converge_cost_at_most_their_cap() {
    // Max f1 with d ≥ 0.01 d at 400 elements: the uniform start converges (113 iterations,
    // at the acceptable level); the 100- and 200-element levels do not, and are given up
    // after at most 60 iterations each, leaving the start as it was.
    let p = problem(
        "thesis-prob2-max-beam-f1",
        400,
        &[("lower_bound_ratio = 0.2", "lower_bound_ratio = 0.01")],
    );
    let d = optimise(&p, None, &mut |_| {}).unwrap();
    assert_eq!(d.result.status, Status::Converged);
    assert!(d.result.kkt.error() <= SqpSettings::default().acceptable_tolerance);
    let levels: Vec<usize> = d.coarse_levels.iter().map(|l| l.elements).collect();
    assert_eq!(levels, [6, 12, 25, 50, 100, 200]);
    assert!(d.coarse_levels.iter().all(|l| l.iterations <= 60));
    assert!(d
        .coarse_levels
        .iter()
        .any(|l| l.status != Status::Converged));
    let hz = d.objective_values().0;
    assert!((hz - 78.530).abs() <= 1e-2, "{hz} Hz");
}
