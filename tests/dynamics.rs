//! Hub-torque simulation: the thesis' section 3.7.6.2 run, Newmark against the exact modal
//! solution, convergence order, energy balance, and feedback against open loop.

use linkopt::dynamics::frf::Damping;
use linkopt::dynamics::{modal_solution, simulate, summary, Simulation, TorqueInput};
use linkopt::fem::{Model, Support, System};
use linkopt::spec::Problem;
use std::path::Path;

fn problem(name: &str) -> Problem {
    Problem::from_path(Path::new(&format!("problems/{name}.toml"))).unwrap()
}

fn hub_system(p: &Problem, case: usize) -> System {
    let model = Model::new(
        p.link.clone(),
        Support::Hub {
            hub: p.hub.unwrap(),
            joint: p.joint,
        },
        p.payloads[case].payload,
    )
    .unwrap();
    System::new(&model).unwrap()
}

#[test]
fn thesis_3_7_6_2_hub_turns_about_11_2_degrees() {
    let p = problem("thesis-3.7.6.2-sine-torque");
    let sim = p.simulation_for(0, &p.link).unwrap();
    let system = hub_system(&p, 0);
    let h = simulate(&system, &sim, &mut |_, _| {}).unwrap();
    let s = summary::summarise(&h, &sim);
    // Rigid body: θ(T) = A T² / (2π J) with J = J_h + ρA((a + L)³ − a³)/3.
    let link_mass = p.link.mass_kg();
    let (a, l) = (0.010, 1.5);
    let j = 1.5 + link_mass / l * ((a + l).powi(3) - a.powi(3)) / 3.0;
    let rigid = (10.0 * 0.25 / (2.0 * std::f64::consts::PI * j)).to_degrees();
    println!(
        "hub angle at 0.5 s {} deg, final {} deg, rigid {rigid}",
        s.hub_angle_end_of_torque_deg, s.hub_angle_final_deg
    );
    assert!((rigid - 11.12).abs() < 0.01, "rigid estimate {rigid}");
    assert!((s.hub_angle_end_of_torque_deg - 11.2).abs() < 0.1, "{s:?}");
    assert!(s.energy_balance_error < 1e-9, "{s:?}");
}

/// Largest |tip deflection| difference between Newmark at `dt` and the exact solution.
fn newmark_error(p: &Problem, torque: &TorqueInput, dt: f64, duration: f64) -> (f64, f64) {
    let mut sim = p.simulation_for(0, &p.link).unwrap();
    sim.time_step_s = dt;
    sim.duration_s = duration;
    sim.torque = Some(torque.clone());
    let system = hub_system(p, 0);
    let h = simulate(&system, &sim, &mut |_, _| {}).unwrap();
    let (hub, tip) = modal_solution::exact_response(&system, torque, &h.time_s).unwrap();
    let tip_error = h
        .tip_deflection_m
        .iter()
        .zip(&tip)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    let hub_error = h
        .hub_angle_rad
        .iter()
        .zip(&hub)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    (tip_error, hub_error)
}

#[test]
fn newmark_agrees_with_the_exact_modal_solution_and_converges_at_order_two() {
    let p = problem("thesis-3.7.6.2-sine-torque");
    let sine = TorqueInput::Sine {
        amplitude_nm: 10.0,
        duration_s: 0.5,
    };
    let (tip, hub) = newmark_error(&p, &sine, 1e-4, 2.0);
    println!("dt 1e-4: tip {tip:e} m, hub {hub:e} rad");
    assert!(tip < 1e-6, "tip deflection off by {tip} m (> 1e-3 mm)");
    assert!(hub < 1e-6, "hub angle off by {hub} rad");
    // Order 2: halving the step quarters the error (the lowest modes dominate it).
    let errors: Vec<f64> = [4e-4, 2e-4, 1e-4]
        .iter()
        .map(|&dt| newmark_error(&p, &sine, dt, 1.0).0)
        .collect();
    for w in errors.windows(2) {
        let order = (w[0] / w[1]).log2();
        println!("order {order}");
        assert!((order - 2.0).abs() < 0.15, "{errors:?}");
    }
}

