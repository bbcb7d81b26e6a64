//! Payload sweeps: the analyses of one link over a range of payload ratios, in parallel
//! (the thesis' Fig. 3.28–3.29, frequency against payload).

use crate::app::analyse::{analyse_link, CaseReport};
use crate::error::{Error, Result};
use crate::fem::{Link, Payload};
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
    super::parallel_outer_loop();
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

/// The identity of a sweep of `problem` over the designs in `designs` (their bytes), cut
/// into `shards`.
pub fn study_identity(
    problem: &Problem,
    designs: &[std::path::PathBuf],
    shards: usize,
) -> Result<crate::study::shard::StudyIdentity> {
    let mut id = crate::study::shard::StudyIdentity::new(
        &problem.source_sha256,
        problem.link.n_elements(),
        shards,
    );
    for d in designs {
        id.designs_sha256.push(crate::study::shard::sha256_hex(
            &crate::io::read_input_bytes(d)?,
        ));
    }
    Ok(id)
}

/// The payload ratios of `--payload-ratios start:end:step`.
pub fn parse_ratio_range(text: &str) -> Result<Vec<f64>> {
    let refuse = || {
        Error::argument(
            format!("--payload-ratios {text}"),
            "expected start:end:step",
        )
    };
    let parts: Vec<f64> = text
        .split(':')
        .map(|v| v.trim().parse::<f64>())
        .collect::<std::result::Result<_, _>>()
        .map_err(|_| refuse())?;
    match parts[..] {
        [start, end, step] => ratio_range(start, end, step),
        _ => Err(refuse()),
    }
}

/// The curves of a sweep: the file's link (`uniform`) first where it was swept, then each
/// design, in the order given.
#[derive(Clone, Debug)]
pub struct SweepOutcome {
    /// (label, reports): a design's label is its profile's path.
    pub curves: Vec<(String, Vec<CaseReport>)>,
    /// Whether `curves[0]` is the file's link.
    pub uniform_swept: bool,
    /// Whether designs were swept (the table then holds only them).
    pub with_designs: bool,
}

impl SweepOutcome {
    /// The curves the table holds: the designs, or the file's link.
    pub fn table(&self) -> &[(String, Vec<CaseReport>)] {
        let skip = usize::from(self.with_designs && self.uniform_swept);
        &self.curves[skip..]
    }

    /// Rows of the table.
    pub fn cases(&self) -> usize {
        self.table().iter().map(|(_, r)| r.len()).sum()
    }
}

/// Whether a sweep of `designs` profiles sweeps the file's link too: when asked
/// (`with_uniform`, for its plot) or when there are no designs.
fn uniform_is_swept(designs: usize, with_uniform: bool) -> bool {
    with_uniform || designs == 0
}

/// How many curves (links) a sweep of `designs` profiles analyses, each over every ratio:
/// what a progress display counts.
pub fn curves_swept(designs: usize, with_uniform: bool) -> usize {
    designs + usize::from(uniform_is_swept(designs, with_uniform))
}

/// Sweep the file's link or the designs of the profiles in `designs` (each on the file's
/// mesh) over `ratios`; the file's link is swept too when `with_uniform` (its plot
/// compares the designs with it) or when there are no designs. `tick` counts cases.
pub fn run_sweep(
    problem: &Problem,
    designs: &[std::path::PathBuf],
    ratios: &[f64],
    with_uniform: bool,
    tick: &(dyn Fn() + Sync),
) -> Result<SweepOutcome> {
    let mut links = Vec::new();
    for path in designs {
        links.push((
            path.display().to_string(),
            link_with_profile(&problem.link, path)?,
        ));
    }
    let with_designs = !links.is_empty();
    let uniform_swept = uniform_is_swept(designs.len(), with_uniform);
    if uniform_swept {
        links.insert(0, ("uniform".to_string(), problem.link.clone()));
    }
    let mut curves = Vec::with_capacity(links.len());
    for (label, link) in links {
        let reports = sweep_with_progress(problem, &link, ratios, tick)?;
        curves.push((label, reports));
    }
    Ok(SweepOutcome {
        curves,
        uniform_swept,
        with_designs,
    })
}
