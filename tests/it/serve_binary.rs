//! The real `basplan` binary: starts from flags and environment, logs structured lines,
//! and shuts down on SIGTERM within its grace period, even with a solve running.

use crate::support::binary::Binary;
use crate::support::server::long_request;
use std::io::{Read, Write};
use std::net::TcpStream;
use std::process::Command;
use std::time::{Duration, Instant};

#[test]
fn sigterm_with_a_running_solve_exits_after_the_grace_period() {
    let mut server = Binary::start(&["--grace-s", "1", "--workers", "1"], &[]);
    server.wait_for_log("no token configured");
    let body = long_request().to_string();
    let mut long = TcpStream::connect(server.addr).expect("connect");
    write!(
        long,
        "POST /v1/plans HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\nContent-Length: {}\r\n\r\n{body}",
        body.len()
    )
    .expect("write");
    let deadline = Instant::now() + Duration::from_secs(20);
    while !server
        .get("/metrics")
        .text()
        .expect("metrics")
        .contains("basplan_solves_running 1")
    {
        assert!(Instant::now() < deadline, "the solve never started");
        std::thread::sleep(Duration::from_millis(20));
    }
    let signalled = Instant::now();
    server.terminate();
    server.wait_for_log("shutdown signal");
    let status = server.wait_exit(Duration::from_secs(20));
    let took = signalled.elapsed();
    assert!(status.success(), "{status:?}");
    // The open request kept the server for its whole grace period (1 s), not longer than
    // the grace plus the runtime's own bounded shutdown (another grace).
    assert!(
        took >= Duration::from_millis(950),
        "exited after {took:?}, before the 1 s grace period"
    );
    assert!(took < Duration::from_secs(10), "exited only after {took:?}");
    // The dropped request's connection is closed (end of stream or reset), not left
    // hanging until the read timeout.
    long.set_read_timeout(Some(Duration::from_secs(5)))
        .expect("timeout");
    let mut rest = Vec::new();
    match long.read_to_end(&mut rest) {
        Ok(_) => {}
        Err(e) => assert!(
            !matches!(
                e.kind(),
                std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
            ),
            "the connection was left open: {e}"
        ),
    }
}

#[test]
fn idle_server_exits_at_once_and_logs_json_when_asked() {
    let mut server = Binary::start(
        &[],
        &[("BASPLAN_LOG_FORMAT", "json"), ("BASPLAN_TOKEN", "tok")],
    );
    assert_eq!(server.get("/v1/robots").status(), 401);
    let line = server.wait_for_log("\"status\":401");
    let log: serde_json::Value = serde_json::from_str(&line).expect("JSON log line");
    assert_eq!(log["span"]["route"], "/v1/robots");
    assert!(log["span"]["id"].is_string(), "{log}");
    assert!(log["latency_ms"].is_number(), "{log}");
    server.terminate();
    let status = server.wait_exit(Duration::from_secs(10));
    assert!(status.success(), "{status:?}");
}

#[test]
fn robots_dir_adds_the_operators_robots() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/robots");
    let server = Binary::start(&["--robots-dir", dir], &[]);
    let robots: serde_json::Value = server.get("/v1/robots").json().expect("robots");
    let ids: Vec<_> = robots
        .as_array()
        .expect("list")
        .iter()
        .filter_map(|r| r["id"].as_str())
        .collect();
    assert_eq!(&ids[5..], ["iiwa7-with-tool", "scara-lift"]);
    let scara = &robots[6];
    assert_eq!(scara["joints"][0]["type"], "prismatic");
    // The continuous wrist is unbounded: null, not a number and not a string.
    assert!(scara["joints"][3]["min"].is_null() && scara["joints"][3]["max"].is_null());
    let mut req = crate::support::server::paper_case2();
    req["robot"] = serde_json::json!("iiwa7-with-tool");
    req["initial_joints"] = serde_json::json!([0.0, 0.5, 0.0, -1.0, 0.0, 1.0, 0.0]);
    req["duration"] = serde_json::json!(1.0);
    let resp = reqwest::blocking::Client::new()
        .post(format!("http://{}/v1/plans", server.addr))
        .json(&req)
        .send()
        .expect("POST");
    assert_eq!(resp.status(), 201);
    let plan: serde_json::Value = resp.json().expect("plan");
    assert_eq!(plan["robot"], "iiwa7-with-tool");
    assert_eq!(plan["summary"]["velocity_violations"], 0);
}

#[test]
fn a_bad_robot_file_stops_the_start_and_names_the_file() {
    let dir = std::env::temp_dir().join(format!("basplan-robots-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("tmp dir");
    let start = |files: &[(&str, &str)]| {
        for entry in std::fs::read_dir(&dir).expect("dir").flatten() {
            std::fs::remove_file(entry.path()).expect("clean");
        }
        for (name, text) in files {
            std::fs::write(dir.join(name), text).expect("write");
        }
        let out = Command::new(env!("CARGO_BIN_EXE_basplan"))
            .args(["serve", "--bind", "127.0.0.1:0", "--robots-dir"])
            .env("BASPLAN_STORE", "memory")
            .arg(&dir)
            .output()
            .expect("runs");
        assert!(!out.status.success(), "started with a bad robot file");
        String::from_utf8_lossy(&out.stderr).into_owned()
    };
    let err = start(&[(
        "arm.urdf",
        "<robot name=\"arm\">\n<link name=\"a\">\n</robot>",
    )]);
    assert!(
        err.contains("arm.urdf: /urdf: malformed XML at line 3"),
        "{err}"
    );
    let ur = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/robots/ur5e.json"))
        .expect("ur5e");
    let err = start(&[("mine.json", &ur)]);
    assert!(
        err.contains("a robot with id 'ur5e' is already loaded"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_postgresql_password_given_as_a_parameter_never_shows() {
    // Nothing listens on port 1: the start fails, naming the store.
    let out = Command::new(env!("CARGO_BIN_EXE_basplan"))
        .args([
            "serve",
            "--bind",
            "127.0.0.1:0",
            "--store",
            "postgres://planner@127.0.0.1:1/plans?password=hunter2&connect_timeout=2",
        ])
        .output()
        .expect("run");
    assert!(!out.status.success());
    let text = String::from_utf8_lossy(&out.stderr);
    assert!(text.contains("password=***"), "{text}");
    assert!(!text.contains("hunter2"), "{text}");
    // The cause beneath the driver's own words.
    assert!(text.contains("os error"), "{text}");
}
