//! Strict JSON text: `serde_json` keeps the last of two members with the same key, so
//! `{"duration": -1, "duration": 30}` would plan 30 s. A body that says two things must
//! not be guessed, so this parse refuses an object that names a key twice, and says
//! where (a JSON pointer to the second occurrence).

use serde::de::{self, DeserializeSeed, MapAccess, SeqAccess, Visitor};
use serde_json::{Map, Value};
use std::cell::RefCell;
use std::fmt;

/// Why JSON text was refused.
#[derive(Debug, thiserror::Error)]
pub enum JsonError {
    /// Not JSON at all.
    #[error("{0}")]
    Syntax(serde_json::Error),
    /// An object names `key` twice; `pointer` is the member's JSON pointer.
    #[error("{pointer}: {}", duplicate_key(key))]
    DuplicateKey {
        /// Where the second occurrence is.
        pointer: String,
        /// The repeated key.
        key: String,
    },
}

/// What a duplicate key is told, beside its pointer.
pub fn duplicate_key(key: &str) -> String {
    format!("the key '{key}' appears twice in one object; send it once")
}

/// Parses JSON text into a value, refusing duplicate keys at any depth.
pub fn parse(text: &[u8]) -> Result<Value, JsonError> {
    let duplicate = RefCell::new(None);
    let mut de = serde_json::Deserializer::from_slice(text);
    let parsed = Strict {
        pointer: String::new(),
        duplicate: &duplicate,
    }
    .deserialize(&mut de)
    .and_then(|v| de.end().map(|()| v));
    match (parsed, duplicate.into_inner()) {
        (_, Some((pointer, key))) => Err(JsonError::DuplicateKey { pointer, key }),
        (Ok(v), None) => Ok(v),
        (Err(e), None) => Err(JsonError::Syntax(e)),
    }
}

/// One value at `pointer`; records the first duplicate key it meets.
struct Strict<'a> {
    pointer: String,
    duplicate: &'a RefCell<Option<(String, String)>>,
}

impl Strict<'_> {
    fn child(&self, token: &str) -> Self {
        let escaped = token.replace('~', "~0").replace('/', "~1");
        Strict {
            pointer: format!("{}/{escaped}", self.pointer),
            duplicate: self.duplicate,
        }
    }
}

impl<'de> DeserializeSeed<'de> for Strict<'_> {
    type Value = Value;

    fn deserialize<D: de::Deserializer<'de>>(self, d: D) -> Result<Value, D::Error> {
        d.deserialize_any(self)
    }
}

impl<'de> Visitor<'de> for Strict<'_> {
    type Value = Value;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a JSON value")
    }

    fn visit_bool<E>(self, v: bool) -> Result<Value, E> {
        Ok(Value::Bool(v))
    }

    fn visit_i64<E>(self, v: i64) -> Result<Value, E> {
        Ok(Value::from(v))
    }

    fn visit_u64<E>(self, v: u64) -> Result<Value, E> {
        Ok(Value::from(v))
    }

    fn visit_f64<E>(self, v: f64) -> Result<Value, E> {
        Ok(Value::from(v))
    }

    fn visit_str<E>(self, v: &str) -> Result<Value, E> {
        Ok(Value::String(v.to_owned()))
    }

    fn visit_string<E>(self, v: String) -> Result<Value, E> {
        Ok(Value::String(v))
    }

    fn visit_unit<E>(self) -> Result<Value, E> {
        Ok(Value::Null)
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Value, A::Error> {
        let mut out = Vec::new();
        while let Some(v) = seq.next_element_seed(self.child(&out.len().to_string()))? {
            out.push(v);
        }
        Ok(Value::Array(out))
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Value, A::Error> {
        let mut out = Map::new();
        while let Some(key) = map.next_key::<String>()? {
            let child = self.child(&key);
            if out.contains_key(&key) {
                let pointer = child.pointer.clone();
                self.duplicate.borrow_mut().get_or_insert((pointer, key));
                return Err(de::Error::custom("duplicate key"));
            }
            let v = map.next_value_seed(child)?;
            out.insert(key, v);
        }
        Ok(Value::Object(out))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_key_named_twice_is_refused_where_it_is() {
        let e = parse(br#"{"duration": -1, "duration": 30}"#).expect_err("duplicate");
        assert!(
            matches!(&e, JsonError::DuplicateKey { pointer, key } if pointer == "/duration" && key == "duration"),
            "{e:?}"
        );
        let e = parse(br#"{"path": {"points": [{"a/b": 1, "a/b": 2}]}}"#).expect_err("deep");
        assert!(
            matches!(&e, JsonError::DuplicateKey { pointer, .. } if pointer == "/path/points/0/a~1b"),
            "{e:?}"
        );
    }

    #[test]
    fn everything_else_parses_as_serde_json_does() {
        let text = br#"{"a": [1, -2, 3.5, 1e300, "x", null, true], "b": {"c": {}}, "d": 18446744073709551615}"#;
        let strict = parse(text).expect("valid");
        let loose: Value = serde_json::from_slice(text).expect("valid");
        assert_eq!(strict, loose);
        assert!(matches!(parse(b"{\"a\": 1,}"), Err(JsonError::Syntax(_))));
        assert!(matches!(parse(b"[1] 2"), Err(JsonError::Syntax(_))));
        assert!(matches!(parse(b""), Err(JsonError::Syntax(_))));
    }
}
