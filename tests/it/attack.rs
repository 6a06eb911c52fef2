//! What a second attack on the server found, each reproduced through the interface it
//! was found in: bodies whose shape errors cost work out of proportion, made-up methods
//! that grew the metrics, and the answers that must stay well-formed meanwhile.

use crate::support::api::{client, post, problem};
use crate::support::server::{Server, config, paper_case2};
use reqwest::StatusCode;
use serde_json::{Value, json};
use std::io::{Read, Write};
use std::net::TcpStream;

/// A plan request with `edit` applied to the paper's KUKA case.
fn with(edit: impl FnOnce(&mut Value)) -> Value {
    let mut req = paper_case2();
    edit(&mut req);
    req
}

#[test]
fn the_largest_bodies_of_wrong_shapes_are_listed_up_to_the_cap_and_probes_still_answer() {
    let server = Server::start(config());
    let bodies = [
        // About 0.85 MB of points of strings, under the 1 MiB body limit.
        with(|r| r["path"] = json!({"type": "samples", "points": vec![["a", "b", "c"]; 50_000]})),
        with(|r| r["initial_joints"] = json!(vec!["a"; 50_000])),
        with(|r| {
            let members = r.as_object_mut().expect("object");
            for i in 0..60_000 {
                members.insert(format!("x{i}"), json!(1));
            }
        }),
    ];
    std::thread::scope(|scope| {
        let posts: Vec<_> = bodies
            .iter()
            .map(|body| scope.spawn(|| post(&server, body)))
            .collect();
        // The runtime's threads are not the ones doing the work: probes answer.
        for _ in 0..5 {
            let health = client()
                .get(server.url("/healthz"))
                .send()
                .expect("healthz");
            assert_eq!(health.status(), StatusCode::OK);
        }
        for answer in posts {
            let p = problem(
                answer.join().expect("POST"),
                StatusCode::UNPROCESSABLE_ENTITY,
            );
            let errors = p["errors"].as_array().expect("errors");
            // The hundred listed, and the note that there are more.
            assert_eq!(errors.len(), 101, "{}", errors[0]);
            let last = errors[100]["message"].as_str().expect("message");
            assert!(last.contains("more errors are not listed"), "{last}");
        }
    });
}

/// The status line of an answer to a raw request.
fn status_of_raw(server: &Server, request: &str) -> String {
    let mut tcp = TcpStream::connect(server.addr).expect("connect");
    tcp.write_all(request.as_bytes()).expect("send");
    let mut answer = String::new();
    let _ = tcp.read_to_string(&mut answer);
    answer.lines().next().unwrap_or_default().to_owned()
}

#[test]
fn made_up_methods_share_one_metrics_label() {
    let server = Server::start(config());
    for i in 0..50 {
        let method = format!("QWERTY{i:03}");
        let line = status_of_raw(
            &server,
            &format!("{method} /v1/robots HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n"),
        );
        assert!(line.starts_with("HTTP/1.1 4"), "{method}: {line}");
    }
    let text = client()
        .get(server.url("/metrics"))
        .send()
        .and_then(|r| r.text())
        .expect("metrics");
    assert!(!text.contains("QWERTY"), "a made-up method became a label");
    let other: f64 = text
        .lines()
        .filter(|l| l.starts_with("basplan_http_requests_total{") && l.contains("method=\"other\""))
        .filter_map(|l| l.rsplit(' ').next()?.parse::<f64>().ok())
        .sum();
    assert_eq!(other, 50.0, "{text}");
}
