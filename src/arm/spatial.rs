//! Spatial arms: flexible links in series in three dimensions, each meshed with the spatial
//! frame element of [`super::frame3d`], joined by revolute joints that are welded or held
//! by six-DOF spring sets, on a clamped base, with a payload at the end.
//!
//! # Kinematics
//! The configuration is the product of exponentials of the joints: joint j turns by θ_j
//! about its axis a_j (given in the base frame with every angle zero), and the link i's
//! orientation is Q_i = R(a₁, θ₁) R(a₂, θ₂) ⋯ R(a_k, θ_k) over the joints up to and
//! including those at link i's root. The link's axis is then Q_i d_i and its section's z
//! axis Q_i z_i. Joint j's axis in space is R(a₁, θ₁) ⋯ R(a_{j−1}, θ_{j−1}) a_j. Positions
//! do not enter K and M (no gravity or prestress here), only these orientations.
//!
//! # Joints
//! A joint sits at the root of the link it drives; several joints at one root (a waist and
//! a shoulder) act in series, with a massless node between their springs. A sprung joint
//! couples the two nodes by k_t on every translation, k_drive on the rotation about its
//! axis and k_tilt on the rotations about the two directions across it:
//! K_rot = k_tilt I + (k_drive − k_tilt) â âᵀ. A welded joint shares the node. A link with
//! no joint at its root is welded to the previous link; the first link with none is
//! clamped to the ground.
//!
//! # Accuracy
//! As for the planar arm, the solves work in chain coordinates (see [`super::chain`]): an
//! element's end node relative to the rigid extension of its root in the element's axes,
//! a sprung joint's outboard node relative to its inboard one in a frame along the joint's
//! axis. K is then block diagonal (a 6 × 6 block per element, six springs per joint), and
//! neither the axial stiffness nor stiff joint springs cost digits: a 2000-element link
//! pointing along a skew direction has the single link's frequencies to 2.5e-15 and
//! PL³/3EI to 1.4e-14 (tests; 4.5e-8 at 400 elements when K was factorised in global
//! coordinates).
//!
//! # Rigid links
//! A link of [`BeamTheory::Rigid`] is a rigid body: its elements keep their consistent
//! mass and have no stiffness, and each of its nodes is the rigid extension of the node
//! before it, its six chain coordinates zero in every motion (a `Rigid6` block of the
//! chain: the solves set them to zero and the eigensolvers work on the others).
//!
//! # Free joints
//! A sprung joint without drive stiffness turns freely: everything outboard of it turning
//! about its axis is a rigid-body mode, which the eigensolver holds and deflates (as for
//! the planar arm), so only elastic modes are reported. In chain coordinates that mode is
//! the joint's own turning, one coordinate.

use super::chain::{Block, Chain, Step};
use super::eigen::Pencil;
use super::frame3d::{self, FrameElementData, FrameSection, Matrix12};
use super::ArmModes;
use super::{StaticLoad, StaticResponse};
use crate::error::{Error, Result};
use crate::fem::{BeamElement, BeamTheory, EulerBernoulli, Payload};
use nalgebra::{Matrix3, Rotation3, Unit, Vector3};

/// One flexible link of a spatial arm, meshed into equal elements.
#[derive(Clone, Debug, PartialEq)]
pub struct SpatialLink {
    pub length_m: f64,
    pub youngs_modulus_pa: f64,
    pub shear_modulus_pa: f64,
    pub density_kg_m3: f64,
    /// The reference section; element e's is scaled by `scales[e]`.
    pub section: FrameSection,
    pub theory: BeamTheory,
    /// The link's axis at zero joint angles, in the base frame.
    pub direction: [f64; 3],
    /// The section's z axis (the direction of deflection that I_y resists) at zero joint
    /// angles; only its part across `direction` counts.
    pub z_axis: [f64; 3],
    /// The section scale of every element (its count is the link's element count).
    pub scales: Vec<f64>,
}

impl SpatialLink {
    pub fn n_elements(&self) -> usize {
        self.scales.len()
    }

    /// Whether the link is a rigid body ([`BeamTheory::Rigid`]): its elements lend their
    /// consistent mass (the body's exact kinetic energy in rigid motion) and no stiffness.
    pub fn is_rigid(&self) -> bool {
        self.theory == BeamTheory::Rigid
    }

    pub fn element_length_m(&self) -> f64 {
        self.length_m / self.n_elements() as f64
    }

    /// The mass of element e per unit of its scale: ρ A₀ h.
    pub fn element_mass_per_scale(&self) -> f64 {
        self.density_kg_m3 * self.section.area_m2 * self.element_length_m()
    }

