//! The tests' independent checker of every guarantee a plan claims. It shares nothing
//! with the service's code paths: limits come from the robot files' published numbers
//! (read here from the JSON or URDF text), forward kinematics from chains built the URDF
//! way (joint origin xyz/rpy, then motion about or along the axis) from the
//! manufacturers' description packages, targets from the path equations of the request.
//! A plan is checked as served (its JSON body), so library and HTTP tests use one checker.

use nalgebra::{Isometry3, Point3, Translation3, Unit, UnitQuaternion, Vector3};
use serde_json::Value;
use std::f64::consts::{FRAC_PI_2, PI};

/// One element of a chain: a joint's `origin` (xyz, rpy) and axis, or a fixed placement.
#[derive(Debug, Clone, Copy)]
pub enum Element {
    /// Revolute: origin xyz, origin rpy, axis.
    Joint([f64; 3], [f64; 3], [f64; 3]),
    /// Prismatic: origin xyz, origin rpy, axis.
    Slide([f64; 3], [f64; 3], [f64; 3]),
    /// Fixed: xyz, rpy.
    Fixed([f64; 3], [f64; 3]),
}
use Element::{Fixed, Joint, Slide};

const Z: [f64; 3] = [0.0, 0.0, 1.0];
const NONE: [f64; 3] = [0.0; 3];

/// lbr-stack/lbr_fri_ros2_stack `lbr_description/urdf/iiwa7/iiwa7_description.xacro`,
/// `link_0` to `link_ee`.
pub const IIWA7: &[Element] = &[
    Joint([0.0, 0.0, 0.1475], NONE, Z),
    Joint([0.0, -0.0105, 0.1925], NONE, [0.0, 1.0, 0.0]),
    Joint([0.0, 0.0105, 0.2075], NONE, Z),
    Joint([0.0, 0.0105, 0.1925], NONE, [0.0, -1.0, 0.0]),
    Joint([0.0, -0.0105, 0.2075], NONE, Z),
    Joint([0.0, -0.0707, 0.1925], NONE, [0.0, 1.0, 0.0]),
    Joint([0.0, 0.0707, 0.091], NONE, Z),
    Fixed([0.0, 0.0, 0.035], NONE),
];

/// The same package's `iiwa14_description.xacro`.
pub const IIWA14: &[Element] = &[
    Joint([0.0, 0.0, 0.1475], NONE, Z),
    Joint([0.0, -0.01, 0.2125], NONE, [0.0, 1.0, 0.0]),
    Joint([0.0, 0.01, 0.228], NONE, Z),
    Joint([0.0, 0.0105, 0.192], NONE, [0.0, -1.0, 0.0]),
    Joint([0.0, -0.0105, 0.2075], NONE, Z),
    Joint([0.0, -0.0707, 0.1925], NONE, [0.0, 1.0, 0.0]),
    Joint([0.0, 0.0707, 0.091], NONE, Z),
    Fixed([0.0, 0.0, 0.035], NONE),
];

/// frankaemika/franka_ros `franka_description/robots/panda_arm.xacro`, `panda_link0` to
/// `panda_link8`.
pub const PANDA: &[Element] = &[
    Joint([0.0, 0.0, 0.333], NONE, Z),
    Joint(NONE, [-FRAC_PI_2, 0.0, 0.0], Z),
    Joint([0.0, -0.316, 0.0], [FRAC_PI_2, 0.0, 0.0], Z),
    Joint([0.0825, 0.0, 0.0], [FRAC_PI_2, 0.0, 0.0], Z),
    Joint([-0.0825, 0.384, 0.0], [-FRAC_PI_2, 0.0, 0.0], Z),
    Joint(NONE, [FRAC_PI_2, 0.0, 0.0], Z),
    Joint([0.088, 0.0, 0.0], [FRAC_PI_2, 0.0, 0.0], Z),
    Fixed([0.0, 0.0, 0.107], NONE),
];

/// `default_kinematics.yaml`'s roll, rounded there to 10 digits (π/2 + 3.3e-10).
#[allow(clippy::approx_constant)]
const UR_ROLL: f64 = 1.570_796_327;

