//! Pose targets and the redundant joints (issue 17), every plan checked by the oracle:
//! positions, limits and velocity steps by [`oracle::assert_plan`], and orientations by
//! the oracle's own chains here — the reported orientation against the oracle's flange
//! frame, the target orientation and its error recomputed from the request alone (hold,
//! fixed, slerp between points, a free axis).

use crate::support::oracle::{self, Arm};
use crate::support::requests::{data, library, run};
use crate::support::server::{Server, config};
use basplan::PlanRequest;
use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use serde_json::{Value, json};

const POSITION_BAND: f64 = 1e-5;
const ORIENTATION_BAND: f64 = 1e-3;

fn quaternion(v: &Value) -> UnitQuaternion<f64> {
    let q = oracle::floats(v);
    UnitQuaternion::from_quaternion(Quaternion::new(q[0], q[1], q[2], q[3]))
}

/// `a` turned towards `b` by the fraction `u` of the shortest way, from its definition.
fn slerp(a: &UnitQuaternion<f64>, b: &UnitQuaternion<f64>, u: f64) -> UnitQuaternion<f64> {
    let mut d = a.inverse() * b;
    if d.w < 0.0 {
        d = UnitQuaternion::new_unchecked(-d.into_inner());
    }
    a * UnitQuaternion::from_scaled_axis(d.scaled_axis() * u)
}

/// The orientation the request asks at sample `k`, time `t`.
fn target_orientation(request: &Value, arm: &Arm, k: usize, t: f64) -> UnitQuaternion<f64> {
    let o = &request["path"]["orientation"];
    match o["type"].as_str().expect("type") {
        "hold" => {
            arm.pose(&oracle::floats(&request["initial_joints"]))
                .rotation
        }
        "fixed" => quaternion(&o["quaternion"]),
        "points" => {
            let qs: Vec<_> = o["quaternions"]
                .as_array()
                .expect("list")
                .iter()
                .map(quaternion)
                .collect();
            if request["path"]["type"] == "samples" {
                return qs[k.min(qs.len() - 1)];
            }
            let tau = oracle::progress(request, t);
            let times = oracle::floats(&request["path"]["times"]);
            let i = times.iter().filter(|&&ti| ti <= tau).count();
            if i == 0 {
                qs[0]
            } else if i == times.len() {
                qs[i - 1]
            } else {
                let u = (tau - times[i - 1]) / (times[i] - times[i - 1]);
                slerp(&qs[i - 1], &qs[i], u)
            }
        }
        other => panic!("orientation type {other}"),
    }
}

/// The orientation error of a tip frame `actual` against `wanted`: the angle between
/// them, or with a free axis the angle between where each puts that axis.
fn orientation_error(
    request: &Value,
    actual: &UnitQuaternion<f64>,
    wanted: &UnitQuaternion<f64>,
) -> f64 {
    match request["path"]["orientation"].get("free_axis") {
        Some(axis) => {
            let a = Vector3::from_iterator(oracle::floats(axis)).normalize();
            let (u, v) = (actual * a, wanted * a);
            u.cross(&v).norm().atan2(u.dot(&v))
        }
        None => {
            let d = actual.inverse() * wanted;
            d.imag().norm().atan2(d.w.abs()) * 2.0
        }
    }
}

/// What the oracle measured of a pose plan: the largest errors in the steady state.
#[derive(Debug)]
struct PoseChecked {
    steady_position: f64,
    steady_orientation: f64,
}

