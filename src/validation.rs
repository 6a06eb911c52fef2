//! Errors for input that cannot become a task: each names the field by JSON pointer
//! (RFC 6901) and says what limit it broke, so the CLI and the HTTP layer can report
//! every problem of a request at once. The ranges checked here are typed values
//! ([`Range`], [`Count`]) that the OpenAPI document reads too, so the documented bounds
//! and the enforced ones are the same constants.

/// One bad field: where it is and what is wrong with it.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
#[cfg_attr(feature = "server", derive(utoipa::ToSchema))]
pub struct FieldError {
    /// JSON pointer to the field, e.g. `/solver/c1` or `/path/center/2`.
    pub pointer: String,
    /// What is wrong, with the limit it broke.
    pub message: String,
}

/// A request (or robot description) that failed validation, with every problem found.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{}", summary(.errors))]
pub struct ValidationError {
    /// The problems, in the order the fields were checked; never empty.
    pub errors: Vec<FieldError>,
}

/// `pointer: message; pointer: message`, the one-line form the CLI prints.
fn summary(errors: &[FieldError]) -> String {
    let parts: Vec<String> = errors
        .iter()
        .map(|e| format!("{}: {}", e.pointer, e.message))
        .collect();
    parts.join("; ")
}

impl ValidationError {
    /// A single-field error.
    pub fn one(pointer: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            errors: vec![FieldError {
                pointer: pointer.into(),
                message: message.into(),
            }],
        }
    }

    /// The same errors with `prefix` put before every pointer, for a request nested in a
    /// larger body (e.g. `/request`).
    pub fn prefixed(mut self, prefix: &str) -> Self {
        for e in &mut self.errors {
            e.pointer.insert_str(0, prefix);
        }
        self
    }
}

/// A closed or half-open interval of accepted numbers: `[lo, hi]`, or `(lo, hi]` when
/// `lo_open`. The upper end is always included.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Range {
    /// Lower end.
    pub lo: f64,
    /// Whether `lo` itself is refused.
    pub lo_open: bool,
    /// Upper end, accepted.
    pub hi: f64,
}

impl Range {
    /// `[lo, hi]`.
    pub const fn closed(lo: f64, hi: f64) -> Self {
        Self {
            lo,
            lo_open: false,
            hi,
        }
    }

    /// `(0, hi]`: a positive number up to `hi`.
    pub const fn positive(hi: f64) -> Self {
        Self {
            lo: 0.0,
            lo_open: true,
            hi,
        }
    }

    /// `(lo, hi]`.
    pub const fn above(lo: f64, hi: f64) -> Self {
        Self {
            lo,
            lo_open: true,
            hi,
        }
    }

    /// Whether `v` is a finite number inside the range.
    pub fn contains(&self, v: f64) -> bool {
        v.is_finite() && v <= self.hi && (v > self.lo || (!self.lo_open && v == self.lo))
    }

    /// The rule in words, e.g. `must be > 0 and <= 1000` or `must be within [1, 2]`.
    pub fn rule(&self) -> String {
        if self.lo_open && self.lo == 0.0 {
            format!("must be > 0 and <= {}", self.hi)
        } else if self.lo_open {
            format!("must be > {} and <= {}", self.lo, self.hi)
        } else {
            format!("must be within [{}, {}]", self.lo, self.hi)
        }
    }
}

/// An inclusive range of whole numbers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Count {
    /// Smallest accepted.
    pub lo: u64,
    /// Largest accepted.
    pub hi: u64,
}

impl Count {
    /// `[lo, hi]`.
    pub const fn new(lo: u64, hi: u64) -> Self {
        Self { lo, hi }
    }
}

/// A documented bound: the schema and property it applies to and its range, so that the
/// OpenAPI document states exactly what validation enforces.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Documented {
    /// Component schema name (e.g. `PlanRequest`).
    pub schema: &'static str,
    /// Property of that schema.
    pub property: &'static str,
    /// The bound.
    pub bound: Bound,
}

