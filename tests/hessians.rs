//! Second-order sensitivities against central differences of the analytic gradients.

mod common;
use common::*;
use linkopt::analysis::{solve_modes, solve_static, tip_force, ModalSettings};
use linkopt::fem::*;
use linkopt::hessian::{compliance_hessian, frequency_hessian};
use linkopt::sensitivity::{compliance_gradient, frequency_gradient};

const N: usize = 10;

fn system_at(section: Section, support: Support, design: &[f64]) -> System {
    let mut link = Link::uniform(0.75, Material::thesis_aluminium(), section, N, 0.01).unwrap();
    link.design = design.to_vec();
    let payload = Payload {
        mass_kg: 0.02,
        inertia_kg_m2: 1e-5,
        offset_m: 0.01,
    };
    System::new(&Model::new(link, support, payload).unwrap()).unwrap()
}

/// A tapered, uneven design (diameters 6 … 16 mm).
fn design() -> Vec<f64> {
    (0..N)
        .map(|e| 0.016 - 0.001 * e as f64 + 0.0015 * ((e * 7) % 3) as f64)
        .collect()
}

/// Largest entry of |H − H_fd| relative to the largest entry of H, with H_fd the central
/// differences of `gradient` (step `step` · max(|x_j|, 10⁻³)).
fn hessian_error(
    h: &nalgebra::DMatrix<f64>,
    mut gradient: impl FnMut(&[f64]) -> Vec<f64>,
    x: &[f64],
    step: f64,
) -> f64 {
    let n = x.len();
    let scale = h.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    let mut worst: f64 = 0.0;
    for j in 0..n {
        let dx = step * x[j].abs().max(1e-3);
        let mut plus = x.to_vec();
        plus[j] += dx;
        let mut minus = x.to_vec();
        minus[j] -= dx;
        let (gp, gm) = (gradient(&plus), gradient(&minus));
        for i in 0..n {
            let fd = (gp[i] - gm[i]) / (2.0 * dx);
            worst = worst.max((h[(i, j)] - fd).abs());
        }
    }
    worst / scale
}

const SECTIONS: [Section; 3] = [
    Section::SolidCircular,
    Section::HollowCircular(Wall::Thickness(0.001)),
    Section::Rectangular { width_m: 0.012 },
];

#[test]
fn frequency_hessians_match_differences_of_the_gradients() {
    let x = design();
    for section in SECTIONS {
        for support in sensitivity_supports() {
            let system = system_at(section, support, &x);
            let modes = solve_modes(&system, 3, &ModalSettings::default()).unwrap();
            for k in 0..3 {
                let h = frequency_hessian(&system, &modes, k).unwrap();
                assert!((&h - h.transpose()).abs().max() <= 1e-12 * h.abs().max());
                let error = hessian_error(
                    &h,
                    |d| {
                        let s = system_at(section, support, d);
                        let m = solve_modes(&s, 3, &ModalSettings::default()).unwrap();
                        frequency_gradient(&s, &m, k).unwrap()
                    },
                    &x,
                    1e-5,
                );
                assert!(
                    error <= 1e-7,
                    "{section:?} {support:?} mode {}: {error:e}",
                    k + 1
                );
            }
        }
    }
}

/// The compliance Hessian under a unit tip force at `x` against differences of its
/// gradient, for the systems `system_at` builds.
fn compliance_error(system_at: &dyn Fn(&[f64]) -> System, x: &[f64]) -> f64 {
    let compliance = |s: &System| solve_static(s, &tip_force(s, 1.0)).unwrap();
    let system = system_at(x);
    let h = compliance_hessian(&system, &compliance(&system)).unwrap();
    hessian_error(
        &h,
        |d| {
            let s = system_at(d);
            compliance_gradient(&s, &compliance(&s))
        },
        x,
        1e-5,
    )
}

#[test]
fn compliance_hessians_match_differences_of_the_gradients() {
    let x = design();
    for section in SECTIONS {
        let error = compliance_error(&|d| system_at(section, Support::Clamped, d), &x);
        assert!(error <= 1e-7, "{section:?}: {error:e}");
    }
}

