//! What the command-line tests share: the binary (with no fault injection unless a test
//! asks for it), a scratch directory per test binary and name, and output helpers.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The `linkopt` binary, `LINKOPT_FAULT` cleared (a test that injects faults sets it on
/// the command it builds).
pub fn linkopt() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_linkopt"));
    c.env_remove("LINKOPT_FAULT");
    c
}

/// `linkopt ARGS…`, run to its end.
pub fn run(args: &[&str]) -> Output {
    linkopt().args(args).output().unwrap()
}

/// A fresh, empty directory for this test binary's test `name`.
pub fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!(
        "linkopt-{}-{name}-{}",
        env!("CARGO_CRATE_NAME"),
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A path as the `&str` an argument list takes.
pub fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}
