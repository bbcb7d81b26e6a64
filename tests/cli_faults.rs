//! The command line under bad input and odd output paths: a clear error naming the file,
//! field or flag, a documented exit code, and nothing written that should not be.

mod support;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use support::*;

/// A shipped problem with some text replaced, written to `dir/name`.
fn variant(dir: &Path, name: &str, problem: &str, from: &str, to: &str) -> PathBuf {
    let text = std::fs::read_to_string(format!("problems/{problem}.toml")).unwrap();
    assert!(text.contains(from), "{problem} has no `{from}`");
    let path = dir.join(name);
    std::fs::write(&path, text.replace(from, to)).unwrap();
    path
}

fn assert_error(o: &Output, code: i32, parts: &[&str]) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(code), "{err}");
    for p in parts {
        assert!(err.contains(p), "`{err}` does not mention `{p}`");
    }
    assert!(!err.contains("panicked"), "{err}");
    assert!(!err.contains("<input>"), "{err}");
}

#[test]
fn check_gradients_refuses_bad_steps_and_spreads() {
    let f = "problems/thesis-3.6-uniform.toml";
    for (flag, value) in [
        ("--step", "0"),
        ("--step", "-1e-6"),
        ("--step", "nan"),
        ("--step", "0.5"),
        ("--spread", "1"),
        ("--spread", "-0.1"),
        ("--spread", "inf"),
    ] {
        let o = run(&["check-gradients", f, &format!("{flag}={value}")]);
        assert_error(&o, 1, &[flag]);
        assert!(o.stdout.is_empty(), "{flag} {value}: printed a table");
    }
}

#[test]
fn a_gradient_check_that_fails_exits_5() {
    // A step of 10 % leaves a truncation error far above the 1e-6 the check allows.
    let o = run(&[
        "check-gradients",
        "problems/thesis-3.6-uniform.toml",
        "--step",
        "0.1",
    ]);
    assert_eq!(o.status.code(), Some(5), "{}", stderr(&o));
}

