//! One piece of the executable motion: from the motion's state at one sample toward the
//! next sample, or the stop after the last.
//!
//! A sample piece aims at sample `k + 1` with the central-difference velocity and
//! acceleration of samples `k, k + 1, k + 2` (the last sample: the backward velocity, no
//! acceleration), each clamped into the limits. Its velocity limit is the lowest of the
//! limits in force on the step into its target and the steps after it that the joint's
//! jerk limit needs to brake with a falling limit ([`MotionSpec::lookahead`]), so the
//! state it ends in is within the next step's limit too, and a joint at a falling limit
//! slows down in time. Its shape is the quintic that meets both states in exactly
//! `Ts` (`quintic.rs`) wherever that keeps every limit, which is smooth and follows the
//! plan closely; elsewhere (a start from rest at full path speed, a step the limits
//! cannot take in `Ts`) it is a time-synchronised, jerk-limited profile from `rsruckig`
//! (a pure-Rust port of Ruckig), given limits a little inside the real ones ([`MARGIN`])
//! so that its own rounding cannot reach them. When Ruckig cannot reach a target either,
//! the piece aims lower: the same target without acceleration, then at rest, then a plain
//! stop. The stop after the last sample is the shortest gentle quintic to rest
//! (`Pieces::stop_piece`).

use super::profile::{Profile, profile_peaks, profile_range};
use super::quintic::Quintic;
use super::{MotionSpec, POSITION_MARGIN, SampleSource, State};
use rsruckig::prelude::{
    ControlInterface, DataArrayOrVec, InputParameter, Ruckig, RuckigResult, Synchronization,
    ThrowErrorHandler, Trajectory,
};
use std::borrow::Cow;

/// Relative margin inside every velocity, acceleration and jerk limit for Ruckig.
pub const MARGIN: f64 = 1e-4;
/// What Ruckig is asked for a profile to rest, in turn, until its profile keeps the real
/// limits: joints brought to rest together or each on its own (a stop needs no common
/// timing; a joint all but at rest already is where Ruckig's synchronised profile broke
/// the jerk limit), at a share of the acceleration and jerk limits. A stop at 70% of
/// them takes about 1.4 times as long, inside the stop's 1.5-fold allowance
/// ([`super::stop_duration`]).
const REST_RETRY: [(Synchronization, f64); 4] = [
    (Synchronization::Time, 1.0),
    (Synchronization::None, 1.0),
    (Synchronization::None, 0.85),
    (Synchronization::None, 0.7),
];
/// The share of the acceleration and jerk limits a smooth stop keeps to.
const STOP_SHARE: f64 = 0.5;
/// A finite stand-in for an unbounded position limit (a continuous joint).
const UNBOUNDED: f64 = 1e9;

/// The shape of a piece.
#[derive(Debug)]
enum Shape {
    /// One quintic per joint, and its largest |acceleration| and |jerk| (found when it
    /// was checked against the limits).
    Smooth(Vec<Quintic>, Vec<(f64, f64)>),
    /// Ruckig's profile.
    Profile(Profile),
    /// No profile could be found: the start state, held (a defect).
    Hold(State),
}

/// A piece, evaluated over `[0, span]`; its shape moves over `[0, settle]` and holds its
/// end state after (a stop that comes to rest before its span is over).
#[derive(Debug)]
pub struct Piece {
    shape: Shape,
    span: f64,
    settle: f64,
}

impl Piece {
    fn new(shape: Shape, span: f64) -> Self {
        Self {
            shape,
            span,
            settle: span,
        }
    }

    fn profile(dof: usize, trajectory: Trajectory<0>, span: f64) -> Self {
        let buffer = || DataArrayOrVec::new(Some(dof), 0.0);
        let profile = Profile {
            trajectory,
            q: buffer(),
            v: buffer(),
            a: buffer(),
        };
        Self::new(Shape::Profile(profile), span)
    }

    /// The piece with its shape's motion over after `settle` seconds, at rest until
    /// `span`.
    fn settling(mut self, settle: f64) -> Self {
        self.settle = settle.min(self.span);
        self
    }

