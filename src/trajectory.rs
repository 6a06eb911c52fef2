//! The planner's output and its summary: the contract that the CLI, the HTTP API and the
//! streams all reuse.
//!
//! Samples are stored column-wise (one flat vector per quantity) rather than as a vector
//! of per-sample structs: a 7-joint sample costs about 230 bytes and no allocation of
//! its own, so a 100,000-sample plan stays near 23 MB. Velocities are derived from
//! consecutive joint vectors, exactly as they are defined: `(θ_k − θ_{k−1}) / Ts`.

use nalgebra::Vector3;
use serde::ser::{SerializeSeq, SerializeStruct};
use serde::{Serialize, Serializer};

/// A planned joint trajectory.
#[derive(Debug, Clone)]
pub struct Trajectory {
    robot: String,
    joint_names: Vec<String>,
    joint_units: Vec<&'static str>,
    algorithm: &'static str,
    seed: u64,
    sample_interval: f64,
    dof: usize,
    joint_limits: Vec<[f64; 2]>,
    joints: Vec<f64>,
    position: Vec<[f64; 3]>,
    target: Vec<[f64; 3]>,
    error: Vec<f64>,
    velocity_limit: Vec<f64>,
    flagged: Vec<bool>,
    summary: Summary,
    warnings: Vec<String>,
}

/// Figures of merit over a whole trajectory.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
#[cfg_attr(feature = "server", derive(utoipa::ToSchema))]
pub struct Summary {
    /// Largest position error over all samples, sample 0 included (m).
    pub max_error: f64,
    /// Mean position error over all samples (m).
    pub mean_error: f64,
    /// Error statistics over the steady-state window.
    pub steady_state: SteadyState,
    /// Largest `|θ̇_i| / limit_i` over all steps and joints; never above 1.
    pub max_velocity_ratio: f64,
    /// Steps × joints whose velocity exceeds the limit in force; always 0.
    pub velocity_violations: u64,
    /// Largest single-sample joint move (rad; m for a prismatic joint).
    pub max_joint_step: f64,
    /// RMS of `(θ̇_k − θ̇_{k−1}) / Ts` over consecutive planned steps and all joints
    /// (rad/s², m/s² for a prismatic joint); the start from rest is not counted.
    pub rms_joint_acceleration: f64,
    /// Samples where the error band could not be met within the round cap.
    pub flagged_samples: u64,
    /// Solver rounds over all samples.
    pub rounds: u64,
    /// Forward-kinematics evaluations over all samples (a Jacobian counts as one).
    pub fk_evaluations: u64,
    /// Wall time of the solve (ms): the one field that differs between identical runs.
    pub solve_ms: f64,
}

/// Error statistics from `from_t` to the end.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
#[cfg_attr(feature = "server", derive(utoipa::ToSchema))]
pub struct SteadyState {
    /// Start of the window (s).
    pub from_t: f64,
    /// Samples in the window.
    pub samples: u64,
    /// Largest position error in the window (m).
    pub max_error: f64,
    /// Mean of `|p_d − p|` per axis X, Y, Z (m).
    pub mean_abs_xyz: [f64; 3],
    /// Standard deviation of `p_d − p` per axis X, Y, Z (m).
    pub std_xyz: [f64; 3],
}

/// What the plan loop knows when it starts.
#[derive(Debug, Clone)]
pub(crate) struct Header {
    pub robot: String,
    pub joint_names: Vec<String>,
    /// Unit of each joint's positions (`rad` or `m`).
    pub joint_units: Vec<&'static str>,
    pub algorithm: &'static str,
    pub seed: u64,
    pub sample_interval: f64,
    /// Position limits `[min, max]` per joint (rad), kept so that a stream of the stored
    /// plan can check every setpoint against the robot it was planned for.
    pub joint_limits: Vec<[f64; 2]>,
}

