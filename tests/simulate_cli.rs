//! `linkopt simulate`: the files it writes, several payload cases, a design against the
//! file's link, and bad input.

mod support;
use std::path::{Path, PathBuf};
use support::*;

/// `linkopt simulate FILE ARGS… --out OUT`, which must succeed; its summary.json.
fn simulate_ok(file: &Path, args: &[&std::ffi::OsStr], out: &Path) -> serde_json::Value {
    let run = linkopt()
        .arg("simulate")
        .arg(file)
        .args(args)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
}

const BASE: &str = r#"
[link]
length_m = 0.75
elements = 10
[link.material]
youngs_modulus_pa = 71.1e9
density_kg_m3 = 2710.0
[link.section]
kind = "solid-circular"
diameter_m = 0.010
[hub]
inertia_kg_m2 = 0.003
radius_m = 0.015
"#;

fn write_problem(dir: &Path, extra: &str) -> PathBuf {
    let path = dir.join("p.toml");
    std::fs::write(&path, format!("{BASE}{extra}")).unwrap();
    path
}

#[test]
fn simulate_writes_response_summary_and_plot_for_every_case() {
    let dir = scratch("cases");
    let file = write_problem(
        &dir,
        r#"
[payload]
ratios = [0.0, 0.2]
[simulation]
duration_s = 0.5
time_step_s = 1e-4
output_interval_s = 1e-3
[simulation.torque]
kind = "sine"
amplitude_nm = 0.5
duration_s = 0.2
"#,
    );
    let out = dir.join("out");
    let summary = simulate_ok(&file, &[], &out);
    let text = std::fs::read_to_string(out.join("response.csv")).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "payload_ratio,time_s,hub_angle_deg,hub_rate_deg_s,tip_deflection_m,torque_nm"
    );
    // 501 rows per case at 1 ms over 0.5 s.
    assert_eq!(text.lines().count(), 1 + 2 * 501);
    for key in [
        "hub_angle_end_of_torque_deg",
        "hub_angle_final_deg",
        "hub_angle_max_deg",
        "max_tip_deflection_m",
        "max_tip_deflection_time_s",
        "residual_amplitude_m",
    ] {
        assert!(summary[key].is_number(), "{key}");
        assert_eq!(summary[key], summary["cases"][0][key], "{key}");
    }
    let cases = summary["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 2);
    // A payload slows the hub: a smaller angle for the same torque.
    let angle = |c: &serde_json::Value| c["hub_angle_end_of_torque_deg"].as_f64().unwrap();
    assert!(angle(&cases[1]) < angle(&cases[0]));
    assert!(std::fs::read_to_string(out.join("response.svg"))
        .unwrap()
        .starts_with("<svg"));
    // The same input gives the same bytes.
    let again = dir.join("again");
    assert!(linkopt()
        .arg("simulate")
        .arg(&file)
        .arg("--out")
        .arg(&again)
        .output()
        .unwrap()
        .status
        .success());
    for f in ["response.csv", "summary.json", "response.svg"] {
        assert_eq!(
            std::fs::read(out.join(f)).unwrap(),
            std::fs::read(again.join(f)).unwrap(),
            "{f}"
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_design_is_simulated_beside_the_files_link() {
    let dir = scratch("design");
    let file = write_problem(
        &dir,
        r#"
[optimise]
objective = "max-frequency"
configuration = "beam"
lower_bound_ratio = 0.2
upper_bound_ratio = 3.0
[simulation]
duration_s = 0.4
[simulation.controller]
kind = "pd"
target_deg = 5.0
closed_loop_rad_s = 6.0
[simulation.torque]
kind = "bang-bang"
half_impulse_ns = 0.03
duration_s = 0.2
"#,
    );
    let opt = dir.join("opt");
    assert!(linkopt()
        .arg("optimise")
        .arg(&file)
        .arg("--out")
        .arg(&opt)
        .output()
        .unwrap()
        .status
        .success());
    let out = dir.join("sim");
    let profile = opt.join("profile.csv");
    let summary = simulate_ok(&file, &["--design".as_ref(), profile.as_os_str()], &out);
    assert!(summary["design"].as_str().unwrap().ends_with("profile.csv"));
    let ours = summary["max_tip_deflection_m"].as_f64().unwrap();
    let uniform = summary["uniform"]["max_tip_deflection_m"].as_f64().unwrap();
    assert!(ours.is_finite() && uniform.is_finite() && ours != uniform);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `simulate` on the base link with `extra` appended must fail naming `needle`.
fn refused(extra: &str, needle: &str) {
    let dir = scratch("bad");
    let file = write_problem(&dir, extra);
    let out = dir.join("out");
    let run = linkopt()
        .arg("simulate")
        .arg(&file)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(1), "{extra}: {err}");
    assert!(
        err.contains(needle),
        "{extra}: expected '{needle}' in: {err}"
    );
    assert!(!out.exists(), "nothing may be written");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_simulation_input_is_refused_by_field() {
    refused("", "field `simulation`: missing");
    refused(
        "[simulation]\nduration_s = 1.0\n",
        "field `simulation.torque`: missing",
    );
    refused(
        "[simulation]\nduration_s = 1.0\ntime_step_s = 2.0\n[simulation.torque]\nkind = \"sine\"\namplitude_nm = 1.0\nduration_s = 0.5\n",
        "`simulation.time_step_s`",
    );
    refused(
        "[simulation]\nduration_s = 1.0\n[simulation.torque]\nkind = \"sine\"\namplitude = 1.0\nduration_s = 0.5\n",
        "amplitude",
    );
    refused(
        "[simulation]\nduration_s = 1.0\n[simulation.torque]\nkind = \"sine\"\namplitude_nm = 1.0\nhalf_impulse_ns = 1.0\nduration_s = 0.5\n",
        "`simulation.torque.amplitude_nm`",
    );
    refused(
        "[simulation]\nduration_s = 1.0\n[simulation.torque]\nkind = \"table\"\nfile = \"missing.csv\"\n",
        "`simulation.torque.file`",
    );
    refused(
        "[simulation]\nduration_s = 1.0\nnewmark_gamma = 0.4\n[simulation.torque]\nkind = \"sine\"\namplitude_nm = 1.0\nduration_s = 0.5\n",
        "`simulation.newmark_gamma`",
    );
    refused(
        "[simulation]\nduration_s = 1.0\n[simulation.controller]\nkind = \"pd\"\ntarget_deg = 5.0\nkp = 1.0\n",
        "`simulation.controller.kp`",
    );
    refused(
        "[simulation]\nduration_s = 1.0\n[simulation.controller]\nkind = \"pd\"\ntarget_deg = 5.0\nkp = 1.0\nkv = 1.0\n",
        "`simulation.residual_from_s`",
    );
    refused(
        "[simulation]\nduration_s = 1.0\ntime_step_s = 1e-9\n[simulation.torque]\nkind = \"sine\"\namplitude_nm = 1.0\nduration_s = 0.5\n",
        "`simulation.time_step_s`",
    );
}

#[test]
fn a_torque_table_is_read_relative_to_the_problem_file() {
    let dir = scratch("table");
    std::fs::write(
        dir.join("torque.csv"),
        "time_s,torque_nm\n0,0\n0.05,0.4\n0.15,-0.4\n0.2,0\n",
    )
    .unwrap();
    let file = write_problem(
        &dir,
        "[simulation]\nduration_s = 0.3\n[simulation.torque]\nkind = \"table\"\nfile = \"torque.csv\"\n",
    );
    let out = dir.join("out");
    let summary = simulate_ok(&file, &[], &out);
    assert!((summary["max_torque_nm"].as_f64().unwrap() - 0.4).abs() < 1e-12);
    assert_eq!(summary["residual_from_s"].as_f64().unwrap(), 0.2);
    std::fs::write(dir.join("torque.csv"), "time_s,torque_nm\n0,0\n0.1,x\n").unwrap();
    let run = linkopt()
        .arg("simulate")
        .arg(&file)
        .arg("--out")
        .arg(dir.join("bad"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(err.contains("row 2") && err.contains("torque_nm"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}
