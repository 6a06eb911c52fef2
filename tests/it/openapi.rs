//! The OpenAPI document: committed copy is fresh, it describes what the server really
//! answers, and its numeric ranges are the ones validation enforces.

use crate::support::server::{Server, config, paper_case2};
use basplan::{Limits, PlanRequest, RobotLibrary};
use serde_json::Value;

const COMMITTED: &str = include_str!("../../openapi/openapi.json");

fn generated() -> Value {
    serde_json::from_str(&basplan::http::openapi_json()).expect("document is JSON")
}

#[test]
fn committed_document_is_fresh() {
    assert!(
        basplan::http::openapi_json() == COMMITTED,
        "openapi/openapi.json is stale: run `cargo run --release -- openapi --out openapi/openapi.json`"
    );
}

#[test]
fn every_operation_documents_its_problems() {
    let doc = generated();
    for (path, item) in doc["paths"].as_object().expect("paths") {
        for (method, op) in item.as_object().expect("item") {
            let responses = op["responses"].as_object().expect("responses");
            let problems: Vec<&String> = responses
                .iter()
                .filter(|(code, _)| code.starts_with('4') || code.starts_with('5'))
                .map(|(code, r)| {
                    assert_eq!(
                        r["content"]["application/problem+json"]["schema"]["$ref"],
                        "#/components/schemas/Problem",
                        "{method} {path} {code}"
                    );
                    code
                })
                .collect();
            let is_v1 = path.starts_with("/v1/");
            if is_v1 {
                assert!(problems.iter().any(|c| *c == "401"), "{method} {path}");
            }
            if method == "post" {
                for code in ["400", "413", "415", "422", "503"] {
                    assert!(
                        problems.iter().any(|c| *c == code),
                        "{method} {path} {code}"
                    );
                }
            }
        }
    }
}

/// Every key of a real response is documented, and every documented key is present.
#[test]
fn trajectory_schema_matches_a_real_response() {
    let server = Server::start(config());
    let body: Value = reqwest::blocking::Client::new()
        .post(server.url("/v1/plans"))
        .json(&paper_case2())
        .send()
        .expect("POST")
        .json()
        .expect("JSON");
    let doc = generated();
    let schemas = &doc["components"]["schemas"];
    check_object(schemas, &schemas["Plan"], &body, "plan");
    check_object(schemas, &schemas["Sample"], &body["samples"][0], "sample");
    check_object(
        schemas,
        &schemas["PlanSummary"],
        &body["summary"],
        "summary",
    );
    let joints: Value = reqwest::blocking::Client::new()
        .post(server.url("/v1/plans?fields=joints"))
        .json(&paper_case2())
        .send()
        .expect("POST")
        .json()
        .expect("JSON");
    check_object(schemas, &schemas["Plan"], &joints, "plan (fields=joints)");
    check_object(
        schemas,
        &schemas["JointSample"],
        &joints["joint_samples"][0],
        "joint sample",
    );
    // A plan with an orientation has every optional key of a sample, and its summary's
    // orientation errors.
    let mut request = paper_case2();
    request["path"]["orientation"] = serde_json::json!({"type": "hold"});
    let body: Value = reqwest::blocking::Client::new()
        .post(server.url("/v1/plans"))
        .json(&request)
        .send()
        .expect("POST")
        .json()
        .expect("JSON");
    let sample = &body["samples"][1];
    for key in schemas["Sample"]["properties"]
        .as_object()
        .expect("props")
        .keys()
    {
        assert!(
            sample.get(key).is_some(),
            "sample.{key} is absent with an orientation"
        );
    }
    check_object(
        schemas,
        &schemas["OrientationErrors"],
        &body["summary"]["orientation"],
        "summary.orientation",
    );
}

/// `schema` with the members of an `allOf` (references and inline objects) merged into
/// one object's `properties` and `required`, as a `#[serde(flatten)]` serialises them.
fn merged(schemas: &Value, schema: &Value) -> Value {
    let Some(parts) = schema["allOf"].as_array() else {
        return schema.clone();
    };
    let (mut properties, mut required) = (serde_json::Map::new(), Vec::new());
    for part in parts {
        let part = match part["$ref"].as_str() {
            Some(r) => merged(schemas, &schemas[r.rsplit('/').next().expect("name")]),
            None => merged(schemas, part),
        };
        properties.extend(part["properties"].as_object().expect("properties").clone());
        required.extend(part["required"].as_array().cloned().unwrap_or_default());
    }
    serde_json::json!({ "properties": properties, "required": required })
}

fn check_object(schemas: &Value, schema: &Value, value: &Value, what: &str) {
    let schema = &merged(schemas, schema);
    let props = schema["properties"].as_object().expect("properties");
    let obj = value.as_object().expect("object");
    for key in obj.keys() {
        assert!(props.contains_key(key), "{what}.{key} is not in the schema");
    }
    let required: Vec<&str> = schema["required"]
        .as_array()
        .map(|r| r.iter().filter_map(Value::as_str).collect())
        .unwrap_or_default();
    for key in props.keys() {
        assert!(
            obj.contains_key(key) || !required.contains(&key.as_str()),
            "{what}.{key} is documented as required but absent"
        );
    }
    if let Some(r) = props.get("steady_state").and_then(|p| p["$ref"].as_str()) {
        let name = r.rsplit('/').next().expect("name");
        check_object(
            schemas,
            &schemas[name],
            &value["steady_state"],
            "steady_state",
        );
    }
}

