//! Analyses of an assembled system: natural modes, static response, closed forms.

pub mod analytic;
pub mod buckling;
pub mod modal;
pub mod statics;
pub mod stress;

pub use modal::{
    mac, solve_modes, solve_modes_from, EigenMethod, ModalSettings, Modes, LANCZOS_MIN_DOFS,
};
pub use statics::{
    self_weight_derivative_work, solve_static, static_load, tip_force, StaticResponse,
};
