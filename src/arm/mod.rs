//! Planar arms: several flexible links in series, joined by revolute joints with torsional
//! springs (or rigidly), on a clamped base or a hub held by a joint spring, with a payload
//! at the end, in a configuration given by the joint angles.
//!
//! # Model
//! Each link is meshed as in [`crate::fem`]; every element is a planar frame element: the
//! link's bending element (Euler-Bernoulli or Timoshenko, on the transverse deflection w
//! and rotation θ) plus an axial bar (EA/h, consistent mass ρAh/6·[[2, 1], [1, 2]]) on the
//! axial displacement u, rotated from the link's axis to the plane's (X, Y) by the link's
//! absolute angle. A node has the global DOFs (X, Y, θ). A revolute joint shares the
//! translations of the two links' end nodes and gives each side its own rotation, tied by
//! the joint spring k(θ₊ − θ₋)²/2; a rigid joint shares the rotation too. The base holds
//! the first node: clamped, or on a hub of inertia J_h and radius a held by a spring k to
//! the ground, whose rotation θ_h moves the root node rigidly by θ_h × (a e_φ).
//!
//! The solves work in chain coordinates (see [`chain`]): each node's motion relative to the
//! rigid extension of the node before it, in its element's axes, and each joint's own
//! rotation. There K is block diagonal (one 3 × 3 block per flexible element, one spring
//! per joint or hub), so a static solve is two recursions along the arm and independent
//! 3 × 3 solves. The lowest modes come from subspace iteration on K⁻¹M in those
//! coordinates (M applied as Tᵀ M T), the dense form for tiny models, each eigenvalue the
//! Rayleigh quotient of its vector. Straight arms reproduce the single-link model of
//! [`crate::fem::System`] (the axial DOFs decouple).
//!
//! # Accuracy
//! In global coordinates the axial stiffness EA/h of every element (10⁶ times the bending
//! terms of a soft arm's lowest mode) is mixed into X and Y, and a factorisation of the
//! assembled K loses about nine digits to it (4e-10 … 7e-10 in f1 of seed 002's straight
//! arm, measured with such a factorisation). In chain coordinates no such cancellation
//! occurs: the straight 2 × 50-element arm matches the 100-element single link to 6e-16 at
//! any base angle, a one-link arm of 2000 elements to 2.2e-15, static tip deflections
//! PL³/3EI to 9e-16 (tests).

pub(crate) mod chain;
pub mod damping;
pub mod design;
pub mod eigen;
pub mod frame3d;
pub(crate) mod hessian;
pub mod response;
pub mod spatial;
pub mod spatial_stress;
pub mod stress;

use crate::error::{Error, Result};
use crate::fem::{BeamElement, Hub, Link, Payload};
use nalgebra::{DMatrix, Matrix6};
use rayon::prelude::*;

/// How two consecutive links are joined.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ArmJoint {
    /// The end sections are welded: translations and rotation shared.
    Rigid,
    /// A revolute joint with a torsional spring of this stiffness (N·m/rad, > 0), and the
    /// joint's own mass (kg, on the joint's translations) and rotary inertia (kg·m², on
    /// the outgoing link's rotation: the joint housing turning with it).
    Revolute {
        stiffness_nm_per_rad: f64,
        mass_kg: f64,
        inertia_kg_m2: f64,
    },
}

/// How the first link is held.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ArmBase {
    /// The first link's root is clamped.
    Clamped,
    /// The first link is clamped to a hub that turns about its axis, held by a torsional
    /// spring to the ground (N·m/rad; 0 for a free hub, whose arm then has a rigid-body
    /// mode that the eigensolver keeps out of the elastic modes it reports).
    Hub { hub: Hub, stiffness_nm_per_rad: f64 },
}

/// A planar arm.
#[derive(Clone, Debug, PartialEq)]
pub struct Arm {
    pub base: ArmBase,
    pub links: Vec<Link>,
    /// The joint between links i and i + 1 (one fewer than the links).
    pub joints: Vec<ArmJoint>,
    /// At the end of the last link.
    pub payload: Payload,
}

/// The lowest modes of an arm in one configuration.
#[derive(Clone, Debug)]
pub struct ArmModes {
    /// Eigenvalues λ = ω², ascending.
    pub eigenvalues: Vec<f64>,
    /// Mode shapes over the arm's DOFs, M-normalised.
    pub shapes: Vec<Vec<f64>>,
}

impl ArmModes {
    pub fn frequencies_hz(&self) -> Vec<f64> {
        self.eigenvalues
            .iter()
            .map(|l| l.max(0.0).sqrt() / (2.0 * std::f64::consts::PI))
            .collect()
    }
}

