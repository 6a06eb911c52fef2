//! `/openapi.json` and `/docs`: the generated document and a vendored Swagger UI
//! (embedded in the binary; nothing is fetched at build or run time).

use crate::http::AppState;
use axum::Router;
use axum::extract::State;
use axum::http::header;
use axum::response::{IntoResponse, Response};
use axum::routing::get;

const INDEX: &str = include_str!("../../../assets/swagger-ui/index.html");
const INIT: &str = include_str!("../../../assets/swagger-ui/init.js");
const BUNDLE: &str = include_str!("../../../assets/swagger-ui/swagger-ui-bundle.js");
const CSS: &str = include_str!("../../../assets/swagger-ui/swagger-ui.css");

/// The docs routes (not part of the API document itself).
pub fn router() -> Router<AppState> {
    Router::new()
        .route("/openapi.json", get(openapi_json))
        .route("/docs", get(|| asset("text/html; charset=utf-8", INDEX)))
        .route("/docs/", get(|| asset("text/html; charset=utf-8", INDEX)))
        .route("/docs/init.js", get(|| asset("text/javascript", INIT)))
        .route(
            "/docs/swagger-ui-bundle.js",
            get(|| asset("text/javascript", BUNDLE)),
        )
        .route("/docs/swagger-ui.css", get(|| asset("text/css", CSS)))
}

async fn openapi_json(State(st): State<AppState>) -> Response {
    (
        [(header::CONTENT_TYPE, "application/json")],
        st.openapi_json.clone(),
    )
        .into_response()
}

pub(crate) async fn asset(content_type: &'static str, body: &'static str) -> Response {
    (
        [
            (header::CONTENT_TYPE, content_type),
            (header::CACHE_CONTROL, "public, max-age=3600"),
        ],
        body,
    )
        .into_response()
}
