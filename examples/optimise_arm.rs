//! A two-link arm built in code: two 1 m aluminium links of 20 mm square section welded
//! end to end on a clamped base, a 5 kg payload; both links' element heights optimised
//! for the highest lowest first frequency over four elbow angles at the arm's mass.
//!
//! `cargo run --release --example optimise_arm`

use linkopt::app::arm::optimise;
use linkopt::arm::design::DesignableArm;
use linkopt::arm::{Arm, ArmBase, ArmJoint};
use linkopt::fem::{Link, Material, Payload, Section};
use linkopt::spec::{ArmOptimise, ArmProblem};

fn main() -> linkopt::Result<()> {
    let aluminium = Material {
        youngs_modulus_pa: 71.1e9,
        density_kg_m3: 2715.0,
        shear_modulus_pa: None,
    };
    let square = Section::Rectangular { width_m: 0.02 };
    let link = Link::uniform(1.0, aluminium, square, 20, 0.02)?;
    let arm = Arm {
        base: ArmBase::Clamped,
        links: vec![link.clone(), link],
        joints: vec![ArmJoint::Rigid],
        payload: Payload {
            mass_kg: 5.0,
            ..Payload::default()
        },
    };
    let elbow = [0.0, 45.0, 90.0, 135.0];
    let configurations: Vec<Vec<f64>> = elbow.iter().map(|&a| vec![0.0, a]).collect();
    let problem = ArmProblem::new("two-link arm in code", arm)?
        .with_optimise(ArmOptimise::max_worst_f1(&configurations));
    let Some(design) = optimise(&problem)? else {
        unreachable!("the problem has an optimisation");
    };
    println!(
        "{}: {} after {} iterations",
        problem.title, design.result.status, design.result.effort.iterations
    );
    println!(
        "  worst f1 over elbow angles {elbow:?} deg: {:.4} -> {:.4} Hz ({:.3}x), mass {:.4} kg",
        design.reference_worst_f1_hz,
        design.worst_f1_hz,
        design.worst_f1_hz / design.reference_worst_f1_hz,
        design.arm.mass_kg()
    );
    for (i, link) in design.arm.links.iter().enumerate() {
        let heights: Vec<String> = link
            .design
            .iter()
            .map(|h| format!("{:.1}", h * 1e3))
            .collect();
        println!("  link {} heights (mm): {}", i + 1, heights.join(" "));
    }
    Ok(())
}
