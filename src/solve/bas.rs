//! Beetle Antennae Search at the joint-angle level (the paper's Algorithm 1, eqs. 8–13).
//!
//! Each round sets the antenna length from the current error, `λ = c1·√o` (eq. 12), and
//! the step `δ = c2·λ` (eq. 13), then makes `n` explorations: draw a random unit
//! direction `b`, smell at both antennae `θ_l = R(θ + λb)`, `θ_r = R(θ − λb)` (eqs. 8–9),
//! and move the beetle `θ' = R(θ − δ·sgn(o_l − o_r)·b)` (eq. 11), keeping the best point.
//! Tying λ and δ to the error is what makes BAS converge on a moving target: a fixed or
//! decaying step (the 2017 BAS) either overshoots or stalls.
//!
//! Choices the paper leaves open: `b` is a normalised standard-normal draw (uniform on
//! the sphere, so no joint direction is favoured); the antennae count as candidates, since
//! they are inside the box and already evaluated; with `c2 = 1` the step lands exactly on
//! the better antenna, so its fitness is reused rather than recomputed.
//!
//! Reference: Y. Zhang et al., "Motion Planning of Redundant Manipulator With Variable
//! Joint Velocity Limit Based on Beetle Antennae Search Algorithm", IEEE Access (2020);
//! X. Jiang, S. Li, "BAS: Beetle Antennae Search Algorithm for Optimization Problems" (2017).

use super::task_space::TaskSpace;
use super::{Objective, SampleSolver};
use crate::validation::{Count, Documented, Limits, Problems, Range};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

/// Antenna factor c1 (eq. 12) when the request gives none.
const DEFAULT_C1: f64 = 1.0;
/// Step factor c2 (eq. 13) when the request gives none; 1 makes the step land on the
/// better antenna.
const DEFAULT_C2: f64 = 1.0;
/// Explorations per round when the request gives none.
const DEFAULT_EXPLORATIONS: u64 = 8;
/// Range of c1 and c2.
const FACTOR: Range = Range::positive(1e3);

/// BAS parameters as a request gives them; absent ones take the defaults.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[cfg_attr(feature = "server", derive(utoipa::ToSchema))]
pub struct BasRequest {
    /// Antenna length factor c1 (eq. 12); default 1. Larger shortens the transient but
    /// makes joint velocities oscillate longer (paper, Fig. 5).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub c1: Option<f64>,
    /// Step factor c2 (eq. 13); default 1, where the step lands on the better antenna.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub c2: Option<f64>,
    /// Explorations n per round; default 8. More converge in fewer rounds with fewer
    /// oscillations, at more cost per round (paper, Fig. 4).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub explorations: Option<u64>,
    /// Where the random directions are drawn: `task` (the default: uniform in the task
    /// space, mapped through the damped pseudo-inverse of the task Jacobian) or `joint`
    /// (uniform in joint space, as the paper's Algorithm 1 draws them, and what
    /// `compare` runs unless told otherwise). `task` needs 4 times fewer evaluations
    /// on the paper's KUKA circle at the same accuracy (its samples, free of scatter in
    /// the null space, also take a second-order prediction as their start), and gives
    /// other numbers for a seed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub directions: Option<Directions>,
}

/// Where BAS draws its random directions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[cfg_attr(feature = "server", derive(utoipa::ToSchema))]
pub enum Directions {
    /// Uniform on the unit sphere of joint space (Algorithm 1 as the paper draws them;
    /// projected onto the task directions when the plan asks for them).
    Joint,
    /// Uniform in the task space (position, and rotation weighted by the rotation
    /// scale), through the damped pseudo-inverse of the task Jacobian.
    Task,
}

impl BasRequest {
    /// The validated parameters; pointers relative to the solver object.
    pub(crate) fn validate(&self, p: &mut Problems, limits: &Limits) -> Option<BasParams> {
        let c1 = p.within("/c1", self.c1.unwrap_or(DEFAULT_C1), FACTOR);
        let c2 = p.within("/c2", self.c2.unwrap_or(DEFAULT_C2), FACTOR);
        let n = p.count(
            "/explorations",
            self.explorations.unwrap_or(DEFAULT_EXPLORATIONS),
            explorations(limits),
        );
        Some(BasParams {
            c1: c1?,
            c2: c2?,
            explorations: n? as u32,
            directions: self.directions.unwrap_or(Directions::Task),
        })
    }
}

/// Range of `explorations` under the server's cap.
fn explorations(limits: &Limits) -> Count {
    Count::new(1, limits.max_explorations)
}

/// The documented bounds of [`BasRequest`].
pub(crate) fn documented(limits: &Limits) -> [Documented; 3] {
    [
        Documented::number("BasRequest", "c1", FACTOR),
        Documented::number("BasRequest", "c2", FACTOR),
        Documented::count("BasRequest", "explorations", explorations(limits)),
    ]
}

