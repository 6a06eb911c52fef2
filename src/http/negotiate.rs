//! Content negotiation by quality value: plan bodies are JSON (the default) or CSV for
//! spreadsheet and MATLAB users; streams are SSE (the default) or NDJSON. An `Accept` that allows neither
//! is a 406 problem rather than a silent JSON answer.

use super::problem::{Problem, ProblemType};
use axum::extract::FromRequestParts;
use axum::http::header;
use axum::http::request::Parts;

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

/// The offer in `offers` (most preferred first) that `accept` rates highest by quality
/// value, ties going to the earlier offer; `None` when it allows none of them. A missing
/// or empty `Accept` takes the first offer. Each offer takes the quality of the most
/// specific range that matches it (RFC 9110, 12.5.1): `text/csv` over `text/*` over
/// `*/*`, so `application/json;q=0, */*;q=0.5` refuses JSON.
pub fn best<T: Copy>(accept: Option<&str>, offers: &[(&str, T)]) -> Option<T> {
    let Some(accept) = accept.filter(|a| !a.trim().is_empty()) else {
        return offers.first().map(|o| o.1);
    };
    // Per offer: the specificity of the most specific range that matched (0 for none),
    // and its quality.
    let mut q_of = vec![(0u8, 0.0f64); offers.len()];
    for range in accept.split(',') {
        let mut parts = range.split(';');
        let media = parts.next().unwrap_or("").trim().to_ascii_lowercase();
        let q = parts
            .filter_map(|p| p.trim().strip_prefix("q="))
            .find_map(|v| v.trim().parse::<f64>().ok())
            .filter(|q| q.is_finite())
            .unwrap_or(1.0)
            .clamp(0.0, 1.0);
        for ((offer, _), best_q) in offers.iter().zip(q_of.iter_mut()) {
            let kind = offer.split('/').next().unwrap_or("");
            let specificity = if media == *offer {
                3
            } else if media.strip_suffix("/*").is_some_and(|m| m == kind) {
                2
            } else if media == "*/*" {
                1
            } else {
                0
            };
            let (known, known_q) = *best_q;
            if specificity > known {
                *best_q = (specificity, q);
            } else if specificity == known && specificity > 0 {
                *best_q = (known, known_q.max(q));
            }
        }
    }
    let mut pick: Option<(f64, T)> = None;
    for ((_, q), (_, value)) in q_of.into_iter().zip(offers) {
        if q > 0.0 && pick.is_none_or(|(best_q, _)| q > best_q) {
            pick = Some((q, *value));
        }
    }
    pick.map(|p| p.1)
}

/// A 406 naming what `accept` asked for and what this route serves.
pub fn not_acceptable(accept: Option<&str>, served: &str) -> Problem {
    Problem::new(
        ProblemType::NotAcceptable,
        format!("Accept is '{}'; {served}", accept.unwrap_or("")),
    )
}

/// Picks the format from an `Accept` header value; `None` when it allows neither.
pub fn choose(accept: Option<&str>) -> Option<Format> {
    best(
        accept,
        &[
            ("application/json", Format::Json),
            ("text/csv", Format::Csv),
        ],
    )
}

impl<S: Send + Sync> FromRequestParts<S> for Format {
    type Rejection = Problem;

    async fn from_request_parts(parts: &mut Parts, _: &S) -> Result<Self, Problem> {
        let accept = parts
            .headers
            .get(header::ACCEPT)
            .and_then(|v| v.to_str().ok());
        choose(accept).ok_or_else(|| {
            not_acceptable(accept, "plans are served as application/json or text/csv")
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
        // The most specific range decides, not the highest quality.
        assert_eq!(
            choose(Some("application/json;q=0, */*;q=0.5")),
            Some(Format::Csv)
        );
        assert_eq!(choose(Some("text/*;q=0.1, */*")), Some(Format::Json));
    }
}
