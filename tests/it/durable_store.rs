//! The SQLite plan store through the real binary: a plan answered 201 survives `kill -9`,
//! a gateway resumes its stream after the restart with no gap and no duplicate, the
//! bounds and first-in-first-out eviction hold across a restart, and a database that is
//! not one, or is from a newer basplan, stops the start with a message naming the file;
//! a store the previous build wrote (plan format 1) is still read; and two replicas on
//! one PostgreSQL serve each other's plans.

use crate::support::binary::Binary;
use crate::support::pg_cluster::Cluster;
use crate::support::requests::example;
use crate::support::stream_client::{request, store};
use std::path::{Path, PathBuf};
use std::process::Command;

/// A fresh directory for one test's database.
fn data_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("basplan-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

fn sqlite(dir: &Path) -> String {
    format!("sqlite://{}", dir.join("plans.sqlite3").display())
}

/// Every setpoint of an SSE or NDJSON stream until `end`, as (seq, the setpoint's JSON).
fn setpoints(
    stream: &mut crate::support::stream_client::StreamResponse,
    until: Option<u64>,
) -> Vec<(u64, String)> {
    let mut out = Vec::new();
    while let Some((_, event, _)) = stream.event() {
        let batch: Vec<serde_json::Value> = match event["type"].as_str() {
            Some("setpoints") => event["setpoints"].as_array().expect("batch").clone(),
            Some("end") => vec![event["setpoint"].clone()],
            Some("header") => continue,
            other => panic!("unexpected event {other:?}: {event}"),
        };
        for sp in batch {
            out.push((sp["seq"].as_u64().expect("seq"), sp.to_string()));
        }
        if event["type"] == "end" || until.is_some_and(|u| out.last().is_some_and(|l| l.0 >= u)) {
            break;
        }
    }
    out
}

#[test]
fn a_stream_resumes_after_kill_9_and_a_restart_with_no_gap_and_no_duplicate() {
    let dir = data_dir("resume");
    let store_url = sqlite(&dir);
    let mut server = Binary::start(&["--store", &store_url], &[]);
    // The 4 ms line: 1,001 setpoints over 4 s at the gateway's rate.
    let plan = store(server.addr, &example("iiwa7-line-4ms.json"));
    let id = plan["id"].as_str().expect("id").to_owned();
    let path = format!("/v1/plans/{id}/stream?interval=0.004");
    let mut live = request(server.addr, "GET", &path, &[], None);
    assert_eq!(live.status, 200);
    let before = setpoints(&mut live, Some(150));
    let last = before.last().expect("setpoints").0;
    // SIGKILL mid-stream: no shutdown, no flush.
    server.child.kill().expect("kill -9");
    server.child.wait().expect("reaped");
    drop(live);

    let server = Binary::start(&["--store", &store_url], &[]);
    let resumed_path = format!("{path}&pace=asap");
    let mut resumed = request(
        server.addr,
        "GET",
        &resumed_path,
        &[("Last-Event-ID", &last.to_string())],
        None,
    );
    assert_eq!(resumed.status, 200);
    let after = setpoints(&mut resumed, None);
    let seqs: Vec<u64> = before.iter().chain(&after).map(|(s, _)| *s).collect();
    let expected: Vec<u64> = (0..seqs.len() as u64).collect();
    assert_eq!(seqs, expected, "a gap or a duplicate across the restart");
    assert_eq!(after.first().map(|s| s.0), Some(last + 1));
    // What came after the restart is what an uninterrupted stream sends.
    let mut whole = request(server.addr, "GET", &resumed_path, &[], None);
    let whole = setpoints(&mut whole, None);
    assert_eq!(whole.len(), seqs.len());
    assert_eq!(&whole[before.len()..], &after[..]);
    assert_eq!(&whole[..before.len()], &before[..]);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bounds_and_eviction_hold_across_a_restart() {
    let dir = data_dir("bounds");
    let store_url = sqlite(&dir);
    let ids: Vec<String> = {
        let server = Binary::start(&["--store", &store_url, "--store-plans", "4"], &[]);
        (0..6)
            .map(|_| {
                let plan = store(server.addr, &example("iiwa7-line.json"));
                plan["id"].as_str().expect("id").to_owned()
            })
            .collect()
    };
    let listed = |server: &Binary| -> Vec<String> {
        let list: serde_json::Value = server.get("/v1/plans").json().expect("list");
        list.as_array()
            .expect("array")
            .iter()
            .map(|p| p["id"].as_str().expect("id").to_owned())
            .collect()
    };
    // The same bound: the newest four, newest first, each readable.
    let server = Binary::start(&["--store", &store_url, "--store-plans", "4"], &[]);
    let newest: Vec<String> = ids.iter().rev().take(4).cloned().collect();
    assert_eq!(listed(&server), newest);
    for id in &ids[..2] {
        assert_eq!(server.get(&format!("/v1/plans/{id}")).status(), 404);
    }
    let plan: serde_json::Value = server
        .get(&format!("/v1/plans/{}", ids[5]))
        .json()
        .expect("plan");
    assert_eq!(plan["id"], ids[5].as_str());
    // One more is stored and the oldest of the four goes.
    let extra = store(server.addr, &example("iiwa7-line.json"));
    let mut expected = vec![extra["id"].as_str().expect("id").to_owned()];
    expected.extend(newest[..3].iter().cloned());
    assert_eq!(listed(&server), expected);
    drop(server);
    // A smaller bound at the next start evicts down to it, oldest first.
    let server = Binary::start(&["--store", &store_url, "--store-plans", "2"], &[]);
    assert_eq!(listed(&server), expected[..2].to_vec());
    let _ = std::fs::remove_dir_all(&dir);
}

/// `tests/data/store-format1/` holds the database that the build before pose targets
/// (`4f7ea93`, plan format 1) wrote for `request.json`, and what it answered. This build
/// reads that plan: the same samples and figures, no orientation, the new figures
/// computed from its joints, and a stream of it.
#[test]
fn a_store_written_by_the_previous_build_stays_readable() {
    let dir = data_dir("format1");
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/store-format1");
    std::fs::copy(data.join("plans.sqlite3"), dir.join("plans.sqlite3")).expect("copy");
    let expected: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(data.join("plan.json")).expect("read"))
            .expect("json");
    let server = Binary::start(&["--store", &sqlite(&dir)], &[]);
    let id = expected["id"].as_str().expect("id");
    let resp = server.get(&format!("/v1/plans/{id}"));
    assert_eq!(resp.status(), 200);
    let got: serde_json::Value = resp.json().expect("json");
    assert_eq!(got["samples"], expected["samples"]);
    assert_eq!(got["motion"], expected["motion"]);
    for (key, value) in expected["summary"].as_object().expect("summary") {
        assert_eq!(&got["summary"][key], value, "summary.{key}");
    }
    assert!(got["summary"]["orientation"].is_null());
    let travel = got["summary"]["total_joint_travel"]
        .as_f64()
        .expect("travel");
    assert!(travel > 0.0);
    assert!(got["summary"]["min_limit_margin"].as_f64().expect("margin") > 0.0);
    let stream = server.get(&format!("/v1/plans/{id}/joint_trajectory?interval=0.004"));
    assert_eq!(stream.status(), 200);
}

#[test]
fn a_database_that_is_not_one_or_is_newer_stops_the_start() {
    let dir = data_dir("corrupt");
    let start = |store_url: &str| {
        let out = Command::new(env!("CARGO_BIN_EXE_basplan"))
            .args(["serve", "--bind", "127.0.0.1:0", "--store", store_url])
            .output()
            .expect("runs");
        assert!(!out.status.success(), "started on {store_url}");
        String::from_utf8_lossy(&out.stderr).into_owned()
    };
    let bad = dir.join("bad.sqlite3");
    std::fs::write(
        &bad,
        "not a database, just text long enough to be read as a header".repeat(20),
    )
    .expect("write");
    let url = format!("sqlite://{}", bad.display());
    let err = start(&url);
    assert!(
        err.contains(&url) && err.contains("file is not a database"),
        "{err}"
    );

    // A database a newer basplan migrated: the version is SQLite's user_version.
    let newer = dir.join("newer.sqlite3");
    {
        let url = format!("sqlite://{}", newer.display());
        let server = Binary::start(&["--store", &url], &[]);
        drop(server);
        let conn = rusqlite::Connection::open(&newer).expect("open");
        conn.pragma_update(None, "user_version", 99).expect("bump");
    }
    let err = start(&format!("sqlite://{}", newer.display()));
    assert!(err.contains("schema version 99, newer than"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Two replicas on one PostgreSQL: a plan POSTed to one is listed, read, streamed and
/// resumed on the other, and so is a plan-as-you-stream once it finished; while the
/// database is down a replica is not ready and refuses to plan (503, never a 201 that is
/// later missing), and it serves again once the database is back.
#[test]
fn two_replicas_on_one_postgresql_serve_each_others_plans() {
    let db = Cluster::start("replicas");
    let a = Binary::start(&["--store", &db.url], &[]);
    let b = Binary::start(&["--store", &db.url], &[]);
    let plan = store(a.addr, &example("iiwa7-line-4ms.json"));
    let id = plan["id"].as_str().expect("id").to_owned();
    let listed: serde_json::Value = b.get("/v1/plans").json().expect("list");
    assert_eq!(listed[0]["id"], id.as_str());
    let read: serde_json::Value = b.get(&format!("/v1/plans/{id}")).json().expect("plan");
    assert_eq!(read["samples"], plan["samples"]);

    // Stream from B, break off, resume on A, and compare with one whole stream.
    let path = format!("/v1/plans/{id}/stream?interval=0.004&pace=asap");
    let mut first = request(b.addr, "GET", &path, &[], None);
    let before = setpoints(&mut first, Some(300));
    drop(first);
    let last = before.last().expect("setpoints").0.to_string();
    let mut rest = request(a.addr, "GET", &path, &[("Last-Event-ID", &last)], None);
    let after = setpoints(&mut rest, None);
    let mut whole = request(b.addr, "GET", &path, &[], None);
    let whole = setpoints(&mut whole, None);
    let joined: Vec<(u64, String)> = before.into_iter().chain(after).collect();
    assert_eq!(joined, whole);

    // Plan-as-you-stream on A; once it ended, B has the plan.
    let body = example("iiwa7-line.json").to_string();
    let mut live = request(a.addr, "POST", "/v1/streams?pace=asap", &[], Some(&body));
    assert_eq!(live.status, 201);
    let (_, header, _) = live.event().expect("header");
    let location = format!("/v1/plans/{}", header["plan_id"].as_str().expect("plan id"));
    let streamed = setpoints(&mut live, None);
    assert!(!streamed.is_empty());
    assert_eq!(b.get(&location).status(), 200);

    // The database goes away: not ready, and no plan is answered as stored.
    db.stop();
    assert_eq!(b.get("/readyz").status(), 503);
    let resp = request(b.addr, "POST", "/v1/plans", &[], Some(&body));
    let status = resp.status;
    let text = resp.text();
    assert_eq!(status, 503, "{text}");
    assert!(text.contains("store-unavailable"), "{text}");
    db.restart();
    let ready = b.get("/readyz");
    let status = ready.status();
    assert_eq!(status, 200, "{}", ready.text().unwrap_or_default());
    let again = store(b.addr, &example("iiwa7-line.json"));
    let on_a = a.get(&format!("/v1/plans/{}", again["id"].as_str().expect("id")));
    assert_eq!(on_a.status(), 200);
    // A replica stops cleanly on SIGTERM, closing its database connection.
    let mut b = b;
    b.terminate();
    let exit = b.wait_exit(std::time::Duration::from_secs(15));
    assert!(exit.success(), "{exit:?}");
}

#[test]
fn a_damaged_plan_is_refused_and_a_store_that_lost_plans_says_so() {
    let dir = data_dir("damage");
    let url = sqlite(&dir);
    let db = dir.join("plans.sqlite3");
    let mut server = Binary::start(&["--store", &url], &[]);
    let plan = store(server.addr, &example("iiwa7-line.json"));
    let id = plan["id"].as_str().expect("id").to_owned();
    server.terminate();
    server.wait_exit(std::time::Duration::from_secs(20));
    // The plan's first joint angle, as its encoding holds it, is followed by the next:
    // write a wild number there, as a damaged disk might.
    let mut bytes = std::fs::read(&db).expect("database");
    let first = 0.355061f64.to_le_bytes();
    let at = bytes
        .windows(8)
        .position(|w| w == first)
        .expect("the plan's first joint angle in the file");
    bytes[at + 8..at + 16].copy_from_slice(&(-1.82e295f64).to_le_bytes());
    std::fs::write(&db, &bytes).expect("write");

    let mut server = Binary::start(&["--store", &url], &[]);
    server.wait_for_log("integrity checked");
    let resp = server.get(&format!("/v1/plans/{id}"));
    assert_eq!(resp.status(), 500);
    let text = resp.text().expect("body");
    assert!(text.contains("damaged") && !text.contains("e295"), "{text}");
    let stream = server.get(&format!("/v1/plans/{id}/stream?pace=asap"));
    assert_eq!(stream.status(), 500);
    server.terminate();
    server.wait_exit(std::time::Duration::from_secs(20));

    // An emptied file opens, and the start says plans were lost.
    std::fs::write(&db, b"").expect("empty");
    for extra in ["plans.sqlite3-wal", "plans.sqlite3-shm"] {
        let _ = std::fs::remove_file(dir.join(extra));
    }
    let mut server = Binary::start(&["--store", &url], &[]);
    let line = server.wait_for_log("lost plans");
    assert!(
        line.contains("recorded") || line.contains("plan 1"),
        "{line}"
    );
    drop(server);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_store_that_cannot_write_is_not_ready_until_it_can() {
    let dir = data_dir("unwritable");
    let url = sqlite(&dir);
    let server = Binary::start(&["--store", &url], &[]);
    assert_eq!(server.get("/readyz").status(), 200);
    // Another process holds the file's write lock: reads still work, writes cannot.
    let other = rusqlite::Connection::open(dir.join("plans.sqlite3")).expect("open");
    other.execute_batch("BEGIN IMMEDIATE").expect("lock");
    let body = example("iiwa7-line.json").to_string();
    let refused = request(server.addr, "POST", "/v1/plans", &[], Some(&body));
    assert_eq!(refused.status, 503);
    assert_eq!(server.get("/v1/plans").status(), 200, "reads go on");
    let ready = server.get("/readyz");
    assert_eq!(ready.status(), 503);
    assert!(ready.text().expect("body").contains("store"));
    other.execute_batch("ROLLBACK").expect("unlock");
    assert_eq!(
        server.get("/readyz").status(),
        200,
        "ready once a write works"
    );
    store(server.addr, &example("iiwa7-line.json"));
    drop(server);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_frozen_postgresql_is_answered_not_waited_for() {
    let db = Cluster::start("frozen");
    let server = Binary::start(&["--store", &db.url, "--store-timeout-s", "2"], &[]);
    store(server.addr, &example("iiwa7-line.json"));
    db.freeze(true);
    // The probe and a plan are answered 503 within their bounds, not held.
    let ready = server.get("/readyz");
    assert_eq!(ready.status(), 503);
    let body = example("iiwa7-line.json").to_string();
    let refused = request(server.addr, "POST", "/v1/plans", &[], Some(&body));
    let status = refused.status;
    assert_eq!(status, 503, "{}", refused.text());
    db.freeze(false);
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(30);
    while server.get("/readyz").status() != 200 {
        assert!(
            std::time::Instant::now() < deadline,
            "not ready again after the thaw"
        );
        std::thread::sleep(std::time::Duration::from_millis(100));
    }
    store(server.addr, &example("iiwa7-line.json"));
}
