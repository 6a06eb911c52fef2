//! The events of a stream, one JSON object each, and their encodings: an SSE event
//! (`event:` = the type, `id:` = the last sequence number it holds, `data:` = the
//! object), an NDJSON line (the object), or a WebSocket text message (the object).

use super::Pace;
use crate::names::variant_name;
use crate::robot::Unit;
use crate::setpoints::Setpoint;
use axum::body::Bytes;
use serde::Serialize;
use utoipa::ToSchema;

/// Why a stream ended before its `end` event.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum AbortReason {
    /// The server is shutting down.
    Shutdown,
    /// A setpoint failed the last check (limit, step or non-finite); it was not sent.
    Limit,
    /// The consumer did not take events within the lag bound.
    TooSlow,
    /// A setpoint could not be sent before its due time.
    Late,
    /// The client sent `stop`.
    Stopped,
    /// The plan being streamed failed (time limit, internal error).
    PlanFailed,
    /// The gateway held the stream for longer than the server's hold bound.
    HeldTooLong,
}

impl AbortReason {
    /// The reason as in the JSON and the metrics.
    pub fn as_str(self) -> &'static str {
        variant_name(&self)
    }
}

/// Units of the numbers in setpoints.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct Units {
    /// Unit of `t`: `s`.
    pub t: &'static str,
    /// Unit of `joints`: `rad`, `m` (every joint prismatic), or `per_joint` when a robot
    /// mixes revolute and prismatic joints.
    pub joints: String,
    /// Unit of `velocities`: `rad/s`, `m/s` or `per_joint`.
    pub velocities: String,
    /// Unit of `accelerations`: `rad/s²`, `m/s²` or `per_joint`.
    pub accelerations: String,
    /// Unit of each joint's position, base first (velocities are per second,
    /// accelerations per second squared).
    pub per_joint: Vec<Unit>,
}

/// What `joints` says of a robot that mixes units.
const PER_JOINT: &str = "per_joint";

impl Units {
    /// The units of a robot whose joints' positions are in `per_joint`.
    pub fn of_joints(per_joint: &[Unit]) -> Self {
        let (joints, velocities, accelerations) = match per_joint.first() {
            Some(&u) if per_joint.iter().all(|&p| p == u) => {
                (u.symbol().to_owned(), format!("{u}/s"), format!("{u}/s²"))
            }
            _ => (
                PER_JOINT.to_owned(),
                PER_JOINT.to_owned(),
                PER_JOINT.to_owned(),
            ),
        };
        Self {
            t: "s",
            joints,
            velocities,
            accelerations,
            per_joint: per_joint.to_vec(),
        }
    }
}

/// What a stream carries, sent first.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct StreamHeader {
    /// Id of the plan (for a plan-as-you-stream: the id it is stored under when done).
    pub plan_id: String,
    /// Robot id.
    pub robot: String,
    /// Joint names, base first.
    pub joint_names: Vec<String>,
    /// Units.
    pub units: Units,
    /// Output period (s).
    pub interval: f64,
    /// The plan's sample interval (s).
    pub sample_interval: f64,
    /// Setpoints in the whole stream, the final one at rest included.
    pub setpoints: u64,
    /// Time from which the motion is at rest (s): the plan's end plus its stop. A
    /// setpoint lies on it; the final one repeats its state one `interval` later.
    pub rest_from: f64,
    /// Per joint, the acceleration limit the motion keeps (rad/s², m/s²): the robot's,
    /// scaled by the request.
    pub max_accelerations: Vec<f64>,
    /// Per joint, the jerk limit the motion keeps (rad/s³, m/s³).
    pub max_jerks: Vec<f64>,
    /// Sequence number of the first setpoint this connection sends.
    pub first_seq: u64,
    /// Setpoints per `setpoints` event.
    pub batch: u64,
    /// Pacing.
    pub pace: Pace,
    /// Realtime lead (s).
    pub lead: f64,
    /// WebSocket: most setpoints in flight without an `ack`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub window: Option<u64>,
    /// What the gateway should check (an `interval` that looks like a slip of units);
    /// empty when nothing.
    pub warnings: Vec<String>,
}

