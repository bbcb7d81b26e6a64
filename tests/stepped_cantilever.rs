//! Two design variables per element (a rectangle's height and width) and the stepped
//! cantilever of Vanderplaats (Numerical Optimization Techniques for Engineering Design,
//! 1984): N segments of a 500 cm cantilever under a 50 kN tip load, E = 2e7 N/cm², stress
//! ≤ 14 000 N/cm² per segment, tip deflection ≤ 2.5 cm, h ≤ 20 b, b ≥ 1 cm, h ≥ 5 cm.
//!
//! The finite-element model is checked against the closed-form segment recursion of the
//! problem's usual statement, and the optimum against an independent solve of that
//! closed-form program (variables b, h directly) by linkopt's SQP and by SLSQP.

use linkopt::optim::adapters::Slsqp;
use linkopt::optim::{
    ConstraintKind, Gradients, NlpProblem, Optimizer, Sqp, SqpSettings, Status, Values,
};
use linkopt::spec::Problem;
use linkopt::study::StudyProblem;
use std::path::Path;

/// The closed-form problem in cm and N (Vanderplaats' units), x = (b, h).
struct ClosedForm {
    n: usize,
}

const P: f64 = 5e4;
const E: f64 = 2e7;
const LENGTH: f64 = 500.0;
const SIGMA: f64 = 14e3;
const TIP: f64 = 2.5;

impl ClosedForm {
    fn segment(&self) -> f64 {
        LENGTH / self.n as f64
    }

    /// Root-end bending stress of every segment and the tip deflection (the recursion of
    /// slope and deflection over prismatic segments under the tip load).
    fn responses(&self, x: &[f64]) -> (Vec<f64>, f64) {
        let (n, s) = (self.n, self.segment());
        let mut stress = Vec::with_capacity(n);
        let (mut y, mut slope) = (0.0, 0.0);
        for i in 0..n {
            let (b, h) = (x[i], x[n + i]);
            let inertia = b * h.powi(3) / 12.0;
            let moment = P * (LENGTH - i as f64 * s);
            stress.push(moment * h / (2.0 * inertia));
            // Over the segment the moment falls from P(L − x_i) to P(L − x_i − s).
            let rest = LENGTH - (i + 1) as f64 * s;
            y += slope * s + P * s * s / (2.0 * E * inertia) * (rest + 2.0 * s / 3.0);
            slope += P * s / (E * inertia) * (rest + s / 2.0);
        }
        (stress, y)
    }
}

impl NlpProblem for ClosedForm {
    fn dimension(&self) -> usize {
        2 * self.n
    }
    fn bounds(&self) -> (Vec<f64>, Vec<f64>) {
        let mut lo = vec![1.0; self.n];
        lo.extend(vec![5.0; self.n]);
        (lo, vec![1e3; 2 * self.n])
    }
    fn constraint_kinds(&self) -> Vec<ConstraintKind> {
        vec![ConstraintKind::Inequality; 2 * self.n + 1]
    }
    fn values(&mut self, x: &[f64]) -> linkopt::Result<Values> {
        let n = self.n;
        let (stress, y) = self.responses(x);
        let mut c: Vec<f64> = stress.iter().map(|s| s / SIGMA - 1.0).collect();
        c.extend((0..n).map(|i| (x[n + i] - 20.0 * x[i]) / 20.0));
        c.push(y / TIP - 1.0);
        let volume: f64 = (0..n).map(|i| self.segment() * x[i] * x[n + i]).sum();
        Ok(Values {
            objective: volume / 1e5,
            constraints: c,
        })
    }
    fn gradients(&mut self, x: &[f64]) -> linkopt::Result<Gradients> {
        // Central differences: the closed form is smooth and cheap, and keeping it free
        // of hand-derived derivatives keeps it independent of the code under test.
        let m = 2 * self.n + 1;
        let mut objective = vec![0.0; x.len()];
        let mut jacobian = vec![vec![0.0; x.len()]; m];
        let mut xp = x.to_vec();
        for j in 0..x.len() {
            let h = 1e-6 * x[j];
            xp[j] = x[j] + h;
            let plus = self.values(&xp)?;
            xp[j] = x[j] - h;
            let minus = self.values(&xp)?;
            xp[j] = x[j];
            objective[j] = (plus.objective - minus.objective) / (2.0 * h);
            for i in 0..m {
                jacobian[i][j] = (plus.constraints[i] - minus.constraints[i]) / (2.0 * h);
            }
        }
        Ok(Gradients {
            objective,
            jacobian,
        })
    }
}

fn problem(n: usize) -> Problem {
    Problem::from_path(Path::new(&format!("problems/stepped-cantilever-{n}.toml"))).unwrap()
}

