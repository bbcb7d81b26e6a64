//! The `linkopt` command line.
//!
//! Exit codes (stable; README "Exit codes"):
//! 0 success · 1 error (bad input, I/O, numerical failure) · 2 usage error (the command line
//! itself) · 3 optimisation did not converge (its results were written) · 4 did not
//! converge and the directory's converged result was kept · 5 gradient check failed.

use anyhow::{bail, Context, Result};
use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use linkopt::io::{output_target, write_output, OutputTarget};
use linkopt::spec::Problem;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Duration;

// mimalloc's thread-local free lists: the optimisers allocate many short-lived vectors
// per iteration, and the system allocator's share of a 20-element run was about a fifth.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

/// Write one line to standard output. A closed pipe (`linkopt … | head`) silences the rest
/// of the output, as Unix tools do, and leaves the exit code to the run; any other failure
/// (a full device) is remembered and turns the exit code into an error at the end. The
/// printing never panics, and every command writes its result set before it reports it.
macro_rules! say {
    ($($arg:tt)*) => { stdout::line(format_args!($($arg)*)) };
}

mod stdout {
    use std::io::Write;
    use std::sync::atomic::{AtomicBool, Ordering};
    use std::sync::Mutex;

    /// The first write error on standard output other than a closed pipe.
    static FAILURE: Mutex<Option<std::io::Error>> = Mutex::new(None);
    static CLOSED: AtomicBool = AtomicBool::new(false);

    pub fn line(args: std::fmt::Arguments) {
        if CLOSED.load(Ordering::Relaxed) {
            return;
        }
        let mut out = std::io::stdout().lock();
        let written = out
            .write_fmt(args)
            .and_then(|_| out.write_all(b"\n"))
            .and_then(|_| out.flush());
        if let Err(e) = written {
            CLOSED.store(true, Ordering::Relaxed);
            if e.kind() != std::io::ErrorKind::BrokenPipe {
                let mut failure = FAILURE.lock().unwrap_or_else(|p| p.into_inner());
                failure.get_or_insert(e);
            }
        }
    }

    /// The write error that standard output met, if any (a closed pipe is none).
    pub fn failure() -> Option<std::io::Error> {
        FAILURE.lock().unwrap_or_else(|p| p.into_inner()).take()
    }

    /// Whether an error is a write to standard output whose reader has gone.
    pub fn is_closed_pipe(e: &anyhow::Error) -> bool {
        e.chain().any(|c| {
            c.downcast_ref::<std::io::Error>()
                .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
                || matches!(
                    c.downcast_ref::<linkopt::Error>(),
                    Some(linkopt::Error::Io { cause, .. })
                        if cause.kind() == std::io::ErrorKind::BrokenPipe
                )
        })
    }
}

