//! The stream's decisions, apart from its I/O: given where the stream stands (flow state,
//! the next batch, the clock), whether to send the next batch now and by when the
//! consumer must take it, to wait (until when), or to abort and why. The driver does the
//! waiting and the sending; this is a plain function, tested step by step below.
//!
//! Realtime pacing: a batch is sent at the stream's start plus its time from the first
//! setpoint, and is due `lead` after that. The consumer must take it within the lag
//! bound and, when paced, before it is due.

use super::event::AbortReason;
use super::{Pace, StreamOptions};
use std::time::Duration;
use tokio::time::Instant;

/// Flow state of one connection.
#[derive(Debug, Clone, Default)]
pub(crate) struct Flow {
    /// Since when the gateway holds the stream (`hold`, not yet `resume`).
    pub held_since: Option<Instant>,
    /// The last setpoint the gateway acknowledged (WebSocket).
    pub acked: Option<u64>,
    /// The last setpoint sent.
    pub sent_last: Option<u64>,
    /// Realtime pacing: (start instant, trajectory time it stands for).
    pub anchor: Option<(Instant, f64)>,
    /// When the next batch could first have gone.
    pub pending_since: Option<Instant>,
}

/// The next batch: its first sequence number, how many setpoints, the time of its first
/// setpoint, and whether the samples it needs exist yet.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Batch {
    pub first: u64,
    pub count: u64,
    pub t_first: f64,
    pub ready: bool,
}

/// What the driver does next.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Step {
    /// Build and send the batch; the consumer must take it by `deadline`.
    Send { deadline: Instant },
    /// Nothing to do until `until` (or until the plan, the gateway or shutdown wakes the
    /// stream, when `None`).
    Wait { until: Option<Instant> },
    /// End the stream with this reason and detail.
    Abort(AbortReason, String),
}

/// The rules a decision follows, fixed for one connection.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Rules {
    /// Pacing, lead and window.
    pub options: StreamOptions,
    /// Most time a consumer may take to take an event.
    pub max_lag: Duration,
    /// Most time a gateway may hold the stream before it ends.
    pub max_hold: Duration,
    /// The first sequence number this connection sends.
    pub first_of_connection: u64,
}

fn secs(s: f64) -> Duration {
    Duration::try_from_secs_f64(s.max(0.0)).unwrap_or(Duration::MAX)
}

