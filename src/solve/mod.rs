//! One trait for "the best joints for this sample inside this box", and one file per
//! method, each owning its request parameters, defaults, ranges and validation. The
//! plan loop ([`mod@crate::plan`]) owns time, the box, the accept rule and the round cap; a
//! solver only searches.
//!
//! Every candidate a solver evaluates goes through the sample's objective
//! (`objective.rs`), which clamps it into the box (the paper's searching limit `R(·)`,
//! eq. 10), counts forward-kinematics evaluations, and prices the workspace constraint.
//! Because a round's answer is never worse than its start and the start always satisfies
//! the workspace, no accepted sample can leave the workspace.
//!
//! What a library user sees is the request side: [`SolverRequest`] (the `solver` member
//! of a plan request), [`Algorithm`] and each algorithm's parameter struct.

mod bas;
mod dls;
mod firefly;
mod ga;
mod objective;
mod population;
mod pso;
mod qpso;
mod redundancy;
mod settings;
mod task_jacobian;
mod task_space;

pub use bas::{BasRequest, Directions};
pub use dls::DlsRequest;
pub use firefly::FireflyRequest;
pub use ga::GaRequest;
pub use pso::PsoRequest;
pub use qpso::QpsoRequest;
pub use redundancy::{Redundancy, RedundancyObjective, RedundancyRequest};
pub use settings::{Algorithm, MethodRequest, SolverCommon, SolverRequest};

pub(crate) use objective::{Objective, Workspace};
pub(crate) use settings::{AcceptRule, Budget, SolverSettings, documented};
pub(crate) use task_space::TaskSpace;

use population::{Generation, PopulationParams, PopulationSolver};

/// A per-sample search method.
pub(crate) trait SampleSolver {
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

    /// The fitness of `q`, a candidate start of this sample's first round (one
    /// evaluation). A solver that needs more there than the fitness may keep it for a
    /// round that starts at `q`: DLS keeps the Jacobian, which gives the fitness too.
    fn price_start(&mut self, objective: &mut Objective<'_>, q: &[f64]) -> f64 {
        objective.fitness(q)
    }

    /// Whether every step this solver takes lies in the task directions (the row space
    /// of the task Jacobian), so that its samples carry no drift in the null space, and
    /// the plan may predict them to second order (`crate::plan`'s search).
    fn moves_in_task_directions_only(&self) -> bool {
        false
    }

    /// Whether a round repeated from the same start gives the same answer. The plan loop
    /// stops retrying such a solver after a round that did not improve.
    fn is_deterministic(&self) -> bool {
        false
    }
}

impl SolverSettings {
    /// A solver for a robot with `dof` joints, seeded with `seed`.
    pub(crate) fn build(&self, dof: usize, seed: u64) -> Box<dyn SampleSolver> {
        fn swarm<M: Generation + 'static>(
            method: M,
            size: PopulationParams,
            dof: usize,
            seed: u64,
        ) -> Box<dyn SampleSolver> {
            Box::new(PopulationSolver::new(method, size, dof, seed))
        }
        let n = |s: &PopulationParams| s.size as usize;
        match self {
            SolverSettings::Bas(p) => Box::new(bas::Bas::new(p.clone(), dof, seed)),
            SolverSettings::Dls(p) => Box::new(dls::Dls::new(p.clone(), dof)),
            SolverSettings::Ga(s, p) => swarm(ga::Ga::new(*p, n(s), dof), *s, dof, seed),
            SolverSettings::Pso(s, p) => swarm(pso::Pso::new(*p, n(s), dof), *s, dof, seed),
            SolverSettings::Firefly(s, p) => {
                swarm(firefly::Firefly::new(*p, n(s), dof), *s, dof, seed)
            }
            SolverSettings::Qpso(s, p) => swarm(qpso::Qpso::new(*p, n(s), dof), *s, dof, seed),
        }
    }
}

/// A damped-least-squares solver with its default settings for error band `band` (m):
/// what finds a pose outside the plan loop, where the box is the position limits.
pub(crate) fn dls_solver(dof: usize, band: f64) -> Box<dyn SampleSolver> {
    Box::new(dls::Dls::new(dls::DlsParams::defaults(band), dof))
}

#[cfg(test)]
pub(crate) mod testing {
    //! What the solvers' unit tests share: a 7-joint arm, a box around its home pose and
    //! a target inside it, and the check that rounds only improve, stay in the box and
    //! get close.

    use super::*;
    use crate::RobotLibrary;
    use crate::validation::Limits;

    /// The errors of a validation that must fail (every field it refused, relative to the
    /// solver object).
    pub(crate) fn refused<T>(
        validate: impl FnOnce(&mut crate::validation::Problems, &Limits) -> Option<T>,
    ) -> crate::ValidationError {
        let mut p = crate::validation::Problems::default();
        assert!(validate(&mut p, &Limits::default()).is_none(), "accepted");
        p.finish().expect_err("refused with errors")
    }

    /// The settings `solver` (a solver object) validates into.
    pub(crate) fn settings(solver: serde_json::Value) -> SolverSettings {
        let request = SolverRequest::from_object(&solver).expect("solver object");
        let mut p = crate::validation::Problems::default();
        let (_, settings) = request
            .validate(&mut p, &Limits::default())
            .expect("valid settings");
        settings
    }

    /// From a start far from the target, 30 rounds lower the error by four orders of
    /// magnitude, and every round's answer lies inside the box, is never worse than its
    /// start, and has the fitness the round returns.
    pub(crate) fn assert_rounds_converge_inside_the_box(settings: &SolverSettings) {
        let lib = RobotLibrary::built_in().expect("robots");
        let robot = lib.get("kuka-iiwa7-r800").expect("robot");
        let chain = robot.chain();
        let home = robot.home().to_vec();
        // A target the arm reaches by moving every joint 0.2 rad.
        let goal: Vec<f64> = home.iter().map(|q| q + 0.2).collect();
        let target = chain.position(&goal);
        let lower: Vec<f64> = home.iter().map(|q| q - 0.3).collect();
        let upper: Vec<f64> = home.iter().map(|q| q + 0.3).collect();
        let mut solver = settings.build(7, 7);
        let mut objective = Objective::new(chain, target, &lower, &upper, None);
        let mut current = home.clone();
        let start_fitness = objective.fitness(&current);
        let mut fitness = start_fitness;
        let mut best = vec![0.0; 7];
        for attempt in 0..30 {
            let f = solver.round(&mut objective, &current, fitness, &mut best, attempt);
            assert!(f <= fitness, "{settings:?}: a round made things worse");
            for (i, q) in best.iter().enumerate() {
                assert!(
                    (lower[i]..=upper[i]).contains(q),
                    "{settings:?}: joint {i} = {q} left its box"
                );
            }
            // To the rounding of the tip: DLS prices through its Jacobian's walk.
            let again = objective.fitness(&best);
            assert!(
                (f.sqrt() - again.sqrt()).abs() <= 1e-12,
                "{settings:?}: fitness {f} against {again}"
            );
            current.copy_from_slice(&best);
            fitness = f;
        }
        assert!(
            fitness < start_fitness * 1e-4,
            "{settings:?}: error only fell from {} to {} m",
            start_fitness.sqrt(),
            fitness.sqrt()
        );
    }
}
