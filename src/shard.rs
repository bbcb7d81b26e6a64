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