#[test]
fn a_profile_must_match_the_link_it_is_analysed_on() {
    let dir = scratch("profile");
    let out = dir.join("opt");
    let p = "problems/thesis-prob2-max-beam-f1.toml";
    let o = run(&["optimise", p, "--quiet", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(out.join("profile.csv")).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    // Four of the twenty rows.
    let short = dir.join("short.csv");
    std::fs::write(&short, lines[..5].join("\n") + "\n").unwrap();
    let o = run(&["sweep", p, "--design", short.to_str().unwrap()]);
    assert_error(&o, 1, &["short.csv", "4 elements", "20"]);
    // The element boundaries doubled (a link of twice the length).
    let mut doubled = vec![lines[0].to_string()];
    for l in &lines[1..] {
        let c: Vec<&str> = l.split(',').collect();
        let x0: f64 = c[1].parse().unwrap();
        let x1: f64 = c[2].parse().unwrap();
        doubled.push(format!(
            "{},{},{},{},{}",
            c[0],
            2.0 * x0,
            2.0 * x1,
            c[3],
            c[4]
        ));
    }
    let long = dir.join("long.csv");
    std::fs::write(&long, doubled.join("\n") + "\n").unwrap();
    let o = run(&["sweep", p, "--design", long.to_str().unwrap()]);
    assert_error(&o, 1, &["long.csv", "x_end_m (row 1)", "another mesh"]);
    // The profile as written is accepted, and reproduces the optimum.
    let o = run(&[
        "sweep",
        p,
        "--design",
        out.join("profile.csv").to_str().unwrap(),
        "--payload-ratios",
        "0:0:1",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("4.98103"));
}

#[test]
fn a_zero_tip_force_is_refused_where_a_tip_deflection_is_optimised_or_limited() {
    let dir = scratch("force");
    for (problem, extra) in [
        ("thesis-prob1-min-tip-deflection", ""),
        (
            "thesis-prob2-max-beam-f1",
            "\ntip_deflection_limit_ratio = 1.0",
        ),
    ] {
        let text = std::fs::read_to_string(format!("problems/{problem}.toml")).unwrap();
        let text = text
            .replace("tip_force_n = 1.0", "tip_force_n = 0.0")
            .replace(
                "upper_bound_ratio = 3.0",
                &format!("upper_bound_ratio = 3.0{extra}"),
            );
        let file = dir.join(format!("{problem}.toml"));
        std::fs::write(&file, text).unwrap();
        let out = dir.join(problem);
        let o = run(&[
            "optimise",
            file.to_str().unwrap(),
            "--quiet",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_error(&o, 1, &["analysis.tip_force_n", "positive"]);
        assert!(!out.exists(), "{problem}: wrote {out:?}");
    }
}

#[test]
fn the_validator_and_the_eigensolver_agree_on_mode_counts() {
    let dir = scratch("modes");
    for n in [3usize, 20] {
        let ok = variant(
            &dir,
            &format!("all{n}.toml"),
            "thesis-3.6-uniform",
            "modes = 4",
            &format!("modes = {}", 2 * n),
        );
        let ok_text = std::fs::read_to_string(&ok)
            .unwrap()
            .replace("elements = 20", &format!("elements = {n}"));
        std::fs::write(&ok, ok_text).unwrap();
        let o = run(&["analyse", ok.to_str().unwrap()]);
        assert!(o.status.success(), "n = {n}: {}", stderr(&o));
        let too_many = std::fs::read_to_string(&ok).unwrap().replace(
            &format!("modes = {}", 2 * n),
            &format!("modes = {}", 2 * n + 1),
        );
        let bad = dir.join(format!("over{n}.toml"));
        std::fs::write(&bad, too_many).unwrap();
        assert_error(
            &run(&["analyse", bad.to_str().unwrap()]),
            1,
            &["analysis.modes"],
        );
    }
    // The mode a max-frequency objective tracks needs its neighbours too.
    let f = variant(
        &dir,
        "track.toml",
        "thesis-prob2-max-beam-f1",
        "mode = 1",
        "mode = 41\ntrack_mode = true",
    );
    assert_error(
        &run(&[
            "optimise",
            f.to_str().unwrap(),
            "--out",
            dir.join("o").to_str().unwrap(),
        ]),
        1,
        &["optimise.mode", "track_mode"],
    );
}

#[test]
fn heavy_payloads_are_analysed() {
    let dir = scratch("heavy");
    let f = variant(
        &dir,
        "heavy.toml",
        "thesis-3.6-uniform",
        "ratios = [0.0, 0.05, 0.2]",
        "ratios = [1e4, 1e5, 1e6]",
    );
    let o = run(&["analyse", f.to_str().unwrap(), "--elements", "200"]);
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn values_beyond_double_precision_are_reported_at_their_field() {
    let dir = scratch("range");
    let f = variant(
        &dir,
        "big.toml",
        "thesis-3.6-uniform",
        "diameter_m = 0.010",
        "diameter_m = 1e200",
    );
    assert_error(
        &run(&["analyse", f.to_str().unwrap()]),
        1,
        &["big.toml", "link.section.diameter_m", "1e200"],
    );
    let f = variant(
        &dir,
        "tiny.toml",
        "thesis-3.6-uniform",
        "diameter_m = 0.010",
        "diameter_m = 1e-90",
    );
    assert_error(
        &run(&["analyse", f.to_str().unwrap()]),
        1,
        &["link.section.diameter_m"],
    );
    // A payload of 1e308 kg is 6e308 times the link: its ratio overflows.
    let f = variant(
        &dir,
        "pay.toml",
        "thesis-3.6-uniform",
        "ratios = [0.0, 0.05, 0.2]",
        "masses_kg = [1.0, 1e308]",
    );
    let o = run(&["analyse", f.to_str().unwrap()]);
    assert_error(&o, 1, &["payload.masses_kg[1]", "double precision"]);
    assert!(!stderr(&o).contains("NaN"), "{}", stderr(&o));
}

#[test]
fn models_too_large_for_the_machine_are_refused_before_allocating() {
    let dir = scratch("large");
    for n in ["10_000_000", "9223372036854775807"] {
        let f = variant(
            &dir,
            "large.toml",
            "thesis-3.6-uniform",
            "elements = 20",
            &format!("elements = {n}"),
        );
        let t = std::time::Instant::now();
        assert_error(
            &run(&["analyse", f.to_str().unwrap()]),
            1,
            &["link.elements", "would need about"],
        );
        assert!(t.elapsed().as_secs() < 10);
    }
    let o = run(&[
        "analyse",
        "problems/thesis-3.6-uniform.toml",
        "--elements",
        "100000000",
    ]);
    assert_error(&o, 1, &["argument --elements", "would need about"]);
    let o = run(&[
        "analyse",
        "problems/thesis-3.6-uniform.toml",
        "--elements",
        "0",
    ]);
    assert_error(&o, 1, &["argument --elements", "at least 1"]);
    assert!(!stderr(&o).contains("field"), "{}", stderr(&o));
}

#[test]
fn outputs_are_written_through_special_files_and_never_over_the_input() {
    let dir = scratch("outputs");
    let problem = dir.join("p.toml");
    std::fs::copy("problems/thesis-3.6-uniform.toml", &problem).unwrap();
    let p = problem.to_str().unwrap();
    // The input itself, directly and through a link.
    let before = std::fs::read(&problem).unwrap();
    assert_error(&run(&["analyse", p, "--json", p]), 1, &["--json", "input"]);
    let link = dir.join("alias.toml");
    std::os::unix::fs::symlink(&problem, &link).unwrap();
    assert_error(
        &run(&["analyse", p, "--json", link.to_str().unwrap()]),
        1,
        &["input"],
    );
    assert_eq!(std::fs::read(&problem).unwrap(), before);
    // A symlink to a regular file: the target is replaced, the link stays.
    let real = dir.join("real.json");
    std::fs::write(&real, "old").unwrap();
    let json_link = dir.join("out.json");
    std::os::unix::fs::symlink(&real, &json_link).unwrap();
    assert!(run(&["analyse", p, "--json", json_link.to_str().unwrap()])
        .status
        .success());
    assert!(std::fs::symlink_metadata(&json_link)
        .unwrap()
        .file_type()
        .is_symlink());
    assert!(std::fs::read_to_string(&real)
        .unwrap()
        .contains("beam_frequencies_hz"));
    // Standard output.
    let o = run(&["analyse", p, "--json", "-"]);
    assert!(o.status.success());
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v.as_array().unwrap().len(), 3);
    // A device is written through: /dev/full reports its error and stays a device.
    let o = run(&["analyse", p, "--json", "/dev/full"]);
    assert_error(&o, 1, &["/dev/full"]);
    use std::os::unix::fs::FileTypeExt;
    assert!(std::fs::symlink_metadata("/dev/full")
        .unwrap()
        .file_type()
        .is_char_device());
    // A FIFO is written through and stays a FIFO.
    let fifo = dir.join("fifo");
    assert!(Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap()
        .success());
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || std::fs::read_to_string(fifo).unwrap())
    };
    let o = run(&[
        "sweep",
        p,
        "--payload-ratios",
        "0:0.1:0.1",
        "--out",
        fifo.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = reader.join().unwrap();
    assert!(text.starts_with("payload_ratio,"), "{text}");
    assert!(std::fs::symlink_metadata(&fifo)
        .unwrap()
        .file_type()
        .is_fifo());
    // A directory is not a file.
    assert_error(
        &run(&["analyse", p, "--json", dir.to_str().unwrap()]),
        1,
        &["directory"],
    );
}

#[test]
fn bench_checks_its_arguments_before_timing_and_runs_anywhere() {
    assert_error(&run(&["bench", "--repeat", "0"]), 1, &["--repeat"]);
    let o = run(&["bench", "problems/no-such.toml", "--repeat", "1"]);
    assert_error(&o, 1, &["no-such.toml"]);
    assert!(o.stdout.is_empty(), "timed before checking");
    // From a directory without problems/: the shipped problems are built in.
    let dir = scratch("bench");
    let o = linkopt()
        .current_dir(&dir)
        .args(["bench", "--repeat", "1", "--scaling", "20"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("thesis-prob3-max-system-f1"), "{text}");
    assert_eq!(
        text.matches("thesis-prob2-max-beam-f1 ").count(),
        2,
        "{text}"
    );
}

#[test]
fn a_start_design_outside_the_bounds_is_projected_and_said_so() {
    let dir = scratch("start");
    let start: Vec<String> = (0..20)
        .map(|e| if e < 2 { "0.001".into() } else { "0.01".into() })
        .collect();
    let f = variant(
        &dir,
        "start.toml",
        "thesis-prob1-min-tip-deflection",
        "upper_bound_ratio = 3.0",
        &format!("upper_bound_ratio = 3.0\nstart_m = [{}]", start.join(", ")),
    );
    let out = dir.join("o");
    let o = run(&[
        "optimise",
        f.to_str().unwrap(),
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("element(s) 1, 2"), "{}", stderr(&o));
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["start_projected_elements"], serde_json::json!([1, 2]));
}

#[test]
fn messages_name_each_thing_once_and_as_written() {
    let dir = scratch("messages");
    // The file named once, not repeated by a context line.
    let f = variant(
        &dir,
        "m.toml",
        "thesis-prob2-max-beam-f1",
        "mass_factor = 1.0",
        "mass_factor = -1.0",
    );
    let o = run(&[
        "optimise",
        f.to_str().unwrap(),
        "--out",
        dir.join("o").to_str().unwrap(),
    ]);
    assert_error(&o, 1, &["optimise.mass_factor"]);
    assert_eq!(stderr(&o).matches("m.toml").count(), 1, "{}", stderr(&o));
    // A conflict of bounds given in metres names the fields given.
    let f = variant(
        &dir,
        "b.toml",
        "thesis-prob2-max-beam-f1",
        "lower_bound_ratio = 0.2\nupper_bound_ratio = 3.0",
        "lower_bound_m = 0.02\nupper_bound_m = 0.01",
    );
    let o = run(&[
        "optimise",
        f.to_str().unwrap(),
        "--out",
        dir.join("o").to_str().unwrap(),
    ]);
    assert_error(&o, 1, &["optimise.lower_bound_m", "optimise.upper_bound_m"]);
    assert!(!stderr(&o).contains("lower_bound_ratio"), "{}", stderr(&o));
    // A per-element list is named as a list.
    let list: Vec<&str> = (0..20)
        .map(|e| if e == 19 { "-0.01" } else { "0.01" })
        .collect();
    let f = variant(
        &dir,
        "d.toml",
        "thesis-3.6-uniform",
        "diameter_m = 0.010",
        &format!("diameters_m = [{}]", list.join(", ")),
    );
    assert_error(
        &run(&["analyse", f.to_str().unwrap()]),
        1,
        &["link.section.diameters_m[19]"],
    );
    // An unknown key in [link.section] is shown at its own line.
    let f = variant(
        &dir,
        "k.toml",
        "thesis-3.6-uniform",
        "diameter_m = 0.010",
        "diameter_m = 0.010\ndiamter = 1.0",
    );
    let o = run(&["analyse", f.to_str().unwrap()]);
    assert_error(&o, 1, &["unknown field", "diamter"]);
    assert!(
        stderr(&o).contains("diamter = 1.0"),
        "caret not at the key: {}",
        stderr(&o)
    );
    // A key of another section kind.
    let f = variant(
        &dir,
        "w.toml",
        "thesis-3.6-uniform",
        "diameter_m = 0.010",
        "diameter_m = 0.010\nwidth_m = 0.01",
    );
    assert_error(
        &run(&["analyse", f.to_str().unwrap()]),
        1,
        &["link.section.width_m", "solid-circular"],
    );
    // A tube whose outer diameter does not exceed its wall says why.
    let f = variant(
        &dir,
        "h.toml",
        "thesis-3.6-uniform",
        "kind = \"solid-circular\"\ndiameter_m = 0.010",
        "kind = \"hollow-circular\"\nouter_diameter_m = 0.002\nwall_thickness_m = 0.001",
    );
    assert_error(
        &run(&["analyse", f.to_str().unwrap()]),
        1,
        &["link.section.outer_diameter_m", "twice its wall thickness"],
    );
    // The shear modulus no element uses is said to be unused.
    let f = variant(
        &dir,
        "g.toml",
        "thesis-3.6-uniform",
        "density_kg_m3 = 2710.0",
        "density_kg_m3 = 2710.0\nshear_modulus_pa = 26.2e9",
    );
    let o = run(&["analyse", f.to_str().unwrap()]);
    assert!(o.status.success());
    assert!(
        stderr(&o).contains("warning") && stderr(&o).contains("shear_modulus_pa"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn a_usage_error_exits_2() {
    let o = run(&["analyse"]);
    assert_eq!(o.status.code(), Some(2));
    let o = run(&[
        "optimise",
        "problems/thesis-prob2-max-beam-f1.toml",
        "--elements",
        "x",
        "--out",
        "y",
    ]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn progress_is_shown_on_a_terminal_only() {
    let dir = scratch("progress");
    let p = "problems/thesis-prob2-max-beam-f1.toml";
    // Standard error is a pipe here: nothing but results on stdout, nothing on stderr.
    let o = run(&[
        "optimise",
        p,
        "--elements",
        "200",
        "--out",
        dir.join("pipe").to_str().unwrap(),
    ]);
    assert!(o.status.success());
    assert!(o.stderr.is_empty(), "{}", stderr(&o));
    // Under a pseudo-terminal (util-linux `script`) the iterations are shown.
    let command = format!(
        "{} optimise {p} --elements 200 --out {}",
        env!("CARGO_BIN_EXE_linkopt"),
        dir.join("tty").display()
    );
    let o = Command::new("script")
        .args(["-qec", &command, "/dev/null"])
        .output()
        .expect("util-linux `script` runs the command under a pseudo-terminal");
    assert!(o.status.success(), "{}", stderr(&o));
    let screen = String::from_utf8_lossy(&o.stdout);
    assert!(screen.contains("optimising: iteration"), "{screen}");
    assert!(screen.contains("kkt"), "{screen}");
}
