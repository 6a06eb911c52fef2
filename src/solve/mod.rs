//! One trait for "the best joints for this sample inside this box", and one file per
//! method. The plan loop ([`crate::plan`]) owns time, the box, the accept rule and the
//! round cap; a solver only searches.
//!
//! Every candidate a solver evaluates goes through [`Objective`], which clamps it into
//! the box (the paper's searching limit `R(·)`, eq. 10), counts forward-kinematics
//! evaluations, and prices the workspace constraint. Because a round's answer is never
//! worse than its start and the start always satisfies the workspace, no accepted sample
//! can leave the workspace.

mod bas;
mod dls;
mod firefly;
mod ga;
mod population;
mod pso;
mod qpso;

pub use bas::{Bas, BasParams};
pub use dls::{Dls, DlsParams};
pub use firefly::{Firefly, FireflyParams};
pub use ga::{Ga, GaParams};
pub use population::{Method, Population, PopulationParams, PopulationSolver};
pub use pso::{Pso, PsoParams};
pub use qpso::{Qpso, QpsoParams};

use crate::kinematics::Chain;
use crate::task::Workspace;
use nalgebra::Vector3;

/// Added to the fitness of a point outside the workspace. Larger than any squared
/// distance a validated task can produce (coordinates are bounded by
/// [`crate::task::MAX_COORDINATE_M`] and robots by their link lengths), so every point
/// inside the workspace beats every point outside it.
const OUTSIDE_PENALTY: f64 = 1e12;

/// A validated solver choice with its parameters.
#[derive(Debug, Clone, PartialEq)]
pub enum SolverSettings {
    /// Beetle Antennae Search, the paper's method.
    Bas(BasParams),
    /// Damped least squares on the position Jacobian, the conventional baseline.
    Dls(DlsParams),
    /// A population method of the paper's comparison.
    Population(PopulationParams, PopulationMethod),
}

/// The population methods the paper compares BAS against.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PopulationMethod {
    /// Real-coded genetic algorithm.
    Ga(GaParams),
    /// Particle swarm optimisation.
    Pso(PsoParams),
    /// Firefly algorithm.
    Firefly(FireflyParams),
    /// Quantum-behaved PSO.
    Qpso(QpsoParams),
}

impl SolverSettings {
    /// The algorithm's name as used in requests (`bas`, `dls`).
    pub fn algorithm(&self) -> &'static str {
        match self {
            SolverSettings::Bas(_) => "bas",
            SolverSettings::Dls(_) => "dls",
            SolverSettings::Population(_, PopulationMethod::Ga(_)) => "ga",
            SolverSettings::Population(_, PopulationMethod::Pso(_)) => "pso",
            SolverSettings::Population(_, PopulationMethod::Firefly(_)) => "firefly",
            SolverSettings::Population(_, PopulationMethod::Qpso(_)) => "qpso",
        }
    }

    /// A solver for a robot with `dof` joints, seeded with `seed`.
    pub fn build(&self, dof: usize, seed: u64) -> Box<dyn SampleSolver> {
        match self {
            SolverSettings::Bas(p) => Box::new(Bas::new(p.clone(), dof, seed)),
            SolverSettings::Dls(p) => Box::new(Dls::new(p.clone(), dof)),
            SolverSettings::Population(pop, method) => {
                let n = pop.size as usize;
                match *method {
                    PopulationMethod::Ga(p) => {
                        Box::new(PopulationSolver::new(Ga::new(p, n, dof), *pop, dof, seed))
                    }
                    PopulationMethod::Pso(p) => {
                        Box::new(PopulationSolver::new(Pso::new(p, n, dof), *pop, dof, seed))
                    }
                    PopulationMethod::Firefly(p) => Box::new(PopulationSolver::new(
                        Firefly::new(p, n, dof),
                        *pop,
                        dof,
                        seed,
                    )),
                    PopulationMethod::Qpso(p) => {
                        Box::new(PopulationSolver::new(Qpso::new(p, n, dof), *pop, dof, seed))
                    }
                }
            }
        }
    }
}

/// When the plan loop accepts a sample (Algorithm 1, line 16) and when it gives up.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AcceptRule {
    /// Accept when the position error is at most this (m).
    pub error_band: f64,
    /// Rounds per sample before the best point is taken and the sample flagged.
    pub max_rounds: u32,
    /// Spend exactly this much per sample instead of stopping at the band (the paper's
    /// equal-budget comparison); the rounds are still capped by `max_rounds`.
    pub budget: Option<Budget>,
}

