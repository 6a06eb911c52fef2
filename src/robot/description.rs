//! The robot file schema (`robots/*.json`, and inline robots in plan requests), and its
//! validation into a [`Robot`]. Angles may be written in degrees, as datasheets give them,
//! or in radians, as ROS packages do (`min_rad`, …), so that a published number is copied
//! exactly; everything after validation is in radians.

use super::{Joint, JointKind, MAX_JOINTS, Robot, defaulted_warning, dynamics};
use crate::kinematics::{Chain, DhChain, DhLink, SerialChainBuilder};
use crate::validation::{Problems, ValidationError};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Longest link offset or length accepted (m); beyond it a description is surely wrong.
pub(super) const MAX_LINK_M: f64 = 100.0;
/// Fastest joint speed accepted (deg/s).
const MAX_SPEED_DEG_S: f64 = 36_000.0;
/// Largest acceleration (deg/s²) and jerk (deg/s³) accepted: the ranges of
/// [`dynamics`] in degrees.
const MAX_ACCELERATION_DEG_S2: f64 = dynamics::ACCELERATION.hi * 180.0 / std::f64::consts::PI;
const MAX_JERK_DEG_S3: f64 = dynamics::JERK.hi * 180.0 / std::f64::consts::PI;
/// Widest joint range accepted (deg): a hundred turns.
const MAX_ANGLE_DEG: f64 = 36_000.0;

/// A robot as written in a file: DH rows, joints with limits, home pose, sources.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[cfg_attr(feature = "server", derive(utoipa::ToSchema))]
pub struct RobotDescription {
    /// Identifier: lowercase letters, digits and `-`.
    pub id: String,
    /// Human-readable name.
    pub name: String,
    /// Which DH convention the rows follow; default `standard`.
    #[serde(default)]
    pub convention: DhConvention,
    /// One DH row per joint, base first.
    pub dh: Vec<DhRow>,
    /// A point fixed in the last frame that is the end effector (m), e.g. a flange
    /// offset that modified DH leaves out; default the last frame's origin.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub flange_m: Option<[f64; 3]>,
    /// One entry per joint, base first.
    pub joints: Vec<JointDescription>,
    /// Home pose (deg), inside the position limits and away from singularities.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub home_deg: Option<Vec<f64>>,
    /// Home pose (rad), instead of `home_deg`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub home_rad: Option<Vec<f64>>,
    /// Where each group of numbers comes from (datasheet, DH table, URDF).
    #[serde(default)]
    pub sources: BTreeMap<String, String>,
}

/// The DH convention of a description's rows.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[cfg_attr(feature = "server", derive(utoipa::ToSchema))]
pub enum DhConvention {
    /// Standard (distal, Spong): row i is `Rz(θ_i + offset) Tz(d) Tx(a) Rx(α)`.
    #[default]
    Standard,
    /// Modified (proximal, Craig): row i is `Rx(α_{i−1}) Tx(a_{i−1}) Rz(θ_i + offset) Tz(d_i)`,
    /// as Franka publishes the Panda's.
    Modified,
}

/// One DH row; `convention` (standard or modified) says the order of its factors.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[cfg_attr(feature = "server", derive(utoipa::ToSchema))]
pub struct DhRow {
    /// Offset along z (m).
    pub d: f64,
    /// Length along x (m).
    pub a: f64,
    /// Twist about x (deg).
    pub alpha_deg: f64,
    /// Added to the joint angle so that the manufacturer's zero is the robot's zero (deg).
    #[serde(default)]
    pub theta_offset_deg: f64,
}

