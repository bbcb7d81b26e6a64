//! `linkopt merge` combines only what it can vouch for: pieces of one study (by the
//! problem's content, not its path), every shard once, each piece as its shard wrote it,
//! and regular files only.

mod support;
use std::path::{Path, PathBuf};
use std::process::Output;
use support::*;

fn ok(args: &[&str]) -> Output {
    let o = run(args);
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

fn refused(args: &[&str], parts: &[&str]) {
    let o = run(args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{args:?} was not refused: {err}");
    for p in parts {
        assert!(err.contains(p), "{args:?}: `{err}` does not mention `{p}`");
    }
    assert!(!err.contains("panicked"), "{err}");
}

const PARETO: &str = "problems/pareto-f1-vs-tip-deflection.toml";

fn pareto_shard(problem: &str, k: usize, out: &Path) {
    ok(&[
        "pareto",
        problem,
        "--quiet",
        "--shard",
        &format!("{k}/2"),
        "--out",
        s(out),
    ]);
}

#[test]
fn pareto_shards_are_matched_by_content_not_by_path() {
    let dir = scratch("pareto");
    // The same file spelt two ways merges, into the whole front's bytes.
    let (a, b) = (dir.join("a1"), dir.join("a2"));
    pareto_shard(PARETO, 1, &a);
    pareto_shard(&format!("./{PARETO}"), 2, &b);
    let merged = dir.join("merged");
    ok(&["merge", s(&a), s(&b), "--out", s(&merged)]);
    let whole = dir.join("whole");
    ok(&["pareto", PARETO, "--quiet", "--out", s(&whole)]);
    for name in ["pareto.csv", "pareto.svg", "pareto.json"] {
        assert_eq!(
            std::fs::read(whole.join(name)).unwrap(),
            std::fs::read(merged.join(name)).unwrap(),
            "{name}"
        );
    }
    // One path, the file edited between the shards: refused.
    let edited = dir.join("par.toml");
    let text = std::fs::read_to_string(PARETO).unwrap();
    std::fs::write(&edited, &text).unwrap();
    let c = dir.join("c1");
    pareto_shard(s(&edited), 1, &c);
    std::fs::write(&edited, text.replace("length_m = 0.75", "length_m = 1.5")).unwrap();
    let d = dir.join("c2");
    pareto_shard(s(&edited), 2, &d);
    refused(
        &["merge", s(&c), s(&d), "--out", s(&dir.join("m2"))],
        &["different studies", "problem files of different content"],
    );
    // A missing shard, and a piece whose table lost a row.
    refused(
        &["merge", s(&a), "--out", s(&dir.join("m3"))],
        &["shards 1 … N"],
    );
    let csv = std::fs::read_to_string(b.join("pareto.csv")).unwrap();
    let cut: Vec<&str> = csv.lines().collect();
    std::fs::write(b.join("pareto.csv"), cut[..cut.len() - 1].join("\n") + "\n").unwrap();
    refused(
        &["merge", s(&a), s(&b), "--out", s(&dir.join("m4"))],
        &["pareto.csv", "run the shard again"],
    );
    assert!(!dir.join("m2").exists() && !dir.join("m3").exists() && !dir.join("m4").exists());
}

fn sweep_piece(problem: &str, k: usize, n: usize, out: &Path) {
    ok(&[
        "sweep",
        problem,
        "--payload-ratios",
        "0:0.2:0.05",
        "--shard",
        &format!("{k}/{n}"),
        "--out",
        s(out),
    ]);
}

#[test]
fn sweep_pieces_carry_their_study_and_are_checked_whole() {
    let dir = scratch("sweep");
    let short = "problems/thesis-3.6-uniform.toml";
    let long = dir.join("long.toml");
    std::fs::write(
        &long,
        std::fs::read_to_string(short)
            .unwrap()
            .replace("length_m = 0.75", "length_m = 1.5"),
    )
    .unwrap();
    let p: Vec<PathBuf> = (1..=3).map(|k| dir.join(format!("p{k}.csv"))).collect();
    sweep_piece(short, 1, 3, &p[0]);
    sweep_piece(short, 2, 3, &p[1]);
    sweep_piece(short, 3, 3, &p[2]);
    assert!(dir.join("p1.shard.json").is_file());
    let merged = dir.join("merged.csv");
    ok(&["merge", s(&p[0]), s(&p[1]), s(&p[2]), "--out", s(&merged)]);
    // Pieces of a 0.75 m and a 1.5 m link.
    let q = dir.join("q2.csv");
    sweep_piece(s(&long), 2, 3, &q);
    refused(
        &[
            "merge",
            s(&p[0]),
            s(&q),
            s(&p[2]),
            "--out",
            s(&dir.join("x.csv")),
        ],
        &["different studies"],
    );
    // A missing shard.
    refused(
        &["merge", s(&p[0]), s(&p[2]), "--out", s(&dir.join("x.csv"))],
        &["shards 1 … N"],
    );
    // A truncated piece: its last row cut in half.
    let text = std::fs::read_to_string(&p[1]).unwrap();
    std::fs::write(&p[1], &text[..text.len() - 20]).unwrap();
    refused(
        &[
            "merge",
            s(&p[0]),
            s(&p[1]),
            s(&p[2]),
            "--out",
            s(&dir.join("x.csv")),
        ],
        &["p2.csv", "run the shard again"],
    );
    // A piece without its seal.
    std::fs::write(&p[1], &text).unwrap();
    std::fs::remove_file(dir.join("p2.shard.json")).unwrap();
    refused(
        &[
            "merge",
            s(&p[0]),
            s(&p[1]),
            s(&p[2]),
            "--out",
            s(&dir.join("x.csv")),
        ],
        &["p2.shard.json"],
    );
    assert!(!dir.join("x.csv").exists());
    // A shard's piece must go to a file, where its seal can stand beside it.
    refused(
        &["sweep", short, "--shard", "1/2"],
        &["--shard", "--out FILE.csv"],
    );
}

#[test]
fn a_multistart_merge_copies_only_regular_files_its_shard_wrote() {
    let dir = scratch("multistart");
    let problem = "problems/thesis-prob1-min-tip-deflection.toml";
    let piece = |k: usize| {
        let out = dir.join(format!("s{k}"));
        ok(&[
            "optimise",
            problem,
            "--quiet",
            "--starts",
            "4",
            "--shard",
            &format!("{k}/2"),
            "--out",
            s(&out),
        ]);
        out
    };
    let (a, b) = (piece(1), piece(2));
    ok(&["merge", s(&a), s(&b), "--out", s(&dir.join("good"))]);
    let best: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("good/summary.json")).unwrap()).unwrap();
    let best_start = best["best_start"].as_u64().unwrap() as usize;
    let holder = if best_start <= 2 { &a } else { &b };
    // The best shard's drawing replaced by a link to a system file.
    let dxf = holder.join("profile.dxf");
    let saved = std::fs::read(&dxf).unwrap();
    std::fs::remove_file(&dxf).unwrap();
    std::os::unix::fs::symlink("/etc/passwd", &dxf).unwrap();
    refused(
        &["merge", s(&a), s(&b), "--out", s(&dir.join("bad1"))],
        &["profile.dxf", "symbolic link"],
    );
    std::fs::remove_file(&dxf).unwrap();
    std::fs::write(&dxf, &saved).unwrap();
    // Its profile with a row fewer than the elements.
    let csv = holder.join("profile.csv");
    let text = std::fs::read_to_string(&csv).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    std::fs::write(&csv, lines[..lines.len() - 1].join("\n") + "\n").unwrap();
    refused(
        &["merge", s(&a), s(&b), "--out", s(&dir.join("bad2"))],
        &["profile.csv"],
    );
    assert!(!dir.join("bad1").exists() && !dir.join("bad2").exists());
}

