//! The acceleration and jerk limits a plan is held to: the robot's, scaled down by the
//! request (`acceleration_limit.scale`, `jerk_limit.scale`, each in (0, 1], for every
//! joint or per joint), and the check that the velocity limit φ(t) changes no faster
//! than the joints can follow it.

use super::request::{LimitScaleRequest, Scale, VelocityLimitRequest};
use crate::robot::Robot;
use crate::validation::{Problems, Range};

/// Range of a limit scale.
const SCALE: Range = Range::positive(1.0);
/// Share of a joint's acceleration limit that the samples' own second differences may
/// use (`Δ²θ/Ts²`); the rest is room for the smooth motion between them.
pub(crate) const ACCELERATION_SHARE: f64 = 0.5;
/// Share of a joint's jerk limit that the samples' third differences may use
/// (`Δ³θ/Ts³`). A quintic through samples whose differences alternate at this bound
/// reaches up to about 9 times it (central-difference ends), so a tenth keeps it
/// inside the limit.
pub(crate) const JERK_SHARE: f64 = 0.1;

/// The limits in force, per joint (rad/s², rad/s³; m/s², m/s³ for prismatic joints).
#[derive(Debug, Clone, PartialEq)]
pub struct Dynamics {
    /// Acceleration limits.
    pub acceleration: Vec<f64>,
    /// Jerk limits.
    pub jerk: Vec<f64>,
}

/// Per-joint factors from a request's scale for `dof` joints; pointers under `pointer`.
/// Without a joint count (no valid robot) the factors are still checked, all but their
/// number, and the result is `None`.
fn factors(
    p: &mut Problems,
    pointer: &str,
    req: Option<&LimitScaleRequest>,
    dof: Option<usize>,
) -> Option<Vec<f64>> {
    let Some(req) = req else {
        return dof.map(|dof| vec![1.0; dof]);
    };
    match &req.scale {
        Scale::All(f) => {
            let f = p.within(&format!("{pointer}/scale"), *f, SCALE);
            f.zip(dof).map(|(f, dof)| vec![f; dof])
        }
        Scale::PerJoint(v) => p.factors(&format!("{pointer}/scale"), v, dof, SCALE),
    }
}

/// The robot's acceleration and jerk limits, scaled by the request; `None` without a
/// valid robot, once the scales are checked.
pub(crate) fn validate_dynamics(
    p: &mut Problems,
    acceleration: Option<&LimitScaleRequest>,
    jerk: Option<&LimitScaleRequest>,
    robot: Option<&Robot>,
) -> Option<Dynamics> {
    let dof = robot.map(Robot::dof);
    let a = factors(p, "/acceleration_limit", acceleration, dof);
    let j = factors(p, "/jerk_limit", jerk, dof);
    let (a, j, robot) = (a?, j?, robot?);
    let joints = robot.joints();
    Some(Dynamics {
        acceleration: joints
            .iter()
            .zip(&a)
            .map(|(jt, f)| jt.max_acceleration * f)
            .collect(),
        jerk: joints
            .iter()
            .zip(&j)
            .map(|(jt, f)| jt.max_jerk * f)
            .collect(),
    })
}

/// Refuses a velocity limit that changes faster than a joint can follow: where joint
/// `i`'s limit `min(φ(t)·scale_i, max_speed_i)` is not capped throughout, its rate
/// `|w·ω|·scale_i` must stay within [`ACCELERATION_SHARE`] of the joint's acceleration
/// limit and `|w|·ω²·scale_i` within [`JERK_SHARE`] of its jerk limit, so that a joint
/// moving at its limit can slow down with it inside the samples' own bounds.
pub(crate) fn check_rate(
    p: &mut Problems,
    v: &VelocityLimitRequest,
    robot: &Robot,
    dynamics: &Dynamics,
) {
    let scale = |i: usize| {
        v.scale
            .as_ref()
            .and_then(|s| s.get(i).copied())
            .unwrap_or(1.0)
    };
    for (i, joint) in robot.joints().iter().enumerate() {
        let s = scale(i);
        let floor = (v.h - v.w.abs()) * s;
        if joint.max_speed.is_some_and(|cap| floor >= cap) {
            continue;
        }
        let unit = joint.kind.unit();
        let rate = (v.w * v.omega).abs() * s;
        let allowed = ACCELERATION_SHARE * dynamics.acceleration[i];
        if rate > allowed {
            p.push(
                "/velocity_limit/w",
                format!(
                    "the limit of joint {} changes by up to |w·ω|·scale = {rate} {unit}/s², more than the share of its acceleration limit that samples may use ({allowed} {unit}/s²); lower w or omega",
                    joint.name
                ),
            );
            return;
        }
        let curvature = v.w.abs() * v.omega * v.omega * s;
        let allowed = JERK_SHARE * dynamics.jerk[i];
        if curvature > allowed {
            p.push(
                "/velocity_limit/omega",
                format!(
                    "the limit of joint {} bends by up to |w|·ω²·scale = {curvature} {unit}/s³, more than the share of its jerk limit that samples may use ({allowed} {unit}/s³); lower w or omega",
                    joint.name
                ),
            );
            return;
        }
    }
}