/// ros-industrial/universal_robot `ur_description/urdf/inc/ur_macro.xacro` with
/// `config/ur5e/default_kinematics.yaml`, `base_link_inertia` (the controller's Base) to
/// `tool0`. The yaml keeps UR's calibration rounding (the roll above, z ≈ −2e-11 m); the
/// differences from the exact values are below 1e-9 m at the tool.
pub const UR5E: &[Element] = &[
    Joint([0.0, 0.0, 0.1625], NONE, Z),
    Joint(NONE, [UR_ROLL, 0.0, 0.0], Z),
    Joint([-0.425, 0.0, 0.0], NONE, Z),
    Joint([-0.3922, 0.0, 0.1333], NONE, Z),
    Joint(
        [0.0, -0.0997, -2.044881182297852e-11],
        [UR_ROLL, 0.0, 0.0],
        Z,
    ),
    Joint(
        [0.0, 0.0996, -2.042830148012698e-11],
        [1.570796326589793, PI, PI],
        Z,
    ),
    Fixed(NONE, [0.0, -FRAC_PI_2, -FRAC_PI_2]),
    Fixed(NONE, [FRAC_PI_2, 0.0, FRAC_PI_2]),
];

/// The paper's five-link planar arm: five 1 m links about z.
pub const FIVE_LINK: &[Element] = &[
    Joint(NONE, NONE, Z),
    Joint([1.0, 0.0, 0.0], NONE, Z),
    Joint([1.0, 0.0, 0.0], NONE, Z),
    Joint([1.0, 0.0, 0.0], NONE, Z),
    Joint([1.0, 0.0, 0.0], NONE, Z),
    Fixed([1.0, 0.0, 0.0], NONE),
];

/// URDF rpy, written out as the spec defines it: `Rz(yaw) · Ry(pitch) · Rx(roll)` about
/// fixed axes (deliberately not nalgebra's Euler helper, which the service uses).
fn rpy([r, p, y]: [f64; 3]) -> UnitQuaternion<f64> {
    UnitQuaternion::from_axis_angle(&Vector3::z_axis(), y)
        * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), p)
        * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), r)
}

fn place(xyz: [f64; 3], angles: [f64; 3]) -> Isometry3<f64> {
    Isometry3::from_parts(Translation3::new(xyz[0], xyz[1], xyz[2]), rpy(angles))
}

/// A joint's published limits, in rad or m (per second, s², s³).
#[derive(Debug, Clone, PartialEq)]
pub struct Limit {
    pub name: String,
    pub prismatic: bool,
    pub min: f64,
    pub max: f64,
    pub max_speed: Option<f64>,
    pub max_acceleration: f64,
    pub max_jerk: f64,
}

/// The README's stated defaults for a joint that declares no acceleration or jerk
/// (URDF without `joint_limits`): (acceleration, jerk) of a revolute and a prismatic
/// joint.
const DEFAULT_REVOLUTE: (f64, f64) = (5.0, 2500.0);
const DEFAULT_PRISMATIC: (f64, f64) = (1.0, 500.0);

/// A robot as the oracle knows it: its chain, its tool point and its joints' limits.
#[derive(Debug, Clone)]
pub struct Arm {
    pub chain: Vec<Element>,
    pub limits: Vec<Limit>,
}

impl Arm {
    /// The end-effector pose at `q`.
    pub fn pose(&self, q: &[f64]) -> Isometry3<f64> {
        let mut t = Isometry3::identity();
        let mut q = q.iter();
        for e in &self.chain {
            match *e {
                Joint(xyz, angles, axis) => {
                    t *= place(xyz, angles);
                    let axis = Unit::new_normalize(Vector3::from(axis));
                    t *= UnitQuaternion::from_axis_angle(
                        &axis,
                        *q.next().expect("a value per joint"),
                    );
                }
                Slide(xyz, angles, axis) => {
                    t *= place(xyz, angles);
                    let d = Vector3::from(axis).normalize() * *q.next().expect("a value per joint");
                    t *= Translation3::from(d);
                }
                Fixed(xyz, angles) => t *= place(xyz, angles),
            }
        }
        t
    }

    /// The end-effector position at `q`.
    pub fn position(&self, q: &[f64]) -> Vector3<f64> {
        (self.pose(q) * Point3::origin()).coords
    }

