//! Chain coordinates of a planar arm: the coordinates its solves work in.
//!
//! A chain vector `c` has one entry per nodal DOF of the arm, with another meaning: where
//! the nodal vector `q` holds a node's global (X, Y, θ), `c` holds the node's motion
//! relative to the rigid extension of the node before it, in the element's own axes
//! (δu along, δw across, δθ); where `q` holds a joint's outgoing rotation or the hub's,
//! `c` holds the joint's (or hub's) own rotation. The kinematics q = T c is a recursion
//! from the base outwards: for an element of length h at direction (cos φ, sin φ) from a
//! node (X₁, Y₁, θ₁),
//!
//! ```text
//!   X₂ = X₁ − h sin φ θ₁ + cos φ δu − sin φ δw
//!   Y₂ = Y₁ + h cos φ θ₁ + sin φ δu + cos φ δw
//!   θ₂ = θ₁ + δθ
//! ```
//!
//! and θ₊ = θ₋ + δθ_j across a revolute joint. An element's strain energy depends only on
//! its own (δu, δw, δθ): those are its end node's local displacements with the root
//! clamped, so `K_c = Tᵀ K T` is block diagonal, each block the lower-right 3 × 3 block of
//! the frame element's stiffness (the inverse of a cantilever of length h's flexibility),
//! each joint or hub spring a 1 × 1 block. A solve with K is then T K_c⁻¹ Tᵀ: two
//! recursions and independent small solves, with none of the cancellation that the
//! axial stiffness mixed into global X and Y brings to a factorisation of K. M is applied
//! as Tᵀ M T.
//!
//! Spatial arms have the same structure with six DOFs a node (X, Y, Z, θx, θy, θz): an
//! element's end node is X₂ = X₁ + θ₁ × d + Rᵀ δt, θ₂ = θ₁ + Rᵀ δr, with d the element's
//! vector and R its rotation (local = R global), its block the end-node 6 × 6 block of the
//! frame element's stiffness; a sprung joint's outboard node is the same with d = 0 and R
//! a frame whose row k is the joint's axis, so that its springs (translations, drive
//! about the axis, tilt across it) are six 1 × 1 blocks and a free joint's turning is one
//! coordinate.

use nalgebra::{DMatrix, Matrix3, Matrix6, Vector3, Vector6};

/// A linear combination Σ a·q[d] of nodal DOFs.
pub(crate) type Combination = Vec<(usize, f64)>;

/// One step of the recursion q = T c: nodal DOFs set from earlier ones.
#[derive(Clone, Debug)]
pub(crate) enum Step {
    /// A flexible element's end node, `dofs` = (X, Y, θ), from its root node (X, Y, θ as
    /// combinations), the element's vector `span` = h (cos φ, sin φ) and direction
    /// `axis` = (cos φ, sin φ).
    Node {
        root: [Combination; 3],
        span: [f64; 2],
        axis: [f64; 2],
        dofs: [usize; 3],
    },
    /// A rotation: `dof` = the rotation before it (a combination, empty at the base) plus
    /// its own chain coordinate.
    Rotation { before: Combination, dof: usize },
    /// A spatial node (DOFs 6 node … 6 node + 5) from its root node (None: the ground),
    /// the vector `span` between them and the rotation R of the chain coordinates' axes
    /// (local = R global).
    Body {
        root: Option<usize>,
        span: Vector3<f64>,
        rotation: Matrix3<f64>,
        node: usize,
    },
}

/// A block of `K_c`.
#[derive(Clone, Debug)]
pub(crate) enum Block {
    /// An element: its end node's chain coordinates and the stiffness on them, with its
    /// inverse.
    Element {
        dofs: [usize; 3],
        stiffness: Matrix3<f64>,
        flexibility: Matrix3<f64>,
    },
    /// A spatial element: its end node's six chain coordinates and the stiffness on them,
    /// with its inverse (boxed: the other blocks are small).
    Element6 {
        dofs: [usize; 6],
        stiffness: Box<Matrix6<f64>>,
        flexibility: Box<Matrix6<f64>>,
    },
    /// A spring on one chain coordinate (k = 0: a mechanism, held at zero by the solves).
    Spring { dof: usize, stiffness: f64 },
    /// A rigid body's end node: its six chain coordinates are zero (the node moves as the
    /// rigid extension of its root). Solves set them to zero, which is K_c⁻¹ of a block
    /// whose stiffness grows without bound; they carry no strain energy.
    Rigid6 { dofs: [usize; 6] },
}

/// The kinematic recursion of a planar arm with its block-diagonal stiffness.
#[derive(Clone, Debug, Default)]
pub(crate) struct Chain {
    pub steps: Vec<Step>,
    pub blocks: Vec<Block>,
}

