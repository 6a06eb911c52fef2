//! Executable motion, checked as a controller would take it: every stream differentiated
//! at 1 ms by the independent motion oracle (velocity, acceleration and jerk within the
//! published limits, at rest at both ends, following the path), for every built-in
//! robot and a URDF robot with a `joint_limits.yaml`, stored and live, at Ts 0.2 s and
//! 0.004 s; the issue's five cases with their figures; random requests.

use crate::support::api::invalid;
use crate::support::motion_oracle::{MotionChecked, assert_motion};
use crate::support::oracle::{self, Arm};
use crate::support::requests::{BUILT_IN_IDS, data, example, library, small_circle};
use crate::support::server::{Server, config};
use crate::support::stream_client::{request, store};
use basplan::RobotLibrary;
use serde_json::{Value, json};

/// Every event of an NDJSON stream of `method path` (with `body`): the header and every
/// setpoint, the final one included. Asserts the stream ends with `end`.
pub(crate) fn ndjson_setpoints(
    server: &Server,
    method: &str,
    path: &str,
    body: Option<&Value>,
) -> (Value, Vec<Value>) {
    let text = body.map(Value::to_string);
    let mut resp = request(
        server.addr,
        method,
        path,
        &[("Accept", "application/x-ndjson")],
        text.as_deref(),
    );
    if resp.status != 200 && resp.status != 201 {
        let status = resp.status;
        panic!("{method} {path}: {status} {}", resp.text());
    }
    let mut header = Value::Null;
    let mut setpoints = Vec::new();
    let mut ended = false;
    while let Some((_, e, _)) = resp.event() {
        match e["type"].as_str() {
            Some("header") => header = e,
            Some("setpoints") => {
                setpoints.extend(e["setpoints"].as_array().expect("array").clone())
            }
            Some("end") => {
                setpoints.push(e["setpoint"].clone());
                ended = true;
            }
            Some("heartbeat") => {}
            _ => panic!("{method} {path}: unexpected event {e}"),
        }
    }
    assert!(ended, "{method} {path}: the stream did not end with `end`");
    (header, setpoints)
}

const EVERY_MS: &str = "pace=asap&interval=0.001&batch=500";

/// Plans `req` (POST /v1/plans) and streams the stored plan at 1 ms; returns the plan
/// and the setpoints.
fn stored(server: &Server, req: &Value) -> (Value, Vec<Value>) {
    let plan = store(server.addr, req);
    let id = plan["id"].as_str().expect("id");
    let path = format!("/v1/plans/{id}/stream?{EVERY_MS}");
    let (_, setpoints) = ndjson_setpoints(server, "GET", &path, None);
    (plan, setpoints)
}

/// Streams `req` as it plans (POST /v1/streams) at 1 ms.
fn live(server: &Server, req: &Value) -> Vec<Value> {
    ndjson_setpoints(
        server,
        "POST",
        &format!("/v1/streams?{EVERY_MS}"),
        Some(req),
    )
    .1
}

/// The plan's own claims hold what the oracle measured: its ratios are exact over
/// continuous time, so at least what 1 ms differences see.
fn claims_cover(plan: &Value, seen: &MotionChecked) {
    let s = &plan["summary"];
    let claim = |k: &str| s[k].as_f64().unwrap_or_else(|| panic!("summary lacks {k}"));
    assert!(
        claim("max_acceleration_ratio") <= 1.0 && claim("max_jerk_ratio") <= 1.0,
        "{s}"
    );
    assert!(
        seen.acceleration_ratio <= claim("max_acceleration_ratio") + 1e-6,
        "{seen:?} vs {s}"
    );
    assert!(
        seen.jerk_ratio <= claim("max_jerk_ratio") + 1e-6,
        "{seen:?} vs {s}"
    );
    // The plan measures its deviation every 1 ms, or 32 times a sample interval where
    // that is coarser: within 1% of what the 1 ms setpoints show.
    assert!(
        seen.path_deviation <= claim("path_deviation") * 1.01 + 1e-9,
        "{seen:?} vs {s}"
    );
}

/// Stored and live streams of `req` at 1 ms, both checked; they carry the same setpoints.
fn check_both(server: &Server, req: &Value, arm: &Arm) -> MotionChecked {
    let (plan, setpoints) = stored(server, req);
    let checked = assert_motion(req, arm, &setpoints);
    claims_cover(&plan, &checked);
    let streamed = live(server, req);
    assert_eq!(
        streamed, setpoints,
        "the live stream is the stored plan's motion"
    );
    checked
}

