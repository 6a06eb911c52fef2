//! The HTTP API over a real socket: every endpoint's happy path, every error class,
//! the concurrency limit, cancellation on disconnect, the solve time limit, the token,
//! CORS, CSV, the store's eviction rule, and a server that keeps serving while a
//! client sends garbage.

use crate::support::api::{client, get_json, invalid, post, problem};
use crate::support::server::{Server, config, long_request, paper_case2};
use basplan::http::{Config, StoreBounds};
use basplan::{Limits, PlanRequest, RobotLibrary};
use reqwest::StatusCode;
use serde_json::{Value, json};
use std::io::{Read, Write};
use std::net::TcpStream;
use std::time::Duration;

/// Sends a 2 MiB POST (with Content-Length, or chunked) on a raw connection, ignoring
/// write errors once the server stops reading, and returns the head of the answer.
fn oversize_post(server: &Server, chunked: bool) -> String {
    let mut raw = TcpStream::connect(server.addr).expect("connect");
    let size = 2 << 20;
    let framing = if chunked {
        "Transfer-Encoding: chunked".to_owned()
    } else {
        format!("Content-Length: {size}")
    };
    write!(
        raw,
        "POST /v1/plans HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n{framing}\r\n\r\n"
    )
    .expect("write head");
    let block = "x".repeat(64 << 10);
    for _ in 0..size / block.len() {
        let sent = if chunked {
            write!(raw, "{:x}\r\n{block}\r\n", block.len())
        } else {
            raw.write_all(block.as_bytes())
        };
        if sent.is_err() {
            break;
        }
    }
    raw.set_read_timeout(Some(Duration::from_secs(10)))
        .expect("timeout");
    let mut head = [0u8; 256];
    let n = raw.read(&mut head).expect("read the answer");
    String::from_utf8_lossy(&head[..n]).into_owned()
}

/// Opens a raw connection and sends a POST of `body` without reading the answer.
fn raw_post(server: &Server, body: &Value) -> TcpStream {
    let text = body.to_string();
    let mut s = TcpStream::connect(server.addr).expect("connect");
    write!(
        s,
        "POST /v1/plans HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\nContent-Length: {}\r\n\r\n{text}",
        text.len()
    )
    .expect("write");
    s
}

#[test]
fn plans_are_created_stored_and_read_back() {
    let server = Server::start(config());
    let resp = post(&server, &paper_case2());
    assert_eq!(resp.status(), StatusCode::CREATED);
    let location = resp.headers()["location"]
        .to_str()
        .expect("location")
        .to_owned();
    let created: Value = resp.json().expect("plan JSON");
    let id = created["id"].as_str().expect("id");
    assert_eq!(location, format!("/v1/plans/{id}"));

    // The same plan as the library computes for the same request and seed.
    let req = PlanRequest::from_value(&paper_case2()).expect("request");
    let task = req
        .validate(
            &RobotLibrary::built_in().expect("library"),
            &Limits::default(),
        )
        .expect("task");
    let direct = basplan::plan(&task, &Default::default()).expect("plan");
    let mut direct = serde_json::to_value(direct.body(None)).expect("json");
    let mut served = created.clone();
    for v in [&mut direct, &mut served] {
        v["summary"]["solve_ms"] = json!(0);
        v["summary"]["motion_ms"] = json!(0);
    }
    served.as_object_mut().expect("object").remove("id");
    assert_eq!(served, direct);

    let again: Value = client()
        .get(server.url(&location))
        .send()
        .expect("GET plan")
        .json()
        .expect("JSON");
    assert_eq!(again, created);

    let missing = client()
        .get(server.url("/v1/plans/0123456789abcdef"))
        .send()
        .expect("GET");
    problem(missing, StatusCode::NOT_FOUND);
}