/// Checks a pose plan (its JSON body): everything [`oracle::assert_plan`] checks, and
/// every reported orientation equal to the oracle's flange frame to 1e-9 rad, every
/// reported orientation error equal to the oracle's own.
fn assert_pose_plan(request: &Value, plan: &Value) -> PoseChecked {
    let checked = oracle::assert_plan(request, plan);
    let arm = Arm::of(&request["robot"]);
    let ts = request["sample_interval"].as_f64().expect("Ts");
    let duration = request["duration"].as_f64().expect("T");
    let mut steady_orientation: f64 = 0.0;
    for (k, s) in plan["samples"]
        .as_array()
        .expect("samples")
        .iter()
        .enumerate()
    {
        let t = k as f64 * ts;
        let pose = arm.pose(&oracle::floats(&s["joints"]));
        let reported = quaternion(&s["orientation"]);
        let off = reported.angle_to(&pose.rotation);
        assert!(
            off < 1e-9,
            "sample {k}: orientation {reported} is {off} rad off the oracle's"
        );
        let error = orientation_error(
            request,
            &pose.rotation,
            &target_orientation(request, &arm, k, t),
        );
        let claimed = s["orientation_error"].as_f64().expect("orientation_error");
        assert!(
            (claimed - error).abs() < 1e-9,
            "sample {k}: orientation error {claimed} vs {error}"
        );
        if t >= duration / 5.0 - 1e-9 {
            steady_orientation = steady_orientation.max(error);
        }
    }
    PoseChecked {
        steady_position: checked.steady_max_error,
        steady_orientation,
    }
}

/// A 5 cm circle in the y–z plane from `id`'s home, over 4 s at 20 ms, with `orientation`.
fn circle(robot: Value, start: &[f64], orientation: Value) -> Value {
    let arm = Arm::of(&robot);
    let p = arm.position(start);
    let r = 0.025;
    json!({
        "robot": robot,
        "path": {"type": "circle", "center": [p.x, p.y - r, p.z], "diameter": 2.0 * r,
                 "a": [0, 1, 0], "b": [0, 0, 1], "orientation": orientation},
        "duration": 4.0,
        "sample_interval": 0.02,
        "velocity_limit": {"h": 0.5, "w": 0.1, "omega": 1.0},
        "initial_joints": start,
        "solver": {"seed": 17}
    })
}

fn home(id: &str) -> Vec<f64> {
    library().get(id).expect("robot").home().to_vec()
}

fn within_bands(what: &str, c: &PoseChecked) {
    assert!(
        c.steady_position <= POSITION_BAND && c.steady_orientation <= ORIENTATION_BAND,
        "{what}: steady-state errors {c:?}"
    );
}

#[test]
fn every_arm_holds_its_orientation_on_a_circle() {
    let mut robots: Vec<(Value, Vec<f64>)> = [
        "kuka-iiwa7-r800",
        "kuka-iiwa14-r820",
        "franka-panda",
        "ur5e",
    ]
    .into_iter()
    .map(|id| (json!(id), home(id)))
    .collect();
    robots.push((
        json!({"urdf": data("franka-panda.urdf")}),
        home("franka-panda"),
    ));
    for (robot, start) in robots {
        for solver in [
            json!({"algorithm": "bas", "seed": 5}),
            json!({"algorithm": "dls"}),
        ] {
            let mut req = circle(robot.clone(), &start, json!({"type": "hold"}));
            req["solver"] = solver.clone();
            let plan = crate::support::requests::body(&run(&req));
            let c = assert_pose_plan(&req, &plan);
            within_bands(&format!("{robot} {solver}"), &c);
            let s = &plan["summary"];
            assert_eq!(s["flagged_samples"], 0, "{robot} {solver}");
            assert_eq!(s["velocity_violations"], 0);
            assert!(
                s["orientation"]["steady_state_max_error"]
                    .as_f64()
                    .expect("reported")
                    <= ORIENTATION_BAND
            );
        }
    }
}

/// A line holds the start's orientation; a fixed orientation away from the start is
/// reached after the first samples under the constant law, and refused (with the reason)
/// under the rest-to-rest law, whose plan starts at rest on the path.
#[test]
fn a_line_holds_its_orientation_and_a_fixed_one_is_reached() {
    let start = home("kuka-iiwa7-r800");
    let arm = oracle::built_in("kuka-iiwa7-r800");
    let p = arm.position(&start);
    let tilted = arm.pose(&start).rotation * UnitQuaternion::from_euler_angles(0.05, -0.04, 0.1);
    for orientation in [
        json!({"type": "hold"}),
        json!({"type": "fixed", "quaternion": [tilted.w, tilted.i, tilted.j, tilted.k]}),
    ] {
        let req = json!({
            "robot": "kuka-iiwa7-r800",
            "path": {"type": "line", "from": [p.x, p.y, p.z], "to": [p.x - 0.05, p.y + 0.03, p.z - 0.04],
                     "orientation": orientation},
            "duration": 3.0, "sample_interval": 0.01,
            "velocity_limit": {"h": 1.0},
            "initial_joints": start,
            "solver": {"seed": 2}
        });
        let mut req = req;
        if orientation["type"] == "fixed" {
            let errors = refused(&req);
            assert!(errors[0].1.contains("rest_to_rest"), "{errors:?}");
            req["timing"] = json!({"law": "constant"});
        }
        let plan = crate::support::requests::body(&run(&req));
        within_bands(&orientation.to_string(), &assert_pose_plan(&req, &plan));
    }
}

