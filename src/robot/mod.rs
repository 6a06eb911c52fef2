//! What a robot is: named revolute and prismatic joints with position and speed limits,
//! a kinematic chain, a home pose, and the sources of every number; plus the built-in
//! library. Robots come from DH files (`robots/*.json`, inline descriptions) or URDF.
//!
//! A [`Robot`] only exists validated: limits ordered (infinite only for a continuous
//! joint), the home pose inside them, one chain joint per joint. Planning code relies on
//! that and never re-checks.

mod description;
mod dynamics;
mod library;
mod urdf;

pub use crate::kinematics::{JointKind, MAX_JOINTS, Unit};
pub use description::{DhConvention, DhRow, JointDescription, RobotDescription};
pub use dynamics::{
    DEFAULT_ACCELERATION_M_S2, DEFAULT_ACCELERATION_RAD_S2, DEFAULT_JERK_M_S3, DEFAULT_JERK_RAD_S3,
    JointLimitEntry, JointLimitsFile,
};
pub use library::{LibraryError, RobotLibrary};
pub use urdf::UrdfRobot;

use crate::kinematics::Chain;
use crate::validation::Documented;
use serde::{Serialize, Serializer};
use std::collections::BTreeMap;

/// The documented bounds of the robot objects a request may carry inline: their points
/// hold three coordinates.
pub(crate) fn documented() -> [Documented; 2] {
    [
        Documented::length("RobotDescription", "flange_m", 3),
        Documented::length("UrdfRobot", "tip_offset", 3),
    ]
}

/// A joint's position range `[min, max]` (rad or m); ±∞ when unbounded.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct JointRange {
    /// Lower limit.
    pub min: f64,
    /// Upper limit.
    pub max: f64,
}

impl JointRange {
    /// Whether `q` lies inside the range, ends included (NaN never does).
    pub fn contains(&self, q: f64) -> bool {
        q >= self.min && q <= self.max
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
    /// Maximum acceleration (rad/s² or m/s²): the robot file's, or the default when it
    /// gives none (see the robot's `warnings`).
    pub max_acceleration: f64,
    /// Maximum jerk (rad/s³ or m/s³): the robot file's, or the default.
    pub max_jerk: f64,
}

impl Joint {
    /// The position range.
    pub fn range(&self) -> JointRange {
        JointRange {
            min: self.min,
            max: self.max,
        }
    }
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
    warnings: Vec<String>,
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
    /// What the user should know of this robot's description (e.g. default limits).
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }
    /// The joint names, base first.
    pub fn joint_names(&self) -> Vec<String> {
        self.joints.iter().map(|j| j.name.clone()).collect()
    }
    /// Unit of each joint's positions, base first.
    pub fn joint_units(&self) -> Vec<Unit> {
        self.joints.iter().map(|j| j.kind.unit()).collect()
    }
    /// Position limits per joint (rad or m; ±∞ when unbounded).
    pub fn joint_limits(&self) -> Vec<JointRange> {
        self.joints.iter().map(Joint::range).collect()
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
            warnings: &self.warnings,
        }
    }
}

/// The warning of joints that declare no acceleration or jerk limit and take the
/// defaults; `None` when every joint declares both.
fn defaulted_warning(joints: &[Joint], defaulted: &[&str]) -> Option<String> {
    if defaulted.is_empty() {
        return None;
    }
    let kinds: Vec<String> = joints
        .iter()
        .filter(|j| defaulted.contains(&j.name.as_str()))
        .map(|j| {
            let (a, jerk) = dynamics::defaults(j.kind);
            let u = j.kind.unit();
            format!("{} ({a} {u}/s², {jerk} {u}/s³)", j.name)
        })
        .collect();
    Some(format!(
        "no acceleration or jerk limit given for joints {}: the conservative defaults apply; \
         give the manufacturer's (max_acceleration_*/max_jerk_* in a robot file, or a joint_limits.yaml for a URDF)",
        kinds.join(", ")
    ))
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
    /// What the user should know (e.g. limits that took a default).
    pub warnings: &'a [String],
}
