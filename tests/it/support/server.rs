//! A basplan server on 127.0.0.1 (free port) in this test process, stopped on drop.

use basplan::RobotLibrary;
use basplan::http::{self, Config};
use std::net::SocketAddr;
use std::time::{Duration, Instant};

/// A running server; dropping it sends the shutdown signal and waits for the exit.
pub struct Server {
    pub addr: SocketAddr,
    stop: Option<tokio::sync::oneshot::Sender<()>>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl Server {
    /// Starts a server with `config` (its `bind` is replaced by a free loopback port).
    pub fn start(config: Config) -> Server {
        Self::start_with(config, RobotLibrary::built_in().expect("library"))
    }

    /// [`Server::start`] with the robots of `library`.
    pub fn start_with(config: Config, library: RobotLibrary) -> Server {
        let (stop, stopped) = tokio::sync::oneshot::channel::<()>();
        let (ready_tx, ready_rx) = std::sync::mpsc::channel();
        let thread = std::thread::spawn(move || {
            let rt = tokio::runtime::Builder::new_multi_thread()
                .worker_threads(2)
                .enable_all()
                .build()
                .expect("runtime");
            rt.block_on(async move {
                let listener = tokio::net::TcpListener::bind("127.0.0.1:0")
                    .await
                    .expect("bind");
                ready_tx
                    .send(listener.local_addr().expect("addr"))
                    .expect("send");
                let state = http::AppState::new(config, library).expect("state");
                http::serve(listener, state, async {
                    let _ = stopped.await;
                })
                .await
                .expect("serve");
            });
            rt.shutdown_timeout(Duration::from_secs(5));
        });
        let addr = ready_rx.recv().expect("server address");
        Server {
            addr,
            stop: Some(stop),
            thread: Some(thread),
        }
    }

    /// `http://127.0.0.1:port` + `path`.
    pub fn url(&self, path: &str) -> String {
        format!("http://{}{path}", self.addr)
    }

    /// The value of an unlabelled metric.
    pub fn metric(&self, name: &str) -> f64 {
        let text = reqwest::blocking::get(self.url("/metrics"))
            .expect("metrics")
            .text()
            .expect("metrics text");
        text.lines()
            .find_map(|l| l.strip_prefix(name)?.strip_prefix(' ')?.parse().ok())
            .unwrap_or_else(|| panic!("metric {name} missing from:\n{text}"))
    }

    /// The value of metric `name` on the series whose labels contain `label` (e.g.
    /// `how="end"`); 0 when there is no such series yet.
    pub fn metric_with(&self, name: &str, label: &str) -> f64 {
        let text = reqwest::blocking::get(self.url("/metrics"))
            .expect("metrics")
            .text()
            .expect("metrics text");
        text.lines()
            .filter(|l| l.starts_with(&format!("{name}{{")) && l.contains(label))
            .find_map(|l| l.rsplit(' ').next()?.parse().ok())
            .unwrap_or(0.0)
    }

    /// Waits (bounded) until `cond` holds; panics with `what` if it never does.
    pub fn wait_until(&self, what: &str, mut cond: impl FnMut(&Server) -> bool) {
        let deadline = Instant::now() + Duration::from_secs(20);
        while !cond(self) {
            assert!(Instant::now() < deadline, "timed out waiting for: {what}");
            std::thread::sleep(Duration::from_millis(20));
        }
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        if let Some(stop) = self.stop.take() {
            let _ = stop.send(());
        }
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// A test configuration: small limits so that every limit is reachable quickly.
pub fn config() -> Config {
    Config {
        workers: 2,
        grace: Duration::from_secs(2),
        ..Config::default()
    }
}

/// The paper's KUKA case as JSON.
pub fn paper_case2() -> serde_json::Value {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/paper-case2-iiwa7.json"
    ))
    .expect("example");
    serde_json::from_str(&text).expect("example JSON")
}

/// A request whose solve takes minutes: a circle out of the arm's workspace (below its
/// base, where A2's limits keep it from pointing, though inside the ball its links
/// reach), so every sample spends its whole round cap, over 10,000 samples.
pub fn long_request() -> serde_json::Value {
    let mut req = paper_case2();
    req["duration"] = serde_json::json!(100.0);
    req["sample_interval"] = serde_json::json!(0.01);
    req["path"]["center"] = serde_json::json!([0.0, 0.0, -0.5]);
    req["path"]["diameter"] = serde_json::json!(0.1);
    req["solver"]["max_rounds"] = serde_json::json!(10000);
    req
}
