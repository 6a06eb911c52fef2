//! What is asked: a robot, a desired path `p_d(t)` sampled every `Ts` over `T`, a
//! velocity-limit profile φ(t), an optional workspace box, a start configuration and a
//! solver. [`PlanRequest::validate`] is the one place where input is checked; a [`Task`]
//! cannot hold a bad value, so the planner never re-checks and never panics on input.
//!
//! Each concern validates in its own file: `timing.rs` (T, Ts, samples), `path.rs`,
//! `velocity.rs`; the solver's settings validate in [`crate::solve`], each algorithm's in
//! its own file. This file ties them together.

mod approach;
mod dynamics;
mod feasibility;
mod orientation;
mod path;
mod request;
mod timing;
mod velocity;

pub use dynamics::Dynamics;
pub(crate) use dynamics::{ACCELERATION_SHARE, JERK_SHARE};
pub use orientation::Orientation;
pub use path::{MAX_COORDINATE_M, Path};
pub use request::{
    ApproachRequest, CircleRequest, LimitScaleRequest, LineRequest, OrientationKind,
    OrientationRequest, PathRequest, PlanRequest, PolylineRequest, RobotRef, SamplesRequest, Scale,
    TimingRequest, VelocityLimitRequest, WorkspaceRequest,
};
pub use timing::TimeLaw;
pub use velocity::VelocityProfile;

use crate::motion::{MotionSpec, stop_duration};
use crate::robot::{Robot, RobotLibrary};
use crate::solve::{AcceptRule, Budget, Redundancy, SolverSettings, Workspace};
use crate::validation::{Documented, Limits, Problems, ValidationError};
use nalgebra::{UnitQuaternion, Vector3};
use rand::Rng as _;
use std::sync::Arc;

/// Seeds drawn when the request has none stay below 2^53, so a JavaScript client can
/// echo them back exactly.
const MAX_DRAWN_SEED: u64 = (1 << 53) - 1;

/// A validated planning task.
#[derive(Debug, Clone)]
pub struct Task {
    pub(crate) robot: Arc<Robot>,
    pub(crate) path: Path,
    pub(crate) sample_interval: f64,
    pub(crate) samples: usize,
    pub(crate) velocity: VelocityProfile,
    pub(crate) workspace: Option<Workspace>,
    pub(crate) initial_joints: Vec<f64>,
    pub(crate) steady_state_from: f64,
    pub(crate) solver: SolverSettings,
    pub(crate) accept: AcceptRule,
    pub(crate) predict: bool,
    pub(crate) seed: u64,
    pub(crate) law: TimeLaw,
    pub(crate) dynamics: Dynamics,
    pub(crate) orientation: Option<Orientation>,
    pub(crate) redundancy: Option<Redundancy>,
    /// What the request's values suggest the user check (a likely slip of units).
    pub(crate) warnings: Vec<String>,
    /// The move to the path's first pose before the path, when the request asks one.
    /// Its samples come first; the path's sample `k` is the plan's `k + n`.
    pub(crate) approach: Option<approach::Approach>,
}

impl Task {
    /// The robot.
    pub fn robot(&self) -> &Arc<Robot> {
        &self.robot
    }
    /// Number of samples, `T/Ts + 1`.
    pub fn samples(&self) -> usize {
        self.samples
    }
    /// Sample interval Ts (s).
    pub fn sample_interval(&self) -> f64 {
        self.sample_interval
    }
    /// The seed in use (given or drawn).
    pub fn seed(&self) -> u64 {
        self.seed
    }
    /// The algorithm.
    pub fn algorithm(&self) -> crate::solve::Algorithm {
        self.solver.algorithm()
    }
    /// Time of sample `k` (s).
    pub fn time(&self, k: usize) -> f64 {
        k as f64 * self.sample_interval
    }
    /// The error band (m).
    pub fn error_band(&self) -> f64 {
        self.accept.error_band
    }
    /// The time law of the path's progress.
    pub fn law(&self) -> TimeLaw {
        self.law
    }
    /// T (s).
    pub fn duration(&self) -> f64 {
        self.time(self.samples - 1)
    }

