//! The search of one sample inside its box: where it starts, the solver's rounds under
//! the accept rule (within the error band, or better than the previous sample), and, for
//! a rest-to-rest plan, the least change that reaches the band.
//!
//! Unless the request turns `predict` off, the search starts from the constant-velocity
//! prediction `θ_k + (θ_k − θ_{k−1})` (clamped into the box). The paper starts from `θ_k`;
//! under its constant law the prediction is taken only when closer to the target, which
//! leaves the searcher only the path's curvature to correct and cuts the evaluations per
//! sample by about half.
//!
//! A solver whose steps lie in the task directions (DLS; BAS drawing in the task space)
//! adds no scatter in the null space, so its samples are smooth to the accuracy it
//! reaches, and a second-order prediction, which adds most of the second difference
//! `θ_k − 2θ_{k−1} + θ_{k−2}`, leaves it little of the path's curvature: on the paper's
//! KUKA circle DLS then needs about one iteration a sample (314 evaluations against
//! 427) and task-space BAS a third fewer. That prediction amplifies the samples' own
//! scatter more, so it is the candidate only where it would have predicted the sample
//! before better than the first-order one. The paper's joint-space draws scatter in the
//! null space and keep the first order.
//!
//! A rest-to-rest plan's samples must also be smooth to the third difference (the box
//! holds them to shares of the acceleration and jerk limits). There the search starts
//! from the prediction always and aims well inside the bands, at [`AIM_SHARE`] of them:
//! the prediction is taken as it is when it is already there, and otherwise the solver
//! runs until it is, or for at most [`POLISH_ROUNDS`] rounds once inside the bands. A
//! sample near its target follows the target's own smooth motion. Taking any point
//! inside the bands instead (the prediction until it leaves them, then a point on
//! their edge) corrects only once the error has reached the band's edge: with a box
//! whose jerk bound shrinks as `Ts³`, that dead band lets the samples fall behind faster
//! than the box lets them catch up, and at a gateway's 4 ms they lose the path.

use super::PlanError;
use crate::solve::{Budget, Objective, SampleSolver, TaskSpace};
use crate::task::Task;
use nalgebra::Vector3;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// Solver rounds that may bring a redundancy step back into the bands.
const REPAIR_ROUNDS: u32 = 4;
/// Halvings of a redundancy step that could not be brought back.
const REDUNDANCY_HALVINGS: u32 = 3;

/// The share of the bands a rest-to-rest plan's search aims into.
const AIM_SHARE: f64 = 0.1;
/// Rounds a rest-to-rest plan's search may spend inside the bands on its way to
/// [`AIM_SHARE`] of them, before it takes the best point it has.
const POLISH_ROUNDS: u32 = 8;

/// One joint's constant-velocity prediction `2θ_k − θ_{k−1}`.
fn first_order(theta: f64, previous: f64) -> f64 {
    2.0 * theta - previous
}

/// The constant-velocity prediction of every joint, into `out`.
fn predict(theta: &[f64], previous: &[f64], out: &mut [f64]) {
    for ((o, &t), &p) in out.iter_mut().zip(theta).zip(previous) {
        *o = first_order(t, p);
    }
}

/// The share of the second difference the second-order prediction adds. A search in
/// the task directions never corrects the null space, so there each sample's prediction
/// alone moves the joints: with a share `c` the null-space motion follows
/// `n_{k+1} = 2n_k − n_{k−1} + c·(n_k − 2n_{k−1} + n_{k−2})`, whose roots are 1, 1 and `c`.
/// The double root is the first-order prediction's constant drift; `c = 1` would make it
/// a triple root and the drift quadratic (on the KUKA circle DLS's joint travel rose by
/// 20%, its largest step from 0.010 to 0.029 rad). At 0.75 the extra mode decays by a
/// quarter a sample: the joint travel rises by 1.0%, the largest step by 3%, and DLS still
/// needs about one iteration a sample (314 evaluations; 303 at `c = 1`, 427 without).
const SECOND_ORDER_SHARE: f64 = 0.75;