#[test]
fn piecewise_linear_torques_match_their_exact_solution() {
    let p = problem("thesis-3.7.6.2-sine-torque");
    for torque in [
        TorqueInput::Triangular {
            amplitude_nm: 12.7,
            duration_s: 0.5,
        },
        TorqueInput::Trapezoidal {
            amplitude_nm: 8.5,
            duration_s: 0.5,
            rise_fraction: 0.25,
        },
        TorqueInput::Table {
            points: vec![(0.0, 0.0), (0.1, 5.0), (0.3, -5.0), (0.4, 0.0)],
        },
    ] {
        let (tip, hub) = newmark_error(&p, &torque, 1e-4, 1.0);
        assert!(tip < 1e-6 && hub < 1e-6, "{torque:?}: {tip} {hub}");
    }
}

#[test]
fn work_equals_kinetic_plus_strain_energy_at_every_step() {
    let p = problem("thesis-3.7.6.2-sine-torque");
    let mut sim = p.simulation_for(0, &p.link).unwrap();
    sim.duration_s = 1.0;
    let system = hub_system(&p, 0);
    let h = simulate(&system, &sim, &mut |_, _| {}).unwrap();
    let peak = h.work_j.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(peak > 0.1, "work {peak} J");
    for k in 0..h.time_s.len() {
        let balance = h.work_j[k] - h.kinetic_j[k] - h.strain_j[k];
        assert!(balance.abs() <= 1e-10 * peak, "step {k}: {balance} J");
    }
    // HHT-α dissipates: the energy left after the torque is less than the work done.
    sim.integrator = linkopt::dynamics::Integrator::Hht { alpha: -0.3 };
    sim.time_step_s = 1e-3;
    let h = simulate(&system, &sim, &mut |_, _| {}).unwrap();
    let last = h.time_s.len() - 1;
    assert!(h.kinetic_j[last] + h.strain_j[last] < h.work_j[last]);
}

fn residual(p: &Problem, sim: &Simulation, link: &linkopt::fem::Link) -> f64 {
    let mut q = p.clone();
    q.link = link.clone();
    let system = hub_system(&q, 0);
    let h = simulate(&system, sim, &mut |_, _| {}).unwrap();
    summary::summarise(&h, sim).residual_amplitude_m
}

#[test]
fn feedback_and_an_optimised_link_suppress_residual_vibration() {
    let p = problem("thesis-3.7.6.2-sine-torque");
    let open = p.simulation_for(0, &p.link).unwrap();
    let mut pd = open.clone();
    pd.torque = None;
    pd.residual_from_s = 0.5;
    pd.controller = Some(linkopt::dynamics::Controller {
        target_rad: 11.2f64.to_radians(),
        kp: 15.239,
        kv: 11.148,
        kf: 0.0,
    });
    let uniform_open = residual(&p, &open, &p.link);
    let uniform_pd = residual(&p, &pd, &p.link);
    // Prob-II of the same link: maximum beam f1 at the same mass.
    let r = linkopt::app::bench::solve(&p).unwrap();
    let (spec, _) = p.design_problem().unwrap();
    let nlp = linkopt::study::StudyProblem::new(spec).unwrap();
    let optimised = p.link.with_design(nlp.design_of(&r.x).unwrap()).unwrap();
    let optimised_open = residual(&p, &open, &optimised);
    let optimised_pd = residual(&p, &pd, &optimised);
    // The energy-based law of eq. 3.36 (the thesis' controlled torque) with a gain the
    // thesis does not state: its term is cubic in small quantities, so K_f is large.
    for kf in [1e8, 1e9] {
        let mut ebr = pd.clone();
        ebr.controller.as_mut().unwrap().kf = kf;
        let (u, o) = (residual(&p, &ebr, &p.link), residual(&p, &ebr, &optimised));
        println!(
            "K_f = {kf:e}: uniform {:.4} mm, optimised {:.4} mm",
            u * 1e3,
            o * 1e3
        );
        assert!(
            u < 0.6 * uniform_pd,
            "the energy-based term suppresses more than PD alone"
        );
    }
    println!(
        "residual amplitude (mm): uniform sine {:.4}, uniform PD {:.4}, optimised sine {:.4}, optimised PD {:.4}",
        uniform_open * 1e3,
        uniform_pd * 1e3,
        optimised_open * 1e3,
        optimised_pd * 1e3
    );
    assert!(uniform_pd < uniform_open);
    assert!(optimised_open < uniform_open);
    assert!(optimised_pd < uniform_pd);
}

