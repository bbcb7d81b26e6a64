//! The finite-element model of a link: sections, elements, supports and assembly.

pub mod bordered;
pub mod chain;
pub mod element;
pub mod link;
pub mod memory;
pub mod model;
pub mod pattern;
pub mod section;
pub mod supports;
pub mod system;
pub mod timoshenko;

pub use element::{BeamElement, ElementProperties, EulerBernoulli};
pub use link::{BeamTheory, DesignVariable, Link, Material};
pub use model::{EndSupports, Hub, Joint, Model, Payload, Rotor, Support, Tip};
pub use section::{Section, SectionProperties, Wall};
pub use system::{DofMap, System};
