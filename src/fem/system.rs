//! The assembled finite-element system of a model: degrees of freedom, K and M.
//!
//! # Coordinates
//! The deflection of the link is measured relative to the hub: a point at distance x from
//! the root moves by `y(x) = (a + x)·θ_h + w(x)` where θ_h is the hub angle, a the hub
//! radius and w the elastic deflection, interpolated by the beam elements from the nodal
//! values (w_i, θ_i) of nodes 1..n (node 0, the root, has w = θ = 0 in the hub frame).
//!
//! Because a rigid rotation stores no strain energy, K only sees the elastic coordinates and
//! the joint spring; the kinetic energy sees the absolute motion, so the mass matrix couples
//! θ_h with every node through the rigid field `r(x) = (a + x, 1)` (exact, since Hermite
//! cubics reproduce linear fields). This keeps the rigid-body mode of a free hub exact (the
//! θ_h column of K is exactly zero) and keeps element energies free of the large rigid part.
//!
//! DOF order: [rotor angle, if free] [hub angle, if a hub] w₁ θ₁ w₂ θ₂ … w_n θ_n.
//!
//! # Storage
//! The sparsity patterns of K and M are built once per model; [`System::set_design`]
//! refills the values when the design changes.
//!
//! # Chain coordinates
//! Solving with K in nodal coordinates loses digits on fine meshes: an element whose
//! nodes move almost rigidly stores a strain energy that is a small difference of large
//! nodal terms, so rounding in K acts like spurious springs of relative size ε·(L/h)³
//! (measured: the static tip deflection of a uniform cantilever was 6e-5 off at 2000
//! elements with a sparse Cholesky solve). The solvers therefore work in *chain
//! coordinates* `c` (see [`super::chain`]): each element's deformation relative to the
//! rigid extension of its root node, and each joint's angle relative to its parent. There
//! `K_c = Tᵀ K T` is block diagonal with the 2×2 clamped-element blocks (inverted in closed
//! form) and `M_c = Tᵀ M T` is applied as an operator, where `q = T c` is the recursive
//! kinematics of the chain.

use super::element::{BeamElement, ElementProperties};
use super::link::{DesignVariable, Link};
use super::model::{Model, Payload, Rotor, Support};
use super::pattern::{CscPattern, NOT_STORED};
use super::supports::TipSupports;
use crate::error::{Error, Result};
use nalgebra::Vector4;
use std::sync::Arc;

/// How an element's four local DOFs follow from the global DOFs:
/// `u_local = Σ_j columns[j] · q[dofs[j]]`.
#[derive(Clone, Debug)]
pub struct DofMap {
    pub dofs: Vec<usize>,
    pub columns: Vec<Vector4<f64>>,
}

impl DofMap {
    /// The element's local displacement vector for global displacements `q`.
    pub fn gather(&self, q: &[f64]) -> Vector4<f64> {
        let mut u = Vector4::zeros();
        for (&d, c) in self.dofs.iter().zip(&self.columns) {
            u += c * q[d];
        }
        u
    }
}

/// A lumped term `value · (Σ_j coefs[j] q[dofs[j]])²` (×½) of the kinetic or strain energy:
/// a point mass, a rotary inertia or a torsional spring.
#[derive(Clone, Debug)]
pub struct Lumped {
    pub dofs: Vec<usize>,
    pub coefs: Vec<f64>,
    pub value: f64,
}

impl Lumped {
    pub(crate) fn amplitude(&self, q: &[f64]) -> f64 {
        self.dofs
            .iter()
            .zip(&self.coefs)
            .map(|(&d, &c)| c * q[d])
            .sum()
    }
}

