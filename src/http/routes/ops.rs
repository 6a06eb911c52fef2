//! Liveness and readiness, open even when a token guards `/v1`; metrics, which need the
//! token like `/v1` when one is set.

use crate::http::AppState;
use crate::http::openapi::{ListErrors, NotReady};
use crate::http::problem::{Problem, ProblemType, shutting_down};
use axum::Json;
use axum::extract::State;
use axum::http::header;
use axum::response::{IntoResponse, Response};
use serde::Serialize;
use utoipa::ToSchema;

/// Health and readiness answers.
#[derive(Serialize, ToSchema)]
pub struct Status {
    /// `ok` or `ready`.
    status: &'static str,
    /// Solve workers.
    workers: usize,
    /// Solves running now.
    solves_running: i64,
}

/// Liveness: the process serves HTTP.
#[utoipa::path(get, path = "/healthz", tag = "operations",
    responses((status = 200, description = "Alive", body = Status)))]
pub async fn healthz(State(st): State<AppState>) -> Json<Status> {
    Json(status(&st, "ok"))
}

/// Longest a readiness probe waits for the plan store: a probe answers within a
/// kubelet's default timeout even when the database froze.
const READY_BOUND: std::time::Duration = std::time::Duration::from_secs(2);

/// Readiness: not shutting down, the plan store answers within 2 s and can write, and a
/// solve worker is free.
#[utoipa::path(get, path = "/readyz", tag = "operations",
    responses((status = 200, description = "Ready to accept a solve", body = Status), NotReady))]
pub async fn readyz(State(st): State<AppState>) -> Result<Json<Status>, Problem> {
    if st.is_shutting_down() {
        return Err(shutting_down());
    }
    // A store that does not answer would turn every plan into a 503: not ready.
    st.store_call_within(READY_BOUND.min(st.config.store_timeout), |s| s.ping())
        .await?;
    if !st.pool.has_capacity() {
        return Err(Problem::new(
            ProblemType::Busy,
            format!(
                "all {} solve workers are busy and all {} places of the queue are taken",
                st.config.workers, st.config.queue
            ),
        )
        .retry_after(1));
    }
    Ok(Json(status(&st, "ready")))
}

/// Prometheus metrics (text format 0.0.4). With `--token`, scrape with the bearer token
/// (Prometheus `authorization: {credentials: ...}`).
#[utoipa::path(get, path = "/metrics", tag = "operations",
    security((), ("bearer" = [])),
    responses((status = 200, description = "Metrics", body = String, content_type = "text/plain; version=0.0.4"), ListErrors))]
pub async fn metrics(State(st): State<AppState>) -> Response {
    let usage = st.store_call(|s| s.usage()).await.unwrap_or_default();
    (
        [(
            header::CONTENT_TYPE,
            "text/plain; version=0.0.4; charset=utf-8",
        )],
        st.metrics.render(usage),
    )
        .into_response()
}

fn status(st: &AppState, status: &'static str) -> Status {
    Status {
        status,
        workers: st.config.workers,
        solves_running: st.metrics.solves_running(),
    }
}
