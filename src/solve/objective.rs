//! The objective of one sample (eq. 4) inside its box: the squared distance from the
//! target, plus a penalty outside the Cartesian workspace (eq. 5), plus, when the path
//! asks an orientation, the squared orientation error weighted by the rotation scale
//! (`‖p_d − p‖² + (s·θ)²`, θ the geodesic angle, projected to ignore a free axis). Every
//! candidate any solver evaluates goes through it, so clamping into the box (the paper's
//! searching limit `R(·)`, eq. 10) and the count of forward-kinematics evaluations live
//! here once.

use super::task_jacobian::TaskJacobian;
use crate::kinematics::{Chain, MAX_JOINTS, OrientationGoal};
use nalgebra::{Matrix3, Vector3};

/// Added to the fitness of a point outside the workspace. Larger than any squared
/// distance a validated task can produce (coordinates are bounded by the task's
/// coordinate limit and robots by their link lengths), so every point inside the
/// workspace beats every point outside it.
const OUTSIDE_PENALTY: f64 = 1e12;

/// The optional Cartesian workspace box of eq. 5: `p_min ≤ p ≤ p_max`.
#[derive(Debug, Clone, PartialEq)]
pub struct Workspace {
    min: Vector3<f64>,
    max: Vector3<f64>,
}

impl Workspace {
    /// Built by task validation, which ensures finite corners with `min < max`.
    pub(crate) fn new(min: Vector3<f64>, max: Vector3<f64>) -> Self {
        Self { min, max }
    }

    /// Squared distance from `p` to the box: zero inside, positive outside.
    #[inline]
    pub fn excess_squared(&self, p: &Vector3<f64>) -> f64 {
        let mut s = 0.0;
        for i in 0..3 {
            let d = (self.min[i] - p[i]).max(p[i] - self.max[i]).max(0.0);
            s += d * d;
        }
        s
    }

    /// Whether `p` lies inside the box (boundary included).
    pub fn contains(&self, p: &Vector3<f64>) -> bool {
        self.excess_squared(p) == 0.0
    }
}

/// Whether `a` and `b` hold the same joint values, bit for bit: what a cached evaluation
/// at `a` may stand in for at `b`.
pub(crate) fn same_bits(a: &[f64], b: &[f64]) -> bool {
    a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}

/// One sample's objective inside its box.
#[derive(Debug)]
pub struct Objective<'a> {
    chain: &'a Chain,
    target: Vector3<f64>,
    lower: &'a [f64],
    upper: &'a [f64],
    workspace: Option<&'a Workspace>,
    evaluations: u64,
    task_directions: bool,
    orientation: Option<Weighted>,
    last: LastTip,
}

/// The joints of the last single position evaluation and the tip they put it at, so that
/// the plan's report of the joints a search ends on (most often the last point it
/// evaluated) needs no second evaluation.
#[derive(Debug)]
struct LastTip {
    joints: [f64; MAX_JOINTS],
    tip: Option<Vector3<f64>>,
}

