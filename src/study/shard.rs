//! Splitting a study into independent pieces (`--shard K/N`) and merging their outputs.
//!
//! A shard computes a contiguous share of the study's items (payload ratios of a sweep,
//! points of a Pareto front, starts of a multi-start run) and writes what a whole run
//! would, for its share; `linkopt merge` combines the pieces into exactly the bytes of the
//! whole run (the clock in `summary.json` aside).

use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};

/// Shard `index` (1-based) of `count`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl Shard {
    /// The whole study.
    pub const WHOLE: Shard = Shard { index: 1, count: 1 };

    /// Parse `K/N` (1 ≤ K ≤ N).
    pub fn parse(text: &str) -> Result<Shard> {
        let bad = || {
            Error::argument(
                format!("--shard {text}"),
                "expected K/N with 1 ≤ K ≤ N, for example 2/3",
            )
        };
        let (k, n) = text.split_once('/').ok_or_else(bad)?;
        let (index, count): (usize, usize) = (
            k.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        if count == 0 || index == 0 || index > count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }

    pub fn is_whole(&self) -> bool {
        self.count == 1
    }

    /// Refuse a split into more shares than there are items (`what`, plural): some
    /// shares would be empty and the pieces could never be merged. With N ≤ total every
    /// share holds at least one item.
    pub fn check_items(&self, total: usize, what: &str) -> Result<()> {
        if self.count > total {
            return Err(Error::argument(
                format!("--shard {}/{}", self.index, self.count),
                format!(
                    "{} shares of {total} {what} leave some empty, and the pieces of such a \
                     split could never be merged: use at most {total} shards",
                    self.count
                ),
            ));
        }
        Ok(())
    }

    /// The items (0-based) of `total` this shard computes: a contiguous share, the shares
    /// of all shards covering 0 … total − 1 once.
    pub fn range(&self, total: usize) -> std::ops::Range<usize> {
        let start = (self.index - 1) * total / self.count;
        let end = self.index * total / self.count;
        start..end
    }
}

/// Shards K = 1 … N of one N, each once.
pub fn check_shards(shards: &[Shard]) -> Result<()> {
    let count = shards.first().map_or(1, |s| s.count);
    let mut indices: Vec<usize> = shards.iter().map(|s| s.index).collect();
    indices.sort_unstable();
    if shards.iter().any(|s| s.count != count) || indices != (1..=count).collect::<Vec<_>>() {
        return Err(Error::argument(
            "merge",
            format!(
                "needs shards 1 … N of one split, each once; got {}",
                shards
                    .iter()
                    .map(|s| format!("{}/{}", s.index, s.count))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        ));
    }
    Ok(())
}

/// What makes two shards pieces of one study, recorded in every shard's output and
/// compared by `merge`: the problem file's content (not its path, so that `./p.toml` and
/// `p.toml` agree and a file edited between shards is caught), the design files a sweep
/// reads, the element count, the shard count and the linkopt version that computed it.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudyIdentity {
    /// SHA-256 of the problem file's text, hexadecimal.
    pub problem_sha256: String,
    /// SHA-256 of each design file (`sweep --design`), in the order given.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub designs_sha256: Vec<String>,
    pub elements: usize,
    pub shards: usize,
    pub linkopt_version: String,
}

impl StudyIdentity {
    pub fn new(problem_sha256: &str, elements: usize, shards: usize) -> StudyIdentity {
        StudyIdentity {
            problem_sha256: problem_sha256.to_string(),
            designs_sha256: Vec::new(),
            elements,
            shards,
            linkopt_version: env!("CARGO_PKG_VERSION").to_string(),
        }
    }
}

/// SHA-256 of `bytes`, as lower-case hexadecimal.
pub fn sha256_hex(bytes: &[u8]) -> String {
    use sha2::Digest;
    use std::fmt::Write;
    let mut hex = String::with_capacity(64);
    for b in sha2::Sha256::digest(bytes) {
        let _ = write!(hex, "{b:02x}");
    }
    hex
}

/// Whether `bytes` are the piece whose seal records SHA-256 `sha256`; `Err` carries the
/// data rows (lines below the header) found, for a message beside the rows the seal
/// records. The checksum decides: a piece with the recorded bytes has the recorded rows.
pub fn check_seal(bytes: &[u8], sha256: &str) -> std::result::Result<(), usize> {
    if sha256_hex(bytes) == sha256 {
        return Ok(());
    }
    let lines = bytes
        .split(|b| *b == b'\n')
        .filter(|l| !l.is_empty())
        .count();
    Err(lines.saturating_sub(1))
}

/// Check that every piece records the same study as the first; `pieces` are (name of the
/// piece for messages, its identity if it records one).
pub fn check_same_study(pieces: &[(String, Option<StudyIdentity>)]) -> Result<()> {
    let mut first: Option<(&str, &StudyIdentity)> = None;
    for (name, id) in pieces {
        let Some(id) = id else {
            return Err(Error::argument(
                "merge",
                format!(
                    "{name} records no study identity (a piece written by an older linkopt, \
                     or not a shard's output): run the shard again"
                ),
            ));
        };
        match first {
            None => first = Some((name, id)),
            Some((first_name, f)) if f != id => {
                let what = if f.problem_sha256 != id.problem_sha256 {
                    "problem files of different content"
                } else if f.designs_sha256 != id.designs_sha256 {
                    "different design files"
                } else if f.elements != id.elements {
                    "different element counts"
                } else if f.shards != id.shards {
                    "different shard counts"
                } else {
                    "different linkopt versions"
                };
                return Err(Error::argument(
                    "merge",
                    format!("{name} and {first_name} are shards of different studies: {what}"),
                ));
            }
            Some(_) => {}
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shares_cover_every_item_once() {
        for total in [0, 1, 5, 11, 16] {
            for count in 1..=7 {
                let mut covered = Vec::new();
                for index in 1..=count {
                    covered.extend(Shard { index, count }.range(total));
                }
                assert_eq!(covered, (0..total).collect::<Vec<_>>());
            }
        }
        assert!(Shard::parse("0/3").is_err());
        assert!(Shard::parse("4/3").is_err());
        assert!(Shard::parse("x").is_err());
        assert_eq!(Shard::parse("2/3").unwrap(), Shard { index: 2, count: 3 });
    }
}
