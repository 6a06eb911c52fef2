//! Every shape error of a request body at once, read off the published schema.
//!
//! serde stops at the first missing member or wrong type. When it does, the body is
//! walked against the component the OpenAPI document publishes for it, so that the 422
//! lists every missing member, every wrong type, every unknown member and every array of
//! the wrong length, in JSON words. The walk checks shapes only (`type`, `required`,
//! `additionalProperties`, `enum`, item counts, unions); numeric ranges are the core's
//! validation, which lists them all once the shapes are right. Reading the served
//! document keeps the two in step: a request the schema accepts is one this walk accepts.

use super::problem::MAX_LISTED_ERRORS;
use crate::validation::{FieldError, ValidationError};
use serde_json::{Map, Value};
use std::collections::HashSet;
use std::sync::OnceLock;

/// The document's component schemas, built once.
fn components() -> &'static Value {
    static SCHEMAS: OnceLock<Value> = OnceLock::new();
    SCHEMAS.get_or_init(|| {
        let doc = super::openapi();
        serde_json::to_value(doc.components.map(|c| c.schemas)).unwrap_or_default()
    })
}

/// `error` (the core's first error) and the other shape errors of `value` against the
/// component `schema`, at most one per pointer, the core's first, and one more than an
/// answer lists ([`MAX_LISTED_ERRORS`], so that it can say more were found): the walk
/// stops there, so that a body of a million wrong values costs what a hundred do.
pub(crate) fn all_errors(schema: &str, value: &Value, error: ValidationError) -> ValidationError {
    let mut errors = error.errors;
    let walk = Walk {
        schemas: components(),
    };
    let mut found = Vec::new();
    walk.check(&reference(schema), value, "", &mut found);
    let mut seen: HashSet<String> = errors.iter().map(|e| e.pointer.clone()).collect();
    for e in found {
        if errors.len() > MAX_LISTED_ERRORS {
            break;
        }
        if seen.insert(e.pointer.clone()) {
            errors.push(e);
        }
    }
    ValidationError { errors }
}

/// Whether a walk has found more errors than an answer lists.
fn full(out: &[FieldError]) -> bool {
    out.len() > MAX_LISTED_ERRORS
}

fn reference(name: &str) -> Value {
    serde_json::json!({ "$ref": format!("#/components/schemas/{name}") })
}

struct Walk<'a> {
    schemas: &'a Value,
}

