//! What a redundant arm's spare freedom is used for, once each sample is within its
//! bands, by moves that keep it there (lexicographic: the task first, the secondary
//! objective second).
//!
//! At every sample the plan's search (`crate::plan`) moves the sample it found in the
//! null space of the task Jacobian (`(I − P)`, `P` the projector of `task_space.rs`):
//!
//! `Δq = −(I − P)·[(q − θ_k) + w·Ts·∇g(q)]`
//!
//! The first term takes away the null-space part of the move from the sample before
//! `θ_k` (the least motion, bio_ik's minimal displacement, TRAC-IK's distance mode; what
//! a pseudo-inverse solution does). The second then moves along `−∇g` at the gain `w`
//! (1/s), so the null-space velocity is `−w·(I − P)∇g`, first order and damped (without
//! the first term, a search that starts from the constant-velocity prediction would
//! integrate the gradient into a velocity and oscillate):
//!
//! - `least_motion`: no `g`. It removes BAS's random scatter along the null space, but,
//!   like any pseudo-inverse solution, it does not make a closed path's joint motion
//!   close: the joints still drift lap after lap.
//! - `joint_centering`: `g = Σ ((q_i − c_i)/h_i)²`, `c` the middle and `h` the half range
//!   of each joint (Liégeois' gradient projection). A fixed posture attracts the joints,
//!   so on a repeated path they settle into a motion that repeats.
//! - `limit_margin`: `g = Σ h_i² / ((q_i − lo_i)(hi_i − q_i))`, 1 per joint at the
//!   middle and unbounded at a limit (Zghal's performance criterion): a barrier that
//!   pushes hardest where a joint is nearest its limit, and repeats like centring.
//!
//! Joints without position limits (continuous joints) take no part in `g`. The step is
//! clamped into the sample's box, brought back into the bands by the solver's own rounds
//! if it left them, halved if they could not, and kept only within both bands.

use crate::robot::Robot;
use crate::validation::{Documented, Problems, Range};
use serde::{Deserialize, Serialize};

/// Gain `w` (1/s) when the request gives none.
const DEFAULT_WEIGHT: f64 = 1.0;
/// Range of the gain (1/s).
const WEIGHT: Range = Range::positive(1e3);

/// The secondary objectives.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[cfg_attr(feature = "server", derive(utoipa::ToSchema))]
pub enum RedundancyObjective {
    /// The least joint move from one sample to the next.
    LeastMotion,
    /// Joints drawn to the middles of their ranges.
    JointCentering,
    /// Joints pushed away from their limits, hardest nearest them.
    LimitMargin,
}

/// The `redundancy` member of a plan request.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[cfg_attr(feature = "server", derive(utoipa::ToSchema))]
pub struct RedundancyRequest {
    /// What the spare freedom improves.
    pub objective: RedundancyObjective,
    /// Gain `w` (1/s) of the null-space velocity `−w·(I − P)∇g` for `joint_centering`
    /// and `limit_margin`; default 1. Larger corrects faster. `least_motion` takes none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub weight: Option<f64>,
}

impl RedundancyRequest {
    /// The validated objective for `robot`; `None` without a valid robot, once the
    /// request's own fields are checked.
    pub(crate) fn validate(&self, p: &mut Problems, robot: Option<&Robot>) -> Option<Redundancy> {
        if let (RedundancyObjective::LeastMotion, Some(_)) = (self.objective, self.weight) {
            p.push(
                "/redundancy/weight",
                "least_motion takes no weight: it removes the null-space part of every move entirely",
            );
            return None;
        }
        let weight = p.within(
            "/redundancy/weight",
            self.weight.unwrap_or(DEFAULT_WEIGHT),
            WEIGHT,
        )?;
        let ranges = robot?
            .joints()
            .iter()
            .map(|j| (j.min.is_finite() && j.max.is_finite()).then_some((j.min, j.max)))
            .collect();
        Some(Redundancy {
            objective: self.objective,
            weight,
            ranges,
        })
    }
}

