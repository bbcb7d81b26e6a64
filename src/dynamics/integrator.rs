//! Newmark's method and its HHT-α variant at a fixed step, with one sparse Cholesky
//! factorisation (faer) reused for every step.
//!
//! HHT-α (Hilber, Hughes & Taylor 1977) evaluates the internal and load terms at a blend
//! of the two ends of the step,
//!
//! ```text
//!   M a₁ + (1+α)(C v₁ + K u₁) − α(C v₀ + K u₀) = (1+α) F₁ − α F₀,   −⅓ ≤ α ≤ 0,
//!   u₁ = u₀ + Δt v₀ + Δt²((½−β) a₀ + β a₁),   v₁ = v₀ + Δt((1−γ) a₀ + γ a₁),
//! ```
//!
//! with γ = ½ − α and β = (1 − α)²/4: second order, unconditionally stable, and damping
//! the modes the step cannot resolve. α = 0 is Newmark's average acceleration (γ = ½,
//! β = ¼), which conserves energy exactly for linear undamped systems (with the work of
//! the load counted by the trapezoidal rule). Written for Δ = u₁ − u₀ the step solves
//!
//! ```text
//!   [a₀' M + (1+α) a₁' C + (1+α) K] Δ = (1+α) F₁ − α F₀ − K u₀ + M(a₂' v₀ + a₃' a₀)
//!        − C[(1+α)((1 − γ/β) v₀ + Δt(1 − γ/2β) a₀) − α v₀],
//! ```
//!
//! a₀' = 1/(βΔt²), a₁' = γ/(βΔt), a₂' = 1/(βΔt), a₃' = 1/(2β) − 1, whose matrix does not
//! change from step to step.
//!
//! A PD law is linear in the state and enters the matrices (K gains Kp, C gains Kv on the
//! hub angle, the load Kp θ_f), so it is as implicit as the structure. The energy-based
//! term of eq. 3.36 is not linear; it is taken from the state at the start of each step.

use super::{History, Simulation};
use crate::error::{Error, Result};
use crate::fem::System;
use crate::linalg::dot;
use faer::linalg::solvers::SolveCore;
use faer::sparse::{SparseColMat, Triplet};
use faer::{Conj, MatMut, Side};

/// The time-stepping scheme.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Integrator {
    /// Newmark with its two parameters (average acceleration: γ = ½, β = ¼).
    Newmark { gamma: f64, beta: f64 },
    /// HHT-α with α in [−⅓, 0] (γ and β follow from α).
    Hht { alpha: f64 },
}

impl Default for Integrator {
    fn default() -> Self {
        Integrator::Newmark {
            gamma: 0.5,
            beta: 0.25,
        }
    }
}

impl Integrator {
    /// (α, γ, β).
    pub fn parameters(&self) -> (f64, f64, f64) {
        match *self {
            Integrator::Newmark { gamma, beta } => (0.0, gamma, beta),
            Integrator::Hht { alpha } => (alpha, 0.5 - alpha, 0.25 * (1.0 - alpha).powi(2)),
        }
    }
}

/// A sparse symmetric positive definite matrix, factorised.
struct Factor {
    llt: faer::sparse::linalg::solvers::Llt<usize, f64>,
    n: usize,
}

impl Factor {
    fn new(n: usize, entries: &[(usize, usize, f64)], what: &str) -> Result<Factor> {
        let triplets: Vec<Triplet<usize, usize, f64>> = entries
            .iter()
            .map(|&(r, c, v)| Triplet::new(r, c, v))
            .collect();
        let fail = |reason: String| Error::Numerical {
            routine: "time integration",
            reason: format!("{what}: {reason}"),
        };
        let a = SparseColMat::<usize, f64>::try_new_from_triplets(n, n, &triplets)
            .map_err(|e| fail(format!("{e:?}")))?;
        let llt = a
            .sp_cholesky(Side::Lower)
            .map_err(|e| fail(format!("not positive definite ({e:?})")))?;
        Ok(Factor { llt, n })
    }

    fn solve_in_place(&self, x: &mut [f64]) {
        self.llt
            .solve_in_place_with_conj(Conj::No, MatMut::from_column_major_slice_mut(x, self.n, 1));
    }
}