/// Contributions of global DOFs to an element's six local displacements
/// (u₁, w₁, θ₁, u₂, w₂, θ₂): `local = Σ column · q[dof]`.
pub(crate) struct ElementMap {
    entries: Vec<(usize, [f64; 6])>,
}

impl ElementMap {
    /// Add the local nodal forces `fe` to the global forces `f` (the transpose of
    /// [`ElementMap::gather`]: work-equivalent).
    fn scatter_forces(&self, fe: &nalgebra::Vector6<f64>, f: &mut [f64]) {
        for (d, c) in &self.entries {
            f[*d] += (0..6).map(|i| c[i] * fe[i]).sum::<f64>();
        }
    }

    /// The element's local displacements for global displacements `q`.
    fn gather(&self, q: &[f64]) -> nalgebra::Vector6<f64> {
        let mut u = nalgebra::Vector6::zeros();
        for (d, c) in &self.entries {
            for i in 0..6 {
                u[i] += c[i] * q[*d];
            }
        }
        u
    }
}

/// A point mass on a node's translations: its X and Y as combinations of DOFs, kg.
pub(crate) type CarriedMass = ([Vec<(usize, f64)>; 2], f64);

/// The assembled arm in one configuration.
pub struct ArmSystem {
    /// K, M and the rigid-body modes (a free hub's, a free joint's).
    pub(crate) pencil: eigen::Pencil,
    /// Every element's DOF map, links in order.
    pub(crate) maps: Vec<ElementMap>,
    /// Every element's K_e and M_e in its local (u, w, θ) order, links in order (a rigid
    /// link's K_e is not part of the arm).
    pub(crate) element_matrices: Vec<(Matrix6<f64>, Matrix6<f64>)>,
    /// The joint and hub springs k (θ₊ − θ₋)²/2: (the rotation before, where it can turn;
    /// the rotation after; k).
    pub(crate) springs: Vec<(Option<usize>, usize, f64)>,
    /// The tip's X and Y translations in the DOFs (each a combination, as a node that
    /// moves with a rigid link's root is).
    pub(crate) tip: [Vec<(usize, f64)>; 2],
    /// Every element's direction (cos, sin) in the base frame, links in order.
    pub(crate) directions: Vec<[f64; 2]>,
    /// Every element's end-node chain coordinates (δu, δw, δθ), links in order (None for
    /// a rigid link's elements).
    pub(crate) element_ends: Vec<Option<[usize; 3]>>,
    /// Point masses on translations (joint masses, the payload): their (X, Y) DOFs, kg.
    pub(crate) carried: Vec<CarriedMass>,
    /// Every joint's rotation DOFs (before it, where that end can turn, and after it); None
    /// for a rigid joint.
    pub(crate) joint_rotations: Vec<Option<(Option<usize>, usize)>>,
    /// The hub's rotation DOF.
    pub(crate) hub_rotation: Option<usize>,
}

/// A configuration of `count` finite joint angles (one per `what`).
fn check_configuration(angles_rad: &[f64], count: usize, what: &str) -> Result<()> {
    if angles_rad.len() != count {
        return Err(Error::invalid(
            "configuration",
            format!("{} joint angles for {count} {what}", angles_rad.len()),
        ));
    }
    if let Some(a) = angles_rad.iter().find(|a| !a.is_finite()) {
        return Err(Error::invalid(
            "configuration",
            format!("angle {a} is not finite"),
        ));
    }
    Ok(())
}

/// A static load on an arm: a force at the tip and a uniform acceleration (gravity) on
/// every mass, both in the base frame (2 components for a planar arm, 3 for a spatial
/// one). The deflection is measured along gravity where there is gravity, else along the
/// tip force.
#[derive(Clone, Debug, PartialEq)]
pub struct StaticLoad {
    pub tip_force_n: Vec<f64>,
    pub gravity_m_s2: Vec<f64>,
}

impl StaticLoad {
    pub fn tip_force(force_n: Vec<f64>) -> StaticLoad {
        let zero = vec![0.0; force_n.len()];
        StaticLoad {
            tip_force_n: force_n,
            gravity_m_s2: zero,
        }
    }

    fn has_gravity(&self) -> bool {
        self.gravity_m_s2.iter().any(|&g| g != 0.0)
    }

    /// The unit direction the deflection is measured along.
    fn direction(&self) -> Vec<f64> {
        let along = if self.has_gravity() {
            &self.gravity_m_s2
        } else {
            &self.tip_force_n
        };
        let norm = along.iter().map(|v| v * v).sum::<f64>().sqrt();
        along.iter().map(|v| v / norm).collect()
    }

