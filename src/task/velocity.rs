//! The time-varying joint velocity limit of eq. 7, `φ(t) = H + W·sin(ωt)`, scaled per joint
//! and capped by the robot's own maximum speeds: the limit in force for joint `i` at time
//! `t` is `min(φ(t)·scale_i, max_speed_i)`. Validation guarantees it is positive at all t.

use super::request::VelocityLimitRequest;
use crate::robot::Robot;
use crate::validation::{Documented, Problems, Range};

/// Largest velocity-limit parameter accepted (rad/s, or rad/s for ω).
const MAX_RATE: f64 = 1e4;
/// Range of H (rad/s).
const H: Range = Range::positive(MAX_RATE);
/// Range of W (rad/s) and ω (rad/s).
const SIGNED_RATE: Range = Range::closed(-MAX_RATE, MAX_RATE);
/// Range of a per-joint scale factor.
const SCALE: Range = Range::positive(1e6);

/// A validated velocity-limit profile for one robot.
#[derive(Debug, Clone, PartialEq)]
pub struct VelocityProfile {
    h: f64,
    w: f64,
    omega: f64,
    scale: Vec<f64>,
    caps: Vec<Option<f64>>,
}

impl VelocityProfile {
    /// Built by task validation, which ensures `h - |w| > 0` (or `h > 0` when `ω = 0`),
    /// positive scales, and one scale and cap per joint.
    pub(crate) fn new(h: f64, w: f64, omega: f64, scale: Vec<f64>, caps: Vec<Option<f64>>) -> Self {
        Self {
            h,
            w,
            omega,
            scale,
            caps,
        }
    }

    /// `φ(t)` before per-joint scaling and caps (rad/s).
    pub fn phi(&self, t: f64) -> f64 {
        self.h + self.w * (self.omega * t).sin()
    }

    /// The highest each joint's limit in force ever gets: `min((h + |w|)·scale_i,
    /// max_speed_i)` (rad/s or m/s).
    pub fn highest(&self) -> Vec<f64> {
        self.at_phi(self.h + self.w.abs())
    }

    /// The lowest each joint's limit in force ever gets, `min((h − |w|)·scale_i,
    /// max_speed_i)`: what a move that may run at any time must keep to.
    pub fn lowest(&self) -> Vec<f64> {
        // Validation keeps h − |w| positive, except that ω = 0 holds φ at h.
        let floor = if self.omega == 0.0 {
            self.h
        } else {
            self.h - self.w.abs()
        };
        self.at_phi(floor)
    }

    /// Each joint's limit when φ is `phi`.
    fn at_phi(&self, phi: f64) -> Vec<f64> {
        self.scale
            .iter()
            .zip(&self.caps)
            .map(|(s, cap)| cap.map_or(phi * s, |c| (phi * s).min(c)))
            .collect()
    }

    /// The limit in force for every joint at time `t`, written into `out` (rad/s).
    pub fn limits_at(&self, t: f64, out: &mut [f64]) {
        let phi = self.phi(t);
        for ((o, s), cap) in out.iter_mut().zip(&self.scale).zip(&self.caps) {
            let v = phi * s;
            *o = match cap {
                Some(c) => v.min(*c),
                None => v,
            };
        }
    }
}

/// The validated velocity-limit profile for `robot`. Without a valid robot (its problems
/// recorded) the parameters are still checked, all but the scale's length, and the
/// result is `None`.
pub(crate) fn validate_velocity(
    p: &mut Problems,
    v: &VelocityLimitRequest,
    robot: Option<&Robot>,
) -> Option<VelocityProfile> {
    let h = p.within("/velocity_limit/h", v.h, H);
    let w = p.within("/velocity_limit/w", v.w, SIGNED_RATE);
    let omega = p.within("/velocity_limit/omega", v.omega, SIGNED_RATE);
    let dof = robot.map(Robot::dof);
    let scale = match &v.scale {
        Some(s) => p.factors("/velocity_limit/scale", s, dof, SCALE),
        None => dof.map(|dof| vec![1.0; dof]),
    };
    let (h, w, omega) = (h?, w?, omega?);
    // The smallest value φ(t) takes over all t for ω ≠ 0. With ω = 0 the limit is h, but
    // the rule is the one the README states for every ω: a request with |w| ≥ h asks for a
    // limit that is not positive for some ω, which is more likely a mistake than meant.
    let floor = h - w.abs();
    if floor <= 0.0 {
        p.push(
            "/velocity_limit/h",
            format!(
                "h - |w| must be > 0 so that the limit stays positive at all times (got {floor})"
            ),
        );
        return None;
    }
    let caps = robot?.joints().iter().map(|j| j.max_speed).collect();
    Some(VelocityProfile::new(h, w, omega, scale?, caps))
}

/// The documented bounds of the velocity-limit profile.
pub(crate) fn documented() -> [Documented; 4] {
    [
        Documented::number("VelocityLimitRequest", "h", H),
        Documented::number("VelocityLimitRequest", "w", SIGNED_RATE),
        Documented::number("VelocityLimitRequest", "omega", SIGNED_RATE),
        Documented::number("VelocityLimitRequest", "scale[]", SCALE),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn limit_is_profile_capped_by_robot_speed() {
        let v = VelocityProfile::new(2.0, 0.5, 1.0, vec![1.0, 0.5], vec![Some(1.0), None]);
        let mut out = [0.0; 2];
        v.limits_at(0.0, &mut out);
        assert_eq!(out, [1.0, 1.0]);
        let t = std::f64::consts::FRAC_PI_2;
        v.limits_at(t, &mut out);
        assert_eq!(out, [1.0, 1.25]);
    }
}
