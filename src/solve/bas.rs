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

use super::{Objective, SampleSolver};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

/// BAS parameters; see the README for their trade-offs.
#[derive(Debug, Clone, PartialEq)]
pub struct BasParams {
    /// Antenna length factor c1 (eq. 12): larger explores further per exploration, which
    /// shortens the transient but makes joint velocities oscillate longer.
    pub c1: f64,
    /// Step factor c2 (eq. 13): the beetle's move relative to its antenna length.
    pub c2: f64,
    /// Explorations n per round: more converge in fewer rounds with less oscillation,
    /// at a higher cost per round.
    pub explorations: u32,
}

/// The BAS solver, with its generator and scratch space.
#[derive(Debug)]
pub struct Bas {
    params: BasParams,
    rng: ChaCha8Rng,
    beetle: Vec<f64>,
    dir: Vec<f64>,
    left: Vec<f64>,
    right: Vec<f64>,
    /// Factor on eq. 12's antenna length, grown after rounds that found nothing better.
    reach: f64,
    last_improved: bool,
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
    pub fn new(params: BasParams, dof: usize, seed: u64) -> Self {
        Self {
            params,
            rng: ChaCha8Rng::seed_from_u64(seed),
            beetle: vec![0.0; dof],
            dir: vec![0.0; dof],
            left: vec![0.0; dof],
            right: vec![0.0; dof],
            reach: 1.0,
            last_improved: true,
        }
    }

    /// Fills `dir` with a random unit vector (normalised Gaussian, uniform on the sphere).
    fn random_direction(&mut self) {
        loop {
            let mut n2 = 0.0;
            for d in self.dir.iter_mut() {
                *d = self.rng.sample(StandardNormal);
                n2 += *d * *d;
            }
            if n2 > 1e-12 {
                let inv = 1.0 / n2.sqrt();
                self.dir.iter_mut().for_each(|d| *d *= inv);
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
            let fl = objective.fitness(&self.left);
            let fr = objective.fitness(&self.right);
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
}