impl Walk<'_> {
    /// Follows a `$ref` to its component.
    fn resolve<'s>(&'s self, schema: &'s Value) -> &'s Value {
        match schema["$ref"].as_str() {
            Some(r) => {
                let name = r.trim_start_matches("#/components/schemas/");
                self.resolve(&self.schemas[name])
            }
            None => schema,
        }
    }

    /// Appends to `out` every shape error of `value` at `pointer`.
    fn check(&self, schema: &Value, value: &Value, pointer: &str, out: &mut Vec<FieldError>) {
        if full(out) {
            return;
        }
        let schema = self.resolve(schema);
        let push = |out: &mut Vec<FieldError>, at: String, message: String| {
            out.push(FieldError {
                pointer: at,
                message,
            })
        };
        if let Some(branches) = schema["oneOf"].as_array() {
            return self.union(schema, branches, value, pointer, out);
        }
        for part in schema["allOf"].as_array().into_iter().flatten() {
            self.check(part, value, pointer, out);
        }
        if !type_allows(schema, value) {
            let at = if pointer.is_empty() { "/" } else { pointer };
            return push(
                out,
                at.into(),
                format!("must be {}, got {}", self.words(schema), given(value)),
            );
        }
        if let Some(allowed) = schema["enum"].as_array()
            && !allowed.contains(value)
        {
            return push(
                out,
                pointer.into(),
                format!("must be one of {}, got {}", listed(allowed), given(value)),
            );
        }
        match value {
            Value::Object(members) => self.object(schema, members, pointer, out),
            Value::Array(items) => {
                let n = items.len() as u64;
                let (lo, hi) = (schema["minItems"].as_u64(), schema["maxItems"].as_u64());
                if lo.is_some_and(|lo| n < lo) || hi.is_some_and(|hi| n > hi) {
                    push(
                        out,
                        pointer.into(),
                        format!("must be {}, got {n} items", self.words(schema)),
                    );
                }
                if let Some(item) = schema.get("items") {
                    for (i, v) in items.iter().enumerate() {
                        if full(out) {
                            break;
                        }
                        self.check(item, v, &format!("{pointer}/{i}"), out);
                    }
                }
            }
            _ => {}
        }
    }

    fn object(
        &self,
        schema: &Value,
        members: &Map<String, Value>,
        pointer: &str,
        out: &mut Vec<FieldError>,
    ) {
        let properties = schema["properties"].as_object();
        let listed = properties.map_or(String::new(), |p| {
            p.keys()
                .map(|k| format!("`{k}`"))
                .collect::<Vec<_>>()
                .join(", ")
        });
        for name in schema["required"].as_array().into_iter().flatten() {
            if let Some(name) = name.as_str()
                && !members.contains_key(name)
            {
                out.push(FieldError {
                    pointer: format!("{pointer}/{}", escape(name)),
                    message: "is required".into(),
                });
            }
        }
        for (name, v) in members {
            if full(out) {
                return;
            }
            let at = format!("{pointer}/{}", escape(name));
            match (
                properties.and_then(|p| p.get(name)),
                &schema["additionalProperties"],
            ) {
                (Some(s), _) => self.check(s, v, &at, out),
                (None, Value::Bool(false)) => out.push(FieldError {
                    pointer: at,
                    message: format!("is not a member here; expected one of {listed}"),
                }),
                (None, extra @ Value::Object(_)) => self.check(extra, v, &at, out),
                (None, _) => {}
            }
        }
    }

    /// A `oneOf`: by its discriminator when it has one (a missing tag picks the branch
    /// that does not require it, as `solver` defaults to BAS), else the branch that
    /// accepts the value, or the closest one of the value's JSON type.
    fn union(
        &self,
        schema: &Value,
        branches: &[Value],
        value: &Value,
        pointer: &str,
        out: &mut Vec<FieldError>,
    ) {
        if let Some(tag) = schema["discriminator"]["propertyName"].as_str() {
            let mapping = &schema["discriminator"]["mapping"];
            let Some(members) = value.as_object() else {
                out.push(FieldError {
                    pointer: pointer.into(),
                    message: format!("must be an object, got {}", given(value)),
                });
                return;
            };
            let names: Vec<Value> = mapping
                .as_object()
                .map(|m| m.keys().map(|k| Value::String(k.clone())).collect())
                .unwrap_or_default();
            let branch = match members.get(tag) {
                Some(Value::String(name)) => mapping[name]
                    .as_str()
                    .map(|r| serde_json::json!({ "$ref": r })),
                Some(_) => None,
                None => branches
                    .iter()
                    .find(|b| {
                        let required = &self.resolve(b)["required"];
                        !required
                            .as_array()
                            .is_some_and(|r| r.iter().any(|n| n == tag))
                    })
                    .cloned(),
            };
            return match branch {
                Some(b) => self.check(&b, value, pointer, out),
                None => out.push(FieldError {
                    pointer: format!("{pointer}/{tag}"),
                    message: match members.get(tag) {
                        Some(v) => format!("must be one of {}, got {}", listed(&names), given(v)),
                        None => format!("is required: one of {}", listed(&names)),
                    },
                }),
            };
        }
        let mut best: Option<Vec<FieldError>> = None;
        for b in branches {
            if !type_allows(self.resolve(b), value) {
                continue;
            }
            let mut errors = Vec::new();
            self.check(b, value, pointer, &mut errors);
            if best.as_ref().is_none_or(|e| errors.len() < e.len()) {
                best = Some(errors);
            }
        }
        match best {
            Some(errors) => out.extend(errors),
            None => out.push(FieldError {
                pointer: pointer.into(),
                message: {
                    let mut wanted: Vec<String> = branches
                        .iter()
                        .map(|b| self.words(self.resolve(b)))
                        .collect();
                    wanted.dedup();
                    format!("must be {}, got {}", wanted.join(" or "), given(value))
                },
            }),
        }
    }

    /// What a schema wants, in JSON words: `a number`, `an array of 3 numbers`, ….
    fn words(&self, schema: &Value) -> String {
        let types = json_types(schema);
        let word = |t: &str| -> String {
            match t {
                "number" => "a number".into(),
                "integer" if schema["minimum"].as_f64().is_some_and(|m| m >= 0.0) => {
                    "a whole number >= 0".into()
                }
                "integer" => "a whole number".into(),
                "string" => "a string".into(),
                "boolean" => "a boolean".into(),
                "null" => "null".into(),
                "object" => "an object".into(),
                "array" => {
                    let item = self.resolve(&schema["items"]);
                    let of = match json_types(item).as_slice() {
                        ["number"] => " numbers",
                        ["integer"] => " whole numbers",
                        ["string"] => " strings",
                        ["object"] => " objects",
                        _ => " items",
                    };
                    match (schema["minItems"].as_u64(), schema["maxItems"].as_u64()) {
                        (Some(lo), Some(hi)) if lo == hi => format!("an array of {lo}{of}"),
                        (Some(lo), _) if lo > 0 => format!("an array of at least {lo}{of}"),
                        _ if of == " items" => "an array".into(),
                        _ => format!("an array of{of}"),
                    }
                }
                other => other.into(),
            }
        };
        if types.is_empty() {
            return "a value of another shape".into();
        }
        types
            .iter()
            .map(|t| word(t))
            .collect::<Vec<_>>()
            .join(" or ")
    }
}

/// The `type` of a schema as a list (empty when it sets none).
fn json_types(schema: &Value) -> Vec<&str> {
    match &schema["type"] {
        Value::String(t) => vec![t.as_str()],
        Value::Array(ts) => ts.iter().filter_map(Value::as_str).collect(),
        _ => Vec::new(),
    }
}

