//! The file system as an attacker or an accident leaves it: links planted where linkopt
//! writes its temporaries, staging directories it did not make or that a live run holds,
//! result directories with their own mode and owner, inputs that never end, and standard
//! output closed or full.

mod support;
use std::os::unix::fs::{MetadataExt, PermissionsExt};
use std::path::Path;
use std::process::{Output, Stdio};
use std::time::{Duration, Instant};
use support::*;

const PROBLEM: &str = "problems/thesis-prob1-min-tip-deflection.toml";

fn optimise_into(out: &Path) -> Output {
    linkopt()
        .args(["optimise", PROBLEM, "--quiet", "--elements", "10", "--out"])
        .arg(out)
        .output()
        .unwrap()
}

fn is_root() -> bool {
    std::fs::metadata("/proc/self")
        .map(|m| m.uid())
        .unwrap_or(1)
        == 0
}

#[test]
fn a_link_planted_at_the_temporary_name_is_not_followed() {
    // The name the temporary had before: `.NAME.tmp-PID`, predictable from the PID.
    let dir = scratch("planted-tmp");
    let victim = dir.join("victim.txt");
    std::fs::write(&victim, "precious").unwrap();
    let out = dir.join("out.json");
    std::os::unix::fs::symlink(
        &victim,
        dir.join(format!(".out.json.tmp-{}", std::process::id())),
    )
    .unwrap();
    linkopt::io::write_atomic(&out, b"{}\n").unwrap();
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "precious");
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "{}\n");
    assert!(std::fs::symlink_metadata(&out).unwrap().is_file());
    // Nothing of the write is left beside the file but the planted link.
    let left: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with(".out.json.") && !n.contains("tmp-"))
        .collect();
    assert!(left.is_empty(), "{left:?}");
}

#[test]
fn a_replaced_output_file_keeps_its_mode_and_owner() {
    let dir = scratch("file-mode");
    let json = dir.join("report.json");
    std::fs::write(&json, "old").unwrap();
    std::fs::set_permissions(&json, std::fs::Permissions::from_mode(0o640)).unwrap();
    if is_root() {
        std::os::unix::fs::chown(&json, Some(4321), Some(4322)).unwrap();
    }
    let o = linkopt()
        .args(["analyse", "problems/thesis-3.6-uniform.toml", "--json"])
        .arg(&json)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let meta = std::fs::metadata(&json).unwrap();
    assert_eq!(meta.mode() & 0o7777, 0o640);
    if is_root() {
        assert_eq!((meta.uid(), meta.gid()), (4321, 4322));
    }
    assert!(std::fs::read_to_string(&json).unwrap().starts_with('['));
    // A new file is readable as any file the user makes (0666 less the umask), not 0600.
    let fresh = dir.join("fresh.json");
    linkopt::io::write_atomic(&fresh, b"x").unwrap();
    assert_ne!(std::fs::metadata(&fresh).unwrap().mode() & 0o777, 0o600);
}

#[test]
fn a_replaced_result_directory_keeps_its_mode_owner_and_setgid_bit() {
    let root = scratch("dir-mode");
    let out = root.join("run");
    assert!(optimise_into(&out).status.success());
    std::fs::set_permissions(&out, std::fs::Permissions::from_mode(0o2750)).unwrap();
    if is_root() {
        std::os::unix::fs::chown(&out, Some(4321), Some(4322)).unwrap();
    }
    let o = optimise_into(&out);
    assert!(o.status.success(), "{}", stderr(&o));
    let meta = std::fs::metadata(&out).unwrap();
    assert_eq!(meta.mode() & 0o7777, 0o2750, "mode {:o}", meta.mode());
    if is_root() {
        assert_eq!((meta.uid(), meta.gid()), (4321, 4322));
    }
    // A fresh result directory is not the staging directory's private 0700.
    let fresh = root.join("fresh");
    assert!(optimise_into(&fresh).status.success());
    assert_ne!(std::fs::metadata(&fresh).unwrap().mode() & 0o777, 0o700);
}

