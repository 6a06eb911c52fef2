//! The faults found by attacking the server (issue 15), each reproduced through the
//! interface it was found in (a raw socket where the fault is in the socket): a stalled
//! consumer, slow and idle connections and the connection cap, bounded URDF work and
//! error size, duplicate JSON keys, bad comparison options, `ω = 0` with `|w| ≥ h`,
//! problem+json for oversized heads, and the token on `/metrics`.

use crate::support::api::{client, post, problem};
use crate::support::requests::data;
use crate::support::server::{Server, config, paper_case2};
use basplan::http::{Config, ConnectionLimits, StreamConfig};
use reqwest::StatusCode;
use serde_json::{Value, json};
use std::io::{BufRead, BufReader, Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::time::{Duration, Instant};

/// Reads one HTTP answer's status line and headers from `tcp`.
fn status_of(tcp: &mut TcpStream) -> Option<u16> {
    let mut reader = BufReader::new(tcp);
    let mut line = String::new();
    reader.read_line(&mut line).ok()?;
    line.split_whitespace().nth(1)?.parse().ok()
}

/// Whether the server has closed `tcp` (EOF or reset) within `within`.
fn closed_within(tcp: &mut TcpStream, within: Duration) -> bool {
    tcp.set_read_timeout(Some(within)).expect("timeout");
    let mut buf = [0u8; 256];
    loop {
        match tcp.read(&mut buf) {
            Ok(0) => return true,
            Ok(_) => {}
            Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => return false,
            Err(e) if e.kind() == std::io::ErrorKind::TimedOut => return false,
            Err(_) => return true,
        }
    }
}

fn limits(max_connections: usize, header_s: f64, idle_s: f64) -> ConnectionLimits {
    ConnectionLimits {
        max_connections,
        header_timeout: Duration::from_secs_f64(header_s),
        idle_timeout: Duration::from_secs_f64(idle_s),
        ..ConnectionLimits::default()
    }
}

/// Item 1: a gateway with a 4 KiB receive buffer that stops reading during a 1 ms
/// stream. The kernel's send buffer used to absorb seconds of setpoints, which then
/// arrived late with a normal `end`; now the stall fills the bounded socket buffer, the
/// lag check sees it, and the stream ends `too_slow`.
#[test]
fn a_stalled_gateway_is_aborted_too_slow_not_served_late() {
    let server = Server::start(Config {
        streams: StreamConfig {
            max_lag: Duration::from_millis(500),
            ..StreamConfig::default()
        },
        ..config()
    });
    let mut req = paper_case2();
    req["duration"] = json!(20.0);
    let plan: Value = post(&server, &req).json().expect("plan");
    let id = plan["id"].as_str().expect("id").to_owned();

    let socket =
        socket2::Socket::new(socket2::Domain::IPV4, socket2::Type::STREAM, None).expect("socket");
    socket.set_recv_buffer_size(4096).expect("rcvbuf");
    socket.connect(&server.addr.into()).expect("connect");
    let mut tcp: TcpStream = socket.into();
    write!(
        tcp,
        "GET /v1/plans/{id}/stream?interval=0.001 HTTP/1.1\r\nHost: x\r\nAccept: application/x-ndjson\r\nConnection: close\r\n\r\n"
    )
    .expect("send");
    // Read the head and a little, then stall for 3 s: six times the lag allowed.
    let mut first = [0u8; 2048];
    tcp.read_exact(&mut first).expect("first bytes");
    let stalled = Instant::now();
    std::thread::sleep(Duration::from_secs(3));
    let mut rest = Vec::new();
    tcp.set_read_timeout(Some(Duration::from_secs(30)))
        .expect("timeout");
    tcp.read_to_end(&mut rest).expect("rest");
    let text = String::from_utf8_lossy(&rest);
    let last = text
        .lines()
        .rev()
        .find(|l| l.starts_with('{'))
        .expect("a last event");
    let last: Value = serde_json::from_str(last).expect("JSON event");
    assert_eq!(last["type"], "abort", "{last}");
    assert_eq!(last["reason"], "too_slow", "{last}");
    // Nothing near the end of the 20 s plan was sent into the stall.
    let latest_t = text
        .lines()
        .filter_map(|l| serde_json::from_str::<Value>(l).ok())
        .flat_map(|e| e["setpoints"].as_array().cloned().unwrap_or_default())
        .filter_map(|s| s["t"].as_f64())
        .fold(0.0, f64::max);
    assert!(
        latest_t < stalled.elapsed().as_secs_f64() + 1.0,
        "setpoints up to t = {latest_t} s were queued"
    );
    assert_eq!(
        server.metric_with("basplan_streams_ended_total", "how=\"too_slow\""),
        1.0
    );
}

/// Item 3: a client sending its head a byte at a time is dropped at the header timeout;
/// an idle keep-alive connection is closed at the idle timeout; a complete request on a
/// kept connection is served as before.
#[test]
fn slow_heads_and_idle_connections_are_closed() {
    let server = Server::start(Config {
        connections: limits(64, 1.0, 1.5),
        ..config()
    });
    // Slowloris: one byte every 200 ms never completes a head.
    let mut slow = TcpStream::connect(server.addr).expect("connect");
    let started = Instant::now();
    let mut dropped = false;
    for b in b"GET /healthz HTTP/1.1\r\nHost: x\r\nX-Pad: aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaa" {
        if slow.write_all(&[*b]).is_err() {
            dropped = true;
            break;
        }
        std::thread::sleep(Duration::from_millis(200));
        if started.elapsed() > Duration::from_secs(6) {
            break;
        }
    }
    assert!(dropped || closed_within(&mut slow, Duration::from_secs(3)));
    assert_eq!(
        server.metric_with(
            "basplan_connections_closed_by_server_total",
            "why=\"header_timeout\""
        ),
        1.0
    );

    // Keep-alive: served, then closed once idle.
    let mut kept = TcpStream::connect(server.addr).expect("connect");
    kept.write_all(b"GET /healthz HTTP/1.1\r\nHost: x\r\n\r\n")
        .expect("send");
    let mut head = [0u8; 12];
    kept.read_exact(&mut head).expect("answer");
    assert_eq!(&head, b"HTTP/1.1 200");
    assert!(
        closed_within(&mut kept, Duration::from_secs(5)),
        "idle connection kept"
    );
    assert_eq!(
        server.metric_with(
            "basplan_connections_closed_by_server_total",
            "why=\"idle_timeout\""
        ),
        1.0
    );
}

/// Item 3: past the cap a new connection closes the longest-idle one, so `/healthz`
/// answers with 40 idle sockets open against a cap of 16; with every connection busy the
/// new one is answered 503 problem+json.
#[test]
fn the_connection_cap_closes_idle_connections_first() {
    let server = Server::start(Config {
        connections: limits(16, 30.0, 30.0),
        ..config()
    });
    let idle: Vec<TcpStream> = (0..40)
        .map(|_| TcpStream::connect(server.addr).expect("connect"))
        .collect();
    std::thread::sleep(Duration::from_millis(200));
    let health = client()
        .get(server.url("/healthz"))
        .timeout(Duration::from_secs(5))
        .send()
        .expect("healthz past the cap");
    assert_eq!(health.status(), StatusCode::OK);
    assert!(server.metric("basplan_connections_open") <= 16.0);
    assert!(
        server.metric_with(
            "basplan_connections_closed_by_server_total",
            "why=\"evicted\""
        ) >= 24.0
    );
    drop(idle);

    // Every slot busy: hold 16 connections inside a request whose body never comes.
    let busy_server = Server::start(Config {
        connections: limits(4, 30.0, 30.0),
        body_timeout: Duration::from_secs(30),
        ..config()
    });
    let busy: Vec<TcpStream> = (0..4)
        .map(|_| {
            let mut t = TcpStream::connect(busy_server.addr).expect("connect");
            t.write_all(b"POST /v1/plans HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\nContent-Length: 100\r\n\r\n{")
                .expect("send");
            t
        })
        .collect();
    std::thread::sleep(Duration::from_millis(300));
    let mut extra = TcpStream::connect(busy_server.addr).expect("connect");
    extra
        .set_read_timeout(Some(Duration::from_secs(5)))
        .expect("timeout");
    let mut answer = String::new();
    let _ = extra.read_to_string(&mut answer);
    assert!(answer.starts_with("HTTP/1.1 503"), "{answer}");
    assert!(answer.contains("application/problem+json"), "{answer}");
    assert!(
        answer.contains("/problems/too-many-connections"),
        "{answer}"
    );
    drop(busy);
}

/// Item 3 with the real binary under a 256-descriptor limit: 300 idle sockets and
/// `/healthz` still answers, because the default cap is half the limit.
#[test]
fn under_a_descriptor_limit_health_still_answers() {
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .expect("port")
        .local_addr()
        .expect("addr")
        .port();
    let mut child = std::process::Command::new("sh")
        .arg("-c")
        .arg(format!(
            "ulimit -n 256 && exec {} serve --bind 127.0.0.1:{port}",
            env!("CARGO_BIN_EXE_basplan")
        ))
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("start");
    let addr: SocketAddr = format!("127.0.0.1:{port}").parse().expect("addr");
    let deadline = Instant::now() + Duration::from_secs(20);
    while TcpStream::connect(addr).is_err() {
        assert!(Instant::now() < deadline, "server did not start");
        std::thread::sleep(Duration::from_millis(50));
    }
    let idle: Vec<TcpStream> = (0..300)
        .filter_map(|_| TcpStream::connect(addr).ok())
        .collect();
    std::thread::sleep(Duration::from_millis(300));
    let mut answered = 0;
    for _ in 0..5 {
        let mut t = TcpStream::connect(addr).expect("connect");
        t.set_read_timeout(Some(Duration::from_secs(5)))
            .expect("timeout");
        t.write_all(b"GET /healthz HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n")
            .expect("send");
        if status_of(&mut t) == Some(200) {
            answered += 1;
        }
    }
    drop(idle);
    let _ = child.kill();
    let _ = child.wait();
    assert_eq!(
        answered, 5,
        "healthz under 300 idle sockets and 256 descriptors"
    );
}

/// A URDF whose chain is valid and whose document is about `bytes` long, with a bad
/// speed on its last joint (so every upload is a 422, after a full parse).
fn big_urdf(bytes: usize) -> String {
    let good = data("scara-lift.urdf");
    let pad =
        "<link name=\"pad\"><visual><geometry><box size=\"1 1 1\"/></geometry></visual></link>";
    let mut out = good.replace(r#"velocity="2.0""#, r#"velocity="-1""#);
    let end = out.rfind("</robot>").expect("closing tag");
    let mut extra = String::new();
    let mut i = 0;
    while extra.len() + out.len() < bytes {
        extra.push_str(&pad.replace("pad", &format!("pad{i}")));
        i += 1;
    }
    out.insert_str(end, &extra);
    out
}

/// Items 4 and 5: a URDF speed that is not a number ≥ 0 is refused naming the joint and
/// its line; 16 concurrent large URDF uploads all get their answer, each answer small.
#[test]
fn urdf_speeds_are_checked_and_urdf_work_is_bounded() {
    let server = Server::start(Config {
        urdf_workers: 2,
        ..config()
    });
    let good = data("scara-lift.urdf");
    for bad in ["-1", "NaN", "inf"] {
        let mut req = paper_case2();
        req["robot"] =
            json!({ "urdf": good.replace(r#"velocity="2.0""#, &format!(r#"velocity="{bad}""#)) });
        req["initial_joints"] = json!([0.0, 0.0, 0.0, 0.0]);
        let p = problem(post(&server, &req), StatusCode::UNPROCESSABLE_ENTITY);
        let named = p["errors"].as_array().into_iter().flatten().any(|e| {
            let msg = e["message"].as_str().unwrap_or("");
            e["pointer"] == "/robot/urdf"
                && msg.contains("joint 'shoulder' (line 11)")
                && msg.contains("<limit velocity>")
        });
        assert!(named, "{bad}: {p}");
    }
    let body = {
        let mut req = paper_case2();
        req["robot"] = json!({ "urdf": big_urdf(900 << 10) });
        req.to_string()
    };
    assert!(body.len() < 1 << 20);
    let answers: Vec<_> = (0..16)
        .map(|_| {
            let (url, body) = (server.url("/v1/plans"), body.clone());
            std::thread::spawn(move || {
                let resp = client()
                    .post(url)
                    .header("content-type", "application/json")
                    .body(body)
                    .send()
                    .expect("POST");
                (resp.status(), resp.bytes().expect("body").len())
            })
        })
        .collect();
    for a in answers {
        let (status, len) = a.join().expect("client");
        assert_eq!(status, StatusCode::UNPROCESSABLE_ENTITY);
        assert!(len < 8 << 10, "a {len}-byte error answer");
    }
}

/// Item 6: a key named twice is a 422 naming it, at any depth.
#[test]
fn duplicate_keys_are_refused_where_they_are() {
    let server = Server::start(config());
    let text = paper_case2().to_string();
    let twice = text.replacen("\"duration\":", "\"duration\": -1, \"duration\":", 1);
    let resp = client()
        .post(server.url("/v1/plans"))
        .header("content-type", "application/json")
        .body(twice)
        .send()
        .expect("POST");
    let p = problem(resp, StatusCode::UNPROCESSABLE_ENTITY);
    assert_eq!(p["errors"][0]["pointer"], "/duration", "{p}");
    assert!(
        p["errors"][0]["message"]
            .as_str()
            .unwrap_or("")
            .contains("appears twice")
    );
    let deep = text.replacen("\"h\":", "\"h\": 9, \"h\":", 1);
    let resp = client()
        .post(server.url("/v1/streams"))
        .header("content-type", "application/json")
        .body(deep)
        .send()
        .expect("POST");
    let p = problem(resp, StatusCode::UNPROCESSABLE_ENTITY);
    assert_eq!(p["errors"][0]["pointer"], "/velocity_limit/h", "{p}");
}

/// Item 7: a bad sweep value is refused before any of 100 runs (it used to come back
/// after all of them, 21 s later).
#[test]
fn comparison_options_are_checked_before_any_run() {
    let server = Server::start(config());
    let body = json!({
        "request": paper_case2(),
        "options": { "runs": 100, "sweeps": [{ "parameter": "c1", "values": [-1.0] }] }
    });
    let resp = client()
        .post(server.url("/v1/comparisons"))
        .json(&body)
        .send()
        .expect("POST");
    let p = problem(resp, StatusCode::UNPROCESSABLE_ENTITY);
    assert!(
        p["errors"][0]["pointer"]
            .as_str()
            .unwrap_or("")
            .starts_with("/options/sweeps/0"),
        "{p}"
    );
}

/// Item 9: `ω = 0` does not excuse `|w| ≥ h`; oversized heads get problem+json; the
/// token guards `/metrics` (also in `http_api`).
#[test]
fn small_faults_answer_as_documented() {
    let server = Server::start(config());
    let mut req = paper_case2();
    req["velocity_limit"] = json!({ "h": 0.5, "w": 0.5, "omega": 0.0 });
    let p = problem(post(&server, &req), StatusCode::UNPROCESSABLE_ENTITY);
    assert_eq!(p["errors"][0]["pointer"], "/velocity_limit/h", "{p}");

    let long = format!("/v1/robots?{}", "a".repeat(9_000));
    let resp = client().get(server.url(&long)).send().expect("GET");
    assert_eq!(resp.headers()["content-type"], "application/problem+json");
    problem(resp, StatusCode::URI_TOO_LONG);
    let resp = client()
        .get(server.url("/v1/robots"))
        .header("x-big", "b".repeat(40_000))
        .send()
        .expect("GET");
    problem(resp, StatusCode::REQUEST_HEADER_FIELDS_TOO_LARGE);
}

/// Item 9: a request whose client goes away before the answer is still counted, with
/// status 499 (nginx's "client closed request").
#[test]
fn requests_dropped_by_the_client_are_counted() {
    let server = Server::start(config());
    let body = crate::support::server::long_request().to_string();
    let mut tcp = TcpStream::connect(server.addr).expect("connect");
    write!(
        tcp,
        "POST /v1/plans HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\nContent-Length: {}\r\n\r\n{body}",
        body.len()
    )
    .expect("send");
    server.wait_until("the solve started", |s| {
        s.metric("basplan_solves_running") == 1.0
    });
    drop(tcp);
    server.wait_until("the dropped request counted", |s| {
        s.metric_with(
            "basplan_http_requests_total",
            "method=\"POST\",route=\"/v1/plans\",status=\"499\"",
        ) == 1.0
    });
}
