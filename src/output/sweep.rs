//! The files of a payload sweep: the CSV of its curves, a shard's seal beside it, and the
//! merge of a sweep's shard pieces into the whole sweep's CSV.

use crate::app::analyse::CaseReport;
use crate::app::sweep::SweepOutcome;
use crate::error::{Error, Result};
use crate::io::{csv_error, output_target, write_atomic_group, write_output, OutputTarget};
use crate::spec::Problem;
use crate::study::shard::Shard;
use std::path::{Path, PathBuf};

/// CSV of a sweep: one row per payload ratio.
pub fn sweep_csv(reports: &[CaseReport]) -> Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(sweep_header(reports)).map_err(csv_error)?;
    for r in reports {
        w.write_record(sweep_row(r)).map_err(csv_error)?;
    }
    w.into_inner().map_err(csv_error)
}

/// The columns of a sweep table: µ, payload mass, beam (and system) frequencies, tip
/// deflection.
fn sweep_header(reports: &[CaseReport]) -> Vec<String> {
    let modes = reports.first().map_or(0, |r| r.beam_frequencies_hz.len());
    let system = reports
        .first()
        .is_some_and(|r| r.system_frequencies_hz.is_some());
    let mut header = vec!["payload_ratio".to_string(), "payload_mass_kg".to_string()];
    header.extend((1..=modes).map(|k| format!("beam_f{k}_hz")));
    if system {
        header.extend((1..=modes).map(|k| format!("system_f{k}_hz")));
    }
    header.push("tip_deflection_m".into());
    header
}

fn sweep_row(r: &CaseReport) -> Vec<String> {
    let mut row = vec![
        format!("{:.9}", r.payload_ratio),
        format!("{:.12e}", r.payload_mass_kg),
    ];
    row.extend(r.beam_frequencies_hz.iter().map(|f| format!("{f:.12e}")));
    if let Some(s) = &r.system_frequencies_hz {
        row.extend(s.iter().map(|f| format!("{f:.12e}")));
    }
    row.push(format!("{:.12e}", r.tip_deflection_m));
    row
}

/// CSV of a sweep of several links: the columns of [`sweep_csv`] and a last column
/// `design` naming the link of each row (`uniform` for the file's, else the profile).
pub fn sweep_designs_csv(curves: &[(String, Vec<CaseReport>)]) -> Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut header = sweep_header(curves.first().map_or(&[], |(_, r)| r.as_slice()));
    header.push("design".into());
    w.write_record(&header).map_err(csv_error)?;
    for (label, reports) in curves {
        for r in reports {
            let mut row = sweep_row(r);
            row.push(label.clone());
            w.write_record(&row).map_err(csv_error)?;
        }
    }
    w.into_inner().map_err(csv_error)
}

/// What a sweep shard records beside its CSV (`PIECE.csv` → `PIECE.shard.json`, see
/// [`seal_path`]): the study it is a piece of, its share, and its CSV's row count and
/// SHA-256, so that `merge` combines only the pieces of one study, all of them, each as its
/// shard wrote it.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepSeal {
    pub study: crate::study::shard::StudyIdentity,
    pub shard: crate::study::shard::Shard,
    /// Payload ratios of the whole sweep.
    pub payload_ratios: usize,
    /// Rows of the piece's CSV (without the header).
    pub rows: usize,
    pub csv_sha256: String,
    /// SHA-256 of the whole sweep's payload ratios (their bits, in order): shards of
    /// different `--payload-ratios` are pieces of different sweeps. Absent in the seals of
    /// older versions.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ratios_sha256: Option<String>,
}

/// The identity of a sweep's payload ratios: SHA-256 of their bits, in order.
pub fn ratios_sha256(ratios: &[f64]) -> String {
    let bytes: Vec<u8> = ratios
        .iter()
        .flat_map(|r| r.to_bits().to_le_bytes())
        .collect();
    crate::study::shard::sha256_hex(&bytes)
}

/// Where a sweep shard's CSV records its [`SweepSeal`]: `NAME.shard.json` beside it.
pub fn seal_path(csv: &Path) -> std::path::PathBuf {
    csv.with_extension("shard.json")
}

