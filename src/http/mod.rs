//! The HTTP service: axum only. Handlers translate between HTTP and the library; the
//! planner, validation and output contract live in the core and are not repeated here.
//!
//! [`app`] builds the router (tested in-process and over a socket), [`serve`] runs it
//! on a listener until a shutdown signal, then drains open requests for a bounded grace
//! period.

mod auth;
mod connections;
mod extract;
mod metrics;
mod negotiate;
mod openapi;
mod pool;
mod problem;
mod routes;
mod schema;
mod shape;
mod store;
mod stream;

pub use auth::Token;
pub use connections::ConnectionLimits;
pub use problem::{PROBLEM_JSON, Problem, ProblemType};
pub use store::{StoreBounds, StoreUrl};
pub use stream::StreamConfig;

use crate::{Limits, RobotLibrary};
use axum::Router;
use axum::http::{HeaderName, HeaderValue, Method, Request, header};
use std::net::SocketAddr;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Duration;
use tokio::net::TcpListener;
use tokio::sync::{Semaphore, watch};
use tower_http::cors::{AllowOrigin, CorsLayer};
use tower_http::request_id::{
    MakeRequestId, PropagateRequestIdLayer, RequestId, SetRequestIdLayer,
};
use tower_http::timeout::RequestBodyTimeoutLayer;
use tower_http::trace::TraceLayer;
use utoipa::OpenApi as _;
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

/// Everything the server can be told at start.
#[derive(Debug, Clone)]
pub struct Config {
    /// Address to listen on.
    pub bind: SocketAddr,
    /// Concurrent solves.
    pub workers: usize,
    /// Plans and comparisons that may wait for a worker when all are busy; one more is
    /// refused with 503 (streams never wait).
    pub queue: usize,
    /// Per-request caps (samples, rounds, explorations, iterations).
    pub limits: Limits,
    /// Largest request body (bytes).
    pub max_body_bytes: usize,
    /// Plan store bounds.
    pub store: StoreBounds,
    /// Where plans are kept (`memory` unless set; the command line's default is SQLite).
    pub store_url: StoreUrl,
    /// Longest solve before it is stopped.
    pub solve_timeout: Duration,
    /// Longest wait for the plan store to answer one call (a database that froze).
    pub store_timeout: Duration,
    /// Longest pause while a client sends its body.
    pub body_timeout: Duration,
    /// Bearer token required on `/v1/*`; `None` leaves the API open.
    pub token: Option<Token>,
    /// Origins allowed by CORS; empty sends no CORS headers.
    pub cors_origins: Vec<String>,
    /// How long open requests may finish after a shutdown signal.
    pub grace: Duration,
    /// Stream bounds and defaults.
    pub streams: StreamConfig,
    /// URDF robots validated at once; more wait. A megabyte of URDF takes a few hundred
    /// milliseconds and tens of megabytes to parse, so this bounds the memory that
    /// concurrent uploads can take.
    pub urdf_workers: usize,
    /// Connection bounds.
    pub connections: ConnectionLimits,
}

impl Default for Config {
    fn default() -> Self {
        let cores = std::thread::available_parallelism().map_or(2, |n| n.get());
        Self {
            bind: SocketAddr::from(([127, 0, 0, 1], 8080)),
            workers: cores,
            queue: cores,
            limits: Limits {
                // JSON of a 7-joint sample is about 400 bytes: 100,000 samples is 40 MB.
                max_samples: 100_000,
                ..Limits::default()
            },
            max_body_bytes: 1 << 20,
            store: StoreBounds {
                max_plans: 1_000,
                max_bytes: 512 << 20,
            },
            store_url: StoreUrl::Memory,
            solve_timeout: Duration::from_secs(120),
            store_timeout: Duration::from_secs(10),
            body_timeout: Duration::from_secs(10),
            token: None,
            cors_origins: Vec::new(),
            grace: Duration::from_secs(10),
            streams: StreamConfig::default(),
            urdf_workers: 2,
            connections: ConnectionLimits::default(),
        }
    }
}

/// Shared state of the handlers.
#[derive(Clone)]
pub struct AppState {
    config: Arc<Config>,
    library: Arc<RobotLibrary>,
    pool: Arc<pool::SolvePool>,
    store: Arc<store::PlanStore>,
    metrics: Arc<metrics::Metrics>,
    openapi_json: axum::body::Bytes,
    shutdown: watch::Sender<bool>,
    streams: Arc<Semaphore>,
    urdf: Arc<Semaphore>,
    pacer: stream::pacer::Pacer,
}

