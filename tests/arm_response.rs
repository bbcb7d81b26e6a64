//! Arm motion in time under a joint torque: a rigid link on a damped sprung hub against
//! the closed-form response of its oscillator, a flexible arm settling on its static
//! deflection, and second-order convergence in the time step for a smooth torque.

mod common;
use common::*;
use linkopt::arm::damping::ArmDamping;
use linkopt::arm::response::{ArmResponse, ArmSimulation};
use linkopt::arm::{Arm, ArmBase, ArmJoint, StaticLoad};
use linkopt::dynamics::TorqueInput;
use linkopt::fem::*;

/// J θ̈ + c θ̇ + k θ = t from rest: (1/k)[t − 2ζ/ω + e^{−ζωt}((2ζ/ω) cos ω_d t +
/// ((2ζ² − 1)/ω_d) sin ω_d t)].
fn ramp_response(t: f64, k: f64, zeta: f64, w: f64) -> f64 {
    if t <= 0.0 {
        return 0.0;
    }
    let wd = w * (1.0 - zeta * zeta).sqrt();
    (t - 2.0 * zeta / w
        + (-zeta * w * t).exp()
            * ((2.0 * zeta / w) * (wd * t).cos()
                + ((2.0 * zeta * zeta - 1.0) / wd) * (wd * t).sin()))
        / k
}

#[test]
fn a_rigid_link_on_a_damped_hub_moves_as_its_oscillator() {
    // A trapezoidal move (corners on the step grid): the response is exact at the steps.
    let (k, c) = (50.0, 0.3);
    let arm = rigid_on_hub(k);
    let link = &arm.links[0];
    let l = link.length_m();
    let j = 0.002 + link.mass_kg() * l * l / 3.0 + 0.2 * l * l;
    let (w, zeta) = ((k / j).sqrt(), c / (2.0 * (k * j).sqrt()));
    let torque = TorqueInput::Trapezoidal {
        amplitude_nm: 0.8,
        duration_s: 0.4,
        rise_fraction: 0.25,
    };
    let sim = ArmSimulation {
        duration_s: 1.5,
        time_step_s: 1e-3,
        output_every: 1,
        input: linkopt::arm::response::ArmInput::JointTorque { joint: 1 },
        torque: torque.clone(),
    };
    let damping = ArmDamping {
        joints_nms_per_rad: vec![],
        hub_nms_per_rad: c,
    };
    let r = arm.simulate(&damping, &[0.3], 1, &sim).unwrap();
    // The torque as a sum of ramps: slope changes at its corners.
    let corners: [f64; 7] = [0.0, 0.05, 0.15, 0.25, 0.35, 0.4, 10.0];
    let mut slopes = Vec::new();
    let mut last = 0.0;
    for w in corners.windows(2) {
        let slope = (torque.value(w[1]) - torque.value(w[0])) / (w[1] - w[0]);
        slopes.push((w[0], slope - last));
        last = slope;
    }
    let exact = |t: f64| -> f64 {
        slopes
            .iter()
            .map(|&(ti, ds)| ds * ramp_response(t - ti, k, zeta, w))
            .sum()
    };
    let peak = r
        .joint_rotation_rad
        .iter()
        .fold(0.0_f64, |m, v| m.max(v.abs()));
    let mut worst: f64 = 0.0;
    for (t, theta) in r.time_s.iter().zip(&r.joint_rotation_rad) {
        worst = worst.max((theta - exact(*t)).abs());
    }
    println!(
        "rigid hub: worst error {:.1e} of the peak {peak:.3e} rad",
        worst / peak
    );
    assert!(worst < 1e-10 * peak, "{worst:e} vs {peak:e}");
    // The tip moves with the hub: |tip| = L |θ| (the link along 0.3 rad).
    let (s, co) = f64::sin_cos(0.3);
    for (theta, tip) in r.joint_rotation_rad.iter().zip(&r.tip_m) {
        assert!((tip[0] + l * s * theta).abs() < 1e-12 && (tip[1] - l * co * theta).abs() < 1e-12);
    }
}

