//! The orientation error of a tip frame against a target orientation: the geodesic
//! angle of the smallest rotation between them, or, with a free axis (a rotationally
//! symmetric tool), the angle between the tool axis and where the target puts it, so
//! that a turn about that axis costs nothing. The error also comes as a rotation vector
//! (axis times angle, in the base frame), the residual a Jacobian method drives to zero.

use nalgebra::{Matrix3, UnitQuaternion, Vector3};

/// Below this `sin θ` the rotation's axis is taken from the rotation itself (θ near 0 or
/// near π, where the skew part vanishes).
const TINY: f64 = 1e-12;

/// What orientation a sample asks of the tip frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OrientationGoal {
    /// The target rotation (columns: the target tip frame's axes in the base frame).
    target: Matrix3<f64>,
    /// The free axis in the tip frame and where the target puts it in the base frame.
    free_axis: Option<(Vector3<f64>, Vector3<f64>)>,
}

impl OrientationGoal {
    /// The orientation `target` of the tip frame, ignoring turns about `free_axis` (a unit
    /// vector in the tip frame) when one is given.
    pub fn new(target: &UnitQuaternion<f64>, free_axis: Option<Vector3<f64>>) -> Self {
        let target = target.to_rotation_matrix().into_inner();
        Self {
            target,
            free_axis: free_axis.map(|a| (a, target * a)),
        }
    }

    /// The free axis in the tip frame, if any.
    pub fn free_axis(&self) -> Option<Vector3<f64>> {
        self.free_axis.map(|(a, _)| a)
    }

    /// The error angle (rad, in [0, π]) of a tip frame with rotation `r`.
    #[inline]
    pub fn angle(&self, r: &Matrix3<f64>) -> f64 {
        match self.free_axis {
            Some((tool, wanted)) => {
                let u = r * tool;
                u.cross(&wanted).norm().atan2(u.dot(&wanted))
            }
            None => {
                let (sin_axis, cos) = self.skew_and_cos(r);
                sin_axis.norm().atan2(cos)
            }
        }
    }

    /// The rotation vector (base frame) that turns the tip frame with rotation `r` onto
    /// the target by the shortest way: its length is [`OrientationGoal::angle`]. With a
    /// free axis it is perpendicular to the tool axis.
    pub fn error(&self, r: &Matrix3<f64>) -> Vector3<f64> {
        match self.free_axis {
            Some((tool, wanted)) => {
                let u = r * tool;
                let axis = u.cross(&wanted);
                let (s, c) = (axis.norm(), u.dot(&wanted));
                if s > TINY {
                    axis * (s.atan2(c) / s)
                } else if c > 0.0 {
                    Vector3::zeros()
                } else {
                    // Opposite: any axis perpendicular to the tool turns it half round.
                    u.cross(&Vector3::x())
                        .try_normalize(TINY)
                        .unwrap_or_else(|| u.cross(&Vector3::y()).normalize())
                        * std::f64::consts::PI
                }
            }
            None => {
                let (sin_axis, cos) = self.skew_and_cos(r);
                let s = sin_axis.norm();
                if s > TINY {
                    sin_axis * (s.atan2(cos) / s)
                } else if cos > 0.0 {
                    Vector3::zeros()
                } else {
                    // A half turn: M = 2aaᵀ − I, so the largest column of M + I is along a.
                    let m = self.target * r.transpose() + Matrix3::identity();
                    let col = (0..3)
                        .map(|i| m.column(i).into_owned())
                        .max_by(|a, b| a.norm_squared().total_cmp(&b.norm_squared()))
                        .unwrap_or_else(Vector3::x);
                    col.normalize() * std::f64::consts::PI
                }
            }
        }
    }

    /// `sin θ · axis` and `cos θ` of `M = R_target · Rᵀ`, the rotation taking the tip
    /// frame to the target.
    #[inline]
    fn skew_and_cos(&self, r: &Matrix3<f64>) -> (Vector3<f64>, f64) {
        let m = self.target * r.transpose();
        let sin_axis = Vector3::new(m.m32 - m.m23, m.m13 - m.m31, m.m21 - m.m12) * 0.5;
        (sin_axis, 0.5 * (m.trace() - 1.0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_error_is_the_rotation_between_the_frames() {
        let target = UnitQuaternion::from_euler_angles(0.3, -0.2, 1.1);
        let goal = OrientationGoal::new(&target, None);
        for (axis, angle) in [
            (Vector3::new(0.2, 0.9, -0.3), 0.4),
            (Vector3::x(), 1e-7),
            (Vector3::z(), 3.0),
        ] {
            let turn = UnitQuaternion::from_scaled_axis(axis.normalize() * angle);
            // The tip frame is the target turned back by `turn` (in the base frame).
            let r = (turn.inverse() * target).to_rotation_matrix().into_inner();
            assert!((goal.angle(&r) - angle).abs() < 1e-12, "{angle}");
            let e = goal.error(&r);
            assert!((e - axis.normalize() * angle).norm() < 1e-9, "{e}");
        }
    }

    #[test]
    fn a_turn_about_the_free_axis_costs_nothing() {
        let target = UnitQuaternion::from_euler_angles(0.5, 0.1, -0.7);
        let axis = Vector3::z();
        let goal = OrientationGoal::new(&target, Some(axis));
        let spun = target * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 1.3);
        let r = spun.to_rotation_matrix().into_inner();
        assert!(goal.angle(&r) < 1e-12);
        // A tilt of the axis by 0.2 rad is an error of 0.2 rad, perpendicular to it.
        let tilted = spun * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 0.2);
        let r = tilted.to_rotation_matrix().into_inner();
        assert!((goal.angle(&r) - 0.2).abs() < 1e-12);
        assert!(goal.error(&r).dot(&(r * axis)).abs() < 1e-12);
    }
}
