//! The thesis' section 3.6 uniform link against its reference values.

mod common;
use common::*;
use linkopt::fem::*;
use linkopt::spec::Problem;

fn problem() -> Problem {
    Problem::from_path(std::path::Path::new("problems/thesis-3.6-uniform.toml")).unwrap()
}

#[test]
fn shipped_problem_reproduces_the_reference_values() {
    let p = problem();
    let reports = linkopt::app::analyse::analyse(&p).unwrap();
    assert_eq!(reports.len(), 3);
    let r0 = &reports[0];
    assert_eq!(r0.n_elements, 20);
    assert!((r0.mass_kg - 0.159632).abs() <= 5e-7, "{}", r0.mass_kg);
    assert!((r0.tip_deflection_m * 1e3 - 4.029239).abs() <= 5e-7);
    assert!((r0.beam_frequencies_hz[0] - 12.7391).abs() <= 5e-5);
    assert!((reports[1].beam_frequencies_hz[0] - 11.6242).abs() <= 5e-5);
    assert!((reports[2].beam_frequencies_hz[0] - 9.4664).abs() <= 5e-5);
    let sys = |i: usize| reports[i].system_frequencies_hz.as_ref().unwrap()[0];
    assert!((sys(0) - 36.2514).abs() <= 5e-5, "{}", sys(0));
    assert!((sys(2) - 31.5802).abs() <= 5e-5, "{}", sys(2));
    for r in &reports {
        assert_eq!(r.rigid_body_modes, 1);
        assert!((r.tip_deflection_m - r0.tip_deflection_m).abs() == 0.0);
        assert!((r.payload_mass_kg - r.payload_ratio * r0.mass_kg).abs() <= 1e-15);
    }
}

#[test]
fn exact_cantilever_frequencies_of_the_reference_link() {
    // The exact (continuum) f1..f4: 12.7391, 79.8345, 223.539, 438.047.
    let (_, modes) = modes_of(thesis_link(400), Support::Clamped, Payload::default(), 4);
    let f = modes.elastic_frequencies_hz();
    for (fi, printed) in f.iter().zip([12.7391, 79.8345, 223.539, 438.047]) {
        assert!(rel(*fi, printed) <= 5e-6, "{fi} vs {printed}");
    }
}

#[test]
fn thesis_frequencies_carry_a_constant_offset() {
    // The thesis prints 12.731 / 9.461 Hz (beam) and 36.227 / 31.559 Hz (system): all
    // 0.064 % below the exact values, as if E were 71.01 GPa.
    let p = problem();
    let reports = linkopt::app::analyse::analyse(&p).unwrap();
    let pairs = [
        (reports[0].beam_frequencies_hz[0], 12.731),
        (reports[2].beam_frequencies_hz[0], 9.461),
        (
            reports[0].system_frequencies_hz.as_ref().unwrap()[0],
            36.227,
        ),
        (
            reports[2].system_frequencies_hz.as_ref().unwrap()[0],
            31.559,
        ),
    ];
    for (ours, thesis) in pairs {
        let offset = 1.0 - thesis / ours;
        assert!(
            (offset - 6.4e-4).abs() <= 1.2e-4,
            "{ours} vs {thesis}: {offset}"
        );
    }
}

#[test]
fn elements_override_keeps_the_link() {
    let mut p = problem();
    p.remesh(40).unwrap();
    let r = linkopt::app::analyse::analyse(&p).unwrap();
    assert_eq!(r[0].n_elements, 40);
    assert!((r[0].mass_kg - 0.159632).abs() <= 5e-7);
    // Payload masses keep their values (they were fixed from the file's link).
    assert!((r[2].payload_mass_kg - 0.2 * 0.15963217671053134).abs() <= 1e-12);
}
