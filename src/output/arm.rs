//! What `linkopt arm` writes: the frequencies of every configuration (`frequencies.csv`),
//! their plot against the swept joint angle (`frequencies.svg`) and a summary with the
//! worst configuration for the first frequency (`summary.json`); with `[*.optimise]` the
//! optimised design and its frequencies; for a spatial arm with `[spatial_arm.convergence]`
//! the sweep at every element count (`convergence.csv`, `convergence.svg`).

use crate::app::arm::{ArmDesignRun, ArmRun};
use crate::arm::design::DesignableArm;
use crate::arm::response::ArmInput;
use crate::arm::spatial::SpatialArm;
use crate::error::Result;
use crate::io::{csv_error, to_json};
use crate::optim::Status;
use crate::output::plot::{panels_svg, Panel, Series};
use crate::output::result_set::{replace_unless_a_converged_result_is_lost, Replacement};
use crate::spec::{ArmProblem, SpatialArmProblem};
use serde::Serialize;

/// Every file an arm's result set may hold (the optional ones: with dampers, a motion, a
/// design, its limits, a convergence study), each written only where its run has it.
pub const FILES: [&str; 14] = [
    "frequencies.csv",
    "frequencies.svg",
    "summary.json",
    "damping.csv",
    "response.csv",
    "response.svg",
    "design.csv",
    "optimised_damping.csv",
    "optimised_response.csv",
    "optimised_frequencies.csv",
    "tip_deflections.csv",
    "stresses.csv",
    "convergence.csv",
    "convergence.svg",
];

/// What the outputs need of an arm file, planar or spatial.
pub struct FileView<'a> {
    pub file: &'a str,
    pub title: &'a str,
    pub modes: usize,
    pub angles_deg: &'a [f64],
    /// The swept joint (0-based; the first without a sweep).
    pub sweep_joint: usize,
}

impl ArmProblem {
    pub fn view(&self) -> FileView<'_> {
        FileView {
            file: &self.file,
            title: &self.title,
            modes: self.modes,
            angles_deg: &self.angles_deg,
            sweep_joint: self.sweep.as_ref().map_or(0, |s| s.joint),
        }
    }
}

impl SpatialArmProblem {
    pub fn view(&self) -> FileView<'_> {
        FileView {
            file: &self.file,
            title: &self.title,
            modes: self.modes,
            angles_deg: &self.angles_deg,
            sweep_joint: self.sweep.as_ref().map_or(0, |s| s.joint),
        }
    }
}

/// The status of the optimisation whose result set `dir` holds, if it holds a complete
/// arm result set with an optimised design: every file of `names` present and
/// `summary.json` readable with `optimised.status`. Anything less gives `None`.
pub fn existing_design_status(dir: &std::path::Path, names: &[&str]) -> Option<Status> {
    if !names.iter().all(|n| dir.join(n).is_file()) {
        return None;
    }
    let text = crate::io::read_input(&dir.join("summary.json")).ok()?;
    let value: serde_json::Value = serde_json::from_str(&text).ok()?;
    serde_json::from_value(value.get("optimised")?.get("status")?.clone()).ok()
}

/// Write an arm run's result set into `dir` under the rule of `optimise`: a design that did
/// not converge never replaces a complete converged one. `status` is the optimisation's,
/// `None` for a run without one (always written).
pub fn write_arm_files(
    dir: &std::path::Path,
    files: &[(&str, Vec<u8>)],
    status: Option<Status>,
) -> Result<Replacement> {
    let names: Vec<&str> = files.iter().map(|(n, _)| *n).collect();
    replace_unless_a_converged_result_is_lost(
        dir,
        files,
        status.unwrap_or(Status::Converged),
        |d| existing_design_status(d, &names),
    )
}

/// `design.csv`: link, element, x_start_m, x_end_m, design_m of the optimised arm.
pub fn design_csv(design: &ArmDesignRun) -> Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(["link", "element", "x_start_m", "x_end_m", "design_m"])
        .map_err(csv_error)?;
    for (i, link) in design.arm.links.iter().enumerate() {
        let nodes = link.node_positions_m();
        for (e, x) in link.design.iter().enumerate() {
            w.write_record([
                (i + 1).to_string(),
                (e + 1).to_string(),
                format!("{:.12e}", nodes[e]),
                format!("{:.12e}", nodes[e + 1]),
                format!("{x:.12e}"),
            ])
            .map_err(csv_error)?;
        }
    }
    w.into_inner().map_err(csv_error)
}