fn committed(n: usize) -> serde_json::Value {
    let text =
        std::fs::read_to_string(format!("results/stepped-cantilever-{n}/summary.json")).unwrap();
    serde_json::from_str(&text).unwrap()
}

fn floats(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|a| a.as_f64().unwrap())
        .collect()
}

#[test]
fn the_model_equals_the_closed_form_segments() {
    // At the committed optimum (b, h in m): FE stresses and tip deflection against the
    // closed-form recursion in cm.
    for n in [5, 10, 50] {
        let s = committed(n);
        let heights = floats(&s["design_m"]);
        let widths = floats(&s["widths_m"]);
        let mut x: Vec<f64> = widths.iter().map(|b| b * 100.0).collect();
        x.extend(heights.iter().map(|h| h * 100.0));
        let (stress, tip) = ClosedForm { n }.responses(&x);
        let p = problem(n);
        let link = p
            .link
            .with_design(heights.clone())
            .unwrap()
            .with_widths(Some(widths.clone()))
            .unwrap();
        let report =
            linkopt::app::analyse::analyse_link(&p, &link, 0.0, Default::default()).unwrap();
        let fe_tip = report.tip_deflection_m * 100.0;
        assert!(
            ((fe_tip - tip) / tip).abs() < 1e-10,
            "{n}: {fe_tip} vs {tip}"
        );
        // Stress in N/cm² = Pa / 1e4; the FE maximum is the root of segment 1.
        let fe_max = report.max_bending_stress_pa.unwrap() / 1e4;
        let closed_max = stress.iter().cloned().fold(0.0, f64::max);
        assert!(
            ((fe_max - closed_max) / closed_max).abs() < 1e-10,
            "{n}: {fe_max} vs {closed_max}"
        );
        // The optimum meets its limits: the deflection, h = 20 b, and the stress where h/b
        // is not binding.
        assert!(tip <= TIP * (1.0 + 1e-9), "{n}: tip {tip}");
        for i in 0..n {
            assert!(
                stress[i] <= SIGMA * (1.0 + 1e-9),
                "{n}: segment {i} stress {}",
                stress[i]
            );
            assert!(
                x[n + i] <= 20.0 * x[i] * (1.0 + 1e-9),
                "{n}: segment {i} h/b"
            );
        }
    }
}

#[test]
fn the_optimum_equals_an_independent_solve_of_the_closed_form_program() {
    for n in [5, 10] {
        let volume_cm3 = committed(n)["objective"].as_f64().unwrap() * 1e6;
        let mut x0 = vec![5.0; n];
        x0.extend(vec![40.0; n]);
        let sqp = Sqp::new(SqpSettings::default())
            .minimise(&mut ClosedForm { n }, &x0, &mut |_| {})
            .unwrap();
        assert_eq!(sqp.status, Status::Converged, "{n}");
        let slsqp = Slsqp::default()
            .minimise(&mut ClosedForm { n }, &x0, &mut |_| {})
            .unwrap();
        for (name, v) in [
            ("sqp", sqp.objective * 1e5),
            ("slsqp", slsqp.objective * 1e5),
        ] {
            assert!(
                ((v - volume_cm3) / volume_cm3).abs() < 1e-6,
                "{n} segments, {name}: {v} vs linkopt's {volume_cm3} cm³"
            );
        }
    }
}

#[test]
fn program_gradients_in_heights_and_widths_match_central_differences() {
    program_gradients_match(problem(5));
}

#[test]
fn program_gradients_in_diameters_and_wall_ratios_match_central_differences() {
    program_gradients_match(
        Problem::from_path(Path::new("problems/tube-max-f1-diameter-and-wall.toml")).unwrap(),
    );
}

/// The program's objective and constraint gradients in (v, w) against central
/// differences of its values, away from the start's symmetry.
fn program_gradients_match(p: Problem) {
    let (formulation, start) = p.design_problem().unwrap();
    let mut nlp = StudyProblem::new(formulation).unwrap();
    let mut x = nlp.start_point(&nlp.ratios_of(&start)).unwrap();
    // Away from the start's symmetry: heights and widths of every element differ.
    for (i, v) in x.iter_mut().enumerate() {
        *v *= 1.0 + 0.07 * ((i * 7 % 5) as f64 - 2.0) / 2.0;
    }
    let g = nlp.gradients(&x).unwrap();
    let base = nlp.values(&x).unwrap();
    let m = base.constraints.len();
    let mut worst: f64 = 0.0;
    for j in 0..x.len() {
        let h = 1e-6 * x[j];
        let mut xp = x.clone();
        xp[j] += h;
        let plus = nlp.values(&xp).unwrap();
        xp[j] -= 2.0 * h;
        let minus = nlp.values(&xp).unwrap();
        let fd = (plus.objective - minus.objective) / (2.0 * h);
        worst = worst.max((fd - g.objective[j]).abs() / g.objective[j].abs().max(1e-3));
        for i in 0..m {
            let fd = (plus.constraints[i] - minus.constraints[i]) / (2.0 * h);
            let an = g.jacobian[i][j];
            let scale = g.jacobian[i].iter().fold(0.0_f64, |a, v| a.max(v.abs()));
            assert!(
                (fd - an).abs() <= 1e-6 * scale.max(1e-12),
                "row {i}, variable {j}: analytic {an} vs differences {fd}"
            );
        }
    }
    assert!(worst < 1e-6, "{worst}");
}

