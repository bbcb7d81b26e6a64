//! SVG plots of sweeps and Pareto fronts (plotters, with an embedded font so that a fresh
//! machine needs no system fonts).

use crate::app::analyse::CaseReport;
use crate::error::{Error, Result};
use plotters::prelude::*;

/// The DejaVu Sans font (see `assets/DejaVuSans-LICENSE.txt`).
const FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

/// Register the embedded font under "sans-serif".
pub(crate) fn register_font() -> Result<()> {
    plotters::style::register_font("sans-serif", FontStyle::Normal, FONT)
        .map_err(|_| plot_error("could not load the embedded font".to_string()))
}

pub(crate) fn plot_error(reason: String) -> Error {
    Error::Numerical {
        routine: "SVG plot",
        reason,
    }
}

/// Colours of successive curves: the uniform link first (orange), then the designs.
const COLOURS: [RGBColor; 6] = [
    RGBColor(255, 127, 14),
    RGBColor(31, 119, 180),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];

/// Beam frequency against payload ratio, one panel per mode, every curve set overlaid
/// (the thesis' Fig. 3.28 / 3.29). `curves`: (label, reports over the same ratios).
pub fn sweep_svg(title: &str, curves: &[(String, Vec<CaseReport>)]) -> Result<Vec<u8>> {
    register_font()?;
    let modes = curves
        .iter()
        .flat_map(|(_, r)| r.first())
        .map(|r| r.beam_frequencies_hz.len())
        .min()
        .unwrap_or(0)
        .min(4);
    let err = |e: String| plot_error(e);
    let mut svg = String::new();
    {
        let height = 60 + 260 * modes.max(1) as u32;
        let root = SVGBackend::with_string(&mut svg, (900, height)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
        let root = root
            .titled(title, ("sans-serif", 20))
            .map_err(|e| err(e.to_string()))?;
        let panels = root.split_evenly((modes.max(1), 1));
        let mu_max = curves
            .iter()
            .flat_map(|(_, r)| r.iter().map(|c| c.payload_ratio))
            .fold(0.0_f64, f64::max)
            .max(1e-9);
        for (k, panel) in panels.iter().enumerate().take(modes) {
            let values = || {
                curves
                    .iter()
                    .flat_map(|(_, r)| r.iter().map(|c| c.beam_frequencies_hz[k]))
            };
            let lo = values().fold(f64::INFINITY, f64::min);
            let hi = values().fold(0.0_f64, f64::max);
            let pad = 0.08 * (hi - lo).max(1e-9 * hi.max(1.0));
            let mut chart = ChartBuilder::on(panel)
                .margin(10)
                .x_label_area_size(36)
                .y_label_area_size(64)
                .build_cartesian_2d(0.0..mu_max, (lo - pad)..(hi + pad))
                .map_err(|e| err(e.to_string()))?;
            chart
                .configure_mesh()
                .x_desc("payload ratio µ")
                .y_desc(format!("beam f{} (Hz)", k + 1))
                .label_style(("sans-serif", 13))
                .light_line_style(WHITE)
                .bold_line_style(RGBColor(225, 225, 225))
                .draw()
                .map_err(|e| err(e.to_string()))?;
            for (i, (label, reports)) in curves.iter().enumerate() {
                let colour = COLOURS[i % COLOURS.len()];
                let series = chart
                    .draw_series(LineSeries::new(
                        reports
                            .iter()
                            .map(|c| (c.payload_ratio, c.beam_frequencies_hz[k])),
                        colour.stroke_width(2),
                    ))
                    .map_err(|e| err(e.to_string()))?;
                series.label(label.as_str()).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
                });
            }
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperRight)
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .label_font(("sans-serif", 12))
                .draw()
                .map_err(|e| err(e.to_string()))?;
        }
        root.present().map_err(|e| err(e.to_string()))?;
    }
    Ok(svg.into_bytes())
}