    pub fn mass_kg(&self) -> f64 {
        self.element_mass_per_scale() * self.scales.iter().sum::<f64>()
    }

    pub(crate) fn element_data(&self, e: usize) -> FrameElementData {
        FrameElementData {
            length_m: self.element_length_m(),
            youngs_modulus_pa: self.youngs_modulus_pa,
            shear_modulus_pa: self.shear_modulus_pa,
            density_kg_m3: self.density_kg_m3,
            reference: self.section,
            scale: self.scales[e],
        }
    }

    pub(crate) fn bending_element(&self) -> Box<dyn BeamElement> {
        match self.theory {
            BeamTheory::EulerBernoulli | BeamTheory::Rigid => Box::new(EulerBernoulli),
            BeamTheory::Timoshenko { shear_coefficient } => {
                Box::new(crate::fem::timoshenko::Timoshenko {
                    shear_modulus_pa: self.shear_modulus_pa,
                    shear_coefficient,
                })
            }
        }
    }
}

/// How a joint holds its two sides.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SpatialJointKind {
    /// Welded: the two sides share every DOF.
    Rigid,
    /// Six springs: translations (N/m, the same in every direction), rotation about the
    /// joint's axis (the drive, N·m/rad) and about the two directions across it (N·m/rad).
    Sprung {
        translational_n_per_m: f64,
        drive_nm_per_rad: f64,
        tilt_nm_per_rad: f64,
        /// The joint's own mass (kg, on the outboard node's translations) and rotary
        /// inertia (kg·m², on its rotations: the housing turning with the outboard link).
        /// A free joint with inertia at the base is a hub.
        mass_kg: f64,
        inertia_kg_m2: f64,
    },
}

/// A revolute joint at the root of link `link` (0-based).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpatialJoint {
    pub link: usize,
    /// The joint's axis at zero joint angles, in the base frame.
    pub axis: [f64; 3],
    pub kind: SpatialJointKind,
}

/// A spatial arm on a clamped base.
#[derive(Clone, Debug, PartialEq)]
pub struct SpatialArm {
    pub links: Vec<SpatialLink>,
    /// In chain order (non-decreasing `link`).
    pub joints: Vec<SpatialJoint>,
    /// At the end of the last link: its mass on the translations, its rotary inertia on
    /// the three rotations (a body of equal principal moments).
    pub payload: Payload,
}

/// An element's place in the arm: the global DOF of each local DOF's global counterpart
/// (None where the node is clamped) and its rotation R (local = R global, per node and
/// per translation or rotation triple).
pub(crate) struct ElementPlace {
    dofs: [Option<usize>; 12],
    rotation: Matrix3<f64>,
}

impl ElementPlace {
    /// The end node's six DOFs (every element's end is a node of the arm), which are also
    /// its chain coordinates.
    pub(crate) fn end_node_dofs(&self) -> [usize; 6] {
        std::array::from_fn(|i| self.dofs[6 + i].expect("an element's end is a node"))
    }

    /// The element's local displacements for global displacements `q`.
    pub(crate) fn local(&self, q: &[f64]) -> nalgebra::SVector<f64, 12> {
        let mut u = nalgebra::SVector::<f64, 12>::zeros();
        for block in 0..4 {
            let g = Vector3::from_fn(|i, _| self.dofs[3 * block + i].map_or(0.0, |d| q[d]));
            let l = self.rotation * g;
            for i in 0..3 {
                u[3 * block + i] = l[i];
            }
        }
        u
    }

    /// The element's local nodal accelerations (translations only) under the uniform
    /// acceleration `a` (base frame).
    pub(crate) fn local_acceleration(&self, a: &Vector3<f64>) -> nalgebra::SVector<f64, 12> {
        let l = self.rotation * a;
        let mut out = nalgebra::SVector::<f64, 12>::zeros();
        for block in [0, 2] {
            for i in 0..3 {
                out[3 * block + i] = l[i];
            }
        }
        out
    }

    /// Add the local nodal forces `fe` to the global forces `f` (the transpose of
    /// [`ElementPlace::local`]).
    fn scatter_forces(&self, fe: &nalgebra::SVector<f64, 12>, f: &mut [f64]) {
        for block in 0..4 {
            let l = Vector3::new(fe[3 * block], fe[3 * block + 1], fe[3 * block + 2]);
            let g = self.rotation.transpose() * l;
            for i in 0..3 {
                if let Some(d) = self.dofs[3 * block + i] {
                    f[d] += g[i];
                }
            }
        }
    }

