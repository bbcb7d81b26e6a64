//! Output files: written atomically when they are regular files, written through when they
//! are something else (a FIFO, a terminal, a device), never written over an input.

use crate::error::{Error, Result};
use std::io::Write;
use std::path::{Path, PathBuf};

/// The largest input file linkopt reads: problem files, profiles, torque tables and shard
/// pieces are kilobytes to a few megabytes; a cap keeps `/dev/zero` or a runaway file from
/// filling the memory.
pub const INPUT_SIZE_CAP: u64 = 64 * 1024 * 1024;

/// Write `bytes` to `path` so that readers see either the old file or the complete new one:
/// the data goes to a temporary file in the same directory, is flushed to disk and then
/// renamed over the target. A failure leaves the old file untouched. See
/// [`write_atomic_group`].
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    write_atomic_group(&[(path, bytes)])
}

/// Write several files as one unit: every file's new content is written and flushed to a
/// temporary beside it before the first is renamed into place, so that a full disk or an
/// I/O error leaves every old file as it was, and the renames follow one another
/// directly.
///
/// The temporaries cannot be aimed elsewhere: on Linux each is an unnamed `O_TMPFILE`
/// (a killed run leaves nothing behind), linked in under a random name only at the
/// moment of its rename; elsewhere, or where the file system has no unnamed files, it is
/// created exclusively (`O_CREAT | O_EXCL`, which never follows a link) under an
/// unpredictable name. A file that is replaced keeps its permission bits (and, where the
/// process may set them, its owner and group); a new one gets `0666` less the umask.
pub fn write_atomic_group(files: &[(&Path, &[u8])]) -> Result<()> {
    let mut staged = Vec::with_capacity(files.len());
    for (path, bytes) in files {
        staged.push(Staged::write(path, bytes)?);
    }
    for s in staged {
        s.commit()?;
    }
    Ok(())
}

/// One file's new content, written and flushed, waiting to be renamed into place.
struct Staged {
    target: PathBuf,
    dir: PathBuf,
    name: String,
    temporary: Temporary,
}

enum Temporary {
    /// An unnamed file (Linux `O_TMPFILE`).
    #[cfg(target_os = "linux")]
    Unnamed(std::fs::File),
    /// A named temporary, removed if it is dropped.
    Named(tempfile::NamedTempFile),
}

impl Staged {
    fn write(path: &Path, bytes: &[u8]) -> Result<Staged> {
        let io_err = |cause| Error::Io {
            path: path.to_path_buf(),
            cause,
        };
        let dir = match path.parent() {
            Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
            _ => PathBuf::from("."),
        };
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| "output".to_string());
        std::fs::create_dir_all(&dir).map_err(io_err)?;
        let previous = std::fs::symlink_metadata(path)
            .ok()
            .filter(|m| m.file_type().is_file());
        let mut temporary = Temporary::create(&dir, &name).map_err(io_err)?;
        let file = temporary.file();
        if let Some(old) = &previous {
            keep_ownership(file, old);
        }
        file.write_all(bytes)
            .and_then(|_| file.sync_all())
            .map_err(io_err)?;
        Ok(Staged {
            target: path.to_path_buf(),
            dir,
            name,
            temporary,
        })
    }

    fn commit(self) -> Result<()> {
        let io_err = |cause| Error::Io {
            path: self.target.clone(),
            cause,
        };
        match self.temporary {
            #[cfg(target_os = "linux")]
            Temporary::Unnamed(file) => {
                link_unnamed(&file, &self.dir, &self.name, &self.target).map_err(io_err)
            }
            Temporary::Named(tmp) => tmp
                .persist(&self.target)
                .map(|_| ())
                .map_err(|e| io_err(e.error)),
        }
    }
}

impl Temporary {
    fn create(dir: &Path, name: &str) -> std::io::Result<Temporary> {
        #[cfg(target_os = "linux")]
        {
            use rustix::fs::{openat, Mode, OFlags, CWD};
            match openat(
                CWD,
                dir,
                OFlags::TMPFILE | OFlags::WRONLY | OFlags::CLOEXEC,
                Mode::from_raw_mode(0o666),
            ) {
                Ok(fd) => return Ok(Temporary::Unnamed(std::fs::File::from(fd))),
                // No unnamed files on this file system (or kernel): a named temporary.
                Err(e)
                    if e == rustix::io::Errno::OPNOTSUPP
                        || e == rustix::io::Errno::ISDIR
                        || e == rustix::io::Errno::INVAL
                        || e == rustix::io::Errno::NOENT => {}
                Err(e) => return Err(e.into()),
            }
        }
        let prefix = format!(".{name}.");
        let mut builder = tempfile::Builder::new();
        builder.prefix(&prefix).suffix(".tmp");
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            // tempfile's own default is 0600; an output is as readable as any file the
            // user makes (the umask applies).
            builder.permissions(std::fs::Permissions::from_mode(0o666));
        }
        builder.tempfile_in(dir).map(Temporary::Named)
    }

    fn file(&mut self) -> &mut std::fs::File {
        match self {
            #[cfg(target_os = "linux")]
            Temporary::Unnamed(f) => f,
            Temporary::Named(t) => t.as_file_mut(),
        }
    }
}

