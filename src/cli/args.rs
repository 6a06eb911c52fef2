//! The command line's arguments: the subcommands and every server setting, each flag
//! with its environment variable and its default taken from the library's own defaults.

use basplan::Limits;
use basplan::compare::{CompareOptions, Sweep, SweepParameter};
use basplan::http::{self, StoreBounds, Token};
use basplan::solve::Algorithm;
use clap::{Args, Parser, Subcommand, ValueEnum};
use serde::Deserialize as _;
use serde::de::IntoDeserializer as _;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::time::Duration;

/// Joint trajectories for redundant robot arms by Beetle Antennae Search.
#[derive(Parser)]
#[command(version, about, args_conflicts_with_subcommands = true)]
pub(crate) struct Cli {
    #[command(subcommand)]
    pub(crate) command: Option<Command>,
    /// A folder of your own robot files, loaded besides the built-in robots: `.json` (DH
    /// description, or a URDF robot object) and `.urdf` (root to the only leaf).
    #[arg(long, global = true, env = "BASPLAN_ROBOTS_DIR")]
    pub(crate) robots_dir: Option<PathBuf>,
    /// Server settings when no subcommand is given.
    #[command(flatten)]
    pub(crate) serve: ServeArgs,
}

#[derive(Subcommand)]
pub(crate) enum Command {
    /// Serve the HTTP API (the default when no subcommand is given).
    Serve(ServeArgs),
    /// Print the OpenAPI document (what `openapi/openapi.json` holds).
    Openapi {
        /// Write it here instead of standard output.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Plan a trajectory from a request file (JSON) and write it: the plan's JSON (as
    /// `POST /v1/plans` answers), its CSV, or a ROS 2 JointTrajectory.
    Plan {
        /// The plan request (see examples/); `-` reads standard input.
        request: PathBuf,
        /// Write the trajectory here instead of standard output.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Print only the summary, not every sample (JSON).
        #[arg(long, conflicts_with_all = ["format", "interval"])]
        summary: bool,
        /// What to write.
        #[arg(long, value_enum, default_value_t = PlanFormat::Json)]
        format: PlanFormat,
        /// `joint-trajectory`: time between points (s), 0.001 to 10; default the plan's
        /// sample interval.
        #[arg(long)]
        interval: Option<f64>,
        /// Write the plan only when it is clean (no flagged sample, no warning, an
        /// executable motion); otherwise print each reason and exit with status 3.
        #[arg(long)]
        strict: bool,
    },
    /// List the robots (built-in and `--robots-dir`) as JSON.
    Robots,
    /// Run the paper's comparison on a request: every algorithm over the same seeds at an
    /// equal budget (Table 1), to an equal precision (Table 2), and BAS parameter sweeps
    /// (Figs. 4–6). Prints Markdown tables; `--json` writes every run and row.
    Compare(CompareArgs),
}

/// What `plan` writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub(crate) enum PlanFormat {
    /// The plan as JSON, as `POST /v1/plans` answers it.
    Json,
    /// One row per sample, as `Accept: text/csv` gets it.
    Csv,
    /// The executable motion as a ROS 2 `trajectory_msgs/JointTrajectory` (JSON), as
    /// `GET /v1/plans/{id}/joint_trajectory` answers it.
    JointTrajectory,
}

/// The server's defaults, which the flags show and fall back to.
/// The plan store of `basplan serve`: a database in `basplan-data/` beside where the
/// service runs, created at first start.
const DEFAULT_STORE: &str = "sqlite://basplan-data/plans.sqlite3";

fn server_defaults() -> http::Config {
    http::Config::default()
}

/// The comparison's defaults, which the flags show and fall back to.
fn compare_defaults() -> CompareOptions {
    CompareOptions::default()
}

