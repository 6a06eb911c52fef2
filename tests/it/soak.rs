//! Random plan requests through HTTP, each answer held to what it promises: every
//! executable `201` streams to its `end` at 4 ms and at 1 ms within every limit, its
//! velocities those of its positions (read to the end by the independent motion
//! oracle), and its `joint_trajectory` answers 200; every `201` marked not executable
//! is refused by its stream and its `joint_trajectory` before the first setpoint; no
//! answer is a 5xx. The cases cover every built-in robot and a URDF robot, every
//! algorithm, both time laws, Ts from 4 ms to 0.2 s, circles from starts near the joint
//! limits, orientation on and off, with and without a redundancy objective.
//!
//! CI runs [`CI_CASES`] short ones. The soak proper is
//! `cargo test --release soak_10000 -- --ignored --nocapture` (`BASPLAN_SOAK_CASES` and
//! `BASPLAN_SOAK_SEED` change its count and its draw, `BASPLAN_SOAK_SECONDS` bounds its
//! time, `BASPLAN_TEST_TIMEOUT_S` its clients' patience; durations up to 400 s); both
//! print the count of each outcome.

use crate::motion::ndjson_setpoints;
use crate::support::api::client;
use crate::support::motion_oracle::assert_motion;
use crate::support::oracle::{self, Arm};
use crate::support::requests::{BUILT_IN_IDS, data, library};
use crate::support::server::{Server, config};
use nalgebra::{Unit, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::{Value, json};
use std::collections::BTreeMap;
use std::time::{Duration, Instant};

/// Cases in CI's run.
const CI_CASES: usize = 200;

/// What one case is drawn within.
#[derive(Debug, Clone, Copy)]
struct Bounds {
    /// Longest duration (s).
    duration: f64,
    /// Most samples of a population method's plan (they cost a population per sample).
    population_samples: f64,
    /// Most samples of any plan.
    samples: f64,
}

const CI: Bounds = Bounds {
    duration: 8.0,
    population_samples: 150.0,
    samples: 800.0,
};

const SOAK: Bounds = Bounds {
    duration: 400.0,
    population_samples: 300.0,
    samples: 100_000.0,
};

/// The SCARA of `tests/data/robots/` inline, with its `joint_limits.yaml`.
fn scara() -> Value {
    let limits = serde_yaml_ng::from_str::<Value>(&data("robots/scara-lift.joint_limits.yaml"))
        .expect("yaml")["joint_limits"]
        .clone();
    json!({"urdf": data("robots/scara-lift.urdf"), "joint_limits": limits})
}

/// A start configuration: each joint somewhere inside its limits, one of them at times
/// within a few hundredths of a degree of one.
fn start(rng: &mut ChaCha8Rng, limits: &[(f64, f64)]) -> Vec<f64> {
    let hug = rng
        .random_bool(0.4)
        .then(|| rng.random_range(0..limits.len()));
    limits
        .iter()
        .enumerate()
        .map(|(i, &(lo, hi))| {
            let f = if hug == Some(i) {
                let edge: f64 = rng.random_range(0.9990..0.99999);
                if rng.random_bool(0.5) {
                    edge
                } else {
                    1.0 - edge
                }
            } else {
                rng.random_range(0.05..0.95)
            };
            lo + f * (hi - lo)
        })
        .collect()
}

/// Case `n` of a draw: the request, and the oracle's arm for it.
fn case(rng: &mut ChaCha8Rng, bounds: Bounds) -> (Value, Arm) {
    let pick = rng.random_range(0..=BUILT_IN_IDS.len());
    let (robot, arm, limits, spatial, redundant) = match BUILT_IN_IDS.get(pick) {
        Some(&id) => {
            let r = library().get(id).expect("robot");
            let limits: Vec<(f64, f64)> = r.joints().iter().map(|j| (j.min, j.max)).collect();
            let spatial = r.dof() >= 6;
            (
                json!(id),
                oracle::built_in(id),
                limits,
                spatial,
                r.dof() > 6,
            )
        }
        None => {
            let robot = scara();
            let mut arm = Arm::of(&robot);
            arm.apply_joint_limits(&robot["joint_limits"]);
            let limits = arm.limits.iter().map(|l| (l.min, l.max)).collect();
            (robot, arm, limits, false, false)
        }
    };
    let q = start(rng, &limits);
    let tip = arm.position(&q);
    // A circle through the start's tip, in a random plane (the planar arm's own plane
    // for the five-link arm).
    let (a, b) = if pick == 0 {
        (Vector3::x(), Vector3::y())
    } else {
        let axis = Unit::new_normalize(Vector3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(0.1..1.0),
        ));
        let turn =
            UnitQuaternion::from_axis_angle(&axis, rng.random_range(0.0..std::f64::consts::TAU));
        (turn * Vector3::x(), turn * Vector3::y())
    };
    let r: f64 = rng.random_range(0.01..0.08);
    let center = tip - a * r;
    let ts = 10f64.powf(rng.random_range((0.004f64).log10()..(0.2f64).log10()));
    let algorithm = ["bas", "dls", "ga", "pso", "firefly", "qpso"][rng.random_range(0..6)];
    let most = if matches!(algorithm, "bas" | "dls") {
        bounds.samples
    } else {
        bounds.population_samples
    };
    // Log-uniform from four samples to the longest: most cases are short, some last
    // minutes.
    let longest = (bounds.duration.min(most * ts) / ts).max(4.0);
    let u: f64 = rng.random();
    let samples = 4f64.powf(1.0 - u) * longest.powf(u);
    let samples = samples.round().clamp(4.0, longest);
    let duration = samples * ts;
    let period = rng.random_range(0.5..2.0) * duration;
    let h: f64 = rng.random_range(0.3..2.0);
    let mut req = json!({
        "robot": robot,
        "path": {"type": "circle", "center": [center.x, center.y, center.z], "diameter": 2.0 * r,
                 "a": [a.x, a.y, a.z], "b": [b.x, b.y, b.z], "period": period},
        "duration": duration,
        "sample_interval": ts,
        "velocity_limit": {"h": h, "w": rng.random_range(0.0..0.3) * h, "omega": rng.random_range(0.0..2.0)},
        "initial_joints": q,
        "solver": {"algorithm": algorithm, "seed": rng.random_range(0..1u64 << 40)},
    });
    if rng.random_bool(0.5) {
        req["timing"] = json!({"law": "constant"});
    }
    if spatial && rng.random_bool(0.3) {
        req["path"]["orientation"] = json!({"type": "hold"});
    }
    if redundant && rng.random_bool(0.3) {
        let objective = ["least_motion", "joint_centering", "limit_margin"][rng.random_range(0..3)];
        req["redundancy"] = json!({"objective": objective});
    }
    (req, arm)
}