    /// The target of sample `k`: the path at the time law's progress at `t_k` (the
    /// approach's own tip on its samples).
    pub fn target(&self, k: usize) -> Vector3<f64> {
        if let Some(tip) = self.approach.as_ref().and_then(|a| a.tip(k)) {
            return tip;
        }
        let (k, t) = self.on_path(k);
        match self.law {
            // The paper's own path time, sample by sample.
            TimeLaw::Constant => self.path.at(k, t),
            law => self.path.at_progress(law.progress(t), self.sample_interval),
        }
    }

    /// The orientation target of sample `k`, when the path asks one, at the same
    /// progress as [`Task::target`].
    pub fn target_orientation(&self, k: usize) -> Option<UnitQuaternion<f64>> {
        let o = self.orientation.as_ref()?;
        if let Some(frame) = self.approach.as_ref().and_then(|a| a.frame(k)) {
            return Some(frame);
        }
        let (k, t) = self.on_path(k);
        Some(match self.law {
            TimeLaw::Constant => o.at(k, t),
            law => o.at_progress(law.progress(t), self.sample_interval),
        })
    }

    /// The joints of plan sample `k` when the approach sets them (its samples and the
    /// path's first, the approach's end), written into `out`.
    pub(crate) fn approach_joints(&self, k: usize, out: &mut [f64]) -> bool {
        match &self.approach {
            Some(a) if k <= a.samples() => {
                a.joints_at(self.time(k), out);
                true
            }
            _ => false,
        }
    }

    /// When the path starts (s): the approach's duration, 0 without one.
    pub fn path_start(&self) -> f64 {
        self.approach.as_ref().map_or(0.0, |a| a.duration())
    }

    /// The approach's duration (s) and its samples, when the plan has one.
    pub(crate) fn approach(&self) -> Option<(f64, usize)> {
        self.approach.as_ref().map(|a| (a.duration(), a.samples()))
    }

    /// Plan sample `k` as the path's own sample and time.
    fn on_path(&self, k: usize) -> (usize, f64) {
        let k = k - self.approach.as_ref().map_or(0, |a| a.samples());
        (k, k as f64 * self.sample_interval)
    }

    /// The share of the path's full speed over the step from sample `k` to `k + 1`
    /// (0 on the approach).
    pub(crate) fn speed_share(&self, k: usize) -> f64 {
        let start = self.path_start();
        let path_time = |k| (self.time(k) - start).max(0.0);
        self.law.speed_share(path_time(k), path_time(k + 1))
    }

    /// The orientation asked of the path, if any.
    pub fn orientation(&self) -> Option<&Orientation> {
        self.orientation.as_ref()
    }

    /// The orientation band (rad).
    pub fn orientation_band(&self) -> f64 {
        self.accept.orientation_band
    }

    /// The target at any time `t` (held at the end after T), for measuring the motion
    /// between samples: on the approach, where its move puts the tool.
    pub fn target_at(&self, t: f64) -> Vector3<f64> {
        match self.approach.as_ref().filter(|a| t < a.duration()) {
            Some(a) => {
                let mut q = [0.0; crate::kinematics::MAX_JOINTS];
                let q = &mut q[..self.robot.dof()];
                a.joints_at(t, q);
                self.robot.chain().position(q)
            }
            None => self
                .path
                .at_progress(self.progress_at(t), self.sample_interval),
        }
    }

    /// [`Task::target_at`] at two times, as [`Path::at_progress_pair`] gives them.
    pub fn targets_at(&self, t: [f64; 2]) -> [Vector3<f64>; 2] {
        if t[0] < self.path_start() {
            return t.map(|t| self.target_at(t));
        }
        self.path
            .at_progress_pair(t.map(|t| self.progress_at(t)), self.sample_interval)
    }

    /// The path time at any time `t`, held at the path's ends outside it.
    fn progress_at(&self, t: f64) -> f64 {
        let start = self.path_start();
        self.law
            .progress((t - start).clamp(0.0, self.duration() - start))
    }