/// Merge the CSVs of a sweep's shards into the whole sweep's CSV: the same header, each
/// design's rows (the `design` column) in the order the designs first appear, each in
/// ascending payload ratio. Every piece must carry its shard's seal ([`SweepSeal`]) and
/// match it; shards of different studies, a missing or repeated shard, and a row that two
/// shards both hold are refused.
pub fn merge_sweep_csvs(files: &[std::path::PathBuf]) -> Result<Vec<u8>> {
    let mut header: Option<String> = None;
    // design → rows (ratio, line), in first-seen order.
    let mut groups: Vec<(String, Vec<(f64, String)>)> = Vec::new();
    let mut studies = Vec::new();
    let mut shards = Vec::new();
    // (count, SHA-256) of the first piece's sweep ratios.
    let mut sweep_ratios: Option<(usize, Option<String>)> = None;
    for path in files {
        let file = path.display().to_string();
        let bytes = crate::io::read_piece_bytes(path)?;
        let seal_file = seal_path(path);
        let seal: SweepSeal = match crate::io::read_piece_bytes(&seal_file) {
            Ok(json) => serde_json::from_slice(&json).map_err(|e| Error::Parse {
                file: seal_file.display().to_string(),
                message: e.to_string(),
            })?,
            Err(Error::Io { cause, .. }) if cause.kind() == std::io::ErrorKind::NotFound => {
                return Err(Error::argument(
                    "merge",
                    format!(
                        "{file} has no {} beside it: not the piece of a `sweep --shard` run (or \
                         written by an older linkopt); run the shard again",
                        seal_file.display()
                    ),
                ))
            }
            Err(e) => return Err(e),
        };
        if let Err(rows) = crate::study::shard::check_seal(&bytes, &seal.csv_sha256) {
            return Err(Error::Invalid {
                file: Some(file),
                field: "rows".into(),
                reason: format!(
                    "the piece is not the file its shard wrote ({rows} rows where {} records \
                     {}, or altered): run the shard again",
                    seal_file.display(),
                    seal.rows
                ),
            });
        }
        let ratios = (seal.payload_ratios, seal.ratios_sha256.clone());
        match &sweep_ratios {
            None => sweep_ratios = Some(ratios),
            Some(first) if *first != ratios => {
                return Err(Error::Invalid {
                    file: Some(file),
                    field: "payload_ratios".into(),
                    reason: format!(
                        "the piece of a sweep over other payload ratios ({} where the first \
                         piece's sweep has {}): every shard must be run with the same \
                         --payload-ratios",
                        ratios.0, first.0
                    ),
                });
            }
            Some(_) => {}
        }
        studies.push((file.clone(), Some(seal.study.clone())));
        shards.push(seal.shard);
        let text = String::from_utf8(bytes).map_err(|e| Error::Parse {
            file: file.clone(),
            message: e.to_string(),
        })?;
        let mut lines = text.lines();
        let h = lines.next().unwrap_or_default().to_string();
        if !h.starts_with("payload_ratio,") || !h.ends_with(",design") {
            return Err(Error::Invalid {
                file: Some(file),
                field: "header".into(),
                reason: "is not the header of a `linkopt sweep` table".into(),
            });
        }
        if header.get_or_insert_with(|| h.clone()) != &h {
            return Err(Error::Invalid {
                file: Some(file),
                field: "header".into(),
                reason: "differs from the first shard's".into(),
            });
        }
        for line in lines {
            let mut reader = csv::ReaderBuilder::new()
                .has_headers(false)
                .from_reader(line.as_bytes());
            let record = reader
                .records()
                .next()
                .and_then(|r| r.ok())
                .ok_or_else(|| Error::Parse {
                    file: file.clone(),
                    message: format!("unreadable row `{line}`"),
                })?;
            let ratio: f64 =
                record
                    .get(0)
                    .and_then(|v| v.parse().ok())
                    .ok_or_else(|| Error::Parse {
                        file: file.clone(),
                        message: format!("no payload ratio in `{line}`"),
                    })?;
            let design = record.get(record.len() - 1).unwrap_or_default().to_string();
            let group = match groups.iter().position(|(d, _)| *d == design) {
                Some(i) => &mut groups[i].1,
                None => {
                    groups.push((design, Vec::new()));
                    &mut groups.last_mut().expect("just pushed").1
                }
            };
            if group.iter().any(|(r, _)| *r == ratio) {
                return Err(Error::Invalid {
                    file: Some(file.clone()),
                    field: "payload_ratio".into(),
                    reason: format!("{ratio} appears in two shards"),
                });
            }
            group.push((ratio, line.to_string()));
        }
    }
    crate::study::shard::check_same_study(&studies)?;
    crate::study::shard::check_shards(&shards)?;
    // Every shard present and none repeated: each design has every ratio of the sweep.
    if let Some((count, _)) = sweep_ratios {
        if let Some((design, rows)) = groups.iter().find(|(_, rows)| rows.len() != count) {
            return Err(Error::argument(
                "merge",
                format!(
                    "design `{design}` has {} rows where the sweep has {count} payload ratios",
                    rows.len()
                ),
            ));
        }
    }
    let mut out = header
        .ok_or_else(|| Error::argument("merge", "needs at least one shard"))?
        .into_bytes();
    out.push(b'\n');
    for (_, mut rows) in groups {
        rows.sort_by(|a, b| a.0.total_cmp(&b.0));
        for (_, line) in rows {
            out.extend_from_slice(line.as_bytes());
            out.push(b'\n');
        }
    }
    Ok(out)
}