/// One joint's name and limits as a datasheet gives them: each limit in degrees or in
/// radians, not both.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[cfg_attr(feature = "server", derive(utoipa::ToSchema))]
pub struct JointDescription {
    /// Manufacturer's joint name.
    pub name: String,
    /// Lower position limit (deg).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_deg: Option<f64>,
    /// Upper position limit (deg).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_deg: Option<f64>,
    /// Maximum speed (deg/s); absent when the manufacturer gives none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_speed_deg_s: Option<f64>,
    /// Lower position limit (rad), instead of `min_deg`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_rad: Option<f64>,
    /// Upper position limit (rad), instead of `max_deg`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_rad: Option<f64>,
    /// Maximum speed (rad/s), instead of `max_speed_deg_s`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_speed_rad_s: Option<f64>,
    /// Maximum acceleration (deg/s²); absent: the conservative default, with a warning.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_acceleration_deg_s2: Option<f64>,
    /// Maximum acceleration (rad/s²), instead of `max_acceleration_deg_s2`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_acceleration_rad_s2: Option<f64>,
    /// Maximum jerk (deg/s³); absent: the conservative default, with a warning.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_jerk_deg_s3: Option<f64>,
    /// Maximum jerk (rad/s³), instead of `max_jerk_deg_s3`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_jerk_rad_s3: Option<f64>,
}

/// One quantity a file may give in degrees or in radians: each unit's field and value.
struct DegOrRad<'a> {
    deg: (&'a str, Option<f64>),
    rad: (&'a str, Option<f64>),
}

impl DegOrRad<'_> {
    /// The field the file used, for pointers (the degree field when it used neither).
    fn field(&self) -> &str {
        if self.rad.1.is_some() {
            self.rad.0
        } else {
            self.deg.0
        }
    }
}

/// Reads one quantity given in degrees or in radians (exactly one of them) as radians,
/// within `±max_deg`; records the problem at the field that is wrong. `Some(None)` when
/// neither is given.
fn degrees_or_radians(
    p: &mut Problems,
    at: &dyn Fn(&str) -> String,
    q: &DegOrRad,
    max_deg: f64,
) -> Option<Option<f64>> {
    let ((deg_field, deg), (rad_field, rad)) = (q.deg, q.rad);
    match (deg, rad) {
        (Some(_), Some(_)) => {
            p.push(
                at(rad_field),
                format!("give {deg_field} or {rad_field}, not both"),
            );
            None
        }
        (Some(d), None) => p
            .number(&at(deg_field), d, -max_deg, max_deg)
            .map(|d| Some(d.to_radians())),
        (None, Some(r)) => {
            let max = max_deg.to_radians();
            p.number(&at(rad_field), r, -max, max).map(Some)
        }
        (None, None) => Some(None),
    }
}

/// A limit that must be positive when given, in degrees or radians: `Some(None)` when
/// neither is given (the default applies), `None` (recorded) when it is invalid.
fn positive_or_default(
    p: &mut Problems,
    at: &dyn Fn(&str) -> String,
    q: &DegOrRad,
    max_deg: f64,
) -> Option<Option<f64>> {
    match degrees_or_radians(p, at, q, max_deg)? {
        Some(v) if v <= 0.0 => {
            p.push(at(q.field()), "must be > 0");
            None
        }
        v => Some(v),
    }
}