#[test]
fn per_point_orientations_are_slerped_over_a_polyline_and_samples() {
    let start = home("kuka-iiwa14-r820");
    let arm = oracle::built_in("kuka-iiwa14-r820");
    let p0 = arm.position(&start);
    let r0 = arm.pose(&start).rotation;
    let turns = [(0.0, 0.0, 0.0), (0.1, 0.0, 0.05), (0.1, -0.08, 0.15)];
    let quats: Vec<Value> = turns
        .iter()
        .map(|&(r, p, y)| {
            let q = r0 * UnitQuaternion::from_euler_angles(r, p, y);
            json!([q.w, q.i, q.j, q.k])
        })
        .collect();
    let points = [
        p0,
        p0 + Vector3::new(0.0, 0.04, 0.0),
        p0 + Vector3::new(-0.03, 0.04, -0.03),
    ];
    let pts: Vec<Value> = points.iter().map(|p| json!([p.x, p.y, p.z])).collect();
    let poly = json!({
        "robot": "kuka-iiwa14-r820",
        "path": {"type": "polyline", "points": pts, "times": [0.0, 2.0, 4.0],
                 "orientation": {"type": "points", "quaternions": quats}},
        // The polyline's corner is a step in velocity: the paper's box follows it sample
        // by sample (the executable motion rounds it), a rest-to-rest box cannot.
        "timing": {"law": "constant"},
        "duration": 4.0, "sample_interval": 0.02,
        "velocity_limit": {"h": 1.0},
        "initial_joints": start,
        "solver": {"algorithm": "dls"}
    });
    let plan = crate::support::requests::body(&run(&poly));
    within_bands("polyline", &assert_pose_plan(&poly, &plan));
    // The same motion as explicit per-sample targets (times 0, 0.2 and 0.4 s).
    let n = 21;
    let samples_pts: Vec<Value> = (0..n)
        .map(|k| {
            let u = k as f64 / (n - 1) as f64;
            let p = points[0] + (points[1] - points[0]) * u;
            json!([p.x, p.y, p.z])
        })
        .collect();
    let samples_q: Vec<Value> = (0..n)
        .map(|k| {
            let q = slerp(
                &quaternion(&quats[0]),
                &quaternion(&quats[1]),
                k as f64 / (n - 1) as f64,
            );
            json!([q.w, q.i, q.j, q.k])
        })
        .collect();
    let samples = json!({
        "robot": "kuka-iiwa14-r820",
        "path": {"type": "samples", "points": samples_pts,
                 "orientation": {"type": "points", "quaternions": samples_q}},
        "duration": 0.4, "sample_interval": 0.02,
        "velocity_limit": {"h": 1.0},
        "initial_joints": start,
        "solver": {"seed": 4}
    });
    let plan = crate::support::requests::body(&run(&samples));
    assert_pose_plan(&samples, &plan);
    assert_eq!(plan["summary"]["flagged_samples"], 0);
}

