//! The plan request as clients write it (JSON), before validation. Every number is a
//! plain `f64` or integer here; [`super::validate`] turns a request into a [`super::Task`]
//! or a list of field errors. Unknown fields are rejected so that a misspelt parameter
//! is an error rather than a silently ignored default.

use crate::json::JsonError;
use crate::robot::{RobotDescription, UrdfRobot};
use crate::solve::{RedundancyRequest, SolverRequest};
use crate::validation::{ValidationError, in_json_words, json_pointer};
use serde::de::{self, MapAccess, Visitor};
use serde::{Deserialize, Deserializer, Serialize};
use std::fmt;

/// A request to plan one trajectory.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[cfg_attr(feature = "server", derive(utoipa::ToSchema))]
pub struct PlanRequest {
    /// A built-in robot by id, an inline robot in the `robots/` file schema, or a URDF.
    pub robot: RobotRef,
    /// The desired end-effector path.
    pub path: PathRequest,
    /// Total time T (s).
    pub duration: f64,
    /// Sample interval Ts (s); the plan has `T/Ts + 1` samples.
    pub sample_interval: f64,
    /// The velocity limit φ(t) of eq. 7.
    pub velocity_limit: VelocityLimitRequest,
    /// Optional Cartesian workspace box (eq. 5).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub workspace: Option<WorkspaceRequest>,
    /// Start configuration (rad); default the robot's home pose.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub initial_joints: Option<Vec<f64>>,
    /// Start of the steady-state window for the summary (s), at most T; default a fifth of T.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub steady_state_from: Option<f64>,
    /// Which solver, its seed and parameters; defaults to BAS with the paper's settings.
    #[serde(default)]
    pub solver: SolverRequest,
    /// How the path's progress runs over [0, T]: `rest_to_rest` (the default, except for
    /// `samples` paths) ramps it up from rest and down to rest; `constant` is eq. 14 as
    /// the paper has it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub timing: Option<TimingRequest>,
    /// Scales the robot's acceleration limits down (MoveIt's scaling-factor habit).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub acceleration_limit: Option<LimitScaleRequest>,
    /// Scales the robot's jerk limits down.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub jerk_limit: Option<LimitScaleRequest>,
    /// What a redundant arm's spare freedom is used for, once each sample is within its
    /// bands; default nothing (the solver's own choice).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub redundancy: Option<RedundancyRequest>,
    /// A rest-to-rest move from `initial_joints` to the path's first pose, prepended to
    /// the plan, so that a start off the path need not be one on it. The path then runs
    /// from the approach's end.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub approach: Option<ApproachRequest>,
}

/// The approach to the path's first pose.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[cfg_attr(feature = "server", derive(utoipa::ToSchema))]
pub struct ApproachRequest {
    /// How long the approach takes (s), rounded up to a whole number of sample
    /// intervals; default the shortest within every limit. A duration shorter than that
    /// is refused, naming the shortest.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub duration: Option<f64>,
}

/// The time law of the path's progress.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "law", rename_all = "snake_case", deny_unknown_fields)]
#[cfg_attr(feature = "server", derive(utoipa::ToSchema))]
pub enum TimingRequest {
    /// The same geometric path over the same [0, T], its progress ramping up from rest
    /// over `ramp` seconds and down to rest over the last `ramp` seconds (zero path
    /// speed and acceleration at both ends), at constant speed in between.
    RestToRest {
        /// Length of each ramp (s), at most T/2; default the smaller of 1 s and T/4.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        ramp: Option<f64>,
    },
    /// The path's own time: eq. 14 unchanged, full speed from t = 0 to T.
    Constant,
}

/// A factor on the robot's limits: one for every joint, or one per joint.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[cfg_attr(feature = "server", derive(utoipa::ToSchema))]
pub struct LimitScaleRequest {
    /// In (0, 1]: a number for every joint, or an array with one per joint.
    pub scale: Scale,
}

/// One factor, or one per joint.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
#[cfg_attr(feature = "server", derive(utoipa::ToSchema))]
pub enum Scale {
    /// The same factor for every joint.
    All(f64),
    /// One factor per joint, base first.
    PerJoint(Vec<f64>),
}

/// A robot named by id, described inline, or given as URDF.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
#[cfg_attr(feature = "server", derive(utoipa::ToSchema))]
pub enum RobotRef {
    /// Id of a built-in robot.
    Id(String),
    /// A full description, as in `robots/*.json`.
    Inline(Box<RobotDescription>),
    /// A URDF document with the chain to plan (an object with a `urdf` member).
    Urdf(Box<UrdfRobot>),
}

impl<'de> Deserialize<'de> for RobotRef {
    /// A string is an id; an object with a `urdf` member is a URDF robot, any other object
    /// a description. [`PlanRequest::from_value`] recovers the position of an error inside
    /// the object, which buffering loses.
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct RefVisitor;
        impl<'de> Visitor<'de> for RefVisitor {
            type Value = RobotRef;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a robot id string, a robot description object or a URDF object")
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<RobotRef, E> {
                Ok(RobotRef::Id(v.to_owned()))
            }
            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<RobotRef, A::Error> {
                let object =
                    serde_json::Map::deserialize(de::value::MapAccessDeserializer::new(map))?;
                robot_object(serde_json::Value::Object(object)).map_err(de::Error::custom)
            }
        }
        d.deserialize_any(RefVisitor)
    }
}

