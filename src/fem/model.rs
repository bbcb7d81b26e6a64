//! A link with its supports and payload: what the finite-element system is built from.

use super::link::Link;
use crate::error::{require_non_negative, require_positive, Result};

/// A rigid hub that turns about its axis, with the link clamped to its rim.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hub {
    /// Rotary inertia J_h of the hub about its axis, kg·m².
    pub inertia_kg_m2: f64,
    /// Radius a of the hub, m: the link's root sits at distance a from the axis.
    pub radius_m: f64,
}

/// The motor side of a flexible joint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Rotor {
    /// The rotor is held still (the "constrained modes" of Reddy et al. 2014): the joint spring ties
    /// the hub to the ground.
    Fixed,
    /// The rotor turns freely with rotary inertia I_r (kg·m²).
    Free { inertia_kg_m2: f64 },
}

/// A torsional spring between a rotor and the hub (Reddy et al. 2014).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Joint {
    /// Torsional stiffness k, N·m/rad.
    pub stiffness_nm_per_rad: f64,
    pub rotor: Rotor,
}

/// How the root of the link is held.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Support {
    /// Root clamped to the ground: the cantilever whose frequencies the thesis calls
    /// "beam frequencies".
    Clamped,
    /// Root clamped to a hub that turns about its axis, either freely (one rigid-body mode;
    /// the first non-zero frequency is the thesis' "system frequency") or through a joint.
    Hub { hub: Hub, joint: Option<Joint> },
}

/// A payload fixed to the tip of the link.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Payload {
    /// Point mass, kg.
    pub mass_kg: f64,
    /// Rotary inertia about the payload's own centre of mass, kg·m².
    pub inertia_kg_m2: f64,
    /// Distance of the payload's centre of mass beyond the tip, along the link axis, m.
    pub offset_m: f64,
}

/// A link, its support and its payload.
#[derive(Clone, Debug, PartialEq)]
pub struct Model {
    pub link: Link,
    pub support: Support,
    pub payload: Payload,
}

impl Model {
    pub fn new(link: Link, support: Support, payload: Payload) -> Result<Self> {
        let model = Model {
            link,
            support,
            payload,
        };
        model.validate()?;
        Ok(model)
    }

    pub fn validate(&self) -> Result<()> {
        self.link.validate()?;
        require_non_negative("payload.mass_kg", self.payload.mass_kg)?;
        require_non_negative("payload.inertia_kg_m2", self.payload.inertia_kg_m2)?;
        require_non_negative("payload.offset_m", self.payload.offset_m)?;
        if let Support::Hub { hub, joint } = &self.support {
            require_non_negative("hub.inertia_kg_m2", hub.inertia_kg_m2)?;
            require_non_negative("hub.radius_m", hub.radius_m)?;
            if let Some(j) = joint {
                require_positive("joint.stiffness_nm_per_rad", j.stiffness_nm_per_rad)?;
                if let Rotor::Free { inertia_kg_m2 } = j.rotor {
                    require_positive("joint.rotor_inertia_kg_m2", inertia_kg_m2)?;
                }
            }
        }
        Ok(())
    }

    /// Number of rigid-body modes: one when the hub can turn without deforming anything.
    pub fn rigid_body_modes(&self) -> usize {
        match self.support {
            Support::Clamped => 0,
            Support::Hub { joint: None, .. } => 1,
            Support::Hub {
                joint:
                    Some(Joint {
                        rotor: Rotor::Free { .. },
                        ..
                    }),
                ..
            } => 1,
            Support::Hub { .. } => 0,
        }
    }
}
