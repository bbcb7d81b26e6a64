//! Design studies over payload cases, checked against what can be known independently:
//! duality between minimum mass and maximum frequency, robust designs against
//! single-payload optima, and the thesis' payload finding.

use linkopt::app::analyse::analyse_link;
use linkopt::app::optimise::{optimise, OptimisedDesign};
use linkopt::optim::Status;
use linkopt::spec::Problem;
use linkopt::study::Response;
use std::path::Path;

fn problem(name: &str) -> Problem {
    Problem::from_path(Path::new(&format!("problems/{name}.toml"))).unwrap()
}

/// A shipped problem with its [optimise] section replaced.
fn with_optimise(name: &str, section: &str) -> Problem {
    let text = std::fs::read_to_string(format!("problems/{name}.toml")).unwrap();
    let head = &text[..text.find("[optimise]").expect("an [optimise] section")];
    Problem::from_toml(&format!("{head}{section}"), &format!("{name} (variant)")).unwrap()
}

fn run(p: &Problem) -> OptimisedDesign {
    let d = optimise(p, None, &mut |_| {}).unwrap();
    assert_eq!(d.result.status, Status::Converged, "{}", p.file);
    d
}

/// Beam f1 of `design` at payload ratio µ (payload µ·M).
fn beam_f1(p: &Problem, design: &[f64], mu: f64) -> f64 {
    let link = p.link.with_design(design.to_vec()).unwrap();
    let payload = linkopt::fem::Payload {
        mass_kg: mu * p.link.mass_kg(),
        ..Default::default()
    };
    analyse_link(p, &link, mu, payload)
        .unwrap()
        .beam_frequencies_hz[0]
}

const RANGE: [f64; 5] = [0.0, 0.05, 0.1, 0.15, 0.2];

#[test]
fn the_short_form_is_the_general_form_with_one_case() {
    let short = run(&problem("thesis-prob2-max-beam-f1"));
    let general = run(&with_optimise(
        "thesis-prob2-max-beam-f1",
        "[optimise]\nmaximise = \"beam_f1_hz\"\npayload_ratios = [0.0]\nmass = \"equal\"\n",
    ));
    assert_eq!(short.result.objective, general.result.objective);
    assert_eq!(short.design_m, general.design_m);
    assert_eq!(
        short
            .summary(&problem("thesis-prob2-max-beam-f1"))
            .objective_name,
        "beam_frequency_1_hz"
    );
}

#[test]
fn minimum_mass_at_the_maximum_frequency_is_the_budget_of_that_maximum() {
    // Prob-II: the largest beam f1 at mass M. Asking for the least mass that reaches that
    // frequency must give M back (duality).
    let max = run(&problem("thesis-prob2-max-beam-f1"));
    let f_star = max.report.beam_frequencies_hz[0];
    let min = run(&with_optimise(
        "thesis-prob2-max-beam-f1",
        &format!(
            "[optimise]\nminimise = \"mass_kg\"\nlower_bound_ratio = 0.2\nupper_bound_ratio = 3.0\n\
             [[optimise.constraints]]\nresponse = \"beam_f1_hz\"\nat_least = {f_star:.15e}\n"
        ),
    ));
    let m = min.report.mass_kg;
    let budget = max.report.mass_kg;
    assert!(((m - budget) / budget).abs() <= 1e-6, "{m} vs {budget}");
    let f = min.report.beam_frequencies_hz[0];
    assert!(f >= f_star * (1.0 - 1e-9), "{f} < {f_star}");
    let s = min.summary(&problem("thesis-prob2-max-beam-f1"));
    assert_eq!(s.objective_name, "mass_kg");
    assert_eq!(s.mass_budget_kg, None);
}

#[test]
fn a_robust_design_beats_every_single_payload_optimum_in_the_worst_case() {
    let p = problem("payload-range-max-min-f1");
    let robust = run(&p);
    let worst = |design: &[f64]| {
        RANGE
            .iter()
            .map(|&mu| beam_f1(&p, design, mu))
            .fold(f64::INFINITY, f64::min)
    };
    let robust_worst = worst(&robust.design_m);
    // The summary's objective is that worst case, over the cases it lists.
    let s = robust.summary(&p);
    assert_eq!(s.cases.len(), 5);
    assert!((s.objective - robust_worst).abs() <= 1e-9 * robust_worst);
    for &mu in &RANGE {
        let single = run(&with_optimise(
            "thesis-prob2-max-beam-f1",
            &format!("[optimise]\nobjective = \"max-frequency\"\npayload_ratio = {mu}\n"),
        ));
        let w = worst(&single.design_m);
        assert!(
            robust_worst >= w * (1.0 - 1e-9),
            "the µ = {mu} optimum's worst case {w} beats the robust {robust_worst}"
        );
    }
    // Here the worst case is the heaviest payload, and the µ = 0.2 optimum already lifts
    // the lighter ones: the robust design is that optimum (thesis: optimising at the higher
    // payload improves the lower ones).
    let heavy = run(&problem("thesis-prob2-max-beam-f1-mu0.2"));
    assert!((robust_worst / heavy.report.beam_frequencies_hz[0] - 1.0).abs() <= 1e-8);
}

