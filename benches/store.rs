//! What durability costs: plans per second and latency of `POST /v1/plans` with the plans
//! kept in memory, in SQLite (the default of `basplan serve`) and in PostgreSQL, in one
//! process, on the same request (the paper's KUKA case, seed 1).
//!
//! Three servers run side by side on 127.0.0.1 with default settings but the store: in
//! memory, on an SQLite file in a temporary directory, and on a private PostgreSQL
//! cluster (the tests' `initdb`/`pg_ctl` helper, `fsync` off as in the tests). Each round
//! runs a phase per store for `BENCH_SECS` seconds (default 8), the order reversed in the
//! second round, two keep-alive client connections per solve worker (`BENCH_CONNECTIONS`
//! sets their number) POSTing and reading the whole answer in a loop: as in the HTTP
//! bench, a server's throughput is its rate with every worker busy, and one connection
//! per worker measures the loop's latency instead. Every plan is committed before its answer, so the durable figures
//! include the write and the FIFO eviction (the store is bounded at `--store-plans`
//! 1,000, which the run passes). Prints plans/s, p50 and p99 per store, failures, and
//! each ratio to memory.
//!
//! Run: `cargo bench --bench store`.

// Shared with the tests, which use more of it than a benchmark does.
#[allow(dead_code)]
#[path = "../tests/it/support/server.rs"]
mod server;

// Shared with the HTTP bench, which also reads the process's CPU time.
#[allow(dead_code)]
#[path = "support/load.rs"]
mod load;

#[allow(dead_code)]
#[path = "../tests/it/support/pg_cluster.rs"]
mod pg_cluster;

use basplan::http::{Config, StoreUrl};
use load::{percentile, post_plans, run_phase};

fn main() {
    let secs: f64 = load::env_or("BENCH_SECS", 8.0);
    let cores = std::thread::available_parallelism().map_or(2, |n| n.get());
    let connections = load::env_or("BENCH_CONNECTIONS", 2 * cores);
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/paper-case2-iiwa7.json"
    ))
    .expect("example");
    let dir = std::env::temp_dir().join(format!("basplan-store-bench-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let start = |store_url: StoreUrl| {
        server::Server::start(Config {
            workers: cores,
            store_url,
            ..Config::default()
        })
    };
    let cluster = pg_cluster::Cluster::start("bench");
    let memory = start(StoreUrl::Memory);
    let sqlite = start(StoreUrl::Sqlite(dir.join("plans.sqlite3")));
    let postgres = start(StoreUrl::Postgres(cluster.url.clone()));
    let work = [
        ("memory", post_plans(memory.addr, "/v1/plans", &text)),
        ("sqlite", post_plans(sqlite.addr, "/v1/plans", &text)),
        ("postgres", post_plans(postgres.addr, "/v1/plans", &text)),
    ];
    println!(
        "paper case 2 (kuka-iiwa7-r800, 151 samples, BAS, seed 1); {cores} solve workers, {connections} connections; {secs} s per phase"
    );
    for (_, w) in &work {
        run_phase(connections, 1.0, w.clone());
    }
    let mut totals: Vec<(u64, Vec<std::time::Duration>, u64)> =
        work.iter().map(|_| (0, Vec::new(), 0)).collect();
    for round in 1..=2 {
        let mut rates = [0.0; 3];
        // Memory first in round 1, last in round 2: a bias of the phase order cancels
        // out of the totals.
        let order = if round == 1 { [0, 1, 2] } else { [2, 1, 0] };
        for k in order {
            let (n, lat, fail) = run_phase(connections, secs, work[k].1.clone());
            rates[k] = n as f64 / secs;
            totals[k].0 += n;
            totals[k].1.extend(lat);
            totals[k].2 += fail;
        }
        println!(
            "round {round}: memory {:.1}, sqlite {:.1}, postgres {:.1} plans/s; ratios {:.3}, {:.3}",
            rates[0],
            rates[1],
            rates[2],
            rates[1] / rates[0],
            rates[2] / rates[0]
        );
    }
    let mut rate = [0.0; 3];
    for (k, (name, _)) in work.iter().enumerate() {
        let (n, lat, fail) = &mut totals[k];
        lat.sort();
        rate[k] = *n as f64 / (2.0 * secs);
        println!(
            "{name:8} {:.1} plans/s over {n} plans ({fail} failed); latency p50 {:.2} ms, p99 {:.2} ms",
            rate[k],
            percentile(lat, 0.5),
            percentile(lat, 0.99)
        );
    }
    println!(
        "ratio SQLite / memory: {:.3}; PostgreSQL / memory: {:.3}",
        rate[1] / rate[0],
        rate[2] / rate[0]
    );
    drop((sqlite, postgres));
    let _ = std::fs::remove_dir_all(&dir);
}
