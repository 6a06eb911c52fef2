//! Setpoints for a robot gateway: a plan resampled onto the output grid, and the last
//! check before anything leaves the service. Streams (HTTP or not) are built on this.
//!
//! **Resampling.** Between two planned samples the joints move on the straight line
//! from one to the next, i.e. at the planned step's constant velocity. A setpoint at a
//! time between samples is the point of that line. Two facts follow, and the check
//! below enforces both again for every setpoint, so a bug here aborts a stream instead of
//! moving a robot:
//! - every setpoint lies between two planned samples, each inside the position limits,
//!   so it is inside them too (the box is convex);
//! - the displacement over an output step is the integral of the planned velocity over
//!   it, so it is at most the integral of the limit in force (`Ts`-wise constant, as the
//!   planner used it). For an output step inside one planned step that is exactly
//!   `interval · limit`; across a sample it is the overlap-weighted sum.
//!
//! **Grid.** Setpoint `m` is at `t = m · interval` up to the plan's end; if the end is not
//! on the grid, one more setpoint lands on it; then a final setpoint repeats the last
//! position one interval later with zero velocity: the stream ends at rest.

use crate::Trajectory;
use crate::robot::JointRange;
use serde::Serialize;

/// Fraction of a sample interval under which a grid time counts as on a sample, so that
/// `m · interval` landing 1 ulp beside a sample time does not interpolate by 1e-16.
const SNAP: f64 = 1e-9;

/// Planned samples as a stream reads them: complete (a stored plan) or growing (a plan
/// that is still being solved).
pub trait Samples {
    /// Sample interval Ts (s).
    fn sample_interval(&self) -> f64;
    /// Samples available now.
    fn available(&self) -> usize;
    /// Joints of sample `k` (rad).
    fn joints(&self, k: usize) -> &[f64];
    /// Velocity limit in force over the step into sample `k` (rad/s).
    fn velocity_limit(&self, k: usize) -> &[f64];
}

impl Samples for Trajectory {
    fn sample_interval(&self) -> f64 {
        Trajectory::sample_interval(self)
    }
    fn available(&self) -> usize {
        self.len()
    }
    fn joints(&self, k: usize) -> &[f64] {
        Trajectory::joints(self, k)
    }
    fn velocity_limit(&self, k: usize) -> &[f64] {
        Trajectory::velocity_limit(self, k)
    }
}

/// The samples of a plan in progress, appended as the planner accepts them.
#[derive(Debug, Clone)]
pub struct GrowingSamples {
    sample_interval: f64,
    dof: usize,
    joints: Vec<f64>,
    limits: Vec<f64>,
}

impl GrowingSamples {
    /// No samples yet, for `dof` joints at interval `sample_interval`.
    pub fn new(sample_interval: f64, dof: usize) -> Self {
        Self {
            sample_interval,
            dof,
            joints: Vec::new(),
            limits: Vec::new(),
        }
    }

    /// Appends the next sample.
    pub fn push(&mut self, joints: &[f64], velocity_limit: &[f64]) {
        self.joints.extend_from_slice(joints);
        self.limits.extend_from_slice(velocity_limit);
    }
}

impl Samples for GrowingSamples {
    fn sample_interval(&self) -> f64 {
        self.sample_interval
    }
    fn available(&self) -> usize {
        self.joints.len() / self.dof.max(1)
    }
    fn joints(&self, k: usize) -> &[f64] {
        &self.joints[k * self.dof..(k + 1) * self.dof]
    }
    fn velocity_limit(&self, k: usize) -> &[f64] {
        &self.limits[k * self.dof..(k + 1) * self.dof]
    }
}

/// Where a time falls in the plan: sample `k` plus `frac` of the step to `k + 1`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Location {
    k: usize,
    frac: f64,
}

/// The output grid of a plan of `samples` samples.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Grid {
    sample_interval: f64,
    samples: usize,
    interval: f64,
    /// Setpoints at `m · interval`.
    regular: u64,
    /// Whether one more setpoint lands on the plan's end.
    tail: bool,
}

