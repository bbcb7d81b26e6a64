//! The `linkopt` command line.
//!
//! Exit codes (stable; README "Exit codes"):
//! 0 success · 1 error (bad input, I/O, numerical failure) · 2 usage error (the command line
//! itself) · 3 optimisation did not converge (its results were written) · 4 did not
//! converge and the directory's converged result was kept · 5 gradient check failed.

use anyhow::{bail, Result};
use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use linkopt::app::arm::Starts;
use linkopt::io::{output_target, write_output, OutputTarget};
use linkopt::output::console;
use linkopt::output::result_set::Replacement;
use linkopt::spec::{AnyProblem, Problem};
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
    /// Frequencies and tip deflection of a link over a range of payload ratios (an arm
    /// file: its frequencies in its configuration).
    Sweep {
        /// Problem file (TOML): link, supports and the reference mass M of µ; or an arm
        /// file (its lowest frequencies in its configuration, M the links' mass).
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
    /// feedback), every payload case: response.csv, summary.json, response.svg; or an arm
    /// file's [arm.simulation] / [spatial_arm.simulation] (the files `linkopt arm` writes,
    /// without the optimisation).
    Simulate {
        /// Problem file (TOML) with [hub] and [simulation], or an arm file with its
        /// simulation section.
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
        /// Run the solver comparison on a quality suite (`thesis`: 100 problems) instead of
        /// files; bench.csv's gap_best_known is measured against the suite's best-known
        /// objectives, and best_known.csv is the table after the run.
        #[arg(long)]
        suite: Option<String>,
        /// With --suite: only the problems whose names contain this text.
        #[arg(long, default_value = "")]
        only: String,
        /// With --suite: also run linkopt's SQP from this many seeded starts (a row
        /// `sqp-startsN` per problem).
        #[arg(long, default_value_t = 1)]
        starts: usize,
        /// The seed of the --starts starts.
        #[arg(long, default_value_t = 1)]
        seed: u64,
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
    anyhow::Error::new(e.while_doing(doing, file))
}

fn load(file: &Path, elements: Option<usize>) -> Result<Problem> {
    let problem = linkopt::app::read::link_problem(file, elements)?;
    warn(file, &problem);
    Ok(problem)
}

/// A problem read from `file`, re-meshed to `elements`, its warnings shown.
fn prepared(file: &Path, problem: Problem, elements: Option<usize>) -> Result<Problem> {
    let problem = linkopt::app::read::remeshed(file, problem, elements)?;
    warn(file, &problem);
    Ok(problem)
}

fn warn(file: &Path, problem: &Problem) {
    for line in linkopt::app::read::warning_lines(file, problem) {
        eprintln!("{line}");
    }
}

/// An iteration's figures on a progress display.
fn iteration_message(it: &linkopt::optim::Iteration) -> String {
    format!(
        "objective {:+.8e}  violation {:.1e}  kkt {:.1e}",
        it.objective, it.max_violation, it.kkt_error
    )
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
fn shard_of(arg: Option<String>) -> Result<linkopt::study::shard::Shard> {
    Ok(match arg {
        Some(s) => linkopt::study::shard::Shard::parse(&s)?,
        None => linkopt::study::shard::Shard::WHOLE,
    })
}

fn target(path: &Path, option: &str, inputs: &[&Path]) -> Result<OutputTarget> {
    Ok(output_target(path, option, inputs)?)
}

fn run() -> Result<Exit> {
    match Cli::parse().command {
        Command::Analyse {
            file,
            json,
            elements,
        } => analyse(&file, json, elements),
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
        } => sweep(&file, &design, &payload_ratios, out, shard),
        Command::Bench {
            files,
            repeat,
            scaling,
            json,
            solvers,
            out,
            suite,
            only,
            starts,
            seed,
        } => {
            match (out, suite) {
                (Some(out), Some(suite)) => {
                    if !files.is_empty() || !scaling.is_empty() {
                        bail!("argument --suite: runs the suite's problems; give no files and no --scaling");
                    }
                    bench_suite(&suite, &only, repeat, &solvers, (starts, seed), &out)
                }
                (_, None) if starts != 1 || !only.is_empty() => {
                    bail!("argument --starts/--only: belong to a suite run: give --suite NAME --out DIR")
                }
                (Some(out), None) => bench_solvers(files, repeat, scaling, &solvers, &out),
                (None, Some(_)) => {
                    bail!("argument --suite: needs --out DIR, where the comparison is written")
                }
                (None, None) if !solvers.is_empty() => {
                    bail!("argument --solvers: needs --out DIR, where the comparison is written")
                }
                (None, None) => bench(files, repeat, scaling, json),
            }
        }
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
        } => check_gradients(&file, elements, spread, seed, step),
    }
}