    /// Whether the piece is the smooth quintic (not a Ruckig profile).
    pub fn is_smooth(&self) -> bool {
        matches!(self.shape, Shape::Smooth(..))
    }

    /// How long the piece runs (s).
    pub fn span(&self) -> f64 {
        self.span
    }

    /// Per joint, the largest |acceleration| and |jerk| anywhere on the piece's profile
    /// (its phases are of constant jerk, so acceleration peaks at phase boundaries).
    pub fn peaks(&self) -> Cow<'_, [(f64, f64)]> {
        match &self.shape {
            Shape::Profile(p) => Cow::Owned(profile_peaks(&p.trajectory, p.q.len())),
            Shape::Smooth(_, peaks) => Cow::Borrowed(peaks),
            Shape::Hold(h) => h.a.iter().map(|a| (a.abs(), 0.0)).collect(),
        }
    }

    /// Whether no profile could be found and the piece holds its start state.
    pub fn is_hold(&self) -> bool {
        matches!(self.shape, Shape::Hold(_))
    }

    /// The state at `t` seconds into the piece (clamped into `[0, span]`).
    pub fn at(&mut self, t: f64, out: &mut State) {
        let t = t.clamp(0.0, self.settle);
        match &mut self.shape {
            Shape::Smooth(quintics, _) => {
                for (i, q) in quintics.iter().enumerate() {
                    (out.q[i], out.v[i], out.a[i]) = q.at(t);
                }
            }
            Shape::Profile(p) => {
                p.read(t, true);
                for i in 0..out.q.len() {
                    out.q[i] = p.q[i];
                    out.v[i] = p.v[i];
                    out.a[i] = p.a[i];
                }
            }
            Shape::Hold(h) => out.clone_from(h),
        }
    }

    /// The positions alone at `t` seconds into the piece (clamped likewise), the same
    /// bits as [`Piece::at`]'s: all that sampling the path deviation needs of a point.
    pub fn positions_at(&mut self, t: f64, q: &mut [f64]) {
        let t = t.clamp(0.0, self.settle);
        match &mut self.shape {
            Shape::Smooth(quintics, _) => {
                for (q, quintic) in q.iter_mut().zip(quintics.iter()) {
                    *q = quintic.position(t);
                }
            }
            Shape::Profile(p) => {
                p.read(t, false);
                for (i, q) in q.iter_mut().enumerate() {
                    *q = p.q[i];
                }
            }
            Shape::Hold(h) => q.copy_from_slice(&h.q),
        }
    }
}

/// Makes pieces: Ruckig's calculator and its input, kept between pieces.
pub(crate) struct Pieces {
    otg: Ruckig<0, ThrowErrorHandler>,
    input: InputParameter<0>,
    /// Per joint, the acceleration and jerk limits of the prepared calculation: what a
    /// profile must keep, whatever limits Ruckig itself was given.
    limits: Vec<(f64, f64)>,
    /// The prepared calculation's position limits: those a profile toward a target
    /// keeps ([`MotionSpec::aim_range`]), and the wider ones a profile to rest may use
    /// ([`MotionSpec::inner_range`]). A profile toward a target may brake onto the
    /// edge of its range; the state it leaves must still find a stop within the next
    /// piece's, whatever the rounding.
    toward_positions: [DataArrayOrVec<f64, 0>; 2],
    rest_positions: [DataArrayOrVec<f64, 0>; 2],
    dof: usize,
}

impl std::fmt::Debug for Pieces {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Pieces").field("dof", &self.dof).finish()
    }
}

/// What a piece aims at, per joint.
struct Aim {
    q: Vec<f64>,
    v: Vec<f64>,
    a: Vec<f64>,
}

impl Pieces {
    /// A maker for `dof` joints.
    pub(crate) fn new(dof: usize) -> Self {
        Self {
            otg: Ruckig::new(Some(dof), 0.001),
            input: InputParameter::new(Some(dof)),
            limits: vec![(0.0, 0.0); dof],
            toward_positions: std::array::from_fn(|_| DataArrayOrVec::new(Some(dof), 0.0)),
            rest_positions: std::array::from_fn(|_| DataArrayOrVec::new(Some(dof), 0.0)),
            dof,
        }
    }