#[test]
fn timoshenko_hessians_match_differences_of_the_gradients() {
    // A thick link (shear and rotary inertia): the element's second derivatives come from
    // differences of its analytic first derivatives, like the slender element's.
    let x: Vec<f64> = design().iter().map(|d| 4.0 * d).collect();
    let system_at = |d: &[f64]| {
        let mut link = Link::uniform(
            0.75,
            Material::thesis_aluminium(),
            Section::SolidCircular,
            N,
            0.04,
        )
        .unwrap();
        link.material.shear_modulus_pa = Some(26.7e9);
        link.theory = BeamTheory::Timoshenko {
            shear_coefficient: 0.9,
        };
        link.design = d.to_vec();
        System::new(&Model::new(link, Support::Clamped, Payload::default()).unwrap()).unwrap()
    };
    let system = system_at(&x);
    let modes = solve_modes(&system, 2, &ModalSettings::default()).unwrap();
    let h = frequency_hessian(&system, &modes, 0).unwrap();
    let error = hessian_error(
        &h,
        |d| {
            let s = system_at(d);
            let m = solve_modes(&s, 2, &ModalSettings::default()).unwrap();
            frequency_gradient(&s, &m, 0).unwrap()
        },
        &x,
        1e-5,
    );
    assert!(error <= 1e-7, "Timoshenko f1: {error:e}");
    let error = compliance_error(&system_at, &x);
    assert!(error <= 1e-7, "Timoshenko compliance: {error:e}");
}

#[test]
fn held_tips_are_refused_by_name() {
    let x = design();
    let support = Support::Clamped;
    let mut link = Link::uniform(
        0.75,
        Material::thesis_aluminium(),
        Section::SolidCircular,
        N,
        0.01,
    )
    .unwrap();
    link.design = x;
    let model = Model::new(link, support, Payload::default())
        .unwrap()
        .with_tip(Tip::Pinned)
        .unwrap();
    let system = System::new(&model).unwrap();
    let modes = solve_modes(&system, 2, &ModalSettings::default()).unwrap();
    let err = frequency_hessian(&system, &modes, 0)
        .unwrap_err()
        .to_string();
    assert!(err.contains("hessian") && err.contains("held"), "{err}");
}

/// The Lagrangian's Hessian of a problem file's program against central differences of
/// its Lagrangian gradient, at a perturbed start point.
fn program_hessian_error(path: &str) -> Option<f64> {
    use linkopt::optim::NlpProblem;
    let problem = linkopt::spec::Problem::from_path(std::path::Path::new(path)).unwrap();
    let (spec, start) = problem.design_problem().unwrap();
    let mut nlp = linkopt::study::StudyProblem::new(spec).unwrap();
    let ratios = nlp.ratios_of(&start);
    let mut x = nlp.start_point(&ratios).unwrap();
    let n = nlp.n_vars();
    for (i, v) in x.iter_mut().enumerate().take(n) {
        *v *= 1.0 + 0.2 * (1.3 * i as f64).sin();
    }
    let m = nlp.constraint_kinds().len();
    let sigma = 0.7;
    let lambda: Vec<f64> = (0..m).map(|i| 0.3 + 0.1 * i as f64).collect();
    let h = nlp.lagrangian_hessian(&x, sigma, &lambda).unwrap()?;
    let lagrangian_gradient = |x: &[f64]| -> Vec<f64> {
        nlp.values(x).unwrap();
        let g = nlp.gradients(x).unwrap();
        let mut out: Vec<f64> = g.objective.iter().map(|v| sigma * v).collect();
        for (row, l) in g.jacobian.iter().zip(&lambda) {
            for (o, r) in out.iter_mut().zip(row) {
                *o += l * r;
            }
        }
        out
    };
    Some(hessian_error(&h, lagrangian_gradient, &x, 1e-5))
}

#[test]
fn program_hessians_match_differences_of_the_lagrangian_gradient() {
    for file in [
        "problems/thesis-prob1-min-tip-deflection.toml",
        "problems/thesis-prob2-max-beam-f1.toml",
        "problems/thesis-prob2-max-beam-f1-mu0.2.toml",
        "problems/thesis-prob3-max-system-f1-1.3M.toml",
        "problems/thesis-3.7.5-max-bandwidth.toml",
        "problems/payload-range-max-min-f1.toml",
        "problems/min-mass-f1-40hz.toml",
        "problems/min-tip-deflection-system-f1-60hz.toml",
    ] {
        let error = program_hessian_error(file).expect("a Hessian");
        assert!(error <= 1e-7, "{file}: {error:e}");
    }
    // A response without a Hessian (the KS stress), or a link whose tip is held, leaves
    // the curvature to BFGS.
    assert!(program_hessian_error("problems/min-mass-stress-limit.toml").is_none());
    assert!(program_hessian_error("problems/clamped-pinned-max-f1.toml").is_none());
}

