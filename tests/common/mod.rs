//! Helpers shared by the integration tests: loading the example requests, and an
//! independent checker of the limits that every emitted trajectory must respect.

#![allow(dead_code)]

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

pub fn example(name: &str) -> Value {
    let path = format!("{}/examples/{name}", env!("CARGO_MANIFEST_DIR"));
    serde_json::from_str(&std::fs::read_to_string(path).expect("example exists"))
        .expect("example is JSON")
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

/// The robot a request names or describes (DH or URDF).
pub fn robot(request: &Value) -> std::sync::Arc<basplan::robot::Robot> {
    use basplan::task::RobotRef;
    let robot: RobotRef = serde_json::from_value(request["robot"].clone()).expect("robot parses");
    match robot {
        RobotRef::Id(id) => library().get(&id).expect("robot"),
        RobotRef::Inline(d) => std::sync::Arc::new(d.validate().expect("valid robot")),
        RobotRef::Urdf(u) => std::sync::Arc::new(u.validate().expect("valid URDF robot")),
    }
}

/// Checks every step of `traj` against the limits recomputed here from the request
/// (not from the planner's own numbers): position limits, and
/// `|θ_{k+1} − θ_k| ≤ Ts·min(φ(t_k)·scale_i, max_speed_i)` with φ from eq. 7.
/// Also checks the workspace box when the request has one. Returns the number of steps.
pub fn assert_within_limits(request: &Value, traj: &Trajectory) -> usize {
    let robot = robot(request);
    let v = &request["velocity_limit"];
    let (h, w, omega) = (
        v["h"].as_f64().unwrap_or(0.0),
        v["w"].as_f64().unwrap_or(0.0),
        v["omega"].as_f64().unwrap_or(0.0),
    );
    let ts = request["sample_interval"].as_f64().expect("Ts");
    let dof = robot.dof();
    let scale: Vec<f64> = match v.get("scale") {
        Some(Value::Array(s)) => s.iter().map(|x| x.as_f64().expect("scale")).collect(),
        _ => vec![1.0; dof],
    };
    assert!(traj.is_finite(), "non-finite number in trajectory");
    for k in 0..traj.len() {
        let q = traj.joints(k);
        for (i, j) in robot.joints().iter().enumerate() {
            assert!(
                q[i] >= j.min && q[i] <= j.max,
                "sample {k} joint {i} = {} outside [{}, {}]",
                q[i],
                j.min,
                j.max
            );
        }
        if let Some(ws) = request.get("workspace") {
            let p = traj.position(k);
            for ax in 0..3 {
                let lo = ws["min"][ax].as_f64().expect("min");
                let hi = ws["max"][ax].as_f64().expect("max");
                assert!(
                    p[ax] >= lo && p[ax] <= hi,
                    "sample {k} leaves the workspace on axis {ax}: {}",
                    p[ax]
                );
            }
        }
        if k == 0 {
            continue;
        }
        let t_prev = (k - 1) as f64 * ts;
        let phi = h + w * (omega * t_prev).sin();
        let prev = traj.joints(k - 1);
        for (i, j) in robot.joints().iter().enumerate() {
            let mut limit = phi * scale[i];
            if let Some(cap) = j.max_speed {
                limit = limit.min(cap);
            }
            let step = (q[i] - prev[i]).abs();
            assert!(
                step <= ts * limit,
                "step {k} joint {i}: |Δθ| = {step} > Ts·limit = {}",
                ts * limit
            );
        }
    }
    let s = traj.summary();
    assert_eq!(s.velocity_violations, 0);
    assert!(
        s.max_velocity_ratio <= 1.0,
        "max_velocity_ratio {}",
        s.max_velocity_ratio
    );
    traj.len()
}

/// `request` with `solver` fields replaced.
pub fn with_solver(request: &Value, solver: Value) -> Value {
    let mut r = request.clone();
    r["solver"] = solver;
    r
}