    /// Applies a `joint_limits.yaml`'s `joint_limits` map (ros2_control's meaning: each
    /// limit where its `has_…` flag is true; the deceleration limit caps the
    /// acceleration; position and speed only narrow).
    pub fn apply_joint_limits(&mut self, entries: &Value) {
        for l in &mut self.limits {
            let Some(e) = entries.get(&l.name) else {
                continue;
            };
            let given = |flag: &str, key: &str| {
                (e.get(flag).and_then(Value::as_bool) == Some(true))
                    .then(|| e[key].as_f64().expect("a number"))
            };
            if let Some(a) = given("has_acceleration_limits", "max_acceleration") {
                l.max_acceleration = a;
            }
            if let Some(d) = given("has_deceleration_limits", "max_deceleration") {
                l.max_acceleration = l.max_acceleration.min(d);
            }
            if let Some(j) = given("has_jerk_limits", "max_jerk") {
                l.max_jerk = j;
            }
            if let Some(v) = given("has_velocity_limits", "max_velocity") {
                l.max_speed = Some(l.max_speed.map_or(v, |u| u.min(v)));
            }
            if let (Some(lo), Some(hi)) = (
                given("has_position_limits", "min_position"),
                given("has_position_limits", "max_position"),
            ) {
                (l.min, l.max) = (l.min.max(lo), l.max.min(hi));
            }
        }
    }

    /// The arm a request's `robot` member names or describes.
    pub fn of(robot: &Value) -> Arm {
        match robot {
            Value::String(id) => built_in(id),
            Value::Object(o) if o.contains_key("urdf") => {
                let mut arm = from_urdf(
                    o["urdf"].as_str().expect("urdf text"),
                    o.get("base_link").and_then(Value::as_str),
                    o.get("tip_link").and_then(Value::as_str),
                    o.get("tip_offset").map(point),
                );
                if let Some(entries) = o.get("joint_limits") {
                    arm.apply_joint_limits(entries);
                }
                arm
            }
            Value::Object(o) => {
                // An inline robot file: the oracle knows the built-in chains by id.
                let mut arm = built_in(o["id"].as_str().expect("id"));
                arm.limits = file_limits(robot);
                arm
            }
            other => panic!("not a robot: {other}"),
        }
    }
}

fn point(v: &Value) -> [f64; 3] {
    let a = v.as_array().expect("3 numbers");
    [0, 1, 2].map(|i| a[i].as_f64().expect("number"))
}

/// A built-in robot: its chain above, its limits from `robots/<id>.json`.
pub fn built_in(id: &str) -> Arm {
    let chain = match id {
        "kuka-iiwa7-r800" => IIWA7,
        "kuka-iiwa14-r820" => IIWA14,
        "franka-panda" => PANDA,
        "ur5e" => UR5E,
        "five-link-planar" => FIVE_LINK,
        other => panic!("the oracle has no chain for '{other}'"),
    };
    let text = std::fs::read_to_string(format!("{}/robots/{id}.json", env!("CARGO_MANIFEST_DIR")))
        .expect("robot file");
    Arm {
        chain: chain.to_vec(),
        limits: file_limits(&serde_json::from_str(&text).expect("robot file JSON")),
    }
}

/// The limits a robot file publishes, each in degrees or in radians.
pub fn file_limits(file: &Value) -> Vec<Limit> {
    let either = |j: &Value, deg: &str, rad: &str| {
        j.get(deg)
            .and_then(Value::as_f64)
            .map(f64::to_radians)
            .or_else(|| j.get(rad).and_then(Value::as_f64))
    };
    file["joints"]
        .as_array()
        .expect("joints")
        .iter()
        .map(|j| Limit {
            name: j["name"].as_str().expect("name").to_owned(),
            prismatic: false,
            min: either(j, "min_deg", "min_rad").expect("min"),
            max: either(j, "max_deg", "max_rad").expect("max"),
            max_speed: either(j, "max_speed_deg_s", "max_speed_rad_s"),
            max_acceleration: either(j, "max_acceleration_deg_s2", "max_acceleration_rad_s2")
                .unwrap_or(DEFAULT_REVOLUTE.0),
            max_jerk: either(j, "max_jerk_deg_s3", "max_jerk_rad_s3").unwrap_or(DEFAULT_REVOLUTE.1),
        })
        .collect()
}

