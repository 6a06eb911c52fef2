//! Prometheus metrics of one server, on the `prometheus` crate's registry (one registry
//! per server, not a global one, so that several servers in one process keep their own
//! counts). Route labels come from the matched route template (`/v1/plans/{id}`), never
//! the raw path, so a scanner cannot grow the label set without bound.

use axum::extract::{MatchedPath, Request, State};
use axum::middleware::Next;
use axum::response::Response;
use prometheus::{
    Encoder as _, Histogram, HistogramOpts, IntCounter, IntCounterVec, IntGauge, Opts, Registry,
    TextEncoder,
};
use std::time::Duration;

/// Upper bounds of the solve-duration histogram buckets (s).
const SOLVE_BUCKETS_S: [f64; 12] = [
    0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1.0, 5.0, 30.0,
];

/// The server's counters, gauges and histogram.
#[derive(Debug, Clone)]
pub struct Metrics {
    registry: Registry,
    requests: IntCounterVec,
    solve_duration: Histogram,
    solves_running: IntGauge,
    solves_rejected: IntCounter,
    solves_cancelled: IntCounter,
    solves_timed_out: IntCounter,
    streams_open: IntGauge,
    setpoints_sent: IntCounter,
    stream_ends: IntCounterVec,
    stored_plans: IntGauge,
    stored_bytes: IntGauge,
    connections_open: IntGauge,
    connection_closes: IntCounterVec,
}

impl Metrics {
    /// Every metric, registered on a registry of its own. Fails only if two metrics had
    /// the same name, which the unit test rules out.
    pub fn new() -> prometheus::Result<Self> {
        let registry = Registry::new();
        Ok(Self {
            requests: counters(
                &registry,
                "basplan_http_requests_total",
                "HTTP requests answered (or dropped by the client: status 499), by route, method and status.",
                &["route", "method", "status"],
            )?,
            solve_duration: register(
                &registry,
                Histogram::with_opts(
                    HistogramOpts::new(
                        "basplan_solve_duration_seconds",
                        "Wall time of finished solves.",
                    )
                    .buckets(SOLVE_BUCKETS_S.to_vec()),
                ),
            )?,
            solves_running: gauge(&registry, "basplan_solves_running", "Solves running now.")?,
            solves_rejected: counter(
                &registry,
                "basplan_solves_rejected_total",
                "Solves refused with 503 because every worker was busy (and, for a plan, the queue full).",
            )?,
            solves_cancelled: counter(
                &registry,
                "basplan_solves_cancelled_total",
                "Solves stopped before the end: client gone, time limit or shutdown.",
            )?,
            solves_timed_out: counter(
                &registry,
                "basplan_solves_timed_out_total",
                "Solves stopped at the solve time limit.",
            )?,
            streams_open: gauge(
                &registry,
                "basplan_streams_open",
                "Setpoint streams open now.",
            )?,
            setpoints_sent: counter(
                &registry,
                "basplan_setpoints_sent_total",
                "Setpoints handed to stream transports.",
            )?,
            stream_ends: counters(
                &registry,
                "basplan_streams_ended_total",
                "Streams ended, by how: end, consumer_gone, or the abort reason.",
                &["how"],
            )?,
            stored_plans: gauge(
                &registry,
                "basplan_stored_plans",
                "Plans in the plan store.",
            )?,
            stored_bytes: gauge(
                &registry,
                "basplan_stored_plan_bytes",
                "Bytes held by the plans in the store.",
            )?,
            connections_open: gauge(
                &registry,
                "basplan_connections_open",
                "Client connections open now (upgraded WebSocket connections not counted).",
            )?,
            connection_closes: counters(
                &registry,
                "basplan_connections_closed_by_server_total",
                "Connections the server closed or refused: header_timeout, idle_timeout, evicted (idle, to make room under --max-connections) or refused (at the cap, none idle).",
                &["why"],
            )?,
            registry,
        })
    }
}

/// Registers `metric` on `registry` and keeps a handle.
fn register<M: prometheus::core::Collector + Clone + 'static>(
    registry: &Registry,
    metric: prometheus::Result<M>,
) -> prometheus::Result<M> {
    let metric = metric?;
    registry.register(Box::new(metric.clone()))?;
    Ok(metric)
}

fn counter(registry: &Registry, name: &str, help: &str) -> prometheus::Result<IntCounter> {
    register(registry, IntCounter::new(name, help))
}

fn counters(
    registry: &Registry,
    name: &str,
    help: &str,
    labels: &[&str],
) -> prometheus::Result<IntCounterVec> {
    register(registry, IntCounterVec::new(Opts::new(name, help), labels))
}

fn gauge(registry: &Registry, name: &str, help: &str) -> prometheus::Result<IntGauge> {
    register(registry, IntGauge::new(name, help))
}

impl Metrics {
    /// Counts one request by route template, method and status. Every label takes a
    /// bounded set of values: a template, a known method or `other`, a status code.
    pub fn record_request(&self, route: &str, method: &'static str, status: u16) {
        self.requests
            .with_label_values(&[route, method, &status.to_string()])
            .inc();
    }