/// Settings of `basplan compare`.
#[derive(Args)]
pub(crate) struct CompareArgs {
    /// The plan request (see examples/); `-` reads standard input.
    pub(crate) request: PathBuf,
    /// Runs per algorithm and setting.
    #[arg(long, default_value_t = compare_defaults().runs)]
    pub(crate) runs: u32,
    /// Seeds are first-seed .. first-seed + runs.
    #[arg(long, default_value_t = compare_defaults().first_seed)]
    pub(crate) first_seed: u64,
    /// Algorithms to compare (default: all of them).
    #[arg(long, value_delimiter = ',', value_enum)]
    pub(crate) algorithms: Vec<Algorithm>,
    /// Equal-evaluation budget per sample (Table 1); 0 skips it.
    #[arg(long, default_value_t = compare_defaults().evaluations_per_sample.unwrap_or(0))]
    pub(crate) evaluations_per_sample: u64,
    /// Equal-time budget per sample in µs (Table 1); 0 skips it.
    #[arg(long, default_value_t = compare_defaults().microseconds_per_sample.unwrap_or(0.0))]
    pub(crate) microseconds_per_sample: f64,
    /// Error bands of the equal-precision experiment (Table 2), m; `none` skips it.
    #[arg(long, value_delimiter = ',', default_value = "0.001")]
    pub(crate) bands: Vec<String>,
    /// A BAS sweep `param=v1,v2,...` (explorations, c1, c2); repeat for several. Default:
    /// explorations=1,5,50, c1=0.5,5,25 and c2=0.5,5,25. `none` skips the sweeps.
    #[arg(long = "sweep")]
    pub(crate) sweeps: Vec<String>,
    /// Write the full report (every run, every row) as JSON here.
    #[arg(long)]
    pub(crate) json: Option<PathBuf>,
}

impl CompareArgs {
    pub(crate) fn options(&self) -> Result<CompareOptions, String> {
        let defaults = compare_defaults();
        let sweeps = if self.sweeps.is_empty() {
            defaults.sweeps
        } else if self.sweeps.iter().any(|s| s == "none") {
            Vec::new()
        } else {
            self.sweeps
                .iter()
                .map(|s| {
                    let (name, values) = s
                        .split_once('=')
                        .ok_or_else(|| format!("--sweep '{s}': expected param=v1,v2,..."))?;
                    let values = values
                        .split(',')
                        .map(|v| {
                            v.trim()
                                .parse::<f64>()
                                .map_err(|e| format!("--sweep '{s}': {e}"))
                        })
                        .collect::<Result<Vec<_>, _>>()?;
                    let parameter = SweepParameter::deserialize(name.into_deserializer()).map_err(
                        |_: serde::de::value::Error| {
                            format!("unknown sweep parameter '{name}'; known: explorations, c1, c2")
                        },
                    )?;
                    Ok(Sweep { parameter, values })
                })
                .collect::<Result<Vec<_>, String>>()?
        };
        if self.runs == 0 {
            return Err("--runs must be at least 1".into());
        }
        let bands = self
            .bands
            .iter()
            .filter(|b| b.as_str() != "none")
            .map(|b| {
                b.trim()
                    .parse::<f64>()
                    .map_err(|e| format!("--bands '{b}': {e}"))
            })
            .collect::<Result<Vec<_>, String>>()?;
        Ok(CompareOptions {
            runs: self.runs,
            first_seed: self.first_seed,
            algorithms: if self.algorithms.is_empty() {
                defaults.algorithms
            } else {
                self.algorithms.clone()
            },
            evaluations_per_sample: (self.evaluations_per_sample > 0)
                .then_some(self.evaluations_per_sample),
            microseconds_per_sample: (self.microseconds_per_sample > 0.0)
                .then_some(self.microseconds_per_sample),
            bands,
            sweeps,
        })
    }
}

