//! basplan: joint trajectories for redundant robot arms by Beetle Antennae Search (BAS)
//! under time-varying joint velocity limits.
//!
//! Data flows one way: a [`PlanRequest`] (JSON) is validated once into a [`Task`]
//! (robot, path, velocity profile, solver), [`plan()`] runs the sample-by-sample loop of
//! the paper's Algorithm 1, and the result is a [`Trajectory`] with its summary. This
//! library has no web dependency; the HTTP service and the CLI translate to and from it.

pub mod compare;
#[cfg(feature = "server")]
pub mod http;
pub mod json;
pub mod kinematics;
pub mod motion;
mod names;
pub mod plan;
pub mod robot;
pub mod setpoints;
pub mod solve;
pub mod task;
pub mod trajectory;
pub mod validation;

pub use plan::{PlanError, plan, plan_with};
pub use robot::{Robot, RobotInfo, RobotLibrary};
pub use task::{PlanRequest, Task};
pub use trajectory::{Summary, Trajectory};
pub use validation::{FieldError, Limits, ValidationError};