#[test]
fn plans_come_as_csv_when_asked() {
    let server = Server::start(config());
    let resp = client()
        .post(server.url("/v1/plans"))
        .header("accept", "text/csv")
        .json(&paper_case2())
        .send()
        .expect("POST");
    assert_eq!(resp.status(), StatusCode::CREATED);
    assert!(
        resp.headers()["content-type"]
            .to_str()
            .expect("ct")
            .starts_with("text/csv")
    );
    let location = resp.headers()["location"].to_str().expect("loc").to_owned();
    let csv = resp.text().expect("text");
    let json: Value = client()
        .get(server.url(&location))
        .send()
        .expect("GET")
        .json()
        .expect("JSON");
    let mut lines = csv.lines();
    let names = ["A1", "A2", "A3", "A4", "A5", "A6", "A7"];
    let mut header = vec!["t".to_owned()];
    header.extend(names.iter().map(|n| n.to_string()));
    header.extend(names.iter().map(|n| format!("{n}_velocity")));
    header.extend(names.iter().map(|n| format!("{n}_acceleration")));
    header.extend(
        [
            "x", "y", "z", "target_x", "target_y", "target_z", "error", "flagged",
        ]
        .map(String::from),
    );
    assert_eq!(lines.next(), Some(header.join(",").as_str()));
    let samples = json["samples"].as_array().expect("samples");
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), samples.len());
    let numbers = |s: &Value, key: &str| -> Vec<String> {
        s[key]
            .as_array()
            .expect(key)
            .iter()
            .map(|x| x.as_f64().expect("number").to_string())
            .collect()
    };
    for (row, s) in rows.iter().zip(samples) {
        let mut expect = vec![s["t"].as_f64().expect("t").to_string()];
        for key in [
            "joints",
            "velocities",
            "accelerations",
            "position",
            "target",
        ] {
            expect.extend(numbers(s, key));
        }
        expect.push(s["error"].as_f64().expect("e").to_string());
        expect.push(s["flagged"].as_bool().expect("flagged").to_string());
        // The same numbers, each read back exactly (however it is written).
        let read = |field: &str| match field.parse::<f64>() {
            Ok(v) => format!("{v:?}"),
            Err(_) => field.to_owned(),
        };
        let row: Vec<String> = row.split(',').map(read).collect();
        let expect: Vec<String> = expect.iter().map(|f| read(f)).collect();
        assert_eq!(row, expect);
    }
    // CSV from the stored plan too.
    let stored = client()
        .get(server.url(&location))
        .header("accept", "text/csv")
        .send()
        .expect("GET csv")
        .text()
        .expect("text");
    assert_eq!(stored, csv);
    let refused = client()
        .get(server.url(&location))
        .header("accept", "text/html")
        .send()
        .expect("GET html");
    problem(refused, StatusCode::NOT_ACCEPTABLE);
}

/// `?fields=joints`: the same plan, stored whole, answered with each sample's time and
/// joints only, in `joint_samples`; bit for bit the whole plan's; no CSV form.
#[test]
fn a_client_may_ask_for_the_joints_only() {
    let server = Server::start(config());
    let resp = client()
        .post(server.url("/v1/plans?fields=joints"))
        .json(&paper_case2())
        .send()
        .expect("POST");
    assert_eq!(resp.status(), StatusCode::CREATED);
    let location = resp.headers()["location"].to_str().expect("loc").to_owned();
    let mut short: Value = resp.json().expect("JSON");
    assert!(short.get("samples").is_none(), "no samples: {short}");
    let joint_samples = short
        .as_object_mut()
        .expect("object")
        .remove("joint_samples")
        .expect("joint_samples");
    let mut whole = get_json(&server, &location);
    let samples = whole
        .as_object_mut()
        .expect("object")
        .remove("samples")
        .expect("stored whole");
    assert_eq!(short, whole, "the rest of the answer is the whole plan's");
    let (short, whole) = (
        joint_samples.as_array().expect("array"),
        samples.as_array().expect("array"),
    );
    assert_eq!(short.len(), 151);
    for (s, w) in short.iter().zip(whole) {
        let keys: Vec<&String> = s.as_object().expect("sample").keys().collect();
        assert_eq!(keys, ["joints", "t"], "{s}");
        assert_eq!((&s["t"], &s["joints"]), (&w["t"], &w["joints"]));
    }
    assert_eq!(
        get_json(&server, &format!("{location}?fields=joints"))["joint_samples"]
            .as_array()
            .map(Vec::len),
        Some(151)
    );
    let resp = client()
        .get(server.url(&format!("{location}?fields=joints")))
        .header("accept", "text/csv")
        .send()
        .expect("GET");
    let p = problem(resp, StatusCode::UNPROCESSABLE_ENTITY);
    let errors = p["errors"].to_string();
    assert!(errors.contains("/query/fields"), "{p}");
    assert!(errors.contains("'joints' is a JSON answer"), "{p}");
}

