//! linkopt: shape optimisation of flexible robot links.
//!
//! A link is split into Euler-Bernoulli beam elements whose diameters (or heights, or
//! outer diameters) are the design variables. The data flows one way:
//!
//! * [`spec`] reads and validates problem files (no analyses);
//! * [`fem`] builds the finite-element system of a link on its supports (clamped, or on a
//!   rotating hub with an optional flexible joint) with a tip payload;
//! * [`analysis`] computes natural modes and static responses and holds the closed-form
//!   characteristic equations; [`sensitivity`] their design gradients and [`hessian`]
//!   the second derivatives;
//! * [`study`] states design studies: analysis cases, responses, the formulation as a
//!   nonlinear program, multi-start and Pareto fronts;
//! * [`optim`] solves nonlinear programs (linkopt's SQP on clarabel, and adapters of other
//!   optimisers behind one trait);
//! * [`optimise`], [`sweep`], [`bench`] and [`gradcheck`] run what the commands do;
//!   [`export`], [`plot`], [`result_set`], [`shard`] and [`io`] write their files.

pub mod analysis;
pub mod arm;
pub mod bench;
pub mod dynamics;
pub mod error;
pub mod export;
pub mod fem;
pub mod gradcheck;
pub mod hessian;
pub mod io;
pub mod optim;
pub mod optimise;
pub mod plot;
pub mod report;
pub mod result_set;
mod rng;
pub mod sensitivity;
pub mod shard;
pub mod shipped;
pub mod simulate;
pub mod spec;
pub mod study;
pub mod sweep;

pub use error::{Error, Result};
