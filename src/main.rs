//! The `linkopt` command line.

use anyhow::{bail, Context, Result};
use clap::{Parser, Subcommand};
use linkopt::spec::Problem;
use std::path::{Path, PathBuf};

#[derive(Parser)]
#[command(
    name = "linkopt",
    version,
    about = "Shape optimisation of flexible robot links"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Mass, beam and system frequencies and tip deflection of a problem's link.
    Analyse {
        /// Problem file (TOML).
        file: PathBuf,
        /// Also write the results as JSON to this path.
        #[arg(long)]
        json: Option<PathBuf>,
        /// Use this many equal elements for every link (convergence studies).
        #[arg(long)]
        elements: Option<usize>,
    },
    /// Optimise the link as the file's [optimise] section says and write the results.
    Optimise {
        /// Problem file (TOML) with an [optimise] section.
        file: PathBuf,
        /// Output directory for profile.csv, history.csv, summary.json, profile.svg and
        /// profile.dxf.
        #[arg(long)]
        out: PathBuf,
        /// Use this many equal elements (bounds, mass budget and start keep their meaning).
        #[arg(long)]
        elements: Option<usize>,
        /// No per-iteration progress on stderr.
        #[arg(long)]
        quiet: bool,
    },
    /// Frequencies and tip deflection of a link over a range of payload ratios.
    Sweep {
        /// Problem file (TOML): link, supports and the reference mass M of µ.
        file: PathBuf,
        /// Use the design of this profile.csv (from `optimise`) instead of the file's.
        #[arg(long)]
        design: Option<PathBuf>,
        /// start:end:step of µ = payload mass / M.
        #[arg(long, default_value = "0:0.5:0.05")]
        payload_ratios: String,
        /// Write the curves as CSV to this path.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Time the optimiser on the thesis problems and over element counts.
    Bench {
        /// Problem files to time (default: every problems/thesis-*.toml with [optimise]).
        files: Vec<PathBuf>,
        /// Runs per problem; the median is reported.
        #[arg(long, default_value_t = 5)]
        repeat: usize,
        /// Also run the scaling study (max f1 and min tip deflection at these element
        /// counts).
        #[arg(long, value_delimiter = ',')]
        scaling: Vec<usize>,
        #[arg(long)]
        json: Option<PathBuf>,
    },
    /// Compare every analytic sensitivity with central differences at a perturbed design.
    CheckGradients {
        /// Problem file (TOML).
        file: PathBuf,
        /// Use this many equal elements.
        #[arg(long)]
        elements: Option<usize>,
        /// Relative perturbation of the design around the file's (uniformly random).
        #[arg(long, default_value_t = 0.3)]
        spread: f64,
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Relative finite-difference step.
        #[arg(long, default_value_t = 1e-6)]
        step: f64,
    },
}

fn main() {
    match run() {
        Ok(code) => std::process::exit(code),
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::exit(1);
        }
    }
}

fn load(file: &Path, elements: Option<usize>) -> Result<Problem> {
    let mut problem = Problem::from_path(file)?;
    if let Some(n) = elements {
        problem.remesh(n)?;
    }
    Ok(problem)
}