/// `?fields=summary`: the same plan, stored whole, answered without its samples; the
/// parameter is checked like any other, and has no CSV form.
#[test]
fn a_client_may_ask_for_the_summary_only() {
    let server = Server::start(config());
    let resp = client()
        .post(server.url("/v1/plans?fields=summary"))
        .json(&paper_case2())
        .send()
        .expect("POST");
    assert_eq!(resp.status(), StatusCode::CREATED);
    let location = resp.headers()["location"].to_str().expect("loc").to_owned();
    let short: Value = resp.json().expect("JSON");
    assert!(short.get("samples").is_none(), "no samples: {short}");
    let mut whole = get_json(&server, &location);
    assert_eq!(
        whole["samples"].as_array().expect("stored whole").len(),
        151
    );
    whole.as_object_mut().expect("object").remove("samples");
    assert_eq!(short, whole);
    assert_eq!(
        get_json(&server, &format!("{location}?fields=summary")),
        whole
    );
    assert_eq!(
        get_json(&server, &format!("{location}?fields=all"))["samples"]
            .as_array()
            .map(Vec::len),
        Some(151)
    );
    for (query, accept, words) in [
        ("fields=summary", "text/csv", "ask for application/json"),
        ("fields=brief", "application/json", "brief"),
        ("field=summary", "application/json", "field"),
    ] {
        let resp = client()
            .get(server.url(&format!("{location}?{query}")))
            .header("accept", accept)
            .send()
            .expect("GET");
        let p = problem(resp, StatusCode::UNPROCESSABLE_ENTITY);
        let errors = p["errors"].to_string();
        assert!(errors.contains("/query/field"), "{query}: {p}");
        assert!(errors.contains(words), "{query}: {p}");
    }
}

#[test]
fn robots_health_readiness_and_metrics() {
    let server = Server::start(config());
    let robots = get_json(&server, "/v1/robots");
    let ids: Vec<&str> = robots
        .as_array()
        .expect("list")
        .iter()
        .filter_map(|r| r["id"].as_str())
        .collect();
    assert!(ids.contains(&"kuka-iiwa7-r800"), "{ids:?}");
    let one: Value = client()
        .get(server.url("/v1/robots/kuka-iiwa7-r800"))
        .send()
        .expect("robot")
        .json()
        .expect("JSON");
    assert_eq!(one["dof"], 7);
    assert_eq!(one["joints"][0]["name"], "A1");
    let unknown = client()
        .get(server.url("/v1/robots/r2d2"))
        .send()
        .expect("robot");
    let p = problem(unknown, StatusCode::NOT_FOUND);
    assert!(
        p["detail"]
            .as_str()
            .expect("detail")
            .contains("kuka-iiwa7-r800")
    );

    let health = client()
        .get(server.url("/healthz"))
        .send()
        .expect("healthz");
    assert_eq!(health.status(), StatusCode::OK);
    let ready = client().get(server.url("/readyz")).send().expect("readyz");
    assert_eq!(ready.status(), StatusCode::OK);

    assert_eq!(post(&server, &paper_case2()).status(), StatusCode::CREATED);
    let metrics = client()
        .get(server.url("/metrics"))
        .send()
        .expect("metrics")
        .text()
        .expect("text");
    for needle in [
        "basplan_http_requests_total{method=\"POST\",route=\"/v1/plans\",status=\"201\"} 1",
        "basplan_http_requests_total{method=\"GET\",route=\"/v1/robots/{id}\",status=\"404\"} 1",
        "basplan_solve_duration_seconds_count 1",
        "basplan_solves_running 0",
        "basplan_stored_plans 1",
    ] {
        assert!(metrics.contains(needle), "missing {needle} in\n{metrics}");
    }
}