impl Grid {
    /// The grid at output period `interval` (s) over `samples` samples `sample_interval`
    /// apart. Both intervals must be positive and `samples` at least 1 (the validated
    /// task and query guarantee it).
    pub fn new(sample_interval: f64, samples: usize, interval: f64) -> Self {
        let end = (samples.max(1) - 1) as f64 * sample_interval;
        let steps = (end / interval + SNAP).floor();
        let regular = steps as u64 + 1;
        let tail = (end - steps * interval) > SNAP * sample_interval;
        Self {
            sample_interval,
            samples: samples.max(1),
            interval,
            regular,
            tail,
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

    /// Time of setpoint `seq` (s).
    pub fn time(&self, seq: u64) -> f64 {
        if seq < self.regular {
            seq as f64 * self.interval
        } else if self.tail && seq == self.regular {
            self.end()
        } else {
            self.time(self.last_seq() - 1) + self.interval
        }
    }

    /// Samples that must be planned before setpoint `seq` can be computed.
    pub fn samples_needed(&self, seq: u64) -> usize {
        if seq >= self.last_seq() - 1 {
            return self.samples;
        }
        let at = self.locate(self.time(seq));
        (at.k + 1 + usize::from(at.frac > 0.0)).min(self.samples)
    }

    fn end(&self) -> f64 {
        (self.samples - 1) as f64 * self.sample_interval
    }

    fn locate(&self, t: f64) -> Location {
        let u = (t / self.sample_interval).max(0.0);
        let mut k = u.floor();
        let mut frac = u - k;
        if frac < SNAP {
            frac = 0.0;
        } else if frac > 1.0 - SNAP {
            k += 1.0;
            frac = 0.0;
        }
        let k = k as usize;
        if k >= self.samples - 1 {
            Location {
                k: self.samples - 1,
                frac: 0.0,
            }
        } else {
            Location { k, frac }
        }
    }
}

/// One setpoint as a gateway gets it.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[cfg_attr(feature = "server", derive(utoipa::ToSchema))]
pub struct Setpoint {
    /// Sequence number, from 0, without gaps.
    pub seq: u64,
    /// Time from the start of the trajectory (s).
    pub t: f64,
    /// Joint positions (rad).
    pub joints: Vec<f64>,
    /// Mean joint velocities over the step from the previous setpoint (rad/s); 0 for the
    /// first and the last.
    pub velocities: Vec<f64>,
}

/// A setpoint that failed the last check: it was not sent.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Fault {
    /// The setpoint that failed.
    pub seq: u64,
    /// Which joint and which limit, in words.
    pub detail: String,
}

/// The last check before a setpoint leaves: finite, inside the position limits, and a
/// step from the previous setpoint within what the velocity limit in force allows.
#[derive(Debug, Clone)]
pub struct Guard {
    limits: Vec<JointRange>,
}

impl Guard {
    /// A guard for joints with these position limits.
    pub fn new(limits: Vec<JointRange>) -> Self {
        Self { limits }
    }

    /// Checks `joints` (setpoint `seq`) against the limits and, when there is one, the
    /// step from `previous` against `allowance` (rad per joint).
    pub fn check(
        &self,
        seq: u64,
        joints: &[f64],
        previous: Option<&[f64]>,
        allowance: &[f64],
    ) -> Result<(), Fault> {
        let fault = |detail: String| Err(Fault { seq, detail });
        if joints.len() != self.limits.len() {
            return fault(format!(
                "setpoint {seq} has {} joints; the robot has {}",
                joints.len(),
                self.limits.len()
            ));
        }
        for (i, (&q, range)) in joints.iter().zip(&self.limits).enumerate() {
            let (lo, hi) = (range.min, range.max);
            if !q.is_finite() {
                return fault(format!("setpoint {seq}: joint {} is not finite", i + 1));
            }
            if !range.contains(q) {
                return fault(format!(
                    "setpoint {seq}: joint {} = {q} rad is outside its limits [{lo}, {hi}]",
                    i + 1
                ));
            }
            if let Some(prev) = previous {
                let step = (q - prev[i]).abs();
                if step > allowance[i] {
                    return fault(format!(
                        "setpoint {seq}: joint {} moves {step} rad in one step; the velocity limit allows {} rad",
                        i + 1,
                        allowance[i]
                    ));
                }
            }
        }
        Ok(())
    }
}

/// Produces the setpoints of one stream in order, each one checked.
#[derive(Debug, Clone)]
pub struct Cursor {
    grid: Grid,
    guard: Guard,
    next: u64,
    previous: Option<(Location, Vec<f64>)>,
}

impl Cursor {
    /// A cursor at the first setpoint after `after` (all of them when `None`).
    pub fn new(grid: Grid, guard: Guard, after: Option<u64>) -> Self {
        Self {
            grid,
            guard,
            next: after.map_or(0, |a| a + 1),
            previous: None,
        }
    }