/// One `<joint>` of a URDF, as the spec reads it.
#[derive(Debug, Clone, Default)]
struct UrdfJoint {
    name: String,
    kind: String,
    parent: String,
    child: String,
    xyz: [f64; 3],
    rpy: [f64; 3],
    axis: [f64; 3],
    lower: f64,
    upper: f64,
    velocity: f64,
}

fn triple(s: &str) -> [f64; 3] {
    let v: Vec<f64> = s
        .split_whitespace()
        .map(|x| x.parse().expect("number"))
        .collect();
    [v[0], v[1], v[2]]
}

/// The chain of a URDF from `base` (default the root) to `tip` (default the only leaf).
pub fn from_urdf(text: &str, base: Option<&str>, tip: Option<&str>, tool: Option<[f64; 3]>) -> Arm {
    use xml::reader::{EventReader, XmlEvent};
    let mut joints: Vec<UrdfJoint> = Vec::new();
    let mut links = Vec::new();
    let mut current: Option<UrdfJoint> = None;
    for event in EventReader::new(text.as_bytes()) {
        match event.expect("XML") {
            XmlEvent::StartElement {
                name, attributes, ..
            } => {
                let attr = |k: &str| {
                    attributes
                        .iter()
                        .find(|a| a.name.local_name == k)
                        .map(|a| a.value.clone())
                };
                match name.local_name.as_str() {
                    "link" if current.is_none() => links.push(attr("name").expect("link name")),
                    "joint" if current.is_none() => {
                        current = Some(UrdfJoint {
                            name: attr("name").expect("joint name"),
                            kind: attr("type").expect("joint type"),
                            axis: [1.0, 0.0, 0.0],
                            ..UrdfJoint::default()
                        })
                    }
                    tag => {
                        if let Some(j) = current.as_mut() {
                            match tag {
                                "parent" => j.parent = attr("link").expect("parent"),
                                "child" => j.child = attr("link").expect("child"),
                                "origin" => {
                                    j.xyz = attr("xyz").map_or(NONE, |s| triple(&s));
                                    j.rpy = attr("rpy").map_or(NONE, |s| triple(&s));
                                }
                                "axis" => j.axis = attr("xyz").map_or(j.axis, |s| triple(&s)),
                                "limit" => {
                                    let num =
                                        |k| attr(k).map_or(0.0, |s| s.parse().expect("number"));
                                    j.lower = num("lower");
                                    j.upper = num("upper");
                                    j.velocity = num("velocity");
                                }
                                _ => {}
                            }
                        }
                    }
                }
            }
            XmlEvent::EndElement { name } if name.local_name == "joint" => {
                if let Some(j) = current.take() {
                    joints.push(j);
                }
            }
            _ => {}
        }
    }
    let is_child = |l: &String| joints.iter().any(|j| &j.child == l);
    let is_parent = |l: &String| joints.iter().any(|j| &j.parent == l);
    let base = base.map_or_else(
        || links.iter().find(|l| !is_child(l)).expect("a root").clone(),
        str::to_owned,
    );
    let tip = tip.map_or_else(
        || {
            links
                .iter()
                .find(|l| !is_parent(l))
                .expect("a leaf")
                .clone()
        },
        str::to_owned,
    );
    let mut path = Vec::new();
    let mut at = tip;
    while at != base {
        let j = joints
            .iter()
            .find(|j| j.child == at)
            .expect("a parent joint");
        path.push(j.clone());
        at = j.parent.clone();
    }
    path.reverse();
    let mut chain = Vec::new();
    let mut limits = Vec::new();
    for j in path {
        match j.kind.as_str() {
            "fixed" => chain.push(Fixed(j.xyz, j.rpy)),
            kind => {
                let (min, max) = if kind == "continuous" {
                    (f64::NEG_INFINITY, f64::INFINITY)
                } else {
                    (j.lower, j.upper)
                };
                chain.push(if kind == "prismatic" {
                    Slide(j.xyz, j.rpy, j.axis)
                } else {
                    Joint(j.xyz, j.rpy, j.axis)
                });
                let prismatic = kind == "prismatic";
                let (max_acceleration, max_jerk) = if prismatic {
                    DEFAULT_PRISMATIC
                } else {
                    DEFAULT_REVOLUTE
                };
                limits.push(Limit {
                    name: j.name,
                    prismatic,
                    min,
                    max,
                    max_speed: (j.velocity > 0.0).then_some(j.velocity),
                    max_acceleration,
                    max_jerk,
                });
            }
        }
    }
    if let Some(t) = tool {
        chain.push(Fixed(t, NONE));
    }
    Arm { chain, limits }
}

