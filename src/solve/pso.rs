//! Particle swarm optimisation with inertia weight and velocity clamping.
//!
//! `v ← w·v + c_p·r₁·(p_i − x) + c_g·r₂·(g − x)`, each component clamped to
//! `±max_velocity` (box widths), then `x ← R(x + v)`; `p_i` is the particle's best, `g`
//! the swarm's best at this sample (the start included). Defaults are the constriction
//! values of Clerc and Kennedy (w = 0.729, c_p = c_g = 1.494).
//!
//! References: J. Kennedy, R. Eberhart, "Particle swarm optimization", ICNN (1995);
//! Y. Shi, R. Eberhart, "A modified particle swarm optimizer", IEEE CEC (1998), for the
//! inertia weight; M. Clerc, J. Kennedy, IEEE Trans. Evol. Comput. 6(1) (2002).

use super::Objective;
use super::population::{Generation, Population, PopulationParams, validate_size};
use crate::validation::{Documented, Limits, Problems, Range};
use serde::{Deserialize, Serialize};

/// Clerc–Kennedy constriction values: inertia and both pulls.
const DEFAULT_INERTIA: f64 = 0.729;
const DEFAULT_PULL: f64 = 1.494;
/// Velocity clamp (box widths per generation) when the request gives none.
const DEFAULT_MAX_VELOCITY: f64 = 0.2;
/// Ranges of the inertia, of each pull and of the velocity clamp.
const INERTIA: Range = Range::closed(0.0, 2.0);
const PULL: Range = Range::closed(0.0, 4.0);
const MAX_VELOCITY: Range = Range::positive(1.0);

/// PSO parameters as a request gives them; absent ones take the defaults.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[cfg_attr(feature = "server", derive(utoipa::ToSchema))]
pub struct PsoRequest {
    /// Candidates per generation; default 20.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub population: Option<u64>,
    /// Generations per round; default 10. The population carries over between rounds at
    /// a sample.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub iterations: Option<u64>,
    /// Inertia weight w; default 0.729.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inertia: Option<f64>,
    /// Pull towards the particle's own best; default 1.494.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cognitive: Option<f64>,
    /// Pull towards the swarm's best; default 1.494.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub social: Option<f64>,
    /// Largest velocity component (box widths per generation); default 0.2.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_velocity: Option<f64>,
}

impl PsoRequest {
    /// The validated parameters; pointers relative to the solver object.
    pub(crate) fn validate(
        &self,
        p: &mut Problems,
        limits: &Limits,
    ) -> Option<(PopulationParams, PsoParams)> {
        let inertia = p.within("/inertia", self.inertia.unwrap_or(DEFAULT_INERTIA), INERTIA);
        let cognitive = p.within("/cognitive", self.cognitive.unwrap_or(DEFAULT_PULL), PULL);
        let social = p.within("/social", self.social.unwrap_or(DEFAULT_PULL), PULL);
        let max_velocity = p.within(
            "/max_velocity",
            self.max_velocity.unwrap_or(DEFAULT_MAX_VELOCITY),
            MAX_VELOCITY,
        );
        let size = validate_size(p, self.population, self.iterations, limits);
        Some((
            size?,
            PsoParams {
                inertia: inertia?,
                cognitive: cognitive?,
                social: social?,
                max_velocity: max_velocity?,
            },
        ))
    }
}

/// The documented bounds of [`PsoRequest`]'s own parameters.
pub(crate) fn documented() -> [Documented; 4] {
    [
        Documented::number("PsoRequest", "inertia", INERTIA),
        Documented::number("PsoRequest", "cognitive", PULL),
        Documented::number("PsoRequest", "social", PULL),
        Documented::number("PsoRequest", "max_velocity", MAX_VELOCITY),
    ]
}

/// Validated PSO parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct PsoParams {
    /// Inertia weight w.
    pub inertia: f64,
    /// Pull towards the particle's own best (c_p).
    pub cognitive: f64,
    /// Pull towards the swarm's best (c_g).
    pub social: f64,
    /// Largest velocity component, in box widths per generation.
    pub max_velocity: f64,
}

/// Velocities and personal bests of the swarm.
#[derive(Debug)]
pub(crate) struct Pso {
    params: PsoParams,
    personal: PersonalBests,
    velocity: Vec<f64>,
}

/// Each particle's best point and fitness: shared by PSO and QPSO.
#[derive(Debug)]
pub(crate) struct PersonalBests {
    /// Best points, row-major like the population.
    pub(crate) x: Vec<f64>,
    /// Their fitness.
    fitness: Vec<f64>,
}

impl PersonalBests {
    /// Room for `size` particles of `dim` joints.
    pub(crate) fn new(size: usize, dim: usize) -> Self {
        Self {
            x: vec![0.0; size * dim],
            fitness: vec![f64::INFINITY; size],
        }
    }

    /// Every particle's best is where it starts.
    pub(crate) fn reset(&mut self, pop: &Population) {
        self.x.copy_from_slice(&pop.x);
        self.fitness.copy_from_slice(&pop.fitness);
    }

    /// Records particle `i` if it improved on its best.
    pub(crate) fn update(&mut self, pop: &Population, i: usize) {
        if pop.fitness[i] < self.fitness[i] {
            self.fitness[i] = pop.fitness[i];
            let dim = pop.dim;
            self.x[i * dim..(i + 1) * dim].copy_from_slice(pop.candidate(i));
        }
    }
}

impl Pso {
    /// A swarm of `size` particles of `dim` joints.
    pub(crate) fn new(params: PsoParams, size: usize, dim: usize) -> Self {
        Self {
            params,
            personal: PersonalBests::new(size, dim),
            velocity: vec![0.0; size * dim],
        }
    }
}

impl Generation for Pso {
    fn start_sample(&mut self, pop: &Population) {
        self.personal.reset(pop);
        self.velocity.iter_mut().for_each(|v| *v = 0.0);
    }

    fn generation(&mut self, pop: &mut Population, objective: &mut Objective<'_>) {
        let p = self.params;
        let dim = pop.dim;
        for i in 0..pop.size() {
            for d in 0..dim {
                let k = i * dim + d;
                let (r1, r2) = (pop.uniform(), pop.uniform());
                let x = pop.x[k];
                let v = p.inertia * self.velocity[k]
                    + p.cognitive * r1 * (self.personal.x[k] - x)
                    + p.social * r2 * (pop.best[d] - x);
                let v = v.clamp(-p.max_velocity, p.max_velocity);
                self.velocity[k] = v;
                pop.x[k] = x + v;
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
        assert_rounds_converge_inside_the_box(&settings(json!({"algorithm": "pso"})));
    }

    #[test]
    fn the_velocity_clamp_must_be_positive() {
        let r = PsoRequest {
            max_velocity: Some(0.0),
            ..PsoRequest::default()
        };
        assert_eq!(
            refused(|p, l| r.validate(p, l)).errors[0].pointer,
            "/max_velocity"
        );
    }
}
