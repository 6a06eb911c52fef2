//! What a robot is: named revolute and prismatic joints with position and speed limits,
//! a kinematic chain, a home pose, and the sources of every number; plus the built-in
//! library. Robots come from DH files (`robots/*.json`, inline descriptions) or URDF.
//!
//! A [`Robot`] only exists validated: limits ordered (infinite only for a continuous
//! joint), the home pose inside them, one chain joint per joint. Planning code relies on
//! that and never re-checks.

mod description;
mod library;
mod urdf;

pub use description::{DhConvention, DhRow, JointDescription, RobotDescription};
pub use library::RobotLibrary;
pub use urdf::UrdfRobot;

use crate::kinematics::Chain;
use serde::{Deserialize, Serialize, Serializer};
use std::collections::BTreeMap;

/// Most joints a robot may have; bounds per-sample scratch space and request size.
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
    /// Unit of the joint's positions (`rad` or `m`); its speeds are that per second.
    pub fn unit(self) -> &'static str {
        match self {
            JointKind::Revolute => "rad",
            JointKind::Prismatic => "m",
        }
    }
}

/// One joint, in radians (revolute) or metres (prismatic).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[cfg_attr(feature = "server", derive(utoipa::ToSchema))]
pub struct Joint {
    /// Manufacturer's joint name (e.g. `A1`).
    pub name: String,
    /// `revolute` or `prismatic`.
    #[serde(rename = "type")]
    pub kind: JointKind,
    /// Lower position limit (rad or m); `null` when unbounded (a URDF continuous joint).
    #[serde(serialize_with = "finite_or_null")]
    #[cfg_attr(feature = "server", schema(value_type = Option<f64>, required = true))]
    pub min: f64,
    /// Upper position limit (rad or m); `null` when unbounded.
    #[serde(serialize_with = "finite_or_null")]
    #[cfg_attr(feature = "server", schema(value_type = Option<f64>, required = true))]
    pub max: f64,
    /// Manufacturer's maximum speed (rad/s or m/s); `null` when only the request's
    /// profile applies.
    pub max_speed: Option<f64>,
}

/// Writes an unbounded limit (±∞) as `null`, which JSON can carry and clients can test.
fn finite_or_null<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
    if v.is_finite() {
        s.serialize_f64(*v)
    } else {
        s.serialize_none()
    }
}

/// A validated robot.
#[derive(Debug, Clone, PartialEq)]
pub struct Robot {
    id: String,
    name: String,
    joints: Vec<Joint>,
    chain: Chain,
    home: Vec<f64>,
    sources: BTreeMap<String, String>,
}

impl Robot {
    /// Stable identifier (e.g. `kuka-iiwa7-r800`).
    pub fn id(&self) -> &str {
        &self.id
    }
    /// Human-readable name.
    pub fn name(&self) -> &str {
        &self.name
    }
    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.joints.len()
    }
    /// The joints, base first.
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }
    /// The kinematic chain.
    pub fn chain(&self) -> &Chain {
        &self.chain
    }
    /// The default start configuration (rad), inside the position limits.
    pub fn home(&self) -> &[f64] {
        &self.home
    }
    /// Where the numbers come from, by topic.
    pub fn sources(&self) -> &BTreeMap<String, String> {
        &self.sources
    }
    /// The joint names, base first.
    pub fn joint_names(&self) -> Vec<String> {
        self.joints.iter().map(|j| j.name.clone()).collect()
    }
    /// Unit of each joint's positions, base first (`rad` or `m`).
    pub fn joint_units(&self) -> Vec<&'static str> {
        self.joints.iter().map(|j| j.kind.unit()).collect()
    }
    /// Position limits `[min, max]` per joint (rad or m; ±∞ when unbounded).
    pub fn joint_limits(&self) -> Vec<[f64; 2]> {
        self.joints.iter().map(|j| [j.min, j.max]).collect()
    }

    /// The description served to clients: id, name, dof, joints with limits, home, sources.
    pub fn info(&self) -> RobotInfo<'_> {
        RobotInfo {
            id: &self.id,
            name: &self.name,
            dof: self.dof(),
            joints: &self.joints,
            home: &self.home,
            sources: &self.sources,
        }
    }
}

/// A robot as data, for listings (`basplan robots`, `GET /v1/robots`). Angles in rad.
#[derive(Debug, Serialize)]
#[cfg_attr(feature = "server", derive(utoipa::ToSchema))]
pub struct RobotInfo<'a> {
    /// Identifier to use in a plan request.
    pub id: &'a str,
    /// Human-readable name.
    pub name: &'a str,
    /// Number of joints.
    pub dof: usize,
    /// Joints with limits (rad, rad/s; m, m/s for prismatic joints).
    pub joints: &'a [Joint],
    /// Home pose (rad).
    pub home: &'a [f64],
    /// Sources of the numbers.
    pub sources: &'a BTreeMap<String, String>,
}