#[test]
fn committed_simulations_are_what_the_code_produces() {
    let mut checked = 0;
    for entry in std::fs::read_dir("results/simulate").unwrap() {
        let dir = entry.unwrap().path();
        let name = dir.file_name().unwrap().to_string_lossy().into_owned();
        let saved: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap())
                .unwrap();
        let p = Problem::from_path(Path::new(saved["problem"].as_str().unwrap())).unwrap();
        let link = match saved["design"].as_str() {
            Some(d) => linkopt::app::sweep::link_with_profile(&p.link, Path::new(d)).unwrap(),
            None => p.link.clone(),
        };
        let run = linkopt::app::simulate::run_link(&p, &link, "x", &mut |_, _| {}).unwrap();
        let cases = saved["cases"].as_array().unwrap();
        assert_eq!(cases.len(), run.cases.len(), "{name}");
        for (c, saved) in run.cases.iter().zip(cases) {
            let c = c.summary.as_ref().unwrap();
            for (key, now) in [
                ("hub_angle_end_of_torque_deg", c.hub_angle_end_of_torque_deg),
                ("hub_angle_final_deg", c.hub_angle_final_deg),
                ("max_tip_deflection_m", c.max_tip_deflection_m),
                ("residual_amplitude_m", c.residual_amplitude_m),
            ] {
                let then = saved[key].as_f64().unwrap();
                assert!(
                    (now - then).abs() <= 1e-9 * then.abs(),
                    "{name} {key}: {now} vs {then}"
                );
            }
        }
        checked += 1;
    }
    assert!(checked >= 1);
}

/// Peaks of the tip amplitude against the natural frequencies below 1000 Hz, relative.
fn peak_offsets(p: &Problem, case: usize, damping: Damping, points: usize) -> Vec<f64> {
    let system = hub_system(p, case);
    let grid = linkopt::dynamics::frf::grid(1.0, 1000.0, points);
    let frf = linkopt::dynamics::frf::frequency_response(&system, damping, &grid).unwrap();
    let modes = linkopt::analysis::modal::solve_modes(
        &system,
        4,
        &linkopt::analysis::modal::ModalSettings::default(),
    )
    .unwrap();
    let in_band: Vec<f64> = modes
        .elastic_frequencies_hz()
        .into_iter()
        .filter(|f| *f < 1000.0)
        .collect();
    // Every natural frequency in the band has its peak (the tip moves in each mode).
    assert!(
        frf.peaks.len() >= in_band.len(),
        "{:?} vs {in_band:?}",
        frf.peaks
    );
    frf.peaks
        .iter()
        .zip(&in_band)
        .map(|(peak, f)| {
            assert!((peak.nearest_natural_frequency_hz - f).abs() < 1e-9 * f);
            (peak.frequency_hz - f) / f
        })
        .collect()
}

#[test]
fn frequency_response_peaks_are_the_system_frequencies() {
    let p = problem("thesis-3.6-sine-torque");
    for case in 0..p.payloads.len() {
        // With ζ = 1 % (the file's) every peak lies inside its half-power band (±ζ f):
        // damping and the neighbouring modes move it off the natural frequency (by O(ζ²)
        // for an isolated mode: a tenth of the damping brings the lower peaks a hundred
        // times closer; a nearby zero of the tip response slows that for the highest).
        let heavy = peak_offsets(
            &p,
            case,
            p.frequency_response.clone().unwrap().damping,
            4000,
        );
        let light = peak_offsets(&p, case, Damping::Modal { ratio: 1e-3 }, 40_000);
        println!("case {case}: peak offsets at ζ = 1 %: {heavy:?}; at 0.1 %: {light:?}");
        for (h, l) in heavy.iter().zip(&light) {
            assert!(h.abs() < 0.01, "{h:e}");
            assert!(l.abs() < 1e-3 && l.abs() < h.abs() / 10.0, "{h:e} {l:e}");
        }
    }
    // µ = 0: the first peak is the thesis' system frequency (36.2514 Hz exact).
    let system = hub_system(&p, 0);
    let grid = linkopt::dynamics::frf::grid(1.0, 100.0, 1000);
    let frf =
        linkopt::dynamics::frf::frequency_response(&system, Damping::Modal { ratio: 1e-3 }, &grid)
            .unwrap();
    assert!(
        (frf.peaks[0].frequency_hz - 36.2514).abs() < 0.001,
        "{:?}",
        frf.peaks[0]
    );
}