/// min −x₀x₁ + ¼(x₀ − 1)⁴ s.t. x₀ + x₁ = 2 within [0, 3]²: an objective whose Hessian is
/// indefinite everywhere near the optimum (1, 1), though positive along the constraint.
struct Saddle;

impl linkopt::optim::NlpProblem for Saddle {
    fn dimension(&self) -> usize {
        2
    }
    fn bounds(&self) -> (Vec<f64>, Vec<f64>) {
        (vec![0.0; 2], vec![3.0; 2])
    }
    fn constraint_kinds(&self) -> Vec<linkopt::optim::ConstraintKind> {
        vec![linkopt::optim::ConstraintKind::Equality]
    }
    fn values(&mut self, x: &[f64]) -> linkopt::Result<linkopt::optim::Values> {
        Ok(linkopt::optim::Values {
            objective: -x[0] * x[1] + 0.25 * (x[0] - 1.0).powi(4),
            constraints: vec![x[0] + x[1] - 2.0],
        })
    }
    fn gradients(&mut self, x: &[f64]) -> linkopt::Result<linkopt::optim::Gradients> {
        Ok(linkopt::optim::Gradients {
            objective: vec![-x[1] + (x[0] - 1.0).powi(3), -x[0]],
            jacobian: vec![vec![1.0, 1.0]],
        })
    }
    fn lagrangian_hessian(
        &mut self,
        x: &[f64],
        sigma: f64,
        _multipliers: &[f64],
    ) -> linkopt::Result<Option<nalgebra::DMatrix<f64>>> {
        let a = 3.0 * (x[0] - 1.0).powi(2);
        Ok(Some(
            nalgebra::DMatrix::from_row_slice(2, 2, &[a, -1.0, -1.0, 0.0]) * sigma,
        ))
    }
}

#[test]
fn the_sqp_with_exact_curvature_converges_where_the_hessian_is_indefinite() {
    use linkopt::optim::{HessianKind, Sqp, SqpSettings, Status};
    let run = |hessian| {
        let settings = SqpSettings {
            hessian,
            ..SqpSettings::default()
        };
        Sqp::new(settings)
            .run(&mut Saddle, &[1.3, 0.7], &mut |_| {})
            .unwrap()
    };
    let exact = run(HessianKind::Exact);
    let bfgs = run(HessianKind::DenseBfgs);
    // The default is the exact model where the problem has a Hessian.
    let default = run(HessianKind::Auto);
    assert_eq!(default.x, exact.x);
    assert_eq!(default.effort.iterations, exact.effort.iterations);
    for r in [&exact, &bfgs] {
        assert_eq!(r.status, Status::Converged);
        assert!(
            (r.x[0] - 1.0).abs() < 1e-6 && (r.x[1] - 1.0).abs() < 1e-6,
            "{:?}",
            r.x
        );
    }
    assert!(exact.effort.hessian_evaluations >= 1);
    assert_eq!(bfgs.effort.hessian_evaluations, 0);
    assert!(
        exact.effort.iterations < bfgs.effort.iterations,
        "exact {} against BFGS {} iterations",
        exact.effort.iterations,
        bfgs.effort.iterations
    );
}