/// A request for `id`'s small circle at sample interval `ts` (2 s at 4 ms, 4 s else).
fn circle(id: &str, ts: f64) -> Value {
    let robot = library().get(id).expect("robot");
    let start = robot.chain().position(robot.home());
    let (a, b) = if id == "five-link-planar" {
        ([1.0, 0.0, 0.0], [0.0, 1.0, 0.0])
    } else {
        ([0.0, 1.0, 0.0], [0.0, 0.0, 1.0])
    };
    let mut req = small_circle(json!(id), start, a, b);
    req["sample_interval"] = json!(ts);
    if ts < 0.01 {
        req["duration"] = json!(2.0);
    }
    req
}

#[test]
fn every_built_in_robot_moves_within_its_limits_at_1ms() {
    let server = Server::start(config());
    for id in BUILT_IN_IDS {
        for ts in [0.2, 0.004] {
            let req = circle(id, ts);
            let checked = check_both(&server, &req, &oracle::built_in(id));
            // At 4 ms the samples are dense enough for the motion to stay on the path;
            // 20 samples a circle (Ts 0.2 s) leave chords of about 1e-4 m.
            let bound = if ts < 0.01 { 5e-5 } else { 5e-4 };
            assert!(
                checked.steady_path_deviation <= bound,
                "{id} Ts {ts}: {checked:?}"
            );
        }
    }
}

/// The SCARA of `tests/data/robots/`, from a bent start, on its 5 cm vertical circle.
fn scara(robot: Value, ts: f64) -> Value {
    let start = [0.05, 0.4, -0.8, 0.3];
    let p = Arm::of(&json!({"urdf": data("scara-lift.urdf")})).position(&start);
    let mut req = small_circle(robot, p, [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]);
    req["initial_joints"] = json!(start);
    req["sample_interval"] = json!(ts);
    if ts < 0.01 {
        req["duration"] = json!(2.0);
        // At 4 ms the lift's jerk bound lets a sample move it a few tenths of a micrometre
        // from its prediction: DLS's steps keep to that, BAS's random draws do not find
        // the path inside it (their samples are flagged and the plan not executable).
        req["solver"] = json!({"algorithm": "dls"});
    }
    req
}

/// `tests/data/robots/scara-lift.joint_limits.yaml` as JSON.
fn scara_limits() -> Value {
    serde_yaml_ng::from_str::<Value>(&data("robots/scara-lift.joint_limits.yaml"))
        .expect("yaml")["joint_limits"]
        .clone()
}

#[test]
fn a_urdf_robot_with_joint_limits_moves_within_them() {
    let dir = format!("{}/tests/data/robots", env!("CARGO_MANIFEST_DIR"));
    let robots = RobotLibrary::built_in()
        .and_then(|l| l.with_dir(std::path::Path::new(&dir)))
        .expect("robots dir");
    let server = Server::start_with(config(), robots);
    let limits = scara_limits();
    let mut arm = Arm::of(&json!({"urdf": data("robots/scara-lift.urdf")}));
    arm.apply_joint_limits(&limits);

    // /v1/robots shows the file's limits, and the defaults with a warning where the
    // file gives none.
    let info: Value = serde_json::from_str(
        &request(server.addr, "GET", "/v1/robots/scara-lift", &[], None).text(),
    )
    .expect("robot");
    for (joint, l) in info["joints"]
        .as_array()
        .expect("joints")
        .iter()
        .zip(&arm.limits)
    {
        assert_eq!(
            joint["max_acceleration"].as_f64(),
            Some(l.max_acceleration),
            "{joint}"
        );
        assert_eq!(joint["max_jerk"].as_f64(), Some(l.max_jerk), "{joint}");
    }
    let warnings = info["warnings"].to_string();
    assert!(
        warnings.contains("wrist") && !warnings.contains("lift"),
        "{warnings}"
    );

    for ts in [0.2, 0.004] {
        // From the robots folder, with the YAML beside the URDF...
        let req = scara(json!("scara-lift"), ts);
        check_both(&server, &req, &arm);
        // ...and inline, the same map in the robot object.
        let inline = json!({"urdf": data("robots/scara-lift.urdf"), "joint_limits": limits});
        let req = scara(inline.clone(), ts);
        check_both(&server, &req, &Arm::of(&inline));
    }
}

