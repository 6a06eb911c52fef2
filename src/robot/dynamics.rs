//! Acceleration and jerk limits: what the executable motion needs besides positions and
//! speeds. DH robot files give them per joint (`max_acceleration_deg_s2` or
//! `_rad_s2`, `max_jerk_deg_s3` or `_rad_s3`); a URDF has no place for them, so a URDF
//! robot takes the ros2_control / MoveIt `joint_limits.yaml` shape, inline as its
//! `joint_limits` member or as a `<name>.joint_limits.yaml` file beside it in a robots
//! folder. A joint without them gets the conservative defaults below, and the robot says
//! so in its warnings.

use super::Joint;
use crate::kinematics::JointKind;
use crate::validation::{Problems, Range};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Acceleration of a revolute joint that declares none (rad/s²): the lowest published
/// figure among the built-in robots (Universal Robots' 5 rad/s² for the UR5e in
/// `Universal_Robots_ROS2_Driver`'s `ur_moveit_config/config/joint_limits.yaml`).
pub const DEFAULT_ACCELERATION_RAD_S2: f64 = 5.0;
/// Jerk of a revolute joint that declares none (rad/s³): 500 s⁻¹ times the default
/// acceleration, the ratio of Franka's published jerk and acceleration limits.
pub const DEFAULT_JERK_RAD_S3: f64 = 2_500.0;
/// Acceleration of a prismatic joint that declares none (m/s²).
pub const DEFAULT_ACCELERATION_M_S2: f64 = 1.0;
/// Jerk of a prismatic joint that declares none (m/s³).
pub const DEFAULT_JERK_M_S3: f64 = 500.0;

/// Range of an acceleration limit (rad/s² or m/s²).
pub(crate) const ACCELERATION: Range = Range::positive(1e4);
/// Range of a jerk limit (rad/s³ or m/s³).
pub(crate) const JERK: Range = Range::positive(1e7);

/// The defaults of a joint of `kind`: (acceleration, jerk).
pub(crate) fn defaults(kind: JointKind) -> (f64, f64) {
    match kind {
        JointKind::Revolute => (DEFAULT_ACCELERATION_RAD_S2, DEFAULT_JERK_RAD_S3),
        JointKind::Prismatic => (DEFAULT_ACCELERATION_M_S2, DEFAULT_JERK_M_S3),
    }
}

/// One joint's entry of a `joint_limits.yaml` (ros2_control's `JointLimits`), in SI
/// units: rad or m, per second. Every key of that shape is accepted; basplan uses the
/// position, velocity, acceleration (and deceleration) and jerk limits, each only when
/// its `has_…` flag is true, and never to widen what the URDF allows.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[cfg_attr(feature = "server", derive(utoipa::ToSchema))]
pub struct JointLimitEntry {
    /// Whether `min_position` and `max_position` apply.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub has_position_limits: Option<bool>,
    /// Lower position limit (rad or m); narrows the URDF's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_position: Option<f64>,
    /// Upper position limit (rad or m); narrows the URDF's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_position: Option<f64>,
    /// Whether `max_velocity` applies.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub has_velocity_limits: Option<bool>,
    /// Speed limit (rad/s or m/s); the lower of it and the URDF's applies.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_velocity: Option<f64>,
    /// Whether `max_acceleration` applies.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub has_acceleration_limits: Option<bool>,
    /// Acceleration limit (rad/s² or m/s²).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_acceleration: Option<f64>,
    /// Whether `max_deceleration` applies.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub has_deceleration_limits: Option<bool>,
    /// Deceleration limit (rad/s² or m/s²); the lower of it and the acceleration applies
    /// both ways.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_deceleration: Option<f64>,
    /// Whether `max_jerk` applies.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub has_jerk_limits: Option<bool>,
    /// Jerk limit (rad/s³ or m/s³).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_jerk: Option<f64>,
    /// Whether `max_effort` applies (not used by the planner).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub has_effort_limits: Option<bool>,
    /// Effort limit (not used by the planner).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_effort: Option<f64>,
    /// Whether the joint wraps around (not used by the planner).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub angle_wraparound: Option<bool>,
}