    /// Add Tᵀ A_e T, the element matrix `ae` (local) in global DOFs, to `out`.
    fn scatter(&self, ae: &Matrix12, out: &mut Vec<(usize, usize, f64)>) {
        let t = self.transformation();
        let ag = t.transpose() * ae * t;
        for r in 0..12 {
            let Some(gr) = self.dofs[r] else { continue };
            for c in 0..12 {
                let Some(gc) = self.dofs[c] else { continue };
                if ag[(r, c)] != 0.0 {
                    out.push((gr, gc, ag[(r, c)]));
                }
            }
        }
    }

    /// The 12 × 12 transformation T with u_local = T u_global.
    fn transformation(&self) -> Matrix12 {
        let mut t = Matrix12::zeros();
        for block in 0..4 {
            t.fixed_view_mut::<3, 3>(3 * block, 3 * block)
                .copy_from(&self.rotation);
        }
        t
    }
}

/// The assembled spatial arm in one configuration.
pub struct SpatialSystem {
    pub(crate) pencil: Pencil,
    pub(crate) places: Vec<ElementPlace>,
    /// Every element's K_e (zero for a rigid link's) and M_e in its local DOFs, elements
    /// in order: for the statics' self-weight, the stresses and the nodal K of
    /// `dense_pencil` (the solves need only the chain's blocks).
    pub(crate) element_stiffness: Vec<Matrix12>,
    pub(crate) element_mass: Vec<Matrix12>,
    joint_springs: Vec<JointSprings>,
    /// The tip node (its DOFs 6 tip … 6 tip + 5).
    pub(crate) tip: usize,
    /// Point masses on translations (joint masses, the payload): node, kg.
    pub(crate) carried: Vec<(usize, f64)>,
    /// Every joint's drive: the inboard node (None: the ground), the outboard node and the
    /// axis in space; None for a welded joint.
    pub(crate) joint_drives: Vec<Option<Drive>>,
}

/// A sprung joint's springs: the inboard and outboard nodes' DOFs (None where held) and
/// the translational and rotational blocks (base frame) on their differences.
type JointSprings = ([Option<usize>; 6], [Option<usize>; 6], [Matrix3<f64>; 2]);

/// A sprung joint's drive: the inboard node (None: the ground), the outboard node, the
/// axis in space.
pub(crate) type Drive = (Option<usize>, usize, Vector3<f64>);

/// The load's gravity as a vector (three components, checked by `StaticLoad::check`).
fn gravity_vector(load: &StaticLoad) -> Vector3<f64> {
    Vector3::from_column_slice(&load.gravity_m_s2)
}

fn vector(v: [f64; 3]) -> Vector3<f64> {
    Vector3::new(v[0], v[1], v[2])
}

/// An orthonormal frame (as rows) whose row `k` is the unit vector `axis`: a joint's chain
/// coordinates, in which its springs are diagonal. Exactly the identity for an axis along
/// a base axis k.
fn joint_frame(axis: &Vector3<f64>, k: usize) -> Matrix3<f64> {
    let j = axis.iamin();
    let mut across = -axis * axis[j];
    across[j] += 1.0;
    let across = across.normalize();
    let third = axis.cross(&across);
    let mut others = [across, third].into_iter();
    let mut frame = Matrix3::zeros();
    for r in 0..3 {
        let row = if r == k {
            *axis
        } else {
            others.next().expect("two rows across the axis")
        };
        frame.set_row(r, &row.transpose());
    }
    frame
}

fn rotation(axis: Vector3<f64>, angle: f64) -> Matrix3<f64> {
    Rotation3::from_axis_angle(&Unit::new_normalize(axis), angle).into_inner()
}

