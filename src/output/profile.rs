//! Result files of an optimisation: `profile.csv`, `history.csv`, `summary.json`,
//! `profile.svg` and `profile.dxf`.
//!
//! All five are generated in memory first and then written as one result set
//! ([`crate::output::result_set`]): a failure or a kill leaves the previous complete set, never a
//! mixture. Every byte is a function of the input except `wall_time_s` in
//! `summary.json`.

use crate::app::optimise::OptimisedDesign;
use crate::error::{Error, Result};
use crate::io::{csv_error, to_json};
use crate::optim::Status;
use crate::output::result_set::{replace_unless_a_converged_result_is_lost, Replacement};
use crate::spec::Problem;
use std::path::Path;

/// `profile.csv`: one row per element.
pub fn profile_csv(design: &OptimisedDesign) -> Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    // A column for the second size where it is a design variable (added, the others
    // unchanged).
    let widths = design
        .spec
        .widths
        .as_ref()
        .and(design.link.second_sizes.as_ref());
    let mut header = vec!["element", "x_start_m", "x_end_m", "design_m", "diameter_m"];
    match design.spec.widths.as_ref().map(|w| w.kind) {
        Some(crate::study::SecondSize::Width) => header.push("width_m"),
        Some(crate::study::SecondSize::WallRatio) => header.push("wall_thickness_ratio"),
        None => {}
    }
    w.write_record(&header).map_err(csv_error)?;
    let nodes = design.link.node_positions_m();
    for (e, &x) in design.design_m.iter().enumerate() {
        let mut row = vec![
            (e + 1).to_string(),
            format!("{:.12e}", nodes[e]),
            format!("{:.12e}", nodes[e + 1]),
            format!("{x:.12e}"),
            format!("{:.12e}", design.link.section.depth(x)),
        ];
        if let Some(b) = widths {
            row.push(format!("{:.12e}", b[e]));
        }
        w.write_record(&row).map_err(csv_error)?;
    }
    w.into_inner().map_err(csv_error)
}

/// `history.csv`: one row per SQP iteration.
pub fn history_csv(design: &OptimisedDesign) -> Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    for it in &design.result.history {
        w.serialize(it).map_err(csv_error)?;
    }
    w.into_inner().map_err(csv_error)
}

/// The stepped half-profile (x, radius) in metres: along the axis from the root, over the
/// outline, back along the axis.
fn outline(link_nodes: &[f64], depth: &[f64]) -> Vec<(f64, f64)> {
    let mut pts = vec![(0.0, 0.0)];
    for (e, d) in depth.iter().enumerate() {
        pts.push((link_nodes[e], d / 2.0));
        pts.push((link_nodes[e + 1], d / 2.0));
    }
    pts.push((*link_nodes.last().expect("nodes"), 0.0));
    pts
}

/// 1900-01-01 00:00, the origin of DXF's Julian-day stamps, universal time.
fn utc_origin_1900() -> chrono::DateTime<chrono::Utc> {
    use chrono::TimeZone;
    chrono::Utc
        .with_ymd_and_hms(1900, 1, 1, 0, 0, 0)
        .single()
        .expect("a valid date")
}

/// The same origin in local time, as the dxf crate takes it.
fn local_origin_1900() -> chrono::DateTime<chrono::Local> {
    use chrono::TimeZone;
    chrono::Local
        .with_ymd_and_hms(1900, 1, 1, 0, 0, 0)
        .earliest()
        .unwrap_or_else(|| utc_origin_1900().with_timezone(&chrono::Local))
}

/// `profile.dxf`: the closed half-profile as one LWPOLYLINE in millimetres, ready to be
/// revolved about the x axis in a CAD tool. Its bytes depend on nothing but the design
/// (no clock, no random GUID, no time zone).
pub fn profile_dxf(design: &OptimisedDesign) -> Result<Vec<u8>> {
    use dxf::entities::{Entity, EntityType, LwPolyline};
    use dxf::enums::{AcadVersion, Units};
    use dxf::{Drawing, LwPolylineVertex};
    let mut drawing = Drawing::new();
    drawing.header.version = AcadVersion::R2000;
    drawing.header.default_drawing_units = Units::Millimeters;
    // Fixed stamps instead of the clock and random GUIDs: reproducible files.
    let epoch = chrono::DateTime::from_timestamp(946_684_800, 0).expect("valid timestamp");
    // The local stamps are written as the time since 1900-01-01 00:00 *local* time, whose
    // instant depends on the time zone (and its history): the same span after the local
    // 1900 origin as the universal stamp has after the universal one gives the same bytes
    // in every zone.
    let since_1900 = epoch - utc_origin_1900();
    let local = local_origin_1900() + since_1900;
    drawing.header.creation_date = local;
    drawing.header.update_date = local;
    drawing.header.creation_date_universal = epoch;
    drawing.header.update_date_universal = epoch;
    drawing.header.fingerprint_guid = uuid::Uuid::nil();
    drawing.header.version_guid = uuid::Uuid::nil();
    let depth: Vec<f64> = design
        .design_m
        .iter()
        .map(|&x| design.link.section.depth(x))
        .collect();
    let mut poly = LwPolyline::default();
    for (x, y) in outline(&design.link.node_positions_m(), &depth) {
        poly.vertices.push(LwPolylineVertex {
            x: x * 1e3,
            y: y * 1e3,
            ..Default::default()
        });
    }
    poly.set_is_closed(true);
    drawing.add_entity(Entity::new(EntityType::LwPolyline(poly)));
    let mut bytes = Vec::new();
    drawing.save(&mut bytes).map_err(|e| Error::Numerical {
        routine: "DXF writer",
        reason: e.to_string(),
    })?;
    Ok(bytes)
}

