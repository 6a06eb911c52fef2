//! Figures of merit over a whole trajectory, computed once every sample is in: errors
//! (overall and in the steady-state window), velocity ratios and violations, smoothness,
//! flagged samples, and the solver's work.

use super::Trajectory;
use serde::{Deserialize, Serialize};

/// The approach a plan starts with: the move from the start configuration to the
/// path's first pose, before the path.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "server", derive(utoipa::ToSchema))]
pub struct ApproachSummary {
    /// How long it takes (s); the path starts then.
    pub duration: f64,
    /// Samples before the path's first.
    pub samples: u64,
}

/// Figures of merit over a whole trajectory.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "server", derive(utoipa::ToSchema))]
pub struct Summary {
    /// Largest position error over all samples, sample 0 included (m).
    pub max_error: f64,
    /// Mean position error over all samples (m).
    pub mean_error: f64,
    /// Error statistics over the steady-state window.
    pub steady_state: SteadyState,
    /// Largest `|θ̇_i| / limit_i` over all steps and joints; never above 1.
    pub max_velocity_ratio: f64,
    /// Steps × joints whose velocity exceeds the limit in force; always 0.
    pub velocity_violations: u64,
    /// Largest single-sample joint move (rad; m for a prismatic joint).
    pub max_joint_step: f64,
    /// RMS of `(θ̇_k − θ̇_{k−1}) / Ts` over consecutive planned steps and all joints
    /// (rad/s², m/s² for a prismatic joint); the start from rest is not counted.
    pub rms_joint_acceleration: f64,
    /// Largest `|acceleration_i| / limit_i` of the executable motion over its whole
    /// course, joints and time (exact over continuous time, so at least what any 1 ms
    /// sampling shows); below 1.
    pub max_acceleration_ratio: f64,
    /// Largest `|jerk_i| / limit_i` of the executable motion, likewise; below 1.
    pub max_jerk_ratio: f64,
    /// Largest distance between the executable motion's end effector and the target at
    /// the same time, start and stop included (m), sampled every 1 ms (32 times a sample
    /// interval when that is coarser).
    pub path_deviation: f64,
    /// The position error band of the accept rule (m): the solver's `error_band`.
    pub error_band: f64,
    /// Samples outside the error band (`error > error_band`): the band could not be met
    /// within the velocity limits and the round cap. The accept rule may still have taken
    /// such a sample because it beat the previous one; it is flagged all the same.
    pub flagged_samples: u64,
    /// Samples within the error band; with `flagged_samples`, every sample.
    pub samples_within_band: u64,
    /// The orientation errors; `null` when the path asks no orientation. (Never
    /// skipped: the plan store's encoding is not self-describing.)
    pub orientation: Option<OrientationErrors>,
    /// The smallest distance of any joint from its nearer position limit over all
    /// samples, as a share of that joint's range (0.5: every joint stayed at its middle);
    /// `null` when no joint has limits.
    pub min_limit_margin: Option<f64>,
    /// Total joint travel per joint over the plan, `Σ_k |θ_k − θ_{k−1}|` (rad, m for a
    /// prismatic joint), base first.
    pub joint_travel: Vec<f64>,
    /// The sum of `joint_travel` over the joints.
    pub total_joint_travel: f64,
    /// Solver rounds over all samples.
    pub rounds: u64,
    /// Forward-kinematics evaluations over all samples (a Jacobian counts as one).
    pub fk_evaluations: u64,
    /// Wall time of the solve (ms), the executable motion's apart: with `motion_ms`,
    /// the fields that differ between identical runs.
    pub solve_ms: f64,
    /// Wall time of building and measuring the executable motion (ms).
    pub motion_ms: f64,
}