fn two_link() -> Arm {
    let link = Link::uniform(
        0.5,
        Material::thesis_aluminium(),
        Section::SolidCircular,
        8,
        0.012,
    )
    .unwrap();
    Arm {
        base: ArmBase::Clamped,
        links: vec![link.clone(), link],
        joints: vec![ArmJoint::Revolute {
            stiffness_nm_per_rad: 80.0,
            mass_kg: 0.1,
            inertia_kg_m2: 1e-4,
        }],
        payload: Payload {
            mass_kg: 0.1,
            ..Payload::default()
        },
    }
}

fn elbow_run(arm: &Arm, torque: TorqueInput, h: f64, duration: f64) -> ArmResponse {
    let damping = ArmDamping {
        joints_nms_per_rad: vec![0.4],
        hub_nms_per_rad: 0.0,
    };
    let sim = ArmSimulation {
        duration_s: duration,
        time_step_s: h,
        output_every: (1e-2 / h).round() as usize,
        input: linkopt::arm::response::ArmInput::JointTorque { joint: 2 },
        torque,
    };
    arm.simulate(&damping, &[0.2, 0.9], 4, &sim).unwrap()
}

#[test]
fn a_held_elbow_torque_settles_on_the_static_deflection() {
    // A torque ramped up and held: the elbow's damper brings the arm to rest on K⁻¹ b T.
    let arm = two_link();
    let t0 = 0.5;
    let torque = TorqueInput::Table {
        points: vec![(0.0, 0.0), (0.1, t0), (100.0, t0)],
    };
    let r = elbow_run(&arm, torque, 1e-3, 60.0);
    let last = r.tip_m.last().unwrap().clone();
    let expected = static_tip_under_elbow_moment(&arm, t0);
    println!("settled: {:?} vs {:?}", last, expected);
    let scale = expected[0].hypot(expected[1]);
    assert!(
        (last[0] - expected[0]).abs() < 1e-12 * scale
            && (last[1] - expected[1]).abs() < 1e-12 * scale
    );
}

/// The static tip displacement under a moment pair `t` on the elbow, by the reciprocal
/// theorem: along e it is t times the elbow's relative rotation under a unit tip force
/// along e.
fn static_tip_under_elbow_moment(arm: &Arm, t: f64) -> [f64; 2] {
    let system = arm.assemble(&[0.2, 0.9]).unwrap();
    let mut out = [0.0; 2];
    for (axis, e) in [[1.0, 0.0], [0.0, 1.0]].iter().enumerate() {
        let r = system
            .tip_deflection(&StaticLoad::tip_force(e.to_vec()))
            .unwrap();
        out[axis] = t * system.joint_relative_rotation(2, &r.displacements).unwrap();
    }
    out
}

#[test]
fn a_smooth_torque_converges_at_second_order_in_the_time_step() {
    let arm = two_link();
    let torque = TorqueInput::Sine {
        amplitude_nm: 0.5,
        duration_s: 0.3,
    };
    let reference = elbow_run(&arm, torque.clone(), 2.5e-5, 0.6);
    let errors: Vec<f64> = [4e-4, 2e-4, 1e-4]
        .iter()
        .map(|&h| {
            let r = elbow_run(&arm, torque.clone(), h, 0.6);
            r.tip_m
                .iter()
                .zip(&reference.tip_m)
                .map(|(a, b)| (a[0] - b[0]).hypot(a[1] - b[1]))
                .fold(0.0, f64::max)
        })
        .collect();
    println!("errors {errors:?}");
    for pair in errors.windows(2) {
        let order = (pair[0] / pair[1]).log2();
        assert!(order > 1.8 && order < 2.2, "order {order}: {errors:?}");
    }
}

/// Seed 002's arm with a sprung, damped elbow driven through a trapezoidal move.
fn elbow_move_file() -> String {
    let text = std::fs::read_to_string("problems/two-link-arm-square-20mm.toml").unwrap();
    let text = text.replacen(
        "kind = \"rigid\"",
        "kind = \"revolute\"\nstiffness_nm_per_rad = 2.0e4\ndamping_nms_per_rad = 20.0",
        1,
    );
    let head = &text[..text.find("[arm.sweep]").unwrap()];
    format!(
        "{head}[arm.simulation]\nduration_s = 3.0\ntime_step_s = 1.0e-3\njoint = 2\n\
         [arm.simulation.torque]\nkind = \"trapezoidal\"\namplitude_nm = 20.0\nduration_s = 0.8\n"
    )
}

