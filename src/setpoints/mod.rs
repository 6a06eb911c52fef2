//! Setpoints for a robot gateway: the executable motion ([`crate::motion`]) sampled on
//! the output grid, each setpoint checked before it leaves. Streams (HTTP or not) and the
//! ROS JointTrajectory export are built on this.
//!
//! - `grid.rs`: setpoint `m` at `t = m · interval` until the motion is at rest (the
//!   plan's end plus its stop), one more on that instant if it is off the grid, then a
//!   final setpoint that repeats the rest state one interval later.
//! - `cursor.rs`: produces the setpoints in order from the samples and the motion's
//!   states, resumes after any sequence number with identical values.
//! - `guard.rs`: the last check: finite, inside the position limits, within the velocity
//!   limit in force, the acceleration and the jerk limit, and a step from the previous
//!   setpoint within what the velocity limit allows. A setpoint that fails is not sent.
//! - `ros.rs`: the same setpoints as a ROS 2 `trajectory_msgs/JointTrajectory`.

mod cursor;
mod grid;
mod guard;
mod ros;

pub use cursor::Cursor;
pub use grid::Grid;
pub use guard::{Fault, Guard};
pub use ros::{
    JointTrajectory, JointTrajectoryError, JointTrajectoryPoint, MAX_POINTS, RosHeader, RosTime,
    joint_trajectory,
};

use crate::Trajectory;
use crate::motion::{MotionBuilder, MotionSpec, SampleSource, State};
use serde::Serialize;

/// Planned samples and the executable motion's states, as a stream reads them: complete
/// (a stored plan) or growing (a plan that is still being solved).
pub trait Samples: SampleSource {
    /// What the motion is held to.
    fn spec(&self) -> &MotionSpec;
    /// The motion's state at sample `k`, once known.
    fn state(&self, k: usize) -> Option<State>;
}

impl Samples for Trajectory {
    fn spec(&self) -> &MotionSpec {
        self.motion()
    }
    fn state(&self, k: usize) -> Option<State> {
        (k < self.len()).then(|| Trajectory::state(self, k))
    }
}

/// The samples of a plan in progress, and the motion's states as far as they go.
#[derive(Debug)]
pub struct GrowingSamples {
    data: SampleData,
    motion: MotionBuilder,
}

/// Joints and velocity limits, appended as the planner accepts samples.
#[derive(Debug)]
struct SampleData {
    dof: usize,
    joints: Vec<f64>,
    limits: Vec<f64>,
}

impl SampleSource for SampleData {
    fn available(&self) -> usize {
        self.joints.len() / self.dof.max(1)
    }
    fn joints(&self, k: usize) -> &[f64] {
        &self.joints[k * self.dof..(k + 1) * self.dof]
    }
    fn velocity_limit(&self, k: usize) -> &[f64] {
        &self.limits[k * self.dof..(k + 1) * self.dof]
    }
}

impl GrowingSamples {
    /// No samples yet, of a motion held to `spec`.
    pub fn new(spec: MotionSpec) -> Self {
        Self {
            data: SampleData {
                dof: spec.dof(),
                joints: Vec::new(),
                limits: Vec::new(),
            },
            motion: MotionBuilder::new(spec),
        }
    }

    /// Appends the next sample, and every motion state it makes known.
    pub fn push(&mut self, joints: &[f64], velocity_limit: &[f64]) {
        self.data.joints.extend_from_slice(joints);
        self.data.limits.extend_from_slice(velocity_limit);
        self.motion.advance(&self.data);
    }
}

impl SampleSource for GrowingSamples {
    fn available(&self) -> usize {
        self.data.available()
    }
    fn joints(&self, k: usize) -> &[f64] {
        self.data.joints(k)
    }
    fn velocity_limit(&self, k: usize) -> &[f64] {
        self.data.velocity_limit(k)
    }
}

impl Samples for GrowingSamples {
    fn spec(&self) -> &MotionSpec {
        self.motion.spec()
    }
    fn state(&self, k: usize) -> Option<State> {
        self.motion.states().get(k).cloned()
    }
}

/// One setpoint as a gateway gets it.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[cfg_attr(feature = "server", derive(utoipa::ToSchema))]
pub struct Setpoint {
    /// Sequence number, from 0, without gaps.
    pub seq: u64,
    /// Time from the start of the trajectory (s).
    pub t: f64,
    /// Joint positions (rad; m for a prismatic joint).
    pub joints: Vec<f64>,
    /// Joint velocities (rad/s, m/s); 0 at the first and the last.
    pub velocities: Vec<f64>,
    /// Joint accelerations (rad/s², m/s²); 0 at the first and the last.
    pub accelerations: Vec<f64>,
}