#[test]
fn every_error_class_is_a_problem() {
    let server = Server::start(config());
    let c = client();
    let send = |body: &'static str, ct: Option<&str>| {
        let mut r = c.post(server.url("/v1/plans")).body(body);
        if let Some(ct) = ct {
            r = r.header("content-type", ct);
        }
        r.send().expect("POST")
    };
    let p = problem(
        send("{\"robot\": ", Some("application/json")),
        StatusCode::BAD_REQUEST,
    );
    assert!(p["detail"].as_str().expect("d").contains("line 1"), "{p}");
    problem(send("{}", None), StatusCode::UNSUPPORTED_MEDIA_TYPE);
    problem(
        send("{}", Some("text/plain")),
        StatusCode::UNSUPPORTED_MEDIA_TYPE,
    );

    let base = paper_case2();
    let with = |pointer: &str, v: Value| {
        let mut b = base.clone();
        let (parent, key) = pointer.rsplit_once('/').expect("pointer");
        match b.pointer_mut(parent).expect("parent exists") {
            Value::Array(a) => a[key.parse::<usize>().expect("index")] = v,
            other => {
                other[key] = v;
            }
        }
        b
    };
    invalid(
        &server,
        &with("/duration", json!("long")),
        "/duration",
        "must be a number, got the string \"long\"",
    );
    invalid(
        &server,
        &with("/path/center/1", json!(null)),
        "/path/center/1",
        "must be a number, got null",
    );
    invalid(
        &server,
        &with("/solver/c1", json!(1e9)),
        "/solver/c1",
        "<= 1000",
    );
    invalid(&server, &with("/duration", json!(-1)), "/duration", "> 0");
    invalid(
        &server,
        &with("/robot", json!("r2d2")),
        "/robot",
        "unknown robot",
    );
    invalid(
        &server,
        &with("/solver/algorithm", json!("magic")),
        "/solver/algorithm",
        "known: bas, dls",
    );
    invalid(
        &server,
        &with("/initial_joints", json!([0, 0, 0])),
        "/initial_joints",
        "(7), got 3",
    );
    invalid(
        &server,
        &with("/velocity_limit/w", json!(3.0)),
        "/velocity_limit/h",
        "h - |w| must be > 0",
    );
    invalid(
        &server,
        &with("/sample_interval", json!(0.0001)),
        "/duration",
        "the limit is 100000 samples",
    );
    invalid(
        &server,
        &with("/solver/max_rounds", json!(1_000_000)),
        "/solver/max_rounds",
        "10000",
    );
    let mut missing = base.clone();
    missing.as_object_mut().expect("obj").remove("path");
    invalid(&server, &missing, "/path", "is required");
    // Every problem of a request at once.
    let mut many = with("/solver/c1", json!(-1));
    many["duration"] = json!(0);
    let p = problem(post(&server, &many), StatusCode::UNPROCESSABLE_ENTITY);
    assert!(p["errors"].as_array().expect("errors").len() >= 2, "{p}");
    // Every shape error at once too, in JSON words: the issue's `{"robot": "ur5e"}`, and
    // wrong types, an unknown member and a short vector in one body.
    let errors = |body: &Value| -> Vec<(String, String)> {
        let p = problem(post(&server, body), StatusCode::UNPROCESSABLE_ENTITY);
        let mut e: Vec<(String, String)> = p["errors"]
            .as_array()
            .expect("errors")
            .iter()
            .map(|e| {
                (
                    e["pointer"].as_str().unwrap_or("").into(),
                    e["message"].as_str().unwrap_or("").into(),
                )
            })
            .collect();
        e.sort();
        e
    };
    // A field's problem does not hide another's that does not depend on it: an unknown
    // robot and a sample interval of 0 leave the path and its orientation, the velocity
    // limit, the limit scales, the ramp, the steady-state window and the redundancy
    // objective checked and named.
    let mut behind = base.clone();
    behind["robot"] = json!("no-such-robot");
    behind["sample_interval"] = json!(0);
    behind["path"]["diameter"] = json!(-1);
    behind["path"]["orientation"] = json!({"type": "fixed", "quaternion": [2, 0, 0, 0]});
    behind["redundancy"] = json!({"objective": "joint_centering", "weight": -1});
    behind["velocity_limit"]["h"] = json!(-1);
    behind["acceleration_limit"] = json!({"scale": 2});
    behind["jerk_limit"] = json!({"scale": [0.5, -1]});
    behind["timing"] = json!({"law": "rest_to_rest", "ramp": -1});
    behind["steady_state_from"] = json!(-1);
    let named: Vec<String> = errors(&behind).into_iter().map(|(p, _)| p).collect();
    assert_eq!(
        named,
        [
            "/acceleration_limit/scale",
            "/jerk_limit/scale/1",
            "/path/diameter",
            "/path/orientation/quaternion",
            "/redundancy/weight",
            "/robot",
            "/sample_interval",
            "/steady_state_from",
            "/timing/ramp",
            "/velocity_limit/h"
        ],
        "{named:?}"
    );
    let required = |p: &str| (p.to_owned(), "is required".to_owned());
    assert_eq!(
        errors(&json!({"robot": "ur5e"})),
        [
            required("/duration"),
            required("/path"),
            required("/sample_interval"),
            required("/velocity_limit")
        ]
    );
    let mut shapes = base.clone();
    shapes["duration"] = json!("x");
    shapes["velocity_limit"]["h"] = json!(null);
    shapes["path"]["center"] = json!([0.3, 0.3]);
    shapes["solver"] = json!({"algorithm": "bas", "seed": "one", "bogus": 1});
    let found = errors(&shapes);
    let at = |p: &str| found.iter().find(|(q, _)| q == p).map(|(_, m)| m.as_str());
    assert_eq!(
        at("/duration"),
        Some("must be a number, got the string \"x\""),
        "{found:?}"
    );
    assert_eq!(
        at("/velocity_limit/h"),
        Some("must be a number, got null"),
        "{found:?}"
    );
    assert_eq!(
        at("/path/center"),
        Some("must be an array of 3 numbers, got 2 items"),
        "{found:?}"
    );
    assert!(
        at("/solver/seed").is_some_and(|m| m.starts_with("must be a whole number")),
        "{found:?}"
    );
    assert!(at("/solver/bogus").is_some(), "{found:?}");
    assert_eq!(found.len(), 5, "{found:?}");

    // 413, declared and chunked. The server answers as soon as it knows and closes, so the
    // client writes what it can and then reads the answer (a client library would see a
    // broken pipe first, depending on timing).
    for chunked in [false, true] {
        let head = oversize_post(&server, chunked);
        assert!(
            head.starts_with("HTTP/1.1 413"),
            "chunked={chunked}: {head}"
        );
        assert!(head.contains("application/problem+json"), "{head}");
    }

    let resp = c.get(server.url("/v1/nothing")).send().expect("GET");
    problem(resp, StatusCode::NOT_FOUND);
    let resp = c.delete(server.url("/v1/plans")).send().expect("DELETE");
    let mut allow: Vec<&str> = resp.headers()["allow"]
        .to_str()
        .expect("allow")
        .split(',')
        .collect();
    allow.sort_unstable();
    assert_eq!(allow, ["GET", "HEAD", "POST"]);
    problem(resp, StatusCode::METHOD_NOT_ALLOWED);
    let resp = c
        .post(server.url("/v1/plans"))
        .header("accept", "application/xml")
        .json(&base)
        .send()
        .expect("POST xml");
    problem(resp, StatusCode::NOT_ACCEPTABLE);
}

