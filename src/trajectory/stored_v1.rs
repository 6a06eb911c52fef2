//! Format 1 of the plan store, as the build before pose targets wrote it (no orientation
//! columns, no limit margin or joint travel in the summary). Plans stored by that build
//! stay readable after an upgrade: they decode into this layout and become trajectories
//! without an orientation, their new summary figures computed from their joints.

use super::{SteadyState, Summary, Trajectory};
use crate::motion::MotionSpec;
use crate::robot::Unit;
use crate::solve::Algorithm;
use serde::Deserialize;

/// [`Trajectory`]'s fields in format 1, in their order.
#[derive(Deserialize)]
pub(super) struct TrajectoryV1 {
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
    summary: SummaryV1,
    warnings: Vec<String>,
}

/// [`Summary`]'s fields in format 1, in their order.
#[derive(Deserialize)]
struct SummaryV1 {
    max_error: f64,
    mean_error: f64,
    steady_state: SteadyState,
    max_velocity_ratio: f64,
    velocity_violations: u64,
    max_joint_step: f64,
    rms_joint_acceleration: f64,
    max_acceleration_ratio: f64,
    max_jerk_ratio: f64,
    path_deviation: f64,
    error_band: f64,
    flagged_samples: u64,
    samples_within_band: u64,
    rounds: u64,
    fk_evaluations: u64,
    solve_ms: f64,
    motion_ms: f64,
}

impl From<TrajectoryV1> for Trajectory {
    fn from(v: TrajectoryV1) -> Self {
        let s = v.summary;
        let mut t = Trajectory {
            robot: v.robot,
            joint_names: v.joint_names,
            joint_units: v.joint_units,
            algorithm: v.algorithm,
            seed: v.seed,
            sample_interval: v.sample_interval,
            dof: v.dof,
            motion: v.motion,
            joints: v.joints,
            state_q: v.state_q,
            state_v: v.state_v,
            state_a: v.state_a,
            position: v.position,
            target: v.target,
            error: v.error,
            velocity_limit: v.velocity_limit,
            flagged: v.flagged,
            orientation: Vec::new(),
            orientation_error: Vec::new(),
            orientation_band: None,
            summary: Summary {
                max_error: s.max_error,
                mean_error: s.mean_error,
                steady_state: s.steady_state,
                max_velocity_ratio: s.max_velocity_ratio,
                velocity_violations: s.velocity_violations,
                max_joint_step: s.max_joint_step,
                rms_joint_acceleration: s.rms_joint_acceleration,
                max_acceleration_ratio: s.max_acceleration_ratio,
                max_jerk_ratio: s.max_jerk_ratio,
                path_deviation: s.path_deviation,
                error_band: s.error_band,
                flagged_samples: s.flagged_samples,
                samples_within_band: s.samples_within_band,
                orientation: None,
                min_limit_margin: None,
                joint_travel: Vec::new(),
                total_joint_travel: 0.0,
                rounds: s.rounds,
                fk_evaluations: s.fk_evaluations,
                solve_ms: s.solve_ms,
                motion_ms: s.motion_ms,
            },
            warnings: v.warnings,
            execution: super::Execution::EXECUTABLE,
            approach: None,
        };
        t.summary.min_limit_margin = t.min_limit_margin();
        t.summary.joint_travel = t.joint_travel();
        t.summary.total_joint_travel = t.summary.joint_travel.iter().sum();
        t
    }
}
