//! The planner through its public library interface, every plan checked by the oracle:
//! reproducibility, cancellation, workspace, infeasible paths, every path kind, and
//! validation of bad input.

use crate::support::oracle;
use crate::support::requests::*;
use basplan::{Limits, PlanError, PlanRequest};
use proptest::prelude::*;
use serde_json::{Value, json};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

fn kuka() -> Value {
    example("paper-case2-iiwa7.json")
}

/// A point inside the iiwa's reach ball but out of its workspace: 0.84 m below the
/// shoulder, where A2 (±120°) cannot point the arm.
const UNREACHABLE: [f64; 3] = [0.0, 0.0, -0.5];

/// The trajectory JSON without the one wall-clock field.
fn json_without_timing(req: &Value) -> String {
    without_timing(&run(req)).to_string()
}

#[test]
fn same_request_and_seed_give_identical_output() {
    for solver in [
        json!({"algorithm": "bas", "seed": 77}),
        json!({"algorithm": "dls", "seed": 3}),
    ] {
        let req = with_solver(&kuka(), solver);
        assert!(
            json_without_timing(&req) == json_without_timing(&req),
            "outputs differ"
        );
    }
    let a = json_without_timing(&with_solver(&kuka(), json!({"seed": 1})));
    let b = json_without_timing(&with_solver(&kuka(), json!({"seed": 2})));
    assert_ne!(a, b, "different seeds should explore differently");
}

#[test]
fn a_missing_seed_is_drawn_and_echoed() {
    let req = with_solver(&kuka(), json!({}));
    let traj = run(&req);
    let seed = traj.seed();
    assert!(seed < (1 << 53));
    let again = with_solver(&kuka(), json!({ "seed": seed }));
    assert_eq!(
        without_timing(&traj),
        without_timing(&run(&again)),
        "replaying the echoed seed reproduces the plan"
    );
}

