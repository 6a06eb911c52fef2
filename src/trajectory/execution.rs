//! Whether a gateway can run the plan's motion to its end: the verdict every stream and
//! the ROS export read before their first setpoint, so that no robot starts a motion
//! the service knows it cannot finish.
//!
//! A plan is executable when every piece of its motion found a profile within the
//! limits (none holds its state, [`crate::motion::Piece::is_hold`]) and the motion's
//! end effector never strays more than [`PATH_TOLERANCE`] further from the target at
//! the same time than the plan's own samples around it are: the motion runs the plan.
//! Whether the plan meets the path is the samples' business, reported as flagged
//! samples. Otherwise it is still answered, with the first time the motion fails and
//! why.

use super::Trajectory;
use crate::motion::MotionBuilder;
use crate::validation::{FieldError, ValidationError};
use serde::{Deserialize, Serialize};

/// How much further than the plan's own samples the executable motion's end effector
/// may be from the target at the same time (m) for the plan to count as executable. A
/// motion that lags further no longer runs the plan; the paper's own constant-law
/// cases, whose start from rest at full path speed lags the path for a moment, stay
/// well inside it.
pub const PATH_TOLERANCE: f64 = 0.01;

/// Whether the plan's motion can be run to its end.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "server", derive(utoipa::ToSchema))]
pub struct Execution {
    /// Whether the executable motion reaches its end at rest, within every limit,
    /// never more than 0.01 m further from the path than the plan's samples around it. When false, streams and
    /// `joint_trajectory` refuse the plan before their first setpoint.
    pub executable: bool,
    /// Why not, and from when; `null` when the plan is executable.
    pub not_executable: Option<NotExecutable>,
}

/// Why a plan's motion cannot be run, and from when.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "server", derive(utoipa::ToSchema))]
pub struct NotExecutable {
    /// Time from which the motion fails (s).
    pub t: f64,
    /// What fails there, in words.
    pub reason: String,
}

impl Default for Execution {
    fn default() -> Self {
        Self::EXECUTABLE
    }
}

impl Execution {
    /// An executable plan.
    pub const EXECUTABLE: Execution = Execution {
        executable: true,
        not_executable: None,
    };

    /// The verdict from the first piece that found no profile (its start time) and the
    /// first time the motion left the path (time and distance), whichever came first.
    pub(crate) fn judge(first_hold: Option<f64>, left_path: Option<(f64, f64)>) -> Self {
        let hold = first_hold.map(|t| NotExecutable {
            t,
            reason: format!(
                "at t = {t} s the executable motion found no profile within the limits: a robot would stop there"
            ),
        });
        let left = left_path.map(|(t, d)| NotExecutable {
            t,
            reason: format!(
                "at t = {t} s the executable motion is {d:.4} m from the path, over {PATH_TOLERANCE} m further than the \
                 plan's samples: they move faster than the acceleration and jerk limits let a robot follow"
            ),
        });
        let first = match (hold, left) {
            (Some(h), Some(l)) => Some(if l.t < h.t { l } else { h }),
            (h, l) => h.or(l),
        };
        Self {
            executable: first.is_none(),
            not_executable: first,
        }
    }
}

impl Trajectory {
    /// Makes a plan stored by a build that kept no verdict whole for this one: its
    /// motion's states are made again from its samples with this build's pieces (those
    /// its streams make between the samples, which must meet the states at them), and
    /// the verdict is that motion's. Its figures of the motion (acceleration and jerk
    /// ratios, path deviation) stay the ones it was stored with.
    pub(crate) fn rebuild_motion(&mut self) {
        let mut motion = MotionBuilder::new(self.motion().clone());
        motion.advance(self);
        motion.stop(self);
        let first_fault = motion.first_fault();
        self.set_states(motion.into_states());
        self.execution = Execution::judge(first_fault, None);
    }

    /// Why a strict request refuses this plan, under `pointer` (the flag that asked):
    /// each of its warnings (flagged samples, a motion that is not executable, default
    /// limits, a likely slip of units); `None` when it has none.
    pub fn strict_refusal(&self, pointer: &str) -> Option<ValidationError> {
        let errors: Vec<FieldError> = self
            .warnings()
            .iter()
            .map(|w| FieldError {
                pointer: pointer.to_owned(),
                message: format!("strict: {w}"),
            })
            .collect();
        (!errors.is_empty()).then_some(ValidationError { errors })
    }
}
