//! What the plan reports of its executable motion, gathered piece by piece as the motion
//! is built: the largest acceleration and jerk over each limit (from the pieces' own
//! profiles, exact over continuous time, so at least what any 1 ms sampling could see),
//! and the end effector's largest distance from the target, sampled every
//! [`DEVIATION_STEP`] (a gateway's strictest rate) with the robot's own kinematics, or
//! [`DEVIATION_POINTS`] times per sample interval where that is coarser: a piece is one
//! smooth quintic over `Ts` against a smooth path, so its deviation changes on the scale
//! of the piece, and 1 ms over a 0.2 s piece cost more than the solve (30,000 forward
//! kinematics on the paper's 30 s case).

use crate::motion::{MotionSpec, Piece, State};
use crate::task::Task;
use crate::trajectory::{MotionFigures, PATH_TOLERANCE, Trajectory};

/// The sampling of the path deviation (s): what a 1 kHz gateway sees.
pub(crate) const DEVIATION_STEP: f64 = 1e-3;
/// The fewest points per sample interval at which the deviation is sampled.
pub(crate) const DEVIATION_POINTS: f64 = 32.0;

/// Gathers [`MotionFigures`] over the pieces of one plan, in order.
pub(crate) struct Figures<'a> {
    task: &'a Task,
    spec: &'a MotionSpec,
    step: f64,
    next: u64,
    /// The joints at the next two points.
    q: [Vec<f64>; 2],
    pub figures: MotionFigures,
}

impl<'a> Figures<'a> {
    pub(crate) fn new(task: &'a Task, spec: &'a MotionSpec) -> Self {
        Self {
            task,
            spec,
            step: DEVIATION_STEP.max(spec.sample_interval / DEVIATION_POINTS),
            next: 0,
            q: std::array::from_fn(|_| vec![0.0; spec.dof()]),
            figures: MotionFigures::default(),
        }
    }

    /// Takes in the piece that starts at `t0`, of the plan whose samples so far are
    /// `traj`'s (their errors tell how far the plan itself is from the path).
    pub(crate) fn observe(&mut self, t0: f64, piece: &mut Piece, traj: &Trajectory) {
        for (i, &(a, j)) in piece.peaks().iter().enumerate() {
            let f = &mut self.figures;
            f.max_acceleration_ratio = f.max_acceleration_ratio.max(a / self.spec.acceleration[i]);
            f.max_jerk_ratio = f.max_jerk_ratio.max(j / self.spec.jerk[i]);
        }
        let chain = self.task.robot.chain();
        let end = t0 + piece.span();
        while self.time(0) < end {
            // Two points at a time, one in each lane of the same forward kinematics (the
            // same bits as one at a time) and of the targets' sines; past the piece's
            // end, the second lane keeps the joints of an earlier point and is not read.
            let times = [self.time(0), self.time(1)];
            let count = if times[1] < end { 2 } else { 1 };
            for (q, t) in self.q.iter_mut().zip(times).take(count) {
                piece.positions_at(t - t0, q);
            }
            let [a, b] = &self.q;
            let tips = chain.position_pair(a, b);
            let targets = self.task.targets_at(times);
            for ((t, tip), target) in times.into_iter().zip(tips).zip(targets).take(count) {
                self.record(t, (tip - target).norm(), traj);
            }
        }
    }

    /// The time of the point `ahead` points after the next one.
    fn time(&self, ahead: u64) -> f64 {
        (self.next + ahead) as f64 * self.step
    }

    /// Takes in the tip's distance from the target at the next point, time `t`. The
    /// motion leaves the path when it is [`PATH_TOLERANCE`] further from it than the
    /// plan's own samples on either side are (a flagged sample's error is the plan's,
    /// and reported as such).
    fn record(&mut self, t: f64, deviation: f64, traj: &Trajectory) {
        let last = traj.len().saturating_sub(1);
        let k = ((t / self.spec.sample_interval).floor().max(0.0) as usize).min(last);
        let own = traj.error(k).max(traj.error((k + 1).min(last)));
        let f = &mut self.figures;
        f.path_deviation = f.path_deviation.max(deviation);
        if deviation > own + PATH_TOLERANCE {
            let crossed = if t <= self.spec.end() {
                &mut f.left_path
            } else {
                &mut f.overshoot
            };
            crossed.get_or_insert((t, deviation));
        }
        if t >= self.task.steady_state_from && t <= self.spec.end() {
            f.steady_path_deviation = f.steady_path_deviation.max(deviation);
        }
        self.next += 1;
    }

    /// The motion at rest at `state` after its last piece.
    pub(crate) fn observe_rest(&mut self, state: &State, traj: &Trajectory) {
        let chain = self.task.robot.chain();
        let deviation = (chain.position(&state.q) - self.task.target_at(self.spec.end())).norm();
        self.figures.path_deviation = self.figures.path_deviation.max(deviation);
        let own = traj.len().checked_sub(1).map_or(0.0, |k| traj.error(k));
        if deviation > own + PATH_TOLERANCE {
            let f = &mut self.figures;
            f.overshoot
                .get_or_insert((self.spec.rest_from(), deviation));
        }
    }
}
