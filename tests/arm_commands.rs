//! The link commands on arm files: `analyse` reports an arm's frequencies in every
//! configuration, `optimise` runs its design program and writes what `linkopt arm` writes,
//! also from several starts (`--starts N`), and the commands that take a single link's
//! file so far say so.

mod support;
use std::path::Path;
use support::{run as linkopt, scratch};

const ARM: &str = "problems/two-link-arm-square-20mm.toml";

#[test]
fn analyse_reports_every_configuration_of_an_arm() {
    let dir = scratch("analyse");
    let json = dir.join("arm.json");
    let o = linkopt(&["analyse", ARM, "--json", json.to_str().unwrap()]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.contains("101 configurations"), "{out}");
    // The first configuration (elbow at -150°) as `linkopt arm` wrote it.
    let committed =
        std::fs::read_to_string("results/arm/two-link-arm-square-20mm/frequencies.csv").unwrap();
    let first: Vec<f64> = committed
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .skip(2)
        .map(|v| v.parse().unwrap())
        .collect();
    let value: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let f = value["frequencies_hz"][0].as_array().unwrap();
    assert_eq!(f.len(), first.len());
    for (a, b) in f.iter().zip(&first) {
        assert!(
            (a.as_f64().unwrap() - b).abs() <= 1e-12 * b,
            "{a} against {b}"
        );
    }
    assert_eq!(value["configurations_deg"][0][1].as_f64(), Some(-150.0));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn optimise_runs_an_arm_files_design_program() {
    let dir = scratch("optimise");
    let out = dir.join("out");
    let o = linkopt(&["optimise", ARM, "--out", out.to_str().unwrap(), "--quiet"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let committed = Path::new("results/arm/two-link-arm-square-20mm");
    for name in ["design.csv", "frequencies.csv", "optimised_frequencies.csv"] {
        assert_eq!(
            std::fs::read(out.join(name)).unwrap(),
            std::fs::read(committed.join(name)).unwrap(),
            "{name}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn arm_files_are_refused_where_a_command_takes_one_link() {
    let dir = scratch("refused");
    let no_optimise = dir.join("plain.toml");
    let text = std::fs::read_to_string(ARM).unwrap();
    let plain = &text[..text.find("[arm.optimise]").unwrap()];
    std::fs::write(&no_optimise, plain).unwrap();
    let out = dir.join("out");
    let cases: [(Vec<&str>, &str); 4] = [
        (
            vec![
                "optimise",
                no_optimise.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
            ],
            "arm.optimise",
        ),
        (
            vec![
                "optimise",
                ARM,
                "--out",
                out.to_str().unwrap(),
                "--starts",
                "3",
                "--shard",
                "1/2",
            ],
            "--shard",
        ),
        (vec!["analyse", ARM, "--elements", "10"], "--elements"),
        (
            vec!["pareto", ARM, "--out", out.to_str().unwrap()],
            "an arm file",
        ),
    ];
    for (args, says) in cases {
        let o = linkopt(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
        assert!(
            err.contains(says),
            "{args:?}: `{err}` does not mention `{says}`"
        );
        assert!(!out.exists(), "{args:?} wrote {}", out.display());
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// `summary.json` of an arm result set, and its lines but those of the wall times.
fn summary_of(dir: &Path) -> (serde_json::Value, String) {
    let text = std::fs::read_to_string(dir.join("summary.json")).unwrap();
    let timeless = text
        .lines()
        .filter(|l| !l.contains("wall_time_s"))
        .collect::<Vec<_>>()
        .join("\n");
    (serde_json::from_str(&text).unwrap(), timeless)
}

#[test]
fn an_arm_is_optimised_from_several_starts_and_the_best_is_reported() {
    const FILE: &str = "problems/rigid-flexible-double-link.toml";
    let dir = scratch("starts");
    let run = |name: &str, extra: &[&str], threads: &str| {
        let out = dir.join(name);
        let mut args = vec!["optimise", FILE, "--out", out.to_str().unwrap(), "--quiet"];
        args.extend_from_slice(extra);
        let o = support::linkopt()
            .args(&args)
            .env("RAYON_NUM_THREADS", threads)
            .output()
            .unwrap();
        assert!(o.status.success(), "{args:?}: {}", support::stderr(&o));
        (
            summary_of(&out),
            String::from_utf8_lossy(&o.stdout).into_owned(),
        )
    };
    let ((single, _), _) = run("single", &[], "2");
    let ((three, three_text), said) = run("three", &["--starts", "3", "--seed", "7"], "2");
    let ((two, _), _) = run("two", &["--starts", "2", "--seed", "7"], "2");
    let ((_, one_thread), _) = run("one-thread", &["--starts", "3", "--seed", "7"], "1");
    let ms = &three["multistart"];
    assert_eq!(ms["starts"].as_u64(), Some(3));
    assert_eq!(ms["seed"].as_u64(), Some(7));
    let outcomes = ms["outcomes"].as_array().unwrap();
    assert_eq!(outcomes.len(), 3);
    assert!(said.contains("3 starts:"), "{said}");
    // Start 1 is the single run: the same iterations and objective.
    assert_eq!(outcomes[0]["iterations"], single["optimised"]["iterations"]);
    assert!(single.get("multistart").is_none());
    // The reported design is the best start's: its worst-f1 ratio is the objective −β.
    let objective = |o: &serde_json::Value| o["objective"].as_f64().unwrap();
    let best = ms["best_start"].as_u64().unwrap() as usize;
    let lowest = outcomes.iter().map(objective).fold(f64::INFINITY, f64::min);
    assert_eq!(objective(&outcomes[best - 1]), lowest);
    let ratio = three["optimised"]["worst_f1_ratio"].as_f64().unwrap();
    assert!((ratio + lowest).abs() < 1e-9, "{ratio} against {lowest}");
    // The random starts reach start 1's optimum (one hill here).
    assert!(outcomes
        .iter()
        .all(|o| o["status"] == "converged" && (objective(o) - lowest).abs() < 1e-8));
    // Start k is the same whatever the number of starts and the thread count.
    assert_eq!(two["multistart"]["outcomes"][1], outcomes[1]);
    assert_eq!(three_text, one_thread);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_random_arm_start_is_projected_onto_the_bounds_and_scaled_to_the_budget() {
    use linkopt::optim::NlpProblem;
    let p = linkopt::spec::ArmProblem::from_path(Path::new(ARM)).unwrap();
    let o = p.optimise.as_ref().unwrap();
    let mut nlp = linkopt::app::arm::arm_program(&p.arm, o, ARM).unwrap();
    let n = nlp.n_design();
    let ones = vec![1.0; n];
    let (lower, upper) = nlp.bounds();
    // Start 2's seeded factors differ from start 1's ratios, within [0.4, 1.8].
    let seeded = linkopt::study::multistart::start_design(&ones, &ones, 7, 2);
    assert!(seeded.iter().all(|f| (0.4..=1.8).contains(f)));
    assert!(seeded.iter().any(|f| (f - 1.0).abs() > 0.1));
    // Ratios far outside the bounds, alternately above and below.
    let wild: Vec<f64> = (0..n)
        .map(|e| if e % 2 == 0 { 50.0 } else { 0.01 })
        .collect();
    for start in [seeded, wild] {
        let x = nlp.start_from(&start).unwrap();
        for e in 0..n {
            assert!(lower[e] <= x[e] && x[e] <= upper[e], "ratio {e}: {}", x[e]);
        }
        let budget = o.mass_factor * nlp.mass_kg(&ones);
        let mass = nlp.mass_kg(&x[..n]);
        assert!(
            (mass - budget).abs() <= 1e-12 * budget,
            "{mass} against {budget}"
        );
        // β at its tightest: every frequency row holds and the lowest is active.
        let rows = nlp.values(&x).unwrap().constraints;
        let tightest = rows[1..].iter().copied().fold(f64::NEG_INFINITY, f64::max);
        assert!(tightest.abs() < 1e-12, "{tightest}");
    }
    let refused = nlp.start_from(&vec![-1.0; n]).unwrap_err().to_string();
    assert!(refused.contains("positive finite ratios"), "{refused}");
}

#[test]
fn simulate_runs_an_arm_files_motion() {
    const MOVE: &str = "problems/two-link-arm-elbow-move.toml";
    let dir = scratch("simulate");
    let out = dir.join("out");
    let o = linkopt(&["simulate", MOVE, "--out", out.to_str().unwrap(), "--quiet"]);
    assert!(o.status.success(), "{}", support::stderr(&o));
    let said = String::from_utf8_lossy(&o.stdout);
    assert!(said.contains("3.000 s of motion"), "{said}");
    // The motion `linkopt arm` wrote for the committed result set, byte for byte; the
    // optimisation is not run.
    let committed = Path::new("results/arm/two-link-arm-elbow-move");
    for name in ["response.csv", "frequencies.csv", "damping.csv"] {
        assert_eq!(
            std::fs::read(out.join(name)).unwrap(),
            std::fs::read(committed.join(name)).unwrap(),
            "{name}"
        );
    }
    assert!(!out.join("design.csv").exists());
    let (summary, _) = summary_of(&out);
    assert!(summary.get("optimised").is_none());
    assert!(summary["max_tip_displacement_m"].as_f64().unwrap() > 0.0);
    // Refused by name: an arm without a simulation, and a link's profile for an arm.
    let refused = dir.join("refused");
    let cases: [(Vec<&str>, &str); 2] = [
        (
            vec!["simulate", ARM, "--out", refused.to_str().unwrap()],
            "field `arm.simulation`: missing",
        ),
        (
            vec![
                "simulate",
                MOVE,
                "--design",
                "results/thesis-prob2-max-beam-f1/profile.csv",
                "--out",
                refused.to_str().unwrap(),
            ],
            "--design",
        ),
    ];
    for (args, says) in cases {
        let o = linkopt(&args);
        let err = support::stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
        assert!(
            err.contains(says),
            "{args:?}: `{err}` does not say `{says}`"
        );
        assert!(!refused.exists(), "{args:?} wrote {}", refused.display());
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn sweep_gives_an_arms_frequencies_over_payload_ratios() {
    // The file's own payload (5 kg on 2.172 kg of links) reproduces the committed
    // frequencies of its configuration (elbow at 0°, row 51 of the -150…150° sweep).
    let any = linkopt::spec::AnyProblem::from_path(Path::new(ARM)).unwrap();
    let own = 5.0 / 2.172;
    let swept = linkopt::app::arm::payload_sweep(&any, &[0.0, own], &|| {})
        .unwrap()
        .unwrap();
    assert!((swept.reference_mass_kg - 2.172).abs() < 1e-12);
    let committed =
        std::fs::read_to_string("results/arm/two-link-arm-square-20mm/frequencies.csv").unwrap();
    let row: Vec<f64> = committed
        .lines()
        .nth(51)
        .unwrap()
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    assert_eq!(row[1], 0.0, "the elbow at 0°");
    let (mu, mass, f) = &swept.rows[1];
    assert_eq!(*mu, own);
    assert!((mass - 5.0).abs() < 1e-12);
    for (a, b) in f.iter().zip(&row[2..]) {
        assert!((a - b).abs() <= 1e-12 * b, "{a} against {b}");
    }
    // Without a payload every frequency is higher.
    assert!(swept.rows[0]
        .2
        .iter()
        .zip(f)
        .all(|(bare, loaded)| bare > loaded));
    // The command: CSV and plot, the same bytes whatever the thread count.
    let dir = scratch("sweep");
    let run = |threads: &str| {
        let out = dir.join(format!("sweep-{threads}.csv"));
        let o = support::linkopt()
            .args([
                "sweep",
                ARM,
                "--payload-ratios",
                "0:1:0.25",
                "--out",
                out.to_str().unwrap(),
            ])
            .env("RAYON_NUM_THREADS", threads)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", support::stderr(&o));
        assert!(out.with_extension("svg").exists());
        std::fs::read_to_string(out).unwrap()
    };
    let table = run("2");
    assert_eq!(table, run("1"));
    let lines: Vec<&str> = table.lines().collect();
    assert_eq!(
        lines[0],
        "payload_ratio,payload_mass_kg,f1_hz,f2_hz,f3_hz,f4_hz"
    );
    assert_eq!(lines.len(), 6);
    for (args, says) in [
        (vec!["sweep", ARM, "--design", "x.csv"], "--design"),
        (
            vec!["sweep", ARM, "--shard", "1/2", "--out", "y.csv"],
            "--shard",
        ),
    ] {
        let o = linkopt(&args);
        assert_eq!(o.status.code(), Some(1));
        assert!(
            support::stderr(&o).contains(says),
            "{}",
            support::stderr(&o)
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