    /// Sets the limits and the start of the next calculation.
    fn prepare(&mut self, spec: &MotionSpec, from: &State, max_velocity: &[f64]) {
        let inp = &mut self.input;
        for i in 0..self.dof {
            inp.current_position[i] = from.q[i];
            inp.current_velocity[i] = from.v[i];
            inp.current_acceleration[i] = from.a[i];
            inp.max_velocity[i] = max_velocity[i];
            inp.max_acceleration[i] = spec.acceleration[i] * (1.0 - MARGIN);
            inp.max_jerk[i] = spec.jerk[i] * (1.0 - MARGIN);
            self.limits[i] = (inp.max_acceleration[i], inp.max_jerk[i]);
            let ranges = [
                (&mut self.toward_positions, spec.aim_range(i, from.q[i])),
                (&mut self.rest_positions, spec.inner_range(i, from.q[i])),
            ];
            for ([lo, hi], range) in ranges {
                lo[i] = range.min.max(-UNBOUNDED);
                hi[i] = range.max.min(UNBOUNDED);
            }
        }
    }

    /// Gives Ruckig the prepared position limits of a profile to rest, or of one
    /// toward a target.
    fn give_positions(&mut self, to_rest: bool) {
        let [lo, hi] = if to_rest {
            &self.rest_positions
        } else {
            &self.toward_positions
        };
        self.input.min_position = Some(lo.clone());
        self.input.max_position = Some(hi.clone());
    }

    /// A profile toward `aim` (position interface) taking at least `duration`. It is
    /// given a [`MARGIN`] less of the acceleration and jerk limits than a profile to
    /// rest is, so that whatever state it leaves (braking hard toward a position limit,
    /// say) a stop from there is at least as strong as the braking that led to it.
    fn toward(&mut self, aim: &Aim, duration: f64) -> Option<Trajectory<0>> {
        self.give_positions(false);
        self.give_limits(1.0 - MARGIN);
        let inp = &mut self.input;
        inp.control_interface = ControlInterface::Position;
        inp.minimum_duration = Some(duration);
        for i in 0..self.dof {
            inp.target_position[i] = aim.q[i];
            inp.target_velocity[i] = aim.v[i];
            inp.target_acceleration[i] = aim.a[i];
        }
        self.calculate()
    }

    /// A profile to zero velocity and acceleration (velocity interface), taking at most
    /// `within`. When Ruckig's profile at the limits breaks them (seen from a braking
    /// start: a joint's jerk 13% over), it is asked again as [`REST_RETRY`] lists: a
    /// gentler stop, checked against the real limits all the same.
    fn rest_profile(&mut self, within: f64) -> Option<Trajectory<0>> {
        self.give_positions(true);
        let inp = &mut self.input;
        inp.control_interface = ControlInterface::Velocity;
        inp.minimum_duration = None;
        for i in 0..self.dof {
            inp.target_velocity[i] = 0.0;
            inp.target_acceleration[i] = 0.0;
        }
        let found = REST_RETRY.into_iter().find_map(|(synchronization, share)| {
            self.input.synchronization = synchronization;
            self.give_limits(share);
            self.calculate().filter(|t| t.get_duration() <= within)
        });
        self.input.synchronization = Synchronization::Time;
        self.give_limits(1.0);
        self.input.control_interface = ControlInterface::Position;
        found
    }

    /// Gives Ruckig `share` of the prepared acceleration and jerk limits.
    fn give_limits(&mut self, share: f64) {
        for (i, &(a, j)) in self.limits.iter().enumerate() {
            self.input.max_acceleration[i] = a * share;
            self.input.max_jerk[i] = j * share;
        }
    }

