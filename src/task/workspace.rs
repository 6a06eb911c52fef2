//! The optional Cartesian workspace box of eq. 5: `p_min ≤ p ≤ p_max`.

use nalgebra::Vector3;

/// A validated axis-aligned box with `min < max` on every axis.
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

    /// Lower corner (m).
    pub fn min(&self) -> Vector3<f64> {
        self.min
    }

    /// Upper corner (m).
    pub fn max(&self) -> Vector3<f64> {
        self.max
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
