//! Other optimisers behind the [`super::Optimizer`] trait, for benchmarks.

pub mod oc;
pub mod slsqp;

pub use self::oc::OptimalityCriteria;
pub use self::slsqp::Slsqp;
