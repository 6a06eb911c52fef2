//! Setpoint streams: a stored plan over SSE, NDJSON or WebSocket, and plan-as-you-stream.
//! Each handler validates, takes a stream slot, and hands a [`Stream`] to the one driver.

use crate::http::AppState;
use crate::http::connections::Connection;
use crate::http::extract::Body;
use crate::http::extract::query;
use crate::http::negotiate::{best, not_acceptable};
use crate::http::openapi::{CreateStreamErrors, StreamErrors, WebSocketErrors};
use crate::http::pool::SolveError;
use crate::http::problem::{Problem, ProblemType};
use crate::http::store::new_id;
use crate::http::stream::driver::{Control, Io, Open, Source, Stream};
use crate::http::stream::event::{Encoding, Event, StreamHeader, Units};
use crate::http::stream::sink::Sink;
use crate::http::stream::{StreamOptions, StreamQuery, live};
use crate::motion::MotionSpec;
use crate::robot::Unit;
use crate::setpoints::{Cursor, Grid, Guard};
use crate::task::PlanRequest;
use crate::{Trajectory, ValidationError};
use axum::extract::ws::{Message, WebSocketUpgrade, rejection::WebSocketUpgradeRejection};
use axum::extract::{Extension, Path, RawQuery, State};
use axum::http::{HeaderMap, HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use futures_util::StreamExt as _;
use serde::Deserialize;
use std::sync::Arc;
use tokio::sync::mpsc;
use tokio_stream::wrappers::ReceiverStream;
use tokio_util::task::AbortOnDropHandle;

/// Stream a stored plan (SSE or NDJSON).
///
/// Events: `header`, then `setpoints` batches, then `end` (the last position at rest),
/// or `abort` with a reason at any point. Over SSE every setpoint event has `id:` = its
/// last sequence number; reconnecting with `Last-Event-ID: N` continues after N with no
/// gap and no duplicate, and `Last-Event-ID` of the final setpoint answers 204.
#[utoipa::path(
    get,
    path = "/plans/{id}/stream",
    tag = "streams",
    params(
        ("id" = String, Path, description = "Plan id"),
        ("Last-Event-ID" = Option<u64>, Header, description = "Resume after this setpoint"),
        crate::http::stream::StreamQuery
    ),
    responses(
        (status = 200, description = "The stream: SSE by default, NDJSON for Accept: application/x-ndjson. \
            Each SSE `data:` and each NDJSON line is one `Event` (components/schemas/Event); the body \
            is a sequence of them, so it is documented as text",
            content((String = "text/event-stream"), (String = "application/x-ndjson"))),
        (status = 204, description = "Last-Event-ID is the final setpoint: nothing is left to send"),
        StreamErrors
    ),
    security((), ("bearer" = []))
)]
pub async fn stream_plan(
    State(st): State<AppState>,
    conn: Option<Extension<Connection>>,
    Path(id): Path<String>,
    RawQuery(raw): RawQuery,
    headers: HeaderMap,
) -> Result<Response, Problem> {
    let encoding = body_encoding(&headers)?;
    let last_event_id = headers.get("last-event-id").and_then(|v| v.to_str().ok());
    let options =
        query::<StreamQuery>(raw.as_deref())?.validate(&st.config.streams, last_event_id)?;
    let traj = st.stored_plan(&id).await?;
    let grid = options.grid(traj.motion(), &st.config.streams)?;
    if options.after == Some(grid.last_seq()) {
        return Ok(StatusCode::NO_CONTENT.into_response());
    }
    let stream = stored_stream(&st, id, traj, grid, options, None)?;
    bound_send_buffer(&st, conn, &stream);
    Ok(body_response(&st, stream, encoding, StatusCode::OK))
}