/// One joint's prediction `2θ_k − θ_{k−1} + c·(θ_k − 2θ_{k−1} + θ_{k−2})` with
/// `c` = [`SECOND_ORDER_SHARE`].
fn second_order(theta: f64, previous: f64, before: f64) -> f64 {
    first_order(theta, previous) + SECOND_ORDER_SHARE * (theta - 2.0 * previous + before)
}

/// The second-order prediction of every joint, into `out`.
fn predict_second_order(theta: &[f64], previous: &[f64], before: &[f64], out: &mut [f64]) {
    for (((o, &t), &p), &b) in out.iter_mut().zip(theta).zip(previous).zip(before) {
        *o = second_order(t, p, b);
    }
}

/// Whether the second-order prediction would have put sample `k` (`theta`) nearer, in
/// joint space, than the first-order one, from `earlier` (samples `k − 1`, `k − 2`,
/// `k − 3`). It leaves less of the path's curvature, but amplifies the samples' own
/// scatter more: the last sample tells which of the two dominates, at no evaluation.
fn second_order_predicted_better(theta: &[f64], earlier: &[&[f64]]) -> bool {
    let &[p1, p2, p3] = earlier else {
        return false;
    };
    let (mut first_error, mut second_error) = (0.0, 0.0);
    for i in 0..theta.len() {
        first_error += (theta[i] - first_order(p1[i], p2[i])).powi(2);
        second_error += (theta[i] - second_order(p1[i], p2[i], p3[i])).powi(2);
    }
    second_error < first_error
}

/// The outcome of one sample's search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Found {
    /// Its fitness (squared distance from the target, plus any workspace penalty).
    pub fitness: f64,
    /// Solver rounds spent.
    pub rounds: u64,
}

/// What the search of a sample starts from: the samples before it.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Before<'a> {
    /// The joints of sample `k`, θ_k.
    pub theta: &'a [f64],
    /// The joints of samples `k − 1`, `k − 2` and `k − 3`, newest first, as many as
    /// there are.
    pub earlier: &'a [&'a [f64]],
    /// What sample `k` scored (see [`Bands::accepts`]).
    pub score: f64,
    /// The tip position at θ_k when only positions count (with an orientation, the
    /// frame is needed and recomputed).
    pub tip: Option<Vector3<f64>>,
}

/// One sample's search: the solver, the task's rule, and scratch space.
pub(crate) struct Search<'a> {
    task: &'a Task,
    solver: Box<dyn SampleSolver>,
    smooth: bool,
    bands: Bands,
    best: Vec<f64>,
    null: NullSpace,
}

/// The accept rule's bands as thresholds on the fitness `‖e_p‖² + (s·θ)²`: at most
/// `sure` is within both bands, above `never` is outside one of them, and in between
/// only the errors themselves tell. Without an orientation both are the squared
/// position band, so the fitness decides alone.
#[derive(Debug, Clone, Copy)]
struct Bands {
    position: f64,
    orientation: f64,
    sure: f64,
    never: f64,
    /// What a rest-to-rest plan's search aims at: [`AIM_SHARE`] of the bands, in the
    /// fitness's terms.
    aim: f64,
}

impl Bands {
    fn of(task: &Task) -> Self {
        let position = task.accept.error_band;
        let orientation = task.accept.orientation_band;
        let p2 = position * position;
        let (sure, never) = match task.orientation() {
            None => (p2, p2),
            Some(o) => {
                let o2 = (o.scale() * orientation).powi(2);
                (p2.min(o2), p2 + o2)
            }
        };
        Self {
            position,
            orientation,
            sure,
            never,
            aim: AIM_SHARE * AIM_SHARE * sure,
        }
    }

    /// Whether `q`, of fitness `f`, is within both bands (an evaluation only when the
    /// fitness does not tell).
    fn hold(&self, objective: &mut Objective<'_>, q: &[f64], f: f64) -> bool {
        if f <= self.sure {
            return true;
        }
        if f > self.never {
            return false;
        }
        self.excess(objective, q) <= 1.0
    }

    /// The larger of `q`'s errors as a share of its band (one evaluation).
    fn excess(&self, objective: &mut Objective<'_>, q: &[f64]) -> f64 {
        let (position, orientation) = objective.errors(q);
        (position / self.position).max(orientation / self.orientation)
    }