    /// Both vectors of `dimension` finite components, not both zero.
    pub(crate) fn check(&self, dimension: usize) -> Result<()> {
        for (field, v) in [
            ("tip_force_n", &self.tip_force_n),
            ("gravity_m_s2", &self.gravity_m_s2),
        ] {
            if v.len() != dimension || v.iter().any(|x| !x.is_finite()) {
                return Err(Error::invalid(
                    field,
                    format!("must be {dimension} finite components, got {v:?}"),
                ));
            }
        }
        if !self.has_gravity() && self.tip_force_n.iter().all(|&f| f == 0.0) {
            return Err(Error::invalid(
                "tip_force_n",
                "no load: the tip force and gravity are zero",
            ));
        }
        Ok(())
    }
}

/// A static tip deflection with what its gradient needs.
#[derive(Clone, Debug)]
pub struct StaticResponse {
    /// δ = cᵀu, m.
    pub deflection_m: f64,
    /// u of K u = f.
    pub displacements: Vec<f64>,
    /// u in chain coordinates (see [`chain`]): every element's deformation, free of the
    /// rigid motion of its root.
    pub chain_displacements: Vec<f64>,
    /// w of K w = c.
    pub adjoint: Vec<f64>,
}

/// The frequencies (Hz) of `modes` in every configuration, in parallel, in input order.
fn sweep(
    configurations: &[Vec<f64>],
    modes: impl Fn(&[f64]) -> Result<ArmModes> + Sync,
) -> Result<Vec<Vec<f64>>> {
    configurations
        .par_iter()
        .map(|angles| Ok(modes(angles)?.frequencies_hz()))
        .collect()
}

impl Arm {
    /// The links that deform (the design's), in order.
    pub fn flexible_links(&self) -> impl Iterator<Item = &Link> {
        self.links.iter().filter(|l| !l.is_rigid())
    }

    pub fn validate(&self) -> Result<()> {
        if self.links.is_empty() {
            return Err(Error::invalid(
                "arm.links",
                "an arm needs at least one link",
            ));
        }
        if self.joints.len() + 1 != self.links.len() {
            return Err(Error::invalid(
                "arm.joints",
                format!(
                    "{} joints for {} links: give one between each pair",
                    self.joints.len(),
                    self.links.len()
                ),
            ));
        }
        for l in &self.links {
            l.validate()?;
        }
        for (i, j) in self.joints.iter().enumerate() {
            if let ArmJoint::Revolute {
                stiffness_nm_per_rad: k,
                mass_kg,
                inertia_kg_m2,
            } = j
            {
                if !(k.is_finite() && *k >= 0.0) {
                    return Err(Error::invalid(
                        format!("arm.joints[{i}].stiffness_nm_per_rad"),
                        format!("must be finite and not negative (0: a free joint), got {k}"),
                    ));
                }
                for (field, v) in [("mass_kg", mass_kg), ("inertia_kg_m2", inertia_kg_m2)] {
                    if !(v.is_finite() && *v >= 0.0) {
                        return Err(Error::invalid(
                            format!("arm.joints[{i}].{field}"),
                            format!("must be finite and not negative, got {v}"),
                        ));
                    }
                }
            }
        }
        if let ArmBase::Hub {
            hub,
            stiffness_nm_per_rad: k,
        } = self.base
        {
            if !(k.is_finite() && k >= 0.0) {
                return Err(Error::invalid(
                    "arm.base.stiffness_nm_per_rad",
                    format!("must be finite and not negative (0: a free hub), got {k}"),
                ));
            }
            if !(hub.inertia_kg_m2 >= 0.0 && hub.radius_m >= 0.0) {
                return Err(Error::invalid(
                    "arm.base.hub",
                    "inertia and radius must not be negative",
                ));
            }
        }
        Ok(())
    }