#[test]
fn a_shape_optimised_for_a_heavier_payload_improves_the_lighter_ones_but_not_the_reverse() {
    let p = problem("thesis-prob2-max-beam-f1");
    let uniform = p.link.design.clone();
    let light = run(&p);
    let heavy = run(&problem("thesis-prob2-max-beam-f1-mu0.2"));
    for &mu in &RANGE {
        let (u, h) = (beam_f1(&p, &uniform, mu), beam_f1(&p, &heavy.design_m, mu));
        assert!(
            h > 1.5 * u,
            "µ = {mu}: heavy optimum {h} Hz against uniform {u} Hz"
        );
    }
    // The µ = 0 optimum at µ = 0.2: 7.0 Hz against the uniform link's 9.47 Hz.
    let (u, l) = (
        beam_f1(&p, &uniform, 0.2),
        beam_f1(&p, &light.design_m, 0.2),
    );
    assert!((u - 9.4664).abs() < 1e-3, "{u}");
    assert!(l < 0.75 * u, "{l} against {u}");
}

#[test]
fn relative_objectives_and_constraints_are_measured_against_the_uniform_link() {
    let p = problem("payload-range-max-min-f1-ratio");
    let d = run(&p);
    let s = d.summary(&p);
    assert_eq!(s.uniform_objective, 1.0);
    let ratios: Vec<f64> = s
        .cases
        .iter()
        .zip(&s.uniform.cases)
        .map(|(c, u)| c.beam_frequencies_hz[0] / u.beam_frequencies_hz[0])
        .collect();
    let worst = ratios.iter().cloned().fold(f64::INFINITY, f64::min);
    assert!(
        (worst - s.objective).abs() <= 1e-9,
        "{ratios:?} vs {}",
        s.objective
    );
    assert!(worst > 1.5);
    // Maximise the system frequency while the beam frequency keeps at least 1.2 times the
    // uniform link's, and the tip deflection at most the uniform link's.
    let c = run(&with_optimise(
        "thesis-prob3-max-system-f1",
        "[optimise]\nmaximise = \"system_f1_hz\"\n\
         [[optimise.constraints]]\nresponse = \"beam_f1_hz\"\nat_least = 1.2\nrelative = true\n\
         [[optimise.constraints]]\nresponse = \"tip_deflection_m\"\nat_most = 1.0\nrelative = true\n",
    ));
    let u = &c.uniform;
    assert!(c.report.beam_frequencies_hz[0] >= 1.2 * u.beam_frequencies_hz[0] * (1.0 - 1e-9));
    assert!(c.report.tip_deflection_m <= u.tip_deflection_m * (1.0 + 1e-9));
    assert!(
        c.report.system_frequencies_hz.as_ref().unwrap()[0]
            > u.system_frequencies_hz.as_ref().unwrap()[0]
    );
}

#[test]
fn worst_case_bandwidth_and_weighted_sums() {
    let p = problem("payload-range-bandwidth");
    let d = run(&p);
    let s = d.summary(&p);
    let gaps: Vec<f64> = s
        .cases
        .iter()
        .map(|c| c.beam_frequencies_hz[1] - c.beam_frequencies_hz[0])
        .collect();
    let worst = gaps.iter().cloned().fold(f64::INFINITY, f64::min);
    assert!((worst - s.objective).abs() <= 1e-9 * worst, "{gaps:?}");
    assert!(s.objective_ratio > 1.2);
    // A weighted sum of f1 over two payloads: at least what either single-payload optimum
    // scores on it, each frequency below that payload's own optimum.
    let pb = problem("thesis-prob2-max-beam-f1");
    let w = run(&with_optimise(
        "thesis-prob2-max-beam-f1",
        "[optimise]\nmaximise = \"beam_f1_hz\"\npayload_ratios = [0.0, 0.2]\n\
         over_cases = \"weighted-sum\"\nweights = [0.5, 0.5]\n",
    ));
    let f: Vec<f64> = w.cases.iter().map(|c| c.beam_frequencies_hz[0]).collect();
    assert!(f[0] < 49.8104 && f[1] < 15.0296, "{f:?}");
    let sum = 0.5 * (f[0] + f[1]);
    for single in ["thesis-prob2-max-beam-f1", "thesis-prob2-max-beam-f1-mu0.2"] {
        let d = run(&problem(single)).design_m;
        let other = 0.5 * (beam_f1(&pb, &d, 0.0) + beam_f1(&pb, &d, 0.2));
        assert!(sum >= other * (1.0 - 1e-9), "{single}: {other} > {sum}");
    }
    assert!((w.summary(&pb).objective - sum).abs() <= 1e-9 * sum);
    assert_eq!(
        w.summary(&problem("thesis-prob2-max-beam-f1"))
            .objective_name,
        "weighted_sum_beam_f1_hz"
    );
}