#[test]
fn a_free_axis_ignores_the_turn_about_it() {
    let start = home("franka-panda");
    let arm = oracle::built_in("franka-panda");
    // The target is the start turned 40° about the flange's z axis: with z free it is
    // met at the start already, so the plan leaves the tool's spin alone.
    let spun = arm.pose(&start).rotation * UnitQuaternion::from_euler_angles(0.0, 0.0, 0.7);
    let orientation = json!({"type": "fixed", "quaternion": [spun.w, spun.i, spun.j, spun.k], "free_axis": [0, 0, 2]});
    for solver in [json!({"seed": 3}), json!({"algorithm": "dls"})] {
        let mut req = circle(json!("franka-panda"), &start, orientation.clone());
        req["solver"] = solver;
        let plan = crate::support::requests::body(&run(&req));
        let c = assert_pose_plan(&req, &plan);
        within_bands("free axis", &c);
        assert!(
            plan["samples"][0]["orientation_error"]
                .as_f64()
                .expect("error")
                < 1e-9
        );
        // Without the free axis the same target is 0.7 rad away at the start.
        let mut strict = req.clone();
        strict["path"]["orientation"]
            .as_object_mut()
            .expect("object")
            .remove("free_axis");
        strict["timing"] = json!({"law": "constant"});
        let plan = crate::support::requests::body(&run(&strict));
        let first = plan["samples"][0]["orientation_error"]
            .as_f64()
            .expect("error");
        assert!((first - 0.7).abs() < 1e-9, "{first}");
    }
}

fn refused(req: &Value) -> Vec<(String, String)> {
    let e = PlanRequest::from_value(req)
        .expect("shape")
        .validate(&library(), &basplan::Limits::default())
        .expect_err("refused");
    e.errors
        .into_iter()
        .map(|e| (e.pointer, e.message))
        .collect()
}

#[test]
fn what_a_robot_cannot_hold_is_refused_with_the_reason() {
    // The planar arm turns its tool about z only: a tilt is impossible, a turn about z is not.
    let start = home("five-link-planar");
    let arm = oracle::built_in("five-link-planar");
    let r0 = arm.pose(&start).rotation;
    let mut req = circle(json!("five-link-planar"), &start, json!({"type": "hold"}));
    req["path"]["a"] = json!([1, 0, 0]);
    req["path"]["b"] = json!([0, 1, 0]);
    let p = arm.position(&start);
    req["path"]["center"] = json!([p.x - 0.025, p.y, p.z]);
    let tilt = r0 * UnitQuaternion::from_euler_angles(0.2, 0.0, 0.0);
    req["path"]["orientation"] =
        json!({"type": "fixed", "quaternion": [tilt.w, tilt.i, tilt.j, tilt.k]});
    let errors = refused(&req);
    assert_eq!(errors[0].0, "/path/orientation", "{errors:?}");
    assert!(
        errors[0]
            .1
            .contains("can only turn its tool about one axis"),
        "{errors:?}"
    );
    let turn = r0 * UnitQuaternion::from_euler_angles(0.0, 0.0, 0.2);
    req["path"]["orientation"] =
        json!({"type": "fixed", "quaternion": [turn.w, turn.i, turn.j, turn.k]});
    req["timing"] = json!({"law": "constant"});
    let plan = crate::support::requests::body(&run(&req));
    assert_pose_plan(&req, &plan);
    // Quaternions: nearly unit ones are normalised, others refused; a missing or
    // misplaced member is named.
    let mut req = circle(
        json!("kuka-iiwa7-r800"),
        &home("kuka-iiwa7-r800"),
        json!({"type": "fixed", "quaternion": [1.0000005, 0, 0, 0]}),
    );
    req["solver"] = json!({"algorithm": "dls"});
    req["timing"] = json!({"law": "constant"});
    let plan = crate::support::requests::body(&run(&req));
    assert!(
        plan["samples"][0]["orientation"][0]
            .as_f64()
            .expect("w")
            .abs()
            <= 1.0
    );
    for (orientation, pointer) in [
        (
            json!({"type": "fixed", "quaternion": [1.1, 0, 0, 0]}),
            "/path/orientation/quaternion",
        ),
        (json!({"type": "fixed"}), "/path/orientation/quaternion"),
        (
            json!({"type": "hold", "quaternion": [1, 0, 0, 0]}),
            "/path/orientation/quaternion",
        ),
        (
            json!({"type": "points", "quaternions": [[1, 0, 0, 0]]}),
            "/path/orientation/type",
        ),
        (
            json!({"type": "hold", "free_axis": [0, 0, 0]}),
            "/path/orientation/free_axis",
        ),
        (
            json!({"type": "hold", "rotation_scale": -1}),
            "/path/orientation/rotation_scale",
        ),
    ] {
        req["path"]["orientation"] = orientation.clone();
        let errors = refused(&req);
        assert!(
            errors.iter().any(|(p, _)| p == pointer),
            "{orientation}: {errors:?}"
        );
    }
}