/// The assembled system of one model at its current design.
pub struct System {
    pub(crate) n_dofs: usize,
    pub(crate) rotor_dof: Option<usize>,
    pub(crate) hub_dof: Option<usize>,
    /// Index of w₁, the first nodal DOF.
    pub(crate) first_node_dof: usize,
    pub(crate) hub_radius_m: f64,
    pub(crate) tip_dofs: (usize, usize),
    pub(crate) element: Arc<dyn BeamElement>,
    pub(crate) link: Link,
    pub(crate) props: Vec<ElementProperties>,
    /// The design variable that the derivative fields of `props` refer to.
    pub(crate) derivative: DesignVariable,
    /// Cantilever flexibility of each element at the current design (see
    /// [`super::chain`]), kept with the design because every solve needs it.
    pub(crate) flexibilities: Vec<nalgebra::Matrix2<f64>>,
    /// Elastic DOFs of each element (for K and strain energy).
    pub(crate) stiffness_maps: Vec<DofMap>,
    /// Absolute motion of each element (for M and kinetic energy).
    pub(crate) mass_maps: Vec<DofMap>,
    pub(crate) lumped_masses: Vec<Lumped>,
    /// Joint springs, in nodal coordinates.
    pub(crate) springs: Vec<Lumped>,
    /// The joint stiffness acting on the chain coordinate of the hub, if any.
    pub(crate) joint_stiffness: Option<f64>,
    /// Rigid-body modes in nodal coordinates.
    pub(crate) rigid_modes: Vec<Vec<f64>>,
    /// The chain coordinate of each rigid-body mode (its only non-zero entry in chain
    /// coordinates).
    pub(crate) rigid_chain_dofs: Vec<usize>,
    pub(crate) k_pattern: CscPattern,
    pub(crate) k_values: Vec<f64>,
    k_element_slots: Vec<Vec<usize>>,
    k_spring_slots: Vec<Vec<usize>>,
    pub(crate) m_pattern: CscPattern,
    pub(crate) m_values: Vec<f64>,
    m_element_slots: Vec<Vec<usize>>,
    m_lumped_slots: Vec<Vec<usize>>,
    /// Springs and held directions at the tip, as an update of the chain stiffness.
    pub(crate) tip_supports: Option<TipSupports>,
    /// Whether the tip's deflection and rotation are held (pinned, clamped).
    pub(crate) tip_held: (bool, bool),
    /// The bordered eigenvector-derivative system's pattern and symbolic LU, built on
    /// first use (see [`super::bordered`]).
    pub(crate) bordered: std::sync::OnceLock<super::bordered::BorderedPattern>,
}

/// Where a model's DOFs are: the free rotor's angle and the hub's (where they exist),
/// then (w_i, θ_i) of every node i ≥ 1 (node 0 is fixed in the hub frame).
struct Layout {
    rotor_dof: Option<usize>,
    hub_dof: Option<usize>,
    first_node_dof: usize,
    n_elements: usize,
    /// The hub's radius (0 for a clamped root), m.
    radius: f64,
}

impl Layout {
    fn of(model: &Model) -> Layout {
        let n = model.link.n_elements();
        let (rotor_dof, hub_dof, first_node_dof) = match model.support {
            Support::Clamped => (None, None, 0),
            Support::Hub { joint, .. } => match joint.map(|j| j.rotor) {
                Some(Rotor::Free { .. }) => (Some(0), Some(1), 2),
                _ => (None, Some(0), 1),
            },
        };
        let radius = match model.support {
            Support::Hub { hub, .. } => hub.radius_m,
            Support::Clamped => 0.0,
        };
        Layout {
            rotor_dof,
            hub_dof,
            first_node_dof,
            n_elements: n,
            radius,
        }
    }

    fn n_dofs(&self) -> usize {
        self.first_node_dof + 2 * self.n_elements
    }

    /// The tip node's (w, θ).
    fn tip_dofs(&self) -> (usize, usize) {
        self.node_dofs(self.n_elements)
            .expect("a link has at least one element")
    }

    /// The elastic DOFs (w_i, θ_i) of node i, none for the root node.
    fn node_dofs(&self, i: usize) -> Option<(usize, usize)> {
        (i > 0).then(|| {
            let w = self.first_node_dof + 2 * (i - 1);
            (w, w + 1)
        })
    }