/// For every documented numeric range of the request, the bound itself passes
/// validation and a value just past it is refused at that field.
#[test]
fn documented_ranges_are_the_enforced_ones() {
    let doc = generated();
    let schemas = &doc["components"]["schemas"];
    let library = RobotLibrary::built_in().expect("library");
    let mut checked = 0;
    let mut owners = vec![
        ("PlanRequest".to_owned(), "", None),
        ("VelocityLimitRequest".to_owned(), "/velocity_limit", None),
        ("CircleRequest".to_owned(), "/path", None),
    ];
    for a in basplan::solve::Algorithm::ALL {
        let name = a.name();
        let branch = format!("{}{}Solver", name[..1].to_uppercase(), &name[1..]);
        owners.push((branch, "/solver", Some(name)));
    }
    for (schema, prefix, algorithm) in &owners {
        for (field, p) in schemas[schema.as_str()]["properties"]
            .as_object()
            .expect("props")
        {
            let pointer = format!("{prefix}/{field}");
            let integer = p["type"]
                .as_array()
                .map_or(p["type"] == "integer", |t| t.iter().any(|t| t == "integer"));
            let bounds = [
                (p.get("maximum"), 1.0, true),
                (p.get("minimum"), -1.0, true),
                (p.get("exclusiveMinimum"), -1.0, false),
            ];
            for (bound, dir, inclusive) in bounds {
                let Some(b) = bound.and_then(Value::as_f64) else {
                    continue;
                };
                let step = if integer {
                    1.0
                } else {
                    b.abs().max(1e-3) * 1e-6
                };
                let outside = b + dir * step;
                let errors = errors_with(&library, &pointer, number(outside, integer), *algorithm);
                assert!(
                    errors.iter().any(|e| e == &pointer),
                    "{pointer} = {outside} (past {b}) was accepted"
                );
                let inside = if inclusive { b } else { b - dir * step };
                let errors = errors_with(&library, &pointer, number(inside, integer), *algorithm);
                assert!(
                    !errors.iter().any(|e| e == &pointer),
                    "{pointer} = {inside} (within {b}) was refused"
                );
                checked += 1;
            }
        }
    }
    assert!(checked >= 40, "only {checked} bounds checked");
    assert!(
        basplan::http::unplaced_bounds().is_empty(),
        "bounds without a place in the document: {:?}",
        basplan::http::unplaced_bounds()
    );
}

fn number(v: f64, integer: bool) -> Value {
    if integer {
        Value::from(v as i64)
    } else {
        Value::from(v)
    }
}

/// The pointers of the validation errors of the paper's case with `pointer` set to `v`.
/// Settings that would make the value meaningless elsewhere are adjusted (e.g. the
/// duration's bound is checked with a sample interval that keeps it whole).
fn errors_with(
    library: &RobotLibrary,
    pointer: &str,
    v: Value,
    algorithm: Option<&str>,
) -> Vec<String> {
    let mut req = paper_case2();
    if let Some(algorithm) = algorithm {
        // That algorithm's parameters alone (the example's solver names BAS's
        // `directions`, which another algorithm refuses).
        req["solver"] = serde_json::json!({ "algorithm": algorithm, "seed": 1 });
    }
    let (parent, key) = pointer.rsplit_once('/').expect("pointer");
    let parent = if parent.is_empty() { "" } else { parent };
    req.pointer_mut(parent).expect("parent")[key] = v.clone();
    if key == "duration" || key == "sample_interval" {
        // Keep T/Ts whole and the sample count small, so only the bound is tested.
        let x = v.as_f64().expect("number");
        if key == "duration" {
            req["sample_interval"] = Value::from(x.max(1e-4));
        } else {
            req["duration"] = Value::from(x.max(1e-4));
        }
    }
    if key == "steady_state_from" {
        req["duration"] = Value::from(v.as_f64().expect("n").max(1.0));
        req["sample_interval"] = req["duration"].clone();
    }
    if ["h", "w"].contains(&key) {
        // Keep φ(t) positive so that only the bound of the field is in question.
        req["velocity_limit"]["w"] = Value::from(0.0);
        req["velocity_limit"]["h"] = Value::from(1.0);
        req["velocity_limit"][key] = v.clone();
        if key == "w" {
            req["velocity_limit"]["h"] = Value::from(1e4);
        }
    }
    if key == "elite" {
        // The elite bound is the population's; check it at the largest population.
        req["solver"]["population"] = Value::from(1000);
    }
    let limits = Limits {
        max_samples: usize::MAX,
        ..Limits::default()
    };
    match PlanRequest::from_value(&req) {
        Err(e) => e.errors.into_iter().map(|e| e.pointer).collect(),
        Ok(r) => match r.validate(library, &limits) {
            Ok(_) => Vec::new(),
            Err(e) => e.errors.into_iter().map(|e| e.pointer).collect(),
        },
    }
}

