//! A `201` the robot can run: accepted plans whose motion reaches its end within every
//! limit (read to the end by the independent motion oracle), plans marked not
//! executable and refused before their first setpoint, and requests that can never work
//! refused up front, over HTTP and the command line.

use crate::motion::ndjson_setpoints;
use crate::support::api::{client, invalid, post, problem};
use crate::support::motion_oracle::assert_motion;
use crate::support::oracle;
use crate::support::requests::{example, panda_off_the_path};
use crate::support::server::{Server, config};
use crate::support::stream_client::store;
use reqwest::StatusCode;
use serde_json::{Value, json};
use std::process::Command;

/// The paper's KUKA circle, repeated every 30 s for `duration` s, solved by DLS under
/// the default rest-to-rest law: A3 and A1 reach their limits and stay there.
fn long_circle(duration: f64) -> Value {
    let mut req = example("paper-case2-iiwa7.json");
    req["duration"] = json!(duration);
    req["path"]["period"] = json!(30.0);
    req["solver"] = json!({"algorithm": "dls"});
    req.as_object_mut().expect("object").remove("timing");
    req
}

/// The paper's KUKA case (constant law) with `solver`.
fn paper_case(solver: Value) -> Value {
    let mut req = example("paper-case2-iiwa7.json");
    req["solver"] = solver;
    req
}

/// The paper's KUKA circle in 1 s instead of 30 (0.63 m/s), under its constant law: the
/// samples start at full path speed, which the arm, starting from rest, can follow only
/// centimetres behind.
fn too_fast_to_follow() -> Value {
    let mut req = paper_case(json!({"algorithm": "dls"}));
    req["duration"] = json!(1.0);
    req
}

/// Streams the stored plan `id` at `interval` to its `end`, and checks it.
fn stream_to_end(server: &Server, req: &Value, id: &str, interval: f64) {
    let path = format!("/v1/plans/{id}/stream?pace=asap&interval={interval}&batch=1000");
    let (_, setpoints) = ndjson_setpoints(server, "GET", &path, None);
    let arm = oracle::built_in(req["robot"].as_str().expect("robot id"));
    let checked = assert_motion(req, &arm, &setpoints);
    assert!(
        checked.velocity_ratio <= 1.0 + 1e-9,
        "{interval} s: {checked:?}"
    );
}

#[test]
fn circles_that_sit_on_joint_limits_stream_to_their_end() {
    let server = Server::start(config());
    for duration in [300.0, 390.0] {
        let req = long_circle(duration);
        let plan = store(server.addr, &req);
        assert_eq!(plan["summary"]["executable"], true, "{}", plan["summary"]);
        let id = plan["id"].as_str().expect("id");
        stream_to_end(&server, &req, id, 0.004);
        if duration < 350.0 {
            // Longer than a WebSocket's window of unacknowledged setpoints, over NDJSON.
            stream_to_end(&server, &req, id, 0.001);
        }
        let url = server.url(&format!("/v1/plans/{id}/joint_trajectory?interval=0.004"));
        let resp = client().get(url).send().expect("joint_trajectory");
        assert_eq!(resp.status(), StatusCode::OK, "{duration} s");
    }
}

#[test]
fn a_constant_law_plan_at_a_joint_limit_moves_to_its_end_without_freezing() {
    // PSO scatters A7 (the flange, which does not move the tip) up to its limit: the
    // motion must brake before the limit and go on, its velocities those of its
    // positions, at 4 ms and 1 ms.
    let server = Server::start(config());
    let req = paper_case(json!({"algorithm": "pso", "seed": 1}));
    let plan = store(server.addr, &req);
    let summary = &plan["summary"];
    assert_eq!(summary["executable"], true, "{summary}");
    assert!(summary["not_executable"].is_null(), "{summary}");
    let id = plan["id"].as_str().expect("id");
    for interval in [0.004, 0.001] {
        stream_to_end(&server, &req, id, interval);
    }
}

#[test]
fn a_plan_that_cannot_be_run_is_answered_and_refused_before_its_first_setpoint() {
    let server = Server::start(config());
    let plan = store(server.addr, &too_fast_to_follow());
    let summary = &plan["summary"];
    assert_eq!(summary["executable"], false, "{summary}");
    let why = &summary["not_executable"];
    assert!(why["t"].as_f64().is_some(), "{summary}");
    assert!(
        why["reason"]
            .as_str()
            .is_some_and(|r| r.contains("from the path")),
        "{summary}"
    );
    assert!(
        plan["warnings"]
            .as_array()
            .expect("warnings")
            .iter()
            .any(|w| w.as_str().is_some_and(|w| w.contains("not executable"))),
        "{}",
        plan["warnings"]
    );
    let id = plan["id"].as_str().expect("id");
    for path in [
        format!("/v1/plans/{id}/stream"),
        format!("/v1/plans/{id}/joint_trajectory"),
    ] {
        let resp = client().get(server.url(&path)).send().expect("GET");
        let p = problem(resp, StatusCode::CONFLICT);
        assert_eq!(p["type"], "/problems/not-executable", "{path}: {p}");
    }
    // The same plan read back from the store keeps its verdict.
    let back = client()
        .get(server.url(&format!("/v1/plans/{id}?fields=summary")))
        .send()
        .expect("GET plan")
        .json::<Value>()
        .expect("JSON");
    assert_eq!(back["summary"]["not_executable"], *why);
}

#[test]
fn a_path_out_of_reach_is_refused_with_its_first_point_and_distance() {
    let server = Server::start(config());
    // Millimetres for metres.
    let mut req = example("paper-case2-iiwa7.json");
    req["path"]["center"] = json!([300, 300, 1000]);
    req["path"]["diameter"] = json!(200);
    invalid(&server, &req, "/path", "m beyond");
    invalid(&server, &req, "/path", "t = 0 s");
}