#[test]
fn busy_workers_answer_503_and_a_disconnect_cancels_the_solve() {
    let server = Server::start(Config {
        workers: 1,
        queue: 0,
        ..config()
    });
    let long = raw_post(&server, &long_request());
    server.wait_until("the long solve runs", |s| {
        s.metric("basplan_solves_running") == 1.0
    });
    for _ in 0..5 {
        let resp = post(&server, &paper_case2());
        assert_eq!(resp.headers()["retry-after"], "1");
        let p = problem(resp, StatusCode::SERVICE_UNAVAILABLE);
        assert_eq!(p["type"], "/problems/busy");
    }
    let ready = client().get(server.url("/readyz")).send().expect("readyz");
    problem(ready, StatusCode::SERVICE_UNAVAILABLE);
    assert_eq!(server.metric("basplan_solves_rejected_total"), 5.0);

    drop(long);
    server.wait_until("the abandoned solve stops", |s| {
        s.metric("basplan_solves_running") == 0.0
    });
    assert_eq!(server.metric("basplan_solves_cancelled_total"), 1.0);
    assert_eq!(post(&server, &paper_case2()).status(), StatusCode::CREATED);
}

/// With every worker busy a plan waits in the queue, one past the queue is refused, and
/// the queued plan runs as soon as the worker is free.
#[test]
fn a_plan_waits_in_the_queue_for_a_busy_worker() {
    let server = Server::start(Config {
        workers: 1,
        queue: 1,
        ..config()
    });
    let long = raw_post(&server, &long_request());
    server.wait_until("the long solve runs", |s| {
        s.metric("basplan_solves_running") == 1.0
    });
    let queued = {
        let url = server.url("/v1/plans");
        std::thread::spawn(move || {
            client()
                .post(url)
                .json(&paper_case2())
                .send()
                .expect("POST")
        })
    };
    // Ready no more: the worker and the queue's one place are taken.
    server.wait_until("the second plan is queued", |s| {
        client()
            .get(s.url("/readyz"))
            .send()
            .expect("readyz")
            .status()
            == StatusCode::SERVICE_UNAVAILABLE
    });
    let p = problem(
        post(&server, &paper_case2()),
        StatusCode::SERVICE_UNAVAILABLE,
    );
    assert_eq!(p["type"], "/problems/busy");
    assert_eq!(server.metric("basplan_solves_rejected_total"), 1.0);
    drop(long);
    let resp = queued.join().expect("client thread");
    assert_eq!(resp.status(), StatusCode::CREATED);
    let body: Value = resp.json().expect("plan JSON");
    assert_eq!(body["samples"].as_array().map(Vec::len), Some(151));
    assert_eq!(server.metric("basplan_solves_cancelled_total"), 1.0);
    let ready = client().get(server.url("/readyz")).send().expect("readyz");
    assert_eq!(ready.status(), StatusCode::OK);
}

