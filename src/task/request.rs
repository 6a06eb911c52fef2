//! The plan request as clients write it (JSON), before validation. Every number is a
//! plain `f64` or integer here; [`super::validate`] turns a request into a [`super::Task`]
//! or a list of field errors. Unknown fields are rejected so that a misspelt parameter
//! is an error rather than a silently ignored default.

use crate::robot::{RobotDescription, UrdfRobot};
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
    #[cfg_attr(feature = "server", schema(exclusive_minimum = 0.0, maximum = 1e6))]
    pub duration: f64,
    /// Sample interval Ts (s); the plan has `T/Ts + 1` samples.
    #[cfg_attr(feature = "server", schema(minimum = 1e-4, maximum = 1e6))]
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
    #[cfg_attr(feature = "server", schema(minimum = 0.0))]
    pub steady_state_from: Option<f64>,
    /// Which solver, its seed and parameters; defaults to BAS with the paper's settings.
    #[serde(default)]
    pub solver: SolverRequest,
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

/// A path as requested; see [`super::Path`] for the meaning of each kind.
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

/// Eq. 14: `center + (D/2)cos(2πt/period)·a + (D/2)sin(2πt/period)·b`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[cfg_attr(feature = "server", derive(utoipa::ToSchema))]
pub struct CircleRequest {
    /// Centre p0 (m).
    pub center: [f64; 3],
    /// Diameter D (m).
    #[cfg_attr(feature = "server", schema(exclusive_minimum = 0.0, maximum = 1000.0))]
    pub diameter: f64,
    /// First direction (any length; normalised).
    pub a: [f64; 3],
    /// Second direction (any length; normalised; perpendicular to `a`).
    pub b: [f64; 3],
    /// Time of one revolution (s); default the duration.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "server", schema(exclusive_minimum = 0.0, maximum = 1e6))]
    pub period: Option<f64>,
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
}

/// Explicit targets, one per sample.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[cfg_attr(feature = "server", derive(utoipa::ToSchema))]
pub struct SamplesRequest {
    /// Targets (m), sample 0 first.
    pub points: Vec<[f64; 3]>,
}

/// Eq. 7 parameters: `φ(t) = h + w·sin(ω t)` rad/s, optionally scaled per joint.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[cfg_attr(feature = "server", derive(utoipa::ToSchema))]
pub struct VelocityLimitRequest {
    /// Mean limit H (rad/s).
    #[cfg_attr(feature = "server", schema(exclusive_minimum = 0.0, maximum = 1e4))]
    pub h: f64,
    /// Amplitude W (rad/s); 0 for a constant limit.
    #[serde(default)]
    #[cfg_attr(feature = "server", schema(minimum = -1e4, maximum = 1e4))]
    pub w: f64,
    /// Angular frequency ω (rad/s).
    #[serde(default)]
    #[cfg_attr(feature = "server", schema(minimum = -1e4, maximum = 1e4))]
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

/// Solver choice and parameters. Parameters that do not belong to the chosen algorithm
/// are rejected by validation; absent ones take the documented defaults.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[cfg_attr(feature = "server", derive(utoipa::ToSchema))]
pub struct SolverRequest {
    /// `bas` (default), `dls`, `ga`, `pso`, `firefly` or `qpso`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(
        feature = "server",
        schema(value_type = String, pattern = "^(bas|dls|ga|pso|firefly|qpso)$")
    )]
    pub algorithm: Option<String>,
    /// Seed of the ChaCha8 generator; random (and echoed) when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    /// Accept a sample whose error is at most this (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "server", schema(exclusive_minimum = 0.0, maximum = 1.0))]
    pub error_band: Option<f64>,
    /// Start each sample from the constant-velocity prediction (default true); false is
    /// the paper's plain Algorithm 1, which starts from the previous sample.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub predict: Option<bool>,
    /// Most solver rounds per sample before the best is taken and the sample flagged.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "server", schema(minimum = 1, maximum = 10000))]
    pub max_rounds: Option<u64>,
    /// BAS: antenna length factor c1 (eq. 12).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "server", schema(exclusive_minimum = 0.0, maximum = 1000.0))]
    pub c1: Option<f64>,
    /// BAS: step factor c2 (eq. 13).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "server", schema(exclusive_minimum = 0.0, maximum = 1000.0))]
    pub c2: Option<f64>,
    /// BAS: explorations n per round.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "server", schema(minimum = 1, maximum = 10000))]
    pub explorations: Option<u64>,
    /// DLS: damping μ (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "server", schema(exclusive_minimum = 0.0, maximum = 10.0))]
    pub damping: Option<f64>,
    /// DLS: Gauss–Newton iterations per round; GA, PSO, firefly, QPSO: generations per round.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "server", schema(minimum = 1, maximum = 1000))]
    pub iterations: Option<u64>,
    /// GA, PSO, firefly, QPSO: candidates per generation.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "server", schema(minimum = 2, maximum = 1000))]
    pub population: Option<u64>,
    /// GA: probability that a child blends its parents.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "server", schema(minimum = 0.0, maximum = 1.0))]
    pub crossover_rate: Option<f64>,
    /// GA: probability that a gene mutates.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "server", schema(minimum = 0.0, maximum = 1.0))]
    pub mutation_rate: Option<f64>,
    /// GA: mutation standard deviation (box widths).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "server", schema(exclusive_minimum = 0.0, maximum = 1.0))]
    pub mutation_scale: Option<f64>,
    /// GA: candidates carried unchanged into the next generation (less than `population`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "server", schema(minimum = 0, maximum = 999))]
    pub elite: Option<u64>,
    /// PSO: inertia weight.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "server", schema(minimum = 0.0, maximum = 2.0))]
    pub inertia: Option<f64>,
    /// PSO: pull towards the particle's best.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "server", schema(minimum = 0.0, maximum = 4.0))]
    pub cognitive: Option<f64>,
    /// PSO: pull towards the swarm's best.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "server", schema(minimum = 0.0, maximum = 4.0))]
    pub social: Option<f64>,
    /// PSO: largest velocity component (box widths per generation).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "server", schema(exclusive_minimum = 0.0, maximum = 1.0))]
    pub max_velocity: Option<f64>,
    /// Firefly: randomisation α (box widths).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "server", schema(minimum = 0.0, maximum = 1.0))]
    pub alpha: Option<f64>,
    /// Firefly: attractiveness β₀ at distance 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "server", schema(minimum = 0.0, maximum = 2.0))]
    pub beta0: Option<f64>,
    /// Firefly: light absorption γ (per squared box width).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "server", schema(minimum = 0.0, maximum = 1000.0))]
    pub gamma: Option<f64>,
    /// QPSO: contraction–expansion coefficient β.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "server", schema(exclusive_minimum = 0.0, maximum = 2.0))]
    pub contraction: Option<f64>,
}

