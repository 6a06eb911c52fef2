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
//! * HTTP, summary only: the same, POSTing to `/v1/plans?fields=summary` (the plan is
//!   stored whole; the answer leaves out the samples).
//!
//! The three phases alternate twice (library, HTTP, summary, then again) for `BENCH_SECS`
//! seconds each (default 8) so that drift of the machine shows up as a spread rather
//! than a bias. Prints plans/s, the ratios to the library, p50/p99 latency, and the
//! process's CPU time per plan and share of the cores busy in each phase.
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
    let secs: f64 = std::env::var("BENCH_SECS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(8.0);
    let cores = std::thread::available_parallelism().map_or(2, |n| n.get());
    // Two client connections per solve worker by default: a closed loop of one per worker
    // leaves each worker idle for its client's whole round trip, which measures the
    // loop's latency rather than what the server can serve.
    let connections = std::env::var("BENCH_CONNECTIONS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(2 * cores);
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
    let http_work = post_plans(addr, "/v1/plans", &text);
    let summary_work = post_plans(addr, "/v1/plans?fields=summary", &text);

    println!(
        "paper case 2 (kuka-iiwa7-r800, 151 samples, BAS, seed 1); {cores} cores: {cores} library threads, {cores} solve workers, {connections} client connections; {secs} s per phase"
    );
    let (mut lib_n, mut http_n, mut http_fail) = (0u64, 0u64, 0u64);
    let (mut lib_lat, mut http_lat) = (Vec::new(), Vec::new());
    let (mut lib_t, mut http_t) = (0.0, 0.0);
    let (mut summary_n, mut summary_fail, mut summary_lat) = (0u64, 0u64, Vec::new());
    let mut rates = Vec::new();
    let mut summary_rates = Vec::new();
    // A short warm-up of both paths (page faults, connection set-up, branch predictors).
    run_phase(cores, 1.0, lib_work.clone());
    run_phase(connections, 1.0, http_work.clone());
    run_phase(connections, 1.0, summary_work.clone());
    // CPU time of the whole process (server, client and library threads) per plan, and
    // the share of the cores busy, per phase.
    let mut cpu = [(0.0, 0u64); 3];
    let mut measured = |phase: usize, work: &dyn Fn() -> (u64, Vec<std::time::Duration>, u64)| {
        let before = process_cpu_seconds();
        let out = work();
        cpu[phase].0 += process_cpu_seconds() - before;
        cpu[phase].1 += out.0;
        out
    };
    for round in 1..=2 {
        let (n, lat, _) = measured(0, &|| run_phase(cores, secs, lib_work.clone()));
        let lib_rate = n as f64 / secs;
        lib_n += n;
        lib_t += secs;
        lib_lat.extend(lat);
        let (n, lat, fail) = measured(1, &|| run_phase(connections, secs, http_work.clone()));
        let http_rate = n as f64 / secs;
        http_n += n;
        http_t += secs;
        http_fail += fail;
        http_lat.extend(lat);
        let (n, lat, fail) = measured(2, &|| run_phase(connections, secs, summary_work.clone()));
        let summary_rate = n as f64 / secs;
        summary_n += n;
        summary_fail += fail;
        summary_lat.extend(lat);
        println!(
            "round {round}: library {lib_rate:.1} plans/s, HTTP {http_rate:.1} plans/s (ratio {:.3}), summary only {summary_rate:.1} plans/s (ratio {:.3})",
            http_rate / lib_rate,
            summary_rate / lib_rate
        );
        rates.push(http_rate / lib_rate);
        summary_rates.push(summary_rate / lib_rate);
    }
    let busy = cores as f64 * 2.0 * secs;
    for (name, (seconds, plans)) in ["library", "HTTP", "summary"].iter().zip(cpu) {
        println!(
            "{name:8} CPU {:.3} ms per plan (the whole process), cores {:.0}% busy",
            seconds / plans.max(1) as f64 * 1e3,
            100.0 * seconds / busy
        );
    }
    let metric = |name: &str| server.metric(name);
    println!(
        "server-side mean solve time under HTTP: {:.2} ms",
        metric("basplan_solve_duration_seconds_sum")
            / metric("basplan_solve_duration_seconds_count")
            * 1e3
    );
    lib_lat.sort();
    http_lat.sort();
    summary_lat.sort();
    let (lib_rate, http_rate) = (lib_n as f64 / lib_t, http_n as f64 / http_t);
    println!(
        "library: {lib_rate:.1} plans/s over {lib_n} plans; latency p50 {:.2} ms, p99 {:.2} ms",
        percentile(&lib_lat, 0.5),
        percentile(&lib_lat, 0.99)
    );
    println!(
        "HTTP:    {http_rate:.1} plans/s over {http_n} plans ({http_fail} failed); latency p50 {:.2} ms, p99 {:.2} ms",
        percentile(&http_lat, 0.5),
        percentile(&http_lat, 0.99)
    );
    let summary_rate = summary_n as f64 / http_t;
    println!(
        "summary: {summary_rate:.1} plans/s over {summary_n} plans ({summary_fail} failed); latency p50 {:.2} ms, p99 {:.2} ms",
        percentile(&summary_lat, 0.5),
        percentile(&summary_lat, 0.99)
    );
    let rounds = |rs: &[f64]| {
        rs.iter()
            .map(|r| format!("{r:.3}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    println!(
        "ratio HTTP / library: {:.3} (rounds: {}); summary only / library: {:.3} (rounds: {})",
        http_rate / lib_rate,
        rounds(&rates),
        summary_rate / lib_rate,
        rounds(&summary_rates)
    );
}
