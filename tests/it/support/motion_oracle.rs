//! The tests' independent checker of executable motion: what a controller would see of a
//! stream of setpoints. It differentiates the setpoints' positions by divided differences
//! (the robot at rest before the first and after the last, as a controller holds it),
//! and finds velocity, acceleration and jerk within the limits published in the robot
//! files (or the `joint_limits` given with a URDF), scaled by the request, and the
//! velocity limit φ(t) in force; it checks the setpoints' own velocities and
//! accelerations against the positions; and it measures the end effector's distance
//! from the target with the oracle's kinematics. Nothing here comes from the service's
//! motion code (no Ruckig, no quintics): a k-th divided difference of a motion is a
//! weighted mean of its k-th derivative, so a motion within its limits passes whatever
//! the interval, and one that steps in velocity or acceleration fails at 1 ms.

use super::oracle::{Arm, floats, target, velocity_limit};
use serde_json::Value;

/// What the checker measured of a stream.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotionChecked {
    /// Setpoints checked.
    pub setpoints: usize,
    /// Largest |velocity| / the limit in force (divided differences).
    pub velocity_ratio: f64,
    /// Largest |acceleration| / the acceleration limit.
    pub acceleration_ratio: f64,
    /// Largest |jerk| / the jerk limit.
    pub jerk_ratio: f64,
    /// Largest end-effector distance from the target (m).
    pub path_deviation: f64,
    /// The same from the steady-state window on, up to the path's end (m).
    pub steady_path_deviation: f64,
}

/// Per joint (acceleration, jerk) limits: the robot's, times the request's
/// `acceleration_limit.scale` and `jerk_limit.scale` (a number or one per joint).
pub fn dynamic_limits(request: &Value, arm: &Arm) -> Vec<(f64, f64)> {
    let factor = |key: &str, i: usize| match request.get(key).map(|l| &l["scale"]) {
        Some(Value::Array(v)) => v[i].as_f64().expect("factor"),
        Some(v) => v.as_f64().unwrap_or(1.0),
        None => 1.0,
    };
    arm.limits
        .iter()
        .enumerate()
        .map(|(i, l)| {
            (
                l.max_acceleration * factor("acceleration_limit", i),
                l.max_jerk * factor("jerk_limit", i),
            )
        })
        .collect()
}

/// A divided difference and a bound on its rounding error.
#[derive(Debug, Clone, Copy)]
struct Diff {
    value: f64,
    error: f64,
}

/// `(b − a) / span`, with the rounding of both and of the subtraction carried along.
fn divided(a: Diff, b: Diff, span: f64) -> Diff {
    let value = (b.value - a.value) / span;
    let error = (a.error + b.error + f64::EPSILON * (a.value.abs() + b.value.abs())) / span
        + f64::EPSILON * value.abs();
    Diff { value, error }
}

