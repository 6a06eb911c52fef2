//! Content negotiation for plan bodies: JSON (the default) or CSV for spreadsheet and
//! MATLAB users, chosen from `Accept` by quality value. An `Accept` that allows neither
//! is a 406 problem rather than a silent JSON answer.

use super::problem::Problem;
use axum::extract::FromRequestParts;
use axum::http::request::Parts;
use axum::http::{StatusCode, header};

/// The body format of a plan response.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// `application/json`.
    Json,
    /// `text/csv`: `t,q1..qn,x,y,z,error`.
    Csv,
}

impl Format {
    /// The `Content-Type` of a body in this format.
    pub fn content_type(self) -> &'static str {
        match self {
            Format::Json => "application/json",
            Format::Csv => "text/csv; charset=utf-8",
        }
    }
}

/// Picks the format from an `Accept` header value; `None` when it allows neither.
pub fn choose(accept: Option<&str>) -> Option<Format> {
    let Some(accept) = accept.filter(|a| !a.trim().is_empty()) else {
        return Some(Format::Json);
    };
    let (mut json_q, mut csv_q) = (0.0f64, 0.0f64);
    for range in accept.split(',') {
        let mut parts = range.split(';');
        let media = parts.next().unwrap_or("").trim().to_ascii_lowercase();
        let q = parts
            .filter_map(|p| p.trim().strip_prefix("q="))
            .find_map(|v| v.trim().parse::<f64>().ok())
            .filter(|q| q.is_finite())
            .unwrap_or(1.0)
            .clamp(0.0, 1.0);
        match media.as_str() {
            "application/json" | "application/*" => json_q = json_q.max(q),
            "text/csv" | "text/*" => csv_q = csv_q.max(q),
            "*/*" => {
                json_q = json_q.max(q);
                csv_q = csv_q.max(q * 0.999);
            }
            _ => {}
        }
    }
    if json_q <= 0.0 && csv_q <= 0.0 {
        None
    } else if csv_q > json_q {
        Some(Format::Csv)
    } else {
        Some(Format::Json)
    }
}

impl<S: Send + Sync> FromRequestParts<S> for Format {
    type Rejection = Problem;

    async fn from_request_parts(parts: &mut Parts, _: &S) -> Result<Self, Problem> {
        let accept = parts
            .headers
            .get(header::ACCEPT)
            .and_then(|v| v.to_str().ok());
        choose(accept).ok_or_else(|| {
            Problem::new(
                StatusCode::NOT_ACCEPTABLE,
                "not-acceptable",
                "Not acceptable",
                format!(
                    "Accept is '{}'; plans are served as application/json or text/csv",
                    accept.unwrap_or("")
                ),
            )
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quality_values_decide() {
        assert_eq!(choose(None), Some(Format::Json));
        assert_eq!(choose(Some("text/csv")), Some(Format::Csv));
        assert_eq!(choose(Some("*/*")), Some(Format::Json));
        assert_eq!(
            choose(Some("application/json;q=0.5, text/csv")),
            Some(Format::Csv)
        );
        assert_eq!(
            choose(Some("text/csv;q=0.2, application/json")),
            Some(Format::Json)
        );
        assert_eq!(choose(Some("text/html")), None);
        assert_eq!(choose(Some("text/csv;q=0")), None);
    }
}
