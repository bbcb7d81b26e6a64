//! The link commands on arm files: `analyse` reports an arm's frequencies in every
//! configuration, `optimise` runs its design program and writes what `linkopt arm` writes,
//! and the commands that take a single link's file so far say so.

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
            ],
            "--starts",
        ),
        (vec!["analyse", ARM, "--elements", "10"], "--elements"),
        (vec!["sweep", ARM], "an arm file"),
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
