//! What the commands print: the analysis table, one-line reports of optimisations, arm
//! runs, simulations, Pareto fronts and gradient checks, and the benchmark rows. Each
//! function returns the lines; the command line prints them.

use crate::app::analyse::CaseReport;
use crate::app::arm::{ArmDesignRun, ArmRun};
use crate::app::bench::compare::SolverRow;
use crate::app::bench::BenchRow;
use crate::app::check_gradients::{QuantityCheck, TOLERANCE};
use crate::app::optimise::Summary;
use crate::app::simulate::LinkRun;
use crate::arm::design::DesignableArm;
use crate::optim::Status;
use crate::spec::Problem;

/// A plain-text table of the reports, for the terminal.
pub fn analysis_table(problem: &Problem, reports: &[CaseReport]) -> String {
    use std::fmt::Write;
    let mut out = String::new();
    let first = &reports[0];
    let title = problem.display_title();
    let _ = writeln!(out, "{title}");
    let load = if problem.static_gravity_m_s2 != 0.0 {
        format!(
            "{} N and its weight at {} m/s²",
            first.tip_force_n, problem.static_gravity_m_s2
        )
    } else {
        format!("{} N", first.tip_force_n)
    };
    let _ = writeln!(
        out,
        "  {} elements, {} section; link mass {:.6} kg; tip deflection under {load}: {:.6} mm",
        first.n_elements,
        problem.link.section.design_name().trim_end_matches("_m"),
        first.mass_kg,
        first.tip_deflection_m * 1e3
    );
    if !problem.supports.is_cantilever() {
        let _ = writeln!(
            out,
            "  beam configuration: {}",
            describe_supports(&problem.supports)
        );
    }
    let _ = writeln!(out);
    let _ = writeln!(
        out,
        "  {:>6}  {:>11}  {:>43}  {:>43}",
        "µ", "payload kg", "beam frequencies (Hz)", "system frequencies (Hz)"
    );
    for r in reports {
        let beam: Vec<String> = r.beam_frequencies_hz.iter().map(|f| fmt_hz(*f)).collect();
        let system = match &r.system_frequencies_hz {
            Some(s) => s.iter().map(|f| fmt_hz(*f)).collect::<Vec<_>>().join(" "),
            None => "(no hub)".to_string(),
        };
        // Fixed decimals while they fit the columns, exponents beyond.
        let ratio = if r.payload_ratio < 100.0 {
            format!("{:.3}", r.payload_ratio)
        } else {
            format!("{:.1e}", r.payload_ratio)
        };
        let mass = if r.payload_mass_kg < 1000.0 {
            format!("{:.6}", r.payload_mass_kg)
        } else {
            format!("{:.4e}", r.payload_mass_kg)
        };
        let _ = writeln!(
            out,
            "  {:>6}  {:>11}  {:>43}  {:>43}",
            ratio,
            mass,
            beam.join(" "),
            system
        );
    }
    out
}

/// Six significant digits, right-aligned in ten columns.
fn fmt_hz(f: f64) -> String {
    let digits = if f >= 1.0 {
        (5 - f.log10().floor() as i32).max(0) as usize
    } else {
        6
    };
    format!("{:>10.*}", digits, f)
}

/// "pinned root (spring 50 N·m/rad), tip on springs (200 N/m, 0 N·m/rad)" and the like.
fn describe_supports(s: &crate::fem::EndSupports) -> String {
    use crate::fem::{Support, Tip};
    let root = match s.root {
        Support::Clamped => "clamped root".to_string(),
        Support::Hub { joint: None, .. } => "pinned root".to_string(),
        Support::Hub { joint: Some(j), .. } => {
            format!("pinned root (spring {} N·m/rad)", j.stiffness_nm_per_rad)
        }
    };
    let tip = match s.tip {
        Tip::Free => "free tip".to_string(),
        Tip::Pinned => "pinned tip".to_string(),
        Tip::Clamped => "clamped tip".to_string(),
        Tip::Springs {
            translational_n_per_m,
            rotational_nm_per_rad,
        } => {
            format!("tip on springs ({translational_n_per_m} N/m, {rotational_nm_per_rad} N·m/rad)")
        }
    };
    format!("{root}, {tip}")
}