/// Orientation errors of a plan whose path asks an orientation.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "server", derive(utoipa::ToSchema))]
pub struct OrientationErrors {
    /// The orientation band of the accept rule (rad): the solver's `orientation_band`.
    pub orientation_band: f64,
    /// Largest orientation error over all samples, sample 0 included (rad).
    pub max_error: f64,
    /// Mean orientation error over all samples (rad).
    pub mean_error: f64,
    /// Largest orientation error in the steady-state window (rad).
    pub steady_state_max_error: f64,
    /// Mean orientation error in the steady-state window (rad).
    pub steady_state_mean_error: f64,
    /// Samples outside the orientation band.
    pub samples_outside_band: u64,
}

/// Error statistics from `from_t` to the end.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "server", derive(utoipa::ToSchema))]
pub struct SteadyState {
    /// Start of the window (s).
    pub from_t: f64,
    /// Samples in the window.
    pub samples: u64,
    /// Largest position error in the window (m).
    pub max_error: f64,
    /// Mean of `|p_d − p|` per axis X, Y, Z (m).
    pub mean_abs_xyz: [f64; 3],
    /// Standard deviation of `p_d − p` per axis X, Y, Z (m).
    pub std_xyz: [f64; 3],
    /// Largest distance between the executable motion's end effector and the target in
    /// the window (m), sampled as the overall `path_deviation`.
    pub path_deviation: f64,
}

/// What the plan measured of its executable motion.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct MotionFigures {
    pub max_acceleration_ratio: f64,
    pub max_jerk_ratio: f64,
    pub path_deviation: f64,
    pub steady_path_deviation: f64,
    /// The first time up to the path's end that the deviation passed what
    /// [`super::PATH_TOLERANCE`] allows, and its value then.
    pub left_path: Option<(f64, f64)>,
    /// The same during the stop after the path's end (a path that ends at speed, as
    /// the constant law's does, is overshot while the motion brakes).
    pub overshoot: Option<(f64, f64)>,
}

/// Totals the plan loop keeps while it runs.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Counters {
    pub rounds: u64,
    pub fk_evaluations: u64,
    pub solve_ms: f64,
    pub motion_ms: f64,
}

impl Trajectory {
    /// Computes the summary and warnings once every sample is in.
    pub(crate) fn finish(
        &mut self,
        steady_from: f64,
        error_band: f64,
        c: Counters,
        motion: MotionFigures,
    ) {
        let n = self.len();
        let ts = self.sample_interval;
        let mut s = Summary {
            error_band,
            rounds: c.rounds,
            fk_evaluations: c.fk_evaluations,
            solve_ms: c.solve_ms,
            motion_ms: c.motion_ms,
            max_acceleration_ratio: motion.max_acceleration_ratio,
            max_jerk_ratio: motion.max_jerk_ratio,
            path_deviation: motion.path_deviation,
            ..Summary::default()
        };
        s.max_error = self.error.iter().copied().fold(0.0, f64::max);
        s.mean_error = self.error.iter().sum::<f64>() / n.max(1) as f64;
        let (mut acc2, mut acc_n) = (0.0, 0u64);
        for k in 1..n {
            for i in 0..self.dof {
                let v = self.velocity(k, i);
                let ratio = v.abs() / self.velocity_limit(k)[i];
                s.max_velocity_ratio = s.max_velocity_ratio.max(ratio);
                s.velocity_violations += u64::from(ratio > 1.0);
                s.max_joint_step = s.max_joint_step.max((v * ts).abs());
                if k >= 2 {
                    let a = (v - self.velocity(k - 1, i)) / ts;
                    acc2 += a * a;
                    acc_n += 1;
                }
            }
        }
        s.rms_joint_acceleration = if acc_n > 0 {
            (acc2 / acc_n as f64).sqrt()
        } else {
            0.0
        };
        s.flagged_samples = self.flagged.iter().filter(|&&f| f).count() as u64;
        s.samples_within_band = n as u64 - s.flagged_samples;
        s.steady_state = self.steady_state(steady_from);
        s.steady_state.path_deviation = motion.steady_path_deviation;
        s.orientation = self
            .orientation_band
            .map(|band| self.orientation_errors(band, steady_from));
        (s.min_limit_margin, s.joint_travel) = (self.min_limit_margin(), self.joint_travel());
        s.total_joint_travel = s.joint_travel.iter().sum();
        if s.flagged_samples > 0 {
            let first = self.flagged.iter().position(|&f| f).unwrap_or(0);
            self.warnings.push(format!(
                "{} of {} samples are outside the error band: it could not be reached within the velocity \
                 limits and round cap (first at t = {} s); their best reachable joints were taken, no limit was broken",
                s.flagged_samples,
                n,
                self.t(first)
            ));
        }
        self.summary = s;
    }

