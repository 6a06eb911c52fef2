//! Robot descriptions end to end over HTTP: every built-in robot plans a small circle; a
//! URDF robot, inline in the request, plans with prismatic and continuous joints in every
//! solver; and every URDF problem is a 422 that names it.

use crate::support::api::{client, get_json, invalid, post};
use crate::support::oracle::{self, Arm};
use crate::support::requests::{BUILT_IN_IDS, data, library, small_circle};
use crate::support::server::{Server, config};
use reqwest::StatusCode;
use serde_json::{Value, json};

/// POSTs a plan that must succeed, checks the served plan with the oracle, and holds
/// the oracle's own error to 1e-4 m.
fn plans(server: &Server, req: &Value) -> Value {
    let resp = post(server, req);
    assert_eq!(
        resp.status(),
        StatusCode::CREATED,
        "{}",
        resp.text().unwrap_or_default()
    );
    let plan: Value = resp.json().expect("plan JSON");
    let checked = oracle::assert_plan(req, &plan);
    assert_eq!(checked.samples, 201);
    assert!(checked.max_error < 1e-4, "{checked:?}");
    assert_eq!(plan["summary"]["flagged_samples"], 0, "{}", plan["summary"]);
    plan
}

#[test]
fn every_built_in_robot_plans_a_small_circle() {
    let server = Server::start(config());
    let robots = get_json(&server, "/v1/robots");
    let ids: Vec<&str> = robots
        .as_array()
        .expect("list")
        .iter()
        .map(|r| r["id"].as_str().expect("id"))
        .collect();
    assert_eq!(ids, BUILT_IN_IDS);
    let lib = library();
    for id in ids {
        let robot = lib.get(id).expect("robot");
        let start = robot.chain().position(robot.home());
        let (a, b) = if id == "five-link-planar" {
            ([1.0, 0.0, 0.0], [0.0, 1.0, 0.0])
        } else {
            ([0.0, 1.0, 0.0], [0.0, 0.0, 1.0])
        };
        let plan = plans(&server, &small_circle(json!(id), start, a, b));
        assert_eq!(plan["robot"], id);
    }
}

/// The SCARA-on-a-lift of `tests/data/scara-lift.urdf`, inline, from a bent start.
fn scara(solver: &str) -> Value {
    let robot = json!({"urdf": data("scara-lift.urdf")});
    let start = [0.05, 0.4, -0.8, 0.3];
    let p = Arm::of(&robot).position(&start);
    let mut req = small_circle(robot, p, [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]);
    req["initial_joints"] = json!(start);
    req["solver"] = json!({"algorithm": solver, "seed": 5});
    req
}