/// Plan and stream at once.
///
/// Validates the plan request, then streams each setpoint as soon as it is planned and
/// due, paced in real time from the first one (the same events and query parameters as
/// a stored plan's stream). The finished plan is stored under the header's `plan_id`
/// once the stream ends with `end`, and can be replayed from there; a stream that ends
/// with `abort` stores nothing. The answer has no `Location`, since the plan does not
/// exist yet when it starts. A setpoint the planner cannot produce by its due time ends
/// the stream with `abort` (reason `late`).
#[utoipa::path(
    post,
    path = "/streams",
    tag = "streams",
    params(crate::http::stream::StreamQuery),
    request_body(content = PlanRequest, content_type = "application/json"),
    responses(
        (status = 201, description = "The stream of the plan being solved, as for a stored plan's \
            stream (a sequence of `Event`s, SSE or NDJSON); the header's `plan_id` names the plan \
            stored once the stream ends with `end`",
            content((String = "text/event-stream"), (String = "application/x-ndjson"))),
        CreateStreamErrors
    ),
    security((), ("bearer" = []))
)]
pub async fn create_stream(
    State(st): State<AppState>,
    conn: Option<Extension<Connection>>,
    RawQuery(raw): RawQuery,
    headers: HeaderMap,
    Body(request): Body<PlanRequest>,
) -> Result<Response, Problem> {
    let encoding = body_encoding(&headers)?;
    let config = &st.config.streams;
    let options = query::<StreamQuery>(raw.as_deref())?.validate(config, None)?;
    if options.after.is_some() {
        return Err(ValidationError::one(
            "/query/last_event_id",
            "a new plan has nothing to resume; resume its stored plan with GET /v1/plans/{id}/stream",
        )
        .into());
    }
    let task = st.task(request).await??;
    let spec = task.motion_spec();
    let grid = options.grid(&spec, config)?;
    let open = take_slot(&st)?;
    let worker = st.pool.reserve()?;
    let id = new_id();
    let robot = task.robot().clone();
    let header = header(
        &id,
        robot.id(),
        robot.joint_names(),
        &robot.joint_units(),
        (&grid, &spec),
        &options,
        None,
    );
    let stream = Stream {
        cursor: Cursor::new(grid, Guard::new(spec.clone(), &robot.joint_names()), None),
        source: live::source(task, spec, worker, st.store.clone(), id.clone()),
        header,
        options,
        config: config.clone(),
        metrics: st.metrics.clone(),
        open,
        pacer: st.pacer.clone(),
    };
    bound_send_buffer(&st, conn, &stream);
    Ok(body_response(&st, stream, encoding, StatusCode::CREATED))
}

/// Stream a stored plan over a WebSocket, with flow control.
///
/// The server sends the same events as JSON text messages. The gateway may send
/// `{"type":"ack","seq":N}` (at most `window` setpoints are in flight unacknowledged),
/// `{"type":"hold"}` (the server stops advancing and answers `held`),
/// `{"type":"resume"}` (answers `resumed`, paced from now) and `{"type":"stop"}` (the
/// server sends `abort` with reason `stopped` and closes). Resume a broken connection
/// with the `last_event_id` query parameter.
#[utoipa::path(
    get,
    path = "/plans/{id}/ws",
    tag = "streams",
    params(("id" = String, Path, description = "Plan id"), crate::http::stream::StreamQuery),
    responses(
        (status = 101, description = "Switching to the WebSocket protocol; events follow as JSON text messages",
            body = Event),
        WebSocketErrors
    ),
    security((), ("bearer" = []))
)]
pub async fn stream_plan_ws(
    State(st): State<AppState>,
    conn: Option<Extension<Connection>>,
    Path(id): Path<String>,
    RawQuery(raw): RawQuery,
    upgrade: Result<WebSocketUpgrade, WebSocketUpgradeRejection>,
) -> Result<Response, Problem> {
    let options = query::<StreamQuery>(raw.as_deref())?.validate(&st.config.streams, None)?;
    let traj = st.stored_plan(&id).await?;
    let grid = options.grid(traj.motion(), &st.config.streams)?;
    let upgrade =
        upgrade.map_err(|r| Problem::new(ProblemType::WebsocketRequired, r.body_text()))?;
    let window = Some(options.window);
    let stream = stored_stream(&st, id, traj, grid, options, window)?;
    let shutdown = st.shutdown.subscribe();
    bound_send_buffer(&st, conn, &stream);
    Ok(upgrade.on_upgrade(move |socket| async move {
        let (sink, mut incoming) = socket.split();
        let (controls_tx, controls) = mpsc::channel(64);
        // Reads the gateway's messages until it closes; once the stream has ended, what
        // it still sends (acks in flight) is read and dropped, so that it sees our close
        // frame answered rather than a reset.
        let reader = AbortOnDropHandle::new(tokio::spawn(async move {
            while let Some(Ok(message)) = incoming.next().await {
                let control = match message {
                    Message::Text(text) => parse_control(&text),
                    Message::Close(_) => break,
                    _ => continue,
                };
                let _ = controls_tx.send(control).await;
            }
        }));
        let io = Io {
            sink: Sink::Socket(sink),
            controls: Some(controls),
            shutdown,
        };
        stream.run(io).await;
        let _ = tokio::time::timeout(WS_CLOSE_GRACE, reader).await;
    }))
}

