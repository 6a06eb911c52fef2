//! Quantum-behaved particle swarm optimisation.
//!
//! Each particle is drawn around a local attractor `P = φ·p_i + (1 − φ)·g` (φ uniform):
//! `x ← R(P ± β·|m − x|·ln(1/u))`, with `m` the mean of the personal bests (the
//! "mean-best" position), `u` uniform and the sign a fair coin. The
//! contraction–expansion coefficient β (`contraction`) trades exploration (large) for
//! convergence (small); values below about 1.78 converge, 0.5 to 1.0 is the usual range.
//!
//! References: J. Sun, B. Feng, W. Xu, "Particle swarm optimization with particles having
//! quantum behavior", IEEE CEC (2004); J. Sun, W. Xu, B. Feng, "A global search strategy
//! of quantum-behaved particle swarm optimization", IEEE CIS (2004), for the mean best.

use super::Objective;
use super::population::{Generation, Population, PopulationParams, validate_size};
use super::pso::PersonalBests;
use crate::validation::{Documented, Limits, Problems, Range};
use serde::{Deserialize, Serialize};

/// Contraction–expansion coefficient when the request gives none.
const DEFAULT_CONTRACTION: f64 = 0.75;
/// Range of the contraction–expansion coefficient.
const CONTRACTION: Range = Range::positive(2.0);

/// QPSO parameters as a request gives them; absent ones take the defaults.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[cfg_attr(feature = "server", derive(utoipa::ToSchema))]
pub struct QpsoRequest {
    /// Candidates per generation; default 20.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub population: Option<u64>,
    /// Generations per round; default 10. The population carries over between rounds at
    /// a sample.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub iterations: Option<u64>,
    /// Contraction–expansion coefficient β; default 0.75.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub contraction: Option<f64>,
}

impl QpsoRequest {
    /// The validated parameters; pointers relative to the solver object.
    pub(crate) fn validate(
        &self,
        p: &mut Problems,
        limits: &Limits,
    ) -> Option<(PopulationParams, QpsoParams)> {
        let contraction = p.within(
            "/contraction",
            self.contraction.unwrap_or(DEFAULT_CONTRACTION),
            CONTRACTION,
        );
        let size = validate_size(p, self.population, self.iterations, limits);
        Some((
            size?,
            QpsoParams {
                contraction: contraction?,
            },
        ))
    }
}

/// The documented bounds of [`QpsoRequest`]'s own parameters.
pub(crate) fn documented() -> [Documented; 1] {
    [Documented::number(
        "QpsoRequest",
        "contraction",
        CONTRACTION,
    )]
}

/// Validated QPSO parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct QpsoParams {
    /// Contraction–expansion coefficient β.
    pub contraction: f64,
}

/// Personal bests and the mean-best scratch.
#[derive(Debug)]
pub(crate) struct Qpso {
    params: QpsoParams,
    personal: PersonalBests,
    mean_best: Vec<f64>,
}

impl Qpso {
    /// A swarm of `size` particles of `dim` joints.
    pub(crate) fn new(params: QpsoParams, size: usize, dim: usize) -> Self {
        Self {
            params,
            personal: PersonalBests::new(size, dim),
            mean_best: vec![0.0; dim],
        }
    }
}

impl Generation for Qpso {
    fn start_sample(&mut self, pop: &Population) {
        self.personal.reset(pop);
    }

    fn generation(&mut self, pop: &mut Population, objective: &mut Objective<'_>) {
        let (n, dim) = (pop.size(), pop.dim);
        self.mean_best.iter_mut().for_each(|m| *m = 0.0);
        for i in 0..n {
            for d in 0..dim {
                self.mean_best[d] += self.personal.x[i * dim + d] / n as f64;
            }
        }
        for i in 0..n {
            for d in 0..dim {
                let k = i * dim + d;
                let phi = pop.uniform();
                let attractor = phi * self.personal.x[k] + (1.0 - phi) * pop.best[d];
                // 1 − uniform lies in (0, 1], so the logarithm is finite.
                let u = 1.0 - pop.uniform();
                let spread =
                    self.params.contraction * (self.mean_best[d] - pop.x[k]).abs() * (1.0 / u).ln();
                pop.x[k] = if pop.uniform() < 0.5 {
                    attractor + spread
                } else {
                    attractor - spread
                };
            }
            pop.evaluate(i, objective);
            self.personal.update(pop, i);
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
        assert_rounds_converge_inside_the_box(&settings(json!({"algorithm": "qpso"})));
    }

    #[test]
    fn the_contraction_must_be_positive() {
        let r = QpsoRequest {
            contraction: Some(0.0),
            ..QpsoRequest::default()
        };
        assert_eq!(
            refused(|p, l| r.validate(p, l)).errors[0].pointer,
            "/contraction"
        );
    }
}