/// Validated BAS parameters.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct BasParams {
    /// Antenna length factor c1 (eq. 12): larger explores further per exploration, which
    /// shortens the transient but makes joint velocities oscillate longer.
    pub c1: f64,
    /// Step factor c2 (eq. 13): the beetle's move relative to its antenna length.
    pub c2: f64,
    /// Explorations n per round: more converge in fewer rounds with less oscillation,
    /// at a higher cost per round.
    pub explorations: u32,
    /// Where directions are drawn.
    pub directions: Directions,
}

/// The BAS solver, with its generator and scratch space.
#[derive(Debug)]
pub(crate) struct Bas {
    params: BasParams,
    rng: ChaCha8Rng,
    beetle: Vec<f64>,
    dir: Vec<f64>,
    left: Vec<f64>,
    right: Vec<f64>,
    /// Factor on eq. 12's antenna length, grown after rounds that found nothing better.
    reach: f64,
    last_improved: bool,
    /// The task directions of this sample, used when the objective asks for them.
    task_space: TaskSpace,
    in_task_space: bool,
    /// Whether this sample draws its directions in the task space.
    in_task_dimensions: bool,
}

/// Growth of the antenna length after a round at the same sample that found nothing
/// better. Eq. 12 sizes the antenna in radians by the error in metres, which assumes the
/// Jacobian is well conditioned; near a singularity the joint move needed is many times
/// longer, and a fixed length stalls. Growing it only after a failed round, and back to
/// eq. 12's length after any success and at every new sample, leaves the rounds that
/// work exactly as the paper computes them.
const REACH_GROWTH: f64 = 2.0;
/// Largest factor on the antenna length.
const MAX_REACH: f64 = 1024.0;

impl Bas {
    /// A BAS solver for `dof` joints; the generator is ChaCha8 seeded with `seed`.
    pub(crate) fn new(params: BasParams, dof: usize, seed: u64) -> Self {
        Self {
            params,
            rng: ChaCha8Rng::seed_from_u64(seed),
            beetle: vec![0.0; dof],
            dir: vec![0.0; dof],
            left: vec![0.0; dof],
            right: vec![0.0; dof],
            reach: 1.0,
            last_improved: true,
            task_space: TaskSpace::new(dof),
            in_task_space: false,
            in_task_dimensions: false,
        }
    }

    /// Fills `dir` with a random unit vector: a normalised Gaussian (uniform on the
    /// sphere), projected onto the task directions when the objective asks for them.
    /// With [`Directions::Task`] the direction is drawn in the task space instead
    /// ([`Bas::task_direction`]).
    fn random_direction(&mut self) {
        if self.in_task_dimensions {
            self.task_direction();
            return;
        }
        loop {
            let mut n2 = 0.0;
            for d in self.dir.iter_mut() {
                *d = self.rng.sample(StandardNormal);
                n2 += *d * *d;
            }
            if self.in_task_space {
                n2 = self.task_space.project(&mut self.dir);
            }
            if n2 > 1e-12 {
                let inv = 1.0 / n2.sqrt();
                self.dir.iter_mut().for_each(|d| *d *= inv);
                return;
            }
        }
    }
}

impl Bas {
    /// Fills `dir` with the joint move that moves the tip by a random step in the task
    /// space (uniform in direction over its `m` dimensions: three for a position, six
    /// for a pose, rotation weighted by the rotation scale), through the damped
    /// pseudo-inverse of the task Jacobian. A task Jacobian is far from isotropic (a
    /// wrist turns the tool many times faster than it moves it; an arm moves its tip
    /// faster across than along its reach), and directions uniform in joint space leave
    /// the weak task directions to be found by chance; these do not.
    ///
    /// The step's length in the task space is `√(2/(πm))`, the mean of `|cos|` between a
    /// random direction and the error: eq. 12's antenna `λ = c1·√o` then reaches, on
    /// average, the point along the direction nearest the target. (A unit step
    /// overshoots it about threefold for a pose, so both antennae are worse than the
    /// beetle and the round fails: ten times the evaluations on the paper's circle with
    /// the orientation held.)
    fn task_direction(&mut self) {
        let mut r = [0.0; 6];
        let m = if self.task_space.is_pose() { 6 } else { 3 };
        loop {
            let mut n2: f64 = 0.0;
            for v in r[..m].iter_mut() {
                *v = self.rng.sample::<f64, _>(StandardNormal);
                n2 += *v * *v;
            }
            if n2 > 1e-12 {
                let length = (2.0 / (std::f64::consts::PI * m as f64)).sqrt();
                let scale = length / n2.sqrt();
                r.iter_mut().for_each(|v| *v *= scale);
                self.task_space.pull(&r, &mut self.dir);
                return;
            }
        }
    }
}