    /// Ruckig's profile for the prepared input, if it finds one that keeps the prepared
    /// limits. A profile past them (seen from a braking start, where a joint's jerk came
    /// out 13% over) is refused like no profile, so that the next fallback runs and no
    /// piece of the motion breaks a limit.
    fn calculate(&mut self) -> Option<Trajectory<0>> {
        let mut traj = Trajectory::new(Some(self.dof));
        match self.otg.calculate(&self.input, &mut traj) {
            Ok(RuckigResult::Working | RuckigResult::Finished) => {
                let within = profile_peaks(&traj, self.dof)
                    .into_iter()
                    .zip(&self.limits)
                    .all(|((a, j), &(a_max, j_max))| {
                        a <= a_max * (1.0 + MARGIN / 2.0) && j <= j_max * (1.0 + MARGIN / 2.0)
                    });
                // The position limits Ruckig was given are at least a POSITION_MARGIN
                // inside the real ones; half of it absorbs the phases' rounding.
                let (lo, hi) = (&self.input.min_position, &self.input.max_position);
                let inside = |i: usize, (min, max): (f64, f64)| {
                    let slack = POSITION_MARGIN / 2.0;
                    lo.as_ref().is_none_or(|lo| min >= lo[i] - slack)
                        && hi.as_ref().is_none_or(|hi| max <= hi[i] + slack)
                };
                let kept = profile_range(&traj, self.dof)
                    .into_iter()
                    .enumerate()
                    .all(|(i, r)| inside(i, r));
                (within && kept).then_some(traj)
            }
            _ => None,
        }
    }

    /// Piece `k`: from `from` (the motion at sample `k`) toward sample `k + 1`.
    pub(crate) fn sample_piece(
        &mut self,
        spec: &MotionSpec,
        src: &impl SampleSource,
        k: usize,
        from: &State,
    ) -> Piece {
        let ts = spec.sample_interval;
        let last = spec.samples - 1;
        let (q0, q1) = (src.joints(k), src.joints(k + 1));
        let after = (k + 2 <= last).then(|| src.joints(k + 2));
        let max_velocity: Vec<f64> = (0..self.dof)
            .map(|i| {
                let through = (k + 1 + spec.lookahead(i)).min(last).max(k + 1);
                (k + 1..=through)
                    .map(|j| src.velocity_limit(j)[i])
                    .fold(f64::INFINITY, f64::min)
                    * (1.0 - MARGIN)
            })
            .collect();
        let mut aim = Aim {
            q: (0..self.dof)
                .map(|i| {
                    let range = spec.aim_range(i, from.q[i]);
                    q1[i].clamp(range.min, range.max)
                })
                .collect(),
            v: vec![0.0; self.dof],
            a: vec![0.0; self.dof],
        };
        for i in 0..self.dof {
            let (v, a) = match after {
                Some(q2) => (
                    (q2[i] - q0[i]) / (2.0 * ts),
                    (q2[i] - 2.0 * q1[i] + q0[i]) / (ts * ts),
                ),
                None => ((q1[i] - q0[i]) / ts, 0.0),
            };
            // The limits a profile toward the aim is given ([`Pieces::toward`]), so that
            // Ruckig takes the aim as a target within them.
            let toward_share = (1.0 - MARGIN) * (1.0 - MARGIN);
            let (vmax, amax, jmax) = (
                max_velocity[i],
                spec.acceleration[i] * toward_share,
                spec.jerk[i] * toward_share,
            );
            let mut v = v.clamp(-vmax, vmax);
            let mut a = a.clamp(-amax, amax);
            // The velocity the target reaches once its acceleration is brought to zero
            // must be inside the limit too, or no profile can end there.
            if (v + a * a.abs() / (2.0 * jmax)).abs() > vmax {
                a = 0.0;
            }
            // And the target must leave room to stop before the position limit it moves
            // toward: a state that cannot is one no later piece can leave.
            let range = spec.aim_range(i, from.q[i]);
            // At rest the acceleration says where the joint is going.
            let heading = if v != 0.0 { v.signum() } else { a.signum() };
            let room = if heading >= 0.0 {
                range.max - aim.q[i]
            } else {
                aim.q[i] - range.min
            };
            let (speed, toward) = (v.abs(), a * heading);
            if stopping_distance(speed, toward, amax, jmax) > room {
                a = if toward > 0.0 { 0.0 } else { a };
                if stopping_distance(speed, 0.0, amax, jmax) > room {
                    v = heading * stopping_speed(room, amax, jmax);
                }
            }
            aim.v[i] = v;
            aim.a[i] = a;
        }
        if let Some(smooth) = smooth(spec, from, &aim, &max_velocity, ts, 1.0) {
            return Piece::new(smooth, ts);
        }
        self.prepare(spec, from, &max_velocity);
        if let Some(t) = self.toward(&aim, ts) {
            return Piece::profile(self.dof, t, ts);
        }
        aim.a.iter_mut().for_each(|a| *a = 0.0);
        if let Some(t) = self.toward(&aim, ts) {
            return Piece::profile(self.dof, t, ts);
        }
        aim.v.iter_mut().for_each(|v| *v = 0.0);
        if let Some(t) = self.toward(&aim, ts) {
            return Piece::profile(self.dof, t, ts);
        }
        match self.rest_profile(f64::INFINITY) {
            Some(t) => Piece::profile(self.dof, t, ts),
            None => Piece::new(Shape::Hold(from.clone()), ts),
        }
    }

