//! `GET /`: the operator dashboard, a single page with its assets embedded in the binary
//! (uPlot vendored from npm in `assets/uplot/`); nothing is fetched from outside, and the
//! page talks only to this server's API.

use super::docs::asset;
use crate::http::AppState;
use axum::Router;
use axum::routing::get;

const INDEX: &str = include_str!("../../../assets/dashboard/index.html");
const SCRIPT: &str = include_str!("../../../assets/dashboard/dashboard.js");
const STYLE: &str = include_str!("../../../assets/dashboard/dashboard.css");
const UPLOT: &str = include_str!("../../../assets/uplot/uPlot.iife.min.js");
const UPLOT_CSS: &str = include_str!("../../../assets/uplot/uPlot.min.css");
const CASE1: &str = include_str!("../../../examples/paper-case1-five-link.json");
const CASE2: &str = include_str!("../../../examples/paper-case2-iiwa7.json");
const SCARA: &str = include_str!("../../../examples/urdf-scara-lift.json");
const POSE: &str = include_str!("../../../examples/iiwa7-circle-pose.json");

/// The dashboard routes (outside `/v1`, so the page loads without a token; its API calls
/// carry the token the operator types).
pub fn router() -> Router<AppState> {
    const JS: &str = "text/javascript";
    const JSON: &str = "application/json";
    Router::new()
        .route("/", get(|| asset("text/html; charset=utf-8", INDEX)))
        .route("/dashboard/dashboard.js", get(|| asset(JS, SCRIPT)))
        .route("/dashboard/dashboard.css", get(|| asset("text/css", STYLE)))
        .route("/dashboard/uPlot.iife.min.js", get(|| asset(JS, UPLOT)))
        .route(
            "/dashboard/uPlot.min.css",
            get(|| asset("text/css", UPLOT_CSS)),
        )
        .route("/dashboard/examples/case1.json", get(|| asset(JSON, CASE1)))
        .route("/dashboard/examples/case2.json", get(|| asset(JSON, CASE2)))
        .route("/dashboard/examples/scara.json", get(|| asset(JSON, SCARA)))
        .route("/dashboard/examples/pose.json", get(|| asset(JSON, POSE)))
}