impl SpatialArm {
    pub fn validate(&self) -> Result<()> {
        if self.links.is_empty() {
            return Err(Error::invalid(
                "spatial_arm.links",
                "an arm needs at least one link",
            ));
        }
        for (i, l) in self.links.iter().enumerate() {
            let f = |name: &str| format!("spatial_arm.links[{i}].{name}");
            for (name, v) in [
                ("length_m", l.length_m),
                ("material.youngs_modulus_pa", l.youngs_modulus_pa),
                ("material.shear_modulus_pa", l.shear_modulus_pa),
                ("material.density_kg_m3", l.density_kg_m3),
                ("section.area_m2", l.section.area_m2),
                ("section.iy_m4", l.section.iy_m4),
                ("section.iz_m4", l.section.iz_m4),
                ("section.torsion_m4", l.section.torsion_m4),
            ] {
                if !(v.is_finite() && v > 0.0) {
                    return Err(Error::invalid(
                        f(name),
                        format!("must be positive and finite, got {v}"),
                    ));
                }
            }
            if l.scales.is_empty() {
                return Err(Error::invalid(f("elements"), "must be at least 1"));
            }
            if let Some(s) = l.scales.iter().find(|s| !(s.is_finite() && **s > 0.0)) {
                return Err(Error::invalid(
                    f("scales"),
                    format!("section scales must be positive, got {s}"),
                ));
            }
            let d = vector(l.direction);
            if !(d.iter().all(|v| v.is_finite()) && d.norm() > 0.0) {
                return Err(Error::invalid(
                    f("direction"),
                    "must be a nonzero, finite vector",
                ));
            }
            let z = vector(l.z_axis);
            if !(z.iter().all(|v| v.is_finite())
                && d.normalize().cross(&z).norm() > 1e-6 * z.norm())
            {
                return Err(Error::invalid(
                    f("z_axis"),
                    "must be finite and not along the link's direction",
                ));
            }
        }
        let mut previous = 0;
        for (j, joint) in self.joints.iter().enumerate() {
            let f = |name: &str| format!("spatial_arm.joints[{j}].{name}");
            if joint.link >= self.links.len() || joint.link < previous {
                return Err(Error::invalid(
                    f("link"),
                    format!(
                        "joints go in chain order onto links 1 … {}; got link {} after link {}",
                        self.links.len(),
                        joint.link + 1,
                        previous + 1
                    ),
                ));
            }
            previous = joint.link;
            let a = vector(joint.axis);
            if !(a.iter().all(|v| v.is_finite()) && a.norm() > 0.0) {
                return Err(Error::invalid(
                    f("axis"),
                    "must be a nonzero, finite vector",
                ));
            }
            if let SpatialJointKind::Sprung {
                translational_n_per_m,
                drive_nm_per_rad,
                tilt_nm_per_rad,
                mass_kg,
                inertia_kg_m2,
            } = joint.kind
            {
                for (name, v) in [("mass_kg", mass_kg), ("inertia_kg_m2", inertia_kg_m2)] {
                    if !(v.is_finite() && v >= 0.0) {
                        return Err(Error::invalid(
                            f(name),
                            format!("must be finite and not negative, got {v}"),
                        ));
                    }
                }
                for (name, v) in [
                    ("translational_stiffness_n_per_m", translational_n_per_m),
                    ("tilt_stiffness_nm_per_rad", tilt_nm_per_rad),
                ] {
                    if !(v.is_finite() && v > 0.0) {
                        return Err(Error::invalid(
                            f(name),
                            format!("must be positive and finite, got {v}"),
                        ));
                    }
                }
                if !(drive_nm_per_rad.is_finite() && drive_nm_per_rad >= 0.0) {
                    return Err(Error::invalid(
                        f("drive_stiffness_nm_per_rad"),
                        format!(
                            "must be finite and not negative (0: a free joint), got {drive_nm_per_rad}"
                        ),
                    ));
                }
            }
        }
        for (name, v) in [
            ("spatial_arm.payload.mass_kg", self.payload.mass_kg),
            (
                "spatial_arm.payload.inertia_kg_m2",
                self.payload.inertia_kg_m2,
            ),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::invalid(
                    name,
                    format!("must be finite and not negative, got {v}"),
                ));
            }
        }
        Ok(())
    }

    /// The total element count.
    /// The links that deform (and whose sections are designed): all but the rigid ones.
    pub fn flexible_links(&self) -> impl Iterator<Item = &SpatialLink> {
        self.links.iter().filter(|l| !l.is_rigid())
    }

    pub fn n_elements(&self) -> usize {
        self.links.iter().map(SpatialLink::n_elements).sum()
    }

    pub fn mass_kg(&self) -> f64 {
        self.links.iter().map(SpatialLink::mass_kg).sum()
    }

    /// Assemble K and M with the joint angles `angles_rad` (one per joint, in order).
    pub fn assemble(&self, angles_rad: &[f64]) -> Result<SpatialSystem> {
        self.validate()?;
        super::check_configuration(angles_rad, self.joints.len(), "joints")?;
        let mut nodes = 0usize;
        // What the nodal K of `dense_pencil` is made of (the solves need only the chain's
        // blocks): every element's local K_e, every sprung joint's DOFs and spring blocks.
        let mut element_stiffness: Vec<Matrix12> = Vec::new();
        let mut element_mass: Vec<Matrix12> = Vec::new();
        let mut joint_springs: Vec<JointSprings> = Vec::new();
        let mut mass: Vec<(usize, usize, f64)> = Vec::new();
        let mut places = Vec::with_capacity(self.n_elements());
        // The orientation so far (joints passed), and the current node (None: the ground).
        let mut q = Matrix3::<f64>::identity();
        let mut node: Option<usize> = None;
        // The free joints' own turning (everything outboard rigidly about the axis, along
        // which K is singular): the chain coordinates the solves hold.
        let mut held: Vec<usize> = Vec::new();
        let mut joint_drives: Vec<Option<Drive>> = Vec::new();
        let mut next_joint = 0;
        // Point masses on translations, for loads: node, kg.
        let mut carried: Vec<(usize, f64)> = Vec::new();
        // The same arm in chain coordinates (see [`super::chain`]).
        let mut chain = Chain::default();
        let dofs_of = |n: Option<usize>| -> [Option<usize>; 6] {
            std::array::from_fn(|c| n.map(|n| 6 * n + c))
        };
        for (i, link) in self.links.iter().enumerate() {
            while next_joint < self.joints.len() && self.joints[next_joint].link == i {
                let joint = &self.joints[next_joint];
                let axis = (q * vector(joint.axis)).normalize();
                if let SpatialJointKind::Sprung {
                    translational_n_per_m,
                    drive_nm_per_rad,
                    tilt_nm_per_rad,
                    mass_kg,
                    inertia_kg_m2,
                } = joint.kind
                {
                    let outboard = nodes;
                    nodes += 1;
                    joint_drives.push(Some((node, outboard, axis)));
                    carried.push((outboard, mass_kg));
                    lump(&mut mass, outboard, mass_kg, inertia_kg_m2);
                    // The joint's own turning takes the outboard rotation slot k most
                    // nearly along the axis (its frame is then the identity for an axis
                    // along a base axis); a free joint's solves hold it.
                    let k = axis.iamax();
                    chain.steps.push(Step::Body {
                        root: node,
                        span: Vector3::zeros(),
                        rotation: joint_frame(&axis, k),
                        node: outboard,
                    });
                    for i in 0..6 {
                        let stiffness = match i {
                            0..=2 => translational_n_per_m,
                            _ if i == 3 + k => drive_nm_per_rad,
                            _ => tilt_nm_per_rad,
                        };
                        chain.blocks.push(Block::Spring {
                            dof: 6 * outboard + i,
                            stiffness,
                        });
                    }
                    if drive_nm_per_rad == 0.0 {
                        held.push(6 * outboard + 3 + k);
                    }
                    let rot = Matrix3::identity() * tilt_nm_per_rad
                        + axis * axis.transpose() * (drive_nm_per_rad - tilt_nm_per_rad);
                    joint_springs.push((
                        dofs_of(node),
                        dofs_of(Some(outboard)),
                        [Matrix3::identity() * translational_n_per_m, rot],
                    ));
                    node = Some(outboard);
                } else {
                    joint_drives.push(None);
                }
                q *= rotation(vector(joint.axis), angles_rad[next_joint]);
                next_joint += 1;
            }
            let ex = (q * vector(link.direction)).normalize();
            let z = q * vector(link.z_axis);
            let ez = (z - ex * ex.dot(&z)).normalize();
            let ey = ez.cross(&ex);
            let rotation = Matrix3::from_rows(&[ex.transpose(), ey.transpose(), ez.transpose()]);
            let element = link.bending_element();
            for e in 0..link.n_elements() {
                let end = nodes;
                nodes += 1;
                chain.steps.push(Step::Body {
                    root: node,
                    span: ex * link.element_length_m(),
                    rotation,
                    node: end,
                });
                let (a, b) = (dofs_of(node), dofs_of(Some(end)));
                let place = ElementPlace {
                    dofs: std::array::from_fn(|k| if k < 6 { a[k] } else { b[k - 6] }),
                    rotation,
                };
                let (ke, me) = frame3d::matrices(element.as_ref(), &link.element_data(e));
                let ke = if link.is_rigid() {
                    chain.push_rigid6(end);
                    Matrix12::zeros()
                } else {
                    chain
                        .push_element6(end, &ke)
                        .ok_or_else(|| Error::Singular {
                            reason: format!(
                                "element {} of link {} has no positive-definite stiffness",
                                e + 1,
                                i + 1
                            ),
                        })?;
                    ke
                };
                place.scatter(&me, &mut mass);
                element_stiffness.push(ke);
                element_mass.push(me);
                places.push(place);
                node = Some(end);
            }
        }
        let tip = node.expect("the last link has a tip node");
        carried.push((tip, self.payload.mass_kg));
        lump(
            &mut mass,
            tip,
            self.payload.mass_kg,
            self.payload.inertia_kg_m2,
        );
        Ok(SpatialSystem {
            pencil: Pencil::new(6 * nodes, mass, held, chain),
            element_stiffness,
            element_mass,
            joint_springs,
            places,
            tip,
            carried,
            joint_drives,
        })
    }

    /// The lowest `count` damped modes at `angles_rad` with a viscous damper c_j
    /// (N·m·s/rad) on each joint's drive, its rotation about its axis â relative to the
    /// inboard node, c_j (â·(θ̇₊ − θ̇₋))²/2 (see [`super::damping`]; 0 for none).
    pub fn damped_modes(
        &self,
        drive_damping_nms_per_rad: &[f64],
        angles_rad: &[f64],
        count: usize,
    ) -> Result<super::damping::DampedModes> {
        let system = self.assemble(angles_rad)?;
        let dampers = drive_dampers(&system, drive_damping_nms_per_rad)?;
        let r = super::damping::reduce(&system.pencil, count, &dampers, &[])?;
        super::damping::damped_modes_of(&r.stiffness, &r.damping, count, r.rigid)
    }

    /// The motion at `angles_rad` under `sim`'s input (a torque on a joint's drive, joints
    /// 1-based, or a tip force), with the drive dampers (see [`super::response`]).
    pub fn simulate(
        &self,
        drive_damping_nms_per_rad: &[f64],
        angles_rad: &[f64],
        modes: usize,
        sim: &super::response::ArmSimulation,
    ) -> Result<super::response::ArmResponse> {
        let field = "spatial_arm.simulation.joint";
        let system = self.assemble(angles_rad)?;
        let tip: Vec<Vec<(usize, f64)>> = (0..3).map(|i| vec![(6 * system.tip + i, 1.0)]).collect();
        let tip: Vec<&[(usize, f64)]> = tip.iter().map(|t| t.as_slice()).collect();
        let actuator = match &sim.input {
            super::response::ArmInput::JointTorque { joint } => joint
                .checked_sub(1)
                .and_then(|j| system.joint_drives.get(j).copied().flatten())
                .map(drive_pattern)
                .ok_or_else(|| {
                    Error::invalid(
                        field,
                        format!("joint {joint} is not a sprung joint of the arm"),
                    )
                })?,
            super::response::ArmInput::TipForce { direction } => {
                super::response::tip_force_pattern(&tip, direction)
            }
        };
        let dampers = drive_dampers(&system, drive_damping_nms_per_rad)?;
        let r = super::damping::reduce(
            &system.pencil,
            modes,
            &dampers,
            std::slice::from_ref(&actuator),
        )?;
        super::response::step_response(
            (&r.basis, &r.relative),
            &super::damping::state_matrix(&r.stiffness, &r.damping),
            &actuator,
            &tip,
            sim,
        )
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
        super::sweep(configurations, |angles| self.modes(angles, count))
    }
}

