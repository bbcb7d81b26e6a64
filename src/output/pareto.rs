//! The files of a Pareto front: `pareto.csv` (one row per point), `pareto.svg` and
//! `pareto.json` (what the front is of, and a shard's seal), and the merge of a front's
//! shards into the whole front's files.

use crate::app::pareto::{ParetoPoint, ParetoStudy};
use crate::error::{Error, Result};
use crate::spec::Problem;
use crate::study::formulation::Sense;

/// `pareto.csv`: one row per point: point, status, iterations, both responses (named as
/// in outputs), the ε bound, and the design per element.
pub fn pareto_csv(study: &ParetoStudy, points: &[ParetoPoint]) -> Result<Vec<u8>> {
    use crate::io::csv_error;
    let n = study.base.n_elements();
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut header = vec![
        "point".to_string(),
        "status".to_string(),
        "iterations".to_string(),
        study.first.response.name(),
        study.second.response.name(),
        "epsilon".to_string(),
    ];
    header.extend((1..=n).map(|e| format!("design_m_{e}")));
    w.write_record(&header).map_err(csv_error)?;
    for p in points {
        let mut row = vec![
            p.point.to_string(),
            p.design.result.status.as_str().to_string(),
            p.design.result.effort.iterations.to_string(),
            format!("{:.12e}", p.first_value),
            format!("{:.12e}", p.second_value),
            p.epsilon.map(|e| format!("{e:.12e}")).unwrap_or_default(),
        ];
        row.extend(p.design.design_m.iter().map(|x| format!("{x:.12e}")));
        w.write_record(&row).map_err(csv_error)?;
    }
    w.into_inner().map_err(csv_error)
}

/// `pareto.json`: what the front is of (no clock, so that it is reproducible); a shard
/// records which share it holds.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize, PartialEq)]
pub struct ParetoInfo {
    pub problem: String,
    pub title: String,
    pub first: String,
    pub first_sense: String,
    pub second: String,
    pub second_sense: String,
    pub points: usize,
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub shard: Option<crate::study::shard::Shard>,
    /// A shard's study (what `merge` checks the shards against each other by) and its
    /// `pareto.csv`'s row count and SHA-256 (what it checks the piece against).
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub study: Option<crate::study::shard::StudyIdentity>,
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub csv_rows: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub csv_sha256: Option<String>,
}

/// The names of a Pareto result set, in the order written.
pub const PARETO_FILES: [&str; 3] = ["pareto.csv", "pareto.svg", "pareto.json"];

fn sense_name(s: Sense) -> String {
    match s {
        Sense::Maximise => "maximise".into(),
        Sense::Minimise => "minimise".into(),
    }
}

/// The three files of a front (or of a shard's share of it).
pub fn pareto_files(
    problem: &Problem,
    study: &ParetoStudy,
    points: &[ParetoPoint],
    shard: crate::study::shard::Shard,
) -> Result<Vec<(&'static str, Vec<u8>)>> {
    let mut info = ParetoInfo {
        problem: problem.file.clone(),
        title: problem.display_title(),
        first: study.first.response.name(),
        first_sense: sense_name(study.first.sense),
        second: study.second.response.name(),
        second_sense: sense_name(study.second.sense),
        points: study.points,
        shard: (!shard.is_whole()).then_some(shard),
        study: None,
        csv_rows: None,
        csv_sha256: None,
    };
    let csv = pareto_csv(study, points)?;
    if !shard.is_whole() {
        info.study = Some(crate::study::shard::StudyIdentity::new(
            &problem.source_sha256,
            problem.link.n_elements(),
            shard.count,
        ));
        info.csv_rows = Some(points.len());
        info.csv_sha256 = Some(crate::study::shard::sha256_hex(&csv));
    }
    files_of(&info, csv)
}

fn files_of(info: &ParetoInfo, csv: Vec<u8>) -> Result<Vec<(&'static str, Vec<u8>)>> {
    let rows = read_rows(&csv, "pareto.csv")?;
    let marks: Vec<(f64, f64, bool)> = rows.iter().map(|r| (r.1, r.2, r.3)).collect();
    let svg = crate::output::plot::pareto_svg(&info.title, &info.first, &info.second, &marks)?;
    Ok(vec![
        (PARETO_FILES[0], csv),
        (PARETO_FILES[1], svg),
        (PARETO_FILES[2], crate::io::to_json(info).into_bytes()),
    ])
}

