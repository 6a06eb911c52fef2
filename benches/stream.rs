//! Stream timing and memory, on loopback, in one process:
//!
//! 1. **Pacing jitter**: one 4 ms realtime stream of the paper's KUKA plan for
//!    `BENCH_SECS` (default 30) while two clients post plans without pause. For every
//!    setpoint: arrival − scheduled send time (stream start + t, the start taken as the
//!    header's arrival), p50 / p99 / max, and how many arrived after their due time
//!    (send time + lead). Baseline in the same process and under the same load: a tokio
//!    task sleeping to the same 4 ms schedule (what the timer alone gives).
//! 2. **Concurrent streams**: for each N in `BENCH_STREAMS` (default 1,16,64,128,256),
//!    N 4 ms streams for `BENCH_SCALE_SECS` (default 8), one reading thread each; the
//!    pooled jitter and late count.
//! 0. **Latency to the first setpoint** of `POST /v1/streams` (paper's KUKA case),
//!    against the whole `POST /v1/plans` answer, `BENCH_FIRST_RUNS` (default 100) each.
//! 3. **Memory per stream**: resident memory with `BENCH_MEMORY_STREAMS` (default 200)
//!    open 4 ms streams of a stored plan (read by one polling thread), minus before,
//!    per stream; against the bytes of the plan itself.
//! 4. **A stalled gateway**: a 4 KiB receive buffer and no reading for
//!    `BENCH_STALL_SECS` (default 5) during a 1 ms stream, with the kernel's send-buffer
//!    sizing and with the default bound: how the stream ends and how late its setpoints.
//! 5. **Lateness on a busy host**: the same stream with the old 100 ms lead and with
//!    the default, while the plans are posted and a spinning thread per core competes;
//!    arrival − due time, p50 / p99 / max, and setpoints late or never sent (an abort).
//!
//! Run: `cargo bench --bench stream`.

// Shared with the tests, which use more of it than a benchmark does.
#[allow(dead_code)]
#[path = "../tests/it/support/server.rs"]
mod server;
#[allow(dead_code)]
#[path = "../tests/it/support/stream_client.rs"]
mod stream_client;

use basplan::http::{Config, ConnectionLimits, StreamConfig};
use std::io::{ErrorKind, Read, Write};
use std::net::TcpStream;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};
use stream_client::{request, request_on};

const INTERVAL: f64 = 0.004;
/// The lead before this round's default (s), for the busy-host comparison.
const OLD_LEAD: f64 = 0.1;

/// The server's default lead (s).
fn lead() -> f64 {
    StreamConfig::default().default_lead.as_secs_f64()
}

fn env_f64(name: &str, default: f64) -> f64 {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

fn kuka(duration: f64) -> String {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/paper-case2-iiwa7.json"
    ))
    .expect("example");
    let mut req: serde_json::Value = serde_json::from_str(&text).expect("JSON");
    req["duration"] = serde_json::json!(duration);
    req.to_string()
}

/// Stores a plan, retrying while every worker is busy with the background load.
fn store_plan(server: &server::Server, body: &str) -> String {
    let mut resp = request(server.addr, "POST", "/v1/plans", &[], Some(body));
    for _ in 0..1000 {
        if resp.status != 503 {
            break;
        }
        std::thread::sleep(Duration::from_millis(5));
        resp = request(server.addr, "POST", "/v1/plans", &[], Some(body));
    }
    assert_eq!(resp.status, 201);
    let loc = resp.header("location").expect("location").to_owned();
    drop(resp.text());
    loc
}