/// A per-sample budget for equal-budget comparisons.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Budget {
    /// At least this many forward-kinematics evaluations (whole rounds: the last round
    /// may pass it).
    Evaluations(u64),
    /// Rounds until this much wall time has passed at the sample.
    Time(std::time::Duration),
}

/// A per-sample search method.
pub trait SampleSolver {
    /// One round of search for the sample that `objective` describes, from `start`
    /// (inside the box, fitness `start_fitness`). Leaves the best point seen, `start`
    /// included, in `best` and returns its fitness, so a round never makes things worse.
    /// `attempt` counts the rounds already spent on this sample (0 for the first).
    fn round(
        &mut self,
        objective: &mut Objective<'_>,
        start: &[f64],
        start_fitness: f64,
        best: &mut [f64],
        attempt: u32,
    ) -> f64;

    /// Whether a round repeated from the same start gives the same answer. The plan loop
    /// stops retrying such a solver after a round that did not improve.
    fn is_deterministic(&self) -> bool {
        false
    }
}

/// The objective of one sample (eq. 4) inside its box: squared distance from the
/// target, plus a penalty outside the workspace.
#[derive(Debug)]
pub struct Objective<'a> {
    chain: &'a Chain,
    target: Vector3<f64>,
    lower: &'a [f64],
    upper: &'a [f64],
    workspace: Option<&'a crate::task::Workspace>,
    evaluations: u64,
}

impl<'a> Objective<'a> {
    /// The objective for reaching `target` with joints in `[lower, upper]`.
    pub fn new(
        chain: &'a Chain,
        target: Vector3<f64>,
        lower: &'a [f64],
        upper: &'a [f64],
        workspace: Option<&'a Workspace>,
    ) -> Self {
        Self {
            chain,
            target,
            lower,
            upper,
            workspace,
            evaluations: 0,
        }
    }

    /// The target position (m).
    pub fn target(&self) -> Vector3<f64> {
        self.target
    }

    /// Forward-kinematics evaluations so far.
    pub fn evaluations(&self) -> u64 {
        self.evaluations
    }

    /// Prices an end-effector position: `‖p_d − p‖²`, plus the workspace penalty.
    #[inline]
    fn price(&self, p: &Vector3<f64>) -> f64 {
        let o = (self.target - p).norm_squared();
        match self.workspace {
            Some(w) => {
                let out = w.excess_squared(p);
                if out > 0.0 {
                    o + OUTSIDE_PENALTY + out
                } else {
                    o
                }
            }
            None => o,
        }
    }

    /// Fitness of `q` (one forward-kinematics evaluation).
    #[inline]
    pub fn fitness(&mut self, q: &[f64]) -> f64 {
        self.evaluations += 1;
        self.price(&self.chain.position(q))
    }

    /// `out = R(base + scale·dir)`: a point along `dir`, clamped into the box (eq. 10).
    #[inline]
    pub fn clamped_step(&self, base: &[f64], dir: &[f64], scale: f64, out: &mut [f64]) {
        let bounds = self.lower.iter().zip(self.upper);
        for (((o, &b), &d), (&lo, &hi)) in out.iter_mut().zip(base).zip(dir).zip(bounds) {
            // max/min rather than clamp: clamp panics on lo > hi, which validation excludes.
            *o = (b + scale * d).max(lo).min(hi);
        }
    }

    /// Joints from box coordinates: `q = lower + u·(upper − lower)`, kept inside the box
    /// against rounding.
    #[inline]
    pub fn from_unit(&self, u: &[f64], q: &mut [f64]) {
        let bounds = self.lower.iter().zip(self.upper);
        for ((q, &u), (&lo, &hi)) in q.iter_mut().zip(u).zip(bounds) {
            *q = (lo + u * (hi - lo)).max(lo).min(hi);
        }
    }

    /// Box coordinates of joints inside the box; 0 for a joint whose box has no width.
    pub fn to_unit(&self, q: &[f64], u: &mut [f64]) {
        let bounds = self.lower.iter().zip(self.upper);
        for ((u, &q), (&lo, &hi)) in u.iter_mut().zip(q).zip(bounds) {
            let w = hi - lo;
            *u = if w > 0.0 {
                ((q - lo) / w).clamp(0.0, 1.0)
            } else {
                0.0
            };
        }
    }

    /// End-effector position and position Jacobian columns at `q` (counted as one
    /// forward-kinematics evaluation).
    pub fn jacobian(&mut self, q: &[f64], columns: &mut [Vector3<f64>]) -> Vector3<f64> {
        self.evaluations += 1;
        self.chain.position_jacobian(q, columns)
    }
}
