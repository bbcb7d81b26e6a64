//! Payload sweeps: the analyses of one link over a range of payload ratios, in parallel
//! (the thesis' Fig. 3.28–3.29, frequency against payload).

use crate::error::{Error, Result};
use crate::fem::{Link, Payload};
use crate::io::csv_error;
use crate::report::{analyse_link, CaseReport};
use crate::spec::Problem;
use rayon::prelude::*;
use std::path::Path;

/// Payload ratios `start, start + step, …` up to `end` (inclusive within rounding).
pub fn ratio_range(start: f64, end: f64, step: f64) -> Result<Vec<f64>> {
    for (name, v) in [("start", start), ("end", end), ("step", step)] {
        if !v.is_finite() {
            return Err(Error::invalid(
                format!("--payload-ratios {name}"),
                "must be finite",
            ));
        }
    }
    if start < 0.0 || end < start || step <= 0.0 {
        return Err(Error::invalid(
            "--payload-ratios",
            format!("needs 0 ≤ start ≤ end and step > 0, got {start}:{end}:{step}"),
        ));
    }
    let n = ((end - start) / step + 1e-9).floor() as usize;
    if n > 100_000 {
        return Err(Error::invalid(
            "--payload-ratios",
            "more than 100 000 cases",
        ));
    }
    Ok((0..=n).map(|i| start + i as f64 * step).collect())
}

/// Analyse `link` for every payload ratio µ (payload mass µ·M with M the mass of the
/// problem's reference link), in parallel; the result is in the order of `ratios`
/// whatever the thread count.
pub fn sweep(problem: &Problem, link: &Link, ratios: &[f64]) -> Result<Vec<CaseReport>> {
    sweep_with_progress(problem, link, ratios, &|| {})
}

/// As [`sweep`], calling `tick` once per finished case (from any thread).
pub fn sweep_with_progress(
    problem: &Problem,
    link: &Link,
    ratios: &[f64],
    tick: &(dyn Fn() + Sync),
) -> Result<Vec<CaseReport>> {
    let reference_mass = problem.link.mass_kg();
    let base = problem
        .payloads
        .first()
        .map(|c| c.payload)
        .unwrap_or_default();
    // One level of parallelism: the cases, not the small dense products inside them.
    faer::set_global_parallelism(faer::Par::Seq);
    ratios
        .par_iter()
        .map(|&mu| {
            let payload = Payload {
                mass_kg: mu * reference_mass,
                ..base
            };
            let report = analyse_link(problem, link, mu, payload);
            tick();
            report
        })
        .collect()
}

/// Element boundaries of a profile must match the link's to this fraction of the link's
/// length (`profile.csv` stores them to 13 significant digits).
pub const BOUNDARY_TOLERANCE: f64 = 1e-9;

/// One row of a `profile.csv`.
#[derive(Clone, Copy, Debug, PartialEq, serde::Deserialize)]
pub struct ProfileRow {
    pub element: usize,
    /// Element boundaries, m (optional in hand-written profiles).
    pub x_start_m: Option<f64>,
    pub x_end_m: Option<f64>,
    pub design_m: f64,
}

/// The rows of a `profile.csv` written by `optimise` (other columns are ignored).
pub fn read_profile_rows(path: &Path) -> Result<Vec<ProfileRow>> {
    let file = path.display().to_string();
    let parse = |e: csv::Error| Error::Parse {
        file: file.clone(),
        message: e.to_string(),
    };
    let bytes = crate::io::read_input_bytes(path)?;
    let mut reader = csv::Reader::from_reader(bytes.as_slice());
    let mut rows = Vec::new();
    for (i, row) in reader.deserialize::<ProfileRow>().enumerate() {
        let row = row.map_err(parse)?;
        let at = |column: &str| format!("{column} (row {})", i + 1);
        if row.element != i + 1 {
            return Err(Error::Invalid {
                file: Some(file.clone()),
                field: at("element"),
                reason: format!("expected element {}, found {}", i + 1, row.element),
            });
        }
        for (column, v) in [
            ("design_m", Some(row.design_m)),
            ("x_start_m", row.x_start_m),
            ("x_end_m", row.x_end_m),
        ] {
            if let Some(v) = v {
                if !v.is_finite() {
                    return Err(Error::Invalid {
                        file: Some(file.clone()),
                        field: at(column),
                        reason: format!("must be a finite number, got {v}"),
                    });
                }
            }
        }
        rows.push(row);
    }
    if rows.is_empty() {
        return Err(Error::Invalid {
            file: Some(file),
            field: "design_m".into(),
            reason: "the profile has no elements".into(),
        });
    }
    Ok(rows)
}

