//! Result sets: the files of one run in one directory, replaced as one unit.
//!
//! A reader of the directory sees either the previous complete set or the new complete
//! set, never a mixture: the new files are written (and flushed) into a staging directory
//! beside the target, `.NAME.staging-TOKEN`, which is then exchanged with the target in one
//! atomic `renameat2(RENAME_EXCHANGE)`; the old set, now under the staging name, is
//! removed. Where the file system cannot exchange (not Linux, or a file system without the
//! call), the target is renamed aside (`.NAME.old-TOKEN`) and the staging directory renamed
//! in its place: between those two renames the directory is briefly absent, but never
//! mixed. The new directory gets the mode, owner and group of the one it replaces.
//!
//! TOKEN is random, and the run first creates `.NAME.lock-TOKEN` exclusively and holds an
//! exclusive `flock` on it until its staging and old directories are gone. A run killed
//! part-way leaves at most those behind; the next run into the same target removes the
//! staging and old directories whose lock file exists and is no longer locked. Liveness is
//! the lock's, not a process id's, so a live run in another PID namespace (or on another
//! host of a file system with working locks) is never cleaned up under it, and a
//! directory without a lock file, which linkopt did not make, is never removed.
//!
//! # Fault injection
//! For tests, the environment variable `LINKOPT_FAULT=fail:K` makes the K-th step of the
//! write phase (1-based: create the staging directory, write each file, flush it, flush
//! the directory, swap, remove the old set) fail with an I/O error, and
//! `LINKOPT_FAULT=abort:K` kills the process there; `LINKOPT_FAULT=occupy:K` plays another
//! run that writes the target first: at step K it creates the target with a file in it.

use crate::error::{Error, Result};
use crate::optim::Status;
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
    let lock = RunLock::create(&parent, &name)?;
    let staging = lock.path("staging");
    let previous = std::fs::metadata(&target).ok();
    let mut faults = Faults::from_env(&target);
    let written = write_staging(&staging, files, &mut faults).map(|()| {
        if let Some(old) = &previous {
            keep_directory_ownership(&staging, old);
        }
    });
    if let Err(e) = written {
        let _ = std::fs::remove_dir_all(&staging);
        return Err(e);
    }
    let io_err = |cause| Error::Io {
        path: target.clone(),
        cause,
    };
    let swapped = faults
        .step("swap")
        .and_then(|_| swap_in(&staging, &target, &lock.path("old"), previous.is_none()));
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
            // A fresh target that appeared during the run: another run got there first.
            if previous.is_none()
                && matches!(cause.raw_os_error(), Some(e) if e == rustix::io::Errno::NOTEMPTY.raw_os_error() || e == rustix::io::Errno::EXIST.raw_os_error())
            {
                return Err(Error::argument(
                    format!("--out {}", dir.display()),
                    "was created by another run (another linkopt writing the same directory) \
                     while this one ran; nothing of this run was written: run it again to \
                     replace that set, or give a directory of its own",
                ));
            }
            return Err(io_err(cause));
        }
    }
    sync_dir(&parent);
    Ok(())
}

/// The `status` of the result set in `dir`, if `dir` holds a complete one: every file of
/// `names` present, `summary.json` readable with a status linkopt knows, and `profile.csv`
/// with one row per element of the summary. A partial or damaged set gives `None`, so it
/// is never trusted.
pub fn complete_status(dir: &Path, names: &[&str]) -> Option<Status> {
    if !names.iter().all(|n| dir.join(n).is_file()) {
        return None;
    }
    let text = std::fs::read_to_string(dir.join("summary.json")).ok()?;
    let value: serde_json::Value = serde_json::from_str(&text).ok()?;
    let status = serde_json::from_value(value.get("status")?.clone()).ok()?;
    if names.contains(&"profile.csv") {
        let n = value.get("n_elements")?.as_u64()? as usize;
        let profile = std::fs::read_to_string(dir.join("profile.csv")).ok()?;
        if profile.lines().count() != n + 1 {
            return None;
        }
    }
    Some(status)
}

/// What [`replace_unless_a_converged_result_is_lost`] did with a result set.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Replacement {
    /// The new result set replaced the directory's content.
    Written,
    /// The run did not converge and the directory held a complete converged result, which
    /// was kept: nothing was written.
    KeptConverged,
}

