//! The `[simulation]` section: a hub-torque run of the link on its hub.
//!
//! ```toml
//! [simulation]
//! duration_s = 2.0
//! time_step_s = 1e-4            # default 1e-4
//! integrator = "newmark"        # or "hht" (with hht_alpha); newmark_gamma / newmark_beta
//! rayleigh_alpha = 0.0          # C = alpha M + beta K
//! rayleigh_beta = 0.0
//! damping_ratio = 0.0           # modal, every elastic mode (adds to Rayleigh)
//! residual_from_s = 0.5         # default: the end of the torque
//! settling_tolerance_m = 1e-4   # default: 5 % of the largest tip deflection
//! output_interval_s = 1e-3      # rows of response.csv; default: about 2000 rows
//! [simulation.torque]
//! kind = "sine"                 # "triangular", "trapezoidal", "bang-bang", "table"
//! amplitude_nm = 10.0           # or half_impulse_ns = ∫ over the first half
//! duration_s = 0.5
//! rise_fraction = 0.25          # trapezoidal only
//! file = "torque.csv"           # table only: columns time_s, torque_nm
//! [simulation.controller]
//! kind = "pd"                   # or "energy-based" (with kf)
//! target_deg = 11.2
//! kp = 15.239                   # and kv; or closed_loop_rad_s for the rigid-system gains
//! kv = 11.148
//! ```
//!
//! Validation runs no analysis; the controller's rigid-system gains depend on the payload
//! and are resolved per case by [`Problem::simulation_for`].

use super::{finite, invalid, non_negative, positive, Problem};
use crate::dynamics::{Controller, Integrator, Simulation, TorqueInput};
use crate::error::Result;
use crate::fem::Link;
use serde::Deserialize;
use std::path::Path;