#[test]
fn an_arm_file_with_a_simulation_writes_its_response() {
    let p = linkopt::spec::ArmProblem::from_toml(&elbow_move_file(), "move.toml").unwrap();
    let run = linkopt::app::arm::run(&p).unwrap();
    let files =
        linkopt::output::arm::arm_files::<Arm>(&p.view(), &run, None, |_| unreachable!()).unwrap();
    let table = |name: &str| {
        let (_, bytes) = files.iter().find(|(n, _)| *n == name).unwrap();
        String::from_utf8(bytes.clone()).unwrap()
    };
    let csv = table("response.csv");
    assert!(csv.starts_with("time_s,torque_nm,tip_x_m,tip_y_m,joint_rotation_rad\n"));
    // 3000 steps, a row every second one (about 2000 rows by default), and the first.
    assert_eq!(csv.lines().count(), 1 + 1501);
    assert!(table("response.svg").starts_with("<svg"));
    let summary = table("summary.json");
    for key in [
        "\"max_tip_displacement_m\"",
        "\"residual_tip_displacement_m\"",
        "\"max_joint_rotation_rad\"",
    ] {
        assert!(summary.contains(key), "{key}");
    }
    // The same bytes on a second run.
    let again = linkopt::app::arm::run(&p).unwrap();
    let files_again =
        linkopt::output::arm::arm_files::<Arm>(&p.view(), &again, None, |_| unreachable!())
            .unwrap();
    assert_eq!(files, files_again);
}

#[test]
fn bad_simulations_are_refused_by_field() {
    let text = elbow_move_file();
    assert_edits_refused(
        &text,
        &[
            ("joint = 2", "joint = 0", "arm.simulation.joint"),
            ("joint = 2", "joint = 3", "arm.simulation.joint"),
            (
                "duration_s = 3.0",
                "duration_s = -3.0",
                "arm.simulation.duration_s",
            ),
            (
                "time_step_s = 1.0e-3",
                "time_step_s = 1.0e-3\noutput_interval_s = 1.0e-4",
                "arm.simulation.output_interval_s",
            ),
            (
                "amplitude_nm = 20.0",
                "amplitude_nm = 20.0\nrise_fraction = 0.9",
                "arm.simulation.torque.rise_fraction",
            ),
            (
                "duration_s = 3.0",
                "duration_s = 3.0\nduration = 1",
                "duration",
            ),
        ],
        |t| {
            linkopt::spec::ArmProblem::from_toml(t, "bad.toml")
                .and_then(|p| linkopt::app::arm::run(&p).map(|_| ()))
        },
    );
    // Driving a welded elbow: nothing to drive.
    let welded = std::fs::read_to_string("problems/two-link-arm-square-20mm.toml").unwrap();
    let head = &welded[..welded.find("[arm.sweep]").unwrap()];
    let welded = format!(
        "{head}[arm.simulation]\nduration_s = 1.0\njoint = 2\n[arm.simulation.torque]\n\
         kind = \"sine\"\namplitude_nm = 1.0\nduration_s = 0.5\n"
    );
    let p = linkopt::spec::ArmProblem::from_toml(&welded, "bad.toml").unwrap();
    let err = linkopt::app::arm::run(&p).unwrap_err().to_string();
    assert!(
        err.contains("arm.simulation.joint") && err.contains("rigid"),
        "{err}"
    );
    // Driving the base of a clamped arm: no hub to drive.
    let clamped = text.replacen("joint = 2", "joint = 1", 1);
    let p = linkopt::spec::ArmProblem::from_toml(&clamped, "bad.toml").unwrap();
    let err = linkopt::app::arm::run(&p).unwrap_err().to_string();
    assert!(
        err.contains("arm.simulation.joint") && err.contains("hub"),
        "{err}"
    );
}

