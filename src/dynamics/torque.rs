//! Open-loop hub torques τ(t): the single-period sine of the thesis (eq. 3.37), and the
//! accelerate–decelerate profiles it is compared with (triangular, trapezoidal,
//! bang-bang), and a table read from CSV. Every profile is zero after its duration.
//!
//! The shaped profiles are antisymmetric about the half duration T/2 (a push, then an
//! equal pull), like the sine, so that a rest-to-rest move ends with the hub at rest in
//! the rigid-body sense. Their amplitude can be given directly or through the impulse of
//! the first half, ∫₀^{T/2} τ dt, so that they move the hub as far as the sine does
//! (a sine of amplitude A has the half impulse A T/π).

use crate::error::{Error, Result};

/// A hub torque history.
#[derive(Clone, Debug, PartialEq)]
pub enum TorqueInput {
    /// A sin(2πt/T) for 0 ≤ t ≤ T.
    Sine { amplitude_nm: f64, duration_s: f64 },
    /// A triangle of height A over [0, T/2], then its negative over [T/2, T].
    Triangular { amplitude_nm: f64, duration_s: f64 },
    /// A trapezoid over [0, T/2] rising and falling in `rise_fraction` of T/2 each, then
    /// its negative.
    Trapezoidal {
        amplitude_nm: f64,
        duration_s: f64,
        rise_fraction: f64,
    },
    /// +A over [0, T/2), −A over [T/2, T].
    BangBang { amplitude_nm: f64, duration_s: f64 },
    /// Linear interpolation between (time, torque) points, zero outside them.
    Table { points: Vec<(f64, f64)> },
}

impl TorqueInput {
    /// The torque at time t, N·m.
    pub fn value(&self, t: f64) -> f64 {
        let end = self.end_s();
        if t < 0.0 || t > end {
            return 0.0;
        }
        match self {
            TorqueInput::Sine {
                amplitude_nm,
                duration_s,
            } => amplitude_nm * (2.0 * std::f64::consts::PI * t / duration_s).sin(),
            TorqueInput::BangBang {
                amplitude_nm,
                duration_s,
            } => {
                if t < 0.5 * duration_s {
                    *amplitude_nm
                } else {
                    -amplitude_nm
                }
            }
            _ => interpolate(&self.breakpoints(), t),
        }
    }

    /// When the torque ends (it is zero afterwards), s.
    pub fn end_s(&self) -> f64 {
        match self {
            TorqueInput::Sine { duration_s, .. }
            | TorqueInput::Triangular { duration_s, .. }
            | TorqueInput::Trapezoidal { duration_s, .. }
            | TorqueInput::BangBang { duration_s, .. } => *duration_s,
            TorqueInput::Table { points } => points.last().map_or(0.0, |p| p.0),
        }
    }

    /// The torque as (time, value) corners of a piecewise-linear function, where it is one
    /// (everything but the sine). A jump appears as two corners at the same time.
    pub fn breakpoints(&self) -> Vec<(f64, f64)> {
        match self {
            TorqueInput::Sine { .. } => Vec::new(),
            TorqueInput::Triangular {
                amplitude_nm: a,
                duration_s: t,
            } => vec![
                (0.0, 0.0),
                (0.25 * t, *a),
                (0.5 * t, 0.0),
                (0.75 * t, -a),
                (*t, 0.0),
            ],
            TorqueInput::Trapezoidal {
                amplitude_nm: a,
                duration_s: t,
                rise_fraction: r,
            } => {
                let h = 0.5 * t;
                let rise = r * h;
                vec![
                    (0.0, 0.0),
                    (rise, *a),
                    (h - rise, *a),
                    (h, 0.0),
                    (h + rise, -a),
                    (t - rise, -a),
                    (*t, 0.0),
                ]
            }
            TorqueInput::BangBang {
                amplitude_nm: a,
                duration_s: t,
            } => vec![(0.0, *a), (0.5 * t, *a), (0.5 * t, -a), (*t, -a), (*t, 0.0)],
            TorqueInput::Table { points } => points.clone(),
        }
    }

    /// The amplitude whose first-half impulse ∫₀^{T/2} τ dt is `impulse_ns` for a profile
    /// of this kind and duration.
    pub fn amplitude_for_half_impulse(
        kind: &str,
        impulse_ns: f64,
        duration_s: f64,
        rise_fraction: f64,
    ) -> f64 {
        let h = 0.5 * duration_s;
        match kind {
            "sine" => impulse_ns * std::f64::consts::PI / duration_s,
            "triangular" => impulse_ns / (0.5 * h),
            "trapezoidal" => impulse_ns / (h * (1.0 - rise_fraction)),
            _ => impulse_ns / h,
        }
    }

