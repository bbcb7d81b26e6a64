//! Multi-start: the same formulation from several seeded start designs, in parallel, the
//! best kept.
//!
//! Start 1 is the file's start design; starts 2 … N multiply the reference design element
//! by element by factors drawn uniformly from [0.4, 1.8] (xorshift, seeded with `seed` and
//! the start number, so start k is the same whatever N and the thread count). Each start is
//! then projected onto the bounds and scaled to the mass budget as every start is. The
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
    let mut rng = crate::rng::XorShift::new(seed ^ (k as u64).wrapping_mul(0xD1B5_4A32_D192_ED03));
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
    pub status: String,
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
    pub shard: Option<crate::shard::Shard>,
    /// Objective values among converged starts that differ by more than the tolerance.
    pub distinct_optima: usize,
    /// The start (1-based) whose optimum is reported.
    pub best_start: usize,
    pub outcomes: Vec<StartOutcome>,
    /// A shard's study, which `merge` checks the shards against each other by.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub study: Option<crate::shard::StudyIdentity>,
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
        .filter(|o| o.status == "converged")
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

/// Merge the result sets of a multi-start run's shards (directories): the result set of
/// the shard that holds the best start, its `summary.json` rewritten with every start's
/// outcome, exactly as the whole run writes it.
pub fn merge_multistart(
    dirs: &[std::path::PathBuf],
) -> crate::Result<Vec<(&'static str, Vec<u8>)>> {
    use crate::error::Error;
    let mut summaries = Vec::new();
    for dir in dirs {
        let path = dir.join("summary.json");
        let text = crate::io::read_piece_bytes(&path)?;
        let value: serde_json::Value = serde_json::from_slice(&text).map_err(|e| Error::Parse {
            file: path.display().to_string(),
            message: e.to_string(),
        })?;
        let ms: MultiStartSummary = value
            .get("multistart")
            .cloned()
            .ok_or_else(|| Error::Invalid {
                file: Some(path.display().to_string()),
                field: "multistart".into(),
                reason: "missing: not the result of a multi-start run".into(),
            })
            .and_then(|v| {
                serde_json::from_value(v).map_err(|e| Error::Parse {
                    file: path.display().to_string(),
                    message: e.to_string(),
                })
            })?;
        summaries.push((dir.clone(), value, ms));
    }
    let shards: Vec<crate::shard::Shard> = summaries
        .iter()
        .map(|(_, _, m)| m.shard.unwrap_or(crate::shard::Shard::WHOLE))
        .collect();
    let studies: Vec<(String, Option<crate::shard::StudyIdentity>)> = summaries
        .iter()
        .map(|(d, _, m)| (d.display().to_string(), m.study.clone()))
        .collect();
    crate::shard::check_same_study(&studies)?;
    crate::shard::check_shards(&shards)?;
    let (starts, seed) = (summaries[0].2.starts, summaries[0].2.seed);
    if summaries
        .iter()
        .any(|(_, _, m)| m.starts != starts || m.seed != seed)
    {
        return Err(Error::argument(
            "merge",
            "the directories are shards of different multi-start runs",
        ));
    }
    let mut outcomes: Vec<StartOutcome> = summaries
        .iter()
        .flat_map(|(_, _, m)| m.outcomes.iter().cloned())
        .collect();
    outcomes.sort_by_key(|o| o.start);
    if outcomes.iter().map(|o| o.start).collect::<Vec<_>>() != (1..=starts).collect::<Vec<_>>() {
        return Err(Error::argument(
            "merge",
            format!("the shards do not hold each of the {starts} starts once"),
        ));
    }
    let (best, distinct) = best_and_distinct(&outcomes);
    let best_start = outcomes[best].start;
    let (dir, mut summary, best_shard) = summaries
        .into_iter()
        .find(|(_, _, m)| m.outcomes.iter().any(|o| o.start == best_start))
        .expect("a shard holds the best start");
    let merged = MultiStartSummary {
        starts,
        seed,
        shard: None,
        distinct_optima: distinct,
        best_start,
        outcomes,
        study: None,
        files_sha256: None,
    };
    let object = summary.as_object_mut().expect("summary.json is an object");
    object.insert("distinct_optima".into(), distinct.into());
    object.insert("best_start".into(), best_start.into());
    object.insert(
        "multistart".into(),
        serde_json::to_value(&merged).expect("serialisable"),
    );
    // The piece copied must be the one its shard wrote: each file against its recorded
    // checksum (a profile with the recorded bytes has a row per element).
    let sealed = best_shard.files_sha256.unwrap_or_default();
    let mut files = Vec::new();
    for name in crate::export::RESULT_FILES {
        let bytes = if name == "summary.json" {
            crate::io::to_json(&summary).into_bytes()
        } else {
            let path = dir.join(name);
            let bytes = crate::io::read_piece_bytes(&path)?;
            let refuse = |reason: String| Error::Invalid {
                file: Some(path.display().to_string()),
                field: name.to_string(),
                reason,
            };
            match sealed
                .get(name)
                .map(|sha| crate::shard::check_seal(&bytes, sha))
            {
                Some(Ok(())) => {}
                Some(Err(rows)) => {
                    return Err(refuse(format!(
                        "differs from the file its shard wrote (truncated or altered; {rows} \
                         rows below its header): run the shard again"
                    )))
                }
                None => {
                    return Err(refuse(
                        "has no checksum in the shard's summary.json: run the shard again".into(),
                    ))
                }
            }
            bytes
        };
        files.push((name, bytes));
    }
    Ok(files)
}