/// `design.csv` of a spatial arm: link, element, x_start_m, x_end_m, scale (of the
/// reference section: A = s A₀, second moments s² I₀), area_m2.
pub fn spatial_design_csv(design: &ArmDesignRun<SpatialArm>) -> Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record([
        "link",
        "element",
        "x_start_m",
        "x_end_m",
        "scale",
        "area_m2",
    ])
    .map_err(csv_error)?;
    for (i, link) in design.arm.links.iter().enumerate() {
        let h = link.element_length_m();
        for (e, s) in link.scales.iter().enumerate() {
            w.write_record([
                (i + 1).to_string(),
                (e + 1).to_string(),
                format!("{:.12e}", h * e as f64),
                format!("{:.12e}", h * (e + 1) as f64),
                format!("{s:.12e}"),
                format!("{:.12e}", s * link.section.area_m2),
            ])
            .map_err(csv_error)?;
        }
    }
    w.into_inner().map_err(csv_error)
}

/// The files every arm run writes: `frequencies.csv`, `frequencies.svg`, `summary.json`,
/// and with a design `design.csv` (by `design_csv`) and `optimised_frequencies.csv`.
pub fn arm_files<A: DesignableArm>(
    view: &FileView,
    run: &ArmRun,
    design: Option<&ArmDesignRun<A>>,
    design_csv: impl Fn(&ArmDesignRun<A>) -> Result<Vec<u8>>,
) -> Result<Vec<(&'static str, Vec<u8>)>> {
    let mut files = vec![
        ("frequencies.csv", frequencies_csv(run)?),
        ("frequencies.svg", frequencies_svg(view, run)?),
        ("summary.json", summary_json(view, run, design).into_bytes()),
    ];
    if let Some(damped) = &run.damped {
        files.push(("damping.csv", damping_csv(run, damped)?));
    }
    if let Some(response) = &run.response {
        files.push(("response.csv", response_csv(response)?));
        files.push(("response.svg", response_svg(view, response)?));
    }
    if let Some(d) = design {
        files.push(("design.csv", design_csv(d)?));
        if let Some(damped) = &d.sweep.damped {
            files.push(("optimised_damping.csv", damping_csv(&d.sweep, damped)?));
        }
        if let Some(response) = &d.sweep.response {
            files.push(("optimised_response.csv", response_csv(response)?));
        }
        files.push(("optimised_frequencies.csv", frequencies_csv(&d.sweep)?));
        if let Some([limit, _, _]) = d.tip_deflection_m {
            files.push((
                "tip_deflections.csv",
                case_table(&d.case_deflections, "tip_deflection_m", limit)?,
            ));
        }
        if let Some(([limit, _, _], _)) = d.stress_pa {
            files.push((
                "stresses.csv",
                case_table(&d.case_stresses, "stress_pa", limit)?,
            ));
        }
    }
    Ok(files)
}

/// A per-case table of a limited response `name` (`tip_deflections.csv`,
/// `stresses.csv`): angle_1_deg … angle_n_deg, payload_kg, reference_{name}, {name},
/// max_{name}.
fn case_table(cases: &[(Vec<f64>, f64, f64, f64)], name: &str, limit: f64) -> Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let angles = cases.first().map_or(0, |c| c.0.len());
    let header: Vec<String> = (1..=angles)
        .map(|i| format!("angle_{i}_deg"))
        .chain([
            "payload_kg".to_string(),
            format!("reference_{name}"),
            name.to_string(),
            format!("max_{name}"),
        ])
        .collect();
    w.write_record(&header).map_err(csv_error)?;
    for (angles, payload, before, after) in cases {
        let row: Vec<String> = angles
            .iter()
            .map(|a| format!("{a:.9}"))
            .chain([payload, before, after, &limit].map(|v| format!("{v:.12e}")))
            .collect();
        w.write_record(&row).map_err(csv_error)?;
    }
    w.into_inner().map_err(csv_error)
}

