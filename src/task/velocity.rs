//! The time-varying joint velocity limit of eq. 7, `φ(t) = H + W·sin(ωt)`, scaled per joint
//! and capped by the robot's own maximum speeds: the limit in force for joint `i` at time
//! `t` is `min(φ(t)·scale_i, max_speed_i)`. Validation guarantees it is positive at all t.

/// A validated velocity-limit profile for one robot.
#[derive(Debug, Clone, PartialEq)]
pub struct VelocityProfile {
    h: f64,
    w: f64,
    omega: f64,
    scale: Vec<f64>,
    caps: Vec<Option<f64>>,
}

impl VelocityProfile {
    /// Built by task validation, which ensures `h - |w| > 0` (or `h > 0` when `ω = 0`),
    /// positive scales, and one scale and cap per joint.
    pub(crate) fn new(h: f64, w: f64, omega: f64, scale: Vec<f64>, caps: Vec<Option<f64>>) -> Self {
        Self {
            h,
            w,
            omega,
            scale,
            caps,
        }
    }

    /// `φ(t)` before per-joint scaling and caps (rad/s).
    pub fn phi(&self, t: f64) -> f64 {
        self.h + self.w * (self.omega * t).sin()
    }

    /// The limit in force for every joint at time `t`, written into `out` (rad/s).
    pub fn limits_at(&self, t: f64, out: &mut [f64]) {
        let phi = self.phi(t);
        for ((o, s), cap) in out.iter_mut().zip(&self.scale).zip(&self.caps) {
            let v = phi * s;
            *o = match cap {
                Some(c) => v.min(*c),
                None => v,
            };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn limit_is_profile_capped_by_robot_speed() {
        let v = VelocityProfile::new(2.0, 0.5, 1.0, vec![1.0, 0.5], vec![Some(1.0), None]);
        let mut out = [0.0; 2];
        v.limits_at(0.0, &mut out);
        assert_eq!(out, [1.0, 1.0]);
        let t = std::f64::consts::FRAC_PI_2;
        v.limits_at(t, &mut out);
        assert_eq!(out, [1.0, 1.25]);
    }
}
