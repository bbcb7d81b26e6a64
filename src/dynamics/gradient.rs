//! Design gradients of dynamic responses by direct differentiation of the time-stepping
//! scheme.
//!
//! Differentiating the step equation M a₁ + (1+α)(C v₁ + K u₁) − α(C v₀ + K u₀) = … with
//! respect to the diameter x_e of element e, with the Newmark kinematics (which do not
//! depend on the design), gives the same recurrence for (u', v', a') under the pseudo-load
//!
//! ```text
//!   p_e = −[M_e' a₁ + (1+α)(C_e' v₁ + K_e' u₁) − α(C_e' v₀ + K_e' u₀)],   C_e' = α_R M_e' + β_R K_e',
//! ```
//!
//! from a'(0) = −M⁻¹ M_e' a(0). Each element's derivatives are element-local, so p_e costs
//! a few 4×4 products; every derivative reuses the simulation's factorised step matrix.
//! This is exact for the discrete scheme (the gradient of the very numbers the
//! simulation produces), needs no stored history (one forward pass, memory O(n_e · DOFs)
//! instead of the adjoint's O(steps · DOFs)), and yields the gradient of every dynamic
//! response from one pass. Its cost grows with the number of variables (one extra solve per
//! variable and step); an adjoint pass would cost one solve per step and response.
//!
//! The maximum over time steps is smoothed by the p-norm D = (Σ_k |y_k|^q)^{1/q} ≥ max |y|,
//! which tends to the maximum as q grows (D ≤ N^{1/q} max |y| for N steps).

use super::integrator::Stepper;
use super::Simulation;
use crate::error::{Error, Result};
use crate::fem::System;
use nalgebra::Vector4;

/// A smoothed response over time steps and its gradient in the element design variables.
#[derive(Clone, Debug, PartialEq)]
pub struct Aggregate {
    /// The p-norm of |y| over the steps it covers, m.
    pub value: f64,
    /// The exact maximum of |y| over the same steps, m.
    pub maximum: f64,
    pub gradient: Vec<f64>,
}

/// The dynamic responses of one simulation with their gradients.
#[derive(Clone, Debug, PartialEq)]
pub struct DynamicGradients {
    /// Tip deflection (hub frame) over the whole run.
    pub tip_deflection: Aggregate,
    /// Tip deflection from `residual_from_s` to the end.
    pub residual: Aggregate,
}

/// r += Σ_j columns[j] (A · gather(x)) over the map's DOFs.
fn add_projected(
    map: &crate::fem::system::DofMap,
    a: &nalgebra::Matrix4<f64>,
    x: &[f64],
    scale: f64,
    r: &mut [f64],
) {
    let local: Vector4<f64> = a * map.gather(x);
    for (&d, c) in map.dofs.iter().zip(&map.columns) {
        r[d] += scale * c.dot(&local);
    }
}

/// p-norm of |y| (q ≥ 1) and the weights w_k = ∂D/∂y_k.
fn p_norm(y: &[f64], q: f64) -> (f64, f64, Vec<f64>) {
    let max = y.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    if max == 0.0 {
        return (0.0, 0.0, vec![0.0; y.len()]);
    }
    let sum: f64 = y.iter().map(|v| (v.abs() / max).powf(q)).sum();
    let d = max * sum.powf(1.0 / q);
    let w = y
        .iter()
        .map(|v| (v.abs() / d).powf(q - 1.0) * v.signum())
        .collect();
    (d, max, w)
}

/// Simulate `sim` on `system` and differentiate the aggregated tip deflection (whole run,
/// and from `residual_from_s`) with respect to every element's design variable; `exponent`
/// is the p-norm's q.
pub fn dynamic_gradients(
    system: &System,
    sim: &Simulation,
    exponent: f64,
) -> Result<DynamicGradients> {
    dynamic_responses(system, sim, exponent, true)
}