/// `frequencies.csv`: angle_1_deg … angle_n_deg, f1_hz … fm_hz per configuration.
pub fn frequencies_csv(run: &ArmRun) -> Result<Vec<u8>> {
    frequency_table(&[(None, run)])
}

/// An arm's payload sweep as CSV: payload_ratio, payload_mass_kg, f1_hz … fN_hz (the
/// file's configuration), one row per ratio.
pub fn payload_sweep_csv(sweep: &crate::app::arm::PayloadSweep) -> Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let modes = sweep.rows.first().map_or(0, |r| r.2.len());
    let header: Vec<String> = ["payload_ratio".to_string(), "payload_mass_kg".to_string()]
        .into_iter()
        .chain((1..=modes).map(|k| format!("f{k}_hz")))
        .collect();
    w.write_record(&header).map_err(csv_error)?;
    for (mu, mass, f) in &sweep.rows {
        let row: Vec<String> = [format!("{mu:.9}"), format!("{mass:.12e}")]
            .into_iter()
            .chain(f.iter().map(|v| format!("{v:.12e}")))
            .collect();
        w.write_record(&row).map_err(csv_error)?;
    }
    w.into_inner().map_err(csv_error)
}

/// The plot of an arm's payload sweep: every frequency against µ.
pub fn payload_sweep_svg(
    problem: &FileView,
    sweep: &crate::app::arm::PayloadSweep,
) -> Result<Vec<u8>> {
    let modes = sweep.rows.first().map_or(0, |r| r.2.len());
    let series = (0..modes)
        .map(|k| Series {
            label: format!("f{}", k + 1),
            points: sweep.rows.iter().map(|(mu, _, f)| (*mu, f[k])).collect(),
        })
        .collect();
    let angles: Vec<String> = sweep.angles_deg.iter().map(|a| format!("{a}")).collect();
    panels_svg(
        &format!(
            "{} at joint angles [{}]°",
            plot_title(problem),
            angles.join(", ")
        ),
        &[Panel {
            x_desc: format!(
                "payload ratio µ = payload mass / {:.4} kg",
                sweep.reference_mass_kg
            ),
            y_desc: "frequency (Hz)".into(),
            series,
        }],
    )
}

/// The file view of an arm file's problem (for titles and summaries).
fn arm_view(problem: &crate::spec::AnyProblem) -> Result<FileView<'_>> {
    use crate::spec::AnyProblem;
    match problem {
        AnyProblem::Arm(p) => Ok(p.view()),
        AnyProblem::SpatialArm(p) => Ok(p.view()),
        AnyProblem::Link(_) => Err(crate::Error::invalid(
            "problem",
            "a link's file: arm outputs take an [arm] or [spatial_arm] file",
        )),
    }
}

/// Write an arm's payload sweep to `targets`: the table, and beside a file its plot, the
/// two replaced as one unit.
pub fn write_payload_sweep(
    targets: &crate::output::sweep::SweepTargets,
    problem: &crate::spec::AnyProblem,
    sweep: &crate::app::arm::PayloadSweep,
) -> Result<()> {
    use crate::io::{write_atomic_group, write_output, OutputTarget};
    let csv = payload_sweep_csv(sweep)?;
    match (&targets.table, &targets.plot) {
        (OutputTarget::File(table), Some(OutputTarget::File(plot))) => {
            let svg = payload_sweep_svg(&arm_view(problem)?, sweep)?;
            write_atomic_group(&[(table.as_path(), &csv), (plot.as_path(), &svg)])
        }
        (table, _) => write_output(table, &csv),
    }
}

/// The result set of `linkopt simulate` on an arm file: what `linkopt arm` writes for the
/// file without its optimisation.
pub fn simulation_files(
    problem: &crate::spec::AnyProblem,
    run: &ArmRun,
) -> Result<Vec<(&'static str, Vec<u8>)>> {
    arm_files::<crate::arm::Arm>(&arm_view(problem)?, run, None, design_csv)
}

/// `convergence.csv`: elements_per_link, then the columns of `frequencies.csv`.
pub fn convergence_csv(runs: &[(usize, ArmRun)]) -> Result<Vec<u8>> {
    let rows: Vec<(Option<usize>, &ArmRun)> = runs.iter().map(|(n, r)| (Some(*n), r)).collect();
    frequency_table(&rows)
}

