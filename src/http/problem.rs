//! RFC 9457 problem details: the one error body of the API. Every error the server
//! answers, axum's own rejections included, goes through [`Problem`], so a client needs
//! one parser for all of them. The kinds of problem are one enum, [`ProblemType`], each
//! with its slug (`/problems/<slug>` is the `type`), status and title; the OpenAPI
//! document lists them.

use super::pool::SolveError;
use crate::names::variant_name;
use crate::{FieldError, ValidationError};
use axum::http::{HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde::Serialize;
use utoipa::ToSchema;

/// Media type of every error body.
pub const PROBLEM_JSON: &str = "application/problem+json";

/// Every kind of problem the API answers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, ToSchema)]
#[serde(rename_all = "kebab-case")]
pub enum ProblemType {
    /// 400: the body is not JSON.
    MalformedJson,
    /// 400: the body could not be read.
    BadBody,
    /// 400: a WebSocket route was asked without a WebSocket upgrade.
    WebsocketRequired,
    /// 401: a token is configured and the request lacks it.
    Unauthorized,
    /// 404: no such route, plan or robot.
    NotFound,
    /// 405: the route does not serve this method.
    MethodNotAllowed,
    /// 406: `Accept` allows no format the route serves.
    NotAcceptable,
    /// 408: the body stalled.
    BodyTimeout,
    /// 413: the body is over the limit.
    BodyTooLarge,
    /// 414: the request target is longer than the server reads.
    UriTooLong,
    /// 415: the body is not JSON by its `Content-Type`.
    UnsupportedMediaType,
    /// 409: the plan's motion cannot be run to its end (its summary says from when and
    /// why), so it is not streamed.
    NotExecutable,
    /// 422: the request is well-formed but cannot be planned; `errors` lists each field.
    Validation,
    /// 431: the request's header fields are larger than the server reads.
    HeadersTooLarge,
    /// 500: a fault of the server.
    Internal,
    /// 503: every solve worker is busy (and, for a plan, the queue full).
    Busy,
    /// 503: every stream slot is taken.
    TooManyStreams,
    /// 503: every connection slot is taken by a connection with a request in progress.
    TooManyConnections,
    /// 503: the solve passed the time limit.
    SolveTimeout,
    /// 503: the server is shutting down.
    ShuttingDown,
    /// 503: the plan store cannot be read or written now (its database is unreachable).
    StoreUnavailable,
    /// 500: a stored plan's bytes are damaged (their checksum does not match); none of
    /// its numbers are served.
    PlanDamaged,
}

impl ProblemType {
    /// Every kind, for the OpenAPI document.
    pub const ALL: [ProblemType; 22] = [
        ProblemType::MalformedJson,
        ProblemType::BadBody,
        ProblemType::WebsocketRequired,
        ProblemType::Unauthorized,
        ProblemType::NotFound,
        ProblemType::MethodNotAllowed,
        ProblemType::NotAcceptable,
        ProblemType::BodyTimeout,
        ProblemType::BodyTooLarge,
        ProblemType::UriTooLong,
        ProblemType::UnsupportedMediaType,
        ProblemType::NotExecutable,
        ProblemType::Validation,
        ProblemType::HeadersTooLarge,
        ProblemType::Internal,
        ProblemType::Busy,
        ProblemType::TooManyStreams,
        ProblemType::TooManyConnections,
        ProblemType::SolveTimeout,
        ProblemType::ShuttingDown,
        ProblemType::StoreUnavailable,
        ProblemType::PlanDamaged,
    ];

    /// The HTTP status of this kind.
    pub fn status(self) -> StatusCode {
        use ProblemType::*;
        match self {
            MalformedJson | BadBody | WebsocketRequired => StatusCode::BAD_REQUEST,
            Unauthorized => StatusCode::UNAUTHORIZED,
            NotFound => StatusCode::NOT_FOUND,
            MethodNotAllowed => StatusCode::METHOD_NOT_ALLOWED,
            NotAcceptable => StatusCode::NOT_ACCEPTABLE,
            BodyTimeout => StatusCode::REQUEST_TIMEOUT,
            BodyTooLarge => StatusCode::PAYLOAD_TOO_LARGE,
            UriTooLong => StatusCode::URI_TOO_LONG,
            UnsupportedMediaType => StatusCode::UNSUPPORTED_MEDIA_TYPE,
            NotExecutable => StatusCode::CONFLICT,
            Validation => StatusCode::UNPROCESSABLE_ENTITY,
            HeadersTooLarge => StatusCode::REQUEST_HEADER_FIELDS_TOO_LARGE,
            Internal | PlanDamaged => StatusCode::INTERNAL_SERVER_ERROR,
            Busy | TooManyStreams | TooManyConnections | SolveTimeout | ShuttingDown
            | StoreUnavailable => StatusCode::SERVICE_UNAVAILABLE,
        }
    }

    /// Short summary of the kind.
    pub fn title(self) -> &'static str {
        use ProblemType::*;
        match self {
            MalformedJson => "Malformed JSON",
            BadBody => "Unreadable body",
            WebsocketRequired => "WebSocket upgrade required",
            Unauthorized => "Unauthorized",
            NotFound => "Not found",
            MethodNotAllowed => "Method not allowed",
            NotAcceptable => "Not acceptable",
            BodyTimeout => "Body too slow",
            BodyTooLarge => "Body too large",
            UriTooLong => "Request target too long",
            UnsupportedMediaType => "Unsupported media type",
            NotExecutable => "Plan not executable",
            Validation => "Invalid request",
            HeadersTooLarge => "Header fields too large",
            Internal => "Internal error",
            Busy => "All solve workers are busy",
            TooManyStreams => "Too many streams",
            TooManyConnections => "Too many connections",
            SolveTimeout => "Solve timed out",
            ShuttingDown => "Shutting down",
            StoreUnavailable => "Plan store unavailable",
            PlanDamaged => "Stored plan damaged",
        }
    }

    /// The `type` URI, relative to the server: `/problems/<slug>`.
    pub fn uri(self) -> String {
        format!("/problems/{}", variant_name(&self))
    }
}

