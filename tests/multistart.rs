//! Multi-start runs: start 1 is the single run, the best start is kept, and the result
//! does not depend on the thread count.

use std::path::Path;
use std::process::Command;

fn run(out: &Path, threads: &str, extra: &[&str]) -> serde_json::Value {
    let o = Command::new(env!("CARGO_BIN_EXE_linkopt"))
        .args([
            "optimise",
            "problems/thesis-3.7.5-max-bandwidth.toml",
            "--quiet",
            "--out",
        ])
        .arg(out)
        .args(extra)
        .env("RAYON_NUM_THREADS", threads)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    v.as_object_mut().unwrap().remove("wall_time_s");
    v
}

#[test]
fn sixteen_starts_on_the_multimodal_bandwidth_problem() {
    let dir = std::env::temp_dir().join(format!("linkopt-multistart-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let single = run(&dir.join("single"), "2", &[]);
    let one = run(&dir.join("t1"), "1", &["--starts", "16", "--seed", "3"]);
    let two = run(&dir.join("t2"), "2", &["--starts", "16", "--seed", "3"]);
    // The same bytes whatever the thread count (the clock aside).
    assert_eq!(one, two);
    for name in ["profile.csv", "history.csv", "profile.svg", "profile.dxf"] {
        assert_eq!(
            std::fs::read(dir.join("t1").join(name)).unwrap(),
            std::fs::read(dir.join("t2").join(name)).unwrap(),
            "{name}"
        );
    }
    assert_eq!(one["starts"], 16);
    let outcomes = one["multistart"]["outcomes"].as_array().unwrap();
    assert_eq!(outcomes.len(), 16);
    // Start 1 is the single run from the file's start.
    assert_eq!(outcomes[0]["iterations"], single["iterations"]);
    // The best start is at least as good as every converged start, and as the single run.
    let best = one["best_start"].as_u64().unwrap() as usize;
    let best_objective = outcomes[best - 1]["objective"].as_f64().unwrap();
    for o in outcomes.iter().filter(|o| o["status"] == "converged") {
        assert!(best_objective <= o["objective"].as_f64().unwrap());
    }
    assert!(one["objective"].as_f64().unwrap() >= single["objective"].as_f64().unwrap());
    // The problem is multimodal.
    assert!(
        one["distinct_optima"].as_u64().unwrap() >= 2,
        "{}",
        one["distinct_optima"]
    );
}
