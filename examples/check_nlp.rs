use linkopt::optim::NlpProblem;
use linkopt::spec::Problem;
fn main() {
    let f = std::env::args().nth(1).unwrap();
    let p = Problem::from_path(std::path::Path::new(&f)).unwrap();
    let (spec, start) = p.design_problem().unwrap();
    let mut nlp = linkopt::design::LinkDesignProblem::new(spec).unwrap();
    let n = start.len();
    let mut v: Vec<f64> = nlp.ratios_of(&start);
    for (i, x) in v.iter_mut().enumerate() {
        *x *= 1.0 + 0.3 * ((i as f64 * 1.7).sin());
    }
    let mut x = nlp.start_point(&v).unwrap();
    let m = x.len();
    for i in n..m {
        x[i] *= 0.97;
    }
    let vals = nlp.values(&x).unwrap();
    let g = nlp.gradients(&x).unwrap();
    let nc = vals.constraints.len();
    for q in 0..=nc {
        let an: Vec<f64> = if q == 0 {
            g.objective.clone()
        } else {
            g.jacobian[q - 1].clone()
        };
        let mut worst: f64 = 0.0;
        let mut norm: f64 = 0.0;
        for i in 0..m {
            let h = 1e-6 * x[i].abs().max(1e-3);
            let mut xp = x.clone();
            xp[i] += h;
            let mut xm = x.clone();
            xm[i] -= h;
            let vp = nlp.values(&xp).unwrap();
            let vm = nlp.values(&xm).unwrap();
            let (fp, fm) = if q == 0 {
                (vp.objective, vm.objective)
            } else {
                (vp.constraints[q - 1], vm.constraints[q - 1])
            };
            let fd = (fp - fm) / (2.0 * h);
            worst = worst.max((fd - an[i]).abs());
            norm += an[i] * an[i];
        }
        println!(
            "function {q}: worst abs err {:.3e}, |g| {:.3e}",
            worst,
            norm.sqrt()
        );
    }
}