#[test]
fn a_rest_to_rest_start_off_the_path_is_refused() {
    let server = Server::start(config());
    let mut req = panda_off_the_path();
    invalid(
        &server,
        &req,
        "/initial_joints",
        "from the path's first point",
    );
    // The paper's law may converge onto the path.
    req["timing"] = json!({"law": "constant"});
    assert_eq!(post(&server, &req).status(), StatusCode::CREATED);
}

#[test]
fn values_that_look_like_a_slip_of_units_are_answered_with_a_warning() {
    let server = Server::start(config());
    let mut req = example("paper-case2-iiwa7.json");
    req["sample_interval"] = json!(2.0);
    req["duration"] = json!(300.0);
    req["path"]["period"] = json!(300.0);
    let plan = store(server.addr, &req);
    let warned = |list: &Value, words: &str| {
        list.as_array()
            .expect("warnings")
            .iter()
            .any(|w| w.as_str().is_some_and(|w| w.contains(words)))
    };
    assert!(
        warned(&plan["warnings"], "sample_interval is 2 s"),
        "{}",
        plan["warnings"]
    );
    let id = plan["id"].as_str().expect("id");
    let path = format!("/v1/plans/{id}/stream?pace=asap&interval=4");
    let (header, _) = ndjson_setpoints(&server, "GET", &path, None);
    assert!(warned(&header["warnings"], "interval is 4 s"), "{header}");
}

#[test]
fn strict_turns_a_plan_with_a_warning_into_a_422_that_lists_why() {
    let server = Server::start(config());
    let url = |q: &str| server.url(&format!("/v1/plans{q}"));
    let send = |q: &str, req: &Value| {
        client()
            .post(url(q))
            .header("Content-Type", "application/json")
            .body(req.to_string())
            .send()
            .expect("POST")
    };
    let p = problem(
        send("?strict=true", &too_fast_to_follow()),
        StatusCode::UNPROCESSABLE_ENTITY,
    );
    let errors = p["errors"].as_array().expect("errors");
    assert!(
        errors.iter().any(|e| e["pointer"] == "/query/strict"
            && e["message"]
                .as_str()
                .is_some_and(|m| m.contains("not executable"))),
        "{p}"
    );
    // Nothing was stored.
    let list: Value = client()
        .get(url(""))
        .send()
        .expect("list")
        .json()
        .expect("JSON");
    assert_eq!(list.as_array().map(Vec::len), Some(0), "{list}");
    // A clean plan passes.
    let clean = send("?strict=true", &example("iiwa7-line.json"));
    assert_eq!(clean.status(), StatusCode::CREATED);
}

/// Runs the binary with `args` and a request file holding `req`.
fn plan_cli(req: &Value, args: &[&str]) -> std::process::Output {
    let dir = std::env::temp_dir().join(format!("basplan-trust-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let file = dir.join(format!("{}.json", args.join("_").replace(['-', ' '], "")));
    std::fs::write(&file, req.to_string()).expect("write");
    let out = Command::new(env!("CARGO_BIN_EXE_basplan"))
        .arg("plan")
        .arg(&file)
        .args(args)
        .output()
        .expect("run basplan");
    let _ = std::fs::remove_file(&file);
    out
}

#[test]
fn the_command_line_exits_3_for_a_plan_a_robot_cannot_run() {
    let out = plan_cli(&too_fast_to_follow(), &["--summary"]);
    assert_eq!(out.status.code(), Some(3), "{out:?}");
    let summary: Value = serde_json::from_slice(&out.stdout).expect("the summary is written");
    assert_eq!(summary["executable"], false);
    assert!(String::from_utf8_lossy(&out.stderr).contains("not executable"));

    let out = plan_cli(&too_fast_to_follow(), &["--format", "joint-trajectory"]);
    assert_eq!(out.status.code(), Some(3), "{out:?}");
    assert!(
        out.stdout.is_empty(),
        "no trajectory of a plan that is not executable"
    );

    let out = plan_cli(&too_fast_to_follow(), &["--strict"]);
    assert_eq!(out.status.code(), Some(3), "{out:?}");
    assert!(out.stdout.is_empty(), "strict writes nothing");
    assert!(String::from_utf8_lossy(&out.stderr).contains("--strict"));

    let out = plan_cli(&example("iiwa7-line.json"), &["--strict", "--summary"]);
    assert_eq!(out.status.code(), Some(0), "{out:?}");
}

#[test]
fn pose_tasks_plan_without_flagged_samples_at_4ms() {
    // The tool's orientation held along a line and circles at a gateway's 4 ms, for the
    // iiwa 7, the Panda and the UR5e, by BAS and by DLS, as at 10–20 ms.
    let mut cases = Vec::new();
    for name in [
        "iiwa7-line-4ms.json",
        "ur5e-circle-4ms.json",
        "panda-circle.json",
    ] {
        let mut req = example(name);
        req["sample_interval"] = json!(0.004);
        req["path"]["orientation"] = json!({"type": "hold"});
        cases.push(req);
    }
    for req in cases {
        for algorithm in ["bas", "dls"] {
            let mut r = req.clone();
            r["solver"] = json!({"algorithm": algorithm, "seed": 1});
            let (traj, checked) = crate::support::requests::checked_run(&r);
            let s = traj.summary();
            assert_eq!(
                s.flagged_samples, 0,
                "{} {algorithm}: {checked:?}",
                r["robot"]
            );
            assert!(traj.execution().executable, "{} {algorithm}", r["robot"]);
        }
    }
}