    /// Assemble K and M with the joint angles `angles_rad` (link i's angle to link i − 1,
    /// link 0's to the X axis).
    pub fn assemble(&self, angles_rad: &[f64]) -> Result<ArmSystem> {
        self.validate()?;
        check_configuration(angles_rad, self.links.len(), "links")?;
        let mut walk = Walk::default();
        let mut node = walk.base(self.base, angles_rad[0]);
        let hub_dof = walk.hub_dof;
        let mut absolute = 0.0;
        for (i, link) in self.links.iter().enumerate() {
            absolute += angles_rad[i];
            if i > 0 {
                walk.joint(self.joints[i - 1], &mut node)?;
            }
            let (c, s) = (absolute.cos(), absolute.sin());
            for &h in &link.element_lengths_m {
                node = walk.element(node, h, [c, s], link.is_rigid());
            }
        }
        let tip_node = node;
        let n = walk.next;
        let Walk {
            maps,
            mut springs,
            held,
            mut point_masses,
            mut chain,
            element_ends,
            joint_rotations,
            mut carried,
            directions,
            ..
        } = walk;
        let mut mass: Vec<(usize, usize, f64)> = Vec::new();
        // K_e and M_e of every element, kept for the statics, the stresses and the nodal K
        // of `dense_stiffness` (the solves need only the chain's blocks).
        let mut element_matrices: Vec<(Matrix6<f64>, Matrix6<f64>)> =
            Vec::with_capacity(maps.len());
        let mut e_global = 0;
        for link in &self.links {
            let element = link.element()?;
            for e in 0..link.n_elements() {
                let p = link.element_properties(e);
                let (ke, me) = frame_matrices(element.as_ref(), &p);
                if let Some(end) = element_ends[e_global] {
                    chain
                        .push_element(end, &ke)
                        .ok_or_else(|| Error::Singular {
                            reason: format!(
                                "element {} of a link has no positive-definite stiffness",
                                e + 1
                            ),
                        })?;
                }
                scatter(&mut mass, &maps[e_global], &me);
                element_matrices.push((ke, me));
                e_global += 1;
            }
        }
        if let ArmBase::Hub {
            hub,
            stiffness_nm_per_rad,
        } = self.base
        {
            let h = hub_dof.expect("hub DOF");
            springs.push((None, h, stiffness_nm_per_rad));
            mass.push((h, h, hub.inertia_kg_m2));
        }
        // The payload: a point mass on both translations of the tip node, its rotary
        // inertia on the rotation (offset along the last link's axis not modelled yet).
        for (axis, value) in [
            (0, self.payload.mass_kg),
            (1, self.payload.mass_kg),
            (2, self.payload.inertia_kg_m2),
        ] {
            point_masses.push((tip_node[axis].clone(), value));
        }
        carried.push((
            [tip_node[0].clone(), tip_node[1].clone()],
            self.payload.mass_kg,
        ));
        for (dofs, value) in &point_masses {
            for &(a, ca) in dofs {
                for &(b, cb) in dofs {
                    mass.push((a, b, value * ca * cb));
                }
            }
        }
        Ok(ArmSystem {
            pencil: eigen::Pencil::new(n, mass, held, chain),
            maps,
            element_matrices,
            springs,
            tip: [tip_node[0].clone(), tip_node[1].clone()],
            directions,
            element_ends,
            joint_rotations,
            hub_rotation: hub_dof,
            carried,
        })
    }

    /// The lowest `count` modes in the configuration `angles_rad`.
    pub fn modes(&self, angles_rad: &[f64], count: usize) -> Result<ArmModes> {
        self.assemble(angles_rad)?.lowest_modes(count)
    }

    /// The lowest `count` frequencies (Hz) in every configuration, computed in parallel;
    /// the result is in the order of `configurations` whatever the thread count.
    pub fn configuration_sweep(
        &self,
        configurations: &[Vec<f64>],
        count: usize,
    ) -> Result<Vec<Vec<f64>>> {
        sweep(configurations, |angles| self.modes(angles, count))
    }
}

/// Global (X, Y, θ) of a node: each a combination of DOFs (empty where the node is held).
type NodeDofs = [Vec<(usize, f64)>; 3];

/// The arm's DOFs, maps and chain as [`Arm::assemble`] walks from the base to the tip.
///
/// DOF numbering, node by node: the hub angle first (if any); a link's root node is the
/// previous link's tip node (translations shared), with its own rotation after a revolute
/// joint. A rigid link adds no DOFs: its nodes move with its root.
#[derive(Default)]
struct Walk {
    /// The next DOF to number.
    next: usize,
    hub_dof: Option<usize>,
    maps: Vec<ElementMap>,
    springs: Vec<(Option<usize>, usize, f64)>,
    /// The mechanisms: a free hub, and every free joint, turn everything outboard rigidly
    /// about their pivot; K is singular along each. In chain coordinates each is its own
    /// rotation, which the solves hold.
    held: Vec<usize>,
    /// Lumped terms value·(Σ c q)² of the kinetic energy: joint masses and inertias.
    point_masses: Vec<(Vec<(usize, f64)>, f64)>,
    /// The same arm in chain coordinates (see [`chain`]).
    chain: chain::Chain,
    element_ends: Vec<Option<[usize; 3]>>,
    joint_rotations: Vec<Option<(Option<usize>, usize)>>,
    /// Point masses on translations (joints, payload), for loads: (X, Y) DOFs, kg.
    carried: Vec<CarriedMass>,
    /// Every element's direction (cos, sin) in the base frame.
    directions: Vec<[f64; 2]>,
}

