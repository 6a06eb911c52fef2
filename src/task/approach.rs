//! The approach: a rest-to-rest joint move from the start configuration to the path's
//! first pose, prepended to the plan when the request asks one, so that a robot standing
//! anywhere can be sent along a path that starts elsewhere.
//!
//! The first pose is found by damped least squares from the start, inside the position
//! limits, to a tenth of the bands (as the plan's own rest-to-rest samples aim). Every
//! joint then follows the same minimum-jerk blend `s(u) = 10u³ − 15u⁴ + 6u⁵` of its
//! travel, so all joints start and stop together and the tool moves in one sweep. The
//! blend's peaks are known in closed form (`s' ≤ 15/8`, `s'' ≤ 10/√3`, `s''' ≤ 60` per
//! unit of travel and time), so the shortest duration within every limit is computed,
//! not searched: the lowest velocity limit φ(t) ever allows, and the shares of the
//! acceleration and jerk limits that the plan's own samples may use, which leave the
//! executable motion its room between samples.

use super::{ACCELERATION_SHARE, JERK_SHARE, Task};
use crate::solve::{Objective, dls_solver};
use crate::validation::{Limits, Problems, ShortFloat};
use nalgebra::{Rotation3, UnitQuaternion, Vector3};

/// Peak of `s'`, `s''` and `s'''` of the minimum-jerk blend over unit travel and time.
const PEAK_VELOCITY: f64 = 15.0 / 8.0;
const PEAK_ACCELERATION: f64 = 5.773_502_691_896_258; // 10/√3
const PEAK_JERK: f64 = 60.0;
/// Share of the lowest velocity limit the approach may use.
const VELOCITY_SHARE: f64 = 0.9;
/// Share of the bands the first pose is solved to, as rest-to-rest samples aim.
const POSE_SHARE: f64 = 0.1;
/// Damped least-squares rounds spent on the first pose before giving up.
const POSE_ROUNDS: u32 = 500;

/// The approach of a task: its joint move and the samples it adds before the path's.
#[derive(Debug, Clone)]
pub(crate) struct Approach {
    start: Vec<f64>,
    travel: Vec<f64>,
    /// Its duration (s): `samples · Ts`.
    duration: f64,
    /// Plan samples before the path's first, which is plan sample `samples`.
    samples: usize,
    /// The tip at each of the approach's samples, and its orientation when the path
    /// asks one: each sample's own target, met exactly.
    tips: Vec<Vector3<f64>>,
    frames: Vec<UnitQuaternion<f64>>,
}

impl Approach {
    /// Its duration (s).
    pub(crate) fn duration(&self) -> f64 {
        self.duration
    }

    /// Plan samples before the path's first.
    pub(crate) fn samples(&self) -> usize {
        self.samples
    }

    /// The joints at time `t` of the approach (held at its ends outside it).
    pub(crate) fn joints_at(&self, t: f64, out: &mut [f64]) {
        let u = (t / self.duration).clamp(0.0, 1.0);
        let s = u * u * u * (10.0 + u * (-15.0 + 6.0 * u));
        for ((o, q0), d) in out.iter_mut().zip(&self.start).zip(&self.travel) {
            *o = q0 + d * s;
        }
    }

    /// The target of plan sample `k`, when it is one of the approach's.
    pub(crate) fn tip(&self, k: usize) -> Option<Vector3<f64>> {
        self.tips.get(k).copied()
    }

    /// The orientation target of plan sample `k`, when it is one of the approach's.
    pub(crate) fn frame(&self, k: usize) -> Option<UnitQuaternion<f64>> {
        self.frames.get(k).copied()
    }
}

/// The approach `task` asks, of `duration` seconds when given; its problems recorded
/// under `/approach`. `task` is the task of the path alone.
pub(super) fn prepare(
    p: &mut Problems,
    task: &Task,
    duration: Option<f64>,
    limits: &Limits,
) -> Option<Approach> {
    let first = first_pose(p, task)?;
    let start = task.initial_joints.clone();
    let travel: Vec<f64> = first.iter().zip(&start).map(|(a, b)| a - b).collect();
    let shortest = shortest_duration(task, &travel);
    let ts = task.sample_interval;
    let asked = match duration {
        None => shortest,
        Some(d) if !d.is_finite() || d <= 0.0 => {
            p.push(
                "/approach/duration",
                format!(
                    "must be a positive number of seconds, got {}",
                    ShortFloat(d)
                ),
            );
            return None;
        }
        Some(d) if d < shortest => {
            p.push(
                "/approach/duration",
                format!(
                    "{} s is too short for this move within the velocity, acceleration and jerk limits: \
                     the shortest is {shortest:.4} s (leave duration out to get it)",
                    ShortFloat(d)
                ),
            );
            return None;
        }
        Some(d) => d,
    };
    // A whole number of sample intervals, at least one so that the move has a sample.
    let samples = ((asked / ts) * (1.0 - 1e-12)).ceil().max(1.0) as usize;
    if samples > limits.max_samples.saturating_sub(task.samples) {
        p.push(
            "/approach/duration",
            format!(
                "adds {samples} samples to the path's {}; the limit is {} samples in all",
                task.samples, limits.max_samples
            ),
        );
        return None;
    }
    let mut approach = Approach {
        start,
        travel,
        duration: samples as f64 * ts,
        samples,
        tips: Vec::with_capacity(samples),
        frames: Vec::new(),
    };
    let chain = task.robot.chain();
    let mut q = vec![0.0; task.robot.dof()];
    for k in 0..samples {
        approach.joints_at(k as f64 * ts, &mut q);
        let (r, tip) = chain.frame(&q);
        if task.workspace.as_ref().is_some_and(|ws| !ws.contains(&tip)) {
            p.push(
                "/approach",
                format!(
                    "the move to the path's first pose leaves the workspace at t = {} s, with the tool at \
                     [{:.4}, {:.4}, {:.4}] m: start from a configuration nearer the path",
                    k as f64 * ts,
                    tip.x,
                    tip.y,
                    tip.z
                ),
            );
            return None;
        }
        approach.tips.push(tip);
        if task.orientation.is_some() {
            let rotation = Rotation3::from_matrix_unchecked(r);
            approach
                .frames
                .push(UnitQuaternion::from_rotation_matrix(&rotation));
        }
    }
    Some(approach)
}