/// Print lines on standard output.
fn say_all(lines: impl IntoIterator<Item = String>) {
    for line in lines {
        say!("{line}");
    }
}

/// The exit code of a written (or kept) result set.
fn exit_of(replacement: Replacement, converged: bool) -> Exit {
    match (replacement, converged) {
        (Replacement::KeptConverged, _) => Exit::NotConvergedKept,
        (Replacement::Written, true) => Exit::Success,
        (Replacement::Written, false) => Exit::NotConverged,
    }
}

fn analyse(file: &Path, json: Option<PathBuf>, elements: Option<usize>) -> Result<Exit> {
    let json = json.map(|p| target(&p, "--json", &[file])).transpose()?;
    let any = AnyProblem::from_path(file).map_err(|e| explain(e, "reading", file))?;
    if let Some(run) =
        linkopt::app::arm::frequencies(&any).map_err(|e| explain(e, "analysing", file))?
    {
        if elements.is_some() {
            bail!("argument --elements: re-meshes a single link; an arm file gives each link's elements");
        }
        let value = serde_json::json!({
            "configurations_deg": run.configurations_deg,
            "frequencies_hz": run.frequencies_hz,
        });
        let table = console::arm_table(&any.display_title(), &run);
        return report_analysis(&table, json, || linkopt::io::to_json(&value));
    }
    let AnyProblem::Link(problem) = any else {
        unreachable!("an arm file was analysed above")
    };
    let problem = prepared(file, *problem, elements)?;
    let bar = progress(
        // Long runs: a large mesh, or many payload cases (1e5 took 80 s).
        problem.link.n_elements() >= 2000 || problem.payloads.len() >= 100,
        "{spinner} analysing {msg} ({elapsed})",
    );
    let (n, cases) = (problem.link.n_elements(), problem.payloads.len());
    bar.set_message(format!("{n} elements: payload case 1 of {cases}"));
    let reports = linkopt::app::analyse::analyse_with_progress(&problem, &mut |k| {
        bar.set_message(format!(
            "{n} elements: payload case {} of {cases}",
            (k + 1).min(cases)
        ))
    })
    .map_err(|e| explain(e, "analysing", file))?;
    bar.finish_and_clear();
    let table = console::analysis_table(&problem, &reports);
    report_analysis(&table, json, || linkopt::io::to_json(&reports))
}

/// An analysis's table on standard output (standard error where the JSON goes to
/// standard output) and its JSON to `json`, if asked for.
fn report_analysis(
    table: &str,
    json: Option<OutputTarget>,
    to_json: impl FnOnce() -> String,
) -> Result<Exit> {
    match &json {
        Some(OutputTarget::Stdout) => eprint!("{table}"),
        _ => say!("{}", table.trim_end_matches('\n')),
    }
    if let Some(t) = json {
        write_output(&t, to_json().as_bytes())?;
        if let OutputTarget::File(p) | OutputTarget::Stream(p) = &t {
            say!("wrote {}", p.display());
        }
    }
    Ok(Exit::Success)
}

