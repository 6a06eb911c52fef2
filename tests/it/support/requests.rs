//! Requests and plans through the library: the example files, a task from a request, a
//! plan and its JSON body as the service would serve it.

use basplan::{Limits, PlanRequest, RobotLibrary, Task, Trajectory};
use serde_json::Value;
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

/// The plan's JSON without the one wall-clock field.
pub fn without_timing(traj: &Trajectory) -> Value {
    let mut v = body(traj);
    v["summary"]["solve_ms"] = serde_json::json!(0);
    v
}
