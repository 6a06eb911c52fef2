//! The time loop of Algorithm 1: for each step k → k+1, the box that the position limits
//! and the velocity limit in force allow over one sample, a solver searching inside it,
//! and the accept rule (within the error band, or better than the previous sample).
//!
//! Unless the request turns `predict` off, each sample's search starts from the
//! constant-velocity prediction `θ_k + (θ_k − θ_{k−1})` (clamped into the box) when that
//! is closer to the target than `θ_k`. The paper starts from `θ_k`; starting from the
//! prediction leaves the searcher only the path's curvature to correct, which cuts the
//! evaluations per sample by about half and, because the search radius shrinks with the
//! error, keeps a position-only objective from letting the redundant joints wander.
//!
//! The box is `θ_k ± Ts·limit_i(t_k)·(1 − MARGIN)` intersected with the position limits.
//! The margin is a few parts per billion: it absorbs the rounding of `θ + s − θ`, so the
//! reported `|θ̇| / limit` is at most 1 exactly rather than 1 + 1 ulp.

use crate::solve::{Budget, Objective};
use crate::task::Task;
use crate::trajectory::{Counters, Header, Trajectory};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// Relative shrink of the velocity box, to keep rounding inside the limit.
const MARGIN: f64 = 4e-9;

/// Why a plan did not finish.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlanError {
    /// The caller raised the cancellation flag.
    Cancelled,
}

impl std::fmt::Display for PlanError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            PlanError::Cancelled => f.write_str("the plan was cancelled"),
        }
    }
}

impl std::error::Error for PlanError {}

/// Plans the whole task. Checks `cancel` before every sample and every solver round, so a
/// caller can stop a long plan within one round's work.
pub fn plan(task: &Task, cancel: &AtomicBool) -> Result<Trajectory, PlanError> {
    plan_with(task, cancel, |_, _| {})
}

/// [`plan`], calling `on_sample(joints, velocity_limit)` as soon as each sample is
/// accepted (sample 0 first), so that a stream can send setpoints while the plan runs.
pub fn plan_with(
    task: &Task,
    cancel: &AtomicBool,
    mut on_sample: impl FnMut(&[f64], &[f64]),
) -> Result<Trajectory, PlanError> {
    let started = Instant::now();
    let robot = &task.robot;
    let chain = robot.chain();
    let dof = robot.dof();
    let ts = task.sample_interval;
    let mut solver = task.solver.build(dof, task.seed);
    let mut traj = Trajectory::with_capacity(
        Header {
            robot: robot.id().to_owned(),
            joint_names: robot.joint_names(),
            joint_units: robot.joint_units(),
            algorithm: task.solver.algorithm(),
            seed: task.seed,
            sample_interval: ts,
            joint_limits: robot.joint_limits(),
        },
        task.samples,
    );
    let mut limit = vec![0.0; dof];
    let mut lower = vec![0.0; dof];
    let mut upper = vec![0.0; dof];
    let mut current = task.initial_joints.clone();
    let mut best = current.clone();
    let mut counters = Counters::default();

    let target0 = task.path.at(0, 0.0);
    task.velocity.limits_at(0.0, &mut limit);
    let mut position = chain.position(&current);
    traj.push(&current, position, target0, &limit, false);
    on_sample(&current, &limit);
    let mut previous_fitness = (target0 - position).norm_squared();
    let band2 = task.accept.error_band * task.accept.error_band;

    for k in 0..task.samples - 1 {
        if cancel.load(Ordering::Relaxed) {
            return Err(PlanError::Cancelled);
        }
        let t_k = task.time(k);
        let t_next = task.time(k + 1);
        task.velocity.limits_at(t_k, &mut limit);
        for i in 0..dof {
            let j = &robot.joints()[i];
            let reach = ts * limit[i] * (1.0 - MARGIN);
            lower[i] = (current[i] - reach).max(j.min);
            upper[i] = (current[i] + reach).min(j.max);
        }
        let target = task.path.at(k + 1, t_next);
        let mut objective = Objective::new(chain, target, &lower, &upper, task.workspace.as_ref());
        let mut fitness = objective.fitness(&current);
        if task.predict && k > 0 {
            // Constant-velocity prediction from the last step, clamped into the box.
            let prev = traj.joints(k - 1);
            for i in 0..dof {
                best[i] = (2.0 * current[i] - prev[i]).clamp(lower[i], upper[i]);
            }
            let f = objective.fitness(&best);
            if f < fitness {
                fitness = f;
                current.copy_from_slice(&best);
            }
        }
        let mut accepted = false;
        let sample_started = Instant::now();
        for attempt in 0..task.accept.max_rounds {
            // Also between rounds: one sample of a large population can take seconds.
            if attempt > 0 && cancel.load(Ordering::Relaxed) {
                return Err(PlanError::Cancelled);
            }
            counters.rounds += 1;
            let f = solver.round(&mut objective, &current, fitness, &mut best, attempt);
            let improved = f < fitness;
            current.copy_from_slice(&best);
            fitness = f;
            let done = match task.accept.budget {
                None => fitness <= band2 || fitness < previous_fitness,
                Some(Budget::Evaluations(n)) => objective.evaluations() >= n,
                Some(Budget::Time(t)) => sample_started.elapsed() >= t,
            };
            if done {
                accepted = task.accept.budget.is_none() || fitness <= band2;
                break;
            }
            if !improved && solver.is_deterministic() {
                accepted = task.accept.budget.is_some() && fitness <= band2;
                break;
            }
        }
        counters.fk_evaluations += objective.evaluations();
        position = chain.position(&current);
        traj.push(&current, position, target, &limit, !accepted);
        on_sample(&current, &limit);
        previous_fitness = fitness;
    }
    counters.solve_ms = started.elapsed().as_secs_f64() * 1e3;
    traj.finish(task.steady_state_from, counters);
    Ok(traj)
}