impl SpatialSystem {
    pub fn n_dofs(&self) -> usize {
        self.pencil.n
    }

    /// The lowest `count` modes (see [`Pencil::lowest_modes`]).
    pub fn lowest_modes(&self, count: usize) -> Result<ArmModes> {
        self.pencil.lowest_modes(count)
    }

    /// The lowest `count` modes by the solver chosen (see [`super::eigen::ArmEigensolver`]).
    pub fn lowest_modes_by(
        &self,
        count: usize,
        solver: super::eigen::ArmEigensolver,
    ) -> Result<ArmModes> {
        self.pencil.lowest_modes_by(count, solver)
    }

    /// K and M in nodal DOFs, dense, K assembled from the elements and joint springs (for
    /// tests and small exports: the solves work with the chain's blocks). A rigid link
    /// adds nothing to this K: its nodes are held to its root by the chain, not by K.
    pub fn dense_pencil(&self) -> (nalgebra::DMatrix<f64>, nalgebra::DMatrix<f64>) {
        (
            super::eigen::dense(self.pencil.n, &self.stiffness_entries()),
            super::eigen::dense(self.pencil.n, &self.pencil.mass),
        )
    }

    /// K in nodal DOFs as (row, column, value) entries (duplicates not summed): the
    /// elements' and the joint springs'.
    pub(crate) fn stiffness_entries(&self) -> Vec<(usize, usize, f64)> {
        let mut stiffness = Vec::new();
        for (place, ke) in self.places.iter().zip(&self.element_stiffness) {
            place.scatter(ke, &mut stiffness);
        }
        for (a, b, blocks) in &self.joint_springs {
            for (t, block) in blocks.iter().enumerate() {
                for r in 0..3 {
                    for c in 0..3 {
                        let v = block[(r, c)];
                        let (ra, ca) = (a[3 * t + r], a[3 * t + c]);
                        let (rb, cb) = (b[3 * t + r], b[3 * t + c]);
                        for (x, y, sign) in
                            [(ra, ca, 1.0), (rb, cb, 1.0), (ra, cb, -1.0), (rb, ca, -1.0)]
                        {
                            if let (Some(x), Some(y)) = (x, y) {
                                stiffness.push((x, y, sign * v));
                            }
                        }
                    }
                }
            }
        }
        stiffness
    }

