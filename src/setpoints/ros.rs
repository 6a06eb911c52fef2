//! A plan's executable motion as a ROS 2 `trajectory_msgs/msg/JointTrajectory`, in the
//! JSON shape rosbridge and `rclpy`'s message conversion use: what a bridge hands to a
//! `joint_trajectory_controller` unchanged. Its points are a stream's setpoints at the
//! same interval (each checked by the [`Guard`](super::Guard)), so they start at rest at
//! `time_from_start` 0, carry positions, velocities and accelerations (the controller
//! then interpolates with quintic splines, not linearly), and end at rest, as the
//! controller's default `allow_nonzero_velocity_at_trajectory_end: false` requires.

use super::{Cursor, Fault, Grid, Guard};
use crate::Trajectory;
use crate::trajectory::NotExecutable;
use serde::Serialize;

/// Most points one trajectory holds: about 200 s at 1 ms, and some 90 MB of JSON for a
/// seven-joint arm.
pub const MAX_POINTS: u64 = 200_000;

/// `builtin_interfaces/msg/Time` and `Duration`: whole seconds and nanoseconds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[cfg_attr(feature = "server", derive(utoipa::ToSchema))]
pub struct RosTime {
    /// Whole seconds.
    pub sec: i32,
    /// Nanoseconds, 0 to 999,999,999.
    pub nanosec: u32,
}

impl RosTime {
    /// `t` seconds, to the nearest nanosecond.
    pub fn from_secs(t: f64) -> Self {
        let ns = (t * 1e9).round() as i64;
        Self {
            sec: (ns.div_euclid(1_000_000_000)) as i32,
            nanosec: ns.rem_euclid(1_000_000_000) as u32,
        }
    }
}

/// `std_msgs/msg/Header`: a zero stamp (start the trajectory on receipt) and no frame.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[cfg_attr(feature = "server", derive(utoipa::ToSchema))]
pub struct RosHeader {
    /// Zero: the controller starts the trajectory as soon as it has it.
    pub stamp: RosTime,
    /// Empty (joint space has no frame).
    pub frame_id: String,
}

/// `trajectory_msgs/msg/JointTrajectoryPoint`.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[cfg_attr(feature = "server", derive(utoipa::ToSchema))]
pub struct JointTrajectoryPoint {
    /// Joint positions (rad, m for a prismatic joint), in `joint_names` order.
    pub positions: Vec<f64>,
    /// Joint velocities (rad/s, m/s).
    pub velocities: Vec<f64>,
    /// Joint accelerations (rad/s², m/s²).
    pub accelerations: Vec<f64>,
    /// Empty: the plan commands no effort.
    pub effort: Vec<f64>,
    /// Time from the trajectory's start.
    pub time_from_start: RosTime,
}

/// `trajectory_msgs/msg/JointTrajectory`.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[cfg_attr(feature = "server", derive(utoipa::ToSchema))]
pub struct JointTrajectory {
    /// Zero stamp, empty frame.
    pub header: RosHeader,
    /// Joint names, base first, as the robot description names them.
    pub joint_names: Vec<String>,
    /// One point per setpoint.
    pub points: Vec<JointTrajectoryPoint>,
}

/// Why a trajectory could not be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum JointTrajectoryError {
    /// Too many points at this interval.
    #[error(
        "at an interval of {interval} s the plan has {points} points; a trajectory holds at most {MAX_POINTS}"
    )]
    TooLong {
        /// The interval asked for (s).
        interval: f64,
        /// The points it would take.
        points: u64,
    },
    /// The plan is not executable: no point is made.
    #[error("the plan is not executable: {}", .0.reason)]
    NotExecutable(NotExecutable),
    /// A point failed the last check (a defect; nothing is returned).
    #[error("{0}")]
    Fault(#[from] Fault),
}

/// The plan's executable motion at `interval` (s, positive; `None` for the plan's own
/// sample interval) as a `JointTrajectory`.
pub fn joint_trajectory(
    traj: &Trajectory,
    interval: Option<f64>,
) -> Result<JointTrajectory, JointTrajectoryError> {
    if let Some(why) = &traj.execution().not_executable {
        return Err(JointTrajectoryError::NotExecutable(why.clone()));
    }
    let spec = traj.motion();
    let interval = interval.unwrap_or(spec.sample_interval);
    let grid = Grid::new(spec, interval);
    if grid.len() > MAX_POINTS {
        return Err(JointTrajectoryError::TooLong {
            interval,
            points: grid.len(),
        });
    }
    let mut cursor = Cursor::new(grid, Guard::new(spec.clone(), traj.joint_names()), None);
    let mut points = Vec::with_capacity(grid.len() as usize);
    while !cursor.is_done() {
        let sp = cursor.advance(traj)?;
        points.push(JointTrajectoryPoint {
            time_from_start: RosTime::from_secs(sp.t),
            positions: sp.joints,
            velocities: sp.velocities,
            accelerations: sp.accelerations,
            effort: Vec::new(),
        });
    }
    Ok(JointTrajectory {
        header: RosHeader {
            stamp: RosTime { sec: 0, nanosec: 0 },
            frame_id: String::new(),
        },
        joint_names: traj.joint_names().to_vec(),
        points,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn times_split_into_whole_seconds_and_nanoseconds() {
        assert_eq!(RosTime::from_secs(0.0), RosTime { sec: 0, nanosec: 0 });
        assert_eq!(
            RosTime::from_secs(1.004),
            RosTime {
                sec: 1,
                nanosec: 4_000_000
            }
        );
        // 0.1 · 3 is 0.30000000000000004: the nearest nanosecond.
        assert_eq!(
            RosTime::from_secs(0.1 * 3.0),
            RosTime {
                sec: 0,
                nanosec: 300_000_000
            }
        );
        assert_eq!(
            RosTime::from_secs(2.9999999999),
            RosTime { sec: 3, nanosec: 0 }
        );
    }
}
