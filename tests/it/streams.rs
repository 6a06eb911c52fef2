//! Setpoint streams over a real socket: resume with Last-Event-ID, pacing, resampling
//! executable at any interval (checked by the motion oracle), NDJSON against SSE, a slow consumer
//! aborted while another stream keeps time, the WebSocket window / hold / resume /
//! stop, plan-as-you-stream, the stream limit, bad parameters, and shutdown.

use crate::support::motion_oracle::assert_motion;
use crate::support::oracle;
use crate::support::server::{Server, config, paper_case2};
use crate::support::stream_client::{StreamResponse, request, store};
use basplan::http::{Config, StreamConfig};
use futures_util::{SinkExt as _, StreamExt as _};
use serde_json::{Value, json};
use std::time::{Duration, Instant};
use tokio_tungstenite::tungstenite::Message;

fn stream_config() -> Config {
    Config {
        streams: StreamConfig {
            heartbeat: Duration::from_millis(300),
            max_lag: Duration::from_millis(500),
            ..StreamConfig::default()
        },
        ..config()
    }
}

/// The paper's KUKA case over `duration` seconds, at its own speed (the circle takes
/// 30 s whatever the duration).
fn kuka(duration: f64) -> Value {
    let mut req = paper_case2();
    req["duration"] = json!(duration);
    req["path"]["period"] = json!(30.0);
    req
}

/// Plans `req` and returns (id, plan JSON).
fn stored_plan(server: &Server, req: &Value) -> (String, Value) {
    let plan = store(server.addr, req);
    (plan["id"].as_str().expect("id").to_owned(), plan)
}

fn open(server: &Server, path: &str, headers: &[(&str, &str)]) -> StreamResponse {
    request(server.addr, "GET", path, headers, None)
}

/// Every event of a stream, in order.
fn events(mut resp: StreamResponse) -> Vec<(Option<u64>, Value, Instant)> {
    let mut out = Vec::new();
    while let Some(e) = resp.event() {
        out.push(e);
    }
    out
}

/// The setpoints of a list of events, in order.
fn setpoints(events: &[(Option<u64>, Value, Instant)]) -> Vec<Value> {
    let mut out = Vec::new();
    for (_, e, _) in events {
        match e["type"].as_str() {
            Some("setpoints") => out.extend(e["setpoints"].as_array().expect("array").clone()),
            Some("end") => out.push(e["setpoint"].clone()),
            _ => {}
        }
    }
    out
}

fn seqs(sp: &[Value]) -> Vec<u64> {
    sp.iter().map(|s| s["seq"].as_u64().expect("seq")).collect()
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .expect("array")
        .iter()
        .map(|x| x.as_f64().expect("number"))
        .collect()
}

#[test]
fn resume_with_last_event_id_has_no_gap_and_no_duplicate() {
    let server = Server::start(stream_config());
    let (id, _) = stored_plan(&server, &kuka(4.0));
    let path = format!("/v1/plans/{id}/stream?pace=asap&interval=0.05&batch=3");
    let full = events(open(&server, &path, &[]));
    assert_eq!(full[0].1["type"], "header");
    let total = full[0].1["setpoints"].as_u64().expect("count");
    let all = setpoints(&full);
    assert_eq!(seqs(&all), (0..total).collect::<Vec<_>>());
    // Each setpoint event's id is the last sequence number it holds.
    for (id, e, _) in &full[1..] {
        assert_eq!(*id, e["seq"].as_u64(), "{e}");
    }
    for after in [0, 1, 7, 40, total - 2] {
        let n = after.to_string();
        let resumed = events(open(&server, &path, &[("Last-Event-ID", &n)]));
        assert_eq!(resumed[0].1["first_seq"], after + 1);
        let rest = setpoints(&resumed);
        assert_eq!(rest, all[after as usize + 1..], "resumed after {after}");
        assert_eq!(resumed.last().expect("last").1["type"], "end");
    }
    // The same through the query parameter (for clients that cannot set headers).
    let q = events(open(&server, &format!("{path}&last_event_id=9"), &[]));
    assert_eq!(setpoints(&q), all[10..]);
    // After the final setpoint nothing is left: 204, which stops EventSource.
    let last = (total - 1).to_string();
    assert_eq!(
        open(&server, &path, &[("Last-Event-ID", &last)]).status,
        204
    );
    let past = total.to_string();
    let bad = open(&server, &path, &[("Last-Event-ID", &past)]);
    assert_eq!(bad.status, 422);
    assert!(bad.text().contains("/headers/last-event-id"));
}