impl SampleSolver for Bas {
    fn round(
        &mut self,
        objective: &mut Objective<'_>,
        start: &[f64],
        start_fitness: f64,
        best: &mut [f64],
        attempt: u32,
    ) -> f64 {
        best.copy_from_slice(start);
        let mut best_fitness = start_fitness;
        self.beetle.copy_from_slice(start);
        if attempt == 0 {
            self.in_task_dimensions = self.params.directions == Directions::Task;
            self.in_task_space = objective.task_directions() || self.in_task_dimensions;
            if self.in_task_space {
                self.task_space.at(objective, start);
            }
        }
        self.reach = if attempt == 0 || self.last_improved {
            1.0
        } else if self.reach >= MAX_REACH {
            // Cycle back: a long antenna that keeps failing is as stuck as a short one.
            1.0
        } else {
            self.reach * REACH_GROWTH
        };
        let lambda = self.reach * self.params.c1 * start_fitness.sqrt();
        let delta = self.params.c2 * lambda;
        let step_is_antenna = self.params.c2 == 1.0;
        for _ in 0..self.params.explorations {
            self.random_direction();
            objective.clamped_step(&self.beetle, &self.dir, lambda, &mut self.left);
            objective.clamped_step(&self.beetle, &self.dir, -lambda, &mut self.right);
            let (fl, fr) = objective.fitness_pair(&self.left, &self.right);
            for (q, f) in [(&self.left, fl), (&self.right, fr)] {
                if f < best_fitness {
                    best_fitness = f;
                    best.copy_from_slice(q);
                }
            }
            // Eq. 11: θ' = R(θ − δ·sgn(o_l − o_r)·b); sgn(0) = 0 leaves the beetle still.
            let sign = if fl < fr {
                -1.0
            } else if fl > fr {
                1.0
            } else {
                continue;
            };
            if step_is_antenna {
                let src = if sign < 0.0 { &self.left } else { &self.right };
                self.beetle.copy_from_slice(src);
            } else {
                let (beetle, left) = (&mut self.beetle, &mut self.left);
                objective.clamped_step(beetle, &self.dir, -delta * sign, left);
                let f = objective.fitness(left);
                beetle.copy_from_slice(left);
                if f < best_fitness {
                    best_fitness = f;
                    best.copy_from_slice(beetle);
                }
            }
        }
        self.last_improved = best_fitness < start_fitness;
        best_fitness
    }

    /// Directions drawn in the task space are combinations of the task Jacobian's rows;
    /// the paper's, uniform in joint space, wander in the null space too.
    fn moves_in_task_directions_only(&self) -> bool {
        self.params.directions == Directions::Task
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solve::testing::{assert_rounds_converge_inside_the_box, refused, settings};
    use crate::solve::{Objective, SolverSettings};
    use serde_json::json;

    #[test]
    fn rounds_converge_inside_the_box() {
        assert_rounds_converge_inside_the_box(&settings(json!({"algorithm": "bas"})));
    }

    /// With c2 = 1 the step lands on the better antenna, whose fitness is reused: two
    /// evaluations per exploration; any other c2 costs a third for the step. Directions
    /// drawn in the task space cost one Jacobian per sample on top.
    #[test]
    fn a_unit_step_factor_reuses_the_antenna_fitness() {
        let lib = crate::RobotLibrary::built_in().expect("robots");
        let robot = lib.get("kuka-iiwa7-r800").expect("robot");
        let home = robot.home().to_vec();
        let lower: Vec<f64> = home.iter().map(|q| q - 0.1).collect();
        let upper: Vec<f64> = home.iter().map(|q| q + 0.1).collect();
        let target = robot.chain().position(&upper);
        for (c2, per_exploration, directions, jacobians) in [
            (1.0, 2, "joint", 0),
            (0.5, 3, "joint", 0),
            (1.0, 2, "task", 1),
        ] {
            let SolverSettings::Bas(p) =
                settings(json!({"c2": c2, "explorations": 8, "directions": directions}))
            else {
                panic!("BAS settings");
            };
            let mut bas = Bas::new(p, 7, 1);
            let mut objective = Objective::new(robot.chain(), target, &lower, &upper, None);
            let f0 = objective.fitness(&home);
            let mut best = vec![0.0; 7];
            bas.round(&mut objective, &home, f0, &mut best, 0);
            assert_eq!(
                objective.evaluations(),
                1 + jacobians + 8 * per_exploration,
                "c2 = {c2}, {directions} directions"
            );
        }
    }

    #[test]
    fn parameters_are_validated_against_their_ranges() {
        let r = BasRequest {
            c1: Some(0.0),
            c2: Some(2e3),
            explorations: Some(0),
            directions: None,
        };
        let e = refused(|p, l| r.validate(p, l));
        let pointers: Vec<&str> = e.errors.iter().map(|e| e.pointer.as_str()).collect();
        assert_eq!(pointers, ["/c1", "/c2", "/explorations"]);
    }
}