#[test]
fn minimum_mass_over_a_payload_range_meets_the_floor_at_every_case() {
    let p = problem("min-mass-f1-40hz");
    let d = run(&p);
    let f: Vec<f64> = d.cases.iter().map(|c| c.beam_frequencies_hz[0]).collect();
    assert!(f.iter().all(|&v| v >= 40.0 * (1.0 - 1e-9)), "{f:?}");
    // The heaviest payload is the binding case.
    assert!((f[4] - 40.0).abs() <= 1e-6, "{f:?}");
    assert!(d.report.mass_kg > p.link.mass_kg());
}

#[test]
fn problem_file_errors_of_the_general_form_name_their_field() {
    let cases = [
        // The mode is part of the response's name in the general form.
        ("[optimise]\nmaximise = \"beam_f40_hz\"\n", "optimise.maximise"),
        ("[optimise]\nmaximise = \"weight\"\n", "optimise.maximise"),
        ("[optimise]\nmaximise = \"beam_f1_hz\"\nminimise = \"mass_kg\"\n", "optimise.maximise"),
        ("[optimise]\nobjective = \"max-frequency\"\nmaximise = \"beam_f1_hz\"\n", "optimise.objective"),
        ("[optimise]\nmaximise = \"beam_f1_hz\"\nmode = 2\n", "optimise.mode"),
        ("[optimise]\nmaximise = \"beam_f1_hz\"\nover_cases = \"weighted-sum\"\n", "optimise.weights"),
        ("[optimise]\nmaximise = \"beam_f1_hz\"\npayload_ratios = [0.0, 0.1]\nover_cases = \"weighted-sum\"\nweights = [1.0]\n", "optimise.weights"),
        ("[optimise]\nmaximise = \"beam_f1_hz\"\npayload_range = { from = 0.2, to = 0.0, samples = 3 }\n", "optimise.payload_range"),
        ("[optimise]\nmaximise = \"beam_f1_hz\"\npayload_ratio = 0.1\npayload_ratios = [0.1]\n", "optimise.payload_ratios"),
        ("[optimise]\nminimise = \"mass_kg\"\nmass = \"equal\"\n", "optimise.mass"),
        ("[optimise]\nmaximise = \"beam_f1_hz\"\n[[optimise.constraints]]\nresponse = \"tip_deflection_m\"\n", "optimise.constraints[0]"),
        ("[optimise]\nmaximise = \"beam_f1_hz\"\n[[optimise.constraints]]\nresponse = \"tip_deflection_m\"\nat_most = -1.0\n", "optimise.constraints[0].at_most"),
        ("[optimise]\nmaximise = \"beam_f1_hz\"\n[[optimise.constraints]]\nresponse = \"beam_f1_hz\"\nat_least = 1.0\ncases = [2]\n", "optimise.constraints[0].cases"),
        ("[optimise]\nmaximise = \"beam_f1_hz\"\n[[optimise.constraints]]\nresponse = \"beam_f1_hz\"\nat_least = 1.0\nbogus = 1\n", "bogus"),
    ];
    let text = std::fs::read_to_string("problems/thesis-prob2-max-beam-f1.toml").unwrap();
    let head = &text[..text.find("[optimise]").unwrap()];
    for (section, field) in cases {
        let msg = match Problem::from_toml(&format!("{head}{section}"), "x.toml")
            .and_then(|p| p.design_problem().map(|_| ()))
        {
            Ok(()) => panic!("accepted:\n{section}"),
            Err(e) => e.to_string(),
        };
        assert!(msg.starts_with("x.toml"), "{msg}");
        assert!(msg.contains(field), "`{msg}` does not name `{field}`");
    }
    // Response names of the responses table parse, aliases included.
    assert!(matches!(
        Response::parse("system_frequency_2_hz", "f").unwrap(),
        Response::Frequency { mode: 2, .. }
    ));
}
