//! A result directory always holds one complete result set: the previous one or the new
//! one, whatever fails or kills the run while it writes.

mod support;
use std::path::{Path, PathBuf};
use support::*;

const FILES: [&str; 5] = [
    "profile.csv",
    "history.csv",
    "summary.json",
    "profile.svg",
    "profile.dxf",
];
const PROBLEM: &str = "problems/thesis-prob1-min-tip-deflection.toml";
/// Steps of the write phase: create the staging directory, write and flush five files,
/// flush the directory, swap, remove the previous set.
const STEPS: usize = 14;

fn optimise(out: &Path, elements: usize, fault: Option<String>) -> std::process::Output {
    let mut c = linkopt();
    c.args(["optimise", PROBLEM, "--quiet", "--elements"])
        .arg(elements.to_string())
        .arg("--out")
        .arg(out);
    match fault {
        Some(f) => c.env("LINKOPT_FAULT", f),
        None => c.env_remove("LINKOPT_FAULT"),
    };
    c.output().unwrap()
}

/// The files of a set, with the clock-dependent `wall_time_s` taken out of the summary.
fn contents(dir: &Path) -> Option<Vec<Vec<u8>>> {
    FILES
        .iter()
        .map(|f| {
            let bytes = std::fs::read(dir.join(f)).ok()?;
            if *f == "summary.json" {
                let mut v: serde_json::Value = serde_json::from_slice(&bytes).ok()?;
                v.as_object_mut()?.remove("wall_time_s");
                return Some(v.to_string().into_bytes());
            }
            Some(bytes)
        })
        .collect()
}

fn copy_set(from: &Path, to: &Path) {
    let _ = std::fs::remove_dir_all(to);
    std::fs::create_dir_all(to).unwrap();
    for f in FILES {
        std::fs::copy(from.join(f), to.join(f)).unwrap();
    }
}

/// Names in `parent` that belong to the write machinery of `dir`'s name.
fn staging_left(parent: &Path, name: &str) -> Vec<String> {
    std::fs::read_dir(parent)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with(&format!(".{name}.")))
        .collect()
}

struct Sets {
    old: Vec<Vec<u8>>,
    new: Vec<Vec<u8>>,
    pristine_old: PathBuf,
}

/// The set of a 10-element run (already in the directory) and of a 20-element run (what
/// the interrupted runs write).
fn reference_sets(root: &Path) -> Sets {
    let old_dir = root.join("old");
    let new_dir = root.join("new");
    assert!(optimise(&old_dir, 10, None).status.success());
    assert!(optimise(&new_dir, 20, None).status.success());
    let old = contents(&old_dir).unwrap();
    let new = contents(&new_dir).unwrap();
    assert_ne!(old, new);
    Sets {
        old,
        new,
        pristine_old: old_dir,
    }
}

fn assert_one_complete_set(dir: &Path, sets: &Sets, what: &str) -> bool {
    let now = contents(dir).unwrap_or_else(|| panic!("{what}: incomplete set in {dir:?}"));
    assert!(
        now == sets.old || now == sets.new,
        "{what}: a mixture of two runs in {dir:?}"
    );
    now == sets.new
}

#[test]
fn an_injected_write_failure_at_any_step_leaves_one_complete_set() {
    let root = scratch("fail");
    let sets = reference_sets(&root);
    for k in 1..=STEPS + 1 {
        let dir = root.join(format!("run{k}"));
        copy_set(&sets.pristine_old, &dir);
        let o = optimise(&dir, 20, Some(format!("fail:{k}")));
        let is_new = assert_one_complete_set(&dir, &sets, &format!("fail:{k}"));
        let err = String::from_utf8_lossy(&o.stderr);
        if k < STEPS {
            // Up to the swap the failure is an error and the old set stays.
            assert_eq!(o.status.code(), Some(1), "fail:{k}: {err}");
            assert!(err.contains("injected fault"), "fail:{k}: {err}");
            assert!(!is_new, "fail:{k}");
            assert!(staging_left(&root, &format!("run{k}")).is_empty());
        } else {
            // Once swapped in, the new set stands; an old set that could not be removed
            // is left for the next run to clear.
            assert!(o.status.success(), "fail:{k}: {err}");
            assert!(is_new, "fail:{k}");
        }
    }
    // The leftover of the step that failed to remove the previous set is cleared by the
    // next run into that directory.
    let name = format!("run{STEPS}");
    assert!(!staging_left(&root, &name).is_empty());
    assert!(optimise(&root.join(&name), 20, None).status.success());
    assert!(staging_left(&root, &name).is_empty());
}

