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
use super::population::{Generation, Population, PopulationParams, validate_size};
use crate::validation::{Count, Documented, Limits, Problems, Range};
use rand::Rng;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

/// Defaults: crossover probability, per-gene mutation probability, mutation standard
/// deviation (box widths), elite count.
const DEFAULT_CROSSOVER: f64 = 0.9;
const DEFAULT_MUTATION_RATE: f64 = 0.1;
const DEFAULT_MUTATION_SCALE: f64 = 0.1;
const DEFAULT_ELITE: u64 = 2;
/// Range of a probability.
const PROBABILITY: Range = Range::closed(0.0, 1.0);
/// Range of the mutation scale (box widths).
const MUTATION_SCALE: Range = Range::positive(1.0);
/// Widest elite range: one less than the largest population.
const ELITE: Count = Count::new(0, 999);

/// GA parameters as a request gives them; absent ones take the defaults.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[cfg_attr(feature = "server", derive(utoipa::ToSchema))]
pub struct GaRequest {
    /// Candidates per generation; default 20.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub population: Option<u64>,
    /// Generations per round; default 10. The population carries over between rounds at
    /// a sample.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub iterations: Option<u64>,
    /// Probability that a child blends its parents (BLX-0.5); default 0.9.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub crossover_rate: Option<f64>,
    /// Probability that a gene mutates; default 0.1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mutation_rate: Option<f64>,
    /// Mutation standard deviation (box widths); default 0.1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mutation_scale: Option<f64>,
    /// Candidates carried unchanged into the next generation (fewer than `population`); default 2.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub elite: Option<u64>,
}

impl GaRequest {
    /// The validated parameters; pointers relative to the solver object.
    pub(crate) fn validate(
        &self,
        p: &mut Problems,
        limits: &Limits,
    ) -> Option<(PopulationParams, GaParams)> {
        let crossover = p.within(
            "/crossover_rate",
            self.crossover_rate.unwrap_or(DEFAULT_CROSSOVER),
            PROBABILITY,
        );
        let mutation = p.within(
            "/mutation_rate",
            self.mutation_rate.unwrap_or(DEFAULT_MUTATION_RATE),
            PROBABILITY,
        );
        let scale = p.within(
            "/mutation_scale",
            self.mutation_scale.unwrap_or(DEFAULT_MUTATION_SCALE),
            MUTATION_SCALE,
        );
        let size = validate_size(p, self.population, self.iterations, limits);
        let elite = match size {
            Some(s) => p.count(
                "/elite",
                self.elite.unwrap_or(DEFAULT_ELITE),
                Count::new(0, u64::from(s.size) - 1),
            ),
            None => None,
        };
        Some((
            size?,
            GaParams {
                crossover_rate: crossover?,
                mutation_rate: mutation?,
                mutation_scale: scale?,
                elite: elite? as u32,
            },
        ))
    }
}

/// The documented bounds of [`GaRequest`]'s own parameters.
pub(crate) fn documented() -> [Documented; 4] {
    [
        Documented::number("GaRequest", "crossover_rate", PROBABILITY),
        Documented::number("GaRequest", "mutation_rate", PROBABILITY),
        Documented::number("GaRequest", "mutation_scale", MUTATION_SCALE),
        Documented::count("GaRequest", "elite", ELITE),
    ]
}

/// Validated GA parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct GaParams {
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
pub(crate) struct Ga {
    params: GaParams,
    next: Vec<f64>,
    order: Vec<usize>,
}

impl Ga {
    /// A GA for `size` candidates of `dim` joints.
    pub(crate) fn new(params: GaParams, size: usize, dim: usize) -> Self {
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

impl Generation for Ga {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solve::testing::{assert_rounds_converge_inside_the_box, refused, settings};
    use serde_json::json;

    #[test]
    fn rounds_converge_inside_the_box() {
        assert_rounds_converge_inside_the_box(&settings(json!({"algorithm": "ga", "seed": 7})));
    }

    #[test]
    fn the_elite_must_leave_room_for_children() {
        let r = GaRequest {
            population: Some(10),
            elite: Some(10),
            ..GaRequest::default()
        };
        let e = refused(|p, l| r.validate(p, l));
        assert_eq!(e.errors[0].pointer, "/elite");
        assert!(e.errors[0].message.contains("[0, 9]"), "{e}");
    }
}
