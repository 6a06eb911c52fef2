//! Calls of the plan API with a blocking client, and the checks of its problem answers.

use super::server::Server;
use reqwest::StatusCode;
use reqwest::blocking::{Client, Response};
use serde_json::Value;

pub fn client() -> Client {
    Client::builder()
        .timeout(super::stream_client::answer_timeout())
        .build()
        .expect("client")
}

/// GETs `path` and reads its JSON body.
pub fn get_json(server: &Server, path: &str) -> Value {
    client()
        .get(server.url(path))
        .send()
        .and_then(|r| r.json())
        .unwrap_or_else(|e| panic!("GET {path}: {e}"))
}

pub fn post(server: &Server, body: &Value) -> Response {
    client()
        .post(server.url("/v1/plans"))
        .json(body)
        .send()
        .expect("POST /v1/plans")
}

/// Asserts an RFC 9457 problem with `status`, and returns its body.
pub fn problem(resp: Response, status: StatusCode) -> Value {
    assert_eq!(resp.status(), status);
    let ct = resp.headers()["content-type"].to_str().expect("ascii");
    assert_eq!(ct, "application/problem+json");
    let body: Value = resp.json().expect("problem JSON");
    assert_eq!(body["status"], status.as_u16(), "{body}");
    for key in ["type", "title", "detail"] {
        assert!(body[key].is_string(), "problem lacks {key}: {body}");
    }
    body
}

/// Asserts a 422 whose errors include `pointer`, with a message containing `words`.
pub fn invalid(server: &Server, body: &Value, pointer: &str, words: &str) {
    let p = problem(post(server, body), StatusCode::UNPROCESSABLE_ENTITY);
    let errors = p["errors"].as_array().expect("errors list");
    assert!(
        errors
            .iter()
            .any(|e| e["pointer"] == pointer
                && e["message"].as_str().is_some_and(|m| m.contains(words))),
        "no error at {pointer} containing '{words}': {p}"
    );
}