/// As [`dynamic_gradients`], the gradients left empty unless `with_gradients`.
pub fn dynamic_responses(
    system: &System,
    sim: &Simulation,
    exponent: f64,
    with_gradients: bool,
) -> Result<DynamicGradients> {
    if let Some(c) = &sim.controller {
        if c.kf != 0.0 {
            return Err(Error::invalid(
                "simulation.controller.kf",
                "dynamic gradients are derived for the PD law and open-loop torques; the \
                 energy-based term is not differentiated",
            ));
        }
    }
    if sim.modal_damping_ratio != 0.0 {
        return Err(Error::invalid(
            "simulation.damping_ratio",
            "dynamic gradients take Rayleigh damping (whose derivative is element-local); \
             modal damping depends on every mode",
        ));
    }
    if !(exponent >= 1.0 && exponent.is_finite()) {
        return Err(Error::invalid(
            "aggregation_exponent",
            format!("must be at least 1, got {exponent}"),
        ));
    }
    let mut stepper = Stepper::new(system, sim)?;
    let (n, hub, tip) = (system.n_dofs(), stepper.hub, system.tip_dofs().0);
    let elements = if with_gradients {
        system.link().n_elements()
    } else {
        0
    };
    let element = system.element();
    let props = system.element_properties();
    let d_stiffness: Vec<_> = props
        .iter()
        .map(|p| element.stiffness_derivative(p))
        .collect();
    let d_mass: Vec<_> = props.iter().map(|p| element.mass_derivative(p)).collect();
    let (k_maps, m_maps) = (system.stiffness_maps(), system.mass_maps());
    let (ra, rb) = (sim.rayleigh_alpha, sim.rayleigh_beta);
    let ha = stepper.alpha;
    let (kp, target) = sim
        .controller
        .as_ref()
        .map_or((0.0, 0.0), |c| (c.kp, c.target_rad));
    let open = |t: f64| sim.torque.as_ref().map_or(0.0, |tq| tq.value(t)) + kp * target;

    // Primal state and one derivative state per element.
    let (mut u, mut v, mut a) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    a[hub] = open(0.0);
    stepper.solve_mass(&mut a);
    let mut du = vec![vec![0.0; n]; elements];
    let mut dv = vec![vec![0.0; n]; elements];
    let mut da = vec![vec![0.0; n]; elements];
    for e in 0..elements {
        add_projected(&m_maps[e], &d_mass[e], &a, -1.0, &mut da[e]);
        stepper.solve_mass(&mut da[e]);
    }
    let steps = sim.steps();
    let mut y = Vec::with_capacity(steps + 1);
    let mut dy = vec![Vec::with_capacity(steps + 1); elements];
    y.push(0.0);
    for d in &mut dy {
        d.push(0.0);
    }
    let mut load = vec![0.0; n];
    let mut pseudo = vec![0.0; n];
    let mut f_now = open(0.0);
    let (mut u0, mut v0) = (vec![0.0; n], vec![0.0; n]);
    for k in 1..=steps {
        let t = k as f64 * sim.time_step_s;
        let f_next = open(t);
        load[hub] = (1.0 + ha) * f_next - ha * f_now;
        f_now = f_next;
        u0.copy_from_slice(&u);
        v0.copy_from_slice(&v);
        stepper.advance(&mut u, &mut v, &mut a, &load);
        y.push(u[tip]);
        for e in 0..elements {
            pseudo.iter_mut().for_each(|p| *p = 0.0);
            add_projected(&m_maps[e], &d_mass[e], &a, -1.0, &mut pseudo);
            // (1+α)(C' v₁ + K' u₁) − α(C' v₀ + K' u₀), C' = α_R M' + β_R K'.
            for (x, w) in [(&u, 1.0 + ha), (&u0, -ha)] {
                if w != 0.0 {
                    add_projected(&k_maps[e], &d_stiffness[e], x, -w, &mut pseudo);
                }
            }
            if ra != 0.0 || rb != 0.0 {
                for (x, w) in [(&v, 1.0 + ha), (&v0, -ha)] {
                    if w != 0.0 {
                        add_projected(&m_maps[e], &d_mass[e], x, -w * ra, &mut pseudo);
                        add_projected(&k_maps[e], &d_stiffness[e], x, -w * rb, &mut pseudo);
                    }
                }
            }
            stepper.advance(&mut du[e], &mut dv[e], &mut da[e], &pseudo);
            dy[e].push(du[e][tip]);
        }
    }
    let from = ((sim.residual_from_s / sim.time_step_s).round() as usize).min(steps);
    let aggregate = |range: std::ops::Range<usize>| {
        let (value, maximum, w) = p_norm(&y[range.clone()], exponent);
        let gradient = dy
            .iter()
            .map(|d| d[range.clone()].iter().zip(&w).map(|(a, b)| a * b).sum())
            .collect();
        Aggregate {
            value,
            maximum,
            gradient,
        }
    };
    Ok(DynamicGradients {
        tip_deflection: aggregate(0..steps + 1),
        residual: aggregate(from..steps + 1),
    })
}