#[test]
fn a_joint_limits_entry_that_names_no_joint_is_refused() {
    let server = Server::start(config());
    let mut limits = scara_limits();
    let entry = limits["lift"].clone();
    limits["lfit"] = entry;
    let robot = json!({"urdf": data("robots/scara-lift.urdf"), "joint_limits": limits});
    invalid(
        &server,
        &scara(robot, 0.2),
        "/robot/joint_limits/lfit",
        "names no joint",
    );
}

/// The points of a JointTrajectory as setpoints (`seq`, `t`, `joints`, `velocities`,
/// `accelerations`), for the motion oracle.
fn points_as_setpoints(message: &Value) -> Vec<Value> {
    let points = message["points"].as_array().expect("points");
    points
        .iter()
        .enumerate()
        .map(|(seq, p)| {
            let time = &p["time_from_start"];
            let ns = time["sec"].as_u64().expect("sec") * 1_000_000_000 + time["nanosec"].as_u64().expect("nanosec");
            assert!(time["nanosec"].as_u64().expect("nanosec") < 1_000_000_000);
            assert_eq!(p["effort"], json!([]));
            json!({
                "seq": seq, "t": ns as f64 * 1e-9,
                "joints": p["positions"], "velocities": p["velocities"], "accelerations": p["accelerations"],
            })
        })
        .collect()
}

#[test]
fn a_plan_is_a_ros_joint_trajectory_that_starts_and_ends_at_rest() {
    let server = Server::start(config());
    let req = circle("franka-panda", 0.02);
    let (plan, streamed) = stored(&server, &req);
    let id = plan["id"].as_str().expect("id");
    let get = |query: &str| {
        let resp = request(
            server.addr,
            "GET",
            &format!("/v1/plans/{id}/joint_trajectory{query}"),
            &[],
            None,
        );
        (
            resp.status,
            resp.header("content-type").map(str::to_owned),
            resp.text(),
        )
    };
    // At 1 ms: the stream's setpoints, as ROS points, within every limit.
    let (status, content_type, text) = get("?interval=0.001");
    assert_eq!(
        (status, content_type.as_deref()),
        (200, Some("application/json")),
        "{text}"
    );
    let message: Value = serde_json::from_str(&text).expect("JSON");
    assert_eq!(
        message["header"],
        json!({"stamp": {"sec": 0, "nanosec": 0}, "frame_id": ""})
    );
    assert_eq!(message["joint_names"], plan["joint_names"]);
    let points = points_as_setpoints(&message);
    assert_motion(&req, &oracle::built_in("franka-panda"), &points);
    assert_eq!(points.len(), streamed.len());
    for (p, s) in points.iter().zip(&streamed) {
        assert_eq!(
            (&p["joints"], &p["velocities"]),
            (&s["joints"], &s["velocities"])
        );
        assert!((p["t"].as_f64().expect("t") - s["t"].as_f64().expect("t")).abs() < 1e-9);
    }
    // By default at the plan's own sample interval.
    let (status, _, text) = get("");
    assert_eq!(status, 200);
    let message: Value = serde_json::from_str(&text).expect("JSON");
    let first = &message["points"].as_array().expect("points")[1];
    assert_eq!(
        first["time_from_start"],
        json!({"sec": 0, "nanosec": 20_000_000})
    );
    // Bad queries name the parameter; a plan that is not there is a 404.
    for (query, pointer) in [
        ("?interval=0.0001", "/query/interval"),
        ("?hz=100", "/query"),
    ] {
        let (status, content_type, text) = get(query);
        assert_eq!(
            (status, content_type.as_deref()),
            (422, Some("application/problem+json")),
            "{query}"
        );
        assert!(text.contains(pointer), "{query}: {text}");
    }
    let missing = request(
        server.addr,
        "GET",
        "/v1/plans/0123/joint_trajectory",
        &[],
        None,
    );
    assert_eq!(missing.status, 404);
}

#[test]
fn the_command_line_writes_the_same_joint_trajectory() {
    let file = format!(
        "{}/examples/paper-case2-iiwa7.json",
        env!("CARGO_MANIFEST_DIR")
    );
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_basplan"))
        .args([
            "plan",
            &file,
            "--format",
            "joint-trajectory",
            "--interval",
            "0.01",
        ])
        .output()
        .expect("binary runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let message: Value = serde_json::from_slice(&out.stdout).expect("JSON");
    let req: Value =
        serde_json::from_str(&std::fs::read_to_string(&file).expect("example")).expect("JSON");
    let checked = assert_motion(
        &req,
        &oracle::built_in("kuka-iiwa7-r800"),
        &points_as_setpoints(&message),
    );
    assert!(
        checked.setpoints > 3000,
        "30 s at 10 ms and the stop: {checked:?}"
    );
    // --interval belongs to the joint trajectory.
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_basplan"))
        .args(["plan", &file, "--interval", "0.01"])
        .output()
        .expect("binary runs");
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("--interval"));
}

