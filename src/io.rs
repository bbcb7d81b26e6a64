//! Output files: written atomically when they are regular files, written through when they
//! are something else (a FIFO, a terminal, a device), never written over an input.

use crate::error::{Error, Result};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Write `bytes` to `path` so that readers see either the old file or the complete new one:
/// the data goes to a temporary file in the same directory, is flushed to disk and then
/// renamed over the target. A failure leaves the old file untouched.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let io_err = |cause| Error::Io {
        path: path.to_path_buf(),
        cause,
    };
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => std::path::PathBuf::from("."),
    };
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "output".to_string());
    let tmp = dir.join(format!(".{name}.tmp-{}", std::process::id()));
    let result = (|| {
        std::fs::create_dir_all(&dir)?;
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.map_err(io_err)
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
