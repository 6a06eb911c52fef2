//! The firefly algorithm: each firefly moves towards every brighter one with an
//! attractiveness that decays with distance, plus a random walk.
//!
//! For fireflies `i` and brighter `j` (lower fitness, as of the previous generation):
//! `x_i ← x_i + β₀·e^{−γ r²}·(x_j − x_i) + α_t·(ε − ½)`, ε uniform per joint, `r` the
//! distance in box coordinates; then `x_i` is clamped and evaluated once. The brightest
//! firefly only walks randomly. The randomisation `α_t = α·0.97^t` shrinks with the
//! generations t at the sample, as Yang recommends, so the swarm can settle.
//!
//! References: X.-S. Yang, *Nature-Inspired Metaheuristic Algorithms* (2008), ch. 10;
//! X.-S. Yang, "Firefly algorithms for multimodal optimization", SAGA (2009).

use super::Objective;
use super::population::{Method, Population};

/// Firefly parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FireflyParams {
    /// Randomisation α (box widths) at a sample's first generation.
    pub alpha: f64,
    /// Attractiveness β₀ at distance 0.
    pub beta0: f64,
    /// Light absorption γ (per squared box width).
    pub gamma: f64,
}

/// Per-generation decay of α.
const ALPHA_DECAY: f64 = 0.97;

/// The previous generation's positions and brightness.
#[derive(Debug)]
pub struct Firefly {
    params: FireflyParams,
    previous: Vec<f64>,
    previous_fitness: Vec<f64>,
}

impl Firefly {
    /// A swarm of `size` fireflies of `dim` joints.
    pub fn new(params: FireflyParams, size: usize, dim: usize) -> Self {
        Self {
            params,
            previous: vec![0.0; size * dim],
            previous_fitness: vec![0.0; size],
        }
    }
}

impl Method for Firefly {
    fn start_sample(&mut self, _: &Population) {}

    fn generation(&mut self, pop: &mut Population, objective: &mut Objective<'_>) {
        let (n, dim) = (pop.size(), pop.dim);
        self.previous.copy_from_slice(&pop.x);
        self.previous_fitness.copy_from_slice(&pop.fitness);
        let alpha = self.params.alpha * ALPHA_DECAY.powi(pop.generation as i32);
        for i in 0..n {
            for j in 0..n {
                if self.previous_fitness[j] >= self.previous_fitness[i] {
                    continue;
                }
                let (xi, xj) = (
                    &pop.x[i * dim..(i + 1) * dim],
                    &self.previous[j * dim..(j + 1) * dim],
                );
                let r2: f64 = xi.iter().zip(xj).map(|(a, b)| (a - b) * (a - b)).sum();
                let beta = self.params.beta0 * (-self.params.gamma * r2).exp();
                for d in 0..dim {
                    let k = i * dim + d;
                    pop.x[k] += beta * (self.previous[j * dim + d] - pop.x[k]);
                }
            }
            for d in 0..dim {
                let e = pop.uniform();
                pop.x[i * dim + d] += alpha * (e - 0.5);
            }
            pop.evaluate(i, objective);
        }
    }
}