    /// The grid.
    pub fn grid(&self) -> &Grid {
        &self.grid
    }

    /// Sequence number of the next setpoint.
    pub fn next_seq(&self) -> u64 {
        self.next
    }

    /// Whether every setpoint has been produced.
    pub fn is_done(&self) -> bool {
        self.next >= self.grid.len()
    }

    /// Whether `samples` hold what setpoint `seq` needs.
    pub fn is_ready(&self, seq: u64, samples: &impl Samples) -> bool {
        samples.available() >= self.grid.samples_needed(seq)
    }

    /// The next setpoint, checked. Call only when [`Cursor::is_ready`] for it and not
    /// [`Cursor::is_done`]. A fault leaves the cursor where it was: the stream must end.
    pub fn advance(&mut self, samples: &impl Samples) -> Result<Setpoint, Fault> {
        let seq = self.next;
        let dof = self.guard.limits.len();
        if self.previous.is_none() && seq > 0 {
            // Resuming: the setpoint before was sent by an earlier connection.
            let prev_seq = seq - 1;
            let at = self.at(prev_seq);
            self.previous = Some((at, position(samples, at)));
        }
        let rest = seq == self.grid.last_seq();
        let at = self.at(seq);
        let joints = match (&self.previous, rest) {
            (Some((_, prev)), true) => prev.clone(),
            _ => position(samples, at),
        };
        let (allowance, velocities) = match &self.previous {
            Some((from, prev)) if !rest => {
                let dt = self.grid.time(seq) - self.grid.time(seq - 1);
                let allowance = allowance(samples, self.grid.sample_interval, *from, at, dof);
                let v = joints.iter().zip(prev).map(|(q, p)| (q - p) / dt).collect();
                (allowance, v)
            }
            _ => (vec![0.0; dof], vec![0.0; dof]),
        };
        let previous = self.previous.as_ref().map(|(_, p)| p.as_slice());
        self.guard.check(seq, &joints, previous, &allowance)?;
        if velocities.iter().any(|v: &f64| !v.is_finite()) {
            return Err(Fault {
                seq,
                detail: format!("setpoint {seq}: a velocity is not finite"),
            });
        }
        self.previous = Some((at, joints.clone()));
        self.next += 1;
        Ok(Setpoint {
            seq,
            t: self.grid.time(seq),
            joints,
            velocities,
        })
    }