fn combine(q: &[f64], c: &Combination) -> f64 {
    c.iter().map(|&(d, a)| a * q[d]).sum()
}

fn triple(v: &[f64], at: usize) -> Vector3<f64> {
    Vector3::new(v[at], v[at + 1], v[at + 2])
}

impl Chain {
    /// Add an element block from the 6 × 6 frame stiffness in local (u₁, w₁, θ₁, u₂, w₂,
    /// θ₂): its end-node block. None if that block is singular.
    pub fn push_element(&mut self, dofs: [usize; 3], k: &nalgebra::Matrix6<f64>) -> Option<()> {
        let stiffness: Matrix3<f64> = k.fixed_view::<3, 3>(3, 3).into_owned();
        let flexibility = stiffness.cholesky()?.inverse();
        self.blocks.push(Block::Element {
            dofs,
            stiffness,
            flexibility,
        });
        Some(())
    }

    /// Add a spatial element block from the 12 × 12 frame stiffness in local (node 1's
    /// six DOFs, node 2's six): its end-node block. None if that block is singular.
    pub fn push_element6(&mut self, node: usize, k: &super::frame3d::Matrix12) -> Option<()> {
        let stiffness: Matrix6<f64> = k.fixed_view::<6, 6>(6, 6).into_owned();
        let flexibility = stiffness.cholesky()?.inverse();
        self.blocks.push(Block::Element6 {
            dofs: std::array::from_fn(|i| 6 * node + i),
            stiffness: Box::new(stiffness),
            flexibility: Box::new(flexibility),
        });
        Some(())
    }

    /// The chain coordinates of rigid bodies, which are zero in every motion of the arm.
    pub fn rigid_coordinates(&self) -> Vec<usize> {
        self.blocks
            .iter()
            .filter_map(|b| match b {
                Block::Rigid6 { dofs } => Some(dofs.to_vec()),
                _ => None,
            })
            .flatten()
            .collect()
    }

    /// A rigid body's end node (see [`Block::Rigid6`]).
    pub fn push_rigid6(&mut self, node: usize) {
        self.blocks.push(Block::Rigid6 {
            dofs: std::array::from_fn(|i| 6 * node + i),
        });
    }

    /// q = T c for one vector.
    pub fn to_nodal(&self, c: &[f64]) -> Vec<f64> {
        let mut q = vec![0.0; c.len()];
        self.to_nodal_into(c, &mut q);
        q
    }

    /// q = T c into `q` (every entry written).
    pub fn to_nodal_into(&self, c: &[f64], q: &mut [f64]) {
        q.iter_mut().for_each(|v| *v = 0.0);
        for step in &self.steps {
            match step {
                Step::Node {
                    root,
                    span,
                    axis,
                    dofs: [x, y, t],
                } => {
                    let (x1, y1, t1) = (
                        combine(q, &root[0]),
                        combine(q, &root[1]),
                        combine(q, &root[2]),
                    );
                    let (du, dw) = (c[*x], c[*y]);
                    q[*x] = x1 - span[1] * t1 + (axis[0] * du - axis[1] * dw);
                    q[*y] = y1 + span[0] * t1 + (axis[1] * du + axis[0] * dw);
                    q[*t] = t1 + c[*t];
                }
                Step::Rotation { before, dof } => q[*dof] = combine(q, before) + c[*dof],
                Step::Body {
                    root,
                    span,
                    rotation,
                    node,
                } => {
                    let (t1, r1) = match root {
                        Some(r) => (triple(q, 6 * r), triple(q, 6 * r + 3)),
                        None => (Vector3::zeros(), Vector3::zeros()),
                    };
                    let t = t1 + r1.cross(span) + rotation.tr_mul(&triple(c, 6 * node));
                    let r = r1 + rotation.tr_mul(&triple(c, 6 * node + 3));
                    q[6 * node..6 * node + 3].copy_from_slice(t.as_slice());
                    q[6 * node + 3..6 * node + 6].copy_from_slice(r.as_slice());
                }
            }
        }
    }

    /// g_c = Tᵀ g: the generalised forces on the chain coordinates of nodal forces g (a
    /// recursion from the tip inwards, each node passing its load to its root).
    pub fn to_chain_forces(&self, g: &[f64]) -> Vec<f64> {
        let mut work = g.to_vec();
        let mut out = vec![0.0; g.len()];
        self.to_chain_forces_in(&mut work, &mut out);
        out
    }

