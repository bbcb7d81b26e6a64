//! The library's layer order, checked: a module may use its own layer and the layers
//! below it, never one above. The order (lowest first):
//!
//! 0. `error`, `linalg`, `io`, `shipped`: the error type, the shared vector kernels and seeded generator, file
//!    primitives and the shipped problem texts;
//! 1. `optim` (nonlinear programs and their solvers) and `fem` (elements, assembly, chain
//!    coordinates): neither knows the other;
//! 2. `analysis`, `sensitivity`, `hessian`, `dynamics`: what is computed on a model;
//! 3. `arm`: the arm model and its analyses;
//! 4. `study`: cases, responses, formulations, multi-start and shard bookkeeping;
//! 5. `spec`: the problem files, the only layer that knows their field names;
//! 6. `app`: what each command computes, returned as typed outcomes;
//! 7. `output`: every file and every printed line, written from those outcomes.
//!
//! `main.rs` (the command line) sits above them all and `lib.rs` only declares them.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

const LAYERS: &[&[&str]] = &[
    &["error", "linalg", "io", "shipped"],
    &["optim", "fem"],
    &["analysis", "sensitivity", "hessian", "dynamics"],
    &["arm"],
    &["study"],
    &["spec"],
    &["app"],
    &["output"],
];

fn layer_of(module: &str) -> Option<usize> {
    // `crate::Error` and `crate::Result` are the error module's, re-exported at the root.
    let module = match module {
        "Error" | "Result" => "error",
        other => other,
    };
    LAYERS.iter().position(|l| l.contains(&module))
}

fn rust_files(dir: &Path, found: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            rust_files(&path, found);
        } else if path.extension().is_some_and(|e| e == "rs") {
            found.push(path);
        }
    }
}

/// The top-level modules a source text names as `crate::NAME` (also inside
/// `use crate::{A, B::…}`), comments left out.
fn used_modules(text: &str) -> Vec<String> {
    let code: String = text
        .lines()
        .map(|l| match l.find("//") {
            Some(i) => &l[..i],
            None => l,
        })
        .collect::<Vec<_>>()
        .join("\n");
    let mut used = Vec::new();
    let mut rest = code.as_str();
    while let Some(i) = rest.find("crate::") {
        let after = &rest[i + "crate::".len()..];
        if let Some(group) = after.strip_prefix('{') {
            // `crate::{a::b, c}`: the first names at depth zero.
            let mut depth = 0usize;
            let mut name = String::new();
            let mut at_start = true;
            for ch in group.chars() {
                match ch {
                    '{' => depth += 1,
                    '}' if depth == 0 => break,
                    '}' => depth -= 1,
                    ',' if depth == 0 => at_start = true,
                    c if at_start && depth == 0 && (c.is_alphanumeric() || c == '_') => {
                        name.push(c)
                    }
                    _ if !name.is_empty() => {
                        used.push(std::mem::take(&mut name));
                        at_start = false;
                    }
                    _ => {}
                }
            }
            if !name.is_empty() {
                used.push(name);
            }
        } else {
            let name: String = after
                .chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_')
                .collect();
            used.push(name);
        }
        rest = after;
    }
    used
}

#[test]
fn no_module_uses_a_layer_above_its_own() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    files.sort();
    let mut climbing: BTreeMap<String, Vec<String>> = BTreeMap::new();
    let mut unplaced = Vec::new();
    for file in &files {
        let relative = file.strip_prefix(&src).unwrap();
        let top = relative.components().next().unwrap().as_os_str();
        let top = top.to_string_lossy();
        let module = top.trim_end_matches(".rs");
        if module == "lib" || module == "main" || module == "assets" {
            continue;
        }
        let Some(own) = layer_of(module) else {
            unplaced.push(module.to_string());
            continue;
        };
        let text = std::fs::read_to_string(file).unwrap();
        for used in used_modules(&text) {
            match layer_of(&used) {
                Some(l) if l > own => climbing
                    .entry(relative.display().to_string())
                    .or_default()
                    .push(format!("{used} (layer {l} above {module}'s {own})")),
                Some(_) => {}
                None => unplaced.push(format!("{used} (used by {})", relative.display())),
            }
        }
    }
    unplaced.sort();
    unplaced.dedup();
    assert!(
        unplaced.is_empty(),
        "modules without a layer in tests/layers.rs: {unplaced:?}"
    );
    assert!(
        climbing.is_empty(),
        "imports that climb the layer order:\n{}",
        climbing
            .iter()
            .map(|(f, u)| format!("  {f}: {}", u.join(", ")))
            .collect::<Vec<_>>()
            .join("\n")
    );
}

#[test]
fn the_checker_sees_grouped_and_plain_paths() {
    let text = "use crate::{fem::Link, optim::{Sqp, Status}, error};\n\
                // crate::output in a comment\n\
                let x = crate::study::cases::X;";
    assert_eq!(used_modules(text), ["fem", "optim", "error", "study"]);
}
