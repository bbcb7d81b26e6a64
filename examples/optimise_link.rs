//! The thesis' Prob-II built in code: a 0.75 m aluminium link of 20 elements on a hub,
//! its diameters optimised for the highest first beam frequency at the uniform link's
//! mass, each within 0.2 … 3 times 10 mm.
//!
//! `cargo run --release --example optimise_link`

use linkopt::app::optimise::optimise;
use linkopt::spec::{
    ConfigurationKind, HubSpec, LinkSpec, MassKind, MaterialSpec, ObjectiveKind, OptimiseSpec,
    ProblemFile,
};

fn main() -> linkopt::Result<()> {
    let mut file = ProblemFile::new(LinkSpec::solid_circular(
        0.75,
        20,
        0.010,
        MaterialSpec::new(71.1e9, 2710.0),
    ));
    file.hub = Some(HubSpec {
        inertia_kg_m2: 0.003,
        radius_m: 0.015,
    });
    file.optimise = Some(OptimiseSpec {
        objective: Some(ObjectiveKind::MaxFrequency),
        configuration: Some(ConfigurationKind::Beam),
        mode: Some(1),
        mass: Some(MassKind::Equal),
        mass_factor: Some(1.0),
        lower_bound_ratio: Some(0.2),
        upper_bound_ratio: Some(3.0),
        ..OptimiseSpec::default()
    });
    let problem = file.into_problem("prob-II in code")?;
    let design = optimise(&problem, None, &mut |_| {})?;
    let summary = design.summary(&problem);
    println!(
        "{}: {} after {} iterations",
        problem.display_title(),
        summary.status,
        summary.iterations
    );
    println!(
        "  {} = {:.4} Hz ({:.4}× the uniform link's {:.4} Hz), mass {:.6} kg",
        summary.objective_name,
        summary.objective,
        summary.objective_ratio,
        summary.uniform_objective,
        summary.mass_kg
    );
    println!("  element diameters (mm), root to tip:");
    for (e, d) in summary.design_m.iter().enumerate() {
        println!("  {:>3} {:8.4}", e + 1, d * 1e3);
    }
    Ok(())
}