#[test]
fn exact_curvature_reaches_the_committed_thesis_optima_in_fewer_iterations() {
    use linkopt::optim::{HessianKind, Sqp, SqpSettings, Status};
    for file in [
        "problems/thesis-prob1-min-tip-deflection.toml",
        "problems/thesis-prob2-max-beam-f1.toml",
        "problems/thesis-prob3-max-system-f1.toml",
        // Two bound rows share the bandwidth's auxiliary variables, and the tip elements
        // of Prob-III end at their bound: the convexification that ignored either
        // converged linearly (36 and 35 iterations).
        "problems/thesis-3.7.5-max-bandwidth.toml",
    ] {
        let problem = linkopt::spec::Problem::from_path(std::path::Path::new(file)).unwrap();
        let settings = problem.sqp_settings();
        let exact = linkopt::app::bench::solve_with(
            &problem,
            &Sqp::new(SqpSettings {
                hessian: HessianKind::Exact,
                ..settings
            }),
        )
        .unwrap();
        let bfgs = linkopt::app::bench::solve_with(
            &problem,
            &Sqp::new(SqpSettings {
                hessian: HessianKind::Bfgs,
                ..settings
            }),
        )
        .unwrap();
        assert_eq!(exact.status, Status::Converged, "{file}");
        // The same optimum, to the feasibility tolerance of the bound formulation's rows.
        assert!(
            (exact.objective - bfgs.objective).abs() <= 1e-9 * bfgs.objective.abs(),
            "{file}: {} against {}",
            exact.objective,
            bfgs.objective
        );
        assert!(
            3 * exact.effort.iterations <= 2 * bfgs.effort.iterations,
            "{file}: {} against {} iterations",
            exact.effort.iterations,
            bfgs.effort.iterations
        );
    }
}

/// The saddle problem whose Hessian always fails: the exact model falls back to BFGS.
struct FailingHessian;

impl linkopt::optim::NlpProblem for FailingHessian {
    fn dimension(&self) -> usize {
        Saddle.dimension()
    }
    fn bounds(&self) -> (Vec<f64>, Vec<f64>) {
        Saddle.bounds()
    }
    fn constraint_kinds(&self) -> Vec<linkopt::optim::ConstraintKind> {
        Saddle.constraint_kinds()
    }
    fn values(&mut self, x: &[f64]) -> linkopt::Result<linkopt::optim::Values> {
        Saddle.values(x)
    }
    fn gradients(&mut self, x: &[f64]) -> linkopt::Result<linkopt::optim::Gradients> {
        Saddle.gradients(x)
    }
    fn lagrangian_hessian(
        &mut self,
        _x: &[f64],
        _sigma: f64,
        _multipliers: &[f64],
    ) -> linkopt::Result<Option<nalgebra::DMatrix<f64>>> {
        Err(linkopt::Error::Numerical {
            routine: "test Hessian",
            reason: "always fails".into(),
        })
    }
}

#[test]
fn a_failing_hessian_leaves_the_curvature_to_bfgs() {
    use linkopt::optim::{HessianKind, Sqp, SqpSettings, Status};
    let exact = Sqp::new(SqpSettings {
        hessian: HessianKind::Exact,
        ..SqpSettings::default()
    })
    .run(&mut FailingHessian, &[1.3, 0.7], &mut |_| {})
    .unwrap();
    let bfgs = Sqp::new(SqpSettings {
        hessian: HessianKind::DenseBfgs,
        ..SqpSettings::default()
    })
    .run(&mut Saddle, &[1.3, 0.7], &mut |_| {})
    .unwrap();
    assert_eq!(exact.status, Status::Converged);
    assert_eq!(exact.x, bfgs.x);
    assert_eq!(exact.effort.iterations, bfgs.effort.iterations);
}

/// The backward error ‖A x − r‖ / (‖A‖ ‖x‖ + ‖r‖) (max norms of the entries) for the
/// bordered matrix A = [[K − λM, b], [bᵀ, 0]] of `system`, assembled densely from its
/// stored entries, and the columns x of `solved` (r: `rhs`).
fn bordered_residual(
    system: &System,
    lambda: f64,
    border: &[f64],
    rhs: &[f64],
    solved: &[f64],
    columns: usize,
) -> f64 {
    let n = system.n_dofs();
    let mut a = nalgebra::DMatrix::<f64>::zeros(n + 1, n + 1);
    for (r, c, v) in system.stiffness_entries() {
        a[(r, c)] += v;
    }
    for (r, c, v) in system.mass_entries() {
        a[(r, c)] -= lambda * v;
    }
    for i in 0..n {
        a[(i, n)] = border[i];
        a[(n, i)] = border[i];
    }
    let x = nalgebra::DMatrix::from_column_slice(n + 1, columns, solved);
    let r = nalgebra::DMatrix::from_column_slice(n + 1, columns, rhs);
    (&a * &x - &r).abs().max() / (a.abs().max() * x.abs().max() + r.abs().max())
}