    /// The first sample of the steady-state window from `from_t`.
    fn steady_start(&self, from_t: f64) -> usize {
        let first = ((from_t / self.sample_interval) - 1e-9).ceil().max(0.0) as usize;
        first.min(self.len())
    }

    fn orientation_errors(&self, band: f64, steady_from: f64) -> OrientationErrors {
        let e = &self.orientation_error;
        let mean = |e: &[f64]| e.iter().sum::<f64>() / e.len().max(1) as f64;
        let steady = &e[self.steady_start(steady_from).min(e.len())..];
        OrientationErrors {
            orientation_band: band,
            max_error: e.iter().copied().fold(0.0, f64::max),
            mean_error: mean(e),
            steady_state_max_error: steady.iter().copied().fold(0.0, f64::max),
            steady_state_mean_error: mean(steady),
            samples_outside_band: e.iter().filter(|&&v| v > band).count() as u64,
        }
    }

    /// Each joint's `Σ_k |θ_k − θ_{k−1}|`.
    pub(super) fn joint_travel(&self) -> Vec<f64> {
        (0..self.dof)
            .map(|i| {
                (1..self.len())
                    .map(|k| (self.joints(k)[i] - self.joints(k - 1)[i]).abs())
                    .sum()
            })
            .collect()
    }

    /// The smallest distance from a limit over all samples and limited joints, as a share
    /// of the joint's range.
    pub(super) fn min_limit_margin(&self) -> Option<f64> {
        let mut margin: Option<f64> = None;
        for (i, r) in self.motion.positions.iter().enumerate() {
            let range = r.max - r.min;
            if !range.is_finite() || range <= 0.0 {
                continue;
            }
            for k in 0..self.len() {
                let q = self.joints(k)[i];
                let m = (q - r.min).min(r.max - q) / range;
                margin = Some(margin.map_or(m, |v| v.min(m)));
            }
        }
        margin
    }