#[test]
fn ndjson_carries_the_same_events_as_sse() {
    let server = Server::start(stream_config());
    let (id, _) = stored_plan(&server, &kuka(3.0));
    let path = format!("/v1/plans/{id}/stream?pace=asap&interval=0.01&batch=7");
    let sse_resp = open(&server, &path, &[]);
    assert_eq!(sse_resp.header("content-type"), Some("text/event-stream"));
    assert_eq!(sse_resp.header("cache-control"), Some("no-cache"));
    assert_eq!(sse_resp.header("x-accel-buffering"), Some("no"));
    assert_eq!(sse_resp.header("content-encoding"), None);
    let sse: Vec<Value> = events(sse_resp).into_iter().map(|e| e.1).collect();
    let nd_resp = open(&server, &path, &[("Accept", "application/x-ndjson")]);
    assert_eq!(nd_resp.header("content-type"), Some("application/x-ndjson"));
    let nd: Vec<Value> = events(nd_resp).into_iter().map(|e| e.1).collect();
    assert_eq!(sse, nd);
    assert!(nd.iter().all(|e| e["type"].is_string()));
    let bad = open(&server, &path, &[("Accept", "application/json")]);
    assert_eq!(bad.status, 406);
}

/// The paper's KUKA case over `duration` seconds, rest to rest (the default law).
fn kuka_rest_to_rest(duration: f64) -> Value {
    let mut req = kuka(duration);
    req.as_object_mut().expect("object").remove("timing");
    req
}

#[test]
fn resampled_output_is_executable_at_any_interval() {
    let server = Server::start(stream_config());
    let arm = oracle::built_in("kuka-iiwa7-r800");
    for req in [kuka(6.0), kuka_rest_to_rest(6.0)] {
        let (id, plan) = stored_plan(&server, &req);
        // 1 ms and 4 ms divide the 0.2 s sample interval; 3 ms does not, so its steps
        // straddle samples.
        for interval in [0.001, 0.004, 0.003] {
            let path = format!("/v1/plans/{id}/stream?pace=asap&interval={interval}&batch=100");
            let evs = events(open(&server, &path, &[]));
            let sp = setpoints(&evs);
            assert_eq!(
                sp.len() as u64,
                evs[0].1["setpoints"].as_u64().expect("count")
            );
            assert!(sp.len() as f64 >= 6.0 / interval);
            assert_motion(&req, &arm, &sp);
        }
        // At the plan's own interval the setpoints fall on the samples and carry the
        // executable motion's state there, as the plan reports it.
        let sp = setpoints(&events(open(
            &server,
            &format!("/v1/plans/{id}/stream?pace=asap&batch=1000"),
            &[],
        )));
        let samples = plan["samples"].as_array().expect("samples");
        for (k, s) in samples.iter().enumerate().skip(1) {
            assert_eq!(sp[k]["t"], s["t"]);
            assert_eq!(sp[k]["velocities"], s["velocities"], "sample {k}");
            assert_eq!(sp[k]["accelerations"], s["accelerations"], "sample {k}");
        }
        // Rest to rest, the motion goes through every sample.
        if req.get("timing").is_none() {
            for (k, s) in samples.iter().enumerate() {
                let (a, b) = (floats(&sp[k]["joints"]), floats(&s["joints"]));
                let gap = a
                    .iter()
                    .zip(&b)
                    .map(|(x, y)| (x - y).abs())
                    .fold(0.0, f64::max);
                assert!(gap <= 1e-9, "sample {k}: the motion passes {gap} rad away");
            }
        }
    }
}

