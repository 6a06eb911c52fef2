//! What the load benchmarks share: phases of closed-loop work on a few threads, latency
//! percentiles, and a lean keep-alive HTTP/1.1 exchange (a few lines over `TcpStream`,
//! so that the client's own CPU use stays small beside the server's).

use std::cell::RefCell;
use std::collections::HashMap;
use std::net::{SocketAddr, TcpStream};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

/// The bench setting in the environment variable `name`, or `default` when it is unset
/// or does not parse.
pub fn env_or<T: std::str::FromStr>(name: &str, default: T) -> T {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// Runs `work` on `threads` threads for `secs`; returns (count, per-call latencies).
pub fn run_phase(
    threads: usize,
    secs: f64,
    work: impl Fn() -> bool + Send + Sync + 'static,
) -> (u64, Vec<Duration>, u64) {
    let work = Arc::new(work);
    let stop = Arc::new(AtomicBool::new(false));
    let failures = Arc::new(AtomicU64::new(0));
    let handles: Vec<_> = (0..threads)
        .map(|_| {
            let (work, stop, failures) = (work.clone(), stop.clone(), failures.clone());
            std::thread::spawn(move || {
                let mut lat = Vec::new();
                while !stop.load(Ordering::Relaxed) {
                    let t = Instant::now();
                    if work() {
                        lat.push(t.elapsed());
                    } else {
                        failures.fetch_add(1, Ordering::Relaxed);
                    }
                }
                lat
            })
        })
        .collect();
    std::thread::sleep(Duration::from_secs_f64(secs));
    stop.store(true, Ordering::Relaxed);
    let mut all = Vec::new();
    for h in handles {
        all.extend(h.join().expect("bench thread"));
    }
    (all.len() as u64, all, failures.load(Ordering::Relaxed))
}

/// CPU time this process has used so far (user and system, s), from `/proc/self/stat`
/// (clock ticks of 10 ms; a phase of seconds on every core reads it to about 1%). 0
/// where there is no such file.
pub fn process_cpu_seconds() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    // The fields after the command name (which is in parentheses and may hold spaces):
    // utime and stime are the 12th and 13th of them.
    let after = stat.rsplit_once(')').map_or("", |(_, rest)| rest);
    let ticks: Vec<f64> = after
        .split_whitespace()
        .skip(11)
        .take(2)
        .filter_map(|t| t.parse().ok())
        .collect();
    ticks.iter().sum::<f64>() / 100.0
}

pub fn percentile(sorted: &[Duration], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let i = ((sorted.len() as f64 - 1.0) * p).round() as usize;
    sorted[i].as_secs_f64() * 1e3
}

/// A client connection and the buffers it reads into, kept between exchanges so that the
/// client allocates (and the kernel maps and zeroes) nothing per request.
pub struct Connection {
    stream: TcpStream,
    buf: Vec<u8>,
    chunk: Vec<u8>,
}

/// Sends one request on a keep-alive connection and reads the whole answer; true on a 2xx.
pub fn exchange(conn: &mut Connection, request: &[u8]) -> bool {
    use std::io::{Read, Write};
    let Connection { stream, buf, chunk } = conn;
    if stream.write_all(request).is_err() {
        return false;
    }
    buf.clear();
    let head_end = loop {
        match stream.read(chunk) {
            Ok(0) | Err(_) => return false,
            Ok(n) => buf.extend_from_slice(&chunk[..n]),
        }
        if let Some(i) = buf.windows(4).position(|w| w == b"\r\n\r\n") {
            break i + 4;
        }
    };
    let head = String::from_utf8_lossy(&buf[..head_end]).to_ascii_lowercase();
    let ok = head.starts_with("http/1.1 2");
    let Some(len) = head
        .lines()
        .find_map(|l| l.strip_prefix("content-length:"))
        .and_then(|v| v.trim().parse::<usize>().ok())
    else {
        return false;
    };
    while buf.len() < head_end + len {
        match stream.read(chunk) {
            Ok(0) | Err(_) => return false,
            Ok(n) => buf.extend_from_slice(&chunk[..n]),
        }
    }
    ok && len > 0
}

/// Work for [`run_phase`]: POST `text` to `target` (`/v1/plans`, with any query) at
/// `addr` and read the whole answer, on one keep-alive connection per thread (per
/// server), written in one call and read by its Content-Length; true on a 2xx.
pub fn post_plans(
    addr: SocketAddr,
    target: &str,
    text: &str,
) -> impl Fn() -> bool + Clone + Send + Sync + 'static {
    thread_local! {
        static CONNS: RefCell<HashMap<SocketAddr, Connection>> = RefCell::new(HashMap::new());
    }
    let raw = format!(
        "POST {target} HTTP/1.1\r\nHost: bench\r\nContent-Type: application/json\r\nContent-Length: {}\r\n\r\n{text}",
        text.len()
    );
    move || {
        CONNS.with(|c| {
            let mut conns = c.borrow_mut();
            let stream = conns.entry(addr).or_insert_with(|| {
                let stream = TcpStream::connect(addr).expect("connect");
                stream.set_nodelay(true).expect("nodelay");
                Connection {
                    stream,
                    buf: Vec::with_capacity(128 << 10),
                    chunk: vec![0u8; 64 << 10],
                }
            });
            let ok = exchange(stream, raw.as_bytes());
            if !ok {
                conns.remove(&addr);
            }
            ok
        })
    }
}