    fn steady_state(&self, from_t: f64) -> SteadyState {
        let window = self.steady_start(from_t)..self.len();
        let m = window.len();
        let mut st = SteadyState {
            from_t,
            samples: m as u64,
            ..SteadyState::default()
        };
        if m == 0 {
            return st;
        }
        let mut mean = [0.0; 3];
        for k in window.clone() {
            st.max_error = st.max_error.max(self.error[k]);
            for (ax, mean_ax) in mean.iter_mut().enumerate() {
                let d = self.target[k][ax] - self.position[k][ax];
                st.mean_abs_xyz[ax] += d.abs();
                *mean_ax += d;
            }
        }
        for (abs_ax, mean_ax) in st.mean_abs_xyz.iter_mut().zip(mean.iter_mut()) {
            *abs_ax /= m as f64;
            *mean_ax /= m as f64;
        }
        for k in window {
            for (ax, mean_ax) in mean.iter().enumerate() {
                let d = self.target[k][ax] - self.position[k][ax] - mean_ax;
                st.std_xyz[ax] += d * d;
            }
        }
        for v in &mut st.std_xyz {
            *v = (*v / m as f64).sqrt();
        }
        st
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::motion::MotionSpec;
    use crate::robot::{JointRange, Unit};
    use crate::solve::Algorithm;
    use crate::trajectory::Header;
    use nalgebra::Vector3;

    /// One joint moving 0, 0.1, 0.3, 0.3 rad at Ts = 0.1 s under a 2 rad/s limit, the
    /// target 1 mm off in x from sample 2 on, sample 3 flagged.
    fn trajectory() -> Trajectory {
        let mut t = Trajectory::with_capacity(
            Header {
                robot: "r".into(),
                joint_names: vec!["j".into()],
                joint_units: vec![Unit::Rad],
                algorithm: Algorithm::Bas,
                seed: 1,
                sample_interval: 0.1,
                motion: MotionSpec {
                    sample_interval: 0.1,
                    samples: 4,
                    positions: vec![JointRange {
                        min: -1.0,
                        max: 1.0,
                    }],
                    acceleration: vec![10.0],
                    jerk: vec![1000.0],
                    stop: 0.1,
                },
            },
            4,
        );
        for (k, q) in [0.0, 0.1, 0.3, 0.3].into_iter().enumerate() {
            let off = if k >= 2 { 1e-3 } else { 0.0 };
            let p = Vector3::new(q, 0.0, 0.0);
            t.push(&[q], p, p + Vector3::new(off, 0.0, 0.0), &[2.0], k == 3);
        }
        t.finish(
            0.2,
            1e-5,
            Counters {
                rounds: 5,
                fk_evaluations: 40,
                solve_ms: 0.5,
                motion_ms: 0.1,
            },
            MotionFigures::default(),
        );
        t
    }

    #[test]
    fn the_summary_is_computed_from_the_samples() {
        let t = trajectory();
        let s = t.summary();
        assert_eq!((s.rounds, s.fk_evaluations, s.solve_ms), (5, 40, 0.5));
        assert!((s.max_error - 1e-3).abs() < 1e-15);
        assert!((s.mean_error - 0.5e-3).abs() < 1e-15);
        // Velocities 1, 2, 0 rad/s: the largest is the limit itself.
        assert!((s.max_velocity_ratio - 1.0).abs() < 1e-12);
        assert_eq!(s.velocity_violations, 0);
        assert!((s.max_joint_step - 0.2).abs() < 1e-15);
        // Accelerations (2 − 1)/0.1 = 10 and (0 − 2)/0.1 = −20.
        let rms = ((100.0 + 400.0) / 2.0f64).sqrt();
        assert!((s.rms_joint_acceleration - rms).abs() < 1e-9);
        assert_eq!(s.flagged_samples, 1);
        assert_eq!(s.error_band, 1e-5);
        assert_eq!(s.steady_state.samples, 2);
        assert!((s.steady_state.mean_abs_xyz[0] - 1e-3).abs() < 1e-15);
        assert_eq!(s.steady_state.std_xyz, [0.0; 3]);
        assert!(
            t.warnings()[0].starts_with("1 of 4 samples"),
            "{:?}",
            t.warnings()
        );
    }

    #[test]
    fn csv_and_json_carry_every_column() {
        let samples: Vec<Vec<f64>> = (0..4).map(|k| vec![0.01 * k as f64]).collect();
        let t = Trajectory::of_joints(&samples, 0.1, 2.0);
        let mut csv = Vec::new();
        t.write_csv(&mut csv).expect("csv");
        let csv = String::from_utf8(csv).expect("utf-8");
        assert_eq!(csv.lines().count(), 5);
        assert!(
            csv.starts_with(
                "t,J1,J1_velocity,J1_acceleration,x,y,z,target_x,target_y,target_z,error,flagged\n0,0,0,0,0,0,0,0,0,0,0,false\n"
            ),
            "{csv}"
        );
        let v = serde_json::to_value(t.body(Some("abc"))).expect("json");
        assert_eq!(v["id"], "abc");
        assert_eq!(v["algorithm"], "bas");
        assert_eq!(v["joint_units"], serde_json::json!(["rad"]));
        // The executable motion's velocity and acceleration, from rest.
        assert_eq!(v["samples"][0]["velocities"], serde_json::json!([0.0]));
        assert_eq!(v["samples"][0]["accelerations"], serde_json::json!([0.0]));
        assert_eq!(v["samples"][2]["velocities"][0], t.motion_velocities(2)[0]);
        assert!(t.is_finite() && t.heap_bytes() > 4 * 8);
    }
}
