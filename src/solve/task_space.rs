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
use nalgebra::{Matrix3, Vector3};

/// Damping of the projector (m): small against a link, large against rounding.
const DAMPING_M: f64 = 1e-3;

/// The projector onto the task directions at one configuration, kept as its factors
/// `Jᵀ`, `(JJᵀ + μ²I)⁻¹` and `J`: projecting costs `6n + 9` products, not `n²`.
#[derive(Debug, Clone)]
pub(crate) struct TaskSpace {
    columns: Vec<Vector3<f64>>,
    inverse: Matrix3<f64>,
}

impl TaskSpace {
    /// An empty projector for `dof` joints; [`TaskSpace::at`] fills it.
    pub(crate) fn new(dof: usize) -> Self {
        Self {
            columns: vec![Vector3::zeros(); dof],
            inverse: Matrix3::zeros(),
        }
    }

    /// Sets the projector at `q` (one Jacobian evaluation of `objective`).
    pub(crate) fn at(&mut self, objective: &mut Objective<'_>, q: &[f64]) {
        objective.jacobian(q, &mut self.columns);
        let jjt: Matrix3<f64> = self.columns.iter().map(|c| c * c.transpose()).sum();
        let damped = jjt + Matrix3::identity() * (DAMPING_M * DAMPING_M);
        self.inverse = damped.try_inverse().unwrap_or_else(Matrix3::zeros);
    }

    /// Replaces `dir` by `P·dir`; returns its squared length.
    pub(crate) fn project(&self, dir: &mut [f64]) -> f64 {
        let moved: Vector3<f64> = self
            .columns
            .iter()
            .zip(dir.iter())
            .map(|(c, d)| c * *d)
            .sum();
        let pulled = self.inverse * moved;
        let mut n2 = 0.0;
        for (d, c) in dir.iter_mut().zip(&self.columns) {
            *d = c.dot(&pulled);
            n2 += *d * *d;
        }
        n2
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
        let mut space = TaskSpace::new(7);
        space.at(&mut objective, &q);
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
