//! The output grid: when each setpoint is, and which samples it needs.

use crate::motion::MotionSpec;

/// Fraction of a sample interval under which a grid time counts as on a sample, so that
/// `m · interval` landing 1 ulp beside a sample time is read as that sample.
pub(crate) const SNAP: f64 = 1e-9;

/// Where a time falls in the motion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Place {
    /// On sample `k`.
    Sample(usize),
    /// `offset` seconds into piece `k` (from sample `k` towards `k + 1`).
    Piece(usize, f64),
    /// `offset` seconds into the stop after the last sample.
    Stop(f64),
}

/// The output grid of a motion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Grid {
    sample_interval: f64,
    samples: usize,
    stop: f64,
    interval: f64,
    /// The motion's [`MotionSpec::piece_reach`].
    piece_reach: usize,
    /// Setpoints at `m · interval` up to the motion's rest.
    regular: u64,
    /// Whether one more setpoint lands on the instant the motion is at rest.
    tail: bool,
}

impl Grid {
    /// The grid at output period `interval` (s) over a motion of `spec`. Both intervals
    /// must be positive (the validated task and query guarantee it).
    pub fn new(spec: &MotionSpec, interval: f64) -> Self {
        let end = spec.rest_from();
        let steps = (end / interval + SNAP).floor();
        Self {
            sample_interval: spec.sample_interval,
            samples: spec.samples.max(1),
            stop: spec.stop,
            interval,
            piece_reach: spec.piece_reach(),
            regular: steps as u64 + 1,
            tail: (end - steps * interval) > SNAP * spec.sample_interval,
        }
    }

    /// The plan's sample interval (s).
    pub fn sample_interval(&self) -> f64 {
        self.sample_interval
    }

    /// Output period (s).
    pub fn interval(&self) -> f64 {
        self.interval
    }

    /// What the gateway should check of this grid: an output period over a second is
    /// more likely milliseconds written as seconds.
    pub fn warnings(&self) -> Vec<String> {
        crate::validation::slip_of_seconds("interval", self.interval)
            .into_iter()
            .collect()
    }

    /// Setpoints in the stream, the final one at rest included.
    pub fn len(&self) -> u64 {
        self.regular + u64::from(self.tail) + 1
    }

    /// Always false: a grid has at least its start and its rest setpoint.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// Sequence number of the final setpoint (at rest).
    pub fn last_seq(&self) -> u64 {
        self.len() - 1
    }

    /// Time of the plan's last sample (s).
    pub fn end(&self) -> f64 {
        (self.samples - 1) as f64 * self.sample_interval
    }

    /// Time from which the motion is at rest (s).
    pub fn rest_from(&self) -> f64 {
        self.end() + self.stop
    }

    /// Time of setpoint `seq` (s).
    pub fn time(&self, seq: u64) -> f64 {
        if seq < self.regular {
            seq as f64 * self.interval
        } else if self.tail && seq == self.regular {
            self.rest_from()
        } else {
            self.time(self.last_seq() - 1) + self.interval
        }
    }

    /// Where setpoint `seq` is in the motion (the final one: where the motion rests).
    pub(crate) fn place(&self, seq: u64) -> Place {
        let t = if seq >= self.last_seq() {
            self.rest_from()
        } else {
            self.time(seq)
        };
        let end = self.end();
        if t > end + SNAP * self.sample_interval {
            return Place::Stop((t - end).min(self.stop));
        }
        let u = (t / self.sample_interval).max(0.0);
        let mut k = u.floor();
        let mut frac = u - k;
        if frac > 1.0 - SNAP {
            k += 1.0;
            frac = 0.0;
        }
        let k = (k as usize).min(self.samples - 1);
        if frac < SNAP || k == self.samples - 1 {
            Place::Sample(k)
        } else {
            Place::Piece(k, frac * self.sample_interval)
        }
    }

    /// Samples that must be planned before setpoint `seq` can be computed: a point inside
    /// piece `k` needs those [`MotionSpec::samples_for_piece`] names, the motion's state
    /// at sample `k` those of piece `k - 1` (it is where that piece ends); the stop needs
    /// them all.
    pub fn samples_needed(&self, seq: u64) -> usize {
        let for_piece = |k: usize| (k + self.piece_reach).min(self.samples);
        match self.place(seq) {
            Place::Sample(0) => 1,
            Place::Sample(k) => for_piece(k - 1),
            Place::Piece(k, _) => for_piece(k),
            Place::Stop(_) => self.samples,
        }
    }
}
