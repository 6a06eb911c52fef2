//! A client generated from the served OpenAPI document works: `openapi-python-client`
//! (from PyPI; `.ci/run` installs it) generates a Python package from `/openapi.json`
//! with no warning, the package has a function for every operation, and
//! `tests/client/exercise.py` plans, reads, lists, streams (stored and
//! plan-as-you-stream) and compares through it against a server on 127.0.0.1 that
//! requires a token.

use crate::support::server::{Server, config};
use std::path::Path;
use std::process::Command;

const TOKEN: &str = "generated-client-token";

#[test]
fn a_generated_python_client_covers_every_operation_and_its_calls_work() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let generator = Command::new("openapi-python-client")
        .arg("--version")
        .output();
    assert!(
        generator.is_ok_and(|o| o.status.success()),
        "this test needs openapi-python-client on PATH (`pip install -r tests/client/requirements.txt`, \
         as `bash .ci/run` does)"
    );
    let server = Server::start(basplan::http::Config {
        token: Some(TOKEN.into()),
        ..config()
    });
    let dir = std::env::temp_dir().join(format!("basplan-client-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    let doc = reqwest::blocking::get(server.url("/openapi.json"))
        .expect("GET /openapi.json")
        .text()
        .expect("document");
    let doc_path = dir.join("openapi.json");
    std::fs::write(&doc_path, &doc).expect("write the document");
    let package = dir.join("basplan_client");
    let out = Command::new("openapi-python-client")
        .args(["generate", "--meta", "none", "--path"])
        .arg(&doc_path)
        .arg("--output-path")
        .arg(&package)
        .output()
        .expect("run openapi-python-client");
    let said = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.status.success(), "generation failed:\n{said}");
    assert!(
        !said.contains("WARNING"),
        "the generator skipped parts:\n{said}"
    );

    // Every operation of the document has its generated function.
    let doc: serde_json::Value = serde_json::from_str(&doc).expect("JSON");
    let mut operations = 0;
    for (path, item) in doc["paths"].as_object().expect("paths") {
        for (method, op) in item.as_object().expect("path item") {
            let id = op["operationId"].as_str().expect("operationId");
            let tag = op["tags"][0].as_str().expect("tag");
            let module = package.join(format!("api/{tag}/{id}.py"));
            assert!(module.exists(), "{method} {path}: no {}", module.display());
            operations += 1;
        }
    }
    assert!(operations >= 13, "{operations} operations");

    let out = Command::new("python3")
        .arg(root.join("tests/client/exercise.py"))
        .arg(server.url(""))
        .arg(TOKEN)
        .arg(root.join("examples"))
        .env("PYTHONPATH", &dir)
        .output()
        .expect("run python3");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "the generated client failed:\n{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout.contains("ok: plan"), "{stdout}");
    let _ = std::fs::remove_dir_all(&dir);
}
