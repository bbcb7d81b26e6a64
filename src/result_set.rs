//! Result sets: the files of one run in one directory, replaced as one unit.
//!
//! A reader of the directory sees either the previous complete set or the new complete
//! set, never a mixture: the new files are written (and flushed) into a staging directory
//! beside the target, `.NAME.staging-PID`, which is then exchanged with the target in one
//! atomic `renameat2(RENAME_EXCHANGE)`; the old set, now under the staging name, is
//! removed. Where the file system cannot exchange (not Linux, or a file system without the
//! call), the target is renamed aside and the staging directory renamed in its place:
//! between those two renames the directory is briefly absent, but never mixed.
//!
//! A run killed part-way leaves at most a staging directory behind; the next run into the
//! same target removes those of processes that no longer exist.
//!
//! # Fault injection
//! For tests, the environment variable `LINKOPT_FAULT=fail:K` makes the K-th step of the
//! write phase (1-based: create the staging directory, write each file, flush it, flush
//! the directory, swap, remove the old set) fail with an I/O error, and
//! `LINKOPT_FAULT=abort:K` kills the process there.

use crate::error::{Error, Result};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Write `files` (name, bytes) into `dir` as one unit, replacing the set already there.
/// `dir` may be a symbolic link to a directory (its target is replaced, the link stays).
/// A `dir` that holds files other than those of a result set is refused, so that nothing
/// a user put there is lost.
pub fn write_result_set(dir: &Path, files: &[(&str, Vec<u8>)]) -> Result<()> {
    let target = resolve(dir)?;
    let names: Vec<&str> = files.iter().map(|(n, _)| *n).collect();
    if target.exists() {
        check_only_results(&target, &names)?;
    }
    let parent = parent_of(&target);
    let name = target
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .ok_or_else(|| Error::argument(dir.display().to_string(), "names no directory"))?;
    if !parent.is_dir() {
        std::fs::create_dir_all(&parent).map_err(|cause| Error::Io {
            path: parent.clone(),
            cause,
        })?;
    }
    remove_stale_staging(&parent, &name);
    let staging = parent.join(format!(".{name}.staging-{}", std::process::id()));
    let mut faults = Faults::from_env();
    let written = write_staging(&staging, files, &mut faults);
    if let Err(e) = written {
        let _ = std::fs::remove_dir_all(&staging);
        return Err(e);
    }
    let io_err = |cause| Error::Io {
        path: target.clone(),
        cause,
    };
    let swapped = faults.step("swap").and_then(|_| swap_in(&staging, &target));
    // The new set is in place: a previous set that cannot be removed now is left for the
    // next run's clean-up, not reported as a failure of this one.
    match swapped {
        Ok(Swap::Fresh) => {}
        Ok(Swap::Exchanged) => {
            if faults.step("remove the previous set").is_ok() {
                let _ = std::fs::remove_dir_all(&staging);
            }
        }
        Ok(Swap::Renamed(old)) => {
            if faults.step("remove the previous set").is_ok() {
                let _ = std::fs::remove_dir_all(old);
            }
        }
        Err(cause) => {
            let _ = std::fs::remove_dir_all(&staging);
            return Err(io_err(cause));
        }
    }
    sync_dir(&parent);
    Ok(())
}

/// The `status` of the result set in `dir`, if `dir` holds a complete one: every file of
/// `names` present, `summary.json` readable with a status, and `profile.csv` with one row
/// per element of the summary. A partial or damaged set gives `None`, so it is never
/// trusted.
pub fn complete_status(dir: &Path, names: &[&str]) -> Option<String> {
    if !names.iter().all(|n| dir.join(n).is_file()) {
        return None;
    }
    let text = std::fs::read_to_string(dir.join("summary.json")).ok()?;
    let value: serde_json::Value = serde_json::from_str(&text).ok()?;
    let status = value.get("status")?.as_str()?.to_string();
    if names.contains(&"profile.csv") {
        let n = value.get("n_elements")?.as_u64()? as usize;
        let profile = std::fs::read_to_string(dir.join("profile.csv")).ok()?;
        if profile.lines().count() != n + 1 {
            return None;
        }
    }
    Some(status)
}

/// Check, before a run, that `dir` can take a result set: not `-`, not an existing
/// non-directory, not the input file.
pub fn check_target(dir: &Path, input: &Path) -> Result<()> {
    let refuse = |reason: &str| Error::argument(format!("--out {}", dir.display()), reason);
    if dir.as_os_str() == "-" {
        return Err(refuse("a result set is a directory of files, not a stream"));
    }
    resolve(dir)?;
    if crate::io::same_file(dir, input) {
        return Err(refuse("is the input file"));
    }
    Ok(())
}

/// `dir` with a symbolic link resolved; an existing non-directory is refused.
fn resolve(dir: &Path) -> Result<PathBuf> {
    let refuse = |reason: &str| Error::argument(format!("--out {}", dir.display()), reason);
    match std::fs::symlink_metadata(dir) {
        Err(_) => Ok(dir.to_path_buf()),
        Ok(m) if m.file_type().is_symlink() => {
            let real =
                std::fs::canonicalize(dir).map_err(|_| refuse("is a symbolic link to nothing"))?;
            if !real.is_dir() {
                return Err(refuse("links to something that is not a directory"));
            }
            Ok(real)
        }
        Ok(m) if m.is_dir() => Ok(dir.to_path_buf()),
        Ok(_) => Err(refuse(
            "is not a directory: a result set is a directory of files",
        )),
    }
}

