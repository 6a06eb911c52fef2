//! The executable motion: one trajectory through the plan's samples, continuous in
//! position, velocity and acceleration, that starts at rest at the start joints, keeps
//! every joint within its position limits, its velocity limit in force, its acceleration
//! and its jerk limit, and comes to rest after the last sample.
//!
//! It is built piece by piece, one piece per sample interval (`piece.rs`): from the
//! motion's state at sample `k` toward sample `k + 1` with the velocity and acceleration
//! the samples around it imply, in exactly `Ts` when the limits allow it (Ruckig's
//! time-synchronised, jerk-limited profiles, through `rsruckig`). When they do not, the
//! piece is the profile's first `Ts` and the motion lags, within every limit, until it
//! catches up. After the last sample a stop piece of fixed length brings every joint to
//! rest. The state at each sample time is what the planner reports and stores; any
//! instant of the motion is recomputed from the state before it, the same way every
//! time, so a stream, a resumed stream and a stored plan give the same numbers.

mod piece;
mod profile;
mod quintic;

pub use piece::Piece;
pub(crate) use piece::Pieces;

use crate::robot::JointRange;

/// How far inside each position limit the motion is built (rad, or m for a prismatic
/// joint). The motion is evaluated at times its checks never saw (a 1 ms stream's, a
/// resumed one's), and a polynomial or a Ruckig profile evaluated there rounds
/// differently from its extremes as computed: seen up to 5e-11 rad past a limit the
/// samples touch. A margin many orders above that rounding, and far below anything a
/// robot resolves, keeps every evaluation inside the limits that the last check holds
/// exactly.
pub const POSITION_MARGIN: f64 = 1e-7;

/// What every piece of one plan's motion is held to.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MotionSpec {
    /// Ts (s).
    pub sample_interval: f64,
    /// Samples of the plan.
    pub samples: usize,
    /// Position limits per joint.
    pub positions: Vec<JointRange>,
    /// Acceleration limits per joint (rad/s², m/s²).
    pub acceleration: Vec<f64>,
    /// Jerk limits per joint (rad/s³, m/s³).
    pub jerk: Vec<f64>,
    /// Length of the stop after the last sample (s).
    pub stop: f64,
}

impl MotionSpec {
    /// Time of the last sample, T (s).
    pub fn end(&self) -> f64 {
        (self.samples.max(1) - 1) as f64 * self.sample_interval
    }

    /// Time the motion is at rest for good, T plus the stop (s).
    pub fn rest_from(&self) -> f64 {
        self.end() + self.stop
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.positions.len()
    }

    /// The range the motion keeps joint `i` in on a piece that starts at `from`: its
    /// position limits less [`POSITION_MARGIN`] on each side, widened to take in `from`
    /// (a start configuration on a limit).
    pub fn inner_range(&self, i: usize, from: f64) -> JointRange {
        self.shrunk(i, POSITION_MARGIN, from)
    }

    /// The range a piece starting at `from` aims joint `i` into: [`MotionSpec::inner_range`]
    /// less another [`POSITION_MARGIN`], so that a profile braking onto an aim at its edge
    /// has room for its own rounding before the range the motion keeps.
    pub fn aim_range(&self, i: usize, from: f64) -> JointRange {
        self.shrunk(i, 2.0 * POSITION_MARGIN, from)
    }

    /// Joint `i`'s limits less `margin` on each side (its middle when the range is
    /// narrower), widened to take in `from`.
    fn shrunk(&self, i: usize, margin: f64, from: f64) -> JointRange {
        let range = self.positions[i];
        let (lo, hi) = if range.max - range.min > 2.0 * margin {
            (range.min + margin, range.max - margin)
        } else {
            let middle = 0.5 * (range.min + range.max);
            (middle, middle)
        };
        JointRange {
            min: lo.min(from),
            max: hi.max(from),
        }
    }

    /// Steps after the one into a piece's target whose velocity limits the state it ends
    /// in must already keep, for joint `i`: one, plus the steps its jerk limit takes to
    /// build its whole acceleration (`A/J`). A joint at its limit when the limit falls
    /// must slow down with it, and its jerk limit lets it reach the limit's rate of fall
    /// (at most `A/2`, `task::dynamics::check_rate`) only after up to `A/(2J)`; aiming
    /// that far below the step's own limit leaves it the room (twice over) to fall
    /// behind the limit while it brakes, without passing the limit in force.
    pub fn lookahead(&self, i: usize) -> usize {
        let build = self.acceleration[i] / (self.jerk[i] * self.sample_interval);
        // A zero jerk limit cannot be (validation); an infinite quotient reaches no
        // further than the plan.
        1 + build.ceil().clamp(0.0, self.samples as f64) as usize
    }

    /// Samples that must be planned before the motion is known on piece `k`: its target,
    /// the sample after (for the target's velocity), and the limits of every step its
    /// [`MotionSpec::lookahead`] reaches.
    pub fn samples_for_piece(&self, k: usize) -> usize {
        (k + self.piece_reach()).min(self.samples)
    }

