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
    let sigma_ref = stress_scale(&link, p, 0.0);
    assert!((sigma_ref - exact).abs() < 1e-12 * exact);
    for rho in [50.0, 500.0, 5000.0] {
        let s = bending_stress(&system, &statics, rho, sigma_ref, 0.0).unwrap();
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
    let r = linkopt::app::bench::solve(&p).unwrap();
    assert_eq!(r.status, linkopt::optim::Status::Converged);
    let (spec, _) = p.design_problem().unwrap();
    let nlp = linkopt::study::StudyProblem::new(spec).unwrap();
    let design = nlp.design_of(&r.x).unwrap();
    let link = p.link.with_design(design.clone()).unwrap();
    let system =
        System::new(&Model::new(link.clone(), Support::Clamped, Payload::default()).unwrap())
            .unwrap();
    let statics = solve_static(&system, &tip_force(&system, 50.0)).unwrap();
    let s = bending_stress(
        &system,
        &statics,
        500.0,
        stress_scale(&p.link, 50.0, 0.0),
        0.0,
    )
    .unwrap();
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

#[test]
fn self_weight_and_payload_weight_match_the_cantilever_formulas() {
    // A uniform cantilever under its own weight q = ρAg: tip deflection qL⁴/(8EI) (the
    // consistent loads make the nodal values exact) and root moment qL²/2; a payload m at
    // the tip adds mgL³/(3EI) and mgL.
    let (l, d, g, m) = (1.0, 0.02, 9.81, 5.0);
    let link = Link::uniform(
        l,
        Material::thesis_aluminium(),
        Section::SolidCircular,
        200,
        d,
    )
    .unwrap();
    let p = link.element_properties(0);
    let (ei, q) = (
        p.youngs_modulus_pa * p.section.inertia_m4,
        p.density_kg_m3 * p.section.area_m2 * g,
    );
    let payload = Payload {
        mass_kg: m,
        ..Payload::default()
    };
    let system =
        System::new(&Model::new(link.clone(), Support::Clamped, payload).unwrap()).unwrap();
    for (weight, label) in [(0.0, "self weight"), (m, "self weight and payload")] {
        let load = linkopt::analysis::static_load(
            &system,
            0.0,
            g,
            &Payload {
                mass_kg: weight,
                ..Payload::default()
            },
        );
        let statics = solve_static(&system, &load).unwrap();
        let w = weight * g;
        let tip = q * l.powi(4) / (8.0 * ei) + w * l.powi(3) / (3.0 * ei);
        assert!(
            (statics.tip_deflection_m - tip).abs() < 1e-11 * tip,
            "{label}: {} vs {tip}",
            statics.tip_deflection_m
        );
        let root_moment = q * l * l / 2.0 + w * l;
        let exact = root_moment * 0.5 * d / p.section.inertia_m4;
        let s = bending_stress(&system, &statics, 50.0, stress_scale(&link, 0.0, g), g).unwrap();
        // End moments from the element's end forces are exact at the nodes (the curvature
        // of the interpolation would be q h²/12 off).
        assert!(
            (s.maximum - exact).abs() <= 1e-10 * exact,
            "{label}: {} vs {exact}",
            s.maximum
        );
    }
}

#[test]
fn gradients_under_weight_match_central_differences() {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_linkopt"))
        .args([
            "check-gradients",
            "problems/min-mass-stress-limit-self-weight.toml",
        ])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{text}");
    for q in [
        "tip_deflection_m",
        "compliance_j",
        "bending_stress_pa",
        "element_1_bending_stress_pa",
    ] {
        assert!(text.contains(q), "{q}: {text}");
    }
}

#[test]
fn the_weight_limited_design_is_fully_stressed() {
    // results/min-mass-stress-limit-self-weight: every element above the lower bound
    // carries 140 MPa at its root end under its own weight and the 5 kg payload's.
    let text =
        std::fs::read_to_string("results/min-mass-stress-limit-self-weight/summary.json").unwrap();
    let s: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(s["status"], "converged");
    let design: Vec<f64> = s["design_m"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let problem =
        Problem::from_path(Path::new("problems/min-mass-stress-limit-self-weight.toml")).unwrap();
    let link = problem.link.with_design(design.clone()).unwrap();
    let payload = Payload {
        mass_kg: s["cases"][0]["payload_mass_kg"].as_f64().unwrap(),
        ..Payload::default()
    };
    assert!((payload.mass_kg - 5.0).abs() < 1e-4, "{}", payload.mass_kg);
    let system =
        System::new(&Model::new(link.clone(), Support::Clamped, payload).unwrap()).unwrap();
    let load = linkopt::analysis::static_load(&system, 0.0, 9.81, &payload);
    let statics = solve_static(&system, &load).unwrap();
    let stress = bending_stress(&system, &statics, 50.0, 1e8, 9.81).unwrap();
    for (e, sigma) in stress.element_maxima.iter().enumerate() {
        assert!((sigma - 140e6).abs() < 1e-6 * 140e6, "element {e}: {sigma}");
    }
    // Near the tip the payload dominates: d³ ≈ 32 m g (L − x) / (π σ) at the last element's
    // root (its own weight adds a little).
    let d3 = 32.0 * 5.0 * 9.81 * 0.05 / (std::f64::consts::PI * 140e6);
    let last = design[design.len() - 1];
    assert!(last.powi(3) > d3 && last.powi(3) < 1.01 * d3, "{last}");
}