    /// The chain map T (nodal q = T c) and the block-diagonal chain stiffness K_c =
    /// Tᵀ K T, dense (for tests: see [`super::chain`]).
    pub fn dense_chain(&self) -> (nalgebra::DMatrix<f64>, nalgebra::DMatrix<f64>) {
        (
            self.pencil.dense_chain_map(),
            self.pencil.dense_chain_stiffness(),
        )
    }

    /// The static tip deflection under `load` (see [`super::StaticLoad`]): δ = cᵀu with
    /// K u = f, the displacements u and the adjoint w of K w = c.
    pub fn tip_deflection(&self, load: &StaticLoad) -> Result<StaticResponse> {
        load.check(3)?;
        let n = self.pencil.n;
        let mut f = vec![0.0; n];
        let mut c = vec![0.0; n];
        let direction = load.direction();
        for i in 0..3 {
            f[6 * self.tip + i] += load.tip_force_n[i];
            c[6 * self.tip + i] = direction[i];
        }
        if load.has_gravity() {
            let a = gravity_vector(load);
            for (place, me) in self.places.iter().zip(&self.element_mass) {
                place.scatter_forces(&(me * place.local_acceleration(&a)), &mut f);
            }
            for &(node, m) in &self.carried {
                for i in 0..3 {
                    f[6 * node + i] += m * a[i];
                }
            }
        }
        let mut solved = self.pencil.static_displacements(&[f, c])?;
        let (_, w) = solved.pop().expect("two solves");
        let (chain_u, u) = solved.pop().expect("two solves");
        let deflection_m = (0..3).map(|i| direction[i] * u[6 * self.tip + i]).sum();
        Ok(StaticResponse {
            deflection_m,
            displacements: u,
            chain_displacements: chain_u,
            adjoint: w,
        })
    }