impl Documented {
    /// A number range of `schema.property`.
    pub const fn number(schema: &'static str, property: &'static str, range: Range) -> Self {
        Self {
            schema,
            property,
            bound: Bound::Number(range),
        }
    }

    /// A whole-number range of `schema.property`.
    pub const fn count(schema: &'static str, property: &'static str, range: Count) -> Self {
        Self {
            schema,
            property,
            bound: Bound::Count(range),
        }
    }

    /// An array property of exactly `n` items (a fixed-length array in the types).
    pub const fn length(schema: &'static str, property: &'static str, n: usize) -> Self {
        Self {
            schema,
            property,
            bound: Bound::Length(n),
        }
    }
}

/// A range of numbers or of whole numbers, or an array's exact length.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Bound {
    /// A number range.
    Number(Range),
    /// A whole-number range.
    Count(Count),
    /// Exactly this many items.
    Length(usize),
}

/// A number as messages and CSV show it: Rust's shortest form that reads back exactly,
/// with an exponent when it is very small or very large (`1e308`, not 309 digits).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ShortFloat(pub f64);

impl std::fmt::Display for ShortFloat {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let v = self.0;
        if v == 0.0 || !v.is_finite() || (1e-4..1e15).contains(&v.abs()) {
            write!(f, "{v}")
        } else {
            write!(f, "{v:e}")
        }
    }
}

/// A serde shape error in the words of JSON rather than of Rust: `invalid type: string
/// "x", expected f64` becomes `must be a number, got the string "x"`, `missing field`
/// becomes `is required`, and an array of the wrong length says how many items it
/// needs. Every fixed-length array of the request types holds numbers. Messages that
/// are not shape errors pass through unchanged.
pub(crate) fn in_json_words(message: &str) -> String {
    if message.starts_with("missing field `") {
        return "is required".to_owned();
    }
    if let Some(rest) = message
        .strip_prefix("invalid type: ")
        .or_else(|| message.strip_prefix("invalid value: "))
        && let Some((got, want)) = rest.split_once(", expected ")
    {
        return format!("must be {}, got {}", wanted(want), given(got));
    }
    if let Some(rest) = message.strip_prefix("invalid length ")
        && let Some((got, want)) = rest.split_once(", expected ")
    {
        return format!("must be {}, got {got} items", wanted(want));
    }
    message.to_owned()
}

/// What serde expected, as a JSON type.
fn wanted(want: &str) -> String {
    let n = want
        .strip_prefix("an array of length ")
        .or_else(|| want.strip_prefix("a tuple of size "));
    if let Some(n) = n {
        return format!("an array of {n} numbers");
    }
    match want {
        "f64" | "f32" => "a number".into(),
        "u8" | "u16" | "u32" | "u64" | "usize" => "a whole number >= 0".into(),
        "i8" | "i16" | "i32" | "i64" | "isize" => "a whole number".into(),
        "a sequence" => "an array".into(),
        "a boolean" | "a string" => want.into(),
        w if w.starts_with("struct ") || w == "a map" || w.contains("enum") => "an object".into(),
        w => w.into(),
    }
}

/// What serde found, as a JSON value.
fn given(got: &str) -> String {
    if let Some(s) = got.strip_prefix("string ") {
        return format!("the string {s}");
    }
    for number in ["integer `", "floating point `"] {
        if let Some(n) = got.strip_prefix(number) {
            let n = n.trim_end_matches('`');
            return match n.parse::<f64>() {
                Ok(v) if number.starts_with("floating") => format!("the number {}", ShortFloat(v)),
                _ => format!("the number {n}"),
            };
        }
    }
    match got {
        "sequence" => "an array".into(),
        "map" => "an object".into(),
        "unit value" | "null" => "null".into(),
        g => g
            .strip_prefix("boolean `")
            .map_or_else(|| g.to_owned(), |b| b.trim_end_matches('`').to_owned()),
    }
}

