//! A raw HTTP/1.1 client for streams: it reads exactly as fast as the caller asks (no
//! buffering library in between), decodes chunked bodies, and stamps each line with its
//! arrival time. Shared by the stream tests and the stream benchmark.

use std::io::{BufRead, BufReader, Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::time::{Duration, Instant};

/// An open response: status, headers, and a body read line by line.
pub struct StreamResponse {
    pub status: u16,
    pub headers: Vec<(String, String)>,
    reader: BufReader<TcpStream>,
    chunked: bool,
    /// Bytes left in the current chunk.
    left: usize,
    done: bool,
    pending: Vec<u8>,
}

/// Sends `method path` with `headers` and `body`, and reads the status and headers.
pub fn request(
    addr: SocketAddr,
    method: &str,
    path: &str,
    headers: &[(&str, &str)],
    body: Option<&str>,
) -> StreamResponse {
    let tcp = TcpStream::connect(addr).expect("connect");
    request_on(tcp, addr, method, path, headers, body)
}

/// `POST /v1/plans` of `req`; the stored plan's JSON (the answer must be 201).
pub fn store(addr: SocketAddr, req: &serde_json::Value) -> serde_json::Value {
    let resp = request(addr, "POST", "/v1/plans", &[], Some(&req.to_string()));
    let status = resp.status;
    let text = resp.text();
    assert_eq!(status, 201, "{text}");
    serde_json::from_str(&text).expect("plan JSON")
}

/// [`request`] on a socket the caller connected (with its own buffer sizes).
pub fn request_on(
    mut tcp: TcpStream,
    addr: SocketAddr,
    method: &str,
    path: &str,
    headers: &[(&str, &str)],
    body: Option<&str>,
) -> StreamResponse {
    tcp.set_nodelay(true).expect("nodelay");
    tcp.set_read_timeout(Some(answer_timeout()))
        .expect("timeout");
    let mut req = format!("{method} {path} HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\n");
    for (k, v) in headers {
        req.push_str(&format!("{k}: {v}\r\n"));
    }
    if let Some(b) = body {
        req.push_str(&format!(
            "Content-Type: application/json\r\nContent-Length: {}\r\n",
            b.len()
        ));
    }
    req.push_str("\r\n");
    if let Some(b) = body {
        req.push_str(b);
    }
    tcp.write_all(req.as_bytes()).expect("send");
    let mut reader = BufReader::new(tcp);
    let mut line = String::new();
    reader.read_line(&mut line).expect("status line");
    let status = line
        .split_whitespace()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("bad status line {line:?}"));
    let mut headers = Vec::new();
    loop {
        line.clear();
        reader.read_line(&mut line).expect("header");
        let l = line.trim_end();
        if l.is_empty() {
            break;
        }
        if let Some((k, v)) = l.split_once(':') {
            headers.push((k.trim().to_ascii_lowercase(), v.trim().to_owned()));
        }
    }
    let chunked = headers
        .iter()
        .any(|(k, v)| k == "transfer-encoding" && v.contains("chunked"));
    StreamResponse {
        status,
        headers,
        reader,
        chunked,
        left: 0,
        done: false,
        pending: Vec::new(),
    }
}

impl StreamResponse {
    /// A response header.
    pub fn header(&self, name: &str) -> Option<&str> {
        self.headers
            .iter()
            .find(|(k, _)| k == name)
            .map(|(_, v)| v.as_str())
    }

    /// Reads more body bytes; false at the end.
    fn fill(&mut self) -> bool {
        if self.done {
            return false;
        }
        if !self.chunked {
            let mut buf = [0u8; 8192];
            let n = self.reader.read(&mut buf).unwrap_or(0);
            self.pending.extend_from_slice(&buf[..n]);
            self.done = n == 0;
            return n > 0;
        }
        if self.left == 0 {
            let mut size = String::new();
            if self.reader.read_line(&mut size).unwrap_or(0) == 0 {
                self.done = true;
                return false;
            }
            let size = size.trim();
            if size.is_empty() {
                // The CRLF after a chunk's data.
                return true;
            }
            self.left = usize::from_str_radix(size, 16).expect("chunk size");
            if self.left == 0 {
                self.done = true;
                return false;
            }
        }
        let mut buf = vec![0u8; self.left.min(8192)];
        let n = self.reader.read(&mut buf).unwrap_or(0);
        if n == 0 {
            self.done = true;
            return false;
        }
        self.left -= n;
        self.pending.extend_from_slice(&buf[..n]);
        true
    }

    /// The next body line (without its newline) and when it arrived; `None` at the end.
    pub fn line(&mut self) -> Option<(String, Instant)> {
        loop {
            if let Some(i) = self.pending.iter().position(|&b| b == b'\n') {
                let rest = self.pending.split_off(i + 1);
                let mut line = std::mem::replace(&mut self.pending, rest);
                line.pop();
                return Some((String::from_utf8(line).expect("utf-8"), Instant::now()));
            }
            if !self.fill() {
                return None;
            }
        }
    }

    /// The whole remaining body.
    pub fn text(mut self) -> String {
        while self.fill() {}
        String::from_utf8(self.pending).expect("utf-8")
    }

    /// The next event, either encoding: (SSE `id:` if any, the JSON object, arrival).
    /// SSE comments (heartbeats) are skipped.
    pub fn event(&mut self) -> Option<(Option<u64>, serde_json::Value, Instant)> {
        let mut id = None;
        loop {
            let (line, at) = self.line()?;
            if line.is_empty() || line.starts_with(':') || line.starts_with("event:") {
                continue;
            }
            if let Some(v) = line.strip_prefix("id: ") {
                id = v.parse().ok();
                continue;
            }
            let json = line.strip_prefix("data: ").unwrap_or(&line);
            let value: serde_json::Value = serde_json::from_str(json).expect("event JSON");
            if value["type"] == "heartbeat" {
                continue;
            }
            return Some((id, value, at));
        }
    }
}

/// How long a test's client waits for an answer or the next bytes of a stream: 60 s, or
/// `BASPLAN_TEST_TIMEOUT_S` (a long soak on a machine busy with other work).
pub fn answer_timeout() -> Duration {
    let seconds = std::env::var("BASPLAN_TEST_TIMEOUT_S")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(60);
    Duration::from_secs(seconds)
}