/// Up to ten element numbers, and how many there are beyond.
pub fn element_list(elements: &[usize]) -> String {
    let shown: Vec<String> = elements.iter().take(10).map(|e| e.to_string()).collect();
    if elements.len() > 10 {
        format!("{} … ({} in all)", shown.join(", "), elements.len())
    } else {
        shown.join(", ")
    }
}

/// The note that a start design was projected onto the bounds, if it was.
pub fn projected_start_note(file: &str, summary: &Summary) -> Option<String> {
    (!summary.start_projected_elements.is_empty()).then(|| {
        format!(
            "note: {file}: the start design lay outside the bounds at element(s) {}; it was \
             projected onto them",
            element_list(&summary.start_projected_elements)
        )
    })
}

/// Why nothing was written: the run did not converge and `dir` holds a converged result.
pub fn kept_converged(what: &str, status: Status, dir: &std::path::Path) -> String {
    format!(
        "{what} ended with status `{status}`; {} holds a complete converged result, which is \
         kept (nothing written)",
        dir.display()
    )
}

/// What an optimisation found, after its result set was written.
pub fn optimised(file: &str, summary: &Summary, dir: &std::path::Path) -> Vec<String> {
    let mut lines = vec![
        format!(
            "{file}: {} after {} iterations ({} evaluations, {:.3} s)",
            summary.status, summary.iterations, summary.evaluations, summary.wall_time_s
        ),
        format!(
            "  {} = {:.6e} ({:.4}× the uniform link's {:.6e}); mass {:.6} kg ({})",
            summary.objective_name,
            summary.objective,
            summary.objective_ratio,
            summary.uniform_objective,
            summary.mass_kg,
            match summary.mass_budget_kg {
                Some(b) => format!("budget {b:.6} kg"),
                None => "no budget".to_string(),
            }
        ),
    ];
    if !summary.uncertified.is_empty() {
        lines.push(format!(
            "  converged at the acceptable level only (no step reduces the merit function at \
             the precision of the function values): {}",
            summary.uncertified.join(", ")
        ));
    }
    if let (Some(n), Some(distinct), Some(best)) =
        (summary.starts, summary.distinct_optima, summary.best_start)
    {
        lines.push(format!(
            "  {n} starts: {distinct} distinct optima; the best from start {best}"
        ));
    }
    lines.push(format!("  wrote {}", dir.display()));
    lines
}

/// What an arm's optimisation found (printed before its result set is written).
pub fn arm_design<A: DesignableArm>(file: &str, d: &ArmDesignRun<A>) -> String {
    let gain = match d.min_f1_hz {
        Some(floor) => format!(
            "mass {:.6} -> {:.6} kg ({:.3}x) with worst f1 {:.4} Hz (floor {floor} Hz)",
            d.reference_mass_kg,
            d.arm.mass_kg(),
            d.arm.mass_kg() / d.reference_mass_kg,
            d.worst_f1_hz
        ),
        None => format!(
            "worst f1 {:.4} -> {:.4} Hz ({:.3}x)",
            d.reference_worst_f1_hz,
            d.worst_f1_hz,
            d.worst_f1_hz / d.reference_worst_f1_hz
        ),
    };
    let sag = match d.tip_deflection_m {
        Some([limit, before, after]) => format!(
            "; worst tip deflection {:.3} -> {:.3} mm (limit {:.3} mm)",
            before * 1e3,
            after * 1e3,
            limit * 1e3
        ),
        None => String::new(),
    };
    let stress = match d.stress_pa {
        Some(([limit, before, after], _)) => format!(
            "; largest stress {:.3} -> {:.3} MPa (limit {:.3} MPa)",
            before * 1e-6,
            after * 1e-6,
            limit * 1e-6
        ),
        None => String::new(),
    };
    let starts = match &d.multistart {
        Some(m) => format!(
            "\n  {} starts: {} distinct optima; the best from start {}",
            m.starts, m.distinct_optima, m.best_start
        ),
        None => String::new(),
    };
    format!(
        "{file}: optimised {} after {} iterations: {gain}{sag}{stress}{starts}",
        d.result.status, d.result.effort.iterations,
    )
}