/// serde_path_to_error's path (`solver.c1`, `path.center[2]`) as a JSON pointer.
pub(crate) fn json_pointer(path: &serde_path_to_error::Path) -> String {
    use serde_path_to_error::Segment;
    let mut out = String::new();
    for seg in path.iter() {
        match seg {
            Segment::Seq { index } => out.push_str(&format!("/{index}")),
            Segment::Map { key } | Segment::Enum { variant: key } => {
                out.push('/');
                out.push_str(&key.replace('~', "~0").replace('/', "~1"));
            }
            Segment::Unknown => {}
        }
    }
    out
}

/// Caps on what one request may ask for; the HTTP layer makes them configurable.
#[derive(Debug, Clone, PartialEq)]
pub struct Limits {
    /// Most samples in one plan.
    pub max_samples: usize,
    /// Highest `solver.max_rounds`.
    pub max_rounds: u64,
    /// Highest `solver.explorations`.
    pub max_explorations: u64,
    /// Highest `solver.iterations`.
    pub max_iterations: u64,
}

impl Default for Limits {
    fn default() -> Self {
        Self {
            max_samples: 1_000_000,
            max_rounds: 10_000,
            max_explorations: 10_000,
            max_iterations: 1_000,
        }
    }
}

/// Collects field errors while a request is checked, so that one pass reports all of them.
#[derive(Debug, Default)]
pub(crate) struct Problems {
    errors: Vec<FieldError>,
}

impl Problems {
    pub(crate) fn push(&mut self, pointer: impl Into<String>, message: impl Into<String>) {
        self.errors.push(FieldError {
            pointer: pointer.into(),
            message: message.into(),
        });
    }

    /// Merges the errors of a sub-check whose pointers are relative to `prefix`.
    pub(crate) fn absorb(&mut self, prefix: &str, other: ValidationError) {
        self.errors.extend(other.prefixed(prefix).errors);
    }

    /// `v` if it is a finite number inside `range`; `None` (with an error recorded)
    /// otherwise.
    pub(crate) fn within(&mut self, pointer: &str, v: f64, range: Range) -> Option<f64> {
        if !v.is_finite() {
            self.push(pointer, "must be a finite number");
            None
        } else if !range.contains(v) {
            self.push(pointer, format!("{} (got {})", range.rule(), ShortFloat(v)));
            None
        } else {
            Some(v)
        }
    }

    /// A finite number in `[min, max]`.
    pub(crate) fn number(&mut self, pointer: &str, v: f64, min: f64, max: f64) -> Option<f64> {
        self.within(pointer, v, Range::closed(min, max))
    }

    /// A 3-vector of finite coordinates with magnitude at most `max` each.
    pub(crate) fn point(&mut self, pointer: &str, v: [f64; 3], max: f64) -> Option<[f64; 3]> {
        let mut ok = true;
        for (i, &c) in v.iter().enumerate() {
            ok &= self
                .number(&format!("{pointer}/{i}"), c, -max, max)
                .is_some();
        }
        ok.then_some(v)
    }

    /// One factor per joint at `pointer`, each inside `range`. The number is checked
    /// against `dof` when the joint count is known (a valid robot); the factors always,
    /// each bad one named. `None` (recorded) when one is bad, and when `dof` is unknown.
    pub(crate) fn factors(
        &mut self,
        pointer: &str,
        factors: &[f64],
        dof: Option<usize>,
        range: Range,
    ) -> Option<Vec<f64>> {
        if let Some(dof) = dof.filter(|&dof| dof != factors.len()) {
            self.push(
                pointer,
                format!(
                    "must hold one factor per joint ({dof}), got {}",
                    factors.len()
                ),
            );
            return None;
        }
        let mut ok = true;
        for (i, &f) in factors.iter().enumerate() {
            ok &= self.within(&format!("{pointer}/{i}"), f, range).is_some();
        }
        dof.and(ok.then(|| factors.to_vec()))
    }

