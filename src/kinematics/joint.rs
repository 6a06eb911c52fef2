//! What a joint is to the kinematics, and the units that follow from it: a revolute joint
//! turns about its axis (radians), a prismatic one slides along it (metres). The robot
//! descriptions, the chains, the trajectories and the streams all use these types.

use crate::names::variant_name;
use serde::{Deserialize, Serialize};

/// Most joints a chain may have; bounds per-sample scratch space and request size.
pub const MAX_JOINTS: usize = 32;

/// How a joint moves, which sets its unit: radians for revolute, metres for prismatic.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[cfg_attr(feature = "server", derive(utoipa::ToSchema))]
pub enum JointKind {
    /// Turns about its axis; positions in rad, speeds in rad/s.
    #[default]
    Revolute,
    /// Slides along its axis; positions in m, speeds in m/s.
    Prismatic,
}

impl JointKind {
    /// Unit of the joint's positions; its speeds are that unit per second.
    pub fn unit(self) -> Unit {
        match self {
            JointKind::Revolute => Unit::Rad,
            JointKind::Prismatic => Unit::M,
        }
    }
}

/// Unit of a joint position.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "server", derive(utoipa::ToSchema))]
pub enum Unit {
    /// Radians (revolute joints).
    #[serde(rename = "rad")]
    Rad,
    /// Metres (prismatic joints).
    #[serde(rename = "m")]
    M,
}

impl Unit {
    /// The unit's symbol (`rad`, `m`).
    pub fn symbol(self) -> &'static str {
        variant_name(&self)
    }
}

impl std::fmt::Display for Unit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.symbol())
    }
}
