//! Damped least squares on the task Jacobian (Levenberg–Marquardt style), clamped into
//! the same box as BAS: the conventional velocity-level method the paper argues against,
//! kept as the honest baseline for speed, accuracy and smoothness. The Jacobian is the
//! position's (3×n), or the pose's (6×n, 5×n with a free axis) when the path asks an
//! orientation (`task_jacobian.rs`).
//!
//! Each iteration takes the minimum-norm damped step `Δθ = Jᵀ(JJᵀ + μ²I)⁻¹e` toward the
//! target, clamps `θ + Δθ` into the box, and halves the step (up to four times) when the
//! clamped point is not better. The minimum-norm step never moves joints in the
//! Jacobian's null space, which is why DLS trajectories are smooth on redundant arms.
//!
//! Every point DLS evaluates, its start and each trial, is evaluated with its Jacobian,
//! whose walk along the chain gives the fitness too: an accepted trial's Jacobian is the
//! next iteration's, so an iteration costs one evaluation, not a Jacobian and a position
//! one after the other.
//!
//! Reference: C. W. Wampler, "Manipulator Inverse Kinematic Solutions Based on Vector
//! Formulations and Damped Least-Squares Methods", IEEE Trans. SMC 16(1), 1986;
//! S. R. Buss, "Introduction to Inverse Kinematics with Jacobian Transpose, Pseudoinverse
//! and Damped Least Squares methods" (2004).

use super::objective::same_bits;
use super::task_jacobian::TaskJacobian;
use super::{Objective, SampleSolver};
use crate::validation::{Count, Documented, Limits, Problems, Range};
use serde::{Deserialize, Serialize};

/// Halvings of a step that made things worse before the round gives up.
const MAX_HALVINGS: u32 = 4;
/// Damping μ (m) when the request gives none.
const DEFAULT_DAMPING_M: f64 = 0.01;
/// Gauss–Newton iterations per round when the request gives none.
const DEFAULT_ITERATIONS: u64 = 20;
/// Range of the damping (m).
const DAMPING: Range = Range::positive(10.0);
/// Each round stops iterating at this fraction of the error band.
const TOLERANCE_OF_BAND: f64 = 0.01;

/// DLS parameters as a request gives them; absent ones take the defaults.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[cfg_attr(feature = "server", derive(utoipa::ToSchema))]
pub struct DlsRequest {
    /// Damping μ (m) in `Δθ = Jᵀ(JJᵀ + μ²I)⁻¹e`; default 0.01. Larger is steadier near
    /// singularities, smaller converges faster.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub damping: Option<f64>,
    /// Gauss–Newton iterations per round; default 20. Each round stops early at 1% of
    /// the error band.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub iterations: Option<u64>,
}

impl DlsRequest {
    /// The validated parameters for error band `band` (`None` when the band itself is
    /// invalid); pointers relative to the solver object.
    pub(crate) fn validate(
        &self,
        p: &mut Problems,
        limits: &Limits,
        band: Option<f64>,
    ) -> Option<DlsParams> {
        let damping = p.within(
            "/damping",
            self.damping.unwrap_or(DEFAULT_DAMPING_M),
            DAMPING,
        );
        let iterations = p.count(
            "/iterations",
            self.iterations.unwrap_or(DEFAULT_ITERATIONS),
            Count::new(1, limits.max_iterations),
        );
        Some(DlsParams {
            damping: damping?,
            iterations: iterations? as u32,
            tolerance: band? * TOLERANCE_OF_BAND,
        })
    }
}

/// The documented bounds of [`DlsRequest`].
pub(crate) fn documented(limits: &Limits) -> [Documented; 2] {
    [
        Documented::number("DlsRequest", "damping", DAMPING),
        Documented::count(
            "DlsRequest",
            "iterations",
            Count::new(1, limits.max_iterations),
        ),
    ]
}

/// Validated DLS parameters.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct DlsParams {
    /// Damping μ (m): larger is steadier near singularities, smaller converges faster.
    pub damping: f64,
    /// Iterations per round.
    pub iterations: u32,
    /// Stop iterating once the error is at most this (m).
    pub tolerance: f64,
}