/// `sweep` of an arm file: its lowest frequencies in the file's configuration over the
/// payload ratios, as CSV (and the plot beside a file).
fn arm_sweep(
    file: &Path,
    any: &AnyProblem,
    ratios: &[f64],
    targets: &linkopt::output::sweep::SweepTargets,
) -> Result<Exit> {
    let bar = progress(
        true,
        "{spinner} sweep: {pos}/{len} payload cases ({elapsed})",
    );
    bar.set_length(ratios.len() as u64);
    let swept = linkopt::app::arm::payload_sweep(any, ratios, &|| bar.inc(1))
        .map_err(|e| explain(e, "sweeping", file))?
        .expect("an arm file");
    bar.finish_and_clear();
    linkopt::output::arm::write_payload_sweep(targets, any, &swept)?;
    if let OutputTarget::File(p) | OutputTarget::Stream(p) = &targets.table {
        say!("{} payload cases → {}", swept.rows.len(), p.display());
    }
    if let Some(OutputTarget::File(p)) = &targets.plot {
        say!("plot → {}", p.display());
    }
    Ok(Exit::Success)
}

fn sweep(
    file: &Path,
    design: &[PathBuf],
    payload_ratios: &str,
    out: Option<PathBuf>,
    shard: Option<String>,
) -> Result<Exit> {
    use linkopt::output::sweep::{write_sweep, SweepTargets};
    let shard = shard_of(shard)?;
    let mut inputs: Vec<&Path> = vec![file];
    inputs.extend(design.iter().map(PathBuf::as_path));
    let targets = SweepTargets::plan(out.as_deref(), shard, &inputs)?;
    let all_ratios = linkopt::app::sweep::parse_ratio_range(payload_ratios)?;
    shard.check_items(all_ratios.len(), "payload ratios")?;
    let ratios = &all_ratios[shard.range(all_ratios.len())];
    let any = AnyProblem::from_path(file).map_err(|e| explain(e, "reading", file))?;
    if !matches!(any, AnyProblem::Link(_)) {
        if !design.is_empty() {
            bail!(
                "argument --design: reads a link's profile.csv; an arm file sweeps its own links"
            );
        }
        if !shard.is_whole() {
            bail!("argument --shard: sharded sweeps take a single link's file so far");
        }
        return arm_sweep(file, &any, ratios, &targets);
    }
    let AnyProblem::Link(problem) = any else {
        unreachable!("arm files were handled above")
    };
    let problem = prepared(file, *problem, None)?;
    let bar = progress(
        true,
        "{spinner} sweep: {pos}/{len} payload cases ({elapsed})",
    );
    let with_uniform = targets.plot.is_some();
    bar.set_length(
        (ratios.len() * linkopt::app::sweep::curves_swept(design.len(), with_uniform)) as u64,
    );
    let outcome =
        linkopt::app::sweep::run_sweep(&problem, design, ratios, with_uniform, &|| bar.inc(1))
            .map_err(|e| explain(e, "sweeping", file))?;
    bar.finish_and_clear();
    write_sweep(&targets, &problem, design, shard, &all_ratios, &outcome)?;
    if let OutputTarget::File(p) | OutputTarget::Stream(p) = &targets.table {
        say!("{} payload cases → {}", outcome.cases(), p.display());
    }
    if let Some(OutputTarget::File(p)) = &targets.plot {
        say!("plot → {}", p.display());
    }
    Ok(Exit::Success)
}

