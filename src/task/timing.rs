//! The plan's time grid: duration T, sample interval Ts, and the `T/Ts + 1` samples they
//! make, sample 0 being the start configuration itself.

use super::request::{PathRequest, TimingRequest};
use crate::validation::{Documented, Limits, Problems, Range};

/// Longest duration accepted (s): about 11.5 days.
pub(crate) const MAX_DURATION_S: f64 = 1e6;
/// Range of the duration (s).
const DURATION: Range = Range::positive(MAX_DURATION_S);
/// Range of the sample interval (s).
const SAMPLE_INTERVAL: Range = Range::closed(1e-4, MAX_DURATION_S);
/// Range of the start of the steady-state window (s), as documented; validation holds
/// it to `[0, T]`.
const STEADY_STATE_FROM: Range = Range::closed(0.0, f64::INFINITY);

/// A validated time grid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Timing {
    /// T (s).
    pub duration: f64,
    /// Ts (s).
    pub sample_interval: f64,
    /// `T/Ts + 1`.
    pub samples: usize,
}

/// Duration, interval and sample count: `T/Ts` must be a whole number and the samples
/// within the server's cap.
pub(crate) fn validate_timing(
    p: &mut Problems,
    t: f64,
    ts: f64,
    limits: &Limits,
) -> Option<Timing> {
    let t = p.within("/duration", t, DURATION);
    let ts = p.within("/sample_interval", ts, SAMPLE_INTERVAL);
    let (t, ts) = (t?, ts?);
    let steps = t / ts;
    let whole = steps.round();
    if (steps - whole).abs() > 1e-9 * whole.max(1.0) || whole < 1.0 {
        p.push(
            "/sample_interval",
            format!("must divide the duration ({t} s) into a whole number of steps (got {steps})"),
        );
        return None;
    }
    let n = whole as usize + 1;
    if n > limits.max_samples {
        p.push(
            "/duration",
            format!(
                "gives {n} samples at this sample_interval; the limit is {} samples",
                limits.max_samples
            ),
        );
        return None;
    }
    Some(Timing {
        duration: t,
        sample_interval: ts,
        samples: n,
    })
}

/// Longest default ramp of a rest-to-rest law (s); shorter plans ramp over T/4.
const DEFAULT_RAMP_S: f64 = 1.0;

/// How the path's progress runs over real time: `τ(t)`, the path time at time `t`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TimeLaw {
    /// `τ = t`: eq. 14 as the paper has it, full speed from t = 0.
    Constant,
    /// `τ` ramps up from rest over `ramp` seconds, runs at constant speed, and ramps down
    /// to rest over the last `ramp` seconds, so that τ(0) = 0, τ(T) = T and the path
    /// speed and acceleration are zero at both ends. Each ramp's speed is a smoothstep
    /// (`3u² − 2u³`), so the path's jerk stays finite.
    RestToRest {
        /// Length of each ramp (s), in (0, T/2].
        ramp: f64,
        /// T (s).
        duration: f64,
    },
}

impl TimeLaw {
    /// The path time at time `t` (clamped into [0, T] for the rest-to-rest law).
    pub fn progress(&self, t: f64) -> f64 {
        match *self {
            TimeLaw::Constant => t,
            TimeLaw::RestToRest { ramp, duration } => {
                // The middle speed that makes the whole law cover exactly [0, T].
                let c = duration / (duration - ramp);
                let rising = |t: f64| {
                    let u = t / ramp;
                    c * ramp * (u * u * u - 0.5 * u * u * u * u)
                };
                let t = t.clamp(0.0, duration);
                if t < ramp {
                    rising(t)
                } else if t > duration - ramp {
                    duration - rising(duration - t)
                } else {
                    c * (0.5 * ramp + (t - ramp))
                }
            }
        }
    }

    /// The path's mean speed from `t0` to `t1` as a share of the law's top speed: 1 under
    /// the constant law, rising from 0 and falling back to 0 over a rest-to-rest law's
    /// ramps. Motion the path does not ask (a redundancy objective's) is scaled by it, so
    /// that it too starts and ends at rest.
    pub fn speed_share(&self, t0: f64, t1: f64) -> f64 {
        match *self {
            TimeLaw::Constant => 1.0,
            TimeLaw::RestToRest { ramp, duration } => {
                let top = duration / (duration - ramp);
                ((self.progress(t1) - self.progress(t0)) / ((t1 - t0) * top)).clamp(0.0, 1.0)
            }
        }
    }

    /// Whether the target starts and ends at rest.
    pub fn is_rest_to_rest(&self) -> bool {
        matches!(self, TimeLaw::RestToRest { .. })
    }