/// Timing of one stream: (arrival − scheduled send) per setpoint in ms, and the number
/// that arrived after their due time. A stream that aborts counts all it did not
/// deliver as late, and says why.
fn measure_stream(addr: std::net::SocketAddr, path: &str, lead: f64) -> (Vec<f64>, usize) {
    let mut resp = request(addr, "GET", path, &[], None);
    assert_eq!(resp.status, 200, "{path}");
    let (_, header, start) = resp.event().expect("header");
    assert_eq!(header["type"], "header");
    let mut jitter = Vec::new();
    let mut late = 0;
    while let Some((_, e, at)) = resp.event() {
        let sps = match e["type"].as_str() {
            Some("setpoints") => e["setpoints"].as_array().expect("array").clone(),
            Some("end") => vec![e["setpoint"].clone()],
            _ => {
                eprintln!("  stream aborted: {e}");
                let total = header["setpoints"].as_u64().unwrap_or(0) as usize;
                late += total.saturating_sub(jitter.len());
                break;
            }
        };
        for sp in sps {
            let t = sp["t"].as_f64().expect("t");
            let arrived = at.duration_since(start).as_secs_f64();
            jitter.push((arrived - t) * 1e3);
            if arrived > t + lead {
                late += 1;
            }
        }
    }
    (jitter, late)
}

/// p50, p99 and max of `v` (ms).
fn stats(v: &mut [f64]) -> (f64, f64, f64) {
    v.sort_by(f64::total_cmp);
    let at = |q: f64| v[((v.len() - 1) as f64 * q).round() as usize];
    (at(0.5), at(0.99), *v.last().unwrap_or(&0.0))
}

/// Two clients posting the KUKA plan without pause until `stop`.
fn background_load(
    addr: std::net::SocketAddr,
    stop: Arc<AtomicBool>,
) -> Vec<std::thread::JoinHandle<u64>> {
    (0..2)
        .map(|_| {
            let stop = stop.clone();
            std::thread::spawn(move || {
                let body = kuka(30.0);
                let mut n = 0;
                while !stop.load(Ordering::Relaxed) {
                    let resp = request(addr, "POST", "/v1/plans", &[], Some(&body));
                    if resp.status == 201 {
                        n += 1;
                    }
                    drop(resp.text());
                }
                n
            })
        })
        .collect()
}

/// The baseline: a tokio task sleeping to the 4 ms schedule for `secs`; wake − due (ms).
fn timer_baseline(secs: f64) -> Vec<f64> {
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .expect("runtime");
    rt.block_on(async {
        let start = tokio::time::Instant::now();
        let n = (secs / INTERVAL) as u32;
        let mut out = Vec::with_capacity(n as usize);
        for m in 0..n {
            let due = start + Duration::from_secs_f64(f64::from(m) * INTERVAL);
            tokio::time::sleep_until(due).await;
            out.push((tokio::time::Instant::now() - due).as_secs_f64() * 1e3);
        }
        out
    })
}

/// The floor of this machine: a plain thread sleeping to the 4 ms schedule on the OS's
/// high-resolution timer for `secs`; wake − due (ms).
fn thread_baseline(secs: f64) -> Vec<f64> {
    let start = Instant::now();
    let n = (secs / INTERVAL) as u32;
    let mut out = Vec::with_capacity(n as usize);
    for m in 0..n {
        let due = start + Duration::from_secs_f64(f64::from(m) * INTERVAL);
        if let Some(d) = due.checked_duration_since(Instant::now()) {
            std::thread::sleep(d);
        }
        out.push((Instant::now() - due).as_secs_f64() * 1e3);
    }
    out
}

