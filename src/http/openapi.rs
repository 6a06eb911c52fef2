//! The OpenAPI document. Routes add themselves through utoipa-axum's `routes!`, so the
//! document cannot list a route the server does not serve or miss one it does; this
//! module adds what the handlers cannot say themselves: the title, the security scheme,
//! the shared problem responses and problem types, and the numeric bounds validation
//! enforces (from its own constants, through [`super::schema`]).

use super::problem::{PROBLEM_JSON, Problem, ProblemType};
use super::stream::StreamConfig;
use super::stream::event::Event;
use crate::setpoints::Setpoint;
use crate::trajectory::{JointSampleBody, MotionBody, PlanBody, SampleBody, SteadyState, Summary};
use crate::validation::{Documented, Limits};
use std::collections::BTreeMap;
use utoipa::openapi::schema::Schema;
use utoipa::openapi::security::{HttpAuthScheme, HttpBuilder, SecurityScheme};
use utoipa::openapi::{ContentBuilder, RefOr, ResponseBuilder};
use utoipa::{IntoResponses, Modify, OpenApi};

/// Top-level document: info, tags, components.
#[derive(OpenApi)]
#[openapi(
    info(
        title = "basplan",
        description = "Joint trajectories for redundant robot arms by Beetle Antennae Search under \
                       time-varying joint velocity limits. Every error is RFC 9457 \
                       application/problem+json.",
        license(name = "MIT OR Apache-2.0")
    ),
    tags(
        (name = "plans", description = "Plan trajectories and read stored plans"),
        (name = "streams", description = "Setpoints for robot gateways: SSE, NDJSON and WebSocket, paced and resumable"),
        (name = "robots", description = "The robot library"),
        (name = "operations", description = "Health, readiness and metrics")
    ),
    components(schemas(Problem, ProblemType, PlanBody, SampleBody, JointSampleBody, MotionBody, Summary, SteadyState, Event, Setpoint)),
    modifiers(&BearerScheme, &ProblemTypes)
)]
pub struct ApiDoc;

/// Every documented bound: the request's and the comparison options'.
pub fn bounds() -> Vec<Documented> {
    let mut out = crate::task::documented_bounds(&Limits::default());
    out.extend(crate::compare::documented_bounds());
    out
}

/// The problem `type` URIs, as the component `ProblemUri` that `Problem.type` refers to.
/// A named component rather than an inline enum, so that client generators do not name
/// the inline enum after the property (`ProblemType`) and clash with the slugs' enum.
struct ProblemTypes;

impl Modify for ProblemTypes {
    fn modify(&self, doc: &mut utoipa::openapi::OpenApi) {
        let Some(components) = doc.components.as_mut() else {
            return;
        };
        let Some(RefOr::T(Schema::Object(problem))) = components.schemas.get_mut("Problem") else {
            return;
        };
        let Some(RefOr::T(Schema::Object(mut kind))) = problem.properties.remove("type") else {
            return;
        };
        kind.enum_values = Some(ProblemType::ALL.iter().map(|k| k.uri().into()).collect());
        // A URI is no identifier: name each value after its slug for generated clients.
        let names: Vec<String> = ProblemType::ALL
            .iter()
            .map(|k| {
                let uri = k.uri();
                uri.trim_start_matches("/problems/")
                    .replace('-', "_")
                    .to_ascii_uppercase()
            })
            .collect();
        kind.extensions = Some(
            utoipa::openapi::extensions::ExtensionsBuilder::new()
                .add("x-enum-varnames", names)
                .build(),
        );
        problem.properties.insert(
            "type".into(),
            RefOr::Ref(utoipa::openapi::Ref::from_schema_name("ProblemUri")),
        );
        components
            .schemas
            .insert("ProblemUri".into(), RefOr::T(Schema::Object(kind)));
    }
}

/// What the stream routes' shared query struct cannot say per route: `window`'s maximum
/// (the server's default `--stream-max-window`), and that `POST /v1/streams` has no
/// `last_event_id` (a new plan has nothing to resume; the server refuses it by name).
pub fn stream_parameters(doc: &mut utoipa::openapi::OpenApi) {
    use utoipa::openapi::HttpMethod;
    let max_window = StreamConfig::default().max_window;
    for item in doc.paths.paths.values_mut() {
        let operations = [
            (HttpMethod::Get, item.get.as_mut()),
            (HttpMethod::Post, item.post.as_mut()),
        ];
        for (method, operation) in operations {
            let Some(parameters) = operation.and_then(|o| o.parameters.as_mut()) else {
                continue;
            };
            if method == HttpMethod::Post {
                parameters.retain(|p| p.name != "last_event_id");
            }
            for p in parameters.iter_mut().filter(|p| p.name == "window") {
                if let Some(RefOr::T(Schema::Object(o))) = p.schema.as_mut() {
                    o.maximum = Some(utoipa::Number::UInt(max_window as usize));
                }
            }
        }
    }
}

