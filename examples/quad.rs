use linkopt::optim::*;
struct Q {
    a: Vec<Vec<f64>>,
    n: usize,
}
impl NlpProblem for Q {
    fn dimension(&self) -> usize {
        self.n
    }
    fn bounds(&self) -> (Vec<f64>, Vec<f64>) {
        (vec![-10.0; self.n], vec![10.0; self.n])
    }
    fn constraint_kinds(&self) -> Vec<ConstraintKind> {
        vec![ConstraintKind::Equality]
    }
    fn values(&mut self, x: &[f64]) -> linkopt::Result<Values> {
        let mut f = 0.0;
        for i in 0..self.n {
            for j in 0..self.n {
                f += 0.5 * x[i] * self.a[i][j] * x[j];
            }
            f -= x[i];
        }
        Ok(Values {
            objective: f,
            constraints: vec![x.iter().sum::<f64>() - 1.0],
        })
    }
    fn gradients(&mut self, x: &[f64]) -> linkopt::Result<Gradients> {
        let g: Vec<f64> = (0..self.n)
            .map(|i| (0..self.n).map(|j| self.a[i][j] * x[j]).sum::<f64>() - 1.0)
            .collect();
        Ok(Gradients {
            objective: g,
            jacobian: vec![vec![1.0; self.n]],
        })
    }
}
fn main() {
    let n = 20;
    let mut s = 12345u64;
    let mut r = || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    let m: Vec<Vec<f64>> = (0..n).map(|_| (0..n).map(|_| r()).collect()).collect();
    let a: Vec<Vec<f64>> = (0..n)
        .map(|i| {
            (0..n)
                .map(|j| {
                    (0..n).map(|k| m[i][k] * m[j][k]).sum::<f64>() + if i == j { 0.1 } else { 0.0 }
                })
                .collect()
        })
        .collect();
    let mut q = Q { a, n };
    let r = Sqp::default()
        .run(&mut q, &vec![0.0; n], &mut |it| {
            println!(
                "{} {:.12} kkt {:.2e} a {:.2}",
                it.iteration, it.objective, it.kkt_error, it.step_length
            )
        })
        .unwrap();
    println!("{:?} {}", r.status, r.effort.iterations);
}