/// One event of a stream.
#[derive(Debug, Clone, Serialize, ToSchema)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum Event {
    /// What follows; sent first.
    Header(Box<StreamHeader>),
    /// A batch of setpoints in sequence.
    Setpoints {
        /// The last sequence number in the batch.
        seq: u64,
        /// The setpoints.
        setpoints: Vec<Setpoint>,
    },
    /// The final setpoint: the last position, at rest (zero velocity). Nothing follows.
    End {
        /// Its sequence number.
        seq: u64,
        /// The setpoint.
        setpoint: Setpoint,
    },
    /// The stream stops here; hold the robot. Nothing follows.
    Abort {
        /// The last sequence number sent, if any.
        seq: Option<u64>,
        /// Why.
        reason: AbortReason,
        /// Details, in words.
        detail: String,
    },
    /// WebSocket: the server stopped advancing after `hold`.
    Held {
        /// The last sequence number sent, if any.
        seq: Option<u64>,
    },
    /// WebSocket: the server advances again after `resume`, paced from now.
    Resumed {
        /// The last sequence number sent, if any.
        seq: Option<u64>,
    },
    /// Nothing to send for a while; the stream is alive (SSE sends a comment instead).
    Heartbeat,
    /// WebSocket: a client message the server did not understand; nothing changed.
    Error {
        /// What was wrong with it.
        detail: String,
    },
}

/// How events are written on a response body.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Encoding {
    /// `text/event-stream`.
    Sse,
    /// `application/x-ndjson`.
    Ndjson,
}

impl Encoding {
    /// The `Content-Type` of the body.
    pub fn content_type(self) -> &'static str {
        match self {
            Encoding::Sse => "text/event-stream",
            Encoding::Ndjson => "application/x-ndjson",
        }
    }
}

impl Event {
    /// The sequence number that SSE puts in `id:`; `None` for events that hold no
    /// setpoint, so that a reconnecting client's `Last-Event-ID` is always a setpoint.
    fn sse_id(&self) -> Option<u64> {
        match self {
            Event::Setpoints { seq, .. } | Event::End { seq, .. } => Some(*seq),
            _ => None,
        }
    }

    fn name(&self) -> &'static str {
        match self {
            Event::Header(_) => "header",
            Event::Setpoints { .. } => "setpoints",
            Event::End { .. } => "end",
            Event::Abort { .. } => "abort",
            Event::Held { .. } => "held",
            Event::Resumed { .. } => "resumed",
            Event::Heartbeat => "heartbeat",
            Event::Error { .. } => "error",
        }
    }

    /// The event as one JSON object.
    pub fn to_json(&self) -> String {
        // Every number in an event passed the finiteness check; serialising cannot fail.
        serde_json::to_string(self).unwrap_or_else(|_| String::from("{}"))
    }

    /// The event on a body in `encoding`.
    pub fn encode(&self, encoding: Encoding) -> Bytes {
        let json = self.to_json();
        match (encoding, self) {
            (Encoding::Sse, Event::Heartbeat) => Bytes::from_static(b": heartbeat\n\n"),
            (Encoding::Sse, _) => {
                let mut out = String::with_capacity(json.len() + 40);
                out.push_str("event: ");
                out.push_str(self.name());
                out.push('\n');
                if let Some(id) = self.sse_id() {
                    out.push_str(&format!("id: {id}\n"));
                }
                out.push_str("data: ");
                out.push_str(&json);
                out.push_str("\n\n");
                Bytes::from(out)
            }
            (Encoding::Ndjson, _) => {
                let mut out = json;
                out.push('\n');
                Bytes::from(out)
            }
        }
    }
}