#[test]
fn staging_directories_linkopt_did_not_make_or_a_live_run_holds_are_left_alone() {
    use rustix::fs::{flock, FlockOperation};
    let root = scratch("staging");
    let out = root.join("run");
    // One planted with the old PID naming, of a process that does not exist.
    let planted = root.join(".run.staging-999999999");
    std::fs::create_dir_all(&planted).unwrap();
    std::fs::write(planted.join("mine.txt"), "not linkopt's").unwrap();
    // One that looks like linkopt's and whose lock a live run (this test) holds, as a run
    // in another PID namespace or on another host would.
    let held = root.join(".run.staging-heldtoken000");
    std::fs::create_dir_all(&held).unwrap();
    std::fs::write(held.join("profile.csv"), "in progress").unwrap();
    let lock = std::fs::File::create(root.join(".run.lock-heldtoken000")).unwrap();
    flock(&lock, FlockOperation::NonBlockingLockExclusive).unwrap();
    let o = optimise_into(&out);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(planted.join("mine.txt").is_file());
    assert!(held.join("profile.csv").is_file());
    // Once the run that held it has gone, its staging directory is linkopt's leftover.
    drop(lock);
    assert!(optimise_into(&out).status.success());
    assert!(!held.exists());
    assert!(!root.join(".run.lock-heldtoken000").exists());
    assert!(planted.join("mine.txt").is_file());
}