/// A whole `joint_limits.yaml` as ros2_control and MoveIt write it.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointLimitsFile {
    /// The entries, by joint name.
    #[serde(default)]
    pub joint_limits: BTreeMap<String, JointLimitEntry>,
    /// MoveIt's velocity scaling default (not used: a request scales its own limits).
    #[serde(default)]
    pub default_velocity_scaling_factor: Option<f64>,
    /// MoveIt's acceleration scaling default (not used: a request scales its own
    /// limits).
    #[serde(default)]
    pub default_acceleration_scaling_factor: Option<f64>,
}

impl JointLimitsFile {
    /// Parses the YAML text of a `joint_limits.yaml`.
    pub fn from_yaml(text: &str) -> Result<Self, serde_yaml_ng::Error> {
        serde_yaml_ng::from_str(text)
    }
}

/// What a joint's entry changes, checked: each limit a finite positive number where its
/// flag is set.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct Overrides {
    pub position: Option<(f64, f64)>,
    pub velocity: Option<f64>,
    pub acceleration: Option<f64>,
    pub jerk: Option<f64>,
}

impl JointLimitEntry {
    /// The limits this entry sets; problems recorded at `at(field)`.
    pub(crate) fn overrides(&self, p: &mut Problems, at: &dyn Fn(&str) -> String) -> Overrides {
        let flagged =
            |flag: Option<bool>, v: Option<f64>, field: &str, range, p: &mut Problems| match (
                flag, v,
            ) {
                (Some(true), Some(v)) => p.within(&at(field), v, range),
                (Some(true), None) => {
                    p.push(
                        at(field),
                        format!("is required when has_{} is true", flag_of(field)),
                    );
                    None
                }
                _ => None,
            };
        let acceleration = flagged(
            self.has_acceleration_limits,
            self.max_acceleration,
            "max_acceleration",
            ACCELERATION,
            p,
        );
        let deceleration = flagged(
            self.has_deceleration_limits,
            self.max_deceleration,
            "max_deceleration",
            ACCELERATION,
            p,
        );
        let position = match (
            self.has_position_limits,
            self.min_position,
            self.max_position,
        ) {
            (Some(true), Some(lo), Some(hi)) if lo.is_finite() && hi.is_finite() && lo < hi => {
                Some((lo, hi))
            }
            (Some(true), ..) => {
                p.push(
                    at("min_position"),
                    "min_position and max_position must be finite with min < max when has_position_limits is true",
                );
                None
            }
            _ => None,
        };
        Overrides {
            position,
            velocity: flagged(
                self.has_velocity_limits,
                self.max_velocity,
                "max_velocity",
                SPEED,
                p,
            ),
            acceleration: match (acceleration, deceleration) {
                (Some(a), Some(d)) => Some(a.min(d)),
                (a, d) => a.or(d),
            },
            jerk: flagged(self.has_jerk_limits, self.max_jerk, "max_jerk", JERK, p),
        }
    }
}

/// Range of an entry's speed limit (rad/s or m/s).
const SPEED: Range = Range::positive(1e3);

/// `max_acceleration` → `acceleration_limits`, the flag that goes with a field.
fn flag_of(field: &str) -> String {
    let quantity = field.trim_start_matches("max_");
    format!("{quantity}_limits")
}