    /// The accept rule: `q` (fitness `f`) is within both bands, or beats the sample
    /// before, whose score was `previous` — its fitness (the squared position error)
    /// without an orientation, else its larger error as a share of its band, since a
    /// fitness that mixes the two would let an orientation error inside its band excuse
    /// a position error far outside its own.
    fn accepts(&self, objective: &mut Objective<'_>, q: &[f64], f: f64, previous: f64) -> bool {
        if self.sure == self.never {
            return f <= self.sure || f < previous;
        }
        f <= self.sure || {
            let x = self.excess(objective, q);
            x <= 1.0 || x < previous
        }
    }
}

/// Scratch space of the redundancy step.
struct NullSpace {
    space: TaskSpace,
    step: Vec<f64>,
    scratch: Vec<f64>,
    trial: Vec<f64>,
}

impl<'a> Search<'a> {
    /// The search of `task`'s samples.
    pub(crate) fn new(task: &'a Task) -> Self {
        let dof = task.robot.dof();
        Self {
            task,
            solver: task.solver.build(dof, task.seed),
            smooth: task.law().bounds_sample_acceleration(),
            bands: Bands::of(task),
            best: vec![0.0; dof],
            null: NullSpace {
                space: TaskSpace::new(dof),
                step: vec![0.0; dof],
                scratch: vec![0.0; dof],
                trial: vec![0.0; dof],
            },
        }
    }

    /// Searches sample `k + 1`, after `before`, in `objective`'s box, leaving the joints
    /// found in `current`.
    pub(crate) fn sample(
        &mut self,
        objective: &mut Objective<'_>,
        k: usize,
        before: &Before<'_>,
        current: &mut [f64],
        cancel: &AtomicBool,
    ) -> Result<Found, PlanError> {
        let mut found = self.task_stage(objective, before, current, cancel)?;
        if self.task.redundancy.is_some() && self.bands.hold(objective, current, found.fitness) {
            let share = self.task.speed_share(k);
            found.fitness =
                self.redundancy_stage(objective, before.theta, current, found.fitness, share);
        }
        Ok(found)
    }

    /// The search proper: the solver's rounds under the accept rule.
    fn task_stage(
        &mut self,
        objective: &mut Objective<'_>,
        before: &Before<'_>,
        current: &mut [f64],
        cancel: &AtomicBool,
    ) -> Result<Found, PlanError> {
        let Before {
            theta,
            earlier,
            score: previous_score,
            tip,
        } = *before;
        // The search starts inside the box. The paper's box holds θ_k; the acceleration
        // bound may not (a joint moving fast cannot stop within one step).
        let prediction = earlier.first().copied().filter(|_| self.task.predict);
        current.copy_from_slice(theta);
        if let (true, Some(prev)) = (self.smooth, prediction) {
            predict(theta, prev, current);
        }
        let moved = objective.clamp_into_box(current);
        // Where the search starts at θ_k itself, its tip is known.
        let mut fitness = match tip {
            Some(p) if !moved && !self.smooth => objective.price_known(&p),
            _ => self.solver.price_start(objective, current),
        };
        if let (false, Some(prev)) = (self.smooth, prediction) {
            // The paper's law: the prediction only where it is closer to the target. A
            // solver whose steps lie in the task directions only, without scatter in the
            // null space, has samples smooth enough for the damped second-order one.
            if self.solver.moves_in_task_directions_only()
                && second_order_predicted_better(theta, earlier)
            {
                predict_second_order(theta, prev, earlier[1], &mut self.best);
            } else {
                predict(theta, prev, &mut self.best);
            }
            objective.clamp_into_box(&mut self.best);
            let f = self.solver.price_start(objective, &self.best);
            if f < fitness {
                fitness = f;
                current.copy_from_slice(&self.best);
            }
        }
        if self.smooth && fitness <= self.bands.aim {
            return Ok(Found { fitness, rounds: 0 });
        }
        let accept = &self.task.accept;
        let mut found = Found { fitness, rounds: 0 };
        // The clock is read only for a time budget (a read per sample was 3% of a DLS
        // plan).
        let started = matches!(accept.budget, Some(Budget::Time(_))).then(Instant::now);
        let mut polished = 0;
        for attempt in 0..accept.max_rounds {
            // Also between rounds: one sample of a large population can take seconds.
            if attempt > 0 && cancel.load(Ordering::Relaxed) {
                return Err(PlanError::Cancelled);
            }
            found.rounds += 1;
            let f = self
                .solver
                .round(objective, current, found.fitness, &mut self.best, attempt);
            let improved = f < found.fitness;
            current.copy_from_slice(&self.best);
            found.fitness = f;
            let done = match accept.budget {
                None if self.smooth => {
                    let within = self.bands.hold(objective, current, f);
                    polished += u32::from(within);
                    f <= self.bands.aim
                        || polished > POLISH_ROUNDS
                        || (!within && self.bands.accepts(objective, current, f, previous_score))
                }
                None => self.bands.accepts(objective, current, f, previous_score),
                Some(Budget::Evaluations(n)) => objective.evaluations() >= n,
                Some(Budget::Time(t)) => started.is_some_and(|s| s.elapsed() >= t),
            };
            if done || (!improved && self.solver.is_deterministic()) {
                break;
            }
        }
        Ok(found)
    }

