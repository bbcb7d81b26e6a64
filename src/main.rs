//! The `linkopt` command line.

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use linkopt::spec::Problem;
use std::path::PathBuf;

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
}

fn main() {
    if let Err(e) = run() {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}

fn run() -> Result<()> {
    let cli = Cli::parse();
    match cli.command {
        Command::Analyse {
            file,
            json,
            elements,
        } => {
            let mut problem = Problem::from_path(&file)?;
            if let Some(n) = elements {
                problem.remesh(n)?;
            }
            let reports = linkopt::report::analyse(&problem)
                .with_context(|| format!("analysing {}", file.display()))?;
            print!("{}", linkopt::report::format_table(&problem, &reports));
            if let Some(path) = json {
                linkopt::io::write_atomic(&path, linkopt::io::to_json(&reports).as_bytes())?;
                println!("wrote {}", path.display());
            }
        }
    }
    Ok(())
}
