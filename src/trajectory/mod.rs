//! The planner's output and its summary: the contract that the CLI, the HTTP API and the
//! streams all reuse.
//!
//! Samples are stored column-wise (one flat vector per quantity) rather than as a vector
//! of per-sample structs: a 7-joint sample costs about 400 bytes and no allocation of
//! its own, so a 100,000-sample plan stays near 40 MB. Each sample holds the planned
//! joints and the executable motion's state at its time (positions, velocities,
//! accelerations: what a controller runs), from which any instant of the motion can be
//! recomputed.
//!
//! `summary.rs` computes the figures of merit, `wire.rs` is the one declaration of the
//! JSON body (borrowed views, documented by their own schema), `csv.rs` the CSV body,
//! `stored.rs` the plan store's encoding.

mod csv;
mod execution;
mod stored;
mod stored_v1;
mod summary;
mod wire;

pub use execution::{Execution, NotExecutable, PATH_TOLERANCE};
pub use stored::{STORED_FORMAT, StoredError};
pub use summary::{ApproachSummary, OrientationErrors, SteadyState, Summary};
pub(crate) use summary::{Counters, MotionFigures};
pub use wire::{JointSampleBody, MotionBody, PlanBody, SampleBody, SummaryBody};

use crate::motion::{MotionSpec, SampleSource, State};
use crate::robot::{JointRange, Unit};
use crate::solve::Algorithm;
use nalgebra::{UnitQuaternion, Vector3};

/// A planned joint trajectory.
///
/// Its serde form is the plan store's encoding ([`Trajectory::to_stored`]), every column
/// bit for bit; the JSON body served is [`Trajectory::body`].
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Trajectory {
    robot: String,
    joint_names: Vec<String>,
    joint_units: Vec<Unit>,
    algorithm: Algorithm,
    seed: u64,
    sample_interval: f64,
    dof: usize,
    motion: MotionSpec,
    joints: Vec<f64>,
    state_q: Vec<f64>,
    state_v: Vec<f64>,
    state_a: Vec<f64>,
    position: Vec<[f64; 3]>,
    target: Vec<[f64; 3]>,
    error: Vec<f64>,
    velocity_limit: Vec<f64>,
    flagged: Vec<bool>,
    /// The tip frame's orientation `[w, x, y, z]` per sample, when the path asks one
    /// (empty otherwise).
    orientation: Vec<[f64; 4]>,
    /// The orientation error per sample (rad), likewise.
    orientation_error: Vec<f64>,
    /// The orientation band (rad), when the path asks an orientation.
    orientation_band: Option<f64>,
    summary: Summary,
    warnings: Vec<String>,
    /// Whether the motion can be run to its end; the store keeps it after the fields
    /// above (`stored.rs`).
    #[serde(skip)]
    execution: Execution,
    /// The approach before the path, when the plan has one; the store keeps it after
    /// the verdict.
    #[serde(skip)]
    approach: Option<ApproachSummary>,
}

/// What the plan loop knows when it starts.
#[derive(Debug, Clone)]
pub(crate) struct Header {
    pub robot: String,
    pub joint_names: Vec<String>,
    /// Unit of each joint's positions.
    pub joint_units: Vec<Unit>,
    pub algorithm: Algorithm,
    pub seed: u64,
    pub sample_interval: f64,
    /// The executable motion's limits, kept so that a stream of the stored plan is
    /// built and checked against the robot and request it was planned for.
    pub motion: MotionSpec,
}

impl Trajectory {
    /// An empty trajectory with room for `samples` samples.
    pub(crate) fn with_capacity(h: Header, samples: usize) -> Self {
        let dof = h.joint_names.len();
        Self {
            robot: h.robot,
            joint_names: h.joint_names,
            joint_units: h.joint_units,
            algorithm: h.algorithm,
            seed: h.seed,
            sample_interval: h.sample_interval,
            dof,
            motion: h.motion,
            joints: Vec::with_capacity(samples * dof),
            state_q: Vec::new(),
            state_v: Vec::new(),
            state_a: Vec::new(),
            position: Vec::with_capacity(samples),
            target: Vec::with_capacity(samples),
            error: Vec::with_capacity(samples),
            velocity_limit: Vec::with_capacity(samples * dof),
            flagged: Vec::with_capacity(samples),
            orientation: Vec::new(),
            orientation_error: Vec::new(),
            orientation_band: None,
            summary: Summary::default(),
            warnings: Vec::new(),
            execution: Execution::EXECUTABLE,
            approach: None,
        }
    }

    /// Appends a sample: its joints, reached position, target, the limit in force for
    /// the step into it, and whether it missed the error band.
    pub(crate) fn push(
        &mut self,
        joints: &[f64],
        position: Vector3<f64>,
        target: Vector3<f64>,
        velocity_limit: &[f64],
        flagged: bool,
    ) {
        self.joints.extend_from_slice(joints);
        self.position.push(position.into());
        self.target.push(target.into());
        self.error.push((target - position).norm());
        self.velocity_limit.extend_from_slice(velocity_limit);
        self.flagged.push(flagged);
    }