impl RobotDescription {
    /// Checks every field and builds the robot; errors point into this description.
    pub fn validate(&self) -> Result<Robot, ValidationError> {
        let mut p = Problems::default();
        let id_ok = !self.id.is_empty()
            && self.id.len() <= 64
            && self
                .id
                .chars()
                .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '-');
        if !id_ok {
            p.push("/id", "must be 1 to 64 characters of a-z, 0-9 and '-'");
        }
        if self.name.trim().is_empty() || self.name.len() > 200 {
            p.push("/name", "must be 1 to 200 characters");
        }
        let n = self.joints.len();
        if n == 0 || n > MAX_JOINTS {
            p.push(
                "/joints",
                format!("must list 1 to {MAX_JOINTS} joints (got {n})"),
            );
        }
        if self.dh.len() != n {
            p.push(
                "/dh",
                format!("must have one row per joint ({n}), got {}", self.dh.len()),
            );
        }
        let mut rows = Vec::with_capacity(n);
        for (i, row) in self.dh.iter().enumerate() {
            let at = |f: &str| format!("/dh/{i}/{f}");
            let d = p.number(&at("d"), row.d, -MAX_LINK_M, MAX_LINK_M);
            let a = p.number(&at("a"), row.a, -MAX_LINK_M, MAX_LINK_M);
            let alpha = p.number(&at("alpha_deg"), row.alpha_deg, -360.0, 360.0);
            let off = p.number(&at("theta_offset_deg"), row.theta_offset_deg, -360.0, 360.0);
            if let (Some(d), Some(a), Some(alpha), Some(off)) = (d, a, alpha, off) {
                rows.push([d, a, alpha.to_radians(), off.to_radians()]);
            }
        }
        let flange = self
            .flange_m
            .and_then(|f| p.point("/flange_m", f, MAX_LINK_M))
            .map(Vector3::from);
        let mut defaulted = Vec::new();
        let joints = self.validate_joints(&mut p, &mut defaulted);
        let home = self.validate_home(&mut p, &joints);
        p.finish()?;
        Ok(Robot {
            id: self.id.clone(),
            name: self.name.clone(),
            warnings: defaulted_warning(&joints, &defaulted).into_iter().collect(),
            joints,
            chain: chain(self.convention, &rows, flange),
            home,
            sources: self.sources.clone(),
        })
    }

    /// The joints, each limit in radians; the names of joints that declare no
    /// acceleration or jerk limit (and take the defaults) go to `defaulted`.
    fn validate_joints<'a>(&'a self, p: &mut Problems, defaulted: &mut Vec<&'a str>) -> Vec<Joint> {
        let mut joints = Vec::with_capacity(self.joints.len());
        for (i, j) in self.joints.iter().enumerate() {
            let at = |f: &str| format!("/joints/{i}/{f}");
            if j.name.trim().is_empty() || j.name.len() > 64 {
                p.push(at("name"), "must be 1 to 64 characters");
            }
            if self.joints[..i].iter().any(|o| o.name == j.name) {
                p.push(at("name"), format!("duplicates joint name '{}'", j.name));
            }
            let min = DegOrRad {
                deg: ("min_deg", j.min_deg),
                rad: ("min_rad", j.min_rad),
            };
            let max = DegOrRad {
                deg: ("max_deg", j.max_deg),
                rad: ("max_rad", j.max_rad),
            };
            let max_speed = DegOrRad {
                deg: ("max_speed_deg_s", j.max_speed_deg_s),
                rad: ("max_speed_rad_s", j.max_speed_rad_s),
            };
            let max_acceleration = DegOrRad {
                deg: ("max_acceleration_deg_s2", j.max_acceleration_deg_s2),
                rad: ("max_acceleration_rad_s2", j.max_acceleration_rad_s2),
            };
            let max_jerk = DegOrRad {
                deg: ("max_jerk_deg_s3", j.max_jerk_deg_s3),
                rad: ("max_jerk_rad_s3", j.max_jerk_rad_s3),
            };
            let lo = degrees_or_radians(p, &at, &min, MAX_ANGLE_DEG);
            let hi = degrees_or_radians(p, &at, &max, MAX_ANGLE_DEG);
            let speed = degrees_or_radians(p, &at, &max_speed, MAX_SPEED_DEG_S);
            let acceleration =
                positive_or_default(p, &at, &max_acceleration, MAX_ACCELERATION_DEG_S2);
            let jerk = positive_or_default(p, &at, &max_jerk, MAX_JERK_DEG_S3);
            let (lo, hi) = match (lo, hi) {
                (Some(Some(lo)), Some(Some(hi))) => (lo, hi),
                (Some(None), _) | (_, Some(None)) => {
                    let missing = if lo == Some(None) { &min } else { &max };
                    p.push(
                        at(missing.deg.0),
                        format!("is required (or {})", missing.rad.0),
                    );
                    continue;
                }
                _ => continue,
            };
            if lo >= hi {
                p.push(at(max.field()), "must be greater than the lower limit");
            }
            let speed = match speed {
                Some(Some(s)) if s <= 0.0 => {
                    p.push(at(max_speed.field()), "must be > 0");
                    continue;
                }
                Some(s) => s,
                None => continue,
            };
            let (Some(acceleration), Some(jerk)) = (acceleration, jerk) else {
                continue;
            };
            if acceleration.is_none() || jerk.is_none() {
                defaulted.push(&j.name);
            }
            let (default_acceleration, default_jerk) = dynamics::defaults(JointKind::Revolute);
            joints.push(Joint {
                name: j.name.clone(),
                kind: JointKind::Revolute,
                min: lo,
                max: hi,
                max_speed: speed,
                max_acceleration: acceleration.unwrap_or(default_acceleration),
                max_jerk: jerk.unwrap_or(default_jerk),
            });
        }
        joints
    }

    fn validate_home(&self, p: &mut Problems, joints: &[Joint]) -> Vec<f64> {
        let n = self.joints.len();
        let (field, values, to_rad): (&str, &[f64], fn(f64) -> f64) =
            match (&self.home_deg, &self.home_rad) {
                (Some(_), Some(_)) => {
                    p.push("/home_rad", "give home_deg or home_rad, not both");
                    return Vec::new();
                }
                (Some(h), None) => ("home_deg", h, f64::to_radians),
                (None, Some(h)) => ("home_rad", h, |v| v),
                (None, None) => {
                    p.push("/home_deg", "is required (or home_rad)");
                    return Vec::new();
                }
            };
        if values.len() != n {
            p.push(
                format!("/{field}"),
                format!("must have one angle per joint ({n}), got {}", values.len()),
            );
        }
        let unit = if field == "home_deg" {
            1f64.to_degrees()
        } else {
            1.0
        };
        let mut home = Vec::with_capacity(n);
        for (i, &h) in values.iter().enumerate() {
            let at = format!("/{field}/{i}");
            let Some(h) = p.number(&at, h, -MAX_ANGLE_DEG, MAX_ANGLE_DEG).map(to_rad) else {
                continue;
            };
            // Limits are only comparable when every joint validated (else indices shift,
            // and the joint's own error is already recorded).
            if joints.len() == n
                && let Some(j) = joints.get(i)
                && (h < j.min || h > j.max)
            {
                p.push(
                    at,
                    format!(
                        "must lie within the joint limits [{}, {}]",
                        j.min * unit,
                        j.max * unit
                    ),
                );
            }
            home.push(h);
        }
        home
    }
}

