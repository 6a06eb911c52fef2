//! Plans per second through HTTP against plans per second through the library, in one
//! process, on the same request (the paper's KUKA case, seed 1):
//!
//! * library: one thread per core, each validating the parsed request into a task and
//!   planning it, in a loop;
//! * HTTP: the real server on 127.0.0.1 (default settings: one solve worker per core),
//!   and two keep-alive client connections per worker (`BENCH_CONNECTIONS` sets their
//!   number), each POSTing the request and reading the whole JSON answer, in a loop. The
//!   client runs in a separate process (this bench's executable again, told by
//!   `BENCH_CLIENT` what to load), so that its threads, buffers and allocator are not
//!   the server's and its CPU time is counted apart. It is a few lines over `TcpStream`,
//!   so that its own CPU time, taken from the same cores, stays small.
//!
//! * HTTP, joints only: the same, POSTing to `/v1/plans?fields=joints` (the plan is
//!   stored whole; the answer's samples are each sample's time and joints);
//! * HTTP, summary only: the same, POSTing to `/v1/plans?fields=summary` (the answer
//!   leaves out the samples).
//!
//! The four phases alternate (library, HTTP, joints, summary, then again) for
//! `BENCH_ROUNDS` rounds (default 8) of `BENCH_SECS` seconds each (default 2), so that
//! drift of the machine shows up as a spread rather than a bias: on a shared machine
//! whose speed moves by a tenth within seconds, many short rounds give a steadier median
//! than a few long ones. Prints plans/s, the ratios to the library (over all rounds, and
//! the median of each round's), p50/p99 latency, and the server's (or the library's) and
//! the client's CPU time per plan and the share of the cores busy in each phase.
//!
//! Then what rendering each answer costs against a plan, alone on one thread, and the
//! ratio each phase could reach at most if it cost, besides its own rendering, only
//! what the summary phase cost beyond the library: the floor the answer's JSON sets.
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
use std::time::Duration;

fn request_text() -> String {
    let path = format!(
        "{}/examples/paper-case2-iiwa7.json",
        env!("CARGO_MANIFEST_DIR")
    );
    std::fs::read_to_string(path).expect("example")
}

fn main() {
    if let Ok(job) = std::env::var(CLIENT_JOB) {
        return client(&job);
    }
    // `cargo bench` passes `--bench`; this harness takes no other arguments.
    let secs: f64 = load::env_or("BENCH_SECS", 2.0);
    let rounds: usize = load::env_or("BENCH_ROUNDS", 8);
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
    let mut phases = vec![Phase::new(
        "library",
        Load::Library(cores, Arc::new(lib_work)),
    )];
    for (name, path) in [
        ("HTTP", "/v1/plans"),
        ("joints", "/v1/plans?fields=joints"),
        ("summary", "/v1/plans?fields=summary"),
    ] {
        let load = Load::Http {
            addr,
            path,
            connections,
        };
        phases.push(Phase::new(name, load));
    }

    println!(
        "paper case 2 (kuka-iiwa7-r800, 151 samples, BAS, seed 1); {cores} cores: {cores} library threads, {cores} solve workers, {connections} client connections; {rounds} rounds of {secs} s per phase"
    );
    // A short warm-up of every path (page faults, branch predictors, the server's
    // buffers). Each client process opens its own connections, inside its phase.
    for phase in &phases {
        phase.run(1.0);
    }
    for round in 1..=rounds {
        let mut line = format!("round {round}:");
        for phase in &mut phases {
            let before = process_cpu_seconds();
            let ran = phase.run(secs);
            phase.cpu += process_cpu_seconds() - before;
            phase.client_cpu += ran.client_cpu;
            phase.plans += ran.count;
            phase.failed += ran.failed;
            phase.latencies.extend(ran.latencies);
            phase.rates.push(ran.count as f64 / secs);
        }
        let library = phases[0].rates[round - 1];
        for phase in &phases {
            let rate = phase.rates[round - 1];
            line += &format!(" {} {rate:.1} plans/s", phase.name);
            if phase.path().is_some() {
                line += &format!(" ({:.3})", rate / library);
            }
            line += ",";
        }
        println!("{}", line.trim_end_matches(','));
    }
    let rendered = Rendering::measure(&library, &request);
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
        let per_plan = |cpu: f64| cpu / phase.plans.max(1) as f64 * 1e3;
        println!(
            "{:8} {rate:.1} plans/s over {} plans ({} failed); latency p50 {:.2} ms, p99 {:.2} ms; CPU per plan {:.3} ms ({}) + {:.3} ms (client), cores {:.0}% busy",
            phase.name,
            phase.plans,
            phase.failed,
            percentile(&phase.latencies, 0.5),
            percentile(&phase.latencies, 0.99),
            per_plan(phase.cpu),
            if phase.path().is_some() {
                "server"
            } else {
                "library"
            },
            per_plan(phase.client_cpu),
            100.0 * (phase.cpu + phase.client_cpu) / (cores as f64 * seconds)
        );
    }
    rendered.report(&phases);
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
            phase.path().unwrap_or_default()
        );
    }
}