/// The documented bounds of [`RedundancyRequest`].
pub(crate) fn documented() -> [Documented; 1] {
    [Documented::number("RedundancyRequest", "weight", WEIGHT)]
}

/// A validated secondary objective.
#[derive(Debug, Clone, PartialEq)]
pub struct Redundancy {
    objective: RedundancyObjective,
    weight: f64,
    /// Each joint's position limits, `None` for a joint without them.
    ranges: Vec<Option<(f64, f64)>>,
}

impl Redundancy {
    /// The gain `w` (1/s).
    pub(crate) fn weight(&self) -> f64 {
        self.weight
    }

    /// `∇g(q)` into `out` (zeros for `least_motion`, which has no `g`).
    pub(crate) fn gradient(&self, q: &[f64], out: &mut [f64]) {
        for (i, (o, &qi)) in out.iter_mut().zip(q).enumerate() {
            *o = match (self.objective, self.ranges[i]) {
                (RedundancyObjective::LeastMotion, _) | (_, None) => 0.0,
                (RedundancyObjective::JointCentering, Some((lo, hi))) => {
                    let (c, h) = (0.5 * (lo + hi), 0.5 * (hi - lo));
                    2.0 * (qi - c) / (h * h)
                }
                (RedundancyObjective::LimitMargin, Some((lo, hi))) => {
                    let h = 0.5 * (hi - lo);
                    let room = ((qi - lo) * (hi - qi)).max(f64::MIN_POSITIVE);
                    h * h * (2.0 * qi - lo - hi) / (room * room)
                }
            };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `g` as the module documents it, for the check of its gradient.
    fn cost(objective: RedundancyObjective, q: &[f64], robot: &Robot) -> f64 {
        q.iter()
            .zip(robot.joints())
            .map(|(&q, j)| {
                let (c, h) = (0.5 * (j.min + j.max), 0.5 * (j.max - j.min));
                match objective {
                    RedundancyObjective::LeastMotion => 0.0,
                    RedundancyObjective::JointCentering => ((q - c) / h).powi(2),
                    RedundancyObjective::LimitMargin => h * h / ((q - j.min) * (j.max - q)),
                }
            })
            .sum()
    }

    /// Each objective's gradient is the derivative of its cost.
    #[test]
    fn the_gradients_are_the_costs_derivatives() {
        let lib = crate::RobotLibrary::built_in().expect("robots");
        let robot = lib.get("kuka-iiwa7-r800").expect("robot");
        let q = [0.3, -1.2, 2.5, 0.4, -0.1, 1.9, -2.8];
        for objective in [
            RedundancyObjective::LeastMotion,
            RedundancyObjective::JointCentering,
            RedundancyObjective::LimitMargin,
        ] {
            let mut p = Problems::default();
            let r = RedundancyRequest {
                objective,
                weight: None,
            }
            .validate(&mut p, Some(&robot))
            .expect("valid");
            let mut grad = [0.0; 7];
            r.gradient(&q, &mut grad);
            for i in 0..7 {
                let h = 1e-6;
                let (mut a, mut b) = (q, q);
                a[i] += h;
                b[i] -= h;
                let fd = (cost(objective, &a, &robot) - cost(objective, &b, &robot)) / (2.0 * h);
                assert!(
                    (fd - grad[i]).abs() < 1e-5 * (1.0 + fd.abs()),
                    "{objective:?} joint {i}: {fd} vs {}",
                    grad[i]
                );
            }
        }
        // least_motion refuses a weight.
        let mut p = Problems::default();
        let req = RedundancyRequest {
            objective: RedundancyObjective::LeastMotion,
            weight: Some(2.0),
        };
        assert!(req.validate(&mut p, Some(&robot)).is_none());
        assert_eq!(
            p.finish().expect_err("refused").errors[0].pointer,
            "/redundancy/weight"
        );
    }
}