/// Give an unnamed file a name in `dir`, `.NAME.RANDOM.tmp` (tempfile's names, retried
/// where one exists), and rename it over `target`. `linkat` never replaces an existing
/// name and never follows a link there; the name is removed again if the rename fails.
#[cfg(target_os = "linux")]
fn link_unnamed(
    file: &std::fs::File,
    dir: &Path,
    name: &str,
    target: &Path,
) -> std::io::Result<()> {
    use rustix::fs::{linkat, AtFlags, CWD};
    use std::os::fd::AsRawFd;
    let proc_path = format!("/proc/self/fd/{}", file.as_raw_fd());
    let prefix = format!(".{name}.");
    let linked = tempfile::Builder::new()
        .prefix(&prefix)
        .suffix(".tmp")
        .make_in(dir, |path| {
            // Through /proc (any user); with AT_EMPTY_PATH where /proc is not mounted
            // (needs CAP_DAC_READ_SEARCH).
            linkat(CWD, proc_path.as_str(), CWD, path, AtFlags::SYMLINK_FOLLOW)
                .or_else(|e| {
                    if e == rustix::io::Errno::EXIST {
                        Err(e)
                    } else {
                        linkat(file, "", CWD, path, AtFlags::EMPTY_PATH)
                    }
                })
                .map_err(std::io::Error::from)
        })?;
    linked.persist(target).map(|_| ()).map_err(|e| e.error)
}

/// Give `file` the owner, group and mode of `old` (best effort: only a privileged process
/// may give a file away; the mode is set after the owner, since a change of owner may
/// clear the set-id bits).
pub(crate) fn keep_ownership(file: &std::fs::File, old: &std::fs::Metadata) {
    #[cfg(unix)]
    {
        use std::os::unix::fs::{MetadataExt, PermissionsExt};
        if let Ok(now) = file.metadata() {
            if now.uid() != old.uid() || now.gid() != old.gid() {
                let _ = std::os::unix::fs::fchown(file, Some(old.uid()), Some(old.gid()));
            }
        }
        let _ = file.set_permissions(std::fs::Permissions::from_mode(old.mode() & 0o7777));
    }
    #[cfg(not(unix))]
    {
        let _ = (file, old);
    }
}

/// Read an input file's text: a regular file (or a link to one) of at most
/// [`INPUT_SIZE_CAP`] bytes. A FIFO, device or directory is refused before anything is
/// read from it (it is opened without blocking, so a FIFO with no writer does not hang the
/// run), and so is a longer file.
pub fn read_input(path: &Path) -> Result<String> {
    let bytes = read_input_bytes(path)?;
    String::from_utf8(bytes).map_err(|_| Error::Io {
        path: path.to_path_buf(),
        cause: std::io::Error::new(std::io::ErrorKind::InvalidData, "is not UTF-8 text"),
    })
}

/// [`read_input`] for bytes.
pub fn read_input_bytes(path: &Path) -> Result<Vec<u8>> {
    read_capped(path, true)
}

/// [`read_input_bytes`] for a file that must itself be a regular file, not a link: the
/// pieces that `merge` combines, where a link planted in a shard's directory would copy
/// whatever it points at into the merged result.
pub fn read_piece_bytes(path: &Path) -> Result<Vec<u8>> {
    read_capped(path, false)
}