/// Totals the plan loop keeps while it runs.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Counters {
    pub rounds: u64,
    pub fk_evaluations: u64,
    pub solve_ms: f64,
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
            joint_limits: h.joint_limits,
            joints: Vec::with_capacity(samples * dof),
            position: Vec::with_capacity(samples),
            target: Vec::with_capacity(samples),
            error: Vec::with_capacity(samples),
            velocity_limit: Vec::with_capacity(samples * dof),
            flagged: Vec::with_capacity(samples),
            summary: Summary::default(),
            warnings: Vec::new(),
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
    /// Algorithm name.
    pub fn algorithm(&self) -> &'static str {
        self.algorithm
    }
    /// Sample interval Ts (s).
    pub fn sample_interval(&self) -> f64 {
        self.sample_interval
    }
    /// Unit of each joint's positions (`rad` or `m`).
    pub fn joint_units(&self) -> &[&'static str] {
        &self.joint_units
    }
    /// Position limits `[min, max]` per joint (rad or m) of the robot the plan is for.
    pub fn joint_limits(&self) -> &[[f64; 2]] {
        &self.joint_limits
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

    /// Computes the summary and warnings once every sample is in.
    pub(crate) fn finish(&mut self, steady_from: f64, c: Counters) {
        let n = self.len();
        let ts = self.sample_interval;
        let mut s = Summary {
            rounds: c.rounds,
            fk_evaluations: c.fk_evaluations,
            solve_ms: c.solve_ms,
            ..Summary::default()
        };
        s.max_error = self.error.iter().copied().fold(0.0, f64::max);
        s.mean_error = self.error.iter().sum::<f64>() / n.max(1) as f64;
        let (mut acc2, mut acc_n) = (0.0, 0u64);
        for k in 1..n {
            for i in 0..self.dof {
                let v = self.velocity(k, i);
                let ratio = v.abs() / self.velocity_limit(k)[i];
                s.max_velocity_ratio = s.max_velocity_ratio.max(ratio);
                s.velocity_violations += u64::from(ratio > 1.0);
                s.max_joint_step = s.max_joint_step.max((v * ts).abs());
                if k >= 2 {
                    let a = (v - self.velocity(k - 1, i)) / ts;
                    acc2 += a * a;
                    acc_n += 1;
                }
            }
        }
        s.rms_joint_acceleration = if acc_n > 0 {
            (acc2 / acc_n as f64).sqrt()
        } else {
            0.0
        };
        s.flagged_samples = self.flagged.iter().filter(|&&f| f).count() as u64;
        s.steady_state = self.steady_state(steady_from);
        if s.flagged_samples > 0 {
            let first = self.flagged.iter().position(|&f| f).unwrap_or(0);
            self.warnings.push(format!(
                "{} of {} samples could not reach the error band within the velocity limits and round cap \
                 (first at t = {} s); their best reachable joints were taken, no limit was broken",
                s.flagged_samples,
                n,
                self.t(first)
            ));
        }
        self.summary = s;
    }

    fn steady_state(&self, from_t: f64) -> SteadyState {
        let first = ((from_t / self.sample_interval) - 1e-9).ceil().max(0.0) as usize;
        let window = first.min(self.len())..self.len();
        let m = window.len();
        let mut st = SteadyState {
            from_t,
            samples: m as u64,
            ..SteadyState::default()
        };
        if m == 0 {
            return st;
        }
        let mut mean = [0.0; 3];
        for k in window.clone() {
            st.max_error = st.max_error.max(self.error[k]);
            for (ax, mean_ax) in mean.iter_mut().enumerate() {
                let d = self.target[k][ax] - self.position[k][ax];
                st.mean_abs_xyz[ax] += d.abs();
                *mean_ax += d;
            }
        }
        for (abs_ax, mean_ax) in st.mean_abs_xyz.iter_mut().zip(mean.iter_mut()) {
            *abs_ax /= m as f64;
            *mean_ax /= m as f64;
        }
        for k in window {
            for (ax, mean_ax) in mean.iter().enumerate() {
                let d = self.target[k][ax] - self.position[k][ax] - mean_ax;
                st.std_xyz[ax] += d * d;
            }
        }
        for v in &mut st.std_xyz {
            *v = (*v / m as f64).sqrt();
        }
        st
    }

    /// Adds a warning for the user (e.g. from a layer that could not store the plan).
    pub fn add_warning(&mut self, warning: impl Into<String>) {
        self.warnings.push(warning.into());
    }

    /// Bytes this trajectory holds on the heap: what a bounded plan store counts.
    pub fn heap_bytes(&self) -> usize {
        use std::mem::size_of;
        self.joints.capacity() * size_of::<f64>()
            + self.velocity_limit.capacity() * size_of::<f64>()
            + self.error.capacity() * size_of::<f64>()
            + (self.position.capacity() + self.target.capacity()) * size_of::<[f64; 3]>()
            + self.flagged.capacity()
            + self.joint_limits.capacity() * size_of::<[f64; 2]>()
            + self.joint_units.capacity() * size_of::<&str>()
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

    /// Writes the plan as CSV for spreadsheets and MATLAB: a header row
    /// `t,q1..qn,x,y,z,error`, then one row per sample (s, rad, m). Numbers are written
    /// in Rust's shortest round-trip form, so reading them back gives the same values.
    pub fn write_csv<W: std::io::Write>(&self, mut out: W) -> std::io::Result<()> {
        out.write_all(b"t")?;
        for i in 1..=self.dof {
            write!(out, ",q{i}")?;
        }
        out.write_all(b",x,y,z,error\n")?;
        for k in 0..self.len() {
            write!(out, "{}", self.t(k))?;
            for q in self.joints(k) {
                write!(out, ",{q}")?;
            }
            let [x, y, z] = self.position[k];
            writeln!(out, ",{x},{y},{z},{}", self.error[k])?;
        }
        Ok(())
    }

    /// Whether every number in the trajectory is finite (the JSON writer must never see
    /// NaN or infinity, which serde_json would emit as `null`).
    pub fn is_finite(&self) -> bool {
        self.joints.iter().all(|v| v.is_finite())
            && self.error.iter().all(|v| v.is_finite())
            && self.velocity_limit.iter().all(|v| v.is_finite())
            && self
                .position
                .iter()
                .chain(&self.target)
                .flatten()
                .all(|v| v.is_finite())
    }
}

/// Serialises sample `k` of a trajectory without copying it.
struct SampleView<'a> {
    tr: &'a Trajectory,
    k: usize,
}