    /// Counts one finished solve and its duration.
    pub fn record_solve(&self, took: Duration) {
        self.solve_duration.observe(took.as_secs_f64());
    }

    /// Marks a solve running until the guard is dropped.
    pub fn solve_running(&self) -> GaugeGuard {
        GaugeGuard::new(&self.solves_running)
    }
    /// Solves running now.
    pub fn solves_running(&self) -> i64 {
        self.solves_running.get()
    }
    /// A solve refused because every worker was busy.
    pub fn solve_rejected(&self) {
        self.solves_rejected.inc();
    }
    /// A solve stopped before the end (client gone, time limit or shutdown).
    pub fn solve_cancelled(&self) {
        self.solves_cancelled.inc();
    }
    /// A solve stopped at the time limit.
    pub fn solve_timed_out(&self) {
        self.solves_timed_out.inc();
    }

    /// Marks a stream open until the guard is dropped.
    pub fn stream_open(&self) -> GaugeGuard {
        GaugeGuard::new(&self.streams_open)
    }
    /// Setpoints handed to stream transports.
    pub fn setpoints_sent(&self, n: u64) {
        self.setpoints_sent.inc_by(n);
    }
    /// A stream ended: `end` when complete, `consumer_gone`, or its abort reason.
    pub fn stream_ended(&self, how: &'static str) {
        self.stream_ends.with_label_values(&[how]).inc();
    }

    /// Connections open now.
    pub fn set_connections(&self, n: usize) {
        self.connections_open.set(n as i64);
    }
    /// A connection closed or refused by the server, and why.
    pub fn connection_closed(&self, why: &'static str) {
        self.connection_closes.with_label_values(&[why]).inc();
    }

    /// The exposition text. `stored` is (plans, bytes) in the plan store.
    pub fn render(&self, stored: (usize, usize)) -> String {
        self.stored_plans.set(stored.0 as i64);
        self.stored_bytes.set(stored.1 as i64);
        let mut out = Vec::new();
        // Encoding in-memory text cannot fail for metrics this registry made.
        let _ = TextEncoder::new().encode(&self.registry.gather(), &mut out);
        String::from_utf8(out).unwrap_or_default()
    }
}

/// Holds a gauge one higher while it lives: a solve running, a stream open.
#[derive(Debug)]
pub struct GaugeGuard(IntGauge);

impl GaugeGuard {
    fn new(gauge: &IntGauge) -> Self {
        gauge.inc();
        Self(gauge.clone())
    }
}

impl Drop for GaugeGuard {
    fn drop(&mut self) {
        self.0.dec();
    }
}

/// Counts a request when it is answered, or with status 499 if the client went away
/// first and the answer was dropped unsent.
struct RequestCount {
    metrics: std::sync::Arc<Metrics>,
    route: String,
    method: &'static str,
    answered: bool,
}

/// The `method` label of a request: its method when HTTP defines it, else `other`, so
/// that requests with made-up methods cannot grow the label set.
fn method_label(method: &axum::http::Method) -> &'static str {
    const DEFINED: [&str; 9] = [
        "GET", "HEAD", "POST", "PUT", "DELETE", "CONNECT", "OPTIONS", "TRACE", "PATCH",
    ];
    DEFINED
        .into_iter()
        .find(|m| *m == method.as_str())
        .unwrap_or("other")
}

impl Drop for RequestCount {
    fn drop(&mut self) {
        if !self.answered {
            self.metrics.record_request(&self.route, self.method, 499);
        }
    }
}

/// Middleware: counts every request by route template, method and status.
pub async fn count_requests(
    State(metrics): State<std::sync::Arc<Metrics>>,
    req: Request,
    next: Next,
) -> Response {
    let route = req
        .extensions()
        .get::<MatchedPath>()
        .map_or_else(|| "unmatched".to_owned(), |p| p.as_str().to_owned());
    let mut count = RequestCount {
        metrics,
        route,
        method: method_label(req.method()),
        answered: false,
    };
    let resp = next.run(req).await;
    count
        .metrics
        .record_request(&count.route, count.method, resp.status().as_u16());
    count.answered = true;
    resp
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn metrics_register_and_render() {
        let m = Metrics::new().expect("metrics");
        m.record_request("/v1/plans", "POST", 201);
        m.record_solve(Duration::from_millis(3));
        {
            let _open = m.stream_open();
            assert!(m.render((0, 0)).contains("basplan_streams_open 1"));
        }
        let text = m.render((2, 100));
        for needle in [
            "basplan_http_requests_total{method=\"POST\",route=\"/v1/plans\",status=\"201\"} 1",
            "basplan_solve_duration_seconds_count 1",
            "basplan_streams_open 0",
            "basplan_stored_plans 2",
        ] {
            assert!(text.contains(needle), "{needle} missing from\n{text}");
        }
    }

    #[test]
    fn made_up_methods_share_one_label() {
        let made_up = axum::http::Method::from_bytes(b"QWERTYUIOPAS").expect("token");
        assert_eq!(method_label(&made_up), "other");
        assert_eq!(method_label(&axum::http::Method::PATCH), "PATCH");
    }
}
