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
            analyse_link(problem, link, mu, payload)
        })
        .collect()
}

/// The design (one value per element, m) from a `profile.csv` written by `optimise`.
pub fn read_profile(path: &Path) -> Result<Vec<f64>> {
    #[derive(serde::Deserialize)]
    struct Row {
        element: usize,
        design_m: f64,
    }
    let file = path.display().to_string();
    let mut reader = csv::Reader::from_path(path).map_err(|e| Error::Parse {
        file: file.clone(),
        message: e.to_string(),
    })?;
    let mut design = Vec::new();
    for (i, row) in reader.deserialize::<Row>().enumerate() {
        let row = row.map_err(|e| Error::Parse {
            file: file.clone(),
            message: e.to_string(),
        })?;
        if row.element != i + 1 {
            return Err(Error::Invalid {
                file: Some(file.clone()),
                field: format!("element (row {})", i + 1),
                reason: format!("expected element {}, found {}", i + 1, row.element),
            });
        }
        design.push(row.design_m);
    }
    if design.is_empty() {
        return Err(Error::Invalid {
            file: Some(file),
            field: "design_m".into(),
            reason: "the profile has no elements".into(),
        });
    }
    Ok(design)
}

/// CSV of a sweep: one row per payload ratio.
pub fn sweep_csv(reports: &[CaseReport]) -> Result<Vec<u8>> {
    let modes = reports.first().map_or(0, |r| r.beam_frequencies_hz.len());
    let system = reports
        .first()
        .is_some_and(|r| r.system_frequencies_hz.is_some());
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut header = vec!["payload_ratio".to_string(), "payload_mass_kg".to_string()];
    header.extend((1..=modes).map(|k| format!("beam_f{k}_hz")));
    if system {
        header.extend((1..=modes).map(|k| format!("system_f{k}_hz")));
    }
    header.push("tip_deflection_m".into());
    w.write_record(&header).map_err(csv_error)?;
    for r in reports {
        let mut row = vec![
            format!("{:.9}", r.payload_ratio),
            format!("{:.12e}", r.payload_mass_kg),
        ];
        row.extend(r.beam_frequencies_hz.iter().map(|f| format!("{f:.12e}")));
        if let Some(s) = &r.system_frequencies_hz {
            row.extend(s.iter().map(|f| format!("{f:.12e}")));
        }
        row.push(format!("{:.12e}", r.tip_deflection_m));
        w.write_record(&row).map_err(csv_error)?;
    }
    w.into_inner().map_err(csv_error)
}