impl Walk {
    fn fresh(&mut self) -> usize {
        self.next += 1;
        self.next - 1
    }

    /// The root node of the first link: held by a clamped base, on the hub's rim (at
    /// the first link's angle) for a hub.
    fn base(&mut self, base: ArmBase, angle: f64) -> NodeDofs {
        match base {
            ArmBase::Clamped => [vec![], vec![], vec![]],
            ArmBase::Hub {
                hub,
                stiffness_nm_per_rad,
            } => {
                let h = self.fresh();
                self.hub_dof = Some(h);
                self.chain.steps.push(chain::Step::Rotation {
                    before: vec![],
                    dof: h,
                });
                self.chain.blocks.push(chain::Block::Spring {
                    dof: h,
                    stiffness: stiffness_nm_per_rad,
                });
                let (rx, ry) = (hub.radius_m * angle.cos(), hub.radius_m * angle.sin());
                if stiffness_nm_per_rad == 0.0 {
                    self.held.push(h);
                }
                // θ_h × r = θ_h (−r_y, r_x).
                [vec![(h, -ry)], vec![(h, rx)], vec![(h, 1.0)]]
            }
        }
    }

    /// The joint at `node` (the previous link's tip): a revolute joint gives the next
    /// link its own rotation, its spring (or a held mechanism) and its mass and inertia.
    fn joint(&mut self, joint: ArmJoint, node: &mut NodeDofs) -> Result<()> {
        let ArmJoint::Revolute {
            stiffness_nm_per_rad,
            mass_kg,
            inertia_kg_m2,
        } = joint
        else {
            self.joint_rotations.push(None);
            return Ok(());
        };
        self.point_masses.push((node[0].clone(), mass_kg));
        self.point_masses.push((node[1].clone(), mass_kg));
        self.carried
            .push(([node[0].clone(), node[1].clone()], mass_kg));
        let before = node[2].clone();
        let after = self.fresh();
        // The end before the joint rotates with its own DOF, or is held.
        let own = match before.as_slice() {
            [] => None,
            [(b, a)] if *a == 1.0 => Some(*b),
            _ => {
                return Err(Error::invalid(
                    "arm.joints",
                    "a revolute joint needs a link end that can rotate",
                ))
            }
        };
        self.chain.steps.push(chain::Step::Rotation {
            before: before.clone(),
            dof: after,
        });
        self.chain.blocks.push(chain::Block::Spring {
            dof: after,
            stiffness: stiffness_nm_per_rad,
        });
        self.joint_rotations.push(Some((own, after)));
        if stiffness_nm_per_rad > 0.0 {
            self.springs.push((own, after, stiffness_nm_per_rad));
        } else {
            self.held.push(after);
        }
        self.point_masses.push((vec![(after, 1.0)], inertia_kg_m2));
        node[2] = vec![(after, 1.0)];
        Ok(())
    }

    /// An element of length `h` along `(c, s)` from `node`; returns its end node.
    fn element(&mut self, node: NodeDofs, h: f64, [c, s]: [f64; 2], rigid: bool) -> NodeDofs {
        self.directions.push([c, s]);
        let end: NodeDofs = if rigid {
            self.element_ends.push(None);
            // u_end = u + θ × d with d = h (c, s): (X − h s θ, Y + h c θ, θ).
            let shifted = |base: &[(usize, f64)], by: f64| -> Vec<(usize, f64)> {
                base.iter()
                    .copied()
                    .chain(node[2].iter().map(|&(d, a)| (d, a * by)))
                    .collect()
            };
            [
                shifted(&node[0], -h * s),
                shifted(&node[1], h * c),
                node[2].clone(),
            ]
        } else {
            let end = [self.fresh(), self.fresh(), self.fresh()];
            self.chain.steps.push(chain::Step::Node {
                root: node.clone(),
                span: [h * c, h * s],
                axis: [c, s],
                dofs: end,
            });
            self.element_ends.push(Some(end));
            [
                vec![(end[0], 1.0)],
                vec![(end[1], 1.0)],
                vec![(end[2], 1.0)],
            ]
        };
        self.maps.push(element_map(&node, &end, [c, s]));
        end
    }
}

/// `visit(k, link, e, element)` for element e of every flexible link (the design
/// variables), in order, k the element's index among all the arm's elements (rigid links'
/// elements are passed over; their element kinds were checked when the arm was
/// assembled).
fn design_elements<T>(
    arm: &Arm,
    mut visit: impl FnMut(usize, &Link, usize, &dyn BeamElement) -> T,
) -> Vec<T> {
    let mut out = Vec::new();
    let mut k = 0;
    for link in &arm.links {
        if link.is_rigid() {
            k += link.n_elements();
            continue;
        }
        let element = link.element().expect("validated when assembled");
        for e in 0..link.n_elements() {
            out.push(visit(k, link, e, element.as_ref()));
            k += 1;
        }
    }
    out
}