    /// ∂δ/∂s_e = w_eᵀ(∂M_e/∂s a_e) − w_eᵀ(∂K_e/∂s)u_e over every element, links in order.
    pub fn deflection_gradient(
        &self,
        arm: &SpatialArm,
        load: &StaticLoad,
        r: &StaticResponse,
    ) -> Vec<f64> {
        let a = load.has_gravity().then(|| gravity_vector(load));
        self.element_forms(arm, |place, dk, dm| {
            let (w, u) = (place.local(&r.adjoint), place.local(&r.displacements));
            let mut g = -(w.transpose() * dk * u)[(0, 0)];
            if let Some(a) = &a {
                g += (w.transpose() * dm * place.local_acceleration(a))[(0, 0)];
            }
            g
        })
    }

    /// ∂λ/∂s_e over every element of the arm, links in order, for an M-normalised mode
    /// `phi` of eigenvalue `lambda`: φ_eᵀ(∂K_e/∂s − λ ∂M_e/∂s)φ_e in local DOFs.
    pub fn eigenvalue_gradient(&self, arm: &SpatialArm, lambda: f64, phi: &[f64]) -> Vec<f64> {
        self.element_forms(arm, |place, dk, dm| {
            let u = place.local(phi);
            (u.transpose() * (dk - dm * lambda) * u)[(0, 0)]
        })
    }