#[test]
fn the_http_api_serves_orientations_and_their_errors() {
    let server = Server::start(config());
    let req = circle(json!("ur5e"), &home("ur5e"), json!({"type": "hold"}));
    let resp = reqwest::blocking::Client::new()
        .post(server.url("/v1/plans"))
        .json(&req)
        .send()
        .expect("POST");
    assert_eq!(resp.status(), 201);
    let plan: Value = resp.json().expect("JSON");
    within_bands("ur5e over HTTP", &assert_pose_plan(&req, &plan));
    // CSV carries the orientation columns.
    let csv = reqwest::blocking::Client::new()
        .post(server.url("/v1/plans"))
        .header("accept", "text/csv")
        .json(&req)
        .send()
        .expect("POST")
        .text()
        .expect("text");
    assert!(
        csv.lines()
            .next()
            .expect("header")
            .ends_with(",qw,qx,qy,qz,orientation_error")
    );
}

/// The paper's KUKA circle for 400 s (13 laps of 30 s) under the constant law.
fn long_circle(solver: Value, redundancy: Option<Value>) -> Value {
    let mut r = crate::support::requests::example("paper-case2-iiwa7.json");
    r["duration"] = json!(400.0);
    r["path"]["period"] = json!(30.0);
    r["solver"] = solver;
    if let Some(x) = redundancy {
        r["redundancy"] = x;
    }
    r
}

/// Largest joint move between a sample and the one a lap (150 samples) before, from the
/// third lap on (deg); smallest distance from a limit as a share of the range.
fn laps(plan: &Value, arm: &Arm) -> (f64, f64) {
    let q: Vec<Vec<f64>> = plan["samples"]
        .as_array()
        .expect("samples")
        .iter()
        .map(|s| oracle::floats(&s["joints"]))
        .collect();
    let mut repeat: f64 = 0.0;
    for k in 300..q.len() {
        for (now, before) in q[k].iter().zip(&q[k - 150]) {
            repeat = repeat.max((now - before).abs().to_degrees());
        }
    }
    let mut margin = f64::INFINITY;
    for qk in &q {
        for (v, l) in qk.iter().zip(&arm.limits) {
            margin = margin.min((v - l.min).min(l.max - v) / (l.max - l.min));
        }
    }
    (repeat, margin)
}

#[test]
fn the_long_circle_keeps_off_the_limits_and_repeats_its_joint_motion() {
    let arm = oracle::built_in("kuka-iiwa7-r800");
    for solver in [
        json!({"algorithm": "bas", "seed": 1}),
        json!({"algorithm": "dls"}),
    ] {
        for objective in ["limit_margin", "joint_centering"] {
            let req = long_circle(solver.clone(), Some(json!({"objective": objective})));
            let plan = crate::support::requests::body(&run(&req));
            let checked = oracle::assert_plan(&req, &plan);
            let (repeat, margin) = laps(&plan, &arm);
            let what = format!("{solver} {objective}");
            assert_eq!(plan["summary"]["flagged_samples"], 0, "{what}");
            assert!(checked.max_error <= POSITION_BAND, "{what}: {checked:?}");
            assert!(
                margin >= 0.1,
                "{what}: a joint came within {margin} of its range of a limit"
            );
            assert!(
                repeat <= 1.0,
                "{what}: joints differ by {repeat}° from a lap before"
            );
            let reported = plan["summary"]["min_limit_margin"]
                .as_f64()
                .expect("margin");
            assert!((reported - margin).abs() < 1e-12, "{reported} vs {margin}");
            assert!(
                plan["summary"]["total_joint_travel"]
                    .as_f64()
                    .expect("travel")
                    > 0.0
            );
        }
    }
    // Without an objective, BAS lets the joints wander (the paper's Algorithm 1 leaves
    // the null space to chance); the README reports it. It still keeps every limit.
    let req = long_circle(json!({"algorithm": "bas", "seed": 1}), None);
    let plan = crate::support::requests::body(&run(&req));
    oracle::assert_plan(&req, &plan);
    let (repeat, _) = laps(&plan, &arm);
    assert!(repeat > 10.0, "the default drifts: {repeat}°");
}
