//! Request extraction with problem+json rejections. axum's `Json` answers its rejections
//! in plain text and loses the field position; this extractor checks the media type
//! (415), the size (413, from the declared length or while reading), a stalled body
//! (408), the JSON syntax (400), a key named twice (422) and the shape (422 with a JSON
//! pointer), in that order.

use super::AppState;
use super::problem::{Problem, ProblemType};
use crate::json::{JsonError, duplicate_key};
use crate::validation::in_json_words;
use crate::{PlanRequest, ValidationError};
use axum::extract::{FromRequest, Request};
use axum::http::header;

/// A body type built from parsed JSON, naming the bad field by JSON pointer.
pub trait FromJsonValue: Sized {
    /// The body's component in the OpenAPI document, which lists its every shape error.
    const SCHEMA: &'static str;

    /// Builds the value, or says which field has the wrong shape.
    fn from_json_value(value: &serde_json::Value) -> Result<Self, ValidationError>;
}

impl FromJsonValue for PlanRequest {
    const SCHEMA: &'static str = "PlanRequest";

    fn from_json_value(value: &serde_json::Value) -> Result<Self, ValidationError> {
        PlanRequest::from_value(value)
    }
}

/// A JSON body of type `T`, parsed but not yet validated against the robot library.
pub struct Body<T>(pub T);

impl<T: FromJsonValue + Send + 'static> FromRequest<AppState> for Body<T> {
    type Rejection = Problem;

    async fn from_request(req: Request, state: &AppState) -> Result<Self, Problem> {
        require_json(req.headers())?;
        let limit = state.config.max_body_bytes;
        let too_large = || {
            Problem::new(
                ProblemType::BodyTooLarge,
                format!("the body exceeds the limit of {limit} bytes (--max-body-bytes)"),
            )
        };
        // Refuse a declared oversize body before reading any of it.
        let declared = req
            .headers()
            .get(header::CONTENT_LENGTH)
            .and_then(|v| v.to_str().ok()?.parse::<u64>().ok());
        if declared.is_some_and(|n| n > limit as u64) {
            return Err(too_large());
        }
        let bytes = axum::body::to_bytes(req.into_body(), limit)
            .await
            .map_err(|e| {
                let mut source: Option<&dyn std::error::Error> = Some(&e);
                while let Some(s) = source {
                    if s.is::<http_body_util::LengthLimitError>() {
                        return too_large();
                    }
                    if s.is::<tower_http::timeout::TimeoutError>() {
                        return Problem::new(
                            ProblemType::BodyTimeout,
                            "the body stalled for longer than the body timeout (--body-timeout-s)",
                        );
                    }
                    source = s.source();
                }
                Problem::new(
                    ProblemType::BadBody,
                    format!("the body could not be read: {e}"),
                )
            })?;
        // Parsing and listing shape errors is work in proportion to the body: it runs
        // on a blocking thread, never on the runtime's, so that no body delays a probe
        // or a stream.
        tokio::task::spawn_blocking(move || read_body::<T>(&bytes))
            .await
            .unwrap_or_else(|e| Err(Problem::internal(format!("reading the body failed: {e}"))))
    }
}

/// The body `bytes` as JSON, then as `T`, or the problem with every shape error listed.
fn read_body<T: FromJsonValue>(bytes: &[u8]) -> Result<Body<T>, Problem> {
    let value = crate::json::parse(bytes).map_err(|e| match e {
        JsonError::Syntax(e) => Problem::new(
            ProblemType::MalformedJson,
            format!("the body is not valid JSON: {e}"),
        ),
        JsonError::DuplicateKey { pointer, key } => {
            Problem::validation(ValidationError::one(pointer, duplicate_key(&key)))
        }
    })?;
    T::from_json_value(&value)
        .map(Body)
        .map_err(|e| Problem::validation(super::shape::all_errors(T::SCHEMA, &value, e)))
}

/// `application/json` or any `application/*+json`, with or without parameters.
fn require_json(headers: &axum::http::HeaderMap) -> Result<(), Problem> {
    let unsupported = |detail: String| Problem::new(ProblemType::UnsupportedMediaType, detail);
    let Some(ct) = headers.get(header::CONTENT_TYPE) else {
        return Err(unsupported(
            "the body must be sent with Content-Type: application/json".into(),
        ));
    };
    let essence = ct
        .to_str()
        .unwrap_or("")
        .split(';')
        .next()
        .unwrap_or("")
        .trim()
        .to_ascii_lowercase();
    let json = essence == "application/json"
        || (essence.starts_with("application/") && essence.ends_with("+json"));
    if json {
        Ok(())
    } else {
        Err(unsupported(format!(
            "Content-Type is '{essence}'; this route takes application/json"
        )))
    }
}

/// A query string as `T`, with every failing parameter named (`/query/<name>`). serde
/// stops at the first bad parameter; every field of a query struct is optional, so each
/// parameter is then read alone to name every bad one.
pub(crate) fn query<T: serde::de::DeserializeOwned>(
    raw: Option<&str>,
) -> Result<T, ValidationError> {
    let raw = raw.unwrap_or("");
    let first = match query_one::<T>(raw) {
        Ok(v) => return Ok(v),
        Err(e) => e,
    };
    let mut errors = Vec::new();
    for (key, value) in form_urlencoded::parse(raw.as_bytes()) {
        let alone: String = form_urlencoded::Serializer::new(String::new())
            .append_pair(&key, &value)
            .finish();
        if let Err(e) = query_one::<T>(&alone) {
            errors.extend(e.errors.into_iter().map(|mut e| {
                e.message = number_words(e.message, &value);
                e
            }));
        }
    }
    // A parameter named twice, say, fails only together: keep serde's own error then.
    if errors.is_empty() {
        return Err(first);
    }
    Err(ValidationError { errors })
}

/// Rust's number-parsing messages in JSON words, with the value given.
fn number_words(message: String, value: &str) -> String {
    let wanted = match message.as_str() {
        "invalid float literal" | "cannot parse float from empty string" => "a number",
        "invalid digit found in string" | "number too large to fit in target type" => {
            "a whole number >= 0"
        }
        "cannot parse integer from empty string" => "a whole number >= 0",
        _ => return message,
    };
    format!("must be {wanted}, got '{value}'")
}

/// serde's first error of a query string, at its parameter.
fn query_one<T: serde::de::DeserializeOwned>(raw: &str) -> Result<T, ValidationError> {
    let de = serde_urlencoded::Deserializer::new(form_urlencoded::parse(raw.as_bytes()));
    serde_path_to_error::deserialize(de).map_err(|e| {
        let path = e.path().to_string();
        let pointer = if path == "." {
            "/query".to_owned()
        } else {
            format!("/query/{path}")
        };
        ValidationError::one(pointer, in_json_words(&e.into_inner().to_string()))
    })
}