/// Reads a realtime stream and checks that every setpoint arrived before its due time,
/// and that the stream was paced rather than sent at once. Times are taken from the
/// header's arrival, which is later than the server's own start of the schedule: a
/// setpoint on time by the server's schedule is on time by this measure too, so the
/// lateness bound cannot fail spuriously on a loaded machine. Pacing is checked once, on
/// the last setpoint, with a slack far below the stream's length.
fn assert_paced(resp: StreamResponse, lead: f64) -> (u64, u64) {
    let evs = events(resp);
    let announced = evs[0].1["setpoints"].as_u64().expect("count");
    let start = evs[0].2;
    let mut n = 0u64;
    let mut last = (0.0, 0.0);
    for (_, e, at) in &evs[1..] {
        let batch = match e["type"].as_str() {
            Some("setpoints") => e["setpoints"].as_array().expect("array").clone(),
            Some("end") => vec![e["setpoint"].clone()],
            other => panic!("unexpected event {other:?}: {e}"),
        };
        for sp in batch {
            let t = sp["t"].as_f64().expect("t");
            let arrived = at.duration_since(start).as_secs_f64();
            assert!(
                arrived <= t + lead,
                "setpoint at t={t} arrived at {arrived}: after its due time"
            );
            last = (t, arrived);
            n += 1;
        }
    }
    let (t, arrived) = last;
    assert!(
        arrived >= t - lead - 0.2,
        "the last setpoint (t = {t} s) arrived {arrived} s after the header: not paced"
    );
    (n, announced)
}

#[test]
fn realtime_pacing_sends_each_setpoint_lead_ahead_of_its_time() {
    let server = Server::start(stream_config());
    let (id, _) = stored_plan(&server, &kuka(1.6));
    let resp = open(
        &server,
        &format!("/v1/plans/{id}/stream?interval=0.02&lead=0.5"),
        &[],
    );
    let (sent, announced) = assert_paced(resp, 0.5);
    // Every 20 ms over the plan's 1.6 s and its stop, and the final setpoint.
    assert_eq!(sent, announced);
    assert!(sent > 81, "{sent}");
}

#[test]
fn a_slow_consumer_is_aborted_while_another_stream_keeps_time() {
    let server = Server::start(stream_config());
    let (big, _) = stored_plan(&server, &kuka(60.0));
    let (small, _) = stored_plan(&server, &kuka(2.0));
    // 60,000 setpoints as fast as possible into a client that does not read.
    let mut slow = open(
        &server,
        &format!("/v1/plans/{big}/stream?pace=asap&interval=0.001"),
        &[],
    );
    let addr = server.addr;
    let timely = std::thread::spawn(move || {
        let resp = request(
            addr,
            "GET",
            &format!("/v1/plans/{small}/stream?interval=0.02&lead=0.5"),
            &[],
            None,
        );
        assert_paced(resp, 0.5)
    });
    server.wait_until("the slow stream is aborted", |s| {
        s.metric_with("basplan_streams_ended_total", "how=\"too_slow\"") >= 1.0
    });
    let (sent, announced) = timely.join().expect("timely stream");
    assert_eq!(sent, announced);
    assert!(sent > 101, "{sent}");
    // What the slow client does read is gap-free and ends with the abort.
    let mut next = 0;
    let mut last = None;
    while let Some((_, e, _)) = slow.event() {
        if e["type"] == "setpoints" {
            for sp in e["setpoints"].as_array().expect("array") {
                assert_eq!(sp["seq"], next);
                next += 1;
            }
        }
        last = Some(e);
    }
    let last = last.expect("events");
    assert_eq!(last["type"], "abort", "{last}");
    assert_eq!(last["reason"], "too_slow");
    assert_eq!(last["seq"], next - 1);
    assert!(next < 60_000);
}

