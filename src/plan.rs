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
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum PlanError {
    /// The caller raised the cancellation flag.
    #[error("the plan was cancelled")]
    Cancelled,
}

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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Limits, PlanRequest, RobotLibrary};
    use serde_json::json;

    fn task(solver: serde_json::Value) -> Task {
        let request = json!({
            "robot": "kuka-iiwa7-r800",
            "path": {"type": "line", "from": [0.4, 0.3, 1.0], "to": [0.38, 0.3, 0.98]},
            "duration": 1.0, "sample_interval": 0.1,
            "velocity_limit": {"h": 0.5, "w": 0.1, "omega": 2.0},
            "initial_joints": [0.355061, 0.230889, 0.338905, -0.594836, 0.319487, 0.830641, 0.0],
            "solver": solver
        });
        PlanRequest::from_value(&request)
            .expect("request")
            .validate(
                &RobotLibrary::built_in().expect("robots"),
                &Limits::default(),
            )
            .expect("task")
    }

    #[test]
    fn sample_zero_is_the_start_and_every_step_stays_in_its_box() {
        let t = task(json!({"seed": 3}));
        let mut seen = Vec::new();
        let traj = plan_with(&t, &AtomicBool::new(false), |q, limit| {
            seen.push((q.to_vec(), limit.to_vec()));
        })
        .expect("plan");
        assert_eq!(traj.len(), 11);
        assert_eq!(seen.len(), 11, "every accepted sample is reported");
        assert_eq!(traj.joints(0), t.initial_joints.as_slice());
        for (k, (joints, limits)) in seen.iter().enumerate().skip(1) {
            let phi = 0.5 + 0.1 * (2.0 * t.time(k - 1)).sin();
            for (i, j) in t.robot.joints().iter().enumerate() {
                let step = (traj.joints(k)[i] - traj.joints(k - 1)[i]).abs();
                let limit = j.max_speed.map_or(phi, |c| phi.min(c));
                assert!(step <= 0.1 * limit, "step {k} joint {i}: {step}");
                assert_eq!(limits[i], traj.velocity_limit(k)[i]);
            }
            assert_eq!(joints, traj.joints(k));
        }
    }

    #[test]
    fn a_raised_flag_stops_the_plan_before_the_first_step() {
        let t = task(json!({"algorithm": "dls"}));
        assert_eq!(
            plan(&t, &AtomicBool::new(true)).err(),
            Some(PlanError::Cancelled)
        );
    }

    #[test]
    fn a_deterministic_solver_stops_retrying_a_sample_that_does_not_improve() {
        // DLS after a target running away out of reach: every sample is worse than the
        // one before, so none is accepted; each stops after its first round that does not
        // improve instead of spending the round cap.
        let mut t = task(json!({"algorithm": "dls", "max_rounds": 50}));
        let away = (0..11).map(|k| nalgebra::Vector3::new(5.0 + k as f64, 0.0, 0.0));
        t.path = crate::task::Path::Samples(away.collect());
        let traj = plan(&t, &AtomicBool::new(false)).expect("plan");
        assert!(
            traj.summary().rounds <= 10 * 2,
            "{} rounds",
            traj.summary().rounds
        );
        assert_eq!(traj.summary().flagged_samples, 10);
    }
}