fn check_gradients(
    file: &Path,
    elements: Option<usize>,
    spread: f64,
    seed: u64,
    step: f64,
) -> Result<Exit> {
    use linkopt::app::check_gradients::{check_arm_program, check_problem, perturbed_design};
    let name = file.display().to_string();
    let missing = |section: &str| {
        anyhow::anyhow!(
            "{name}: field `{section}.optimise`: missing: check-gradients checks the gradients \
             of the arm's design program"
        )
    };
    let problem = AnyProblem::from_path(file)?;
    if problem.is_arm() && elements.is_some() {
        bail!(
            "argument --elements: re-meshes a single link; an arm file gives each link's elements"
        );
    }
    let checks = match problem {
        AnyProblem::SpatialArm(p) => {
            let o = p.optimise.as_ref().ok_or_else(|| missing("spatial_arm"))?;
            check_arm_program(&p.arm, o, &p.file, spread, seed, step)
        }
        AnyProblem::Arm(p) => {
            let o = p.optimise.as_ref().ok_or_else(|| missing("arm"))?;
            check_arm_program(&p.arm, o, &p.file, spread, seed, step)
        }
        AnyProblem::Link(p) => {
            let problem = prepared(file, *p, elements)?;
            linkopt::app::check_gradients::validate_options(&problem.link, step, spread)?;
            let design = perturbed_design(&problem.link, spread, seed);
            check_problem(&problem, &design, step)
        }
    }
    .map_err(|e| explain(e, "checking the gradients of", file))?;
    let (worst, passed) = linkopt::app::check_gradients::verdict(&checks);
    say_all(console::gradient_checks(&checks, worst));
    Ok(if passed {
        Exit::Success
    } else {
        Exit::GradientCheckFailed
    })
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
    linkopt::output::result_set::check_target(out, file)?;
    let any = AnyProblem::from_path(file).map_err(|e| explain(e, "reading", file))?;
    let section = match &any {
        AnyProblem::Arm(p) => Some((p.optimise.is_some(), "arm")),
        AnyProblem::SpatialArm(p) => Some((p.optimise.is_some(), "spatial_arm")),
        AnyProblem::Link(_) => None,
    };
    if let Some((has_optimise, table)) = section {
        // An arm's optimisation is its file's [*.optimise], written as `linkopt arm` writes it.
        if !shard.is_whole() {
            bail!("argument --shard: sharded multi-start runs take a single link's file so far");
        }
        if elements.is_some() {
            bail!("argument --elements: re-meshes a single link; an arm file gives each link's elements");
        }
        if !has_optimise {
            bail!(
                "{}: field `{table}.optimise`: missing: `optimise` runs the arm's design \
                 program (`linkopt arm` analyses an arm without one)",
                file.display()
            );
        }
        return arm_run(
            file,
            out,
            any,
            Starts {
                count: starts,
                seed,
            },
        );
    }
    let AnyProblem::Link(problem) = any else {
        unreachable!("arm files were handled above")
    };
    let problem = prepared(file, *problem, elements)?;
    let design = if starts == 1 {
        let bar = progress(
            !quiet,
            "{spinner} optimising: iteration {pos}  {msg} ({elapsed})",
        );
        let mut observe = |it: &linkopt::optim::Iteration| {
            bar.set_position(it.iteration as u64);
            bar.set_message(iteration_message(it));
        };
        let message = |n: usize| format!("(start: the optimum on {n} elements)");
        let levels_bar = bar.clone();
        let d = linkopt::app::optimise::optimise_observed(&problem, None, &mut observe, &mut |n| {
            levels_bar.set_message(message(n))
        });
        bar.finish_and_clear();
        d
    } else {
        let bar = progress(
            !quiet,
            "{spinner} optimising: {pos}/{len} starts done ({elapsed})",
        );
        bar.set_length(shard.range(starts).len() as u64);
        let d = linkopt::app::optimise::optimise_multistart(&problem, starts, seed, shard, &|| {
            bar.inc(1)
        });
        bar.finish_and_clear();
        d
    }
    .map_err(|e| explain(e, "optimising", file))?;
    let summary = design.summary(&problem);
    let name = file.display().to_string();
    if let Some(note) = console::projected_start_note(&name, &summary) {
        eprintln!("{note}");
    }
    let replacement = linkopt::output::profile::write_optimised(out, &design, &problem)?;
    if replacement == Replacement::KeptConverged {
        eprintln!(
            "{}",
            console::kept_converged("the run", summary.status, out)
        );
    } else {
        say_all(console::optimised(&name, &summary, out));
    }
    Ok(exit_of(
        replacement,
        summary.status == linkopt::optim::Status::Converged,
    ))
}

/// The `--solvers` choices, the default six where none is given.
fn solver_choices(solvers: &[String]) -> Result<Vec<linkopt::app::bench::compare::SolverChoice>> {
    use linkopt::app::bench::compare::SolverChoice;
    Ok(if solvers.is_empty() {
        SolverChoice::ALL.to_vec()
    } else {
        solvers
            .iter()
            .map(|s| SolverChoice::parse(s.trim()))
            .collect::<linkopt::Result<_>>()?
    })
}

/// A row's line, and the note of a row worse than the best of its problem.
fn say_solver_row(row: &linkopt::app::bench::compare::SolverRow) {
    say!("{}", console::solver_row(row));
}

