//! Setpoint streams to robot gateways: the options a client may set, the bounds the
//! server keeps, and the wiring of a stream's source to its transport.
//!
//! One driver ([`driver`]) produces every stream's events: it paces them, applies the
//! gateway's flow control, runs the last check on every setpoint through the core's
//! [`crate::setpoints::Cursor`], and ends each stream with an explicit `end` or `abort`.
//! The transports ([`sink`]) only encode: SSE and NDJSON through a bounded channel into
//! the response body, WebSocket messages onto the socket.

pub(crate) mod driver;
pub(crate) mod event;
pub(crate) mod live;
pub(crate) mod pacer;
pub(crate) mod schedule;
pub(crate) mod sink;

use crate::motion::MotionSpec;
use crate::setpoints::Grid;
use crate::validation::{Count, Problems};
use crate::{FieldError, ValidationError};
use serde::{Deserialize, Serialize};
use std::time::Duration;

/// Bounds and defaults of streams, set at start.
#[derive(Debug, Clone)]
pub struct StreamConfig {
    /// Streams open at once; one more is refused with 503.
    pub max_streams: usize,
    /// Most setpoints in one stream (the end setpoint included).
    pub max_setpoints: u64,
    /// A heartbeat goes out after this long without an event.
    pub heartbeat: Duration,
    /// A consumer that has not taken an event this long after it was due to go is too
    /// slow: it gets an `abort` and the stream ends.
    pub max_lag: Duration,
    /// Events buffered per stream between the driver and the connection.
    pub buffer_events: usize,
    /// Lead of realtime pacing when the request names none.
    pub default_lead: Duration,
    /// Largest WebSocket window of unacknowledged setpoints.
    pub max_window: u64,
    /// Most time a WebSocket gateway may hold a stream: then it gets an `abort`
    /// (`held_too_long`) and the stream's slot is freed.
    pub max_hold: Duration,
}

impl Default for StreamConfig {
    fn default() -> Self {
        Self {
            max_streams: 256,
            max_setpoints: 10_000_000,
            heartbeat: Duration::from_secs(5),
            max_lag: Duration::from_secs(2),
            buffer_events: 16,
            // On a busy 2-core host, 4 ms streams were found 149 ms behind and aborted
            // `late` with the earlier 0.1 s; 0.5 s leaves a margin of several such
            // stalls and is a gateway buffer of 500 setpoints at 1 ms.
            default_lead: Duration::from_millis(500),
            max_window: 100_000,
            max_hold: Duration::from_secs(300),
        }
    }
}

/// Setpoints per event.
const BATCH: Count = Count::new(1, 1000);

/// How setpoints are paced.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize, utoipa::ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum Pace {
    /// Each setpoint goes out `lead` ahead of its time, measured from the stream's start.
    Realtime,
    /// As fast as the consumer reads.
    Asap,
}

/// Query parameters of a stream.
#[derive(Debug, Default, Deserialize, utoipa::IntoParams)]
#[serde(deny_unknown_fields)]
#[into_params(parameter_in = Query)]
pub struct StreamQuery {
    /// Output period (s), 0.001 to 10; default the plan's sample interval. The setpoints
    /// sample the executable motion (continuous in position, velocity and acceleration,
    /// within every limit) at this period.
    #[param(minimum = 0.001, maximum = 10.0)]
    interval: Option<f64>,
    /// Setpoints per event, 1 to 1000; default 1.
    #[param(minimum = 1, maximum = 1000)]
    batch: Option<u64>,
    /// `realtime` (default) or `asap`.
    pace: Option<Pace>,
    /// Realtime pacing: how far ahead of its time each setpoint is sent (s), 0.001 to
    /// 60; default the server's `--stream-lead-s` (0.5 unless set).
    #[param(minimum = 0.001, maximum = 60.0)]
    lead: Option<f64>,
    /// WebSocket only: most setpoints sent and not yet acknowledged, at least `batch`;
    /// default and maximum the server's `--stream-max-window` (the documented maximum is
    /// its default).
    #[param(minimum = 1)]
    window: Option<u64>,
    /// Resume after this sequence number (as the `Last-Event-ID` header does). Stored
    /// plans only: `POST /v1/streams` starts a new plan and does not list it.
    last_event_id: Option<u64>,
}

/// Validated stream options.
#[derive(Debug, Clone, Copy)]
pub(crate) struct StreamOptions {
    /// Output period (s); `None` for the plan's sample interval.
    pub interval: Option<f64>,
    pub batch: u64,
    pub pace: Pace,
    pub lead: Duration,
    pub window: u64,
    /// Resume after this sequence number.
    pub after: Option<u64>,
}

impl StreamQuery {
    /// Checks every parameter; `last_event_id` is the `Last-Event-ID` header, which wins
    /// over the query parameter of the same name.
    pub(crate) fn validate(
        &self,
        config: &StreamConfig,
        last_event_id: Option<&str>,
    ) -> Result<StreamOptions, ValidationError> {
        let mut p = Problems::default();
        let interval = self
            .interval
            .and_then(|v| p.number("/query/interval", v, 0.001, 10.0));
        let batch = self
            .batch
            .map_or(Some(1), |b| p.count("/query/batch", b, BATCH));
        let lead = self
            .lead
            .map_or(Some(config.default_lead.as_secs_f64()), |v| {
                p.number("/query/lead", v, 0.001, 60.0)
            });
        let window = self.window.map_or(Some(config.max_window), |w| {
            p.count(
                "/query/window",
                w,
                Count::new(batch.unwrap_or(1), config.max_window),
            )
        });
        let after = match last_event_id {
            Some(h) => match h.trim().parse::<u64>() {
                Ok(n) => Some(n),
                Err(_) => {
                    p.push(
                        "/headers/last-event-id",
                        format!("must be a setpoint sequence number (got '{h}')"),
                    );
                    None
                }
            },
            None => self.last_event_id,
        };
        p.finish()?;
        Ok(StreamOptions {
            interval,
            batch: batch.unwrap_or(1),
            pace: self.pace.unwrap_or(Pace::Realtime),
            lead: Duration::from_secs_f64(lead.unwrap_or(0.1)),
            window: window.unwrap_or(config.max_window),
            after,
        })
    }
}

impl StreamOptions {
    /// The output grid over a plan, checked against the per-stream setpoint bound and
    /// the resume point.
    pub(crate) fn grid(
        &self,
        spec: &MotionSpec,
        config: &StreamConfig,
    ) -> Result<Grid, ValidationError> {
        let interval = self.interval.unwrap_or(spec.sample_interval);
        let grid = Grid::new(spec, interval);
        let mut errors = Vec::new();
        if grid.len() > config.max_setpoints {
            errors.push(FieldError {
                pointer: "/query/interval".into(),
                message: format!(
                    "at an interval of {interval} s the plan has {} setpoints; a stream holds at most {}",
                    grid.len(),
                    config.max_setpoints
                ),
            });
        }
        if let Some(after) = self.after
            && after > grid.last_seq()
        {
            errors.push(FieldError {
                pointer: "/headers/last-event-id".into(),
                message: format!(
                    "must be at most {} (the last setpoint of this stream; got {after})",
                    grid.last_seq()
                ),
            });
        }
        if errors.is_empty() {
            Ok(grid)
        } else {
            Err(ValidationError { errors })
        }
    }
}