    /// Read a table: a CSV file with a header and columns `time_s`, `torque_nm`, times
    /// increasing from 0.
    pub fn table_from_csv(path: &std::path::Path, field: &str) -> Result<TorqueInput> {
        let file = path.display().to_string();
        let bad = |reason: String| Error::invalid(field, format!("{file}: {reason}"));
        let bytes = crate::io::read_input_bytes(path).map_err(|e| match e {
            Error::Io { cause, .. } => bad(cause.to_string()),
            other => other,
        })?;
        let mut reader = csv::Reader::from_reader(bytes.as_slice());
        let headers = reader.headers().map_err(|e| bad(e.to_string()))?.clone();
        let col = |name: &str| {
            headers
                .iter()
                .position(|h| h.trim() == name)
                .ok_or_else(|| bad(format!("has no column `{name}`")))
        };
        let (ct, cv) = (col("time_s")?, col("torque_nm")?);
        let mut points: Vec<(f64, f64)> = Vec::new();
        for (i, record) in reader.records().enumerate() {
            let record = record.map_err(|e| bad(e.to_string()))?;
            let number = |c: usize, name: &str| -> Result<f64> {
                let text = record.get(c).unwrap_or("").trim();
                text.parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| {
                        bad(format!(
                            "row {}: {name} '{text}' is not a finite number",
                            i + 1
                        ))
                    })
            };
            let (t, v) = (number(ct, "time_s")?, number(cv, "torque_nm")?);
            if let Some(&(last, _)) = points.last() {
                if t < last {
                    return Err(bad(format!(
                        "row {}: time_s {t} is before the previous row's {last}",
                        i + 1
                    )));
                }
            } else if t < 0.0 {
                return Err(bad(format!("row 1: time_s {t} is negative")));
            }
            points.push((t, v));
        }
        if points.len() < 2 {
            return Err(bad("needs at least two rows".into()));
        }
        Ok(TorqueInput::Table { points })
    }
}

/// The piecewise-linear function through `points` at t (the later value at a jump).
fn interpolate(points: &[(f64, f64)], t: f64) -> f64 {
    let Some(first) = points.first() else {
        return 0.0;
    };
    if t < first.0 {
        return 0.0;
    }
    for w in points.windows(2).rev() {
        let ((t0, v0), (t1, v1)) = (w[0], w[1]);
        if t >= t0 && t <= t1 {
            if t1 == t0 {
                return v1;
            }
            return v0 + (v1 - v0) * (t - t0) / (t1 - t0);
        }
    }
    0.0
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ∫₀^{T/2} τ dt by the midpoint rule.
    fn half_impulse(t: &TorqueInput) -> f64 {
        let n = 200_000;
        let h = 0.5 * t.end_s() / n as f64;
        (0..n).map(|k| t.value((k as f64 + 0.5) * h) * h).sum()
    }

    #[test]
    fn equal_impulse_amplitudes_give_equal_impulses() {
        let d = 0.5;
        let target = 10.0 * d / std::f64::consts::PI;
        for kind in ["sine", "triangular", "trapezoidal", "bang-bang"] {
            let a = TorqueInput::amplitude_for_half_impulse(kind, target, d, 0.25);
            let t = match kind {
                "sine" => TorqueInput::Sine {
                    amplitude_nm: a,
                    duration_s: d,
                },
                "triangular" => TorqueInput::Triangular {
                    amplitude_nm: a,
                    duration_s: d,
                },
                "trapezoidal" => TorqueInput::Trapezoidal {
                    amplitude_nm: a,
                    duration_s: d,
                    rise_fraction: 0.25,
                },
                _ => TorqueInput::BangBang {
                    amplitude_nm: a,
                    duration_s: d,
                },
            };
            assert!((half_impulse(&t) - target).abs() < 1e-6 * target, "{kind}");
            assert_eq!(t.value(d + 1e-9), 0.0);
        }
        let sine = TorqueInput::Sine {
            amplitude_nm: 10.0,
            duration_s: d,
        };
        assert!(
            (TorqueInput::amplitude_for_half_impulse("sine", target, d, 0.0) - 10.0).abs() < 1e-12
        );
        assert!((sine.value(0.125) - 10.0).abs() < 1e-12);
    }
}