/// The issue's cases (its table's four and a UR5e at 4 ms), each streamed stored and live
/// at 1 ms: acceleration and jerk within the limits (which are no higher than the
/// published ones: `robots::`), at rest at both ends, and the end effector within 5e-5 m
/// of the path in steady state by the oracle's kinematics. Prints what it measured
/// (`cargo test --release --test it motion::the_issue_cases -- --nocapture`).
#[test]
fn the_issue_cases_are_executable_and_follow_the_path() {
    let server = Server::start(config());
    println!(
        "| case | Ts (s) | max acceleration / limit | max jerk / limit | steady-state path deviation (m) | path deviation (m) |"
    );
    println!("|---|---|---|---|---|---|");
    for file in [
        "paper-case2-iiwa7.json",
        "iiwa7-line.json",
        "panda-circle.json",
        "iiwa7-line-4ms.json",
        "ur5e-circle-4ms.json",
    ] {
        let req = example(file);
        let id = req["robot"].as_str().expect("built-in id");
        let checked = check_both(&server, &req, &oracle::built_in(id));
        println!(
            "| `{file}` | {} | {:.3} | {:.3} | {:.2e} | {:.2e} |",
            req["sample_interval"],
            checked.acceleration_ratio,
            checked.jerk_ratio,
            checked.steady_path_deviation,
            checked.path_deviation
        );
        assert!(
            checked.acceleration_ratio <= 1.0 && checked.jerk_ratio <= 1.0,
            "{file}: {checked:?}"
        );
        assert!(checked.steady_path_deviation <= 5e-5, "{file}: {checked:?}");
    }
}

/// Setpoints of a plan at `interval`, as a stream would send them (through the library).
fn library_setpoints(traj: &basplan::Trajectory, interval: f64) -> Vec<Value> {
    use basplan::setpoints::{Cursor, Grid, Guard};
    let spec = traj.motion();
    let mut cursor = Cursor::new(
        Grid::new(spec, interval),
        Guard::new(spec.clone(), traj.joint_names()),
        None,
    );
    let mut out = Vec::new();
    while !cursor.is_done() {
        let sp = cursor
            .advance(traj)
            .expect("every setpoint passes the last check");
        out.push(serde_json::to_value(sp).expect("JSON"));
    }
    out
}

/// One random case of the test below: `robot`'s small circle of `diameter` at `ts`, under
/// the constant law or rest to rest with `ramp`, the velocity limit `h + w_frac·min(h,
/// 0.4)·sin(ωt)`, the acceleration and jerk limits scaled; returns the jerk ratio the
/// oracle saw at 1 ms, having checked every limit and both ends at rest.
#[allow(clippy::too_many_arguments)]
fn random_plan(
    robot: usize,
    ts: f64,
    diameter: f64,
    timing: Value,
    (h, w_frac, omega): (f64, f64, f64),
    (a_scale, j_scale): (f64, f64),
    seed: u64,
) -> f64 {
    let id = BUILT_IN_IDS[robot];
    let mut req = circle(id, ts);
    req["path"]["diameter"] = json!(diameter);
    let center = &req["path"]["center"];
    let a = &req["path"]["a"];
    let shift: Vec<f64> = (0..3)
        .map(|i| {
            center[i].as_f64().expect("c") + a[i].as_f64().expect("a") * (0.025 - diameter / 2.0)
        })
        .collect();
    req["path"]["center"] = json!(shift);
    req["duration"] = json!(2.0);
    req["timing"] = timing;
    // |w| ≤ 0.2 rad/s and ω ≤ 1: the limit changes slower than the samples' share of
    // the slowest joint's scaled acceleration (UR5e: 0.5 · 0.3 · 5 rad/s²).
    req["velocity_limit"] = json!({"h": h, "w": w_frac * h.min(0.4), "omega": omega});
    req["acceleration_limit"] = json!({"scale": a_scale});
    req["jerk_limit"] = json!({"scale": j_scale});
    req["solver"] = json!({"seed": seed});
    let traj = crate::support::requests::run(&req);
    let setpoints = library_setpoints(&traj, 0.001);
    assert_motion(&req, &oracle::built_in(id), &setpoints).jerk_ratio
}