/// An inline robot object as the variant its members say it is.
fn robot_object(value: serde_json::Value) -> serde_json::Result<RobotRef> {
    Ok(if UrdfRobot::describes(&value) {
        RobotRef::Urdf(Box::new(serde_json::from_value(value)?))
    } else {
        RobotRef::Inline(Box::new(serde_json::from_value(value)?))
    })
}

/// A path as requested, by `type`: a circle (eq. 14), a line, a timed polyline, or one
/// target per sample.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case")]
#[cfg_attr(feature = "server", derive(utoipa::ToSchema))]
pub enum PathRequest {
    /// Eq. 14 circle.
    Circle(CircleRequest),
    /// Straight line at constant speed over the duration.
    Line(LineRequest),
    /// Timed vertices, linear in between.
    Polyline(PolylineRequest),
    /// One explicit target per sample (`T/Ts + 1` of them).
    Samples(SamplesRequest),
}

impl PathRequest {
    /// The orientation the path asks, if any.
    pub fn orientation(&self) -> Option<&OrientationRequest> {
        match self {
            PathRequest::Circle(c) => c.orientation.as_ref(),
            PathRequest::Line(l) => l.orientation.as_ref(),
            PathRequest::Polyline(p) => p.orientation.as_ref(),
            PathRequest::Samples(s) => s.orientation.as_ref(),
        }
    }
}

/// The orientation of the robot's tip frame (as its manufacturer's URDF defines it: the
/// iiwa flange, `panda_link8`, UR `tool0`, a URDF's tip link) along the path.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[cfg_attr(feature = "server", derive(utoipa::ToSchema))]
pub struct OrientationRequest {
    /// `hold`: the start configuration's orientation throughout; `fixed`: `quaternion`
    /// throughout; `points`: one of `quaternions` per point of a `polyline` or `samples`
    /// path, slerped between points over the same times.
    #[serde(rename = "type")]
    pub kind: OrientationKind,
    /// For `fixed`: `[w, x, y, z]`, of unit length within 1e-6 (then normalised).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub quaternion: Option<[f64; 4]>,
    /// For `points`: one `[w, x, y, z]` per path point; consecutive ones less than 179°
    /// apart.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub quaternions: Option<Vec<[f64; 4]>>,
    /// A direction in the tip frame (any length; normalised) about which rotation does
    /// not matter, as for a rotationally symmetric tool: only where the target points
    /// this axis counts.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub free_axis: Option<[f64; 3]>,
    /// Weight of the orientation error against the position error (m per rad): the
    /// objective is `‖p_d − p‖² + (rotation_scale·θ)²`. Default 0.5 (bio_ik's): an arm of
    /// this size moves its tip about half a metre per radian, so a joint step then
    /// changes both errors alike.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rotation_scale: Option<f64>,
}

/// How the orientation target is given.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[cfg_attr(feature = "server", derive(utoipa::ToSchema))]
pub enum OrientationKind {
    /// The start configuration's orientation throughout.
    Hold,
    /// `quaternion` throughout.
    Fixed,
    /// One of `quaternions` per path point.
    Points,
}

/// Eq. 14: `center + (D/2)cos(2πt/period)·a + (D/2)sin(2πt/period)·b`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[cfg_attr(feature = "server", derive(utoipa::ToSchema))]
pub struct CircleRequest {
    /// Centre p0 (m).
    pub center: [f64; 3],
    /// Diameter D (m).
    pub diameter: f64,
    /// First direction (any length; normalised).
    pub a: [f64; 3],
    /// Second direction (any length; normalised; perpendicular to `a`).
    pub b: [f64; 3],
    /// Time of one revolution (s); default the duration.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub period: Option<f64>,
    /// The tip frame's orientation along the path; default none (position only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub orientation: Option<OrientationRequest>,
}

/// A straight line from `from` at t = 0 to `to` at t = T.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[cfg_attr(feature = "server", derive(utoipa::ToSchema))]
pub struct LineRequest {
    /// Start (m).
    pub from: [f64; 3],
    /// End (m).
    pub to: [f64; 3],
    /// The tip frame's orientation along the path; default none (position only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub orientation: Option<OrientationRequest>,
}

/// Vertices at times, linear in between.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[cfg_attr(feature = "server", derive(utoipa::ToSchema))]
pub struct PolylineRequest {
    /// Vertices (m).
    pub points: Vec<[f64; 3]>,
    /// Their times (s), strictly increasing, one per point.
    pub times: Vec<f64>,
    /// The tip frame's orientation along the path; default none (position only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub orientation: Option<OrientationRequest>,
}