#[test]
fn the_bordered_system_is_solved_again_after_a_new_design() {
    // The pattern and symbolic LU are built at the first solve and kept: the same system
    // at a second design (and the hub's extra DOF in the pattern) must solve as exactly.
    for support in sensitivity_supports() {
        let x = design();
        let mut system = system_at(Section::SolidCircular, support, &x);
        for design in [x.clone(), x.iter().rev().copied().collect::<Vec<_>>()] {
            system.set_design(&design).unwrap();
            let modes = solve_modes(&system, 2, &ModalSettings::default()).unwrap();
            let i = modes.rigid_body_modes;
            let lambda = modes.eigenvalues[i];
            let mut border = vec![0.0; system.n_dofs()];
            system.mass_mul(&modes.shapes[i], &mut border);
            let columns = 3;
            let rhs: Vec<f64> = (0..(system.n_dofs() + 1) * columns)
                .map(|k| ((k * 37) % 11) as f64 - 5.0)
                .collect();
            let mut solved = rhs.clone();
            system
                .bordered_solve_in_place(lambda, &border, &mut solved, columns)
                .unwrap();
            let residual = bordered_residual(&system, lambda, &border, &rhs, &solved, columns);
            assert!(
                residual <= 1e-13,
                "{support:?}: backward error {residual:e}"
            );
        }
        // A right-hand side of the wrong length is refused, not solved.
        let mut short = vec![0.0; 3];
        assert!(system
            .bordered_solve_in_place(1.0, &vec![0.0; system.n_dofs()], &mut short, 1)
            .is_err());
    }
}

/// The arm design program of `file` (planar or spatial), its start and its number of
/// design ratios.
fn arm_program_of(file: &str) -> (Box<dyn linkopt::optim::NlpProblem>, Vec<f64>, usize) {
    use linkopt::app::arm::arm_program;
    use linkopt::spec::AnyProblem;
    match AnyProblem::from_path(std::path::Path::new(file)).unwrap() {
        AnyProblem::Arm(p) => {
            let mut nlp = arm_program(&p.arm, p.optimise.as_ref().unwrap(), file).unwrap();
            let (x, n) = (nlp.start_point().unwrap(), nlp.n_design());
            (Box::new(nlp), x, n)
        }
        AnyProblem::SpatialArm(p) => {
            let mut nlp = arm_program(&p.arm, p.optimise.as_ref().unwrap(), file).unwrap();
            let (x, n) = (nlp.start_point().unwrap(), nlp.n_design());
            (Box::new(nlp), x, n)
        }
        AnyProblem::Link(_) => panic!("{file} is not an arm file"),
    }
}

/// The program of `file` at its start with every ratio varied by up to 20 %.
fn arm_program_at(file: &str) -> (Box<dyn linkopt::optim::NlpProblem>, Vec<f64>) {
    let (nlp, mut x, n) = arm_program_of(file);
    for (i, v) in x.iter_mut().enumerate().take(n) {
        *v *= 1.0 + 0.2 * (1.3 * i as f64).sin();
    }
    (nlp, x)
}