#[test]
fn a_problem_is_identified_with_the_torque_table_it_reads() {
    let dir = scratch("table");
    let text = std::fs::read_to_string("problems/thesis-3.6-sine-torque.toml").unwrap();
    let with_table = text.replace(
        "kind = \"sine\"\namplitude_nm = 0.5\nduration_s = 0.2",
        "kind = \"table\"\nfile = \"torque.csv\"",
    );
    assert_ne!(with_table, text);
    let problem = dir.join("p.toml");
    std::fs::write(&problem, &with_table).unwrap();
    let table = dir.join("torque.csv");
    std::fs::write(&table, "time_s,torque_nm\n0,0\n0.1,0.5\n0.2,0\n").unwrap();
    let first = linkopt::spec::Problem::from_path(&problem).unwrap();
    let again = linkopt::spec::Problem::from_path(&problem).unwrap();
    assert_eq!(first.source_sha256, again.source_sha256);
    std::fs::write(&table, "time_s,torque_nm\n0,0\n0.1,0.6\n0.2,0\n").unwrap();
    let edited = linkopt::spec::Problem::from_path(&problem).unwrap();
    assert_ne!(first.source_sha256, edited.source_sha256);
}

#[test]
fn sweep_shards_of_other_payload_ratios_are_pieces_of_another_sweep() {
    let dir = scratch("ratios");
    let problem = "problems/thesis-3.6-uniform.toml";
    let (a, b) = (dir.join("a.csv"), dir.join("b.csv"));
    sweep_piece(problem, 1, 2, &a);
    // The second half of a sweep at half the step: 0.1 and 0.2 both fall in it, so only
    // the ratio list tells the pieces apart.
    ok(&[
        "sweep",
        problem,
        "--payload-ratios",
        "0:0.2:0.025",
        "--shard",
        "2/2",
        "--out",
        s(&b),
    ]);
    let merged = dir.join("merged.csv");
    refused(
        &["merge", s(&a), s(&b), "--out", s(&merged)],
        &["payload_ratios", "--payload-ratios"],
    );
    assert!(!merged.exists());
    // The same ratios merge.
    sweep_piece(problem, 2, 2, &b);
    ok(&["merge", s(&a), s(&b), "--out", s(&merged)]);
    let _ = std::fs::remove_dir_all(&dir);
}