#[test]
fn dynamic_gradients_match_central_differences() {
    use linkopt::dynamics::gradient::dynamic_gradients;
    let p = problem("thesis-3.6-sine-torque");
    let mut sim = p.simulation_for(0, &p.link).unwrap();
    sim.duration_s = 0.6;
    sim.time_step_s = 2e-4;
    // A non-uniform design, Rayleigh damping and a PD law exercise every term.
    let design: Vec<f64> = (0..p.link.n_elements())
        .map(|e| 0.010 * (1.3 - 0.5 * e as f64 / p.link.n_elements() as f64))
        .collect();
    let link = p.link.with_design(design.clone()).unwrap();
    for (label, damped, controlled) in [("undamped", false, false), ("Rayleigh + PD", true, true)] {
        let mut sim = sim.clone();
        if damped {
            sim.rayleigh_alpha = 0.5;
            sim.rayleigh_beta = 2e-5;
        }
        if controlled {
            sim.controller = Some(linkopt::dynamics::Controller {
                target_rad: 0.05,
                kp: 0.4,
                kv: 0.1,
                kf: 0.0,
            });
        }
        let system_of = |link: &linkopt::fem::Link| {
            let mut q = p.clone();
            q.link = link.clone();
            hub_system(&q, 0)
        };
        let g = dynamic_gradients(&system_of(&link), &sim, 40.0).unwrap();
        assert!(g.tip_deflection.value >= g.tip_deflection.maximum);
        let mut worst: f64 = 0.0;
        for e in [0, 7, 19] {
            let value = |step: f64| {
                let mut d = design.clone();
                d[e] += step;
                let g = dynamic_gradients(&system_of(&link.with_design(d).unwrap()), &sim, 40.0)
                    .unwrap();
                (g.tip_deflection.value, g.residual.value)
            };
            // Central differences at h and h/2, extrapolated (Richardson) to cancel the h²
            // term: the p-norm's high derivatives make it large, and a smaller step drowns
            // in the rounding of the simulation.
            let h = 1e-4 * design[e];
            let central = |h: f64| {
                let (p, m) = (value(h), value(-h));
                ((p.0 - m.0) / (2.0 * h), (p.1 - m.1) / (2.0 * h))
            };
            let (c1, c2) = (central(h), central(0.5 * h));
            let fd = ((4.0 * c2.0 - c1.0) / 3.0, (4.0 * c2.1 - c1.1) / 3.0);
            for (fd, analytic, scale) in [
                (
                    fd.0,
                    g.tip_deflection.gradient[e],
                    &g.tip_deflection.gradient,
                ),
                (fd.1, g.residual.gradient[e], &g.residual.gradient),
            ] {
                let norm = scale.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                worst = worst.max((fd - analytic).abs() / norm);
            }
        }
        println!("{label}: worst relative gradient error {worst:e}");
        assert!(worst < 1e-6, "{label}: {worst:e}");
    }
}

