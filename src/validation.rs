//! Errors for input that cannot become a task: each names the field by JSON pointer
//! (RFC 6901) and says what limit it broke, so the CLI and the HTTP layer can report
//! every problem of a request at once.

use std::fmt;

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
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ValidationError {
    /// The problems, in the order the fields were checked; never empty.
    pub errors: Vec<FieldError>,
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
}

impl ValidationError {
    /// The same errors with `prefix` put before every pointer, for a request nested in a
    /// larger body (e.g. `/request`).
    pub fn prefixed(mut self, prefix: &str) -> Self {
        for e in &mut self.errors {
            e.pointer.insert_str(0, prefix);
        }
        self
    }
}

impl fmt::Display for ValidationError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, e) in self.errors.iter().enumerate() {
            if i > 0 {
                f.write_str("; ")?;
            }
            write!(f, "{}: {}", e.pointer, e.message)?;
        }
        Ok(())
    }
}

impl std::error::Error for ValidationError {}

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

    /// A finite number in `[min, max]`; `None` (with an error recorded) otherwise.
    pub(crate) fn number(&mut self, pointer: &str, v: f64, min: f64, max: f64) -> Option<f64> {
        if !v.is_finite() {
            self.push(pointer, "must be a finite number");
            None
        } else if v < min || v > max {
            self.push(pointer, format!("must be within [{min}, {max}] (got {v})"));
            None
        } else {
            Some(v)
        }
    }

    /// A finite number strictly greater than zero and at most `max`.
    pub(crate) fn positive(&mut self, pointer: &str, v: f64, max: f64) -> Option<f64> {
        if !v.is_finite() {
            self.push(pointer, "must be a finite number");
            None
        } else if v <= 0.0 || v > max {
            self.push(pointer, format!("must be > 0 and <= {max} (got {v})"));
            None
        } else {
            Some(v)
        }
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

    /// A whole count in `[min, max]`.
    pub(crate) fn count(&mut self, pointer: &str, v: u64, min: u64, max: u64) -> Option<u64> {
        if v < min || v > max {
            self.push(pointer, format!("must be within [{min}, {max}] (got {v})"));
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