fn say_gaps(rows: &[linkopt::app::bench::compare::SolverRow]) {
    use linkopt::app::bench::compare::SOLVED_GAP;
    for row in rows
        .iter()
        .filter(|r| r.gap.is_finite() && r.gap > SOLVED_GAP)
    {
        say!(
            "  {} on {}: {:.2e} above the best",
            row.solver,
            row.problem,
            row.gap
        );
    }
}

/// `bench --suite NAME --out DIR`: the solver comparison on a quality suite.
fn bench_suite(
    suite: &str,
    only: &str,
    repeat: usize,
    solvers: &[String],
    starts: (usize, u64),
    out: &Path,
) -> Result<Exit> {
    if repeat == 0 {
        bail!("argument --repeat: must be at least 1, got 0");
    }
    if starts.0 == 0 {
        bail!("argument --starts: must be at least 1, got 0");
    }
    let solvers = solver_choices(solvers)?;
    linkopt::output::result_set::check_target(out, Path::new(""))?;
    say!("{}", console::solver_header());
    let outcome =
        linkopt::app::bench::suite::run_suite(suite, only, &solvers, repeat, starts, &mut |r| {
            say_solver_row(r)
        })?;
    say_gaps(&outcome.rows);
    let files = linkopt::output::bench::files(&outcome.rows, Some(&outcome.best_known))?;
    linkopt::output::result_set::write_result_set(out, &files)?;
    say!("wrote {}", out.display());
    Ok(Exit::Success)
}

/// `bench --out DIR`: the solver comparison.
fn bench_solvers(
    files: Vec<PathBuf>,
    repeat: usize,
    scaling: Vec<usize>,
    solvers: &[String],
    out: &Path,
) -> Result<Exit> {
    use linkopt::app::bench::compare::{self, BenchProblem};
    use linkopt::app::bench::select;
    if repeat == 0 {
        bail!("argument --repeat: must be at least 1, got 0");
    }
    let solvers = solver_choices(solvers)?;
    // Before anything is timed: the directory can take the files, and is no input.
    for f in files.iter().map(PathBuf::as_path).chain([Path::new("")]) {
        linkopt::output::result_set::check_target(out, f)?;
    }
    let mut problems = select::comparison_problems(&files, &mut |l| eprintln!("{l}"))?;
    for case in select::scaling_cases(&scaling)? {
        let name = format!("{}@{}", case.name, case.n_elements);
        problems.push((name, BenchProblem::Link(Box::new(case.problem))));
    }
    say!("{}", console::solver_header());
    let mut rows = Vec::new();
    for (name, p) in &problems {
        let r = compare::compare_solvers(name, p, &solvers, repeat, &mut |r| say_solver_row(r))?;
        say_gaps(&r);
        rows.extend(r);
    }
    let files = linkopt::output::bench::files(&rows, None)?;
    linkopt::output::result_set::write_result_set(out, &files)?;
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
    let problems = linkopt::app::bench::select::speed_problems(&files, &mut |l| eprintln!("{l}"))?;
    let cases = linkopt::app::bench::select::scaling_cases(&scaling)?;
    let mut rows = Vec::new();
    say!("{}", console::bench_header());
    for (name, p) in &problems {
        let r = linkopt::app::bench::bench_problem(name, p, None, repeat)?;
        say!("{}", console::bench_row(&r));
        rows.push(r);
    }
    // Count by count in the order given, each count's problems together (the cases come
    // problem by problem).
    let per_problem = scaling.len();
    let by_count = (0..per_problem).flat_map(|k| cases.iter().skip(k).step_by(per_problem));
    for c in by_count {
        let reps = if c.n_elements <= 100 { repeat } else { 1 };
        let r = linkopt::app::bench::bench_problem(&c.name, &c.problem, None, reps)?;
        say!("{}", console::bench_row(&r));
        rows.push(r);
    }
    if let Some(t) = json {
        write_output(&t, linkopt::io::to_json(&rows).as_bytes())?;
    }
    Ok(Exit::Success)
}

fn arm(file: &Path, out: &Path) -> Result<Exit> {
    linkopt::output::result_set::check_target(out, file)?;
    arm_run(file, out, AnyProblem::from_path(file)?, Starts::default())
}