    /// g_c = Tᵀ g into `out`, `work` holding g on entry (overwritten: the loads as they
    /// are passed inwards).
    pub fn to_chain_forces_in(&self, work: &mut [f64], out: &mut [f64]) {
        out.iter_mut().for_each(|v| *v = 0.0);
        for step in self.steps.iter().rev() {
            match step {
                Step::Node {
                    root,
                    span,
                    axis,
                    dofs: [x, y, t],
                } => {
                    let (gx, gy, gt) = (work[*x], work[*y], work[*t]);
                    out[*x] = axis[0] * gx + axis[1] * gy;
                    out[*y] = -axis[1] * gx + axis[0] * gy;
                    out[*t] = gt;
                    let moment = gt - span[1] * gx + span[0] * gy;
                    for (combination, load) in root.iter().zip([gx, gy, moment]) {
                        for &(d, a) in combination {
                            work[d] += a * load;
                        }
                    }
                }
                Step::Rotation { before, dof } => {
                    let load = work[*dof];
                    out[*dof] = load;
                    for &(d, a) in before {
                        work[d] += a * load;
                    }
                }
                Step::Body {
                    root,
                    span,
                    rotation,
                    node,
                } => {
                    let (force, moment) = (triple(work, 6 * node), triple(work, 6 * node + 3));
                    out[6 * node..6 * node + 3].copy_from_slice((rotation * force).as_slice());
                    out[6 * node + 3..6 * node + 6].copy_from_slice((rotation * moment).as_slice());
                    if let Some(r) = root {
                        // The force moves the root's translations; about the root it also
                        // has the moment d × F.
                        let moment = moment + span.cross(&force);
                        for i in 0..3 {
                            work[6 * r + i] += force[i];
                            work[6 * r + 3 + i] += moment[i];
                        }
                    }
                }
            }
        }
    }

    /// K_c c.
    pub fn stiffness_times(&self, c: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; c.len()];
        for block in &self.blocks {
            match block {
                Block::Element {
                    dofs, stiffness, ..
                } => {
                    let v = stiffness * Vector3::new(c[dofs[0]], c[dofs[1]], c[dofs[2]]);
                    for (d, f) in dofs.iter().zip(v.iter()) {
                        out[*d] += f;
                    }
                }
                Block::Element6 {
                    dofs, stiffness, ..
                } => {
                    let v = **stiffness * Vector6::from_fn(|i, _| c[dofs[i]]);
                    for (d, f) in dofs.iter().zip(v.iter()) {
                        out[*d] += f;
                    }
                }
                Block::Spring { dof, stiffness } => out[*dof] += stiffness * c[*dof],
                Block::Rigid6 { .. } => {}
            }
        }
        out
    }

    /// cᵀ K_c c as a sum of the blocks' energies (each non-negative: an element's strain
    /// energy, a spring's), free of the cancellation a product with K_c would carry.
    pub fn strain_energy2(&self, c: &[f64]) -> f64 {
        self.blocks
            .iter()
            .map(|block| match block {
                Block::Element {
                    dofs, stiffness, ..
                } => {
                    let v = Vector3::new(c[dofs[0]], c[dofs[1]], c[dofs[2]]);
                    v.dot(&(stiffness * v))
                }
                Block::Element6 {
                    dofs, stiffness, ..
                } => {
                    let v = Vector6::from_fn(|i, _| c[dofs[i]]);
                    v.dot(&(**stiffness * v))
                }
                Block::Spring { dof, stiffness } => stiffness * c[*dof] * c[*dof],
                Block::Rigid6 { .. } => 0.0,
            })
            .sum()
    }

    /// K_c⁻¹ g in place, mechanisms' coordinates (springs of stiffness 0) held at zero.
    pub fn solve_in_place(&self, g: &mut [f64]) {
        for block in &self.blocks {
            match block {
                Block::Element {
                    dofs, flexibility, ..
                } => {
                    let v = flexibility * Vector3::new(g[dofs[0]], g[dofs[1]], g[dofs[2]]);
                    for (d, u) in dofs.iter().zip(v.iter()) {
                        g[*d] = *u;
                    }
                }
                Block::Element6 {
                    dofs, flexibility, ..
                } => {
                    let v = **flexibility * Vector6::from_fn(|i, _| g[dofs[i]]);
                    for (d, u) in dofs.iter().zip(v.iter()) {
                        g[*d] = *u;
                    }
                }
                Block::Spring { dof, stiffness } => {
                    g[*dof] = if *stiffness > 0.0 {
                        g[*dof] / stiffness
                    } else {
                        0.0
                    }
                }
                Block::Rigid6 { dofs } => dofs.iter().for_each(|&d| g[d] = 0.0),
            }
        }
    }

    /// Column by column: `f` applied to every column of `x`.
    pub fn columns(x: &DMatrix<f64>, f: impl Fn(&[f64]) -> Vec<f64>) -> DMatrix<f64> {
        let mut out = DMatrix::<f64>::zeros(x.nrows(), x.ncols());
        for j in 0..x.ncols() {
            out.column_mut(j)
                .copy_from_slice(&f(x.column(j).as_slice()));
        }
        out
    }
}