/// Rows of every run, each led by its element count where one is given.
fn frequency_table(runs: &[(Option<usize>, &ArmRun)]) -> Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let Some((count, first)) = runs.first() else {
        return w.into_inner().map_err(csv_error);
    };
    let angles = first.configurations_deg.first().map_or(0, |c| c.len());
    let modes = first.frequencies_hz.first().map_or(0, |f| f.len());
    let header: Vec<String> = count
        .map(|_| "elements_per_link".to_string())
        .into_iter()
        .chain((1..=angles).map(|i| format!("angle_{i}_deg")))
        .chain((1..=modes).map(|k| format!("f{k}_hz")))
        .collect();
    w.write_record(&header).map_err(csv_error)?;
    for (count, run) in runs {
        for (c, f) in run.configurations_deg.iter().zip(&run.frequencies_hz) {
            let row: Vec<String> = count
                .map(|n| n.to_string())
                .into_iter()
                .chain(c.iter().map(|a| format!("{a:.9}")))
                .chain(f.iter().map(|v| format!("{v:.12e}")))
                .collect();
            w.write_record(&row).map_err(csv_error)?;
        }
    }
    w.into_inner().map_err(csv_error)
}

/// `damping.csv`: angle_1_deg … angle_n_deg, then per mode k zeta_k, fd_k_hz (the damped
/// frequency) and fn_k_hz (the natural frequency of the damped mode) per configuration.
fn damping_csv(run: &ArmRun, damped: &[crate::arm::damping::DampedModes]) -> Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let angles = run.configurations_deg.first().map_or(0, |c| c.len());
    let modes = damped.first().map_or(0, |d| d.natural_hz.len());
    let header: Vec<String> = (1..=angles)
        .map(|i| format!("angle_{i}_deg"))
        .chain((1..=modes).flat_map(|k| {
            [
                format!("zeta_{k}"),
                format!("fd_{k}_hz"),
                format!("fn_{k}_hz"),
            ]
        }))
        .collect();
    w.write_record(&header).map_err(csv_error)?;
    for (c, d) in run.configurations_deg.iter().zip(damped) {
        let row: Vec<String> = c
            .iter()
            .map(|a| format!("{a:.9}"))
            .chain((0..d.natural_hz.len()).flat_map(|k| {
                [d.damping_ratios[k], d.damped_hz[k], d.natural_hz[k]].map(|v| format!("{v:.12e}"))
            }))
            .collect();
        w.write_record(&row).map_err(csv_error)?;
    }
    w.into_inner().map_err(csv_error)
}

/// `response.csv`: time_s, torque_nm, tip_x_m, tip_y_m (the tip's displacement in the
/// base frame) and joint_rotation_rad (the driven joint's); with a free hub or joint also
/// relative_tip_x_m, relative_tip_y_m (relative to their rigid-body rotations). Driven by
/// a tip force, force_n and tip_along_force_m (the tip's displacement along the force)
/// stand for torque_nm and joint_rotation_rad.
fn response_csv(r: &crate::arm::response::ArmResponse) -> Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let axes = ["tip_x_m", "tip_y_m", "tip_z_m"];
    let relative_axes = ["relative_tip_x_m", "relative_tip_y_m", "relative_tip_z_m"];
    let components = r.tip_m.first().map_or(2, |t| t.len()).min(3);
    let relative = if r.relative_tip_m.is_empty() {
        0
    } else {
        components
    };
    let [input, own] = r.input.labels().columns;
    let header: Vec<&str> = ["time_s", input]
        .into_iter()
        .chain(axes[..components].iter().copied())
        .chain([own])
        .chain(relative_axes[..relative].iter().copied())
        .collect();
    w.write_record(&header).map_err(csv_error)?;
    for i in 0..r.time_s.len() {
        let deflection = r.relative_tip_m.get(i).map_or(&[][..], |d| d.as_slice());
        let values = std::iter::once(r.torque_nm[i])
            .chain(r.tip_m[i].iter().copied())
            .chain([r.joint_rotation_rad[i]])
            .chain(deflection.iter().copied());
        let row: Vec<String> = std::iter::once(format!("{:.9e}", r.time_s[i]))
            .chain(values.map(|v| format!("{v:.12e}")))
            .collect();
        w.write_record(&row).map_err(csv_error)?;
    }
    w.into_inner().map_err(csv_error)
}