#[test]
fn the_tube_optimum_thins_its_walls_where_the_diameter_is_at_its_bound() {
    let text =
        std::fs::read_to_string("results/tube-max-f1-diameter-and-wall/summary.json").unwrap();
    let s: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(s["status"], "converged");
    let d = floats(&s["design_m"]);
    let r = floats(&s["wall_thickness_ratios"]);
    // The root carries the bending: diameter at its upper bound (3 × 12 mm), walls thin.
    assert!(
        (d[0] - 0.036).abs() < 1e-9 && r[0] < 0.1,
        "{} {}",
        d[0],
        r[0]
    );
    assert!(s["objective_ratio"].as_f64().unwrap() > 5.0);
    // Mass = M exactly (linear in the area ratios).
    let m = s["mass_kg"].as_f64().unwrap();
    let budget = s["mass_budget_kg"].as_f64().unwrap();
    assert!((m - budget).abs() < 1e-12 * budget, "{m} vs {budget}");
}

#[test]
fn width_variables_refuse_what_they_cannot_do() {
    let text = std::fs::read_to_string("problems/stepped-cantilever-5.toml").unwrap();
    for (from, to, field) in [
        ("kind = \"rectangular\"\nwidth_m = 0.05\nheight_m = 0.40", "kind = \"solid-circular\"\ndiameter_m = 0.4", "optimise.variables"),
        ("width_upper_bound_m = 1.0\n", "", "optimise.width_lower_bound_m"),
        ("width_lower_bound_m = 0.01", "width_lower_bound_m = 2.0", "optimise.width_lower_bound_m"),
        ("max_height_to_width = 20.0", "max_height_to_width = -1.0", "optimise.max_height_to_width"),
        ("variables = \"height-and-width\"\n", "", "optimise.width_lower_bound_m"),
        (
            "variables = \"height-and-width\"",
            "variables = \"diameter-and-wall-ratio\"",
            "optimise.width_lower_bound_m",
        ),
        ("per_element = true", "per_element = true\nrelative = false\ncases = [1]\n[[optimise.constraints]]\nresponse = \"tip_deflection_m\"\nat_most = 1.0\nper_element = true", "per_element"),
    ] {
        assert!(text.contains(from), "{from}");
        let p = Problem::from_toml(&text.replace(from, to), "bad.toml").unwrap();
        let msg = p.design_problem().unwrap_err().to_string();
        assert!(msg.starts_with("bad.toml") && msg.contains(field), "{field}: {msg}");
    }
}

#[test]
fn check_gradients_covers_heights_widths_and_element_stresses() {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_linkopt"))
        .args(["check-gradients", "problems/stepped-cantilever-10.toml"])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{text}");
    for quantity in [
        "tip_deflection_m (second sizes)",
        "element_1_bending_stress_pa (second sizes)",
        "element_10_bending_stress_pa",
        "mass_kg (second sizes)",
    ] {
        assert!(text.contains(quantity), "{quantity} missing:\n{text}");
    }
}

#[test]
fn volumes_fall_towards_the_fully_stressed_limit_as_segments_are_added() {
    // With h = 20 b and every segment at the stress limit, b³ = 6 M/(400 σ): the volume of
    // such a design is a lower bound only where the deflection limit is slack; here the
    // deflection binds, so every optimum lies above it and falls as N grows.
    let v: Vec<f64> = [5, 10, 50]
        .iter()
        .map(|&n| committed(n)["objective"].as_f64().unwrap() * 1e6)
        .collect();
    assert!(v[0] > v[1] && v[1] > v[2], "{v:?}");
    for (&n, &vol) in [5usize, 10, 50].iter().zip(&v) {
        let s = LENGTH / n as f64;
        let stressed: f64 = (0..n)
            .map(|i| {
                let m = P * (LENGTH - i as f64 * s);
                let b = (6.0 * m / (400.0 * SIGMA)).cbrt();
                s * 20.0 * b * b
            })
            .sum();
        assert!(vol > stressed, "{n}: {vol} vs fully stressed {stressed}");
    }
}
