//! What the load benchmarks share: phases of closed-loop work on a few threads, latency
//! percentiles, and a lean keep-alive HTTP/1.1 exchange (a few lines over `TcpStream`,
//! so that the client's own CPU use stays small beside the server's).

use std::cell::RefCell;
use std::collections::HashMap;
use std::net::{SocketAddr, TcpStream};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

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

pub fn percentile(sorted: &[Duration], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let i = ((sorted.len() as f64 - 1.0) * p).round() as usize;
    sorted[i].as_secs_f64() * 1e3
}

/// Sends one request on a keep-alive connection and reads the whole answer; true on a 2xx.
pub fn exchange(stream: &mut std::net::TcpStream, request: &[u8]) -> bool {
    use std::io::{Read, Write};
    if stream.write_all(request).is_err() {
        return false;
    }
    let mut buf = Vec::with_capacity(128 << 10);
    let mut chunk = vec![0u8; 64 << 10];
    let head_end = loop {
        match stream.read(&mut chunk) {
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
        match stream.read(&mut chunk) {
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
        static CONNS: RefCell<HashMap<SocketAddr, TcpStream>> = RefCell::new(HashMap::new());
    }
    let raw = format!(
        "POST {target} HTTP/1.1\r\nHost: bench\r\nContent-Type: application/json\r\nContent-Length: {}\r\n\r\n{text}",
        text.len()
    );
    move || {
        CONNS.with(|c| {
            let mut conns = c.borrow_mut();
            let stream = conns.entry(addr).or_insert_with(|| {
                let s = TcpStream::connect(addr).expect("connect");
                s.set_nodelay(true).expect("nodelay");
                s
            });
            let ok = exchange(stream, raw.as_bytes());
            if !ok {
                conns.remove(&addr);
            }
            ok
        })
    }
}