    /// The stop after the last sample: from `from` to rest within `spec.stop`, then
    /// held. Smoothly where a quintic can: the shortest one (to within 1 %) that comes
    /// to rest `v·d/2 + a·d²/12` further on and keeps every limit at [`STOP_SHARE`] of
    /// its acceleration and jerk limits, so the motion leaves the path's end as little
    /// as a gentle stop allows; else the quintic over the whole stop at the full limits;
    /// else Ruckig's time-optimal profile to rest.
    pub(crate) fn stop_piece(
        &mut self,
        spec: &MotionSpec,
        src: &impl SampleSource,
        from: &State,
    ) -> Piece {
        let limit = src.velocity_limit(spec.samples - 1);
        let max_velocity: Vec<f64> = limit.iter().map(|l| l * (1.0 - MARGIN)).collect();
        let quintic_stop = |d: f64, share: f64| {
            let aim = Aim {
                q: (0..from.q.len())
                    .map(|i| from.q[i] + from.v[i] * d / 2.0 + from.a[i] * d * d / 12.0)
                    .collect(),
                v: vec![0.0; from.q.len()],
                a: vec![0.0; from.q.len()],
            };
            smooth(spec, from, &aim, &max_velocity, d, share)
        };
        if quintic_stop(spec.stop, STOP_SHARE).is_some() {
            // Longer quintics are gentler; bisect down to the shortest that fits.
            let (mut short, mut long) = (0.0, spec.stop);
            while long - short > 0.01 * long {
                let mid = 0.5 * (short + long);
                if quintic_stop(mid, STOP_SHARE).is_some() {
                    long = mid;
                } else {
                    short = mid;
                }
            }
            if let Some(q) = quintic_stop(long, STOP_SHARE) {
                return Piece::new(q, spec.stop).settling(long);
            }
        }
        if let Some(q) = quintic_stop(spec.stop, 1.0) {
            return Piece::new(q, spec.stop);
        }
        self.prepare(spec, from, &max_velocity);
        match self.rest_profile(spec.stop) {
            Some(t) => {
                let settle = t.get_duration();
                Piece::profile(self.dof, t, spec.stop).settling(settle)
            }
            None => Piece::new(Shape::Hold(from.clone()), spec.stop),
        }
    }
}

/// An upper bound on how far a joint moving at `speed` with acceleration `toward` (both
/// in its direction of motion) travels before it can be at rest, braking at `amax` with
/// its jerk held to `jmax`: first its acceleration brought to zero (when it pushes
/// on), then built to `-amax`, at the speed reached, then the braking itself.
fn stopping_distance(speed: f64, toward: f64, amax: f64, jmax: f64) -> f64 {
    let push = toward.max(0.0);
    let unpushed = push / jmax;
    let peak = speed + push * push / (2.0 * jmax);
    peak * unpushed + peak * amax / jmax + peak * peak / (2.0 * amax)
}