    /// Whether each step's search box also holds its velocity change to the acceleration
    /// limit. Not under the constant law: that is the paper's experiment, searched in
    /// the paper's box R(·) alone so that its results (Tables 1–2) stay the paper's. Its
    /// executable motion keeps every limit all the same, by lagging the first samples
    /// (the path starts at full speed) and overshooting the end.
    pub fn bounds_sample_acceleration(&self) -> bool {
        self.is_rest_to_rest()
    }
}

/// The request's time law over `timing`; the default is rest to rest, except for a
/// `samples` path, whose per-sample targets already carry their own timing. Without a
/// valid grid (its problems recorded) a ramp is checked against the longest duration's
/// half, and the result is `None`.
pub(crate) fn validate_law(
    p: &mut Problems,
    req: Option<&TimingRequest>,
    path: &PathRequest,
    timing: Option<Timing>,
) -> Option<TimeLaw> {
    let duration = timing.map(|t| t.duration);
    let ramp = match req {
        Some(TimingRequest::Constant) => return timing.and(Some(TimeLaw::Constant)),
        None if matches!(path, PathRequest::Samples(_)) => {
            return timing.and(Some(TimeLaw::Constant));
        }
        None | Some(TimingRequest::RestToRest { ramp: None }) => {
            DEFAULT_RAMP_S.min(duration? / 4.0)
        }
        Some(TimingRequest::RestToRest { ramp: Some(r) }) => {
            let half = duration.unwrap_or(MAX_DURATION_S) / 2.0;
            p.within("/timing/ramp", *r, Range::positive(half))?
        }
    };
    let (duration, ts) = timing.map(|t| (t.duration, t.sample_interval))?;
    if ts < MIN_REST_TO_REST_TS {
        p.push(
            "/sample_interval",
            format!(
                "must be at least {MIN_REST_TO_REST_TS} s for a rest-to-rest plan, got {ts}: below it the samples' \
                 jerk bound leaves each step too little room to follow the path. Plan at 0.004 s or more \
                 (streams and /joint_trajectory sample the executable motion at down to 0.001 s), or ask \
                 timing.law constant (the paper's box, without acceleration and jerk bounds on the samples)"
            ),
        );
        return None;
    }
    Some(TimeLaw::RestToRest { ramp, duration })
}

/// The shortest sample interval of a rest-to-rest plan (s). The samples' jerk bound per
/// step, `JERK_SHARE·j·Ts³`, shrinks with the cube of Ts while what a step must correct
/// shrinks with its square; at 2 ms a UR5e circle already loses the path (measured: 693
/// of 1501 samples outside the band), at 4 ms every built-in robot keeps it.
pub(crate) const MIN_REST_TO_REST_TS: f64 = 0.004;

/// The start of the summary's steady-state window: as given (at most T), or T/5.
pub(crate) fn validate_steady_state_from(
    p: &mut Problems,
    from: Option<f64>,
    timing: Option<Timing>,
) -> Option<f64> {
    let t = timing.map(|t| t.duration);
    match from {
        // Without a valid duration, against the documented range, so that a bad start is
        // named beside a bad grid.
        Some(s) => {
            let range = t.map_or(STEADY_STATE_FROM, |t| Range::closed(0.0, t));
            p.within("/steady_state_from", s, range)
                .filter(|_| t.is_some())
        }
        None => t.map(|t| t / 5.0),
    }
}

/// The documented bounds of the time grid.
pub(crate) fn documented() -> [Documented; 3] {
    [
        Documented::number("PlanRequest", "duration", DURATION),
        Documented::number("PlanRequest", "sample_interval", SAMPLE_INTERVAL),
        Documented::number("PlanRequest", "steady_state_from", STEADY_STATE_FROM),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rest_to_rest_covers_the_path_and_starts_and_ends_at_rest() {
        let law = TimeLaw::RestToRest {
            ramp: 1.0,
            duration: 10.0,
        };
        assert_eq!(law.progress(0.0), 0.0);
        assert!((law.progress(10.0) - 10.0).abs() < 1e-12);
        let h = 1e-4;
        let speed = |t: f64| (law.progress(t + h) - law.progress(t - h)) / (2.0 * h);
        // At rest at both ends, continuous at the ramps' ends, constant in between.
        assert!(speed(h).abs() < 1e-6 && speed(10.0 - h).abs() < 1e-6);
        let middle = 10.0 / 9.0;
        for t in [1.0, 3.0, 5.0, 9.0] {
            assert!((speed(t) - middle).abs() < 1e-6, "t = {t}: {}", speed(t));
        }
        // The speed rises monotonically over the first ramp.
        let mut last = 0.0;
        for i in 1..100 {
            let v = speed(i as f64 / 100.0);
            assert!(v >= last, "{i}");
            last = v;
        }
        assert_eq!(TimeLaw::Constant.progress(3.5), 3.5);
    }
}