/// `profile.svg`: optimised against uniform profile (diameter over length, both mirrored
/// about the axis), in millimetres.
pub fn profile_svg(design: &OptimisedDesign, title: &str) -> Result<Vec<u8>> {
    use plotters::prelude::*;
    let plot_err = |e: String| Error::Numerical {
        routine: "SVG plot",
        reason: e,
    };
    crate::output::plot::register_font()?;
    let nodes_mm: Vec<f64> = design
        .link
        .node_positions_m()
        .iter()
        .map(|x| x * 1e3)
        .collect();
    let section = design.link.section;
    let depth_mm: Vec<f64> = design
        .design_m
        .iter()
        .map(|&x| section.depth(x) * 1e3)
        .collect();
    let uniform_mm: Vec<f64> = design
        .spec
        .reference
        .design
        .iter()
        .map(|&x| section.depth(x) * 1e3)
        .collect();
    let stepped = |d: &[f64], sign: f64| -> Vec<(f64, f64)> {
        let mut pts = Vec::with_capacity(2 * d.len());
        for (e, v) in d.iter().enumerate() {
            pts.push((nodes_mm[e], sign * v / 2.0));
            pts.push((nodes_mm[e + 1], sign * v / 2.0));
        }
        pts
    };
    let r_max = depth_mm
        .iter()
        .chain(&uniform_mm)
        .fold(0.0_f64, |m, v| m.max(*v))
        / 2.0
        * 1.15;
    let length = *nodes_mm.last().expect("nodes");
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (900, 420)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| plot_err(e.to_string()))?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..length, -r_max..r_max)
            .map_err(|e| plot_err(e.to_string()))?;
        chart
            .configure_mesh()
            .x_desc("position along the link (mm)")
            .y_desc("radius (mm)")
            .label_style(("sans-serif", 13))
            .light_line_style(WHITE)
            .bold_line_style(RGBColor(225, 225, 225))
            .draw()
            .map_err(|e| plot_err(e.to_string()))?;
        let uniform = (uniform_mm.as_slice(), RGBColor(255, 127, 14), "uniform");
        let optimised = (depth_mm.as_slice(), RGBColor(31, 119, 180), "optimised");
        for (profile, colour, label) in [uniform, optimised] {
            for sign in [1.0, -1.0] {
                let series = chart
                    .draw_series(LineSeries::new(
                        stepped(profile, sign),
                        colour.stroke_width(2),
                    ))
                    .map_err(|e| plot_err(e.to_string()))?;
                if sign > 0.0 {
                    series.label(label).legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
                    });
                }
            }
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font(("sans-serif", 13))
            .draw()
            .map_err(|e| plot_err(e.to_string()))?;
        root.present().map_err(|e| plot_err(e.to_string()))?;
    }
    Ok(svg.into_bytes())
}

/// The files of an optimisation's result set, in the order they are written.
pub const RESULT_FILES: [&str; 5] = [
    "profile.csv",
    "history.csv",
    "summary.json",
    "profile.svg",
    "profile.dxf",
];

/// The five result files of an optimised design, every byte generated before any is
/// written.
pub fn result_files(
    design: &OptimisedDesign,
    problem: &Problem,
) -> Result<[(&'static str, Vec<u8>); 5]> {
    let title = problem.display_title();
    let mut files = [
        (RESULT_FILES[0], profile_csv(design)?),
        (RESULT_FILES[1], history_csv(design)?),
        (RESULT_FILES[2], Vec::new()),
        (RESULT_FILES[3], profile_svg(design, &title)?),
        (RESULT_FILES[4], profile_dxf(design)?),
    ];
    let mut summary = design.summary(problem);
    // A multi-start shard seals its other files, so that `merge` copies only what the
    // shard wrote.
    if let Some(ms) = summary.multistart.as_mut().filter(|m| m.shard.is_some()) {
        ms.files_sha256 = Some(
            files
                .iter()
                .filter(|(name, _)| *name != RESULT_FILES[2])
                .map(|(name, bytes)| (name.to_string(), crate::study::shard::sha256_hex(bytes)))
                .collect(),
        );
    }
    files[2].1 = to_json(&summary).into_bytes();
    Ok(files)
}

/// Write the five result files into `dir` as one unit ([`crate::output::result_set`]): a
/// reader sees the previous complete set or the new one, never a mixture.
pub fn write_results(dir: &Path, design: &OptimisedDesign, problem: &Problem) -> Result<()> {
    crate::output::result_set::write_result_set(dir, &result_files(design, problem)?)
}

/// Write an optimised design's result set into `dir` unless the run did not converge and
/// `dir` holds a complete converged result, which is then kept
/// ([`replace_unless_a_converged_result_is_lost`]).
pub fn write_optimised(
    dir: &Path,
    design: &OptimisedDesign,
    problem: &Problem,
) -> Result<Replacement> {
    let files = result_files(design, problem)?;
    replace_unless_a_converged_result_is_lost(dir, &files, design.result.status, existing_status)
}

/// The status recorded in the result set in `dir`, if `dir` holds a complete one (a
/// partial or damaged set is not trusted).
pub fn existing_status(dir: &Path) -> Option<Status> {
    crate::output::result_set::complete_status(dir, &RESULT_FILES)
}