/// An orientation goal and the weight of its error (m/rad).
#[derive(Debug, Clone, Copy)]
struct Weighted {
    goal: OrientationGoal,
    scale: f64,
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
            task_directions: false,
            orientation: None,
            last: LastTip {
                joints: [0.0; MAX_JOINTS],
                tip: None,
            },
        }
    }

    /// The same objective, also asking the tip frame for `goal`, its error weighted by
    /// `scale` (m/rad).
    pub fn with_orientation(mut self, goal: OrientationGoal, scale: f64) -> Self {
        self.orientation = Some(Weighted { goal, scale });
        self
    }

    /// The same objective, asking direction-based searches to move only along the
    /// joint directions that move the end effector (`task_space.rs`); a rest-to-rest
    /// plan asks it, so that redundant joints do not drift.
    pub fn in_task_directions(mut self) -> Self {
        self.task_directions = true;
        self
    }

    /// Whether searches should keep to the task directions.
    pub fn task_directions(&self) -> bool {
        self.task_directions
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

    /// Prices a tip frame: the position's price plus the weighted orientation error.
    #[inline]
    fn price_frame(&self, w: &Weighted, r: &Matrix3<f64>, p: &Vector3<f64>) -> f64 {
        let turn = w.scale * w.goal.angle(r);
        self.price(p) + turn * turn
    }

    /// Fitness of joints whose tip is already known to be at `p` (no evaluation): the
    /// same number [`Objective::fitness`] gives them, when only positions count.
    #[inline]
    pub fn price_known(&self, p: &Vector3<f64>) -> f64 {
        debug_assert!(self.orientation.is_none());
        self.price(p)
    }

    /// Fitness of `q` (one forward-kinematics evaluation).
    #[inline]
    pub fn fitness(&mut self, q: &[f64]) -> f64 {
        self.evaluations += 1;
        match &self.orientation {
            None => {
                let p = self.chain.position(q);
                self.remember(q, p);
                self.price(&p)
            }
            Some(w) => {
                let (r, p) = self.chain.frame(q);
                self.price_frame(w, &r, &p)
            }
        }
    }

    /// Keeps `p` as the tip at `q`, the last point evaluated.
    fn remember(&mut self, q: &[f64], p: Vector3<f64>) {
        self.last.joints[..q.len()].copy_from_slice(q);
        self.last.tip = Some(p);
    }

    /// The tip position at `q` when it was the last point [`Objective::fitness`] (or
    /// [`Objective::fitness_and_jacobian`]) evaluated (bit for bit) and only positions
    /// count: what [`Chain::position`] gives (or the Jacobian's walk, equal to rounding).
    pub fn known_tip(&self, q: &[f64]) -> Option<Vector3<f64>> {
        self.last
            .tip
            .filter(|_| same_bits(&self.last.joints[..q.len()], q))
    }

    /// Fitness of `a` and of `b` (two forward-kinematics evaluations, side by side when
    /// only positions count).
    #[inline]
    pub fn fitness_pair(&mut self, a: &[f64], b: &[f64]) -> (f64, f64) {
        if self.orientation.is_some() {
            return (self.fitness(a), self.fitness(b));
        }
        self.evaluations += 2;
        let [pa, pb] = self.chain.position_pair(a, b);
        (self.price(&pa), self.price(&pb))
    }

    /// The position error (m) and orientation error (rad; 0 when none is asked) of `q`
    /// (one forward-kinematics evaluation).
    pub fn errors(&mut self, q: &[f64]) -> (f64, f64) {
        self.evaluations += 1;
        let (r, p) = self.chain.frame(q);
        let turn = self.orientation.map_or(0.0, |w| w.goal.angle(&r));
        ((self.target - p).norm(), turn)
    }

    /// `q = R(q)`: clamped into the box (eq. 10); whether that moved it.
    #[inline]
    pub fn clamp_into_box(&self, q: &mut [f64]) -> bool {
        let mut moved = false;
        for ((q, &lo), &hi) in q.iter_mut().zip(self.lower).zip(self.upper) {
            let inside = q.max(lo).min(hi);
            moved |= inside != *q;
            *q = inside;
        }
        moved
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
    pub fn box_to_joints(&self, u: &[f64], q: &mut [f64]) {
        let bounds = self.lower.iter().zip(self.upper);
        for ((q, &u), (&lo, &hi)) in q.iter_mut().zip(u).zip(bounds) {
            *q = (lo + u * (hi - lo)).max(lo).min(hi);
        }
    }

    /// Box coordinates of joints inside the box; 0 for a joint whose box has no width.
    pub fn joints_to_box(&self, q: &[f64], u: &mut [f64]) {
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

    /// The task Jacobian and residual at `q` into `jacobian` (counted as one
    /// forward-kinematics evaluation): position rows, and scaled orientation rows when
    /// the sample asks an orientation (`task_jacobian.rs`). Returns the fitness of `q`
    /// from the same walk along the chain (equal to [`Objective::fitness`] to rounding).
    pub(crate) fn task_jacobian(&mut self, q: &[f64], jacobian: &mut TaskJacobian) -> f64 {
        self.evaluations += 1;
        let Some(w) = self.orientation else {
            jacobian.is_pose = false;
            let p = self.chain.position_jacobian(q, &mut jacobian.linear);
            jacobian.residual = self.target - p;
            jacobian.tip = p;
            return self.price(&p);
        };
        let (r, p) = self
            .chain
            .pose_jacobian(q, &mut jacobian.linear, &mut jacobian.angular);
        let tool = w.goal.free_axis().map(|a| r * a);
        let turn = w.goal.error(&r) * w.scale;
        for ((col, lin), ang) in jacobian
            .pose
            .iter_mut()
            .zip(&jacobian.linear)
            .zip(&jacobian.angular)
        {
            // A turn about the tool axis does not change a free-axis error.
            let ang = match tool {
                Some(u) => ang - u * u.dot(ang),
                None => *ang,
            } * w.scale;
            *col = nalgebra::Vector6::new(lin.x, lin.y, lin.z, ang.x, ang.y, ang.z);
        }
        jacobian.is_pose = true;
        jacobian.tip = p;
        let e = self.target - p;
        jacobian.pose_residual = nalgebra::Vector6::new(e.x, e.y, e.z, turn.x, turn.y, turn.z);
        self.price_frame(&w, &r, &p)
    }

    /// [`Objective::task_jacobian`] at a point a search moves to: its tip, when only
    /// positions count, is then known as a [`Objective::fitness`] evaluation's is.
    pub(crate) fn fitness_and_jacobian(&mut self, q: &[f64], jacobian: &mut TaskJacobian) -> f64 {
        let f = self.task_jacobian(q, jacobian);
        if !jacobian.is_pose {
            self.remember(q, jacobian.tip);
        }
        f
    }
}
