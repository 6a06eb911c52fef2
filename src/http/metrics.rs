//! Prometheus metrics in the text exposition format (version 0.0.4), kept by hand: a
//! handful of counters, gauges and one histogram do not justify a metrics framework.
//! Route labels come from the matched route template (`/v1/plans/{id}`), never the raw
//! path, so a scanner cannot grow the label set without bound.

use axum::extract::{MatchedPath, Request, State};
use axum::middleware::Next;
use axum::response::Response;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::sync::Mutex;
use std::sync::atomic::{AtomicI64, AtomicU64, Ordering};
use std::time::Duration;

/// Upper bounds of the solve-duration histogram buckets (s).
const SOLVE_BUCKETS_S: [f64; 12] = [
    0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1.0, 5.0, 30.0,
];

/// The server's counters and gauges.
#[derive(Debug, Default)]
pub struct Metrics {
    requests: Mutex<BTreeMap<(String, String, u16), u64>>,
    solve_buckets: [AtomicU64; SOLVE_BUCKETS_S.len()],
    solve_count: AtomicU64,
    solve_sum_us: AtomicU64,
    solves_running: AtomicI64,
    solves_rejected: AtomicU64,
    solves_cancelled: AtomicU64,
    solves_timed_out: AtomicU64,
    streams_open: AtomicI64,
    setpoints_sent: AtomicU64,
    stream_ends: Mutex<BTreeMap<&'static str, u64>>,
}

impl Metrics {
    /// Counts one answered request.
    pub fn record_request(&self, route: &str, method: &str, status: u16) {
        if let Ok(mut m) = self.requests.lock() {
            *m.entry((route.to_owned(), method.to_owned(), status))
                .or_default() += 1;
        }
    }

    /// Counts one finished solve and its duration.
    pub fn record_solve(&self, took: Duration) {
        let s = took.as_secs_f64();
        for (bucket, bound) in self.solve_buckets.iter().zip(SOLVE_BUCKETS_S) {
            if s <= bound {
                bucket.fetch_add(1, Ordering::Relaxed);
            }
        }
        self.solve_count.fetch_add(1, Ordering::Relaxed);
        self.solve_sum_us
            .fetch_add(took.as_micros() as u64, Ordering::Relaxed);
    }

    /// A solve thread started (`+1`) or ended (`-1`).
    pub fn solves_running_add(&self, d: i64) {
        self.solves_running.fetch_add(d, Ordering::Relaxed);
    }
    /// Solves running now.
    pub fn solves_running(&self) -> i64 {
        self.solves_running.load(Ordering::Relaxed)
    }
    /// A solve refused because every worker was busy.
    pub fn solve_rejected(&self) {
        self.solves_rejected.fetch_add(1, Ordering::Relaxed);
    }
    /// A solve stopped before the end (client gone, time limit or shutdown).
    pub fn solve_cancelled(&self) {
        self.solves_cancelled.fetch_add(1, Ordering::Relaxed);
    }
    /// A solve stopped at the time limit.
    pub fn solve_timed_out(&self) {
        self.solves_timed_out.fetch_add(1, Ordering::Relaxed);
    }

    /// A stream opened (`+1`) or closed (`-1`).
    pub fn streams_open_add(&self, d: i64) {
        self.streams_open.fetch_add(d, Ordering::Relaxed);
    }
    /// Streams open now.
    pub fn streams_open(&self) -> i64 {
        self.streams_open.load(Ordering::Relaxed)
    }
    /// Setpoints handed to stream transports.
    pub fn setpoints_sent(&self, n: u64) {
        self.setpoints_sent.fetch_add(n, Ordering::Relaxed);
    }
    /// A stream ended: `end` when complete, else its abort reason.
    pub fn stream_ended(&self, how: &'static str) {
        if let Ok(mut m) = self.stream_ends.lock() {
            *m.entry(how).or_default() += 1;
        }
    }