/// `response.svg`: the input, the tip's displacement and the input's own displacement (the
/// joint's rotation, or the tip's displacement along the force) in time.
fn response_svg(problem: &FileView, r: &crate::arm::response::ArmResponse) -> Result<Vec<u8>> {
    let series = |label: &str, values: Vec<f64>| Series {
        label: label.to_string(),
        points: r.time_s.iter().copied().zip(values).collect(),
    };
    let tip = |axis: usize| r.tip_m.iter().map(|t| 1e3 * t[axis]).collect();
    let labels = r.input.labels();
    panels_svg(
        &plot_title(problem),
        &[
            Panel {
                x_desc: "time (s)".to_string(),
                y_desc: format!("{} ({})", labels.name, labels.unit),
                series: vec![series(labels.name, r.torque_nm.clone())],
            },
            Panel {
                x_desc: "time (s)".to_string(),
                y_desc: "tip displacement (mm)".to_string(),
                series: ["X", "Y", "Z"]
                    .iter()
                    .take(r.tip_m.first().map_or(2, |t| t.len()))
                    .enumerate()
                    .map(|(axis, label)| series(label, tip(axis)))
                    .chain(
                        ["X relative", "Y relative", "Z relative"]
                            .iter()
                            .take(r.tip_m.first().map_or(2, |t| t.len()))
                            .enumerate()
                            .filter(|_| !r.relative_tip_m.is_empty())
                            .map(|(axis, label)| {
                                series(
                                    label,
                                    r.relative_tip_m.iter().map(|t| 1e3 * t[axis]).collect(),
                                )
                            }),
                    )
                    .collect(),
            },
            Panel {
                x_desc: "time (s)".to_string(),
                y_desc: labels.own_axis.to_string(),
                series: vec![series(
                    labels.own_name,
                    r.joint_rotation_rad.iter().map(|v| 1e3 * v).collect(),
                )],
            },
        ],
    )
}

/// `frequencies.svg`: every mode's frequency against the swept joint angle.
pub fn frequencies_svg(problem: &FileView, run: &ArmRun) -> Result<Vec<u8>> {
    let joint = problem.sweep_joint;
    let modes = run.frequencies_hz.first().map_or(0, |f| f.len());
    let series = (0..modes)
        .map(|k| Series {
            label: format!("f{}", k + 1),
            points: sweep_points(run, joint, k),
        })
        .collect();
    panels_svg(
        &plot_title(problem),
        &[Panel {
            x_desc: format!("joint {} angle (deg)", joint + 1),
            y_desc: "natural frequency (Hz)".to_string(),
            series,
        }],
    )
}

/// `convergence.svg`: one panel per mode, its frequency against the swept joint angle at
/// every element count.
pub fn convergence_svg(problem: &FileView, runs: &[(usize, ArmRun)]) -> Result<Vec<u8>> {
    let joint = problem.sweep_joint;
    let panels: Vec<Panel> = (0..problem.modes)
        .map(|k| Panel {
            x_desc: format!("joint {} angle (deg)", joint + 1),
            y_desc: format!("f{} (Hz)", k + 1),
            series: runs
                .iter()
                .map(|(n, run)| Series {
                    label: format!("{n} element{} per link", if *n == 1 { "" } else { "s" }),
                    points: sweep_points(run, joint, k),
                })
                .collect(),
        })
        .collect();
    panels_svg(&plot_title(problem), &panels)
}

fn sweep_points(run: &ArmRun, joint: usize, mode: usize) -> Vec<(f64, f64)> {
    run.configurations_deg
        .iter()
        .zip(&run.frequencies_hz)
        .map(|(c, f)| (c[joint], f[mode]))
        .collect()
}

fn plot_title(problem: &FileView) -> String {
    crate::spec::title_or_name(problem.title, problem.file)
}

