//! Studies split with `--shard K/N` and combined by `linkopt merge` give exactly the bytes
//! of the whole run; Pareto fronts and their end points; thread-count independence.

mod support;
use std::path::Path;
use std::process::Command;
use support::*;

fn linkopt(args: &[&str], threads: &str) -> std::process::Output {
    let o = Command::new(env!("CARGO_BIN_EXE_linkopt"))
        .args(args)
        .env("RAYON_NUM_THREADS", threads)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

fn read(dir: &Path, names: &[&str]) -> Vec<Vec<u8>> {
    names
        .iter()
        .map(|n| std::fs::read(dir.join(n)).unwrap())
        .collect()
}

#[test]
fn three_sweep_shards_merge_into_the_unsharded_table() {
    let dir = scratch("sweep");
    let args = |out: &Path| -> Vec<String> {
        vec![
            "sweep".into(),
            "problems/thesis-prob2-max-beam-f1.toml".into(),
            "--payload-ratios".into(),
            "0:0.3:0.02".into(),
            "--design".into(),
            "results/thesis-prob2-max-beam-f1/profile.csv".into(),
            "--design".into(),
            "results/thesis-prob2-max-beam-f1-mu0.2/profile.csv".into(),
            "--out".into(),
            s(out).into(),
        ]
    };
    let whole = dir.join("whole.csv");
    let a: Vec<String> = args(&whole);
    linkopt(&a.iter().map(String::as_str).collect::<Vec<_>>(), "2");
    let mut pieces = Vec::new();
    for k in 1..=3 {
        let piece = dir.join(format!("piece{k}.csv"));
        let mut a = args(&piece);
        a.push("--shard".into());
        a.push(format!("{k}/3"));
        linkopt(&a.iter().map(String::as_str).collect::<Vec<_>>(), "1");
        pieces.push(piece);
    }
    let merged = dir.join("merged.csv");
    let mut m = vec!["merge".to_string()];
    // In any order.
    for p in pieces.iter().rev() {
        m.push(s(p).into());
    }
    m.push("--out".into());
    m.push(s(&merged).into());
    linkopt(&m.iter().map(String::as_str).collect::<Vec<_>>(), "2");
    assert_eq!(
        std::fs::read(&whole).unwrap(),
        std::fs::read(&merged).unwrap()
    );
}

#[test]
fn three_pareto_shards_merge_into_the_unsharded_front() {
    let dir = scratch("pareto");
    let problem = "problems/pareto-f1-vs-tip-deflection.toml";
    let names = ["pareto.csv", "pareto.svg", "pareto.json"];
    let whole = dir.join("whole");
    linkopt(&["pareto", problem, "--quiet", "--out", s(&whole)], "2");
    let one_thread = dir.join("one");
    linkopt(
        &["pareto", problem, "--quiet", "--out", s(&one_thread)],
        "1",
    );
    assert_eq!(read(&whole, &names), read(&one_thread, &names));
    let mut pieces = Vec::new();
    for k in 1..=3 {
        let piece = dir.join(format!("piece{k}"));
        linkopt(
            &[
                "pareto",
                problem,
                "--quiet",
                "--shard",
                &format!("{k}/3"),
                "--out",
                s(&piece),
            ],
            "2",
        );
        pieces.push(piece);
    }
    let merged = dir.join("merged");
    linkopt(
        &[
            "merge",
            s(&pieces[0]),
            s(&pieces[1]),
            s(&pieces[2]),
            "--out",
            s(&merged),
        ],
        "2",
    );
    assert_eq!(read(&whole, &names), read(&merged, &names));
    // A missing shard is refused.
    let o = Command::new(env!("CARGO_BIN_EXE_linkopt"))
        .args([
            "merge",
            s(&pieces[0]),
            s(&pieces[2]),
            "--out",
            s(&dir.join("partial")),
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("shards"));
    // The committed front is what the code traces.
    assert_eq!(
        read(&whole, &names),
        read(Path::new("results/pareto-f1-vs-tip-deflection"), &names)
    );
}

#[test]
fn the_front_runs_from_prob_ii_to_prob_i() {
    let text = std::fs::read_to_string("results/pareto-f1-vs-tip-deflection/pareto.csv").unwrap();
    let rows: Vec<Vec<String>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect();
    assert_eq!(rows.len(), 11);
    let f = |r: &Vec<String>, i: usize| -> f64 { r[i].parse().unwrap() };
    // Point 1: Prob-II (max beam f1 at M); point 11: Prob-I (min tip deflection at M).
    assert!((f(&rows[0], 3) - 49.8103).abs() < 1e-3);
    assert!((f(&rows[10], 4) - 2.6253e-3).abs() < 1e-7);
    for r in &rows {
        assert_eq!(r[1], "converged");
    }
    // Along the front both responses fall: each point trades frequency for stiffness.
    for w in rows.windows(2) {
        assert!(f(&w[1], 3) < f(&w[0], 3) && f(&w[1], 4) < f(&w[0], 4));
    }
}

#[test]
fn three_multistart_shards_merge_into_the_unsharded_run() {
    let dir = scratch("multistart");
    let problem = "problems/thesis-3.7.5-max-bandwidth.toml";
    let names = ["profile.csv", "history.csv", "profile.svg", "profile.dxf"];
    let summary = |d: &Path| -> serde_json::Value {
        let mut v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(d.join("summary.json")).unwrap())
                .unwrap();
        v.as_object_mut().unwrap().remove("wall_time_s");
        v
    };
    let whole = dir.join("whole");
    linkopt(
        &[
            "optimise",
            problem,
            "--quiet",
            "--starts",
            "9",
            "--seed",
            "5",
            "--out",
            s(&whole),
        ],
        "2",
    );
    let mut pieces = Vec::new();
    for k in 1..=3 {
        let piece = dir.join(format!("piece{k}"));
        linkopt(
            &[
                "optimise",
                problem,
                "--quiet",
                "--starts",
                "9",
                "--seed",
                "5",
                "--shard",
                &format!("{k}/3"),
                "--out",
                s(&piece),
            ],
            "1",
        );
        pieces.push(piece);
    }
    let merged = dir.join("merged");
    linkopt(
        &[
            "merge",
            s(&pieces[0]),
            s(&pieces[1]),
            s(&pieces[2]),
            "--out",
            s(&merged),
        ],
        "2",
    );
    assert_eq!(read(&whole, &names), read(&merged, &names));
    assert_eq!(summary(&whole), summary(&merged));
    // Byte for byte, but for the clock.
    let text = |d: &Path| {
        std::fs::read_to_string(d.join("summary.json"))
            .unwrap()
            .lines()
            .filter(|l| !l.contains("wall_time_s"))
            .collect::<Vec<_>>()
            .join("\n")
    };
    assert_eq!(text(&whole), text(&merged));
}