    /// What the executable motion of this task is held to.
    pub fn motion_spec(&self) -> MotionSpec {
        let d = &self.dynamics;
        MotionSpec {
            sample_interval: self.sample_interval,
            samples: self.samples,
            positions: self.robot.joint_limits(),
            acceleration: d.acceleration.clone(),
            jerk: d.jerk.clone(),
            stop: stop_duration(&self.velocity.highest(), &d.acceleration, &d.jerk),
        }
    }

    /// The same task with another seed (for repeated runs).
    pub fn with_seed(&self, seed: u64) -> Task {
        Task {
            seed,
            ..self.clone()
        }
    }

    /// The same task spending `budget` at every sample instead of stopping at the error
    /// band, with the round cap raised to `max_rounds` (for equal-budget comparisons).
    pub(crate) fn with_budget(&self, budget: Budget, max_rounds: u32) -> Task {
        let mut t = self.clone();
        t.accept.budget = Some(budget);
        t.accept.max_rounds = max_rounds;
        t
    }

    /// The same task accepting samples within `band` (m) instead of its own band.
    pub(crate) fn with_band(&self, band: f64) -> Task {
        let mut t = self.clone();
        t.accept.error_band = band;
        t.solver.set_band(band);
        t
    }

    /// The same task with its solver settings edited.
    pub(crate) fn with_solver(&self, edit: impl FnOnce(&mut SolverSettings)) -> Task {
        let mut t = self.clone();
        edit(&mut t.solver);
        t
    }
}

/// The documented bounds of every request field validation checks against a constant,
/// for the OpenAPI document.
pub fn documented_bounds(limits: &Limits) -> Vec<Documented> {
    let mut out = Vec::new();
    out.extend(timing::documented());
    out.extend(path::documented());
    out.extend(orientation::documented());
    out.extend(velocity::documented());
    out.extend(crate::solve::documented(limits));
    out.extend(crate::robot::documented());
    out
}

/// An inline robot, or its problems recorded under `/robot`.
fn inline_robot(p: &mut Problems, robot: Result<Robot, ValidationError>) -> Option<Arc<Robot>> {
    robot.map(Arc::new).map_err(|e| p.absorb("/robot", e)).ok()
}

