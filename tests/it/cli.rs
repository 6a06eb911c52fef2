//! The command line, run as a real process.

use std::process::Command;

fn basplan(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_basplan"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("binary runs")
}

#[test]
fn plan_writes_the_trajectory_json() {
    let out = basplan(&["plan", "examples/paper-case2-iiwa7.json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON on stdout");
    assert_eq!(v["samples"].as_array().map(Vec::len), Some(151));
    assert_eq!(v["summary"]["velocity_violations"], 0);
    // The only nulls are the orientation summary of a plan that asks none and the
    // reason of an executable plan not to be; a number written as null would be a NaN.
    assert_eq!(v["summary"]["orientation"], serde_json::Value::Null);
    assert_eq!(v["summary"]["not_executable"], serde_json::Value::Null);
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(text.matches("null").count(), 2, "no NaN may leave as null");
}

#[test]
fn plan_out_file_and_summary() {
    let dir = std::env::temp_dir().join(format!("basplan-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("tmp dir");
    let file = dir.join("plan.json");
    let f = file.to_str().expect("utf-8 path");
    let out = basplan(&[
        "plan",
        "examples/paper-case1-five-link.json",
        "--summary",
        "--out",
        f,
    ]);
    assert!(out.status.success());
    assert!(out.stdout.is_empty());
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&file).expect("written")).expect("JSON");
    assert!(v["steady_state"]["max_error"].as_f64().expect("number") <= 2e-5);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bad_request_prints_one_line_naming_the_field() {
    let dir = std::env::temp_dir().join(format!("basplan-cli-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("tmp dir");
    let file = dir.join("bad.json");
    let mut req: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string("examples/paper-case2-iiwa7.json").expect("example"),
    )
    .expect("json");
    req["solver"]["c1"] = serde_json::json!(-3);
    std::fs::write(&file, req.to_string()).expect("write");
    let out = basplan(&["plan", file.to_str().expect("path")]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("/solver/c1") && err.contains("> 0"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
    let missing = basplan(&["plan", "no-such-file.json"]);
    assert!(!missing.status.success());
}

#[test]
fn robots_lists_the_built_in_library() {
    let out = basplan(&["robots"]);
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    let ids: Vec<_> = v
        .as_array()
        .expect("array")
        .iter()
        .map(|r| r["id"].as_str().unwrap_or(""))
        .collect();
    assert_eq!(ids, crate::support::requests::BUILT_IN_IDS);
    assert_eq!(v[1]["dof"], 7);
    assert_eq!(v[1]["joints"][0]["name"], "A1");
    assert!(
        v[1]["sources"]["max_speeds"]
            .as_str()
            .expect("source")
            .contains("98")
    );
}

#[test]
fn compare_prints_tables_and_writes_the_report() {
    let dir = std::env::temp_dir().join(format!("basplan-compare-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("tmp dir");
    let file = dir.join("report.json");
    let out = basplan(&[
        "compare",
        "examples/paper-case1-five-link.json",
        "--runs",
        "2",
        "--algorithms",
        "bas,ga",
        "--evaluations-per-sample",
        "50",
        "--microseconds-per-sample",
        "0",
        "--sweep",
        "c2=0.5,1",
        "--json",
        file.to_str().expect("utf-8 path"),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let md = String::from_utf8_lossy(&out.stdout);
    assert!(md.contains("| ga | 0.001 |"), "{md}");
    assert!(md.contains("| c2=0.5 |"), "{md}");
    assert!(
        !md.contains("wall time"),
        "the time budget was turned off: {md}"
    );
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&file).expect("report")).expect("JSON");
    assert_eq!(report["seeds"], serde_json::json!([1, 2]));
    // bas and ga × (evaluation budget + precision) + 2 sweep settings, 2 runs each.
    assert_eq!(
        report["runs"].as_array().map(Vec::len),
        Some((2 * 2 + 2) * 2)
    );
    let _ = std::fs::remove_dir_all(&dir);
    let bad = basplan(&[
        "compare",
        "examples/paper-case1-five-link.json",
        "--sweep",
        "q=1",
    ]);
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("unknown sweep parameter 'q'"));
}

#[test]
fn robots_lists_the_robots_dir_too() {
    let out = basplan(&["robots", "--robots-dir", "tests/data/robots"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    let ids: Vec<_> = v
        .as_array()
        .expect("list")
        .iter()
        .filter_map(|r| r["id"].as_str())
        .collect();
    assert_eq!(ids[..5], crate::support::requests::BUILT_IN_IDS);
    assert_eq!(ids[5..], ["iiwa7-with-tool", "scara-lift"]);
}

#[test]
fn a_reader_that_stops_early_is_not_an_error() {
    use std::io::Read as _;
    let mut child = Command::new(env!("CARGO_BIN_EXE_basplan"))
        .args(["plan", "examples/paper-case2-iiwa7.json"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("run");
    // As `| head -c 16` does: read a little, then close the pipe.
    let mut first = [0u8; 16];
    child
        .stdout
        .take()
        .expect("stdout")
        .read_exact(&mut first)
        .expect("read");
    let out = child.wait_with_output().expect("wait");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{:?}: {stderr}", out.status);
    assert!(!stderr.contains("Broken pipe"), "{stderr}");
}
