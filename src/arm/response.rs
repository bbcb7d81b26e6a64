//! An arm's motion in time under one input, about the configuration of the file, with
//! the arm's dampers: a torque at one actuator (the hub or a sprung joint), or a force on
//! the tip along a fixed direction (a payload picked up, a push).
//!
//! The arm is reduced as for its damped modes (see [`super::damping`]) to the lowest
//! undamped modes and the static responses to each damper and to the input's load
//! pattern b (the actuator's moment pair, or the direction on the tip's translations), so
//! that a slow input gives the static deflection K⁻¹b T exactly. In the state
//! x = (z, ż) of q = V z,
//!
//! ```text
//!   ẋ = A x + B T(t),   A = [[0, I], [−K_V, −D]],   B = [0; Vᵀ b],
//! ```
//!
//! stepped exactly for a torque linear over each step (first-order hold): with
//! N = [[A, B, 0], [0, 0, 1], [0, 0, 0]], e^{N h} = [[Φ, Γ₁, Γ₂], …] and
//! x_{k+1} = Φ x_k + Γ₁ T_k + Γ₂ (T_{k+1} − T_k)/h (nalgebra's matrix exponential). The
//! response is exact at the steps for every piecewise-linear torque whose corners fall on
//! them (the trapezoidal, triangular and bang-bang moves and tables on the step grid), and
//! second order in h otherwise. Tip displacements are in the base frame.

use super::damping::ArmDamping;
use super::Arm;
use crate::dynamics::TorqueInput;
use crate::error::Result;
use crate::linalg::dot;
use nalgebra::{DMatrix, DVector};

/// What drives an arm in a simulation.
#[derive(Clone, Debug, PartialEq)]
pub enum ArmInput {
    /// A torque (N·m) on a joint, numbered as the joint angles: 1 the base (hub), k ≥ 2
    /// the joint between links k − 1 and k.
    JointTorque { joint: usize },
    /// A force (N) on the tip along the unit vector `direction` (base frame: two
    /// components for a planar arm, three for a spatial one).
    TipForce { direction: Vec<f64> },
}

/// How an input and its own displacement are named in outputs.
pub struct InputLabels {
    /// `response.csv`'s columns: the input's and its own displacement's.
    pub columns: [&'static str; 2],
    /// The plot's series: the input's name, its unit, its own displacement's name and
    /// axis.
    pub name: &'static str,
    pub unit: &'static str,
    pub own_name: &'static str,
    pub own_axis: &'static str,
}

impl ArmInput {
    /// The names of the input and of its own displacement (the joint's rotation, or the
    /// tip's displacement along the force).
    pub fn labels(&self) -> InputLabels {
        match self {
            ArmInput::JointTorque { .. } => InputLabels {
                columns: ["torque_nm", "joint_rotation_rad"],
                name: "torque",
                unit: "N·m",
                own_name: "rotation",
                own_axis: "joint rotation (mrad)",
            },
            ArmInput::TipForce { .. } => InputLabels {
                columns: ["force_n", "tip_along_force_m"],
                name: "force",
                unit: "N",
                own_name: "along the force",
                own_axis: "tip along the force (mm)",
            },
        }
    }
}

/// A simulation of an arm.
#[derive(Clone, Debug, PartialEq)]
pub struct ArmSimulation {
    pub duration_s: f64,
    pub time_step_s: f64,
    /// Rows of the output every this many steps.
    pub output_every: usize,
    pub input: ArmInput,
    /// The input's time history (N·m for a torque, N for a force).
    pub torque: TorqueInput,
}

/// The load pattern of a tip force along `direction` on the tip's translations `tip`
/// (nodal combinations, one per base axis).
pub(crate) fn tip_force_pattern(tip: &[&[(usize, f64)]], direction: &[f64]) -> Vec<(usize, f64)> {
    tip.iter()
        .zip(direction)
        .flat_map(|(combination, a)| combination.iter().map(move |&(d, c)| (d, a * c)))
        .filter(|e| e.1 != 0.0)
        .collect()
}

/// The sampled response.
#[derive(Clone, Debug, PartialEq)]
pub struct ArmResponse {
    pub time_s: Vec<f64>,
    /// The input: the torque (N·m), or the tip force (N) with [`ArmInput::TipForce`].
    pub torque_nm: Vec<f64>,
    /// The tip's displacement in the base frame, m: (X, Y) for a planar arm, (X, Y, Z) for
    /// a spatial one.
    pub tip_m: Vec<Vec<f64>>,
    /// The input's own displacement: the driven joint's rotation (its relative rotation;
    /// the hub's own), rad, or with a tip force the tip's displacement along it, m.
    pub joint_rotation_rad: Vec<f64>,
    /// Where the arm has a free hub or joint: the tip's displacement relative to their
    /// rigid-body rotations (the links' deflection as seen from the turning hub and
    /// links, in the base frame's directions), m; empty otherwise.
    pub relative_tip_m: Vec<Vec<f64>>,
    /// When the torque ends, s.
    pub torque_end_s: f64,
    /// What drove the arm.
    pub input: ArmInput,
}

impl ArmResponse {
    /// The largest tip displacement over the run and after the torque ends, m.
    pub fn tip_maxima_m(&self) -> (f64, f64) {
        self.maxima(&self.tip_m)
    }

    /// [`ArmResponse::tip_maxima_m`] of the tip's displacement relative to the free joints'
    /// rigid-body rotations, where the arm has free joints.
    pub fn relative_maxima_m(&self) -> Option<(f64, f64)> {
        (!self.relative_tip_m.is_empty()).then(|| self.maxima(&self.relative_tip_m))
    }

