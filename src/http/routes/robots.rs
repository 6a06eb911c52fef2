//! `GET /v1/robots` and `GET /v1/robots/{id}`: the robot library as data.

use crate::http::AppState;
use crate::http::openapi::RobotErrors;
use crate::http::problem::{Problem, ProblemType};
use crate::robot::RobotInfo;
use axum::Json;
use axum::extract::{Path, State};
use axum::response::{IntoResponse, Response};

/// List the robots: the built-in ones and those loaded from `--robots-dir`.
#[utoipa::path(
    get,
    path = "/robots",
    tag = "robots",
    responses((status = 200, description = "Every robot, with limits in rad and rad/s", body = Vec<RobotInfo>), RobotErrors),
    security((), ("bearer" = []))
)]
pub async fn list_robots(State(st): State<AppState>) -> Response {
    let infos: Vec<_> = st.library.iter().map(|r| r.info()).collect();
    Json(infos).into_response()
}

/// One built-in robot.
#[utoipa::path(
    get,
    path = "/robots/{id}",
    tag = "robots",
    params(("id" = String, Path, description = "Robot id, e.g. kuka-iiwa7-r800")),
    responses((status = 200, description = "The robot, with limits in rad and rad/s", body = RobotInfo), RobotErrors),
    security((), ("bearer" = []))
)]
pub async fn get_robot(
    State(st): State<AppState>,
    Path(id): Path<String>,
) -> Result<Response, Problem> {
    let robot = st.library.get(&id).ok_or_else(|| {
        Problem::new(
            ProblemType::NotFound,
            format!(
                "no built-in robot has id '{id}'; known: {}",
                st.library.ids().join(", ")
            ),
        )
    })?;
    Ok(Json(robot.info()).into_response())
}
