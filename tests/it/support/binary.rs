//! The real `basplan` binary as a child process on a free loopback port, with its log
//! lines as they come; killed on drop.

use std::io::{BufRead, BufReader};
use std::net::SocketAddr;
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

/// A running binary, its address, and its log lines as they come.
pub struct Binary {
    pub child: Child,
    pub addr: SocketAddr,
    logs: mpsc::Receiver<String>,
    seen: Vec<String>,
}

impl Binary {
    /// `basplan serve` on a free loopback port with `args` and `env`, its plans in memory
    /// unless `args` name a `--store`.
    pub fn start(args: &[&str], env: &[(&str, &str)]) -> Binary {
        let mut cmd = Command::new(env!("CARGO_BIN_EXE_basplan"));
        cmd.args(["serve", "--bind", "127.0.0.1:0"])
            .args(args)
            .env_remove("BASPLAN_TOKEN")
            .env("BASPLAN_STORE", "memory")
            .stdout(Stdio::null())
            .stderr(Stdio::piped());
        for (k, v) in env {
            cmd.env(k, v);
        }
        let mut child = cmd.spawn().expect("spawn basplan");
        let stderr = child.stderr.take().expect("stderr");
        let (tx, logs) = mpsc::channel();
        std::thread::spawn(move || {
            for line in BufReader::new(stderr).lines().map_while(Result::ok) {
                if tx.send(line).is_err() {
                    break;
                }
            }
        });
        let mut b = Binary {
            child,
            addr: SocketAddr::from(([0, 0, 0, 0], 0)),
            logs,
            seen: Vec::new(),
        };
        let line = b.wait_for_log("listening");
        let addr = line
            .split(|c: char| c.is_whitespace() || c == '"' || c == ',')
            .find_map(|w| {
                w.strip_prefix("addr=")
                    .or(Some(w))
                    .and_then(|w| w.parse().ok())
            })
            .unwrap_or_else(|| panic!("no address in: {line}"));
        b.addr = addr;
        b
    }

    /// The first log line, already seen or still to come, that contains `needle`.
    pub fn wait_for_log(&mut self, needle: &str) -> String {
        if let Some(line) = self.seen.iter().find(|l| l.contains(needle)) {
            return line.clone();
        }
        let deadline = Instant::now() + Duration::from_secs(20);
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            match self.logs.recv_timeout(left) {
                Ok(line) => {
                    self.seen.push(line.clone());
                    if line.contains(needle) {
                        return line;
                    }
                }
                Err(_) => panic!("no log line with '{needle}' in {:#?}", self.seen),
            }
        }
    }

    pub fn get(&self, path: &str) -> reqwest::blocking::Response {
        reqwest::blocking::get(format!("http://{}{path}", self.addr)).expect("GET")
    }

    pub fn terminate(&self) {
        let status = Command::new("kill")
            .args(["-TERM", &self.child.id().to_string()])
            .status()
            .expect("kill");
        assert!(status.success());
    }

    pub fn wait_exit(&mut self, within: Duration) -> std::process::ExitStatus {
        let deadline = Instant::now() + within;
        loop {
            if let Some(s) = self.child.try_wait().expect("try_wait") {
                return s;
            }
            assert!(Instant::now() < deadline, "the server did not exit in time");
            std::thread::sleep(Duration::from_millis(20));
        }
    }
}

impl Drop for Binary {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}