/// An RFC 9457 problem.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct Problem {
    /// A URI reference naming the problem type, `/problems/<slug>` with a slug of
    /// `ProblemType`; relative to the server.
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
    /// A problem of `kind` without field errors.
    pub fn new(kind: ProblemType, detail: impl Into<String>) -> Self {
        Self {
            kind: kind.uri(),
            title: kind.title().to_owned(),
            status: kind.status().as_u16(),
            detail: detail.into(),
            errors: Vec::new(),
            retry_after: None,
        }
    }

    /// The same problem, telling the client to retry after `seconds`.
    pub fn retry_after(mut self, seconds: u32) -> Self {
        self.retry_after = Some(seconds);
        self
    }

    /// 422: a well-formed request that cannot be planned; lists every bad field.
    ///
    /// An answer stays small whatever was sent: at most `MAX_LISTED_ERRORS` entries,
    /// each message cut at `MAX_MESSAGE_CHARS` characters (a parser's message may quote
    /// much of a megabyte document back).
    pub fn validation(e: ValidationError) -> Self {
        let total = e.errors.len();
        let mut errors: Vec<FieldError> = e
            .errors
            .into_iter()
            .take(MAX_LISTED_ERRORS)
            .map(|mut f| {
                f.message = shortened(f.message);
                f
            })
            .collect();
        let detail = if total == 1 {
            format!("{}: {}", errors[0].pointer, errors[0].message)
        } else {
            format!("{total} fields are invalid; see errors")
        };
        if total > MAX_LISTED_ERRORS {
            errors.push(FieldError {
                pointer: String::new(),
                message: format!(
                    "{} more errors are not listed; fix these first",
                    total - MAX_LISTED_ERRORS
                ),
            });
        }
        Self {
            errors,
            ..Self::new(ProblemType::Validation, detail)
        }
    }

    /// 500: a fault of the server, never of the request. Only reachable through a bug.
    pub fn internal(detail: impl Into<String>) -> Self {
        Self::new(ProblemType::Internal, detail)
    }

    /// The status as a `StatusCode`.
    pub fn status_code(&self) -> StatusCode {
        StatusCode::from_u16(self.status).unwrap_or(StatusCode::INTERNAL_SERVER_ERROR)
    }
}

/// Most field errors one answer lists.
pub const MAX_LISTED_ERRORS: usize = 100;
/// Longest message of one field error, in characters.
pub const MAX_MESSAGE_CHARS: usize = 1_000;

/// `message`, cut at [`MAX_MESSAGE_CHARS`] characters with a note of how much was left.
fn shortened(message: String) -> String {
    match message.char_indices().nth(MAX_MESSAGE_CHARS) {
        None => message,
        Some((end, _)) => format!(
            "{}… ({} more bytes not shown)",
            &message[..end],
            message.len() - end
        ),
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
    Problem::new(
        ProblemType::NotFound,
        format!("no route for {}", uri.path()),
    )
}

/// Fallback for known routes asked with a method they do not serve; axum adds `Allow`.
pub async fn wrong_method(method: axum::http::Method, uri: axum::http::Uri) -> Problem {
    Problem::new(
        ProblemType::MethodNotAllowed,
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
            SolveError::Busy { workers, queue } => Problem::new(
                ProblemType::Busy,
                match queue {
                    Some(places) => format!(
                        "all {workers} solve workers are busy (--workers) and all {places} places of the queue are taken (--queue); retry shortly"
                    ),
                    None => format!("all {workers} solve workers are busy (--workers); retry shortly"),
                },
            )
            .retry_after(1),
            SolveError::TimedOut(limit) => Problem::new(
                ProblemType::SolveTimeout,
                format!(
                    "the solve was stopped after {} s (--solve-timeout-s); shorten the path, \
                     lower solver.max_rounds or widen solver.error_band",
                    limit.as_secs_f64()
                ),
            ),
            SolveError::Cancelled => shutting_down(),
            SolveError::Internal(msg) => Problem::internal(msg),
        }
    }
}

/// A plan store that failed: 503, so that a client retries rather than trusts an answer
/// the store did not keep; a damaged plan, 500 (retrying does not mend it).
impl From<crate::http::store::StoreError> for Problem {
    fn from(e: crate::http::store::StoreError) -> Self {
        tracing::error!(error = %e, "plan store");
        match e {
            crate::http::store::StoreError::Damaged { .. } => {
                Problem::new(ProblemType::PlanDamaged, e.to_string())
            }
            _ => Problem::new(ProblemType::StoreUnavailable, e.to_string()).retry_after(1),
        }
    }
}

/// 503 while the server shuts down.
pub fn shutting_down() -> Problem {
    Problem::new(ProblemType::ShuttingDown, "the server is shutting down").retry_after(5)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_kind_has_a_slug_a_title_and_an_error_status() {
        for kind in ProblemType::ALL {
            assert!(kind.uri().len() > "/problems/".len(), "{kind:?}");
            assert!(!kind.title().is_empty());
            assert!(kind.status().is_client_error() || kind.status().is_server_error());
        }
        assert_eq!(
            ProblemType::TooManyStreams.uri(),
            "/problems/too-many-streams"
        );
    }
}