    /// A whole count inside `range`.
    pub(crate) fn count(&mut self, pointer: &str, v: u64, range: Count) -> Option<u64> {
        if v < range.lo || v > range.hi {
            self.push(
                pointer,
                format!("must be within [{}, {}] (got {v})", range.lo, range.hi),
            );
            None
        } else {
            Some(v)
        }
    }

    /// Whether nothing is wrong so far.
    pub(crate) fn is_clean(&self) -> bool {
        self.errors.is_empty()
    }

    pub(crate) fn finish(self) -> Result<(), ValidationError> {
        if self.errors.is_empty() {
            Ok(())
        } else {
            Err(ValidationError {
                errors: self.errors,
            })
        }
    }
}

/// An interval (s) above this is more likely milliseconds written as seconds.
const LONG_INTERVAL: f64 = 1.0;

/// The warning for an interval `field` of `seconds` that looks like milliseconds written
/// as seconds, if it does: what a controller's cycle would take is 1 to 12 ms.
pub(crate) fn slip_of_seconds(field: &str, seconds: f64) -> Option<String> {
    (seconds > LONG_INTERVAL).then(|| {
        format!(
            "{field} is {seconds} s: it is in seconds (0.004 is 4 ms), and a robot's controller runs at 1 to 12 ms"
        )
    })
}

#[cfg(test)]
mod tests {
    #[test]
    fn shape_errors_read_in_json_words() {
        use super::in_json_words as w;
        assert_eq!(
            w("invalid type: string \"x\", expected f64"),
            "must be a number, got the string \"x\""
        );
        assert_eq!(
            w("invalid type: null, expected an array of length 3"),
            "must be an array of 3 numbers, got null"
        );
        assert_eq!(
            w("invalid length 2, expected an array of length 3"),
            "must be an array of 3 numbers, got 2 items"
        );
        assert_eq!(
            w("invalid type: floating point `1.5`, expected u64"),
            "must be a whole number >= 0, got the number 1.5"
        );
        assert_eq!(
            w("invalid type: map, expected a sequence"),
            "must be an array, got an object"
        );
        assert_eq!(w("missing field `path`"), "is required");
        assert_eq!(
            w("invalid value: integer `-1`, expected u64"),
            "must be a whole number >= 0, got the number -1"
        );
        assert_eq!(
            w("invalid type: floating point `1e308`, expected u64"),
            "must be a whole number >= 0, got the number 1e308"
        );
        assert_eq!(
            w("unknown field `x`, expected `a`"),
            "unknown field `x`, expected `a`"
        );
    }

    use super::*;

    #[test]
    fn numbers_in_messages_are_short() {
        let mut p = Problems::default();
        p.within("/big", 1e308, Range::positive(10.0));
        p.within("/tiny", 5e-324, Range::closed(1.0, 2.0));
        let e = p.finish().expect_err("two errors");
        assert_eq!(e.errors[0].message, "must be > 0 and <= 10 (got 1e308)");
        assert_eq!(e.errors[1].message, "must be within [1, 2] (got 5e-324)");
    }

    #[test]
    fn ranges_say_their_rule_and_hold_their_ends() {
        let r = Range::positive(10.0);
        assert!(!r.contains(0.0) && r.contains(1e-300) && r.contains(10.0));
        assert!(!r.contains(f64::NAN) && !r.contains(f64::INFINITY));
        assert_eq!(r.rule(), "must be > 0 and <= 10");
        let r = Range::closed(-1.0, 1.0);
        assert!(r.contains(-1.0) && !r.contains(1.0 + 1e-15));
        assert_eq!(r.rule(), "must be within [-1, 1]");
        let mut p = Problems::default();
        assert_eq!(p.within("/x", f64::NAN, r), None);
        assert_eq!(p.count("/n", 0, Count::new(1, 3)), None);
        let e = p.finish().expect_err("two errors");
        assert_eq!(
            e.to_string(),
            "/x: must be a finite number; /n: must be within [1, 3] (got 0)"
        );
    }
}