    /// `dofs` and `coefs` with the hub's DOF and coefficient `c` added where there is a
    /// hub.
    fn with_hub(
        &self,
        mut dofs: Vec<usize>,
        mut coefs: Vec<f64>,
        c: f64,
    ) -> (Vec<usize>, Vec<f64>) {
        if let Some(h) = self.hub_dof {
            dofs.push(h);
            coefs.push(c);
        }
        (dofs, coefs)
    }

    /// Each element's stiffness and mass maps: its nodes' elastic DOFs, and for the mass
    /// the hub's rotation too (the element's points move with the hub at their radius
    /// x + r from its axis).
    fn element_maps(&self, x_nodes: &[f64]) -> (Vec<DofMap>, Vec<DofMap>) {
        let n = self.n_elements;
        let mut stiffness_maps = Vec::with_capacity(n);
        let mut mass_maps = Vec::with_capacity(n);
        for e in 0..n {
            let mut map = DofMap {
                dofs: Vec::with_capacity(5),
                columns: Vec::with_capacity(5),
            };
            for (node, offset) in [(e, 0), (e + 1, 2)] {
                if let Some((w, t)) = self.node_dofs(node) {
                    let mut cw = Vector4::zeros();
                    cw[offset] = 1.0;
                    let mut ct = Vector4::zeros();
                    ct[offset + 1] = 1.0;
                    map.dofs.extend([w, t]);
                    map.columns.extend([cw, ct]);
                }
            }
            stiffness_maps.push(map.clone());
            if let Some(h) = self.hub_dof {
                let r = self.radius;
                map.dofs.push(h);
                map.columns
                    .push(Vector4::new(r + x_nodes[e], 1.0, r + x_nodes[e + 1], 1.0));
            }
            mass_maps.push(map);
        }
        (stiffness_maps, mass_maps)
    }
}

/// A model's lumped terms: the payload's, the hub's and rotor's inertias, the joint's
/// spring, and the rigid-body mode of a free hub or rotor.
struct Lumps {
    masses: Vec<Lumped>,
    springs: Vec<Lumped>,
    rigid_modes: Vec<Vec<f64>>,
    rigid_chain_dofs: Vec<usize>,
    joint_stiffness: Option<f64>,
}

impl Lumps {
    fn of(model: &Model, layout: &Layout) -> Lumps {
        let (tip_w, tip_t) = layout.tip_dofs();
        let n_dofs = layout.n_dofs();
        let mut lumps = Lumps {
            masses: Vec::new(),
            springs: Vec::new(),
            rigid_modes: Vec::new(),
            rigid_chain_dofs: Vec::new(),
            joint_stiffness: None,
        };
        let Payload {
            mass_kg,
            inertia_kg_m2,
            offset_m,
        } = model.payload;
        let one = |dof: usize, value: f64| Lumped {
            dofs: vec![dof],
            coefs: vec![1.0],
            value,
        };
        if mass_kg > 0.0 {
            let (dofs, coefs) = layout.with_hub(
                vec![tip_w, tip_t],
                vec![1.0, offset_m],
                layout.radius + model.link.length_m() + offset_m,
            );
            lumps.masses.push(Lumped {
                dofs,
                coefs,
                value: mass_kg,
            });
        }
        if inertia_kg_m2 > 0.0 {
            let (dofs, coefs) = layout.with_hub(vec![tip_t], vec![1.0], 1.0);
            lumps.masses.push(Lumped {
                dofs,
                coefs,
                value: inertia_kg_m2,
            });
        }
        let Support::Hub { hub, joint } = model.support else {
            return lumps;
        };
        let h = layout.hub_dof.expect("hub support has a hub DOF");
        if hub.inertia_kg_m2 > 0.0 {
            lumps.masses.push(one(h, hub.inertia_kg_m2));
        }
        match (joint, layout.rotor_dof) {
            (None, _) => {
                let mut r = vec![0.0; n_dofs];
                r[h] = 1.0;
                lumps.rigid_modes.push(r);
                lumps.rigid_chain_dofs.push(h);
            }
            (Some(j), None) => {
                lumps.joint_stiffness = Some(j.stiffness_nm_per_rad);
                lumps.springs.push(one(h, j.stiffness_nm_per_rad));
            }
            (Some(j), Some(r_dof)) => {
                if let Rotor::Free { inertia_kg_m2 } = j.rotor {
                    lumps.masses.push(one(r_dof, inertia_kg_m2));
                }
                lumps.joint_stiffness = Some(j.stiffness_nm_per_rad);
                lumps.springs.push(Lumped {
                    dofs: vec![h, r_dof],
                    coefs: vec![1.0, -1.0],
                    value: j.stiffness_nm_per_rad,
                });
                let mut r = vec![0.0; n_dofs];
                r[h] = 1.0;
                r[r_dof] = 1.0;
                lumps.rigid_modes.push(r);
                lumps.rigid_chain_dofs.push(r_dof);
            }
        }
        lumps
    }
}