/// The exit codes of the command line.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Exit {
    Success = 0,
    Error = 1,
    /// clap's own code for a command line it cannot parse.
    #[allow(dead_code)]
    Usage = 2,
    NotConverged = 3,
    NotConvergedKept = 4,
    GradientCheckFailed = 5,
}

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
        /// Also write the results as JSON to this path (`-`: standard output, the table
        /// then goes to standard error).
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
        /// profile.dxf, replaced as one unit.
        #[arg(long)]
        out: PathBuf,
        /// Use this many equal elements (bounds, mass budget and start keep their meaning).
        #[arg(long)]
        elements: Option<usize>,
        /// No progress display.
        #[arg(long)]
        quiet: bool,
        /// Run from this many start designs in parallel and keep the best (start 1: the
        /// file's start design; the others seeded random multiples of the reference).
        #[arg(long, default_value_t = 1)]
        starts: usize,
        /// Seed of the random starts.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Run the K-th of N shares of the starts (`linkopt merge` combines the pieces).
        #[arg(long)]
        shard: Option<String>,
    },
    /// Frequencies and tip deflection of a link over a range of payload ratios.
    Sweep {
        /// Problem file (TOML): link, supports and the reference mass M of µ.
        file: PathBuf,
        /// Sweep the design of this profile.csv (from `optimise`) instead of the file's;
        /// repeatable, one curve set each; a profile must have the link's elements.
        #[arg(long)]
        design: Vec<PathBuf>,
        /// start:end:step of µ = payload mass / M.
        #[arg(long, default_value = "0:0.5:0.05")]
        payload_ratios: String,
        /// Write the curves as CSV to this path (`-` or none: standard output) and, for a
        /// file, the plot (frequency against µ, the uniform link and every design) beside
        /// it with the extension .svg.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Sweep the K-th of N shares of the payload ratios (`linkopt merge` combines the
        /// pieces).
        #[arg(long)]
        shard: Option<String>,
    },
    /// The natural frequencies of a planar arm (an arm file: [arm] with [[arm.links]] and
    /// [[arm.joints]]) or a spatial one ([spatial_arm]) in its configuration or over its
    /// sweep, and with an optimise section its links optimised for the worst configuration
    /// (the highest worst f1 at a mass budget, or the least mass above an f1 floor):
    /// frequencies.csv, frequencies.svg, summary.json (design.csv,
    /// optimised_frequencies.csv; convergence.csv, convergence.svg for a spatial arm's
    /// [spatial_arm.convergence]).
    Arm {
        /// Arm file (TOML).
        file: PathBuf,
        /// Output directory.
        #[arg(long)]
        out: PathBuf,
    },
    /// Simulate the link on its hub under the file's [simulation] (hub torque and/or
    /// feedback), every payload case: response.csv, summary.json, response.svg.
    Simulate {
        /// Problem file (TOML) with [hub] and [simulation].
        file: PathBuf,
        /// Simulate this profile.csv (from `optimise`) instead of the file's link; the
        /// file's link is simulated too and overlaid in the plot.
        #[arg(long)]
        design: Option<PathBuf>,
        /// Output directory.
        #[arg(long)]
        out: PathBuf,
        /// No progress display.
        #[arg(long)]
        quiet: bool,
    },
    /// Trace the Pareto front of the file's [pareto] section by the ε-constraint method.
    Pareto {
        /// Problem file (TOML) with [optimise] (mass budget, bounds, case) and [pareto].
        file: PathBuf,
        /// Output directory for pareto.csv, pareto.svg and pareto.json.
        #[arg(long)]
        out: PathBuf,
        /// Trace the K-th of N shares of the points (`linkopt merge` combines the pieces).
        #[arg(long)]
        shard: Option<String>,
        /// No progress display.
        #[arg(long)]
        quiet: bool,
    },
    /// Combine the outputs of `--shard K/N` runs into the whole run's output.
    Merge {
        /// The pieces: sweep CSV files, or Pareto or multi-start result directories.
        pieces: Vec<PathBuf>,
        /// The merged CSV file (sweeps) or result directory (Pareto, multi-start).
        #[arg(long)]
        out: PathBuf,
    },
    /// Time the optimiser on the thesis problems and over element counts.
    Bench {
        /// Problem files to time (default: the shipped thesis problems with [optimise]).
        files: Vec<PathBuf>,
        /// Runs per problem (at least 1); the median is reported.
        #[arg(long, default_value_t = 5)]
        repeat: usize,
        /// Also run the scaling study (max f1 and min tip deflection at these element
        /// counts).
        #[arg(long, value_delimiter = ',')]
        scaling: Vec<usize>,
        /// Write the rows as JSON to this path (`-`: standard output).
        #[arg(long)]
        json: Option<PathBuf>,
        /// Compare these optimisers (sqp, sqp-bfgs, slsqp, cobyla, auglag, oc: the default six; sqp-warm and sqp-exact by name; nlopt-slsqp, nlopt-mma, nlopt-ccsaq with the nlopt feature, ipopt with the ipopt feature) and write bench.csv,
        /// bench.md and bench.svg into --out; the files may also be arm files with an
        /// [arm.optimise] or [spatial_arm.optimise] section.
        #[arg(long, value_delimiter = ',')]
        solvers: Vec<String>,
        /// Directory of the solver comparison (default solvers: the six without a feature).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Compare every analytic sensitivity with central differences at a perturbed design.
    CheckGradients {
        /// Problem file (TOML).
        file: PathBuf,
        /// Use this many equal elements.
        #[arg(long)]
        elements: Option<usize>,
        /// Relative perturbation of the design around the file's (uniformly random), in
        /// [0, 1).
        #[arg(long, default_value_t = 0.3)]
        spread: f64,
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Relative finite-difference step, in (0, 0.1].
        #[arg(long, default_value_t = 1e-6)]
        step: f64,
    },
}

fn main() {
    let code = match run() {
        Ok(code) => code,
        // The reader of standard output has gone: nothing more to say to anyone.
        Err(e) if stdout::is_closed_pipe(&e) => Exit::Success,
        Err(e) => {
            eprintln!("error: {e:#}");
            Exit::Error
        }
    };
    let code = match stdout::failure() {
        Some(e) if code != Exit::Error => {
            eprintln!("error: <standard output>: {e}");
            Exit::Error
        }
        _ => code,
    };
    std::process::exit(code as i32);
}

/// A library error as the user reads it: with "while doing X with FILE" only where the
/// message does not already name its file or argument.
fn explain(e: linkopt::Error, doing: &str, file: &Path) -> anyhow::Error {
    if e.names_its_source() {
        anyhow::Error::new(e)
    } else {
        anyhow::Error::new(e).context(format!("{doing} {}", file.display()))
    }
}

fn load(file: &Path, elements: Option<usize>) -> Result<Problem> {
    let mut problem = Problem::from_path(file).map_err(|e| explain(e, "reading", file))?;
    if let Some(n) = elements {
        problem
            .remesh(n)
            .map_err(|e| explain(e, "re-meshing", file))?;
    }
    for w in &problem.warnings {
        eprintln!("warning: {}: {w}", file.display());
    }
    Ok(problem)
}