#[test]
fn plan_as_you_stream_then_replay_the_stored_plan() {
    let server = Server::start(stream_config());
    let body = kuka(3.0).to_string();
    let mut resp = request(
        server.addr,
        "POST",
        "/v1/streams?interval=0.01&lead=0.2",
        &[("Accept", "application/x-ndjson")],
        Some(&body),
    );
    assert_eq!(resp.status, 201);
    // No Location: the plan does not exist until the stream ends.
    assert_eq!(resp.header("location"), None);
    let (_, header, _) = resp.event().expect("header");
    assert_eq!(header["type"], "header");
    let id = header["plan_id"].as_str().expect("id").to_owned();
    let location = format!("/v1/plans/{id}");
    let mut evs = vec![(None, header, Instant::now())];
    evs.extend(events(resp));
    assert_eq!(evs.last().expect("end").1["type"], "end");
    let live = setpoints(&evs);
    assert_eq!(
        live.len() as u64,
        evs[0].1["setpoints"].as_u64().expect("count")
    );
    assert!(live.len() > 301, "3 s at 10 ms and the stop");
    // Stored under the header's id, and replayed identically.
    let stored = open(&server, &location, &[]);
    assert_eq!(stored.status, 200);
    let replay = setpoints(&events(open(
        &server,
        &format!("{location}/stream?pace=asap&interval=0.01"),
        &[],
    )));
    assert_eq!(live, replay);
    // Resuming a new plan makes no sense.
    let bad = request(
        server.addr,
        "POST",
        "/v1/streams?last_event_id=3",
        &[],
        Some(&body),
    );
    assert_eq!(bad.status, 422);
    assert!(bad.text().contains("/query/last_event_id"));
}

#[test]
fn bad_stream_parameters_are_named_problems() {
    let server = Server::start(Config {
        streams: StreamConfig {
            max_setpoints: 1000,
            ..StreamConfig::default()
        },
        ..config()
    });
    let (id, _) = stored_plan(&server, &kuka(3.0));
    let cases = [
        ("interval=0.0005", "/query/interval"),
        ("interval=abc", "/query/interval"),
        ("batch=0", "/query/batch"),
        ("lead=100", "/query/lead"),
        ("pace=fast", "/query/pace"),
        ("window=0", "/query/window"),
        ("speed=2", "/query/speed"),
        // 3 s at 1 ms is over 3,000 setpoints, past this server's 1,000.
        ("interval=0.001", "/query/interval"),
    ];
    for (query, pointer) in cases {
        let resp = open(&server, &format!("/v1/plans/{id}/stream?{query}"), &[]);
        assert_eq!(resp.status, 422, "{query}");
        assert_eq!(
            resp.header("content-type"),
            Some("application/problem+json")
        );
        let problem: Value = serde_json::from_str(&resp.text()).expect("problem");
        assert_eq!(
            problem["errors"][0]["pointer"], pointer,
            "{query}: {problem}"
        );
    }
    // Every bad parameter at once, in words.
    let resp = open(
        &server,
        &format!("/v1/plans/{id}/stream?interval=abc&batch=x&pace=fast&speed=2"),
        &[],
    );
    assert_eq!(resp.status, 422);
    let problem: Value = serde_json::from_str(&resp.text()).expect("problem");
    let errors: Vec<(&str, &str)> = problem["errors"]
        .as_array()
        .expect("errors")
        .iter()
        .map(|e| {
            (
                e["pointer"].as_str().unwrap_or(""),
                e["message"].as_str().unwrap_or(""),
            )
        })
        .collect();
    assert_eq!(errors.len(), 4, "{problem}");
    assert_eq!(
        errors[0],
        ("/query/interval", "must be a number, got 'abc'")
    );
    assert_eq!(
        errors[1],
        ("/query/batch", "must be a whole number >= 0, got 'x'")
    );
    assert_eq!(errors[2].0, "/query/pace");
    assert_eq!(errors[3].0, "/query/speed");
    let resp = open(
        &server,
        &format!("/v1/plans/{id}/stream"),
        &[("Last-Event-ID", "x")],
    );
    assert_eq!(resp.status, 422);
    assert_eq!(open(&server, "/v1/plans/nope/stream", &[]).status, 404);
    assert_eq!(open(&server, "/v1/plans/nope/ws", &[]).status, 404);
    // A plain GET on the WebSocket route is not an upgrade.
    let resp = open(&server, &format!("/v1/plans/{id}/ws"), &[]);
    assert!(resp.status == 400 || resp.status == 426, "{}", resp.status);
    assert_eq!(
        resp.header("content-type"),
        Some("application/problem+json")
    );
}