/// Server settings; every flag also reads an environment variable.
#[derive(Args, Clone)]
pub(crate) struct ServeArgs {
    /// Address to listen on.
    #[arg(long, env = "BASPLAN_BIND", default_value = "127.0.0.1:8080")]
    pub(crate) bind: SocketAddr,
    /// Concurrent solves (default: the number of cores).
    #[arg(long, env = "BASPLAN_WORKERS", value_parser = clap::value_parser!(u16).range(1..=1024))]
    pub(crate) workers: Option<u16>,
    /// Plans and comparisons that may wait for a worker when all are busy (default: one
    /// per worker); more are refused with 503. Streams never wait.
    #[arg(long, env = "BASPLAN_QUEUE", value_parser = clap::value_parser!(u16).range(0..=4096))]
    pub(crate) queue: Option<u16>,
    /// Bearer token required on /v1/*; prefer the environment variable to the flag,
    /// which other users can see in the process list.
    #[arg(long, env = "BASPLAN_TOKEN", hide_env_values = true)]
    pub(crate) token: Option<String>,
    /// Origins allowed by CORS (repeat or comma-separate); none by default.
    #[arg(
        long = "cors-origin",
        env = "BASPLAN_CORS_ORIGINS",
        value_delimiter = ','
    )]
    pub(crate) cors_origins: Vec<String>,
    /// Log format.
    #[arg(long, env = "BASPLAN_LOG_FORMAT", value_enum, default_value_t = LogFormat::Plain)]
    pub(crate) log_format: LogFormat,
    /// Largest request body (bytes).
    #[arg(long, env = "BASPLAN_MAX_BODY_BYTES", default_value_t = server_defaults().max_body_bytes)]
    pub(crate) max_body_bytes: usize,
    /// Most samples in one plan.
    #[arg(long, env = "BASPLAN_MAX_SAMPLES", default_value_t = server_defaults().limits.max_samples)]
    pub(crate) max_samples: usize,
    /// Highest solver.max_rounds a request may ask for.
    #[arg(long, env = "BASPLAN_MAX_ROUNDS", default_value_t = server_defaults().limits.max_rounds)]
    pub(crate) max_rounds: u64,
    /// Where plans are kept: `sqlite://PATH` (durable: plans survive a restart) or
    /// `memory` (lost when the process stops).
    #[arg(long, env = "BASPLAN_STORE", default_value = DEFAULT_STORE)]
    pub(crate) store: http::StoreUrl,
    /// Most plans kept in the store (oldest evicted first).
    #[arg(long, env = "BASPLAN_STORE_PLANS", default_value_t = server_defaults().store.max_plans)]
    pub(crate) store_plans: usize,
    /// Most bytes of plans kept in the store (oldest evicted first).
    #[arg(long, env = "BASPLAN_STORE_BYTES", default_value_t = server_defaults().store.max_bytes)]
    pub(crate) store_bytes: usize,
    /// Longest solve (s) before it is stopped with a 503.
    #[arg(long, env = "BASPLAN_SOLVE_TIMEOUT_S", default_value_t = server_defaults().solve_timeout.as_secs_f64())]
    pub(crate) solve_timeout_s: f64,
    /// Longest wait (s) for the plan store to answer one call; past it the request is a
    /// 503 (a database that froze). `/readyz` waits at most 2 s.
    #[arg(long, env = "BASPLAN_STORE_TIMEOUT_S", default_value_t = server_defaults().store_timeout.as_secs_f64())]
    pub(crate) store_timeout_s: f64,
    /// Longest pause (s) while a client sends its body before a 408.
    #[arg(long, env = "BASPLAN_BODY_TIMEOUT_S", default_value_t = server_defaults().body_timeout.as_secs_f64())]
    pub(crate) body_timeout_s: f64,
    /// Grace period (s) for open requests after SIGTERM or Ctrl-C.
    #[arg(long, env = "BASPLAN_GRACE_S", default_value_t = server_defaults().grace.as_secs_f64())]
    pub(crate) grace_s: f64,
    /// Setpoint streams open at once; one more is refused with 503.
    #[arg(long, env = "BASPLAN_MAX_STREAMS", default_value_t = server_defaults().streams.max_streams)]
    pub(crate) max_streams: usize,
    /// Most setpoints in one stream.
    #[arg(long, env = "BASPLAN_STREAM_MAX_SETPOINTS", default_value_t = server_defaults().streams.max_setpoints)]
    pub(crate) stream_max_setpoints: u64,
    /// Heartbeat after this long (s) without a stream event.
    #[arg(long, env = "BASPLAN_STREAM_HEARTBEAT_S", default_value_t = server_defaults().streams.heartbeat.as_secs_f64())]
    pub(crate) stream_heartbeat_s: f64,
    /// A stream consumer that takes no event for this long (s) after it was due is
    /// aborted as too slow.
    #[arg(long, env = "BASPLAN_STREAM_MAX_LAG_S", default_value_t = server_defaults().streams.max_lag.as_secs_f64())]
    pub(crate) stream_max_lag_s: f64,
    /// Realtime lead (s) when a stream names none.
    #[arg(long, env = "BASPLAN_STREAM_LEAD_S", default_value_t = server_defaults().streams.default_lead.as_secs_f64())]
    pub(crate) stream_lead_s: f64,
    /// Largest WebSocket window of unacknowledged setpoints.
    #[arg(long, env = "BASPLAN_STREAM_MAX_WINDOW", default_value_t = server_defaults().streams.max_window)]
    pub(crate) stream_max_window: u64,
    /// Most time (s) a WebSocket gateway may hold a stream; then the stream ends with
    /// an `abort` (`held_too_long`) and frees its slot.
    #[arg(long, env = "BASPLAN_STREAM_MAX_HOLD_S", default_value_t = server_defaults().streams.max_hold.as_secs_f64())]
    pub(crate) stream_max_hold_s: f64,
    /// Socket send buffer (bytes) of a stream's connection, so that a stalled gateway is
    /// seen within a fraction of a second; 0 leaves the kernel's automatic sizing.
    #[arg(long, env = "BASPLAN_STREAM_SEND_BUFFER_BYTES", default_value_t = server_defaults().connections.stream_send_buffer)]
    pub(crate) stream_send_buffer_bytes: usize,
    /// URDF robots validated at once; more requests with a URDF wait their turn.
    #[arg(long, env = "BASPLAN_URDF_WORKERS", default_value_t = server_defaults().urdf_workers as u16, value_parser = clap::value_parser!(u16).range(1..))]
    pub(crate) urdf_workers: u16,
    /// Client connections open at once (default: half the open-file limit, at most
    /// 4096); at the cap a new connection closes the longest-idle one, or is answered
    /// 503 if none is idle.
    #[arg(long, env = "BASPLAN_MAX_CONNECTIONS", default_value_t = server_defaults().connections.max_connections as u32, value_parser = clap::value_parser!(u32).range(1..))]
    pub(crate) max_connections: u32,
    /// Longest time (s) a request head may take to arrive whole (from its first byte;
    /// from the connection's opening for its first request).
    #[arg(long, env = "BASPLAN_HEADER_TIMEOUT_S", default_value_t = server_defaults().connections.header_timeout.as_secs_f64())]
    pub(crate) header_timeout_s: f64,
    /// Longest time (s) a keep-alive connection with nothing in progress stays open.
    #[arg(long, env = "BASPLAN_IDLE_TIMEOUT_S", default_value_t = server_defaults().connections.idle_timeout.as_secs_f64())]
    pub(crate) idle_timeout_s: f64,
}

