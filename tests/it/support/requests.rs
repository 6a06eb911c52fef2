//! Requests and plans through the library: the example files, a task from a request, a
//! plan and its JSON body as the service would serve it.

use basplan::{Limits, PlanRequest, RobotLibrary, Task, Trajectory};
use nalgebra::Vector3;
use serde_json::{Value, json};
use std::sync::atomic::AtomicBool;

/// The built-in robots' ids, in library order.
pub const BUILT_IN_IDS: [&str; 5] = [
    "five-link-planar",
    "kuka-iiwa7-r800",
    "kuka-iiwa14-r820",
    "franka-panda",
    "ur5e",
];

pub fn library() -> RobotLibrary {
    RobotLibrary::built_in().expect("built-in robots load")
}

/// An example request from `examples/`.
pub fn example(name: &str) -> Value {
    let path = format!("{}/examples/{name}", env!("CARGO_MANIFEST_DIR"));
    serde_json::from_str(&std::fs::read_to_string(path).expect("example exists"))
        .expect("example is JSON")
}

/// A file of `tests/data/`.
pub fn data(file: &str) -> String {
    std::fs::read_to_string(format!("{}/tests/data/{file}", env!("CARGO_MANIFEST_DIR")))
        .expect("test data")
}

pub fn task(request: &Value) -> Task {
    PlanRequest::from_value(request)
        .expect("request parses")
        .validate(&library(), &Limits::default())
        .expect("request validates")
}

pub fn run(request: &Value) -> Trajectory {
    basplan::plan(&task(request), &AtomicBool::new(false)).expect("plan finishes")
}

/// The plan's JSON body, as served.
pub fn body(traj: &Trajectory) -> Value {
    serde_json::to_value(traj.body(None)).expect("serialises")
}

/// Plans `request` and checks it with the oracle; returns the plan and the oracle's
/// measurements.
pub fn checked_run(request: &Value) -> (Trajectory, super::oracle::Checked) {
    let traj = run(request);
    let checked = super::oracle::assert_plan(request, &body(&traj));
    (traj, checked)
}

/// `request` with `solver` fields replaced.
pub fn with_solver(request: &Value, solver: Value) -> Value {
    let mut r = request.clone();
    r["solver"] = solver;
    r
}

/// The plan's JSON without its wall-clock fields.
pub fn without_timing(traj: &Trajectory) -> Value {
    let mut v = body(traj);
    v["summary"]["solve_ms"] = json!(0);
    v["summary"]["motion_ms"] = json!(0);
    v
}

/// A 5 cm circle that starts where the robot's start configuration puts the end
/// effector, in the plane of `a` and `b`, over 4 s at 20 ms.
pub fn small_circle(robot: Value, start: Vector3<f64>, a: [f64; 3], b: [f64; 3]) -> Value {
    let r = 0.025;
    let center = start - Vector3::from(a) * r;
    json!({
        "robot": robot,
        "path": {"type": "circle", "center": [center.x, center.y, center.z], "diameter": 2.0 * r, "a": a, "b": b},
        "duration": 4.0,
        "sample_interval": 0.02,
        "velocity_limit": {"h": 0.5, "w": 0.1, "omega": 1.0},
        "solver": {"seed": 11}
    })
}

/// The Panda circle moved 0.2 m along x, from the Panda's ready pose: the tool starts
/// about 0.2 m from the circle's start.
pub fn panda_off_the_path() -> Value {
    let mut req = example("panda-circle.json");
    req["path"]["center"][0] = json!(0.506891);
    let quarter = std::f64::consts::FRAC_PI_4;
    req["initial_joints"] = json!([
        0.0,
        -quarter,
        0.0,
        -3.0 * quarter,
        0.0,
        2.0 * quarter,
        quarter
    ]);
    req
}
