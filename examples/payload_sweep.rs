//! A link read from a shipped problem file, analysed over a range of payload ratios: the
//! first beam and system frequencies against µ = payload mass / link mass (the thesis'
//! Fig. 3.28).
//!
//! `cargo run --release --example payload_sweep`

use linkopt::app::sweep::{ratio_range, sweep};
use linkopt::spec::Problem;
use std::path::Path;

fn main() -> linkopt::Result<()> {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/thesis-3.6-uniform.toml");
    let problem = Problem::from_path(&file)?;
    let ratios = ratio_range(0.0, 0.5, 0.1)?;
    let reports = sweep(&problem, &problem.link, &ratios)?;
    println!("{:>6} {:>14} {:>16}", "µ", "beam f1 (Hz)", "system f1 (Hz)");
    for r in &reports {
        let system = r
            .system_frequencies_hz
            .as_ref()
            .map_or("-".to_string(), |f| format!("{:.4}", f[0]));
        println!(
            "{:>6.2} {:>14.4} {:>16}",
            r.payload_ratio, r.beam_frequencies_hz[0], system
        );
    }
    Ok(())
}