/// A progress display on standard error, shown only when it is a terminal.
fn progress(enabled: bool, template: &str) -> ProgressBar {
    if !(enabled && std::io::stderr().is_terminal()) {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new_spinner();
    bar.set_style(ProgressStyle::with_template(template).expect("a valid template"));
    bar.enable_steady_tick(Duration::from_millis(120));
    bar
}

/// The `--shard K/N` argument, the whole study without one.
fn shard_of(arg: Option<String>) -> Result<linkopt::shard::Shard> {
    Ok(match arg {
        Some(s) => linkopt::shard::Shard::parse(&s)?,
        None => linkopt::shard::Shard::WHOLE,
    })
}

fn target(path: &Path, option: &str, inputs: &[&Path]) -> Result<OutputTarget> {
    Ok(output_target(path, option, inputs)?)
}

fn run() -> Result<Exit> {
    let cli = Cli::parse();
    match cli.command {
        Command::Analyse {
            file,
            json,
            elements,
        } => {
            let json = json.map(|p| target(&p, "--json", &[&file])).transpose()?;
            let problem = load(&file, elements)?;
            let bar = progress(
                // Long runs: a large mesh, or many payload cases (1e5 took 80 s).
                problem.link.n_elements() >= 2000 || problem.payloads.len() >= 100,
                "{spinner} analysing {msg} ({elapsed})",
            );
            let cases = problem.payloads.len();
            bar.set_message(format!(
                "{} elements: payload case 1 of {cases}",
                problem.link.n_elements()
            ));
            let reports = linkopt::report::analyse_with_progress(&problem, &mut |k| {
                bar.set_message(format!(
                    "{} elements: payload case {} of {cases}",
                    problem.link.n_elements(),
                    (k + 1).min(cases)
                ))
            })
            .map_err(|e| explain(e, "analysing", &file))?;
            bar.finish_and_clear();
            let table = linkopt::report::format_table(&problem, &reports);
            match &json {
                Some(OutputTarget::Stdout) => eprint!("{table}"),
                _ => say!("{}", table.trim_end_matches('\n')),
            }
            if let Some(t) = json {
                write_output(&t, linkopt::io::to_json(&reports).as_bytes())?;
                if let OutputTarget::File(p) | OutputTarget::Stream(p) = &t {
                    say!("wrote {}", p.display());
                }
            }
            Ok(Exit::Success)
        }
        Command::Optimise {
            file,
            out,
            elements,
            quiet,
            starts,
            seed,
            shard,
        } => optimise(&file, &out, elements, quiet, starts, seed, shard),
        Command::Sweep {
            file,
            design,
            payload_ratios,
            out,
            shard,
        } => {
            let shard = shard_of(shard)?;
            let mut inputs: Vec<&Path> = vec![&file];
            inputs.extend(design.iter().map(PathBuf::as_path));
            let out = match out {
                Some(p) => target(&p, "--out", &inputs)?,
                None => OutputTarget::Stdout,
            };
            let plot =
                match &out {
                    OutputTarget::File(p) if p.extension().is_none_or(|e| e != "svg") => Some(
                        target(&p.with_extension("svg"), "--out (its plot)", &inputs)?,
                    ),
                    _ => None,
                };
            let parts: Vec<f64> = payload_ratios
                .split(':')
                .map(|v| v.trim().parse::<f64>())
                .collect::<std::result::Result<_, _>>()
                .with_context(|| {
                    format!("argument --payload-ratios {payload_ratios}: expected start:end:step")
                })?;
            if parts.len() != 3 {
                bail!("argument --payload-ratios {payload_ratios}: expected start:end:step");
            }
            let ratios = linkopt::sweep::ratio_range(parts[0], parts[1], parts[2])?;
            let all_ratios = ratios.len();
            shard.check_items(all_ratios, "payload ratios")?;
            let ratios = ratios[shard.range(ratios.len())].to_vec();
            // A shard's piece carries its seal in a file beside it, for `merge`.
            let seal = match (&out, shard.is_whole()) {
                (_, true) => None,
                (OutputTarget::File(p), false) => Some(target(
                    &linkopt::sweep::seal_path(p),
                    "--out (its shard seal)",
                    &inputs,
                )?),
                (_, false) => bail!(
                    "argument --shard: a sweep shard's piece is merged from its file: give \
                     --out FILE.csv (its seal goes beside it as FILE.shard.json)"
                ),
            };
            let problem = load(&file, None)?;
            // The rows: the file's link, or each design; the plot adds the uniform link.
            let mut links = Vec::new();
            for path in &design {
                links.push((
                    path.display().to_string(),
                    linkopt::sweep::link_with_profile(&problem.link, path)?,
                ));
            }
            let with_designs = !links.is_empty();
            let uniform_added = plot.is_some() || !with_designs;
            if uniform_added {
                links.insert(0, ("uniform".to_string(), problem.link.clone()));
            }
            let bar = progress(
                true,
                "{spinner} sweep: {pos}/{len} payload cases ({elapsed})",
            );
            bar.set_length((ratios.len() * links.len()) as u64);
            let mut curves = Vec::with_capacity(links.len());
            for (label, link) in links {
                let reports =
                    linkopt::sweep::sweep_with_progress(&problem, &link, &ratios, &|| bar.inc(1))
                        .map_err(|e| explain(e, "sweeping", &file))?;
                curves.push((label, reports));
            }
            bar.finish_and_clear();
            // The table holds what was asked for: the designs, or the file's link.
            let skip = usize::from(with_designs && uniform_added);
            let rows = &curves[skip..];
            let csv = linkopt::sweep::sweep_designs_csv(rows)?;
            let cases: usize = rows.iter().map(|(_, r)| r.len()).sum();
            let mut plot_bytes = None;
            if plot.is_some() {
                let title = problem.display_title();
                // Legends name a design by its result directory (or file stem).
                let short = |label: &str| -> String {
                    let p = Path::new(label);
                    match (p.file_name(), p.parent().and_then(Path::file_name)) {
                        (Some(f), Some(dir)) if f == "profile.csv" => {
                            dir.to_string_lossy().into_owned()
                        }
                        _ => p
                            .file_stem()
                            .map_or(label.to_string(), |s| s.to_string_lossy().into_owned()),
                    }
                };
                let named: Vec<(String, Vec<linkopt::report::CaseReport>)> = curves
                    .iter()
                    .enumerate()
                    .map(|(i, (l, r))| {
                        (
                            if uniform_added && i == 0 {
                                l.clone()
                            } else {
                                short(l)
                            },
                            r.clone(),
                        )
                    })
                    .collect();
                plot_bytes = Some(linkopt::plot::sweep_svg(&title, &named)?);
            }
            let seal_bytes = match &seal {
                Some(_) => {
                    let study = linkopt::sweep::study_identity(&problem, &design, shard.count)?;
                    let record = linkopt::sweep::SweepSeal {
                        study,
                        shard,
                        payload_ratios: all_ratios,
                        rows: cases,
                        csv_sha256: linkopt::shard::sha256_hex(&csv),
                    };
                    Some(linkopt::io::to_json(&record).into_bytes())
                }
                None => None,
            };
            // The table, its plot and a shard's seal replace the old ones as one unit.
            let outputs = [
                Some((&out, &csv)),
                plot.as_ref().zip(plot_bytes.as_ref()),
                seal.as_ref().zip(seal_bytes.as_ref()),
            ];
            let mut group: Vec<(&Path, &[u8])> = Vec::new();
            for (t, bytes) in outputs.into_iter().flatten() {
                match t {
                    OutputTarget::File(p) => group.push((p.as_path(), bytes.as_slice())),
                    other => write_output(other, bytes)?,
                }
            }
            linkopt::io::write_atomic_group(&group)?;
            if let OutputTarget::File(p) | OutputTarget::Stream(p) = &out {
                say!("{cases} payload cases → {}", p.display());
            }
            if let Some(OutputTarget::File(p)) = &plot {
                say!("plot → {}", p.display());
            }
            Ok(Exit::Success)
        }
        Command::Bench {
            files,
            repeat,
            scaling,
            json,
            solvers,
            out,
        } => match out {
            Some(out) => bench_solvers(files, repeat, scaling, &solvers, &out),
            None if !solvers.is_empty() => {
                bail!("argument --solvers: needs --out DIR, where the comparison is written")
            }
            None => bench(files, repeat, scaling, json),
        },
        Command::Pareto {
            file,
            out,
            shard,
            quiet,
        } => pareto(&file, &out, shard, quiet),
        Command::Simulate {
            file,
            design,
            out,
            quiet,
        } => simulate(&file, design.as_deref(), &out, quiet),
        Command::Arm { file, out } => arm(&file, &out),
        Command::Merge { pieces, out } => merge(&pieces, &out),
        Command::CheckGradients {
            file,
            elements,
            spread,
            seed,
            step,
        } => {
            let text = linkopt::io::read_input(&file)?;
            let checks = if linkopt::spec::is_arm_file(&text)
                || linkopt::spec::is_spatial_arm_file(&text)
            {
                if elements.is_some() {
                    bail!("argument --elements: re-meshes a single link; an arm file gives each link's elements");
                }
                arm_gradient_checks(&file, &text, spread, seed, step)?
            } else {
                let problem = load(&file, elements)?;
                linkopt::gradcheck::validate_options(&problem.link, step, spread)?;
                let design = linkopt::gradcheck::perturbed_design(&problem.link, spread, seed);
                linkopt::gradcheck::check_problem(&problem, &design, step)
                    .map_err(|e| explain(e, "checking the gradients of", &file))?
            };
            let width = checks
                .iter()
                .map(|c| c.quantity.chars().count())
                .max()
                .unwrap_or(0)
                .max(28);
            say!("{:<width$} {:>14}", "quantity", "relative error");
            for c in &checks {
                let reference = c
                    .reference_step
                    .map(|h| {
                        format!("  (differences at step {h:.0e}, extrapolated: the value's rounding at this design needs it)")
                    })
                    .unwrap_or_default();
                let tolerance = if c.tolerance != linkopt::gradcheck::TOLERANCE {
                    format!(
                        "  (passes up to {:.0e}: a simulation's rounding)",
                        c.tolerance
                    )
                } else {
                    String::new()
                };
                say!(
                    "{:<width$} {:>14.2e}{}{tolerance}{reference}",
                    c.quantity,
                    c.relative_error,
                    c.note
                        .as_ref()
                        .map(|n| format!("  ({n})"))
                        .unwrap_or_default()
                );
            }
            let (worst, passed) = linkopt::gradcheck::verdict(&checks);
            say!("worst: {worst:.2e}");
            Ok(if passed {
                Exit::Success
            } else {
                Exit::GradientCheckFailed
            })
        }
    }
}

/// `check-gradients` on an arm file: the gradients of its `[arm.optimise]` (or
/// `[spatial_arm.optimise]`) program at a perturbed design.
fn arm_gradient_checks(
    file: &Path,
    text: &str,
    spread: f64,
    seed: u64,
    step: f64,
) -> Result<Vec<linkopt::gradcheck::QuantityCheck>> {
    use linkopt::gradcheck::check_arm_program;
    let name = file.display().to_string();
    let missing = |section: &str| {
        anyhow::anyhow!(
            "{name}: field `{section}.optimise`: missing: check-gradients checks the gradients \
             of the arm's design program"
        )
    };
    let checks = if linkopt::spec::is_spatial_arm_file(text) {
        let problem = linkopt::spec::SpatialArmProblem::from_toml(text, &name)?;
        let o = problem
            .optimise
            .as_ref()
            .ok_or_else(|| missing("spatial_arm"))?;
        check_arm_program(&problem.arm, o, &problem.file, spread, seed, step)
    } else {
        let problem = linkopt::spec::ArmProblem::from_toml(text, &name)?;
        let o = problem.optimise.as_ref().ok_or_else(|| missing("arm"))?;
        check_arm_program(&problem.arm, o, &problem.file, spread, seed, step)
    };
    checks.map_err(|e| explain(e, "checking the gradients of", file))
}

fn optimise(
    file: &Path,
    out: &Path,
    elements: Option<usize>,
    quiet: bool,
    starts: usize,
    seed: u64,
    shard: Option<String>,
) -> Result<Exit> {
    if starts == 0 {
        bail!("argument --starts: must be at least 1, got 0");
    }
    if shard.is_some() && starts == 1 {
        bail!("argument --shard: shares the starts of a multi-start run; give --starts N");
    }
    let shard = shard_of(shard)?;
    linkopt::result_set::check_target(out, file)?;
    let problem = load(file, elements)?;
    let bar = progress(
        !quiet,
        "{spinner} optimising: iteration {pos}  {msg} ({elapsed})",
    );
    let mut observe = |it: &linkopt::optim::Iteration| {
        bar.set_position(it.iteration as u64);
        bar.set_message(format!(
            "objective {:+.8e}  violation {:.1e}  kkt {:.1e}",
            it.objective, it.max_violation, it.kkt_error
        ));
    };
    let design = if starts == 1 {
        linkopt::optimise::optimise(&problem, None, &mut observe)
    } else {
        let bar = progress(
            !quiet,
            "{spinner} optimising: {pos}/{len} starts done ({elapsed})",
        );
        bar.set_length(starts as u64);
        bar.set_length(shard.range(starts).len() as u64);
        let d =
            linkopt::optimise::optimise_multistart(&problem, starts, seed, shard, &|| bar.inc(1));
        bar.finish_and_clear();
        d
    }
    .map_err(|e| explain(e, "optimising", file))?;
    bar.finish_and_clear();
    let summary = design.summary(&problem);
    if !summary.start_projected_elements.is_empty() {
        eprintln!(
            "note: {}: the start design lay outside the bounds at element(s) {}; it was \
             projected onto them",
            file.display(),
            list(&summary.start_projected_elements)
        );
    }
    let converged = summary.status == "converged";
    if !converged && linkopt::export::existing_status(out).as_deref() == Some("converged") {
        eprintln!(
            "the run ended with status `{}`; {} holds a complete converged result, which is \
             kept (nothing written)",
            summary.status,
            out.display()
        );
        return Ok(Exit::NotConvergedKept);
    }
    linkopt::export::write_results(out, &design, &problem)?;
    say!(
        "{}: {} after {} iterations ({} evaluations, {:.3} s)",
        file.display(),
        summary.status,
        summary.iterations,
        summary.evaluations,
        summary.wall_time_s
    );
    say!(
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
    );
    if let (Some(n), Some(distinct), Some(best)) =
        (summary.starts, summary.distinct_optima, summary.best_start)
    {
        say!("  {n} starts: {distinct} distinct optima; the best from start {best}");
    }
    say!("  wrote {}", out.display());
    Ok(if converged {
        Exit::Success
    } else {
        Exit::NotConverged
    })
}

fn list(elements: &[usize]) -> String {
    let shown: Vec<String> = elements.iter().take(10).map(|e| e.to_string()).collect();
    if elements.len() > 10 {
        format!("{} … ({} in all)", shown.join(", "), elements.len())
    } else {
        shown.join(", ")
    }
}

/// The problems `bench` runs: the files given (each read and checked before anything is
/// timed), or the shipped ones.
fn bench_problems(files: &[PathBuf]) -> Result<Vec<(String, Problem)>> {
    if files.is_empty() {
        return Ok(linkopt::bench::shipped_optimisation_problems()?);
    }
    let mut problems = Vec::with_capacity(files.len());
    for f in files {
        let p = load(f, None)?;
        if p.optimise.is_none() {
            eprintln!(
                "note: {}: no [optimise] section, not benchmarked",
                f.display()
            );
            continue;
        }
        p.design_problem()
            .map_err(|e| explain(e, "setting up the optimisation of", f))?;
        let name = f
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        problems.push((name, p));
    }
    Ok(problems)
}

/// The problems the solver comparison runs: the files given, single links and arms alike
/// (each read and checked before anything is timed), or the shipped single-link ones.
fn comparison_problems(
    files: &[PathBuf],
) -> Result<Vec<(String, linkopt::bench::compare::BenchProblem)>> {
    use linkopt::bench::compare::BenchProblem;
    let mut links = Vec::new();
    let mut problems = Vec::new();
    for f in files {
        let text = linkopt::io::read_input(f)?;
        let name = f
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        let file = f.display().to_string();
        let arm = if linkopt::spec::is_spatial_arm_file(&text) {
            let p = linkopt::spec::SpatialArmProblem::from_toml(&text, &file)?;
            Some((p.optimise.is_some(), BenchProblem::SpatialArm(Box::new(p))))
        } else if linkopt::spec::is_arm_file(&text) {
            let p = linkopt::spec::ArmProblem::from_toml(&text, &file)?;
            Some((p.optimise.is_some(), BenchProblem::Arm(Box::new(p))))
        } else {
            None
        };
        match arm {
            Some((true, p)) => problems.push((name, p)),
            Some((false, _)) => eprintln!(
                "note: {}: no [arm.optimise] or [spatial_arm.optimise] section, not benchmarked",
                f.display()
            ),
            None => links.push(f.clone()),
        }
    }
    if !links.is_empty() || files.is_empty() {
        problems.extend(
            bench_problems(&links)?
                .into_iter()
                .map(|(n, p)| (n, BenchProblem::Link(Box::new(p)))),
        );
    }
    if problems.is_empty() {
        bail!("none of the files has an optimisation section: nothing to benchmark");
    }
    Ok(problems)
}

/// A scaling problem at `n` elements, an element count that cannot be meshed blamed on
/// `--scaling` (the re-meshing names `--elements`, which this command does not have).
fn remesh_for_scaling(p: &mut Problem, n: usize) -> Result<()> {
    p.remesh(n).map_err(|e| match e {
        linkopt::Error::Invalid { reason, .. }
        | linkopt::Error::TooLarge { reason, .. }
        | linkopt::Error::Argument { reason, .. } => {
            anyhow::anyhow!("argument --scaling {n}: {reason}")
        }
        other => other.into(),
    })
}

/// `bench --out DIR`: the solver comparison.
fn bench_solvers(
    files: Vec<PathBuf>,
    repeat: usize,
    scaling: Vec<usize>,
    solvers: &[String],
    out: &Path,
) -> Result<Exit> {
    use linkopt::bench::compare::{self, BenchProblem, SolverChoice};
    if repeat == 0 {
        bail!("argument --repeat: must be at least 1, got 0");
    }
    let solvers: Vec<SolverChoice> = if solvers.is_empty() {
        SolverChoice::ALL.to_vec()
    } else {
        solvers
            .iter()
            .map(|s| SolverChoice::parse(s.trim()))
            .collect::<linkopt::Result<_>>()?
    };
    // Before anything is timed: the directory can take the files, and is no input.
    for f in files.iter().map(PathBuf::as_path).chain([Path::new("")]) {
        linkopt::result_set::check_target(out, f)?;
    }
    let mut problems = comparison_problems(&files)?;
    if !scaling.is_empty() {
        for (name, p) in linkopt::bench::scaling_problems()? {
            for &n in &scaling {
                let mut p = p.clone();
                remesh_for_scaling(&mut p, n)?;
                problems.push((format!("{name}@{n}"), BenchProblem::Link(Box::new(p))));
            }
        }
    }
    say!(
        "{:<44} {:>5} {:<8} {:<20} {:>9} {:>5} {:>6} {:>11}",
        "problem",
        "n",
        "solver",
        "status",
        "KKT",
        "iter",
        "evals",
        "median (ms)"
    );
    let mut rows = Vec::new();
    for (name, p) in &problems {
        let r = compare::compare_solvers(name, p, &solvers, repeat, &mut |r| {
            say!(
                "{:<44} {:>5} {:<8} {:<20} {:>9.1e} {:>5} {:>6} {:>11.3}",
                r.problem,
                r.n_elements,
                r.solver,
                r.status,
                r.kkt_error,
                r.iterations,
                r.evaluations,
                r.wall_time_s * 1e3
            );
        })?;
        for row in r
            .iter()
            .filter(|r| r.gap.is_finite() && r.gap > compare::SOLVED_GAP)
        {
            say!(
                "  {} on {}: {:.2e} above the best",
                row.solver,
                row.problem,
                row.gap
            );
        }
        rows.extend(r);
    }
    let files = [
        ("bench.csv", compare::csv(&rows)?),
        ("bench.md", compare::markdown(&rows).into_bytes()),
        ("bench.svg", compare::profile_svg(&rows)?),
    ];
    linkopt::result_set::write_result_set(out, &files)?;
    say!("wrote {}", out.display());
    Ok(Exit::Success)
}

fn bench(
    files: Vec<PathBuf>,
    repeat: usize,
    scaling: Vec<usize>,
    json: Option<PathBuf>,
) -> Result<Exit> {
    if repeat == 0 {
        bail!("argument --repeat: must be at least 1, got 0");
    }
    let inputs: Vec<&Path> = files.iter().map(PathBuf::as_path).collect();
    let json = json.map(|p| target(&p, "--json", &inputs)).transpose()?;
    // Every problem is read and checked before the first run is timed.
    let problems = bench_problems(&files)?;
    if problems.is_empty() {
        bail!("none of the files has an [optimise] section: nothing to benchmark");
    }
    let scaling_problems = if scaling.is_empty() {
        Vec::new()
    } else {
        linkopt::bench::scaling_problems()?
    };
    for &n in &scaling {
        for (_, p) in &scaling_problems {
            remesh_for_scaling(&mut p.clone(), n)?;
        }
    }
    let mut rows = Vec::new();
    say!(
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
    );
    let short = |status: &str| -> String {
        if status == "converged" {
            "ok".to_string()
        } else {
            status.to_string()
        }
    };
    let print = |r: &linkopt::bench::BenchRow| {
        let reference = match &r.slsqp {
            Some(s) => format!(
                "{:>9} {:>12.3} {:>5} {:>8.2} {:>9.1e}",
                short(&s.status),
                s.median_time_s * 1e3,
                s.iterations,
                r.time_ratio_to_slsqp.unwrap_or(f64::NAN),
                r.objective_gap_to_slsqp.unwrap_or(f64::NAN)
            ),
            None => format!("{:>9}", "-"),
        };
        say!(
            "{:<42} {:>5} {:>9} {:>12.3} {:>5} {:>6} {:>12.4} {:>8.1}   {reference}",
            r.problem,
            r.n_elements,
            short(&r.status),
            r.median_time_s * 1e3,
            r.iterations,
            r.evaluations,
            r.baseline_evaluation_s * 1e3,
            r.time_in_evaluations
        );
    };
    for (name, p) in &problems {
        let r = linkopt::bench::bench_problem(name, p, None, repeat)?;
        print(&r);
        rows.push(r);
    }
    for &n in &scaling {
        for (name, p) in &scaling_problems {
            let reps = if n <= 100 { repeat } else { 1 };
            let r = linkopt::bench::bench_problem(name, p, Some(n), reps)?;
            print(&r);
            rows.push(r);
        }
    }
    if let Some(t) = json {
        write_output(&t, linkopt::io::to_json(&rows).as_bytes())?;
    }
    Ok(Exit::Success)
}

fn arm(file: &Path, out: &Path) -> Result<Exit> {
    use linkopt::arm::outputs::{arm_files, design_csv, optimise, run};
    linkopt::result_set::check_target(out, file)?;
    let text = linkopt::io::read_input(file)?;
    if linkopt::spec::is_spatial_arm_file(&text) {
        return spatial_arm(file, &text, out);
    }
    let problem = linkopt::spec::ArmProblem::from_toml(&text, &file.display().to_string())?;
    let start = std::time::Instant::now();
    let result = run(&problem)?;
    let elapsed = start.elapsed().as_secs_f64();
    let design = optimise(&problem)?;
    let files = arm_files(&problem.view(), &result, design.as_ref(), design_csv)?;
    report_arm_run(file, out, &files, &result, elapsed, design.as_ref())
}

/// Print what an arm run found and write its files as one result set.
fn report_arm_run<A: linkopt::arm::design::DesignableArm>(
    file: &Path,
    out: &Path,
    files: &[(&str, Vec<u8>)],
    result: &linkopt::arm::outputs::ArmRun,
    elapsed: f64,
    design: Option<&linkopt::arm::outputs::ArmDesignRun<A>>,
) -> Result<Exit> {
    if let Some(d) = design {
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
        say!(
            "{}: optimised {} after {} iterations: {gain}{sag}{stress}",
            file.display(),
            d.result.status.as_str(),
            d.result.effort.iterations,
        );
    }
    // The rule of `optimise`: a run that did not converge never replaces a converged set.
    let converged = design.is_none_or(|d| d.result.status == linkopt::optim::Status::Converged);
    if let (false, Some(d)) = (converged, design) {
        let names: Vec<&str> = files.iter().map(|(n, _)| *n).collect();
        if linkopt::arm::outputs::existing_design_status(out, &names).as_deref()
            == Some("converged")
        {
            eprintln!(
                "the arm's optimisation ended with status `{}`; {} holds a complete converged \
                 result, which is kept (nothing written)",
                d.result.status.as_str(),
                out.display()
            );
            return Ok(Exit::NotConvergedKept);
        }
    }
    linkopt::result_set::write_result_set(out, files)?;
    let f1 = result.frequencies_hz.iter().map(|f| f[0]);
    let (lo, hi) = f1.fold((f64::INFINITY, 0.0_f64), |(l, h), v| (l.min(v), h.max(v)));
    let count = result.frequencies_hz.len();
    say!(
        "{}: {count} configuration{} in {elapsed:.3} s; f1 from {lo:.4} to {hi:.4} Hz",
        file.display(),
        if count == 1 { "" } else { "s" }
    );
    if let Some(r) = &result.response {
        let (all, residual) = r.tip_maxima_m();
        say!(
            "{}: {:.3} s of motion: largest tip displacement {:.4} mm, {:.4} mm after the \
             torque ends at {:.3} s",
            file.display(),
            r.time_s.last().map_or(0.0, |t| *t),
            all * 1e3,
            residual * 1e3,
            r.torque_end_s
        );
        if let Some((all, residual)) = r.relative_maxima_m() {
            say!(
                "{}: tip relative to the free joints' rotation: largest {:.4} mm, {:.4} mm \
                 after the torque ends",
                file.display(),
                all * 1e3,
                residual * 1e3
            );
        }
    }
    say!("  wrote {}", out.display());
    Ok(if converged {
        Exit::Success
    } else {
        Exit::NotConverged
    })
}

fn spatial_arm(file: &Path, text: &str, out: &Path) -> Result<Exit> {
    use linkopt::arm::outputs::{
        arm_files, convergence, convergence_csv, convergence_svg, optimise_spatial, run_spatial,
        spatial_design_csv,
    };
    let problem = linkopt::spec::SpatialArmProblem::from_toml(text, &file.display().to_string())?;
    let start = std::time::Instant::now();
    let result = run_spatial(&problem, &problem.arm)?;
    let elapsed = start.elapsed().as_secs_f64();
    let study = convergence(&problem)?;
    let design = optimise_spatial(&problem)?;
    let view = problem.view();
    let mut files = arm_files(&view, &result, design.as_ref(), spatial_design_csv)?;
    if !study.is_empty() {
        files.push(("convergence.csv", convergence_csv(&study)?));
        files.push(("convergence.svg", convergence_svg(&view, &study)?));
    }
    report_arm_run(file, out, &files, &result, elapsed, design.as_ref())
}

fn simulate(file: &Path, design: Option<&Path>, out: &Path, quiet: bool) -> Result<Exit> {
    use linkopt::simulate::{
        frf_csv, frf_svg, output_stride, response_csv, response_svg, run_link, summary_json,
        LinkRun,
    };
    linkopt::result_set::check_target(out, file)?;
    if let Some(d) = design {
        linkopt::result_set::check_target(out, d)?;
    }
    let problem = load(file, None)?;
    if problem.simulation.is_none() && problem.frequency_response.is_none() {
        bail!(
            "{}: field `simulation`: missing: add a [simulation] section (duration_s and a \
             [simulation.torque] or [simulation.controller]) or a [frequency_response] section",
            file.display()
        );
    }
    let designed = design
        .map(|d| linkopt::sweep::link_with_profile(&problem.link, d))
        .transpose()?;
    linkopt::simulate::check_memory(&problem, 1 + usize::from(designed.is_some()))?;
    let bar = progress(
        !quiet,
        "{spinner} simulating: {percent}% of the time steps ({elapsed})",
    );
    let runs = 1 + usize::from(designed.is_some());
    let tick = |k: usize, done: usize, total: usize| {
        bar.set_length((runs * total) as u64);
        bar.set_position((k * total + done) as u64);
    };
    let uniform = run_link(&problem, &problem.link, "uniform", &mut |d, t| {
        tick(0, d, t)
    })
    .map_err(|e| explain(e, "simulating", file))?;
    let run = match (&designed, design) {
        (Some(link), Some(path)) => {
            let label = format!("design {}", path.display());
            Some(
                run_link(&problem, link, &label, &mut |d, t| tick(1, d, t))
                    .map_err(|e| explain(e, "simulating", file))?,
            )
        }
        _ => None,
    };
    bar.finish_and_clear();
    let design_name = design.map(|d| d.display().to_string());
    let (main, reference) = match &run {
        Some(r) => (r, Some(&uniform)),
        None => (&uniform, None),
    };
    let plotted: Vec<&LinkRun> = reference.into_iter().chain([main]).collect();
    let title = problem.display_title();
    let mut files = Vec::new();
    if problem.simulation.is_some() {
        files.push(("response.csv", response_csv(main, output_stride(&problem))));
        files.push(("response.svg", response_svg(&title, &plotted)?));
    }
    if problem.frequency_response.is_some() {
        files.push(("frf.csv", frf_csv(main)));
        files.push(("frf.svg", frf_svg(&title, &plotted)?));
    }
    files.push((
        "summary.json",
        summary_json(&problem, design_name.as_deref(), main, reference).into_bytes(),
    ));
    linkopt::result_set::write_result_set(out, &files)?;
    let first = &main.cases[0];
    if let (Some(s), Some(h)) = (&first.summary, &first.history) {
        say!(
            "{}: hub angle {:.4}° at the end of the torque, {:.4}° at {} s; max tip \
             deflection {:.4} mm at {:.4} s; residual {:.4} mm",
            file.display(),
            s.hub_angle_end_of_torque_deg,
            s.hub_angle_final_deg,
            h.time_s.last().copied().unwrap_or(0.0),
            s.max_tip_deflection_m * 1e3,
            s.max_tip_deflection_time_s,
            s.residual_amplitude_m * 1e3,
        );
    }
    if let Some(f) = &first.frf {
        let peaks: Vec<String> = f
            .peaks
            .iter()
            .take(4)
            .map(|p| format!("{:.4} Hz", p.frequency_hz))
            .collect();
        say!(
            "{}: resonance peaks of the tip deflection at {}",
            file.display(),
            if peaks.is_empty() {
                "none in the band".to_string()
            } else {
                peaks.join(", ")
            }
        );
    }
    let names: Vec<&str> = files.iter().map(|(n, _)| *n).collect();
    say!("wrote {} ({})", out.display(), names.join(", "));
    Ok(Exit::Success)
}

fn pareto(file: &Path, out: &Path, shard: Option<String>, quiet: bool) -> Result<Exit> {
    use linkopt::study::pareto::{pareto_files, ParetoStudy, PARETO_FILES};
    let shard = shard_of(shard)?;
    linkopt::result_set::check_target(out, file)?;
    let problem = load(file, None)?;
    let study = ParetoStudy::of(&problem)?;
    shard.check_items(study.points, "points")?;
    let which: Vec<usize> = shard.range(study.points).map(|i| i + 1).collect();
    // One level of parallelism: the points, not the small dense products inside them.
    faer::set_global_parallelism(faer::Par::Seq);
    let bar = progress(
        !quiet,
        "{spinner} Pareto front: {pos}/{len} points ({elapsed})",
    );
    bar.set_length(which.len() as u64 + 2);
    let ends = study
        .end_points(&problem)
        .map_err(|e| explain(e, "optimising the end points of", file))?;
    bar.inc(2);
    let points = study
        .trace(&problem, &ends, &which, &|| bar.inc(1))
        .map_err(|e| explain(e, "tracing the front of", file))?;
    bar.finish_and_clear();
    let files = pareto_files(&problem, &study, &points, shard)?;
    linkopt::result_set::write_result_set(out, &files)?;
    let converged = points
        .iter()
        .filter(|p| p.design.result.status == linkopt::optim::Status::Converged)
        .count();
    say!(
        "{}: {} of {} points converged ({} to {}); wrote {} ({})",
        file.display(),
        converged,
        points.len(),
        study.first.response.name(),
        study.second.response.name(),
        out.display(),
        PARETO_FILES.join(", ")
    );
    Ok(if converged == points.len() {
        Exit::Success
    } else {
        Exit::NotConverged
    })
}

fn merge(pieces: &[PathBuf], out: &Path) -> Result<Exit> {
    if pieces.is_empty() {
        bail!("argument PIECES: give the outputs of the shards to merge");
    }
    for p in pieces {
        if linkopt::io::same_file(p, out) {
            bail!("argument --out {}: is one of the pieces", out.display());
        }
    }
    let all_dirs = pieces.iter().all(|p| p.is_dir());
    if !all_dirs && pieces.iter().any(|p| p.is_dir()) {
        bail!("argument PIECES: give either sweep CSV files or result directories, not both");
    }
    if !all_dirs {
        let inputs: Vec<&Path> = pieces.iter().map(PathBuf::as_path).collect();
        let t = target(out, "--out", &inputs)?;
        write_output(&t, &linkopt::sweep::merge_sweep_csvs(pieces)?)?;
        say!("merged {} sweep pieces → {}", pieces.len(), out.display());
        return Ok(Exit::Success);
    }
    let files = if pieces[0].join("pareto.json").is_file() {
        linkopt::study::pareto::merge_pareto(pieces)?
    } else {
        linkopt::study::multistart::merge_multistart(pieces)?
    };
    linkopt::result_set::write_result_set(out, &files)?;
    say!("merged {} pieces → {}", pieces.len(), out.display());
    Ok(Exit::Success)
}