#[test]
fn streams_past_the_limit_get_503_and_slots_come_back() {
    let server = Server::start(Config {
        streams: StreamConfig {
            max_streams: 1,
            ..StreamConfig::default()
        },
        ..config()
    });
    let (id, _) = stored_plan(&server, &kuka(30.0));
    let path = format!("/v1/plans/{id}/stream");
    let mut first = open(&server, &path, &[]);
    assert_eq!(first.status, 200);
    first.event().expect("header");
    let second = open(&server, &path, &[]);
    assert_eq!(second.status, 503);
    assert_eq!(second.header("retry-after"), Some("1"));
    assert!(second.text().contains("too-many-streams"));
    drop(first);
    server.wait_until("the slot is free", |s| {
        s.metric("basplan_streams_open") == 0.0
    });
    assert_eq!(open(&server, &path, &[]).status, 200);
}

#[test]
fn shutdown_aborts_open_streams_and_the_server_exits() {
    let server = Server::start(stream_config());
    let (id, _) = stored_plan(&server, &kuka(30.0));
    let mut a = open(
        &server,
        &format!("/v1/plans/{id}/stream?interval=0.01"),
        &[],
    );
    let mut b = open(
        &server,
        &format!("/v1/plans/{id}/stream?interval=0.01"),
        &[("Accept", "application/x-ndjson")],
    );
    a.event().expect("header");
    b.event().expect("header");
    let stopping = std::thread::spawn(move || drop(server));
    for resp in [&mut a, &mut b] {
        let mut last = None;
        while let Some((_, e, _)) = resp.event() {
            last = Some(e);
        }
        let last = last.expect("events");
        assert_eq!(last["type"], "abort");
        assert_eq!(last["reason"], "shutdown");
    }
    stopping.join().expect("server stopped");
}

/// The next JSON text message of a WebSocket, or `None` if none arrives in `wait`.
async fn next_json<S>(ws: &mut S, wait: Duration) -> Option<Value>
where
    S: futures_util::Stream<Item = Result<Message, tokio_tungstenite::tungstenite::Error>> + Unpin,
{
    loop {
        match tokio::time::timeout(wait, ws.next()).await {
            Err(_) => return None,
            Ok(Some(Ok(Message::Text(t)))) => {
                let v: Value = serde_json::from_str(&t).expect("JSON message");
                if v["type"] != "heartbeat" {
                    return Some(v);
                }
            }
            Ok(Some(Ok(Message::Close(_)))) | Ok(None) => return None,
            Ok(Some(Ok(_))) => {}
            Ok(Some(Err(e))) => panic!("websocket error: {e}"),
        }
    }
}

/// Reads `n` single-setpoint events and returns their sequence numbers.
async fn read_setpoints<S>(ws: &mut S, n: usize) -> Vec<u64>
where
    S: futures_util::Stream<Item = Result<Message, tokio_tungstenite::tungstenite::Error>> + Unpin,
{
    let mut out = Vec::new();
    for _ in 0..n {
        let e = next_json(ws, Duration::from_secs(10))
            .await
            .expect("setpoints");
        assert_eq!(e["type"], "setpoints", "{e}");
        out.push(e["seq"].as_u64().expect("seq"));
    }
    out
}

