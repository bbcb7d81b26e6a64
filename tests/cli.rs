//! The command line, run as a user would.

mod support;
use support::*;

#[test]
fn analyse_prints_a_table_and_writes_json() {
    let dir = scratch("analyse");
    let json = dir.join("out.json");
    let out = linkopt()
        .args(["analyse", "problems/thesis-3.6-uniform.toml", "--json"])
        .arg(&json)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("12.7391"), "{text}");
    assert!(text.contains("36.2514"), "{text}");
    assert!(text.contains("4.029239 mm"), "{text}");
    let value: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let cases = value.as_array().unwrap();
    assert_eq!(cases.len(), 3);
    for key in [
        "mass_kg",
        "beam_frequencies_hz",
        "system_frequencies_hz",
        "tip_deflection_m",
        "n_elements",
        "payload_ratio",
    ] {
        assert!(cases[0].get(key).is_some(), "missing {key}");
    }
    assert_eq!(cases[2]["payload_ratio"], 0.2);
    assert_eq!(cases[0]["n_elements"], 20);
    // Same input, same bytes.
    let again = dir.join("again.json");
    let out = linkopt()
        .args(["analyse", "problems/thesis-3.6-uniform.toml", "--json"])
        .arg(&again)
        .output()
        .unwrap();
    assert!(out.status.success());
    assert_eq!(
        std::fs::read(&json).unwrap(),
        std::fs::read(&again).unwrap()
    );
}

#[test]
fn elements_override() {
    let dir = scratch("elements");
    let json = dir.join("out.json");
    let out = linkopt()
        .args([
            "analyse",
            "problems/thesis-3.6-uniform.toml",
            "--elements",
            "60",
            "--json",
        ])
        .arg(&json)
        .output()
        .unwrap();
    assert!(out.status.success());
    let value: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(value[0]["n_elements"], 60);
}

#[test]
fn bad_input_fails_cleanly_and_writes_nothing() {
    let dir = scratch("bad");
    let problem = dir.join("bad.toml");
    let text = std::fs::read_to_string("problems/thesis-3.6-uniform.toml")
        .unwrap()
        .replace("diameter_m = 0.010", "diameter_m = -0.010");
    std::fs::write(&problem, text).unwrap();
    let json = dir.join("out.json");
    std::fs::write(&json, "previous result").unwrap();
    let out = linkopt()
        .arg("analyse")
        .arg(&problem)
        .arg("--json")
        .arg(&json)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(err.contains("bad.toml"), "{err}");
    assert!(err.contains("link.section.diameter_m"), "{err}");
    assert!(err.contains("positive"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(std::fs::read_to_string(&json).unwrap(), "previous result");
    let out = linkopt()
        .args([
            "analyse",
            "problems/thesis-3.6-uniform.toml",
            "--elements",
            "0",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8(out.stderr)
        .unwrap()
        .contains("--elements"));
}
