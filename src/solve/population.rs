//! What the population methods (GA, PSO, firefly, QPSO) share: a set of candidate
//! joint vectors inside the sample's box, their fitness, the best seen, the generator,
//! and the one [`SampleSolver`] implementation that drives any of them.
//!
//! Candidates live in box coordinates `u ∈ [0, 1]^d` (`q = lower + u·(upper − lower)`),
//! so that every method's parameters (mutation scale, velocity clamp, firefly
//! absorption) mean the same thing whatever the sample interval and velocity limit make
//! the box's size. A joint whose box has zero width (at a position limit with the
//! velocity pointing out) simply stays put.
//!
//! A sample's first round starts a new population: the round's start point (the
//! previous sample, or its prediction) plus uniform draws over the box; further rounds
//! at the same sample continue it. The best point seen is kept apart from the
//! population, so a round never returns worse than its start.

use super::{Objective, SampleSolver};
use crate::validation::{Count, Documented, Limits, Problems};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Candidates per generation when the request gives none.
const DEFAULT_POPULATION: u64 = 20;
/// Generations per round when the request gives none.
const DEFAULT_ITERATIONS: u64 = 10;
/// Range of the population size.
const POPULATION: Count = Count::new(2, 1_000);

/// The population size and generations per round of a request (`population`,
/// `iterations`), validated; pointers relative to the solver object.
pub(crate) fn validate_size(
    p: &mut Problems,
    population: Option<u64>,
    iterations: Option<u64>,
    limits: &Limits,
) -> Option<PopulationParams> {
    let size = p.count(
        "/population",
        population.unwrap_or(DEFAULT_POPULATION),
        POPULATION,
    );
    let iterations = p.count(
        "/iterations",
        iterations.unwrap_or(DEFAULT_ITERATIONS),
        Count::new(1, limits.max_iterations),
    );
    Some(PopulationParams {
        size: size? as u32,
        iterations: iterations? as u32,
    })
}

/// The documented bounds of `population` and `iterations` in every population method's
/// request.
pub(crate) fn documented(limits: &Limits) -> Vec<Documented> {
    ["GaRequest", "PsoRequest", "FireflyRequest", "QpsoRequest"]
        .into_iter()
        .flat_map(|schema| {
            [
                Documented::count(schema, "population", POPULATION),
                Documented::count(schema, "iterations", Count::new(1, limits.max_iterations)),
            ]
        })
        .collect()
}

/// Settings every population method has.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct PopulationParams {
    /// Candidates per generation.
    pub size: u32,
    /// Generations (iterations) per round.
    pub iterations: u32,
}

/// The population of one sample, in box coordinates.
#[derive(Debug)]
pub(crate) struct Population {
    /// Joints.
    pub(crate) dim: usize,
    /// Candidates, row-major: candidate `i` is `x[i*dim..(i+1)*dim]`.
    pub(crate) x: Vec<f64>,
    /// Their fitness.
    pub(crate) fitness: Vec<f64>,
    /// Best point seen at this sample (box coordinates) and its fitness.
    pub(crate) best: Vec<f64>,
    /// Fitness of `best`.
    best_fitness: f64,
    /// The generator (ChaCha8, seeded per plan).
    pub(crate) rng: ChaCha8Rng,
    /// Generations run at this sample so far.
    pub(crate) generation: u32,
    joints: Vec<f64>,
}

impl Population {
    fn new(size: usize, dim: usize, seed: u64) -> Self {
        Self {
            dim,
            x: vec![0.0; size * dim],
            fitness: vec![f64::INFINITY; size],
            best: vec![0.0; dim],
            best_fitness: f64::INFINITY,
            rng: ChaCha8Rng::seed_from_u64(seed),
            generation: 0,
            joints: vec![0.0; dim],
        }
    }

    /// Number of candidates.
    pub(crate) fn size(&self) -> usize {
        self.fitness.len()
    }

    /// Candidate `i`.
    pub(crate) fn candidate(&self, i: usize) -> &[f64] {
        &self.x[i * self.dim..(i + 1) * self.dim]
    }

    /// Candidate `i`, mutable.
    fn candidate_mut(&mut self, i: usize) -> &mut [f64] {
        &mut self.x[i * self.dim..(i + 1) * self.dim]
    }

    /// A uniform draw in `[0, 1)`.
    pub(crate) fn uniform(&mut self) -> f64 {
        self.rng.random::<f64>()
    }

    /// Clamps candidate `i` into the box (`R(·)`, eq. 10), evaluates it, records it, and
    /// updates the best point. Returns its fitness.
    pub(crate) fn evaluate(&mut self, i: usize, objective: &mut Objective<'_>) -> f64 {
        let dim = self.dim;
        for u in &mut self.x[i * dim..(i + 1) * dim] {
            *u = u.clamp(0.0, 1.0);
        }
        let f = self.evaluate_point_at(i * dim, objective);
        self.fitness[i] = f;
        f
    }

    fn evaluate_point_at(&mut self, offset: usize, objective: &mut Objective<'_>) -> f64 {
        let u = &self.x[offset..offset + self.dim];
        objective.box_to_joints(u, &mut self.joints);
        let f = objective.fitness(&self.joints);
        if f < self.best_fitness {
            self.best_fitness = f;
            self.best.copy_from_slice(u);
        }
        f
    }

    /// Starts a sample: candidate 0 is `start`, the others uniform over the box.
    fn seed_sample(&mut self, objective: &mut Objective<'_>, start: &[f64], start_fitness: f64) {
        self.generation = 0;
        objective.joints_to_box(start, &mut self.best);
        self.best_fitness = start_fitness;
        let best = self.best.clone();
        self.candidate_mut(0).copy_from_slice(&best);
        self.fitness[0] = start_fitness;
        for i in 1..self.size() {
            for d in 0..self.dim {
                self.x[i * self.dim + d] = self.rng.random::<f64>();
            }
            self.evaluate(i, objective);
        }
    }
}

/// One population method: how a generation moves the candidates.
pub(crate) trait Generation {
    /// Called when a sample's population has just been seeded (and evaluated).
    fn start_sample(&mut self, population: &Population);
    /// One generation: move candidates and evaluate them through `population.evaluate`.
    fn generation(&mut self, population: &mut Population, objective: &mut Objective<'_>);
}

/// Runs any [`Generation`] rule as a per-sample solver.
#[derive(Debug)]
pub(crate) struct PopulationSolver<M> {
    method: M,
    params: PopulationParams,
    population: Population,
}

impl<M: Generation> PopulationSolver<M> {
    /// A solver for `dof` joints, seeded with `seed`.
    pub(crate) fn new(method: M, params: PopulationParams, dof: usize, seed: u64) -> Self {
        Self {
            method,
            params,
            population: Population::new(params.size as usize, dof, seed),
        }
    }
}

impl<M: Generation> SampleSolver for PopulationSolver<M> {
    fn round(
        &mut self,
        objective: &mut Objective<'_>,
        start: &[f64],
        start_fitness: f64,
        best: &mut [f64],
        attempt: u32,
    ) -> f64 {
        let pop = &mut self.population;
        if attempt == 0 {
            pop.seed_sample(objective, start, start_fitness);
            self.method.start_sample(pop);
        }
        for _ in 0..self.params.iterations {
            self.method.generation(pop, objective);
            pop.generation += 1;
        }
        if pop.best_fitness < start_fitness {
            objective.box_to_joints(&pop.best, best);
            pop.best_fitness
        } else {
            best.copy_from_slice(start);
            start_fitness
        }
    }
}
