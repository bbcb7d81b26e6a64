//! Other optimisers behind the [`super::Optimizer`] trait, for benchmarks.

pub mod slsqp;

pub use self::slsqp::Slsqp;