/// Whether the schema's `type` (if any) admits the value; `integer` takes whole numbers
/// only, as serde's integer fields do.
fn type_allows(schema: &Value, value: &Value) -> bool {
    let types = json_types(schema);
    types.is_empty()
        || types.iter().any(|t| match (*t, value) {
            ("number", Value::Number(_)) => true,
            ("integer", Value::Number(n)) => n.is_i64() || n.is_u64(),
            ("string", Value::String(_))
            | ("boolean", Value::Bool(_))
            | ("null", Value::Null)
            | ("object", Value::Object(_))
            | ("array", Value::Array(_)) => true,
            _ => false,
        })
}

/// A value as the message names it: `the string "x"`, `the number 1.5`, `an object`.
fn given(value: &Value) -> String {
    match value {
        Value::Null => "null".into(),
        Value::Bool(b) => format!("the boolean {b}"),
        Value::Number(n) => format!("the number {n}"),
        Value::String(s) => format!("the string {}", Value::String(s.clone())),
        Value::Array(a) => format!("an array of {} items", a.len()),
        Value::Object(_) => "an object".into(),
    }
}

/// `a`, `b`, `c` for an enum's values.
fn listed(values: &[Value]) -> String {
    values
        .iter()
        .map(|v| match v {
            Value::String(s) => format!("`{s}`"),
            other => other.to_string(),
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// A member name as a JSON pointer token (RFC 6901).
fn escape(name: &str) -> String {
    name.replace('~', "~0").replace('/', "~1")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn errors(value: Value) -> Vec<(String, String)> {
        let walk = Walk {
            schemas: components(),
        };
        let mut out = Vec::new();
        walk.check(&reference("PlanRequest"), &value, "", &mut out);
        out.into_iter().map(|e| (e.pointer, e.message)).collect()
    }

    fn case2() -> Value {
        serde_json::from_str(include_str!("../../examples/paper-case2-iiwa7.json")).expect("JSON")
    }

    #[test]
    fn a_valid_request_has_no_shape_error() {
        let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/examples");
        for entry in std::fs::read_dir(dir).expect("examples") {
            let path = entry.expect("entry").path();
            let text = std::fs::read_to_string(&path).expect("read");
            let value = serde_json::from_str(&text).expect("JSON");
            assert_eq!(errors(value), vec![], "{}", path.display());
        }
        let mut dls = case2();
        dls["solver"] = serde_json::json!({"algorithm": "dls", "damping": 0.01});
        dls["timing"] = serde_json::json!({"law": "constant"});
        assert_eq!(errors(dls), vec![]);
    }

    #[test]
    fn every_missing_member_and_wrong_type_is_listed() {
        let found = errors(serde_json::json!({
            "robot": "ur5e",
            "duration": "x",
            "sample_interval": 0.2,
            "velocity_limit": {"h": 2.0, "w": [1], "omega": 1.0},
            "solver": {"algorithm": "bas", "seed": 1.5, "bogus": 1},
        }));
        let at = |p: &str| found.iter().find(|(q, _)| q == p).map(|(_, m)| m.as_str());
        assert_eq!(at("/path"), Some("is required"));
        assert_eq!(
            at("/duration"),
            Some("must be a number, got the string \"x\"")
        );
        assert_eq!(
            at("/velocity_limit/w"),
            Some("must be a number, got an array of 1 items")
        );
        assert_eq!(
            at("/solver/seed"),
            Some("must be a whole number >= 0 or null, got the number 1.5")
        );
        assert!(at("/solver/bogus").is_some_and(|m| m.starts_with("is not a member here")));
        assert_eq!(found.len(), 5, "{found:?}");
    }

    #[test]
    fn unions_are_read_by_their_tag() {
        let mut req = case2();
        req["path"] = serde_json::json!({"type": "circle", "center": [0.3, 0.3], "a": [1, 0, 0]});
        let found = errors(req.clone());
        let pointers: Vec<&str> = found.iter().map(|(p, _)| p.as_str()).collect();
        assert_eq!(
            pointers,
            ["/path/diameter", "/path/b", "/path/center"],
            "{found:?}"
        );
        assert_eq!(found[2].1, "must be an array of 3 numbers, got 2 items");
        req["path"] = serde_json::json!({"type": "spiral"});
        let found = errors(req.clone());
        assert_eq!(found[0].0, "/path/type");
        assert!(
            found[0].1.starts_with("must be one of `circle`"),
            "{found:?}"
        );
        req["path"] = serde_json::json!({"center": [0.3, 0.3, 1.0]});
        assert!(errors(req.clone())[0].1.starts_with("is required: one of"));
        req["path"] = serde_json::json!(5);
        req["robot"] = serde_json::json!(7);
        let found = errors(req);
        assert!(found.contains(&("/path".into(), "must be an object, got the number 5".into())));
        assert!(found.contains(&(
            "/robot".into(),
            "must be a string or an object, got the number 7".into()
        )));
    }
}
