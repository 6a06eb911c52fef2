//! The time loop of Algorithm 1: for each step k → k+1, the box that the limits allow
//! over one sample (`sample_box.rs`: the paper's velocity box; for a rest-to-rest plan
//! also acceleration, jerk and braking room), a solver searching inside it under the
//! accept rule (`search.rs`). Alongside, the executable motion through the samples is
//! built piece by piece ([`crate::motion`]) and measured (`figures.rs`).
//!
//! Under the paper's constant law the loop is the paper's: its box, uniform search
//! directions, every sample searched. A rest-to-rest plan, whose samples a controller
//! must be able to follow at any sample interval, searches only the joint directions
//! that move the end effector (`crate::solve` task directions) and starts each sample
//! from its smooth prediction, aiming well inside the bands (`search.rs`).

mod figures;
mod sample_box;
mod search;

use crate::kinematics::OrientationGoal;
use crate::motion::MotionBuilder;
use crate::solve::Objective;
use crate::task::Task;
use crate::trajectory::{ApproachSummary, Counters, Execution, Header, Trajectory};
use nalgebra::{Rotation3, UnitQuaternion, Vector3};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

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

/// Samples between two advances of the plan's executable motion: often enough to keep
/// what it reads in cache, seldom enough that reading the clock to time it apart from
/// the solve costs nothing (two clock reads per sample were 9% of a DLS solve).
const MOTION_BATCH: usize = 64;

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
    let spec = task.motion_spec();
    let mut search = search::Search::new(task);
    let mut traj = Trajectory::with_capacity(
        Header {
            robot: robot.id().to_owned(),
            joint_names: robot.joint_names(),
            joint_units: robot.joint_units(),
            algorithm: task.solver.algorithm(),
            seed: task.seed,
            sample_interval: ts,
            motion: spec.clone(),
        },
        task.samples,
    );
    let mut motion = MotionBuilder::new(spec.clone());
    let mut figures = figures::Figures::new(task, &spec);
    let mut motion_time = std::time::Duration::ZERO;
    let mut limit = vec![0.0; dof];
    let mut lower = vec![0.0; dof];
    let mut upper = vec![0.0; dof];
    let mut current = task.initial_joints.clone();
    let mut counters = Counters::default();
    let mut capped_from = None;
    let bound_acceleration = task.law.bounds_sample_acceleration();

    let target0 = task.target(0);
    task.velocity.limits_at(0.0, &mut limit);
    let band = task.accept.error_band;
    let goal0 = task
        .orientation()
        .zip(task.target_orientation(0))
        .map(|(o, q)| o.goal(&q));
    let reached = Reached::at(task, &current, goal0.as_ref());
    traj.push(
        &current,
        reached.position,
        target0,
        &limit,
        reached.outside(task, target0),
    );
    reached.record(&mut traj);
    on_sample(&current, &limit);
    let mut previous_score = reached.score(task, target0);
    let mut tip = reached.position;

    for k in 0..task.samples - 1 {
        if cancel.load(Ordering::Relaxed) {
            return Err(PlanError::Cancelled);
        }
        let t_k = task.time(k);
        task.velocity.limits_at(t_k, &mut limit);
        let target = task.target(k + 1);
        let goal = task
            .orientation()
            .zip(task.target_orientation(k + 1))
            .map(|(o, q)| o.goal(&q));
        // The approach's samples are its move's own; the path's are searched.
        let reached = if task.approach_joints(k + 1, &mut current) {
            Reached::at(task, &current, goal.as_ref())
        } else {
            // The plan starts at rest: before sample 0 the joints stood at sample 0.
            let before = |back: usize, i: usize| traj.joints(k.saturating_sub(back))[i];
            for i in 0..dof {
                // The recent motion only where the law bounds it: the paper's box does not
                // read it.
                let smooth = bound_acceleration.then(|| {
                    let velocity = (current[i] - before(1, i)) / ts;
                    let recent = sample_box::Recent {
                        velocity,
                        acceleration: (velocity - (before(1, i) - before(2, i)) / ts) / ts,
                    };
                    let rates = sample_box::Rates {
                        acceleration: task.dynamics.acceleration[i],
                        jerk: task.dynamics.jerk[i],
                    };
                    (recent, rates)
                });
                let b = sample_box::bounds(&robot.joints()[i], current[i], ts, limit[i], smooth);
                (lower[i], upper[i]) = (b.lower, b.upper);
                if b.acceleration_capped && capped_from.is_none() {
                    capped_from = Some(t_k);
                }
            }
            let mut objective =
                Objective::new(chain, target, &lower, &upper, task.workspace.as_ref());
            if let (Some(o), Some(goal)) = (task.orientation(), goal) {
                objective = objective.with_orientation(goal, o.scale());
            }
            // The null space belongs to the redundancy objective when there is one; with an
            // orientation, searches move in the pose's task directions.
            if bound_acceleration || task.redundancy.is_some() || task.orientation().is_some() {
                objective = objective.in_task_directions();
            }
            // Samples k − 1, k − 2 and k − 3, as many as there are.
            let earlier = [1, 2, 3].map(|back| traj.joints(k.saturating_sub(back)));
            let before = search::Before {
                theta: traj.joints(k),
                earlier: &earlier[..k.min(earlier.len())],
                score: previous_score,
                tip: task.orientation().is_none().then_some(tip),
            };
            let found = search.sample(&mut objective, k, &before, &mut current, cancel)?;
            counters.rounds += found.rounds;
            counters.fk_evaluations += objective.evaluations();
            match objective.known_tip(&current) {
                Some(position) => Reached {
                    position,
                    orientation: None,
                },
                None => Reached::at(task, &current, goal.as_ref()),
            }
        };
        // Flagged by the bands themselves, whatever the accept rule took: a sample
        // accepted because it beat the previous one is outside a band too.
        let outside = reached.outside(task, target);
        traj.push(&current, reached.position, target, &limit, outside);
        reached.record(&mut traj);
        on_sample(&current, &limit);
        previous_score = reached.score(task, target);
        tip = reached.position;
        if (k + 1) % MOTION_BATCH == 0 {
            let motion_started = Instant::now();
            motion.advance_with(&traj, &mut |t0, piece| figures.observe(t0, piece, &traj));
            motion_time += motion_started.elapsed();
        }
    }
    let motion_started = Instant::now();
    motion.advance_with(&traj, &mut |t0, piece| figures.observe(t0, piece, &traj));
    if let Some(mut stop) = motion.stop(&traj) {
        figures.observe(spec.end(), &mut stop, &traj);
        let mut rest = motion.states()[traj.len() - 1].clone();
        stop.at(spec.stop, &mut rest);
        figures.observe_rest(&rest, &traj);
    }
    let faults = motion.faults();
    traj.set_execution(Execution::judge(
        motion.first_fault(),
        figures.figures.left_path,
    ));
    traj.set_states(motion.into_states());
    counters.motion_ms = (motion_time + motion_started.elapsed()).as_secs_f64() * 1e3;
    counters.solve_ms = started.elapsed().as_secs_f64() * 1e3 - counters.motion_ms;
    if let Some(t) = capped_from {
        traj.add_warning(format!(
            "from t = {t} s a step could not keep the samples within their acceleration and jerk bounds \
             (the velocity limit fell faster than a joint can slow down, or a position limit was near); \
             the velocity and position limits were kept, and the executable motion follows within every limit"
        ));
    }
    if let Some((t, deviation)) = figures.figures.overshoot {
        traj.add_warning(format!(
            "the path ends at speed: the stop after it runs past its end, {deviation:.4} m from it at t = {t} s \
             (under the rest_to_rest time law the path ends at rest)"
        ));
    }
    if let Some(why) = &traj.execution().not_executable {
        let holds = match faults {
            0 => String::new(),
            1 => " (1 piece of the motion found no profile within the limits)".to_owned(),
            n => format!(" ({n} pieces of the motion found no profile within the limits)"),
        };
        let warning = format!(
            "the plan is not executable: {}{holds}; streams and joint_trajectory refuse it",
            why.reason
        );
        traj.add_warning(warning);
    }
    for w in robot.warnings().iter().chain(&task.warnings) {
        traj.add_warning(w.clone());
    }
    if task.orientation().is_some() {
        traj.set_orientation_band(task.accept.orientation_band);
    }
    traj.set_approach(task.approach().map(|(duration, samples)| ApproachSummary {
        duration,
        samples: samples as u64,
    }));
    traj.finish(task.steady_state_from, band, counters, figures.figures);
    Ok(traj)
}

