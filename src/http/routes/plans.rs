//! `POST /v1/plans`, `GET /v1/plans/{id}` and its ROS `joint_trajectory`: translate
//! between HTTP and the planner.

use crate::ValidationError;
use crate::http::AppState;
use crate::http::extract::Body;
use crate::http::extract::query;
use crate::http::negotiate::Format;
use crate::http::openapi::{JointTrajectoryErrors, ListErrors, PlanErrors, ReadPlanErrors};
use crate::http::problem::{Problem, ProblemType};
use crate::http::store::{PlanEntry, new_id};
use crate::setpoints::{JointTrajectory, JointTrajectoryError, joint_trajectory};
use crate::task::PlanRequest;
use crate::trajectory::{PlanBody, Trajectory};
use crate::validation::Problems;
use axum::Json;
use axum::extract::{Path, RawQuery, State};
use axum::http::{HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde::Deserialize;
use std::sync::Arc;

/// Plan a trajectory.
///
/// Validates the request, solves it on a worker (refused at once with 503 when all are
/// busy), stores the plan and answers it. The solve stops when the client disconnects.
#[utoipa::path(
    post,
    path = "/plans",
    tag = "plans",
    params(PlanQuery),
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
    RawQuery(raw): RawQuery,
    Body(request): Body<PlanRequest>,
) -> Result<Response, Problem> {
    let asked = PlanQuery::parse(raw.as_deref(), format)?;
    let task = st.task(request).await??;
    let store = st.store.clone();
    let (rendered, stored) = st
        .pool
        .solve(task, move |mut traj| {
            if let Some(refused) = asked.refusal(&traj) {
                return (Err(refused), None);
            }
            let size = traj.heap_bytes();
            let limit = store.bounds().max_bytes;
            if size > limit {
                traj.add_warning(format!(
                    "the plan ({size} bytes) is larger than the plan store ({limit} bytes); it was not stored"
                ));
            }
            let traj = Arc::new(traj);
            // A durable store's write runs beside the rendering; the answer waits for both.
            let id = store.keeps(&traj).then(new_id);
            let write = id.clone().map(|id| store.write(id, traj.clone()));
            (render(&traj, id.as_deref(), format, asked.fields), id.zip(write))
        })
        .await?;
    let mut resp = rendered?;
    if let Some((id, write)) = stored {
        // A plan the store cannot keep is a 503, never a 201 that is later missing.
        crate::http::store_bound(st.config.store_timeout, write)
            .await?
            .map_err(|e| Problem::internal(format!("the store call failed: {e}")))??;
        *resp.status_mut() = StatusCode::CREATED;
        if let Ok(v) = HeaderValue::from_str(&format!("/v1/plans/{id}")) {
            resp.headers_mut().insert(header::LOCATION, v);
        }
    }
    Ok(resp)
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
pub async fn list_plans(State(st): State<AppState>) -> Result<Json<Vec<PlanEntry>>, Problem> {
    Ok(Json(st.store_call(|s| s.list()).await?))
}

/// Read a stored plan.
///
/// Plans are kept first in, first out within the store's bounds (count and bytes); an
/// evicted plan is a 404 like an unknown one.
#[utoipa::path(
    get,
    path = "/plans/{id}",
    tag = "plans",
    params(("id" = String, Path, description = "Plan id from Location"), PlanQuery),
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
    RawQuery(raw): RawQuery,
) -> Result<Response, Problem> {
    let asked = PlanQuery::parse(raw.as_deref(), format)?;
    let traj = st.stored_plan(&id).await?;
    if let Some(refused) = asked.refusal(&traj) {
        return Err(refused);
    }
    // Rendering a long plan takes a while; keep it off the runtime's threads.
    tokio::task::spawn_blocking(move || render(&traj, Some(&id), format, asked.fields))
        .await
        .map_err(|e| Problem::internal(format!("rendering failed: {e}")))?
}

/// Query parameters of `GET /v1/plans/{id}/joint_trajectory`.
#[derive(Debug, Default, Deserialize, utoipa::IntoParams)]
#[serde(deny_unknown_fields)]
#[into_params(parameter_in = Query)]
pub struct JointTrajectoryQuery {
    /// Time between points (s), 0.001 to 10; default the plan's sample interval.
    #[param(minimum = 0.001, maximum = 10.0)]
    interval: Option<f64>,
}