    /// The exposition text. `stored` is (plans, bytes) in the plan store.
    pub fn render(&self, stored: (usize, usize)) -> String {
        let mut out = String::new();
        let _ = writeln!(
            out,
            "# HELP basplan_http_requests_total HTTP requests answered, by route, method and status.\n\
             # TYPE basplan_http_requests_total counter"
        );
        if let Ok(m) = self.requests.lock() {
            for ((route, method, status), n) in m.iter() {
                let _ = writeln!(
                    out,
                    "basplan_http_requests_total{{route=\"{}\",method=\"{method}\",status=\"{status}\"}} {n}",
                    escape(route)
                );
            }
        }
        let _ = writeln!(
            out,
            "# HELP basplan_solve_duration_seconds Wall time of finished solves.\n\
             # TYPE basplan_solve_duration_seconds histogram"
        );
        for (bucket, bound) in self.solve_buckets.iter().zip(SOLVE_BUCKETS_S) {
            let _ = writeln!(
                out,
                "basplan_solve_duration_seconds_bucket{{le=\"{bound}\"}} {}",
                bucket.load(Ordering::Relaxed)
            );
        }
        let count = self.solve_count.load(Ordering::Relaxed);
        let sum = self.solve_sum_us.load(Ordering::Relaxed) as f64 / 1e6;
        let _ = writeln!(
            out,
            "basplan_solve_duration_seconds_bucket{{le=\"+Inf\"}} {count}\n\
             basplan_solve_duration_seconds_sum {sum}\n\
             basplan_solve_duration_seconds_count {count}"
        );
        let _ = writeln!(
            out,
            "# HELP basplan_streams_ended_total Streams ended, by how: end, or the abort reason.\n\
             # TYPE basplan_streams_ended_total counter"
        );
        if let Ok(m) = self.stream_ends.lock() {
            for (how, n) in m.iter() {
                let _ = writeln!(out, "basplan_streams_ended_total{{how=\"{how}\"}} {n}");
            }
        }
        let gauges: [(&str, &str, &str, String); 8] = [
            (
                "basplan_solves_running",
                "gauge",
                "Solves running now.",
                self.solves_running().to_string(),
            ),
            (
                "basplan_solves_rejected_total",
                "counter",
                "Solves refused with 503 because every worker was busy.",
                self.solves_rejected.load(Ordering::Relaxed).to_string(),
            ),
            (
                "basplan_solves_cancelled_total",
                "counter",
                "Solves stopped before the end: client gone, time limit or shutdown.",
                self.solves_cancelled.load(Ordering::Relaxed).to_string(),
            ),
            (
                "basplan_solves_timed_out_total",
                "counter",
                "Solves stopped at the solve time limit.",
                self.solves_timed_out.load(Ordering::Relaxed).to_string(),
            ),
            (
                "basplan_streams_open",
                "gauge",
                "Setpoint streams open now.",
                self.streams_open().to_string(),
            ),
            (
                "basplan_setpoints_sent_total",
                "counter",
                "Setpoints handed to stream transports.",
                self.setpoints_sent.load(Ordering::Relaxed).to_string(),
            ),
            (
                "basplan_stored_plans",
                "gauge",
                "Plans in the plan store.",
                stored.0.to_string(),
            ),
            (
                "basplan_stored_plan_bytes",
                "gauge",
                "Bytes held by the plans in the store.",
                stored.1.to_string(),
            ),
        ];
        for (name, kind, help, value) in gauges {
            let _ = writeln!(
                out,
                "# HELP {name} {help}\n# TYPE {name} {kind}\n{name} {value}"
            );
        }
        out
    }
}

/// Label values escape backslash, quote and newline.
fn escape(v: &str) -> String {
    v.replace('\\', "\\\\")
        .replace('"', "\\\"")
        .replace('\n', "\\n")
}

/// Middleware: counts every answered request by route template, method and status.
pub async fn count_requests(
    State(metrics): State<std::sync::Arc<Metrics>>,
    req: Request,
    next: Next,
) -> Response {
    let route = req
        .extensions()
        .get::<MatchedPath>()
        .map_or_else(|| "unmatched".to_owned(), |p| p.as_str().to_owned());
    let method = req.method().as_str().to_owned();
    let resp = next.run(req).await;
    metrics.record_request(&route, &method, resp.status().as_u16());
    resp
}