/// Serialises the velocities of one sample, computed on the fly.
struct VelocitiesView<'a> {
    tr: &'a Trajectory,
    k: usize,
}

impl Serialize for VelocitiesView<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut seq = s.serialize_seq(Some(self.tr.dof))?;
        for i in 0..self.tr.dof {
            seq.serialize_element(&self.tr.velocity(self.k, i))?;
        }
        seq.end()
    }
}

impl Serialize for SampleView<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let (tr, k) = (self.tr, self.k);
        let mut st = s.serialize_struct("Sample", 8)?;
        st.serialize_field("t", &tr.t(k))?;
        st.serialize_field("joints", tr.joints(k))?;
        st.serialize_field("velocities", &VelocitiesView { tr, k })?;
        st.serialize_field("position", &tr.position[k])?;
        st.serialize_field("target", &tr.target[k])?;
        st.serialize_field("error", &tr.error[k])?;
        st.serialize_field("velocity_limit", tr.velocity_limit(k))?;
        st.serialize_field("flagged", &tr.flagged[k])?;
        st.end()
    }
}

/// All samples, in order.
struct SamplesView<'a>(&'a Trajectory);

impl Serialize for SamplesView<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut seq = s.serialize_seq(Some(self.0.len()))?;
        for k in 0..self.0.len() {
            seq.serialize_element(&SampleView { tr: self.0, k })?;
        }
        seq.end()
    }
}

impl Serialize for Trajectory {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut st = s.serialize_struct("Trajectory", 9)?;
        st.serialize_field("robot", &self.robot)?;
        st.serialize_field("joint_names", &self.joint_names)?;
        st.serialize_field("joint_units", &self.joint_units)?;
        st.serialize_field("algorithm", self.algorithm)?;
        st.serialize_field("seed", &self.seed)?;
        st.serialize_field("sample_interval", &self.sample_interval)?;
        st.serialize_field("samples", &SamplesView(self))?;
        st.serialize_field("summary", &self.summary)?;
        st.serialize_field("warnings", &self.warnings)?;
        st.end()
    }
}