/// The outcome of one case, by name, with its counts.
type Counts = BTreeMap<&'static str, usize>;

/// Runs case `req` on `server`; returns its outcome's name.
fn run_case(server: &Server, req: &Value, arm: &Arm) -> &'static str {
    let resp = client()
        .post(server.url("/v1/plans?fields=summary"))
        .header("Content-Type", "application/json")
        .body(req.to_string())
        .send()
        .expect("POST");
    let status = resp.status().as_u16();
    let body: Value = resp.json().expect("JSON answer");
    assert!(status < 500, "{status} for {req}: {body}");
    if status == 422 {
        return "422 refused up front";
    }
    assert_eq!(status, 201, "{req}: {body}");
    let id = body["id"].as_str().expect("id");
    let get = |path: String| {
        client()
            .get(server.url(&path))
            .send()
            .expect("GET")
            .status()
            .as_u16()
    };
    let trajectory = format!("/v1/plans/{id}/joint_trajectory");
    if body["summary"]["executable"] == false {
        assert_eq!(get(format!("/v1/plans/{id}/stream")), 409, "{req}");
        assert_eq!(get(trajectory), 409, "{req}");
        let reason = body["summary"]["not_executable"]["reason"].as_str();
        return if reason.is_some_and(|r| r.contains("no profile")) {
            "201 not executable (no profile within the limits), refused before the first setpoint"
        } else {
            "201 not executable (the motion lags the path), refused before the first setpoint"
        };
    }
    assert_eq!(body["summary"]["executable"], true, "{body}");
    for interval in [0.004, 0.001] {
        let path = format!("/v1/plans/{id}/stream?pace=asap&interval={interval}&batch=1000");
        let (_, setpoints) = ndjson_setpoints(server, "GET", &path, None);
        assert_motion(req, arm, &setpoints);
    }
    assert_eq!(get(trajectory), 200, "{req}");
    if body["summary"]["flagged_samples"].as_u64() > Some(0) {
        "201 executable with flagged samples, streamed to the end at 4 ms and 1 ms"
    } else {
        "201 executable, streamed to the end at 4 ms and 1 ms"
    }
}

/// `cases` cases of the draw `seed` within `bounds`, or as many as `budget` leaves time
/// for; prints and returns their counts.
fn soak(cases: usize, seed: u64, bounds: Bounds, budget: Duration) -> Counts {
    let server = Server::start(config());
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut counts = Counts::new();
    let started = Instant::now();
    for n in 0..cases {
        if started.elapsed() > budget {
            println!("soak: the time budget ended the draw after {n} of {cases} cases");
            break;
        }
        let (req, arm) = case(&mut rng, bounds);
        let run = std::panic::AssertUnwindSafe(|| run_case(&server, &req, &arm));
        let outcome = std::panic::catch_unwind(run).unwrap_or_else(|e| {
            eprintln!("soak: case {n} of seed {seed} failed; its request:\n{req}");
            std::panic::resume_unwind(e)
        });
        *counts.entry(outcome).or_default() += 1;
        if (n + 1) % 100 == 0 {
            eprintln!("soak: {} of {cases}: {counts:?}", n + 1);
        }
    }
    let done: usize = counts.values().sum();
    println!(
        "soak: {done} requests (seed {seed}) in {:.0} s:",
        started.elapsed().as_secs_f64()
    );
    for (outcome, count) in &counts {
        println!("  {count:>6}  {outcome}");
    }
    counts
}

#[test]
fn random_requests_are_executable_to_their_end_or_refused_up_front() {
    let counts = soak(CI_CASES, 1, CI, Duration::MAX);
    assert_eq!(counts.values().sum::<usize>(), CI_CASES);
}

#[test]
#[ignore = "the soak: hours; run with --ignored"]
fn soak_10000() {
    let var = |name: &str, default: u64| {
        std::env::var(name)
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(default)
    };
    let cases = var("BASPLAN_SOAK_CASES", 10_000) as usize;
    let budget = Duration::from_secs(var("BASPLAN_SOAK_SECONDS", u64::MAX / 4));
    soak(cases, var("BASPLAN_SOAK_SEED", 2026), SOAK, budget);
}