/// The least duration (s) within every limit for a blend of `travel` per joint.
fn shortest_duration(task: &Task, travel: &[f64]) -> f64 {
    let speed = task.velocity.lowest();
    let d = &task.dynamics;
    travel
        .iter()
        .enumerate()
        .map(|(i, x)| {
            let x = x.abs();
            let by_speed = PEAK_VELOCITY * x / (VELOCITY_SHARE * speed[i]);
            let by_acceleration =
                (PEAK_ACCELERATION * x / (ACCELERATION_SHARE * d.acceleration[i])).sqrt();
            let by_jerk = (PEAK_JERK * x / (JERK_SHARE * d.jerk[i])).cbrt();
            by_speed.max(by_acceleration).max(by_jerk)
        })
        .fold(0.0, f64::max)
}

/// Joints inside the position limits that put the tool on the path's first point (and
/// its first orientation), from the start configuration.
fn first_pose(p: &mut Problems, task: &Task) -> Option<Vec<f64>> {
    let dof = task.robot.dof();
    let spec = task.motion_spec();
    let start = &task.initial_joints;
    let (lower, upper): (Vec<f64>, Vec<f64>) = (0..dof)
        .map(|i| {
            let r = spec.aim_range(i, start[i]);
            (r.min, r.max)
        })
        .unzip();
    let target = task.target(0);
    let mut objective = Objective::new(task.robot.chain(), target, &lower, &upper, None);
    let goal = task
        .orientation()
        .zip(task.target_orientation(0))
        .map(|(o, q)| (o.goal(&q), o.scale()));
    if let Some((goal, scale)) = goal {
        objective = objective.with_orientation(goal, scale);
    }
    let bands = (
        POSE_SHARE * task.accept.error_band,
        POSE_SHARE * task.accept.orientation_band,
    );
    let mut solver = dls_solver(dof, bands.0);
    let mut current = start.clone();
    objective.clamp_into_box(&mut current);
    let mut best = current.clone();
    let mut fitness = objective.fitness(&current);
    for attempt in 0..POSE_ROUNDS {
        fitness = solver.round(&mut objective, &current, fitness, &mut best, attempt);
        current.copy_from_slice(&best);
        let (position, turn) = objective.errors(&current);
        if position <= bands.0 && turn <= bands.1 {
            return Some(current);
        }
    }
    let (position, turn) = objective.errors(&current);
    p.push(
        "/approach",
        format!(
            "found no joints within the position limits that put the tool on the path's first point from the \
             start configuration: the nearest is {position:.4} m (and {turn:.4} rad) from it (the pose may be out \
             of the arm's reach; a start nearer it helps the search)"
        ),
    );
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_blend_peaks_are_those_the_shortest_duration_is_computed_from() {
        let approach = Approach {
            start: vec![0.5],
            travel: vec![-2.0],
            duration: 4.0,
            samples: 400,
            tips: Vec::new(),
            frames: Vec::new(),
        };
        let at = |t: f64| {
            let mut q = [0.0];
            approach.joints_at(t, &mut q);
            q[0]
        };
        assert_eq!(at(0.0), 0.5);
        assert!((at(4.0) + 1.5).abs() < 1e-15);
        assert_eq!(at(5.0), at(4.0), "held after its end");
        // Peaks of the derivatives by divided differences, per unit travel and time.
        let h = 1e-3;
        let (mut v, mut a, mut j) = (0.0_f64, 0.0_f64, 0.0_f64);
        let mut t = 0.0;
        while t + 3.0 * h <= 4.0 {
            let q = [at(t), at(t + h), at(t + 2.0 * h), at(t + 3.0 * h)];
            v = v.max(((q[1] - q[0]) / h).abs());
            a = a.max(((q[2] - 2.0 * q[1] + q[0]) / (h * h)).abs());
            j = j.max(((q[3] - 3.0 * q[2] + 3.0 * q[1] - q[0]) / (h * h * h)).abs());
            t += h;
        }
        let unit = |peak: f64, power: i32| peak * 4.0_f64.powi(power) / 2.0;
        assert!(unit(v, 1) <= PEAK_VELOCITY && unit(v, 1) > 0.999 * PEAK_VELOCITY);
        assert!(unit(a, 2) <= PEAK_ACCELERATION * 1.0001 && unit(a, 2) > 0.999 * PEAK_ACCELERATION);
        assert!(unit(j, 3) <= PEAK_JERK * 1.0001 && unit(j, 3) > 0.99 * PEAK_JERK);
    }
}