/// Where a sample's joints put the tip: its position, and, when the path asks an
/// orientation, its orientation and the error against the sample's target orientation.
struct Reached {
    position: Vector3<f64>,
    orientation: Option<(UnitQuaternion<f64>, f64)>,
}

impl Reached {
    /// The tip at joints `q` of a sample whose orientation goal is `goal`.
    fn at(task: &Task, q: &[f64], goal: Option<&OrientationGoal>) -> Self {
        let chain = task.robot.chain();
        match goal {
            Some(goal) => {
                let (r, position) = chain.frame(q);
                let angle = goal.angle(&r);
                let rotation = Rotation3::from_matrix_unchecked(r);
                Self {
                    position,
                    orientation: Some((UnitQuaternion::from_rotation_matrix(&rotation), angle)),
                }
            }
            None => Self {
                position: chain.position(q),
                orientation: None,
            },
        }
    }

    /// Whether it misses the position band or the orientation band.
    fn outside(&self, task: &Task, target: Vector3<f64>) -> bool {
        (self.position - target).norm() > task.accept.error_band
            || self
                .orientation
                .is_some_and(|(_, e)| e > task.accept.orientation_band)
    }

    /// What the next sample must beat to be accepted outside the bands: the squared
    /// position error, or, with an orientation, the larger error as a share of its band.
    fn score(&self, task: &Task, target: Vector3<f64>) -> f64 {
        match self.orientation {
            None => (target - self.position).norm_squared(),
            Some((_, e)) => ((target - self.position).norm() / task.accept.error_band)
                .max(e / task.accept.orientation_band),
        }
    }

    /// Records its orientation in the trajectory, when there is one.
    fn record(&self, traj: &mut Trajectory) {
        if let Some((q, e)) = self.orientation {
            traj.push_orientation(&q, e);
        }
    }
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
        // Every sample is outside the band, the start (5 m from the arm) included.
        assert_eq!(traj.summary().flagged_samples, 11);
    }
}
