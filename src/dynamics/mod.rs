//! Motion of a link on its hub under a hub torque: the linear model
//!
//! ```text
//!   M q̈ + C q̇ + K q = f τ(t),      q = (θ_h, w₁, ψ₁, …, w_n, ψ_n),
//! ```
//!
//! with θ_h the hub angle and the elastic DOFs measured in the rotating hub frame (see
//! [`crate::fem::system`]), f the unit hub-torque load, C = αM + βK (Rayleigh damping)
//! plus, optionally, a modal damping ratio on every elastic mode.
//! The torque is open loop ([`torque::TorqueInput`]), a feedback law
//! ([`control::Controller`]), or both added.
//!
//! Time integration is by Newmark's method or its HHT-α variant ([`integrator`]); the
//! undamped open-loop case also has an exact solution by modal superposition
//! ([`modal_solution`]), which verifies the integrator. [`summary`] turns a history into
//! the figures the thesis compares shapes by.

pub mod control;
pub mod frf;
pub mod gradient;
pub mod integrator;
pub mod modal_solution;
pub mod summary;
pub mod torque;

pub use control::Controller;
pub use integrator::{simulate, Integrator};
pub use summary::ResponseSummary;
pub use torque::TorqueInput;

/// What to simulate and how.
#[derive(Clone, Debug, PartialEq)]
pub struct Simulation {
    /// Length of the run, s.
    pub duration_s: f64,
    /// Fixed time step, s.
    pub time_step_s: f64,
    pub integrator: Integrator,
    /// Rayleigh damping C = α M + β K: (α in 1/s, β in s).
    pub rayleigh_alpha: f64,
    pub rayleigh_beta: f64,
    /// Modal damping ratio ζ of every elastic mode (0: none), added to the Rayleigh
    /// damping: C_ζ = M Φ diag(2ζω_k) Φᵀ M over all modes, a dense matrix.
    pub modal_damping_ratio: f64,
    /// Open-loop torque, if any.
    pub torque: Option<TorqueInput>,
    /// Feedback law, if any (its torque adds to the open-loop one).
    pub controller: Option<Controller>,
    /// Residual vibration is measured from this time on, s.
    pub residual_from_s: f64,
    /// Tolerance on |tip deflection| for the settling time, m (None: 5 % of the largest).
    pub settling_tolerance_m: Option<f64>,
}

impl Simulation {
    /// Number of time steps (the last one may end a little after `duration_s`).
    pub fn steps(&self) -> usize {
        (self.duration_s / self.time_step_s - 1e-9).ceil().max(1.0) as usize
    }
}

/// The time history of a simulation, one entry per time step (t = 0 first).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct History {
    pub time_s: Vec<f64>,
    /// Hub angle θ_h, rad.
    pub hub_angle_rad: Vec<f64>,
    /// Hub rate θ̇_h, rad/s.
    pub hub_rate_rad_s: Vec<f64>,
    /// Tip deflection relative to the rotating hub frame, m.
    pub tip_deflection_m: Vec<f64>,
    /// Applied hub torque (open loop plus feedback), N·m.
    pub torque_nm: Vec<f64>,
    /// Work done on the system by the torque since t = 0, J (trapezoidal in the
    /// displacement increments, the rule under which Newmark's average acceleration
    /// conserves energy exactly).
    pub work_j: Vec<f64>,
    /// Kinetic energy, J.
    pub kinetic_j: Vec<f64>,
    /// Strain energy (including any controller spring), J.
    pub strain_j: Vec<f64>,
    /// Energy dissipated by damping (Rayleigh and the controller's rate term) since t = 0, J.
    pub dissipated_j: Vec<f64>,
}