impl SolverRequest {
    /// Every algorithm-specific parameter by name, and whether the request gives it.
    pub fn specific_parameters(&self) -> [(&'static str, bool); 18] {
        [
            ("c1", self.c1.is_some()),
            ("c2", self.c2.is_some()),
            ("explorations", self.explorations.is_some()),
            ("damping", self.damping.is_some()),
            ("iterations", self.iterations.is_some()),
            ("population", self.population.is_some()),
            ("crossover_rate", self.crossover_rate.is_some()),
            ("mutation_rate", self.mutation_rate.is_some()),
            ("mutation_scale", self.mutation_scale.is_some()),
            ("elite", self.elite.is_some()),
            ("inertia", self.inertia.is_some()),
            ("cognitive", self.cognitive.is_some()),
            ("social", self.social.is_some()),
            ("max_velocity", self.max_velocity.is_some()),
            ("alpha", self.alpha.is_some()),
            ("beta0", self.beta0.is_some()),
            ("gamma", self.gamma.is_some()),
            ("contraction", self.contraction.is_some()),
        ]
    }
}

impl PlanRequest {
    /// Parses JSON text, naming the field (as a JSON pointer) when the shape is wrong.
    pub fn from_json(text: &str) -> Result<Self, crate::ValidationError> {
        let value: serde_json::Value = serde_json::from_str(text)
            .map_err(|e| crate::ValidationError::one("", format!("malformed JSON: {e}")))?;
        Self::from_value(&value)
    }

    /// Builds a request from parsed JSON, naming the field when the shape is wrong.
    pub fn from_value(value: &serde_json::Value) -> Result<Self, crate::ValidationError> {
        typed(value, "").map_err(|e| {
            // serde buffers the path (an internally tagged enum) and an inline robot before
            // reading them, which loses the position inside; read the member again as its
            // own variant to recover it.
            let inner = match e.errors[0].pointer.as_str() {
                "/path" => path_variant_error(&value["path"]),
                "/robot" => robot_variant_error(&value["robot"]),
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
) -> Result<T, crate::ValidationError> {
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
        crate::ValidationError::one(pointer, message)
    })
}

/// The error inside a path object of a known `type`, with its exact pointer.
fn path_variant_error(path: &serde_json::Value) -> Option<crate::ValidationError> {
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
fn robot_variant_error(robot: &serde_json::Value) -> Option<crate::ValidationError> {
    robot.as_object()?;
    if UrdfRobot::describes(robot) {
        typed::<UrdfRobot>(robot, "/robot").err()
    } else {
        typed::<RobotDescription>(robot, "/robot").err()
    }
}

/// Converts serde_path_to_error's path (`solver.c1`, `path.center[2]`) to a JSON pointer.
pub(crate) fn json_pointer(path: &serde_path_to_error::Path) -> String {
    use serde_path_to_error::Segment;
    let mut out = String::new();
    for seg in path.iter() {
        match seg {
            Segment::Seq { index } => out.push_str(&format!("/{index}")),
            Segment::Map { key } | Segment::Enum { variant: key } => {
                out.push('/');
                out.push_str(&key.replace('~', "~0").replace('/', "~1"));
            }
            Segment::Unknown => {}
        }
    }
    out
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
