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
use super::population::{Generation, Population, PopulationParams, validate_size};
use crate::validation::{Documented, Limits, Problems, Range};
use serde::{Deserialize, Serialize};

/// Defaults: randomisation α (box widths), attractiveness β₀, absorption γ.
const DEFAULT_ALPHA: f64 = 0.2;
const DEFAULT_BETA0: f64 = 1.0;
const DEFAULT_GAMMA: f64 = 1.0;
/// Ranges of α, β₀ and γ.
const ALPHA: Range = Range::closed(0.0, 1.0);
const BETA0: Range = Range::closed(0.0, 2.0);
const GAMMA: Range = Range::closed(0.0, 1e3);

/// Firefly parameters as a request gives them; absent ones take the defaults.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[cfg_attr(feature = "server", derive(utoipa::ToSchema))]
pub struct FireflyRequest {
    /// Candidates per generation; default 20.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub population: Option<u64>,
    /// Generations per round; default 10. The population carries over between rounds at
    /// a sample.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub iterations: Option<u64>,
    /// Randomisation α (box widths), decaying 0.97 per generation; default 0.2.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub alpha: Option<f64>,
    /// Attractiveness β₀ at distance 0; default 1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub beta0: Option<f64>,
    /// Light absorption γ (per squared box width); default 1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gamma: Option<f64>,
}

impl FireflyRequest {
    /// The validated parameters; pointers relative to the solver object.
    pub(crate) fn validate(
        &self,
        p: &mut Problems,
        limits: &Limits,
    ) -> Option<(PopulationParams, FireflyParams)> {
        let alpha = p.within("/alpha", self.alpha.unwrap_or(DEFAULT_ALPHA), ALPHA);
        let beta0 = p.within("/beta0", self.beta0.unwrap_or(DEFAULT_BETA0), BETA0);
        let gamma = p.within("/gamma", self.gamma.unwrap_or(DEFAULT_GAMMA), GAMMA);
        let size = validate_size(p, self.population, self.iterations, limits);
        Some((
            size?,
            FireflyParams {
                alpha: alpha?,
                beta0: beta0?,
                gamma: gamma?,
            },
        ))
    }
}

/// The documented bounds of [`FireflyRequest`]'s own parameters.
pub(crate) fn documented() -> [Documented; 3] {
    [
        Documented::number("FireflyRequest", "alpha", ALPHA),
        Documented::number("FireflyRequest", "beta0", BETA0),
        Documented::number("FireflyRequest", "gamma", GAMMA),
    ]
}

/// Validated firefly parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct FireflyParams {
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
pub(crate) struct Firefly {
    params: FireflyParams,
    previous: Vec<f64>,
    previous_fitness: Vec<f64>,
}

impl Firefly {
    /// A swarm of `size` fireflies of `dim` joints.
    pub(crate) fn new(params: FireflyParams, size: usize, dim: usize) -> Self {
        Self {
            params,
            previous: vec![0.0; size * dim],
            previous_fitness: vec![0.0; size],
        }
    }
}

impl Generation for Firefly {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solve::testing::{assert_rounds_converge_inside_the_box, refused, settings};
    use serde_json::json;

    #[test]
    fn rounds_converge_inside_the_box() {
        assert_rounds_converge_inside_the_box(&settings(json!({"algorithm": "firefly"})));
    }

    #[test]
    fn a_population_needs_two_fireflies() {
        let r = FireflyRequest {
            population: Some(1),
            ..FireflyRequest::default()
        };
        let e = refused(|p, l| r.validate(p, l));
        assert_eq!(e.errors[0].pointer, "/population");
        assert!(e.errors[0].message.contains("[2, 1000]"), "{e}");
    }
}