    /// How many samples past `k` piece `k` reads: its target, the sample after, and
    /// the largest [`MotionSpec::lookahead`] of any joint.
    pub fn piece_reach(&self) -> usize {
        let widest = (0..self.dof()).map(|i| self.lookahead(i)).max();
        2 + widest.unwrap_or(1)
    }
}

/// The longest stop a plan may need: for each joint, the time to brake from its fastest
/// limit in force (`max_speed`) at its acceleration limit, plus the time its jerk limit
/// takes to reach that acceleration twice, with half again as margin; at least 10 ms.
pub fn stop_duration(max_speed: &[f64], acceleration: &[f64], jerk: &[f64]) -> f64 {
    let worst = max_speed
        .iter()
        .zip(acceleration)
        .zip(jerk)
        .map(|((v, a), j)| v / a + 2.0 * a / j)
        .fold(0.0, f64::max);
    (1.5 * worst).max(0.01)
}

/// Planned samples as the motion reads them: complete (a stored plan) or growing (a plan
/// still being solved).
pub trait SampleSource {
    /// Samples available now.
    fn available(&self) -> usize;
    /// Joints of sample `k` (rad or m).
    fn joints(&self, k: usize) -> &[f64];
    /// Velocity limit in force over the step into sample `k` (rad/s or m/s).
    fn velocity_limit(&self, k: usize) -> &[f64];
}

/// The motion's state at one instant.
#[derive(Debug, Clone, PartialEq)]
pub struct State {
    /// Positions (rad or m).
    pub q: Vec<f64>,
    /// Velocities (rad/s or m/s).
    pub v: Vec<f64>,
    /// Accelerations (rad/s² or m/s²).
    pub a: Vec<f64>,
}

impl State {
    /// At rest at `q`.
    pub fn rest(q: &[f64]) -> Self {
        let zeros = vec![0.0; q.len()];
        Self {
            q: q.to_vec(),
            v: zeros.clone(),
            a: zeros,
        }
    }

    /// Whether every number is finite.
    pub fn is_finite(&self) -> bool {
        self.q
            .iter()
            .chain(&self.v)
            .chain(&self.a)
            .all(|x| x.is_finite())
    }
}

/// The motion's state at every sample time, computed as the samples arrive.
#[derive(Debug)]
pub struct MotionBuilder {
    spec: MotionSpec,
    pieces: Pieces,
    states: Vec<State>,
    faults: u64,
    first_fault: Option<f64>,
}

impl MotionBuilder {
    /// A builder for a motion of `spec`.
    pub fn new(spec: MotionSpec) -> Self {
        let dof = spec.dof();
        Self {
            spec,
            pieces: Pieces::new(dof),
            states: Vec::new(),
            faults: 0,
            first_fault: None,
        }
    }

    /// The spec.
    pub fn spec(&self) -> &MotionSpec {
        &self.spec
    }

    /// The states known so far: state `k` is the motion at sample `k`'s time.
    pub fn states(&self) -> &[State] {
        &self.states
    }

    /// Pieces whose every fallback failed and that hold the last state instead (a
    /// defect; the last check before a setpoint leaves would refuse the motion there).
    pub fn faults(&self) -> u64 {
        self.faults
    }

    /// The start time of the first such piece (s).
    pub fn first_fault(&self) -> Option<f64> {
        self.first_fault
    }

    /// Counts `piece`, starting at `t0`, when it holds.
    fn count(&mut self, t0: f64, piece: &Piece) {
        if piece.is_hold() {
            self.faults += 1;
            self.first_fault.get_or_insert(t0);
        }
    }

    /// Computes every state that the available samples allow.
    pub fn advance(&mut self, src: &impl SampleSource) {
        self.advance_with(src, &mut |_, _| {});
    }

    /// [`MotionBuilder::advance`], showing each new piece and its start time to
    /// `observe` before the state it ends in is taken.
    pub fn advance_with(
        &mut self,
        src: &impl SampleSource,
        observe: &mut dyn FnMut(f64, &mut Piece),
    ) {
        if self.states.is_empty() && src.available() > 0 {
            self.states.push(State::rest(src.joints(0)));
        }
        while self.states.len() < self.spec.samples {
            let k = self.states.len() - 1;
            if src.available() < self.spec.samples_for_piece(k) {
                return;
            }
            let mut piece = self
                .pieces
                .sample_piece(&self.spec, src, k, &self.states[k]);
            let t0 = k as f64 * self.spec.sample_interval;
            self.count(t0, &piece);
            observe(t0, &mut piece);
            let mut next = self.states[k].clone();
            piece.at(self.spec.sample_interval, &mut next);
            self.states.push(next);
        }
    }

    /// The stop after the last sample, once every state is known.
    pub fn stop(&mut self, src: &impl SampleSource) -> Option<Piece> {
        let last = self.states.get(self.spec.samples.checked_sub(1)?)?;
        let piece = self.pieces.stop_piece(&self.spec, src, last);
        self.count(self.spec.end(), &piece);
        Some(piece)
    }

    /// The states, once every sample is in.
    pub fn into_states(self) -> Vec<State> {
        self.states
    }
}