#[test]
fn the_committed_elbow_move_is_what_the_code_produces() {
    let file = "problems/two-link-arm-elbow-move.toml";
    let p = linkopt::spec::ArmProblem::from_path(std::path::Path::new(file)).unwrap();
    let run = linkopt::app::arm::run(&p).unwrap();
    let design = linkopt::app::arm::optimise(&p).unwrap().unwrap();
    assert_eq!(design.result.status, linkopt::optim::Status::Converged);
    let files = linkopt::output::arm::arm_files(
        &p.view(),
        &run,
        Some(&design),
        linkopt::output::arm::design_csv,
    )
    .unwrap();
    let dir = std::path::Path::new("results/arm/two-link-arm-elbow-move");
    for name in [
        "response.csv",
        "damping.csv",
        "optimised_response.csv",
        "optimised_damping.csv",
        "design.csv",
    ] {
        let (_, fresh) = files.iter().find(|(n, _)| *n == name).unwrap();
        let saved = std::fs::read(dir.join(name)).unwrap();
        assert!(fresh == &saved, "{name} differs from the committed file");
    }
    // The design optimised for the worst f1 rings less after the move.
    let (_, before) = run.response.as_ref().unwrap().tip_maxima_m();
    let (_, after) = design.sweep.response.as_ref().unwrap().tip_maxima_m();
    assert!(after < before, "{after} vs {before}");
}

#[test]
fn a_link_on_a_free_hub_moves_as_the_thesis_link_under_its_hub_torque() {
    // The thesis' section 3.6 link on its free hub under 0.5 sin(2πt/0.2) N·m, as a
    // one-link arm (modal basis plus the inertia-relief static response, stepped exactly)
    // and as the single-link simulation (every DOF, Newmark's average acceleration). The
    // hub turns through 5.3°, so the rigid-body motion dominates the tip's displacement;
    // the deflection is seen from the turning hub in both.
    let arm = Arm {
        base: ArmBase::Hub {
            hub: thesis_hub(),
            stiffness_nm_per_rad: 0.0,
        },
        links: vec![thesis_link(20)],
        joints: vec![],
        payload: Payload::default(),
    };
    let sim = ArmSimulation {
        duration_s: 1.0,
        time_step_s: 1e-4,
        output_every: 10,
        input: linkopt::arm::response::ArmInput::JointTorque { joint: 1 },
        torque: TorqueInput::Sine {
            amplitude_nm: 0.5,
            duration_s: 0.2,
        },
    };
    let none = ArmDamping {
        joints_nms_per_rad: vec![],
        hub_nms_per_rad: 0.0,
    };
    let r = arm.simulate(&none, &[0.0], 12, &sim).unwrap();
    let text = std::fs::read_to_string("problems/thesis-3.6-sine-torque.toml").unwrap();
    let text = text
        .replace("duration_s = 2.0", "duration_s = 1.0")
        .replace("ratios = [0.0, 0.2]", "ratios = [0.0]");
    let error_at = |step: &str| {
        let edited = text.replace("time_step_s = 1e-4", &format!("time_step_s = {step}"));
        let p = linkopt::spec::Problem::from_toml(&edited, "sine.toml").unwrap();
        let run = linkopt::app::simulate::run_link(&p, &p.link, "link", &mut |_, _| {}).unwrap();
        let h = run.cases[0].history.as_ref().unwrap();
        let (mut hub, mut tip, mut hub_peak, mut tip_peak) = (0.0_f64, 0.0_f64, 0.0_f64, 0.0_f64);
        for (k, t) in r.time_s.iter().enumerate() {
            let i = h
                .time_s
                .iter()
                .position(|s| (s - t).abs() < 1e-9)
                .expect("a common output time");
            hub = hub.max((r.joint_rotation_rad[k] - h.hub_angle_rad[i]).abs());
            tip = tip.max((r.relative_tip_m[k][1] - h.tip_deflection_m[i]).abs());
            hub_peak = hub_peak.max(h.hub_angle_rad[i].abs());
            tip_peak = tip_peak.max(h.tip_deflection_m[i].abs());
        }
        (hub / hub_peak, tip / tip_peak)
    };
    // Newmark's error falls as Δt² towards the arm's response (measured: 1.2e-4 and 3.8e-3
    // of the peaks at 1e-4 s, 8.2e-6 and 2.5e-4 at 2.5e-5 s).
    let (hub_coarse, tip_coarse) = error_at("1e-4");
    let (hub_fine, tip_fine) = error_at("2.5e-5");
    assert!(
        hub_fine < 2e-5 && tip_fine < 5e-4,
        "{hub_fine:e} {tip_fine:e}"
    );
    assert!(hub_coarse > 8.0 * hub_fine && tip_coarse > 8.0 * tip_fine);
    // The tip's displacement in the base frame is the hub's rotation times the lever plus
    // the deflection: at the end the arm has turned and rings about its new angle.
    let last = r.time_s.len() - 1;
    let lever = 0.015 + 0.75;
    let swept = r.tip_m[last][1] - r.relative_tip_m[last][1];
    assert!(
        (swept - lever * r.joint_rotation_rad[last]).abs() < 1e-12,
        "{swept} against {}",
        lever * r.joint_rotation_rad[last]
    );
}