/// What an arm run found, after its result set was written.
pub fn arm_run(file: &str, result: &ArmRun, elapsed_s: f64, dir: &std::path::Path) -> Vec<String> {
    let f1 = result.frequencies_hz.iter().map(|f| f[0]);
    let (lo, hi) = f1.fold((f64::INFINITY, 0.0_f64), |(l, h), v| (l.min(v), h.max(v)));
    let count = result.frequencies_hz.len();
    let mut lines = vec![format!(
        "{file}: {count} configuration{} in {elapsed_s:.3} s; f1 from {lo:.4} to {hi:.4} Hz",
        if count == 1 { "" } else { "s" }
    )];
    if let Some(r) = &result.response {
        let (all, residual) = r.tip_maxima_m();
        lines.push(format!(
            "{file}: {:.3} s of motion: largest tip displacement {:.4} mm, {:.4} mm after the \
             torque ends at {:.3} s",
            r.time_s.last().map_or(0.0, |t| *t),
            all * 1e3,
            residual * 1e3,
            r.torque_end_s
        ));
        if let Some((all, residual)) = r.relative_maxima_m() {
            lines.push(format!(
                "{file}: tip relative to the free joints' rotation: largest {:.4} mm, {:.4} mm \
                 after the torque ends",
                all * 1e3,
                residual * 1e3
            ));
        }
    }
    lines.push(format!("  wrote {}", dir.display()));
    lines
}

/// What a simulation found (its first case), after its result set was written.
pub fn simulated(file: &str, run: &LinkRun, dir: &std::path::Path, names: &[&str]) -> Vec<String> {
    let mut lines = Vec::new();
    let first = &run.cases[0];
    if let (Some(s), Some(h)) = (&first.summary, &first.history) {
        lines.push(format!(
            "{file}: hub angle {:.4}° at the end of the torque, {:.4}° at {} s; max tip \
             deflection {:.4} mm at {:.4} s; residual {:.4} mm",
            s.hub_angle_end_of_torque_deg,
            s.hub_angle_final_deg,
            h.time_s.last().copied().unwrap_or(0.0),
            s.max_tip_deflection_m * 1e3,
            s.max_tip_deflection_time_s,
            s.residual_amplitude_m * 1e3,
        ));
    }
    if let Some(f) = &first.frf {
        let peaks: Vec<String> = f
            .peaks
            .iter()
            .take(4)
            .map(|p| format!("{:.4} Hz", p.frequency_hz))
            .collect();
        lines.push(format!(
            "{file}: resonance peaks of the tip deflection at {}",
            if peaks.is_empty() {
                "none in the band".to_string()
            } else {
                peaks.join(", ")
            }
        ));
    }
    lines.push(format!("wrote {} ({})", dir.display(), names.join(", ")));
    lines
}

/// The table of a gradient check: every quantity's relative error, then the worst.
pub fn gradient_checks(checks: &[QuantityCheck], worst: f64) -> Vec<String> {
    let width = checks
        .iter()
        .map(|c| c.quantity.chars().count())
        .max()
        .unwrap_or(0)
        .max(28);
    let mut lines = vec![format!("{:<width$} {:>14}", "quantity", "relative error")];
    for c in checks {
        let reference = c
            .reference_step
            .map(|h| {
                format!(
                    "  (differences at step {h:.0e}, extrapolated: the value's rounding at this \
                     design needs it)"
                )
            })
            .unwrap_or_default();
        let tolerance = if c.tolerance != TOLERANCE {
            format!(
                "  (passes up to {:.0e}: a simulation's rounding)",
                c.tolerance
            )
        } else {
            String::new()
        };
        let note = c
            .note
            .as_ref()
            .map(|n| format!("  ({n})"))
            .unwrap_or_default();
        lines.push(format!(
            "{:<width$} {:>14.2e}{note}{tolerance}{reference}",
            c.quantity, c.relative_error,
        ));
    }
    lines.push(format!("worst: {worst:.2e}"));
    lines
}