/// The path time at time `t` under the request's time law, written from its definition
/// (README, "Time laws"): `constant` is `τ = t`; `rest_to_rest` (the default, except for
/// `samples` paths) moves at speed `c·(3u² − 2u³)` over each ramp of length `r` (`u` the
/// fraction of the ramp gone, mirrored at the end) and `c` in between, `c` such that
/// `τ(T) = T`. The speed is integrated here with Simpson's rule, exact for it.
pub fn progress(request: &Value, t: f64) -> f64 {
    let duration = request["duration"].as_f64().expect("duration");
    let timing = request.get("timing");
    let law = timing.and_then(|l| l["law"].as_str());
    let samples_path = request["path"]["type"] == "samples";
    if law == Some("constant") || (law.is_none() && samples_path) {
        return t;
    }
    let ramp = timing
        .and_then(|l| l.get("ramp"))
        .and_then(Value::as_f64)
        .unwrap_or((duration / 4.0).min(1.0));
    let c = duration / (duration - ramp);
    let speed = |x: f64| {
        let u = if x < ramp {
            x / ramp
        } else if x > duration - ramp {
            (duration - x) / ramp
        } else {
            1.0
        };
        c * (3.0 * u * u - 2.0 * u * u * u)
    };
    let t = t.clamp(0.0, duration);
    // Simpson's rule on each stretch where the speed is one polynomial.
    let simpson =
        |a: f64, b: f64| (b - a) / 6.0 * (speed(a) + 4.0 * speed(0.5 * (a + b)) + speed(b));
    let mut tau = 0.0;
    let mut at = 0.0;
    for edge in [ramp, duration - ramp, duration] {
        let to = edge.min(t);
        if to > at {
            tau += simpson(at, to);
            at = to;
        }
    }
    tau
}

/// The target of a request's path at sample `k`, time `t` (eq. 14 and the other kinds,
/// at the time law's progress).
pub fn target(request: &Value, k: usize, t: f64) -> Vector3<f64> {
    let tau = progress(request, t);
    let ts = request["sample_interval"].as_f64().expect("Ts");
    let path = &request["path"];
    if path["type"] == "samples" {
        let points = points(path);
        let u = tau / ts;
        if (u - k as f64).abs() < 1e-9 {
            return points[k.min(points.len() - 1)];
        }
        let j = (u.floor() as usize).min(points.len() - 1);
        let frac = u - j as f64;
        return match points.get(j + 1) {
            Some(b) => points[j] + (b - points[j]) * frac,
            None => points[j],
        };
    }
    geometric(request, tau)
}

/// A path's `points`.
fn points(path: &Value) -> Vec<Vector3<f64>> {
    path["points"]
        .as_array()
        .expect("points")
        .iter()
        .map(|p| Vector3::from(point(p)))
        .collect()
}

/// The path's point at path time `tau`.
fn geometric(request: &Value, t: f64) -> Vector3<f64> {
    let path = &request["path"];
    let v = |key: &str| Vector3::from(point(&path[key]));
    let duration = request["duration"].as_f64().expect("duration");
    match path["type"].as_str().expect("path type") {
        "circle" => {
            let (a, b) = (v("a").normalize(), v("b").normalize());
            let r = path["diameter"].as_f64().expect("diameter") / 2.0;
            let period = path
                .get("period")
                .and_then(Value::as_f64)
                .unwrap_or(duration);
            let angle = 2.0 * PI * t / period;
            v("center") + a * r * angle.cos() + b * r * angle.sin()
        }
        "line" => v("from") + (v("to") - v("from")) * (t / duration).min(1.0),
        "polyline" => {
            let points = points(path);
            let times = floats(&path["times"]);
            if t <= times[0] {
                return points[0];
            }
            for i in 1..times.len() {
                if t < times[i] {
                    let u = (t - times[i - 1]) / (times[i] - times[i - 1]);
                    return points[i - 1] + (points[i] - points[i - 1]) * u;
                }
            }
            points[points.len() - 1]
        }
        other => panic!("unknown path type {other}"),
    }
}

