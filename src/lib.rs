//! linkopt: shape optimisation of flexible robot links and arms.
//!
//! A link is split into beam elements whose sizes (diameters, heights and widths, tube
//! walls) are the design variables; an arm joins links by joints on a base. The layers,
//! lowest first (a module uses its own layer and those below, never one above; the test
//! `tests/layers.rs` keeps it so):
//!
//! 0. [`error`] (the error type), [`io`] (files read and written safely), [`shipped`];
//! 1. [`optim`] solves nonlinear programs (linkopt's SQP on clarabel, and adapters of other
//!    optimisers behind one trait); [`fem`] builds the finite-element system of a link on
//!    its supports (clamped, or on a rotating hub with an optional flexible joint);
//! 2. [`analysis`] computes natural modes, static responses, stress and buckling;
//!    [`sensitivity`] and [`hessian`] their design derivatives; [`dynamics`] the motion on
//!    the hub in time and frequency;
//! 3. [`arm`]: planar and spatial arms, their modes, responses and design program;
//! 4. [`study`]: analysis cases, responses, the formulation as a nonlinear program,
//!    multi-start and shard bookkeeping;
//! 5. [`spec`] reads and validates problem files (the only layer that knows their fields);
//! 6. [`app`]: what each command computes, as typed outcomes;
//! 7. [`output`]: every file written from those outcomes.

pub mod analysis;
pub mod app;
pub mod arm;
pub mod dynamics;
pub mod error;
pub mod fem;
pub mod hessian;
pub mod io;
mod linalg;
pub mod optim;
pub mod output;
pub mod sensitivity;
pub mod shipped;
pub mod spec;
pub mod study;

pub use error::{Error, Result};
