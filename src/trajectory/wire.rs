//! The JSON body of a plan, declared once: views that borrow the trajectory's columns,
//! serialise without copying them, and (with the `server` feature) document themselves
//! in the OpenAPI document with the same fields.

use super::{Summary, Trajectory};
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
    /// Every sample, t = 0 first.
    #[cfg_attr(feature = "server", schema(value_type = Vec<SampleBody>))]
    pub samples: Samples<'a>,
    /// Figures of merit.
    pub summary: &'a Summary,
    /// Things the user should know (flagged samples, not stored).
    pub warnings: &'a [String],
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
    /// Joint velocities over the step into this sample (rad/s, m/s for a prismatic
    /// joint); 0 at t = 0.
    #[cfg_attr(feature = "server", schema(value_type = Vec<f64>))]
    pub velocities: Velocities<'a>,
    /// Reached end-effector position (m).
    pub position: [f64; 3],
    /// Target position (m).
    pub target: [f64; 3],
    /// |target − position| (m).
    pub error: f64,
    /// Velocity limit in force per joint (rad/s, m/s for a prismatic joint).
    pub velocity_limit: &'a [f64],
    /// Whether the sample missed the error band within the round cap.
    pub flagged: bool,
}

/// Every sample of a trajectory, serialised one [`SampleBody`] at a time.
#[derive(Debug, Clone, Copy)]
pub struct Samples<'a>(&'a Trajectory);

impl Serialize for Samples<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut seq = s.serialize_seq(Some(self.0.len()))?;
        for k in 0..self.0.len() {
            seq.serialize_element(&self.0.sample_body(k))?;
        }
        seq.end()
    }
}

/// The velocities of one sample, computed as they are written.
#[derive(Debug, Clone, Copy)]
pub struct Velocities<'a> {
    trajectory: &'a Trajectory,
    k: usize,
}

impl Serialize for Velocities<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let tr = self.trajectory;
        let mut seq = s.serialize_seq(Some(tr.dof()))?;
        for i in 0..tr.dof() {
            seq.serialize_element(&tr.velocity(self.k, i))?;
        }
        seq.end()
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
            samples: Samples(self),
            summary: &self.summary,
            warnings: &self.warnings,
        }
    }

    /// Sample `k` as served.
    pub fn sample_body(&self, k: usize) -> SampleBody<'_> {
        SampleBody {
            t: self.t(k),
            joints: self.joints(k),
            velocities: Velocities {
                trajectory: self,
                k,
            },
            position: self.position[k],
            target: self.target[k],
            error: self.error[k],
            velocity_limit: self.velocity_limit(k),
            flagged: self.flagged[k],
        }
    }
}