#[derive(Serialize)]
struct Summary<'a> {
    problem: &'a str,
    title: &'a str,
    configurations: usize,
    modes: usize,
    /// The file's configuration and its frequencies (the first configuration without a
    /// sweep).
    angles_deg: &'a [f64],
    /// The lowest first frequency over the configurations and where it occurs.
    lowest_f1_hz: f64,
    lowest_f1_angles_deg: &'a [f64],
    highest_f1_hz: f64,
    highest_f1_angles_deg: &'a [f64],
    /// With dampers: the least damping ratio over the configurations and modes, and
    /// where (the configuration and the mode, 1-based).
    #[serde(skip_serializing_if = "Option::is_none")]
    least_damping_ratio: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    least_damping_ratio_angles_deg: Option<&'a [f64]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    least_damping_ratio_mode: Option<usize>,
    /// With an `[arm.simulation]`: the largest tip displacement over the run and after the
    /// torque ends (the residual vibration), m, and the largest joint rotation, rad.
    #[serde(skip_serializing_if = "Option::is_none")]
    max_tip_displacement_m: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    residual_tip_displacement_m: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    max_joint_rotation_rad: Option<f64>,
    /// Driven by a tip force instead: the largest tip displacement along it, m.
    #[serde(skip_serializing_if = "Option::is_none")]
    max_tip_along_force_m: Option<f64>,
    /// With a free hub or joint: the same two for the tip's displacement relative to their
    /// rigid-body rotations (the links' deflection seen from the turning joints), m.
    #[serde(skip_serializing_if = "Option::is_none")]
    max_relative_tip_displacement_m: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    residual_relative_tip_displacement_m: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    optimised: Option<DesignSummary>,
    /// With `optimise --starts N`: every start's outcome and the one reported.
    #[serde(skip_serializing_if = "Option::is_none")]
    multistart: Option<&'a crate::study::multistart::MultiStartSummary>,
}

#[derive(Serialize)]
struct DesignSummary {
    status: &'static str,
    iterations: usize,
    evaluations: usize,
    kkt_error: f64,
    max_violation: f64,
    wall_time_s: f64,
    /// "max-worst-f1" (at the mass budget) or "min-mass" (above `min_f1_hz`).
    objective: &'static str,
    #[serde(skip_serializing_if = "Option::is_none")]
    min_f1_hz: Option<f64>,
    /// With a static tip deflection limit: the limit and the largest deflection over the
    /// cases, reference and optimised arm, m.
    #[serde(skip_serializing_if = "Option::is_none")]
    max_tip_deflection_m: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    reference_worst_tip_deflection_m: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    worst_tip_deflection_m: Option<f64>,
    /// With a stress limit: the limit, the KS parameter, and the largest stress over the
    /// cases, reference and optimised arm, Pa.
    #[serde(skip_serializing_if = "Option::is_none")]
    max_stress_pa: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    stress_ks_parameter: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    reference_worst_stress_pa: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    worst_stress_pa: Option<f64>,
    /// With an `[arm.simulation]`: the optimised arm's largest tip displacement over the
    /// run and after the torque ends, m.
    #[serde(skip_serializing_if = "Option::is_none")]
    max_tip_displacement_m: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    residual_tip_displacement_m: Option<f64>,
    /// With a free hub or joint, the same relative to their rigid-body rotations.
    #[serde(skip_serializing_if = "Option::is_none")]
    max_relative_tip_displacement_m: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    residual_relative_tip_displacement_m: Option<f64>,
    reference_mass_kg: f64,
    mass_kg: f64,
    /// The lowest f1 over `[arm.optimise]`'s configurations: reference arm, optimised arm.
    reference_worst_f1_hz: f64,
    worst_f1_hz: f64,
    worst_f1_ratio: f64,
}

