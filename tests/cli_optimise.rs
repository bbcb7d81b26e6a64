//! `linkopt optimise` and `check-gradients` run as a user would.

mod support;
use std::path::Path;
use support::*;

const FILES: [&str; 5] = [
    "profile.csv",
    "history.csv",
    "summary.json",
    "profile.svg",
    "profile.dxf",
];

fn optimise(problem: &Path, out: &Path, extra: &[&str]) -> std::process::Output {
    linkopt()
        .arg("optimise")
        .arg(problem)
        .arg("--out")
        .arg(out)
        .arg("--quiet")
        .args(extra)
        .output()
        .unwrap()
}

/// summary.json without the one field that depends on the clock.
fn summary_without_timing(dir: &Path) -> serde_json::Value {
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    v.as_object_mut().unwrap().remove("wall_time_s");
    v
}

#[test]
fn optimise_writes_the_five_result_files() {
    let out = scratch("files");
    let o = optimise(
        Path::new("problems/thesis-prob2-max-beam-f1.toml"),
        &out,
        &[],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in FILES {
        assert!(out.join(f).exists(), "{f} missing");
    }
    let s = summary_without_timing(&out);
    for key in [
        "status",
        "objective",
        "iterations",
        "evaluations",
        "kkt_error",
        "max_violation",
        "mass_kg",
        "beam_frequencies_hz",
        "system_frequencies_hz",
        "tip_deflection_m",
        "uniform",
    ] {
        assert!(s.get(key).is_some(), "summary lacks {key}");
    }
    assert_eq!(s["status"], "converged");
    for key in [
        "mass_kg",
        "beam_frequencies_hz",
        "system_frequencies_hz",
        "tip_deflection_m",
    ] {
        assert!(s["uniform"].get(key).is_some(), "uniform lacks {key}");
    }
    assert!((s["uniform"]["mass_kg"].as_f64().unwrap() - 0.159632).abs() < 1e-6);
    let raw: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert!(raw["wall_time_s"].as_f64().unwrap() > 0.0);
    // profile.csv: header and one row per element, readable by a CSV reader.
    let mut reader = csv::Reader::from_path(out.join("profile.csv")).unwrap();
    assert_eq!(
        reader.headers().unwrap().iter().collect::<Vec<_>>(),
        ["element", "x_start_m", "x_end_m", "design_m", "diameter_m"]
    );
    let rows: Vec<csv::StringRecord> = reader.records().map(|r| r.unwrap()).collect();
    assert_eq!(rows.len(), 20);
    let last_end: f64 = rows[19][2].parse().unwrap();
    assert!((last_end - 0.75).abs() < 1e-12);
    let history = std::fs::read_to_string(out.join("history.csv")).unwrap();
    assert!(
        history.starts_with("iteration,objective,max_violation,kkt_error,step_length,qp_status")
    );
    assert!(std::fs::read_to_string(out.join("profile.svg"))
        .unwrap()
        .contains("<svg"));
    let dxf = std::fs::read_to_string(out.join("profile.dxf")).unwrap();
    assert!(dxf.contains("LWPOLYLINE"));
    // The DXF reads back as one closed polyline spanning the link in millimetres.
    let drawing = dxf::Drawing::load_file(out.join("profile.dxf")).unwrap();
    let polys: Vec<_> = drawing
        .entities()
        .filter_map(|e| match &e.specific {
            dxf::entities::EntityType::LwPolyline(p) => Some(p.clone()),
            _ => None,
        })
        .collect();
    assert_eq!(polys.len(), 1);
    let xmax = polys[0].vertices.iter().map(|v| v.x).fold(0.0, f64::max);
    assert!((xmax - 750.0).abs() < 1e-9);
}

#[test]
fn same_input_same_bytes() {
    let (a, b) = (scratch("det-a"), scratch("det-b"));
    let p = Path::new("problems/thesis-prob3-max-system-f1.toml");
    assert!(optimise(p, &a, &[]).status.success());
    let o = linkopt()
        .arg("optimise")
        .arg(p)
        .arg("--out")
        .arg(&b)
        .arg("--quiet")
        .env("RAYON_NUM_THREADS", "1")
        .output()
        .unwrap();
    assert!(o.status.success());
    for f in ["profile.csv", "history.csv", "profile.svg", "profile.dxf"] {
        assert_eq!(
            std::fs::read(a.join(f)).unwrap(),
            std::fs::read(b.join(f)).unwrap(),
            "{f}"
        );
    }
    assert_eq!(summary_without_timing(&a), summary_without_timing(&b));
}

#[test]
fn elements_override_keeps_bounds_and_budget() {
    let out = scratch("elements");
    let o = optimise(
        Path::new("problems/thesis-prob1-min-tip-deflection.toml"),
        &out,
        &["--elements", "40"],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s = summary_without_timing(&out);
    assert_eq!(s["n_elements"], 40);
    assert!((s["mass_kg"].as_f64().unwrap() - 0.159632177).abs() < 1e-8);
    // A finer mesh of the same problem is at least as good.
    assert!(s["tip_deflection_m"].as_f64().unwrap() <= 2.6253e-3);
}

#[test]
fn a_failed_run_never_overwrites_a_good_result() {
    let dir = scratch("keep");
    let good = dir.join("result");
    let p = Path::new("problems/thesis-prob1-min-tip-deflection.toml");
    assert!(optimise(p, &good, &[]).status.success());
    let before: Vec<Vec<u8>> = FILES
        .iter()
        .map(|f| std::fs::read(good.join(f)).unwrap())
        .collect();
    // The same problem with an iteration limit of 2 cannot converge.
    let limited = dir.join("limited.toml");
    let text = std::fs::read_to_string(p).unwrap() + "\n[optimise.solver]\nmax_iterations = 2\n";
    std::fs::write(&limited, text).unwrap();
    let o = optimise(&limited, &good, &[]);
    // Exit code 4: not converged, the converged result kept.
    assert_eq!(
        o.status.code(),
        Some(4),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(String::from_utf8_lossy(&o.stderr).contains("max-iterations"));
    let after: Vec<Vec<u8>> = FILES
        .iter()
        .map(|f| std::fs::read(good.join(f)).unwrap())
        .collect();
    assert_eq!(before, after);
    // Into an empty directory the unconverged result is written, with its status, and
    // the exit code says it did not converge.
    let fresh = dir.join("fresh");
    let o = optimise(&limited, &fresh, &[]);
    assert_eq!(o.status.code(), Some(3));
    assert_eq!(summary_without_timing(&fresh)["status"], "max-iterations");
}

#[test]
fn bad_optimise_input_is_reported_with_file_and_field() {
    let dir = scratch("bad");
    let base = std::fs::read_to_string("problems/thesis-prob2-max-beam-f1.toml").unwrap();
    for (from, to, field, reason) in [
        (
            "lower_bound_ratio = 0.2",
            "lower_bound_ratio = 4.0",
            "optimise.lower_bound_ratio",
            "contradict",
        ),
        (
            "mass_factor = 1.0",
            "mass_factor = 20.0",
            "optimise.mass_factor",
            "infeasible mass budget",
        ),
        (
            "mass_factor = 1.0",
            "mass_factor = 0.01",
            "optimise.mass_factor",
            "infeasible mass budget",
        ),
        ("mode = 1", "mode = 0", "optimise.mode", "numbered from 1"),
        ("mode = 1", "mode = 99", "optimise.mode", "gives at most"),
        (
            "payload_ratio = 0.0",
            "payload_ratio = -1.0",
            "optimise.payload_ratio",
            "negative",
        ),
        (
            "objective = \"max-frequency\"",
            "objective = \"max-happiness\"",
            "unknown variant",
            "max-happiness",
        ),
        (
            "mass = \"equal\"",
            "mass = \"equal\"\ntolerance = 1e-3",
            "unknown field",
            "tolerance",
        ),
    ] {
        let file = dir.join("bad.toml");
        std::fs::write(&file, base.replace(from, to)).unwrap();
        let out = dir.join("out");
        let o = optimise(&file, &out, &[]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{to}: {err}");
        assert!(err.contains("bad.toml"), "{to}: {err}");
        assert!(err.contains(field), "{to}: {err}");
        assert!(err.contains(reason), "{to}: {err}");
        assert!(!err.contains("panicked"));
        assert!(!out.join("summary.json").exists());
    }
}

#[test]
fn check_gradients_reports_every_quantity() {
    let o = linkopt()
        .args(["check-gradients", "problems/thesis-3.6-uniform.toml"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8(o.stdout).unwrap();
    for q in [
        "mass_kg",
        "tip_deflection_m",
        "beam_frequency_1_hz",
        "system_frequency_4_hz",
        "beam_frequency_1_hz (hessian)",
        "compliance_j (hessian)",
        "system_f2_minus_f1_hz (hessian)",
        "worst:",
    ] {
        assert!(text.contains(q), "{text}");
    }
    let worst: f64 = text
        .lines()
        .last()
        .unwrap()
        .trim_start_matches("worst:")
        .trim()
        .parse()
        .unwrap();
    assert!(worst <= 1e-6, "{worst}");
}