#[test]
fn docs_and_document_are_served_without_the_internet() {
    let server = Server::start(config());
    let get = |p: &str| {
        let r = reqwest::blocking::get(server.url(p)).expect("GET");
        assert_eq!(r.status(), 200, "{p}");
        r.text().expect("text")
    };
    let served: Value = serde_json::from_str(&get("/openapi.json")).expect("JSON");
    assert_eq!(served, generated());
    let page = get("/docs");
    assert!(
        !page.contains("http://") && !page.contains("https://"),
        "{page}"
    );
    for asset in [
        "/docs/swagger-ui-bundle.js",
        "/docs/swagger-ui.css",
        "/docs/init.js",
    ] {
        assert!(page.contains(asset), "{asset}");
        assert!(!get(asset).is_empty());
    }
    assert!(get("/docs/init.js").contains("/openapi.json"));
}

/// The served schema, read by a JSON Schema 2020-12 validator, accepts every shipped
/// example and a corpus of valid variants, and refuses a corpus of invalid requests that
/// the server refuses too.
#[test]
fn the_served_schema_accepts_valid_requests_and_refuses_invalid_ones() {
    let server = Server::start(config());
    let doc = crate::support::api::get_json(&server, "/openapi.json");
    let schema = serde_json::json!({
        "$ref": "#/components/schemas/PlanRequest",
        "components": doc["components"],
    });
    let validator = jsonschema::validator_for(&schema).expect("a valid JSON Schema");
    let problems = |v: &Value| -> Vec<String> {
        validator
            .iter_errors(v)
            .map(|e| format!("{}: {e}", e.instance_path()))
            .collect()
    };
    let examples = std::fs::read_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/examples"))
        .expect("examples")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "json"));
    let mut valid: Vec<(String, Value)> = examples
        .map(|p| {
            let text = std::fs::read_to_string(&p).expect("read");
            (
                p.display().to_string(),
                serde_json::from_str(&text).expect("JSON"),
            )
        })
        .collect();
    assert!(valid.len() >= 7);
    let with = |pointer: &str, value: Value| {
        let mut req = paper_case2();
        *req.pointer_mut(pointer).expect("member") = value;
        req
    };
    valid.push((
        "line".into(),
        with(
            "/path",
            serde_json::json!({"type": "line", "from": [0.4, 0.3, 1.0], "to": [0.35, 0.3, 1.0]}),
        ),
    ));
    valid.push((
        "dls".into(),
        with(
            "/solver",
            serde_json::json!({"algorithm": "dls", "damping": 0.01}),
        ),
    ));
    valid.push((
        "rest to rest".into(),
        with(
            "/timing",
            serde_json::json!({"law": "rest_to_rest", "ramp": 2.0}),
        ),
    ));
    for (name, req) in &valid {
        assert_eq!(problems(req), Vec::<String>::new(), "{name} must validate");
        let resp = crate::support::api::post(&server, req);
        assert_eq!(resp.status(), reqwest::StatusCode::CREATED, "{name}");
    }
    let mut no_path = paper_case2();
    no_path.as_object_mut().expect("object").remove("path");
    let mut untyped_path = paper_case2();
    untyped_path["path"]
        .as_object_mut()
        .expect("path")
        .remove("type");
    let invalid = [
        ("no path", no_path),
        ("path without type", untyped_path),
        (
            "unknown path type",
            with("/path/type", serde_json::json!("spiral")),
        ),
        (
            "string duration",
            with("/duration", serde_json::json!("long")),
        ),
        (
            "unknown member",
            with(
                "/solver",
                serde_json::json!({"algorithm": "bas", "bogus": 1}),
            ),
        ),
        (
            "two coordinates",
            with("/path/center", serde_json::json!([0.3, 0.3])),
        ),
        (
            "a parameter of another algorithm",
            with(
                "/solver",
                serde_json::json!({"algorithm": "dls", "c1": 1.0}),
            ),
        ),
        (
            "unknown time law",
            with("/timing", serde_json::json!({"law": "warp"})),
        ),
        (
            "negative duration",
            with("/duration", serde_json::json!(-1.0)),
        ),
        (
            "an empty tip offset",
            with(
                "/robot",
                serde_json::json!({
                    "urdf": crate::support::requests::data("robots/scara-lift.urdf"),
                    "tip_offset": []
                }),
            ),
        ),
    ];
    for (name, req) in &invalid {
        assert!(!problems(req).is_empty(), "{name} must not validate");
        let resp = crate::support::api::post(&server, req);
        assert_eq!(
            resp.status(),
            reqwest::StatusCode::UNPROCESSABLE_ENTITY,
            "{name}"
        );
    }
}

/// Descriptions come from doc comments; a Rust doc link (`[`Type`]`) means nothing to a
/// reader of the schema or to a generated client.
#[test]
fn no_rust_doc_links_leak_into_the_document() {
    let text = basplan::http::openapi_json();
    let leaks: Vec<&str> = text.lines().filter(|l| l.contains("[`")).collect();
    assert!(leaks.is_empty(), "{leaks:#?}");
}
