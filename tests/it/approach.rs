//! The approach: a start off the path brought onto it by a rest-to-rest move prepended
//! to the plan, read to its end by the independent motion oracle (limits over the move,
//! the path after it), and durations that cannot be kept refused with the shortest.

use crate::motion::ndjson_setpoints;
use crate::support::api::{client, invalid};
use crate::support::motion_oracle::assert_motion;
use crate::support::oracle::{self, floats};
use crate::support::requests::{self, example};
use crate::support::server::{Server, config};
use crate::support::stream_client::store;
use reqwest::StatusCode;
use serde_json::{Value, json};

/// [`panda_off_the_path`] with an approach.
fn panda_off_the_path() -> Value {
    let mut req = requests::panda_off_the_path();
    req["approach"] = json!({});
    req
}

/// Plans `req`, checks the approach it reports and its samples, streams the stored plan
/// at 4 ms and 1 ms through the oracle, and asks its `joint_trajectory`; returns the
/// approach's duration.
fn plan_and_run(server: &Server, req: &Value) -> f64 {
    let plan = store(server.addr, req);
    let summary = &plan["summary"];
    assert_eq!(summary["executable"], true, "{summary}");
    assert_eq!(summary["flagged_samples"], 0, "{summary}");
    let approach = &summary["approach"];
    let duration = approach["duration"].as_f64().expect("approach duration");
    let before = approach["samples"].as_u64().expect("approach samples") as usize;
    let ts = req["sample_interval"].as_f64().expect("Ts");
    assert!(
        duration > 0.0 && (duration / ts - before as f64).abs() < 1e-9,
        "{approach}"
    );
    let samples = plan["samples"].as_array().expect("samples");
    let path_samples = (req["duration"].as_f64().expect("T") / ts).round() as usize + 1;
    assert_eq!(samples.len(), before + path_samples);
    let arm = oracle::built_in(req["robot"].as_str().expect("robot"));
    let start = req
        .get("initial_joints")
        .map(floats)
        .unwrap_or_else(|| floats(&samples[0]["joints"]));
    assert_eq!(floats(&samples[0]["joints"]), start);
    // The path starts at the approach's end, on its first point.
    let first = &samples[before];
    let tip = arm.position(&floats(&first["joints"]));
    let off = (tip - oracle::target(req, 0, 0.0)).norm();
    let band = summary["error_band"].as_f64().expect("band");
    assert!(
        off <= band,
        "{off} m from the path's start at t = {}",
        first["t"]
    );
    assert!((first["t"].as_f64().expect("t") - duration).abs() < 1e-9);

    let mut checked_req = req.clone();
    checked_req["approach"] = json!({"duration": duration});
    let id = plan["id"].as_str().expect("id");
    for interval in [0.004, 0.001] {
        let path = format!("/v1/plans/{id}/stream?pace=asap&interval={interval}&batch=1000");
        let (_, setpoints) = ndjson_setpoints(server, "GET", &path, None);
        let checked = assert_motion(&checked_req, &arm, &setpoints);
        assert!(checked.velocity_ratio <= 1.0 + 1e-9, "{checked:?}");
        assert!(checked.path_deviation < 0.01, "{interval} s: {checked:?}");
    }
    let url = server.url(&format!("/v1/plans/{id}/joint_trajectory"));
    let resp = client().get(url).send().expect("joint_trajectory");
    assert_eq!(resp.status(), StatusCode::OK);
    duration
}

#[test]
fn an_approach_brings_a_start_off_the_path_onto_it_and_runs_to_the_end() {
    let server = Server::start(config());
    let chosen = plan_and_run(&server, &panda_off_the_path());
    // A longer duration is kept, rounded up to a whole number of samples.
    let mut req = panda_off_the_path();
    req["approach"] = json!({"duration": chosen + 0.51});
    let given = plan_and_run(&server, &req);
    assert!(
        given >= chosen + 0.51 && given < chosen + 0.51 + 0.02 + 1e-9,
        "{given}"
    );
}

#[test]
fn an_approach_reaches_the_path_start_pose_with_its_orientation() {
    // The iiwa from a start turned away from the circle (A1, A2 and A4 moved) to the
    // circle whose tool keeps the start's orientation, under the default rest-to-rest
    // law.
    let server = Server::start(config());
    let mut req = example("iiwa7-circle-pose.json");
    for key in ["timing", "redundancy"] {
        req.as_object_mut().expect("object").remove(key);
    }
    let mut start = floats(&req["initial_joints"]);
    for (i, turn) in [(0, 0.5), (1, 0.3), (3, 0.3)] {
        start[i] += turn;
    }
    req["initial_joints"] = json!(start);
    req["duration"] = json!(10.0);
    req["sample_interval"] = json!(0.01);
    req["approach"] = json!({});
    plan_and_run(&server, &req);
}

#[test]
fn an_approach_shorter_than_the_limits_allow_is_refused_with_the_shortest() {
    let server = Server::start(config());
    let mut req = panda_off_the_path();
    req["approach"] = json!({"duration": 0.01});
    invalid(&server, &req, "/approach/duration", "the shortest is");
    req["approach"] = json!({"duration": -1});
    invalid(&server, &req, "/approach/duration", "positive");
    req["approach"] = json!({"speed": 1});
    invalid(&server, &req, "/approach/speed", "unknown");
}
