//! Real-coded genetic algorithm: binary tournament selection, blend crossover (BLX-α,
//! α = 0.5), Gaussian mutation and elitism, over the sample's box.
//!
//! Each generation keeps the `elite` fittest candidates unchanged and fills the rest with
//! children: two parents by tournament, each gene blended uniformly from
//! `[min − α·d, max + α·d]` of the parents' genes (`d` their distance) with probability
//! `crossover_rate` (else copied from the first parent), then each gene perturbed by
//! `N(0, mutation_scale²)` with probability `mutation_rate`, clamped into the box.
//!
//! References: D. E. Goldberg, *Genetic Algorithms in Search, Optimization and Machine
//! Learning* (1989); L. J. Eshelman, J. D. Schaffer, "Real-coded genetic algorithms and
//! interval-schemata", FOGA 2 (1993), for BLX-α.

use super::Objective;
use super::population::{Method, Population};
use rand::Rng;
use rand_distr::StandardNormal;

/// GA parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GaParams {
    /// Probability that a child blends its parents rather than copying one.
    pub crossover_rate: f64,
    /// Probability that a gene is mutated.
    pub mutation_rate: f64,
    /// Standard deviation of a mutation, as a fraction of the box width.
    pub mutation_scale: f64,
    /// Candidates carried unchanged into the next generation.
    pub elite: u32,
}

/// BLX-α's α.
const BLEND_ALPHA: f64 = 0.5;

/// The GA's state between generations.
#[derive(Debug)]
pub struct Ga {
    params: GaParams,
    next: Vec<f64>,
    order: Vec<usize>,
}

impl Ga {
    /// A GA for `size` candidates of `dim` joints.
    pub fn new(params: GaParams, size: usize, dim: usize) -> Self {
        Self {
            params,
            next: vec![0.0; size * dim],
            order: (0..size).collect(),
        }
    }

    fn tournament(pop: &mut Population) -> usize {
        let n = pop.size();
        let a = pop.rng.random_range(0..n);
        let b = pop.rng.random_range(0..n);
        if pop.fitness[a] <= pop.fitness[b] {
            a
        } else {
            b
        }
    }
}

impl Method for Ga {
    fn start_sample(&mut self, _: &Population) {}

    fn generation(&mut self, pop: &mut Population, objective: &mut Objective<'_>) {
        let (n, dim) = (pop.size(), pop.dim);
        let elite = (self.params.elite as usize).min(n);
        self.order
            .sort_by(|&a, &b| pop.fitness[a].total_cmp(&pop.fitness[b]));
        let mut elite_fitness = Vec::with_capacity(elite);
        for (slot, &i) in self.order.iter().take(elite).enumerate() {
            self.next[slot * dim..(slot + 1) * dim].copy_from_slice(pop.candidate(i));
            elite_fitness.push(pop.fitness[i]);
        }
        for child in elite..n {
            let (a, b) = (Self::tournament(pop), Self::tournament(pop));
            let blend = pop.uniform() < self.params.crossover_rate;
            for d in 0..dim {
                let (ga, gb) = (pop.x[a * dim + d], pop.x[b * dim + d]);
                let mut g = if blend {
                    let (lo, hi) = (ga.min(gb), ga.max(gb));
                    let spread = BLEND_ALPHA * (hi - lo);
                    lo - spread + pop.uniform() * (hi - lo + 2.0 * spread)
                } else {
                    ga
                };
                if pop.uniform() < self.params.mutation_rate {
                    let z: f64 = pop.rng.sample(StandardNormal);
                    g += self.params.mutation_scale * z;
                }
                self.next[child * dim + d] = g;
            }
        }
        pop.x.copy_from_slice(&self.next);
        for (i, f) in elite_fitness.into_iter().enumerate() {
            pop.fitness[i] = f;
        }
        for i in elite..n {
            pop.evaluate(i, objective);
        }
    }
}