/// `summary.json`.
pub fn summary_json<A: DesignableArm>(
    problem: &FileView,
    run: &ArmRun,
    design: Option<&ArmDesignRun<A>>,
) -> String {
    let f1: Vec<f64> = run.frequencies_hz.iter().map(|f| f[0]).collect();
    let arg = |better: fn(f64, f64) -> bool| {
        let mut best = 0;
        for (i, &v) in f1.iter().enumerate() {
            if better(v, f1[best]) {
                best = i;
            }
        }
        best
    };
    let (lo, hi) = (arg(|a, b| a < b), arg(|a, b| a > b));
    let relative = run.response.as_ref().and_then(|r| r.relative_maxima_m());
    // The largest |joint rotation| (driven by a torque) or |tip along the force| (by a
    // tip force), whichever drove the run.
    let own_maximum = |force: bool| {
        run.response
            .as_ref()
            .filter(|r| matches!(r.input, ArmInput::TipForce { .. }) == force)
            .map(|r| {
                r.joint_rotation_rad
                    .iter()
                    .fold(0.0_f64, |m, v| m.max(v.abs()))
            })
    };
    let optimised_relative = design
        .and_then(|d| d.sweep.response.as_ref())
        .and_then(|r| r.relative_maxima_m());
    // (ζ, configuration, mode) of the least damped mode, the first where several tie.
    let least = run.damped.as_ref().and_then(|damped| {
        let mut best: Option<(f64, usize, usize)> = None;
        for (c, d) in damped.iter().enumerate() {
            for (k, &z) in d.damping_ratios.iter().enumerate() {
                if best.is_none_or(|b| z < b.0) {
                    best = Some((z, c, k));
                }
            }
        }
        best
    });
    to_json(&Summary {
        problem: problem.file,
        title: problem.title,
        configurations: run.frequencies_hz.len(),
        modes: problem.modes,
        angles_deg: problem.angles_deg,
        lowest_f1_hz: f1[lo],
        lowest_f1_angles_deg: &run.configurations_deg[lo],
        highest_f1_hz: f1[hi],
        highest_f1_angles_deg: &run.configurations_deg[hi],
        least_damping_ratio: least.map(|l| l.0),
        least_damping_ratio_angles_deg: least.map(|l| run.configurations_deg[l.1].as_slice()),
        least_damping_ratio_mode: least.map(|l| l.2 + 1),
        max_tip_displacement_m: run.response.as_ref().map(|r| r.tip_maxima_m().0),
        residual_tip_displacement_m: run.response.as_ref().map(|r| r.tip_maxima_m().1),
        max_joint_rotation_rad: own_maximum(false),
        max_tip_along_force_m: own_maximum(true),
        max_relative_tip_displacement_m: relative.map(|d| d.0),
        residual_relative_tip_displacement_m: relative.map(|d| d.1),
        multistart: design.and_then(|d| d.multistart.as_ref()),
        optimised: design.map(|d| DesignSummary {
            status: d.result.status.as_str(),
            iterations: d.result.effort.iterations,
            evaluations: d.result.effort.evaluations,
            kkt_error: d.result.kkt.error(),
            max_violation: d.result.max_violation,
            wall_time_s: d.result.effort.wall_time_s,
            objective: if d.min_f1_hz.is_some() {
                "min-mass"
            } else {
                "max-worst-f1"
            },
            min_f1_hz: d.min_f1_hz,
            max_tip_deflection_m: d.tip_deflection_m.map(|t| t[0]),
            reference_worst_tip_deflection_m: d.tip_deflection_m.map(|t| t[1]),
            worst_tip_deflection_m: d.tip_deflection_m.map(|t| t[2]),
            max_stress_pa: d.stress_pa.map(|s| s.0[0]),
            stress_ks_parameter: d.stress_pa.map(|s| s.1),
            reference_worst_stress_pa: d.stress_pa.map(|s| s.0[1]),
            worst_stress_pa: d.stress_pa.map(|s| s.0[2]),
            max_tip_displacement_m: d.sweep.response.as_ref().map(|r| r.tip_maxima_m().0),
            residual_tip_displacement_m: d.sweep.response.as_ref().map(|r| r.tip_maxima_m().1),
            max_relative_tip_displacement_m: optimised_relative.map(|d| d.0),
            residual_relative_tip_displacement_m: optimised_relative.map(|d| d.1),
            reference_mass_kg: d.reference_mass_kg,
            mass_kg: d.arm.mass_kg(),
            reference_worst_f1_hz: d.reference_worst_f1_hz,
            worst_f1_hz: d.worst_f1_hz,
            worst_f1_ratio: d.worst_f1_hz / d.reference_worst_f1_hz,
        }),
    })
}