fn read_capped(path: &Path, follow_links: bool) -> Result<Vec<u8>> {
    use std::io::Read;
    let io_err = |cause| Error::Io {
        path: path.to_path_buf(),
        cause,
    };
    let refuse = |reason: String| {
        io_err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            reason,
        ))
    };
    let mut options = std::fs::OpenOptions::new();
    options.read(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        let mut flags = rustix::fs::OFlags::NONBLOCK;
        if !follow_links {
            flags |= rustix::fs::OFlags::NOFOLLOW;
        }
        options.custom_flags(flags.bits() as i32);
    }
    #[cfg(not(unix))]
    let _ = follow_links;
    let file = options.open(path).map_err(|cause| {
        if !follow_links
            && std::fs::symlink_metadata(path).is_ok_and(|m| m.file_type().is_symlink())
        {
            refuse(
                "is a symbolic link; a merged piece must be the regular file its run wrote".into(),
            )
        } else {
            io_err(cause)
        }
    })?;
    let meta = file.metadata().map_err(io_err)?;
    if !meta.is_file() {
        let kind = if meta.is_dir() {
            "a directory"
        } else {
            "not a regular file (a FIFO, socket or device)"
        };
        return Err(refuse(format!("is {kind}; give a file")));
    }
    if meta.len() > INPUT_SIZE_CAP {
        return Err(refuse(format!(
            "is {} bytes, more than the {} MB linkopt reads from one input file",
            meta.len(),
            INPUT_SIZE_CAP / (1024 * 1024)
        )));
    }
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    // A file that grows while it is read (or lies about its length) still stops at the cap.
    file.take(INPUT_SIZE_CAP + 1)
        .read_to_end(&mut bytes)
        .map_err(io_err)?;
    if bytes.len() as u64 > INPUT_SIZE_CAP {
        return Err(refuse(format!(
            "grew past the {} MB linkopt reads from one input file",
            INPUT_SIZE_CAP / (1024 * 1024)
        )));
    }
    Ok(bytes)
}

/// Where an output given on the command line goes.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum OutputTarget {
    /// `-`: standard output.
    Stdout,
    /// A regular file (or one still to be made): replaced atomically.
    File(PathBuf),
    /// A FIFO, terminal or device: written through, never replaced.
    Stream(PathBuf),
}

/// Decide where an output `path` goes, refusing one that is (or links to) one of `inputs`
/// and one that is a directory. `option` names the flag in messages.
pub fn output_target(path: &Path, option: &str, inputs: &[&Path]) -> Result<OutputTarget> {
    if path.as_os_str() == "-" {
        return Ok(OutputTarget::Stdout);
    }
    let refuse = |reason: String| Error::argument(format!("{option} {}", path.display()), reason);
    let meta = match std::fs::symlink_metadata(path) {
        Ok(m) => m,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Ok(OutputTarget::File(path.to_path_buf()))
        }
        Err(cause) => {
            return Err(Error::Io {
                path: path.to_path_buf(),
                cause,
            })
        }
    };
    // A link is followed, so that the link stays and its target is written.
    let (real, meta) = if meta.file_type().is_symlink() {
        let real = std::fs::canonicalize(path)
            .map_err(|_| refuse("is a symbolic link to nothing; give its target".into()))?;
        let meta = std::fs::metadata(&real).map_err(|cause| Error::Io {
            path: real.clone(),
            cause,
        })?;
        (real, meta)
    } else {
        (path.to_path_buf(), meta)
    };
    for input in inputs {
        if same_file(&real, input) {
            return Err(refuse(format!(
                "is the input file {}: linkopt does not write over its input",
                input.display()
            )));
        }
    }
    let kind = meta.file_type();
    if kind.is_dir() {
        return Err(refuse("is a directory; give a file name".into()));
    }
    if kind.is_file() {
        Ok(OutputTarget::File(real))
    } else {
        Ok(OutputTarget::Stream(real))
    }
}

/// Whether two paths name the same existing file (same device and inode).
pub fn same_file(a: &Path, b: &Path) -> bool {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        match (std::fs::metadata(a), std::fs::metadata(b)) {
            (Ok(x), Ok(y)) => x.dev() == y.dev() && x.ino() == y.ino(),
            _ => false,
        }
    }
    #[cfg(not(unix))]
    {
        match (std::fs::canonicalize(a), std::fs::canonicalize(b)) {
            (Ok(x), Ok(y)) => x == y,
            _ => false,
        }
    }
}

/// Write `bytes` to `target`.
pub fn write_output(target: &OutputTarget, bytes: &[u8]) -> Result<()> {
    match target {
        OutputTarget::Stdout => {
            let mut out = std::io::stdout().lock();
            out.write_all(bytes)
                .and_then(|_| out.flush())
                .map_err(|cause| Error::Io {
                    path: PathBuf::from("<standard output>"),
                    cause,
                })
        }
        OutputTarget::File(path) => write_atomic(path, bytes),
        OutputTarget::Stream(path) => {
            let io_err = |cause| Error::Io {
                path: path.clone(),
                cause,
            };
            let mut f = std::fs::OpenOptions::new()
                .write(true)
                .open(path)
                .map_err(io_err)?;
            f.write_all(bytes).and_then(|_| f.flush()).map_err(io_err)
        }
    }
}

/// JSON text with a trailing newline.
pub fn to_json<T: serde::Serialize>(value: &T) -> String {
    let mut s = serde_json::to_string_pretty(value).expect("report types serialise");
    s.push('\n');
    s
}

/// The error of a CSV writer (writing to memory fails only on bad records).
pub fn csv_error(e: impl std::fmt::Display) -> Error {
    Error::Numerical {
        routine: "CSV writer",
        reason: e.to_string(),
    }
}