/// Checks the setpoints of one whole stream (from seq 0 to the final one) of a plan of
/// `request` on `arm`, and returns what it measured. Panics, naming the setpoint and the
/// joint, at the first limit broken.
///
/// A request with an `approach` must give its `duration` (the plan's, from its summary):
/// the path runs from then on, and before it only the limits are checked.
pub fn assert_motion(request: &Value, arm: &Arm, setpoints: &[Value]) -> MotionChecked {
    let ts = request["sample_interval"].as_f64().expect("Ts");
    let path_start = request.get("approach").map_or(0.0, |a| {
        a["duration"]
            .as_f64()
            .expect("the approach's duration, from the plan")
    });
    let duration = path_start + request["duration"].as_f64().expect("T");
    let steps = (duration / ts).round() as usize;
    let steady_from = path_start
        + request
            .get("steady_state_from")
            .and_then(Value::as_f64)
            .unwrap_or((duration - path_start) / 5.0);
    let dyn_limits = dynamic_limits(request, arm);
    let dof = arm.limits.len();
    assert!(
        setpoints.len() >= 3,
        "a stream has at least three setpoints"
    );
    let t: Vec<f64> = setpoints
        .iter()
        .map(|s| s["t"].as_f64().expect("t"))
        .collect();
    let q: Vec<Vec<f64>> = setpoints.iter().map(|s| floats(&s["joints"])).collect();
    let v: Vec<Vec<f64>> = setpoints.iter().map(|s| floats(&s["velocities"])).collect();
    let a: Vec<Vec<f64>> = setpoints
        .iter()
        .map(|s| floats(&s["accelerations"]))
        .collect();
    for (m, s) in setpoints.iter().enumerate() {
        assert_eq!(
            s["seq"].as_u64(),
            Some(m as u64),
            "setpoints in sequence from 0"
        );
        assert_eq!(q[m].len(), dof, "setpoint {m}: one position per joint");
    }
    assert_eq!(t[0], 0.0, "the first setpoint is at t = 0");
    let h = t[1] - t[0];
    for w in t.windows(2) {
        assert!(
            w[1] > w[0] && w[1] - w[0] <= h * (1.0 + 1e-9),
            "setpoint times {w:?}"
        );
    }
    let last = setpoints.len() - 1;
    for m in [0, last] {
        assert!(
            v[m].iter().chain(&a[m]).all(|&x| x == 0.0),
            "setpoint {m} is not at rest: {}",
            setpoints[m]
        );
    }
    for i in 0..dof {
        let settled = (q[last - 1][i] - q[last][i]).abs() <= 1e-12
            && v[last - 1][i].abs() <= 1e-9
            && a[last - 1][i].abs() <= 1e-6;
        assert!(
            settled,
            "joint {i} is not at rest before the final setpoint: {}",
            setpoints[last - 1]
        );
    }
    // The velocity limit in force over [ta, tb]: the highest of the steps it touches
    // (step k, from t_k to t_k+1, is held to φ(t_k); after the plan's end, the last step's).
    let step_of = |t: f64| ((t / ts + 1e-9).floor().max(0.0) as usize).min(steps - 1);
    let limit_over = |i: usize, ta: f64, tb: f64| {
        let (from, to) = (step_of(ta), step_of((tb - 1e-12).max(ta)));
        (from..=to)
            .map(|k| velocity_limit(request, arm, i, k as f64 * ts))
            .fold(0.0, f64::max)
    };
    // Rest padding: three setpoints before the first and after the last, one interval
    // apart, at the same positions.
    let mut times = vec![-3.0 * h, -2.0 * h, -h];
    times.extend(&t);
    times.extend([1.0, 2.0, 3.0].map(|n| t[last] + n * h));
    let mut checked = MotionChecked {
        setpoints: setpoints.len(),
        velocity_ratio: 0.0,
        acceleration_ratio: 0.0,
        jerk_ratio: 0.0,
        path_deviation: 0.0,
        steady_path_deviation: 0.0,
    };
    for i in 0..dof {
        let l = &arm.limits[i];
        let (acc, jerk) = dyn_limits[i];
        let mut pos: Vec<f64> = vec![q[0][i]; 3];
        pos.extend(q.iter().map(|x| x[i]));
        pos.extend([q[last][i]; 3]);
        let at = |n: usize| Diff {
            value: pos[n],
            error: 0.0,
        };
        let first = |n: usize| divided(at(n), at(n + 1), times[n + 1] - times[n]);
        let second = |n: usize| divided(first(n), first(n + 1), times[n + 2] - times[n]);
        let third = |n: usize| divided(second(n), second(n + 1), times[n + 3] - times[n]);
        let name = &l.name;
        for n in 0..times.len() - 1 {
            let (ta, tb) = (times[n], times[n + 1]);
            let vel = first(n);
            let limit = limit_over(i, ta.max(0.0), tb.max(0.0));
            checked.velocity_ratio = checked.velocity_ratio.max(vel.value.abs() / limit);
            assert!(
                vel.value.abs() <= limit * (1.0 + 1e-9) + vel.error,
                "joint {name}: velocity {} over [{ta}, {tb}] s, limit in force {limit}",
                vel.value
            );
            if n + 2 < times.len() {
                let acc_n = second(n);
                let value = 2.0 * acc_n.value;
                checked.acceleration_ratio = checked.acceleration_ratio.max(value.abs() / acc);
                assert!(
                    value.abs() <= acc * (1.0 + 1e-6) + 2.0 * acc_n.error,
                    "joint {name}: acceleration {value} around t = {tb} s, limit {acc}"
                );
            }
            if n + 3 < times.len() {
                let j = third(n);
                let value = 6.0 * j.value;
                checked.jerk_ratio = checked.jerk_ratio.max(value.abs() / jerk);
                assert!(
                    value.abs() <= jerk * (1.0 + 1e-6) + 6.0 * j.error,
                    "joint {name}: jerk {value} around t = {tb} s, limit {jerk}"
                );
            }
        }
        for m in 0..=last {
            assert!(
                q[m][i] >= l.min && q[m][i] <= l.max,
                "setpoint {m}: joint {name} = {} outside [{}, {}]",
                q[m][i],
                l.min,
                l.max
            );
            let limit = limit_over(i, (t[m] - 1e-9).max(0.0), t[m] + 1e-9);
            assert!(
                v[m][i].abs() <= limit * (1.0 + 1e-9),
                "setpoint {m}: joint {name} reports velocity {} over the limit {limit}",
                v[m][i]
            );
            assert!(
                a[m][i].abs() <= acc * (1.0 + 1e-6),
                "setpoint {m}: joint {name} reports acceleration {} over {acc}",
                a[m][i]
            );
        }
        // The reported velocities and accelerations are those of the positions: any
        // motion with |a| ≤ A moves by Δq with |Δq/Δt − (v₀+v₁)/2| ≤ A·Δt/4 between two
        // setpoints (the trapezoid rule's error bound), and likewise for v with the jerk.
        for m in 0..last {
            let dt = t[m + 1] - t[m];
            let dq = (q[m + 1][i] - q[m][i]) / dt;
            let rounding = 4.0 * f64::EPSILON * q[m][i].abs().max(1.0) / dt;
            assert!(
                (dq - (v[m][i] + v[m + 1][i]) / 2.0).abs()
                    <= acc * dt / 4.0 * (1.0 + 1e-6) + rounding,
                "setpoints {m}–{}: joint {name}'s velocities {} and {} are not its motion's (Δq/Δt = {dq})",
                m + 1,
                v[m][i],
                v[m + 1][i]
            );
            let dv = (v[m + 1][i] - v[m][i]) / dt;
            assert!(
                (dv - (a[m][i] + a[m + 1][i]) / 2.0).abs()
                    <= jerk * dt / 4.0 * (1.0 + 1e-6) + 1e-9 / dt,
                "setpoints {m}–{}: joint {name}'s accelerations {} and {} are not its motion's (Δv/Δt = {dv})",
                m + 1,
                a[m][i],
                a[m + 1][i]
            );
        }
    }
    for m in (0..=last).filter(|&m| t[m] >= path_start - 1e-9) {
        let tm = (t[m] - path_start).clamp(0.0, duration - path_start);
        let k = ((tm / ts).round() as usize).min(steps);
        let deviation = (arm.position(&q[m]) - target(request, k, tm)).norm();
        checked.path_deviation = checked.path_deviation.max(deviation);
        if t[m] >= steady_from - 1e-9 && t[m] <= duration + 1e-9 {
            checked.steady_path_deviation = checked.steady_path_deviation.max(deviation);
        }
    }
    checked
}