type Socket =
    tokio_tungstenite::WebSocketStream<tokio_tungstenite::MaybeTlsStream<tokio::net::TcpStream>>;

/// Connects to `url` on a fresh runtime, reads the header, and runs `body` with both.
fn with_socket<F, Fut>(url: &str, body: F)
where
    F: FnOnce(Socket, Value) -> Fut,
    Fut: Future<Output = ()>,
{
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .expect("runtime");
    rt.block_on(async {
        let (mut ws, _) = tokio_tungstenite::connect_async(url)
            .await
            .expect("connect");
        let header = next_json(&mut ws, Duration::from_secs(10))
            .await
            .expect("header");
        body(ws, header).await;
    });
}

/// A server with `streams`, a stored 10 s KUKA plan on it, and the URL of its
/// WebSocket at 10 ms, as fast as it goes, five setpoints in flight.
fn socket_of_plan(streams: StreamConfig) -> (Server, String) {
    let server = Server::start(Config {
        streams,
        ..config()
    });
    let (id, _) = stored_plan(&server, &kuka(10.0));
    let url = format!(
        "ws://{}/v1/plans/{id}/ws?pace=asap&interval=0.01&window=5",
        server.addr
    );
    (server, url)
}

#[test]
fn websocket_ack_window_hold_resume_and_stop() {
    // A lag bound well past the test's quiet periods: a full window is not a stall yet.
    let (server, url) = socket_of_plan(StreamConfig {
        max_lag: Duration::from_secs(5),
        ..StreamConfig::default()
    });
    with_socket(&url, |mut ws, header| async move {
        let quiet = Duration::from_millis(300);
        assert_eq!(header["type"], "header");
        assert_eq!(header["window"], 5);
        // The window: five setpoints, then nothing until an ack.
        assert_eq!(read_setpoints(&mut ws, 5).await, vec![0, 1, 2, 3, 4]);
        assert_eq!(next_json(&mut ws, quiet).await, None);
        let ack = |seq: u64| Message::Text(json!({"type": "ack", "seq": seq}).to_string().into());
        ws.send(ack(2)).await.expect("ack");
        assert_eq!(read_setpoints(&mut ws, 3).await, vec![5, 6, 7]);
        assert_eq!(next_json(&mut ws, quiet).await, None);
        // Hold: the server says so and sends nothing, even with the window open.
        ws.send(Message::Text(r#"{"type":"hold"}"#.into()))
            .await
            .expect("hold");
        let held = next_json(&mut ws, Duration::from_secs(10))
            .await
            .expect("held");
        assert_eq!(held, json!({"type": "held", "seq": 7}));
        ws.send(ack(7)).await.expect("ack");
        assert_eq!(next_json(&mut ws, quiet).await, None);
        // Resume: it goes on where it stopped.
        ws.send(Message::Text(r#"{"type":"resume"}"#.into()))
            .await
            .expect("resume");
        let resumed = next_json(&mut ws, Duration::from_secs(10))
            .await
            .expect("resumed");
        assert_eq!(resumed, json!({"type": "resumed", "seq": 7}));
        assert_eq!(read_setpoints(&mut ws, 5).await, vec![8, 9, 10, 11, 12]);
        // A message the server does not understand changes nothing.
        ws.send(Message::Text(r#"{"type":"faster"}"#.into()))
            .await
            .expect("send");
        let err = next_json(&mut ws, Duration::from_secs(10))
            .await
            .expect("error");
        assert_eq!(err["type"], "error");
        // Stop: an abort, then the close.
        ws.send(Message::Text(r#"{"type":"stop"}"#.into()))
            .await
            .expect("stop");
        let abort = next_json(&mut ws, Duration::from_secs(10))
            .await
            .expect("abort");
        assert_eq!(abort["type"], "abort");
        assert_eq!(abort["reason"], "stopped");
        assert_eq!(abort["seq"], 12);
        assert_eq!(next_json(&mut ws, Duration::from_secs(10)).await, None);
    });
    server.wait_until("the socket stream ended", |s| {
        s.metric_with("basplan_streams_ended_total", "how=\"stopped\"") == 1.0
    });
}

#[test]
fn a_hold_longer_than_the_bound_ends_the_stream_and_frees_its_slot() {
    let (server, url) = socket_of_plan(StreamConfig {
        max_hold: Duration::from_millis(500),
        ..StreamConfig::default()
    });
    with_socket(&url, |mut ws, _| async move {
        read_setpoints(&mut ws, 5).await;
        ws.send(Message::Text(r#"{"type":"hold"}"#.into()))
            .await
            .expect("hold");
        let held = next_json(&mut ws, Duration::from_secs(10)).await;
        assert_eq!(held.expect("held")["type"], "held");
        let abort = next_json(&mut ws, Duration::from_secs(10))
            .await
            .expect("abort");
        assert_eq!(abort["type"], "abort", "{abort}");
        assert_eq!(abort["reason"], "held_too_long", "{abort}");
        assert_eq!(abort["seq"], 4, "{abort}");
    });
    server.wait_until("the held stream ended", |s| {
        s.metric_with("basplan_streams_ended_total", "how=\"held_too_long\"") == 1.0
            && s.metric("basplan_streams_open") == 0.0
    });
}

#[test]
fn websocket_resumes_after_last_event_id_and_ends_at_rest() {
    let server = Server::start(stream_config());
    let (id, _) = stored_plan(&server, &kuka(1.0));
    let url = format!(
        "ws://{}/v1/plans/{id}/ws?pace=asap&last_event_id=2",
        server.addr
    );
    with_socket(&url, |mut ws, header| async move {
        assert_eq!(header["first_seq"], 3);
        let last = header["setpoints"].as_u64().expect("count") - 1;
        let n = (last - 3) as usize;
        assert_eq!(
            read_setpoints(&mut ws, n).await,
            (3..last).collect::<Vec<_>>()
        );
        let end = next_json(&mut ws, Duration::from_secs(10))
            .await
            .expect("end");
        assert_eq!(end["type"], "end");
        assert_eq!(end["seq"], last);
        assert_eq!(end["setpoint"]["velocities"], json!(vec![0.0; 7]));
        assert_eq!(end["setpoint"]["accelerations"], json!(vec![0.0; 7]));
    });
}

/// A gateway still acknowledging after `end` gets the close handshake, not a reset: the
/// server keeps reading (and dropping) its messages until it answers the close.
#[test]
fn websocket_closes_cleanly_while_the_gateway_still_acks() {
    let server = Server::start(stream_config());
    let (id, _) = stored_plan(&server, &kuka(1.0));
    let url = format!("ws://{}/v1/plans/{id}/ws?pace=asap", server.addr);
    with_socket(&url, |mut ws, _header| async move {
        let end = loop {
            let e = next_json(&mut ws, Duration::from_secs(10))
                .await
                .expect("events until end");
            if e["type"] == "end" {
                break e;
            }
        };
        let seq = end["seq"].as_u64().expect("seq");
        // Acks in flight as the server closes.
        for s in seq.saturating_sub(20)..=seq {
            let ack = json!({"type": "ack", "seq": s}).to_string();
            ws.send(Message::Text(ack.into()))
                .await
                .expect("ack before close");
            tokio::time::sleep(Duration::from_millis(5)).await;
        }
        let mut closed = false;
        while let Some(m) = ws.next().await {
            match m {
                Ok(Message::Close(_)) => closed = true,
                Ok(_) => {}
                Err(e) => panic!("the connection broke instead of closing: {e}"),
            }
        }
        assert!(closed, "no close frame");
    });
}
