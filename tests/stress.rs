//! The bending-stress response: its value against the closed form of a uniform cantilever,
//! and a stress-limited minimum-mass design against the fully stressed beam.

use linkopt::analysis::stress::{bending_stress, stress_scale};
use linkopt::analysis::{solve_static, tip_force};
use linkopt::fem::{Link, Material, Model, Payload, Section, Support, System};
use linkopt::spec::Problem;
use std::path::Path;

#[test]
fn uniform_cantilever_root_stress_is_32_p_l_over_pi_d3() {
    let (p, l, d) = (50.0, 0.75, 0.01);
    let link = Link::uniform(
        l,
        Material::thesis_aluminium(),
        Section::SolidCircular,
        20,
        d,
    )
    .unwrap();
    let system =
        System::new(&Model::new(link.clone(), Support::Clamped, Payload::default()).unwrap())
            .unwrap();
    let statics = solve_static(&system, &tip_force(&system, p)).unwrap();
    let exact = 32.0 * p * l / (std::f64::consts::PI * d.powi(3));
    let sigma_ref = stress_scale(&link, p);
    assert!((sigma_ref - exact).abs() < 1e-12 * exact);
    for rho in [50.0, 500.0, 5000.0] {
        let s = bending_stress(&system, &statics, rho, sigma_ref).unwrap();
        assert!(
            (s.maximum - exact).abs() < 1e-9 * exact,
            "{} vs {exact}",
            s.maximum
        );
        // KS bounds the maximum from above, within σ_ref ln(4n) / ρ.
        assert!(s.value >= s.maximum && s.value - s.maximum <= sigma_ref * 80f64.ln() / rho);
    }
}

#[test]
fn stress_limited_minimum_mass_is_the_fully_stressed_beam() {
    let p = Problem::from_path(Path::new("problems/min-mass-stress-limit.toml")).unwrap();
    let r = linkopt::bench::solve(&p).unwrap();
    assert_eq!(r.status, linkopt::optim::Status::Converged);
    let (spec, _) = p.design_problem().unwrap();
    let nlp = linkopt::study::StudyProblem::new(spec).unwrap();
    let design = nlp.design_of(&r.x).unwrap();
    let link = p.link.with_design(design.clone()).unwrap();
    let system =
        System::new(&Model::new(link.clone(), Support::Clamped, Payload::default()).unwrap())
            .unwrap();
    let statics = solve_static(&system, &tip_force(&system, 50.0)).unwrap();
    let s = bending_stress(&system, &statics, 500.0, stress_scale(&p.link, 50.0)).unwrap();
    // The KS constraint holds, and costs at most its smoothing bound (3.3 MPa).
    assert!(s.value <= 140e6 * (1.0 + 1e-9));
    assert!(s.maximum > 140e6 - 3.3e6, "{}", s.maximum);
    // Every element's root end at the achieved largest stress: d³ = 32 P (L − x) / (π σ).
    let x = link.node_positions_m();
    let mut worst: f64 = 0.0;
    for (e, d) in design.iter().enumerate() {
        let fully = (32.0 * 50.0 * (0.75 - x[e]) / (std::f64::consts::PI * s.maximum)).cbrt();
        worst = worst.max((d - fully).abs() / fully);
    }
    println!(
        "largest stress {} MPa (KS {}), worst diameter offset {worst:e}",
        s.maximum / 1e6,
        s.value / 1e6
    );
    assert!(worst < 5e-3, "{worst:e}");
}