    /// ∂²λ/∂s_i∂s_j over every element of the arm, links in order, for every mode of
    /// `modes` (λ, its M-normalised mode, its gradient over the scales; see
    /// [`super::hessian`]). The element derivatives and K's entries are the same for every
    /// mode and made once: ∂²K_e/∂s², ∂²M_e/∂s² by central differences of the analytic
    /// first derivatives. An arm with a rigid link has none (its nodes are held by the
    /// chain, not by the nodal K).
    pub(crate) fn eigenvalue_hessians(
        &self,
        arm: &SpatialArm,
        modes: &[(f64, &[f64], Vec<f64>)],
    ) -> Result<Option<Vec<nalgebra::DMatrix<f64>>>> {
        use super::hessian::{eigenvalue_hessian, VariableTerms, ELEMENT_STEP};
        if arm.links.iter().any(SpatialLink::is_rigid) {
            return Ok(None);
        }
        let n = self.pencil.n;
        let elements = self.design_elements(arm, |place, element, data| {
            let (dk, dm) = frame3d::derivatives(element, data);
            let h = ELEMENT_STEP * data.scale;
            let at =
                |scale: f64| frame3d::derivatives(element, &FrameElementData { scale, ..*data });
            let ((kp, mp), (km, mm)) = (at(data.scale + h), at(data.scale - h));
            (place, dk, dm, (kp - km) / (2.0 * h), (mp - mm) / (2.0 * h))
        });
        let stiffness = self.stiffness_entries();
        modes
            .iter()
            .map(|(lambda, phi, gradient)| {
                let terms: Vec<VariableTerms> = elements
                    .iter()
                    .map(|(place, dk, dm, d2k, d2m)| {
                        let u = place.local(phi);
                        let mut force = vec![0.0; n];
                        place.scatter_forces(&((dk - dm * *lambda) * u), &mut force);
                        VariableTerms {
                            force,
                            mass_form: (u.transpose() * dm * u)[(0, 0)],
                            second_form: (u.transpose() * (d2k - d2m * *lambda) * u)[(0, 0)],
                        }
                    })
                    .collect();
                eigenvalue_hessian(
                    n,
                    (&stiffness, &self.pencil.mass),
                    (*lambda, phi),
                    gradient,
                    &terms,
                )
            })
            .collect::<Result<_>>()
            .map(Some)
    }

    /// `form(place, ∂K_e/∂s, ∂M_e/∂s)` for every element of the flexible links, links in
    /// order (a rigid link's section is not designed).
    fn element_forms(
        &self,
        arm: &SpatialArm,
        form: impl Fn(&ElementPlace, &Matrix12, &Matrix12) -> f64,
    ) -> Vec<f64> {
        self.design_elements(arm, |place, element, data| {
            let (dk, dm) = frame3d::derivatives(element, data);
            form(place, &dk, &dm)
        })
    }

    /// `visit(place, element, data)` for every element of the flexible links, links in
    /// order (a rigid link's section is not designed).
    fn design_elements<'a, T>(
        &'a self,
        arm: &SpatialArm,
        mut visit: impl FnMut(&'a ElementPlace, &dyn BeamElement, &FrameElementData) -> T,
    ) -> Vec<T> {
        let mut out = Vec::with_capacity(self.places.len());
        let mut k = 0;
        for link in &arm.links {
            if link.is_rigid() {
                k += link.n_elements();
                continue;
            }
            let element = link.bending_element();
            for e in 0..link.n_elements() {
                out.push(visit(
                    &self.places[k],
                    element.as_ref(),
                    &link.element_data(e),
                ));
                k += 1;
            }
        }
        out
    }
}

/// A body lumped on `node`: its mass on the three translations, its rotary inertia on the
/// three rotations (zero entries left out).
fn lump(mass: &mut Vec<(usize, usize, f64)>, node: usize, mass_kg: f64, inertia_kg_m2: f64) {
    for c in 0..6 {
        let value = if c < 3 { mass_kg } else { inertia_kg_m2 };
        if value > 0.0 {
            mass.push((6 * node + c, 6 * node + c, value));
        }
    }
}

/// A drive's relative rotation about its axis as (DOF, coefficient) entries: â·θ of the
/// outboard node less â·θ of the inboard one.
fn drive_pattern((inboard, outboard, axis): Drive) -> Vec<(usize, f64)> {
    let mut b: Vec<(usize, f64)> = (0..3).map(|i| (6 * outboard + 3 + i, axis[i])).collect();
    if let Some(n) = inboard {
        b.extend((0..3).map(|i| (6 * n + 3 + i, -axis[i])));
    }
    b
}

/// The drive dampers (value, pattern) of `system` for `c` per joint; refused on welded
/// joints.
fn drive_dampers(system: &SpatialSystem, c: &[f64]) -> Result<Vec<super::damping::Damper>> {
    if c.len() != system.joint_drives.len() {
        return Err(Error::invalid(
            "spatial_arm.joints",
            format!(
                "{} drive dampers for {} joints",
                c.len(),
                system.joint_drives.len()
            ),
        ));
    }
    let mut dampers = Vec::new();
    for (j, (&c, drive)) in c.iter().zip(&system.joint_drives).enumerate() {
        if c == 0.0 {
            continue;
        }
        let Some(drive) = drive else {
            return Err(Error::invalid(
                format!("spatial_arm.joints[{j}].drive_damping_nms_per_rad"),
                "a welded joint takes no damper",
            ));
        };
        dampers.push((c, drive_pattern(*drive)));
    }
    Ok(dampers)
}