/// The next step for `batch` at `now`.
pub(crate) fn decide(flow: &mut Flow, batch: Batch, rules: &Rules, now: Instant) -> Step {
    let options = &rules.options;
    if batch.ready && flow.anchor.is_none() {
        flow.anchor = Some((now, batch.t_first));
    }
    let scheduled = match (options.pace, flow.anchor) {
        (Pace::Realtime, Some((start, t0))) => Some(start + secs(batch.t_first - t0)),
        _ => None,
    };
    let due = scheduled.map(|s| s + options.lead);
    let overdue = |what: &str| {
        let late_ms = due.map_or(0.0, |d| (now - d).as_secs_f64() * 1e3);
        Step::Abort(
            AbortReason::Late,
            format!(
                "setpoint {} is {late_ms:.1} ms past its due time: {what}",
                batch.first
            ),
        )
    };
    if !batch.ready {
        if due.is_some_and(|d| now > d) {
            return overdue("the plan is behind real time");
        }
        return Step::Wait { until: due };
    }
    if let Some(since) = flow.held_since {
        // A bound past what the clock can hold never ends a hold.
        let Some(until) = since.checked_add(rules.max_hold) else {
            return Step::Wait { until: None };
        };
        if now >= until {
            return Step::Abort(
                AbortReason::HeldTooLong,
                format!(
                    "the stream was held for longer than the hold bound of {} s (--stream-max-hold-s)",
                    rules.max_hold.as_secs_f64()
                ),
            );
        }
        return Step::Wait { until: Some(until) };
    }
    let send_at = scheduled.unwrap_or(now);
    if now < send_at {
        return Step::Wait {
            until: Some(send_at),
        };
    }
    let since = *flow.pending_since.get_or_insert(now);
    let deadline = due.map_or(since + rules.max_lag, |d| d.min(since + rules.max_lag));
    let last = batch.first + batch.count - 1;
    let base = flow.acked.map_or(rules.first_of_connection, |a| a + 1);
    if last + 1 - base.min(last + 1) > options.window {
        if now >= deadline {
            return Step::Abort(
                AbortReason::TooSlow,
                format!(
                    "the window of {} setpoints stayed full past setpoint {}'s deadline",
                    options.window, batch.first
                ),
            );
        }
        return Step::Wait {
            until: Some(deadline),
        };
    }
    if due.is_some_and(|d| now > d) {
        return overdue("the server fell behind");
    }
    Step::Send { deadline }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rules(pace: Pace, window: u64) -> Rules {
        Rules {
            options: StreamOptions {
                interval: None,
                batch: 1,
                pace,
                lead: Duration::from_millis(100),
                window,
                after: None,
            },
            max_lag: Duration::from_secs(2),
            max_hold: Duration::from_secs(60),
            first_of_connection: 0,
        }
    }

    fn batch(first: u64, t_first: f64, ready: bool) -> Batch {
        Batch {
            first,
            count: 1,
            t_first,
            ready,
        }
    }

    const MS: Duration = Duration::from_millis(1);

    #[test]
    fn realtime_batches_go_at_their_time_and_are_due_lead_later() {
        let r = rules(Pace::Realtime, u64::MAX);
        let mut flow = Flow::default();
        let t0 = Instant::now();
        // The first ready batch anchors the clock and goes at once.
        assert_eq!(
            decide(&mut flow, batch(0, 0.0, true), &r, t0),
            Step::Send {
                deadline: t0 + 100 * MS
            }
        );
        flow.pending_since = None;
        // A batch 20 ms later in the plan waits until 20 ms after the anchor.
        assert_eq!(
            decide(&mut flow, batch(1, 0.02, true), &r, t0 + 5 * MS),
            Step::Wait {
                until: Some(t0 + 20 * MS)
            }
        );
        // Sent at its time, due 100 ms later.
        assert_eq!(
            decide(&mut flow, batch(1, 0.02, true), &r, t0 + 20 * MS),
            Step::Send {
                deadline: t0 + 120 * MS
            }
        );
    }

    #[test]
    fn a_plan_behind_real_time_waits_until_due_then_aborts_late() {
        let r = rules(Pace::Realtime, u64::MAX);
        let mut flow = Flow::default();
        let t0 = Instant::now();
        flow.anchor = Some((t0, 0.0));
        let b = batch(5, 0.05, false);
        assert_eq!(
            decide(&mut flow, b, &r, t0),
            Step::Wait {
                until: Some(t0 + 150 * MS)
            }
        );
        match decide(&mut flow, b, &r, t0 + 151 * MS) {
            Step::Abort(AbortReason::Late, detail) => {
                assert!(detail.contains("setpoint 5") && detail.contains("behind real time"))
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn a_full_window_waits_for_acks_then_aborts_too_slow_at_the_lag_bound() {
        let r = rules(Pace::Asap, 2);
        let mut flow = Flow {
            sent_last: Some(1),
            ..Flow::default()
        };
        let t0 = Instant::now();
        let b = batch(2, 0.2, true);
        // Setpoints 0 and 1 are in flight: a third does not fit the window of 2.
        assert_eq!(
            decide(&mut flow, b, &r, t0),
            Step::Wait {
                until: Some(t0 + Duration::from_secs(2))
            }
        );
        // An ack of 0 frees one place.
        flow.acked = Some(0);
        assert!(matches!(
            decide(&mut flow, b, &r, t0 + MS),
            Step::Send { .. }
        ));
        flow.acked = None;
        match decide(&mut flow, b, &r, t0 + Duration::from_secs(2)) {
            Step::Abort(AbortReason::TooSlow, _) => {}
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn held_streams_send_nothing_until_the_hold_bound_ends_them() {
        let r = rules(Pace::Asap, u64::MAX);
        let since = Instant::now();
        let mut flow = Flow {
            held_since: Some(since),
            ..Flow::default()
        };
        let until = since + r.max_hold;
        assert_eq!(
            decide(&mut flow, batch(0, 0.0, true), &r, since + MS),
            Step::Wait { until: Some(until) }
        );
        match decide(&mut flow, batch(0, 0.0, true), &r, until) {
            Step::Abort(AbortReason::HeldTooLong, detail) => {
                assert!(detail.contains("--stream-max-hold-s"), "{detail}")
            }
            other => panic!("{other:?}"),
        }
    }
}