#[derive(Clone, Copy, ValueEnum)]
pub(crate) enum LogFormat {
    /// Human-readable lines.
    Plain,
    /// One JSON object per line.
    Json,
}

impl ServeArgs {
    pub(crate) fn config(&self) -> Result<http::Config, String> {
        let seconds = |name: &str, v: f64| {
            Duration::try_from_secs_f64(v)
                .ok()
                .filter(|d| !d.is_zero())
                .ok_or_else(|| format!("--{name} must be a positive number of seconds (got {v})"))
        };
        let defaults = server_defaults();
        Ok(http::Config {
            bind: self.bind,
            workers: self.workers.map_or(defaults.workers, usize::from),
            queue: self.queue.map_or(
                self.workers.map_or(defaults.queue, usize::from),
                usize::from,
            ),
            limits: Limits {
                max_samples: self.max_samples,
                max_rounds: self.max_rounds,
                ..defaults.limits
            },
            max_body_bytes: self.max_body_bytes,
            store: StoreBounds {
                max_plans: self.store_plans,
                max_bytes: self.store_bytes,
            },
            store_url: self.store.clone(),
            solve_timeout: seconds("solve-timeout-s", self.solve_timeout_s)?,
            store_timeout: seconds("store-timeout-s", self.store_timeout_s)?,
            body_timeout: seconds("body-timeout-s", self.body_timeout_s)?,
            token: self
                .token
                .clone()
                .filter(|t| !t.is_empty())
                .map(Token::from),
            cors_origins: self.cors_origins.clone(),
            grace: seconds("grace-s", self.grace_s)?,
            streams: http::StreamConfig {
                max_streams: self.max_streams,
                max_setpoints: self.stream_max_setpoints,
                heartbeat: seconds("stream-heartbeat-s", self.stream_heartbeat_s)?,
                max_lag: seconds("stream-max-lag-s", self.stream_max_lag_s)?,
                default_lead: seconds("stream-lead-s", self.stream_lead_s)?,
                max_window: self.stream_max_window,
                max_hold: seconds("stream-max-hold-s", self.stream_max_hold_s)?,
                ..defaults.streams
            },
            urdf_workers: usize::from(self.urdf_workers),
            connections: http::ConnectionLimits {
                max_connections: self.max_connections as usize,
                header_timeout: seconds("header-timeout-s", self.header_timeout_s)?,
                idle_timeout: seconds("idle-timeout-s", self.idle_timeout_s)?,
                stream_send_buffer: self.stream_send_buffer_bytes,
            },
        })
    }
}