/// The map of an element from `node` to `end` along `(c, s)`: its local (u, w, θ) at both
/// ends, u = c X + s Y, w = −s X + c Y, as combinations of DOFs.
fn element_map(node: &NodeDofs, end: &NodeDofs, [c, s]: [f64; 2]) -> ElementMap {
    let mut entries: Vec<(usize, [f64; 6])> = Vec::new();
    for (side, dofs) in [(0usize, node), (3usize, end)] {
        for &(d, a) in &dofs[0] {
            let mut col = [0.0; 6];
            col[side] = c * a;
            col[side + 1] = -s * a;
            entries.push((d, col));
        }
        for &(d, a) in &dofs[1] {
            let mut col = [0.0; 6];
            col[side] = s * a;
            col[side + 1] = c * a;
            entries.push((d, col));
        }
        for &(d, a) in &dofs[2] {
            let mut col = [0.0; 6];
            col[side + 2] = a;
            entries.push((d, col));
        }
    }
    ElementMap { entries }
}

/// K_e and M_e of the planar frame element in its local (u, w, θ) order: the bending
/// element on (w, θ) and the axial bar on u.
fn frame_matrices(
    element: &dyn BeamElement,
    p: &crate::fem::ElementProperties,
) -> (Matrix6<f64>, Matrix6<f64>) {
    frame_of(
        &element.stiffness(p),
        &element.mass(p),
        p.youngs_modulus_pa * p.section.area_m2 / p.length_m,
        p.density_kg_m3 * p.section.area_m2 * p.length_m,
    )
}

/// ∂K_e/∂x and ∂M_e/∂x of the frame element (the design derivatives of the section's A
/// and I, through the bending element's own derivatives and the bar's EA/h, ρAh).
pub(crate) fn frame_derivatives(
    element: &dyn BeamElement,
    p: &crate::fem::ElementProperties,
) -> (Matrix6<f64>, Matrix6<f64>) {
    frame_of(
        &element.stiffness_derivative(p),
        &element.mass_derivative(p),
        p.youngs_modulus_pa * p.section.d_area / p.length_m,
        p.density_kg_m3 * p.section.d_area * p.length_m,
    )
}

/// The frame element's 6 × 6 matrices from the bending element's 4 × 4 ones (on w, θ)
/// and the bar's stiffness `ea` = EA/h and mass `rah` = ρAh (on u): the bar's stiffness
/// is ea·[[1, −1], [−1, 1]], its consistent mass rah/6·[[2, 1], [1, 2]].
fn frame_of(
    kb: &nalgebra::Matrix4<f64>,
    mb: &nalgebra::Matrix4<f64>,
    ea: f64,
    rah: f64,
) -> (Matrix6<f64>, Matrix6<f64>) {
    let bending = [1usize, 2, 4, 5];
    let mut k = Matrix6::zeros();
    let mut m = Matrix6::zeros();
    for (i, &a) in bending.iter().enumerate() {
        for (j, &b) in bending.iter().enumerate() {
            k[(a, b)] = kb[(i, j)];
            m[(a, b)] = mb[(i, j)];
        }
    }
    for (a, b, kv, mv) in [
        (0, 0, 1.0, 2.0),
        (3, 3, 1.0, 2.0),
        (0, 3, -1.0, 1.0),
        (3, 0, -1.0, 1.0),
    ] {
        k[(a, b)] += ea * kv;
        m[(a, b)] += rah * mv / 6.0;
    }
    (k, m)
}

/// The entries c_jᵀ A_e c_i of the element's contribution over the map's columns (both
/// triangles alike).
fn scatter(a: &mut Vec<(usize, usize, f64)>, map: &ElementMap, ae: &Matrix6<f64>) {
    for (di, ci) in &map.entries {
        let ci = nalgebra::Vector6::from_column_slice(ci);
        let aci = ae * ci;
        for (dj, cj) in &map.entries {
            let cj = nalgebra::Vector6::from_column_slice(cj);
            a.push((*dj, *di, cj.dot(&aci)));
        }
    }
}

impl ArmSystem {
    pub fn n_dofs(&self) -> usize {
        self.pencil.n
    }

    /// The lowest `count` modes (see [`eigen::Pencil::lowest_modes`]).
    pub fn lowest_modes(&self, count: usize) -> Result<ArmModes> {
        self.pencil.lowest_modes(count)
    }