/// Why the server's state could not be set up.
#[derive(Debug, thiserror::Error)]
pub enum StartError {
    /// The stream pacer thread could not be started.
    #[error("cannot start the stream pacer: {0}")]
    Pacer(#[from] std::io::Error),
    /// The metrics registry refused a metric.
    #[error("cannot register the metrics: {0}")]
    Metrics(#[from] prometheus::Error),
    /// The plan store could not be opened.
    #[error("cannot open the plan store: {0}")]
    Store(#[from] store::StoreError),
}

impl AppState {
    /// State for `config` over `library`.
    pub fn new(config: Config, library: RobotLibrary) -> Result<Self, StartError> {
        let metrics = Arc::new(metrics::Metrics::new()?);
        Ok(Self {
            pool: Arc::new(pool::SolvePool::new(
                config.workers,
                config.queue,
                config.solve_timeout,
                metrics.clone(),
            )),
            store: Arc::new(store::PlanStore::open(&config.store_url, config.store)?),
            metrics,
            library: Arc::new(library),
            openapi_json: openapi_json().into(),
            streams: Arc::new(Semaphore::new(config.streams.max_streams)),
            urdf: Arc::new(Semaphore::new(config.urdf_workers)),
            config: Arc::new(config),
            shutdown: watch::Sender::new(false),
            pacer: stream::pacer::Pacer::start()?,
        })
    }

    /// Runs a store call on a blocking thread (a durable store reads and writes its
    /// database, and the PostgreSQL client cannot run inside the runtime); a failed store,
    /// or one that does not answer within `--store-timeout-s`, is a 503.
    async fn store_call<T: Send + 'static>(
        &self,
        call: impl FnOnce(&store::PlanStore) -> Result<T, store::StoreError> + Send + 'static,
    ) -> Result<T, problem::Problem> {
        self.store_call_within(self.config.store_timeout, call)
            .await
    }

    /// [`AppState::store_call`], answered within `bound`. A call past it goes on on its
    /// thread (a database frozen mid-call holds it), but the request is answered.
    async fn store_call_within<T: Send + 'static>(
        &self,
        bound: Duration,
        call: impl FnOnce(&store::PlanStore) -> Result<T, store::StoreError> + Send + 'static,
    ) -> Result<T, problem::Problem> {
        let store = self.store.clone();
        store_bound(bound, tokio::task::spawn_blocking(move || call(&store)))
            .await?
            .map_err(|e| problem::Problem::internal(format!("the store call failed: {e}")))?
            .map_err(problem::Problem::from)
    }

    /// The stored plan `id`, or a 404 that says why it may be gone.
    async fn stored_plan(&self, id: &str) -> Result<Arc<crate::Trajectory>, problem::Problem> {
        let key = id.to_owned();
        let found = self.store_call(move |s| s.get(&key)).await?;
        found.ok_or_else(|| {
            let b = self.store.bounds();
            problem::Problem::new(
                problem::ProblemType::NotFound,
                format!(
                    "no stored plan has id '{id}'; plans are evicted oldest first past {} plans or {} bytes",
                    b.max_plans, b.max_bytes
                ),
            )
        })
    }

    /// Where this server keeps its plans.
    pub fn store_url(&self) -> &StoreUrl {
        &self.config.store_url
    }

    fn is_shutting_down(&self) -> bool {
        *self.shutdown.borrow()
    }

    /// Validates a plan request into a task. A URDF robot is an XML document of up to the
    /// body limit, whose parse takes a few hundred milliseconds per megabyte: such a
    /// request is validated on a blocking thread, not on the runtime that paces streams,
    /// and at most `urdf_workers` at once (the others wait their turn). A request with an
    /// approach, whose pose search and move are work too, is validated on one as well.
    /// The outer error is that thread failing; the inner one the request's problems.
    async fn task(
        &self,
        request: crate::PlanRequest,
    ) -> Result<Result<crate::Task, crate::ValidationError>, problem::Problem> {
        let urdf = matches!(request.robot, crate::task::RobotRef::Urdf(_));
        if !urdf && request.approach.is_none() {
            return Ok(request.validate(&self.library, &self.config.limits));
        }
        let permit = match urdf {
            true => Some(self.urdf.clone().acquire_owned().await.map_err(|_| {
                problem::Problem::internal("the URDF validation slots were closed")
            })?),
            false => None,
        };
        let (library, limits) = (self.library.clone(), self.config.limits.clone());
        tokio::task::spawn_blocking(move || {
            let _permit = permit;
            request.validate(&library, &limits)
        })
        .await
        .map_err(|e| problem::Problem::internal(format!("validation stopped: {e}")))
    }
}

/// The routes and their OpenAPI document, from one definition. `guard` wraps the `/v1`
/// routes and `/metrics` (with the token check when serving; unchanged for the
/// document). Probes stay open, as a load balancer or kubelet sends no token; metrics
/// tell how busy the service is and what it plans, so they are not.
fn routes(
    guard: impl Fn(OpenApiRouter<AppState>) -> OpenApiRouter<AppState>,
) -> OpenApiRouter<AppState> {
    let v1 = OpenApiRouter::new()
        .routes(routes!(
            routes::plans::create_plan,
            routes::plans::list_plans
        ))
        .routes(routes!(routes::plans::get_plan))
        .routes(routes!(routes::plans::get_joint_trajectory))
        .routes(routes!(routes::streams::stream_plan))
        .routes(routes!(routes::streams::stream_plan_ws))
        .routes(routes!(routes::streams::create_stream))
        .routes(routes!(routes::comparisons::create_comparison))
        .routes(routes!(routes::robots::list_robots))
        .routes(routes!(routes::robots::get_robot));
    OpenApiRouter::with_openapi(openapi::ApiDoc::openapi())
        .nest("/v1", guard(v1))
        .routes(routes!(routes::ops::healthz))
        .routes(routes!(routes::ops::readyz))
        .merge(guard(
            OpenApiRouter::new().routes(routes!(routes::ops::metrics)),
        ))
}

/// The OpenAPI document, with the bounds validation enforces.
pub fn openapi() -> utoipa::openapi::OpenApi {
    let (_, mut doc) = routes(|v1| v1).split_for_parts();
    schema::apply_bounds(&mut doc, &openapi::bounds());
    schema::tag_unions(&mut doc);
    openapi::stream_parameters(&mut doc);
    openapi::request_examples(&mut doc);
    doc
}

/// A plan request read from JSON text, with every shape error listed as the API lists
/// them (the CLI's `plan` reads its files through this).
pub fn parse_plan_request(text: &str) -> Result<crate::PlanRequest, crate::ValidationError> {
    crate::PlanRequest::from_json(text).map_err(|e| match crate::json::parse(text.as_bytes()) {
        Ok(value) => shape::all_errors("PlanRequest", &value, e),
        Err(_) => e,
    })
}

/// The documented bounds the document has no place for (a test keeps this empty).
pub fn unplaced_bounds() -> Vec<crate::validation::Documented> {
    let (_, mut doc) = routes(|v1| v1).split_for_parts();
    schema::apply_bounds(&mut doc, &openapi::bounds())
}

/// The OpenAPI document as pretty JSON, as checked in at `openapi/openapi.json`.
pub fn openapi_json() -> String {
    let mut text = openapi().to_pretty_json().unwrap_or_default();
    text.push('\n');
    text
}

/// `call`'s output, or a 503 once it has taken `bound`: a plan store that froze is
/// answered, not waited for.
async fn store_bound<T>(
    bound: Duration,
    call: impl Future<Output = T>,
) -> Result<T, problem::Problem> {
    tokio::time::timeout(bound, call).await.map_err(|_| {
        problem::Problem::new(
            problem::ProblemType::StoreUnavailable,
            format!(
                "the plan store did not answer within {} s (--store-timeout-s)",
                bound.as_secs_f64()
            ),
        )
        .retry_after(1)
    })
}

/// Request ids: a per-process random prefix and a counter, unique and cheap.
#[derive(Clone)]
struct NextRequestId {
    prefix: u32,
    counter: Arc<AtomicU64>,
}

impl MakeRequestId for NextRequestId {
    fn make_request_id<B>(&mut self, _: &Request<B>) -> Option<RequestId> {
        let n = self.counter.fetch_add(1, Ordering::Relaxed);
        HeaderValue::from_str(&format!("{:08x}-{n}", self.prefix))
            .ok()
            .map(RequestId::new)
    }
}

/// The whole application: routes, fallbacks, auth, CORS, metrics, tracing, request ids.
pub fn app(state: AppState) -> Router {
    let auth = axum::middleware::from_fn_with_state(state.clone(), auth::require_token);
    let (api, _) = routes(|v1| v1.route_layer(auth.clone())).split_for_parts();
    let config = state.config.clone();
    let mut router = api
        .merge(routes::docs::router())
        .merge(routes::dashboard::router())
        .fallback(problem::no_route)
        .method_not_allowed_fallback(problem::wrong_method)
        .layer(axum::middleware::from_fn(connections::bound_head))
        .layer(axum::middleware::from_fn_with_state(
            state.metrics.clone(),
            metrics::count_requests,
        ))
        .layer(RequestBodyTimeoutLayer::new(config.body_timeout));
    if !config.cors_origins.is_empty() {
        let origins: Vec<HeaderValue> = config
            .cors_origins
            .iter()
            .filter_map(|o| HeaderValue::from_str(o).ok())
            .collect();
        router = router.layer(
            CorsLayer::new()
                .allow_origin(AllowOrigin::list(origins))
                .allow_methods([Method::GET, Method::POST])
                .allow_headers([header::CONTENT_TYPE, header::AUTHORIZATION, header::ACCEPT])
                .expose_headers([header::LOCATION, HeaderName::from_static("x-request-id")]),
        );
    }
    let ids = NextRequestId {
        prefix: rand::random(),
        counter: Arc::new(AtomicU64::new(1)),
    };
    router
        .layer(PropagateRequestIdLayer::x_request_id())
        .layer(
            TraceLayer::new_for_http()
                .make_span_with(|req: &Request<_>| {
                    let id = req
                        .headers()
                        .get("x-request-id")
                        .and_then(|v| v.to_str().ok())
                        .unwrap_or("-");
                    let route = req
                        .extensions()
                        .get::<axum::extract::MatchedPath>()
                        .map_or(req.uri().path(), |p| p.as_str());
                    tracing::info_span!("request", id, method = %req.method(), route)
                })
                .on_request(())
                .on_response(
                    |resp: &axum::response::Response, latency: Duration, _: &tracing::Span| {
                        tracing::info!(
                            status = resp.status().as_u16(),
                            // Whole microseconds: `0.055`, not `0.054883999999999995`.
                            latency_ms = (latency.as_secs_f64() * 1e6).round() / 1e3,
                            "answered"
                        );
                    },
                ),
        )
        .layer(SetRequestIdLayer::x_request_id(ids))
        .with_state(state)
}

/// Serves `state` on `listener` until `signal` resolves, then lets open requests finish
/// for the configured grace period; requests still open after it are dropped, which
/// cancels their solves. Each connection is served under [`ConnectionLimits`].
pub async fn serve(
    listener: TcpListener,
    state: AppState,
    signal: impl Future<Output = ()> + Send + 'static,
) -> std::io::Result<()> {
    let grace = state.config.grace;
    let shutdown = state.shutdown.clone();
    let connections = Arc::new(connections::Connections::new(
        state.config.connections.clone(),
        state.metrics.clone(),
    ));
    let app = app(state);
    let mut open = tokio::task::JoinSet::new();
    let mut signal = std::pin::pin!(signal);
    loop {
        tokio::select! {
            () = &mut signal => break,
            accepted = listener.accept() => match accepted {
                Ok((tcp, _)) => {
                    open.spawn(connections.clone().serve(tcp, app.clone(), shutdown.subscribe()));
                }
                Err(e) => {
                    // Out of descriptors (or a connection reset before it was taken):
                    // wait a little rather than spin; the cap keeps this rare.
                    tracing::warn!(error = %e, "accept failed");
                    tokio::time::sleep(Duration::from_millis(100)).await;
                }
            },
            Some(_) = open.join_next(), if !open.is_empty() => {}
        }
    }
    tracing::info!("shutdown signal: draining open requests");
    shutdown.send_replace(true);
    drop(listener);
    let drained = async { while open.join_next().await.is_some() {} };
    if tokio::time::timeout(grace, drained).await.is_err() {
        tracing::warn!(
            grace_s = grace.as_secs_f64(),
            "grace period over; dropping open requests"
        );
    }
    Ok(())
}

/// Resolves on SIGTERM or Ctrl-C.
pub async fn shutdown_signal() {
    let ctrl_c = async {
        let _ = tokio::signal::ctrl_c().await;
    };
    #[cfg(unix)]
    let term = async {
        match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
            Ok(mut s) => {
                s.recv().await;
            }
            Err(_) => std::future::pending::<()>().await,
        }
    };
    #[cfg(not(unix))]
    let term = std::future::pending::<()>();
    tokio::select! {
        () = ctrl_c => {},
        () = term => {},
    }
}