fn parent_of(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// Refuse a directory that holds anything but the files of a result set (and temporary
/// files that earlier versions of linkopt may have left).
fn check_only_results(dir: &Path, names: &[&str]) -> Result<()> {
    let entries = std::fs::read_dir(dir).map_err(|cause| Error::Io {
        path: dir.to_path_buf(),
        cause,
    })?;
    let mut foreign: Vec<String> = Vec::new();
    for entry in entries.flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        let leftover = name.starts_with('.') && name.contains(".tmp-");
        if !names.contains(&name.as_str()) && !leftover {
            foreign.push(name);
        }
    }
    foreign.sort();
    if foreign.is_empty() {
        return Ok(());
    }
    Err(Error::argument(
        format!("--out {}", dir.display()),
        format!(
            "holds files that are not part of a result set ({}); the set is replaced as one \
             directory, so give a directory of its own",
            foreign.join(", ")
        ),
    ))
}

fn write_staging(staging: &Path, files: &[(&str, Vec<u8>)], faults: &mut Faults) -> Result<()> {
    let io_err = |path: PathBuf| move |cause| Error::Io { path, cause };
    faults
        .step("create the staging directory")
        .and_then(|_| std::fs::create_dir(staging))
        .map_err(io_err(staging.to_path_buf()))?;
    for (name, bytes) in files {
        let path = staging.join(name);
        let mut f = std::fs::File::create(&path).map_err(io_err(path.clone()))?;
        faults
            .step("write a file")
            .and_then(|_| f.write_all(bytes))
            .map_err(io_err(path.clone()))?;
        faults
            .step("flush a file")
            .and_then(|_| f.sync_all())
            .map_err(io_err(path.clone()))?;
    }
    faults
        .step("flush the staging directory")
        .map_err(io_err(staging.to_path_buf()))?;
    sync_dir(staging);
    Ok(())
}

enum Swap {
    /// There was no previous set.
    Fresh,
    /// The previous set now sits at the staging path.
    Exchanged,
    /// The previous set was renamed to this path.
    Renamed(PathBuf),
}

fn swap_in(staging: &Path, target: &Path) -> std::io::Result<Swap> {
    if !target.exists() {
        std::fs::rename(staging, target)?;
        return Ok(Swap::Fresh);
    }
    #[cfg(target_os = "linux")]
    {
        use rustix::fs::{renameat_with, RenameFlags, CWD};
        match renameat_with(CWD, staging, CWD, target, RenameFlags::EXCHANGE) {
            Ok(()) => return Ok(Swap::Exchanged),
            Err(e) if e == rustix::io::Errno::INVAL || e == rustix::io::Errno::NOSYS => {}
            Err(e) => return Err(e.into()),
        }
    }
    let name = target
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let old = parent_of(target).join(format!(".{name}.old-{}", std::process::id()));
    std::fs::rename(target, &old)?;
    if let Err(e) = std::fs::rename(staging, target) {
        let _ = std::fs::rename(&old, target);
        return Err(e);
    }
    Ok(Swap::Renamed(old))
}

/// Remove `.NAME.staging-PID` and `.NAME.old-PID` directories of processes that are gone.
fn remove_stale_staging(parent: &Path, name: &str) {
    let Ok(entries) = std::fs::read_dir(parent) else {
        return;
    };
    for entry in entries.flatten() {
        let file = entry.file_name().to_string_lossy().into_owned();
        let pid = [".staging-", ".old-"].iter().find_map(|tag| {
            file.strip_prefix(&format!(".{name}{tag}"))
                .and_then(|p| p.parse::<u32>().ok())
        });
        if let Some(pid) = pid {
            if pid != std::process::id() && !process_alive(pid) {
                let _ = std::fs::remove_dir_all(entry.path());
            }
        }
    }
}

fn process_alive(pid: u32) -> bool {
    if cfg!(target_os = "linux") {
        Path::new("/proc").join(pid.to_string()).exists()
    } else {
        // Without a way to tell, a staging directory is left alone.
        true
    }
}

/// Flush a directory's entries to disk (best effort: not every platform can).
fn sync_dir(dir: &Path) {
    if let Ok(f) = std::fs::File::open(dir) {
        let _ = f.sync_all();
    }
}

/// The write phase's fault injection (see the module docs).
struct Faults {
    at: Option<(usize, bool)>,
    step: usize,
}

impl Faults {
    fn from_env() -> Self {
        let at = std::env::var("LINKOPT_FAULT").ok().and_then(|v| {
            let (action, k) = v.split_once(':')?;
            let k: usize = k.trim().parse().ok()?;
            match action.trim() {
                "fail" => Some((k, false)),
                "abort" => Some((k, true)),
                _ => None,
            }
        });
        Faults { at, step: 0 }
    }

    fn step(&mut self, what: &str) -> std::io::Result<()> {
        self.step += 1;
        match self.at {
            Some((k, abort)) if k == self.step => {
                if abort {
                    std::process::abort();
                }
                Err(std::io::Error::other(format!(
                    "injected fault at step {k} ({what})"
                )))
            }
            _ => Ok(()),
        }
    }
}