    /// The lowest `count` modes by the solver chosen (see [`eigen::ArmEigensolver`]).
    pub fn lowest_modes_by(&self, count: usize, solver: eigen::ArmEigensolver) -> Result<ArmModes> {
        self.pencil.lowest_modes_by(count, solver)
    }

    /// The static tip deflection under `load`: the tip's displacement along the load's
    /// direction, δ = cᵀu with K u = f, m; with the displacements u and the adjoint w of
    /// K w = c, from which its gradient follows (see [`ArmSystem::deflection_gradient`]).
    pub fn tip_deflection(&self, load: &StaticLoad) -> Result<StaticResponse> {
        load.check(2)?;
        let n = self.pencil.n;
        let mut f = vec![0.0; n];
        let mut c = vec![0.0; n];
        let direction = load.direction();
        for (axis, dofs) in self.tip.iter().enumerate() {
            for &(d, k) in dofs {
                f[d] += k * load.tip_force_n[axis];
                c[d] += k * direction[axis];
            }
        }
        if load.has_gravity() {
            let a = &load.gravity_m_s2;
            for (e, (_, me)) in self.element_matrices.iter().enumerate() {
                self.maps[e].scatter_forces(&(me * self.local_acceleration(e, a)), &mut f);
            }
            for (dofs, m) in &self.carried {
                for (axis, combination) in dofs.iter().enumerate() {
                    for &(d, k) in combination {
                        f[d] += k * m * a[axis];
                    }
                }
            }
        }
        let mut solved = self.pencil.static_displacements(&[f, c])?;
        let (_, w) = solved.pop().expect("two solves");
        let (chain_u, u) = solved.pop().expect("two solves");
        let c_u: f64 = self
            .tip
            .iter()
            .enumerate()
            .map(|(axis, dofs)| dofs.iter().map(|&(d, k)| k * u[d]).sum::<f64>() * direction[axis])
            .sum();
        Ok(StaticResponse {
            deflection_m: c_u,
            displacements: u,
            chain_displacements: chain_u,
            adjoint: w,
        })
    }

    /// Every element's local nodal accelerations under the uniform acceleration `a`.
    fn local_acceleration(&self, e: usize, a: &[f64]) -> nalgebra::Vector6<f64> {
        let [c, s] = self.directions[e];
        let (along, across) = (c * a[0] + s * a[1], -s * a[0] + c * a[1]);
        nalgebra::Vector6::new(along, across, 0.0, along, across, 0.0)
    }

    /// ∂δ/∂x_e = w_eᵀ(∂M_e/∂x_e a_e) − w_eᵀ(∂K_e/∂x_e)u_e over the flexible links'
    /// elements (the first term where the load has gravity: self-weight grows with the
    /// section).
    pub fn deflection_gradient(
        &self,
        arm: &Arm,
        load: &StaticLoad,
        r: &StaticResponse,
    ) -> Vec<f64> {
        self.design_forms(arm, |k, dk, dm| {
            let map = &self.maps[k];
            let (w, u) = (map.gather(&r.adjoint), map.gather(&r.displacements));
            let mut g = -(w.transpose() * dk * u)[(0, 0)];
            if load.has_gravity() {
                let a = self.local_acceleration(k, &load.gravity_m_s2);
                g += (w.transpose() * dm * a)[(0, 0)];
            }
            g
        })
    }

    /// `form(k, ∂K_e/∂x_e, ∂M_e/∂x_e)` for every element of the flexible links (the
    /// design variables), in order, k the element's index among all the arm's elements
    /// (rigid links' elements are passed over).
    pub(crate) fn design_forms(
        &self,
        arm: &Arm,
        form: impl Fn(usize, &Matrix6<f64>, &Matrix6<f64>) -> f64,
    ) -> Vec<f64> {
        design_elements(arm, |k, link, e, element| {
            let (dk, dm) = frame_derivatives(element, &link.element_properties(e));
            form(k, &dk, &dm)
        })
    }

    /// The rotation of joint `joint` (numbered as the joint angles: 1 the base's hub, k ≥ 2
    /// the joint between links k − 1 and k) in the displacements `q`: a revolute joint's
    /// relative rotation, the hub's own.
    pub fn joint_relative_rotation(&self, joint: usize, q: &[f64]) -> Result<f64> {
        let pattern = self.joint_pattern(joint, "joint")?;
        Ok(pattern.iter().map(|&(d, s)| s * q[d]).sum())
    }

