//! The commands of the `basplan` binary, thin over the library: serve (the default),
//! plan, compare, robots and openapi. Every failure is a [`CliError`] that says what
//! failed and where, printed as one `error:` line.

mod args;
mod markdown;

pub(crate) use args::Cli;

use args::{Command, LogFormat, PlanFormat, ServeArgs};
use basplan::compare::CompareError;
use basplan::http;
use basplan::robot::LibraryError;
use basplan::setpoints::{JointTrajectoryError, joint_trajectory};
use basplan::{Limits, PlanError, PlanRequest, RobotLibrary, ValidationError};
use std::io::{IsTerminal as _, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

/// Why a command failed.
#[derive(Debug, thiserror::Error)]
pub(crate) enum CliError {
    /// A robot file could not be loaded.
    #[error(transparent)]
    Library(#[from] LibraryError),
    /// The request is invalid: every field, one line.
    #[error(transparent)]
    Invalid(#[from] ValidationError),
    /// A comparison's request or options are invalid.
    #[error(transparent)]
    Compare(#[from] CompareError),
    /// The plan stopped.
    #[error(transparent)]
    Plan(#[from] PlanError),
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file (`stdin`, `stdout`).
        path: String,
        /// Why.
        source: std::io::Error,
    },
    /// The arguments do not make sense together.
    #[error("{0}")]
    Usage(String),
    /// The server could not start or stopped with an error.
    #[error("{0}")]
    Serve(String),
    /// The plan was made, but a robot cannot run its motion to the end.
    #[error("{0}")]
    NotExecutable(String),
    /// `--strict` refused the plan.
    #[error(transparent)]
    Strict(ValidationError),
    /// A bug: something the library promises did not hold.
    #[error("internal error: {0}")]
    Internal(String),
}

impl CliError {
    /// The exit status: 3 for a plan made but not fit to run (not executable, or
    /// refused by `--strict`), 2 for a request or arguments that cannot be planned, 1
    /// for the rest.
    pub(crate) fn exit_code(&self) -> u8 {
        match self {
            CliError::NotExecutable(_) | CliError::Strict(_) => 3,
            CliError::Invalid(_) | CliError::Usage(_) | CliError::Compare(_) => 2,
            _ => 1,
        }
    }
}

fn io_error(path: impl std::fmt::Display) -> impl FnOnce(std::io::Error) -> CliError {
    move |source| CliError::Io {
        path: path.to_string(),
        source,
    }
}

/// Runs the command line.
pub(crate) fn run(cli: Cli) -> Result<(), CliError> {
    let mut library = RobotLibrary::built_in()?;
    if let Some(dir) = &cli.robots_dir {
        library = library.with_dir(dir)?;
    }
    match cli.command.unwrap_or(Command::Serve(cli.serve)) {
        Command::Serve(args) => serve(&args, library),
        Command::Openapi { out } => write_text(out, &http::openapi_json()),
        Command::Robots => {
            let infos: Vec<_> = library.iter().map(|r| r.info()).collect();
            write_json(None, &infos)
        }
        Command::Compare(args) => {
            let options = args.options().map_err(CliError::Usage)?;
            let req = read_request(&args.request)?;
            let report = basplan::compare::compare(
                &req,
                &library,
                &Limits::default(),
                &options,
                &AtomicBool::new(false),
            )?;
            if let Some(path) = args.json {
                write_json(Some(path), &report)?;
            }
            write_text(None, &markdown::markdown(&report))
        }
        Command::Plan {
            request,
            out,
            summary,
            format,
            interval,
            strict,
        } => {
            if interval.is_some() && format != PlanFormat::JointTrajectory {
                return Err(CliError::Usage(
                    "--interval applies to --format joint-trajectory only".into(),
                ));
            }
            if let Some(i) = interval
                && !(0.001..=10.0).contains(&i)
            {
                return Err(CliError::Usage(format!(
                    "--interval must be within [0.001, 10] s, got {i}"
                )));
            }
            let req = read_request(&request)?;
            let task = req.validate(&library, &Limits::default())?;
            let traj = basplan::plan(&task, &AtomicBool::new(false))?;
            if !traj.is_finite() {
                return Err(CliError::Internal(
                    "the plan holds a non-finite number".into(),
                ));
            }
            if strict && let Some(refused) = traj.strict_refusal("--strict") {
                return Err(CliError::Strict(refused));
            }
            for w in traj.warnings() {
                eprintln!("warning: {w}");
            }
            match format {
                _ if summary => write_json(out, &traj.summary_body()),
                PlanFormat::Json => write_json(out, &traj.body(None)),
                PlanFormat::Csv => {
                    let mut bytes = Vec::new();
                    traj.write_csv(&mut bytes).map_err(io_error("csv"))?;
                    write_text(out, &String::from_utf8_lossy(&bytes))
                }
                PlanFormat::JointTrajectory => {
                    let message = joint_trajectory(&traj, interval).map_err(|e| match e {
                        JointTrajectoryError::TooLong { .. } => CliError::Usage(e.to_string()),
                        JointTrajectoryError::NotExecutable(_) => {
                            CliError::NotExecutable(e.to_string())
                        }
                        JointTrajectoryError::Fault(f) => CliError::Internal(f.to_string()),
                    })?;
                    write_json(out, &message)
                }
            }?;
            match &traj.execution().not_executable {
                Some(why) => Err(CliError::NotExecutable(format!(
                    "the plan is not executable: {}",
                    why.reason
                ))),
                None => Ok(()),
            }
        }
    }
}

/// Reads and parses a plan request file (`-` is standard input).
fn read_request(path: &Path) -> Result<PlanRequest, CliError> {
    let text = if path.as_os_str() == "-" {
        std::io::read_to_string(std::io::stdin()).map_err(io_error("stdin"))?
    } else {
        std::fs::read_to_string(path).map_err(io_error(path.display()))?
    };
    Ok(http::parse_plan_request(&text)?)
}

/// Runs the server until SIGTERM or Ctrl-C, then exits within the grace period.
fn serve(args: &ServeArgs, library: RobotLibrary) -> Result<(), CliError> {
    let config = args.config().map_err(CliError::Usage)?;
    init_logging(args.log_format);
    let grace = config.grace;
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .max_blocking_threads(config.workers * 2 + 4)
        .build()
        .map_err(|e| CliError::Serve(format!("runtime: {e}")))?;
    let result = runtime.block_on(async move {
        // The state first: a plan store that cannot be opened stops the start before the
        // service claims to listen.
        let bind = config.bind;
        let open = config.token.is_none();
        let (workers, queue) = (config.workers, config.queue);
        let robots: Vec<String> = library.ids().into_iter().map(str::to_owned).collect();
        let state =
            http::AppState::new(config, library).map_err(|e| CliError::Serve(e.to_string()))?;
        let listener = tokio::net::TcpListener::bind(bind)
            .await
            .map_err(|e| CliError::Serve(format!("cannot listen on {bind}: {e}")))?;
        let addr = listener
            .local_addr()
            .map_err(|e| CliError::Serve(e.to_string()))?;
        if open {
            tracing::warn!("no token configured (--token / BASPLAN_TOKEN): /v1 is open to anyone who can reach {addr}");
        }
        tracing::info!(%addr, workers, queue, robots = ?robots, store = %state.store_url(), "basplan listening");
        http::serve(listener, state, http::shutdown_signal())
            .await
            .map_err(|e| CliError::Serve(e.to_string()))
    });
    // Solves of dropped requests stop within one sample; do not wait longer than grace.
    runtime.shutdown_timeout(grace);
    if result.is_ok() {
        tracing::info!("stopped");
    }
    result
}

fn init_logging(format: LogFormat) {
    use tracing_subscriber::EnvFilter;
    let filter = EnvFilter::try_from_default_env().unwrap_or_else(|_| EnvFilter::new("info"));
    let builder = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .with_ansi(std::io::stderr().is_terminal());
    match format {
        LogFormat::Plain => builder.init(),
        LogFormat::Json => builder
            .json()
            .flatten_event(true)
            .with_current_span(true)
            .init(),
    }
}

/// Writes `text` to `out`, or to standard output. A reader of standard output that
/// stops early (`basplan plan … | head`) is not an error: what it read was written.
fn write_text(out: Option<PathBuf>, text: &str) -> Result<(), CliError> {
    match out {
        Some(path) => std::fs::write(&path, text).map_err(io_error(path.display())),
        None => match std::io::stdout().write_all(text.as_bytes()) {
            Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
            written => written.map_err(io_error("stdout")),
        },
    }
}

/// Writes `value` as pretty JSON to `out`, or to standard output.
fn write_json<T: serde::Serialize>(out: Option<PathBuf>, value: &T) -> Result<(), CliError> {
    let mut text =
        serde_json::to_string_pretty(value).map_err(|e| CliError::Internal(e.to_string()))?;
    text.push('\n');
    write_text(out, &text)
}