/// The full pattern over `n_dofs` DOFs of blocks coupling each list of DOFs with itself,
/// with every diagonal entry.
fn full_pattern<'a>(n_dofs: usize, blocks: impl Iterator<Item = &'a Vec<usize>>) -> CscPattern {
    let mut entries = Vec::new();
    for dofs in blocks {
        for &r in dofs {
            for &c in dofs {
                entries.push((r, c));
            }
        }
    }
    entries.extend((0..n_dofs).map(|d| (d, d)));
    CscPattern::from_entries(n_dofs, entries)
}

impl System {
    /// Build the DOF layout, the patterns and the values for `model`.
    pub fn new(model: &Model) -> Result<System> {
        model.validate()?;
        let link = &model.link;
        let layout = Layout::of(model);
        let n_dofs = layout.n_dofs();
        let length = link.length_m();
        let (stiffness_maps, mass_maps) = layout.element_maps(&link.node_positions_m());
        let (tip_w, tip_t) = layout.tip_dofs();
        let mut lumps = Lumps::of(model, &layout);
        // Tip springs on the absolute tip motion, in nodal coordinates (held directions
        // exist in chain coordinates only; see `super::supports`).
        let (tip_kt, tip_kr) = model.tip.stiffnesses();
        for (k, dof, hub_coef) in [
            (tip_kt, tip_w, layout.radius + length),
            (tip_kr, tip_t, 1.0),
        ] {
            if k > 0.0 && k.is_finite() {
                let (dofs, coefs) = layout.with_hub(vec![dof], vec![1.0], hub_coef);
                lumps.springs.push(Lumped {
                    dofs,
                    coefs,
                    value: k,
                });
            }
        }
        // Every tip support sees the hub's rotation: a rigid-body mode no longer exists,
        // and its coordinate is grounded in the supported solve instead.
        let rigid_before = lumps.rigid_chain_dofs.clone();
        if tip_kt > 0.0 || tip_kr > 0.0 {
            lumps.rigid_modes.clear();
            lumps.rigid_chain_dofs.clear();
        }
        let Lumps {
            masses: lumped_masses,
            springs,
            rigid_modes,
            rigid_chain_dofs,
            joint_stiffness,
        } = lumps;

        // Patterns: full, over all DOFs, with every diagonal entry.
        let k_pattern = full_pattern(
            n_dofs,
            stiffness_maps
                .iter()
                .map(|m| &m.dofs)
                .chain(springs.iter().map(|s| &s.dofs)),
        );
        let m_pattern = full_pattern(
            n_dofs,
            mass_maps
                .iter()
                .map(|m| &m.dofs)
                .chain(lumped_masses.iter().map(|l| &l.dofs)),
        );
        let slots = |pattern: &CscPattern, blocks: &mut dyn Iterator<Item = &Vec<usize>>| {
            blocks.map(|dofs| pattern.block_slots(dofs)).collect()
        };
        let k_element_slots = slots(&k_pattern, &mut stiffness_maps.iter().map(|m| &m.dofs));
        let k_spring_slots = slots(&k_pattern, &mut springs.iter().map(|s| &s.dofs));
        let m_element_slots = slots(&m_pattern, &mut mass_maps.iter().map(|m| &m.dofs));
        let m_lumped_slots = slots(&m_pattern, &mut lumped_masses.iter().map(|l| &l.dofs));
        if link.is_rigid() {
            return Err(Error::invalid(
                "link.beam",
                "a rigid link belongs to an arm ([[arm.links]]); a single link must deform",
            ));
        }
        let mut system = System {
            n_dofs,
            rotor_dof: layout.rotor_dof,
            hub_dof: layout.hub_dof,
            first_node_dof: layout.first_node_dof,
            hub_radius_m: layout.radius,
            tip_dofs: (tip_w, tip_t),
            element: link.element()?,
            props: Vec::new(),
            derivative: DesignVariable::Primary,
            flexibilities: Vec::new(),
            link: link.clone(),
            stiffness_maps,
            mass_maps,
            lumped_masses,
            springs,
            joint_stiffness,
            rigid_modes,
            rigid_chain_dofs,
            k_values: vec![0.0; k_pattern.nnz()],
            k_pattern,
            k_element_slots,
            k_spring_slots,
            m_values: vec![0.0; m_pattern.nnz()],
            m_pattern,
            m_element_slots,
            m_lumped_slots,
            tip_supports: None,
            tip_held: (tip_kt.is_infinite(), tip_kr.is_infinite()),
            bordered: std::sync::OnceLock::new(),
        };
        system.tip_supports = TipSupports::new(&system, tip_kt, tip_kr, &rigid_before);
        system.set_design(&link.design)?;
        Ok(system)
    }