/// The velocity limit of joint `i` at time `t`: `min(φ(t)·scale_i, max_speed_i)`, φ of
/// eq. 7 from the request.
pub fn velocity_limit(request: &Value, arm: &Arm, i: usize, t: f64) -> f64 {
    let v = &request["velocity_limit"];
    let num = |k: &str| v.get(k).and_then(Value::as_f64).unwrap_or(0.0);
    let phi = num("h") + num("w") * (num("omega") * t).sin();
    let scale = v.get("scale").and_then(|s| s[i].as_f64()).unwrap_or(1.0);
    let limit = phi * scale;
    arm.limits[i].max_speed.map_or(limit, |c| limit.min(c))
}

/// What the oracle measured of a plan.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Checked {
    /// Samples.
    pub samples: usize,
    /// Largest |p_d − f(q)| over every sample, recomputed (m).
    pub max_error: f64,
    /// The same from the steady-state window on (m).
    pub steady_max_error: f64,
}

/// A JSON array of numbers; a `null` (a NaN on the wire) fails the test.
pub fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .expect("array")
        .iter()
        .map(|x| x.as_f64().expect("a number, never null"))
        .collect()
}

/// Checks a plan (its JSON body) against what `request` asks, with nothing taken from
/// the plan's own claims: every joint inside its published limits; every step within
/// `Ts` times the velocity limit in force; every reported position, target and error
/// equal to the oracle's to 1e-9 m; the workspace, when asked; no number missing. Returns
/// the oracle's own errors for accuracy checks.
pub fn assert_plan(request: &Value, plan: &Value) -> Checked {
    let arm = Arm::of(&request["robot"]);
    let ts = request["sample_interval"].as_f64().expect("Ts");
    let duration = request["duration"].as_f64().expect("T");
    let samples = plan["samples"].as_array().expect("samples");
    let expected = (duration / ts).round() as usize + 1;
    assert_eq!(samples.len(), expected, "T/Ts + 1 samples");
    let steady_from = request
        .get("steady_state_from")
        .and_then(Value::as_f64)
        .unwrap_or(duration / 5.0);
    let mut checked = Checked {
        samples: samples.len(),
        max_error: 0.0,
        steady_max_error: 0.0,
    };
    let mut previous: Option<Vec<f64>> = None;
    for (k, s) in samples.iter().enumerate() {
        let t = k as f64 * ts;
        let q = floats(&s["joints"]);
        assert_eq!(q.len(), arm.limits.len(), "sample {k}: one value per joint");
        for (i, l) in arm.limits.iter().enumerate() {
            assert!(
                q[i] >= l.min && q[i] <= l.max,
                "sample {k}: joint {} = {} outside its published [{}, {}]",
                l.name,
                q[i],
                l.min,
                l.max
            );
        }
        if let Some(prev) = &previous {
            for i in 0..q.len() {
                let allowed = ts * velocity_limit(request, &arm, i, t - ts);
                let step = (q[i] - prev[i]).abs();
                assert!(
                    step <= allowed,
                    "step into sample {k}: joint {} moves {step}, Ts·limit allows {allowed}",
                    arm.limits[i].name
                );
            }
        }
        let p = arm.position(&q);
        let goal = target(request, k, t);
        let error = (goal - p).norm();
        let close = |a: Vector3<f64>, b: &Value, what: &str| {
            let b = Vector3::from(point(b));
            assert!(
                (a - b).norm() < 1e-9,
                "sample {k}: {what} {b} is not the oracle's {a}"
            );
        };
        close(p, &s["position"], "reported position");
        close(goal, &s["target"], "reported target");
        let reported = s["error"].as_f64().expect("error");
        assert!(
            (reported - error).abs() < 1e-9,
            "sample {k}: error {reported} vs {error}"
        );
        if let Some(ws) = request.get("workspace") {
            let (lo, hi) = (point(&ws["min"]), point(&ws["max"]));
            for ax in 0..3 {
                assert!(
                    p[ax] >= lo[ax] - 1e-12 && p[ax] <= hi[ax] + 1e-12,
                    "sample {k} leaves the workspace on axis {ax}: {}",
                    p[ax]
                );
            }
        }
        checked.max_error = checked.max_error.max(error);
        if t >= steady_from - 1e-9 {
            checked.steady_max_error = checked.steady_max_error.max(error);
        }
        previous = Some(q);
    }
    checked
}
