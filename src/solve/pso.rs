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
use super::population::{Method, Population};

/// PSO parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PsoParams {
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
pub struct Pso {
    params: PsoParams,
    personal: PersonalBests,
    velocity: Vec<f64>,
}

/// Each particle's best point and fitness: shared by PSO and QPSO.
#[derive(Debug)]
pub struct PersonalBests {
    /// Best points, row-major like the population.
    pub x: Vec<f64>,
    /// Their fitness.
    pub fitness: Vec<f64>,
}

impl PersonalBests {
    /// Room for `size` particles of `dim` joints.
    pub fn new(size: usize, dim: usize) -> Self {
        Self {
            x: vec![0.0; size * dim],
            fitness: vec![f64::INFINITY; size],
        }
    }

    /// Every particle's best is where it starts.
    pub fn reset(&mut self, pop: &Population) {
        self.x.copy_from_slice(&pop.x);
        self.fitness.copy_from_slice(&pop.fitness);
    }

    /// Records particle `i` if it improved on its best.
    pub fn update(&mut self, pop: &Population, i: usize) {
        if pop.fitness[i] < self.fitness[i] {
            self.fitness[i] = pop.fitness[i];
            let dim = pop.dim;
            self.x[i * dim..(i + 1) * dim].copy_from_slice(pop.candidate(i));
        }
    }
}

impl Pso {
    /// A swarm of `size` particles of `dim` joints.
    pub fn new(params: PsoParams, size: usize, dim: usize) -> Self {
        Self {
            params,
            personal: PersonalBests::new(size, dim),
            velocity: vec![0.0; size * dim],
        }
    }
}

impl Method for Pso {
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
