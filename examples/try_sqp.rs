use linkopt::design::*;
use linkopt::fem::*;
use linkopt::optim::*;
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let n: usize = args.get(1).map(|s| s.parse().unwrap()).unwrap_or(20);
    let which: usize = args.get(2).map(|s| s.parse().unwrap()).unwrap_or(0);
    let mu: f64 = args.get(3).map(|s| s.parse().unwrap()).unwrap_or(0.0);
    let factor: f64 = args.get(4).map(|s| s.parse().unwrap()).unwrap_or(1.0);
    let link = Link::uniform(
        0.75,
        Material::thesis_aluminium(),
        Section::SolidCircular,
        n,
        0.01,
    )
    .unwrap();
    let m = link.mass_kg();
    let goal = match which {
        0 => Goal::MaxFrequency {
            configuration: Configuration::Beam,
            mode: 1,
        },
        1 => Goal::MinTipDeflection,
        2 => Goal::MaxFrequency {
            configuration: Configuration::System,
            mode: 1,
        },
        3 => Goal::MaxFrequency {
            configuration: Configuration::Beam,
            mode: 2,
        },
        4 => Goal::MaxFrequency {
            configuration: Configuration::Beam,
            mode: 3,
        },
        _ => Goal::MaxBandwidth {
            configuration: Configuration::Beam,
            lower_mode: 1,
        },
    };
    let spec = DesignSpec {
        reference: link.clone(),
        hub: Some(Hub {
            inertia_kg_m2: 0.003,
            radius_m: 0.015,
        }),
        joint: None,
        payload: Payload {
            mass_kg: mu * m,
            ..Payload::default()
        },
        goal,
        mass_rule: if factor == 1.0 {
            MassRule::Equal
        } else {
            MassRule::AtMost
        },
        mass_factor: factor,
        tip_deflection_limit_m: None,
        tip_force_n: 1.0,
        lower_m: vec![0.002; n],
        upper_m: vec![0.03; n],
    };
    let mut p = LinkDesignProblem::new(spec).unwrap();
    let x0 = p.start_point(&vec![1.0; n]).unwrap();
    let t = std::time::Instant::now();
    let r = Sqp::default()
        .run(&mut p, &x0, &mut |it| {
            if std::env::var("V").is_ok() {
                println!(
                    "{:3} f={:.10} viol={:.2e} kkt={:.2e} a={:.3} {} qpit={} mu={:.2} ev={}",
                    it.iteration,
                    it.objective,
                    it.max_violation,
                    it.kkt_error,
                    it.step_length,
                    it.qp_status,
                    it.qp_iterations,
                    it.penalty,
                    it.evaluations
                );
            }
        })
        .unwrap();
    let dt = t.elapsed();
    println!("status {:?} obj {:.10} iters {} evals {} grads {} kkt {:?} viol {:.2e} time {:?} (eval {:.4}s qp {:.4}s)", r.status, r.objective, r.effort.iterations, r.effort.evaluations, r.effort.gradient_evaluations, r.kkt, r.max_violation, dt, r.effort.evaluation_time_s, r.effort.qp_time_s);
    let d = p.design_of(&r.x[..n]).unwrap();
    let l = link.with_design(d.clone()).unwrap();
    println!(
        "mass {:.9} (M {:.9}) d/d0: {:?}",
        l.mass_kg(),
        m,
        d.iter()
            .map(|x| (x / 0.01 * 1000.0).round() / 1000.0)
            .collect::<Vec<_>>()
    );
}