/// A unit of work run in a closed loop.
type Work = Arc<dyn Fn() -> bool + Send + Sync>;

/// The environment variable that makes this executable the client of one HTTP phase:
/// `address|path|connections|seconds`.
const CLIENT_JOB: &str = "BENCH_CLIENT";

/// What a phase runs: the library on threads of this process, or a client process
/// against the server.
enum Load {
    Library(usize, Work),
    Http {
        addr: std::net::SocketAddr,
        path: &'static str,
        connections: usize,
    },
}

/// One phase of the bench: what it runs and what it measured over the rounds.
struct Phase {
    name: &'static str,
    load: Load,
    plans: u64,
    failed: u64,
    /// CPU time of this process (the library's threads, or the server's).
    cpu: f64,
    /// CPU time of the client process.
    client_cpu: f64,
    latencies: Vec<Duration>,
    rates: Vec<f64>,
}

/// What one run of a phase did.
struct Ran {
    count: u64,
    failed: u64,
    latencies: Vec<Duration>,
    client_cpu: f64,
}

impl Phase {
    fn new(name: &'static str, load: Load) -> Self {
        Self {
            name,
            load,
            plans: 0,
            failed: 0,
            cpu: 0.0,
            client_cpu: 0.0,
            latencies: Vec::new(),
            rates: Vec::new(),
        }
    }

    /// The HTTP path it POSTs to; `None` for the library.
    fn path(&self) -> Option<&'static str> {
        match self.load {
            Load::Library(..) => None,
            Load::Http { path, .. } => Some(path),
        }
    }

    /// Runs the phase for `secs`.
    fn run(&self, secs: f64) -> Ran {
        match &self.load {
            Load::Library(threads, work) => {
                let work = work.clone();
                let (count, latencies, failed) = run_phase(*threads, secs, move || work());
                Ran {
                    count,
                    failed,
                    latencies,
                    client_cpu: 0.0,
                }
            }
            Load::Http {
                addr,
                path,
                connections,
            } => {
                let exe = std::env::current_exe().expect("this bench's executable");
                let out = std::process::Command::new(exe)
                    .env(CLIENT_JOB, format!("{addr}|{path}|{connections}|{secs}"))
                    .output()
                    .expect("client process");
                assert!(
                    out.status.success(),
                    "client process: {}, {}",
                    out.status,
                    String::from_utf8_lossy(&out.stderr)
                );
                parse_client(&String::from_utf8_lossy(&out.stdout))
            }
        }
    }
}

/// The client process: runs the job in `BENCH_CLIENT` and prints its count, failures,
/// CPU time (s) and latencies (ns), one line each.
fn client(job: &str) {
    let parts: Vec<&str> = job.split('|').collect();
    let [addr, path, connections, secs] = parts[..] else {
        panic!("{CLIENT_JOB} must be address|path|connections|seconds, got {job}");
    };
    let (addr, connections, secs) = (
        addr.parse().expect("address"),
        connections.parse().expect("connections"),
        secs.parse().expect("seconds"),
    );
    let before = process_cpu_seconds();
    let (count, latencies, failed) =
        run_phase(connections, secs, post_plans(addr, path, &request_text()));
    let cpu = process_cpu_seconds() - before;
    let ns: Vec<String> = latencies.iter().map(|l| l.as_nanos().to_string()).collect();
    println!("{count}\n{failed}\n{cpu}\n{}", ns.join(" "));
}

/// What [`client`] printed.
fn parse_client(text: &str) -> Ran {
    let mut lines = text.lines();
    let mut next = || lines.next().expect("client output line");
    let (count, failed, cpu) = (next(), next(), next());
    let latencies = next()
        .split_whitespace()
        .map(|n| Duration::from_nanos(n.parse().expect("latency")))
        .collect();
    Ran {
        count: count.parse().expect("count"),
        failed: failed.parse().expect("failures"),
        latencies,
        client_cpu: cpu.parse().expect("CPU"),
    }
}