fn run() -> Result<i32> {
    let cli = Cli::parse();
    match cli.command {
        Command::Analyse {
            file,
            json,
            elements,
        } => {
            let problem = load(&file, elements)?;
            let reports = linkopt::report::analyse(&problem)
                .with_context(|| format!("analysing {}", file.display()))?;
            print!("{}", linkopt::report::format_table(&problem, &reports));
            if let Some(path) = json {
                linkopt::io::write_atomic(&path, linkopt::io::to_json(&reports).as_bytes())?;
                println!("wrote {}", path.display());
            }
            Ok(0)
        }
        Command::Optimise {
            file,
            out,
            elements,
            quiet,
        } => {
            let problem = load(&file, elements)?;
            let mut progress = |it: &linkopt::optim::Iteration| {
                if !quiet {
                    eprintln!(
                        "  iter {:>3}  objective {:>+.10e}  violation {:.1e}  kkt {:.1e}  step {:.3}",
                        it.iteration, it.objective, it.max_violation, it.kkt_error, it.step_length
                    );
                }
            };
            let design = linkopt::optimise::optimise(&problem, None, &mut progress)
                .with_context(|| format!("optimising {}", file.display()))?;
            let summary = design.summary(&problem);
            let converged = summary.status == "converged";
            if !converged && linkopt::export::existing_status(&out).as_deref() == Some("converged")
            {
                bail!(
                    "the run ended with status `{}`; {} holds a converged result, which is kept",
                    summary.status,
                    out.display()
                );
            }
            linkopt::export::write_results(&out, &design, &problem)?;
            println!(
                "{}: {} after {} iterations ({} evaluations, {:.3} s)",
                file.display(),
                summary.status,
                summary.iterations,
                summary.evaluations,
                summary.wall_time_s
            );
            println!(
                "  {} = {:.6e} ({:.4}× the uniform link's {:.6e}); mass {:.6} kg (budget {:.6} kg)",
                summary.objective_name,
                summary.objective,
                summary.objective_ratio,
                summary.uniform_objective,
                summary.mass_kg,
                summary.mass_budget_kg
            );
            println!("  wrote {}", out.display());
            Ok(if converged { 0 } else { 2 })
        }
        Command::Sweep {
            file,
            design,
            payload_ratios,
            out,
        } => {
            let problem = load(&file, None)?;
            let link = match design {
                Some(path) => {
                    let d = linkopt::sweep::read_profile(&path)?;
                    let n = d.len();
                    let mut p = problem.clone();
                    if n != p.link.n_elements() {
                        p.remesh(n)?;
                    }
                    p.link
                        .with_design(d)
                        .map_err(|e| e.in_file(&path.display().to_string()))?
                }
                None => problem.link.clone(),
            };
            let parts: Vec<f64> = payload_ratios
                .split(':')
                .map(|v| v.trim().parse::<f64>())
                .collect::<std::result::Result<_, _>>()
                .with_context(|| {
                    format!("--payload-ratios {payload_ratios}: expected start:end:step")
                })?;
            if parts.len() != 3 {
                bail!("--payload-ratios {payload_ratios}: expected start:end:step");
            }
            let ratios = linkopt::sweep::ratio_range(parts[0], parts[1], parts[2])?;
            let reports = linkopt::sweep::sweep(&problem, &link, &ratios)?;
            let csv = linkopt::sweep::sweep_csv(&reports)?;
            match out {
                Some(path) => {
                    linkopt::io::write_atomic(&path, &csv)?;
                    println!("{} payload cases → {}", reports.len(), path.display());
                }
                None => print!("{}", String::from_utf8_lossy(&csv)),
            }
            Ok(0)
        }
        Command::Bench {
            files,
            repeat,
            scaling,
            json,
        } => {
            let files = if files.is_empty() {
                let mut f: Vec<PathBuf> = std::fs::read_dir("problems")
                    .context("listing problems/")?
                    .filter_map(|e| e.ok().map(|e| e.path()))
                    .filter(|p| {
                        p.extension().is_some_and(|x| x == "toml")
                            && std::fs::read_to_string(p).is_ok_and(|t| t.contains("[optimise]"))
                    })
                    .collect();
                f.sort();
                f
            } else {
                files
            };
            let mut rows = Vec::new();
            println!(
                "{:<42} {:>5} {:>9} {:>12} {:>5} {:>6} {:>12} {:>8}",
                "problem", "n", "status", "median (ms)", "iter", "evals", "1 eval (ms)", "ratio"
            );
            let print = |r: &linkopt::bench::BenchRow| {
                println!(
                    "{:<42} {:>5} {:>9} {:>12.3} {:>5} {:>6} {:>12.4} {:>8.1}",
                    r.problem,
                    r.n_elements,
                    if r.status == "converged" {
                        "ok"
                    } else {
                        r.status.as_str()
                    },
                    r.median_time_s * 1e3,
                    r.iterations,
                    r.evaluations,
                    r.baseline_evaluation_s * 1e3,
                    r.time_in_evaluations
                );
            };
            for f in &files {
                let r = linkopt::bench::bench_problem(f, None, repeat)?;
                print(&r);
                rows.push(r);
            }
            for &n in &scaling {
                for f in [
                    "problems/thesis-prob2-max-beam-f1.toml",
                    "problems/thesis-prob1-min-tip-deflection.toml",
                ] {
                    let reps = if n <= 100 { repeat } else { 1 };
                    let r = linkopt::bench::bench_problem(Path::new(f), Some(n), reps)?;
                    print(&r);
                    rows.push(r);
                }
            }
            if let Some(path) = json {
                linkopt::io::write_atomic(&path, linkopt::io::to_json(&rows).as_bytes())?;
            }
            Ok(0)
        }
        Command::CheckGradients {
            file,
            elements,
            spread,
            seed,
            step,
        } => {
            let problem = load(&file, elements)?;
            let design = linkopt::gradcheck::perturbed_design(&problem.link, spread, seed);
            let checks = linkopt::gradcheck::check_problem(&problem, &design, step)?;
            println!("{:<28} {:>14}", "quantity", "relative error");
            let mut worst: f64 = 0.0;
            for c in &checks {
                println!(
                    "{:<28} {:>14.2e}{}",
                    c.quantity,
                    c.relative_error,
                    c.note
                        .as_ref()
                        .map(|n| format!("  ({n})"))
                        .unwrap_or_default()
                );
                if c.note.is_none() {
                    worst = worst.max(c.relative_error);
                }
            }
            println!("worst: {worst:.2e}");
            Ok(if worst <= 1e-6 { 0 } else { 2 })
        }
    }
}