/// How long a WebSocket stays open after its last event for the gateway's close reply.
const WS_CLOSE_GRACE: std::time::Duration = std::time::Duration::from_secs(2);

/// A gateway's message, as documented on the WebSocket route.
#[derive(Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
enum ClientMessage {
    Ack { seq: u64 },
    Hold,
    Resume,
    Stop,
}

fn parse_control(text: &str) -> Control {
    match serde_json::from_str::<ClientMessage>(text) {
        Ok(ClientMessage::Ack { seq }) => Control::Ack(seq),
        Ok(ClientMessage::Hold) => Control::Hold,
        Ok(ClientMessage::Resume) => Control::Resume,
        Ok(ClientMessage::Stop) => Control::Stop,
        Err(e) => Control::Invalid(format!(
            "not understood ({e}); send {{\"type\":\"ack\",\"seq\":N}}, hold, resume or stop"
        )),
    }
}

/// SSE unless `Accept` prefers NDJSON; 406 when it allows neither.
fn body_encoding(headers: &HeaderMap) -> Result<Encoding, Problem> {
    let accept = headers.get(header::ACCEPT).and_then(|v| v.to_str().ok());
    best(
        accept,
        &[
            ("text/event-stream", Encoding::Sse),
            ("application/x-ndjson", Encoding::Ndjson),
        ],
    )
    .ok_or_else(|| {
        not_acceptable(
            accept,
            "streams are served as text/event-stream or application/x-ndjson",
        )
    })
}

/// A place among the open streams, or 503 when all are taken.
fn take_slot(st: &AppState) -> Result<Open, Problem> {
    if st.is_shutting_down() {
        return Err(SolveError::Cancelled.into());
    }
    let slot = st.streams.clone().try_acquire_owned().map_err(|_| {
        Problem::new(
            ProblemType::TooManyStreams,
            format!(
                "all {} stream slots are in use (--max-streams); retry shortly",
                st.config.streams.max_streams
            ),
        )
        .retry_after(1)
    })?;
    Ok(Open {
        _slot: slot,
        _gauge: st.metrics.stream_open(),
    })
}

fn header(
    plan_id: &str,
    robot: &str,
    joint_names: Vec<String>,
    joint_units: &[Unit],
    (grid, spec): (&Grid, &MotionSpec),
    options: &StreamOptions,
    window: Option<u64>,
) -> StreamHeader {
    StreamHeader {
        plan_id: plan_id.to_owned(),
        robot: robot.to_owned(),
        joint_names,
        units: Units::of_joints(joint_units),
        interval: grid.interval(),
        sample_interval: grid.sample_interval(),
        setpoints: grid.len(),
        rest_from: grid.rest_from(),
        max_accelerations: spec.acceleration.clone(),
        max_jerks: spec.jerk.clone(),
        first_seq: options.after.map_or(0, |a| a + 1),
        batch: options.batch,
        pace: options.pace,
        lead: options.lead.as_secs_f64(),
        window,
        warnings: grid.warnings(),
    }
}