/// The design (one value per element, m) from a `profile.csv` written by `optimise`.
pub fn read_profile(path: &Path) -> Result<Vec<f64>> {
    Ok(read_profile_rows(path)?
        .iter()
        .map(|r| r.design_m)
        .collect())
}

/// `link` with the design of the profile at `path`, which must have been made for it:
/// the same element count and, where the profile gives them, the same element boundaries
/// (within [`BOUNDARY_TOLERANCE`] of the link's length).
pub fn link_with_profile(link: &Link, path: &Path) -> Result<Link> {
    let file = path.display().to_string();
    let rows = read_profile_rows(path)?;
    let n = link.n_elements();
    if rows.len() != n {
        return Err(Error::Invalid {
            file: Some(file),
            field: "element".into(),
            reason: format!(
                "the profile has {} elements but the link has {n}: a profile is analysed on \
                 the mesh it was made for",
                rows.len()
            ),
        });
    }
    let nodes = link.node_positions_m();
    let tolerance = BOUNDARY_TOLERANCE * link.length_m();
    for (e, row) in rows.iter().enumerate() {
        for (column, given, expected) in [
            ("x_start_m", row.x_start_m, nodes[e]),
            ("x_end_m", row.x_end_m, nodes[e + 1]),
        ] {
            if let Some(x) = given {
                if (x - expected).abs() > tolerance {
                    return Err(Error::Invalid {
                        file: Some(file.clone()),
                        field: format!("{column} (row {})", e + 1),
                        reason: format!(
                            "{x} m, but element {} of the link {} at {expected} m (tolerance \
                             {tolerance:.1e} m): the profile was made for another mesh or length",
                            e + 1,
                            if column == "x_start_m" {
                                "starts"
                            } else {
                                "ends"
                            }
                        ),
                    });
                }
            }
        }
    }
    let designed = link
        .with_design(rows.iter().map(|r| r.design_m).collect())
        .map_err(|e| match e {
            Error::Invalid { reason, field, .. } => Error::Invalid {
                file: Some(file.clone()),
                field: format!("design_m ({field})"),
                reason,
            },
            other => other,
        })?;
    // A profile value of 1e300 m is a valid number but no section linkopt can compute.
    crate::spec::link::check_scales(
        &designed,
        &crate::spec::link::DesignField::per_element("design_m"),
    )
    .map_err(|e| e.in_file(&file))?;
    Ok(designed)
}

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
    pub study: crate::shard::StudyIdentity,
    pub shard: crate::shard::Shard,
    /// Payload ratios of the whole sweep.
    pub payload_ratios: usize,
    /// Rows of the piece's CSV (without the header).
    pub rows: usize,
    pub csv_sha256: String,
}

/// Where a sweep shard's CSV records its [`SweepSeal`]: `NAME.shard.json` beside it.
pub fn seal_path(csv: &Path) -> std::path::PathBuf {
    csv.with_extension("shard.json")
}

/// The identity of a sweep of `problem` over the designs in `designs` (their bytes), cut
/// into `shards`.
pub fn study_identity(
    problem: &Problem,
    designs: &[std::path::PathBuf],
    shards: usize,
) -> Result<crate::shard::StudyIdentity> {
    let mut id =
        crate::shard::StudyIdentity::new(&problem.source_sha256, problem.link.n_elements(), shards);
    for d in designs {
        id.designs_sha256
            .push(crate::shard::sha256_hex(&crate::io::read_input_bytes(d)?));
    }
    Ok(id)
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
        if let Err(rows) = crate::shard::check_seal(&bytes, &seal.csv_sha256) {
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
    crate::shard::check_same_study(&studies)?;
    crate::shard::check_shards(&shards)?;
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
