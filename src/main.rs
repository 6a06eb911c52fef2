//! The `basplan` command line: thin over the library.

use basplan::{Limits, PlanRequest, RobotLibrary};
use clap::{Parser, Subcommand};
use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::AtomicBool;

/// Joint trajectories for redundant robot arms by Beetle Antennae Search.
#[derive(Parser)]
#[command(version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Plan a trajectory from a request file (JSON) and write the trajectory JSON.
    Plan {
        /// The plan request (see examples/); `-` reads standard input.
        request: PathBuf,
        /// Write the trajectory here instead of standard output.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Print only the summary, not every sample.
        #[arg(long)]
        summary: bool,
    },
    /// List the built-in robots as JSON.
    Robots,
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(msg) => {
            eprintln!("error: {msg}");
            ExitCode::FAILURE
        }
    }
}

fn run(cli: Cli) -> Result<(), String> {
    let library = RobotLibrary::built_in()?;
    match cli.command {
        Command::Robots => {
            let infos: Vec<_> = library.iter().map(|r| r.info()).collect();
            write_json(None, &infos)
        }
        Command::Plan {
            request,
            out,
            summary,
        } => {
            let text = if request.as_os_str() == "-" {
                std::io::read_to_string(std::io::stdin()).map_err(|e| format!("stdin: {e}"))?
            } else {
                std::fs::read_to_string(&request)
                    .map_err(|e| format!("{}: {e}", request.display()))?
            };
            let req = PlanRequest::from_json(&text).map_err(|e| e.to_string())?;
            let task = req
                .validate(&library, &Limits::default())
                .map_err(|e| e.to_string())?;
            let traj = basplan::plan(&task, &AtomicBool::new(false)).map_err(|e| e.to_string())?;
            if !traj.is_finite() {
                return Err("internal error: the plan holds a non-finite number".into());
            }
            for w in traj.warnings() {
                eprintln!("warning: {w}");
            }
            if summary {
                write_json(out, traj.summary())
            } else {
                write_json(out, &traj)
            }
        }
    }
}

fn write_json<T: serde::Serialize>(out: Option<PathBuf>, value: &T) -> Result<(), String> {
    let mut text = serde_json::to_string_pretty(value).map_err(|e| e.to_string())?;
    text.push('\n');
    match out {
        Some(path) => std::fs::write(&path, text).map_err(|e| format!("{}: {e}", path.display())),
        None => std::io::stdout()
            .write_all(text.as_bytes())
            .map_err(|e| format!("stdout: {e}")),
    }
}
