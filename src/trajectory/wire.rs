//! The JSON body of a plan, declared once: views that borrow the trajectory's columns,
//! serialise without copying them, and (with the `server` feature) document themselves
//! in the OpenAPI document with the same fields.

use super::{ApproachSummary, Execution, Summary, Trajectory};
use crate::robot::Unit;
use crate::solve::Algorithm;
use serde::ser::SerializeSeq;
use serde::{Serialize, Serializer};

/// A planned trajectory as served.
#[derive(Debug, Serialize)]
#[cfg_attr(feature = "server", derive(utoipa::ToSchema))]
#[cfg_attr(feature = "server", schema(as = Plan))]
pub struct PlanBody<'a> {
    /// Id of the stored plan (absent when the plan was too large to store).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub id: Option<&'a str>,
    /// Robot id.
    pub robot: &'a str,
    /// Joint names, base first.
    pub joint_names: &'a [String],
    /// Unit of each joint's positions, base first: `rad`, or `m` for a prismatic joint;
    /// its velocities and velocity limits are that unit per second.
    pub joint_units: &'a [Unit],
    /// Solver used.
    pub algorithm: Algorithm,
    /// Seed used: replay it for the same trajectory bit for bit.
    pub seed: u64,
    /// Ts (s).
    pub sample_interval: f64,
    /// Every sample, t = 0 first; absent when the client asked for the summary only
    /// (`?fields=summary`) or the joints only (`?fields=joints`).
    #[serde(skip_serializing_if = "Option::is_none")]
    #[cfg_attr(
        feature = "server",
        schema(value_type = Vec<SampleBody>, required = false)
    )]
    pub samples: Option<Samples<'a>>,
    /// Every sample's time and joints only, t = 0 first; present instead of `samples`
    /// when the client asked for the joints (`?fields=joints`).
    #[serde(skip_serializing_if = "Option::is_none")]
    #[cfg_attr(
        feature = "server",
        schema(value_type = Vec<JointSampleBody>, required = false)
    )]
    pub joint_samples: Option<JointSamples<'a>>,
    /// The limits the executable motion keeps, and its stop.
    pub motion: MotionBody<'a>,
    /// Figures of merit, and whether the motion can be run to its end.
    pub summary: SummaryBody<'a>,
    /// Things the user should know (flagged samples, not stored).
    pub warnings: &'a [String],
}

/// A plan's summary as served: its figures of merit and the verdict on its motion, in
/// one object.
#[derive(Debug, Serialize)]
#[cfg_attr(feature = "server", derive(utoipa::ToSchema))]
#[cfg_attr(feature = "server", schema(as = PlanSummary))]
pub struct SummaryBody<'a> {
    /// Whether a gateway can run the motion to its end, and if not, why.
    #[serde(flatten)]
    pub execution: &'a Execution,
    /// The figures of merit.
    #[serde(flatten)]
    pub figures: &'a Summary,
    /// The move to the path's first pose before the path, when the request asked an
    /// approach; absent otherwise.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub approach: Option<&'a ApproachSummary>,
}

/// The limits the executable motion keeps (the robot's, scaled by the request), and the
/// stop after the last sample.
#[derive(Debug, Serialize)]
#[cfg_attr(feature = "server", derive(utoipa::ToSchema))]
#[cfg_attr(feature = "server", schema(as = Motion))]
pub struct MotionBody<'a> {
    /// Lower position limit per joint (rad, m for a prismatic joint); `null` for a joint
    /// without one (a continuous joint).
    pub min_positions: Vec<Option<f64>>,
    /// Upper position limit per joint, likewise.
    pub max_positions: Vec<Option<f64>>,
    /// Acceleration limit per joint (rad/s², m/s² for a prismatic joint).
    pub max_accelerations: &'a [f64],
    /// Jerk limit per joint (rad/s³, m/s³ for a prismatic joint).
    pub max_jerks: &'a [f64],
    /// How long the motion takes after the last sample to come to rest, at most (s).
    pub stop: f64,
    /// Time from which the motion is at rest (s): the last sample's time plus `stop`.
    pub rest_from: f64,
}

/// Limits as JSON can carry them: an infinite one (no limit) as `None`.
fn finite(limits: impl Iterator<Item = f64>) -> Vec<Option<f64>> {
    limits.map(|v| v.is_finite().then_some(v)).collect()
}