#[test]
fn a_solve_past_the_time_limit_is_stopped() {
    let server = Server::start(Config {
        solve_timeout: Duration::from_millis(300),
        ..config()
    });
    let p = problem(
        post(&server, &long_request()),
        StatusCode::SERVICE_UNAVAILABLE,
    );
    assert_eq!(p["type"], "/problems/solve-timeout");
    server.wait_until("the timed-out solve stops", |s| {
        s.metric("basplan_solves_running") == 0.0
    });
    assert_eq!(server.metric("basplan_solves_timed_out_total"), 1.0);
}

#[test]
fn token_guards_v1_and_metrics_only() {
    let server = Server::start(Config {
        token: Some("s3cret-token".into()),
        ..config()
    });
    let c = client();
    let resp = c.get(server.url("/v1/robots")).send().expect("GET");
    assert_eq!(resp.headers()["www-authenticate"], "Bearer");
    problem(resp, StatusCode::UNAUTHORIZED);
    let resp = c
        .get(server.url("/v1/robots"))
        .bearer_auth("s3cret-tokeN")
        .send()
        .expect("GET");
    problem(resp, StatusCode::UNAUTHORIZED);
    let resp = c
        .post(server.url("/v1/plans"))
        .json(&paper_case2())
        .send()
        .expect("POST");
    problem(resp, StatusCode::UNAUTHORIZED);
    let ok = c
        .get(server.url("/v1/robots"))
        .bearer_auth("s3cret-token")
        .send()
        .expect("GET");
    assert_eq!(ok.status(), StatusCode::OK);
    let ok = c
        .post(server.url("/v1/plans"))
        .bearer_auth("s3cret-token")
        .json(&paper_case2())
        .send()
        .expect("POST");
    assert_eq!(ok.status(), StatusCode::CREATED);
    for open in ["/healthz", "/readyz", "/openapi.json"] {
        let r = c.get(server.url(open)).send().expect("GET");
        assert_eq!(r.status(), StatusCode::OK, "{open}");
    }
    // Metrics say how busy the service is and what it plans: they take the token too.
    let r = c.get(server.url("/metrics")).send().expect("GET");
    problem(r, StatusCode::UNAUTHORIZED);
    let r = c
        .get(server.url("/metrics"))
        .bearer_auth("s3cret-token")
        .send()
        .expect("GET");
    assert_eq!(r.status(), StatusCode::OK);
    assert!(
        r.text()
            .expect("text")
            .contains("basplan_http_requests_total")
    );
}

