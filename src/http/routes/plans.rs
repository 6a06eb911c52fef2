//! `POST /v1/plans` and `GET /v1/plans/{id}`: translate between HTTP and the planner.

use crate::http::AppState;
use crate::http::extract::Body;
use crate::http::negotiate::Format;
use crate::http::openapi::{ListErrors, PlanErrors, ReadPlanErrors};
use crate::http::problem::{Problem, ProblemType};
use crate::solve::Algorithm;
use crate::task::PlanRequest;
use crate::trajectory::{PlanBody, Trajectory};
use axum::Json;
use axum::extract::{Path, State};
use axum::http::{HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde::Serialize;
use std::sync::Arc;

/// Plan a trajectory.
///
/// Validates the request, solves it on a worker (refused at once with 503 when all are
/// busy), stores the plan and answers it. The solve stops when the client disconnects.
#[utoipa::path(
    post,
    path = "/plans",
    tag = "plans",
    request_body(content = PlanRequest, content_type = "application/json"),
    responses(
        (status = 201, description = "The plan, stored under `id` (see Location)",
            headers(("Location" = String, description = "/v1/plans/{id}")),
            content((PlanBody = "application/json"), (String = "text/csv"))),
        (status = 200, description = "The plan, too large for the store: not stored, no id",
            content((PlanBody = "application/json"), (String = "text/csv"))),
        PlanErrors
    ),
    security((), ("bearer" = []))
)]
pub async fn create_plan(
    State(st): State<AppState>,
    format: Format,
    Body(request): Body<PlanRequest>,
) -> Result<Response, Problem> {
    let task = st.task(request).await??;
    let store = st.store.clone();
    let (rendered, id) = st
        .pool
        .solve(task, move |mut traj| {
            let size = traj.heap_bytes();
            let limit = store.bounds().max_bytes;
            if size > limit {
                traj.add_warning(format!(
                    "the plan ({size} bytes) is larger than the plan store ({limit} bytes); it was not stored"
                ));
            }
            let traj = Arc::new(traj);
            let id = store.insert(traj.clone());
            (render(&traj, id.as_deref(), format), id)
        })
        .await
        ?;
    let mut resp = rendered?;
    if let Some(id) = id {
        *resp.status_mut() = StatusCode::CREATED;
        if let Ok(v) = HeaderValue::from_str(&format!("/v1/plans/{id}")) {
            resp.headers_mut().insert(header::LOCATION, v);
        }
    }
    Ok(resp)
}

/// One stored plan in the list.
#[derive(Serialize, utoipa::ToSchema)]
pub struct PlanEntry {
    /// Plan id.
    id: String,
    /// Robot id.
    robot: String,
    /// Algorithm.
    algorithm: Algorithm,
    /// Samples.
    samples: usize,
    /// Duration (s).
    duration: f64,
    /// Largest position error (m).
    max_error: f64,
}

/// List the stored plans, newest first.
#[utoipa::path(
    get,
    path = "/plans",
    tag = "plans",
    responses(
        (status = 200, description = "The stored plans, newest first", body = Vec<PlanEntry>),
        ListErrors
    ),
    security((), ("bearer" = []))
)]
pub async fn list_plans(State(st): State<AppState>) -> Json<Vec<PlanEntry>> {
    Json(
        st.store
            .list()
            .into_iter()
            .map(|(id, t)| PlanEntry {
                id,
                robot: t.robot().to_owned(),
                algorithm: t.algorithm(),
                samples: t.len(),
                duration: t.t(t.len().saturating_sub(1)),
                max_error: t.summary().max_error,
            })
            .collect(),
    )
}

/// Read a stored plan.
///
/// Plans are kept first in, first out within the store's bounds (count and bytes); an
/// evicted plan is a 404 like an unknown one.
#[utoipa::path(
    get,
    path = "/plans/{id}",
    tag = "plans",
    params(("id" = String, Path, description = "Plan id from Location")),
    responses(
        (status = 200, description = "The plan",
            content((PlanBody = "application/json"), (String = "text/csv"))),
        ReadPlanErrors
    ),
    security((), ("bearer" = []))
)]
pub async fn get_plan(
    State(st): State<AppState>,
    format: Format,
    Path(id): Path<String>,
) -> Result<Response, Problem> {
    let traj = st.store.get(&id).ok_or_else(|| {
        Problem::new(ProblemType::NotFound, format!(
            "no stored plan has id '{id}'; plans are evicted oldest first past {} plans or {} bytes",
            st.store.bounds().max_plans,
            st.store.bounds().max_bytes
        ))
    })?;
    // Rendering a long plan takes a while; keep it off the runtime's threads.
    tokio::task::spawn_blocking(move || render(&traj, Some(&id), format))
        .await
        .map_err(|e| Problem::internal(format!("rendering failed: {e}")))?
}

/// The plan as a response body in `format`. CPU work: callers run it off the runtime.
fn render(traj: &Trajectory, id: Option<&str>, format: Format) -> Result<Response, Problem> {
    let bytes = match format {
        Format::Json => serde_json::to_vec(&traj.body(id)).map_err(|e| e.to_string()),
        Format::Csv => {
            let mut out = Vec::with_capacity(traj.len() * 24 * (traj.dof() + 5));
            traj.write_csv(&mut out)
                .map(|()| out)
                .map_err(|e| e.to_string())
        }
    }
    .map_err(Problem::internal)?;
    Ok(([(header::CONTENT_TYPE, format.content_type())], bytes).into_response())
}