/// Records a problem for each `joint_limits` entry that names no joint of the URDF
/// (`in_urdf`): a typo would otherwise leave its joint on the defaults without a word.
/// Entries for joints off the chain (`chain`) are fine: a description's file names them.
fn refuse_unknown(
    p: &mut Problems,
    entries: Option<&BTreeMap<String, JointLimitEntry>>,
    in_urdf: &[urdf_rs::Joint],
    chain: &[Joint],
) {
    for name in entries.into_iter().flat_map(BTreeMap::keys) {
        if !in_urdf.iter().any(|j| &j.name == name) {
            let names: Vec<&str> = chain.iter().map(|j| j.name.as_str()).collect();
            p.push(
                format!(
                    "/joint_limits/{}",
                    name.replace('~', "~0").replace('/', "~1")
                ),
                format!(
                    "names no joint of the URDF; the chain's joints are {}",
                    names.join(", ")
                ),
            );
        }
    }
}

/// Applies the `joint_limits` entries (by joint name) to `joints`: acceleration and
/// jerk, and position and speed only where narrower; problems recorded under
/// `/joint_limits/<name>/`, and an entry that names none of the URDF's joints
/// (`in_urdf`) refused. Returns the joints that declare no acceleration or jerk and keep
/// the defaults.
pub(crate) fn apply(
    p: &mut Problems,
    entries: Option<&BTreeMap<String, JointLimitEntry>>,
    joints: &mut [Joint],
    in_urdf: &[urdf_rs::Joint],
) -> Vec<String> {
    refuse_unknown(p, entries, in_urdf, joints);
    let mut defaulted = Vec::new();
    for joint in joints.iter_mut() {
        let Some(entry) = entries.and_then(|e| e.get(&joint.name)) else {
            defaulted.push(joint.name.clone());
            continue;
        };
        let name = joint.name.clone();
        let at = move |field: &str| format!("/joint_limits/{name}/{field}");
        let o = entry.overrides(p, &at);
        if let Some((lo, hi)) = o.position {
            let (lo, hi) = (lo.max(joint.min), hi.min(joint.max));
            if lo < hi {
                (joint.min, joint.max) = (lo, hi);
            } else {
                p.push(
                    at("min_position"),
                    format!(
                        "leaves no range inside the URDF's [{}, {}]",
                        joint.min, joint.max
                    ),
                );
            }
        }
        if let Some(v) = o.velocity {
            joint.max_speed = Some(joint.max_speed.map_or(v, |u| u.min(v)));
        }
        joint.max_acceleration = o.acceleration.unwrap_or(joint.max_acceleration);
        joint.max_jerk = o.jerk.unwrap_or(joint.max_jerk);
        if o.acceleration.is_none() || o.jerk.is_none() {
            defaulted.push(joint.name.clone());
        }
    }
    defaulted
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_ros2_control_joint_limits_yaml_reads_as_entries() {
        let text = "
default_velocity_scaling_factor: 0.1
joint_limits:
  lift:
    has_velocity_limits: true
    max_velocity: 0.2
    has_acceleration_limits: true
    max_acceleration: 2.0
    has_deceleration_limits: true
    max_deceleration: 1.5
    has_jerk_limits: true
    max_jerk: 100.0
  wrist:
    has_acceleration_limits: false
    max_acceleration: 0
";
        let file = JointLimitsFile::from_yaml(text).expect("yaml");
        let mut p = Problems::default();
        let at = |f: &str| format!("/lift/{f}");
        let o = file.joint_limits["lift"].overrides(&mut p, &at);
        assert_eq!(o.velocity, Some(0.2));
        assert_eq!(o.acceleration, Some(1.5));
        assert_eq!(o.jerk, Some(100.0));
        let o = file.joint_limits["wrist"].overrides(&mut p, &at);
        assert_eq!(o, Overrides::default());
        assert!(p.finish().is_ok());
        let bad = JointLimitEntry {
            has_jerk_limits: Some(true),
            ..JointLimitEntry::default()
        };
        let mut p = Problems::default();
        bad.overrides(&mut p, &at);
        let e = p.finish().expect_err("missing jerk");
        assert_eq!(e.errors[0].pointer, "/lift/max_jerk");
        assert!(e.errors[0].message.contains("has_jerk_limits"), "{e}");
        assert!(JointLimitsFile::from_yaml("joint_limits: {j: {max_jerks: 1}}").is_err());
    }
}
