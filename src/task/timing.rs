//! The plan's time grid: duration T, sample interval Ts, and the `T/Ts + 1` samples they
//! make, sample 0 being the start configuration itself.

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

/// The start of the summary's steady-state window: as given (at most T), or T/5.
pub(crate) fn validate_steady_state_from(
    p: &mut Problems,
    from: Option<f64>,
    timing: Option<Timing>,
) -> Option<f64> {
    let t = timing?.duration;
    match from {
        Some(s) => p.within("/steady_state_from", s, Range::closed(0.0, t)),
        None => Some(t / 5.0),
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
