//! The robot file schema (`robots/*.json`, and inline robots in plan requests), and its
//! validation into a [`Robot`]. Files use degrees because datasheets do; everything
//! after validation is in radians.

use super::{Joint, MAX_JOINTS, Robot};
use crate::kinematics::{DhChain, DhLink};
use crate::validation::{Problems, ValidationError};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Longest link offset or length accepted (m); beyond it a description is surely wrong.
const MAX_LINK_M: f64 = 100.0;
/// Fastest joint speed accepted (deg/s).
const MAX_SPEED_DEG_S: f64 = 36_000.0;

/// A robot as written in a file: standard DH rows, joints with limits, home pose, sources.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[cfg_attr(feature = "server", derive(utoipa::ToSchema))]
pub struct RobotDescription {
    /// Identifier: lowercase letters, digits and `-`.
    pub id: String,
    /// Human-readable name.
    pub name: String,
    /// One standard-DH row per joint, base first.
    pub dh: Vec<DhRow>,
    /// One entry per joint, base first.
    pub joints: Vec<JointDescription>,
    /// Home pose (deg), inside the position limits and away from singularities.
    pub home_deg: Vec<f64>,
    /// Where each group of numbers comes from (datasheet, DH table, URDF).
    #[serde(default)]
    pub sources: BTreeMap<String, String>,
}

/// One standard-DH row: `Rz(θ + theta_offset) Tz(d) Tx(a) Rx(alpha)`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[cfg_attr(feature = "server", derive(utoipa::ToSchema))]
pub struct DhRow {
    /// Offset along the previous z (m).
    pub d: f64,
    /// Length along the new x (m).
    pub a: f64,
    /// Twist about the new x (deg).
    pub alpha_deg: f64,
    /// Added to the joint angle so that the manufacturer's zero is the robot's zero (deg).
    #[serde(default)]
    pub theta_offset_deg: f64,
}

/// One joint's name and limits as a datasheet gives them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[cfg_attr(feature = "server", derive(utoipa::ToSchema))]
pub struct JointDescription {
    /// Manufacturer's joint name.
    pub name: String,
    /// Lower position limit (deg).
    pub min_deg: f64,
    /// Upper position limit (deg).
    pub max_deg: f64,
    /// Maximum speed (deg/s); absent when the manufacturer gives none.
    #[serde(default)]
    pub max_speed_deg_s: Option<f64>,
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
        if self.home_deg.len() != n {
            p.push(
                "/home_deg",
                format!(
                    "must have one angle per joint ({n}), got {}",
                    self.home_deg.len()
                ),
            );
        }
        let mut links = Vec::with_capacity(n);
        for (i, row) in self.dh.iter().enumerate() {
            let at = |f: &str| format!("/dh/{i}/{f}");
            let d = p.number(&at("d"), row.d, -MAX_LINK_M, MAX_LINK_M);
            let a = p.number(&at("a"), row.a, -MAX_LINK_M, MAX_LINK_M);
            let alpha = p.number(&at("alpha_deg"), row.alpha_deg, -360.0, 360.0);
            let off = p.number(&at("theta_offset_deg"), row.theta_offset_deg, -360.0, 360.0);
            if let (Some(d), Some(a), Some(alpha), Some(off)) = (d, a, alpha, off) {
                links.push(DhLink::new(d, a, alpha.to_radians(), off.to_radians()));
            }
        }
        let mut joints = Vec::with_capacity(n);
        for (i, j) in self.joints.iter().enumerate() {
            let at = |f: &str| format!("/joints/{i}/{f}");
            if j.name.trim().is_empty() || j.name.len() > 64 {
                p.push(at("name"), "must be 1 to 64 characters");
            }
            if self.joints[..i].iter().any(|o| o.name == j.name) {
                p.push(at("name"), format!("duplicates joint name '{}'", j.name));
            }
            let lo = p.number(&at("min_deg"), j.min_deg, -36_000.0, 36_000.0);
            let hi = p.number(&at("max_deg"), j.max_deg, -36_000.0, 36_000.0);
            let speed = match j.max_speed_deg_s {
                Some(s) => p
                    .positive(&at("max_speed_deg_s"), s, MAX_SPEED_DEG_S)
                    .map(Some),
                None => Some(None),
            };
            if let (Some(lo), Some(hi)) = (lo, hi) {
                if lo >= hi {
                    p.push(
                        at("max_deg"),
                        format!("must be greater than min_deg ({lo})"),
                    );
                }
                if let Some(speed) = speed {
                    joints.push(Joint {
                        name: j.name.clone(),
                        min: lo.to_radians(),
                        max: hi.to_radians(),
                        max_speed: speed.map(f64::to_radians),
                    });
                }
            }
        }
        let mut home = Vec::with_capacity(n);
        for (i, &h) in self.home_deg.iter().enumerate() {
            let at = format!("/home_deg/{i}");
            if let (Some(h), Some(j)) = (p.number(&at, h, -36_000.0, 36_000.0), self.joints.get(i))
            {
                if h < j.min_deg || h > j.max_deg {
                    p.push(
                        at,
                        format!(
                            "must lie within the joint limits [{}, {}]",
                            j.min_deg, j.max_deg
                        ),
                    );
                }
                home.push(h.to_radians());
            }
        }
        p.finish()?;
        Ok(Robot {
            id: self.id.clone(),
            name: self.name.clone(),
            joints,
            chain: DhChain::new(links),
            home,
            sources: self.sources.clone(),
        })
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
        d.joints[1].min_deg = 100.0;
        d.joints[0].max_speed_deg_s = Some(-1.0);
        d.home_deg = vec![10.0, f64::NAN];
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
}