/// The linear operators of the simulated system: K' = K + Kp e_h e_hᵀ, C = αM + βK +
/// Kv e_h e_hᵀ.
pub(crate) struct Operators<'a> {
    pub(crate) system: &'a System,
    hub: usize,
    kp: f64,
    kv: f64,
    pub(crate) alpha: f64,
    pub(crate) beta: f64,
    /// Modal damping as (M φ_k, 2ζω_k) pairs: C_ζ x = Σ_k 2ζω_k (Mφ_k)(Mφ_k)ᵀ x.
    modal: Vec<(Vec<f64>, f64)>,
    scratch: Vec<f64>,
}

impl Operators<'_> {
    fn k(&self, x: &[f64], y: &mut [f64]) {
        self.system.stiffness_mul(x, y);
        y[self.hub] += self.kp * x[self.hub];
    }

    /// Structural K only (the strain energy of the link).
    fn k_structure(&self, x: &[f64], y: &mut [f64]) {
        self.system.stiffness_mul(x, y);
    }

    fn m(&self, x: &[f64], y: &mut [f64]) {
        self.system.mass_mul(x, y);
    }

    /// The structural damping (Rayleigh and modal), without the controller's rate term.
    pub(crate) fn c_rayleigh(&mut self, x: &[f64], y: &mut [f64]) {
        y.iter_mut().for_each(|v| *v = 0.0);
        for (mphi, d) in &self.modal {
            let c = d * dot(mphi, x);
            y.iter_mut().zip(mphi).for_each(|(a, b)| *a += c * b);
        }
        if self.alpha != 0.0 {
            self.system.mass_mul(x, &mut self.scratch);
            y.iter_mut()
                .zip(&self.scratch)
                .for_each(|(a, b)| *a += self.alpha * b);
        }
        if self.beta != 0.0 {
            self.system.stiffness_mul(x, &mut self.scratch);
            y.iter_mut()
                .zip(&self.scratch)
                .for_each(|(a, b)| *a += self.beta * b);
        }
    }

    fn c(&mut self, x: &[f64], y: &mut [f64]) {
        self.c_rayleigh(x, y);
        y[self.hub] += self.kv * x[self.hub];
    }
}

/// One step of the scheme on a factorised step matrix, for any state: the simulation's
/// and, in [`super::gradient`], its design derivatives (the same recurrence under another
/// load).
pub(crate) struct Stepper<'a> {
    pub(crate) ops: Operators<'a>,
    step_matrix: Factor,
    mass: Factor,
    pub(crate) hub: usize,
    pub(crate) dt: f64,
    /// HHT α, Newmark γ and β.
    pub(crate) alpha: f64,
    gamma: f64,
    beta: f64,
    damped: bool,
    rhs: Vec<f64>,
    tmp: Vec<f64>,
    tmp2: Vec<f64>,
}