    /// Moves `current` (within the bands, fitness `fitness`) in the null space as the
    /// task's redundancy objective asks (`crate::solve::Redundancy`), the step scaled by
    /// `share` (the path's speed share); returns the fitness of where it ends.
    fn redundancy_stage(
        &mut self,
        objective: &mut Objective<'_>,
        theta: &[f64],
        current: &mut [f64],
        fitness: f64,
        share: f64,
    ) -> f64 {
        let task = self.task;
        let Some(redundancy) = &task.redundancy else {
            return fitness;
        };
        let gain = redundancy.weight() * task.sample_interval * share;
        let null = &mut self.null;
        null.space.at(objective, current);
        redundancy.gradient(current, &mut null.step);
        for ((s, &q), &t) in null.step.iter_mut().zip(current.iter()).zip(theta) {
            *s = (q - t) + gain * *s;
        }
        null.space.null(&mut null.step, &mut null.scratch);
        let mut scale = -1.0;
        for _ in 0..=REDUNDANCY_HALVINGS {
            objective.clamped_step(current, &null.step, scale, &mut null.trial);
            let mut f = objective.fitness(&null.trial);
            for attempt in 0..REPAIR_ROUNDS {
                if self.bands.hold(objective, &null.trial, f) {
                    current.copy_from_slice(&null.trial);
                    return f;
                }
                f = self
                    .solver
                    .round(objective, &null.trial, f, &mut self.best, attempt);
                null.trial.copy_from_slice(&self.best);
            }
            if self.bands.hold(objective, &null.trial, f) {
                current.copy_from_slice(&null.trial);
                return f;
            }
            scale *= 0.5;
        }
        fitness
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Joints `k` samples along a smooth cubic, plus `noise` alternating in sign.
    fn sample(k: usize, noise: f64) -> Vec<f64> {
        let t = k as f64 * 0.1;
        let sign = if k.is_multiple_of(2) { 1.0 } else { -1.0 };
        vec![0.3 * t * t + 0.05 * t * t * t + sign * noise, 0.2 * t]
    }

    #[test]
    fn the_second_order_prediction_is_taken_only_where_it_predicted_better() {
        let at = |noise: f64| {
            let [s0, s1, s2, s3] = [3, 2, 1, 0].map(|k| sample(k, noise));
            second_order_predicted_better(&s0, &[&s1, &s2, &s3])
        };
        // On a smooth path it leaves less of the curvature.
        assert!(at(0.0));
        // Scatter of the size of the curvature term is amplified more by it.
        assert!(!at(0.01));
        // Without three samples before, the first order.
        let [s0, s1, s2] = [2, 1, 0].map(|k| sample(k, 0.0));
        assert!(!second_order_predicted_better(&s0, &[&s1, &s2]));
        // A quadratic's second difference, added at its share.
        assert_eq!(
            second_order(4.0, 1.0, 0.0),
            2.0 * 4.0 - 1.0 + SECOND_ORDER_SHARE * 2.0
        );
    }
}
