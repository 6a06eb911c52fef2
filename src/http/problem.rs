//! RFC 9457 problem details: the one error body of the API. Every error the server
//! answers, axum's own rejections included, goes through [`Problem`], so a client needs
//! one parser for all of them.

use super::pool::SolveError;
use crate::{FieldError, ValidationError};
use axum::http::{HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde::Serialize;
use utoipa::ToSchema;

/// Media type of every error body.
pub const PROBLEM_JSON: &str = "application/problem+json";

/// An RFC 9457 problem.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct Problem {
    /// A URI reference naming the problem type; relative to the server.
    #[serde(rename = "type")]
    #[schema(example = "/problems/validation")]
    pub kind: String,
    /// Short summary of the problem type.
    pub title: String,
    /// HTTP status code.
    #[schema(minimum = 400, maximum = 599)]
    pub status: u16,
    /// What went wrong with this request, in words.
    pub detail: String,
    /// For validation problems: every bad field, by JSON pointer into the request.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub errors: Vec<FieldError>,
    /// Seconds to wait before retrying (503 only); also sent as `Retry-After`.
    #[serde(skip)]
    retry_after: Option<u32>,
}

impl Problem {
    /// A problem without field errors.
    pub fn new(status: StatusCode, kind: &str, title: &str, detail: impl Into<String>) -> Self {
        Self {
            kind: format!("/problems/{kind}"),
            title: title.to_owned(),
            status: status.as_u16(),
            detail: detail.into(),
            errors: Vec::new(),
            retry_after: None,
        }
    }

    /// 400: the body is not JSON.
    pub fn malformed(detail: impl Into<String>) -> Self {
        Self::new(
            StatusCode::BAD_REQUEST,
            "malformed-json",
            "Malformed JSON",
            detail,
        )
    }

    /// 422: a well-formed request that cannot be planned; lists every bad field.
    pub fn validation(e: ValidationError) -> Self {
        let detail = if e.errors.len() == 1 {
            format!("{}: {}", e.errors[0].pointer, e.errors[0].message)
        } else {
            format!("{} fields are invalid; see errors", e.errors.len())
        };
        Self {
            errors: e.errors,
            ..Self::new(
                StatusCode::UNPROCESSABLE_ENTITY,
                "validation",
                "Invalid request",
                detail,
            )
        }
    }

    /// 404.
    pub fn not_found(detail: impl Into<String>) -> Self {
        Self::new(StatusCode::NOT_FOUND, "not-found", "Not found", detail)
    }

    /// 503 with `Retry-After`.
    pub fn unavailable(kind: &str, title: &str, detail: impl Into<String>, retry: u32) -> Self {
        Self {
            retry_after: Some(retry),
            ..Self::new(StatusCode::SERVICE_UNAVAILABLE, kind, title, detail)
        }
    }

    /// 500: a fault of the server, never of the request. Only reachable through a bug.
    pub fn internal(detail: impl Into<String>) -> Self {
        Self::new(
            StatusCode::INTERNAL_SERVER_ERROR,
            "internal",
            "Internal error",
            detail,
        )
    }

    /// The status as a `StatusCode`.
    pub fn status_code(&self) -> StatusCode {
        StatusCode::from_u16(self.status).unwrap_or(StatusCode::INTERNAL_SERVER_ERROR)
    }
}

impl IntoResponse for Problem {
    fn into_response(self) -> Response {
        let status = self.status_code();
        let body = serde_json::to_vec(&self).unwrap_or_else(|_| b"{}".to_vec());
        let mut resp = (status, body).into_response();
        let headers = resp.headers_mut();
        headers.insert(header::CONTENT_TYPE, HeaderValue::from_static(PROBLEM_JSON));
        if let Some(s) = self.retry_after {
            headers.insert(header::RETRY_AFTER, HeaderValue::from(s));
        }
        resp
    }
}

impl From<ValidationError> for Problem {
    fn from(e: ValidationError) -> Self {
        Self::validation(e)
    }
}

/// Fallback for unknown routes.
pub async fn no_route(uri: axum::http::Uri) -> Problem {
    Problem::not_found(format!("no route for {}", uri.path()))
}

/// Fallback for known routes asked with a method they do not serve; axum adds `Allow`.
pub async fn wrong_method(method: axum::http::Method, uri: axum::http::Uri) -> Problem {
    Problem::new(
        StatusCode::METHOD_NOT_ALLOWED,
        "method-not-allowed",
        "Method not allowed",
        format!(
            "{} does not serve {method}; see the Allow header",
            uri.path()
        ),
    )
}

/// The problem for a solve that produced no result.
impl From<SolveError> for Problem {
    fn from(e: SolveError) -> Self {
        match e {
            SolveError::Busy { workers } => Problem::unavailable(
                "busy",
                "All solve workers are busy",
                format!("all {workers} solve workers are busy (--workers); retry shortly"),
                1,
            ),
            SolveError::TimedOut(limit) => Problem::new(
                StatusCode::SERVICE_UNAVAILABLE,
                "solve-timeout",
                "Solve timed out",
                format!(
                    "the solve was stopped after {} s (--solve-timeout-s); shorten the path, \
                 lower solver.max_rounds or widen solver.error_band",
                    limit.as_secs_f64()
                ),
            ),
            SolveError::Cancelled => Problem::unavailable(
                "shutting-down",
                "Shutting down",
                "the server is shutting down",
                5,
            ),
            SolveError::Internal(msg) => Problem::internal(msg),
        }
    }
}
