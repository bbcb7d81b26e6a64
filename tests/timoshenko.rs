//! The Timoshenko element: static tip deflection PL³/3EI + PL/(κGA), the approach to the
//! Euler-Bernoulli frequencies as the link gets slender, mesh convergence, and gradients.

mod common;
use common::scan_roots;
use linkopt::analysis::{solve_modes, solve_static, tip_force, ModalSettings};
use linkopt::fem::{BeamTheory, Link, Material, Model, Payload, Section, Support, System};

/// Seed 002's aluminium link of square section b = h = 20 mm, 1 m, with E, G and κ = 5/6.
fn square_link(n: usize, length: f64, theory: BeamTheory) -> Link {
    let material = Material {
        youngs_modulus_pa: 71.1e9,
        density_kg_m3: 2715.0,
        shear_modulus_pa: Some(26.2e9),
    };
    let mut link = Link::uniform(
        length,
        material,
        Section::Rectangular { width_m: 0.02 },
        n,
        0.02,
    )
    .unwrap();
    link.theory = theory;
    link
}

const KAPPA: f64 = 5.0 / 6.0;

fn timoshenko() -> BeamTheory {
    BeamTheory::Timoshenko {
        shear_coefficient: KAPPA,
    }
}

fn cantilever(link: Link) -> System {
    System::new(&Model::new(link, Support::Clamped, Payload::default()).unwrap()).unwrap()
}

#[test]
fn static_tip_deflection_adds_the_shear_term() {
    for (n, length) in [(1, 1.0), (10, 1.0), (40, 0.1)] {
        let link = square_link(n, length, timoshenko());
        let (e, g, a, i) = (71.1e9, 26.2e9, 0.02 * 0.02, 0.02f64.powi(4) / 12.0);
        let system = cantilever(link);
        let r = solve_static(&system, &tip_force(&system, 1.0)).unwrap();
        let exact = length.powi(3) / (3.0 * e * i) + length / (KAPPA * g * a);
        let rel = (r.tip_deflection_m - exact).abs() / exact;
        println!(
            "n = {n}, L = {length}: {} against {exact} ({rel:e})",
            r.tip_deflection_m
        );
        assert!(rel < 1e-12, "{rel:e}");
    }
}

#[test]
fn frequencies_tend_to_euler_bernoulli_as_the_link_gets_slender() {
    let mut previous = 0.0;
    for slenderness in [5.0, 10.0, 20.0, 50.0, 100.0, 1000.0] {
        let length = 0.02 * slenderness;
        let f = |theory| {
            let s = cantilever(square_link(40, length, theory));
            solve_modes(&s, 3, &ModalSettings::default())
                .unwrap()
                .elastic_frequencies_hz()
        };
        let (t, e) = (f(timoshenko()), f(BeamTheory::EulerBernoulli));
        let ratios: Vec<f64> = t.iter().zip(&e).map(|(a, b)| a / b).collect();
        println!("L/h = {slenderness}: f_T / f_EB = {ratios:?}");
        // Shear and rotary inertia lower every frequency, the higher modes more.
        assert!(ratios.iter().all(|r| *r < 1.0));
        assert!(ratios[0] > ratios[1] && ratios[1] > ratios[2]);
        assert!(ratios[0] > previous);
        previous = ratios[0];
    }
    assert!(1.0 - previous < 1e-5, "{previous}");
}

#[test]
fn thick_cantilever_frequencies_converge_with_the_mesh() {
    // L/h = 5: the first three frequencies settle as the mesh is refined, at second order
    // (measured: (f₁₀ − f₄₀)/(f₂₀ − f₄₀) = 5.0, which is (1 − 4⁻ᵖ)/(2⁻ᵖ − 4⁻ᵖ) for p = 2).
    let f = |n| {
        let s = cantilever(square_link(n, 0.1, timoshenko()));
        solve_modes(&s, 3, &ModalSettings::default())
            .unwrap()
            .elastic_frequencies_hz()
    };
    let (a, b, c) = (f(10), f(20), f(40));
    for k in 0..3 {
        let (e1, e2) = ((a[k] - c[k]).abs(), (b[k] - c[k]).abs());
        println!("mode {}: {} {} {} Hz", k + 1, a[k], b[k], c[k]);
        assert!(e2 < e1 / 4.5, "mode {}: {e1:e} {e2:e}", k + 1);
    }
}