/// Found by the random test: a UR5e circle it cannot follow (485 of 501 samples outside
/// the band) ends with its joints still moving and braking at the acceleration limit,
/// one of them all but at rest; Ruckig's synchronised stop gave that joint a jerk 13%
/// over its limit, so the plan's stream would have stopped short of rest. The stop now
/// brings each joint to rest on its own.
#[test]
fn a_stop_from_a_braking_joint_keeps_the_jerk_limit() {
    let jerk = random_plan(
        4,
        0.004,
        0.059_498_901_704_394_036,
        json!({"law": "rest_to_rest", "ramp": 0.137_055_079_185_079_67}),
        (0.725_730_247_013_823_9, 0.0, 0.0),
        (0.840_743_480_845_675_3, 0.614_027_926_808_984_1),
        7_144_439_945_870_527_624,
    );
    assert!(jerk <= 1.0 + 1e-6, "jerk ratio {jerk}");
}

/// Found by the random test (with random seeds it drew them in about half the runs, on
/// the build before this one too): a UR5e circle at 4 ms that it cannot follow (over 480
/// of 501 samples outside the band), under a falling velocity limit and a low jerk
/// limit. The samples move at the limit while the motion lags them, and one 1 ms
/// setpoint moved 1e-4 (relative) further than the limits in force allow, and the last
/// check stopped the stream there, short of rest. A piece's velocity limit did not look
/// far enough ahead: a joint whose jerk limit needs several steps to build the limit's
/// rate of fall must aim below the limits of those steps (`MotionSpec::lookahead`).
#[test]
fn a_lagging_motion_under_a_falling_limit_keeps_the_velocity_limit() {
    for (diameter, ramp, (h, w_frac, omega), scales, seed) in [
        (
            0.076_988_603_779_683_39,
            0.356_168_188_501_915_45,
            (
                0.433_480_682_396_915_1,
                -0.335_078_032_077_683_55,
                0.870_145_470_325_773_2,
            ),
            (0.904_198_499_111_064_9, 0.384_662_778_496_430_05),
            6_011_021_260_979_192_952,
        ),
        (
            0.02,
            0.110_835_840_191_725_33,
            (
                0.301_774_702_654_793,
                -0.257_762_525_569_196_04,
                0.283_908_775_749_144_36,
            ),
            (0.958_222_376_237_589_9, 0.3),
            304_594_152_790_821,
        ),
    ] {
        let timing = json!({"law": "rest_to_rest", "ramp": ramp});
        let jerk = random_plan(4, 0.004, diameter, timing, (h, w_frac, omega), scales, seed);
        assert!(jerk <= 1.0 + 1e-6, "jerk ratio {jerk}");
    }
}

proptest::proptest! {
    // A fixed generator seed, so that CI runs the same cases every time. With random
    // seeds this test found the fault above in about half the runs of 24 cases; since
    // the fix, 3,400 random cases have passed.
    #![proptest_config(proptest::prelude::ProptestConfig {
        rng_seed: proptest::test_runner::RngSeed::Fixed(20_261_218),
        ..proptest::prelude::ProptestConfig::with_cases(24)
    })]

    /// Random robots, circles, sample intervals, time laws, velocity profiles and limit
    /// scales: the setpoints at 1 ms keep every limit and start and end at rest.
    #[test]
    fn random_plans_move_within_their_limits_at_1ms(
        robot in 0..5usize,
        ts in proptest::sample::select(vec![0.004, 0.01, 0.02, 0.05, 0.2]),
        diameter in 0.02..0.1f64,
        constant in proptest::bool::ANY,
        ramp in 0.1..0.5f64,
        h in 0.3..1.5f64,
        w_frac in -0.5..0.5f64,
        omega in 0.0..1.0f64,
        a_scale in 0.3..=1.0f64,
        j_scale in 0.3..=1.0f64,
        seed in proptest::prelude::any::<u64>(),
    ) {
        let timing = if constant { json!({"law": "constant"}) } else { json!({"law": "rest_to_rest", "ramp": ramp}) };
        let jerk = random_plan(robot, ts, diameter, timing, (h, w_frac, omega), (a_scale, j_scale), seed);
        proptest::prop_assert!(jerk <= 1.0 + 1e-6);
    }
}
