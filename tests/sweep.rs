//! Payload sweeps: the thesis' finding that a link optimised at a higher payload also
//! improves lower payloads, not the reverse; reproducible output whatever the thread count.

use linkopt::app::optimise::optimise;
use linkopt::app::sweep::{ratio_range, sweep};
use linkopt::spec::Problem;
use std::path::Path;
use std::process::Command;

fn problem(name: &str) -> Problem {
    Problem::from_path(Path::new(&format!("problems/{name}.toml"))).unwrap()
}

#[test]
fn optimised_at_a_higher_payload_helps_lower_payloads_not_the_reverse() {
    let ratios = ratio_range(0.0, 0.3, 0.05).unwrap();
    let p0 = problem("thesis-prob2-max-beam-f1");
    let p2 = problem("thesis-prob2-max-beam-f1-mu0.2");
    let at0 = optimise(&p0, None, &mut |_| {}).unwrap();
    let at2 = optimise(&p2, None, &mut |_| {}).unwrap();
    let uniform = sweep(&p0, &p0.link, &ratios).unwrap();
    let opt0 = sweep(&p0, &at0.link, &ratios).unwrap();
    let opt2 = sweep(&p2, &at2.link, &ratios).unwrap();
    let f1 = |r: &linkopt::app::analyse::CaseReport| r.beam_frequencies_hz[0];
    for i in 0..ratios.len() {
        // The µ = 0.2 design beats the uniform link at every payload of the range.
        assert!(f1(&opt2[i]) > f1(&uniform[i]), "µ = {}", ratios[i]);
    }
    // The µ = 0 design wins only without payload and falls below the uniform link at
    // µ = 0.2 (thesis section 3.7.5.1).
    assert!(f1(&opt0[0]) > f1(&opt2[0]));
    assert!(
        f1(&opt0[4]) < f1(&uniform[4]),
        "{} vs {}",
        f1(&opt0[4]),
        f1(&uniform[4])
    );
    // At its own payload each design matches its optimisation.
    assert!((f1(&opt2[4]) / at2.report.beam_frequencies_hz[0] - 1.0).abs() < 1e-12);
}

#[test]
fn sweep_files_do_not_depend_on_the_thread_count() {
    let run = |threads: &str| {
        let o = Command::new(env!("CARGO_BIN_EXE_linkopt"))
            .args([
                "sweep",
                "problems/thesis-3.6-uniform.toml",
                "--payload-ratios",
                "0:0.5:0.02",
            ])
            .env("RAYON_NUM_THREADS", threads)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        o.stdout
    };
    let one = run("1");
    assert_eq!(one, run("2"));
    assert_eq!(one, run("4"));
    let text = String::from_utf8(one).unwrap();
    assert_eq!(text.lines().count(), 27);
    assert!(text.starts_with("payload_ratio,payload_mass_kg,beam_f1_hz"));
}

#[test]
fn sweep_reads_back_an_exported_profile() {
    let o = Command::new(env!("CARGO_BIN_EXE_linkopt"))
        .args([
            "sweep",
            "problems/thesis-prob2-max-beam-f1.toml",
            "--design",
            "results/thesis-prob2-max-beam-f1/profile.csv",
            "--payload-ratios",
            "0:0:1",
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8(o.stdout).unwrap();
    let f1: f64 = text
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .nth(2)
        .unwrap()
        .parse()
        .unwrap();
    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string("results/thesis-prob2-max-beam-f1/summary.json").unwrap(),
    )
    .unwrap();
    let expected = summary["beam_frequencies_hz"][0].as_f64().unwrap();
    assert!((f1 / expected - 1.0).abs() < 1e-10, "{f1} vs {expected}");
}

#[test]
fn bad_ranges_are_errors() {
    assert!(ratio_range(0.0, 1.0, 0.0).is_err());
    assert!(ratio_range(0.5, 0.1, 0.1).is_err());
    assert!(ratio_range(-0.1, 0.1, 0.1).is_err());
    assert!(ratio_range(0.0, f64::NAN, 0.1).is_err());
    assert_eq!(ratio_range(0.0, 0.2, 0.1).unwrap().len(), 3);
}

#[test]
fn several_designs_are_swept_into_one_table_and_one_plot() {
    let dir = std::env::temp_dir().join(format!("linkopt-sweep-designs-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let out = dir.join("curves.csv");
    let designs = [
        "results/thesis-prob2-max-beam-f1/profile.csv",
        "results/thesis-prob2-max-beam-f1-mu0.2/profile.csv",
    ];
    let run = |threads: &str| {
        let o = Command::new(env!("CARGO_BIN_EXE_linkopt"))
            .args([
                "sweep",
                "problems/thesis-prob2-max-beam-f1.toml",
                "--payload-ratios",
                "0:0.2:0.05",
            ])
            .args(["--design", designs[0], "--design", designs[1], "--out"])
            .arg(&out)
            .env("RAYON_NUM_THREADS", threads)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        (
            std::fs::read(&out).unwrap(),
            std::fs::read(out.with_extension("svg")).unwrap(),
        )
    };
    let (csv, svg) = run("1");
    assert_eq!((csv.clone(), svg.clone()), run("2"));
    let text = String::from_utf8(csv).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert!(lines[0].ends_with(",design"), "{}", lines[0]);
    // Five payload cases per design, in the order given; the table holds the designs only.
    assert_eq!(lines.len(), 1 + 2 * 5);
    assert!(lines[1].ends_with(designs[0]) && lines[6].ends_with(designs[1]));
    // The µ = 0 row of the first design is its optimum (Prob-II, 49.81 Hz).
    let f1: f64 = lines[1].split(',').nth(2).unwrap().parse().unwrap();
    assert!((f1 - 49.8103).abs() < 1e-3, "{f1}");
    // The plot overlays the uniform link and both designs, one panel per mode.
    let svg = String::from_utf8(svg).unwrap();
    assert!(svg.starts_with("<svg"));
    for label in [
        "uniform",
        "thesis-prob2-max-beam-f1",
        "thesis-prob2-max-beam-f1-mu0.2",
        "beam f4 (Hz)",
    ] {
        assert!(svg.contains(label), "{label}");
    }
}