/// The rule of every optimising command: a run that did not converge never replaces a
/// directory's complete converged result (`existing` reads that result's status, and is
/// asked only when the new run did not converge). Anything else replaces the directory's
/// content as one unit ([`write_result_set`]).
pub fn replace_unless_a_converged_result_is_lost(
    dir: &Path,
    files: &[(&str, Vec<u8>)],
    status: Status,
    existing: impl FnOnce(&Path) -> Option<Status>,
) -> Result<Replacement> {
    if status != Status::Converged && existing(dir) == Some(Status::Converged) {
        return Ok(Replacement::KeptConverged);
    }
    write_result_set(dir, files)?;
    Ok(Replacement::Written)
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

/// The files each kind of result set may hold, the optional ones included (a simulation
/// with and without `[frequency_response]`, an arm with and without a design), each list
/// declared beside its writer: a directory that holds only the files of the kind being
/// written is linkopt's own, and is replaced whatever optional files the earlier run
/// wrote.
const KINDS: &[&[&str]] = &[
    &super::profile::RESULT_FILES,
    &super::simulate::FILES,
    &super::pareto::PARETO_FILES,
    &super::arm::FILES,
    &super::bench::FILES,
];

/// Refuse a directory that holds anything but the files of a result set of the kind being
/// written (and temporary files that earlier versions of linkopt may have left).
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
    let own = KINDS.iter().any(|kind| {
        names.iter().all(|n| kind.contains(n)) && foreign.iter().all(|f| kind.contains(&f.as_str()))
    });
    if own {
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

///
/// A `fresh` target (absent when the run began) is only ever created, never replaced:
/// a set that another run wrote there meanwhile was not seen by this run's checks (the
/// keep-a-converged-result rule among them), so it must not be exchanged away. The rename
/// refuses an existing target atomically (`RENAME_NOREPLACE`; elsewhere `rename`, which
/// refuses a non-empty directory).
fn swap_in(staging: &Path, target: &Path, old: &Path, fresh: bool) -> std::io::Result<Swap> {
    if fresh {
        #[cfg(target_os = "linux")]
        {
            use rustix::fs::{renameat_with, RenameFlags, CWD};
            match renameat_with(CWD, staging, CWD, target, RenameFlags::NOREPLACE) {
                Ok(()) => return Ok(Swap::Fresh),
                Err(e) if e == rustix::io::Errno::INVAL || e == rustix::io::Errno::NOSYS => {}
                Err(e) => return Err(e.into()),
            }
        }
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
    std::fs::rename(target, old)?;
    if let Err(e) = std::fs::rename(staging, target) {
        let _ = std::fs::rename(old, target);
        return Err(e);
    }
    Ok(Swap::Renamed(old.to_path_buf()))
}

/// The lock a run holds on its staging names: the file `.NAME.lock-TOKEN`, created
/// exclusively and locked with `flock` until the run's staging (`.NAME.staging-TOKEN`) and
/// old (`.NAME.old-TOKEN`) directories are gone. Dropping it removes the lock file, then
/// the lock is released when the descriptor closes with the struct.
struct RunLock {
    parent: PathBuf,
    name: String,
    token: String,
    /// Held open (and locked) until the lock is dropped.
    file: std::fs::File,
}

impl RunLock {
    fn create(parent: &Path, name: &str) -> Result<RunLock> {
        let prefix = format!(".{name}.lock-");
        let (file, path) = tempfile::Builder::new()
            .prefix(&prefix)
            .rand_bytes(12)
            .tempfile_in(parent)
            .and_then(|t| t.keep().map_err(|e| e.error))
            .map_err(|cause| Error::Io {
                path: parent.to_path_buf(),
                cause,
            })?;
        let token = path
            .file_name()
            .and_then(|f| f.to_str())
            .and_then(|f| f.strip_prefix(&prefix))
            .unwrap_or_default()
            .to_string();
        let lock = RunLock {
            parent: parent.to_path_buf(),
            name: name.to_string(),
            token,
            file,
        };
        #[cfg(unix)]
        {
            use rustix::fs::{flock, FlockOperation};
            flock(&lock.file, FlockOperation::NonBlockingLockExclusive).map_err(|e| Error::Io {
                path: path.clone(),
                cause: e.into(),
            })?;
        }
        Ok(lock)
    }

    /// `.NAME.KIND-TOKEN` beside the target.
    fn path(&self, kind: &str) -> PathBuf {
        self.parent
            .join(format!(".{}.{kind}-{}", self.name, self.token))
    }
}

impl Drop for RunLock {
    /// The lock file goes once nothing is left under its token; a staging or old directory
    /// that could not be removed keeps its (then unlocked) lock file, so that the next run
    /// into the same target recognises it as linkopt's and removes it.
    fn drop(&mut self) {
        let left = ["staging", "old"]
            .iter()
            .any(|kind| std::fs::symlink_metadata(self.path(kind)).is_ok());
        if !left {
            let _ = std::fs::remove_file(self.path("lock"));
        }
    }
}

/// Remove the staging and old directories of runs into `parent/name` that have ended: those
/// whose lock file exists and can be locked now. A directory without its lock file was not
/// made by linkopt (or by an earlier version that named it by process id) and is left.
fn remove_stale_staging(parent: &Path, name: &str) {
    let Ok(entries) = std::fs::read_dir(parent) else {
        return;
    };
    let prefix = format!(".{name}.lock-");
    for entry in entries.flatten() {
        let file = entry.file_name().to_string_lossy().into_owned();
        let Some(token) = file.strip_prefix(&prefix) else {
            continue;
        };
        if token.is_empty() {
            continue;
        }
        if let Some(lock) = take_abandoned_lock(&entry.path()) {
            for kind in ["staging", "old"] {
                let dir = parent.join(format!(".{name}.{kind}-{token}"));
                // Only a real directory: a link planted under the name is not followed.
                if std::fs::symlink_metadata(&dir).is_ok_and(|m| m.file_type().is_dir()) {
                    let _ = std::fs::remove_dir_all(&dir);
                }
            }
            let _ = std::fs::remove_file(entry.path());
            drop(lock);
        }
    }
}

/// The lock file at `path` opened and locked, if it is a regular file that no live run
/// holds.
fn take_abandoned_lock(path: &Path) -> Option<std::fs::File> {
    #[cfg(unix)]
    {
        use rustix::fs::{flock, FlockOperation};
        use std::os::unix::fs::OpenOptionsExt;
        let file = std::fs::OpenOptions::new()
            .read(true)
            .custom_flags(
                (rustix::fs::OFlags::NOFOLLOW | rustix::fs::OFlags::NONBLOCK).bits() as i32,
            )
            .open(path)
            .ok()?;
        if !file.metadata().ok()?.is_file() {
            return None;
        }
        flock(&file, FlockOperation::NonBlockingLockExclusive).ok()?;
        Some(file)
    }
    #[cfg(not(unix))]
    {
        // Without a lock to test, a staging directory is left alone.
        let _ = path;
        None
    }
}

/// Give the new directory `dir` the mode, owner and group of the one it replaces (best
/// effort: the owner only where the process may give it away). The owner goes first, since
/// a change of owner may clear the set-group-id bit.
fn keep_directory_ownership(dir: &Path, old: &std::fs::Metadata) {
    if let Ok(f) = std::fs::File::open(dir) {
        crate::io::keep_ownership(&f, old);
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
    at: Option<(usize, Fault)>,
    step: usize,
    target: PathBuf,
}

#[derive(Clone, Copy)]
enum Fault {
    Fail,
    Abort,
    Occupy,
}

impl Faults {
    fn from_env(target: &Path) -> Self {
        let at = std::env::var("LINKOPT_FAULT").ok().and_then(|v| {
            let (action, k) = v.split_once(':')?;
            let k: usize = k.trim().parse().ok()?;
            match action.trim() {
                "fail" => Some((k, Fault::Fail)),
                "abort" => Some((k, Fault::Abort)),
                "occupy" => Some((k, Fault::Occupy)),
                _ => None,
            }
        });
        Faults {
            at,
            step: 0,
            target: target.to_path_buf(),
        }
    }

    fn step(&mut self, what: &str) -> std::io::Result<()> {
        self.step += 1;
        match self.at {
            Some((k, fault)) if k == self.step => match fault {
                Fault::Abort => std::process::abort(),
                Fault::Fail => Err(std::io::Error::other(format!(
                    "injected fault at step {k} ({what})"
                ))),
                Fault::Occupy => {
                    std::fs::create_dir_all(&self.target)?;
                    std::fs::write(self.target.join("summary.json"), "{}\n")
                }
            },
            _ => Ok(()),
        }
    }
}