/// "ok" for a converged run, else its status, in the benchmark tables.
fn short_status(status: &str) -> String {
    if status == Status::Converged.as_str() {
        "ok".to_string()
    } else {
        status.to_string()
    }
}

/// The header of `bench`'s table.
pub fn bench_header() -> String {
    format!(
        "{:<42} {:>5} {:>9} {:>12} {:>5} {:>6} {:>12} {:>8}   {:>9} {:>12} {:>5} {:>8} {:>9}",
        "problem",
        "n",
        "status",
        "median (ms)",
        "iter",
        "evals",
        "1 eval (ms)",
        "ratio",
        "slsqp",
        "median (ms)",
        "iter",
        "vs slsqp",
        "obj. gap"
    )
}

/// One row of `bench`'s table.
pub fn bench_row(r: &BenchRow) -> String {
    let reference = match &r.slsqp {
        Some(s) => format!(
            "{:>9} {:>12.3} {:>5} {:>8.2} {:>9.1e}",
            short_status(&s.status),
            s.median_time_s * 1e3,
            s.iterations,
            r.time_ratio_to_slsqp.unwrap_or(f64::NAN),
            r.objective_gap_to_slsqp.unwrap_or(f64::NAN)
        ),
        None => format!("{:>9}", "-"),
    };
    format!(
        "{:<42} {:>5} {:>9} {:>12.3} {:>5} {:>6} {:>12.4} {:>8.1}   {reference}",
        r.problem,
        r.n_elements,
        short_status(&r.status),
        r.median_time_s * 1e3,
        r.iterations,
        r.evaluations,
        r.baseline_evaluation_s * 1e3,
        r.time_in_evaluations
    )
}

/// The header of the solver comparison's table.
pub fn solver_header() -> String {
    format!(
        "{:<44} {:>5} {:<8} {:<20} {:>9} {:>5} {:>6} {:>11}",
        "problem", "n", "solver", "status", "KKT", "iter", "evals", "median (ms)"
    )
}

/// One row of the solver comparison's table.
pub fn solver_row(r: &SolverRow) -> String {
    format!(
        "{:<44} {:>5} {:<8} {:<20} {:>9.1e} {:>5} {:>6} {:>11.3}",
        r.problem,
        r.n_elements,
        r.solver,
        r.status,
        r.kkt_error,
        r.iterations,
        r.evaluations,
        r.wall_time_s * 1e3
    )
}

/// The frequencies of an arm's configurations, one row each: the joint angles, then the
/// lowest frequencies.
pub fn arm_table(title: &str, run: &ArmRun) -> String {
    use std::fmt::Write;
    let mut out = String::new();
    let _ = writeln!(out, "{title}");
    let _ = writeln!(
        out,
        "  {} configuration{}",
        run.configurations_deg.len(),
        if run.configurations_deg.len() == 1 {
            ""
        } else {
            "s"
        }
    );
    let _ = writeln!(out);
    let _ = writeln!(
        out,
        "  {:>28}  {:>43}",
        "joint angles (deg)", "frequencies (Hz)"
    );
    for (angles, f) in run.configurations_deg.iter().zip(&run.frequencies_hz) {
        let angles: Vec<String> = angles.iter().map(|a| format!("{a:.2}")).collect();
        let f: Vec<String> = f.iter().map(|v| fmt_hz(*v)).collect();
        let _ = writeln!(out, "  {:>28}  {:>43}", angles.join(" "), f.join(" "));
    }
    out
}