#[test]
fn check_gradients_passes_on_a_thick_timoshenko_link() {
    let dir = std::env::temp_dir().join(format!("linkopt-timo-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("thick.toml");
    std::fs::write(
        &file,
        r#"
[link]
length_m = 0.2
elements = 10
beam = "timoshenko"
[link.material]
youngs_modulus_pa = 71.1e9
density_kg_m3 = 2710.0
shear_modulus_pa = 26.2e9
[link.section]
kind = "rectangular"
width_m = 0.02
height_m = 0.02
[hub]
inertia_kg_m2 = 0.003
radius_m = 0.015
"#,
    )
    .unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_linkopt"))
        .arg("check-gradients")
        .arg(&file)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(text.contains("beam_frequency_1_hz") && text.contains("tip_deflection_m"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn committed_timoshenko_analysis_is_what_the_code_produces() {
    // results/timoshenko-square-20mm-1m.json is `linkopt analyse FILE --json`.
    let mut p = linkopt::spec::Problem::from_path(std::path::Path::new(
        "problems/timoshenko-square-20mm-1m.toml",
    ))
    .unwrap();
    let fresh = linkopt::app::analyse::analyse(&p).unwrap();
    let saved: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string("results/timoshenko-square-20mm-1m.json").unwrap(),
    )
    .unwrap();
    let saved = saved.as_array().unwrap();
    assert_eq!(saved.len(), fresh.len());
    for (r, s) in fresh.iter().zip(saved) {
        let b: Vec<f64> = s["beam_frequencies_hz"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        for (a, b) in r.beam_frequencies_hz.iter().zip(&b) {
            assert!((a - b).abs() < 1e-9 * b, "{a} vs {b}");
        }
    }
    // Shear and rotary inertia lower every frequency of this L/h = 50 link.
    p.link.theory = BeamTheory::EulerBernoulli;
    let eb = linkopt::app::analyse::analyse(&p).unwrap();
    for (t, e) in fresh.iter().zip(&eb) {
        let pairs = t
            .beam_frequencies_hz
            .iter()
            .zip(&e.beam_frequencies_hz)
            .chain(
                t.system_frequencies_hz
                    .as_ref()
                    .unwrap()
                    .iter()
                    .zip(e.system_frequencies_hz.as_ref().unwrap()),
            );
        for (a, b) in pairs {
            println!("µ = {}: {a} Hz against {b} Hz ({})", t.payload_ratio, a / b);
            assert!(a < b);
        }
    }
}

/// Roots ω of the frequency equation of the uniform Timoshenko cantilever (Huang 1961,
/// "The effect of rotatory inertia and of shear deformation on the frequency and normal
/// mode equations of uniform beams with simple end conditions", J. Appl. Mech. 28,
/// 579–584), built here from the general solution below the cut-off frequency
/// √(κGA/ρI): w = C₁ cosh ax + C₂ sinh ax + C₃ cos bx + C₄ sin bx with a² and −b² the
/// roots s of κGA·EI s² + ω²(κGA ρI + ρA EI) s + ρAω²(ρIω² − κGA) = 0, and the rotation ψ
/// from κGA(w″ − ψ′) + ρAω² w = 0. Clamped at x = 0 (w = ψ = 0), free at x = L
/// (EIψ′ = 0, κGA(w′ − ψ) = 0).
fn timoshenko_cantilever_roots(length: f64, count: usize) -> Vec<f64> {
    let (e, g, rho) = (71.1e9, 26.2e9, 2715.0);
    let (area, inertia) = (0.02 * 0.02, 0.02f64.powi(4) / 12.0);
    let kga = KAPPA * g * area;
    let determinant = |omega: f64| -> f64 {
        let w2 = omega * omega;
        let qa = kga * e * inertia;
        let qb = w2 * (kga * rho * inertia + rho * area * e * inertia);
        let qc = rho * area * w2 * (rho * inertia * w2 - kga);
        let disc = (qb * qb - 4.0 * qa * qc).sqrt();
        let s1 = (-qb + disc) / (2.0 * qa);
        let s2 = (-qb - disc) / (2.0 * qa);
        let (a, b) = (s1.sqrt(), (-s2).sqrt());
        let r = rho * area * w2 / kga;
        let (alpha, beta) = ((a * a + r) / a, (r - b * b) / b);
        let (ch, sh, c, s) = (
            (a * length).cosh(),
            (a * length).sinh(),
            (b * length).cos(),
            (b * length).sin(),
        );
        let m = nalgebra::Matrix4::new(
            1.0,
            0.0,
            1.0,
            0.0,
            0.0,
            alpha,
            0.0,
            -beta,
            alpha * a * ch / ch,
            alpha * a * sh / ch,
            beta * b * c / ch,
            beta * b * s / ch,
            (a - alpha) * sh / ch,
            (a - alpha) * ch / ch,
            -(b + beta) * s / ch,
            (b + beta) * c / ch,
        );
        m.determinant()
    };
    let cutoff = (kga / (rho * inertia)).sqrt();
    scan_roots(determinant, 1.0, 2.0, cutoff, count)
}

#[test]
fn thick_cantilever_matches_the_timoshenko_frequency_equation() {
    // L/h = 5 and 10 of seed 002's 20 mm square aluminium section, κ = 5/6.
    for slenderness in [5.0, 10.0] {
        let length = 0.02 * slenderness;
        let exact = timoshenko_cantilever_roots(length, 3);
        assert_eq!(exact.len(), 3);
        let system = cantilever(square_link(400, length, timoshenko()));
        let modes = solve_modes(&system, 3, &ModalSettings::default()).unwrap();
        for (k, w) in exact.iter().enumerate() {
            let fe = modes.elastic_eigenvalues()[k].sqrt();
            let rel = (fe - w).abs() / w;
            println!(
                "L/h = {slenderness}, mode {}: FE {:.6} Hz, exact {:.6} Hz ({rel:.1e})",
                k + 1,
                fe / (2.0 * std::f64::consts::PI),
                w / (2.0 * std::f64::consts::PI)
            );
            // Second-order convergence in the element size (measured at 400 elements:
            // 3.2e-8, 9.0e-7, 4.9e-6 at L/h = 5; 8.6e-9, 3.0e-7, 2.1e-6 at L/h = 10).
            assert!(
                rel < 1e-5,
                "L/h = {slenderness}, mode {}: {fe} vs {w}",
                k + 1
            );
        }
    }
}

#[test]
fn timoshenko_stress_is_the_statically_determinate_moment() {
    // The end moments of a cantilever under a tip force are P(L − x) whatever the shear
    // flexibility: σ = P(L − x) c / I at every element end of a thick link.
    use linkopt::analysis::stress::{bending_stress, stress_scale};
    let (length, force) = (0.1, 50.0);
    let link = square_link(10, length, timoshenko());
    let system = cantilever(link.clone());
    let statics = solve_static(&system, &tip_force(&system, force)).unwrap();
    let s = bending_stress(
        &system,
        &statics,
        50.0,
        stress_scale(&link, force, 0.0),
        0.0,
    )
    .unwrap();
    let inertia = 0.02f64.powi(4) / 12.0;
    let exact_root = force * length * 0.01 / inertia;
    assert!(
        (s.maximum - exact_root).abs() < 1e-10 * exact_root,
        "{} vs {exact_root}",
        s.maximum
    );
    for (e, sigma) in s.element_maxima.iter().enumerate() {
        let exact = force * (length - e as f64 * length / 10.0) * 0.01 / inertia;
        assert!(
            (sigma - exact).abs() < 1e-9 * exact_root,
            "element {e}: {sigma} vs {exact}"
        );
    }
}
