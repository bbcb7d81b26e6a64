//! Design studies: analysis cases, responses and the formulation that turns them into a
//! nonlinear program.
//!
//! * [`cases`]: a payload on the link, analysed as a cantilever and on its hub.
//! * [`response`]: the quantities to optimise or constrain, each a value and a gradient.
//! * [`formulation`]: objective, constraints, mass budget and bounds as plain data.
//! * [`nlp`]: the formulation as an [`crate::optim::NlpProblem`].
//!
//! A new response (a dynamic tip deflection, a stress) is a variant of
//! [`response::Response`] with its value and gradient; nothing in the optimiser changes.

pub mod cases;
pub mod formulation;
pub mod multistart;
pub mod nlp;
pub mod response;
pub mod shard;

pub use cases::{AnalysisCase, CaseAnalysis, Needs};
pub use formulation::{
    Constraint, Formulation, MassRule, Objective, OverCases, Relation, SecondSize, Sense,
    WidthDesign,
};
pub use nlp::StudyProblem;
pub use response::{Analysed, Configuration, Response};
