use linkopt::analysis::*;
use linkopt::fem::*;
fn main() {
    let f = std::env::args().nth(1).unwrap();
    let s: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(f).unwrap()).unwrap();
    let d: Vec<f64> = s["design_m"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let n = d.len();
    let mut link = Link::uniform(
        0.75,
        Material::thesis_aluminium(),
        Section::SolidCircular,
        n,
        0.01,
    )
    .unwrap();
    link.design = d;
    let m = link.mass_kg();
    let sys = System::new(
        &Model::new(
            link,
            Support::Clamped,
            Payload {
                mass_kg: 0.05 * m,
                ..Default::default()
            },
        )
        .unwrap(),
    )
    .unwrap();
    for tol in [1e-8, 1e-10, 1e-11, 1e-12] {
        let t = std::time::Instant::now();
        let r = solve_modes(
            &sys,
            4,
            &ModalSettings {
                tolerance: tol,
                max_iterations: 1000,
            },
        );
        match r {
            Ok(m) => println!(
                "tol {tol:e}: it {} f {:?} {:?}",
                m.iterations,
                m.elastic_frequencies_hz(),
                t.elapsed()
            ),
            Err(e) => println!("tol {tol:e}: {e}"),
        }
    }
}