    /// Records the orientation of the sample pushed last and its error (rad).
    pub(crate) fn push_orientation(&mut self, q: &UnitQuaternion<f64>, error: f64) {
        self.orientation.push([q.w, q.i, q.j, q.k]);
        self.orientation_error.push(error);
    }

    /// Marks the plan as one with an orientation target, accepted within `band` (rad).
    pub(crate) fn set_orientation_band(&mut self, band: f64) {
        self.orientation_band = Some(band);
    }

    /// Records the executable motion's state at every sample.
    pub(crate) fn set_states(&mut self, states: Vec<State>) {
        self.state_q.clear();
        self.state_v.clear();
        self.state_a.clear();
        for s in states {
            self.state_q.extend_from_slice(&s.q);
            self.state_v.extend_from_slice(&s.v);
            self.state_a.extend_from_slice(&s.a);
        }
    }

    /// The executable motion's state at sample `k`'s time.
    pub fn state(&self, k: usize) -> State {
        let r = k * self.dof..(k + 1) * self.dof;
        State {
            q: self.state_q[r.clone()].to_vec(),
            v: self.state_v[r.clone()].to_vec(),
            a: self.state_a[r].to_vec(),
        }
    }

    /// The executable motion's velocities at sample `k` (rad/s or m/s).
    pub fn motion_velocities(&self, k: usize) -> &[f64] {
        &self.state_v[k * self.dof..(k + 1) * self.dof]
    }

    /// The executable motion's accelerations at sample `k` (rad/s² or m/s²).
    pub fn motion_accelerations(&self, k: usize) -> &[f64] {
        &self.state_a[k * self.dof..(k + 1) * self.dof]
    }

    /// What the executable motion is held to.
    pub fn motion(&self) -> &MotionSpec {
        &self.motion
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.error.len()
    }
    /// Whether there are no samples.
    pub fn is_empty(&self) -> bool {
        self.error.is_empty()
    }
    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.dof
    }
    /// Robot id.
    pub fn robot(&self) -> &str {
        &self.robot
    }
    /// Joint names, base first.
    pub fn joint_names(&self) -> &[String] {
        &self.joint_names
    }
    /// The seed the plan used.
    pub fn seed(&self) -> u64 {
        self.seed
    }
    /// Algorithm.
    pub fn algorithm(&self) -> Algorithm {
        self.algorithm
    }
    /// Sample interval Ts (s).
    pub fn sample_interval(&self) -> f64 {
        self.sample_interval
    }
    /// Unit of each joint's positions.
    pub fn joint_units(&self) -> &[Unit] {
        &self.joint_units
    }
    /// Position limits per joint (rad or m) of the robot the plan is for.
    pub fn joint_limits(&self) -> &[JointRange] {
        &self.motion.positions
    }
    /// Time of sample `k` (s).
    pub fn t(&self, k: usize) -> f64 {
        k as f64 * self.sample_interval
    }
    /// Joint vector of sample `k` (rad).
    pub fn joints(&self, k: usize) -> &[f64] {
        &self.joints[k * self.dof..(k + 1) * self.dof]
    }
    /// Velocity limit in force for the step into sample `k` (rad/s per joint).
    pub fn velocity_limit(&self, k: usize) -> &[f64] {
        &self.velocity_limit[k * self.dof..(k + 1) * self.dof]
    }
    /// Velocity of joint `i` over the step into sample `k` (rad/s); 0 at sample 0.
    pub fn velocity(&self, k: usize, i: usize) -> f64 {
        if k == 0 {
            0.0
        } else {
            (self.joints[k * self.dof + i] - self.joints[(k - 1) * self.dof + i])
                / self.sample_interval
        }
    }
    /// Reached end-effector position of sample `k` (m).
    pub fn position(&self, k: usize) -> [f64; 3] {
        self.position[k]
    }
    /// Target of sample `k` (m).
    pub fn target(&self, k: usize) -> [f64; 3] {
        self.target[k]
    }
    /// Position error of sample `k` (m).
    pub fn error(&self, k: usize) -> f64 {
        self.error[k]
    }
    /// The tip frame's orientation `[w, x, y, z]` of sample `k` and its error (rad),
    /// when the path asks an orientation.
    pub fn orientation(&self, k: usize) -> Option<([f64; 4], f64)> {
        Some((*self.orientation.get(k)?, self.orientation_error[k]))
    }
    /// Whether sample `k` missed the error band within the round cap.
    pub fn flagged(&self, k: usize) -> bool {
        self.flagged[k]
    }
    /// The summary.
    pub fn summary(&self) -> &Summary {
        &self.summary
    }
    /// Warnings for the user (e.g. flagged samples).
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// Whether the motion can be run to its end, and if not, from when and why.
    pub fn execution(&self) -> &Execution {
        &self.execution
    }

    /// Sets the verdict on the motion.
    pub(crate) fn set_execution(&mut self, execution: Execution) {
        self.execution = execution;
    }

    /// The approach before the path, when the plan has one.
    pub fn approach(&self) -> Option<&ApproachSummary> {
        self.approach.as_ref()
    }

    /// Records the approach before the path.
    pub(crate) fn set_approach(&mut self, approach: Option<ApproachSummary>) {
        self.approach = approach;
    }

    /// Adds a warning for the user (e.g. from a layer that could not store the plan).
    pub fn add_warning(&mut self, warning: impl Into<String>) {
        self.warnings.push(warning.into());
    }

    /// Bytes this trajectory holds on the heap: what a bounded plan store counts.
    pub fn heap_bytes(&self) -> usize {
        use std::mem::size_of;
        (self.joints.capacity()
            + self.state_q.capacity()
            + self.state_v.capacity()
            + self.state_a.capacity())
            * size_of::<f64>()
            + self.velocity_limit.capacity() * size_of::<f64>()
            + self.error.capacity() * size_of::<f64>()
            + (self.position.capacity() + self.target.capacity()) * size_of::<[f64; 3]>()
            + self.flagged.capacity()
            + self.orientation.capacity() * size_of::<[f64; 4]>()
            + self.orientation_error.capacity() * size_of::<f64>()
            + (self.motion.positions.capacity() * size_of::<JointRange>())
            + (self.motion.acceleration.capacity() + self.motion.jerk.capacity()) * size_of::<f64>()
            + self.joint_units.capacity() * size_of::<Unit>()
            + self
                .joint_names
                .iter()
                .map(|n| n.capacity() + size_of::<String>())
                .sum::<usize>()
            + self
                .warnings
                .iter()
                .map(|w| w.capacity() + size_of::<String>())
                .sum::<usize>()
            + self.robot.capacity()
    }

    /// Whether every number in the trajectory is finite (the JSON writer must never see
    /// NaN or infinity, which serde_json would emit as `null`).
    pub fn is_finite(&self) -> bool {
        self.joints
            .iter()
            .chain(&self.state_q)
            .chain(&self.state_v)
            .chain(&self.state_a)
            .all(|v| v.is_finite())
            && self
                .error
                .iter()
                .chain(&self.orientation_error)
                .chain(self.orientation.iter().flatten())
                .all(|v| v.is_finite())
            && self.velocity_limit.iter().all(|v| v.is_finite())
            && self
                .position
                .iter()
                .chain(&self.target)
                .flatten()
                .all(|v| v.is_finite())
    }
}