    /// Refill K and M for a new design (same pattern).
    pub fn set_design(&mut self, design: &[f64]) -> Result<()> {
        self.set_sizes(design, None)
    }

    /// Refill K and M for a new design and, where the section has a second size per
    /// element (widths, wall ratios) that is a design variable, new second sizes: one
    /// assembly for both.
    pub fn set_sizes(&mut self, design: &[f64], second: Option<&[f64]>) -> Result<()> {
        // The sizes it was assembled with (a reference analysis right after the assembly,
        // the hub system asked for by both its modes and its dynamics in one analysis):
        // K and M stand as they are. Not with tip supports, whose update after the
        // assembly may have failed.
        let same_second = second.is_none_or(|s| self.link.second_sizes.as_deref() == Some(s));
        if same_second
            && self.tip_supports.is_none()
            && !self.props.is_empty()
            && design == self.link.design.as_slice()
        {
            return Ok(());
        }
        if let Some(sizes) = second {
            let previous = self.link.second_sizes.replace(sizes.to_vec());
            if let Err(e) = self.link.validate() {
                self.link.second_sizes = previous;
                return Err(e);
            }
        }
        if design.len() != self.link.n_elements() {
            return Err(Error::invalid(
                "design",
                format!(
                    "has {} values for {} elements",
                    design.len(),
                    self.link.n_elements()
                ),
            ));
        }
        self.link.validate_design(design)?;
        self.link.design.copy_from_slice(design);
        self.props = (0..self.link.n_elements())
            .map(|e| self.link.element_properties_for(e, self.derivative))
            .collect();
        self.flexibilities = self
            .props
            .iter()
            .map(|p| self.element.clamped_flexibility(p))
            .collect();
        self.k_values.iter_mut().for_each(|v| *v = 0.0);
        self.m_values.iter_mut().for_each(|v| *v = 0.0);
        for e in 0..self.props.len() {
            let ke = self.element.stiffness(&self.props[e]);
            scatter_projected(
                &mut self.k_values,
                &self.k_element_slots[e],
                &self.stiffness_maps[e],
                &ke,
            );
            let me = self.element.mass(&self.props[e]);
            scatter_projected(
                &mut self.m_values,
                &self.m_element_slots[e],
                &self.mass_maps[e],
                &me,
            );
        }
        for (s, slots) in self.springs.iter().zip(&self.k_spring_slots) {
            scatter_lumped(&mut self.k_values, slots, s);
        }
        for (l, slots) in self.lumped_masses.iter().zip(&self.m_lumped_slots) {
            scatter_lumped(&mut self.m_values, slots, l);
        }
        if let Some(mut supports) = self.tip_supports.take() {
            let updated = supports.update(|s, x| self.block_solve_in_place(x, Some(s)));
            self.tip_supports = Some(supports);
            updated?;
        }
        Ok(())
    }

