//! Multi-start: the same formulation from several seeded start designs, in parallel, the
//! best kept.
//!
//! Start 1 is the file's start design, run as the single run is (through the coarse levels
//! of `app::coarse_to_fine`); starts 2 … N multiply the reference design element by
//! element by factors drawn uniformly from [0.4, 1.8] (xorshift, seeded with `seed` and the
//! start number, so start k is the same whatever N and the thread count) and begin on the
//! full mesh. Each start is then projected onto the bounds and scaled to the mass budget as
//! every start is. The
//! best run is the converged one with the lowest objective (ties: the lowest start
//! number); distinct optima are counted among converged runs whose objectives differ by
//! more than [`DISTINCT_TOLERANCE`] relative.

use serde::{Deserialize, Serialize};

/// Relative difference of objectives that makes two optima distinct.
pub const DISTINCT_TOLERANCE: f64 = 1e-6;

/// A start design for start `k` (1-based) of a multi-start run.
pub fn start_design(file_start: &[f64], reference: &[f64], seed: u64, k: usize) -> Vec<f64> {
    if k == 1 {
        return file_start.to_vec();
    }
    let mut rng =
        crate::linalg::XorShift::new(seed ^ (k as u64).wrapping_mul(0xD1B5_4A32_D192_ED03));
    reference
        .iter()
        .map(|&x| x * (0.4 + 1.4 * rng.unit()))
        .collect()
}

/// One start's outcome, as `summary.json` lists it.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct StartOutcome {
    /// 1-based.
    pub start: usize,
    pub status: crate::optim::Status,
    /// The program's objective (scaled as the optimiser sees it: lower is better).
    pub objective: f64,
    pub iterations: usize,
}

/// The multi-start part of `summary.json`.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct MultiStartSummary {
    pub starts: usize,
    pub seed: u64,
    /// The share of the starts this run computed (sharded runs only).
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub shard: Option<crate::study::shard::Shard>,
    /// Objective values among converged starts that differ by more than the tolerance.
    pub distinct_optima: usize,
    /// The start (1-based) whose optimum is reported.
    pub best_start: usize,
    pub outcomes: Vec<StartOutcome>,
    /// A shard's study, which `merge` checks the shards against each other by.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub study: Option<crate::study::shard::StudyIdentity>,
    /// A shard's other result files and their SHA-256, which `merge` checks the piece it
    /// copies against.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub files_sha256: Option<std::collections::BTreeMap<String, String>>,
}

/// The index (into `outcomes`) of the best outcome and the number of distinct converged
/// optima.
pub fn best_and_distinct(outcomes: &[StartOutcome]) -> (usize, usize) {
    let converged: Vec<&StartOutcome> = outcomes
        .iter()
        .filter(|o| o.status == crate::optim::Status::Converged)
        .collect();
    let pool: Vec<&StartOutcome> = if converged.is_empty() {
        outcomes.iter().collect()
    } else {
        converged.clone()
    };
    let best = pool
        .iter()
        .min_by(|a, b| {
            a.objective
                .total_cmp(&b.objective)
                .then(a.start.cmp(&b.start))
        })
        .and_then(|best| outcomes.iter().position(|o| o.start == best.start))
        .unwrap_or(0);
    let mut values: Vec<f64> = converged.iter().map(|o| o.objective).collect();
    values.sort_by(f64::total_cmp);
    let mut distinct = 0;
    let mut last: Option<f64> = None;
    for v in values {
        if last
            .is_none_or(|l| (v - l).abs() > DISTINCT_TOLERANCE * l.abs().max(v.abs()).max(1e-300))
        {
            distinct += 1;
            last = Some(v);
        }
    }
    (best, distinct)
}