/// The shipped request files offered as request-body examples (what Swagger UI's "Try
/// it out" fills in): (name, summary, file).
const PLAN_EXAMPLES: [(&str, &str, &str); 5] = [
    (
        "paper_case2",
        "The paper's case 2: KUKA LBR iiwa 7 on a 0.2 m circle, 30 s at 0.2 s",
        include_str!("../../examples/paper-case2-iiwa7.json"),
    ),
    (
        "paper_case1",
        "The paper's case 1: the five-link planar arm on a 1.4 m circle",
        include_str!("../../examples/paper-case1-five-link.json"),
    ),
    (
        "iiwa7_line",
        "iiwa 7 along a line, 4 s at 50 ms",
        include_str!("../../examples/iiwa7-line.json"),
    ),
    (
        "panda_circle",
        "Franka Panda on a vertical circle, 6 s at 20 ms",
        include_str!("../../examples/panda-circle.json"),
    ),
    (
        "ur5e_circle_4ms",
        "UR5e on a small circle at the gateway's 4 ms",
        include_str!("../../examples/ur5e-circle-4ms.json"),
    ),
];

/// Options of the comparison example: the paper's three experiments on three algorithms,
/// small enough to answer in seconds.
const COMPARISON_OPTIONS: &str = r#"{"runs": 3, "algorithms": ["bas", "dls", "pso"],
    "evaluations_per_sample": 500, "microseconds_per_sample": 50.0, "bands": [0.001],
    "sweeps": []}"#;

/// Puts the examples on the request bodies of `POST /v1/plans`, `/v1/streams` (the plan
/// files) and `/v1/comparisons` (paper case 2 with [`COMPARISON_OPTIONS`]).
pub fn request_examples(doc: &mut utoipa::openapi::OpenApi) {
    use utoipa::openapi::example::ExampleBuilder;
    let parse = |text: &str| serde_json::from_str::<serde_json::Value>(text).unwrap_or_default();
    let plans: Vec<(&str, &str, serde_json::Value)> = PLAN_EXAMPLES
        .iter()
        .map(|(name, summary, text)| (*name, *summary, parse(text)))
        .collect();
    let comparison = serde_json::json!({
        "request": plans[0].2,
        "options": parse(COMPARISON_OPTIONS),
    });
    let comparisons = [(
        "paper_case2",
        "BAS, DLS and PSO on the paper's case 2, 3 runs each",
        comparison,
    )];
    let bodies = [
        ("/v1/plans", &plans[..]),
        ("/v1/streams", &plans[..]),
        ("/v1/comparisons", &comparisons[..]),
    ];
    for (path, examples) in bodies {
        let body = doc
            .paths
            .paths
            .get_mut(path)
            .and_then(|item| item.post.as_mut())
            .and_then(|op| op.request_body.as_mut())
            .and_then(|body| body.content.get_mut("application/json"));
        let Some(content) = body else { continue };
        for (name, summary, value) in examples {
            let example = ExampleBuilder::new()
                .summary(*summary)
                .value(Some(value.clone()))
                .build();
            content.examples.insert((*name).into(), RefOr::T(example));
        }
    }
}

struct BearerScheme;

impl Modify for BearerScheme {
    fn modify(&self, doc: &mut utoipa::openapi::OpenApi) {
        let components = doc.components.get_or_insert_with(Default::default);
        components.add_security_scheme(
            "bearer",
            SecurityScheme::Http(
                HttpBuilder::new()
                    .scheme(HttpAuthScheme::Bearer)
                    .description(Some(
                        "Required on /v1/* and /metrics when the server runs with --token (BASPLAN_TOKEN)",
                    ))
                    .build(),
            ),
        );
    }
}

/// Problem responses with the given statuses and descriptions.
fn problems(list: &[(u16, &str)]) -> BTreeMap<String, RefOr<utoipa::openapi::Response>> {
    list.iter()
        .map(|(status, description)| {
            let content = ContentBuilder::new()
                .schema(Some(RefOr::Ref(utoipa::openapi::Ref::from_schema_name(
                    "Problem",
                ))))
                .build();
            let response = ResponseBuilder::new()
                .description(*description)
                .content(PROBLEM_JSON, content)
                .build();
            (status.to_string(), RefOr::T(response))
        })
        .collect()
}

const UNAUTHORIZED: (u16, &str) = (401, "A token is configured and the request lacks it");

/// Errors of `POST /v1/plans`.
pub struct PlanErrors;

impl IntoResponses for PlanErrors {
    fn responses() -> BTreeMap<String, RefOr<utoipa::openapi::Response>> {
        plan_problems(
            (406, "Accept allows neither application/json nor text/csv"),
            (
                503,
                "Every solve worker is busy and the queue full (with Retry-After), the solve \
                 passed the time limit, or the server is shutting down",
            ),
        )
    }
}