fn assert_refused_quickly(args: &[&str], parts: &[&str]) {
    let start = Instant::now();
    let mut child = linkopt()
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    loop {
        if child.try_wait().unwrap().is_some() {
            break;
        }
        if start.elapsed() > Duration::from_secs(20) {
            let _ = child.kill();
            panic!("{args:?} still running after 20 s");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let o = child.wait_with_output().unwrap();
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
    for p in parts {
        assert!(err.contains(p), "{args:?}: `{err}` does not mention `{p}`");
    }
}

#[test]
fn inputs_that_never_end_or_never_come_are_refused() {
    let dir = scratch("unbounded");
    assert_refused_quickly(
        &["analyse", "/dev/zero"],
        &["/dev/zero", "not a regular file"],
    );
    let fifo = dir.join("problem.toml");
    rustix::fs::mknodat(
        rustix::fs::CWD,
        &fifo,
        rustix::fs::FileType::Fifo,
        rustix::fs::Mode::from_raw_mode(0o600),
        0,
    )
    .unwrap();
    let fifo_s = fifo.to_str().unwrap();
    assert_refused_quickly(&["analyse", fifo_s], &[fifo_s, "not a regular file"]);
    assert_refused_quickly(
        &["arm", fifo_s, "--out", dir.join("a").to_str().unwrap()],
        &[fifo_s],
    );
    // A file larger than the cap, made sparse so the test writes nothing.
    let big = dir.join("big.toml");
    std::fs::File::create(&big)
        .unwrap()
        .set_len(linkopt::io::INPUT_SIZE_CAP + 1)
        .unwrap();
    assert_refused_quickly(&["analyse", big.to_str().unwrap()], &["64 MB"]);
    // A profile and a torque table that are devices.
    assert_refused_quickly(
        &[
            "sweep",
            "problems/thesis-3.6-uniform.toml",
            "--design",
            "/dev/zero",
        ],
        &["/dev/zero", "not a regular file"],
    );
    let text = std::fs::read_to_string("problems/thesis-3.6-sine-torque.toml").unwrap();
    let table = text.replace(
        "kind = \"sine\"\namplitude_nm = 0.5\nduration_s = 0.2",
        "kind = \"table\"\nfile = \"/dev/zero\"",
    );
    assert_ne!(table, text);
    let problem = dir.join("table.toml");
    std::fs::write(&problem, table).unwrap();
    assert_refused_quickly(
        &[
            "simulate",
            problem.to_str().unwrap(),
            "--out",
            dir.join("sim").to_str().unwrap(),
        ],
        &["/dev/zero", "simulation.torque"],
    );
}

#[test]
fn a_full_standard_output_is_an_error_after_the_result_set_is_written() {
    let root = scratch("full");
    let out = root.join("arm");
    let o = linkopt()
        .args(["arm", "problems/two-link-arm-square-20mm.toml", "--out"])
        .arg(&out)
        .stdout(std::fs::File::create("/dev/full").unwrap())
        .output()
        .unwrap();
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("standard output"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(out.join("summary.json").is_file());
    let o = linkopt()
        .args(["analyse", "problems/thesis-3.6-uniform.toml"])
        .stdout(std::fs::File::create("/dev/full").unwrap())
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(!stderr(&o).contains("panicked"));
}

#[test]
fn a_closed_pipe_on_standard_output_ends_quietly() {
    for args in [
        vec!["analyse", "problems/thesis-3.6-uniform.toml"],
        vec!["analyse", "problems/thesis-3.6-uniform.toml", "--json", "-"],
        vec![
            "check-gradients",
            "problems/thesis-3.6-uniform.toml",
            "--elements",
            "4",
        ],
    ] {
        let mut child = linkopt()
            .args(&args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        // The reader goes before the program has written anything.
        drop(child.stdout.take());
        let o = child.wait_with_output().unwrap();
        let err = stderr(&o);
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert_eq!(o.status.code(), Some(0), "{args:?}: {err}");
    }
}

#[test]
fn the_drawing_is_the_same_bytes_in_every_time_zone() {
    let root = scratch("tz");
    let mut drawings = Vec::new();
    for (k, tz) in [
        "UTC",
        "Asia/Tokyo",
        "JST-9",
        "America/New_York",
        "NZST-12NZDT",
    ]
    .iter()
    .enumerate()
    {
        let out = root.join(format!("run{k}"));
        let o = linkopt()
            .env("TZ", tz)
            .args(["optimise", PROBLEM, "--quiet", "--elements", "10", "--out"])
            .arg(&out)
            .output()
            .unwrap();
        assert!(o.status.success(), "{tz}: {}", stderr(&o));
        drawings.push((tz, std::fs::read(out.join("profile.dxf")).unwrap()));
    }
    for (tz, d) in &drawings[1..] {
        assert!(*d == drawings[0].1, "profile.dxf differs under TZ={tz}");
    }
}

#[test]
fn a_set_with_optional_files_of_an_earlier_run_is_linkopts_own() {
    let root = scratch("optional");
    let out = root.join("sim");
    let with_frf = "problems/thesis-3.6-sine-torque.toml";
    let o = linkopt()
        .args(["simulate", with_frf, "--quiet", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(out.join("frf.csv").is_file());
    let text = std::fs::read_to_string(with_frf).unwrap();
    let cut = text.find("[frequency_response]").unwrap();
    let without = root.join("no-frf.toml");
    std::fs::write(&without, &text[..cut]).unwrap();
    let o = linkopt()
        .args(["simulate"])
        .arg(&without)
        .args(["--quiet", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!out.join("frf.csv").exists());
    assert!(out.join("response.csv").is_file());
    // Files of another kind of result set are still refused as foreign.
    std::fs::write(out.join("profile.dxf"), "a drawing").unwrap();
    let o = linkopt()
        .args(["simulate"])
        .arg(&without)
        .args(["--quiet", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("profile.dxf"), "{}", stderr(&o));
}

#[test]
fn a_simulation_whose_histories_cannot_fit_is_refused_before_it_runs() {
    let dir = scratch("sim-memory");
    let text = std::fs::read_to_string("problems/thesis-3.6-sine-torque.toml").unwrap();
    let ratios: Vec<String> = (0..50).map(|i| format!("{}", i as f64 / 100.0)).collect();
    let text = text
        .replace(
            "ratios = [0.0, 0.2]",
            &format!("ratios = [{}]", ratios.join(", ")),
        )
        .replace("duration_s = 2.0", "duration_s = 2000.0");
    let file = dir.join("huge.toml");
    std::fs::write(&file, &text[..text.find("[frequency_response]").unwrap()]).unwrap();
    assert_refused_quickly(
        &[
            "simulate",
            file.to_str().unwrap(),
            "--quiet",
            "--out",
            dir.join("out").to_str().unwrap(),
        ],
        &["simulation.time_step_s", "of memory"],
    );
    assert!(!dir.join("out").exists());
}