impl PlanRequest {
    /// Checks every field and builds the task, or lists every problem found.
    pub fn validate(
        &self,
        library: &RobotLibrary,
        limits: &Limits,
    ) -> Result<Task, ValidationError> {
        let mut p = Problems::default();
        let robot = match &self.robot {
            RobotRef::Id(id) => library.get(id).or_else(|| {
                p.push(
                    "/robot",
                    format!("unknown robot '{id}'; known: {}", library.ids().join(", ")),
                );
                None
            }),
            RobotRef::Inline(desc) => inline_robot(&mut p, desc.validate()),
            RobotRef::Urdf(urdf) => inline_robot(&mut p, urdf.validate()),
        };
        let timing = timing::validate_timing(&mut p, self.duration, self.sample_interval, limits);
        let path = path::validate_path(&mut p, &self.path, timing);
        let accept_and_solver = self.solver.validate(&mut p, limits);
        let steady = timing::validate_steady_state_from(&mut p, self.steady_state_from, timing);
        let workspace = self
            .workspace
            .as_ref()
            .and_then(|w| validate_workspace(&mut p, w));
        let velocity = velocity::validate_velocity(&mut p, &self.velocity_limit, robot.as_deref());
        let law = timing::validate_law(&mut p, self.timing.as_ref(), &self.path, timing);
        let dynamics = dynamics::validate_dynamics(
            &mut p,
            self.acceleration_limit.as_ref(),
            self.jerk_limit.as_ref(),
            robot.as_deref(),
        );
        if let (Some(r), Some(_), Some(d)) = (&robot, &velocity, &dynamics) {
            dynamics::check_rate(&mut p, &self.velocity_limit, r, d);
        }
        let initial = robot
            .as_ref()
            .and_then(|r| validate_initial(&mut p, self.initial_joints.as_deref(), r));
        if let (Some(r), Some(q), Some(ws)) = (&robot, &initial, &workspace) {
            let pos = r.chain().position(q);
            if !ws.contains(&pos) {
                p.push(
                    if self.initial_joints.is_some() { "/initial_joints" } else { "/workspace" },
                    format!(
                        "the start configuration puts the end-effector at [{:.4}, {:.4}, {:.4}] m, outside the workspace",
                        pos.x, pos.y, pos.z
                    ),
                );
            }
        }
        let context = match (&robot, &initial, &accept_and_solver, &law) {
            (Some(r), Some(q), Some((accept, _)), Some(law)) => Some(orientation::Context {
                robot: r,
                start: q,
                orientation_band: accept.orientation_band,
                // An approach brings the tool to the path's start however it starts.
                rest_to_rest: law.is_rest_to_rest() && self.approach.is_none(),
            }),
            _ => None,
        };
        let orientation = orientation::validate_orientation(&mut p, &self.path, context);
        let redundancy = self
            .redundancy
            .as_ref()
            .and_then(|req| req.validate(&mut p, robot.as_deref()));
        let complete = (
            robot,
            timing,
            path,
            accept_and_solver,
            steady,
            velocity,
            initial,
            law,
            dynamics,
        );
        let (
            Some(robot),
            Some(timing),
            Some(path),
            Some((accept, solver)),
            Some(steady),
            Some(velocity),
            Some(initial_joints),
            Some(law),
            Some(dynamics),
        ) = complete
        else {
            // Every `None` above recorded its reason.
            return Err(p
                .finish()
                .err()
                .unwrap_or_else(|| ValidationError::one("", "invalid request")));
        };
        p.finish()?;
        let common = &self.solver.common;
        let seed = common
            .seed
            .unwrap_or_else(|| rand::rng().random_range(0..=MAX_DRAWN_SEED));
        let mut task = Task {
            robot,
            path,
            sample_interval: timing.sample_interval,
            samples: timing.samples,
            velocity,
            workspace,
            initial_joints,
            steady_state_from: steady,
            solver,
            accept,
            predict: common.predict.unwrap_or(true),
            seed,
            law,
            dynamics,
            orientation,
            redundancy,
            warnings: Vec::new(),
            approach: None,
        };
        // What needs the whole task is checked once every field is valid.
        let mut p = Problems::default();
        let start_given = self.initial_joints.is_some();
        feasibility::check(&mut p, &task, start_given, self.approach.is_some());
        p.finish()?;
        if let Some(req) = &self.approach {
            let mut p = Problems::default();
            let approach = approach::prepare(&mut p, &task, req.duration, limits);
            p.finish()?;
            if let Some(a) = &approach {
                task.samples += a.samples();
                task.steady_state_from += a.duration();
            }
            task.approach = approach;
        }
        task.warnings = feasibility::unit_warnings(&task);
        Ok(task)
    }
}

/// The workspace box: finite corners, `min < max` on every axis.
fn validate_workspace(p: &mut Problems, w: &WorkspaceRequest) -> Option<Workspace> {
    let lo = p.point("/workspace/min", w.min, MAX_COORDINATE_M)?;
    let hi = p.point("/workspace/max", w.max, MAX_COORDINATE_M)?;
    for i in 0..3 {
        if lo[i] >= hi[i] {
            p.push(
                format!("/workspace/max/{i}"),
                format!("must be greater than /workspace/min/{i} ({})", lo[i]),
            );
        }
    }
    Some(Workspace::new(Vector3::from(lo), Vector3::from(hi)))
}

/// The start configuration: the request's (one value per joint, inside the position
/// limits) or the robot's home.
fn validate_initial(p: &mut Problems, q: Option<&[f64]>, robot: &Robot) -> Option<Vec<f64>> {
    let Some(q) = q else {
        return Some(robot.home().to_vec());
    };
    if q.len() != robot.dof() {
        p.push(
            "/initial_joints",
            format!(
                "must hold one angle per joint of '{}' ({}), got {}",
                robot.id(),
                robot.dof(),
                q.len()
            ),
        );
        return None;
    }
    let mut ok = true;
    for (i, (v, j)) in q.iter().zip(robot.joints()).enumerate() {
        ok &= p
            .number(&format!("/initial_joints/{i}"), *v, j.min, j.max)
            .is_some();
    }
    ok.then(|| q.to_vec())
}
