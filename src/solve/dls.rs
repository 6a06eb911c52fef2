//! Damped least squares on the position Jacobian (Levenberg–Marquardt style), clamped
//! into the same box as BAS: the conventional velocity-level method the paper argues
//! against, kept as the honest baseline for speed, accuracy and smoothness.
//!
//! Each iteration takes the minimum-norm damped step `Δθ = Jᵀ(JJᵀ + μ²I)⁻¹e` toward the
//! target, clamps `θ + Δθ` into the box, and halves the step (up to four times) when the
//! clamped point is not better. The minimum-norm step never moves joints in the
//! Jacobian's null space, which is why DLS trajectories are smooth on redundant arms.
//!
//! Reference: C. W. Wampler, "Manipulator Inverse Kinematic Solutions Based on Vector
//! Formulations and Damped Least-Squares Methods", IEEE Trans. SMC 16(1), 1986;
//! S. R. Buss, "Introduction to Inverse Kinematics with Jacobian Transpose, Pseudoinverse
//! and Damped Least Squares methods" (2004).

use super::{Objective, SampleSolver};
use nalgebra::{Matrix3, Vector3};

/// Halvings of a step that made things worse before the round gives up.
const MAX_HALVINGS: u32 = 4;

/// DLS parameters; see the README for their trade-offs.
#[derive(Debug, Clone, PartialEq)]
pub struct DlsParams {
    /// Damping μ (m): larger is steadier near singularities, smaller converges faster.
    pub damping: f64,
    /// Iterations per round.
    pub iterations: u32,
    /// Stop iterating once the error is at most this (m).
    pub tolerance: f64,
}

/// The DLS solver with its scratch space.
#[derive(Debug)]
pub struct Dls {
    params: DlsParams,
    columns: Vec<Vector3<f64>>,
    step: Vec<f64>,
    trial: Vec<f64>,
}

impl Dls {
    /// A DLS solver for `dof` joints.
    pub fn new(params: DlsParams, dof: usize) -> Self {
        Self {
            params,
            columns: vec![Vector3::zeros(); dof],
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
        for _ in 0..self.params.iterations {
            if fitness <= tol2 {
                break;
            }
            let p = objective.jacobian(best, &mut self.columns);
            let e = objective.target() - p;
            let mut a = Matrix3::identity() * mu2;
            for c in &self.columns {
                a += c * c.transpose();
            }
            let Some(y) = a.cholesky().map(|ch| ch.solve(&e)) else {
                break;
            };
            for (s, c) in self.step.iter_mut().zip(&self.columns) {
                *s = c.dot(&y);
            }
            let mut scale = 1.0;
            let mut improved = false;
            for _ in 0..=MAX_HALVINGS {
                objective.clamped_step(best, &self.step, scale, &mut self.trial);
                let f = objective.fitness(&self.trial);
                if f < fitness {
                    fitness = f;
                    best.copy_from_slice(&self.trial);
                    improved = true;
                    break;
                }
                scale *= 0.5;
            }
            if !improved {
                break;
            }
        }
        fitness
    }

    fn is_deterministic(&self) -> bool {
        true
    }
}