#[test]
fn a_slow_tip_force_gives_the_static_deflection() {
    // A cantilever arm pushed across its tip by a force that ramps up over 100 s and holds
    // (the first half of an 800 s trapezoidal move): on the plateau the tip stands at the
    // static deflection. The steps
    // are exact for the piecewise-linear force, so 0.05 s steps serve; what remains is
    // the ringing the ramp leaves, at most 2/(ω₁ T_rise) of the static deflection.
    let link = common::thesis_link(20);
    let arm = linkopt::arm::Arm {
        base: linkopt::arm::ArmBase::Clamped,
        links: vec![link],
        joints: vec![],
        payload: linkopt::fem::Payload::default(),
    };
    let angle: f64 = 0.7;
    let across = vec![-angle.sin(), angle.cos()];
    let sim = ArmSimulation {
        duration_s: 400.0,
        time_step_s: 0.05,
        output_every: 20,
        input: linkopt::arm::response::ArmInput::TipForce {
            direction: across.clone(),
        },
        torque: linkopt::dynamics::TorqueInput::Trapezoidal {
            amplitude_nm: 2.0,
            duration_s: 800.0,
            rise_fraction: 0.25,
        },
    };
    let damping = ArmDamping {
        joints_nms_per_rad: vec![],
        hub_nms_per_rad: 0.0,
    };
    let run = arm.simulate(&damping, &[angle], 4, &sim).unwrap();
    let system = arm.assemble(&[angle]).unwrap();
    let load = linkopt::arm::StaticLoad::tip_force(across.iter().map(|a| 2.0 * a).collect());
    let statics = system.tip_deflection(&load).unwrap();
    let f1 = arm.modes(&[angle], 1).unwrap().frequencies_hz()[0];
    let bound = 2.0 / (2.0 * std::f64::consts::PI * f1 * 100.0);
    let mut worst: f64 = 0.0;
    for (t, along) in run.time_s.iter().zip(&run.joint_rotation_rad) {
        if (120.0..=280.0).contains(t) {
            worst = worst.max((along - statics.deflection_m).abs() / statics.deflection_m);
        }
    }
    println!("slow push: {worst:.1e} of the static deflection (bound {bound:.1e})");
    assert!(worst < bound, "{worst:e} against {bound:e}");
}

#[test]
fn a_tip_force_on_a_rigid_link_turns_it_as_its_moment_about_the_hub() {
    // A rigid link on a sprung hub (one DOF) pushed at the tip across the link against the
    // hub torque of the same moment, F L: the same motion at every step.
    let arm = rigid_on_hub(50.0);
    let lever = arm.links[0].length_m();
    let run = |input, amplitude_nm: f64| {
        let sim = ArmSimulation {
            duration_s: 0.6,
            time_step_s: 1e-4,
            output_every: 10,
            input,
            torque: TorqueInput::Trapezoidal {
                amplitude_nm,
                duration_s: 0.4,
                rise_fraction: 0.25,
            },
        };
        let none = ArmDamping {
            joints_nms_per_rad: vec![],
            hub_nms_per_rad: 0.0,
        };
        arm.simulate(&none, &[0.3], 1, &sim).unwrap()
    };
    let force = 0.5;
    let pushed = run(
        linkopt::arm::response::ArmInput::TipForce {
            direction: vec![-0.3_f64.sin(), 0.3_f64.cos()],
        },
        force,
    );
    let turned = run(
        linkopt::arm::response::ArmInput::JointTorque { joint: 1 },
        force * lever,
    );
    let peak = turned.tip_maxima_m().0;
    let worst = pushed
        .tip_m
        .iter()
        .zip(&turned.tip_m)
        .fold(0.0_f64, |m, (a, b)| {
            m.max((a[0] - b[0]).abs()).max((a[1] - b[1]).abs())
        });
    println!(
        "tip push on a rigid link: {:.1e} of the peak {peak:.3e} m",
        worst / peak
    );
    assert!(peak > 1e-3, "{peak}");
    assert!(worst < 1e-12 * peak, "{worst:e}");
    // The push's own displacement is the tip's along it: the hub angle times the lever.
    for (a, t) in pushed
        .joint_rotation_rad
        .iter()
        .zip(&turned.joint_rotation_rad)
    {
        assert!((a - lever * t).abs() < 1e-12 * peak);
    }
}

