//! linkopt: shape optimisation of flexible robot links.
//!
//! A link is split into Euler-Bernoulli beam elements whose diameters (or heights, or
//! outer diameters) are the design variables. The [`fem`] module builds the finite-element
//! system of a link on its supports (clamped, or on a rotating hub with an optional flexible
//! joint) with a tip payload; [`analysis`] computes its natural modes and static response
//! and holds the closed-form characteristic equations; [`spec`] reads problem files and
//! [`report`] runs the standard analyses of a problem.

pub mod analysis;
pub mod bench;
pub mod error;
pub mod export;
pub mod fem;
pub mod gradcheck;
pub mod io;
pub mod optim;
pub mod optimise;
pub mod plot;
pub mod report;
pub mod result_set;
pub mod sensitivity;
pub mod shard;
pub mod shipped;
pub mod spec;
pub mod study;
pub mod sweep;

pub use error::{Error, Result};