/// Most time steps of one run: the history takes 72 bytes a step.
pub const MAX_STEPS: usize = 20_000_000;

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimulationSpec {
    pub duration_s: f64,
    pub time_step_s: Option<f64>,
    pub integrator: Option<IntegratorKind>,
    pub newmark_gamma: Option<f64>,
    pub newmark_beta: Option<f64>,
    pub hht_alpha: Option<f64>,
    pub rayleigh_alpha: Option<f64>,
    pub rayleigh_beta: Option<f64>,
    /// Modal damping ratio of every elastic mode.
    pub damping_ratio: Option<f64>,
    pub residual_from_s: Option<f64>,
    pub settling_tolerance_m: Option<f64>,
    pub output_interval_s: Option<f64>,
    /// q of the p-norm that smooths the maximum over time steps in the dynamic responses
    /// `dynamic_tip_deflection_m` and `residual_vibration_m` (default 100).
    pub aggregation_exponent: Option<f64>,
    pub torque: Option<TorqueSpec>,
    pub controller: Option<ControllerSpec>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum IntegratorKind {
    Newmark,
    Hht,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TorqueKind {
    Sine,
    Triangular,
    Trapezoidal,
    BangBang,
    Table,
}

impl TorqueKind {
    fn name(self) -> &'static str {
        match self {
            TorqueKind::Sine => "sine",
            TorqueKind::Triangular => "triangular",
            TorqueKind::Trapezoidal => "trapezoidal",
            TorqueKind::BangBang => "bang-bang",
            TorqueKind::Table => "table",
        }
    }
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TorqueSpec {
    pub kind: TorqueKind,
    pub amplitude_nm: Option<f64>,
    pub half_impulse_ns: Option<f64>,
    pub duration_s: Option<f64>,
    pub rise_fraction: Option<f64>,
    pub file: Option<String>,
}

/// A force's time history: a torque's kinds and fields, its amplitude in N
/// (`amplitude_n`) and its half impulse in N·s.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ForceSpec {
    pub kind: TorqueKind,
    pub amplitude_n: Option<f64>,
    pub half_impulse_ns: Option<f64>,
    pub duration_s: Option<f64>,
    pub rise_fraction: Option<f64>,
    pub file: Option<String>,
}

impl ForceSpec {
    /// The force of this table (in the time-history type torques use), its fields named
    /// under `table` in errors.
    pub(crate) fn validate_as(&self, base: Option<&Path>, table: &str) -> Result<TorqueInput> {
        TorqueSpec {
            kind: self.kind,
            amplitude_nm: self.amplitude_n,
            half_impulse_ns: self.half_impulse_ns,
            duration_s: self.duration_s,
            rise_fraction: self.rise_fraction,
            file: self.file.clone(),
        }
        .validate_named(base, table, "amplitude_n", "force")
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ControllerKind {
    Pd,
    EnergyBased,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerSpec {
    pub kind: ControllerKind,
    pub target_deg: f64,
    pub kp: Option<f64>,
    pub kv: Option<f64>,
    pub closed_loop_rad_s: Option<f64>,
    pub kf: Option<f64>,
}

/// The settings of a validated `[simulation]`, the torque read, gains still per case.
#[derive(Clone, Debug, PartialEq)]
pub struct SimulationSettings {
    pub simulation: Simulation,
    /// Rows of response.csv are written this far apart, s.
    pub output_interval_s: f64,
    /// Gains from the equivalent rigid system at this closed-loop frequency (rad/s).
    pub closed_loop_rad_s: Option<f64>,
    /// q of the p-norm over time steps in the dynamic responses.
    pub aggregation_exponent: f64,
}

impl TorqueSpec {
    fn validate(&self, base: Option<&Path>) -> Result<TorqueInput> {
        self.validate_as(base, "simulation.torque")
    }

    /// The torque of this table, its fields named under `table` in errors.
    pub(crate) fn validate_as(&self, base: Option<&Path>, table: &str) -> Result<TorqueInput> {
        self.validate_named(base, table, "amplitude_nm", "torque")
    }

    /// The time history of this table, its amplitude field called `amplitude_key` and the
    /// input `what` in errors (a torque's `amplitude_nm`, a force's `amplitude_n`).
    fn validate_named(
        &self,
        base: Option<&Path>,
        table: &str,
        amplitude_key: &str,
        what: &str,
    ) -> Result<TorqueInput> {
        let kind = self.kind;
        let refuse_key = |present: bool, key: &str| -> Result<()> {
            if present {
                Err(invalid(
                    &format!("{table}.{key}"),
                    format!("does not apply to a {} {what}", kind.name()),
                ))
            } else {
                Ok(())
            }
        };
        if kind == TorqueKind::Table {
            refuse_key(self.amplitude_nm.is_some(), amplitude_key)?;
            refuse_key(self.half_impulse_ns.is_some(), "half_impulse_ns")?;
            refuse_key(self.duration_s.is_some(), "duration_s")?;
            refuse_key(self.rise_fraction.is_some(), "rise_fraction")?;
            let file = self.file.as_ref().ok_or_else(|| {
                invalid(
                    &format!("{table}.file"),
                    format!("missing: a table {what} reads a CSV file"),
                )
            })?;
            let path = match base {
                Some(dir) if Path::new(file).is_relative() => dir.join(file),
                _ => Path::new(file).to_path_buf(),
            };
            return TorqueInput::table_from_csv(&path, &format!("{table}.file"));
        }
        refuse_key(self.file.is_some(), "file")?;
        if kind != TorqueKind::Trapezoidal {
            refuse_key(self.rise_fraction.is_some(), "rise_fraction")?;
        }
        let duration = positive(
            &format!("{table}.duration_s"),
            self.duration_s.ok_or_else(|| {
                invalid(
                    &format!("{table}.duration_s"),
                    format!("missing: how long the {what} acts"),
                )
            })?,
        )?;
        let rise = match self.rise_fraction {
            None => 0.25,
            Some(r) => {
                if !(finite(&format!("{table}.rise_fraction"), r)? > 0.0 && r <= 0.5) {
                    return Err(invalid(
                        &format!("{table}.rise_fraction"),
                        format!("must be in (0, 0.5] (rise and fall share each half), got {r}"),
                    ));
                }
                r
            }
        };
        let amplitude = match (self.amplitude_nm, self.half_impulse_ns) {
            (Some(a), None) => finite(&format!("{table}.{amplitude_key}"), a)?,
            (None, Some(i)) => TorqueInput::amplitude_for_half_impulse(
                kind.name(),
                finite(&format!("{table}.half_impulse_ns"), i)?,
                duration,
                rise,
            ),
            _ => {
                return Err(invalid(
                    &format!("{table}.{amplitude_key}"),
                    format!("give exactly one of `{amplitude_key}` and `half_impulse_ns`"),
                ))
            }
        };
        // The response is linear in the amplitude; one beyond the computable range gives
        // displacements that overflow into null figures.
        if amplitude.abs() > crate::error::SCALE_LIMIT {
            return Err(invalid(
                &format!("{table}.{amplitude_key}"),
                format!("{amplitude:e} is {}", crate::error::OUT_OF_SCALE),
            ));
        }
        Ok(match kind {
            TorqueKind::Sine => TorqueInput::Sine {
                amplitude_nm: amplitude,
                duration_s: duration,
            },
            TorqueKind::Triangular => TorqueInput::Triangular {
                amplitude_nm: amplitude,
                duration_s: duration,
            },
            TorqueKind::Trapezoidal => TorqueInput::Trapezoidal {
                amplitude_nm: amplitude,
                duration_s: duration,
                rise_fraction: rise,
            },
            TorqueKind::BangBang => TorqueInput::BangBang {
                amplitude_nm: amplitude,
                duration_s: duration,
            },
            TorqueKind::Table => unreachable!("handled above"),
        })
    }
}

impl ControllerSpec {
    /// The controller with given gains, or with gains to be resolved per case (`kp = kv =
    /// 0` and the closed-loop frequency returned).
    fn validate(&self) -> Result<(Controller, Option<f64>)> {
        let target = finite("simulation.controller.target_deg", self.target_deg)?;
        let kf = match (self.kind, self.kf) {
            (ControllerKind::Pd, Some(_)) => {
                return Err(invalid(
                    "simulation.controller.kf",
                    "the PD law has no kf: use kind = \"energy-based\"",
                ))
            }
            (ControllerKind::Pd, None) => 0.0,
            (ControllerKind::EnergyBased, Some(k)) => non_negative("simulation.controller.kf", k)?,
            (ControllerKind::EnergyBased, None) => {
                return Err(invalid(
                    "simulation.controller.kf",
                    "missing: the energy-based law needs its gain kf",
                ))
            }
        };
        let (kp, kv, omega) = match (self.kp, self.kv, self.closed_loop_rad_s) {
            (Some(kp), Some(kv), None) => (
                non_negative("simulation.controller.kp", kp)?,
                non_negative("simulation.controller.kv", kv)?,
                None,
            ),
            (None, None, Some(w)) => (
                0.0,
                0.0,
                Some(positive("simulation.controller.closed_loop_rad_s", w)?),
            ),
            _ => {
                return Err(invalid(
                    "simulation.controller.kp",
                    "give both kp and kv, or closed_loop_rad_s for the gains of the \
                     equivalent rigid system (eq. 3.34-3.35)",
                ))
            }
        };
        Ok((
            Controller {
                target_rad: target.to_radians(),
                kp,
                kv,
                kf,
            },
            omega,
        ))
    }
}

impl SimulationSpec {
    /// Check every field; `base` is the problem file's directory (for a torque table).
    pub fn validate(&self, base: Option<&Path>) -> Result<SimulationSettings> {
        let duration = positive("simulation.duration_s", self.duration_s)?;
        let dt = positive("simulation.time_step_s", self.time_step_s.unwrap_or(1e-4))?;
        if dt > duration {
            return Err(invalid(
                "simulation.time_step_s",
                format!("{dt} s is longer than the run's duration_s {duration} s"),
            ));
        }
        let steps = duration / dt;
        if steps > MAX_STEPS as f64 {
            return Err(invalid(
                "simulation.time_step_s",
                format!(
                    "{dt} s makes {steps:.3e} steps of {duration} s, more than the {MAX_STEPS} \
                     a run may take"
                ),
            ));
        }
        let integrator = self.integrator()?;
        let torque = self.torque.as_ref().map(|t| t.validate(base)).transpose()?;
        let (controller, closed_loop) = match &self.controller {
            None => (None, None),
            Some(c) => {
                let (c, w) = c.validate()?;
                (Some(c), w)
            }
        };
        if torque.is_none() && controller.is_none() {
            return Err(invalid(
                "simulation.torque",
                "missing: give a [simulation.torque], a [simulation.controller], or both",
            ));
        }
        let residual_from_s = match (self.residual_from_s, &torque) {
            (Some(r), _) => {
                let r = non_negative("simulation.residual_from_s", r)?;
                if r > duration {
                    return Err(invalid(
                        "simulation.residual_from_s",
                        format!("{r} s is after the end of the run ({duration} s)"),
                    ));
                }
                r
            }
            (None, Some(t)) => t.end_s().min(duration),
            (None, None) => {
                return Err(invalid(
                    "simulation.residual_from_s",
                    "missing: without an open-loop torque, say from when residual vibration \
                     is measured",
                ))
            }
        };
        let settling_tolerance_m = self
            .settling_tolerance_m
            .map(|v| positive("simulation.settling_tolerance_m", v))
            .transpose()?;
        let output_interval_s = match self.output_interval_s {
            Some(v) => {
                let v = positive("simulation.output_interval_s", v)?;
                if v < dt {
                    return Err(invalid(
                        "simulation.output_interval_s",
                        format!("{v} s is shorter than the time step {dt} s"),
                    ));
                }
                v
            }
            None => (duration / 2000.0).max(dt),
        };
        let aggregation_exponent = match self.aggregation_exponent {
            None => 100.0,
            Some(q) => {
                if !(finite("simulation.aggregation_exponent", q)? >= 2.0 && q <= 1e4) {
                    return Err(invalid(
                        "simulation.aggregation_exponent",
                        format!("must be from 2 to 10000, got {q}"),
                    ));
                }
                q
            }
        };
        Ok(SimulationSettings {
            aggregation_exponent,
            simulation: Simulation {
                duration_s: duration,
                time_step_s: dt,
                integrator,
                rayleigh_alpha: non_negative(
                    "simulation.rayleigh_alpha",
                    self.rayleigh_alpha.unwrap_or(0.0),
                )?,
                rayleigh_beta: non_negative(
                    "simulation.rayleigh_beta",
                    self.rayleigh_beta.unwrap_or(0.0),
                )?,
                modal_damping_ratio: {
                    let z = non_negative(
                        "simulation.damping_ratio",
                        self.damping_ratio.unwrap_or(0.0),
                    )?;
                    if z >= 1.0 {
                        return Err(invalid(
                            "simulation.damping_ratio",
                            format!("must be below 1 (critical damping), got {z}"),
                        ));
                    }
                    z
                },
                torque,
                controller,
                residual_from_s,
                settling_tolerance_m,
            },
            output_interval_s,
            closed_loop_rad_s: closed_loop,
        })
    }

    /// The time integrator: Newmark's (γ ≥ ½, β ≥ (γ + ½)²/4, unconditionally stable) or
    /// HHT-α (α in [−1/3, 0]), each refusing the other's parameters.
    fn integrator(&self) -> Result<Integrator> {
        Ok(match self.integrator.unwrap_or(IntegratorKind::Newmark) {
            IntegratorKind::Newmark => {
                if self.hht_alpha.is_some() {
                    return Err(invalid(
                        "simulation.hht_alpha",
                        "applies to integrator = \"hht\" only",
                    ));
                }
                let gamma = finite(
                    "simulation.newmark_gamma",
                    self.newmark_gamma.unwrap_or(0.5),
                )?;
                let beta = finite("simulation.newmark_beta", self.newmark_beta.unwrap_or(0.25))?;
                if gamma < 0.5 {
                    return Err(invalid(
                        "simulation.newmark_gamma",
                        format!(
                            "must be at least 0.5 (below it the scheme adds energy), got {gamma}"
                        ),
                    ));
                }
                if beta < 0.25 * (gamma + 0.5).powi(2) - 1e-15 {
                    return Err(invalid(
                        "simulation.newmark_beta",
                        format!(
                            "must be at least (γ + ½)²/4 = {} for a stable step whatever the \
                             highest frequency, got {beta}",
                            0.25 * (gamma + 0.5).powi(2)
                        ),
                    ));
                }
                Integrator::Newmark { gamma, beta }
            }
            IntegratorKind::Hht => {
                for (key, v) in [
                    ("newmark_gamma", self.newmark_gamma),
                    ("newmark_beta", self.newmark_beta),
                ] {
                    if v.is_some() {
                        return Err(invalid(
                            &format!("simulation.{key}"),
                            "HHT-α sets γ and β from hht_alpha",
                        ));
                    }
                }
                let alpha = finite("simulation.hht_alpha", self.hht_alpha.unwrap_or(-0.05))?;
                if !(-1.0 / 3.0..=0.0).contains(&alpha) {
                    return Err(invalid(
                        "simulation.hht_alpha",
                        format!("must be in [-1/3, 0], got {alpha}"),
                    ));
                }
                Integrator::Hht { alpha }
            }
        })
    }
}

impl Problem {
    /// The simulation of payload case `case` (an index into `payloads`) on `link`, with
    /// rigid-system controller gains resolved for that case.
    pub fn simulation_for(&self, case: usize, link: &Link) -> Result<Simulation> {
        self.simulation_with_payload(link, self.payloads[case].payload.mass_kg)
    }

    /// The simulation of `link` carrying a tip mass of `tip_mass_kg`.
    pub fn simulation_with_payload(&self, link: &Link, tip_mass_kg: f64) -> Result<Simulation> {
        let settings = self.simulation.as_ref().ok_or_else(|| {
            invalid(
                "simulation",
                "missing: add a [simulation] section to simulate",
            )
        })?;
        let hub = self.hub.ok_or_else(|| {
            invalid(
                "hub",
                "a simulation drives the hub with a torque: add a [hub] section",
            )
        })?;
        let mut sim = settings.simulation.clone();
        if let (Some(c), Some(w)) = (sim.controller.as_mut(), settings.closed_loop_rad_s) {
            let j = Controller::equivalent_inertia(link, &hub, tip_mass_kg);
            (c.kp, c.kv) = Controller::rigid_gains(j, w);
        }
        Ok(sim)
    }
}

/// `[frequency_response]`: the steady response to a harmonic hub torque over a band.
///
/// ```toml
/// [frequency_response]
/// from_hz = 0.5
/// to_hz = 200.0
/// points = 2000            # default 2000
/// damping_ratio = 0.01     # modal; or rayleigh_alpha / rayleigh_beta (default ζ = 0.01)
/// excitation = "hub-torque" # or "hub-motion" (a prescribed hub angle; per radian)
/// ```
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrequencyResponseSpec {
    pub from_hz: f64,
    pub to_hz: f64,
    pub points: Option<usize>,
    pub damping_ratio: Option<f64>,
    pub rayleigh_alpha: Option<f64>,
    pub rayleigh_beta: Option<f64>,
    pub excitation: Option<crate::dynamics::frf::Excitation>,
}

/// A validated `[frequency_response]`.
#[derive(Clone, Debug, PartialEq)]
pub struct FrequencyResponseSettings {
    pub frequencies_hz: Vec<f64>,
    pub damping: crate::dynamics::frf::Damping,
    pub excitation: crate::dynamics::frf::Excitation,
}

/// Most points of a frequency grid.
pub const MAX_FREQUENCY_POINTS: usize = 1_000_000;

impl FrequencyResponseSpec {
    pub fn validate(&self) -> Result<FrequencyResponseSettings> {
        use crate::dynamics::frf::{grid, Damping};
        let from = positive("frequency_response.from_hz", self.from_hz)?;
        let to = positive("frequency_response.to_hz", self.to_hz)?;
        if to <= from {
            return Err(invalid(
                "frequency_response.to_hz",
                format!("{to} Hz must be above from_hz ({from} Hz)"),
            ));
        }
        let points = self.points.unwrap_or(2000);
        if !(3..=MAX_FREQUENCY_POINTS).contains(&points) {
            return Err(invalid(
                "frequency_response.points",
                format!("must be from 3 to {MAX_FREQUENCY_POINTS}, got {points}"),
            ));
        }
        let damping = match (self.damping_ratio, self.rayleigh_alpha, self.rayleigh_beta) {
            (Some(z), None, None) => {
                let z = positive("frequency_response.damping_ratio", z)?;
                if z >= 1.0 {
                    return Err(invalid(
                        "frequency_response.damping_ratio",
                        format!("must be below 1 (critical damping), got {z}"),
                    ));
                }
                Damping::Modal { ratio: z }
            }
            (None, None, None) => Damping::Modal { ratio: 0.01 },
            (None, a, b) => {
                let alpha = non_negative("frequency_response.rayleigh_alpha", a.unwrap_or(0.0))?;
                let beta = non_negative("frequency_response.rayleigh_beta", b.unwrap_or(0.0))?;
                if alpha == 0.0 && beta == 0.0 {
                    return Err(invalid(
                        "frequency_response.rayleigh_alpha",
                        "an undamped response is infinite at resonance: give a positive \
                         rayleigh_alpha or rayleigh_beta, or a damping_ratio",
                    ));
                }
                Damping::Rayleigh { alpha, beta }
            }
            (Some(_), _, _) => {
                return Err(invalid(
                    "frequency_response.damping_ratio",
                    "give damping_ratio or Rayleigh coefficients, not both",
                ))
            }
        };
        Ok(FrequencyResponseSettings {
            frequencies_hz: grid(from, to, points),
            damping,
            excitation: self
                .excitation
                .unwrap_or(crate::dynamics::frf::Excitation::HubTorque),
        })
    }
}