#[test]
fn prismatic_and_continuous_joints_plan_in_every_solver() {
    let server = Server::start(config());
    for solver in ["bas", "dls", "ga", "pso", "firefly", "qpso"] {
        let plan = plans(&server, &scara(solver));
        assert_eq!(
            plan["joint_names"],
            json!(["lift", "shoulder", "elbow", "wrist"])
        );
        assert_eq!(plan["joint_units"], json!(["m", "rad", "rad", "rad"]));
        let samples = plan["samples"].as_array().expect("samples");
        // The circle is vertical and only the lift moves along z: it must travel the
        // diameter (m), inside its box [-0.3, 0.3] m and its 0.3 m/s.
        let lift: Vec<f64> = samples
            .iter()
            .map(|s| s["joints"][0].as_f64().expect("lift"))
            .collect();
        let (lo, hi) = lift
            .iter()
            .fold((f64::MAX, f64::MIN), |(a, b), &v| (a.min(v), b.max(v)));
        assert!(
            hi - lo > 0.045 && lo >= -0.3 && hi <= 0.3,
            "{solver}: lift in [{lo}, {hi}]"
        );
        for s in samples {
            let v = s["velocities"][0].as_f64().expect("lift speed");
            assert!(v.abs() <= 0.3, "{solver}: lift at {v} m/s");
            // The URDF gives the lift 0.3 m/s, under the 0.4–0.6 profile; the continuous
            // wrist has no speed of its own, so the profile applies.
            assert_eq!(s["velocity_limit"][0], 0.3, "{solver}");
        }
    }
    // A stream of the stored plan says which joints are in metres, and checks every
    // setpoint against the lift's box in metres.
    let plan = plans(&server, &scara("bas"));
    let id = plan["id"].as_str().expect("stored");
    let text = client()
        .get(server.url(&format!("/v1/plans/{id}/stream?pace=asap&interval=0.005")))
        .header("Accept", "application/x-ndjson")
        .send()
        .and_then(|r| r.text())
        .expect("stream");
    let events: Vec<Value> = text
        .lines()
        .map(|l| serde_json::from_str(l).expect("NDJSON"))
        .collect();
    let units = &events[0]["units"];
    assert_eq!(units["joints"], "per_joint", "{units}");
    assert_eq!(units["per_joint"], json!(["m", "rad", "rad", "rad"]));
    let last = events.last().expect("events");
    assert_eq!(last["type"], "end", "{last}");
    let setpoints = events
        .iter()
        .filter(|e| e["type"] == "setpoints")
        .flat_map(|e| e["setpoints"].as_array().cloned().unwrap_or_default());
    let mut count = 0;
    let mut t_last = 0.0;
    for sp in setpoints {
        let lift = sp["joints"][0].as_f64().expect("lift");
        assert!((-0.3..=0.3).contains(&lift), "{sp}");
        t_last = sp["t"].as_f64().expect("t");
        count += 1;
    }
    // Every 5 ms from 0 until the motion is at rest (the plan's 4 s and its stop), then
    // the final setpoint in `end`.
    let header = &events[0];
    assert_eq!(count + 1, header["setpoints"].as_u64().expect("count"));
    let rest_from = header["rest_from"].as_f64().expect("rest_from");
    assert!(
        rest_from > 4.0 && (t_last - rest_from).abs() < 1e-9,
        "{header}"
    );
    let robots = get_json(&server, "/v1/robots");
    assert!(
        robots
            .as_array()
            .is_some_and(|r| r.len() == BUILT_IN_IDS.len()),
        "inline robots are not stored"
    );
}

/// The iiwa 7 as inline URDF and as its DH built-in: both plans check out against the
/// oracle (each reported position is the oracle's forward kinematics of its joints, to
/// 1e-9 m; each step within its limits), so a kinematics mismatch of either form fails.
/// The two do not take bit-identical joints: their forward kinematics differ by ~1e-16
/// m, enough to tip some of BAS's comparisons of the two antennae.
#[test]
fn an_inline_urdf_plans_like_the_dh_built_in() {
    let server = Server::start(config());
    let lib = library();
    let robot = lib.get("kuka-iiwa7-r800").expect("robot");
    let start = robot.chain().position(robot.home());
    let urdf = json!({"urdf": data("kuka-iiwa7-r800.urdf")});
    let mut req = small_circle(urdf, start, [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]);
    // A URDF has no home pose (the import starts at the zero pose unless told): start
    // where the built-in does.
    req["initial_joints"] = json!(robot.home());
    let by_urdf = plans(&server, &req);
    let by_id_request = small_circle(
        json!("kuka-iiwa7-r800"),
        start,
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
    );
    let by_id = plans(&server, &by_id_request);
    assert_eq!(by_urdf["robot"], "iiwa7");
    assert_eq!(by_urdf["joint_names"], by_id["joint_names"]);
    assert_eq!(by_urdf["samples"].as_array().map(Vec::len), Some(201));
    assert_eq!(by_id["samples"].as_array().map(Vec::len), Some(201));
}