/// The elbow-move file with its torque replaced by a push on the tip.
fn tip_push_file() -> String {
    elbow_move_file()
        .replacen("joint = 2\n", "tip_force_direction = [0.0, -2.0]\n", 1)
        .replacen("[arm.simulation.torque]", "[arm.simulation.force]", 1)
        .replacen("amplitude_nm = 20.0", "amplitude_n = 10.0", 1)
}

#[test]
fn a_file_with_a_tip_force_writes_its_response() {
    let p = linkopt::spec::ArmProblem::from_toml(&tip_push_file(), "push.toml").unwrap();
    let sim = p.simulation.as_ref().unwrap();
    // The direction is made a unit vector.
    assert_eq!(
        sim.input,
        linkopt::arm::response::ArmInput::TipForce {
            direction: vec![0.0, -1.0]
        }
    );
    let run = linkopt::app::arm::run(&p).unwrap();
    let files =
        linkopt::output::arm::arm_files::<Arm>(&p.view(), &run, None, |_| unreachable!()).unwrap();
    let (_, csv) = files.iter().find(|(n, _)| *n == "response.csv").unwrap();
    let csv = String::from_utf8(csv.clone()).unwrap();
    assert!(
        csv.starts_with("time_s,force_n,tip_x_m,tip_y_m,tip_along_force_m\n"),
        "{csv:.100}"
    );
    let (_, summary) = files.iter().find(|(n, _)| *n == "summary.json").unwrap();
    let summary = String::from_utf8(summary.clone()).unwrap();
    assert!(summary.contains("\"max_tip_along_force_m\""), "{summary}");
    assert!(!summary.contains("\"max_joint_rotation_rad\""), "{summary}");
}

#[test]
fn bad_tip_forces_are_refused_by_field() {
    let text = tip_push_file();
    assert_edits_refused(
        &text,
        &[
            (
                "tip_force_direction = [0.0, -2.0]",
                "tip_force_direction = [0.0, 0.0]",
                "arm.simulation.tip_force_direction",
            ),
            (
                "tip_force_direction = [0.0, -2.0]",
                "tip_force_direction = [0.0, -2.0, 1.0]",
                "arm.simulation.tip_force_direction",
            ),
            (
                "tip_force_direction = [0.0, -2.0]",
                "tip_force_direction = [0.0, -2.0]\njoint = 2",
                "arm.simulation.torque",
            ),
            (
                "tip_force_direction = [0.0, -2.0]\n",
                "",
                "arm.simulation.tip_force_direction",
            ),
            ("amplitude_n = 10.0", "amplitude_nm = 10.0", "amplitude_nm"),
            (
                "amplitude_n = 10.0",
                "amplitude_n = 10.0\nhalf_impulse_ns = 1.0",
                "arm.simulation.force.amplitude_n",
            ),
        ],
        |t| linkopt::spec::ArmProblem::from_toml(t, "bad.toml"),
    );
}

#[test]
fn an_absurd_damper_neither_stalls_nor_breaks_the_step() {
    // 2e65 N·m·s/rad locks the elbow: the exponential's own scaling estimate overflowed and
    // asked for 2⁶⁴ squarings. Pre-scaled, the step runs and the locked elbow hardly moves.
    let text = elbow_move_file().replacen(
        "damping_nms_per_rad = 20.0",
        "damping_nms_per_rad = 2.0e65",
        1,
    );
    let p = linkopt::spec::ArmProblem::from_toml(&text, "locked.toml").unwrap();
    let start = std::time::Instant::now();
    let run = linkopt::app::arm::run(&p).unwrap();
    assert!(start.elapsed().as_secs_f64() < 10.0);
    let response = run.response.unwrap();
    let (largest, _) = response.tip_maxima_m();
    assert!(largest.is_finite() && largest < 1e-6, "{largest}");
}