    /// Take the design derivatives (of K_e, M_e and every sensitivity assembled from
    /// them) with respect to `variable` from now on. K and M do not change.
    pub fn set_derivative_variable(&mut self, variable: DesignVariable) {
        if variable == self.derivative {
            return;
        }
        self.derivative = variable;
        for (e, p) in self.props.iter_mut().enumerate() {
            *p = self.link.element_properties_for(e, variable);
        }
    }

    /// The design variable the derivatives refer to.
    pub fn derivative_variable(&self) -> DesignVariable {
        self.derivative
    }

    /// ∂(link mass)/∂x_e with respect to the derivative variable, kg/m.
    pub fn mass_gradient(&self) -> Vec<f64> {
        self.props
            .iter()
            .map(|p| p.density_kg_m3 * p.section.d_area * p.length_m)
            .collect()
    }

    pub fn n_dofs(&self) -> usize {
        self.n_dofs
    }

    pub fn link(&self) -> &Link {
        &self.link
    }

    pub fn element(&self) -> &dyn BeamElement {
        self.element.as_ref()
    }

    pub fn element_properties(&self) -> &[ElementProperties] {
        &self.props
    }

    pub fn stiffness_maps(&self) -> &[DofMap] {
        &self.stiffness_maps
    }

    pub fn mass_maps(&self) -> &[DofMap] {
        &self.mass_maps
    }

    pub fn lumped_masses(&self) -> &[Lumped] {
        &self.lumped_masses
    }

    pub fn hub_dof(&self) -> Option<usize> {
        self.hub_dof
    }

    /// (transverse deflection, slope) DOFs of the tip node.
    pub fn tip_dofs(&self) -> (usize, usize) {
        self.tip_dofs
    }

    /// The chain coordinates of element `e` (0-based): its end node's (deflection, slope)
    /// relative to the rigid extension of its root node, the element's only elastic
    /// motion in chain coordinates.
    pub fn element_chain_dofs(&self, e: usize) -> [usize; 2] {
        let i = self.first_node_dof + 2 * e;
        [i, i + 1]
    }

    /// An element's local displacements in chain coordinates (root clamped: 0, 0, then
    /// its end's deflection and slope), from a chain vector `c`.
    pub fn element_chain_vector(&self, e: usize, c: &[f64]) -> nalgebra::Vector4<f64> {
        let [w, t] = self.element_chain_dofs(e);
        nalgebra::Vector4::new(0.0, 0.0, c[w], c[t])
    }

    /// The DOFs of the link's nodes (after the hub's and the joint's), in the order of the
    /// same mesh clamped at its root.
    pub fn node_dofs(&self) -> std::ops::Range<usize> {
        self.first_node_dof..self.n_dofs
    }

    /// Generalised forces of physical loads: `forces_n[i]` (transverse force, N) and
    /// `moments_nm[i]` (N·m) at node i = 0..n, plus `hub_torque_nm` on the hub.
    ///
    /// The nodal coordinates are relative to the hub, so a force F at node i also does
    /// work (a + x_i)·F on the hub angle, and a moment M does work M on it.
    pub fn nodal_load(&self, forces_n: &[f64], moments_nm: &[f64], hub_torque_nm: f64) -> Vec<f64> {
        let n = self.link.n_elements();
        let mut f = vec![0.0; self.n_dofs];
        let x = self.link.node_positions_m();
        let radius = self.hub_radius_m;
        for i in 0..=n {
            let (fi, mi) = (
                forces_n.get(i).copied().unwrap_or(0.0),
                moments_nm.get(i).copied().unwrap_or(0.0),
            );
            if i > 0 {
                let d = self.first_node_dof + 2 * (i - 1);
                f[d] += fi;
                f[d + 1] += mi;
            }
            if let Some(h) = self.hub_dof {
                f[h] += (radius + x[i]) * fi + mi;
            }
        }
        if let Some(h) = self.hub_dof {
            f[h] += hub_torque_nm;
        }
        f
    }