#[test]
fn a_kill_at_any_step_leaves_one_complete_set_and_the_next_run_cleans_up() {
    let root = scratch("abort");
    let sets = reference_sets(&root);
    for k in 1..=STEPS {
        let dir = root.join(format!("run{k}"));
        copy_set(&sets.pristine_old, &dir);
        let o = optimise(&dir, 20, Some(format!("abort:{k}")));
        assert!(!o.status.success(), "abort:{k} was not killed");
        let is_new = assert_one_complete_set(&dir, &sets, &format!("abort:{k}"));
        assert_eq!(is_new, k > STEPS - 1, "abort:{k}");
        // A later run into the same directory replaces the set and clears what the killed
        // one left.
        let o = optimise(&dir, 20, None);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        assert!(assert_one_complete_set(&dir, &sets, "rerun"));
        assert!(
            staging_left(&root, &format!("run{k}")).is_empty(),
            "abort:{k}: {:?}",
            staging_left(&root, &format!("run{k}"))
        );
    }
}

#[test]
fn a_run_killed_at_random_moments_never_leaves_a_mixture() {
    let root = scratch("kill");
    let sets = reference_sets(&root);
    let dir = root.join("run");
    copy_set(&sets.pristine_old, &dir);
    for delay_ms in [0u64, 2, 5, 10, 20, 40, 80] {
        let mut child = linkopt()
            .args(["optimise", PROBLEM, "--quiet", "--elements", "20", "--out"])
            .arg(&dir)
            .env_remove("LINKOPT_FAULT")
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(std::time::Duration::from_millis(delay_ms));
        let _ = child.kill();
        let _ = child.wait();
        assert_one_complete_set(&dir, &sets, &format!("killed after {delay_ms} ms"));
    }
}

#[test]
fn the_keep_guard_trusts_only_complete_sets() {
    let root = scratch("guard");
    let dir = root.join("run");
    assert!(optimise(&dir, 10, None).status.success());
    // A converged summary.json beside a missing plot is not a converged result set.
    std::fs::remove_file(dir.join("profile.svg")).unwrap();
    let limited = root.join("limited.toml");
    let text =
        std::fs::read_to_string(PROBLEM).unwrap() + "\n[optimise.solver]\nmax_iterations = 2\n";
    std::fs::write(&limited, text).unwrap();
    let o = linkopt()
        .args(["optimise", "--quiet", "--out"])
        .arg(&dir)
        .arg(&limited)
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(3),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["status"], "max-iterations");
    assert!(dir.join("profile.svg").exists());
}

#[test]
fn a_directory_with_other_files_is_refused_and_left_alone() {
    let root = scratch("foreign");
    let dir = root.join("mine");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("notes.txt"), "my notes").unwrap();
    let o = optimise(&dir, 10, None);
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("notes.txt") && err.contains("--out"), "{err}");
    assert_eq!(
        std::fs::read_to_string(dir.join("notes.txt")).unwrap(),
        "my notes"
    );
    assert!(!dir.join("summary.json").exists());
    // A file given as --out is refused too.
    let file = root.join("file");
    std::fs::write(&file, "x").unwrap();
    let o = optimise(&file, 10, None);
    assert_eq!(o.status.code(), Some(1));
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "x");
}

#[test]
fn a_symlinked_result_directory_keeps_its_link() {
    let root = scratch("link");
    let real = root.join("real");
    assert!(optimise(&real, 10, None).status.success());
    let link = root.join("link");
    std::os::unix::fs::symlink(&real, &link).unwrap();
    assert!(optimise(&link, 20, None).status.success());
    assert!(std::fs::symlink_metadata(&link)
        .unwrap()
        .file_type()
        .is_symlink());
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(real.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["n_elements"], 20);
}

#[test]
fn a_fresh_directory_another_run_wrote_first_is_neither_replaced_nor_blamed_on_the_os() {
    let root = scratch("race");
    // `occupy:K` plays the other run: at write step K it creates the target with a
    // summary.json of its own. Every step up to the swap is a moment it can win.
    for k in 1..STEPS {
        let dir = root.join(format!("run{k}"));
        let o = optimise(&dir, 20, Some(format!("occupy:{k}")));
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "occupy:{k}: {err}");
        assert!(
            err.contains("was created by another run") && !err.contains("os error"),
            "occupy:{k}: {err}"
        );
        // The other run's set is what the directory holds, untouched.
        let names: Vec<String> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        assert_eq!(names, ["summary.json"], "occupy:{k}");
        assert_eq!(std::fs::read(dir.join("summary.json")).unwrap(), b"{}\n");
        assert!(
            staging_left(&root, &format!("run{k}")).is_empty(),
            "occupy:{k}"
        );
    }
}