/// The front: the second response against the first, one marker per point.
/// `points`: (first, second, converged).
pub fn pareto_svg(
    title: &str,
    first_name: &str,
    second_name: &str,
    points: &[(f64, f64, bool)],
) -> Result<Vec<u8>> {
    register_font()?;
    let err = |e: String| plot_error(e);
    let range = |v: &mut dyn Iterator<Item = f64>| {
        let (lo, hi) = v.fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), x| {
            (l.min(x), h.max(x))
        });
        let pad = 0.06 * (hi - lo).max(1e-12 * hi.abs().max(1.0));
        (lo - pad)..(hi + pad)
    };
    let xs = range(&mut points.iter().map(|p| p.0));
    let ys = range(&mut points.iter().map(|p| p.1));
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (760, 560)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 18))
            .margin(14)
            .x_label_area_size(44)
            .y_label_area_size(80)
            .build_cartesian_2d(xs, ys)
            .map_err(|e| err(e.to_string()))?;
        chart
            .configure_mesh()
            .x_desc(first_name)
            .y_desc(second_name)
            .label_style(("sans-serif", 13))
            .light_line_style(WHITE)
            .bold_line_style(RGBColor(225, 225, 225))
            .draw()
            .map_err(|e| err(e.to_string()))?;
        let colour = COLOURS[1];
        chart
            .draw_series(LineSeries::new(
                points.iter().map(|p| (p.0, p.1)),
                colour.stroke_width(2),
            ))
            .map_err(|e| err(e.to_string()))?;
        chart
            .draw_series(points.iter().map(|&(x, y, ok)| {
                let style = if ok {
                    colour.filled()
                } else {
                    COLOURS[3].filled()
                };
                Circle::new((x, y), 4, style)
            }))
            .map_err(|e| err(e.to_string()))?;
        root.present().map_err(|e| err(e.to_string()))?;
    }
    Ok(svg.into_bytes())
}

/// One curve of a [`Panel`].
#[derive(Clone, Debug)]
pub struct Series {
    pub label: String,
    pub points: Vec<(f64, f64)>,
}

/// One chart of [`panels_svg`]: axis titles and curves.
#[derive(Clone, Debug)]
pub struct Panel {
    pub x_desc: String,
    pub y_desc: String,
    pub series: Vec<Series>,
}

/// The range that holds `values`, padded by 6 % (a flat set gets a small span).
fn padded_range(values: impl Iterator<Item = f64>) -> std::ops::Range<f64> {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), x| {
            (l.min(x), h.max(x))
        });
    if !lo.is_finite() {
        return 0.0..1.0;
    }
    let pad = 0.06 * (hi - lo).max(1e-12 * hi.abs().max(1.0));
    (lo - pad)..(hi + pad)
}

/// Panels stacked vertically, each with its curves overlaid and a legend when it has
/// more than one curve.
pub fn panels_svg(title: &str, panels: &[Panel]) -> Result<Vec<u8>> {
    register_font()?;
    let err = |e: String| plot_error(e);
    let mut svg = String::new();
    {
        let height = 60 + 300 * panels.len().max(1) as u32;
        let root = SVGBackend::with_string(&mut svg, (900, height)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
        let root = root
            .titled(title, ("sans-serif", 20))
            .map_err(|e| err(e.to_string()))?;
        let areas = root.split_evenly((panels.len().max(1), 1));
        for (panel, area) in panels.iter().zip(&areas) {
            let xs = padded_range(
                panel
                    .series
                    .iter()
                    .flat_map(|s| s.points.iter().map(|p| p.0)),
            );
            let ys = padded_range(
                panel
                    .series
                    .iter()
                    .flat_map(|s| s.points.iter().map(|p| p.1)),
            );
            let mut chart = ChartBuilder::on(area)
                .margin(12)
                .x_label_area_size(40)
                .y_label_area_size(80)
                .build_cartesian_2d(xs, ys)
                .map_err(|e| err(e.to_string()))?;
            chart
                .configure_mesh()
                .x_desc(panel.x_desc.as_str())
                .y_desc(panel.y_desc.as_str())
                .label_style(("sans-serif", 13))
                .light_line_style(WHITE)
                .bold_line_style(RGBColor(225, 225, 225))
                .draw()
                .map_err(|e| err(e.to_string()))?;
            for (i, s) in panel.series.iter().enumerate() {
                let colour = COLOURS[i % COLOURS.len()];
                chart
                    .draw_series(LineSeries::new(
                        s.points
                            .iter()
                            .copied()
                            .filter(|p| p.0.is_finite() && p.1.is_finite()),
                        colour.stroke_width(2),
                    ))
                    .map_err(|e| err(e.to_string()))?
                    .label(s.label.as_str())
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
                    });
            }
            if panel.series.len() > 1 {
                chart
                    .configure_series_labels()
                    .position(SeriesLabelPosition::LowerRight)
                    .background_style(WHITE.mix(0.8))
                    .border_style(BLACK)
                    .label_font(("sans-serif", 12))
                    .draw()
                    .map_err(|e| err(e.to_string()))?;
            }
        }
        root.present().map_err(|e| err(e.to_string()))?;
    }
    Ok(svg.into_bytes())
}
