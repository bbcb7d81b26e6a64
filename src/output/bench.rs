//! The files of a solver comparison: `bench.csv` (one row per problem and solver),
//! `bench.md` (the tables) and `bench.svg` (the performance profile).

use crate::app::bench::compare::{SolverRow, SOLVED_GAP};
use crate::app::bench::median;
use crate::app::bench::suite::BestKnown;
use crate::error::{Error, Result};
use crate::output::plot::{Panel, Series};
use std::fmt::Write as _;

/// `bench.csv`.
pub fn csv(rows: &[SolverRow]) -> Result<Vec<u8>> {
    serialized_csv(rows, "bench.csv")
}

/// One CSV row per record, headed by the field names; `routine` names the file in errors.
fn serialized_csv<T: serde::Serialize>(records: &[T], routine: &'static str) -> Result<Vec<u8>> {
    let fail = |reason: String| Error::Numerical { routine, reason };
    let mut w = csv::Writer::from_writer(Vec::new());
    for r in records {
        w.serialize(r).map_err(|e| fail(e.to_string()))?;
    }
    w.into_inner().map_err(|e| fail(e.to_string()))
}

/// A number for the Markdown table: `–` for NaN.
fn cell(v: f64, digits: usize) -> String {
    if v.is_nan() {
        "–".into()
    } else {
        format!("{v:.digits$e}")
    }
}

/// `bench.md`: one table row per solver and problem, and per solver the share of problems
/// solved and the median time ratio to the fastest solver that solved each problem.
pub fn markdown(rows: &[SolverRow]) -> String {
    let mut s = String::new();
    s.push_str("| problem | n | solver | status | gap | gap to best known | KKT error | max violation | iterations | evaluations | gradients | time (ms) |\n");
    s.push_str("|---|---:|---|---|---:|---:|---:|---:|---:|---:|---:|---:|\n");
    for r in rows {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {}{} | {} | {} | {} | {} | {} | {} | {} | {} |",
            r.problem,
            r.n_elements,
            r.solver,
            r.status,
            if r.solved { "" } else { " ✗" },
            cell(r.gap, 1),
            cell(r.gap_best_known, 1),
            cell(r.kkt_error, 1),
            cell(r.max_violation, 1),
            r.iterations,
            r.evaluations,
            r.gradient_evaluations,
            if r.wall_time_s.is_nan() {
                "–".into()
            } else {
                format!("{:.3}", r.wall_time_s * 1e3)
            }
        );
    }
    s.push_str(
        "\n✗: not solved (infeasible, or more than 1e-6 above the best objective of the run). \
         gap: to the best any solver reached from the same start in the run; gap to best \
         known: to the best objective known for the problem.\n\n",
    );
    s.push_str(
        "| solver | solved | median time / fastest | below a peer by > 1e-4 | at the best known (1e-6) | worst gap to best known |\n\
         |---|---:|---:|---:|---:|---:|\n",
    );
    let ratios = time_ratios(rows);
    for solver in solvers_in(rows) {
        let total = problems_in(rows).len();
        let mut own: Vec<f64> = ratios
            .iter()
            .filter(|(s, _, _)| *s == solver)
            .filter_map(|(_, _, r)| r.filter(|r| r.is_finite()))
            .collect();
        let solved = own.len();
        let run: Vec<&SolverRow> = rows.iter().filter(|r| r.solver == solver).collect();
        let below_peer = run
            .iter()
            .filter(|r| r.gap_same_start.is_nan() || r.gap_same_start > QUALITY_GAP)
            .count();
        let at_best = run
            .iter()
            .filter(|r| r.is_feasible() && r.gap_best_known <= SOLVED_GAP)
            .count();
        let worst = run
            .iter()
            .map(|r| r.gap_best_known)
            .filter(|g| g.is_finite())
            .fold(f64::NAN, f64::max);
        let _ = writeln!(
            s,
            "| {solver} | {solved}/{total} | {} | {below_peer}/{} | {at_best}/{} | {} |",
            if own.is_empty() {
                "–".into()
            } else {
                format!("{:.2}", median(&mut own))
            },
            run.len(),
            run.len(),
            cell(worst, 1)
        );
    }
    s
}

fn solvers_in(rows: &[SolverRow]) -> Vec<String> {
    let mut v: Vec<String> = Vec::new();
    for r in rows {
        if !v.contains(&r.solver) {
            v.push(r.solver.clone());
        }
    }
    v
}