#[test]
fn prob_iv_optimum_beats_the_thesis_dynamic_deflection() {
    // The committed result (reproduced by tests/thesis_problems.rs).
    let text = std::fs::read_to_string("results/thesis-prob4-min-dynamic-deflection/summary.json")
        .unwrap();
    let s: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(s["status"], "converged");
    let ours = s["cases"][0]["max_dynamic_tip_deflection_m"]
        .as_f64()
        .unwrap();
    let uniform = s["uniform"]["cases"][0]["max_dynamic_tip_deflection_m"]
        .as_f64()
        .unwrap();
    // Thesis Table 3.6: 0.649 mm for Prob-IV, 2.248 mm for the uniform beam.
    assert!(ours < 0.649e-3, "{ours}");
    assert!((uniform - 2.248e-3).abs() < 0.01 * 2.248e-3, "{uniform}");
    // The p-norm bounds the maximum from above.
    assert!(s["objective"].as_f64().unwrap() >= ours);
}

#[test]
fn modal_damping_decays_the_free_vibration_at_its_ratio() {
    let p = problem("thesis-3.6-sine-torque");
    let mut sim = p.simulation_for(0, &p.link).unwrap();
    sim.duration_s = 1.0;
    let zeta = 0.02;
    sim.modal_damping_ratio = zeta;
    let system = hub_system(&p, 0);
    let h = simulate(&system, &sim, &mut |_, _| {}).unwrap();
    // Positive peaks of the free vibration once the higher modes (damped faster) are gone.
    let y = &h.tip_deflection_m;
    let peaks: Vec<f64> = (1..y.len() - 1)
        .filter(|&k| h.time_s[k] > 0.4 && y[k] > y[k - 1] && y[k] >= y[k + 1] && y[k] > 0.0)
        .map(|k| y[k])
        .collect();
    assert!(peaks.len() >= 5, "{peaks:?}");
    let decrement = (peaks[0] / peaks[4]).ln() / 4.0;
    let expected = 2.0 * std::f64::consts::PI * zeta / (1.0 - zeta * zeta).sqrt();
    println!("log decrement {decrement} against {expected}");
    assert!((decrement - expected).abs() < 0.02 * expected);
    // The dissipated energy closes the balance.
    let peak = h.work_j.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for k in 0..h.time_s.len() {
        let balance = h.work_j[k] - h.kinetic_j[k] - h.strain_j[k] - h.dissipated_j[k];
        assert!(balance.abs() <= 1e-9 * peak, "step {k}: {balance}");
    }
    // Only the vibration is damped (the rigid rotation keeps its kinetic energy).
    assert!(*h.dissipated_j.last().unwrap() > 0.0);
}

#[test]
fn hub_motion_response_peaks_at_the_beam_frequencies() {
    use linkopt::dynamics::frf::hub_motion_response;
    let p = problem("thesis-3.6-sine-torque");
    for case in 0..p.payloads.len() {
        let on_hub = hub_system(&p, case);
        let clamped = System::new(
            &Model::new(p.link.clone(), Support::Clamped, p.payloads[case].payload).unwrap(),
        )
        .unwrap();
        let grid = linkopt::dynamics::frf::grid(1.0, 500.0, 40_000);
        let frf =
            hub_motion_response(&on_hub, &clamped, Damping::Modal { ratio: 1e-3 }, &grid).unwrap();
        let beam = linkopt::analysis::modal::solve_modes(
            &clamped,
            3,
            &linkopt::analysis::modal::ModalSettings::default(),
        )
        .unwrap()
        .elastic_frequencies_hz();
        let in_band: Vec<f64> = beam.into_iter().filter(|f| *f < 500.0).collect();
        assert!(frf.peaks.len() >= in_band.len(), "{:?}", frf.peaks);
        for (peak, f) in frf.peaks.iter().zip(&in_band) {
            let rel = (peak.frequency_hz - f) / f;
            println!(
                "case {case}: hub-motion peak {} Hz, beam frequency {f} Hz ({rel:e})",
                peak.frequency_hz
            );
            assert!(rel.abs() < 1e-4, "{rel:e}");
        }
        // An inertial load: the response vanishes as ω² at low frequency.
        let (a1, a2) = (frf.tip_amplitude[0], frf.tip_amplitude[4]);
        let ratio = a2 / a1;
        let expected = (grid[4] / grid[0]).powi(2);
        assert!(
            (ratio / expected - 1.0).abs() < 2e-3,
            "{ratio} vs {expected}"
        );
    }
}
