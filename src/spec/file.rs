//! Which kind of problem a file holds: a link (`[link]`), a planar arm (`[arm]`) or a
//! spatial arm (`[spatial_arm]`), told apart by the file's top-level table.

use super::{ArmProblem, Problem, SpatialArmProblem};
use crate::error::Result;
use std::path::Path;

/// A problem file of any kind, read and checked.
#[derive(Clone, Debug)]
pub enum AnyProblem {
    Link(Box<Problem>),
    Arm(Box<ArmProblem>),
    SpatialArm(Box<SpatialArmProblem>),
}

impl AnyProblem {
    /// Read the file at `path` (a regular file of bounded size, see [`crate::io::read_input`])
    /// as the kind of problem it holds.
    pub fn from_path(path: &Path) -> Result<AnyProblem> {
        let text = crate::io::read_input(path)?;
        Self::from_toml(&text, &path.display().to_string())
    }

    /// Read `text` (named `file` in errors) as the kind of problem it holds.
    pub fn from_toml(text: &str, file: &str) -> Result<AnyProblem> {
        Ok(if super::is_spatial_arm_file(text) {
            AnyProblem::SpatialArm(Box::new(SpatialArmProblem::from_toml(text, file)?))
        } else if super::is_arm_file(text) {
            AnyProblem::Arm(Box::new(ArmProblem::from_toml(text, file)?))
        } else {
            AnyProblem::Link(Box::new(Problem::from_toml(text, file)?))
        })
    }

    /// The title for tables and plots: the file's `title`, or its name.
    pub fn display_title(&self) -> String {
        match self {
            AnyProblem::Link(p) => p.display_title(),
            AnyProblem::Arm(p) => super::title_or_name(&p.title, &p.file),
            AnyProblem::SpatialArm(p) => super::title_or_name(&p.title, &p.file),
        }
    }

    /// Whether the file is an arm (planar or spatial).
    pub fn is_arm(&self) -> bool {
        !matches!(self, AnyProblem::Link(_))
    }
}