#[test]
fn output_follows_the_contract() {
    let v = body(&run(&kuka()));
    assert_eq!(v["robot"], "kuka-iiwa7-r800");
    assert_eq!(v["joint_names"].as_array().map(Vec::len), Some(7));
    let s0 = &v["samples"][0];
    for key in [
        "t",
        "joints",
        "velocities",
        "position",
        "target",
        "error",
        "velocity_limit",
    ] {
        assert!(!s0[key].is_null(), "sample lacks {key}");
    }
    assert_eq!(s0["velocities"], json!([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]));
    for key in [
        "max_error",
        "mean_error",
        "max_velocity_ratio",
        "velocity_violations",
        "max_joint_step",
        "rms_joint_acceleration",
        "flagged_samples",
        "rounds",
        "fk_evaluations",
        "solve_ms",
    ] {
        assert!(v["summary"][key].is_number(), "summary lacks {key}");
    }
    for key in ["from_t", "max_error", "mean_abs_xyz", "std_xyz"] {
        assert!(
            !v["summary"]["steady_state"][key].is_null(),
            "steady_state lacks {key}"
        );
    }
    assert_eq!(
        s0["accelerations"],
        json!([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    );
    // Velocities and accelerations are the executable motion's at each sample time. Any
    // motion with |a| ≤ A between two samples moves by Δq with
    // |Δq/Ts − (v₀+v₁)/2| ≤ A·Ts/4 (the trapezoid rule's error bound), so velocities that
    // are not the motion's, or accelerations over the limit, fail here.
    let robot = library().get("kuka-iiwa7-r800").expect("built-in");
    let num = |x: &Value| x.as_f64().expect("number");
    let samples = v["samples"].as_array().expect("samples");
    for pair in samples.windows(2) {
        for (j, joint) in robot.joints().iter().enumerate() {
            let dq = num(&pair[1]["joints"][j]) - num(&pair[0]["joints"][j]);
            let mean = (num(&pair[0]["velocities"][j]) + num(&pair[1]["velocities"][j])) / 2.0;
            let bound = joint.max_acceleration * 0.2 / 4.0;
            assert!(
                (dq / 0.2 - mean).abs() <= bound + 1e-12,
                "joint {j}: {dq} vs {mean}"
            );
            assert!(num(&pair[1]["accelerations"][j]).abs() <= joint.max_acceleration);
        }
    }
}

#[test]
fn summary_is_computed_from_the_samples() {
    let traj = run(&kuka());
    let s = traj.summary();
    let max = (0..traj.len()).map(|k| traj.error(k)).fold(0.0, f64::max);
    assert_eq!(s.max_error, max);
    let from = (s.steady_state.from_t / 0.2).round() as usize;
    let ss_max = (from..traj.len())
        .map(|k| traj.error(k))
        .fold(0.0, f64::max);
    assert_eq!(s.steady_state.max_error, ss_max);
    assert!(s.fk_evaluations > s.rounds && s.rounds >= 150);
}

#[test]
fn cancellation_stops_a_long_plan_at_the_next_sample() {
    let mut req = kuka();
    req["duration"] = json!(20000.0); // 100,001 samples: seconds of work
    let task = task(&req);
    let flag = AtomicBool::new(false);
    let mut seen = 0;
    // The flag rises as sample 5 is accepted; the plan stops before sample 6.
    let result = basplan::plan_with(&task, &flag, |_, _| {
        seen += 1;
        if seen == 6 {
            flag.store(true, Ordering::Relaxed);
        }
    });
    assert_eq!(result.err(), Some(PlanError::Cancelled));
    assert_eq!(seen, 6, "no sample after the flag");
}

/// One sample that would take minutes (a target out of reach, a large firefly swarm,
/// the highest round cap) still stops soon after the flag is raised: the loop checks it
/// every round, not only every sample.
#[test]
fn cancellation_is_seen_between_rounds_of_one_sample() {
    let mut req = kuka();
    // The target runs away faster than the arm can follow, so no round is ever accepted.
    // One step only: without a check between rounds the plan would finish, not cancel.
    req["duration"] = json!(0.2);
    req["path"] = json!({ "type": "line", "from": [0.4, 0.3, 1.0], "to": [0.0, 0.0, -0.5] });
    req["solver"] = json!({ "algorithm": "firefly", "population": 200, "iterations": 5, "max_rounds": 10000, "seed": 1 });
    let task = task(&req);
    let flag = Arc::new(AtomicBool::new(false));
    let (started_tx, started) = std::sync::mpsc::channel();
    let f2 = flag.clone();
    let worker = std::thread::spawn(move || {
        // Sample 0 is reported just before the loop starts on sample 1's rounds.
        basplan::plan_with(&task, &f2, |_, _| {
            let _ = started_tx.send(());
        })
    });
    started.recv().expect("sample 0 reported");
    // The loop's own check of the flag comes microseconds after sample 0; 200 ms later
    // the plan is well inside sample 1's rounds (which take minutes in all).
    std::thread::sleep(Duration::from_millis(200));
    let raised = Instant::now();
    flag.store(true, Ordering::Relaxed);
    let result = worker.join().expect("no panic");
    assert_eq!(result.err(), Some(PlanError::Cancelled));
    assert!(
        raised.elapsed() < Duration::from_secs(10),
        "cancellation was not observed between rounds"
    );
}

#[test]
fn workspace_box_is_never_left() {
    // The box cuts the circle's top (y up to 0.4): samples there must stay inside and be
    // flagged rather than follow the target out.
    let mut req = kuka();
    req["workspace"] = json!({ "min": [-1.0, -1.0, 0.0], "max": [1.0, 0.37, 2.0] });
    let (traj, checked) = checked_run(&req);
    assert!(traj.summary().flagged_samples > 0);
    assert!(
        traj.warnings()
            .iter()
            .any(|w| w.contains("outside the error band"))
    );
    assert!(
        checked.max_error > 0.02,
        "the cut part of the circle cannot be tracked"
    );
}

#[test]
fn too_fast_a_path_is_reported_not_forced() {
    // A 0.7 m line in 1 s with 0.05 rad/s joints: unreachable without breaking the limit.
    let req = json!({
        "robot": "kuka-iiwa7-r800",
        "path": { "type": "line", "from": [0.4, 0.3, 1.0], "to": [0.4, -0.4, 1.0] },
        "duration": 1.0, "sample_interval": 0.1,
        "velocity_limit": { "h": 0.05 },
        "initial_joints": [0.355061, 0.230889, 0.338905, -0.594836, 0.319487, 0.830641, 0.0],
        "solver": { "seed": 3, "max_rounds": 20 }
    });
    for algorithm in ["bas", "dls"] {
        let mut r = req.clone();
        r["solver"]["algorithm"] = json!(algorithm);
        let (traj, _) = checked_run(&r);
        assert!(traj.summary().flagged_samples >= 5, "{algorithm}");
        assert!(!traj.warnings().is_empty());
    }
}

#[test]
fn every_path_kind_plans_within_limits() {
    let base = kuka();
    let start = [0.4, 0.3, 1.0];
    let paths = [
        json!({ "type": "line", "from": start, "to": [0.35, 0.25, 0.95] }),
        json!({ "type": "polyline", "points": [start, [0.4, 0.35, 1.0], [0.35, 0.35, 1.02]], "times": [0.0, 1.0, 2.0] }),
        json!({ "type": "samples", "points": (0..11).map(|k| [0.4 - 0.002 * k as f64, 0.3, 1.0]).collect::<Vec<_>>() }),
        json!({ "type": "circle", "center": [0.3, 0.3, 1.0], "diameter": 0.2, "a": [2, 0, 0], "b": [0, 0.5, 0], "period": 1.0 }),
    ];
    for path in paths {
        let mut req = base.clone();
        req["path"] = path.clone();
        req["duration"] = json!(2.0);
        let (_, checked) = checked_run(&req);
        // A 5 cm bound: these short paths start on or near the start pose.
        assert!(checked.max_error < 0.05, "{path}: {checked:?}");
    }
}

#[test]
fn velocity_scale_and_robot_caps_bound_each_joint() {
    let mut req = kuka();
    req["velocity_limit"] =
        json!({ "h": 5.0, "w": 1.0, "omega": 2.0, "scale": [1, 0.5, 1, 0.2, 1, 1, 0.1] });
    req["duration"] = json!(6.0);
    let (traj, _) = checked_run(&req);
    // The robot's A1 maximum (98 °/s) caps h + w·sin(ωt) ≤ 6 rad/s.
    assert!((traj.velocity_limit(3)[0] - 98f64.to_radians()).abs() < 1e-12);
}

fn errors_of(req: &Value) -> Vec<(String, String)> {
    let err = match PlanRequest::from_value(req) {
        Err(e) => e,
        Ok(r) => r
            .validate(&library(), &Limits::default())
            .expect_err("request must be rejected"),
    };
    err.errors
        .into_iter()
        .map(|e| (e.pointer, e.message))
        .collect()
}

fn assert_names(req: Value, pointer: &str, words: &str) {
    let errs = errors_of(&req);
    assert!(
        errs.iter().any(|(p, m)| p == pointer && m.contains(words)),
        "expected {pointer} '{words}', got {errs:?}"
    );
}

#[test]
fn bad_input_names_the_field_and_the_limit() {
    let k = kuka();
    let set = |ptr: &str, v: Value| {
        let mut r = k.clone();
        *r.pointer_mut(ptr).expect("pointer exists") = v;
        r
    };
    assert_names(set("/robot", json!("ur-99")), "/robot", "unknown robot");
    assert_names(set("/duration", json!(-1)), "/duration", "> 0");
    assert_names(
        set("/sample_interval", json!(0.07)),
        "/sample_interval",
        "whole number",
    );
    assert_names(
        set("/duration", json!(300000)),
        "/duration",
        "limit is 1000000 samples",
    );
    assert_names(
        set("/velocity_limit/w", json!(3.0)),
        "/velocity_limit/h",
        "h - |w| must be > 0",
    );
    assert_names(
        set("/velocity_limit/h", json!(-2.0)),
        "/velocity_limit/h",
        "must be > 0",
    );
    assert_names(
        set("/initial_joints", json!([0.0, 0.0])),
        "/initial_joints",
        "one angle per joint",
    );
    assert_names(
        set("/initial_joints/1", json!(3.0)),
        "/initial_joints/1",
        "within",
    );
    assert_names(set("/path/diameter", json!(0)), "/path/diameter", "> 0");
    assert_names(set("/path/b", json!([1, 0, 0])), "/path/b", "perpendicular");
    assert_names(set("/path/a", json!([0, 0, 0])), "/path/a", "zero vector");
    assert_names(
        set("/path/center/1", json!("x")),
        "/path/center/1",
        "must be a number, got the string \"x\"",
    );
    assert_names(
        set("/path/type", json!("spiral")),
        "/path/type",
        "unknown variant",
    );
    assert_names(
        set("/solver", json!({"algorithm": "annealing"})),
        "/solver/algorithm",
        "unknown algorithm",
    );
    assert_names(set("/solver", json!({"c1": 0})), "/solver/c1", "> 0");
    assert_names(
        set("/solver", json!({"max_rounds": 100000})),
        "/solver/max_rounds",
        "10000",
    );
    assert_names(
        set("/solver", json!({"explorations": 0})),
        "/solver/explorations",
        "[1, 10000]",
    );
    assert_names(
        set("/solver", json!({"algorithm": "dls", "c1": 1})),
        "/solver/c1",
        "not a parameter",
    );
    assert_names(
        set("/solver", json!({"error_band": -1e-3})),
        "/solver/error_band",
        "> 0",
    );
    let mut scaled = k.clone();
    scaled["velocity_limit"]["scale"] = json!([1, 1]);
    assert_names(scaled, "/velocity_limit/scale", "one factor per joint");
    let mut ws = k.clone();
    ws["workspace"] = json!({ "min": [0, 0, 0], "max": [0.1, 0.1, 0.1] });
    assert_names(ws, "/initial_joints", "outside the workspace");
    let mut ws = k.clone();
    ws["workspace"] = json!({ "min": [0, 0, 0], "max": [1, -1, 1] });
    assert_names(ws, "/workspace/max/1", "greater than");
    let mut extra = k.clone();
    extra["sample_intervall"] = json!(0.2);
    assert_names(
        extra,
        "/sample_intervall",
        "unknown field `sample_intervall`",
    );
    let mut bad_robot = k.clone();
    bad_robot["robot"] = json!({ "id": "x", "name": "x", "dh": [{"d": 0, "a": 1, "alpha_deg": 0}],
        "joints": [{"name": "j", "min_deg": 10, "max_deg": -10}], "home_deg": [0] });
    let errs = errors_of(&bad_robot);
    assert!(
        errs.iter().any(|(p, _)| p == "/robot/joints/0/max_deg"),
        "{errs:?}"
    );
}

#[test]
fn an_inline_robot_plans_like_the_built_in() {
    let text = std::fs::read_to_string(format!(
        "{}/robots/kuka-iiwa7-r800.json",
        env!("CARGO_MANIFEST_DIR")
    ))
    .expect("file");
    let mut inline = kuka();
    inline["robot"] = serde_json::from_str(&text).expect("json");
    assert_eq!(json_without_timing(&inline), json_without_timing(&kuka()));
}

#[test]
fn malformed_json_is_an_error_not_a_panic() {
    for text in [
        "",
        "{",
        "[1,2]",
        "{\"robot\": 1e999}",
        "null",
        "{\"duration\": NaN}",
    ] {
        assert!(PlanRequest::from_json(text).is_err(), "{text:?} accepted");
    }
}

/// A request template whose numbers the property tests replace.
fn numbers_request(h: f64, w: f64, omega: f64, q: [f64; 7], band: f64) -> Value {
    // The paper's law: a random start converges onto the path.
    json!({
        "robot": "kuka-iiwa7-r800",
        "path": { "type": "circle", "center": [0.3, 0.3, 1.0], "diameter": 0.2, "a": [1, 0, 0], "b": [0, 1, 0] },
        "duration": 2.0, "sample_interval": 0.2, "timing": { "law": "constant" },
        "velocity_limit": { "h": h, "w": w, "omega": omega },
        "initial_joints": q,
        "solver": { "seed": 5, "error_band": band, "max_rounds": 20 }
    })
}

/// A value that no field accepts: not finite, or far out of every range.
fn bad_number() -> impl Strategy<Value = f64> {
    prop_oneof![
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(f64::NEG_INFINITY),
        Just(-1e300),
        Just(1e300),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// A non-finite or out-of-range number in any one numeric field is refused with an
    /// error at exactly that field. serde_json cannot hold NaN, so the number reaches the
    /// library's request type directly.
    #[test]
    fn a_bad_number_is_refused_at_its_field(field in 0..9usize, joint in 0..7usize, v in bad_number()) {
        let mut req = PlanRequest::from_value(&numbers_request(1.0, 0.0, 0.0, [0.0; 7], 1e-3)).expect("template");
        let pointer = match field {
            0 => { req.velocity_limit.h = v; "/velocity_limit/h".to_owned() }
            1 => { req.velocity_limit.w = v; "/velocity_limit/w".to_owned() }
            2 => { req.velocity_limit.omega = v; "/velocity_limit/omega".to_owned() }
            3 => {
                let mut q = vec![0.0; 7];
                q[joint] = v;
                req.initial_joints = Some(q);
                format!("/initial_joints/{joint}")
            }
            4 => { req.solver.common.error_band = Some(v); "/solver/error_band".to_owned() }
            5 => { req.duration = v; "/duration".to_owned() }
            6 => { req.sample_interval = v; "/sample_interval".to_owned() }
            7 => { req.steady_state_from = Some(v); "/steady_state_from".to_owned() }
            _ => {
                req.solver.method = basplan::solve::MethodRequest::Bas(basplan::solve::BasRequest {
                    c1: Some(v),
                    ..Default::default()
                });
                "/solver/c1".to_owned()
            }
        };
        let e = req.validate(&library(), &Limits::default()).expect_err("refused");
        prop_assert!(e.errors.iter().any(|fe| fe.pointer == pointer), "{pointer}: {e}");
    }

    /// Valid random profiles, starts and algorithms: every plan checks out against the
    /// oracle (limits, steps, positions, errors).
    #[test]
    fn random_valid_tasks_respect_every_limit(
        h in 0.05..3.0f64,
        w_frac in -0.9..0.9f64,
        omega in 0.0..10.0f64,
        q in proptest::array::uniform7(-1.5..1.5f64),
        seed in any::<u64>(),
        algorithm in 0..6usize,
    ) {
        // The limit may change no faster than half the acceleration limit allows
        // (|w·ω| ≤ A/2, about 3.3 rad/s² for the iiwa's slowest-accelerating joint).
        let w = w_frac * h.min(3.0 / omega.max(1e-9));
        let mut req = numbers_request(h, w, omega, q, 1e-4);
        req["solver"]["seed"] = json!(seed);
        if algorithm > 0 {
            let name = basplan::solve::Algorithm::ALL[algorithm].name();
            req["solver"] = json!({ "algorithm": name, "max_rounds": 5, "seed": seed });
        }
        let (traj, _) = checked_run(&req);
        prop_assert_eq!(traj.summary().velocity_violations, 0);
        prop_assert!(traj.summary().max_velocity_ratio <= 1.0);
    }
}

#[test]
fn motion_limits_of_a_request_are_checked_at_their_fields() {
    let mut req = kuka();
    req["acceleration_limit"] = json!({ "scale": 1.5 });
    assert_names(req, "/acceleration_limit/scale", "<= 1");
    let mut req = kuka();
    req["jerk_limit"] = json!({ "scale": [1, 1, 0.5] });
    assert_names(req, "/jerk_limit/scale", "one factor per joint (7)");
    let mut req = kuka();
    req["jerk_limit"] = json!({ "scale": [1, 1, 1, 1, 1, 1, 0] });
    assert_names(req, "/jerk_limit/scale/6", "> 0");
    // A limit that swings faster than a joint may follow it (h 0.5 keeps A4 uncapped).
    let mut req = kuka();
    req["velocity_limit"] = json!({ "h": 0.5, "w": 0.4, "omega": 20.0 });
    assert_names(req, "/velocity_limit/w", "acceleration limit");
    let mut req = kuka();
    // |w·ω| = 2.5 keeps within half of A1's 8.57 rad/s², |w|·ω² = 625 exceeds a tenth
    // of its 4285 rad/s³.
    req["velocity_limit"] = json!({ "h": 0.5, "w": 0.01, "omega": 250.0 });
    assert_names(req, "/velocity_limit/omega", "jerk limit");
    // Rest to rest needs at least 4 ms; the paper's constant law does not.
    let mut req = kuka();
    req.as_object_mut().expect("object").remove("timing");
    req["duration"] = json!(0.2);
    req["sample_interval"] = json!(0.002);
    assert_names(req.clone(), "/sample_interval", "at least 0.004 s");
    req["timing"] = json!({ "law": "constant" });
    assert!(
        PlanRequest::from_value(&req)
            .expect("parses")
            .validate(&library(), &Limits::default())
            .is_ok()
    );
    let mut req = kuka();
    req["timing"] = json!({ "law": "rest_to_rest", "ramp": 20.0 });
    assert_names(req, "/timing/ramp", "<= 15");
    // Scaled limits are the ones the plan keeps.
    let mut req = kuka();
    req["duration"] = json!(2.0);
    req["acceleration_limit"] = json!({ "scale": 0.5 });
    let plan = body(&run(&req));
    let kept = plan["motion"]["max_accelerations"][0].as_f64();
    assert!(
        kept.is_some_and(|a| (a - 8.57 * 0.5).abs() < 1e-12),
        "{kept:?}"
    );
}

/// A sample is flagged when it is outside the band, whatever the accept rule took: on an
/// unreachable circle (below the base, where A2's limits keep the arm from pointing)
/// every sample, the start included, is outside it (recomputed with the independent
/// kinematics), and that is the count the summary gives.
#[test]
fn flagged_samples_are_the_samples_outside_the_band() {
    let mut req = kuka();
    req["path"]["center"] = json!(UNREACHABLE);
    req["path"]["diameter"] = json!(0.1);
    req["duration"] = json!(4.0);
    for algorithm in ["bas", "dls"] {
        let mut r = req.clone();
        r["solver"] = json!({ "algorithm": algorithm, "seed": 5, "max_rounds": 30 });
        let traj = run(&r);
        let plan = body(&traj);
        let arm = oracle::built_in("kuka-iiwa7-r800");
        let band = 1e-5;
        let samples = plan["samples"].as_array().expect("samples");
        let outside = samples
            .iter()
            .enumerate()
            .filter(|(k, s)| {
                let q: Vec<f64> = serde_json::from_value(s["joints"].clone()).expect("joints");
                let t = s["t"].as_f64().expect("t");
                (arm.position(&q) - oracle::target(&r, *k, t)).norm() > band
            })
            .count() as u64;
        let summary = traj.summary();
        assert_eq!(outside, samples.len() as u64, "{algorithm}");
        assert_eq!(summary.flagged_samples, outside, "{algorithm}");
        assert_eq!(
            summary.samples_within_band + summary.flagged_samples,
            samples.len() as u64
        );
    }
}
