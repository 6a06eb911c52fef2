//! The last check before a setpoint leaves the service. It re-checks what the motion is
//! built to hold, against the limits the plan was made under, so a defect upstream aborts
//! a stream instead of moving a robot.

use super::Setpoint;
use crate::motion::MotionSpec;

/// Relative slack of the velocity and acceleration checks (the motion keeps 1e-4
/// inside every limit; this only absorbs the last rounding).
const SLACK: f64 = 1e-9;
/// Relative slack of the jerk check, whose finite difference of accelerations carries
/// the rounding of both.
const JERK_SLACK: f64 = 1e-6;

/// Absolute slack of the consistency checks, per unit of the position (or velocity)
/// compared: the last rounding of a difference of two nearly equal numbers.
const CONSISTENCY_SLACK: f64 = 1e-12;

/// A setpoint that failed the last check: it was not sent.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("setpoint {seq} failed the last check: {detail}")]
pub struct Fault {
    /// The setpoint that failed.
    pub seq: u64,
    /// Which joint and which limit, in words.
    pub detail: String,
}

/// The last check: finite; inside the position limits; within the velocity limit in
/// force, the acceleration limit and, against the previous setpoint, the jerk limit; a
/// step from the previous setpoint within what the velocity limit allows over it; and
/// positions, velocities and accelerations that are one motion: across the step, the
/// change in position is what the two velocities integrate to, and the change in
/// velocity what the two accelerations do, to within what the jerk limit lets the
/// motion curve between them. A gateway that interpolates or feeds velocities forward
/// gets no setpoint whose numbers contradict each other (a motion frozen in place while
/// its velocities say it moves).
#[derive(Debug, Clone)]
pub struct Guard {
    spec: MotionSpec,
    /// Each joint's name, as its faults name it (`A3`, not `joint 3`).
    names: Vec<String>,
}

impl Guard {
    /// A guard for a motion held to `spec`, of the joints named `names` (base first).
    pub fn new(spec: MotionSpec, names: &[String]) -> Self {
        Self {
            spec,
            names: names.to_vec(),
        }
    }

    /// What the motion is held to.
    pub fn spec(&self) -> &MotionSpec {
        &self.spec
    }

    /// Checks `sp` under `velocity_limit` (the limit in force at its time) and, when
    /// there is one, against `previous` with `allowance` (the integral of the velocity
    /// limit over the step, per joint).
    pub fn check(
        &self,
        sp: &Setpoint,
        velocity_limit: &[f64],
        previous: Option<(&Setpoint, &[f64])>,
    ) -> Result<(), Fault> {
        let seq = sp.seq;
        let fault = |detail: String| Err(Fault { seq, detail });
        let dof = self.spec.dof();
        if sp.joints.len() != dof || sp.velocities.len() != dof || sp.accelerations.len() != dof {
            return fault(format!(
                "setpoint {seq} does not have one value per joint ({dof})"
            ));
        }
        for i in 0..dof {
            let (q, v, a) = (sp.joints[i], sp.velocities[i], sp.accelerations[i]);
            let joint = self.names.get(i).map_or("?", String::as_str);
            if !(q.is_finite() && v.is_finite() && a.is_finite() && sp.t.is_finite()) {
                return fault(format!("setpoint {seq}: joint {joint} is not finite"));
            }
            let range = self.spec.positions[i];
            if !range.contains(q) {
                return fault(format!(
                    "setpoint {seq}: joint {joint} = {q} is outside its limits [{}, {}]",
                    range.min, range.max
                ));
            }
            if v.abs() > velocity_limit[i] * (1.0 + SLACK) {
                return fault(format!(
                    "setpoint {seq}: joint {joint} moves at {v}; its velocity limit is {}",
                    velocity_limit[i]
                ));
            }
            let a_max = self.spec.acceleration[i];
            if a.abs() > a_max * (1.0 + SLACK) {
                return fault(format!(
                    "setpoint {seq}: joint {joint} accelerates at {a}; its limit is {a_max}"
                ));
            }
            let Some((prev, allowance)) = previous else {
                continue;
            };
            let step = (q - prev.joints[i]).abs();
            if step > allowance[i] * (1.0 + SLACK) {
                return fault(format!(
                    "setpoint {seq}: joint {joint} moves {step} in one step; the velocity limit allows {}",
                    allowance[i]
                ));
            }
            let dt = sp.t - prev.t;
            let jerk = (a - prev.accelerations[i]).abs() / dt;
            let j_max = self.spec.jerk[i];
            if dt > 0.0 && jerk > j_max * (1.0 + JERK_SLACK) {
                return fault(format!(
                    "setpoint {seq}: joint {joint}'s acceleration changes at {jerk} per second; its jerk limit is {j_max}"
                ));
            }
            // The trapezoid rule's error over the step: at most dt³/12 times the largest
            // second derivative of what it integrates (the velocity's: the jerk), and,
            // for the accelerations, whose derivative is the jerk, dt²/4 times it.
            let (v0, a0) = (prev.velocities[i], prev.accelerations[i]);
            let moved = q - prev.joints[i];
            let integrated = 0.5 * (v0 + v) * dt;
            let tolerance = j_max * dt.powi(3) / 12.0 * (1.0 + JERK_SLACK)
                + CONSISTENCY_SLACK * (1.0 + q.abs());
            if (moved - integrated).abs() > tolerance {
                return fault(format!(
                    "setpoint {seq}: joint {joint} moves {moved} in {dt} s, but its velocities ({v0}, {v}) integrate to {integrated}"
                ));
            }
            let sped = v - v0;
            let integrated = 0.5 * (a0 + a) * dt;
            let tolerance =
                j_max * dt * dt / 4.0 * (1.0 + JERK_SLACK) + CONSISTENCY_SLACK * (1.0 + v.abs());
            if (sped - integrated).abs() > tolerance {
                return fault(format!(
                    "setpoint {seq}: joint {joint}'s velocity changes by {sped} in {dt} s, but its accelerations ({a0}, {a}) integrate to {integrated}"
                ));
            }
        }
        Ok(())
    }
}