#[test]
fn every_urdf_problem_is_a_422_naming_it() {
    let server = Server::start(config());
    let good = data("scara-lift.urdf");
    let with = |urdf: String, extra: Value| {
        let mut req = scara("bas");
        req["robot"] = json!({"urdf": urdf});
        for (k, v) in extra.as_object().into_iter().flatten() {
            req["robot"][k] = v.clone();
        }
        req
    };
    let wrist = r#"<joint name="wrist" type="continuous">"#;
    let cases: Vec<(Value, &str, &str)> = vec![
        (
            with(good.replace(r#"<parent link="upper"/>"#, r#"<parent link="upper">"#), json!({})),
            "/robot/urdf",
            "malformed XML at line 20, column 10: Unexpected closing tag: joint != parent",
        ),
        (
            with(good.replace(wrist, &format!(r#"{wrist}<mimic joint="elbow" multiplier="-1"/>"#)), json!({})),
            "/robot/urdf",
            "joint 'wrist' (line 21) mimics 'elbow'",
        ),
        (
            with(good.replace(wrist, r#"<joint name="wrist" type="floating">"#), json!({})),
            "/robot/urdf",
            "joint 'wrist' (line 21) is floating",
        ),
        (
            with(good.replace(wrist, r#"<joint name="wrist" type="planar">"#), json!({})),
            "/robot/urdf",
            "joint 'wrist' (line 21) is planar",
        ),
        (
            with(
                good.replace("</robot>", r#"<link name="camera"/><joint name="cam" type="fixed"><parent link="upper"/><child link="camera"/></joint></robot>"#),
                json!({}),
            ),
            "/robot/tip_link",
            "2 leaf links (tool, camera)",
        ),
        (with(good.clone(), json!({"tip_link": "gripper"})), "/robot/tip_link", "no link 'gripper'"),
        (
            with(good.clone(), json!({"base_link": "fore", "tip_link": "upper"})),
            "/robot/base_link",
            "'fore' is not an ancestor of the tip link 'upper'",
        ),
        (with(good.clone(), json!({"tip_link": "carriage", "base_link": "carriage"})), "/robot/tip_link", "no moving joint"),
        (with(good.clone(), json!({"tip_offset": [0.0, "x", 0.0]})), "/robot/tip_offset/1", "must be a number"),
        (with(good.clone(), json!({"tip_offset": [0.0, 1e3, 0.0]})), "/robot/tip_offset/1", "within [-100, 100]"),
        (with(good.clone(), json!({"tip": "tool"})), "/robot/tip", "unknown field `tip`"),
        (
            with(good.replace(r#"<limit lower="-2.5" upper="2.5" effort="50" velocity="2.0"/>"#, ""), json!({})),
            "/robot/urdf",
            "joint 'shoulder' (line 11): needs <limit",
        ),
        (
            with(good.replace(r#"<origin xyz="0.35 0 0"/>"#, r#"<origin xyz="0.35 zero 0"/>"#), json!({})),
            "/robot/urdf",
            "urdf-rs",
        ),
        (
            with(good.replace("<link name=\"base\"/>", &format!("<link name=\"base\">{}{}</link>", "<a>".repeat(100), "</a>".repeat(100))), json!({})),
            "/robot/urdf",
            "nested deeper than 64",
        ),
        (with("<robot name=\"x\"><link name=\"only\"/></robot>".into(), json!({})), "/robot/tip_link", "no moving joint"),
        (with("<html/>".into(), json!({})), "/robot/urdf", "root element must be <robot>"),
    ];
    for (req, pointer, words) in &cases {
        invalid(&server, req, pointer, words);
    }
    // A mimic joint off the chain (a gripper finger) is fine.
    let finger = good.replace(
        "</robot>",
        r#"<link name="finger"/><joint name="finger" type="prismatic"><parent link="hand"/><child link="finger"/><limit lower="0" upper="0.04" velocity="0.1"/><mimic joint="wrist"/></joint></robot>"#,
    );
    let req = with(finger, json!({"tip_link": "tool"}));
    assert_eq!(post(&server, &req).status(), StatusCode::CREATED);
}

#[test]
fn a_urdf_robot_streams_as_it_plans() {
    let server = Server::start(config());
    let resp = client()
        .post(server.url("/v1/streams?pace=asap"))
        .header("Accept", "application/x-ndjson")
        .json(&scara("bas"))
        .send()
        .expect("POST /v1/streams");
    assert_eq!(resp.status(), StatusCode::CREATED);
    let text = resp.text().expect("stream");
    let events: Vec<Value> = text
        .lines()
        .map(|l| serde_json::from_str(l).expect("NDJSON"))
        .collect();
    assert_eq!(events[0]["robot"], "scara-lift");
    assert_eq!(
        events[0]["units"]["per_joint"],
        json!(["m", "rad", "rad", "rad"])
    );
    let end = events.last().expect("events");
    assert_eq!(end["type"], "end", "{end}");
    assert_eq!(end["setpoint"]["velocities"], json!([0.0, 0.0, 0.0, 0.0]));
}