/// One sample of a trajectory.
#[derive(Debug, Serialize)]
#[cfg_attr(feature = "server", derive(utoipa::ToSchema))]
#[cfg_attr(feature = "server", schema(as = Sample))]
pub struct SampleBody<'a> {
    /// Time (s).
    pub t: f64,
    /// Joint positions (rad, m for a prismatic joint).
    pub joints: &'a [f64],
    /// Joint velocities of the executable motion at this time (rad/s, m/s for a
    /// prismatic joint); 0 at t = 0.
    pub velocities: &'a [f64],
    /// Joint accelerations of the executable motion at this time (rad/s², m/s²); 0 at
    /// t = 0.
    pub accelerations: &'a [f64],
    /// Reached end-effector position (m).
    pub position: [f64; 3],
    /// Target position (m).
    pub target: [f64; 3],
    /// |target − position| (m).
    pub error: f64,
    /// Velocity limit in force per joint (rad/s, m/s for a prismatic joint).
    pub velocity_limit: &'a [f64],
    /// Whether the sample missed the error band (or the orientation band) within the
    /// round cap.
    pub flagged: bool,
    /// The tip frame's orientation `[w, x, y, z]` in the base frame; only when the path
    /// asks an orientation.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "server", schema(value_type = Vec<f64>, required = false))]
    pub orientation: Option<[f64; 4]>,
    /// The geodesic angle (rad) between it and the target orientation (ignoring turns
    /// about a free axis); only when the path asks an orientation.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "server", schema(value_type = f64, required = false))]
    pub orientation_error: Option<f64>,
}

/// One sample's time and joints: what a client that takes the rest from the summary, or
/// the motion from a stream, needs of it (a fifth of a whole sample's JSON).
#[derive(Debug, Serialize)]
#[cfg_attr(feature = "server", derive(utoipa::ToSchema))]
#[cfg_attr(feature = "server", schema(as = JointSample))]
pub struct JointSampleBody<'a> {
    /// Time (s).
    pub t: f64,
    /// Joint positions (rad, m for a prismatic joint).
    pub joints: &'a [f64],
}

/// Every sample of a trajectory, serialised one [`SampleBody`] at a time.
#[derive(Debug, Clone, Copy)]
pub struct Samples<'a>(&'a Trajectory);

impl<'a> Samples<'a> {
    /// The same samples, each as its time and joints only.
    pub fn joints_only(self) -> JointSamples<'a> {
        JointSamples(self.0)
    }
}

/// Every sample of a trajectory, serialised one [`JointSampleBody`] at a time.
#[derive(Debug, Clone, Copy)]
pub struct JointSamples<'a>(&'a Trajectory);

/// A trajectory's samples as a JSON array, one `body(k)` each.
fn serialize_samples<S: Serializer, T: Serialize>(
    traj: &Trajectory,
    s: S,
    body: impl Fn(usize) -> T,
) -> Result<S::Ok, S::Error> {
    let mut seq = s.serialize_seq(Some(traj.len()))?;
    for k in 0..traj.len() {
        seq.serialize_element(&body(k))?;
    }
    seq.end()
}

impl Serialize for Samples<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        serialize_samples(self.0, s, |k| self.0.sample_body(k))
    }
}

impl Serialize for JointSamples<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        serialize_samples(self.0, s, |k| JointSampleBody {
            t: self.0.t(k),
            joints: self.0.joints(k),
        })
    }
}

impl PlanBody<'_> {
    /// The same body with each sample as its time and joints only (`?fields=joints`).
    pub fn joints_only(mut self) -> Self {
        self.joint_samples = self.samples.take().map(Samples::joints_only);
        self
    }

    /// The same body without its samples (`?fields=summary`).
    pub fn summary_only(mut self) -> Self {
        self.samples = None;
        self
    }
}

impl Trajectory {
    /// The JSON body of the plan, under `id` when it is stored.
    pub fn body<'a>(&'a self, id: Option<&'a str>) -> PlanBody<'a> {
        PlanBody {
            id,
            robot: &self.robot,
            joint_names: &self.joint_names,
            joint_units: &self.joint_units,
            algorithm: self.algorithm,
            seed: self.seed,
            sample_interval: self.sample_interval,
            samples: Some(Samples(self)),
            joint_samples: None,
            motion: MotionBody {
                min_positions: finite(self.motion.positions.iter().map(|r| r.min)),
                max_positions: finite(self.motion.positions.iter().map(|r| r.max)),
                max_accelerations: &self.motion.acceleration,
                max_jerks: &self.motion.jerk,
                stop: self.motion.stop,
                rest_from: self.motion.rest_from(),
            },
            summary: self.summary_body(),
            warnings: &self.warnings,
        }
    }

    /// The summary as served: the figures and the verdict on the motion.
    pub fn summary_body(&self) -> SummaryBody<'_> {
        SummaryBody {
            execution: &self.execution,
            figures: &self.summary,
            approach: self.approach.as_ref(),
        }
    }

    /// Sample `k` as served.
    pub fn sample_body(&self, k: usize) -> SampleBody<'_> {
        SampleBody {
            t: self.t(k),
            joints: self.joints(k),
            velocities: self.motion_velocities(k),
            accelerations: self.motion_accelerations(k),
            position: self.position[k],
            target: self.target[k],
            error: self.error[k],
            velocity_limit: self.velocity_limit(k),
            flagged: self.flagged[k],
            orientation: self.orientation.get(k).copied(),
            orientation_error: self.orientation_error.get(k).copied(),
        }
    }
}