impl DlsParams {
    /// The defaults, for error band `band` (m).
    pub(crate) fn defaults(band: f64) -> Self {
        Self {
            damping: DEFAULT_DAMPING_M,
            iterations: DEFAULT_ITERATIONS as u32,
            tolerance: band * TOLERANCE_OF_BAND,
        }
    }

    /// Stops each round at the same fraction of a new band.
    pub(crate) fn set_band(&mut self, band: f64) {
        self.tolerance = band * TOLERANCE_OF_BAND;
    }
}

/// The DLS solver with its scratch space.
#[derive(Debug)]
pub(crate) struct Dls {
    params: DlsParams,
    /// The Jacobian at the round's current point.
    jacobian: TaskJacobian,
    /// The Jacobian at the trial point.
    at_trial: TaskJacobian,
    /// The start [`Dls::jacobian`] was evaluated at by [`SampleSolver::price_start`],
    /// and whether it still is (until the next round takes it).
    priced_at: Vec<f64>,
    priced: bool,
    step: Vec<f64>,
    trial: Vec<f64>,
}

impl Dls {
    /// A DLS solver for `dof` joints.
    pub(crate) fn new(params: DlsParams, dof: usize) -> Self {
        Self {
            params,
            jacobian: TaskJacobian::new(dof),
            at_trial: TaskJacobian::new(dof),
            priced_at: vec![0.0; dof],
            priced: false,
            step: vec![0.0; dof],
            trial: vec![0.0; dof],
        }
    }
}

impl SampleSolver for Dls {
    fn round(
        &mut self,
        objective: &mut Objective<'_>,
        start: &[f64],
        start_fitness: f64,
        best: &mut [f64],
        _attempt: u32,
    ) -> f64 {
        best.copy_from_slice(start);
        let mut fitness = start_fitness;
        let mu2 = self.params.damping * self.params.damping;
        let tol2 = self.params.tolerance * self.params.tolerance;
        // The Jacobian at the start, when the search priced the start through this solver.
        let mut known = std::mem::take(&mut self.priced) && same_bits(&self.priced_at, start);
        for _ in 0..self.params.iterations {
            if fitness <= tol2 {
                break;
            }
            if !known {
                objective.task_jacobian(best, &mut self.jacobian);
            }
            if !self.jacobian.damped_step(mu2, &mut self.step) {
                break;
            }
            let mut scale = 1.0;
            known = false;
            for _ in 0..=MAX_HALVINGS {
                objective.clamped_step(best, &self.step, scale, &mut self.trial);
                let f = objective.fitness_and_jacobian(&self.trial, &mut self.at_trial);
                if f < fitness {
                    fitness = f;
                    best.copy_from_slice(&self.trial);
                    std::mem::swap(&mut self.jacobian, &mut self.at_trial);
                    known = true;
                    break;
                }
                scale *= 0.5;
            }
            if !known {
                break;
            }
        }
        fitness
    }

    fn price_start(&mut self, objective: &mut Objective<'_>, q: &[f64]) -> f64 {
        let f = objective.fitness_and_jacobian(q, &mut self.jacobian);
        self.priced_at.copy_from_slice(q);
        self.priced = true;
        f
    }

    /// The minimum-norm step `Jᵀ(JJᵀ + μ²I)⁻¹e` lies in the row space of `J`.
    fn moves_in_task_directions_only(&self) -> bool {
        true
    }

    fn is_deterministic(&self) -> bool {
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solve::testing::{assert_rounds_converge_inside_the_box, settings};
    use serde_json::json;

    #[test]
    fn rounds_converge_inside_the_box() {
        assert_rounds_converge_inside_the_box(&settings(json!({"algorithm": "dls"})));
    }

    #[test]
    fn the_tolerance_follows_the_band() {
        let mut p = Problems::default();
        let d = DlsRequest::default()
            .validate(&mut p, &Limits::default(), Some(1e-3))
            .expect("valid");
        assert_eq!(d.tolerance, 1e-5);
        let mut d = d;
        d.set_band(1e-2);
        assert_eq!(d.tolerance, 1e-4);
        let r = DlsRequest {
            damping: Some(-1.0),
            iterations: Some(2000),
        };
        assert!(r.validate(&mut p, &Limits::default(), Some(1e-3)).is_none());
        assert_eq!(p.finish().expect_err("errors").errors.len(), 2);
    }
}