#[test]
fn cors_allows_only_configured_origins() {
    let preflight = |server: &Server, origin: &str| {
        client()
            .request(reqwest::Method::OPTIONS, server.url("/v1/plans"))
            .header("origin", origin)
            .header("access-control-request-method", "POST")
            .header("access-control-request-headers", "content-type")
            .send()
            .expect("OPTIONS")
    };
    let server = Server::start(Config {
        cors_origins: vec!["http://dashboard.cell".into()],
        ..config()
    });
    let ok = preflight(&server, "http://dashboard.cell");
    assert_eq!(
        ok.headers()["access-control-allow-origin"],
        "http://dashboard.cell"
    );
    let other = preflight(&server, "http://evil.example");
    assert!(other.headers().get("access-control-allow-origin").is_none());
    let closed = Server::start(config());
    let resp = preflight(&closed, "http://dashboard.cell");
    assert!(resp.headers().get("access-control-allow-origin").is_none());
}

#[test]
fn the_store_evicts_oldest_first() {
    let server = Server::start(Config {
        store: StoreBounds {
            max_plans: 2,
            max_bytes: 64 << 20,
        },
        ..config()
    });
    let ids: Vec<String> = (0..3)
        .map(|_| {
            let resp = post(&server, &paper_case2());
            assert_eq!(resp.status(), StatusCode::CREATED);
            resp.headers()["location"].to_str().expect("loc").to_owned()
        })
        .collect();
    let status = |loc: &str| client().get(server.url(loc)).send().expect("GET").status();
    assert_eq!(status(&ids[0]), StatusCode::NOT_FOUND);
    assert_eq!(status(&ids[1]), StatusCode::OK);
    assert_eq!(status(&ids[2]), StatusCode::OK);
    assert_eq!(server.metric("basplan_stored_plans"), 2.0);

    // A plan larger than the whole store is answered but not stored.
    let tiny = Server::start(Config {
        store: StoreBounds {
            max_plans: 10,
            max_bytes: 1000,
        },
        ..config()
    });
    let resp = post(&tiny, &paper_case2());
    assert_eq!(resp.status(), StatusCode::OK);
    assert!(resp.headers().get("location").is_none());
    let body: Value = resp.json().expect("JSON");
    assert!(body.get("id").is_none());
    assert!(
        body["warnings"][0]
            .as_str()
            .expect("w")
            .contains("not stored")
    );
}