/// The chain of validated DH rows `[d, a, α, θ_offset]` (m, rad). Standard rows without a
/// flange point keep the fast DH routine; the rest become a general serial chain.
fn chain(convention: DhConvention, rows: &[[f64; 4]], flange: Option<Vector3<f64>>) -> Chain {
    let rz = |angle: f64| UnitQuaternion::from_axis_angle(&Vector3::z_axis(), angle);
    let rx = |angle: f64| UnitQuaternion::from_axis_angle(&Vector3::x_axis(), angle);
    match (convention, flange) {
        (DhConvention::Standard, None) => Chain::Dh(DhChain::new(
            rows.iter()
                .map(|&[d, a, alpha, off]| DhLink::new(d, a, alpha, off))
                .collect(),
        )),
        (DhConvention::Standard, Some(flange)) => {
            let mut b = SerialChainBuilder::default();
            for &[d, a, alpha, off] in rows {
                b.fixed(Isometry3::from_parts(Translation3::identity(), rz(off)))
                    .joint(Vector3::z_axis(), JointKind::Revolute)
                    .fixed(
                        Isometry3::translation(0.0, 0.0, d)
                            * Isometry3::translation(a, 0.0, 0.0)
                            * Isometry3::from_parts(Translation3::identity(), rx(alpha)),
                    );
            }
            Chain::Serial(b.finish(flange))
        }
        (DhConvention::Modified, flange) => {
            let mut b = SerialChainBuilder::default();
            for &[d, a, alpha, off] in rows {
                b.fixed(
                    Isometry3::from_parts(Translation3::identity(), rx(alpha))
                        * Isometry3::translation(a, 0.0, 0.0)
                        * Isometry3::translation(0.0, 0.0, d)
                        * Isometry3::from_parts(Translation3::identity(), rz(off)),
                )
                .joint(Vector3::z_axis(), JointKind::Revolute);
            }
            Chain::Serial(b.finish(flange.unwrap_or_else(Vector3::zeros)))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn two_link() -> RobotDescription {
        serde_json::from_str(
            r#"{"id":"two","name":"Two","dh":[{"d":0,"a":1,"alpha_deg":0},{"d":0,"a":1,"alpha_deg":0}],
                "joints":[{"name":"j1","min_deg":-90,"max_deg":90},{"name":"j2","min_deg":-90,"max_deg":90,"max_speed_deg_s":30}],
                "home_deg":[10,20]}"#,
        )
        .expect("test description parses")
    }

    #[test]
    fn valid_description_converts_to_radians() {
        let r = two_link().validate().expect("valid");
        assert_eq!(r.dof(), 2);
        assert!((r.joints()[0].max - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
        assert_eq!(r.joints()[0].max_speed, None);
        assert!((r.joints()[1].max_speed.unwrap_or(0.0) - 30f64.to_radians()).abs() < 1e-15);
        assert!((r.home()[1] - 20f64.to_radians()).abs() < 1e-15);
    }

    #[test]
    fn every_bad_field_is_named() {
        let mut d = two_link();
        d.id = "Bad Id".into();
        d.joints[1].min_deg = Some(100.0);
        d.joints[0].max_speed_deg_s = Some(-1.0);
        d.home_deg = Some(vec![10.0, f64::NAN]);
        d.dh.pop();
        let e = d.validate().expect_err("invalid");
        let ptrs: Vec<_> = e.errors.iter().map(|e| e.pointer.as_str()).collect();
        for want in [
            "/id",
            "/dh",
            "/joints/1/max_deg",
            "/joints/0/max_speed_deg_s",
            "/home_deg/1",
        ] {
            assert!(ptrs.contains(&want), "{want} missing from {ptrs:?}");
        }
    }

    #[test]
    fn radians_and_degrees_are_exclusive_and_exact() {
        let mut d = two_link();
        d.joints[0].min_deg = None;
        d.joints[0].min_rad = Some(-1.2345);
        d.home_deg = None;
        d.home_rad = Some(vec![0.1, 0.2]);
        let r = d.validate().expect("valid");
        assert_eq!(r.joints()[0].min, -1.2345);
        assert_eq!(r.home(), [0.1, 0.2]);
        d.joints[1].max_rad = Some(1.0);
        d.home_deg = Some(vec![0.0, 0.0]);
        let e = d.validate().expect_err("both units");
        let ptrs: Vec<_> = e.errors.iter().map(|e| e.pointer.as_str()).collect();
        assert_eq!(ptrs, ["/joints/1/max_rad", "/home_rad"]);
    }

    #[test]
    fn a_flange_point_gives_the_same_positions_through_the_general_chain() {
        let rows = [
            [0.34, 0.0, -std::f64::consts::FRAC_PI_2, 0.0],
            [0.0, 0.2, std::f64::consts::FRAC_PI_2, 0.3],
            [0.4, 0.05, 0.7, -0.2],
        ];
        let fast = chain(DhConvention::Standard, &rows, None);
        let general = chain(DhConvention::Standard, &rows, Some(Vector3::zeros()));
        assert!(matches!(
            (&fast, &general),
            (Chain::Dh(_), Chain::Serial(_))
        ));
        for q in [[0.0, 0.0, 0.0], [0.4, -1.1, 2.0], [-2.5, 0.3, -0.9]] {
            let d = (fast.pose(&q).translation.vector - general.position(&q)).norm();
            assert!(d < 1e-14, "{q:?}: {d}");
            let r = fast.pose(&q).rotation.angle_to(&general.pose(&q).rotation);
            assert!(r < 1e-12, "{q:?}: orientation differs by {r} rad");
        }
    }
}
