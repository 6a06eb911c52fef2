//! The OpenAPI document. Routes add themselves through utoipa-axum's `routes!`, so the
//! document cannot list a route the server does not serve or miss one it does; this
//! module adds what the handlers cannot say themselves: the title, the security scheme,
//! the shared problem responses and problem types, and the numeric bounds validation
//! enforces (from its own constants, through [`super::schema`]).

use super::problem::{PROBLEM_JSON, Problem, ProblemType};
use super::stream::event::Event;
use crate::setpoints::Setpoint;
use crate::trajectory::{MotionBody, PlanBody, SampleBody, SteadyState, Summary};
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
    components(schemas(Problem, ProblemType, PlanBody, SampleBody, MotionBody, Summary, SteadyState, Event, Setpoint)),
    modifiers(&BearerScheme, &ProblemTypes)
)]
pub struct ApiDoc;

/// Every documented bound: the request's and the comparison options'.
pub fn bounds() -> Vec<Documented> {
    let mut out = crate::task::documented_bounds(&Limits::default());
    out.extend(crate::compare::documented_bounds());
    out
}

/// The problem `type` URIs, listed on `Problem.type`.
struct ProblemTypes;

impl Modify for ProblemTypes {
    fn modify(&self, doc: &mut utoipa::openapi::OpenApi) {
        let Some(components) = doc.components.as_mut() else {
            return;
        };
        if let Some(RefOr::T(Schema::Object(problem))) = components.schemas.get_mut("Problem")
            && let Some(RefOr::T(Schema::Object(kind))) = problem.properties.get_mut("type")
        {
            kind.enum_values = Some(ProblemType::ALL.iter().map(|k| k.uri().into()).collect());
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
                "Every solve worker is busy (with Retry-After), the solve passed the time \
                 limit, or the server is shutting down",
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
            (404, "No plan has this id, or it was evicted"),
            STREAM_406,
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
            (404, "No plan has this id, or it was evicted"),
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
            (404, "No plan has this id, or it was evicted"),
            (406, "Accept allows neither application/json nor text/csv"),
        ])
    }
}

/// Errors of `GET /v1/plans/{id}/joint_trajectory`.
pub struct JointTrajectoryErrors;

impl IntoResponses for JointTrajectoryErrors {
    fn responses() -> BTreeMap<String, RefOr<utoipa::openapi::Response>> {
        problems(&[
            UNAUTHORIZED,
            (404, "No plan has this id, or it was evicted"),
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
        problems(&[(503, "Shutting down, or every solve worker is busy")])
    }
}
