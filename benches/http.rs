//! Plans per second through HTTP against plans per second through the library, in one
//! process, on the same request (the paper's KUKA case, seed 1):
//!
//! * library: one thread per core, each validating the parsed request into a task and
//!   planning it, in a loop;
//! * HTTP: the real server on 127.0.0.1 (default settings: one solve worker per core),
//!   and two keep-alive client connections per worker (`BENCH_CONNECTIONS` sets their
//!   number), each POSTing the request and reading the whole JSON answer, in a loop. The
//!   client is a few lines over `TcpStream`, so that its own CPU time, taken from the
//!   same cores, stays small.
//!
//! * HTTP, joints only: the same, POSTing to `/v1/plans?fields=joints` (the plan is
//!   stored whole; the answer's samples are each sample's time and joints);
//! * HTTP, summary only: the same, POSTing to `/v1/plans?fields=summary` (the answer
//!   leaves out the samples).
//!
//! The four phases alternate (library, HTTP, joints, summary, then again) for
//! `BENCH_ROUNDS` rounds (default 3) of `BENCH_SECS` seconds each (default 5), so that
//! drift of the machine shows up as a spread rather than a bias. Prints plans/s, the
//! ratios to the library (over all rounds, and the median of each round's), p50/p99
//! latency, and the process's CPU time per plan and share of the cores busy in each
//! phase.
//!
//! Run: `cargo bench --bench http`.

// Shared with the tests, which use more of it than a benchmark does.
#[allow(dead_code)]
#[path = "../tests/it/support/server.rs"]
mod server;

#[path = "support/load.rs"]
mod load;

use basplan::http::Config;
use basplan::{Limits, PlanRequest, RobotLibrary};
use load::{percentile, post_plans, process_cpu_seconds, run_phase};
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

fn request_text() -> String {
    let path = format!(
        "{}/examples/paper-case2-iiwa7.json",
        env!("CARGO_MANIFEST_DIR")
    );
    std::fs::read_to_string(path).expect("example")
}

fn main() {
    // `cargo bench` passes `--bench`; this harness takes no other arguments.
    let secs: f64 = load::env_or("BENCH_SECS", 5.0);
    let rounds: usize = load::env_or("BENCH_ROUNDS", 3);
    let cores = std::thread::available_parallelism().map_or(2, |n| n.get());
    // Two client connections per solve worker by default: a closed loop of one per worker
    // leaves each worker idle for its client's whole round trip, which measures the
    // loop's latency rather than what the server can serve.
    let connections = load::env_or("BENCH_CONNECTIONS", 2 * cores);
    let text = request_text();
    let library = Arc::new(RobotLibrary::built_in().expect("robots"));
    let request = PlanRequest::from_json(&text).expect("request");
    let server = server::Server::start(Config {
        workers: cores,
        ..Config::default()
    });
    let addr = server.addr;

    let lib_work = {
        let (library, request) = (library.clone(), request.clone());
        move || {
            let task = request
                .validate(&library, &Limits::default())
                .expect("valid");
            let traj = basplan::plan(&task, &AtomicBool::new(false)).expect("plan");
            std::hint::black_box(traj.len()) > 0
        }
    };
    // The phases, the library first; each HTTP phase POSTs to its own path.
    let mut phases = vec![Phase::new("library", cores, Arc::new(lib_work), None)];
    for (name, path) in [
        ("HTTP", "/v1/plans"),
        ("joints", "/v1/plans?fields=joints"),
        ("summary", "/v1/plans?fields=summary"),
    ] {
        let work = post_plans(addr, path, &text);
        phases.push(Phase::new(name, connections, Arc::new(work), Some(path)));
    }

    println!(
        "paper case 2 (kuka-iiwa7-r800, 151 samples, BAS, seed 1); {cores} cores: {cores} library threads, {cores} solve workers, {connections} client connections; {rounds} rounds of {secs} s per phase"
    );
    // A short warm-up of every path (page faults, connection set-up, branch predictors).
    for phase in &phases {
        phase.run(1.0);
    }
    for round in 1..=rounds {
        let mut line = format!("round {round}:");
        for phase in &mut phases {
            let before = process_cpu_seconds();
            let (n, lat, fail) = phase.run(secs);
            phase.cpu += process_cpu_seconds() - before;
            phase.plans += n;
            phase.failed += fail;
            phase.latencies.extend(lat);
            phase.rates.push(n as f64 / secs);
        }
        let library = phases[0].rates[round - 1];
        for phase in &phases {
            let rate = phase.rates[round - 1];
            line += &format!(" {} {rate:.1} plans/s", phase.name);
            if phase.path.is_some() {
                line += &format!(" ({:.3})", rate / library);
            }
            line += ",";
        }
        println!("{}", line.trim_end_matches(','));
    }
    let metric = |name: &str| server.metric(name);
    println!(
        "server-side mean solve time under HTTP: {:.2} ms",
        metric("basplan_solve_duration_seconds_sum")
            / metric("basplan_solve_duration_seconds_count")
            * 1e3
    );
    let seconds = secs * rounds as f64;
    let library = phases[0].plans as f64 / seconds;
    for phase in &mut phases {
        phase.latencies.sort();
        let rate = phase.plans as f64 / seconds;
        println!(
            "{:8} {rate:.1} plans/s over {} plans ({} failed); latency p50 {:.2} ms, p99 {:.2} ms; CPU {:.3} ms per plan (the whole process), cores {:.0}% busy",
            phase.name,
            phase.plans,
            phase.failed,
            percentile(&phase.latencies, 0.5),
            percentile(&phase.latencies, 0.99),
            phase.cpu / phase.plans.max(1) as f64 * 1e3,
            100.0 * phase.cpu / (cores as f64 * seconds)
        );
    }
    for phase in phases.iter().skip(1) {
        let rounds: Vec<f64> = phase
            .rates
            .iter()
            .zip(&phases[0].rates)
            .map(|(r, l)| r / l)
            .collect();
        println!(
            "ratio {} / library: {:.3} (median of rounds {:.3}; rounds: {}) [{}]",
            phase.name,
            phase.plans as f64 / seconds / library,
            median(&rounds),
            rounds
                .iter()
                .map(|r| format!("{r:.3}"))
                .collect::<Vec<_>>()
                .join(", "),
            phase.path.unwrap_or_default()
        );
    }
}

/// A unit of work run in a closed loop.
type Work = Arc<dyn Fn() -> bool + Send + Sync>;

/// One phase of the bench: its work and what it measured over the rounds.
struct Phase {
    name: &'static str,
    threads: usize,
    work: Work,
    /// The HTTP path it POSTs to; `None` for the library.
    path: Option<&'static str>,
    plans: u64,
    failed: u64,
    cpu: f64,
    latencies: Vec<std::time::Duration>,
    rates: Vec<f64>,
}

impl Phase {
    fn new(name: &'static str, threads: usize, work: Work, path: Option<&'static str>) -> Self {
        Self {
            name,
            threads,
            work,
            path,
            plans: 0,
            failed: 0,
            cpu: 0.0,
            latencies: Vec::new(),
            rates: Vec::new(),
        }
    }

    /// Runs the work for `secs`: (count, latencies, failures).
    fn run(&self, secs: f64) -> (u64, Vec<std::time::Duration>, u64) {
        let work = self.work.clone();
        run_phase(self.threads, secs, move || work())
    }
}

fn median(xs: &[f64]) -> f64 {
    let mut xs = xs.to_vec();
    xs.sort_by(f64::total_cmp);
    xs[xs.len() / 2]
}
