//! The joint directions that move the end effector: the row space of the position
//! Jacobian, as the damped projector `P = Jᵀ(JJᵀ + μ²I)⁻¹J`.
//!
//! A redundant arm reaches a point along a whole family of joint values (the null
//! space). A search that draws its directions from every joint direction drifts along
//! that family at random, which costs nothing at the paper's 0.2 s samples (the box is
//! centred on the last joints) but, once each step's box also holds the change of
//! velocity and of acceleration, integrates into null-space velocity that the tiny box
//! of a fine sample interval cannot take back. Drawing the directions through `P` keeps
//! the joints moving only as the path asks (as a pseudo-inverse solution does); the
//! damping `μ` keeps `P` smooth through singularities, where it turns the directions
//! that no longer move the end effector off gradually rather than at once.

use super::Objective;
use nalgebra::{DMatrix, Matrix3, Vector3};

/// Damping of the projector (m): small against a link, large against rounding.
const DAMPING_M: f64 = 1e-3;

/// The projector onto the task directions at one configuration.
#[derive(Debug, Clone)]
pub(crate) struct TaskSpace {
    projector: DMatrix<f64>,
    scratch: Vec<f64>,
}

impl TaskSpace {
    /// The projector at `q` (one Jacobian evaluation of `objective`).
    pub(crate) fn at(objective: &mut Objective<'_>, q: &[f64]) -> Self {
        let n = q.len();
        let mut columns = vec![Vector3::zeros(); n];
        objective.jacobian(q, &mut columns);
        let j = DMatrix::from_fn(3, n, |r, c| columns[c][r]);
        let jjt = &j * j.transpose();
        let damped =
            Matrix3::from_fn(|r, c| jjt[(r, c)]) + Matrix3::identity() * (DAMPING_M * DAMPING_M);
        let inverse = damped.try_inverse().unwrap_or_else(Matrix3::zeros);
        let inverse = DMatrix::from_fn(3, 3, |r, c| inverse[(r, c)]);
        Self {
            projector: j.transpose() * inverse * j,
            scratch: vec![0.0; n],
        }
    }

    /// Replaces `dir` by `P·dir`; returns its squared length.
    pub(crate) fn project(&mut self, dir: &mut [f64]) -> f64 {
        let n = dir.len();
        for r in 0..n {
            self.scratch[r] = (0..n).map(|c| self.projector[(r, c)] * dir[c]).sum();
        }
        dir.copy_from_slice(&self.scratch);
        dir.iter().map(|d| d * d).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn projected_directions_move_the_end_effector_and_null_ones_vanish() {
        let lib = crate::RobotLibrary::built_in().expect("robots");
        let robot = lib.get("kuka-iiwa7-r800").expect("robot");
        let q = robot.home().to_vec();
        let (lo, hi) = (vec![-10.0; 7], vec![10.0; 7]);
        let mut objective = Objective::new(robot.chain(), Vector3::zeros(), &lo, &hi, None);
        let mut space = TaskSpace::at(&mut objective, &q);
        let mut columns = vec![Vector3::zeros(); 7];
        robot.chain().position_jacobian(&q, &mut columns);
        let move_of = |d: &[f64]| {
            columns
                .iter()
                .zip(d)
                .map(|(c, x)| c * *x)
                .sum::<Vector3<f64>>()
        };
        // Projecting keeps what moves the end effector (to the damping's share)...
        let mut d: Vec<f64> = (0..7).map(|i| (i as f64 * 0.7).sin()).collect();
        let before = move_of(&d);
        space.project(&mut d);
        assert!(
            (move_of(&d) - before).norm() <= 1e-3 * before.norm(),
            "{before} vs {}",
            move_of(&d)
        );
        // ...and takes a second projection to itself.
        let mut again = d.clone();
        space.project(&mut again);
        let diff: f64 = d
            .iter()
            .zip(&again)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(diff < 1e-3, "{diff}");
    }
}