fn stored_stream(
    st: &AppState,
    id: String,
    traj: Arc<Trajectory>,
    grid: Grid,
    options: StreamOptions,
    window: Option<u64>,
) -> Result<Stream, Problem> {
    if let Some(why) = &traj.execution().not_executable {
        return Err(Problem::new(
            ProblemType::NotExecutable,
            format!("the plan is not executable: {}", why.reason),
        ));
    }
    let open = take_slot(st)?;
    let header = header(
        &id,
        traj.robot(),
        traj.joint_names().to_vec(),
        traj.joint_units(),
        (&grid, traj.motion()),
        &options,
        window,
    );
    Ok(Stream {
        cursor: Cursor::new(
            grid,
            Guard::new(traj.motion().clone(), traj.joint_names()),
            options.after,
        ),
        source: Source::Stored(traj),
        header,
        options,
        config: st.config.streams.clone(),
        metrics: st.metrics.clone(),
        open,
        pacer: st.pacer.clone(),
    })
}

/// Runs `stream` into a response body in `encoding`.
/// Bounds the socket send buffer of a stream's connection (`--stream-send-buffer-bytes`),
/// so that a gateway that stops reading fills it in a fraction of a second and the
/// driver's lag check (`--stream-max-lag-s`) sees the stall where it happens.
/// Bounds the stream's socket send buffer to the server's setting, or to what
/// [`EVENTS_IN_FLIGHT`] events of the stream's batch of setpoints take when that is
/// more. A buffer smaller than one event stalls every write on the consumer's delayed
/// acknowledgements (16 KiB held batches of 1,000 setpoints to some 4,000 setpoints a
/// second on loopback); a few events' worth still faults a consumer that stops taking
/// them within a few events.
fn bound_send_buffer(st: &AppState, conn: Option<Extension<Connection>>, stream: &Stream) {
    let (batch, dof) = (stream.options.batch, stream.header.joint_names.len());
    let configured = st.config.connections.stream_send_buffer;
    let events = EVENTS_IN_FLIGHT * batch as usize * setpoint_bytes(dof);
    if let Some(Extension(conn)) = conn
        && configured > 0
    {
        conn.bound_send_buffer(configured.max(events));
    }
}

/// Events a stream's send buffer holds at least.
const EVENTS_IN_FLIGHT: usize = 4;

/// About how many bytes one setpoint of `dof` joints takes in an event: three numbers a
/// joint of up to 24 characters each, and its sequence number and time.
fn setpoint_bytes(dof: usize) -> usize {
    3 * 24 * dof + 64
}

fn body_response(
    st: &AppState,
    stream: Stream,
    encoding: Encoding,
    status: StatusCode,
) -> Response {
    let (tx, rx) = mpsc::channel(st.config.streams.buffer_events + 1);
    let io = Io {
        sink: Sink::Body { tx, encoding },
        controls: None,
        shutdown: st.shutdown.subscribe(),
    };
    tokio::spawn(stream.run(io));
    let body = axum::body::Body::from_stream(
        ReceiverStream::new(rx).map(Ok::<_, std::convert::Infallible>),
    );
    let mut resp = (status, body).into_response();
    let h = resp.headers_mut();
    h.insert(
        header::CONTENT_TYPE,
        HeaderValue::from_static(encoding.content_type()),
    );
    h.insert(header::CACHE_CONTROL, HeaderValue::from_static("no-cache"));
    h.insert("x-accel-buffering", HeaderValue::from_static("no"));
    resp
}