/// `linkopt arm` on the problem read from `file` (and `optimise` on an arm file).
/// A multi-start arm run's progress message.
fn starts_done(done: u64, count: usize) -> String {
    format!("optimising: {done}/{count} starts done")
}

/// `linkopt arm FILE`, and `linkopt optimise` of an arm file (from `starts`).
fn arm_run(file: &Path, out: &Path, problem: AnyProblem, starts: Starts) -> Result<Exit> {
    use linkopt::app::arm::{convergence, optimise_from, optimise_spatial_from, run, run_spatial};
    use linkopt::output::arm::{
        arm_files, convergence_csv, convergence_svg, design_csv, spatial_design_csv,
    };
    let name = file.display().to_string();
    let start = std::time::Instant::now();
    // Many configurations or payloads make an arm run long (1000 elbow angles: 50 s).
    let bar = progress(true, "{spinner} arm: {msg} ({elapsed})");
    bar.set_message("analysing the configurations");
    let mut observe = |it: &linkopt::optim::Iteration| {
        bar.set_message(format!(
            "optimising: iteration {}  {}",
            it.iteration,
            iteration_message(it)
        ));
    };
    // A single start reports its iterations, a multi-start the starts done.
    let begin_starts = || {
        if starts.count > 1 {
            bar.set_message(starts_done(0, starts.count));
        }
    };
    let on_done = || {
        bar.inc(1);
        bar.set_message(starts_done(bar.position(), starts.count));
    };
    let (files, result, elapsed, status) = match problem {
        AnyProblem::SpatialArm(problem) => {
            let result = run_spatial(&problem, &problem.arm)?;
            let elapsed = start.elapsed().as_secs_f64();
            let study = convergence(&problem)?;
            begin_starts();
            let design = optimise_spatial_from(&problem, starts, &mut observe, &on_done)?;
            bar.finish_and_clear();
            let view = problem.view();
            let mut files = arm_files(&view, &result, design.as_ref(), spatial_design_csv)?;
            if !study.is_empty() {
                files.push(("convergence.csv", convergence_csv(&study)?));
                files.push(("convergence.svg", convergence_svg(&view, &study)?));
            }
            if let Some(d) = &design {
                say!("{}", console::arm_design(&name, d));
            }
            (files, result, elapsed, design.map(|d| d.result.status))
        }
        AnyProblem::Arm(problem) => {
            let result = run(&problem)?;
            let elapsed = start.elapsed().as_secs_f64();
            begin_starts();
            let design = optimise_from(&problem, starts, &mut observe, &on_done)?;
            bar.finish_and_clear();
            let files = arm_files(&problem.view(), &result, design.as_ref(), design_csv)?;
            if let Some(d) = &design {
                say!("{}", console::arm_design(&name, d));
            }
            (files, result, elapsed, design.map(|d| d.result.status))
        }
        AnyProblem::Link(_) => bail!(
            "{name}: not an arm file: `linkopt arm` reads a file with an [arm] or \
             [spatial_arm] table"
        ),
    };
    let replacement = linkopt::output::arm::write_arm_files(out, &files, status)?;
    let converged = status.is_none_or(|s| s == linkopt::optim::Status::Converged);
    match (replacement, status) {
        (Replacement::KeptConverged, Some(s)) => {
            eprintln!(
                "{}",
                console::kept_converged("the arm's optimisation", s, out)
            )
        }
        _ => say_all(console::arm_run(&name, &result, elapsed, out)),
    }
    Ok(exit_of(replacement, converged))
}

/// `simulate` of an arm file: the files `linkopt arm` writes for the file without its
/// optimisation (frequencies.csv, frequencies.svg, summary.json, response.csv,
/// response.svg, damping.csv with dampers).
fn arm_simulate(file: &Path, out: &Path, any: &AnyProblem, quiet: bool) -> Result<Exit> {
    let start = std::time::Instant::now();
    let bar = progress(!quiet, "{spinner} arm: simulating ({elapsed})");
    let run = linkopt::app::arm::simulate(any)
        .map_err(|e| explain(e, "simulating", file))?
        .expect("an arm file");
    bar.finish_and_clear();
    let elapsed = start.elapsed().as_secs_f64();
    let files = linkopt::output::arm::simulation_files(any, &run)?;
    linkopt::output::arm::write_arm_files(out, &files, None)?;
    say_all(console::arm_run(
        &file.display().to_string(),
        &run,
        elapsed,
        out,
    ));
    Ok(Exit::Success)
}