/// (problem, n) pairs in order of appearance.
fn problems_in(rows: &[SolverRow]) -> Vec<(String, usize)> {
    let mut v: Vec<(String, usize)> = Vec::new();
    for r in rows {
        let key = (r.problem.clone(), r.n_elements);
        if !v.contains(&key) {
            v.push(key);
        }
    }
    v
}

/// (solver, problem index, t / fastest solved time) with None where not solved.
fn time_ratios(rows: &[SolverRow]) -> Vec<(String, usize, Option<f64>)> {
    let problems = problems_in(rows);
    let mut out = Vec::new();
    for (k, (p, n)) in problems.iter().enumerate() {
        let these: Vec<&SolverRow> = rows
            .iter()
            .filter(|r| &r.problem == p && r.n_elements == *n)
            .collect();
        let fastest = these
            .iter()
            .filter(|r| r.solved)
            .map(|r| r.wall_time_s)
            .fold(f64::INFINITY, f64::min);
        for r in these {
            out.push((
                r.solver.clone(),
                k,
                r.solved.then(|| r.wall_time_s / fastest),
            ));
        }
    }
    out
}

/// The performance profile ρ_s(τ) = share of problems solver s solved within τ × the
/// fastest solved time, as steps over log₂ τ, one curve per solver.
pub fn performance_profile(rows: &[SolverRow]) -> Vec<Series> {
    let total = problems_in(rows).len().max(1) as f64;
    let ratios = time_ratios(rows);
    let tau_max = ratios
        .iter()
        .filter_map(|(_, _, r)| *r)
        .fold(2.0f64, f64::max)
        * 1.5;
    solvers_in(rows)
        .into_iter()
        .map(|solver| {
            let mut own: Vec<f64> = ratios
                .iter()
                .filter(|(s, _, _)| *s == solver)
                .filter_map(|(_, _, r)| *r)
                .collect();
            own.sort_by(f64::total_cmp);
            let mut points = vec![(0.0, 0.0)];
            for (i, r) in own.iter().enumerate() {
                let x = r.log2();
                points.push((x, i as f64 / total));
                points.push((x, (i + 1) as f64 / total));
            }
            points.push((tau_max.log2(), own.len() as f64 / total));
            Series {
                label: solver,
                points,
            }
        })
        .collect()
}

/// `bench.svg`.
pub fn profile_svg(rows: &[SolverRow]) -> Result<Vec<u8>> {
    crate::output::plot::panels_svg(
        "Performance profile (wall time)",
        &[Panel {
            x_desc: "log₂ τ (time within τ × the fastest that solved the problem)".into(),
            y_desc: "share of problems solved".into(),
            series: performance_profile(rows),
        }],
    )
}

/// A relative gap to a peer from the same start above which a row counts as a worse
/// optimum (the quality goal's tolerance; a row not run counts too).
pub const QUALITY_GAP: f64 = 1e-4;

/// The files of a solver comparison's result set, in the order written (`best_known.csv`
/// for a suite only).
pub const FILES: [&str; 4] = ["bench.csv", "bench.md", "bench.svg", "best_known.csv"];

/// The comparison's result set: `bench.csv`, `bench.md`, `bench.svg`, and for a suite
/// run its best-known table after the run, `best_known.csv` (the suite's file's format).
pub fn files(
    rows: &[SolverRow],
    best_known: Option<&[BestKnown]>,
) -> Result<Vec<(&'static str, Vec<u8>)>> {
    let mut files = vec![
        (FILES[0], csv(rows)?),
        (FILES[1], markdown(rows).into_bytes()),
        (FILES[2], profile_svg(rows)?),
    ];
    if let Some(best) = best_known {
        files.push((FILES[3], best_known_csv(best)?));
    }
    Ok(files)
}

/// A suite's best-known table as CSV, in the committed file's form.
pub fn best_known_csv(best: &[BestKnown]) -> Result<Vec<u8>> {
    if best.is_empty() {
        // The header alone (serialising writes it with the first record).
        return Ok(b"problem,objective,found_by\n".to_vec());
    }
    serialized_csv(best, "best_known.csv")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_committed_best_known_table_is_written_back_byte_for_byte() {
        let committed = crate::app::bench::suite::best_known("thesis").unwrap();
        let written = best_known_csv(&committed).unwrap();
        assert_eq!(
            String::from_utf8(written).unwrap(),
            crate::shipped::THESIS_SUITE_BEST_KNOWN
        );
    }
}
