//! Desired end-effector paths `p_d(t)`: the paper's circle (eq. 14), straight lines,
//! timed polylines, and explicit per-sample targets. A validated [`Path`] is total: it
//! answers a finite point for every sample of its task.

use nalgebra::Vector3;
use std::f64::consts::TAU;

/// A validated path.
#[derive(Debug, Clone, PartialEq)]
pub enum Path {
    /// `center + r·cos(2πt/period)·a + r·sin(2πt/period)·b`, with `a ⟂ b` unit vectors.
    Circle {
        /// Centre `p0` (m).
        center: Vector3<f64>,
        /// Radius `D/2` (m).
        radius: f64,
        /// First in-plane direction, unit length.
        a: Vector3<f64>,
        /// Second in-plane direction, unit length, perpendicular to `a`.
        b: Vector3<f64>,
        /// Time of one revolution (s).
        period: f64,
    },
    /// From `from` at t = 0 to `to` at t = `duration`, at constant speed.
    Line {
        /// Start (m).
        from: Vector3<f64>,
        /// End (m).
        to: Vector3<f64>,
        /// Time to reach `to` (s): the task's duration.
        duration: f64,
    },
    /// Through `points` at strictly increasing `times`, linear in between, holding the
    /// first point before its time and the last point after it.
    Polyline {
        /// Vertices (m).
        points: Vec<Vector3<f64>>,
        /// Their times (s), strictly increasing.
        times: Vec<f64>,
    },
    /// One explicit target per sample, sample 0 first.
    Samples(Vec<Vector3<f64>>),
}

impl Path {
    /// The target of sample `k`, at time `t = k·Ts`.
    pub fn at(&self, k: usize, t: f64) -> Vector3<f64> {
        match self {
            Path::Circle {
                center,
                radius,
                a,
                b,
                period,
            } => {
                let (s, c) = (TAU * t / period).sin_cos();
                center + a * (radius * c) + b * (radius * s)
            }
            Path::Line { from, to, duration } => from + (to - from) * (t / duration).min(1.0),
            Path::Polyline { points, times } => {
                let i = times.partition_point(|&ti| ti <= t);
                if i == 0 {
                    points[0]
                } else if i == times.len() {
                    points[i - 1]
                } else {
                    let u = (t - times[i - 1]) / (times[i] - times[i - 1]);
                    points[i - 1] + (points[i] - points[i - 1]) * u
                }
            }
            Path::Samples(points) => points[k.min(points.len() - 1)],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn circle_follows_eq_14() {
        let c = Path::Circle {
            center: Vector3::new(4.0, 1.0, 0.0),
            radius: 0.7,
            a: Vector3::x(),
            b: Vector3::y(),
            period: 30.0,
        };
        assert!((c.at(0, 0.0) - Vector3::new(4.7, 1.0, 0.0)).norm() < 1e-15);
        assert!((c.at(0, 7.5) - Vector3::new(4.0, 1.7, 0.0)).norm() < 1e-12);
        assert!((c.at(0, 30.0) - c.at(0, 0.0)).norm() < 1e-12);
    }

    #[test]
    fn polyline_interpolates_and_holds_ends() {
        let p = Path::Polyline {
            points: vec![
                Vector3::zeros(),
                Vector3::new(1.0, 0.0, 0.0),
                Vector3::new(1.0, 2.0, 0.0),
            ],
            times: vec![1.0, 2.0, 4.0],
        };
        assert_eq!(p.at(0, 0.0), Vector3::zeros());
        assert!((p.at(0, 1.5) - Vector3::new(0.5, 0.0, 0.0)).norm() < 1e-15);
        assert!((p.at(0, 3.0) - Vector3::new(1.0, 1.0, 0.0)).norm() < 1e-15);
        assert_eq!(p.at(0, 9.0), Vector3::new(1.0, 2.0, 0.0));
    }

    #[test]
    fn line_reaches_its_end_at_the_duration() {
        let l = Path::Line {
            from: Vector3::zeros(),
            to: Vector3::new(0.0, 0.0, 2.0),
            duration: 4.0,
        };
        assert!((l.at(0, 1.0) - Vector3::new(0.0, 0.0, 0.5)).norm() < 1e-15);
        assert_eq!(l.at(0, 4.0), Vector3::new(0.0, 0.0, 2.0));
    }
}
