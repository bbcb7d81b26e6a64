//! Other optimisers behind the [`super::Optimizer`] trait, for benchmarks.

pub mod cobyla;
pub mod oc;
pub mod slsqp;

pub use self::cobyla::Cobyla;
pub use self::oc::OptimalityCriteria;
pub use self::slsqp::Slsqp;