/// What rendering the answers costs against planning, on one thread of this process with
/// the machine otherwise idle: the share of the HTTP phases' gap to the library that is
/// the JSON text itself, which no server of that answer can avoid.
struct Rendering {
    /// A plan through the library (ms).
    plan: f64,
    /// Each HTTP phase's answer, in the phases' order: its name, bytes and time (ms).
    answers: Vec<(&'static str, usize, f64)>,
    /// The whole answer's numbers alone, as one JSON array: how many, and time (ms).
    numbers: (usize, f64),
}

impl Rendering {
    /// Medians over 11 rounds, each timing 20 plans and 200 of each rendering.
    fn measure(library: &RobotLibrary, request: &PlanRequest) -> Self {
        let task = request
            .validate(library, &Limits::default())
            .expect("valid");
        let cancel = AtomicBool::new(false);
        let traj = basplan::plan(&task, &cancel).expect("plan");
        let mut numbers = Vec::new();
        for k in 0..traj.len() {
            let s = traj.sample_body(k);
            numbers.push(s.t);
            let error = [s.error];
            let parts: [&[f64]; 7] = [
                s.joints,
                s.velocities,
                s.accelerations,
                &s.position,
                &s.target,
                &error,
                s.velocity_limit,
            ];
            numbers.extend(parts.concat());
        }
        let render: [(&'static str, Render); 4] = [
            ("HTTP", Box::new(|| json(&traj.body(None)))),
            ("joints", Box::new(|| json(&traj.body(None).joints_only()))),
            (
                "summary",
                Box::new(|| json(&traj.body(None).summary_only())),
            ),
            ("numbers", Box::new(|| json(&numbers))),
        ];
        let per_call = |n: u32, f: &dyn Fn() -> usize| {
            let start = std::time::Instant::now();
            for _ in 0..n {
                std::hint::black_box(f());
            }
            start.elapsed().as_secs_f64() * 1e3 / f64::from(n)
        };
        let mut times = vec![Vec::new(); render.len() + 1];
        for _ in 0..11 {
            times[0].push(per_call(20, &|| {
                basplan::plan(&task, &cancel).expect("plan").len()
            }));
            for (i, (_, f)) in render.iter().enumerate() {
                times[i + 1].push(per_call(200, &|| f().len()));
            }
        }
        let mut answers: Vec<_> = render
            .iter()
            .zip(&times[1..])
            .map(|((name, f), t)| (*name, f().len(), median(t)))
            .collect();
        let (_, _, numbers_ms) = answers.pop().expect("the numbers' rendering");
        Rendering {
            plan: median(&times[0]),
            answers,
            numbers: (numbers.len(), numbers_ms),
        }
    }

    /// Prints each answer's rendering against a plan, and the ratio to the library each
    /// phase would reach if, besides its own rendering, it cost only what the summary
    /// phase cost beyond the library and its rendering (sockets, HTTP, the store).
    fn report(&self, phases: &[Phase]) {
        let per_plan = |p: &Phase| (p.cpu + p.client_cpu) / p.plans.max(1) as f64 * 1e3;
        let library = per_plan(&phases[0]);
        let summary = phases.iter().find(|p| p.name == "summary");
        let fixed = summary.and_then(|p| {
            let (_, _, render) = self.answers.iter().find(|a| a.0 == p.name)?;
            Some(per_plan(p) - library - render)
        });
        println!(
            "rendering alone, one thread: a plan {:.3} ms; the whole answer's {} numbers alone {:.3} ms ({:.1}% of a plan)",
            self.plan,
            self.numbers.0,
            self.numbers.1,
            100.0 * self.numbers.1 / self.plan
        );
        for (name, bytes, ms) in &self.answers {
            let ceiling = fixed.map_or(String::new(), |fixed| {
                format!(
                    "; with the summary phase's other costs ({fixed:.3} ms a plan), at most {:.3} of the library",
                    library / (library + fixed + ms)
                )
            });
            println!(
                "  {name:8} answer {bytes} bytes in {ms:.3} ms ({:.1}% of a plan){ceiling}",
                100.0 * ms / self.plan
            );
        }
    }
}

/// Renders one answer.
type Render<'a> = Box<dyn Fn() -> Vec<u8> + 'a>;

fn json<T: serde::Serialize + ?Sized>(value: &T) -> Vec<u8> {
    serde_json::to_vec(value).expect("JSON")
}

fn median(xs: &[f64]) -> f64 {
    let mut xs = xs.to_vec();
    xs.sort_by(f64::total_cmp);
    xs[xs.len() / 2]
}
