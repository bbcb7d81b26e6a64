//! `[supports]`: how the ends of the link are held in its beam configuration.
//!
//! ```toml
//! [supports]
//! root = "pinned"                 # "clamped" (default) or "pinned"
//! root_spring_nm_per_rad = 500.0  # a torsional spring at a pinned root (optional)
//! tip = "spring"                  # "free" (default), "pinned", "clamped" or "spring"
//! tip_spring_n_per_m = 2.0e4      # with tip = "spring": on the tip's deflection
//! tip_rotational_spring_nm_per_rad = 0.0  # and on its rotation (either may be 0)
//! ```
//!
//! The hub configuration (`[hub]`) keeps its free tip: a hub turns the link, a support
//! at the tip would hold it.

use super::{invalid, non_negative};
use crate::error::Result;
use crate::fem::{EndSupports, Support, Tip};
use serde::Deserialize;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SupportsSpec {
    pub root: Option<RootKind>,
    pub root_spring_nm_per_rad: Option<f64>,
    pub tip: Option<TipKind>,
    pub tip_spring_n_per_m: Option<f64>,
    pub tip_rotational_spring_nm_per_rad: Option<f64>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RootKind {
    Clamped,
    Pinned,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TipKind {
    Free,
    Pinned,
    Clamped,
    Spring,
}

impl SupportsSpec {
    pub fn validate(&self) -> Result<EndSupports> {
        let root = match (
            self.root.unwrap_or(RootKind::Clamped),
            self.root_spring_nm_per_rad,
        ) {
            (RootKind::Clamped, None) => Support::Clamped,
            (RootKind::Clamped, Some(_)) => {
                return Err(invalid(
                    "supports.root_spring_nm_per_rad",
                    "a clamped root has no spring: set root = \"pinned\" for a sprung pin",
                ))
            }
            (RootKind::Pinned, None) => Support::pinned(None),
            (RootKind::Pinned, Some(k)) => {
                if non_negative("supports.root_spring_nm_per_rad", k)? == 0.0 {
                    Support::pinned(None)
                } else {
                    Support::pinned(Some(k))
                }
            }
        };
        let springs = (
            self.tip_spring_n_per_m,
            self.tip_rotational_spring_nm_per_rad,
        );
        let tip = match self.tip.unwrap_or(TipKind::Free) {
            TipKind::Spring => {
                let kt = non_negative("supports.tip_spring_n_per_m", springs.0.unwrap_or(0.0))?;
                let kr = non_negative(
                    "supports.tip_rotational_spring_nm_per_rad",
                    springs.1.unwrap_or(0.0),
                )?;
                if kt == 0.0 && kr == 0.0 {
                    return Err(invalid(
                        "supports.tip_spring_n_per_m",
                        "tip = \"spring\" needs a positive tip_spring_n_per_m or \
                         tip_rotational_spring_nm_per_rad",
                    ));
                }
                Tip::Springs {
                    translational_n_per_m: kt,
                    rotational_nm_per_rad: kr,
                }
            }
            other => {
                if springs.0.is_some() || springs.1.is_some() {
                    return Err(invalid(
                        "supports.tip_spring_n_per_m",
                        format!(
                            "tip springs belong to tip = \"spring\", not tip = \"{}\"",
                            match other {
                                TipKind::Free => "free",
                                TipKind::Pinned => "pinned",
                                TipKind::Clamped => "clamped",
                                TipKind::Spring => unreachable!(),
                            }
                        ),
                    ));
                }
                match other {
                    TipKind::Pinned => Tip::Pinned,
                    TipKind::Clamped => Tip::Clamped,
                    _ => Tip::Free,
                }
            }
        };
        Ok(EndSupports { root, tip })
    }
}
