use linkopt::optim::SqpSettings;
use linkopt::optimise::optimise_spec;
use linkopt::spec::Problem;
fn main() {
    let name = std::env::args().nth(1).unwrap();
    let k: usize = std::env::args().nth(2).unwrap().parse().unwrap();
    let problem =
        Problem::from_path(std::path::Path::new(&format!("problems/{name}.toml"))).unwrap();
    let (spec, _) = problem.design_problem().unwrap();
    let mut s = (7 + name.len() as u64) | 1;
    let mut next = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    let starts: Vec<Vec<f64>> = (0..10)
        .map(|_| {
            spec.reference
                .design
                .iter()
                .map(|d| d * (0.4 + 1.4 * next()))
                .collect()
        })
        .collect();
    let d = optimise_spec(
        &problem,
        spec.clone(),
        &starts[k],
        SqpSettings::default(),
        &mut |it| {
            eprintln!(
                "{:3} {:.12} v={:.1e} kkt={:.2e} a={:.4} pen={:.2} ev={}",
                it.iteration,
                it.objective,
                it.max_violation,
                it.kkt_error,
                it.step_length,
                it.penalty,
                it.evaluations
            )
        },
    )
    .unwrap();
    println!("{:?} {:?}", d.result.status, d.result.kkt);
}
