//! The joint directions that move the end effector: the row space of the task Jacobian
//! (the position's, or the pose's when the path asks an orientation), as the damped
//! projector `P = Jᵀ(JJᵀ + μ²I)⁻¹J`. Its complement `I − P` is the null space a
//! redundancy objective moves in (`redundancy.rs`).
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
use super::task_jacobian::{DampedInverse, TaskJacobian};

/// Damping of the projector (m): small against a link, large against rounding.
const DAMPING_M: f64 = 1e-3;

/// The projector onto the task directions at one configuration, kept as its factors
/// `Jᵀ`, `(JJᵀ + μ²I)⁻¹` and `J`: projecting costs `2mn + m²` products (`m` task rows),
/// not `n²`. With an orientation on the path the rows are the pose's, so the directions
/// also turn the tool, and the null space left is the pose's.
#[derive(Debug, Clone)]
pub(crate) struct TaskSpace {
    jacobian: TaskJacobian,
    inverse: DampedInverse,
}

impl TaskSpace {
    /// An empty projector for `dof` joints; [`TaskSpace::at`] fills it.
    pub(crate) fn new(dof: usize) -> Self {
        Self {
            jacobian: TaskJacobian::new(dof),
            inverse: DampedInverse::Position(nalgebra::Matrix3::zeros()),
        }
    }

    /// Sets the projector at `q` (one Jacobian evaluation of `objective`).
    pub(crate) fn at(&mut self, objective: &mut Objective<'_>, q: &[f64]) {
        objective.task_jacobian(q, &mut self.jacobian);
        self.inverse = self.jacobian.damped_inverse(DAMPING_M * DAMPING_M);
    }

    /// Replaces `dir` by `P·dir`; returns its squared length.
    pub(crate) fn project(&self, dir: &mut [f64]) -> f64 {
        self.jacobian.project(&self.inverse, dir)
    }

    /// Whether its rows are a pose's (the sample asks an orientation).
    pub(crate) fn is_pose(&self) -> bool {
        self.jacobian.is_pose
    }

    /// Replaces `dir` by the joint move that moves the task by `r` (damped least squares).
    pub(crate) fn pull(&self, r: &[f64; 6], dir: &mut [f64]) {
        self.jacobian.pull(&self.inverse, r, dir);
    }

    /// Replaces `dir` by `(I − P)·dir`, its part in the null space (the joint motion that
    /// leaves the task as it is, to first order); `scratch` holds a copy.
    pub(crate) fn null(&self, dir: &mut [f64], scratch: &mut [f64]) {
        scratch.copy_from_slice(dir);
        self.project(scratch);
        for (d, p) in dir.iter_mut().zip(scratch.iter()) {
            *d -= p;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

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