    /// Absolute transverse deflection and rotation of the tip for nodal displacements `q`
    /// (the hub-frame values plus the rigid motion of the hub).
    pub fn absolute_tip(&self, q: &[f64]) -> (f64, f64) {
        let (w, t) = self.tip_dofs;
        match self.hub_dof {
            Some(h) => (
                q[w] + (self.hub_radius_m + self.link.length_m()) * q[h],
                q[t] + q[h],
            ),
            None => (q[w], q[t]),
        }
    }

    /// Absolute rotation of node i (0 = root) for nodal displacements `q`.
    pub fn absolute_rotation_at_node(&self, q: &[f64], i: usize) -> f64 {
        let t = if i == 0 {
            0.0
        } else {
            q[self.first_node_dof + 2 * (i - 1) + 1]
        };
        t + self.hub_dof.map_or(0.0, |h| q[h])
    }

    /// Absolute transverse deflection of node i (0 = root) for nodal displacements `q`.
    pub fn absolute_deflection_at_node(&self, q: &[f64], i: usize) -> f64 {
        let w = if i == 0 {
            0.0
        } else {
            q[self.first_node_dof + 2 * (i - 1)]
        };
        let arm = self.hub_radius_m + self.link.node_positions_m()[i];
        w + self.hub_dof.map_or(0.0, |h| arm * q[h])
    }

    /// The held tip directions as rows over the nodal DOFs: the absolute tip deflection
    /// (w_tip + (a + L) θ_h) where the tip is pinned, and its rotation (θ_tip + θ_h) where
    /// clamped.
    pub fn held_tip_nodal_rows(&self) -> Vec<Vec<f64>> {
        let (w, t) = self.tip_dofs;
        let mut rows = Vec::new();
        for (held, dof, arm) in [
            (self.tip_held.0, w, self.hub_radius_m + self.link.length_m()),
            (self.tip_held.1, t, 1.0),
        ] {
            if held {
                let mut row = vec![0.0; self.n_dofs];
                row[dof] = 1.0;
                if let Some(h) = self.hub_dof {
                    row[h] = arm;
                }
                rows.push(row);
            }
        }
        rows
    }

    /// Rigid-body modes as exact vectors (not normalised), one per free hub.
    pub fn rigid_modes(&self) -> &[Vec<f64>] {
        &self.rigid_modes
    }

    /// y = M x.
    pub fn mass_mul(&self, x: &[f64], y: &mut [f64]) {
        csc_mul(&self.m_pattern, &self.m_values, x, y);
    }

    /// Y = M X for `width` vectors stored row by row (entry (i, j) at i·width + j), so that
    /// each matrix entry is loaded once for all vectors.
    pub fn mass_mul_rows(&self, x: &[f64], y: &mut [f64], width: usize) {
        y.iter_mut().for_each(|v| *v = 0.0);
        let p = &self.m_pattern;
        for c in 0..p.n {
            let xc = &x[c * width..(c + 1) * width];
            for k in p.col_ptr[c]..p.col_ptr[c + 1] {
                let v = self.m_values[k];
                let r = p.row_idx[k];
                for (yi, xi) in y[r * width..(r + 1) * width].iter_mut().zip(xc) {
                    *yi += v * xi;
                }
            }
        }
    }

    /// y = K q in nodal coordinates.
    pub fn stiffness_mul(&self, x: &[f64], y: &mut [f64]) {
        csc_mul(&self.k_pattern, &self.k_values, x, y);
    }

    /// The stored entries (row, column, value) of K, both triangles: what a sparse
    /// factorisation of a combination of K and M is built from.
    pub fn stiffness_entries(&self) -> Vec<(usize, usize, f64)> {
        entries(&self.k_pattern, &self.k_values)
    }