    /// The largest length of a displacement series over the run and after the torque ends.
    fn maxima(&self, series: &[Vec<f64>]) -> (f64, f64) {
        let mut all: f64 = 0.0;
        let mut residual: f64 = 0.0;
        for (t, tip) in self.time_s.iter().zip(series) {
            let r = tip.iter().map(|v| v * v).sum::<f64>().sqrt();
            all = all.max(r);
            if *t > self.torque_end_s {
                residual = residual.max(r);
            }
        }
        (all, residual)
    }
}

impl Arm {
    /// The response at `angles_rad` to `sim`'s input, with the dampers `damping`, in the
    /// basis of the lowest `modes` + 4 undamped modes and the static responses.
    pub fn simulate(
        &self,
        damping: &ArmDamping,
        angles_rad: &[f64],
        modes: usize,
        sim: &ArmSimulation,
    ) -> Result<ArmResponse> {
        let reduced = self.reduced(damping, angles_rad, modes, Some(&sim.input))?;
        let tip: Vec<&[(usize, f64)]> = reduced.system.tip.iter().map(|t| t.as_slice()).collect();
        step_response(
            (&reduced.basis, &reduced.relative),
            &reduced.state_matrix(),
            &reduced.actuator,
            &tip,
            sim,
        )
    }
}

/// The response of the reduced arm (basis, state matrix) to `sim`'s input on the load
/// pattern `actuator`, with the tip's components `tip` (nodal combinations) as outputs, also
/// relative to the free joints' rigid-body rotations where `relative` (the basis so) is
/// not empty.
pub(crate) fn step_response(
    (basis, relative): (&[Vec<f64>], &[Vec<f64>]),
    state: &DMatrix<f64>,
    actuator: &[(usize, f64)],
    tip: &[&[(usize, f64)]],
    sim: &ArmSimulation,
) -> Result<ArmResponse> {
    let m = basis.len();
    let h = sim.time_step_s;
    let steps = (sim.duration_s / h).round() as usize;
    // N h and its exponential.
    let mut big = DMatrix::<f64>::zeros(2 * m + 2, 2 * m + 2);
    big.view_mut((0, 0), (2 * m, 2 * m)).copy_from(&(state * h));
    for (i, v) in basis.iter().enumerate() {
        big[(m + i, 2 * m)] = h * actuator.iter().map(|&(d, s)| s * v[d]).sum::<f64>();
    }
    big[(2 * m, 2 * m + 1)] = h;
    let e = exponential(&big)?;
    let phi = e.view((0, 0), (2 * m, 2 * m)).into_owned();
    let gamma1: DVector<f64> = e.view((0, 2 * m), (2 * m, 1)).column(0).into_owned();
    let gamma2: DVector<f64> = e.view((0, 2 * m + 1), (2 * m, 1)).column(0) / h;
    // Outputs as rows over z: the tip's components and the joint's rotation.
    let rows_of = |vectors: &[Vec<f64>], combination: &[(usize, f64)]| -> Vec<f64> {
        vectors
            .iter()
            .map(|v| combination.iter().map(|&(d, a)| a * v[d]).sum())
            .collect()
    };
    let tip_rows: Vec<Vec<f64>> = tip.iter().map(|c| rows_of(basis, c)).collect();
    let relative_rows: Vec<Vec<f64>> = if relative.is_empty() {
        Vec::new()
    } else {
        tip.iter().map(|c| rows_of(relative, c)).collect()
    };
    let rotation = rows_of(basis, actuator);
    let mut out = ArmResponse {
        time_s: Vec::new(),
        torque_nm: Vec::new(),
        tip_m: Vec::new(),
        joint_rotation_rad: Vec::new(),
        relative_tip_m: Vec::new(),
        torque_end_s: sim.torque.end_s(),
        input: sim.input.clone(),
    };
    let mut x = DVector::<f64>::zeros(2 * m);
    let mut record = |k: usize, x: &DVector<f64>, torque: f64| {
        let z = &x.as_slice()[..m];
        out.time_s.push(k as f64 * h);
        out.torque_nm.push(torque);
        out.tip_m.push(tip_rows.iter().map(|r| dot(r, z)).collect());
        out.joint_rotation_rad.push(dot(&rotation, z));
        if !relative_rows.is_empty() {
            out.relative_tip_m
                .push(relative_rows.iter().map(|r| dot(r, z)).collect());
        }
    };
    let mut torque = sim.torque.value(0.0);
    record(0, &x, torque);
    for k in 1..=steps {
        let next = sim.torque.value(k as f64 * h);
        x = &phi * &x + &gamma1 * torque + &gamma2 * (next - torque);
        torque = next;
        if k % sim.output_every == 0 || k == steps {
            record(k, &x, torque);
        }
    }
    Ok(out)
}

/// e^N by nalgebra's scaling and squaring, with N first scaled by 2^−s where its norm is
/// beyond 1e8: nalgebra's estimate of its own scaling takes ‖|N|²⁷‖, which overflows for
/// norms above about 1e11 (a damper of 1e65 N·m·s/rad asked for 2⁶⁴ squarings). Below 1e8
/// the result is nalgebra's alone. A non-finite N is refused.
fn exponential(n: &DMatrix<f64>) -> Result<DMatrix<f64>> {
    let norm = n.iter().fold(0.0_f64, |m, v| m.max(v.abs())) * n.nrows() as f64;
    if !norm.is_finite() {
        return Err(crate::error::Error::Numerical {
            routine: "arm simulation",
            reason: "the reduced state matrix is not finite (a spring, damper or mass beyond \
                     floating point)"
                .into(),
        });
    }
    let s = if norm > 1e8 {
        (norm / 1e8).log2().ceil() as i32
    } else {
        0
    };
    let mut e = (n * 2f64.powi(-s)).exp();
    for _ in 0..s {
        e = &e * &e;
    }
    Ok(e)
}