    fn at(&self, seq: u64) -> Location {
        if seq >= self.grid.last_seq() {
            self.grid.locate(self.grid.end())
        } else {
            self.grid.locate(self.grid.time(seq))
        }
    }
}

/// Joints at a location: on the line between two samples, kept between them exactly.
fn position(samples: &impl Samples, at: Location) -> Vec<f64> {
    let a = samples.joints(at.k);
    if at.frac == 0.0 {
        return a.to_vec();
    }
    let b = samples.joints(at.k + 1);
    a.iter()
        .zip(b)
        .map(|(&p, &q)| (p + at.frac * (q - p)).clamp(p.min(q), p.max(q)))
        .collect()
}

/// The integral of the velocity limit in force from `from` to `to`, per joint (rad).
fn allowance(
    samples: &impl Samples,
    ts: f64,
    from: Location,
    to: Location,
    dof: usize,
) -> Vec<f64> {
    let mut out = vec![0.0; dof];
    let mut add = |step_into: usize, fraction: f64| {
        if fraction > 0.0 {
            for (o, l) in out.iter_mut().zip(samples.velocity_limit(step_into)) {
                *o += fraction * ts * l;
            }
        }
    };
    if from.k == to.k {
        add(from.k + 1, to.frac - from.frac);
    } else {
        add(from.k + 1, 1.0 - from.frac);
        for k in from.k + 1..to.k {
            add(k + 1, 1.0);
        }
        add(to.k + 1, to.frac);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two joints, Ts = 0.1 s, moving at exactly their limit (1 rad/s), then a sample
    /// `fault` corrupts.
    fn samples(n: usize, fault: Option<(usize, f64)>) -> GrowingSamples {
        let mut s = GrowingSamples::new(0.1, 2);
        for k in 0..n {
            let mut q = [0.1 * k as f64 * (1.0 - 4e-9), -0.05 * k as f64];
            if let Some((at, v)) = fault
                && at == k
            {
                q[0] = v;
            }
            s.push(&q, &[1.0, 1.0]);
        }
        s
    }

    fn guard() -> Guard {
        let range = JointRange {
            min: -10.0,
            max: 10.0,
        };
        Guard::new(vec![range, range])
    }

    fn all(s: &GrowingSamples, interval: f64) -> Result<Vec<Setpoint>, Fault> {
        let mut c = Cursor::new(Grid::new(0.1, s.available(), interval), guard(), None);
        let mut out = Vec::new();
        while !c.is_done() {
            out.push(c.advance(s)?);
        }
        Ok(out)
    }

    #[test]
    fn grid_on_and_off_the_samples() {
        let g = Grid::new(0.1, 11, 0.1);
        assert_eq!(g.len(), 12);
        assert!((g.time(10) - 1.0).abs() < 1e-12);
        assert!((g.time(11) - 1.1).abs() < 1e-12);
        let g = Grid::new(0.1, 11, 0.3);
        // 0, 0.3, 0.6, 0.9, then the end at 1.0, then rest at 1.3.
        assert_eq!(g.len(), 6);
        assert!((g.time(4) - 1.0).abs() < 1e-12);
        assert!((g.time(5) - 1.3).abs() < 1e-12);
        assert_eq!(Grid::new(0.2, 151, 0.004).len(), 7502);
    }

    #[test]
    fn default_interval_gives_the_samples_exactly() {
        let s = samples(11, None);
        let sp = all(&s, 0.1).expect("no fault");
        for (k, p) in sp.iter().take(11).enumerate() {
            assert_eq!(p.joints, s.joints(k));
        }
        let rest = sp.last().expect("rest");
        assert_eq!(rest.joints, s.joints(10));
        assert_eq!(rest.velocities, vec![0.0, 0.0]);
    }

    #[test]
    fn resampled_steps_stay_within_the_limit() {
        let s = samples(21, None);
        for interval in [0.001, 0.004, 0.03, 0.07, 0.25] {
            let sp = all(&s, interval).expect("no fault");
            for w in sp.windows(2) {
                let dt = w[1].t - w[0].t;
                for i in 0..2 {
                    assert!((w[1].joints[i] - w[0].joints[i]).abs() <= dt * 1.0);
                    assert!(w[1].velocities[i].abs() <= 1.0 + 1e-12);
                }
            }
            assert!(
                (sp[sp.len() - 2].t - 2.0).abs() < 1e-9,
                "ends on the plan's end"
            );
        }
    }

    #[test]
    fn resume_continues_with_the_same_values() {
        let s = samples(21, None);
        let full = all(&s, 0.004).expect("no fault");
        for after in [0, 7, 24, 250, 499] {
            let mut c = Cursor::new(Grid::new(0.1, 21, 0.004), guard(), Some(after));
            let mut rest = Vec::new();
            while !c.is_done() {
                rest.push(c.advance(&s).expect("no fault"));
            }
            assert_eq!(rest, full[after as usize + 1..]);
        }
    }

    #[test]
    fn injected_faults_are_never_emitted() {
        for (v, what) in [(f64::NAN, "not finite"), (11.0, "outside"), (0.9, "moves")] {
            let s = samples(21, Some((5, v)));
            let mut c = Cursor::new(Grid::new(0.1, 21, 0.1), guard(), None);
            let mut sent = Vec::new();
            let fault = loop {
                match c.advance(&s) {
                    Ok(p) => sent.push(p),
                    Err(f) => break f,
                }
            };
            assert!(fault.detail.contains(what), "{}", fault.detail);
            // Everything sent before the fault is clean and ends before the bad sample's
            // influence; the failing setpoint is not among them.
            assert!(sent.iter().all(|p| p.seq < fault.seq));
            assert!(
                sent.iter()
                    .all(|p| p.joints[0].is_finite() && p.joints[0] < 0.5)
            );
            assert_eq!(c.next_seq(), fault.seq);
        }
    }

    #[test]
    fn readiness_follows_the_planned_samples() {
        let s = samples(3, None);
        let g = Grid::new(0.1, 21, 0.04);
        let c = Cursor::new(g, guard(), None);
        assert!(c.is_ready(0, &s));
        // t = 0.2 is sample 2: ready; t = 0.24 needs sample 3.
        assert!(c.is_ready(5, &s));
        assert!(!c.is_ready(6, &s));
        assert!(!c.is_ready(g.last_seq(), &s));
    }
}