fn simulate(file: &Path, design: Option<&Path>, out: &Path, quiet: bool) -> Result<Exit> {
    use linkopt::app::simulate::{check_memory, run_link, LinkRun};
    linkopt::output::result_set::check_target(out, file)?;
    if let Some(d) = design {
        linkopt::output::result_set::check_target(out, d)?;
    }
    let any = AnyProblem::from_path(file).map_err(|e| explain(e, "reading", file))?;
    if !matches!(any, AnyProblem::Link(_)) {
        if design.is_some() {
            bail!(
                "argument --design: reads a link's profile.csv; an arm's optimised motion is \
                 `linkopt arm FILE`'s optimised_response.csv"
            );
        }
        return arm_simulate(file, out, &any, quiet);
    }
    let AnyProblem::Link(problem) = any else {
        unreachable!("arm files were handled above")
    };
    let problem = prepared(file, *problem, None)?;
    if problem.simulation.is_none() && problem.frequency_response.is_none() {
        bail!(
            "{}: field `simulation`: missing: add a [simulation] section (duration_s and a \
             [simulation.torque] or [simulation.controller]) or a [frequency_response] section",
            file.display()
        );
    }
    let designed = design
        .map(|d| linkopt::app::sweep::link_with_profile(&problem.link, d))
        .transpose()?;
    let runs = 1 + usize::from(designed.is_some());
    check_memory(&problem, runs)?;
    let bar = progress(
        !quiet,
        "{spinner} simulating: {percent}% of the time steps ({elapsed})",
    );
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
    let (main, reference): (&LinkRun, Option<&LinkRun>) = match &run {
        Some(r) => (r, Some(&uniform)),
        None => (&uniform, None),
    };
    let design_name = design.map(|d| d.display().to_string());
    let files =
        linkopt::output::simulate::files(&problem, design_name.as_deref(), main, reference)?;
    linkopt::output::result_set::write_result_set(out, &files)?;
    let names: Vec<&str> = files.iter().map(|(n, _)| *n).collect();
    say_all(console::simulated(
        &file.display().to_string(),
        main,
        out,
        &names,
    ));
    Ok(Exit::Success)
}

fn pareto(file: &Path, out: &Path, shard: Option<String>, quiet: bool) -> Result<Exit> {
    use linkopt::app::pareto::ParetoStudy;
    use linkopt::output::pareto::{pareto_files, PARETO_FILES};
    let shard = shard_of(shard)?;
    linkopt::output::result_set::check_target(out, file)?;
    let problem = load(file, None)?;
    let study = ParetoStudy::of(&problem)?;
    shard.check_items(study.points, "points")?;
    let which: Vec<usize> = shard.range(study.points).map(|i| i + 1).collect();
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
    linkopt::output::result_set::write_result_set(out, &files)?;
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
    use linkopt::output::merge::{merge_pieces, Merged};
    if pieces.is_empty() {
        bail!("argument PIECES: give the outputs of the shards to merge");
    }
    if let Some(p) = pieces.iter().find(|p| linkopt::io::same_file(p, out)) {
        bail!(
            "argument --out {}: is one of the pieces ({})",
            out.display(),
            p.display()
        );
    }
    match merge_pieces(pieces)? {
        Merged::SweepCsv(csv) => {
            let inputs: Vec<&Path> = pieces.iter().map(PathBuf::as_path).collect();
            write_output(&target(out, "--out", &inputs)?, &csv)?;
            say!("merged {} sweep pieces → {}", pieces.len(), out.display());
        }
        Merged::ResultSet(files) => {
            linkopt::output::result_set::write_result_set(out, &files)?;
            say!("merged {} pieces → {}", pieces.len(), out.display());
        }
    }
    Ok(Exit::Success)
}