impl SampleSource for Trajectory {
    fn available(&self) -> usize {
        self.len()
    }
    fn joints(&self, k: usize) -> &[f64] {
        Trajectory::joints(self, k)
    }
    fn velocity_limit(&self, k: usize) -> &[f64] {
        Trajectory::velocity_limit(self, k)
    }
}

#[cfg(test)]
impl Trajectory {
    /// A plan of one joint per value of each sample, the motion built through them,
    /// for tests of what reads plans: Ts `ts`, velocity limit `limit` throughout.
    pub(crate) fn of_joints(samples: &[Vec<f64>], ts: f64, limit: f64) -> Trajectory {
        use crate::motion::MotionBuilder;
        let dof = samples[0].len();
        let spec = MotionSpec {
            sample_interval: ts,
            samples: samples.len(),
            positions: vec![
                JointRange {
                    min: -5.0,
                    max: 5.0
                };
                dof
            ],
            acceleration: vec![10.0; dof],
            jerk: vec![5000.0; dof],
            stop: 0.05,
        };
        let mut t = Trajectory::with_capacity(
            Header {
                robot: "test".into(),
                joint_names: (1..=dof).map(|i| format!("J{i}")).collect(),
                joint_units: vec![Unit::Rad; dof],
                algorithm: Algorithm::Bas,
                seed: 0,
                sample_interval: ts,
                motion: spec.clone(),
            },
            samples.len(),
        );
        for q in samples {
            t.push(
                q,
                Vector3::zeros(),
                Vector3::zeros(),
                &vec![limit; dof],
                false,
            );
        }
        let mut motion = MotionBuilder::new(spec);
        motion.advance(&t);
        t.set_states(motion.into_states());
        t
    }

    /// Overwrites joint `i` of the motion's state at sample `k`: a fault, for tests of
    /// the last check.
    pub(crate) fn corrupt_state(&mut self, k: usize, i: usize, q: f64) {
        self.state_q[k * self.dof + i] = q;
    }
}