/// The problems of a POSTed plan request, with the route's own 406 and 503.
fn plan_problems(
    not_acceptable: (u16, &str),
    unavailable: (u16, &str),
) -> BTreeMap<String, RefOr<utoipa::openapi::Response>> {
    problems(&[
        (400, "The body is not valid JSON"),
        UNAUTHORIZED,
        not_acceptable,
        (408, "The body stalled past the body timeout"),
        (
            413,
            "The body is larger than the body limit (default 1 MiB)",
        ),
        (415, "Content-Type is missing or not application/json"),
        (
            422,
            "The request cannot be planned: each bad field is listed by JSON pointer with \
                 the limit it broke (ranges, joint counts, robot id, algorithm, sample and \
                 round limits, an unreachable velocity-limit combination)",
        ),
        unavailable,
    ])
}

const STREAM_406: (u16, &str) = (
    406,
    "Accept allows neither text/event-stream nor application/x-ndjson",
);
const STREAM_422: (u16, &str) = (
    422,
    "A query parameter or Last-Event-ID is out of range (each is named, with its limit), or \
     the stream would pass the setpoint limit",
);
/// A stored plan whose bytes fail their checksum.
const PLAN_DAMAGED: (u16, &str) = (
    500,
    "The stored plan is damaged (its checksum does not match); none of it is served",
);
const NOT_EXECUTABLE: (u16, &str) = (
    409,
    "The plan is not executable (its summary's `not_executable` says from when and why): \
     it is refused before the first setpoint",
);
const STREAM_503: (u16, &str) = (
    503,
    "Every stream slot is taken (with Retry-After), or the server is shutting down",
);

pub struct CreateStreamErrors;

impl IntoResponses for CreateStreamErrors {
    fn responses() -> BTreeMap<String, RefOr<utoipa::openapi::Response>> {
        plan_problems(
            STREAM_406,
            (
                503,
                "Every stream slot or solve worker is busy (with Retry-After), or the server \
                 is shutting down",
            ),
        )
    }
}

pub struct StreamErrors;

impl IntoResponses for StreamErrors {
    fn responses() -> BTreeMap<String, RefOr<utoipa::openapi::Response>> {
        problems(&[
            UNAUTHORIZED,
            PLAN_DAMAGED,
            (404, "No plan has this id, or it was evicted"),
            STREAM_406,
            NOT_EXECUTABLE,
            STREAM_422,
            STREAM_503,
        ])
    }
}

pub struct WebSocketErrors;

impl IntoResponses for WebSocketErrors {
    fn responses() -> BTreeMap<String, RefOr<utoipa::openapi::Response>> {
        problems(&[
            (400, "Not a WebSocket upgrade request"),
            UNAUTHORIZED,
            PLAN_DAMAGED,
            (404, "No plan has this id, or it was evicted"),
            NOT_EXECUTABLE,
            STREAM_422,
            STREAM_503,
        ])
    }
}

/// Errors of reading a stored plan.
pub struct ReadPlanErrors;

impl IntoResponses for ReadPlanErrors {
    fn responses() -> BTreeMap<String, RefOr<utoipa::openapi::Response>> {
        problems(&[
            UNAUTHORIZED,
            PLAN_DAMAGED,
            (404, "No plan has this id, or it was evicted"),
            (406, "Accept allows neither application/json nor text/csv"),
            (
                422,
                "A query parameter is unknown or malformed, or `fields=summary` or `fields=joints` asked of a CSV answer",
            ),
        ])
    }
}

/// Errors of `GET /v1/plans/{id}/joint_trajectory`.
pub struct JointTrajectoryErrors;

impl IntoResponses for JointTrajectoryErrors {
    fn responses() -> BTreeMap<String, RefOr<utoipa::openapi::Response>> {
        problems(&[
            UNAUTHORIZED,
            PLAN_DAMAGED,
            (404, "No plan has this id, or it was evicted"),
            NOT_EXECUTABLE,
            (
                422,
                "A query parameter is malformed or out of range, or the trajectory would hold too many points",
            ),
        ])
    }
}

/// Errors of a list that needs no input (and of `/metrics`).
pub struct ListErrors;

impl IntoResponses for ListErrors {
    fn responses() -> BTreeMap<String, RefOr<utoipa::openapi::Response>> {
        problems(&[UNAUTHORIZED])
    }
}

/// Errors of the robot routes.
pub struct RobotErrors;

impl IntoResponses for RobotErrors {
    fn responses() -> BTreeMap<String, RefOr<utoipa::openapi::Response>> {
        problems(&[UNAUTHORIZED, (404, "No built-in robot has this id")])
    }
}

/// Errors of the readiness probe.
pub struct NotReady;

impl IntoResponses for NotReady {
    fn responses() -> BTreeMap<String, RefOr<utoipa::openapi::Response>> {
        problems(&[(
            503,
            "Shutting down, or every solve worker is busy and the queue full",
        )])
    }
}