    /// The stored entries (row, column, value) of M, both triangles.
    pub fn mass_entries(&self) -> Vec<(usize, usize, f64)> {
        entries(&self.m_pattern, &self.m_values)
    }

    /// qᵀ K q as a sum of element strain energies and spring energies (each term ≥ 0).
    pub fn stiffness_energy2(&self, q: &[f64]) -> f64 {
        let elements: f64 = self
            .stiffness_maps
            .iter()
            .zip(&self.props)
            .map(|(m, p)| self.element.strain_energy2(p, &m.gather(q)))
            .sum();
        let springs: f64 = self
            .springs
            .iter()
            .map(|s| s.value * s.amplitude(q).powi(2))
            .sum();
        elements + springs
    }

    /// qᵀ M q as a sum of element and lumped kinetic terms (each term ≥ 0).
    pub fn mass_energy2(&self, q: &[f64]) -> f64 {
        let elements: f64 = self
            .mass_maps
            .iter()
            .zip(&self.props)
            .map(|(m, p)| {
                let u = m.gather(q);
                (u.transpose() * self.element.mass(p) * u)[(0, 0)]
            })
            .sum();
        let lumped: f64 = self
            .lumped_masses
            .iter()
            .map(|l| l.value * l.amplitude(q).powi(2))
            .sum();
        elements + lumped
    }

    /// Dense K over all DOFs, for tests and small exports.
    pub fn dense_stiffness(&self) -> Vec<Vec<f64>> {
        dense(&self.k_pattern, &self.k_values)
    }

    /// Dense M over all DOFs.
    pub fn dense_mass(&self) -> Vec<Vec<f64>> {
        dense(&self.m_pattern, &self.m_values)
    }
}

/// values[slot(i, j)] += c_iᵀ A c_j for the columns c of `map` (A symmetric): each pair is
/// computed once and written to both triangles, so the assembled matrix is exactly
/// symmetric.
fn scatter_projected(
    values: &mut [f64],
    slots: &[usize],
    map: &DofMap,
    a: &nalgebra::Matrix4<f64>,
) {
    let d = map.dofs.len();
    let mut add = |slot: usize, v: f64| {
        if slot != NOT_STORED {
            values[slot] += v;
        }
    };
    for i in 0..d {
        let aci = a * map.columns[i];
        add(slots[i * d + i], map.columns[i].dot(&aci));
        for j in i + 1..d {
            let v = map.columns[j].dot(&aci);
            add(slots[i * d + j], v);
            add(slots[j * d + i], v);
        }
    }
}

fn scatter_lumped(values: &mut [f64], slots: &[usize], l: &Lumped) {
    let d = l.dofs.len();
    for i in 0..d {
        for j in 0..d {
            let slot = slots[i * d + j];
            if slot != NOT_STORED {
                values[slot] += l.value * l.coefs[i] * l.coefs[j];
            }
        }
    }
}

fn csc_mul(p: &CscPattern, values: &[f64], x: &[f64], y: &mut [f64]) {
    y.iter_mut().for_each(|v| *v = 0.0);
    for c in 0..p.n {
        let xc = x[c];
        for k in p.col_ptr[c]..p.col_ptr[c + 1] {
            y[p.row_idx[k]] += values[k] * xc;
        }
    }
}

fn entries(p: &CscPattern, values: &[f64]) -> Vec<(usize, usize, f64)> {
    let mut out = Vec::with_capacity(values.len());
    for c in 0..p.n {
        for k in p.col_ptr[c]..p.col_ptr[c + 1] {
            out.push((p.row_idx[k], c, values[k]));
        }
    }
    out
}

fn dense(p: &CscPattern, values: &[f64]) -> Vec<Vec<f64>> {
    let mut m = vec![vec![0.0; p.n]; p.n];
    for c in 0..p.n {
        for k in p.col_ptr[c]..p.col_ptr[c + 1] {
            m[p.row_idx[k]][c] = values[k];
        }
    }
    m
}
