//! Hub-angle feedback: the PD law of the thesis (eq. 3.33)
//!
//! ```text
//!   τ_PD = −K_p (θ − θ_f) − K_v θ̇,
//! ```
//!
//! with gains from the equivalent rigid system (eq. 3.34–3.35): K_p = J ω_c², K_v = 2 J ω_c
//! for a chosen closed-loop frequency ω_c (critically damped rigid motion), where
//! J = J_h + ∫ρA x² dx + m_t L² (J_h + m L²/3 + m_t L² for a uniform link); and the
//! energy-based robust law of eq. 3.36,
//!
//! ```text
//!   τ_EBR = τ_PD − K_f y(L, t) ∫₀ᵗ θ̇(σ) y(L, σ) dσ,
//! ```
//!
//! y the tip deflection in the hub frame.

use crate::fem::{Hub, Link};

/// A feedback law on the hub angle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Controller {
    /// θ_f, rad.
    pub target_rad: f64,
    /// K_p, N·m/rad.
    pub kp: f64,
    /// K_v, N·m·s/rad.
    pub kv: f64,
    /// K_f of the energy-based term (0: the PD law alone).
    pub kf: f64,
}

impl Controller {
    /// J of the equivalent rigid system about the hub axis: hub, link (its own mass
    /// distribution, the hub radius left out as in eq. 3.34) and tip mass.
    pub fn equivalent_inertia(link: &Link, hub: &Hub, tip_mass_kg: f64) -> f64 {
        let x = link.node_positions_m();
        let link_part: f64 = (0..link.n_elements())
            .map(|e| {
                let (a, b) = (x[e], x[e + 1]);
                let p = link.element_properties(e);
                p.density_kg_m3 * p.section.area_m2 * (b.powi(3) - a.powi(3)) / 3.0
            })
            .sum();
        hub.inertia_kg_m2 + link_part + tip_mass_kg * link.length_m().powi(2)
    }

    /// (K_p, K_v) = (J ω_c², 2 J ω_c).
    pub fn rigid_gains(inertia_kg_m2: f64, closed_loop_rad_s: f64) -> (f64, f64) {
        (
            inertia_kg_m2 * closed_loop_rad_s.powi(2),
            2.0 * inertia_kg_m2 * closed_loop_rad_s,
        )
    }
}