#[test]
fn arm_program_hessians_match_differences_of_the_lagrangian_gradient() {
    for (file, bound) in [
        ("problems/rrr-spatial-arm.toml", 1e-7),
        ("problems/rrr-spatial-arm-min-mass.toml", 1e-7),
        ("problems/rigid-flexible-double-link.toml", 1e-7),
        // 100 ratios of a soft arm: the differences' rounding is 2e-7 at this step.
        ("problems/two-link-arm-square-20mm.toml", 1e-6),
    ] {
        let (mut nlp, x) = arm_program_at(file);
        let m = nlp.constraint_kinds().len();
        let lambda: Vec<f64> = (0..m).map(|i| 0.3 + 0.1 * i as f64).collect();
        let h = nlp
            .lagrangian_hessian(&x, 0.7, &lambda)
            .unwrap()
            .expect("a Hessian");
        let error = hessian_error(
            &h,
            |v| {
                nlp.values(v).unwrap();
                let g = nlp.gradients(v).unwrap();
                let mut out: Vec<f64> = g.objective.iter().map(|o| 0.7 * o).collect();
                for (row, l) in g.jacobian.iter().zip(&lambda) {
                    out.iter_mut().zip(row).for_each(|(o, r)| *o += l * r);
                }
                out
            },
            &x,
            1e-4,
        );
        assert!(error <= bound, "{file}: {error:e}");
        // Rows without a multiplier are not computed, and add nothing.
        let none = nlp
            .lagrangian_hessian(&x, 0.7, &vec![0.0; m])
            .unwrap()
            .unwrap();
        assert_eq!(none.norm(), 0.0, "{file}");
    }
    // Static limits have no Hessian here: the curvature stays with BFGS.
    let (mut nlp, x) = arm_program_at("problems/two-link-arm-deflection-limit.toml");
    let m = nlp.constraint_kinds().len();
    assert!(nlp
        .lagrangian_hessian(&x, 1.0, &vec![1.0; m])
        .unwrap()
        .is_none());
}

#[test]
fn exact_curvature_reaches_the_arm_optima_in_fewer_iterations() {
    use linkopt::optim::{HessianKind, Sqp, SqpSettings, Status};
    for file in [
        "problems/rrr-spatial-arm.toml",
        "problems/rrr-spatial-arm-min-mass.toml",
        "problems/rigid-flexible-double-link.toml",
    ] {
        let run = |hessian: HessianKind| {
            let (mut nlp, x0, _) = arm_program_of(file);
            Sqp::new(SqpSettings {
                hessian,
                ..SqpSettings::default()
            })
            .run(nlp.as_mut(), &x0, &mut |_| {})
            .unwrap()
        };
        let (exact, bfgs) = (run(HessianKind::Auto), run(HessianKind::Bfgs));
        assert_eq!(exact.status, Status::Converged, "{file}");
        assert_eq!(bfgs.status, Status::Converged, "{file}");
        assert!(exact.effort.hessian_evaluations > 0, "{file}");
        assert_eq!(bfgs.effort.hessian_evaluations, 0, "{file}");
        assert!(
            (exact.objective - bfgs.objective).abs() <= 1e-9 * bfgs.objective.abs(),
            "{file}: {} against {}",
            exact.objective,
            bfgs.objective
        );
        assert!(
            2 * exact.effort.iterations <= bfgs.effort.iterations,
            "{file}: {} against {} iterations",
            exact.effort.iterations,
            bfgs.effort.iterations
        );
    }
}

#[test]
fn a_spatial_arm_with_a_rigid_link_keeps_bfgs_and_converges() {
    use linkopt::optim::{Sqp, SqpSettings, Status};
    // The R-R-R arm with its first link rigid: its nodes are held by the chain, which the
    // nodal pencil of the Hessians does not know.
    let text = std::fs::read_to_string("problems/rrr-spatial-arm.toml").unwrap();
    let first = text.find("theory = \"timoshenko\"\nshear_coefficient = 0.8333333333333334\n");
    let at = first.expect("the first link's theory");
    let rigid = format!(
        "{}theory = \"rigid\"\n{}",
        &text[..at],
        &text[at + "theory = \"timoshenko\"\nshear_coefficient = 0.8333333333333334\n".len()..]
    );
    let any = linkopt::spec::AnyProblem::from_toml(&rigid, "rigid-rrr.toml").unwrap();
    let linkopt::spec::AnyProblem::SpatialArm(p) = any else {
        panic!("a spatial arm")
    };
    let mut nlp =
        linkopt::app::arm::arm_program(&p.arm, p.optimise.as_ref().unwrap(), "rigid-rrr.toml")
            .unwrap();
    let x0 = nlp.start_point().unwrap();
    let m = linkopt::optim::NlpProblem::constraint_kinds(&nlp).len();
    let h = linkopt::optim::NlpProblem::lagrangian_hessian(&mut nlp, &x0, 1.0, &vec![1.0; m]);
    assert!(h.unwrap().is_none());
    let result = Sqp::new(SqpSettings::default())
        .run(&mut nlp, &x0, &mut |_| {})
        .unwrap();
    assert_eq!(result.status, Status::Converged);
    assert_eq!(result.effort.hessian_evaluations, 0);
}