    /// Joint `joint`'s rotation (numbered as [`ArmSystem::joint_relative_rotation`]) as
    /// (DOF, ±1) entries: the moment pair a torque or a damper there acts through. Errors
    /// name `field`.
    pub(crate) fn joint_pattern(&self, joint: usize, field: &str) -> Result<Vec<(usize, f64)>> {
        match joint {
            0 => Err(Error::invalid(field, "joints count from 1 (1: the base)")),
            1 => {
                let hub = self
                    .hub_rotation
                    .ok_or_else(|| Error::invalid(field, "a clamped base has no hub"))?;
                Ok(vec![(hub, 1.0)])
            }
            j => match self.joint_rotations.get(j - 2) {
                Some(Some((own, after))) => {
                    let mut b = vec![(*after, 1.0)];
                    b.extend(own.map(|o| (o, -1.0)));
                    Ok(b)
                }
                Some(None) => Err(Error::invalid(field, format!("joint {j} is rigid"))),
                None => Err(Error::invalid(
                    field,
                    format!("joints run from 1 to {}", self.joint_rotations.len() + 1),
                )),
            },
        }
    }

    /// K in nodal DOFs as a dense matrix, assembled from the elements and springs (for
    /// tests and small exports: the solves work with the chain's blocks).
    pub fn dense_stiffness(&self) -> DMatrix<f64> {
        eigen::dense(self.pencil.n, &self.stiffness_entries())
    }

    /// K in nodal DOFs as (row, column, value) entries (duplicates not summed): the
    /// flexible elements' and the joint and hub springs'.
    pub(crate) fn stiffness_entries(&self) -> Vec<(usize, usize, f64)> {
        let mut entries = Vec::new();
        for ((ke, _), (map, end)) in self
            .element_matrices
            .iter()
            .zip(self.maps.iter().zip(&self.element_ends))
        {
            if end.is_some() {
                scatter(&mut entries, map, ke);
            }
        }
        for &(a, b, k) in &self.springs {
            entries.push((b, b, k));
            if let Some(a) = a {
                entries.extend([(a, a, k), (a, b, -k), (b, a, -k)]);
            }
        }
        entries
    }

    /// ∂²λ/∂x_i∂x_j over the flexible links' design values for every mode of `modes`
    /// (λ, its M-normalised mode, its gradient over them; see [`hessian`]). The element
    /// derivatives and K's entries are the same for every mode and made once: ∂²K_e/∂x²,
    /// ∂²M_e/∂x² by central differences of the analytic first derivatives.
    pub(crate) fn eigenvalue_hessians(
        &self,
        arm: &Arm,
        modes: &[(f64, &[f64], Vec<f64>)],
    ) -> Result<Vec<DMatrix<f64>>> {
        use hessian::{VariableTerms, ELEMENT_STEP};
        let n = self.pencil.n;
        let elements = design_elements(arm, |k, link, e, element| {
            let x = link.design[e];
            let h = ELEMENT_STEP * x;
            let at = |x: f64| frame_derivatives(element, &link.element_properties_at(e, x));
            let (dk, dm) = frame_derivatives(element, &link.element_properties(e));
            let ((kp, mp), (km, mm)) = (at(x + h), at(x - h));
            (k, dk, dm, (kp - km) / (2.0 * h), (mp - mm) / (2.0 * h))
        });
        let stiffness = self.stiffness_entries();
        modes
            .iter()
            .map(|(lambda, phi, gradient)| {
                let terms: Vec<VariableTerms> = elements
                    .iter()
                    .map(|(k, dk, dm, d2k, d2m)| {
                        let u = self.maps[*k].gather(phi);
                        let mut force = vec![0.0; n];
                        self.maps[*k].scatter_forces(&((dk - dm * *lambda) * u), &mut force);
                        VariableTerms {
                            force,
                            mass_form: (u.transpose() * dm * u)[(0, 0)],
                            second_form: (u.transpose() * (d2k - d2m * *lambda) * u)[(0, 0)],
                        }
                    })
                    .collect();
                hessian::eigenvalue_hessian(
                    n,
                    (&stiffness, &self.pencil.mass),
                    (*lambda, phi),
                    gradient,
                    &terms,
                )
            })
            .collect()
    }

    /// M as a dense matrix.
    pub fn dense_mass(&self) -> DMatrix<f64> {
        eigen::dense(self.pencil.n, &self.pencil.mass)
    }

    /// The chain map T (nodal q = T c) and the block-diagonal chain stiffness K_c =
    /// Tᵀ K T, dense (for tests: see [`chain`]).
    pub fn dense_chain(&self) -> (DMatrix<f64>, DMatrix<f64>) {
        (
            self.pencil.dense_chain_map(),
            self.pencil.dense_chain_stiffness(),
        )
    }
}
