//! The objective of one sample (eq. 4) inside its box: the squared distance from the
//! target, plus a penalty outside the Cartesian workspace (eq. 5). Every candidate any
//! solver evaluates goes through it, so clamping into the box (the paper's searching
//! limit `R(·)`, eq. 10) and the count of forward-kinematics evaluations live here once.

use crate::kinematics::Chain;
use nalgebra::Vector3;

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
        }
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

    /// Fitness of `a` and of `b` (two forward-kinematics evaluations, side by side).
    #[inline]
    pub fn fitness_pair(&mut self, a: &[f64], b: &[f64]) -> (f64, f64) {
        self.evaluations += 2;
        let [pa, pb] = self.chain.position_pair(a, b);
        (self.price(&pa), self.price(&pb))
    }

    /// `q = R(q)`: clamped into the box (eq. 10).
    #[inline]
    pub fn clamp_into_box(&self, q: &mut [f64]) {
        for ((q, &lo), &hi) in q.iter_mut().zip(self.lower).zip(self.upper) {
            *q = q.max(lo).min(hi);
        }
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

    /// End-effector position and position Jacobian columns at `q` (counted as one
    /// forward-kinematics evaluation).
    pub fn jacobian(&mut self, q: &[f64], columns: &mut [Vector3<f64>]) -> Vector3<f64> {
        self.evaluations += 1;
        self.chain.position_jacobian(q, columns)
    }
}