#[test]
fn garbage_and_slow_clients_do_not_stop_the_server() {
    let server = Server::start(Config {
        body_timeout: Duration::from_millis(300),
        ..config()
    });
    // Bytes that are not HTTP at all.
    let mut junk = TcpStream::connect(server.addr).expect("connect");
    junk.write_all(b"\x00\xff\x13garbage\r\n\r\n\x01\x02")
        .expect("write");
    let mut answer = Vec::new();
    junk.set_read_timeout(Some(Duration::from_secs(10)))
        .expect("timeout");
    let _ = junk.read_to_end(&mut answer);
    let head = String::from_utf8_lossy(&answer);
    assert!(
        head.is_empty() || head.starts_with("HTTP/1.1 400"),
        "{head}"
    );

    // A client that stops halfway through its body gets a 408; others are served meanwhile.
    let mut slow = TcpStream::connect(server.addr).expect("connect");
    slow.write_all(
        b"POST /v1/plans HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\nContent-Length: 100\r\n\r\n{\"robot\"",
    )
    .expect("write");
    assert_eq!(post(&server, &paper_case2()).status(), StatusCode::CREATED);
    slow.set_read_timeout(Some(Duration::from_secs(10)))
        .expect("timeout");
    let mut buf = [0u8; 512];
    let n = slow.read(&mut buf).expect("read the 408");
    let head = String::from_utf8_lossy(&buf[..n]);
    assert!(head.starts_with("HTTP/1.1 408"), "{head}");
    assert!(head.contains("application/problem+json"), "{head}");

    let health = client()
        .get(server.url("/healthz"))
        .send()
        .expect("healthz");
    assert_eq!(health.status(), StatusCode::OK);
}

#[test]
fn every_algorithm_is_selectable_over_http() {
    let server = Server::start(config());
    for algorithm in ["bas", "dls", "ga", "pso", "firefly", "qpso"] {
        let mut req = paper_case2();
        req["solver"] = json!({ "algorithm": algorithm, "seed": 2, "error_band": 1e-3 });
        let resp = post(&server, &req);
        assert_eq!(resp.status(), StatusCode::CREATED, "{algorithm}");
        let plan: Value = resp.json().expect("JSON");
        assert_eq!(plan["algorithm"], algorithm);
        assert_eq!(plan["summary"]["velocity_violations"], 0);
    }
}

#[test]
fn comparisons_run_on_a_worker_and_name_bad_fields() {
    let server = Server::start(config());
    let body = json!({
        "request": paper_case2(),
        "options": {
            "runs": 2,
            "algorithms": ["bas", "pso"],
            "evaluations_per_sample": 100,
            "microseconds_per_sample": null,
            "bands": [0.001],
            "sweeps": [{ "parameter": "c2", "values": [0.5, 1.0] }]
        }
    });
    let resp = client()
        .post(server.url("/v1/comparisons"))
        .json(&body)
        .send()
        .expect("POST");
    assert_eq!(resp.status(), StatusCode::OK);
    let report: Value = resp.json().expect("report");
    assert_eq!(report["seeds"], json!([1, 2]));
    let rows = report["rows"].as_array().expect("rows");
    assert_eq!(rows.len(), 2 * 2 + 2);
    assert!(rows.iter().all(|r| r["velocity_violations"] == 0));
    assert_eq!(report["runs"].as_array().map(Vec::len), Some(12));

    let bad = |body: Value, pointer: &str| {
        let resp = client()
            .post(server.url("/v1/comparisons"))
            .json(&body)
            .send()
            .expect("POST");
        let p = problem(resp, StatusCode::UNPROCESSABLE_ENTITY);
        assert!(
            p["errors"]
                .as_array()
                .expect("errors")
                .iter()
                .any(|e| e["pointer"] == pointer),
            "expected {pointer}: {p}"
        );
    };
    bad(
        json!({ "request": paper_case2(), "options": { "runs": 0 } }),
        "/options/runs",
    );
    bad(
        json!({ "request": paper_case2(), "options": { "algorithms": ["sa"] } }),
        "/options/algorithms/0",
    );
    bad(
        json!({ "request": paper_case2(), "options": { "bands": [2.0] } }),
        "/options/bands/0",
    );
    bad(
        json!({ "request": paper_case2(), "options": { "runs": "many" } }),
        "/options/runs",
    );
    bad(
        json!({ "request": paper_case2(), "options": { "runs": 1, "sweeps": [{ "parameter": "c1", "values": [1.0, -1.0] }] } }),
        "/options/sweeps/0/values/1",
    );
    let mut wrong = paper_case2();
    wrong["duration"] = json!(-1);
    bad(json!({ "request": wrong }), "/request/duration");
    bad(json!({ "request": paper_case2(), "extra": 1 }), "/extra");
}
