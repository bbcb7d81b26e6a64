//! `merge`: the pieces of a sharded run combined into the whole run's output. Sweep pieces
//! are CSV files (each with its seal beside it); Pareto and multi-start pieces are result
//! directories, told apart by `pareto.json`.

use crate::error::{Error, Result};
use std::path::PathBuf;

/// The whole run's output, ready to be written.
#[derive(Clone, Debug)]
pub enum Merged {
    /// A sweep's CSV (`--out FILE`).
    SweepCsv(Vec<u8>),
    /// A Pareto front's or a multi-start run's result set (`--out DIR`).
    ResultSet(Vec<(&'static str, Vec<u8>)>),
}

/// Merge the pieces: all sweep CSV files, or all result directories of one kind.
pub fn merge_pieces(pieces: &[PathBuf]) -> Result<Merged> {
    let all_dirs = pieces.iter().all(|p| p.is_dir());
    if !all_dirs && pieces.iter().any(|p| p.is_dir()) {
        return Err(Error::argument(
            "PIECES",
            "give either sweep CSV files or result directories, not both",
        ));
    }
    if !all_dirs {
        return Ok(Merged::SweepCsv(super::sweep::merge_sweep_csvs(pieces)?));
    }
    Ok(Merged::ResultSet(
        if pieces[0].join("pareto.json").is_file() {
            super::pareto::merge_pareto(pieces)?
        } else {
            super::multistart::merge_multistart(pieces)?
        },
    ))
}
