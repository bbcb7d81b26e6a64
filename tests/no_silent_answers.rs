//! Inputs that once gave a wrong answer with exit 0: a payload the optimisation ignored, an
//! arm whose failed optimisation replaced a converged result, spatial sections whose
//! stiffness overflowed to 0 Hz, directions with extra components, and a compliance
//! refused for the sign of its load.

mod support;
use std::path::{Path, PathBuf};
use support::*;

/// A shipped problem with `from` replaced by `to`, written to `dir/name`.
fn variant(dir: &Path, name: &str, problem: &str, edits: &[(&str, &str)]) -> PathBuf {
    let mut text = std::fs::read_to_string(format!("problems/{problem}.toml")).unwrap();
    for (from, to) in edits {
        assert!(text.contains(from), "{problem} has no `{from}`");
        text = text.replacen(from, to, 1);
    }
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(dir.join("summary.json")).unwrap()).unwrap()
}

fn case_ratios(summary: &serde_json::Value) -> Vec<f64> {
    summary["cases"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["payload_ratio"].as_f64().unwrap())
        .collect()
}

#[test]
fn an_optimisation_is_for_the_payloads_the_file_states() {
    let dir = scratch("payload");
    // Prob-II (max beam f1) with a [payload] section and no payload in [optimise].
    let with_payload = variant(
        &dir,
        "payload.toml",
        "thesis-prob2-max-beam-f1",
        &[
            ("[optimise]", "[payload]\nratios = [0.0, 0.2]\n\n[optimise]"),
            ("payload_ratio = 0.0\n", ""),
        ],
    );
    let out = dir.join("a");
    let o = run(&["optimise", s(&with_payload), "--quiet", "--out", s(&out)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let got = summary(&out);
    assert_eq!(case_ratios(&got), vec![0.0, 0.2]);
    // Its worst case is the µ = 0.2 optimum of the thesis (µ = 0.2 lowers f1).
    let reference = run(&[
        "optimise",
        "problems/thesis-prob2-max-beam-f1-mu0.2.toml",
        "--quiet",
        "--out",
        s(&dir.join("ref")),
    ]);
    assert!(reference.status.success(), "{}", stderr(&reference));
    let r = summary(&dir.join("ref"));
    let (a, b) = (
        got["objective"].as_f64().unwrap(),
        r["objective"].as_f64().unwrap(),
    );
    assert!((a - b).abs() <= 1e-6 * b.abs(), "{a} against {b}");

    // Payloads in kilograms: the same cases as ratios of the link's mass.
    let mass = r["mass_budget_kg"].as_f64().unwrap();
    let kg = variant(
        &dir,
        "kg.toml",
        "thesis-prob2-max-beam-f1",
        &[
            (
                "[optimise]",
                &format!("[optimise]\npayload_masses_kg = [0.0, {}]", 0.2 * mass),
            ),
            ("payload_ratio = 0.0\n", ""),
        ],
    );
    let out = dir.join("kg");
    let o = run(&["optimise", s(&kg), "--quiet", "--out", s(&out)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let ratios = case_ratios(&summary(&out));
    assert_eq!(ratios.len(), 2);
    assert!((ratios[1] - 0.2).abs() < 1e-3, "{ratios:?}");
    let range = variant(
        &dir,
        "range.toml",
        "thesis-prob2-max-beam-f1",
        &[
            (
                "[optimise]",
                "[optimise]\npayload_range_kg = { from = 0.0, to = 2.0, samples = 5 }",
            ),
            ("payload_ratio = 0.0\n", ""),
        ],
    );
    let out = dir.join("range");
    let o = run(&["optimise", s(&range), "--quiet", "--out", s(&out)]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(case_ratios(&summary(&out)).len(), 5);
    // Two forms at once are refused by field.
    let both = variant(
        &dir,
        "both.toml",
        "thesis-prob2-max-beam-f1",
        &[
            (
                "[optimise]",
                "[optimise]\npayload_masses_kg = [1.0]\npayload_ratios = [0.1]",
            ),
            ("payload_ratio = 0.0\n", ""),
        ],
    );
    let o = run(&["optimise", s(&both), "--quiet", "--out", s(&dir.join("x"))]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("payload_masses_kg"), "{}", stderr(&o));
}

#[test]
fn a_failed_arm_optimisation_exits_3_and_never_replaces_a_converged_set() {
    let dir = scratch("arm");
    let out = dir.join("arm");
    let o = run(&[
        "arm",
        "problems/two-link-arm-deflection-limit.toml",
        "--out",
        s(&out),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let before = std::fs::read(out.join("design.csv")).unwrap();
    // A frequency floor no design within the bounds reaches.
    let infeasible = variant(
        &dir,
        "floor.toml",
        "two-link-arm-deflection-limit",
        &[("min_f1_hz = 1.278", "min_f1_hz = 50.0")],
    );
    let o = run(&["arm", s(&infeasible), "--out", s(&out)]);
    assert_eq!(o.status.code(), Some(4), "{}", stderr(&o));
    assert!(stderr(&o).contains("kept"), "{}", stderr(&o));
    assert_eq!(std::fs::read(out.join("design.csv")).unwrap(), before);
    let fresh = dir.join("fresh");
    let o = run(&["arm", s(&infeasible), "--out", s(&fresh)]);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    assert_eq!(summary(&fresh)["optimised"]["status"], "infeasible");
    // A mass budget the size bounds cannot reach is refused before the run, by field.
    let heavy = variant(
        &dir,
        "heavy.toml",
        "two-link-arm-square-20mm",
        &[("mass_factor = 1.0", "mass_factor = 100.0")],
    );
    let o = run(&["arm", s(&heavy), "--out", s(&dir.join("heavy"))]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.contains("arm.optimise.mass_factor") && err.contains("3.0000"),
        "{err}"
    );
    assert!(!dir.join("heavy").exists());
}

#[test]
fn spatial_values_that_overflow_and_vectors_of_the_wrong_length_are_refused_by_field() {
    let dir = scratch("spatial");
    for (name, from, to, field) in [
        (
            "torsion",
            "torsion_m4 = 2.9367e-5",
            "torsion_m4 = 1e300",
            "spatial_arm.links[0].section.torsion_m4",
        ),
        (
            "area",
            "area_m2 = 4.48e-3",
            "area_m2 = 1e300",
            "spatial_arm.links[0].section.area_m2",
        ),
        (
            "direction",
            "direction = [1.0, 0.0, 0.0]",
            "direction = [1.0, 0.0, 0.0, 77.0]",
            "spatial_arm.links[0].direction",
        ),
        (
            "axis",
            "axis = [0.0, 1.0, 0.0]",
            "axis = [0.0, 1.0, 0.0, 5.0, 6.0]",
            "spatial_arm.joints[0].axis",
        ),
    ] {
        let file = variant(
            &dir,
            &format!("{name}.toml"),
            "rrr-spatial-arm",
            &[(from, to)],
        );
        let out = dir.join(name);
        let o = run(&["arm", s(&file), "--out", s(&out)]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{name}: {err}");
        assert!(
            err.contains(field),
            "{name}: `{err}` does not name `{field}`"
        );
        assert!(!out.exists(), "{name}");
    }
    // So are an elastic modulus and a density of 1e300 (a field-less eigensolver failure
    // before).
    for (name, from, to, field) in [
        (
            "modulus",
            "youngs_modulus_pa = 69.0e9",
            "youngs_modulus_pa = 1e300",
            "spatial_arm.links[0].material.youngs_modulus_pa",
        ),
        (
            "density",
            "density_kg_m3 = 2710.0",
            "density_kg_m3 = 1e300",
            "spatial_arm.links[0].material.density_kg_m3",
        ),
    ] {
        let file = variant(
            &dir,
            &format!("{name}.toml"),
            "rrr-spatial-arm",
            &[(from, to)],
        );
        let o = run(&["arm", s(&file), "--out", s(&dir.join(name))]);
        assert_eq!(o.status.code(), Some(1), "{name}: {}", stderr(&o));
        assert!(stderr(&o).contains(field), "{name}: {}", stderr(&o));
    }
    // A large but computable value still gives an answer.
    let file = variant(
        &dir,
        "big.toml",
        "rrr-spatial-arm",
        &[("torsion_m4 = 2.9367e-5", "torsion_m4 = 1e100")],
    );
    let o = run(&["arm", s(&file), "--out", s(&dir.join("big"))]);
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn a_negative_load_is_accepted_where_the_compliance_is_optimised() {
    let dir = scratch("force");
    let file = variant(
        &dir,
        "pull.toml",
        "openmdao-beam-50",
        &[("tip_force_n = 1.0", "tip_force_n = -1.0")],
    );
    let out = dir.join("pull");
    let o = run(&["optimise", s(&file), "--quiet", "--out", s(&out)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let pulled = summary(&out)["objective"].as_f64().unwrap();
    let o = run(&[
        "optimise",
        "problems/openmdao-beam-50.toml",
        "--quiet",
        "--out",
        s(&dir.join("push")),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let pushed = summary(&dir.join("push"))["objective"].as_f64().unwrap();
    assert!(
        (pulled - pushed).abs() <= 1e-9 * pushed.abs(),
        "{pulled} against {pushed}"
    );
    // A zero load has no compliance to minimise.
    let zero = variant(
        &dir,
        "zero.toml",
        "openmdao-beam-50",
        &[("tip_force_n = 1.0", "tip_force_n = 0.0")],
    );
    let o = run(&["optimise", s(&zero), "--quiet", "--out", s(&dir.join("z"))]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("analysis.tip_force_n"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn messages_name_the_field_that_is_out_of_range() {
    let dir = scratch("messages");
    let cases: Vec<(Vec<&str>, PathBuf, &str)> = vec![
        (
            vec!["analyse"],
            variant(
                &dir,
                "hub.toml",
                "thesis-3.6-sine-torque",
                &[("radius_m = 0.015", "radius_m = 1e300")],
            ),
            "hub.radius_m",
        ),
        (
            vec!["analyse"],
            variant(
                &dir,
                "density.toml",
                "thesis-3.6-sine-torque",
                &[("density_kg_m3 = 2710.0", "density_kg_m3 = 1e-300")],
            ),
            "link.material.density_kg_m3",
        ),
        (
            vec!["optimise", "--out", "/nonexistent/never-written"],
            variant(
                &dir,
                "f99.toml",
                "payload-range-max-min-f1",
                &[("maximise = \"beam_f1_hz\"", "maximise = \"beam_f99_hz\"")],
            ),
            "optimise.maximise",
        ),
        (
            vec!["arm", "--out", "/nonexistent/never-written"],
            variant(
                &dir,
                "payload.toml",
                "two-link-arm-deflection-limit",
                &[("mass_kg = 5.0", "mass_kg = 1e300")],
            ),
            "arm.payload.mass_kg",
        ),
        (
            vec!["arm", "--out", "/nonexistent/never-written"],
            variant(
                &dir,
                "elements.toml",
                "two-link-arm-deflection-limit",
                &[("elements = 50", "elements = 10000000")],
            ),
            "arm.links[0].elements",
        ),
        (
            vec!["arm", "--out", "/nonexistent/never-written"],
            variant(
                &dir,
                "amplitude.toml",
                "rigid-flexible-double-link",
                &[("amplitude_nm = 0.5", "amplitude_nm = 1e300")],
            ),
            "arm.simulation.torque.amplitude_nm",
        ),
    ];
    for (args, file, field) in cases {
        let mut all = vec![args[0], s(&file)];
        all.extend(&args[1..]);
        let o = run(&all);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{field}: {err}");
        assert!(err.contains(field), "`{err}` does not name `{field}`");
        assert!(!err.contains("numerical failure"), "{err}");
    }
    // A profile value no section can have.
    let profile = dir.join("profile.csv");
    let text =
        std::fs::read_to_string("results/thesis-prob1-min-tip-deflection/profile.csv").unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let header: Vec<&str> = lines[0].split(',').collect();
    let column = header.iter().position(|h| *h == "design_m").unwrap();
    let mut row: Vec<String> = lines[3].split(',').map(str::to_string).collect();
    row[column] = "1e300".into();
    lines[3] = row.join(",");
    std::fs::write(&profile, lines.join("\n") + "\n").unwrap();
    let o = run(&[
        "sweep",
        "problems/thesis-prob1-min-tip-deflection.toml",
        "--design",
        s(&profile),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("profile.csv") && stderr(&o).contains("design_m[2]"),
        "{}",
        stderr(&o)
    );
    // Command-line arguments named as typed.
    let o = run(&["bench", "--scaling", "0"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("--scaling"), "{}", stderr(&o));
    let o = run(&[
        "optimise",
        "problems/thesis-prob1-min-tip-deflection.toml",
        "--starts",
        "2",
        "--shard",
        "2/3",
        "--out",
        s(&dir.join("never")),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("at most 2 shards"), "{}", stderr(&o));
}

#[test]
fn bounds_that_leave_no_freedom_end_converged_at_the_only_design() {
    let dir = scratch("tight-bounds");
    // Diameter bounds 1e-9 apart around the uniform link: the uniform design is the
    // optimum, and the run must say so (it ended `line-search-failed`, exit 3).
    for problem in ["thesis-prob2-max-beam-f1", "thesis-3.7.5-max-bandwidth"] {
        let tight = variant(
            &dir,
            &format!("{problem}.toml"),
            problem,
            &[
                (
                    "lower_bound_ratio = 0.2",
                    "lower_bound_ratio = 0.9999999995",
                ),
                (
                    "upper_bound_ratio = 3.0",
                    "upper_bound_ratio = 1.0000000005",
                ),
            ],
        );
        let out = dir.join(problem);
        let o = run(&["optimise", s(&tight), "--quiet", "--out", s(&out)]);
        assert!(o.status.success(), "{problem}: {}", stderr(&o));
        let got = summary(&out);
        assert_eq!(got["status"], "converged", "{problem}");
        let ratio = got["objective_ratio"].as_f64().unwrap();
        assert!((ratio - 1.0).abs() < 1e-8, "{problem}: {ratio}");
    }
}
