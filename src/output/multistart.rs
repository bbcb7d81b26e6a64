//! The merge of a multi-start run's shards: the result set of the shard that holds the
//! best start, its `summary.json` listing every start.

use crate::study::multistart::{best_and_distinct, MultiStartSummary, StartOutcome};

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
    let shards: Vec<crate::study::shard::Shard> = summaries
        .iter()
        .map(|(_, _, m)| m.shard.unwrap_or(crate::study::shard::Shard::WHOLE))
        .collect();
    let studies: Vec<(String, Option<crate::study::shard::StudyIdentity>)> = summaries
        .iter()
        .map(|(d, _, m)| (d.display().to_string(), m.study.clone()))
        .collect();
    crate::study::shard::check_same_study(&studies)?;
    crate::study::shard::check_shards(&shards)?;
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
    for name in crate::output::profile::RESULT_FILES {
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
                .map(|sha| crate::study::shard::check_seal(&bytes, sha))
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