/// A stored plan as a ROS 2 `trajectory_msgs/JointTrajectory`.
///
/// The executable motion at `interval` (default the plan's Ts), as JSON in the message's
/// own shape (rosbridge's and `rclpy`'s): `joint_names`, and `points` of `positions`,
/// `velocities`, `accelerations` and `time_from_start` `{sec, nanosec}`. It starts and
/// ends at rest, every point within the robot's limits: a ROS 2 bridge can hand it to a
/// `joint_trajectory_controller` unchanged. At most 200,000 points.
#[utoipa::path(
    get,
    path = "/plans/{id}/joint_trajectory",
    tag = "plans",
    params(("id" = String, Path, description = "Plan id from Location"), JointTrajectoryQuery),
    responses(
        (status = 200, description = "The trajectory message", body = JointTrajectory),
        JointTrajectoryErrors
    ),
    security((), ("bearer" = []))
)]
pub async fn get_joint_trajectory(
    State(st): State<AppState>,
    Path(id): Path<String>,
    RawQuery(raw): RawQuery,
) -> Result<Response, Problem> {
    let q: JointTrajectoryQuery = query(raw.as_deref())?;
    let mut p = Problems::default();
    let interval = q
        .interval
        .and_then(|v| p.number("/query/interval", v, 0.001, 10.0));
    p.finish()?;
    let traj = st.stored_plan(&id).await?;
    tokio::task::spawn_blocking(move || {
        let message = joint_trajectory(&traj, interval).map_err(|e| match e {
            JointTrajectoryError::TooLong { .. } => {
                Problem::from(ValidationError::one("/query/interval", e.to_string()))
            }
            JointTrajectoryError::NotExecutable(_) => {
                Problem::new(ProblemType::NotExecutable, e.to_string())
            }
            JointTrajectoryError::Fault(f) => Problem::internal(f.to_string()),
        })?;
        let bytes = serde_json::to_vec(&message).map_err(|e| Problem::internal(e.to_string()))?;
        Ok(([(header::CONTENT_TYPE, "application/json")], bytes).into_response())
    })
    .await
    .map_err(|e| Problem::internal(format!("rendering failed: {e}")))?
}

/// Which parts of a plan its JSON answer holds.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize, utoipa::ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum Fields {
    /// The whole plan.
    #[default]
    All,
    /// `joint_samples` (each sample's `t` and `joints`) in place of `samples`: about 170
    /// bytes a sample (7 joints) instead of about 800.
    Joints,
    /// Everything but `samples`: about 1.5 kB, where each sample adds about 800 bytes.
    Summary,
}

/// Query parameters of `POST /v1/plans` and `GET /v1/plans/{id}`.
#[derive(Debug, Default, Deserialize, utoipa::IntoParams)]
#[serde(deny_unknown_fields)]
#[into_params(parameter_in = Query)]
pub struct PlanQuery {
    /// `all` (default); `joints`: each sample as its time and joints only (in
    /// `joint_samples`), for a client that needs the path but not each sample's figures;
    /// or `summary`: the plan without its samples, for a list, a dashboard's figures, or
    /// a client that takes the motion from a stream. The plan is stored whole either way.
    /// `joints` and `summary` are JSON only.
    #[param(inline)]
    fields: Option<Fields>,
    /// `true`: answer the plan only when it is clean, with no flagged sample, no
    /// warning and an executable motion; otherwise a 422 lists each reason (and a new
    /// plan is not stored). Default `false`.
    strict: Option<bool>,
}

/// What a plan's query asks of its answer.
#[derive(Debug, Clone, Copy)]
struct Asked {
    fields: Fields,
    strict: bool,
}

impl Asked {
    /// The strict refusal of `traj`, when strict was asked and it has a reason.
    fn refusal(self, traj: &Trajectory) -> Option<Problem> {
        self.strict
            .then(|| traj.strict_refusal("/query/strict"))
            .flatten()
            .map(Problem::from)
    }
}

impl PlanQuery {
    /// The fields asked for (only `all` has a CSV form) and whether strictly.
    fn parse(raw: Option<&str>, format: Format) -> Result<Asked, Problem> {
        let q = query::<PlanQuery>(raw)?;
        let asked = Asked {
            fields: q.fields.unwrap_or_default(),
            strict: q.strict.unwrap_or(false),
        };
        let name = match asked.fields {
            Fields::All => return Ok(asked),
            Fields::Joints => "joints",
            Fields::Summary => "summary",
        };
        if format == Format::Csv {
            return Err(ValidationError::one(
                "/query/fields",
                format!("'{name}' is a JSON answer; a CSV answer is the samples: ask for application/json"),
            )
            .into());
        }
        Ok(asked)
    }
}

/// The plan as a response body in `format`. CPU work: callers run it off the runtime.
fn render(
    traj: &Trajectory,
    id: Option<&str>,
    format: Format,
    fields: Fields,
) -> Result<Response, Problem> {
    let bytes = match format {
        Format::Json => {
            let body = traj.body(id);
            let body = match fields {
                Fields::All => body,
                Fields::Joints => body.joints_only(),
                Fields::Summary => body.summary_only(),
            };
            serde_json::to_vec(&body).map_err(|e| e.to_string())
        }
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