impl<'a> Stepper<'a> {
    pub(crate) fn new(system: &'a System, sim: &Simulation) -> Result<Stepper<'a>> {
        let hub = system.hub_dof().ok_or_else(|| {
            Error::invalid(
                "hub",
                "a simulation drives the hub with a torque: add a [hub] section",
            )
        })?;
        if system.held_tip_directions() > 0 {
            return Err(Error::invalid(
                "supports.tip",
                "a simulation needs a tip that is free or held by springs, not pinned or clamped",
            ));
        }
        let n = system.n_dofs();
        let dt = sim.time_step_s;
        let (alpha, gamma, beta) = sim.integrator.parameters();
        let (kp, kv) = sim.controller.as_ref().map_or((0.0, 0.0), |c| (c.kp, c.kv));
        let a0 = 1.0 / (beta * dt * dt);
        let a1 = gamma / (beta * dt);
        let k_entries = system.stiffness_entries();
        let m_entries = system.mass_entries();
        let mut effective = Vec::with_capacity(k_entries.len() + m_entries.len() + 1);
        let c_scale = (1.0 + alpha) * a1;
        for &(r, c, v) in &m_entries {
            effective.push((r, c, (a0 + c_scale * sim.rayleigh_alpha) * v));
        }
        for &(r, c, v) in &k_entries {
            effective.push((r, c, (1.0 + alpha + c_scale * sim.rayleigh_beta) * v));
        }
        effective.push((hub, hub, (1.0 + alpha) * kp + c_scale * kv));
        let modal = modal_damping(system, sim.modal_damping_ratio)?;
        for (mi, di) in &modal {
            for (r, a) in mi.iter().enumerate() {
                for (c, b) in mi.iter().enumerate() {
                    effective.push((r, c, c_scale * di * a * b));
                }
            }
        }
        let damped =
            kv != 0.0 || sim.rayleigh_alpha != 0.0 || sim.rayleigh_beta != 0.0 || !modal.is_empty();
        Ok(Stepper {
            ops: Operators {
                system,
                hub,
                kp,
                kv,
                alpha: sim.rayleigh_alpha,
                beta: sim.rayleigh_beta,
                modal,
                scratch: vec![0.0; n],
            },
            step_matrix: Factor::new(n, &effective, "the step matrix")?,
            mass: Factor::new(n, &m_entries, "the mass matrix")?,
            hub,
            dt,
            alpha,
            gamma,
            beta,
            damped,
            rhs: vec![0.0; n],
            tmp: vec![0.0; n],
            tmp2: vec![0.0; n],
        })
    }

    /// M⁻¹ x in place: the acceleration at rest under the load x.
    pub(crate) fn solve_mass(&self, x: &mut [f64]) {
        self.mass.solve_in_place(x);
    }

    /// Advance (u, v, a) by one step under `load` = (1+α) F₁ − α F₀ (for a derivative:
    /// the pseudo-load); Δ = u₁ − u₀ is then [`Self::last_increment`].
    pub(crate) fn advance(&mut self, u: &mut [f64], v: &mut [f64], acc: &mut [f64], load: &[f64]) {
        let n = u.len();
        let (ha, gamma, beta, dt) = (self.alpha, self.gamma, self.beta, self.dt);
        let a0 = 1.0 / (beta * dt * dt);
        let a2 = 1.0 / (beta * dt);
        let a3 = 1.0 / (2.0 * beta) - 1.0;
        // rhs = load − K' u₀ + M(a₂ v₀ + a₃ a₀) − C[(1+α)(c_v v₀ + c_a a₀) − α v₀]
        let mut rhs = std::mem::take(&mut self.rhs);
        self.ops.k(u, &mut rhs);
        for (r, l) in rhs.iter_mut().zip(load) {
            *r = l - *r;
        }
        for i in 0..n {
            self.tmp[i] = a2 * v[i] + a3 * acc[i];
        }
        self.ops.m(&self.tmp, &mut self.tmp2);
        rhs.iter_mut().zip(&self.tmp2).for_each(|(r, m)| *r += m);
        if self.damped {
            let (cv, ca) = (1.0 - gamma / beta, dt * (1.0 - gamma / (2.0 * beta)));
            for i in 0..n {
                self.tmp[i] = (1.0 + ha) * (cv * v[i] + ca * acc[i]) - ha * v[i];
            }
            let tmp = std::mem::take(&mut self.tmp);
            self.ops.c(&tmp, &mut self.tmp2);
            self.tmp = tmp;
            rhs.iter_mut().zip(&self.tmp2).for_each(|(r, c)| *r -= c);
        }
        self.step_matrix.solve_in_place(&mut rhs);
        for i in 0..n {
            let a_new = a0 * rhs[i] - a2 * v[i] - a3 * acc[i];
            v[i] += dt * ((1.0 - gamma) * acc[i] + gamma * a_new);
            acc[i] = a_new;
            u[i] += rhs[i];
        }
        self.rhs = rhs;
    }

    /// Δ = u₁ − u₀ of the last [`Self::advance`].
    pub(crate) fn last_increment(&self) -> &[f64] {
        &self.rhs
    }
}

/// The (M φ_k, 2ζω_k) pairs of modal damping ratio ζ over every elastic mode (none for
/// ζ = 0). The triplets of the step matrix then fill it: the dense term couples all DOFs.
fn modal_damping(system: &System, ratio: f64) -> Result<Vec<(Vec<f64>, f64)>> {
    if ratio == 0.0 {
        return Ok(Vec::new());
    }
    use crate::analysis::modal::{max_mode_count, solve_modes, ModalSettings};
    let elastic = system.n_dofs() - system.rigid_modes().len();
    let modes = solve_modes(system, max_mode_count(elastic), &ModalSettings::default())?;
    if modes.shapes.len() != system.n_dofs() {
        return Err(Error::invalid(
            "simulation.damping_ratio",
            format!(
                "modal damping needs all {} modes; the eigensolver gives {} at this size",
                system.n_dofs(),
                modes.shapes.len()
            ),
        ));
    }
    let mut out = Vec::with_capacity(elastic);
    for (phi, &lambda) in modes
        .shapes
        .iter()
        .zip(&modes.eigenvalues)
        .skip(modes.rigid_body_modes)
    {
        let mut mphi = vec![0.0; phi.len()];
        system.mass_mul(phi, &mut mphi);
        out.push((mphi, 2.0 * ratio * lambda.max(0.0).sqrt()));
    }
    Ok(out)
}

/// Integrate `sim` on `system` (a link on a hub) from rest. `progress(step, steps)` is
/// called now and then.
pub fn simulate(
    system: &System,
    sim: &Simulation,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<History> {
    let mut stepper = Stepper::new(system, sim)?;
    let hub = stepper.hub;
    let n = system.n_dofs();
    let dt = sim.time_step_s;
    let steps = sim.steps();
    let ha = stepper.alpha;
    let (kp, kv, kf, target) = match &sim.controller {
        Some(c) => (c.kp, c.kv, c.kf, c.target_rad),
        None => (0.0, 0.0, 0.0, 0.0),
    };
    let tip = system.tip_dofs().0;
    let open = |t: f64| sim.torque.as_ref().map_or(0.0, |tq| tq.value(t));
    // The generalised load at the hub: open-loop torque, the PD set point and the
    // energy-based term (from the state at the start of the step).
    let load = |t: f64, ebr: f64| open(t) + kp * target - ebr;

    let (mut u, mut v) = (vec![0.0; n], vec![0.0; n]);
    let mut acc = vec![0.0; n];
    let mut f_now = load(0.0, 0.0);
    acc[hub] = f_now;
    stepper.solve_mass(&mut acc);
    // ∫ θ̇ y dt (trapezoidal), for the energy-based law.
    let mut integral = 0.0;

    let mut h = History::default();
    let mut y = vec![0.0; n];
    let mut record = |h: &mut History, t: f64, u: &[f64], v: &[f64], f: f64, ops: &Operators| {
        ops.m(v, &mut y);
        let kinetic = 0.5 * dot(v, &y);
        ops.k_structure(u, &mut y);
        let strain = 0.5 * dot(u, &y);
        // The torque applied: the load (which holds the PD set point Kp θ_f) less the
        // feedback's state terms.
        let torque = f - kp * u[hub] - kv * v[hub];
        h.time_s.push(t);
        h.hub_angle_rad.push(u[hub]);
        h.hub_rate_rad_s.push(v[hub]);
        h.tip_deflection_m.push(u[tip]);
        h.torque_nm.push(torque);
        h.kinetic_j.push(kinetic);
        h.strain_j.push(strain);
    };
    record(&mut h, 0.0, &u, &v, f_now, &stepper.ops);
    h.work_j.push(0.0);
    h.dissipated_j.push(0.0);

    let mut load_vector = vec![0.0; n];
    let mut c_v = vec![0.0; n];
    let (mut v_old, mut v_mean, mut delta) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let report_every = (steps / 100).max(1);
    for k in 1..=steps {
        let t = k as f64 * dt;
        let ebr = kf * u[tip] * (integral + dt * v[hub] * u[tip]);
        let f_next = load(t, ebr);
        load_vector[hub] = (1.0 + ha) * f_next - ha * f_now;
        v_old.copy_from_slice(&v);
        let (y_prev, rate_prev) = (u[tip], v[hub]);
        stepper.advance(&mut u, &mut v, &mut acc, &load_vector);
        delta.copy_from_slice(stepper.last_increment());
        // Energy bookkeeping over the step (trapezoidal in the increments).
        for i in 0..n {
            v_mean[i] = 0.5 * (v_old[i] + v[i]);
        }
        stepper.ops.c_rayleigh(&v_mean, &mut c_v);
        let dissipated = dot(&delta, &c_v);
        integral += 0.5 * dt * (rate_prev * y_prev + v[hub] * u[tip]);
        record(&mut h, t, &u, &v, f_next, &stepper.ops);
        let torque_mean = 0.5 * (h.torque_nm[k - 1] + h.torque_nm[k]);
        let work = h.work_j[k - 1] + delta[hub] * torque_mean;
        h.work_j.push(work);
        h.dissipated_j.push(h.dissipated_j[k - 1] + dissipated);
        f_now = f_next;
        if !u[hub].is_finite() || !u[tip].is_finite() {
            return Err(Error::Numerical {
                routine: "time integration",
                reason: format!("the response is not finite at t = {t} s"),
            });
        }
        if k % report_every == 0 {
            progress(k, steps);
        }
    }
    Ok(h)
}