/// The curves of a sweep's plot, each design named by its result directory (or its file's
/// stem), the file's link as `uniform`.
pub fn plot_curves(outcome: &SweepOutcome) -> Vec<(String, Vec<CaseReport>)> {
    let short = |label: &str| -> String {
        let p = Path::new(label);
        match (p.file_name(), p.parent().and_then(Path::file_name)) {
            (Some(f), Some(dir)) if f == "profile.csv" => dir.to_string_lossy().into_owned(),
            _ => p
                .file_stem()
                .map_or(label.to_string(), |s| s.to_string_lossy().into_owned()),
        }
    };
    outcome
        .curves
        .iter()
        .enumerate()
        .map(|(i, (l, r))| {
            let label = if outcome.uniform_swept && i == 0 {
                l.clone()
            } else {
                short(l)
            };
            (label, r.clone())
        })
        .collect()
}

/// The seal a sweep shard writes beside its CSV; `ratios` are the whole sweep's.
pub fn seal_json(
    study: crate::study::shard::StudyIdentity,
    shard: crate::study::shard::Shard,
    ratios: &[f64],
    rows: usize,
    csv: &[u8],
) -> Vec<u8> {
    let record = SweepSeal {
        study,
        shard,
        payload_ratios: ratios.len(),
        rows,
        csv_sha256: crate::study::shard::sha256_hex(csv),
        ratios_sha256: Some(ratios_sha256(ratios)),
    };
    crate::io::to_json(&record).into_bytes()
}

/// Where a sweep's files go: its table (a file, or standard output), the table's plot
/// beside a table file (`FILE.svg`), and a shard's seal beside its piece.
pub struct SweepTargets {
    pub table: OutputTarget,
    pub plot: Option<OutputTarget>,
    pub seal: Option<OutputTarget>,
}

impl SweepTargets {
    /// The targets for `--out` (standard output without it) and `shard`, each checked
    /// against the `inputs` before anything is computed.
    pub fn plan(out: Option<&Path>, shard: Shard, inputs: &[&Path]) -> Result<SweepTargets> {
        let table = match out {
            Some(p) => output_target(p, "--out", inputs)?,
            None => OutputTarget::Stdout,
        };
        let plot = match &table {
            OutputTarget::File(p) if p.extension().is_none_or(|e| e != "svg") => Some(
                output_target(&p.with_extension("svg"), "--out (its plot)", inputs)?,
            ),
            _ => None,
        };
        let seal = match (&table, shard.is_whole()) {
            (_, true) => None,
            (OutputTarget::File(p), false) => Some(output_target(
                &seal_path(p),
                "--out (its shard seal)",
                inputs,
            )?),
            (_, false) => {
                return Err(Error::argument(
                    "--shard",
                    "a sweep shard's piece is merged from its file: give --out FILE.csv \
                     (its seal goes beside it as FILE.shard.json)",
                ))
            }
        };
        Ok(SweepTargets { table, plot, seal })
    }
}

/// Write a sweep's table, its plot and a shard's seal; the files among them replace the
/// old ones as one unit. `ratios` are the whole sweep's, of which `shard` ran its part.
pub fn write_sweep(
    targets: &SweepTargets,
    problem: &Problem,
    designs: &[PathBuf],
    shard: Shard,
    ratios: &[f64],
    outcome: &SweepOutcome,
) -> Result<()> {
    let csv = sweep_designs_csv(outcome.table())?;
    let plot = match targets.plot {
        Some(_) => Some(crate::output::plot::sweep_svg(
            &problem.display_title(),
            &plot_curves(outcome),
        )?),
        None => None,
    };
    let seal = match targets.seal {
        Some(_) => {
            let study = crate::app::sweep::study_identity(problem, designs, shard.count)?;
            Some(seal_json(study, shard, ratios, outcome.cases(), &csv))
        }
        None => None,
    };
    let outputs = [
        Some((&targets.table, &csv)),
        targets.plot.as_ref().zip(plot.as_ref()),
        targets.seal.as_ref().zip(seal.as_ref()),
    ];
    let mut group: Vec<(&Path, &[u8])> = Vec::new();
    for (target, bytes) in outputs.into_iter().flatten() {
        match target {
            OutputTarget::File(p) => group.push((p.as_path(), bytes.as_slice())),
            other => write_output(other, bytes)?,
        }
    }
    write_atomic_group(&group)
}