/// The largest speed from which [`stopping_distance`] (without acceleration) is at most
/// `room`: the positive root of `v²/(2A) + v·A/J = room`.
fn stopping_speed(room: f64, amax: f64, jmax: f64) -> f64 {
    let ramp = amax * amax / jmax;
    (ramp * ramp + 2.0 * amax * room.max(0.0)).sqrt() - ramp
}

/// The quintic of every joint from `from` to `aim` in `ts`, if each keeps its position
/// range, `max_velocity`, and `share` of its acceleration and jerk limits (less the
/// margin) over the whole piece: the [`Shape::Smooth`] of them and their peaks.
fn smooth(
    spec: &MotionSpec,
    from: &State,
    aim: &Aim,
    max_velocity: &[f64],
    ts: f64,
    share: f64,
) -> Option<Shape> {
    let dof = from.q.len();
    let (mut quintics, mut peaks) = (Vec::with_capacity(dof), Vec::with_capacity(dof));
    for (i, &v_max) in max_velocity.iter().enumerate() {
        let q = Quintic::hermite(
            (from.q[i], from.v[i], from.a[i]),
            (aim.q[i], aim.v[i], aim.a[i]),
            ts,
        );
        // Jerk is a quadratic and acceleration a cubic, so their peaks are cheap (and
        // kept for the piece's figures). A piece may keep the acceleration it starts
        // with (the previous piece kept the limit to reach it), so a stop from a joint
        // at its limit is not refused for starting there.
        let (acceleration, jerk) = (q.peak(2, ts), q.peak(3, ts));
        let a_allowed = (spec.acceleration[i] * share * (1.0 - MARGIN))
            .max(from.a[i].abs().min(spec.acceleration[i] * (1.0 - MARGIN)));
        let moves = jerk <= spec.jerk[i] * share * (1.0 - MARGIN) && acceleration <= a_allowed;
        if !moves {
            return None;
        }
        // With |a| ≤ A the speed stays within (|v₀| + |v₁| + A·Ts)/2; only close to
        // the limit is the exact peak needed.
        let bound = 0.5 * (from.v[i].abs() + aim.v[i].abs() + acceleration * ts);
        let speed = if bound <= v_max { bound } else { q.peak(1, ts) };
        if speed > v_max {
            return None;
        }
        // The positions stay within `speed · ts` of both ends; only near a position
        // limit are the exact extremes needed.
        let range = spec.inner_range(i, from.q[i]);
        let (near, far) = (from.q[i].min(aim.q[i]), from.q[i].max(aim.q[i]));
        let inside = near - speed * ts >= range.min && far + speed * ts <= range.max;
        let fits = inside || {
            let (lo, hi) = q.range(0, ts);
            lo >= range.min && hi <= range.max
        };
        if !fits {
            return None;
        }
        quintics.push(q);
        peaks.push((acceleration, jerk));
    }
    Some(Shape::Smooth(quintics, peaks))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_stopping_speed_is_the_one_whose_stop_fills_the_room() {
        for (room, a, j) in [(0.0, 8.57, 4284.0), (0.03, 15.7, 7859.0), (1.2, 0.8, 40.0)] {
            let v = stopping_speed(room, a, j);
            assert!(v >= 0.0);
            assert!((stopping_distance(v, 0.0, a, j) - room).abs() <= 1e-12 * (1.0 + room));
        }
        // Accelerating on toward the limit needs more room than coasting.
        assert!(stopping_distance(1.0, 2.0, 8.0, 40.0) > stopping_distance(1.0, 0.0, 8.0, 40.0));
        // The bound holds a real jerk-limited stop, a = 0 → −A → 0 (distance
        // v²/(2A) + v·A/(2J) when A is reached).
        let (v, a, j) = (1.0, 8.0, 40.0);
        assert!(stopping_distance(v, 0.0, a, j) >= v * v / (2.0 * a) + v * a / (2.0 * j));
    }
}
