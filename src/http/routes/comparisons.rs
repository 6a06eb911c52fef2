//! `POST /v1/comparisons`: the paper's experiments (see [`crate::compare`]) on a plan
//! request, run as one job on a solve worker and stopped if the client goes away.

use crate::ValidationError;
use crate::compare::{CompareError, CompareOptions, Report, compare};
use crate::http::AppState;
use crate::http::extract::{Body, FromJsonValue};
use crate::http::openapi::PlanErrors;
use crate::http::pool::SolveError;
use crate::http::problem::Problem;
use crate::task::PlanRequest;
use axum::Json;
use axum::extract::State;
use utoipa::ToSchema;

/// A comparison: the plan request to run every algorithm on, and what to run.
#[derive(Debug, ToSchema)]
pub struct ComparisonRequest {
    /// The plan request (its solver settings apply to its own algorithm only).
    request: PlanRequest,
    /// Runs, algorithms, budgets, bands and sweeps; absent fields take the defaults.
    options: Option<CompareOptions>,
}

impl FromJsonValue for ComparisonRequest {
    const SCHEMA: &'static str = "ComparisonRequest";

    fn from_json_value(value: &serde_json::Value) -> Result<Self, ValidationError> {
        let Some(obj) = value.as_object() else {
            return Err(ValidationError::one(
                "",
                "must be an object with `request` and optional `options`",
            ));
        };
        if let Some(k) = obj.keys().find(|k| *k != "request" && *k != "options") {
            return Err(ValidationError::one(
                format!("/{k}"),
                "unknown field; expected `request` and `options`",
            ));
        }
        let request = obj
            .get("request")
            .ok_or_else(|| ValidationError::one("/request", "missing field `request`"))
            .and_then(|r| PlanRequest::from_value(r).map_err(|e| e.prefixed("/request")))?;
        let options = match obj.get("options") {
            None => None,
            Some(o) => Some(serde_path_to_error::deserialize(o).map_err(|e| {
                let pointer = format!("/options{}", crate::validation::json_pointer(e.path()));
                ValidationError::one(pointer, e.inner().to_string())
            })?),
        };
        Ok(ComparisonRequest { request, options })
    }
}

/// Compare the algorithms on a plan request.
///
/// Runs the paper's experiments (equal budget, equal precision, BAS sweeps) over the same
/// seeds, one plan at a time on one solve worker, and answers the report: every run, and
/// every table row computed from them. Bounded by the solve time limit.
#[utoipa::path(
    post,
    path = "/comparisons",
    tag = "plans",
    request_body(content = ComparisonRequest, content_type = "application/json"),
    responses(
        (status = 200, description = "The report", body = Report),
        PlanErrors
    ),
    security((), ("bearer" = []))
)]
pub async fn create_comparison(
    State(st): State<AppState>,
    Body(body): Body<ComparisonRequest>,
) -> Result<Json<Report>, Problem> {
    let options = body.options.unwrap_or_default();
    options.validate().map_err(|e| e.prefixed("/options"))?;
    // Checked here for an early 422; `compare` validates again on the worker.
    st.task(body.request.clone())
        .await?
        .map_err(|e| e.prefixed("/request"))?;
    let (library, limits, request) = (st.library.clone(), st.config.limits.clone(), body.request);
    let report = st
        .pool
        .run(
            move |flag| match compare(&request, &library, &limits, &options, flag) {
                Ok(report) => Ok(Ok(report)),
                Err(CompareError::Request(e)) => Ok(Err(e.prefixed("/request"))),
                Err(CompareError::Options(e)) => Ok(Err(e.prefixed("/options"))),
                Err(CompareError::Cancelled) => Err(SolveError::Cancelled),
            },
        )
        .await??;
    Ok(Json(report))
}