fn resident_bytes() -> usize {
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    status
        .lines()
        .find_map(|l| l.strip_prefix("VmRSS:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<usize>().ok())
        .map_or(0, |kb| kb * 1024)
}

fn start(workers: usize) -> server::Server {
    server::Server::start(Config {
        workers,
        streams: StreamConfig {
            max_streams: 4096,
            ..StreamConfig::default()
        },
        ..Config::default()
    })
}

/// Phase 1 on a server with `workers` solve workers.
fn pacing_under_load(workers: usize, secs: f64, query: &str) {
    let server = start(workers);
    let addr = server.addr;
    let long = store_plan(&server, &kuka(secs));
    let stop = Arc::new(AtomicBool::new(false));
    let load = background_load(addr, stop.clone());
    let baseline = std::thread::spawn(move || timer_baseline(secs));
    let floor = std::thread::spawn(move || thread_baseline(secs));
    let (mut jitter, late) = measure_stream(addr, &format!("{long}/{query}"), lead());
    stop.store(true, Ordering::Relaxed);
    let plans: u64 = load.into_iter().map(|h| h.join().expect("load")).sum();
    let (b50, b99, bmax) = stats(&mut baseline.join().expect("baseline"));
    let (f50, f99, fmax) = stats(&mut floor.join().expect("floor"));
    let (p50, p99, max) = stats(&mut jitter);
    println!(
        "pacing, one 4 ms stream for {secs} s, --workers {workers}, 2 clients posting plans ({plans} plans served meanwhile):"
    );
    println!(
        "  stream: {} setpoints; arrival - scheduled send: p50 {p50:.3} ms, p99 {p99:.3} ms, max {max:.3} ms; {late} after their due time (lead {} ms)",
        jitter.len(),
        lead() * 1e3
    );
    println!(
        "  baseline tokio timer (same process, same load): p50 {b50:.3} ms, p99 {b99:.3} ms, max {bmax:.3} ms"
    );
    println!(
        "  baseline plain thread sleep (same process, same load): p50 {f50:.3} ms, p99 {f99:.3} ms, max {fmax:.3} ms"
    );
    println!(
        "  p99 ratio stream / tokio timer: {:.2}; stream / plain thread: {:.2}",
        p99 / b99,
        p99 / f99
    );
}

/// Latency to the first setpoint of `POST /v1/streams` for the paper's KUKA case, against
/// the latency of the whole `POST /v1/plans` answer (ms, `runs` each, alternating).
fn first_setpoint_latency(runs: usize) {
    let server = start(2);
    let body = kuka(30.0);
    let (mut first, mut whole) = (Vec::new(), Vec::new());
    for _ in 0..runs {
        let sent = Instant::now();
        let mut resp = request(
            server.addr,
            "POST",
            "/v1/streams?pace=asap",
            &[],
            Some(&body),
        );
        assert_eq!(resp.status, 201);
        resp.event().expect("header");
        let (_, e, at) = resp.event().expect("first setpoints");
        assert_eq!(e["setpoints"][0]["seq"], 0);
        first.push((at - sent).as_secs_f64() * 1e3);
        drop(resp.text());
        let sent = Instant::now();
        let resp = request(server.addr, "POST", "/v1/plans", &[], Some(&body));
        assert_eq!(resp.status, 201);
        drop(resp.text());
        whole.push((Instant::now() - sent).as_secs_f64() * 1e3);
    }
    let (f50, f99, fmax) = stats(&mut first);
    let (w50, w99, _) = stats(&mut whole);
    println!(
        "plan-as-you-stream, paper KUKA case, {runs} runs: first setpoint after p50 {f50:.2} ms, p99 {f99:.2} ms, max {fmax:.2} ms; \
         the whole POST /v1/plans answer: p50 {w50:.2} ms, p99 {w99:.2} ms (ratio of medians {:.2})",
        f50 / w50
    );
}

/// Phase 5: lateness (arrival − due time) of a 4 ms stream with the old and the default lead
/// on a busy host: two clients posting plans and `BENCH_SPINNERS` (default 4 per core)
/// spinning threads.
fn lateness_on_busy_host(secs: f64) {
    let cores = std::thread::available_parallelism().map_or(2, |n| n.get());
    let server = start(cores);
    let addr = server.addr;
    let stop = Arc::new(AtomicBool::new(false));
    let load = background_load(addr, stop.clone());
    let spinning = env_f64("BENCH_SPINNERS", (4 * cores) as f64) as usize;
    let spinners: Vec<_> = (0..spinning)
        .map(|_| {
            let stop = stop.clone();
            std::thread::spawn(move || {
                let mut x = 0u64;
                while !stop.load(Ordering::Relaxed) {
                    x = std::hint::black_box(x.wrapping_mul(6364136223846793005).wrapping_add(1));
                }
            })
        })
        .collect();
    println!(
        "lateness on a busy host (2 clients posting plans, {spinning} spinning threads on {cores} cores), one 4 ms stream of {secs} s per lead; arrival - due time (negative: early):"
    );
    for lead in [OLD_LEAD, lead()] {
        // Stored just before, so that the load's own plans cannot have evicted it.
        let plan = store_plan(&server, &kuka(secs));
        let path = format!("{plan}/stream?interval={INTERVAL}&lead={lead}");
        let (jitter, late) = measure_stream(addr, &path, lead);
        let mut lateness: Vec<f64> = jitter.iter().map(|j| j - lead * 1e3).collect();
        let (p50, p99, max) = stats(&mut lateness);
        println!(
            "  lead {:.0} ms: {} setpoints received, p50 {p50:.1} ms, p99 {p99:.1} ms, max {max:.1} ms; {late} late or never sent",
            lead * 1e3,
            lateness.len()
        );
    }
    stop.store(true, Ordering::Relaxed);
    for h in spinners {
        h.join().expect("spinner");
    }
    for h in load {
        h.join().expect("load");
    }
}

/// Phase 4: a gateway with a 4 KiB receive buffer that stops reading for `stall` s during a
/// 1 ms stream, with the kernel's own send buffer sizing (`0`) and with the default
/// bound: how the stream ends, and how late the setpoints it still got were.
fn stalled_gateway(stall: f64) {
    println!(
        "stalled gateway: 1 ms NDJSON stream, 4 KiB receive buffer, no reading for {stall} s, --stream-max-lag-s 2:"
    );
    let default = ConnectionLimits::default().stream_send_buffer;
    for send_buffer in [0, default] {
        let server = server::Server::start(Config {
            connections: ConnectionLimits {
                stream_send_buffer: send_buffer,
                ..ConnectionLimits::default()
            },
            ..Config::default()
        });
        let plan = store_plan(&server, &kuka(stall + 10.0));
        let socket = socket2::Socket::new(socket2::Domain::IPV4, socket2::Type::STREAM, None)
            .expect("socket");
        socket.set_recv_buffer_size(4096).expect("rcvbuf");
        socket.connect(&server.addr.into()).expect("connect");
        let path = format!("{plan}/stream?interval=0.001");
        let mut resp = request_on(
            socket.into(),
            server.addr,
            "GET",
            &path,
            &[("Accept", "application/x-ndjson")],
            None,
        );
        let (_, header, start) = resp.event().expect("header");
        let lead = header["lead"].as_f64().unwrap_or_else(lead);
        std::thread::sleep(Duration::from_secs_f64(stall));
        let (mut worst, mut late, mut received) = (f64::NEG_INFINITY, 0u64, 0u64);
        let mut how = String::from("closed");
        while let Some((_, e, at)) = resp.event() {
            let sps = match e["type"].as_str() {
                Some("setpoints") => e["setpoints"].as_array().cloned().unwrap_or_default(),
                Some("end") => {
                    how = "end (complete)".into();
                    vec![e["setpoint"].clone()]
                }
                _ => {
                    how = format!("abort {}", e["reason"]);
                    break;
                }
            };
            for sp in sps {
                let due = sp["t"].as_f64().unwrap_or(0.0) + lead;
                let lateness = at.duration_since(start).as_secs_f64() - due;
                worst = worst.max(lateness);
                late += u64::from(lateness > 0.0);
                received += 1;
            }
        }
        println!(
            "  send buffer {}: {how}; {received} setpoints received, {late} after their due time, the latest {:.2} s late",
            if send_buffer == 0 {
                "kernel default (before)".to_owned()
            } else {
                format!("{send_buffer} B (default)")
            },
            worst.max(0.0)
        );
    }
}

fn main() {
    let secs = env_f64("BENCH_SECS", 30.0);
    let scale_secs = env_f64("BENCH_SCALE_SECS", 8.0);
    let memory_streams = env_f64("BENCH_MEMORY_STREAMS", 200.0) as usize;
    let counts: Vec<usize> = std::env::var("BENCH_STREAMS")
        .unwrap_or_else(|_| "1,16,64,128,256".into())
        .split(',')
        .filter_map(|n| n.trim().parse().ok())
        .collect();
    let query = format!("stream?interval={INTERVAL}&lead={}", lead());

    first_setpoint_latency(env_f64("BENCH_FIRST_RUNS", 100.0) as usize);

    // 1. One stream under load, with the timer baselines alongside: every core solving,
    // then one core left to the runtime.
    let cores = std::thread::available_parallelism().map_or(2, |n| n.get());
    pacing_under_load(cores, secs, &query);
    pacing_under_load(cores.saturating_sub(1).max(1), secs, &query);
    lateness_on_busy_host(secs.min(15.0));

    let server = start(cores);
    let addr = server.addr;

    // 2. Concurrent streams.
    let short = store_plan(&server, &kuka(scale_secs));
    let (i50, i99, imax) = stats(&mut thread_baseline(scale_secs));
    println!(
        "concurrent 4 ms streams for {scale_secs} s each (one reading thread per stream); \
         idle plain-thread baseline: p50 {i50:.3} ms, p99 {i99:.3} ms, max {imax:.3} ms"
    );
    for &n in &counts {
        let readers: Vec<_> = (0..n)
            .map(|_| {
                let path = format!("{short}/{query}");
                std::thread::spawn(move || measure_stream(addr, &path, lead()))
            })
            .collect();
        let mut all = Vec::new();
        let mut late = 0;
        for r in readers {
            let (j, l) = r.join().expect("reader");
            all.extend(j);
            late += l;
        }
        let (p50, p99, max) = stats(&mut all);
        let verdict = if p99 <= 1.0 && late == 0 {
            "within target"
        } else {
            "past target"
        };
        println!(
            "  {n:>4} streams: p50 {p50:.3} ms, p99 {p99:.3} ms, max {max:.3} ms, {late} late of {} ({verdict})",
            all.len()
        );
    }

    // 3. Memory per open stream, of a plan stored now (the load above filled the store)
    // with 7,501 samples (Ts = 4 ms), so that a copy per stream would show.
    let dense = {
        let mut req: serde_json::Value = serde_json::from_str(&kuka(30.0)).expect("JSON");
        req["sample_interval"] = serde_json::json!(0.004);
        req.to_string()
    };
    let long = store_plan(&server, &dense);
    let plan_bytes = {
        let req: basplan::PlanRequest = serde_json::from_str(&dense).expect("request");
        let library = basplan::RobotLibrary::built_in().expect("library");
        let task = req
            .validate(&library, &basplan::Limits::default())
            .expect("valid");
        basplan::plan(&task, &AtomicBool::new(false))
            .expect("plan")
            .heap_bytes() as f64
    };
    std::thread::sleep(Duration::from_millis(500));
    let before = resident_bytes();
    // A long lead keeps streams open while one thread serves them all.
    let query = format!("stream?interval={INTERVAL}&lead=2");
    let mut sockets: Vec<TcpStream> = (0..memory_streams)
        .map(|_| {
            let mut s = TcpStream::connect(addr).expect("connect");
            write!(
                s,
                "GET {long}/{query} HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n"
            )
            .expect("send");
            s.set_nonblocking(true).expect("nonblocking");
            s
        })
        .collect();
    let mut scratch = [0u8; 16384];

    let until = Instant::now() + Duration::from_secs(3);
    while Instant::now() < until {
        for s in &mut sockets {
            loop {
                match s.read(&mut scratch) {
                    Ok(n) if n > 0 => continue,
                    Err(e) if e.kind() == ErrorKind::WouldBlock => break,
                    _ => break,
                }
            }
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    let open = server.metric("basplan_streams_open");
    let after = resident_bytes();
    drop(sockets);
    let per_stream = after.saturating_sub(before) as f64 / memory_streams as f64;
    println!(
        "memory: {memory_streams} open 4 ms streams ({open} open at the server): resident +{:.1} MiB, {:.1} KiB per stream; the plan itself is {:.1} KiB (ratio {:.3})",
        after.saturating_sub(before) as f64 / (1 << 20) as f64,
        per_stream / 1024.0,
        plan_bytes / 1024.0,
        per_stream / plan_bytes
    );

    stalled_gateway(env_f64("BENCH_STALL_SECS", 5.0));
}