/// Explicit targets, one per sample.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[cfg_attr(feature = "server", derive(utoipa::ToSchema))]
pub struct SamplesRequest {
    /// Targets (m), sample 0 first.
    pub points: Vec<[f64; 3]>,
    /// The tip frame's orientation along the path; default none (position only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub orientation: Option<OrientationRequest>,
}

/// Eq. 7 parameters: `φ(t) = h + w·sin(ω t)` rad/s, optionally scaled per joint.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[cfg_attr(feature = "server", derive(utoipa::ToSchema))]
pub struct VelocityLimitRequest {
    /// Mean limit H (rad/s).
    pub h: f64,
    /// Amplitude W (rad/s); 0 for a constant limit.
    #[serde(default)]
    pub w: f64,
    /// Angular frequency ω (rad/s).
    #[serde(default)]
    pub omega: f64,
    /// Per-joint factor on φ(t); default 1 for every joint.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scale: Option<Vec<f64>>,
}

/// Workspace corners (m).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[cfg_attr(feature = "server", derive(utoipa::ToSchema))]
pub struct WorkspaceRequest {
    /// Lower corner.
    pub min: [f64; 3],
    /// Upper corner.
    pub max: [f64; 3],
}

impl PlanRequest {
    /// Parses JSON text, naming the field (as a JSON pointer) when the shape is wrong.
    pub fn from_json(text: &str) -> Result<Self, ValidationError> {
        let value = crate::json::parse(text.as_bytes()).map_err(|e| match e {
            JsonError::Syntax(e) => ValidationError::one("", format!("malformed JSON: {e}")),
            JsonError::DuplicateKey { pointer, key } => {
                ValidationError::one(pointer, crate::json::duplicate_key(&key))
            }
        })?;
        Self::from_value(&value)
    }

    /// Builds a request from parsed JSON, naming the field when the shape is wrong.
    pub fn from_value(value: &serde_json::Value) -> Result<Self, ValidationError> {
        typed(value, "").map_err(|e| {
            // serde buffers the path (an internally tagged enum), an inline robot and the
            // solver before reading them, which loses the position inside; read the member
            // again as its own variant to recover it.
            let inner = match e.errors[0].pointer.as_str() {
                "/path" => path_variant_error(&value["path"]),
                "/robot" => robot_variant_error(&value["robot"]),
                "/solver" => SolverRequest::from_object(&value["solver"])
                    .err()
                    .map(|e| e.prefixed("/solver")),
                _ => None,
            };
            inner.unwrap_or(e)
        })
    }
}

/// Deserialises `value` as `T`, reporting the first error with its JSON pointer.
fn typed<T: serde::de::DeserializeOwned>(
    value: &serde_json::Value,
    prefix: &str,
) -> Result<T, ValidationError> {
    serde_path_to_error::deserialize(value).map_err(|e| {
        let mut pointer = format!("{prefix}{}", json_pointer(e.path()));
        let message = e.inner().to_string();
        // serde names a missing field in words, at its parent; point at the field.
        if let Some(field) = message
            .strip_prefix("missing field `")
            .and_then(|m| m.strip_suffix('`'))
        {
            pointer.push('/');
            pointer.push_str(field);
        }
        ValidationError::one(pointer, in_json_words(&message))
    })
}

/// The error inside a path object of a known `type`, with its exact pointer.
fn path_variant_error(path: &serde_json::Value) -> Option<ValidationError> {
    let mut body = path.as_object()?.clone();
    let kind = body.remove("type")?;
    let body = serde_json::Value::Object(body);
    match kind.as_str()? {
        "circle" => typed::<CircleRequest>(&body, "/path").err(),
        "line" => typed::<LineRequest>(&body, "/path").err(),
        "polyline" => typed::<PolylineRequest>(&body, "/path").err(),
        "samples" => typed::<SamplesRequest>(&body, "/path").err(),
        _ => None,
    }
}

/// The error inside an inline robot object, with its exact pointer.
fn robot_variant_error(robot: &serde_json::Value) -> Option<ValidationError> {
    robot.as_object()?;
    if UrdfRobot::describes(robot) {
        typed::<UrdfRobot>(robot, "/robot").err()
    } else {
        typed::<RobotDescription>(robot, "/robot").err()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shape_errors_name_the_field() {
        let e = PlanRequest::from_json(
            r#"{"robot":"x","path":{"type":"circle","center":[0,0,"a"],"diameter":1,"a":[1,0,0],"b":[0,1,0]},
                "duration":1,"sample_interval":0.1,"velocity_limit":{"h":1}}"#,
        )
        .expect_err("bad center");
        assert_eq!(e.errors[0].pointer, "/path/center/2");
    }

    #[test]
    fn unknown_solver_parameter_is_rejected() {
        let e = PlanRequest::from_json(
            r#"{"robot":"x","path":{"type":"line","from":[0,0,0],"to":[1,0,0]},
                "duration":1,"sample_interval":0.1,"velocity_limit":{"h":1},"solver":{"c3":1}}"#,
        )
        .expect_err("c3 unknown");
        assert!(e.errors[0].message.contains("c3"), "{e}");
    }
}