/// (point, first, second, converged) of every row of a `pareto.csv`.
fn read_rows(csv: &[u8], file: &str) -> Result<Vec<(usize, f64, f64, bool)>> {
    let parse = |m: String| Error::Parse {
        file: file.to_string(),
        message: m,
    };
    let mut reader = csv::Reader::from_reader(csv);
    let mut out = Vec::new();
    for record in reader.records() {
        let r = record.map_err(|e| parse(e.to_string()))?;
        let field = |i: usize| {
            r.get(i)
                .ok_or_else(|| parse(format!("row {:?} is short", r)))
        };
        let point: usize = field(0)?.parse().map_err(|_| parse("bad point".into()))?;
        let first: f64 = field(3)?
            .parse()
            .map_err(|_| parse("bad first value".into()))?;
        let second: f64 = field(4)?
            .parse()
            .map_err(|_| parse("bad second value".into()))?;
        out.push((point, first, second, field(1)? == "converged"));
    }
    Ok(out)
}

/// Merge the result sets of a front's shards (directories) into the whole front's files:
/// every point once, in order, from shards of the same study.
pub fn merge_pareto(dirs: &[std::path::PathBuf]) -> Result<Vec<(&'static str, Vec<u8>)>> {
    let mut info: Option<(String, ParetoInfo)> = None;
    let mut header: Option<String> = None;
    let mut rows: Vec<(usize, String)> = Vec::new();
    let mut shards = Vec::new();
    let mut studies = Vec::new();
    for dir in dirs {
        let read = |name: &str| -> Result<Vec<u8>> { crate::io::read_piece_bytes(&dir.join(name)) };
        let json = read("pareto.json")?;
        let file = dir.join("pareto.json").display().to_string();
        let mut this: ParetoInfo = serde_json::from_slice(&json).map_err(|e| Error::Parse {
            file: file.clone(),
            message: e.to_string(),
        })?;
        shards.push(
            this.shard
                .take()
                .unwrap_or(crate::study::shard::Shard::WHOLE),
        );
        studies.push((dir.display().to_string(), this.study.take()));
        let seal = (this.csv_rows.take(), this.csv_sha256.take());
        let csv_path = dir.join("pareto.csv").display().to_string();
        let csv_bytes = read("pareto.csv")?;
        match seal {
            (Some(rows), Some(sha)) => {
                if let Err(found) = crate::study::shard::check_seal(&csv_bytes, &sha) {
                    return Err(Error::Invalid {
                        file: Some(csv_path),
                        field: "pareto.csv".into(),
                        reason: format!(
                            "is not the file its shard wrote ({found} rows where pareto.json \
                             records {rows}, or altered): run the shard again"
                        ),
                    });
                }
            }
            _ => {
                return Err(Error::Invalid {
                    file: Some(file),
                    field: "csv_sha256".into(),
                    reason: "missing: not a shard's output, or written by an older linkopt; \
                             run the shard again"
                        .into(),
                })
            }
        }
        // The path a shard was given may be spelt differently (`./p.toml`): the content
        // hash in `study` decides whether it is the same problem.
        let path = std::mem::take(&mut this.problem);
        match &info {
            None => info = Some((path, this)),
            Some((_, i)) if *i == this => {}
            Some(_) => {
                return Err(Error::Invalid {
                    file: Some(file),
                    field: "problem".into(),
                    reason: "is a shard of another front than the first directory's".into(),
                })
            }
        }
        let csv = String::from_utf8(csv_bytes).map_err(|e| Error::Parse {
            file: csv_path.clone(),
            message: e.to_string(),
        })?;
        let mut lines = csv.lines();
        let h = lines.next().unwrap_or_default().to_string();
        if header.get_or_insert_with(|| h.clone()) != &h {
            return Err(Error::Invalid {
                file: Some(csv_path),
                field: "header".into(),
                reason: "differs from the first shard's".into(),
            });
        }
        for line in lines {
            let point: usize = line
                .split(',')
                .next()
                .and_then(|p| p.parse().ok())
                .ok_or_else(|| Error::Parse {
                    file: csv_path.clone(),
                    message: format!("no point number in `{line}`"),
                })?;
            rows.push((point, line.to_string()));
        }
    }
    crate::study::shard::check_same_study(&studies)?;
    let info = info.map(|(path, mut i)| {
        i.problem = path;
        i
    });
    let info = info.ok_or_else(|| Error::argument("merge", "needs at least one shard"))?;
    crate::study::shard::check_shards(&shards)?;
    rows.sort_by_key(|r| r.0);
    let numbers: Vec<usize> = rows.iter().map(|r| r.0).collect();
    if numbers != (1..=info.points).collect::<Vec<_>>() {
        return Err(Error::argument(
            "merge",
            format!(
                "the shards hold points {numbers:?}, not each of 1 … {} once",
                info.points
            ),
        ));
    }
    let mut csv = header.unwrap_or_default();
    csv.push('\n');
    for (_, line) in rows {
        csv.push_str(&line);
        csv.push('\n');
    }
    files_of(&info, csv.into_bytes())
}
