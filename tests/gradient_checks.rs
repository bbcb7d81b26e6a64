//! `check-gradients` on every kind of shipped file at strongly graded designs: the
//! reference differences resolve what the analytic gradients give, and a wrong gradient
//! still fails.

use linkopt::optim::{ConstraintKind, Gradients, NlpProblem, Values};
use std::process::{Command, Output};

fn check(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_linkopt"))
        .arg("check-gradients")
        .args(args)
        .output()
        .unwrap()
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

#[test]
fn graded_designs_pass_with_the_reference_step_they_need() {
    for file in [
        "problems/sprung-link-min-tip-deflection.toml",
        "problems/thesis-3.6-sine-torque.toml",
    ] {
        let o = check(&[file, "--seed", "2", "--spread", "0.9"]);
        let out = stdout(&o);
        assert_eq!(
            o.status.code(),
            Some(0),
            "{file}: {out}{}",
            String::from_utf8_lossy(&o.stderr)
        );
        // The step 1e-6 (1e-4 for the simulation) was not enough here, and the table says
        // which step resolved the value's rounding.
        assert!(out.contains("differences at step"), "{file}: {out}");
    }
}

#[test]
fn arm_files_have_their_design_programs_checked() {
    for file in [
        "problems/two-link-arm-deflection-limit.toml",
        "problems/rrr-spatial-arm.toml",
        "problems/spatial-two-link-arm-stress-limit.toml",
    ] {
        let o = check(&[file, "--spread", "0.5"]);
        let out = stdout(&o);
        assert_eq!(o.status.code(), Some(0), "{file}: {out}");
        assert!(
            out.contains("objective") && out.contains("constraint 1"),
            "{out}"
        );
    }
    // An arm without a design program has nothing to check, and says where.
    let dir = std::env::temp_dir().join(format!("linkopt-gc-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let text = std::fs::read_to_string("problems/two-link-arm-square-20mm.toml").unwrap();
    let cut = text.find("[arm.optimise]").unwrap();
    let rest = &text[cut + "[arm.optimise]".len()..];
    let end = rest
        .find("\n[")
        .map_or(text.len(), |i| cut + "[arm.optimise]".len() + i);
    let file = dir.join("plain.toml");
    std::fs::write(&file, format!("{}{}", &text[..cut], &text[end..])).unwrap();
    let o = check(&[file.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("arm.optimise"));
}

/// f(x) = Σ x_i³ with a gradient that is wrong by a relative 1e-4 in one component.
struct WrongGradient;

impl NlpProblem for WrongGradient {
    fn dimension(&self) -> usize {
        3
    }
    fn bounds(&self) -> (Vec<f64>, Vec<f64>) {
        (vec![0.1; 3], vec![10.0; 3])
    }
    fn constraint_kinds(&self) -> Vec<ConstraintKind> {
        vec![ConstraintKind::Inequality]
    }
    fn values(&mut self, x: &[f64]) -> linkopt::Result<Values> {
        Ok(Values {
            objective: x.iter().map(|v| v.powi(3)).sum(),
            constraints: vec![x[0] * x[1] - 1.0],
        })
    }
    fn gradients(&mut self, x: &[f64]) -> linkopt::Result<Gradients> {
        let mut objective: Vec<f64> = x.iter().map(|v| 3.0 * v * v).collect();
        objective[1] *= 1.0 + 1e-4;
        Ok(Gradients {
            objective,
            jacobian: vec![vec![x[1], x[0], 0.0]],
        })
    }
}

#[test]
fn a_wrong_gradient_fails_at_every_reference_step() {
    let checks =
        linkopt::app::check_gradients::check_program(&mut WrongGradient, &[1.0, 2.0, 3.0], 1e-6)
            .unwrap();
    let objective = &checks[0];
    assert_eq!(objective.quantity, "objective");
    assert!(
        objective.relative_error > 1e-5,
        "{}",
        objective.relative_error
    );
    assert!(objective.relative_error > objective.tolerance);
    assert!(
        checks[1].relative_error < 1e-8,
        "{}",
        checks[1].relative_error
    );
    assert!(!linkopt::app::check_gradients::verdict(&checks).1);
}
